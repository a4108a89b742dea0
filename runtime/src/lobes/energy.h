/*
 * runtime/src/lobes/energy.h - energy-compensation fits (issue 5): tabulated
 * directional albedos of the microfacet lobes, their hemispherical averages,
 * and the Kulla-Conty helpers built on them (REFERENCES.md sec. 4 and 5).
 *
 * The tables are simulated and written by tools/fit (mtl_fit) into
 * energy_tables.c; tools/fit/README.md gives the models, the measured fit
 * errors and the command that regenerates them. The model of every table is
 * exactly the runtime's: alpha = r^2, GGX or Beckmann, isotropic,
 * height-correlated Smith G2 = 1 / (1 + L(wo) + L(wi)) for reflection and
 * transmission alike (microfacet.c), single scattering.
 *
 *   E_ms(ndf, mu, alpha)        albedo of f = D G2 / (4 mu_o mu_i), F = 1
 *   coat R(ndf, mu, alpha, eta) albedo of the reflection of a rough
 *                               dielectric (exact Fresnel F(wo.m), glass.c)
 *   coat T(ndf, mu, alpha, eta) energy it transmits (Walter 2007 eq. 21 in
 *                               importance form, no 1/eta'^2: an energy
 *                               fraction in [0, 1])
 *   dielectric E(mu, alpha, eta) = R + T of the GGX interface (glass.c);
 *                               eta < 1 is the same interface seen from the
 *                               dense side, with TIR.
 * Averages: Eavg = 2 int_0^1 E(mu) mu dmu, computed from the interpolated
 * table itself, so that the Kulla-Conty lobe of energy_ms_lobe integrates to
 * exactly 1 - E(mu_o) against the table (tests/fits).
 *
 * Grids (node j of n at t = j / (n - 1), bilinear or trilinear in t, clamped
 * at the ends): mu by t = sqrt(mu) (E changes fastest near grazing, in a
 * boundary layer of width ~ alpha), alpha by t = sqrt(alpha) = r (the
 * artist's roughness, uniform in perceived sharpness; alpha < MTL_DELTA_ALPHA
 * is the first cell, whose r = 0 node is the smooth limit), and eta by
 * t = sqrt((eta - 1) / 2) over [ENERGY_ETA_MIN, ENERGY_ETA_MAX] (PxrSurface
 * clearcoat and glass IORs; larger IORs clamp to 3): near eta = 1 the
 * Fresnel rise at grazing and the TIR edge move with sqrt(eta^2 - 1), so
 * the nodes crowd there (1, 1.009, 1.036, 1.08, ...).
 *
 * All functions are pure, allocation-free and thread-safe; any input,
 * NaN and Inf included, gives a finite result in the range stated.
 */
#ifndef MTL_ENERGY_H
#define MTL_ENERGY_H

#include "lobe.h"

/* Table sizes: 32 x 32 in (mu, alpha), 16 IOR nodes; the interpolation
 * errors they give are measured in tools/fit/README.md. */
#define ENERGY_N_MU 32
#define ENERGY_N_ALPHA 32
#define ENERGY_N_ETA 16
/* IOR range of the dielectric tables (relative IOR, dense over rare side):
 * 1 is index-matched, 3 exceeds every PxrSurface clearcoat IOR (schema
 * default 1.5) and common glasses; outside it the lookup clamps. */
#define ENERGY_ETA_MIN 1.0f
#define ENERGY_ETA_MAX 3.0f
/* 1 - Eavg below this leaves the Kulla-Conty lobe 0/0 (REFERENCES.md 5.3,
 * MoonRay's isZero(divisor)): the lobe is 0 there. */
#define ENERGY_MIN_ONE_MINUS_EAVG 1e-6f

/* The committed tables (energy_tables.c, generated). Index order is
 * [ndf][eta][alpha][mu], ndf = MTL_NDF_BECKMANN (0) or MTL_NDF_GGX (1). */
extern const float energy_ms_E_table[2][ENERGY_N_ALPHA][ENERGY_N_MU];
extern const float energy_ms_Eavg_table[2][ENERGY_N_ALPHA];
extern const float energy_coat_R_table[2][ENERGY_N_ETA][ENERGY_N_ALPHA][ENERGY_N_MU];
extern const float energy_coat_T_table[2][ENERGY_N_ETA][ENERGY_N_ALPHA][ENERGY_N_MU];
extern const float energy_coat_Ravg_table[2][ENERGY_N_ETA][ENERGY_N_ALPHA];
extern const float energy_coat_Tavg_table[2][ENERGY_N_ETA][ENERGY_N_ALPHA];
/* GGX dielectric seen from the dense side (relative IOR 1 / eta). */
extern const float energy_inside_E_table[ENERGY_N_ETA][ENERGY_N_ALPHA][ENERGY_N_MU];
extern const float energy_inside_Eavg_table[ENERGY_N_ETA][ENERGY_N_ALPHA];
/* Layer transfer of the F = 1 lobe with full Kulla-Conty compensation,
 * f_comp = D G2 / (4 mu_o mu_i) + (1 - E(mu_o)) (1 - E(mu_i)) / (pi (1 - Eavg))
 * (E, Eavg: energy_ms_E_table and energy_ms_Eavg_table of the same ndf and
 * alpha), projected on K = ENERGY_N_TRANSFER hats in t = sqrt(mu),
 * phi_k(mu) = max(0, 1 - |(K - 1) sqrt(mu) - k|), k = 0 .. K - 1, which
 * sum to 1:
 *   [ndf][alpha][mu_o][k] = int f_comp(wo, wi) phi_k(mu_i) mu_i dw_i,
 * the energy leaving towards cosines near t_k = k / (K - 1). Sums to 1 over
 * k within the E table's error; alpha and mu_o on the grids above. The one
 * definition of the hat count: tools/fit (FIT_N_TRANSFER) takes it from here. */
#define ENERGY_N_TRANSFER 16
extern const float energy_transfer_table[2][ENERGY_N_ALPHA][ENERGY_N_MU][ENERGY_N_TRANSFER];
/* Schlick edge albedo: [ndf][alpha][mu] = directional albedo of
 * f = (1 - wo.m)^5 D G2 / (4 mu_o mu_i) (m the half vector, wo.m clamped to
 * [0, 1]; single scattering): an artistic Fresnel face + (edge - face)
 * (1 - c)^5 has albedo face E_ms + (edge - face) schlick_E (exact by
 * linearity in F). The alpha = 0 row is the mirror's (1 - mu)^5. Eavg =
 * 2 int schlick_E mu dmu of the interpolated row, as energy_ms_Eavg_table.
 * Grids as above. */
extern const float energy_schlick_E_table[2][ENERGY_N_ALPHA][ENERGY_N_MU];
extern const float energy_schlick_Eavg_table[2][ENERGY_N_ALPHA];

/* The lowest IOR of real coats and glasses (water 1.33, fluoride glasses
 * ~1.4): the "typical" error figure leaves out the cells between 1 and
 * this, where the Fresnel rise at grazing is steepest. */
#define ENERGY_TYPICAL_ETA 1.2f

/* Fit error of one table against its own simulation at points not used to
 * build it, as tools/fit measured it (absolute albedo units). */
typedef struct energy_fit_stat {
    const char *name;   /* "ms_E_ggx", "coat_R_beckmann", ... */
    float worst;        /* largest |table - simulation| */
    float rms;          /* root mean square of the same */
    float worst_mu01;   /* largest over mu >= 0.1 */
    float worst_typical;/* largest over mu >= 0.1 and eta >= ENERGY_TYPICAL_ETA */
    float sim_stderr;   /* largest standard error of the simulated nodes */
} energy_fit_stat;
extern const energy_fit_stat energy_fit_stats[];
extern const int energy_fit_stat_count;

/* Light a dielectric coat traps over a glossy base (energy_trap_table.c,
 * made by tools/fit/mtl_fit_trap; the model in tools/fit/trap.h):
 * [ndf][eta][alpha][mu] = D, the factor by which the bounces after the
 * first darken a single-scattering base of width alpha and albedo
 * ENERGY_TRAP_RHO per bounce beneath a smooth coat of IOR eta, lit at
 * cosine mu outside. From it K = (1 - D) / (1 - rho D) makes the coat
 * darkening (1 - K) / (1 - rho K) exact at rho = ENERGY_TRAP_RHO and at
 * rho = 1. Light refracted to near the critical angle is mostly turned
 * back by the coat's underside, so K grows towards grazing (0.17 at mu = 1,
 * 0.58 at mu = 0.4 for a GGX base of alpha 0.09 under eta 1.5). eta = 1
 * traps nothing (D = 1); alpha = 0 is the mirror's, K = F(mu'). Grids as
 * above. */
#define ENERGY_TRAP_RHO 0.9
extern const float energy_trap_table[2][ENERGY_N_ETA][ENERGY_N_ALPHA][ENERGY_N_MU];
extern const energy_fit_stat energy_trap_stats[2];

/* The same light over the base the runtime has with specularEnergyCompensation
 * 1 (single scattering plus its Kulla-Conty lobe, whose colour for a Fresnel
 * rho is rho^2 Eavg / (1 - rho (1 - Eavg))) beneath a ROUGH coat
 * (energy_trap_ms_table.c, mtl_fit_trap --table ms; tools/fit/trap.h):
 * [ndf][coat][eta][alpha][mu], coat the GGX width of the coat on
 * ENERGY_N_TRAP_COAT nodes uniform in its roughness r = sqrt(coat alpha) from
 * 0 to ENERGY_TRAP_COAT_R_MAX (rougher coats clamp to the last node).
 *   energy_trap_ms_D:  D at rho = ENERGY_TRAP_RHO, as energy_trap_table;
 *   energy_trap_ms_K1: K1, the share of the light that the first bounce
 *     sends back down (1 - what escapes after it / what escapes in all, with
 *     albedo 1). The darkening 1 - K1 + K1 rho (1 - K2) / (1 - rho K2)
 *     takes K1 from here and K2 from D (layer_trap_row): it is exact at rho
 *     = 0 (only the first bounce escapes), at ENERGY_TRAP_RHO and at 1.
 * Stats: D beckmann, D ggx, K1 beckmann, K1 ggx (table order, MTL_NDF_*). */
#define ENERGY_N_TRAP_COAT 4
#define ENERGY_TRAP_COAT_R_MAX 0.6f
extern const float energy_trap_ms_D[2][ENERGY_N_TRAP_COAT][ENERGY_N_ETA][ENERGY_N_ALPHA]
                                   [ENERGY_N_MU];
extern const float energy_trap_ms_K1[2][ENERGY_N_TRAP_COAT][ENERGY_N_ETA][ENERGY_N_ALPHA]
                                    [ENERGY_N_MU];
extern const energy_fit_stat energy_trap_ms_stats[4];


/* -------------------------------------------------- grid coordinates -- */
/* Shared by the lookups and tools/fit (which simulates at the nodes). Each
 * maps a value to the continuous node coordinate in [0, n - 1]; NaN maps
 * to 0. */

static inline float energy_mu_coord(float mu)
{
    return sqrtf(clampf_nan(mu, 0, 1, 0)) * (ENERGY_N_MU - 1);
}
static inline float energy_alpha_coord(float alpha)
{
    return sqrtf(clampf_nan(alpha, 0, 1, 0)) * (ENERGY_N_ALPHA - 1);
}
static inline float energy_eta_coord(float eta)
{
    float e = clampf_nan(eta, ENERGY_ETA_MIN, ENERGY_ETA_MAX, ENERGY_ETA_MIN);
    return sqrtf((e - ENERGY_ETA_MIN) / (ENERGY_ETA_MAX - ENERGY_ETA_MIN)) * (ENERGY_N_ETA - 1);
}
/* The coat axis of energy_trap_ms_*: r = sqrt(coat alpha) over [0,
 * ENERGY_TRAP_COAT_R_MAX], clamped. */
static inline float energy_trap_coat_coord(float coat_alpha)
{
    float r = sqrtf(clampf_nan(coat_alpha, 0, 1, 0)) * (1 / ENERGY_TRAP_COAT_R_MAX);
    return (r < 1 ? r : 1) * (ENERGY_N_TRAP_COAT - 1);
}
static inline double energy_trap_coat_node(int j)
{
    double r = (double)ENERGY_TRAP_COAT_R_MAX * j / (ENERGY_N_TRAP_COAT - 1);
    return r * r;
}
/* The values at node j (the inverses of the maps above). */
static inline double energy_mu_node(int j)
{
    double t = (double)j / (ENERGY_N_MU - 1);
    return t * t;
}
static inline double energy_alpha_node(int j)
{
    double t = (double)j / (ENERGY_N_ALPHA - 1);
    return t * t;
}
static inline double energy_eta_node(int j)
{
    double t = (double)j / (ENERGY_N_ETA - 1);
    return ENERGY_ETA_MIN + (double)(ENERGY_ETA_MAX - ENERGY_ETA_MIN) * t * t;
}

/* The cell of coordinate x in [0, n - 1] (clamped; n >= 2): writes the
 * lower node index and returns the weight of the upper one, in [0, 1]. */
static inline float energy_cell(float x, int n, int *i)
{
    float c = clampf_nan(x, 0, (float)(n - 1), 0);
    int j = (int)c;
    j = j > n - 2 ? n - 2 : j;
    *i = j;
    return c - (float)j;
}

/* Linear interpolation of a table of n values at node coordinate x, clamped. */
static inline float energy_lerp1(const float *table, int n, float x)
{
    int i;
    float t = energy_cell(x, n, &i);
    return table[i] + t * (table[i + 1] - table[i]);
}

/* Bilinear interpolation of a row-major [ny][nx] table at node coordinates
 * (x, y), each clamped to its range. Inline so that tools/fit measures the
 * error of this very interpolation. */
static inline float energy_lerp2(const float *table, int nx, int ny, float x, float y)
{
    int i, j;
    float tx = energy_cell(x, nx, &i), ty = energy_cell(y, ny, &j);
    const float *r0 = table + (long)j * nx + i, *r1 = r0 + nx;
    float a = r0[0] + tx * (r0[1] - r0[0]);
    float b = r1[0] + tx * (r1[1] - r1[0]);
    return a + ty * (b - a);
}

/* Trilinear interpolation of a [nz][ny][nx] table at (x, y, z), clamped. */
static inline float energy_lerp3(const float *table, int nx, int ny, int nz, float x, float y,
                                 float z)
{
    int k;
    float tz = energy_cell(z, nz, &k);
    const float *slab = table + (long)k * nx * ny;
    float a = energy_lerp2(slab, nx, ny, x, y);
    float b = energy_lerp2(slab + (long)nx * ny, nx, ny, x, y);
    return a + tz * (b - a);
}

/* ----------------------------------------------------------- lookups -- */

/* Directional albedo in [0, 1] of the F = 1 single-scattering GGX (ndf =
 * MTL_NDF_GGX, the default for any other value) or Beckmann BRDF at cosine
 * mu (clamped to [0, 1]) and width alpha (clamped to [0, 1]). */
float energy_ms_E(int ndf, float mu, float alpha);
/* Its average 2 int E mu dmu, in [0, 1]. */
float energy_ms_Eavg(int ndf, float alpha);

/* Directional albedo (R + T, Fresnel included, energy units) of the rough
 * GGX dielectric of glass.c at cosine mu and width alpha, for relative IOR
 * eta: eta >= 1 seen from outside, eta < 1 from inside (looked up at
 * 1 / eta in the inside table). IORs beyond [1/3, 3] clamp. In [0, 1]. */
float energy_dielectric_E(float mu, float alpha, float eta);
/* Its average 2 int E mu dmu, in [0, 1], same conventions. */
float energy_dielectric_Eavg(float alpha, float eta);

/* Energy in [0, 1] a rough dielectric coat (ndf, width alpha, IOR eta >= 1
 * over the outside medium, clamped to [1, 3]) reflects, single scattering,
 * for light arriving at cosine mu from outside. */
float energy_coat_reflected(int ndf, float mu, float alpha, float eta);
/* Energy in [0, 1] the same coat transmits into the medium beneath. */
float energy_coat_transmitted(int ndf, float mu, float alpha, float eta);
/* Averages 2 int . mu dmu of the two, in [0, 1]. */
float energy_coat_reflected_avg(int ndf, float alpha, float eta);
float energy_coat_transmitted_avg(int ndf, float alpha, float eta);

/* ------------------------------------------------------------ slices -- */
/* A lobe's roughness and IOR are fixed at setup: the slice keeps the table
 * rows around them with their weights (energy_slice, lobe.h), so a lookup at
 * run time only interpolates in mu. A slice lookup equals the full lookup up
 * to float rounding (tests/fits). */

/* E_ms(mu) of ndf at width alpha (clamped as energy_ms_E clamps), with
 * Catmull-Rom interpolation across alpha (four rows; linear in the end
 * cells), and *eavg its average with the same weights, so that the
 * Kulla-Conty lobe built on the slice integrates to 1 - E(mu_o) exactly
 * against it. Closer to the simulation than energy_ms_E (tests/fits). */
energy_slice energy_slice_ms(int ndf, float alpha, float *eavg);
/* The Schlick edge albedo G5(mu) at alpha (energy_schlick_E_table), with the
 * same Catmull-Rom weights across alpha as energy_slice_ms, and *avg its
 * average with those weights. */
energy_slice energy_slice_schlick(int ndf, float alpha, float *avg);
/* The coat's reflected energy R(mu) at alpha and eta (as energy_coat_reflected). */
energy_slice energy_slice_coat_reflected(int ndf, float alpha, float eta);

/* The slice's value at cosine mu (clamped to [0, 1]), in [0, 1]. */
static inline float energy_slice_eval(const energy_slice *s, float mu)
{
    int i;
    float t = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i), v = 0;
    const float *rows[4] = {s->lo, s->lo + ENERGY_N_MU, s->hi, s->hi + ENERGY_N_MU};
    for (int r = 0; r < 4; r++) {
        const float *row = rows[r];
        v += s->w[r] * (row[i] + t * (row[i + 1] - row[i]));
    }
    return clampf_nan(v, 0, 1, 0);
}

/* ------------------------------------------------------ Kulla-Conty -- */

/* The reciprocal multiple-scattering lobe for F = 1 (Kulla & Conty 2017):
 * (1 - E(mu_o)) (1 - E(mu_i)) / (pi (1 - Eavg)), from the E and Eavg given
 * (each clamped to [0, 1]); 0 when 1 - Eavg < ENERGY_MIN_ONE_MINUS_EAVG.
 * Finite and >= 0. */
float energy_kc_lobe(float E_o, float E_i, float Eavg);
/* The same lobe from the tables: ndf, the two cosines and alpha. */
float energy_ms_lobe(int ndf, float mu_o, float mu_i, float alpha);
/* The Fresnel factor of the coloured lobe, Favg^2 Eavg / (1 - Favg (1 -
 * Eavg)) (the series of bounces, REFERENCES.md 5.1), in [0, 1]. */
float energy_kc_fresnel_factor(float Favg, float Eavg);

/* Favg = 2 int F(mu) mu dmu of the artistic Fresnel face + (edge - face)
 * (1 - mu)^shape: face + (edge - face) 2 / ((shape + 1)(shape + 2)), per
 * channel, inputs clamped as fresnel_artistic clamps them. In [0, 1]. */
float energy_favg_artistic(float face, float edge, float shape);
rgb energy_favg_artistic_rgb(rgb face, rgb edge, float shape);
/* Favg of the exact dielectric Fresnel for relative IOR eta (clamped to
 * [1e-4, 1e4]; eta < 1 from the dense side, with TIR), by 16-point
 * Gauss-Legendre quadrature of the smooth eta >= 1 side; for eta < 1 by
 * reciprocity of the hemispherical transmittance, 1 - Favg(eta) =
 * eta^2 (1 - Favg(1 / eta)), which avoids integrating across the TIR kink.
 * In [0, 1]. */
float energy_favg_dielectric(float eta);
/* Favg of the exact conductor Fresnel for complex IOR n + ik, per channel,
 * by 16-point Gauss-Legendre quadrature. In [0, 1]. */
rgb energy_favg_conductor(rgb n, rgb k);

/* ------------------------------------------------- energy rows -- */

/* specular_energy at the ENERGY_N_MU nodes mu_i = (i / (ENERGY_N_MU - 1))^2
 * of the tables, for a lobe with the fits on whose energy is linear in its
 * slices (the _TABLE model, and _ARTISTIC with Fresnel shape 5):
 * interpolated linearly in sqrt(mu) (energy_row_at) the row gives
 * specular_energy up to rounding wherever no clamp acts inside a cell
 * (tests/runtime: within 1e-5 for mu >= 0.05; 2.8e-4 below, where the
 * slices of smooth lobes are clamped inside the first cells), with one
 * interpolation instead of two four-row slices. Returns 0 (row untouched) for the other lobes (for a
 * shape other than 5 the row would be off by up to 7e-4). */
int specular_energy_row(const specular_state *s, rgb row[ENERGY_N_MU]);

/* The row of specular_energy_row at mu. */
static inline rgb energy_row_at(const rgb row[ENERGY_N_MU], float mu)
{
    int i;
    float t = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i);
    rgb a = row[i], b = row[i + 1];
    return rgb_make(a.r + t * (b.r - a.r), a.g + t * (b.g - a.g), a.b + t * (b.b - a.b));
}

/* D of energy_trap_table for a base of ndf and width alpha beneath a coat
 * of IOR eta, at the ENERGY_N_MU nodes of mu (bilinear in eta and alpha),
 * for energy_trap_at; in [0, 1]. */
void energy_trap_row(int ndf, float alpha, float eta, float row[ENERGY_N_MU]);

/* D and K1 of energy_trap_ms_D and energy_trap_ms_K1 for a compensated base
 * of ndf and width alpha beneath a coat of IOR eta and GGX width coat_alpha
 * (clamped to the table's roughness range), at the ENERGY_N_MU nodes of mu
 * (linear in the coat's roughness, bilinear in eta and alpha); in [0, 1]. */
void energy_trap_ms_rows(int ndf, float alpha, float eta, float coat_alpha, float D[ENERGY_N_MU],
                         float K1[ENERGY_N_MU]);

/* The row of energy_trap_row at mu. */
static inline float energy_trap_at(const float row[ENERGY_N_MU], float mu)
{
    int i;
    float t = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i);
    return row[i] + t * (row[i + 1] - row[i]);
}

#endif /* MTL_ENERGY_H */
