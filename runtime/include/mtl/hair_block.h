/*
 * mtl/hair_block.h - a hair block (mtl/block.h, kind MTL_BLOCK_HAIR) as the
 * parameters of the fibre model of mtl/hair.h.
 *
 * The schema's hair group (lobe "hair" of mtl/schema.h: hairColorSource,
 * hairColor, ..., hairGainTRT) holds one field of mtl_hair_params each, with
 * the same defaults and documented ranges, so a hair block converts field by
 * field. A block whose hair parameters vary over the surface has a pattern
 * program: run it per shading point (mtl_pattern_run of mtl/pattern.h) and
 * convert its output with mtl_hair_params_from.
 *
 * Thread safety: pure functions of their arguments; nothing allocates.
 */
#ifndef MTL_HAIR_BLOCK_H
#define MTL_HAIR_BLOCK_H

#include "mtl/block.h"
#include "mtl/error.h"
#include "mtl/hair.h"
#include "mtl/schema.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The fibre parameters of flat parameters p (a hair block's params, or what
 * its pattern program made of them at a point): every hair field copied, the
 * enums by index (their word orders are those of mtl_hair_color_source and
 * mtl_hair_residual_model). An enum index outside its set becomes the
 * default. The surface lobes' and global parameters are not read. */
void mtl_hair_params_from(const mtl_params *p, mtl_hair_params *out);

/* The fibre parameters of block b's constants. Returns 0, or -1 with a
 * message when b is not a hair block (its kind is MTL_BLOCK_SURFACE); *out
 * is then mtl_hair_params_default. Slots that b's program writes hold their
 * defaults in b->params (mtl/block.h): for such a block the result is the
 * block without its variation. */
int mtl_hair_params_from_block(const mtl_block *b, mtl_hair_params *out, mtl_error *err);

#ifdef __cplusplus
}
#endif

#endif /* MTL_HAIR_BLOCK_H */
