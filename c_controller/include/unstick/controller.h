/*
 * unstick -- impulsive friction controller core (portable C99).
 *
 * Orlov, Santiesteban, Aguilar, "Impulsive Control of a Mechanical Oscillator with Friction",
 * ACC 2009, eq. 8, generalised to a set-point r, a spring neutral x0 and a spring preload D
 * (docs/spec.md §3).  With the model estimates m, k, alpha, x0, D of the controller and the spring
 * energy U(x) = k/2 (x - x0)^2 + D |x - x0|, a mass stuck at xi receives the momentum
 *
 *     p(xi) = sign(r - xi) * sqrt( max(0, 2 m (alpha |r - xi| + U(r) - U(xi))) )
 *
 * which, disturbance-free, carries it to r and brings it to rest exactly there.
 *
 * Rules of this core: C99, no heap, no stdio, no globals, no OS calls, no asserts.  Every function
 * is reentrant; all data lives in caller-owned structs.  Errors are negative return codes
 * (UNSTICK_ERR_*), never undefined behaviour.  The real type is chosen at compile time with
 * -DUNSTICK_REAL=float (MCU with a single-precision FPU) or -DUNSTICK_REAL=double (default).
 *
 * Units: SI throughout (m, kg, N, N/m, N*s); time is an unsigned 32-bit count of microseconds
 * supplied by the caller, compared wrap-safely (consecutive samples must be less than 2^31 us,
 * about 35 minutes, apart; longer durations are accumulated per sample, saturating).
 *
 * Worst-case cost figures below are for the default double build on x86-64 (callgrind) and the
 * float build on Cortex-M4F; see docs/performance.md for the measured values.
 */
#ifndef UNSTICK_CONTROLLER_H
#define UNSTICK_CONTROLLER_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------------------
 * Real type: -DUNSTICK_REAL=float or -DUNSTICK_REAL=double (default).
 * UNSTICK_REAL_IS_FLOAT is 1 for float, 0 for double.
 */
#ifndef UNSTICK_REAL
#define UNSTICK_REAL double
#endif
#define UNSTICK_IS_float 1
#define UNSTICK_IS_double 2
#define UNSTICK_CAT_(a, b) a##b
#define UNSTICK_CAT(a, b) UNSTICK_CAT_(a, b)
#if UNSTICK_CAT(UNSTICK_IS_, UNSTICK_REAL) == 1
#define UNSTICK_REAL_IS_FLOAT 1
#elif UNSTICK_CAT(UNSTICK_IS_, UNSTICK_REAL) == 2
#define UNSTICK_REAL_IS_FLOAT 0
#else
#error "UNSTICK_REAL must be float or double"
#endif

/** The real type of all physical quantities. */
typedef UNSTICK_REAL unstick_real_t;

/** Largest magnitude accepted for any position, model parameter or sample (SI units).  Bounds
 *  every intermediate of the law below 1e25, far from overflow even in float. */
#define UNSTICK_VALUE_MAX 1.0e6
/** Largest accepted retry_limit. */
#define UNSTICK_RETRY_LIMIT_MAX 255u
/** Largest accepted dwell_us / retry_timeout_us (2^31 - 1 us, wrap-safe comparisons). */
#define UNSTICK_INTERVAL_MAX_US 2147483647u

/* ---------------------------------------------------------------------------------------------
 * Error codes: 0 is success, every error is negative, every magnitude is at most 63 (it travels in
 * the 6-bit CAN EcuStatus.LastError).  Ranges are disjoint across the C code base:
 *   -2 .. -8    the core's general codes below;
 *   -16 .. -30  per-parameter codes, UNSTICK_ERR_PARAM_BASE - <parameter id>;
 *   -32 .. -36  CAN E2E (UNSTICK_E2E_ERR_*, unstick/can_e2e.h; never returned by the core or node);
 *   -40 .. -41  parameter text parsing (UNSTICK_ERR_TEXT_*, unstick/param_text.h);
 *   -96 .. -103 the C co-simulation master (UNSTICK_MASTER_ERR_*, c_master unstick/cmaster.h).
 * -1 is never used, so a stray "-1 = failed" from some other convention cannot be mistaken for a
 * specific reason (the convention of OpenCyphal/libcanard).
 */
#define UNSTICK_OK 0
/** The state was not initialised by a successful unstick_init(). */
#define UNSTICK_ERR_NOT_READY (-2)
/** Position sample is NaN, infinite or |x| > UNSTICK_VALUE_MAX: sample ignored, no impulse. */
#define UNSTICK_ERR_SAMPLE (-3)
/** Time stamp lies before the previous accepted one (difference >= 2^31 us): sample ignored. */
#define UNSTICK_ERR_TIME (-4)
/** Fault: still stuck after the first shot and retry_limit re-fires, each retry_timeout_us. */
#define UNSTICK_ERR_STILL_STUCK (-5)
/** Fault: stuck outside the law's zone (argument <= 0) with p_min = 0: no impulse toward r can
 *  be sized.  Configure p_min (the actuator's smallest impulse). */
#define UNSTICK_ERR_NO_IMPULSE (-6)
/** Unknown parameter id (unstick_params_set()) or name (unstick_param_id()). */
#define UNSTICK_ERR_PARAM_ID (-7)
/** A required pointer argument was NULL. */
#define UNSTICK_ERR_NULL (-8)
/** Base of the per-parameter error codes: the code of parameter id i is
 *  UNSTICK_ERR_PARAM_BASE - i, so the failing field is UNSTICK_ERR_PARAM_BASE - code. */
#define UNSTICK_ERR_PARAM_BASE (-16)

/** Parameter ids, in the order of unstick_params_t (also the CAN EcuParam ParamId and the order of
 *  the Python ControllerParams fields). */
typedef enum {
    UNSTICK_PARAM_M_HAT = 0,
    UNSTICK_PARAM_K_HAT = 1,
    UNSTICK_PARAM_ALPHA_HAT = 2,
    UNSTICK_PARAM_ALPHA0 = 3,
    UNSTICK_PARAM_X0_HAT = 4,
    UNSTICK_PARAM_D_HAT = 5,
    UNSTICK_PARAM_SETPOINT = 6,
    UNSTICK_PARAM_TOLERANCE = 7,
    UNSTICK_PARAM_P_MIN = 8,
    UNSTICK_PARAM_P_MAX = 9,
    UNSTICK_PARAM_DWELL_US = 10,
    UNSTICK_PARAM_RETRY_TIMEOUT_US = 11,
    UNSTICK_PARAM_RETRY_LIMIT = 12,
    UNSTICK_PARAM_USE_STUCK_FLAG = 13,
    UNSTICK_PARAM_POSITION_RESOLUTION = 14,
    UNSTICK_PARAM_COUNT = 15
} unstick_param_id_t;

/** The error code of parameter `id` (a constant expression for a constant id). */
#define UNSTICK_ERR_PARAM(id) (UNSTICK_ERR_PARAM_BASE - (int)(id))

#define UNSTICK_ERR_M_HAT UNSTICK_ERR_PARAM(UNSTICK_PARAM_M_HAT)         /**< not in (0, VALUE_MAX] */
#define UNSTICK_ERR_K_HAT UNSTICK_ERR_PARAM(UNSTICK_PARAM_K_HAT)         /**< not in [0, VALUE_MAX] */
#define UNSTICK_ERR_ALPHA_HAT UNSTICK_ERR_PARAM(UNSTICK_PARAM_ALPHA_HAT) /**< not in (0, VALUE_MAX] */
#define UNSTICK_ERR_ALPHA0 UNSTICK_ERR_PARAM(UNSTICK_PARAM_ALPHA0)       /**< not in [0, alpha_hat/2) */
#define UNSTICK_ERR_X0_HAT UNSTICK_ERR_PARAM(UNSTICK_PARAM_X0_HAT)       /**< |x0_hat| > VALUE_MAX, NaN */
#define UNSTICK_ERR_D_HAT UNSTICK_ERR_PARAM(UNSTICK_PARAM_D_HAT)         /**< not in [0, VALUE_MAX] */
#define UNSTICK_ERR_SETPOINT UNSTICK_ERR_PARAM(UNSTICK_PARAM_SETPOINT)   /**< |r| > VALUE_MAX, NaN */
#define UNSTICK_ERR_TOLERANCE UNSTICK_ERR_PARAM(UNSTICK_PARAM_TOLERANCE) /**< not in [0, VALUE_MAX] */
#define UNSTICK_ERR_P_MIN UNSTICK_ERR_PARAM(UNSTICK_PARAM_P_MIN)         /**< not in [0, VALUE_MAX] */
#define UNSTICK_ERR_P_MAX UNSTICK_ERR_PARAM(UNSTICK_PARAM_P_MAX) /**< NaN, <= 0, < p_min (+inf ok) */
#define UNSTICK_ERR_DWELL_US UNSTICK_ERR_PARAM(UNSTICK_PARAM_DWELL_US) /**< > INTERVAL_MAX_US */
#define UNSTICK_ERR_RETRY_TIMEOUT_US \
    UNSTICK_ERR_PARAM(UNSTICK_PARAM_RETRY_TIMEOUT_US) /**< 0 or > INTERVAL_MAX_US */
#define UNSTICK_ERR_RETRY_LIMIT \
    UNSTICK_ERR_PARAM(UNSTICK_PARAM_RETRY_LIMIT) /**< > UNSTICK_RETRY_LIMIT_MAX */
#define UNSTICK_ERR_USE_STUCK_FLAG \
    UNSTICK_ERR_PARAM(UNSTICK_PARAM_USE_STUCK_FLAG) /**< (unstick_params_set) not 0 or 1 */
#define UNSTICK_ERR_POSITION_RESOLUTION \
    UNSTICK_ERR_PARAM(UNSTICK_PARAM_POSITION_RESOLUTION) /**< not in [0, VALUE_MAX] */

/* ---------------------------------------------------------------------------------------------
 * Parameters (kept apart from the state; validated by unstick_params_validate()).
 * unstick_params_default() gives the paper's set-up: m = k = alpha = 1, x0 = D = r = 0, no
 * tolerance band, no minimum impulse, no saturation, no dwell.
 */
typedef struct {
    unstick_real_t m_hat;        /**< mass estimate, kg, (0, VALUE_MAX]; default 1 */
    unstick_real_t k_hat;        /**< spring stiffness estimate, N/m, [0, VALUE_MAX]; default 1 */
    unstick_real_t alpha_hat;    /**< kinetic friction level estimate, N, (0, VALUE_MAX]; 1 */
    unstick_real_t alpha0;       /**< disturbance bound the design assumes, N, [0, alpha_hat/2);
                                      validated only (the law does not use it); default 0 */
    unstick_real_t x0_hat;       /**< spring neutral position estimate, m; default 0 */
    unstick_real_t D_hat;        /**< spring preload at x0, N, [0, VALUE_MAX]; default 0 */
    unstick_real_t setpoint;     /**< set-point r, m; default 0 */
    unstick_real_t tolerance;    /**< half-width of the band |x - r| <= tolerance in which the
                                      controller never fires, m, >= 0; default 0 */
    unstick_real_t p_min;        /**< minimum impulse = actuator resolution, N*s, >= 0: every
                                      non-zero command has |p| >= p_min, and where the law's
                                      argument is <= 0 the command is p_min toward r; default 0 */
    unstick_real_t p_max;        /**< maximum impulse (saturation), N*s, > 0, >= p_min, may be
                                      +inf; default +inf */
    uint32_t dwell_us;           /**< the mass must be seen stuck this long before firing, us;
                                      default 0 (fire on the first stuck sample) */
    uint32_t retry_timeout_us;   /**< after a shot, if still stuck this long, re-fire, us, >= 1;
                                      default 1000000 */
    uint32_t retry_limit;        /**< re-fires per stuck episode before FAULT, 0..255; default 3 */
    bool use_stuck_flag;         /**< true: trust the plant's stuck flag; false: detect stuck from
                                      position alone (unchanged within position_resolution);
                                      default true */
    unstick_real_t position_resolution; /**< m, >= 0: positions closer than this count as
                                      "unchanged" (stuck detector and motion check); default 0 */
} unstick_params_t;

/** Controller states (also the CAN EcuStatus Mode and the Python ControllerState values). */
typedef enum {
    UNSTICK_STATE_IDLE = 0,      /**< moving, or not yet seen stuck */
    UNSTICK_STATE_DWELL = 1,     /**< stuck (candidate), waiting out dwell_us */
    UNSTICK_STATE_FIRED = 2,     /**< fired this episode; waiting to see motion */
    UNSTICK_STATE_CONVERGED = 3, /**< stuck inside the tolerance band: nothing to do */
    UNSTICK_STATE_FAULT = 4      /**< retries exhausted or no impulse possible; left by
                                      unstick_reset() or unstick_init() */
} unstick_state_id_t;

/**
 * Controller state: fixed size (24 B for double, 16 B for float on common ABIs; <= 64 B is
 * checked at compile time), owned by the caller, opaque in meaning -- use the functions below.  Must be set up by
 * unstick_init() before unstick_step().
 */
typedef struct {
    unstick_real_t x_ref;  /**< position at the start of the current still run / episode, m */
    uint32_t t_last_us;    /**< time stamp of the last accepted sample, us */
    uint32_t timer_us;     /**< time since the episode start or the last shot (saturating), us */
    int8_t error;          /**< fault reason while in UNSTICK_STATE_FAULT, else 0 */
    uint8_t state;         /**< an unstick_state_id_t */
    uint8_t retries;       /**< re-fires done in this episode */
    uint8_t flags;         /**< internal: ready, have time stamp, have reference position */
} unstick_state_t;

/** Result of one sample. */
typedef struct {
    unstick_real_t impulse; /**< momentum to deliver now, N*s (signed); 0 unless fire */
    int32_t error;          /**< UNSTICK_OK or a negative UNSTICK_ERR_* code */
    uint8_t state;          /**< unstick_state_id_t after this sample */
    bool fire;              /**< true: deliver `impulse` now (at most once per call) */
} unstick_decision_t;

/**
 * Fill *params with the defaults (the paper's set-up, see unstick_params_t).
 * Errors: UNSTICK_ERR_NULL.  Cost: O(1), a few stores.
 */
int unstick_params_default(unstick_params_t *params);

/**
 * Check every field of *params against its documented range.
 * Returns UNSTICK_OK or the code of the first invalid field in id order (UNSTICK_ERR_M_HAT ...
 * UNSTICK_ERR_POSITION_RESOLUTION), or UNSTICK_ERR_NULL.  Cost: O(1), no loops, under 80
 * instructions on x86-64.
 */
int unstick_params_validate(const unstick_params_t *params);

/**
 * Set one field by id from a real value (as carried by CAN EcuParam frames).  Integer fields
 * need an integral value in their range, use_stuck_flag needs 0 or 1; real fields are stored as
 * given (range checks are left to unstick_params_validate(), which must be called before
 * unstick_init()).  On error *params is unchanged.
 * Errors: UNSTICK_ERR_NULL, UNSTICK_ERR_PARAM_ID, the field's UNSTICK_ERR_<FIELD> (NaN/inf or
 * out of range for an integer/bool field).  Cost: O(1).
 */
int unstick_params_set(unstick_params_t *params, unstick_param_id_t id, unstick_real_t value);

/**
 * The name of parameter `id` as in unstick_params_t ("m_hat" ... "position_resolution"; also the
 * CAN EcuParam signal and the Python ControllerParams field), or NULL for an id outside
 * 0..UNSTICK_PARAM_COUNT-1.  The one table of parameter names in C.  Cost: O(1).
 */
const char *unstick_param_name(int id);

/**
 * The id of the parameter called name[0..len-1] (not NUL-terminated, exact match), or
 * UNSTICK_ERR_PARAM_ID.  name == NULL gives UNSTICK_ERR_NULL.  Cost: O(UNSTICK_PARAM_COUNT) string
 * compares.
 */
int unstick_param_id(const char *name, unsigned int len);

/**
 * The impulse law of docs/spec.md §3 with the practical limits: returns 0 inside the tolerance
 * band |xi - r| <= tolerance; otherwise sign(r - xi) * min(p_max, max(p_min, sqrt(max(0, A))))
 * with A = 2 m_hat (alpha_hat |r - xi| + U(r) - U(xi)).  So A < 0 gives p_min toward r, and
 * 0 if p_min = 0.  Units: xi in m, result in N*s.
 * Preconditions: *params valid (unstick_params_validate() == UNSTICK_OK) -- otherwise the
 * result is 0.  xi must be finite with |xi| <= UNSTICK_VALUE_MAX, else the result is 0.
 * Errors: none reported (returns 0); use unstick_step() for error status.
 * Cost: O(1), one square root; 131 instructions on x86-64 (callgrind), including the parameter
 * validation it repeats on every call (unstick_step does not).
 */
unstick_real_t unstick_impulse_law(const unstick_params_t *params, unstick_real_t xi);

/**
 * Validate *params and put *state into IDLE with no history.  On a parameter error *state is
 * put into FAULT with that error (every unstick_step() then returns it, no impulse) and the code
 * is returned.  *params must stay unchanged while it is used with *state; after changing it call
 * unstick_init() again.
 * Errors: UNSTICK_ERR_NULL, UNSTICK_ERR_<FIELD>.  Cost: O(1): one validation and a few stores.
 */
int unstick_init(unstick_state_t *state, const unstick_params_t *params);

/**
 * Leave any state (FAULT included) for IDLE and forget the history (time stamp, reference
 * position, retries).  A state whose unstick_init() failed stays in FAULT (re-init instead).
 * Errors: UNSTICK_ERR_NULL, UNSTICK_ERR_NOT_READY.  Cost: O(1).
 */
int unstick_reset(unstick_state_t *state);

/**
 * Feed one sample and get the decision.
 *   t_us   sample time, us (uint32, wraps); must not go back by >= 2^31 us from the last
 *          accepted sample.
 *   x      measured position, m, finite, |x| <= UNSTICK_VALUE_MAX.
 *   stuck  the plant's stuck flag (v == 0 held); ignored when params->use_stuck_flag is false.
 *   params the same valid parameters given to unstick_init().
 *   out    receives the decision (always written when non-NULL).
 * Behaviour: a stuck episode starts at the first stuck sample (flag mode) or at the sample that
 * a still run of positions within position_resolution began (position mode); it ends when the
 * flag drops or the position leaves that resolution.  Once stuck for dwell_us: inside the band ->
 * CONVERGED, else fire unstick_impulse_law(x) once -> FIRED (if that is 0 -- beyond the law's
 * zone with p_min = 0 -- FAULT with UNSTICK_ERR_NO_IMPULSE instead).  While FIRED and still stuck after
 * retry_timeout_us: re-fire (law at the current x), up to retry_limit times, then FAULT
 * (UNSTICK_ERR_STILL_STUCK).  Seen motion ends the episode (-> IDLE) and a new one may start on
 * the same sample.
 * Returns out->error: UNSTICK_OK, UNSTICK_ERR_NULL, UNSTICK_ERR_NOT_READY, UNSTICK_ERR_SAMPLE,
 * UNSTICK_ERR_TIME (the sample is ignored, state unchanged, no impulse), or the fault code
 * (UNSTICK_ERR_STILL_STUCK, UNSTICK_ERR_NO_IMPULSE, a parameter code) while in FAULT.
 * Cost: O(1), no loops; measured on x86-64 (callgrind, -O3): 63 instructions for a moving sample,
 * 70 while waiting out the dwell, 130 for a firing sample (law + one square root); on
 * Cortex-M4F 24 B of stack.  See docs/performance.md.
 */
int unstick_step(unstick_state_t *state, const unstick_params_t *params, uint32_t t_us,
                 unstick_real_t x, bool stuck, unstick_decision_t *out);

#ifdef __cplusplus
}
#endif

#endif /* UNSTICK_CONTROLLER_H */
