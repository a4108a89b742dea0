/*
 * compiler/src/sandbox.c - the sandbox of a compile (mtl_compile_options
 * sandbox_dirs, `mtl ... --sandbox DIR`): imports and texture() files may
 * only resolve inside the given folders or the stdlib folder.
 *
 * Containment is decided on canonical paths (realpath: no '.', '..' or
 * symbolic link left), so a path that escapes by '..', by being absolute or
 * through a symbolic link is caught the same way; the message then says
 * which of these it was, from the path as written.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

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

/* Whether canonical `real` is `root` or inside it. */
static int inside(const char *root, const char *real)
{
    size_t n = strlen(root);
    if (strncmp(root, real, n) != 0) return 0;
    return real[n] == '\0' || real[n] == '/' || (n == 1 && root[0] == '/');
}

static int allowed(const mtl_compiler *c, const char *real)
{
    for (uint32_t i = 0; i < c->sandbox_root_count; i++)
        if (c->sandbox_roots[i] && inside(c->sandbox_roots[i], real)) return 1;
    return 0;
}

/* Whether the path as written has a '..' segment. */
static int has_dotdot(const char *name)
{
    for (const char *p = name; (p = strstr(p, "..")); p += 2)
        if ((p == name || p[-1] == '/') && (p[2] == '\0' || p[2] == '/')) return 1;
    return 0;
}

/* How `name`, found as `joined` (search folder + "/" + name), escaped: from
 * its spelling, else from where the search started. */
static void escape_kind(const mtl_compiler *c, const char *name, const char *joined,
                        char *out, size_t cap)
{
    if (name[0] == '/') {
        snprintf(out, cap, "an absolute path");
        return;
    }
    if (has_dotdot(name)) {
        snprintf(out, cap, "'..'");
        return;
    }
    size_t jl = strlen(joined), nl = strlen(name);
    size_t dl = jl > nl ? jl - nl - 1 : 0; /* the search folder's length */
    char folder[PATH_MAX];
    snprintf(folder, sizeof folder, "%.*s", (int)(dl < sizeof folder ? dl : 0), joined);
    char *real = canonical(dl ? folder : ".");
    int folder_inside = real && allowed(c, real);
    free(real);
    if (folder_inside)
        snprintf(out, cap, "a symbolic link");
    else
        snprintf(out, cap, "the search folder '%s'", dl ? folder : ".");
}

/* See internal.h. */
int sandbox_check(mtl_compiler *c, mtl_span span, const char *what, const char *name,
                  const char *joined, const char *real)
{
    if (c->sandbox_root_count == 0 || allowed(c, real)) return 0;
    char kind[PATH_MAX + 32];
    escape_kind(c, name, joined, kind, sizeof kind);
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                    "%s '%s' is outside the sandbox: %s leads to '%s'", what, name, kind, real);
    return -1;
}
