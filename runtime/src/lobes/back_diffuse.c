/*
 * runtime/src/lobes/back_diffuse.c - the back diffuse ("lampshade") lobe: a
 * constant BTDF rho / pi into the hemisphere opposite wo (REFERENCES.md sec. 7;
 * the transmission half of pbrt-v4's DiffuseTransmissionBxDF).
 *
 * No refraction is modelled, so there is no eta scaling and the lobe is
 * reciprocal; its albedo is rho for every wo. "Same side" is decided with the
 * shading normal (+z of the local frame); the geometric-normal leak guard
 * belongs to the dispatcher.
 */
#include "lobe.h"

/* Clamp diffuseBackGain * diffuseBackColor into an albedo in [0, 1].
 * Returns TRANSMISSION | DIFFUSE, or 0 for a black lobe. */
int back_diffuse_setup(back_diffuse_state *s, const mtl_params *p)
{
    float gain = clampf_nan(p->diffuseBackGain, 0, 1, 0);
    s->albedo = rgb_make(gain * clampf_nan(p->diffuseBackColor.r, 0, 1, 0),
                         gain * clampf_nan(p->diffuseBackColor.g, 0, 1, 0),
                         gain * clampf_nan(p->diffuseBackColor.b, 0, 1, 0));
    if (s->albedo.r <= 0 && s->albedo.g <= 0 && s->albedo.b <= 0)
        return 0;
    return MTL_BSDF_TRANSMISSION | MTL_BSDF_DIFFUSE;
}

/* Value rho / pi, pdf |mu_i| / pi and reverse pdf |mu_o| / pi when wi and wo
 * are strictly on opposite sides of the surface (mu_i mu_o < 0), else zeros. */
void back_diffuse_eval(const back_diffuse_state *s, vec3 wo, vec3 wi, mtl_transport mode,
                       lobe_eval *out)
{
    out->f = rgb_gray(0);
    out->pdf = out->pdf_rev = 0;
    if (!(wo.z * wi.z < 0))
        return;
    out->f = rgb_scale(s->albedo, MTL_INV_PI);
    out->pdf = fabsf(wi.z) * MTL_INV_PI;
    out->pdf_rev = fabsf(wo.z) * MTL_INV_PI;
}

/* Cosine-weighted sample about -n relative to wo's side (u[0], u[1]); fails
 * when wo lies in the surface (mu_o = 0) or on the disk's rim. */
int back_diffuse_sample(const back_diffuse_state *s, vec3 wo, const float u[3],
                        mtl_transport mode, lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 1};
    *out = zero;
    vec3 d = sample_cosine_hemisphere(u[0], u[1]);
    vec3 wi = v3(d.x, d.y, wo.z > 0 ? -d.z : d.z);
    if (!(wo.z * wi.z < 0))
        return 0;
    out->wi = wi;
    out->f = rgb_scale(s->albedo, MTL_INV_PI);
    out->pdf = d.z * MTL_INV_PI;
    out->pdf_rev = fabsf(wo.z) * MTL_INV_PI;
    out->flags = MTL_BSDF_TRANSMISSION | MTL_BSDF_DIFFUSE;
    return 1;
}

/* |mu_i| / pi for wi on the side opposite wo, else 0. */
float back_diffuse_pdf(const back_diffuse_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    return (wo.z * wi.z < 0) ? fabsf(wi.z) * MTL_INV_PI : 0;
}

/* Luminance of the albedo, which is the directional albedo at every wo; 0 when
 * wo lies in the surface, where nothing can be sampled. */
float back_diffuse_weight(const back_diffuse_state *s, vec3 wo)
{
    return wo.z != 0 ? sanitize_nonneg(rgb_luminance(s->albedo)) : 0;
}
