/*
 * tools/hair/mtl_hair_groom.c - the perceived colour of the preview's groom
 * (groom.h, docs/hair.md "Perceived colour").
 *
 * mtl_hair_groom [measure] OPTIONS: for a set of requested colours with
 * hairColorSource volume, prints requested against obtained per channel under
 * the white furnace, the studio (interior) or the sky (exterior), and the
 * largest and RMS difference. --source slab asks the slab inversion
 * (mtl_hair_sigma_a_from_slab_color) instead, as absorption.
 *
 * mtl_hair_groom fit OPTIONS: the fit of hairColorSource volume's inversion
 * (mtl_hair_sigma_a_from_color, runtime/src/hair/hair_invert.c). For each
 * azimuthal roughness b of FIT_BETAS and each absorption of FIT_SIGMAS
 * (defaults of mtl_hair_params otherwise: beta_m 0.3, eta 1.55, tilt 2,
 * glints 0.5, Zinke residual, full compensation) it measures the groom's
 * perceived colour C in the furnace (three absorptions a render, one per
 * channel), then fits per b the forward map
 *   x = ln(-ln C) = k0 + k1 u + k2 u^2 + k3 u^3,   u = ln sigma_a
 * by least squares weighted by 1 / sd(x)^2, sd(x) = sd(C) / (C |ln C|) (so
 * the fit minimises the chi-square of the colours). It prints the
 * coefficients as the C table for hair_invert.c, the colour error of the fit
 * at every point, its largest and RMS value, the chi-square, the smallest
 * slope dx/du of each curve (the inversion needs it positive), and the
 * error of linear interpolation in b (each inner curve predicted from its
 * two neighbours, at twice the grid's spacing: a bound on the runtime's
 * interpolation between curves).
 *
 * Options: [--light furnace|studio|sky] [--size N] [--spp N] [--batches K]
 *          [--seed S] [--beta-n B] [--threads T] [--source volume|slab] [--disc D]
 * (defaults furnace, 48, 64, 8, 1, 0.3, 2, volume, every pixel; fit: --spp 512
 * advised). --disc D measures over the pixels of a centred disc D of the
 * image across only (the Figure 14 grid prints D = 0.2): not the definition,
 * a look at how the colour varies over the ball.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "solve.h"
#include "groom.h"

typedef struct request {
    const char *name;
    float rgb[3];
} request;

static const request requests[] = {
    {"grey 0.1", {0.1f, 0.1f, 0.1f}},   {"grey 0.3", {0.3f, 0.3f, 0.3f}},
    {"grey 0.5", {0.5f, 0.5f, 0.5f}},   {"grey 0.7", {0.7f, 0.7f, 0.7f}},
    {"grey 0.9", {0.9f, 0.9f, 0.9f}},   {"blond", {0.80f, 0.60f, 0.34f}},
    {"brown", {0.30f, 0.17f, 0.09f}},   {"red", {0.55f, 0.17f, 0.07f}},
    {"black", {0.05f, 0.04f, 0.035f}},  {"ash blue", {0.35f, 0.45f, 0.6f}},
};
#define REQUESTS (sizeof requests / sizeof requests[0])

#define FIT_NB 9
#define FIT_NS 12
#define FIT_NK 4
static const double FIT_BETAS[FIT_NB] = {0.1, 0.2, 0.3, 0.45, 0.6, 0.7, 0.8, 0.9, 1.0};
/* Absorptions per unit radius: perceived colours from about 0.99 to 0.02. */
static const double FIT_SIGMAS[FIT_NS] = {0.0007, 0.002, 0.005, 0.01, 0.02, 0.035,
                                          0.06,   0.1,   0.18,  0.35, 0.8,  2};

/* x(u) of a fitted curve and its slope. */
static double curve(const double k[FIT_NK], double u, double *slope)
{
    if (slope) *slope = k[1] + u * (2 * k[2] + 3 * k[3] * u);
    return k[0] + u * (k[1] + u * (k[2] + u * k[3]));
}

/* The weighted least-squares cubic through the points (u, C, sd C) of one b. */
static int fit_curve(const double *sigma, const double *c, const double *e, int n,
                     double k[FIT_NK])
{
    double a[FIT_NK][FIT_NK] = {{0}}, y[FIT_NK] = {0};
    for (int i = 0; i < n; i++) {
        double u = log(sigma[i]), x = log(-log(c[i])), sd = e[i] / (c[i] * fabs(log(c[i])));
        double w = 1 / (sd * sd + 1e-8), f[FIT_NK] = {1, u, u * u, u * u * u};
        for (int r = 0; r < FIT_NK; r++) {
            y[r] += w * f[r] * x;
            for (int q = 0; q < FIT_NK; q++) a[r][q] += w * f[r] * f[q];
        }
    }
    return hair_fit_solve(FIT_NK, &a[0][0], y, k);
}

/* The fit's measurements and coefficients. */
typedef struct fit_data {
    double sigma[FIT_NS];          /* FIT_SIGMAS as the renderer's floats see them */
    double c[FIT_NB][FIT_NS], e[FIT_NB][FIT_NS]; /* perceived colour and its error */
    double k[FIT_NB][FIT_NK];      /* the fitted curves */
} fit_data;

/* Render every point of the grid in the furnace: three absorptions a render. */
static int fit_measure(const groom_setup *g, fit_data *d)
{
    for (int s = 0; s < FIT_NS; s++) d->sigma[s] = (double)(float)FIT_SIGMAS[s];
    for (int b = 0; b < FIT_NB; b++)
        for (int s = 0; s < FIT_NS; s += 3) {
            mtl_hair_params p;
            mtl_hair_params_default(&p);
            p.color_source = MTL_HAIR_COLOR_ABSORPTION;
            p.roughness_azimuthal = (float)FIT_BETAS[b];
            p.sigma_a = (mtl_rgb){(float)FIT_SIGMAS[s], (float)FIT_SIGMAS[s + 1],
                                  (float)FIT_SIGMAS[s + 2]};
            groom_setup gs = *g;
            gs.light = GROOM_FURNACE;
            gs.seed = g->seed + 97 * (uint64_t)(b * FIT_NS + s);
            mtl_error err = {{0}};
            if (groom_fibre_radiance(&p, &gs, &d->c[b][s], &d->e[b][s], NULL, &err) != 0) {
                fprintf(stderr, "mtl_hair_groom: %s\n", err.message);
                return -1;
            }
            fprintf(stderr, "b %.2f sigma %.4f %.4f %.4f: C %.4f %.4f %.4f (+- %.4f %.4f %.4f)\n",
                    FIT_BETAS[b], FIT_SIGMAS[s], FIT_SIGMAS[s + 1], FIT_SIGMAS[s + 2],
                    d->c[b][s], d->c[b][s + 1], d->c[b][s + 2], d->e[b][s], d->e[b][s + 1],
                    d->e[b][s + 2]);
        }
    return 0;
}

/* Every point's colour error, their largest and RMS value, the chi-square
 * and the smallest slope of the curves over the fitted range. */
static void fit_report_points(const fit_data *d)
{
    printf("  b      sigma_a   C (sim)   +-       C fit     dC\n");
    double worst = 0, sq = 0, chi2 = 0, min_slope = 1e30;
    for (int b = 0; b < FIT_NB; b++) {
        for (int s = 0; s < FIT_NS; s++) {
            double cf = exp(-exp(curve(d->k[b], log(d->sigma[s]), NULL))), dc = cf - d->c[b][s];
            worst = fmax(worst, fabs(dc)), sq += dc * dc, chi2 += pow(dc / d->e[b][s], 2);
            printf("  %.2f  %8.5f  %.5f  %.5f  %.5f  %+.5f\n", FIT_BETAS[b], d->sigma[s],
                   d->c[b][s], d->e[b][s], cf, dc);
        }
        for (double u = log(d->sigma[0]); u <= log(d->sigma[FIT_NS - 1]) + 1e-9; u += 0.01) {
            double sl;
            (void)curve(d->k[b], u, &sl);
            min_slope = fmin(min_slope, sl);
        }
    }
    int n = FIT_NB * FIT_NS;
    printf("colour error of the fit over %d points: max %.4f, RMS %.4f; chi-square %.1f for %d "
           "degrees of freedom; smallest slope dx/du %.3f\n", n, worst, sqrt(sq / n), chi2,
           n - FIT_NB * FIT_NK, min_slope);
}

/* Each inner curve predicted from its two neighbours, linearly in b. */
static void fit_report_interpolation(const fit_data *d)
{
    double worst = 0;
    for (int b = 1; b + 1 < FIT_NB; b++) {
        double f = (FIT_BETAS[b] - FIT_BETAS[b - 1]) / (FIT_BETAS[b + 1] - FIT_BETAS[b - 1]);
        for (int s = 0; s < FIT_NS; s++) {
            double u = log(d->sigma[s]);
            double x = (1 - f) * curve(d->k[b - 1], u, NULL) + f * curve(d->k[b + 1], u, NULL);
            worst = fmax(worst, fabs(exp(-exp(x)) - d->c[b][s]));
        }
    }
    printf("interpolation in b at twice the grid spacing (each inner curve from its "
           "neighbours): max colour error %.4f\n", worst);
}

static int run_fit(const groom_setup *g)
{
    static fit_data d;
    clock_t t0 = clock();
    if (fit_measure(g, &d) != 0) return 1;
    for (int b = 0; b < FIT_NB; b++)
        if (!fit_curve(d.sigma, d.c[b], d.e[b], FIT_NS, d.k[b])) {
            fprintf(stderr, "mtl_hair_groom: the least-squares system is singular\n");
            return 1;
        }
    printf("mtl_hair_groom fit --size %u --spp %u --batches %u --seed %llu (%.0f s CPU)\n",
           g->size, g->spp, g->batches, (unsigned long long)g->seed,
           (double)(clock() - t0) / CLOCKS_PER_SEC);
    printf("x = ln(-ln C) = k0 + k1 u + k2 u^2 + k3 u^3, u = ln sigma_a; per beta_n:\n");
    for (int b = 0; b < FIT_NB; b++)
        printf("    {%.5f, %.5f, %.5f, %.6f}, /* beta_n %.2f */\n", d.k[b][0], d.k[b][1],
               d.k[b][2], d.k[b][3], FIT_BETAS[b]);
    fit_report_points(&d);
    fit_report_interpolation(&d);
    return 0;
}

static int parse_u32(const char *s, uint32_t lo, uint32_t hi, uint32_t *out)
{
    char *end = NULL;
    unsigned long v = strtoul(s, &end, 10);
    if (!end || *end || v < lo || v > hi) return -1;
    *out = (uint32_t)v;
    return 0;
}

static int usage(void)
{
    fprintf(stderr, "usage: mtl_hair_groom [measure|fit] [--light furnace|studio|sky] [--size N] "
                    "[--spp N] "
                    "[--batches K] [--seed S] [--beta-n B] [--threads T] [--source volume|slab] "
                    "[--disc D]\n");
    return 2;
}

/* The command line. */
typedef struct options {
    groom_setup g;
    float beta_n;
    int slab, fit;
} options;

/* Parse one option `a` with value v into *o; -1 when it is not valid. */
static int parse_option(const char *a, const char *v, options *o)
{
    char *end = NULL;
    if (!strcmp(a, "--light")) {
        if (!strcmp(v, "furnace")) o->g.light = GROOM_FURNACE;
        else if (!strcmp(v, "studio")) o->g.light = GROOM_STUDIO;
        else if (!strcmp(v, "sky")) o->g.light = GROOM_SKY;
        else return -1;
        return 0;
    }
    if (!strcmp(a, "--size")) return parse_u32(v, 8, 4096, &o->g.size);
    if (!strcmp(a, "--spp")) return parse_u32(v, 2, 1u << 20, &o->g.spp);
    if (!strcmp(a, "--batches")) return parse_u32(v, 2, 1024, &o->g.batches);
    if (!strcmp(a, "--threads")) return parse_u32(v, 1, 64, &o->g.threads);
    if (!strcmp(a, "--seed")) {
        uint32_t s;
        if (parse_u32(v, 0, 0xffffffffu, &s)) return -1;
        o->g.seed = s;
        return 0;
    }
    if (!strcmp(a, "--beta-n")) {
        o->beta_n = strtof(v, &end);
        return end && !*end && o->beta_n >= 0.01f && o->beta_n <= 1 ? 0 : -1;
    }
    if (!strcmp(a, "--disc")) {
        o->g.disc = strtod(v, &end);
        return end && !*end && o->g.disc > 0 && o->g.disc <= 1.5 ? 0 : -1;
    }
    if (!strcmp(a, "--source") && (!strcmp(v, "volume") || !strcmp(v, "slab"))) {
        o->slab = !strcmp(v, "slab");
        return 0;
    }
    return -1;
}

static int parse_args(int argc, char **argv, options *o)
{
    groom_setup g = {GROOM_FURNACE, 48, 64, 8, 64, 1, 2, 0};
    o->g = g, o->beta_n = 0.3f, o->slab = 0, o->fit = 0;
    int first = 1;
    if (argc > 1 && !strcmp(argv[1], "fit")) o->fit = 1, first = 2;
    else if (argc > 1 && !strcmp(argv[1], "measure")) first = 2;
    for (int i = first; i < argc; i += 2)
        if (i + 1 >= argc || parse_option(argv[i], argv[i + 1], o) != 0) {
            fprintf(stderr, "mtl_hair_groom: '%s' %s\n", argv[i],
                    i + 1 >= argc ? "has no value"
                                  : "is not an option or its value is out of range");
            return -1;
        }
    if (o->g.spp < o->g.batches) {
        fprintf(stderr, "mtl_hair_groom: --spp %u is fewer than --batches %u\n", o->g.spp,
                o->g.batches);
        return -1;
    }
    return 0;
}

/* The mean fibre radiance of the white groom under o's light (1 in the
 * furnace, by the definition of groom.h). */
static int white_groom(const options *o, double white[3], double white_e[3])
{
    for (int k = 0; k < 3; k++) white[k] = 1, white_e[k] = 0;
    if (o->g.light == GROOM_FURNACE) return 0;
    mtl_hair_params w;
    mtl_hair_params_default(&w);
    w.roughness_azimuthal = o->beta_n;
    w.color_source = MTL_HAIR_COLOR_ABSORPTION;
    w.sigma_a = (mtl_rgb){0, 0, 0};
    mtl_error err = {{0}};
    if (groom_fibre_radiance(&w, &o->g, white, white_e, NULL, &err) != 0) {
        fprintf(stderr, "mtl_hair_groom: %s\n", err.message);
        return -1;
    }
    printf("white groom's mean fibre radiance under this light: %.4f %.4f %.4f (+- %.4f %.4f "
           "%.4f)\n", white[0], white[1], white[2], white_e[0], white_e[1], white_e[2]);
    return 0;
}

/* The perceived colour of request r: c and its error e. */
static int measure_request(const options *o, const request *r, const double white[3],
                           const double white_e[3], double c[3], double e[3])
{
    mtl_hair_params p;
    mtl_hair_params_default(&p);
    p.roughness_azimuthal = o->beta_n;
    p.color = (mtl_rgb){r->rgb[0], r->rgb[1], r->rgb[2]};
    p.color_source = MTL_HAIR_COLOR_VOLUME;
    if (o->slab) {
        p.sigma_a = mtl_hair_sigma_a_from_slab_color(p.color, o->beta_n);
        p.color_source = MTL_HAIR_COLOR_ABSORPTION;
    }
    mtl_error err = {{0}};
    if (groom_fibre_radiance(&p, &o->g, c, e, NULL, &err) != 0) {
        fprintf(stderr, "mtl_hair_groom: %s\n", err.message);
        return -1;
    }
    for (int k = 0; k < 3; k++) {
        double q = c[k] / white[k];
        e[k] = q * sqrt(pow(e[k] / c[k], 2) + pow(white_e[k] / white[k], 2));
        c[k] = q;
    }
    return 0;
}

static int run_measure(const options *o)
{
    static const char *const lights[] = {"furnace", "studio", "sky"};
    printf("mtl_hair_groom --light %s --size %u --spp %u --batches %u --seed %llu --beta-n %.2f "
           "--source %s --disc %.2f (0: every pixel)\n", lights[o->g.light], o->g.size,
           o->g.spp, o->g.batches, (unsigned long long)o->g.seed, o->beta_n,
           o->slab ? "slab" : "volume", o->g.disc);
    clock_t t0 = clock();
    double worst = 0, sq = 0, white[3], white_e[3];
    if (white_groom(o, white, white_e) != 0) return 1;
    printf("| request | asked | obtained (+- 1 s.e.) | obtained / asked |\n|---|---|---|---|\n");
    for (size_t r = 0; r < REQUESTS; r++) {
        double c[3], e[3];
        if (measure_request(o, &requests[r], white, white_e, c, e) != 0) return 1;
        const float *a = requests[r].rgb;
        printf("| %s | %.3f %.3f %.3f | %.4f %.4f %.4f (+- %.4f %.4f %.4f) | %.2f %.2f %.2f |\n",
               requests[r].name, a[0], a[1], a[2], c[0], c[1], c[2], e[0], e[1], e[2],
               c[0] / a[0], c[1] / a[1], c[2] / a[2]);
        fflush(stdout);
        for (int k = 0; k < 3; k++)
            worst = fmax(worst, fabs(c[k] - a[k])), sq += (c[k] - a[k]) * (c[k] - a[k]);
    }
    printf("|obtained - asked| over every channel of the %d requests: max %.4f, RMS %.4f (%.0f s "
           "CPU)\n", (int)REQUESTS, worst, sqrt(sq / (3 * REQUESTS)),
           (double)(clock() - t0) / CLOCKS_PER_SEC);
    return 0;
}

int main(int argc, char **argv)
{
    options o;
    if (parse_args(argc, argv, &o) != 0) return usage();
    return o.fit ? run_fit(&o.g) : run_measure(&o);
}
