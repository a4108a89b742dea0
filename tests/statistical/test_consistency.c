/*
 * tests/statistical/test_consistency.c - sample, eval and pdf tell one story
 * (REFERENCES.md sec. 0.1, 1.3, 13; Mitsuba test05_eval_pdf), per case of the
 * grid, over the grid's view directions and random ones:
 *
 *   - a non-delta sample's value, pdf and pdf_reverse equal mtl_bsdf_eval's for
 *     the sampled direction, and its pdf equals mtl_bsdf_pdf;
 *   - the reverse identity: pdf_reverse(wo, wi) equals the forward pdf of the
 *     swapped pair, pdf(wi, wo), from eval and from mtl_bsdf_pdf alike, and
 *     the pdf does not depend on the transport mode;
 *   - without MIS, the value is the chosen lobe's (eval's lobe_value) and the
 *     pdf at most the mixture's (equal to it for one lobe);
 *   - flags and eta match the geometry; lobe probabilities are a distribution
 *     over the active lobes;
 *   - delta samples: the mirror or the Snell-refracted direction, flagged
 *     SPECULAR, with a discrete probability; a delta-only BSDF evaluates to 0;
 *   - rotating the shading frame rotates the BSDF.
 * Tolerance 1e-4 relative with an absolute floor of 1e-6, widened where the
 * BSDF itself is ill-conditioned in float: a sharp lobe (alpha = 0.0025), or
 * any lobe at grazing angles, changes by more than 1e-4 when wi moves by a few
 * ulps, so the tolerance is at least NOISE_FACTOR times the change eval shows
 * when a component of wi moves by 1 or 2 ulps (the comparisons that needed
 * it are counted).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

/* Samples per case at MTL_STAT_SCALE 1 and the floor. */
#define SAMPLES_BASE 20000
#define SAMPLES_MIN 400
#define REL_TOL 1e-4
#define ABS_TOL 1e-6
/* The frame test compares through a float rotation of both directions and
 * the BSDF's own change of frame: several ulps on wo and wi, where the noise
 * probe moves wi alone by 1 or 2. */
#define FRAME_REL_TOL 2e-3
#define FRAME_ABS_TOL 1e-5
#define FRAME_NOISE_FACTOR 10.0
/* Delta directions and unit length, in radians / length. */
#define DIR_TOL 1e-3
/* The multiple of eval's float noise at a pair (see condition) that a
 * mismatch may reach before it counts. */
#define NOISE_FACTOR 4.0
/* Directions this close to the horizon have no reliable hemisphere. */
#define HORIZON_EPS 1e-6

enum {
    K_VALUE, K_PDF, K_PDF_FN, K_REV, K_REV_SWAP, K_REV_SWAP_FN, K_MODE, K_POSITIVE, K_FLAGS,
    K_ETA, K_LOBE, K_NOMIS_VALUE, K_NOMIS_PDF, K_PROBS, K_DELTA_DIR, K_DELTA_PDF,
    K_DELTA_EVAL, K_FRAME, K_COUNT
};
static const char *const check_names[K_COUNT] = {
    "value=eval", "pdf=eval", "pdf=mtl_bsdf_pdf", "pdf_reverse=eval", "pdf_reverse=pdf(wi,wo)",
    "pdf_reverse=mtl_bsdf_pdf(wi,wo)", "pdf(importance)=pdf(radiance)", "pdf>0", "flags",
    "eta", "lobe active", "no-mis value=lobe_value", "no-mis pdf<=mixture", "probabilities",
    "delta direction", "delta pdf in (0,1]", "delta-only eval=0", "frame rotation",
};

typedef struct checks {
    long widened; /* comparisons that passed only with the conditioning allowance */
    double rel;   /* the relative tolerance of the current sample; < 0: not yet
                     computed (only a comparison that fails REL_TOL needs it) */
    const mtl_bsdf *b;                /* what `rel` is computed from */
    mtl_vec3 wo, wi;
    const mtl_bsdf_eval_result *e;
    long fails[K_COUNT];
    double worst[K_COUNT];
    char example[K_COUNT][200];
} checks;

/* Count a failed check, keeping the first example. */
static void fail(checks *k, int which, double err, const char *fmt, mtl_vec3 wo, mtl_vec3 wi,
                 double a, double b)
{
    if (k->fails[which]++ == 0)
        snprintf(k->example[which], sizeof k->example[which], fmt, wo.x, wo.y, wo.z, wi.x, wi.y,
                 wi.z, a, b);
    if (err > k->worst[which]) k->worst[which] = err;
}

#define PAIR_FMT "wo=(%.4f,%.4f,%.4f) wi=(%.4f,%.4f,%.4f): %.7g vs %.7g"

/* a ~ b within REL_TOL, or within the sample's conditioning allowance
 * k->rel; else count check `which`. */
static double condition(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi,
                        const mtl_bsdf_eval_result *e);

static void expect_close(checks *k, int which, double a, double b, mtl_vec3 wo, mtl_vec3 wi)
{
    if (stat_close(a, b, REL_TOL, ABS_TOL)) return;
    if (k->rel < 0) k->rel = fmax(REL_TOL, NOISE_FACTOR * condition(k->b, k->wo, k->wi, k->e));
    if (stat_close(a, b, k->rel, ABS_TOL)) {
        k->widened++;
        return;
    }
    fail(k, which, fabs(a - b) / fmax(fabs(a), fabs(b)), PAIR_FMT, wo, wi, a, b);
}

static void expect_rgb(checks *k, int which, mtl_rgb a, mtl_rgb b, mtl_vec3 wo, mtl_vec3 wi)
{
    expect_close(k, which, a.r, b.r, wo, wi);
    expect_close(k, which, a.g, b.g, wo, wi);
    expect_close(k, which, a.b, b.b, wo, wi);
}

/* The BSDFs one case needs. */
typedef struct bsdfs {
    mtl_bsdf mis, nomis, imp, rot;
    double rot_m[3][3]; /* world = rot_m * local for `rot` */
    int nlobes;
} bsdfs;

/* ---- geometry of a sample ---- */

/* Expected relative IOR crossed: 1 except for glass transmission. */
static double expected_eta(const stat_case *c, int lobe, int transmission, mtl_vec3 wo)
{
    double ior = stat_case_glass_ior(c);
    if (!transmission || lobe != MTL_LOBE_GLASS || ior <= 0) return 1;
    return wo.z >= 0 ? ior : 1.0 / ior;
}

/* REFLECTION xor TRANSMISSION, matching the hemispheres of wo and wi. */
static void check_flags(checks *k, const stat_case *c, mtl_vec3 wo,
                        const mtl_bsdf_sample_result *s)
{
    int refl = (s->flags & MTL_BSDF_REFLECTION) != 0, trans = (s->flags & MTL_BSDF_TRANSMISSION) != 0;
    int known = MTL_BSDF_REFLECTION | MTL_BSDF_TRANSMISSION | MTL_BSDF_DIFFUSE | MTL_BSDF_GLOSSY |
                MTL_BSDF_SPECULAR;
    int ok = refl != trans && (s->flags & ~(uint32_t)known) == 0;
    if (ok && fabs(s->wi.z) > HORIZON_EPS && fabs(wo.z) > HORIZON_EPS)
        ok = refl == ((wo.z > 0) == (s->wi.z > 0));
    if (!ok) fail(k, K_FLAGS, 1, PAIR_FMT, wo, s->wi, s->flags, 0);
    if (s->lobe < 0 || s->lobe >= MTL_LOBE_REAL_COUNT ||
        !(c->block.active_lobes & (1u << (unsigned)s->lobe)))
        fail(k, K_LOBE, 1, PAIR_FMT, wo, s->wi, s->lobe, 0);
    double eta = expected_eta(c, s->lobe, trans, wo);
    if (!stat_close(s->eta, eta, 1e-3, 0)) fail(k, K_ETA, 1, PAIR_FMT, wo, s->wi, s->eta, eta);
}

/* The direction a delta sample must have: the mirror, or for glass the
 * Snell-refracted one (straight through when index-matched). */
static void check_delta(checks *k, const stat_case *c, const bsdfs *b, mtl_vec3 wo,
                        const mtl_bsdf_sample_result *s)
{
    mtl_vec3 want = stat_mirror(wo);
    double ior = stat_case_glass_ior(c);
    int ok_dir = 1, matched = fabs(ior - 1) < 1e-3;
    if (s->flags & MTL_BSDF_TRANSMISSION) {
        if (s->lobe != MTL_LOBE_GLASS || ior <= 0) ok_dir = 0;
        else if (matched) want = (mtl_vec3){-wo.x, -wo.y, -wo.z};
        else if (!stat_refract(wo, ior, &want)) ok_dir = 0; /* transmission under TIR */
    }
    double ang = stat_angle(s->wi, want);
    /* Index-matched glass (|ior - 1| < 1e-3, lobe.h) passes straight through,
     * even in the sliver of grazing angles where ior > 1 would reflect
     * totally; a Snell-refracted direction is right too. */
    mtl_vec3 snell;
    if ((s->flags & MTL_BSDF_TRANSMISSION) && matched && stat_refract(wo, ior, &snell))
        ang = fmin(ang, stat_angle(s->wi, snell));
    if (!ok_dir || !(ang <= DIR_TOL)) fail(k, K_DELTA_DIR, ang, PAIR_FMT, wo, s->wi, ang, 0);
    if (!(s->pdf > 0 && s->pdf <= 1 + 1e-6))
        fail(k, K_DELTA_PDF, 1, PAIR_FMT, wo, s->wi, s->pdf, 0);
    if (c->flags & CASE_DELTA) {
        mtl_bsdf_eval_result e;
        mtl_bsdf_eval(&b->mis, wo, s->wi, &e);
        double v = e.value.r + e.value.g + e.value.b + e.pdf;
        if (v != 0) fail(k, K_DELTA_EVAL, v, PAIR_FMT, wo, s->wi, v, 0);
    }
}

/* ---- non-delta samples ---- */

/* w with component c moved by d float ulps. */
static mtl_vec3 ulp_step(mtl_vec3 w, int c, int d)
{
    float *v = c == 0 ? &w.x : (c == 1 ? &w.y : &w.z);
    for (int i = 0; i < (d < 0 ? -d : d); i++) *v = nextafterf(*v, d > 0 ? 2.0f : -2.0f);
    return w;
}

/* Largest relative change of eval's value and pdfs when one component of wi
 * moves by 1 or 2 float ulps: the float noise of the BSDF at this pair (at
 * grazing angles, or for a sharp lobe, eval itself jitters by 1e-4 to 1e-2
 * between neighbouring float directions, from cancellation in wo + wi). */
static double condition(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi, const mtl_bsdf_eval_result *e)
{
    static const int steps[4] = {-2, -1, 1, 2};
    double worst = 0, a[5] = {e->value.r, e->value.g, e->value.b, e->pdf, e->pdf_reverse};
    for (int i = 0; i < 12; i++) {
        mtl_bsdf_eval_result n;
        mtl_bsdf_eval(b, wo, ulp_step(wi, i / 4, steps[i % 4]), &n);
        double c[5] = {n.value.r, n.value.g, n.value.b, n.pdf, n.pdf_reverse};
        for (int j = 0; j < 5; j++)
            if (fabs(a[j]) > ABS_TOL) worst = fmax(worst, fabs(a[j] - c[j]) / fabs(a[j]));
    }
    return worst;
}

/* The pair the next comparisons are about (their noise is probed lazily). */
static void set_noise_probe(checks *k, const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi,
                            const mtl_bsdf_eval_result *e)
{
    k->rel = -1;
    k->b = b;
    k->wo = wo;
    k->wi = wi;
    k->e = e;
}

/* Sampled record against eval, pdf and the swapped pair. */
static void check_sampled(checks *k, const bsdfs *b, mtl_vec3 wo, const mtl_bsdf_sample_result *s)
{
    mtl_bsdf_eval_result e, sw;
    mtl_bsdf_eval(&b->mis, wo, s->wi, &e);
    mtl_bsdf_eval(&b->mis, s->wi, wo, &sw);
    set_noise_probe(k, &b->mis, wo, s->wi, &e);
    expect_rgb(k, K_VALUE, s->value, e.value, wo, s->wi);
    expect_close(k, K_PDF, s->pdf, e.pdf, wo, s->wi);
    expect_close(k, K_PDF_FN, s->pdf, mtl_bsdf_pdf(&b->mis, wo, s->wi), wo, s->wi);
    expect_close(k, K_REV, s->pdf_reverse, e.pdf_reverse, wo, s->wi);
    k->rel = REL_TOL; /* the identities below compare one direction pair exactly */
    expect_close(k, K_REV_SWAP, e.pdf_reverse, sw.pdf, wo, s->wi);
    expect_close(k, K_REV_SWAP_FN, e.pdf_reverse, mtl_bsdf_pdf(&b->mis, s->wi, wo), wo, s->wi);
    expect_close(k, K_MODE, mtl_bsdf_pdf(&b->imp, wo, s->wi), e.pdf, wo, s->wi);
    if (!(s->pdf > 0)) fail(k, K_POSITIVE, 1, PAIR_FMT, wo, s->wi, s->pdf, 0);
}

/* No MIS: the chosen lobe's value, and its pdf times its probability, which
 * is part of the mixture pdf. */
static void check_nomis(checks *k, const bsdfs *b, mtl_vec3 wo, const float u[3])
{
    mtl_bsdf_sample_result s;
    if (!mtl_bsdf_sample(&b->nomis, wo, u, &s) || (s.flags & MTL_BSDF_SPECULAR)) return;
    if (s.lobe < 0 || s.lobe >= MTL_LOBE_REAL_COUNT) return; /* counted by check_flags */
    mtl_bsdf_eval_result e;
    stat_eval el;
    mtl_bsdf_eval(&b->nomis, wo, s.wi, &e);
    stat_eval_lobes(&b->nomis, wo, s.wi, &el);
    set_noise_probe(k, &b->nomis, wo, s.wi, &e);
    expect_rgb(k, K_NOMIS_VALUE, s.value, el.lobe_value[s.lobe], wo, s.wi);
    if (b->nlobes == 1) expect_close(k, K_NOMIS_PDF, s.pdf, e.pdf, wo, s.wi);
    else if (!(s.pdf > 0 && s.pdf <= e.pdf * (1 + REL_TOL) + ABS_TOL)) {
        double rel = fmax(REL_TOL, NOISE_FACTOR * condition(&b->nomis, wo, s.wi, &e));
        if (s.pdf > 0 && s.pdf <= e.pdf * (1 + rel) + ABS_TOL) k->widened++;
        else fail(k, K_NOMIS_PDF, (s.pdf - e.pdf) / fmax(e.pdf, 1e-30), PAIR_FMT, wo, s.wi,
                  s.pdf, e.pdf);
    }
}

/* Selection probabilities: >= 0, 0 for inactive lobes, summing to 1. */
static void check_probabilities(checks *k, const stat_case *c, const bsdfs *b, mtl_vec3 wo)
{
    float p[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_lobe_probabilities(&b->mis, wo, p);
    double sum = 0;
    int ok = 1;
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++) {
        ok = ok && p[l] >= 0 && isfinite(p[l]);
        if (!(c->block.active_lobes & (1u << (unsigned)l))) ok = ok && p[l] == 0;
        sum += p[l];
    }
    ok = ok && (fabs(sum - 1) < 1e-4 || sum == 0);
    if (!ok) fail(k, K_PROBS, fabs(sum - 1), PAIR_FMT, wo, wo, sum, 1);
}

/* ---- frame rotation ---- */

static mtl_vec3 rotate(const double m[3][3], mtl_vec3 v)
{
    mtl_vec3 r = {(float)(m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z),
                  (float)(m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z),
                  (float)(m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z)};
    return r;
}

/* A random rotation: columns tangent, bitangent, normal. */
static void random_frame(stat_rng *r, double m[3][3])
{
    mtl_vec3 n = stat_uniform_sphere(r), a = stat_uniform_sphere(r);
    double t[3] = {a.y * n.z - a.z * n.y, a.z * n.x - a.x * n.z, a.x * n.y - a.y * n.x};
    double tl = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (int i = 0; i < 3; i++) t[i] /= tl;
    double b[3] = {n.y * t[2] - n.z * t[1], n.z * t[0] - n.x * t[2], n.x * t[1] - n.y * t[0]};
    double nn[3] = {n.x, n.y, n.z};
    for (int i = 0; i < 3; i++) {
        m[i][0] = t[i];
        m[i][1] = b[i];
        m[i][2] = nn[i];
    }
}

/* eval in the rotated frame equals eval in the canonical one, within
 * FRAME_REL_TOL or FRAME_NOISE_FACTOR times eval's own float noise at the pair. */
static void check_frame(checks *k, const bsdfs *b, mtl_vec3 wo, mtl_vec3 wi)
{
    mtl_bsdf_eval_result e, er;
    mtl_bsdf_eval(&b->mis, wo, wi, &e);
    mtl_bsdf_eval(&b->rot, rotate(b->rot_m, wo), rotate(b->rot_m, wi), &er);
    double a[4] = {e.value.r, e.value.g, e.value.b, e.pdf};
    double c[4] = {er.value.r, er.value.g, er.value.b, er.pdf};
    double rel = -1;
    for (int i = 0; i < 4; i++) {
        if (stat_close(a[i], c[i], FRAME_REL_TOL, FRAME_ABS_TOL)) continue;
        if (rel < 0) rel = FRAME_NOISE_FACTOR * condition(&b->mis, wo, wi, &e);
        if (stat_close(a[i], c[i], rel, FRAME_ABS_TOL)) {
            k->widened++;
            continue;
        }
        fail(k, K_FRAME, fabs(a[i] - c[i]) / fmax(fabs(a[i]), fabs(c[i])), PAIR_FMT, wo, wi,
             a[i], c[i]);
    }
}

/* ---- one case ---- */

static int setup_case(bsdfs *b, const stat_case *c, stat_rng *r)
{
    b->nlobes = stat_bsdf_setup(&b->mis, c, 0, MTL_TRANSPORT_RADIANCE);
    stat_bsdf_setup(&b->nomis, c, 1, MTL_TRANSPORT_RADIANCE);
    stat_bsdf_setup(&b->imp, c, 0, MTL_TRANSPORT_IMPORTANCE);
    random_frame(r, b->rot_m);
    mtl_shading_point sp = stat_shading_point();
    sp.normal = (mtl_vec3){(float)b->rot_m[0][2], (float)b->rot_m[1][2], (float)b->rot_m[2][2]};
    sp.tangent = (mtl_vec3){(float)b->rot_m[0][0], (float)b->rot_m[1][0], (float)b->rot_m[2][0]};
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.tabulate = stat_tabulate();
    mtl_bsdf_setup(&b->rot, &c->block, &sp, &opt);
    return b->nlobes;
}

/* The view direction of sample i: every other one a grid direction of the
 * case, the rest random on the upper hemisphere (the whole sphere for
 * transmissive cases). */
static mtl_vec3 view(const stat_case *c, const mtl_vec3 *dirs, int ndirs, long i, stat_rng *r)
{
    if (i % 2 == 0 && ndirs > 0) return dirs[(i / 2) % ndirs];
    mtl_vec3 w = stat_uniform_sphere(r);
    if (!(c->flags & CASE_BELOW) && w.z < 0) w.z = -w.z;
    return w;
}

/* The grid directions of case c. */
static int case_dirs(const stat_case *c, const stat_unit *units, int nunits, mtl_vec3 dirs[8])
{
    int n = 0;
    for (int j = 0; j < nunits && n < 8; j++)
        if (units[j].c == c) dirs[n++] = units[j].wo;
    return n;
}

static void one_sample(checks *k, const stat_case *c, const bsdfs *b, mtl_vec3 wo, stat_rng *r,
                       long *delta)
{
    float u[3];
    mtl_bsdf_sample_result s;
    stat_rng_u3(r, u);
    check_probabilities(k, c, b, wo);
    check_nomis(k, b, wo, u);
    if (!mtl_bsdf_sample(&b->mis, wo, u, &s)) return;
    check_flags(k, c, wo, &s);
    if (s.flags & MTL_BSDF_SPECULAR) {
        (*delta)++;
        check_delta(k, c, b, wo, &s);
        return;
    }
    check_sampled(k, b, wo, &s);
    check_frame(k, b, wo, s.wi);
}

static void run_case(stat_tally *t, const stat_case *c, const stat_unit *units, int nunits,
                     long n, uint64_t seed)
{
    stat_rng r;
    stat_rng_seed(&r, seed, 0xc0);
    bsdfs *b = malloc(sizeof *b);
    checks *k = calloc(1, sizeof *k);
    setup_case(b, c, &r);
    long delta = 0, total_fails = 0;
    mtl_vec3 dirs[8];
    int ndirs = case_dirs(c, units, nunits, dirs);
    for (long i = 0; i < n; i++) one_sample(k, c, b, view(c, dirs, ndirs, i, &r), &r, &delta);
    if ((c->flags & CASE_DELTA) && delta == 0) k->fails[K_DELTA_DIR]++;
    for (int i = 0; i < K_COUNT; i++) total_fails += k->fails[i];
    stat_report(t, total_fails == 0, "consistency %s: %ld samples (%ld delta), %ld mismatches, "
                "%ld comparisons within the float-conditioning allowance only", c->name, n, delta,
                total_fails, k->widened);
    for (int i = 0; i < K_COUNT; i++)
        if (k->fails[i])
            printf("     %-32s %ld failures, worst rel %.3g, first: %s\n", check_names[i],
                   k->fails[i], k->worst[i], k->example[i][0] ? k->example[i] : "(no delta sample)");
    free(k);
    free(b);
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
    long n = stat_count(SAMPLES_BASE, SAMPLES_MIN);
    stat_tally t = {0, 0, 0};
    for (int i = shard - 1; i < ncases; i += nshards)
        if (stat_selected(cases[i].name))
            run_case(&t, &cases[i], units, nunits, n, 77u + (uint64_t)i);
    free(units);
    free(cases);
    return stat_finish(&t, "stat-consistency", t0);
}
