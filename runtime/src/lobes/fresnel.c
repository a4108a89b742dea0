/*
 * fresnel.c - Fresnel reflectance and refraction (REFERENCES.md sec. 3):
 * the exact unpolarised dielectric and complex-IOR conductor equations, the
 * artistic face/edge blend of PxrSurface, and Snell refraction with TIR.
 *
 * All functions are pure and return finite values in [0, 1] (reflectances)
 * or unit vectors, whatever their input.
 */

#include "lobe.h"

/* Smallest IOR accepted; smaller (or NaN) IORs are clamped here. An IOR of
 * 0 would divide by zero in Snell's law. */
#define FRESNEL_MIN_ETA 1e-4f
/* Largest IOR accepted: keeps eta^2 and k^2 far from float overflow. */
#define FRESNEL_MAX_ETA 1e4f
/* A conductor denominator below this magnitude is the 0/0 of an index-matched
 * interface at exact grazing incidence; the limit there is F = 1. */
#define CONDUCTOR_MIN_DENOM 1e-24

/*
 * Unpolarised reflectance of a dielectric interface. cos_i is the cosine
 * between the incident direction and the interface normal (negative: the
 * direction is inside); eta is the inside IOR over the outside one. Returns 1
 * under total internal reflection, a value in [0, 1] always.
 *
 * pbrt-v4's FrDielectric flips eta to 1/eta for an inside direction; here
 * the flip is folded into the algebra instead, and the arithmetic is double,
 * so that eta near 1 (1.0001) and eta far below 1 keep their precision near
 * the critical angle. With e2m1 = eta^2 - 1 = (eta - 1)(eta + 1):
 *   outside: cos_t^2 = (e2m1 + c^2) / eta^2,  inside: cos_t^2 = eta^2 c^2 - e2m1,
 * and in both cases (the two amplitudes swap roles; the mean of their
 * squares does not change)
 *   F = ((eta c - cos_t)^2 / (eta c + cos_t)^2 + (c - eta cos_t)^2 / (c + eta cos_t)^2) / 2.
 */
float fresnel_dielectric(float cos_i, float eta)
{
    double c = clampf_nan(cos_i, -1, 1, 0);
    double e = clampf_nan(eta, FRESNEL_MIN_ETA, FRESNEL_MAX_ETA, 1);
    double e2m1 = (e - 1) * (e + 1), cos2_t;
    if (c < 0) {
        c = -c;
        cos2_t = e * e * c * c - e2m1;
    } else {
        cos2_t = (e2m1 + c * c) / (e * e);
    }
    if (cos2_t <= 0)
        return 1; /* total internal reflection (Snell: sin_t >= 1) */
    double ct = sqrt(cos2_t);
    double r1 = (e * c - ct) / (e * c + ct), r2 = (c - e * ct) / (c + e * ct);
    return clampf_nan((float)(0.5 * (r1 * r1 + r2 * r2)), 0, 1, 1);
}

/* Reflectance of one channel for complex IOR n + ik at cosine c in [0, 1]:
 * the exact unpolarised conductor Fresnel written in real arithmetic
 * (Lagarde 2013, "Memo on Fresnel equations"), equal to the complex algebra of
 * pbrt-v4's FrComplex but without complex division: a^2 + b^2 = |eta^2 -
 * sin^2|, a = Re sqrt(eta^2 - sin^2). With k = 0 and n < 1 past the critical
 * angle, a = 0 and both terms are 1 (total internal reflection). Double
 * precision, as for the dielectric. */
static float conductor_channel(float cos_i, float n, float k)
{
    double c = cos_i, c2 = c * c, s2 = 1 - c2;
    double t0 = (double)n * n - (double)k * k - s2;
    double a2b2 = sqrt(t0 * t0 + 4.0 * n * n * k * k);
    double a = sqrt(fmax(0.5 * (a2b2 + t0), 0.0));
    double t1 = a2b2 + c2, t2 = 2 * a * c;
    if (!(t1 + t2 > CONDUCTOR_MIN_DENOM))
        return 1;
    double rs = (t1 - t2) / (t1 + t2);
    double t3 = c2 * a2b2 + s2 * s2, t4 = t2 * s2;
    double rp = t3 + t4 > CONDUCTOR_MIN_DENOM ? rs * (t3 - t4) / (t3 + t4) : rs;
    return clampf_nan((float)(0.5 * (rs + rp)), 0, 1, 1);
}

/*
 * Conductor reflectance per channel for the complex IOR n + ik (relative to
 * the outside medium) at incidence cosine cos_i, clamped to [0, 1]. Exact for
 * any n > 0 and k >= 0; with k = 0 it equals fresnel_dielectric. Non-finite
 * or out-of-range n and k are clamped (NaN: n = 1, k = 0).
 */
rgb fresnel_conductor(float cos_i, rgb n, rgb k)
{
    float c = clampf_nan(cos_i, 0, 1, 0);
    float nr = clampf_nan(n.r, FRESNEL_MIN_ETA, FRESNEL_MAX_ETA, 1);
    float ng = clampf_nan(n.g, FRESNEL_MIN_ETA, FRESNEL_MAX_ETA, 1);
    float nb = clampf_nan(n.b, FRESNEL_MIN_ETA, FRESNEL_MAX_ETA, 1);
    float kr = clampf_nan(k.r, 0, FRESNEL_MAX_ETA, 0);
    float kg = clampf_nan(k.g, 0, FRESNEL_MAX_ETA, 0);
    float kb = clampf_nan(k.b, 0, FRESNEL_MAX_ETA, 0);
    return rgb_make(conductor_channel(c, nr, kr), conductor_channel(c, ng, kg),
                    conductor_channel(c, nb, kb));
}

/*
 * PxrSurface's artistic Fresnel (REFERENCES.md sec. 3.3): per channel
 * face + (edge - face)(1 - cos)^shape, with cos clamped to [0, 1] and the
 * result clamped to [0, 1]. shape is clamped to [0, 1e4]; NaN is treated as
 * 5, the schema default.
 */
rgb fresnel_artistic(float cos_i, rgb face, rgb edge, float shape)
{
    float c = clampf_nan(cos_i, 0, 1, 0);
    float p = clampf_nan(shape, 0, 1e4f, 5);
    float x = 1 - c, x2 = x * x;
    float w = p == 5.0f ? x2 * x2 * x : powf(x, p); /* the default shape without powf */
    return rgb_make(clampf_nan(face.r + (edge.r - face.r) * w, 0, 1, 0),
                    clampf_nan(face.g + (edge.g - face.g) * w, 0, 1, 0),
                    clampf_nan(face.b + (edge.b - face.b) * w, 0, 1, 0));
}

/*
 * Refract the unit direction w through the interface with unit normal m.
 * eta is the IOR of the side m points away from over the side m points into
 * (inside over outside when m is the outward normal); when w is on the far
 * side of m (w.m < 0) the media swap, as in pbrt-v4's Refract. Writes the
 * unit refracted direction (pointing away from the interface, on the other
 * side) and returns 1, or writes zero and returns 0 on total internal
 * reflection or a degenerate input.
 */
int refract_dir(vec3 w, vec3 m, float eta, vec3 *out)
{
    *out = v3(0, 0, 0);
    float cos_i = v3_dot(w, m);
    float e = eta;
    if (!(e >= FRESNEL_MIN_ETA && e <= FRESNEL_MAX_ETA) || !isfinite(cos_i))
        return 0;
    if (cos_i < 0) {
        e = 1 / e;
        cos_i = -cos_i;
        m = v3_neg(m);
    }
    cos_i = fminf(cos_i, 1);
    float sin2_t = (1 - cos_i * cos_i) / (e * e); /* Snell's law */
    if (sin2_t >= 1)
        return 0;
    float cos_t = safe_sqrtf(1 - sin2_t);
    /* w_t = -w / eta + (cos_i / eta - cos_t) m  (vector Snell's law, pbrt-v4 Refract) */
    vec3 t = v3_add(v3_scale(w, -1 / e), v3_scale(m, cos_i / e - cos_t));
    *out = v3_normalize(t);
    return out->z != 0 || out->x != 0 || out->y != 0;
}
