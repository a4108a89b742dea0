/*
 * tests/hair/test_hair_invert.c - the absorption inversions of mtl/hair.h.
 *
 *   1. Round trip: mtl_hair_fibre_color(mtl_hair_sigma_a_from_fibre_color(c))
 *      = c to a relative 1e-5 (the header's claim), over colours 1e-4 .. 1
 *      and eta 1.01 .. 3.
 *   2. The fibre colour the inversion targets, measured independently of the
 *      inversion's own quadrature: a fibre set up with MTL_HAIR_COLOR_FIBRE
 *      and colour c, with R off (gain_r 0), is integrated over the sphere by
 *      the quadrature of hair_test.h at normal incidence (theta_o = 0) and
 *      over h (48 midpoint nodes in gamma = asin h, weight cos gamma), and
 *      divided by the same for a clear fibre. It must give c within 1e-4
 *      (absolute; the measured error is printed).
 *   3. Melanin: the tabulated coefficients, linearity; volume colour (the
 *      project fit): sigma_a = 0 at c = 1, non-increasing in c, finite at c = 0.
 *   4. mtl_hair_resolve_absorption: a fibre set up from the resolved
 *      parameters evaluates to the same bits as one set up from the colour
 *      source, for every source, with an IOR and a roughness out of range.
 */
#include <stdio.h>
#include <string.h>

#include "hair_test.h"

static void check_round_trip(stat_tally *t)
{
    const double cs[] = {1e-4, 1e-3, 0.01, 0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 0.85, 0.95, 0.99, 1};
    const float etas[] = {1.01f, 1.3f, 1.55f, 2.0f, 3.0f};
    double worst = 0;
    for (unsigned e = 0; e < 5; e++)
        for (unsigned k = 0; k < sizeof cs / sizeof cs[0]; k++) {
            mtl_rgb c = {(float)cs[k], (float)cs[(k + 4) % 13], (float)cs[(k + 9) % 13]};
            mtl_rgb sa = mtl_hair_sigma_a_from_fibre_color(c, etas[e]);
            mtl_rgb back = mtl_hair_fibre_color(sa, etas[e]);
            double d[3] = {fabs(back.r - c.r) / c.r, fabs(back.g - c.g) / c.g,
                           fabs(back.b - c.b) / c.b};
            for (int j = 0; j < 3; j++)
                worst = fmax(worst, d[j]);
        }
    stat_report(t, worst <= 1e-5, "fibre colour round trip: 13 colours x 5 eta, max rel. error "
                "%.2e (tol 1e-5)", worst);
}

/* Fibre colour of params p by quadrature of mtl_hair_eval over h and the sphere. */
static void measured_color(const mtl_hair_params *p, double out[3])
{
    const int n = 48;
    mtl_vec3 wo = ht_dir(0, 0.2);
    out[0] = out[1] = out[2] = 0;
    for (int k = 0; k < n; k++) {
        double g = -HT_PI / 2 + HT_PI * (k + 0.5) / n, q[4];
        mtl_hair_state s;
        mtl_hair_setup(&s, p, (float)sin(g));
        ht_sphere_integral(&s, wo, 48, 1e-5, q, NULL);
        for (int c = 0; c < 3; c++)
            out[c] += q[c] * cos(g) * (HT_PI / n) / 2;
    }
}

static void check_target(stat_tally *t)
{
    const mtl_rgb colours[] = {{0.9f, 0.7f, 0.45f}, {0.3f, 0.15f, 0.06f}, {0.02f, 0.01f, 0.005f}};
    mtl_hair_params clear = ht_white(0.6, 2, MTL_HAIR_RESIDUAL_ZINKE);
    clear.gain_r = 0;
    double ref[3];
    measured_color(&clear, ref);
    for (int i = 0; i < 3; i++) {
        mtl_hair_params p = clear;
        p.color_source = MTL_HAIR_COLOR_FIBRE;
        p.color = colours[i];
        double m[3];
        measured_color(&p, m);
        const double want[3] = {colours[i].r, colours[i].g, colours[i].b};
        double worst = 0;
        for (int c = 0; c < 3; c++)
            worst = fmax(worst, fabs(m[c] / ref[c] - want[c]));
        stat_report(t, worst <= 1e-4, "fibre colour by quadrature of eval: asked %.3f %.3f %.3f, "
                    "got %.5f %.5f %.5f (max abs. error %.1e, tol 1e-4)", want[0], want[1],
                    want[2], m[0] / ref[0], m[1] / ref[1], m[2] / ref[2], worst);
    }
}

static void check_maps(stat_tally *t)
{
    mtl_rgb a = mtl_hair_sigma_a_from_melanin(1, 0), b = mtl_hair_sigma_a_from_melanin(0, 2);
    mtl_rgb ab = mtl_hair_sigma_a_from_melanin(1, 2), nan = mtl_hair_sigma_a_from_melanin(NAN, -3);
    int ok = fabs(a.r - 0.419) < 1e-6 && fabs(a.g - 0.697) < 1e-6 && fabs(a.b - 1.37) < 1e-6 &&
             fabs(b.r - 0.374) < 1e-6 && fabs(ab.b - (1.37 + 2.1)) < 1e-5 && nan.r == 0 &&
             nan.g == 0 && nan.b == 0;
    stat_report(t, ok, "melanin: (1, 0) -> %.3f %.3f %.3f, (0, 2) -> %.3f .., (1, 2) linear, "
                "NaN/negative -> 0", a.r, a.g, a.b, b.r);
    /* Both volume-colour fits: finite, non-increasing in c, 0 at c = 1, for
     * roughnesses inside and at the ends of (and beyond) the fitted range. */
    const float betas[] = {0.01f, 0.1f, 0.3f, 0.55f, 0.8f, 1.0f};
    int mono = 1, zero = 1;
    for (int which = 0; which < 2; which++)
        for (int bi = 0; bi < 6; bi++) {
            double prev = 1e30;
            for (int k = 0; k <= 1000; k++) {
                float c = k / 1000.0f;
                mtl_rgb in = {c, c, c};
                mtl_rgb s = which ? mtl_hair_sigma_a_from_slab_color(in, betas[bi])
                                  : mtl_hair_sigma_a_from_color(in, betas[bi]);
                if (!(isfinite(s.r) && s.r >= 0 && s.r <= prev && s.r <= 1e4f))
                    mono = 0;
                prev = s.r;
            }
            mtl_rgb one = which ? mtl_hair_sigma_a_from_slab_color((mtl_rgb){1, 1, 1}, betas[bi])
                                : mtl_hair_sigma_a_from_color((mtl_rgb){1, 1, 1}, betas[bi]);
            zero = zero && one.r == 0;
        }
    stat_report(t, mono && zero, "volume colour (groom and slab fits): finite, non-increasing "
                "in c over [0, 1] (1001 steps, 6 roughnesses), 0 at c = 1");
}

/* Item 4: resolved once, or at every set-up: the same fibre. */
static void check_resolve(stat_tally *t)
{
    static const mtl_hair_color_source sources[4] = {MTL_HAIR_COLOR_FIBRE, MTL_HAIR_COLOR_MELANIN,
                                                     MTL_HAIR_COLOR_VOLUME,
                                                     MTL_HAIR_COLOR_ABSORPTION};
    const mtl_vec3 wo = {0.3f, 0.5f, 0.81f}, wi = {-0.2f, -0.6f, 0.77f};
    int differ = 0, resolved = 1;
    for (int k = 0; k < 4; k++)
        for (int v = 0; v < 2; v++) {
            mtl_hair_params p;
            mtl_hair_params_default(&p);
            p.color_source = sources[k];
            p.color = (mtl_rgb){0.7f, 0.4f, 0.2f};
            p.eumelanin = 0.8f, p.pheomelanin = 0.3f;
            p.sigma_a = (mtl_rgb){0.5f, 1.0f, 2.0f};
            if (v) p.eta = 7.0f, p.roughness_azimuthal = 3.0f; /* clamped by the set-up */
            mtl_hair_params q = p;
            mtl_hair_resolve_absorption(&q);
            resolved &= q.color_source == MTL_HAIR_COLOR_ABSORPTION;
            mtl_hair_state a, b;
            mtl_hair_setup(&a, &p, 0.3f);
            mtl_hair_setup(&b, &q, 0.3f);
            mtl_rgb fa, fb;
            float pa, pb;
            mtl_hair_eval(&a, wo, wi, &fa, &pa);
            mtl_hair_eval(&b, wo, wi, &fb, &pb);
            differ += memcmp(&fa, &fb, sizeof fa) != 0 || memcmp(&pa, &pb, sizeof pa) != 0;
        }
    stat_report(t, differ == 0 && resolved, "mtl_hair_resolve_absorption: 4 sources x 2 "
                "(in and out of range), %d evaluations differ from the unresolved set-up",
                differ);
}

int main(void)
{
    stat_tally t = {0, 0, 0};
    double t0 = stat_seconds();
    check_round_trip(&t);
    check_target(&t);
    check_maps(&t);
    check_resolve(&t);
    return stat_finish(&t, "test_hair_invert", t0);
}
