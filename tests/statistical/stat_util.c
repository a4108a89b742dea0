/*
 * tests/statistical/stat_util.c - random numbers, run control, reporting and
 * direction helpers of the statistical verifier.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "stat.h"

/* ---- PCG32 (O'Neill 2014, pcg32_random_r) ---- */

/* Seed: state from `seed`, increment (odd) from `stream`. */
void stat_rng_seed(stat_rng *r, uint64_t seed, uint64_t stream)
{
    r->state = 0;
    r->inc = (stream << 1u) | 1u;
    stat_rng_u32(r);
    r->state += seed;
    stat_rng_u32(r);
}

/* LCG step, then the XSH-RR output permutation. */
uint32_t stat_rng_u32(stat_rng *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ULL + r->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

/* 24 bits: every value is exactly representable and < 1. */
float stat_rng_float(stat_rng *r)
{
    return (float)(stat_rng_u32(r) >> 8) * (1.0f / 16777216.0f);
}

/* 53 bits from two draws. */
double stat_rng_double(stat_rng *r)
{
    uint64_t hi = stat_rng_u32(r) >> 5, lo = stat_rng_u32(r) >> 6;
    return (double)(hi * 67108864.0 + lo) * (1.0 / 9007199254740992.0);
}

/* Three floats for mtl_bsdf_sample. */
void stat_rng_u3(stat_rng *r, float u[3])
{
    u[0] = stat_rng_float(r);
    u[1] = stat_rng_float(r);
    u[2] = stat_rng_float(r);
}

/* ---- run control ---- */

/* Bounds of MTL_STAT_SCALE: below 1e-4 no test has samples left, above 100
 * a run takes hours. */
#define SCALE_MIN 1e-4
#define SCALE_MAX 100.0

/* MTL_STAT_SCALE, parsed once per call (cheap; called a few times per run). */
double stat_scale(void)
{
    const char *s = getenv("MTL_STAT_SCALE");
    if (!s || !*s) return 1.0;
    char *end = NULL;
    double v = strtod(s, &end);
    if (end == s || !isfinite(v)) return 1.0;
    return v < SCALE_MIN ? SCALE_MIN : (v > SCALE_MAX ? SCALE_MAX : v);
}

/* Scaled count with a floor. */
long stat_count(double base, long minimum)
{
    double v = floor(base * stat_scale() + 0.5);
    return v < (double)minimum ? minimum : (long)v;
}

/* CLOCK_MONOTONIC in seconds. */
double stat_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* "K/N" with 1 <= K <= N. */
int stat_shard_parse(int argc, char **argv, int *k, int *n)
{
    *k = 1;
    *n = 1;
    if (argc < 2) return 0;
    if (sscanf(argv[1], "%d/%d", k, n) != 2 || *n < 1 || *k < 1 || *k > *n) {
        fprintf(stderr, "usage: %s [K/N]   (run shard K of N)\n", argv[0]);
        return -1;
    }
    return 0;
}

/* Substring match against MTL_STAT_FILTER. */
int stat_selected(const char *name)
{
    const char *f = getenv("MTL_STAT_FILTER");
    return !f || !*f || strstr(name, f) != NULL;
}

/* One verdict line. */
int stat_report(stat_tally *t, int pass, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs(pass ? "PASS " : "FAIL ", stdout);
    vprintf(fmt, ap);
    fputc('\n', stdout);
    va_end(ap);
    t->cases++;
    if (!pass) t->failed++;
    fflush(stdout);
    return pass;
}

/* One informational line. */
void stat_info(stat_tally *t, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("INFO ", stdout);
    vprintf(fmt, ap);
    fputc('\n', stdout);
    va_end(ap);
    t->infos++;
}

/* Summary line; exit code 1 on any failure or when nothing ran. */
int stat_finish(const stat_tally *t, const char *test_name, double t_start)
{
    printf("%s: %ld cases, %ld failed, %ld info, %.1f s (MTL_STAT_SCALE %g)\n", test_name,
           t->cases, t->failed, t->infos, stat_seconds() - t_start, stat_scale());
    if (t->cases == 0) {
        fprintf(stderr, "%s: no test case ran\n", test_name);
        return 1;
    }
    return t->failed ? 1 : 0;
}

/* ---- directions ---- */

/* (sin cos phi, sin sin phi, mu), in double before rounding. */
mtl_vec3 stat_dir(double mu, double phi)
{
    double s = sqrt(fmax(0.0, 1.0 - mu * mu));
    mtl_vec3 w = {(float)(s * cos(phi)), (float)(s * sin(phi)), (float)mu};
    return w;
}

/* Reflection about the z axis: (-x, -y, z). */
mtl_vec3 stat_mirror(mtl_vec3 w)
{
    mtl_vec3 m = {-w.x, -w.y, w.z};
    return m;
}

/* Snell: n_w sin(theta_w) = n_t sin(theta_t), the tangential part flips sign
 * (the refracted ray leaves on the other side, pointing away from it). */
int stat_refract(mtl_vec3 w, double ior, mtl_vec3 *out)
{
    double n_w = w.z >= 0 ? 1.0 : ior, n_t = w.z >= 0 ? ior : 1.0;
    double e = n_w / n_t;
    double sin2_t = e * e * (1.0 - (double)w.z * w.z);
    if (sin2_t >= 1.0) return 0;
    double cos_t = sqrt(1.0 - sin2_t);
    out->x = (float)(-e * w.x);
    out->y = (float)(-e * w.y);
    out->z = (float)(w.z >= 0 ? -cos_t : cos_t);
    return 1;
}

/* Archimedes: z uniform in [-1, 1]. */
mtl_vec3 stat_uniform_sphere(stat_rng *r)
{
    double z = 2.0 * stat_rng_double(r) - 1.0;
    return stat_dir(z, 2.0 * STAT_PI * stat_rng_double(r));
}

/* atan2 form: accurate for small and large angles alike. */
double stat_angle(mtl_vec3 a, mtl_vec3 b)
{
    double cx = (double)a.y * b.z - (double)a.z * b.y;
    double cy = (double)a.z * b.x - (double)a.x * b.z;
    double cz = (double)a.x * b.y - (double)a.y * b.x;
    double d = (double)a.x * b.x + (double)a.y * b.y + (double)a.z * b.z;
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), d);
}

/* Relative comparison with an absolute floor (NaN never compares close). */
int stat_close(double a, double b, double rel, double abs_floor)
{
    return fabs(a - b) <= rel * fmax(fabs(a), fabs(b)) + abs_floor;
}

/* pbrt's FrDielectric algebra (REFERENCES.md sec. 3.1), in double. */
double stat_fresnel_dielectric(double cos_i, double eta)
{
    if (cos_i < 0) {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    double sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0) return 1.0;
    double cos_t = sqrt(1.0 - sin2_t);
    double r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    double r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (r_par * r_par + r_perp * r_perp);
}

/* The medium of w: 1 above the surface (z >= 0), ior below. */
double stat_side_ior(mtl_vec3 w, double ior)
{
    return w.z >= 0 ? 1.0 : ior;
}
