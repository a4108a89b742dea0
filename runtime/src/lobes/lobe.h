/*
 * runtime/src/lobes/lobe.h - the contract every lobe implements, and the
 * per-lobe state the dispatcher stores.
 *
 * Every lobe works in its local frame: +z is the shading normal, x the
 * tangent. Directions point away from the surface (wo toward the viewer, wi
 * toward the light) and are unit length. Each lobe file has the same four
 * functions, all pure and allocation-free:
 *
 *   int  X_setup(X_state *s, const mtl_params *p);
 *        Clamp and validate p into s. Returns the lobe's flags (MTL_BSDF_*
 *        bits it can produce), or 0 when the lobe contributes nothing.
 *   void X_eval(const X_state *s, vec3 wo, vec3 wi, mtl_transport mode, lobe_eval *out);
 *        BSDF value f (without the cosine), the pdf of sampling wi from wo, and
 *        the reverse pdf of sampling wo from wi. Delta lobes give zeros.
 *   int  X_sample(const X_state *s, vec3 wo, const float u[3], mtl_transport mode,
 *                 lobe_sample *out);
 *        Draw wi from wo with the three uniform numbers in [0, 1). Returns 1
 *        with a filled record, or 0 (and a zeroed record) when no direction was
 *        produced. For a non-delta sample, out->f and out->pdf equal what
 *        X_eval gives for the same (wo, wi); for a delta sample, pdf is the
 *        discrete probability of the chosen event and f is the weight such that
 *        f * |cos wi| / pdf is the path throughput, flagged MTL_BSDF_SPECULAR.
 *   float X_pdf(const X_state *s, vec3 wo, vec3 wi, mtl_transport mode);
 *        The same pdf X_eval returns, without the value.
 *   float X_weight(const X_state *s, vec3 wo);
 *        The lobe-selection importance estimate: an approximate directional
 *        albedo from wo alone (luminance, >= 0), using an approximate Fresnel
 *        at the macro cosine (course notes sec. 3.1).
 *
 * Every early exit writes zero value and pdf; no NaN, Inf or negative value
 * ever leaves a lobe, whatever the parameters or directions (z = 0, wo = +-wi).
 */
#ifndef MTL_LOBE_H
#define MTL_LOBE_H

#include <math.h>
#include <stdint.h>
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

#include "mtl/bsdf.h"
#include "mtl/schema.h"

/* ------------------------------------------------------------ vectors -- */

typedef mtl_vec3 vec3;
typedef mtl_rgb rgb;

static inline vec3 v3(float x, float y, float z) { vec3 v = {x, y, z}; return v; }
static inline vec3 v3_add(vec3 a, vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline vec3 v3_sub(vec3 a, vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline vec3 v3_scale(vec3 a, float s) { return v3(a.x * s, a.y * s, a.z * s); }
static inline vec3 v3_neg(vec3 a) { return v3(-a.x, -a.y, -a.z); }
static inline float v3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline vec3 v3_cross(vec3 a, vec3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline float v3_length(vec3 a) { return sqrtf(v3_dot(a, a)); }
/* Unit vector along a, or (0, 0, 0) when a is (nearly) zero or not finite. */
static inline vec3 v3_normalize(vec3 a)
{
    float l = v3_length(a);
    return (l > 1e-20f && isfinite(l)) ? v3_scale(a, 1.0f / l) : v3(0, 0, 0);
}

/* Largest | |a|^2 - 1 | that v3_unit_near takes its Newton step for: the
 * step's relative error (3/8) (|a|^2 - 1)^2 is then below 4e-7 before
 * rounding, and far below it for the directions it is for (1e-6 off). */
#define MTL_NEAR_UNIT 1e-3f
/* a made unit, for an a of nearly unit length (a reflected unit direction):
 * one Newton step of 1 / sqrt(s) about s = |a|^2 = 1, a (3 - s) / 2, which
 * leaves it unit to float rounding in two multiplications instead of a
 * square root and a division in series; v3_normalize when a is further off
 * (or zero, or not finite). Error measured in tests/runtime/test_microfacet.c. */
static inline vec3 v3_unit_near(vec3 a)
{
    float s = v3_dot(a, a);
    if (!(fabsf(s - 1) <= MTL_NEAR_UNIT)) return v3_normalize(a);
    return v3_scale(a, 1.5f - 0.5f * s);
}

static inline rgb rgb_make(float r, float g, float b) { rgb c = {r, g, b}; return c; }
static inline rgb rgb_gray(float v) { return rgb_make(v, v, v); }
static inline rgb rgb_add(rgb a, rgb b) { return rgb_make(a.r + b.r, a.g + b.g, a.b + b.b); }
static inline rgb rgb_mul(rgb a, rgb b) { return rgb_make(a.r * b.r, a.g * b.g, a.b * b.b); }
static inline rgb rgb_scale(rgb a, float s) { return rgb_make(a.r * s, a.g * s, a.b * s); }
/* Rec. 709 luminance. */
static inline float rgb_luminance(rgb c) { return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b; }

static inline float safe_sqrtf(float x) { return x > 0 ? sqrtf(x) : 0; }
static inline float sqrf(float x) { return x * x; }
/* Some channel of c is above 0 (NaN is not). */
static inline int rgb_any_positive(rgb c) { return c.r > 0 || c.g > 0 || c.b > 0; }
static inline float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }
/* x if finite and >= 0, else 0. */
static inline float sanitize_nonneg(float x) { return (x >= 0 && x <= 3.0e38f) ? x : 0; }
/* x clamped to [0, 1], NaN to 0: clampf_nan(x, 0, 1, 0) in the two
 * comparisons that compile to maxss and minss (no branch: the Fresnel and
 * layer paths call it per channel on data-dependent values). */
static inline float clamp01_nan0(float x)
{
#if defined(__SSE2__)
    /* maxss returns its second operand when either is NaN */
    __m128 v = _mm_max_ss(_mm_set_ss(x), _mm_setzero_ps());
    return _mm_cvtss_f32(_mm_min_ss(v, _mm_set_ss(1.0f)));
#else
    float y = x > 0 ? x : 0; /* NaN > 0 is false: 0 */
    return y < 1 ? y : 1;
#endif
}
/* clampf for possibly-NaN input: NaN maps to `fallback`. */
static inline float clampf_nan(float x, float lo, float hi, float fallback)
{
    return x >= lo ? (x <= hi ? x : hi) : (x < lo ? lo : fallback);
}

/* acos(x) for x in [0, 1] as sqrt(1 - x) times a degree-7 polynomial
 * (Abramowitz & Stegun 1964, eq. 4.4.46; |error| <= 2e-8 rad): several times
 * cheaper than libm's acosf, which EON pays at every eval and weight.
 * Its error against acos is measured in tests/runtime/test_lobes_basic.c. */
static inline float acos_unit(float x)
{
    float p = -0.0012624911f;
    p = p * x + 0.0066700901f;
    p = p * x - 0.0170881256f;
    p = p * x + 0.0308918810f;
    p = p * x - 0.0501743046f;
    p = p * x + 0.0889789874f;
    p = p * x - 0.2145988016f;
    p = p * x + 1.5707963050f;
    return safe_sqrtf(1 - x) * p;
}

#define MTL_PI 3.14159265358979323846f
#define MTL_INV_PI 0.31830988618379067154f

/* sin and cos of x for |x| <= pi/4 by their Taylor polynomials to degree 9
 * and 10 (remainder <= (pi/4)^11 / 11! ~ 1.6e-9, below float rounding):
 * libm's sincosf spends most of its time on argument reduction, which these
 * callers do not need. Error measured in tests/runtime/test_lobes_basic.c. */
static inline void sincos_quarter(float x, float *s, float *c)
{
    float x2 = x * x;
    float ps = 2.7557319e-6f;
    ps = ps * x2 - 1.9841270e-4f;
    ps = ps * x2 + 8.3333333e-3f;
    ps = ps * x2 - 1.6666667e-1f;
    *s = x + x * x2 * ps;
    float pc = -2.7557319e-7f;
    pc = pc * x2 + 2.4801587e-5f;
    pc = pc * x2 - 1.3888889e-3f;
    pc = pc * x2 + 4.1666667e-2f;
    pc = pc * x2 - 0.5f;
    *c = 1 + x2 * pc;
}

/* sin and cos of 2 pi u for u in [0, 1) (clamped; NaN as 0): the quadrant
 * q = floor(4u) and the offset a in [-pi/4, pi/4) from its middle, then
 * sincos_quarter and the exact rotations by pi/4 and q pi/2. */
static inline void sincos_turn(float u, float *s, float *c)
{
    float t = 4 * (u >= 0 ? (u < 1 ? u : 0x1.fffffep-1f) : 0);
    int q = (int)t;
    float sa, ca;
    sincos_quarter((t - (float)q - 0.5f) * (MTL_PI / 2), &sa, &ca);
    const float h = 0.70710678118654752f; /* sin(pi/4) = cos(pi/4) */
    float sb = (sa + ca) * h, cb = (ca - sa) * h; /* angle b = a + pi/4 in [0, pi/2) */
    switch (q) {
    case 0: *s = sb, *c = cb; break;
    case 1: *s = cb, *c = -sb; break;
    case 2: *s = -sb, *c = -cb; break;
    default: *s = -cb, *c = sb; break;
    }
}


/* Microfacet width below which a specular lobe is a delta lobe: D overflows in
 * float long before alpha reaches 0 (REFERENCES.md sec. 2.3, pbrt uses 1e-3). */
#define MTL_DELTA_ALPHA 1e-3f
/* Smallest alpha on either axis of a rough anisotropic lobe (pbrt, Mitsuba). */
#define MTL_MIN_ALPHA 1e-4f

/* ------------------------------------------------------------ records -- */

typedef struct lobe_eval {
    rgb f;         /* BSDF value, without the cosine */
    float pdf;     /* solid-angle pdf of wi given wo */
    float pdf_rev; /* solid-angle pdf of wo given wi (adjoint direction) */
} lobe_eval;

typedef struct lobe_sample {
    vec3 wi;
    rgb f;         /* as lobe_eval.f; for delta samples the weight described above */
    float pdf;     /* as lobe_eval.pdf; for delta samples the discrete probability */
    float pdf_rev;
    uint32_t flags; /* MTL_BSDF_REFLECTION / TRANSMISSION x DIFFUSE / GLOSSY / SPECULAR */
    float eta;      /* relative IOR along the sampled path (1 for reflection) */
} lobe_sample;

/* A glossy reflection's sample record: wi with e's value and pdfs, or, when
 * e's pdf is not positive, a zeroed record. Returns 1 or 0 as X_sample. */
static inline int glossy_reflection_sample(vec3 wi, const lobe_eval *e, lobe_sample *out)
{
    if (!(e->pdf > 0)) {
        lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 1};
        *out = zero;
        return 0;
    }
    out->wi = wi;
    out->f = e->f;
    out->pdf = e->pdf;
    out->pdf_rev = e->pdf_rev;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY;
    out->eta = 1;
    return 1;
}

/* ------------------------------------------------------------ Fresnel -- */
/* fresnel.c: exact dielectric and conductor Fresnel, artistic Schlick-style
 * face/edge Fresnel (REFERENCES.md sec. 3). */

/* Unpolarised dielectric reflectance at incidence cosine cos_i (negative:
 * from inside; eta is inside over outside). Returns 1 under TIR. */
float fresnel_dielectric(float cos_i, float eta);
/* Conductor reflectance per channel for complex IOR n + ik, cos_i in [0, 1]. */
rgb fresnel_conductor(float cos_i, rgb n, rgb k);
/* A complex IOR n + ik prepared once (conductor_ior_make: clamped, with the
 * cosine-free terms of the conductor core per lane; lane 3 is padding), so
 * that a lobe's every evaluation does not redo them. */
typedef struct conductor_ior {
    float nk[4];       /* n k, n and k clamped as fresnel_conductor clamps them */
    float t0_base[4];  /* (n - 1)(n + 1) - k^2 */
    float n[3];        /* n, for the channels without absorption */
    int dielectric;    /* bit i set: channel i has k = 0 (fresnel_dielectric) */
} conductor_ior;
void conductor_ior_make(rgb n, rgb k, conductor_ior *out);
/* fresnel_conductor(cos_i, n, k) for ior = conductor_ior_make(n, k), bit for bit. */
rgb fresnel_conductor_prepared(float cos_i, const conductor_ior *ior);
/* The four-lane conductor core of fresnel_conductor in plain C (n, k already
 * clamped; c in [0, 1]), which the SSE path must match bit for bit. */
void fresnel_conductor_lanes_scalar(float c, const float n[4], const float k[4], float F[4]);
/* face + (edge - face)(1 - cos)^shape, clamped to [0, 1] per channel. */
rgb fresnel_artistic(float cos_i, rgb face, rgb edge, float shape);
/* Refract w about normal m (both unit, w on either side); eta is inside over
 * outside for the side of m that w is on. Returns 0 on TIR. */
int refract_dir(vec3 w, vec3 m, float eta, vec3 *out);
/* Mirror w about m. */
static inline vec3 reflect_dir(vec3 w, vec3 m) { return v3_sub(v3_scale(m, 2 * v3_dot(w, m)), w); }

/* -------------------------------------------------------- microfacets -- */
/* microfacet.c: GGX and Beckmann, anisotropic, height-correlated Smith,
 * visible-normal sampling (REFERENCES.md sec. 2). */

typedef struct microfacet {
    int ndf;         /* MTL_NDF_BECKMANN or MTL_NDF_GGX */
    float alpha_x;   /* >= MTL_MIN_ALPHA */
    float alpha_y;
    float inv_alpha_x, inv_alpha_y; /* 1 / alpha_x, 1 / alpha_y */
} microfacet;

/* The distribution for perceptual roughness r (alpha = r^2) and anisotropy
 * a in [-1, 1] (a > 0 stretches along x). Sets *is_delta when the lobe is
 * smooth enough to be a delta lobe. */
microfacet microfacet_make(int ndf, float roughness, float anisotropy, int *is_delta);
float microfacet_D(const microfacet *m, vec3 h);
float microfacet_lambda(const microfacet *m, vec3 w);
float microfacet_G1(const microfacet *m, vec3 w);
/* Height-correlated masking-shadowing 1 / (1 + L(wo) + L(wi)). */
float microfacet_G2(const microfacet *m, vec3 wo, vec3 wi);
/* Visible-normal density D_wo(h) = G1(wo) max(0, wo.h) D(h) / |wo.z|. */
float microfacet_pdf_visible(const microfacet *m, vec3 wo, vec3 h);
/* Sample a visible normal for wo (wo.z may be negative: the upper hemisphere
 * of the flipped direction is used); u in [0, 1)^2. */
vec3 microfacet_sample_visible(const microfacet *m, vec3 wo, float u0, float u1);
/* reflect_dir(wo, microfacet_sample_visible(m, wo, u0, u1)) to float rounding
 * (GGX skips the facet normal's normalisation), for wo.z >= 0; unit to a
 * few ulp, not to rounding (see microfacet.c). *cos (when cos is not NULL): wo's cosine to the
 * sampled facet normal. */
vec3 microfacet_sample_reflect(const microfacet *m, vec3 wo, float u0, float u1, float *cos);

/* Smallest z of a sampled normal before normalisation (pbrt-v4 Sample_wm):
 * keeps the normal strictly in the upper hemisphere. */
#define SAMPLE_MIN_MZ 1e-6f

/* GGX VNDF sample by Dupuy & Benyoub 2023 (spherical caps): stretch wo
 * (Heitz 2018 step 1), sample the spherical cap z in (-v.z, 1] uniformly, add v,
 * unstretch. wo.z >= 0; u0, u1 in [0, 1]. Inline here so that the specular
 * sampler runs it in its own frame (microfacet.c uses it too). */
static inline vec3 ggx_visible_unnormalized(const microfacet *m, vec3 wo, float u0, float u1)
{
    vec3 v = v3_normalize(v3(m->alpha_x * wo.x, m->alpha_y * wo.y, wo.z));
    float sin_phi, cos_phi;
    sincos_turn(u0, &sin_phi, &cos_phi);
    float z = (1 - u1) * (1 + v.z) - v.z;
    float sin_t = safe_sqrtf(1 - z * z);
    vec3 h = v3(sin_t * cos_phi + v.x, sin_t * sin_phi + v.y, z + v.z);
    float hz = h.z > SAMPLE_MIN_MZ ? h.z : SAMPLE_MIN_MZ; /* also NaN -> SAMPLE_MIN_MZ */
    return v3(m->alpha_x * h.x, m->alpha_y * h.y, hz);
}

/* The GGX branch of microfacet_sample_reflect (wo.z >= 0, u0, u1 in [0, 1]):
 * the mirror direction of the unnormalised visible normal n, 2 (wo.n) n /
 * |n|^2 - wo, one division in place of a square root and a division in
 * series, and in *cos the cosine (wo.n) / |n| from a square root beside that
 * division. Returns 0 (nothing written) when |n|^2 is outside v3_normalize's
 * range: then microfacet_sample_reflect's general path. */
static inline int ggx_sample_reflect(const microfacet *m, vec3 wo, float u0, float u1, vec3 *wi,
                                     float *cos)
{
    vec3 n = ggx_visible_unnormalized(m, wo, u0, u1);
    float l2 = v3_dot(n, n);
    if (!(l2 > 1e-30f && l2 <= 1e30f)) return 0;
    float on = v3_dot(wo, n);
    *cos = on / sqrtf(l2);
    *wi = v3_sub(v3_scale(n, 2 * on / l2), wo);
    return 1;
}

/* -------------------------------------------------------------- lobes -- */

/* diffuse.c: cosine-weighted direction on the upper hemisphere (pdf z / pi)
 * from u in [0, 1)^2; z may be 0 on the rim. Shared by the diffuse-like lobes. */
vec3 sample_cosine_hemisphere(float u0, float u1);
/* A cosine-sampled reflection (wi, pdf, reverse pdf, flags; f left 0), and its pdf. */
int sample_cosine_reflection(vec3 wo, float u0, float u1, lobe_sample *out);
float cosine_reflection_pdf(vec3 wo, vec3 wi);

typedef struct diffuse_state {
    rgb albedo;        /* gain * colour, clamped to [0, 1] */
    float sigma;       /* Oren-Nayar roughness in [0, 1]; 0 is Lambert */
    float A, B;        /* Fujii's A and B */
    float E_avg;       /* average albedo of the rho = 1 FON lobe */
    rgb rho_ms;        /* EON compensation albedo */
} diffuse_state;

typedef struct back_diffuse_state {
    rgb albedo;
} back_diffuse_state;

/* A one-dimensional view E(mu) of an energy table (energy.h) at a lobe's
 * fixed roughness (and IOR): up to four mu rows and their bilinear weights,
 * so that a lookup at run time is one mu interpolation per row. */
typedef struct energy_slice {
    const float *lo, *hi; /* two pairs of adjacent rows, ENERGY_N_MU values each */
    float w[4];           /* weights of lo, lo + 1 row, hi, hi + 1 row; sum 1 */
} energy_slice;

/* How specular_energy estimates a specular lobe's directional albedo. */
typedef enum specular_energy_model {
    SPECULAR_ENERGY_DELTA,     /* mirror: F(mu) exactly */
    SPECULAR_ENERGY_TABLE,     /* physical dielectric: the tabulated coat R(mu) */
    SPECULAR_ENERGY_ARTISTIC,  /* artistic: face E(mu) + (edge - face) G(mu), G the
                                  tabulated Schlick edge albedo (specular_energy) */
    SPECULAR_ENERGY_FRESNEL_E  /* any other Fresnel: F(mu) E(mu) at the macro cosine */
} specular_energy_model;

/* The three specular lobes (specular, roughSpecular, clearcoat) share one
 * implementation; setup picks the family. */
typedef struct specular_state {
    microfacet mf;
    float pi_alpha2;   /* MTL_PI mf.alpha_x mf.alpha_y in that order: GGX's D normalisation
                          (specular.c specular_eval_ggx, the same bits as inline) */
    int is_delta;
    int fresnel_mode;  /* MTL_FRESNEL_ARTISTIC or MTL_FRESNEL_PHYSICAL */
    rgb face, edge;    /* artistic colours; in physical mode face is the tint */
    float shape;
    rgb eta, k;        /* physical: complex IOR */
    int is_conductor;  /* physical with any k > 0 */
    conductor_ior ior; /* is_conductor: eta + i k prepared for the Fresnel */
    rgb absorption;    /* clearcoat: absorption coefficient * thickness; 0 otherwise */
    float coat_eta;    /* clearcoat: real IOR used to refract into the coat */
    /* Multiple-scattering compensation (Kulla-Conty, issue 5): the added
     * lobe ms_color (1 - E(mu_o)) (1 - E(mu_i)) ms_norm. */
    rgb ms_color;      /* specularEnergyCompensation x Favg^2 Eavg / (1 - Favg (1 - Eavg)) */
    float ms_norm;     /* 1 / (pi (1 - Eavg)); 0 when the lobe adds nothing */
    float ms_lum;      /* luminance of ms_color: the cosine-sampling share */
    float ss_lum;      /* luminance of Favg: the single-scattering share */
    energy_slice E;    /* E_ms(mu) at this lobe's (isotropic-equivalent) alpha */
    float E_row[32];   /* E at the ENERGY_N_MU nodes of mu, when ms_norm > 0: what the
                          Kulla-Conty lobe and its sampler read (specular.c ms_energy) */
    /* Attenuation of the lobes beneath (clearcoat: clearcoatEnergyCompensation,
     * specular and roughSpecular: specularEnergyCompensation). */
    float atten;       /* strength in [0, 1]; 0: the lobes beneath are left alone */
    int energy_model;  /* specular_energy_model */
    energy_slice R;    /* _TABLE: coat R(mu) at alpha and IOR; _ARTISTIC: Schlick G5(mu) */
    rgb energy_avg;    /* 2 int specular_energy(mu) mu dmu (set when atten > 0) */
    float k_rough;     /* clearcoat: the internal reflectance of the coat's underside
                          for diffuse light, 1 - (1 - Favg) / eta^2; 0: no darkening */
    int uses_fits;     /* ms or atten on: the selection weight uses the fits */
    /* Beneath a clearcoat (set by the dispatcher after setup; 0 and 1 from
     * specular_setup): the Fresnel is taken at the cosine refracted into the
     * coat, c' = sqrt(1 - (1 - c^2) / eta^2), blended in by under_coat, so
     * that a coloured base keeps its face colour at grazing as it does
     * beneath a real coat (the refracted cosine never drops below the
     * critical angle's). */
    float under_coat;  /* blend weight in [0, 1] of the refracted cosine */
    float under_coat_inv_eta2; /* 1 / eta^2 of the coat's IOR (1 when not beneath one) */
    float coat_strength; /* clearcoat with atten > 0: how strongly it reflects against
                          the dielectric of its IOR, lum(Favg) / Favg(coat_eta) in [0, 1]
                          (layering.c); 0 otherwise */
} specular_state;

typedef enum specular_family {
    SPECULAR_PRIMARY,
    SPECULAR_ROUGH,
    SPECULAR_CLEARCOAT
} specular_family;

typedef struct iridescence_state {
    microfacet mf;
    int is_delta;
    int mode;          /* MTL_IRIDESCENCE_ARTISTIC or _PHYSICAL */
    float face_gain, edge_gain, shape;
    rgb primary, secondary;
    float curve, scale;
    float thickness_nm, film_eta, substrate_eta;
} iridescence_state;

typedef struct fuzz_state {
    rgb color;         /* gain * colour */
    float v;           /* longitudinal variance from the cone angle */
} fuzz_state;

typedef struct subsurface_state {
    rgb albedo;        /* Lambert equivalent: gain * colour */
} subsurface_state;

typedef struct single_scatter_state {
    rgb albedo;        /* gain * single-scattering albedo */
    float g;           /* HG anisotropy in [-0.99, 0.99] */
    float eta;         /* boundary IOR */
} single_scatter_state;

typedef struct glass_state {
    microfacet mf;
    int is_delta;
    int index_matched; /* |eta - 1| < 1e-3: a pass-through */
    float eta;
    float reflection_gain, refraction_gain;
    rgb refraction_color;
} glass_state;

#define LOBE_FUNCTIONS(X, state)                                                           \
    void X##_eval(const state *s, vec3 wo, vec3 wi, mtl_transport mode, lobe_eval *out);   \
    int X##_sample(const state *s, vec3 wo, const float u[3], mtl_transport mode,          \
                   lobe_sample *out);                                                      \
    float X##_pdf(const state *s, vec3 wo, vec3 wi, mtl_transport mode);                   \
    float X##_weight(const state *s, vec3 wo);

int diffuse_setup(diffuse_state *s, const mtl_params *p);
LOBE_FUNCTIONS(diffuse, diffuse_state)
/* EON's per-direction term diffuse_deficit(s, mu) (0 for Lambert), which the
 * dispatcher computes once per direction and shares between the selection
 * weight and the evaluations; the *_deficit forms take it and give bit for
 * bit what diffuse_eval, diffuse_sample and diffuse_weight give. */
float diffuse_deficit(const diffuse_state *s, float mu);
void diffuse_eval_deficit(const diffuse_state *s, vec3 wo, vec3 wi, float d_o, float d_i,
                          lobe_eval *out);
int diffuse_sample_deficit(const diffuse_state *s, vec3 wo, const float u[3], float d_o,
                           lobe_sample *out, float *d_i);
float diffuse_weight_deficit(const diffuse_state *s, vec3 wo, float d_o);
int back_diffuse_setup(back_diffuse_state *s, const mtl_params *p);
LOBE_FUNCTIONS(back_diffuse, back_diffuse_state)
int specular_setup(specular_state *s, const mtl_params *p, specular_family family);
/* The moments m[MTL_BUMP_MOMENTS] of the family's Bump-To-Roughness map
 * (mtl/schema.h); returns 1 when any is not 0 (the surface is not flat). */
int specular_bump_moments(const mtl_params *p, specular_family family, float m[5]);
/* The microfacet widths the family's own roughness and anisotropy give (the
 * widths specular_setup uses), before any Bump-To-Roughness. */
microfacet specular_own_microfacet(const mtl_params *p, specular_family family);
/* specular_setup with the family's roughness and anisotropy replaced by
 * `roughness` and `anisotropy` (those of a Bump-To-Roughness lobe, b2r.h). */
int specular_setup_widths(specular_state *s, const mtl_params *p, specular_family family,
                          float roughness, float anisotropy);
LOBE_FUNCTIONS(specular, specular_state)

/* Cells of a Fresnel table: FRESNEL_TABLE_STEPS steps of the cosine, a
 * cell about each node i / FRESNEL_TABLE_STEPS (half cells at 0 and 1). */
#define FRESNEL_TABLE_STEPS 16
#define FRESNEL_TABLE_CELLS (FRESNEL_TABLE_STEPS + 1)
/* Largest difference, per channel, a Fresnel table may have from the exact
 * Fresnel: a lobe keeps the exact Fresnel unless its table is within half of
 * it at 16 check points per step (specular.c). */
#define FRESNEL_TABLE_TOL 1e-3f

/* A lobe's facet Fresnel as a function of the cosine c to the facet normal
 * (what specular_fresnel gives: the tint, and the refraction into a coat
 * above, included): in cell i, the nearest node to x = 16 c, one cubic in
 * f = x - i (in [-1/2, 1/2]) through the exact values at four evenly spaced
 * points of the cell's part of [0, 1], its ends included (so continuous
 * across cells). coef[i][p][lane] multiplies f^p; lanes r, g, b and a padding
 * lane. The direction-table option (mtl_bsdf_options.tabulate) makes one for
 * a lobe with a physical Fresnel: the complex conductor or per-channel
 * dielectric equations cost two square roots and two divisions in a row per
 * call, the table a rounding, a load and a cubic. */
typedef struct fresnel_table {
    float coef[FRESNEL_TABLE_CELLS][4][4];
} fresnel_table;

/* Fill *t for the lobe s (after the dispatcher's layer_under_coat) and
 * return 1 when s has a physical Fresnel (artistic colours cost no less than
 * the table), none of its channels is a dielectric below IOR 1 (whose total
 * internal reflection is a kink no cubic follows), and the table is within
 * FRESNEL_TABLE_TOL of the exact Fresnel at all its check points; else 0. */
int specular_fresnel_table(const specular_state *s, fresnel_table *t);

/* The table's Fresnel at cosine c, each channel clamped to [0, 1]; c outside
 * [0, 1] reads the end cells, NaN the first. The cell is found by
 * rounding with the 1.5 * 2^23 trick (an add and a subtract give both the
 * nearest integer and the offset; the integer is the float's low mantissa
 * bits) instead of a float-integer conversion each way; the cubic is
 * evaluated in Estrin's form (two independent halves). */
static inline rgb fresnel_table_eval(const fresnel_table *t, float c)
{
    const float magic = 12582912.0f; /* 1.5 * 2^23: x + magic rounds x to an integer */
#if defined(__SSE2__)
    /* maxss gives its second operand, 0, for NaN c */
    __m128 x = _mm_mul_ss(_mm_max_ss(_mm_set_ss(c), _mm_setzero_ps()),
                          _mm_set_ss((float)FRESNEL_TABLE_STEPS));
    __m128 y = _mm_add_ss(x, _mm_set_ss(magic));
    uint32_t i = (uint32_t)_mm_cvtsi128_si32(_mm_castps_si128(y)) & 0x3fffffu;
    i = i < FRESNEL_TABLE_CELLS - 1 ? i : FRESNEL_TABLE_CELLS - 1;
    __m128 f = _mm_sub_ss(x, _mm_sub_ss(y, _mm_set_ss(magic)));
    f = _mm_shuffle_ps(f, f, 0);
    const float(*k)[4] = t->coef[i];
    __m128 f2 = _mm_mul_ps(f, f);
    __m128 lo = _mm_add_ps(_mm_loadu_ps(k[0]), _mm_mul_ps(_mm_loadu_ps(k[1]), f));
    __m128 hi = _mm_add_ps(_mm_loadu_ps(k[2]), _mm_mul_ps(_mm_loadu_ps(k[3]), f));
    __m128 v = _mm_add_ps(lo, _mm_mul_ps(f2, hi));
    v = _mm_min_ps(_mm_max_ps(v, _mm_setzero_ps()), _mm_set1_ps(1));
    return rgb_make(_mm_cvtss_f32(v), _mm_cvtss_f32(_mm_shuffle_ps(v, v, 1)),
                    _mm_cvtss_f32(_mm_shuffle_ps(v, v, 2)));
#else
    float x = (c > 0 ? c : 0) * (float)FRESNEL_TABLE_STEPS;
    float r = (x + magic) - magic;
    uint32_t i = (uint32_t)r;
    i = i < FRESNEL_TABLE_CELLS - 1 ? i : FRESNEL_TABLE_CELLS - 1;
    float f = x - r, f2 = f * f, F[3];
    const float(*k)[4] = t->coef[i];
    for (int l = 0; l < 3; l++)
        F[l] = clamp01_nan0((k[0][l] + k[1][l] * f) + f2 * (k[2][l] + k[3][l] * f));
    return rgb_make(F[0], F[1], F[2]);
#endif
}
/* specular_eval and specular_sample with the facet Fresnel read from ft
 * (NULL: the exact one, as the plain functions; specular_pdf needs none). */
void specular_eval_ft(const specular_state *s, const fresnel_table *ft, vec3 wo, vec3 wi,
                      mtl_transport mode, lobe_eval *out);
int specular_sample_ft(const specular_state *s, const fresnel_table *ft, vec3 wo,
                       const float u[3], mtl_transport mode, lobe_sample *out);
/* specular_sample_ft's visible-normal sample alone (no multiple-scattering
 * draw), for a non-delta lobe and a finite wo with wo.z > 0; u0, u1 in
 * [0, 1]. The same record as specular_sample_ft when it takes that branch. */
int specular_sample_visible(const specular_state *s, const fresnel_table *ft, vec3 wo, float u0,
                            float u1, lobe_sample *out);
/* ---- the Kulla-Conty lobe of a tabulated mixture ----
 * A mixture with a direction table (bsdf.c, mtl_bsdf_options.tabulate)
 * reads a compensated lobe's 1 - E and its sampling share from the table,
 * which is linear in t = mu^(1/4) between SPECULAR_MS_NODES nodes t_n =
 * n / (N - 1). Its multiple-scattering lobe is built on that function Et
 * (E at the nodes, as ms_energy gives it):
 *   f_ms = ms_color (1 - Et(mu_o)) (1 - Et(mu_i)) norm,
 *   norm = 1 / (pi (1 - Et_avg)) = 1 / (2 pi total),
 * and drawn with the density (1 - Et(mu_i)) mu_i norm exactly: no E lookup
 * nor share division per record, and the pdf is still the sampler's. The
 * terms of a direction, ko for wo and ki for wi: {1 - Et(mu), q(mu)}, q the
 * share ms_share interpolated between the nodes. */
#define SPECULAR_MS_NODES 64
typedef struct specular_ms_row {
    float g[SPECULAR_MS_NODES];   /* 1 - E at the nodes, in [0, 1] */
    float cum[SPECULAR_MS_NODES]; /* int_0^t_n (1 - Et) 4 t^7 dt / total: 0 .. 1 */
    float total;                  /* int_0^1 (1 - Et(mu)) mu dmu */
    float norm;                   /* 1 / (2 pi total) */
} specular_ms_row;
/* The row of a compensated, non-delta lobe, and the sampling share q at the
 * nodes; 0 (a zero row and q) when the lobe has no multiple-scattering part. */
int specular_ms_row_build(const specular_state *s, specular_ms_row *row,
                          float q[SPECULAR_MS_NODES]);
/* specular_eval_ft's record with the tabulated Kulla-Conty lobe. */
void specular_eval_tab(const specular_state *s, const fresnel_table *ft, vec3 wo, vec3 wi,
                       const float ko[2], const float ki[2], float norm, lobe_eval *out);
/* The tabulated Kulla-Conty lobe added to the single-scattering record *e
 * (f, and the pdfs made the sampler's mixture); zero if not finite. */
void specular_add_ms_tab(const specular_state *s, vec3 wo, vec3 wi, const float ko[2],
                         const float ki[2], float norm, lobe_eval *e);
/* A sample of the tabulated lobe for u in [0, 1): the Kulla-Conty part with
 * probability q_o (wo's share), else a visible normal. Returns 1 for any wi
 * above the surface, with the single-scattering record only (its pdf may be
 * 0): the caller adds the Kulla-Conty part with wi's terms. */
int specular_sample_tab(const specular_state *s, const fresnel_table *ft, vec3 wo,
                        const float u[3], float q_o, const specular_ms_row *row,
                        lobe_sample *out);
/* Clearcoat Beer-Lambert transmittance for the lobes beneath the coat, for
 * light entering along wi and leaving along wo (1 without absorption). */
rgb specular_coat_transmittance(const specular_state *s, vec3 wo, vec3 wi);
/* The lobe's directional albedo at cosine mu (in [0, 1], clamped) as the
 * energy fits estimate it, Kulla-Conty term included: what it takes from the
 * lobes beneath. Per channel in [0, 1]. */
rgb specular_energy(const specular_state *s, float mu);
/* The lobe's average Fresnel Favg = 2 int F mu dmu per channel (energy.h). */
rgb specular_average_fresnel(const specular_state *s);

/* ------------------------------------------------ layer attenuation -- */
/* layering.c: the Fresnel energy compensation of the course notes (sec.
 * 3.3, issue 5). The clearcoat takes the energy it reflects from every other
 * lobe (clearcoatEnergyCompensation); the specular and rough specular take
 * theirs from the base lobes (specularEnergyCompensation). With E(mu) the
 * layer's directional albedo (specular_energy) and c its strength, a lobe
 * beneath is multiplied per channel by 1 - c + c a(wo, wi). With both
 * directions above the surface a is separable, a = g(mu_o) g(mu_i), and g
 * is what makes the lobe keep 1 - E(mu_o) of its energy:
 *   g(mu_o) int f(wo, wi) g(mu_i) mu_i dw_i = 1 - E(mu_o).
 * For diffuse-like lobes g = (1 - E) / sqrt(1 - Eavg) (Kelemen et al. 2001,
 * exact for a Lambertian). For the glossy microfacet lobes g is solved at
 * setup on ENERGY_N_TRANSFER nodes with the lobe's tabulated transfer
 * (layer_solve_scaling; exact at the nodes for the compensated white lobe
 * the table describes). Otherwise (delta lobes, glass) the form is
 * (1 - E(mu_o)) (1 - E(mu_i)) / sqrt(T(mu_o) T(mu_i)), T(mu) = (1 - beta)
 * (1 - E(mu)) + beta (1 - Eavg), beta = alpha / sqrt(mu) at most 1 (a
 * fitted law; beta 0, a mirror, gives sqrt((1 - E(mu_o))(1 - E(mu_i))),
 * exact as mu_i = mu_o). tests/reference/test_layering.c measures the
 * errors. With one direction
 * above and one below (transmission): a = 1 - E(mu) of the one above; with
 * both below: a = 1. Every form is symmetric in wo and wi, so the BSDF
 * stays reciprocal. */

/* Whether lobe `lobe` (mtl_lobe) lies beneath layer `layer`
 * (MTL_LOBE_CLEARCOAT, _SPECULAR or _ROUGH_SPECULAR); 0 for any other pair.
 * The clearcoat covers every other lobe; the two speculars cover diffuse,
 * backDiffuse, fuzz, subsurface, singleScatter and glass, but not each
 * other, the iridescence (their sibling on the base) or the clearcoat. Which
 * form a covered lobe takes follows from its spread beta (1: Kelemen's) and
 * whether it has a transfer (the solved scaling). */
int layer_covers(int layer, int lobe);

/* A glossy lobe's layer transfer (energy.h, energy_transfer_table) at its
 * fixed width: two alpha rows of [mu][k] values and the weight of the upper
 * one. With it, T is the lobe's own mean of 1 - E over where it scatters,
 * not the beta law. */
typedef struct transfer_slice {
    const float *lo, *hi; /* [ENERGY_N_MU][ENERGY_N_TRANSFER] each */
    float t;              /* weight of hi */
} transfer_slice;

/* The transfer slice of ndf at width alpha (clamped). */
transfer_slice layer_transfer_slice(int ndf, float alpha);
/* The cosine of transfer node k: (k / (ENERGY_N_TRANSFER - 1))^2. */
float layer_transfer_node_mu(int k);

/* The separable reciprocal attenuation g(mu_o) g(mu_i) that makes a lobe
 * with this transfer keep exactly 1 - E(mu_o) of its energy at the nodes:
 * solves g_n sum_k Phi_k(mu_n) g_k = c_n (c_n = 1 - E at node n) for
 * g > 0 per channel, by three damped fixed-point steps. g (the nodes' values,
 * hat-interpolated in sqrt(mu) by layer_scaling_at) replaces
 * (1 - E)/sqrt(T) for glossy lobes. */
void layer_solve_scaling(const transfer_slice *ts, const rgb *c, rgb *g);
rgb layer_scaling_at(const rgb *g, float mu);

/* One direction's half of a layer factor: with both directions above the
 * surface, a = h(mu_o) h(mu_i) (times the coat darkening), so each
 * direction's half is worked out once, for every evaluation that uses it. */
typedef struct layer_half {
    rgb h;   /* g(mu) (the solved scaling) or (1 - E)/sqrt(T) (the beta law) */
    float k; /* sqrt(K(mu)) of the coat darkening, K(mu) = (1 - beta) E(mu) + beta
                k_rough clamped to [0, 1]; 0 when the lobe is not darkened. For a
                lobe with a trap row (layer_half_at's trap >= 0): -sqrt(K1(mu)),
                negative to select layer_join's two-return form */
} layer_half;

/* The half of a lobe of spread beta in [0, 1] beneath s at a direction above
 * the surface of cosine mu, where the layer's 1 - E is `out`. G (NULL: the
 * form with T from the beta law) is the lobe's solved scaling at mu
 * (layer_scaling_at). darken: the lobe has an average albedo that the coat
 * darkens (with k_rough > 0); trap: its row value from layer_trap_row, or
 * negative for the beta-law K. A negative beta (not beneath) gives h = 1. */
void layer_half_at(const specular_state *s, rgb out, float mu, float beta, const rgb *G,
                   int darken, float trap, layer_half *h);

/* The light the clearcoat `coat` traps over the glossy specular-family
 * `lobe` of microfacet m (energy.h energy_trap_ms_D/K1 for a compensated
 * base beneath a coat of the coat's roughness, energy_trap_table for a
 * single-scattering one beneath a smooth coat, blended by the lobe's
 * specularEnergyCompensation): K1(mu), the share of the light that the
 * coat's underside turns back after the lobe's first bounce (most of it
 * beyond the critical angle), times how strongly the coat reflects against
 * the dielectric of its IOR (w = coat_strength). *albedo, the lobe's average albedo rho per channel on
 * entry, becomes b = (1 - rho) / (1 - rho K2), K2 the return of the later
 * bounces (one value per lobe, from the row means of D and K1, times w), so
 * that layer_join's darkening is 1 - u(mu_o) u(mu_i) b. row gets u(mu)^2
 * (layer_half_at takes its square root as `trap`; negative: none), u solved
 * on the transfer nodes (ts: the lobe's transfer slice; c: the coat's 1 - E
 * at the transfer nodes; g: the lobe's scaling solved from them,
 * layer_solve_scaling) so that the
 * darkened lobe keeps c_n (1 - K1(mu_n) b) at node n: the walk's D at rho 0
 * and 1, and at ENERGY_TRAP_RHO for the mean over mu, where sqrt(K1(mu_o)
 * K1(mu_i)) darkens a lobe seen at grazing too little (it reflects towards
 * the normal, where K1 is smaller). */
void layer_trap_row(const specular_state *coat, const specular_state *lobe, const microfacet *m,
                    const transfer_slice *ts, const rgb *c, const rgb *g, float *row, rgb *albedo);
/* Put the specular-family `lobe` beneath `coat` (lobe.h under_coat): its
 * Fresnel is taken at the cosine refracted into the coat, blended in by the
 * coat's strength (as layer_trap_row) times clearcoatEnergyCompensation. */
void layer_under_coat(const specular_state *coat, specular_state *lobe);

/* (1 - K) / (1 - rho K) for rho already clamped to [0, 1]. */
static inline float layer_darkening_unit(float k, float rho)
{
    float d = 1 - rho * k;
    return d > 0 ? (1 - k) / d : 1;
}

/* (1 - K) / (1 - rho K), in (0, 1] for rho in [0, 1). */
static inline float layer_darkening(float k, float rho)
{
    return layer_darkening_unit(k, clampf(rho, 0, 1));
}

/* The coat darkening per channel for K = k (layer_join). */
static inline rgb layer_darkening_rgb(float k, const rgb *albedo)
{
    if (albedo->r == albedo->g && albedo->g == albedo->b) /* a grey lobe: one division */
        return rgb_gray(layer_darkening(k, albedo->g));
    return rgb_make(layer_darkening(k, albedo->r), layer_darkening(k, albedo->g),
                    layer_darkening(k, albedo->b));
}

/* The trapped light's darkening 1 - k b per channel (b from layer_trap_row). */
static inline rgb layer_trapped_darkening(float k, const rgb *b)
{
    return rgb_make(1 - k * b->r, 1 - k * b->g, 1 - k * b->b);
}

/* The coat darkening of layer_join for K = k_o k_i of halves o and i: the
 * trapped light's form when either is a trap row's (negative k), else the
 * beta law's. */
static inline rgb layer_coat_darkening(float k_o, float k_i, const rgb *albedo)
{
    return k_o < 0 || k_i < 0 ? layer_trapped_darkening(k_o * k_i, albedo)
                              : layer_darkening_rgb(k_o * k_i, albedo);
}

/* The factor 1 - c + c a of a lobe beneath s per channel, finite and >= 0,
 * from the halves of wo and wi (used only when both_top: both directions
 * above the surface; otherwise a = out_o out_i, the layer's 1 - E of each
 * direction, 1 below). With `albedo` (the lobe's average albedo per channel;
 * NULL: none) and a layer with k_rough > 0 (the clearcoat), a also carries
 * the coat darkening (1 - K) / (1 - albedo K): the light the coat's
 * underside reflects back to the lobe, which a coloured lobe partly absorbs
 * (OpenPBR's "darkening"), K = k_o k_i. A white lobe is not darkened. With
 * halves of a trap row (k < 0), albedo is layer_trap_row's b and the
 * darkening 1 - k_o k_i b. */
static inline rgb layer_join(const specular_state *s, rgb out_o, rgb out_i, int both_top,
                             const layer_half *o, const layer_half *i, const rgb *albedo)
{
    rgb a;
    if (both_top) {
        a = rgb_mul(o->h, i->h);
        if (albedo && s->k_rough > 0) /* a negative half: the trapped light's form */
            a = rgb_mul(a, layer_coat_darkening(o->k, i->k, albedo));
    } else {
        a = rgb_mul(out_o, out_i); /* the one above; 1 for the other */
    }
    float c = s->atten;
    return rgb_make(sanitize_nonneg(1 - c + c * a.r), sanitize_nonneg(1 - c + c * a.g),
                    sanitize_nonneg(1 - c + c * a.b));
}

/* The spread beta of a glossy lobe of microfacet width alpha (the diffuse
 * lobes use 1). */
float layer_beta(float alpha);

int iridescence_setup(iridescence_state *s, const mtl_params *p);
LOBE_FUNCTIONS(iridescence, iridescence_state)
int fuzz_setup(fuzz_state *s, const mtl_params *p);
LOBE_FUNCTIONS(fuzz, fuzz_state)
int subsurface_setup(subsurface_state *s, const mtl_params *p);
LOBE_FUNCTIONS(subsurface, subsurface_state)
int single_scatter_setup(single_scatter_state *s, const mtl_params *p);
LOBE_FUNCTIONS(single_scatter, single_scatter_state)
int glass_setup(glass_state *s, const mtl_params *p);
LOBE_FUNCTIONS(glass, glass_state)

#endif /* MTL_LOBE_H */
