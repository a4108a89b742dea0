/*
 * mtl/compiler.h - compile .mtl text into flat PxrSurface blocks.
 *
 * One mtl_compiler holds the sources, arena and diagnostics of one compile at a
 * time; call mtl_compiler_reset between compiles to reuse it (batch pipelines).
 * Diagnostics are data: the library never prints; callers print them with
 * mtl_diags_print (mtl/lang.h). Thread safety: a compiler is used by one thread
 * at a time; distinct compilers are independent.
 */
#ifndef MTL_COMPILER_H
#define MTL_COMPILER_H

#include <stdint.h>

#include "mtl/block.h"
#include "mtl/lang.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Limits of one compile (docs/robustness.md). Past each, the compile fails
 * with an error at the first construct beyond the limit, so that no input
 * makes a compile slow or large; with the parser's (mtl/lang.h:
 * MTL_SOURCE_MAX_BYTES, MTL_PARSE_MAX_DEPTH, MTL_PARSE_MAX_EXPR_HEIGHT) and
 * the block's (mtl/block.h: MTL_PROGRAM_MAX_OPS ...) they bound its work. */
#define MTL_COMPILE_MAX_FILES 1024       /* distinct files loaded, the main file included */
#define MTL_COMPILE_MAX_IMPORT_DEPTH 64  /* length of an import chain */
#define MTL_COMPILE_MAX_PARAMS 1024      /* parameters of one material */
#define MTL_COMPILE_MAX_ENUM_WORDS 256   /* words of one enum parameter */
#define MTL_COMPILE_MAX_LAYERS 1024      /* layers of one surface */
#define MTL_COMPILE_MAX_OVERRIDES 1024   /* overrides of one layer */

/* Options; all-zero is valid and means the defaults written per field. */
typedef struct mtl_compile_options {
    const char *const *import_dirs; /* searched after the importing file's folder */
    uint32_t import_dir_count;
    const char *stdlib_dir;  /* NULL: $MTL_STDLIB_DIR, else the installed library,
                                else the source tree's stdlib_materials/ */
    const char *ocio_config; /* NULL: $OCIO, else the config.ocio mtl ships */
    uint32_t max_errors;     /* errors kept per compile; 0: 20 */
    int warnings_as_errors;  /* non-zero: a warning fails the compile */
    /* The sandbox (docs/robustness.md): when sandbox_dir_count > 0, an import or a
     * texture() file may only resolve, after symbolic links, to a file inside one
     * of these folders or the stdlib folder; anything else is an error at the
     * path's span. The main file itself is not checked. A folder that does not
     * exist admits nothing. 0: no sandbox. */
    const char *const *sandbox_dirs;
    uint32_t sandbox_dir_count;
} mtl_compile_options;

typedef struct mtl_compiler mtl_compiler;

/* One layer of the last compiled surface (mtl_compiler_layer_info). The
 * strings belong to the compiler and stay valid until its next reset. */
typedef struct mtl_layer_info {
    const char *material;  /* the layer's material name, NUL-terminated; for a file with no
                              surface, its single material */
    float mask;            /* the layer's constant mask, folded and clamped to [0, 1]; 1 when
                              the layer has no `mask`; -1 when the mask varies over the
                              surface (uv, textures: the block's pattern program computes it) */
    uint32_t line, column; /* 1-based line and byte column of the layer's material name in
                              `file` */
    const char *file;      /* the source the layer is written in: its path as given or
                              resolved, or the name given to mtl_compiler_compile_text */
} mtl_layer_info;

/* A new compiler, or NULL when out of memory. `opt` may be NULL; its strings
 * are copied. */
mtl_compiler *mtl_compiler_create(const mtl_compile_options *opt);

/* Free the compiler and set *c to NULL (no-op on NULL). */
void mtl_compiler_destroy(mtl_compiler **c);

/* Forget the sources, diagnostics and arena of the previous compile. */
void mtl_compiler_reset(mtl_compiler *c);

/* Parse and check the file at `path` and everything it imports, and lower
 * every surface in it (or its single material) without keeping the blocks.
 * Returns 0 when there were no errors. */
int mtl_compiler_check(mtl_compiler *c, const char *path);

/* Compile one surface of the file at `path` into *out. `surface` names it; NULL
 * takes the first surface of the file, or, when the file has no surface and
 * exactly one material, a one-layer surface of that material. Returns 0 on
 * success, -1 when there were errors (see mtl_compiler_diags). */
int mtl_compiler_compile(mtl_compiler *c, const char *path, const char *surface,
                         mtl_block *out);

/* As mtl_compiler_compile, for text in memory; `name` is its path in
 * diagnostics and imports resolve relative to the current folder. */
int mtl_compiler_compile_text(mtl_compiler *c, const char *name, const char *text,
                              size_t length, const char *surface, mtl_block *out);

/* The diagnostics and the sources they point into, valid until the next reset. */
const mtl_diags *mtl_compiler_diags(const mtl_compiler *c);
const mtl_sources *mtl_compiler_sources(const mtl_compiler *c);

/* Names of the surfaces the last compiled or checked main file defines, in
 * source order; valid until the next reset. */
uint32_t mtl_compiler_surface_count(const mtl_compiler *c);
const char *mtl_compiler_surface_name(const mtl_compiler *c, uint32_t index);

/* The layers of the surface the last mtl_compiler_compile or
 * mtl_compiler_compile_text compiled, bottom to top. Both are valid after a
 * compile that returned 0 until the next reset (or compile); after a failed
 * compile, a check or a reset there are none: the count is 0. */
uint32_t mtl_compiler_layer_count(const mtl_compiler *c);

/* Fill *out with layer `index` (0: the bottom layer) of the last compiled
 * surface. Returns 0, or -1 (and *out untouched) when index >= the count. */
int mtl_compiler_layer_info(const mtl_compiler *c, uint32_t index, mtl_layer_info *out);

#ifdef __cplusplus
}
#endif

#endif /* MTL_COMPILER_H */
