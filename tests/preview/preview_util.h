/*
 * tests/preview/preview_util.h - helpers shared by the preview renderer's
 * tests: the sample-count scale, blocks built by parameter name, and pixel
 * statistics.
 */
#ifndef MTL_TEST_PREVIEW_UTIL_H
#define MTL_TEST_PREVIEW_UTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "harness.h"
#include "mtl/block.h"
#include "mtl/preview.h"

/* MTL_STAT_SCALE (tests/run.sh sets 0.05 for sanitizer builds): the factor
 * on every sample count; default 1, clamped to [1e-4, 100]. */
static inline double preview_stat_scale(void)
{
    const char *s = getenv("MTL_STAT_SCALE");
    double v = s && s[0] ? strtod(s, NULL) : 1.0;
    if (!(v >= 1e-4)) v = s && s[0] ? 1e-4 : 1.0;
    return v > 100 ? 100 : v;
}

/* `spp` scaled, and never below `floor_spp` (the fewest samples a per-pixel
 * variance estimate is still worth something with). */
static inline uint32_t preview_scaled_spp(uint32_t spp, uint32_t floor_spp)
{
    double v = floor(spp * preview_stat_scale() + 0.5);
    return v < floor_spp ? floor_spp : (uint32_t)v;
}

/* Set one parameter by name, failing the test on error. */
static inline void set_param(mtl_block *b, const char *name, const char *value)
{
    mtl_error err = {{0}};
    int rc = mtl_block_set_param(b, name, value, NULL, &err);
    CHECK_MSG(rc == 0, "set %s=%s: %s", name, value, err.message);
}

/* A white Lambert: diffuse gain 1, colour 1, nothing else. */
static inline void white_lambert(mtl_block *b)
{
    mtl_block_init(b);
    set_param(b, "diffuseGain", "1");
    set_param(b, "diffuseColor", "1");
}

/* A smooth, white, non-absorbing glass of IOR 1.5 and nothing else. */
static inline void white_glass(mtl_block *b)
{
    mtl_block_init(b);
    set_param(b, "diffuseGain", "0");
    set_param(b, "reflectionGain", "1");
    set_param(b, "refractionGain", "1");
    set_param(b, "refractionColor", "1");
    set_param(b, "glassRoughness", "0");
    set_param(b, "glassIor", "1.5");
}

/* Render one block; fails the test (and returns -1) on error. */
static inline int render_one(const mtl_block *b, const mtl_preview_options *o,
                             mtl_preview_image *img)
{
    mtl_error err = {{0}};
    const mtl_block *blocks[1] = {b};
    int rc = mtl_preview_render(blocks, 1, o, img, &err);
    CHECK_MSG(rc == 0, "mtl_preview_render returned %d: %s", rc, err.message);
    return rc == 0 ? 0 : -1;
}

#endif /* MTL_TEST_PREVIEW_UTIL_H */
