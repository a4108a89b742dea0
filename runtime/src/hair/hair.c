/*
 * runtime/src/hair/hair.c - the hair fibre model of mtl/hair.h
 * (REFERENCES.md sec. 16; docs/hair.md).
 *
 *   S(wo, wi) = sum_{p = R, TT, TRT} A_p Mp(theta_i, theta_o + shift_p; v_p) Np(dphi)
 *             + A_G Mp(theta_i, theta_o + shift_TRT; v_TRT) N_G(dphi)
 *             + A_3 D_residual(theta_i, dphi)
 *
 * - Mp: d'Eon et al. 2011 in log space (lobes/fibre.c), variances from
 *   Chiang et al. 2016 eq. 7: v_R = v0, v_TT = v0 / 4, v_TRT = 4 v0.
 * - Np: Chiang 2016's logistic of scale s(beta_n) (eq. 8), trimmed to
 *   [-pi, pi] and renormalised, about Phi_p = 2 p gamma_t - 2 gamma_o + p pi.
 * - A_p (Chiang 2016 eq. 3-6, Marschner 2003): f = F(cos theta_o cos gamma_o)
 *   the exact dielectric Fresnel, T = exp(-sigma_a 2 cos gamma_t / cos theta_t),
 *   A_R = f, A_TT = (1 - f)^2 T, A_TRT = A_TT T f, A_3 = A_TRT T f / (1 - T f).
 *   For T = 1 they sum to 1 exactly.
 * - Glints: a fraction glint_gain of A_TRT, faded out as the Bravais index
 *   eta' nears 2 where the TRT caustic vanishes (Marschner 2003 sec. 4.3,
 *   fade width 0.3), is moved to N_G, two trimmed logistics at +-phi_c, the
 *   caustic azimuth of a smooth fibre. TRT keeps the rest, so energy is kept.
 * - Residual: A_3 times residual_gain times energy_compensation, with the
 *   Zinke (Lambertian cylinder) or Kajiya density (docs/hair.md derives both).
 *
 * Every density (Mp Np, Mp N_G, D_residual) integrates to 1 over the sphere,
 * so sampling picks a lobe with probability proportional to its mean
 * attenuation and draws the density exactly, and pdf = sum_p P_p density_p.
 */
#include <math.h>
#include <string.h>

#include "../lobes/fibre.h"
#include "hair_internal.h"

#define HAIR_PI 3.14159265358979323846
/* Floors of beta_m and beta_n: at 0.01 the TT lobe's longitudinal width is
 * 0.004 rad and the logistic scale 0.002 rad, still far above float direction
 * resolution; below, the lobes would be narrower than a float can place. */
#define HAIR_MIN_BETA 0.01
/* Floor of cos(theta_o) in eta' = sqrt(eta^2 - sin^2) / cos (REFERENCES.md
 * sec. 16: wo along the fibre); and of cos(theta_t) in the path length. */
#define HAIR_MIN_COS 1e-7
/* Marschner 2003 sec. 4.3: the glint fades out over eta' in [2 - 0.3, 2]. */
#define HAIR_GLINT_FADE 0.3
/* FWHM of a logistic of scale s is 2 s ln(3 + 2 sqrt 2) = 3.5255 s. */
#define HAIR_LOGISTIC_FWHM 3.525494348078172
/* Smallest pdf of a returned sample: beneath it the direction is one the
 * sampler cannot really produce (u at the very edge of [0, 1)). */
#define HAIR_SAMPLE_PDF_MIN 1e-30

_Static_assert(sizeof(hair_model) <= MTL_HAIR_STORAGE, "MTL_HAIR_STORAGE too small");

static const hair_model *model_of(const mtl_hair_state *s)
{
    return (const hair_model *)(const void *)s->opaque.bytes;
}

static double clampd(double x, double lo, double hi, double fallback)
{
    return x >= lo ? (x <= hi ? x : hi) : (x < lo ? lo : fallback);
}

/* x wrapped into [-pi, pi]. */
static double wrap_pi(double x)
{
    if (!isfinite(x))
        return 0;
    return x - 2 * HAIR_PI * floor((x + HAIR_PI) / (2 * HAIR_PI));
}

/* Unpolarised dielectric Fresnel reflectance at incidence cosine cos_i from
 * outside into index eta >= 1 (REFERENCES.md sec. 3.1), in double. */
static double fresnel_fibre(double cos_i, double eta)
{
    if (!(cos_i > 0))
        return 1;
    cos_i = fmin(cos_i, 1.0);
    double sin_t2 = (1 - cos_i * cos_i) / (eta * eta);
    double cos_t = sqrt(fmax(0.0, 1 - sin_t2));
    double rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    double rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return fmin(1.0, 0.5 * (rs * rs + rp * rp));
}

/* Chiang 2016's logistic of scale s, trimmed to [-pi, pi] and renormalised by
 * CDF(pi) - CDF(-pi) = tanh(pi / (2 s)). */
static double logistic_trimmed(double x, double s)
{
    double e = exp(-fabs(x) / s);
    return e / (s * (1 + e) * (1 + e) * tanh(HAIR_PI / (2 * s)));
}

/* A draw of logistic_trimmed(., s) from u in [0, 1]: its inverse CDF. */
static double logistic_trimmed_sample(double u, double s)
{
    double lo = 1 / (1 + exp(HAIR_PI / s)); /* CDF(-pi) */
    double c = u * tanh(HAIR_PI / (2 * s)) + lo;
    double x = -s * log(1 / c - 1);
    return fmin(HAIR_PI, fmax(-HAIR_PI, x));
}

/* Longitudinal angle of w (unit) and its azimuth: sin = w.x, cos = |w.yz|. */
static void fibre_angles(const double w[3], double *sin_t, double *cos_t, double *phi)
{
    *sin_t = fmin(1.0, fmax(-1.0, w[0]));
    *cos_t = sqrt(w[1] * w[1] + w[2] * w[2]);
    *phi = (w[1] != 0 || w[2] != 0) ? atan2(w[2], w[1]) : 0;
}

/* w as a unit double vector; 0 when it is zero or not finite. */
static int unit_of(mtl_vec3 v, double w[3])
{
    double x = v.x, y = v.y, z = v.z, l = sqrt(x * x + y * y + z * z);
    if (!(l > 1e-30 && l < 1e300))
        return 0;
    w[0] = x / l, w[1] = y / l, w[2] = z / l;
    return 1;
}

/* ------------------------------------------------------------- set-up -- */

/* Defaults of mtl_hair_params (the header lists them). */
void mtl_hair_params_default(mtl_hair_params *p)
{
    memset(p, 0, sizeof *p);
    p->color_source = MTL_HAIR_COLOR_FIBRE;
    p->color = (mtl_rgb){0.5f, 0.5f, 0.5f};
    p->eta = 1.55f;
    p->cuticle_tilt_deg = 2;
    p->roughness_longitudinal = 0.3f;
    p->roughness_azimuthal = 0.3f;
    p->glint_gain = 0.5f;
    p->glint_width_deg = 15;
    p->residual_gain = 1;
    p->residual_model = MTL_HAIR_RESIDUAL_ZINKE;
    p->energy_compensation = 1;
    p->gain_r = p->gain_tt = p->gain_trt = 1;
}

/* The IOR and azimuthal roughness mtl_hair_setup takes from p. */
static double setup_eta(const mtl_hair_params *p)
{
    return p->eta > 0 ? clampd(p->eta, 1, 3, 1.55) : 1.55;
}

static double setup_beta_n(const mtl_hair_params *p)
{
    return clampd(p->roughness_azimuthal, HAIR_MIN_BETA, 1, 0.3);
}

/* The absorption p's colour source asks for, at the IOR eta and azimuthal
 * roughness beta_n (as mtl_hair_setup clamps them). */
static mtl_rgb source_sigma_a(const mtl_hair_params *p, double eta, double beta_n)
{
    switch (p->color_source) {
    case MTL_HAIR_COLOR_ABSORPTION: return p->sigma_a;
    case MTL_HAIR_COLOR_MELANIN: return mtl_hair_sigma_a_from_melanin(p->eumelanin, p->pheomelanin);
    case MTL_HAIR_COLOR_VOLUME: return mtl_hair_sigma_a_from_color(p->color, (float)beta_n);
    default: return mtl_hair_sigma_a_from_fibre_color(p->color, (float)eta);
    }
}

/* See mtl/hair.h. */
void mtl_hair_resolve_absorption(mtl_hair_params *p)
{
    p->sigma_a = source_sigma_a(p, setup_eta(p), setup_beta_n(p));
    p->color_source = MTL_HAIR_COLOR_ABSORPTION;
}

/* The absorption p asks for, clamped to [0, 1e4] per channel. */
static void resolve_sigma_a(const mtl_hair_params *p, double eta, double beta_n,
                            double out[3])
{
    mtl_rgb sa = source_sigma_a(p, eta, beta_n);
    out[0] = clampd(sa.r, 0, 1e4, 0);
    out[1] = clampd(sa.g, 0, 1e4, 0);
    out[2] = clampd(sa.b, 0, 1e4, 0);
}

/* Roughness, tilt and glint constants (Chiang 2016 eq. 7 and 8). */
static void setup_shape(hair_model *m, const mtl_hair_params *p, double beta_m, double beta_n)
{
    double v0 = 0.726 * beta_m + 0.812 * beta_m * beta_m + 3.7 * pow(beta_m, 20);
    v0 *= v0;
    m->v[HAIR_R] = v0;
    m->v[HAIR_TT] = 0.25 * v0;
    m->v[HAIR_TRT] = 4 * v0;
    m->s = sqrt(HAIR_PI / 8) * (0.265 * beta_n + 1.194 * beta_n * beta_n + 5.372 * pow(beta_n, 22));
    double alpha = clampd(p->cuticle_tilt_deg, -10, 10, 2) * (HAIR_PI / 180);
    const double shift[3] = {-2 * alpha, alpha, 4 * alpha};
    for (int k = 0; k < 3; k++) {
        m->sin_shift[k] = sin(shift[k]);
        m->cos_shift[k] = cos(shift[k]);
    }
    double width = p->glint_width_deg > 0 ? clampd(p->glint_width_deg, 1, 60, 15) : 15;
    m->s_glint = width * (HAIR_PI / 180) / HAIR_LOGISTIC_FWHM;
    m->glint_gain = clampd(p->glint_gain, 0, 1, 0.5);
}

/* Clamp p into s's model at offset h (mtl/hair.h). */
int mtl_hair_setup(mtl_hair_state *s, const mtl_hair_params *p, float h)
{
    mtl_hair_params def;
    if (!p) {
        mtl_hair_params_default(&def);
        p = &def;
    }
    memset(s, 0, sizeof *s);
    hair_model *m = (hair_model *)(void *)s->opaque.bytes;
    m->eta = setup_eta(p);
    m->h = clampd(h, -1, 1, 0);
    m->gamma_o = asin(m->h);
    m->cos_gamma_o = sqrt(fmax(0.0, (1 - m->h) * (1 + m->h)));
    double beta_m = clampd(p->roughness_longitudinal, HAIR_MIN_BETA, 1, 0.3);
    double beta_n = setup_beta_n(p);
    setup_shape(m, p, beta_m, beta_n);
    resolve_sigma_a(p, m->eta, beta_n, m->sigma_a);
    m->gain[HAIR_R] = clampd(p->gain_r, 0, 1, 1);
    m->gain[HAIR_TT] = clampd(p->gain_tt, 0, 1, 1);
    m->gain[HAIR_TRT] = clampd(p->gain_trt, 0, 1, 1);
    m->residual = clampd(p->residual_gain, 0, 1, 1) * clampd(p->energy_compensation, 0, 1, 1);
    m->residual_model = p->residual_model == MTL_HAIR_RESIDUAL_KAJIYA ? MTL_HAIR_RESIDUAL_KAJIYA
                                                                       : MTL_HAIR_RESIDUAL_ZINKE;
    return m->gain[0] > 0 || m->gain[1] > 0 || m->gain[2] > 0 || m->residual > 0;
}

/* ------------------------------------------------------ per-wo terms -- */

/* Azimuth of the TRT caustic of a smooth fibre of Bravais index eta_p < 2
 * (Marschner 2003 eq. 10): dPhi/dh = 0 at sin^2 gamma_c = (4 - eta_p^2) / 3,
 * phi_c = 4 gamma_t - 2 gamma_c + 2 pi, wrapped; |phi_c| is returned. */
static double caustic_azimuth(double eta_p)
{
    double sin_gc = sqrt(fmax(0.0, (4 - eta_p * eta_p) / 3));
    double gc = asin(fmin(1.0, sin_gc));
    double gt = asin(fmin(1.0, sin_gc / eta_p));
    return fabs(wrap_pi(4 * gt - 2 * gc + 2 * HAIR_PI));
}

/* Fraction of A_TRT given to the glints at Bravais index eta_p: glint_gain
 * times a smoothstep from 1 at eta_p <= 2 - fade to 0 at eta_p >= 2. */
static double glint_fraction(const hair_model *m, double eta_p)
{
    double t = fmin(1.0, fmax(0.0, (2 - eta_p) / HAIR_GLINT_FADE));
    return m->glint_gain * t * t * (3 - 2 * t);
}

/* Attenuations A_p (Chiang 2016 eq. 3-6) with gains, and probabilities. */
void hair_terms_make(const hair_model *m, double sin_o, double cos_o, double phi_o,
                     hair_terms *t)
{
    memset(t, 0, sizeof *t);
    t->sin_o = sin_o, t->cos_o = cos_o, t->phi_o = phi_o;
    double eta = m->eta, c_o = fmax(cos_o, HAIR_MIN_COS);
    double f = fresnel_fibre(cos_o * m->cos_gamma_o, eta);
    double sin_t = sin_o / eta, cos_t = fmax(sqrt(fmax(0.0, 1 - sin_t * sin_t)), HAIR_MIN_COS);
    double eta_p = sqrt(fmax(0.0, eta * eta - sin_o * sin_o)) / c_o;
    double sin_gt = fmin(1.0, fmax(-1.0, m->h / eta_p));
    double gamma_t = asin(sin_gt), path = 2 * sqrt(fmax(0.0, 1 - sin_gt * sin_gt)) / cos_t;
    double g = glint_fraction(m, eta_p);
    double total = 0, weight[HAIR_LOBES];
    for (int c = 0; c < 3; c++) {
        double T = exp(-m->sigma_a[c] * path), tf = T * f;
        double a1 = (1 - f) * (1 - f) * T, a2 = a1 * tf;
        double a3 = (1 - tf) > 0 ? a2 * tf / (1 - tf) : 0;
        t->A[HAIR_R][c] = m->gain[HAIR_R] * f;
        t->A[HAIR_TT][c] = m->gain[HAIR_TT] * a1;
        t->A[HAIR_TRT][c] = m->gain[HAIR_TRT] * (1 - g) * a2;
        t->A[HAIR_GLINT][c] = m->gain[HAIR_TRT] * g * a2;
        t->A[HAIR_RESIDUAL][c] = m->residual * a3;
    }
    for (int p = 0; p < HAIR_LOBES; p++) {
        weight[p] = (t->A[p][0] + t->A[p][1] + t->A[p][2]) / 3;
        total += weight[p];
    }
    for (int p = 0; p < HAIR_LOBES && total > 0; p++)
        t->prob[p] = weight[p] / total;
    for (int p = 0; p < 3; p++)
        t->Phi[p] = 2 * p * gamma_t - 2 * m->gamma_o + p * HAIR_PI;
    t->phi_glint = g > 0 ? caustic_azimuth(eta_p) : 0;
}

/* ---------------------------------------------------------- densities -- */

/* Density over the sphere of the residual lobe (docs/hair.md):
 * Zinke: cos_i ((pi - |dphi|) cos dphi + sin |dphi|) / (4 pi), the h-averaged
 *        Lambertian cylinder; Kajiya: cos_i / pi^2. */
double hair_residual_density(int model, double cos_i, double dphi)
{
    if (model == MTL_HAIR_RESIDUAL_KAJIYA)
        return cos_i / (HAIR_PI * HAIR_PI);
    double a = fabs(wrap_pi(dphi));
    return cos_i * fmax(0.0, (HAIR_PI - a) * cos(a) + sin(a)) / (4 * HAIR_PI);
}

/* sin and |cos| of theta_o + shift_p. */
static void shifted_view(const hair_model *m, const hair_terms *t, int p, double *sin_op,
                         double *cos_op)
{
    *sin_op = t->sin_o * m->cos_shift[p] + t->cos_o * m->sin_shift[p];
    *cos_op = fabs(t->cos_o * m->cos_shift[p] - t->sin_o * m->sin_shift[p]);
}

/* The normalised density of lobe p at wi (sin_i, cos_i, dphi). */
static double lobe_density(const hair_model *m, const hair_terms *t, int p, double sin_i,
                           double cos_i, double dphi)
{
    if (p == HAIR_RESIDUAL)
        return hair_residual_density(m->residual_model, cos_i, dphi);
    int q = p == HAIR_GLINT ? HAIR_TRT : p;
    double sin_op, cos_op;
    shifted_view(m, t, q, &sin_op, &cos_op);
    double mp = fibre_mp(sin_i, cos_i, sin_op, cos_op, m->v[q]);
    if (p != HAIR_GLINT)
        return mp * logistic_trimmed(wrap_pi(dphi - t->Phi[p]), m->s);
    double ng = 0.5 * (logistic_trimmed(wrap_pi(dphi - t->phi_glint), m->s_glint) +
                       logistic_trimmed(wrap_pi(dphi + t->phi_glint), m->s_glint));
    return mp * ng;
}

/* Value (per channel) and pdf at unit direction wi. */
static void eval_terms(const hair_model *m, const hair_terms *t, const double wi[3],
                       double value[3], double *pdf)
{
    double sin_i, cos_i, phi_i;
    fibre_angles(wi, &sin_i, &cos_i, &phi_i);
    double dphi = phi_i - t->phi_o;
    value[0] = value[1] = value[2] = 0;
    *pdf = 0;
    for (int p = 0; p < HAIR_LOBES; p++) {
        if (!(t->prob[p] > 0))
            continue;
        double d = lobe_density(m, t, p, sin_i, cos_i, dphi);
        if (!(d > 0 && d < 1e300))
            continue;
        *pdf += t->prob[p] * d;
        for (int c = 0; c < 3; c++)
            value[c] += t->A[p][c] * d;
    }
}

/* terms for unit direction wo. */
static void terms_of(const hair_model *m, const double wo[3], hair_terms *t)
{
    double sin_o, cos_o, phi_o;
    fibre_angles(wo, &sin_o, &cos_o, &phi_o);
    hair_terms_make(m, sin_o, cos_o, phi_o, t);
}

static float to_float_nonneg(double x)
{
    return (x >= 0 && x < 3.0e38) ? (float)x : 0.0f;
}

/* Value and pdf at the float direction wi for terms t: the one path by which
 * both mtl_hair_eval and mtl_hair_sample evaluate, so that a sample's value
 * and pdf are bit for bit what eval gives for its direction. Kept out of line:
 * an inlined copy in mtl_hair_sample gave results a few float ulps away from
 * mtl_hair_eval's with GCC 12 -O2 (gone with -fno-tree-slp-vectorize). */
__attribute__((noinline)) static void eval_direction(const hair_model *m, const hair_terms *t,
                                                     mtl_vec3 wi, double value[3], double *pdf)
{
    double i[3];
    value[0] = value[1] = value[2] = 0;
    *pdf = 0;
    if (unit_of(wi, i))
        eval_terms(m, t, i, value, pdf);
}

/* S(wo, wi) and the pdf (mtl/hair.h). */
void mtl_hair_eval(const mtl_hair_state *s, mtl_vec3 wo, mtl_vec3 wi, mtl_rgb *value, float *pdf)
{
    double o[3], val[3] = {0, 0, 0}, pd = 0;
    if (unit_of(wo, o)) {
        hair_terms t;
        terms_of(model_of(s), o, &t);
        eval_direction(model_of(s), &t, wi, val, &pd);
    }
    if (value)
        *value = (mtl_rgb){to_float_nonneg(val[0]), to_float_nonneg(val[1]),
                           to_float_nonneg(val[2])};
    if (pdf)
        *pdf = to_float_nonneg(pd);
}

/* The pdf of mtl_hair_eval. */
float mtl_hair_pdf(const mtl_hair_state *s, mtl_vec3 wo, mtl_vec3 wi)
{
    float pdf;
    mtl_hair_eval(s, wo, wi, NULL, &pdf);
    return pdf;
}

/* ----------------------------------------------------------- sampling -- */

/* Unit direction with longitudinal sine sin_i and azimuth phi. */
static void direction_of(double sin_i, double phi, double w[3])
{
    double cos_i = sqrt(fmax(0.0, (1 - sin_i) * (1 + sin_i)));
    w[0] = sin_i, w[1] = cos_i * cos(phi), w[2] = cos_i * sin(phi);
}

/* Zinke: a point of the cylinder seen from wo (normal azimuth
 * gamma = phi_o + asin(2 u0 - 1), uniform in h), then a cosine-weighted
 * direction about its normal n = (0, cos gamma, sin gamma). */
static void sample_zinke(double phi_o, double u0, double u1, double u2, double w[3])
{
    double gamma = phi_o + asin(fmin(1.0, fmax(-1.0, 2 * u0 - 1)));
    double r = sqrt(u1), psi = 2 * HAIR_PI * u2, zn = sqrt(fmax(0.0, 1 - u1));
    double t1 = r * cos(psi), t2 = r * sin(psi), cg = cos(gamma), sg = sin(gamma);
    w[0] = t1;
    w[1] = -t2 * sg + zn * cg;
    w[2] = t2 * cg + zn * sg;
}

/* Kajiya: sin(theta_i) has density (2 / pi) sqrt(1 - x^2), the x marginal of
 * a uniform disc point; phi uniform. */
static void sample_kajiya(double u0, double u1, double u2, double w[3])
{
    double sin_i = sqrt(u0) * cos(2 * HAIR_PI * u1);
    direction_of(sin_i, 2 * HAIR_PI * u2 - HAIR_PI, w);
}

/* A direction from lobe p of t with u[1..3]. */
static void sample_lobe(const hair_model *m, const hair_terms *t, int p, const double u[4],
                        double w[3])
{
    if (p == HAIR_RESIDUAL) {
        if (m->residual_model == MTL_HAIR_RESIDUAL_KAJIYA)
            sample_kajiya(u[1], u[2], u[3], w);
        else
            sample_zinke(t->phi_o, u[1], u[2], u[3], w);
        return;
    }
    int q = p == HAIR_GLINT ? HAIR_TRT : p;
    double sin_op, cos_op;
    shifted_view(m, t, q, &sin_op, &cos_op);
    double sin_i = fibre_sample_mp(m->v[q], sin_op, cos_op, u[1], u[2]);
    double dphi;
    if (p == HAIR_GLINT) {
        int plus = u[3] < 0.5;
        double uu = plus ? 2 * u[3] : 2 * u[3] - 1;
        dphi = (plus ? t->phi_glint : -t->phi_glint) + logistic_trimmed_sample(uu, m->s_glint);
    } else {
        dphi = t->Phi[p] + logistic_trimmed_sample(u[3], m->s);
    }
    direction_of(sin_i, t->phi_o + dphi, w);
}

/* Pick a lobe by t->prob with u0; -1 when every probability is 0. */
static int pick_lobe(const hair_terms *t, double u0)
{
    double acc = 0;
    int last = -1;
    for (int p = 0; p < HAIR_LOBES; p++) {
        if (!(t->prob[p] > 0))
            continue;
        last = p;
        acc += t->prob[p];
        if (u0 < acc)
            return p;
    }
    return last;
}

/* Sample wi (mtl/hair.h). */
int mtl_hair_sample(const mtl_hair_state *s, mtl_vec3 wo, const float u[4], mtl_vec3 *wi,
                    mtl_rgb *value, float *pdf)
{
    const hair_model *m = model_of(s);
    double o[3], w[3], val[3], pd = 0, uu[4];
    *wi = (mtl_vec3){0, 0, 0};
    if (value)
        *value = (mtl_rgb){0, 0, 0};
    if (pdf)
        *pdf = 0;
    if (!unit_of(wo, o))
        return 0;
    for (int k = 0; k < 4; k++)
        uu[k] = clampd(u[k], 0, 1, 0);
    hair_terms t;
    terms_of(m, o, &t);
    int p = pick_lobe(&t, uu[0]);
    if (p < 0)
        return 0;
    sample_lobe(m, &t, p, uu, w);
    mtl_vec3 wf = {(float)w[0], (float)w[1], (float)w[2]};
    eval_direction(m, &t, wf, val, &pd);
    if (!(pd > HAIR_SAMPLE_PDF_MIN && pd < 3.0e38))
        return 0;
    *wi = wf;
    if (value)
        *value = (mtl_rgb){to_float_nonneg(val[0]), to_float_nonneg(val[1]),
                           to_float_nonneg(val[2])};
    if (pdf)
        *pdf = (float)pd;
    return 1;
}
