/*
 * tools/fit/trap.c - the light a dielectric coat traps over a glossy base
 * (trap.h): an independent random walk between a smooth interface and a
 * single-scattering microfacet base, in double precision. It shares no code
 * with the runtime lobes; the Fresnel is fit_sim.c's.
 */
#include <math.h>

#include "trap.h"

#define PI_D 3.14159265358979323846
/* A walk ends when its throughput (with base albedo 1) is below this, or
 * after TRAP_MAX_BOUNCES base bounces. */
#define TRAP_MIN_WEIGHT 1e-7
#define TRAP_MAX_BOUNCES 256
/* Independent batches for the standard error. */
#define TRAP_BATCHES 8

/* A splitmix64 stream: fit_hash of a counter stepped by the golden ratio. */
typedef struct trap_rng {
    uint64_t s;
} trap_rng;

static double next_unit(trap_rng *r)
{
    uint64_t z = fit_hash(r->s);
    r->s += 0x9e3779b97f4a7c15ull;
    return ((double)(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

/* Smith Lambda of a direction of cosine mu > 0. */
static double lambda(int ndf, double alpha, double mu)
{
    double t2 = (1 - mu * mu) / (mu * mu);
    if (!(t2 > 0))
        return 0;
    if (ndf == FIT_GGX)
        return 0.5 * (sqrt(1 + alpha * alpha * t2) - 1);
    double a = 1 / (alpha * sqrt(t2));
    if (a > 30)
        return 0;
    return 0.5 * (erf(a) - 1) + exp(-a * a) / (2 * a * sqrt(PI_D));
}

/* A microfacet normal drawn with density D(m) m.z. */
static void sample_normal(int ndf, double alpha, double u0, double u1, double m[3])
{
    double t2 = ndf == FIT_GGX ? alpha * alpha * u0 / (1 - u0) : -alpha * alpha * log(1 - u0);
    double c = 1 / sqrt(1 + t2), s = sqrt(fmax(0, 1 - c * c)), phi = 2 * PI_D * u1;
    m[0] = s * cos(phi), m[1] = s * sin(phi), m[2] = c;
}

/* One walk from the inside direction v (unit, pointing up, where the light
 * came from): adds sum_b q_b rho^b (1 - F_b) for both albedos. */
static void walk(const trap_case *c, const double v0[3], trap_rng *r, double *w_one,
                 double *w_rho)
{
    double v[3] = {v0[0], v0[1], v0[2]}, q = 1, rho_b = 1;
    for (int b = 0; b < TRAP_MAX_BOUNCES && q > TRAP_MIN_WEIGHT; b++) {
        double m[3];
        sample_normal(c->ndf, c->alpha, next_unit(r), next_unit(r), m);
        double vm = v[0] * m[0] + v[1] * m[1] + v[2] * m[2];
        if (!(vm > 0))
            return;
        double wi[3] = {2 * vm * m[0] - v[0], 2 * vm * m[1] - v[1], 2 * vm * m[2] - v[2]};
        if (!(wi[2] > 0))
            return;
        double g2 = 1 / (1 + lambda(c->ndf, c->alpha, v[2]) + lambda(c->ndf, c->alpha, wi[2]));
        q *= g2 * vm / (v[2] * m[2]);
        rho_b *= c->rho;
        double f = fit_fresnel(wi[2], 1 / c->eta); /* from inside: 1 under TIR */
        *w_one += q * (1 - f);
        *w_rho += q * rho_b * (1 - f);
        q *= f; /* reflected back down by the smooth interface */
        v[0] = -wi[0], v[1] = -wi[1], v[2] = wi[2];
    }
}

int trap_simulate(const trap_case *c, long n, uint64_t seed, trap_result *out)
{
    out->K = out->D_se = 0;
    out->D = 1;
    if (!(c->eta > 1 + 1e-6) || !(c->rho > 0 && c->rho < 1) || n < TRAP_BATCHES)
        return 0; /* no interface (nothing is trapped), or a degenerate albedo */
    double mu = fmin(fmax(c->mu, 0), 1), s = sqrt(1 - mu * mu) / c->eta;
    double v0[3] = {s, 0, sqrt(fmax(0, 1 - s * s))};
    if (c->alpha <= 0) { /* a mirror base: every bounce sees F(mu') again */
        double f = fit_fresnel(v0[2], 1 / c->eta);
        out->K = f;
        out->D = (1 - f) / (1 - c->rho * f);
        return 1;
    }
    double d_sq = 0, d_sum = 0;
    long per = n / TRAP_BATCHES;
    for (int bt = 0; bt < TRAP_BATCHES; bt++) {
        trap_rng r = {seed ^ (0xd1b54a32d192ed03ull * (uint64_t)(bt + 1))};
        double w1 = 0, wr = 0;
        for (long i = 0; i < per; i++)
            walk(c, v0, &r, &w1, &wr);
        double d = w1 > 0 ? wr / (c->rho * w1) : 1;
        d_sq += d * d, d_sum += d;
    }
    double mean = d_sum / TRAP_BATCHES;
    out->D = mean;
    out->D_se = sqrt(fmax(0, d_sq / TRAP_BATCHES - mean * mean) / (TRAP_BATCHES - 1));
    out->K = fmin(fmax((1 - mean) / (1 - c->rho * mean), 0), 1);
    return 1;
}
