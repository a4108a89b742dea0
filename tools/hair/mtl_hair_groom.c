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

/* Solve the FIT_NK x FIT_NK system a k = y by Gaussian elimination with
 * pivoting; 0 when singular. */
static int solve(double a[FIT_NK][FIT_NK], double y[FIT_NK], double k[FIT_NK])
{
    for (int i = 0; i < FIT_NK; i++) {
        int piv = i;
        for (int r = i + 1; r < FIT_NK; r++)
            if (fabs(a[r][i]) > fabs(a[piv][i])) piv = r;
        if (fabs(a[piv][i]) < 1e-300) return 0;
        for (int c = 0; c < FIT_NK; c++) {
            double t = a[i][c];
            a[i][c] = a[piv][c], a[piv][c] = t;
        }
        double t = y[i];
        y[i] = y[piv], y[piv] = t;
        for (int r = i + 1; r < FIT_NK; r++) {
            double m = a[r][i] / a[i][i];
            for (int c = i; c < FIT_NK; c++) a[r][c] -= m * a[i][c];
            y[r] -= m * y[i];
        }
    }
    for (int i = FIT_NK - 1; i >= 0; i--) {
        double s = y[i];
        for (int c = i + 1; c < FIT_NK; c++) s -= a[i][c] * k[c];
        k[i] = s / a[i][i];
    }
    return 1;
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
    return solve(a, y, k);
}

static int run_fit(const groom_setup *g)
{
    static double c[FIT_NB][FIT_NS], e[FIT_NB][FIT_NS], k[FIT_NB][FIT_NK];
    clock_t t0 = clock();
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
            if (groom_fibre_radiance(&p, &gs, &c[b][s], &e[b][s], NULL, &err) != 0) {
                fprintf(stderr, "mtl_hair_groom: %s\n", err.message);
                return 1;
            }
            fprintf(stderr, "b %.2f sigma %.4f %.4f %.4f: C %.4f %.4f %.4f (+- %.4f %.4f %.4f)\n",
                    FIT_BETAS[b], FIT_SIGMAS[s], FIT_SIGMAS[s + 1], FIT_SIGMAS[s + 2], c[b][s],
                    c[b][s + 1], c[b][s + 2], e[b][s], e[b][s + 1], e[b][s + 2]);
        }
    double sig[FIT_NS];
    for (int s = 0; s < FIT_NS; s++) sig[s] = (double)(float)FIT_SIGMAS[s];
    for (int b = 0; b < FIT_NB; b++)
        if (!fit_curve(sig, c[b], e[b], FIT_NS, k[b])) {
            fprintf(stderr, "mtl_hair_groom: the least-squares system is singular\n");
            return 1;
        }
    printf("mtl_hair_groom fit --size %u --spp %u --batches %u --seed %llu (%.0f s CPU)\n",
           g->size, g->spp, g->batches, (unsigned long long)g->seed,
           (double)(clock() - t0) / CLOCKS_PER_SEC);
    printf("x = ln(-ln C) = k0 + k1 u + k2 u^2 + k3 u^3, u = ln sigma_a; per beta_n:\n");
    for (int b = 0; b < FIT_NB; b++)
        printf("    {%.5f, %.5f, %.5f, %.6f}, /* beta_n %.2f */\n", k[b][0], k[b][1], k[b][2],
               k[b][3], FIT_BETAS[b]);
    printf("  b      sigma_a   C (sim)   +-       C fit     dC\n");
    double worst = 0, sq = 0, chi2 = 0, min_slope = 1e30;
    for (int b = 0; b < FIT_NB; b++) {
        for (int s = 0; s < FIT_NS; s++) {
            double cf = exp(-exp(curve(k[b], log(sig[s]), NULL))), d = cf - c[b][s];
            worst = fmax(worst, fabs(d)), sq += d * d, chi2 += pow(d / e[b][s], 2);
            printf("  %.2f  %8.5f  %.5f  %.5f  %.5f  %+.5f\n", FIT_BETAS[b], sig[s], c[b][s],
                   e[b][s], cf, d);
        }
        for (double u = log(sig[0]); u <= log(sig[FIT_NS - 1]) + 1e-9; u += 0.01) {
            double sl;
            (void)curve(k[b], u, &sl);
            min_slope = fmin(min_slope, sl);
        }
    }
    int n = FIT_NB * FIT_NS;
    printf("colour error of the fit over %d points: max %.4f, RMS %.4f; chi-square %.1f for %d "
           "degrees of freedom; smallest slope dx/du %.3f\n", n, worst, sqrt(sq / n), chi2,
           n - FIT_NB * FIT_NK, min_slope);
    double worst_interp = 0;
    for (int b = 1; b + 1 < FIT_NB; b++) {
        double f = (FIT_BETAS[b] - FIT_BETAS[b - 1]) / (FIT_BETAS[b + 1] - FIT_BETAS[b - 1]);
        for (int s = 0; s < FIT_NS; s++) {
            double u = log(sig[s]);
            double x = (1 - f) * curve(k[b - 1], u, NULL) + f * curve(k[b + 1], u, NULL);
            worst_interp = fmax(worst_interp, fabs(exp(-exp(x)) - c[b][s]));
        }
    }
    printf("interpolation in b at twice the grid spacing (each inner curve from its "
           "neighbours): max colour error %.4f\n", worst_interp);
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
    fprintf(stderr, "usage: mtl_hair_groom [measure|fit] [--light furnace|studio|sky] [--size N] [--spp N] "
                    "[--batches K] [--seed S] [--beta-n B] [--threads T] [--source volume|slab] "
                    "[--disc D]\n");
    return 2;
}

int main(int argc, char **argv)
{
    groom_setup g = {GROOM_FURNACE, 48, 64, 8, 64, 1, 2, 0};
    float beta_n = 0.3f;
    int slab = 0, fit = 0, first = 1;
    if (argc > 1 && !strcmp(argv[1], "fit")) fit = 1, first = 2;
    else if (argc > 1 && !strcmp(argv[1], "measure")) first = 2;
    for (int i = first; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v) return usage();
        i++;
        if (!strcmp(a, "--light")) {
            if (!strcmp(v, "furnace")) g.light = GROOM_FURNACE;
            else if (!strcmp(v, "studio")) g.light = GROOM_STUDIO;
            else if (!strcmp(v, "sky")) g.light = GROOM_SKY;
            else return usage();
        } else if (!strcmp(a, "--size")) {
            if (parse_u32(v, 8, 4096, &g.size)) return usage();
        } else if (!strcmp(a, "--spp")) {
            if (parse_u32(v, 2, 1u << 20, &g.spp)) return usage();
        } else if (!strcmp(a, "--batches")) {
            if (parse_u32(v, 2, 1024, &g.batches)) return usage();
        } else if (!strcmp(a, "--threads")) {
            if (parse_u32(v, 1, 64, &g.threads)) return usage();
        } else if (!strcmp(a, "--seed")) {
            uint32_t s;
            if (parse_u32(v, 0, 0xffffffffu, &s)) return usage();
            g.seed = s;
        } else if (!strcmp(a, "--beta-n")) {
            char *end = NULL;
            beta_n = strtof(v, &end);
            if (!end || *end || !(beta_n >= 0.01f && beta_n <= 1)) return usage();
        } else if (!strcmp(a, "--disc")) {
            char *end = NULL;
            g.disc = strtod(v, &end);
            if (!end || *end || !(g.disc > 0 && g.disc <= 1.5)) return usage();
        } else if (!strcmp(a, "--source")) {
            if (!strcmp(v, "volume")) slab = 0;
            else if (!strcmp(v, "slab")) slab = 1;
            else return usage();
        } else {
            return usage();
        }
    }
    if (g.spp < g.batches) return usage();
    if (fit) return run_fit(&g);
    static const char *const lights[] = {"furnace", "studio", "sky"};
    printf("mtl_hair_groom --light %s --size %u --spp %u --batches %u --seed %llu --beta-n %.2f "
           "--source %s --disc %.2f (0: every pixel)\n", lights[g.light], g.size, g.spp,
           g.batches, (unsigned long long)g.seed, beta_n, slab ? "slab" : "volume", g.disc);
    printf("| request | asked | obtained (+- 1 s.e.) | obtained / asked |\n|---|---|---|---|\n");
    clock_t t0 = clock();
    double worst = 0, sq = 0, white[3] = {1, 1, 1}, white_e[3] = {0, 0, 0};
    int n = 0;
    if (g.light != GROOM_FURNACE) {
        /* the white groom under this light, once for every request (groom.h) */
        mtl_hair_params w;
        mtl_hair_params_default(&w);
        w.roughness_azimuthal = beta_n;
        w.color_source = MTL_HAIR_COLOR_ABSORPTION;
        w.sigma_a = (mtl_rgb){0, 0, 0};
        mtl_error err = {{0}};
        if (groom_fibre_radiance(&w, &g, white, white_e, NULL, &err) != 0) {
            fprintf(stderr, "mtl_hair_groom: %s\n", err.message);
            return 1;
        }
        printf("white groom's mean fibre radiance under this light: %.4f %.4f %.4f (+- %.4f "
               "%.4f %.4f)\n", white[0], white[1], white[2], white_e[0], white_e[1], white_e[2]);
    }
    for (size_t r = 0; r < REQUESTS; r++) {
        mtl_hair_params p;
        mtl_hair_params_default(&p);
        p.roughness_azimuthal = beta_n;
        p.color = (mtl_rgb){requests[r].rgb[0], requests[r].rgb[1], requests[r].rgb[2]};
        p.color_source = MTL_HAIR_COLOR_VOLUME;
        if (slab) {
            p.sigma_a = mtl_hair_sigma_a_from_slab_color(p.color, beta_n);
            p.color_source = MTL_HAIR_COLOR_ABSORPTION;
        }
        double c[3], e[3];
        mtl_error err = {{0}};
        if (groom_fibre_radiance(&p, &g, c, e, NULL, &err) != 0) {
            fprintf(stderr, "mtl_hair_groom: %s\n", err.message);
            return 1;
        }
        for (int k = 0; k < 3; k++) {
            double q = c[k] / white[k];
            e[k] = q * sqrt(pow(e[k] / c[k], 2) + pow(white_e[k] / white[k], 2));
            c[k] = q;
        }
        const float *a = requests[r].rgb;
        printf("| %s | %.3f %.3f %.3f | %.4f %.4f %.4f (+- %.4f %.4f %.4f) | %.2f %.2f %.2f |\n",
               requests[r].name, a[0], a[1], a[2], c[0], c[1], c[2], e[0], e[1], e[2],
               c[0] / a[0], c[1] / a[1], c[2] / a[2]);
        fflush(stdout);
        for (int k = 0; k < 3; k++) {
            if (!strcmp(requests[r].name, "black")) continue; /* below the groom's floor */
            double d = fabs(c[k] - a[k]);
            worst = fmax(worst, d), sq += d * d, n++;
        }
    }
    printf("|obtained - asked| over the channels of every request but black: max %.4f, RMS "
           "%.4f (%.0f s CPU)\n", worst, sqrt(sq / n), (double)(clock() - t0) / CLOCKS_PER_SEC);
    return 0;
}
