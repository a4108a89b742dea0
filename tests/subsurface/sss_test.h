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

typedef struct pcg {
    uint64_t s, inc;
} pcg;

static inline uint32_t pcg_u32(pcg *r)
{
    uint64_t old = r->s;
    r->s = old * 6364136223846793005ULL + r->inc;
    uint32_t xs = (uint32_t)(((old >> 18u) ^ old) >> 27u), rot = (uint32_t)(old >> 59u);
    return (xs >> rot) | (xs << ((-rot) & 31));
}
static inline void pcg_seed(pcg *r, uint64_t seed)
{
    r->s = 0, r->inc = (seed << 1) | 1;
    (void)pcg_u32(r);
    r->s += seed * 0x9E3779B97F4A7C15ULL;
    (void)pcg_u32(r);
}
static inline float pcg_float(void *r) { return (float)(pcg_u32(r) >> 8) * 0x1p-24f; }

/* The surface z = 0 above the medium z < 0. */
static inline int plane_hit(void *user, mtl_vec3 o, mtl_vec3 d, float tmax, float *t, mtl_vec3 *n)
{
    (void)user;
    if (!(d.z > 0))
        return 0;
    float th = o.z < 0 ? -o.z / d.z : 0;
    if (!(th < tmax))
        return 0;
    *t = th;
    n->x = 0, n->y = 0, n->z = 1;
    return 1;
}

static inline float rgb_at(mtl_rgb c, int i) { return i == 0 ? c.r : (i == 1 ? c.g : c.b); }

#endif /* MTL_SSS_TEST_H */
