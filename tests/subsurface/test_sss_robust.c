/*
 * tests/subsurface/test_sss_robust.c - hostile inputs and the level of detail:
 *   1. no NaN, Inf or negative value from any call of mtl/bssrdf.h for every
 *      model at dmfp 0, 1e-6, 1e6, beyond the clamps, NaN, albedo 0, 1, NaN,
 *      and hostile radii, random numbers, directions and footprints;
 *   2. the LOD weight: 0 and 1 at its ends, monotone, slope at most 0.75 per
 *      doubling, energy (profile part + Lambert part) equal at every footprint;
 *   3. the LOD switch in an image: pixel values of a light edge (lit for x < 0)
 *      seen through the blended lobe, as the footprint sweeps through the
 *      switch in steps of 1/100 of a doubling: the largest change of a pixel
 *      between two steps stays below 1 % of the albedo, while a hard switch at
 *      dmfp = footprint would jump by the printed amount;
 *   4. mtl_bssrdf_setup_from (a BSSRDF prepared at footprint 0, its LOD
 *      redone) gives, bit for bit, what mtl_bssrdf_setup gives at each
 *      footprint, for every model and output.
 */
#include <float.h>
#include <stdio.h>
#include <string.h>

#include "harness.h"
#include "sss_test.h"

static int finite_nonneg(float v) { return v >= 0 && v <= FLT_MAX; }
static int rgb_ok(mtl_rgb c) { return finite_nonneg(c.r) && finite_nonneg(c.g) && finite_nonneg(c.b); }
static int vec_finite(mtl_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

static long bad_count;

static void expect(int ok, const char *what, int model, float A, float ld)
{
    if (!ok && bad_count++ < 20)
        fprintf(stderr, "non-finite or negative %s: model %d A %g dmfp %g\n", what, model, A, ld);
}

static void state_ok(const mtl_bssrdf *b, int model, float A, float ld)
{
    const float *f = (const float *)b->ch;
    size_t bytes = sizeof b->ch;
    for (size_t i = 0; i < bytes / sizeof(float); i++)
        expect(isfinite(f[i]), "state field", model, A, ld);
    expect(isfinite(b->rmax) && b->rmax >= 0, "rmax", model, A, ld);
}

static void hammer(int model, float A, float ld, float footprint, float g, float bleed, float ior)
{
    static const float rs[] = {0, 1e-30f, 1e-6f, 1e-3f, 1, 10, 1e6f, 1e30f, INFINITY, NAN, -1};
    static const float us[] = {0, 1e-7f, 0.25f, 0.5f, 0.9999999f, 1, NAN, -1};
    mtl_bssrdf_params p = {.model = model, .albedo = {A, 0.5f, A}, .dmfp = {ld, 1, ld}, .gain = 1,
                           .directionality = g, .bleed = bleed, .ior = ior};
    mtl_bssrdf b;
    mtl_bssrdf_setup(&b, &p, footprint);
    state_ok(&b, model, A, ld);
    for (unsigned i = 0; i < sizeof rs / sizeof *rs; i++) {
        expect(rgb_ok(mtl_bssrdf_profile(&b, rs[i])), "profile", model, A, ld);
        expect(rgb_ok(mtl_bssrdf_eval(&b, rs[i])), "eval", model, A, ld);
        for (int c = -1; c < 4; c++)
            expect(finite_nonneg(mtl_bssrdf_radius_pdf(&b, c, rs[i])), "radius pdf", model, A, ld);
    }
    expect(rgb_ok(mtl_bssrdf_lambert_albedo(&b)), "lambert albedo", model, A, ld);
    for (unsigned i = 0; i < sizeof us / sizeof *us; i++)
        for (int c = 0; c < 3; c++)
            expect(finite_nonneg(mtl_bssrdf_sample_radius(&b, c, us[i])), "sampled radius", model, A, ld);
    for (unsigned i = 0; i < sizeof us / sizeof *us; i++) {
        float u[4] = {us[i], us[(i + 1) % 8], us[(i + 2) % 8], us[(i + 3) % 8]};
        mtl_bssrdf_probe pr;
        if (mtl_bssrdf_sample_probe(&b, u, &pr)) {
            expect(vec_finite(pr.origin) && vec_finite(pr.dir) && finite_nonneg(pr.length), "probe",
                   model, A, ld);
            expect(finite_nonneg(mtl_bssrdf_probe_pdf(&b, pr.origin, pr.dir)), "probe pdf", model, A, ld);
        }
    }
    mtl_vec3 bad[] = {{NAN, 0, 0}, {INFINITY, 1, 0}, {0, 0, 0}, {0.1f, 0.2f, -0.3f}};
    for (int i = 0; i < 4; i++)
        expect(finite_nonneg(mtl_bssrdf_probe_pdf(&b, bad[i], bad[(i + 1) % 4])), "probe pdf", model,
               A, ld);
    /* a few walks, capped, in the flat medium */
    sss_rng rng;
    sss_rng_seed(&rng, 3, 0);
    mtl_bssrdf_walk_ops ops = {sss_plane_intersect, sss_rng_float, &rng, 2000};
    mtl_vec3 o = {0, 0, 0}, up = {0, 0, 1};
    for (int i = 0; i < 20; i++) {
        mtl_bssrdf_walk_result r;
        mtl_vec3 w = mtl_bssrdf_entry_direction(up, sss_rng_float(&rng), sss_rng_float(&rng));
        if (mtl_bssrdf_walk(&b, &ops, o, w, &r))
            expect(rgb_ok(r.weight) && vec_finite(r.position), "walk", model, A, ld);
    }
}

static void test_hostile(void)
{
    static const float As[] = {0, 1e-9f, 0.001f, 0.5f, 0.999f, 1, 2, NAN, -1, INFINITY};
    static const float lds[] = {0, 1e-13f, 1e-12f, 1e-6f, 1, 1e6f, 1e12f, 1e20f, INFINITY, NAN, -1};
    static const float fps[] = {0, 1e-3f, 1, NAN, INFINITY, -1};
    long cases = 0;
    for (int m = -1; m <= 4; m++)
        for (unsigned ia = 0; ia < sizeof As / sizeof *As; ia++)
            for (unsigned il = 0; il < sizeof lds / sizeof *lds; il++)
                for (unsigned ifp = 0; ifp < sizeof fps / sizeof *fps; ifp++, cases++) {
                    float g = (ifp & 1) ? NAN : 0.95f, bleed = (il & 1) ? NAN : 1.5f;
                    float ior = (ia & 1) ? NAN : (ifp & 2 ? 0 : 7.0f);
                    hammer(m, As[ia], lds[il], fps[ifp], g, bleed, ior);
                }
    mtl_vec3 zero = {0, 0, 0}, nan = {NAN, 0, 1};
    CHECK(vec_finite(mtl_bssrdf_entry_direction(zero, 0.5f, 0.5f)));
    CHECK(vec_finite(mtl_bssrdf_entry_direction(nan, 0.5f, 0.5f)));
    CHECK(finite_nonneg(mtl_bssrdf_walk_single_albedo(NAN, NAN, NAN)));
    CHECK(finite_nonneg(mtl_bssrdf_walk_albedo(NAN, NAN, NAN)));
    CHECK_MSG(bad_count == 0, "%ld non-finite or negative outputs", bad_count);
    printf("hostile inputs: %ld parameter sets, %ld bad outputs\n", cases, bad_count);
    /* Lambert channels: dmfp 0 gives all of the albedo to the Lambert part */
    mtl_bssrdf_params p = {.model = MTL_SSS_BURLEY, .albedo = {0.8f, 0.8f, 0.8f}, .dmfp = {0, 1e-13f, 1},
                           .gain = 0.5f};
    mtl_bssrdf b;
    CHECK_EQ_INT(mtl_bssrdf_setup(&b, &p, 0), 1);
    mtl_rgb lam = mtl_bssrdf_lambert_albedo(&b);
    CHECK_NEAR(lam.r, 0.4, 1e-6);
    CHECK_NEAR(lam.g, 0.4, 1e-6);
    CHECK_NEAR(lam.b, 0, 1e-6);
}

static void test_lod_weight(void)
{
    CHECK(mtl_bssrdf_lod_weight(1, 0) == 1);
    CHECK(mtl_bssrdf_lod_weight(1, NAN) == 1);
    CHECK(mtl_bssrdf_lod_weight(0, 1) == 0);
    CHECK(mtl_bssrdf_lod_weight(NAN, 1) == 0);
    CHECK(mtl_bssrdf_lod_weight(0.5f, 1) == 0);
    CHECK(mtl_bssrdf_lod_weight(2, 1) == 1);
    CHECK_NEAR(mtl_bssrdf_lod_weight(1, 1), 0.5, 1e-6);
    double prev = 0, worst_slope = 0;
    for (int i = 0; i <= 4000; i++) {
        double x = -2 + 4.0 * i / 4000, w = mtl_bssrdf_lod_weight((float)exp2(x), 1);
        CHECK(w >= prev - 1e-7 && w >= 0 && w <= 1);
        if (i > 0) worst_slope = fmax(worst_slope, (w - prev) / (4.0 / 4000));
        prev = w;
    }
    CHECK_MSG(worst_slope <= 0.751, /* smoothstep: 1.5 / 2 */ "LOD slope %.4f per doubling", worst_slope);
    /* energy: gain A split between profile and Lambert at every footprint */
    for (int m = 0; m < 4; m++)
        for (int i = 0; i <= 40; i++) {
            float fp = (float)exp2(-3 + 6.0 * i / 40);
            mtl_bssrdf_params p = {.model = m, .albedo = {0.7f, 0.4f, 0.1f}, .dmfp = {1, 0.5f, 0.25f},
                                   .gain = 0.9f, .ior = 1.3f};
            mtl_bssrdf b;
            mtl_bssrdf_setup(&b, &p, fp);
            mtl_rgb lam = mtl_bssrdf_lambert_albedo(&b);
            for (int c = 0; c < 3; c++) {
                double total = rgb_at(lam, c) + p.gain * b.ch[c].lod_weight * b.ch[c].albedo;
                CHECK_NEAR(total, p.gain * rgb_at(p.albedo, c), 1e-6);
            }
        }
    printf("LOD weight: monotone, largest slope %.4f per doubling of dmfp / footprint\n", worst_slope);
}

/* Edge spread of the profile: the energy reaching exit x >= 0 from entries
 * at x' < 0, S(x) = int_x^inf R(r) 2 r acos(x / r) dr; S(-x) = A - S(x). */
typedef struct edge_ctx {
    const mtl_bssrdf *b;
    double x;
} edge_ctx;
static double edge_density(void *ctx, double r)
{
    edge_ctx *e = ctx;
    if (r <= e->x) return 0;
    return mtl_bssrdf_profile(e->b, (float)r).r * 2 * r * acos(e->x / r);
}
static double edge_spread(const mtl_bssrdf *b, double x)
{
    edge_ctx e = {b, fabs(x)};
    double far = 60.0 * b->ch[0].dmfp;
    double s = fabs(x) > 0 ? interval_integral(edge_density, &e, fabs(x), fabs(x) + far, 60)
                           : radial_integral(edge_density, &e, 1e-6 * b->ch[0].dmfp, far, 80);
    return x >= 0 ? s : b->ch[0].albedo - s;
}

/* Pixel k (width fp, pixel k covers [k fp, (k + 1) fp]) of the edge image:
 * the blended lobe, lod_weight * S + (1 - lod_weight) * A [x < 0]. */
static double edge_pixel(const mtl_bssrdf *b, double fp, int k, int hard_profile)
{
    double sum = 0;
    for (int j = 0; j < 8; j++) {
        double x = fp * (k + (j + 0.5) / 8);
        double w = hard_profile >= 0 ? hard_profile : b->ch[0].lod_weight;
        sum += w * edge_spread(b, x) + (1 - w) * (x < 0 ? b->ch[0].albedo : 0);
    }
    return sum / 8;
}

static void test_lod_image(void)
{
    const float A = 0.8f;
    double worst_step = 0, worst_hard = 0;
    for (int m = 0; m < 3; m++) {
        double prev[6] = {0};
        for (int i = 0; i <= 300; i++) {
            double x = -1.5 + 3.0 * i / 300, fp = exp2(-x); /* dmfp 1, ratio 2^x */
            mtl_bssrdf_params p = {.model = m, .albedo = {A, A, A}, .dmfp = {1, 1, 1}, .gain = 1, .ior = 1.4f};
            mtl_bssrdf b;
            mtl_bssrdf_setup(&b, &p, (float)fp);
            if (b.ch[0].lod_weight == 0) { /* Lambert: the profile is not set up; use w = 1 set-up */
                mtl_bssrdf full;
                mtl_bssrdf_setup(&full, &p, 0);
                full.ch[0].lod_weight = 0;
                b = full;
            }
            for (int k = -3; k < 3; k++) {
                double v = edge_pixel(&b, fp, k, -1);
                if (i > 0) worst_step = fmax(worst_step, fabs(v - prev[k + 3]) / A);
                prev[k + 3] = v;
            }
            if (i == 150) /* ratio 1: a hard switch would jump from Lambert to profile */
                for (int k = -3; k < 3; k++)
                    worst_hard = fmax(worst_hard, fabs(edge_pixel(&b, fp, k, 1) - edge_pixel(&b, fp, k, 0)) / A);
        }
    }
    CHECK_MSG(worst_step <= 0.01, "LOD image step %.4f of A", worst_step);
    CHECK_MSG(worst_step * 10 <= worst_hard, "blend step %.4f vs hard switch %.4f", worst_step, worst_hard);
    printf("LOD edge image, footprint swept in 1/100 doublings: largest pixel change %.4f A "
           "(limit 0.01 A); a hard switch at dmfp = footprint jumps %.4f A\n", worst_step, worst_hard);
}

/* Bitwise equality of two floats (both NaN-free here). */
static int same_bits(float a, float b) { return memcmp(&a, &b, sizeof a) == 0; }
static int same_rgb(mtl_rgb a, mtl_rgb b)
{
    return same_bits(a.r, b.r) && same_bits(a.g, b.g) && same_bits(a.b, b.b);
}

/* Every output of the header from b and from c agrees bit for bit. */
static int outputs_agree(const mtl_bssrdf *b, const mtl_bssrdf *c)
{
    int ok = b->active == c->active && b->nactive == c->nactive && same_bits(b->rmax, c->rmax);
    ok = ok && same_rgb(mtl_bssrdf_lambert_albedo(b), mtl_bssrdf_lambert_albedo(c));
    for (int k = 0; k < 12 && ok; k++) {
        float r = 0.001f * (float)(1 << k);
        ok = same_rgb(mtl_bssrdf_eval(b, r), mtl_bssrdf_eval(c, r)) &&
             same_rgb(mtl_bssrdf_profile(b, r), mtl_bssrdf_profile(c, r));
        mtl_vec3 d = {r, 0.3f * r, -0.2f * r}, n = {0.2f, 0.3f, 0.93f};
        ok = ok && same_bits(mtl_bssrdf_probe_pdf(b, d, n), mtl_bssrdf_probe_pdf(c, d, n));
        for (int ch = 0; ch < 3 && ok; ch++) {
            float u = (float)k / 12.0f;
            ok = same_bits(mtl_bssrdf_sample_radius(b, ch, u), mtl_bssrdf_sample_radius(c, ch, u)) &&
                 same_bits(mtl_bssrdf_radius_pdf(b, ch, r), mtl_bssrdf_radius_pdf(c, ch, r));
        }
        float u4[4] = {(float)k / 12.0f, 0.4f, 0.37f * (float)k / 12.0f, 0.8f};
        mtl_bssrdf_probe pb, pc;
        int sb = mtl_bssrdf_sample_probe(b, u4, &pb), sc = mtl_bssrdf_sample_probe(c, u4, &pc);
        ok = ok && sb == sc && memcmp(&pb, &pc, sizeof pb) == 0;
    }
    for (int i = 0; i < 3 && ok; i++)
        if (b->active & (1u << i))
            ok = memcmp(&b->ch[i], &c->ch[i], sizeof b->ch[i]) == 0;
    return ok;
}

static void test_setup_from(void)
{
    static const float footprints[] = {0, 0.01f, 0.1f, 0.3f, 0.5f, 0.7f, 1, 1.5f, 2, 3, 10, 1e30f};
    int cases = 0, agreed = 0;
    for (int m = MTL_SSS_JENSEN; m <= MTL_SSS_PATH_TRACED; m++) {
        mtl_bssrdf_params p = {.model = m, .albedo = {0.8f, 0, 0.3f}, .dmfp = {1, 0.5f, 0.25f},
                               .gain = 0.9f, .directionality = 0.2f, .bleed = 0.3f,
                               .ior = 1.4f};
        mtl_bssrdf prepared;
        (void)mtl_bssrdf_setup(&prepared, &p, 0);
        for (size_t f = 0; f < sizeof footprints / sizeof footprints[0]; f++) {
            mtl_bssrdf direct, from;
            int nd = mtl_bssrdf_setup(&direct, &p, footprints[f]);
            int nf = mtl_bssrdf_setup_from(&from, &prepared, footprints[f]);
            int ok = nd == nf && outputs_agree(&direct, &from);
            CHECK_MSG(ok, "setup_from: model %d footprint %g differs from setup", m,
                      footprints[f]);
            cases++, agreed += ok;
        }
    }
    printf("setup_from against setup: %d of %d (model, footprint) cases identical\n", agreed,
           cases);
}

int main(void)
{
    test_setup_from();
    test_hostile();
    test_lod_weight();
    test_lod_image();
    return test_summary("test_sss_robust");
}
