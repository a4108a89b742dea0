/*
 * test_preview_textures.c - textured materials in the preview, through the
 * library and through `mtl preview`:
 *  - a ball whose blue layer is masked by an 8 x 1 texture (0 0 1 1 0 0 1 1
 *    along u) is red on the left of the image and blue on the right (the
 *    visible face spans u from 0 to 0.5), each side the constant ball's;
 *  - two blocks of a contact sheet each read their own texture through their
 *    own binding (mtl_preview_options.block_textures): the second, masked by
 *    the inverted texture, is blue on the left;
 *  - `mtl preview` of the same .mtl file shows the same split, with no
 *    warning;
 *  - `mtl preview` of a block whose colour texture was deleted after it was
 *    compiled prints exactly one warning naming the file and renders magenta;
 *  - `mtl eval --uv` reads the texture where it is asked (and the deleted one
 *    as magenta, with one warning).
 *
 * Usage: test_preview_textures MTL_EXE WORK_DIR ($MTL_TEXTURE_CACHE is set by meson).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "compile_util.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"
#include "mtl/texture.h"
#include "preview_util.h"

#define SIZE 48
#define TEXELS 8

static char work[1024];
static const char *mtl_exe;

static void write_mask(const char *name, int inverted)
{
    float px[TEXELS];
    for (int i = 0; i < TEXELS; i++) px[i] = (float)(((i / 2) % 2) ^ inverted);
    mtl_texture_image img = {TEXELS, 1, 1, px};
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", work, name);
    mtl_error err = {{0}};
    CHECK_MSG(mtl_texture_image_write(path, &img, MTL_TEXTURE_BITS_FLOAT, NULL, &err) == 0,
              "writing %s: %s", path, err.message);
}

static void write_text(const char *name, const char *text)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", work, name);
    FILE *f = fopen(path, "w");
    CHECK_MSG(f != NULL, "cannot write %s", path);
    if (!f) return;
    fputs(text, f);
    fclose(f);
}

static const char source[] =
    "material Red  { diffuse { diffuseColor = rgb(0.8, 0.05, 0.05); } }\n"
    "material Blue { diffuse { diffuseColor = rgb(0.05, 0.05, 0.8); } }\n"
    "surface Halves = Blue mask texture(\"mask.exr\") over Red;\n"
    "surface Inverted = Blue mask texture(\"inverted.exr\") over Red;\n"
    "surface Plain = Red;\n"
    "surface PlainBlue = Blue;\n";

static int compile(const char *surface, mtl_block *out)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/halves.mtl", work);
    return compile_surface_file(path, surface, out);
}

/* Mean red and blue over the middle rows of columns [x0, x1) of an image of
 * width w (3 floats a pixel). */
static void side_means(const float *px, uint32_t w, uint32_t x0, uint32_t x1, double *r,
                       double *g, double *b)
{
    double sr = 0, sg = 0, sb = 0;
    uint32_t n = 0;
    for (uint32_t y = SIZE / 3; y < 2 * SIZE / 3; y++)
        for (uint32_t x = x0; x < x1; x++) {
            const float *p = px + 3 * ((size_t)y * w + x);
            sr += p[0], sg += p[1], sb += p[2];
            n++;
        }
    *r = sr / n, *g = sg / n, *b = sb / n;
}

/* Left and right (red, blue) of a SIZE x SIZE ball image starting at column x_off. */
static void halves(const float *px, uint32_t w, uint32_t x_off, double lr[2], double lb[2])
{
    uint32_t l0 = SIZE / 4, l1 = SIZE / 2 - SIZE / 12, r0 = SIZE / 2 + SIZE / 12,
             r1 = 3 * SIZE / 4;
    double g;
    side_means(px, w, x_off + l0, x_off + l1, &lr[0], &g, &lb[0]);
    side_means(px, w, x_off + r0, x_off + r1, &lr[1], &g, &lb[1]);
}

static mtl_preview_options small_options(void)
{
    mtl_preview_options o;
    memset(&o, 0, sizeof o);
    o.width = o.height = SIZE;
    o.spp = preview_scaled_spp(64, 8);
    o.threads = 2;
    o.ground = MTL_PREVIEW_GROUND_OFF;
    return o;
}

static void test_library(mtl_texture_system *ts)
{
    mtl_block halves_b, inverted, red, blue;
    if (compile("Halves", &halves_b) || compile("Inverted", &inverted) || compile("Plain", &red) ||
        compile("PlainBlue", &blue))
        return;
    mtl_texture_binding bind[2];
    mtl_error err = {{0}};
    CHECK_MSG(mtl_texture_bind(ts, &halves_b, &bind[0], &err) == 0, "%s", err.message);
    CHECK_MSG(mtl_texture_bind(ts, &inverted, &bind[1], &err) == 0, "%s", err.message);
    CHECK(bind[0].handles[0] != bind[1].handles[0]); /* both are entry 0 of their block */
    const mtl_texture_sampler *samplers[2] = {&bind[0].sampler, &bind[1].sampler};
    mtl_preview_options o = small_options();
    o.block_textures = samplers;
    const mtl_block *one[1] = {&halves_b};
    const mtl_block *plain[2] = {&red, &blue};
    mtl_preview_image img, ref[2];
    CHECK_MSG(mtl_preview_render(one, 1, &o, &img, &err) == 0, "%s", err.message);
    o.block_textures = NULL;
    for (int i = 0; i < 2; i++)
        CHECK_MSG(mtl_preview_render(&plain[i], 1, &o, &ref[i], &err) == 0, "%s", err.message);
    double r[2], b[2], rr[2], rb[2], br[2], bb[2];
    halves(img.beauty, SIZE, 0, r, b);
    halves(ref[0].beauty, SIZE, 0, rr, rb);
    halves(ref[1].beauty, SIZE, 0, br, bb);
    printf("textured halves: left red %.4f blue %.4f | right red %.4f blue %.4f\n", r[0], b[0],
           r[1], b[1]);
    CHECK(r[0] > 4 * b[0] && b[1] > 4 * r[1]);
    CHECK_NEAR(r[0], rr[0], 0.1 * rr[0]); /* the left is the red ball's */
    CHECK_NEAR(b[1], bb[1], 0.1 * bb[1]); /* the right is the blue ball's */
    /* A contact sheet of both: each block reads its own entry 0. */
    const mtl_block *two[2] = {&halves_b, &inverted};
    o = small_options();
    o.width = 2 * SIZE;
    o.scene = MTL_PREVIEW_SCENE_GRID;
    o.block_textures = samplers;
    mtl_preview_image sheet;
    CHECK_MSG(mtl_preview_render(two, 2, &o, &sheet, &err) == 0, "%s", err.message);
    double sr[2][2], sb[2][2];
    for (int i = 0; i < 2; i++) halves(sheet.beauty, 2 * SIZE, (uint32_t)i * SIZE, sr[i], sb[i]);
    printf("sheet: Halves left r/b %.3f/%.3f right %.3f/%.3f; Inverted left %.3f/%.3f right "
           "%.3f/%.3f\n", sr[0][0], sb[0][0], sr[0][1], sb[0][1], sr[1][0], sb[1][0], sr[1][1],
           sb[1][1]);
    CHECK(sr[0][0] > 4 * sb[0][0] && sb[0][1] > 4 * sr[0][1]);
    CHECK(sb[1][0] > 4 * sr[1][0] && sr[1][1] > 4 * sb[1][1]);
    mtl_preview_image_free(&img), mtl_preview_image_free(&sheet);
    mtl_preview_image_free(&ref[0]), mtl_preview_image_free(&ref[1]);
}

/* Run `mtl ARGS` with stderr to WORK/err; its exit status. */
static int run_mtl(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' %s 2>err >out", work, mtl_exe, args);
    int rc = system(cmd);
    return rc == -1 ? -1 : WEXITSTATUS(rc);
}

/* Lines of WORK/err containing `needle`. */
static int err_lines(const char *needle)
{
    char path[1200], line[2048];
    snprintf(path, sizeof path, "%s/err", work);
    FILE *f = fopen(path, "r");
    int n = 0;
    while (f && fgets(line, sizeof line, f)) {
        n += strstr(line, needle) != NULL;
        if (strcmp(needle, "warning") == 0 && strstr(line, needle)) printf("  %s", line);
    }
    if (f) fclose(f);
    return n;
}

static int read_exr(const char *name, mtl_texture_image *img)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", work, name);
    mtl_error err = {{0}};
    int rc = mtl_texture_image_read(path, img, &err);
    CHECK_MSG(rc == 0, "%s", err.message);
    CHECK(rc != 0 || (img->width == SIZE && img->channels == 3));
    return rc == 0 && img->width == SIZE && img->channels == 3 ? 0 : -1;
}

/* The "value" of `mtl eval --json` in WORK/out. */
static int eval_value(float rgb[3])
{
    char path[1200], text[4096];
    snprintf(path, sizeof path, "%s/out", work);
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(text, 1, sizeof text - 1, f) : 0;
    if (f) fclose(f);
    text[n] = 0;
    const char *v = strstr(text, "\"value\": [");
    int ok = v && sscanf(v, "\"value\": [%f, %f, %f]", &rgb[0], &rgb[1], &rgb[2]) == 3;
    CHECK_MSG(ok, "no value in: %s", text);
    return ok ? 0 : -1;
}

/* `mtl eval` and `mtl albedo` bind the block's textures too. */
static void test_eval_cli(void)
{
    static const char eval[] = "eval halves.mtl --surface Halves --wo 0,0,1 --wi 0.5,0,0.8660254 "
                               "--json --uv ";
    char args[512];
    float left[3] = {0}, right[3] = {0}, gone[3] = {0};
    snprintf(args, sizeof args, "%s0.0625,0.5", eval); /* texel 0: mask 0, Red */
    CHECK_EQ_INT(run_mtl(args), 0);
    (void)eval_value(left);
    snprintf(args, sizeof args, "%s0.3125,0.5", eval); /* texel 2: mask 1, Blue */
    CHECK_EQ_INT(run_mtl(args), 0);
    (void)eval_value(right);
    printf("mtl eval: uv 0.0625 -> %.5f %.5f %.5f, uv 0.3125 -> %.5f %.5f %.5f\n", left[0],
           left[1], left[2], right[0], right[1], right[2]);
    CHECK_NEAR(left[0], 0.8 / 3.14159265358979, 1e-6); /* Lambert: the colour / pi */
    CHECK_NEAR(right[2], 0.8 / 3.14159265358979, 1e-6);
    CHECK_NEAR(left[2], 0.05 / 3.14159265358979, 1e-6);
    /* the block whose texture was deleted: one warning, magenta / pi */
    CHECK_EQ_INT(run_mtl("eval gone.mtlb --wo 0,0,1 --wi 0,0,1 --json"), 0);
    CHECK_EQ_INT(err_lines("warning"), 1);
    (void)eval_value(gone);
    CHECK(gone[0] > 0.3f && gone[1] == 0 && gone[2] == gone[0]);
}

static void test_cli(void)
{
    CHECK_EQ_INT(run_mtl("preview halves.mtl --surface Halves --size 48x48 --spp 16 "
                         "--threads 2 -o halves.png --exr halves.exr"), 0);
    CHECK_EQ_INT(err_lines("warning"), 0);
    mtl_texture_image img;
    if (read_exr("halves.exr", &img) == 0) {
        double r[2], b[2];
        halves(img.pixels, SIZE, 0, r, b);
        printf("mtl preview: left red %.4f blue %.4f | right red %.4f blue %.4f\n", r[0], b[0],
               r[1], b[1]);
        CHECK(r[0] > 4 * b[0] && b[1] > 4 * r[1]);
        mtl_texture_image_free(&img);
    }
    /* A colour texture deleted after compilation: one warning, magenta. */
    float px[4 * 3];
    for (int i = 0; i < 12; i++) px[i] = 0.5f;
    mtl_texture_image grey = {2, 2, 3, px};
    char path[1200];
    snprintf(path, sizeof path, "%s/gone.png", work);
    mtl_error err = {{0}};
    CHECK_MSG(mtl_texture_image_write(path, &grey, MTL_TEXTURE_BITS_8, NULL, &err) == 0, "%s",
              err.message);
    write_text("gone.mtl", "material G { diffuse { diffuseGain = 1; diffuseColor = "
                           "texture(\"gone.png\", colorspace: \"srgb_texture\"); } }\n");
    CHECK_EQ_INT(run_mtl("compile gone.mtl -o gone.mtlb"), 0);
    CHECK_EQ_INT(unlink(path), 0);
    CHECK_EQ_INT(run_mtl("preview gone.mtlb --size 48x48 --spp 16 --threads 2 -o shown.png "
                         "--exr gone.exr"), 0);
    CHECK_EQ_INT(err_lines("warning"), 1);
    CHECK_EQ_INT(err_lines("textures-work/gone.png"), 1);
    if (read_exr("gone.exr", &img) == 0) {
        double r, g, b;
        side_means(img.pixels, SIZE, SIZE / 3, 2 * SIZE / 3, &r, &g, &b);
        printf("deleted texture: ball centre r %.4f g %.4f b %.4f (magenta)\n", r, g, b);
        CHECK(r > 0.1 && b > 0.1 && g < 0.02 * r && fabs(r - b) < 0.1 * r);
        mtl_texture_image_free(&img);
    }
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_preview_textures MTL_EXE WORK_DIR\n");
        return 2;
    }
    mtl_exe = argv[1];
    snprintf(work, sizeof work, "%s", argv[2]);
    char cmd[2200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' && mkdir -p '%s'", work, work);
    if (system(cmd) != 0) return 2;
    write_mask("mask.exr", 0);
    write_mask("inverted.exr", 1);
    write_text("halves.mtl", source);
    mtl_error err = {{0}};
    mtl_texture_system *ts = mtl_texture_system_create(NULL, &err);
    CHECK_MSG(ts != NULL, "texture system: %s", err.message);
    if (!ts) return test_summary("test_preview_textures");
    test_library(ts);
    mtl_texture_system_destroy(ts);
    test_cli();
    test_eval_cli();
    return test_summary("test_preview_textures");
}
