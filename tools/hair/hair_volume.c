/*
 * tools/hair/hair_volume.c - the semi-infinite hair slab of hair_volume.h.
 */
#include <math.h>

#include "hair_volume.h"

#define VOL_PI 3.14159265358979323846
/* Russian roulette: below this path weight (the largest channel), survive
 * with probability weight / VOL_RR and carry weight VOL_RR (unbiased). */
#define VOL_RR 0.05
/* A path longer than this is dropped (scores 0); the count is far above the
 * mean collision count of every fitted colour (the tool prints it). */
#define VOL_MAX_EVENTS 100000

/* SplitMix64 (Steele et al. 2014): a small generator with 64-bit state. */
static uint64_t next_u64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double uniform(uint64_t *s) { return (double)(next_u64(s) >> 11) * (1.0 / 9007199254740992.0); }

/* An orthonormal pair (a, b) perpendicular to unit n (Duff et al. 2017). */
static void basis(const double n[3], double a[3], double b[3])
{
    double sign = n[2] >= 0 ? 1.0 : -1.0, k = -1 / (sign + n[2]), m = n[0] * n[1] * k;
    a[0] = 1 + sign * n[0] * n[0] * k, a[1] = sign * m, a[2] = -sign * n[0];
    b[0] = m, b[1] = sign + n[1] * n[1] * k, b[2] = -n[1];
}

/* A fibre tangent for ray direction d, density proportional to |sin(d, T)|:
 * cos(d, T) has density (2 / pi) sqrt(1 - c^2), the x marginal of a uniform
 * disc point; the azimuth about d is uniform. */
static void sample_tangent(const double d[3], uint64_t *s, double t[3])
{
    double c = sqrt(uniform(s)) * cos(2 * VOL_PI * uniform(s)), sn = sqrt(fmax(0.0, 1 - c * c));
    double phi = 2 * VOL_PI * uniform(s), a[3], b[3];
    basis(d, a, b);
    for (int k = 0; k < 3; k++)
        t[k] = c * d[k] + sn * (cos(phi) * a[k] + sin(phi) * b[k]);
}

/* One collision: the new direction into d and the weight factor into w.
 * Returns 0 when the model produced no direction. */
static int scatter(const mtl_hair_params *p, double d[3], uint64_t *s, double w[3])
{
    double t[3], y[3], z[3];
    sample_tangent(d, s, t);
    basis(t, y, z);
    mtl_hair_state st;
    mtl_hair_setup(&st, p, (float)(2 * uniform(s) - 1));
    mtl_vec3 wo = {(float)-(d[0] * t[0] + d[1] * t[1] + d[2] * t[2]),
                   (float)-(d[0] * y[0] + d[1] * y[1] + d[2] * y[2]),
                   (float)-(d[0] * z[0] + d[1] * z[1] + d[2] * z[2])};
    float u[4] = {(float)uniform(s), (float)uniform(s), (float)uniform(s), (float)uniform(s)};
    for (int k = 0; k < 4; k++)
        u[k] = fminf(u[k], 0x1.fffffep-1f);
    mtl_vec3 wi;
    mtl_rgb v;
    float pdf;
    if (!mtl_hair_sample(&st, wo, u, &wi, &v, &pdf))
        return 0;
    for (int k = 0; k < 3; k++)
        d[k] = wi.x * t[k] + wi.y * y[k] + wi.z * z[k];
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int k = 0; k < 3; k++)
        d[k] /= l;
    w[0] = v.r / pdf, w[1] = v.g / pdf, w[2] = v.b / pdf;
    return 1;
}

/* One path from z = 0 straight down; adds its score to sum. */
static long walk(const mtl_hair_params *p, uint64_t *s, double score[3])
{
    double pos_z = 0, d[3] = {0, 0, -1}, wt[3] = {1, 1, 1};
    score[0] = score[1] = score[2] = 0;
    for (long n = 1; n <= VOL_MAX_EVENTS; n++) {
        pos_z += -log(1 - uniform(s)) * d[2];
        if (pos_z > 0) {
            for (int c = 0; c < 3; c++)
                score[c] = wt[c];
            return n;
        }
        double f[3];
        if (!scatter(p, d, s, f))
            return n;
        for (int c = 0; c < 3; c++)
            wt[c] *= f[c];
        double big = fmax(wt[0], fmax(wt[1], wt[2]));
        if (big < VOL_RR) {
            if (uniform(s) * VOL_RR >= big)
                return n;
            for (int c = 0; c < 3; c++)
                wt[c] *= VOL_RR / big;
        }
    }
    return VOL_MAX_EVENTS;
}

/* hair_volume_reflectance (hair_volume.h). */
void hair_volume_reflectance(const mtl_hair_params *p, long paths, uint64_t seed, double out[3],
                             double err[3], double *events)
{
    uint64_t s = seed * 0x2545f4914f6cdd1dULL + 1;
    double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0}, nev = 0;
    for (long i = 0; i < paths; i++) {
        double sc[3];
        nev += (double)walk(p, &s, sc);
        for (int c = 0; c < 3; c++)
            sum[c] += sc[c], sum2[c] += sc[c] * sc[c];
    }
    for (int c = 0; c < 3; c++) {
        out[c] = sum[c] / paths;
        err[c] = sqrt(fmax(0.0, sum2[c] / paths - out[c] * out[c]) / paths);
    }
    if (events)
        *events = nev / paths;
}
