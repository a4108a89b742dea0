/*
 * tests/compile_util.h - compile one surface of a .mtl file for a test:
 * the compiler's diagnostics go to stderr and a failed compile is a failed
 * check. Include after harness.h.
 */
#ifndef MTL_TEST_COMPILE_UTIL_H
#define MTL_TEST_COMPILE_UTIL_H

#include "harness.h"
#include "mtl/compiler.h"

/* Compile `surface` of the file at path (NULL: the file's own surface or material) into
 * *out; 0, or -1 after a failed check. */
static int compile_surface_file(const char *path, const char *surface, mtl_block *out)
{
    mtl_compiler *c = mtl_compiler_create(NULL);
    int rc = c ? mtl_compiler_compile(c, path, surface, out) : -1;
    if (rc != 0 && c) mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), stderr);
    mtl_compiler_destroy(&c);
    CHECK_MSG(rc == 0, "%s did not compile", surface ? surface : path);
    return rc;
}

#endif /* MTL_TEST_COMPILE_UTIL_H */
