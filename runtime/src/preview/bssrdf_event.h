/*
 * runtime/src/preview/bssrdf_event.h - the preview's subsurface scattering:
 * the BSSRDF of mtl/bssrdf.h traced against the ball (docs/subsurface.md,
 * "In the preview").
 *
 * The BSDF's subsurface lobe f_ss is a Lambertian of albedo a = gain *
 * subsurfaceColor (with whatever the layers above do to it). Per channel c,
 * the BSSRDF takes the share W_c = lod_weight_c of it and spreads it over the
 * surface with the normalised profile R_c(r) / A_c:
 *
 *   S_c(x_o, w_o; x_i, w_i) = W_c R_c(|x_i - x_o|) / A_c * f_ss,c(w_o, M w_i)
 *
 * where M turns directions at the exit x_i into the entry's frame (the
 * rotation taking the exit's normal to the entry's), so f_ss is read with
 * the same local angles at both ends; for a subsurface lobe with nothing
 * above it f_ss = a / pi and S = gain W R / pi, the model of bssrdf.h with
 * a Lambertian exit. The Lambert part (1 - W_c) f_ss stays in the BSDF. So
 * the lobe's energy is the same at every footprint, and the LOD blend is
 * mtl_bssrdf_lod_weight's.
 *
 * At a ball hit the integrator picks the BSSRDF event with probability
 * p_event = P_subsurface(w_o) * (the albedo-weighted mean of W), and the BSDF
 * without the BSSRDF part, f - W f_ss, otherwise; each is divided by its
 * probability. The BSSRDF event finds an exit (probe rays for the diffusion
 * models, mtl_bssrdf_walk for pathTraced) and then shades the exit as a
 * Lambertian with the factor f_ss / (gain A) of sss_event_exit_factor.
 */
#ifndef MTL_PREVIEW_BSSRDF_EVENT_H
#define MTL_PREVIEW_BSSRDF_EVENT_H

#include "mtl/bssrdf.h"
#include "rng.h"
#include "scene.h"

/* The subsurface state of one ball hit. */
typedef struct sss_vertex {
    mtl_bssrdf b;     /* set up at this hit's footprint */
    mtl_rgb lod;      /* W_c: the share of each channel the profile carries, [0, 1] */
    mtl_rgb norm;     /* 1 / (gain A_c) for channels with a profile, else 0 */
    float p_event;    /* probability of the BSSRDF event, (0, 1] */
    vec3 point;       /* the entry x_o */
    vec3 n, t, s;     /* its outward normal and two tangents (right-handed) */
} sss_vertex;

/* Set up *v for the ball hit h (outward normal) seen from wo with the BSSRDF
 * `prepared` (set up at footprint 0 for the hit's block; NULL: set up from
 * `params` here) at `footprint` scene units (0: no LOD), and the hit's BSDF
 * (for the subsurface lobe's selection probability). Returns 1 when the
 * event is possible (p_event > 0), else 0: then the hit is shaded by its
 * BSDF alone, as without subsurface. */
int sss_event_begin(const mtl_bssrdf *prepared, const mtl_params *params, const hit *h, vec3 wo,
                    float footprint, const mtl_bsdf *bsdf, sss_vertex *v);

/* Find where the light of the BSSRDF event leaves: probe rays for Jensen,
 * d'Eon and Burley, the random walk for pathTraced. Returns 1 with *exit (a
 * ball hit, outward normal) and *weight, the per-channel estimate of
 * W_c R_c / A_c * gain A_c over the sampling density (the walk's: its
 * throughput), or 0 when the sample found no exit (then it carries no
 * light). Draws from rng. */
int sss_event_exit(const sss_vertex *v, pcg32 *rng, hit *exit, mtl_rgb *weight);

/* The exit's directional factor for light arriving along wi at an exit of
 * normal n_exit: f_ss(wo, M wi) / (gain A) per channel (1 / pi for a bare
 * subsurface lobe), from the entry's BSDF; 0 for wi below the exit. */
mtl_rgb sss_event_exit_factor(const sss_vertex *v, const mtl_bsdf *bsdf, vec3 wo, vec3 n_exit,
                              vec3 wi);

/* A cosine-distributed direction about unit n (the Lambertian exit's
 * continuation) from two uniform numbers, with its pdf cos / pi (0: none). */
vec3 sss_event_exit_direction(vec3 n, float u0, float u1, float *pdf);

#endif /* MTL_PREVIEW_BSSRDF_EVENT_H */
