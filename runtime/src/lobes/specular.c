/*
 * specular.c - the three microfacet specular lobes of PxrSurface (primary
 * specular, rough specular, clearcoat; REFERENCES.md sec. 4). One
 * implementation: a GGX or Beckmann reflection-only BRDF
 *   f = F(wo.m) D(m) G2(wo, wi) / (4 mu_o mu_i),  m = normalize(wo + wi)
 * (Walter et al. 2007 eq. 20 with Heitz 2014's height-correlated G2), for
 * wo, wi both above the surface. F is the artistic face/edge Fresnel, or in
 * physical mode the exact conductor (any k > 0) or dielectric Fresnel per
 * channel times the face colour as a tint. Sampling draws m from the visible
 * normals of wo and reflects; pdf = D_wo(m) / (4 wo.m) = G1(wo) D(m) / (4 mu_o).
 *
 * Below MTL_DELTA_ALPHA the lobe is a mirror: sample returns reflect(wo, n)
 * with f = F(mu_o) / mu_i and discrete probability 1; eval and pdf give 0.
 *
 * The clearcoat's absorption does not tint its own reflection (that light
 * never enters the coat); it is the transmittance specular_coat_transmittance
 * gives the lobes beneath it.
 */
#include "lobe.h"

/* Largest IOR and extinction coefficient kept (schema: n in [0.01, 5], k in
 * [0, 10]); clamping keeps eta^2 and k^2 far from overflow. */
#define SPECULAR_MAX_IOR 100.0f
/* Smallest real IOR: n = 0 would divide by zero in Snell's law. */
#define SPECULAR_MIN_IOR 0.01f
/* Largest Fresnel exponent kept; (1 - mu)^p is already 0 or 1 beyond it. */
#define SPECULAR_MAX_SHAPE 1000.0f
/* Largest absorption (coefficient x thickness) kept: exp(-1e6) is 0 already. */
#define COAT_MAX_ABSORPTION 1e6f
/* Smallest refracted cosine inside the coat: bounds the path length 1/mu'. */
#define COAT_MIN_COS 1e-6f

/* One family's parameters, read from the block by name prefix. */
typedef struct specular_params {
    int32_t mode, ndf;
    rgb face, edge, ior, k;
    float shape, roughness, anisotropy;
} specular_params;

#define SPECULAR_LOAD_(q, p, P)                                    \
    do {                                                           \
        (q).mode = (p)->P##FresnelMode;                            \
        (q).ndf = (p)->P##ModelType;                               \
        (q).face = (p)->P##FaceColor;                              \
        (q).edge = (p)->P##EdgeColor;                              \
        (q).ior = (p)->P##Ior;                                     \
        (q).k = (p)->P##ExtinctionCoeff;                           \
        (q).shape = (p)->P##FresnelShape;                          \
        (q).roughness = (p)->P##Roughness;                         \
        (q).anisotropy = (p)->P##Anisotropy;                       \
    } while (0)

static specular_params family_params(const mtl_params *p, specular_family family)
{
    specular_params q;
    if (family == SPECULAR_ROUGH)
        SPECULAR_LOAD_(q, p, roughSpecular);
    else if (family == SPECULAR_CLEARCOAT)
        SPECULAR_LOAD_(q, p, clearcoat);
    else
        SPECULAR_LOAD_(q, p, specular);
    return q;
}

static rgb rgb_clamp_nan(rgb c, float lo, float hi, float fallback)
{
    return rgb_make(clampf_nan(c.r, lo, hi, fallback), clampf_nan(c.g, lo, hi, fallback),
                    clampf_nan(c.b, lo, hi, fallback));
}

static int rgb_any_positive(rgb c) { return c.r > 0 || c.g > 0 || c.b > 0; }

/* The clearcoat's absorption (coefficient x thickness, per channel) and the
 * real coat IOR used to refract into it: the mean of the clearcoatIor
 * channels, at least 1 (a coat less dense than air would have no refracted
 * path at grazing incidence). Zero absorption for the other families. */
static void setup_coat(specular_state *s, const mtl_params *p, specular_family family)
{
    s->absorption = rgb_gray(0);
    s->coat_eta = 1;
    if (family != SPECULAR_CLEARCOAT)
        return;
    float d = sanitize_nonneg(p->clearcoatThickness);
    rgb sigma = rgb_clamp_nan(p->clearcoatAbsorptionTint, 0, COAT_MAX_ABSORPTION, 0);
    s->absorption = rgb_clamp_nan(rgb_scale(sigma, d), 0, COAT_MAX_ABSORPTION, 0);
    float n = (s->eta.r + s->eta.g + s->eta.b) / 3;
    s->coat_eta = fmaxf(n, 1);
}

/*
 * Set up one specular family from the block parameters (SPECULAR_PRIMARY
 * reads specular*, SPECULAR_ROUGH roughSpecular*, SPECULAR_CLEARCOAT
 * clearcoat* plus clearcoatThickness and clearcoatAbsorptionTint). Every
 * value is clamped (colours to [0, 1], IOR to [0.01, 100], k to [0, 100],
 * NaN to the schema default or 0). Returns MTL_BSDF_REFLECTION | GLOSSY, or
 * | SPECULAR for a delta lobe, or 0 when the Fresnel colours are black.
 */
int specular_setup(specular_state *s, const mtl_params *p, specular_family family)
{
    specular_params q = family_params(p, family);
    s->mf = microfacet_make(q.ndf, q.roughness, q.anisotropy, &s->is_delta);
    s->fresnel_mode = q.mode == MTL_FRESNEL_PHYSICAL ? MTL_FRESNEL_PHYSICAL : MTL_FRESNEL_ARTISTIC;
    s->face = rgb_clamp_nan(q.face, 0, 1, 0);
    s->edge = rgb_clamp_nan(q.edge, 0, 1, 0);
    s->shape = clampf_nan(q.shape, 0, SPECULAR_MAX_SHAPE, 5);
    s->eta = rgb_clamp_nan(q.ior, SPECULAR_MIN_IOR, SPECULAR_MAX_IOR, 1.5f);
    s->k = rgb_clamp_nan(q.k, 0, SPECULAR_MAX_IOR, 0);
    s->is_conductor = rgb_any_positive(s->k);
    setup_coat(s, p, family);
    int lit = rgb_any_positive(s->face) ||
              (s->fresnel_mode == MTL_FRESNEL_ARTISTIC && rgb_any_positive(s->edge));
    if (!lit)
        return 0;
    return MTL_BSDF_REFLECTION | (s->is_delta ? MTL_BSDF_SPECULAR : MTL_BSDF_GLOSSY);
}

/* The lobe's Fresnel at the cosine c between wo and the facet normal. */
static rgb specular_fresnel(const specular_state *s, float c)
{
    if (s->fresnel_mode == MTL_FRESNEL_ARTISTIC)
        return fresnel_artistic(c, s->face, s->edge, s->shape);
    rgb F = s->is_conductor ? fresnel_conductor(c, s->eta, s->k)
                            : rgb_make(fresnel_dielectric(c, s->eta.r),
                                       fresnel_dielectric(c, s->eta.g),
                                       fresnel_dielectric(c, s->eta.b));
    return rgb_mul(F, s->face);
}

static int eval_is_finite(const lobe_eval *e)
{
    return isfinite(e->f.r) && isfinite(e->f.g) && isfinite(e->f.b) && isfinite(e->pdf) &&
           isfinite(e->pdf_rev);
}

/* GGX in closed form, without Lambda's divisions: with h = wo + wi (not
 * normalised), l2 = |h|^2 and s_u = (hx/ax)^2 + (hy/ay)^2 + hz^2,
 * D(h/|h|) = l2^2 / (pi ax ay s_u^2); with S_w = sqrt(w.z^2 + (ax wx)^2 + (ay wy)^2),
 * 1 + Lambda(w) = (w.z + S_w) / (2 w.z) (Heitz 2014 eq. 72 rewritten), so
 *   4 mu_o mu_i (1 + Lo + Li) = 2 (mu_i S_o + mu_o S_i),  4 mu_o (1 + Lo) = 2 (mu_o + S_o)
 * (the form of Filament's V_SmithGGXCorrelated, anisotropic). The cosine of wo
 * to the half vector is |h| / 2 for unit wo, wi. Three independent divisions
 * and three square roots in all. */
static void specular_eval_ggx(const specular_state *s, vec3 wo, vec3 wi, lobe_eval *out)
{
    const microfacet *m = &s->mf;
    vec3 h = v3_add(wo, wi);
    /* The facet must face both directions (the chi+ terms of D and G2). It
     * always does in exact arithmetic; when the directions nearly oppose
     * each other along the horizon, h = wo + wi is mostly rounding, and a
     * half vector that either direction sees from behind has no value. */
    if (!(v3_dot(wo, h) > 0) || !(v3_dot(wi, h) > 0))
        return;
    float l2 = v3_dot(h, h);
    float hx = h.x * m->inv_alpha_x, hy = h.y * m->inv_alpha_y;
    float su = hx * hx + hy * hy + h.z * h.z;
    float ox = m->alpha_x * wo.x, oy = m->alpha_y * wo.y;
    float ix = m->alpha_x * wi.x, iy = m->alpha_y * wi.y;
    float so = sqrtf(wo.z * wo.z + ox * ox + oy * oy);
    float si = sqrtf(wi.z * wi.z + ix * ix + iy * iy);
    float dn = MTL_PI * m->alpha_x * m->alpha_y * su * su, num = l2 * l2;
    rgb F = specular_fresnel(s, 0.5f * sqrtf(l2));
    out->f = rgb_scale(F, num / (dn * 2 * (wi.z * so + wo.z * si)));
    out->pdf = num / (dn * 2 * (wo.z + so));
    out->pdf_rev = num / (dn * 2 * (wi.z + si));
}

/* Any NDF, through microfacet.c: D, Lambda(wo) and Lambda(wi) once each,
 * G2 = 1 / (1 + Lo + Li). The reflection pdf of w is D_w(m) / (4 w.m) =
 * G1(w) D(m) / (4 w.z), G1 = 1 / (1 + L) (Heitz 2018's VNDF pdf with the
 * reflection Jacobian of Walter et al. 2007 eq. 14); the w.m factors cancel
 * analytically, and leaving them out keeps pdf(wo, wi) and pdf(wi, wo) one
 * expression, whatever the rounding of |wo| and |wi|. */
static void specular_eval_general(const specular_state *s, vec3 wo, vec3 wi, lobe_eval *out)
{
    vec3 m = v3_normalize(v3_add(wo, wi));
    float cos_om = v3_dot(wo, m);
    if (!(m.z > 0) || !(cos_om > 0))
        return;
    float d = microfacet_D(&s->mf, m);
    float lo = microfacet_lambda(&s->mf, wo), li = microfacet_lambda(&s->mf, wi);
    out->f = rgb_scale(specular_fresnel(s, cos_om), d / ((1 + lo + li) * 4 * wo.z * wi.z));
    out->pdf = d / ((1 + lo) * 4 * wo.z);
    out->pdf_rev = d / ((1 + li) * 4 * wi.z);
}

/*
 * BSDF value, pdf and reverse pdf for (wo, wi): zero unless both are strictly
 * above the surface and the lobe is not a delta lobe. The mode is unused
 * (reflection is symmetric).
 */
void specular_eval(const specular_state *s, vec3 wo, vec3 wi, mtl_transport mode,
                   lobe_eval *out)
{
    lobe_eval zero = {{0, 0, 0}, 0, 0};
    *out = zero;
    if (s->is_delta || !(wo.z > 0) || !(wi.z > 0))
        return;
    if (s->mf.ndf == MTL_NDF_GGX)
        specular_eval_ggx(s, wo, wi, out);
    else
        specular_eval_general(s, wo, wi, out);
    if (!eval_is_finite(out))
        *out = zero;
}

/* The mirror of a delta lobe: wi = reflect(wo, n), f = F(mu_o) / mu_i. */
static int specular_sample_delta(const specular_state *s, vec3 wo, lobe_sample *out)
{
    rgb F = specular_fresnel(s, wo.z);
    if (!rgb_any_positive(F))
        return 0;
    out->wi = v3(-wo.x, -wo.y, wo.z);
    out->f = rgb_scale(F, 1 / wo.z);
    out->pdf = out->pdf_rev = 1;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR;
    out->eta = 1;
    if (!(isfinite(out->f.r) && isfinite(out->f.g) && isfinite(out->f.b))) {
        lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0};
        *out = zero;
        return 0;
    }
    return 1;
}

/*
 * Sample wi from wo (above the surface) with u[0], u[1]: a visible normal,
 * then the mirror direction; rejected (0) when it lands below the surface.
 * f, pdf and pdf_rev are specular_eval's for the returned wi.
 */
int specular_sample(const specular_state *s, vec3 wo, const float u[3], mtl_transport mode,
                    lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0};
    *out = zero;
    if (!(wo.z > 0) || !isfinite(wo.x + wo.y + wo.z))
        return 0;
    if (s->is_delta)
        return specular_sample_delta(s, wo, out);
    vec3 m = microfacet_sample_visible(&s->mf, wo, u[0], u[1]);
    vec3 wi = v3_normalize(reflect_dir(wo, m));
    lobe_eval e;
    specular_eval(s, wo, wi, mode, &e);
    if (!(e.pdf > 0))
        return 0;
    out->wi = wi;
    out->f = e.f;
    out->pdf = e.pdf;
    out->pdf_rev = e.pdf_rev;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY;
    out->eta = 1;
    return 1;
}

/* The pdf specular_eval returns for (wo, wi). */
float specular_pdf(const specular_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    lobe_eval e;
    specular_eval(s, wo, wi, mode, &e);
    return e.pdf;
}

/* Lobe-selection weight: luminance of the Fresnel at the macro cosine mu_o
 * (course notes sec. 3.1), 0 for wo at or below the surface. */
float specular_weight(const specular_state *s, vec3 wo)
{
    if (!(wo.z > 0))
        return 0;
    return sanitize_nonneg(rgb_luminance(specular_fresnel(s, fminf(wo.z, 1))));
}

/* Cosine inside the coat of a direction with cosine mu outside (Snell). */
static float coat_cosine(float mu, float eta)
{
    float sin2 = (1 - mu * mu) / (eta * eta);
    return fmaxf(safe_sqrtf(1 - sin2), COAT_MIN_COS);
}

/*
 * Beer-Lambert transmittance of the clearcoat for light that enters along wi
 * and leaves along wo: exp(-sigma d (1/mu_i' + 1/mu_o')), with mu' the
 * cosines refracted into the coat with its real IOR (REFERENCES.md sec. 4).
 * Symmetric in wo and wi (reciprocal); per channel in [0, 1]; 1 when the
 * state has no absorption (every family but the clearcoat).
 */
rgb specular_coat_transmittance(const specular_state *s, vec3 wo, vec3 wi)
{
    if (!rgb_any_positive(s->absorption))
        return rgb_gray(1);
    float mo = clampf_nan(fabsf(wo.z), 0, 1, 0), mi = clampf_nan(fabsf(wi.z), 0, 1, 0);
    float len = 1 / coat_cosine(mo, s->coat_eta) + 1 / coat_cosine(mi, s->coat_eta);
    return rgb_make(expf(-s->absorption.r * len), expf(-s->absorption.g * len),
                    expf(-s->absorption.b * len));
}
