/*
 * runtime/src/subsurface/profiles.c - the diffusion profiles: Jensen's dipole,
 * d'Eon's better dipole and Burley's normalized diffusion, with their albedo
 * inversion, radius sampling and radial pdfs (REFERENCES.md sec. 11.1-11.3).
 *
 * Both dipoles are written in one form (mtl/bssrdf.h, mtl_bssrdf_channel):
 *   R(r) = [k_phi (e^{-s dr}/dr - e^{-s dv}/dv)
 *           + k_E (zr (1 + s dr) e^{-s dr}/dr^3 + zv (1 + s dv) e^{-s dv}/dv^3)] / (4 pi)
 * whose energy beyond r has the closed form (with d dd = r dr)
 *   T(r) = k_phi (e^{-s dr} - e^{-s dv}) / (2 s) + k_E (zr/dr e^{-s dr} + zv/dv e^{-s dv}) / 2,
 * so the total T(0), the radial CDF 1 - T(r)/T(0) and its inversion are exact.
 * All set-up and sampling arithmetic is in double; coefficients are stored as float.
 */
#include <math.h>

#include "sss.h"
#include "../lobes/lobe.h"

/* Bisection steps of the dipole inversion on x = sqrt(1 - alpha') in [0, 1]:
 * 2^-44 ~ 6e-14, far below float precision of the stored coefficients. */
#define SSS_BISECT_STEPS 44
/* Safeguarded Newton of the radius sampler: relative tolerance, iteration cap. */
#define SSS_NEWTON_TOL 1e-7
#define SSS_NEWTON_MAX 60

double sss_burley_scale(double A) { return 1.9 - A + 3.5 * (A - 0.8) * (A - 0.8); }

/* Jensen 2001: diffuse Fresnel reflectance fit (Egan & Hilgeman), eq. 5's A. */
static double jensen_boundary(double eta)
{
    double fdr = -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta;
    return (1 + fdr) / (1 - fdr);
}

/* Jensen's closed-form total, Rd = (a'/2)(1 + e^{-(4/3) A sqrt(3(1-a'))}) e^{-sqrt(3(1-a'))}. */
double sss_jensen_total(double alpha_r, double ior)
{
    double A = jensen_boundary(ior), q = sqrt(3 * fmax(0, 1 - alpha_r));
    return 0.5 * alpha_r * (1 + exp(-(4.0 / 3.0) * A * q)) * exp(-q);
}

/* Fresnel moments of the inside of the boundary, C_i = int_0^1 F(mu) mu^i dmu,
 * F the exact dielectric reflectance seen from the medium: F = 1 below the
 * critical cosine mu_c (exact integrals), 8-point Gauss-Legendre above it in
 * mu = mu_c + (1 - mu_c) t^2, which removes F's square-root kink at mu_c. */
static void fresnel_moments(double eta, double *c1, double *c2)
{
    static const double x[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                0.9602898564975363};
    static const double w[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                0.1012285362903763};
    double muc = eta > 1 ? sqrt(1 - 1 / (eta * eta)) : 0;
    double s1 = muc * muc / 2, s2 = muc * muc * muc / 3;
    for (int i = 0; i < 8; i++) {
        double t = 0.5 + 0.5 * (i < 4 ? -x[i] : x[i - 4]), wt = 0.5 * w[i & 3];
        double mu = muc + (1 - muc) * t * t, jac = 2 * (1 - muc) * t;
        double F = fresnel_dielectric((float)-mu, (float)eta);
        s1 += wt * jac * F * mu;
        s2 += wt * jac * F * mu * mu;
    }
    *c1 = s1, *c2 = s2;
}

/* d'Eon 2012 in units of sigma'_t = 1 for reduced albedo a': D = (2 - a')/3,
 * s = sqrt(3 (1 - a') / (2 - a')), zr = 1, ze = 2 D (1 + 3 C2) / (1 - 2 C1),
 * zv = zr + 2 ze; k_phi = a' (1 - 2 C1) / (4 D), k_E = a' (1 - 3 C2) / 2. */
typedef struct deon_unit {
    double s, zv, k_phi, k_E;
} deon_unit;

static deon_unit deon_make(double alpha_r, double c1, double c2)
{
    deon_unit u;
    double D = (2 - alpha_r) / 3;
    u.s = sqrt(3 * fmax(0, 1 - alpha_r) / (2 - alpha_r));
    u.zv = 1 + 4 * D * (1 + 3 * c2) / (1 - 2 * c1);
    u.k_phi = alpha_r * (1 - 2 * c1) / (4 * D);
    u.k_E = alpha_r * (1 - 3 * c2) / 2;
    return u;
}

/* T(0) of a dipole in units of sigma'_t: (e^{-s} - e^{-s zv}) / s written
 * with expm1 so that s -> 0 (a' -> 1) gives zv - 1 without cancellation. */
static double deon_unit_total(const deon_unit *u)
{
    double diff_over_s = u->s > 0 ? exp(-u->s) * -expm1(-u->s * (u->zv - 1)) / u->s : u->zv - 1;
    return u->k_phi * diff_over_s / 2 + u->k_E * (exp(-u->s) + exp(-u->s * u->zv)) / 2;
}

double sss_deon_total(double alpha_r, double ior)
{
    double c1, c2;
    fresnel_moments(ior, &c1, &c2);
    deon_unit u = deon_make(alpha_r, c1, c2);
    return deon_unit_total(&u);
}

/* x in [0, 1] with total(1 - x^2) = A, for a total that falls as x grows. */
static double invert_total(double A, int deon, double ior, double c1, double c2)
{
    double lo = 0, hi = 1;
    for (int i = 0; i < SSS_BISECT_STEPS; i++) {
        double x = 0.5 * (lo + hi), ar = 1 - x * x, t;
        if (deon) {
            deon_unit u = deon_make(ar, c1, c2);
            t = deon_unit_total(&u);
        } else {
            t = sss_jensen_total(ar, ior);
        }
        if (t > A) lo = x; else hi = x;
    }
    return 0.5 * (lo + hi);
}

/* Coefficients shared by both dipoles. The dmfp is the medium's transport
 * mean free path (mtl/bssrdf.h): sigma'_t = 1 / l_d, zr = l_d, and with
 * sigma_tr = s in units of sigma'_t, sigma_tr = s / l_d. */
static void dipole_store(mtl_bssrdf_channel *c, double ld, double alpha_r, double s, double zv_unit,
                         double k_phi_unit, double k_E)
{
    double zr = ld;
    c->sigma_tr = (float)(s / ld);
    c->sigma_t = (float)(1 / ld);
    c->single_albedo = (float)alpha_r;
    c->zr = (float)zr;
    c->zv = (float)(zv_unit * zr);
    c->k_phi = (float)(k_phi_unit / zr); /* k_phi has a 1/D, and D scales with 1/sigma'_t */
    c->k_E = (float)k_E;
}

void sss_setup_jensen(mtl_bssrdf_channel *c, double A, double ld, double ior)
{
    double x = invert_total(A, 0, ior, 0, 0), ar = 1 - x * x;
    double s = sqrt(3.0) * x;
    dipole_store(c, ld, ar, s, 1 + 4 * jensen_boundary(ior) / 3, 0, ar);
}

void sss_setup_deon(mtl_bssrdf_channel *c, double A, double ld, double ior)
{
    double c1, c2;
    fresnel_moments(ior, &c1, &c2);
    double x = invert_total(A, 1, ior, c1, c2);
    deon_unit u = deon_make(1 - x * x, c1, c2);
    dipole_store(c, ld, 1 - x * x, u.s, u.zv, u.k_phi, u.k_E);
}

void sss_setup_burley(mtl_bssrdf_channel *c, double A, double ld)
{
    c->d = (float)(ld / sss_burley_scale(A));
}

/* ------------------------------------------------------------ profiles -- */

static double dipole_profile(const mtl_bssrdf_channel *c, double r)
{
    double s = c->sigma_tr, zr = c->zr, zv = c->zv;
    double dr = sqrt(r * r + zr * zr), dv = sqrt(r * r + zv * zv);
    double er = exp(-s * dr), ev = exp(-s * dv);
    double phi = c->k_phi * (er / dr - ev / dv);
    double E = c->k_E * (zr * (1 + s * dr) * er / (dr * dr * dr) + zv * (1 + s * dv) * ev / (dv * dv * dv));
    return fmax(0, phi + E) / (4 * SSS_PI);
}

double sss_dipole_tail(const mtl_bssrdf_channel *c, double r)
{
    double s = c->sigma_tr, zr = c->zr, zv = c->zv;
    double dr = sqrt(r * r + zr * zr), dv = sqrt(r * r + zv * zv);
    double er = exp(-s * dr), ev = exp(-s * dv);
    double diff = er * -expm1(-s * (zv * zv - zr * zr) / (dv + dr)); /* e^{-s dr} - e^{-s dv} */
    return c->k_phi * diff / (2 * s) + c->k_E * (zr / dr * er + zv / dv * ev) / 2;
}

/* Burley: R = A (e^{-r/d} + e^{-r/(3d)}) / (8 pi d r), r >= 1e-6 d. */
static double burley_profile(const mtl_bssrdf_channel *c, double r)
{
    double d = c->d;
    r = fmax(r, 1e-6 * d);
    return c->albedo * (exp(-r / d) + exp(-r / (3 * d))) / (8 * SSS_PI * d * r);
}

double sss_profile(const mtl_bssrdf_channel *c, int burley, double r)
{
    if (!(c->albedo > 0) || !(r >= 0))
        return 0;
    return burley ? burley_profile(c, r) : dipole_profile(c, r);
}

/* 2 pi r R / A: Burley's (e^{-r/d} + e^{-r/(3d)}) / (4 d); the dipoles' 2 pi r R / T(0). */
double sss_radius_pdf(const mtl_bssrdf_channel *c, int burley, double r)
{
    if (!(c->albedo > 0) || !(r >= 0))
        return 0;
    if (burley)
        return (exp(-r / c->d) + exp(-r / (3 * c->d))) / (4 * c->d);
    double total = sss_dipole_tail(c, 0);
    return total > 0 ? 2 * SSS_PI * r * dipole_profile(c, r) / total : 0;
}

/* Burley: the radial density is the mixture 1/4 Exp(d) + 3/4 Exp(3d); u picks
 * the component and is stretched back to [0, 1) for its inversion. */
static double burley_sample(double d, double u)
{
    if (u < 0.25)
        return -d * log1p(-4 * u);
    return -3 * d * log1p(-(u - 0.25) / 0.75);
}

/* Dipoles: r with T(r) = (1 - u) T(0), by Newton on T (T' = -2 pi r R) kept
 * inside a bracket, bisecting whenever a step leaves it. */
static double dipole_sample(const mtl_bssrdf_channel *c, double u)
{
    double total = sss_dipole_tail(c, 0), target = (1 - u) * total, ld = 1 / c->sigma_tr;
    double lo = 0, hi = ld;
    for (int i = 0; i < 60 && sss_dipole_tail(c, hi) > target; i++)
        lo = hi, hi *= 4;
    double r = fmin(hi, fmax(lo, 0.5 * (lo + hi)));
    for (int i = 0; i < SSS_NEWTON_MAX; i++) {
        double y = sss_dipole_tail(c, r) - target;
        if (y > 0) lo = r; else hi = r;
        double dy = -2 * SSS_PI * r * dipole_profile(c, r);
        double next = dy < 0 ? r - y / dy : 0.5 * (lo + hi);
        if (!(next > lo && next < hi))
            next = 0.5 * (lo + hi);
        if (fabs(next - r) <= SSS_NEWTON_TOL * next || hi - lo <= SSS_NEWTON_TOL * hi)
            return next;
        r = next;
    }
    return r;
}

double sss_sample_radius(const mtl_bssrdf_channel *c, int burley, double u)
{
    if (!(c->albedo > 0))
        return 0;
    u = u >= 0 ? (u < 1 ? u : 1 - 0x1p-53) : 0;
    return burley ? burley_sample(c->d, u) : dipole_sample(c, u);
}

/* rmax: Burley's 1/4 e^{-r/d} + 3/4 e^{-r/(3d)} = tail by Newton from the
 * larger component's root (the function is convex and falling, so Newton from
 * the left of the root converges monotonically); the dipoles via the sampler. */
double sss_rmax(const mtl_bssrdf_channel *c, int burley, double tail)
{
    if (!(c->albedo > 0))
        return 0;
    if (!burley)
        return dipole_sample(c, 1 - tail);
    double d = c->d, r = 3 * d * log(0.75 / tail) * 0.5;
    for (int i = 0; i < 40; i++) {
        double f = 0.25 * exp(-r / d) + 0.75 * exp(-r / (3 * d)) - tail;
        double df = -0.25 / d * exp(-r / d) - 0.25 / d * exp(-r / (3 * d));
        double next = r - f / df;
        if (fabs(next - r) <= 1e-12 * next)
            return next;
        r = next;
    }
    return r;
}
