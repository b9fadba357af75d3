/* Internal: the plant FMU behind its FMI 2.0 or FMI 3.0 C API (fmu_plant.c), the calls the
 * loops of cmaster.c make. Every function returns UNSTICK_MASTER_OK or a negative
 * UNSTICK_MASTER_ERR_* code with the master's message set. */
#ifndef UNSTICK_FMU_PLANT_H
#define UNSTICK_FMU_PLANT_H

#include <stddef.h>
#include <stdint.h>

#include "unstick/cmaster.h"

/** Load spec->library and resolve the version's functions (no instance). */
int plant_open(unstick_master_t *m, const unstick_master_spec_t *spec);

/** Free the instance (terminate first if initialized) and unload the library. */
void plant_close(unstick_master_t *m);

/** Free the instance after a failed call (the next plant_start instantiates anew). */
void plant_discard(unstick_master_t *m);

/** Instantiate (first run, or after a failure) or reset the instance, then initialize it:
 *  FMI 2.0 setup experiment at t = 0, the n parameters vrs[j] = values[j] one call each,
 *  enter initialization (FMI 3.0: start time 0), the inputs u then w, exit initialization. */
int plant_start(unstick_master_t *m, size_t n, const uint32_t *vrs, const double *values,
                double u, double w);

/** doStep from t by h. FMI 3.0: Event Mode is left first by the event rule (docs/spec.md §7:
 *  update discrete states until discreteStatesNeedUpdate is false, at most
 *  UNSTICK_MASTER_EVENT_ITERATION_LIMIT calls, refusing terminateSimulation and
 *  nextEventTimeDefined with UNSTICK_MASTER_ERR_EVENT; then enter Step Mode); terminateSimulation
 *  from the doStep is refused too. An early return sets *early = 1, *t_reached =
 *  lastSuccessfulTime as the FMU gave it (the loop judges it: the early-return rule of
 *  cmaster.c) and *event = eventHandlingNeeded, and with Event Mode enters it there. Otherwise
 *  *early = 0, *event = 0 and *t_reached = t + h (whatever lastSuccessfulTime says: FMI 3.0 lets
 *  it deviate on a full step), and with Event Mode an eventHandlingNeeded enters it at t + h. */
int plant_step(unstick_master_t *m, double t, double h, int *early, int *event,
               double *t_reached);

/** The sample the controller gets: x and the stuck flag. */
int plant_sample(unstick_master_t *m, double *x, int *stuck);

/** What the row needs at the end of a run: v and the stick counter. */
int plant_final(unstick_master_t *m, double *v, int64_t *stick_events);

/** Momentum p delivered at the start of the next doStep: impulse = p, impulse_seq + 1. */
int plant_impulse(unstick_master_t *m, double p);

/** A time in a message into buf[n]: %.17g (it reads back exactly), nan / inf / -inf spelled out
 *  (printf's own spelling of them differs between C runtimes); the harness writes the same text
 *  (unstick.fmi.log.time_text). Returns buf. */
const char *master_time_text(char *buf, size_t n, double v);

/** The FMU's name in messages: its binary's file name without the extension (the model
 *  identifier), as a length *len and a pointer into the library path. */
const char *master_fmu_name(const unstick_master_t *m, int *len);

/** Write the master's message (printf-style) and return code. */
int master_say(unstick_master_t *m, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif /* UNSTICK_FMU_PLANT_H */
