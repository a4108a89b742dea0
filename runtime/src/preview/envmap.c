/*
 * envmap.c - environment lights for the preview: lat-long image files, the
 * built-in procedural studio and the white furnace, importance-sampled by
 * luminance.
 *
 * Sampling follows pbrt-v3 sec. 14.2.4 ("Infinite area lights"): the weight
 * of pixel (i, j) is its Rec.709 luminance times sin(theta) at the centre of
 * row j; a marginal CDF over rows and one conditional CDF per row give a
 * piecewise-constant density p(u, v) on [0, 1)^2, and the map (u, v) ->
 * direction has the Jacobian 2 pi^2 sin(theta), so the solid-angle pdf is
 * p(u, v) / (2 pi^2 sin(theta)) (pbrt-v3 eq. 14.9).
 *
 * Choices:
 * - envmap_eval looks up the nearest pixel (no bilinear filter): radiance is
 *   then constant over exactly the cells the pdf is constant over, so MIS
 *   weights and radiance / pdf ratios see one and the same function.
 * - Black pixels keep weight exactly 0: they are never sampled and their pdf
 *   is 0. Since luminance weights are all positive and pixels are refused when
 *   negative, a pixel has luminance 0 only when its radiance is 0, so no light
 *   is lost (no floor is needed for an unbiased estimate).
 * - A map that is black everywhere, and the constant map, sample uniformly
 *   over the sphere with pdf exactly 1 / (4 pi), so furnace tests are exact.
 * - envmap_sample computes the value and pdf it returns from the direction
 *   with envmap_eval and envmap_pdf, so the three agree to the bit.
 */
#include "envmap.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "image_io.h"

#define PI_D 3.14159265358979323846
#define UNIFORM_SPHERE_PDF ((float)(1.0 / (4.0 * PI_D)))

/* Below this sin(theta) a direction counts as a pole, where the lat-long
 * Jacobian 2 pi^2 sin(theta) vanishes and the solid-angle pdf is undefined:
 * envmap_pdf returns 0 there. A row of the largest map image_read accepts
 * (16384 rows) spans 1.9e-4 rad, far more than this. */
#define POLE_SIN_MIN 1e-6f

/* The largest float below 1, to keep sample coordinates in [0, 1). */
#define ONE_MINUS_EPSILON 0x1.fffffep-1f

/* Rec.709 / lin_rec709 luminance weights (ITU-R BT.709, Y row). */
#define LUMA_R 0.2126f
#define LUMA_G 0.7152f
#define LUMA_B 0.0722f

#define STUDIO_WIDTH 512
#define STUDIO_HEIGHT 256

struct envmap {
    uint32_t width, height;
    float *pixels;          /* width * height RGB, row 0 at theta = 0 (+y) */
    float *row_sin;         /* sin(theta) at the centre of each row */
    float *conditional_cdf; /* height rows of width + 1 entries, 0 ... 1 */
    float *marginal_cdf;    /* height + 1 entries, 0 ... 1 */
    double weight_mean;     /* mean pixel weight (luminance * row_sin) */
    int uniform;            /* sample the sphere uniformly (constant or black map) */
    double rotation_turns;  /* rotation about +y, in turns, in [0, 1) */
};

static float luminance(const float *rgb)
{
    return LUMA_R * rgb[0] + LUMA_G * rgb[1] + LUMA_B * rgb[2];
}

static float clamp_unit(float u)
{
    if (!(u > 0.0f))
        return 0.0f;
    return u < ONE_MINUS_EPSILON ? u : ONE_MINUS_EPSILON;
}

/* Fill cdf[0..n] with the normalised running sum of weights[0..n-1] (sum is
 * their total); a zero total gives the uniform CDF. */
static void fill_cdf(float *cdf, const double *weights, uint32_t n, double sum)
{
    double running = 0.0;
    cdf[0] = 0.0f;
    for (uint32_t k = 0; k < n; k++) {
        running += weights[k];
        cdf[k + 1] = sum > 0.0 ? (float)(running / sum) : (float)(k + 1) / (float)n;
    }
    cdf[n] = 1.0f;
}

/* Build row_sin and the CDFs from the pixels; sets weight_mean and, for a map
 * with no light at all, uniform. Returns 0, or -1 when out of memory. */
static int build_distribution(envmap *e)
{
    uint32_t w = e->width, h = e->height;
    e->row_sin = malloc(sizeof(float) * h);
    e->conditional_cdf = malloc(sizeof(float) * (size_t)(w + 1) * h);
    e->marginal_cdf = malloc(sizeof(float) * (size_t)(h + 1));
    double *weights = malloc(sizeof(double) * (w > h ? w : h));
    double *row_sums = malloc(sizeof(double) * h);
    int ok = e->row_sin && e->conditional_cdf && e->marginal_cdf && weights && row_sums;
    double total = 0.0;
    for (uint32_t j = 0; ok && j < h; j++) {
        e->row_sin[j] = (float)sin(PI_D * (j + 0.5) / h);
        double sum = 0.0;
        for (uint32_t i = 0; i < w; i++) {
            weights[i] = (double)luminance(e->pixels + 3 * ((size_t)j * w + i)) * e->row_sin[j];
            sum += weights[i];
        }
        fill_cdf(e->conditional_cdf + (size_t)j * (w + 1), weights, w, sum);
        row_sums[j] = sum;
        total += sum;
    }
    if (ok)
        fill_cdf(e->marginal_cdf, row_sums, h, total);
    e->weight_mean = total / ((double)w * h);
    e->uniform = !(total > 0.0);
    free(weights);
    free(row_sums);
    return ok ? 0 : -1;
}

/* Free an envmap and set *e to NULL; a NULL e or *e does nothing. */
void envmap_destroy(envmap **e)
{
    if (!e || !*e)
        return;
    free((*e)->pixels);
    free((*e)->row_sin);
    free((*e)->conditional_cdf);
    free((*e)->marginal_cdf);
    free(*e);
    *e = NULL;
}

/* Wrap `pixels` (malloc'd, owned from here on, freed on failure) in a new
 * envmap with its sampling distribution. */
static int make_envmap(float *pixels, uint32_t width, uint32_t height, double rotation_deg,
                       const char *what, envmap **out, mtl_error *err)
{
    envmap *e = calloc(1, sizeof *e);
    if (!e) {
        free(pixels);
        return mtl_error_set(err, "out of memory making the environment %s", what);
    }
    e->width = width;
    e->height = height;
    e->pixels = pixels;
    double turns = fmod(rotation_deg / 360.0, 1.0);
    e->rotation_turns = turns < 0.0 ? turns + 1.0 : turns;
    if (build_distribution(e) != 0) {
        envmap_destroy(&e);
        return mtl_error_set(err, "out of memory making the environment %s", what);
    }
    *out = e;
    return 0;
}

/* Refuse non-finite or negative pixels, naming the first one. */
static int check_pixels(const char *path, const image_rgb *img, mtl_error *err)
{
    size_t count = (size_t)img->width * img->height * 3;
    for (size_t k = 0; k < count; k++) {
        float v = img->pixels[k];
        if (isfinite(v) && v >= 0.0f)
            continue;
        size_t pixel = k / 3;
        return mtl_error_set(err,
                             "environment map '%s': pixel (%zu, %zu) channel %zu is %g; "
                             "radiance must be finite and not negative",
                             path, pixel % img->width, pixel / img->width, k % 3, (double)v);
    }
    return 0;
}

/* Load a lat-long map; see envmap.h. */
int envmap_create_file(const char *path, float rotation, envmap **out, mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "envmap_create_file needs somewhere to put the map");
    *out = NULL;
    if (!path)
        return mtl_error_set(err, "envmap_create_file got no file name");
    if (!isfinite(rotation))
        return mtl_error_set(err, "environment map '%s': rotation %g is not finite", path,
                             (double)rotation);
    image_rgb img;
    if (image_read(path, &img, err) != 0)
        return -1;
    int refused = img.width == 0 || img.height == 0
                      ? mtl_error_set(err, "environment map '%s' is empty", path)
                      : check_pixels(path, &img, err);
    if (refused != 0) {
        image_free(&img);
        return -1;
    }
    return make_envmap(img.pixels, img.width, img.height, rotation, "map", out, err);
}

/* The direction of lat-long coordinates (u, v) of the map, unrotated. */
static mtl_vec3 map_direction(double u, double v)
{
    double theta = PI_D * v, phi = 2.0 * PI_D * u;
    mtl_vec3 d = {(float)(sin(theta) * cos(phi)), (float)cos(theta),
                  (float)(-sin(theta) * sin(phi))};
    return d;
}

/* A soft rectangular light box: a lit rectangle in the plane tangent to the
 * unit sphere at its centre, seen from the origin (a planar softbox). */
typedef struct softbox {
    float azimuth_deg;   /* phi of the centre, the map's convention (+z is 270) */
    float elevation_deg; /* of the centre above the horizon */
    float half_width;    /* half extents in the tangent plane at unit distance */
    float half_height;
    float softness;      /* width of the edge falloff, same units */
    float radiance[3];
} softbox;

/* The studio's boxes, for a camera on +z looking toward -z ("front" is +z,
 * "left" is -x). Radiances are scene-linear, roughly photographic ratios. */
static const softbox studio_boxes[] = {
    {225.0f, 40.0f, 0.32f, 0.24f, 0.10f, {16.0f, 15.2f, 14.0f}}, /* key: above front left */
    {320.0f, 12.0f, 0.55f, 0.40f, 0.20f, {5.0f, 5.1f, 5.4f}},    /* fill: front right, low */
    {90.0f, 50.0f, 0.60f, 0.10f, 0.06f, {10.0f, 10.0f, 10.0f}},  /* rim: a strip behind */
};

static float smoothstep(float lo, float hi, float x)
{
    float t = (x - lo) / (hi - lo);
    t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
    return t * t * (3.0f - 2.0f * t);
}

/* How much of direction d lies inside box b: 1 inside, 0 outside, smooth over
 * the box's softness across each edge. */
static float softbox_coverage(const softbox *b, mtl_vec3 d)
{
    double phi = b->azimuth_deg * PI_D / 180.0, el = b->elevation_deg * PI_D / 180.0;
    double cx = cos(el) * cos(phi), cy = sin(el), cz = -cos(el) * sin(phi);
    double facing = d.x * cx + d.y * cy + d.z * cz;
    if (facing <= 0.0)
        return 0.0f;
    /* Tangents: along increasing azimuth and increasing elevation. */
    double a = (d.x * -sin(phi) + d.z * -cos(phi)) / facing;
    double b2 = (d.x * -sin(el) * cos(phi) + d.y * cos(el) + d.z * sin(el) * sin(phi)) / facing;
    float s = b->softness * 0.5f;
    return (1.0f - smoothstep(b->half_width - s, b->half_width + s, (float)fabs(a))) *
           (1.0f - smoothstep(b->half_height - s, b->half_height + s, (float)fabs(b2)));
}

/* The studio's background: a grey sky from 0.12 at the horizon to 0.28 at the
 * zenith, a floor from 0.05 at the horizon to 0.035 straight down, blended
 * across the horizon over +-2 degrees. */
static float studio_background(mtl_vec3 d)
{
    float elevation = (float)(asin(d.y < -1.0f ? -1.0 : (d.y > 1.0f ? 1.0 : d.y)) * 180.0 / PI_D);
    float sky = 0.12f + 0.16f * (elevation > 0.0f ? elevation / 90.0f : 0.0f);
    float floor_bounce = 0.05f - 0.015f * (elevation < 0.0f ? -elevation / 90.0f : 0.0f);
    float h = smoothstep(-2.0f, 2.0f, elevation);
    return floor_bounce + h * (sky - floor_bounce);
}

/* Fill the studio's pixels, each evaluated at its centre. */
static void paint_studio(float *pixels)
{
    size_t box_count = sizeof studio_boxes / sizeof studio_boxes[0];
    for (uint32_t j = 0; j < STUDIO_HEIGHT; j++) {
        for (uint32_t i = 0; i < STUDIO_WIDTH; i++) {
            mtl_vec3 d = map_direction((i + 0.5) / STUDIO_WIDTH, (j + 0.5) / STUDIO_HEIGHT);
            float *px = pixels + 3 * ((size_t)j * STUDIO_WIDTH + i);
            float grey = studio_background(d);
            px[0] = px[1] = px[2] = grey;
            for (size_t k = 0; k < box_count; k++) {
                float c = softbox_coverage(&studio_boxes[k], d);
                for (int ch = 0; ch < 3; ch++)
                    px[ch] += c * (studio_boxes[k].radiance[ch] - grey);
            }
        }
    }
}

/* The built-in studio; see envmap.h. Deterministic: a pure function of the
 * pixel centres. */
int envmap_create_studio(envmap **out, mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "envmap_create_studio needs somewhere to put the map");
    *out = NULL;
    float *pixels = malloc(sizeof(float) * 3 * STUDIO_WIDTH * STUDIO_HEIGHT);
    if (!pixels)
        return mtl_error_set(err, "out of memory making the studio environment");
    paint_studio(pixels);
    return make_envmap(pixels, STUDIO_WIDTH, STUDIO_HEIGHT, 0.0, "studio", out, err);
}

/* The sky: an exterior daylight. A blue sky that pales toward the horizon,
 * a warm sun disc of SUN_RADIUS_DEG at SUN_AZIMUTH_DEG / SUN_ELEVATION_DEG
 * (front left and above, like the studio's key), and a dark earth below the
 * horizon. Radiances are scene-linear with roughly a clear day's ratio of sun
 * to sky irradiance (about 1.5 : 1 on a surface facing the sun). */
#define SUN_AZIMUTH_DEG 215.0
#define SUN_ELEVATION_DEG 35.0
#define SUN_RADIUS_DEG 2.5
static const float sun_radiance[3] = {420.0f, 390.0f, 340.0f};

static void sky_pixel(mtl_vec3 d, float *px)
{
    double phi = SUN_AZIMUTH_DEG * PI_D / 180.0, el = SUN_ELEVATION_DEG * PI_D / 180.0;
    double sx = cos(el) * cos(phi), sy = sin(el), sz = -cos(el) * sin(phi);
    double to_sun = d.x * sx + d.y * sy + d.z * sz;
    float elevation = (float)(asin(d.y < -1.0f ? -1.0 : (d.y > 1.0f ? 1.0 : d.y)) * 180.0 / PI_D);
    float up = elevation > 0.0f ? elevation / 90.0f : 0.0f;
    float h = smoothstep(-1.0f, 1.0f, elevation);
    static const float zenith[3] = {0.18f, 0.32f, 0.75f}, horizon[3] = {0.65f, 0.72f, 0.80f};
    static const float earth[3] = {0.06f, 0.05f, 0.035f};
    float k = sqrtf(up);
    for (int c = 0; c < 3; c++) {
        float sky = horizon[c] + k * (zenith[c] - horizon[c]);
        px[c] = earth[c] + h * (sky - earth[c]);
    }
    if (to_sun > cos(SUN_RADIUS_DEG * PI_D / 180.0))
        for (int c = 0; c < 3; c++) px[c] = sun_radiance[c];
}

/* The built-in sky; see envmap.h. Deterministic, like the studio. */
int envmap_create_sky(envmap **out, mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "envmap_create_sky needs somewhere to put the map");
    *out = NULL;
    float *pixels = malloc(sizeof(float) * 3 * STUDIO_WIDTH * STUDIO_HEIGHT);
    if (!pixels)
        return mtl_error_set(err, "out of memory making the sky environment");
    for (uint32_t j = 0; j < STUDIO_HEIGHT; j++)
        for (uint32_t i = 0; i < STUDIO_WIDTH; i++)
            sky_pixel(map_direction((i + 0.5) / STUDIO_WIDTH, (j + 0.5) / STUDIO_HEIGHT),
                      pixels + 3 * ((size_t)j * STUDIO_WIDTH + i));
    return make_envmap(pixels, STUDIO_WIDTH, STUDIO_HEIGHT, 0.0, "sky", out, err);
}

/* The furnace: one pixel of `value`, sampled uniformly; see envmap.h. */
int envmap_create_constant(float value, envmap **out, mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "envmap_create_constant needs somewhere to put the map");
    *out = NULL;
    if (!isfinite(value) || value < 0.0f)
        return mtl_error_set(err, "constant environment radiance %g must be finite and not "
                                  "negative", (double)value);
    float *pixels = malloc(sizeof(float) * 3);
    if (!pixels)
        return mtl_error_set(err, "out of memory making the constant environment");
    pixels[0] = pixels[1] = pixels[2] = value;
    if (make_envmap(pixels, 1, 1, 0.0, "constant", out, err) != 0)
        return -1;
    (*out)->uniform = 1;
    return 0;
}

/* The pixel that direction w falls in and sin(theta) of w. Returns 0 for a
 * zero or non-finite w. */
static int find_pixel(const envmap *e, mtl_vec3 w, size_t *pixel, float *sin_theta)
{
    float len = sqrtf(w.x * w.x + w.y * w.y + w.z * w.z);
    if (!(len > 0.0f) || !isfinite(len))
        return 0;
    float horizontal = sqrtf(w.x * w.x + w.z * w.z);
    double theta = atan2(horizontal, w.y), phi = atan2(-w.z, w.x);
    double u = phi / (2.0 * PI_D) - e->rotation_turns;
    u -= floor(u);
    double v = theta / PI_D;
    uint32_t i = (uint32_t)(u * e->width), j = (uint32_t)(v * e->height);
    i = i < e->width ? i : e->width - 1;
    j = j < e->height ? j : e->height - 1;
    *pixel = (size_t)j * e->width + i;
    *sin_theta = horizontal / len;
    return 1;
}

/* Radiance from direction w, nearest pixel; see envmap.h. */
mtl_rgb envmap_eval(const envmap *e, mtl_vec3 w)
{
    mtl_rgb black = {0.0f, 0.0f, 0.0f};
    size_t pixel;
    float sin_theta;
    if (!e || !find_pixel(e, w, &pixel, &sin_theta))
        return black;
    const float *px = e->pixels + 3 * pixel;
    mtl_rgb value = {px[0], px[1], px[2]};
    return value;
}

/* Solid-angle pdf of envmap_sample choosing w: p(u, v) / (2 pi^2 sin theta),
 * 0 at the poles; see envmap.h. */
float envmap_pdf(const envmap *e, mtl_vec3 w)
{
    size_t pixel;
    float sin_theta;
    if (!e || !find_pixel(e, w, &pixel, &sin_theta))
        return 0.0f;
    if (e->uniform)
        return UNIFORM_SPHERE_PDF;
    if (sin_theta < POLE_SIN_MIN)
        return 0.0f;
    size_t row = pixel / e->width;
    double weight = (double)luminance(e->pixels + 3 * pixel) * e->row_sin[row];
    double p_uv = weight / e->weight_mean;
    return (float)(p_uv / (2.0 * PI_D * PI_D * sin_theta));
}

/* Invert the piecewise-constant CDF cdf[0..n] at u in [0, 1): the segment k
 * with cdf[k] <= u < cdf[k + 1] (the last such k, so never an empty one) and
 * the continuous position (k + offset) / n. */
static double invert_cdf(const float *cdf, uint32_t n, float u)
{
    uint32_t lo = 0, hi = n - 1;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo + 1) / 2;
        if (cdf[mid] <= u)
            lo = mid;
        else
            hi = mid - 1;
    }
    double width = (double)cdf[lo + 1] - cdf[lo];
    double offset = width > 0.0 ? ((double)u - cdf[lo]) / width : 0.5;
    offset = offset < 0.0 ? 0.0 : (offset < 1.0 ? offset : ONE_MINUS_EPSILON);
    return (lo + offset) / n;
}

/* Uniform direction on the sphere from (u0, u1) (Archimedes: y uniform). */
static mtl_vec3 uniform_sphere(float u0, float u1)
{
    double y = 1.0 - 2.0 * u0, r = sqrt(fmax(0.0, 1.0 - y * y)), phi = 2.0 * PI_D * u1;
    mtl_vec3 d = {(float)(r * cos(phi)), (float)y, (float)(-r * sin(phi))};
    return d;
}

/* Sample a direction by the map's luminance: u1 picks the row (marginal),
 * u0 the column in it (conditional). See envmap.h. */
mtl_rgb envmap_sample(const envmap *e, float u0, float u1, mtl_vec3 *w, float *pdf)
{
    mtl_rgb black = {0.0f, 0.0f, 0.0f};
    mtl_vec3 up = {0.0f, 1.0f, 0.0f};
    *w = up;
    *pdf = 0.0f;
    if (!e)
        return black;
    u0 = clamp_unit(u0);
    u1 = clamp_unit(u1);
    if (e->uniform) {
        *w = uniform_sphere(u0, u1);
    } else {
        double v = invert_cdf(e->marginal_cdf, e->height, u1);
        uint32_t row = (uint32_t)(v * e->height);
        row = row < e->height ? row : e->height - 1;
        double u = invert_cdf(e->conditional_cdf + (size_t)row * (e->width + 1), e->width, u0);
        *w = map_direction(u + e->rotation_turns, v);
    }
    *pdf = envmap_pdf(e, *w);
    return *pdf > 0.0f ? envmap_eval(e, *w) : black;
}
