/*
 * runtime/src/lobes/subsurface.c - the subsurface lobe at its Lambert-equivalent
 * level of detail: albedo = subsurfaceGain * subsurfaceColor as a Lambertian
 * BRDF with cosine sampling, i.e. the diffuse lobe at sigma = 0.
 *
 * This is what a subsurface whose mean free path is below the pixel footprint
 * becomes (DESIGN.md, "model no more than a scene needs"), and what a
 * renderer that embeds only mtl/bsdf.h gets for every subsurfaceType: a BSDF
 * is local and cannot move light between points. The diffusion profiles
 * (Jensen, d'Eon, Burley), the random walk and the LOD blend are the BSSRDF
 * of mtl/bssrdf.h (runtime/src/subsurface/, docs/subsurface.md), which a
 * renderer traces beside the BSDF: the preview does (preview/bssrdf_event.h),
 * taking the share lod_weight of this lobe's value for the BSSRDF and leaving
 * the rest, mtl_bssrdf_lambert_albedo's share, to this lobe.
 */
#include "lobe.h"

/* The diffuse lobe's state for a Lambertian of the subsurface albedo: sigma = 0,
 * so diffuse.c takes its exact Lambert path (A = 1, B = 0, no compensation). */
static diffuse_state lambert_of(const subsurface_state *s)
{
    diffuse_state d = {.albedo = s->albedo, .sigma = 0, .A = 1, .B = 0, .E_avg = 1,
                       .rho_ms = {0, 0, 0}};
    return d;
}

/* Clamp subsurfaceGain * subsurfaceColor into an albedo in [0, 1].
 * Returns REFLECTION | DIFFUSE, or 0 for a black lobe. */
int subsurface_setup(subsurface_state *s, const mtl_params *p)
{
    float gain = clampf_nan(p->subsurfaceGain, 0, 1, 0);
    s->albedo = rgb_make(gain * clampf_nan(p->subsurfaceColor.r, 0, 1, 0),
                         gain * clampf_nan(p->subsurfaceColor.g, 0, 1, 0),
                         gain * clampf_nan(p->subsurfaceColor.b, 0, 1, 0));
    if (s->albedo.r <= 0 && s->albedo.g <= 0 && s->albedo.b <= 0)
        return 0;
    return MTL_BSDF_REFLECTION | MTL_BSDF_DIFFUSE;
}

/* Lambert: albedo / pi, pdf mu_i / pi, reverse pdf mu_o / pi; zeros unless
 * both directions are above the surface. */
void subsurface_eval(const subsurface_state *s, vec3 wo, vec3 wi, mtl_transport mode,
                     lobe_eval *out)
{
    diffuse_state d = lambert_of(s);
    diffuse_eval(&d, wo, wi, mode, out);
}

/* Cosine-weighted sample of wi; see diffuse_sample. */
int subsurface_sample(const subsurface_state *s, vec3 wo, const float u[3], mtl_transport mode,
                      lobe_sample *out)
{
    diffuse_state d = lambert_of(s);
    return diffuse_sample(&d, wo, u, mode, out);
}

/* mu_i / pi when both directions are above the surface, else 0. */
float subsurface_pdf(const subsurface_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    diffuse_state d = lambert_of(s);
    return diffuse_pdf(&d, wo, wi, mode);
}

/* Luminance of the albedo (the Lambertian's directional albedo); 0 for wo on
 * or below the surface. */
float subsurface_weight(const subsurface_state *s, vec3 wo)
{
    diffuse_state d = lambert_of(s);
    return diffuse_weight(&d, wo);
}
