/*
 * runtime/src/lobes/b2r.h - Bump-To-Roughness: a normal map's detail below
 * the shading footprint becomes microfacet roughness (LEAN mapping, Olano &
 * Baker 2010; LEADR mapping, Dupuy et al. 2013).
 *
 * Input: the five slope moments of the footprint, E[x], E[y], E[x^2],
 * E[y^2], E[xy], where (x, y) = (-nx / nz, -ny / nz) are the microfacet
 * slopes of the normal map's normals in the geometric tangent frame (x along
 * the tangent, +z the geometric normal): a filtered lookup of the map that
 * `mtl b2r` writes, whose MIP levels are plain averages of these moments, so
 * the lookup is the footprint's mean of each moment.
 *
 * Output: one anisotropic microfacet lobe that stands for the whole
 * footprint: its mean normal (from the mean slope), and the principal widths
 * and direction of the total slope covariance, bump covariance plus the
 * lobe's own, Sigma = Cov_bump + diag(alpha_x^2, alpha_y^2) / 2.
 *
 * Beckmann: the slope distribution of Beckmann(alpha_x, alpha_y) is a
 * Gaussian with variances alpha^2 / 2 per axis, so the sum is exact in slope
 * space for Gaussian bumps (the LEAN result) and the widths are
 * alpha = sqrt(2 lambda) of Sigma's eigenvalues lambda.
 * GGX: its slope distribution has no finite variance, so GGX(alpha) is
 * matched through its Beckmann equivalent of the same alpha (same peak value
 * D(0) = 1 / (pi alpha_x alpha_y), near-equal width at the core): the widths
 * combine as for Beckmann and the result is a GGX of the combined alpha.
 * tests/texture/test_b2r.c measures both against a supersampled reference.
 *
 * Pure functions, no allocation, no global state; every output finite.
 */
#ifndef MTL_B2R_H
#define MTL_B2R_H

#include "lobe.h"

/* Channels of a slope-moment map (`mtl b2r`), in this order. */
enum {
    B2R_MEAN_X = 0, /* E[x] */
    B2R_MEAN_Y,     /* E[y] */
    B2R_XX,         /* E[x^2] */
    B2R_YY,         /* E[y^2] */
    B2R_XY,         /* E[x y] */
    B2R_CHANNELS
};

/* Largest |slope| of a mean normal (about 84 degrees of tilt): keeps the
 * mean normal in the upper hemisphere for any filtered input. */
#define B2R_MAX_MEAN_SLOPE 10.0f

/* Flags of b2r_lobe.clamped. */
enum {
    B2R_CLAMPED_ALPHA = 1,      /* a width was above 1 (roughness 1) and was clamped */
    B2R_CLAMPED_ANISOTROPY = 2  /* the aspect was beyond what anisotropy 1 gives */
};

/* The lobe that stands for a footprint. */
typedef struct b2r_lobe {
    vec3 normal;       /* mean normal, unit, in the geometric tangent frame (z > 0) */
    vec3 tangent;      /* unit, perpendicular to normal: the axis of alpha_x */
    float alpha_x;     /* microfacet width along tangent, in [MTL_MIN_ALPHA, 1] */
    float alpha_y;     /* width across it, in [MTL_MIN_ALPHA, alpha_x] */
    /* The same widths in the schema's terms (microfacet_make): perceptual
     * roughness r with r^2 = sqrt(alpha_x alpha_y), and anisotropy in [0, 1]
     * (Burley's aspect; positive stretches along tangent). */
    float roughness;
    float anisotropy;
    int clamped;       /* B2R_CLAMPED_* bits */
} b2r_lobe;

/* Combine the footprint's slope moments m[B2R_CHANNELS] with a lobe of
 * distribution ndf (MTL_NDF_GGX or MTL_NDF_BECKMANN) and widths alpha_x,
 * alpha_y (along the geometric tangent and across it) into *out. NaN or
 * infinite moments count as 0; a covariance that rounding made negative
 * counts as 0. */
void b2r_combine(const float m[B2R_CHANNELS], int ndf, float alpha_x, float alpha_y,
                 b2r_lobe *out);

/* The moments of one normal n (unit, n.z > 0; clamped otherwise) into
 * m[B2R_CHANNELS]: what `mtl b2r` stores per texel. */
void b2r_moments_of_normal(vec3 n, float m[B2R_CHANNELS]);

/* (roughness, anisotropy) of the schema for widths alpha_x >= alpha_y (see
 * b2r_lobe); returns B2R_CLAMPED_* bits. */
int b2r_schema_roughness(float alpha_x, float alpha_y, float *roughness, float *anisotropy);

#endif /* MTL_B2R_H */
