/*
 * tools/study/chart1.c - chart 1 of issue 5: the directional albedo E(mu) of
 * a white rough conductor, single scattering (specularEnergyCompensation 0)
 * and compensated (specularEnergyCompensation 1), for GGX and Beckmann and
 * alpha from 0.05 to 1 (specularRoughness r = sqrt(alpha): the runtime's
 * alpha is r^2).
 *
 * The lobe is the primary specular with Fresnel 1 (artistic mode, face and
 * edge colours 1) and no diffuse, so a lossless BSDF has E(mu) = 1 at every
 * mu: whatever is missing is the energy that single scattering loses (light
 * that hits a second microfacet), and whatever exceeds 1 is created. E is
 * measured through the public API only: the mean of f |cos| / pdf over the
 * BSDF's own samples, with its standard error. Nothing is
 * computed from the runtime's fit tables: the chart measures what
 * mtl_bsdf_sample returns.
 *
 * The samples' uniform numbers are randomised quasi-Monte Carlo (the R3
 * sequence of Roberts 2018, "The unreasonable effectiveness of quasirandom
 * sequences", Cranley-Patterson rotated by a random shift per replicate):
 * each replicate is an unbiased estimate of the same mean as plain Monte
 * Carlo (ref_bsdf_albedo), and the standard error comes from the spread of
 * REPLICATES independent replicates. Near grazing the per-sample standard
 * deviation of f |cos| / pdf is ~0.4; RQMC brings the standard error several
 * times below plain Monte Carlo's at the same count, which the 0.2 % target
 * needs.
 *
 * Figures: per NDF and mode, the worst |E - 1| over the alpha grid (all
 * alpha <= 1) and mu >= MU_STAT_MIN, where it is, and its standard error;
 * the target is 0.2 % with full compensation.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "chart.h"
#include "ref.h"
#include "study.h"

/* Samples per point before refinement (albedo_refined): the
 * single-scattering losses are large (up to 69 %), the compensated
 * deviations are to be told apart from 0.2 %. */
#define SINGLE_SAMPLES 50000
#define COMPENSATED_SAMPLES 100000
#define MIN_SAMPLES 2000
/* The figures cover mu >= MU_STAT_MIN (the target domain); the
 * curves go further toward grazing. */
#define MU_STAT_MIN 0.1
/* Standard error a point is refined to at effort 1 (a fifth of the 0.2 %
 * target; divided by sqrt(effort)), with up to REFINE_MAX times its sample
 * count; the pilot that predicts the count has 1 / PILOT_FRACTION of it. */
#define SE_GOAL 0.0004
#define REFINE_MAX 32
#define PILOT_FRACTION 4
/* Independent randomisations of the RQMC estimate (its standard error). */
#define REPLICATES 16
/* Largest float below 1: mtl_bsdf_sample takes u in [0, 1). */
#define FLOAT_BELOW_ONE 0.99999994f
#define NDF_COUNT 2
#define MODE_COUNT 2

static const double ALPHAS[] = {0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.85, 1.0};
#define ALPHA_COUNT ((int)(sizeof ALPHAS / sizeof ALPHAS[0]))
static const double MUS[] = {0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
#define MU_COUNT ((int)(sizeof MUS / sizeof MUS[0]))

static const char *const ndf_words[NDF_COUNT] = {"ggx", "beckmann"};
static const char *const ndf_labels[NDF_COUNT] = {"GGX", "Beckmann"};
static const char *const mode_labels[MODE_COUNT] = {"single scattering", "compensated"};

/* The worst |E - 1| of one NDF and mode over the figures' domain. */
typedef struct worst_case {
    double dev, e, se, alpha, mu;
    double se_max; /* largest standard error over the domain */
} worst_case;

/* The white conductor: alpha, NDF, compensation strength. Returns 0 or -1. */
static int make_conductor(double alpha, int ndf, int mode, mtl_block *b)
{
    char s[320];
    mtl_error err = {{0}};
    snprintf(s, sizeof s,
             "diffuseGain=0;specularFresnelMode=artistic;specularFaceColor=1;"
             "specularEdgeColor=1;specularRoughness=%.9g;specularModelType=%s;"
             "specularEnergyCompensation=%d", sqrt(alpha), ndf_words[ndf], mode);
    if (ref_block_make(b, s, &err)) {
        fprintf(stderr, "mtl_study: chart 1: %s: %s\n", s, err.message);
        return -1;
    }
    return 0;
}

/* Directional albedo at wo by RQMC (see the top of the file): n samples in
 * REPLICATES shifted R3 point sets; mean and standard error per channel
 * from the replicate means. A failed sample counts as 0. */
static ref_estimate albedo_rqmc(const mtl_bsdf *b, ref_vec wo, long n, uint64_t seed)
{
    /* R3: the real root g of x^4 = x + 1; steps 1/g, 1/g^2, 1/g^3. */
    static const double g = 1.22074408460575947536;
    const double step[3] = {1 / g, 1 / (g * g), 1 / (g * g * g)};
    long per = n / REPLICATES > 0 ? n / REPLICATES : 1;
    mtl_vec3 o = ref_to_mtl(wo);
    ref_accum acc = {0};
    ref_rng rng;
    ref_rng_seed(&rng, seed, 0xc1);
    for (int r = 0; r < REPLICATES; r++) {
        double shift[3], sum[3] = {0, 0, 0};
        for (int k = 0; k < 3; k++) shift[k] = ref_rng_next(&rng);
        for (long i = 0; i < per; i++) {
            float u[3];
            for (int k = 0; k < 3; k++) {
                double x = shift[k] + (double)(i + 1) * step[k];
                u[k] = fminf((float)(x - floor(x)), FLOAT_BELOW_ONE);
            }
            mtl_bsdf_sample_result sr;
            if (!mtl_bsdf_sample(b, o, u, &sr) || !(sr.pdf > 0)) continue;
            double w = fabs((double)sr.wi.z) / sr.pdf;
            sum[0] += sr.value.r * w, sum[1] += sr.value.g * w, sum[2] += sr.value.b * w;
        }
        for (int k = 0; k < 3; k++) sum[k] /= (double)per;
        ref_accum_add(&acc, sum);
    }
    return ref_accum_get(&acc);
}

/* The grey albedo (mean of the channels) and its standard error at wo. A
 * pilot of n / PILOT_FRACTION samples predicts the count that reaches
 * se_goal (SE falls as 1 / sqrt(count) or faster), clamped to [n,
 * REFINE_MAX n]; the result is a fresh estimate at that count, independent
 * of the pilot (keeping the pilot, or stopping when an estimate happens to
 * show a small SE, would favour underestimated errors). */
static void albedo_refined(const mtl_bsdf *b, ref_vec wo, long n, double se_goal, uint64_t seed,
                           double *E, double *se)
{
    ref_estimate e = albedo_rqmc(b, wo, n / PILOT_FRACTION, seed);
    double pilot_se = (e.se[0] + e.se[1] + e.se[2]) / 3;
    double want = (double)n / PILOT_FRACTION * (pilot_se / se_goal) * (pilot_se / se_goal);
    long m = (long)fmin(fmax(want, (double)n), (double)REFINE_MAX * (double)n);
    e = albedo_rqmc(b, wo, m, seed + 1);
    *E = (e.mean[0] + e.mean[1] + e.mean[2]) / 3;
    *se = (e.se[0] + e.se[1] + e.se[2]) / 3;
}

/* E(mu) of one block on the MUS grid (grey: the mean of the channels); the
 * worst case over mu >= MU_STAT_MIN is folded into *w. */
static void measure_curve(const mtl_block *blk, double alpha, long n, double se_goal,
                          uint64_t seed, chart_series *s, worst_case *w)
{
    mtl_bsdf b;
    mtl_shading_point sp = ref_shading_point();
    mtl_bsdf_setup(&b, blk, &sp, NULL);
    for (int i = 0; i < MU_COUNT; i++) {
        double E, se;
        albedo_refined(&b, ref_dir(MUS[i], 0.3), n, se_goal, seed + 1000u * (uint64_t)i, &E, &se);
        chart_add_point(s, MUS[i], E);
        if (MUS[i] < MU_STAT_MIN) continue;
        w->se_max = fmax(w->se_max, se);
        if (fabs(E - 1) > w->dev) {
            w->dev = fabs(E - 1);
            w->e = E, w->se = se, w->alpha = alpha, w->mu = MUS[i];
        }
    }
}

/* The worst |E - 1| per alpha and mode of one NDF, for the summary panel. */
static void worst_per_alpha(const chart_series *s, double out[ALPHA_COUNT])
{
    for (int a = 0; a < ALPHA_COUNT; a++) {
        out[a] = 0;
        for (int i = 0; i < s[a].n; i++)
            if (s[a].x[i] >= MU_STAT_MIN) out[a] = fmax(out[a], fabs(s[a].y[i] - 1));
    }
}

/* Curves of one NDF and mode into panel p, the worst case into *w. */
static int run_panel(int ndf, int mode, const long n[MODE_COUNT], double se_goal,
                     chart_panel *p, worst_case *w)
{
    memset(w, 0, sizeof *w);
    for (int a = 0; a < ALPHA_COUNT; a++) {
        char name[CHART_NAME_MAX];
        mtl_block blk;
        snprintf(name, sizeof name, "alpha %g", ALPHAS[a]);
        if (make_conductor(ALPHAS[a], ndf, mode, &blk)) return -1;
        measure_curve(&blk, ALPHAS[a], n[mode], se_goal, 100u * (uint64_t)(a + 1),
                      chart_add_series(p, name), w);
    }
    return 0;
}

static void print_table(chart_panel panels[NDF_COUNT * MODE_COUNT])
{
    double worst[NDF_COUNT * MODE_COUNT][ALPHA_COUNT];
    for (int k = 0; k < NDF_COUNT * MODE_COUNT; k++) worst_per_alpha(panels[k].series, worst[k]);
    printf("  worst |E - 1| over mu >= %.2g per alpha:\n"
           "    alpha   GGX single  GGX comp.   Beckmann single  Beckmann comp.\n", MU_STAT_MIN);
    for (int a = 0; a < ALPHA_COUNT; a++)
        printf("    %-6g  %-10.5f  %-10.5f  %-15.5f  %.5f\n", ALPHAS[a], worst[0][a], worst[1][a],
               worst[2][a], worst[3][a]);
}

static void print_worst(const worst_case w[NDF_COUNT * MODE_COUNT])
{
    for (int ndf = 0; ndf < NDF_COUNT; ndf++)
        for (int mode = 0; mode < MODE_COUNT; mode++) {
            const worst_case *c = &w[ndf * MODE_COUNT + mode];
            printf("  %-8s %-17s worst |E - 1| = %.5f (%.3f %%) at alpha %g, mu %g: E = %.5f"
                   " +- %.5f (1 SE, %.1f SE from 1; largest SE %.5f)%s\n", ndf_labels[ndf],
                   mode_labels[mode], c->dev, 100 * c->dev, c->alpha, c->mu, c->e, c->se,
                   c->se > 0 ? c->dev / c->se : 0, c->se_max,
                   mode == 1 ? (c->dev <= 0.002 ? "  [target 0.2 %: met]"
                                                : "  [target 0.2 %: NOT met]") : "");
        }
}

/* Panels 0..3: E(mu) per NDF and mode; panel 4: worst |E - 1| against alpha. */
static void fill_summary(chart_panel panels[NDF_COUNT * MODE_COUNT + 1])
{
    chart_panel *p = &panels[NDF_COUNT * MODE_COUNT];
    snprintf(p->title, sizeof p->title, "worst |E - 1| over mu >= %.2g", MU_STAT_MIN);
    snprintf(p->xlabel, sizeof p->xlabel, "alpha");
    snprintf(p->ylabel, sizeof p->ylabel, "max |E - 1|");
    p->logy = 1;
    for (int k = 0; k < NDF_COUNT * MODE_COUNT; k++) {
        char name[CHART_NAME_MAX];
        double worst[ALPHA_COUNT];
        snprintf(name, sizeof name, "%s %s", ndf_labels[k / MODE_COUNT],
                 mode_labels[k % MODE_COUNT]);
        chart_series *s = chart_add_series(p, name);
        worst_per_alpha(panels[k].series, worst);
        for (int a = 0; a < ALPHA_COUNT; a++) chart_add_point(s, ALPHAS[a], worst[a]);
    }
}

int study_chart1(const study_options *o)
{
    static chart_panel panels[NDF_COUNT * MODE_COUNT + 1];
    worst_case worst[NDF_COUNT * MODE_COUNT];
    long n[MODE_COUNT] = {(long)(SINGLE_SAMPLES * o->effort) + MIN_SAMPLES,
                          (long)(COMPENSATED_SAMPLES * o->effort) + MIN_SAMPLES};
    memset(panels, 0, sizeof panels);
    printf("  white conductor (artistic Fresnel 1, no diffuse), %ld (single) / %ld (compensated)"
           " samples per point\n", n[0], n[1]);
    for (int ndf = 0; ndf < NDF_COUNT; ndf++)
        for (int mode = 0; mode < MODE_COUNT; mode++) {
            chart_panel *p = &panels[ndf * MODE_COUNT + mode];
            snprintf(p->title, sizeof p->title, "%s, %s (specularEnergyCompensation %d)",
                     ndf_labels[ndf], mode_labels[mode], mode);
            snprintf(p->xlabel, sizeof p->xlabel, "mu = cos theta_o");
            snprintf(p->ylabel, sizeof p->ylabel, "directional albedo E(mu)");
            if (run_panel(ndf, mode, n, SE_GOAL / sqrt(o->effort), p,
                          &worst[ndf * MODE_COUNT + mode]))
                return -1;
        }
    print_table(panels);
    print_worst(worst);
    fill_summary(panels);
    char path[4096];
    study_path(o, "chart1.svg", path, sizeof path);
    int rc = chart_write_svg(path, "Chart 1: white rough conductor E(mu), Fresnel 1", panels,
                             NDF_COUNT * MODE_COUNT + 1, 2);
    study_path(o, "chart1.csv", path, sizeof path);
    rc |= chart_write_csv(path, panels, NDF_COUNT * MODE_COUNT + 1);
    if (rc) fprintf(stderr, "mtl_study: cannot write chart 1 into %s\n", o->out_dir);
    return rc ? -1 : 0;
}
