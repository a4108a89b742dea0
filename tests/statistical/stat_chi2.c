/*
 * tests/statistical/stat_chi2.c - Pearson chi-square goodness of fit of a
 * sampled histogram against a density integrated over equal-area cells
 * (REFERENCES.md sec. 1.1: pbrt-v4 bsdfs_test Chi2Test, Mitsuba chi2.py):
 * pooling to >= 5 expected, p-value from the regularised incomplete gamma,
 * Sidak correction.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

/* Smallest expected count of a category after pooling (Cochran's rule, the
 * CHI2_MINFREQ of pbrt and Mitsuba). */
#define POOL_MIN 5.0
/* A cell whose expected count is below this holds "no" probability: a sample
 * there is a sample where the pdf is zero (pbrt, Mitsuba: expected 0). */
#define ZERO_EXPECTED 1e-6
/* The density may integrate above 1 by this much (cubature error). */
#define INTEGRAL_SLACK 1e-3
/* Slack of the missing-mass test beyond the cubature's error estimate. */
#define MASS_SLACK 1e-5
/* Iterations and convergence of the incomplete gamma series/fraction. */
#define GAMMA_ITER 100000
#define GAMMA_EPS 1e-15
#define GAMMA_TINY 1e-300

/* Cubature tolerances of the expected counts: relative 1e-4 (even a cell
 * holding all 5e5 samples is then right to 7 % of its standard deviation,
 * which adds 0.005 to chi2; tighter is below the float noise of a sharp lobe's
 * pdf) plus 1 % of one sample per cell. */
#define EXPECT_TOL_REL 1e-4
#define EXPECT_TOL_COUNT 0.01
/* Binary levels of refinement: seeded cells, cells the data question, and
 * the maximum (2^-15 of a cell per axis). */
#define EXPECT_SEED_DEPTH 4
#define EXPECT_DATA_DEPTH 10
#define EXPECT_MAX_DEPTH 30
/* A cell is integrated again deeper when its count is this many standard
 * deviations away from the first estimate; at most this many cells. */
#define EXPECT_RECHECK_SIGMA2 16.0
#define EXPECT_RECHECK_MAX 256
/* Integrand evaluations one expected-count computation, and one cell of it,
 * may spend. */
#define EXPECT_BUDGET 100000000L
#define EXPECT_CELL_BUDGET 400000L

/* ---- incomplete gamma (series and Lentz continued fraction; Abramowitz &
 * Stegun 6.5.29 and 6.5.31) ---- */

/* P(a, x) by the series x^a e^-x / Gamma(a+1) sum x^n / ((a+1)...(a+n)). */
static double gamma_p_series(double a, double x)
{
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < GAMMA_ITER; n++) {
        term *= x / (a + n);
        sum += term;
        if (fabs(term) < fabs(sum) * GAMMA_EPS) break;
    }
    return sum * exp(-x + a * log(x) - lgamma(a));
}

/* Q(a, x) by the continued fraction 1/(x+1-a- 1(1-a)/(x+3-a- 2(2-a)/...)),
 * evaluated with the modified Lentz method. */
static double gamma_q_fraction(double a, double x)
{
    double b = x + 1.0 - a, c = 1.0 / GAMMA_TINY, d = 1.0 / b, h = d;
    for (int i = 1; i < GAMMA_ITER; i++) {
        double an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if (fabs(d) < GAMMA_TINY) d = GAMMA_TINY;
        c = b + an / c;
        if (fabs(c) < GAMMA_TINY) c = GAMMA_TINY;
        d = 1.0 / d;
        double del = d * c;
        h *= del;
        if (fabs(del - 1.0) < GAMMA_EPS) break;
    }
    return exp(-x + a * log(x) - lgamma(a)) * h;
}

/* Series below x = a + 1, continued fraction above (both converge fast
 * there); Q = 1 for x <= 0 and 0 for x = Inf. */
double stat_gamma_q(double a, double x)
{
    if (!(a > 0) || !(x > 0)) return 1.0;
    if (!isfinite(x)) return 0.0;
    if (x < a + 1.0) return 1.0 - gamma_p_series(a, x);
    return gamma_q_fraction(a, x);
}

/* P(X >= chi2) for X chi-square with dof degrees: Q(dof / 2, chi2 / 2). */
double stat_chi2_pvalue(double chi2, int dof)
{
    if (dof < 1) return 1.0;
    return stat_gamma_q(0.5 * dof, 0.5 * chi2);
}

/* log1p/expm1 keep 1 - (1 - alpha)^(1/n) accurate for large n. */
double stat_sidak(double alpha, long ntests)
{
    if (ntests < 1) ntests = 1;
    return -expm1(log1p(-alpha) / (double)ntests);
}

/* ---- expected counts ---- */

/* The cubature for expected counts of n samples. */
static stat_quad expected_quad(stat_integrand density, void *ctx, const mtl_vec3 *seeds,
                               int nseeds, long n)
{
    stat_quad q;
    memset(&q, 0, sizeof q);
    q.f = density;
    q.ctx = ctx;
    q.nch = 1;
    q.tol_rel = EXPECT_TOL_REL;
    q.tol_abs = EXPECT_TOL_COUNT / (double)n;
    q.seeds = seeds;
    q.nseeds = nseeds;
    q.seed_depth = EXPECT_SEED_DEPTH;
    q.max_depth = EXPECT_MAX_DEPTH;
    q.budget = EXPECT_BUDGET;
    q.cell_budget = EXPECT_CELL_BUDGET;
    return q;
}

/* How strongly the histograms question cell c's estimate (0: not at all). */
static double doubt(const long *const *obs, int nobs, int c, double e)
{
    double worst = 0;
    for (int h = 0; h < nobs; h++) {
        double o = (double)obs[h][c];
        double z2 = (o - e) * (o - e) / fmax(e, 1.0);
        if (o > 0 && e < ZERO_EXPECTED) z2 = fmax(z2, 1e30);
        if (z2 > worst) worst = z2;
    }
    return worst > EXPECT_RECHECK_SIGMA2 ? worst : 0;
}

typedef struct doubted {
    double doubt;
    int cell;
} doubted;

static int by_doubt_desc(const void *a, const void *b)
{
    double x = ((const doubted *)a)->doubt, y = ((const doubted *)b)->doubt;
    return (x < y) - (x > y);
}

/* Integrate the most doubted cells again, deeper. */
static void recheck(stat_quad *q, const stat_grid *g, const long *const *obs, int nobs,
                    long n, stat_expected *out)
{
    int cells = g->nz * g->nphi, k = 0;
    doubted *d = malloc(sizeof *d * (size_t)cells);
    if (!d) return;
    for (int c = 0; c < cells; c++) {
        double z2 = doubt(obs, nobs, c, out->count[c]);
        if (z2 > 0) d[k++] = (doubted){z2, c};
    }
    qsort(d, (size_t)k, sizeof *d, by_doubt_desc);
    for (int i = 0; i < k && i < EXPECT_RECHECK_MAX; i++) {
        int c = d[i].cell;
        double v, err;
        stat_quad_cell(q, g, c, EXPECT_DATA_DEPTH, &v, &err);
        out->integral += v - out->count[c] / (double)n;
        out->count[c] = v * (double)n;
    }
    free(d);
}

/* Cubature of every cell, then a deeper one where the histograms doubt it. */
void stat_expected_compute(const stat_grid *g, stat_integrand density, void *ctx,
                           const mtl_vec3 *seeds, int nseeds, long n, const long *const *obs,
                           int nobs, stat_expected *out)
{
    int cells = g->nz * g->nphi;
    stat_quad q = expected_quad(density, ctx, seeds, nseeds, n);
    memset(out, 0, sizeof *out);
    out->count = calloc((size_t)cells, sizeof(double));
    if (!out->count) return;
    for (int c = 0; c < cells; c++) {
        double v, err;
        stat_quad_cell(&q, g, c, 0, &v, &err);
        out->count[c] = v * (double)n;
        out->integral += v;
        out->quad_err += err;
    }
    if (nobs > 0) recheck(&q, g, obs, nobs, n, out);
    out->evals = q.evals;
    out->budget_hit = q.budget_hit;
    stat_quad_release(&q);
}

/* Free the counts; e may be reused. */
void stat_expected_free(stat_expected *e)
{
    free(e->count);
    e->count = NULL;
}

/* ---- Pearson chi-square with pooling ---- */

typedef struct category {
    double e;
    long o;
} category;

static int by_expected(const void *a, const void *b)
{
    double x = ((const category *)a)->e, y = ((const category *)b)->e;
    return (x > y) - (x < y);
}

/* Pool categories (sorted by expected count) with e < POOL_MIN until each
 * pool reaches POOL_MIN; a last pool still short joins the largest category.
 * Returns the number of categories left in cat[0..]. */
static int pool(category *cat, int k)
{
    qsort(cat, (size_t)k, sizeof *cat, by_expected);
    int m = 0;
    category acc = {0, 0};
    for (int i = 0; i < k; i++) {
        if (cat[i].e >= POOL_MIN && acc.e == 0 && acc.o == 0) {
            cat[m++] = cat[i];
            continue;
        }
        acc.e += cat[i].e;
        acc.o += cat[i].o;
        if (acc.e >= POOL_MIN) {
            cat[m++] = acc;
            acc = (category){0, 0};
        }
    }
    if (acc.e > 0 || acc.o > 0) {
        if (m > 0) {
            cat[m - 1].e += acc.e;
            cat[m - 1].o += acc.o;
        } else {
            cat[m++] = acc;
        }
    }
    return m;
}

/* Samples that fell into cells where the density is ~0. */
static long zero_cell_samples(const stat_grid *g, const long *obs, const stat_expected *e)
{
    long bad = 0;
    for (int c = 0; c < g->nz * g->nphi; c++)
        if (obs[c] > 0 && e->count[c] < ZERO_EXPECTED) bad += obs[c];
    return bad;
}

/* Pearson statistic over the pooled categories; returns dof. */
static int pearson(const stat_grid *g, const long *obs, long missing, long n,
                   const stat_expected *e, double *chi2)
{
    int cells = g->nz * g->nphi, k = 0;
    category *cat = malloc(sizeof *cat * (size_t)(cells + 1));
    if (!cat) return -1;
    for (int c = 0; c < cells; c++)
        if (e->count[c] > 0 || obs[c] > 0) cat[k++] = (category){e->count[c], obs[c]};
    cat[k++] = (category){(double)n * fmax(0.0, 1.0 - e->integral), missing};
    int m = pool(cat, k);
    *chi2 = 0;
    for (int i = 0; i < m; i++) {
        double d = (double)cat[i].o - cat[i].e;
        *chi2 += cat[i].e > 0 ? d * d / cat[i].e : (cat[i].o > 0 ? HUGE_VAL : 0);
    }
    free(cat);
    return m - 1;
}

/* Two-sided p-value of the missing fraction against the missing mass: normal
 * approximation of the binomial, the deviation first reduced by the cubature
 * error. */
static double mass_pvalue(long missing, long n, const stat_expected *e)
{
    double p = fmin(1.0, fmax(0.0, 1.0 - e->integral));
    double dev = fabs((double)missing / (double)n - p) - 10.0 * e->quad_err - MASS_SLACK;
    if (dev <= 0) return 1.0;
    double var = fmax(p * (1.0 - p), 1.0 / (double)n) / (double)n;
    return erfc(dev / sqrt(2.0 * var));
}

/* The three cells with the largest (O - E)^2 / max(E, 1), for diagnosis. */
static void worst_cells(const stat_grid *g, const long *obs, const stat_expected *e, char *buf,
                        size_t size)
{
    int best[3] = {-1, -1, -1};
    double score[3] = {0, 0, 0};
    for (int c = 0; c < g->nz * g->nphi; c++) {
        double d = (double)obs[c] - e->count[c], z2 = d * d / fmax(e->count[c], 1.0);
        for (int k = 0; k < 3; k++) {
            if (z2 <= score[k]) continue;
            for (int m = 2; m > k; m--) {
                score[m] = score[m - 1];
                best[m] = best[m - 1];
            }
            score[k] = z2;
            best[k] = c;
            break;
        }
    }
    size_t used = 0;
    buf[0] = '\0';
    for (int k = 0; k < 3 && best[k] >= 0 && used < size; k++) {
        int i = best[k] / g->nphi, j = best[k] % g->nphi;
        double z = -1.0 + (i + 0.5) * 2.0 / g->nz, phi = (j + 0.5) * 360.0 / g->nphi;
        used += (size_t)snprintf(buf + used, size - used, "%s[z=%.3f phi=%.1f O=%ld E=%.1f]",
                                 k ? " " : "", z, phi, obs[best[k]], e->count[best[k]]);
    }
}

/* Pearson statistic, mass test and sanity checks -> one verdict in *r. */
void stat_chi2_run(const stat_grid *g, const long *obs, long missing, long n,
                   const stat_expected *e, double alpha, stat_chi2_result *r)
{
    memset(r, 0, sizeof *r);
    r->alpha = alpha;
    r->integral = e->integral;
    r->missing_observed = n > 0 ? (double)missing / (double)n : 0;
    r->dof = pearson(g, obs, missing, n, e, &r->chi2);
    r->pvalue = stat_chi2_pvalue(r->chi2, r->dof);
    r->mass_pvalue = n > 0 ? mass_pvalue(missing, n, e) : 1.0;
    long zero = zero_cell_samples(g, obs, e);
    r->pass = r->pvalue >= alpha && r->mass_pvalue >= alpha;
    if (r->pvalue < alpha)
        snprintf(r->why, sizeof r->why, "p-value %.3g below %.3g", r->pvalue, alpha);
    else if (r->mass_pvalue < alpha)
        snprintf(r->why, sizeof r->why, "missing fraction %.6f vs missing mass %.6f (p %.3g)",
                 r->missing_observed, 1.0 - e->integral, r->mass_pvalue);
    if (e->integral > 1.0 + INTEGRAL_SLACK + 10.0 * e->quad_err) {
        r->pass = 0;
        snprintf(r->why, sizeof r->why, "pdf integrates to %.6f > 1", e->integral);
    }
    if (zero > 0) {
        r->pass = 0;
        snprintf(r->why, sizeof r->why, "%ld samples where the pdf is 0", zero);
    }
    if (r->dof < 0) {
        r->pass = 0;
        snprintf(r->why, sizeof r->why, "out of memory");
    }
    if (!r->pass) worst_cells(g, obs, e, r->worst, sizeof r->worst);
}
