/*
 * tools/fit/fit_main.c - mtl_fit: simulates the energy-compensation tables
 * of runtime/src/lobes/energy.h, reports each table's worst and RMS error
 * against simulations at points it was not built from, and writes
 * energy_tables.c.
 *
 *   mtl_fit [-o energy_tables.c] [--threads N] [--seed S]
 *           [--node-log2n K] [--check-log2n K] [--replicates R]
 *
 * Without -o it only reports. The output depends on the seed and the sample
 * counts, not on the number of threads.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fit.h"

/* Defaults: 4 replicates of 2^13 Sobol' points per node and 2^12 per check
 * point keep the standard errors near 1e-5 to 1e-4, far below the
 * interpolation errors, in about 10 minutes on 2 cores. */
#define DEFAULT_NODE_LOG2N 13
#define DEFAULT_CHECK_LOG2N 12
#define DEFAULT_REPLICATES 4
#define DEFAULT_THREADS 2
#define COMMAND_MAX 1024
/* |z| above this in the VNDF-against-NDF cross-check is a sampler bug. */
#define SELFCHECK_MAX_Z 5.0

typedef struct options {
    const char *out;
    int threads;
    uint64_t seed;
    fit_budget budget;
} options;

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int parse(int argc, char **argv, options *o)
{
    o->out = NULL;
    o->threads = DEFAULT_THREADS;
    o->seed = 1;
    o->budget.node_log2_n = DEFAULT_NODE_LOG2N;
    o->budget.check_log2_n = DEFAULT_CHECK_LOG2N;
    o->budget.replicates = DEFAULT_REPLICATES;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v)
            return -1;
        if (!strcmp(a, "-o"))
            o->out = v;
        else if (!strcmp(a, "--threads"))
            o->threads = atoi(v);
        else if (!strcmp(a, "--seed"))
            o->seed = strtoull(v, NULL, 10);
        else if (!strcmp(a, "--node-log2n"))
            o->budget.node_log2_n = atoi(v);
        else if (!strcmp(a, "--check-log2n"))
            o->budget.check_log2_n = atoi(v);
        else if (!strcmp(a, "--replicates"))
            o->budget.replicates = atoi(v);
        else
            return -1;
        i++;
    }
    return 0;
}

/* The command line as it is recorded in the generated file. */
static void command_line(int argc, char **argv, char *buf, size_t size)
{
    const char *name = strrchr(argv[0], '/');
    snprintf(buf, size, "tools/fit/%s", name ? name + 1 : argv[0]);
    for (int i = 1; i < argc; i++) {
        size_t used = strlen(buf);
        snprintf(buf + used, size - used, " %s", argv[i]);
    }
}

static int run(const options *o, const char *command)
{
    static family fam[FIT_N_FAMILIES];
    energy_fit_stat stats[32];
    double t0 = seconds();
    double z = fit_selfcheck(o->seed);
    printf("self-check: largest |z| %.2f (limit %.1f)\n", z, SELFCHECK_MAX_Z);
    fit_families_init(fam);
    long n = fit_make_jobs(fam, &o->budget, o->seed, NULL);
    job *jobs = calloc((size_t)n, sizeof *jobs);
    if (!jobs)
        return 1;
    fit_make_jobs(fam, &o->budget, o->seed, jobs);
    printf("%ld simulations: nodes %d x 2^%d, checks %d x 2^%d Sobol' points, %d threads\n", n,
           o->budget.replicates, o->budget.node_log2_n, o->budget.replicates,
           o->budget.check_log2_n, o->threads);
    fit_run_jobs(jobs, n, o->threads);
    fit_assemble(fam, jobs, n);
    int ns = fit_report(fam, jobs, n, stats, 32);
    int rc = z > SELFCHECK_MAX_Z;
    if (o->out && !rc && fit_write_tables(o->out, command, fam, stats, ns) != 0) {
        fprintf(stderr, "mtl_fit: cannot write %s\n", o->out);
        rc = 1;
    }
    printf("%s in %.1f s\n", rc ? "FAILED" : (o->out ? "written" : "done"), seconds() - t0);
    free(jobs);
    return rc;
}

int main(int argc, char **argv)
{
    options o;
    char command[COMMAND_MAX];
    if (parse(argc, argv, &o) != 0) {
        fprintf(stderr, "usage: mtl_fit [-o energy_tables.c] [--threads N] [--seed S]\n"
                        "               [--node-log2n K] [--check-log2n K] [--replicates R]\n");
        return 2;
    }
    command_line(argc, argv, command, sizeof command);
    return run(&o, command);
}
