/*
 * tests/reference/ref_interface.c - the reference's rough dielectric
 * interface: reflection and refraction through GGX microfacets with exact
 * Fresnel, made energy-conserving by a reciprocal Kulla-Conty compensation
 * whose tables are computed here, at init, by quadrature.
 *
 * Single scattering (Walter, Marschner, Li & Torrance 2007, "Microfacet
 * models for refraction through rough surfaces", eqs. 20 and 21; the
 * generalised half vector of eq. 16), with the height-correlated
 * masking-shadowing G2 = 1 / (1 + Lambda(wo) + Lambda(wi)) (Heitz 2014,
 * "Understanding the masking-shadowing function in microfacet-based BRDFs",
 * eq. 99, used for transmission too as in pbrt-v4) and visible-normal
 * sampling (Heitz 2018, "Sampling the GGX distribution of visible normals").
 * f is the energy (importance) form: transmission carries no 1 / eta'^2.
 *
 * Compensation (Kulla & Conty 2017, "Revisiting physically based shading at
 * Imageworks", the dielectric case; REFERENCES.md sec. 5.1): per side s of wo
 * (0 outside, 1 inside) the single scattering misses 1 - E_s(mu_o); two
 * diffuse-like lobes give it back,
 *   reflection   f = c_r[s] (1 - E_s(mu_o)) (1 - E_s(mu_i)),
 *   transmission f = c_t[s] (1 - E_s(mu_o)) (1 - E_s'(mu_i)),
 * with c_r[s] = (1 - t_s) / (pi (1 - Eavg_s)), c_t[s] = t_s / (pi (1 -
 * Eavg_s')), so that from every direction of either side the lobes add exactly
 * 1 - E_s(mu_o) (int (1 - E(mu)) |cos| dw = pi (1 - Eavg)). Reciprocity of the
 * energy form, f(a, b) / n_b^2 = f(b, a) / n_a^2, asks c_t[1] = c_t[0] /
 * eta^2, which fixes t_1 from t_0; our choice t_0 = 1 - Favg (the share a
 * smooth interface transmits on average), lowered if t_1 would exceed 1.
 */
#include <math.h>
#include <string.h>

#include "ref.h"

/* Quadrature nodes per axis of the visible-normal square for the tables: the
 * integrand is continuous (F -> 1 at the critical angle, G2 -> 0 at the
 * horizon), so the midpoint rule's error is ~1e-5 at 128. */
#define TABLE_QUAD_N 128
/* Node crowding toward the rim of the visible-normal disk (see
 * ref_interface_ss_albedo): with 3, the 0.3 % of facets steeper than the
 * critical angle at alpha = 0.05 get ~15 % of the nodes. */
#define RIM_POWER 3.0
/* Sub-steps per table node for Eavg (midpoint rule on the piecewise-linear
 * interpolant; kinks only at the nodes, error ~1e-8). */
#define EAVG_STEPS_PER_NODE 64
/* Midpoint nodes in mu for Favg. */
#define FAVG_STEPS 8192
/* Nothing is missing when 1 - Eavg is below this: the lobes would be 0/0
 * (MoonRay's isZero(divisor), REFERENCES.md sec. 5.3). */
#define MISSING_MIN 1e-6
/* A rough interface this close to index-matched has a transmission lobe as
 * narrow as a delta (wi -> -wo, denominator -> 0, sec. 10): refused. */
#define ROUGH_ETA_MIN 1.01

/* ---- vectors ---- */

static ref_vec vadd(ref_vec a, ref_vec b) { return (ref_vec){a.x + b.x, a.y + b.y, a.z + b.z}; }
static ref_vec vscale(ref_vec a, double k) { return (ref_vec){a.x * k, a.y * k, a.z * k}; }
static double vdot(ref_vec a, ref_vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

static ref_vec vnormalize(ref_vec a)
{
    double l = sqrt(vdot(a, a));
    return l > 0 ? vscale(a, 1.0 / l) : a;
}

static ref_vec reflect(ref_vec wo, ref_vec m)
{
    return vadd(vscale(wo, -1.0), vscale(m, 2.0 * vdot(wo, m)));
}

/* Refraction of wo through a facet of normal m (pbrt-v4 Refract): eta is the
 * index below over above m, flipped when wo is below m. Returns 0 under TIR. */
static int refract(ref_vec wo, ref_vec m, double eta, ref_vec *out)
{
    double cos_i = vdot(m, wo);
    if (cos_i < 0) {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        m = vscale(m, -1.0);
    }
    double sin2_t = fmax(0.0, 1.0 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0) return 0;
    double cos_t = sqrt(1.0 - sin2_t);
    *out = vadd(vscale(wo, -1.0 / eta), vscale(m, cos_i / eta - cos_t));
    return 1;
}

/* ---- GGX (Trowbridge-Reitz), isotropic ---- */

/* D(m) = alpha^2 / (pi (cos^2 (alpha^2 - 1) + 1)^2) (Walter 2007, eq. 33). */
static double ggx_d(double alpha, ref_vec m)
{
    if (m.z <= 0) return 0;
    double a2 = alpha * alpha, t = m.z * m.z * (a2 - 1.0) + 1.0;
    return a2 / (REF_PI * t * t);
}

/* Lambda(w) = (-1 + sqrt(1 + alpha^2 tan^2)) / 2 (Heitz 2014, eq. 72). */
static double ggx_lambda(double alpha, ref_vec w)
{
    double c2 = w.z * w.z;
    if (c2 <= 0) return INFINITY;
    double tan2 = fmax(0.0, 1.0 - c2) / c2;
    return 0.5 * (-1.0 + sqrt(1.0 + alpha * alpha * tan2));
}

static double ggx_g1(double alpha, ref_vec w) { return 1.0 / (1.0 + ggx_lambda(alpha, w)); }

static double ggx_g2(double alpha, ref_vec wo, ref_vec wi)
{
    return 1.0 / (1.0 + ggx_lambda(alpha, wo) + ggx_lambda(alpha, wi));
}

/* Density of visible normals D_wo(m) = G1(wo) |wo.m| D(m) / |cos wo| (Heitz
 * 2018, eq. 1), for wo on either side (seen from the side wo is on). */
static double ggx_visible(double alpha, ref_vec wo, ref_vec m)
{
    if (wo.z == 0) return 0;
    return ggx_g1(alpha, wo) * fabs(vdot(wo, m)) * ggx_d(alpha, m) / fabs(wo.z);
}

/* Visible-normal sample for w (w.z > 0) (Heitz 2018, listing 1). */
static ref_vec ggx_sample_visible(double alpha, ref_vec w, double u1, double u2)
{
    ref_vec vh = vnormalize((ref_vec){alpha * w.x, alpha * w.y, w.z});
    double len2 = vh.x * vh.x + vh.y * vh.y;
    ref_vec t1 = len2 > 0 ? vscale((ref_vec){-vh.y, vh.x, 0}, 1.0 / sqrt(len2))
                          : (ref_vec){1, 0, 0};
    ref_vec t2 = {vh.y * t1.z - vh.z * t1.y, vh.z * t1.x - vh.x * t1.z,
                  vh.x * t1.y - vh.y * t1.x};
    double r = sqrt(u1), phi = 2.0 * REF_PI * u2;
    double p1 = r * cos(phi), p2 = r * sin(phi), s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(fmax(0.0, 1.0 - p1 * p1)) + s * p2;
    double p3 = sqrt(fmax(0.0, 1.0 - p1 * p1 - p2 * p2));
    ref_vec nh = vadd(vadd(vscale(t1, p1), vscale(t2, p2)), vscale(vh, p3));
    return vnormalize((ref_vec){alpha * nh.x, alpha * nh.y, fmax(1e-12, nh.z)});
}

/* ---- single scattering ---- */

/* f_ss(wo, wi) and its sampling density (microfacet pdf times the Fresnel
 * choice of reflection or transmission), Walter 2007 eqs. 20, 21, 38, 41. */
static double ss_eval(const ref_interface *s, ref_vec wo, ref_vec wi, double *pdf)
{
    *pdf = 0;
    double co = wo.z, ci = wi.z;
    if (s->smooth || co == 0 || ci == 0) return 0;
    int refl = co * ci > 0;
    double etap = refl ? 1.0 : (co > 0 ? s->eta : 1.0 / s->eta);
    ref_vec m = vadd(vscale(wi, etap), wo);
    if (vdot(m, m) == 0) return 0;
    m = vnormalize(m);
    if (m.z < 0) m = vscale(m, -1.0);
    double dmi = vdot(m, wi), dmo = vdot(m, wo);
    if (dmi * ci <= 0 || dmo * co <= 0) return 0; /* back-facing microfacet */
    double F = ref_fresnel(dmo, s->eta), D = ggx_d(s->alpha, m);
    double G = ggx_g2(s->alpha, wo, wi), Dv = ggx_visible(s->alpha, wo, m);
    if (refl) {
        *pdf = Dv / (4.0 * fabs(dmo)) * F;
        return D * G * F / (4.0 * fabs(co * ci));
    }
    double denom = (dmi + dmo / etap) * (dmi + dmo / etap);
    if (!(denom > 0)) return 0;
    *pdf = Dv * fabs(dmi) / denom * (1.0 - F);
    return D * G * (1.0 - F) * fabs(dmi * dmo) / (fabs(ci * co) * denom);
}

/* A direction from the microfacet: a visible normal, then reflection with
 * probability F or refraction. Returns 0 when it leaves on the wrong side. */
static int ss_direction(const ref_interface *s, ref_vec wo, const double u[3], ref_vec *wi)
{
    ref_vec wv = wo.z > 0 ? wo : vscale(wo, -1.0);
    ref_vec m = ggx_sample_visible(s->alpha, wv, u[0], u[1]);
    double F = ref_fresnel(vdot(wo, m), s->eta);
    if (u[2] < F) {
        *wi = reflect(wo, m);
        return wi->z * wo.z > 0;
    }
    return refract(wo, m, s->eta, wi) && wi->z * wo.z < 0;
}

/* ---- the tables ---- */

static int side_of(ref_vec w) { return w.z > 0 ? 0 : 1; }

/* Piecewise-linear interpolation in s = sqrt(mu) of the nodes s_k = k / (N - 1):
 * E falls steeply toward grazing, and s spreads that end out. */
double ref_interface_table(const ref_interface *s, int side, double mu)
{
    double x = sqrt(fmin(fabs(mu), 1.0)) * (REF_TABLE_N - 1);
    int k = (int)x;
    if (k >= REF_TABLE_N - 1) return s->E[side][REF_TABLE_N - 1];
    double t = x - k;
    return (1.0 - t) * s->E[side][k] + t * s->E[side][k + 1];
}

/* Per visible normal m the single-scattering weights f |cos| / pdf: F G2 / G1
 * for the mirror direction and (1 - F) G2 / G1 for the refraction, the same
 * values ss_eval gives (Heitz 2018, eq. 17, and its transmission analogue).
 * The radial number u1 of the sampler is 1 - (1 - v)^RIM_POWER of a uniform
 * v: the steep facets of GGX's long tail (where light meets total internal
 * reflection or leaves below the horizon) map to u1 -> 1 and get nodes. */
void ref_interface_ss_albedo(const ref_interface *s, int side, double mu, int n, double *refl,
                             double *trans)
{
    ref_vec wo = ref_dir(fmin(fmax(mu, 1e-6), 1.0), 0.0);
    if (side) wo.z = -wo.z;
    if (s->smooth) {
        *refl = ref_fresnel(wo.z, s->eta);
        *trans = 1.0 - *refl;
        return;
    }
    double r = 0, t = 0, g1 = ggx_g1(s->alpha, wo);
    ref_vec wv = side ? vscale(wo, -1.0) : wo;
    for (int i = 0; i < n; i++) {
        double v = (i + 0.5) / n, u1 = 1.0 - pow(1.0 - v, RIM_POWER);
        double jac = RIM_POWER * pow(1.0 - v, RIM_POWER - 1.0);
        for (int j = 0; j < n; j++) {
            ref_vec m = ggx_sample_visible(s->alpha, wv, u1, (j + 0.5) / n);
            double F = ref_fresnel(vdot(wo, m), s->eta);
            ref_vec wr = reflect(wo, m), wt;
            if (wr.z * wo.z > 0) r += jac * F * ggx_g2(s->alpha, wo, wr) / g1;
            if (F < 1 && refract(wo, m, s->eta, &wt) && wt.z * wo.z < 0)
                t += jac * (1.0 - F) * ggx_g2(s->alpha, wo, wt) / g1;
        }
    }
    *refl = r / ((double)n * n);
    *trans = t / ((double)n * n);
}

/* 4 int_0^1 E(s) s^3 ds = 2 int E(mu) mu dmu, mu = s^2, of the interpolant. */
static double table_average(const ref_interface *s, int side)
{
    int steps = REF_TABLE_N * EAVG_STEPS_PER_NODE;
    double sum = 0;
    for (int i = 0; i < steps; i++) {
        double x = (i + 0.5) / steps;
        sum += ref_interface_table(s, side, x * x) * x * x * x;
    }
    return 4.0 * sum / steps;
}

static double fresnel_average(double eta)
{
    double sum = 0;
    for (int i = 0; i < FAVG_STEPS; i++) {
        double mu = (i + 0.5) / FAVG_STEPS;
        sum += ref_fresnel(mu, eta) * mu;
    }
    return 2.0 * sum / FAVG_STEPS;
}

/* The compensation's constants from the tables (see the file comment). */
static void compensation_setup(ref_interface *s)
{
    double miss0 = 1.0 - s->Eavg[0], miss1 = 1.0 - s->Eavg[1];
    if (miss0 < MISSING_MIN || miss1 < MISSING_MIN) {
        s->compensated = 0;
        return;
    }
    double t0 = 1.0 - s->Favg_out;
    double t1 = t0 * miss0 / (s->eta * s->eta * miss1);
    if (t1 > 1.0) {
        t0 /= t1;
        t1 = 1.0;
    }
    s->share_t[0] = t0;
    s->share_t[1] = t1;
    s->c_r[0] = (1.0 - t0) / (REF_PI * miss0);
    s->c_r[1] = (1.0 - t1) / (REF_PI * miss1);
    s->c_t[0] = t0 / (REF_PI * miss1);
    s->c_t[1] = t1 / (REF_PI * miss0);
}

int ref_interface_init(ref_interface *s, double alpha, double eta, int compensate)
{
    memset(s, 0, sizeof *s);
    if (!(alpha >= 0 && alpha <= 1) || !(eta >= 1.0001 && eta <= 4)) return -1;
    s->alpha = alpha;
    s->eta = eta;
    s->smooth = alpha < REF_SMOOTH_ALPHA;
    if (!s->smooth && eta < ROUGH_ETA_MIN) return -1;
    s->Favg_out = fresnel_average(eta);
    if (s->smooth) return 0;
    for (int side = 0; side < 2; side++)
        for (int k = 0; k < REF_TABLE_N; k++) {
            double x = (double)k / (REF_TABLE_N - 1), r, t;
            ref_interface_ss_albedo(s, side, x * x, TABLE_QUAD_N, &r, &t);
            s->E[side][k] = fmin(r + t, 1.0);
        }
    s->Eavg[0] = table_average(s, 0);
    s->Eavg[1] = table_average(s, 1);
    s->compensated = compensate != 0;
    if (s->compensated) compensation_setup(s);
    return 0;
}

/* ---- the whole interface ---- */

/* Probability of sampling the compensation lobes from wo: the energy they
 * carry, 1 - E_s(mu_o). */
static double ms_probability(const ref_interface *s, ref_vec wo)
{
    if (!s->compensated) return 0;
    return fmin(fmax(1.0 - ref_interface_table(s, side_of(wo), wo.z), 0.0), 1.0);
}

/* The compensation lobes' value and cosine-sampling density. */
static double ms_eval(const ref_interface *s, ref_vec wo, ref_vec wi, double *pdf)
{
    *pdf = 0;
    if (!s->compensated || wo.z == 0 || wi.z == 0) return 0;
    int so = side_of(wo), si = side_of(wi);
    double lo = 1.0 - ref_interface_table(s, so, wo.z);
    double li = 1.0 - ref_interface_table(s, si, wi.z);
    double share = so == si ? 1.0 - s->share_t[so] : s->share_t[so];
    *pdf = share * fabs(wi.z) / REF_PI;
    return (so == si ? s->c_r[so] : s->c_t[so]) * lo * li;
}

double ref_interface_eval(const ref_interface *s, ref_vec wo, ref_vec wi, double *pdf)
{
    double p_ss, p_ms, pm = ms_probability(s, wo);
    double f = ss_eval(s, wo, wi, &p_ss) + ms_eval(s, wo, wi, &p_ms);
    if (pdf) *pdf = (1.0 - pm) * p_ss + pm * p_ms;
    return f;
}

/* The delta events of a smooth interface: mirror with probability F, else
 * refraction; each with weight 1 in the energy form. */
static int sample_smooth(const ref_interface *s, ref_vec wo, const double u[3], ref_sample *out)
{
    double F = ref_fresnel(wo.z, s->eta);
    ref_vec n = {0, 0, 1};
    if (u[2] < F) {
        out->wi = (ref_vec){-wo.x, -wo.y, wo.z};
        out->pdf = F;
    } else {
        if (!refract(wo, n, s->eta, &out->wi)) return 0;
        out->pdf = 1.0 - F;
    }
    out->weight = 1.0;
    out->delta = 1;
    return 1;
}

/* Cosine-weighted direction on the side the compensation's share picks. */
static ref_vec ms_direction(const ref_interface *s, ref_vec wo, const double u[3], double v)
{
    double r = sqrt(u[0]), phi = 2.0 * REF_PI * u[1];
    ref_vec w = {r * cos(phi), r * sin(phi), sqrt(fmax(0.0, 1.0 - u[0]))};
    int so = side_of(wo), through = v < s->share_t[so];
    int below = so == 0 ? through : !through;
    if (below) w.z = -w.z;
    return w;
}

int ref_interface_sample(const ref_interface *s, ref_vec wo, const double u[3],
                         ref_sample *out)
{
    memset(out, 0, sizeof *out);
    if (wo.z == 0) return 0;
    if (s->smooth) return sample_smooth(s, wo, u, out);
    double pm = ms_probability(s, wo);
    ref_vec wi;
    if (u[2] < pm) {
        wi = ms_direction(s, wo, u, u[2] / pm);
    } else {
        double v[3] = {u[0], u[1], (u[2] - pm) / (1.0 - pm)};
        if (!ss_direction(s, wo, v, &wi)) return 0;
    }
    double pdf, f = ref_interface_eval(s, wo, wi, &pdf);
    if (!(pdf > 0) || !(f > 0) || wi.z == 0) return 0;
    out->wi = wi;
    out->pdf = pdf;
    out->weight = f * fabs(wi.z) / pdf;
    return 1;
}

double ref_interface_reflectance(const ref_interface *s, double mu, int n)
{
    double r, t;
    ref_interface_ss_albedo(s, 0, mu, n, &r, &t);
    if (s->compensated)
        r += (1.0 - s->share_t[0]) * (1.0 - ref_interface_table(s, 0, mu));
    return r;
}
