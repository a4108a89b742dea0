/*
 * test_preview_furnace.c - the white furnace: an energy-conserving,
 * non-absorbing ball in a uniform white environment with no ground reflects
 * exactly the light it receives, so every pixel of the render is 1 (the ball
 * disappears) up to the noise of the estimate.
 *
 * Bounds. For each pixel and channel the renderer reports the variance of its
 * mean, sigma^2 = s^2 / n from the sample variance s^2 of its n paths.
 *   - per pixel: |value - 1| <= K_PIXEL sigma + ROUNDING. With n >= 16 the
 *     studentised error has at most t(15) tails: P(|t| > 6) = 2.4e-5, so over
 *     64 x 64 x 3 values fewer than 1 exceedance is expected; MAX_EXCEEDING
 *     allows 0.1% of them, for the heavier-than-normal tails of paths that
 *     end by Russian roulette.
 *   - the image mean: pixels are independent, so the mean error has variance
 *     sum(sigma^2) / P^2, and |mean - 1| <= K_MEAN of its deviations. This is
 *     the sharp test: at 64 spp it resolves a bias of about 1e-3.
 *   - ROUNDING absorbs float rounding in products of throughputs (a glass
 *     path can be exactly 1 in every sample, so sigma is 0).
 * The lobe AOV of each ball also sums to 1 over the ball (the AOVs split the
 * radiance between lobes), which checks the test is not vacuous: the ball is
 * there and covers much of the frame.
 *
 * check_strategies_agree (not a furnace): every BSDF option of the preview
 * renders the same image mean, within the same K_MEAN deviations.
 */
#include <math.h>
#include <stdio.h>

#include "harness.h"
#include "mtl/preview.h"
#include "preview_util.h"

#define SIZE 64
#define SPP 64
#define MIN_SPP 16
#define K_PIXEL 6.0
#define K_MEAN 5.0
#define ROUNDING 1e-5
#define MAX_EXCEEDING 0.001
/* The ball covers about 40% of the frame; require at least this much. */
#define MIN_BALL_FRACTION 0.25

typedef struct furnace_stats {
    double mean_error, mean_sigma; /* image mean - 1 and its standard deviation */
    size_t exceeding, values;      /* values beyond K_PIXEL sigma, and all values */
    double worst_z;
} furnace_stats;

static void furnace_statistics(const mtl_preview_image *img, furnace_stats *st)
{
    size_t n = (size_t)img->width * img->height * 3;
    double sum = 0, var_sum = 0;
    st->exceeding = 0, st->values = n, st->worst_z = 0;
    for (size_t i = 0; i < n; i++) {
        double d = img->beauty[i] - 1.0, sigma = sqrt(img->variance[i]);
        sum += d, var_sum += img->variance[i];
        if (fabs(d) > K_PIXEL * sigma + ROUNDING) st->exceeding++;
        double z = fabs(d) / (sigma + ROUNDING);
        if (z > st->worst_z) st->worst_z = z;
    }
    st->mean_error = sum / n;
    st->mean_sigma = sqrt(var_sum) / n;
}

/* Fraction of pixels where the lobe AOV is within 10% of 1 (the ball). */
static double ball_fraction(const mtl_preview_image *img)
{
    size_t n = (size_t)img->width * img->height, on = 0;
    for (size_t i = 0; i < n; i++) {
        double lum = 0;
        for (uint32_t a = 0; a < img->aov_count; a++) lum += img->aovs[a].pixels[3 * i + 1];
        on += fabs(lum - 1.0) < 0.1;
    }
    return (double)on / n;
}

/* lobes: the AOV bits (1u << mtl_lobe) that together carry all the light;
 * bsdf: the ball's BSDF options (NULL: the default). */
static void check_furnace(const char *name, const mtl_block *b, uint32_t lobes, uint32_t depth,
                          const mtl_bsdf_options *bsdf)
{
    mtl_preview_options o = {0};
    if (bsdf) o.bsdf = *bsdf;
    o.width = o.height = SIZE;
    o.spp = preview_scaled_spp(SPP, MIN_SPP);
    o.env = MTL_PREVIEW_ENV_FURNACE;
    o.max_depth = depth;
    o.want_variance = 1;
    o.aov_lobes = lobes;
    o.seed = 7;
    mtl_preview_image img;
    if (render_one(b, &o, &img) != 0) return;
    furnace_stats st;
    furnace_statistics(&img, &st);
    printf("%s: %u spp, mean - 1 = %.3g (sigma %.3g), %zu of %zu beyond %g sigma, worst %.2f\n",
           name, o.spp, st.mean_error, st.mean_sigma, st.exceeding, st.values, K_PIXEL,
           st.worst_z);
    CHECK_EQ_INT(img.invalid_samples, 0);
    CHECK_MSG(fabs(st.mean_error) <= K_MEAN * st.mean_sigma + ROUNDING,
              "%s: image mean - 1 = %.3g, beyond %g x sigma %.3g", name, st.mean_error, K_MEAN,
              st.mean_sigma);
    CHECK_MSG(st.exceeding <= MAX_EXCEEDING * st.values,
              "%s: %zu of %zu values beyond %g sigma of 1 (worst %.2f sigma)", name,
              st.exceeding, st.values, K_PIXEL, st.worst_z);
    double frac = ball_fraction(&img);
    CHECK_MSG(frac >= MIN_BALL_FRACTION, "%s: the lobe AOVs sum to 1 on only %.1f%% of the frame",
              name, 100 * frac);
    mtl_preview_image_free(&img);
}

/* Mean of a render's beauty image and the standard deviation of that mean. */
static void image_mean(const mtl_preview_image *img, double *mean, double *sigma)
{
    size_t n = (size_t)img->width * img->height * 3;
    double sum = 0, var = 0;
    for (size_t i = 0; i < n; i++) sum += img->beauty[i], var += img->variance[i];
    *mean = sum / n;
    *sigma = sqrt(var) / n;
}

/* Every lobe-selection strategy, with and without one-sample MIS
 * (mtl_preview_options.bsdf), is an unbiased estimator of the same image:
 * a Lambert under a rough specular (lobes that overlap in direction, so the
 * strategies really differ) in the studio light has the same image mean
 * under each, within K_MEAN combined deviations. Without MIS, the
 * light-sampling weight of a BSDF-sampled ray that escapes must use the
 * mixture pdf; with the chosen lobe's pdf the no-MIS images are biased. */
static void check_strategies_agree(void)
{
    mtl_block b;
    mtl_block_init(&b);
    set_param(&b, "diffuseColor", "0.6,0.3,0.1");
    set_param(&b, "specularFaceColor", "0.3");
    set_param(&b, "specularEdgeColor", "1");
    set_param(&b, "specularRoughness", "0.4");
    const mtl_lobe_selection sel[] = {MTL_SELECT_FRESNEL, MTL_SELECT_ALBEDO, MTL_SELECT_UNIFORM};
    const char *sel_name[] = {"fresnel", "albedo", "uniform"};
    double ref_mean = 0, ref_sigma = 0;
    for (int i = 0; i < 3; i++)
        for (int no_mis = 0; no_mis < 2; no_mis++) {
            mtl_preview_options o = {0};
            o.width = o.height = SIZE;
            o.spp = preview_scaled_spp(SPP, MIN_SPP);
            o.want_variance = 1;
            o.seed = 11 + 2 * i + no_mis;
            o.bsdf.selection = sel[i];
            o.bsdf.no_mis = no_mis;
            mtl_preview_image img;
            if (render_one(&b, &o, &img) != 0) return;
            double mean, sigma;
            image_mean(&img, &mean, &sigma);
            CHECK_EQ_INT(img.invalid_samples, 0);
            mtl_preview_image_free(&img);
            if (i == 0 && !no_mis) {
                ref_mean = mean, ref_sigma = sigma;
                printf("strategies: fresnel + MIS image mean %.5f (sigma %.2g)\n", mean, sigma);
                continue;
            }
            double z = fabs(mean - ref_mean) / sqrt(sigma * sigma + ref_sigma * ref_sigma);
            printf("strategies: %s%s image mean %.5f (sigma %.2g), %.2f sigma from the first\n",
                   sel_name[i], no_mis ? ", no MIS" : " + MIS", mean, sigma, z);
            CHECK_MSG(z <= K_MEAN, "%s%s: image mean %.5f is %.1f sigma from %.5f", sel_name[i],
                      no_mis ? " no MIS" : " MIS", mean, z, ref_mean);
        }
}

int main(void)
{
    mtl_block lambert, glass;
    white_lambert(&lambert);
    white_glass(&glass);
    check_furnace("white Lambert", &lambert, 1u << MTL_LOBE_DIFFUSE, 0, NULL);
    /* Light inside a glass sphere reflects internally with Fresnel ~ 4% per
     * hit; 64 events leave nothing measurable behind (Russian roulette keeps
     * the estimate unbiased after the third). */
    check_furnace("white glass", &glass, 1u << MTL_LOBE_GLASS, 64, NULL);
    check_strategies_agree();
    return test_summary("test_preview_furnace");
}
