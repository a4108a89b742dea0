/*
 * compiler/src/sandbox.c - the sandbox of a compile (mtl_compile_options
 * sandbox_dirs, `mtl ... --sandbox DIR`): imports and texture() files may
 * only resolve inside the given folders or the stdlib folder.
 *
 * Paths are resolved by sandbox_walk (sandbox_walk.h), which never asks the
 * file system about anything outside the roots: a path that escapes by '..',
 * by being absolute, from a search folder outside or through a symbolic link
 * is refused whether or not what it points at exists, so the messages tell
 * nothing about files outside the sandbox. The message says which way the
 * path escaped and where it leads, spelled from the path as written and the
 * texts of the links it went through.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "sandbox_walk.h"

/* Copy of realpath(p), or NULL when p does not exist (or out of memory). */
static char *canonical(const char *p)
{
    return p ? realpath(p, NULL) : NULL;
}

/* Canonical roots: every sandbox folder, then the stdlib folder. */
int sandbox_init(mtl_compiler *c, const char *stdlib)
{
    uint32_t n = c->opt.sandbox_dir_count;
    if (n == 0 || !c->opt.sandbox_dirs) return 0;
    c->sandbox_roots = calloc(n + 1, sizeof(char *));
    if (!c->sandbox_roots) return -1;
    for (uint32_t i = 0; i < n; i++) c->sandbox_roots[i] = canonical(c->opt.sandbox_dirs[i]);
    c->sandbox_roots[n] = canonical(stdlib);
    c->sandbox_root_count = n + 1;
    return 0;
}

void sandbox_free(mtl_compiler *c)
{
    for (uint32_t i = 0; i < c->sandbox_root_count; i++) free(c->sandbox_roots[i]);
    free(c->sandbox_roots);
    c->sandbox_roots = NULL;
    c->sandbox_root_count = 0;
}

/* See internal.h. */
int sandbox_resolve(mtl_compiler *c, mtl_span span, const char *what, const char *name,
                    const char *folder, char **real)
{
    *real = NULL;
    char *dir = name[0] == '/' ? NULL : canonical(folder && *folder ? folder : ".");
    if (name[0] != '/' && !dir) return 0; /* no such folder: nothing is found in it */
    sandbox_walk_result w;
    sandbox_walk(c->sandbox_roots, c->sandbox_root_count, dir, name, &w);
    free(dir);
    if (w.outcome == SANDBOX_FOUND) {
        *real = strdup(w.path);
        return *real ? 1 : 0;
    }
    if (w.outcome == SANDBOX_MISSING) return 0;
    if (w.how == SANDBOX_BY_LINK_LOOP)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                        "%s '%s' is refused by the sandbox: more than %d symbolic links, the "
                        "last at '%s'", what, name, SANDBOX_MAX_LINKS, w.path);
    else if (w.how == SANDBOX_BY_SEARCH_DIR)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                        "%s '%s' is outside the sandbox: the search folder '%s' leads to '%s'",
                        what, name, folder && *folder ? folder : ".", w.path);
    else
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                        "%s '%s' is outside the sandbox: %s leads to '%s'", what, name,
                        sandbox_escape_phrase(w.how), w.path);
    return -1;
}
