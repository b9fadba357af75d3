/*
 * FMI 2.0 Co-Simulation glue: the fmi2 functions over the shared instance core of
 * fmu_src/common/fmu_glue.h (logging, calling-sequence checks, FMU-state blob), with the allowed
 * states of every function in one table (MASK_fmi2...). The model behind it is described by
 * fmu_model.h.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_glue.h"

/* States of the FMI 2.0 Co-Simulation state machine (FMI 2.0.4 §4.2.4), one bit each. */
enum {
    ST_INSTANTIATED = 1u << 0,
    ST_INIT = 1u << 1,
    ST_STEP_COMPLETE = 1u << 2,
    ST_STEP_FAILED = 1u << 3,
    ST_TERMINATED = 1u << 4,
    ST_ERROR = 1u << 5
};

#define ST_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define ST_GETTABLE (ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define ST_SETTABLE (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE)
#define ST_STATEFUL (ST_INSTANTIATED | ST_INIT | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED)

/* Calling sequence: the states in which each function is allowed. */
#define MASK_fmi2SetDebugLogging ST_ANY
#define MASK_fmi2SetupExperiment ST_INSTANTIATED
#define MASK_fmi2EnterInitializationMode ST_INSTANTIATED
#define MASK_fmi2ExitInitializationMode ST_INIT
#define MASK_fmi2Terminate (ST_STEP_COMPLETE | ST_STEP_FAILED)
#define MASK_fmi2Reset ST_ANY
#define MASK_fmi2GetReal ST_GETTABLE
#define MASK_fmi2GetInteger ST_GETTABLE
#define MASK_fmi2GetBoolean ST_GETTABLE
#define MASK_fmi2GetString ST_GETTABLE
#define MASK_fmi2SetReal ST_SETTABLE
#define MASK_fmi2SetInteger ST_SETTABLE
#define MASK_fmi2SetBoolean ST_SETTABLE
#define MASK_fmi2SetString ST_SETTABLE
#define MASK_fmi2GetFMUstate ST_STATEFUL
#define MASK_fmi2SetFMUstate ST_STATEFUL
#define MASK_fmi2SetRealInputDerivatives ST_SETTABLE
#define MASK_fmi2DoStep ST_STEP_COMPLETE
#define MASK_fmi2GetRealStatus ST_GETTABLE
#define MASK_fmi2GetBooleanStatus ST_GETTABLE

#define BAD_STATE(inst, fn) FMU_BAD_STATE(&(inst)->env, #fn, MASK_##fn)

typedef struct {
    FmuEnv env; /* first: an FmuEnv * is an Instance * */
    fmi2CallbackFunctions cb;
} Instance;

/* Hand a formatted line to the logger as its format string with '%' doubled: printf-style
 * loggers print it verbatim, and loggers that cannot read C varargs (ctypes callbacks such as
 * fmpy's) still receive the whole text. */
static void emit_cb(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status,
                    const char *category, const char *message)
{
    char esc[1024];
    size_t i, j = 0;
    for (i = 0; message[i] != '\0' && j + 2 < sizeof esc; ++i) {
        if (message[i] == '%')
            esc[j++] = '%';
        esc[j++] = message[i];
    }
    esc[j] = '\0';
    cb->logger(cb->componentEnvironment, name, status, category, esc);
}

static void emit(FmuEnv *env, FmuStatusClass status, const char *category, const char *message)
{
    const Instance *inst = (const Instance *)env;
    const fmi2Status st = (status == FMU_STATUS_ERROR)     ? fmi2Error
                          : (status == FMU_STATUS_WARNING) ? fmi2Warning
                                                           : fmi2OK;
    if (inst->cb.logger != NULL)
        emit_cb(&inst->cb, env->name, st, category, message);
}

/* Error report before an instance exists. */
static void early_error(const fmi2CallbackFunctions *cb, const char *name, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void early_error(const fmi2CallbackFunctions *cb, const char *name, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    fmu_vformat(buf, sizeof buf, fmt, ap);
    va_end(ap);
    emit_cb(cb, name, fmi2Error, "logStatusError", buf);
}

static void *mem_alloc(FmuEnv *env, size_t n)
{
    const Instance *inst = (const Instance *)env;
    if (inst->cb.allocateMemory != NULL)
        return inst->cb.allocateMemory(1, n);
    return calloc(1, n);
}

static void mem_free(FmuEnv *env, void *p)
{
    const Instance *inst = (const Instance *)env;
    if (inst->cb.freeMemory != NULL)
        inst->cb.freeMemory(p);
    else
        free(p);
}

static FmuPhase phase_of(unsigned state)
{
    return (state == ST_INSTANTIATED) ? FMU_PHASE_INSTANTIATED
           : (state == ST_INIT)       ? FMU_PHASE_INITIALIZATION
                                      : FMU_PHASE_STEPPING;
}

/* ----------------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2SetDebugLogging))
        return fmi2Error;
    return (fmu_set_debug_logging(&inst->env, "fmi2SetDebugLogging", loggingOn != fmi2False,
                                  nCategories, categories) == FMU_OK)
               ? fmi2OK
               : fmi2Error;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->logger == NULL)
        return NULL;
    if (instanceName == NULL || instanceName[0] == '\0') {
        early_error(functions, "?", "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        early_error(functions, instanceName, "fmi2Instantiate: %s supports Co-Simulation only",
                    MODEL_IDENTIFIER_STR);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        early_error(functions, instanceName, "fmi2Instantiate: wrong GUID %s, expected %s",
                    fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    inst = functions->allocateMemory ? (Instance *)functions->allocateMemory(1, sizeof *inst)
                                     : (Instance *)calloc(1, sizeof *inst);
    if (inst == NULL)
        return NULL;
    /* errors are reported whatever loggingOn (FMI 2.0: logger "should" only be called for
     * enabled categories); fmi2SetDebugLogging may switch them off */
    fmu_env_init(&inst->env, instanceName, loggingOn != fmi2False, 1, emit);
    inst->cb = *functions;
    inst->env.alloc = mem_alloc;
    inst->env.dealloc = mem_free;
    inst->env.phase_of = phase_of;
    inst->env.stateful = ST_STATEFUL;
    inst->env.state = ST_INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst != NULL && fmu_env_release(&inst->env, "fmi2FreeInstance"))
        mem_free(&inst->env, inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;
    (void)toleranceDefined;
    (void)tolerance;
    if (inst == NULL || BAD_STATE(inst, fmi2SetupExperiment))
        return fmi2Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "fmi2SetupExperiment: invalid startTime %g / stopTime %g", startTime, stopTime);
        return fmi2Error;
    }
    inst->env.start_time = startTime;
    inst->env.stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->env.stop_time = stopTime;
    model_set_start_time(&inst->env.model, startTime);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2EnterInitializationMode))
        return fmi2Error;
    inst->env.state = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2ExitInitializationMode))
        return fmi2Error;
    if (model_initialize(&inst->env.model, inst->env.start_time, "fmi2ExitInitializationMode",
                         &inst->env) != FMU_OK)
        return fmi2Error; /* stays in initialization mode: parameters can be corrected */
    inst->env.state = ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2Terminate))
        return fmi2Error;
    inst->env.state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2Reset))
        return fmi2Error;
    inst->env.state = ST_INSTANTIATED;
    inst->env.start_time = 0.0;
    inst->env.stop_time_defined = 0;
    model_defaults(&inst->env.model);
    return fmi2OK;
}

/* ----------------------------------------------------------------------------------------- */
/* get / set                                                                                  */

#define GET_SET_PROLOGUE(fn, arr)                                                          \
    Instance *inst = (Instance *)c;                                                        \
    FmuEnv *env;                                                                           \
    size_t i;                                                                              \
    if (inst == NULL || BAD_STATE(inst, fn))                                               \
        return fmi2Error;                                                                  \
    env = &inst->env;                                                                      \
    if (FMU_NULL_ARG(env, #fn, "vr", vr, nvr) || FMU_NULL_ARG(env, #fn, "value", arr, nvr)) \
        return fmi2Error;

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    GET_SET_PROLOGUE(fmi2GetReal, value)
    for (i = 0; i < nvr; ++i)
        if (model_get_real(&env->model, vr[i], &value[i], "fmi2GetReal", env) != FMU_OK)
            return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    GET_SET_PROLOGUE(fmi2GetInteger, value)
    for (i = 0; i < nvr; ++i) {
        int v;
        if (model_get_integer(&env->model, vr[i], &v, "fmi2GetInteger", env) != FMU_OK)
            return fmi2Error;
        value[i] = v;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    GET_SET_PROLOGUE(fmi2GetBoolean, value)
    for (i = 0; i < nvr; ++i) {
        int v;
        if (model_get_boolean(&env->model, vr[i], &v, "fmi2GetBoolean", env) != FMU_OK)
            return fmi2Error;
        value[i] = v ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    GET_SET_PROLOGUE(fmi2GetString, value)
    (void)i;
    if (nvr > 0) {
        fmu_log(env, FMU_LOG_ERROR, "fmi2GetString: the model has no String variables");
        return fmi2Error;
    }
    return fmi2OK;
}

/* Every set is all or nothing: the values go into the model fmu_set_begin gives (a copy when
 * there are several) and are kept by fmu_set_commit once all were taken. */

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Model staged, *m;
    GET_SET_PROLOGUE(fmi2SetReal, value)
    m = fmu_set_begin(env, nvr, &staged);
    for (i = 0; i < nvr; ++i)
        if (model_set_real(m, vr[i], value[i], phase_of(env->state), "fmi2SetReal", env) !=
            FMU_OK)
            return fmi2Error;
    fmu_set_commit(env, m);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Model staged, *m;
    GET_SET_PROLOGUE(fmi2SetInteger, value)
    m = fmu_set_begin(env, nvr, &staged);
    for (i = 0; i < nvr; ++i)
        if (model_set_integer(m, vr[i], value[i], phase_of(env->state), "fmi2SetInteger", env) !=
            FMU_OK)
            return fmi2Error;
    fmu_set_commit(env, m);
    return fmi2OK;
}

/* fmi2Boolean is an int: a value other than fmi2True and fmi2False is refused, not read as
 * true. */
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    Model staged, *m;
    GET_SET_PROLOGUE(fmi2SetBoolean, value)
    m = fmu_set_begin(env, nvr, &staged);
    for (i = 0; i < nvr; ++i) {
        if (value[i] != fmi2True && value[i] != fmi2False) {
            fmu_log(env, FMU_LOG_ERROR,
                    "fmi2SetBoolean: %s (value reference %u) = %d is neither fmi2True (1) nor "
                    "fmi2False (0)",
                    model_variable_name(vr[i]), vr[i], (int)value[i]);
            return fmi2Error;
        }
        if (model_set_boolean(m, vr[i], value[i] == fmi2True, phase_of(env->state),
                              "fmi2SetBoolean", env) != FMU_OK)
            return fmi2Error;
    }
    fmu_set_commit(env, m);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    GET_SET_PROLOGUE(fmi2SetString, value)
    (void)i;
    if (nvr > 0) {
        fmu_log(env, FMU_LOG_ERROR, "fmi2SetString: the model has no String variables");
        return fmi2Error;
    }
    return fmi2OK;
}

/* ----------------------------------------------------------------------------------------- */
/* FMU state (the blob is shared with FMI 3.0: fmu_glue.c)                                     */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2GetFMUstate))
        return fmi2Error;
    return fmu_state_get(&inst->env, "fmi2GetFMUstate", FMUstate) == FMU_OK ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2SetFMUstate))
        return fmi2Error;
    return fmu_state_set(&inst->env, "fmi2SetFMUstate", FMUstate) == FMU_OK ? fmi2OK : fmi2Error;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL)
        return fmi2Error;
    return fmu_state_free(&inst->env, FMUstate) == FMU_OK ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || FMU_NULL_ARG(&inst->env, "fmi2SerializedFMUstateSize", "size", size, 1) ||
        FMU_NULL_ARG(&inst->env, "fmi2SerializedFMUstateSize", "FMUstate", FMUstate, 1))
        return fmi2Error;
    *size = fmu_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL)
        return fmi2Error;
    return fmu_state_serialize(&inst->env, "fmi2SerializeFMUstate", FMUstate,
                               (unsigned char *)serializedState, size) == FMU_OK
               ? fmi2OK
               : fmi2Error;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL)
        return fmi2Error;
    return fmu_state_deserialize(&inst->env, "fmi2DeSerializeFMUstate",
                                 (const unsigned char *)serializedState, size, FMUstate) == FMU_OK
               ? fmi2OK
               : fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    Instance *inst = (Instance *)c;
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR, "fmi2GetDirectionalDerivative: not provided");
    return fmi2Error;
}

/* ----------------------------------------------------------------------------------------- */
/* Co-Simulation                                                                              */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    Model staged, *m;
    GET_SET_PROLOGUE(fmi2SetRealInputDerivatives, value)
    if (FMU_NULL_ARG(env, "fmi2SetRealInputDerivatives", "order", order, nvr))
        return fmi2Error;
    m = fmu_set_begin(env, nvr, &staged);
    for (i = 0; i < nvr; ++i) {
        if (!isfinite(value[i])) {
            fmu_log(env, FMU_LOG_ERROR,
                    "fmi2SetRealInputDerivatives: derivative of value reference %u is not finite",
                    vr[i]);
            return fmi2Error;
        }
        if (model_set_input_derivative(m, vr[i], order[i], value[i],
                                       "fmi2SetRealInputDerivatives", env) != FMU_OK)
            return fmi2Error;
    }
    fmu_set_commit(env, m);
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL || BAD_STATE(inst, fmi2DoStep))
        return fmi2Error;
    if (FMU_CHECK_STEP(&inst->env, "fmi2DoStep", currentCommunicationPoint,
                       communicationStepSize) != FMU_OK)
        return fmi2Error;
    if (!model_quiet_step(&inst->env.model, currentCommunicationPoint, communicationStepSize) &&
        model_do_step(&inst->env.model, currentCommunicationPoint, communicationStepSize, NULL,
                      NULL, NULL, "fmi2DoStep", &inst->env) != FMU_OK)
        return fmi2Error; /* state unchanged; the instance stays usable */
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR,
                "fmi2CancelStep: fmi2DoStep is synchronous, nothing to cancel");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    Instance *inst = (Instance *)c;
    (void)s;
    (void)value;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR, "fmi2GetStatus: no asynchronous step status");
    return fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2GetRealStatus) || value == NULL)
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime) {
        fmu_log(&inst->env, FMU_LOG_ERROR, "fmi2GetRealStatus: unsupported status kind %d", (int)s);
        return fmi2Error;
    }
    *value = model_time(&inst->env.model);
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    Instance *inst = (Instance *)c;
    (void)s;
    (void)value;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR, "fmi2GetIntegerStatus: no integer status");
    return fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *inst = (Instance *)c;
    if (inst == NULL || BAD_STATE(inst, fmi2GetBooleanStatus) || value == NULL)
        return fmi2Error;
    if (s != fmi2Terminated) {
        fmu_log(&inst->env, FMU_LOG_ERROR, "fmi2GetBooleanStatus: unsupported status kind %d",
                (int)s);
        return fmi2Error;
    }
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    Instance *inst = (Instance *)c;
    (void)s;
    (void)value;
    if (inst != NULL)
        fmu_log(&inst->env, FMU_LOG_ERROR, "fmi2GetStringStatus: no string status");
    return fmi2Error;
}
