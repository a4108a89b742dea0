/*
 * tools/study/chart3.c - chart 3 of issue 5: parameter-space "over" in each
 * candidate blend domain against closure-space mixing.
 *
 * For a parameter P, two full layers A (upper, mask m) and B (below) that
 * differ only in P: the physically meaning of the mask is the closure mix
 * f = m f_A + (1 - m) f_B (tests/reference/ref_mix.c). Parameter-space "over"
 * instead evaluates one block whose P is blended in a domain d:
 * P = d^-1(lerp(d(P_B), d(P_A), m)). Per mask value the chart shows
 *   - the directional albedo error: mean over view cosines MUS and the RGB
 *     channels of |A_blend - A_mix| (each albedo by the block's own
 *     importance sampling; the noise floor is printed);
 *   - the BRDF-slice error: RMSE of f cos over the plane of incidence at
 *     theta_o = 45 degrees, relative to the RMS of the mix's slice.
 * Blocks are made through mtl_block_init / mtl_block_set_param only.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "chart.h"
#include "ref.h"
#include "study.h"

#define MASK_STEPS 11
#define ALBEDO_SAMPLES 100000
#define SLICE_POINTS 45
#define SLICE_THETA_MAX 88.0
#define SLICE_THETA_O 45.0
/* Floor of every log-domain value: the schema's LOG blend uses the same. */
#define LOG_FLOOR 1e-6
#define MAX_DOMAINS 3
#define PARAM_COUNT 5

static const double MUS[] = {0.95, 0.7, 0.4, 0.15};
#define MU_COUNT ((int)(sizeof MUS / sizeof MUS[0]))

typedef enum domain {
    DOM_LINEAR, DOM_SLOPE_VARIANCE, DOM_ALPHA, DOM_F0, DOM_SRGB, DOM_LOG
} domain;

static const char *const domain_names[] = {
    "linear", "slope variance r^4", "alpha r^2", "F0", "sRGB-encoded", "log"};

typedef struct study_param {
    const char *label;  /* what the chart calls it */
    const char *name;   /* the schema parameter */
    const char *shared; /* settings both layers have */
    double upper[3], lower[3];
    int is_color;
    int ndomains;
    domain domains[MAX_DOMAINS];
} study_param;

static const study_param params[PARAM_COUNT] = {
    {"roughness (specular, white Fresnel)", "specularRoughness",
     "diffuseGain=0;specularFaceColor=1;specularEdgeColor=1", {0.2}, {0.8}, 0, 3,
     {DOM_LINEAR, DOM_SLOPE_VARIANCE, DOM_ALPHA}},
    {"roughness, closer pair", "specularRoughness",
     "diffuseGain=0;specularFaceColor=1;specularEdgeColor=1", {0.4}, {0.6}, 0, 3,
     {DOM_LINEAR, DOM_SLOPE_VARIANCE, DOM_ALPHA}},
    {"IOR (physical specular, r 0.3)", "specularIor",
     "diffuseGain=0;specularFresnelMode=physical;specularFaceColor=1;specularRoughness=0.3",
     {1.33}, {2.4}, 0, 2, {DOM_LINEAR, DOM_F0}},
    {"colour (diffuseColor)", "diffuseColor", "", {0.8, 0.1, 0.05}, {0.05, 0.2, 0.8}, 1, 2,
     {DOM_LINEAR, DOM_SRGB}},
    {"mean free path (subsurfaceDmfp)", "subsurfaceDmfp",
     "diffuseGain=0;subsurfaceGain=1;subsurfaceColor=0.8", {0.1}, {100}, 0, 2,
     {DOM_LINEAR, DOM_LOG}},
};

/* ---- blend domains (mtl/schema.h mtl_blend, plus the candidates) ---- */

/* sRGB transfer function (IEC 61966-2-1), the encoded domain of a colour. */
static double srgb_encode(double v)
{
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

static double srgb_decode(double e)
{
    return e <= 0.04045 ? e / 12.92 : pow((e + 0.055) / 1.055, 2.4);
}

static double to_domain(domain d, double v)
{
    switch (d) {
    case DOM_SLOPE_VARIANCE: return v * v * v * v;
    case DOM_ALPHA: return v * v;
    case DOM_F0: return ((v - 1) / (v + 1)) * ((v - 1) / (v + 1));
    case DOM_SRGB: return srgb_encode(v);
    case DOM_LOG: return log(fmax(v, LOG_FLOOR));
    default: return v;
    }
}

static double from_domain(domain d, double u)
{
    switch (d) {
    case DOM_SLOPE_VARIANCE: return pow(fmax(u, 0.0), 0.25);
    case DOM_ALPHA: return sqrt(fmax(u, 0.0));
    case DOM_F0: return (1 + sqrt(u)) / (1 - sqrt(u));
    case DOM_SRGB: return srgb_decode(u);
    case DOM_LOG: return exp(u);
    default: return u;
    }
}

/* The schema's domain of a parameter, in this file's terms. */
static domain schema_domain(const char *name)
{
    int id = mtl_param_find(name, (uint32_t)strlen(name));
    if (id < 0) return DOM_LINEAR;
    switch (mtl_param_get((mtl_param_id)id)->blend) {
    case MTL_BLEND_ALPHA: return DOM_ALPHA;
    case MTL_BLEND_LOG: return DOM_LOG;
    default: return DOM_LINEAR;
    }
}

/* ---- blocks ---- */

/* The block with the parameter at value v[0..2]. Returns 0 or -1. */
static int make_block(const study_param *p, const double v[3], mtl_block *b)
{
    mtl_error err = {{0}};
    char value[96];
    if (p->is_color) snprintf(value, sizeof value, "%.9g,%.9g,%.9g", v[0], v[1], v[2]);
    else snprintf(value, sizeof value, "%.9g", v[0]);
    if (ref_block_make(b, p->shared, &err) || mtl_block_set_param(b, p->name, value, NULL, &err)) {
        fprintf(stderr, "mtl_study: chart 3: %s=%s: %s\n", p->name, value, err.message);
        return -1;
    }
    return 0;
}

static void blended_value(const study_param *p, domain d, double m, double out[3])
{
    int n = p->is_color ? 3 : 1;
    for (int c = 0; c < 3; c++) out[c] = 0;
    for (int c = 0; c < n; c++) {
        double ua = to_domain(d, p->upper[c]), ub = to_domain(d, p->lower[c]);
        out[c] = from_domain(d, ub + m * (ua - ub));
    }
}

/* ---- measurements ---- */

/* What one closure (a block, or the mix) measures: albedo per view cosine
 * and the slice of f cos. */
typedef struct response {
    double albedo[MU_COUNT][3];
    double albedo_se;                  /* mean standard error */
    double slice[SLICE_POINTS][3];
} response;

static ref_vec slice_dir(int k)
{
    double t = (-SLICE_THETA_MAX + 2.0 * SLICE_THETA_MAX * k / (SLICE_POINTS - 1)) * REF_PI / 180;
    return (ref_vec){sin(t), 0, cos(t)};
}

static void measure(const mtl_block *blk, long n, response *r)
{
    mtl_bsdf b;
    mtl_shading_point sp = ref_shading_point();
    mtl_bsdf_setup(&b, blk, &sp, NULL);
    r->albedo_se = 0;
    for (int i = 0; i < MU_COUNT; i++) {
        ref_estimate e = ref_bsdf_albedo(&b, ref_dir(MUS[i], REF_PI), n, 1000 + i);
        for (int c = 0; c < 3; c++) r->albedo[i][c] = e.mean[c];
        r->albedo_se += (e.se[0] + e.se[1] + e.se[2]) / (3.0 * MU_COUNT);
    }
    double to = SLICE_THETA_O * REF_PI / 180;
    ref_vec wo = {-sin(to), 0, cos(to)};
    for (int k = 0; k < SLICE_POINTS; k++) {
        ref_vec wi = slice_dir(k);
        ref_bsdf_eval(&b, wo, wi, r->slice[k]);
        for (int c = 0; c < 3; c++) r->slice[k][c] *= wi.z;
    }
}

/* The closure mix of the two layers' responses at mask m. */
static void mix_response(const response *a, const response *b, double m, response *out)
{
    for (int i = 0; i < MU_COUNT; i++)
        for (int c = 0; c < 3; c++) out->albedo[i][c] = m * a->albedo[i][c] + (1 - m) * b->albedo[i][c];
    for (int k = 0; k < SLICE_POINTS; k++)
        for (int c = 0; c < 3; c++) out->slice[k][c] = m * a->slice[k][c] + (1 - m) * b->slice[k][c];
    out->albedo_se = fmax(a->albedo_se, b->albedo_se);
}

static double albedo_error(const response *x, const response *ref)
{
    double s = 0;
    for (int i = 0; i < MU_COUNT; i++)
        for (int c = 0; c < 3; c++) s += fabs(x->albedo[i][c] - ref->albedo[i][c]);
    return s / (3.0 * MU_COUNT);
}

static double slice_error(const response *x, const response *ref)
{
    double d2 = 0, r2 = 0;
    for (int k = 0; k < SLICE_POINTS; k++)
        for (int c = 0; c < 3; c++) {
            double d = x->slice[k][c] - ref->slice[k][c];
            d2 += d * d;
            r2 += ref->slice[k][c] * ref->slice[k][c];
        }
    return r2 > 0 ? sqrt(d2 / r2) : sqrt(d2);
}

/* ---- one parameter ---- */

typedef struct domain_score {
    double albedo_mean, albedo_max, slice_mean, slice_max;
} domain_score;

/* Fill the two panels of parameter p and the scores of its domains. */
static int study_param_run(const study_param *p, long n, chart_panel *pa, chart_panel *ps,
                           domain_score *score, double *noise, int *flat)
{
    mtl_block ba, bb;
    response ra, rb;
    if (make_block(p, p->upper, &ba) || make_block(p, p->lower, &bb)) return -1;
    measure(&ba, n, &ra);
    measure(&bb, n, &rb);
    *noise = fmax(ra.albedo_se, rb.albedo_se);
    *flat = albedo_error(&ra, &rb) == 0 && slice_error(&ra, &rb) == 0;
    for (int d = 0; d < p->ndomains; d++) {
        chart_series *sa = chart_add_series(pa, domain_names[p->domains[d]]);
        chart_series *ss = chart_add_series(ps, domain_names[p->domains[d]]);
        memset(&score[d], 0, sizeof score[d]);
        for (int i = 0; i < MASK_STEPS; i++) {
            double m = (double)i / (MASK_STEPS - 1), v[3];
            mtl_block bm;
            response rm, rx;
            blended_value(p, p->domains[d], m, v);
            if (make_block(p, v, &bm)) return -1;
            measure(&bm, n, &rm);
            mix_response(&ra, &rb, m, &rx);
            double ea = albedo_error(&rm, &rx), es = slice_error(&rm, &rx);
            chart_add_point(sa, m, ea);
            chart_add_point(ss, m, es);
            score[d].albedo_mean += ea / MASK_STEPS;
            score[d].slice_mean += es / MASK_STEPS;
            score[d].albedo_max = fmax(score[d].albedo_max, ea);
            score[d].slice_max = fmax(score[d].slice_max, es);
        }
    }
    return 0;
}

static int best_of(const study_param *p, const domain_score *s, int use_slice)
{
    int best = 0;
    for (int d = 1; d < p->ndomains; d++) {
        double a = use_slice ? s[d].slice_mean : s[d].albedo_mean;
        double b = use_slice ? s[best].slice_mean : s[best].albedo_mean;
        if (a < b) best = d;
    }
    return best;
}

static void report(const study_param *p, const domain_score *s, double noise, int flat)
{
    printf("%s (%s: upper %g, lower %g):\n", p->label, p->name, p->upper[0], p->lower[0]);
    if (flat) {
        printf("  not measurable: the runtime's BSDF does not depend on %s (both layers give"
               " the same f), so every domain has zero error\n", p->name);
        return;
    }
    for (int d = 0; d < p->ndomains; d++)
        printf("  %-20s albedo error mean %.5f max %.5f | slice rel. RMSE mean %.4f max %.4f\n",
               domain_names[p->domains[d]], s[d].albedo_mean, s[d].albedo_max, s[d].slice_mean,
               s[d].slice_max);
    domain sd = schema_domain(p->name);
    domain ba = p->domains[best_of(p, s, 0)], bs = p->domains[best_of(p, s, 1)];
    printf("  best by albedo: %s; best by slice: %s; schema default: %s -> %s"
           " (albedo noise floor ~%.5f)\n", domain_names[ba], domain_names[bs], domain_names[sd],
           sd == ba && sd == bs ? "agrees" : (sd == ba || sd == bs ? "agrees on one metric"
                                                                 : "disagrees"), noise);
}

int study_chart3(const study_options *o)
{
    static chart_panel panels[2 * PARAM_COUNT];
    long n = (long)(ALBEDO_SAMPLES * o->effort) + 1000;
    memset(panels, 0, sizeof panels);
    for (int i = 0; i < PARAM_COUNT; i++) {
        chart_panel *pa = &panels[2 * i], *ps = &panels[2 * i + 1];
        domain_score score[MAX_DOMAINS];
        double noise;
        int flat;
        snprintf(pa->title, sizeof pa->title, "%s: albedo error", params[i].label);
        snprintf(ps->title, sizeof ps->title, "%s: BRDF slice", params[i].label);
        snprintf(pa->xlabel, sizeof pa->xlabel, "mask m of the upper layer");
        snprintf(ps->xlabel, sizeof ps->xlabel, "mask m of the upper layer");
        snprintf(pa->ylabel, sizeof pa->ylabel, "mean |A_over - A_mix|");
        snprintf(ps->ylabel, sizeof ps->ylabel, "relative RMSE of f cos");
        if (study_param_run(&params[i], n, pa, ps, score, &noise, &flat)) return -1;
        report(&params[i], score, noise, flat);
    }
    char path[4096];
    study_path(o, "chart3.svg", path, sizeof path);
    int rc = chart_write_svg(path, "Chart 3: parameter-space over vs closure-space mixing",
                             panels, 2 * PARAM_COUNT, 2);
    study_path(o, "chart3.csv", path, sizeof path);
    rc |= chart_write_csv(path, panels, 2 * PARAM_COUNT);
    if (rc) fprintf(stderr, "mtl_study: cannot write chart 3 into %s\n", o->out_dir);
    return rc ? -1 : 0;
}
