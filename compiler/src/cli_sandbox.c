/*
 * compiler/src/cli_sandbox.c - `--sandbox DIR` for blocks read from .mtlb
 * files: the compiler checks imports and texture() files as it compiles
 * (compiler/src/sandbox.c); a block file carries resolved texture paths, which
 * are checked here before anything opens them.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* Whether canonical `real` is inside some --sandbox folder. */
static int inside_sandbox(const cli_args *args, const char *real)
{
    for (uint32_t i = 0; i < args->sandbox_dir_count; i++) {
        char *root = realpath(args->sandbox_dirs[i], NULL);
        size_t n = root ? strlen(root) : 0;
        int in = root && strncmp(root, real, n) == 0 &&
                 (real[n] == '\0' || real[n] == '/' || (n == 1 && root[0] == '/'));
        free(root);
        if (in) return 1;
    }
    return 0;
}

/* See cli.h. A texture file that does not exist is left to the texture
 * system, which reports it when the block is used. */
int cli_sandbox_check_block(const cli_args *args, const char *path, const mtl_block *b)
{
    if (args->sandbox_dir_count == 0) return CLI_EXIT_OK;
    for (uint32_t i = 0; i < b->program.texture_count; i++) {
        const char *tex = mtl_block_string(b, b->program.textures[i].path);
        if (!tex) continue;
        char *real = realpath(tex, NULL);
        int ok = !real || inside_sandbox(args, real);
        if (!ok)
            cli_input_error("%s: texture %u '%s' is outside the sandbox (it leads to '%s')",
                            path, i, tex, real);
        free(real);
        if (!ok) return CLI_EXIT_INPUT;
    }
    return CLI_EXIT_OK;
}
