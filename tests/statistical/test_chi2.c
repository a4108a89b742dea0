/*
 * tests/statistical/test_chi2.c - chi-square goodness of fit of
 * mtl_bsdf_sample against the pdf (REFERENCES.md sec. 1.1), per lobe and per
 * stdlib material, MIS on and off:
 *
 *   forward: for a fixed wo, the directions sample() returns must be
 *            distributed as mtl_bsdf_pdf(wo, .);
 *   reverse: for a fixed direction a, the directions an importance-mode BSDF
 *            samples from a must be distributed as the radiance-mode
 *            pdf_reverse(., a) of mtl_bsdf_eval (the pdf of producing the
 *            first argument from a): the reverse pdf is a real density of the
 *            adjoint sampler.
 *
 * Failed and delta samples are the "missing" category: their fraction must
 * match the pdf's missing mass. Delta-only cases are skipped here (their own
 * check is in test_consistency). Usage: test_chi2 [K/N] runs shard K of N;
 * the Sidak correction counts the tests of every shard.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

/* Samples per histogram at MTL_STAT_SCALE 1, and the floor when scaled. */
#define SAMPLES_BASE 250000
#define SAMPLES_MIN 20000
/* Expected samples per cell the grid aims at. */
#define SAMPLES_PER_CELL 100.0
/* Family-wise significance of the whole run. */
#define ALPHA_RUN 0.01
/* A sampled direction must have unit length to this tolerance. */
#define UNIT_TOL 1e-3
/* Histograms per unit and direction: radiance/importance x MIS on/off. */
#define TESTS_PER_UNIT 4

typedef struct density_ctx {
    const mtl_bsdf *b;
    mtl_vec3 fixed;   /* wo (forward) or a (reverse) */
    int reverse;
    long bad;         /* non-finite or negative values seen */
} density_ctx;

/* Forward: pdf(fixed -> w). Reverse: pdf_reverse of the pair (w, fixed). */
static void density(void *ctx, mtl_vec3 w, double out[STAT_MAX_CH])
{
    density_ctx *d = ctx;
    double p;
    if (d->reverse) {
        mtl_bsdf_eval_result e;
        mtl_bsdf_eval(d->b, w, d->fixed, &e);
        p = e.pdf_reverse;
    } else {
        p = mtl_bsdf_pdf(d->b, d->fixed, w);
    }
    if (!isfinite(p) || p < 0) {
        d->bad++;
        p = 0;
    }
    out[0] = p;
}

typedef struct histogram {
    long *obs;
    long missing, delta, bad_dir;
} histogram;

/* n samples from b at w into h (failed and delta samples are "missing"). */
static void fill(const stat_grid *g, const mtl_bsdf *b, mtl_vec3 w, long n, uint64_t seed,
                 histogram *h)
{
    stat_rng r;
    stat_rng_seed(&r, seed, 0x5eed);
    memset(h->obs, 0, sizeof(long) * (size_t)(g->nz * g->nphi));
    h->missing = h->delta = h->bad_dir = 0;
    for (long i = 0; i < n; i++) {
        float u[3];
        mtl_bsdf_sample_result s;
        stat_rng_u3(&r, u);
        if (!mtl_bsdf_sample(b, w, u, &s)) {
            h->missing++;
            continue;
        }
        if (s.flags & MTL_BSDF_SPECULAR) {
            h->missing++;
            h->delta++;
            continue;
        }
        double len = sqrt((double)s.wi.x * s.wi.x + (double)s.wi.y * s.wi.y +
                          (double)s.wi.z * s.wi.z);
        int c = stat_grid_cell(g, s.wi);
        if (c < 0 || fabs(len - 1) > UNIT_TOL) h->bad_dir++;
        if (c < 0) h->missing++;
        else h->obs[c]++;
    }
}

/* The verdict line of one histogram. */
static void report(stat_tally *t, const char *kind, const stat_unit *u, const char *mis,
                   const histogram *h, long n, const stat_expected *e, const density_ctx *d,
                   const stat_grid *g, double alpha)
{
    stat_chi2_result r;
    stat_chi2_run(g, h->obs, h->missing, n, e, alpha, &r);
    int pass = r.pass && h->bad_dir == 0 && d->bad == 0;
    if (h->bad_dir) snprintf(r.why, sizeof r.why, "%ld non-unit or non-finite directions",
                             h->bad_dir);
    if (d->bad) snprintf(r.why, sizeof r.why, "%ld NaN/Inf/negative pdf values", d->bad);
    stat_report(t, pass, "chi2 %s %s mu=%+.4g %s: chi2=%.1f dof=%d p=%.3g (alpha %.2g) "
                "int=%.5f missing=%.5f (delta %.5f) mass-p=%.3g evals=%ld%s%s%s%s%s", kind,
                u->c->name, u->mu, mis, r.chi2, r.dof, r.pvalue, alpha, r.integral,
                r.missing_observed, (double)h->delta / (double)n, r.mass_pvalue, e->evals,
                e->budget_hit ? " [cubature budget hit]" : "", pass ? "" : ": ", r.why,
                pass ? "" : "; worst cells ", pass ? "" : r.worst);
}

/* Delta-only results: nothing to histogram; the pdf must then be ~0 too. */
static int delta_only(stat_tally *t, const char *kind, const stat_unit *u,
                      const histogram h[2], long n, const stat_expected *e)
{
    if (h[0].missing < n || h[1].missing < n) return 0;
    int pass = e->integral < 1e-6;
    stat_report(t, pass, "chi2 %s %s mu=%+.4g: n/a, no non-delta sample (delta %.4f of %ld); "
                "pdf integral %.3g%s", kind, u->c->name, u->mu, (double)h[0].delta / (double)n,
                n, e->integral, pass ? "" : " but the pdf claims mass");
    return 1;
}

/* One direction of one unit: histograms with MIS on and off, one expected
 * count for both (the sampling density is the mixture pdf either way). */
static void run_direction(stat_tally *t, const stat_unit *u, int reverse, const stat_grid *g,
                          long n, double alpha, uint64_t seed, histogram h[2])
{
    mtl_bsdf samp[2], pdfb;
    mtl_transport mode = reverse ? MTL_TRANSPORT_IMPORTANCE : MTL_TRANSPORT_RADIANCE;
    stat_bsdf_setup(&samp[0], u->c, 0, mode);
    stat_bsdf_setup(&samp[1], u->c, 1, mode);
    stat_bsdf_setup(&pdfb, u->c, 0, MTL_TRANSPORT_RADIANCE);
    fill(g, &samp[0], u->wo, n, seed, &h[0]);
    fill(g, &samp[1], u->wo, n, seed + 1, &h[1]);
    mtl_vec3 seeds[8];
    int nseeds = stat_case_seeds(u->c, u->wo, seeds);
    density_ctx d = {&pdfb, u->wo, reverse, 0};
    const long *const obs[2] = {h[0].obs, h[1].obs};
    stat_expected e;
    stat_expected_compute(g, density, &d, seeds, nseeds, n, obs, 2, &e);
    const char *kind = reverse ? "rev" : "fwd";
    if (!delta_only(t, kind, u, h, n, &e)) {
        report(t, kind, u, "mis", &h[0], n, &e, &d, g, alpha);
        report(t, kind, u, "no-mis", &h[1], n, &e, &d, g, alpha);
    }
    stat_expected_free(&e);
}

int main(int argc, char **argv)
{
    double t0 = stat_seconds();
    int shard, nshards;
    if (stat_shard_parse(argc, argv, &shard, &nshards) != 0) return 2;
    stat_case *cases;
    stat_unit *units;
    int ncases = stat_cases_build(&cases);
    int nunits = ncases < 0 ? -1 : stat_units_build(cases, ncases, &units);
    if (nunits < 0) return 1;
    long ntests = 0;
    for (int i = 0; i < nunits; i++)
        if (!(units[i].c->flags & CASE_DELTA)) ntests += TESTS_PER_UNIT;
    double alpha = stat_sidak(ALPHA_RUN, ntests);
    long n = stat_count(SAMPLES_BASE, SAMPLES_MIN);
    stat_grid g = stat_grid_for(n, SAMPLES_PER_CELL);
    printf("chi2 shard %d/%d: %ld tests in the run, alpha %.3g per test, %ld samples, grid "
           "%dx%d\n", shard, nshards, ntests, alpha, n, g.nz, g.nphi);
    histogram h[2];
    for (int k = 0; k < 2; k++) h[k].obs = calloc((size_t)(g.nz * g.nphi), sizeof(long));
    stat_tally t = {0, 0, 0};
    for (int i = shard - 1; i < nunits; i += nshards) {
        if ((units[i].c->flags & CASE_DELTA) || !stat_selected(units[i].c->name)) continue;
        run_direction(&t, &units[i], 0, &g, n, alpha, 1000u + 16u * (uint64_t)i, h);
        run_direction(&t, &units[i], 1, &g, n, alpha, 1000u + 16u * (uint64_t)i + 8u, h);
    }
    for (int k = 0; k < 2; k++) free(h[k].obs);
    free(units);
    free(cases);
    return stat_finish(&t, "stat-chi2", t0);
}
