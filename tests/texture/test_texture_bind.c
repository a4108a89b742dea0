/*
 * tests/texture/test_texture_bind.c - mtl_texture_bind (mtl/texture.h): a
 * block compiled from .mtl text whose mask is a texture, bound to a texture
 * system, evaluates at each texel centre's uv as that texel says (the
 * pattern VM's diffuseColor and the set-up BSDF's value), wraps periodically,
 * and a texture deleted after compilation gives one warning naming it and
 * the error value (the mask reads 1) from every block that reads it.
 *
 * Usage: test_texture_bind WORK_DIR (files are written there; the cache
 * folder is $MTL_TEXTURE_CACHE, which meson sets to a folder of the build tree).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "compile_util.h"
#include "mtl/bsdf.h"
#include "mtl/compiler.h"
#include "mtl/pattern.h"
#include "mtl/texture.h"

#define W 4
#define H 2

static char work[1024];

/* The mask texel (x, y): a ramp along x, reversed on the second row. */
static float mask_texel(unsigned x, unsigned y)
{
    static const float ramp[W] = {0.0f, 0.25f, 0.75f, 1.0f};
    return y == 0 ? ramp[x] : ramp[W - 1 - x];
}

static void write_mask(const char *name)
{
    float px[W * H];
    for (unsigned y = 0; y < H; y++)
        for (unsigned x = 0; x < W; x++) px[y * W + x] = mask_texel(x, y);
    mtl_texture_image img = {W, H, 1, px};
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", work, name);
    mtl_error err = {{0}};
    CHECK_MSG(mtl_texture_image_write(path, &img, MTL_TEXTURE_BITS_FLOAT, NULL, &err) == 0,
              "writing %s: %s", path, err.message);
}

/* Compile surface `surface` of a .mtl file written to WORK/bind.mtl. */
static int compile(const char *surface, mtl_block *out)
{
    static const char text[] =
        "material Red  { diffuse { diffuseColor = rgb(0.8, 0.05, 0.05); } }\n"
        "material Blue { diffuse { diffuseColor = rgb(0.05, 0.05, 0.8); } }\n"
        "surface Masked = Blue mask texture(\"mask.exr\") over Red;\n"
        "surface Gone = Blue mask texture(\"gone.exr\", channel: \"r\") over Red;\n"
        "surface AlsoGone = Blue mask texture(\"gone.exr\") * 0.5 over Red;\n"
        "surface Plain = Red;\n"
        "surface PlainBlue = Blue;\n";
    char path[1200];
    snprintf(path, sizeof path, "%s/bind.mtl", work);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs(text, f);
    fclose(f);
    return compile_surface_file(path, surface, out);
}

/* f of block at (u, v), looking straight down, light from 30 degrees. */
static mtl_rgb eval_at(const mtl_block *b, const mtl_texture_sampler *textures, float u, float v)
{
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1, sp.tangent.x = 1, sp.u = u, sp.v = v;
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.textures = textures;
    mtl_bsdf bsdf;
    CHECK(mtl_bsdf_setup(&bsdf, b, &sp, &opt) > 0);
    mtl_vec3 wo = {0, 0, 1}, wi = {0.5f, 0, 0.8660254f};
    mtl_bsdf_eval_result r;
    mtl_bsdf_eval(&bsdf, wo, wi, &r);
    return r.value;
}

static void test_mask_per_uv(mtl_texture_system *ts)
{
    mtl_block masked, red, blue;
    if (compile("Masked", &masked) || compile("Plain", &red) || compile("PlainBlue", &blue))
        return;
    CHECK_EQ_INT(masked.program.texture_count, 1);
    mtl_texture_binding bind;
    mtl_error err = {{0}};
    CHECK_MSG(mtl_texture_bind(ts, &masked, &bind, &err) == 0, "bind: %s", err.message);
    CHECK(bind.handles[0] >= 0);
    double worst = 0;
    for (unsigned y = 0; y < H; y++) {
        for (unsigned x = 0; x < W; x++) {
            float u = (x + 0.5f) / W, v = (y + 0.5f) / H, m = mask_texel(x, y);
            mtl_params p;
            CHECK_EQ_INT(mtl_pattern_run(&masked, &(mtl_shading_point){.u = u, .v = v},
                                         &bind.sampler, &p), 0);
            /* the LINEAR "over": m Blue + (1 - m) Red */
            float want_r = m * 0.05f + (1 - m) * 0.8f, want_b = m * 0.8f + (1 - m) * 0.05f;
            double d = fmax(fabs(p.diffuseColor.r - want_r), fabs(p.diffuseColor.b - want_b));
            worst = d > worst ? d : worst;
            /* a periodic wrap: one period to the right and below is the same texel */
            mtl_params q;
            (void)mtl_pattern_run(&masked, &(mtl_shading_point){.u = u + 1, .v = v - 1},
                                  &bind.sampler, &q);
            CHECK(q.diffuseColor.r == p.diffuseColor.r && q.diffuseColor.b == p.diffuseColor.b);
        }
    }
    printf("mask per uv: worst |diffuseColor - (m Blue + (1 - m) Red)| = %.3g over %dx%d "
           "texels\n", worst, W, H);
    CHECK(worst < 1e-6);
    /* Where the texel is 0 the BSDF is Red's, where it is 1 Blue's. */
    mtl_rgb f0 = eval_at(&masked, &bind.sampler, 0.5f / W, 0.25f);
    mtl_rgb f1 = eval_at(&masked, &bind.sampler, 3.5f / W, 0.25f);
    mtl_rgb fr = eval_at(&red, NULL, 0, 0), fb = eval_at(&blue, NULL, 0, 0);
    printf("bsdf at texel 0: %.5f %.5f (Red %.5f %.5f); at texel 1: %.5f %.5f (Blue %.5f %.5f)\n",
           f0.r, f0.b, fr.r, fr.b, f1.r, f1.b, fb.r, fb.b);
    CHECK_NEAR(f0.r, fr.r, 1e-6 * fr.r);
    CHECK_NEAR(f0.b, fr.b, 1e-6 * fr.r);
    CHECK_NEAR(f1.r, fb.r, 1e-6 * fb.b);
    CHECK_NEAR(f1.b, fb.b, 1e-6 * fb.b);
    CHECK(f0.r > 4 * f0.b && f1.b > 4 * f1.r);
}

static void test_deleted_texture(mtl_texture_system *ts)
{
    write_mask("gone.exr");
    mtl_block gone, also;
    if (compile("Gone", &gone) || compile("AlsoGone", &also)) return;
    char path[1200];
    snprintf(path, sizeof path, "%s/gone.exr", work);
    CHECK_EQ_INT(unlink(path), 0);
    mtl_texture_binding bind, bind2;
    mtl_error err = {{0}}, w = {{0}};
    CHECK_EQ_INT(mtl_texture_bind(ts, &gone, &bind, &err), 1);
    printf("bind error: %s\n", err.message);
    CHECK(strstr(err.message, "gone.exr") != NULL);
    CHECK_EQ_INT(bind.handles[0], -1);
    /* another block naming the same file: no second warning */
    CHECK_EQ_INT(mtl_texture_bind(ts, &also, &bind2, &err), 1);
    CHECK_EQ_INT(mtl_texture_system_take_warning(ts, &w), 1);
    printf("warning: %s\n", w.message);
    CHECK(strstr(w.message, "gone.exr") != NULL);
    CHECK_EQ_INT(mtl_texture_system_take_warning(ts, &w), 0);
    /* the mask reads 1: the blue layer everywhere, and the failure is counted */
    mtl_params p;
    CHECK_EQ_INT(mtl_pattern_run(&gone, &(mtl_shading_point){.u = 0.1f, .v = 0.2f},
                                 &bind.sampler, &p), 1);
    printf("deleted mask: diffuseColor %.6f %.6f %.6f (Blue 0.05 0.05 0.8)\n", p.diffuseColor.r,
           p.diffuseColor.g, p.diffuseColor.b);
    CHECK_NEAR(p.diffuseColor.r, 0.05, 1e-6);
    CHECK_NEAR(p.diffuseColor.b, 0.8, 1e-6);
    /* bad arguments */
    CHECK_EQ_INT(mtl_texture_bind(NULL, &gone, &bind, &err), -1);
    CHECK_EQ_INT(mtl_texture_bind(ts, &gone, NULL, &err), -1);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_texture_bind WORK_DIR\n");
        return 2;
    }
    snprintf(work, sizeof work, "%s", argv[1]);
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "mkdir -p '%s'", work);
    if (system(cmd) != 0) return 2;
    write_mask("mask.exr");
    mtl_error err = {{0}};
    mtl_texture_system *ts = mtl_texture_system_create(NULL, &err);
    CHECK_MSG(ts != NULL, "texture system: %s", err.message);
    if (!ts) return test_summary("test_texture_bind");
    test_mask_per_uv(ts);
    test_deleted_texture(ts);
    mtl_texture_system_destroy(ts);
    return test_summary("test_texture_bind");
}
