/*
 * The exact event-driven stick-slip solver (see stick_slip.h); no FMI here.
 *
 * Within a segment the friction mode (slipping with direction s, or stuck) and sgn(x - x0) are
 * fixed, so the motion obeys the linear ODE
 *
 *     m*x'' + b*x' + k*x = r0 + f1*tau + A*sin(omega*tau + ph),   tau = t - t_seg,
 *
 * with the forcing f(tau) = f0 + f1*tau = (u + w)(t_seg + tau) and r0 = k*x0 - D*sigma - s*alpha + f0
 * (the constant part of the right-hand side). Its closed form is
 * written with the impulse response phi2 (m phi2'' + b phi2' + k phi2 = 0, phi2(0) = 0,
 * phi2'(0) = 1) and its integrals q2 = int phi2, q3 = int q2 (the polynomial forcing enters by
 * convolution, so no large particular solution ever cancels):
 *
 *     x(tau) = x_seg + F0/m*q2 + v_seg*phi2 + f1/m*q3 + xf(tau),      F0 = r0 - k*x_seg
 *     v(tau) = v_seg + F0/m*phi2 + v_seg*(phi2' - 1) + f1/m*q2 + vf(tau)
 *
 * The basis comes from its Taylor series while (fastest rate)*tau <= 1 and from closed forms
 * (expm1, half-angle sines, phi-functions) beyond, so that values near the segment start are
 * accurate relative to their own size and small k or b cause no cancellation;
 * (xf, vf) is the zero-initial-condition response to the sinusoid: for b = 0 written with sinc,
 * otherwise as a divided difference of exp(z tau) over i*omega and the characteristic roots; both
 * are exact through resonance (omega = sqrt(k/m), the paper's disturbed case) and free of
 * cancellation near it.
 *
 * Events (velocity reaching zero, breakaway, crossing x0 when D > 0) are found by sampling the
 * event function on sub-intervals no longer than 0.5/rate (rate: fastest frequency or decay rate
 * involved), checking each sub-interval for a sign change and for an interior minimum (sign change
 * of the derivative, located and tested), then bisecting in absolute time until the bracket is two
 * adjacent doubles.
 */
#include <float.h>
#include <math.h>
#include <string.h>

#include "stick_slip.h"

/* Bisection in absolute time halves hi - lo each iteration; any finite bracket (< 2^1024) is below
 * the smallest double spacing (2^-1074) after 1024 + 1074 = 2098 halvings, so the midpoint test
 * ends the loop first: 2200 is a safety margin, never the reason to stop. */
#define BISECT_MAX_ITER 2200

/* ------------------------------------------------------------------------------------------ */
/* Segment: the closed form of one mode                                                        */
/* ------------------------------------------------------------------------------------------ */

/* ------------------------------------------------------------------------------------------ */
/* Complex numbers as pairs of reals                                                            */
/* ------------------------------------------------------------------------------------------ */

/*
 * The sinusoid's response needs a few complex operations. They are written on pairs of doubles,
 * without <complex.h> (MSVC has no C99 complex type), as exactly the real operations that gcc
 * performs for C99 `double complex` arithmetic without -ffast-math: the product (ac - bd) +
 * (ad + bc)i, a real factor applied to both parts, and the quotient of libgcc's __divdc3 (Smith's
 * algorithm with the scalings of GCC 12, below). With the inputs finite (they are here: every
 * denominator is nonzero and no product overflows, see seg_build), the results are bit for bit
 * those of the <complex.h> code they replace.
 */
typedef SsComplex Cplx;

static Cplx c_make(double re, double im)
{
    Cplx z;
    z.re = re;
    z.im = im;
    return z;
}

static Cplx c_mul(Cplx a, Cplx b) { return c_make(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re); }

/* a real times a complex number (C99 G.5.1: the real operand is not converted to complex) */
static Cplx c_scale(double t, Cplx z) { return c_make(t * z.re, t * z.im); }

/* a - b, part by part (for a = i*om stored as 0 + i*om, the real part is 0.0 - b.re) */
static Cplx c_sub(Cplx a, Cplx b) { return c_make(a.re - b.re, a.im - b.im); }

/*
 * a / b, b != 0, both finite: Smith's algorithm (scale by the larger part of b) with the
 * overflow and underflow guards of libgcc's __divdc3 since GCC 12 (halve everything when that
 * part is near DBL_MAX, scale up by 1/DBL_EPSILON when the parts are tiny, take the other order of
 * operations when the ratio is subnormal). The scalings are powers of two, exact.
 */
static Cplx c_div(Cplx a, Cplx b)
{
    const double rbig = DBL_MAX / 2.0, rmin = DBL_MIN, rmin2 = DBL_EPSILON;
    const double rminscal = 1.0 / DBL_EPSILON, rmax2 = rbig * rmin2;
    double ar = a.re, ai = a.im, br = b.re, bi = b.im, ratio, denom;
    if (fabs(br) < fabs(bi)) {
        if (fabs(bi) >= rbig) {
            ar /= 2.0;
            ai /= 2.0;
            br /= 2.0;
            bi /= 2.0;
        }
        if (fabs(bi) < rmin2 ||
            (fabs(ar) < rmin && fabs(ai) < rmax2 && fabs(bi) < rmax2) ||
            (fabs(ai) < rmin && fabs(ar) < rmax2 && fabs(bi) < rmax2)) {
            ar *= rminscal;
            ai *= rminscal;
            br *= rminscal;
            bi *= rminscal;
        }
        ratio = br / bi;
        denom = (br * ratio) + bi;
        if (fabs(ratio) > rmin)
            return c_make(((ar * ratio) + ai) / denom, ((ai * ratio) - ar) / denom);
        return c_make(((br * (ar / bi)) + ai) / denom, ((br * (ai / bi)) - ar) / denom);
    }
    if (fabs(br) >= rbig) {
        ar /= 2.0;
        ai /= 2.0;
        br /= 2.0;
        bi /= 2.0;
    }
    if (fabs(br) < rmin2 ||
        (fabs(ar) < rmin && fabs(ai) < rmax2 && fabs(br) < rmax2) ||
        (fabs(ai) < rmin && fabs(ar) < rmax2 && fabs(br) < rmax2)) {
        ar *= rminscal;
        ai *= rminscal;
        br *= rminscal;
        bi *= rminscal;
    }
    ratio = bi / br;
    denom = (bi * ratio) + br;
    if (fabs(ratio) > rmin)
        return c_make(((ai * ratio) + ar) / denom, (ai - (ar * ratio)) / denom);
    return c_make((ar + (bi * (ai / br))) / denom, (ai - (bi * (ar / br))) / denom);
}

/* exp(z) for Re z <= 0 (so exp(Re z) cannot overflow): exp(x) (cos y + i sin y), as glibc's cexp
 * computes it there (for |y| <= DBL_MIN it takes sin y = y and cos y = 1, which sin and cos
 * return for such y) */
static Cplx c_exp(Cplx z)
{
    const double e = exp(z.re);
    return c_make(e * cos(z.im), e * sin(z.im));
}

enum { HOM_UNDER = 0, HOM_CRITICAL = 1, HOM_OVER = 2 };
enum { EV_STOP = 0, EV_CROSS = 1, EV_BREAK = 2 };

typedef SsSegment Seg;


static double sgn(double a) { return (a > 0.0) ? 1.0 : ((a < 0.0) ? -1.0 : 0.0); }

static double line_at(const SsLine *in, double t) { return in->value + in->der * (t - in->t_anchor); }

double ss_forcing_at(const SsInputs *in, double t) { return line_at(&in->u, t) + line_at(&in->w, t); }

/*
 * The segment of the current state. Every field a reader of its mode uses is written (a stuck
 * segment: the forcing, the sinusoid, Fs, thr and rate; a slipping one: all but Fs and thr, the
 * roots of its damping class and the sinusoid's constants of its kind), nothing else. A caller
 * that keeps or compares the struct byte for byte clears it first (segment_of,
 * ss_cache_consistent); ss_friction's local copy is read by field only.
 */
static void seg_build(const SsState *st, const SsParams *p, Seg *s)
{
    double A = p->w_amplitude, om = p->w_omega, phase = p->w_phase, ph;
    double r0;
    if (om < 0.0) {
        /* A sin(-|w| t + phi) = -A sin(|w| t - phi) */
        om = -om;
        A = -A;
        phase = -phase;
    }
    ph = om * st->t_seg + phase;
    s->m = p->m;
    s->k = p->k;
    s->b = p->b;
    s->x0 = p->x0;
    s->mode = st->mode;
    s->sigma = st->sigma;
    s->t0 = st->t_seg;
    s->xs = st->x_seg;
    s->vs = st->v_seg;
    s->f0 = st->f0;
    s->f1 = st->f1;
    if (om == 0.0 || A == 0.0) {
        /* constant internal disturbance A*sin(phi) (or none) */
        s->f0 += (om == 0.0) ? A * sin(phase) : 0.0;
        A = 0.0;
        om = 0.0;
        ph = 0.0;
    }
    s->A = A;
    s->om = om;
    s->ph = ph;
    s->sin_special = 0;

    if (st->mode == SS_MODE_STUCK) {
        /* stuck at xs: F = -k (xs - x0) - D sgn(xs - x0) + f(t); set-valued preload at x0 */
        double dx = st->x_seg - p->x0;
        s->Fs = -p->k * dx;
        s->thr = p->alpha_s;
        if (p->D > 0.0) {
            if (dx == 0.0)
                s->thr = p->alpha_s + p->D;
            else
                s->Fs -= p->D * sgn(dx);
        }
        s->rate = fabs(om);
        return;
    }

    r0 = p->k * p->x0 - p->D * (double)st->sigma - (double)st->mode * p->alpha + s->f0;
    s->r0 = r0;
    s->F0 = r0 - p->k * st->x_seg; /* net force at the segment start, without damping */
    {
        const double m = s->m, k = s->k, b = s->b;
        double disc;
        s->wn2 = k / m;
        s->wn = sqrt(s->wn2);
        s->gam = b / (2.0 * m);
        disc = (s->gam - s->wn) * (s->gam + s->wn);
        s->wd = s->beta = s->r1 = s->r2 = 0.0;
        if (disc < 0.0) {
            s->hom = HOM_UNDER;
            s->wd = sqrt(-disc);
            s->R = s->wn;
        } else if (disc == 0.0) {
            s->hom = HOM_CRITICAL;
            s->R = s->gam;
        } else {
            s->hom = HOM_OVER;
            s->beta = sqrt(disc);
            s->r2 = -(s->gam + s->beta);
            /* Vieta: r1 r2 = k/m, so r1 = wn2 / r2 avoids the cancellation of -gam + beta */
            s->r1 = -s->wn2 / (s->gam + s->beta);
            s->R = -s->r2;
        }
        /* Sampling rate of the event search. Without the sinusoid, an over- or critically damped
         * segment needs none: its acceleration is c1 e^{r1 tau} + c2 e^{r2 tau} (critical:
         * e^{-gam tau} times a linear polynomial), which has at most one zero, so v has at most
         * one extremum and x is monotone until v vanishes; then a sign change of g at the ends
         * or of dg (an interior minimum) within any interval finds the first event exactly,
         * however stiff b/m is. Oscillating segments are sampled every 0.5/rate. */
        s->rate = (s->hom == HOM_UNDER || A != 0.0) ? s->R : 0.0;
        /* sinusoidal part */
        if (A != 0.0) {
            if (b == 0.0 && s->wn > 0.0) { /* (k > 0 with k/m underflowing to 0: below) */
                s->sin_special = 1;
                s->cA = A / (m * (s->wn + om));
                s->wbar = 0.5 * (om + s->wn);
                s->dlt = 0.5 * (om - s->wn);
                s->cosph = cos(ph);
            } else {
                /* zero-state response A/m Im(e^{i ph} e[i om, r1, r2]) (divided difference of
                 * exp(z tau) over i*omega and the roots), see seg_eval. The root nearer to
                 * i*om is r1, exactly, for every om >= 0: underdamped (r1,2 = -gam +- i wd),
                 * |i om - r1|^2 - |i om - r2|^2 = -4 om wd <= 0; overdamped (real r2 < r1 < 0),
                 * it is r1^2 - r2^2 = -4 gam beta <= 0; critically damped, r1 = r2. */
                if (s->hom == HOM_UNDER) {
                    s->rn = c_make(-s->gam, s->wd);
                    s->rf = c_make(-s->gam, -s->wd);
                } else if (s->hom == HOM_CRITICAL) {
                    s->rn = s->rf = c_make(-s->gam, 0.0);
                } else {
                    s->rn = c_make(s->r1, 0.0);
                    s->rf = c_make(s->r2, 0.0);
                }
                s->lam = c_make(0.0, om);
                s->eph = c_make(cos(ph), sin(ph));
            }
            if (fabs(om) > s->rate)
                s->rate = fabs(om);
        }
    }
}

/* The current segment's constants: the state's cache, built first if it is not valid. */
static const Seg *segment_of(SsState *st, const SsParams *p)
{
    if (!st->seg_valid) {
        memset(&st->seg, 0, sizeof st->seg); /* every byte determined: ss_cache_consistent */
        seg_build(st, p, &st->seg);
        st->seg_valid = 1;
    }
    return &st->seg;
}

int ss_cache_consistent(const SsState *st, const SsParams *p)
{
    Seg s;
    if (!st->seg_valid)
        return 1;
    memset(&s, 0, sizeof s);
    seg_build(st, p, &s);
    return memcmp(&s, &st->seg, sizeof s) == 0;
}

/* Closed forms of the fundamental solutions: E1 = phi1 - 1, p2 = phi2, E2 = phi2' - 1. */
static void seg_basis_closed(const Seg *s, double tau, double *E1, double *p2, double *E2)
{
    double g = s->gam;
    if (s->hom == HOM_UNDER && g == 0.0) {
        /* undamped: e = exp(-0) = 1 and em = expm1(-0) = -0 exactly (C99 F.9.3), so that
         * em*cs and g*phi2 are zeros that leave c1m (never 0: wd*tau > 1 here) unchanged */
        const double h = sin(0.5 * s->wd * tau), c1m = -2.0 * h * h;
        *p2 = sin(s->wd * tau) / s->wd;
        *E1 = c1m;
        *E2 = c1m;
    } else if (s->hom == HOM_UNDER) {
        double e = exp(-g * tau), em = expm1(-g * tau);
        double sn = sin(s->wd * tau), cs = cos(s->wd * tau), h = sin(0.5 * s->wd * tau);
        double c1m = -2.0 * h * h;
        double phi2 = e * sn / s->wd;
        *p2 = phi2;
        *E1 = em * cs + c1m + g * phi2;
        *E2 = em * cs + c1m - g * phi2;
    } else if (s->hom == HOM_CRITICAL) {
        double e = exp(-g * tau), em = expm1(-g * tau);
        *p2 = tau * e;
        *E1 = em + g * tau * e;
        *E2 = em - g * tau * e;
    } else {
        double e1 = exp(s->r1 * tau);
        double phi2 = e1 * (-expm1(-2.0 * s->beta * tau)) / (2.0 * s->beta);
        double cm = 0.5 * (expm1(s->r1 * tau) + expm1(s->r2 * tau));
        *p2 = phi2;
        *E1 = cm + g * phi2;
        *E2 = cm - g * phi2;
    }
}

/* expm1(z)/z and (expm1(z) - z)/z^2, accurate for all z <= 0 (and small z > 0). */
static double phi_1(double z) { return (z == 0.0) ? 1.0 : expm1(z) / z; }

static double phi_2(double z)
{
    if (fabs(z) < 0.5) {
        /* sum z^n / (n+2)!, n = 0..17: truncation below 1e-19 for |z| < 0.5 */
        double sum = 0.0, c = 1.0 / 2.0;
        double terms[18];
        int n;
        for (n = 0; n < 18; ++n) {
            terms[n] = c;
            c /= (double)(n + 3);
        }
        for (n = 17; n >= 0; --n)
            sum = sum * z + terms[n];
        return sum;
    }
    return (expm1(z) - z) / (z * z);
}

/*
 * The Taylor series of the undamped basis (gam = 0): the odd terms of seg_basis's series only.
 * There every even term b_2j is a zero (its recurrence multiplies gam and the even term before),
 * which leaves the sums unchanged and, with b0 = 0, the stopping test the same as at the odd term
 * before it: the odd terms alone give the same doubles, in half the iterations.
 */
static void taylor_undamped(const Seg *s, double tau, int want_q3, double *p2, double *e2,
                            double *q2, double *q3)
{
    const double wt = s->wn2 * tau * tau;
    double bn = tau; /* b_1 */
    double sp2 = tau, se2 = 0.0, sq2 = tau * tau / 2.0, sq3 = tau * tau * tau / 6.0;
    double np1 = 2.0, np2 = 3.0; /* n + 1, n + 2 (integers: exact) */
    int n;
    for (n = 1; n < 40; n += 2, np1 += 2.0, np2 += 2.0) {
        /* b_{n+2} from b_n (n odd) */
        const double bn2 = -(wt * bn) / (np1 * np2);
        sp2 += bn2;
        se2 += np2 * bn2 / tau;
        sq2 += bn2 * tau / (np2 + 1.0);
        if (want_q3)
            sq3 += bn2 * tau * tau / ((np2 + 1.0) * (np2 + 2.0));
        if (fabs(bn2) <= 1e-18 * fabs(sp2))
            break;
        bn = bn2;
    }
    *p2 = sp2;
    *e2 = se2;
    *q2 = sq2;
    *q3 = sq3;
}

/*
 * Basis of a slipping segment at tau: p2 = phi2, e2 = phi2' - 1, q2 = int_0^tau phi2,
 * q3 = int_0^tau q2 (computed only if want_q3; else left undefined where it costs work).
 * For R*tau <= 1 (R: largest characteristic rate) from their Taylor series (exact for small k
 * and b, where the closed forms cancel); beyond, from closed forms that are well conditioned
 * there.
 */
static void seg_basis(const Seg *s, double tau, int want_q3, double *p2, double *e2, double *q2,
                      double *q3)
{
    if (tau == 0.0) {
        *p2 = *e2 = *q2 = *q3 = 0.0;
        return;
    }
    /* R tau <= 1: the series terms fall like (R tau)^n / n!, so 40 terms reach 1e-18 relative
     * (the loop usually stops far earlier), while every closed form below would cancel there */
    if (s->R * tau <= 1.0 && s->gam == 0.0) {
        taylor_undamped(s, tau, want_q3, p2, e2, q2, q3);
    } else if (s->R * tau <= 1.0) {
        /* b_n = a_n tau^n, m y'' + b y' + k y = 0, y(0) = 0, y'(0) = 1 */
        const double gt = 2.0 * s->gam * tau, wt = s->wn2 * tau * tau;
        double bm1 = 0.0, b0 = tau; /* b_0 = 0, b_1 = tau */
        double sp2 = tau, se2 = 0.0, sq2 = tau * tau / 2.0, sq3 = tau * tau * tau / 6.0;
        int n;
        for (n = 0; n < 40; ++n) {
            /* b_{n+2} from b_{n+1} = b0 and b_n = bm1 */
            const double np1 = (double)(n + 1), np2 = (double)(n + 2);
            const double bn2 = -(gt * np1 * b0 + wt * bm1) / (np1 * np2);
            sp2 += bn2;
            se2 += np2 * bn2 / tau;
            sq2 += bn2 * tau / (np2 + 1.0);
            if (want_q3)
                sq3 += bn2 * tau * tau / ((np2 + 1.0) * (np2 + 2.0));
            if (n >= 1 && fabs(bn2) + fabs(b0) <= 1e-18 * fabs(sp2))
                break;
            bm1 = b0;
            b0 = bn2;
        }
        *p2 = sp2;
        *e2 = se2;
        *q2 = sq2;
        *q3 = sq3;
    } else if (s->hom == HOM_OVER && s->beta >= 0.5 * s->gam) {
        /* r1 - r2 = 2 beta >= gam >= R/2 (beta <= gam): dividing the difference of the two
         * exponentials by 2 beta loses at most a bit; nearer critical damping (beta < gam/2) the
         * factored forms of seg_basis_closed avoid that division */
        const double z1 = s->r1 * tau, z2 = s->r2 * tau, d = 2.0 * s->beta;
        *p2 = (expm1(z1) - expm1(z2)) / d;
        *e2 = (s->r1 * expm1(z1) - s->r2 * expm1(z2)) / d;
        *q2 = tau * (phi_1(z1) - phi_1(z2)) / d;
        *q3 = want_q3 ? tau * tau * (phi_2(z1) - phi_2(z2)) / d : 0.0;
    } else {
        /* here k > 0 and wn*tau is not small: phi1 - 1 = -wn2*q2, int phi1 = phi2 + 2 gam q2 */
        double E1;
        seg_basis_closed(s, tau, &E1, p2, e2);
        *q2 = -E1 / s->wn2;
        *q3 = want_q3 ? (tau - *p2 - 2.0 * s->gam * *q2) / s->wn2 : 0.0;
    }
}

/* exp(z) - 1 for complex z, accurate for small |z|. */
static Cplx cexpm1_acc(Cplx z)
{
    const double h = sin(0.5 * z.im);
    return c_make(expm1(z.re) * cos(z.im) - 2.0 * h * h, exp(z.re) * sin(z.im));
}

/* (exp(z) - 1) / z, 1 at z = 0 */
static Cplx cphi_1(Cplx z)
{
    return (z.re == 0.0 && z.im == 0.0) ? c_make(1.0, 0.0) : c_div(cexpm1_acc(z), z);
}

/*
 * Displacement x(tau) - x_seg and velocity v(tau) of a slipping segment:
 *   x - x_seg = F0/m q2 + v_seg p2 + f1/m q3 + (sinusoid response)
 *   v - v_seg = F0/m p2 + v_seg e2 + f1/m q2 + (sinusoid response)
 */
static void seg_eval(const Seg *s, double tau, double *dx, double *v)
{
    double p2, e2, q2, q3;
    double ddx, vv;
    const double a0 = s->F0 / s->m, a1 = s->f1 / s->m;
    int want_q3 = a1 != 0.0;
    /* without a ramp (a1 = 0) the term a1*q3 is a zero, which changes a non-zero sum in no bit:
     * q3 is needed for a zero sum only (its sign), and then the basis is taken again with it (the
     * same p2, e2, q2). One call site: the compiler can inline seg_basis here. */
    for (;;) {
        seg_basis(s, tau, want_q3, &p2, &e2, &q2, &q3);
        ddx = a0 * q2 + s->vs * p2;
        if (want_q3) {
            ddx += a1 * q3;
            break;
        }
        if (ddx != 0.0)
            break;
        want_q3 = 1;
    }
    vv = s->vs + (a0 * p2 + s->vs * e2 + a1 * q2);
    if (s->A != 0.0) {
        if (s->sin_special) {
            double dt = s->dlt * tau;
            double Sd = (s->dlt == 0.0) ? tau : sin(dt) / s->dlt; /* tau*sinc(dlt*tau) */
            double th = s->wbar * tau + s->ph;
            double cth = cos(th), sth = sin(th);
            ddx += s->cA * (-cth * Sd + s->cosph * sin(s->wn * tau) / s->wn);
            vv += s->cA * (s->wbar * sth * Sd - 0.5 * cos(s->om * tau + s->ph) -
                           0.5 * cos(s->wn * tau + s->ph) + s->cosph * cos(s->wn * tau));
        } else {
            /* With D3 = e[i om, rn, rf] of exp(z tau) = (e[i om, rn] - e[rn, rf]) / (i om - rf),
             * e[rn, rf] = phi2 and e[i om, rn] = tau e^{rn tau} phi1((i om - rn) tau): exact and
             * well conditioned at and near resonance for any damping (no large particular
             * solution); x += A/m Im(e^{i ph} D3), v += A/m (Im(e^{i ph} i om D3) + sin(ph) phi2). */
            const Cplx e_ln = c_mul(c_scale(tau, c_exp(c_scale(tau, s->rn))),
                                    cphi_1(c_scale(tau, c_sub(s->lam, s->rn))));
            const Cplx d3 = c_div(c_make(e_ln.re - p2, e_ln.im), c_sub(s->lam, s->rf));
            const double am = s->A / s->m;
            ddx += am * c_mul(s->eph, d3).im;
            vv += am * (c_mul(c_mul(s->eph, s->lam), d3).im + s->eph.im * p2);
        }
    }
    *dx = ddx;
    *v = vv;
}

/* Right-hand side r0 + f1 tau + A sin(om tau + ph) of the segment's ODE (N). */
static double seg_rhs(const Seg *s, double tau)
{
    double G = s->r0 + s->f1 * tau;
    if (s->A != 0.0)
        G += s->A * sin(s->om * tau + s->ph);
    return G;
}

/* Force on a stuck mass (without friction) and its time derivative. */
static void seg_stuck_force(const Seg *s, double tau, double *F, double *dF)
{
    double f = s->Fs + s->f0 + s->f1 * tau, df = s->f1;
    if (s->A != 0.0) {
        f += s->A * sin(s->om * tau + s->ph);
        df += s->A * s->om * cos(s->om * tau + s->ph);
    }
    *F = f;
    *dF = df;
}

/* Event function g and its derivative at absolute time t. Event when g <= 0 (g < 0 for breakaway). */
/* The work of one ss_advance: evaluations of event functions against SS_MAX_EVALUATIONS, and the
 * reason the search gave up (0: it did not). */
typedef struct {
    long evaluations;
    int error;      /* 0 or SS_ERR_EVALUATIONS / SS_ERR_RESOLUTION */
    double t_error; /* where */
    double rate;    /* the fastest rate of the segment there (1/s) */
    double rest_t0; /* a slip from rest started at this time takes the stick test's slope at its
                       start (from_rest_slope); NaN: none */
} Search;

static int out_of_budget(Search *q, const Seg *s, double t)
{
    if (q->evaluations < SS_MAX_EVALUATIONS)
        return 0;
    if (q->error == 0) {
        q->error = SS_ERR_EVALUATIONS;
        q->t_error = t;
        q->rate = s->rate;
    }
    return 1;
}

/*
 * Can the stop's event function g = mode*v have a minimum above 0 within a sub-interval of the
 * search? Not for an undamped segment without sinusoid or ramp: v is a sinusoid about 0 there
 * (or, k = 0, a straight line), so g has its minima at g < 0 only, and a sub-interval (< 0.5/rate,
 * under a half period) with g > 0 at its end holds none of them. Then the interior-minimum test,
 * the only reader of g's derivative, is void (find_event, slip_end).
 */
static int stop_has_minima(const Seg *s) { return !(s->b == 0.0 && s->A == 0.0 && s->f1 == 0.0); }

/* The stop's event function g = mode*v of a slipping segment at tau, its derivative mode*a (0
 * where nothing reads it: !stop_has_minima), and the motion there (x - x_seg, v). */
static void stop_eval(const Seg *s, double tau, double *g, double *dg, double *dx, double *v)
{
    const double sd = (double)s->mode;
    seg_eval(s, tau, dx, v);
    *g = sd * *v;
    *dg = stop_has_minima(s)
              ? sd * ((seg_rhs(s, tau) - s->b * *v - s->k * (s->xs + *dx)) / s->m)
              : 0.0;
}

static void event_eval_xv(const Seg *s, Search *q, int kind, double t, double *g, double *dg,
                          double *dx_out, double *v_out)
{
    double tau = t - s->t0;
    if (out_of_budget(q, s, t)) {
        /* no evaluation beyond the budget: every loop stops at its next budget check */
        *g = *dg = *dx_out = *v_out = (double)NAN;
        return;
    }
    q->evaluations++;
    if (kind == EV_BREAK) {
        double F, dF;
        seg_stuck_force(s, tau, &F, &dF);
        *g = s->thr - fabs(F);
        *dg = -sgn(F) * dF;
        *dx_out = 0.0;
        *v_out = 0.0;
    } else if (kind == EV_STOP) {
        stop_eval(s, tau, g, dg, dx_out, v_out);
    } else {
        const double sg = (double)s->sigma;
        double dx, v;
        seg_eval(s, tau, &dx, &v);
        *dx_out = dx;
        *v_out = v;
        *g = sg * ((s->xs - s->x0) + dx);
        *dg = sg * v;
    }
}

static void event_eval(const Seg *s, Search *q, int kind, double t, double *g, double *dg)
{
    double dx = 0.0, v = 0.0;
    event_eval_xv(s, q, kind, t, g, dg, &dx, &v);
}

static int is_hit(int kind, double g) { return (kind == EV_BREAK) ? (g < 0.0) : (g <= 0.0); }

/* Bisect [lo, hi] (no hit at lo, hit at hi) down to adjacent doubles; returns hi. */
static double bisect_event(const Seg *s, Search *q, int kind, double lo, double hi)
{
    int i;
    for (i = 0; i < BISECT_MAX_ITER && !out_of_budget(q, s, lo); ++i) {
        double mid = lo + 0.5 * (hi - lo), g, dg;
        if (!(mid > lo && mid < hi))
            break;
        event_eval(s, q, kind, mid, &g, &dg);
        if (is_hit(kind, g))
            hi = mid;
        else
            lo = mid;
    }
    return hi;
}

/* Locate the zero of dg between lo (dg < 0) and hi (dg > 0). */
static double bisect_min(const Seg *s, Search *q, int kind, double lo, double hi)
{
    int i;
    for (i = 0; i < BISECT_MAX_ITER && !out_of_budget(q, s, lo); ++i) {
        double mid = lo + 0.5 * (hi - lo), g, dg;
        if (!(mid > lo && mid < hi))
            break;
        event_eval(s, q, kind, mid, &g, &dg);
        if (dg < 0.0)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* First event of a kind in (ta, tend]; returns 1 and sets *tev if there is one. With cache != NULL
 * the event function at ta is taken from the cache when valid, and the cache is left holding the
 * values at tend when there is no event. */
/* Can the force on a stuck mass exceed the threshold anywhere in [ta, tend]? Its linear part is
 * largest at an end of the interval, the sinusoid adds at most |A|; the slack covers the rounding
 * of seg_stuck_force (a few ulps of each term), so "no" is certain. */
static int breakaway_possible(const Seg *s, double ta, double tend)
{
    const double tau_a = ta - s->t0, tau_b = tend - s->t0, fc = s->Fs + s->f0;
    const double bound = fmax(fabs(fc + s->f1 * tau_a), fabs(fc + s->f1 * tau_b)) + fabs(s->A);
    const double slack = 8.0 * DBL_EPSILON *
                         (fabs(s->Fs) + fabs(s->f0) +
                          fabs(s->f1) * fmax(fabs(tau_a), fabs(tau_b)) + fabs(s->A));
    return !(bound + slack < s->thr);
}

/*
 * The slope dg of the stop's event function g = mode*v at ta, as the interior-minimum test uses it.
 * At the start of a slip from rest the stick test has just found |F| > alpha_s >= alpha, so the net
 * force mode*(|F| - alpha), and with it dg = mode*a, is > 0. With alpha_s = alpha that net force is
 * at rounding level, and the segment's own sum of its force terms can round to the other sign: the
 * test then takes the start itself (g = 0 there) for an interior minimum at g <= 0, a stop at the
 * start. Where the stick test there keeps the mass stuck, the search goes on from that stick (the
 * course of every earlier version); where it sets the mass slipping again, from the same instant
 * and place, the same search would find the same stop without end (until the evaluation budget ran
 * out). ss_advance then marks that start (q->rest_t0), and its slope is the stick test's: not < 0.
 */
static double from_rest_slope(const Seg *s, const Search *q, int kind, double ta, double dg)
{
    return (kind == EV_STOP && ta == s->t0 && ta == q->rest_t0 && s->vs == 0.0 && dg < 0.0) ? 0.0
                                                                                         : dg;
}

/* The event function's values at t, for the next search from t. */
static void cache_store(SsEventCache *c, double t, double g, double dg, double dx, double v)
{
    c->valid = 1;
    c->t = t;
    c->g = g;
    c->dg = dg;
    c->dx = dx;
    c->v = v;
}

static int find_event(const Seg *s, Search *q, int kind, double ta, double tend, double *tev,
                      SsEventCache *cache)
{
    double ga, dga, dtmax, dx = 0.0, v = 0.0;
    int have_a, no_min;
    if (kind == EV_BREAK && s->A == 0.0 && s->f1 == 0.0)
        return 0; /* constant force: a stuck mass stays stuck */
    if (kind == EV_BREAK && !breakaway_possible(s, ta, tend))
        return 0;
    dtmax = (s->rate > 0.0) ? 0.5 / s->rate : HUGE_VAL;
    if (kind == EV_BREAK && s->f1 == 0.0 && s->A != 0.0) {
        /* the force on the stuck mass is periodic: what does not break it loose within one
         * period (and one sub-interval) from ta never will, however long the step */
        const double t_period = ta + (6.283185307179586 / s->om + dtmax);
        if (tend > t_period)
            tend = t_period;
    }
    /* the event function at ta: from the cache, else evaluated when the interior-minimum test
     * first needs its derivative (dgb > 0). That test is void for a stop without minima above 0
     * (stop_has_minima) */
    have_a = cache != NULL && cache->valid && cache->t == ta;
    no_min = kind == EV_STOP && !stop_has_minima(s);
    if (have_a) {
        ga = cache->g;
        dga = from_rest_slope(s, q, kind, ta, cache->dg);
    } else {
        ga = dga = 0.0;
    }
    while (ta < tend) {
        double tb = (tend - ta > dtmax) ? ta + dtmax : tend, gb, dgb;
        if (!(tb > ta)) {
            /* a sub-interval of 0.5/rate is below half an ulp of t: the motion cannot be
             * sampled in double time here (progress must be at least one ulp) */
            q->error = SS_ERR_RESOLUTION;
            q->t_error = ta;
            q->rate = s->rate;
            return 0;
        }
        if (out_of_budget(q, s, ta))
            return 0;
        event_eval_xv(s, q, kind, tb, &gb, &dgb, &dx, &v);
        if (is_hit(kind, gb)) {
            *tev = bisect_event(s, q, kind, ta, tb);
            return q->error == 0;
        }
        if (dgb > 0.0 && !have_a && !no_min) {
            double dxa, va;
            event_eval_xv(s, q, kind, ta, &ga, &dga, &dxa, &va);
            dga = from_rest_slope(s, q, kind, ta, dga);
        }
        have_a = 1; /* from here on: the values at the end of the sub-interval before */
        if (!no_min && dga < 0.0 && dgb > 0.0) {
            double tm = bisect_min(s, q, kind, ta, tb), gm, dgm;
            event_eval(s, q, kind, tm, &gm, &dgm);
            if (is_hit(kind, gm)) {
                *tev = bisect_event(s, q, kind, ta, tm);
                return q->error == 0;
            }
        }
        ta = tb;
        ga = gb;
        dga = dgb;
    }
    if (!have_a) /* no sub-interval (ta = tend): the cache holds the values at ta */
        event_eval_xv(s, q, kind, ta, &ga, &dga, &dx, &v);
    if (cache != NULL)
        cache_store(cache, ta, ga, dga, dx, v);
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Mode logic                                                                                   */
/* ------------------------------------------------------------------------------------------ */

const char *ss_mode_name(int mode)
{
    return (mode > 0) ? "slipping right" : ((mode < 0) ? "slipping left" : "stuck");
}

static int report_until(const SsEventSink *sink, SsEventKind kind, double t, double x, double v,
                        int mode, double force, double threshold, double t_end)
{
    SsEvent e;
    if (sink == NULL || sink->fn == NULL)
        return 0;
    e.kind = kind;
    e.t = t;
    e.x = x;
    e.v = v;
    e.mode = mode;
    e.force = force;
    e.threshold = threshold;
    e.t_end = t_end;
    return sink->fn(sink->ctx, &e);
}

static int report(const SsEventSink *sink, SsEventKind kind, double t, double x, double v,
                  int mode, double force, double threshold)
{
    return report_until(sink, kind, t, x, v, mode, force, threshold, t);
}

/* The segment origin (t, x, v) with the forcing line taken from the inputs at t. */
static void set_origin(SsState *st, const SsInputs *in, double t, double x, double v)
{
    st->ev.valid = 0;
    st->seg_valid = 0;
    st->tail = 0;
    st->t_seg = t;
    st->x_seg = x;
    st->v_seg = v;
    st->f0 = ss_forcing_at(in, t);
    st->f1 = in->u.der + in->w.der;
    st->time = t;
    st->x = x;
    st->v = v;
}

static void set_slip(SsState *st, const SsParams *p, const SsInputs *in, double t, double x,
                     double v, int dir)
{
    set_origin(st, in, t, x, v);
    st->mode = dir;
    if (p->D > 0.0)
        st->sigma = (x > p->x0) ? 1 : ((x < p->x0) ? -1 : dir);
    else
        st->sigma = 0;
}

/* ------------------------------------------------------------------------------------------ */
/* Zeno tail: the excursions about x0 below the position resolution, in closed form              */
/* ------------------------------------------------------------------------------------------ */

/*
 * With a preload D > alpha_s the mass passes x0 again and again on excursions that shrink
 * geometrically (a Zeno sequence). The segments resolve them exactly while the position does:
 * each excursion is an exact segment from x0, but its peak x0 + dx is rounded to the doubles next
 * to x0 (spacing u), and the next excursion starts from that rounded peak. Once the peak is within
 * a few spacings of x0 the rounding decides the energy (it can even raise it: a peak of 0.6 u,
 * rounded up to u, returns with more speed than it came with, and the excursions then go on
 * forever at +-u). So, when the mass passes x0 into side s with speed w and the peak of that
 * excursion, d_s = w^2/(2 dec_s), is within N spacings of x0 (tail_course), the rest of the
 * sequence is summed in closed form instead.
 *
 * Near x0 the forces are the preload -D s, friction -alpha sgn(v) and the forcing f (inputs and
 * internal sinusoid, taken at the tail's start); the spring k |x - x0| <= k d and the damping
 * b |v| <= b w are neglected (error bound in docs/architecture.md, "The exact solver"). With
 * a = D - s f (pull towards x0 on side s without friction) and c = D + s f (on side -s), on side s
 * the mass decelerates outwards by dec_s = (a + alpha)/m, reaches its peak after w/dec_s, and
 * (static friction does not hold it there: a > alpha_s) returns with acc_s = (a - alpha)/m after
 * w/sqrt(acc_s dec_s), passing x0 with r_s w, r_s = sqrt(acc_s/dec_s). An excursion into s with
 * speed w lasts w tau_s, tau_s = 1/dec_s + 1/sqrt(acc_s dec_s); a pair (s, then -s) lasts
 * w (tau_s + r_s tau_o) and returns with P w, P = r_s r_o < 1, so the whole tail is
 *
 *     T = w (tau_s + r_s tau_o) / (1 - P),   1 - P = (1 - P^2)/(1 + P),
 *     1 - P^2 = 4 alpha D / ((a + alpha)(c + alpha))   (exact: no cancellation),
 *
 * after which the Filippov solution rests at x0. Only +, -, *, / and sqrt: bit-identical on every
 * IEEE platform (sin only with the internal sinusoid).
 *
 * The threshold: the tail starts when both sides return (a, c > alpha_s: else the sequence is
 * finite, ends at a peak or leaves x0, and the segments locate it exactly) and d_s <= N u_s, with
 * N = max(64, 4/(1 - P^2)): the rounding of a peak (u/2) is then more than 1/128 of its
 * amplitude, or more than 1/8 of what the next pair of excursions dissipates. Above the threshold
 * the rounding cannot stop the decay: per pair the peak shrinks by a factor of at most
 * P^2 (1 + 1/N) <= P^2 (1 + (1 - P^2)/4) < 1, so the tail is reached after finitely many events.
 * If the excursion on the other side (peak d_o = r_s^2 w^2/(2 dec_o)) is still resolved, the tail
 * is this one excursion: the mass leaves x0 into -s with speed r_s w after w tau_s.
 */

/* The tail's functions are rare (at most once per Zeno sequence): kept out of line, so that the
 * hot event loop of ss_advance compiles as it did without them. */
#if defined(__GNUC__)
#define SS_COLD __attribute__((cold, noinline))
#else
#define SS_COLD
#endif

/* The spacing of the doubles next to x0 on side s (+-1). */
static double spacing_at(double x0, int side)
{
    return fabs(nextafter(x0, (side > 0) ? HUGE_VAL : -HUGE_VAL) - x0);
}

/* The forcing near x0 at t: inputs and internal sinusoid. */
static double forcing_near_x0(const SsParams *p, const SsInputs *in, double t)
{
    double f = ss_forcing_at(in, t);
    if (p->w_amplitude != 0.0)
        f += p->w_amplitude * sin(p->w_omega * t + p->w_phase);
    return f;
}

/*
 * The mass passes x0 into side `side` with speed w > 0 at t under the forcing f: does a Zeno tail
 * start (see above)? If so, sets when it ends and the velocity it ends with (0: at rest at x0).
 */
static int tail_course(const SsParams *p, double f, int side, double t, double w, double *t_end,
                       double *v_end)
{
    const double m = p->m, al = p->alpha, D = p->D, sd = (double)side;
    const double a = D - sd * f, c = D + sd * f;
    double ap, am, cp, cm, n_raw, n_res, r_s, t_s, w_o, te;
    if (!(D > 0.0) || !(a > p->alpha_s) || !(c > p->alpha_s))
        return 0; /* a side where the mass stops or leaves: no infinite sequence */
    /* a > alpha_s >= alpha, so a - alpha > 0 in floating point too; no quotient below divides by
     * zero, an overflow only makes the tail start later (or not: te not finite) */
    ap = a + al;
    am = a - al;
    cp = c + al;
    cm = c - al;
    n_raw = (ap / al) * (cp / D); /* 4/(1 - P^2) */
    n_res = (n_raw > 64.0) ? n_raw : 64.0;
    if (!(w * w / (2.0 * ap) * m <= n_res * spacing_at(p->x0, side)))
        return 0; /* the position still resolves the peak d_s = w^2/(2 dec_s) */
    r_s = sqrt(am / ap);
    t_s = w / ap * m + w / (sqrt(am) * sqrt(ap)) * m; /* w tau_s */
    w_o = r_s * w;
    if (!(w_o * w_o / (2.0 * cp) * m <= n_res * spacing_at(p->x0, -side))) {
        /* the excursion into -s is resolved again: the tail is this one excursion */
        te = t + t_s;
        *v_end = -sd * w_o;
    } else {
        const double r_o = sqrt(cm / cp);
        const double t_o = w_o / cp * m + w_o / (sqrt(cm) * sqrt(cp)) * m; /* r_s w tau_o */
        /* T = w (tau_s + r_s tau_o)/(1 - P), 1/(1 - P) = (1 + P)/(1 - P^2) */
        te = t + (t_s + t_o) * (1.0 + r_s * r_o) * (0.25 * n_raw);
        *v_end = 0.0;
    }
    if (!isfinite(te))
        return 0;
    *t_end = te;
    return 1;
}

/* A slipping segment starts at (t, x0, v), v != 0: start a Zeno tail if its excursion is below
 * the position resolution; returns 1 if it did (and ORs the callback's answer into *stop). */
SS_COLD static int try_tail(SsState *st, const SsParams *p, const SsInputs *in, double t,
                            double v, const SsEventSink *sink, int *stop)
{
    const int side = (v > 0.0) ? 1 : -1;
    double t_end, v_end;
    if (!tail_course(p, forcing_near_x0(p, in, t), side, t, fabs(v), &t_end, &v_end))
        return 0;
    set_slip(st, p, in, t, p->x0, v, side);
    st->tail = 1;
    st->t_tail = t_end;
    st->v_tail = v_end;
    *stop |= report_until(sink, SS_EVENT_ZENO_TAIL, t, p->x0, v, side, 0.0, 0.0, t_end);
    return 1;
}

/* Start a new segment at (t, x, v); returns the callback's answer to a mode change (else 0). */
static int start_segment(SsState *st, const SsParams *p, const SsInputs *in, double t, double x,
                         double v, const SsEventSink *sink)
{
    int prev = st->mode;
    if (v != 0.0) {
        set_slip(st, p, in, t, x, v, (v > 0.0) ? 1 : -1);
    } else {
        const Seg *s;
        double F, dF;
        set_origin(st, in, t, x, 0.0);
        st->mode = SS_MODE_STUCK;
        st->sigma = (p->D > 0.0) ? (int)sgn(x - p->x0) : 0;
        s = segment_of(st, p); /* the stuck segment, if the test keeps it */
        seg_stuck_force(s, 0.0, &F, &dF);
        if (fabs(F) > s->thr) {
            set_slip(st, p, in, t, x, 0.0, (F > 0.0) ? 1 : -1);
        } else if (prev != SS_MODE_STUCK) {
            st->stick_events++;
        }
    }
    {
        int stop = 0;
        if (st->mode != prev)
            stop = report(sink, SS_EVENT_MODE, t, x, v, st->mode, 0.0, 0.0);
        if (v != 0.0 && x == p->x0 && p->D > 0.0)
            (void)try_tail(st, p, in, t, v, sink, &stop);
        return stop;
    }
}

void ss_start_segment(SsState *s, const SsParams *p, const SsInputs *in, double t, double x,
                      double v, const SsEventSink *sink)
{
    (void)start_segment(s, p, in, t, x, v, sink);
}

void ss_inputs_changed(SsState *s, const SsParams *p, const SsInputs *in,
                       const SsEventSink *sink)
{
    if (s->tail)
        return; /* a Zeno tail goes on; the new inputs act from its end */
    (void)start_segment(s, p, in, s->time, s->x, s->v, sink);
}

/* The Zeno tail ends at st->t_tail: at rest at x0 (the stick test decides with the inputs now),
 * or leaving x0 with v_tail: the reversal at the last peak below the resolution, the passage of
 * x0, and the excursion on the other side resolved again (unless the inputs changed so that it is
 * not: then another tail). */
SS_COLD static int end_tail(SsState *st, const SsParams *p, const SsInputs *in,
                            const SsEventSink *sink)
{
    const double t = st->t_tail, v = st->v_tail;
    const int dir = (v > 0.0) ? 1 : -1;
    int stop;
    if (v == 0.0)
        return start_segment(st, p, in, t, p->x0, 0.0, sink);
    set_slip(st, p, in, t, p->x0, v, dir);
    stop = report(sink, SS_EVENT_MODE, t, p->x0, v, dir, 0.0, 0.0);
    stop |= report(sink, SS_EVENT_CROSSING, t, p->x0, v, dir, 0.0, 0.0);
    (void)try_tail(st, p, in, t, v, sink, &stop);
    return stop;
}

enum { TAIL_ENDED = 2 };

/* ss_advance inside a Zeno tail: to tend if it goes on past it (SS_OK), else to its end:
 * TAIL_ENDED, or SS_STOPPED if the callback asked to stop there. */
SS_COLD static int tail_step(SsState *st, const SsParams *p, const SsInputs *in, double tend,
                             const SsEventSink *sink)
{
    if (st->t_tail > tend) {
        st->time = tend;
        st->x = p->x0;
        st->v = 0.0;
        return SS_OK;
    }
    return end_tail(st, p, in, sink) ? SS_STOPPED : TAIL_ENDED;
}

static void current_xv(const SsState *st, const Seg *s, double t, double *x, double *v)
{
    if (st->mode == SS_MODE_STUCK) {
        *x = st->x_seg;
        *v = 0.0;
    } else {
        double dx;
        seg_eval(s, t - s->t0, &dx, v);
        *x = st->x_seg + dx;
    }
}

/*
 * After crossing x0 with velocity v: is the next excursion shorter than the time resolution?
 * Beyond x0 the spring force is small and the preload D and friction alpha decelerate the mass
 * by dec = (D + alpha - sgn(v) f)/m, so the excursion lasts about 2|v|/dec; once |v|/dec is
 * below 64 ulps of t the next crossing (and every later one: they shrink geometrically) cannot be
 * told apart from this instant in double time, and the Filippov solution rests at x0.
 */
static int zeno_at_x0(const SsParams *p, const SsInputs *in, const Seg *s, double t, double v)
{
    double f = ss_forcing_at(in, t), dec;
    if (s->A != 0.0)
        f += s->A * sin(s->om * (t - s->t0) + s->ph);
    dec = (p->D + p->alpha - sgn(v) * f) / p->m; /* deceleration beyond x0, spring excluded */
    if (!(dec > 0.0))
        return 0;
    return fabs(v) / dec <= 64.0 * DBL_EPSILON * fmax(1.0, fabs(t));
}

/* A stuck mass under a constant force: no ramp, and the sinusoid absent or constant (seg_build
 * folds it into f0 then, and find_event finds no breakaway). */
int ss_stuck_for_good(const SsState *st, const SsParams *p)
{
    return st->mode == SS_MODE_STUCK && !st->tail && st->f1 == 0.0 &&
           (p->w_amplitude == 0.0 || p->w_omega == 0.0);
}

/* ss_advance from t to tend > t for a state where ss_stuck_for_good holds, without the event
 * loop: the same state (x = x_seg, v = 0, time = tend, the event cache kept if it is t's). */
static void ss_hold(SsState *st, double t, double tend)
{
    st->ev.valid = st->ev.valid && st->ev.t == t;
    st->x = st->x_seg;
    st->v = 0.0;
    st->time = tend;
}

/* Does the step (ta, tend] fit in one sub-interval of the event search (find_event's first)? */
static int slip_fits(const Seg *s, double ta, double tend)
{
    const double dtmax = (s->rate > 0.0) ? 0.5 / s->rate : HUGE_VAL;
    return !(tend - ta > dtmax) && tend > ta;
}

/*
 * The end of a slipping step without x0 crossings (sigma = 0) over one sub-interval (slip_fits):
 * find_event's course when it finds no stop, from one evaluation of the segment at tend. Returns 1
 * with the event cache at tend in *end when it holds (no stop at tend, and the interior-minimum
 * test void or negative on values at hand: those at ta from the event cache c), else 0.
 */
static int slip_end(const Seg *s, const SsEventCache *c, double ta, double tend, SsEventCache *end)
{
    double g, dg, dx, v;
    stop_eval(s, tend - s->t0, &g, &dg, &dx, &v);
    if (is_hit(EV_STOP, g))
        return 0;
    if (dg > 0.0 && stop_has_minima(s) &&
        !(c->valid && c->t == ta && !(c->dg < 0.0)))
        return 0;
    cache_store(end, tend, g, dg, dx, v);
    return 1;
}

/* The state at the end of slip_end's step: its event cache, x, v and time. */
static void slip_commit(SsState *st, const SsEventCache *end)
{
    st->ev = *end;
    st->x = st->x_seg + end->dx;
    st->v = end->v;
    st->time = end->t;
}

double ss_energy(const SsParams *p, double x, double v)
{
    const double d = x - p->x0;
    return 0.5 * p->m * v * v + 0.5 * p->k * d * d + p->D * fabs(d);
}

int ss_quiet_slip(SsState *st, const SsParams *p, double t, double tend)
{
    SsEventCache end;
    double x;
    if ((st->mode != SS_MODE_LEFT && st->mode != SS_MODE_RIGHT) || st->tail || st->sigma != 0 ||
        st->seg_valid != 1 || !slip_fits(&st->seg, t, tend) ||
        !slip_end(&st->seg, &st->ev, t, tend, &end))
        return 0;
    /* a finite energy has a finite x and v (m > 0, k >= 0: an infinite or NaN v or x - x0 makes
     * a term infinite or 0*inf = NaN) */
    x = st->x_seg + end.dx;
    if (!isfinite(ss_energy(p, x, end.v)))
        return 0;
    slip_commit(st, &end);
    return 1;
}

/* slip_end within ss_advance's search (its evaluation counted): 1 with the state at tend, else 0
 * with nothing changed but the evaluation count (the search then runs as ever). */
static int slip_to_end(SsState *st, const Seg *s, Search *q, double ta, double tend)
{
    SsEventCache end;
    if (!slip_fits(s, ta, tend) || out_of_budget(q, s, ta))
        return 0;
    q->evaluations++;
    if (!slip_end(s, &st->ev, ta, tend, &end))
        return 0;
    slip_commit(st, &end);
    return 1;
}

int ss_hold_if_stuck(SsState *st, const SsParams *p, double t, double tend)
{
    if (!ss_stuck_for_good(st, p))
        return 0;
    ss_hold(st, t, tend);
    return 1;
}

static int give_up(SsState *st, const Search *q, SsDiagnostics *diag)
{
    if (diag != NULL) {
        diag->evaluations = q->evaluations;
        diag->t_error = q->t_error;
        diag->rate = q->rate;
    }
    st->time = q->t_error;
    return q->error;
}

int ss_advance(SsState *st, const SsParams *p, const SsInputs *in, double tend,
               const SsEventSink *sink, SsDiagnostics *diag)
{
    double ta = st->time;
    int n;
    Search q = {0, 0, 0.0, 0.0, (double)NAN};
    for (n = 0; n < SS_MAX_EVENTS_PER_STEP; ++n) {
        const Seg *s;
        double tev = tend, te;
        int kind = -1, stop = 0;
        if (st->tail) {
            /* a Zeno tail: nothing to resolve until it ends */
            const int rc = tail_step(st, p, in, tend, sink);
            if (rc != TAIL_ENDED) {
                if (diag != NULL)
                    diag->evaluations = q.evaluations;
                return rc;
            }
            ta = st->time;
            continue;
        }
        if (ss_stuck_for_good(st, p)) {
            /* the breakaway check of a constant force: the stick test that started the segment
             * holds to tend (what seg_build and find_event would conclude, without the segment) */
            ss_hold(st, ta, tend);
            if (diag != NULL)
                diag->evaluations = q.evaluations;
            return SS_OK;
        }
        s = segment_of(st, p);
        st->ev.valid = st->ev.valid && st->ev.t == ta;
        if (st->mode != SS_MODE_STUCK && st->sigma == 0 && slip_to_end(st, s, &q, ta, tend)) {
            if (diag != NULL)
                diag->evaluations = q.evaluations;
            return SS_OK;
        }
        if (st->mode == SS_MODE_STUCK) {
            if (find_event(s, &q, EV_BREAK, ta, tend, &te, &st->ev)) {
                tev = te;
                kind = EV_BREAK;
            }
        } else {
            if (find_event(s, &q, EV_STOP, ta, tend, &te, &st->ev)) {
                tev = te;
                kind = EV_STOP;
            }
            if (q.error == 0 && st->sigma != 0 &&
                find_event(s, &q, EV_CROSS, ta, tev, &te, NULL) && te <= tev) {
                tev = te;
                kind = EV_CROSS;
            }
        }
        if (q.error != 0)
            return give_up(st, &q, diag);
        if (kind < 0) {
            if (st->mode != SS_MODE_STUCK && st->ev.valid && st->ev.t == tend) {
                st->x = st->x_seg + st->ev.dx;
                st->v = st->ev.v;
            } else {
                current_xv(st, s, tend, &st->x, &st->v);
            }
            st->time = tend;
            if (diag != NULL)
                diag->evaluations = q.evaluations;
            return SS_OK;
        }
        if (kind == EV_BREAK) {
            const double thr = s->thr; /* (s is the stuck segment's cache, cleared by set_slip) */
            double F, dF;
            seg_stuck_force(s, tev - s->t0, &F, &dF);
            set_slip(st, p, in, tev, st->x_seg, 0.0, (F > 0.0) ? 1 : -1);
            stop |= report(sink, SS_EVENT_BREAKAWAY, tev, st->x_seg, 0.0, st->mode, fabs(F), thr);
            stop |= report(sink, SS_EVENT_MODE, tev, st->x_seg, 0.0, st->mode, 0.0, 0.0);
        } else if (kind == EV_STOP) {
            const int mode = st->mode;
            const double t0 = s->t0, x_seg = st->x_seg, vs = s->vs;
            double dx, v;
            seg_eval(s, tev - s->t0, &dx, &v);
            stop |= start_segment(st, p, in, tev, st->x_seg + dx, 0.0, sink);
            if (tev == t0 && vs == 0.0 && st->mode == mode && st->t_seg == t0 &&
                st->x_seg == x_seg)
                q.rest_t0 = t0; /* the same slip from rest again: see from_rest_slope */
        } else {
            double dx, v;
            int dir = st->mode;
            seg_eval(s, tev - s->t0, &dx, &v);
            /* the state at the crossing, as the callback sees it (the new segment starts here) */
            st->time = tev;
            st->x = p->x0;
            st->v = v;
            stop |= report(sink, SS_EVENT_CROSSING, tev, p->x0, v, dir, 0.0, 0.0);
            if ((double)dir * v > 0.0 && try_tail(st, p, in, tev, v, sink, &stop)) {
                /* the excursions about x0 fell below the position resolution: a Zeno tail (its
                 * end is handled at the top of the loop) */
            } else {
                if ((double)dir * v > 0.0 && zeno_at_x0(p, in, s, tev, v)) {
                    /* the excursions around x0 shrink geometrically (preload D > alpha) and the
                     * next one is shorter than the time resolution: the Filippov solution has
                     * arrived */
                    st->v = 0.0;
                    stop |= report(sink, SS_EVENT_ZENO, tev, p->x0, 0.0, dir, 0.0, 0.0);
                    v = 0.0;
                }
                if ((double)dir * v > 0.0) {
                    set_slip(st, p, in, tev, p->x0, v, dir);
                    st->sigma = dir;
                } else {
                    stop |= start_segment(st, p, in, tev, p->x0, 0.0, sink);
                }
            }
        }
        ta = tev;
        if (stop) {
            if (diag != NULL)
                diag->evaluations = q.evaluations;
            return SS_STOPPED;
        }
    }
    q.error = SS_ERR_TOO_MANY_EVENTS;
    q.t_error = ta;
    return give_up(st, &q, diag);
}

double ss_friction(const SsState *st, const SsParams *p)
{
    if (st->mode != SS_MODE_STUCK)
        return -p->alpha * (double)st->mode;
    {
        Seg local;
        const Seg *s = (st->seg_valid == 1) ? &st->seg : &local; /* only a valid flag counts */
        double F, dF;
        if (s == &local)
            seg_build(st, p, &local);
        seg_stuck_force(s, st->time - s->t0, &F, &dF);
        if (p->D > 0.0 && st->x_seg == p->x0) {
            /* at x0 the preload takes up to D first, friction the rest */
            double rest = fabs(F) - p->D;
            return (rest > 0.0) ? -sgn(F) * rest : 0.0;
        }
        return 0.0 - F;
    }
}
