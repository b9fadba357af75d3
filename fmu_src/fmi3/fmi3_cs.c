/*
 * FMI 3.0 Co-Simulation glue: the fmi3 functions over the instance core shared with FMI 2.0
 * (fmu_src/common/fmu_glue.h: logging, calling-sequence checks, FMU-state blob), with the allowed
 * states of every function in one table (MASK_fmi3...).
 *
 * Capabilities (fmu_src/fmi3/modelDescription.xml): Event Mode, intermediate update and early
 * return. The model reports every friction mode switch inside a step (stick, breakaway, reversal,
 * crossing x0) through an event hook at the event time; this glue maps it onto the standard:
 *   - with an intermediateUpdate callback, the FMU calls it at each such time t_e in Intermediate
 *     Update Mode (intermediateStepFinished = true, canReturnEarly = earlyReturnAllowed). The
 *     outputs are intermediate variables (intermediateUpdate = "true"): those the importer named
 *     in requiredIntermediateVariables may be got there (intermediateVariableGetAllowed), with
 *     their values at t_e; none may be set. If the importer requests an early return,
 *     fmi3DoStep returns at max(earlyReturnTime, t_e) (the FMU cannot go back before t_e) with
 *     earlyReturn = true and lastSuccessfulTime = that time exactly, the state consistent there;
 *   - without a callback but with earlyReturnAllowed, it returns early at every mode switch of
 *     its own accord (mightReturnEarlyFromDoStep);
 *   - with eventModeUsed, an early return *at an event* sets eventHandlingNeeded (FMI 3.0 §4.2.1:
 *     "an event was encountered by the FMU at lastSuccessfulTime"; not so at a later requested
 *     time): the importer may then enter Event Mode, set the discrete inputs (impulse,
 *     impulse_seq) at that instant, call fmi3UpdateDiscreteStates (nothing further to update)
 *     and go back to Step Mode.
 * FMI 3.0 has no input derivatives (fmi3SetInputDerivatives of the drafts was dropped): u and w
 * are held constant over a step, as in FMI 2.0 without fmi2SetRealInputDerivatives.
 * Mode switches at the communication point itself (an impulse taking a stuck mass into slip)
 * were visible to the importer before the step and never stop it, so a step always advances.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_glue.h"

/* States of the FMI 3.0 Co-Simulation state machine (FMI 3.0 §4.2), one bit each; distinct
 * from the FMI 2.0 bits, so that an FMI 2.0 state blob is refused here and vice versa. */
enum {
    ST_INSTANTIATED = 1u << 8,
    ST_INIT = 1u << 9,
    ST_EVENT = 1u << 10,
    ST_STEP = 1u << 11,
    ST_INTERMEDIATE = 1u << 12,
    ST_TERMINATED = 1u << 13
};

#define ST_ANY (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_STEP | ST_INTERMEDIATE | ST_TERMINATED)
#define ST_STATEFUL (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_STEP | ST_TERMINATED)

/* Calling sequence: the states in which each function is allowed (no Configuration Mode: the
 * model has no structural parameters; in Intermediate Update Mode the required intermediate
 * outputs may be got, checked per value reference, and nothing may be set). */
#define MASK_fmi3SetDebugLogging ST_ANY
#define MASK_fmi3EnterInitializationMode ST_INSTANTIATED
#define MASK_fmi3ExitInitializationMode ST_INIT
#define MASK_fmi3EnterEventMode ST_STEP
#define MASK_fmi3Terminate (ST_EVENT | ST_STEP)
#define MASK_fmi3Reset (ST_ANY & ~ST_INTERMEDIATE)
#define MASK_fmi3Get (ST_INIT | ST_EVENT | ST_STEP | ST_INTERMEDIATE | ST_TERMINATED)
#define MASK_fmi3Set (ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_STEP)
#define MASK_fmi3GetFMUState ST_STATEFUL
#define MASK_fmi3SetFMUState ST_STATEFUL
#define MASK_fmi3SerializeFMUState ST_ANY
#define MASK_fmi3UpdateDiscreteStates ST_EVENT
#define MASK_fmi3EnterStepMode ST_EVENT
#define MASK_fmi3DoStep ST_STEP
#define MASK_fmi3GetNumberOfVariableDependencies ST_ANY

#define BAD_STATE(inst, fn, mask) FMU_BAD_STATE(&(inst)->env, fn, mask)

/* VR_TIME: the independent variable time, declared by FMI 3.0 only (variables.def); its value is
 * the glue's, not the model's. */

/* Most requiredIntermediateVariables an instance keeps (each output once, and more). */
#define MAX_REQUIRED 64

typedef struct {
    FmuEnv env; /* first: an FmuEnv * is an Instance * */
    fmi3InstanceEnvironment instance_environment;
    fmi3LogMessageCallback log_message;
    fmi3IntermediateUpdateCallback intermediate_update;
    int event_mode_used;
    int early_return_allowed;
    fmi3ValueReference *required; /* requiredIntermediateVariables (its own block: the instance
                                   * stays small enough for the allocators' small-block caches,
                                   * which leave what fmu_env_release reads after a free alone) */
    size_t n_required;
    /* the step in progress */
    double step_start;  /* its communication point: mode switches there never stop the step */
    double return_at;   /* requested early-return time later than the event, or NAN */
} Instance;

static void emit(FmuEnv *env, FmuStatusClass status, const char *category, const char *message)
{
    const Instance *inst = (const Instance *)env;
    const fmi3Status st = (status == FMU_STATUS_ERROR)     ? fmi3Error
                          : (status == FMU_STATUS_WARNING) ? fmi3Warning
                                                           : fmi3OK;
    if (inst->log_message != NULL)
        inst->log_message(inst->instance_environment, st, category, message);
}

static void *mem_alloc(FmuEnv *env, size_t n)
{
    (void)env;
    return calloc(1, n);
}

static void mem_free(FmuEnv *env, void *p)
{
    (void)env;
    free(p);
}

static FmuPhase phase_of(unsigned state)
{
    return (state == ST_INSTANTIATED) ? FMU_PHASE_INSTANTIATED
           : (state == ST_INIT)       ? FMU_PHASE_INITIALIZATION
                                      : FMU_PHASE_STEPPING;
}

static fmi3Status status_of(int rc) { return (rc == FMU_OK) ? fmi3OK : fmi3Error; }

/* ----------------------------------------------------------------------------------------- */
/* The model's event hook (docs/architecture.md "Model and FMI glue").                          */

/* Called by the model at every mode switch at t_event; non-zero stops the step there. */
static int on_event(void *ctx, double t_event)
{
    Instance *inst = (Instance *)ctx;
    fmi3Boolean requested = fmi3False;
    fmi3Float64 when = t_event;
    const unsigned saved = inst->env.state;
    if (!(t_event > inst->step_start))
        return 0;
    if (inst->intermediate_update == NULL)
        return inst->early_return_allowed; /* of its own accord */
    inst->env.state = ST_INTERMEDIATE;
    inst->intermediate_update(inst->instance_environment, t_event,
                              fmi3False, /* intermediateVariableSetRequested: no such inputs */
                              /* intermediateVariableGetAllowed: the required outputs, at t_event */
                              inst->n_required > 0 ? fmi3True : fmi3False,
                              fmi3True,   /* intermediateStepFinished: state final up to t_event */
                              inst->early_return_allowed ? fmi3True : fmi3False,
                              &requested, &when);
    inst->env.state = saved;
    if (!inst->early_return_allowed || !requested)
        return 0;
    inst->return_at = (isfinite(when) && when > t_event) ? when : NAN;
    return 1;
}

/* ----------------------------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3SetDebugLogging", MASK_fmi3SetDebugLogging))
        return fmi3Error;
    return status_of(fmu_set_debug_logging(&inst->env, "fmi3SetDebugLogging", loggingOn,
                                           nCategories, categories));
}

static void early_error(fmi3LogMessageCallback log, fmi3InstanceEnvironment env, int logging_on,
                        const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void early_error(fmi3LogMessageCallback log, fmi3InstanceEnvironment env, int logging_on,
                        const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    if (log == NULL || !logging_on)
        return;
    va_start(ap, fmt);
    fmu_vformat(buf, sizeof buf, fmt, ap);
    va_end(ap);
    log(env, fmi3Error, "logStatusError", buf);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance *inst;
    (void)resourcePath;
    (void)visible;
    (void)requiredIntermediateVariables;
    if (instanceName == NULL || instanceName[0] == '\0') {
        early_error(logMessage, instanceEnvironment, loggingOn,
                    "fmi3InstantiateCoSimulation: missing instance name");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, MODEL_GUID) != 0) {
        early_error(logMessage, instanceEnvironment, loggingOn,
                    "fmi3InstantiateCoSimulation: wrong instantiationToken %s, expected %s",
                    instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0 &&
        (intermediateUpdate == NULL || requiredIntermediateVariables == NULL ||
         nRequiredIntermediateVariables > MAX_REQUIRED)) {
        early_error(logMessage, instanceEnvironment, loggingOn,
                    "fmi3InstantiateCoSimulation: %lu requiredIntermediateVariables need an "
                    "intermediateUpdate callback and their array (at most %d)",
                    (unsigned long)nRequiredIntermediateVariables, MAX_REQUIRED);
        return NULL;
    }
    {
        size_t i;
        for (i = 0; i < nRequiredIntermediateVariables; ++i) {
            const fmi3ValueReference vr = requiredIntermediateVariables[i];
            if (!model_is_intermediate(vr)) {
                early_error(logMessage, instanceEnvironment, loggingOn,
                            "fmi3InstantiateCoSimulation: requiredIntermediateVariables[%lu] = "
                            "%u (%s) is not a variable with intermediateUpdate = \"true\" (the "
                            "outputs of %s)",
                            (unsigned long)i, vr, model_variable_name(vr), MODEL_IDENTIFIER_STR);
                return NULL;
            }
        }
    }
    inst = (Instance *)calloc(1, sizeof *inst);
    if (inst == NULL)
        return NULL;
    /* FMI 3.0: loggingOn = false allows no logMessage call, errors included */
    fmu_env_init(&inst->env, instanceName, loggingOn, 0, emit);
    inst->env.alloc = mem_alloc;
    inst->env.dealloc = mem_free;
    inst->env.phase_of = phase_of;
    inst->env.stateful = ST_STATEFUL;
    inst->env.state = ST_INSTANTIATED;
    inst->instance_environment = instanceEnvironment;
    inst->log_message = logMessage;
    inst->intermediate_update = intermediateUpdate;
    inst->event_mode_used = eventModeUsed ? 1 : 0;
    inst->early_return_allowed = earlyReturnAllowed ? 1 : 0;
    inst->return_at = NAN;
    if (nRequiredIntermediateVariables > 0) {
        inst->required = (fmi3ValueReference *)calloc(nRequiredIntermediateVariables,
                                                      sizeof requiredIntermediateVariables[0]);
        if (inst->required == NULL) {
            free(inst);
            return NULL;
        }
        memcpy(inst->required, requiredIntermediateVariables,
               nRequiredIntermediateVariables * sizeof requiredIntermediateVariables[0]);
    }
    inst->n_required = nRequiredIntermediateVariables;
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    early_error(logMessage, instanceEnvironment, loggingOn,
                "fmi3InstantiateModelExchange: %s supports Co-Simulation only",
                MODEL_IDENTIFIER_STR);
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    early_error(logMessage, instanceEnvironment, loggingOn,
                "fmi3InstantiateScheduledExecution: %s supports Co-Simulation only",
                MODEL_IDENTIFIER_STR);
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst != NULL && fmu_env_release(&inst->env, "fmi3FreeInstance")) {
        free(inst->required);
        free(inst);
    }
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *inst = (Instance *)instance;
    (void)toleranceDefined;
    (void)tolerance;
    if (inst == NULL ||
        BAD_STATE(inst, "fmi3EnterInitializationMode", MASK_fmi3EnterInitializationMode))
        return fmi3Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "fmi3EnterInitializationMode: invalid startTime %g / stopTime %g", startTime,
                stopTime);
        return fmi3Error;
    }
    inst->env.start_time = startTime;
    inst->env.stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->env.stop_time = stopTime;
    model_set_start_time(&inst->env.model, startTime);
    inst->env.state = ST_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL ||
        BAD_STATE(inst, "fmi3ExitInitializationMode", MASK_fmi3ExitInitializationMode))
        return fmi3Error;
    if (model_initialize(&inst->env.model, inst->env.start_time, "fmi3ExitInitializationMode",
                         &inst->env) != FMU_OK)
        return fmi3Error; /* stays in Initialization Mode: parameters can be corrected */
    inst->env.state = inst->event_mode_used ? ST_EVENT : ST_STEP;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3EnterEventMode", MASK_fmi3EnterEventMode))
        return fmi3Error;
    if (!inst->event_mode_used) {
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "fmi3EnterEventMode: instantiated with eventModeUsed = false");
        return fmi3Error;
    }
    inst->env.state = ST_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3Terminate", MASK_fmi3Terminate))
        return fmi3Error;
    inst->env.state = ST_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3Reset", MASK_fmi3Reset))
        return fmi3Error;
    inst->env.state = ST_INSTANTIATED;
    inst->env.start_time = 0.0;
    inst->env.stop_time_defined = 0;
    model_defaults(&inst->env.model);
    return fmi3OK;
}

/* ----------------------------------------------------------------------------------------- */
/* get / set: Float64 (Real), Int32 (Integer), Boolean; every variable is a scalar             */

static int prologue(Instance *inst, const char *fn, unsigned mask, const fmi3ValueReference vr[],
                    size_t nvr, const void *values, size_t nValues)
{
    if (inst == NULL || BAD_STATE(inst, fn, mask))
        return FMU_ERROR;
    if (FMU_NULL_ARG(&inst->env, fn, "valueReferences", vr, nvr) ||
        FMU_NULL_ARG(&inst->env, fn, "values", values, nValues))
        return FMU_ERROR;
    if (nValues != nvr) {
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "%s: nValues = %lu, expected %lu (all variables are scalars)", fn,
                (unsigned long)nValues, (unsigned long)nvr);
        return FMU_ERROR;
    }
    if (inst->env.state == ST_INTERMEDIATE) { /* FMI 3.0 §2.3.1: only what was required */
        size_t i, j;
        for (i = 0; i < nvr; ++i) {
            for (j = 0; j < inst->n_required && inst->required[j] != vr[i]; ++j)
                ;
            if (j == inst->n_required) {
                fmu_log(&inst->env, FMU_LOG_ERROR,
                        "%s: value reference %u (%s) is not among the requiredIntermediateVariables "
                        "of fmi3InstantiateCoSimulation (Intermediate Update Mode)",
                        fn, vr[i], model_variable_name(vr[i]));
                return FMU_ERROR;
            }
        }
    }
    return FMU_OK;
}

/* prologue's checks, inline for the call that passes them (outside Intermediate Update Mode):
 * a get or set pays no function call for its argument checks; anything else goes to prologue,
 * which logs what is wrong (evaluates its arguments twice) */
#define PROLOGUE(inst, fn, mask, vr, nvr, values, nValues)                                     \
    (((inst) != NULL && ((inst)->env.state & (mask) & ~(unsigned)ST_INTERMEDIATE) != 0u &&       \
      (nValues) == (nvr) && ((nvr) == 0 || ((vr) != NULL && (values) != NULL)))                  \
         ? FMU_OK                                                                                \
         : prologue((inst), (fn), (mask), (vr), (nvr), (values), (nValues)))

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t i;
    if (PROLOGUE(inst, "fmi3GetFloat64", MASK_fmi3Get, valueReferences, nValueReferences, values,
                 nValues) != FMU_OK)
        return fmi3Error;
    for (i = 0; i < nValueReferences; ++i) {
        if (valueReferences[i] == VR_TIME)
            values[i] = model_time(&inst->env.model);
        else if (model_get_real(&inst->env.model, valueReferences[i], &values[i], "fmi3GetFloat64",
                                &inst->env) !=
                 FMU_OK)
            return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t i;
    if (PROLOGUE(inst, "fmi3GetInt32", MASK_fmi3Get, valueReferences, nValueReferences, values,
                 nValues) != FMU_OK)
        return fmi3Error;
    for (i = 0; i < nValueReferences; ++i) {
        int v;
        if (model_get_integer(&inst->env.model, valueReferences[i], &v, "fmi3GetInt32",
                              &inst->env) != FMU_OK)
            return fmi3Error;
        values[i] = v;
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    size_t i;
    if (PROLOGUE(inst, "fmi3GetBoolean", MASK_fmi3Get, valueReferences, nValueReferences, values,
                 nValues) != FMU_OK)
        return fmi3Error;
    for (i = 0; i < nValueReferences; ++i) {
        int v;
        if (model_get_boolean(&inst->env.model, valueReferences[i], &v, "fmi3GetBoolean",
                              &inst->env) != FMU_OK)
            return fmi3Error;
        values[i] = v ? fmi3True : fmi3False;
    }
    return fmi3OK;
}

static int set_time_refused(Instance *inst, const char *fn, fmi3ValueReference vr)
{
    if (vr != VR_TIME)
        return 0;
    fmu_log(&inst->env, FMU_LOG_ERROR, "%s: time (value reference %u) is the independent variable",
            fn, vr);
    return 1;
}

/* Every set is all or nothing: the values go into the model fmu_set_begin gives (a copy when
 * there are several) and are kept by fmu_set_commit once all were taken. */

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    Model staged, *m;
    size_t i;
    if (PROLOGUE(inst, "fmi3SetFloat64", MASK_fmi3Set, valueReferences, nValueReferences, values,
                 nValues) != FMU_OK)
        return fmi3Error;
    m = fmu_set_begin(&inst->env, nValueReferences, &staged);
    for (i = 0; i < nValueReferences; ++i)
        if (set_time_refused(inst, "fmi3SetFloat64", valueReferences[i]) ||
            model_set_real(m, valueReferences[i], values[i], phase_of(inst->env.state),
                           "fmi3SetFloat64", &inst->env) != FMU_OK)
            return fmi3Error;
    fmu_set_commit(&inst->env, m);
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    Model staged, *m;
    size_t i;
    if (PROLOGUE(inst, "fmi3SetInt32", MASK_fmi3Set, valueReferences, nValueReferences, values,
                 nValues) != FMU_OK)
        return fmi3Error;
    m = fmu_set_begin(&inst->env, nValueReferences, &staged);
    for (i = 0; i < nValueReferences; ++i)
        if (model_set_integer(m, valueReferences[i], values[i], phase_of(inst->env.state),
                              "fmi3SetInt32", &inst->env) != FMU_OK)
            return fmi3Error;
    fmu_set_commit(&inst->env, m);
    return fmi3OK;
}

/* An fmi3Boolean's value by its bytes: 1 for those of fmi3True, 0 for those of fmi3False, -1 for
 * any other. C's bool holds no other value, but a caller outside C (ctypes, another language)
 * can pass any byte, which read as a bool would be undefined. */
static int boolean_value(const fmi3Boolean *b)
{
    static const fmi3Boolean yes = fmi3True, no = fmi3False;
    if (memcmp(b, &yes, sizeof yes) == 0)
        return 1;
    return (memcmp(b, &no, sizeof no) == 0) ? 0 : -1;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues)
{
    Instance *inst = (Instance *)instance;
    Model staged, *m;
    size_t i;
    if (PROLOGUE(inst, "fmi3SetBoolean", MASK_fmi3Set, valueReferences, nValueReferences, values,
                 nValues) != FMU_OK)
        return fmi3Error;
    m = fmu_set_begin(&inst->env, nValueReferences, &staged);
    for (i = 0; i < nValueReferences; ++i) {
        const int value = boolean_value(&values[i]);
        if (value < 0) {
            unsigned char first; /* the value as its first byte: all of it where bool is 1 */
            memcpy(&first, &values[i], 1);
            fmu_log(&inst->env, FMU_LOG_ERROR,
                    "fmi3SetBoolean: %s (value reference %u) = %u is neither fmi3True (1) nor "
                    "fmi3False (0)",
                    model_variable_name(valueReferences[i]), valueReferences[i], (unsigned)first);
            return fmi3Error;
        }
        if (model_set_boolean(m, valueReferences[i], value, phase_of(inst->env.state),
                              "fmi3SetBoolean", &inst->env) != FMU_OK)
            return fmi3Error;
    }
    fmu_set_commit(&inst->env, m);
    return fmi3OK;
}

/* Types the model has no variable of: any value reference is refused. */
static fmi3Status no_such_type(fmi3Instance instance, const char *fn, unsigned mask,
                               size_t nValueReferences, const char *type)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, fn, mask))
        return fmi3Error;
    if (nValueReferences > 0) {
        fmu_log(&inst->env, FMU_LOG_ERROR, "%s: the model has no %s variables", fn, type);
        return fmi3Error;
    }
    return fmi3OK;
}

#define NO_GET(T, CT)                                                                          \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference valueReferences[],   \
                          size_t nValueReferences, CT values[], size_t nValues)               \
    {                                                                                          \
        (void)valueReferences;                                                                 \
        (void)values;                                                                          \
        (void)nValues;                                                                         \
        return no_such_type(instance, "fmi3Get" #T, MASK_fmi3Get, nValueReferences, #T);       \
    }
#define NO_SET(T, CT)                                                                          \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference valueReferences[],   \
                          size_t nValueReferences, const CT values[], size_t nValues)         \
    {                                                                                          \
        (void)valueReferences;                                                                 \
        (void)values;                                                                          \
        (void)nValues;                                                                         \
        return no_such_type(instance, "fmi3Set" #T, MASK_fmi3Set, nValueReferences, #T);       \
    }

NO_GET(Float32, fmi3Float32)
NO_GET(Int8, fmi3Int8)
NO_GET(UInt8, fmi3UInt8)
NO_GET(Int16, fmi3Int16)
NO_GET(UInt16, fmi3UInt16)
NO_GET(UInt32, fmi3UInt32)
NO_GET(Int64, fmi3Int64)
NO_GET(UInt64, fmi3UInt64)
NO_GET(String, fmi3String)
NO_SET(Float32, fmi3Float32)
NO_SET(Int8, fmi3Int8)
NO_SET(UInt8, fmi3UInt8)
NO_SET(Int16, fmi3Int16)
NO_SET(UInt16, fmi3UInt16)
NO_SET(UInt32, fmi3UInt32)
NO_SET(Int64, fmi3Int64)
NO_SET(UInt64, fmi3UInt64)
NO_SET(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_such_type(instance, "fmi3GetBinary", MASK_fmi3Get, nValueReferences, "Binary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", MASK_fmi3Set, nValueReferences, "Binary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    (void)valueReferences;
    (void)values;
    return no_such_type(instance, "fmi3GetClock", ST_ANY, nValueReferences, "Clock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    (void)valueReferences;
    (void)values;
    return no_such_type(instance, "fmi3SetClock", ST_ANY, nValueReferences, "Clock");
}

/* ----------------------------------------------------------------------------------------- */
/* Variable dependencies: not provided at run time (declared in modelDescription.xml)          */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    Instance *inst = (Instance *)instance;
    (void)valueReference;
    (void)nDependencies;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "fmi3GetNumberOfVariableDependencies: not provided (see modelDescription.xml)");
    return fmi3Error;
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    Instance *inst = (Instance *)instance;
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "fmi3GetVariableDependencies: not provided (see modelDescription.xml)");
    return fmi3Error;
}

/* ----------------------------------------------------------------------------------------- */
/* FMU state (the blob is shared with FMI 2.0: fmu_glue.c)                                     */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3GetFMUState", MASK_fmi3GetFMUState))
        return fmi3Error;
    return status_of(fmu_state_get(&inst->env, "fmi3GetFMUState", FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3SetFMUState", MASK_fmi3SetFMUState))
        return fmi3Error;
    return status_of(fmu_state_set(&inst->env, "fmi3SetFMUState", FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL)
        return fmi3Error;
    return status_of(fmu_state_free(&inst->env, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3SerializedFMUStateSize", MASK_fmi3SerializeFMUState) ||
        FMU_NULL_ARG(&inst->env, "fmi3SerializedFMUStateSize", "size", size, 1) ||
        FMU_NULL_ARG(&inst->env, "fmi3SerializedFMUStateSize", "FMUState", FMUState, 1))
        return fmi3Error;
    *size = fmu_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3SerializeFMUState", MASK_fmi3SerializeFMUState))
        return fmi3Error;
    return status_of(fmu_state_serialize(&inst->env, "fmi3SerializeFMUState", FMUState,
                                         serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3DeserializeFMUState", MASK_fmi3SerializeFMUState))
        return fmi3Error;
    return status_of(fmu_state_deserialize(&inst->env, "fmi3DeserializeFMUState",
                                           serializedState, size, FMUState));
}

/* ----------------------------------------------------------------------------------------- */
/* Not provided: partial derivatives, Configuration Mode, clocks, Model Exchange, Scheduled    */
/* Execution. Each logs and returns fmi3Error.                                                 */

static fmi3Status not_provided(fmi3Instance instance, const char *fn, const char *why)
{
    Instance *inst = (Instance *)instance;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR, "%s: not provided (%s)", fn, why);
    return fmi3Error;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return not_provided(instance, "fmi3GetDirectionalDerivative",
                        "providesDirectionalDerivatives = false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return not_provided(instance, "fmi3GetAdjointDerivative",
                        "providesAdjointDerivatives = false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3ExitConfigurationMode", "no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)intervals;
    (void)qualifiers;
    return not_provided(instance, "fmi3GetIntervalDecimal", "no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return not_provided(instance, "fmi3GetIntervalFraction", "no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)shifts;
    return not_provided(instance, "fmi3GetShiftDecimal", "no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return not_provided(instance, "fmi3GetShiftFraction", "no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)intervals;
    return not_provided(instance, "fmi3SetIntervalDecimal", "no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return not_provided(instance, "fmi3SetIntervalFraction", "no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)shifts;
    return not_provided(instance, "fmi3SetShiftDecimal", "no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return not_provided(instance, "fmi3SetShiftFraction", "no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EvaluateDiscreteStates",
                        "providesEvaluateDiscreteStates = false");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL ||
        BAD_STATE(inst, "fmi3UpdateDiscreteStates", MASK_fmi3UpdateDiscreteStates))
        return fmi3Error;
    /* The model commits what the instant decided (the controller: its decision on the sample
     * set in Event Mode); nothing is left to iterate on and no time event is scheduled. */
    if (model_update_discrete_states(&inst->env.model, "fmi3UpdateDiscreteStates", &inst->env) !=
        FMU_OK)
        return fmi3Error;
    if (discreteStatesNeedUpdate != NULL)
        *discreteStatesNeedUpdate = fmi3False;
    if (terminateSimulation != NULL)
        *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged != NULL)
        *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged != NULL)
        *valuesOfContinuousStatesChanged = fmi3False;
    if (nextEventTimeDefined != NULL)
        *nextEventTimeDefined = fmi3False;
    if (nextEventTime != NULL)
        *nextEventTime = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EnterContinuousTimeMode", "Co-Simulation only");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return not_provided(instance, "fmi3CompletedIntegratorStep", "Co-Simulation only");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return not_provided(instance, "fmi3SetTime", "Co-Simulation only");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return not_provided(instance, "fmi3SetContinuousStates", "Co-Simulation only");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives;
    (void)nContinuousStates;
    return not_provided(instance, "fmi3GetContinuousStateDerivatives", "Co-Simulation only");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    (void)eventIndicators;
    (void)nEventIndicators;
    return not_provided(instance, "fmi3GetEventIndicators", "Co-Simulation only");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return not_provided(instance, "fmi3GetContinuousStates", "Co-Simulation only");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    (void)nominals;
    (void)nContinuousStates;
    return not_provided(instance, "fmi3GetNominalsOfContinuousStates", "Co-Simulation only");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return not_provided(instance, "fmi3GetNumberOfEventIndicators", "Co-Simulation only");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return not_provided(instance, "fmi3GetNumberOfContinuousStates", "Co-Simulation only");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    return not_provided(instance, "fmi3ActivateModelPartition", "Co-Simulation only");
}

/* ----------------------------------------------------------------------------------------- */
/* Co-Simulation                                                                              */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (inst == NULL || BAD_STATE(inst, "fmi3EnterStepMode", MASK_fmi3EnterStepMode))
        return fmi3Error;
    inst->env.state = ST_STEP;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    return not_provided(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

/*
 * fmi3DoStep's steps from t to t_full: model_do_step to the next event or t_full, and on past an
 * event while the importer asked for a return later than it. FMU_OK with *reached (the model
 * time) and *at_event (1: early return at the event), or FMU_ERROR after a failed model_do_step
 * (which undid itself; earlier steps of the loop stay: the caller restores them).
 */
static int step_loop(Instance *inst, double t, double t_full, double *reached, int *at_event)
{
    FmuEnv *env = &inst->env;
    double t_stop = t_full;
    *at_event = 0;
    for (;;) {
        inst->step_start = t;
        inst->return_at = NAN;
        if (model_do_step(&env->model, t, t_stop - t, on_event, inst, reached, "fmi3DoStep",
                          env) != FMU_OK)
            return FMU_ERROR;
        if (!(*reached < t_stop))
            return FMU_OK; /* reached t_stop: the full step, or the requested early-return time */
        if (!(inst->return_at > *reached)) {
            *at_event = 1; /* early return at the event */
            return FMU_OK;
        }
        t = *reached; /* the importer asked for a return later than the event: go on to it */
        t_stop = fmin(inst->return_at, t_full);
    }
}

/*
 * fmi3DoStep's step that may meet events: step_loop, with the model kept for an early return
 * requested later than an event. The loop goes on past an event only for such a request (through
 * the callback, with early return allowed): only then can a later model_do_step fail after an
 * earlier one succeeded, so only then is the model kept (model_do_step undoes itself). Out of
 * line, so that fmi3DoStep's quiet steps do not set up the copy's stack frame.
 */
static FMU_NOINLINE int step_events(Instance *inst, double t, double t_full, double *reached,
                                    int *at_event)
{
    if (inst->early_return_allowed && inst->intermediate_update != NULL) {
        const Model backup = inst->env.model;
        if (step_loop(inst, t, t_full, reached, at_event) != FMU_OK) {
            inst->env.model = backup; /* state unchanged; the instance stays usable */
            return FMU_ERROR;
        }
        return FMU_OK;
    }
    return step_loop(inst, t, t_full, reached, at_event);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *inst = (Instance *)instance;
    FmuEnv *env;
    double reached;
    int at_event;
    const double t_full = currentCommunicationPoint + communicationStepSize;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL || BAD_STATE(inst, "fmi3DoStep", MASK_fmi3DoStep))
        return fmi3Error;
    env = &inst->env;
    if (FMU_NULL_ARG(env, "fmi3DoStep", "eventHandlingNeeded", eventHandlingNeeded, 1) ||
        FMU_NULL_ARG(env, "fmi3DoStep", "terminateSimulation", terminateSimulation, 1) ||
        FMU_NULL_ARG(env, "fmi3DoStep", "earlyReturn", earlyReturn, 1) ||
        FMU_NULL_ARG(env, "fmi3DoStep", "lastSuccessfulTime", lastSuccessfulTime, 1))
        return fmi3Error;
    if (FMU_CHECK_STEP(env, "fmi3DoStep", currentCommunicationPoint, communicationStepSize) !=
        FMU_OK)
        return fmi3Error;
    /* a step without events needs neither the loop nor a copy of the model */
    if (model_quiet_step(&env->model, currentCommunicationPoint, communicationStepSize)) {
        reached = t_full;
        at_event = 0;
    } else if (step_events(inst, currentCommunicationPoint, t_full, &reached, &at_event) !=
               FMU_OK)
        return fmi3Error;
    /* reached: the model time (model_do_step's *t_end) */
    *earlyReturn = (reached < t_full) ? fmi3True : fmi3False;
    /* Event Mode for an early return at a mode switch; a later requested time is no event */
    *eventHandlingNeeded = (at_event && inst->event_mode_used) ? fmi3True : fmi3False;
    *terminateSimulation = fmi3False;
    *lastSuccessfulTime = reached;
    return fmi3OK;
}
