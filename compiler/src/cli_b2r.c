/*
 * compiler/src/cli_b2r.c - `mtl b2r MAP -o OUT.tx`: the slope-moment map of
 * Bump-To-Roughness (LEAN mapping, Olano & Baker 2010, sec. 3).
 *
 * For each texel, the microfacet slopes (x, y) = (-nx / nz, -ny / nz) of the
 * map's normal, and the five moments x, y, x^2, y^2, x y (channels mean_x,
 * mean_y, xx, yy, xy; the order of runtime/src/lobes/b2r.h). The MIP levels
 * are box-filtered averages (mtl_texture_image_write_mip), so every filtered
 * lookup returns the footprint's mean of each moment, which is what LEAN
 * needs: the covariance E[s s^T] - E[s] E[s]^T of the slopes under the
 * footprint.
 *
 * MAP: 3 or more channels are a tangent-space normal map encoded (n + 1) / 2,
 * x along +s, y along +t (down the rows); 1 or 2 channels are a height map in
 * texel units, whose slopes are the central differences (periodic). Normals
 * at or below the horizon are clamped to a slope of at most 10 (as b2r.h's
 * B2R_MAX_MEAN_SLOPE) and counted in the report.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "mtl/texture.h"

#define B2R_CHANNELS 5
/* Largest |slope| stored (about 84 degrees of tilt). */
#define B2R_MAX_SLOPE 10.0f

typedef struct b2r_stats {
    double sum_x, sum_y, sum_sq;
    size_t clamped;
} b2r_stats;

/* Store the moments of slope (x, y) at texel k of out. */
static void store_moments(float x, float y, float *out, size_t k, b2r_stats *st)
{
    if (!(fabsf(x) <= B2R_MAX_SLOPE) || !(fabsf(y) <= B2R_MAX_SLOPE)) {
        x = isfinite(x) ? fmaxf(-B2R_MAX_SLOPE, fminf(B2R_MAX_SLOPE, x)) : 0;
        y = isfinite(y) ? fmaxf(-B2R_MAX_SLOPE, fminf(B2R_MAX_SLOPE, y)) : 0;
        st->clamped++;
    }
    float *m = out + k * B2R_CHANNELS;
    m[0] = x, m[1] = y, m[2] = x * x, m[3] = y * y, m[4] = x * y;
    st->sum_x += x, st->sum_y += y, st->sum_sq += (double)x * x + (double)y * y;
}

/* Slopes of a normal map (channels 0-2 encoded (n + 1) / 2). */
static void normal_slopes(const mtl_texture_image *in, float *out, b2r_stats *st)
{
    size_t count = (size_t)in->width * in->height;
    for (size_t k = 0; k < count; k++) {
        const float *p = in->pixels + k * in->channels;
        float nx = 2 * p[0] - 1, ny = 2 * p[1] - 1, nz = 2 * p[2] - 1;
        float x = nz > 0 ? -nx / nz : (nx > 0 ? -INFINITY : INFINITY);
        float y = nz > 0 ? -ny / nz : (ny > 0 ? -INFINITY : INFINITY);
        store_moments(x, y, out, k, st);
    }
}

/* Slopes of a height map in texel units: central differences, periodic. */
static void height_slopes(const mtl_texture_image *in, float *out, b2r_stats *st)
{
    unsigned w = in->width, h = in->height, c = in->channels;
    for (unsigned j = 0; j < h; j++)
        for (unsigned i = 0; i < w; i++) {
            const float *row = in->pixels + (size_t)j * w * c;
            float left = row[(size_t)((i + w - 1) % w) * c], right = row[(size_t)((i + 1) % w) * c];
            float up = in->pixels[((size_t)((j + h - 1) % h) * w + i) * c];
            float down = in->pixels[((size_t)((j + 1) % h) * w + i) * c];
            /* Surface z = H(s, t): normal (-dH/ds, -dH/dt, 1), slope = gradient. */
            store_moments(0.5f * (right - left), 0.5f * (down - up), out,
                          (size_t)j * w + i, st);
        }
}

/* `mtl b2r`: see the file comment. */
int cli_run_b2r(const cli_command *cmd, const cli_args *args)
{
    if (!args->output)
        return cli_usage_error(cmd, "b2r needs -o OUT.tx");
    mtl_error err = {{0}};
    mtl_texture_image in;
    if (mtl_texture_image_read(args->files[0], &in, &err) != 0)
        return cli_input_error("%s", err.message);
    mtl_texture_image out = {in.width, in.height, B2R_CHANNELS, NULL};
    out.pixels = malloc((size_t)in.width * in.height * B2R_CHANNELS * sizeof(float));
    if (!out.pixels) {
        mtl_texture_image_free(&in);
        return cli_input_error("out of memory for the moments of '%s'", args->files[0]);
    }
    b2r_stats st = {0, 0, 0, 0};
    int normals = in.channels >= 3;
    if (normals)
        normal_slopes(&in, out.pixels, &st);
    else
        height_slopes(&in, out.pixels, &st);
    static const char *const names[B2R_CHANNELS] = {"mean_x", "mean_y", "xx", "yy", "xy"};
    int rc = mtl_texture_image_write_mip(args->output, &out, names, &err);
    double n = (double)in.width * in.height;
    free(out.pixels);
    mtl_texture_image_free(&in);
    if (rc != 0)
        return cli_input_error("%s", err.message);
    printf("wrote %s: slope moments of the %s %s (%u x %u): mean slope (%.4f, %.4f), RMS "
           "slope %.4f, %zu texels clamped\n",
           args->output, normals ? "normal map" : "height map", args->files[0], out.width,
           out.height, st.sum_x / n, st.sum_y / n, sqrt(st.sum_sq / n), st.clamped);
    return CLI_EXIT_OK;
}
