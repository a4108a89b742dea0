/*
 * compiler/src/sandbox_walk.c - resolve a path against sandbox roots without
 * looking outside them (sandbox_walk.h).
 */
#define _XOPEN_SOURCE 700 /* lstat, readlink */
#include "sandbox_walk.h"

#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Room for the segments still to walk: a name plus the texts of the links met. */
#define WALK_REST_MAX (2 * PATH_MAX)

/* Whether canonical p is root r or inside it. */
static int within(const char *r, const char *p)
{
    size_t n = strlen(r);
    if (strncmp(r, p, n) != 0) return 0;
    return p[n] == '\0' || p[n] == '/' || (n == 1 && r[0] == '/');
}

static int inside_some(char *const *roots, uint32_t count, const char *p)
{
    for (uint32_t i = 0; i < count; i++)
        if (roots[i] && within(roots[i], p)) return 1;
    return 0;
}

/* Whether p is a proper ancestor of some root: a real folder, since the roots
 * are canonical, so nothing needs to be asked about it. */
static int above_some(char *const *roots, uint32_t count, const char *p)
{
    size_t n = strlen(p);
    for (uint32_t i = 0; i < count; i++) {
        const char *r = roots[i];
        if (!r) continue;
        if (n == 1 && p[0] == '/' && r[1] != '\0') return 1;
        if (strlen(r) > n && strncmp(r, p, n) == 0 && r[n] == '/') return 1;
    }
    return 0;
}

/* Whether name as written has a '..' segment. */
static int has_dotdot(const char *name)
{
    for (const char *p = name; (p = strstr(p, "..")); p += 2)
        if ((p == name || p[-1] == '/') && (p[2] == '\0' || p[2] == '/')) return 1;
    return 0;
}

static void escaped(sandbox_walk_result *out, sandbox_escape how, const char *at,
                    const char *rest)
{
    out->outcome = SANDBOX_ESCAPED;
    out->how = how;
    int w = snprintf(out->path, sizeof out->path, "%s%s%s", at,
                     *rest && strcmp(at, "/") != 0 ? "/" : "", rest);
    if (w < 0) out->path[0] = '\0';
}

/* See sandbox_walk.h. The invariant: `prefix` is always an existing folder,
 * inside a root or above one. */
void sandbox_walk(char *const *roots, uint32_t count, const char *folder, const char *name,
                  sandbox_walk_result *out)
{
    char prefix[PATH_MAX], cand[PATH_MAX], rest[WALK_REST_MAX], spliced[WALK_REST_MAX];
    out->outcome = SANDBOX_MISSING;
    out->how = SANDBOX_BY_SEARCH_DIR;
    out->path[0] = '\0';
    int absolute = name[0] == '/', dotdot = has_dotdot(name), links = 0;
    const char *start = absolute ? "/" : folder && *folder ? folder : ".";
    if (strlen(start) >= sizeof prefix || strlen(name) >= sizeof rest) return;
    strcpy(prefix, start);
    strcpy(rest, name);
    if (!inside_some(roots, count, prefix) && !above_some(roots, count, prefix)) {
        escaped(out, SANDBOX_BY_SEARCH_DIR, prefix, name);
        return;
    }
    size_t pos = 0;
    while (rest[pos]) {
        size_t end = pos;
        while (rest[end] && rest[end] != '/') end++;
        size_t len = end - pos;
        char seg[NAME_MAX + 1];
        if (len > NAME_MAX) return;
        memcpy(seg, rest + pos, len);
        seg[len] = '\0';
        pos = rest[end] ? end + 1 : end;
        if (len == 0 || strcmp(seg, ".") == 0) continue;
        int up = strcmp(seg, "..") == 0;
        if (up) {
            strcpy(cand, prefix);
            char *slash = strrchr(cand, '/');
            if (slash == cand) cand[1] = '\0';
            else if (slash) *slash = '\0';
        } else {
            int w = snprintf(cand, sizeof cand, "%s%s%s", prefix,
                             strcmp(prefix, "/") == 0 ? "" : "/", seg);
            if (w < 0 || (size_t)w >= sizeof cand) return;
        }
        if (!inside_some(roots, count, cand)) {
            if (above_some(roots, count, cand)) {
                strcpy(prefix, cand);
                continue;
            }
            sandbox_escape how = links      ? SANDBOX_BY_LINK
                                 : absolute ? SANDBOX_BY_ABSOLUTE
                                 : dotdot   ? SANDBOX_BY_DOTDOT
                                            : SANDBOX_BY_SEARCH_DIR;
            escaped(out, how, cand, rest + pos);
            return;
        }
        if (up) { /* the parent of an existing folder */
            strcpy(prefix, cand);
            continue;
        }
        struct stat st;
        if (lstat(cand, &st) != 0) return;
        if (S_ISLNK(st.st_mode)) {
            if (++links > SANDBOX_MAX_LINKS) {
                escaped(out, SANDBOX_BY_LINK_LOOP, cand, "");
                return;
            }
            char target[PATH_MAX];
            ssize_t k = readlink(cand, target, sizeof target - 1);
            if (k <= 0 || (size_t)k >= sizeof target - 1) return;
            target[k] = '\0';
            if (target[0] == '/') strcpy(prefix, "/");
            int w = snprintf(spliced, sizeof spliced, "%s%s%s", target, rest[pos] ? "/" : "",
                             rest + pos);
            if (w < 0 || (size_t)w >= sizeof spliced) return;
            strcpy(rest, spliced);
            pos = 0;
            continue;
        }
        if (rest[pos] && !S_ISDIR(st.st_mode)) return;
        strcpy(prefix, cand);
    }
    struct stat st;
    if (inside_some(roots, count, prefix) && stat(prefix, &st) == 0 && S_ISREG(st.st_mode)) {
        out->outcome = SANDBOX_FOUND;
        strcpy(out->path, prefix);
    }
}

const char *sandbox_escape_phrase(sandbox_escape how)
{
    switch (how) {
    case SANDBOX_BY_ABSOLUTE: return "an absolute path";
    case SANDBOX_BY_DOTDOT: return "'..'";
    case SANDBOX_BY_LINK: return "a symbolic link";
    case SANDBOX_BY_LINK_LOOP: return "too many symbolic links";
    case SANDBOX_BY_SEARCH_DIR: break;
    }
    return "the search folder";
}
