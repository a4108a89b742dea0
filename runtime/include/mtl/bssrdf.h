/*
 * mtl/bssrdf.h - the subsurface lobe beyond its Lambert level of detail:
 * diffusion profiles (Jensen dipole, d'Eon better dipole, Burley normalized
 * diffusion), their radius sampling and pdfs, the probe-ray sampling a
 * renderer needs, a volumetric random walk (exponential or non-exponential
 * "bleed" free flights, Henyey-Greenstein phase), albedo inversion for every
 * model, and the level-of-detail blend to the Lambert equivalent.
 *
 * Conventions (docs/subsurface.md has the derivations and measured errors):
 * - The BSSRDF is S(xi, wi; xo, wo) = gain * R(|xo - xi|) / pi: a radial
 *   profile R (per unit area, per channel) times a Lambertian direction part.
 *   The boundary's Fresnel transmission is not in S: as for the diffuse lobe,
 *   the specular lobes above the subsurface take their share through the BSDF's
 *   layering, so far from a light edge S gives exactly the lobe's Lambert
 *   equivalent, gain * albedo / pi.
 * - "albedo" A is the multiple-scattering albedo the user asks for, per
 *   channel: the integral of R(r) 2 pi r dr over the plane. Each model is
 *   inverted for it in its own sense: the dipoles' total diffuse reflectance of
 *   a normally incident beam (diffusion theory), Burley's profile integral (A
 *   by construction), and for the walk the total reflectance of a flat,
 *   index-matched, semi-infinite medium under Lambertian (cosine) entry.
 * - "dmfp" l_d per channel, in scene units, is read as the medium's transport
 *   mean free path 1/sigma'_t by every model: the dipoles have sigma'_t = 1/l_d,
 *   the walk sigma_t (1 - g alpha) = 1/l_d, and Burley d = l_d / s(A)
 *   (Christensen & Burley 2015, the diffuse-surface-transmission fit), which
 *   the project measured to match the walk of that medium (radial L1 error
 *   0.02 to 0.04 of A, `mtl_sss chart`, docs/subsurface.md); so one l_d gives
 *   about the same width in every model. (Reading l_d as the diffusion length
 *   1/sigma_tr would model a medium whose mean free path differs by a factor
 *   0.8 to 5.8 at albedos 0.15 to 0.79.)
 * - Local frame: +z is the normal at the entry point, x and y the tangents;
 *   the medium is at z < 0.
 *
 * Nothing here allocates, locks or touches global state. An mtl_bssrdf is
 * plain data: set it up on the stack, share it read-only between threads.
 */
#ifndef MTL_BSSRDF_H
#define MTL_BSSRDF_H

#include <stdint.h>

#include "mtl/bsdf.h"
#include "mtl/schema.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest albedo a model is inverted for: at A = 1 nothing is absorbed, the
 * dipoles' diffusion length is infinite and the walk never ends. */
#define MTL_BSSRDF_MAX_ALBEDO 0.999f
/* dmfp range in scene units: below the minimum a channel is its Lambert
 * equivalent (a delta profile); above the maximum it is clamped (floats would
 * overflow in the sampled radii). */
#define MTL_BSSRDF_MIN_DMFP 1e-12f
#define MTL_BSSRDF_MAX_DMFP 1e12f
/* The walk's phase anisotropy is clamped to [-0.9, 0.9]: the inversion table
 * covers that range (walks at |g| = 0.99 are about 10x longer). */
#define MTL_BSSRDF_MAX_G 0.9f
/* Fraction of a profile's energy beyond mtl_bssrdf.rmax. */
#define MTL_BSSRDF_TAIL 1e-3f
/* Walk: bounces after which Russian roulette starts, and the hard cap. */
#define MTL_BSSRDF_WALK_RR_START 16
#define MTL_BSSRDF_WALK_MAX_BOUNCES 65536

/* What a set-up BSSRDF gives per input. Zero-filled: Jensen, black (gain and
 * albedo 0), g 0, bleed 0, ior 1. */
typedef struct mtl_bssrdf_params {
    int model;            /* MTL_SSS_JENSEN, _DEON, _BURLEY or _PATH_TRACED (schema.h);
                             any other value: MTL_SSS_BURLEY */
    mtl_rgb albedo;       /* multiple-scattering albedo A per channel, [0, 1]; clamped to
                             [0, MTL_BSSRDF_MAX_ALBEDO]; NaN: 0 */
    mtl_rgb dmfp;         /* diffuse mean free path l_d per channel, scene units, >= 0;
                             NaN, 0 or below MTL_BSSRDF_MIN_DMFP: that channel is Lambert */
    float gain;           /* scale of the lobe, [0, 1] (subsurfaceGain); 0: black */
    float directionality; /* Henyey-Greenstein g of the walk, [-0.9, 0.9] (clamped); the
                             diffusion models ignore it (their inputs are reduced ones) */
    float bleed;          /* walk free-flight profile, [0, 1] (clamped): 0 exponential,
                             1 the longest tail (docs/subsurface.md); diffusion ignores it */
    float ior;            /* relative IOR of the medium, [1, 3] (clamped); 0: 1. Only the
                             dipoles' boundary condition uses it; Burley's fit and the walk
                             are index-matched */
} mtl_bssrdf_params;

/* One colour channel of a set-up BSSRDF. Read-only for callers. */
typedef struct mtl_bssrdf_channel {
    float albedo;        /* A after clamping: the integral of this channel's profile */
    float dmfp;          /* l_d after clamping (0 for a Lambert channel) */
    float lod_weight;    /* share of A the profile carries, [0, 1]; the Lambert equivalent
                            carries 1 - lod_weight (mtl_bssrdf_lod_weight) */
    float sigma_t;       /* walk: extinction sigma_t (1 / scene unit); dipoles: reduced
                            extinction sigma'_t; Burley: 0 */
    float single_albedo; /* walk: single-scattering albedo alpha; dipoles: reduced albedo
                            alpha'; Burley: 0 */
    float d;             /* Burley: shape length d = l_d / s(A); other models: the Burley
                            d of the same inputs (their probe-ray fallback, see below) */
    /* Dipoles: R(r) = k_phi (e^{-s dr}/dr - e^{-s dv}/dv) / (4 pi) +
     *          k_E (zr (1 + s dr) e^{-s dr}/dr^3 + zv (1 + s dv) e^{-s dv}/dv^3) / (4 pi),
     * dr = sqrt(r^2 + zr^2), dv = sqrt(r^2 + zv^2), s = sigma_tr. Jensen has k_phi = 0. */
    float sigma_tr;      /* dipoles: the effective transport coefficient (1 / diffusion length) */
    float zr, zv;        /* depth of the real source, height of the virtual one (> 0) */
    float k_phi, k_E;    /* fluence and flux weights (alpha' times the boundary terms) */
    float rmax;          /* radius holding all but MTL_BSSRDF_TAIL of the energy */
} mtl_bssrdf_channel;

/* A BSSRDF set up by mtl_bssrdf_setup. Plain data; read-only for callers. */
typedef struct mtl_bssrdf {
    int model;                 /* MTL_SSS_* actually used */
    float gain;                /* [0, 1] */
    float g;                   /* walk phase anisotropy */
    float bleed;               /* walk bleed, [0, 1] */
    float beta;                /* walk flight tail exponent, 1 + 2 / bleed (0: exponential) */
    float ior;                 /* [1, 3] */
    uint32_t active;           /* bit c: channel c has a profile (albedo > 0, lod_weight > 0) */
    int nactive;               /* number of bits set in `active` */
    float rmax;                /* largest channel rmax of the active channels (0: none) */
    mtl_bssrdf_channel ch[3];  /* r, g, b */
} mtl_bssrdf;

/* The inputs of a block's subsurface lobe: albedo = subsurfaceColor, dmfp =
 * subsurfaceDmfp * subsurfaceDmfpColor, gain = subsurfaceGain, and
 * subsurfaceType, subsurfaceDirectionality, subsurfaceBleed, subsurfaceIor. */
void mtl_bssrdf_params_from_block(const mtl_params *p, mtl_bssrdf_params *out);

/* Set up b from p for a pixel footprint `footprint` in scene units (0: none,
 * every channel with a usable dmfp keeps its profile). Clamps every input (no
 * NaN or Inf gets through), inverts the model's coefficients for each channel's
 * (A, l_d), and sets the level-of-detail weights. No allocation; a few
 * microseconds (the dipoles' inversion is a bisection on a closed form).
 * Returns the number of channels with a profile (0: the lobe is all Lambert,
 * or black). */
int mtl_bssrdf_setup(mtl_bssrdf *b, const mtl_bssrdf_params *p, float footprint);

/* Set up b at footprint `footprint` by copying `prepared`, a BSSRDF that
 * mtl_bssrdf_setup set up from the same parameters at footprint 0 (no LOD),
 * and redoing only the level-of-detail weights, so that a renderer inverts a
 * block's model once instead of at every hit (a few microseconds for the
 * dipoles and the walk). Every output of this header (lambert_albedo,
 * profile, eval, sample_radius, radius_pdf, sample_probe, probe_pdf, walk)
 * is then bit for bit what mtl_bssrdf_setup(b, p, footprint) gives; so are
 * the fields, except the lod_weight of a channel of albedo 0 (which no
 * output reads). A `prepared` set up at a footprint > 0 keeps the channels it
 * dropped as Lambert. Returns the number of channels with a profile. */
int mtl_bssrdf_setup_from(mtl_bssrdf *b, const mtl_bssrdf *prepared, float footprint);

/* Set up b as a walk (MTL_SSS_PATH_TRACED) in a given medium, without albedo
 * inversion: extinction sigma_t[c] (1 / scene unit) and single-scattering
 * albedo alpha[c] in [0, 1] per channel (1: nothing absorbed; the walk's
 * bounce cap ends it), phase g, bleed. gain 1, no LOD. For references and the
 * inversion tool. Returns the number of active channels. */
int mtl_bssrdf_setup_medium(mtl_bssrdf *b, const float sigma_t[3], const float alpha[3], float g,
                            float bleed);

/* Level of detail: the share of the profile in the lobe for a channel of
 * diffuse mean free path `dmfp` seen through a pixel footprint `footprint` (both
 * scene units). With x = log2(dmfp / footprint): 0 for x <= -1 (dmfp at most
 * half a pixel: Lambert), 1 for x >= 1 (two pixels: the full profile), and
 * smoothstep((x + 1) / 2) between: continuous with a continuous slope, at most
 * 0.75 per doubling. The Lambert part gets 1 - weight of the same albedo, so
 * the lobe's energy is the same at every footprint. footprint <= 0 or NaN: 1
 * (no LOD); dmfp <= 0 or NaN: 0. */
float mtl_bssrdf_lod_weight(float dmfp, float footprint);

/* The profile R_c(r) per channel (1 / area), without gain or LOD weight: its
 * integral over the plane is ch[c].albedo. r is clamped to >= 1e-6 d (Burley's
 * R diverges as 1/r). For MTL_SSS_PATH_TRACED, which has no closed-form
 * profile, this is Burley's profile of the same (A, l_d). Zero for inactive or
 * Lambert channels. */
mtl_rgb mtl_bssrdf_profile(const mtl_bssrdf *b, float r);

/* The spatial part of S for a renderer: gain * lod_weight_c * R_c(r). */
mtl_rgb mtl_bssrdf_eval(const mtl_bssrdf *b, float r);

/* The Lambert part of the lobe: gain * (1 - lod_weight_c) * A_c per channel,
 * the albedo the BSDF gives as a diffuse lobe at this footprint. */
mtl_rgb mtl_bssrdf_lambert_albedo(const mtl_bssrdf *b);

/* Draw a radius for channel c (0..2) with one uniform number u in [0, 1).
 * Exact: Burley by its two-exponential mixture, the dipoles by inverting their
 * closed-form radial CDF (safeguarded Newton, relative accuracy 1e-6). The
 * radial density is mtl_bssrdf_radius_pdf. Returns 0 for an inactive channel. */
float mtl_bssrdf_sample_radius(const mtl_bssrdf *b, int c, float u);

/* Radial density (per unit r) of mtl_bssrdf_sample_radius for channel c:
 * 2 pi r R_c(r) / A_c. Its planar density is this over 2 pi r. */
float mtl_bssrdf_radius_pdf(const mtl_bssrdf *b, int c, float r);

/* A probe ray to trace against the geometry around the entry point. */
typedef struct mtl_bssrdf_probe {
    int axis;          /* projection axis in the local frame: 0 x, 1 y, 2 z (the normal) */
    int channel;       /* channel whose profile gave the radius */
    float r;           /* sampled radius, in the plane perpendicular to the axis */
    mtl_vec3 origin;   /* start of the segment, local frame, relative to the entry point */
    mtl_vec3 dir;      /* unit direction of the segment (minus the axis) */
    float length;      /* segment length, 2 sqrt(rmax^2 - r^2) */
} mtl_bssrdf_probe;

/* Sample a probe with four uniform numbers: u[0] the axis (z with probability
 * 1/2, x and y 1/4 each), u[1] the channel (uniform over the active ones),
 * u[2] the radius, u[3] the angle around the axis. The caller traces the
 * segment, picks one of its n hits uniformly, and weights that hit by
 * mtl_bssrdf_eval(|hit - entry|) / (mtl_bssrdf_probe_pdf(...) / n).
 * Returns 0 when the radius is beyond rmax (the tail: no probe) or no channel
 * is active. */
int mtl_bssrdf_sample_probe(const mtl_bssrdf *b, const float u[4], mtl_bssrdf_probe *out);

/* Area density with which mtl_bssrdf_sample_probe produces a hit at offset
 * `d_local` (hit minus entry point, local frame) with unit surface normal
 * `n_local` (local frame, either orientation): the sum over the three axes and
 * the active channels of P(axis) P(channel) R-pdf_planar(r_axis) |n_local.axis|
 * (multiple importance sampling of axes and channels, balance heuristic). */
float mtl_bssrdf_probe_pdf(const mtl_bssrdf *b, mtl_vec3 d_local, mtl_vec3 n_local);

/* ----------------------------------------------------------- random walk -- */

/* What the walk needs from the renderer. */
typedef struct mtl_bssrdf_walk_ops {
    /* The first surface hit of org + t dir for 0 < t < tmax: returns 1 with *t and
     * the surface normal *n there (unit, any orientation), or 0 for no hit. */
    int (*intersect)(void *user, mtl_vec3 org, mtl_vec3 dir, float tmax, float *t, mtl_vec3 *n);
    /* A uniform number in [0, 1). */
    float (*uniform)(void *user);
    void *user;
    int max_bounces; /* 0: MTL_BSSRDF_WALK_MAX_BOUNCES */
} mtl_bssrdf_walk_ops;

/* Where and with what weight a walk left the medium. */
typedef struct mtl_bssrdf_walk_result {
    mtl_vec3 position;  /* exit point on the surface */
    mtl_vec3 normal;    /* surface normal there, as intersect gave it */
    mtl_vec3 direction; /* direction of the last flight (leaving the medium) */
    mtl_rgb weight;     /* throughput: gain * lod_weight_c * the walk's estimator of the
                           exit; the caller multiplies by the exit's Lambertian (1/pi) light */
    int bounces;        /* scattering events (0: the zero-scatter event) */
} mtl_bssrdf_walk_result;

/* Walk from `position` (on the surface) along `direction` (unit, into the
 * medium) with b's walk coefficients (set up for MTL_SSS_PATH_TRACED, or with
 * mtl_bssrdf_setup_medium). Free flights per a hero channel with spectral MIS
 * (balance over the active channels), exponential or Lomax ("bleed") lengths,
 * Henyey-Greenstein scattering, Russian roulette after
 * MTL_BSSRDF_WALK_RR_START bounces. Returns 1 with *out when the walk left the
 * medium, 0 (and *out zeroed) when it was absorbed or capped. */
int mtl_bssrdf_walk(const mtl_bssrdf *b, const mtl_bssrdf_walk_ops *ops, mtl_vec3 position,
                    mtl_vec3 direction, mtl_bssrdf_walk_result *out);

/* A cosine-distributed direction into the medium below unit normal n (the
 * walk's Lambertian entry) from two uniform numbers. */
mtl_vec3 mtl_bssrdf_entry_direction(mtl_vec3 n, float u1, float u2);

/* The walk's single-scattering albedo for multiple-scattering albedo A (cosine
 * entry, flat index-matched semi-infinite medium) at phase g and bleed: the
 * inversion of the committed table of runtime/src/subsurface/walk_table.c
 * (tools/sss, `mtl_sss table`). A outside [0, MTL_BSSRDF_MAX_ALBEDO] is clamped. */
float mtl_bssrdf_walk_single_albedo(float A, float g, float bleed);

/* The reverse: A of the table for single-scattering albedo alpha in [0, 1]. */
float mtl_bssrdf_walk_albedo(float alpha, float g, float bleed);

#ifdef __cplusplus
}
#endif

#endif /* MTL_BSSRDF_H */
