/*
 * fuzz_compile.c - libFuzzer target for the whole compiler
 * (mtl_compiler_compile_text): any text either compiles to a block that
 * validates and survives an encode / decode round trip bit for bit, or fails
 * with at least one error diagnostic that prints. Never a crash or a hang.
 *
 * The compile is sandboxed (mtl_compile_options sandbox_dirs) to the source
 * tree's stdlib_materials/, which is also its stdlib folder: imports of the
 * standard materials work, any other import or texture() file is refused,
 * so a fuzzed input reads nothing else from the disk.
 * Built with -Dfuzzers=true (clang); the normal build replays the corpus
 * (replay.c). Run: build-fuzz/tests/fuzz/fuzz_compile CORPUS -max_total_time=60
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mtl/block.h"
#include "mtl/compiler.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define STDLIB MTL_SOURCE_DIR "/stdlib_materials"

static mtl_compiler *make_compiler(void)
{
    static const char *const roots[1] = {STDLIB};
    mtl_compile_options opt;
    memset(&opt, 0, sizeof opt);
    opt.stdlib_dir = STDLIB;
    opt.sandbox_dirs = roots;
    opt.sandbox_dir_count = 1;
    return mtl_compiler_create(&opt);
}

static void check_block(const mtl_block *b)
{
    static mtl_block again;
    static unsigned char image[1 << 20];
    mtl_error err;
    if (mtl_block_validate(b, &err) != 0) abort();
    size_t n = mtl_block_encode(b, image, sizeof image, &err);
    if (n == 0 || mtl_block_decode(image, n, "again", &again, &err) != 0) abort();
    if (memcmp(b, &again, sizeof *b) != 0) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static mtl_compiler *c;
    static mtl_block block;
    static FILE *sink;
    if (!c) c = make_compiler();
    if (!sink) sink = fopen("/dev/null", "w");
    if (!c) abort();
    mtl_block_init(&block);
    int rc = mtl_compiler_compile_text(c, "fuzz.mtl", (const char *)data, size, NULL, &block);
    const mtl_diags *d = mtl_compiler_diags(c);
    if (rc == 0)
        check_block(&block);
    else if (d->errors == 0 && !d->out_of_memory)
        abort(); /* a failed compile always says why */
    if (sink) mtl_diags_print(d, mtl_compiler_sources(c), sink);
    mtl_compiler_reset(c);
    return 0;
}
