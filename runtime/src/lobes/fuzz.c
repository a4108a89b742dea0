/*
 * runtime/src/lobes/fuzz.c - the fuzz (fibre sheen) lobe: the Marschner R lobe
 * of a smooth fibre whose axis is the surface normal, times a cosine
 * (REFERENCES.md sec. 9).
 *
 * Fibre coordinates (the normal N = +z is the fibre tangent): sin(theta) = w.z,
 * cos(theta) = |w.xy|, phi the azimuth of w.xy, phi = phi_i - phi_o.
 *   S_R(wi, wo) = Mp(theta_i, theta_o; v) N_R(phi)           (d'Eon et al. 2011 form)
 *   Mp  = exp(-sin_i sin_o / v) I0(cos_i cos_o / v) / (2 v sinh(1 / v))  (d'Eon 2011)
 *   N_R = cos(phi / 2) / 4, the smooth-cylinder R azimuth with F = 1
 *   f   = fuzzGain fuzzColor S_R(wi, wo) cos_theta_fibre(wi),  cos_theta_fibre = |wi.xy|
 * so the rendering integrand is f |N.wi|.
 *
 * Choices:
 * - Cone angle to variance: beta = fuzzConeAngle in radians and v = beta^2, so
 *   the cone angle is the angular standard deviation of the longitudinal
 *   highlight (Mp tends to a Gaussian in theta_i of variance v about -theta_o).
 *   Chiang's v(beta_m) maps a [0, 1] roughness, not an angle, so it is not used.
 * - F = 1 in N_R: fuzzGain and fuzzColor set the strength, as artists expect of
 *   a sheen; a dielectric Fresnel at eta = 1.55 would dim it to a few percent.
 *   N_R then integrates to 1 over phi in [-pi, pi].
 * - The cuticle shift is ignored (sec. 9).
 *
 * Mp N_R is a solid-angle density over the whole sphere (d(sin theta) d(phi) =
 * dw), drawn exactly (d'Eon et al. 2013 for Mp, phi = 2 asin(2u - 1) for N_R).
 * A direction drawn below the surface is folded up (sin theta_i -> -sin
 * theta_i, same azimuth) instead of being rejected, so the sampler's density
 * over the upper hemisphere is (Mp(sin_i) + Mp(-sin_i)) N_R, which integrates
 * to 1. Rejecting them made the lobe's samples mostly empty where its mirror
 * cone lies below the horizon (wo at mu 0.5 and a narrow cone: well under 1 %
 * accepted), which left one-sample estimates without MIS dominated by a few
 * rare samples (Velvet's furnace without MIS at mu 0.5). f / pdf is at most
 * colour * cos_theta_fibre(wi), and the albedo is <= colour / 2.
 *
 * Reciprocity: S_R is symmetric in (wi, wo) but the cos_theta_fibre(wi) factor
 * is not, so the lobe is NOT reciprocal: f(wo, wi) / |wi.xy| = f(wi, wo) / |wo.xy|.
 * In importance transport the lobe returns the adjoint f*(wo, wi) = f(wi, wo)
 * (REFERENCES.md sec. 13), so light and camera paths agree. pdf_rev equals pdf
 * (Mp(sin_i; sin_o), Mp(-sin_i; sin_o) and N_R are all symmetric) except within
 * FUZZ_AZIMUTH_FADE of the normal, where the sampler's azimuth fades.
 *
 * Mp and its sampler are the hair model's (lobes/fibre.c): log space, double
 * precision, with the log-I0 asymptotic series correct (REFERENCES.md sec. 16).
 */
#include "fibre.h"
#include "lobe.h"

/* Accepted cone angles in degrees: the schema's documented range. Below 1 degree
 * (v < 3e-4) the highlight is narrower than float directions resolve near the
 * horizon; 89 degrees is already nearly uniform in theta. */
#define FUZZ_MIN_CONE_DEG 1.0f
#define FUZZ_MAX_CONE_DEG 89.0f
/* Default cone angle (schema default) when the parameter is NaN. */
#define FUZZ_DEFAULT_CONE_DEG 8.0f
/* Tangent-plane length below which a direction's azimuth fades out. The
 * azimuth of a direction along N is undefined (sec. 9), and near N it is
 * decided by rounding: the same direction written in a frame turned about N
 * gets an unrelated azimuth once its x and y are a few ulps. Any one azimuth
 * picked there would make the value depend on how the renderer's tangent
 * frame is turned (f at wo = N is colour Mp N_R cos_theta_fibre(wi), not 0).
 * So within this length of N the azimuthal term fades to its mean over phi,
 * 1 / (2 pi), by a smoothstep in the length: at 1e-3 (0.06 degrees from N)
 * the lobe is unchanged, and a rounding-sized length weighs ~1e-7. */
#define FUZZ_AZIMUTH_FADE 1e-3
#define FUZZ_INV_2PI 0.15915494309189533577

/* Unit azimuth direction of w in the tangent plane ((1, 0) when w is parallel
 * to N), and how much it counts: 0 along N, rising by a smoothstep in the
 * tangent-plane length to 1 from FUZZ_AZIMUTH_FADE on. */
static double azimuth_of(vec3 w, float *cx, float *cy)
{
    float l = sqrtf(w.x * w.x + w.y * w.y);
    if (l > 0) {
        *cx = w.x / l;
        *cy = w.y / l;
    } else {
        *cx = 1;
        *cy = 0;
    }
    if (!(l < FUZZ_AZIMUTH_FADE)) return 1;
    double t = l / FUZZ_AZIMUTH_FADE;
    return t * t * (3 - 2 * t);
}

/* cos(theta) of a unit direction in fibre coordinates: sqrt(1 - (w.z)^2). */
static double fibre_cos(vec3 w)
{
    double z = w.z;
    double c2 = (1 - z) * (1 + z);
    return c2 > 0 ? sqrt(c2) : 0;
}

/* pdf = (Mp(sin_i) + Mp(-sin_i)) N_R for wo, wi above the surface (the
 * folded sampler's density), and f = colour S_R cos_i
 * (radiance) or its adjoint colour S_R cos_o (importance; sec. 13: a
 * non-reciprocal BSDF is evaluated as f*(wo, wi) = f(wi, wo) on light paths).
 * cos(phi / 2) = sqrt((1 + cos phi) / 2) with cos phi from the unit azimuths,
 * which needs no atan2 and no wrap of phi into [-pi, pi]. */
static void fuzz_core(const fuzz_state *s, vec3 wo, vec3 wi, mtl_transport mode, rgb *f,
                      float *pdf, float *pdf_rev)
{
    *f = rgb_gray(0);
    *pdf = *pdf_rev = 0;
    if (!(wo.z > 0 && wi.z > 0))
        return;
    float ox, oy, ix, iy;
    double a_o = azimuth_of(wo, &ox, &oy), a_i = azimuth_of(wi, &ix, &iy);
    double cos_phi = (double)ox * ix + (double)oy * iy;
    double n_r = 0.25 * sqrt(fmax(0.0, 0.5 * (1 + cos_phi))) - FUZZ_INV_2PI;
    /* the value's azimuthal term (symmetric), and the sampler's from wo and from wi */
    double n_val = FUZZ_INV_2PI + a_o * a_i * n_r, n_fwd = FUZZ_INV_2PI + a_o * n_r;
    double n_rev = FUZZ_INV_2PI + a_i * n_r;
    double cos_i = fibre_cos(wi), cos_o = fibre_cos(wo);
    /* Mp at sin_i and at -sin_i share everything but the sign of
     * sin_i sin_o / v (fibre_mp): one ln I0, two exponentials */
    double v = s->v, a = (double)wi.z * wo.z / v;
    double common = fibre_log_i0(cos_i * cos_o / v) - fibre_log_sinh(1 / v) - log(2 * v);
    double mp = exp(common - a), folded = mp + exp(common + a);
    double p = mp * n_val;
    if (!(p > 0 && p < 1e30 && folded < 1e30))
        return;
    *pdf = (float)(folded * n_fwd); /* the sampler's density: drawn directly, or folded up */
    *pdf_rev = (float)(folded * n_rev);
    *f = rgb_scale(s->color, (float)(p * (mode == MTL_TRANSPORT_IMPORTANCE ? cos_o : cos_i)));
}

/* Clamp fuzzGain * fuzzColor into [0, 1] and map fuzzConeAngle (degrees,
 * clamped to [1, 89]) to v = beta^2, beta in radians. Returns
 * REFLECTION | GLOSSY, or 0 for a black lobe. */
int fuzz_setup(fuzz_state *s, const mtl_params *p)
{
    float gain = clampf_nan(p->fuzzGain, 0, 1, 0);
    s->color = rgb_make(gain * clampf_nan(p->fuzzColor.r, 0, 1, 0),
                        gain * clampf_nan(p->fuzzColor.g, 0, 1, 0),
                        gain * clampf_nan(p->fuzzColor.b, 0, 1, 0));
    float cone = clampf_nan(p->fuzzConeAngle, FUZZ_MIN_CONE_DEG, FUZZ_MAX_CONE_DEG,
                            FUZZ_DEFAULT_CONE_DEG);
    float beta = cone * (MTL_PI / 180);
    s->v = beta * beta;
    if (s->color.r <= 0 && s->color.g <= 0 && s->color.b <= 0)
        return 0;
    return MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY;
}

/* Value colour Mp N_R cos_theta_fibre(wi) (importance transport: the adjoint,
 * cos_theta_fibre(wo)), pdf (Mp(sin_i) + Mp(-sin_i)) N_R, and pdf_rev the same
 * from wi (they differ only within FUZZ_AZIMUTH_FADE of N); zeros unless both
 * directions are above the surface. */
void fuzz_eval(const fuzz_state *s, vec3 wo, vec3 wi, mtl_transport mode, lobe_eval *out)
{
    fuzz_core(s, wo, wi, mode, &out->f, &out->pdf, &out->pdf_rev);
}

/* Smallest pdf of a returned sample (far above FLT_MIN, so denormals never leave). */
#define FUZZ_SAMPLE_PDF_MIN 1e-30f

/* Sample S_R over the whole sphere: theta_i from Mp (u[0], u[1]), phi from N_R
 * by phi = 2 asin(2 u[2] - 1) (the inverse of the CDF (1 + sin(phi/2)) / 2),
 * phi_i = phi_o + phi (uniform with probability 1 - azimuth_of's weight of wo, as
 * fuzz_core's density). A direction drawn below the surface is folded up
 * (sin_i -> -sin_i). */
int fuzz_sample(const fuzz_state *s, vec3 wo, const float u[3], mtl_transport mode,
                lobe_sample *out)
{
    lobe_sample zero = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 1};
    *out = zero;
    if (!(wo.z > 0))
        return 0;
    float u0 = clampf_nan(u[0], 0, 1, 0), u1 = clampf_nan(u[1], 0, 1, 0);
    float u2 = clampf_nan(u[2], 0, 1, 0);
    double sin_i = fabs(fibre_sample_mp(s->v, wo.z, fibre_cos(wo), u0, u1)); /* folded up */
    if (!(sin_i > 0))
        return 0;
    double cos_i = sqrt(fmax(0.0, (1 - sin_i) * (1 + sin_i)));
    float ox, oy;
    /* phi from N_R with probability azimuth_of's weight of wo, else uniform (fuzz_core) */
    double a_o = azimuth_of(wo, &ox, &oy), phi;
    if (u2 < a_o) {
        double v = fmin(1.0, u2 / a_o);
        phi = 2 * asin(fmin(1.0, fmax(-1.0, 2.0 * v - 1)));
    } else {
        phi = 2 * 3.14159265358979323846 * ((u2 - a_o) / (1 - a_o));
    }
    double c = cos(phi), sn = sin(phi);
    vec3 wi = v3((float)(cos_i * (ox * c - oy * sn)), (float)(cos_i * (ox * sn + oy * c)),
                 (float)sin_i);
    fuzz_core(s, wo, wi, mode, &out->f, &out->pdf, &out->pdf_rev);
    /* A pdf this small is a direction the sampler cannot really produce (u at
     * the very edge of [0, 1)); with flush-to-zero it would read as 0. */
    if (!(out->pdf > FUZZ_SAMPLE_PDF_MIN)) {
        *out = zero;
        return 0;
    }
    out->wi = wi;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY;
    return 1;
}

/* fuzz_core's pdf for both directions above the surface, else 0. */
float fuzz_pdf(const fuzz_state *s, vec3 wo, vec3 wi, mtl_transport mode)
{
    rgb f;
    float pdf, pdf_rev;
    fuzz_core(s, wo, wi, mode, &f, &pdf, &pdf_rev);
    return pdf;
}

/* Approximate directional albedo for the lobe weight. Mp is the theta marginal
 * of a von Mises-Fisher distribution of concentration k = 1 / v about the mirror
 * direction d (d.z = -mu_o): that is how d'Eon's sampler draws it. With f / pdf =
 * colour cos_i, the albedo is E[Z+ sqrt(1 - Z^2)] for Z = wi.z. Z is taken as
 * Gaussian with the vMF's moments (Mardia & Jupp 2000, sec. 9.3.2: along d,
 * mean A(k) = coth k - 1/k, variance 1 - A^2 - 2A/k; across it, variance A/k):
 *   m = -A mu_o,  s^2 = mu_o^2 (1 - A^2 - 2A/k) + (1 - mu_o^2) A / k,
 * and E ~ E[Z+] sqrt(1 - (E[Z+^2] / E[Z+])^2), with the Gaussian partial moments
 * E[Z+] = s phi(m/s) + m Phi(m/s), E[Z+^2] = (m^2 + s^2) Phi(m/s) + m s phi(m/s).
 * It is within 5 % of the quadrature albedo at grazing views and within 30 %
 * wherever that albedo exceeds 0.02 (test_lobes_basic checks it). */
static double fuzz_albedo_estimate(double v, double mu_o)
{
    double k = 1 / v, A = 1 + 2 / expm1(2 * k) - v; /* coth k = 1 + 2 / (e^2k - 1) */
    double m = -A * mu_o;
    double s2 = mu_o * mu_o * fmax(0.0, 1 - A * A - 2 * A * v) + (1 - mu_o * mu_o) * A * v;
    if (!(s2 > 0))
        return 0;
    double s = sqrt(s2), z = m / s;
    double pdf = 0.3989422804014327 * exp(-0.5 * z * z), cdf = 0.5 * erfc(-z * 0.7071067811865476);
    double e1 = s * pdf + m * cdf, e2 = (m * m + s2) * cdf + m * s * pdf;
    if (!(e1 > 0))
        return 0;
    double mean = e2 / e1;
    return e1 * sqrt(fmax(0.0, 1 - mean * mean));
}

/* Luminance of colour times fuzz_albedo_estimate (course notes sec. 3.1: "fuzz:
 * gain x its albedo"); 0 for wo on or below the surface. */
float fuzz_weight(const fuzz_state *s, vec3 wo)
{
    if (!(wo.z > 0))
        return 0;
    double e = fmin(0.5, fuzz_albedo_estimate(s->v, fmin(1.0, wo.z)));
    return sanitize_nonneg(rgb_luminance(s->color) * (float)e);
}
