/*
 * UnstickController: the controller core as a model of the shared FMI glue (fmu_model.h). The law
 * and the state machine are the core's (unstick_step), the parameters its table
 * (unstick/param_table.h): nothing of either is written here. See model.h for the timing.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "fmu_model.h"
#include "unstick/param_table.h"
#include "unstick/param_text.h"

/* Kinds of the table's fields. */
enum { KIND_REAL = 0, KIND_U32 = 1, KIND_BOOL = 2 };

/* One parameter: its kind, its declared bounds (NaN: none) and where it lives in the struct. */
typedef struct {
    int kind;
    double min, max;
    size_t offset;
} Param;

static const Param params[UNSTICK_PARAM_COUNT] = {
#define ROW(ID, field, kind, dflt, min, max, unit, text)                                        \
    {KIND_##kind, UNSTICK_DECL_MIN_##min, UNSTICK_DECL_MAX_##max, offsetof(unstick_params_t, field)},
    UNSTICK_PARAM_TABLE(ROW)
#undef ROW
};

/* The parameter of a value reference (its id), or NULL. */
static const Param *param_of(unsigned vr)
{
    return (vr < (unsigned)UNSTICK_PARAM_COUNT) ? &params[vr] : NULL;
}

static float *real_field(Model *m, const Param *p)
{
    return (float *)(void *)((char *)&m->par + p->offset);
}
static uint32_t *u32_field(Model *m, const Param *p)
{
    return (uint32_t *)(void *)((char *)&m->par + p->offset);
}
static bool *bool_field(Model *m, const Param *p)
{
    return (bool *)(void *)((char *)&m->par + p->offset);
}
static double real_value(const Model *m, const Param *p)
{
    return (double)*(const float *)(const void *)((const char *)&m->par + p->offset);
}
static double u32_value(const Model *m, const Param *p)
{
    return (double)*(const uint32_t *)(const void *)((const char *)&m->par + p->offset);
}
static int bool_value(const Model *m, const Param *p)
{
    return *(const bool *)(const void *)((const char *)&m->par + p->offset) ? 1 : 0;
}

static const char *const kind_names[] = {"Real", "Integer", "Boolean"};

const char *model_variable_name(unsigned vr)
{
    const char *name = unstick_param_name((int)vr);
    if (vr < (unsigned)UNSTICK_PARAM_COUNT && name != NULL)
        return name;
    switch (vr) {
#define UC_VAR(id, name, vr, ...) \
    case vr: return name;
#include "variables.def"
#undef UC_VAR
    default: return "?";
    }
}

int model_is_intermediate(unsigned vr)
{
    (void)vr;
    return 0; /* no intermediate update: a step has no events inside */
}

/* The names of the core's error codes, from the core's own identifiers: a parameter's is
 * UNSTICK_ERR_<ID> of its row in the core's table (unstick/param_table.h), the others the
 * macros of unstick/controller.h, spelled once each by the preprocessor (a name that is not
 * the core's does not compile). */
static const char *const param_code_names[UNSTICK_PARAM_COUNT] = {
#define ROW(ID, field, kind, dflt, min, max, unit, text) "UNSTICK_ERR_" #ID,
    UNSTICK_PARAM_TABLE(ROW)
#undef ROW
};

#define CODE_NAME(code) \
    case code: return #code

static const char *code_name(int code)
{
    const int id = UNSTICK_ERR_PARAM_BASE - code;
    if (id >= 0 && id < (int)UNSTICK_PARAM_COUNT)
        return param_code_names[id];
    switch (code) {
    CODE_NAME(UNSTICK_OK);
    CODE_NAME(UNSTICK_ERR_NOT_READY);
    CODE_NAME(UNSTICK_ERR_SAMPLE);
    CODE_NAME(UNSTICK_ERR_TIME);
    CODE_NAME(UNSTICK_ERR_STILL_STUCK);
    CODE_NAME(UNSTICK_ERR_NO_IMPULSE);
    CODE_NAME(UNSTICK_ERR_PARAM_ID);
    CODE_NAME(UNSTICK_ERR_NULL);
    default: return "an error code unknown to this FMU";
    }
}

/* The value of parameter id as a double, for messages. */
static double param_value(const Model *m, int id)
{
    const Param *p = &params[id];
    return (p->kind == KIND_REAL) ? real_value(m, p)
           : (p->kind == KIND_U32) ? u32_value(m, p)
                                   : (double)bool_value(m, p);
}

/* "invalid parameter NAME = VALUE: UNSTICK_ERR_NAME (code), WHY" as fn's error. */
static int refuse_param(FmuEnv *env, const char *fn, int id, double value, const char *why)
{
    fmu_log(env, FMU_LOG_ERROR,
            "%s: invalid parameter %s = %.17g: the controller core's %s (%d), %s", fn,
            unstick_param_name(id), value, code_name(UNSTICK_ERR_PARAM(id)), UNSTICK_ERR_PARAM(id),
            why);
    return FMU_ERROR;
}

/* Alone, a parameter must lie in its declared [min, max] (the widest the core's checks admit;
 * false for NaN); the combinations are the core's at initialization. */
static int in_declared_range(const Param *p, double value)
{
    return !(value < p->min) && !(value > p->max) && !isnan(value);
}

static int settable(const Model *m, unsigned vr, FmuPhase phase, const char *fn, FmuEnv *env)
{
    (void)m;
    if (phase == FMU_PHASE_STEPPING && param_of(vr) != NULL) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: %s is a fixed parameter: set it before the initialization ends", fn,
                model_variable_name(vr));
        return 0;
    }
    return 1;
}

static int wrong_type(unsigned vr, const char *type, const char *fn, FmuEnv *env)
{
    const Param *p = param_of(vr);
    const char *is = (p != NULL) ? kind_names[p->kind]
                     : (vr == VR_X || vr == VR_IMPULSE || vr == VR_TIME) ? "Real"
                     : (vr == VR_STUCK) ? "Boolean"
                     : (vr == VR_IMPULSE_SEQ || vr == VR_STATE || vr == VR_ERROR) ? "Integer"
                                                                                  : NULL;
    if (is == NULL)
        fmu_log(env, FMU_LOG_ERROR, "%s: unknown value reference %u", fn, vr);
    else
        fmu_log(env, FMU_LOG_ERROR, "%s: %s (value reference %u) is not a %s variable but %s",
                fn, model_variable_name(vr), vr, type, is);
    return FMU_ERROR;
}

/* ----------------------------------------------------------------------------------------- */

void model_defaults(Model *m)
{
    memset(m, 0, sizeof *m);
    (void)unstick_params_default(&m->par);
}

void model_set_start_time(Model *m, double t0)
{
    m->time = t0;
}

double model_time(const Model *m)
{
    return m->time;
}

/* The core's time of a communication point: t in microseconds, rounded, modulo 2^32 (the core
 * compares time stamps wrap-safely). fmod is exact. */
static uint32_t time_us(double t)
{
    double us = fmod(floor(t * 1e6 + 0.5), 4294967296.0);
    if (us < 0.0)
        us += 4294967296.0;
    return (uint32_t)us;
}

/* The decision on the sample set now, from the core's state before it (initialized from the
 * parameters when the model is not yet). */
static void decide(const Model *m, unstick_state_t *core, unstick_decision_t *d)
{
    if (!m->initialized)
        (void)unstick_init(core, &m->par);
    (void)unstick_step(core, &m->par, time_us(m->time), unstick_real_of(m->x), m->stuck != 0, d);
}

/* The outputs now: once an input was set at this communication point, the decision on it (not
 * committed); otherwise those the last doStep committed. */
typedef struct {
    double impulse;
    int impulse_seq, state, error;
} Outputs;

static Outputs outputs(const Model *m)
{
    Outputs o;
    o.impulse = m->impulse;
    o.impulse_seq = m->impulse_seq;
    o.state = m->state;
    o.error = m->error;
    if (m->fresh) {
        unstick_state_t core = m->core;
        unstick_decision_t d;
        decide(m, &core, &d);
        if (d.fire) {
            o.impulse = (double)d.impulse;
            o.impulse_seq = m->impulse_seq + 1;
        }
        o.state = d.state;
        o.error = d.error;
    }
    return o;
}

/* The core's verdict on the parameter set, as fn's error naming the field and the code. */
static int check_params(const Model *m, const char *fn, FmuEnv *env)
{
    const int rc = unstick_params_validate(&m->par);
    const int id = UNSTICK_ERR_PARAM_BASE - rc;
    if (rc == UNSTICK_OK)
        return FMU_OK;
    if (id >= 0 && id < (int)UNSTICK_PARAM_COUNT)
        return refuse_param(env, fn, id, param_value(m, id),
                            "refused by unstick_params_validate (unstick/controller.h)");
    fmu_log(env, FMU_LOG_ERROR, "%s: the controller core refused the parameters: %s (%d)", fn,
            code_name(rc), rc);
    return FMU_ERROR;
}

/* Before the initialization ends the outputs are computed from the parameters, as
 * model_initialize will: with a set the core refuses there is no decision to show (fmu_model.h),
 * so reading one is fn's error naming the field, as the end of the initialization would be. */
static int outputs_defined(const Model *m, const char *fn, FmuEnv *env)
{
    return m->initialized ? FMU_OK : check_params(m, fn, env);
}

int model_get_real(const Model *m, unsigned vr, double *value, const char *fn, FmuEnv *env)
{
    const Param *p = param_of(vr);
    if (p != NULL && p->kind == KIND_REAL)
        *value = real_value(m, p);
    else if (vr == VR_X)
        *value = m->x;
    else if (vr == VR_IMPULSE) {
        if (outputs_defined(m, fn, env) != FMU_OK)
            return FMU_ERROR;
        *value = outputs(m).impulse;
    } else
        return wrong_type(vr, "Real", fn, env);
    return FMU_OK;
}

int model_get_integer(const Model *m, unsigned vr, int *value, const char *fn, FmuEnv *env)
{
    const Param *p = param_of(vr);
    if (p != NULL && p->kind == KIND_U32)
        *value = (int)u32_value(m, p);
    else if (vr == VR_IMPULSE_SEQ || vr == VR_STATE || vr == VR_ERROR) {
        Outputs o;
        if (outputs_defined(m, fn, env) != FMU_OK)
            return FMU_ERROR;
        o = outputs(m);
        *value = (vr == VR_IMPULSE_SEQ) ? o.impulse_seq : (vr == VR_STATE) ? o.state : o.error;
    } else
        return wrong_type(vr, "Integer", fn, env);
    return FMU_OK;
}

int model_get_boolean(const Model *m, unsigned vr, int *value, const char *fn, FmuEnv *env)
{
    const Param *p = param_of(vr);
    if (p != NULL && p->kind == KIND_BOOL)
        *value = bool_value(m, p);
    else if (vr == VR_STUCK)
        *value = m->stuck;
    else
        return wrong_type(vr, "Boolean", fn, env);
    return FMU_OK;
}

int model_set_real(Model *m, unsigned vr, double value, FmuPhase phase, const char *fn,
                   FmuEnv *env)
{
    const Param *p = param_of(vr);
    if (!settable(m, vr, phase, fn, env))
        return FMU_ERROR;
    if (p != NULL && p->kind == KIND_REAL) {
        if (!in_declared_range(p, value))
            return refuse_param(env, fn, (int)vr, value, "outside its declared range");
        *real_field(m, p) = unstick_real_of(value);
    } else if (vr == VR_X) {
        if (!isfinite(value)) {
            fmu_log(env, FMU_LOG_ERROR, "%s: input x = %g is not finite", fn, value);
            return FMU_ERROR;
        }
        m->x = value;
        m->fresh = 1;
    } else {
        return wrong_type(vr, "Real", fn, env);
    }
    return FMU_OK;
}

int model_set_integer(Model *m, unsigned vr, int value, FmuPhase phase, const char *fn,
                      FmuEnv *env)
{
    const Param *p = param_of(vr);
    if (!settable(m, vr, phase, fn, env))
        return FMU_ERROR;
    if (p == NULL || p->kind != KIND_U32)
        return wrong_type(vr, "Integer", fn, env);
    if (!in_declared_range(p, (double)value))
        return refuse_param(env, fn, (int)vr, (double)value, "outside its declared range");
    *u32_field(m, p) = (uint32_t)value;
    return FMU_OK;
}

int model_set_boolean(Model *m, unsigned vr, int value, FmuPhase phase, const char *fn,
                      FmuEnv *env)
{
    const Param *p = param_of(vr);
    if (!settable(m, vr, phase, fn, env))
        return FMU_ERROR;
    if (p != NULL && p->kind == KIND_BOOL) {
        *bool_field(m, p) = (value != 0);
    } else if (vr == VR_STUCK) {
        m->stuck = (value != 0);
        m->fresh = 1;
    } else {
        return wrong_type(vr, "Boolean", fn, env);
    }
    return FMU_OK;
}

int model_set_input_derivative(Model *m, unsigned vr, int order, double value, const char *fn,
                               FmuEnv *env)
{
    (void)m;
    (void)order;
    (void)value;
    fmu_log(env, FMU_LOG_ERROR,
            "%s: %s: the controller samples its inputs (canInterpolateInputs = false)", fn,
            model_variable_name(vr));
    return FMU_ERROR;
}

int model_initialize(Model *m, double t0, const char *fn, FmuEnv *env)
{
    if (check_params(m, fn, env) != FMU_OK)
        return FMU_ERROR; /* nothing changed: the parameters can be corrected */
    (void)unstick_init(&m->core, &m->par);
    m->time = t0;
    m->impulse = 0.0;
    m->impulse_seq = 0;
    m->state = (int)UNSTICK_STATE_IDLE;
    m->error = UNSTICK_OK;
    m->sampled = 0;
    m->initialized = 1;
    return FMU_OK;
}

int model_check_state(const Model *m, FmuPhase phase, const char *fn, FmuEnv *env)
{
    (void)phase;
    if (!isfinite(m->time) || !isfinite(m->x) || (m->stuck != 0 && m->stuck != 1) ||
        (m->fresh != 0 && m->fresh != 1) || (m->sampled != 0 && m->sampled != 1) ||
        (m->initialized != 0 && m->initialized != 1) ||
        m->state < 0 || m->state > (int)UNSTICK_STATE_FAULT || !isfinite(m->impulse)) {
        fmu_log(env, FMU_LOG_ERROR, "%s: the FMU state is not one of this controller's", fn);
        return FMU_ERROR;
    }
    if (m->initialized && check_params(m, fn, env) != FMU_OK)
        return FMU_ERROR;
    return FMU_OK;
}

/* The longest communication step: the core takes samples at most 2^31 - 1 us apart. */
#define MAX_STEP_S ((double)UNSTICK_INTERVAL_MAX_US * 1e-6)

/* Commit the decision on the sample held now (x, stuck at m->time) to the core and the
 * outputs, logging what it did. */
static void commit_sample(Model *m, FmuEnv *env)
{
    unstick_decision_t d;
    const double t = m->time;
    decide(m, &m->core, &d);
    if (d.fire) {
        m->impulse = (double)d.impulse;
        m->impulse_seq += 1;
        fmu_log(env, FMU_LOG_EVENTS, "t=%.17g: fired impulse %.9g N.s at x=%.9g m (impulse_seq %d)",
                t, m->impulse, m->x, m->impulse_seq);
    }
    if (d.state != m->state && d.state == (uint8_t)UNSTICK_STATE_FAULT)
        fmu_log(env, FMU_LOG_EVENTS, "t=%.17g: fault: the core's %s (%d)", t,
                code_name((int)d.error), (int)d.error);
    if (d.error == UNSTICK_ERR_SAMPLE || d.error == UNSTICK_ERR_TIME)
        fmu_log(env, FMU_LOG_WARNING, "t=%.17g: sample x=%g ignored by the core (%s, %d)", t,
                m->x, code_name((int)d.error), (int)d.error);
    m->state = d.state;
    m->error = d.error;
    m->fresh = 0;
    m->sampled = 1;
}

int model_update_discrete_states(Model *m, const char *fn, FmuEnv *env)
{
    (void)fn;
    if (m->fresh || !m->sampled)
        commit_sample(m, env);
    return FMU_OK;
}

int model_quiet_step(Model *m, double t, double h)
{
    /* every step takes the sample at t (and checks h against the core's clock): model_do_step */
    (void)m;
    (void)t;
    (void)h;
    return 0;
}

int model_do_step(Model *m, double t, double h, FmuEventHook hook, void *ctx, double *t_end,
                  const char *fn, FmuEnv *env)
{
    (void)hook; /* no events inside a step */
    (void)ctx;
    if (!(h <= MAX_STEP_S)) {
        fmu_log(env, FMU_LOG_ERROR,
                "%s: communicationStepSize = %g s: the controller core takes samples at most "
                "2^31 - 1 us (%.6f s) apart",
                fn, h, MAX_STEP_S);
        return FMU_ERROR;
    }
    m->time = t;
    if (m->fresh || !m->sampled) /* the sample at t, unless Event Mode committed it */
        commit_sample(m, env);
    m->time = t + h;
    m->sampled = 0;
    if (t_end != NULL)
        *t_end = m->time;
    return FMU_OK;
}
