/*
 * array_math.h -- exp, sin and cos of whole arrays, in plain C99 that a compiler can
 * vectorise, for the wave sum of closed_loop.c (an irregular sea needs exp(-k_i zeta),
 * sin chi_i and cos chi_i of every component at every derivative; one libm call each
 * was three quarters of a sweep case).
 *
 * Why not libm: a libm call per element cannot be vectorised, and a vector libm
 * (glibc's libmvec, SVML) is neither portable nor the same on every machine. These
 * loops have no calls and no branches (the ternaries become blends), so gcc -O3 runs
 * them 4 or 8 elements at a time, and because they use only IEEE additions,
 * multiplications and exact bit operations, every element gets the same bits whether the
 * loop is vectorised or not, at any optimisation level, as long as the compiler does
 * not fuse multiply-adds (-ffp-contract=off, which every build of these sources uses)
 * or reassociate (no -ffast-math). The FMU (-O2, portable) and the engine (-O3
 * -march=native) therefore still compute the same numbers.
 *
 * Accuracy (tests/test_array_math.py, against mpmath): below 1 ulp of the exact value
 * (the largest errors measured: exp 0.93 ulp over 120,000 arguments in [-700, 700], sin
 * and cos 0.75 ulp, also on the arguments closest to multiples of pi/2; glibc's are
 * within about 0.5 ulp), so the wave sum differs from one built on libm at round-off
 * level only.
 *
 *   exp(x): x = k ln2 + r, |r| <= ln2/2, with k = round(x / ln2) and ln2 split in a
 *           32-bit head (k * head is exact) and a tail; e^r by its Taylor series to
 *           r^13/13! (truncation < 5e-18 relative); the result times 2^k as two exact
 *           powers of two, so a subnormal result is rounded once. x < -746 gives +0,
 *           x > 710 gives +inf, NaN stays NaN.
 *   sin, cos: x = j pi/2 + r, |r| <= pi/4, with j = round(x 2/pi) and pi/2 in four
 *           parts (Cody and Waite): three 33-bit heads (j times each is exact for
 *           |j| < 2^20) and a 53-bit tail, r carried as a double-double; sin r to
 *           r^17/17!, cos r to r^18/18!
 *           (truncation < 2e-19); the quadrant j mod 4 picks sin or cos r and the signs.
 *           Arguments beyond AM_TRIG_LIMIT, infinities and NaN are left to libm.
 *
 * Coefficients are 1/n!, written as 1.0 / n! (n! is an exact double up to 22!), so the
 * compiler rounds each once; the split constants are those of fdlibm (Sun, 1993), facts
 * about ln 2 and pi/2 checked digit by digit in the tests.
 */
#ifndef AUVLAB_ARRAY_MATH_H
#define AUVLAB_ARRAY_MATH_H

#include <math.h>
#include <stdint.h>
#include <string.h>

/* 1.5 * 2^52: for |y| < 2^51, (y + AM_SHIFT) - AM_SHIFT is y rounded to the nearest
 * integer, and that integer sits in the low bits of y + AM_SHIFT. */
#define AM_SHIFT 6755399441055744.0
#define AM_LOG2E 1.4426950408889634074
#define AM_LN2_HI 6.93147180369123816490e-01 /* 0x3fe62e42fee00000 */
#define AM_LN2_LO 1.90821492927058770002e-10 /* 0x3dea39ef35793c76 */
#define AM_TWO_OVER_PI 6.36619772367581382433e-01
#define AM_PIO2_1 1.57079632673412561417e+00  /* 0x3ff921fb54400000, 33 bits */
#define AM_PIO2_2 6.07710050630396597660e-11  /* 0x3dd0b4611a600000, 33 bits */
#define AM_PIO2_3 2.02226624871116645580e-21  /* 0x3ba3198a2e000000, 33 bits */
#define AM_PIO2_3T 8.47842766036889956997e-32 /* pi/2 - the three heads */
/* |x| up to which the reduction above is used: |j| < 2^19, so j times each head stays
 * exact with room to spare. */
#define AM_TRIG_LIMIT 5.0e5

static inline uint64_t am_bits(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static inline double am_from_bits(uint64_t b)
{
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* out[i] = exp(x[i]) for i < n (out may be x). */
static void array_exp(int n, const double *x, double *out)
{
    int i;
    for (i = 0; i < n; ++i) {
        double a = x[i];
        double c = a < -746.0 ? -746.0 : (a > 710.0 ? 710.0 : a); /* NaN passes */
        double kd = c * AM_LOG2E + AM_SHIFT;
        double k = kd - AM_SHIFT;
        double r = (c - k * AM_LN2_HI) - k * AM_LN2_LO;
        /* k as an integer: the low bits of kd (|k| <= 1077) */
        int64_t ki = (int64_t)(am_bits(kd) - am_bits(AM_SHIFT));
        int64_t k1 = ki / 2, k2 = ki - k1; /* each in [-539, 539]: 2^k1, 2^k2 normal */
        double s1 = am_from_bits((uint64_t)(k1 + 1023) << 52);
        double s2 = am_from_bits((uint64_t)(k2 + 1023) << 52);
        double p = 1.0 / 6227020800.0;
        p = 1.0 / 479001600.0 + r * p;
        p = 1.0 / 39916800.0 + r * p;
        p = 1.0 / 3628800.0 + r * p;
        p = 1.0 / 362880.0 + r * p;
        p = 1.0 / 40320.0 + r * p;
        p = 1.0 / 5040.0 + r * p;
        p = 1.0 / 720.0 + r * p;
        p = 1.0 / 120.0 + r * p;
        p = 1.0 / 24.0 + r * p;
        p = 1.0 / 6.0 + r * p;
        p = 0.5 + r * p;
        p = 1.0 + (r + (r * r) * p); /* 1 + (r + r^2 Q): the last rounding is the sum's */
        out[i] = (p * s1) * s2; /* p * s1 is exact; the second product rounds once */
    }
}

/* s[i] = sin(x[i]), c[i] = cos(x[i]) for i < n. */
static void array_sincos(int n, const double *x, double *s, double *c)
{
    int i;
    for (i = 0; i < n; ++i) {
        double a = x[i];
        double jd = a * AM_TWO_OVER_PI + AM_SHIFT;
        double j = jd - AM_SHIFT;
        uint64_t q = am_bits(jd); /* its low two bits are j mod 4 */
        /* r + rl = a - j pi/2 with pi/2 to 152 bits, so that an argument next to a
         * multiple of pi/2 (r tiny) keeps its relative accuracy too: the products of j
         * with the heads are exact, r1 + e1 = t - w and s2 + e2 = r1 - w3 exactly
         * (Fast2Sum; TwoSum for the second, where w3 may exceed r1), the rest is folded
         * in by a last Fast2Sum */
        double t = a - j * AM_PIO2_1, w = j * AM_PIO2_2, w3 = j * AM_PIO2_3;
        double r1 = t - w;
        double e1 = (t - r1) - w;
        double s2 = r1 - w3;
        double v = s2 - r1;
        double e2 = (r1 - (s2 - v)) + (-w3 - v);
        double tail = (e1 + e2) - j * AM_PIO2_3T;
        double r = s2 + tail;
        double rl = (s2 - r) + tail;
        double r2 = r * r;
        double ps = -1.0 / 355687428096000.0;
        double pc = -1.0 / 6402373705728000.0;
        double sr, cr, ss, cc, hz, h;
        ps = 1.0 / 1307674368000.0 + r2 * ps;
        ps = -1.0 / 6227020800.0 + r2 * ps;
        ps = 1.0 / 39916800.0 + r2 * ps;
        ps = -1.0 / 362880.0 + r2 * ps;
        ps = 1.0 / 5040.0 + r2 * ps;
        ps = -1.0 / 120.0 + r2 * ps;
        ps = 1.0 / 6.0 + r2 * ps;
        hz = 0.5 * r2;
        h = 1.0 - hz;
        /* sin(r + rl) = sin r + rl cos r, cos(r + rl) = cos r - rl sin r, to first order */
        sr = r - ((r * r2) * ps - rl * h);
        pc = 1.0 / 20922789888000.0 + r2 * pc;
        pc = -1.0 / 87178291200.0 + r2 * pc;
        pc = 1.0 / 479001600.0 + r2 * pc;
        pc = -1.0 / 3628800.0 + r2 * pc;
        pc = 1.0 / 40320.0 + r2 * pc;
        pc = -1.0 / 720.0 + r2 * pc;
        pc = 1.0 / 24.0 + r2 * pc;
        cr = h + ((((1.0 - h) - hz) + (r2 * r2) * pc) - r * rl); /* (1-h)-hz: h's rounding */
        ss = (q & 1u) ? cr : (a == 0.0 ? a : sr); /* sin(-0) = -0 */
        cc = (q & 1u) ? sr : cr;
        s[i] = (q & 2u) ? -ss : ss;
        c[i] = ((q + 1u) & 2u) ? -cc : cc;
    }
    for (i = 0; i < n; ++i) {
        if (!(fabs(x[i]) <= AM_TRIG_LIMIT)) { /* large, infinite or NaN */
            s[i] = sin(x[i]);
            c[i] = cos(x[i]);
        }
    }
}

#endif /* AUVLAB_ARRAY_MATH_H */
