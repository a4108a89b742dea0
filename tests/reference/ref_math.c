/*
 * tests/reference/ref_math.c - the references' own small numerics: random
 * numbers, directions, dielectric Fresnel, running estimates. Nothing here
 * comes from runtime/src.
 */
#include <math.h>

#include "ref.h"

/* PCG32 XSH-RR (O'Neill 2014, "PCG: A family of simple fast space-efficient
 * statistically good algorithms for random number generation", sec. 6.3). */
static uint32_t rng_u32(ref_rng *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ULL + r->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31u));
}

/* Seed as in the PCG reference implementation (pcg32_srandom_r). */
void ref_rng_seed(ref_rng *r, uint64_t seed, uint64_t stream)
{
    r->state = 0;
    r->inc = (stream << 1u) | 1u;
    (void)rng_u32(r);
    r->state += seed;
    (void)rng_u32(r);
}

/* 53 random bits from two draws. */
double ref_rng_next(ref_rng *r)
{
    uint64_t hi = rng_u32(r) >> 5, lo = rng_u32(r) >> 6;
    return (double)(hi * 67108864u + lo) * (1.0 / 9007199254740992.0);
}

/* Spherical to Cartesian with +z the pole. */
ref_vec ref_dir(double mu, double phi)
{
    double s = sqrt(fmax(0.0, 1.0 - mu * mu));
    return (ref_vec){s * cos(phi), s * sin(phi), mu};
}

mtl_vec3 ref_to_mtl(ref_vec v)
{
    return (mtl_vec3){(float)v.x, (float)v.y, (float)v.z};
}

ref_vec ref_from_mtl(mtl_vec3 v)
{
    return (ref_vec){v.x, v.y, v.z};
}

/* Exact unpolarised Fresnel reflectance (Born & Wolf; pbrt-v4 FrDielectric):
 * r_par = (eta c_i - c_t) / (eta c_i + c_t), r_perp = (c_i - eta c_t) /
 * (c_i + eta c_t), F = (r_par^2 + r_perp^2) / 2, with Snell's law for c_t. */
double ref_fresnel(double cos_i, double eta)
{
    if (cos_i < 0) {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    cos_i = fmin(cos_i, 1.0);
    double sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0) return 1.0;
    double cos_t = sqrt(1.0 - sin2_t);
    double r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    double r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (r_par * r_par + r_perp * r_perp);
}

void ref_accum_add(ref_accum *a, const double v[3])
{
    for (int c = 0; c < 3; c++) {
        a->sum[c] += v[c];
        a->sum2[c] += v[c] * v[c];
    }
    a->n++;
}

/* Mean and standard error of the mean (sample variance / (n - 1)). */
ref_estimate ref_accum_get(const ref_accum *a)
{
    ref_estimate e = {.n = a->n};
    if (a->n == 0) return e;
    for (int c = 0; c < 3; c++) {
        double m = a->sum[c] / (double)a->n;
        double var = a->sum2[c] / (double)a->n - m * m;
        e.mean[c] = m;
        e.se[c] = a->n > 1 ? sqrt(fmax(var, 0.0) / (double)(a->n - 1)) : 0.0;
    }
    return e;
}
