/*
 * The loops of docs/spec.md §7, "The loop rule" over the plant of fmu_plant.c and the double
 * controller core, with the outcome of every run kept as running counters (the harness's sweep
 * tally, python_harness/unstick/sweep/outcome.py, with the rules of unstick/result.py):
 *
 *   sampled       for n = 1..N: the impulse answered to sample n-1 is handed to the plant,
 *                 doStep(t_{n-1}, h), the point (t_n, x, stuck) recorded, the sample offered;
 *   event-driven  towards t_n, doStep(t, t_n - t); an early return records the point (t_e, x,
 *                 stuck) and, if stuck, offers the sample at t_e (its impulse set in Event Mode
 *                 there); at t_n the grid point is recorded and offered. The early return's
 *                 lastSuccessfulTime t_e is judged first (the early-return rule, early_return()):
 *                 t < t_e < t_n, or t_e = t with eventHandlingNeeded at most
 *                 UNSTICK_MASTER_ZERO_PROGRESS_LIMIT times in a row; anything else fails the run
 *                 with UNSTICK_MASTER_ERR_EARLY_RETURN before the outputs are read.
 *                 The plant's other event outputs follow the event rule in fmu_plant.c
 *                 (plant_step: the event iteration, an event at a full step's end, refused
 *                 terminateSimulation and time events: UNSTICK_MASTER_ERR_EVENT).
 *
 * Times are t_n = n*h, never accumulated. The controller's clock is round(t * 1e6) modulo 2^32
 * (microseconds, half to even, as Python's round). Doubles are compared exactly, as the
 * harness compares them: eq() is IEEE equality written without ==.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmu_plant.h"
#include "unstick/controller.h"

/* IEEE a == b (false for NaN, true for -0 and +0), spelled so that -Wfloat-equal stays on. */
static int eq(const double a, const double b) { return (a <= b) && (a >= b); }

/* Finite (not NaN, not +-inf); isfinite() itself trips -Wconversion in some C runtimes' math.h. */
static int is_finite(const double v) { return (v >= -DBL_MAX) && (v <= DBL_MAX); }

/* ---- the outcome of one run, point by point (unstick.sweep.outcome._Tally) ------------------ */

typedef struct {
    double r;            /* the set-point */
    double band;         /* the convergence band */
    double delivered;    /* the impulse handed to the plant before the coming point */
    double last_t;       /* the time of the last recorded point (an impulse answers it) */
    double prev_x;
    int prev_stuck;
    int have_xi;         /* a stuck position seen */
    double xi;           /* the last stuck position */
    double max_ratio;
    int in_band;         /* the current stay in the band started at `entered` */
    double entered;
    double x;
    int stuck;
    unstick_master_row_t *row;
    const unstick_master_trace_t *trace;
    size_t run;          /* the run's index, for the trace */
} tally_t;

static void trace_put(const tally_t *T, double *column, int64_t k, double value)
{
    if (T->trace != NULL && column != NULL && k >= 0 && (size_t)k < T->trace->capacity)
        column[T->run * T->trace->capacity + (size_t)k] = value;
}

/* The band: from when on every recorded point lies within it (result.in_band). */
static void band(tally_t *T, const double t, const double x)
{
    if (fabs(x - T->r) <= T->band) {
        if (!T->in_band) {
            T->in_band = 1;
            T->entered = t;
        }
    } else {
        T->in_band = 0;
    }
}

static void tally_initial(tally_t *T, const double x, const int stuck)
{
    T->x = x;
    T->prev_x = x;
    T->prev_stuck = 0; /* the initial point never starts an episode */
    T->stuck = stuck;
    T->last_t = 0.0;
    band(T, 0.0, x);
}

/* A stuck episode starts at x: the contraction ratio to the previous one (result.py). */
static void stuck_at(tally_t *T, const double x)
{
    unstick_master_row_t *const row = T->row;
    if (T->have_xi && !eq(T->xi, T->r)) {
        const double ratio = fabs(x - T->r) / fabs(T->xi - T->r);
        if (!(ratio <= row->max_ratio)) /* replaces the initial NaN */
            row->max_ratio = ratio;
    }
    T->xi = x;
    T->have_xi = 1;
    trace_put(T, T->trace != NULL ? T->trace->stuck_positions : NULL, row->stuck_positions, x);
    row->stuck_positions += 1;
}

/* A recorded point (a grid point, or an event instant): result.starts_episode, the band. */
static void tally_point(tally_t *T, const double t, const double x, const int stuck)
{
    const double delivered = T->delivered;
    const int kicked = !eq(delivered, 0.0);
    T->delivered = 0.0;
    if (kicked)
        T->row->impulses += 1;
    if (stuck && (kicked || !eq(x, T->prev_x) || !T->prev_stuck))
        stuck_at(T, x);
    T->prev_stuck = stuck;
    T->prev_x = x;
    T->x = x;
    T->stuck = stuck;
    T->last_t = t;
    band(T, t, x);
}

/* The impulse p handed to the plant before the coming point (answering the last one). */
static int deliver(unstick_master_t *m, tally_t *T, const double p)
{
    const int rc = plant_impulse(m, p);
    if (rc != UNSTICK_MASTER_OK)
        return rc;
    trace_put(T, T->trace != NULL ? T->trace->impulse_times : NULL, T->row->impulses, T->last_t);
    trace_put(T, T->trace != NULL ? T->trace->impulse_values : NULL, T->row->impulses, p);
    T->delivered = p;
    return UNSTICK_MASTER_OK;
}

/* ---- the controller and the actuator (the `sil` backend) ----------------------------------- */

typedef struct {
    unstick_params_t params;
    unstick_state_t state;
    double max_impulse;
} sil_t;

/* The answer to the sample (t, x, stuck): *pending = the impulse to deliver before the next
 * step (0.0: none, or refused by the actuator and counted). */
static int exchange(sil_t *S, tally_t *T, const double t, const double x, const int stuck,
                    double *pending)
{
    const double us = t * 1e6;
    double r;
    unstick_decision_t d;
    double p;
    if (!is_finite(us))
        return UNSTICK_MASTER_ERR_TIME;
    r = fmod(nearbyint(us), 4294967296.0); /* round(t * 1e6) % 2**32, exactly */
    if (r < 0.0)
        r += 4294967296.0;
    (void)unstick_step(&S->state, &S->params, (uint32_t)r, x, stuck != 0, &d);
    p = d.fire ? d.impulse : 0.0;
    *pending = 0.0;
    if (eq(p, 0.0))
        return UNSTICK_MASTER_OK; /* no news */
    if (is_finite(p) && fabs(p) <= S->max_impulse)
        *pending = p; /* actuator.accepts */
    else
        T->row->refused += 1;
    return UNSTICK_MASTER_OK;
}

/* ---- the early-return rule (docs/spec.md §7; unstick.cosim.parts.refuse_early_return) ------- */

/* The early return from t towards t_n at last (lastSuccessfulTime; event: eventHandlingNeeded)
 * after *zero accepted early returns in a row at t: inside (t, t_n) it resets *zero, at t itself
 * with event it counts one more while *zero < UNSTICK_MASTER_ZERO_PROGRESS_LIMIT; anything else is
 * UNSTICK_MASTER_ERR_EARLY_RETURN with a message naming the FMU (its binary's name: the model
 * identifier), the step and the value. */
static int early_return(unstick_master_t *m, const double t, const double t_n, const double last,
                        const int event, int *zero)
{
    char a[32], b[32], c[32], why[128];
    const char *name;
    int len;
    if (t < last && last < t_n) {
        *zero = 0;
        return UNSTICK_MASTER_OK;
    }
    if (eq(last, t) && event && *zero < UNSTICK_MASTER_ZERO_PROGRESS_LIMIT) {
        *zero += 1;
        return UNSTICK_MASTER_OK;
    }
    if (!is_finite(last))
        (void)snprintf(why, sizeof why, "not a finite time");
    else if (last < t)
        (void)snprintf(why, sizeof why, "before the step's start: time would run backwards");
    else if (eq(last, t) && !event)
        (void)snprintf(why, sizeof why, "no progress, and no eventHandlingNeeded");
    else if (eq(last, t))
        (void)snprintf(why, sizeof why,
                       "no progress again (%d early returns in a row at this time, %d accepted)",
                       *zero + 1, UNSTICK_MASTER_ZERO_PROGRESS_LIMIT);
    else
        (void)snprintf(why, sizeof why, "at or beyond the step's end: an early return ends "
                                        "before it");
    name = master_fmu_name(m, &len);
    return master_say(m, UNSTICK_MASTER_ERR_EARLY_RETURN,
                      "fmi3DoStep of %.*s from t=%s towards %s returned early with "
                      "lastSuccessfulTime=%s: %s (the early-return rule of docs/spec.md)",
                      len, name, master_time_text(a, sizeof a, t),
                      master_time_text(b, sizeof b, t_n), master_time_text(c, sizeof c, last), why);
}

/* ---- the loops ----------------------------------------------------------------------------- */

#define TRY(expr)                                                                                 \
    do {                                                                                          \
        const int rc_ = (expr);                                                                   \
        if (rc_ != UNSTICK_MASTER_OK)                                                             \
            return rc_;                                                                           \
    } while (0)

/* lockstep_steps: steps 1..n_steps of the sampled loop. */
static int sampled(unstick_master_t *m, sil_t *S, tally_t *T, const double h,
                   const int64_t n_steps)
{
    double pending = 0.0;
    int64_t n;
    for (n = 1; n <= n_steps; ++n) {
        double x, t_reached;
        int stuck, early, event;
        const double t = (double)n * h;
        if (!eq(pending, 0.0)) {
            TRY(deliver(m, T, pending));
            pending = 0.0;
        }
        TRY(plant_step(m, (double)(n - 1) * h, h, &early, &event, &t_reached));
        T->row->do_steps += 1;
        TRY(plant_sample(m, &x, &stuck));
        tally_point(T, t, x, stuck);
        TRY(exchange(S, T, t, x, stuck, &pending));
    }
    return UNSTICK_MASTER_OK;
}

/* event_steps: grid steps 1..n_steps of the event-driven loop. */
static int events(unstick_master_t *m, sil_t *S, tally_t *T, const double h,
                  const int64_t n_steps)
{
    double pending = 0.0, t = 0.0;
    int64_t n = 1;
    int zero = 0; /* accepted early returns in a row at the step's own start */
    while (n <= n_steps) {
        double x, t_reached;
        int stuck, early, event;
        const double t_n = (double)n * h;
        if (!eq(pending, 0.0)) {
            TRY(deliver(m, T, pending));
            pending = 0.0;
        }
        TRY(plant_step(m, t, t_n - t, &early, &event, &t_reached));
        T->row->do_steps += 1;
        if (early)
            TRY(early_return(m, t, t_n, t_reached, event, &zero));
        else
            zero = 0;
        TRY(plant_sample(m, &x, &stuck));
        if (early) {
            t = t_reached;
            T->row->event_points += 1;
            tally_point(T, t, x, stuck);
            if (!stuck)
                continue; /* breakaway, reversal, crossing x0: recorded, not offered */
        } else {
            t = t_n;
            tally_point(T, t, x, stuck);
            n += 1;
        }
        TRY(exchange(S, T, t, x, stuck, &pending));
    }
    return UNSTICK_MASTER_OK;
}

/* ---- one run ------------------------------------------------------------------------------- */

static int controller_of(sil_t *S, const unstick_master_runs_t *runs, const size_t i)
{
    size_t j;
    (void)unstick_params_default(&S->params);
    for (j = 0; j < runs->n_controller; ++j) {
        const int rc =
            unstick_params_set(&S->params, (unstick_param_id_t)runs->controller_ids[j],
                               runs->controller[i * runs->n_controller + j]);
        if (rc != UNSTICK_OK)
            return rc;
    }
    return unstick_init(&S->state, &S->params);
}

static int run_one(unstick_master_t *m, const unstick_master_runs_t *runs, const size_t i,
                   unstick_master_row_t *row, const unstick_master_trace_t *trace)
{
    sil_t S;
    tally_t T;
    double x;
    int stuck, rc;
    const double h = runs->step[i];
    const int64_t n_steps = runs->n_steps[i];
    memset(row, 0, sizeof *row);
    row->max_ratio = (double)NAN;
    row->time_to_band = (double)NAN;
    /* the controller first, as a run session checks its parameters before it opens anything */
    rc = controller_of(&S, runs, i);
    if (rc != UNSTICK_OK)
        return master_say(m, rc, "run %lu: the controller core refused its parameters (%d)",
                          (unsigned long)i, rc);
    S.max_impulse = runs->max_impulse[i];
    if (!(is_finite(h) && h > 0.0) || n_steps < 1)
        return master_say(m, UNSTICK_MASTER_ERR_ARG, "run %lu: step %.17g, %lld steps",
                          (unsigned long)i, h, (long long)n_steps);
    memset(&T, 0, sizeof T);
    T.r = runs->setpoint[i];
    T.band = runs->band[i];
    T.row = row;
    T.trace = trace;
    T.run = i;
    rc = plant_start(m, runs->n_params, runs->param_vrs,
                     runs->n_params ? &runs->params[i * runs->n_params] : NULL, runs->u[i],
                     runs->w[i]);
    if (rc == UNSTICK_MASTER_OK)
        rc = plant_sample(m, &x, &stuck);
    if (rc == UNSTICK_MASTER_OK) {
        tally_initial(&T, x, stuck);
        rc = (m->loop == UNSTICK_MASTER_EVENTS) ? events(m, &S, &T, h, n_steps)
                                                : sampled(m, &S, &T, h, n_steps);
    }
    if (rc == UNSTICK_MASTER_OK)
        rc = plant_final(m, &row->final_v, &row->stick_events);
    if (rc != UNSTICK_MASTER_OK) {
        if (rc == UNSTICK_MASTER_ERR_TIME)
            (void)master_say(m, rc, "run %lu: a controller time stamp beyond the double range",
                             (unsigned long)i);
        plant_discard(m); /* after a failed call only reset and free are allowed: start afresh */
        return rc;
    }
    row->final_x = T.x;
    row->final_error = fabs(T.x - T.r);
    row->converged = (T.stuck && fabs(T.x - T.r) <= T.band) ? 1 : 0;
    if (T.in_band)
        row->time_to_band = T.entered;
    return UNSTICK_MASTER_OK;
}

/* ---- the API ------------------------------------------------------------------------------- */

static int copy_string(unstick_master_t *m, char *dst, const char *src, const char *what)
{
    const size_t n = strlen(src);
    if (n >= UNSTICK_MASTER_STRING_MAX)
        return master_say(m, UNSTICK_MASTER_ERR_ARG, "%s: longer than %d characters", what,
                          UNSTICK_MASTER_STRING_MAX - 1);
    memcpy(dst, src, n + 1);
    return UNSTICK_MASTER_OK;
}

int unstick_master_open(unstick_master_t *master, const unstick_master_spec_t *spec)
{
    unstick_master_t *const m = master;
    if (m == NULL)
        return UNSTICK_MASTER_ERR_NULL;
    memset(m, 0, sizeof *m);
    if (spec == NULL || spec->library == NULL || spec->token == NULL ||
        spec->resources == NULL || spec->instance_name == NULL)
        return master_say(m, UNSTICK_MASTER_ERR_NULL, "unstick_master_open: a NULL argument");
    if (spec->fmi_version != 2 && spec->fmi_version != 3)
        return master_say(m, UNSTICK_MASTER_ERR_ARG, "FMI version %d: expected 2 or 3",
                          spec->fmi_version);
    if (spec->loop != UNSTICK_MASTER_SAMPLED && spec->loop != UNSTICK_MASTER_EVENTS)
        return master_say(m, UNSTICK_MASTER_ERR_ARG, "loop %d: expected %d (sampled) or %d "
                          "(event-driven)", spec->loop, UNSTICK_MASTER_SAMPLED,
                          UNSTICK_MASTER_EVENTS);
    if (spec->loop == UNSTICK_MASTER_EVENTS && spec->fmi_version != 3)
        return master_say(m, UNSTICK_MASTER_ERR_ARG,
                          "the event-driven loop needs FMI 3.0 (Event Mode, early return)");
    if (spec->instance_name[0] == '\0')
        return master_say(m, UNSTICK_MASTER_ERR_ARG, "an empty instance name");
    if (copy_string(m, m->library_path, spec->library, "library") != UNSTICK_MASTER_OK ||
        copy_string(m, m->token, spec->token, "token") != UNSTICK_MASTER_OK ||
        copy_string(m, m->resources, spec->resources, "resources") != UNSTICK_MASTER_OK ||
        copy_string(m, m->instance_name, spec->instance_name, "instance name") !=
            UNSTICK_MASTER_OK)
        return UNSTICK_MASTER_ERR_ARG;
    m->fmi_version = spec->fmi_version;
    m->loop = spec->loop;
    m->vrs = spec->vrs;
    return plant_open(m, spec);
}

long unstick_master_run(unstick_master_t *master, const unstick_master_runs_t *runs,
                        unstick_master_row_t *rows, const unstick_master_trace_t *trace)
{
    unstick_master_t *const m = master;
    long failed = 0;
    size_t i;
    if (m == NULL)
        return UNSTICK_MASTER_ERR_NULL;
    if (runs == NULL || rows == NULL)
        return master_say(m, UNSTICK_MASTER_ERR_NULL, "unstick_master_run: a NULL argument");
    if (m->library == NULL)
        return master_say(m, UNSTICK_MASTER_ERR_CLOSED, "unstick_master_run: not open");
    if (runs->n_runs > 0 &&
        (runs->u == NULL || runs->w == NULL || runs->max_impulse == NULL || runs->step == NULL ||
         runs->n_steps == NULL || runs->setpoint == NULL || runs->band == NULL ||
         (runs->n_params > 0 && (runs->param_vrs == NULL || runs->params == NULL)) ||
         (runs->n_controller > 0 && (runs->controller_ids == NULL || runs->controller == NULL))))
        return master_say(m, UNSTICK_MASTER_ERR_NULL, "unstick_master_run: a NULL column");
    if (runs->n_controller > (size_t)UNSTICK_PARAM_COUNT)
        return master_say(m, UNSTICK_MASTER_ERR_ARG, "%lu controller fields, at most %d",
                          (unsigned long)runs->n_controller, (int)UNSTICK_PARAM_COUNT);
    if (trace != NULL && trace->capacity > 0 &&
        (trace->impulse_times == NULL || trace->impulse_values == NULL ||
         trace->stuck_positions == NULL))
        return master_say(m, UNSTICK_MASTER_ERR_NULL, "unstick_master_run: a NULL trace column");
    for (i = 0; i < runs->n_runs; ++i) {
        const int rc = run_one(m, runs, i, &rows[i], trace);
        rows[i].status = rc;
        if (rc != UNSTICK_MASTER_OK)
            failed += 1;
    }
    return failed;
}

const char *unstick_master_message(const unstick_master_t *master)
{
    return (master != NULL) ? master->message : "";
}

void unstick_master_close(unstick_master_t *master)
{
    if (master == NULL)
        return;
    plant_close(master);
}
