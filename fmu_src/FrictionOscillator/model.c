/*
 * FrictionOscillator: the model's variables, their validation, initialization and the
 * communication step. The motion itself is the stick-slip solver's (stick_slip.h); this unit turns
 * its events into log lines through the FMI glue (fmu_model.h) and into the glue's event hook.
 */
#include <float.h>
#include <stddef.h>
#include <stdio.h>
#include <math.h>
#include <string.h>

#include "fmu_model.h"

/* ------------------------------------------------------------------------------------------ */
/* Variables: the table of variables.def                                                        */
/* ------------------------------------------------------------------------------------------ */

#define FO_NONE ((double)NAN)
#define FO_FEEDTHROUGH 1
#define FO_FMI3_ONLY 2
#define FO_INTERMEDIATE 4

enum {
    CAUS_parameter,
    CAUS_calculatedParameter,
    CAUS_input,
    CAUS_output,
    CAUS_local,
    CAUS_independent
};
enum { TYPE_Real, TYPE_Integer, TYPE_Boolean };

typedef struct {
    const char *name;
    unsigned vr;
    int causality, type;
    double start, min, max; /* FO_NONE (NaN): none */
    int flags;              /* FO_* */
} VarInfo;

static const VarInfo variables[] = {
#define FO_VAR(id, name, vr, causality, variability, initial, type, unit, start, min, max, flags, \
               text)                                                                           \
    {name, vr, CAUS_##causality, TYPE_##type, start, min, max, flags},
#include "variables.def"
#undef FO_VAR
};
#define N_VARIABLES (sizeof variables / sizeof variables[0])

static const VarInfo *var_info(unsigned vr)
{
    size_t i;
    for (i = 0; i < N_VARIABLES; ++i)
        if (variables[i].vr == vr)
            return &variables[i];
    return NULL;
}

static const char *var_name(unsigned vr)
{
    const VarInfo *v = var_info(vr);
    return (v != NULL) ? v->name : "?";
}

const char *model_variable_name(unsigned vr) { return var_name(vr); }

int model_is_intermediate(unsigned vr)
{
    const VarInfo *v = var_info(vr);
    return v != NULL && (v->flags & FO_INTERMEDIATE) != 0;
}

/* Where a Real parameter or input value is stored in Model (-1: nowhere, e.g. an output or
 * the calculated alpha_s). */
static long real_offset(unsigned vr)
{
    switch (vr) {
    case VR_M: return (long)offsetof(Model, par.m);
    case VR_K: return (long)offsetof(Model, par.k);
    case VR_ALPHA: return (long)offsetof(Model, par.alpha);
    case VR_ALPHA_S_EXCESS: return (long)offsetof(Model, alpha_s_excess);
    case VR_B: return (long)offsetof(Model, par.b);
    case VR_X0: return (long)offsetof(Model, par.x0);
    case VR_D: return (long)offsetof(Model, par.D);
    case VR_X_START: return (long)offsetof(Model, x_start);
    case VR_V_START: return (long)offsetof(Model, v_start);
    case VR_W_AMPLITUDE: return (long)offsetof(Model, par.w_amplitude);
    case VR_W_OMEGA: return (long)offsetof(Model, par.w_omega);
    case VR_W_PHASE: return (long)offsetof(Model, par.w_phase);
    case VR_U: return (long)offsetof(Model, in.u.value);
    case VR_W: return (long)offsetof(Model, in.w.value);
    case VR_IMPULSE: return (long)offsetof(Model, impulse);
    default: return -1;
    }
}

static double *real_store(Model *m, unsigned vr)
{
    const long off = real_offset(vr);
    return (off < 0) ? NULL : (double *)(void *)((char *)m + off);
}

static const double *real_load(const Model *m, unsigned vr)
{
    const long off = real_offset(vr);
    return (off < 0) ? NULL : (const double *)(const void *)((const char *)m + off);
}

void model_defaults(Model *m)
{
    size_t i;
    memset(m, 0, sizeof *m);
    for (i = 0; i < N_VARIABLES; ++i) {
        const VarInfo *v = &variables[i];
        double *store = (v->type == TYPE_Real) ? real_store(m, v->vr) : NULL;
        if (store != NULL && !isnan(v->start))
            *store = v->start;
    }
    m->impulse_seq = (int)var_info(VR_IMPULSE_SEQ)->start;
    m->last_seq = m->impulse_seq;
}

double model_time(const Model *m) { return m->ss.time; }

void model_set_start_time(Model *m, double t0) { m->ss.time = t0; }

/* The static (breakaway) level: a calculated parameter, never set on its own. */
static double alpha_s_of(const Model *m) { return m->par.alpha + m->alpha_s_excess; }

/* Declared range of a parameter, the only single-variable constraint (NULL: admissible). */
static const char *param_violation(const VarInfo *v, double value, char *buf, size_t size)
{
    if (!isfinite(value))
        return "must be finite";
    if (!isnan(v->min) && !(value >= v->min)) {
        if (v->min == FO_POSITIVE)
            return "must be > 0"; /* min = the smallest positive double */
        snprintf(buf, size, "must be >= %g", v->min);
        return buf;
    }
    if (!isnan(v->max) && !(value <= v->max)) {
        snprintf(buf, size, "must be <= %g", v->max);
        return buf;
    }
    return NULL;
}

static int check_parameters(const Model *m, const char *fn, FmuEnv *env);
static int check_parameter_values(const Model *m, const char *fn, FmuEnv *env);
static int check_derived(const Model *m, const char *fn, FmuEnv *env);
static const char *output_overflow(const Model *m);
static void initial_state(Model *m, double t0, FmuEnv *env);
static void start_segment(Model *m, double t, double x, double v, FmuEnv *env);

/*
 * The model whose mode the outputs stuck, mode, friction and stick_events report now:
 * - in initialization mode (not yet initialized) these are InitialUnknowns, computed from the
 *   current parameters and inputs exactly as fmiXExitInitializationMode will (into *tmp; NULL
 *   with an error logged when a parameter is not admissible);
 * - at a communication point where u or w were set since the last doStep, the stick/slip
 *   decision is made again with the new inputs (direct feedthrough), exactly as the next doStep
 *   starts (into *tmp); a pending impulse is not applied (it acts at the start of that doStep);
 * - otherwise the model itself.
 */
static const Model *output_view(const Model *m, Model *tmp, const char *fn, FmuEnv *env)
{
    if (!m->initialized) {
        if (check_parameters(m, fn, env) != FMU_OK)
            return NULL;
        *tmp = *m;
        initial_state(tmp, m->ss.time, NULL);
        return tmp;
    }
    if (m->inputs_dirty && isfinite(ss_forcing_at(&m->in, m->ss.time))) {
        *tmp = *m;
        ss_inputs_changed(&tmp->ss, &tmp->par, &tmp->in, NULL);
        tmp->inputs_dirty = 0;
        return tmp;
    }
    return m;
}

/* Friction force acting now: slipping -alpha*sign(v); stuck: the static force balancing F. */
static double friction_now(const Model *md) { return md->initialized ? ss_friction(&md->ss, &md->par) : 0.0; }

int model_get_real(const Model *m, unsigned vr, double *value, const char *fn, FmuEnv *env)
{
    if (vr == VR_X) { /* the output every importer reads (before the switch's table) */
        *value = m->initialized ? m->ss.x : m->x_start;
        return FMU_OK;
    }
    switch (vr) {
    case VR_V: *value = m->initialized ? m->ss.v : m->v_start; break;
    case VR_ALPHA_S: *value = alpha_s_of(m); break;
    case VR_FRICTION: {
        Model tmp;
        const Model *now = output_view(m, &tmp, fn, env);
        if (now == NULL)
            return FMU_ERROR;
        *value = friction_now(now);
        break;
    }
    case VR_ENERGY:
        *value = m->initialized ? ss_energy(&m->par, m->ss.x, m->ss.v)
                                : ss_energy(&m->par, m->x_start, m->v_start);
        break;
    default: {
        const double *store = real_load(m, vr);
        if (store == NULL) {
            fmu_log(env, FMU_LOG_ERROR, "%s: unknown value reference %u", fn, vr);
            return FMU_ERROR;
        }
        *value = *store;
    }
    }
    return FMU_OK;
}

int model_get_integer(const Model *m, unsigned vr, int *value, const char *fn, FmuEnv *env)
{
    Model tmp;
    const Model *now = m;
    if (vr == VR_MODE || vr == VR_STICK_EVENTS) {
        now = output_view(m, &tmp, fn, env);
        if (now == NULL)
            return FMU_ERROR;
    }
    switch (vr) {
    case VR_IMPULSE_SEQ: *value = m->impulse_seq; break;
    case VR_MODE: *value = now->ss.mode; break;
    case VR_IMPULSES_APPLIED: *value = m->impulses_applied; break;
    case VR_STICK_EVENTS: *value = now->ss.stick_events; break;
    case VR_SOLVER_EVALUATIONS: *value = m->solver_evaluations; break;
    default:
        fmu_log(env, FMU_LOG_ERROR, "%s: unknown value reference %u", fn, vr);
        return FMU_ERROR;
    }
    return FMU_OK;
}

int model_get_boolean(const Model *m, unsigned vr, int *value, const char *fn, FmuEnv *env)
{
    if (vr != VR_STUCK) {
        fmu_log(env, FMU_LOG_ERROR, "%s: unknown value reference %u", fn, vr);
        return FMU_ERROR;
    }
    {
        Model tmp;
        const Model *now = output_view(m, &tmp, fn, env);
        if (now == NULL)
            return FMU_ERROR;
        *value = (now->ss.mode == SS_MODE_STUCK) ? 1 : 0;
    }
    return FMU_OK;
}

/*
 * A new input value at the communication point now: a straight line through it, with the slope
 * set at this same communication point (der_fresh), else none. Value and derivative may so come
 * in either order; a value alone clears the slope of an earlier step.
 */
static void input_set(SsLine *in, int der_fresh, double value, double now, int *dirty)
{
    const double der = der_fresh ? in->der : 0.0;
    if (value != in->value || der != in->der || (der != 0.0 && in->t_anchor != now)) {
        in->value = value;
        in->der = der;
        in->t_anchor = now;
        *dirty = 1;
    }
}

int model_set_real(Model *m, unsigned vr, double value, FmuPhase phase, const char *fn,
                   FmuEnv *env)
{
    const VarInfo *v = var_info(vr);
    double *store = real_store(m, vr);
    if (vr == VR_ALPHA_S) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: alpha_s is a calculated parameter (alpha + alpha_s_excess) and "
                "cannot be set: set alpha_s_excess = %g - alpha instead", fn, value);
        return FMU_ERROR;
    }
    if (v == NULL || store == NULL) {
        fmu_log(env, FMU_LOG_ERROR, "%s: value reference %u (%s) is not settable", fn, vr,
                var_name(vr));
        return FMU_ERROR;
    }
    if (v->causality == CAUS_parameter) {
        char buf[64];
        const char *why;
        if (phase == FMU_PHASE_STEPPING) {
            fmu_log(env, FMU_LOG_ERROR,
                    "%s: parameter %s (fixed) cannot be set after initialization", fn, v->name);
            return FMU_ERROR;
        }
        why = param_violation(v, value, buf, sizeof buf);
        if (why != NULL) {
            fmu_log(env, FMU_LOG_ERROR, "%s: invalid parameter %s = %g: %s", fn, v->name, value,
                    why);
            return FMU_ERROR;
        }
    }
    if (vr == VR_U)
        input_set(&m->in.u, m->u_der_fresh, value, m->ss.time, &m->inputs_dirty);
    else if (vr == VR_W)
        input_set(&m->in.w, m->w_der_fresh, value, m->ss.time, &m->inputs_dirty);
    else
        *store = value;
    return FMU_OK;
}

int model_set_integer(Model *m, unsigned vr, int value, FmuPhase phase, const char *fn,
                      FmuEnv *env)
{
    (void)phase;
    if (vr != VR_IMPULSE_SEQ) {
        fmu_log(env, FMU_LOG_ERROR, "%s: value reference %u (%s) is not settable", fn, vr,
                var_name(vr));
        return FMU_ERROR;
    }
    m->impulse_seq = value;
    return FMU_OK;
}

int model_set_boolean(Model *m, unsigned vr, int value, FmuPhase phase, const char *fn,
                      FmuEnv *env)
{
    (void)m;
    (void)value;
    (void)phase;
    fmu_log(env, FMU_LOG_ERROR, "%s: value reference %u (%s) is not settable", fn, vr,
            var_name(vr));
    return FMU_ERROR;
}

int model_set_input_derivative(Model *m, unsigned vr, int order, double value, const char *fn,
                               FmuEnv *env)
{
    SsLine *in;
    int *fresh;
    if (vr == VR_U) {
        in = &m->in.u;
        fresh = &m->u_der_fresh;
    } else if (vr == VR_W) {
        in = &m->in.w;
        fresh = &m->w_der_fresh;
    } else {
        fmu_log(env, FMU_LOG_ERROR, "%s: value reference %u (%s) is not a continuous input", fn,
                vr, var_name(vr));
        return FMU_ERROR;
    }
    if (order != 1) {
        fmu_log(env, FMU_LOG_ERROR, "%s: order %d for %s not supported (only 1)", fn, order,
                var_name(vr));
        return FMU_ERROR;
    }
    /* the straight line passes through the input's current value, from now on */
    in->value = in->value + in->der * (m->ss.time - in->t_anchor);
    in->t_anchor = m->ss.time;
    in->der = value;
    *fresh = 1;
    m->inputs_dirty = 1;
    return FMU_OK;
}

/* Every parameter and input admissible? Logs the first violation (naming the variable). */
static int check_parameters(const Model *m, const char *fn, FmuEnv *env)
{
    if (check_parameter_values(m, fn, env) != FMU_OK)
        return FMU_ERROR;
    if (!isfinite(m->in.u.value) || !isfinite(m->in.w.value) || !isfinite(m->in.u.der) ||
        !isfinite(m->in.w.der)) {
        fmu_log(env, FMU_LOG_ERROR, "%s: non-finite input %s", fn,
                isfinite(m->in.u.value + m->in.u.der) ? "w" : "u");
        return FMU_ERROR;
    }
    return FMU_OK;
}

static int check_parameter_values(const Model *m, const char *fn, FmuEnv *env)
{
    size_t i;
    for (i = 0; i < N_VARIABLES; ++i) {
        const VarInfo *v = &variables[i];
        double value = 0.0;
        char buf[64];
        const char *why;
        if (v->causality != CAUS_parameter)
            continue;
        model_get_real(m, v->vr, &value, fn, env);
        why = param_violation(v, value, buf, sizeof buf);
        if (why != NULL) {
            fmu_log(env, FMU_LOG_ERROR, "%s: invalid parameter %s = %g: %s", fn, v->name, value,
                    why);
            return FMU_ERROR;
        }
    }
    return check_derived(m, fn, env);
}

/*
 * Combinations of parameters, each finite alone, whose derived quantities overflow: the solver's
 * rates (sqrt(k/m), b/(2m) and its square, the discriminant of the characteristic equation), the
 * distance x_start - x0, the static threshold at x0, the initial forces, acceleration and energy.
 */
static int check_derived(const Model *m, const char *fn, FmuEnv *env)
{
    const SsParams *p = &m->par;
    const double wn2 = p->k / p->m, gam = p->b / (2.0 * p->m), d = m->x_start - p->x0;
    const double spring = p->k * d;
    const double force = alpha_s_of(m) + p->D + fabs(p->w_amplitude) + fabs(spring);
    const double energy = 0.5 * p->m * m->v_start * m->v_start + 0.5 * spring * d + p->D * fabs(d);
    if (!isfinite(wn2)) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: invalid parameters k = %g, m = %g: k/m overflows (sqrt(k/m) must be finite)",
                fn, p->k, p->m);
        return FMU_ERROR;
    }
    if (!isfinite(gam * gam) || !isfinite((gam - sqrt(wn2)) * (gam + sqrt(wn2)))) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: invalid parameters b = %g, m = %g: b/m overflows (the damping rate b/(2m) "
                "and its square must be finite)", fn, p->b, p->m);
        return FMU_ERROR;
    }
    if (!isfinite(d)) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: invalid parameters x_start = %g, x0 = %g: x_start - x0 overflows", fn,
                m->x_start, p->x0);
        return FMU_ERROR;
    }
    if (!isfinite(alpha_s_of(m) + p->D) || !isfinite(force) || !isfinite(force / p->m)) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: invalid parameters: the forces on the mass overflow (alpha_s + D + "
                "|w_amplitude| + |k*(x_start - x0)| = %g N, over m = %g kg)", fn, force, p->m);
        return FMU_ERROR;
    }
    if (!isfinite(energy)) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: invalid parameters: the initial energy 0.5*m*v_start^2 + "
                "0.5*k*(x_start - x0)^2 + D*|x_start - x0| overflows (m = %g, k = %g, D = %g, "
                "x_start - x0 = %g, v_start = %g)", fn, p->m, p->k, p->D, d, m->v_start);
        return FMU_ERROR;
    }
    return FMU_OK;
}

/*
 * A real output that is not finite (NULL: all are), in the order x, v, friction, energy: no output
 * leaves a step or initialization non-finite with fmiXOK. Each is tested as model_get_real
 * computes it, without the getter's dispatch: x and v are the state's; friction slipping is
 * -alpha*mode, finite for every admissible alpha, so only a stuck mass's balancing force is
 * computed; energy is arithmetic on x and v.
 */
static const char *output_overflow(const Model *m)
{
    if (!isfinite(m->ss.x))
        return "the position x is not finite";
    if (!isfinite(m->ss.v))
        return "the velocity v is not finite";
    if (m->ss.mode == SS_MODE_STUCK && !isfinite(ss_friction(&m->ss, &m->par)))
        return "the friction output overflows";
    if (!isfinite(ss_energy(&m->par, m->ss.x, m->ss.v)))
        return "the energy output overflows";
    return NULL;
}

/* The initial state at t0 from checked parameters and the inputs at t0. */
static void initial_state(Model *m, double t0, FmuEnv *env)
{
    m->par.alpha_s = alpha_s_of(m);
    m->ss.time = t0;
    m->in.u.t_anchor = t0;
    m->in.w.t_anchor = t0;
    m->ss.x = m->x_start;
    m->ss.v = m->v_start;
    m->ss.mode = SS_MODE_NONE; /* entering stick now counts as a stick event */
    start_segment(m, t0, m->ss.x, m->ss.v, env);
    m->inputs_dirty = 0;
    m->initialized = 1;
}

static int is_flag(int f) { return f == 0 || f == 1; }

int model_check_state(const Model *m, FmuPhase phase, const char *fn, FmuEnv *env)
{
    const char *why = NULL;
    if (!is_flag(m->initialized) || !is_flag(m->u_der_fresh) || !is_flag(m->w_der_fresh) ||
        !is_flag(m->inputs_dirty) ||
        !is_flag(m->ss.ev.valid))
        why = "a flag is neither 0 nor 1";
    else if (m->initialized != (phase == FMU_PHASE_STEPPING))
        why = "initialized flag contradicts the FMI state saved with it";
    else if (m->initialized) {
        if (check_parameter_values(m, fn, env) != FMU_OK)
            why = "parameters not admissible";
        else if (m->ss.mode < -1 || m->ss.mode > 1 || m->ss.sigma < -1 || m->ss.sigma > 1)
            why = "mode or sgn(x - x0) out of range";
        else if (!isfinite(m->ss.time) || !isfinite(m->ss.x) || !isfinite(m->ss.v) ||
                 !isfinite(m->ss.t_seg) || !isfinite(m->ss.x_seg) || !isfinite(m->ss.v_seg) ||
                 !isfinite(m->ss.f0) || !isfinite(m->ss.f1))
            why = "non-finite state";
        else if (m->impulses_applied < 0 || m->ss.stick_events < 0)
            why = "negative counter";
        else if (!m->inputs_dirty && (!isfinite(m->in.u.value) || !isfinite(m->in.u.der) ||
                                      !isfinite(m->in.w.value) || !isfinite(m->in.w.der)))
            why = "non-finite inputs marked as used by a step";
        else if (!is_flag(m->ss.tail))
            why = "a flag is neither 0 nor 1";
        else if (m->ss.tail &&
                 (!(m->par.D > 0.0) || m->ss.mode == SS_MODE_STUCK || m->ss.x != m->par.x0 ||
                  m->ss.x_seg != m->par.x0 || !(m->ss.t_tail >= m->ss.time) ||
                  !isfinite(m->ss.t_tail) || !isfinite(m->ss.v_tail)))
            why = "a Zeno tail that contradicts the state saved with it";
        else if (!is_flag(m->ss.seg_valid) || !ss_cache_consistent(&m->ss, &m->par))
            why = "a segment cache that contradicts the state saved with it";
        else /* after the cache check: a stuck mass's friction is computed from the cache */
            why = output_overflow(m); /* as initialization and every step that moves end */
    }
    if (why != NULL) {
        fmu_log(env, FMU_LOG_ERROR, "%s: FMU state rejected: %s", fn, why);
        return FMU_ERROR;
    }
    return FMU_OK;
}

int model_initialize(Model *m, double t0, const char *fn, FmuEnv *env)
{
    Model trial;
    const char *why;
    if (check_parameters(m, fn, env) != FMU_OK)
        return FMU_ERROR;
    trial = *m;
    initial_state(&trial, t0, env);
    why = output_overflow(&trial);
    if (why != NULL) {
        fmu_log(env, FMU_LOG_ERROR, "%s: %s in the initial state", fn, why);
        return FMU_ERROR;
    }
    *m = trial;
    return FMU_OK;
}

/* Why a step could not be resolved, in one log line naming the cause. */
static void log_step_failure(int rc, const SsDiagnostics *d, double t, double h, const char *fn,
                             FmuEnv *env)
{
    if (rc == SS_ERR_TOO_MANY_EVENTS)
        fmu_log(env, FMU_LOG_ERROR,
                "%s: more than %d friction events in one step (at t=%.17g); "
                "use a shorter communication step", fn, SS_MAX_EVENTS_PER_STEP, d->t_error);
    else if (rc == SS_ERR_EVALUATIONS)
        fmu_log(env, FMU_LOG_ERROR,
                "%s: event search exceeded %ld evaluations in the step [%.17g, %.17g] "
                "(reached t=%.17g; fastest rate of the motion %g 1/s, sampled every 0.5/rate); "
                "use a shorter communication step", fn, SS_MAX_EVALUATIONS, t, t + h, d->t_error,
                d->rate);
    else if (rc == SS_ERR_RESOLUTION)
        fmu_log(env, FMU_LOG_ERROR,
                "%s: the motion cannot be resolved in double time at t=%.17g: its "
                "fastest rate %g 1/s needs sub-intervals of %g s, below the time resolution "
                "there (check w_omega, k/m and b/m)", fn, d->t_error, d->rate, 0.5 / d->rate);
    else
        fmu_log(env, FMU_LOG_ERROR, "%s: solver error %d at t=%.17g", fn, rc, d->t_error);
}

/* Events of the solver: log lines, and the glue's hook for events inside a step. */
typedef struct {
    FmuEnv *env;
    FmuEventHook hook; /* NULL: never stop */
    void *hook_ctx;
} EventRelay;

static int relay_event(void *ctx, const SsEvent *e)
{
    const EventRelay *r = (const EventRelay *)ctx;
    switch (e->kind) {
    case SS_EVENT_MODE:
        fmu_log(r->env, FMU_LOG_EVENTS, "t=%.17g: %s at x=%.17g (v=%.17g)", e->t,
                ss_mode_name(e->mode), e->x, e->v);
        break;
    case SS_EVENT_BREAKAWAY:
        fmu_log(r->env, FMU_LOG_EVENTS, "t=%.17g: breakaway, |F|=%.17g > %.17g", e->t, e->force,
                e->threshold);
        break;
    case SS_EVENT_CROSSING:
        fmu_log(r->env, FMU_LOG_EVENTS, "t=%.17g: crossing x0 with v=%.17g", e->t, e->v);
        break;
    case SS_EVENT_ZENO:
        fmu_log(r->env, FMU_LOG_EVENTS, "t=%.17g: excursions about x0 below time resolution",
                e->t);
        break;
    case SS_EVENT_ZENO_TAIL:
        fmu_log(r->env, FMU_LOG_EVENTS,
                "t=%.17g: excursions about x0 below position resolution: their tail summed in "
                "closed form, ends at t=%.17g", e->t, e->t_end);
        break;
    }
    return (r->hook != NULL) ? r->hook(r->hook_ctx, e->t) : 0;
}

/* Where the solver's events go outside a step: log lines only (a mode change at a communication
 * point is not passed to the hook: the importer knows that instant). */
static void quiet_sink(EventRelay *relay, SsEventSink *sink, FmuEnv *env)
{
    relay->env = env;
    relay->hook = NULL;
    relay->hook_ctx = NULL;
    sink->fn = relay_event;
    sink->ctx = relay;
}

/* Start a segment at (t, x, v), logging a mode change. */
static void start_segment(Model *m, double t, double x, double v, FmuEnv *env)
{
    EventRelay relay;
    SsEventSink sink;
    quiet_sink(&relay, &sink, env);
    ss_start_segment(&m->ss, &m->par, &m->in, t, x, v, &sink);
}

/* The inputs changed at the current time: the segment restarts there (a Zeno tail goes on). */
static void inputs_changed(Model *m, FmuEnv *env)
{
    EventRelay relay;
    SsEventSink sink;
    quiet_sink(&relay, &sink, env);
    ss_inputs_changed(&m->ss, &m->par, &m->in, &sink);
}

/* What a step changes: kept to undo a step that fails (the solver's state is undefined then), with
 * the diagnostic solver_evaluations as model_do_step decides, all but the solver's
 * segment cache (its bytes up to seg_valid, the last but one member; the undo clears the cache,
 * which is rebuilt when it is needed). */
typedef struct {
    unsigned char ss[offsetof(SsState, seg_valid)];
    int u_der_fresh, w_der_fresh, inputs_dirty, last_seq, impulses_applied;
    int solver_evaluations; /* set by model_do_step after the solver ran */
} StepUndo;

static void step_undo_save(StepUndo *u, const Model *m)
{
    memcpy(u->ss, &m->ss, sizeof u->ss);
    u->u_der_fresh = m->u_der_fresh;
    u->w_der_fresh = m->w_der_fresh;
    u->inputs_dirty = m->inputs_dirty;
    u->last_seq = m->last_seq;
    u->impulses_applied = m->impulses_applied;
}

static void step_undo(Model *m, const StepUndo *u)
{
    memcpy(&m->ss, u->ss, sizeof u->ss);
    m->ss.seg_valid = 0;
    m->u_der_fresh = u->u_der_fresh;
    m->w_der_fresh = u->w_der_fresh;
    m->inputs_dirty = u->inputs_dirty;
    m->last_seq = u->last_seq;
    m->impulses_applied = u->impulses_applied;
    m->solver_evaluations = u->solver_evaluations;
}

int model_quiet_step(Model *m, double t, double h)
{
    const double tend = t + h;
    if (m->impulse_seq != m->last_seq || m->inputs_dirty)
        return 0; /* an impulse to deliver, or inputs to take in */
    if (m->ss.mode == SS_MODE_STUCK) {
        /* a stuck mass under a constant force: the step moves the time only (the solver's
         * breakaway check); its outputs are unchanged (each finite: every state is, see
         * model_check_state) */
        if (!ss_hold_if_stuck(&m->ss, &m->par, t, tend))
            return 0;
        m->solver_evaluations = 0;
    } else {
        /* a slip on without events, x, v and the energy finite (the outputs of a slipping mass
         * but -alpha*mode, see output_overflow), else model_do_step's error */
        if (!ss_quiet_slip(&m->ss, &m->par, t, tend))
            return 0;
        m->solver_evaluations = 1; /* the one evaluation ss_advance counts for it */
    }
    m->u_der_fresh = m->w_der_fresh = 0;
    return 1;
}

int model_do_step(Model *m, double t, double h, FmuEventHook hook, void *ctx, double *t_end,
                  const char *fn, FmuEnv *env)
{
    const double tend = t + h;
    double p = 0.0;
    int deliver = (m->impulse_seq != m->last_seq), rc;
    StepUndo undo;
    EventRelay relay;
    SsEventSink sink;
    SsDiagnostics diag;
    const char *why;
    /* inputs unchanged since the last step were finite then (model_check_state holds a set FMU
     * state to that too) */
    if (m->inputs_dirty && (!isfinite(m->in.u.value) || !isfinite(m->in.u.der))) {
        fmu_log(env, FMU_LOG_ERROR, "%s: input u is not finite (u=%g, du/dt=%g)", fn,
                m->in.u.value, m->in.u.der);
        return FMU_ERROR;
    }
    if (m->inputs_dirty && (!isfinite(m->in.w.value) || !isfinite(m->in.w.der))) {
        fmu_log(env, FMU_LOG_ERROR, "%s: input w is not finite (w=%g, dw/dt=%g)", fn,
                m->in.w.value, m->in.w.der);
        return FMU_ERROR;
    }
    if (deliver) {
        p = m->impulse;
        if (!isfinite(p) || !isfinite(m->ss.v + p / m->par.m)) {
            fmu_log(env, FMU_LOG_ERROR, "%s: input impulse is not finite (impulse=%g)", fn, p);
            return FMU_ERROR;
        }
    }
    step_undo_save(&undo, m);
    m->u_der_fresh = m->w_der_fresh = 0; /* the next communication point starts afresh */
    m->ss.time = t; /* the importer's communication point (checked by the glue to be the model time) */
    if (deliver) {
        double v = m->ss.v + p / m->par.m;
        m->last_seq = m->impulse_seq;
        m->impulses_applied++;
        fmu_log(env, FMU_LOG_EVENTS, "t=%.17g: impulse %.17g N*s (seq %d), v: %.17g -> %.17g", t,
                p, m->impulse_seq, m->ss.v, v);
        m->ss.v = v;
        start_segment(m, t, m->ss.x, v, env);
        m->inputs_dirty = 0;
    } else if (m->inputs_dirty) {
        inputs_changed(m, env);
        m->inputs_dirty = 0;
    }
    relay.env = env;
    relay.hook = hook;
    relay.hook_ctx = ctx;
    sink.fn = relay_event;
    sink.ctx = &relay;
    diag.evaluations = 0;
    rc = ss_advance(&m->ss, &m->par, &m->in, tend, &sink, &diag);
    /* the diagnostic: this step's cost, also of a step that fails, where without a hook (FMI 2.0)
     * it tells what the failed step cost; with one (FMI 3.0, whose glue restored a copy of the
     * whole model before) it stays the last successful step's (step_undo) */
    undo.solver_evaluations = (hook == NULL) ? (int)diag.evaluations : m->solver_evaluations;
    m->solver_evaluations = (int)diag.evaluations; /* <= max */
    if (rc < 0) {
        log_step_failure(rc, &diag, t, h, fn, env);
        step_undo(m, &undo);
        return FMU_ERROR;
    }
    /* a slipping mass's outputs are x, v, -alpha*mode and the energy: finite with x, v and the
     * energy (output_overflow, inline); a stuck one's friction is output_overflow's to test */
    why = (m->ss.mode != SS_MODE_STUCK && isfinite(m->ss.x) && isfinite(m->ss.v) &&
           isfinite(ss_energy(&m->par, m->ss.x, m->ss.v)))
              ? NULL
              : output_overflow(m);
    if (why != NULL) {
        fmu_log(env, FMU_LOG_ERROR, "%s: %s at t=%.17g", fn, why, m->ss.time);
        step_undo(m, &undo);
        return FMU_ERROR;
    }
    if (t_end != NULL)
        *t_end = m->ss.time;
    return FMU_OK;
}

/* The friction mode is switched inside the solver at the event time and an impulse set in Event
 * Mode acts at the start of the next step: nothing is left to commit at the instant. */
int model_update_discrete_states(Model *m, const char *fn, FmuEnv *env)
{
    (void)m;
    (void)fn;
    (void)env;
    return FMU_OK;
}
