/*
 * test_preview_hair.c - the hair scene of the preview (MTL_PREVIEW_SCENE_HAIR):
 *
 *   - the white furnace: fibres that absorb nothing (hairAbsorption 0, every
 *     gain and hairEnergyCompensation 1, so S integrates to 1 over the sphere
 *     for every wo and h, mtl/hair.h) in a uniform white light with no ground
 *     reflect all they receive, so every pixel is 1 up to noise and to the
 *     energy of paths longer than --max-depth. The image mean must be within
 *     K_MEAN standard deviations of 1 minus that truncated energy, which is
 *     bounded by TRUNCATION_BOUND (measured: see the printed figure), and no
 *     pixel may be more than K_PIXEL deviations off;
 *   - every hair material of the library and hostile parameters render with no
 *     NaN, infinite or negative path and finite pixels;
 *   - the image is the same, bit for bit, for 1, 2 and 3 threads;
 *   - a surface block in the hair scene, a hair block in a contact sheet, a
 *     varying hair block and AOVs of the hair scene are errors that leave the
 *     image zeroed.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "harness.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"
#include "preview_util.h"

#define SIZE 48
#define SPP 96
#define MIN_SPP 16
#define DEPTH 256
#define K_PIXEL 6.0
#define K_MEAN 5.0
#define ROUNDING 1e-5
#define MAX_EXCEEDING 0.001
/* Paths cut at DEPTH events lose what their later events would have carried.
 * With Russian roulette at 0.95 survival a path of white fibres outlives 256
 * events with probability 0.95^253 < 3e-6: far below the noise. */
#define TRUNCATION_BOUND 1e-4

static void hair_block(mtl_block *b)
{
    mtl_block_init(b);
    b->kind = MTL_BLOCK_HAIR;
    b->active_lobes = mtl_block_kind_active(b->kind, &b->params);
}

static void white_fibre(mtl_block *b)
{
    hair_block(b);
    set_param(b, "hairColorSource", "absorption");
    set_param(b, "hairAbsorption", "0");
}

/* unshadowed: --shadows off, where every pixel that sees a fibre is its
 * unoccluded direct light, exactly 1 too (no depth cut: one event). */
static void test_furnace(int unshadowed)
{
    mtl_block b;
    white_fibre(&b);
    mtl_preview_options o = {0};
    o.hair_unshadowed = unshadowed;
    o.width = o.height = SIZE;
    o.spp = preview_scaled_spp(SPP, MIN_SPP);
    o.env = MTL_PREVIEW_ENV_FURNACE;
    o.max_depth = DEPTH;
    o.want_variance = 1;
    o.seed = 3;
    o.scene = MTL_PREVIEW_SCENE_HAIR;
    mtl_preview_image img;
    if (render_one(&b, &o, &img) != 0) return;
    size_t n = (size_t)img.width * img.height * 3, exceeding = 0;
    double sum = 0, var = 0, worst = 0;
    for (size_t i = 0; i < n; i++) {
        double d = img.beauty[i] - 1.0, sigma = sqrt(img.variance[i]);
        sum += d, var += img.variance[i];
        exceeding += fabs(d) > K_PIXEL * sigma + ROUNDING;
        if (fabs(d) / (sigma + ROUNDING) > worst) worst = fabs(d) / (sigma + ROUNDING);
    }
    double mean_error = sum / n, mean_sigma = sqrt(var) / n;
    printf("hair furnace%s: %ux%u, %u spp, depth %u: mean - 1 = %.3g (sigma %.3g), %zu of %zu "
           "values beyond %g sigma, worst %.2f sigma, %.1f s\n", unshadowed ? " (unshadowed)" : "", img.width, img.height, img.spp,
           DEPTH, mean_error, mean_sigma, exceeding, n, K_PIXEL, worst, img.seconds);
    CHECK_EQ_INT(img.invalid_samples, 0);
    CHECK_MSG(fabs(mean_error) <= K_MEAN * mean_sigma + TRUNCATION_BOUND,
              "image mean - 1 = %.3g, beyond %g x sigma %.3g + %g", mean_error, K_MEAN,
              mean_sigma, TRUNCATION_BOUND);
    CHECK_MSG(exceeding <= MAX_EXCEEDING * n, "%zu of %zu values beyond %g sigma", exceeding, n,
              K_PIXEL);
    /* Not vacuous: the fibres are there (a pixel of only background has variance 0). */
    size_t on = 0;
    for (size_t i = 0; i < n; i += 3) on += img.variance[i] > 0;
    printf("hair furnace: %zu of %zu pixels see fibres\n", on, n / 3);
    CHECK(on > n / 3 / 5);
    mtl_preview_image_free(&img);
}

/* Every value finite and >= 0, and no path counted invalid. */
static void check_clean(const char *name, const mtl_block *b, mtl_preview_env env, int shadows)
{
    mtl_preview_options o = {0};
    o.width = o.height = 32;
    o.spp = preview_scaled_spp(8, 4);
    o.env = env;
    o.seed = 5;
    o.hair_unshadowed = !shadows;
    mtl_preview_image img;
    if (render_one(b, &o, &img) != 0) return;
    size_t bad = 0, n = (size_t)img.width * img.height * 3;
    double sum = 0;
    for (size_t i = 0; i < n; i++) {
        bad += !(isfinite(img.beauty[i]) && img.beauty[i] >= 0);
        sum += img.beauty[i];
    }
    printf("%s: mean %.4f, %zu bad values, %llu invalid paths\n", name, sum / n, bad,
           (unsigned long long)img.invalid_samples);
    CHECK_MSG(bad == 0 && img.invalid_samples == 0, "%s: %zu bad values, %llu invalid paths",
              name, bad, (unsigned long long)img.invalid_samples);
    mtl_preview_image_free(&img);
}

static int compile_file(const char *path, mtl_block *out)
{
    mtl_compile_options opt;
    memset(&opt, 0, sizeof opt);
    opt.stdlib_dir = MTL_SOURCE_DIR "/stdlib_materials";
    mtl_compiler *c = mtl_compiler_create(&opt);
    int rc = c ? mtl_compiler_compile(c, path, NULL, out) : -1;
    CHECK_MSG(rc == 0, "cannot compile %s", path);
    mtl_compiler_destroy(&c);
    return rc;
}

static void test_no_nan(void)
{
    static const char *const files[] = {"stdlib_materials/Blond.mtl",
                                        "stdlib_materials/Brunette.mtl",
                                        "stdlib_materials/Red.mtl", "examples/fur.mtl"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", MTL_SOURCE_DIR, files[i]);
        mtl_block b;
        if (compile_file(path, &b) != 0) continue;
        check_clean(files[i], &b, MTL_PREVIEW_ENV_STUDIO, 1);
    }
    /* Hostile but valid parameters: the edges of every documented range. */
    static const char *const hostile[][2] = {
        {"hairLongitudinalRoughness", "0"}, {"hairAzimuthalRoughness", "0"},
        {"hairCuticleTilt", "10"},          {"hairGlintWidth", "1"},
        {"hairGlintGain", "1"},             {"hairIor", "3"},
        {"hairResidualModel", "kajiya"},    {"hairColor", "0"},
    };
    mtl_block b;
    hair_block(&b);
    for (size_t i = 0; i < sizeof hostile / sizeof hostile[0]; i++)
        set_param(&b, hostile[i][0], hostile[i][1]);
    check_clean("hostile (smooth, tilted, black)", &b, MTL_PREVIEW_ENV_STUDIO, 1);
    hair_block(&b);
    set_param(&b, "hairColorSource", "absorption");
    set_param(&b, "hairAbsorption", "10000");
    set_param(&b, "hairIor", "1");
    check_clean("hostile (opaque, index 1)", &b, MTL_PREVIEW_ENV_STUDIO, 1);
    hair_block(&b);
    set_param(&b, "hairColorSource", "volume");
    set_param(&b, "hairColor", "1");
    set_param(&b, "presence", "0.5");
    check_clean("volume white, presence 0.5", &b, MTL_PREVIEW_ENV_STUDIO, 1);
    check_clean("volume white, presence 0.5, unshadowed", &b, MTL_PREVIEW_ENV_FURNACE, 0);
}

static void test_threads(void)
{
    mtl_block b;
    hair_block(&b);
    set_param(&b, "hairColorSource", "melanin");
    set_param(&b, "hairEumelanin", "1.3");
    float *first = NULL;
    for (uint32_t t = 1; t <= 3; t++) {
        mtl_preview_options o = {0};
        o.width = o.height = 24;
        o.spp = 4;
        o.threads = t;
        o.seed = 9;
        mtl_preview_image img;
        if (render_one(&b, &o, &img) != 0) return;
        size_t bytes = (size_t)img.width * img.height * 3 * sizeof(float);
        if (!first) {
            first = malloc(bytes);
            if (first) memcpy(first, img.beauty, bytes);
        } else {
            CHECK_MSG(memcmp(first, img.beauty, bytes) == 0, "%u threads differ from 1", t);
        }
        mtl_preview_image_free(&img);
    }
    free(first);
}

/* mtl_preview_render fails with a message containing `want`, *img zeroed. */
static void expect_error(const mtl_block *b, uint32_t count, const mtl_preview_options *o,
                         const char *want)
{
    const mtl_block *blocks[2] = {b, b};
    mtl_preview_image img;
    memset(&img, 0x5a, sizeof img);
    mtl_error err = {{0}};
    CHECK_EQ_INT(mtl_preview_render(blocks, count, o, &img, &err), -1);
    CHECK_MSG(strstr(err.message, want) != NULL, "message '%s' lacks '%s'", err.message, want);
    CHECK(img.beauty == NULL && img.aovs == NULL && img.width == 0);
}

static void test_errors(void)
{
    mtl_block surface, hair;
    white_lambert(&surface);
    hair_block(&hair);
    mtl_preview_options o = {0};
    o.width = o.height = 8;
    o.spp = 1;
    o.scene = MTL_PREVIEW_SCENE_HAIR;
    expect_error(&surface, 1, &o, "the hair scene renders a hair block");
    expect_error(&hair, 2, &o, "the hair scene renders one block, got 2");
    o.aov_lobes = 1u << MTL_LOBE_DIFFUSE;
    expect_error(&hair, 1, &o, "renders no lobe or mask AOVs");
    o.aov_lobes = 0;
    o.scene = MTL_PREVIEW_SCENE_GRID;
    expect_error(&hair, 1, &o, "is a hair block: a ball of a contact sheet shows surfaces");
    /* A varying hair block: compiled from text with a uv expression. */
    mtl_compiler *c = mtl_compiler_create(NULL);
    static const char text[] = "material V { hair { hairGainR = uv.x; } }";
    mtl_block varying;
    if (c && mtl_compiler_compile_text(c, "v.mtl", text, sizeof text - 1, NULL, &varying) == 0) {
        CHECK(varying.program.op_count > 0);
        o.scene = MTL_PREVIEW_SCENE_HAIR;
        expect_error(&varying, 1, &o, "has a pattern program");
    } else {
        CHECK_MSG(0, "cannot compile the varying hair block");
    }
    mtl_compiler_destroy(&c);
}

int main(void)
{
    test_errors();
    test_threads();
    test_no_nan();
    test_furnace(0);
    test_furnace(1);
    return test_summary("test_preview_hair");
}
