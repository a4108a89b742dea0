/*
 * tests/lowering/test_lower.c - the per-lobe "over" of the lowering, checked
 * against the formulas of lang/SPEC.md computed here independently.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/compiler.h"

static mtl_compiler *cc;
static mtl_block blk;

/* Compile `text`; returns 0 on success. Prints diagnostics on failure. */
static int compile(const char *text, const char *surface)
{
    int rc = mtl_compiler_compile_text(cc, "test.mtl", text, strlen(text), surface, &blk);
    if (rc != 0 && getenv("MTL_TEST_VERBOSE"))
        mtl_diags_print(mtl_compiler_diags(cc), mtl_compiler_sources(cc), stderr);
    return rc;
}

static int has_message(const char *needle)
{
    const mtl_diags *d = mtl_compiler_diags(cc);
    for (uint32_t i = 0; i < d->count; i++)
        if (strstr(d->items[i].message, needle)) return 1;
    return 0;
}

static uint32_t bit(mtl_lobe l) { return 1u << l; }

#define TWO_SPECULARS                                                                   \
    "material Low { specular { specularFaceColor = rgb(0.2); specularRoughness = 0.2;"  \
    " specularIor = rgb(1.5); } clearcoat { clearcoatFaceColor = rgb(0.04);"            \
    " clearcoatEdgeColor = rgb(1); clearcoatRoughness = 0.05; } }\n"                    \
    "material High { specular { specularFaceColor = rgb(0.6); specularRoughness = 0.8;" \
    " specularIor = rgb(2.0); } diffuse { diffuseColor = rgb(0.5, 0.4, 0.3);"           \
    " diffuseGain = 0.8; } }\n"

static void test_single_layer(void)
{
    CHECK_EQ_INT(compile("material P { diffuse { diffuseColor = rgb(0.5); }"
                         " specular { specularFaceColor = rgb(0.04); specularEdgeColor = rgb(1); } }",
                         NULL), 0);
    CHECK_EQ_INT(blk.active_lobes, bit(MTL_LOBE_DIFFUSE) | bit(MTL_LOBE_SPECULAR));
    CHECK_NEAR(blk.params.diffuseColor.g, 0.5, 0);
    CHECK_NEAR(blk.params.diffuseGain, 1, 0); /* schema default inside a named lobe */
    CHECK_NEAR(blk.params.specularRoughness, 0.2f, 0);
    CHECK_NEAR(blk.params.clearcoatFaceColor.r, 0, 0); /* unnamed lobe: weight 0 */
    CHECK_STR(blk.surface, "P");
}

static void test_over_formulas(void)
{
    const double m = 0.3;
    CHECK_EQ_INT(compile(TWO_SPECULARS "surface S = High mask 0.3 over Low;", NULL), 0);
    /* WEIGHT: premultiplied; LINEAR family with w = a / A' = 0.3 (A = 1 below). */
    CHECK_NEAR(blk.params.specularFaceColor.r, m * 0.6 + (1 - m) * 0.2, 1e-6);
    /* ALPHA: the width r^2 mixes, sqrt(0.7 * 0.04 + 0.3 * 0.64) = sqrt(0.22). */
    CHECK_NEAR(blk.params.specularRoughness, sqrt(0.22), 1e-6);
    /* LINEAR IOR: 0.7 * 1.5 + 0.3 * 2.0 = 1.65. */
    CHECK_NEAR(blk.params.specularIor.g, 1.65, 1e-6);
    /* Nothing below for diffuse: colour is the top layer's, the gain is scaled. */
    CHECK_NEAR(blk.params.diffuseColor.b, 0.3, 1e-7);
    CHECK_NEAR(blk.params.diffuseGain, m * 0.8, 1e-7);
    /* High does not speak for the clearcoat: it passes through untouched. */
    CHECK_NEAR(blk.params.clearcoatFaceColor.r, 0.04f, 0);
    CHECK_NEAR(blk.params.clearcoatRoughness, 0.05f, 0);
    CHECK_EQ_INT(blk.active_lobes, bit(MTL_LOBE_DIFFUSE) | bit(MTL_LOBE_SPECULAR) |
                                        bit(MTL_LOBE_CLEARCOAT));
}

/* The ALPHA and LINEAR-IOR domains of every microfacet roughness and every
 * IOR, against values worked by hand: r 0.2 over 0.8 at mask 0.5 gives
 * sqrt((0.04 + 0.64) / 2) = sqrt(0.34); IOR 1.33 over 2.4 gives 1.865. */
static void test_alpha_and_ior_domains(void)
{
    CHECK_EQ_INT(compile(
        "material Smooth {"
        " specular { specularFaceColor = 1; specularRoughness = 0.2; specularIor = 1.33; }"
        " roughSpecular { roughSpecularFaceColor = 1; roughSpecularRoughness = 0.2; }"
        " clearcoat { clearcoatFaceColor = 1; clearcoatRoughness = 0.2; clearcoatIor = 1.33; }"
        " iridescence { iridescenceFaceGain = 1; iridescenceRoughness = 0.2;"
        " iridescenceFilmIor = 1.33; iridescenceSubstrateIor = 1.33; }"
        " subsurface { subsurfaceGain = 1; subsurfaceIor = 1.33; }"
        " singleScatter { singlescatterGain = 1; singlescatterIor = 1.33; }"
        " glass { refractionGain = 1; glassRoughness = 0.2; glassIor = 1.33; }"
        " diffuse { diffuseRoughness = 0.2; } }\n"
        "material Rough {"
        " specular { specularFaceColor = 1; specularRoughness = 0.8; specularIor = 2.4; }"
        " roughSpecular { roughSpecularFaceColor = 1; roughSpecularRoughness = 0.8; }"
        " clearcoat { clearcoatFaceColor = 1; clearcoatRoughness = 0.8; clearcoatIor = 2.4; }"
        " iridescence { iridescenceFaceGain = 1; iridescenceRoughness = 0.8;"
        " iridescenceFilmIor = 2.4; iridescenceSubstrateIor = 2.4; }"
        " subsurface { subsurfaceGain = 1; subsurfaceIor = 2.4; }"
        " singleScatter { singlescatterGain = 1; singlescatterIor = 2.4; }"
        " glass { refractionGain = 1; glassRoughness = 0.8; glassIor = 2.4; }"
        " diffuse { diffuseRoughness = 0.8; } }\n"
        "surface S = Smooth mask 0.5 over Rough;", NULL), 0);
    const double r = sqrt(0.34), n = 1.865;
    CHECK_NEAR(blk.params.specularRoughness, r, 1e-6);
    CHECK_NEAR(blk.params.roughSpecularRoughness, r, 1e-6);
    CHECK_NEAR(blk.params.clearcoatRoughness, r, 1e-6);
    CHECK_NEAR(blk.params.iridescenceRoughness, r, 1e-6);
    CHECK_NEAR(blk.params.glassRoughness, r, 1e-6);
    /* Oren-Nayar sigma is not a microfacet width: it stays LINEAR. */
    CHECK_NEAR(blk.params.diffuseRoughness, 0.5, 1e-6);
    CHECK_NEAR(blk.params.specularIor.r, n, 1e-6);
    CHECK_NEAR(blk.params.specularIor.b, n, 1e-6);
    CHECK_NEAR(blk.params.clearcoatIor.g, n, 1e-6);
    CHECK_NEAR(blk.params.iridescenceFilmIor, n, 1e-6);
    CHECK_NEAR(blk.params.iridescenceSubstrateIor, n, 1e-6);
    CHECK_NEAR(blk.params.subsurfaceIor, n, 1e-6);
    CHECK_NEAR(blk.params.singlescatterIor, n, 1e-6);
    CHECK_NEAR(blk.params.glassIor, n, 1e-6);
}

/* The edges of the ALPHA domain: a smooth layer at full mask replaces, a
 * zero roughness blends to sqrt(w) r, and two equal roughnesses stay put. */
static void test_alpha_domain_edges(void)
{
    CHECK_EQ_INT(compile("material Z { specular { specularFaceColor = 1; specularRoughness = 0; } }\n"
                         "material R { specular { specularFaceColor = 1; specularRoughness = 0.6; } }\n"
                         "surface S = R mask 0.25 over Z;", NULL), 0);
    /* sqrt(0.75 * 0 + 0.25 * 0.36) = sqrt(0.09) = 0.3 */
    CHECK_NEAR(blk.params.specularRoughness, 0.3, 1e-6);
    CHECK_EQ_INT(compile("material Z { specular { specularFaceColor = 1; specularRoughness = 0; } }\n"
                         "material R { specular { specularFaceColor = 1; specularRoughness = 0.6; } }\n"
                         "surface S = Z over R;", NULL), 0);
    CHECK_NEAR(blk.params.specularRoughness, 0, 0);
    CHECK_EQ_INT(compile("material A { specular { specularFaceColor = 1; specularRoughness = 0.35; } }\n"
                         "material B { specular { specularFaceColor = 0.5; specularRoughness = 0.35; } }\n"
                         "surface S = A mask 0.4 over B;", NULL), 0);
    CHECK_NEAR(blk.params.specularRoughness, 0.35f, 1e-7);
}

static void test_layers_form_equals_over(void)
{
    mtl_block a;
    CHECK_EQ_INT(compile(TWO_SPECULARS "surface S = High mask 0.3 over Low;", NULL), 0);
    a = blk;
    CHECK_EQ_INT(compile(TWO_SPECULARS "surface S { layers { Low; High mask 0.3; } }", NULL), 0);
    CHECK(memcmp(&a.params, &blk.params, sizeof a.params) == 0);
    CHECK_EQ_INT(a.active_lobes, blk.active_lobes);
}

static void test_kill_and_mask_zero(void)
{
    CHECK_EQ_INT(compile(TWO_SPECULARS
                         "material Kill { clearcoat { clearcoatFaceColor = 0; clearcoatEdgeColor = 0; } }\n"
                         "surface S = Kill over Low;", NULL), 0);
    CHECK_EQ_INT(blk.active_lobes, bit(MTL_LOBE_SPECULAR));
    mtl_block a;
    CHECK_EQ_INT(compile(TWO_SPECULARS "surface S = Low;", NULL), 0);
    a = blk;
    CHECK_EQ_INT(compile(TWO_SPECULARS "surface S = High mask 0 over Low;", NULL), 0);
    CHECK(memcmp(&a.params, &blk.params, sizeof a.params) == 0);
}

static void test_presence_and_log(void)
{
    CHECK_EQ_INT(compile("material A { subsurface { subsurfaceGain = 1; subsurfaceDmfp = 1; } }\n"
                         "material B { subsurface { subsurfaceGain = 1; subsurfaceDmfp = 100;"
                         " presence = 0.5; } }\n"
                         "surface S = B over A;", NULL), 0);
    CHECK_NEAR(blk.params.subsurfaceDmfp, 10, 1e-4); /* log-space midpoint of 1 and 100 */
    CHECK_NEAR(blk.params.subsurfaceGain, 1, 1e-7);
    CHECK(blk.active_lobes & bit(MTL_LOBE_SUBSURFACE));
}

static void test_surface_wide_conflict(void)
{
    CHECK(compile("material A { specular { specularFaceColor = 1; specularModelType = beckmann; } }\n"
                  "material B { specular { specularFaceColor = 1; specularModelType = ggx; } }\n"
                  "material C { specular { specularFaceColor = 1; } }\n"
                  "surface S = B over A;", NULL) != 0);
    CHECK(has_message("disagree"));
    CHECK_EQ_INT(compile("material A { specular { specularFaceColor = 1; specularModelType = beckmann; } }\n"
                         "material C { specular { specularFaceColor = 1; } }\n"
                         "surface S = C over A;", NULL), 0);
    CHECK_EQ_INT(blk.params.specularModelType, MTL_NDF_BECKMANN);
}

static void test_values_and_errors(void)
{
    CHECK_EQ_INT(compile("material A { diffuse { diffuseColor = srgb(0.5); } }", NULL), 0);
    CHECK_NEAR(blk.params.diffuseColor.r, 0.214041, 1e-5);
    CHECK_EQ_INT(compile("material A { diffuse { diffuseGain = 1.5; } }", NULL), 0);
    CHECK_NEAR(blk.params.diffuseGain, 1, 0);
    CHECK_EQ_INT(mtl_compiler_diags(cc)->warnings, 1);
    CHECK(compile("material A { specular { specularIor = 0; } }", NULL) != 0);
    CHECK(has_message("must be > 0"));
    CHECK(compile("material A { diffuse { diffuseGain = 1 / 0; } }", NULL) != 0);
    CHECK(has_message("division by zero"));
    CHECK(compile("material A { diffuse { diffuseGain = pow(-1, 0.5); } }", NULL) != 0);
    CHECK(has_message("not a real number"));
    CHECK(compile("material A { diffuse { diffuseRoughnes = 0.5; } }", NULL) != 0);
    CHECK(has_message("did you mean 'diffuseRoughness'"));
    CHECK(compile("material A { diffuse { specularRoughness = 0.5; } }", NULL) != 0);
    CHECK(has_message("belongs to lobe 'specular'"));
}

static void test_params_select_and_surfaces(void)
{
    const char *text =
        "material M { param enum(gold, iron) preset = gold;\n"
        " param float rough = 0.3 [0, 1];\n"
        " specular { specularFresnelMode = physical; specularFaceColor = 1;\n"
        "  specularIor = select(preset, gold: rgb(0.2, 0.4, 1.3), iron: rgb(2.9));\n"
        "  specularRoughness = rough; } }\n"
        "surface First = M;\n"
        "surface Second = M { preset: iron, rough: 2 };\n";
    CHECK_EQ_INT(compile(text, NULL), 0);
    CHECK_STR(blk.surface, "First");
    CHECK_NEAR(blk.params.specularIor.b, 1.3f, 0);
    CHECK_EQ_INT(compile(text, "Second"), 0);
    CHECK_NEAR(blk.params.specularIor.b, 2.9f, 0);
    CHECK_NEAR(blk.params.specularRoughness, 1, 0); /* override clamped to [0, 1] */
    CHECK_EQ_INT(blk.params.specularFresnelMode, MTL_FRESNEL_PHYSICAL);
    CHECK(compile(text, "Third") != 0);
}

static void test_reset_is_repeatable(void)
{
    mtl_block a;
    CHECK_EQ_INT(compile(TWO_SPECULARS "surface S = High mask 0.3 over Low;", NULL), 0);
    a = blk;
    for (int i = 0; i < 50; i++) compile(TWO_SPECULARS "surface S = High mask 0.3 over Low;", NULL);
    CHECK(memcmp(&a, &blk, sizeof a) == 0);
    mtl_error err;
    CHECK_EQ_INT(mtl_block_validate(&blk, &err), 0);
}

/* The worked example of lang/SPEC.md sec. 14, compiled from the SPEC itself,
 * gives the numbers its result table states. */
static void test_spec_worked_example(void)
{
    FILE *f = fopen(MTL_SOURCE_DIR "/lang/SPEC.md", "rb");
    CHECK(f != NULL);
    if (!f) return;
    static char spec[1 << 17];
    size_t n = fread(spec, 1, sizeof spec - 1, f);
    fclose(f);
    spec[n] = 0;
    char *sec = strstr(spec, "## 14. Worked example");
    char *open = sec ? strstr(sec, "```\n") : NULL;
    char *close = open ? strstr(open + 4, "```") : NULL;
    CHECK(open && close);
    if (!open || !close) return;
    *close = 0;
    CHECK_EQ_INT(compile(open + 4, NULL), 0);
    CHECK_NEAR(blk.params.diffuseGain, 1, 1e-6);
    CHECK_NEAR(blk.params.diffuseColor.r, 0.355, 5e-4);
    CHECK_NEAR(blk.params.diffuseColor.g, 0.074, 5e-4);
    CHECK_NEAR(blk.params.diffuseColor.b, 0.052, 5e-4);
    CHECK_NEAR(blk.params.specularFaceColor.r, 0.636, 5e-4);
    CHECK_NEAR(blk.params.specularEdgeColor.r, 0.73, 5e-4);
    CHECK_NEAR(blk.params.specularRoughness, 0.45826, 5e-5);
    CHECK_NEAR(blk.params.clearcoatFaceColor.r, 0.006, 5e-5);
    CHECK_NEAR(blk.params.clearcoatEdgeColor.r, 0.03, 5e-5);
    CHECK_NEAR(blk.params.clearcoatRoughness, 0.38341, 5e-5);
    CHECK_EQ_INT(blk.active_lobes, bit(MTL_LOBE_DIFFUSE) | bit(MTL_LOBE_SPECULAR) |
                                        bit(MTL_LOBE_CLEARCOAT));
}

#define TWO_HAIRS                                                                        \
    "material Dark { hair { hairColorSource = absorption; hairAbsorption = rgb(2, 3, 4);" \
    " hairLongitudinalRoughness = 0.2; hairIor = 1.5; hairGainTT = 0.8; } }\n"           \
    "material Pale { hair { hairColorSource = absorption; hairAbsorption = rgb(0.2);"     \
    " hairLongitudinalRoughness = 0.6; hairIor = 1.6; hairGainR = 0.5; } }\n"

/* Hair layers: the block's kind, schema defaults inside a hair block, and
 * "over" per hair parameter in its domain (WEIGHT gains premultiplied,
 * LINEAR the rest, w = a / A'); presence scales the coverage; mixing hair
 * with surface layers is refused. */
static void test_hair_layers(void)
{
    CHECK_EQ_INT(compile("material B { hair { hairColor = rgb(0.8, 0.6, 0.3); } }", NULL), 0);
    CHECK_EQ_INT(blk.kind, MTL_BLOCK_HAIR);
    CHECK_EQ_INT(blk.active_lobes, bit(MTL_LOBE_HAIR));
    CHECK_NEAR(blk.params.hairColor.g, 0.6, 1e-7);
    CHECK_NEAR(blk.params.hairIor, 1.55, 1e-7);       /* schema default */
    CHECK_NEAR(blk.params.hairGainTRT, 1, 0);
    CHECK_EQ_INT(blk.params.hairResidualModel, MTL_HAIRRESIDUAL_ZINKE);
    CHECK_NEAR(blk.params.diffuseGain, 0, 0);         /* no surface lobe spoke */
    CHECK_EQ_INT(blk.params.hairColorSource, MTL_HAIRCOLOR_FIBRE);

    const double m = 0.3;
    CHECK_EQ_INT(compile(TWO_HAIRS "surface S = Pale mask 0.3 over Dark;", NULL), 0);
    CHECK_EQ_INT(blk.kind, MTL_BLOCK_HAIR);
    CHECK_NEAR(blk.params.hairGainR, m * 0.5 + (1 - m) * 1, 1e-6);   /* WEIGHT */
    CHECK_NEAR(blk.params.hairGainTT, m * 1 + (1 - m) * 0.8, 1e-6);
    CHECK_NEAR(blk.params.hairAbsorption.b, (1 - m) * 4 + m * 0.2, 1e-5); /* LINEAR */
    CHECK_NEAR(blk.params.hairLongitudinalRoughness, (1 - m) * 0.2 + m * 0.6, 1e-6);
    CHECK_NEAR(blk.params.hairIor, (1 - m) * 1.5 + m * 1.6, 1e-6);
    CHECK_EQ_INT(blk.params.hairColorSource, MTL_HAIRCOLOR_ABSORPTION);

    /* Over nothing: gains are premultiplied by the coverage, the rest is the
     * layer's own (w = 1), and presence multiplies the mask. */
    CHECK_EQ_INT(compile(TWO_HAIRS "surface S = Dark mask 0.5;", NULL), 0);
    CHECK_NEAR(blk.params.hairGainTT, 0.5 * 0.8, 1e-6);
    CHECK_NEAR(blk.params.hairLongitudinalRoughness, 0.2, 1e-6);
    CHECK_EQ_INT(compile("material P { hair { presence = 0.5; hairGainR = 1; } }\n"
                         "surface S = P mask 0.5;", NULL), 0);
    CHECK_NEAR(blk.params.hairGainR, 0.25, 1e-6);
    /* All gains 0 turn the fibre off, and the kind stays hair. */
    CHECK_EQ_INT(compile("material Off { hair { hairGainR = 0; hairGainTT = 0; hairGainTRT = 0;"
                         " hairResidualGain = 0; } }", NULL), 0);
    CHECK_EQ_INT(blk.kind, MTL_BLOCK_HAIR);
    CHECK_EQ_INT(blk.active_lobes, 0);
    /* A global-only layer goes with hair. */
    CHECK_EQ_INT(compile(TWO_HAIRS "material Cut { global { presence = 0.5; } }\n"
                         "surface S = Cut over Dark;", NULL), 0);
    CHECK_EQ_INT(blk.kind, MTL_BLOCK_HAIR);
    CHECK_NEAR(blk.params.presence, 0.5, 1e-6);
    /* Surface blocks keep kind surface and no hair bit. */
    CHECK_EQ_INT(compile(TWO_SPECULARS "surface S = High over Low;", NULL), 0);
    CHECK_EQ_INT(blk.kind, MTL_BLOCK_SURFACE);
    CHECK_EQ_INT(blk.active_lobes & bit(MTL_LOBE_HAIR), 0);
    /* Mixed stacks, either order, and disagreeing hair enums. */
    CHECK(compile(TWO_HAIRS TWO_SPECULARS "surface S = Dark over Low;", NULL) != 0);
    CHECK(has_message("layer 'Dark' is hair, but this stack has surface layers"));
    CHECK(compile(TWO_HAIRS TWO_SPECULARS "surface S = Low over Dark;", NULL) != 0);
    CHECK(has_message("layer 'Low' is a surface, but this stack has hair layers"));
    CHECK(compile(TWO_HAIRS "material V { hair { hairColorSource = volume; } }\n"
                  "surface S = V over Dark;", NULL) != 0);
    CHECK(has_message("layers disagree on surface-wide 'hairColorSource'"));
}

int main(void)
{
    cc = mtl_compiler_create(NULL);
    CHECK(cc != NULL);
    if (!cc) return test_summary("lowering");
    test_single_layer();
    test_over_formulas();
    test_alpha_and_ior_domains();
    test_alpha_domain_edges();
    test_layers_form_equals_over();
    test_kill_and_mask_zero();
    test_presence_and_log();
    test_surface_wide_conflict();
    test_values_and_errors();
    test_params_select_and_surfaces();
    test_reset_is_repeatable();
    test_spec_worked_example();
    test_hair_layers();
    mtl_compiler_destroy(&cc);
    CHECK(cc == NULL);
    return test_summary("lowering");
}
