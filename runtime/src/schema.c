/*
 * schema.c - the parameter schema in data form: the rows of MTL_PARAM_LIST,
 * the lobe names and the enum word sets, plus generic access to mtl_params.
 *
 * Everything is generated from the X-macro lists of mtl/schema.h and is
 * constant; nothing here allocates or keeps state.
 */
#include "mtl/schema.h"

#include <stddef.h>
#include <string.h>
#include <zlib.h>

/* 32-bit slots a value of each type takes. */
#define SLOTS_FLOAT 1
#define SLOTS_COLOR 3
#define SLOTS_ENUM 1

#define SUM_SLOTS_(name, type, ...) +SLOTS_##type
_Static_assert(sizeof(mtl_params) == 4 * (0 MTL_PARAM_LIST(SUM_SLOTS_)),
               "mtl_params must be exactly one 4-byte slot per float or enum "
               "and three per colour, with no padding");
#undef SUM_SLOTS_
_Static_assert(sizeof(float) == 4 && sizeof(int32_t) == 4 && sizeof(mtl_rgb) == 12,
               "parameter slots are 32-bit words");

#define ROW_(name, type, lobe, blend, d0, d1, d2, lo, hi, hard, enumset, doc) \
    {#name,                                                                 \
     MTL_TYPE_##type,                                                       \
     MTL_LOBE_##lobe,                                                       \
     MTL_BLEND_##blend,                                                     \
     {(float)(d0), (float)(d1), (float)(d2)},                               \
     (float)(lo),                                                           \
     (float)(hi),                                                           \
     MTL_HARD_##hard,                                                       \
     MTL_ENUMSET_##enumset,                                                 \
     (uint32_t)(offsetof(mtl_params, name) / 4),                            \
     SLOTS_##type,                                                          \
     doc},
static const mtl_param_info param_rows[MTL_PARAM_COUNT] = {MTL_PARAM_LIST(ROW_)};
#undef ROW_

/* Name lengths, so that a lookup compares a length before any bytes. */
#define LEN_(name, ...) (uint8_t)(sizeof(#name) - 1),
static const uint8_t param_name_lengths[MTL_PARAM_COUNT] = {MTL_PARAM_LIST(LEN_)};
#undef LEN_

/* The "name:TYPE:LOBE:BLEND:ENUMSET;" text of each row, then "SET=words;" of
 * each enum set (so that reordering an enum's words changes the hash too),
 * hashed by mtl_schema_hash. */
#define SIG_(name, type, lobe, blend, d0, d1, d2, lo, hi, hard, enumset, ...) \
    #name ":" #type ":" #lobe ":" #blend ":" #enumset ";"
#define ENUM_SIG_(e, w) #e "=" w ";"
static const char schema_signature[] = MTL_PARAM_LIST(SIG_) MTL_ENUMSET_LIST(ENUM_SIG_);
#undef SIG_
#undef ENUM_SIG_

#define LOBE_NAME_(e, n) #n,
static const char *const lobe_names[MTL_LOBE_COUNT] = {MTL_LOBE_LIST(LOBE_NAME_)};
#undef LOBE_NAME_

#define ENUM_WORDS_(e, w) w,
static const char *const enum_words[MTL_ENUMSET_COUNT] = {MTL_ENUMSET_LIST(ENUM_WORDS_)};
#undef ENUM_WORDS_

/* The row for `id`; id must be < MTL_PARAM_COUNT. */
const mtl_param_info *mtl_param_get(mtl_param_id id)
{
    return &param_rows[id];
}

/* The id of the parameter called `name` (length `len`), or -1. A linear scan
 * that skips every row whose name length differs: about as fast as a hash for
 * a table of this size, with no table to build. */
int mtl_param_find(const char *name, uint32_t len)
{
    if (!name)
        return -1;
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        if (param_name_lengths[i] == len && memcmp(param_rows[i].name, name, len) == 0)
            return i;
    }
    return -1;
}

/* The lobe's name, or NULL for an invalid lobe. */
const char *mtl_lobe_name(mtl_lobe lobe)
{
    if ((int)lobe < 0 || lobe >= MTL_LOBE_COUNT)
        return NULL;
    return lobe_names[lobe];
}

/* The lobe called `name` (length `len`), or -1. */
int mtl_lobe_find(const char *name, uint32_t len)
{
    if (!name)
        return -1;
    for (int i = 0; i < MTL_LOBE_COUNT; i++) {
        if (strlen(lobe_names[i]) == len && memcmp(lobe_names[i], name, len) == 0)
            return i;
    }
    return -1;
}

/* Find word `index` of the space-separated list `words`: its start, with its
 * length in *len; NULL when there are not that many words. */
static const char *nth_word(const char *words, int index, uint32_t *len)
{
    const char *p = words;
    for (int i = 0;; i++) {
        while (*p == ' ')
            p++;
        if (*p == '\0')
            return NULL;
        const char *start = p;
        while (*p != '\0' && *p != ' ')
            p++;
        if (i == index) {
            *len = (uint32_t)(p - start);
            return start;
        }
    }
}

/* Number of words in an enum set (0 for NONE or an invalid set). */
int mtl_enum_word_count(mtl_enumset set)
{
    if ((int)set < 0 || set >= MTL_ENUMSET_COUNT)
        return 0;
    int count = 0;
    uint32_t len;
    while (nth_word(enum_words[set], count, &len))
        count++;
    return count;
}

/* Word `index` of `set` with its length in *len, or NULL when out of range. */
const char *mtl_enum_word(mtl_enumset set, int index, uint32_t *len)
{
    uint32_t scratch;
    if (!len)
        len = &scratch;
    *len = 0;
    if ((int)set < 0 || set >= MTL_ENUMSET_COUNT || index < 0)
        return NULL;
    return nth_word(enum_words[set], index, len);
}

/* Index of `word` (length `len`) in `set`, or -1. */
int mtl_enum_find(mtl_enumset set, const char *word, uint32_t len)
{
    if (!word)
        return -1;
    uint32_t wlen;
    const char *w;
    for (int i = 0; (w = mtl_enum_word(set, i, &wlen)) != NULL; i++) {
        if (wlen == len && memcmp(w, word, len) == 0)
            return i;
    }
    return -1;
}

/* Write every parameter's default into *p. */
void mtl_params_default(mtl_params *p)
{
    memset(p, 0, sizeof *p);
    for (int i = 0; i < MTL_PARAM_COUNT; i++)
        mtl_params_set(p, (mtl_param_id)i, param_rows[i].def);
}

/* Generic read of parameter `id`: slots float values, an enum's index as a float. */
void mtl_params_get(const mtl_params *p, mtl_param_id id, float out[3])
{
    const mtl_param_info *row = &param_rows[id];
    const unsigned char *base = (const unsigned char *)p + 4u * row->slot;
    if (row->type == MTL_TYPE_ENUM) {
        int32_t index;
        memcpy(&index, base, sizeof index);
        out[0] = (float)index;
        return;
    }
    memcpy(out, base, 4u * row->slots);
}

/* Generic write of parameter `id` from v[0..slots-1]; an enum takes the index
 * in v[0], which the caller has checked is a valid word index. */
void mtl_params_set(mtl_params *p, mtl_param_id id, const float v[3])
{
    const mtl_param_info *row = &param_rows[id];
    unsigned char *base = (unsigned char *)p + 4u * row->slot;
    if (row->type == MTL_TYPE_ENUM) {
        /* Out-of-range input becomes -1, which mtl_block_validate refuses,
         * rather than an undefined float-to-int conversion. */
        int32_t index = (v[0] >= 0.0f && v[0] < 2147483520.0f) ? (int32_t)v[0] : -1;
        memcpy(base, &index, sizeof index);
        return;
    }
    memcpy(base, v, 4u * row->slots);
}

#define BUMP_IDS_(P) \
    {MTL_P_##P##BumpSlopeX, MTL_P_##P##BumpSlopeY, MTL_P_##P##BumpSlopeXX, \
     MTL_P_##P##BumpSlopeYY, MTL_P_##P##BumpSlopeXY}
static const mtl_param_id bump_ids[3][MTL_BUMP_MOMENTS] = {
    BUMP_IDS_(specular), BUMP_IDS_(roughSpecular), BUMP_IDS_(clearcoat)};
#undef BUMP_IDS_

/* The moment parameter k of a specular lobe; see mtl/schema.h. */
int mtl_bump_param(mtl_lobe lobe, int k)
{
    if (k < 0 || k >= MTL_BUMP_MOMENTS)
        return -1;
    switch (lobe) {
    case MTL_LOBE_SPECULAR: return (int)bump_ids[0][k];
    case MTL_LOBE_ROUGH_SPECULAR: return (int)bump_ids[1][k];
    case MTL_LOBE_CLEARCOAT: return (int)bump_ids[2][k];
    default: return -1;
    }
}

/* Which moment parameter `id` is; see mtl/schema.h. */
int mtl_bump_moment_of(mtl_param_id id)
{
    for (int f = 0; f < 3; f++)
        for (int k = 0; k < MTL_BUMP_MOMENTS; k++)
            if (bump_ids[f][k] == id)
                return k;
    return -1;
}

/* CRC-32 (zlib) of the schema signature: every row's name, type, lobe, blend
 * domain and enum set in table order, then every enum set's words. */
uint32_t mtl_schema_hash(void)
{
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, (const Bytef *)schema_signature, (uInt)(sizeof schema_signature - 1));
    return (uint32_t)crc;
}
