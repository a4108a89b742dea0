/*
 * examples/batch_compile.c - compile many .mtl files into .mtlb blocks with
 * one reusable compiler, using only the public API (pkg-config mtl).
 *
 *   batch_compile OUT_DIR FILE.mtl...
 *
 * Each FILE's default surface is written to OUT_DIR/<surface>.mtlb. Diagnostics
 * go to stderr; the exit code is 1 when any file failed.
 */
#include <stdio.h>
#include <stdlib.h>

#include <mtl/compiler.h>

static int compile_one(mtl_compiler *c, const char *out_dir, const char *path, mtl_block *b)
{
    int rc = mtl_compiler_compile(c, path, NULL, b);
    mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), stderr);
    if (rc != 0) return 1;
    char out[4096];
    snprintf(out, sizeof out, "%s/%s.mtlb", out_dir, b->surface);
    mtl_error err;
    if (mtl_block_write_file(b, out, &err) != 0) {
        fprintf(stderr, "batch_compile: %s\n", err.message);
        return 1;
    }
    printf("%s -> %s (lobes 0x%03x)\n", path, out, (unsigned)b->active_lobes);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: batch_compile OUT_DIR FILE.mtl...\n");
        return 2;
    }
    mtl_compiler *c = mtl_compiler_create(NULL);
    mtl_block *b = malloc(sizeof *b);
    if (!c || !b) return 1;
    int failed = 0;
    for (int i = 2; i < argc; i++) failed |= compile_one(c, argv[1], argv[i], b);
    free(b);
    mtl_compiler_destroy(&c);
    return failed;
}
