/*
 * test_envmap.c - the preview's environment light: the pdf integrates to 1,
 * samples follow the pdf (chi-square over the map's pixels), sample agrees
 * with eval and pdf, the furnace is exact, the studio is a plausible studio,
 * rotation turns the map, and bad maps are refused with the file's name.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "envmap.h"
#include "harness.h"
#include "image_io.h"

#define PI_D 3.14159265358979323846

static char folder[256];

static const char *in_folder(const char *name)
{
    static char path[520];
    snprintf(path, sizeof path, "%.255s/%.255s", folder, name);
    return path;
}

/* xorshift64*: deterministic uniform floats in [0, 1). */
static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static float random_float(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (float)((rng_state * 0x2545f4914f6cdd1dull) >> 40) / 16777216.0f;
}

/* Fewer samples under a sanitizer, so that the test stays quick. */
static int sample_scale(void)
{
    const char *asan = getenv("ASAN_OPTIONS");
    return asan && *asan ? 4 : 1;
}

/* The direction at lat-long (u, v) of an unrotated map (envmap.h). */
static mtl_vec3 direction(double u, double v)
{
    double theta = PI_D * v, phi = 2.0 * PI_D * u;
    mtl_vec3 d = {(float)(sin(theta) * cos(phi)), (float)cos(theta),
                  (float)(-sin(theta) * sin(phi))};
    return d;
}

/* The pixel (of a width x height map, unrotated) that direction w falls in. */
static size_t pixel_of(mtl_vec3 w, uint32_t width, uint32_t height)
{
    double theta = atan2(sqrt((double)w.x * w.x + (double)w.z * w.z), w.y);
    double u = atan2(-w.z, w.x) / (2.0 * PI_D);
    u -= floor(u);
    uint32_t i = (uint32_t)(u * width), j = (uint32_t)(theta / PI_D * height);
    i = i < width ? i : width - 1;
    j = j < height ? j : height - 1;
    return (size_t)j * width + i;
}

/* Probability of each pixel: the pdf times sin(theta) at the pixel's centre
 * times its (theta, phi) area, which is exact for a density piecewise
 * constant in (u, v). Returns the sum (the integral of the pdf). */
static double pixel_probabilities(const envmap *e, uint32_t width, uint32_t height,
                                  double *prob)
{
    double total = 0.0, cell = (PI_D / height) * (2.0 * PI_D / width);
    for (uint32_t j = 0; j < height; j++) {
        for (uint32_t i = 0; i < width; i++) {
            double v = (j + 0.5) / height;
            double p = envmap_pdf(e, direction((i + 0.5) / width, v)) * sin(PI_D * v) * cell;
            prob[(size_t)j * width + i] = p;
            total += p;
        }
    }
    return total;
}

/* The integral of the pdf over the sphere by a midpoint rule on n_theta x
 * 2 n_theta cells. When the cells nest inside the map's pixels the rule is
 * exact up to rounding (pdf sin(theta) is constant over a pixel); when not,
 * cells that straddle pixel edges add an error of the order of 1 / cells per
 * pixel. */
static double pdf_integral(const envmap *e, int n_theta)
{
    double sum = 0.0, d_theta = PI_D / n_theta, d_phi = PI_D / n_theta;
    for (int j = 0; j < n_theta; j++) {
        double theta = (j + 0.5) * d_theta;
        for (int i = 0; i < 2 * n_theta; i++) {
            double phi = (i + 0.5) * d_phi;
            sum += envmap_pdf(e, direction(phi / (2.0 * PI_D), theta / PI_D)) * sin(theta);
        }
    }
    return sum * d_theta * d_phi;
}

/* Draw `count` samples: each has pdf > 0, value and pdf equal to eval and pdf
 * of its direction bit for bit, and a unit direction. Bins them by pixel. */
static void draw_samples(const envmap *e, uint32_t width, uint32_t height, int count,
                         double *hist)
{
    int mismatches = 0, zero_pdf = 0, not_unit = 0;
    for (int s = 0; s < count; s++) {
        mtl_vec3 w;
        float pdf;
        mtl_rgb value = envmap_sample(e, random_float(), random_float(), &w, &pdf);
        if (!(pdf > 0.0f)) {
            zero_pdf++;
            continue;
        }
        mtl_rgb eval = envmap_eval(e, w);
        if (memcmp(&eval, &value, sizeof eval) != 0 || envmap_pdf(e, w) != pdf)
            mismatches++;
        if (fabs(w.x * w.x + w.y * w.y + w.z * w.z - 1.0) > 1e-5)
            not_unit++;
        hist[pixel_of(w, width, height)] += 1.0;
    }
    CHECK_EQ_INT(mismatches, 0);
    CHECK_MSG(zero_pdf <= count / 100000, "%d of %d samples had pdf 0", zero_pdf, count);
    CHECK_EQ_INT(not_unit, 0);
}

/* Pearson chi-square of `hist` against `prob` over n bins; bins expecting
 * fewer than 5 samples are pooled. Checks the statistic against a bound about
 * 5 standard deviations above its mean, and that no sample landed where the
 * probability is 0. */
static void chi_square(const double *hist, const double *prob, size_t n, int count,
                       const char *what)
{
    double chi2 = 0.0, pooled_obs = 0.0, pooled_exp = 0.0, impossible = 0.0;
    int dof = -1;
    for (size_t k = 0; k < n; k++) {
        double expected = prob[k] * count;
        if (prob[k] == 0.0)
            impossible += hist[k];
        if (expected < 5.0) {
            pooled_obs += hist[k];
            pooled_exp += expected;
            continue;
        }
        chi2 += (hist[k] - expected) * (hist[k] - expected) / expected;
        dof++;
    }
    if (pooled_exp >= 5.0) {
        chi2 += (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp;
        dof++;
    }
    double bound = dof + 5.0 * sqrt(2.0 * dof);
    printf("%s: chi-square %.1f, %d degrees of freedom, bound %.1f\n", what, chi2, dof, bound);
    CHECK_MSG(dof > 10 && chi2 < bound, "%s: chi-square %g over %d dof (bound %g)", what, chi2,
              dof, bound);
    CHECK_MSG(impossible == 0.0, "%s: %g samples where the pdf is 0", what, impossible);
}

/* A 32 x 16 map: dim sky, a bright 2 x 2 spot, a black band, one pixel at the
 * top row (next to the pole). */
enum { SPOT_W = 32, SPOT_H = 16 };
static void spot_map(float *rgb)
{
    for (int j = 0; j < SPOT_H; j++) {
        for (int i = 0; i < SPOT_W; i++) {
            float *px = rgb + 3 * (j * SPOT_W + i);
            px[0] = 0.1f + 0.01f * i;
            px[1] = 0.2f;
            px[2] = 0.05f * j;
            if (j >= 11 && j <= 12)
                px[0] = px[1] = px[2] = 0.0f; /* black: never sampled */
        }
    }
    for (int j = 5; j <= 6; j++) {
        for (int i = 20; i <= 21; i++) {
            float *px = rgb + 3 * (j * SPOT_W + i);
            px[0] = 60.0f, px[1] = 50.0f, px[2] = 40.0f;
        }
    }
    rgb[3 * 3 + 1] = 30.0f; /* a bright pixel in the top row */
}

static int write_map(const char *name, uint32_t w, uint32_t h, const float *rgb)
{
    image_layer layer = {"beauty", rgb};
    mtl_error err = {""};
    int r = image_write_exr(in_folder(name), w, h, &layer, 1, &err);
    CHECK_MSG(r == 0, "writing %s: %s", name, err.message);
    return r;
}

static void test_file_map(void)
{
    static float rgb[SPOT_W * SPOT_H * 3];
    spot_map(rgb);
    if (write_map("spot.exr", SPOT_W, SPOT_H, rgb) != 0)
        return;
    envmap *e = NULL;
    mtl_error err = {""};
    CHECK_EQ_INT(envmap_create_file(in_folder("spot.exr"), 0.0f, &e, &err), 0);
    CHECK_STR(err.message, "");
    if (!e)
        return;
    /* Nearest-pixel lookup returns the stored values exactly. */
    for (int j = 0; j < SPOT_H; j++) {
        for (int i = 0; i < SPOT_W; i++) {
            mtl_rgb v = envmap_eval(e, direction((i + 0.5) / SPOT_W, (j + 0.5) / SPOT_H));
            const float *px = rgb + 3 * (j * SPOT_W + i);
            CHECK(v.r == px[0] && v.g == px[1] && v.b == px[2]);
        }
    }
    static double prob[SPOT_W * SPOT_H], hist[SPOT_W * SPOT_H];
    CHECK_NEAR(pixel_probabilities(e, SPOT_W, SPOT_H, prob), 1.0, 1e-5);
    CHECK_NEAR(pdf_integral(e, 320), 1.0, 1e-5);  /* 20 x 20 cells per pixel */
    CHECK_NEAR(pdf_integral(e, 1000), 1.0, 3e-3); /* not aligned */
    int count = 400000 / sample_scale();
    draw_samples(e, SPOT_W, SPOT_H, count, hist);
    chi_square(hist, prob, SPOT_W * SPOT_H, count, "spot map");
    /* The spot holds most of the light: it gets most of the samples. */
    double spot = hist[5 * SPOT_W + 20] + hist[5 * SPOT_W + 21] + hist[6 * SPOT_W + 20] +
                  hist[6 * SPOT_W + 21];
    CHECK(spot > 0.5 * count);
    /* Black pixels and the poles have pdf 0; the pole's value is still finite. */
    CHECK(envmap_pdf(e, direction(0.5 / SPOT_W, 11.5 / SPOT_H)) == 0.0f);
    mtl_vec3 pole = {0.0f, 1.0f, 0.0f}, zero = {0.0f, 0.0f, 0.0f};
    CHECK(envmap_pdf(e, pole) == 0.0f);
    CHECK(isfinite(envmap_eval(e, pole).r));
    CHECK(envmap_eval(e, zero).r == 0.0f && envmap_pdf(e, zero) == 0.0f);
    /* Out-of-range sample numbers are clamped, not trusted. */
    mtl_vec3 w;
    float pdf;
    mtl_rgb v = envmap_sample(e, 1.0f, -3.0f, &w, &pdf);
    CHECK(isfinite(v.r) && isfinite(pdf));
    v = envmap_sample(e, NAN, 1.5f, &w, &pdf);
    CHECK(isfinite(v.r) && isfinite(pdf));
    envmap_destroy(&e);
    CHECK(e == NULL);
    envmap_destroy(&e);
}

/* A rotation of 90 degrees turns the map about +y: what the unrotated map
 * shows at azimuth phi, the rotated one shows at phi + 90 degrees. */
static void test_rotation(void)
{
    envmap *plain = NULL, *turned = NULL;
    mtl_error err = {""};
    CHECK_EQ_INT(envmap_create_file(in_folder("spot.exr"), 0.0f, &plain, &err), 0);
    CHECK_EQ_INT(envmap_create_file(in_folder("spot.exr"), 90.0f, &turned, &err), 0);
    if (!plain || !turned)
        goto done;
    for (int j = 0; j < SPOT_H; j++) {
        for (int i = 0; i < SPOT_W; i++) {
            double u = (i + 0.5) / SPOT_W, v = (j + 0.5) / SPOT_H;
            mtl_rgb a = envmap_eval(plain, direction(u, v));
            mtl_rgb b = envmap_eval(turned, direction(u + 0.25, v));
            CHECK(a.r == b.r && a.g == b.g && a.b == b.b);
            CHECK_NEAR(envmap_pdf(plain, direction(u, v)), envmap_pdf(turned, direction(u + 0.25, v)),
                       1e-5 * envmap_pdf(plain, direction(u, v)));
        }
    }
    CHECK_NEAR(pdf_integral(turned, 320), 1.0, 1e-5);
    int count = 20000, mismatches = 0, sampled = 0;
    for (int s = 0; s < count; s++) {
        mtl_vec3 w;
        float pdf;
        mtl_rgb value = envmap_sample(turned, random_float(), random_float(), &w, &pdf);
        mtl_rgb eval = envmap_eval(turned, w);
        if (pdf > 0.0f && (memcmp(&eval, &value, sizeof eval) != 0 || envmap_pdf(turned, w) != pdf))
            mismatches++;
        sampled += pdf > 0.0f;
    }
    CHECK_EQ_INT(mismatches, 0);
    CHECK(sampled > count - 2);
done:
    envmap_destroy(&plain);
    envmap_destroy(&turned);
}

static void test_constant(void)
{
    envmap *e = NULL;
    mtl_error err = {""};
    CHECK_EQ_INT(envmap_create_constant(0.75f, &e, &err), 0);
    if (!e)
        return;
    const float uniform_pdf = (float)(1.0 / (4.0 * PI_D));
    int wrong = 0;
    double y_sum = 0.0;
    int count = 10000;
    for (int s = 0; s < count; s++) {
        mtl_vec3 d = direction(random_float(), random_float());
        mtl_rgb v = envmap_eval(e, d);
        if (v.r != 0.75f || v.g != 0.75f || v.b != 0.75f || envmap_pdf(e, d) != uniform_pdf)
            wrong++;
        mtl_vec3 w;
        float pdf;
        v = envmap_sample(e, random_float(), random_float(), &w, &pdf);
        if (v.r != 0.75f || v.g != 0.75f || v.b != 0.75f || pdf != uniform_pdf)
            wrong++;
        y_sum += w.y;
    }
    CHECK_EQ_INT(wrong, 0);
    CHECK_NEAR(y_sum / count, 0.0, 0.03); /* uniform over the sphere: mean height 0 */
    mtl_vec3 pole = {0.0f, -1.0f, 0.0f};
    CHECK(envmap_pdf(e, pole) == uniform_pdf && envmap_eval(e, pole).g == 0.75f);
    CHECK_NEAR(pdf_integral(e, 100), 1.0, 1e-4); /* midpoint error of sin: 4e-5 */
    envmap_destroy(&e);
    CHECK_EQ_INT(envmap_create_constant(-1.0f, &e, &err), -1);
    CHECK(e == NULL && strstr(err.message, "-1") != NULL);
    CHECK_EQ_INT(envmap_create_constant(NAN, &e, &err), -1);
    CHECK_EQ_INT(envmap_create_constant(INFINITY, &e, &err), -1);
    CHECK_EQ_INT(envmap_create_constant(0.0f, &e, &err), 0); /* black furnace is fine */
    envmap_destroy(&e);
}

/* A map that is black everywhere is sampled uniformly, value 0. */
static void test_black_map(void)
{
    static float rgb[8 * 4 * 3];
    if (write_map("black.exr", 8, 4, rgb) != 0)
        return;
    envmap *e = NULL;
    mtl_error err = {""};
    CHECK_EQ_INT(envmap_create_file(in_folder("black.exr"), 0.0f, &e, &err), 0);
    if (!e)
        return;
    mtl_vec3 w;
    float pdf;
    mtl_rgb v = envmap_sample(e, 0.3f, 0.6f, &w, &pdf);
    CHECK(v.r == 0.0f && v.g == 0.0f && v.b == 0.0f);
    CHECK(pdf == (float)(1.0 / (4.0 * PI_D)));
    CHECK_NEAR(pdf_integral(e, 100), 1.0, 1e-4); /* midpoint error of sin: 4e-5 */
    envmap_destroy(&e);
}

static void test_studio(void)
{
    envmap *e = NULL, *again = NULL;
    mtl_error err = {""};
    CHECK_EQ_INT(envmap_create_studio(&e, &err), 0);
    CHECK_EQ_INT(envmap_create_studio(&again, &err), 0);
    if (!e || !again)
        goto done;
    enum { W = 512, H = 256 };
    static double prob[W * H], hist[W * H];
    double max = 0.0, sum = 0.0, area = 0.0, up = 0.0, down = 0.0;
    int bad = 0, differ = 0;
    for (int j = 0; j < H; j++) {
        for (int i = 0; i < W; i++) {
            mtl_vec3 d = direction((i + 0.5) / W, (j + 0.5) / H);
            mtl_rgb v = envmap_eval(e, d), v2 = envmap_eval(again, d);
            differ += memcmp(&v, &v2, sizeof v) != 0;
            float c[3] = {v.r, v.g, v.b};
            for (int k = 0; k < 3; k++) {
                bad += !isfinite(c[k]) || c[k] < 0.0f;
                max = c[k] > max ? c[k] : max;
            }
            double s = sin(PI_D * (j + 0.5) / H), y = (v.r + v.g + v.b) / 3.0;
            sum += y * s;
            area += s;
            if (j < H / 2)
                up += y * s;
            else
                down += y * s;
        }
    }
    double mean = sum / area;
    printf("studio: mean radiance %.3f, max %.2f\n", mean, max);
    CHECK_EQ_INT(bad, 0);
    CHECK_EQ_INT(differ, 0); /* deterministic */
    CHECK(max > 10.0 * mean);
    CHECK(max >= 5.0 && max <= 25.0);
    CHECK(mean > 0.05 && mean < 2.0);
    CHECK(up > 2.0 * down); /* the light comes from above */
    /* Key light above, in front (+z) and to the left (-x). */
    mtl_vec3 key = {-0.54f, 0.64f, 0.54f};
    CHECK(envmap_eval(e, key).r > 5.0f);
    CHECK_NEAR(pixel_probabilities(e, W, H, prob), 1.0, 1e-4);
    int count = 1000000 / sample_scale();
    draw_samples(e, W, H, count, hist);
    /* Chi-square over 16 x 16 pixel blocks: enough samples in each bin. */
    enum { BW = W / 16, BH = H / 16 };
    static double block_prob[BW * BH], block_hist[BW * BH];
    for (int j = 0; j < H; j++) {
        for (int i = 0; i < W; i++) {
            block_prob[(j / 16) * BW + i / 16] += prob[j * W + i];
            block_hist[(j / 16) * BW + i / 16] += hist[j * W + i];
        }
    }
    chi_square(block_hist, block_prob, BW * BH, count, "studio");
done:
    envmap_destroy(&e);
    envmap_destroy(&again);
}

/* The built-in sky: finite, deterministic, a sun far brighter than the sky
 * where it is said to be, blue above, dark below, and sampled as its pixels
 * say (chi-square over 16 x 16 blocks). */
static void test_sky(void)
{
    envmap *e = NULL, *again = NULL;
    mtl_error err = {""};
    CHECK_EQ_INT(envmap_create_sky(&e, &err), 0);
    CHECK_EQ_INT(envmap_create_sky(&again, &err), 0);
    if (!e || !again)
        goto done;
    enum { W = 512, H = 256 };
    static double prob[W * H], hist[W * H];
    int bad = 0, differ = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            mtl_vec3 d = direction((i + 0.5) / W, (j + 0.5) / H);
            mtl_rgb v = envmap_eval(e, d), v2 = envmap_eval(again, d);
            differ += memcmp(&v, &v2, sizeof v) != 0;
            bad += !(isfinite(v.r) && isfinite(v.g) && isfinite(v.b) && v.r >= 0 && v.g >= 0 &&
                     v.b >= 0);
        }
    CHECK_EQ_INT(bad, 0);
    CHECK_EQ_INT(differ, 0);
    double el = 35 * PI_D / 180, phi = 215 * PI_D / 180;
    mtl_vec3 sun = {(float)(cos(el) * cos(phi)), (float)sin(el), (float)(-cos(el) * sin(phi))};
    mtl_vec3 zenith = {0, 1, 0}, nadir = {0, -1, 0};
    mtl_rgb s = envmap_eval(e, sun), z = envmap_eval(e, zenith), n = envmap_eval(e, nadir);
    printf("sky: sun %.1f, zenith (%.2f, %.2f, %.2f), nadir %.3f\n", s.r, z.r, z.g, z.b, n.r);
    CHECK(s.r > 100 * z.b);
    CHECK(z.b > 2 * z.r);
    CHECK(n.g < 0.1f);
    CHECK_NEAR(pixel_probabilities(e, W, H, prob), 1.0, 1e-4);
    int count = 1000000 / sample_scale();
    draw_samples(e, W, H, count, hist);
    enum { BW = W / 16, BH = H / 16 };
    static double block_prob[BW * BH], block_hist[BW * BH];
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            block_prob[(j / 16) * BW + i / 16] += prob[j * W + i];
            block_hist[(j / 16) * BW + i / 16] += hist[j * W + i];
        }
    chi_square(block_hist, block_prob, BW * BH, count, "sky");
done:
    envmap_destroy(&e);
    envmap_destroy(&again);
}

/* Unreadable, garbage, non-finite and negative maps are refused by name. */
static void test_bad_files(void)
{
    envmap *e = NULL;
    mtl_error err = {""};
    CHECK_EQ_INT(envmap_create_file(in_folder("no-such-map.exr"), 0.0f, &e, &err), -1);
    CHECK(e == NULL && strstr(err.message, "no-such-map.exr") != NULL);
    FILE *f = fopen(in_folder("garbage.hdr"), "wb");
    if (f) {
        fputs("#?RADIANCE\nnot really\n", f);
        fclose(f);
    }
    CHECK_EQ_INT(envmap_create_file(in_folder("garbage.hdr"), 0.0f, &e, &err), -1);
    CHECK(e == NULL && strstr(err.message, "garbage.hdr") != NULL);
    const float poison[3] = {NAN, INFINITY, -0.5f};
    const char *names[3] = {"nan.exr", "inf.exr", "negative.exr"};
    for (int k = 0; k < 3; k++) {
        float rgb[4 * 2 * 3];
        for (int i = 0; i < 4 * 2 * 3; i++)
            rgb[i] = 1.0f;
        rgb[3 * 5 + 1] = poison[k]; /* pixel (1, 1), green */
        if (write_map(names[k], 4, 2, rgb) != 0)
            continue;
        err.message[0] = '\0';
        CHECK_EQ_INT(envmap_create_file(in_folder(names[k]), 0.0f, &e, &err), -1);
        CHECK_MSG(e == NULL && strstr(err.message, names[k]) && strstr(err.message, "(1, 1)"),
                  "message: %s", err.message);
    }
    CHECK_EQ_INT(envmap_create_file(in_folder("spot.exr"), NAN, &e, &err), -1);
    CHECK(e == NULL);
    CHECK_EQ_INT(envmap_create_file(NULL, 0.0f, &e, &err), -1);
    CHECK_EQ_INT(envmap_create_file(in_folder("spot.exr"), 0.0f, NULL, &err), -1);
}

static void remove_folder(void)
{
    const char *names[] = {"spot.exr", "black.exr", "garbage.hdr", "nan.exr", "inf.exr",
                           "negative.exr"};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++)
        remove(in_folder(names[k]));
    rmdir(folder);
}

int main(void)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(folder, sizeof folder, "%s/mtl_envmap_XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(folder)) {
        perror("mkdtemp");
        return 1;
    }
    test_file_map();
    test_rotation();
    test_constant();
    test_black_map();
    test_studio();
    test_sky();
    test_bad_files();
    remove_folder();
    return test_summary("test_envmap");
}
