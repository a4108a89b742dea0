/*
 * test_schema.c - the parameter table: defaults inside their ranges, unique
 * names, lookups that round-trip, enum words, slots and the schema hash.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "harness.h"
#include "mtl/schema.h"

static int value_in_hard(const mtl_param_info *row, float v)
{
    if (row->hard == MTL_HARD_NONNEG)
        return v >= 0.0f;
    if (row->hard == MTL_HARD_POSITIVE)
        return v > 0.0f;
    return isfinite(v);
}

/* Every default lies in [lo, hi] and in the hard range; so does lo, so that
 * clamping always yields a possible value. */
static void test_defaults_in_range(void)
{
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_param_info *row = mtl_param_get((mtl_param_id)i);
        CHECK_MSG(row->lo <= row->hi, "%s: lo %g > hi %g", row->name, row->lo, row->hi);
        if (row->type == MTL_TYPE_ENUM) {
            int count = mtl_enum_word_count(row->enumset);
            CHECK_MSG(row->enumset != MTL_ENUMSET_NONE, "%s: enum without words", row->name);
            CHECK_MSG(row->def[0] >= 0 && row->def[0] < count, "%s: default index %g", row->name,
                      row->def[0]);
            CHECK_MSG(row->lo == 0 && row->hi == count - 1, "%s: range [%g, %g] vs %d words",
                      row->name, row->lo, row->hi, count);
            CHECK_MSG(row->blend == MTL_BLEND_NONE, "%s: enum that blends", row->name);
            continue;
        }
        CHECK_MSG(row->enumset == MTL_ENUMSET_NONE, "%s: number with enum words", row->name);
        CHECK_MSG(value_in_hard(row, row->lo), "%s: lo %g breaks the hard range", row->name,
                  row->lo);
        for (uint32_t c = 0; c < row->slots; c++) {
            float d = row->def[c];
            CHECK_MSG(d >= row->lo && d <= row->hi, "%s[%u]: default %g outside [%g, %g]",
                      row->name, c, d, row->lo, row->hi);
            CHECK_MSG(value_in_hard(row, d), "%s[%u]: default %g breaks the hard range",
                      row->name, c, d);
        }
    }
}

static void test_names_and_lookup(void)
{
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_param_info *row = mtl_param_get((mtl_param_id)i);
        CHECK(row->name && row->name[0]);
        CHECK(row->doc && row->doc[0]);
        CHECK_EQ_INT(mtl_param_find(row->name, (uint32_t)strlen(row->name)), i);
        for (int j = i + 1; j < MTL_PARAM_COUNT; j++)
            CHECK_MSG(strcmp(row->name, mtl_param_get((mtl_param_id)j)->name) != 0,
                      "duplicate name %s", row->name);
        CHECK_MSG(row->lobe >= 0 && row->lobe < MTL_LOBE_COUNT, "%s: lobe %d", row->name,
                  (int)row->lobe);
    }
    /* Lengths matter: a prefix or a longer text does not match. */
    CHECK_EQ_INT(mtl_param_find("diffuseGain", 10), -1);
    CHECK_EQ_INT(mtl_param_find("diffuseGainX", 12), -1);
    CHECK_EQ_INT(mtl_param_find("diffuseGainX", 11), MTL_P_diffuseGain);
    CHECK_EQ_INT(mtl_param_find("", 0), -1);
    CHECK_EQ_INT(mtl_param_find(NULL, 0), -1);
    CHECK_EQ_INT(mtl_param_find("presence", 8), MTL_P_presence);
    CHECK_EQ_INT(mtl_param_get(MTL_P_clearcoatRoughness)->lobe, MTL_LOBE_CLEARCOAT);
    CHECK_EQ_INT(mtl_param_get(MTL_P_specularIor)->type, MTL_TYPE_COLOR);
    CHECK_EQ_INT(mtl_param_get(MTL_P_specularIor)->hard, MTL_HARD_POSITIVE);
}

/* Slots tile mtl_params exactly, in table order. */
static void test_slots(void)
{
    uint32_t next = 0;
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_param_info *row = mtl_param_get((mtl_param_id)i);
        CHECK_EQ_INT(row->slot, next);
        CHECK_EQ_INT(row->slots, row->type == MTL_TYPE_COLOR ? 3 : 1);
        next += row->slots;
    }
    CHECK_EQ_INT(next, MTL_PARAM_SLOTS);
    CHECK_EQ_INT(sizeof(mtl_params), 4 * next);
    CHECK_EQ_INT(mtl_param_get(MTL_P_diffuseColor)->slot,
                 offsetof(mtl_params, diffuseColor) / 4);
}

static void test_lobes(void)
{
    static const char *const names[] = {"diffuse",     "backDiffuse", "specular", "roughSpecular",
                                        "clearcoat",   "iridescence", "fuzz",     "subsurface",
                                        "singleScatter", "glass",     "global",   "hair"};
    CHECK_EQ_INT(MTL_LOBE_COUNT, 12);
    CHECK_EQ_INT(MTL_LOBE_HAIR, MTL_LOBE_GLOBAL + 1);
    CHECK_EQ_INT(MTL_LOBE_REAL_COUNT, 10);
    for (int i = 0; i < MTL_LOBE_COUNT; i++) {
        CHECK_STR(mtl_lobe_name((mtl_lobe)i), names[i]);
        CHECK_EQ_INT(mtl_lobe_find(names[i], (uint32_t)strlen(names[i])), i);
    }
    CHECK(mtl_lobe_name(MTL_LOBE_COUNT) == NULL);
    CHECK(mtl_lobe_name((mtl_lobe)-1) == NULL);
    CHECK_EQ_INT(mtl_lobe_find("diffuses", 8), -1);
    CHECK_EQ_INT(mtl_lobe_find("diffuses", 7), MTL_LOBE_DIFFUSE);
    CHECK_EQ_INT(mtl_lobe_find("glas", 4), -1);
    /* Every real lobe has a WEIGHT parameter that can switch it off. */
    for (int lobe = 0; lobe < MTL_LOBE_COUNT; lobe++) {
        if (lobe == MTL_LOBE_GLOBAL) continue;
        int weights = 0;
        for (int i = 0; i < MTL_PARAM_COUNT; i++) {
            const mtl_param_info *row = mtl_param_get((mtl_param_id)i);
            weights += row->lobe == (mtl_lobe)lobe && row->blend == MTL_BLEND_WEIGHT;
        }
        CHECK_MSG(weights > 0, "lobe %s has no weight parameter", names[lobe]);
    }
}

static void check_word(mtl_enumset set, int index, const char *want)
{
    uint32_t len = 99;
    const char *w = mtl_enum_word(set, index, &len);
    if (!want) {
        CHECK(w == NULL);
        return;
    }
    CHECK(w != NULL);
    if (!w)
        return;
    CHECK_EQ_INT(len, strlen(want));
    CHECK(memcmp(w, want, len) == 0);
    CHECK_EQ_INT(mtl_enum_find(set, want, (uint32_t)strlen(want)), index);
}

static void test_enums(void)
{
    CHECK_EQ_INT(mtl_enum_word_count(MTL_ENUMSET_NONE), 0);
    CHECK_EQ_INT(mtl_enum_word_count(MTL_ENUMSET_FRESNEL), 2);
    CHECK_EQ_INT(mtl_enum_word_count(MTL_ENUMSET_NDF), 2);
    CHECK_EQ_INT(mtl_enum_word_count(MTL_ENUMSET_SUBSURFACE), 4);
    CHECK_EQ_INT(mtl_enum_word_count(MTL_ENUMSET_IRIDESCENCE), 2);
    CHECK_EQ_INT(mtl_enum_word_count(MTL_ENUMSET_COUNT), 0);
    check_word(MTL_ENUMSET_FRESNEL, MTL_FRESNEL_ARTISTIC, "artistic");
    check_word(MTL_ENUMSET_FRESNEL, MTL_FRESNEL_PHYSICAL, "physical");
    check_word(MTL_ENUMSET_NDF, MTL_NDF_BECKMANN, "beckmann");
    check_word(MTL_ENUMSET_NDF, MTL_NDF_GGX, "ggx");
    check_word(MTL_ENUMSET_SUBSURFACE, MTL_SSS_JENSEN, "jensen");
    check_word(MTL_ENUMSET_SUBSURFACE, MTL_SSS_DEON, "deon");
    check_word(MTL_ENUMSET_SUBSURFACE, MTL_SSS_BURLEY, "burley");
    check_word(MTL_ENUMSET_SUBSURFACE, MTL_SSS_PATH_TRACED, "pathTraced");
    check_word(MTL_ENUMSET_IRIDESCENCE, MTL_IRIDESCENCE_PHYSICAL, "physical");
    check_word(MTL_ENUMSET_NDF, 2, NULL);
    check_word(MTL_ENUMSET_NDF, -1, NULL);
    check_word(MTL_ENUMSET_NONE, 0, NULL);
    CHECK_EQ_INT(mtl_enum_find(MTL_ENUMSET_NDF, "gg", 2), -1);
    CHECK_EQ_INT(mtl_enum_find(MTL_ENUMSET_NDF, "ggxx", 4), -1);
    CHECK_EQ_INT(mtl_enum_find(MTL_ENUMSET_NDF, "ggxx", 3), MTL_NDF_GGX);
    CHECK_EQ_INT(mtl_enum_find(MTL_ENUMSET_NDF, "", 0), -1);
    CHECK_EQ_INT(mtl_enum_find(MTL_ENUMSET_NONE, "", 0), -1);
    CHECK(mtl_enum_word(MTL_ENUMSET_NDF, 0, NULL) != NULL);
}

static void test_params_access(void)
{
    mtl_params p;
    memset(&p, 0xab, sizeof p);
    mtl_params_default(&p);
    CHECK_NEAR(p.diffuseGain, 1.0, 0);
    CHECK_NEAR(p.diffuseColor.g, 0.18f, 0);
    CHECK_NEAR(p.iridescencePrimaryColor.r, 1, 0);
    CHECK_NEAR(p.iridescencePrimaryColor.g, 0, 0);
    CHECK_NEAR(p.iridescenceSecondaryColor.b, 1, 0);
    CHECK_NEAR(p.subsurfaceDmfpColor.b, 0.395f, 0);
    CHECK_EQ_INT(p.specularModelType, MTL_NDF_GGX);
    CHECK_EQ_INT(p.subsurfaceType, MTL_SSS_BURLEY);
    CHECK_NEAR(p.roughSpecularRoughness, 0.6f, 0);
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_param_info *row = mtl_param_get((mtl_param_id)i);
        float got[3] = {0, 0, 0};
        mtl_params_get(&p, (mtl_param_id)i, got);
        for (uint32_t c = 0; c < row->slots; c++)
            CHECK_MSG(got[c] == row->def[c], "%s[%u]: %g vs default %g", row->name, c, got[c],
                      row->def[c]);
        float v[3] = {0.25f, 0.5f, 0.75f};
        if (row->type == MTL_TYPE_ENUM)
            v[0] = 1;
        mtl_params_set(&p, (mtl_param_id)i, v);
        mtl_params_get(&p, (mtl_param_id)i, got);
        for (uint32_t c = 0; c < row->slots; c++)
            CHECK_MSG(got[c] == v[c], "%s[%u]: set %g got %g", row->name, c, v[c], got[c]);
    }
    CHECK_EQ_INT(p.specularModelType, 1);
    CHECK_NEAR(p.diffuseColor.b, 0.75, 0);
    /* An impossible enum index is stored as -1, not converted undefinedly. */
    float bad[3] = {NAN, 0, 0};
    mtl_params_set(&p, MTL_P_specularModelType, bad);
    CHECK_EQ_INT(p.specularModelType, -1);
}

/* The hash is the CRC-32 of "name:TYPE:LOBE:BLEND:ENUMSET;" per row, then
 * "SET=words;" per enum set; a changed row (here: two rows swapped) hashes
 * differently. */
#define SIG_(name, type, lobe, blend, d0, d1, d2, lo, hi, hard, enumset, ...) \
    #name ":" #type ":" #lobe ":" #blend ":" #enumset ";"
#define ENUM_SIG_(e, w) #e "=" w ";"
static const char signature[] = MTL_PARAM_LIST(SIG_) MTL_ENUMSET_LIST(ENUM_SIG_);
#undef SIG_
#undef ENUM_SIG_

static uint32_t crc_of(const char *s, size_t n)
{
    return (uint32_t)crc32(crc32(0L, Z_NULL, 0), (const Bytef *)s, (uInt)n);
}

static void test_hash(void)
{
    uint32_t h = mtl_schema_hash();
    CHECK(h != 0);
    CHECK_EQ_INT(mtl_schema_hash(), h);
    CHECK_EQ_INT(crc_of(signature, strlen(signature)), h);
    CHECK(strncmp(signature, "diffuseGain:FLOAT:DIFFUSE:WEIGHT:NONE;diffuseColor:COLOR:", 57) == 0);
    CHECK(strstr(signature, "NDF=beckmann ggx;") != NULL);
    const char *first = "diffuseGain:FLOAT:DIFFUSE:WEIGHT:NONE;";
    const char *second = "diffuseColor:COLOR:DIFFUSE:LINEAR:NONE;";
    size_t n1 = strlen(first), n2 = strlen(second), total = strlen(signature);
    char *swapped = malloc(total + 1);
    CHECK(swapped != NULL);
    if (!swapped)
        return;
    memcpy(swapped, second, n2);
    memcpy(swapped + n2, first, n1);
    memcpy(swapped + n1 + n2, signature + n1 + n2, total - n1 - n2 + 1);
    CHECK(crc_of(swapped, total) != h);
    swapped[0] = 'D';
    CHECK(crc_of(swapped, total) != h);
    free(swapped);
}

int main(void)
{
    test_defaults_in_range();
    test_names_and_lookup();
    test_slots();
    test_lobes();
    test_enums();
    test_params_access();
    test_hash();
    return test_summary("test_schema");
}
