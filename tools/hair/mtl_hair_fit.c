/*
 * tools/hair/mtl_hair_fit.c - fits the project's multiple-scattering colour
 * inversion (mtl_hair_sigma_a_from_color, docs/hair.md "Volume colour").
 *
 * For each azimuthal roughness b of the grid and each absorption of the grid
 * it simulates the semi-infinite hair slab of hair_volume.h (defaults of
 * mtl_hair_params otherwise: beta_m 0.3, eta 1.55, tilt 2, glints 0.5, Zinke
 * residual, full compensation) and gets its perceived colour C. Chiang et
 * al. 2016's form sigma_a = (ln C / d)^2 then gives d = |ln C| / sqrt(sigma_a)
 * per point; d depends on C as well as on b, so the tool fits
 *   d(b, C) = k0 + k1 b + k2 b^2 + k3 C + k4 C^2 + k5 b C
 * by least squares, prints the coefficients (for hair_invert.c), and the
 * error of the fitted inversion at every point: the absorption it gives for
 * the simulated C against the simulated absorption, and the colour error that
 * makes, |ln C| C |d sigma / sigma| / 2. The same for Chiang's coefficients.
 *
 * Usage: mtl_hair_fit [--paths N] [--seed S]   (default 20000 paths a point)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "solve.h"
#include "hair_volume.h"

#define NB 7
#define NS 6
#define NK 6
static const double BETAS[NB] = {0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0};
/* Absorptions per unit radius: perceived colours from about 0.05 to 0.9. */
static const double SIGMAS[NS] = {0.0004, 0.002, 0.008, 0.025, 0.07, 0.2};

typedef struct point {
    double b, sigma, c, err;
} point;

static void features(double b, double c, double f[NK])
{
    f[0] = 1, f[1] = b, f[2] = b * b, f[3] = c, f[4] = c * c, f[5] = b * c;
}

/* Least squares of d = |ln C| / sqrt(sigma) on the features, each point
 * weighted by 1 / (its standard error of d)^2. */
static int fit(const point *pts, int n, double k[NK])
{
    double a[NK][NK] = {{0}}, y[NK] = {0};
    for (int i = 0; i < n; i++) {
        double f[NK], d = -log(pts[i].c) / sqrt(pts[i].sigma);
        double sd = pts[i].err / (pts[i].c * sqrt(pts[i].sigma)), w = 1 / (sd * sd + 1e-6);
        features(pts[i].b, pts[i].c, f);
        for (int r = 0; r < NK; r++) {
            y[r] += w * f[r] * d;
            for (int c = 0; c < NK; c++)
                a[r][c] += w * f[r] * f[c];
        }
    }
    return hair_fit_solve(NK, &a[0][0], y, k);
}

static double chiang_d(double b)
{
    return 5.969 - 0.215 * b + 2.532 * b * b - 10.73 * pow(b, 3) + 5.574 * pow(b, 4) +
           0.245 * pow(b, 5);
}

/* Colour error of an absorption error: C = exp(-d sqrt(sigma)). */
static double colour_error(double c, double sigma, double sigma_fit)
{
    return 0.5 * fabs(log(c)) * c * fabs(sigma_fit - sigma) / sigma;
}

static void report(const point *pts, int n, const double k[NK])
{
    double worst = 0, worst_chiang = 0, mean = 0;
    printf("  b      sigma_a   C (sim)   +-       sigma fit (err)    dC fit   dC Chiang\n");
    for (int i = 0; i < n; i++) {
        double f[NK], d = 0;
        features(pts[i].b, pts[i].c, f);
        for (int j = 0; j < NK; j++)
            d += k[j] * f[j];
        double s_fit = pow(log(pts[i].c) / d, 2), s_ch = pow(log(pts[i].c) / chiang_d(pts[i].b), 2);
        double e = colour_error(pts[i].c, pts[i].sigma, s_fit);
        double ec = colour_error(pts[i].c, pts[i].sigma, s_ch);
        worst = fmax(worst, e), worst_chiang = fmax(worst_chiang, ec), mean += e / n;
        printf("  %.2f  %8.5f  %.5f  %.5f  %8.5f (%+6.2f %%)  %.5f  %.5f\n", pts[i].b, pts[i].sigma,
               pts[i].c, pts[i].err, s_fit, 100 * (s_fit / pts[i].sigma - 1), e, ec);
    }
    printf("colour error of the fitted inversion: max %.4f, mean %.4f (Chiang 2016's "
           "coefficients on this volume: max %.4f)\n", worst, mean, worst_chiang);
}

int main(int argc, char **argv)
{
    long paths = 20000;
    unsigned long long seed = 1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--paths") && i + 1 < argc)
            paths = atol(argv[++i]);
        else if (!strcmp(argv[i], "--seed") && i + 1 < argc)
            seed = strtoull(argv[++i], NULL, 10);
        else {
            fprintf(stderr, "usage: mtl_hair_fit [--paths N] [--seed S]\n");
            return 2;
        }
    }
    if (paths < 100) {
        fprintf(stderr, "mtl_hair_fit: --paths must be at least 100\n");
        return 2;
    }
    point pts[NB * NS];
    int n = 0;
    clock_t t0 = clock();
    for (int b = 0; b < NB; b++) {
        for (int s = 0; s < NS; s += 3) {
            mtl_hair_params p;
            mtl_hair_params_default(&p);
            p.color_source = MTL_HAIR_COLOR_ABSORPTION;
            p.roughness_azimuthal = (float)BETAS[b];
            p.sigma_a = (mtl_rgb){(float)SIGMAS[s], (float)SIGMAS[s + 1], (float)SIGMAS[s + 2]};
            double c[3], e[3], ev;
            hair_volume_reflectance(&p, paths, seed + 97 * (unsigned long long)(b * NS + s), c, e, &ev);
            for (int j = 0; j < 3; j++)
                pts[n++] = (point){BETAS[b], (double)((float)SIGMAS[s + j]), c[j], e[j]};
            fprintf(stderr, "b %.2f sigma %.4f..%.4f: C %.4f %.4f %.4f, %.0f collisions a path\n",
                    BETAS[b], SIGMAS[s], SIGMAS[s + 2], c[0], c[1], c[2], ev);
        }
    }
    double k[NK];
    if (!fit(pts, n, k)) {
        fprintf(stderr, "mtl_hair_fit: the least-squares system is singular\n");
        return 1;
    }
    printf("mtl_hair_fit --paths %ld --seed %llu (%.0f s CPU)\n", paths, seed,
           (double)(clock() - t0) / CLOCKS_PER_SEC);
    printf("d(b, C) = %.5f %+.5f b %+.5f b^2 %+.5f C %+.5f C^2 %+.5f b C\n", k[0], k[1], k[2],
           k[3], k[4], k[5]);
    report(pts, n, k);
    return 0;
}
