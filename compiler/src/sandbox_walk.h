/*
 * compiler/src/sandbox_walk.h - where a path leads, found without looking at
 * anything outside a set of root folders (the sandbox of `--sandbox DIR`).
 *
 * The walk resolves a path one segment at a time, as the kernel does: '..'
 * goes to the parent of what came before it, and a symbolic link's text is
 * put in front of the segments that are left. It only ever asks the file
 * system about paths inside a root. Outside the roots it goes no further than
 * the ancestors of a root, which are real folders because the roots are
 * canonical. So whether a file outside the sandbox exists, or what kind of
 * file it is, never changes what the walk answers: a path that leaves the
 * roots is refused before anything beyond them is looked at.
 */
#ifndef MTL_SANDBOX_WALK_H
#define MTL_SANDBOX_WALK_H

#include <limits.h>
#include <stdint.h>

/* Symbolic links one walk follows at most (Linux's limit, ELOOP). */
#define SANDBOX_MAX_LINKS 40

/* What a walk found. */
typedef enum sandbox_outcome {
    SANDBOX_FOUND,   /* a regular file inside a root: `path` is its canonical path */
    SANDBOX_MISSING, /* nothing readable there, and the path never left the roots */
    SANDBOX_ESCAPED  /* the path leaves the roots: `how` and `path` say how and where */
} sandbox_outcome;

/* How a refused path leaves the roots. */
typedef enum sandbox_escape {
    SANDBOX_BY_ABSOLUTE,    /* the path as written is absolute */
    SANDBOX_BY_DOTDOT,      /* a '..' segment as written */
    SANDBOX_BY_SEARCH_DIR,  /* the folder it is looked for in is outside */
    SANDBOX_BY_LINK,        /* a symbolic link inside the roots points out */
    SANDBOX_BY_LINK_LOOP    /* more than SANDBOX_MAX_LINKS links */
} sandbox_escape;

/* The result of sandbox_walk. */
typedef struct sandbox_walk_result {
    sandbox_outcome outcome;
    sandbox_escape how;   /* for SANDBOX_ESCAPED */
    char path[PATH_MAX];  /* FOUND: the canonical path; ESCAPED: where the path leads,
                             spelled from the folder, the name and link texts only */
} sandbox_walk_result;

/* Walk `name` (as written; absolute, or relative to `folder`, a canonical
 * folder path) against the canonical roots[0..count) (NULL entries are
 * skipped). Never fails otherwise: a path too long counts as missing. */
void sandbox_walk(char *const *roots, uint32_t count, const char *folder, const char *name,
                  sandbox_walk_result *out);

/* A phrase for `how`: "an absolute path", "'..'", "a symbolic link", "too
 * many symbolic links"; "the search folder", which the caller may name. */
const char *sandbox_escape_phrase(sandbox_escape how);

#endif /* MTL_SANDBOX_WALK_H */
