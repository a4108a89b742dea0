/*
 * test_bsdf_wo_cache.c - mtl_bsdf_set_wo (mtl/bsdf.h) changes no result:
 * eval, eval_lobes, sample, pdf and lobe_probabilities give the same bits
 * with the wo cached, with another wo cached and with none, for blocks of one
 * to ten lobes (Lambert, EON, plastic, an absorbing clearcoat stack, every
 * lobe), random frames, directions on both sides and degenerate ones (zero,
 * NaN, not unit length). Also that set-up without set_wo forgets a cached wo,
 * and that every result stays finite and non-negative.
 *
 * mtl_bsdf_setup_from (the same file: the same comparison) gives the same
 * bits as mtl_bsdf_setup at every point, from a BSDF prepared at another
 * point, with compensation on as well; and 0 for an unusable normal or a
 * prepared BSDF without lobes.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "harness.h"
#include "mtl/block.h"
#include "mtl/bsdf.h"

#define TRIALS 4000

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static float rnd(void)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (float)((double)(rng_state >> 40) / (double)(1ull << 24));
}

static mtl_vec3 sphere(void)
{
    float z = 1 - 2 * rnd(), phi = 6.2831853f * rnd(), r = sqrtf(fmaxf(0, 1 - z * z));
    mtl_vec3 v = {r * cosf(phi), r * sinf(phi), z};
    return v;
}

/* Mostly unit directions; now and then a degenerate one. */
static mtl_vec3 direction(void)
{
    mtl_vec3 v = sphere();
    float u = rnd();
    if (u < 0.02f) v.x = v.y = v.z = 0;
    else if (u < 0.04f) v.y = NAN;
    else if (u < 0.08f) v.x *= 3, v.y *= 3, v.z *= 3;
    return v;
}

static void set_all(mtl_block *b, const char *const *sets)
{
    mtl_block_init(b);
    for (int i = 0; sets[i]; i++) {
        char name[64];
        const char *eq = strchr(sets[i], '=');
        snprintf(name, sizeof name, "%.*s", (int)(eq - sets[i]), sets[i]);
        mtl_error err;
        CHECK_MSG(mtl_block_set_param(b, name, eq + 1, NULL, &err) == 0, "%s", sets[i]);
    }
}

static int finite_nonneg(float x) { return x >= 0 && x <= 3.0e38f; }

static int eval_ok(const mtl_bsdf_eval_result *e)
{
    return finite_nonneg(e->value.r) && finite_nonneg(e->value.g) && finite_nonneg(e->value.b) &&
           finite_nonneg(e->pdf) && finite_nonneg(e->pdf_reverse);
}

/* A BSDF whose set-up failed gives zeros everywhere, whatever it held
 * before: eval, sample and pdf, for a pair the block would shade. */
static int shades_nothing(const mtl_bsdf *b)
{
    mtl_vec3 wo = {0.3f, 0.2f, 0.9327379f}, wi = {-0.4f, 0.1f, 0.9110434f};
    float u[3] = {0.3f, 0.6f, 0.2f};
    mtl_bsdf_eval_result e;
    mtl_bsdf_sample_result s;
    mtl_bsdf_eval(b, wo, wi, &e);
    int sampled = mtl_bsdf_sample(b, wo, u, &s);
    float pdf = mtl_bsdf_pdf(b, wo, wi);
    int ok = e.value.r == 0 && e.value.g == 0 && e.value.b == 0 && e.pdf == 0 &&
             e.pdf_reverse == 0 && !sampled && s.pdf == 0 && pdf == 0;
    if (!ok)
        fprintf(stderr, "a failed set-up shades: eval %g %g, sampled %d pdf %g, pdf %g\n",
                (double)e.value.g, (double)e.pdf, sampled, (double)s.pdf, (double)pdf);
    return ok;
}

/* Every call on `plain` (never given a wo) and on `cached` (given `wo` or
 * another direction) must give the same bits. Returns the mismatches. */
static int compare(const mtl_bsdf *plain, const mtl_bsdf *cached, mtl_vec3 wo, mtl_vec3 wi,
                   const float u[3])
{
    int bad = 0;
    mtl_bsdf_eval_result e0, e1;
    memset(&e0, 0, sizeof e0), memset(&e1, 0, sizeof e1);
    mtl_bsdf_eval(plain, wo, wi, &e0);
    mtl_bsdf_eval(cached, wo, wi, &e1);
    bad += memcmp(&e0, &e1, sizeof e0) != 0;
    bad += !eval_ok(&e0);
    mtl_rgb l0[MTL_LOBE_REAL_COUNT], l1[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_eval_lobes(plain, wo, wi, &e0, l0);
    mtl_bsdf_eval_lobes(cached, wo, wi, &e1, l1);
    bad += memcmp(&e0, &e1, sizeof e0) != 0 || memcmp(l0, l1, sizeof l0) != 0;
    mtl_bsdf_sample_result s0, s1;
    int r0 = mtl_bsdf_sample(plain, wo, u, &s0), r1 = mtl_bsdf_sample(cached, wo, u, &s1);
    bad += r0 != r1 || memcmp(&s0, &s1, sizeof s0) != 0;
    bad += r0 && !(finite_nonneg(s0.pdf) && finite_nonneg(s0.pdf_reverse) &&
                   finite_nonneg(s0.value.r) && finite_nonneg(s0.value.g) &&
                   finite_nonneg(s0.value.b));
    float p0 = mtl_bsdf_pdf(plain, wo, wi), p1 = mtl_bsdf_pdf(cached, wo, wi);
    bad += memcmp(&p0, &p1, sizeof p0) != 0 || !finite_nonneg(p0);
    float q0[MTL_LOBE_REAL_COUNT], q1[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_lobe_probabilities(plain, wo, q0);
    mtl_bsdf_lobe_probabilities(cached, wo, q1);
    bad += memcmp(q0, q1, sizeof q0) != 0;
    return bad;
}

static void test_block(const char *label, const char *const *sets, int no_mis)
{
    mtl_block blk;
    set_all(&blk, sets);
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.no_mis = no_mis;
    int bad = 0;
    for (int t = 0; t < TRIALS; t++) {
        mtl_shading_point sp;
        memset(&sp, 0, sizeof sp);
        sp.normal = sphere(), sp.tangent = sphere();
        opt.selection = (mtl_lobe_selection)(t % 3);
        mtl_bsdf plain, cached;
        mtl_bsdf_setup(&plain, &blk, &sp, &opt);
        mtl_bsdf_setup(&cached, &blk, &sp, &opt);
        mtl_vec3 wo = direction(), wi = direction();
        float u[3] = {rnd(), rnd(), rnd()};
        mtl_bsdf_set_wo(&cached, wo); /* the same wo */
        bad += compare(&plain, &cached, wo, wi, u);
        mtl_bsdf_set_wo(&cached, sphere()); /* another wo: not used */
        bad += compare(&plain, &cached, wo, wi, u);
        mtl_bsdf_set_wo(&cached, wo);
        mtl_bsdf_setup(&cached, &blk, &sp, &opt); /* setup forgets it */
        bad += compare(&plain, &cached, wo, wi, u);
    }
    CHECK_MSG(bad == 0, "%s (no_mis %d): %d results differ with mtl_bsdf_set_wo or are not "
              "finite and >= 0", label, no_mis, bad);
}

/* mtl_bsdf_setup_from against mtl_bsdf_setup at random points. */
static void test_setup_from(const char *label, const char *const *sets, int no_mis)
{
    mtl_block blk;
    set_all(&blk, sets);
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.no_mis = no_mis;
    int bad = 0;
    for (int t = 0; t < TRIALS / 4; t++) {
        opt.selection = (mtl_lobe_selection)(t % 3);
        mtl_shading_point sp, other;
        memset(&sp, 0, sizeof sp), memset(&other, 0, sizeof other);
        sp.normal = sphere(), sp.tangent = sphere();
        other.normal = sphere(), other.tangent = sphere();
        mtl_bsdf prepared, plain, from;
        int n0 = mtl_bsdf_setup(&prepared, &blk, &other, &opt);
        int n1 = mtl_bsdf_setup(&plain, &blk, &sp, &opt);
        mtl_bsdf_set_wo(&prepared, sphere()); /* not carried over */
        int n2 = mtl_bsdf_setup_from(&from, &prepared, &sp);
        bad += n0 != n1 || n1 != n2;
        mtl_vec3 wo = direction(), wi = direction();
        float u[3] = {rnd(), rnd(), rnd()};
        bad += compare(&plain, &from, wo, wi, u);
    }
    mtl_shading_point zero, good;
    memset(&zero, 0, sizeof zero), memset(&good, 0, sizeof good);
    good.normal.z = 1;
    mtl_bsdf prepared, b, failed;
    mtl_bsdf_setup(&prepared, &blk, &good, &opt);
    CHECK(mtl_bsdf_setup_from(&b, &prepared, &zero) == 0); /* unusable normal */
    bad += !shades_nothing(&b);
    CHECK(mtl_bsdf_setup(&failed, &blk, &zero, &opt) == 0);
    bad += !shades_nothing(&failed);
    mtl_bsdf_setup_from(&b, &prepared, &good); /* a usable copy first, then a failed one */
    CHECK(mtl_bsdf_setup_from(&b, &failed, &good) == 0); /* nothing was prepared */
    bad += !shades_nothing(&b);
    mtl_bsdf_setup_from(&b, &prepared, &good);
    CHECK(mtl_bsdf_setup_from(&b, NULL, &good) == 0);
    bad += !shades_nothing(&b);
    CHECK_MSG(bad == 0, "%s (no_mis %d): %d results differ between mtl_bsdf_setup_from and "
              "mtl_bsdf_setup, or a failed set-up shades", label, no_mis, bad);
}

int main(void)
{
    static const char *const lambert[] = {"diffuseColor=0.5", NULL};
    static const char *const eon[] = {"diffuseColor=0.5", "diffuseRoughness=0.5", NULL};
    static const char *const plastic[] = {"diffuseColor=0.2,0.35,0.7", "specularFaceColor=0.04",
                                          "specularEdgeColor=1", "specularRoughness=0.25", NULL};
    static const char *const stack[] = {
        "diffuseColor=0.3", "diffuseRoughness=0.24", "specularFaceColor=0.6",
        "specularEdgeColor=0.7", "specularRoughness=0.5", "clearcoatFaceColor=0.04",
        "clearcoatEdgeColor=1", "clearcoatRoughness=0.1", "clearcoatThickness=0.5",
        "clearcoatAbsorptionTint=0.2,0.4,0.8", NULL};
    static const char *const conductor[] = {
        "diffuseGain=0", "specularFresnelMode=physical", "specularFaceColor=1",
        "specularIor=0.18,0.42,1.37", "specularExtinctionCoeff=3.42,2.35,1.77",
        "specularRoughness=0.3", NULL};
    static const char *const all[] = {
        "diffuseRoughness=0.5", "diffuseBackGain=0.5", "specularFaceColor=0.04",
        "specularEdgeColor=1", "roughSpecularFaceColor=0.04", "roughSpecularEdgeColor=1",
        "clearcoatFaceColor=0.04", "clearcoatEdgeColor=1", "iridescenceFaceGain=0.5",
        "fuzzGain=0.5", "subsurfaceGain=0.5", "singlescatterGain=0.5", "reflectionGain=0.5",
        "refractionGain=0.5", NULL};
    static const char *const compensated[] = {
        "diffuseColor=0.6,0.1,0.05", "specularFaceColor=0.5,0.2,0.1", "specularEdgeColor=1",
        "specularRoughness=0.4", "clearcoatFaceColor=0.04", "clearcoatEdgeColor=1",
        "clearcoatRoughness=0.2", "specularEnergyCompensation=1",
        "clearcoatEnergyCompensation=1", NULL};
    static const char *const smooth[] = {"diffuseColor=0.5", "specularFaceColor=0.04",
                                         "specularEdgeColor=1", "specularRoughness=0", NULL};
    for (int no_mis = 0; no_mis < 2; no_mis++) {
        test_block("Lambert", lambert, no_mis);
        test_block("EON", eon, no_mis);
        test_block("plastic", plastic, no_mis);
        test_block("coat stack", stack, no_mis);
        test_block("conductor", conductor, no_mis);
        test_block("all ten lobes", all, no_mis);
        test_block("diffuse + delta specular", smooth, no_mis);
        test_setup_from("Lambert", lambert, no_mis);
        test_setup_from("conductor", conductor, no_mis);
        test_setup_from("plastic", plastic, no_mis);
        test_setup_from("coat stack", stack, no_mis);
        test_setup_from("all ten lobes", all, no_mis);
        test_setup_from("compensated coat over metal and diffuse", compensated, no_mis);
    }
    return test_summary("test_bsdf_wo_cache");
}
