/*
 * test_json.c - the JSON form of a block: valid JSON (checked by a small
 * recursive-descent parser below), the key order, all ten lobes each with an
 * "active" flag, values, escapes and sources.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/block.h"

/* ---- a strict JSON checker (RFC 8259) that records some keys ---- */

#define KEYS_MAX 64
#define KEY_LEN 64

typedef struct json_check {
    const char *p;
    int depth;
    char top_keys[KEYS_MAX][KEY_LEN]; /* keys of the root object, in order */
    int top_count;
    char lobe_keys[KEYS_MAX][KEY_LEN]; /* keys of the "lobes" object, in order */
    int lobe_count;
    int active_keys; /* "active" keys directly inside a lobe object */
    char current_top[KEY_LEN];
} json_check;

static int parse_json_value(json_check *j, const char *parent_key);

static void skip_space(json_check *j)
{
    while (*j->p == ' ' || *j->p == '\t' || *j->p == '\n' || *j->p == '\r')
        j->p++;
}

static int hex_digit(char c)
{
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}

/* string = '"' { char | escape } '"'; copies up to KEY_LEN - 1 bytes into out. */
static int parse_json_string(json_check *j, char *out)
{
    size_t n = 0;
    if (*j->p != '"')
        return 0;
    j->p++;
    while (*j->p != '"') {
        unsigned char c = (unsigned char)*j->p;
        if (c == '\0' || c < 0x20)
            return 0;
        if (c == '\\') {
            j->p++;
            if (*j->p == 'u') {
                for (int i = 1; i <= 4; i++)
                    if (!hex_digit(j->p[i]))
                        return 0;
                j->p += 4;
            } else if (!strchr("\"\\/bfnrt", *j->p) || *j->p == '\0') {
                return 0;
            }
        }
        if (out && n + 1 < KEY_LEN)
            out[n++] = (char)*j->p;
        j->p++;
    }
    j->p++;
    if (out)
        out[n] = '\0';
    return 1;
}

static int digits(json_check *j)
{
    const char *start = j->p;
    while (*j->p >= '0' && *j->p <= '9')
        j->p++;
    return j->p > start;
}

/* number = [ '-' ] ( '0' | digit1-9 { digit } ) [ frac ] [ exp ] */
static int parse_json_number(json_check *j)
{
    if (*j->p == '-')
        j->p++;
    if (*j->p == '0')
        j->p++;
    else if (!(*j->p >= '1' && *j->p <= '9') || !digits(j))
        return 0;
    if (*j->p == '.') {
        j->p++;
        if (!digits(j))
            return 0;
    }
    if (*j->p == 'e' || *j->p == 'E') {
        j->p++;
        if (*j->p == '+' || *j->p == '-')
            j->p++;
        if (!digits(j))
            return 0;
    }
    return 1;
}

static void note_key(json_check *j, const char *parent_key, const char *key)
{
    if (j->depth == 1 && j->top_count < KEYS_MAX) {
        strcpy(j->top_keys[j->top_count++], key);
        strcpy(j->current_top, key);
    } else if (j->depth == 2 && strcmp(parent_key, "lobes") == 0 && j->lobe_count < KEYS_MAX) {
        strcpy(j->lobe_keys[j->lobe_count++], key);
    } else if (j->depth == 3 && strcmp(j->current_top, "lobes") == 0 &&
               strcmp(key, "active") == 0) {
        j->active_keys++;
    }
}

/* object = '{' [ string ':' value { ',' string ':' value } ] '}' */
static int parse_json_object(json_check *j, const char *parent_key)
{
    char key[KEY_LEN];
    j->p++;
    j->depth++;
    skip_space(j);
    if (*j->p == '}') {
        j->p++;
        j->depth--;
        return 1;
    }
    for (;;) {
        skip_space(j);
        if (!parse_json_string(j, key))
            return 0;
        note_key(j, parent_key, key);
        skip_space(j);
        if (*j->p++ != ':' || !parse_json_value(j, key))
            return 0;
        skip_space(j);
        if (*j->p == ',') {
            j->p++;
            continue;
        }
        if (*j->p++ != '}')
            return 0;
        j->depth--;
        return 1;
    }
}

/* array = '[' [ value { ',' value } ] ']' */
static int parse_json_array(json_check *j)
{
    j->p++;
    skip_space(j);
    if (*j->p == ']') {
        j->p++;
        return 1;
    }
    for (;;) {
        if (!parse_json_value(j, ""))
            return 0;
        skip_space(j);
        if (*j->p == ',') {
            j->p++;
            continue;
        }
        return *j->p++ == ']';
    }
}

static int parse_json_value(json_check *j, const char *parent_key)
{
    skip_space(j);
    switch (*j->p) {
    case '{': return parse_json_object(j, parent_key);
    case '[': return parse_json_array(j);
    case '"': return parse_json_string(j, NULL);
    case 't': return strncmp(j->p, "true", 4) == 0 ? (j->p += 4, 1) : 0;
    case 'f': return strncmp(j->p, "false", 5) == 0 ? (j->p += 5, 1) : 0;
    case 'n': return strncmp(j->p, "null", 4) == 0 ? (j->p += 4, 1) : 0;
    default: return parse_json_number(j);
    }
}

/* The whole text is one JSON value (and the root is an object). */
static int json_valid(const char *text, json_check *j)
{
    memset(j, 0, sizeof *j);
    j->p = text;
    skip_space(j);
    if (*j->p != '{' || !parse_json_value(j, ""))
        return 0;
    skip_space(j);
    return *j->p == '\0';
}

/* ---- tests ---- */

static void sample_block(mtl_block *b)
{
    mtl_block_init(b);
    strcpy(b->surface, "McQueen");
    uint32_t car = mtl_block_intern(b, "examples/car.mtl");
    b->params.diffuseColor = (mtl_rgb){0.7f, 0.02f, 0.01f};
    b->spans[MTL_P_diffuseColor] = (mtl_span_ref){car, 3, 5, 24};
    b->params.specularFaceColor = (mtl_rgb){0.04f, 0.04f, 0.04f};
    b->spans[MTL_P_specularFaceColor] = (mtl_span_ref){car, 9, 9, 30};
    b->params.specularModelType = MTL_NDF_BECKMANN;
    b->params.presence = 0.5f;
    b->active_lobes = mtl_block_compute_active(&b->params);
}

static void test_structure(void)
{
    static const char *const top[] = {"format", "version", "surface", "kind", "activeLobes",
                                      "lobes", "surfaceWide", "sources", "program"};
    mtl_block b;
    sample_block(&b);
    char *text = mtl_block_to_json(&b);
    CHECK(text != NULL);
    if (!text)
        return;
    json_check j;
    CHECK_MSG(json_valid(text, &j), "invalid JSON near: %.40s", j.p);
    CHECK_EQ_INT(j.top_count, 9);
    for (int i = 0; i < 9 && i < j.top_count; i++)
        CHECK_STR(j.top_keys[i], top[i]);
    CHECK_EQ_INT(j.lobe_count, MTL_LOBE_REAL_COUNT);
    for (int i = 0; i < MTL_LOBE_REAL_COUNT && i < j.lobe_count; i++)
        CHECK_STR(j.lobe_keys[i], mtl_lobe_name((mtl_lobe)i));
    CHECK_EQ_INT(j.active_keys, MTL_LOBE_REAL_COUNT);

    CHECK(strncmp(text, "{\n  \"format\": \"mtl-block\",\n  \"version\": 3,\n"
                        "  \"surface\": \"McQueen\",\n  \"kind\": \"surface\",\n"
                        "  \"activeLobes\": [\"diffuse\", \"specular\"],\n"
                        "  \"lobes\": {\n    \"diffuse\": {\n      \"active\": true,\n"
                        "      \"diffuseGain\": 1,\n"
                        "      \"diffuseColor\": [0.7, 0.02, 0.01],\n", 238) == 0);
    CHECK(strstr(text, "    \"backDiffuse\": {\n      \"active\": false,\n") != NULL);
    CHECK(strstr(text, "      \"specularModelType\": \"beckmann\",\n") != NULL);
    CHECK(strstr(text, "      \"specularBumpSlopeXY\": 0\n    },\n") != NULL);
    CHECK(strstr(text, "      \"roughSpecularModelType\": \"ggx\",\n") != NULL);
    CHECK(strstr(text, "      \"subsurfaceType\": \"burley\",\n") != NULL);
    CHECK(strstr(text, "      \"specularIor\": [1.5, 1.5, 1.5],\n") != NULL);
    CHECK(strstr(text, "      \"iridescenceThickness\": 500,\n") != NULL);
    CHECK(strstr(text, "  \"surfaceWide\": {\n    \"presence\": 0.5,\n"
                       "    \"specularEnergyCompensation\": 0,\n"
                       "    \"clearcoatEnergyCompensation\": 0\n  },\n") != NULL);
    CHECK(strstr(text, "  \"sources\": {\n    \"diffuseColor\": \"examples/car.mtl:3:5\",\n"
                       "    \"specularFaceColor\": \"examples/car.mtl:9:9\"\n  },\n"
                       "  \"program\": {\n    \"instructions\": 0\n  }\n}\n") != NULL);
    /* Surface-wide parameters are not listed under a lobe. */
    const char *presence = strstr(text, "\"presence\"");
    CHECK(presence && presence == strstr(text, "\"surfaceWide\": {\n    \"presence\"") + 21);
    CHECK(presence && !strstr(presence + 1, "\"presence\""));
    /* Every parameter of a surface appears exactly once; hair ones not at all. */
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        char key[80];
        if (mtl_param_get((mtl_param_id)i)->lobe == MTL_LOBE_HAIR) {
            snprintf(key, sizeof key, "\"%s\"", mtl_param_get((mtl_param_id)i)->name);
            CHECK_MSG(!strstr(text, key), "hair key %s in a surface block", key);
            continue;
        }
        snprintf(key, sizeof key, "\n%*s\"%s\": ",
                 mtl_param_get((mtl_param_id)i)->lobe == MTL_LOBE_GLOBAL ? 4 : 6, "",
                 mtl_param_get((mtl_param_id)i)->name);
        const char *at = strstr(text, key);
        CHECK_MSG(at && !strstr(at + 1, key), "key %s", key + 1);
    }
    free(text);
}

static void test_empty_and_default(void)
{
    mtl_block b;
    mtl_block_init(&b);
    b.params.diffuseGain = 0;
    b.active_lobes = 0;
    char *text = mtl_block_to_json(&b);
    CHECK(text != NULL);
    if (!text)
        return;
    json_check j;
    CHECK(json_valid(text, &j));
    CHECK(strstr(text, "  \"surface\": \"\",\n  \"kind\": \"surface\",\n  \"activeLobes\": [],\n") != NULL);
    CHECK(strstr(text, "  \"sources\": {},\n  \"program\": {\n    \"instructions\": 0\n  }\n}\n") != NULL);
    CHECK(strstr(text, "\"diffuseColor\": [0.18, 0.18, 0.18]") != NULL);
    free(text);
}

/* Quotes, backslashes, control bytes and bad UTF-8 are escaped. */
static void test_escapes(void)
{
    mtl_block b;
    mtl_block_init(&b);
    strcpy(b.surface, "Car\"Paint\\2");
    uint32_t path = mtl_block_intern(&b, "dir\tname/\x01x\xff\xc3\xa9.mtl");
    b.spans[MTL_P_diffuseGain] = (mtl_span_ref){path, 1, 2, 3};
    char *text = mtl_block_to_json(&b);
    CHECK(text != NULL);
    if (!text)
        return;
    json_check j;
    CHECK_MSG(json_valid(text, &j), "invalid JSON near: %.40s", j.p);
    CHECK(strstr(text, "\"surface\": \"Car\\\"Paint\\\\2\"") != NULL);
    CHECK(strstr(text, "\"diffuseGain\": \"dir\\u0009name/\\u0001x\\u00ff\xc3\xa9.mtl:1:2\"") !=
          NULL);
    free(text);
}

/* Values read back as the same float; non-finite values print as null. */
static void test_numbers(void)
{
    mtl_block b;
    mtl_block_init(&b);
    float odd = nextafterf(0.3f, 1.0f);
    b.params.diffuseRoughness = odd;
    b.params.subsurfaceDmfp = 1234.5f;
    b.params.glassAnisotropy = -1e-7f;
    b.params.iridescenceThickness = 3000;
    char *text = mtl_block_to_json(&b);
    CHECK(text != NULL);
    if (!text)
        return;
    const char *at = strstr(text, "\"diffuseRoughness\": ");
    CHECK(at != NULL);
    if (at)
        CHECK(strtof(at + 20, NULL) == odd);
    CHECK(strstr(text, "\"subsurfaceDmfp\": 1234.5,") != NULL);
    CHECK(strstr(text, "\"glassAnisotropy\": -1e-07,") != NULL);
    CHECK(strstr(text, "\"iridescenceThickness\": 3000,") != NULL);
    json_check j;
    CHECK(json_valid(text, &j));
    free(text);

    b.params.glassIor = NAN;
    b.params.specularIor.g = INFINITY;
    b.params.specularModelType = 9;
    text = mtl_block_to_json(&b);
    CHECK(text != NULL);
    if (!text)
        return;
    CHECK(json_valid(text, &j));
    CHECK(strstr(text, "\"glassIor\": null") != NULL);
    CHECK(strstr(text, "\"specularIor\": [1.5, null, 1.5]") != NULL);
    CHECK(strstr(text, "\"specularModelType\": null") != NULL);
    free(text);
}

/* The checker itself refuses what is not JSON. */
static void test_checker(void)
{
    static const char *const bad[] = {"{", "{\"a\": 1,}", "{\"a\": nan}", "{\"a\": 01}",
                                      "{\"a\": \"\t\"}", "{\"a\": [1 2]}", "{} x", "{\"a\" 1}",
                                      "{\"a\": 1.}", "{\"a\": \"\\x\"}", "{\"a\": -}"};
    json_check j;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        CHECK_MSG(!json_valid(bad[i], &j), "accepted %s", bad[i]);
    CHECK(json_valid("{\"a\": [1, -0.5e+3, true, false, null, {}, []], \"b\": \"\\u00e9\"}", &j));
}

/* A hair block: kind "hair", the one lobe "hair" with every hair parameter
 * once, and no surface lobe. */
static void test_hair(void)
{
    mtl_block b;
    mtl_block_init(&b);
    b.kind = MTL_BLOCK_HAIR;
    b.params.hairColorSource = MTL_HAIRCOLOR_MELANIN;
    b.params.hairEumelanin = 1.3f;
    b.active_lobes = mtl_block_kind_active(b.kind, &b.params);
    char *text = mtl_block_to_json(&b);
    CHECK(text != NULL);
    if (!text)
        return;
    json_check j;
    CHECK_MSG(json_valid(text, &j), "invalid JSON near: %.40s", j.p);
    CHECK_EQ_INT(j.lobe_count, 1);
    CHECK_STR(j.lobe_keys[0], "hair");
    CHECK(strstr(text, "  \"kind\": \"hair\",\n  \"activeLobes\": [\"hair\"],\n"
                       "  \"lobes\": {\n    \"hair\": {\n      \"active\": true,\n"
                       "      \"hairColorSource\": \"melanin\",\n") != NULL);
    CHECK(strstr(text, "      \"hairEumelanin\": 1.3,\n") != NULL);
    CHECK(strstr(text, "      \"hairResidualModel\": \"zinke\",\n") != NULL);
    CHECK(strstr(text, "\"diffuseGain\"") == NULL);
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_param_info *row = mtl_param_get((mtl_param_id)i);
        if (row->lobe != MTL_LOBE_HAIR)
            continue;
        char key[80];
        snprintf(key, sizeof key, "\n      \"%s\": ", row->name);
        const char *at = strstr(text, key);
        CHECK_MSG(at && !strstr(at + 1, key), "key %s", key + 1);
    }
    free(text);
}

int main(void)
{
    test_checker();
    test_structure();
    test_empty_and_default();
    test_escapes();
    test_numbers();
    test_hair();
    return test_summary("test_json");
}
