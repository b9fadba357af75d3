/*
 * Interface between one model and the generic Co-Simulation glue of both standards
 * (fmu_src/fmi2/fmi2_cs.c for FMI 2.0, fmu_src/fmi3/fmi3_cs.c for FMI 3.0, over fmu_src/common/).
 *
 * The glue owns the instance, the FMI state machine, logging, FMU-state copies and serialization;
 * the model owns its variables and equations. A model provides `model.h` (defining the struct
 * `Model`, which must be plain data without pointers so that it can be copied with memcpy and
 * serialized byte for byte, and the macros MODEL_IDENTIFIER_STR, MODEL_GUID, MODEL_STATE_MAGIC,
 * MODEL_STATE_VERSION) and implements the functions declared below.
 *
 * Return values of the model functions: FMU_OK (0) or FMU_ERROR (negative). On FMU_ERROR the model
 * has logged a message naming the variable concerned and left its state unchanged.
 */
#ifndef UNSTICK_FMU_MODEL_H
#define UNSTICK_FMU_MODEL_H

#include <stddef.h>

#include "model.h"

/* Internal to the FMU binary (it exports the FMI functions only): hidden on ELF even where the
 * build does not say so (a source FMU built by the importer); PE exports what is dllexport. */
#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

#define FMU_OK 0
#define FMU_ERROR (-1)

/** Log categories, in the order declared in modelDescription.xml. */
typedef enum {
    FMU_LOG_EVENTS = 0,  /**< "logEvents": each mode switch with its time */
    FMU_LOG_WARNING = 1, /**< "logStatusWarning" */
    FMU_LOG_ERROR = 2,   /**< "logStatusError": every error the call returns */
    FMU_LOG_N = 3
} FmuLogCategory;

/** Phase of the FMI state machine, as far as the model needs to know it. */
typedef enum {
    FMU_PHASE_INSTANTIATED = 0,
    FMU_PHASE_INITIALIZATION = 1,
    FMU_PHASE_STEPPING = 2
} FmuPhase;

/** Opaque logging environment handed to the model (the glue's instance). */
typedef struct FmuEnv FmuEnv;

/** printf-style log line in a category, if the importer enabled it; FMU_LOG_ERROR lines go with
 *  the standard's error status (fmi2Error / fmi3Error). */
void fmu_log(FmuEnv *env, FmuLogCategory category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/*
 * fn, in the functions below: the name of the FMI function that calls them (fmi2SetReal,
 * fmi3SetFloat64, fmi3DoStep, ...). Every error line they log starts with it, so that each FMU
 * names its own standard's functions.
 */

/** Set every variable to its start value (instantiate and fmiXReset). */
void model_defaults(Model *m);

/**
 * Value access by value reference. Getters fail only for an unknown reference, and for the outputs
 * stuck, mode, friction and stick_events in initialization mode while a parameter is not
 * admissible (those outputs are computed from the parameters and inputs as
 * model_initialize will; at a communication point they follow inputs set since the last step).
 */
int model_get_real(const Model *m, unsigned vr, double *value, const char *fn, FmuEnv *env);
int model_get_integer(const Model *m, unsigned vr, int *value, const char *fn, FmuEnv *env);
int model_get_boolean(const Model *m, unsigned vr, int *value, const char *fn, FmuEnv *env);
int model_set_real(Model *m, unsigned vr, double value, FmuPhase phase, const char *fn,
                   FmuEnv *env);
int model_set_integer(Model *m, unsigned vr, int value, FmuPhase phase, const char *fn,
                      FmuEnv *env);
int model_set_boolean(Model *m, unsigned vr, int value, FmuPhase phase, const char *fn,
                      FmuEnv *env);

/** fmi2SetRealInputDerivatives for one variable; order is the derivative order. */
int model_set_input_derivative(Model *m, unsigned vr, int order, double value, const char *fn,
                               FmuEnv *env);

/**
 * Is a model taken from an FMU state (possibly deserialized from foreign bytes) self-consistent?
 * phase: the phase of the FMI state machine saved with it. Checks flags, the parameters of an
 * initialized model, mode ranges and finiteness of the state; logs what is wrong.
 */
int model_check_state(const Model *m, FmuPhase phase, const char *fn, FmuEnv *env);

/** fmiXExitInitializationMode: validate all parameters and set up the initial state at t0. */
int model_initialize(Model *m, double t0, const char *fn, FmuEnv *env);

/**
 * Event hook: called at every mode switch inside a step (stick, breakaway, reversal, x0 crossing)
 * at the event time t_event (s), with the model state consistent there. A non-zero return stops
 * the step at t_event. Events at the communication point itself (an impulse or a new input
 * setting a resting mass moving) are logged but not passed to the hook.
 */
typedef int (*FmuEventHook)(void *ctx, double t_event);

/**
 * A step from communication point t by h > 0 in which nothing can happen: no event, no error, no
 * log line, nothing to undo. Taken (returns 1: the model at t + h, exactly as model_do_step
 * would leave it) or declined (returns 0: nothing changed; model_do_step takes the step). The
 * glue tries it first, after the same checks as for model_do_step, so that an event-free step
 * costs no more than its arithmetic (FMI 3.0: no copy of the model for an early return).
 */
int model_quiet_step(Model *m, double t, double h);

/**
 * Advance from communication point t by h > 0. The glue has checked that t equals the model time
 * up to rounding; the model continues from t exactly (so t = n*h does not drift). hook (may be
 * NULL: never stop, as FMI 2.0) is called with ctx at each event inside the step; *t_end (may be
 * NULL) receives the time reached: t + h, or the event time at which the hook asked to stop.
 * On FMU_ERROR the state is that before the call (a model may keep what the failed step cost in
 * a diagnostic local variable when hook is NULL, as the FrictionOscillator's solver_evaluations).
 */
int model_do_step(Model *m, double t, double h, FmuEventHook hook, void *ctx, double *t_end,
                  const char *fn, FmuEnv *env);

/**
 * fmi3UpdateDiscreteStates (FMI 3.0 Event Mode): the end of the super-dense instant at the
 * model time -- the discrete states become what the event equations computed from the inputs
 * set in Event Mode (FMI 3.0.2, "State: Event Mode": "update previous values of discrete
 * states"), so the doStep from this point does not take the same instant again. On FMU_ERROR
 * nothing changed.
 */
int model_update_discrete_states(Model *m, const char *fn, FmuEnv *env);

/** fmi2SetupExperiment / fmi3EnterInitializationMode: the start time t0 (s) of a model not yet
 *  initialized. */
void model_set_start_time(Model *m, double t0);

/** Current model time (s). */
double model_time(const Model *m);

/** The name of a variable ("?" for an unknown value reference). */
const char *model_variable_name(unsigned vr);

/**
 * Is vr an intermediate variable (FMI 3.0 intermediateUpdate = "true"): an output whose value is
 * valid at each event-hook call, where the state is consistent at the event time?
 */
int model_is_intermediate(unsigned vr);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif
