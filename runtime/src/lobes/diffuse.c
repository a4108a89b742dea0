/*
 * runtime/src/lobes/diffuse.c - the diffuse lobe: Lambert at diffuseRoughness
 * 0, energy-preserving Oren-Nayar (EON) above it.
 *
 * EON is Portsmouth, Kutz & Hill 2024, "EON: A practical energy-preserving
 * rough diffuse BRDF" (https://arxiv.org/abs/2410.18026): Fujii's improved
 * Oren-Nayar (FON, https://mimosa-pudica.net/improved-oren-nayar.html) plus a
 * reciprocal compensation lobe, with the compensation albedo written as
 * MaterialX's mx_oren_nayar_compensated_diffuse does (REFERENCES.md sec. 6).
 * The white (rho = 1) lobe has directional albedo exactly 1 at every sigma.
 *
 * Reflection only: both wo and wi must be in the upper hemisphere. Sampling is
 * cosine-weighted (pdf mu_i / pi); EON's CLTC sampling is not implemented.
 */
#include "lobe.h"

/* Fujii's 1/2 - 2/(3 pi): A = 1 / (1 + FON_C1 sigma), B = sigma A (FON). */
#define FON_C1 0.28779340921f
/* EON's 2/3 - 28/(15 pi): <E> = A (1 + FON_C2 sigma) (EON paper, eq. for E_avg). */
#define FON_C2 0.07248821246f
/* Floor on t = max(mu_i, mu_o) in FON's s/t: s <= 1, so f stays below
 * sigma / (pi t) ~ 3e6 and finite when both directions graze (sec. 6). */
#define FON_MIN_T 1e-7f

/* Cosine-weighted direction on the upper hemisphere, pdf z / pi, by Shirley &
 * Chiu's 1997 concentric map of [0, 1)^2 onto the disk, lifted to the
 * hemisphere (Malley's method). NaN inputs are treated as 0. The returned z
 * can be 0 on the disk's rim; callers reject such directions. */
vec3 sample_cosine_hemisphere(float u0, float u1)
{
    float a = 2 * clampf_nan(u0, 0, 1, 0) - 1;
    float b = 2 * clampf_nan(u1, 0, 1, 0) - 1;
    if (a == 0 && b == 0)
        return v3(0, 0, 1);
    float r, s, c, x, y;
    if (fabsf(a) > fabsf(b)) { /* phi = (pi/4)(b/a) */
        r = a;
        sincos_quarter((MTL_PI / 4) * (b / a), &s, &c);
        x = r * c, y = r * s;
    } else { /* phi = pi/2 - (pi/4)(a/b): cos phi = sin, sin phi = cos */
        r = b;
        sincos_quarter((MTL_PI / 4) * (a / b), &s, &c);
        x = r * s, y = r * c;
    }
    return v3(x, y, safe_sqrtf(1 - x * x - y * y));
}

/* G(mu) of the FON directional albedo E(mu) = A + (B / pi) G(mu) (EON paper;
 * REFERENCES.md sec. 6), with S = sin(theta):
 *   G = S (theta - S mu) + (2/3) ((S / mu)(1 - S^3) - S).
 * The 0/0 at mu -> 0 is removed exactly: 1 - S^3 = (1 - S)(1 + S + S^2) and
 * 1 - S = mu^2 / (1 + S), so (S / mu)(1 - S^3) = S mu (1 + S + S^2) / (1 + S). */
static float fon_G(float mu)
{
    mu = clampf(mu, 0, 1);
    float S = safe_sqrtf((1 - mu) * (1 + mu));
    float theta = acos_unit(mu);
    float tail = S * mu * (1 + S + S * S) / (1 + S);
    return S * (theta - S * mu) + (2.0f / 3.0f) * (tail - S);
}

/* The white lobe's 1 - E_FON(mu), divided by sigma A. From E = A + (sigma A / pi) G
 * and 1 - A = sigma A FON_C1 it is FON_C1 - G / pi: no cancellation at small
 * sigma, and >= 0 (G(0) / pi = FON_C1, G(1) = 0). */
static float fon_deficit(float mu)
{
    float d = FON_C1 - fon_G(mu) * MTL_INV_PI;
    return d > 0 ? d : 0;
}

/* FON's s / t (Fujii): s = wi.wo - mu_i mu_o = cos(phi) sin(theta_i) sin(theta_o),
 * t = max(mu_i, mu_o) when s > 0 and 1 otherwise. s is taken from the tangent
 * components, which is the same quantity without the cancellation. */
static float fon_s_over_t(vec3 wo, vec3 wi)
{
    float s = wo.x * wi.x + wo.y * wi.y;
    if (s <= 0)
        return s;
    float t = wo.z > wi.z ? wo.z : wi.z;
    return s / (t > FON_MIN_T ? t : FON_MIN_T);
}

/* f(wo, wi) for directions already known to be in the upper hemisphere:
 *   f = (rho / pi) A (1 + sigma s/t)                        (FON)
 *     + (rho_ms / pi) (1 - E(mu_i)) (1 - E(mu_o)) / (1 - <E>)   (EON compensation)
 * where 1 - E(mu) = sigma A d(mu) (fon_deficit) and 1 - <E> = sigma A (FON_C1 - FON_C2).
 * d_o, d_i are diffuse_deficit(s, wo.z), diffuse_deficit(s, wi.z).
 * sigma = 0 is Lambert, bit for bit. */
static inline rgb diffuse_value(const diffuse_state *s, vec3 wo, vec3 wi, float d_o, float d_i)
{
    if (s->sigma == 0)
        return rgb_scale(s->albedo, MTL_INV_PI);
    float single = s->A * (1 + s->sigma * fon_s_over_t(wo, wi));
    single = single > 0 ? single : 0;
    /* (1 - E_i)(1 - E_o) / (1 - <E>) = sigma A d_i d_o / (FON_C1 - FON_C2). */
    float comp = s->sigma * s->A * d_i * d_o / (FON_C1 - FON_C2);
    rgb f = rgb_add(rgb_scale(s->albedo, single), rgb_scale(s->rho_ms, comp));
    return rgb_scale(f, MTL_INV_PI);
}

/* EON's per-direction term fon_deficit(mu) (0 for Lambert, which does not use
 * it, and for mu <= 0, where the lobe is 0): the one costly part of the lobe
 * (an acos, two square roots and a division) and a function of one direction,
 * so the dispatcher computes it once per direction and passes it to the
 * *_deficit forms below, which give bit for bit what diffuse_eval,
 * diffuse_sample and diffuse_weight give. */
float diffuse_deficit(const diffuse_state *s, float mu)
{
    if (s->sigma == 0 || !(mu > 0))
        return 0;
    return fon_deficit(mu);
}

/* MaterialX's EON compensation albedo rho^2 <E> / (1 - rho (1 - <E>)) for one
 * channel; the denominator is >= <E> > 0.8 since rho <= 1. */
static float rho_ms(float rho, float e_avg, float one_minus_avg)
{
    return rho * rho * e_avg / (1 - rho * one_minus_avg);
}

/* Clamp diffuseGain * diffuseColor into an albedo in [0, 1] and diffuseRoughness
 * into sigma in [0, 1]; precompute Fujii's A, B, the average white albedo <E> and
 * MaterialX's compensation albedo rho_ms = rho^2 <E> / (1 - rho (1 - <E>)).
 * Returns REFLECTION | DIFFUSE, or 0 for a black lobe. */
int diffuse_setup(diffuse_state *s, const mtl_params *p)
{
    float gain = clampf_nan(p->diffuseGain, 0, 1, 0);
    s->albedo = rgb_make(gain * clampf_nan(p->diffuseColor.r, 0, 1, 0),
                         gain * clampf_nan(p->diffuseColor.g, 0, 1, 0),
                         gain * clampf_nan(p->diffuseColor.b, 0, 1, 0));
    s->sigma = clampf_nan(p->diffuseRoughness, 0, 1, 0);
    if (s->sigma == 0) { /* Lambert: the values below at sigma = 0, exactly, without
                            their four divisions */
        s->A = 1, s->B = 0, s->E_avg = 1;
        s->rho_ms = rgb_mul(s->albedo, s->albedo);
    } else {
        s->A = 1 / (1 + FON_C1 * s->sigma);
        s->B = s->sigma * s->A;
        s->E_avg = s->A * (1 + FON_C2 * s->sigma);
        float one_minus_avg = s->sigma * s->A * (FON_C1 - FON_C2);
        s->rho_ms = rgb_make(rho_ms(s->albedo.r, s->E_avg, one_minus_avg),
                             rho_ms(s->albedo.g, s->E_avg, one_minus_avg),
                             rho_ms(s->albedo.b, s->E_avg, one_minus_avg));
    }
    if (s->albedo.r <= 0 && s->albedo.g <= 0 && s->albedo.b <= 0)
        return 0;
    return MTL_BSDF_REFLECTION | MTL_BSDF_DIFFUSE;
}

/* diffuse_eval with d_o = diffuse_deficit(s, wo.z), d_i = diffuse_deficit(s, wi.z). */
void diffuse_eval_deficit(const diffuse_state *s, vec3 wo, vec3 wi, float d_o, float d_i,
                          lobe_eval *out)
{
    if (!(wo.z > 0 && wi.z > 0)) {
        out->f = rgb_gray(0);
        out->pdf = out->pdf_rev = 0;
        return;
    }
    out->f = diffuse_value(s, wo, wi, d_o, d_i);
    out->pdf = wi.z * MTL_INV_PI;
    out->pdf_rev = wo.z * MTL_INV_PI;
}

/* Value, pdf mu_i / pi and reverse pdf mu_o / pi; zeros unless both wo and
 * wi are strictly above the surface. */
void diffuse_eval(const diffuse_state *s, vec3 wo, vec3 wi, mtl_transport mode, lobe_eval *out)
{
    if (s->sigma == 0) { /* Lambert (and subsurface's Lambert): no terms to work out */
        diffuse_eval_deficit(s, wo, wi, 0, 0, out);
        return;
    }
    diffuse_eval_deficit(s, wo, wi, diffuse_deficit(s, wo.z), diffuse_deficit(s, wi.z), out);
}

/* The direction, pdf (mu_i / pi), reverse pdf (mu_o / pi) and flags of a
 * cosine-sampled reflection, the sampling of every cosine-sampled lobe; f is
 * left 0 for the lobe to fill. Returns 0 with a zeroed record for wo on or
 * below the surface and for the measure-zero rim of the disk. */
int sample_cosine_reflection(vec3 wo, float u0, float u1, lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 1};
    *out = zero;
    vec3 wi = sample_cosine_hemisphere(u0, u1);
    if (!(wo.z > 0 && wi.z > 0))
        return 0;
    out->wi = wi;
    out->pdf = wi.z * MTL_INV_PI;
    out->pdf_rev = wo.z * MTL_INV_PI;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_DIFFUSE;
    return 1;
}

/* The pdf of sample_cosine_reflection: mu_i / pi when both directions are
 * above the surface, else 0. */
float cosine_reflection_pdf(vec3 wo, vec3 wi)
{
    return (wo.z > 0 && wi.z > 0) ? wi.z * MTL_INV_PI : 0;
}

/* diffuse_sample with d_o = diffuse_deficit(s, wo.z); writes the sampled
 * direction's diffuse_deficit(s, wi.z) to *d_i (0 when nothing is sampled). */
int diffuse_sample_deficit(const diffuse_state *s, vec3 wo, const float u[3], float d_o,
                           lobe_sample *out, float *d_i)
{
    *d_i = 0;
    if (!sample_cosine_reflection(wo, u[0], u[1], out))
        return 0;
    *d_i = diffuse_deficit(s, out->wi.z);
    out->f = diffuse_value(s, wo, out->wi, d_o, *d_i);
    return 1;
}

/* Cosine-weighted sample of wi (u[0], u[1]); see sample_cosine_reflection. */
int diffuse_sample(const diffuse_state *s, vec3 wo, const float u[3], mtl_transport mode,
                   lobe_sample *out)
{
    float d_i;
    return diffuse_sample_deficit(s, wo, u, diffuse_deficit(s, wo.z), out, &d_i);
}

/* mu_i / pi when both directions are above the surface, else 0. */
float diffuse_pdf(const diffuse_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    return cosine_reflection_pdf(wo, wi);
}

/* diffuse_weight with d_o = diffuse_deficit(s, wo.z). */
float diffuse_weight_deficit(const diffuse_state *s, vec3 wo, float d_o)
{
    if (!(wo.z > 0))
        return 0;
    if (s->sigma == 0) /* Lambert: the albedo itself, without EON's acos */
        return sanitize_nonneg(rgb_luminance(s->albedo));
    float k = s->sigma * s->A * d_o;
    rgb e = rgb_add(rgb_scale(s->albedo, 1 - k), rgb_scale(s->rho_ms, k));
    return sanitize_nonneg(rgb_luminance(e));
}

/* Luminance of EON's directional albedo at mu_o,
 * E(mu_o) = rho E_FON(mu_o) + rho_ms (1 - E_FON(mu_o)) (EON paper; REFERENCES.md
 * sec. 6); rho itself at sigma = 0. 0 for wo on or below the surface. */
float diffuse_weight(const diffuse_state *s, vec3 wo)
{
    return diffuse_weight_deficit(s, wo, diffuse_deficit(s, wo.z));
}
