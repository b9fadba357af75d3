/*
 * unstick -- the C co-simulation master of the sweeps (portable C99).
 *
 * It drives the *installed* plant FMU binary (FrictionOscillator.fmu, FMI 2.0, or
 * FrictionOscillator-fmi3.fmu, FMI 3.0) through its FMI C API, loaded with dlopen/LoadLibrary
 * and called through function pointers of the standards' own types, as the Modelica
 * Association's fmusim does. The controller is the double-precision controller core
 * (c_controller, unstick/controller.h: the core the `sil` transport runs), the actuator refuses
 * impulses above its limit (never clips), and the loop is the sampled or the event-driven loop
 * of docs/spec.md §7, "The loop rule", with exactly the semantics of the harness's
 * lockstep_steps and event_steps on the `sil` transport. One call runs a whole chunk of runs:
 * parameters in, one summary row per run out.
 *
 * The FMU is not known here: its library path, instantiation token, resource location and the
 * value references of the variables the loop uses are given by the caller (the harness reads
 * them from the model description). The plant's parameters are (value reference, value) pairs.
 *
 * Rules: C99 that gcc, clang and MSVC accept; no globals; all state in caller-owned structs; no
 * heap in the master (the FMU allocates its own instance through the FMI callbacks at
 * instantiation, and nothing else in the loop allocates); errors are negative return codes
 * UNSTICK_MASTER_ERR_*, never asserts. Not thread-safe per unstick_master_t: one master per
 * thread (separate masters may run in parallel threads).
 *
 * Life cycle:
 *
 *     unstick_master_t m;
 *     unstick_master_spec_t spec = {...};          // FMI version, loop, library, token, vrs
 *     if (unstick_master_open(&m, &spec) != UNSTICK_MASTER_OK) { ... unstick_master_message(&m) }
 *     rc = unstick_master_run(&m, &runs, rows, NULL);  // as many chunks as you like
 *     unstick_master_close(&m);
 *
 * The first run instantiates the FMU; every later run resets it (fmiXReset) and initializes it
 * again with its own parameters, so a chunk costs one instantiation per master, not per run. A
 * run whose FMI call fails frees the instance (the next run instantiates a new one), as the
 * harness's sweep worker does.
 */
#ifndef UNSTICK_CMASTER_H
#define UNSTICK_CMASTER_H

#include <stddef.h>
#include <stdint.h>

/* The FMI 2.0 and FMI 3.0 function types (the importer's copy of the standards' headers, e.g.
 * fmpy's c-code/ or the FMI Standard's headers/). */
#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------------------
 * Error codes: 0 is success, every error is negative, in -96 .. -103 (disjoint from every other
 * range of the C code base, unstick/controller.h). A run that fails in the controller core
 * reports the core's own code instead (UNSTICK_ERR_<FIELD>, -16 .. -30).
 */
#define UNSTICK_MASTER_OK 0
/** A required pointer argument was NULL. */
#define UNSTICK_MASTER_ERR_NULL (-96)
/** An argument out of its documented range (FMI version, loop, a size, a run's step or steps). */
#define UNSTICK_MASTER_ERR_ARG (-97)
/** The FMU's library could not be loaded, or lacks one of the FMI functions the master calls. */
#define UNSTICK_MASTER_ERR_LIBRARY (-98)
/** fmiXInstantiate returned NULL. */
#define UNSTICK_MASTER_ERR_INSTANTIATE (-99)
/** An FMI call returned a status above Warning (Discard, Error, Fatal): the run failed;
 *  unstick_master_message() has the call and the FMU's log line. */
#define UNSTICK_MASTER_ERR_FMU (-100)
/** A controller time stamp t*1e6 that is not finite (t beyond about 1.8e302 s). */
#define UNSTICK_MASTER_ERR_TIME (-101)
/** unstick_master_run() on a master that is not open. */
#define UNSTICK_MASTER_ERR_CLOSED (-102)
/** The event-driven loop refused an FMI 3.0 early return (docs/spec.md §7, "The early-return
 *  rule"): its lastSuccessfulTime was not inside (t, t_n) -- not finite, before t, at or beyond the
 *  grid point t_n -- or was t itself without eventHandlingNeeded, or more than
 *  UNSTICK_MASTER_ZERO_PROGRESS_LIMIT times in a row. The run failed; unstick_master_message() names
 *  the FMU, the step and the value. */
#define UNSTICK_MASTER_ERR_EARLY_RETURN (-103)

/** Early returns in a row at the step's own start (lastSuccessfulTime = t, with
 *  eventHandlingNeeded: an event at the communication point) that the event-driven loop accepts;
 *  the next one at the same t is refused (UNSTICK_MASTER_ERR_EARLY_RETURN). */
#define UNSTICK_MASTER_ZERO_PROGRESS_LIMIT 1

/** The master refused an FMI 3.0 output (docs/spec.md §7, "The event rule"): terminateSimulation
 *  from fmi3DoStep or fmi3UpdateDiscreteStates (a run has no early end), nextEventTimeDefined (the
 *  loops schedule no time events), or discreteStatesNeedUpdate still true after
 *  UNSTICK_MASTER_EVENT_ITERATION_LIMIT calls in one Event Mode. The run failed;
 *  unstick_master_message() names the call, the FMU, the time and the output. */
#define UNSTICK_MASTER_ERR_EVENT (-104)

/** Calls of fmi3UpdateDiscreteStates in one Event Mode until discreteStatesNeedUpdate is false;
 *  an FMU still asking after this many is refused (UNSTICK_MASTER_ERR_EVENT). */
#define UNSTICK_MASTER_EVENT_ITERATION_LIMIT 10

/** The loops (docs/spec.md §7, "The loop rule"). */
typedef enum {
    /** Sampled: doStep(t_{n-1}, h), the sample of t_n = n*h, its answer before step n+1 (FMI 2.0,
     *  or FMI 3.0 without Event Mode: `--sample-only`). */
    UNSTICK_MASTER_SAMPLED = 0,
    /** Event-driven (FMI 3.0 only): Event Mode and early return; a stick instant inside a step
     *  is offered to the controller at once and its impulse set in Event Mode there. */
    UNSTICK_MASTER_EVENTS = 1
} unstick_master_loop_t;

/** Value references of the plant variables the loop uses (from the model description). */
typedef struct {
    uint32_t x;            /**< output position, Real/Float64 */
    uint32_t v;            /**< output velocity, Real/Float64 (read at the end of a run) */
    uint32_t stuck;        /**< output stuck flag, Boolean */
    uint32_t stick_events; /**< output stick counter, Integer/Int32 */
    uint32_t impulse;      /**< input impulse (N*s), Real/Float64 */
    uint32_t impulse_seq;  /**< input impulse counter, Integer/Int32 (a new value delivers it) */
    uint32_t u;            /**< input force, Real/Float64, set in Initialization Mode */
    uint32_t w;            /**< input disturbance, Real/Float64, set in Initialization Mode */
} unstick_master_vrs_t;

/** What to load and how to run it. The strings are copied by unstick_master_open(). */
typedef struct {
    int fmi_version;            /**< 2 or 3 */
    int loop;                   /**< an unstick_master_loop_t; EVENTS needs fmi_version 3 */
    const char *library;        /**< path of the FMU's binary for this platform (extracted) */
    const char *token;          /**< FMI 2.0 guid / FMI 3.0 instantiationToken */
    const char *resources;      /**< FMI 2.0 resource URI / FMI 3.0 resource path; may be "" */
    const char *instance_name;  /**< non-empty, e.g. "plant" */
    unstick_master_vrs_t vrs;
} unstick_master_spec_t;

/** Longest text kept of the last failure (truncated beyond). */
#define UNSTICK_MASTER_MESSAGE_MAX 512
/** Longest string of a spec (library path, token, resources, instance name), NUL included. */
#define UNSTICK_MASTER_STRING_MAX 4096

/** The FMI 2.0 functions the master calls (the standard's own pointer types). */
typedef struct {
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2ResetTYPE *Reset;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2DoStepTYPE *DoStep;
} unstick_master_fmi2_t;

/** The FMI 3.0 functions the master calls (the standard's own pointer types). */
typedef struct {
    fmi3InstantiateCoSimulationTYPE *InstantiateCoSimulation;
    fmi3FreeInstanceTYPE *FreeInstance;
    fmi3SetDebugLoggingTYPE *SetDebugLogging;
    fmi3EnterInitializationModeTYPE *EnterInitializationMode;
    fmi3ExitInitializationModeTYPE *ExitInitializationMode;
    fmi3EnterEventModeTYPE *EnterEventMode;
    fmi3UpdateDiscreteStatesTYPE *UpdateDiscreteStates;
    fmi3EnterStepModeTYPE *EnterStepMode;
    fmi3TerminateTYPE *Terminate;
    fmi3ResetTYPE *Reset;
    fmi3GetFloat64TYPE *GetFloat64;
    fmi3GetInt32TYPE *GetInt32;
    fmi3GetBooleanTYPE *GetBoolean;
    fmi3SetFloat64TYPE *SetFloat64;
    fmi3SetInt32TYPE *SetInt32;
    fmi3DoStepTYPE *DoStep;
} unstick_master_fmi3_t;

/** A master: the loaded library, its instance, the last message. The fields are private (the
 *  type is public so that the caller owns the storage); use the functions below. */
typedef struct {
    void *library;       /* the dlopen / LoadLibrary handle, NULL when closed */
    void *instance;      /* the FMU instance, NULL before the first run and after a failure */
    int fmi_version;
    int loop;
    int initialized;     /* the instance went through initialization (terminate before free) */
    int failed_status;   /* the status of the instance's failed call (fmiXDiscard and above;
                          * 0 none): after Error only free, after Fatal no call at all */
    int event_mode;      /* FMI 3.0: the instance is in Event Mode */
    int32_t seq;         /* the last impulse_seq set in this run */
    unstick_master_vrs_t vrs;
    unstick_master_fmi2_t f2;
    unstick_master_fmi3_t f3;
    fmi2CallbackFunctions callbacks2; /* FMI 2.0: kept alive with the instance */
    char library_path[UNSTICK_MASTER_STRING_MAX];
    char token[UNSTICK_MASTER_STRING_MAX];
    char resources[UNSTICK_MASTER_STRING_MAX];
    char instance_name[UNSTICK_MASTER_STRING_MAX];
    char log_line[UNSTICK_MASTER_MESSAGE_MAX]; /* the FMU's last log line of the current call */
    char message[UNSTICK_MASTER_MESSAGE_MAX];
} unstick_master_t;

/**
 * The runs of one chunk, as columns (every array has n_runs entries, or n_runs rows of a matrix
 * in row-major order). Run i:
 *   - the plant: after reset (or instantiation), FMI 2.0 fmi2SetupExperiment(start 0, no stop
 *     time), the n_params parameters param_vrs[j] = params[i*n_params + j] set in that order,
 *     enterInitializationMode (FMI 3.0: start time 0, no stop time), the inputs u[i], w[i],
 *     exitInitializationMode;
 *   - the controller: unstick_params_default(), then field controller_ids[j] set to
 *     controller[i*n_controller + j] with unstick_params_set() in that order, unstick_init();
 *   - the actuator: an impulse p is delivered only if finite and |p| <= max_impulse[i] (inf: no
 *     limit), else refused and counted;
 *   - the loop: n_steps[i] grid steps of step[i] seconds (t_n = n*step[i]);
 *   - the outcome: setpoint[i] (r) and band[i] (the convergence band, > 0) of the summary row.
 */
typedef struct {
    size_t n_runs;
    size_t n_params;
    const uint32_t *param_vrs;      /**< [n_params] */
    const double *params;           /**< [n_runs * n_params]; NULL if n_params == 0 */
    const double *u;                /**< [n_runs] */
    const double *w;                /**< [n_runs] */
    size_t n_controller;
    const int32_t *controller_ids;  /**< [n_controller], unstick_param_id_t values */
    const double *controller;       /**< [n_runs * n_controller]; NULL if n_controller == 0 */
    const double *max_impulse;      /**< [n_runs] */
    const double *step;             /**< [n_runs], finite and > 0 */
    const int64_t *n_steps;         /**< [n_runs], >= 1 */
    const double *setpoint;         /**< [n_runs] */
    const double *band;             /**< [n_runs] */
} unstick_master_runs_t;

/** One run's summary row (the sweep's outcome, and what `unstick run`'s summary derives). */
typedef struct {
    double final_x;        /**< x at the last grid point, m */
    double final_v;        /**< v at the last grid point, m/s */
    double final_error;    /**< |final_x - r|, m */
    double time_to_band;   /**< from when on every recorded point is within band of r, s; NaN
                                if the run ends outside the band */
    double max_ratio;      /**< largest |xi_{i+1} - r| / |xi_i - r| of successive stuck
                                positions (xi_i != r); NaN with fewer than two */
    int64_t impulses;      /**< impulses delivered to the plant */
    int64_t refused;       /**< impulses the actuator limit refused */
    int64_t missed;        /**< unanswered samples (0: the core answers every sample) */
    int64_t stick_events;  /**< the FMU's stick counter at the end */
    int64_t stuck_positions; /**< stuck episodes seen at the recorded points */
    int64_t do_steps;      /**< fmiXDoStep calls */
    int64_t event_points;  /**< early returns (event-driven: the recorded event instants) */
    int32_t status;        /**< UNSTICK_MASTER_OK, or why the run failed (then the rest is
                                undefined but do_steps and event_points, which count up to the
                                failure): UNSTICK_MASTER_ERR_*, or a controller core code */
    int32_t converged;     /**< 1: stuck at the end with |final_x - r| <= band */
} unstick_master_row_t;

/**
 * Optional per-run trace (for tests and `unstick run` comparisons): the first `capacity`
 * impulses (the time of the sample they answered -- their delivery instant -- and their value)
 * and stuck positions of every run; run i's entries start at i*capacity. The row's counts say
 * how many there were in all.
 */
typedef struct {
    size_t capacity;
    double *impulse_times;   /**< [n_runs * capacity] */
    double *impulse_values;  /**< [n_runs * capacity] */
    double *stuck_positions; /**< [n_runs * capacity] */
} unstick_master_trace_t;

/**
 * Load the FMU's library and resolve the FMI functions the master calls (no instance yet).
 * On any error *master is left closed (unstick_master_close() is still allowed) and, except for
 * UNSTICK_MASTER_ERR_NULL, unstick_master_message() says why.
 * Errors: UNSTICK_MASTER_ERR_NULL (master, spec or a string NULL), UNSTICK_MASTER_ERR_ARG
 * (version, loop, an empty instance name, a string longer than UNSTICK_MASTER_STRING_MAX),
 * UNSTICK_MASTER_ERR_LIBRARY.
 */
int unstick_master_open(unstick_master_t *master, const unstick_master_spec_t *spec);

/**
 * Run every run of *runs (see unstick_master_runs_t) and write rows[i] for run i (and its trace,
 * if `trace` is not NULL). A run that fails sets rows[i].status < 0 and the others still run.
 * Returns the number of failed runs (>= 0), or a negative code when nothing was run:
 * UNSTICK_MASTER_ERR_NULL (a required array NULL), UNSTICK_MASTER_ERR_CLOSED,
 * UNSTICK_MASTER_ERR_ARG (n_controller > UNSTICK_PARAM_COUNT).
 * Cost: the FMU's steps plus some hundred instructions per recorded point and per run.
 */
long unstick_master_run(unstick_master_t *master, const unstick_master_runs_t *runs,
                        unstick_master_row_t *rows, const unstick_master_trace_t *trace);

/** The last failure's text: the FMI call and the FMU's last log line ("" if none). Never NULL
 *  for a non-NULL master. */
const char *unstick_master_message(const unstick_master_t *master);

/** Free the instance (fmiXTerminate first, if it was initialized) and unload the library.
 *  Safe on a closed or never opened (zeroed) master, and twice. */
void unstick_master_close(unstick_master_t *master);

#ifdef __cplusplus
}
#endif

#endif /* UNSTICK_CMASTER_H */
