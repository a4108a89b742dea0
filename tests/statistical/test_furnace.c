/*
 * tests/statistical/test_furnace.c - white furnace: the directional albedo
 * A(wo) = integral of f(wo, wi) |cos wi| dwi by two estimators that share no
 * code (REFERENCES.md sec. 1.2, pbrt TestEnergyConservation, Mitsuba
 * test05_sample_consistency):
 *
 *   IS: the BSDF's own importance sampling, mean of f |cos| / pdf, with MIS
 *       and without; delta samples are kept apart;
 *   Q:  the suite's adaptive cubature of eval over the sphere (no delta part).
 *
 * Checks per view direction: IS (non-delta part) agrees with Q within the
 * Sidak-corrected normal quantile of the standard error (plus a rare-event
 * allowance, see tail); every white lobe keeps A <= 1 within 3 standard
 * errors; white Lambert,
 * EON, back diffuse and smooth glass (R + T) give 1 +- 0.2 % (the IS estimate
 * within 0.2 % plus 3 standard errors); a smooth
 * specular gives its artistic Fresnel F(mu_o), smooth glass reflects the
 * dielectric Fresnel F(mu_o, eta) and transmits 1 - F.
 *
 * Stdlib materials as a whole are checked for IS against cubature only: a
 * stack of lobes in parameter space (a coat over a specular over a diffuse)
 * reflects more than 1 at grazing until the energy compensation of the course
 * notes (sec. 3.3) takes from the lower lobes what the upper ones reflect; that
 * is a later runtime feature with its own furnace targets. Their albedo is
 * printed, so the excess stays visible.
 *
 * Energy is carried in importance mode: in radiance mode glass transmission
 * carries 1 / eta'^2 (eta' = n_wi / n_wo), so radiance-mode values of the
 * glass lobe's transmission are multiplied back by eta'^2 here; glass cases
 * run in both modes, which must then agree.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

#define SAMPLES_BASE 100000
#define SAMPLES_MIN 4000
/* Family-wise significance of the estimator comparisons of the run. */
#define ALPHA_RUN 0.01
/* The bound A <= 1 is checked at 3 standard errors (as asked), with this
 * absolute slack for float rounding of the weights. */
#define BOUND_SIGMAS 3.0
#define BOUND_SLACK 1e-5
/* "Must be 1": 0.2 % (plus 3 standard errors for the IS estimate). */
#define ONE_TOL 0.002
/* Analytic Fresnel checks: standard errors plus an absolute slack. */
#define FRESNEL_SLACK 1e-4
/* Cubature tolerance of A: relative (the float noise of sharp lobes) and
 * absolute per cell. */
#define QUAD_TOL_REL 1e-4
#define QUAD_TOL_ABS 1e-8
#define QUAD_SEED_DEPTH 6
#define QUAD_MAX_DEPTH 30
#define QUAD_CELL_BUDGET 200000L
#define QUAD_BUDGET 40000000L

/* Mean, standard error and largest weight per channel of one population. */
typedef struct estimate {
    double sum[3], sum2[3], max[3];
    long n;
} estimate;

static void add(estimate *e, const double w[3])
{
    for (int c = 0; c < 3; c++) {
        e->sum[c] += w[c];
        e->sum2[c] += w[c] * w[c];
        e->max[c] = fmax(e->max[c], w[c]);
    }
    e->n++;
}

/* Room for rare events: a class of samples with probability p is missed by
 * n samples with probability exp(-n p), so at the run's per-test
 * significance alpha every class that can have gone unseen has
 * p <= -ln(alpha) / n and moves the mean by at most that times the largest
 * weight (the sample standard error misses both rare big weights of a
 * seldom chosen lobe and rare failed samples). `rare` is -ln(alpha). */
static double tail(const estimate *e, int c, double rare)
{
    return e->n ? rare * e->max[c] / (double)e->n : 0;
}

static double mean(const estimate *e, int c)
{
    return e->n ? e->sum[c] / (double)e->n : 0;
}

static double stderr_of(const estimate *e, int c)
{
    if (e->n < 2) return 0;
    double m = mean(e, c), var = e->sum2[c] / (double)e->n - m * m;
    return sqrt(fmax(var, 0) / (double)(e->n - 1));
}

/* The populations of one IS run; each sample adds to all of them (zero where
 * it does not belong), so every mean is over all samples. */
typedef struct is_result {
    estimate total, nondelta, delta, delta_r, delta_t;
    long bad; /* non-finite or negative weights */
} is_result;

/* ---- the glass transmission factor ---- */

/* eta'^2 = (n_wi / n_wo)^2 for a glass transmission from wo, or 1 (also for
 * index-matched glass, |ior - 1| < 1e-3, which lobe.h passes straight through
 * as if ior were 1). */
static double glass_factor(const stat_unit *u, mtl_transport mode)
{
    double ior = stat_case_glass_ior(u->c);
    if (mode != MTL_TRANSPORT_RADIANCE || ior <= 0 || fabs(ior - 1) < 1e-3) return 1;
    double e = u->wo.z >= 0 ? ior : 1.0 / ior;
    return e * e;
}

/* The sample's value in importance-mode terms. */
static mtl_rgb energy_value(const stat_unit *u, mtl_transport mode, const mtl_bsdf *b, int no_mis,
                            const mtl_bsdf_sample_result *s)
{
    double k = glass_factor(u, mode);
    mtl_rgb v = s->value;
    if (k == 1 || (double)s->wi.z * u->wo.z >= 0) return v;
    if ((s->flags & MTL_BSDF_SPECULAR) || no_mis) {
        if (s->lobe != MTL_LOBE_GLASS) return v;
        return (mtl_rgb){(float)(v.r * k), (float)(v.g * k), (float)(v.b * k)};
    }
    stat_eval e;
    stat_eval_lobes(b, u->wo, s->wi, &e);
    mtl_rgb g = e.lobe_value[MTL_LOBE_GLASS];
    return (mtl_rgb){(float)(v.r + (k - 1) * g.r), (float)(v.g + (k - 1) * g.g),
                     (float)(v.b + (k - 1) * g.b)};
}

/* ---- IS estimator ---- */

static void is_sample(is_result *r, const stat_unit *u, mtl_transport mode, const mtl_bsdf *b,
                      int no_mis, const float uu[3])
{
    static const double zero[3] = {0, 0, 0};
    mtl_bsdf_sample_result s;
    double w[3] = {0, 0, 0};
    int ok = mtl_bsdf_sample(b, u->wo, uu, &s) && s.pdf > 0;
    if (ok) {
        mtl_rgb v = energy_value(u, mode, b, no_mis, &s);
        double cw = fabs((double)s.wi.z) / s.pdf;
        w[0] = v.r * cw;
        w[1] = v.g * cw;
        w[2] = v.b * cw;
        for (int c = 0; c < 3; c++)
            if (!isfinite(w[c]) || w[c] < 0) {
                r->bad++;
                w[c] = 0;
            }
    }
    int delta = ok && (s.flags & MTL_BSDF_SPECULAR);
    add(&r->total, w);
    add(&r->nondelta, delta ? zero : w);
    add(&r->delta, delta ? w : zero);
    add(&r->delta_r, delta && (s.flags & MTL_BSDF_REFLECTION) ? w : zero);
    add(&r->delta_t, delta && (s.flags & MTL_BSDF_TRANSMISSION) ? w : zero);
}

static void is_run(is_result *r, const stat_unit *u, mtl_transport mode, int no_mis, long n,
                   uint64_t seed)
{
    mtl_bsdf b;
    stat_bsdf_setup(&b, u->c, no_mis, mode);
    stat_rng rng;
    stat_rng_seed(&rng, seed, 0xf0);
    memset(r, 0, sizeof *r);
    for (long i = 0; i < n; i++) {
        float uu[3];
        stat_rng_u3(&rng, uu);
        is_sample(r, u, mode, &b, no_mis, uu);
    }
}

/* ---- cubature estimator ---- */

typedef struct quad_ctx {
    const mtl_bsdf *b;
    const stat_unit *u;
    double glass_k; /* eta'^2 for glass transmission, or 1 */
    long bad;
} quad_ctx;

/* f(wo, w) |cos w| in importance-mode terms, per channel. */
static void albedo_integrand(void *ctx, mtl_vec3 w, double out[STAT_MAX_CH])
{
    quad_ctx *q = ctx;
    stat_eval e;
    stat_eval_lobes(q->b, q->u->wo, w, &e);
    double v[3] = {e.r.value.r, e.r.value.g, e.r.value.b};
    if (q->glass_k != 1 && (double)w.z * q->u->wo.z < 0) {
        mtl_rgb g = e.lobe_value[MTL_LOBE_GLASS];
        v[0] += (q->glass_k - 1) * g.r;
        v[1] += (q->glass_k - 1) * g.g;
        v[2] += (q->glass_k - 1) * g.b;
    }
    for (int c = 0; c < 3; c++) {
        if (!isfinite(v[c]) || v[c] < 0) {
            q->bad++;
            v[c] = 0;
        }
        out[c] = v[c] * fabs((double)w.z);
    }
}

typedef struct quad_result {
    double a[3], err;
    long evals, bad;
    int budget_hit;
} quad_result;

static void quad_run(quad_result *r, const stat_unit *u, mtl_transport mode, const stat_grid *g)
{
    mtl_bsdf b;
    stat_bsdf_setup(&b, u->c, 0, mode);
    quad_ctx ctx = {&b, u, glass_factor(u, mode), 0};
    mtl_vec3 seeds[8];
    stat_quad q;
    memset(&q, 0, sizeof q);
    q.f = albedo_integrand;
    q.ctx = &ctx;
    q.nch = 3;
    q.tol_rel = QUAD_TOL_REL;
    q.tol_abs = QUAD_TOL_ABS;
    q.seeds = seeds;
    q.nseeds = stat_case_seeds(u->c, u->wo, seeds);
    q.seed_depth = QUAD_SEED_DEPTH;
    q.max_depth = QUAD_MAX_DEPTH;
    q.cell_budget = QUAD_CELL_BUDGET;
    q.budget = QUAD_BUDGET;
    stat_quad_sphere(&q, g, r->a, &r->err);
    stat_quad_release(&q);
    r->evals = q.evals;
    r->bad = ctx.bad;
    r->budget_hit = q.budget_hit;
}

/* ---- analytic references ---- */

/* face + (edge - face)(1 - mu)^shape of the case's specular family, clamped
 * to [0, 1] (REFERENCES.md sec. 3.3). */
static double artistic_fresnel(const stat_case *c, int ch, double mu)
{
    const mtl_params *p = &c->block.params;
    const mtl_rgb *face = &p->specularFaceColor, *edge = &p->specularEdgeColor;
    double shape = p->specularFresnelShape;
    if (c->lobe == MTL_LOBE_ROUGH_SPECULAR) {
        face = &p->roughSpecularFaceColor;
        edge = &p->roughSpecularEdgeColor;
        shape = p->roughSpecularFresnelShape;
    } else if (c->lobe == MTL_LOBE_CLEARCOAT) {
        face = &p->clearcoatFaceColor;
        edge = &p->clearcoatEdgeColor;
        shape = p->clearcoatFresnelShape;
    }
    double f0 = ch == 0 ? face->r : (ch == 1 ? face->g : face->b);
    double f90 = ch == 0 ? edge->r : (ch == 1 ? edge->g : edge->b);
    double f = f0 + (f90 - f0) * pow(1 - fabs(mu), shape);
    return f < 0 ? 0 : (f > 1 ? 1 : f);
}

/* ---- verdicts ---- */

typedef struct verdict {
    int pass;
    char why[200];
} verdict;

static void fail_because(verdict *v, const char *what, int ch, double a, double b)
{
    if (v->pass)
        snprintf(v->why, sizeof v->why, "%s (channel %d: %.6f vs %.6f)", what, ch, a, b);
    v->pass = 0;
}

/* IS (non-delta) against Q, the bounds and the analytic values; z is the
 * run's normal quantile and rare = -ln(alpha) (see tail). */
static void judge(verdict *v, const stat_unit *u, const is_result *is, const quad_result *q,
                  double z, double rare)
{
    for (int c = 0; c < 3; c++) {
        double ind = mean(&is->nondelta, c), se = stderr_of(&is->nondelta, c);
        double tol = z * se + tail(&is->nondelta, c, rare) + 3 * q->err + 1e-4 * fabs(q->a[c]) +
                     1e-6;
        if (fabs(ind - q->a[c]) > tol) fail_because(v, "IS and cubature disagree", c, ind, q->a[c]);
        double tot = mean(&is->total, c), se_t = stderr_of(&is->total, c);
        double combined = q->a[c] + mean(&is->delta, c);
        int bounded = !(u->c->flags & CASE_MATERIAL);
        if (bounded && tot > 1 + BOUND_SIGMAS * se_t + BOUND_SLACK)
            fail_because(v, "IS albedo > 1", c, tot, 1);
        if (bounded &&
            combined > 1 + BOUND_SIGMAS * stderr_of(&is->delta, c) + 3 * q->err + BOUND_SLACK)
            fail_because(v, "cubature albedo > 1", c, combined, 1);
        if (u->c->flags & CASE_ONE) {
            if (fabs(tot - 1) > ONE_TOL + 3 * se_t) fail_because(v, "IS albedo != 1", c, tot, 1);
            if (fabs(combined - 1) > ONE_TOL) fail_because(v, "cubature albedo != 1", c, combined, 1);
        }
        if (u->c->flags & CASE_ART_F) {
            double f = artistic_fresnel(u->c, c, u->mu);
            if (fabs(tot - f) > 3 * se_t + tail(&is->total, c, rare) + FRESNEL_SLACK)
                fail_because(v, "albedo != F_art", c, tot, f);
        }
        if (u->c->flags & CASE_GLASS_F) {
            double f = stat_fresnel_dielectric(u->mu, stat_case_glass_ior(u->c));
            double r = mean(&is->delta_r, c), t = mean(&is->delta_t, c);
            if (fabs(r - f) > 3 * stderr_of(&is->delta_r, c) + tail(&is->total, c, rare) +
                                  FRESNEL_SLACK)
                fail_because(v, "reflected != F_dielectric", c, r, f);
            if (fabs(t - (1 - f)) > 3 * stderr_of(&is->delta_t, c) + tail(&is->total, c, rare) +
                                        FRESNEL_SLACK)
                fail_because(v, "transmitted != 1 - F", c, t, 1 - f);
        }
    }
    if (is->bad || q->bad) fail_because(v, "NaN/Inf/negative weights or values", 0, is->bad, q->bad);
}

/* "v" for a grey triple, else "(r,g,b)". */
static void triple(char *buf, size_t size, const double v[3])
{
    if (fabs(v[0] - v[1]) < 1e-6 && fabs(v[0] - v[2]) < 1e-6) snprintf(buf, size, "%.5f", v[0]);
    else snprintf(buf, size, "(%.5f,%.5f,%.5f)", v[0], v[1], v[2]);
}

/* Largest standard error over the channels. */
static double max_se(const estimate *e)
{
    return fmax(stderr_of(e, 0), fmax(stderr_of(e, 1), stderr_of(e, 2)));
}

/* The summary line of one view direction and mode. */
static void print_line(stat_tally *t, const stat_unit *u, mtl_transport mode,
                       const is_result is[2], const quad_result *q, const verdict v[2])
{
    double a[3], b[3], d[3], c[3];
    for (int k = 0; k < 3; k++) {
        a[k] = mean(&is[0].total, k);
        b[k] = mean(&is[1].total, k);
        d[k] = mean(&is[0].delta, k);
        c[k] = q->a[k] + d[k];
    }
    char sa[64], sb[64], sd[64], sc[64];
    triple(sa, sizeof sa, a);
    triple(sb, sizeof sb, b);
    triple(sd, sizeof sd, d);
    triple(sc, sizeof sc, c);
    stat_report(t, v[0].pass && v[1].pass,
                "furnace %s mu=%+.4g %s: IS(mis)=%s+-%.5f IS(no-mis)=%s+-%.5f delta=%s "
                "Q+delta=%s+-%.1e (Q evals %ld%s)%s%s%s%s", u->c->name, u->mu,
                mode == MTL_TRANSPORT_RADIANCE ? "radiance" : "importance", sa, max_se(&is[0].total),
                sb, max_se(&is[1].total), sd, sc, q->err, q->evals,
                q->budget_hit ? ", budget hit" : "", v[0].pass ? "" : ": mis: ", v[0].why,
                v[1].pass ? "" : ": no-mis: ", v[1].why);
}

/* Two-sided normal quantile: z with erfc(z / sqrt 2) = alpha (bisection). */
static double normal_quantile(double alpha)
{
    double lo = 0, hi = 40;
    for (int i = 0; i < 200; i++) {
        double mid = 0.5 * (lo + hi);
        if (erfc(mid / sqrt(2.0)) > alpha) lo = mid;
        else hi = mid;
    }
    return hi;
}

static void run_mode(stat_tally *t, const stat_unit *u, mtl_transport mode, long n,
                     const stat_grid *g, double alpha, uint64_t seed)
{
    is_result is[2];
    quad_result q;
    is_run(&is[0], u, mode, 0, n, seed);
    is_run(&is[1], u, mode, 1, n, seed + 1);
    quad_run(&q, u, mode, g);
    verdict v[2] = {{1, ""}, {1, ""}};
    double z = normal_quantile(alpha), rare = -log(alpha);
    judge(&v[0], u, &is[0], &q, z, rare);
    judge(&v[1], u, &is[1], &q, z, rare);
    print_line(t, u, mode, is, &q, v);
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
    long ncmp = 0;
    for (int i = 0; i < nunits; i++) ncmp += stat_case_glass_ior(units[i].c) > 0 ? 4 : 2;
    double alpha = stat_sidak(ALPHA_RUN, ncmp);
    long n = stat_count(SAMPLES_BASE, SAMPLES_MIN);
    stat_grid g = stat_scale() < 0.2 ? (stat_grid){16, 32} : (stat_grid){32, 64};
    printf("furnace shard %d/%d: %ld comparisons, alpha %.3g (z = %.2f), %ld samples, grid "
           "%dx%d\n", shard, nshards, ncmp, alpha, normal_quantile(alpha), n, g.nz, g.nphi);
    stat_tally t = {0, 0, 0};
    for (int i = shard - 1; i < nunits; i += nshards) {
        if (!stat_selected(units[i].c->name)) continue;
        run_mode(&t, &units[i], MTL_TRANSPORT_RADIANCE, n, &g, alpha, 500u + 4u * (uint64_t)i);
        if (stat_case_glass_ior(units[i].c) > 0)
            run_mode(&t, &units[i], MTL_TRANSPORT_IMPORTANCE, n, &g, alpha, 502u + 4u * (uint64_t)i);
    }
    free(units);
    free(cases);
    return stat_finish(&t, "stat-furnace", t0);
}
