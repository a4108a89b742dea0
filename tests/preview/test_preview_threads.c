/*
 * test_preview_threads.c - the renderer's contract beyond its pictures:
 * 1 and 2 threads (and 3, which splits the tiles unevenly) give bit-identical
 * images, AOVs and variances for the same seed, a different seed gives a
 * different image; the contact sheet is deterministic too; the lobe AOVs add
 * up to the beauty image where the camera sees the ball; the EXR writer keeps
 * every layer to the bit and the display writer refuses unknown views; the
 * cancel flag stops a render with nothing returned; progress reaches every
 * tile; bad options and a missing environment file are refused with a
 * message.
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "image_io.h"
#include "mtl/preview.h"
#include "preview_util.h"

/* A three-lobe block with a cut-out, so that every code path of the
 * integrator (MIS, delta-free glossy, presence, roulette) draws numbers. */
static void layered_block(mtl_block *b)
{
    mtl_block_init(b);
    set_param(b, "diffuseColor", "0.6,0.1,0.05");
    set_param(b, "specularFaceColor", "0.3");
    set_param(b, "specularEdgeColor", "1");
    set_param(b, "specularRoughness", "0.35");
    set_param(b, "clearcoatFaceColor", "0.04");
    set_param(b, "clearcoatEdgeColor", "1");
    set_param(b, "clearcoatRoughness", "0.05");
    set_param(b, "presence", "0.8");
}

static int same_floats(const float *a, const float *b, size_t n)
{
    return (a == NULL) == (b == NULL) && (!a || memcmp(a, b, n * sizeof(float)) == 0);
}

static int same_image(const mtl_preview_image *a, const mtl_preview_image *b)
{
    size_t n = (size_t)a->width * a->height * 3;
    if (a->width != b->width || a->height != b->height || a->aov_count != b->aov_count) return 0;
    if (!same_floats(a->beauty, b->beauty, n) || !same_floats(a->variance, b->variance, n))
        return 0;
    for (uint32_t i = 0; i < a->aov_count; i++)
        if (!same_floats(a->aovs[i].pixels, b->aovs[i].pixels, n)) return 0;
    return 1;
}

static void base_options(mtl_preview_options *o)
{
    memset(o, 0, sizeof *o);
    o->width = 48, o->height = 40; /* not a multiple of the tile size */
    o->spp = preview_scaled_spp(8, 2);
    o->aov_lobes =
        (1u << MTL_LOBE_DIFFUSE) | (1u << MTL_LOBE_SPECULAR) | (1u << MTL_LOBE_CLEARCOAT);
    o->want_variance = 1;
    o->seed = 42;
}

static void test_thread_counts(const mtl_block *b)
{
    mtl_preview_options o;
    base_options(&o);
    mtl_preview_image one, two, three, other_seed;
    o.threads = 1;
    if (render_one(b, &o, &one) != 0) return;
    o.threads = 2;
    if (render_one(b, &o, &two) != 0) return;
    o.threads = 3;
    if (render_one(b, &o, &three) != 0) return;
    o.threads = 2, o.seed = 43;
    if (render_one(b, &o, &other_seed) != 0) return;
    CHECK_EQ_INT(one.threads, 1);
    CHECK_EQ_INT(two.threads, 2);
    CHECK_MSG(same_image(&one, &two), "1 and 2 threads differ");
    CHECK_MSG(same_image(&one, &three), "1 and 3 threads differ");
    CHECK_MSG(!same_image(&one, &other_seed), "seeds 42 and 43 gave the same image");
    CHECK_EQ_INT(one.aov_count, 3);
    CHECK_STR(one.aovs[0].name, "diffuse");
    CHECK_STR(one.aovs[2].name, "clearcoat");
    CHECK_EQ_INT(one.camera_samples, (uint64_t)48 * 40 * o.spp);
    CHECK_EQ_INT(one.invalid_samples, 0);
    mtl_preview_image_free(&one);
    mtl_preview_image_free(&two);
    mtl_preview_image_free(&three);
    mtl_preview_image_free(&other_seed);
    CHECK(one.beauty == NULL && one.aov_count == 0);
}

static void test_grid(const mtl_block *b)
{
    mtl_block lambert, glass;
    white_lambert(&lambert);
    white_glass(&glass);
    const mtl_block *blocks[3] = {b, &lambert, &glass};
    const char *labels[3] = {"Layered", "Lambert", NULL};
    mtl_preview_options o;
    base_options(&o);
    o.scene = MTL_PREVIEW_SCENE_GRID;
    o.width = 90, o.height = 40;
    o.labels = labels;
    mtl_preview_image a, c;
    mtl_error err = {{0}};
    o.threads = 1;
    CHECK(mtl_preview_render(blocks, 3, &o, &a, &err) == 0);
    o.threads = 2;
    CHECK(mtl_preview_render(blocks, 3, &o, &c, &err) == 0);
    CHECK_MSG(same_image(&a, &c), "contact sheet: 1 and 2 threads differ");
    CHECK_EQ_INT(a.label_count, 2); /* the NULL label is left out */
    if (a.label_count == 2) CHECK_STR(a.labels[1].text, "Lambert");
    mtl_preview_image_free(&a);
    mtl_preview_image_free(&c);
}

/* On pixels that see only the ball, the lobe AOVs add up to the beauty
 * image: direct light is split by lobe values, the rest by lobe shares. */
static void test_aovs_add_up(void)
{
    mtl_block b;
    layered_block(&b);
    set_param(&b, "presence", "1");
    mtl_preview_options o;
    base_options(&o);
    o.aov_lobes = (1u << MTL_LOBE_REAL_COUNT) - 1u;
    mtl_preview_image img;
    if (render_one(&b, &o, &img) != 0) return;
    CHECK_EQ_INT(img.aov_count, MTL_LOBE_REAL_COUNT);
    double worst = 0;
    for (uint32_t y = img.height / 2 - 4; y < img.height / 2 + 4; y++) {
        for (uint32_t x = img.width / 2 - 4; x < img.width / 2 + 4; x++) {
            for (int c = 0; c < 3; c++) {
                size_t i = 3 * ((size_t)y * img.width + x) + (size_t)c;
                double sum = 0;
                for (uint32_t a = 0; a < img.aov_count; a++) sum += img.aovs[a].pixels[i];
                double rel = fabs(sum - img.beauty[i]) / fmax(1e-6, img.beauty[i]);
                if (rel > worst) worst = rel;
            }
        }
    }
    CHECK_MSG(worst < 1e-4, "lobe AOVs differ from the beauty image by %.3g (relative)", worst);
    mtl_preview_image_free(&img);
}

/* The EXR holds the beauty image and every AOV as a layer, to the bit; the
 * display writer refuses an unknown view and then leaves no file. */
static void test_writers(const mtl_block *b)
{
    char dir[] = "/tmp/mtl-preview-XXXXXX", exr[64], png[64];
    if (!mkdtemp(dir)) return;
    snprintf(exr, sizeof exr, "%s/a.exr", dir);
    snprintf(png, sizeof png, "%s/a.png", dir);
    mtl_preview_options o;
    base_options(&o);
    mtl_preview_image img;
    mtl_error err = {{0}};
    if (render_one(b, &o, &img) != 0) return;
    CHECK_MSG(mtl_preview_write_exr(&img, exr, &err) == 0, "%s", err.message);
    image_rgb back = {0, 0, NULL}, layer = {0, 0, NULL};
    size_t n = (size_t)img.width * img.height * 3;
    CHECK(image_read_layer(exr, "beauty", &back, &err) == 0 && back.pixels &&
          same_floats(back.pixels, img.beauty, n));
    CHECK(image_read_layer(exr, "clearcoat", &layer, &err) == 0 && layer.pixels &&
          same_floats(layer.pixels, img.aovs[2].pixels, n));
    mtl_color_config *cfg = NULL;
    CHECK(mtl_color_config_create(NULL, &cfg, &err) == 0);
    CHECK(mtl_preview_write_display(&img, NULL, cfg, "sRGB", "Bogus", png, &err) == -1);
    CHECK(access(png, F_OK) != 0);
    CHECK_MSG(mtl_preview_write_display(&img, NULL, cfg, "sRGB", "Standard", png, &err) == 0,
              "%s", err.message);
    CHECK(access(png, F_OK) == 0);
    mtl_color_config_destroy(&cfg);
    image_free(&back);
    image_free(&layer);
    mtl_preview_image_free(&img);
    unlink(exr);
    unlink(png);
    rmdir(dir);
}

typedef struct progress_log {
    uint32_t calls, last_done, total;
    int in_order;
} progress_log;

static void on_progress(void *user, uint32_t done, uint32_t total)
{
    progress_log *p = user;
    if (done != p->last_done + 1) p->in_order = 0;
    p->calls++, p->last_done = done, p->total = total;
}

static void test_progress_and_cancel(const mtl_block *b)
{
    mtl_preview_options o;
    base_options(&o);
    progress_log log = {0, 0, 0, 1};
    o.progress = on_progress;
    o.progress_user = &log;
    o.threads = 2;
    mtl_preview_image img;
    if (render_one(b, &o, &img) != 0) return;
    mtl_preview_image_free(&img);
    CHECK_EQ_INT(log.total, 3 * 3); /* 48 x 40 in 16-pixel tiles */
    CHECK_EQ_INT(log.calls, log.total);
    CHECK_EQ_INT(log.last_done, log.total);
    CHECK(log.in_order);

    volatile sig_atomic_t cancel = 1;
    o.cancel = &cancel;
    mtl_error err = {{0}};
    const mtl_block *blocks[1] = {b};
    CHECK_EQ_INT(mtl_preview_render(blocks, 1, &o, &img, &err), MTL_PREVIEW_CANCELLED);
    CHECK(img.beauty == NULL && img.width == 0);
}

static void expect_refused(const mtl_block *b, const mtl_preview_options *o, uint32_t count,
                           const char *what, const char *needle)
{
    const mtl_block *blocks[2] = {b, b};
    mtl_preview_image img;
    mtl_error err = {{0}};
    int rc = mtl_preview_render(blocks, count, o, &img, &err);
    CHECK_MSG(rc == -1, "%s: accepted (rc %d)", what, rc);
    CHECK_MSG(strstr(err.message, needle) != NULL, "%s: message '%s' lacks '%s'", what,
              err.message, needle);
    CHECK(img.beauty == NULL);
}

static void test_bad_options(const mtl_block *b)
{
    mtl_preview_options o;
    memset(&o, 0, sizeof o);
    o.width = MTL_PREVIEW_MAX_SIZE + 1;
    expect_refused(b, &o, 1, "huge width", "width");
    memset(&o, 0, sizeof o);
    o.spp = MTL_PREVIEW_MAX_SPP + 1;
    expect_refused(b, &o, 1, "huge spp", "samples");
    memset(&o, 0, sizeof o);
    expect_refused(b, &o, 2, "two blocks on one ball", "one block");
    o.env = MTL_PREVIEW_ENV_FILE;
    o.env_path = "/nonexistent/studio.exr";
    o.width = o.height = 8;
    expect_refused(b, &o, 1, "missing environment file", "/nonexistent/studio.exr");
    o.env_path = NULL;
    expect_refused(b, &o, 1, "environment file not named", "environment");
}

int main(void)
{
    mtl_block b;
    layered_block(&b);
    test_thread_counts(&b);
    test_grid(&b);
    test_aovs_add_up();
    test_writers(&b);
    test_progress_and_cancel(&b);
    test_bad_options(&b);
    return test_summary("test_preview_threads");
}
