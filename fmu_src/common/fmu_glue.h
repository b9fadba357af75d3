/*
 * What the FMI 2.0 and FMI 3.0 Co-Simulation glue (fmu_src/fmi2/fmi2_cs.c, fmu_src/fmi3/fmi3_cs.c)
 * share: the instance core (name, logging switches, state-machine state, experiment times, the
 * model), log formatting and category filtering, the calling-sequence check against a state mask,
 * the communication-point checks of doStep, and the FMU-state blob (copy, check, serialize).
 *
 * Each standard's glue embeds a FmuEnv as the first member of its instance, fills in the hooks
 * (emit, alloc, dealloc, phase_of) and owns its own state bits and MASK_ table; nothing here knows
 * an fmi2 or fmi3 type. Return values: 0 on success, FMU_ERROR (negative) after logging an error.
 */
#ifndef UNSTICK_FMU_GLUE_H
#define UNSTICK_FMU_GLUE_H

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include "fmu_model.h"

/* Internal to the FMU binary (it exports the FMI functions only): hidden on ELF even where the
 * build does not say so (a source FMU built by the importer); PE exports what is dllexport. */
#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

/** Severity of a log line; each glue maps it onto its fmi2Status / fmi3Status. */
typedef enum { FMU_STATUS_OK = 0, FMU_STATUS_WARNING = 1, FMU_STATUS_ERROR = 3 } FmuStatusClass;

/** Deliver one formatted log line (plain text, no format directives) to the importer. */
typedef void (*FmuEmitFn)(FmuEnv *env, FmuStatusClass status, const char *category,
                          const char *message);

/** FmuEnv.magic of a live instance and of one fmiXFreeInstance has released. */
#define FMU_ENV_LIVE 0x4c495645u  /* "LIVE" */
#define FMU_ENV_FREED 0x46524545u /* "FREE" */

struct FmuEnv {
    /* First, 16 bytes that nothing reads after fmiXFreeInstance: allocators keep their free-list
     * links in the first bytes of a freed block (glibc's tcache, the Windows heap), so these may
     * be overwritten there and everything the double-free check reads lies after them. */
    double start_time, stop_time;           /**< s */
    uint32_t magic;                         /**< FMU_ENV_LIVE, FMU_ENV_FREED once released */
    FmuEmitFn emit;                         /**< the standard's logger call */
    void *(*alloc)(FmuEnv *env, size_t n);  /**< zeroed memory for FMU states, or NULL */
    void (*dealloc)(FmuEnv *env, void *p);  /**< releases what alloc returned */
    FmuPhase (*phase_of)(unsigned state);   /**< model phase of a state-machine state */
    unsigned stateful;                      /**< states in which an FMU state may be taken */
    char name[128];                         /**< instance name (truncated to 127 bytes) */
    int category_on[FMU_LOG_N];             /**< per category, in FmuLogCategory order */
    unsigned state;                         /**< one bit of the standard's state machine */
    int stop_time_defined;
    Model model;
};

/** Log category names, in FmuLogCategory order (as declared in both modelDescription.xml). */
extern const char *const fmu_category_names[FMU_LOG_N];

/** Zero env, mark it live, set the name (NULL: "?"), the emit hook, the model's start values and
 *  the categories: every one on if logging_on, else none but logStatusError when errors_on
 *  (FMI 2.0 reports errors whatever loggingOn; FMI 3.0's loggingOn = false allows no call at
 *  all). The caller sets the other hooks and the state. */
void fmu_env_init(FmuEnv *env, const char *name, int logging_on, int errors_on, FmuEmitFn emit);

/** fmiXFreeInstance: 1 if env is a live instance (now marked freed: the caller releases its
 *  memory); 0 after logging "fn: instance freed before" for an instance this FMU has released
 *  (reading it is what a second free would read anyway: its memory is not yet reused if the
 *  mark is still there), and 0, without a word, for anything else. env may be NULL. */
int fmu_env_release(FmuEnv *env, const char *fn);

/** vsnprintf into buf of n > 0 bytes (truncating; always NUL-terminated). */
void fmu_vformat(char *buf, size_t n, const char *fmt, va_list ap);

/** 1 (after logging "fn: not allowed in the current state") if env is NULL or env->state is not
 *  in allowed, else 0. */
int fmu_bad_state(FmuEnv *env, const char *fn, unsigned allowed);

/** fmu_bad_state for an env that is not NULL, its test inline: the calls of every get, set and
 *  step pay no function call for it (evaluates env and allowed twice). */
#define FMU_BAD_STATE(env, fn, allowed) \
    ((((env)->state & (allowed)) == 0u) && fmu_bad_state((env), (fn), (allowed)))

/** 1 (after logging "fn: argument arg is NULL") if n > 0 and p is NULL, else 0. */
int fmu_null_arg(FmuEnv *env, const char *fn, const char *arg, const void *p, size_t n);

/** A function kept out of line (its caller's fast path then sets up no frame for it); nothing
 *  where the compiler has no such attribute. */
#if defined(__GNUC__)
#define FMU_NOINLINE __attribute__((noinline))
#elif defined(_MSC_VER)
#define FMU_NOINLINE __declspec(noinline)
#else
#define FMU_NOINLINE
#endif

/** fmu_null_arg with its test inline (evaluates p and n twice). */
#define FMU_NULL_ARG(env, fn, arg, p, n) \
    ((n) > 0 && (p) == NULL && fmu_null_arg((env), (fn), (arg), (p), (n)))

/** A set call of n values is all or nothing (a refused value leaves every variable as it was):
 *  the model to set them into -- for n <= 1 the instance's own (a model that refuses a value
 *  changes nothing: fmu_model.h), else *staged, a copy of it -- and fmu_set_commit(env, m) once
 *  every value was taken. */
Model *fmu_set_begin(FmuEnv *env, size_t n, Model *staged);
/** Keep what was set into m, the model fmu_set_begin returned. */
void fmu_set_commit(FmuEnv *env, const Model *m);

/** fmiXSetDebugLogging, as both standards define it: switch the named categories on or off
 *  (n == 0: all of them); the others keep their setting. An unknown name is refused with
 *  FMU_ERROR and nothing changes. */
int fmu_set_debug_logging(FmuEnv *env, const char *fn, int logging_on, size_t n,
                          const char *const categories[]);

/** fmiXDoStep argument checks: t finite and equal to the model time (to 1e-9 relative, so that
 *  t = n*h and accumulated t += h both pass), h > 0 finite, t + h not beyond a defined stop time
 *  (1e-12 relative). Logs the offending argument and returns FMU_ERROR. */
int fmu_check_step(FmuEnv *env, const char *fn, double t, double h);

/** fmu_check_step with the test of an ordinary step inline (t is the model time exactly, h > 0
 *  finite, t + h within a defined stop time): it pays no function call; anything else goes to
 *  fmu_check_step, which logs what is wrong (evaluates its arguments twice). */
#define FMU_CHECK_STEP(env, fn, t, h)                                                            \
    (((t) == model_time(&(env)->model) && fabs(t) <= DBL_MAX && (h) > 0.0 && (h) <= DBL_MAX &&   \
      (!(env)->stop_time_defined || (t) + (h) <= (env)->stop_time))                              \
         ? FMU_OK                                                                                \
         : fmu_check_step((env), (fn), (t), (h)))

/** Serialized FMU state: this header, then the Model bytes. */
typedef struct {
    uint32_t magic;   /**< MODEL_STATE_MAGIC */
    uint32_t version; /**< MODEL_STATE_VERSION */
    uint32_t size;    /**< sizeof(Model) */
    uint32_t state;   /**< the state-machine bit saved with it (fmi2 and fmi3 bits differ) */
} FmuStateHeader;

typedef struct {
    FmuStateHeader header;
    Model model;
} FmuSavedState;

/** fmiXGetFMUState: copy the instance into *state (allocated with env->alloc if NULL). */
int fmu_state_get(FmuEnv *env, const char *fn, void **state);
/** fmiXSetFMUState: check the saved state (header, one stateful state bit, model_check_state) and
 *  restore it; a rejected state changes nothing. */
int fmu_state_set(FmuEnv *env, const char *fn, const void *state);
/** fmiXFreeFMUState: release *state (NULL is fine) and set it to NULL. */
int fmu_state_free(FmuEnv *env, void **state);
/** Size in bytes of a serialized state. */
size_t fmu_state_size(void);
/** Serialize state into buf of size bytes (size >= fmu_state_size()). */
int fmu_state_serialize(FmuEnv *env, const char *fn, const void *state, unsigned char *buf,
                        size_t size);
/** Deserialize size bytes (exactly fmu_state_size(), checked as fmu_state_set does) into *state
 *  (allocated if NULL). */
int fmu_state_deserialize(FmuEnv *env, const char *fn, const unsigned char *buf, size_t size,
                          void **state);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif
