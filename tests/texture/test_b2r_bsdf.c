/*
 * tests/texture/test_b2r_bsdf.c - Bump-To-Roughness wired through the whole
 * path: `specularBumpToRoughness = b2r(...)` compiled from .mtl text, the
 * pattern program's 5-channel lookup through mtl_texture_bind, and
 * mtl_bsdf_setup / eval / sample, against the pure pieces test_b2r measures
 * (a lookup of the same map with mtl_texture_lookup, b2r_combine, and
 * specular_setup + specular_eval in the frame of the mean normal).
 *
 * Checks:
 *   - at 40 shading points (uv, footprint, a tilted shading frame) and 64
 *     direction pairs each, mtl_bsdf_eval's value and pdf equal the pure
 *     evaluation to 1e-4 relative (different rounding of the frame change
 *     only), for GGX and Beckmann;
 *   - a direction above the mean normal's plane but below the shading
 *     surface gets 0, and mtl_bsdf_sample never returns one;
 *   - a sample's value and pdf are eval's for its direction;
 *   - a layer without a map at mask 0.5 over the flakes halves every moment
 *     (LINEAR blend, the area mix of the slope distributions);
 *   - NaN or infinite moments give a finite lobe equal to the flat one;
 *   - a mirror (roughness 0) with a mean slope only samples the mirror
 *     direction about the mean normal;
 *   - mtl_bsdf_setup_from of a constant bumped block is bit-identical to
 *     mtl_bsdf_setup;
 *   - a map without 5 channels is a compile error at the file's span.
 *
 * Usage: test_b2r_bsdf WORK_DIR MOMENTS.tx (tests/texture/b2r_bsdf.sh makes
 * the map with mtl texgen flakes and mtl b2r).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "b2r.h"
#include "harness.h"
#include "compile_util.h"
#include "mtl/bsdf.h"
#include "mtl/compiler.h"
#include "mtl/pattern.h"
#include "mtl/texture.h"

#define POINTS 40
#define PAIRS 64
#define SCALE 2.0f
#define OFFSET 0.25f
#define ROUGHNESS 0.3f
#define REL_TOL 1e-4

static char work[1024];
static const char *map_path;

/* A small deterministic generator (xorshift32) in [0, 1). */
static float rnd(uint32_t *s)
{
    *s ^= *s << 13, *s ^= *s >> 17, *s ^= *s << 5;
    return (float)(*s >> 8) / 16777216.0f;
}

static vec3 rnd_dir_above(uint32_t *s, vec3 n, vec3 t, vec3 b)
{
    float z = 0.02f + 0.98f * rnd(s), phi = 6.2831853f * rnd(s), r = sqrtf(1 - z * z);
    return v3_add(v3_add(v3_scale(t, r * cosf(phi)), v3_scale(b, r * sinf(phi))), v3_scale(n, z));
}

static mtl_vec3 mv(vec3 a) { return (mtl_vec3){a.x, a.y, a.z}; }

static int compile(const char *surface, mtl_block *out)
{
    char path[1200], text[2048];
    snprintf(text, sizeof text,
             "material Flakes { specular { specularFaceColor = rgb(0.9); specularEdgeColor ="
             " rgb(1); specularRoughness = %g; specularBumpToRoughness = b2r(\"%s\","
             " scale: %g, offset: %g); } }\n"
             "material FlakesB { specular { specularFaceColor = rgb(0.9); specularEdgeColor ="
             " rgb(1); specularRoughness = %g; specularModelType = beckmann;"
             " specularBumpToRoughness = b2r(\"%s\", scale: %g, offset: %g); } }\n"
             "material Flat { specular { specularFaceColor = rgb(0.9); specularEdgeColor ="
             " rgb(1); specularRoughness = %g; } }\n"
             "surface Ggx = Flakes;\nsurface Beckmann = FlakesB;\n"
             "surface Half = Flat mask 0.5 over Flakes;\n",
             ROUGHNESS, map_path, SCALE, OFFSET, ROUGHNESS, map_path, SCALE, OFFSET, ROUGHNESS);
    snprintf(path, sizeof path, "%s/b2r_bsdf.mtl", work);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs(text, f);
    fclose(f);
    return compile_surface_file(path, surface, out);
}

/* The pure lobe: b2r_combine of the moments and specular_setup in the frame
 * (tangent, normal x tangent, normal) of the mean normal (test_b2r's). */
typedef struct pure_lobe {
    specular_state s;
    vec3 t, b, n; /* in world space */
    int lit;
} pure_lobe;

static void pure_make(pure_lobe *l, const float m[5], int ndf, vec3 N, vec3 T, vec3 B)
{
    b2r_lobe bl;
    float alpha = ROUGHNESS * ROUGHNESS;
    b2r_combine(m, ndf, alpha, alpha, &bl);
    mtl_params p;
    mtl_params_default(&p);
    p.specularFaceColor = (mtl_rgb){0.9f, 0.9f, 0.9f};
    p.specularEdgeColor = (mtl_rgb){1, 1, 1};
    p.specularRoughness = bl.roughness;
    p.specularAnisotropy = bl.anisotropy;
    p.specularModelType = ndf;
    l->lit = specular_setup(&l->s, &p, SPECULAR_PRIMARY) != 0;
    vec3 bb = v3_cross(bl.normal, bl.tangent);
    /* the lobe frame, from the shading frame's local coordinates to world */
    l->t = v3_add(v3_add(v3_scale(T, bl.tangent.x), v3_scale(B, bl.tangent.y)),
                  v3_scale(N, bl.tangent.z));
    l->b = v3_add(v3_add(v3_scale(T, bb.x), v3_scale(B, bb.y)), v3_scale(N, bb.z));
    l->n = v3_add(v3_add(v3_scale(T, bl.normal.x), v3_scale(B, bl.normal.y)),
                  v3_scale(N, bl.normal.z));
}

static void pure_eval(const pure_lobe *l, vec3 wo, vec3 wi, lobe_eval *e)
{
    memset(e, 0, sizeof *e);
    vec3 o = v3(v3_dot(wo, l->t), v3_dot(wo, l->b), v3_dot(wo, l->n));
    vec3 i = v3(v3_dot(wi, l->t), v3_dot(wi, l->b), v3_dot(wi, l->n));
    if (l->lit) specular_eval(&l->s, o, i, MTL_TRANSPORT_RADIANCE, e);
}

static int close_rel(double a, double b)
{
    return fabs(a - b) <= REL_TOL * fmax(fabs(a), fabs(b)) + 1e-7;
}

typedef struct tally {
    long pairs, nonzero, below, sampled, worst_line;
    double worst;
} tally;

/* One shading point of block b: BSDF against the pure lobe. */
static void check_point(const mtl_block *b, const mtl_texture_sampler *smp,
                        mtl_texture_system *ts, int handle, int ndf, uint32_t *seed, tally *t)
{
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    vec3 N = v3_normalize(v3(rnd(seed) - 0.5f, rnd(seed) - 0.5f, 1));
    vec3 T0 = v3(1, 0.3f * (rnd(seed) - 0.5f), 0);
    vec3 T = v3_normalize(v3_sub(T0, v3_scale(N, v3_dot(N, T0))));
    vec3 B = v3_cross(N, T);
    sp.normal = mv(N), sp.tangent = mv(T);
    sp.u = rnd(seed), sp.v = rnd(seed);
    float fp = rnd(seed) < 0.3f ? 0 : 1.0f / (float)(1u << (unsigned)(rnd(seed) * 8));
    sp.dudx = fp, sp.dvdy = fp;
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.textures = smp;
    mtl_bsdf bsdf;
    CHECK_EQ_INT(mtl_bsdf_setup(&bsdf, b, &sp, &opt), 1);
    float m[5];
    float s = sp.u * SCALE + OFFSET, tt = sp.v * SCALE + OFFSET;
    CHECK(mtl_texture_lookup(ts, handle, s, tt, fp * SCALE, 0, 0, fp * SCALE, 0, 5, m) == 0);
    pure_lobe l;
    pure_make(&l, m, ndf, N, T, B);
    for (int k = 0; k < PAIRS; k++) {
        vec3 wo = rnd_dir_above(seed, N, T, B), wi = rnd_dir_above(seed, N, T, B);
        if (k % 8 == 7) wi = v3_scale(wi, -1); /* below the shading surface */
        mtl_bsdf_eval_result e;
        mtl_bsdf_eval(&bsdf, mv(wo), mv(wi), &e);
        lobe_eval r;
        pure_eval(&l, wo, wi, &r);
        t->pairs++;
        if (v3_dot(wi, N) < 0) {
            t->below += r.f.r > 0;
            CHECK_MSG(e.value.r == 0 && e.pdf == 0, "below the shading surface: %g", e.value.r);
            continue;
        }
        t->nonzero += r.f.r > 0;
        double d = fabs(e.value.r - r.f.r) / fmax(fabs(r.f.r), 1e-7);
        if (d > t->worst) t->worst = d;
        CHECK_MSG(close_rel(e.value.r, r.f.r) && close_rel(e.value.g, r.f.g) &&
                      close_rel(e.pdf, r.pdf) && close_rel(e.pdf_reverse, r.pdf_rev),
                  "eval %g pdf %g against the pure lobe's %g / %g", e.value.r, e.pdf, r.f.r,
                  r.pdf);
        float u[3] = {rnd(seed), rnd(seed), rnd(seed)};
        mtl_bsdf_sample_result sr;
        if (!mtl_bsdf_sample(&bsdf, mv(wo), u, &sr)) continue;
        t->sampled++;
        vec3 w = v3(sr.wi.x, sr.wi.y, sr.wi.z);
        CHECK_MSG(v3_dot(w, N) > 0, "a sample below the shading surface (%g)", v3_dot(w, N));
        mtl_bsdf_eval(&bsdf, mv(wo), sr.wi, &e);
        CHECK_MSG(close_rel(sr.value.r, e.value.r) && close_rel(sr.pdf, e.pdf),
                  "sample %g / %g against eval %g / %g", sr.value.r, sr.pdf, e.value.r, e.pdf);
    }
}

static void test_wiring(mtl_texture_system *ts, const char *surface, int ndf)
{
    mtl_block b;
    if (compile(surface, &b) != 0) return;
    CHECK_EQ_INT(b.program.texture_count, 1);
    CHECK_EQ_INT(b.program.textures[0].channels, 5);
    mtl_texture_binding bind;
    mtl_error err = {{0}};
    CHECK_MSG(mtl_texture_bind(ts, &b, &bind, &err) == 0, "bind: %s", err.message);
    int channels = 0;
    int h = mtl_texture_open(ts, map_path, "raw", &channels, &err);
    CHECK_MSG(h >= 0 && channels == 5, "open %s: %s", map_path, err.message);
    if (h < 0) return;
    uint32_t seed = 12345u + (uint32_t)ndf;
    tally t = {0};
    for (int p = 0; p < POINTS; p++) check_point(&b, &bind.sampler, ts, h, ndf, &seed, &t);
    printf("%s: %ld pairs, %ld non-zero above the surface (worst relative difference %.2g), "
           "%ld above the mean normal's plane but below the shading surface (all 0), "
           "%ld samples\n", surface, t.pairs, t.nonzero, t.worst, t.below, t.sampled);
    CHECK(t.nonzero > POINTS * PAIRS / 4); /* the comparison is not vacuous */
    CHECK(t.below > 0);
}

/* Half = Flat mask 0.5 over Flakes: every moment is half the map's. */
static void test_half(mtl_texture_system *ts)
{
    mtl_block b;
    if (compile("Half", &b) != 0) return;
    mtl_texture_binding bind;
    mtl_error err = {{0}};
    CHECK_MSG(mtl_texture_bind(ts, &b, &bind, &err) == 0, "bind: %s", err.message);
    int channels = 0, h = mtl_texture_open(ts, map_path, "raw", &channels, &err);
    if (h < 0) return;
    static const int ids[5] = {MTL_P_specularBumpSlopeX, MTL_P_specularBumpSlopeY,
                               MTL_P_specularBumpSlopeXX, MTL_P_specularBumpSlopeYY,
                               MTL_P_specularBumpSlopeXY};
    for (int k = 0; k < 16; k++) {
        mtl_shading_point sp;
        memset(&sp, 0, sizeof sp);
        sp.u = 0.0625f * (float)k + 0.01f, sp.v = 0.3f + 0.03f * (float)k;
        mtl_params p;
        CHECK_EQ_INT(mtl_pattern_run(&b, &sp, &bind.sampler, &p), 0);
        float m[5];
        mtl_texture_lookup(ts, h, sp.u * SCALE + OFFSET, sp.v * SCALE + OFFSET, 0, 0, 0, 0, 0, 5,
                           m);
        for (int c = 0; c < 5; c++) {
            float got[3];
            mtl_params_get(&p, (mtl_param_id)ids[c], got);
            CHECK_NEAR(got[0], 0.5f * m[c], 1e-6);
        }
        CHECK_NEAR(p.specularRoughness, ROUGHNESS, 1e-6);
    }
}

static void flat_block(mtl_block *b, float roughness)
{
    mtl_block_init(b);
    b->params.diffuseGain = 0;
    b->params.specularFaceColor = (mtl_rgb){0.9f, 0.9f, 0.9f};
    b->params.specularEdgeColor = (mtl_rgb){1, 1, 1};
    b->params.specularRoughness = roughness;
    b->active_lobes = mtl_block_compute_active(&b->params);
}

/* NaN or infinite moments (which no block reader lets through, but a caller
 * may write): the lobe is finite, and equal to the flat one. */
static void test_nan_moments(void)
{
    mtl_block flat, bad;
    flat_block(&flat, ROUGHNESS);
    bad = flat;
    bad.params.specularBumpSlopeX = NAN, bad.params.specularBumpSlopeY = INFINITY;
    bad.params.specularBumpSlopeXX = NAN, bad.params.specularBumpSlopeYY = -INFINITY;
    bad.params.specularBumpSlopeXY = NAN;
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1, sp.tangent.x = 1;
    mtl_bsdf a, c;
    CHECK_EQ_INT(mtl_bsdf_setup(&a, &flat, &sp, NULL), 1);
    CHECK_EQ_INT(mtl_bsdf_setup(&c, &bad, &sp, NULL), 1);
    uint32_t seed = 99;
    vec3 N = v3(0, 0, 1), T = v3(1, 0, 0), B = v3(0, 1, 0);
    for (int k = 0; k < 256; k++) {
        vec3 wo = rnd_dir_above(&seed, N, T, B), wi = rnd_dir_above(&seed, N, T, B);
        mtl_bsdf_eval_result x, y;
        mtl_bsdf_eval(&a, mv(wo), mv(wi), &x);
        mtl_bsdf_eval(&c, mv(wo), mv(wi), &y);
        CHECK(isfinite(y.value.r) && isfinite(y.pdf) && isfinite(y.pdf_reverse));
        CHECK_MSG(close_rel(x.value.r, y.value.r) && close_rel(x.pdf, y.pdf),
                  "NaN moments %g / %g against flat %g / %g", y.value.r, y.pdf, x.value.r, x.pdf);
    }
}

/* A mirror with a mean slope only: the mirror about the mean normal. Also
 * mtl_bsdf_setup_from of the constant block, bit for bit. */
static void test_tilted_mirror(void)
{
    mtl_block b;
    flat_block(&b, 0);
    b.params.specularBumpSlopeX = 0.2f, b.params.specularBumpSlopeXX = 0.04f;
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1, sp.tangent.x = 1;
    mtl_bsdf bsdf, copy, direct;
    CHECK_EQ_INT(mtl_bsdf_setup(&bsdf, &b, &sp, NULL), 1);
    vec3 m = v3_normalize(v3(-0.2f, 0, 1)), wo = v3_normalize(v3(0.1f, 0.2f, 1));
    vec3 want = v3_sub(v3_scale(m, 2 * v3_dot(wo, m)), wo);
    float u[3] = {0.3f, 0.6f, 0.1f};
    mtl_bsdf_sample_result s;
    CHECK(mtl_bsdf_sample(&bsdf, mv(wo), u, &s) == 1);
    CHECK(s.flags & MTL_BSDF_SPECULAR);
    CHECK_NEAR(s.wi.x, want.x, 1e-5);
    CHECK_NEAR(s.wi.y, want.y, 1e-5);
    CHECK_NEAR(s.wi.z, want.z, 1e-5);
    /* setup_from at another frame against setup there */
    mtl_shading_point sp2 = sp;
    sp2.normal = (mtl_vec3){0.3f, 0, 1}, sp2.tangent = (mtl_vec3){1, 0.2f, 0};
    CHECK_EQ_INT(mtl_bsdf_setup_from(&copy, &bsdf, &sp2), 1);
    CHECK_EQ_INT(mtl_bsdf_setup(&direct, &b, &sp2, NULL), 1);
    mtl_bsdf_sample_result s1, s2;
    CHECK(mtl_bsdf_sample(&copy, mv(wo), u, &s1) == 1 && mtl_bsdf_sample(&direct, mv(wo), u, &s2));
    CHECK(memcmp(&s1, &s2, sizeof s1) == 0);
}

/* A map that is not 5 channels (the 3-channel normal map itself) is an
 * error at the file's span when compiled. */
static void test_wrong_channels(void)
{
    char path[1200], text[1400], normals[1200];
    snprintf(normals, sizeof normals, "%s/flakes.exr", work);
    snprintf(text, sizeof text,
             "material M {\n    specular {\n        specularFaceColor = rgb(1);\n"
             "        specularBumpToRoughness = b2r(\"%s\");\n    }\n}\nsurface S = M;\n",
             normals);
    snprintf(path, sizeof path, "%s/channels.mtl", work);
    FILE *f = fopen(path, "w");
    if (!f) return;
    fputs(text, f);
    fclose(f);
    mtl_compiler *c = mtl_compiler_create(NULL);
    mtl_block b;
    CHECK(c && mtl_compiler_compile(c, path, "S", &b) != 0);
    FILE *out = tmpfile();
    if (c && out) {
        mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), out);
        rewind(out);
        char msg[4096] = {0};
        size_t n = fread(msg, 1, sizeof msg - 1, out);
        msg[n] = 0;
        CHECK_MSG(strstr(msg, "channels.mtl:4:39: error: ") != NULL, "no error at 4:39: %s", msg);
        CHECK_MSG(strstr(msg, "has 3 channels; a slope-moment map has 5") != NULL, "%s", msg);
    }
    if (out) fclose(out);
    mtl_compiler_destroy(&c);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_b2r_bsdf WORK_DIR MOMENTS.tx\n");
        return 2;
    }
    snprintf(work, sizeof work, "%s", argv[1]);
    map_path = argv[2];
    mtl_error err = {{0}};
    mtl_texture_system *ts = mtl_texture_system_create(NULL, &err);
    CHECK_MSG(ts != NULL, "texture system: %s", err.message);
    if (ts) {
        test_wiring(ts, "Ggx", MTL_NDF_GGX);
        test_wiring(ts, "Beckmann", MTL_NDF_BECKMANN);
        test_half(ts);
        mtl_texture_system_destroy(ts);
    }
    test_wrong_channels();
    test_nan_moments();
    test_tilted_mirror();
    return test_summary("test_b2r_bsdf");
}
