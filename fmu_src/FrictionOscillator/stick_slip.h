/*
 * Exact event-driven stick-slip solver for
 *
 *   m*x'' = -k*(x - x0) - D*sgn(x - x0) - b*x' - F_f + f(t) + A*sin(omega*t + phi)
 *
 * with Coulomb friction F_f (kinetic level alpha while slipping, static level alpha_s while stuck,
 * Filippov/Karnopp), a spring preload D at x0 (set-valued [-D, D] at x = x0) and an external
 * forcing f(t), the sum of two straight-line inputs (u and w). Between events the motion is the
 * closed form of one linear ODE (a "segment"); events (stick, breakaway, reversal, x0 crossing) are
 * located to adjacent doubles. See docs/architecture.md ("The exact solver").
 *
 * This unit knows nothing of FMI: it owns its state (SsState, plain data, copied byte for byte),
 * takes parameters and inputs as plain structs, reports every event through a callback, and never
 * allocates. Units: SI (kg, N/m, N, N*s/m, m, m/s, s, rad/s, rad).
 */
#ifndef UNSTICK_STICK_SLIP_H
#define UNSTICK_STICK_SLIP_H

/* Internal to the binary that embeds the solver (an FMU exports the FMI functions only): hidden on
 * ELF even where the build does not say so; PE exports only what is dllexport. */
#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

/** Parameters of the plant (validated by the caller: m > 0, k, b, D >= 0, alpha_s >= alpha > 0,
 * all finite and the derived rates k/m, b/m finite). */
typedef struct {
    double m;           /**< mass (kg) */
    double k;           /**< spring stiffness (N/m) */
    double alpha;       /**< kinetic Coulomb friction level (N) */
    double alpha_s;     /**< static (breakaway) friction level (N), >= alpha */
    double b;           /**< viscous friction coefficient (N*s/m) */
    double x0;          /**< spring neutral position (m) */
    double D;           /**< spring preload at x0 (N) */
    double w_amplitude; /**< amplitude A of the internal sinusoid (N) */
    double w_omega;     /**< its angular frequency omega (rad/s), absolute time t */
    double w_phase;     /**< its phase phi (rad) */
} SsParams;

/** One straight-line input: value(t) = value + der * (t - t_anchor). */
typedef struct {
    double value;    /**< value at t_anchor (N) */
    double der;      /**< slope (N/s) */
    double t_anchor; /**< anchor time (s) */
} SsLine;

/** The external forcing f(t) = u(t) + w(t), two straight lines (kept apart: both are inputs). */
typedef struct {
    SsLine u, w;
} SsInputs;

/** Event function of the current segment at time t (cache: the end of one step is the start of
 * the next; the values are exactly those a re-evaluation would give). */
typedef struct {
    int valid;
    double t;  /**< time of the cached values (s) */
    double g;  /**< event function */
    double dg; /**< its time derivative (0 where nothing reads it: see stop_has_minima) */
    double dx; /**< x(t) - x_seg (m), slipping segments only */
    double v;  /**< v(t) (m/s), slipping segments only */
} SsEventCache;

/** A complex number as a pair of reals (no <complex.h>: MSVC has no C99 complex type). */
typedef struct {
    double re, im;
} SsComplex;

/**
 * The constants of the current segment's closed form, derived from its origin (t_seg, x_seg,
 * v_seg, f0, f1, mode, sigma) and the parameters (stick_slip.c, seg_build): kept in SsState as a
 * cache (SsState.seg_valid), built once per segment instead of once per step. Every byte is
 * determined by what it is derived from (the struct is cleared before it is built, and its
 * layout has no padding: doubles, then four ints), so a copy can be checked against a rebuild
 * byte for byte (ss_cache_consistent).
 */
typedef struct {
    double m, k, b;
    double t0, xs, vs;          /**< origin */
    double x0;                  /**< spring neutral position */
    double f0, f1;              /**< forcing f(tau) = f0 + f1 tau (u + w, plus a constant sinusoid) */
    double r0;                  /**< k x0 - D sigma - mode alpha + f0: constant right-hand side */
    double A, om, ph;           /**< internal sinusoid A sin(om tau + ph), om >= 0 */
    double wn, wn2, gam, wd, beta, r1, r2;
    double F0;                  /**< r0 - k*xs: net force at the start (N) */
    double R;                   /**< largest characteristic rate (1/s) */
    SsComplex lam, rn, rf;      /**< i*omega; characteristic roots nearest to / farthest from it */
    SsComplex eph;              /**< exp(i*ph) */
    double cA, wbar, dlt, cosph;
    double Fs, thr;             /**< stuck: F(tau) = Fs + f0 + f1 tau + A sin(om tau + ph); threshold */
    double rate;                /**< sampling rate of the event search (1/s) */
    int mode, sigma;
    int hom;                    /**< damping class */
    int sin_special;            /**< b == 0, k > 0: exact sinc forced response */
} SsSegment;

/** Mode values: slipping left/right, stuck; SS_MODE_NONE before the first segment. */
enum { SS_MODE_LEFT = -1, SS_MODE_STUCK = 0, SS_MODE_RIGHT = 1, SS_MODE_NONE = 2 };

/** Solver state (plain data, no pointers). */
typedef struct {
    /* current segment: motion since (t_seg, x_seg, v_seg) in a fixed mode */
    double t_seg, x_seg, v_seg;
    double f0, f1; /**< forcing f = u + w at t_seg (N) and its slope (N/s) */
    int mode;      /**< SS_MODE_* */
    int sigma;     /**< sgn(x - x0) during the segment (0: stuck exactly at x0, or D = 0) */
    SsEventCache ev;
    /* state at the current time */
    double time, x, v;
    int stick_events; /**< entries into stick mode */
    /* Zeno tail (tail = 1): the excursions about x0 that remain after the segment start
     * (t_seg, x0, v_seg) are below the position resolution and summed in closed form; until
     * t_tail the mass is at x = x0 (v = v_seg at t_seg, 0 after it) in mode `mode`, at t_tail it
     * goes on from (x0, v_tail): at rest (v_tail = 0, the Filippov solution has arrived) or
     * leaving x0 with v_tail into the side where the excursions are resolved again */
    int tail;
    double t_tail, v_tail;
    /* the current segment's constants (seg_valid = 1), a cache: cleared with every new origin
     * (the last two members: a copy of what comes before them is a state without the cache) */
    int seg_valid;
    SsSegment seg;
} SsState;

/** Kinds of events reported through SsEventFn. */
typedef enum {
    SS_EVENT_MODE = 0,      /**< the friction mode changed (stick, slip, reversal): new mode */
    SS_EVENT_BREAKAWAY = 1, /**< a stuck mass breaks loose: |force| > threshold (the following
                                 SS_EVENT_MODE reports the direction) */
    SS_EVENT_CROSSING = 2,  /**< the mass crosses x0 while slipping (D > 0) */
    SS_EVENT_ZENO = 3,      /**< the excursions about x0 fell below the time resolution: the
                                 velocity is set to 0 at x0 */
    SS_EVENT_ZENO_TAIL = 4  /**< the excursions about x0 fell below the position resolution:
                                 the rest of the Zeno sequence is summed in closed form and ends
                                 at t_end (SsState.tail) */
} SsEventKind;

/** One event, at time t, state after the event unless said otherwise. */
typedef struct {
    SsEventKind kind;
    double t;         /**< event time (s) */
    double x;         /**< position (m) */
    double v;         /**< velocity (m/s): for SS_EVENT_CROSSING the crossing velocity */
    int mode;         /**< friction mode after the event (SS_MODE_*) */
    double force;     /**< SS_EVENT_BREAKAWAY: |force on the stuck mass| (N) */
    double threshold; /**< SS_EVENT_BREAKAWAY: the threshold it exceeded (N) */
    double t_end;     /**< SS_EVENT_ZENO_TAIL: when the tail ends (s) */
} SsEvent;

/**
 * Event callback: called for every event, in time order, with the state already consistent
 * after the event. Return non-zero to ask ss_advance to stop at that event's time (honoured once
 * every event at that time is processed); the return value is ignored by ss_start_segment.
 */
typedef int (*SsEventFn)(void *ctx, const SsEvent *event);

/** Where events go; fn == NULL: nowhere. */
typedef struct {
    SsEventFn fn;
    void *ctx;
} SsEventSink;

/** Result codes of ss_advance. */
enum {
    SS_OK = 0,                   /**< reached tend */
    SS_STOPPED = 1,              /**< the callback asked to stop; state at the event time */
    SS_ERR_TOO_MANY_EVENTS = -2, /**< more than SS_MAX_EVENTS_PER_STEP events before tend */
    SS_ERR_EVALUATIONS = -3,     /**< the event search needed more than SS_MAX_EVALUATIONS
                                      evaluations of the event functions before tend */
    SS_ERR_RESOLUTION = -4       /**< the motion is faster than the time resolution: a
                                      sub-interval of 0.5/rate is below half an ulp of t */
};

/** Most events ss_advance handles in one call. */
#define SS_MAX_EVENTS_PER_STEP 100000

/** Most evaluations of event functions in one ss_advance (each a closed-form evaluation of the
 * segment, some 0.1-0.3 us): bounds the time of a step for every admissible parameter set. */
#define SS_MAX_EVALUATIONS 1000000L

/** What one ss_advance cost, and where it gave up. */
typedef struct {
    long evaluations; /**< evaluations of event functions (<= SS_MAX_EVALUATIONS) */
    double t_error;            /**< on an error: the time reached (s) */
    double rate;               /**< on an error: the fastest rate of the segment there (1/s) */
} SsDiagnostics;

/** Forcing f(t) = u(t) + w(t) (N), without the internal sinusoid. */
double ss_forcing_at(const SsInputs *in, double t);

/**
 * Start a new segment at (t, x, v): slipping if v != 0, else the stick test (Filippov/Karnopp):
 * stuck if the force on the resting mass is within the static threshold, else slipping from rest
 * in the direction of the force. Sets time, x, v; counts a stick event on entering stick mode;
 * reports SS_EVENT_MODE if the mode changed. The forcing line is taken from `in` at t. A mass
 * leaving x0 (x == x0, D > 0) on an excursion below the position resolution starts a Zeno tail
 * (SS_EVENT_ZENO_TAIL). Ends a Zeno tail in progress (an impulse).
 */
void ss_start_segment(SsState *s, const SsParams *p, const SsInputs *in, double t, double x,
                      double v, const SsEventSink *sink);

/**
 * The inputs changed at the current time s->time: ss_start_segment from the current state
 * (s->time, s->x, s->v) with them, except inside a Zeno tail (s->tail), which goes on: its course
 * below the position resolution was fixed at its start, and the new inputs act from its end
 * (s->t_tail) on.
 */
void ss_inputs_changed(SsState *s, const SsParams *p, const SsInputs *in,
                       const SsEventSink *sink);

/**
 * Advance the current segment from s->time = ta to tend > ta, handling every event in between,
 * in bounded time: at most SS_MAX_EVENTS_PER_STEP events and SS_MAX_EVALUATIONS evaluations, and
 * every sub-interval of the event search advances t by at least one ulp.
 * Returns SS_OK (state at tend), SS_STOPPED (the callback asked to stop: state at that event,
 * s->time < tend), or a negative SS_ERR_* (state undefined: the caller restores it; s->time and
 * diag->t_error hold where the search gave up). diag (may be NULL) receives the cost.
 */
int ss_advance(SsState *s, const SsParams *p, const SsInputs *in, double tend,
               const SsEventSink *sink, SsDiagnostics *diag);

/**
 * Does the state hold as it is: a stuck mass (no Zeno tail) under a constant force (no ramp, the
 * internal sinusoid absent or constant)? Then ss_advance changes nothing but the time (to tend;
 * x = x_seg, v = 0), at the cost of this check.
 */
int ss_stuck_for_good(const SsState *s, const SsParams *p);

/**
 * A slipping step from t (the state's time, up to the communication point's rounding) to tend in
 * which nothing happens: the mass slips on (no x0 crossing, no Zeno tail), the step fits in one
 * sub-interval of the event search, the search would find no stop in it, and x, v and the energy
 * (ss_energy) at tend are finite. Then it takes the step as ss_advance would (the same doubles, in
 * one evaluation of the segment, as ss_advance counts it) and returns 1; else 0 and st is
 * unchanged (ss_advance must take the step). Needs the segment cache (seg_valid = 1).
 */
int ss_quiet_slip(SsState *st, const SsParams *p, double t, double tend);

/** The mechanical energy 0.5*m*v^2 + 0.5*k*(x - x0)^2 + D*|x - x0| at (x, v) (J). */
double ss_energy(const SsParams *p, double x, double v);

/**
 * If ss_stuck_for_good holds (then 1): ss_advance from t to tend > t without the event loop, the
 * same state (x = x_seg, v = 0, time = tend, the event cache kept if it is t's); else nothing (0).
 */
int ss_hold_if_stuck(SsState *s, const SsParams *p, double t, double tend);

/**
 * Is the segment cache of a state (possibly deserialized from foreign bytes) what the state and
 * the parameters give (or not in use)? 1 if so.
 */
int ss_cache_consistent(const SsState *s, const SsParams *p);

/**
 * Friction force acting now (N): slipping -alpha*mode; stuck, the static force that balances the
 * other forces (at x = x0 with D > 0 the preload takes up to D first).
 */
double ss_friction(const SsState *s, const SsParams *p);

/** Human-readable name of a mode ("slipping left", "stuck", "slipping right"). */
const char *ss_mode_name(int mode);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif
