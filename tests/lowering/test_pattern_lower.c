/*
 * tests/lowering/test_pattern_lower.c - pattern programs from the compiler:
 * a surface whose masks, presences and values vary with uv, run by the VM at
 * a point, gives the block that the same surface compiles to with those
 * values written as constants (every blend domain); constant surfaces have an
 * empty program; common subexpressions are shared, dead and inactive-lobe
 * slots are not computed, varying values are clamped to their ranges.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/bsdf.h"
#include "mtl/compiler.h"
#include "mtl/pattern.h"

static mtl_compiler *cc;

static int compile(const char *text, mtl_block *out)
{
    int rc = mtl_compiler_compile_text(cc, "test.mtl", text, strlen(text), NULL, out);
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

/* Three layers that speak for diffuse (WEIGHT gain, LINEAR colour), specular
 * (ALPHA roughness, LINEAR IOR), subsurface (LOG mean free path), with masks
 * and a presence given by the %s slots: MASK_TOP, MASK_MID, PRESENCE, and a
 * varying roughness value ROUGH. */
static const char *const stack_text =
    "material Bottom {\n"
    "  diffuse { diffuseColor = rgb(0.6, 0.3, 0.1); }\n"
    "  specular { specularFaceColor = rgb(0.04); specularEdgeColor = rgb(1);\n"
    "             specularRoughness = 0.2; specularIor = rgb(1.5); }\n"
    "  subsurface { subsurfaceGain = 0.5; subsurfaceDmfp = 2; }\n"
    "}\n"
    "material Middle {\n"
    "  param float rough = 0.5 [0, 1];\n"
    "  specular { specularFaceColor = rgb(0.9); specularEdgeColor = rgb(1);\n"
    "             specularRoughness = rough; specularIor = rgb(2.2);\n"
    "             presence = %s; }\n"
    "  subsurface { subsurfaceGain = 0.8; subsurfaceDmfp = 40; }\n"
    "}\n"
    "material Top {\n"
    "  diffuse { diffuseGain = 0.7; diffuseColor = rgb(0.2, 0.25, 0.3); }\n"
    "  specular { specularFaceColor = rgb(0.02); specularEdgeColor = rgb(0.1);\n"
    "             specularRoughness = 0.8; }\n"
    "}\n"
    "surface S = Top mask %s over Middle { rough: %s } mask %s over Bottom;\n";

/* The stack with the given expressions. */
static void stack(char *buf, size_t cap, const char *presence, const char *top,
                  const char *rough, const char *mid)
{
    snprintf(buf, cap, stack_text, presence, top, rough, mid);
}

static void check_equal_params(const mtl_params *got, const mtl_params *want, double tol,
                               float u, float v)
{
    for (int id = 0; id < MTL_PARAM_COUNT; id++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
        float a[3], b[3];
        mtl_params_get(got, (mtl_param_id)id, a);
        mtl_params_get(want, (mtl_param_id)id, b);
        for (uint32_t c = 0; c < info->slots; c++) {
            double scale = fabs(b[c]) > 1 ? fabs(b[c]) : 1;
            CHECK_MSG(fabs(a[c] - b[c]) <= tol * scale, "%s[%u] at uv (%g, %g): %.9g vs %.9g",
                      info->name, c, u, v, a[c], b[c]);
        }
    }
}

/* The varying stack at (u, v) through the VM against the constant stack with
 * the same numbers: float rounding only (the VM computes in float, the
 * constant lowering in double). */
static void test_matches_constant_stack(void)
{
    static char varying[4096], constant[4096];
    stack(varying, sizeof varying, "smoothstep(0.1, 0.9, uv.y)", "uv.x",
          "mix(0.3, 0.9, uv.y)", "clamp(1.5 * uv.x - 0.2, 0, 1)");
    mtl_block vb, cb;
    CHECK_EQ_INT(compile(varying, &vb), 0);
    CHECK(vb.program.op_count > 0);
    mtl_error err = {""};
    CHECK_MSG(mtl_block_validate(&vb, &err) == 0, "%s", err.message);
    const float grid[4] = {0, 0.25f, 0.6f, 1};
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float u = grid[i], v = grid[j];
            double t = (v - 0.1) / 0.8;
            t = t < 0 ? 0 : t > 1 ? 1 : t;
            double mid = 1.5 * u - 0.2;
            mid = mid < 0 ? 0 : mid > 1 ? 1 : mid;
            char p[64], top[64], rough[64], m[64];
            snprintf(p, sizeof p, "%.9g", t * t * (3 - 2 * t));
            snprintf(top, sizeof top, "%.9g", (double)u);
            snprintf(rough, sizeof rough, "%.9g", 0.3 + 0.6 * v);
            snprintf(m, sizeof m, "%.9g", mid);
            stack(constant, sizeof constant, p, top, rough, m);
            if (compile(constant, &cb) != 0) {
                CHECK(0);
                continue;
            }
            CHECK_EQ_INT(cb.program.op_count, 0);
            mtl_shading_point sp;
            memset(&sp, 0, sizeof sp);
            sp.u = u, sp.v = v;
            mtl_params got;
            CHECK_EQ_INT(mtl_pattern_run(&vb, &sp, NULL, &got), 0);
            check_equal_params(&got, &cb.params, 2e-6, u, v);
            /* where the constant stack has a lobe the varying one has it too */
            CHECK((cb.active_lobes & ~vb.active_lobes) == 0);
        }
}

/* Every example and standard material is constant: an empty program. */
static void test_constant_files_have_no_program(void)
{
    const char *files[] = {MTL_SOURCE_DIR "/examples/mcqueen_constant.mtl",
                           MTL_SOURCE_DIR "/examples/skin_dirt.mtl",
                           MTL_SOURCE_DIR "/stdlib_materials/CarPaint.mtl",
                           MTL_SOURCE_DIR "/stdlib_materials/Glass.mtl"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        mtl_block b;
        mtl_compiler_reset(cc);
        CHECK_MSG(mtl_compiler_compile(cc, files[i], NULL, &b) == 0, "%s", files[i]);
        CHECK_EQ_INT(b.program.op_count, 0);
        CHECK_EQ_INT(b.program.register_count, 0);
        CHECK_EQ_INT(b.program.constant_count, 0);
    }
    mtl_block b;
    CHECK_EQ_INT(compile("material M { diffuse { diffuseColor = mix(rgb(0.1), rgb(0.9), 0.5);"
                         " diffuseGain = clamp(smoothstep(0, 1, 0.5), 0, 1); } }", &b), 0);
    CHECK_EQ_INT(b.program.op_count, 0);
    CHECK_NEAR(b.params.diffuseColor.g, 0.5, 1e-7);
    CHECK_NEAR(b.params.diffuseGain, 0.5, 1e-7);
}

static int count_ops(const mtl_block *b, mtl_opcode code)
{
    int n = 0;
    for (uint32_t i = 0; i < b->program.op_count; i++) n += b->program.ops[i].code == code;
    return n;
}

static void test_cse_and_folding(void)
{
    mtl_block b;
    /* uv.x * 2 three times (and 1 * x, x + 0) is one multiply, stored thrice. */
    CHECK_EQ_INT(compile("material M { diffuse { diffuseColor = rgb(uv.x * 2, 1 * (uv.x * 2)"
                         " + 0, (uv.x * 2) / 1) / 4; } }", &b), 0);
    CHECK_EQ_INT(count_ops(&b, MTL_OP_MUL), 1);
    CHECK_EQ_INT(count_ops(&b, MTL_OP_DIV), 1);
    CHECK_EQ_INT(count_ops(&b, MTL_OP_STORE), 3);
    CHECK_EQ_INT(count_ops(&b, MTL_OP_ADD), 0);
    /* uv.x * 0 is provably 0: the lobe's gain is zero everywhere, no program. */
    CHECK_EQ_INT(compile("material M { diffuse { diffuseGain = uv.x * 0; } }", &b), 0);
    CHECK_EQ_INT(b.program.op_count, 0);
    CHECK_EQ_INT(b.active_lobes, 0);
    /* a clamp its operand's bounds satisfy is dropped: smoothstep is in [0, 1] */
    CHECK_EQ_INT(compile("material M { diffuse { diffuseGain = smoothstep(0, 1, uv.y); } }", &b),
                 0);
    CHECK_EQ_INT(count_ops(&b, MTL_OP_CLAMP), 0);
    CHECK_EQ_INT(b.program.op_count, 2);
}

/* A lobe that is off everywhere costs nothing, even where its other
 * parameters vary; a lobe whose gain varies is active. */
static void test_inactive_lobes_not_computed(void)
{
    mtl_block b;
    CHECK_EQ_INT(compile("material M { diffuse { diffuseColor = rgb(0.5); }\n"
                         " specular { specularRoughness = uv.x; specularIor = rgb(uv.y + 1); }"
                         " }", &b), 0);
    CHECK_EQ_INT(b.program.op_count, 0); /* specular face and edge colours are 0 */
    CHECK_EQ_INT(b.active_lobes, 1u << MTL_LOBE_DIFFUSE);
    CHECK_EQ_INT(compile("material M { diffuse { diffuseColor = rgb(0.5); }\n"
                         " fuzz { fuzzGain = uv.x; fuzzConeAngle = 10 + 20 * uv.y; } }", &b), 0);
    CHECK(b.active_lobes & (1u << MTL_LOBE_FUZZ));
    CHECK(mtl_program_writes(&b.program, MTL_P_fuzzGain));
    CHECK(mtl_program_writes(&b.program, MTL_P_fuzzConeAngle));
    CHECK(!mtl_program_writes(&b.program, MTL_P_diffuseColor));
    mtl_error err = {""};
    CHECK_MSG(mtl_block_validate(&b, &err) == 0, "%s", err.message);
}

/* Values are clamped to their documented range by the program (a warning for
 * a constant, silence for a varying value: it cannot be known). */
static void test_ranges(void)
{
    mtl_block b;
    CHECK_EQ_INT(compile("material M { specular { specularFaceColor = rgb(1);"
                         " specularRoughness = uv.x * 10 - 2; } }", &b), 0);
    CHECK_EQ_INT(mtl_compiler_diags(cc)->warnings, 0);
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    mtl_params p;
    sp.u = 0.5f;
    mtl_pattern_run(&b, &sp, NULL, &p);
    CHECK_NEAR(p.specularRoughness, 1, 0);
    sp.u = 0.1f;
    mtl_pattern_run(&b, &sp, NULL, &p);
    CHECK_NEAR(p.specularRoughness, 0, 0);
    sp.u = 0.25f;
    mtl_pattern_run(&b, &sp, NULL, &p);
    CHECK_NEAR(p.specularRoughness, 0.5, 1e-6);
    /* a material parameter's range clamps a varying override */
    CHECK_EQ_INT(compile("material M { param float g = 0.5 [0, 0.4];"
                         " diffuse { diffuseGain = g; } }\n"
                         "surface S = M { g: uv.x };", &b), 0);
    sp.u = 0.9f;
    mtl_pattern_run(&b, &sp, NULL, &p);
    CHECK_NEAR(p.diffuseGain, 0.4, 1e-7);
    /* channels: .r .g .b, [i], luminance */
    CHECK_EQ_INT(compile("material M { param color c = rgb(0.2, 0.4, 0.6);"
                         " diffuse { diffuseGain = luminance(c * uv.x);"
                         " diffuseColor = rgb(c.b, c[0], uv[1]); } }", &b), 0);
    sp.u = 0.5f, sp.v = 0.3f;
    mtl_pattern_run(&b, &sp, NULL, &p);
    CHECK_NEAR(p.diffuseGain, 0.5 * (0.2126 * 0.2 + 0.7152 * 0.4 + 0.0722 * 0.6), 1e-7);
    CHECK_NEAR(p.diffuseColor.r, 0.6, 1e-7);
    CHECK_NEAR(p.diffuseColor.g, 0.2, 1e-7);
    CHECK_NEAR(p.diffuseColor.b, 0.3, 1e-7);
}

static void test_errors(void)
{
    mtl_block b;
    CHECK(compile("material M { diffuse { diffuseGain = uv; } }", &b) != 0);
    CHECK(has_message("'diffuseGain' is a float, found a 2-vector (uv)"));
    CHECK(compile("material M { specular { specularModelType = select(m, a: ggx, default: "
                  "beckmann); } param enum(a, b) m = a; }\n"
                  "surface S = M mask uv.x;", &b) == 0);
    CHECK(compile("material M { param enum(a, b) m = a; diffuse { diffuseGain = uv.x; } }\n"
                  "surface S = M { m: uv.x };", &b) != 0);
    CHECK(compile("material M { param float g [uv.x, 1]; diffuse { diffuseGain = g; } }", &b) != 0);
    CHECK(has_message("a range bound must be a constant"));
    CHECK(compile("material M { diffuse { diffuseColor = srgb(uv.x); } }", &b) != 0);
    CHECK(has_message("srgb() takes constant values"));
    CHECK(compile("material M { diffuse { diffuseColor = rgb(1) + uv; } }", &b) != 0);
    CHECK(has_message("cannot combine a color with a 2-vector (uv)"));
    CHECK(compile("material M { diffuse { diffuseGain = uv.z; } }", &b) != 0);
    CHECK(has_message("a 2-vector (uv) has no channel 'z' (its channels are .x .y)"));
    CHECK(compile("material M { diffuse { diffuseGain = uv[2]; } }", &b) != 0);
    CHECK(has_message("a channel index of a 2-vector (uv) is a constant 0 to 1"));
    CHECK(compile("material M { diffuse { diffuseGain = uv.x / 0; } }", &b) != 0);
    CHECK(has_message("division by zero"));
    CHECK(compile("material M { diffuse { diffuseGain = smoothstep(uv.x, 1); } }", &b) != 0);
    CHECK(has_message("smoothstep() takes 3 arguments, got 2"));
    CHECK(compile("material M { diffuse { diffuseGain = luminance(uv); } }", &b) != 0);
    CHECK(has_message("luminance() takes a color, found a 2-vector (uv)"));
}

/* A sum of `terms` distinct products of uv.x, as text. */
static void long_sum(char *buf, size_t cap, int terms, int salt)
{
    size_t n = (size_t)snprintf(buf, cap, "0");
    for (int i = 0; i < terms && n < cap; i++)
        n += (size_t)snprintf(buf + n, cap - n, " + uv.x * %d.%d", salt, i + 1);
}

/* Programs past the VM's bounds are compile errors, not truncated programs. */
static void test_limits(void)
{
    static char expr[64 * 1024], text[11 * 64 * 1024];
    mtl_block b;
    long_sum(expr, sizeof expr, 600, 1); /* 600 distinct constants */
    snprintf(text, sizeof text, "material M { diffuse { diffuseGain = %s; } }", expr);
    CHECK(compile(text, &b) != 0);
    CHECK(has_message("the surface's pattern program needs 193 constants; the limit is 192"));
    /* two chains of 600 multiplies of uv: few constants, 1200 operations */
    size_t n = (size_t)snprintf(text, sizeof text, "material M { diffuse { diffuseGain = uv.x");
    for (int i = 0; i < 600; i++) n += (size_t)snprintf(text + n, sizeof text - n, " * uv.y");
    n += (size_t)snprintf(text + n, sizeof text - n, "; diffuseRoughness = uv.y");
    for (int i = 0; i < 600; i++) n += (size_t)snprintf(text + n, sizeof text - n, " * uv.x");
    snprintf(text + n, sizeof text - n, "; } }");
    CHECK(compile(text, &b) != 0);
    CHECK(has_message("operations; the limit is 1024"));
    n = (size_t)snprintf(text, sizeof text, "material M {");
    static const char *const lobes[] = {"diffuse { diffuseGain", "backDiffuse { diffuseBackGain",
                                        "iridescence { iridescenceFaceGain",
                                        "fuzz { fuzzGain", "subsurface { subsurfaceGain",
                                        "singleScatter { singlescatterGain",
                                        "glass { reflectionGain", "global { presence"};
    for (int k = 0; k < 8; k++) { /* about 8 x 2000 nodes */
        long_sum(expr, sizeof expr, 1000, k + 2);
        n += (size_t)snprintf(text + n, sizeof text - n, " %s = %s; }", lobes[k], expr);
    }
    snprintf(text + n, sizeof text - n, " }");
    CHECK(compile(text, &b) != 0);
    CHECK(has_message("pattern nodes; simplify them"));
}

/* mtl_bsdf_setup on the compiled block: a mask = uv.x stack is the bottom
 * layer at u = 0 and the top layer at u = 1. */
static void test_setup_follows_mask(void)
{
    mtl_block vb, bottom, top;
    const char *lib = "material Red { diffuse { diffuseColor = rgb(0.8, 0.1, 0.1); } }\n"
                      "material Blue { diffuse { diffuseColor = rgb(0.1, 0.1, 0.8); } }\n";
    char text[512];
    snprintf(text, sizeof text, "%ssurface S = Blue mask uv.x over Red;", lib);
    CHECK_EQ_INT(compile(text, &vb), 0);
    snprintf(text, sizeof text, "%ssurface S = Red;", lib);
    CHECK_EQ_INT(compile(text, &bottom), 0);
    snprintf(text, sizeof text, "%ssurface S = Blue;", lib);
    CHECK_EQ_INT(compile(text, &top), 0);
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1;
    mtl_vec3 wo = {0, 0.6f, 0.8f}, wi = {0, -0.6f, 0.8f};
    mtl_bsdf a, b;
    mtl_bsdf_eval_result ea, eb;
    for (int end = 0; end < 2; end++) {
        sp.u = (float)end;
        mtl_bsdf_setup(&a, &vb, &sp, NULL);
        mtl_bsdf_setup(&b, end ? &top : &bottom, &sp, NULL);
        mtl_bsdf_eval(&a, wo, wi, &ea);
        mtl_bsdf_eval(&b, wo, wi, &eb);
        CHECK_NEAR(ea.value.r, eb.value.r, 1e-7);
        CHECK_NEAR(ea.value.b, eb.value.b, 1e-7);
    }
}

int main(void)
{
    cc = mtl_compiler_create(NULL);
    if (!cc) return 1;
    test_matches_constant_stack();
    test_constant_files_have_no_program();
    test_cse_and_folding();
    test_inactive_lobes_not_computed();
    test_ranges();
    test_errors();
    test_setup_follows_mask();
    test_limits();
    mtl_compiler_destroy(&cc);
    return test_summary("test_pattern_lower");
}
