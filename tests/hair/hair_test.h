/*
 * tests/hair/hair_test.h - shared pieces of the hair tests: parameter sets,
 * fibre-frame directions, and an independent quadrature of mtl_hair_eval over
 * the sphere (nested adaptive Simpson in (theta, phi)) that shares no code
 * with the model's sampler or its densities' normalisations.
 */
#ifndef MTL_HAIR_TEST_H
#define MTL_HAIR_TEST_H

#include <math.h>

#include "mtl/hair.h"
#include "stat.h"

#define HT_PI 3.14159265358979323846

/* Fibre-frame direction with longitudinal angle theta and azimuth phi
 * (mtl/hair.h: sin theta = w.x, phi = atan2(w.z, w.y)). */
static inline mtl_vec3 ht_dir(double theta, double phi)
{
    mtl_vec3 w = {(float)sin(theta), (float)(cos(theta) * cos(phi)),
                  (float)(cos(theta) * sin(phi))};
    return w;
}

/* Colour c (standard errors e) against the request want: 1 when every
 * channel is within tol + 4 e of it; *worst gets the largest |c - want|. */
static inline int ht_colour_within(const double c[3], const double e[3], mtl_rgb want,
                                   double tol, double *worst)
{
    const double w[3] = {want.r, want.g, want.b};
    int pass = 1;
    *worst = 0;
    for (int k = 0; k < 3; k++) {
        double d = fabs(c[k] - w[k]);
        *worst = fmax(*worst, d);
        if (!(d <= tol + 4 * e[k])) pass = 0;
    }
    return pass;
}

/* A white, non-absorbing fibre with roughness r (both), tilt in degrees and
 * every gain and the compensation at 1. */
static inline mtl_hair_params ht_white(double r, double tilt_deg, int residual_model)
{
    mtl_hair_params p;
    mtl_hair_params_default(&p);
    p.color_source = MTL_HAIR_COLOR_ABSORPTION;
    p.sigma_a = (mtl_rgb){0, 0, 0};
    p.roughness_longitudinal = p.roughness_azimuthal = (float)r;
    p.cuticle_tilt_deg = (float)tilt_deg;
    p.residual_model = (mtl_hair_residual_model)residual_model;
    return p;
}

/* ------------------------------------------------ sphere quadrature -- */

/* The integral of channel-wise S(wo, .) over the sphere:
 * int_{-pi/2}^{pi/2} cos(theta) int_{-pi}^{pi} S(theta, phi) dphi dtheta,
 * each 1-D integral by adaptive Simpson from `panels` equal panels (enough
 * that no lobe of the tested roughness falls between nodes), to relative
 * tolerance `tol` per panel (Richardson-corrected). */
typedef struct ht_quad {
    const mtl_hair_state *s;
    mtl_vec3 wo;
    int panels;
    double tol;
    long evals;
    double theta; /* current outer node */
} ht_quad;

/* The integrand of the inner integral at phi, 3 channels + the pdf. */
static inline void ht_inner_f(ht_quad *q, double phi, double out[4])
{
    mtl_rgb v;
    float pdf;
    mtl_hair_eval(q->s, q->wo, ht_dir(q->theta, phi), &v, &pdf);
    q->evals++;
    out[0] = v.r, out[1] = v.g, out[2] = v.b, out[3] = pdf;
}

typedef void (*ht_fn)(ht_quad *q, double x, double out[4]);

/* Adaptive Simpson on [a, b] with end and middle values fa, fm, fb. */
static void ht_simpson(ht_quad *q, ht_fn f, double a, double b, const double fa[4],
                       const double fm[4], const double fb[4], double whole[4], double tol,
                       int depth, double out[4])
{
    double m = 0.5 * (a + b), flm[4], frm[4], left[4], right[4];
    f(q, 0.5 * (a + m), flm);
    f(q, 0.5 * (m + b), frm);
    double h = (b - a) / 12, worst = 0, size = 0;
    for (int c = 0; c < 4; c++) {
        left[c] = h * (fa[c] + 4 * flm[c] + fm[c]);
        right[c] = h * (fm[c] + 4 * frm[c] + fb[c]);
        worst = fmax(worst, fabs(left[c] + right[c] - whole[c]));
        size = fmax(size, fabs(left[c] + right[c]));
    }
    if (depth <= 0 || worst <= 15 * fmax(tol * size, 1e-14 * (b - a))) {
        for (int c = 0; c < 4; c++)
            out[c] = left[c] + right[c] + (left[c] + right[c] - whole[c]) / 15;
        return;
    }
    double lo[4], ro[4];
    ht_simpson(q, f, a, m, fa, flm, fm, left, tol, depth - 1, lo);
    ht_simpson(q, f, m, b, fm, frm, fb, right, tol, depth - 1, ro);
    for (int c = 0; c < 4; c++)
        out[c] = lo[c] + ro[c];
}

/* Composite adaptive Simpson of f over [a, b] from q->panels panels. */
static void ht_integrate(ht_quad *q, ht_fn f, double a, double b, double out[4])
{
    double w = (b - a) / q->panels, fa[4], fm[4], fb[4], whole[4], part[4];
    for (int c = 0; c < 4; c++)
        out[c] = 0;
    f(q, a, fa);
    for (int k = 0; k < q->panels; k++) {
        double x0 = a + k * w, x1 = x0 + w;
        f(q, 0.5 * (x0 + x1), fm);
        f(q, x1, fb);
        for (int c = 0; c < 4; c++)
            whole[c] = (w / 6) * (fa[c] + 4 * fm[c] + fb[c]);
        ht_simpson(q, f, x0, x1, fa, fm, fb, whole, q->tol, 18, part);
        for (int c = 0; c < 4; c++) {
            out[c] += part[c];
            fa[c] = fb[c];
        }
    }
}

/* The outer integrand at theta: cos(theta) times the inner integral. */
static inline void ht_outer_f(ht_quad *q, double theta, double out[4])
{
    q->theta = theta;
    double in[4];
    ht_integrate(q, ht_inner_f, -HT_PI, HT_PI, in);
    for (int c = 0; c < 4; c++)
        out[c] = cos(theta) * in[c];
}

/* The sphere integral of S (out[0..2]) and of the pdf (out[3]). */
static inline void ht_sphere_integral(const mtl_hair_state *s, mtl_vec3 wo, int panels,
                                      double tol, double out[4], long *evals)
{
    ht_quad q = {s, wo, panels, tol, 0, 0};
    ht_integrate(&q, ht_outer_f, -HT_PI / 2, HT_PI / 2, out);
    if (evals)
        *evals = q.evals;
}

#endif /* MTL_HAIR_TEST_H */
