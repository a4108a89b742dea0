/*
 * compiler/src/cli_sandbox.c - `--sandbox DIR` for blocks read from .mtlb
 * files: the compiler checks imports and texture() files as it compiles
 * (compiler/src/sandbox.c); a block file carries resolved texture paths, which
 * are checked here before anything opens them, by the same walk
 * (sandbox_walk.h), which looks at nothing outside the folders.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "sandbox_walk.h"

/* See cli.h. A texture file that is not there is left to the texture system,
 * which reports it when the block is used. */
int cli_sandbox_check_block(const cli_args *args, const char *path, const mtl_block *b)
{
    if (args->sandbox_dir_count == 0) return CLI_EXIT_OK;
    char **roots = calloc(args->sandbox_dir_count, sizeof *roots);
    if (!roots) {
        cli_input_error("%s: out of memory", path);
        return CLI_EXIT_INPUT;
    }
    for (uint32_t i = 0; i < args->sandbox_dir_count; i++)
        roots[i] = realpath(args->sandbox_dirs[i], NULL);
    int status = CLI_EXIT_OK;
    for (uint32_t i = 0; i < b->program.texture_count && status == CLI_EXIT_OK; i++) {
        const char *tex = mtl_block_string(b, b->program.textures[i].path);
        if (!tex) continue;
        sandbox_walk_result w;
        char *cwd = tex[0] == '/' ? NULL : realpath(".", NULL);
        sandbox_walk(roots, args->sandbox_dir_count, cwd, tex, &w);
        free(cwd);
        if (w.outcome != SANDBOX_ESCAPED) continue;
        cli_input_error("%s: texture %u '%s' is outside the sandbox (%s leads to '%s')", path,
                        i, tex, sandbox_escape_phrase(w.how), w.path);
        status = CLI_EXIT_INPUT;
    }
    for (uint32_t i = 0; i < args->sandbox_dir_count; i++) free(roots[i]);
    free(roots);
    return status;
}
