/*
 * tools/fit/fit_sim.c - the simulation (fit_sim.h).
 *
 * For a facet normal m drawn with density p(m), the directional albedo of
 * wo splits into a reflected and a transmitted part (Walter et al. 2007
 * eqs. 20-21 times |mu_i|, with the Jacobians of eqs. 14 and 17, which turn
 * both into integrals over m):
 *   R = int F(wo.m) D(m) G2(wo, wr) (wo.m) / mu_o dm,  wr = reflect(wo, m), wr.z > 0
 *   T = int (1 - F) D(m) G2(wo, wt) (wo.m) / mu_o dm,   wt = refract(wo, m), wt.z < 0
 * over facets with wo.m > 0. T is in energy (importance) units: no 1/eta'^2.
 * With the visible-normal density p = G1(wo) (wo.m) D / mu_o (Heitz 2014)
 * the weight is G2 / G1(wo) <= 1; with p = D(m) m.z it is
 * (wo.m) G2 / (mu_o m.z). A transfer case also splits each sample's
 * reflected weight over the two hats of fit_transfer_basis that overlap at
 * the reflected cosine: bin k estimates int f_r phi_k(mu_i) mu_i dw_i.
 * A Schlick case (no interface) reflects with F = (1 - wo.m)^5 instead of
 * F = 1, under the same proposals and weights.
 *
 * Points: the first three dimensions of Sobol's sequence (Joe & Kuo 2008
 * direction numbers) with a random digital shift per replicate (Owen 2003,
 * "Quasi-Monte Carlo sampling", sec. 3): every replicate is unbiased, and
 * the spread of the replicate means gives the standard error.
 */
#include "fit_sim.h"

#include <math.h>

#define PI 3.14159265358979323846
#define SOBOL_BITS 32
#define SOBOL_DIMS 3

static double sqr(double x) { return x * x; }

uint64_t fit_hash(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/* ------------------------------------------------------------ Sobol' -- */

/* Direction numbers v[d][k] of dimensions 1-3: the identity (van der
 * Corput), x + 1 (m = 1), x^2 + x + 1 (m = 1, 3) (Joe & Kuo 2008). */
static void sobol_directions(uint32_t v[SOBOL_DIMS][SOBOL_BITS])
{
    uint32_t m[SOBOL_DIMS][SOBOL_BITS];
    for (int k = 0; k < SOBOL_BITS; k++) {
        m[0][k] = 1;
        m[1][k] = k == 0 ? 1 : (m[1][k - 1] << 1) ^ m[1][k - 1];
        if (k < 2)
            m[2][k] = k == 0 ? 1 : 3;
        else /* m_k = 2 a1 m_{k-1} ^ 4 m_{k-2} ^ m_{k-2}, a1 = 1 */
            m[2][k] = (m[2][k - 1] << 1) ^ (m[2][k - 2] << 2) ^ m[2][k - 2];
        for (int d = 0; d < SOBOL_DIMS; d++)
            v[d][k] = m[d][k] << (SOBOL_BITS - 1 - k);
    }
}

/* The successive points of one dimension in Gray-code order (Antonov &
 * Saleev 1979): point i+1 differs from point i by the direction number of
 * the lowest zero bit of i; the first 2^m points are the same set. */
static uint32_t sobol_next(const uint32_t v[SOBOL_BITS], uint32_t x, uint32_t i)
{
    int k = 0;
    while (i & 1) {
        i >>= 1;
        k++;
    }
    return x ^ v[k];
}

/* A 32-bit point as a double in (0, 1). */
static double unit(uint32_t x) { return ((double)x + 0.5) * (1.0 / 4294967296.0); }

/* --------------------------------------------------- microfacet model -- */

typedef struct vec { double x, y, z; } vec;

static vec vmake(double x, double y, double z) { vec v = {x, y, z}; return v; }
static double vdot(vec a, vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static vec vscale(vec a, double s) { return vmake(a.x * s, a.y * s, a.z * s); }
static vec vadd(vec a, vec b) { return vmake(a.x + b.x, a.y + b.y, a.z + b.z); }
static vec vnorm(vec a) { return vscale(a, 1 / sqrt(vdot(a, a))); }

/* Smith Lambda at |cosine| mu. GGX (Heitz 2014 eq. 72) as
 * (sqrt(mu^2 + a^2 (1 - mu^2)) - mu) / (2 mu) without the cancellation;
 * Beckmann (Walter et al. 2007 sec. 5.1) with c = mu / (alpha sin):
 * (exp(-c^2) / (c sqrt(pi)) - erfc(c)) / 2. Infinite at mu = 0. */
static double lambda(int ndf, double alpha, double mu)
{
    mu = fabs(mu);
    if (mu >= 1)
        return 0;
    if (!(mu > 0))
        return INFINITY;
    double s2 = 1 - mu * mu;
    if (ndf == FIT_GGX)
        return alpha * alpha * s2 / (2 * mu * (mu + sqrt(mu * mu + alpha * alpha * s2)));
    double c = mu / (alpha * sqrt(s2));
    double l = 0.5 * (exp(-c * c) / (c * sqrt(PI)) - erfc(c));
    return l > 0 ? l : 0;
}

double fit_fresnel(double c, double eta)
{
    double sin2_t = (1 - c * c) / (eta * eta);
    if (sin2_t >= 1)
        return 1;
    double ct = sqrt(1 - sin2_t);
    double rs = (c - eta * ct) / (c + eta * ct), rp = (eta * c - ct) / (eta * c + ct);
    return 0.5 * (rs * rs + rp * rp);
}

/* Heitz 2018 ("Sampling the GGX Distribution of Visible Normals", JCGT 7(4),
 * listing 1) for isotropic alpha and wo in the xz-plane. */
static vec ggx_visible_normal(double alpha, vec wo, double u1, double u2)
{
    vec vh = vnorm(vmake(alpha * wo.x, alpha * wo.y, wo.z));
    double len2 = vh.x * vh.x + vh.y * vh.y;
    vec t1 = len2 > 0 ? vscale(vmake(-vh.y, vh.x, 0), 1 / sqrt(len2)) : vmake(1, 0, 0);
    vec t2 = vmake(vh.y * t1.z - vh.z * t1.y, vh.z * t1.x - vh.x * t1.z,
                   vh.x * t1.y - vh.y * t1.x);
    double r = sqrt(u1), phi = 2 * PI * u2;
    double p1 = r * cos(phi), p2 = r * sin(phi), s = 0.5 * (1 + vh.z);
    p2 = (1 - s) * sqrt(1 - p1 * p1) + s * p2;
    double p3 = sqrt(fmax(0, 1 - p1 * p1 - p2 * p2));
    vec nh = vadd(vadd(vscale(t1, p1), vscale(t2, p2)), vscale(vh, p3));
    return vnorm(vmake(alpha * nh.x, alpha * nh.y, fmax(0, nh.z)));
}

/* The unit-width visible-slope CDF of Beckmann for stretched incidence
 * tan_t (Heitz & d'Eon 2014, sec. 4: slopes x < cot_t are visible, with
 * density exp(-x^2) (1 - x tan_t) up to a constant), unnormalised:
 *   C(x) = sqrt(pi)/2 erfc(-x) + tan_t/2 exp(-x^2);  C'(x) = exp(-x^2)(1 - x tan_t).
 * With tan_t = 0 it is the Gaussian slope CDF of the orthogonal axis. */
static double slope_cdf(double x, double tan_t, double *deriv)
{
    double g = exp(-x * x);
    *deriv = g * (1 - x * tan_t);
    return 0.5 * sqrt(PI) * erfc(-x) + 0.5 * tan_t * g;
}

/* Solve C(x) = u C(hi) on [SLOPE_LO, hi] by Newton steps safeguarded with
 * bisection, to SLOPE_TOL. C(SLOPE_LO) / C(hi) < 1e-21 is far below the
 * smallest u a 32-bit Sobol' point gives (2^-33). */
#define SLOPE_LO (-7.0)
#define SLOPE_TOL 1e-13
#define SLOPE_MAX_ITERATIONS 100
static double slope_invert(double u, double tan_t, double hi)
{
    double d, lo = SLOPE_LO, target = u * slope_cdf(hi, tan_t, &d);
    double x = 0.5 * (lo + hi);
    for (int it = 0; it < SLOPE_MAX_ITERATIONS && hi - lo > SLOPE_TOL; it++) {
        double v = slope_cdf(x, tan_t, &d) - target;
        if (v > 0)
            hi = x;
        else
            lo = x;
        double next = d > 0 ? x - v / d : lo - 1;
        if (next == x)
            break;
        x = next > lo && next < hi ? next : 0.5 * (lo + hi);
    }
    return x;
}

/* Beckmann visible normal for isotropic alpha and wo in the xz-plane
 * (Heitz & d'Eon 2014): stretch wo, draw the visible slope along it by
 * inverting its CDF and the orthogonal Gaussian slope, unstretch. */
static vec beckmann_visible_normal(double alpha, vec wo, double u1, double u2)
{
    double tan_t = alpha * wo.x / wo.z;       /* stretched incidence */
    double hi = tan_t > 1 / -SLOPE_LO ? 1 / tan_t : -SLOPE_LO;
    double sx = slope_invert(u1, tan_t, hi), sy = slope_invert(u2, 0, -SLOPE_LO);
    return vnorm(vmake(-alpha * sx, -alpha * sy, 1));
}

/* A normal with density D(m) m.z: tan^2 = a^2 u / (1 - u) (GGX, Walter et
 * al. 2007 eq. 35) or -a^2 log(1 - u) (Beckmann, eq. 28). */
static vec ndf_normal(int ndf, double alpha, double u1, double u2)
{
    double t2 = ndf == FIT_GGX ? alpha * alpha * u1 / (1 - u1) : -alpha * alpha * log1p(-u1);
    double c = 1 / sqrt(1 + t2), s = sqrt(t2) * c, phi = 2 * PI * u2;
    return vmake(s * cos(phi), s * sin(phi), c);
}

/* ------------------------------------------------------- estimator -- */

typedef struct sim_dir {
    vec wo;
    double lambda_o, g1_o;
} sim_dir;

static sim_dir make_dir(const fit_case *c, double mu)
{
    sim_dir d;
    mu = fmin(fmax(mu, FIT_MU_MIN), 1);
    d.wo = vmake(sqrt(fmax(0, 1 - mu * mu)), 0, mu);
    d.lambda_o = lambda(c->ndf, c->alpha, mu);
    d.g1_o = 1 / (1 + d.lambda_o);
    return d;
}

/* (1 - c)^5 with c clamped to [0, 1]: the edge term of Schlick's Fresnel. */
static double schlick_edge(double c)
{
    double x = 1 - fmin(fmax(c, 0), 1), x2 = x * x;
    return x2 * x2 * x;
}

/* The reflected and transmitted weights G2 F and G2 (1 - F) of facet m
 * (wo.m = cos_om > 0), before the proposal's factor, and the cosine mu_r
 * of the reflected direction. */
static void facet_energy(const fit_case *c, const sim_dir *d, vec m, double cos_om,
                         double *r, double *t, double *mu_r)
{
    double F = c->schlick ? schlick_edge(cos_om)
                          : c->eta > 0 ? fit_fresnel(fmin(cos_om, 1), c->eta) : 1;
    vec wr = vadd(vscale(m, 2 * cos_om), vscale(d->wo, -1));
    *r = *t = 0;
    *mu_r = wr.z;
    if (wr.z > 0 && F > 0)
        *r = F / (1 + d->lambda_o + lambda(c->ndf, c->alpha, wr.z));
    if (c->eta > 0 && F < 1) { /* wt = -wo/eta + (cos/eta - cos_t) m (pbrt-v4 Refract) */
        double cos_t = sqrt(fmax(0, 1 - (1 - sqr(cos_om)) / sqr(c->eta)));
        vec wt = vadd(vscale(d->wo, -1 / c->eta), vscale(m, cos_om / c->eta - cos_t));
        if (wt.z < 0)
            *t = (1 - F) / (1 + d->lambda_o + lambda(c->ndf, c->alpha, wt.z));
    }
}

/* One sample (u1, u2) of R and T for direction d, and the cosine mu_r
 * of the reflected direction (meaningful when r > 0). */
static void sample_energy(const fit_case *c, const sim_dir *d, double u1, double u2,
                          double *r, double *t, double *mu_r)
{
    int vndf = c->proposal == FIT_PROPOSAL_VNDF;
    vec m = !vndf ? ndf_normal(c->ndf, c->alpha, u1, u2)
                  : c->ndf == FIT_GGX ? ggx_visible_normal(c->alpha, d->wo, u1, u2)
                                      : beckmann_visible_normal(c->alpha, d->wo, u1, u2);
    double cos_om = vdot(d->wo, m);
    *r = *t = *mu_r = 0;
    if (!(cos_om > 0) || !(m.z > 0))
        return;
    facet_energy(c, d, m, cos_om, r, t, mu_r);
    double w = vndf ? 1 / d->g1_o : cos_om / (d->wo.z * m.z);
    *r *= w;
    *t *= w;
}

double fit_transfer_basis(int k, double mu)
{
    double x = (FIT_N_TRANSFER - 1) * sqrt(fmin(fmax(mu, 0), 1));
    return fmax(0, 1 - fabs(x - k));
}

/* Split weight w of reflected cosine mu over the two hats that overlap
 * there (the others are 0 at mu). */
static void add_to_bins(double *bin, double w, double mu)
{
    double x = (FIT_N_TRANSFER - 1) * sqrt(fmin(fmax(mu, 0), 1));
    int k = (int)x > FIT_N_TRANSFER - 2 ? FIT_N_TRANSFER - 2 : (int)x;
    bin[k] += w * (1 - (x - k));
    bin[k + 1] += w * (x - k);
}

/* One replicate: the means of R and T over n shifted points, and of the
 * transfer bins (FIT_N_TRANSFER of them) for a transfer case. */
static void replicate(const fit_case *c, const uint32_t v[SOBOL_DIMS][SOBOL_BITS],
                      uint32_t n, uint64_t seed, double *mr, double *mt, double *mbin)
{
    uint64_t h = fit_hash(seed);
    uint32_t shift[SOBOL_DIMS] = {(uint32_t)h, (uint32_t)(h >> 32), (uint32_t)fit_hash(h)};
    sim_dir fixed = make_dir(c, c->mu);
    double sr = 0, st = 0, sbin[FIT_N_TRANSFER] = {0};
    uint32_t x[SOBOL_DIMS] = {shift[0], shift[1], shift[2]}; /* point 0, shifted */
    for (uint32_t i = 0; i < n; i++) {
        double r, t, mu_r;
        if (c->average) { /* mu with density 2 mu: sqrt of a uniform number */
            sim_dir d = make_dir(c, sqrt(unit(x[2])));
            sample_energy(c, &d, unit(x[0]), unit(x[1]), &r, &t, &mu_r);
        } else {
            sample_energy(c, &fixed, unit(x[0]), unit(x[1]), &r, &t, &mu_r);
        }
        sr += r;
        st += t;
        if (c->transfer && r > 0)
            add_to_bins(sbin, r, mu_r);
        for (int d = 0; d < SOBOL_DIMS; d++)
            x[d] = sobol_next(v[d], x[d], i);
    }
    *mr = sr / n;
    *mt = st / n;
    for (int k = 0; k < FIT_N_TRANSFER; k++)
        mbin[k] = sbin[k] / n;
}

static fit_value mean_se(const double *x, int n)
{
    double s = 0, s2 = 0;
    for (int i = 0; i < n; i++)
        s += x[i];
    fit_value v = {s / n, 0};
    for (int i = 0; i < n; i++)
        s2 += sqr(x[i] - v.mean);
    v.se = sqrt(s2 / ((double)(n - 1) * n));
    return v;
}

#define FIT_MAX_REPLICATES 64

void fit_simulate(const fit_case *c, int log2_n, int replicates, uint64_t seed,
                  fit_result *out)
{
    uint32_t v[SOBOL_DIMS][SOBOL_BITS];
    double r[FIT_MAX_REPLICATES], t[FIT_MAX_REPLICATES], e[FIT_MAX_REPLICATES];
    double bin[FIT_N_TRANSFER][FIT_MAX_REPLICATES], one[FIT_N_TRANSFER];
    int reps = replicates < 2 ? 2 : (replicates > FIT_MAX_REPLICATES ? FIT_MAX_REPLICATES
                                                                     : replicates);
    uint32_t n = 1u << (log2_n < 1 ? 1 : (log2_n > 30 ? 30 : log2_n));
    sobol_directions(v);
    for (int k = 0; k < reps; k++) {
        replicate(c, (const uint32_t(*)[SOBOL_BITS])v, n, fit_hash(seed + (uint64_t)k), &r[k],
                  &t[k], one);
        e[k] = r[k] + t[k];
        for (int b = 0; b < FIT_N_TRANSFER; b++)
            bin[b][k] = one[b];
    }
    out->R = mean_se(r, reps);
    out->T = mean_se(t, reps);
    out->E = mean_se(e, reps);
    for (int b = 0; b < FIT_N_TRANSFER; b++)
        out->bin[b] = mean_se(bin[b], reps);
}
