/*
 * tests/statistical/test_selftest.c - the verifier verified: the incomplete
 * gamma against closed forms, the cubature against known integrals (including
 * a lobe far narrower than a grid cell), and the chi-square test end to end
 * against samplers written here, one right and several subtly wrong. Needs no
 * BSDF, so it runs before the lobes exist.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

/* ---- closed forms ---- */

/* Q(k, x) = e^-x sum_{j<k} x^j / j! for integer k. */
static double poisson_q(int k, double x)
{
    double term = 1, sum = 1;
    for (int j = 1; j < k; j++) {
        term *= x / j;
        sum += term;
    }
    return exp(-x) * sum;
}

static void test_gamma(stat_tally *t)
{
    static const double xs[] = {1e-3, 0.1, 1, 4.5, 30, 200};
    double worst = 0;
    for (size_t i = 0; i < sizeof xs / sizeof xs[0]; i++) {
        double x = xs[i];
        worst = fmax(worst, fabs(stat_gamma_q(1, x) - exp(-x)) / exp(-x));
        worst = fmax(worst, fabs(stat_gamma_q(0.5, x) - erfc(sqrt(x))) / erfc(sqrt(x)));
        worst = fmax(worst, fabs(stat_gamma_q(7, x) - poisson_q(7, x)) / poisson_q(7, x));
    }
    stat_report(t, worst < 1e-9, "gamma_q against exp, erfc and the Poisson sum: worst rel %.2e",
                worst);
    /* chi2 with many dof is close to a normal N(dof, 2 dof): p(dof) ~ 0.5. */
    double p = stat_chi2_pvalue(20000, 20000);
    stat_report(t, fabs(p - 0.5) < 0.01, "p-value of chi2 = dof = 20000: %.4f (about 0.5)", p);
    double s = stat_sidak(0.01, 100);
    stat_report(t, fabs(s - 1.00503e-4) < 1e-8, "Sidak alpha for 100 tests: %.6e", s);
}

/* ---- densities and samplers written here ---- */

typedef struct vmf {
    mtl_vec3 axis;
    double kappa;
    double scale; /* the density is multiplied by this (a deliberate error) */
} vmf;

/* von Mises-Fisher density kappa / (2 pi (1 - e^-2 kappa)) e^(kappa (mu - 1)),
 * with 1 - mu = |w - axis|^2 / 2 (no cancellation near the peak). */
static double vmf_pdf(const vmf *v, mtl_vec3 w)
{
    double dx = (double)w.x - v->axis.x, dy = (double)w.y - v->axis.y;
    double dz = (double)w.z - v->axis.z;
    double one_minus_mu = 0.5 * (dx * dx + dy * dy + dz * dz);
    return v->scale * v->kappa / (2 * STAT_PI * -expm1(-2 * v->kappa)) *
           exp(-v->kappa * one_minus_mu);
}

static void vmf_density(void *ctx, mtl_vec3 w, double out[STAT_MAX_CH])
{
    out[0] = vmf_pdf(ctx, w);
}

/* A frame around axis a (Duff et al. 2017 branchless ONB). */
static void frame(mtl_vec3 a, mtl_vec3 *t, mtl_vec3 *b)
{
    float sign = copysignf(1.0f, a.z), p = -1.0f / (sign + a.z), q = a.x * a.y * p;
    *t = (mtl_vec3){1.0f + sign * a.x * a.x * p, sign * q, -sign * a.x};
    *b = (mtl_vec3){q, sign + a.y * a.y * p, -a.y};
}

/* Inverse CDF of the vMF cosine, uniform azimuth, then rotate to the axis. */
static mtl_vec3 vmf_sample(const vmf *v, stat_rng *r)
{
    double u = stat_rng_double(r), k = v->kappa;
    double mu = 1 + log(u + (1 - u) * exp(-2 * k)) / k;
    double s = sqrt(fmax(0, 1 - mu * mu)), phi = 2 * STAT_PI * stat_rng_double(r);
    mtl_vec3 t, b, a = v->axis;
    frame(a, &t, &b);
    double x = s * cos(phi), y = s * sin(phi);
    mtl_vec3 w = {(float)(x * t.x + y * b.x + mu * a.x), (float)(x * t.y + y * b.y + mu * a.y),
                  (float)(x * t.z + y * b.z + mu * a.z)};
    return w;
}

/* Cosine-weighted hemisphere density cos^n (n + 1) / (2 pi), z > 0. */
static void cos_density(void *ctx, mtl_vec3 w, double out[STAT_MAX_CH])
{
    double n = *(const double *)ctx;
    out[0] = w.z > 0 ? (n + 1) / (2 * STAT_PI) * pow(w.z, n) : 0;
}

/* Malley's method: cosine-weighted (exponent 1) directions. */
static mtl_vec3 cos_sample(stat_rng *r)
{
    double u1 = stat_rng_double(r), u2 = stat_rng_double(r);
    double rad = sqrt(u1), phi = 2 * STAT_PI * u2;
    mtl_vec3 w = {(float)(rad * cos(phi)), (float)(rad * sin(phi)), (float)sqrt(1 - u1)};
    return w;
}

/* ---- cubature ---- */

static void test_quad_vmf(stat_tally *t, mtl_vec3 axis, double kappa, int seeded)
{
    vmf v = {axis, kappa, 1};
    stat_grid g = {64, 128};
    stat_quad q;
    memset(&q, 0, sizeof q);
    q.f = vmf_density;
    q.ctx = &v;
    q.nch = 1;
    q.tol_rel = 1e-4; /* the float directions' noise on a kappa = 1e6 lobe: ~6e-5 */
    q.tol_abs = 1e-10;
    q.seeds = &axis;
    q.nseeds = seeded;
    q.seed_depth = 8;
    q.max_depth = 32;
    q.budget = 50000000L;
    q.cell_budget = 2000000L;
    double val, err;
    stat_quad_sphere(&q, &g, &val, &err);
    stat_quad_release(&q);
    stat_report(t, fabs(val - 1) < 1e-4, "cubature of a vMF lobe kappa=%g axis=(%.2f,%.2f,%.2f)"
                " %s: %.8f (err est %.1e, %ld evals)", kappa, axis.x, axis.y, axis.z,
                seeded ? "seeded" : "unseeded", val, err, q.evals);
}

static void test_quad(stat_tally *t)
{
    double n = 1;
    stat_grid g = {16, 32};
    stat_quad q;
    memset(&q, 0, sizeof q);
    q.f = cos_density;
    q.ctx = &n;
    q.nch = 1;
    q.tol_rel = 1e-8;
    q.tol_abs = 1e-12;
    q.max_depth = 20;
    double val, err;
    stat_quad_sphere(&q, &g, &val, &err);
    stat_quad_release(&q);
    stat_report(t, fabs(val - 1) < 1e-7, "cubature of cos/pi: %.12f", val);
    test_quad_vmf(t, stat_dir(1, 0), 1e6, 1);
    test_quad_vmf(t, stat_dir(0.3, 1.1), 1e6, 1);
    test_quad_vmf(t, stat_dir(-0.999, 2.0), 3e5, 1);
    test_quad_vmf(t, stat_dir(0.8, 4.0), 100, 0);
}

/* ---- chi-square end to end ---- */

typedef enum sampler_kind { S_COS, S_VMF } sampler_kind;

/* Histogram n samples; drop a fraction `lose` of them as failed samples. */
static long fill(const stat_grid *g, long *obs, long n, sampler_kind kind, const vmf *v,
                 double lose, uint64_t seed)
{
    stat_rng r;
    stat_rng_seed(&r, seed, 7);
    long missing = 0;
    memset(obs, 0, sizeof *obs * (size_t)(g->nz * g->nphi));
    for (long i = 0; i < n; i++) {
        mtl_vec3 w = kind == S_COS ? cos_sample(&r) : vmf_sample(v, &r);
        if (stat_rng_double(&r) < lose) {
            missing++;
            continue;
        }
        int c = stat_grid_cell(g, w);
        if (c < 0) missing++;
        else obs[c]++;
    }
    return missing;
}

/* One end-to-end run: sampler vs density; `expect_pass` is the verdict a
 * correct verifier must reach. */
static void chi2_case(stat_tally *t, const char *what, sampler_kind kind, vmf *v, double lose,
                      stat_integrand density, void *ctx, int expect_pass)
{
    const long n = 400000; /* not scaled: the self-test must keep its power */
    stat_grid g = stat_grid_for(n, 100);
    long *obs = calloc((size_t)(g.nz * g.nphi), sizeof *obs);
    long missing = fill(&g, obs, n, kind, v, lose, 12345);
    const long *const hist[1] = {obs};
    mtl_vec3 seed = v ? v->axis : stat_dir(1, 0);
    stat_expected e;
    stat_expected_compute(&g, density, ctx, &seed, 1, n, hist, 1, &e);
    stat_chi2_result res;
    stat_chi2_run(&g, obs, missing, n, &e, 1e-4, &res);
    stat_report(t, res.pass == expect_pass, "chi2 self-test %s: chi2=%.1f dof=%d p=%.3g int=%.5f"
                " miss=%.5f -> %s (expected %s)%s%s", what, res.chi2, res.dof, res.pvalue,
                res.integral, res.missing_observed, res.pass ? "pass" : "fail",
                expect_pass ? "pass" : "fail", res.why[0] ? ": " : "", res.why);
    stat_expected_free(&e);
    free(obs);
}

static void test_chi2(stat_tally *t)
{
    double one = 1, wrong_exp = 1.1;
    chi2_case(t, "cosine vs cos/pi", S_COS, NULL, 0, cos_density, &one, 1);
    chi2_case(t, "cosine vs cos^1.1 (wrong shape)", S_COS, NULL, 0, cos_density, &wrong_exp, 0);
    vmf sharp = {stat_dir(0.6, 0.7), 2e4, 1};
    chi2_case(t, "vMF kappa=2e4 vs itself", S_VMF, &sharp, 0, vmf_density, &sharp, 1);
    vmf sharp_lost = {stat_dir(0.6, 0.7), 2e4, 0.97};
    chi2_case(t, "vMF losing 3 %, pdf scaled 0.97", S_VMF, &sharp_lost, 0.03, vmf_density,
              &sharp_lost, 1);
    vmf unscaled = {stat_dir(0.6, 0.7), 2e4, 1};
    chi2_case(t, "vMF losing 1 %, pdf not scaled (mass)", S_VMF, &unscaled, 0.01, vmf_density,
              &unscaled, 0);
    vmf over = {stat_dir(0.6, 0.7), 2e4, 1.02};
    chi2_case(t, "vMF vs pdf integrating to 1.02", S_VMF, &over, 0, vmf_density, &over, 0);
    vmf narrow = {stat_dir(0.6, 0.7), 2.2e4, 1};
    chi2_case(t, "vMF kappa=2e4 vs kappa=2.2e4 (10 % narrower)", S_VMF, &sharp, 0, vmf_density,
              &narrow, 0);
}

int main(void)
{
    double t0 = stat_seconds();
    stat_tally t = {0, 0, 0};
    test_gamma(&t);
    test_quad(&t);
    test_chi2(&t);
    return stat_finish(&t, "stat-selftest", t0);
}
