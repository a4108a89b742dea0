/*
 * test_preview_masks.c - the layer-mask AOVs: the compiler reports a
 * surface's layers bottom to top with their folded masks; a mask AOV is the
 * mask times the ball's coverage of the pixel (1 inside the ball, 0 on the
 * background and the ground, a multiple of 1/spp on its edge); the masks
 * follow the lobe AOVs, leave the beauty image untouched, are bit-identical
 * for 1, 2 and 3 threads, and are written to the EXR as layers mask.NAME and
 * by the data writer with no colour conversion; bad masks are refused.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "image_io.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"
#include "preview_util.h"

#define SIZE 32
#define SPP 4

static const char two_layers[] =
    "material A { diffuse { diffuseColor = rgb(0.5); } }\n"
    "material B { specular { specularFaceColor = rgb(1); } }\n"
    "surface S = B mask 0.25 over A;\n";

static int same_floats(const float *a, const float *b, size_t n)
{
    return (a == NULL) == (b == NULL) && (!a || memcmp(a, b, n * sizeof(float)) == 0);
}

static int same_image(const mtl_preview_image *a, const mtl_preview_image *b)
{
    size_t n = (size_t)a->width * a->height * 3;
    if (a->width != b->width || a->height != b->height || a->aov_count != b->aov_count) return 0;
    if (!same_floats(a->beauty, b->beauty, n)) return 0;
    for (uint32_t i = 0; i < a->aov_count; i++)
        if (strcmp(a->aovs[i].name, b->aovs[i].name) != 0 ||
            !same_floats(a->aovs[i].pixels, b->aovs[i].pixels, n))
            return 0;
    return 1;
}

/* Compile the two-layer surface into *b, and check the layers it reports. */
static int compile_two_layers(mtl_block *b)
{
    mtl_compiler *c = mtl_compiler_create(NULL);
    CHECK(c != NULL);
    if (!c) return -1;
    int rc = mtl_compiler_compile_text(c, "two.mtl", two_layers, strlen(two_layers), NULL, b);
    CHECK_MSG(rc == 0, "the two-layer surface did not compile");
    CHECK_EQ_INT(mtl_compiler_layer_count(c), 2);
    mtl_layer_info bottom, top, none;
    memset(&none, 0, sizeof none);
    if (rc == 0 && mtl_compiler_layer_info(c, 0, &bottom) == 0 &&
        mtl_compiler_layer_info(c, 1, &top) == 0) {
        CHECK_STR(bottom.material, "A");
        CHECK(bottom.mask == 1.0f);
        CHECK_STR(top.material, "B");
        CHECK(top.mask == 0.25f);
        CHECK_STR(top.file, "two.mtl");
        CHECK_EQ_INT(top.line, 3);
        CHECK_EQ_INT(top.column, 13); /* "surface S = B": B is the 13th byte */
        CHECK_EQ_INT(bottom.line, 3);
        CHECK_EQ_INT(bottom.column, 30);
    }
    CHECK(mtl_compiler_layer_info(c, 2, &none) == -1 && none.material == NULL);
    mtl_compiler_reset(c);
    CHECK_EQ_INT(mtl_compiler_layer_count(c), 0);
    mtl_block scratch;
    CHECK(mtl_compiler_compile_text(c, "bad.mtl", "surface S = Nope;", 17, NULL, &scratch) != 0);
    CHECK_EQ_INT(mtl_compiler_layer_count(c), 0);
    mtl_compiler_destroy(&c);
    return rc == 0 ? 0 : -1;
}

static const mtl_preview_mask masks[2] = {{"A", 1.0f}, {"B", 0.25f}};

static void mask_options(mtl_preview_options *o, uint32_t threads)
{
    memset(o, 0, sizeof *o);
    o->width = o->height = SIZE;
    o->spp = SPP;
    o->seed = 7;
    o->threads = threads;
    o->aov_lobes = 1u << MTL_LOBE_DIFFUSE;
    o->masks = masks;
    o->mask_count = 2;
}

/* R = G = B = value * coverage everywhere, with coverage a multiple of 1/SPP. */
static void check_mask_pixels(const mtl_preview_image *img)
{
    const float *a = img->aovs[1].pixels, *b = img->aovs[2].pixels;
    int grey = 1, scaled = 1, steps = 1;
    for (size_t i = 0; i < (size_t)img->width * img->height; i++) {
        float cov = a[3 * i];
        grey &= a[3 * i + 1] == cov && a[3 * i + 2] == cov && b[3 * i] == b[3 * i + 2];
        scaled &= b[3 * i] == 0.25f * cov;
        steps &= cov >= 0 && cov <= 1 && cov * SPP == floorf(cov * SPP);
    }
    CHECK_MSG(grey, "a mask AOV is not grey");
    CHECK_MSG(scaled, "mask.B is not 0.25 x the coverage");
    CHECK_MSG(steps, "a coverage is not a multiple of 1/%d in [0, 1]", SPP);
    size_t centre = (size_t)(SIZE / 2) * SIZE + SIZE / 2, sky = 0;
    size_t ground = (size_t)(SIZE - 1) * SIZE;
    CHECK_NEAR(a[3 * centre], 1.0, 0);
    CHECK_NEAR(b[3 * centre], 0.25, 0);
    CHECK_NEAR(a[3 * sky], 0.0, 0);
    CHECK_NEAR(a[3 * ground], 0.0, 0);
}

/* The bottom-left pixel shows the ground: it changes when the ground goes. */
static void check_ground_pixel(const mtl_block *b, const mtl_preview_image *with)
{
    mtl_preview_options o;
    mask_options(&o, 2);
    o.ground = MTL_PREVIEW_GROUND_OFF;
    mtl_preview_image without;
    if (render_one(b, &o, &without) != 0) return;
    size_t ground = (size_t)(SIZE - 1) * SIZE;
    CHECK_MSG(without.beauty[3 * ground] != with->beauty[3 * ground],
              "the bottom-left pixel does not show the ground");
    mtl_preview_image_free(&without);
}

static void test_mask_aovs(const mtl_block *b)
{
    mtl_preview_options o;
    mtl_preview_image one, two, three, plain;
    mask_options(&o, 1);
    if (render_one(b, &o, &one) != 0) return;
    mask_options(&o, 2);
    if (render_one(b, &o, &two) != 0) return;
    mask_options(&o, 3);
    if (render_one(b, &o, &three) != 0) return;
    o.masks = NULL, o.mask_count = 0;
    if (render_one(b, &o, &plain) != 0) return;
    CHECK_EQ_INT(one.aov_count, 3);
    if (one.aov_count == 3) {
        CHECK_STR(one.aovs[0].name, "diffuse");
        CHECK_STR(one.aovs[1].name, "mask.A");
        CHECK_STR(one.aovs[2].name, "mask.B");
        CHECK(one.aovs[0].kind == MTL_PREVIEW_AOV_LOBE);
        CHECK(one.aovs[1].kind == MTL_PREVIEW_AOV_MASK && one.aovs[2].kind == MTL_PREVIEW_AOV_MASK);
        check_mask_pixels(&one);
    }
    check_ground_pixel(b, &one);
    CHECK_MSG(same_image(&one, &two), "masks: 1 and 2 threads differ");
    CHECK_MSG(same_image(&one, &three), "masks: 1 and 3 threads differ");
    size_t n = (size_t)SIZE * SIZE * 3;
    CHECK_MSG(plain.aov_count == 1 && same_floats(plain.beauty, one.beauty, n) &&
                  same_floats(plain.aovs[0].pixels, one.aovs[0].pixels, n),
              "asking for masks changed the beauty image or a lobe AOV");
    mtl_preview_image_free(&one);
    mtl_preview_image_free(&two);
    mtl_preview_image_free(&three);
    mtl_preview_image_free(&plain);
    CHECK(one.aovs == NULL && one.aov_count == 0);
}

/* The EXR layer mask.B holds the floats to the bit; the data writer stores
 * round(255 v) with no view transform. */
static void test_mask_writers(const mtl_block *b)
{
    char dir[] = "/tmp/mtl-masks-XXXXXX", exr[64], png[64];
    if (!mkdtemp(dir)) return;
    snprintf(exr, sizeof exr, "%s/m.exr", dir);
    snprintf(png, sizeof png, "%s/m.png", dir);
    mtl_preview_options o;
    mask_options(&o, 2);
    mtl_preview_image img;
    mtl_error err = {{0}};
    if (render_one(b, &o, &img) != 0) return;
    size_t n = (size_t)SIZE * SIZE * 3;
    image_rgb layer = {0, 0, NULL}, data = {0, 0, NULL};
    CHECK_MSG(mtl_preview_write_exr(&img, exr, &err) == 0, "%s", err.message);
    CHECK(image_read_layer(exr, "mask.B", &layer, &err) == 0 && layer.pixels &&
          same_floats(layer.pixels, img.aovs[2].pixels, n));
    CHECK_MSG(mtl_preview_write_data(&img, img.aovs[2].pixels, png, &err) == 0, "%s",
              err.message);
    CHECK(mtl_preview_write_data(&img, NULL, png, &err) == -1);
    double worst = 0;
    if (image_read_layer(png, NULL, &data, &err) == 0 && data.pixels)
        for (size_t i = 0; i < n; i++) {
            double want = floor(255.0 * img.aovs[2].pixels[i] + 0.5) / 255.0;
            worst = fmax(worst, fabs(data.pixels[i] - want));
        }
    CHECK_MSG(data.pixels && worst < 1e-6, "mask PNG differs from the raw values by %.3g", worst);
    image_free(&layer);
    image_free(&data);
    mtl_preview_image_free(&img);
    unlink(exr);
    unlink(png);
    rmdir(dir);
}

static void expect_refused(const mtl_block *b, const mtl_preview_mask *list, uint32_t count,
                           const char *what, const char *needle)
{
    mtl_preview_options o;
    mask_options(&o, 1);
    o.width = o.height = 8;
    o.masks = list, o.mask_count = count;
    const mtl_block *blocks[1] = {b};
    mtl_preview_image img;
    mtl_error err = {{0}};
    int rc = mtl_preview_render(blocks, 1, &o, &img, &err);
    CHECK_MSG(rc == -1, "%s: accepted (rc %d)", what, rc);
    CHECK_MSG(strstr(err.message, needle) != NULL, "%s: message '%s' lacks '%s'", what,
              err.message, needle);
    CHECK(img.beauty == NULL && img.aovs == NULL);
}

static void test_bad_masks(const mtl_block *b)
{
    static const mtl_preview_mask over = {"A", 1.5f}, empty = {"", 0.5f}, unnamed = {NULL, 0};
    static const mtl_preview_mask twice[2] = {{"A", 0.5f}, {"A", 0.25f}};
    char long_name[MTL_PREVIEW_AOV_NAME_MAX];
    memset(long_name, 'x', sizeof long_name - 1);
    long_name[sizeof long_name - 1] = 0;
    mtl_preview_mask too_long = {long_name, 0.5f};
    expect_refused(b, &over, 1, "mask above 1", "outside [0, 1]");
    expect_refused(b, &empty, 1, "empty mask name", "no name");
    expect_refused(b, &unnamed, 1, "NULL mask name", "no name");
    expect_refused(b, twice, 2, "two masks of one name", "two masks");
    expect_refused(b, &too_long, 1, "long mask name", "longer than");
    expect_refused(b, NULL, 1, "a count and no list", "no mask list");
    expect_refused(b, &over, MTL_PREVIEW_MAX_MASKS + 1, "too many masks", "limit");
}

int main(void)
{
    mtl_block b;
    if (compile_two_layers(&b) == 0) {
        test_mask_aovs(&b);
        test_mask_writers(&b);
        test_bad_masks(&b);
    }
    return test_summary("test_preview_masks");
}
