/*
 * mtl/suggest.h - "did you mean" for names: the one edit distance that the
 * compiler's diagnostics and the runtime's parameter lookups share.
 * Thread safety: pure functions.
 */
#ifndef MTL_SUGGEST_H
#define MTL_SUGGEST_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Longest name (in bytes) that suggestions consider. */
#define MTL_SUGGEST_NAME_MAX 63

/* Optimal string alignment distance between a[0..la) and b[0..lb): inserts,
 * deletes, substitutions and swaps of two neighbours, ignoring ASCII case;
 * UINT32_MAX when either is longer than MTL_SUGGEST_NAME_MAX. */
uint32_t mtl_edit_distance(const char *a, uint32_t la, const char *b, uint32_t lb);

/* The candidate closest to word[0..len) (NUL-terminated candidates), or NULL
 * when none is within a third of the word's length in edits (at least 1, at
 * most 3). Ties go to the earlier candidate. */
const char *mtl_suggest(const char *word, uint32_t len, const char *const *candidates,
                        uint32_t count);

#ifdef __cplusplus
}
#endif

#endif /* MTL_SUGGEST_H */
