/*
 * tests/subsurface/sss_test.h - shared helpers of the subsurface tests: an
 * independent radial quadrature (composite Gauss-Legendre on geometric panels;
 * it shares no code with the runtime), a PCG32 generator, the flat medium.
 */
#ifndef MTL_SSS_TEST_H
#define MTL_SSS_TEST_H

#include <math.h>
#include <stdint.h>

#include "mtl/bssrdf.h"
#include "sss_tool.h" /* random numbers and the flat medium, shared with mtl_sss */

#define TPI 3.14159265358979323846

/* integrand of r */
typedef double (*radial_fn)(void *ctx, double r);

/* int_a^b f(r) dr by 8-point Gauss-Legendre on `panels` panels: geometric
 * between a and b when a > 0 (uniform when a = 0). */
static double interval_integral(radial_fn f, void *ctx, double a, double b, int panels)
{
    static const double x[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                0.9602898564975363};
    static const double w[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                0.1012285362903763};
    double sum = 0, q = a > 0 ? pow(b / a, 1.0 / panels) : 1;
    for (int p = 0; p < panels; p++) {
        double lo = a > 0 ? a * pow(q, p) : b * p / panels;
        double hi = a > 0 ? a * pow(q, p + 1) : b * (p + 1) / panels;
        double m = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
        for (int i = 0; i < 4; i++)
            sum += w[i] * h * (f(ctx, m - h * x[i]) + f(ctx, m + h * x[i]));
    }
    return sum;
}

/* int_0^b f(r) dr: [0, a] in 4 uniform panels, then `panels` geometric ones. */
static double radial_integral(radial_fn f, void *ctx, double a, double b, int panels)
{
    return interval_integral(f, ctx, 0, a, 4) + interval_integral(f, ctx, a, b, panels);
}

static inline float rgb_at(mtl_rgb c, int i) { return i == 0 ? c.r : (i == 1 ? c.g : c.b); }

#endif /* MTL_SSS_TEST_H */
