/*
 * test_preview_pattern.c - the preview passes each hit's uv to a block's
 * pattern program: a ball whose blue layer has mask smoothstep(0.24, 0.26,
 * uv.x) is red on the left of the image and blue on the right (the visible
 * face spans u from 0 at the left to 0.5 at the right); each side is the
 * constant red or blue ball's, up to noise.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "harness.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"
#include "preview_util.h"

#define SIZE 48

static const char lib[] = "material Red { diffuse { diffuseColor = rgb(0.8, 0.05, 0.05); } }\n"
                          "material Blue { diffuse { diffuseColor = rgb(0.05, 0.05, 0.8); } }\n";

static int compile(const char *surface, mtl_block *b)
{
    char text[512];
    snprintf(text, sizeof text, "%ssurface S = %s;\n", lib, surface);
    mtl_compiler *c = mtl_compiler_create(NULL);
    int rc = c ? mtl_compiler_compile_text(c, "split.mtl", text, strlen(text), NULL, b) : -1;
    mtl_compiler_destroy(&c);
    CHECK_MSG(rc == 0, "%s did not compile", surface);
    return rc;
}

/* Mean red and blue of the ball's pixels in columns [x0, x1) of the middle rows. */
static void side_means(const mtl_preview_image *img, uint32_t x0, uint32_t x1, double *r,
                       double *b)
{
    double sr = 0, sb = 0;
    uint32_t n = 0;
    for (uint32_t y = SIZE / 3; y < 2 * SIZE / 3; y++)
        for (uint32_t x = x0; x < x1; x++) {
            const float *p = img->beauty + 3 * ((size_t)y * img->width + x);
            sr += p[0], sb += p[2];
            n++;
        }
    *r = sr / n;
    *b = sb / n;
}

int main(void)
{
    mtl_block split, red, blue;
    if (compile("Blue mask smoothstep(0.24, 0.26, uv.x) over Red", &split) ||
        compile("Red", &red) || compile("Blue", &blue))
        return test_summary("test_preview_pattern");
    CHECK(split.program.op_count > 0);
    CHECK_EQ_INT(red.program.op_count, 0);
    mtl_preview_options o;
    memset(&o, 0, sizeof o);
    o.width = o.height = SIZE;
    o.spp = preview_scaled_spp(64, 8);
    o.threads = 2;
    o.ground = MTL_PREVIEW_GROUND_OFF;
    const mtl_block *blocks[3] = {&split, &red, &blue};
    mtl_preview_image img[3];
    memset(img, 0, sizeof img);
    mtl_error err = {{0}};
    for (int i = 0; i < 3; i++)
        CHECK_MSG(mtl_preview_render(&blocks[i], 1, &o, &img[i], &err) == 0, "%s", err.message);
    /* columns a little off the ball's middle on each side */
    uint32_t l0 = SIZE / 4, l1 = SIZE / 2 - SIZE / 12, r0 = SIZE / 2 + SIZE / 12, r1 = 3 * SIZE / 4;
    double r[3][2], b[3][2];
    for (int i = 0; i < 3; i++) {
        side_means(&img[i], l0, l1, &r[i][0], &b[i][0]);
        side_means(&img[i], r0, r1, &r[i][1], &b[i][1]);
    }
    printf("left  red %.4f blue %.4f | right red %.4f blue %.4f (split)\n", r[0][0], b[0][0],
           r[0][1], b[0][1]);
    CHECK(r[0][0] > 4 * b[0][0]); /* red on the left */
    CHECK(b[0][1] > 4 * r[0][1]); /* blue on the right */
    /* the split's sides are the constant balls' sides, within 10 % noise */
    CHECK_NEAR(r[0][0], r[1][0], 0.1 * r[1][0]);
    CHECK_NEAR(b[0][1], b[2][1], 0.1 * b[2][1]);
    for (int i = 0; i < 3; i++) mtl_preview_image_free(&img[i]);
    return test_summary("test_preview_pattern");
}
