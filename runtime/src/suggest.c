/*
 * runtime/src/suggest.c - edit distance and the closest name, for messages.
 */
#include <string.h>

#include "mtl/suggest.h"

static char fold(char c) { return c >= 'A' && c <= 'Z' ? (char)(c + 32) : c; }

/* Optimal string alignment distance ignoring ASCII case; see mtl/suggest.h. */
uint32_t mtl_edit_distance(const char *a, uint32_t la, const char *b, uint32_t lb)
{
    uint32_t rows[3][MTL_SUGGEST_NAME_MAX + 2];
    if (la > MTL_SUGGEST_NAME_MAX || lb > MTL_SUGGEST_NAME_MAX) return UINT32_MAX;
    uint32_t *prev2 = rows[0], *prev = rows[1], *cur = rows[2];
    for (uint32_t j = 0; j <= lb; j++) prev[j] = j;
    for (uint32_t i = 1; i <= la; i++) {
        cur[0] = i;
        for (uint32_t j = 1; j <= lb; j++) {
            uint32_t best = prev[j - 1] + (fold(a[i - 1]) != fold(b[j - 1]));
            if (prev[j] + 1 < best) best = prev[j] + 1;
            if (cur[j - 1] + 1 < best) best = cur[j - 1] + 1;
            if (i > 1 && j > 1 && fold(a[i - 1]) == fold(b[j - 2]) &&
                fold(a[i - 2]) == fold(b[j - 1]) && prev2[j - 2] + 1 < best)
                best = prev2[j - 2] + 1;
            cur[j] = best;
        }
        uint32_t *spare = prev2;
        prev2 = prev;
        prev = cur;
        cur = spare;
    }
    return prev[lb];
}

/* The closest candidate within a third of the word's length; see mtl/suggest.h. */
const char *mtl_suggest(const char *word, uint32_t len, const char *const *candidates,
                        uint32_t count)
{
    uint32_t limit = len / 3 < 1 ? 1 : (len / 3 > 3 ? 3 : len / 3);
    const char *best = NULL;
    uint32_t best_d = limit + 1;
    for (uint32_t i = 0; i < count; i++) {
        if (!candidates[i]) continue;
        uint32_t d = mtl_edit_distance(word, len, candidates[i], (uint32_t)strlen(candidates[i]));
        if (d < best_d) {
            best_d = d;
            best = candidates[i];
        }
    }
    return best;
}
