/*
 * microfacet.c - the microfacet core shared by the specular lobes, glass and
 * iridescence (REFERENCES.md sec. 2): anisotropic GGX and Beckmann normal
 * distributions, their Smith Lambda, G1 and height-correlated G2, and
 * visible-normal (VNDF) sampling for both.
 *
 * Conventions: local frame, +z the macro normal; directions unit length. The
 * microfacet width is alpha = r^2 for perceptual roughness r. Anisotropy a
 * in [-1, 1] maps to the two widths after Burley 2012 ("Physically-Based
 * Shading at Disney", sec. 5.4): aspect = sqrt(1 - 0.9 |a|), and for a > 0
 * alpha_x = alpha / aspect, alpha_y = alpha * aspect (highlights stretch
 * along the tangent x); for a < 0 the two are swapped. The product
 * alpha_x alpha_y = alpha^2 stays fixed, so the peak of D does not change.
 *
 * Sampling: GGX by Dupuy & Benyoub 2023 (spherical caps); Beckmann by the
 * exact visible-slope sampler of Heitz & d'Eon 2014 with Jakob's
 * erf-domain Newton inversion (as in Mitsuba), using Giles 2010's
 * single-precision erfinv. Both draw exactly D_wo; microfacet_pdf_visible is
 * that density for both NDFs.
 */
#include "lobe.h"

/* Burley's anisotropy scale: keeps the aspect ratio above sqrt(0.1) at |a| = 1. */
#define ANISO_ASPECT_SCALE 0.9f
/* Lambda for a direction in the tangent plane (Lambda -> Inf there): large
 * enough that G1, G2 are 0 to float precision, small enough that sums of two
 * stay finite. */
#define LAMBDA_MAX 1e18f
/* Stretched tan^2 above this is treated as grazing (LAMBDA_MAX). */
#define TAN2_MAX 1e36f
/* Beckmann D is 0 below this cos^4 (pbrt-v4: tan^2 overflows; exp(-tan^2/a^2)
 * has underflowed long before for any alpha this module allows). */
#define BECKMANN_MIN_COS4 1e-16f
/* Beckmann VNDF: above this stretched cosine the incidence is treated as
 * normal, where the visible slopes are the plain Beckmann slopes and the
 * erf-domain inversion loses precision (Mitsuba: 0.99999). */
#define BECKMANN_NORMAL_COS 0.99999f
/* Beckmann VNDF: uniform numbers are kept this far from 0 and 1, because
 * erfinv(+-1) is infinite (Mitsuba uses 1e-6). */
#define BECKMANN_U_EPS 1e-6f
/* Beckmann VNDF: smallest cosine used by the inversion (tan finite). */
#define BECKMANN_MIN_COS 1e-6f
/* Newton iterations and CDF tolerance of the Beckmann slope inversion. */
#define BECKMANN_NEWTON_MAX 12
#define BECKMANN_NEWTON_TOL 1e-6f
/* Largest float below 1: the domain of erfinv in float. */
#define ERFINV_MAX_ARG 0.99999994f

#define SQRT_PI_INV 0.56418958354775628695f

/*
 * The distribution for perceptual roughness r (NaN -> 0, clamped to [0, 1];
 * alpha = r^2) and anisotropy a (NaN -> 0, clamped to [-1, 1]); see the file
 * comment for the anisotropy map. Both widths are clamped to >= MTL_MIN_ALPHA;
 * *is_delta (if not NULL) is set when max(alpha_x, alpha_y) < MTL_DELTA_ALPHA.
 * Any ndf other than MTL_NDF_BECKMANN is GGX.
 */
microfacet microfacet_make(int ndf, float roughness, float anisotropy, int *is_delta)
{
    microfacet d;
    float r = clampf_nan(roughness, 0, 1, 0);
    float a = clampf_nan(anisotropy, -1, 1, 0);
    float alpha = r * r;
    float aspect = a == 0 ? 1 : sqrtf(1 - ANISO_ASPECT_SCALE * fabsf(a)); /* sqrt(1) = 1 */
    float wide = alpha / aspect, narrow = alpha * aspect;
    d.ndf = ndf == MTL_NDF_BECKMANN ? MTL_NDF_BECKMANN : MTL_NDF_GGX;
    float ax = a >= 0 ? wide : narrow, ay = a >= 0 ? narrow : wide;
    d.alpha_x = ax > MTL_MIN_ALPHA ? ax : MTL_MIN_ALPHA;
    d.alpha_y = ay > MTL_MIN_ALPHA ? ay : MTL_MIN_ALPHA;
    d.inv_alpha_x = 1 / d.alpha_x;
    d.inv_alpha_y = 1 / d.alpha_y;
    if (is_delta)
        *is_delta = wide < MTL_DELTA_ALPHA; /* wide >= narrow */
    return d;
}

/*
 * The normal distribution D(h) for a unit h (0 for h.z <= 0), normalised so
 * that the integral of D(h) h.z over the hemisphere is 1.
 *   GGX (Walter et al. 2007 eq. 33, in the anisotropic form of Heitz 2014):
 *     1 / (pi ax ay (hx^2/ax^2 + hy^2/ay^2 + hz^2)^2)
 *   Beckmann (Walter et al. 2007 eq. 25, anisotropic as in Heitz 2014):
 *     exp(-(hx^2/ax^2 + hy^2/ay^2) / hz^2) / (pi ax ay hz^4)
 */
float microfacet_D(const microfacet *m, vec3 h)
{
    if (!(h.z > 0))
        return 0;
    float sx = h.x * m->inv_alpha_x, sy = h.y * m->inv_alpha_y;
    float norm = MTL_PI * m->alpha_x * m->alpha_y;
    if (m->ndf == MTL_NDF_GGX) {
        float s = sqrf(sx) + sqrf(sy) + sqrf(h.z);
        float d = 1 / (norm * s * s);
        return isfinite(d) ? d : 0;
    }
    float cos2 = sqrf(h.z);
    if (cos2 * cos2 < BECKMANN_MIN_COS4)
        return 0;
    float d = expf(-(sqrf(sx) + sqrf(sy)) / cos2) / (norm * cos2 * cos2);
    return isfinite(d) ? d : 0;
}

/* alpha(phi)^2 tan^2(theta) of w: (ax^2 wx^2 + ay^2 wy^2) / wz^2, the
 * projected roughness of anisotropic Smith masking (Heitz 2014); +Inf in the
 * tangent plane. */
static float stretched_tan2(const microfacet *m, vec3 w)
{
    float t = sqrf(m->alpha_x * w.x) + sqrf(m->alpha_y * w.y);
    float z2 = sqrf(w.z);
    return z2 > 0 ? t / z2 : INFINITY;
}

/* Beckmann Lambda (the exact Smith G1 = 1/(1 + Lambda) of Walter et al. 2007
 * sec. 5.1, with a = 1/(alpha tan)):
 * (erf(a) - 1)/2 + exp(-a^2)/(2 a sqrt(pi)), in double, written with erfc
 * to keep the difference accurate for large a. */
static float beckmann_lambda(float tan2)
{
    double a = 1.0 / sqrt((double)tan2);
    double l = 0.5 * (exp(-a * a) * (double)SQRT_PI_INV / a - erfc(a));
    return l > 0 ? (float)l : 0;
}

/*
 * Smith Lambda(w) of the distribution for direction w (either hemisphere; it
 * depends on |w.z| only). GGX (Heitz 2014):
 * (-1 + sqrt(1 + alpha(phi)^2 tan^2)) / 2; Beckmann: see beckmann_lambda.
 * Finite: at grazing w it is LAMBDA_MAX.
 */
float microfacet_lambda(const microfacet *m, vec3 w)
{
    float x = stretched_tan2(m, w);
    if (!(x > 0))
        return 0; /* normal incidence, or NaN input */
    if (!(x <= TAN2_MAX))
        return LAMBDA_MAX;
    if (m->ndf == MTL_NDF_GGX) /* (sqrt(1+x) - 1)/2 without the cancellation */
        return x / (2 * (sqrtf(1 + x) + 1));
    return beckmann_lambda(x);
}

/* Smith masking G1(w) = 1 / (1 + Lambda(w)) (Heitz 2014), in [0, 1].
 * The facet back-facing test chi+(w.m) is the caller's. */
float microfacet_G1(const microfacet *m, vec3 w)
{
    return 1 / (1 + microfacet_lambda(m, w));
}

/* Height-correlated masking-shadowing 1 / (1 + Lambda(wo) + Lambda(wi))
 * (Heitz 2014), used for reflection and transmission alike (as pbrt-v4
 * does), in [0, 1]. */
float microfacet_G2(const microfacet *m, vec3 wo, vec3 wi)
{
    return 1 / (1 + microfacet_lambda(m, wo) + microfacet_lambda(m, wi));
}

/*
 * Visible-normal density D_wo(h) = G1(wo) max(0, wo.h) D(h) / wo.z
 * (the distribution of visible normals, Heitz 2014), for unit h in the
 * upper hemisphere; a wo below the surface is flipped first (the density
 * microfacet_sample_visible draws). 0 for wo.z = 0 or h.z <= 0.
 */
float microfacet_pdf_visible(const microfacet *m, vec3 wo, vec3 h)
{
    if (!(h.z > 0) || !(wo.z != 0))
        return 0;
    if (wo.z < 0)
        wo = v3_neg(wo);
    float cos_oh = v3_dot(wo, h);
    if (!(cos_oh > 0))
        return 0;
    float p = microfacet_G1(m, wo) * cos_oh * microfacet_D(m, h) / wo.z;
    return isfinite(p) ? p : 0;
}

static vec3 ggx_sample_visible(const microfacet *m, vec3 wo, float u0, float u1)
{
    return v3_normalize(ggx_visible_unnormalized(m, wo, u0, u1));
}

/* Single-precision inverse error function of x in (-1, 1), by Giles 2010
 * ("Approximating the erfinv function", GPU Computing Gems Jade, sec. 10):
 * two polynomials in w = -log(1 - x^2), relative error ~ 1e-7. */
static float erfinv(float x)
{
    x = clampf_nan(x, -ERFINV_MAX_ARG, ERFINV_MAX_ARG, 0);
    float w = -logf((1 - x) * (1 + x)), p;
    if (w < 5) {
        w -= 2.5f;
        p = 2.81022636e-08f;
        p = 3.43273939e-07f + p * w;
        p = -3.5233877e-06f + p * w;
        p = -4.39150654e-06f + p * w;
        p = 0.00021858087f + p * w;
        p = -0.00125372503f + p * w;
        p = -0.00417768164f + p * w;
        p = 0.246640727f + p * w;
        p = 1.50140941f + p * w;
    } else {
        w = sqrtf(w) - 3;
        p = -0.000200214257f;
        p = 0.000100950558f + p * w;
        p = 0.00134934322f + p * w;
        p = -0.00367342844f + p * w;
        p = 0.00573950773f + p * w;
        p = -0.0076224613f + p * w;
        p = 0.00943887047f + p * w;
        p = 1.00167406f + p * w;
        p = 2.83297682f + p * w;
    }
    return p * x;
}

/* The unit-roughness visible-slope CDF (Heitz & d'Eon 2014, Beckmann) in the erf
 * domain b = erf(x): C(b) = norm (1 + b + tan exp(-x^2)/sqrt(pi)); writes
 * dC/db = norm (1 - x tan) (Jakob's parameterisation, as in Mitsuba). */
static float slope_cdf(float b, float tan_t, float norm, float *deriv)
{
    float x = erfinv(b);
    *deriv = norm * (1 - x * tan_t);
    return norm * (1 + b + SQRT_PI_INV * tan_t * expf(-x * x));
}

/* Slope x~ along the projected incidence, for alpha = 1 and incidence angle
 * theta (cos_t, sin_t > 0): inverts C(b) = u by safeguarded Newton from
 * Jakob's fitted initial guess, in the erf domain b in [-1, erf(cot)]. */
static float beckmann_slope_x(float cos_t, float sin_t, float u)
{
    float tan_t = sin_t / cos_t, cot_t = cos_t / sin_t;
    float lo = -1, hi = erff(cot_t);
    float norm = 1 / (1 + hi + SQRT_PI_INV * tan_t * expf(-cot_t * cot_t));
    float theta = acosf(cos_t);
    float fit = 1 + theta * (-0.876f + theta * (0.4265f - 0.0594f * theta));
    float b = hi - (1 + hi) * powf(1 - u, fit);
    for (int it = 0; it < BECKMANN_NEWTON_MAX; it++) {
        if (!(b >= lo && b <= hi))
            b = 0.5f * (lo + hi); /* bisection fallback (also catches NaN) */
        float deriv, value = slope_cdf(b, tan_t, norm, &deriv) - u;
        if (fabsf(value) < BECKMANN_NEWTON_TOL)
            break;
        if (value > 0)
            hi = b;
        else
            lo = b;
        b -= value / deriv;
    }
    if (!(b >= lo && b <= hi))
        b = 0.5f * (lo + hi);
    return erfinv(b);
}

/* Beckmann VNDF sample (Heitz & d'Eon 2014, sec. 4): stretch wo, sample the
 * alpha = 1 visible slopes for the stretched incidence, rotate them to its
 * azimuth, unstretch, and turn the slope into a normal. wo.z >= 0. */
static vec3 beckmann_sample_visible(const microfacet *m, vec3 wo, float u0, float u1)
{
    vec3 v = v3_normalize(v3(m->alpha_x * wo.x, m->alpha_y * wo.y, wo.z));
    float ua = clampf(u0, BECKMANN_U_EPS, 1 - BECKMANN_U_EPS);
    float ub = clampf(u1, BECKMANN_U_EPS, 1 - BECKMANN_U_EPS);
    float sx, sy, sin_t = sqrtf(sqrf(v.x) + sqrf(v.y));
    float cos_phi = 1, sin_phi = 0;
    if (v.z >= BECKMANN_NORMAL_COS || !(sin_t > 0)) {
        /* normal incidence: slope radius sqrt(-log(1 - u)), Walter 2007 eq. 28 */
        float r = sqrtf(-logf(1 - ua));
        sx = r * cosf(2 * MTL_PI * ub);
        sy = r * sinf(2 * MTL_PI * ub);
    } else {
        float cos_t = v.z > BECKMANN_MIN_COS ? v.z : BECKMANN_MIN_COS; /* fmaxf, no libm call */
        sx = beckmann_slope_x(cos_t, sin_t, ua);
        sy = erfinv(2 * ub - 1); /* the orthogonal slope is plain Gaussian */
        cos_phi = v.x / sin_t;
        sin_phi = v.y / sin_t;
    }
    float rx = cos_phi * sx - sin_phi * sy, ry = sin_phi * sx + cos_phi * sy;
    return v3_normalize(v3(-m->alpha_x * rx, -m->alpha_y * ry, 1));
}

/*
 * Sample a microfacet normal h with density microfacet_pdf_visible(m, wo, h).
 * wo may be below the surface: the flipped direction is used. u0, u1 in
 * [0, 1) (clamped). Always returns a unit normal with h.z > 0.
 */
vec3 microfacet_sample_visible(const microfacet *m, vec3 wo, float u0, float u1)
{
    float a = clampf_nan(u0, 0, 1, 0), b = clampf_nan(u1, 0, 1, 0);
    if (wo.z < 0)
        wo = v3_neg(wo);
    vec3 h = m->ndf == MTL_NDF_BECKMANN ? beckmann_sample_visible(m, wo, a, b)
                                        : ggx_sample_visible(m, wo, a, b);
    return h.z > 0 ? h : v3(0, 0, 1);
}

/* reflect_dir(wo, microfacet_sample_visible(m, wo, u0, u1)) for wo.z >= 0,
 * and in *cos (if not NULL) the cosine of wo to that facet normal. For GGX
 * the facet normal n is not made unit first: the mirror direction is
 * 2 (wo.n) n / |n|^2 - wo, one division in place of a square root and a
 * division in series, the same direction to float rounding; the cosine
 * (wo.n) / |n| comes from a square root beside that division. The direction's
 * length is 1 to a few ulp only (test_microfacet measures it): the caller
 * normalises it, or takes it where that is close enough (specular.c,
 * SAMPLE_NEAR_UNIT_MU). */
vec3 microfacet_sample_reflect(const microfacet *m, vec3 wo, float u0, float u1, float *cos)
{
    vec3 wi;
    float c;
    if (m->ndf == MTL_NDF_GGX && wo.z >= 0 &&
        ggx_sample_reflect(m, wo, clampf_nan(u0, 0, 1, 0), clampf_nan(u1, 0, 1, 0), &wi, &c)) {
        if (cos) *cos = c;
        return wi;
    }
    vec3 h = microfacet_sample_visible(m, wo, u0, u1);
    if (cos) *cos = v3_dot(wo, h);
    return reflect_dir(wo, h);
}
