/*
 * C driver of the FrictionOscillator model without FMI glue: the quiet step (model_quiet_step,
 * which both glues try first) against the full step (model_do_step) in lock step. Built by CMake
 * (target fmu_quiet_driver, sanitized under UNSTICK_SANITIZE) and run by test_fmu_sanitizers.py.
 *
 * Random runs (fixed seed): parameters with damping, no spring, the internal sinusoid, preload,
 * static friction; input changes, FMI 2.0 input derivatives and impulses at random steps; steps
 * from 1 ms to 1 s; a tenth of the communication points off the model time by rounding (as the
 * glue accepts them). Before every step the model is copied twice: one copy takes the quiet step,
 * the other the full step (with an event hook that never stops it). Where the quiet step is taken
 * the two copies must agree bit for bit in every member that an output, a later step or an FMU
 * state depends on, the full step must have met no event, and it must have succeeded; where it
 * is declined its copy must be the model before, byte for byte. The run goes on from the full
 * step's copy. Exit status 0 when every check holds.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmu_model.h"

static int failures = 0;

#define CHECK(cond)                                                                 \
    do {                                                                            \
        if (!(cond)) {                                                              \
            if (failures < 20)                                                      \
                fprintf(stderr, "CHECK failed at line %d: %s\n", __LINE__, #cond); \
            ++failures;                                                             \
        }                                                                           \
    } while (0)

/* The glue's logger: nothing to print here (the full step's error lines are not compared). */
void fmu_log(FmuEnv *env, FmuLogCategory category, const char *fmt, ...)
{
    (void)env;
    (void)category;
    (void)fmt;
}

static unsigned long long rng_state = 88172645463325252ULL;

static double uniform(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static double between(double lo, double hi) { return lo + (hi - lo) * uniform(); }

static int chance(double p) { return uniform() < p; }

static int hook_calls = 0;

static int count_events(void *ctx, double t_event)
{
    (void)ctx;
    (void)t_event;
    hook_calls++;
    return 0;
}

static int same(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* The members the quiet step may change or must leave, compared bit for bit. */
static int agree(const Model *a, const Model *b)
{
    const SsState *x = &a->ss, *y = &b->ss;
    int ok = same(x->time, y->time) && same(x->x, y->x) && same(x->v, y->v) &&
             same(x->t_seg, y->t_seg) && same(x->x_seg, y->x_seg) && same(x->v_seg, y->v_seg) &&
             same(x->f0, y->f0) && same(x->f1, y->f1) && x->mode == y->mode &&
             x->sigma == y->sigma && x->stick_events == y->stick_events && x->tail == y->tail &&
             x->seg_valid == y->seg_valid && x->ev.valid == y->ev.valid;
    if (ok && x->ev.valid)
        ok = same(x->ev.t, y->ev.t) && same(x->ev.g, y->ev.g) && same(x->ev.dg, y->ev.dg) &&
             same(x->ev.dx, y->ev.dx) && same(x->ev.v, y->ev.v);
    if (ok && x->seg_valid)
        ok = memcmp(&x->seg, &y->seg, sizeof x->seg) == 0;
    return ok && a->inputs_dirty == b->inputs_dirty && a->u_der_fresh == b->u_der_fresh &&
           a->w_der_fresh == b->w_der_fresh && a->last_seq == b->last_seq &&
           a->impulses_applied == b->impulses_applied &&
           a->solver_evaluations == b->solver_evaluations;
}

static void set(Model *m, unsigned vr, double value, FmuPhase phase)
{
    (void)model_set_real(m, vr, value, phase, "drv", NULL);
}

/* One random run; adds to the counts of steps, quiet steps and declined ones. */
static void one_run(long *steps, long *quiet, long *declined)
{
    static const double H[] = {1e-3, 1e-2, 0.1, 1.0};
    Model m, a, b;
    int n, seq = 0;
    const int n_steps = 50 + (int)(250.0 * uniform());
    const double h = H[(int)(4.0 * uniform()) % 4];
    model_defaults(&m);
    set(&m, VR_M, chance(0.5) ? 1.0 : between(0.1, 5.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_K, chance(0.2) ? 0.0 : between(0.0, 10.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_ALPHA, between(0.05, 3.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_ALPHA_S_EXCESS, chance(0.7) ? 0.0 : between(0.0, 1.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_B, chance(0.6) ? 0.0 : between(0.0, 2.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_X0, chance(0.5) ? 0.0 : between(-1.0, 1.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_D, chance(0.7) ? 0.0 : between(0.0, 2.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_X_START, between(-4.0, 4.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_V_START, chance(0.5) ? 0.0 : between(-3.0, 3.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_W_AMPLITUDE, chance(0.6) ? 0.0 : between(0.0, 1.5), FMU_PHASE_INITIALIZATION);
    set(&m, VR_W_OMEGA, between(0.1, 5.0), FMU_PHASE_INITIALIZATION);
    set(&m, VR_W_PHASE, between(-3.0, 3.0), FMU_PHASE_INITIALIZATION);
    if (model_initialize(&m, 0.0, "drv", NULL) != FMU_OK)
        return;
    for (n = 0; n < n_steps; ++n) {
        double t = model_time(&m), t_end = -1.0;
        int taken, rc;
        const double r = uniform();
        if (r < 0.04)
            set(&m, VR_U, between(-2.0, 2.0), FMU_PHASE_STEPPING);
        else if (r < 0.06)
            set(&m, VR_W, between(-2.0, 2.0), FMU_PHASE_STEPPING);
        else if (r < 0.08)
            (void)model_set_input_derivative(&m, VR_U, 1, between(-1.0, 1.0), "drv", NULL);
        else if (r < 0.11) {
            set(&m, VR_IMPULSE, between(-2.0, 2.0), FMU_PHASE_STEPPING);
            (void)model_set_integer(&m, VR_IMPULSE_SEQ, ++seq, FMU_PHASE_STEPPING, "drv", NULL);
        }
        if (chance(0.1) && t != 0.0) /* the communication point as n*h gives it: rounded */
            t = t * (1.0 + (chance(0.5) ? 1.0 : -1.0) * 1e-13);
        memcpy(&a, &m, sizeof m);
        memcpy(&b, &m, sizeof m);
        hook_calls = 0;
        taken = model_quiet_step(&a, t, h);
        rc = model_do_step(&b, t, h, count_events, NULL, &t_end, "drv", NULL);
        ++*steps;
        if (taken) {
            ++*quiet;
            CHECK(rc == FMU_OK && hook_calls == 0 && t_end == t + h);
            CHECK(agree(&a, &b));
        } else {
            ++*declined;
            CHECK(memcmp(&a, &m, sizeof m) == 0);
        }
        if (rc != FMU_OK)
            return;
        memcpy(&m, &b, sizeof m);
    }
}

int main(void)
{
    long steps = 0, quiet = 0, declined = 0;
    int run;
    for (run = 0; run < 3000; ++run)
        one_run(&steps, &quiet, &declined);
    /* the comparison is not vacuous: most steps of these runs are quiet, some are not */
    CHECK(quiet > steps / 4 && declined > steps / 20);
    printf("steps %ld, quiet %ld, declined %ld\n", steps, quiet, declined);
    printf("OK: %d failure(s)\n", failures);
    return failures == 0 ? 0 : 1;
}
