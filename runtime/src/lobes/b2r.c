/*
 * b2r.c - Bump-To-Roughness from filtered slope moments (b2r.h): LEAN
 * mapping (Olano & Baker 2010, sec. 3: the footprint's slope covariance
 * Sigma = E[s s^T] - E[s] E[s]^T, added to the lobe's own) with the mean
 * normal of LEADR mapping (Dupuy et al. 2013, sec. 4: the mean slope).
 */
#include "b2r.h"

/* Burley's anisotropy scale (microfacet.c): anisotropy 1 is aspect^2 = 0.1. */
#define B2R_ANISO_ASPECT_SCALE 0.9f

static float finite_or_zero(float x) { return isfinite(x) ? x : 0; }

/* Schema roughness and anisotropy for alpha_x >= alpha_y; see b2r.h. */
int b2r_schema_roughness(float alpha_x, float alpha_y, float *roughness, float *anisotropy)
{
    int clamped = 0;
    float ax = clampf_nan(alpha_x, MTL_MIN_ALPHA, 1, MTL_MIN_ALPHA);
    float ay = clampf_nan(alpha_y, MTL_MIN_ALPHA, ax, ax);
    /* alpha = sqrt(ax ay) keeps the peak of D (microfacet.c keeps the product). */
    float alpha = sqrtf(ax * ay);
    float a = (1 - ay / ax) / B2R_ANISO_ASPECT_SCALE;
    if (a > 1) {
        a = 1;
        clamped |= B2R_CLAMPED_ANISOTROPY;
    }
    *roughness = sqrtf(alpha);
    *anisotropy = a;
    return clamped;
}

/* Eigen-decomposition of the symmetric [[a, b], [b, c]]: the larger and
 * smaller eigenvalue and the unit direction (cx, cy) of the larger. */
static void eigen_2x2(float a, float b, float c, float *major, float *minor, float *cx,
                      float *cy)
{
    float half = 0.5f * (a - c);
    float r = sqrtf(half * half + b * b);
    float mid = 0.5f * (a + c);
    *major = mid + r;
    *minor = mid - r > 0 ? mid - r : 0;
    if (r < 1e-12f) { /* isotropic: any axis; keep the tangent */
        *cx = 1, *cy = 0;
        return;
    }
    float phi = 0.5f * atan2f(b, half);
    *cx = cosf(phi), *cy = sinf(phi);
}

/* Combine moments and a lobe into one lobe; see b2r.h. */
void b2r_combine(const float m[B2R_CHANNELS], int ndf, float alpha_x, float alpha_y,
                 b2r_lobe *out)
{
    float mx = clampf(finite_or_zero(m[B2R_MEAN_X]), -B2R_MAX_MEAN_SLOPE, B2R_MAX_MEAN_SLOPE);
    float my = clampf(finite_or_zero(m[B2R_MEAN_Y]), -B2R_MAX_MEAN_SLOPE, B2R_MAX_MEAN_SLOPE);
    float cxx = sanitize_nonneg(finite_or_zero(m[B2R_XX]) - mx * mx);
    float cyy = sanitize_nonneg(finite_or_zero(m[B2R_YY]) - my * my);
    float bound = sqrtf(cxx * cyy);
    float cxy = clampf(finite_or_zero(m[B2R_XY]) - mx * my, -bound, bound);
    /* The lobe's slope variances: exact for Beckmann, the Beckmann
     * equivalent of the same alpha for GGX (b2r.h). */
    (void)ndf;
    float ax = clampf_nan(alpha_x, MTL_MIN_ALPHA, 1, MTL_MIN_ALPHA);
    float ay = clampf_nan(alpha_y, MTL_MIN_ALPHA, 1, MTL_MIN_ALPHA);
    float sxx = cxx + 0.5f * ax * ax, syy = cyy + 0.5f * ay * ay;
    float major, minor, dx, dy;
    eigen_2x2(sxx, cxy, syy, &major, &minor, &dx, &dy);
    out->clamped = 0;
    float wx = sqrtf(2 * major), wy = sqrtf(2 * minor);
    if (wx > 1) {
        wx = 1;
        out->clamped |= B2R_CLAMPED_ALPHA;
    }
    out->alpha_x = wx > MTL_MIN_ALPHA ? wx : MTL_MIN_ALPHA;
    out->alpha_y = clampf(wy, MTL_MIN_ALPHA, out->alpha_x);
    out->normal = v3_normalize(v3(-mx, -my, 1));
    vec3 d = v3(dx, dy, 0);
    vec3 t = v3_normalize(v3_sub(d, v3_scale(out->normal, v3_dot(d, out->normal))));
    if (!(v3_dot(t, t) > 0)) /* d along the normal's tilt and the tilt at 90 degrees */
        t = v3_normalize(v3_cross(v3(0, 1, 0), out->normal));
    out->tangent = t;
    out->clamped |= b2r_schema_roughness(out->alpha_x, out->alpha_y, &out->roughness,
                                         &out->anisotropy);
}

/* Moments of one normal; see b2r.h. */
void b2r_moments_of_normal(vec3 n, float m[B2R_CHANNELS])
{
    /* nz at least 1 / B2R_MAX_MEAN_SLOPE of the tilt's sine keeps slopes bounded. */
    float nz = n.z > 0.1f * fmaxf(fabsf(n.x), fabsf(n.y)) ? n.z
                                                           : 0.1f * fmaxf(fabsf(n.x), fabsf(n.y));
    float x = nz > 0 ? -n.x / nz : 0, y = nz > 0 ? -n.y / nz : 0;
    m[B2R_MEAN_X] = x;
    m[B2R_MEAN_Y] = y;
    m[B2R_XX] = x * x;
    m[B2R_YY] = y * y;
    m[B2R_XY] = x * y;
}
