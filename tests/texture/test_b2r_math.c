/*
 * tests/texture/test_b2r_math.c - the pure B2R functions (runtime/src/lobes/
 * b2r.c): no bump leaves the lobe unchanged; the covariance adds in slope
 * space (Beckmann: alpha'^2 = alpha^2 + 2 sigma^2); a covariance rotated by
 * an angle gives the tangent at that angle; the schema's roughness and
 * anisotropy give back the widths through microfacet_make; the mean normal
 * follows the mean slope; bad input stays finite.
 */
#include "b2r.h"
#include "harness.h"

static void moments_of(float mx, float my, float vxx, float vyy, float cxy, float m[5])
{
    m[B2R_MEAN_X] = mx, m[B2R_MEAN_Y] = my;
    m[B2R_XX] = vxx + mx * mx, m[B2R_YY] = vyy + my * my, m[B2R_XY] = cxy + mx * my;
}

int main(void)
{
    float m[5];
    b2r_lobe l;
    /* No bump: the lobe itself, normal +z. */
    moments_of(0, 0, 0, 0, 0, m);
    b2r_combine(m, MTL_NDF_GGX, 0.2f, 0.2f, &l);
    CHECK_NEAR(l.alpha_x, 0.2f, 1e-6);
    CHECK_NEAR(l.alpha_y, 0.2f, 1e-6);
    CHECK_NEAR(l.normal.z, 1, 1e-7);
    CHECK_NEAR(l.anisotropy, 0, 1e-6);
    CHECK_NEAR(l.roughness * l.roughness, 0.2f, 1e-6);
    /* Variances add: sigma^2 = 0.02 along x gives alpha_x^2 = 0.04 + 0.04. */
    moments_of(0, 0, 0.02f, 0, 0, m);
    b2r_combine(m, MTL_NDF_BECKMANN, 0.2f, 0.2f, &l);
    CHECK_NEAR(l.alpha_x, sqrtf(0.08f), 1e-6);
    CHECK_NEAR(l.alpha_y, 0.2f, 1e-6);
    CHECK_NEAR(fabsf(l.tangent.x), 1, 1e-6);
    /* Rotated by 30 degrees: the tangent follows. */
    float c = cosf(MTL_PI / 6), s = sinf(MTL_PI / 6), v = 0.05f;
    moments_of(0, 0, v * c * c, v * s * s, v * c * s, m);
    b2r_combine(m, MTL_NDF_GGX, 0.1f, 0.1f, &l);
    CHECK_NEAR(fabsf(l.tangent.x * c + l.tangent.y * s), 1, 1e-5);
    CHECK_NEAR(l.alpha_x, sqrtf(0.01f + 2 * v), 1e-5);
    CHECK_NEAR(l.alpha_y, 0.1f, 1e-5);
    /* The schema's terms give the same widths back (microfacet_make). */
    microfacet mf = microfacet_make(MTL_NDF_GGX, l.roughness, l.anisotropy, NULL);
    CHECK_NEAR(mf.alpha_x, l.alpha_x, 1e-5);
    CHECK_NEAR(mf.alpha_y, l.alpha_y, 1e-5);
    CHECK_EQ_INT(l.clamped, 0);
    /* Mean slope (0.3, -0.2): normal (-0.3, 0.2, 1) normalised. */
    moments_of(0.3f, -0.2f, 0, 0, 0, m);
    b2r_combine(m, MTL_NDF_GGX, 0.1f, 0.1f, &l);
    vec3 want = v3_normalize(v3(-0.3f, 0.2f, 1));
    CHECK_NEAR(l.normal.x, want.x, 1e-6);
    CHECK_NEAR(l.normal.y, want.y, 1e-6);
    CHECK_NEAR(v3_dot(l.normal, l.tangent), 0, 1e-6);
    /* The moments of one normal give that normal back, with no widening. */
    b2r_moments_of_normal(want, m);
    b2r_combine(m, MTL_NDF_BECKMANN, 0.1f, 0.1f, &l);
    CHECK_NEAR(v3_dot(l.normal, want), 1, 1e-6);
    CHECK_NEAR(l.alpha_x, 0.1f, 1e-4);
    /* Very anisotropic: anisotropy clamps at 1, widths at most 1. */
    moments_of(0, 0, 4, 0, 0, m);
    b2r_combine(m, MTL_NDF_GGX, 0.01f, 0.01f, &l);
    CHECK(l.alpha_x == 1 && (l.clamped & B2R_CLAMPED_ALPHA));
    CHECK(l.anisotropy == 1 && (l.clamped & B2R_CLAMPED_ANISOTROPY));
    /* NaN, Inf and a negative covariance stay finite. */
    float bad[5] = {NAN, INFINITY, -1, NAN, 1e30f};
    b2r_combine(bad, MTL_NDF_GGX, NAN, -1, &l);
    CHECK(isfinite(l.alpha_x) && isfinite(l.alpha_y) && isfinite(l.roughness) &&
          isfinite(l.anisotropy) && isfinite(l.normal.x) && isfinite(l.normal.z) &&
          l.normal.z > 0 && isfinite(l.tangent.x) && l.alpha_y <= l.alpha_x);
    return test_summary("b2r_math");
}
