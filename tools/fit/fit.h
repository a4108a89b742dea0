/*
 * tools/fit/fit.h - mtl_fit's pieces: the table families it simulates, the
 * job list run by the thread pool, and the writer of energy_tables.c.
 */
#ifndef MTL_FIT_H
#define MTL_FIT_H

#include <stdint.h>
#include <stdio.h>

#include "energy.h"
#include "fit_sim.h"

/* What a family of tables models. */
typedef enum family_kind {
    FAMILY_MS,       /* reflection with F = 1: E only */
    FAMILY_OUTSIDE,  /* dielectric seen from outside, eta >= 1: R and T */
    FAMILY_INSIDE,   /* dielectric seen from inside, relative IOR 1 / eta: E */
    FAMILY_TRANSFER, /* the compensated F = 1 lobe's layer transfer Phi_k */
    FAMILY_SCHLICK   /* reflection with F = (1 - wo.m)^5: E only, as ms */
} family_kind;

#define FIT_N_FAMILIES 9
/* Families from this index to FIT_FIRST_SCHLICK are the transfer tables:
 * their jobs run after every earlier family's, so that adding them left the
 * job seeds, and so the tables, of the earlier families unchanged. */
#define FIT_FIRST_TRANSFER 5
/* The Schlick edge tables, from this index to the end: their jobs run after
 * the transfer tables', for the same reason. */
#define FIT_FIRST_SCHLICK 7
#define FIT_TRANSFER_SIZE (ENERGY_N_ALPHA * ENERGY_N_MU * ENERGY_N_TRANSFER)
#define FIT_TABLE_SIZE (ENERGY_N_ETA * ENERGY_N_ALPHA * ENERGY_N_MU)
#define FIT_AVG_SIZE (ENERGY_N_ETA * ENERGY_N_ALPHA)

typedef struct family {
    const char *name;   /* "ggx", "beckmann", "coat_ggx", ... */
    int ndf;            /* FIT_GGX or FIT_BECKMANN */
    family_kind kind;
    int n_eta;          /* 1 for FAMILY_MS, _TRANSFER, _SCHLICK, else ENERGY_N_ETA */
    float R[FIT_TABLE_SIZE], T[FIT_TABLE_SIZE];       /* node values, [eta][alpha][mu] */
    float Ravg[FIT_AVG_SIZE], Tavg[FIT_AVG_SIZE];     /* from the tables, [eta][alpha] */
    float transfer[FIT_TRANSFER_SIZE]; /* FAMILY_TRANSFER: Phi_k, [alpha][mu][k] */
    double node_se;     /* largest standard error of a simulated node */
} family;

/* What a job's result is compared with after the tables are built. */
typedef enum job_role { JOB_NODE, JOB_CHECK, JOB_CHECK_AVG } job_role;

typedef struct job {
    fit_case c;
    job_role role;
    int family;         /* index into the family array */
    int index;          /* JOB_NODE: flat table index ([alpha][mu] for transfer) */
    float mu, alpha, eta;  /* the point (eta of the table, >= 1) */
    int log2_n, replicates;
    uint64_t seed;
    fit_result res;
} job;

/* Sample counts of the run. */
typedef struct fit_budget {
    int node_log2_n, check_log2_n, replicates;
} fit_budget;

/* fit_jobs.c */
void fit_families_init(family *f);
/* Fill jobs (if not NULL) and return how many there are. */
long fit_make_jobs(const family *f, const fit_budget *b, uint64_t seed, job *jobs);
/* Run every job on `threads` threads, with progress on stderr. */
void fit_run_jobs(job *jobs, long n, int threads);
/* Store the node results into the tables and compute the averages; the
 * transfer tables add their Kulla-Conty part from the ms tables. */
void fit_assemble(family *f, const job *jobs, long n);
/* Compare tables with the check jobs; print the report; fill stats. */
int fit_report(const family *f, const job *jobs, long n, energy_fit_stat *stats, int max_stats);
/* The proposals' cross-check (VNDF against NDF sampling); returns the
 * largest |difference| / combined standard error. */
double fit_selfcheck(uint64_t seed);

/* fit_write.c */
int fit_write_tables(const char *path, const char *command, const family *f,
                     const energy_fit_stat *stats, int n_stats);

#endif /* MTL_FIT_H */
