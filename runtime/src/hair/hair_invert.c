/*
 * runtime/src/hair/hair_invert.c - absorption from artist inputs (mtl/hair.h):
 * the exact single-fibre colour and its inverse, melanin concentrations
 * (d'Eon et al. 2011), and the project's two volume-colour fits: to the
 * preview's groom (hairColorSource volume) and to a semi-infinite slab (in
 * the form of Chiang et al. 2016).
 *
 * Single-fibre colour (docs/hair.md). At normal incidence (theta_o = 0:
 * theta_t = 0, eta' = eta) the attenuations of TT, TRT, glints and the full
 * residual sum to the geometric series
 *   A_TT + A_TRT + A_3 = (1 - f)^2 T / (1 - f T),
 *   f = F(cos gamma, eta), T = exp(-2 sigma_a cos gamma_t), sin gamma_t = h / eta,
 * whose clear-fibre value (T = 1) is 1 - f. The colour is its mean over h
 * uniform in [-1, 1] divided by the clear mean; with h = sin gamma the
 * integrand is smooth in gamma, and a 48-node Gauss-Legendre rule over
 * gamma in [0, pi/2] (the integrand is even in h) is exact to ~1e-12 here.
 * It decreases strictly with sigma_a, so the inverse is a safeguarded Newton
 * iteration on ln(colour), with the analytic derivative.
 */
#include <math.h>

#include "hair_internal.h"

#define INV_PI 3.14159265358979323846
#define INV_NODES 24 /* Gauss-Legendre nodes per half of [0, pi/2] (48 in all) */
/* Colour bounds of the inversion: ln 0 = -inf (REFERENCES.md sec. 16). */
#define INV_MIN_COLOR 1e-4
#define INV_MAX_SIGMA 1e4
#define INV_TOL 1e-7 /* relative colour tolerance of the Newton iteration */

/* Nodes x and weights w of the n-point Gauss-Legendre rule on [-1, 1]: the
 * roots of P_n by Newton's method from the usual first guesses (no tables,
 * no state; a few microseconds). */
static void gauss_legendre(int n, double *x, double *w)
{
    for (int i = 0; i < (n + 1) / 2; i++) {
        double z = cos(INV_PI * (i + 0.75) / (n + 0.5)), pp = 1;
        for (int it = 0; it < 20; it++) {
            double p1 = 1, p2 = 0;
            for (int j = 1; j <= n; j++) {
                double p3 = p2;
                p2 = p1;
                p1 = ((2 * j - 1) * z * p2 - (j - 1) * p3) / j;
            }
            pp = n * (z * p1 - p2) / (z * z - 1);
            double dz = p1 / pp;
            z -= dz;
            if (fabs(dz) < 1e-12) /* quadratic convergence: z is now good to ~1e-16 */
                break;
        }
        x[i] = -z, x[n - 1 - i] = z;
        w[i] = w[n - 1 - i] = 2 / ((1 - z * z) * pp * pp);
    }
}

static double fresnel_at(double cos_i, double eta)
{
    if (!(cos_i > 0))
        return 1;
    double sin_t2 = (1 - cos_i * cos_i) / (eta * eta);
    double cos_t = sqrt(fmax(0.0, 1 - sin_t2));
    double rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    double rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return fmin(1.0, 0.5 * (rs * rs + rp * rp));
}

/* What the colour integrals need at each of the 48 nodes in gamma, for one
 * eta: the quadrature weight (times cos gamma = dh / d gamma), the Fresnel
 * reflectance f and cos gamma_t. Independent of sigma_a, so computed once per
 * inversion. */
typedef struct colour_nodes {
    double weight[2 * INV_NODES], f[2 * INV_NODES], cos_gt[2 * INV_NODES];
} colour_nodes;

static void colour_nodes_make(double eta, colour_nodes *n)
{
    double x[INV_NODES], w[INV_NODES];
    gauss_legendre(INV_NODES, x, w);
    for (int half = 0; half < 2; half++) {
        for (int k = 0; k < INV_NODES; k++) {
            /* gamma in [half pi/4, (half + 1) pi/4]: two panels of the quarter turn */
            int j = half * INV_NODES + k;
            double g = (INV_PI / 8) * (2 * half + 1 + x[k]), h = sin(g);
            n->weight[j] = w[k] * (INV_PI / 8) * cos(g);
            n->f[j] = fresnel_at(cos(g), eta);
            n->cos_gt[j] = sqrt(fmax(0.0, 1 - h * h / (eta * eta)));
        }
    }
}

/* The h-averaged colour integrals for sigma_a: *num = mean (1 - f)^2 T /
 * (1 - f T), *den = mean (1 - f), *dnum = d num / d sigma_a. */
static void colour_integrals(const colour_nodes *n, double sigma_a, double *num, double *den,
                             double *dnum)
{
    *num = *den = *dnum = 0;
    for (int j = 0; j < 2 * INV_NODES; j++) {
        double f = n->f[j], wk = n->weight[j];
        double T = exp(-2 * sigma_a * n->cos_gt[j]), d = 1 - f * T, a = (1 - f) * (1 - f);
        *num += wk * (d > 0 ? a * T / d : 0);
        *dnum += wk * (d > 0 ? -2 * n->cos_gt[j] * T * a / (d * d) : 0);
        *den += wk * (1 - f);
    }
}

/* The single-fibre colour of one channel. */
double hair_fibre_color_channel(double sigma_a, double eta)
{
    colour_nodes n;
    double num, den, dnum;
    colour_nodes_make(eta, &n);
    colour_integrals(&n, sigma_a, &num, &den, &dnum);
    return den > 0 ? fmin(1.0, num / den) : 1;
}

/* eta as mtl_hair_setup reads it: [1, 3], 0 or NaN the default 1.55. */
static double eta_of(float eta)
{
    return eta > 0 ? (eta < 1 ? 1 : (eta <= 3 ? eta : 3)) : 1.55;
}

static double clamp_nan(double x, double lo, double hi, double fallback)
{
    return x >= lo ? (x <= hi ? x : hi) : (x < lo ? lo : fallback);
}

/* mtl_hair_fibre_color (mtl/hair.h). */
mtl_rgb mtl_hair_fibre_color(mtl_rgb sigma_a, float eta)
{
    double e = eta_of(eta);
    return (mtl_rgb){(float)hair_fibre_color_channel(clamp_nan(sigma_a.r, 0, INV_MAX_SIGMA, 0), e),
                     (float)hair_fibre_color_channel(clamp_nan(sigma_a.g, 0, INV_MAX_SIGMA, 0), e),
                     (float)hair_fibre_color_channel(clamp_nan(sigma_a.b, 0, INV_MAX_SIGMA, 0), e)};
}

/* sigma_a with colour c in [1e-4, 1]: Newton on sigma, kept in a bracket
 * [lo, hi] that bisection shrinks whenever a step leaves it. */
static double invert_channel(const colour_nodes *n, double c)
{
    if (c >= 1)
        return 0;
    double lo = 0, hi = INV_MAX_SIGMA, sigma = -log(c) / 1.6;
    for (int it = 0; it < 100; it++) {
        double num, den, dnum;
        colour_integrals(n, sigma, &num, &den, &dnum);
        if (!(num > 0))
            hi = sigma; /* T underflowed: far too much absorption */
        else if (fabs(num / den - c) <= INV_TOL * c)
            break;
        /* ln C is nearly linear in sigma (C ~ exp(-k sigma)): Newton on it. */
        double r = num > 0 ? log(num / den) - log(c) : -1;
        if (r > 0)
            lo = sigma; /* colour too bright: more absorption */
        else
            hi = sigma;
        double next = (num > 0 && dnum < 0) ? sigma - r * num / dnum : 0.5 * (lo + hi);
        sigma = (next > lo && next < hi) ? next : 0.5 * (lo + hi);
    }
    return sigma;
}

/* mtl_hair_sigma_a_from_fibre_color (mtl/hair.h). */
mtl_rgb mtl_hair_sigma_a_from_fibre_color(mtl_rgb color, float eta)
{
    colour_nodes n;
    colour_nodes_make(eta_of(eta), &n);
    return (mtl_rgb){(float)invert_channel(&n, clamp_nan(color.r, INV_MIN_COLOR, 1, 0.5)),
                     (float)invert_channel(&n, clamp_nan(color.g, INV_MIN_COLOR, 1, 0.5)),
                     (float)invert_channel(&n, clamp_nan(color.b, INV_MIN_COLOR, 1, 0.5))};
}

/* mtl_hair_sigma_a_from_melanin (mtl/hair.h). */
mtl_rgb mtl_hair_sigma_a_from_melanin(float eumelanin, float pheomelanin)
{
    double ce = clamp_nan(eumelanin, 0, 100, 0), cp = clamp_nan(pheomelanin, 0, 100, 0);
    return (mtl_rgb){(float)(ce * 0.419 + cp * 0.187), (float)(ce * 0.697 + cp * 0.4),
                     (float)(ce * 1.37 + cp * 1.05)};
}

/* The project's slab fit (tools/hair/mtl_hair_fit --paths 20000
 * --seed 1, docs/hair.md): Chiang 2016's form sigma_a = (ln c / d)^2 with
 *   d(b, c) = 6.56321 + 1.01124 b - 3.89001 b^2 + 3.14015 c - 1.90068 c^2 - 0.55437 b c,
 * fitted to a semi-infinite slab of random fibres over b in [0.1, 1] and c in
 * [0.05, 0.91]; outside that colour range d is held at its edge value. Its
 * colour error over the fitted points is at most 0.0085 (mean 0.0031). */
static const double SLAB_FIT[6] = {6.56321, 1.01124, -3.89001, 3.14015, -1.90068, -0.55437};
#define SLAB_FIT_C_MIN 0.05
#define SLAB_FIT_C_MAX 0.91

/* sigma_a = (ln c / d(b, c))^2, d = k0 + k1 b + k2 b^2 + k3 c + k4 c^2 + k5 b c
 * with c held in [c_min, c_max] inside d. */
static double chiang_form(const double k[6], double c_min, double c_max, double c, double b)
{
    if (c >= 1)
        return 0;
    double cc = fmin(c_max, fmax(c_min, c));
    double d = k[0] + k[1] * b + k[2] * b * b + k[3] * cc + k[4] * cc * cc + k[5] * b * cc;
    double x = log(c) / d;
    return x * x;
}

/* mtl_hair_sigma_a_from_slab_color (mtl/hair.h). */
mtl_rgb mtl_hair_sigma_a_from_slab_color(mtl_rgb color, float beta_n)
{
    double b = clamp_nan(beta_n, 0.01, 1, 0.3);
    return (mtl_rgb){
        (float)chiang_form(SLAB_FIT, SLAB_FIT_C_MIN, SLAB_FIT_C_MAX,
                           clamp_nan(color.r, INV_MIN_COLOR, 1, 0.5), b),
        (float)chiang_form(SLAB_FIT, SLAB_FIT_C_MIN, SLAB_FIT_C_MAX,
                           clamp_nan(color.g, INV_MIN_COLOR, 1, 0.5), b),
        (float)chiang_form(SLAB_FIT, SLAB_FIT_C_MIN, SLAB_FIT_C_MAX,
                           clamp_nan(color.b, INV_MIN_COLOR, 1, 0.5), b)};
}

/* The project's groom fit (tools/hair/mtl_hair_groom fit, docs/hair.md
 * "Volume colour"): the perceived colour C of the preview's ball of fibres in
 * the white furnace as a function of the absorption, per azimuthal roughness
 * of GROOM_BETAS a cubic
 *   x = ln(-ln C) = k0 + k1 u + k2 u^2 + k3 u^3,  u = ln sigma_a,
 * fitted over sigma_a in [GROOM_SIGMA_MIN, GROOM_SIGMA_MAX]; x is interpolated
 * linearly in beta_n between the curves (held at the ends outside
 * [0.1, 1]) and goes on along its tangent outside the absorption range, so
 * that it is monotone and every colour in (0, 1) has one absorption. The
 * inversion solves x(u) = ln(-ln c) by Newton's method kept in a bracket.
 * `mtl_hair_groom fit --spp 512 --batches 8 --seed 1`: colour error over the
 * 108 fitted points at most 0.0042 (RMS 0.0015); smallest slope dx/du 0.131. */
#define GROOM_NB 9
static const double GROOM_BETAS[GROOM_NB] = {0.1, 0.2, 0.3, 0.45, 0.6, 0.7, 0.8, 0.9, 1.0};
static const double GROOM_FIT[GROOM_NB][4] = {
    {1.17849, 0.29681, -0.11460, -0.006157}, /* beta_n 0.10 */
    {1.17734, 0.29923, -0.11360, -0.006126}, /* beta_n 0.20 */
    {1.17566, 0.30138, -0.11264, -0.006073}, /* beta_n 0.30 */
    {1.17102, 0.30742, -0.11204, -0.006257}, /* beta_n 0.45 */
    {1.15651, 0.31717, -0.10719, -0.005590}, /* beta_n 0.60 */
    {1.14294, 0.32973, -0.10113, -0.004987}, /* beta_n 0.70 */
    {1.12803, 0.34352, -0.09750, -0.004879}, /* beta_n 0.80 */
    {1.09922, 0.36802, -0.08643, -0.003663}, /* beta_n 0.90 */
    {1.07202, 0.39108, -0.07718, -0.002785}, /* beta_n 1.00 */
};
#define GROOM_SIGMA_MIN 0.0007
#define GROOM_SIGMA_MAX 2.0

/* x(u) of one curve, with its tangent outside the fitted range, and dx/du. */
static double groom_curve(const double k[4], double u, double *dx)
{
    double lo = log(GROOM_SIGMA_MIN), hi = log(GROOM_SIGMA_MAX);
    double v = u < lo ? lo : (u > hi ? hi : u);
    double x = k[0] + v * (k[1] + v * (k[2] + v * k[3]));
    *dx = k[1] + v * (2 * k[2] + 3 * k[3] * v);
    return x + *dx * (u - v);
}

/* x(u) at roughness b: the two nearest curves interpolated linearly in b. */
static double groom_x(double u, double b, double *dx)
{
    int i = 0;
    while (i + 2 < GROOM_NB && b > GROOM_BETAS[i + 1])
        i++;
    double f = (b - GROOM_BETAS[i]) / (GROOM_BETAS[i + 1] - GROOM_BETAS[i]);
    f = f < 0 ? 0 : (f > 1 ? 1 : f);
    double d0, d1, x0 = groom_curve(GROOM_FIT[i], u, &d0);
    double x1 = groom_curve(GROOM_FIT[i + 1], u, &d1);
    *dx = (1 - f) * d0 + f * d1;
    return (1 - f) * x0 + f * x1;
}

/* sigma_a whose fitted groom colour is c in [1e-4, 1]. */
static double groom_fit_channel(double c, double b)
{
    if (c >= 1)
        return 0;
    double target = log(-log(c)), lo = log(1e-12), hi = log(INV_MAX_SIGMA), u = -3;
    for (int it = 0; it < 60; it++) {
        double dx, r = groom_x(u, b, &dx) - target;
        if (fabs(r) < 1e-9)
            break;
        if (r > 0)
            hi = u; /* too dark: less absorption */
        else
            lo = u;
        double next = dx > 0 ? u - r / dx : 0.5 * (lo + hi);
        u = (next > lo && next < hi) ? next : 0.5 * (lo + hi);
    }
    return exp(u);
}

/* mtl_hair_sigma_a_from_color (mtl/hair.h). */
mtl_rgb mtl_hair_sigma_a_from_color(mtl_rgb color, float beta_n)
{
    double b = clamp_nan(beta_n, 0.01, 1, 0.3);
    return (mtl_rgb){(float)groom_fit_channel(clamp_nan(color.r, INV_MIN_COLOR, 1, 0.5), b),
                     (float)groom_fit_channel(clamp_nan(color.g, INV_MIN_COLOR, 1, 0.5), b),
                     (float)groom_fit_channel(clamp_nan(color.b, INV_MIN_COLOR, 1, 0.5), b)};
}
