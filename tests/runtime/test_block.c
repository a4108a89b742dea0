/*
 * test_block.c - the block record: the active-lobe rules, validation, the
 * string pool, parameter overrides, and the .mtlb file form (round trips,
 * truncation, corruption, foreign files, atomic writes).
 */
#include <dirent.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include "harness.h"
#include "mtl/block.h"

/* mtl_block has no padding, so whole records compare with memcmp. */
_Static_assert(sizeof(mtl_block) == MTL_BLOCK_NAME_MAX + 4 + 4 + sizeof(mtl_params) +
                                        sizeof(mtl_span_ref) * MTL_PARAM_COUNT + 4 +
                                        MTL_BLOCK_STRINGS_MAX + sizeof(mtl_program),
               "mtl_block has padding");

static uint32_t bit(mtl_lobe lobe)
{
    return 1u << lobe;
}

static void set3(mtl_params *p, mtl_param_id id, float r, float g, float b)
{
    float v[3] = {r, g, b};
    mtl_params_set(p, id, v);
}

static void set1(mtl_params *p, mtl_param_id id, float x)
{
    set3(p, id, x, x, x);
}

/* A block as the compiler would leave it: a name, a few bound values with
 * spans into two source files. */
static void sample_block(mtl_block *b)
{
    mtl_block_init(b);
    strcpy(b->surface, "McQueen");
    uint32_t car = mtl_block_intern(b, "examples/car.mtl");
    uint32_t dirt = mtl_block_intern(b, "stdlib_materials/Dirt.mtl");
    b->params.diffuseColor = (mtl_rgb){0.7f, 0.02f, 0.01f};
    b->spans[MTL_P_diffuseColor] = (mtl_span_ref){car, 3, 5, 24};
    b->params.specularFaceColor = (mtl_rgb){0.04f, 0.04f, 0.04f};
    b->spans[MTL_P_specularFaceColor] = (mtl_span_ref){car, 9, 9, 30};
    b->params.clearcoatEdgeColor = (mtl_rgb){1, 1, 1};
    b->params.specularRoughness = 0.35f;
    b->spans[MTL_P_specularRoughness] = (mtl_span_ref){dirt, 12, 1, 20};
    b->params.specularModelType = MTL_NDF_BECKMANN;
    b->params.subsurfaceGain = 0.25f;
    b->active_lobes = mtl_block_compute_active(&b->params);
}

static void test_init(void)
{
    mtl_block a, b;
    memset(&a, 0x5a, sizeof a);
    memset(&b, 0xa5, sizeof b);
    mtl_block_init(&a);
    mtl_block_init(&b);
    CHECK(memcmp(&a, &b, sizeof a) == 0);
    mtl_error err = {""};
    CHECK_EQ_INT(mtl_block_validate(&a, &err), 0);
    CHECK_STR(err.message, "");
    CHECK_STR(a.surface, "");
    CHECK_EQ_INT(a.strings_used, 0);
    CHECK_EQ_INT(a.spans[MTL_P_glassIor].source, MTL_SPAN_NONE);
    /* Defaults: diffuse only (every other lobe has zero gain or colours). */
    CHECK_EQ_INT(a.active_lobes, bit(MTL_LOBE_DIFFUSE));
    mtl_block s;
    sample_block(&s);
    CHECK_EQ_INT(mtl_block_validate(&s, &err), 0);
    CHECK_EQ_INT(s.active_lobes, bit(MTL_LOBE_DIFFUSE) | bit(MTL_LOBE_SPECULAR) |
                                     bit(MTL_LOBE_CLEARCOAT) | bit(MTL_LOBE_SUBSURFACE));
}

/* Start from a block with every lobe off. */
static void all_off(mtl_params *p)
{
    mtl_params_default(p);
    p->diffuseGain = 0;
    CHECK_EQ_INT(mtl_block_compute_active(p), 0);
}

static void test_active_diffuse_like(void)
{
    static const struct {
        mtl_lobe lobe;
        mtl_param_id gain, color;
    } rules[] = {
        {MTL_LOBE_DIFFUSE, MTL_P_diffuseGain, MTL_P_diffuseColor},
        {MTL_LOBE_BACK_DIFFUSE, MTL_P_diffuseBackGain, MTL_P_diffuseBackColor},
        {MTL_LOBE_FUZZ, MTL_P_fuzzGain, MTL_P_fuzzColor},
        {MTL_LOBE_SUBSURFACE, MTL_P_subsurfaceGain, MTL_P_subsurfaceColor},
        {MTL_LOBE_SINGLE_SCATTER, MTL_P_singlescatterGain, MTL_P_singlescatterColor},
    };
    for (size_t i = 0; i < sizeof rules / sizeof rules[0]; i++) {
        mtl_params p;
        all_off(&p);
        set1(&p, rules[i].gain, 0.5f);
        set3(&p, rules[i].color, 0, 0, 0);
        CHECK_EQ_INT(mtl_block_compute_active(&p), 0); /* gain without colour */
        for (int c = 0; c < 3; c++) {
            set3(&p, rules[i].color, c == 0 ? 0.1f : 0, c == 1 ? 0.1f : 0, c == 2 ? 0.1f : 0);
            CHECK_EQ_INT(mtl_block_compute_active(&p), bit(rules[i].lobe)); /* any channel */
        }
        set1(&p, rules[i].gain, 0);
        CHECK_EQ_INT(mtl_block_compute_active(&p), 0); /* colour without gain */
    }
}

static void test_active_speculars(void)
{
    static const struct {
        mtl_lobe lobe;
        mtl_param_id mode, face, edge;
    } rules[] = {
        {MTL_LOBE_SPECULAR, MTL_P_specularFresnelMode, MTL_P_specularFaceColor,
         MTL_P_specularEdgeColor},
        {MTL_LOBE_ROUGH_SPECULAR, MTL_P_roughSpecularFresnelMode, MTL_P_roughSpecularFaceColor,
         MTL_P_roughSpecularEdgeColor},
        {MTL_LOBE_CLEARCOAT, MTL_P_clearcoatFresnelMode, MTL_P_clearcoatFaceColor,
         MTL_P_clearcoatEdgeColor},
    };
    for (size_t i = 0; i < sizeof rules / sizeof rules[0]; i++) {
        mtl_params p;
        all_off(&p);
        uint32_t on = bit(rules[i].lobe);
        float artistic[3] = {MTL_FRESNEL_ARTISTIC}, physical[3] = {MTL_FRESNEL_PHYSICAL};
        mtl_params_set(&p, rules[i].mode, artistic);
        set3(&p, rules[i].edge, 0, 0, 0.2f);
        CHECK_EQ_INT(mtl_block_compute_active(&p), on); /* artistic: edge alone */
        set3(&p, rules[i].face, 0, 0.04f, 0);
        CHECK_EQ_INT(mtl_block_compute_active(&p), on);
        mtl_params_set(&p, rules[i].mode, physical);
        CHECK_EQ_INT(mtl_block_compute_active(&p), on); /* physical: face tint */
        set3(&p, rules[i].face, 0, 0, 0);
        CHECK_EQ_INT(mtl_block_compute_active(&p), 0); /* physical ignores the edge */
        mtl_params_set(&p, rules[i].mode, artistic);
        CHECK_EQ_INT(mtl_block_compute_active(&p), on);
        set3(&p, rules[i].edge, 0, 0, 0);
        CHECK_EQ_INT(mtl_block_compute_active(&p), 0);
    }
}

static void test_active_others(void)
{
    mtl_params p;
    all_off(&p);
    p.iridescenceFaceGain = 0.3f;
    CHECK_EQ_INT(mtl_block_compute_active(&p), bit(MTL_LOBE_IRIDESCENCE));
    p.iridescenceFaceGain = 0;
    p.iridescenceEdgeGain = 0.3f;
    CHECK_EQ_INT(mtl_block_compute_active(&p), bit(MTL_LOBE_IRIDESCENCE));
    p.iridescenceEdgeGain = 0;
    CHECK_EQ_INT(mtl_block_compute_active(&p), 0);

    p.reflectionGain = 1;
    CHECK_EQ_INT(mtl_block_compute_active(&p), bit(MTL_LOBE_GLASS)); /* reflection alone */
    p.reflectionGain = 0;
    p.refractionGain = 1;
    CHECK_EQ_INT(mtl_block_compute_active(&p), bit(MTL_LOBE_GLASS)); /* default tint 1 */
    p.refractionColor = (mtl_rgb){0, 0, 0};
    CHECK_EQ_INT(mtl_block_compute_active(&p), 0); /* black tint refracts nothing */
    p.refractionColor = (mtl_rgb){0, 0.5f, 0};
    CHECK_EQ_INT(mtl_block_compute_active(&p), bit(MTL_LOBE_GLASS));

    /* Surface-wide parameters never set a bit, and the GLOBAL bit never appears. */
    all_off(&p);
    p.presence = 1;
    p.specularEnergyCompensation = 1;
    p.clearcoatEnergyCompensation = 1;
    CHECK_EQ_INT(mtl_block_compute_active(&p), 0);
    mtl_params_default(&p);
    p.diffuseBackGain = p.fuzzGain = p.subsurfaceGain = p.singlescatterGain = 1;
    p.iridescenceFaceGain = p.reflectionGain = 1;
    p.specularFaceColor = p.roughSpecularFaceColor = p.clearcoatFaceColor = (mtl_rgb){1, 1, 1};
    CHECK_EQ_INT(mtl_block_compute_active(&p), (1u << MTL_LOBE_REAL_COUNT) - 1);
    /* NaN never activates a lobe. */
    all_off(&p);
    p.fuzzGain = NAN;
    CHECK_EQ_INT(mtl_block_compute_active(&p), 0);
}

/* validate(b) fails and its message contains `want`. */
static void expect_invalid(const mtl_block *b, const char *want, int line)
{
    mtl_error err = {""};
    int rc = mtl_block_validate(b, &err);
    CHECK_MSG(rc == -1, "line %d: block validated, expected '%s'", line, want);
    CHECK_MSG(strstr(err.message, want) != NULL, "line %d: message '%s' lacks '%s'", line,
              err.message, want);
}
#define EXPECT_INVALID(b, want) expect_invalid((b), (want), __LINE__)

static void test_validate_params(void)
{
    mtl_block b;
    mtl_block_init(&b);
    b.params.diffuseGain = NAN;
    EXPECT_INVALID(&b, "parameter 'diffuseGain' is not a finite number");
    mtl_block_init(&b);
    b.params.specularIor.g = INFINITY;
    EXPECT_INVALID(&b, "parameter 'specularIor' is not a finite number (inf (channel g))");
    mtl_block_init(&b);
    b.params.diffuseGain = 2; /* the mask stays right: diffuse is active */
    EXPECT_INVALID(&b, "parameter 'diffuseGain' is 2, outside its range [0, 1]");
    mtl_block_init(&b);
    b.params.diffuseRoughness = -0.5f;
    EXPECT_INVALID(&b, "parameter 'diffuseRoughness' is -0.5, outside its range [0, 1]");
    mtl_block_init(&b);
    b.params.specularIor.b = -1;
    EXPECT_INVALID(&b, "parameter 'specularIor' must be > 0, got -1 (channel b)");
    mtl_block_init(&b);
    b.params.glassIor = 0;
    EXPECT_INVALID(&b, "parameter 'glassIor' must be > 0, got 0");
    mtl_block_init(&b);
    b.params.fuzzConeAngle = -3;
    EXPECT_INVALID(&b, "parameter 'fuzzConeAngle' must be > 0");
    mtl_block_init(&b);
    b.params.clearcoatThickness = -1;
    EXPECT_INVALID(&b, "parameter 'clearcoatThickness' must be >= 0, got -1");
    mtl_block_init(&b);
    b.params.specularModelType = 2;
    EXPECT_INVALID(&b, "parameter 'specularModelType' has enum index 2, outside 0..1");
    mtl_block_init(&b);
    b.params.subsurfaceType = -1;
    EXPECT_INVALID(&b, "parameter 'subsurfaceType' has enum index -1, outside 0..3");
    mtl_block_init(&b);
    b.params.subsurfaceType = MTL_SSS_PATH_TRACED;
    CHECK_EQ_INT(mtl_block_validate(&b, NULL), 0);
    /* The edges of the documented range are valid. */
    b.params.diffuseGain = 1;
    b.params.glassIor = 4;
    b.params.specularAnisotropy = -1;
    CHECK_EQ_INT(mtl_block_validate(&b, NULL), 0);
}

static void test_validate_record(void)
{
    mtl_block b;
    mtl_block_init(&b);
    memset(b.surface, 'A', sizeof b.surface);
    EXPECT_INVALID(&b, "surface name is not NUL-terminated within 64 bytes");
    mtl_block_init(&b);
    strcpy(b.surface, "Car\nPaint");
    EXPECT_INVALID(&b, "surface name contains the control byte 0x0a at 3");
    mtl_block_init(&b);
    memset(b.surface, 'A', sizeof b.surface - 1);
    CHECK_EQ_INT(mtl_block_validate(&b, NULL), 0); /* 63 bytes and a NUL */

    mtl_block_init(&b);
    b.strings_used = MTL_BLOCK_STRINGS_MAX + 1;
    EXPECT_INVALID(&b, "string pool uses 4097 bytes; it holds at most 4096");
    mtl_block_init(&b);
    memcpy(b.strings, "abc", 3);
    b.strings_used = 3;
    EXPECT_INVALID(&b, "string pool does not end with a NUL");

    mtl_block_init(&b);
    uint32_t off = mtl_block_intern(&b, "a.mtl");
    b.spans[MTL_P_fuzzGain] = (mtl_span_ref){off, 1, 1, 4};
    CHECK_EQ_INT(mtl_block_validate(&b, NULL), 0);
    b.spans[MTL_P_fuzzGain].source = 6;
    EXPECT_INVALID(&b, "source span of 'fuzzGain' names string 6, past the pool's 6 bytes");
    b.spans[MTL_P_fuzzGain].source = 2;
    EXPECT_INVALID(&b, "source span of 'fuzzGain' names offset 2, inside a string");
    b.spans[MTL_P_fuzzGain] = (mtl_span_ref){off, 0, 1, 4};
    EXPECT_INVALID(&b, "source span of 'fuzzGain' has line 0 column 1; both are 1-based");
    b.spans[MTL_P_fuzzGain] = (mtl_span_ref){MTL_SPAN_NONE, 3, 0, 0};
    EXPECT_INVALID(&b, "source span of 'fuzzGain' has no file but line 3 column 0");

    mtl_block_init(&b);
    b.active_lobes |= bit(MTL_LOBE_FUZZ);
    EXPECT_INVALID(&b, "marks lobe 'fuzz' active, but its parameters make it inactive");
    mtl_block_init(&b);
    b.active_lobes = 0;
    EXPECT_INVALID(&b, "marks lobe 'diffuse' inactive, but its parameters make it active");
    mtl_block_init(&b);
    b.active_lobes |= bit(MTL_LOBE_GLOBAL);
    EXPECT_INVALID(&b, "lobe 'global' active");
    mtl_block_init(&b);
    b.active_lobes |= 1u << 31;
    EXPECT_INVALID(&b, "marks bit 31 active, but there is no such lobe");
}

static void test_strings(void)
{
    mtl_block b;
    mtl_block_init(&b);
    CHECK_EQ_INT(mtl_block_intern(&b, "examples/car.mtl"), 0);
    CHECK_EQ_INT(mtl_block_intern(&b, "Dirt.mtl"), 17);
    CHECK_EQ_INT(mtl_block_intern(&b, "examples/car.mtl"), 0);
    CHECK_EQ_INT(mtl_block_intern(&b, "Dirt.mtl"), 17);
    CHECK_EQ_INT(mtl_block_intern(&b, "car.mtl"), 26); /* a suffix is a new string */
    CHECK_EQ_INT(mtl_block_intern(&b, ""), 34);
    CHECK_EQ_INT(mtl_block_intern(&b, ""), 34);
    CHECK_EQ_INT(b.strings_used, 35);
    CHECK_EQ_INT(mtl_block_intern(&b, NULL), MTL_SPAN_NONE);
    CHECK_STR(mtl_block_string(&b, 0), "examples/car.mtl");
    CHECK_STR(mtl_block_string(&b, 17), "Dirt.mtl");
    CHECK_STR(mtl_block_string(&b, 34), "");
    CHECK(mtl_block_string(&b, 1) == NULL);
    CHECK(mtl_block_string(&b, 35) == NULL);
    CHECK(mtl_block_string(&b, MTL_SPAN_NONE) == NULL);
    CHECK_EQ_INT(mtl_block_validate(&b, NULL), 0);

    /* Fill the pool: interning stops at the limit and the pool stays valid. */
    char name[32];
    uint32_t last = 0;
    int n = 0;
    for (;; n++) {
        snprintf(name, sizeof name, "materials/m%05d.mtl", n);
        uint32_t off = mtl_block_intern(&b, name);
        if (off == MTL_SPAN_NONE)
            break;
        last = off;
    }
    CHECK(n > 100);
    CHECK(b.strings_used <= MTL_BLOCK_STRINGS_MAX);
    CHECK(b.strings_used + 20 > MTL_BLOCK_STRINGS_MAX);
    snprintf(name, sizeof name, "materials/m%05d.mtl", n - 1);
    CHECK_STR(mtl_block_string(&b, last), name);
    CHECK_EQ_INT(mtl_block_intern(&b, name), last); /* still found when full */
    CHECK_EQ_INT(mtl_block_validate(&b, NULL), 0);
    /* An exactly full pool. */
    mtl_block_init(&b);
    char big[MTL_BLOCK_STRINGS_MAX];
    memset(big, 'x', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    CHECK_EQ_INT(mtl_block_intern(&b, big), 0);
    CHECK_EQ_INT(b.strings_used, MTL_BLOCK_STRINGS_MAX);
    CHECK_EQ_INT(mtl_block_intern(&b, ""), MTL_SPAN_NONE);
    CHECK_EQ_INT(mtl_block_validate(&b, NULL), 0);
}

/* set_param fails with exactly `want` and leaves the block as it was. */
static void expect_set_error(const char *name, const char *value, const char *want, int line)
{
    mtl_block b, before;
    sample_block(&b);
    before = b;
    mtl_error err = {""};
    int clamped = 7;
    int rc = mtl_block_set_param(&b, name, value, &clamped, &err);
    CHECK_MSG(rc == -1, "line %d: set %s=%s succeeded", line, name, value);
    CHECK_MSG(strcmp(err.message, want) == 0, "line %d: message '%s', want '%s'", line,
              err.message, want);
    CHECK_MSG(memcmp(&b, &before, sizeof b) == 0, "line %d: failed set changed the block", line);
    CHECK_EQ_INT(clamped, 0);
}
#define EXPECT_SET_ERROR(n, v, want) expect_set_error((n), (v), (want), __LINE__)

static void test_set_param_errors(void)
{
    EXPECT_SET_ERROR("specularRoughnes", "0.2",
                     "unknown parameter 'specularRoughnes'; did you mean 'specularRoughness'?");
    EXPECT_SET_ERROR("difuseGain", "1", "unknown parameter 'difuseGain'; did you mean 'diffuseGain'?");
    EXPECT_SET_ERROR("diffsueColor", "1",
                     "unknown parameter 'diffsueColor'; did you mean 'diffuseColor'?");
    EXPECT_SET_ERROR("roughness", "1", "unknown parameter 'roughness'");
    EXPECT_SET_ERROR("zzzzzzzzzzzzzzzz", "1", "unknown parameter 'zzzzzzzzzzzzzzzz'");
    EXPECT_SET_ERROR("", "1", "unknown parameter ''");
    EXPECT_SET_ERROR("specularIor", "-1", "'specularIor' must be > 0, got -1");
    EXPECT_SET_ERROR("specularIor", "1.5,0,1.5", "'specularIor' must be > 0, got 0");
    EXPECT_SET_ERROR("glassIor", "-2.5", "'glassIor' must be > 0, got -2.5");
    EXPECT_SET_ERROR("diffuseGain", "-0.5", "'diffuseGain' must be >= 0, got -0.5");
    EXPECT_SET_ERROR("diffuseColor", "x", "'diffuseColor' takes r,g,b or one number, got 'x'");
    EXPECT_SET_ERROR("diffuseColor", "1,2", "'diffuseColor' takes r,g,b or one number, got '1,2'");
    EXPECT_SET_ERROR("diffuseColor", "1,2,3,4",
                     "'diffuseColor' takes r,g,b or one number, got '1,2,3,4'");
    EXPECT_SET_ERROR("diffuseColor", "1,,3", "'diffuseColor' takes r,g,b or one number, got '1,,3'");
    EXPECT_SET_ERROR("diffuseColor", "", "'diffuseColor' takes r,g,b or one number, got ''");
    EXPECT_SET_ERROR("diffuseColor", "0.5,nan,1", "'diffuseColor' must be a finite number, got "
                                                  "'0.5,nan,1'");
    EXPECT_SET_ERROR("specularModelType", "phong", "'specularModelType' takes one of: beckmann ggx");
    EXPECT_SET_ERROR("specularModelType", "1", "'specularModelType' takes one of: beckmann ggx");
    EXPECT_SET_ERROR("subsurfaceType", "Burley",
                     "'subsurfaceType' takes one of: jensen deon burley pathTraced");
    EXPECT_SET_ERROR("diffuseGain", "abc", "'diffuseGain' takes a number, got 'abc'");
    EXPECT_SET_ERROR("diffuseGain", "1x", "'diffuseGain' takes a number, got '1x'");
    EXPECT_SET_ERROR("diffuseGain", "", "'diffuseGain' takes a number, got ''");
    EXPECT_SET_ERROR("diffuseGain", "0.5,0.5,0.5", "'diffuseGain' takes a number, got '0.5,0.5,0.5'");
    EXPECT_SET_ERROR("diffuseGain", "nan", "'diffuseGain' must be a finite number, got 'nan'");
    EXPECT_SET_ERROR("diffuseGain", "inf", "'diffuseGain' must be a finite number, got 'inf'");
    EXPECT_SET_ERROR("diffuseGain", "1e999", "'diffuseGain' must be a finite number, got '1e999'");
    EXPECT_SET_ERROR("diffuseGain", "1e39", "'diffuseGain' must be a finite number, got '1e39'");
    mtl_block b;
    mtl_block_init(&b);
    CHECK_EQ_INT(mtl_block_set_param(&b, NULL, "1", NULL, NULL), -1);
    CHECK_EQ_INT(mtl_block_set_param(&b, "diffuseGain", NULL, NULL, NULL), -1);
}

static void test_set_param_values(void)
{
    mtl_block b;
    mtl_error err = {""};
    int clamped = 7;
    sample_block(&b);
    CHECK_EQ_INT(mtl_block_set_param(&b, "specularRoughness", "0.3", &clamped, &err), 0);
    CHECK_EQ_INT(clamped, 0);
    CHECK(b.params.specularRoughness == 0.3f);
    CHECK_EQ_INT(b.spans[MTL_P_specularRoughness].source, MTL_SPAN_NONE);
    CHECK_EQ_INT(b.spans[MTL_P_specularRoughness].line, 0);
    CHECK_EQ_INT(mtl_block_set_param(&b, "specularRoughness", " 1.5 ", &clamped, &err), 0);
    CHECK_EQ_INT(clamped, 1);
    CHECK(b.params.specularRoughness == 1.0f);
    CHECK_EQ_INT(mtl_block_set_param(&b, "specularAnisotropy", "-7", &clamped, &err), 0);
    CHECK_EQ_INT(clamped, 1);
    CHECK(b.params.specularAnisotropy == -1.0f);
    CHECK_EQ_INT(mtl_block_set_param(&b, "diffuseColor", "0.1,0.2,0.3", &clamped, &err), 0);
    CHECK_EQ_INT(clamped, 0);
    CHECK(b.params.diffuseColor.r == 0.1f && b.params.diffuseColor.g == 0.2f &&
          b.params.diffuseColor.b == 0.3f);
    CHECK_EQ_INT(b.spans[MTL_P_diffuseColor].source, MTL_SPAN_NONE);
    CHECK_EQ_INT(mtl_block_set_param(&b, "diffuseColor", " 0.25 ", &clamped, &err), 0);
    CHECK(b.params.diffuseColor.r == 0.25f && b.params.diffuseColor.g == 0.25f &&
          b.params.diffuseColor.b == 0.25f);
    CHECK_EQ_INT(mtl_block_set_param(&b, "diffuseColor", "2, 0.5 ,0", &clamped, &err), 0);
    CHECK_EQ_INT(clamped, 1);
    CHECK(b.params.diffuseColor.r == 1 && b.params.diffuseColor.g == 0.5f &&
          b.params.diffuseColor.b == 0);
    CHECK_EQ_INT(mtl_block_set_param(&b, "specularIor", "0.001", &clamped, &err), 0);
    CHECK_EQ_INT(clamped, 1); /* possible, but below the documented 0.01 */
    CHECK(b.params.specularIor.g == 0.01f);
    CHECK_EQ_INT(mtl_block_set_param(&b, "specularModelType", "ggx", NULL, &err), 0);
    CHECK_EQ_INT(b.params.specularModelType, MTL_NDF_GGX);
    CHECK_EQ_INT(mtl_block_set_param(&b, "subsurfaceType", "pathTraced", &clamped, &err), 0);
    CHECK_EQ_INT(clamped, 0);
    CHECK_EQ_INT(b.params.subsurfaceType, MTL_SSS_PATH_TRACED);
    CHECK_EQ_INT(mtl_block_set_param(&b, "presence", "0.5", &clamped, &err), 0);
    CHECK(b.params.presence == 0.5f);
    CHECK_EQ_INT(mtl_block_validate(&b, &err), 0);
    /* The active mask follows: diffuse off, fuzz on, specular physical. */
    CHECK_EQ_INT(mtl_block_set_param(&b, "diffuseGain", "0", NULL, &err), 0);
    CHECK_EQ_INT(b.active_lobes & bit(MTL_LOBE_DIFFUSE), 0);
    CHECK_EQ_INT(mtl_block_set_param(&b, "fuzzGain", "1", NULL, &err), 0);
    CHECK(b.active_lobes & bit(MTL_LOBE_FUZZ));
    CHECK_EQ_INT(mtl_block_set_param(&b, "clearcoatFresnelMode", "physical", NULL, &err), 0);
    CHECK_EQ_INT(b.active_lobes & bit(MTL_LOBE_CLEARCOAT), 0); /* edge only, face 0 */
    CHECK_EQ_INT(b.active_lobes, mtl_block_compute_active(&b.params));
    CHECK_EQ_INT(mtl_block_validate(&b, &err), 0);
    /* Untouched spans keep their sources. */
    CHECK_STR(mtl_block_string(&b, b.spans[MTL_P_specularFaceColor].source), "examples/car.mtl");
}

/* ---- the file form ---- */

static size_t encode_sample(unsigned char **out, mtl_block *b)
{
    sample_block(b);
    size_t size = mtl_block_encoded_size(b);
    *out = malloc(size);
    if (!*out)
        return 0;
    mtl_error err = {""};
    size_t n = mtl_block_encode(b, *out, size, &err);
    CHECK_EQ_INT(n, size);
    CHECK_STR(err.message, "");
    return n;
}

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void put_le32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

static void test_encode_decode(void)
{
    mtl_block b, back;
    unsigned char *data;
    size_t size = encode_sample(&data, &b);
    CHECK(data != NULL);
    if (!data)
        return;
    CHECK_EQ_INT(size, 48 + 64 + 4 + 4 * MTL_PARAM_SLOTS + 16 * MTL_PARAM_COUNT + b.strings_used);
    /* The header, byte by byte. */
    CHECK(memcmp(data, "MTLB\r\n\x1a\n", 8) == 0);
    CHECK_EQ_INT(le32(data + 8), MTL_BLOCK_VERSION);
    CHECK(data[8] == 3 && data[9] == 0 && data[10] == 0 && data[11] == 0);
    CHECK_EQ_INT(le32(data + 12), 48);
    CHECK_EQ_INT(le32(data + 16), mtl_schema_hash());
    CHECK_EQ_INT(le32(data + 20), MTL_PARAM_SLOTS);
    CHECK_EQ_INT(le32(data + 24), MTL_PARAM_COUNT);
    CHECK_EQ_INT(le32(data + 28), b.strings_used);
    CHECK_EQ_INT(le32(data + 32), 0);
    CHECK_EQ_INT(le32(data + 36), b.active_lobes);
    CHECK_EQ_INT(le32(data + 40), size - 48);
    CHECK_EQ_INT(le32(data + 44), crc32(crc32(0, Z_NULL, 0), data + 48, (uInt)(size - 48)));
    CHECK(memcmp(data + 48, "McQueen\0\0", 9) == 0);
    CHECK_EQ_INT(le32(data + 48 + 64), MTL_BLOCK_SURFACE); /* the kind */
    float gain; /* diffuseGain is slot 0, little-endian IEEE-754 */
    uint32_t word = le32(data + 48 + 64 + 4);
    memcpy(&gain, &word, 4);
    CHECK(gain == 1.0f);

    memset(&back, 0x77, sizeof back);
    mtl_error err = {""};
    CHECK_EQ_INT(mtl_block_decode(data, size, "<memory>", &back, &err), 0);
    CHECK_STR(err.message, "");
    CHECK(memcmp(&b, &back, sizeof b) == 0);

    /* Too small a buffer, and an invalid block, encode to nothing. */
    CHECK_EQ_INT(mtl_block_encode(&b, data, size - 1, &err), 0);
    CHECK(strstr(err.message, "the buffer has") != NULL);
    b.params.glassIor = NAN;
    CHECK_EQ_INT(mtl_block_encode(&b, data, size, &err), 0);
    CHECK(strstr(err.message, "cannot encode an invalid block: parameter 'glassIor'") != NULL);
    /* A name with bytes after its NUL is written, and read back, zero-padded. */
    sample_block(&b);
    memcpy(b.surface, "Short\0garbage", 14);
    CHECK_EQ_INT(mtl_block_encode(&b, data, size, &err), size);
    CHECK_EQ_INT(mtl_block_decode(data, size, "x", &back, &err), 0);
    CHECK_STR(back.surface, "Short");
    CHECK_EQ_INT(back.surface[6], 0);
    free(data);
}

/* decode of data fails with exactly `want`. */
static void expect_decode_error(const unsigned char *data, size_t size, const char *want, int line)
{
    mtl_block out;
    mtl_error err = {""};
    int rc = mtl_block_decode(data, size, "x.mtlb", &out, &err);
    CHECK_MSG(rc == -1, "line %d: decode succeeded", line);
    CHECK_MSG(strcmp(err.message, want) == 0, "line %d: message '%s', want '%s'", line,
              err.message, want);
}
#define EXPECT_DECODE_ERROR(d, n, want) expect_decode_error((d), (n), (want), __LINE__)

static void test_truncation(void)
{
    mtl_block b;
    unsigned char *data;
    size_t size = encode_sample(&data, &b);
    if (!data)
        return;
    EXPECT_DECODE_ERROR(data, 12, "'x.mtlb' is truncated: 12 bytes, a block header needs 48");
    EXPECT_DECODE_ERROR(data, 0, "'x.mtlb' is truncated: 0 bytes, a block header needs 48");
    char want[128];
    snprintf(want, sizeof want, "'x.mtlb' is truncated: 100 bytes of %zu", size);
    EXPECT_DECODE_ERROR(data, 100, want);
    int refused = 0;
    for (size_t len = 0; len < size; len++) {
        mtl_block out;
        mtl_error err = {""};
        unsigned char *copy = malloc(len ? len : 1); /* exact size, so ASan sees overreads */
        memcpy(copy, data, len);
        int rc = mtl_block_decode(copy, len, "x.mtlb", &out, &err);
        refused += rc == -1 && strstr(err.message, "'x.mtlb' is truncated") == err.message;
        free(copy);
    }
    CHECK_EQ_INT(refused, size);
    free(data);
}

static void test_corruption(void)
{
    mtl_block b;
    unsigned char *data;
    size_t size = encode_sample(&data, &b);
    if (!data)
        return;
    int refused = 0, accepted_valid = 0;
    for (size_t i = 0; i < size; i++) {
        for (int flip = 0; flip < 2; flip++) {
            unsigned char saved = data[i];
            data[i] ^= flip ? 0xff : 0x01;
            mtl_block out;
            mtl_error err = {""};
            int rc = mtl_block_decode(data, size, "x.mtlb", &out, &err);
            if (rc == 0)
                accepted_valid += mtl_block_validate(&out, NULL) == 0;
            else
                refused += err.message[0] != '\0';
            data[i] = saved;
        }
    }
    CHECK_EQ_INT(refused + accepted_valid, 2 * size);
    CHECK_EQ_INT(refused, 2 * size); /* every byte matters: header fields or the checksum */
    free(data);
}

static void test_foreign_files(void)
{
    mtl_block b;
    unsigned char *data;
    size_t size = encode_sample(&data, &b);
    if (!data)
        return;
    unsigned char *copy = malloc(size + 1);
    if (!copy)
        return;
    char want[256];
#define FRESH() memcpy(copy, data, size)
    FRESH();
    copy[0] = 'X';
    EXPECT_DECODE_ERROR(copy, size, "'x.mtlb' is not an mtl block file (bad magic)");
    FRESH();
    copy[8] = 7; /* a newer format: nothing else recomputed */
    EXPECT_DECODE_ERROR(copy, size, "'x.mtlb' is block format version 7; this mtl reads version 3");
    FRESH();
    put_le32(copy + 12, 64);
    EXPECT_DECODE_ERROR(copy, size, "'x.mtlb' has a 64-byte header; version 3 headers are 48 bytes");
    FRESH();
    put_le32(copy + 16, mtl_schema_hash() ^ 1u);
    snprintf(want, sizeof want, "'x.mtlb' was built with a different parameter schema (hash %08lx; "
             "this mtl's is %08lx)", (unsigned long)(mtl_schema_hash() ^ 1u),
             (unsigned long)mtl_schema_hash());
    EXPECT_DECODE_ERROR(copy, size, want);
    FRESH();
    put_le32(copy + 20, MTL_PARAM_SLOTS + 1);
    snprintf(want, sizeof want, "'x.mtlb' has %d parameter slots and %d spans; this mtl's schema "
             "has %d and %d", MTL_PARAM_SLOTS + 1, MTL_PARAM_COUNT, MTL_PARAM_SLOTS, MTL_PARAM_COUNT);
    EXPECT_DECODE_ERROR(copy, size, want);
    FRESH();
    put_le32(copy + 28, 5000);
    EXPECT_DECODE_ERROR(copy, size, "'x.mtlb' has a 5000-byte string pool; the limit is 4096 bytes");
    FRESH();
    put_le32(copy + 32, 16); /* a program the payload does not hold */
    snprintf(want, sizeof want, "'x.mtlb' declares a %zu-byte payload, but its counts make %zu",
             size - 48, size - 48 + 16);
    EXPECT_DECODE_ERROR(copy, size, want);
    FRESH();
    put_le32(copy + 32, 1u << 20);
    EXPECT_DECODE_ERROR(copy, size, "'x.mtlb' declares a 1048576-byte pattern program; the "
                                    "largest is 9168");
    FRESH();
    put_le32(copy + 40, (uint32_t)(size - 47));
    snprintf(want, sizeof want, "'x.mtlb' declares a %zu-byte payload, but its counts make %zu",
             size - 47, size - 48);
    EXPECT_DECODE_ERROR(copy, size, want);
    FRESH();
    copy[size] = 0;
    EXPECT_DECODE_ERROR(copy, size + 1, "'x.mtlb' has 1 unexpected bytes after the block");
    FRESH();
    copy[size - 1] ^= 0x20;
    EXPECT_DECODE_ERROR(copy, size, "'x.mtlb' checksum mismatch: the file is corrupted");
    FRESH();
    put_le32(copy + 36, b.active_lobes ^ (1u << MTL_LOBE_GLASS));
    snprintf(want, sizeof want, "'x.mtlb' holds an invalid block: active-lobe mask 0x%lx marks "
             "lobe 'glass' active, but its parameters make it inactive",
             (unsigned long)(b.active_lobes ^ (1u << MTL_LOBE_GLASS)));
    EXPECT_DECODE_ERROR(copy, size, want);
    /* A consistent file (checksum recomputed) whose value is impossible. */
    FRESH();
    uint32_t nan_bits = 0x7fc00000u;
    put_le32(copy + 48 + 64 + 4 + 4 * mtl_param_get(MTL_P_glassIor)->slot, nan_bits);
    put_le32(copy + 44, (uint32_t)crc32(crc32(0, Z_NULL, 0), copy + 48, (uInt)(size - 48)));
    EXPECT_DECODE_ERROR(copy, size, "'x.mtlb' holds an invalid block: parameter 'glassIor' is not "
                                    "a finite number (nan)");
    mtl_block out;
    mtl_error err = {""};
    CHECK_EQ_INT(mtl_block_decode(NULL, 0, NULL, &out, &err), -1);
    CHECK_STR(err.message, "'<memory>' is truncated: 0 bytes, a block header needs 48");
#undef FRESH
    free(copy);
    free(data);
}

/* Consistent files (checksum recomputed) with random payload words: decoding
 * never crashes, and whatever it accepts is valid. */
static void test_random_payloads(void)
{
    mtl_block b;
    unsigned char *data;
    size_t size = encode_sample(&data, &b);
    if (!data)
        return;
    unsigned char *copy = malloc(size);
    if (!copy)
        return;
    uint32_t state = 12345u;
    int accepted = 0, consistent = 1;
    for (int round = 0; round < 3000; round++) {
        memcpy(copy, data, size);
        int edits = 1 + round % 8;
        for (int e = 0; e < edits; e++) {
            state = state * 1664525u + 1013904223u;
            size_t at = 48 + (state >> 8) % (size - 48);
            state = state * 1664525u + 1013904223u;
            copy[at] = (unsigned char)(state >> 24);
        }
        put_le32(copy + 44, (uint32_t)crc32(crc32(0, Z_NULL, 0), copy + 48, (uInt)(size - 48)));
        mtl_block out;
        mtl_error err = {""};
        if (mtl_block_decode(copy, size, "x.mtlb", &out, &err) == 0) {
            accepted++;
            consistent &= mtl_block_validate(&out, NULL) == 0;
        } else {
            consistent &= strstr(err.message, "'x.mtlb' holds an invalid block: ") == err.message;
        }
    }
    CHECK(consistent);
    CHECK(accepted > 0); /* some edits land on harmless bytes, e.g. inside a path */
    free(copy);
    free(data);
}

/* ---- files ---- */

static char test_dir[64];

/* Number of entries in test_dir whose name starts with `prefix`. */
static int count_entries(const char *prefix)
{
    DIR *d = opendir(test_dir);
    int n = 0;
    if (!d)
        return -1;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return n;
}

static void test_files(void)
{
    char path[128], other[128];
    mtl_block b, back;
    mtl_error err = {""};
    sample_block(&b);
    snprintf(path, sizeof path, "%s/car.mtlb", test_dir);
    CHECK_EQ_INT(mtl_block_write_file(&b, path, &err), 0);
    CHECK_STR(err.message, "");
    CHECK_EQ_INT(count_entries("car.mtlb"), 1); /* no temporary left beside it */
    memset(&back, 0, sizeof back);
    CHECK_EQ_INT(mtl_block_read_file(path, &back, &err), 0);
    CHECK(memcmp(&b, &back, sizeof b) == 0);
    struct stat st;
    CHECK_EQ_INT(stat(path, &st), 0);
    CHECK_EQ_INT(st.st_mode & 0777, 0644);
    CHECK_EQ_INT((size_t)st.st_size, mtl_block_encoded_size(&b));

    /* Overwriting keeps the old file's mode and replaces the content. */
    CHECK_EQ_INT(chmod(path, 0600), 0);
    CHECK_EQ_INT(mtl_block_set_param(&b, "fuzzGain", "1", NULL, &err), 0);
    CHECK_EQ_INT(mtl_block_write_file(&b, path, &err), 0);
    CHECK_EQ_INT(stat(path, &st), 0);
    CHECK_EQ_INT(st.st_mode & 0777, 0600);
    CHECK_EQ_INT(mtl_block_read_file(path, &back, &err), 0);
    CHECK(memcmp(&b, &back, sizeof b) == 0);
    CHECK_EQ_INT(count_entries("car.mtlb"), 1);

    /* A folder that does not exist: an error, nothing left. */
    snprintf(other, sizeof other, "%s/missing/car.mtlb", test_dir);
    CHECK_EQ_INT(mtl_block_write_file(&b, other, &err), -1);
    char want[256];
    snprintf(want, sizeof want, "cannot write '%s': No such file or directory", other);
    CHECK_STR(err.message, want);
    CHECK(access(other, F_OK) != 0);
    /* The target is a folder: the rename fails and the temporary is removed. */
    snprintf(other, sizeof other, "%s/folder.mtlb", test_dir);
    CHECK_EQ_INT(mkdir(other, 0755), 0);
    CHECK_EQ_INT(mtl_block_write_file(&b, other, &err), -1);
    CHECK(strstr(err.message, "cannot write '") == err.message);
    CHECK_EQ_INT(count_entries("folder.mtlb"), 1);
    CHECK_EQ_INT(mtl_block_read_file(other, &back, &err), -1);
    snprintf(want, sizeof want, "cannot read '%s': not a regular file", other);
    CHECK_STR(err.message, want);
    rmdir(other);
    /* A folder without write permission (meaningless for root, who may write anywhere). */
    if (geteuid() != 0) {
        snprintf(other, sizeof other, "%s/locked", test_dir);
        CHECK_EQ_INT(mkdir(other, 0555), 0);
        snprintf(other, sizeof other, "%s/locked/car.mtlb", test_dir);
        CHECK_EQ_INT(mtl_block_write_file(&b, other, &err), -1);
        snprintf(want, sizeof want, "cannot write '%s': Permission denied", other);
        CHECK_STR(err.message, want);
        snprintf(other, sizeof other, "%s/locked", test_dir);
        rmdir(other);
    }
    /* An invalid block is not written. */
    b.params.diffuseGain = -1;
    snprintf(other, sizeof other, "%s/bad.mtlb", test_dir);
    CHECK_EQ_INT(mtl_block_write_file(&b, other, &err), -1);
    CHECK(strstr(err.message, "invalid block: parameter 'diffuseGain' must be >= 0") != NULL);
    CHECK_EQ_INT(count_entries("bad.mtlb"), 0);

    snprintf(other, sizeof other, "%s/none.mtlb", test_dir);
    CHECK_EQ_INT(mtl_block_read_file(other, &back, &err), -1);
    snprintf(want, sizeof want, "cannot read '%s': No such file or directory", other);
    CHECK_STR(err.message, want);
    /* A file over 16 MiB is refused before it is read. */
    snprintf(other, sizeof other, "%s/huge.mtlb", test_dir);
    int fd = open(other, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    CHECK(fd >= 0 && ftruncate(fd, (off_t)17 << 20) == 0);
    if (fd >= 0)
        close(fd);
    CHECK_EQ_INT(mtl_block_read_file(other, &back, &err), -1);
    snprintf(want, sizeof want, "'%s' is 17825792 bytes; a block file is at most 16 MiB", other);
    CHECK_STR(err.message, want);
    unlink(other);
    /* A short file names itself in the message. */
    snprintf(other, sizeof other, "%s/short.mtlb", test_dir);
    FILE *f = fopen(other, "wb");
    CHECK(f != NULL);
    if (f) {
        fwrite("MTLB\r\n\x1a\n", 1, 8, f);
        fclose(f);
    }
    CHECK_EQ_INT(mtl_block_read_file(other, &back, &err), -1);
    snprintf(want, sizeof want, "'%s' is truncated: 8 bytes, a block header needs 48", other);
    CHECK_STR(err.message, want);
    unlink(other);
    unlink(path);
}

/* A hair block: its mask is the hair bit from the hair gains, it round-trips
 * through the file form with its kind, and the kinds keep their parameters
 * apart (validation, set_param). */
static void test_hair_kind(void)
{
    mtl_block b;
    mtl_block_init(&b);
    CHECK_EQ_INT(b.kind, MTL_BLOCK_SURFACE);
    CHECK_EQ_INT(b.active_lobes & bit(MTL_LOBE_HAIR), 0); /* hair gains never light a surface */
    b.kind = MTL_BLOCK_HAIR;
    b.active_lobes = mtl_block_kind_active(MTL_BLOCK_HAIR, &b.params);
    CHECK_EQ_INT(b.active_lobes, bit(MTL_LOBE_HAIR)); /* the defaults scatter */
    mtl_error err = {""};
    CHECK_MSG(mtl_block_validate(&b, &err) == 0, "%s", err.message);
    /* Each gain alone lights it; the residual needs the compensation too. */
    mtl_params p = b.params;
    p.hairGainR = p.hairGainTT = p.hairGainTRT = 0;
    CHECK_EQ_INT(mtl_block_kind_active(MTL_BLOCK_HAIR, &p), bit(MTL_LOBE_HAIR));
    p.hairEnergyCompensation = 0;
    CHECK_EQ_INT(mtl_block_kind_active(MTL_BLOCK_HAIR, &p), 0);
    p.hairGainTT = 0.5f;
    CHECK_EQ_INT(mtl_block_kind_active(MTL_BLOCK_HAIR, &p), bit(MTL_LOBE_HAIR));
    p.hairGainTT = NAN;
    CHECK_EQ_INT(mtl_block_kind_active(MTL_BLOCK_HAIR, &p), 0);
    CHECK_EQ_INT(mtl_block_kind_active(7, &b.params), 0);
    CHECK_STR(mtl_block_kind_name(MTL_BLOCK_HAIR), "hair");
    CHECK(mtl_block_kind_name(2) == NULL);

    /* The mask must match the kind: the surface bits a hair block's diffuse
     * defaults would imply are not its. */
    mtl_block bad = b;
    bad.active_lobes |= bit(MTL_LOBE_DIFFUSE);
    EXPECT_INVALID(&bad, "marks lobe 'diffuse' active");
    bad = b;
    bad.kind = 2;
    EXPECT_INVALID(&bad, "block kind 2 is neither 0 (surface) nor 1 (hair)");
    bad = b;
    bad.kind = MTL_BLOCK_SURFACE;
    EXPECT_INVALID(&bad, "marks lobe 'diffuse' inactive");
    bad.active_lobes = mtl_block_compute_active(&bad.params) | bit(MTL_LOBE_HAIR);
    EXPECT_INVALID(&bad, "marks lobe 'hair' active, but its parameters make it inactive");

    /* set_param keeps to the kind. */
    CHECK_EQ_INT(mtl_block_set_param(&b, "hairGainR", "0.25", NULL, &err), 0);
    CHECK(b.params.hairGainR == 0.25f);
    CHECK_EQ_INT(mtl_block_set_param(&b, "hairColorSource", "melanin", NULL, &err), 0);
    CHECK_EQ_INT(b.params.hairColorSource, MTL_HAIRCOLOR_MELANIN);
    CHECK_EQ_INT(mtl_block_set_param(&b, "diffuseGain", "0.5", NULL, &err), -1);
    CHECK_STR(err.message, "'diffuseGain' is a surface-lobe parameter; this is a hair block");
    CHECK_EQ_INT(mtl_block_set_param(&b, "presence", "0.5", NULL, &err), 0);
    mtl_block s;
    mtl_block_init(&s);
    CHECK_EQ_INT(mtl_block_set_param(&s, "hairIor", "1.6", NULL, &err), -1);
    CHECK_STR(err.message, "'hairIor' is a hair parameter; this is a surface block");

    /* File round trip keeps the kind; a damaged kind is refused. */
    size_t size = mtl_block_encoded_size(&b);
    unsigned char *data = malloc(size);
    CHECK(data && mtl_block_encode(&b, data, size, &err) == size);
    if (!data)
        return;
    CHECK_EQ_INT(le32(data + 48 + 64), MTL_BLOCK_HAIR);
    mtl_block back;
    CHECK_MSG(mtl_block_decode(data, size, "h.mtlb", &back, &err) == 0, "%s", err.message);
    CHECK(memcmp(&back, &b, sizeof back) == 0);
    put_le32(data + 48 + 64, 5);
    put_le32(data + 44, (uint32_t)crc32(crc32(0, Z_NULL, 0), data + 48, (uInt)(size - 48)));
    CHECK_EQ_INT(mtl_block_decode(data, size, "h.mtlb", &back, &err), -1);
    CHECK_STR(err.message, "'h.mtlb' holds an invalid block: block kind 5 is neither 0 "
                           "(surface) nor 1 (hair)");
    free(data);
}

int main(void)
{
    test_init();
    test_active_diffuse_like();
    test_active_speculars();
    test_active_others();
    test_validate_params();
    test_validate_record();
    test_strings();
    test_set_param_errors();
    test_set_param_values();
    test_encode_decode();
    test_truncation();
    test_corruption();
    test_foreign_files();
    test_random_payloads();
    test_hair_kind();
    snprintf(test_dir, sizeof test_dir, "/tmp/mtl-test-block-XXXXXX");
    if (mkdtemp(test_dir)) {
        test_files();
        CHECK_EQ_INT(rmdir(test_dir), 0);
    } else {
        CHECK_MSG(0, "cannot make a temporary folder");
    }
    return test_summary("test_block");
}
