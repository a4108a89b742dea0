/*
 * tools/fit/trap.c - the light a dielectric coat traps over a glossy base
 * (trap.h): an independent random walk between a smooth interface and a
 * single-scattering microfacet base, in double precision. It shares no code
 * with the runtime lobes; the Fresnel is fit_sim.c's.
 */
#include <math.h>

#include "energy.h"
#include "trap.h"

#define PI_D 3.14159265358979323846
/* A walk ends when its throughput (with base albedo 1) is below this, or
 * after TRAP_MAX_BOUNCES base bounces. */
#define TRAP_MIN_WEIGHT 1e-7
#define TRAP_MAX_BOUNCES 256
/* Independent batches for the standard error. */
#define TRAP_BATCHES 8

/* A splitmix64 stream: fit_hash of a counter stepped by the golden ratio. */
typedef struct trap_rng {
    uint64_t s;
} trap_rng;

static double next_unit(trap_rng *r)
{
    uint64_t z = fit_hash(r->s);
    r->s += 0x9e3779b97f4a7c15ull;
    return ((double)(z >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

/* Smith Lambda of a direction of cosine mu > 0. */
static double lambda(int ndf, double alpha, double mu)
{
    double t2 = (1 - mu * mu) / (mu * mu);
    if (!(t2 > 0))
        return 0;
    if (ndf == FIT_GGX)
        return 0.5 * (sqrt(1 + alpha * alpha * t2) - 1);
    double a = 1 / (alpha * sqrt(t2));
    if (a > 30)
        return 0;
    return 0.5 * (erf(a) - 1) + exp(-a * a) / (2 * a * sqrt(PI_D));
}

/* A microfacet normal drawn with density D(m) m.z. */
static void sample_normal(int ndf, double alpha, double u0, double u1, double m[3])
{
    double t2 = ndf == FIT_GGX ? alpha * alpha * u0 / (1 - u0) : -alpha * alpha * log(1 - u0);
    double c = 1 / sqrt(1 + t2), s = sqrt(fmax(0, 1 - c * c)), phi = 2 * PI_D * u1;
    m[0] = s * cos(phi), m[1] = s * sin(phi), m[2] = c;
}

/* A GGX visible normal for the unit direction w (w.z > 0) of isotropic
 * width alpha (Heitz 2018, "Sampling the GGX Distribution of Visible
 * Normals", JCGT 7(4)): density D_w(m) = G1(w) max(0, w.m) D(m) / w.z. */
static void ggx_visible_normal(double alpha, const double w[3], double u0, double u1,
                               double m[3])
{
    double vh[3] = {alpha * w[0], alpha * w[1], w[2]};
    double l = sqrt(vh[0] * vh[0] + vh[1] * vh[1] + vh[2] * vh[2]);
    vh[0] /= l, vh[1] /= l, vh[2] /= l;
    double len2 = vh[0] * vh[0] + vh[1] * vh[1], t1[3] = {1, 0, 0};
    if (len2 > 0) t1[0] = -vh[1] / sqrt(len2), t1[1] = vh[0] / sqrt(len2);
    double t2[3] = {vh[1] * t1[2] - vh[2] * t1[1], vh[2] * t1[0] - vh[0] * t1[2],
                    vh[0] * t1[1] - vh[1] * t1[0]};
    double r = sqrt(u0), phi = 2 * PI_D * u1, p1 = r * cos(phi), p2 = r * sin(phi);
    double sh = 0.5 * (1 + vh[2]);
    p2 = (1 - sh) * sqrt(fmax(0, 1 - p1 * p1)) + sh * p2;
    double p3 = sqrt(fmax(0, 1 - p1 * p1 - p2 * p2));
    double n[3] = {alpha * (p1 * t1[0] + p2 * t2[0] + p3 * vh[0]),
                   alpha * (p1 * t1[1] + p2 * t2[1] + p3 * vh[1]),
                   fmax(1e-12, p1 * t1[2] + p2 * t2[2] + p3 * vh[2])};
    double ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    m[0] = n[0] / ln, m[1] = n[1] / ln, m[2] = n[2] / ln;
}

/* Light travelling up along d (d.z > 0) meets a rough coat (GGX of width
 * coat_alpha) from inside: a visible normal of the underside, the Fresnel
 * part f of it reflected (all of it under total internal reflection) and
 * 1 - f escaping. A reflection that still travels up meets the underside
 * again (the interface's multiple scattering, so that it conserves energy
 * as the stack's compensated coat does), at most TRAP_COAT_EVENTS times.
 * Adds q (1 - f) of each event to *esc (with *q updated); returns 1 with
 * d the direction travelling down, or 0 when the walk ends. */
#define TRAP_COAT_EVENTS 32
static int rough_underside(const trap_case *c, double d[3], trap_rng *r, double *q, double *esc)
{
    for (int e = 0; e < TRAP_COAT_EVENTS; e++) {
        /* in the frame with z flipped, the underside's normal is +z and the
         * direction back towards where the light came from is w */
        double w[3] = {-d[0], -d[1], d[2]}, m[3];
        ggx_visible_normal(c->coat_alpha, w, next_unit(r), next_unit(r), m);
        double wm = w[0] * m[0] + w[1] * m[1] + w[2] * m[2];
        if (!(wm > 0)) return 0;
        double f = fit_fresnel(fmin(wm, 1), 1 / c->eta);
        *esc += *q * (1 - f);
        *q *= f;
        double rf[3] = {2 * wm * m[0] - w[0], 2 * wm * m[1] - w[1], 2 * wm * m[2] - w[2]};
        d[0] = rf[0], d[1] = rf[1], d[2] = -rf[2]; /* back to the frame of the walk */
        if (d[2] < 0) return 1;
        if (!(*q > TRAP_MIN_WEIGHT)) return 0;
    }
    return 0;
}

/* E(mu) of the runtime's F = 1 lobe of the base (the written ms table,
 * interpolated as energy_ms_E does) and its average Eavg. */
static double base_ms_E(const trap_case *c, double mu)
{
    int n = c->ndf == FIT_GGX ? MTL_NDF_GGX : MTL_NDF_BECKMANN;
    float e = energy_lerp2(&energy_ms_E_table[n][0][0], ENERGY_N_MU, ENERGY_N_ALPHA,
                           energy_mu_coord((float)mu), energy_alpha_coord((float)c->alpha));
    return fmin(fmax(e, 0), 1);
}
static double base_ms_Eavg(const trap_case *c)
{
    int n = c->ndf == FIT_GGX ? MTL_NDF_GGX : MTL_NDF_BECKMANN;
    float e = energy_lerp1(energy_ms_Eavg_table[n], ENERGY_N_ALPHA,
                           energy_alpha_coord((float)c->alpha));
    return fmin(fmax(e, 0), 1);
}

/* One bounce off the white base from the direction v (pointing up, where
 * the light came from): the reflected direction wi (pointing up) and the
 * throughput *q times the bounce's weight. The single-scattering lobe
 * from its normals (density D(m) m.z); with c->ms the runtime's
 * compensated lobe (energy_ms_lobe: f_ms = (1 - E(mu_o)) (1 - E(mu_i)) /
 * (pi (1 - Eavg)), E and Eavg the written ms tables), picked with
 * probability 1 - E(v.z) and drawn by the cosine. *albedo: the bounce's
 * albedo for a base of Fresnel rho (rho, or the compensation lobe's colour
 * rho^2 Eavg / (1 - rho (1 - Eavg)), 1 at rho = 1). Returns 0 when the walk
 * ends. */
static int base_bounce(const trap_case *c, const double v[3], trap_rng *r, double *q,
                       double wi[3], double *albedo)
{
    double pick = 1;
    *albedo = c->rho;
    if (c->ms) {
        double e = base_ms_E(c, v[2]), eavg = base_ms_Eavg(c);
        if (1 - eavg >= ENERGY_MIN_ONE_MINUS_EAVG) {
            if (next_unit(r) >= e) { /* the compensation lobe */
                double u0 = next_unit(r), phi = 2 * PI_D * next_unit(r);
                double st = sqrt(u0), ct = sqrt(fmax(0, 1 - u0));
                wi[0] = st * cos(phi), wi[1] = st * sin(phi), wi[2] = ct;
                *q *= (1 - base_ms_E(c, ct)) / (1 - eavg);
                /* its colour for a Fresnel rho: energy_kc_fresnel_factor */
                *albedo = c->rho * c->rho * eavg / (1 - c->rho * (1 - eavg));
                return wi[2] > 0;
            }
            pick = e;
        }
    }
    double m[3];
    /* GGX's visible normals for the compensated base: weight G2 / G1(v) <= 1,
     * where the normals' proposal has heavy weights at grazing (the
     * compensated base sends light there); else the normals of D */
    int visible = c->ms && c->ndf == FIT_GGX && c->alpha > 0;
    if (visible)
        ggx_visible_normal(c->alpha, v, next_unit(r), next_unit(r), m);
    else
        sample_normal(c->ndf, c->alpha, next_unit(r), next_unit(r), m);
    double vm = v[0] * m[0] + v[1] * m[1] + v[2] * m[2];
    if (!(vm > 0) || !(pick > 0))
        return 0;
    for (int k = 0; k < 3; k++) wi[k] = 2 * vm * m[k] - v[k];
    if (!(wi[2] > 0))
        return 0;
    double lo = lambda(c->ndf, c->alpha, v[2]), li = lambda(c->ndf, c->alpha, wi[2]);
    if (visible)
        *q *= (1 + lo) / (1 + lo + li) / pick;
    else
        *q *= 1 / (1 + lo + li) * vm / (v[2] * m[2]) / pick;
    return 1;
}

/* The sums of one batch of walks: the escaping energy with base albedo 1,
 * with albedo rho, and the part of the first that escapes after the first
 * bounce. */
typedef struct trap_sums {
    double one, rho, first;
} trap_sums;

/* One walk from the inside direction v (unit, pointing up, where the light
 * came from) with weight q0: adds sum_b q_b rho^b (1 - F_b) for both albedos
 * and q_1 (1 - F_1). */
static void walk(const trap_case *c, const double v0[3], double q0, trap_rng *r, trap_sums *w)
{
    double v[3] = {v0[0], v0[1], v0[2]}, q = q0, rho_b = 1;
    for (int b = 0; b < TRAP_MAX_BOUNCES && q > TRAP_MIN_WEIGHT; b++) {
        double wi[3], albedo, esc = 0;
        if (!base_bounce(c, v, r, &q, wi, &albedo))
            return;
        rho_b *= albedo;
        int on = 1;
        if (c->coat_alpha > 0) { /* a rough underside */
            on = rough_underside(c, wi, r, &q, &esc);
            w->rho += rho_b * esc;
            v[0] = -wi[0], v[1] = -wi[1], v[2] = -wi[2];
        } else { /* the smooth one (the products in the first table's order) */
            double f = fit_fresnel(wi[2], 1 / c->eta); /* from inside: 1 under TIR */
            esc = q * (1 - f);
            w->rho += q * rho_b * (1 - f);
            q *= f; /* reflected back down by the smooth interface */
            v[0] = -wi[0], v[1] = -wi[1], v[2] = wi[2];
        }
        w->one += esc;
        if (b == 0) w->first += esc;
        if (!on) return;
    }
}

int trap_simulate(const trap_case *c, long n, uint64_t seed, trap_result *out)
{
    out->K = out->D_se = out->K1 = out->K1_se = 0;
    out->D = 1;
    if (!(c->eta > 1 + 1e-6) || !(c->rho > 0 && c->rho < 1) || n < TRAP_BATCHES)
        return 0; /* no interface (nothing is trapped), or a degenerate albedo */
    double mu = fmin(fmax(c->mu, 0), 1), s = sqrt(1 - mu * mu) / c->eta;
    double v0[3] = {s, 0, sqrt(fmax(0, 1 - s * s))};
    if (c->alpha <= 0 && !(c->coat_alpha > 0)) { /* a mirror base under a smooth coat:
                                                    every bounce sees F(mu') again */
        double f = fit_fresnel(v0[2], 1 / c->eta);
        out->K = out->K1 = f;
        out->D = (1 - f) / (1 - c->rho * f);
        return 1;
    }
    double d_sq = 0, d_sum = 0, k_sq = 0, k_sum = 0;
    long per = n / TRAP_BATCHES;
    for (int bt = 0; bt < TRAP_BATCHES; bt++) {
        trap_rng r = {seed ^ (0xd1b54a32d192ed03ull * (uint64_t)(bt + 1))};
        trap_sums w = {0, 0, 0};
        for (long i = 0; i < per; i++) {
            if (!(c->coat_alpha > 0)) {
                walk(c, v0, 1, &r, &w);
                continue;
            }
            /* a rough coat: the way in through a visible normal of its top,
             * weighted by the part 1 - F that it transmits */
            double wo[3] = {sqrt(1 - mu * mu), 0, mu}, m[3];
            ggx_visible_normal(c->coat_alpha, wo, next_unit(&r), next_unit(&r), m);
            double cm = fmin(wo[0] * m[0] + wo[1] * m[1] + wo[2] * m[2], 1);
            if (!(cm > 0)) continue;
            double ct = sqrt(fmax(0, 1 - (1 - cm * cm) / (c->eta * c->eta)));
            double k = cm / c->eta - ct;
            double v[3] = {wo[0] / c->eta - k * m[0], wo[1] / c->eta - k * m[1],
                           wo[2] / c->eta - k * m[2]}; /* minus the refracted direction */
            if (!(v[2] > 0)) continue;
            walk(c, v, 1 - fit_fresnel(cm, c->eta), &r, &w);
        }
        double d = w.one > 0 ? w.rho / (c->rho * w.one) : 1;
        double k1 = w.one > 0 ? 1 - w.first / w.one : 0;
        d_sq += d * d, d_sum += d;
        k_sq += k1 * k1, k_sum += k1;
    }
    double mean = d_sum / TRAP_BATCHES, k_mean = k_sum / TRAP_BATCHES;
    out->D = mean;
    out->D_se = sqrt(fmax(0, d_sq / TRAP_BATCHES - mean * mean) / (TRAP_BATCHES - 1));
    out->K = fmin(fmax((1 - mean) / (1 - c->rho * mean), 0), 1);
    out->K1 = fmin(fmax(k_mean, 0), 1);
    out->K1_se = sqrt(fmax(0, k_sq / TRAP_BATCHES - k_mean * k_mean) / (TRAP_BATCHES - 1));
    return 1;
}
