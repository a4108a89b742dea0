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
 * inside (R + T = F + (1 - F)); R = F(mu, eta), T = 1 - F from outside;
 * the mirror's E = (1 - mu)^5 for the Schlick edge term (m = n). */
static void smooth_row(family *f, int k)
{
    for (int i = 0; i < ENERGY_N_MU; i++) {
        if (f->kind == FAMILY_SCHLICK) {
            double x = 1 - energy_mu_node(i);
            f->R[flat(k, 0, i)] = rounded(x * x * x * x * x);
            f->T[flat(k, 0, i)] = 0;
            continue;
        }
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

/* -------------------------------------------------- transfer tables -- */

#define K_TRANSFER ENERGY_N_TRANSFER
/* Breakpoints of the Kulla-Conty integrand in s = sqrt(mu): the mu cells
 * of the E table and the kinks of the hats. */
#define TRANSFER_BREAKS (ENERGY_N_MU + K_TRANSFER)

static void sort_doubles(double *x, int n)
{
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && x[j - 1] > x[j]; j--) {
            double t = x[j];
            x[j] = x[j - 1];
            x[j - 1] = t;
        }
}

static double unit_clamp(double x) { return x > 0 ? (x < 1 ? x : 1) : 0; }

/* 4 int_0^1 (1 - E(s)) phi_k(s) s^3 ds = 2 int (1 - E(mu)) phi_k(mu) mu dmu
 * for the E row of ms at alpha coordinate y, as energy_ms_E interpolates
 * it. Between the breakpoints both factors are linear in s, the integrand
 * a quintic: 3-point Gauss-Legendre per piece is exact. */
static void kc_integrals(const family *ms, float y, double *out)
{
    static const double x[3] = {-0.77459666924148337704, 0, 0.77459666924148337704};
    static const double w[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    double b[TRANSFER_BREAKS];
    for (int i = 0; i < ENERGY_N_MU; i++)
        b[i] = (double)i / (ENERGY_N_MU - 1);
    for (int k = 0; k < K_TRANSFER; k++)
        b[ENERGY_N_MU + k] = (double)k / (K_TRANSFER - 1);
    sort_doubles(b, TRANSFER_BREAKS);
    for (int k = 0; k < K_TRANSFER; k++)
        out[k] = 0;
    for (int p = 0; p + 1 < TRANSFER_BREAKS; p++)
        for (int q = 0; q < 3 && b[p + 1] > b[p]; q++) {
            double h = b[p + 1] - b[p], s = b[p] + 0.5 * h * (1 + x[q]);
            float xs = (float)(s * (ENERGY_N_MU - 1));
            double e = unit_clamp(energy_lerp2(ms->R, ENERGY_N_MU, ENERGY_N_ALPHA, xs, y));
            for (int k = 0; k < K_TRANSFER; k++)
                out[k] += 0.5 * h * w[q] * 4 * (1 - e) * fit_transfer_basis(k, s * s) * s * s * s;
        }
}

/* The Kulla-Conty part of Phi_k at (mu_o, alpha) for F = 1:
 *   (1 - E(mu_o)) / (1 - Eavg) 2 int (1 - E(mu)) phi_k(mu) mu dmu,
 * the lobe of energy_ms_lobe: E and Eavg the written ms table (node
 * values, 5 decimals) interpolated as energy_ms_E and energy_ms_Eavg do,
 * and 0 where 1 - Eavg < ENERGY_MIN_ONE_MINUS_EAVG (energy_kc_lobe). */
static void kc_transfer(const family *ms, double mu_o, double alpha, double *out)
{
    float y = energy_alpha_coord((float)alpha);
    double eo = unit_clamp(energy_lerp2(ms->R, ENERGY_N_MU, ENERGY_N_ALPHA,
                                        energy_mu_coord((float)mu_o), y));
    double one_minus_avg = 1 - unit_clamp(energy_lerp1(ms->Ravg, ENERGY_N_ALPHA, y));
    kc_integrals(ms, y, out);
    for (int k = 0; k < K_TRANSFER; k++)
        out[k] = one_minus_avg >= ENERGY_MIN_ONE_MINUS_EAVG ? (1 - eo) / one_minus_avg * out[k]
                                                            : 0;
}

/* Phi_k of a transfer job: its simulated single scattering plus the
 * deterministic Kulla-Conty part; *se the largest standard error. */
static void transfer_simulated(const family *f, const job *j, double *phi, double *se)
{
    kc_transfer(&f[f[j->family].ndf], j->c.mu, j->c.alpha, phi);
    *se = 0;
    for (int k = 0; k < K_TRANSFER; k++) {
        phi[k] += j->res.bin[k].mean;
        *se = fmax(*se, j->res.bin[k].se);
    }
}

/* The transfer nodes, once the ms tables they use are complete. The
 * alpha = 0 row is the mirror: Phi_k = phi_k(mu_o). */
static void transfer_assemble(family *f, const job *jobs, long n)
{
    for (long i = 0; i < n; i++) {
        const job *j = &jobs[i];
        family *g = &f[j->family];
        if (j->role != JOB_NODE || g->kind != FAMILY_TRANSFER)
            continue;
        double phi[K_TRANSFER], se;
        transfer_simulated(f, j, phi, &se);
        for (int k = 0; k < K_TRANSFER; k++)
            g->transfer[(long)j->index * K_TRANSFER + k] = rounded(phi[k]);
        g->node_se = fmax(g->node_se, se);
    }
    for (int fi = FIT_FIRST_TRANSFER; fi < FIT_FIRST_SCHLICK; fi++)
        for (int i = 0; i < ENERGY_N_MU; i++)
            for (int k = 0; k < K_TRANSFER; k++)
                f[fi].transfer[(long)i * K_TRANSFER + k] =
                    rounded(fit_transfer_basis(k, energy_mu_node(i)));
}

void fit_assemble(family *f, const job *jobs, long n)
{
    for (long i = 0; i < n; i++) {
        const job *j = &jobs[i];
        family *g = &f[j->family];
        if (j->role != JOB_NODE || g->kind == FAMILY_TRANSFER)
            continue;
        int split = g->kind == FAMILY_OUTSIDE;
        g->R[j->index] = rounded(split ? j->res.R.mean : j->res.E.mean);
        g->T[j->index] = split ? rounded(j->res.T.mean) : 0;
        double se = fmax(j->res.R.se, fmax(j->res.T.se, j->res.E.se));
        g->node_se = fmax(g->node_se, se);
    }
    for (int i = 0; i < FIT_N_FAMILIES; i++) {
        if (f[i].kind == FAMILY_TRANSFER)
            continue;
        for (int k = 0; k < f[i].n_eta; k++)
            smooth_row(&f[i], k);
        family_averages(&f[i]);
    }
    transfer_assemble(f, jobs, n);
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

/* The Schlick edge tables' views, reported (and their stats written) after
 * the transfer tables', so the earlier stat rows keep their places. */
static const view schlick_views[] = {
    {"schlick_E_beckmann", FIT_FIRST_SCHLICK, 0, 0},
    {"schlick_E_ggx", FIT_FIRST_SCHLICK + 1, 0, 0},
    {"schlick_Eavg_beckmann", FIT_FIRST_SCHLICK, 0, 1},
    {"schlick_Eavg_ggx", FIT_FIRST_SCHLICK + 1, 0, 1},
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
    double sum2;        /* of the errors outside the first alpha cell */
    long count;
} view_errors;

/* Count the error e of check job j into r; typical_eta: j's IOR is typical
 * (or the table has none); average: a check of an average (any mu). */
static void tally_error(view_errors *r, const job *j, float e, int typical_eta, int average)
{
    if (in_delta_cell(j)) {
        r->worst_delta_cell = fmaxf(r->worst_delta_cell, e);
        return;
    }
    r->sum2 += (double)e * e;
    r->count++;
    if (e > r->s.worst) {
        r->s.worst = e;
        r->worst_at = j;
    }
    int mu01 = average || j->mu >= 0.1f;
    if (mu01 && e > r->s.worst_mu01) {
        r->s.worst_mu01 = e;
        r->worst_mu01_at = j;
    }
    if (mu01 && typical_eta)
        r->s.worst_typical = fmaxf(r->s.worst_typical, e);
}

/* Worst and RMS error of one view over its check jobs. */
static view_errors view_stat(const family *f, const view *v, const job *jobs, long n)
{
    view_errors r = {{v->name, 0, 0, 0, 0, (float)f[v->family].node_se}, 0, NULL, NULL, 0, 0};
    for (long i = 0; i < n; i++) {
        const job *j = &jobs[i];
        if (j->family != v->family || j->role != (v->average ? JOB_CHECK_AVG : JOB_CHECK))
            continue;
        double mean, se;
        simulated(&f[v->family], v, j, &mean, &se);
        float e = (float)fabs(table_value(&f[v->family], v, j) - mean);
        r.s.sim_stderr = fmaxf(r.s.sim_stderr, (float)se);
        tally_error(&r, j, e, f[v->family].n_eta == 1 || j->eta >= ENERGY_TYPICAL_ETA,
                    v->average);
    }
    r.s.rms = r.count ? (float)sqrt(r.sum2 / r.count) : 0;
    return r;
}

/* The transfer table of f at (mu, alpha): bilinear in the grid coordinates
 * of energy.h for each basis function, as energy_lerp2 interpolates the
 * other tables. */
static void transfer_value(const family *f, float mu, float alpha, float *out)
{
    int i, j;
    float tx = energy_cell(energy_mu_coord(mu), ENERGY_N_MU, &i);
    float ty = energy_cell(energy_alpha_coord(alpha), ENERGY_N_ALPHA, &j);
    const float *r0 = f->transfer + ((long)j * ENERGY_N_MU + i) * K_TRANSFER;
    const float *r1 = r0 + ENERGY_N_MU * K_TRANSFER;
    for (int k = 0; k < K_TRANSFER; k++) {
        float a = r0[k] + tx * (r0[k + K_TRANSFER] - r0[k]);
        float b = r1[k] + tx * (r1[k + K_TRANSFER] - r1[k]);
        out[k] = a + ty * (b - a);
    }
}

/* Worst and RMS error of transfer family fi over its check jobs, every
 * basis function counted. */
static view_errors transfer_stat(const family *f, int fi, const job *jobs, long n)
{
    view_errors r = {{f[fi].name, 0, 0, 0, 0, (float)f[fi].node_se}, 0, NULL, NULL, 0, 0};
    for (long i = 0; i < n; i++) {
        const job *j = &jobs[i];
        if (j->family != fi || j->role != JOB_CHECK)
            continue;
        double phi[K_TRANSFER], se;
        float table[K_TRANSFER];
        transfer_simulated(f, j, phi, &se);
        transfer_value(&f[fi], j->mu, j->alpha, table);
        r.s.sim_stderr = fmaxf(r.s.sim_stderr, (float)se);
        for (int k = 0; k < K_TRANSFER; k++)
            tally_error(&r, j, (float)fabs(table[k] - phi[k]), 1, 0);
    }
    r.s.rms = r.count ? (float)sqrt(r.sum2 / r.count) : 0;
    return r;
}

/* The worst error of transfer family fi over check points with alpha at
 * least 0.01 and 0.1: how much of it is the near-mirror lobes, whose
 * Phi_k(mu_o) -> phi_k(mu_o) has kinks at t = k / (K_TRANSFER - 1) inside
 * the mu cells. */
static void transfer_band_report(const family *f, int fi, const job *jobs, long n)
{
    static const float bands[2] = {0.01f, 0.1f};
    double worst[2] = {0, 0};
    for (long i = 0; i < n; i++) {
        const job *j = &jobs[i];
        if (j->family != fi || j->role != JOB_CHECK)
            continue;
        double phi[K_TRANSFER], se;
        float table[K_TRANSFER];
        transfer_simulated(f, j, phi, &se);
        transfer_value(&f[fi], j->mu, j->alpha, table);
        for (int k = 0; k < K_TRANSFER; k++)
            for (int b = 0; b < 2; b++)
                if (j->alpha >= bands[b])
                    worst[b] = fmax(worst[b], fabs(table[k] - phi[k]));
    }
    printf("%-24s worst at alpha >= %g: %.2e, alpha >= %g: %.2e\n", f[fi].name,
           (double)bands[0], worst[0], (double)bands[1], worst[1]);
}

/* Largest |sum_k Phi_k - 1| of a transfer table's nodes with alpha >=
 * MTL_DELTA_ALPHA, over all mu and over mu >= 0.1, printed with where. */
static void transfer_sum_report(const family *f)
{
    double worst[2] = {0, 0};
    int at[2][2] = {{0, 0}, {0, 0}};
    for (int j = 1; j < ENERGY_N_ALPHA; j++)
        for (int i = 0; i < ENERGY_N_MU; i++) {
            double sum = 0;
            for (int k = 0; k < K_TRANSFER; k++)
                sum += f->transfer[((long)j * ENERGY_N_MU + i) * K_TRANSFER + k];
            for (int m = 0; m < 2; m++)
                if ((m == 0 || energy_mu_node(i) >= 0.1) && fabs(sum - 1) > worst[m]) {
                    worst[m] = fabs(sum - 1);
                    at[m][0] = i, at[m][1] = j;
                }
        }
    printf("%-24s |sum_k Phi_k - 1| at the nodes: worst %.2e (%.3g, %.3g), mu>=0.1 %.2e "
           "(%.3g, %.3g)\n", f->name, worst[0], energy_mu_node(at[0][0]),
           energy_alpha_node(at[0][1]), worst[1], energy_mu_node(at[1][0]),
           energy_alpha_node(at[1][1]));
}

static void print_at(const job *j, int average)
{
    if (j)
        printf(" (%.3g, %.3g, %.3g)", average ? -1.0 : j->mu, j->alpha, j->eta);
}

static void print_row(const view_errors *r, int average)
{
    printf("%-24s %9.2e %9.2e %9.2e %9.2e %9.2e %9.2e ", r->s.name, r->s.worst, r->s.rms,
           r->s.worst_mu01, r->s.worst_typical, r->worst_delta_cell, r->s.sim_stderr);
    print_at(r->worst_at, average);
    print_at(r->worst_mu01_at, average);
    printf("\n");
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
    int ns = 0;
    for (int i = 0; i < nv && ns < max_stats; i++) {
        view_errors r = view_stat(f, &views[i], jobs, n);
        stats[ns++] = r.s;
        print_row(&r, views[i].average);
    }
    for (int fi = FIT_FIRST_TRANSFER; fi < FIT_FIRST_SCHLICK && ns < max_stats; fi++) {
        view_errors r = transfer_stat(f, fi, jobs, n);
        stats[ns++] = r.s;
        print_row(&r, 0);
    }
    int nsv = (int)(sizeof schlick_views / sizeof schlick_views[0]);
    for (int i = 0; i < nsv && ns < max_stats; i++) {
        view_errors r = view_stat(f, &schlick_views[i], jobs, n);
        stats[ns++] = r.s;
        print_row(&r, schlick_views[i].average);
    }
    for (int fi = FIT_FIRST_TRANSFER; fi < FIT_FIRST_SCHLICK; fi++) {
        transfer_band_report(f, fi, jobs, n);
        transfer_sum_report(&f[fi]);
    }
    return ns;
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
                fit_case c = {ndf, FIT_PROPOSAL_VNDF, pts[p][0], pts[p][1], etas[e], 0, 0, 0};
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
