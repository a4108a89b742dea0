/*
 * block_internal.h - what the block's source files share (not installed).
 */
#ifndef MTL_BLOCK_INTERNAL_H
#define MTL_BLOCK_INTERNAL_H

#include "mtl/block.h"

/* Check b->program (mtl_block_validate's program part): 0, or -1 with a
 * message naming the first bad op, register, slot or texture. */
int program_validate(const mtl_block *b, mtl_error *err);

#endif /* MTL_BLOCK_INTERNAL_H */
