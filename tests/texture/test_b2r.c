/*
 * tests/texture/test_b2r.c - Bump-To-Roughness (runtime/src/lobes/b2r.c)
 * against a supersampled reference, at several viewing distances.
 *
 * Scene: a flat patch covered once by a normal map of N x N texels, shaded
 * by the project's specular lobe (specular.c, artistic Fresnel, no energy
 * compensation) under a set of directional lights, seen from a few views.
 * A pixel covers F x F texels (F = 1, 2, 4, ..., N: the viewing distance
 * grows with F). Three estimates of each pixel, for every view and light:
 *
 *   reference  every texel of the footprint shaded with its own normal (F^2
 *              rays per pixel, one per texel: the exact box integral of the
 *              texel-constant normal map), the lobe's roughness unchanged;
 *   b2r        one evaluation: the slope moments of `mtl b2r`'s map looked
 *              up through mtl/texture.h at the pixel's footprint, combined
 *              with the lobe's roughness by b2r_combine (mean normal,
 *              anisotropic roughness and direction);
 *   plain      one evaluation: the normal map itself filtered by the texture
 *              system at the footprint (the mean normal, renormalised), the
 *              lobe's roughness unchanged (plain filtered normal mapping).
 *
 * Shading value: f(wo, wi) (wi . n) with n the shading normal, 0 when either
 * direction is below it. Lights: for each view, a polar grid of directions
 * within HIGHLIGHT_DEGREES of its mirror direction (the highlight), each
 * weighted by its solid angle, so sums over lights are quadratures over the
 * highlight. Error: relative RMSE over pixels, views and lights,
 * sqrt(sum w (x - ref)^2 / sum w ref^2). Highlight energy: sum w x over
 * sum w ref. Footprint 1 (one texel a pixel) is checked on one view and one
 * pixel in 16: there b2r and plain must both be the reference itself, which
 * checks the slope convention of `mtl b2r` against b2r.c.
 *
 * Usage: test_b2r NORMAL_MAP B2R_MAP [CSV SVG]   (tests/texture/b2r_study.sh)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "b2r.h"
#include "harness.h"
#include "lobe.h"
#include "mtl/texture.h"

#define BASE_ROUGHNESS 0.3f /* alpha 0.09: a glossy metal under its flakes */
#define LIGHT_RINGS 12      /* rings of lights around each mirror direction */
#define LIGHT_SPOKES 12     /* lights per ring */
#define VIEWS 3
#define MAX_LEVELS 16
#define HIGHLIGHT_DEGREES 40.0f
/* The highlight's core: lights within this angle of the mirror direction;
 * the rest of the highlight is its wings. */
#define CORE_DEGREES 10.0f

/* Bounds, from the measurement with the flakes map of b2r_study.sh (256 x
 * 256, seed 1; the run is deterministic) with a small margin; the measured
 * figures are in docs/textures.md. B2R's relative RMSE: at most
 * B2R_MAX_RMSE at any footprint (measured worst 0.49, GGX at 16 texels), at
 * most B2R_MAX_RMSE_FAR from FAR_TEXELS on (measured 0.30, GGX at 64), and
 * below B2R_MAX_RATIO times plain's from 2 texels on (measured worst 0.57,
 * GGX at 4). From FAR_TEXELS on, plain keeps less than PLAIN_MAX_WING of the
 * reference's wing energy (measured 0.57) and B2R's wing energy is at least
 * twice as close to the reference's as plain's. */
#define B2R_MAX_RMSE 0.52
#define B2R_MAX_RMSE_FAR 0.33
#define B2R_MAX_RATIO 0.62
#define PLAIN_MAX_WING 0.60
#define FAR_TEXELS 64

static const float view_theta[VIEWS] = {20, 45, 65}, view_phi[VIEWS] = {0, 90, 30};

typedef struct study {
    unsigned n, levels;
    vec3 *normals;   /* n * n, full resolution */
    vec3 views[VIEWS], lights[VIEWS][LIGHT_RINGS * LIGHT_SPOKES];
    float weights[VIEWS][LIGHT_RINGS * LIGHT_SPOKES]; /* solid angles */
    int wing[VIEWS][LIGHT_RINGS * LIGHT_SPOKES];      /* beyond CORE_DEGREES */
    int lights_n;
    mtl_texture_system *ts;
    int moments, normal_tex;
} study;

typedef struct result {
    double err_b2r, err_plain, ref_sq;          /* sums of squares */
    double hl_ref, hl_b2r, hl_plain;            /* highlight energy sums */
    double wing_ref, wing_b2r, wing_plain;      /* the same beyond CORE_DEGREES */
} result;

static vec3 dir_deg(float theta, float phi)
{
    float t = theta * MTL_PI / 180, p = phi * MTL_PI / 180;
    return v3(sinf(t) * cosf(p), sinf(t) * sinf(p), cosf(t));
}

/* A lobe in the frame (t, normal): its state and the frame. */
typedef struct framed_lobe {
    specular_state s;
    vec3 t, b, n;
    int lit;
} framed_lobe;

static void lobe_make(framed_lobe *l, int ndf, float roughness, float anisotropy, vec3 n,
                      vec3 t)
{
    mtl_params p;
    mtl_params_default(&p);
    p.specularFaceColor = (mtl_rgb){0.9f, 0.9f, 0.9f};
    p.specularEdgeColor = (mtl_rgb){1, 1, 1};
    p.specularRoughness = roughness;
    p.specularAnisotropy = anisotropy;
    p.specularModelType = ndf;
    p.specularEnergyCompensation = 0;
    l->lit = specular_setup(&l->s, &p, SPECULAR_PRIMARY) != 0;
    l->n = n;
    l->t = v3_normalize(v3_sub(t, v3_scale(n, v3_dot(t, n))));
    l->b = v3_cross(n, l->t);
}

/* f(wo, wi) (wi . n) of lobe state s in the frame (t, b, n), luminance. */
static double shade_in(const specular_state *s, vec3 t, vec3 b, vec3 n, vec3 wo, vec3 wi)
{
    vec3 o = v3(v3_dot(wo, t), v3_dot(wo, b), v3_dot(wo, n));
    vec3 i = v3(v3_dot(wi, t), v3_dot(wi, b), v3_dot(wi, n));
    if (o.z <= 0 || i.z <= 0)
        return 0;
    lobe_eval e;
    memset(&e, 0, sizeof e);
    specular_eval(s, o, i, MTL_TRANSPORT_RADIANCE, &e);
    return rgb_luminance(e.f) * i.z;
}

static double shade(const framed_lobe *l, vec3 wo, vec3 wi)
{
    return l->lit ? shade_in(&l->s, l->t, l->b, l->n, wo, wi) : 0;
}

static int load_normals(study *st, const char *path)
{
    mtl_texture_image img;
    mtl_error err = {{0}};
    if (mtl_texture_image_read(path, &img, &err) != 0 || img.channels < 3 ||
        img.width != img.height || (img.width & (img.width - 1))) {
        fprintf(stderr, "test_b2r: '%s': %s (a square power-of-two normal map is needed)\n",
                path, err.message);
        return -1;
    }
    st->n = img.width;
    st->normals = malloc(sizeof(vec3) * st->n * st->n);
    for (size_t k = 0; k < (size_t)st->n * st->n; k++) {
        const float *p = img.pixels + k * img.channels;
        st->normals[k] = v3_normalize(v3(2 * p[0] - 1, 2 * p[1] - 1, 2 * p[2] - 1));
    }
    mtl_texture_image_free(&img);
    st->levels = 0;
    while ((1u << st->levels) <= st->n && st->levels < MAX_LEVELS)
        st->levels++;
    return 0;
}

/* The B2R and plain lobes of pixel (i, j) of level k. */
static void pixel_lobes(const study *st, int ndf, unsigned k, unsigned i, unsigned j,
                        framed_lobe *b2r, framed_lobe *plain)
{
    unsigned m = st->n >> k;
    float s = (i + 0.5f) / m, t = (j + 0.5f) / m, d = 1.0f / m;
    float mom[B2R_CHANNELS], enc[3];
    mtl_texture_lookup(st->ts, st->moments, s, t, d, 0, 0, d, 0, B2R_CHANNELS, mom);
    mtl_texture_lookup(st->ts, st->normal_tex, s, t, d, 0, 0, d, 0, 3, enc);
    float alpha = BASE_ROUGHNESS * BASE_ROUGHNESS;
    b2r_lobe bl;
    b2r_combine(mom, ndf, alpha, alpha, &bl);
    lobe_make(b2r, ndf, bl.roughness, bl.anisotropy, bl.normal, bl.tangent);
    vec3 n = v3_normalize(v3(2 * enc[0] - 1, 2 * enc[1] - 1, 2 * enc[2] - 1));
    lobe_make(plain, ndf, BASE_ROUGHNESS, 0, n, v3(1, 0, 0));
}

/* Run one NDF: fill res[level]. */
static void run_ndf(const study *st, int ndf, result *res)
{
    size_t nn = (size_t)st->n * st->n;
    framed_lobe base;
    memset(res, 0, sizeof *res * st->levels);
    /* Lobes of every pixel of every level, set up once. */
    size_t total = 0, offset[MAX_LEVELS];
    for (unsigned k = 0; k < st->levels; k++) {
        offset[k] = total;
        total += (size_t)(st->n >> k) * (st->n >> k);
    }
    framed_lobe *b2r = malloc(sizeof *b2r * total), *plain = malloc(sizeof *plain * total);
    for (unsigned k = 0; k < st->levels; k++) {
        unsigned m = st->n >> k;
        for (unsigned j = 0; j < m; j++)
            for (unsigned i = 0; i < m; i++)
                pixel_lobes(st, ndf, k, i, j, &b2r[offset[k] + j * m + i],
                            &plain[offset[k] + j * m + i]);
    }
    /* The reference: one lobe state, each texel's own frame. */
    lobe_make(&base, ndf, BASE_ROUGHNESS, 0, v3(0, 0, 1), v3(1, 0, 0));
    vec3 *tangents = malloc(sizeof *tangents * nn), *bitangents = malloc(sizeof *bitangents * nn);
    for (size_t k = 0; k < nn; k++) {
        framed_lobe f;
        lobe_make(&f, ndf, BASE_ROUGHNESS, 0, st->normals[k], v3(1, 0, 0));
        tangents[k] = f.t, bitangents[k] = f.b;
    }
    double *texel = malloc(sizeof *texel * nn);
    for (int v = 0; v < VIEWS; v++)
        for (int l = 0; l < st->lights_n; l++) {
            vec3 wo = st->views[v], wi = st->lights[v][l];
            double w = st->weights[v][l];
            int wing = st->wing[v][l];
            for (size_t k = 0; k < nn; k++)
                texel[k] = shade_in(&base.s, tangents[k], bitangents[k], st->normals[k], wo, wi);
            for (unsigned k = 0; k < st->levels; k++) {
                unsigned m = st->n >> k, f = 1u << k, step = k == 0 ? 4 : 1;
                if (k == 0 && v > 0)
                    continue;
                for (unsigned j = 0; j < m; j += step)
                    for (unsigned i = 0; i < m; i += step) {
                        double sum = 0;
                        for (unsigned y = 0; y < f; y++)
                            for (unsigned x = 0; x < f; x++)
                                sum += texel[(size_t)(j * f + y) * st->n + i * f + x];
                        double ref = sum / ((double)f * f);
                        double b = shade(&b2r[offset[k] + j * m + i], wo, wi);
                        double p = shade(&plain[offset[k] + j * m + i], wo, wi);
                        res[k].err_b2r += w * (b - ref) * (b - ref);
                        res[k].err_plain += w * (p - ref) * (p - ref);
                        res[k].ref_sq += w * ref * ref;
                        res[k].hl_ref += w * ref, res[k].hl_b2r += w * b;
                        res[k].hl_plain += w * p;
                        if (wing)
                            res[k].wing_ref += w * ref, res[k].wing_b2r += w * b,
                            res[k].wing_plain += w * p;
                    }
            }
        }
    free(texel);
    free(tangents);
    free(bitangents);
    free(b2r);
    free(plain);
}

static double rel_rmse(double err, double ref) { return ref > 0 ? sqrt(err / ref) : 0; }

/* ------------------------------------------------------------ chart -- */

static void write_csv(const char *path, const study *st, result res[2][MAX_LEVELS])
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "test_b2r: cannot write '%s'\n", path);
        return;
    }
    fprintf(f, "footprint_texels,ndf,rmse_b2r,rmse_plain,highlight_energy_b2r,"
               "highlight_energy_plain,wing_energy_b2r,wing_energy_plain\n");
    for (int d = 0; d < 2; d++)
        for (unsigned k = 0; k < st->levels; k++) {
            const result *r = &res[d][k];
            fprintf(f, "%u,%s,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f\n", 1u << k, d ? "beckmann" : "ggx",
                    rel_rmse(r->err_b2r, r->ref_sq), rel_rmse(r->err_plain, r->ref_sq),
                    r->hl_b2r / r->hl_ref, r->hl_plain / r->hl_ref, r->wing_b2r / r->wing_ref,
                    r->wing_plain / r->wing_ref);
        }
    fclose(f);
}

static void write_svg(const char *path, const study *st, result res[2][MAX_LEVELS])
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "test_b2r: cannot write '%s'\n", path);
        return;
    }
    const double W = 640, H = 400, L = 70, R = 180, T = 40, B = 60;
    double ymax = 0;
    for (int d = 0; d < 2; d++)
        for (unsigned k = 0; k < st->levels; k++)
            ymax = fmax(ymax, fmax(rel_rmse(res[d][k].err_plain, res[d][k].ref_sq),
                                   rel_rmse(res[d][k].err_b2r, res[d][k].ref_sq)));
    ymax = ceil(ymax * 10) / 10;
    double xs = (W - L - R) / (st->levels - 1), ys = (H - T - B) / ymax;
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" "
               "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%%\" "
               "height=\"100%%\" fill=\"white\"/>\n", W, H);
    fprintf(f, "<text x=\"%g\" y=\"22\" font-size=\"14\">Bump-To-Roughness vs plain filtered "
               "normal mapping: error against distance</text>\n", L);
    for (unsigned k = 0; k < st->levels; k++)
        fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"#ddd\"/><text "
                   "x=\"%g\" y=\"%g\" text-anchor=\"middle\">%u</text>\n",
                L + k * xs, T, L + k * xs, H - B, L + k * xs, H - B + 16, 1u << k);
    for (int g = 0; g <= 5; g++) {
        double y = H - B - g * (H - T - B) / 5;
        fprintf(f, "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"#ddd\"/><text "
                   "x=\"%g\" y=\"%g\" text-anchor=\"end\">%.2f</text>\n",
                L, y, W - R, y, L - 6, y + 4, g * ymax / 5);
    }
    fprintf(f, "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">pixel footprint in texels "
               "(grows with viewing distance)</text>\n", L + (W - L - R) / 2, H - 20);
    fprintf(f, "<text transform=\"translate(18,%g) rotate(-90)\" text-anchor=\"middle\">"
               "relative RMSE vs supersampled reference</text>\n", T + (H - T - B) / 2);
    static const char *colour[2] = {"#1f77b4", "#d62728"};
    static const char *label[2][2] = {{"B2R, GGX", "plain, GGX"},
                                      {"B2R, Beckmann", "plain, Beckmann"}};
    for (int d = 0; d < 2; d++)
        for (int which = 0; which < 2; which++) {
            fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\"%s points=\"",
                    colour[which], d ? " stroke-dasharray=\"6,4\"" : "");
            for (unsigned k = 0; k < st->levels; k++) {
                const result *r = &res[d][k];
                double e = rel_rmse(which ? r->err_plain : r->err_b2r, r->ref_sq);
                fprintf(f, "%g,%g ", L + k * xs, H - B - e * ys);
            }
            double ly = T + 20 + (d * 2 + which) * 20;
            fprintf(f, "\"/>\n<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" "
                       "stroke-width=\"2\"%s/><text x=\"%g\" y=\"%g\">%s</text>\n",
                    W - R + 15, ly, W - R + 45, ly, colour[which],
                    d ? " stroke-dasharray=\"6,4\"" : "", W - R + 52, ly + 4, label[d][which]);
        }
    fprintf(f, "</svg>\n");
    fclose(f);
}

/* ------------------------------------------------------------- main -- */

/* A unit vector perpendicular to unit a. */
static vec3 perpendicular(vec3 a)
{
    vec3 h = fabsf(a.x) < 0.9f ? v3(1, 0, 0) : v3(0, 1, 0);
    return v3_normalize(v3_cross(a, h));
}

static void setup_directions(study *st)
{
    int rings = LIGHT_RINGS, spokes = LIGHT_SPOKES;
    float cone = HIGHLIGHT_DEGREES * MTL_PI / 180, dr = cone / rings, dphi = 2 * MTL_PI / spokes;
    st->lights_n = rings * spokes;
    for (int v = 0; v < VIEWS; v++) {
        vec3 wo = dir_deg(view_theta[v], view_phi[v]);
        st->views[v] = wo;
        vec3 r = v3(-wo.x, -wo.y, wo.z), a = perpendicular(r), b = v3_cross(r, a);
        for (int i = 0; i < rings; i++)
            for (int j = 0; j < spokes; j++) {
                float d = (i + 0.5f) * dr, phi = (j + 0.5f) * dphi;
                vec3 off = v3_add(v3_scale(a, cosf(phi)), v3_scale(b, sinf(phi)));
                st->lights[v][i * spokes + j] =
                    v3_normalize(v3_add(v3_scale(r, cosf(d)), v3_scale(off, sinf(d))));
                st->weights[v][i * spokes + j] = sinf(d) * dr * dphi;
                st->wing[v][i * spokes + j] = d > CORE_DEGREES * MTL_PI / 180;
            }
    }
}

static int open_maps(study *st, const char *normal_path, const char *moments_path)
{
    mtl_error err = {{0}};
    int ch = 0;
    st->ts = mtl_texture_system_create(NULL, &err);
    if (st->ts)
        st->moments = mtl_texture_open(st->ts, moments_path, "raw", &ch, &err);
    if (st->ts && st->moments >= 0 && ch == B2R_CHANNELS)
        st->normal_tex = mtl_texture_open(st->ts, normal_path, "raw", NULL, &err);
    if (!st->ts || st->moments < 0 || ch != B2R_CHANNELS || st->normal_tex < 0) {
        fprintf(stderr, "test_b2r: %s (channels %d)\n", err.message, ch);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 3 && argc != 5) {
        fprintf(stderr, "usage: test_b2r NORMAL_MAP B2R_MAP [CSV SVG]\n");
        return 2;
    }
    study st;
    memset(&st, 0, sizeof st);
    if (load_normals(&st, argv[1]) != 0 || open_maps(&st, argv[1], argv[2]) != 0)
        return 1;
    setup_directions(&st);
    clock_t start = clock();
    static result res[2][MAX_LEVELS];
    run_ndf(&st, MTL_NDF_GGX, res[0]);
    run_ndf(&st, MTL_NDF_BECKMANN, res[1]);
    printf("normal map %s (%u x %u), base roughness %.2f, %d views x %d lights within %.0f "
           "degrees of the mirror direction, %.1f s\n",
           argv[1], st.n, st.n, BASE_ROUGHNESS, VIEWS, st.lights_n, HIGHLIGHT_DEGREES,
           (double)(clock() - start) / CLOCKS_PER_SEC);
    printf("%-9s %9s %10s %10s %10s %10s %10s %10s\n", "ndf", "footprint", "rmse b2r",
           "rmse plain", "E b2r", "E plain", "wing b2r", "wing plain");
    for (int d = 0; d < 2; d++)
        for (unsigned k = 0; k < st.levels; k++) {
            const result *r = &res[d][k];
            double eb = rel_rmse(r->err_b2r, r->ref_sq), ep = rel_rmse(r->err_plain, r->ref_sq);
            double wb = r->wing_b2r / r->wing_ref, wp = r->wing_plain / r->wing_ref;
            printf("%-9s %9u %10.4f %10.4f %10.4f %10.4f %10.4f %10.4f\n",
                   d ? "beckmann" : "ggx", 1u << k, eb, ep, r->hl_b2r / r->hl_ref,
                   r->hl_plain / r->hl_ref, wb, wp);
            if (k == 0) { /* one texel: both are the reference itself */
                CHECK_MSG(eb < 1e-3 && ep < 1e-3, "footprint 1: %g %g", eb, ep);
                continue;
            }
            const char *ndf = d ? "beckmann" : "ggx";
            unsigned f = 1u << k;
            CHECK_MSG(eb < B2R_MAX_RMSE, "%s footprint %u: B2R RMSE %.4f", ndf, f, eb);
            CHECK_MSG(eb < B2R_MAX_RATIO * ep, "%s footprint %u: B2R %.4f vs plain %.4f", ndf,
                      f, eb, ep);
            if (f < FAR_TEXELS)
                continue;
            CHECK_MSG(eb < B2R_MAX_RMSE_FAR, "%s footprint %u: B2R RMSE %.4f", ndf, f, eb);
            CHECK_MSG(wp < PLAIN_MAX_WING, "%s footprint %u: plain wing energy %.4f", ndf, f, wp);
            CHECK_MSG(fabs(wb - 1) < 0.5 * fabs(wp - 1),
                      "%s footprint %u: wing energy B2R %.4f, plain %.4f", ndf, f, wb, wp);
        }
    if (argc == 5) {
        write_csv(argv[3], &st, res);
        write_svg(argv[4], &st, res);
        printf("wrote %s and %s\n", argv[3], argv[4]);
    }
    mtl_texture_system_destroy(st.ts);
    free(st.normals);
    return test_summary("b2r");
}
