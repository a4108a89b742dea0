/*
 * tools/sss/sss_chart.c - cost against error of the subsurface models, with
 * the random walk of the physical medium as the reference (README.md here).
 *
 * Medium: isotropic, index-matched, sigma_t = 1, single-scattering albedo
 * alpha in {0.5, 0.8, 0.95, 0.99}, Lambertian entry at the origin of the flat
 * semi-infinite medium. Reference: REF_WALKS walks, the energy leaving in each
 * radial bin (bins in diffusion lengths L = 1/sqrt(3 sigma_a sigma_t)). Models:
 * Jensen, d'Eon and Burley given the reference's total A and dmfp = 1 (the
 * medium's mean free path, mtl/bssrdf.h), the artist-facing walk
 * (MTL_SSS_PATH_TRACED from the same A and dmfp, its own inversion), and the
 * walk of the physical medium itself (no bias, only noise). For the three
 * profiles the chart also finds the dmfp that would fit best (their shape
 * error apart from the dmfp convention).
 * Error: the L1 distance between a model's radial energy distribution and the
 * reference's, over A (the fraction of the energy put at the wrong radius,
 * in [0, 2]). Cost: CPU ns per sample (radius sample + profile + pdf; one walk).
 * An estimate from N samples has error = bias + noise; the chart plots the
 * mean error of N-sample estimates (REPLICATES of them) against N x ns.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "chart.h"
#include "sss_tool.h"

#define REF_WALKS 2000000L
#define REPLICATES 48
#define NBIN 26
#define NALPHA 4
#define NMODEL 5

static const double alphas[NALPHA] = {0.5, 0.8, 0.95, 0.99};
static const char *model_names[NMODEL] = {"Jensen dipole", "d'Eon better dipole", "Burley",
                                          "walk, artist inputs", "walk, physical medium"};

/* Bin k of NBIN: [0, 0.02 L), 24 log bins to 20 L, [20 L, inf); ld = L here. */
static int bin_of(double r, double ld)
{
    double x = r / ld;
    if (x < 0.02) return 0;
    if (x >= 20) return NBIN - 1;
    int k = 1 + (int)((NBIN - 2) * log(x / 0.02) / log(1000.0));
    return k < NBIN - 1 ? k : NBIN - 2;
}
static double bin_lo(int k, double ld)
{
    return k == 0 ? 0 : ld * 0.02 * pow(1000.0, (k - 1) / (double)(NBIN - 2));
}

typedef struct walker {
    sss_rng rng;
    mtl_bssrdf_walk_ops ops;
} walker;

static void walker_init(walker *w, uint64_t seed)
{
    sss_rng_seed(&w->rng, seed, 11);
    mtl_bssrdf_walk_ops ops = {sss_plane_intersect, sss_rng_float, &w->rng, 0};
    w->ops = ops;
}

/* One walk: the exit radius and weight (0 when absorbed). */
static double walk_once(const mtl_bssrdf *b, walker *w, double *radius)
{
    mtl_vec3 up = {0, 0, 1}, o = {0, 0, 0};
    mtl_vec3 d = mtl_bssrdf_entry_direction(up, sss_rng_float(&w->rng), sss_rng_float(&w->rng));
    mtl_bssrdf_walk_result r;
    if (!mtl_bssrdf_walk(b, &w->ops, o, d, &r))
        return 0;
    *radius = hypot(r.position.x, r.position.y);
    return r.weight.r;
}

/* One sample of a diffusion model: the radius with weight A (exact sampling:
 * profile / pdf = A); the profile and pdf are evaluated as a renderer would. */
static double profile_once(const mtl_bssrdf *b, sss_rng *rng, double *radius, double *sink)
{
    float r = mtl_bssrdf_sample_radius(b, 0, sss_rng_float(rng));
    float pdf = mtl_bssrdf_radius_pdf(b, 0, r);
    float R = mtl_bssrdf_profile(b, r).r;
    *sink += R;
    *radius = r;
    return pdf > 0 ? 2 * 3.14159265358979 * r * R / pdf : 0;
}

/* Histogram estimate of n samples of model m into h (energy per bin). */
static void estimate(const mtl_bssrdf *b, int walk, long n, uint64_t seed, double ld, double h[NBIN])
{
    memset(h, 0, NBIN * sizeof *h);
    walker w;
    walker_init(&w, seed);
    double sink = 0, r = 0;
    for (long i = 0; i < n; i++) {
        double v = walk ? walk_once(b, &w, &r) : profile_once(b, &w.rng, &r, &sink);
        if (v > 0) h[bin_of(r, ld)] += v / n;
    }
}

static double l1_error(const double a[NBIN], const double ref[NBIN], double A)
{
    double e = 0;
    for (int k = 0; k < NBIN; k++) e += fabs(a[k] - ref[k]);
    return e / A;
}

/* Energy per bin of a diffusion model without noise: its radial pdf times A,
 * integrated by 8-point Gauss-Legendre on 16 panels per bin (the last bin is
 * one minus the others). */
static void profile_bins(const mtl_bssrdf *b, double ld, double A, double h[NBIN])
{
    static const double x[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                0.9602898564975363};
    static const double w[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                0.1012285362903763};
    double inside = 0;
    for (int k = 0; k < NBIN - 1; k++) {
        double lo = bin_lo(k, ld), hi = bin_lo(k + 1, ld), sum = 0;
        for (int p = 0; p < 16; p++) {
            double a = lo + (hi - lo) * p / 16, c = lo + (hi - lo) * (p + 1) / 16;
            double m = 0.5 * (a + c), hw = 0.5 * (c - a);
            for (int i = 0; i < 4; i++)
                sum += w[i] * hw * (mtl_bssrdf_radius_pdf(b, 0, (float)(m - hw * x[i])) +
                                    mtl_bssrdf_radius_pdf(b, 0, (float)(m + hw * x[i])));
        }
        h[k] = A * sum;
        inside += sum;
    }
    h[NBIN - 1] = A * fmax(0, 1 - inside);
}

/* Bias of diffusion model m at dmfp `dmfp` * f (bins in units of L). */
static double profile_bias(int m, double A, double dmfp, double f, const double ref[NBIN], double L)
{
    mtl_bssrdf_params p = {.model = m, .albedo = {(float)A, 0, 0}, .dmfp = {(float)(dmfp * f), 0, 0},
                           .gain = 1, .ior = 1};
    mtl_bssrdf b;
    mtl_bssrdf_setup(&b, &p, 0);
    double h[NBIN];
    profile_bins(&b, L, A, h);
    return l1_error(h, ref, A);
}

/* The dmfp factor f in [1/8, 8] that minimises model m's bias: a scan in
 * log f (97 points) refined by golden-section search. */
static double best_factor(int m, double A, double ld, const double ref[NBIN], double L)
{
    double best = 1, be = 1e30;
    for (int i = 0; i <= 96; i++) {
        double f = pow(2.0, -3 + 6.0 * i / 96), e = profile_bias(m, A, ld, f, ref, L);
        if (e < be) be = e, best = f;
    }
    double a = log(best) - log(2.0) / 16, c = log(best) + log(2.0) / 16, g = 0.6180339887498949;
    for (int i = 0; i < 30; i++) {
        double x1 = c - g * (c - a), x2 = a + g * (c - a);
        if (profile_bias(m, A, ld, exp(x1), ref, L) < profile_bias(m, A, ld, exp(x2), ref, L)) c = x2;
        else a = x1;
    }
    return exp(0.5 * (a + c));
}

/* ns per sample of model b, the least of 3 timings of n samples. */
static double ns_per_sample(const mtl_bssrdf *b, int walk, long n)
{
    double best = 1e30, h[NBIN];
    for (int t = 0; t < 3; t++) {
        double t0 = sss_cpu_seconds();
        estimate(b, walk, n, 5 + t, 1, h);
        best = fmin(best, (sss_cpu_seconds() - t0) / n * 1e9);
    }
    return best;
}

typedef struct alpha_run {
    double A, ld, dmfp, ref[NBIN], ref_noise, bias[NMODEL], ns[NMODEL], alpha_model[NMODEL];
    double best_f[3], best_bias[3], setup_ns[4];
    mtl_bssrdf b[NMODEL];
} alpha_run;

static volatile double setup_sink; /* keeps the timed set-ups from being optimised away */

/* ns per mtl_bssrdf_setup of model m with three channels (the least of 3 runs). */
static double setup_cost(int m, double A, double dmfp)
{
    mtl_bssrdf_params p = {.model = m, .albedo = {(float)A, (float)(0.9 * A), (float)(0.8 * A)},
                           .dmfp = {(float)dmfp, (float)(0.5 * dmfp), (float)(0.25 * dmfp)},
                           .gain = 1, .ior = 1.4f};
    double best = 1e30, sink = 0;
    for (int t = 0; t < 3; t++) {
        double t0 = sss_cpu_seconds();
        for (int i = 0; i < 2000; i++) {
            mtl_bssrdf b;
            p.albedo.r = (float)(A * (1 - 1e-4 * i)); /* defeat any hoisting */
            mtl_bssrdf_setup(&b, &p, 0);
            sink += b.rmax;
        }
        best = fmin(best, (sss_cpu_seconds() - t0) / 2000 * 1e9);
    }
    setup_sink += sink;
    return best;
}

static void setup_models(alpha_run *a, double alpha)
{
    for (int m = 0; m < 4; m++)
        a->setup_ns[m] = setup_cost(m, a->A, a->dmfp);
    for (int m = 0; m < 3 + 1; m++) {
        mtl_bssrdf_params p = {.model = m, .albedo = {(float)a->A, 0, 0}, .dmfp = {(float)a->dmfp, 0, 0},
                               .gain = 1, .ior = 1};
        mtl_bssrdf_setup(&a->b[m], &p, 0);
        a->alpha_model[m] = a->b[m].ch[0].single_albedo;
    }
    float st[3] = {1, 0, 0}, al[3] = {(float)alpha, 0, 0};
    mtl_bssrdf_setup_medium(&a->b[4], st, al, 0, 0);
    a->alpha_model[4] = alpha;
}

static void run_alpha(alpha_run *a, double alpha, const sss_options *o, chart_panel *panel,
                      chart_panel *profile_panel)
{
    float st[3] = {1, 0, 0}, al[3] = {(float)alpha, 0, 0};
    mtl_bssrdf phys;
    mtl_bssrdf_setup_medium(&phys, st, al, 0, 0);
    a->ld = 1 / sqrt(3 * (1 - alpha));
    a->dmfp = 1;
    long nref = (long)(REF_WALKS * o->effort);
    double half[2][NBIN];
    for (int s = 0; s < 2; s++) estimate(&phys, 1, nref / 2, 1000 + s, a->ld, half[s]);
    a->A = 0;
    for (int k = 0; k < NBIN; k++) {
        a->ref[k] = 0.5 * (half[0][k] + half[1][k]);
        a->A += a->ref[k];
    }
    a->ref_noise = l1_error(half[0], half[1], a->A) / 2; /* the two halves' distance / 2 */
    setup_models(a, alpha);
    long ntime = (long)(200000 * o->effort) + 1000;
    for (int m = 0; m < NMODEL; m++) {
        int walk = m >= 3;
        a->ns[m] = ns_per_sample(&a->b[m], walk, walk ? ntime / 10 : ntime);
        double h[NBIN];
        if (walk) {
            estimate(&a->b[m], walk, nref / 2, 777 + m, a->ld, h);
            a->bias[m] = l1_error(h, a->ref, a->A);
        } else {
            a->bias[m] = profile_bias(m, a->A, a->dmfp, 1, a->ref, a->ld);
            a->best_f[m] = best_factor(m, a->A, a->dmfp, a->ref, a->ld);
            a->best_bias[m] = profile_bias(m, a->A, a->dmfp, a->best_f[m], a->ref, a->ld);
        }
        chart_series *s = chart_add_series(panel, model_names[m]);
        for (long n = 1; n <= 4096; n *= 4) {
            double e = 0;
            for (int r = 0; r < REPLICATES; r++) {
                estimate(&a->b[m], walk, n, 31 * n + r + 100 * m, a->ld, h);
                e += l1_error(h, a->ref, a->A) / REPLICATES;
            }
            chart_add_point(s, n * a->ns[m], e);
        }
        if (profile_panel) {
            chart_series *ps = chart_add_series(profile_panel, model_names[m]);
            double hh[NBIN];
            estimate(&a->b[m], walk, walk ? nref / 2 : nref, 4242 + m, a->ld, hh);
            for (int k = 1; k < NBIN - 1; k++)
                chart_add_point(ps, bin_lo(k, a->ld) / a->ld * sqrt(pow(1000.0, 1.0 / (NBIN - 2))),
                                hh[k] / a->A);
        }
    }
}

int sss_chart_write(const char *out_dir, const sss_options *o)
{
    static chart_panel panels[NALPHA + 1];
    static alpha_run runs[NALPHA];
    memset(panels, 0, sizeof panels);
    chart_panel *pp = &panels[NALPHA];
    snprintf(pp->title, sizeof pp->title, "radial energy per bin / A, alpha 0.95");
    snprintf(pp->xlabel, sizeof pp->xlabel, "r / L, L the diffusion length (bin centre)");
    snprintf(pp->ylabel, sizeof pp->ylabel, "fraction of A in bin");
    pp->logx = pp->logy = 1;
    printf("mtl_sss chart: isotropic index-matched medium, sigma_t = 1, Lambertian entry; reference "
           "%ld walks per albedo (effort %g)\n", (long)(REF_WALKS * o->effort), o->effort);
    for (int i = 0; i < NALPHA; i++) {
        chart_panel *p = &panels[i];
        snprintf(p->title, sizeof p->title, "alpha %.2f: profile error against cost", alphas[i]);
        snprintf(p->xlabel, sizeof p->xlabel, "CPU ns per estimate (N samples x ns, N = 1..4096)");
        snprintf(p->ylabel, sizeof p->ylabel, "L1 radial energy error / A");
        p->logx = p->logy = 1;
        run_alpha(&runs[i], alphas[i], o, p, i == 2 ? pp : NULL);
        alpha_run *a = &runs[i];
        printf("\nalpha %.2f: reference A = %.4f, diffusion length L = %.3f mfp, reference noise (L1/A) %.4f\n",
               alphas[i], a->A, a->ld, a->ref_noise);
        printf("  %-24s %10s %10s %12s %14s %22s\n", "model", "setup ns", "ns/sample", "bias L1/A",
               "inverted alpha", "best dmfp factor: bias");
        for (int m = 0; m < NMODEL; m++) {
            printf("  %-24s %10.0f %10.1f %12.4f %14.5f", model_names[m], m < 4 ? a->setup_ns[m] : 0,
                   a->ns[m], a->bias[m], a->alpha_model[m]);
            if (m < 3) printf("       x%.3f: %.4f", a->best_f[m], a->best_bias[m]);
            printf("\n");
        }
    }
    char svg[4096], csv[4096];
    snprintf(svg, sizeof svg, "%s/subsurface.svg", out_dir);
    snprintf(csv, sizeof csv, "%s/subsurface.csv", out_dir);
    if (chart_write_svg(svg, "Subsurface: cost against error, random walk of the medium as reference",
                        panels, NALPHA + 1, 2) != 0 ||
        chart_write_csv(csv, panels, NALPHA + 1) != 0) {
        fprintf(stderr, "mtl_sss: cannot write %s or %s\n", svg, csv);
        return -1;
    }
    printf("\nwrote %s and %s\n", svg, csv);
    return 0;
}
