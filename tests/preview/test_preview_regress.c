/*
 * test_preview_regress.c - render regression: small renders of stdlib
 * materials and the McQueen stack against stored references, compared
 * statistically.
 *
 *   test_preview_regress                   compare with the EXRs in tests/preview/ref
 *   test_preview_regress --write-refs DIR  render the references into DIR
 *
 * A reference is a 64 x 64 render at REF_SPP samples with seed REF_SEED; its
 * EXR holds the beauty image and, as layer "variance", the variance v_p of
 * each pixel's mean. The test renders the same scene at n = TEST_SPP (times
 * MTL_STAT_SCALE, at least MIN_SPP) samples with another seed, so that the
 * two images are independent estimates of one expected image.
 *
 * The bounds (per channel c, over the P pixels p):
 *   s_p^2 = REF_SPP v_p is the per-path variance of pixel p, measured by the
 *   reference (at REF_SPP samples a far better estimate than the test's own).
 *   D_p = test_p - ref_p has mean 0 and variance w_p = s_p^2 (1/n + 1/REF_SPP).
 *   - Mean difference: M = sum(D_p) / P has standard deviation
 *     sqrt(sum w_p) / P (pixels are independent); |M| <= K_MEAN of them. This
 *     catches a bias: e.g. a lobe 2% too bright on a third of the frame.
 *   - RMSE: E[D_p^2] = w_p, so the expected mean square is W = sum(w_p) / P,
 *     and for normal D_p the mean square has standard deviation
 *     sqrt(2 sum w_p^2) / P. Paths are not normal (fireflies, roulette): their
 *     heavier tails are allowed for by RMSE_TAIL, a factor on that deviation.
 *     The check is MSE <= W + RMSE_TAIL K_RMSE sqrt(2 sum w_p^2) / P. This
 *     catches noise and structure the mean hides (a shifted highlight).
 * Calibration (20 test seeds x 6 cases x 3 channels, against these
 * references): the mean differences in units of their deviation had standard
 * deviation 0.98 and at most 2.6; the mean squares were at most 2.7 normal
 * deviations above W at full scale and 4.2 at MTL_STAT_SCALE 0.05 (4
 * samples, where the glass caustics are far from normal), against the
 * bound's 10. Sensitivity: brightening the test image by 2% moves the means
 * by 5 to 12 deviations at full scale (2 for the glass, whose noise is its
 * caustics), so a bias of that size fails the check of 5.
 * A wrong reference, renderer or material fails one or the other; a change
 * that is meant to change the pictures needs new references (make_refs.sh).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "image_io.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"
#include "preview_util.h"

#define SIZE 64
#define REF_SPP 2048
#define REF_SEED 1001
#define TEST_SPP 64
#define MIN_SPP 4
#define TEST_SEED 5
#define K_MEAN 5.0
#define K_RMSE 5.0
#define RMSE_TAIL 2.0

typedef struct regress_case {
    const char *name; /* reference file stem */
    const char *path; /* relative to the source tree */
    const char *surface;
} regress_case;

static const regress_case cases[] = {
    {"plastic", "stdlib_materials/Plastic.mtl", NULL},
    {"metal", "stdlib_materials/Metal.mtl", NULL},
    {"glass", "stdlib_materials/Glass.mtl", NULL},
    {"velvet", "stdlib_materials/Velvet.mtl", NULL},
    {"skin", "stdlib_materials/Skin.mtl", NULL},
    {"mcqueen", "examples/mcqueen_constant.mtl", "McQueen"},
};
#define CASE_COUNT (sizeof cases / sizeof cases[0])

static int compile_case(const regress_case *c, mtl_block *b)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", MTL_SOURCE_DIR, c->path);
    mtl_compiler *comp = mtl_compiler_create(NULL);
    mtl_block_init(b);
    int rc = comp ? mtl_compiler_compile(comp, path, c->surface, b) : -1;
    if (rc != 0 && comp)
        mtl_diags_print(mtl_compiler_diags(comp), mtl_compiler_sources(comp), stderr);
    mtl_compiler_destroy(&comp);
    CHECK_MSG(rc == 0, "%s: cannot compile %s", c->name, path);
    return rc;
}

static int render_case(const mtl_block *b, uint32_t spp, uint64_t seed, mtl_preview_image *img)
{
    mtl_preview_options o = {0};
    o.width = o.height = SIZE;
    o.spp = spp;
    o.seed = seed;
    o.want_variance = 1;
    return render_one(b, &o, img);
}

static int write_ref(const regress_case *c, const mtl_block *b, const char *dir)
{
    mtl_preview_image img;
    if (render_case(b, REF_SPP, REF_SEED, &img) != 0) return -1;
    char path[1024];
    snprintf(path, sizeof path, "%s/%s.exr", dir, c->name);
    image_layer layers[2] = {{"beauty", img.beauty}, {"variance", img.variance}};
    mtl_error err = {{0}};
    int rc = image_write_exr(path, SIZE, SIZE, layers, 2, &err);
    CHECK_MSG(rc == 0, "%s", err.message);
    printf("wrote %s (%u spp, %.1f s)\n", path, REF_SPP, img.seconds);
    mtl_preview_image_free(&img);
    return rc;
}

typedef struct channel_stats {
    double mean_diff, mean_sd; /* M and its standard deviation */
    double mse, mse_expected, mse_sd;
} channel_stats;

static void compare_channel(const float *test, const float *ref, const float *ref_var,
                            uint32_t n, int c, channel_stats *st)
{
    size_t pixels = (size_t)SIZE * SIZE;
    double sum_d = 0, sum_d2 = 0, sum_w = 0, sum_w2 = 0;
    for (size_t p = 0; p < pixels; p++) {
        double d = (double)test[3 * p + c] - ref[3 * p + c];
        double s2 = (double)REF_SPP * ref_var[3 * p + c];
        double w = s2 * (1.0 / n + 1.0 / REF_SPP);
        sum_d += d, sum_d2 += d * d, sum_w += w, sum_w2 += w * w;
    }
    st->mean_diff = sum_d / pixels;
    st->mean_sd = sqrt(sum_w) / pixels;
    st->mse = sum_d2 / pixels;
    st->mse_expected = sum_w / pixels;
    st->mse_sd = sqrt(2 * sum_w2) / pixels;
}

static void compare_case(const regress_case *c, const mtl_block *b)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/tests/preview/ref/%s.exr", MTL_SOURCE_DIR, c->name);
    image_rgb ref = {0, 0, NULL}, var = {0, 0, NULL};
    mtl_error err = {{0}};
    int rc = image_read_layer(path, "beauty", &ref, &err);
    if (rc == 0) rc = image_read_layer(path, "variance", &var, &err);
    CHECK_MSG(rc == 0, "%s: %s (make the references with tests/preview/make_refs.sh)", c->name,
              err.message);
    mtl_preview_image img;
    uint32_t spp = preview_scaled_spp(TEST_SPP, MIN_SPP);
    if (rc == 0 && ref.width == SIZE && ref.height == SIZE &&
        render_case(b, spp, TEST_SEED, &img) == 0) {
        for (int ch = 0; ch < 3; ch++) {
            channel_stats st;
            compare_channel(img.beauty, ref.pixels, var.pixels, spp, ch, &st);
            double mse_bound = st.mse_expected + RMSE_TAIL * K_RMSE * st.mse_sd;
            printf("%-8s %c: mean diff %+.5f (sd %.5f, %+.2f sd)  rmse %.5f (expected %.5f, "
                   "bound %.5f)\n",
                   c->name, "RGB"[ch], st.mean_diff, st.mean_sd,
                   st.mean_sd > 0 ? st.mean_diff / st.mean_sd : 0, sqrt(st.mse),
                   sqrt(st.mse_expected), sqrt(mse_bound));
            CHECK_MSG(fabs(st.mean_diff) <= K_MEAN * st.mean_sd + 1e-6,
                      "%s %c: mean difference %.5f beyond %g x %.5f", c->name, "RGB"[ch],
                      st.mean_diff, K_MEAN, st.mean_sd);
            CHECK_MSG(st.mse <= mse_bound + 1e-12, "%s %c: RMSE %.5f above the bound %.5f",
                      c->name, "RGB"[ch], sqrt(st.mse), sqrt(mse_bound));
        }
        CHECK_EQ_INT(img.invalid_samples, 0);
        mtl_preview_image_free(&img);
    }
    CHECK_MSG(rc != 0 || (ref.width == SIZE && ref.height == SIZE), "%s: reference is %ux%u",
              c->name, ref.width, ref.height);
    image_free(&ref);
    image_free(&var);
}

int main(int argc, char **argv)
{
    const char *write_dir = NULL;
    if (argc == 3 && strcmp(argv[1], "--write-refs") == 0) write_dir = argv[2];
    else if (argc != 1) {
        fprintf(stderr, "usage: %s [--write-refs DIR]\n", argv[0]);
        return 2;
    }
    for (size_t i = 0; i < CASE_COUNT; i++) {
        mtl_block b;
        if (compile_case(&cases[i], &b) != 0) continue;
        if (write_dir)
            (void)write_ref(&cases[i], &b, write_dir);
        else
            compare_case(&cases[i], &b);
    }
    return test_summary("test_preview_regress");
}
