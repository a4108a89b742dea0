/*
 * tools/fit/fit_check.c - from simulated nodes to tables, and the tables'
 * errors against simulations they were not built from.
 */
#include <math.h>
#include <string.h>

#include "fit.h"

/* Decimals written to energy_tables.c; the checks use the rounded values.
 * 1e-5 steps are below the simulation noise of the nodes. */
#define FIT_DECIMALS_SCALE 1e5

static float rounded(double x) { return (float)(floor(x * FIT_DECIMALS_SCALE + 0.5) / FIT_DECIMALS_SCALE); }

static long flat(int k, int j, int i) { return ((long)k * ENERGY_N_ALPHA + j) * ENERGY_N_MU + i; }

/* The alpha = 0 row: a smooth interface, exact. E = 1 without Fresnel or
 * inside (R + T = F + (1 - F)); R = F(mu, eta), T = 1 - F from outside. */
static void smooth_row(family *f, int k)
{
    for (int i = 0; i < ENERGY_N_MU; i++) {
        double F = fit_fresnel(energy_mu_node(i), energy_eta_node(k));
        int out = f->kind == FAMILY_OUTSIDE;
        f->R[flat(k, 0, i)] = out ? rounded(F) : 1;
        f->T[flat(k, 0, i)] = out ? rounded(1 - F) : 0;
    }
}

/* 2 int E mu dmu = 4 int E(s) s^3 ds for E linear in s = sqrt(mu) on each
 * cell: 3-point Gauss-Legendre per cell, exact for the degree-4 integrand. */
static double table_average(const float *row)
{
    static const double x[3] = {-0.77459666924148337704, 0, 0.77459666924148337704};
    static const double w[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    double h = 1.0 / (ENERGY_N_MU - 1), sum = 0;
    for (int i = 0; i + 1 < ENERGY_N_MU; i++)
        for (int q = 0; q < 3; q++) {
            double t = 0.5 * (1 + x[q]), s = (i + t) * h;
            double e = row[i] + t * (row[i + 1] - row[i]);
            sum += 0.5 * h * w[q] * 4 * e * s * s * s;
        }
    return sum;
}

static void family_averages(family *f)
{
    for (int k = 0; k < f->n_eta; k++)
        for (int j = 0; j < ENERGY_N_ALPHA; j++) {
            int a = k * ENERGY_N_ALPHA + j;
            f->Ravg[a] = rounded(table_average(&f->R[flat(k, j, 0)]));
            f->Tavg[a] = rounded(table_average(&f->T[flat(k, j, 0)]));
        }
}

void fit_assemble(family *f, const job *jobs, long n)
{
    for (long i = 0; i < n; i++) {
        const job *j = &jobs[i];
        if (j->role != JOB_NODE)
            continue;
        family *g = &f[j->family];
        int split = g->kind == FAMILY_OUTSIDE;
        g->R[j->index] = rounded(split ? j->res.R.mean : j->res.E.mean);
        g->T[j->index] = split ? rounded(j->res.T.mean) : 0;
        double se = fmax(j->res.R.se, fmax(j->res.T.se, j->res.E.se));
        g->node_se = fmax(g->node_se, se);
    }
    for (int i = 0; i < FIT_N_FAMILIES; i++) {
        for (int k = 0; k < f[i].n_eta; k++)
            smooth_row(&f[i], k);
        family_averages(&f[i]);
    }
}

/* ------------------------------------------------------------ report -- */

/* One checked quantity: which part of which family, directional or average. */
typedef struct view {
    const char *name;
    int family;
    int part;          /* 0: R (or E), 1: T, 2: R + T */
    int average;
} view;

static const view views[] = {
    {"ms_E_beckmann", 0, 0, 0},        {"ms_E_ggx", 1, 0, 0},
    {"coat_R_beckmann", 2, 0, 0},      {"coat_T_beckmann", 2, 1, 0},
    {"coat_R_ggx", 3, 0, 0},           {"coat_T_ggx", 3, 1, 0},
    {"dielectric_E_outside", 3, 2, 0}, {"dielectric_E_inside", 4, 0, 0},
    {"ms_Eavg_beckmann", 0, 0, 1},     {"ms_Eavg_ggx", 1, 0, 1},
    {"coat_Ravg_beckmann", 2, 0, 1},   {"coat_Tavg_beckmann", 2, 1, 1},
    {"coat_Ravg_ggx", 3, 0, 1},        {"coat_Tavg_ggx", 3, 1, 1},
    {"dielectric_Eavg_outside", 3, 2, 1}, {"dielectric_Eavg_inside", 4, 0, 1},
};

static float pick(int part, float r, float t) { return part == 0 ? r : (part == 1 ? t : r + t); }

/* The table's value of the view at a job's point, through the runtime's
 * own coordinate maps and interpolation (energy.h). */
static float table_value(const family *f, const view *v, const job *j)
{
    float x = energy_mu_coord(j->mu), y = energy_alpha_coord(j->alpha);
    float z = energy_eta_coord(j->eta);
    if (v->average) {
        if (f->n_eta == 1)
            return pick(v->part, energy_lerp1(f->Ravg, ENERGY_N_ALPHA, y),
                        energy_lerp1(f->Tavg, ENERGY_N_ALPHA, y));
        return pick(v->part, energy_lerp2(f->Ravg, ENERGY_N_ALPHA, f->n_eta, y, z),
                    energy_lerp2(f->Tavg, ENERGY_N_ALPHA, f->n_eta, y, z));
    }
    if (f->n_eta == 1)
        return pick(v->part, energy_lerp2(f->R, ENERGY_N_MU, ENERGY_N_ALPHA, x, y),
                    energy_lerp2(f->T, ENERGY_N_MU, ENERGY_N_ALPHA, x, y));
    return pick(v->part, energy_lerp3(f->R, ENERGY_N_MU, ENERGY_N_ALPHA, f->n_eta, x, y, z),
                energy_lerp3(f->T, ENERGY_N_MU, ENERGY_N_ALPHA, f->n_eta, x, y, z));
}

static void simulated(const family *f, const view *v, const job *j, double *mean, double *se)
{
    int split = f->kind == FAMILY_OUTSIDE;
    const fit_value *r = split ? &j->res.R : &j->res.E;
    const fit_value *val = v->part == 0 ? r : (v->part == 1 ? &j->res.T : &j->res.E);
    *mean = val->mean;
    *se = val->se;
}

/* Check points inside the first alpha cell (alpha < MTL_DELTA_ALPHA) are
 * reported apart: the runtime's lobes are delta lobes there and use no
 * table; the cell only joins the rough tables to the smooth limit. */
static int in_delta_cell(const job *j) { return j->alpha < MTL_DELTA_ALPHA; }

typedef struct view_errors {
    energy_fit_stat s;
    float worst_delta_cell;
    const job *worst_at, *worst_mu01_at;
} view_errors;

/* Worst and RMS error of one view over its check jobs. */
static view_errors view_stat(const family *f, const view *v, const job *jobs, long n)
{
    view_errors r = {{v->name, 0, 0, 0, 0, (float)f[v->family].node_se}, 0, NULL, NULL};
    double sum2 = 0;
    long count = 0;
    for (long i = 0; i < n; i++) {
        const job *j = &jobs[i];
        if (j->family != v->family || j->role != (v->average ? JOB_CHECK_AVG : JOB_CHECK))
            continue;
        double mean, se;
        simulated(&f[v->family], v, j, &mean, &se);
        float e = (float)fabs(table_value(&f[v->family], v, j) - mean);
        r.s.sim_stderr = fmaxf(r.s.sim_stderr, (float)se);
        if (in_delta_cell(j)) {
            r.worst_delta_cell = fmaxf(r.worst_delta_cell, e);
            continue;
        }
        sum2 += (double)e * e;
        count++;
        if (e > r.s.worst) {
            r.s.worst = e;
            r.worst_at = j;
        }
        int mu01 = v->average || j->mu >= 0.1f;
        if (mu01 && e > r.s.worst_mu01) {
            r.s.worst_mu01 = e;
            r.worst_mu01_at = j;
        }
        if (mu01 && (f[v->family].n_eta == 1 || j->eta >= ENERGY_TYPICAL_ETA))
            r.s.worst_typical = fmaxf(r.s.worst_typical, e);
    }
    r.s.rms = count ? (float)sqrt(sum2 / count) : 0;
    return r;
}

static void print_at(const job *j, int average)
{
    if (j)
        printf(" (%.3g, %.3g, %.3g)", average ? -1.0 : j->mu, j->alpha, j->eta);
}

int fit_report(const family *f, const job *jobs, long n, energy_fit_stat *stats, int max_stats)
{
    int nv = (int)(sizeof views / sizeof views[0]);
    printf("errors |table - simulation| at cell centres, alpha >= %g (worst at mu, alpha, eta; "
           "mu -1: average)\n", (double)MTL_DELTA_ALPHA);
    printf("typical: mu >= 0.1 and eta >= %.1f; alpha<1e-3: the first alpha cell, apart\n",
           (double)ENERGY_TYPICAL_ETA);
    printf("%-24s %9s %9s %9s %9s %9s %9s\n", "table", "worst", "rms", "mu>=0.1", "typical",
           "alpha<1e-3", "max se");
    for (int i = 0; i < nv && i < max_stats; i++) {
        view_errors r = view_stat(f, &views[i], jobs, n);
        stats[i] = r.s;
        printf("%-24s %9.2e %9.2e %9.2e %9.2e %9.2e %9.2e ", r.s.name, r.s.worst, r.s.rms,
               r.s.worst_mu01, r.s.worst_typical, r.worst_delta_cell, r.s.sim_stderr);
        print_at(r.worst_at, views[i].average);
        print_at(r.worst_mu01_at, views[i].average);
        printf("\n");
    }
    return nv < max_stats ? nv : max_stats;
}

/* --------------------------------------------------------- self-check -- */

double fit_selfcheck(uint64_t seed)
{
    static const double pts[][2] = {{0.3, 0.2}, {0.8, 0.6}, {0.05, 0.9}};
    static const double etas[] = {0, 1.5, 1 / 1.5};
    double worst = 0;
    for (int ndf = 0; ndf < 2; ndf++)
        for (int p = 0; p < 3; p++)
            for (int e = 0; e < 3; e++) {
                fit_case c = {ndf, FIT_PROPOSAL_VNDF, pts[p][0], pts[p][1], etas[e], 0};
                fit_result a, b;
                fit_simulate(&c, 14, 8, seed + 1, &a);
                c.proposal = FIT_PROPOSAL_NDF;
                fit_simulate(&c, 17, 8, seed + 2, &b);
                /* GGX's NDF-proposal transmission weight (wo.m) / (mu_o m.z)
                 * has infinite variance (D tends to a constant at m.z -> 0), so
                 * GGX compares the reflected part only. */
                const fit_value *va = ndf == FIT_GGX ? &a.R : &a.E;
                const fit_value *vb = ndf == FIT_GGX ? &b.R : &b.E;
                double z = fabs(va->mean - vb->mean) / hypot(va->se, vb->se);
                printf("self-check %-8s %s mu %.2f alpha %.2f eta %.3f: VNDF %.6f NDF %.6f "
                       "(|z| %.1f)\n", ndf ? "GGX" : "Beckmann", ndf ? "R  " : "R+T", c.mu,
                       c.alpha, c.eta, va->mean, vb->mean, z);
                worst = fmax(worst, z);
            }
    return worst;
}
