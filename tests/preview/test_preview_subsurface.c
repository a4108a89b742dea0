/*
 * test_preview_subsurface.c - the preview's BSSRDF (issue 8, "In the
 * preview"; runtime/src/preview/bssrdf_event.h, docs/subsurface.md).
 *
 *   furnace   a non-absorbing subsurface ball (albedo 1, gain 1, nothing else)
 *             in the furnace, BSSRDF at every footprint: the light it sends
 *             back, per unit of ball coverage, against 1 (what its Lambert
 *             equivalent sends back exactly), per model and channel.
 *   lod       the LOD switch in the studio light: images of the BSSRDF, of
 *             its Lambert equivalent and of the blend, at a mean free path
 *             equal to the pixel footprint; and bit-identical images below
 *             the switch.
 *   robust    no NaN, Inf or negative pixel (beauty and AOV) at mean free
 *             path 0 and 1e6 and albedo 0 and 1, every model and mode.
 *   threads   one seed gives the same subsurface image on 1 and 2 threads.
 * Bounds and the figures they were set from are at each check.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "harness.h"
#include "mtl/bssrdf.h"
#include "mtl/preview.h"
#include "preview_util.h"

static const char *const model_name[4] = {"jensen", "deon", "burley", "pathTraced"};

/* A bare subsurface lobe: gain 1, albedo `albedo` (one value for r, g, b,
 * or three), dmfp `dmfp` times DmfpColor `dmfp_color`, model `model`. */
static void subsurface_ball(mtl_block *b, int model, const char *albedo, const char *dmfp,
                            const char *dmfp_color)
{
    mtl_block_init(b);
    set_param(b, "diffuseGain", "0");
    set_param(b, "subsurfaceGain", "1");
    set_param(b, "subsurfaceType", model_name[model]);
    set_param(b, "subsurfaceColor", albedo);
    set_param(b, "subsurfaceDmfp", dmfp);
    set_param(b, "subsurfaceDmfpColor", dmfp_color);
}

/* Per channel: sum of beauty, of its variance, and of the subsurface AOV. */
typedef struct image_sums {
    double beauty[3], var[3], aov[3];
} image_sums;

static void sums_of(const mtl_preview_image *img, image_sums *s)
{
    memset(s, 0, sizeof *s);
    size_t n = (size_t)img->width * img->height;
    const float *aov = img->aov_count ? img->aovs[0].pixels : NULL;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            s->beauty[c] += img->beauty[3 * i + c];
            s->var[c] += img->variance ? img->variance[3 * i + c] : 0;
            s->aov[c] += aov ? aov[3 * i + c] : 0;
        }
}

static mtl_preview_options small_options(uint32_t size, uint32_t spp, mtl_preview_env env,
                                         mtl_preview_subsurface mode, uint64_t seed)
{
    mtl_preview_options o;
    memset(&o, 0, sizeof o);
    o.width = o.height = size;
    o.spp = spp;
    o.env = env;
    o.subsurface = mode;
    o.seed = seed;
    o.want_variance = 1;
    o.aov_lobes = 1u << MTL_LOBE_SUBSURFACE;
    o.threads = 2;
    return o;
}

/* ------------------------------------------------------------ furnace -- */

/* The furnace. In a uniform environment of radiance 1 with no ground, a
 * pixel is c E + (1 - c), with c its ball coverage and E the ball's
 * reflected energy, so E - 1 = (mean beauty - 1) / mean c. The coverage is
 * the subsurface AOV of the Lambert render (exactly c: a Lambertian of albedo
 * 1 sends back 1).
 * Expected E. Diffusion models: the probe estimator integrates the profile
 * over the ball's surface, and a sphere's area within chord rho of a point
 * is pi rho^2 (Archimedes), so E is the planar profile's share within
 * min(diameter, rmax): the integral of mtl_bssrdf_radius_pdf over it (by
 * quadrature here). What lies beyond the diameter has nowhere to leave a
 * diffusion profile: at albedo 1 (0.999) the dipoles' tails are long, and
 * E is well below 1 even at dmfp 0.05 (Jensen 0.92). Walk: light leaves
 * the ball wherever it goes, E is 1 up to the absorption of
 * alpha(A = 0.999), measured below. */
#define FURNACE_SIZE 32
#define FURNACE_SPP 64
/* |E - expected| per channel <= K_FURNACE sigma + FURNACE_BIAS. Measured at
 * 64 spp, full scale: the diffusion models within 1.1 sigma (sigma 0.004 to
 * 0.009) of their quadrature; the walk 1.0018 to 1.0020 (sigma 0.0016)
 * against 1. FURNACE_BIAS allows the walk's 0.2 %; a lost factor such as
 * the channel count or a missing probe axis moves E by 30 % or more. */
#define K_FURNACE 5.0
#define FURNACE_BIAS 0.003
#define QUADRATURE_STEPS 200000

/* The share of channel c's profile within radius `r_max`: trapezoid rule. */
static double profile_share(const mtl_bssrdf *b, int c, double r_max)
{
    double h = r_max / QUADRATURE_STEPS, sum = 0;
    for (int i = 0; i <= QUADRATURE_STEPS; i++) {
        double p = mtl_bssrdf_radius_pdf(b, c, (float)(i * h));
        sum += (i == 0 || i == QUADRATURE_STEPS) ? 0.5 * p : p;
    }
    return sum * h;
}

static double expected_energy(const mtl_block *blk, int c)
{
    mtl_bssrdf_params p;
    mtl_bssrdf_params_from_block(&blk->params, &p);
    mtl_bssrdf b;
    (void)mtl_bssrdf_setup(&b, &p, 0);
    if (b.model == MTL_SSS_PATH_TRACED) return 1;
    return profile_share(&b, c, fmin(2.0, b.rmax)); /* probes reach b.rmax */
}

static void check_furnace(int model, const char *dmfp)
{
    mtl_block b;
    subsurface_ball(&b, model, "1", dmfp, "1,0.5,0.25");
    uint32_t spp = preview_scaled_spp(FURNACE_SPP, 8);
    mtl_preview_options o = small_options(FURNACE_SIZE, spp, MTL_PREVIEW_ENV_FURNACE,
                                          MTL_PREVIEW_SUBSURFACE_LAMBERT, 3);
    mtl_preview_image lam, bss;
    if (render_one(&b, &o, &lam) != 0) return;
    o.subsurface = MTL_PREVIEW_SUBSURFACE_BSSRDF;
    if (render_one(&b, &o, &bss) != 0) return;
    image_sums sl, sb;
    sums_of(&lam, &sl);
    sums_of(&bss, &sb);
    size_t n = (size_t)FURNACE_SIZE * FURNACE_SIZE;
    CHECK_EQ_INT(bss.invalid_samples, 0);
    for (int c = 0; c < 3; c++) {
        double cover = sl.aov[c] / n;
        double e = 1 + (sb.beauty[c] / n - 1) / cover;
        double sigma = sqrt(sb.var[c]) / n / cover;
        double aov = sb.aov[c] / n / cover; /* the AOV holds all the ball's light */
        double want = expected_energy(&b, c);
        printf("furnace %-10s dmfp %-4s channel %d: E = %.5f (sigma %.5f, %.1f sigma from "
               "%.5f), AOV %.5f, coverage %.3f\n", model_name[model], dmfp, c, e, sigma,
               fabs(e - want) / sigma, want, aov, cover);
        CHECK_MSG(cover > 0.25, "furnace: the ball covers only %.3f", cover);
        CHECK_MSG(fabs(e - want) <= K_FURNACE * sigma + FURNACE_BIAS,
                  "furnace %s dmfp %s channel %d: E = %.5f, sigma %.5f, expected %.5f",
                  model_name[model], dmfp, c, e, sigma, want);
        CHECK_MSG(fabs(aov - e) <= K_FURNACE * sigma, "furnace %s: AOV %.5f against E %.5f",
                  model_name[model], aov, e);
    }
    mtl_preview_image_free(&lam);
    mtl_preview_image_free(&bss);
}

/* ---------------------------------------------------------------- lod -- */

/* The LOD switch, studio light and ground, a marble-like albedo (0.83,
 * 0.79, 0.75) with one dmfp for the three channels. The primary hits' pixel
 * footprint is distance x spread, spread = 2 tan(15 deg) / LOD_SIZE (the
 * camera of scene.c), distance 4.4 to 5.4 over the ball: 0.049 to 0.060 at
 * 48 pixels; later hits have longer paths and larger footprints.
 * - Below the switch (dmfp at most half of every footprint) the blend is
 *   all Lambert, and the auto image is bit for bit the Lambert-only render.
 * - At the switch (dmfp 0.055, one pixel) the BSSRDF-only image differs from
 *   the Lambert-only one by what a hard switch there would show: per pixel
 *   D = bssrdf - lambert, of noise variance v_b + v_l; its mean M over the
 *   image (against the noise's sigma) and its structure S = sqrt(max(0,
 *   mean(D^2) - mean(v_b + v_l))), both relative to the image mean. The auto
 *   image (weight 1/2 at dmfp = footprint) must lie between: its mean
 *   difference within [0, 1] x M, up to K_LOD sigma.
 * - A quarter of a pixel (dmfp 0.014): the BSSRDF converges to its Lambert
 *   equivalent, |M| <= LOD_QUARTER_MEAN.
 * Measured at 32 spp, full scale (printed): Burley M +0.2 % (sigma 0.4 %),
 * S 0 at the switch. The dipoles (M -6.1 to -6.6 %, S 11-13 %) and the
 * walk (M +4.9 %, S 9 %) differ more at one pixel because their
 * width is not dmfp: at albedo 0.83 their diffusion length is 6 to 8 dmfp,
 * so at one pixel of dmfp the light still moves several pixels (dipoles:
 * some of it to the back of the ball; walk: out through the curved surface,
 * which a flat albedo does not count). At a quarter pixel all four are
 * within 0.5 % (a grey albedo 0.83 gave the walk +1.7 %). The LOD weight is
 * mtl_bssrdf_lod_weight's, on dmfp, as the issue asks; docs/subsurface.md
 * says what that costs for these models. Bounds per model (switch: mean,
 * structure) are those figures with a margin; a switch that lost or
 * doubled the lobe (the printed share of the image's light) exceeds them
 * many times. */
#define LOD_SIZE 48
#define LOD_SPP 32
#define LOD_SWITCH_DMFP "0.055"
#define LOD_QUARTER_DMFP "0.014"
#define LOD_BELOW_DMFP "0.02"
#define LOD_QUARTER_MEAN 0.03
#define K_LOD 5.0
static const double lod_switch_mean[4] = {0.10, 0.10, 0.015, 0.09};
static const double lod_switch_structure[4] = {0.20, 0.20, 0.03, 0.15};

static int render_mode(const mtl_block *b, mtl_preview_subsurface mode, uint32_t spp,
                       mtl_preview_image *img)
{
    mtl_preview_options o = small_options(LOD_SIZE, spp, MTL_PREVIEW_ENV_STUDIO, mode, 9);
    return render_one(b, &o, img);
}

/* Mean M, its sigma and structure S of a - b, relative to b's image mean. */
typedef struct image_diff {
    double mean, sigma, structure;
} image_diff;

static image_diff diff_of(const mtl_preview_image *a, const mtl_preview_image *b)
{
    size_t n = (size_t)a->width * a->height * 3;
    double level = 0, sum = 0, sq = 0, var = 0;
    for (size_t i = 0; i < n; i++) {
        double d = (double)a->beauty[i] - b->beauty[i];
        level += b->beauty[i], sum += d, sq += d * d;
        var += (double)a->variance[i] + b->variance[i];
    }
    level /= n;
    image_diff r = {sum / n / level, sqrt(var) / n / level,
                    sqrt(fmax(0, sq / n - var / n)) / level};
    return r;
}

static void check_lod_below(int model)
{
    mtl_block b;
    subsurface_ball(&b, model, "0.83,0.79,0.75", LOD_BELOW_DMFP, "1,1,1");
    uint32_t spp = preview_scaled_spp(LOD_SPP, 4);
    mtl_preview_image lam, aut;
    if (render_mode(&b, MTL_PREVIEW_SUBSURFACE_LAMBERT, spp, &lam) != 0) return;
    if (render_mode(&b, MTL_PREVIEW_SUBSURFACE_AUTO, spp, &aut) != 0) return;
    size_t bytes = (size_t)LOD_SIZE * LOD_SIZE * 3 * sizeof(float);
    CHECK_MSG(memcmp(lam.beauty, aut.beauty, bytes) == 0,
              "lod %s: below the switch the auto image is not the Lambert image",
              model_name[model]);
    mtl_preview_image_free(&lam);
    mtl_preview_image_free(&aut);
}

static void check_lod_switch(int model)
{
    mtl_block b;
    subsurface_ball(&b, model, "0.83,0.79,0.75", LOD_SWITCH_DMFP, "1,1,1");
    uint32_t spp = preview_scaled_spp(LOD_SPP, 4);
    mtl_preview_image lam, bss, aut, quarter;
    if (render_mode(&b, MTL_PREVIEW_SUBSURFACE_LAMBERT, spp, &lam) != 0) return;
    if (render_mode(&b, MTL_PREVIEW_SUBSURFACE_BSSRDF, spp, &bss) != 0) return;
    if (render_mode(&b, MTL_PREVIEW_SUBSURFACE_AUTO, spp, &aut) != 0) return;
    set_param(&b, "subsurfaceDmfp", LOD_QUARTER_DMFP);
    if (render_mode(&b, MTL_PREVIEW_SUBSURFACE_BSSRDF, spp, &quarter) != 0) return;
    image_diff d = diff_of(&bss, &lam), a = diff_of(&aut, &lam), q = diff_of(&quarter, &lam);
    image_sums ls;
    sums_of(&lam, &ls);
    double share = (ls.aov[0] + ls.aov[1] + ls.aov[2]) / (ls.beauty[0] + ls.beauty[1] + ls.beauty[2]);
    printf("lod %-10s: the subsurface lobe is %.2f of the image's light\n", model_name[model],
           share);
    CHECK_MSG(share > 0.3, "lod %s: the lobe carries only %.2f of the image", model_name[model],
              share);
    printf("lod %-10s dmfp %s: bssrdf - lambert mean %+.4f (sigma %.4f) structure %.4f; "
           "auto - lambert mean %+.4f (sigma %.4f); dmfp %s: bssrdf - lambert %+.4f\n",
           model_name[model], LOD_SWITCH_DMFP, d.mean, d.sigma, d.structure, a.mean, a.sigma,
           LOD_QUARTER_DMFP, q.mean);
    CHECK_EQ_INT(bss.invalid_samples + aut.invalid_samples + quarter.invalid_samples, 0);
    CHECK_MSG(fabs(d.mean) <= lod_switch_mean[model] + K_LOD * d.sigma &&
                  d.structure <= lod_switch_structure[model],
              "lod %s: at the switch mean %+.4f, structure %.4f", model_name[model], d.mean,
              d.structure);
    double lo = fmin(0, d.mean) - K_LOD * a.sigma, hi = fmax(0, d.mean) + K_LOD * a.sigma;
    CHECK_MSG(a.mean >= lo && a.mean <= hi, "lod %s: auto %+.4f not between 0 and %+.4f",
              model_name[model], a.mean, d.mean);
    CHECK_MSG(fabs(q.mean) <= LOD_QUARTER_MEAN + K_LOD * q.sigma,
              "lod %s: at a quarter pixel mean %+.4f", model_name[model], q.mean);
    mtl_preview_image_free(&lam);
    mtl_preview_image_free(&bss);
    mtl_preview_image_free(&aut);
    mtl_preview_image_free(&quarter);
}

/* ------------------------------------------------------------- robust -- */

/* Every pixel of beauty and AOV finite and >= 0, no invalid path. dmfp is
 * written into the block directly: 1e6 is beyond the documented range that
 * mtl_block_set_param clamps to. */
static void check_robust(int model, float dmfp, float albedo, mtl_preview_subsurface mode)
{
    mtl_block b;
    subsurface_ball(&b, model, "0.5", "1", "1,1,1");
    b.params.subsurfaceDmfp = dmfp;
    b.params.subsurfaceColor.r = b.params.subsurfaceColor.g = b.params.subsurfaceColor.b = albedo;
    b.params.specularFaceColor.r = b.params.specularFaceColor.g = 0.04f; /* a layer above */
    b.params.specularFaceColor.b = 0.04f;
    b.params.specularEdgeColor = b.params.specularFaceColor;
    b.active_lobes = mtl_block_compute_active(&b.params);
    mtl_preview_options o = small_options(16, 4, MTL_PREVIEW_ENV_STUDIO, mode, 5);
    mtl_preview_image img;
    if (render_one(&b, &o, &img) != 0) return;
    size_t n = (size_t)16 * 16 * 3, bad = 0;
    for (size_t i = 0; i < n; i++) {
        float v = img.beauty[i], a = img.aovs[0].pixels[i];
        bad += !(isfinite(v) && v >= 0 && isfinite(a) && a >= 0);
    }
    CHECK_MSG(bad == 0 && img.invalid_samples == 0,
              "robust %s dmfp %g albedo %g mode %d: %zu bad pixels, %llu invalid paths",
              model_name[model], dmfp, albedo, (int)mode, bad,
              (unsigned long long)img.invalid_samples);
    mtl_preview_image_free(&img);
}

/* ------------------------------------------------------------ threads -- */

/* The existing contract: one seed, the same image on 1 and 2 threads. */
static void check_threads(int model)
{
    mtl_block b;
    subsurface_ball(&b, model, "0.83,0.79,0.75", "0.2", "1,0.654,0.464");
    mtl_preview_options o = small_options(24, 4, MTL_PREVIEW_ENV_STUDIO,
                                          MTL_PREVIEW_SUBSURFACE_AUTO, 21);
    mtl_preview_image one, two;
    o.threads = 1;
    if (render_one(&b, &o, &one) != 0) return;
    o.threads = 2;
    if (render_one(&b, &o, &two) != 0) return;
    size_t bytes = (size_t)24 * 24 * 3 * sizeof(float);
    CHECK_MSG(memcmp(one.beauty, two.beauty, bytes) == 0 &&
                  memcmp(one.aovs[0].pixels, two.aovs[0].pixels, bytes) == 0,
              "threads %s: 1 and 2 threads give different images", model_name[model]);
    mtl_preview_image_free(&one);
    mtl_preview_image_free(&two);
}

int main(void)
{
    for (int m = 0; m < 4; m++) {
        check_furnace(m, "0.05");
        check_furnace(m, "0.3");
    }
    for (int m = 0; m < 4; m++) {
        check_lod_below(m);
        check_lod_switch(m);
    }
    const float dmfps[] = {0, 1e-6f, 1e6f}, albedos[] = {0, 1};
    for (int m = 0; m < 4; m++) {
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 2; k++) {
                check_robust(m, dmfps[i], albedos[k], MTL_PREVIEW_SUBSURFACE_AUTO);
                check_robust(m, dmfps[i], albedos[k], MTL_PREVIEW_SUBSURFACE_BSSRDF);
            }
        check_threads(m);
    }
    return test_summary("test_preview_subsurface");
}
