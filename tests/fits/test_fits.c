/*
 * tests/fits/test_fits.c - the committed energy tables (runtime/src/lobes/
 * energy.h) against a fresh, small run of mtl_fit's independent simulation
 * (tools/fit/fit_sim.c), plus the properties of the lookups: finite and in
 * range for any input, the Kulla-Conty lobe's white furnace, the layer
 * transfer table's sum over its basis, the Schlick edge tables' smooth
 * limit, and the Favg helpers against dense quadrature.
 *
 * Tolerances are not chosen by hand: a table may differ from a fresh
 * simulation by the worst error mtl_fit measured for it in the point's
 * region (energy_fit_stats: all cells, mu >= 0.1, or mu >= 0.1 with
 * eta >= ENERGY_TYPICAL_ETA), plus Z_LIMIT standard errors of the tool's
 * simulations and of this test's own.
 *
 * MTL_STAT_SCALE (default 1; 0.05 in the sanitizer build) scales the
 * sample counts.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "energy.h"
#include "fit_sim.h"
#include "trap.h"
#include "harness.h"
#include "mtl/block.h"
#include "mtl/error.h"
#include "ref.h"

/* Standard errors allowed on each side: a 4-sigma excursion in any of the
 * 164 comparisons (96 of them the transfer table's 6 points x
 * ENERGY_N_TRANSFER = 16 hats) has probability < 1.1e-2 (Gaussian,
 * two-sided, Sidak), and each tolerance also adds the table's worst fit
 * error for the region. */
#define Z_LIMIT 4.0
/* Sobol' points per replicate at scale 1 (2^14) and replicates. */
#define SIM_LOG2N 14
#define SIM_REPLICATES 8
/* Kulla-Conty furnace: E + albedo of the ms lobe within this of 1 (the
 * issue's 0.2 %). */
#define FURNACE_TOL 0.002
/* Favg helpers against dense midpoint quadrature. */
#define FAVG_TOL 1e-4
#define DENSE_POINTS 200000

static int sim_log2n(void)
{
    const char *s = getenv("MTL_STAT_SCALE");
    double scale = s && *s ? atof(s) : 1;
    if (!(scale > 1e-4 && scale < 100))
        scale = 1;
    int k = (int)floor(SIM_LOG2N + log2(scale) + 0.5);
    return k < 8 ? 8 : k;
}

static const energy_fit_stat *stat_named(const char *name)
{
    for (int i = 0; i < energy_fit_stat_count; i++)
        if (!strcmp(energy_fit_stats[i].name, name))
            return &energy_fit_stats[i];
    return NULL;
}

/* One comparison: |table - simulation| within the table's measured error. */
static void compare(const char *table, float mu, float eta, float value, const fit_value *sim)
{
    const energy_fit_stat *st = stat_named(table);
    CHECK_MSG(st != NULL, "no fit stat named %s", table);
    if (!st)
        return;
    float eta_rel = eta < 1 ? 1 / eta : eta; /* eta 0: no interface */
    int typical = mu >= 0.1f && (eta == 0 || eta_rel >= ENERGY_TYPICAL_ETA);
    double fit = typical ? st->worst_typical : (mu >= 0.1f ? st->worst_mu01 : st->worst);
    double tol = fit + Z_LIMIT * (st->sim_stderr + sim->se);
    CHECK_MSG(fabs(value - sim->mean) <= tol,
              "%s at mu %g: table %.6f, simulation %.6f +- %.1e (tol %.2e = fit %.2e + %g se)",
              table, mu, value, sim->mean, sim->se, tol, fit, Z_LIMIT);
}

typedef struct point { int ndf; float mu, alpha, eta; } point;

static fit_result simulate(int ndf, double mu, double alpha, double eta, int average)
{
    fit_case c = {ndf, FIT_PROPOSAL_VNDF, mu, alpha, eta, average, 0, 0};
    fit_result r;
    fit_simulate(&c, sim_log2n(), SIM_REPLICATES, 0x5eed + (uint64_t)(1e6 * mu + 1e3 * alpha),
                 &r);
    return r;
}

/* The F = 1 tables at grazing, near-smooth and fully rough points. */
static void test_ms_tables(void)
{
    static const point pts[] = {
        {FIT_GGX, 0.001f, 0.5f, 0}, {FIT_GGX, 1, 1, 0},        {FIT_GGX, 0.5f, 0.0015f, 0},
        {FIT_GGX, 0.1f, 0.25f, 0},  {FIT_GGX, 0.73f, 0.04f, 0}, {FIT_BECKMANN, 0.002f, 0.9f, 0},
        {FIT_BECKMANN, 1, 1, 0},    {FIT_BECKMANN, 0.3f, 0.3f, 0}, {FIT_BECKMANN, 0.12f, 0.002f, 0},
    };
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        const point *p = &pts[i];
        fit_result r = simulate(p->ndf, p->mu, p->alpha, 0, 0);
        const char *name = p->ndf == FIT_GGX ? "ms_E_ggx" : "ms_E_beckmann";
        compare(name, p->mu, 0, energy_ms_E(p->ndf, p->mu, p->alpha), &r.E);
    }
    fit_result g = simulate(FIT_GGX, 0, 0.6, 0, 1), b = simulate(FIT_BECKMANN, 0, 0.15, 0, 1);
    compare("ms_Eavg_ggx", 1, 0, energy_ms_Eavg(FIT_GGX, 0.6f), &g.E);
    compare("ms_Eavg_beckmann", 1, 0, energy_ms_Eavg(FIT_BECKMANN, 0.15f), &b.E);
}

/* The coat and dielectric tables, eta near 1 and at the far end included. */
static void test_dielectric_tables(void)
{
    static const point coat[] = {
        {FIT_GGX, 0.5f, 0.3f, 1.5f},       {FIT_GGX, 0.05f, 0.8f, 1.02f},
        {FIT_GGX, 1, 0.0015f, 2.5f},       {FIT_BECKMANN, 0.2f, 1, 3},
        {FIT_BECKMANN, 0.6f, 0.1f, 1.33f}, {FIT_BECKMANN, 0.01f, 0.5f, 1.8f},
    };
    for (size_t i = 0; i < sizeof coat / sizeof coat[0]; i++) {
        const point *p = &coat[i];
        fit_result r = simulate(p->ndf, p->mu, p->alpha, p->eta, 0);
        int ggx = p->ndf == FIT_GGX;
        compare(ggx ? "coat_R_ggx" : "coat_R_beckmann", p->mu, p->eta,
                energy_coat_reflected(p->ndf, p->mu, p->alpha, p->eta), &r.R);
        compare(ggx ? "coat_T_ggx" : "coat_T_beckmann", p->mu, p->eta,
                energy_coat_transmitted(p->ndf, p->mu, p->alpha, p->eta), &r.T);
        if (ggx)
            compare("dielectric_E_outside", p->mu, p->eta,
                    energy_dielectric_E(p->mu, p->alpha, p->eta), &r.E);
    }
    static const point inside[] = {
        {FIT_GGX, 0.6f, 0.3f, 1 / 1.5f}, {FIT_GGX, 0.3f, 0.05f, 1 / 1.33f},
        {FIT_GGX, 0.9f, 1, 1 / 1.01f},   {FIT_GGX, 0.003f, 0.2f, 1 / 2.2f},
    };
    for (size_t i = 0; i < sizeof inside / sizeof inside[0]; i++) {
        const point *p = &inside[i];
        fit_result r = simulate(FIT_GGX, p->mu, p->alpha, p->eta, 0);
        compare("dielectric_E_inside", p->mu, p->eta,
                energy_dielectric_E(p->mu, p->alpha, p->eta), &r.E);
    }
    fit_result a = simulate(FIT_GGX, 0, 0.3, 1.5, 1), b = simulate(FIT_GGX, 0, 0.5, 1 / 1.5, 1);
    compare("coat_Ravg_ggx", 1, 1.5f, energy_coat_reflected_avg(FIT_GGX, 0.3f, 1.5f), &a.R);
    compare("dielectric_Eavg_outside", 1, 1.5f, energy_dielectric_Eavg(0.3f, 1.5f), &a.E);
    compare("dielectric_Eavg_inside", 1, 1 / 1.5f, energy_dielectric_Eavg(0.5f, 1 / 1.5f), &b.E);
}

/* The transfer table at (mu, alpha), bilinear in the grid coordinates for
 * each basis function (the interpolation mtl_fit measured). */
static void transfer_lookup(int ndf, float mu, float alpha, float *out)
{
    int i, j;
    float tx = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i);
    float ty = energy_cell(energy_alpha_coord(alpha), ENERGY_N_ALPHA, &j);
    const float *r0 = energy_transfer_table[ndf][j][i], *r1 = energy_transfer_table[ndf][j + 1][i];
    for (int k = 0; k < ENERGY_N_TRANSFER; k++) {
        float a = r0[k] + tx * (r0[k + ENERGY_N_TRANSFER] - r0[k]);
        float b = r1[k] + tx * (r1[k + ENERGY_N_TRANSFER] - r1[k]);
        out[k] = a + ty * (b - a);
    }
}

/* 2 pi int energy_ms_lobe(mu_o, mu) phi_k(mu) mu dmu, the runtime's own
 * Kulla-Conty lobe, by the midpoint rule in s = sqrt(mu) as ms_albedo
 * (the hats' kinks leave it an O(1e-7) error). */
static void ms_transfer(int ndf, float mu_o, float alpha, double *out)
{
    const int n = 4096;
    for (int k = 0; k < ENERGY_N_TRANSFER; k++)
        out[k] = 0;
    for (int i = 0; i < n; i++) {
        double s = (i + 0.5) / n, mu = s * s;
        double f = energy_ms_lobe(ndf, mu_o, (float)mu, alpha) * mu * 2 * s;
        for (int k = 0; k < ENERGY_N_TRANSFER; k++)
            out[k] += 2 * 3.14159265358979323846 * f * fit_transfer_basis(k, mu) / n;
    }
}

/* The layer transfer table: each Phi_k against a fresh simulation of the
 * single scattering (Beckmann through the Newton VNDF, which the table did
 * not use) plus the runtime's Kulla-Conty lobe, and sum_k Phi_k = 1 within
 * the ms E table's error (the compensated lobe's albedo is 1 - E + E).
 * First the hat count: the alpha = 0 row is the mirror, Phi_k = phi_k(mu_o)
 * for the ENERGY_N_TRANSFER hats of fit_transfer_basis, which catches a
 * table generated for another count (a shorter initialiser compiles, with
 * the missing hats 0). */
static void test_transfer_table(void)
{
    double worst_mirror = 0;
    for (int ndf = 0; ndf < 2; ndf++)
        for (int i = 0; i < ENERGY_N_MU; i++)
            for (int k = 0; k < ENERGY_N_TRANSFER; k++) {
                double d = fabs(energy_transfer_table[ndf][0][i][k] -
                                fit_transfer_basis(k, energy_mu_node(i)));
                worst_mirror = fmax(worst_mirror, d);
                CHECK_MSG(d <= 6e-6, "transfer ndf %d alpha 0 mu node %d hat %d: %.6f, phi_k %.6f",
                          ndf, i, k, energy_transfer_table[ndf][0][i][k],
                          fit_transfer_basis(k, energy_mu_node(i)));
            }
    printf("INFO transfer table: %d hats, alpha = 0 row |Phi_k - phi_k(mu)| %.1e\n",
           ENERGY_N_TRANSFER, worst_mirror);

    static const point pts[] = {
        {FIT_GGX, 0.5f, 0.3f, 0},       {FIT_GGX, 0.05f, 0.8f, 0},  {FIT_GGX, 0.95f, 0.04f, 0},
        {FIT_BECKMANN, 0.3f, 0.3f, 0},  {FIT_BECKMANN, 0.12f, 0.6f, 0},
        {FIT_BECKMANN, 0.8f, 0.02f, 0},
    };
    double worst = 0, worst_sum = 0;
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        const point *p = &pts[i];
        int ggx = p->ndf == FIT_GGX;
        fit_case c = {p->ndf, FIT_PROPOSAL_VNDF, p->mu, p->alpha, 0, 0, 1, 0};
        fit_result r;
        uint64_t seed = 0x7a5f + (uint64_t)(1e6 * p->mu + 1e3 * p->alpha);
        fit_simulate(&c, sim_log2n(), SIM_REPLICATES, seed, &r);
        float table[ENERGY_N_TRANSFER];
        double kc[ENERGY_N_TRANSFER], sum = 0;
        transfer_lookup(p->ndf, p->mu, p->alpha, table);
        ms_transfer(p->ndf, p->mu, p->alpha, kc);
        for (int k = 0; k < ENERGY_N_TRANSFER; k++) {
            fit_value v = {r.bin[k].mean + kc[k], r.bin[k].se};
            compare(ggx ? "transfer_ggx" : "transfer_beckmann", p->mu, 0, table[k], &v);
            worst = fmax(worst, fabs(table[k] - v.mean));
            sum += table[k];
        }
        worst_sum = fmax(worst_sum, fabs(sum - 1));
        const energy_fit_stat *e = stat_named(ggx ? "ms_E_ggx" : "ms_E_beckmann");
        const energy_fit_stat *t = stat_named(ggx ? "transfer_ggx" : "transfer_beckmann");
        if (!e || !t)
            continue;
        double tol = (p->mu >= 0.1f ? e->worst_mu01 : e->worst) +
                     Z_LIMIT * (e->sim_stderr + t->sim_stderr);
        CHECK_MSG(fabs(sum - 1) <= tol, "transfer ndf %d mu %g alpha %g: sum %.6f (tol %.2e)",
                  p->ndf, p->mu, p->alpha, sum, tol);
    }
    printf("INFO transfer table at %zu points: largest |Phi_k - simulation| %.2e, "
           "|sum_k Phi_k - 1| %.2e\n", sizeof pts / sizeof pts[0], worst, worst_sum);
}

/* The Schlick edge table at (mu, alpha), bilinear as energy_ms_E. */
static float schlick_lookup(int ndf, float mu, float alpha)
{
    return energy_lerp2(&energy_schlick_E_table[ndf][0][0], ENERGY_N_MU, ENERGY_N_ALPHA,
                        energy_mu_coord(mu), energy_alpha_coord(alpha));
}

static float schlick_avg_lookup(int ndf, float alpha)
{
    return energy_lerp1(energy_schlick_Eavg_table[ndf], ENERGY_N_ALPHA,
                        energy_alpha_coord(alpha));
}

/* A fresh simulation of the Schlick edge albedo, F = (1 - wo.m)^5. */
static fit_result simulate_schlick(int ndf, double mu, double alpha, int average)
{
    fit_case c = {ndf, FIT_PROPOSAL_VNDF, mu, alpha, 0, average, 0, 1};
    fit_result r;
    fit_simulate(&c, sim_log2n(), SIM_REPLICATES, 0x5c41 + (uint64_t)(1e6 * mu + 1e3 * alpha),
                 &r);
    return r;
}

/* (1 - mu)^5, the mirror's Schlick edge albedo. */
static double schlick_mirror(double mu)
{
    double x = 1 - mu;
    return x * x * x * x * x;
}

/* Rounding of the written tables (5 decimals) plus float representation. */
#define WRITTEN_TOL 6e-6
/* At alpha = 1e-6 facets tilt by ~1e-6 rad: wo.m moves by < 1e-6 and
 * (1 - wo.m)^5 by < 5e-6, G2 by O(alpha^2 / mu^2). */
#define SMOOTH_ALPHA 1e-6
#define SMOOTH_TOL 1e-5

/* The Schlick edge tables: points against a fresh simulation (Beckmann
 * through the Newton VNDF, which the tables did not use) and the averages
 * by the rule of compare(); each average is 2 int E mu dmu of its own
 * interpolated row; and the smooth limit: the alpha = 0 row is (1 - mu)^5
 * to the written precision, which a fresh simulation at alpha = 1e-6
 * reproduces, and the table at alpha -> 0 tends to it. */
static void test_schlick_tables(void)
{
    static const point pts[] = {
        {FIT_GGX, 0.5f, 0.3f, 0},      {FIT_GGX, 0.05f, 0.8f, 0},      {FIT_GGX, 0.9f, 0.04f, 0},
        {FIT_GGX, 0.2f, 0.0015f, 0},   {FIT_GGX, 0.002f, 0.5f, 0},     {FIT_BECKMANN, 0.3f, 0.3f, 0},
        {FIT_BECKMANN, 0.12f, 0.6f, 0}, {FIT_BECKMANN, 0.8f, 0.02f, 0}, {FIT_BECKMANN, 1, 1, 0},
    };
    double worst = 0;
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        const point *p = &pts[i];
        fit_result r = simulate_schlick(p->ndf, p->mu, p->alpha, 0);
        float v = schlick_lookup(p->ndf, p->mu, p->alpha);
        compare(p->ndf == FIT_GGX ? "schlick_E_ggx" : "schlick_E_beckmann", p->mu, 0, v, &r.E);
        worst = fmax(worst, fabs(v - r.E.mean));
    }
    fit_result g = simulate_schlick(FIT_GGX, 0, 0.6, 1), b = simulate_schlick(FIT_BECKMANN, 0, 0.15, 1);
    compare("schlick_Eavg_ggx", 1, 0, schlick_avg_lookup(FIT_GGX, 0.6f), &g.E);
    compare("schlick_Eavg_beckmann", 1, 0, schlick_avg_lookup(FIT_BECKMANN, 0.15f), &b.E);
    /* Eavg of a node row against the midpoint rule in s = sqrt(mu) over the
     * interpolated row (its own error O(1e-8)). */
    for (int ndf = 0; ndf < 2; ndf++)
        for (int j = 0; j < ENERGY_N_ALPHA; j += 5) {
            const int n = 4096;
            float a = (float)energy_alpha_node(j);
            double sum = 0;
            for (int i = 0; i < n; i++) {
                double s = (i + 0.5) / n;
                sum += 4 * schlick_lookup(ndf, (float)(s * s), a) * s * s * s / n;
            }
            CHECK_NEAR(energy_schlick_Eavg_table[ndf][j], sum, WRITTEN_TOL);
        }
    double worst_row = 0, worst_sim = 0;
    for (int ndf = 0; ndf < 2; ndf++) {
        for (int i = 0; i < ENERGY_N_MU; i++) {
            double mu = energy_mu_node(i), d = fabs(energy_schlick_E_table[ndf][0][i] -
                                                    schlick_mirror(mu));
            CHECK_MSG(d <= WRITTEN_TOL, "ndf %d alpha 0 mu %g: %.6f, (1 - mu)^5 %.6f", ndf, mu,
                      energy_schlick_E_table[ndf][0][i], schlick_mirror(mu));
            worst_row = fmax(worst_row, d);
            /* The lookup as alpha -> 0 (r = 1e-7: the next row weighs
             * 3e-6) at the node's float cosine. */
            CHECK_NEAR(schlick_lookup(ndf, (float)mu, 1e-14f), schlick_mirror(mu),
                       WRITTEN_TOL + 1e-6);
        }
        const float mus[] = {0.05f, 0.3f, 0.7f, 1};
        for (int m = 0; m < 4; m++) {
            fit_result r = simulate_schlick(ndf, mus[m], SMOOTH_ALPHA, 0);
            double d = fabs(r.E.mean - schlick_mirror(mus[m]));
            CHECK_MSG(d <= SMOOTH_TOL + Z_LIMIT * r.E.se,
                      "ndf %d alpha %g mu %g: simulation %.7f +- %.1e, (1 - mu)^5 %.7f", ndf,
                      SMOOTH_ALPHA, mus[m], r.E.mean, r.E.se, schlick_mirror(mus[m]));
            worst_sim = fmax(worst_sim, d);
        }
    }
    printf("INFO schlick tables: largest |E - simulation| %.2e at %zu points; alpha = 0 row "
           "|E - (1 - mu)^5| %.1e; simulation at alpha %g %.1e\n",
           worst, sizeof pts / sizeof pts[0], worst_row, SMOOTH_ALPHA, worst_sim);
}

/* Whether x is finite and in [lo, hi]. */
static int in_range(float x, float lo, float hi) { return isfinite(x) && x >= lo && x <= hi; }

/* NaN, infinities and out-of-range values in every argument. */
static void test_hostile_inputs(void)
{
    const float bad[] = {NAN, INFINITY, -INFINITY, -1, 0, 1e-30f, 0.5f, 1, 2, 1e30f};
    const int nb = (int)(sizeof bad / sizeof bad[0]);
    float lobe_max = 1 / (MTL_PI * ENERGY_MIN_ONE_MINUS_EAVG);
    for (int i = 0; i < nb; i++)
        for (int j = 0; j < nb; j++)
            for (int k = 0; k < nb; k++) {
                float x = bad[i], y = bad[j], z = bad[k];
                for (int ndf = -1; ndf <= 2; ndf++) {
                    CHECK(in_range(energy_ms_E(ndf, x, y), 0, 1));
                    CHECK(in_range(energy_coat_reflected(ndf, x, y, z), 0, 1));
                    CHECK(in_range(energy_coat_transmitted(ndf, x, y, z), 0, 1));
                    CHECK(in_range(energy_coat_reflected_avg(ndf, x, y), 0, 1));
                    CHECK(in_range(energy_coat_transmitted_avg(ndf, x, y), 0, 1));
                    CHECK(in_range(energy_ms_lobe(ndf, x, y, z), 0, lobe_max));
                }
                CHECK(in_range(energy_ms_Eavg(1, x), 0, 1));
                CHECK(in_range(energy_dielectric_E(x, y, z), 0, 1));
                CHECK(in_range(energy_dielectric_Eavg(x, y), 0, 1));
                CHECK(in_range(energy_kc_lobe(x, y, z), 0, lobe_max));
                CHECK(in_range(energy_kc_fresnel_factor(x, y), 0, 1));
                CHECK(in_range(energy_favg_artistic(x, y, z), 0, 1));
                CHECK(in_range(energy_favg_dielectric(x), 0, 1));
                rgb c = energy_favg_conductor(rgb_make(x, y, z), rgb_make(z, x, y));
                CHECK(in_range(c.r, 0, 1) && in_range(c.g, 0, 1) && in_range(c.b, 0, 1));
            }
}

/* int f_ms(mu_o, mu_i) mu_i dw_i = 2 pi int_0^1 f_ms mu_i dmu_i, by the
 * midpoint rule in s = sqrt(mu_i) (dmu = 2 s ds), dense enough (4096
 * points) that its own error is < 1e-6. */
static double ms_albedo(int ndf, float mu_o, float alpha)
{
    const int n = 4096;
    double sum = 0;
    for (int i = 0; i < n; i++) {
        double s = (i + 0.5) / n, mu = s * s;
        sum += energy_ms_lobe(ndf, mu_o, (float)mu, alpha) * mu * 2 * s;
    }
    return 2 * 3.14159265358979323846 * sum / n;
}

/* White F = 1 furnace with the Kulla-Conty lobe: E(mu_o) + its albedo = 1
 * (REFERENCES.md 5.4: alpha in {0.25, 0.5, 1}, mu_o in {0.1, 0.5, 1}; also
 * a smoother lobe). With the simulated E checked above, this closes the
 * furnace of the compensated lobe. */
static void test_kulla_conty_furnace(void)
{
    const float alphas[] = {0.05f, 0.25f, 0.5f, 1}, mus[] = {0.1f, 0.5f, 1};
    for (int ndf = 0; ndf < 2; ndf++)
        for (int a = 0; a < 4; a++)
            for (int m = 0; m < 3; m++) {
                double E = energy_ms_E(ndf, mus[m], alphas[a]);
                double ms = ms_albedo(ndf, mus[m], alphas[a]);
                CHECK_MSG(fabs(E + ms - 1) <= FURNACE_TOL,
                          "ndf %d alpha %g mu_o %g: E %.6f + ms %.6f = %.6f (1 - E %.6f)", ndf,
                          alphas[a], mus[m], E, ms, E + ms, 1 - E);
            }
}

/* 2 int F mu dmu by the midpoint rule. */
static double dense_favg_dielectric(double eta)
{
    double sum = 0;
    for (int i = 0; i < DENSE_POINTS; i++) {
        double mu = (i + 0.5) / DENSE_POINTS;
        sum += fit_fresnel(mu, eta) * mu;
    }
    return 2 * sum / DENSE_POINTS;
}

static double dense_favg_artistic(double face, double edge, double shape)
{
    double sum = 0;
    for (int i = 0; i < DENSE_POINTS; i++) {
        double mu = (i + 0.5) / DENSE_POINTS;
        sum += (face + (edge - face) * pow(1 - mu, shape)) * mu;
    }
    return 2 * sum / DENSE_POINTS;
}

static double dense_favg_conductor(float n, float k)
{
    double sum = 0;
    for (int i = 0; i < DENSE_POINTS; i++) {
        double mu = (i + 0.5) / DENSE_POINTS;
        sum += fresnel_conductor((float)mu, rgb_gray(n), rgb_gray(k)).r * mu;
    }
    return 2 * sum / DENSE_POINTS;
}

static void test_favg(void)
{
    const float etas[] = {1, 1.01f, 1.33f, 1.5f, 2.5f, 1 / 1.5f, 1 / 1.33f, 0.2f};
    for (size_t i = 0; i < sizeof etas / sizeof etas[0]; i++)
        CHECK_NEAR(energy_favg_dielectric(etas[i]), dense_favg_dielectric(etas[i]), FAVG_TOL);
    const float shapes[] = {5, 1, 0.2f, 20};
    for (size_t i = 0; i < sizeof shapes / sizeof shapes[0]; i++)
        CHECK_NEAR(energy_favg_artistic(0.04f, 0.9f, shapes[i]),
                   dense_favg_artistic(0.04, 0.9, shapes[i]), FAVG_TOL);
    /* gold and aluminium at about 550 nm, and an index-matched conductor */
    const float nk[][2] = {{0.43f, 2.45f}, {0.96f, 6.69f}, {1, 0}};
    for (size_t i = 0; i < sizeof nk / sizeof nk[0]; i++)
        CHECK_NEAR(energy_favg_conductor(rgb_gray(nk[i][0]), rgb_gray(nk[i][1])).g,
                   dense_favg_conductor(nk[i][0], nk[i][1]), FAVG_TOL);
    CHECK_NEAR(energy_kc_fresnel_factor(1, 0.4f), 1, 1e-6); /* white: full compensation */
}

/* The slices (energy.h) the lobes look up at run time. The coat slice is
 * the bilinear table lookup regrouped: equal up to rounding. The ms slice
 * interpolates across alpha by Catmull-Rom: at the nodes it is the table;
 * between them it must stay within the table's own tolerance of a fresh
 * simulation and, summed over mid-cell points, be closer to it than the
 * bilinear table (the reason it exists). */
static void test_slices(void)
{
    for (int ndf = 0; ndf < 2; ndf++)
        for (float a = 0.002f; a <= 1; a *= 1.7f)
            for (float eta = 1; eta <= 3.2f; eta += 0.27f) {
                energy_slice r = energy_slice_coat_reflected(ndf, a, eta);
                for (float mu = 0; mu <= 1; mu += 0.0625f)
                    CHECK_NEAR(energy_slice_eval(&r, mu), energy_coat_reflected(ndf, mu, a, eta),
                               2e-6);
            }
    for (int ndf = 0; ndf < 2; ndf++)
        for (int j = 0; j < ENERGY_N_ALPHA; j += 5) {
            float a = (float)energy_alpha_node(j), eavg;
            energy_slice e = energy_slice_ms(ndf, a, &eavg);
            CHECK_NEAR(eavg, energy_ms_Eavg(ndf, a), 2e-6);
            for (float mu = 0; mu <= 1; mu += 0.125f)
                CHECK_NEAR(energy_slice_eval(&e, mu), energy_ms_E(ndf, mu, a), 2e-6);
        }
    static const point mid[] = {
        {FIT_GGX, 1, 0.0f, 0},         {FIT_GGX, 0.5f, 0.0f, 0},      {FIT_GGX, 0.2f, 0.0f, 0},
        {FIT_BECKMANN, 1, 0.0f, 0},    {FIT_BECKMANN, 0.5f, 0.0f, 0}, {FIT_BECKMANN, 0.2f, 0.0f, 0},
    };
    const int cells[] = {9, 15, 21, 27}; /* r = (j + 0.5) / 31 */
    double err_slice = 0, err_table = 0;
    for (size_t i = 0; i < sizeof mid / sizeof mid[0]; i++)
        for (size_t c = 0; c < sizeof cells / sizeof cells[0]; c++) {
            float r = (cells[c] + 0.5f) / (ENERGY_N_ALPHA - 1), a = r * r, eavg;
            fit_result sim = simulate(mid[i].ndf, mid[i].mu, a, 0, 0);
            energy_slice e = energy_slice_ms(mid[i].ndf, a, &eavg);
            float vs = energy_slice_eval(&e, mid[i].mu);
            compare(mid[i].ndf == FIT_GGX ? "ms_E_ggx" : "ms_E_beckmann", mid[i].mu, 0, vs,
                    &sim.E);
            err_slice += fabs(vs - sim.E.mean);
            err_table += fabs(energy_ms_E(mid[i].ndf, mid[i].mu, a) - sim.E.mean);
        }
    printf("INFO mid-cell |E - simulation| summed over 24 points: Catmull-Rom slice %.2e, "
           "bilinear table %.2e\n", err_slice, err_table);
    CHECK_MSG(err_slice < err_table, "slice %.3e not closer than the table %.3e", err_slice,
              err_table);
}

/* A specular lobe's energy average (specular.c, used by the Kelemen form of
 * the layer attenuation) against dense quadrature of its own directional
 * energy: an error d in it moves the energy of a Lambertian beneath by
 * d / (1 - Eavg) relative, so it must stay below 1e-3 for the 0.5 %
 * coat target (1 - Eavg >= 0.2 for every coat here). */
static void test_energy_average(void)
{
    static const char *cases[] = {
        "clearcoatFaceColor=0.04;clearcoatEdgeColor=1;clearcoatRoughness=0.3",
        "clearcoatFaceColor=0.04;clearcoatEdgeColor=1;clearcoatRoughness=0.05",
        "clearcoatFaceColor=0.2,0.1,0.05;clearcoatEdgeColor=0.9,0.6,0.3;clearcoatFresnelShape=2;"
        "clearcoatRoughness=0.5",
        "clearcoatFaceColor=0.04;clearcoatEdgeColor=1;clearcoatFresnelShape=12;clearcoatRoughness=0.8",
        "clearcoatFresnelMode=physical;clearcoatFaceColor=1;clearcoatIor=1.5;clearcoatRoughness=0.3",
        "clearcoatFresnelMode=physical;clearcoatFaceColor=1;clearcoatIor=1.5;clearcoatRoughness=0.3;"
        "specularEnergyCompensation=1",
        "clearcoatFresnelMode=physical;clearcoatFaceColor=1;clearcoatIor=1.8;"
        "clearcoatExtinctionCoeff=2;clearcoatRoughness=0.4",
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mtl_block b;
        mtl_error err;
        char settings[512];
        snprintf(settings, sizeof settings, "%s;clearcoatEnergyCompensation=1", cases[i]);
        CHECK_MSG(ref_block_make(&b, settings, &err) == 0, "%s: %s", settings, err.message);
        specular_state st;
        CHECK(specular_setup(&st, &b.params, SPECULAR_CLEARCOAT) != 0);
        CHECK(st.atten == 1);
        const int n = 20000;
        double sum[3] = {0, 0, 0};
        for (int k = 0; k < n; k++) {
            double t = (k + 0.5) / n, mu = t * t; /* dmu = 2 t dt: resolves grazing */
            rgb e = specular_energy(&st, (float)mu);
            sum[0] += e.r * mu * 2 * t, sum[1] += e.g * mu * 2 * t, sum[2] += e.b * mu * 2 * t;
        }
        double dense[3] = {2 * sum[0] / n, 2 * sum[1] / n, 2 * sum[2] / n};
        float got[3] = {st.energy_avg.r, st.energy_avg.g, st.energy_avg.b};
        for (int c = 0; c < 3; c++)
            CHECK_MSG(fabs(got[c] - dense[c]) <= 1e-3, "%s channel %d: Eavg %.5f, quadrature %.5f",
                      cases[i], c, got[c], dense[c]);
        printf("INFO energy average %zu: %.5f (quadrature %.5f)\n", i, got[1], dense[1]);
    }
}

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Cost per lookup (information, not a verdict: it depends on the machine
 * and the build). */
static void report_speed(void)
{
    const int n = 1 << 20;
    volatile float sink = 0;
    double t0 = seconds();
    for (int i = 0; i < n; i++)
        sink += energy_ms_E(MTL_NDF_GGX, (float)(i & 1023) / 1024, (float)(i >> 10) / 1024);
    double t1 = seconds();
    for (int i = 0; i < n; i++)
        sink += energy_coat_reflected(MTL_NDF_GGX, (float)(i & 1023) / 1024,
                                      (float)(i >> 10) / 1024, 1 + (float)(i & 255) / 128);
    double t2 = seconds();
    printf("INFO lookup cost: energy_ms_E %.1f ns, energy_coat_reflected %.1f ns\n",
           1e9 * (t1 - t0) / n, 1e9 * (t2 - t1) / n);
    (void)sink;
}

/* The trapped-light table (energy_trap_table, tools/fit/trap.h) against a
 * fresh run of its walk: glossy and rough bases, normal to grazing, a
 * faint and a dense coat; plus its limits (eta 1 traps nothing, the mirror
 * row is F(mu')). Walks scale with MTL_STAT_SCALE. */
static void test_trap_table(void)
{
    static const point pts[] = {
        {FIT_GGX, 1, 0.09f, 1.5f},       {FIT_GGX, 0.4f, 0.09f, 1.5f},
        {FIT_GGX, 0.1f, 0.3f, 1.5f},     {FIT_GGX, 0.55f, 0.02f, 2.2f},
        {FIT_BECKMANN, 0.4f, 0.12f, 1.5f}, {FIT_BECKMANN, 0.05f, 0.6f, 1.33f},
        {FIT_BECKMANN, 0.8f, 0.04f, 2.8f}, {FIT_GGX, 0.3f, 1, 1.1f},
    };
    long walks = 1L << (sim_log2n() + 2);
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        const point *p = &pts[i];
        trap_case c = {p->ndf, p->mu, p->alpha, p->eta, ENERGY_TRAP_RHO, 0, 0};
        trap_result r;
        trap_simulate(&c, walks, 0x7a9 + i, &r);
        float row[ENERGY_N_MU];
        energy_trap_row(p->ndf, p->alpha, p->eta, row);
        fit_value sim = {r.D, r.D_se};
        const energy_fit_stat *st = &energy_trap_stats[p->ndf == FIT_GGX ? 1 : 0];
        double fit = p->mu >= 0.1f ? (p->eta >= ENERGY_TYPICAL_ETA ? st->worst_typical
                                                                   : st->worst_mu01)
                                   : st->worst;
        /* the region's measured worst error (which includes the tool's own
         * noise at the check points) plus this walk's: the tool's largest
         * node standard error is an outlier cell's and would hide a bad table */
        double tol = fit + Z_LIMIT * sim.se, v = energy_trap_at(row, p->mu);
        CHECK_MSG(fabs(v - sim.mean) <= tol, "%s mu %g alpha %g eta %g: table %.5f, walk %.5f "
                  "+- %.1e (tol %.2e)", st->name, p->mu, p->alpha, p->eta, v, sim.mean, sim.se,
                  tol);
        printf("trap %s mu %.2f alpha %.2f eta %.2f: table %.4f walk %.4f +- %.4f\n", st->name,
               p->mu, p->alpha, p->eta, v, sim.mean, sim.se);
    }
    float row[ENERGY_N_MU];
    energy_trap_row(FIT_GGX, 0.3f, 1.0f, row);
    for (int i = 0; i < ENERGY_N_MU; i++) CHECK_NEAR(row[i], 1, 1e-6);
    /* the mirror row at an IOR node: D = (1 - F) / (1 - rho F), F at mu' */
    double eta = energy_eta_node(6);
    energy_trap_row(FIT_GGX, 0, (float)eta, row);
    for (int i = 0; i < ENERGY_N_MU; i++) {
        double mu = energy_mu_node(i), s = sqrt(1 - mu * mu) / eta;
        double f = fit_fresnel(sqrt(1 - s * s), 1 / eta);
        CHECK_NEAR(row[i], (1 - f) / (1 - ENERGY_TRAP_RHO * f), 2e-5);
    }
}

/* The compensated base beneath a rough coat (energy_trap_ms_D and
 * energy_trap_ms_K1, mtl_fit_trap --table ms) against fresh walks with
 * other seeds at points between the nodes in every axis (coat roughness 0.05
 * to 0.5, glossy and rough bases, normal to grazing, IORs 1.1 to 2.8), by the
 * rule of test_trap_table; plus its limits: eta 1 traps nothing, the mirror
 * under the smooth coat is exact, coats rougher than the table's range take
 * its last node. */
typedef struct trap_ms_point { int ndf; float mu, alpha, eta, coat_r; } trap_ms_point;

static void test_trap_ms_table(void)
{
    static const trap_ms_point pts[] = {
        {FIT_GGX, 0.95f, 0.16f, 1.8f, 0.4f},  {FIT_GGX, 0.4f, 0.09f, 1.5f, 0.25f},
        {FIT_GGX, 0.15f, 0.3f, 1.5f, 0.1f},   {FIT_GGX, 0.6f, 0.02f, 2.2f, 0.3f},
        {FIT_BECKMANN, 0.4f, 0.12f, 1.5f, 0.25f}, {FIT_BECKMANN, 0.05f, 0.6f, 1.33f, 0.5f},
        {FIT_BECKMANN, 0.8f, 0.04f, 2.8f, 0.05f}, {FIT_GGX, 0.3f, 1, 1.1f, 0.45f},
    };
    long walks = 1L << (sim_log2n() + 2);
    double worst[2] = {0, 0};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        const trap_ms_point *p = &pts[i];
        trap_case c = {p->ndf, p->mu, p->alpha, p->eta, ENERGY_TRAP_RHO,
                       (double)p->coat_r * p->coat_r, 1};
        trap_result r;
        trap_simulate(&c, walks, 0x3c1 + 7 * i, &r);
        float D[ENERGY_N_MU], K1[ENERGY_N_MU];
        energy_trap_ms_rows(p->ndf, p->alpha, p->eta, p->coat_r * p->coat_r, D, K1);
        int n = p->ndf == FIT_GGX ? 1 : 0;
        for (int q = 0; q < 2; q++) {
            const energy_fit_stat *st = &energy_trap_ms_stats[2 * q + n];
            double fit = p->mu >= 0.1f ? (p->eta >= ENERGY_TYPICAL_ETA ? st->worst_typical
                                                                       : st->worst_mu01)
                                       : st->worst;
            double sim = q ? r.K1 : r.D, se = q ? r.K1_se : r.D_se;
            double v = energy_trap_at(q ? K1 : D, p->mu), tol = fit + Z_LIMIT * se;
            worst[q] = fmax(worst[q], fabs(v - sim));
            CHECK_MSG(fabs(v - sim) <= tol, "%s mu %g alpha %g eta %g coat r %g: table %.5f, "
                      "walk %.5f +- %.1e (tol %.2e)", st->name, p->mu, p->alpha, p->eta,
                      p->coat_r, v, sim, se, tol);
            printf("trap %s mu %.2f alpha %.2f eta %.2f coat r %.2f: table %.4f walk %.4f "
                   "+- %.4f (tol %.4f)\n", st->name, p->mu, p->alpha, p->eta, p->coat_r, v, sim,
                   se, tol);
        }
    }
    printf("INFO trap ms: largest |table - walk| D %.4f, K1 %.4f\n", worst[0], worst[1]);
    float D[ENERGY_N_MU], K1[ENERGY_N_MU], D2[ENERGY_N_MU], K2[ENERGY_N_MU];
    energy_trap_ms_rows(FIT_GGX, 0.3f, 1.0f, 0.1f, D, K1);
    for (int i = 0; i < ENERGY_N_MU; i++) {
        CHECK_NEAR(D[i], 1, 1e-6);
        CHECK_NEAR(K1[i], 0, 1e-6);
    }
    double eta = energy_eta_node(6);
    energy_trap_ms_rows(FIT_BECKMANN, 0, (float)eta, 0, D, K1);
    for (int i = 0; i < ENERGY_N_MU; i++) {
        double mu = energy_mu_node(i), s = sqrt(1 - mu * mu) / eta;
        double f = fit_fresnel(sqrt(1 - s * s), 1 / eta);
        CHECK_NEAR(D[i], (1 - f) / (1 - ENERGY_TRAP_RHO * f), 2e-5);
        CHECK_NEAR(K1[i], f, 2e-5);
    }
    float top = ENERGY_TRAP_COAT_R_MAX * ENERGY_TRAP_COAT_R_MAX;
    energy_trap_ms_rows(FIT_GGX, 0.2f, 1.6f, top, D, K1);
    energy_trap_ms_rows(FIT_GGX, 0.2f, 1.6f, 0.9f, D2, K2);
    for (int i = 0; i < ENERGY_N_MU; i++) {
        CHECK_NEAR(D2[i], D[i], 1e-6);
        CHECK_NEAR(K2[i], K1[i], 1e-6);
    }
}

int main(void)
{
    report_speed();
    test_ms_tables();
    test_dielectric_tables();
    test_transfer_table();
    test_schlick_tables();
    test_hostile_inputs();
    test_kulla_conty_furnace();
    test_favg();
    test_slices();
    test_energy_average();
    test_trap_table();
    test_trap_ms_table();
    return test_summary("test_fits");
}
