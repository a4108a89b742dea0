/*
 * glass.c - the glass lobe: a rough dielectric interface with one IOR for
 * reflection and refraction (REFERENCES.md sec. 10), after Walter et al. 2007
 * ("Microfacet Models for Refraction through Rough Surfaces") with the
 * details of pbrt-v4's DielectricBxDF: generalised half vector, back-facing
 * facet rejection, VNDF sampling, reflection or refraction chosen by the
 * gain-weighted Fresnel, TIR continuity, and the radiance/importance
 * asymmetry of refraction.
 *
 * eta = glassIor is inside (-z) over outside (+z). For a pair (wo, wi) on
 * opposite sides, eta' = eta when wo is outside, 1/eta when inside.
 *   reflection:   f_r = rg F D G2 / (4 |mu_o mu_i|)                (Walter eq. 20)
 *   transmission: f_t = tg c D G2 (1 - F) |wi.m| |wo.m|
 *                       / (|mu_o mu_i| (wi.m + wo.m / eta')^2)     (Walter eq. 21)
 *                 and / eta'^2 in radiance mode (Veach 1997 sec. 5.2).
 * with rg = reflectionGain, tg = refractionGain, c = refractionColor, G2 the
 * height-correlated Smith term for both (as pbrt-v4). Sampling chooses
 * reflection with probability P_R = rg F / (rg F + tg lum(c) (1 - F)).
 *
 * Regimes: |eta - 1| < GLASS_INDEX_MATCH_EPS is a pass-through (delta
 * transmission wi = -wo, no reflection); alpha < MTL_DELTA_ALPHA is a smooth
 * interface (delta reflection and refraction, probabilities as above).
 */
#include "lobe.h"

/* |eta - 1| below this is index-matched: the transmission half vector
 * degenerates (wi = -wo) and f, pdf blow up (REFERENCES.md sec. 10). */
#define GLASS_INDEX_MATCH_EPS 1e-3f
/* IOR range kept by setup (schema: [1, 4]; inverted IORs such as 1/1.5 are
 * valid interfaces seen from the other side). */
#define GLASS_MIN_IOR 0.1f
#define GLASS_MAX_IOR 10.0f
/* Squared length below which a generalised half vector is degenerate. For
 * |eta - 1| >= 1e-3 it is at least (1e-3)^2 for opposite-side pairs. */
#define GLASS_MIN_HALF_LEN2 1e-12f

/* Weight of refraction used to choose between the events: tg lum(c). */
static float refraction_weight(const glass_state *s)
{
    return s->refraction_gain * rgb_luminance(s->refraction_color);
}

/*
 * Set up the glass lobe from reflectionGain, refractionGain, refractionColor
 * (clamped to [0, 1], NaN -> 0), glassRoughness, glassAnisotropy (GGX) and
 * glassIor (clamped to [0.1, 10], NaN -> 1.5). Returns the flags the lobe can
 * produce (REFLECTION and/or TRANSMISSION, with GLOSSY or SPECULAR), 0 when
 * both gains are zero.
 */
int glass_setup(glass_state *s, const mtl_params *p)
{
    s->mf = microfacet_make(MTL_NDF_GGX, p->glassRoughness, p->glassAnisotropy, &s->is_delta);
    s->eta = clampf_nan(p->glassIor, GLASS_MIN_IOR, GLASS_MAX_IOR, 1.5f);
    s->index_matched = fabsf(s->eta - 1) < GLASS_INDEX_MATCH_EPS;
    s->reflection_gain = clampf_nan(p->reflectionGain, 0, 1, 0);
    s->refraction_gain = clampf_nan(p->refractionGain, 0, 1, 0);
    s->refraction_color = rgb_make(clampf_nan(p->refractionColor.r, 0, 1, 0),
                                   clampf_nan(p->refractionColor.g, 0, 1, 0),
                                   clampf_nan(p->refractionColor.b, 0, 1, 0));
    int transmits = s->refraction_gain > 0 && rgb_any_positive(s->refraction_color);
    if (s->index_matched)
        return transmits ? MTL_BSDF_TRANSMISSION | MTL_BSDF_SPECULAR : 0;
    int flags = (s->reflection_gain > 0 ? MTL_BSDF_REFLECTION : 0) |
                (transmits ? MTL_BSDF_TRANSMISSION : 0);
    if (!flags)
        return 0;
    return flags | (s->is_delta ? MTL_BSDF_SPECULAR : MTL_BSDF_GLOSSY);
}

/* Probabilities of reflection and refraction for Fresnel F; 0 when neither
 * event carries energy. */
static int event_probs(const glass_state *s, float F, float *pr, float *pt)
{
    float r = s->reflection_gain * F, t = refraction_weight(s) * (1 - F);
    *pr = *pt = 0;
    if (!(r + t > 0))
        return 0;
    *pr = r / (r + t);
    *pt = t / (r + t);
    return 1;
}

/* The geometry of a pair (wo, wi). */
typedef struct glass_pair {
    vec3 m;        /* generalised half vector, upper hemisphere */
    float etap;    /* eta' (1 for reflection) */
    float cos_om;  /* wo.m */
    float cos_im;  /* wi.m */
    int reflect;
} glass_pair;

/* Walter et al. 2007 eq. 16: m = normalize(eta' wi + wo), flipped to +z;
 * 0 when degenerate or when either direction sees the back of the facet
 * (the chi+ terms of eqs. 20-21). */
static int glass_geometry(const glass_state *s, vec3 wo, vec3 wi, glass_pair *g)
{
    if (!(wo.z != 0) || !(wi.z != 0))
        return 0;
    g->reflect = (wo.z > 0) == (wi.z > 0);
    g->etap = g->reflect ? 1 : (wo.z > 0 ? s->eta : 1 / s->eta);
    vec3 h = v3_add(v3_scale(wi, g->etap), wo);
    if (!(v3_dot(h, h) >= GLASS_MIN_HALF_LEN2))
        return 0;
    g->m = v3_normalize(h);
    if (g->m.z < 0)
        g->m = v3_neg(g->m);
    g->cos_om = v3_dot(wo, g->m);
    g->cos_im = v3_dot(wi, g->m);
    return g->m.z > 0 && g->cos_om * wo.z > 0 && g->cos_im * wi.z > 0;
}

/* f for a valid pair (Walter et al. 2007 eqs. 20 and 21). */
static rgb glass_value(const glass_state *s, vec3 wo, vec3 wi, mtl_transport mode,
                       const glass_pair *g)
{
    float dg = microfacet_D(&s->mf, g->m) * microfacet_G2(&s->mf, wo, wi);
    float cos2 = fabsf(wo.z * wi.z);
    if (g->reflect)
        return rgb_gray(s->reflection_gain * fresnel_dielectric(g->cos_om, s->eta) * dg /
                        (4 * cos2));
    /* F of a refraction pair is the same from both sides; take it from the
     * direction on the less dense side, where it is well conditioned (from
     * the denser side 1 - F has an infinite slope at the critical angle), so
     * that f(wo, wi) and f(wi, wo) use the very same F. */
    int wo_in_rarer = (wo.z > 0) == (s->eta > 1);
    float F = fresnel_dielectric(wo_in_rarer ? g->cos_om : g->cos_im, s->eta);
    float denom = sqrf(g->cos_im + g->cos_om / g->etap);
    float ft = dg * (1 - F) * fabsf(g->cos_im * g->cos_om) / (cos2 * denom);
    if (mode == MTL_TRANSPORT_RADIANCE)
        ft /= sqrf(g->etap); /* radiance is compressed by eta'^2 across the interface */
    return rgb_scale(s->refraction_color, s->refraction_gain * ft);
}

/* pdf for a valid pair: the VNDF density times the Jacobian of the event
 * (1 / (4 |wo.m|) for reflection, |wi.m| / (wi.m + wo.m/eta')^2 for
 * refraction; Walter et al. 2007 eqs. 14 and 17) times its probability. */
static float glass_pair_pdf(const glass_state *s, vec3 wo, const glass_pair *g)
{
    float pr, pt;
    if (!event_probs(s, fresnel_dielectric(g->cos_om, s->eta), &pr, &pt))
        return 0;
    float pv = microfacet_pdf_visible(&s->mf, wo, g->m);
    if (g->reflect)
        return pv * pr / (4 * fabsf(g->cos_om));
    return pv * pt * fabsf(g->cos_im) / sqrf(g->cos_im + g->cos_om / g->etap);
}

static mtl_transport adjoint(mtl_transport mode)
{
    return mode == MTL_TRANSPORT_RADIANCE ? MTL_TRANSPORT_IMPORTANCE : MTL_TRANSPORT_RADIANCE;
}

/*
 * The pdf of sampling wi from wo (either side of the surface), as
 * glass_sample draws it; 0 for delta and index-matched lobes.
 */
float glass_pdf(const glass_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    glass_pair g;
    if (s->is_delta || s->index_matched || !glass_geometry(s, wo, wi, &g))
        return 0;
    float p = glass_pair_pdf(s, wo, &g);
    return isfinite(p) && p > 0 ? p : 0;
}

/*
 * BSDF value, pdf and reverse pdf for (wo, wi) on either side; the reverse
 * pdf is glass_pdf(wi, wo) in the adjoint mode. Zero for delta and
 * index-matched lobes.
 */
void glass_eval(const glass_state *s, vec3 wo, vec3 wi, mtl_transport mode, lobe_eval *out)
{
    lobe_eval zero = {{0, 0, 0}, 0, 0};
    glass_pair g;
    *out = zero;
    if (s->is_delta || s->index_matched || !glass_geometry(s, wo, wi, &g))
        return;
    out->f = glass_value(s, wo, wi, mode, &g);
    out->pdf = glass_pair_pdf(s, wo, &g);
    out->pdf_rev = glass_pdf(s, wi, wo, adjoint(mode));
    if (!(isfinite(out->f.r) && isfinite(out->f.g) && isfinite(out->f.b) &&
          isfinite(out->pdf) && isfinite(out->pdf_rev)))
        *out = zero;
}

/* Fill a delta record; 0 (and a zeroed record) if it is not finite. */
static int delta_record(vec3 wi, rgb f, float pdf, float pdf_rev, uint32_t flags, float eta,
                        lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0};
    out->wi = wi;
    out->f = f;
    out->pdf = pdf;
    out->pdf_rev = pdf_rev;
    out->flags = flags;
    out->eta = eta;
    if (isfinite(f.r) && isfinite(f.g) && isfinite(f.b) && rgb_any_positive(f) && pdf > 0)
        return 1;
    *out = zero;
    return 0;
}

/* Index-matched pass-through: wi = -wo, f = tg c / |mu_i|, probability 1. */
static int sample_passthrough(const glass_state *s, vec3 wo, lobe_sample *out)
{
    rgb f = rgb_scale(s->refraction_color, s->refraction_gain / fabsf(wo.z));
    return delta_record(v3_neg(wo), f, 1, 1, MTL_BSDF_TRANSMISSION | MTL_BSDF_SPECULAR, 1, out);
}

/* Smooth interface: delta reflection with probability P_R, else delta
 * refraction (f_t = tg c (1 - F) / |mu_i|, / eta'^2 in radiance mode). */
static int sample_smooth(const glass_state *s, vec3 wo, float u, mtl_transport mode,
                         lobe_sample *out)
{
    float F = fresnel_dielectric(wo.z, s->eta), pr, pt;
    if (!event_probs(s, F, &pr, &pt))
        return 0;
    if (u < pr) {
        vec3 wi = v3(-wo.x, -wo.y, wo.z);
        rgb f = rgb_gray(s->reflection_gain * F / fabsf(wi.z));
        return delta_record(wi, f, pr, pr, MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR, 1, out);
    }
    vec3 wi;
    if (!refract_dir(wo, v3(0, 0, 1), s->eta, &wi) || !(wi.z * wo.z < 0))
        return 0;
    float etap = wo.z > 0 ? s->eta : 1 / s->eta;
    float ft = (1 - F) / fabsf(wi.z);
    if (mode == MTL_TRANSPORT_RADIANCE)
        ft /= sqrf(etap);
    /* The reverse event has the same Fresnel (F is symmetric across a
     * refraction pair), hence the same probability. */
    return delta_record(wi, rgb_scale(s->refraction_color, s->refraction_gain * ft), pt, pt,
                        MTL_BSDF_TRANSMISSION | MTL_BSDF_SPECULAR, etap, out);
}

/* Draw the event for the sampled facet m and write the direction; 0 when it
 * fails (no energy, TIR, or the wrong side). */
static int sample_event(const glass_state *s, vec3 wo, vec3 m, float u, vec3 *wi, int *refl)
{
    float pr, pt;
    if (!event_probs(s, fresnel_dielectric(v3_dot(wo, m), s->eta), &pr, &pt))
        return 0;
    *refl = u < pr;
    if (*refl) {
        *wi = v3_normalize(reflect_dir(wo, m));
        return wi->z * wo.z > 0;
    }
    return refract_dir(wo, m, s->eta, wi) && wi->z * wo.z < 0;
}

/*
 * Sample wi from wo (either side): a visible normal of wo (u[0], u[1]), then
 * reflection or refraction through it chosen with u[2]. f, pdf and pdf_rev
 * are glass_eval's for the returned wi. Delta regimes as in the file comment.
 */
int glass_sample(const glass_state *s, vec3 wo, const float u[3], mtl_transport mode,
                 lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0};
    *out = zero;
    if (!(wo.z != 0) || !isfinite(wo.x + wo.y + wo.z))
        return 0;
    if (s->index_matched)
        return sample_passthrough(s, wo, out);
    if (s->is_delta)
        return sample_smooth(s, wo, u[2], mode, out);
    vec3 m = microfacet_sample_visible(&s->mf, wo, u[0], u[1]), wi;
    int refl;
    lobe_eval e;
    if (!sample_event(s, wo, m, u[2], &wi, &refl))
        return 0;
    glass_eval(s, wo, wi, mode, &e);
    if (!(e.pdf > 0))
        return 0;
    out->wi = wi;
    out->f = e.f;
    out->pdf = e.pdf;
    out->pdf_rev = e.pdf_rev;
    out->flags = (refl ? MTL_BSDF_REFLECTION : MTL_BSDF_TRANSMISSION) | MTL_BSDF_GLOSSY;
    out->eta = refl ? 1 : (wo.z > 0 ? s->eta : 1 / s->eta);
    return 1;
}

/* Lobe-selection weight: rg F(mu_o) + tg lum(c) (1 - F(mu_o)) with the
 * Fresnel at the macro cosine (from either side); tg lum(c) when
 * index-matched. */
float glass_weight(const glass_state *s, vec3 wo)
{
    if (isnan(wo.z))
        return 0;
    if (s->index_matched)
        return sanitize_nonneg(refraction_weight(s));
    float F = fresnel_dielectric(clampf(wo.z, -1, 1), s->eta);
    return sanitize_nonneg(s->reflection_gain * F + refraction_weight(s) * (1 - F));
}
