/*
 * tests/lowering/test_texture_lower.c - texture() from .mtl text to the
 * block: images written here through the image module (image_write_exr),
 * a .mtl file beside them naming them by relative path; the block's texture
 * table, the TEX ops' coordinates and channels through a sampler, the file
 * form with textures, and the compile-time errors (missing file, unknown
 * colour space, a channel the image does not have, a colour read without a
 * colour space, options) with their positions.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "image_io.h"
#include "mtl/bsdf.h"
#include "mtl/compiler.h"
#include "mtl/pattern.h"

static char dir[256];
static mtl_compiler *cc;

static void write_images(void)
{
    float px[4 * 2 * 3];
    for (int i = 0; i < 24; i++) px[i] = (float)i / 24;
    image_layer layers[2] = {{"beauty", px}, {"mask", px}};
    char path[512];
    mtl_error err = {{0}};
    snprintf(path, sizeof path, "%s/rgb.exr", dir);
    CHECK_MSG(image_write_exr(path, 4, 2, layers, 1, &err) == 0, "%s", err.message);
    snprintf(path, sizeof path, "%s/six.exr", dir);
    CHECK_MSG(image_write_exr(path, 4, 2, layers, 2, &err) == 0, "%s", err.message);
}

/* Write `text` to DIR/NAME and compile it. */
static int compile_file(const char *name, const char *text, mtl_block *out)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs(text, f);
    fclose(f);
    mtl_compiler_reset(cc);
    int rc = mtl_compiler_compile(cc, path, NULL, out);
    if (rc != 0 && getenv("MTL_TEST_VERBOSE"))
        mtl_diags_print(mtl_compiler_diags(cc), mtl_compiler_sources(cc), stderr);
    return rc;
}

/* The first error's message contains `needle` at line:column. */
static void expect_error(const char *text, const char *needle, uint32_t line, uint32_t column)
{
    mtl_block b;
    CHECK(compile_file("bad.mtl", text, &b) != 0);
    const mtl_diags *d = mtl_compiler_diags(cc);
    CHECK(d->count > 0);
    if (d->count == 0) return;
    CHECK_MSG(strstr(d->items[0].message, needle) != NULL, "'%s' lacks '%s'",
              d->items[0].message, needle);
    uint32_t l = 0, col = 0;
    mtl_sources_position(mtl_compiler_sources(cc), d->items[0].span.source,
                         d->items[0].span.offset, &l, &col);
    CHECK_EQ_INT(l, line);
    CHECK_EQ_INT(col, column);
}

typedef struct seen {
    int calls;
    uint32_t texture[4];
    float s[4], t[4], dsdx[4];
    int first[4], channels[4];
} seen;

static int lookup(void *user, uint32_t texture, float s, float t, float dsdx, float dtdx,
                  float dsdy, float dtdy, int first, int channels, float *out)
{
    seen *w = user;
    if (w->calls < 4) {
        w->texture[w->calls] = texture, w->s[w->calls] = s, w->t[w->calls] = t;
        w->dsdx[w->calls] = dsdx, w->first[w->calls] = first, w->channels[w->calls] = channels;
    }
    w->calls++;
    for (int c = 0; c < channels; c++) out[c] = 0.1f * (float)(first + c + 1);
    return 0;
}

static void test_texture_block(void)
{
    mtl_block b;
    const char *text =
        "material Base { diffuse { diffuseColor = rgb(0.8, 0.1, 0.1); } }\n"
        "material Decal { diffuse { diffuseColor = texture(\"rgb.exr\", colorspace:"
        " \"srgb_texture\", scale: 2, offset: 0.5); } }\n"
        "surface S = Decal mask texture(\"./rgb.exr\", channel: \"g\") over Base;\n";
    CHECK_EQ_INT(compile_file("decal.mtl", text, &b), 0);
    const mtl_program *p = &b.program;
    CHECK_EQ_INT(p->texture_count, 2);
    char real[1024];
    CHECK(realpath(dir, real) != NULL);
    char want[1100];
    snprintf(want, sizeof want, "%s/rgb.exr", real);
    CHECK_STR(mtl_block_string(&b, p->textures[0].path), want);
    CHECK_STR(mtl_block_string(&b, p->textures[0].colorspace), "srgb_texture");
    CHECK_EQ_INT(p->textures[0].channels, 3);
    CHECK_STR(mtl_block_string(&b, p->textures[1].colorspace), "raw"); /* a channel: data */
    /* Run it: the colour at s = 2u + 0.5, the mask from channel 1 at (u, v). */
    seen w;
    memset(&w, 0, sizeof w);
    mtl_texture_sampler ts = {&w, lookup};
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.u = 0.25f, sp.v = 0.5f, sp.dudx = 0.01f;
    mtl_params out;
    CHECK_EQ_INT(mtl_pattern_run(&b, &sp, &ts, &out), 0);
    CHECK_EQ_INT(w.calls, 2);
    int colour = w.channels[0] == 3 ? 0 : 1, mask = 1 - colour;
    CHECK_EQ_INT(w.channels[colour], 3);
    CHECK_NEAR(w.s[colour], 1.0, 1e-7);
    CHECK_NEAR(w.t[colour], 1.5, 1e-7);
    CHECK_NEAR(w.dsdx[colour], 0.02, 1e-8);
    CHECK_EQ_INT(w.first[mask], 1);
    CHECK_EQ_INT(w.channels[mask], 1);
    CHECK_NEAR(w.s[mask], 0.25, 0);
    /* mask 0.2 of the texel (0.1, 0.2, 0.3) over the base */
    CHECK_NEAR(out.diffuseColor.r, 0.8 + (0.1 - 0.8) * 0.2, 1e-6);
    CHECK_NEAR(out.diffuseColor.b, 0.1 + (0.3 - 0.1) * 0.2, 1e-6);
    /* no sampler: the mask reads 1 and the colour magenta */
    CHECK_EQ_INT(mtl_pattern_run(&b, &sp, NULL, &out), 2);
    CHECK(out.diffuseColor.r == 1 && out.diffuseColor.g == 0 && out.diffuseColor.b == 1);
    /* the file form keeps the table */
    char path[512];
    snprintf(path, sizeof path, "%s/decal.mtlb", dir);
    mtl_error err = {{0}};
    CHECK_MSG(mtl_block_write_file(&b, path, &err) == 0, "%s", err.message);
    mtl_block back;
    CHECK_MSG(mtl_block_read_file(path, &back, &err) == 0, "%s", err.message);
    CHECK(memcmp(&back, &b, sizeof b) == 0);
    unlink(path);
    /* a six-channel image: channel 3 exists, the table keeps its 6 channels */
    CHECK_EQ_INT(compile_file("six.mtl", "material M { diffuse { diffuseGain ="
                              " texture(\"six.exr\", channel: 3); } }", &b), 0);
    CHECK_EQ_INT(b.program.textures[0].channels, 6);
}

static void test_texture_errors(void)
{
    expect_error("material M { diffuse { diffuseColor = texture(\"nope.exr\","
                 " colorspace: \"raw\"); } }", "cannot find texture 'nope.exr'", 1, 47);
    expect_error("material M { diffuse { diffuseColor = texture(\"rgb.exr\","
                 " colorspace: \"srgb_textur\"); } }",
                 "colorspace: unknown colour space 'srgb_textur'", 1, 70);
    expect_error("material M {\n diffuse { diffuseGain = texture(\"rgb.exr\", channel: \"a\"); } }",
                 "texture 'rgb.exr' has 3 channels; it has no channel 3 ('a')", 2, 54);
    expect_error("material M { diffuse { diffuseColor = texture(\"rgb.exr\"); } }",
                 "texture() of colour channels needs colorspace:", 1, 39);
    expect_error("material M { diffuse { diffuseGain = texture(\"rgb.exr\", channel: 0,"
                 " colorspace: \"srgb_texture\"); } }",
                 "a single texture channel is data", 1, 81);
    expect_error("material M { diffuse { diffuseGain = texture(\"rgb.exr\", chanel: 0); } }",
                 "texture() has no option 'chanel'; did you mean 'channel'?", 1, 57);
    expect_error("material M { diffuse { diffuseGain = texture(\"rgb.exr\", channel: 0,"
                 " scale: uv.x); } }", "texture() option 'scale' is a constant float", 1, 76);
    expect_error("material M { diffuse { diffuseGain = texture(rgb, channel: 0); } }",
                 "texture() takes the image file as a string first", 1, 46);
    expect_error("material M { diffuse { diffuseGain = texture(\"rgb.exr\", channel: 0) + uv; } }",
                 "'diffuseGain' is a float, found a 2-vector (uv)", 1, 38);
    expect_error("material M { diffuse { diffuseGain = texture(\"rgb.exr\","
                 " colorspace: \"raw\"); } }", "'diffuseGain' is a float, found a color", 1, 38);
}

int main(void)
{
    snprintf(dir, sizeof dir, "/tmp/mtl_texture_test_XXXXXX");
    if (!mkdtemp(dir)) return 1;
    cc = mtl_compiler_create(NULL);
    if (!cc) return 1;
    write_images();
    test_texture_block();
    test_texture_errors();
    mtl_compiler_destroy(&cc);
    const char *files[] = {"rgb.exr", "six.exr", "decal.mtl", "six.mtl", "bad.mtl"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", dir, files[i]);
        unlink(path);
    }
    rmdir(dir);
    return test_summary("test_texture_lower");
}
