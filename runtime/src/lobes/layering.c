/*
 * layering.c - the layer attenuation of the energy compensation (lobe.h,
 * "layer attenuation"; course notes sec. 3.3; REFERENCES.md sec. 4).
 *
 * The energies come from the fitted tables through specular_energy; the
 * forms are reciprocal by construction. What the attenuation gets right and
 * where it falls short is measured against the position-free Monte Carlo
 * stack of tests/reference (tests/fits and tools/study chart 2).
 */
#include <string.h>

#include "energy.h"

static float layer_beta_mu(float beta, float mu);

int layer_covers(int layer, int lobe)
{
    if (lobe == layer)
        return 0;
    switch (lobe) {
    case MTL_LOBE_DIFFUSE:
    case MTL_LOBE_BACK_DIFFUSE:
    case MTL_LOBE_FUZZ:
    case MTL_LOBE_SUBSURFACE:
    case MTL_LOBE_SINGLE_SCATTER:
    case MTL_LOBE_GLASS:
        return 1;
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_IRIDESCENCE:
        return layer == MTL_LOBE_CLEARCOAT;
    default:
        return 0;
    }
}

/* (1 - E) / sqrt(T) for one channel, T = (1 - beta) (1 - E) + beta (1 -
 * Eavg): one direction's half of the beta-law form; 0 when T is below
 * ENERGY_MIN_ONE_MINUS_EAVG (the layer reflects everything). */
static float spread_half(float out, float eavg, float beta)
{
    float t = (1 - beta) * out + beta * (1 - eavg);
    return t >= ENERGY_MIN_ONE_MINUS_EAVG ? out / sqrtf(t) : 0;
}

/* Steps of the scaling solve (solve_channel) and the largest g kept (g ~
 * sqrt(1 - E) <= 1, above 1 only where the lobe sends energy towards
 * grazing). */
#define LAYER_SCALING_ITERATIONS 3
#define LAYER_SCALING_MAX 4.0f

static int is_gray(rgb c) { return c.r == c.g && c.g == c.b; }

void layer_half_at(const specular_state *s, rgb out, float mu, float beta, const rgb *G,
                   int darken, float trap, layer_half *h)
{
    h->k = 0;
    if (!(beta >= 0)) {
        h->h = rgb_gray(1);
        return;
    }
    float b = layer_beta_mu(beta, mu);
    if (G)
        h->h = *G; /* the solved scaling g(mu) */
    else if (is_gray(out) && is_gray(s->energy_avg)) /* a grey coat: the spread once */
        h->h = rgb_gray(spread_half(out.g, s->energy_avg.g, b));
    else
        h->h = rgb_make(spread_half(out.r, s->energy_avg.r, b),
                        spread_half(out.g, s->energy_avg.g, b),
                        spread_half(out.b, s->energy_avg.b, b));
    if (darken && s->k_rough > 0) {
        if (trap >= 0) /* the trapped light's form (layer_trap_row): negative */
            h->k = -sqrtf(clampf(trap, 0, 1));
        else
            h->k = sqrtf(clampf((1 - b) * (1 - rgb_luminance(out)) + b * s->k_rough, 0, 1));
    }
}

void layer_under_coat(const specular_state *coat, specular_state *lobe)
{
    if (!(coat->coat_eta > 1)) return;
    lobe->under_coat = coat->coat_strength * clampf(coat->atten, 0, 1);
    lobe->under_coat_inv_eta2 = 1 / (coat->coat_eta * coat->coat_eta);
}

/* How much of the Kulla-Conty lobe the specular-family `lobe` of ndf and
 * width alpha carries (specularEnergyCompensation, in [0, 1]): its ms colour
 * over Favg^2 Eavg / (1 - Favg (1 - Eavg)) of its average Fresnel favg. A
 * lobe too glossy to have one (1 - Eavg below ENERGY_MIN_ONE_MINUS_EAVG) is
 * the same with and without: 1, the table with the coat's roughness. */
static float base_ms_strength(const specular_state *lobe, int ndf, float alpha, rgb favg)
{
    float eavg = energy_ms_Eavg(ndf, alpha);
    if (!(1 - eavg >= ENERGY_MIN_ONE_MINUS_EAVG)) return 1;
    if (!(lobe->ms_norm > 0)) return 0;
    float full = rgb_luminance(rgb_make(energy_kc_fresnel_factor(favg.r, eavg),
                                        energy_kc_fresnel_factor(favg.g, eavg),
                                        energy_kc_fresnel_factor(favg.b, eavg)));
    return full > 0 ? clampf(lobe->ms_lum / full, 0, 1) : 0;
}

/* Cosine-weighted mean 2 int f mu dmu of a row at the ENERGY_N_MU nodes
 * (mu = t^2: 4 int f t^3 dt, trapezoidal in t). */
static double row_mean(const double *f)
{
    double s = 0, w = 0;
    for (int i = 1; i < ENERGY_N_MU; i++) { /* node 0 has weight 0 */
        double c = (double)i * i * i * (i == ENERGY_N_MU - 1 ? 0.5 : 1);
        s += c * f[i], w += c;
    }
    return s / w;
}

void layer_trap_row(const specular_state *coat, const specular_state *lobe, const microfacet *m,
                    const transfer_slice *ts, const rgb *c, const rgb *g, float *row, rgb *albedo)
{
    const float eta = coat->coat_eta, w = coat->coat_strength;
    const float alpha = sqrtf(m->alpha_x * m->alpha_y);
    const float coat_alpha = coat->is_delta ? 0 : sqrtf(coat->mf.alpha_x * coat->mf.alpha_y);
    const float ms = base_ms_strength(lobe, m->ndf, alpha, *albedo);
    const double rho = ENERGY_TRAP_RHO;
    float d_ss[ENERGY_N_MU], d_ms[ENERGY_N_MU], k_ms[ENERGY_N_MU], k_row[ENERGY_N_MU];
    double D[ENERGY_N_MU], K1[ENERGY_N_MU];
    energy_trap_ms_rows(m->ndf, alpha, eta, coat_alpha, d_ms, k_ms);
    if (ms < 1) energy_trap_row(m->ndf, alpha, eta, d_ss);
    for (int i = 0; i < ENERGY_N_MU; i++) {
        D[i] = d_ms[i], K1[i] = k_ms[i];
        if (ms < 1) { /* the single-scattering table (smooth coat) has one return
                         probability, K1 = K2 = K */
            double k_ss = (1 - d_ss[i]) / (1 - rho * d_ss[i]);
            D[i] = ms * d_ms[i] + (1 - ms) * d_ss[i];
            K1[i] = ms * k_ms[i] + (1 - ms) * k_ss;
        }
        k_row[i] = w * clampf((float)K1[i], 0, 1);
    }
    /* The first return, reciprocal and exact at the transfer nodes: the
     * darkening 1 - u(mu_o) u(mu_i) b takes from the lobe (scaled by g, g_n
     * (P g)_n = c_n) at node n the energy b c_n K1(mu_n) when u_n g_n (P (g
     * u))_n = c_n K1(mu_n): the scaling solve for v = g u with c K1. Grey:
     * K1 is, and a coloured coat's c and g are taken by their luminance. */
    rgb ck[ENERGY_N_TRANSFER], v[ENERGY_N_TRANSFER];
    float kn[ENERGY_N_TRANSFER];
    for (int n = 0; n < ENERGY_N_TRANSFER; n++) {
        kn[n] = energy_trap_at(k_row, layer_transfer_node_mu(n));
        ck[n] = rgb_gray(rgb_luminance(c[n]) * kn[n]);
    }
    layer_solve_scaling(ts, ck, v);
    float u[ENERGY_N_TRANSFER];
    for (int n = 0; n < ENERGY_N_TRANSFER; n++) {
        float gn = rgb_luminance(g[n]);
        u[n] = gn > 1e-6f ? v[n].g / gn : sqrtf(clampf(kn[n], 0, 1));
    }
    for (int i = 0; i < ENERGY_N_MU; i++) { /* node i is at sqrt(mu) = i / (ENERGY_N_MU - 1) */
        float x = (float)i * (ENERGY_N_TRANSFER - 1) / (ENERGY_N_MU - 1);
        int j = (int)x;
        j = j > ENERGY_N_TRANSFER - 2 ? ENERGY_N_TRANSFER - 2 : j;
        float t = x - (float)j, un = u[j] + t * (u[j + 1] - u[j]);
        row[i] = clampf(un * un, 0, 1); /* layer_half_at takes its square root */
    }
    /* K2 of the later bounces, one value for the lobe: from the means,
     * D = 1 - K1 + K1 rho x with x = (1 - K2) / (1 - rho K2) */
    double d = row_mean(D), k1 = row_mean(K1), k2 = 0;
    if (k1 > 1e-4) {
        double x = (d - 1 + k1) / (k1 * rho);
        x = x < 0 ? 0 : (x > 1 ? 1 : x);
        k2 = (1 - x) / (1 - rho * x);
    }
    k2 = w * (k2 < 0 ? 0 : (k2 > 1 ? 1 : k2));
    /* b = (1 - rho) / (1 - rho K2) per channel: the darkening is 1 - k b */
    const float *in = &albedo->r;
    float b[3];
    for (int ch = 0; ch < 3; ch++) {
        double r = clampf(in[ch], 0, 1), den = 1 - r * k2;
        b[ch] = den > 0 ? (float)((1 - r) / den) : 0;
    }
    *albedo = rgb_make(b[0], b[1], b[2]);
}

float layer_beta(float alpha)
{
    return clampf_nan(alpha, 0, 1, 1);
}

/* The spread at a direction of cosine mu: beta / sqrt(mu), at most 1. A
 * glossy lobe seen from near grazing scatters over a wider range of
 * cosines (part of it is shadowed or leaves toward the normal), so it
 * averages 1 - E more widely there. This law (alpha / sqrt(mu)) was the
 * best of the power laws alpha^p mu^-q measured against white coats over
 * white conductors (tests/reference/test_layering.c "white") before those
 * lobes got the solved scaling; it is a fit, not exact. It is still what
 * glass and the coat darkening use; delta lobes have beta 0 (exact). */
static float layer_beta_mu(float beta, float mu)
{
    if (beta >= 1) return 1;
    float b = beta / sqrtf(mu > 1e-4f ? mu : 1e-4f); /* fmaxf, NaN -> 1e-4, without the libm call */
    return b < 1 ? b : 1;
}

/* ---------------------------------------------------------- transfer -- */

transfer_slice layer_transfer_slice(int ndf, float alpha)
{
    int j;
    float t = energy_cell(energy_alpha_coord(alpha), ENERGY_N_ALPHA, &j);
    int n = ndf == MTL_NDF_BECKMANN ? MTL_NDF_BECKMANN : MTL_NDF_GGX;
    transfer_slice ts = {&energy_transfer_table[n][j][0][0], &energy_transfer_table[n][j + 1][0][0],
                         t};
    return ts;
}

float layer_transfer_node_mu(int k)
{
    float t = (float)k / (ENERGY_N_TRANSFER - 1);
    return t * t;
}

/* Phi_k(mu) of the slice for k = 0 .. K - 1 (bilinear in alpha and mu),
 * negative values set to 0 (vectorised as transfer_apply is, the same bits). */
static void transfer_at(const transfer_slice *ts, float mu, float phi[ENERGY_N_TRANSFER])
{
    int i;
    float tm = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i);
    const int K = ENERGY_N_TRANSFER;
    const float *a0 = ts->lo + i * K, *a1 = a0 + K, *b0 = ts->hi + i * K, *b1 = b0 + K;
    float w00 = (1 - ts->t) * (1 - tm), w01 = (1 - ts->t) * tm, w10 = ts->t * (1 - tm),
          w11 = ts->t * tm;
#if defined(__GNUC__) && ENERGY_N_TRANSFER == 16
    typedef float v4 __attribute__((vector_size(16)));
    typedef int v4i __attribute__((vector_size(16)));
    const v4 zero = {0, 0, 0, 0};
    for (int k = 0; k < K; k += 4) {
        v4 x0, x1, y0, y1;
        memcpy(&x0, a0 + k, sizeof x0);
        memcpy(&x1, a1 + k, sizeof x1);
        memcpy(&y0, b0 + k, sizeof y0);
        memcpy(&y1, b1 + k, sizeof y1);
        v4 v = w00 * x0 + w01 * x1 + w10 * y0 + w11 * y1;
        v4i keep = v > zero;
        v = (v4)(keep & (v4i)v);
        memcpy(phi + k, &v, sizeof v);
    }
#else
    for (int k = 0; k < K; k++) {
        float v = w00 * a0[k] + w01 * a1[k] + w10 * b0[k] + w11 * b1[k];
        phi[k] = v > 0 ? v : 0;
    }
#endif
}

/* y = P x for the transposed matrix PT[k][n] = P[n][k]: the sum over k for
 * each n in the order k = 0, 1, ..., with n across the lanes of four
 * 4-float vectors (GCC and Clang vector extensions; plain loops elsewhere,
 * with the same operations in the same order, so the same bits). */
#if defined(__GNUC__) && ENERGY_N_TRANSFER == 16
typedef float layer_v4 __attribute__((vector_size(16)));
static inline void transfer_apply(const float PT[ENERGY_N_TRANSFER][ENERGY_N_TRANSFER],
                                  const float *x, float *y)
{
    layer_v4 a0 = {0, 0, 0, 0}, a1 = a0, a2 = a0, a3 = a0;
    for (int k = 0; k < ENERGY_N_TRANSFER; k++) {
        layer_v4 r0, r1, r2, r3, xk = {x[k], x[k], x[k], x[k]};
        memcpy(&r0, &PT[k][0], sizeof r0);
        memcpy(&r1, &PT[k][4], sizeof r1);
        memcpy(&r2, &PT[k][8], sizeof r2);
        memcpy(&r3, &PT[k][12], sizeof r3);
        a0 += r0 * xk, a1 += r1 * xk, a2 += r2 * xk, a3 += r3 * xk;
    }
    memcpy(y, &a0, sizeof a0);
    memcpy(y + 4, &a1, sizeof a1);
    memcpy(y + 8, &a2, sizeof a2);
    memcpy(y + 12, &a3, sizeof a3);
}
#else
static inline void transfer_apply(const float PT[ENERGY_N_TRANSFER][ENERGY_N_TRANSFER],
                                  const float *x, float *y)
{
    float acc[ENERGY_N_TRANSFER] = {0};
    for (int k = 0; k < ENERGY_N_TRANSFER; k++)
        for (int n = 0; n < ENERGY_N_TRANSFER; n++) acc[n] += PT[k][n] * x[k];
    for (int n = 0; n < ENERGY_N_TRANSFER; n++) y[n] = acc[n];
}
#endif

/* One channel of layer_solve_scaling: g_n (P g)_n = c_n, from g = c /
 * sqrt(P c), by the damped fixed point g <- (g + c / (P g)) / 2. With 16
 * nodes, three steps leave the white-coat results of
 * tests/reference/test_layering.c within 1.1e-3 of the converged solve (24
 * steps: worst -0.36 % instead of -0.47 %, one case then +0.29 %); each costs an
 * ENERGY_N_TRANSFER^2 product, and the solve is most of the setup of a
 * coated glossy lobe. PT is P transposed (transfer_apply). */
static void solve_channel(const float PT[ENERGY_N_TRANSFER][ENERGY_N_TRANSFER], const float *c,
                          float *g)
{
    const int K = ENERGY_N_TRANSFER;
    float cc[ENERGY_N_TRANSFER], pg[ENERGY_N_TRANSFER];
    for (int n = 0; n < K; n++) cc[n] = clampf(c[n], 0, 1);
    /* start from c / sqrt(P c): the solution when T = P c varies slowly over
     * the lobe, which is close already (see layer_half_at's T form) */
    transfer_apply(PT, cc, pg);
    for (int n = 0; n < K; n++) g[n] = pg[n] > 0 ? cc[n] / sqrtf(pg[n]) : sqrtf(cc[n]);
    for (int it = 0; it < LAYER_SCALING_ITERATIONS; it++) {
        transfer_apply(PT, g, pg);
        for (int n = 0; n < K; n++) {
            float next = pg[n] > 0 ? 0.5f * (g[n] + cc[n] / pg[n]) : g[n];
            g[n] = clampf(next, 0, LAYER_SCALING_MAX);
        }
    }
}

void layer_solve_scaling(const transfer_slice *ts, const rgb *c, rgb *g)
{
    const int K = ENERGY_N_TRANSFER;
    float P[ENERGY_N_TRANSFER], PT[ENERGY_N_TRANSFER][ENERGY_N_TRANSFER];
    float cr[ENERGY_N_TRANSFER], gr[ENERGY_N_TRANSFER];
    int gray = 1;
    for (int n = 0; n < K; n++) {
        transfer_at(ts, layer_transfer_node_mu(n), P);
        for (int k = 0; k < K; k++) PT[k][n] = P[k];
        gray &= c[n].r == c[n].g && c[n].g == c[n].b;
    }
    for (int ch = 0; ch < (gray ? 1 : 3); ch++) {
        for (int n = 0; n < K; n++) cr[n] = ch == 0 ? c[n].r : (ch == 1 ? c[n].g : c[n].b);
        solve_channel(PT, cr, gr);
        for (int n = 0; n < K; n++) {
            if (gray) g[n] = rgb_gray(gr[n]);
            else if (ch == 0) g[n].r = gr[n];
            else if (ch == 1) g[n].g = gr[n];
            else g[n].b = gr[n];
        }
    }
}

rgb layer_scaling_at(const rgb *g, float mu)
{
    float x = sqrtf(clampf_nan(mu, 0, 1, 0)) * (ENERGY_N_TRANSFER - 1);
    int j = (int)x;
    j = j > ENERGY_N_TRANSFER - 2 ? ENERGY_N_TRANSFER - 2 : j;
    float t = x - (float)j;
    return rgb_add(rgb_scale(g[j], 1 - t), rgb_scale(g[j + 1], t));
}
