/*
 * tools/fit/fit_jobs.c - the simulations mtl_fit runs: one job per table
 * node, per check point (the centres of the cells, which the tables never
 * saw), and per checked average; fit_parallel (fit_pool.c) runs them.
 */
#include <math.h>
#include <stdatomic.h>
#include <string.h>

#include "fit.h"
#include "fit_pool.h"

static const struct {
    const char *name;
    int ndf;
    family_kind kind;
} family_list[FIT_N_FAMILIES] = {
    {"ms_beckmann", FIT_BECKMANN, FAMILY_MS},
    {"ms_ggx", FIT_GGX, FAMILY_MS},
    {"coat_beckmann", FIT_BECKMANN, FAMILY_OUTSIDE},
    {"coat_ggx", FIT_GGX, FAMILY_OUTSIDE},
    {"inside_ggx", FIT_GGX, FAMILY_INSIDE},
    {"transfer_beckmann", FIT_BECKMANN, FAMILY_TRANSFER},
    {"transfer_ggx", FIT_GGX, FAMILY_TRANSFER},
    {"schlick_beckmann", FIT_BECKMANN, FAMILY_SCHLICK},
    {"schlick_ggx", FIT_GGX, FAMILY_SCHLICK},
};

/* The families, in the order above (ms, coat, transfer and schlick indexed
 * by ndf). */
void fit_families_init(family *f)
{
    for (int i = 0; i < FIT_N_FAMILIES; i++) {
        memset(&f[i], 0, sizeof f[i]);
        f[i].name = family_list[i].name;
        f[i].ndf = family_list[i].ndf;
        f[i].kind = family_list[i].kind;
        f[i].n_eta = f[i].kind == FAMILY_MS || f[i].kind == FAMILY_TRANSFER ||
                             f[i].kind == FAMILY_SCHLICK
                         ? 1
                         : ENERGY_N_ETA;
    }
}

/* The simulated case of a family at (mu, alpha, eta >= 1). */
static fit_case family_case(const family *f, double mu, double alpha, double eta, int avg)
{
    /* Beckmann draws D(m) m.z: its tails are light, so that proposal has
     * finite variance and costs a sixth of the Newton-inverted Beckmann
     * VNDF (which the self-check compares it with). */
    int proposal = f->ndf == FIT_GGX ? FIT_PROPOSAL_VNDF : FIT_PROPOSAL_NDF;
    fit_case c = {f->ndf, proposal, mu, alpha, 0, avg, f->kind == FAMILY_TRANSFER,
                  f->kind == FAMILY_SCHLICK};
    if (f->kind == FAMILY_OUTSIDE)
        c.eta = eta;
    else if (f->kind == FAMILY_INSIDE)
        c.eta = 1 / eta;
    return c;
}

/* Append one job (when jobs is not NULL) and count it. */
static void add_job(job *jobs, long *n, const family *f, int fi, job_role role, int index,
                    double mu, double alpha, double eta, int log2_n, int reps, uint64_t seed)
{
    if (jobs) {
        job *j = &jobs[*n];
        memset(j, 0, sizeof *j);
        j->c = family_case(f, mu, alpha, eta, role == JOB_CHECK_AVG);
        j->role = role;
        j->family = fi;
        j->index = index;
        j->mu = (float)mu;
        j->alpha = (float)alpha;
        j->eta = (float)eta;
        j->log2_n = log2_n;
        j->replicates = reps;
        j->seed = fit_hash(seed ^ fit_hash((uint64_t)*n + 1));
    }
    (*n)++;
}

static double sqr_unit(double t) { return t * t; }

/* Node coordinate (t = node index, or index + 0.5 for a cell centre) to
 * a value: the inverses of energy_*_coord. */
static double mu_at(double t) { return sqr_unit(t / (ENERGY_N_MU - 1)); }
static double alpha_at(double t) { return sqr_unit(t / (ENERGY_N_ALPHA - 1)); }
static double eta_at(double t)
{
    return ENERGY_ETA_MIN + (double)(ENERGY_ETA_MAX - ENERGY_ETA_MIN) * sqr_unit(t / (ENERGY_N_ETA - 1));
}

/* Nodes with alpha > 0 (the alpha = 0 row is the smooth limit, exact). */
static void node_jobs(const family *f, int fi, const fit_budget *b, uint64_t seed, job *jobs,
                      long *n)
{
    for (int k = 0; k < f->n_eta; k++)
        for (int j = 1; j < ENERGY_N_ALPHA; j++)
            for (int i = 0; i < ENERGY_N_MU; i++)
                add_job(jobs, n, f, fi, JOB_NODE, (k * ENERGY_N_ALPHA + j) * ENERGY_N_MU + i,
                        energy_mu_node(i), energy_alpha_node(j), energy_eta_node(k),
                        b->node_log2_n, b->replicates, seed);
}

/* Cell centres in (mu, alpha, eta) for E; for the averages, alpha at the
 * nodes and centres and eta at the nodes and centres. The transfer tables
 * have no averages. */
static void check_jobs(const family *f, int fi, const fit_budget *b, uint64_t seed, job *jobs,
                       long *n)
{
    int ne = f->n_eta > 1 ? f->n_eta - 1 : 1;
    for (int k = 0; k < ne; k++)
        for (int j = 0; j + 1 < ENERGY_N_ALPHA; j++)
            for (int i = 0; i + 1 < ENERGY_N_MU; i++)
                add_job(jobs, n, f, fi, JOB_CHECK, -1, mu_at(i + 0.5), alpha_at(j + 0.5),
                        f->n_eta > 1 ? eta_at(k + 0.5) : 1, b->check_log2_n, b->replicates,
                        seed);
    if (f->kind == FAMILY_TRANSFER)
        return;
    int ne2 = f->n_eta > 1 ? 2 * f->n_eta - 1 : 1;
    for (int k = 0; k < ne2; k++)
        for (int j = 1; j < 2 * ENERGY_N_ALPHA - 1; j++)
            add_job(jobs, n, f, fi, JOB_CHECK_AVG, -1, 0, alpha_at(0.5 * j), eta_at(0.5 * k),
                    b->check_log2_n, b->replicates, seed);
}

long fit_make_jobs(const family *f, const fit_budget *b, uint64_t seed, job *jobs)
{
    long n = 0;
    for (int i = 0; i < FIT_FIRST_TRANSFER; i++)
        node_jobs(&f[i], i, b, seed, jobs, &n);
    for (int i = 0; i < FIT_FIRST_TRANSFER; i++)
        check_jobs(&f[i], i, b, seed, jobs, &n);
    for (int i = FIT_FIRST_TRANSFER; i < FIT_FIRST_SCHLICK; i++)
        node_jobs(&f[i], i, b, seed, jobs, &n);
    for (int i = FIT_FIRST_TRANSFER; i < FIT_FIRST_SCHLICK; i++)
        check_jobs(&f[i], i, b, seed, jobs, &n);
    for (int i = FIT_FIRST_SCHLICK; i < FIT_N_FAMILIES; i++)
        node_jobs(&f[i], i, b, seed, jobs, &n);
    for (int i = FIT_FIRST_SCHLICK; i < FIT_N_FAMILIES; i++)
        check_jobs(&f[i], i, b, seed, jobs, &n);
    return n;
}

/* ------------------------------------------------------------ threads -- */

typedef struct run_ctx {
    job *jobs;
    long n;
    atomic_long done;
} run_ctx;

static void run_one(void *ctx, long i)
{
    run_ctx *r = ctx;
    job *j = &r->jobs[i];
    fit_simulate(&j->c, j->log2_n, j->replicates, j->seed, &j->res);
    long d = atomic_fetch_add(&r->done, 1) + 1;
    if (d % (r->n / 20 + 1) == 0)
        fprintf(stderr, "mtl_fit: %ld / %ld simulations\n", d, r->n);
}

void fit_run_jobs(job *jobs, long n, int threads)
{
    run_ctx r = {jobs, n, 0};
    fit_parallel(n, threads, run_one, &r);
}
