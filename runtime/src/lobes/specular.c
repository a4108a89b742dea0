/*
 * specular.c - the three microfacet specular lobes of PxrSurface (primary
 * specular, rough specular, clearcoat; REFERENCES.md sec. 4). One
 * implementation: a GGX or Beckmann reflection-only BRDF
 *   f = F(wo.m) D(m) G2(wo, wi) / (4 mu_o mu_i),  m = normalize(wo + wi)
 * (Walter et al. 2007 eq. 20 with Heitz 2014's height-correlated G2), for
 * wo, wi both above the surface. F is the artistic face/edge Fresnel, or in
 * physical mode the exact conductor (any k > 0) or dielectric Fresnel per
 * channel times the face colour as a tint. Sampling draws m from the visible
 * normals of wo and reflects; pdf = D_wo(m) / (4 wo.m) = G1(wo) D(m) / (4 mu_o).
 *
 * Below MTL_DELTA_ALPHA the lobe is a mirror: sample returns reflect(wo, n)
 * with f = F(mu_o) / mu_i and discrete probability 1; eval and pdf give 0.
 *
 * The clearcoat's absorption does not tint its own reflection (that light
 * never enters the coat); it is the transmittance specular_coat_transmittance
 * gives the lobes beneath it.
 */
#include <string.h>

#include "energy.h"

/* Largest IOR and extinction coefficient kept (schema: n in [0.01, 5], k in
 * [0, 10]); clamping keeps eta^2 and k^2 far from overflow. */
#define SPECULAR_MAX_IOR 100.0f
/* Smallest real IOR: n = 0 would divide by zero in Snell's law. */
#define SPECULAR_MIN_IOR 0.01f
/* Largest Fresnel exponent kept; (1 - mu)^p is already 0 or 1 beyond it. */
#define SPECULAR_MAX_SHAPE 1000.0f
/* Largest absorption (coefficient x thickness) kept: exp(-1e6) is 0 already. */
#define COAT_MAX_ABSORPTION 1e6f
/* Smallest refracted cosine inside the coat: bounds the path length 1/mu'. */
#define COAT_MIN_COS 1e-6f

/* One family's parameters, read from the block by name prefix. */
typedef struct specular_params {
    int32_t mode, ndf;
    rgb face, edge, ior, k;
    float shape, roughness, anisotropy;
} specular_params;

#define SPECULAR_LOAD_(q, p, P)                                    \
    do {                                                           \
        (q).mode = (p)->P##FresnelMode;                            \
        (q).ndf = (p)->P##ModelType;                               \
        (q).face = (p)->P##FaceColor;                              \
        (q).edge = (p)->P##EdgeColor;                              \
        (q).ior = (p)->P##Ior;                                     \
        (q).k = (p)->P##ExtinctionCoeff;                           \
        (q).shape = (p)->P##FresnelShape;                          \
        (q).roughness = (p)->P##Roughness;                         \
        (q).anisotropy = (p)->P##Anisotropy;                       \
    } while (0)

static specular_params family_params(const mtl_params *p, specular_family family)
{
    specular_params q;
    if (family == SPECULAR_ROUGH)
        SPECULAR_LOAD_(q, p, roughSpecular);
    else if (family == SPECULAR_CLEARCOAT)
        SPECULAR_LOAD_(q, p, clearcoat);
    else
        SPECULAR_LOAD_(q, p, specular);
    return q;
}

static inline rgb rgb_clamp_nan(rgb c, float lo, float hi, float fallback)
{
    return rgb_make(clampf_nan(c.r, lo, hi, fallback), clampf_nan(c.g, lo, hi, fallback),
                    clampf_nan(c.b, lo, hi, fallback));
}

static int rgb_is_gray(rgb c) { return c.r == c.g && c.g == c.b; }
static rgb specular_fresnel(const specular_state *s, float c);

/* The clearcoat's absorption (coefficient x thickness, per channel) and the
 * real coat IOR used to refract into it: the mean of the clearcoatIor
 * channels, at least 1 (a coat less dense than air would have no refracted
 * path at grazing incidence). Zero absorption for the other families. */
static void setup_coat(specular_state *s, const mtl_params *p, specular_family family)
{
    s->absorption = rgb_gray(0);
    s->coat_eta = 1;
    if (family != SPECULAR_CLEARCOAT)
        return;
    float d = sanitize_nonneg(p->clearcoatThickness);
    rgb sigma = rgb_clamp_nan(p->clearcoatAbsorptionTint, 0, COAT_MAX_ABSORPTION, 0);
    s->absorption = rgb_clamp_nan(rgb_scale(sigma, d), 0, COAT_MAX_ABSORPTION, 0);
    float n = (s->eta.r + s->eta.g + s->eta.b) / 3;
    s->coat_eta = fmaxf(n, 1);
}

/* The lobe's average Fresnel Favg = 2 int F mu dmu per channel (energy.h),
 * with the same F the lobe evaluates. */
static rgb specular_favg(const specular_state *s)
{
    if (s->fresnel_mode == MTL_FRESNEL_ARTISTIC) {
        if (rgb_is_gray(s->face) && rgb_is_gray(s->edge)) /* the same value three times */
            return rgb_gray(energy_favg_artistic(s->face.r, s->edge.r, s->shape));
        return energy_favg_artistic_rgb(s->face, s->edge, s->shape);
    }
    if (s->is_conductor)
        return rgb_mul(energy_favg_conductor(s->eta, s->k), s->face);
    float fr = energy_favg_dielectric(s->eta.r);
    float fg = s->eta.g == s->eta.r ? fr : energy_favg_dielectric(s->eta.g);
    float fb = s->eta.b == s->eta.r ? fr : energy_favg_dielectric(s->eta.b);
    return rgb_mul(rgb_make(fr, fg, fb), s->face);
}

/* The mean IOR of a physical dielectric lobe, or 0 when the lobe's albedo
 * is not in the coat table (artistic, conductor, IOR outside [1, 3]). */
static float table_eta(const specular_state *s)
{
    if (s->fresnel_mode != MTL_FRESNEL_PHYSICAL || s->is_conductor)
        return 0;
    float n = (s->eta.r + s->eta.g + s->eta.b) / 3;
    return n >= ENERGY_ETA_MIN && n <= ENERGY_ETA_MAX ? n : 0;
}

/* The two-point Gauss rule on [0, 1] for the weight mu (1 - mu)^p (exact
 * for cubics times the weight): nodes x and weights w from the moments
 * M_k = int mu^k mu (1 - mu)^p dmu = B(k + 2, p + 1), which follow from
 * M_0 = 1 / ((p + 1)(p + 2)) and M_{k+1} = M_k (k + 2) / (k + p + 3). */
static void gauss2_weighted(float p, float x[2], float w[2])
{
    double m0 = 1 / ((p + 1.0) * (p + 2.0)), m1 = m0 * 2 / (p + 3.0);
    double m2 = m1 * 3 / (p + 4.0), m3 = m2 * 4 / (p + 5.0);
    double det = m1 * m1 - m0 * m2; /* < 0 (Cauchy-Schwarz) */
    double a = (m0 * m3 - m1 * m2) / det, b = (m2 * m2 - m1 * m3) / det;
    double r = sqrt(fmax(a * a - 4 * b, 0));
    double x0 = (-a - r) / 2, x1 = (-a + r) / 2;
    double w0 = x1 > x0 ? (m0 * x1 - m1) / (x1 - x0) : m0;
    x[0] = (float)x0, x[1] = (float)x1;
    w[0] = (float)w0, w[1] = (float)(m0 - w0);
}

/* 2 int F(mu) E(mu) mu dmu, the average of the FRESNEL_E energy model: for
 * the artistic Fresnel face + (edge - face)(1 - mu)^p, face Eavg plus
 * (edge - face) times the two-point Gauss rule of E for the weight
 * mu (1 - mu)^p; for the other Fresnels (conductors: a steep rise at
 * grazing) four-point Gauss-Legendre of F E mu. Its error against quadrature is measured in tests/fits. */
static rgb fresnel_e_average(const specular_state *s, float eavg)
{
    float x[2], w[2];
    if (s->fresnel_mode == MTL_FRESNEL_ARTISTIC) {
        gauss2_weighted(s->shape, x, w);
        float e_edge = 2 * (w[0] * energy_slice_eval(&s->E, x[0]) +
                            w[1] * energy_slice_eval(&s->E, x[1]));
        rgb d = rgb_make(s->edge.r - s->face.r, s->edge.g - s->face.g, s->edge.b - s->face.b);
        return rgb_add(rgb_scale(s->face, eavg), rgb_scale(d, e_edge));
    }
    /* Four-point Gauss-Legendre on [0, 1] (Abramowitz & Stegun table 25.4). */
    static const float gx[4] = {0.0694318442f, 0.3300094782f, 0.6699905218f, 0.9305681558f};
    static const float gw[4] = {0.1739274226f, 0.3260725774f, 0.3260725774f, 0.1739274226f};
    rgb sum = rgb_gray(0);
    for (int i = 0; i < 4; i++)
        sum = rgb_add(sum, rgb_scale(specular_fresnel(s, gx[i]),
                                     2 * gw[i] * gx[i] * energy_slice_eval(&s->E, gx[i])));
    return sum;
}

/* c clamped to [0, 1] per channel; c finite (no NaN test needed). */
static rgb rgb_unit_clamp(rgb c)
{
    return rgb_make(clampf(c.r, 0, 1), clampf(c.g, 0, 1), clampf(c.b, 0, 1));
}

/* The coat's internal reflectance for diffuse light from below, 1 -
 * (1 - Favg) / eta^2 (what leaves through a dielectric from the dense side
 * is its outside transmittance 1 - Favg scaled by 1 / eta^2, Kulla & Conty
 * 2017), with eta the mean physical IOR, or for the artistic Fresnel the
 * IOR whose normal reflectance is the face colour's luminance. */
static float coat_internal_reflectance(const specular_state *s, rgb favg)
{
    float eta;
    if (s->fresnel_mode == MTL_FRESNEL_PHYSICAL) {
        eta = (s->eta.r + s->eta.g + s->eta.b) / 3;
    } else {
        float r0 = sqrtf(clampf(rgb_luminance(s->face), 0, 0.81f));
        eta = (1 + r0) / (1 - r0);
    }
    if (!(eta > 1))
        return 0;
    return clampf(1 - (1 - rgb_luminance(favg)) / (eta * eta), 0, 1);
}

/* The albedo of the lobe with the Fresnel (1 - wo.m)^p alone, from e =
 * E(mu) and g5 = G5(mu), the tabulated Schlick edge albedo (s->R,
 * energy_slice_schlick): for p = 5 it is G5 (exact up to the fit); for
 * another p, E (G5 / E)^(p / 5), exact for a smooth lobe and for p = 5, an
 * approximation in between (tests/fits measures it). */
static float artistic_edge_energy(const specular_state *s, float e, float g5)
{
    if (s->shape == 5)
        return clampf(g5, 0, e);
    float r = e > 0 ? clampf(g5 / e, 0, 1) : 0;
    return e * (r > 0 ? powf(r, s->shape / 5) : (s->shape == 0));
}

/* 2 int (face E + (edge - face) G) mu dmu: from the tables' averages for
 * p = 5, else by four-point Gauss-Legendre of artistic_edge_energy. */
static rgb artistic_average(const specular_state *s, float eavg, float g5avg)
{
    float gavg = g5avg;
    if (s->shape != 5) {
        static const float gx[4] = {0.0694318442f, 0.3300094782f, 0.6699905218f, 0.9305681558f};
        static const float gw[4] = {0.1739274226f, 0.3260725774f, 0.3260725774f, 0.1739274226f};
        gavg = 0;
        for (int i = 0; i < 4; i++)
            gavg += 2 * gw[i] * gx[i] * artistic_edge_energy(s, energy_slice_eval(&s->E, gx[i]),
                                                             energy_slice_eval(&s->R, gx[i]));
    }
    rgb d = rgb_make(s->edge.r - s->face.r, s->edge.g - s->face.g, s->edge.b - s->face.b);
    return rgb_add(rgb_scale(s->face, eavg), rgb_scale(d, gavg));
}


/*
 * Energy compensation (issue 5, REFERENCES.md sec. 4 and 5). The Kulla-Conty
 * lobe of strength specularEnergyCompensation (every family): colour Fms =
 * Favg^2 Eavg / (1 - Favg (1 - Eavg)), tables at the isotropic-equivalent
 * alpha = sqrt(alpha_x alpha_y) (the tables are isotropic). The attenuation
 * strength for the lobes beneath: clearcoatEnergyCompensation for the
 * clearcoat, specularEnergyCompensation for the two speculars; with it the
 * energy model and its hemispherical average. A delta lobe has no
 * multiple scattering (E = 1 below MTL_DELTA_ALPHA).
 */
/* The slice's value at node i of mu (t = 0 in slice_at), clamped as
 * slice_at clamps. */
static float slice_node(const energy_slice *s, int i)
{
    const float *a = s->lo, *b = s->hi;
    float v = 0;
    v += s->w[0] * a[i];
    v += s->w[1] * a[ENERGY_N_MU + i];
    v += s->w[2] * b[i];
    v += s->w[3] * b[ENERGY_N_MU + i];
    return clampf_nan(v, 0, 1, 0);
}

static void setup_compensation(specular_state *s, const mtl_params *p, specular_family family)
{
    float ms = clampf_nan(p->specularEnergyCompensation, 0, 1, 0);
    s->atten = clampf_nan(family == SPECULAR_CLEARCOAT ? p->clearcoatEnergyCompensation
                                                       : p->specularEnergyCompensation,
                          0, 1, 0);
    s->ms_color = rgb_gray(0);
    s->ms_norm = s->ms_lum = s->ss_lum = 0;
    s->energy_avg = rgb_gray(0);
    s->uses_fits = 0;
    s->energy_model = s->is_delta ? SPECULAR_ENERGY_DELTA : SPECULAR_ENERGY_FRESNEL_E;
    if (s->is_delta)
        ms = 0;
    if (!(ms > 0) && !(s->atten > 0))
        return;
    s->uses_fits = 1;
    float alpha = sqrtf(s->mf.alpha_x * s->mf.alpha_y);
    float eavg;
    s->E = energy_slice_ms(s->mf.ndf, alpha, &eavg);
    rgb favg = specular_favg(s);
    s->ss_lum = rgb_luminance(favg);
    if (ms > 0 && 1 - eavg >= ENERGY_MIN_ONE_MINUS_EAVG) {
        s->ms_color = rgb_scale(rgb_make(energy_kc_fresnel_factor(favg.r, eavg),
                                         energy_kc_fresnel_factor(favg.g, eavg),
                                         energy_kc_fresnel_factor(favg.b, eavg)),
                                ms);
        s->ms_lum = rgb_luminance(s->ms_color);
        s->ms_norm = s->ms_lum > 0 ? 1 / (MTL_PI * (1 - eavg)) : 0;
        for (int i = 0; i < ENERGY_N_MU; i++) s->E_row[i] = slice_node(&s->E, i);
    }
    if (!(s->atten > 0))
        return;
    rgb ms_avg = rgb_scale(s->ms_color, s->ms_norm > 0 ? 1 - eavg : 0);
    float n = table_eta(s);
    s->k_rough = family == SPECULAR_CLEARCOAT ? coat_internal_reflectance(s, favg) : 0;
    if (family == SPECULAR_CLEARCOAT) {
        /* Favg of the smooth dielectric: the alpha = 0 row of the coat's
         * averages (a table lookup, not energy_favg_dielectric's quadrature) */
        float fd = energy_coat_reflected_avg(MTL_NDF_GGX, 0, s->coat_eta);
        s->coat_strength = fd > 0 ? clampf(rgb_luminance(favg) / fd, 0, 1) : 0;
    }
    if (s->is_delta) {
        s->energy_avg = rgb_unit_clamp(favg);
    } else if (s->fresnel_mode == MTL_FRESNEL_ARTISTIC) {
        s->energy_model = SPECULAR_ENERGY_ARTISTIC;
        float g5avg;
        s->R = energy_slice_schlick(s->mf.ndf, alpha, &g5avg);
        s->energy_avg = rgb_unit_clamp(rgb_add(artistic_average(s, eavg, g5avg), ms_avg));
    } else if (n > 0) {
        s->energy_model = SPECULAR_ENERGY_TABLE;
        s->R = energy_slice_coat_reflected(s->mf.ndf, alpha, n);
        float ravg = energy_coat_reflected_avg(s->mf.ndf, alpha, n);
        s->energy_avg = rgb_unit_clamp(rgb_add(rgb_scale(s->face, ravg), ms_avg));
    } else {
        s->energy_avg = rgb_unit_clamp(rgb_add(fresnel_e_average(s, eavg), ms_avg));
    }
}

/*
 * Set up one specular family from the block parameters (SPECULAR_PRIMARY
 * reads specular*, SPECULAR_ROUGH roughSpecular*, SPECULAR_CLEARCOAT
 * clearcoat* plus clearcoatThickness and clearcoatAbsorptionTint). Every
 * value is clamped (colours to [0, 1], IOR to [0.01, 100], k to [0, 100],
 * NaN to the schema default or 0). Returns MTL_BSDF_REFLECTION | GLOSSY, or
 * | SPECULAR for a delta lobe, or 0 when the Fresnel colours are black.
 */
static int setup_params(specular_state *s, const mtl_params *p, specular_family family,
                        specular_params q)
{
    s->under_coat = 0;
    s->under_coat_inv_eta2 = 1;
    s->coat_strength = 0;
    s->mf = microfacet_make(q.ndf, q.roughness, q.anisotropy, &s->is_delta);
    s->pi_alpha2 = MTL_PI * s->mf.alpha_x * s->mf.alpha_y;
    s->fresnel_mode = q.mode == MTL_FRESNEL_PHYSICAL ? MTL_FRESNEL_PHYSICAL : MTL_FRESNEL_ARTISTIC;
    s->face = rgb_clamp_nan(q.face, 0, 1, 0);
    s->edge = rgb_clamp_nan(q.edge, 0, 1, 0);
    s->shape = clampf_nan(q.shape, 0, SPECULAR_MAX_SHAPE, 5);
    s->eta = rgb_clamp_nan(q.ior, SPECULAR_MIN_IOR, SPECULAR_MAX_IOR, 1.5f);
    s->k = rgb_clamp_nan(q.k, 0, SPECULAR_MAX_IOR, 0);
    s->is_conductor = rgb_any_positive(s->k);
    if (s->is_conductor)
        conductor_ior_make(s->eta, s->k, &s->ior);
    setup_coat(s, p, family);
    setup_compensation(s, p, family);
    int lit = rgb_any_positive(s->face) ||
              (s->fresnel_mode == MTL_FRESNEL_ARTISTIC && rgb_any_positive(s->edge));
    if (!lit)
        return 0;
    return MTL_BSDF_REFLECTION | (s->is_delta ? MTL_BSDF_SPECULAR : MTL_BSDF_GLOSSY);
}

int specular_setup(specular_state *s, const mtl_params *p, specular_family family)
{
    return setup_params(s, p, family, family_params(p, family));
}

/* See lobe.h: the family's roughness and anisotropy replaced. */
int specular_setup_widths(specular_state *s, const mtl_params *p, specular_family family,
                          float roughness, float anisotropy)
{
    specular_params q = family_params(p, family);
    q.roughness = roughness;
    q.anisotropy = anisotropy;
    return setup_params(s, p, family, q);
}

/* See lobe.h. */
microfacet specular_own_microfacet(const mtl_params *p, specular_family family)
{
    specular_params q = family_params(p, family);
    return microfacet_make(q.ndf, q.roughness, q.anisotropy, NULL);
}

#define SPECULAR_MOMENTS_(m, p, P)          \
    do {                                    \
        (m)[0] = (p)->P##BumpSlopeX;        \
        (m)[1] = (p)->P##BumpSlopeY;        \
        (m)[2] = (p)->P##BumpSlopeXX;       \
        (m)[3] = (p)->P##BumpSlopeYY;       \
        (m)[4] = (p)->P##BumpSlopeXY;       \
    } while (0)

/* See lobe.h. A NaN moment is not 0, so it counts as a bump (b2r_combine
 * takes it as 0). */
int specular_bump_moments(const mtl_params *p, specular_family family, float m[5])
{
    if (family == SPECULAR_ROUGH)
        SPECULAR_MOMENTS_(m, p, roughSpecular);
    else if (family == SPECULAR_CLEARCOAT)
        SPECULAR_MOMENTS_(m, p, clearcoat);
    else
        SPECULAR_MOMENTS_(m, p, specular);
    return m[0] != 0 || m[1] != 0 || m[2] != 0 || m[3] != 0 || m[4] != 0;
}

/* fresnel_artistic(c, s->face, s->edge, s->shape) inline, for the colours
 * and shape specular_setup has already clamped (fresnel_artistic's clamps of
 * them are then the identity): the same arithmetic, so the same bits. */
static inline rgb specular_artistic(const specular_state *s, float c)
{
    float x = 1 - clamp01_nan0(c), x2 = x * x, p = s->shape;
    float w = p == 5.0f ? x2 * x2 * x : powf(x, p);
    rgb f = s->face, e = s->edge;
    return rgb_make(clamp01_nan0(f.r + (e.r - f.r) * w), clamp01_nan0(f.g + (e.g - f.g) * w),
                    clamp01_nan0(f.b + (e.b - f.b) * w));
}

/* The lobe's Fresnel at the cosine c, already refracted into the coat above
 * it when under_coat > 0 (specular_fresnel, specular_eval_ggx). */
static rgb specular_fresnel_at(const specular_state *s, float c)
{
    if (s->fresnel_mode == MTL_FRESNEL_ARTISTIC)
        return specular_artistic(s, c);
    rgb F;
    if (s->is_conductor)
        F = fresnel_conductor_prepared(c, &s->ior);
    else if (s->eta.r == s->eta.g && s->eta.g == s->eta.b) /* one IOR (a coat): once */
        F = rgb_gray(fresnel_dielectric(c, s->eta.r));
    else
        F = rgb_make(fresnel_dielectric(c, s->eta.r), fresnel_dielectric(c, s->eta.g),
                     fresnel_dielectric(c, s->eta.b));
    return rgb_mul(F, s->face);
}

/* The lobe's Fresnel at the cosine c between wo and the facet normal
 * (refracted into the coat above it when under_coat > 0, lobe.h). */
static rgb specular_fresnel(const specular_state *s, float c)
{
    if (s->under_coat > 0) {
        float in = safe_sqrtf(1 - (1 - c * c) * s->under_coat_inv_eta2);
        c += s->under_coat * (in - c);
    }
    return specular_fresnel_at(s, c);
}

/* specular_fresnel of the cosine |h| / 2 to the facet, from l2 = |h|^2, in
 * two chains side by side (GGX's eval is bound by their latency): c = sqrt(l2)
 * / 2, and the cosine refracted into the coat, sqrt(1 - (1 - c^2) / eta^2)
 * = sqrt((1 - 1/eta^2) + l2 / (4 eta^2)) (c^2 = l2 / 4 exactly), which does
 * not wait for c's square root; then the blend (1 - u) c + u c', one step
 * after both. The same value as specular_fresnel(s, c) to float rounding:
 * test_specular_glass measures the lobe beneath a coat against double. The
 * artistic Fresnel of the paints and plastics is inline. */
static inline rgb specular_fresnel_half(const specular_state *s, float l2)
{
    float c = 0.5f * sqrtf(l2);
    if (s->under_coat > 0) {
        float inv = s->under_coat_inv_eta2, u = s->under_coat;
        float in = safe_sqrtf((1 - inv) + (0.25f * inv) * l2);
        c = (1 - u) * c + u * in;
    }
    return s->fresnel_mode == MTL_FRESNEL_ARTISTIC ? specular_artistic(s, c)
                                                   : specular_fresnel_at(s, c);
}

/* All five numbers of e finite: x - x is +0 for a finite x and NaN for an
 * infinite or NaN one, so the sum is 0 exactly when all are finite (the same
 * answer as five isfinite tests, in half the instructions and one branch). */
static inline int eval_is_finite(const lobe_eval *e)
{
    float z = ((e->f.r - e->f.r) + (e->f.g - e->f.g)) + ((e->f.b - e->f.b) + (e->pdf - e->pdf)) +
              (e->pdf_rev - e->pdf_rev);
    return z == 0;
}

/* ---------------------------------------------------- Fresnel table -- */

/* specular_fresnel (the same operations), or the table; inline, with the
 * artistic form inline too: the sampler calls it for every GGX sample. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline rgb facet_fresnel(const specular_state *s, const fresnel_table *ft, float c)
{
    if (ft) return fresnel_table_eval(ft, c);
    if (s->under_coat > 0) {
        float in = safe_sqrtf(1 - (1 - c * c) * s->under_coat_inv_eta2);
        c += s->under_coat * (in - c);
    }
    return s->fresnel_mode == MTL_FRESNEL_ARTISTIC ? specular_artistic(s, c)
                                                   : specular_fresnel_at(s, c);
}

/* specular_fresnel_half, or the table at |h| / 2. */
static inline rgb facet_fresnel_half(const specular_state *s, const fresnel_table *ft, float l2)
{
    return ft ? fresnel_table_eval(ft, 0.5f * sqrtf(l2)) : specular_fresnel_half(s, l2);
}

/* The cubic through (x[j], y[j]), j < 4, in powers of its variable: the
 * Vandermonde system solved in double by Gaussian elimination (the x are
 * distinct and within [-1/2, 1/2], so no pivoting is needed). */
static void cubic_through(const double x[4], const double y[4], float a[4])
{
    double m[4][5];
    for (int r = 0; r < 4; r++) {
        for (int p = 0; p < 4; p++) m[r][p] = p == 0 ? 1.0 : m[r][p - 1] * x[r];
        m[r][4] = y[r];
    }
    for (int p = 0; p < 4; p++)
        for (int r = p + 1; r < 4; r++) {
            double q = m[r][p] / m[p][p];
            for (int c = p; c < 5; c++) m[r][c] -= q * m[p][c];
        }
    double sol[4];
    for (int r = 3; r >= 0; r--) {
        double v = m[r][4];
        for (int c = r + 1; c < 4; c++) v -= m[r][c] * sol[c];
        sol[r] = v / m[r][r];
    }
    for (int p = 0; p < 4; p++) a[p] = (float)sol[p];
}

/* Check points per step of specular_fresnel_table, and the difference they
 * may show: half the tolerance, since between check points a sharp feature
 * (a conductor of little absorption below IOR 1, near its quasi-critical
 * angle) can peak higher (tests/runtime/test_fresnel_table.c measures the
 * difference everywhere). */
#define FRESNEL_TABLE_CHECKS 16
#define FRESNEL_TABLE_CHECK_TOL (0.5f * FRESNEL_TABLE_TOL)

int specular_fresnel_table(const specular_state *s, fresnel_table *t)
{
    if (s->fresnel_mode != MTL_FRESNEL_PHYSICAL)
        return 0;
    const float n[3] = {s->eta.r, s->eta.g, s->eta.b}, k[3] = {s->k.r, s->k.g, s->k.b};
    for (int l = 0; l < 3; l++)
        if (k[l] == 0 && n[l] < 1) return 0; /* the kink of total internal reflection */
    const double steps = FRESNEL_TABLE_STEPS;
    for (int i = 0; i < FRESNEL_TABLE_CELLS; i++) {
        /* the cell's part of [0, 1] in f: [-1/2, 1/2], the end cells half of it */
        double f0 = i == 0 ? 0.0 : -0.5, f1 = i == FRESNEL_TABLE_CELLS - 1 ? 0.0 : 0.5;
        double x[4], y[3][4];
        for (int j = 0; j < 4; j++) {
            x[j] = f0 + (f1 - f0) * j / 3.0;
            rgb e = specular_fresnel(s, (float)((i + x[j]) / steps));
            y[0][j] = e.r, y[1][j] = e.g, y[2][j] = e.b;
        }
        for (int l = 0; l < 3; l++) {
            float a[4];
            cubic_through(x, y[l], a);
            for (int p = 0; p < 4; p++) t->coef[i][p][l] = a[p];
        }
        for (int p = 0; p < 4; p++) t->coef[i][p][3] = 0;
    }
    for (int i = 0; i < FRESNEL_TABLE_STEPS; i++)
        for (int j = 0; j < FRESNEL_TABLE_CHECKS; j++) {
            float c = (float)((i + (j + 0.5) / FRESNEL_TABLE_CHECKS) / steps);
            rgb e = specular_fresnel(s, c), a = fresnel_table_eval(t, c);
            if (!(fabsf(a.r - e.r) <= FRESNEL_TABLE_CHECK_TOL &&
                  fabsf(a.g - e.g) <= FRESNEL_TABLE_CHECK_TOL &&
                  fabsf(a.b - e.b) <= FRESNEL_TABLE_CHECK_TOL))
                return 0;
        }
    return 1;
}

/* GGX in closed form, without Lambda's divisions: with h = wo + wi (not
 * normalised), l2 = |h|^2 and s_u = (hx/ax)^2 + (hy/ay)^2 + hz^2,
 * D(h/|h|) = l2^2 / (pi ax ay s_u^2); with S_w = sqrt(w.z^2 + (ax wx)^2 + (ay wy)^2),
 * 1 + Lambda(w) = (w.z + S_w) / (2 w.z) (Heitz 2014 eq. 72 rewritten), so
 *   4 mu_o mu_i (1 + Lo + Li) = 2 (mu_i S_o + mu_o S_i),  4 mu_o (1 + Lo) = 2 (mu_o + S_o)
 * (the form of Filament's V_SmithGGXCorrelated, anisotropic). The cosine of wo
 * to the half vector is |h| / 2 for unit wo, wi. Three independent divisions
 * and three square roots in all. */
/* Inlined in both its callers (GCC, Clang), the eval and the sampler: as a
 * call, its vec3 arguments go through memory. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void specular_eval_ggx(const specular_state *s, const fresnel_table *ft, vec3 wo,
                                     vec3 wi, float c, lobe_eval *out)
{
    const microfacet *m = &s->mf;
    vec3 h = v3_add(wo, wi);
    /* The facet must face both directions (the chi+ terms of D and G2). It
     * always does in exact arithmetic; when the directions nearly oppose
     * each other along the horizon, h = wo + wi is mostly rounding, and a
     * half vector that either direction sees from behind has no value. */
    if (!(v3_dot(wo, h) > 0) || !(v3_dot(wi, h) > 0))
        return;
    float l2 = v3_dot(h, h);
    float hx = h.x * m->inv_alpha_x, hy = h.y * m->inv_alpha_y;
    float su = hx * hx + hy * hy + h.z * h.z;
    float ox = m->alpha_x * wo.x, oy = m->alpha_y * wo.y;
    float ix = m->alpha_x * wi.x, iy = m->alpha_y * wi.y;
    float so = sqrtf(wo.z * wo.z + ox * ox + oy * oy);
    float si = sqrtf(wi.z * wi.z + ix * ix + iy * iy);
    float dn = s->pi_alpha2 * su * su, num = l2 * l2;
    rgb F = c >= 0 ? facet_fresnel(s, ft, c) : facet_fresnel_half(s, ft, l2);
    out->f = rgb_scale(F, num / (dn * 2 * (wi.z * so + wo.z * si)));
    out->pdf = num / (dn * 2 * (wo.z + so));
    out->pdf_rev = num / (dn * 2 * (wi.z + si));
}

/* Any NDF, through microfacet.c: D, Lambda(wo) and Lambda(wi) once each,
 * G2 = 1 / (1 + Lo + Li). The reflection pdf of w is D_w(m) / (4 w.m) =
 * G1(w) D(m) / (4 w.z), G1 = 1 / (1 + L) (Heitz 2018's VNDF pdf with the
 * reflection Jacobian of Walter et al. 2007 eq. 14); the w.m factors cancel
 * analytically, and leaving them out keeps pdf(wo, wi) and pdf(wi, wo) one
 * expression, whatever the rounding of |wo| and |wi|. */
/* Not inlined (GCC, Clang): its spills would otherwise sit in the frame of
 * the GGX path, which is the one the benchmarks and the paints use. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void specular_eval_general(const specular_state *s, const fresnel_table *ft, vec3 wo,
                                  vec3 wi, lobe_eval *out)
{
    vec3 m = v3_normalize(v3_add(wo, wi));
    float cos_om = v3_dot(wo, m);
    if (!(m.z > 0) || !(cos_om > 0))
        return;
    float d = microfacet_D(&s->mf, m);
    float lo = microfacet_lambda(&s->mf, wo), li = microfacet_lambda(&s->mf, wi);
    out->f = rgb_scale(facet_fresnel(s, ft, cos_om), d / ((1 + lo + li) * 4 * wo.z * wi.z));
    out->pdf = d / ((1 + lo) * 4 * wo.z);
    out->pdf_rev = d / ((1 + li) * 4 * wi.z);
}

_Static_assert(sizeof(((specular_state *)0)->E_row) == ENERGY_N_MU * sizeof(float),
               "specular_state.E_row has ENERGY_N_MU nodes");

/* E(mu) of the Kulla-Conty lobe: its row (E_row) interpolated linearly in
 * sqrt(mu), the very function whose density sample_ms draws. */
static inline float ms_energy(const specular_state *s, float mu)
{
    int i;
    float t = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i);
    return s->E_row[i] + t * (s->E_row[i + 1] - s->E_row[i]);
}

/* F(t) = a t^4 / 2 + 2 b t^5 / 5: the integral of 2 t^3 (a + b t), the
 * density in t = sqrt(mu) of (1 - E) mu dmu where 1 - E = a + b t. */
static float ms_cell_integral(float a, float b, float t)
{
    float t4 = (t * t) * (t * t);
    return t4 * (0.5f * a + 0.4f * b * t);
}

/* A direction with density (1 - E(mu)) mu / (pi (1 - Eavg)) over the upper
 * hemisphere, exactly, for the slice's E (linear in t = sqrt(mu) between
 * the ENERGY_N_MU nodes, as its average Eavg assumes): the cell by its
 * exact mass, then t inside it by Newton's method on the quintic CDF,
 * safeguarded by bisection; the azimuth from u1. */
static vec3 sample_ms(const float E_row[ENERGY_N_MU], float u0, float u1)
{
    const int n = ENERGY_N_MU;
    const float h = 1.0f / (float)(n - 1);
    float node[ENERGY_N_MU], mass[ENERGY_N_MU - 1], total = 0;
    for (int i = 0; i < n; i++) node[i] = 1 - E_row[i]; /* 1 - E at t_i */
    for (int j = 0; j < n - 1; j++) {
        float t0 = (float)j * h, t1 = t0 + h, b = (node[j + 1] - node[j]) / h;
        float a = node[j] - b * t0;
        mass[j] = fmaxf(ms_cell_integral(a, b, t1) - ms_cell_integral(a, b, t0), 0);
        total += mass[j];
    }
    float target = u0 * total;
    int j = 0;
    while (j < n - 2 && target >= mass[j]) target -= mass[j++];
    float t0 = (float)j * h, t1 = t0 + h, b = (node[j + 1] - node[j]) / h, a = node[j] - b * t0;
    float lo = t0, hi = t1, t = 0.5f * (t0 + t1), base = ms_cell_integral(a, b, t0);
    target = clampf(target, 0, mass[j]);
    for (int it = 0; it < 8; it++) {
        float f = ms_cell_integral(a, b, t) - base - target;
        if (f > 0) hi = t; else lo = t;
        float d = 2 * t * t * t * (a + b * t);
        float next = d > 0 ? t - f / d : 0.5f * (lo + hi);
        t = (next > lo && next < hi) ? next : 0.5f * (lo + hi);
    }
    float mu = clampf(t * t, 0, 1), sin_t = safe_sqrtf(1 - mu * mu), sp, cp;
    sincos_turn(u1, &sp, &cp);
    return v3(sin_t * cp, sin_t * sp, mu);
}

/* Probability of drawing the multiple-scattering part rather than a visible
 * normal, from the albedo E at the cosine of the direction sampled from: its share ms (1 - E) / (ss E + ms (1 - E)) of the
 * lobe's energy, with the luminances of Favg and of the ms colour. */
static float ms_share(const specular_state *s, float E)
{
    float ms = s->ms_lum * (1 - E), total = s->ss_lum * E + ms;
    return total > 0 ? ms / total : 0;
}

/* The Kulla-Conty lobe ms_color (1 - E_o)(1 - E_i) / (pi (1 - Eavg)) added
 * to the single-scattering record, and the pdfs turned into those of the
 * sampler's mixture: visible normals, or with probability ms_share the
 * lobe's own shape (1 - E(mu_i)) mu_i / (pi (1 - Eavg)) (sample_ms). */
static inline void add_multiple_scattering(const specular_state *s, vec3 wo, vec3 wi,
                                           lobe_eval *out)
{
    float eo = ms_energy(s, wo.z), ei = ms_energy(s, wi.z);
    float k = (1 - eo) * (1 - ei) * s->ms_norm;
    out->f = rgb_add(out->f, rgb_scale(s->ms_color, k));
    float qo = ms_share(s, eo), qi = ms_share(s, ei);
    out->pdf = (1 - qo) * out->pdf + qo * (1 - ei) * wi.z * s->ms_norm;
    out->pdf_rev = (1 - qi) * out->pdf_rev + qi * (1 - eo) * wo.z * s->ms_norm;
}

/* The single-scattering record of a non-delta lobe for wo.z, wi.z > 0, with
 * the facet Fresnel at c as specular_record takes it (below). Not tested for
 * finiteness: its callers test the sum with the Kulla-Conty part.
 * specular_record writes the same two calls into its own record: through
 * this function's local it ran 0.5 % more instructions per exact vertex. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void single_record(const specular_state *s, const fresnel_table *ft, vec3 wo,
                                 vec3 wi, float c, lobe_eval *out)
{
    lobe_eval e = {{0, 0, 0}, 0, 0};
    if (s->mf.ndf == MTL_NDF_GGX)
        specular_eval_ggx(s, ft, wo, wi, c, &e);
    else
        specular_eval_general(s, ft, wo, wi, &e);
    *out = e;
}

/*
 * BSDF value, pdf and reverse pdf for (wo, wi): zero unless both are strictly
 * above the surface and the lobe is not a delta lobe. The mode is unused
 * (reflection is symmetric).
 */
/* specular_eval_ft's record, with the facet Fresnel at the cosine c when c
 * >= 0 (GGX; the sampler knows c = |h| / 2 up to rounding before wi, from
 * the sampled facet normal, so the Fresnel leaves its chain of dependent
 * operations: the half vector's length, its square root, then the Fresnel),
 * else at |h| / 2. D stays at the half vector of wo + wi: D of a sharp lobe
 * taken at the sampled normal itself would differ from eval's by more than
 * rounding (D magnifies the ulp by which wi's normalisation moves the half
 * vector). With c the record agrees with eval's to the Fresnel's rounding
 * (tests/statistical: sample against eval). */
static inline void specular_record(const specular_state *s, const fresnel_table *ft, vec3 wo,
                                   vec3 wi, float c, lobe_eval *out)
{
    /* worked out in a local record and stored once: the finiteness test then
     * reads registers, not the stores it follows */
    lobe_eval zero = {{0, 0, 0}, 0, 0}, e = zero;
    if (!s->is_delta && wo.z > 0 && wi.z > 0) {
        if (s->mf.ndf == MTL_NDF_GGX)
            specular_eval_ggx(s, ft, wo, wi, c, &e);
        else
            specular_eval_general(s, ft, wo, wi, &e);
        if (s->ms_norm > 0)
            add_multiple_scattering(s, wo, wi, &e);
        if (!eval_is_finite(&e))
            e = zero;
    }
    *out = e;
}

void specular_eval_ft(const specular_state *s, const fresnel_table *ft, vec3 wo, vec3 wi,
                      mtl_transport mode, lobe_eval *out)
{
    (void)mode;
    specular_record(s, ft, wo, wi, -1.0f, out);
}

void specular_eval(const specular_state *s, vec3 wo, vec3 wi, mtl_transport mode,
                   lobe_eval *out)
{
    specular_eval_ft(s, NULL, wo, wi, mode, out);
}

/* The mirror of a delta lobe: wi = reflect(wo, n), f = F(mu_o) / mu_i. */
static int specular_sample_delta(const specular_state *s, const fresnel_table *ft, vec3 wo,
                                 lobe_sample *out)
{
    rgb F = facet_fresnel(s, ft, wo.z);
    if (!rgb_any_positive(F))
        return 0;
    out->wi = v3(-wo.x, -wo.y, wo.z);
    out->f = rgb_scale(F, 1 / wo.z);
    out->pdf = out->pdf_rev = 1;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR;
    out->eta = 1;
    if (!(isfinite(out->f.r) && isfinite(out->f.g) && isfinite(out->f.b))) {
        lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0};
        *out = zero;
        return 0;
    }
    return 1;
}

/* The cosine of wo from which the sampled mirror direction is taken as
 * microfacet_sample_reflect gives it, unit to a few ulp (| |wi|^2 - 1 | <=
 * 1.1e-6; the BSDF normalises the rare one past its unit tolerance 1e-6;
 * test_microfacet measures both). Below it, v3_unit_near makes it unit to
 * rounding. There the half vector wo + wi can be mostly rounding (wo and
 * wi both near the horizon, nearly opposite), and the record's facing tests
 * wo.h > 0 and wi.h > 0, both about |h|^2 / 2, would differ from those of
 * the unit direction eval sees by | |wi|^2 - 1 |: the sampler would keep
 * directions of a sharp lobe that eval gives no density (tests/statistical,
 * stat-chi2 at mu 1e-4, GGX r 0.05). From this cosine on, |h|^2 / 2 >=
 * (wo.z)^2 / 2 >= 1.2e-4, a hundred times that difference. */
#define SAMPLE_NEAR_UNIT_MU (1.0f / 64)

/* The mirror direction of a visible normal drawn from u0, u1 in [0, 1] for
 * wo.z > 0 (GGX in closed form, else or out of its range the general
 * sampler), with wo's cosine to the facet in *c; made unit to rounding below
 * SAMPLE_NEAR_UNIT_MU. */
static inline vec3 visible_direction(const specular_state *s, vec3 wo, float u0, float u1,
                                     float *c)
{
    vec3 wi;
    if (s->mf.ndf != MTL_NDF_GGX || !ggx_sample_reflect(&s->mf, wo, u0, u1, &wi, c))
        wi = microfacet_sample_reflect(&s->mf, wo, u0, u1, c);
    return wo.z >= SAMPLE_NEAR_UNIT_MU ? wi : v3_unit_near(wi);
}

/* The visible-normal half of specular_sample_ft, for a non-delta lobe and a
 * wo above the surface (wo.z > 0, finite): a visible normal from u0, u1 in
 * [0, 1], then the mirror direction, with specular_eval_ft's record. */
int specular_sample_visible(const specular_state *s, const fresnel_table *ft, vec3 wo, float u0,
                            float u1, lobe_sample *out)
{
    float c; /* the sampled facet's cosine */
    vec3 wi = visible_direction(s, wo, u0, u1, &c);
    lobe_eval e = {{0, 0, 0}, 0, 0};
    if (s->mf.ndf == MTL_NDF_GGX && !(s->ms_norm > 0)) {
        /* specular_record's GGX branch, in this frame (wo.z > 0, not delta) */
        if (wi.z > 0) specular_eval_ggx(s, ft, wo, wi, c, &e);
        if (!eval_is_finite(&e)) e.pdf = 0;
    } else {
        specular_record(s, ft, wo, wi, c, &e);
    }
    return glossy_reflection_sample(wi, &e, out);
}

/* ---- the Kulla-Conty lobe on the direction table's grid (lobe.h) ---- */

/* G(t) = t^8 (a / 2 + 4 b t / 9): the integral of 4 t^7 (a + b t), the
 * density in t = mu^(1/4) of (1 - E) mu dmu where 1 - E = a + b t. */
static inline float ms_tab_integral(float a, float b, float t)
{
    float t2 = t * t, t4 = t2 * t2;
    return (t4 * t4) * (0.5f * a + (4.0f / 9.0f) * b * t);
}

int specular_ms_row_build(const specular_state *s, specular_ms_row *row,
                          float q[SPECULAR_MS_NODES])
{
    const int n = SPECULAR_MS_NODES;
    memset(row, 0, sizeof *row);
    for (int j = 0; j < n; j++) q[j] = 0;
    if (s->is_delta || !(s->ms_norm > 0)) return 0;
    for (int j = 0; j < n; j++) {
        double t = (double)j / (n - 1);
        float E = ms_energy(s, (float)((t * t) * (t * t)));
        row->g[j] = clampf_nan(1 - E, 0, 1, 0);
    }
    double cum[SPECULAR_MS_NODES], h = 1.0 / (n - 1);
    cum[0] = 0;
    for (int j = 0; j < n - 1; j++) { /* the cell's mass, exactly, in double */
        double t0 = j * h, t1 = (j + 1) * h, b = (row->g[j + 1] - row->g[j]) / h;
        double a = row->g[j] - b * t0;
        double m = a * (pow(t1, 8) - pow(t0, 8)) / 2 + 4 * b * (pow(t1, 9) - pow(t0, 9)) / 9;
        cum[j + 1] = cum[j] + (m > 0 ? m : 0);
    }
    double total = cum[n - 1];
    if (!(total > 0) || !isfinite(total)) {
        memset(row, 0, sizeof *row);
        return 0;
    }
    for (int j = 0; j < n; j++) row->cum[j] = (float)(cum[j] / total);
    for (int j = 0; j < n; j++) q[j] = ms_share(s, 1 - row->g[j]);
    row->cum[n - 1] = 1;
    row->total = (float)total;
    row->norm = (float)(1 / (2 * 3.14159265358979323846 * total));
    return 1;
}

/* A direction with density (1 - Et(mu)) mu norm over the upper hemisphere
 * (Et: the row's function, linear in t = mu^(1/4)): the cell by the row's
 * cumulative masses, then t inside it by Newton's method on the degree-9
 * CDF, safeguarded by bisection; the azimuth from u1. */
static vec3 sample_ms_tab(const specular_ms_row *row, float u0, float u1)
{
    const int n = SPECULAR_MS_NODES;
    const float h = 1.0f / (float)(n - 1);
    int lo = 0, hi = n - 1; /* the last node with cum <= u0, below n - 1 */
    while (hi - lo > 1) {
        int mid = (lo + hi) >> 1;
        if (row->cum[mid] <= u0) lo = mid; else hi = mid;
    }
    int j = lo;
    float t0 = (float)j * h, t1 = (float)(j + 1) * h;
    float b = (row->g[j + 1] - row->g[j]) * (float)(n - 1), a = row->g[j] - b * t0;
    float base = ms_tab_integral(a, b, t0);
    float mass = ms_tab_integral(a, b, t1) - base;
    float target = clampf((u0 - row->cum[j]) * row->total, 0, mass > 0 ? mass : 0);
    float tl = t0, th = t1, t = 0.5f * (t0 + t1);
    for (int it = 0; it < 8; it++) {
        float f = ms_tab_integral(a, b, t) - base - target;
        if (f > 0) th = t; else tl = t;
        float t3 = t * t * t, d = 4 * (t3 * t3 * t) * (a + b * t);
        float next = d > 0 ? t - f / d : 0.5f * (tl + th);
        t = (next > tl && next < th) ? next : 0.5f * (tl + th);
    }
    float t2 = t * t, mu = clampf(t2 * t2, 0, 1), sin_t = safe_sqrtf(1 - mu * mu), sp, cp;
    sincos_turn(u1, &sp, &cp);
    return v3(sin_t * cp, sin_t * sp, mu);
}

/* specular_add_ms_tab, inlined in specular_eval_tab. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void add_ms_tab(const specular_state *s, vec3 wo, vec3 wi, const float ko[2],
                              const float ki[2], float norm, lobe_eval *e)
{
    float k = ko[0] * ki[0] * norm;
    lobe_eval r = *e;
    r.f = rgb_add(r.f, rgb_scale(s->ms_color, k));
    r.pdf = (1 - ko[1]) * r.pdf + ko[1] * ki[0] * wi.z * norm;
    r.pdf_rev = (1 - ki[1]) * r.pdf_rev + ki[1] * ko[0] * wo.z * norm;
    if (!eval_is_finite(&r)) {
        lobe_eval zero = {{0, 0, 0}, 0, 0};
        r = zero;
    }
    *e = r;
}

void specular_add_ms_tab(const specular_state *s, vec3 wo, vec3 wi, const float ko[2],
                         const float ki[2], float norm, lobe_eval *e)
{
    add_ms_tab(s, wo, wi, ko, ki, norm, e);
}

void specular_eval_tab(const specular_state *s, const fresnel_table *ft, vec3 wo, vec3 wi,
                       const float ko[2], const float ki[2], float norm, lobe_eval *out)
{
    lobe_eval e = {{0, 0, 0}, 0, 0};
    if (!s->is_delta && wo.z > 0 && wi.z > 0) {
        single_record(s, ft, wo, wi, -1.0f, &e);
        add_ms_tab(s, wo, wi, ko, ki, norm, &e);
    }
    *out = e;
}

int specular_sample_tab(const specular_state *s, const fresnel_table *ft, vec3 wo,
                        const float u[3], float q_o, const specular_ms_row *row, lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0};
    *out = zero;
    if (!(wo.z > 0) || !isfinite(wo.x + wo.y + wo.z) || s->is_delta) return 0;
    float c = -1.0f; /* the sampled facet's cosine (visible normals) */
    vec3 wi = u[2] < q_o ? sample_ms_tab(row, u[0], u[1]) : visible_direction(s, wo, u[0], u[1], &c);
    if (!(wi.z > 0)) return 0;
    lobe_eval e;
    single_record(s, ft, wo, wi, c, &e);
    out->wi = wi;
    out->f = e.f;
    out->pdf = e.pdf;
    out->pdf_rev = e.pdf_rev;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY;
    out->eta = 1;
    return 1;
}

/*
 * Sample wi from wo (above the surface) with u[0], u[1]: a visible normal,
 * then the mirror direction; rejected (0) when it lands below the surface.
 * f, pdf and pdf_rev are specular_eval's for the returned wi.
 */
int specular_sample_ft(const specular_state *s, const fresnel_table *ft, vec3 wo,
                       const float u[3], mtl_transport mode, lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0};
    if (!(wo.z > 0) || !isfinite(wo.x + wo.y + wo.z)) {
        *out = zero;
        return 0;
    }
    if (s->is_delta) {
        *out = zero; /* the mirror's record is filled from zero */
        return specular_sample_delta(s, ft, wo, out);
    }
    if (!(s->ms_norm > 0 && u[2] < ms_share(s, ms_energy(s, wo.z))))
        return specular_sample_visible(s, ft, wo, clampf_nan(u[0], 0, 1, 0),
                                       clampf_nan(u[1], 0, 1, 0), out);
    vec3 wi = sample_ms(s->E_row, u[0], u[1]);
    lobe_eval e;
    specular_eval_ft(s, ft, wo, wi, mode, &e);
    return glossy_reflection_sample(wi, &e, out);
}

int specular_sample(const specular_state *s, vec3 wo, const float u[3], mtl_transport mode,
                    lobe_sample *out)
{
    return specular_sample_ft(s, NULL, wo, u, mode, out);
}

/* The pdf specular_eval returns for (wo, wi). */
float specular_pdf(const specular_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    lobe_eval e;
    specular_eval(s, wo, wi, mode, &e);
    return e.pdf;
}

/* Lobe-selection weight: luminance of the Fresnel at the macro cosine mu_o
 * (course notes sec. 3.1); with compensation on, the luminance of the
 * fitted albedo specular_energy (issue 5). 0 for wo at or below the surface. */
float specular_weight(const specular_state *s, vec3 wo)
{
    if (!(wo.z > 0))
        return 0;
    if (s->uses_fits)
        return sanitize_nonneg(rgb_luminance(specular_energy(s, wo.z)));
    float c = wo.z < 1 ? wo.z : 1; /* fminf(wo.z, 1) without the libm call */
    return sanitize_nonneg(rgb_luminance(specular_fresnel(s, c)));
}

rgb specular_average_fresnel(const specular_state *s) { return specular_favg(s); }

/* energy_slice_eval(s, mu) for the cell (i, t) of mu, which the E and R
 * slices of one lobe share: the same sum, so the same bits. */
static inline float row_at(const float *row, int i, float t)
{
    return row[i] + t * (row[i + 1] - row[i]);
}

static float slice_at(const energy_slice *s, int i, float t)
{
    const float *a = s->lo, *b = s->hi;
    float v = 0; /* the loop of energy_slice_eval unrolled, in its order */
    v += s->w[0] * row_at(a, i, t);
    v += s->w[1] * row_at(a + ENERGY_N_MU, i, t);
    v += s->w[2] * row_at(b, i, t);
    v += s->w[3] * row_at(b + ENERGY_N_MU, i, t);
    return clampf_nan(v, 0, 1, 0);
}

/* The lobe's directional albedo at mu as the fits estimate it (lobe.h). The
 * cell of mu (a square root) is found once for both slices. */
rgb specular_energy(const specular_state *s, float mu)
{
    float c = clampf_nan(mu, 0, 1, 0);
    if (s->energy_model == SPECULAR_ENERGY_DELTA || !s->uses_fits)
        return rgb_unit_clamp(specular_fresnel(s, c));
    int i;
    float t = energy_cell(energy_mu_coord(c), ENERGY_N_MU, &i);
    float e = slice_at(&s->E, i, t);
    rgb ss;
    if (s->energy_model == SPECULAR_ENERGY_TABLE) {
        ss = rgb_scale(s->face, slice_at(&s->R, i, t));
    } else if (s->energy_model == SPECULAR_ENERGY_ARTISTIC) {
        float g = artistic_edge_energy(s, e, slice_at(&s->R, i, t));
        ss = rgb_make(s->face.r * e + (s->edge.r - s->face.r) * g,
                      s->face.g * e + (s->edge.g - s->face.g) * g,
                      s->face.b * e + (s->edge.b - s->face.b) * g);
    } else {
        ss = rgb_scale(specular_fresnel(s, c), e);
    }
    rgb ms = rgb_scale(s->ms_color, s->ms_norm > 0 ? 1 - e : 0);
    return rgb_unit_clamp(rgb_add(ss, ms));
}

int specular_energy_row(const specular_state *s, rgb row[ENERGY_N_MU])
{
    int linear = s->energy_model == SPECULAR_ENERGY_TABLE ||
                 (s->energy_model == SPECULAR_ENERGY_ARTISTIC && s->shape == 5);
    if (!s->uses_fits || !linear)
        return 0;
    for (int i = 0; i < ENERGY_N_MU; i++) {
        float e = slice_node(&s->E, i), r = slice_node(&s->R, i);
        rgb ss;
        if (s->energy_model == SPECULAR_ENERGY_TABLE) {
            ss = rgb_scale(s->face, r);
        } else {
            float g = artistic_edge_energy(s, e, r);
            ss = rgb_make(s->face.r * e + (s->edge.r - s->face.r) * g,
                          s->face.g * e + (s->edge.g - s->face.g) * g,
                          s->face.b * e + (s->edge.b - s->face.b) * g);
        }
        rgb ms = rgb_scale(s->ms_color, s->ms_norm > 0 ? 1 - e : 0);
        row[i] = rgb_unit_clamp(rgb_add(ss, ms));
    }
    return 1;
}

/* Cosine inside the coat of a direction with cosine mu outside (Snell). */
static float coat_cosine(float mu, float eta)
{
    float sin2 = (1 - mu * mu) / (eta * eta);
    float c = safe_sqrtf(1 - sin2); /* never NaN */
    return c > COAT_MIN_COS ? c : COAT_MIN_COS; /* fmaxf without the libm call */
}

/*
 * Beer-Lambert transmittance of the clearcoat for light that enters along wi
 * and leaves along wo: exp(-sigma d (1/mu_i' + 1/mu_o')), with mu' the
 * cosines refracted into the coat with its real IOR (REFERENCES.md sec. 4).
 * Symmetric in wo and wi (reciprocal); per channel in [0, 1]; 1 when the
 * state has no absorption (every family but the clearcoat).
 */
rgb specular_coat_transmittance(const specular_state *s, vec3 wo, vec3 wi)
{
    if (!rgb_any_positive(s->absorption))
        return rgb_gray(1);
    float mo = clampf_nan(fabsf(wo.z), 0, 1, 0), mi = clampf_nan(fabsf(wi.z), 0, 1, 0);
    float len = 1 / coat_cosine(mo, s->coat_eta) + 1 / coat_cosine(mi, s->coat_eta);
    return rgb_make(expf(-s->absorption.r * len), expf(-s->absorption.g * len),
                    expf(-s->absorption.b * len));
}
