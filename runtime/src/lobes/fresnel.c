/*
 * fresnel.c - Fresnel reflectance and refraction (REFERENCES.md sec. 3):
 * the exact unpolarised dielectric and complex-IOR conductor equations, the
 * artistic face/edge blend of PxrSurface, and Snell refraction with TIR.
 *
 * All functions are pure and return finite values in [0, 1] (reflectances)
 * or unit vectors, whatever their input.
 */

#include "lobe.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* Smallest IOR accepted; smaller (or NaN) IORs are clamped here. An IOR of
 * 0 would divide by zero in Snell's law. */
#define FRESNEL_MIN_ETA 1e-4f
/* Largest IOR accepted: keeps eta^2 and k^2 far from float overflow. */
#define FRESNEL_MAX_ETA 1e4f
/* A conductor denominator below this magnitude is the 0/0 of an index-matched
 * interface at exact grazing incidence; the limit there is F = 1. */
#define CONDUCTOR_MIN_DENOM 1e-24f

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

/* Reflectance of the three channels (and a fourth, padding lane) for
 * complex IOR n + ik at cosine c in [0, 1]: the exact unpolarised conductor
 * Fresnel written in real arithmetic (Lagarde 2013, "Memo on Fresnel
 * equations"), equal to the complex algebra of pbrt-v4's FrComplex without
 * complex division. With (a + ib)^2 = (n + ik)^2 - sin^2: a^2 - b^2 = t0,
 * ab = nk, a^2 + b^2 = |(n + ik)^2 - sin^2|. a is taken as sqrt((|.| + t0) / 2)
 * for t0 >= 0 and as nk / b otherwise, so that neither form cancels (k >> n,
 * or n < 1 past the critical angle, where k = 0 gives a = 0: total internal
 * reflection, both terms 1). t0 = (n - 1)(n + 1) - k^2 + c^2 keeps n near 1 exact
 * (n - 1 is exact; n^2 - sin^2 would cancel). Only the root each lane
 * needs is taken: r = sqrt(hs) = a for t0 >= 0, r = sqrt(hd) = b otherwise;
 * and a = nk / b is never divided out: with a = A / B (A = r, B = 1, or
 * A = nk, B = b), rs = (t1 - 2ac) / (t1 + 2ac) and q = (t3 - t4) / (t3 + t4)
 * are the same ratios with numerator and denominator times B, so each lane
 * has two square roots in a row and then two independent divisions (there
 * were three roots and a division before the two). Single precision, four
 * independent lanes: the plain C form of conductor_lanes, used where there is
 * no SSE2 and as the reference the SSE path must match (GCC does not
 * vectorise this loop itself). The error against the complex equations in
 * double is measured in tests/runtime. */
static void conductor_lanes_plain(float c, const float nk_[4], const float t0_base[4], float F[4])
{
    float c2 = c * c, s2 = 1 - c2;
    for (int i = 0; i < 4; i++) {
        float nk = nk_[i], t0 = t0_base[i] + c2;
        float a2b2 = sqrtf(t0 * t0 + 4 * nk * nk);
        int pos = t0 >= 0;
        float h = 0.5f * (pos ? a2b2 + t0 : a2b2 - t0);
        float r = sqrtf(h > 0 ? h : 0);
        int scaled = !pos && r > 0;            /* a = nk / r: A = nk, B = r */
        float A = pos ? r : (scaled ? nk : 0); /* b = 0 there: a = 0 (as nk / b was) */
        float B = scaled ? r : 1;
        float t1 = (a2b2 + c2) * B, t2 = 2 * A * c, tiny = CONDUCTOR_MIN_DENOM * B;
        float rs = t1 + t2 > tiny ? (t1 - t2) / (t1 + t2) : 1;
        float t3 = (c2 * a2b2 + s2 * s2) * B, t4 = t2 * s2;
        float q = t3 + t4 > tiny ? (t3 - t4) / (t3 + t4) : 1;
        float f = 0.5f * rs * (1 + q); /* (rs + rp) / 2 with rp = rs q */
        F[i] = f >= 0 ? (f <= 1 ? f : 1) : 0;
    }
}

/* The cosine-free terms of lane i: n k and (n - 1)(n + 1) - k^2. */
static void conductor_terms(const float n[4], const float k[4], float nk[4], float t0_base[4])
{
    for (int i = 0; i < 4; i++) {
        nk[i] = n[i] * k[i];
        t0_base[i] = (n[i] - 1) * (n[i] + 1) - k[i] * k[i];
    }
}

void fresnel_conductor_lanes_scalar(float c, const float n[4], const float k[4], float F[4])
{
    float nk[4], t0_base[4];
    conductor_terms(n, k, nk, t0_base);
    conductor_lanes_plain(c, nk, t0_base, F);
}

#if defined(__SSE2__)
/* fresnel_conductor_lanes_scalar with the four lanes in one SSE register:
 * the same operations in the same order (IEEE sqrt and division are exact in
 * both), so the two give the same bits; tests/runtime checks that they do.
 * Selects are and/andnot masks; divisors are floored first so that no lane
 * divides by zero. */
static inline __m128 select_ps(__m128 mask, __m128 a, __m128 b)
{
    return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b));
}

static inline __m128 conductor_lanes_sse(float c, __m128 nk, __m128 t0_base)
{
    const __m128 one = _mm_set1_ps(1), half = _mm_set1_ps(0.5f), zero = _mm_setzero_ps();
    __m128 c2 = _mm_set1_ps(c * c), s2 = _mm_set1_ps(1 - c * c), vc = _mm_set1_ps(c);
    __m128 t0 = _mm_add_ps(t0_base, c2);
    __m128 a2b2 = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(t0, t0),
                                         _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(4), nk), nk)));
    __m128 pos = _mm_cmpge_ps(t0, zero);
    __m128 h = _mm_mul_ps(half, select_ps(pos, _mm_add_ps(a2b2, t0), _mm_sub_ps(a2b2, t0)));
    __m128 r = _mm_sqrt_ps(_mm_max_ps(h, zero));
    __m128 scaled = _mm_andnot_ps(pos, _mm_cmpgt_ps(r, zero));
    __m128 A = select_ps(pos, r, _mm_and_ps(scaled, nk)), B = select_ps(scaled, r, one);
    __m128 tiny = _mm_mul_ps(_mm_set1_ps(CONDUCTOR_MIN_DENOM), B);
    __m128 t1 = _mm_mul_ps(_mm_add_ps(a2b2, c2), B), t2 = _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(2), A), vc);
    __m128 d1 = _mm_add_ps(t1, t2), ok1 = _mm_cmpgt_ps(d1, tiny);
    __m128 rs = select_ps(ok1, _mm_div_ps(_mm_sub_ps(t1, t2), select_ps(ok1, d1, one)), one);
    __m128 t3 = _mm_mul_ps(_mm_add_ps(_mm_mul_ps(c2, a2b2), _mm_mul_ps(s2, s2)), B);
    __m128 t4 = _mm_mul_ps(t2, s2);
    __m128 d2 = _mm_add_ps(t3, t4), ok2 = _mm_cmpgt_ps(d2, tiny);
    __m128 q = select_ps(ok2, _mm_div_ps(_mm_sub_ps(t3, t4), select_ps(ok2, d2, one)), one);
    __m128 f = _mm_mul_ps(_mm_mul_ps(half, rs), _mm_add_ps(one, q));
    return _mm_min_ps(_mm_max_ps(f, zero), one);
}

/* The lanes from the prepared terms (loaded from the state, written long
 * before, so no store-forwarding stall), out through registers. */
static void conductor_lanes(float c, const conductor_ior *ior, float F[4])
{
    __m128 f = conductor_lanes_sse(c, _mm_loadu_ps(ior->nk), _mm_loadu_ps(ior->t0_base));
    F[0] = _mm_cvtss_f32(f);
    F[1] = _mm_cvtss_f32(_mm_shuffle_ps(f, f, 1));
    F[2] = _mm_cvtss_f32(_mm_shuffle_ps(f, f, 2));
    F[3] = _mm_cvtss_f32(_mm_shuffle_ps(f, f, 3));
}
#else
static void conductor_lanes(float c, const conductor_ior *ior, float F[4])
{
    conductor_lanes_plain(c, ior->nk, ior->t0_base, F);
}
#endif

/* Clamp n and k as fresnel_conductor does (NaN: n = 1, k = 0) and work out
 * the cosine-free terms of the core, in the order the scalar lanes compute
 * them (so the results keep their bits). */
void conductor_ior_make(rgb n, rgb k, conductor_ior *out)
{
    const float nn[4] = {clampf_nan(n.r, FRESNEL_MIN_ETA, FRESNEL_MAX_ETA, 1),
                         clampf_nan(n.g, FRESNEL_MIN_ETA, FRESNEL_MAX_ETA, 1),
                         clampf_nan(n.b, FRESNEL_MIN_ETA, FRESNEL_MAX_ETA, 1), 1};
    const float kk[4] = {clampf_nan(k.r, 0, FRESNEL_MAX_ETA, 0),
                         clampf_nan(k.g, 0, FRESNEL_MAX_ETA, 0),
                         clampf_nan(k.b, 0, FRESNEL_MAX_ETA, 0), 0};
    conductor_terms(nn, kk, out->nk, out->t0_base);
    out->dielectric = 0;
    for (int i = 0; i < 3; i++) {
        out->n[i] = nn[i];
        if (kk[i] == 0) out->dielectric |= 1 << i;
    }
}

/* fresnel_conductor for a prepared IOR (conductor_ior_make); the same bits. */
rgb fresnel_conductor_prepared(float cos_i, const conductor_ior *ior)
{
    float c = clampf_nan(cos_i, 0, 1, 0);
    float F[4];
    conductor_lanes(c, ior, F);
    /* A channel without absorption is a dielectric: its exact double-precision
     * form keeps n near 1 and the critical angle of n < 1 accurate. */
    if (ior->dielectric)
        for (int i = 0; i < 3; i++)
            if (ior->dielectric & (1 << i)) F[i] = fresnel_dielectric(c, ior->n[i]);
    return rgb_make(F[0], F[1], F[2]);
}

/*
 * Conductor reflectance per channel for the complex IOR n + ik (relative to
 * the outside medium) at incidence cosine cos_i, clamped to [0, 1]. Exact for
 * any n > 0 and k >= 0 (to single precision); a channel with k = 0 is
 * fresnel_dielectric's. Non-finite or out-of-range n and k are clamped (NaN:
 * n = 1, k = 0).
 */
rgb fresnel_conductor(float cos_i, rgb n, rgb k)
{
    conductor_ior ior;
    conductor_ior_make(n, k, &ior);
    return fresnel_conductor_prepared(cos_i, &ior);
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
    cos_i = cos_i < 1 ? cos_i : 1; /* fminf (finite here) without the libm call */
    float sin2_t = (1 - cos_i * cos_i) / (e * e); /* Snell's law */
    if (sin2_t >= 1)
        return 0;
    float cos_t = safe_sqrtf(1 - sin2_t);
    /* w_t = -w / eta + (cos_i / eta - cos_t) m  (vector Snell's law, pbrt-v4 Refract) */
    vec3 t = v3_add(v3_scale(w, -1 / e), v3_scale(m, cos_i / e - cos_t));
    *out = v3_normalize(t);
    return out->z != 0 || out->x != 0 || out->y != 0;
}
