/*
 * layering.c - the layer attenuation of the energy compensation (lobe.h,
 * "layer attenuation"; course notes sec. 3.3; REFERENCES.md sec. 4).
 *
 * The energies come from the fitted tables through specular_energy; the
 * forms are reciprocal by construction. What the attenuation gets right and
 * where it falls short is measured against the position-free Monte Carlo
 * stack of tests/reference (tests/fits and tools/study chart 2).
 */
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

/* (1 - K) / (1 - rho K), in (0, 1] for rho in [0, 1). */
static float darkening(float k, float rho)
{
    float d = 1 - clampf(rho, 0, 1) * k;
    return d > 0 ? (1 - k) / d : 1;
}

/* The coat darkening per channel for K = k (layer_join). */
static rgb darkening_rgb(float k, const rgb *albedo)
{
    if (is_gray(*albedo)) /* a grey lobe (a grey specular): one division */
        return rgb_gray(darkening(k, albedo->g));
    return rgb_make(darkening(k, albedo->r), darkening(k, albedo->g), darkening(k, albedo->b));
}

void layer_half_at(const specular_state *s, rgb out, float mu, float beta, const rgb *G,
                   int darken, layer_half *h)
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
    if (darken && s->k_rough > 0)
        h->k = sqrtf(clampf((1 - b) * (1 - rgb_luminance(out)) + b * s->k_rough, 0, 1));
}

rgb layer_join(const specular_state *s, rgb out_o, rgb out_i, int both_top, const layer_half *o,
               const layer_half *i, const rgb *albedo)
{
    rgb a;
    if (both_top) {
        a = rgb_mul(o->h, i->h);
        if (albedo && s->k_rough > 0)
            a = rgb_mul(a, darkening_rgb(o->k * i->k, albedo));
    } else {
        a = rgb_mul(out_o, out_i); /* the one above; 1 for the other */
    }
    float c = s->atten;
    return rgb_make(sanitize_nonneg(1 - c + c * a.r), sanitize_nonneg(1 - c + c * a.g),
                    sanitize_nonneg(1 - c + c * a.b));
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

/* Phi_k(mu) of the slice for k = 0 .. K - 1 (bilinear in alpha and mu). */
static void transfer_at(const transfer_slice *ts, float mu, float phi[ENERGY_N_TRANSFER])
{
    int i;
    float tm = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i);
    const int K = ENERGY_N_TRANSFER;
    const float *a0 = ts->lo + i * K, *a1 = a0 + K, *b0 = ts->hi + i * K, *b1 = b0 + K;
    float w00 = (1 - ts->t) * (1 - tm), w01 = (1 - ts->t) * tm, w10 = ts->t * (1 - tm),
          w11 = ts->t * tm;
    for (int k = 0; k < K; k++) {
        float v = w00 * a0[k] + w01 * a1[k] + w10 * b0[k] + w11 * b1[k];
        phi[k] = v > 0 ? v : 0;
    }
}

/* One channel of layer_solve_scaling: g_n (P g)_n = c_n, from g = c /
 * sqrt(P c), by the damped fixed point g <- (g + c / (P g)) / 2. With 16
 * nodes, three steps leave the white-coat results of
 * tests/reference/test_layering.c within 1.1e-3 of the converged solve (24
 * steps: worst -0.36 % instead of -0.47 %, one case then +0.29 %); each costs an
 * ENERGY_N_TRANSFER^2 product, and the solve is most of the setup of a
 * coated glossy lobe. */
static void solve_channel(const float P[ENERGY_N_TRANSFER][ENERGY_N_TRANSFER], const float *c,
                          float *g)
{
    const int K = ENERGY_N_TRANSFER;
    /* start from c / sqrt(P c): the solution when T = P c varies slowly over
     * the lobe, which is close already (see layer_factor's T form) */
    for (int n = 0; n < K; n++) {
        float pc = 0;
        for (int k = 0; k < K; k++) pc += P[n][k] * clampf(c[k], 0, 1);
        g[n] = pc > 0 ? clampf(c[n], 0, 1) / sqrtf(pc) : sqrtf(clampf(c[n], 0, 1));
    }
    for (int it = 0; it < LAYER_SCALING_ITERATIONS; it++) {
        float next[ENERGY_N_TRANSFER];
        for (int n = 0; n < K; n++) {
            float pg = 0;
            for (int k = 0; k < K; k++) pg += P[n][k] * g[k];
            next[n] = pg > 0 ? 0.5f * (g[n] + clampf(c[n], 0, 1) / pg) : g[n];
        }
        for (int n = 0; n < K; n++) g[n] = clampf(next[n], 0, LAYER_SCALING_MAX);
    }
}

void layer_solve_scaling(const transfer_slice *ts, const rgb *c, rgb *g)
{
    const int K = ENERGY_N_TRANSFER;
    float P[ENERGY_N_TRANSFER][ENERGY_N_TRANSFER], cr[ENERGY_N_TRANSFER], gr[ENERGY_N_TRANSFER];
    int gray = 1;
    for (int n = 0; n < K; n++) {
        transfer_at(ts, layer_transfer_node_mu(n), P[n]);
        gray &= c[n].r == c[n].g && c[n].g == c[n].b;
    }
    for (int ch = 0; ch < (gray ? 1 : 3); ch++) {
        for (int n = 0; n < K; n++) cr[n] = ch == 0 ? c[n].r : (ch == 1 ? c[n].g : c[n].b);
        solve_channel(P, cr, gr);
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
