/*
 * mtl/hair.h - the hair fibre model: PxrMarschnerHair-class R, TT, TRT and
 * glint lobes after Marschner et al. 2003, with d'Eon et al. 2011's
 * energy-conserving longitudinal term and Chiang et al. 2016's azimuthal term,
 * attenuation and roughness mapping, plus a residual diffuse (Zinke or
 * Kajiya) for the energy the specular lobes leave; importance sampling of
 * every lobe; and the absorption inversions (fibre colour, melanin, volume
 * colour). docs/hair.md has the derivations, conventions and measured errors.
 *
 * The fibre frame. Directions are unit vectors in the fibre's local frame,
 * pointing away from the fibre (wo toward the viewer, wi toward the light):
 * +x is the fibre tangent (root to tip), y and z span the plane perpendicular
 * to it. For a direction w:
 *   sin(theta) = w.x          (longitudinal angle, from the normal plane)
 *   phi = atan2(w.z, w.y)     (azimuth in the normal plane)
 * and dphi = phi_i - phi_o. dphi = 0 is backscatter toward the viewer.
 * The offset h in [-1, 1] says where across the fibre's width (as seen from
 * wo) the ray hit: h = sin(gamma_o), where gamma_o = phi_o - phi_n is the angle
 * between wo's azimuth and the azimuth phi_n of the fibre's surface normal at
 * the hit point. h = 0 is the middle, h = +-1 the silhouette edges. A renderer
 * that hits a fibre uniformly across its projected width draws h uniform.
 *
 * Values are the fibre scattering function S(wo, wi) without any cosine, in
 * the convention of mtl/bsdf.h: the renderer integrates S L_i dw_i (the
 * projected-width cosine of the fibre is inside S; pbrt's HairBxDF returns
 * S / |cos| to cancel its integrator's cosine, this API does not). With
 * sigma_a = 0 and all gains and hairEnergyCompensation 1, the integral of S
 * over the sphere of wi is 1 for every wo and h (tests/hair/test_hair_furnace).
 * Pdfs are solid-angle densities over the whole sphere of wi.
 *
 * Numerical contract: no function here returns NaN, Inf or a negative value,
 * for any input (NaN parameters, h = +-1 exactly, wo or wi along the tangent,
 * zero or non-finite directions); parameters are clamped to the documented
 * ranges, NaN to the default. Nothing allocates or touches global state; a
 * set-up mtl_hair_state is read-only in eval, sample and pdf and may be shared
 * by threads.
 */
#ifndef MTL_HAIR_H
#define MTL_HAIR_H

#include "mtl/bsdf.h"
#include "mtl/schema.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Where the fibre's absorption comes from. */
typedef enum mtl_hair_color_source {
    MTL_HAIR_COLOR_FIBRE = 0,      /* `color` is the single-fibre colour: the exact
                                      inversion mtl_hair_sigma_a_from_fibre_color (default) */
    MTL_HAIR_COLOR_ABSORPTION = 1, /* `sigma_a` is used as given */
    MTL_HAIR_COLOR_MELANIN = 2,    /* `eumelanin` and `pheomelanin` concentrations:
                                      mtl_hair_sigma_a_from_melanin */
    MTL_HAIR_COLOR_VOLUME = 3      /* `color` is the perceived colour of a groom (multiple
                                      scattering): mtl_hair_sigma_a_from_color */
} mtl_hair_color_source;

/* The residual diffuse lobe's shape. */
typedef enum mtl_hair_residual_model {
    MTL_HAIR_RESIDUAL_ZINKE = 0, /* a Lambertian cylinder (Zinke & Weber 2007) (default) */
    MTL_HAIR_RESIDUAL_KAJIYA = 1 /* Kajiya & Kay 1989: constant per unit projected width */
} mtl_hair_residual_model;

/* The hair parameters. Fill with mtl_hair_params_default and change what
 * differs. A zero-filled struct is also valid: a black fibre (colour 0) with
 * eta 1.55 (0 means the default), no tilt, roughness 0.01 (the floor) and
 * every gain 0, i.e. a fibre that scatters nothing. */
typedef struct mtl_hair_params {
    mtl_hair_color_source color_source; /* default MTL_HAIR_COLOR_FIBRE */
    mtl_rgb color;       /* fibre colour, each channel in [0, 1] (clamped to [1e-4, 1]):
                            for MTL_HAIR_COLOR_FIBRE the single-fibre colour (docs/hair.md:
                            the normal-incidence albedo of TT, TRT, glints and residual,
                            relative to a clear fibre), for MTL_HAIR_COLOR_VOLUME the
                            perceived groom colour; default 0.5 grey */
    mtl_rgb sigma_a;     /* absorption coefficient per unit fibre RADIUS, each channel in
                            [0, 1e4] (MTL_HAIR_COLOR_ABSORPTION); default 0 */
    float eumelanin;     /* eumelanin concentration in [0, 100] (MTL_HAIR_COLOR_MELANIN);
                            about 0.3 blond, 1.3 brown, 8 black; default 0 */
    float pheomelanin;   /* pheomelanin concentration in [0, 100]; red hair; default 0 */
    float eta;           /* index of refraction of the fibre in [1, 3]; 0 or NaN: 1.55 */
    float cuticle_tilt_deg; /* cuticle scale tilt alpha in degrees, [-10, 10]; default 2.
                            R is shifted by -2 alpha, TT by +alpha, TRT and glints by +4 alpha */
    float roughness_longitudinal; /* beta_m in [0, 1], clamped to [0.01, 1]; Chiang 2016's
                            v(beta_m) gives the variance of R (TT: /4, TRT: x4); default 0.3 */
    float roughness_azimuthal;    /* beta_n in [0, 1], clamped to [0.01, 1]; Chiang 2016's
                            logistic scale s(beta_n); default 0.3 */
    float glint_gain;    /* fraction in [0, 1] of the TRT energy moved into the two glint
                            peaks (Marschner 2003 sec. 4.3 caustics); default 0.5 */
    float glint_width_deg; /* full width at half maximum of each glint peak in azimuth,
                            degrees, [1, 60]; 0 or NaN: 15 (Marschner's w_c is 10 to 25) */
    float residual_gain; /* residual diffuse gain in [0, 1]; default 1 */
    mtl_hair_residual_model residual_model; /* default MTL_HAIR_RESIDUAL_ZINKE */
    float energy_compensation; /* hairEnergyCompensation in [0, 1]; default 1. The residual
                            lobe's attenuation is residual_gain * energy_compensation * A3,
                            A3 = A2 f T / (1 - f T) the energy of all paths with three or
                            more internal segments (Chiang 2016 eq. 6's p >= 3 sum); 0:
                            no residual, 1: the full energy R, TT, TRT and glints leave */
    float gain_r;        /* gain of R in [0, 1]; default 1 */
    float gain_tt;       /* gain of TT in [0, 1]; default 1 */
    float gain_trt;      /* gain of TRT and of the glints in [0, 1]; default 1 */
} mtl_hair_params;

/* Fill p with the defaults listed above. */
void mtl_hair_params_default(mtl_hair_params *p);

/* Bytes of a set-up hair state (checked against the implementation's struct
 * when the runtime is built). */
#define MTL_HAIR_STORAGE 256

/* The hair model set up for one parameter set and one offset h. Plain
 * storage: put it on the stack. Read-only after mtl_hair_setup. */
typedef struct mtl_hair_state {
    union {
        unsigned char bytes[MTL_HAIR_STORAGE];
        double align_; /* alignment only */
    } opaque;
} mtl_hair_state;

/* Set up s for params p (NULL: defaults) at offset h in [-1, 1] (clamped; NaN:
 * 0). With MTL_HAIR_COLOR_FIBRE this runs the fibre-colour inversion (about
 * 20 us); a renderer should convert once with mtl_hair_sigma_a_from_fibre_color
 * and pass MTL_HAIR_COLOR_ABSORPTION. Returns 1, or 0 when the fibre scatters
 * nothing (every gain 0); s is valid either way. */
int mtl_hair_setup(mtl_hair_state *s, const mtl_hair_params *p, float h);

/* S(wo, wi) into *value (per channel, >= 0) and the pdf mtl_hair_sample has of
 * producing wi from wo into *pdf (either pointer may be NULL). Zero or
 * non-finite directions give zeros. */
void mtl_hair_eval(const mtl_hair_state *s, mtl_vec3 wo, mtl_vec3 wi, mtl_rgb *value,
                   float *pdf);

/* Sample wi for wo with four uniform numbers u[0..3] in [0, 1): u[0] picks a
 * lobe (R, TT, TRT, glints, residual) with probability proportional to its
 * mean attenuation over the channels, the others draw the lobe's direction
 * exactly. Returns 1 with *wi, *value = S(wo, wi) and *pdf equal to what
 * mtl_hair_eval gives for (wo, *wi), or 0 with zeros when nothing was sampled.
 * wi must not be NULL; value and pdf may be. */
int mtl_hair_sample(const mtl_hair_state *s, mtl_vec3 wo, const float u[4], mtl_vec3 *wi,
                    mtl_rgb *value, float *pdf);

/* The pdf mtl_hair_eval returns, without the value. */
float mtl_hair_pdf(const mtl_hair_state *s, mtl_vec3 wo, mtl_vec3 wi);

/* ------------------------------------------------------- inversions -- */

/* Absorption per unit radius from eumelanin and pheomelanin concentrations
 * (each clamped to [0, 100]): the linear fit of d'Eon et al. 2011 as pbrt-v4
 * tabulates it, sigma_a = ce (0.419, 0.697, 1.37) + cp (0.187, 0.4, 1.05). */
mtl_rgb mtl_hair_sigma_a_from_melanin(float eumelanin, float pheomelanin);

/* The single-fibre colour of absorption sigma_a (per unit radius, clamped to
 * [0, 1e4]) for index eta (as mtl_hair_params.eta): the albedo of TT, TRT
 * (glints included) and the full residual, averaged over h uniform in [-1, 1]
 * at normal incidence (theta_o = 0), divided by its value for sigma_a = 0.
 * Each channel is in (0, 1]; 1 for sigma_a = 0. Roughness does not change it. */
mtl_rgb mtl_hair_fibre_color(mtl_rgb sigma_a, float eta);

/* The inverse of mtl_hair_fibre_color: the absorption whose fibre colour is
 * `color` (each channel clamped to [1e-4, 1]) for index eta, per channel to a
 * relative colour error below 1e-5 (tests/hair/test_hair_invert measures it). */
mtl_rgb mtl_hair_sigma_a_from_fibre_color(mtl_rgb color, float eta);

/* Absorption for a perceived groom colour `color` (each channel clamped to
 * [1e-4, 1]) at azimuthal roughness beta_n (clamped to [0.01, 1]): the
 * multiple-scattering inversion of the course notes, fitted by the project
 * (tools/hair/mtl_hair_groom fit) to the groom the preview renders (its ball
 * of fibres, the other parameters at their defaults) in the white furnace:
 * per beta_n of its grid a cubic ln(-ln c) in ln sigma_a, interpolated in
 * beta_n and inverted by Newton's method. The groom's perceived colour
 * (docs/hair.md) matches the request within 0.0042 at the fitted points
 * (sigma_a in [0.0007, 2], c from 0.99 down to 0.024; beta_n in [0.1, 1]);
 * tests/hair/test_hair_groom re-renders it. Darker than about 0.024 is near
 * the groom's floor (the white R lobe) and only extrapolated. */
mtl_rgb mtl_hair_sigma_a_from_color(mtl_rgb color, float beta_n);

/* The same inversion fitted to a semi-infinite slab of randomly oriented
 * fibres under a white sky (tools/hair/mtl_hair_fit), in Chiang et al.
 * 2016's form sigma_a = (ln c / d(beta_n, c))^2: for a
 * groom thick and dense enough that no light crosses it. Its colour error on
 * the slab is at most 0.0085 over c in [0.05, 0.91] and beta_n in [0.1, 1]
 * (tests/hair/test_hair_volume re-simulates it). */
mtl_rgb mtl_hair_sigma_a_from_slab_color(mtl_rgb color, float beta_n);

/* Work p's absorption out once: p->sigma_a becomes the absorption
 * mtl_hair_setup would derive from p's colour source (with the IOR and
 * azimuthal roughness clamped as it clamps them), and p->color_source
 * MTL_HAIR_COLOR_ABSORPTION. The inversions cost microseconds, so a renderer
 * calls this once per material rather than letting every hit's set-up
 * repeat them. */
void mtl_hair_resolve_absorption(mtl_hair_params *p);

#ifdef __cplusplus
}
#endif

#endif /* MTL_HAIR_H */
