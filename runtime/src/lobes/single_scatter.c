/*
 * runtime/src/lobes/single_scatter.c - analytic single scattering from a
 * semi-infinite homogeneous medium under a smooth dielectric boundary
 * (Hanrahan & Krueger 1993, "Reflection from layered surfaces due to subsurface
 * scattering"; REFERENCES.md sec. 12).
 *
 * Derivation of the normalisation. Light of irradiance E arrives from wi and
 * enters with transmittance Ft(mu_i) along the refracted direction, whose cosine
 * below the surface is mu_i'; at depth z the beam's flux per unit area normal to
 * it is Ft E e^(-sigma_t z / mu_i') / mu_i'. Scattering with coefficient sigma_s
 * and phase p toward the refracted exit direction (cosine mu_o'), attenuated by
 * e^(-sigma_t z / mu_o') on a path of length dz / mu_o', and integrated over
 * z in [0, inf), gives the radiance inside
 *     L' = albedo Ft(mu_i) E p / (mu_i' + mu_o'),   albedo = sigma_s / sigma_t.
 * Leaving the medium divides radiance by eta^2 (the n^2 law) and multiplies by
 * Ft(mu_o), so
 *     f = albedo Ft(mu_i) Ft(mu_o) p(cos) / (eta^2 (mu_i' + mu_o')).
 * The eta^2 cancels only when the albedo is written in the inside solid angle
 * (mu_o dw_o = eta^2 mu_o' dw_o'): E(mu_i) = albedo Ft(mu_i) integral of
 * Ft p mu_o' / (mu_i' + mu_o') dw_o' over the escape cone, which is <= albedo.
 * Without the 1 / eta^2 the outside-measure BRDF would exceed that bound by eta^2.
 *
 * sigma_t cancels: the semi-infinite single-scatter BRDF does not depend on the
 * mean free path, so singlescatterMfp and singlescatterMfpColor are unused here
 * (they matter for the spatially resolved or path-traced versions).
 *
 * f is symmetric in (wo, wi), so the lobe is reciprocal. Sampling is cosine
 * weighted; one-sample MIS over the lobes handles the rest (sec. 12).
 */
#include "lobe.h"

/* HG anisotropy bound: the phase function's peak (1 + g) / (4 pi (1 - g)^2)
 * diverges as |g| -> 1; pbrt clamps to the same range (sec. 12). */
#define SS_MAX_G 0.99f
/* IOR range accepted from the block. eta < 1 (an inverted boundary) is legal:
 * total internal reflection on entry then gives Ft = 0 and f = 0. */
#define SS_MIN_ETA 0.2f
#define SS_MAX_ETA 5.0f
/* Smallest mu_i' + mu_o': the sum reaches 0 only at double grazing with eta <= 1;
 * below this the value 1 / (mu_i' + mu_o') could overflow, so f is 0 (sec. 12). */
#define SS_MIN_COS_SUM 1e-6f

/* Henyey-Greenstein phase function (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2)),
 * cos the cosine between the propagation directions (g > 0: forward). */
static float hg_phase(float cos_theta, float g)
{
    float d = 1 + g * g - 2 * g * cos_theta;
    d = d > 1e-12f ? d : 1e-12f;
    return (1 - g * g) / (4 * MTL_PI * d * sqrtf(d));
}

/* Cosine below the surface of the direction refracted from outside direction
 * w (Snell: sin' = sin / eta), or 0 under total internal reflection. */
static float refracted_cos(float mu, float eta)
{
    float c2 = 1 - (1 - mu * mu) / (eta * eta);
    return c2 > 0 ? sqrtf(c2) : 0;
}

/* f(wo, wi) for directions above the surface (see the derivation at the top).
 * The incident light propagates along t_i = (-wi.xy / eta, -mu_i') and leaves
 * along t_o = (wo.xy / eta, mu_o'); the phase function sees t_i . t_o. */
static rgb single_scatter_value(const single_scatter_state *s, vec3 wo, vec3 wi)
{
    float eta = s->eta;
    float mi = refracted_cos(wi.z, eta), mo = refracted_cos(wo.z, eta);
    float sum = mi + mo;
    if (mi <= 0 || mo <= 0 || !(sum >= SS_MIN_COS_SUM))
        return rgb_gray(0);
    float ft = (1 - fresnel_dielectric(wi.z, eta)) * (1 - fresnel_dielectric(wo.z, eta));
    float cos_theta = -(wi.x * wo.x + wi.y * wo.y) / (eta * eta) - mi * mo;
    float k = ft * hg_phase(clampf(cos_theta, -1, 1), s->g) / (eta * eta * sum);
    if (!(k > 0 && k <= 3.0e38f))
        return rgb_gray(0);
    return rgb_scale(s->albedo, k);
}

/* Clamp singlescatterGain * singlescatterColor into a single-scattering albedo
 * in [0, 1], singlescatterDirectionality into [-0.99, 0.99] and singlescatterIor
 * into [SS_MIN_ETA, SS_MAX_ETA] (NaN: 1.3, the schema default).
 * Returns REFLECTION | DIFFUSE, or 0 for a black lobe. */
int single_scatter_setup(single_scatter_state *s, const mtl_params *p)
{
    float gain = clampf_nan(p->singlescatterGain, 0, 1, 0);
    s->albedo = rgb_make(gain * clampf_nan(p->singlescatterColor.r, 0, 1, 0),
                         gain * clampf_nan(p->singlescatterColor.g, 0, 1, 0),
                         gain * clampf_nan(p->singlescatterColor.b, 0, 1, 0));
    s->g = clampf_nan(p->singlescatterDirectionality, -SS_MAX_G, SS_MAX_G, 0);
    s->eta = clampf_nan(p->singlescatterIor, SS_MIN_ETA, SS_MAX_ETA, 1.3f);
    if (s->albedo.r <= 0 && s->albedo.g <= 0 && s->albedo.b <= 0)
        return 0;
    return MTL_BSDF_REFLECTION | MTL_BSDF_DIFFUSE;
}

/* Value, cosine pdf mu_i / pi and reverse pdf mu_o / pi; zeros unless both
 * directions are strictly above the surface. */
void single_scatter_eval(const single_scatter_state *s, vec3 wo, vec3 wi, mtl_transport mode,
                         lobe_eval *out)
{
    out->f = rgb_gray(0);
    out->pdf = out->pdf_rev = 0;
    if (!(wo.z > 0 && wi.z > 0))
        return;
    out->f = single_scatter_value(s, wo, wi);
    out->pdf = wi.z * MTL_INV_PI;
    out->pdf_rev = wo.z * MTL_INV_PI;
}

/* Cosine-weighted sample of wi (u[0], u[1]); fails for wo on or below the
 * surface. The sample may carry f = 0 (e.g. eta < 1 under TIR). */
int single_scatter_sample(const single_scatter_state *s, vec3 wo, const float u[3],
                          mtl_transport mode, lobe_sample *out)
{
    if (!sample_cosine_reflection(wo, u[0], u[1], out))
        return 0;
    out->f = single_scatter_value(s, wo, out->wi);
    return 1;
}

/* mu_i / pi when both directions are above the surface, else 0. */
float single_scatter_pdf(const single_scatter_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    return cosine_reflection_pdf(wo, wi);
}

/* Approximate directional albedo: albedo Ft(mu_o) times the escape-cone
 * fraction of an isotropic phase function, (1 - cos theta_c) / 2 with
 * cos theta_c = sqrt(1 - 1 / eta^2), times about 1/2 for the mean of
 * mu_o' / (mu_i' + mu_o'). Only an importance estimate (sec. 13). */
float single_scatter_weight(const single_scatter_state *s, vec3 wo)
{
    if (!(wo.z > 0))
        return 0;
    float cos_c = safe_sqrtf(1 - 1 / (s->eta * s->eta));
    float ft = 1 - fresnel_dielectric(wo.z, s->eta);
    return sanitize_nonneg(rgb_luminance(s->albedo) * ft * (1 - cos_c) * 0.25f);
}
