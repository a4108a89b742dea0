/*
 * tests/statistical/test_reciprocity.c - Helmholtz reciprocity and the
 * adjoint BSDF (REFERENCES.md sec. 1.3, 10, 13), per lobe of every case
 * (eval's lobe_value), in radiance mode:
 *
 *   reflection, and transmission without refraction (back diffuse, ...):
 *       f(wo, wi) = f(wi, wo);
 *   glass refraction (generalised reciprocity, Veach 1997 ch. 5):
 *       f(wo, wi) / n_o^2 = f(wi, wo) / n_i^2,
 *       n_o, n_i the refractive indices on the sides of wo and wi (1 above the
 *       surface, glassIor below);
 *   transport modes: importance mode evaluates the adjoint BSDF (Veach 1997
 *       ch. 3; REFERENCES.md sec. 13),
 *       f_importance(wo, wi) = f_radiance(wi, wo),
 *       for every lobe, reciprocal or not. Where a lobe is reciprocal this is
 *       mtl/bsdf.h's "only refraction differs": for glass refraction it reads
 *       f_importance(wo, wi) = (n_i / n_o)^2 f_radiance(wo, wi), elsewhere
 *       f_importance = f_radiance.
 *
 * Pairs: half uniform over the sphere, half with wi sampled from wo (so sharp
 * lobes are probed where they are not zero). Tolerance 1e-4 relative, floor
 * 1e-6, widened to NOISE_FACTOR times the lobe's own float noise at the pair
 * (how much f(wo, wi) or f(wi, wo) changes when a component of wo or wi moves
 * by one ulp): f(wo, wi) and f(wi, wo) round differently, and at grazing
 * angles or for a sharp lobe that alone exceeds 1e-4.
 *
 * The fuzz lobe is not reciprocal by design (README.md): for it the symmetric
 * part S_R = f(wo, wi) / cos(theta_fibre(wi)) is compared instead
 * (REFERENCES.md sec. 9); the adjoint identity holds for it as for every lobe.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

#define PAIRS_BASE 20000
#define PAIRS_MIN 400
#define REL_TOL 1e-4
#define ABS_TOL 1e-6
#define NOISE_FACTOR 4.0
/* Fibre cosines below this (a direction along the normal, the fibre axis)
 * leave S_R undefined: the fuzz pair is skipped. */
#define FIBRE_MIN_COS 1e-3

typedef struct tally_pairs {
    long pairs, recip_fail, mode_fail, widened;
    double worst_recip, worst_mode;
    char recip_example[200], mode_example[200];
} tally_pairs;

static void note(long *count, double *worst, char *example, double a, double b, int lobe,
                 mtl_vec3 wo, mtl_vec3 wi)
{
    double rel = fabs(a - b) / fmax(fmax(fabs(a), fabs(b)), 1e-30);
    if ((*count)++ == 0)
        snprintf(example, 200, "%s wo=(%.4f,%.4f,%.4f) wi=(%.4f,%.4f,%.4f): %.7g vs %.7g",
                 mtl_lobe_name((mtl_lobe)lobe), wo.x, wo.y, wo.z, wi.x, wi.y, wi.z, a, b);
    if (rel > *worst) *worst = rel;
}

static double channel(mtl_rgb c, int k)
{
    return k == 0 ? c.r : (k == 1 ? c.g : c.b);
}

/* w with component c moved by one ulp up (d > 0) or down. */
static mtl_vec3 ulp_step(mtl_vec3 w, int c, int d)
{
    float *v = c == 0 ? &w.x : (c == 1 ? &w.y : &w.z);
    *v = nextafterf(*v, d > 0 ? 2.0f : -2.0f);
    return w;
}

/* Largest relative change of lobe `lobe`'s value in either argument order when
 * one component of wo or wi moves by one ulp: the float noise of the pair. */
static double noise(const mtl_bsdf *b, int lobe, mtl_vec3 wo, mtl_vec3 wi,
                    const stat_eval *fwd, const stat_eval *rev)
{
    double worst = 0;
    for (int i = 0; i < 24; i++) {
        int j = i % 12, swap = i >= 12;
        stat_eval e;
        mtl_vec3 a = j < 6 ? ulp_step(wo, j % 3, j / 3 ? 1 : -1) : wo;
        mtl_vec3 c = j >= 6 ? ulp_step(wi, j % 3, (j - 6) / 3 ? 1 : -1) : wi;
        stat_eval_lobes(b, swap ? c : a, swap ? a : c, &e);
        mtl_rgb f = (swap ? rev : fwd)->lobe_value[lobe], g = e.lobe_value[lobe];
        double x[3] = {f.r, f.g, f.b}, y[3] = {g.r, g.g, g.b};
        for (int k = 0; k < 3; k++)
            if (fabs(x[k]) > ABS_TOL) worst = fmax(worst, fabs(x[k] - y[k]) / fabs(x[k]));
    }
    return worst;
}

/* The pair, its three evaluations, and the noise allowance (lazy: < 0). */
typedef struct pair_eval {
    const mtl_bsdf *b;
    mtl_vec3 wo, wi;
    stat_eval fwd, rev, imp;
    double allowance;
} pair_eval;

/* a ~ b within REL_TOL, or within the pair's noise allowance. */
static int agree(tally_pairs *t, pair_eval *p, int lobe, double a, double b)
{
    if (stat_close(a, b, REL_TOL, ABS_TOL)) return 1;
    if (p->allowance < 0) p->allowance = NOISE_FACTOR * noise(p->b, lobe, p->wo, p->wi, &p->fwd, &p->rev);
    if (!stat_close(a, b, p->allowance, ABS_TOL)) return 0;
    t->widened++;
    return 1;
}

/* The checks of one lobe at one pair. */
static void check_lobe(tally_pairs *t, int lobe, double ior, pair_eval *p)
{
    mtl_vec3 wo = p->wo, wi = p->wi;
    int refract = lobe == MTL_LOBE_GLASS && ior > 0 && (double)wo.z * wi.z < 0;
    double n_o = refract ? stat_side_ior(wo, ior) : 1, n_i = refract ? stat_side_ior(wi, ior) : 1;
    /* The fuzz lobe is S_R cos(theta_fibre(wi)) with S_R symmetric: compare
     * S_R = f(wo, wi) / cos(theta_fibre(wi)) both ways instead. */
    double fibre_o = 1, fibre_i = 1;
    if (lobe == MTL_LOBE_FUZZ) {
        fibre_o = sqrt(fmax(0, 1 - (double)wo.z * wo.z));
        fibre_i = sqrt(fmax(0, 1 - (double)wi.z * wi.z));
        if (fibre_o < FIBRE_MIN_COS || fibre_i < FIBRE_MIN_COS) fibre_o = fibre_i = 0;
    }
    p->allowance = -1;
    for (int k = 0; k < 3; k++) {
        double f = channel(p->fwd.lobe_value[lobe], k), b = channel(p->rev.lobe_value[lobe], k);
        double fi = channel(p->imp.lobe_value[lobe], k);
        double lhs = f / (n_o * n_o), rhs = b / (n_i * n_i);
        if (lobe == MTL_LOBE_FUZZ) {
            lhs = fibre_i > 0 ? f / fibre_i : 0;
            rhs = fibre_o > 0 ? b / fibre_o : 0;
        }
        if (!agree(t, p, lobe, lhs, rhs))
            note(&t->recip_fail, &t->worst_recip, t->recip_example, lhs, rhs, lobe, wo, wi);
        if (!agree(t, p, lobe, fi, b))
            note(&t->mode_fail, &t->worst_mode, t->mode_example, fi, b, lobe, wo, wi);
    }
}

typedef struct bsdf3 {
    mtl_bsdf rad, imp;
} bsdf3;

/* The pair of sample i: uniform, or wi sampled from wo. */
static int pair(const bsdf3 *b, const stat_case *c, long i, stat_rng *r, mtl_vec3 *wo,
                mtl_vec3 *wi)
{
    *wo = stat_uniform_sphere(r);
    if (!(c->flags & CASE_BELOW) && wo->z < 0) wo->z = -wo->z;
    if (i % 2 == 0) {
        *wi = stat_uniform_sphere(r);
        return 1;
    }
    float u[3];
    mtl_bsdf_sample_result s;
    stat_rng_u3(r, u);
    if (!mtl_bsdf_sample(&b->rad, *wo, u, &s) || (s.flags & MTL_BSDF_SPECULAR)) return 0;
    *wi = s.wi;
    return 1;
}

static void run_case(stat_tally *st, const stat_case *c, long n, uint64_t seed)
{
    bsdf3 *b = malloc(sizeof *b);
    stat_bsdf_setup(&b->rad, c, 0, MTL_TRANSPORT_RADIANCE);
    stat_bsdf_setup(&b->imp, c, 0, MTL_TRANSPORT_IMPORTANCE);
    stat_rng r;
    stat_rng_seed(&r, seed, 0xaa);
    tally_pairs t;
    memset(&t, 0, sizeof t);
    double ior = stat_case_glass_ior(c);
    pair_eval *p = malloc(sizeof *p);
    p->b = &b->rad;
    for (long i = 0; i < n; i++) {
        if (!pair(b, c, i, &r, &p->wo, &p->wi)) continue;
        stat_eval_lobes(&b->rad, p->wo, p->wi, &p->fwd);
        stat_eval_lobes(&b->rad, p->wi, p->wo, &p->rev);
        stat_eval_lobes(&b->imp, p->wo, p->wi, &p->imp);
        t.pairs++;
        for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++)
            if (c->block.active_lobes & (1u << (unsigned)l)) check_lobe(&t, l, ior, p);
    }
    free(p);
    int by_design = (c->flags & CASE_NONRECIP) != 0;
    int pass = t.mode_fail == 0 && t.recip_fail == 0;
    stat_report(st, pass, "reciprocity %s: %ld pairs, %ld asymmetric (worst rel %.3g)%s, "
                "%ld mode mismatches (worst rel %.3g), %ld within the float-noise allowance only",
                c->name, t.pairs, t.recip_fail, t.worst_recip,
                by_design ? " [fuzz: S_R = f / cos theta_fibre(wi) compared]" : "", t.mode_fail,
                t.worst_mode,
                t.widened);
    if (t.recip_fail) printf("     asymmetry: %s\n", t.recip_example);
    if (t.mode_fail) printf("     mode: %s\n", t.mode_example);
    free(b);
}

int main(int argc, char **argv)
{
    double t0 = stat_seconds();
    int shard, nshards;
    if (stat_shard_parse(argc, argv, &shard, &nshards) != 0) return 2;
    stat_case *cases;
    int ncases = stat_cases_build(&cases);
    if (ncases < 0) return 1;
    long n = stat_count(PAIRS_BASE, PAIRS_MIN);
    stat_tally t = {0, 0, 0};
    for (int i = shard - 1; i < ncases; i += nshards)
        if (stat_selected(cases[i].name)) run_case(&t, &cases[i], n, 31u + (uint64_t)i);
    free(cases);
    return stat_finish(&t, "stat-reciprocity", t0);
}
