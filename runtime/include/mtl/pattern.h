/*
 * mtl/pattern.h - the pattern VM: running a block's pattern program at one
 * shading point.
 *
 * A block (mtl/block.h) holds its constant parameters and, for what varies
 * over the surface (uv expressions, textures), a straight-line register
 * program that overwrites some parameter slots. mtl_pattern_run copies the
 * block's parameters and runs the program on the copy; mtl_bsdf_setup
 * (mtl/bsdf.h) does so by itself for a block whose program is not empty, so
 * renderers call this only to inspect the values (tools, AOVs, tests).
 *
 * Guarantees: no allocation, no locks, no global state; at most
 * MTL_PROGRAM_MAX_REGISTERS floats of stack. Every value written is finite and
 * inside its parameter's documented range [lo, hi] (mtl/schema.h): NaN or
 * infinite inputs, texels or intermediate results never reach a parameter.
 * The program must come from a validated block (mtl_block_validate; every
 * block the reader or the compiler returns is), which is what lets the VM
 * skip all index checks.
 *
 * Textures: the program reads them only through the sampler the caller
 * passes. A lookup that fails (the sampler returns -1) or that has no sampler
 * (NULL) gives a visible error value instead of a texel: channel k of the
 * result is k-th of (1, 0, 1, 1, 1, ...), so a colour reads magenta (1, 0, 1),
 * a single-channel (scalar) read, such as a mask, reads 1, and a slope-moment
 * map (five channels) reads a strong tilt along the tangent with slope
 * variance 0 along it and 1 across, a visibly wrong highlight. A texel the sampler
 * returns that is not finite reads 0.
 *
 * Thread safety: reentrant; a block may be run by any number of threads at
 * once. The sampler is called from the calling thread; it must be safe to call
 * from every thread that runs programs with it.
 */
#ifndef MTL_PATTERN_H
#define MTL_PATTERN_H

#include <stdint.h>

#include "mtl/block.h"
#include "mtl/schema.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Filtered texture lookups for pattern programs. Zero-filled (lookup NULL)
 * is a sampler that fails every lookup. */
typedef struct mtl_texture_sampler {
    void *user; /* passed to lookup as is */
    /* Filtered lookup of entry `texture` (an index in the block's
     * mtl_program.textures) at texture coordinates (s, t), with the screen
     * derivatives ds/dx, dt/dx, ds/dy, dt/dy of the coordinates (the filter
     * footprint; all 0: a point sample). Writes `channels` floats (1..4), the
     * texture's channels first_channel .. first_channel + channels - 1, into
     * out, colour channels already converted to the working space lin_rec709
     * from the entry's colour space. Returns 0, or -1 when the texture is
     * unavailable (out is then ignored). */
    int (*lookup)(void *user, uint32_t texture, float s, float t, float dsdx, float dtdx,
                  float dsdy, float dtdy, int first_channel, int channels, float *out);
} mtl_texture_sampler;

struct mtl_shading_point; /* mtl/bsdf.h */

/* Run block's program at `sp` (its u, v and uv derivatives dudx, dvdx, dudy,
 * dvdy; NULL: all 0) into *out: *out becomes a copy of block->params, then the
 * program stores its slots into it. `textures` may be NULL (every texture
 * reads the error value). For a block with an empty program *out is only the
 * copy. Returns the number of texture lookups that failed (0 when all
 * succeeded or there were none), so that the caller can warn. */
int mtl_pattern_run(const mtl_block *block, const struct mtl_shading_point *sp,
                    const mtl_texture_sampler *textures, mtl_params *out);

#ifdef __cplusplus
}
#endif

#endif /* MTL_PATTERN_H */
