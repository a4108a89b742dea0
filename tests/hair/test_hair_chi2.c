/*
 * tests/hair/test_hair_chi2.c - sampling of the hair model against its pdf
 * (REFERENCES.md sec. 1.1, 16):
 *   - chi-square of mtl_hair_sample's directions against mtl_hair_pdf on the
 *     equal-area grid of tests/statistical (stat_core: adaptive cubature of
 *     the pdf per cell, pooling, regularised incomplete gamma, Sidak over all
 *     the cases of all shards), for absorbing, glinting fibres over roughness,
 *     h, tilt and both residual models;
 *   - every sample's value and pdf equal mtl_hair_eval's for the same pair;
 *   - two estimators of the albedo of an absorbing fibre agree: the mean of
 *     value / pdf over samples and the independent quadrature of
 *     tests/hair/hair_test.h (REFERENCES.md sec. 1.2: "they must agree").
 * Argument "K/N" runs shard K of N.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hair_test.h"

#define SAMPLES_BASE 200000
#define SAMPLES_MIN 20000
#define SAMPLES_PER_CELL 60.0
#define ALPHA_RUN 0.01

/* The chi-square cases. */
typedef struct hcase {
    double rough, h, tilt, theta_o;
    int residual;
    int only; /* 0: every lobe; 1: the residual alone; 2: TRT and glints alone */
} hcase;

static const hcase CASES[] = {
    {0.05, 0.2, 2, 0.3, 0, 0},   {0.1, -0.7, 2, -0.8, 1, 0}, {0.1, 1, 10, 0.5, 0, 0},
    {0.3, 0, 2, 0, 0, 0},        {0.3, 0.9, -10, 1.2, 1, 0}, {0.3, -1, 2, -1.4, 0, 0},
    {0.6, 0.5, 2, 0.9, 1, 0},    {0.6, -0.2, 10, -0.3, 0, 0}, {1, 0.4, 2, 0.2, 0, 0},
    {1, -0.999, 0, 1.5, 1, 0},   {0.2, 0.6, 4, 1.5707963, 0, 0}, {0.15, -0.4, 2, -0.2, 1, 0},
    /* one lobe family alone, so that its sampler carries the whole histogram */
    {0.3, 0.3, 2, 0.7, 0, 1}, {0.3, -0.6, 2, -0.4, 1, 1}, {0.1, 0.1, 2, 0.2, 0, 2},
};
#define NCASES ((int)(sizeof CASES / sizeof CASES[0]))

/* An absorbing, glinting fibre (light brown) for case c. */
static mtl_hair_params case_params(const hcase *c)
{
    mtl_hair_params p = ht_white(c->rough, c->tilt, c->residual);
    p.sigma_a = (mtl_rgb){0.25f, 0.55f, 1.2f};
    p.glint_gain = 0.7f;
    if (c->only == 1)
        p.gain_r = p.gain_tt = p.gain_trt = 0;
    if (c->only == 2)
        p.gain_r = p.gain_tt = 0;
    return p;
}

/* The grid's z axis is the fibre tangent: grid (x, y, z) = hair (y, z, x). */
static mtl_vec3 grid_to_hair(mtl_vec3 w) { return (mtl_vec3){w.z, w.x, w.y}; }
static mtl_vec3 hair_to_grid(mtl_vec3 w) { return (mtl_vec3){w.y, w.z, w.x}; }

typedef struct density_ctx {
    const mtl_hair_state *s;
    mtl_vec3 wo;
    long bad;
} density_ctx;

static void density(void *ctx, mtl_vec3 w, double out[STAT_MAX_CH])
{
    density_ctx *d = ctx;
    double p = mtl_hair_pdf(d->s, d->wo, grid_to_hair(w));
    if (!isfinite(p) || p < 0) {
        d->bad++;
        p = 0;
    }
    out[0] = p;
}

/* Fill the histogram, check each sample against eval, and accumulate the
 * estimator of the albedo. Returns the count of samples that disagree. */
static long fill(const stat_grid *g, const mtl_hair_state *s, mtl_vec3 wo, long n,
                 uint64_t seed, long *obs, long *missing, double est[3], double est2[3])
{
    stat_rng r;
    stat_rng_seed(&r, seed, 0x4a1f);
    memset(obs, 0, sizeof(long) * (size_t)(g->nz * g->nphi));
    *missing = 0;
    long mismatch = 0;
    for (int c = 0; c < 3; c++)
        est[c] = est2[c] = 0;
    for (long i = 0; i < n; i++) {
        float u[4] = {stat_rng_float(&r), stat_rng_float(&r), stat_rng_float(&r),
                      stat_rng_float(&r)};
        mtl_vec3 wi;
        mtl_rgb v, ve;
        float pdf, pe;
        if (!mtl_hair_sample(s, wo, u, &wi, &v, &pdf)) {
            (*missing)++;
            continue;
        }
        mtl_hair_eval(s, wo, wi, &ve, &pe);
        if (!(pe == pdf && ve.r == v.r && ve.g == v.g && ve.b == v.b))
            mismatch++;
        int cell = stat_grid_cell(g, hair_to_grid(wi));
        if (cell < 0)
            (*missing)++;
        else
            obs[cell]++;
        double w[3] = {v.r / pdf, v.g / pdf, v.b / pdf};
        for (int c = 0; c < 3; c++)
            est[c] += w[c], est2[c] += w[c] * w[c];
    }
    return mismatch;
}

/* The two albedo estimators of case c agree within 4 standard errors plus
 * the quadrature tolerance. */
static void check_estimators(stat_tally *t, const hcase *c, const mtl_hair_state *s,
                             mtl_vec3 wo, long n, const double est[3], const double est2[3])
{
    double q[4];
    long evals;
    ht_sphere_integral(s, wo, c->rough < 0.08 ? 320 : (c->rough < 0.2 ? 160 : 48), 2e-5, q,
                       &evals);
    int pass = 1;
    double m[3], se[3];
    for (int k = 0; k < 3; k++) {
        m[k] = est[k] / n;
        se[k] = sqrt(fmax(0.0, est2[k] / n - m[k] * m[k]) / n);
        if (!(fabs(m[k] - q[k]) <= 4 * se[k] + 1e-4 * q[k] + 1e-6))
            pass = 0;
    }
    stat_report(t, pass, "albedo r=%.2f h=%+.3f: sampled %.5f %.5f %.5f (+-%.1e) quadrature "
                "%.5f %.5f %.5f; pdf integral %.6f", c->rough, c->h, m[0], m[1], m[2], se[2],
                q[0], q[1], q[2], q[3]);
}

int main(int argc, char **argv)
{
    int shard, nshards;
    if (stat_shard_parse(argc, argv, &shard, &nshards) != 0)
        return 2;
    double t0 = stat_seconds(), alpha = stat_sidak(ALPHA_RUN, NCASES);
    long n = stat_count(SAMPLES_BASE, SAMPLES_MIN);
    /* The residual alone is broad: coarser cells give the test more power
     * against a smooth distortion of its sampler. */
    stat_grid fine = stat_grid_for(n, SAMPLES_PER_CELL), coarse = stat_grid_for(n, 8 * SAMPLES_PER_CELL);
    long *obs = calloc((size_t)(fine.nz * fine.nphi), sizeof(long));
    stat_tally t = {0, 0, 0};
    for (int i = shard - 1; i < NCASES; i += nshards) {
        const hcase *c = &CASES[i];
        stat_grid g = c->only == 1 ? coarse : fine;
        mtl_hair_params p = case_params(c);
        mtl_hair_state s;
        mtl_hair_setup(&s, &p, (float)c->h);
        mtl_vec3 wo = ht_dir(c->theta_o, 0.4);
        long missing;
        double est[3], est2[3];
        long mismatch = fill(&g, &s, wo, n, 100u + (uint64_t)i, obs, &missing, est, est2);
        density_ctx d = {&s, wo, 0};
        const long *const obsl[1] = {obs};
        stat_expected e;
        stat_expected_compute(&g, density, &d, NULL, 0, n, obsl, 1, &e);
        stat_chi2_result r;
        stat_chi2_run(&g, obs, missing, n, &e, alpha, &r);
        stat_report(&t, r.pass && d.bad == 0,
                    "chi2 r=%.2f h=%+.3f tilt=%g theta_o=%+.2f %s%s: chi2=%.1f dof=%d p=%.3g "
                    "(alpha %.2g) int=%.5f missing=%ld evals=%ld %s %s", c->rough, c->h, c->tilt,
                    c->theta_o, c->residual ? "kajiya" : "zinke",
                    c->only == 1 ? " residual-only" : (c->only == 2 ? " trt+glint-only" : ""), r.chi2, r.dof, r.pvalue, alpha,
                    r.integral, missing, e.evals, r.why, r.pass ? "" : r.worst);
        stat_report(&t, mismatch == 0, "sample == eval r=%.2f h=%+.3f: %ld of %ld samples differ",
                    c->rough, c->h, mismatch, n);
        stat_expected_free(&e);
        check_estimators(&t, c, &s, wo, n, est, est2);
    }
    free(obs);
    return stat_finish(&t, "test_hair_chi2", t0);
}
