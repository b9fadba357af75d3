/*
 * The plant FMU behind its FMI C API: the library loaded with dlopen / LoadLibrary, the
 * functions resolved by their standard names into pointers of the standard's types, and the
 * calls the loops make, each written out per version (the signatures differ). The calling
 * sequence is the harness's (python_harness/unstick/fmi/fmi2.py, fmi3.py): the same functions
 * with the same arguments in the same order, so that the FMU computes the same run.
 *
 * A status above Warning (Discard, Error, Fatal) is a failed call: the message names the call,
 * its status and the FMU's last log line of that call.
 */
#if defined(_WIN32)
#ifndef WIN32_LEAN_AND_MEAN
#define WIN32_LEAN_AND_MEAN
#endif
#include <windows.h>
#else
#include <dlfcn.h>
#endif
#include <float.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_plant.h"

/* ---- messages ------------------------------------------------------------------------------ */

int master_say(unstick_master_t *m, int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    if (vsnprintf(m->message, sizeof m->message, fmt, ap) < 0)
        m->message[0] = '\0';
    va_end(ap);
    return code;
}

const char *master_time_text(char *buf, const size_t n, const double v)
{
    if (!(v >= -DBL_MAX))
        (void)snprintf(buf, n, "%s", (v < 0.0) ? "-inf" : "nan");
    else if (!(v <= DBL_MAX))
        (void)snprintf(buf, n, "inf");
    else
        (void)snprintf(buf, n, "%.17g", v);
    return buf;
}

const char *master_fmu_name(const unstick_master_t *m, int *len)
{
    const char *name = m->library_path, *p, *dot;
    for (p = name; *p != '\0'; ++p)
        if (*p == '/' || *p == '\\')
            name = p + 1;
    dot = strrchr(name, '.');
    *len = (int)((dot != NULL) ? (size_t)(dot - name) : strlen(name));
    return name;
}

static const char *status_name(int version, int status)
{
    const int v3 = (version == 3);
    switch (status) {
    case 0: return v3 ? "fmi3OK" : "fmi2OK";
    case 1: return v3 ? "fmi3Warning" : "fmi2Warning";
    case 2: return v3 ? "fmi3Discard" : "fmi2Discard";
    case 3: return v3 ? "fmi3Error" : "fmi2Error";
    case 4: return v3 ? "fmi3Fatal" : "fmi2Fatal";
    case 5: return v3 ? "unknown status" : "fmi2Pending";
    default: return "unknown status";
    }
}

/* A failed call: its name, status and the FMU's log line of the call. */
static int failed(unstick_master_t *m, const char *call, int status)
{
    m->failed_status = status;
    return master_say(m, UNSTICK_MASTER_ERR_FMU, "%s failed (%s)%s%s", call,
                      status_name(m->fmi_version, status), m->log_line[0] ? ": " : "",
                      m->log_line);
}

/* Call an FMI function; a status above Warning returns from the enclosing function. */
#define CALL(name, expr)                                                                          \
    do {                                                                                          \
        int status_;                                                                              \
        m->log_line[0] = '\0';                                                                    \
        status_ = (int)(expr);                                                                    \
        if (status_ > 1) /* fmi2Warning == fmi3Warning == 1 */                                    \
            return failed(m, name, status_);                                                      \
    } while (0)

/* ---- the FMU's callbacks ------------------------------------------------------------------- */

/* FMI 2.0: the FMU's text is a format (with '%' doubled) and its arguments. */
static void on_log2(fmi2ComponentEnvironment env, fmi2String instance_name, fmi2Status status,
                 fmi2String category, fmi2String message, ...)
{
    unstick_master_t *m = (unstick_master_t *)env;
    va_list ap;
    (void)instance_name;
    (void)category;
    if (m == NULL || message == NULL || status == fmi2OK)
        return;
    va_start(ap, message);
    if (vsnprintf(m->log_line, sizeof m->log_line, message, ap) < 0)
        m->log_line[0] = '\0';
    va_end(ap);
}

static void *on_alloc2(size_t n, size_t size) { return calloc(n, size); }

static void on_free2(void *p) { free(p); }

static void on_log3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                 fmi3String message)
{
    unstick_master_t *m = (unstick_master_t *)env;
    (void)category;
    if (m == NULL || message == NULL || status == fmi3OK)
        return;
    (void)snprintf(m->log_line, sizeof m->log_line, "%s", message);
}

/* FMI 3.0 intermediate update: return at the mode switch itself (the harness's callback). */
static void on_update3(fmi3InstanceEnvironment env, fmi3Float64 time, fmi3Boolean set_requested,
                    fmi3Boolean get_allowed, fmi3Boolean step_finished, fmi3Boolean can_return,
                    fmi3Boolean *return_requested, fmi3Float64 *return_time)
{
    (void)env;
    (void)set_requested;
    (void)get_allowed;
    (void)step_finished;
    if (return_requested != NULL)
        *return_requested = can_return ? fmi3True : fmi3False;
    if (return_time != NULL)
        *return_time = time;
}

/* ---- the library --------------------------------------------------------------------------- */

#if defined(_WIN32)
static void *lib_open(const char *path) { return (void *)LoadLibraryA(path); }
static void lib_close(void *lib) { (void)FreeLibrary((HMODULE)lib); }
static void lib_error(char *out, size_t n)
{
    (void)snprintf(out, n, "Windows error %lu", (unsigned long)GetLastError());
}
static int lib_sym(void *lib, const char *name, void *slot, size_t size)
{
    FARPROC f = GetProcAddress((HMODULE)lib, name);
    if (f == NULL || size != sizeof f)
        return 0;
    memcpy(slot, &f, size);
    return 1;
}
#else
static void *lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void lib_close(void *lib) { (void)dlclose(lib); }
static void lib_error(char *out, size_t n)
{
    const char *e = dlerror();
    (void)snprintf(out, n, "%s", e != NULL ? e : "unknown error");
}
/* A function pointer from dlsym's object pointer: copied, as POSIX guarantees the sizes match
 * (ISO C does not allow the cast). */
static int lib_sym(void *lib, const char *name, void *slot, size_t size)
{
    void *p = dlsym(lib, name);
    if (p == NULL || size != sizeof p)
        return 0;
    memcpy(slot, &p, size);
    return 1;
}
#endif

#define RESOLVE(table, prefix, name)                                                              \
    do {                                                                                          \
        if (!lib_sym(m->library, prefix #name, &m->table.name, sizeof m->table.name))             \
            return master_say(m, UNSTICK_MASTER_ERR_LIBRARY, "%s does not export %s%s",          \
                              m->library_path, prefix, #name);                                    \
    } while (0)

static int resolve2(unstick_master_t *m)
{
    RESOLVE(f2, "fmi2", Instantiate);
    RESOLVE(f2, "fmi2", FreeInstance);
    RESOLVE(f2, "fmi2", SetupExperiment);
    RESOLVE(f2, "fmi2", EnterInitializationMode);
    RESOLVE(f2, "fmi2", ExitInitializationMode);
    RESOLVE(f2, "fmi2", Terminate);
    RESOLVE(f2, "fmi2", Reset);
    RESOLVE(f2, "fmi2", GetReal);
    RESOLVE(f2, "fmi2", GetInteger);
    RESOLVE(f2, "fmi2", GetBoolean);
    RESOLVE(f2, "fmi2", SetReal);
    RESOLVE(f2, "fmi2", SetInteger);
    RESOLVE(f2, "fmi2", DoStep);
    return UNSTICK_MASTER_OK;
}

static int resolve3(unstick_master_t *m)
{
    RESOLVE(f3, "fmi3", InstantiateCoSimulation);
    RESOLVE(f3, "fmi3", FreeInstance);
    RESOLVE(f3, "fmi3", SetDebugLogging);
    RESOLVE(f3, "fmi3", EnterInitializationMode);
    RESOLVE(f3, "fmi3", ExitInitializationMode);
    RESOLVE(f3, "fmi3", EnterEventMode);
    RESOLVE(f3, "fmi3", UpdateDiscreteStates);
    RESOLVE(f3, "fmi3", EnterStepMode);
    RESOLVE(f3, "fmi3", Terminate);
    RESOLVE(f3, "fmi3", Reset);
    RESOLVE(f3, "fmi3", GetFloat64);
    RESOLVE(f3, "fmi3", GetInt32);
    RESOLVE(f3, "fmi3", GetBoolean);
    RESOLVE(f3, "fmi3", SetFloat64);
    RESOLVE(f3, "fmi3", SetInt32);
    RESOLVE(f3, "fmi3", DoStep);
    return UNSTICK_MASTER_OK;
}

int plant_open(unstick_master_t *m, const unstick_master_spec_t *spec)
{
    char why[256];
    int rc;
    m->library = lib_open(m->library_path);
    if (m->library == NULL) {
        lib_error(why, sizeof why);
        return master_say(m, UNSTICK_MASTER_ERR_LIBRARY, "cannot load %s: %s", m->library_path,
                          why);
    }
    rc = (spec->fmi_version == 2) ? resolve2(m) : resolve3(m);
    if (rc != UNSTICK_MASTER_OK) {
        lib_close(m->library);
        m->library = NULL;
    }
    return rc;
}

/* ---- the instance -------------------------------------------------------------------------- */

void plant_discard(unstick_master_t *m)
{
    void *inst = m->instance;
    /* FMI 2.0 and 3.0 state machines: terminate from a working or discarded step only; after
     * Error only free (or reset); after Fatal no call at all -- the instance is abandoned */
    const int terminate = m->initialized && m->failed_status <= 2; /* fmiXDiscard == 2 */
    const int fatal = m->failed_status >= 4;                         /* fmiXFatal == 4 */
    if (inst == NULL)
        return;
    if (m->fmi_version == 2) {
        if (terminate)
            (void)m->f2.Terminate(inst);
        if (!fatal)
            m->f2.FreeInstance(inst);
    } else {
        if (terminate)
            (void)m->f3.Terminate(inst);
        if (!fatal)
            m->f3.FreeInstance(inst);
    }
    m->failed_status = 0;
    m->instance = NULL;
    m->initialized = 0;
    m->event_mode = 0;
}

void plant_close(unstick_master_t *m)
{
    plant_discard(m);
    if (m->library != NULL)
        lib_close(m->library);
    m->library = NULL;
}

static int instantiate(unstick_master_t *m)
{
    m->log_line[0] = '\0';
    if (m->fmi_version == 2) {
        m->callbacks2.logger = on_log2;
        m->callbacks2.allocateMemory = on_alloc2;
        m->callbacks2.freeMemory = on_free2;
        m->callbacks2.stepFinished = NULL;
        m->callbacks2.componentEnvironment = m;
        /* fmpy's FMU2Slave.instantiate: not visible, logging off (errors are logged anyway) */
        m->instance = m->f2.Instantiate(m->instance_name, fmi2CoSimulation, m->token,
                                        m->resources, &m->callbacks2, fmi2False, fmi2False);
    } else {
        const int events = (m->loop == UNSTICK_MASTER_EVENTS);
        /* logging on (FMI 3.0 logs nothing without it), Event Mode and early return for the
         * event-driven loop, no required intermediate variables */
        m->instance = m->f3.InstantiateCoSimulation(
            m->instance_name, m->token, m->resources, fmi3False, fmi3True,
            events ? fmi3True : fmi3False, events ? fmi3True : fmi3False, NULL, 0, m, on_log3,
            events ? on_update3 : NULL);
    }
    if (m->instance == NULL)
        return master_say(m, UNSTICK_MASTER_ERR_INSTANTIATE, "fmi%dInstantiate%s failed%s%s",
                          m->fmi_version, m->fmi_version == 3 ? "CoSimulation" : "",
                          m->log_line[0] ? ": " : "", m->log_line);
    m->initialized = 0;
    m->event_mode = 0;
    return UNSTICK_MASTER_OK;
}

int plant_start(unstick_master_t *m, size_t n, const uint32_t *vrs, const double *values,
                double u, double w)
{
    void *inst;
    size_t j;
    if (m->instance == NULL) {
        const int rc = instantiate(m);
        if (rc != UNSTICK_MASTER_OK)
            return rc;
        inst = m->instance;
        if (m->fmi_version == 3) {
            /* loggingOn = true turned every category on: the events off again */
            fmi3String events[1];
            events[0] = "logEvents";
            CALL("fmi3SetDebugLogging", m->f3.SetDebugLogging(inst, fmi3False, 1, events));
        }
    } else {
        inst = m->instance;
        m->initialized = 0;
        m->event_mode = 0;
        if (m->fmi_version == 2)
            CALL("fmi2Reset", m->f2.Reset(inst));
        else
            CALL("fmi3Reset", m->f3.Reset(inst));
    }
    m->seq = 0;
    if (m->fmi_version == 2) {
        CALL("fmi2SetupExperiment", m->f2.SetupExperiment(inst, fmi2False, 0.0, 0.0, fmi2False,
                                                          0.0));
        for (j = 0; j < n; ++j)
            CALL("fmi2SetReal", m->f2.SetReal(inst, &vrs[j], 1, &values[j]));
        CALL("fmi2EnterInitializationMode", m->f2.EnterInitializationMode(inst));
        CALL("fmi2SetReal", m->f2.SetReal(inst, &m->vrs.u, 1, &u));
        CALL("fmi2SetReal", m->f2.SetReal(inst, &m->vrs.w, 1, &w));
        CALL("fmi2ExitInitializationMode", m->f2.ExitInitializationMode(inst));
    } else {
        for (j = 0; j < n; ++j)
            CALL("fmi3SetFloat64", m->f3.SetFloat64(inst, &vrs[j], 1, &values[j], 1));
        CALL("fmi3EnterInitializationMode",
             m->f3.EnterInitializationMode(inst, fmi3False, 0.0, 0.0, fmi3False, 0.0));
        CALL("fmi3SetFloat64", m->f3.SetFloat64(inst, &m->vrs.u, 1, &u, 1));
        CALL("fmi3SetFloat64", m->f3.SetFloat64(inst, &m->vrs.w, 1, &w, 1));
        CALL("fmi3ExitInitializationMode", m->f3.ExitInitializationMode(inst));
        /* with Event Mode, initialization ends in it */
        m->event_mode = (m->loop == UNSTICK_MASTER_EVENTS);
    }
    m->initialized = 1;
    return UNSTICK_MASTER_OK;
}

/* The event rule's refusal (docs/spec.md §7) of output, returned by call at / from t (when):
 * the harness's text (unstick.fmi.fmi3.event_rule) word for word. */
static int event_rule(unstick_master_t *m, const char *call, const char *when, const double t,
                      const char *output, const char *why)
{
    char a[32];
    int len;
    const char *name = master_fmu_name(m, &len);
    return master_say(m, UNSTICK_MASTER_ERR_EVENT,
                      "%s of %.*s %s t=%s returned %s: %s (the event rule of docs/spec.md)", call,
                      len, name, when, master_time_text(a, sizeof a, t), output, why);
}

/* The fmi3UpdateDiscreteStates outputs the event rule reads. */
typedef struct {
    fmi3Boolean again; /* discreteStatesNeedUpdate */
    fmi3Boolean terminate;
    fmi3Boolean timed; /* nextEventTimeDefined */
    fmi3Float64 next;  /* nextEventTime */
} update_out_t;

static const char update_name[] = "fmi3UpdateDiscreteStates";

static int update(unstick_master_t *m, update_out_t *out)
{
    fmi3Boolean nominals = fmi3False, values = fmi3False;
    out->again = fmi3False;
    out->terminate = fmi3False;
    out->timed = fmi3False;
    out->next = 0.0;
    CALL(update_name, m->f3.UpdateDiscreteStates(m->instance, &out->again, &out->terminate,
                                                 &nominals, &values, &out->timed, &out->next));
    return UNSTICK_MASTER_OK;
}

/* The rest of the event iteration at t after an update that returned *out: more updates until
 * one settles (UNSTICK_MASTER_EVENT_ITERATION_LIMIT in all), or the refusal. */
static int event_iteration(unstick_master_t *m, const double t, update_out_t *out)
{
    char b[32], output[96];
    int calls;
    for (calls = 1; calls <= UNSTICK_MASTER_EVENT_ITERATION_LIMIT; ++calls) {
        if (out->terminate)
            return event_rule(m, update_name, "at", t, "terminateSimulation=true",
                              "a run has no early end");
        if (out->timed) {
            (void)snprintf(output, sizeof output, "nextEventTimeDefined=true (nextEventTime=%s)",
                           master_time_text(b, sizeof b, out->next));
            return event_rule(m, update_name, "at", t, output,
                              "the loop schedules no time events");
        }
        if (!out->again)
            return UNSTICK_MASTER_OK;
        if (calls < UNSTICK_MASTER_EVENT_ITERATION_LIMIT) {
            const int rc = update(m, out);
            if (rc != UNSTICK_MASTER_OK)
                return rc;
        }
    }
    (void)snprintf(output, sizeof output, "discreteStatesNeedUpdate=true %d times in a row",
                   UNSTICK_MASTER_EVENT_ITERATION_LIMIT);
    return event_rule(m, update_name, "at", t, output, "an event iteration that does not settle");
}

/* Event Mode at t left by the event rule: fmi3UpdateDiscreteStates until discreteStatesNeedUpdate
 * is false (at most UNSTICK_MASTER_EVENT_ITERATION_LIMIT calls), terminateSimulation and
 * nextEventTimeDefined refused; then fmi3EnterStepMode. Our FMU's single update with nothing set
 * is the fast path. */
static int leave_event_mode(unstick_master_t *m, const double t)
{
    update_out_t out;
    int rc = update(m, &out);
    if (rc == UNSTICK_MASTER_OK && (out.again || out.terminate || out.timed))
        rc = event_iteration(m, t, &out);
    if (rc != UNSTICK_MASTER_OK)
        return rc;
    CALL("fmi3EnterStepMode", m->f3.EnterStepMode(m->instance));
    m->event_mode = 0;
    return UNSTICK_MASTER_OK;
}

/* ---- the hot path -------------------------------------------------------------------------- */

int plant_step(unstick_master_t *m, double t, double h, int *early, int *event,
               double *t_reached)
{
    void *const inst = m->instance;
    *event = 0;
    if (m->fmi_version == 2) {
        CALL("fmi2DoStep", m->f2.DoStep(inst, t, h, fmi2True));
        *early = 0;
        *t_reached = t + h;
        return UNSTICK_MASTER_OK;
    }
    {
        fmi3Boolean handling = fmi3False, terminate = fmi3False, returned = fmi3False;
        fmi3Float64 last = t;
        if (m->event_mode) {
            const int rc = leave_event_mode(m, t);
            if (rc != UNSTICK_MASTER_OK)
                return rc;
        }
        CALL("fmi3DoStep",
             m->f3.DoStep(inst, t, h, fmi3True, &handling, &terminate, &returned, &last));
        if (terminate)
            return event_rule(m, "fmi3DoStep", "from", t, "terminateSimulation=true",
                              "a run has no early end");
        if (returned) {
            *early = 1;
            *event = (handling != fmi3False);
            *t_reached = last;
            if (m->loop == UNSTICK_MASTER_EVENTS) {
                CALL("fmi3EnterEventMode", m->f3.EnterEventMode(inst));
                m->event_mode = 1;
            }
        } else {
            *early = 0;
            *t_reached = t + h;
            if (handling && m->loop == UNSTICK_MASTER_EVENTS) {
                /* an event at the step's end: Event Mode at t + h, as after an early return */
                CALL("fmi3EnterEventMode", m->f3.EnterEventMode(inst));
                m->event_mode = 1;
            }
        }
    }
    return UNSTICK_MASTER_OK;
}

int plant_sample(unstick_master_t *m, double *x, int *stuck)
{
    void *const inst = m->instance;
    if (m->fmi_version == 2) {
        fmi2Boolean b = fmi2False;
        CALL("fmi2GetReal", m->f2.GetReal(inst, &m->vrs.x, 1, x));
        CALL("fmi2GetBoolean", m->f2.GetBoolean(inst, &m->vrs.stuck, 1, &b));
        *stuck = (b != fmi2False);
    } else {
        fmi3Boolean b = fmi3False;
        CALL("fmi3GetFloat64", m->f3.GetFloat64(inst, &m->vrs.x, 1, x, 1));
        CALL("fmi3GetBoolean", m->f3.GetBoolean(inst, &m->vrs.stuck, 1, &b, 1));
        *stuck = (b != fmi3False);
    }
    return UNSTICK_MASTER_OK;
}

int plant_final(unstick_master_t *m, double *v, int64_t *stick_events)
{
    void *const inst = m->instance;
    if (m->fmi_version == 2) {
        fmi2Integer n = 0;
        CALL("fmi2GetReal", m->f2.GetReal(inst, &m->vrs.v, 1, v));
        CALL("fmi2GetInteger", m->f2.GetInteger(inst, &m->vrs.stick_events, 1, &n));
        *stick_events = n;
    } else {
        fmi3Int32 n = 0;
        CALL("fmi3GetFloat64", m->f3.GetFloat64(inst, &m->vrs.v, 1, v, 1));
        CALL("fmi3GetInt32", m->f3.GetInt32(inst, &m->vrs.stick_events, 1, &n, 1));
        *stick_events = n;
    }
    return UNSTICK_MASTER_OK;
}

int plant_impulse(unstick_master_t *m, double p)
{
    void *const inst = m->instance;
    const int32_t seq = m->seq + 1;
    m->seq = seq;
    if (m->fmi_version == 2) {
        const fmi2Integer s = (fmi2Integer)seq;
        CALL("fmi2SetReal", m->f2.SetReal(inst, &m->vrs.impulse, 1, &p));
        CALL("fmi2SetInteger", m->f2.SetInteger(inst, &m->vrs.impulse_seq, 1, &s));
    } else {
        const fmi3Int32 s = (fmi3Int32)seq;
        CALL("fmi3SetFloat64", m->f3.SetFloat64(inst, &m->vrs.impulse, 1, &p, 1));
        CALL("fmi3SetInt32", m->f3.SetInt32(inst, &m->vrs.impulse_seq, 1, &s, 1));
    }
    return UNSTICK_MASTER_OK;
}
