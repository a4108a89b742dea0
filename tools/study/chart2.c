/*
 * tools/study/chart2.c - chart 2 of issue 5: car paint, a clearcoat over a
 * metallic base. The fast model (one block: the clearcoat lobe over the
 * base's lobes, compensation off or on) against the physical stack
 * (tests/reference ref_stack: position-free Monte Carlo of a rough
 * dielectric coat over the base block), for several coat roughnesses and
 * IORs, a coloured (red) and a white metal base. Error against cost.
 *
 * Apples to apples: the stack's coat is a GGX dielectric of alpha and eta
 * (ref_stack_params), so the fast block's clearcoat is physical Fresnel,
 * face colour 1 (no tint), clearcoatIor = eta, no extinction, GGX,
 * clearcoatRoughness r = sqrt(alpha) (the runtime's alpha is r^2), no
 * absorption (clearcoatThickness 0, coat_tau 0). The stack's base is the
 * same base block without the clearcoat, with specularEnergyCompensation 1
 * (the most energy-conserving base the runtime has; the stack's own coat
 * interface is compensated, see ref.h). The fast model runs with
 * specularEnergyCompensation = clearcoatEnergyCompensation = 0 ("off") and
 * both 1 ("on").
 *
 * Per configuration:
 *   - directional albedo error: mean over MUS and RGB of |A_fast - A_stack|,
 *     both importance-sampled (ref_bsdf_albedo, ref_stack_albedo);
 *   - BRDF-slice error: RMSE of f cos over the plane of incidence at
 *     theta_o = 45 degrees relative to the RMS of the stack's slice; the
 *     stack's f is itself an estimate (ref_stack_f), so its variance is
 *     taken off the mean squared error (E[(x - r)^2] = (x - f)^2 + Var r);
 *   - cost per sample, CPU ns on one thread, what a path vertex with light
 *     sampling and BSDF sampling costs, combined by multiple importance
 *     sampling (MIS). Fast: mtl_bsdf_eval (f and pdf of the light's
 *     direction) + mtl_bsdf_sample (a direction with f and pdf), on the BSDF
 *     prepared as a renderer prepares a constant block's, with its direction
 *     table (mtl_bsdf_options.tabulate; the albedo and slice are measured on
 *     that BSDF too). Stack: a walk gives no pdf, so the vertex also
 *     estimates the two pdfs MIS weighs by, as pbrt-v4's PathIntegrator
 *     does for its LayeredBxDF (a pdf that is only proportional): one
 *     ref_stack_eval (a one-sample estimate of f) + ref_stack_pdf at the
 *     light's direction + one ref_stack_sample (one sampling walk) +
 *     ref_stack_pdf at its exit. Also reported, the stack without the pdfs
 *     (eval + sample alone, what a renderer without MIS would pay). All
 *     over the same table of direction pairs, in TIMING_ROUNDS rounds that
 *     alternate the three models. Kept: the fastest round of each (the
 *     cost), and the median over the rounds of the ratio within a round
 *     (the machine's clock changes between rounds, and the fastest rounds
 *     of two models may come from different clocks); the cost target's
 *     verdict takes the smaller of the two ratios.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "chart.h"
#include "ref.h"
#include "study.h"

#define FAST_ALBEDO_SAMPLES 100000
#define STACK_ALBEDO_WALKS 100000
#define STACK_SLICE_ESTIMATES 2500
#define FAST_TIMING_CALLS 220000
#define STACK_TIMING_CALLS 22000
/* The calls above are split over this many alternating rounds (about 4 ms
 * of each model per round). With 5 rounds of the same length, the fastest
 * round of each model swung by +-5 % between runs of the chart (the clock
 * of this kind of machine changes by up to 1.8x): too few rounds for each
 * model to meet the fast clock. */
#define TIMING_ROUNDS 11
/* Floors of the counts at small --effort: standard errors stay usable. */
#define MIN_ALBEDO_SAMPLES 4000
#define MIN_SLICE_ESTIMATES 100
#define MIN_TIMING_CALLS 2000
#define SLICE_POINTS 45
#define SLICE_THETA_MAX 88.0
#define SLICE_THETA_O 45.0
/* Direction pairs of the timing loops, cycled. */
#define PAIR_COUNT 256
/* The targets for the fast model with compensation on. */
#define TARGET_ALBEDO_ERROR 0.02
#define TARGET_COST_RATIO 10.0
#define MODE_COUNT 2 /* 0: compensation off, 1: on */
#define BASE_COUNT 2
/* The configuration whose slices are drawn: coat r 0.2, IOR 1.5. */
#define SHOWN_ROUGHNESS 1
#define SHOWN_IOR 1

static const double MUS[] = {0.95, 0.7, 0.4, 0.15};
#define MU_COUNT ((int)(sizeof MUS / sizeof MUS[0]))
/* clearcoatRoughness r; the coat's alpha is r^2. */
static const double COAT_ROUGHNESS[] = {0.05, 0.2, 0.4};
#define ROUGHNESS_COUNT ((int)(sizeof COAT_ROUGHNESS / sizeof COAT_ROUGHNESS[0]))
static const double COAT_IOR[] = {1.3, 1.5, 1.8};
#define IOR_COUNT ((int)(sizeof COAT_IOR / sizeof COAT_IOR[0]))
#define CONFIG_COUNT (BASE_COUNT * ROUGHNESS_COUNT * IOR_COUNT)

typedef struct base_kind {
    const char *label;
    const char *settings; /* the base block, without clearcoat or compensation */
} base_kind;

/* Metallic bases: an artistic conductor (F = face + (edge - face)(1 - mu)^5),
 * r 0.4 (alpha 0.16), no diffuse. */
static const base_kind bases[BASE_COUNT] = {
    {"red metal", "diffuseGain=0;specularFresnelMode=artistic;specularFaceColor=0.8,0.06,0.04;"
                  "specularEdgeColor=1,0.6,0.55;specularRoughness=0.4;specularModelType=ggx"},
    {"white metal", "diffuseGain=0;specularFresnelMode=artistic;specularFaceColor=1;"
                    "specularEdgeColor=1;specularRoughness=0.4;specularModelType=ggx"},
};

static const char *const mode_labels[MODE_COUNT] = {"off", "on"};

/* Sample counts of one run. */
typedef struct counts {
    long fast_albedo, stack_albedo, stack_slice, fast_timing, stack_timing;
} counts;

/* What one model measures: albedo per view cosine, the slice of f cos (with
 * the variance of each slice value, 0 for the fast model), the cost. */
typedef struct response {
    double albedo[MU_COUNT][3];
    double albedo_se; /* mean standard error */
    double slice[SLICE_POINTS][3];
    double slice_var[SLICE_POINTS][3];
    double ns_eval, ns_sample; /* per call, fastest round */
    double ns_vertex;          /* per MIS vertex (see the top), fastest round */
    double round_vertex;       /* per MIS vertex in the latest round */
} response;

/* One configuration's results. */
typedef struct config_result {
    int base, rough, ior;
    double albedo_err[MODE_COUNT], slice_err[MODE_COUNT];
    double mean_albedo[MODE_COUNT + 1]; /* fast off, on, stack: mean over MUS and RGB */
    double cost[MODE_COUNT + 1];        /* ns per MIS vertex: fast off, on, stack */
    double stack_plain;                 /* the stack's ns per eval + sample, no pdfs */
    double round_ratio;                 /* median over the rounds of the stack's vertex
                                           over fast (on)'s in the same round */
    double stack_albedo_se, stack_slice_noise;
} config_result;

/* The timing loops' direction pairs and uniform numbers. */
typedef struct pair_table {
    ref_vec wo[PAIR_COUNT], wi[PAIR_COUNT];
    float u[PAIR_COUNT][3];
} pair_table;

/* ---- blocks ---- */

static int block_from(const char *settings, mtl_block *b)
{
    mtl_error err = {{0}};
    if (ref_block_make(b, settings, &err)) {
        fprintf(stderr, "mtl_study: chart 2: %s: %s\n", settings, err.message);
        return -1;
    }
    return 0;
}

/* The fast car paint: base + clearcoat of roughness r and IOR eta, with both
 * compensations at `mode` (0 or 1). */
static int make_fast(const base_kind *base, double r, double eta, int mode, mtl_block *b)
{
    char s[640];
    snprintf(s, sizeof s,
             "%s;clearcoatFresnelMode=physical;clearcoatFaceColor=1;clearcoatIor=%.9g;"
             "clearcoatExtinctionCoeff=0;clearcoatRoughness=%.9g;clearcoatModelType=ggx;"
             "clearcoatThickness=0;specularEnergyCompensation=%d;clearcoatEnergyCompensation=%d",
             base->settings, eta, r, mode, mode);
    return block_from(s, b);
}

/* The stack's base: the base block, no clearcoat, compensated speculars. */
static int make_stack_base(const base_kind *base, mtl_block *b)
{
    char s[512];
    snprintf(s, sizeof s, "%s;specularEnergyCompensation=1", base->settings);
    return block_from(s, b);
}

/* ---- measurements ---- */

static ref_vec slice_dir(int k)
{
    double t = (-SLICE_THETA_MAX + 2.0 * SLICE_THETA_MAX * k / (SLICE_POINTS - 1)) * REF_PI / 180;
    return (ref_vec){sin(t), 0, cos(t)};
}

static ref_vec slice_wo(void)
{
    double t = SLICE_THETA_O * REF_PI / 180;
    return (ref_vec){-sin(t), 0, cos(t)};
}

static double slice_theta_deg(int k)
{
    return -SLICE_THETA_MAX + 2.0 * SLICE_THETA_MAX * k / (SLICE_POINTS - 1);
}

static void pair_table_fill(pair_table *t)
{
    ref_rng rng;
    ref_rng_seed(&rng, 77, 5);
    for (int i = 0; i < PAIR_COUNT; i++) {
        t->wo[i] = ref_dir(0.1 + 0.9 * ref_rng_next(&rng), 2 * REF_PI * ref_rng_next(&rng));
        t->wi[i] = ref_dir(0.05 + 0.95 * ref_rng_next(&rng), 2 * REF_PI * ref_rng_next(&rng));
        for (int k = 0; k < 3; k++) t->u[i][k] = fminf((float)ref_rng_next(&rng), 0.99999994f);
    }
}

static double cpu_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void keep_fastest(double *slot, double ns) { *slot = *slot > 0 ? fmin(*slot, ns) : ns; }

/* One round: ns per mtl_bsdf_eval and per mtl_bsdf_sample over the pair
 * table, into r where faster than its earlier rounds. The fast model's
 * vertex is the two calls. */
static void time_fast(const mtl_bsdf *b, const pair_table *t, long calls, response *r)
{
    volatile float sink = 0;
    mtl_vec3 wo[PAIR_COUNT], wi[PAIR_COUNT];
    for (int i = 0; i < PAIR_COUNT; i++) wo[i] = ref_to_mtl(t->wo[i]), wi[i] = ref_to_mtl(t->wi[i]);
    double t0 = cpu_seconds();
    for (long i = 0; i < calls; i++) {
        mtl_bsdf_eval_result e;
        mtl_bsdf_eval(b, wo[i % PAIR_COUNT], wi[i % PAIR_COUNT], &e);
        sink += e.value.r;
    }
    double t1 = cpu_seconds();
    for (long i = 0; i < calls; i++) {
        mtl_bsdf_sample_result s;
        if (mtl_bsdf_sample(b, wo[i % PAIR_COUNT], t->u[i % PAIR_COUNT], &s)) sink += s.pdf;
    }
    double t2 = cpu_seconds();
    (void)sink;
    keep_fastest(&r->ns_eval, 1e9 * (t1 - t0) / (double)calls);
    keep_fastest(&r->ns_sample, 1e9 * (t2 - t1) / (double)calls);
    keep_fastest(&r->ns_vertex, 1e9 * (t2 - t0) / (double)calls);
    r->round_vertex = 1e9 * (t2 - t0) / (double)calls;
}

/* One round: ns per ref_stack_eval (one f estimate), per ref_stack_sample
 * (one sampling walk) and per MIS vertex (both, with ref_stack_pdf at the
 * light's direction and at the walk's exit) over the pair table. */
static void time_stack(const ref_stack *s, const pair_table *t, long calls, response *r,
                       ref_rng *rng)
{
    volatile double sink = 0;
    double v[3];
    ref_stack_exit x;
    double t0 = cpu_seconds();
    for (long i = 0; i < calls; i++) {
        ref_stack_eval(s, t->wo[i % PAIR_COUNT], t->wi[i % PAIR_COUNT], rng, v);
        sink += v[0];
    }
    double t1 = cpu_seconds();
    for (long i = 0; i < calls; i++) {
        ref_stack_sample(s, t->wo[i % PAIR_COUNT], rng, &x);
        sink += x.weight[0];
    }
    double t2 = cpu_seconds();
    for (long i = 0; i < calls; i++) {
        ref_vec wo = t->wo[i % PAIR_COUNT], wi = t->wi[i % PAIR_COUNT];
        ref_stack_eval(s, wo, wi, rng, v);
        sink += v[0] + ref_stack_pdf(s, wo, wi, rng);
        ref_stack_sample(s, wo, rng, &x);
        sink += x.weight[0];
        if (x.ok && !x.delta) sink += ref_stack_pdf(s, wo, x.wi, rng);
    }
    double t3 = cpu_seconds();
    (void)sink;
    keep_fastest(&r->ns_eval, 1e9 * (t1 - t0) / (double)calls);
    keep_fastest(&r->ns_sample, 1e9 * (t2 - t1) / (double)calls);
    keep_fastest(&r->ns_vertex, 1e9 * (t3 - t2) / (double)calls);
    r->round_vertex = 1e9 * (t3 - t2) / (double)calls;
}

static void store_albedo(response *r, int i, const ref_estimate *e)
{
    for (int c = 0; c < 3; c++) r->albedo[i][c] = e->mean[c];
    r->albedo_se += (e->se[0] + e->se[1] + e->se[2]) / (3.0 * MU_COUNT);
}

/* Albedo and slice of the fast block, set up into *b (kept for timing). */
static void measure_fast(const mtl_block *blk, const counts *n, mtl_bsdf *b, response *r)
{
    mtl_shading_point sp = ref_shading_point();
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.tabulate = 1;
    memset(r, 0, sizeof *r);
    mtl_bsdf_setup(b, blk, &sp, &opt);
    for (int i = 0; i < MU_COUNT; i++) {
        ref_estimate e = ref_bsdf_albedo(b, ref_dir(MUS[i], REF_PI), n->fast_albedo, 2000 + i);
        store_albedo(r, i, &e);
    }
    for (int k = 0; k < SLICE_POINTS; k++) {
        ref_vec wi = slice_dir(k);
        ref_bsdf_eval(b, slice_wo(), wi, r->slice[k]);
        for (int c = 0; c < 3; c++) r->slice[k][c] *= wi.z;
    }
}

/* Albedo and slice of the stack. */
static void measure_stack(const ref_stack *s, const counts *n, response *r)
{
    memset(r, 0, sizeof *r);
    for (int i = 0; i < MU_COUNT; i++) {
        ref_estimate e = ref_stack_albedo(s, ref_dir(MUS[i], REF_PI), n->stack_albedo, 3000 + i);
        store_albedo(r, i, &e);
    }
    for (int k = 0; k < SLICE_POINTS; k++) {
        ref_vec wi = slice_dir(k);
        ref_estimate e = ref_stack_f(s, slice_wo(), wi, n->stack_slice, 5000 + k);
        for (int c = 0; c < 3; c++) {
            r->slice[k][c] = e.mean[c] * wi.z;
            r->slice_var[k][c] = e.se[c] * e.se[c] * wi.z * wi.z;
        }
    }
}

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The timing rounds of one configuration: fast off, fast on, stack; returns
 * the median over the rounds of the stack's vertex over fast (on)'s, the
 * two taken a few milliseconds apart (a clock change between rounds moves
 * both; the fastest rounds of each, kept in rs, may come from different
 * clocks). */
static double time_models(const mtl_bsdf fast[MODE_COUNT], const ref_stack *s, const counts *n,
                          const pair_table *t, response rs[MODE_COUNT + 1])
{
    ref_rng rng;
    double ratio[TIMING_ROUNDS];
    ref_rng_seed(&rng, 4242, 9);
    long fast_calls = (long)fmax(MIN_TIMING_CALLS, (double)n->fast_timing / TIMING_ROUNDS);
    long stack_calls = (long)fmax(MIN_TIMING_CALLS, (double)n->stack_timing / TIMING_ROUNDS);
    for (int round = 0; round < TIMING_ROUNDS; round++) {
        for (int m = 0; m < MODE_COUNT; m++) time_fast(&fast[m], t, fast_calls, &rs[m]);
        time_stack(s, t, stack_calls, &rs[MODE_COUNT], &rng);
        ratio[round] = rs[MODE_COUNT].round_vertex / rs[1].round_vertex;
    }
    qsort(ratio, TIMING_ROUNDS, sizeof ratio[0], compare_double);
    return ratio[TIMING_ROUNDS / 2];
}

static double albedo_error(const response *x, const response *ref)
{
    double s = 0;
    for (int i = 0; i < MU_COUNT; i++)
        for (int c = 0; c < 3; c++) s += fabs(x->albedo[i][c] - ref->albedo[i][c]);
    return s / (3.0 * MU_COUNT);
}

static double mean_albedo(const response *x)
{
    double s = 0;
    for (int i = 0; i < MU_COUNT; i++)
        for (int c = 0; c < 3; c++) s += x->albedo[i][c];
    return s / (3.0 * MU_COUNT);
}

/* Relative RMSE of x's slice against the stack's, its noise taken off. */
static double slice_error(const response *x, const response *ref)
{
    double d2 = 0, r2 = 0, v = 0;
    for (int k = 0; k < SLICE_POINTS; k++)
        for (int c = 0; c < 3; c++) {
            double d = x->slice[k][c] - ref->slice[k][c];
            d2 += d * d;
            r2 += ref->slice[k][c] * ref->slice[k][c];
            v += ref->slice_var[k][c];
        }
    r2 = fmax(r2 - v, 1e-30);
    return sqrt(fmax(0.0, d2 - v) / r2);
}

/* The stack's own slice noise relative to its RMS: the error floor. */
static double slice_noise(const response *ref)
{
    double r2 = 0, v = 0;
    for (int k = 0; k < SLICE_POINTS; k++)
        for (int c = 0; c < 3; c++) {
            r2 += ref->slice[k][c] * ref->slice[k][c];
            v += ref->slice_var[k][c];
        }
    return r2 > v ? sqrt(v / (r2 - v)) : 1;
}

/* ---- one configuration ---- */

/* Measure the fast model (off, on) and the stack for one base, coat
 * roughness and IOR into *res; the three responses into rs[0..2] (off, on,
 * stack). Returns 0 or -1. */
static int run_config(const config_result *which, const counts *n, const pair_table *t,
                      config_result *res, response rs[MODE_COUNT + 1])
{
    const base_kind *base = &bases[which->base];
    double r = COAT_ROUGHNESS[which->rough], eta = COAT_IOR[which->ior];
    mtl_block blk;
    static mtl_bsdf fast[MODE_COUNT]; /* 18 kB each: not on the stack */
    *res = *which;
    for (int m = 0; m < MODE_COUNT; m++) {
        if (make_fast(base, r, eta, m, &blk)) return -1;
        measure_fast(&blk, n, &fast[m], &rs[m]);
    }
    static ref_stack stack; /* large (two BSDFs and tables): not on the stack */
    ref_stack_params p = {.coat_alpha = r * r, .coat_eta = eta};
    if (make_stack_base(base, &blk) || ref_stack_init(&stack, &p, &blk)) {
        fprintf(stderr, "mtl_study: chart 2: cannot set the stack up (alpha %g, eta %g)\n",
                r * r, eta);
        return -1;
    }
    measure_stack(&stack, n, &rs[MODE_COUNT]);
    res->round_ratio = time_models(fast, &stack, n, t, rs);
    for (int m = 0; m <= MODE_COUNT; m++) {
        res->mean_albedo[m] = mean_albedo(&rs[m]);
        res->cost[m] = rs[m].ns_vertex;
    }
    res->stack_plain = rs[MODE_COUNT].ns_eval + rs[MODE_COUNT].ns_sample;
    for (int m = 0; m < MODE_COUNT; m++) {
        res->albedo_err[m] = albedo_error(&rs[m], &rs[MODE_COUNT]);
        res->slice_err[m] = slice_error(&rs[m], &rs[MODE_COUNT]);
    }
    res->stack_albedo_se = rs[MODE_COUNT].albedo_se;
    res->stack_slice_noise = slice_noise(&rs[MODE_COUNT]);
    return 0;
}

static void print_config(const config_result *c, const response rs[MODE_COUNT + 1])
{
    printf("  %-11s coat r %-4g (alpha %-6g) IOR %-3g | albedo err off %.4f on %.4f"
           " (stack SE %.4f) | slice err off %.3f on %.3f (floor %.3f) | mean A stack %.4f"
           " off %.4f on %.4f | ns fast off %.0f+%.0f on %.0f+%.0f stack %.0f+%.0f,"
           " MIS vertex %.0f, ratio in a round %.1fx\n",
           bases[c->base].label, COAT_ROUGHNESS[c->rough],
           COAT_ROUGHNESS[c->rough] * COAT_ROUGHNESS[c->rough], COAT_IOR[c->ior],
           c->albedo_err[0], c->albedo_err[1], c->stack_albedo_se, c->slice_err[0],
           c->slice_err[1], c->stack_slice_noise, c->mean_albedo[2], c->mean_albedo[0],
           c->mean_albedo[1], rs[0].ns_eval, rs[0].ns_sample, rs[1].ns_eval, rs[1].ns_sample,
           rs[2].ns_eval, rs[2].ns_sample, rs[2].ns_vertex, c->round_ratio);
    fflush(stdout);
}

/* ---- panels ---- */

enum {
    PANEL_ALBEDO_COST,
    PANEL_SLICE_COST,
    PANEL_ALBEDO_BASE0,
    PANEL_SLICE_BASE0 = PANEL_ALBEDO_BASE0 + BASE_COUNT,
    PANEL_CURVE_BASE0 = PANEL_SLICE_BASE0 + BASE_COUNT,
    PANEL_COUNT = PANEL_CURVE_BASE0 + BASE_COUNT
};

static void panel_labels(chart_panel *p, const char *title, const char *x, const char *y)
{
    snprintf(p->title, sizeof p->title, "%s", title);
    snprintf(p->xlabel, sizeof p->xlabel, "%s", x);
    snprintf(p->ylabel, sizeof p->ylabel, "%s", y);
}

/* Error against cost: per base and model, the means over its
 * configurations (one point each); the stack at its own noise level. */
static void fill_cost_panels(chart_panel *panels, const config_result *res)
{
    chart_panel *pa = &panels[PANEL_ALBEDO_COST], *ps = &panels[PANEL_SLICE_COST];
    panel_labels(pa, "albedo error vs cost (means over coats)",
                 "ns per sample (MIS vertex, one thread)", "mean |A - A_stack|");
    panel_labels(ps, "BRDF-slice error vs cost (means over coats)",
                 "ns per sample (MIS vertex, one thread)", "relative RMSE of f cos");
    pa->logx = pa->logy = ps->logx = ps->logy = 1;
    for (int b = 0; b < BASE_COUNT; b++)
        for (int m = 0; m <= MODE_COUNT; m++) {
            double cost = 0, ea = 0, es = 0, k = ROUGHNESS_COUNT * IOR_COUNT;
            for (int i = 0; i < CONFIG_COUNT; i++) {
                if (res[i].base != b) continue;
                cost += res[i].cost[m] / k;
                ea += (m < MODE_COUNT ? res[i].albedo_err[m] : res[i].stack_albedo_se) / k;
                es += (m < MODE_COUNT ? res[i].slice_err[m] : res[i].stack_slice_noise) / k;
            }
            char name[CHART_NAME_MAX];
            if (m < MODE_COUNT)
                snprintf(name, sizeof name, "fast %s, %s", mode_labels[m], bases[b].label);
            else snprintf(name, sizeof name, "stack (own noise), %s", bases[b].label);
            chart_add_point(chart_add_series(pa, name), cost, ea);
            chart_add_point(chart_add_series(ps, name), cost, es);
        }
}

/* The largest albedo and slice errors of model m (MODE_COUNT: the stack's
 * noise) over the configurations of base b, roughness r and IOR j (-1: any). */
static void largest_errors(const config_result *res, int b, int r, int m, int j, double *ya,
                           double *ys)
{
    *ya = *ys = 0;
    for (int i = 0; i < CONFIG_COUNT; i++) {
        const config_result *c = &res[i];
        if (c->base != b || c->rough != r || (j >= 0 && c->ior != j)) continue;
        *ya = fmax(*ya, m < MODE_COUNT ? c->albedo_err[m] : c->stack_albedo_se);
        *ys = fmax(*ys, m < MODE_COUNT ? c->slice_err[m] : c->stack_slice_noise);
    }
}

/* Per base: albedo and slice error against coat roughness, one series per
 * mode and IOR, and the stack's noise. */
static void fill_error_panels(chart_panel *panels, const config_result *res)
{
    for (int b = 0; b < BASE_COUNT; b++) {
        chart_panel *pa = &panels[PANEL_ALBEDO_BASE0 + b], *ps = &panels[PANEL_SLICE_BASE0 + b];
        char title[CHART_NAME_MAX];
        snprintf(title, sizeof title, "%s base: albedo error", bases[b].label);
        panel_labels(pa, title, "clearcoatRoughness r (alpha = r^2)", "mean |A - A_stack|");
        snprintf(title, sizeof title, "%s base: BRDF-slice error, theta_o 45", bases[b].label);
        panel_labels(ps, title, "clearcoatRoughness r (alpha = r^2)", "relative RMSE of f cos");
        pa->logy = ps->logy = 1;
        for (int m = 0; m <= MODE_COUNT; m++)
            for (int j = 0; j < (m < MODE_COUNT ? IOR_COUNT : 1); j++) {
                char name[CHART_NAME_MAX];
                if (m < MODE_COUNT)
                    snprintf(name, sizeof name, "%s, IOR %g", mode_labels[m], COAT_IOR[j]);
                else snprintf(name, sizeof name, "stack noise (max over IOR)");
                chart_series *sa = chart_add_series(pa, name), *ss = chart_add_series(ps, name);
                for (int r = 0; r < ROUGHNESS_COUNT; r++) {
                    double ya, ys;
                    largest_errors(res, b, r, m, m < MODE_COUNT ? j : -1, &ya, &ys);
                    chart_add_point(sa, COAT_ROUGHNESS[r], ya);
                    chart_add_point(ss, COAT_ROUGHNESS[r], ys);
                }
            }
    }
}

/* The slices of one configuration (grey: mean of the channels). */
static void fill_curve_panel(chart_panel *p, int base, const response rs[MODE_COUNT + 1])
{
    char title[CHART_NAME_MAX];
    snprintf(title, sizeof title, "%s base, coat r %g IOR %g: slice at theta_o 45",
             bases[base].label, COAT_ROUGHNESS[SHOWN_ROUGHNESS], COAT_IOR[SHOWN_IOR]);
    panel_labels(p, title, "theta_i in the plane of incidence, degrees", "f cos (grey)");
    p->logy = 1;
    static const char *const names[MODE_COUNT + 1] = {"fast, compensation off",
                                                      "fast, compensation on", "physical stack"};
    for (int m = 0; m <= MODE_COUNT; m++) {
        chart_series *s = chart_add_series(p, names[m]);
        for (int k = 0; k < SLICE_POINTS; k++)
            chart_add_point(s, slice_theta_deg(k),
                            (rs[m].slice[k][0] + rs[m].slice[k][1] + rs[m].slice[k][2]) / 3);
    }
}

/* ---- figures ---- */

/* Per base, the range over the coats of each model's mean albedo: whether
 * the fast model keeps, loses or creates energy where the stack does not. */
static void report_energy(const config_result *res)
{
    static const char *const names[MODE_COUNT + 1] = {"fast off", "fast on", "stack"};
    for (int b = 0; b < BASE_COUNT; b++) {
        printf("  mean albedo over mu and RGB, %s base:", bases[b].label);
        for (int m = 0; m <= MODE_COUNT; m++) {
            double lo = INFINITY, hi = -INFINITY;
            for (int i = 0; i < CONFIG_COUNT; i++)
                if (res[i].base == b)
                    lo = fmin(lo, res[i].mean_albedo[m]), hi = fmax(hi, res[i].mean_albedo[m]);
            printf(" %s %.4f..%.4f%s", names[m], lo, hi, m < MODE_COUNT ? ";" : "\n");
        }
    }
}

static void report(const config_result *res)
{
    double ea[MODE_COUNT] = {0}, es[MODE_COUNT] = {0}, worst[MODE_COUNT] = {0};
    double fast_ns[MODE_COUNT] = {0}, stack_ns = 0, min_ratio = INFINITY;
    double plain_ns = 0, min_plain = INFINITY;
    double round_mean = 0, round_min = INFINITY;
    int worst_at[MODE_COUNT] = {0};
    for (int i = 0; i < CONFIG_COUNT; i++) {
        for (int m = 0; m < MODE_COUNT; m++) {
            ea[m] += res[i].albedo_err[m] / CONFIG_COUNT;
            es[m] += res[i].slice_err[m] / CONFIG_COUNT;
            fast_ns[m] += res[i].cost[m] / CONFIG_COUNT;
            if (res[i].albedo_err[m] > worst[m]) worst[m] = res[i].albedo_err[m], worst_at[m] = i;
        }
        stack_ns += res[i].cost[MODE_COUNT] / CONFIG_COUNT;
        min_ratio = fmin(min_ratio, res[i].cost[MODE_COUNT] / res[i].cost[1]);
        plain_ns += res[i].stack_plain / CONFIG_COUNT;
        min_plain = fmin(min_plain, res[i].stack_plain / res[i].cost[1]);
        round_mean += res[i].round_ratio / CONFIG_COUNT;
        round_min = fmin(round_min, res[i].round_ratio);
    }
    for (int m = 0; m < MODE_COUNT; m++) {
        const config_result *w = &res[worst_at[m]];
        printf("  compensation %-3s: mean albedo error %.4f (%.2f %%), worst %.4f (%s, coat r %g"
               " IOR %g); mean slice rel. RMSE %.3f%s\n", mode_labels[m], ea[m], 100 * ea[m],
               worst[m], bases[w->base].label, COAT_ROUGHNESS[w->rough], COAT_IOR[w->ior], es[m],
               m == 1 ? (worst[m] <= TARGET_ALBEDO_ERROR ? "  [target 2 %: met]"
                                                         : "  [target 2 %: NOT met]") : "");
    }
    printf("  cost per sample (MIS vertex: fast eval + sample; stack eval + pdf + sample + pdf):"
           " fast off %.0f ns, on %.0f ns, stack %.0f ns; ratio stack/fast(on) %.1fx (smallest"
           " per configuration %.1fx)%s\n", fast_ns[0], fast_ns[1], stack_ns,
           stack_ns / fast_ns[1], min_ratio,
           min_ratio >= TARGET_COST_RATIO && round_min >= TARGET_COST_RATIO
               ? "  [target 10x: met]" : "  [target 10x: NOT met]");
    printf("  ratio within a round (median over %d rounds per configuration): mean %.1fx,"
           " smallest %.1fx\n", TIMING_ROUNDS, round_mean, round_min);
    printf("  the stack without its pdfs (eval + sample alone, no MIS): %.0f ns; ratio %.1fx"
           " (smallest per configuration %.1fx)\n", plain_ns, plain_ns / fast_ns[1],
           min_plain);
    report_energy(res);
}

static void set_counts(double effort, counts *n)
{
    n->fast_albedo = (long)fmax(MIN_ALBEDO_SAMPLES, FAST_ALBEDO_SAMPLES * effort);
    n->stack_albedo = (long)fmax(MIN_ALBEDO_SAMPLES, STACK_ALBEDO_WALKS * effort);
    n->stack_slice = (long)fmax(MIN_SLICE_ESTIMATES, STACK_SLICE_ESTIMATES * effort);
    n->fast_timing = (long)fmax(MIN_TIMING_CALLS, FAST_TIMING_CALLS * effort);
    n->stack_timing = (long)fmax(MIN_TIMING_CALLS, STACK_TIMING_CALLS * effort);
}

static int run_all(const counts *n, config_result *res, chart_panel *panels)
{
    static pair_table pairs;
    static response rs[MODE_COUNT + 1];
    pair_table_fill(&pairs);
    int i = 0;
    for (int b = 0; b < BASE_COUNT; b++)
        for (int r = 0; r < ROUGHNESS_COUNT; r++)
            for (int j = 0; j < IOR_COUNT; j++, i++) {
                config_result which = {.base = b, .rough = r, .ior = j};
                if (run_config(&which, n, &pairs, &res[i], rs)) return -1;
                print_config(&res[i], rs);
                if (r == SHOWN_ROUGHNESS && j == SHOWN_IOR)
                    fill_curve_panel(&panels[PANEL_CURVE_BASE0 + b], b, rs);
            }
    return 0;
}

int study_chart2(const study_options *o)
{
    static chart_panel panels[PANEL_COUNT];
    static config_result res[CONFIG_COUNT];
    counts n;
    set_counts(o->effort, &n);
    memset(panels, 0, sizeof panels);
    printf("  fast: %ld albedo samples per mu; stack: %ld albedo walks per mu, %ld f estimates"
           " per slice point; timing %ld fast / %ld stack calls\n", n.fast_albedo,
           n.stack_albedo, n.stack_slice, n.fast_timing, n.stack_timing);
    if (run_all(&n, res, panels)) return -1;
    report(res);
    fill_cost_panels(panels, res);
    fill_error_panels(panels, res);
    char path[4096];
    study_path(o, "chart2.svg", path, sizeof path);
    int rc = chart_write_svg(path, "Chart 2: car paint, fast model vs physical stack", panels,
                             PANEL_COUNT, 2);
    study_path(o, "chart2.csv", path, sizeof path);
    rc |= chart_write_csv(path, panels, PANEL_COUNT);
    if (rc) fprintf(stderr, "mtl_study: cannot write chart 2 into %s\n", o->out_dir);
    return rc ? -1 : 0;
}
