/*
 * runtime/src/lobes/fibre.c - d'Eon's longitudinal fibre scattering in log
 * space and its sampler (fibre.h; REFERENCES.md sec. 16). Used by the fuzz
 * lobe and by the hair model.
 *
 * Mp is evaluated in log space in double precision: sinh(1 / v) overflows for
 * v < ~0.0014 and I0 overflows for arguments above ~700. The log-I0 asymptotic
 * series carries its correction terms outside the 1/2: pbrt-v4's LogI0 puts
 * 1/(8x) inside it and truncates its power series at 10 terms, which loses up
 * to 0.7 % of a lobe's energy at v in [0.02, 0.1] (REFERENCES.md sec. 16).
 */
#include <math.h>

#include "fibre.h"

/* Above this argument ln I0 uses the asymptotic series, whose first omitted term
 * is < 4e-7 there; below it the power series converges in < 40 terms. */
#define LOGI0_ASYMPTOTIC_X 15.0

/* ln I0(x), x >= 0. Power series sum_k (x^2/4)^k / (k!)^2 up to
 * LOGI0_ASYMPTOTIC_X, else x - ln(2 pi x) / 2 + ln(1 + r + 9/2 r^2 + 75/2 r^3 +
 * 3675/8 r^4), r = 1 / (8x) (Abramowitz & Stegun 9.7.1; d'Eon 2011 sec. 4). */
double fibre_log_i0(double x)
{
    if (x > LOGI0_ASYMPTOTIC_X) {
        double r = 1 / (8 * x);
        double series = 1 + r * (1 + r * (4.5 + r * (37.5 + r * 459.375)));
        return x - 0.5 * log(2 * 3.14159265358979323846 * x) + log(series);
    }
    double q = 0.25 * x * x, term = 1, sum = 1;
    for (int k = 1; k < 60 && term > 1e-17 * sum; k++) {
        term *= q / ((double)k * k);
        sum += term;
    }
    return log(sum);
}

/* ln sinh(y) for y > 0, without overflow: y - ln 2 + ln(1 - e^(-2y)). */
double fibre_log_sinh(double y)
{
    return y - 0.69314718055994530942 + log(-expm1(-2 * y));
}

/* d'Eon et al. 2011 longitudinal scattering function (REFERENCES.md sec. 16),
 * in log space; normalised so that its integral against cos(theta_i) d(theta_i)
 * over [-pi/2, pi/2] is 1. */
double fibre_mp(double sin_i, double cos_i, double sin_o, double cos_o, double v)
{
    double a = sin_i * sin_o / v, b = cos_i * cos_o / v;
    double ln_mp = fibre_log_i0(b) - a - fibre_log_sinh(1 / v) - log(2 * v);
    return exp(ln_mp);
}

/* sin(theta_i) drawn from Mp for theta_o (d'Eon et al. 2013; pbrt-v4 SampleMp):
 * cos t = 1 + v ln(u0 + (1 - u0) e^(-2/v)), then
 * sin_i = -cos t sin_o + sin t cos(2 pi u1) cos_o. The logarithm's argument is
 * 0 only when u0 = 0 and e^(-2/v) underflows; cos t = -1 is its limit. */
double fibre_sample_mp(double v, double sin_o, double cos_o, double u0, double u1)
{
    double x = u0 + (1 - u0) * exp(-2 / v);
    double cos_t = x > 0 ? fmax(-1.0, 1 + v * log(x)) : -1.0;
    double sin_t = sqrt(fmax(0.0, 1 - cos_t * cos_t));
    double sin_i = -cos_t * sin_o + sin_t * cos(2 * 3.14159265358979323846 * u1) * cos_o;
    return fmin(1.0, fmax(-1.0, sin_i));
}
