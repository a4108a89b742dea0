/*
 * tools/study/chart4.c - chart 4 of issue 5: lobe-selection strategies
 * (MTL_SELECT_UNIFORM, _ALBEDO, _FRESNEL), each with and without one-sample
 * MIS (mtl_bsdf_options.no_mis): relative RMSE of a McQueen ball
 * (examples/mcqueen.mtl, surface McQueen) against a high-sample reference,
 * against render time (the course notes' Figure 6 study).
 *
 * mtl_preview_options has no field for the BSDF options (the preview sets
 * its BSDFs up with NULL options), so this chart renders with its own small
 * ball renderer through the public mtl_bsdf API: a pinhole camera, the unit
 * ball, no ground, and an analytic environment (a sky gradient and two bright
 * soft boxes). The ball is convex and alone, so one scattering event is all
 * the light there is; every camera sample takes one BSDF sample and looks the
 * environment up in its direction. BSDF sampling alone is the estimator whose
 * variance lobe selection and MIS decide (with light sampling and MIS
 * against it, as in the preview, the differences would be smaller).
 * Single-threaded, so that times compare.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "chart.h"
#include "mtl/compiler.h"
#include "ref.h"
#include "study.h"

#ifndef MTL_SOURCE_DIR
#define MTL_SOURCE_DIR "."
#endif

#define IMG_W 96
#define IMG_H 64
#define REF_SPP 4096
#define MIN_REF_SPP 64
/* Camera: on +z looking at the ball at the origin; vertical field of view
 * wide enough for the unit ball with a margin at 3:2. */
#define CAMERA_Z 3.4
#define FOV_Y_DEG 40.0
#define STRATEGY_COUNT 6
#define LEVEL_COUNT 4

static const unsigned spp_levels[LEVEL_COUNT] = {4, 16, 64, 256};

typedef struct strategy {
    const char *name;
    mtl_lobe_selection selection;
    int no_mis;
} strategy;

static const strategy strategies[STRATEGY_COUNT] = {
    {"fresnel + MIS", MTL_SELECT_FRESNEL, 0}, {"fresnel, no MIS", MTL_SELECT_FRESNEL, 1},
    {"albedo + MIS", MTL_SELECT_ALBEDO, 0},   {"albedo, no MIS", MTL_SELECT_ALBEDO, 1},
    {"uniform + MIS", MTL_SELECT_UNIFORM, 0}, {"uniform, no MIS", MTL_SELECT_UNIFORM, 1},
};

/* A soft box: a cap of directions of constant radiance. */
typedef struct soft_box {
    ref_vec dir;
    double cos_radius, radiance;
} soft_box;

static ref_vec unit(double x, double y, double z)
{
    double l = sqrt(x * x + y * y + z * z);
    return (ref_vec){x / l, y / l, z / l};
}

static double dot3(ref_vec a, ref_vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/* Environment radiance (world space, +y up): a sky gradient plus a key box
 * (10 degrees) upper left-front and a rim box (15 degrees) behind right. */
static void environment(ref_vec w, double L[3])
{
    static const double cos10 = 0.98480775, cos15 = 0.96592583;
    soft_box boxes[2] = {{unit(-0.5, 0.6, 0.6), cos10, 12.0}, {unit(0.7, 0.3, -0.6), cos15, 5.0}};
    double t = 0.5 * (w.y + 1.0);
    L[0] = 0.15 + 0.25 * t;
    L[1] = 0.17 + 0.30 * t;
    L[2] = 0.20 + 0.40 * t;
    for (int k = 0; k < 2; k++)
        if (dot3(w, boxes[k].dir) > boxes[k].cos_radius)
            for (int c = 0; c < 3; c++) L[c] += boxes[k].radiance;
}

/* The camera ray through image position (px, py) in pixels. */
static ref_vec camera_ray(double px, double py)
{
    double tan_half = tan(FOV_Y_DEG * REF_PI / 360.0), aspect = (double)IMG_W / IMG_H;
    double sx = (2.0 * px / IMG_W - 1.0) * tan_half * aspect;
    double sy = (1.0 - 2.0 * py / IMG_H) * tan_half;
    return unit(sx, sy, -1.0);
}

/* Hit point of the ray from the camera with the unit ball; 0 on a miss. */
static int hit_ball(ref_vec d, ref_vec *p)
{
    ref_vec o = {0, 0, CAMERA_Z};
    double b = dot3(o, d), c = dot3(o, o) - 1.0, disc = b * b - c;
    if (disc <= 0) return 0;
    double t = -b - sqrt(disc);
    if (t <= 0) return 0;
    *p = (ref_vec){o.x + t * d.x, o.y + t * d.y, o.z + t * d.z};
    return 1;
}

/* One camera sample's radiance: one BSDF sample, the environment in its
 * direction (0 below the surface: the inside of the ball). */
static void shade(const mtl_block *blk, const mtl_bsdf_options *opt, ref_vec d, ref_rng *rng,
                  double L[3])
{
    ref_vec p;
    L[0] = L[1] = L[2] = 0;
    if (!hit_ball(d, &p)) {
        environment(d, L);
        return;
    }
    double tl = sqrt(p.z * p.z + p.x * p.x);
    mtl_shading_point sp = {.normal = ref_to_mtl(p),
                            .tangent = tl > 1e-9 ? (mtl_vec3){(float)(p.z / tl), 0,
                                                             (float)(-p.x / tl)}
                                                 : (mtl_vec3){1, 0, 0}};
    mtl_bsdf b;
    if (!mtl_bsdf_setup(&b, blk, &sp, opt)) return;
    float u[3];
    for (int k = 0; k < 3; k++) u[k] = fminf((float)ref_rng_next(rng), 0.99999994f);
    mtl_bsdf_sample_result s;
    ref_vec wo = {-d.x, -d.y, -d.z};
    if (!mtl_bsdf_sample(&b, ref_to_mtl(wo), u, &s) || !(s.pdf > 0)) return;
    ref_vec wi = ref_from_mtl(s.wi);
    double cosi = dot3(wi, p);
    if (cosi <= 0) return;
    double Le[3], k = cosi / s.pdf;
    environment(wi, Le);
    L[0] = s.value.r * k * Le[0];
    L[1] = s.value.g * k * Le[1];
    L[2] = s.value.b * k * Le[2];
}

/* Render spp samples per pixel into img (IMG_W * IMG_H * 3) and, when var
 * is not NULL, the variance of each pixel's mean into var; returns the
 * process CPU seconds (one thread: immune to other load on the machine). */
static double render(const mtl_block *blk, const strategy *st, unsigned spp, uint64_t seed,
                     double *img, double *var)
{
    mtl_bsdf_options opt = {.selection = st->selection, .no_mis = st->no_mis};
    struct timespec t0, t1;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t0);
    for (int y = 0; y < IMG_H; y++)
        for (int x = 0; x < IMG_W; x++) {
            ref_rng rng;
            double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0}, L[3];
            long px = 3L * (y * IMG_W + x);
            ref_rng_seed(&rng, seed, (uint64_t)(y * IMG_W + x));
            for (unsigned s = 0; s < spp; s++) {
                double jx = ref_rng_next(&rng), jy = ref_rng_next(&rng);
                shade(blk, &opt, camera_ray(x + jx, y + jy), &rng, L);
                for (int c = 0; c < 3; c++) sum[c] += L[c], sum2[c] += L[c] * L[c];
            }
            for (int c = 0; c < 3; c++) {
                double m = sum[c] / spp;
                img[px + c] = m;
                if (var) var[px + c] = spp > 1 ? fmax(0.0, sum2[c] / spp - m * m) / (spp - 1) : 0;
            }
        }
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t1);
    return (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
}

/* The reference image and the variance of its pixels' means. */
typedef struct reference {
    double *img, *var;
} reference;

/* RMSE over the pixels whose centre sees the ball, relative to the mean
 * reference radiance there. The reference's own noise adds its variance to
 * the mean squared error (the two images are independent), so the mean of
 * its per-pixel variance is taken off: E[(x - r)^2] = MSE(x) + Var(r). */
static double relative_rmse(const double *img, const reference *ref)
{
    double d2 = 0, v = 0, sum = 0;
    long n = 0;
    for (int y = 0; y < IMG_H; y++)
        for (int x = 0; x < IMG_W; x++) {
            ref_vec p;
            if (!hit_ball(camera_ray(x + 0.5, y + 0.5), &p)) continue;
            for (int c = 0; c < 3; c++) {
                long k = 3L * (y * IMG_W + x) + c;
                d2 += (img[k] - ref->img[k]) * (img[k] - ref->img[k]);
                v += ref->var[k];
                sum += ref->img[k];
                n++;
            }
        }
    return n && sum > 0 ? sqrt(fmax(0.0, d2 - v) / n) / (sum / n) : 0;
}

/* The reference's own relative noise: sqrt(mean variance) / mean radiance
 * over the ball pixels. */
static double reference_noise(const reference *ref)
{
    double v = 0, sum = 0;
    long n = 0;
    for (int y = 0; y < IMG_H; y++)
        for (int x = 0; x < IMG_W; x++) {
            ref_vec p;
            if (!hit_ball(camera_ray(x + 0.5, y + 0.5), &p)) continue;
            for (int c = 0; c < 3; c++, n++) {
                v += ref->var[3L * (y * IMG_W + x) + c];
                sum += ref->img[3L * (y * IMG_W + x) + c];
            }
        }
    return n && sum > 0 ? sqrt(v / n) / (sum / n) : 0;
}

static int compile_mcqueen(mtl_block *out)
{
    const char *path = MTL_SOURCE_DIR "/examples/mcqueen.mtl";
    mtl_compiler *c = mtl_compiler_create(NULL);
    if (!c) return -1;
    int rc = mtl_compiler_compile(c, path, "McQueen", out);
    if (rc) {
        fprintf(stderr, "mtl_study: chart 4: cannot compile %s:\n", path);
        mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), stderr);
    }
    mtl_compiler_destroy(&c);
    return rc;
}

/* Per strategy: its curve, and the inverse efficiency RMSE^2 * time at its
 * largest sample count (lower is better at equal time). */
static void run_strategies(const mtl_block *blk, const reference *ref, double effort,
                           chart_panel *panel, double cost[STRATEGY_COUNT], double *img)
{
    for (int i = 0; i < STRATEGY_COUNT; i++) {
        chart_series *s = chart_add_series(panel, strategies[i].name);
        for (int l = 0; l < LEVEL_COUNT; l++) {
            unsigned spp = (unsigned)fmax(1.0, spp_levels[l] * effort);
            double t = render(blk, &strategies[i], spp, 1 + l, img, NULL);
            double e = relative_rmse(img, ref);
            chart_add_point(s, t, e);
            printf("  %-16s spp %4u  %7.3f s  relative RMSE %.4f\n", strategies[i].name, spp, t,
                   e);
            cost[i] = e * e * t;
        }
        fflush(stdout);
    }
}

static void report(const double cost[STRATEGY_COUNT])
{
    int best = 0;
    for (int i = 1; i < STRATEGY_COUNT; i++)
        if (cost[i] < cost[best]) best = i;
    printf("  inverse efficiency RMSE^2 x seconds at the largest spp (lower is better):\n");
    for (int i = 0; i < STRATEGY_COUNT; i++)
        printf("    %-16s %.3g  (%.2f x the best)\n", strategies[i].name, cost[i],
               cost[i] / cost[best]);
    printf("  at equal time the best is: %s; fresnel + MIS %s\n", strategies[best].name,
           best == 0 ? "wins" : "does not win");
}

int study_chart4(const study_options *o)
{
    static chart_panel panel;
    mtl_block blk;
    if (compile_mcqueen(&blk)) return -1;
    size_t bytes = sizeof(double) * 3 * IMG_W * IMG_H;
    reference ref = {malloc(bytes), malloc(bytes)};
    double *img = malloc(bytes);
    int rc = -1;
    if (ref.img && ref.var && img) {
        unsigned ref_spp = (unsigned)fmax(MIN_REF_SPP, REF_SPP * o->effort);
        printf("  note: mtl_preview_options exposes no lobe selection or MIS option; rendered"
               " with\n  the study's own BSDF-sampling ball renderer (%dx%d, one thread, CPU"
               " time)\n", IMG_W, IMG_H);
        double tr = render(&blk, &strategies[0], ref_spp, 999, ref.img, ref.var);
        printf("  reference: %s, %u spp, %.2f s, own relative noise %.4f (taken off the MSE)\n",
               strategies[0].name, ref_spp, tr, reference_noise(&ref));
        memset(&panel, 0, sizeof panel);
        snprintf(panel.title, sizeof panel.title, "McQueen ball %dx%d, reference %u spp", IMG_W,
                 IMG_H, ref_spp);
        snprintf(panel.xlabel, sizeof panel.xlabel, "render time, CPU seconds (one thread)");
        snprintf(panel.ylabel, sizeof panel.ylabel, "relative RMSE");
        panel.logx = panel.logy = 1;
        double cost[STRATEGY_COUNT];
        run_strategies(&blk, &ref, o->effort, &panel, cost, img);
        report(cost);
        rc = 0;
    }
    free(ref.img);
    free(ref.var);
    free(img);
    if (rc) return -1;
    char path[4096];
    study_path(o, "chart4.svg", path, sizeof path);
    rc = chart_write_svg(path, "Chart 4: lobe selection and one-sample MIS, error vs time",
                         &panel, 1, 1);
    study_path(o, "chart4.csv", path, sizeof path);
    rc |= chart_write_csv(path, &panel, 1);
    if (rc) fprintf(stderr, "mtl_study: cannot write chart 4 into %s\n", o->out_dir);
    return rc ? -1 : 0;
}
