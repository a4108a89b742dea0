/*
 * energy.c - lookups in the energy-compensation tables and the Kulla-Conty
 * helpers (energy.h; REFERENCES.md sec. 5). Every function clamps its
 * inputs (NaN to the low end of the range) and clamps its result, so any
 * input gives a finite value.
 */
#include "energy.h"

/* 16-point Gauss-Legendre nodes and weights on [-1, 1] (Abramowitz &
 * Stegun 1964, table 25.4): exact for polynomials of degree 31, and for the
 * smooth Fresnel curves of eta >= 1 and conductors well below 1e-4. */
#define GL_POINTS 16
static const double gl_x[GL_POINTS / 2] = {
    0.0950125098376374, 0.2816035507792589, 0.4580167776572274, 0.6178762444026438,
    0.7554044083550030, 0.8656312023878318, 0.9445750230732326, 0.9894009349916499,
};
static const double gl_w[GL_POINTS / 2] = {
    0.1894506104550685, 0.1826034150449236, 0.1691565193950025, 0.1495959888165767,
    0.1246289712555339, 0.0951585116824928, 0.0622535239386479, 0.0271524594117541,
};

/* x clamped to [0, 1] for a table value (finite by construction). */
static float unit_clamp(float x) { return clampf_nan(x, 0, 1, 0); }

static int ndf_index(int ndf) { return ndf == MTL_NDF_BECKMANN ? MTL_NDF_BECKMANN : MTL_NDF_GGX; }

float energy_ms_E(int ndf, float mu, float alpha)
{
    return unit_clamp(energy_lerp2(&energy_ms_E_table[ndf_index(ndf)][0][0], ENERGY_N_MU,
                                   ENERGY_N_ALPHA, energy_mu_coord(mu),
                                   energy_alpha_coord(alpha)));
}

float energy_ms_Eavg(int ndf, float alpha)
{
    return unit_clamp(energy_lerp1(energy_ms_Eavg_table[ndf_index(ndf)], ENERGY_N_ALPHA,
                                   energy_alpha_coord(alpha)));
}

/* Trilinear lookup of a [eta][alpha][mu] table. */
static float lookup3(const float *table, float mu, float alpha, float eta)
{
    return unit_clamp(energy_lerp3(table, ENERGY_N_MU, ENERGY_N_ALPHA, ENERGY_N_ETA,
                                   energy_mu_coord(mu), energy_alpha_coord(alpha),
                                   energy_eta_coord(eta)));
}

/* Bilinear lookup of a [eta][alpha] table of averages. */
static float lookup_avg(const float *table, float alpha, float eta)
{
    return unit_clamp(energy_lerp2(table, ENERGY_N_ALPHA, ENERGY_N_ETA,
                                   energy_alpha_coord(alpha), energy_eta_coord(eta)));
}

float energy_coat_reflected(int ndf, float mu, float alpha, float eta)
{
    return lookup3(&energy_coat_R_table[ndf_index(ndf)][0][0][0], mu, alpha, eta);
}

float energy_coat_transmitted(int ndf, float mu, float alpha, float eta)
{
    return lookup3(&energy_coat_T_table[ndf_index(ndf)][0][0][0], mu, alpha, eta);
}

float energy_coat_reflected_avg(int ndf, float alpha, float eta)
{
    return lookup_avg(&energy_coat_Ravg_table[ndf_index(ndf)][0][0], alpha, eta);
}

float energy_coat_transmitted_avg(int ndf, float alpha, float eta)
{
    return lookup_avg(&energy_coat_Tavg_table[ndf_index(ndf)][0][0], alpha, eta);
}

/* eta >= 1 (or NaN): from outside; else from inside at 1 / eta. */
static int from_inside(float eta) { return eta < 1; }

float energy_dielectric_E(float mu, float alpha, float eta)
{
    if (from_inside(eta))
        return lookup3(&energy_inside_E_table[0][0][0], mu, alpha, 1 / fmaxf(eta, 1e-4f));
    return unit_clamp(energy_coat_reflected(MTL_NDF_GGX, mu, alpha, eta) +
                      energy_coat_transmitted(MTL_NDF_GGX, mu, alpha, eta));
}

float energy_dielectric_Eavg(float alpha, float eta)
{
    if (from_inside(eta))
        return lookup_avg(&energy_inside_Eavg_table[0][0], alpha, 1 / fmaxf(eta, 1e-4f));
    return unit_clamp(energy_coat_reflected_avg(MTL_NDF_GGX, alpha, eta) +
                      energy_coat_transmitted_avg(MTL_NDF_GGX, alpha, eta));
}

/* ------------------------------------------------------ Kulla-Conty -- */

float energy_kc_lobe(float E_o, float E_i, float Eavg)
{
    float eo = unit_clamp(E_o), ei = unit_clamp(E_i), one_minus_avg = 1 - unit_clamp(Eavg);
    if (!(one_minus_avg >= ENERGY_MIN_ONE_MINUS_EAVG))
        return 0;
    return (1 - eo) * (1 - ei) / (MTL_PI * one_minus_avg);
}

float energy_ms_lobe(int ndf, float mu_o, float mu_i, float alpha)
{
    return energy_kc_lobe(energy_ms_E(ndf, mu_o, alpha), energy_ms_E(ndf, mu_i, alpha),
                          energy_ms_Eavg(ndf, alpha));
}

/* Favg^2 Eavg / (1 - Favg (1 - Eavg)): the denominator (1 - Favg) 1 +
 * Favg Eavg is a convex mix of 1 and Eavg, so it is >= Eavg (the factor is
 * <= Favg^2) and 0 only when Favg = 1 and Eavg = 0, where the factor is 0. */
float energy_kc_fresnel_factor(float Favg, float Eavg)
{
    float f = unit_clamp(Favg), e = unit_clamp(Eavg);
    float denom = 1 - f * (1 - e);
    return denom > 0 ? unit_clamp(f * f * e / denom) : 0;
}

float energy_favg_artistic(float face, float edge, float shape)
{
    float f0 = clampf_nan(face, 0, 1, 0), f90 = clampf_nan(edge, 0, 1, 0);
    float p = clampf_nan(shape, 0, 1e4f, 5); /* fresnel_artistic's clamp and default */
    return unit_clamp(f0 + (f90 - f0) * 2 / ((p + 1) * (p + 2)));
}

rgb energy_favg_artistic_rgb(rgb face, rgb edge, float shape)
{
    return rgb_make(energy_favg_artistic(face.r, edge.r, shape),
                    energy_favg_artistic(face.g, edge.g, shape),
                    energy_favg_artistic(face.b, edge.b, shape));
}

/* 2 int_0^1 F(mu) mu dmu of the dielectric for eta >= 1, by Gauss-Legendre
 * on mu = (1 + x) / 2. */
static double favg_dielectric_rare(float eta)
{
    double sum = 0;
    for (int i = 0; i < GL_POINTS / 2; i++)
        for (int s = -1; s <= 1; s += 2) {
            double mu = 0.5 * (1 + s * gl_x[i]);
            sum += gl_w[i] * mu * fresnel_dielectric((float)mu, eta);
        }
    return sum; /* 2 * (1/2 from dmu = dx / 2) * sum */
}

float energy_favg_dielectric(float eta)
{
    float e = clampf_nan(eta, 1e-4f, 1e4f, 1);
    if (e >= 1)
        return unit_clamp((float)favg_dielectric_rare(e));
    /* Hemispherical transmittance is reciprocal up to the radiance scale:
     * (1 - Favg(e)) = e^2 (1 - Favg(1 / e)) for e < 1 (Kulla & Conty 2017). */
    double t_rare = 1 - favg_dielectric_rare(1 / e);
    return unit_clamp((float)(1 - (double)e * e * t_rare));
}

rgb energy_favg_conductor(rgb n, rgb k)
{
    double sr = 0, sg = 0, sb = 0;
    for (int i = 0; i < GL_POINTS / 2; i++)
        for (int s = -1; s <= 1; s += 2) {
            double mu = 0.5 * (1 + s * gl_x[i]);
            rgb F = fresnel_conductor((float)mu, n, k);
            sr += gl_w[i] * mu * F.r;
            sg += gl_w[i] * mu * F.g;
            sb += gl_w[i] * mu * F.b;
        }
    return rgb_make(unit_clamp((float)sr), unit_clamp((float)sg), unit_clamp((float)sb));
}

/* ------------------------------------------------------------ slices -- */

/* Rows j - 1 .. j + 2 with Catmull-Rom weights at t in [0, 1] (exact for
 * quadratics, so the interpolation error in alpha falls from O(h^2) to
 * O(h^3); E is curved in r); linear in the first and last cells. */
static void alpha_weights(int j, float t, int *first, float w[4])
{
    if (j == 0 || j >= ENERGY_N_ALPHA - 2) {
        *first = j;
        w[0] = 1 - t, w[1] = t, w[2] = w[3] = 0;
        return;
    }
    float t2 = t * t, t3 = t2 * t;
    *first = j - 1;
    w[0] = 0.5f * (-t + 2 * t2 - t3);
    w[1] = 0.5f * (2 - 5 * t2 + 3 * t3);
    w[2] = 0.5f * (t + 4 * t2 - 3 * t3);
    w[3] = 0.5f * (-t2 + t3);
}

/* The Catmull-Rom slice of an [alpha][mu] table at alpha, and *avg the same
 * weights applied to its [alpha] table of averages. */
static energy_slice alpha_slice(const float (*table)[ENERGY_N_MU], const float *avg_table,
                                float alpha, float *avg)
{
    int j, first;
    float t = energy_cell(energy_alpha_coord(alpha), ENERGY_N_ALPHA, &j);
    energy_slice s;
    alpha_weights(j, t, &first, s.w);
    const float *base = table[first];
    s.lo = base;
    s.hi = s.w[2] != 0 || s.w[3] != 0 ? base + 2 * ENERGY_N_MU : base;
    const float *a = avg_table + first;
    float v = s.w[0] * a[0] + s.w[1] * a[1];
    if (s.hi != s.lo)
        v += s.w[2] * a[2] + s.w[3] * a[3];
    *avg = unit_clamp(v);
    return s;
}

energy_slice energy_slice_ms(int ndf, float alpha, float *eavg)
{
    int n = ndf_index(ndf);
    return alpha_slice(energy_ms_E_table[n], energy_ms_Eavg_table[n], alpha, eavg);
}

energy_slice energy_slice_schlick(int ndf, float alpha, float *avg)
{
    int n = ndf_index(ndf);
    return alpha_slice(energy_schlick_E_table[n], energy_schlick_Eavg_table[n], alpha, avg);
}

energy_slice energy_slice_coat_reflected(int ndf, float alpha, float eta)
{
    int j, k;
    float ta = energy_cell(energy_alpha_coord(alpha), ENERGY_N_ALPHA, &j);
    float te = energy_cell(energy_eta_coord(eta), ENERGY_N_ETA, &k);
    const float *lo = energy_coat_R_table[ndf_index(ndf)][k][j];
    const float *hi = energy_coat_R_table[ndf_index(ndf)][k + 1][j];
    energy_slice s = {lo, hi, {(1 - ta) * (1 - te), ta * (1 - te), (1 - ta) * te, ta * te}};
    return s;
}

void energy_trap_row(int ndf, float alpha, float eta, float row[ENERGY_N_MU])
{
    int j, k;
    float ta = energy_cell(energy_alpha_coord(alpha), ENERGY_N_ALPHA, &j);
    float te = energy_cell(energy_eta_coord(eta), ENERGY_N_ETA, &k);
    const float(*t)[ENERGY_N_ALPHA][ENERGY_N_MU] = energy_trap_table[ndf_index(ndf)];
    for (int i = 0; i < ENERGY_N_MU; i++) {
        float a = t[k][j][i] + ta * (t[k][j + 1][i] - t[k][j][i]);
        float b = t[k + 1][j][i] + ta * (t[k + 1][j + 1][i] - t[k + 1][j][i]);
        row[i] = unit_clamp(a + te * (b - a));
    }
}

/* Bilinear in (eta, alpha) at every mu node of one [eta][alpha][mu] slice,
 * weighted by w and added to row. */
static void add_slice_rows(const float (*t)[ENERGY_N_ALPHA][ENERGY_N_MU], int k, float te, int j,
                           float ta, float w, float row[ENERGY_N_MU])
{
    for (int i = 0; i < ENERGY_N_MU; i++) {
        float a = t[k][j][i] + ta * (t[k][j + 1][i] - t[k][j][i]);
        float b = t[k + 1][j][i] + ta * (t[k + 1][j + 1][i] - t[k + 1][j][i]);
        row[i] += w * (a + te * (b - a));
    }
}

void energy_trap_ms_rows(int ndf, float alpha, float eta, float coat_alpha, float D[ENERGY_N_MU],
                         float K1[ENERGY_N_MU])
{
    int j, k, c;
    float ta = energy_cell(energy_alpha_coord(alpha), ENERGY_N_ALPHA, &j);
    float te = energy_cell(energy_eta_coord(eta), ENERGY_N_ETA, &k);
    float tc = energy_cell(energy_trap_coat_coord(coat_alpha), ENERGY_N_TRAP_COAT, &c);
    int n = ndf_index(ndf);
    for (int i = 0; i < ENERGY_N_MU; i++) D[i] = K1[i] = 0;
    for (int q = 0; q < 2; q++) {
        float w = q ? tc : 1 - tc;
        add_slice_rows(energy_trap_ms_D[n][c + q], k, te, j, ta, w, D);
        add_slice_rows(energy_trap_ms_K1[n][c + q], k, te, j, ta, w, K1);
    }
    for (int i = 0; i < ENERGY_N_MU; i++) D[i] = unit_clamp(D[i]), K1[i] = unit_clamp(K1[i]);
}
