/*
 * runtime/src/lobes/iridescence.c - the iridescence lobe: an isotropic GGX
 * microfacet reflection lobe whose Fresnel term is a thin-film colour
 * (REFERENCES.md sec. 8), scaled by a face-to-edge gain.
 *
 *   f = F(wo.h) D(h) G2(wo, wi) / (4 mu_o mu_i),  h = normalize(wo + wi)
 *   F(c) = colour(c) * mix(iridescenceFaceGain, iridescenceEdgeGain, (1 - c)^shape)
 * The Fresnel is evaluated per microfacet (c = wo.h), never per macro normal
 * (sec. 8 failure modes); the lobe weight uses the macro cosine mu_o (sec. 3.3).
 * Sampling draws visible normals (microfacet_sample_visible); roughness below
 * MTL_DELTA_ALPHA makes a flagged delta lobe. D, G2 and F(wo.h) = F(wi.h) are
 * symmetric, so the lobe is reciprocal.
 *
 * colour(c) by iridescenceMode:
 * - physical: Belcour & Barla 2017, "A Practical Extension to Microfacet Theory
 *   for the Modeling of Varying Iridescence": the Airy reflectance of a film
 *   (iridescenceFilmIor, iridescenceThickness nm) on a dielectric substrate
 *   (iridescenceSubstrateIor) under air, integrated against the CIE XYZ matching
 *   functions with their Gaussian-fitted Fourier transforms, then XYZ to linear
 *   Rec. 709 and clamped to [0, 1]. Films thinner than 1 nm are the substrate's
 *   dielectric Fresnel, exactly.
 * - artistic (our choice of ramp): t = (1 - c)^iridescenceCurve * iridescenceScale
 *   and colour = mix(primary, secondary, (1 - cos(pi t)) / 2): primary at normal
 *   incidence, secondary at grazing when scale = 1, and scale counts half-periods
 *   of primary -> secondary -> primary from face to edge. (The brief's
 *   cos(2 pi t) would return to the primary colour at grazing for scale 1,
 *   against the schema's "secondary: colour at grazing incidence".)
 * The gain applies in both modes, so zero face and edge gains turn the lobe off.
 */
#include "lobe.h"

/* IOR range accepted for the film and the substrate. The outer medium is air
 * (eta1 = 1) and Belcour & Barla clamp the film to eta2 >= eta1; a substrate
 * below 1 has no meaning under air. */
#define IRID_MIN_IOR 1.0f
#define IRID_MAX_IOR 5.0f
/* Thicknesses accepted, in nm; beyond ~2 um the fringes average out (sec. 8). */
#define IRID_MAX_THICKNESS_NM 1.0e5f
/* Below this thickness the film is absent and F is the substrate's Fresnel (sec. 8:
 * the Gaussian spectral integral at OPD = 0 is not exactly a no-op). */
#define IRID_MIN_THICKNESS_NM 1.0f
/* Belcour & Barla's reference code fades the film IOR from the outer IOR to its
 * value over the first 30 nm, so that the Airy sum tends to the substrate Fresnel
 * continuously as d -> 0 (their smoothstep(0, 0.03 um, d)). */
#define IRID_FILM_FADE_NM 30.0
/* The Airy series stops when the next pair of terms is below this reflectance,
 * well under the 8-bit colour step, or after IRID_SERIES_MAX terms. */
#define IRID_SERIES_TOL 1e-4
#define IRID_SERIES_MAX 12
/* Smallest mu_o, mu_i: D G2 / (4 mu_o mu_i) grows like 1 / mu at grazing, and the
 * delta weight F / mu_o as well; below this the lobe is 0 so values stay finite. */
#define IRID_MIN_COS 1e-7f

/* ------------------------------------------------------ physical film -- */

/* Reflectance R[p, s] and reflection phase phi[p, s] of a dielectric interface
 * n1 -> n2 at incidence cosine ct1 (Fresnel amplitudes; Belcour & Barla 2017,
 * supplemental fresnelDielectric): r_p = (n2 ct1 - n1 ct2) / (n2 ct1 + n1 ct2),
 * r_s = (n1 ct1 - n2 ct2) / (n1 ct1 + n2 ct2), phase pi where r < 0. Under total
 * internal reflection R = 1 and the phase is irrelevant (see airy_pol), so 0.
 * *ct2 receives the transmitted cosine (0 under TIR). */
static void fresnel_polarized(double ct1, double n1, double n2, double R[2], double phi[2],
                              double *ct2)
{
    double nr = n1 / n2, st2_sq = nr * nr * (1 - ct1 * ct1);
    if (st2_sq >= 1) {
        R[0] = R[1] = 1;
        phi[0] = phi[1] = 0;
        *ct2 = 0;
        return;
    }
    double c2 = sqrt(1 - st2_sq);
    double rp = (n2 * ct1 - n1 * c2) / (n2 * ct1 + n1 * c2);
    double rs = (n1 * ct1 - n2 * c2) / (n1 * ct1 + n2 * c2);
    R[0] = rp * rp;
    R[1] = rs * rs;
    phi[0] = rp < 0 ? 3.14159265358979323846 : 0;
    phi[1] = rs < 0 ? 3.14159265358979323846 : 0;
    *ct2 = c2;
}

/* Fourier transform of the CIE XYZ matching functions at optical path difference
 * opd (metres), by Belcour & Barla's Gaussian fits (val, pos, var per channel,
 * one extra Gaussian on X; REFERENCES.md sec. 8 step 6):
 *   S(opd, shift) = sum_g a_g cos(pos_g 2 pi opd + shift) exp(-var_g (2 pi opd)^2).
 * It is returned as the coefficients of cos(shift) and -sin(shift), so that one
 * evaluation serves both polarisations (cos(x + s) = cos x cos s - sin x sin s).
 * Each channel is divided by its own value at opd = 0 instead of by the common
 * 1.0685e-7, so that a constant reflectance maps to equal XYZ exactly (the
 * fits' zero-OPD values are 1.00046, 1.00022, 1.00112). */
typedef struct sensitivity {
    double c[3], s[3];
} sensitivity;

static sensitivity xyz_sensitivity(double opd)
{
    static const double pos[4] = {1.6810e6, 1.7953e6, 2.2084e6, 2.2399e6};
    static const double var[4] = {4.3278e9, 9.3046e9, 6.6121e9, 4.5282e9};
    /* val sqrt(2 pi var) per Gaussian over the channel's zero-OPD total; X has
     * two Gaussians (0.84620218 + 0.15379782 = 1). */
    static const double amp[4] = {0.84620218, 1, 1, 0.15379782};
    double ph = 2 * 3.14159265358979323846 * opd, c[4], s[4];
    for (int g = 0; g < 4; g++) {
        double env = amp[g] * exp(-var[g] * ph * ph);
        c[g] = env * cos(pos[g] * ph);
        s[g] = env * sin(pos[g] * ph);
    }
    sensitivity out = {{c[0] + c[3], c[1], c[2]}, {s[0] + s[3], s[1], s[2]}};
    return out;
}

/* One polarisation's interface data for the Airy sum (Belcour & Barla 2017,
 * eqs. 7-10): DC term R12 + T121^2 R23 / (1 - R12 R23), first coefficient
 * C_0 = Rs - T121, ratio r123 = sqrt(R12 R23) and phase phi21 + phi23 with
 * phi21 = pi - phi12. When R23 = 1 (TIR at the substrate) Rs = T121 and every
 * C_m is 0: total reflection, whatever the phase. */
typedef struct airy_terms {
    double dc, c, r123, phase;
} airy_terms;

static airy_terms airy_setup(double R12, double phi12, double R23, double phi23)
{
    double T121 = 1 - R12, R123 = R12 * R23;
    double Rs = (1 - R123 > 1e-12) ? T121 * T121 * R23 / (1 - R123) : 0;
    airy_terms t = {R12 + Rs, Rs - T121, sqrt(R123), (3.14159265358979323846 - phi12) + phi23};
    return t;
}

/* The spectrally integrated Airy reflectance in XYZ, averaged over p and s
 * (REFERENCES.md sec. 8 step 5):
 *   R = DC + sum_m 2 C_m S(m OPD, m phase),  C_m = C_0 r123^m.
 * Belcour & Barla stop at m = 3; the series is summed here until both
 * polarisations' 2 |C_m| |S| < IRID_SERIES_TOL (at most IRID_SERIES_MAX terms), since
 * r123 reaches ~0.25 at grazing incidence on high-IOR films and m = 3 then
 * leaves errors of ~3e-3. */
static void airy_sum(const airy_terms t[2], double opd, double xyz[3])
{
    double c[2] = {t[0].c, t[1].c};
    for (int k = 0; k < 3; k++)
        xyz[k] = 0.5 * (t[0].dc + t[1].dc);
    for (int m = 1; m <= IRID_SERIES_MAX; m++) {
        c[0] *= t[0].r123;
        c[1] *= t[1].r123;
        /* |S| <= exp(-var_min (2 pi m OPD)^2), var_min = 4.3278e9 (Y's and Z's are
         * larger): thick films stop as soon as the envelope has died out. */
        double ph = 2 * 3.14159265358979323846 * m * opd;
        if (2 * fmax(fabs(c[0]), fabs(c[1])) * exp(-4.3278e9 * ph * ph) < IRID_SERIES_TOL)
            break;
        sensitivity S = xyz_sensitivity(m * opd);
        for (int pol = 0; pol < 2; pol++) {
            double cs = cos(m * t[pol].phase), sn = sin(m * t[pol].phase);
            for (int k = 0; k < 3; k++) /* 1/2 (average) x 2 (pair of Diracs) */
                xyz[k] += c[pol] * (S.c[k] * cs - S.s[k] * sn);
        }
    }
}

/* CIE XYZ (illuminant E) to linear Rec. 709, clamped to [0, 1]. The matrix is
 * the Rec. 709 / D65 one times a Bradford adaptation from E to D65, so that the
 * equal-energy white of a non-interfering film stays RGB (1, 1, 1). */
static rgb xyz_to_rec709(const double xyz[3])
{
    double r = 3.1466577 * xyz[0] - 1.6664638 * xyz[1] - 0.4801939 * xyz[2];
    double g = -0.9955216 * xyz[0] + 1.9557567 * xyz[1] + 0.0397649 * xyz[2];
    double b = 0.0635948 * xyz[0] - 0.2145632 * xyz[1] + 1.1509684 * xyz[2];
    return rgb_make(clampf((float)r, 0, 1), clampf((float)g, 0, 1), clampf((float)b, 0, 1));
}

/* Thin-film reflectance at microfacet cosine c (REFERENCES.md sec. 8 steps 1-7):
 * air (eta1 = 1) / film (eta2 = max(film, 1), faded in over the first 30 nm) /
 * dielectric substrate (eta3, kappa3 = 0), OPD = 2 eta2 d cos(theta2). */
static rgb airy_reflectance(const iridescence_state *s, float c)
{
    double d = s->thickness_nm;
    if (d < IRID_MIN_THICKNESS_NM)
        return rgb_gray(fresnel_dielectric(c, s->substrate_eta));
    double x = fmin(1.0, d / IRID_FILM_FADE_NM), fade = x * x * (3 - 2 * x);
    double eta2 = 1 + (s->film_eta - 1) * fade, eta3 = s->substrate_eta;
    double R12[2], phi12[2], R23[2], phi23[2], ct2, ct3, xyz[3];
    fresnel_polarized(c, 1, eta2, R12, phi12, &ct2);
    if (ct2 <= 0)
        return rgb_gray(1);
    fresnel_polarized(ct2, eta2, eta3, R23, phi23, &ct3);
    airy_terms t[2] = {airy_setup(R12[0], phi12[0], R23[0], phi23[0]),
                       airy_setup(R12[1], phi12[1], R23[1], phi23[1])};
    airy_sum(t, 2 * eta2 * (d * 1e-9) * ct2, xyz);
    return xyz_to_rec709(xyz);
}

/* ----------------------------------------------------- artistic ramp -- */

/* mix(primary, secondary, (1 - cos(pi t)) / 2), t = (1 - c)^curve scale. */
static rgb artistic_ramp(const iridescence_state *s, float c)
{
    float t = powf(1 - c, s->curve) * s->scale;
    float w = 0.5f - 0.5f * cosf(MTL_PI * t);
    rgb d = rgb_make(s->secondary.r - s->primary.r, s->secondary.g - s->primary.g,
                     s->secondary.b - s->primary.b);
    return rgb_add(s->primary, rgb_scale(d, w));
}

/* F(c) = colour(c) * mix(face, edge, (1 - c)^shape), clamped to [0, 1]. */
static rgb iridescence_fresnel(const iridescence_state *s, float c)
{
    c = clampf(c, 0, 1);
    float gain = s->face_gain + (s->edge_gain - s->face_gain) * powf(1 - c, s->shape);
    rgb col = s->mode == MTL_IRIDESCENCE_PHYSICAL ? airy_reflectance(s, c)
                                                 : artistic_ramp(s, c);
    col = rgb_scale(col, gain);
    return rgb_make(clampf(col.r, 0, 1), clampf(col.g, 0, 1), clampf(col.b, 0, 1));
}

/* ------------------------------------------------------------ lobe -- */

/* f, pdf (visible-normal density / (4 wo.h)) and reverse pdf for a rough lobe;
 * zeros for a delta lobe, for directions at or below IRID_MIN_COS, and for
 * wo = -wi (no half vector). */
static void iridescence_core(const iridescence_state *s, vec3 wo, vec3 wi, lobe_eval *out)
{
    out->f = rgb_gray(0);
    out->pdf = out->pdf_rev = 0;
    if (s->is_delta || !(wo.z > IRID_MIN_COS && wi.z > IRID_MIN_COS))
        return;
    vec3 h = v3_normalize(v3_add(wo, wi));
    /* wo.h = wi.h for the exact half vector; their mean keeps the Fresnel
     * symmetric in wo and wi after rounding too (reciprocity). */
    float c = 0.5f * (v3_dot(wo, h) + v3_dot(wi, h));
    if (!(h.z > 0 && c > 0))
        return;
    /* D and each Lambda once: G2 = 1 / (1 + Lo + Li), G1 = 1 / (1 + L). The
     * pdf D_w(h) / (4 w.h) = G1(w) D(h) / (4 w.z) (Heitz 2018, eq. 17) is
     * written without w.h, so the reverse pdf equals the forward pdf of the
     * swapped pair even where the half vector of near-opposite directions is
     * ill conditioned. */
    float d = microfacet_D(&s->mf, h);
    float lo = microfacet_lambda(&s->mf, wo), li = microfacet_lambda(&s->mf, wi);
    float k = d / ((1 + lo + li) * 4 * wo.z * wi.z);
    float pdf = d / ((1 + lo) * 4 * wo.z);
    float pdf_rev = d / ((1 + li) * 4 * wi.z);
    if (!(k >= 0 && k <= 3.0e38f && pdf >= 0 && pdf <= 3.0e38f && pdf_rev >= 0 &&
          pdf_rev <= 3.0e38f))
        return;
    out->f = rgb_scale(iridescence_fresnel(s, c), k);
    out->pdf = pdf;
    out->pdf_rev = pdf_rev;
}

/* Clamp the iridescence parameters: gains and colours to [0, 1], shape, curve
 * and scale to their documented ranges, thickness to [0, 1e5] nm, IORs to
 * [1, 5]; isotropic GGX of iridescenceRoughness (alpha = r^2). Returns
 * REFLECTION | GLOSSY (SPECULAR when smooth), or 0 when both gains are 0. */
int iridescence_setup(iridescence_state *s, const mtl_params *p)
{
    float r = clampf_nan(p->iridescenceRoughness, 0, 1, 0);
    s->mf = microfacet_make(MTL_NDF_GGX, r, 0, &s->is_delta);
    s->mode = p->iridescenceMode == MTL_IRIDESCENCE_PHYSICAL ? MTL_IRIDESCENCE_PHYSICAL
                                                             : MTL_IRIDESCENCE_ARTISTIC;
    s->face_gain = clampf_nan(p->iridescenceFaceGain, 0, 1, 0);
    s->edge_gain = clampf_nan(p->iridescenceEdgeGain, 0, 1, 0);
    s->shape = clampf_nan(p->iridescenceFresnelShape, 0, 20, 5);
    const mtl_rgb *a = &p->iridescencePrimaryColor, *b = &p->iridescenceSecondaryColor;
    s->primary = rgb_make(clampf_nan(a->r, 0, 1, 0), clampf_nan(a->g, 0, 1, 0),
                          clampf_nan(a->b, 0, 1, 0));
    s->secondary = rgb_make(clampf_nan(b->r, 0, 1, 0), clampf_nan(b->g, 0, 1, 0),
                            clampf_nan(b->b, 0, 1, 0));
    s->curve = clampf_nan(p->iridescenceCurve, 0, 10, 1);
    s->scale = clampf_nan(p->iridescenceScale, 0, 10, 1);
    s->thickness_nm = clampf_nan(p->iridescenceThickness, 0, IRID_MAX_THICKNESS_NM, 0);
    s->film_eta = clampf_nan(p->iridescenceFilmIor, IRID_MIN_IOR, IRID_MAX_IOR, 1.33f);
    s->substrate_eta = clampf_nan(p->iridescenceSubstrateIor, IRID_MIN_IOR, IRID_MAX_IOR, 1.5f);
    if (s->face_gain <= 0 && s->edge_gain <= 0)
        return 0;
    return MTL_BSDF_REFLECTION | (s->is_delta ? MTL_BSDF_SPECULAR : MTL_BSDF_GLOSSY);
}

/* F D G2 / (4 mu_o mu_i), the visible-normal pdf of wi and its reverse; zeros
 * for a delta lobe and unless both directions are above the surface. */
void iridescence_eval(const iridescence_state *s, vec3 wo, vec3 wi, mtl_transport mode,
                      lobe_eval *out)
{
    iridescence_core(s, wo, wi, out);
}

/* The mirror direction of a delta lobe: pdf 1 (the only event) and f = F(mu_o) /
 * mu_i, so that f |cos wi| / pdf = F. */
static int sample_delta(const iridescence_state *s, vec3 wo, lobe_sample *out)
{
    out->wi = v3(-wo.x, -wo.y, wo.z);
    out->f = rgb_scale(iridescence_fresnel(s, wo.z), 1 / wo.z);
    out->pdf = out->pdf_rev = 1;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR;
    return 1;
}

/* A visible normal h for wo (u[0], u[1]; Heitz 2018) and wi = reflect(wo, h);
 * fails when wi falls below the surface or wo is at or below IRID_MIN_COS. */
int iridescence_sample(const iridescence_state *s, vec3 wo, const float u[3],
                       mtl_transport mode, lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 1};
    *out = zero;
    if (!(wo.z > IRID_MIN_COS))
        return 0;
    if (s->is_delta)
        return sample_delta(s, wo, out);
    vec3 h = microfacet_sample_visible(&s->mf, wo, clampf_nan(u[0], 0, 1, 0),
                                       clampf_nan(u[1], 0, 1, 0));
    vec3 wi = v3_normalize(reflect_dir(wo, h));
    lobe_eval e;
    iridescence_core(s, wo, wi, &e);
    return glossy_reflection_sample(wi, &e, out);
}

/* The pdf iridescence_eval returns. */
float iridescence_pdf(const iridescence_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    lobe_eval e;
    iridescence_core(s, wo, wi, &e);
    return e.pdf;
}

/* Luminance of F at the macro cosine mu_o (sec. 3.3 and 13); 0 for wo at or
 * below the surface. */
float iridescence_weight(const iridescence_state *s, vec3 wo)
{
    if (!(wo.z > 0))
        return 0;
    return sanitize_nonneg(rgb_luminance(iridescence_fresnel(s, wo.z)));
}
