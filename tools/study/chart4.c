/*
 * tools/study/chart4.c - chart 4 of issue 5: lobe-selection strategies
 * (MTL_SELECT_UNIFORM, _ALBEDO, _FRESNEL), each with and without one-sample
 * MIS (mtl_bsdf_options.no_mis): relative RMSE of a McQueen ball
 * (examples/mcqueen_constant.mtl, surface McQueen) against a high-sample reference,
 * against render time (the course notes' Figure 6 study).
 *
 * Every image is rendered by the real preview, mtl_preview_render: the ball
 * scene (the ball on the checker ground), the built-in studio environment,
 * the preview's path tracer (BSDF sampling and environment light sampling
 * combined by MIS, Russian roulette, depth 8), with the strategy under test
 * passed as mtl_preview_options.bsdf. One worker thread and fixed seeds, so
 * that the run is deterministic and the times compare: time is the process
 * CPU time of the mtl_preview_render call (the least of TIMING_REPEATS
 * identical renders), less the preview's setup (the studio map), measured
 * once as the least cost of a few 1 x 1, 1-spp renders.
 *
 * The error is taken over the ball's pixels only (those whose every reference
 * sample first scatters on the ball: a mask AOV of value 1 is the coverage).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "chart.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"
#include "study.h"

#ifndef MTL_SOURCE_DIR
#define MTL_SOURCE_DIR "."
#endif

#define IMG_W 96
#define IMG_H 64
#define REF_SPP 4096
#define MIN_REF_SPP 64
#define REF_SEED 999
#define STRATEGY_COUNT 6
#define LEVEL_COUNT 4
/* Renders of each timed image (the same seed: the same image); the smallest
 * CPU time is kept, which filters out most of the other load's effect on
 * caches and clocks. */
#define TIMING_REPEATS 2
/* Renders of the setup-cost probe; the smallest time is kept. */
#define SETUP_PROBES 5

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

static double cpu_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Render blk with strategy st at w x h, spp samples, seed; *cpu gets the
 * process CPU seconds of the call. With `reference`, the variance and a
 * coverage mask AOV ("mask.ball") are asked for too. Returns 0, or -1 after
 * a message. */
static int render(const mtl_block *blk, const strategy *st, uint32_t w, uint32_t h,
                  uint32_t spp, uint64_t seed, int reference, mtl_preview_image *img,
                  double *cpu)
{
    static const mtl_preview_mask ball_mask = {"ball", 1.0f};
    mtl_preview_options opt = {
        .width = w,
        .height = h,
        .spp = spp,
        .threads = 1,
        .seed = seed,
        .env = MTL_PREVIEW_ENV_STUDIO,
        .scene = MTL_PREVIEW_SCENE_BALL,
        .bsdf = {.selection = st->selection, .no_mis = st->no_mis},
    };
    if (reference) {
        opt.want_variance = 1;
        opt.masks = &ball_mask;
        opt.mask_count = 1;
    }
    mtl_error err = {0};
    const mtl_block *blocks[1] = {blk};
    double t0 = cpu_seconds();
    int rc = mtl_preview_render(blocks, 1, &opt, img, &err);
    *cpu = cpu_seconds() - t0;
    if (rc != 0) {
        fprintf(stderr, "mtl_study: chart 4: preview render failed: %s\n",
                rc == -1 ? err.message : "cancelled");
        return -1;
    }
    if (img->invalid_samples)
        printf("  warning: %s, %u spp: %llu invalid samples counted as black\n", st->name, spp,
               (unsigned long long)img->invalid_samples);
    return 0;
}

/* The preview's fixed cost per call (options, environment map, image
 * allocation): the least CPU time of a few 1 x 1, 1-spp renders. */
static int setup_cost(const mtl_block *blk, double *out)
{
    *out = INFINITY;
    for (int i = 0; i < SETUP_PROBES; i++) {
        mtl_preview_image img;
        double t;
        if (render(blk, &strategies[0], 1, 1, 1, 1, 0, &img, &t)) return -1;
        mtl_preview_image_free(&img);
        if (t < *out) *out = t;
    }
    return 0;
}

/* The reference: its image, the variance of its pixels' means, and which
 * pixels are all ball. */
typedef struct reference {
    mtl_preview_image img;
    unsigned char *ball; /* IMG_W * IMG_H flags */
    long ball_pixels;
} reference;

static int find_ball(reference *ref)
{
    const float *cov = NULL;
    for (uint32_t i = 0; i < ref->img.aov_count; i++)
        if (ref->img.aovs[i].kind == MTL_PREVIEW_AOV_MASK) cov = ref->img.aovs[i].pixels;
    ref->ball = calloc((size_t)IMG_W * IMG_H, 1);
    if (!cov || !ref->img.variance || !ref->ball) {
        fprintf(stderr, "mtl_study: chart 4: the reference has no coverage or variance\n");
        return -1;
    }
    ref->ball_pixels = 0;
    for (long p = 0; p < (long)IMG_W * IMG_H; p++)
        if (cov[3 * p] >= 1.0f - 1e-6f) ref->ball[p] = 1, ref->ball_pixels++;
    return ref->ball_pixels ? 0 : -1;
}

/* RMSE over the ball pixels, relative to the mean reference radiance there.
 * The reference's own noise adds its variance to the mean squared error (the
 * two images are independent), so the mean of its per-pixel variance is
 * taken off: E[(x - r)^2] = MSE(x) + Var(r). */
static double relative_rmse(const float *img, const reference *ref)
{
    double d2 = 0, v = 0, sum = 0;
    long n = 0;
    for (long p = 0; p < (long)IMG_W * IMG_H; p++) {
        if (!ref->ball[p]) continue;
        for (int c = 0; c < 3; c++, n++) {
            double r = ref->img.beauty[3 * p + c], d = img[3 * p + c] - r;
            d2 += d * d;
            v += ref->img.variance[3 * p + c];
            sum += r;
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
    for (long p = 0; p < (long)IMG_W * IMG_H; p++) {
        if (!ref->ball[p]) continue;
        for (int c = 0; c < 3; c++, n++) {
            v += ref->img.variance[3 * p + c];
            sum += ref->img.beauty[3 * p + c];
        }
    }
    return n && sum > 0 ? sqrt(v / n) / (sum / n) : 0;
}

static int compile_mcqueen(mtl_block *out)
{
    const char *path = MTL_SOURCE_DIR "/examples/mcqueen_constant.mtl";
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

/* What each selection strategy gives McQueen's lobes at a few mu_o (the
 * chart's "why"): the active lobes' selection probabilities. */
static void print_selection(const mtl_block *blk)
{
    static const float mus[3] = {1.0f, 0.5f, 0.15f};
    static const int sel[3] = {0, 2, 4}; /* one strategy of each selection */
    mtl_shading_point sp = {.normal = {0, 0, 1}, .tangent = {1, 0, 0}};
    printf("  selection probabilities of the active lobes at mu_o = 1 / 0.5 / 0.15:\n");
    for (int k = 0; k < 3; k++) {
        const strategy *st = &strategies[sel[k]];
        mtl_bsdf_options bo = {.selection = st->selection};
        float prob[3][MTL_LOBE_REAL_COUNT];
        mtl_bsdf b;
        for (int m = 0; m < 3; m++) {
            memset(prob[m], 0, sizeof prob[m]);
            if (!mtl_bsdf_setup(&b, blk, &sp, &bo)) continue;
            mtl_vec3 wo = {sqrtf(1.0f - mus[m] * mus[m]), 0, mus[m]};
            mtl_bsdf_lobe_probabilities(&b, wo, prob[m]);
        }
        printf("    %-8.*s", (int)strcspn(st->name, " ,"), st->name);
        for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++) {
            if (!(prob[0][l] > 0 || prob[1][l] > 0 || prob[2][l] > 0)) continue;
            printf("  %s %.3f/%.3f/%.3f", mtl_lobe_name((mtl_lobe)l), prob[0][l], prob[1][l],
                   prob[2][l]);
        }
        printf("\n");
    }
}

/* Per strategy: its curve, and at its largest sample count the relative RMSE,
 * the CPU time and the inverse efficiency RMSE^2 * time (lower is better at
 * equal time). */
typedef struct outcome {
    double rmse, seconds, cost;
} outcome;

static int run_strategies(const mtl_block *blk, const reference *ref, double effort,
                          double setup, chart_panel *panel, outcome out[STRATEGY_COUNT])
{
    for (int i = 0; i < STRATEGY_COUNT; i++) {
        chart_series *s = chart_add_series(panel, strategies[i].name);
        uint32_t last = 0;
        for (int l = 0; l < LEVEL_COUNT; l++) {
            uint32_t spp = (uint32_t)fmax(1.0, spp_levels[l] * effort);
            if (spp == last) continue; /* a small effort: the same count twice */
            last = spp;
            mtl_preview_image img;
            double t = INFINITY;
            for (int r = 0; r < TIMING_REPEATS; r++) {
                double tr;
                if (r) mtl_preview_image_free(&img);
                if (render(blk, &strategies[i], IMG_W, IMG_H, spp, 1 + l, 0, &img, &tr))
                    return -1;
                if (tr < t) t = tr;
            }
            t = fmax(t - setup, 1e-6);
            double e = relative_rmse(img.beauty, ref);
            mtl_preview_image_free(&img);
            chart_add_point(s, t, e);
            printf("  %-16s spp %4u  %7.3f s  relative RMSE %.4f\n", strategies[i].name, spp, t,
                   e);
            out[i] = (outcome){e, t, e * e * t};
        }
        fflush(stdout);
    }
    return 0;
}

static void report(const outcome out[STRATEGY_COUNT])
{
    int best = 0;
    for (int i = 1; i < STRATEGY_COUNT; i++)
        if (out[i].cost < out[best].cost) best = i;
    printf("  at the largest spp (RMSE^2 x s: inverse efficiency, lower is better):\n");
    printf("    %-16s  %13s  %7s  %18s\n", "strategy", "relative RMSE", "CPU s",
           "RMSE^2 x s vs best");
    for (int i = 0; i < STRATEGY_COUNT; i++)
        printf("    %-16s  %13.4f  %7.3f  %18.2f\n", strategies[i].name, out[i].rmse,
               out[i].seconds, out[i].cost / out[best].cost);
    printf("  at equal time the best is: %s; fresnel + MIS %s\n", strategies[best].name,
           best == 0 ? "wins" : "does not win");
}

int study_chart4(const study_options *o)
{
    static chart_panel panel;
    mtl_block blk;
    if (compile_mcqueen(&blk)) return -1;
    double setup;
    if (setup_cost(&blk, &setup)) return -1;
    reference ref = {0};
    uint32_t ref_spp = (uint32_t)fmax(MIN_REF_SPP, REF_SPP * o->effort);
    double tr;
    if (render(&blk, &strategies[0], IMG_W, IMG_H, ref_spp, REF_SEED, 1, &ref.img, &tr) ||
        find_ball(&ref)) {
        mtl_preview_image_free(&ref.img);
        free(ref.ball);
        return -1;
    }
    printf("  mtl_preview_render, ball scene, studio, %dx%d, one thread; CPU time less the"
           " setup (%.1f ms a call)\n", IMG_W, IMG_H, 1e3 * setup);
    printf("  reference: %s, %u spp, %.2f s, %ld ball pixels, own relative noise %.4f"
           " (taken off the MSE)\n", strategies[0].name, ref_spp, tr - setup, ref.ball_pixels,
           reference_noise(&ref));
    print_selection(&blk);
    memset(&panel, 0, sizeof panel);
    snprintf(panel.title, sizeof panel.title, "McQueen ball (preview) %dx%d, reference %u spp",
             IMG_W, IMG_H, ref_spp);
    snprintf(panel.xlabel, sizeof panel.xlabel, "render time, CPU seconds (one thread)");
    snprintf(panel.ylabel, sizeof panel.ylabel, "relative RMSE over the ball");
    panel.logx = panel.logy = 1;
    outcome out[STRATEGY_COUNT];
    int rc = run_strategies(&blk, &ref, o->effort, setup, &panel, out);
    mtl_preview_image_free(&ref.img);
    free(ref.ball);
    if (rc) return -1;
    report(out);
    char path[4096];
    study_path(o, "chart4.svg", path, sizeof path);
    rc = chart_write_svg(path, "Chart 4: lobe selection and one-sample MIS, error vs time",
                         &panel, 1, 1);
    study_path(o, "chart4.csv", path, sizeof path);
    rc |= chart_write_csv(path, &panel, 1);
    if (rc) fprintf(stderr, "mtl_study: cannot write chart 4 into %s\n", o->out_dir);
    return rc ? -1 : 0;
}
