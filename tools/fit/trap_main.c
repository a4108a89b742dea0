/*
 * tools/fit/trap_main.c - mtl_fit_trap: simulates the light a dielectric
 * coat traps over a glossy base (trap.h) at the grid nodes of energy.h,
 * checks the interpolated table against simulations at the cell centres
 * (every second cell in eta and alpha, every cell in mu and in the coat's
 * roughness), prints the worst and RMS errors, and writes the table.
 *
 *   mtl_fit_trap [--table ss|ms] [-o FILE.c] [--walks N] [--threads T] [--seed S]
 *
 * --table ss (the default): energy_trap_table.c, a single-scattering base
 * beneath a smooth coat (D). --table ms: energy_trap_ms_table.c, the
 * compensated base beneath a coat of ENERGY_N_TRAP_COAT roughnesses (D and
 * K1).
 * Without -o it only reports. The output depends on the seed and the walk
 * count, not on the number of threads.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "energy.h"
#include "fit_pool.h"
#include "trap.h"

#define DEFAULT_WALKS 16384
#define DEFAULT_THREADS 2
#define DEFAULT_WALKS_MS 4096
/* nodes and checks of one coat roughness; checks at the centres of every
 * second cell in eta and alpha, all in mu */
#define N_SLICE (ENERGY_N_ETA * ENERGY_N_ALPHA * ENERGY_N_MU)
#define N_SLICE_CHECKS ((ENERGY_N_ETA / 2) * (ENERGY_N_ALPHA / 2) * (ENERGY_N_MU - 1))
#define COMMAND_MAX 1024

typedef struct point {
    trap_case c;
    uint64_t seed;
    trap_result r;
} point;

typedef struct run_ctx {
    point *p;
    long walks;
} run_ctx;

/* fit_parallel's work item: point i's walks. */
static void simulate_point(void *ctx, long i)
{
    const run_ctx *r = ctx;
    trap_simulate(&r->p[i].c, r->walks, r->p[i].seed, &r->p[i].r);
}

static void run_points(point *p, long n, long walks, int threads)
{
    run_ctx r = {p, walks};
    fit_parallel(n, threads, simulate_point, &r);
}

static const int ndfs[2] = {FIT_BECKMANN, FIT_GGX}; /* table index = MTL_NDF_* */

static double sqr(double x) { return x * x; }
static double mu_at(double t) { return sqr(t / (ENERGY_N_MU - 1)); }
static double alpha_at(double t) { return sqr(t / (ENERGY_N_ALPHA - 1)); }
static double eta_at(double t)
{
    return ENERGY_ETA_MIN + (double)(ENERGY_ETA_MAX - ENERGY_ETA_MIN) * sqr(t / (ENERGY_N_ETA - 1));
}

static double coat_at(double t)
{
    return sqr((double)ENERGY_TRAP_COAT_R_MAX * t / (ENERGY_N_TRAP_COAT - 1));
}

static void fill(point *p, int ndf, double mu, double alpha, double eta, double coat, int ms,
                 uint64_t seed)
{
    trap_case c = {ndf, mu, alpha, eta, ENERGY_TRAP_RHO, coat, ms};
    p->c = c;
    p->seed = seed;
}

/* Trilinear interpolation of table t ([eta][alpha][mu] of one ndf) at node
 * coordinates, as energy_trap_row and energy_row_at read it. */
static double table_at(const float *t, double x_eta, double x_alpha, double x_mu)
{
    int k, j, i;
    float te = energy_cell((float)x_eta, ENERGY_N_ETA, &k);
    float ta = energy_cell((float)x_alpha, ENERGY_N_ALPHA, &j);
    float tm = energy_cell((float)x_mu, ENERGY_N_MU, &i);
    double v = 0;
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++)
            for (int c = 0; c < 2; c++) {
                double w = (a ? te : 1 - te) * (b ? ta : 1 - ta) * (c ? tm : 1 - tm);
                v += w * t[((k + a) * ENERGY_N_ALPHA + j + b) * ENERGY_N_MU + i + c];
            }
    return v;
}

/* table_at of the slice pair around the coat coordinate x_coat of a
 * [coat][eta][alpha][mu] table, as energy_trap_ms_rows reads it. */
static double table4_at(const float *t, double x_coat, double x_eta, double x_alpha,
                        double x_mu)
{
    int c;
    float tc = energy_cell((float)x_coat, ENERGY_N_TRAP_COAT, &c);
    double a = table_at(t + (long)c * N_SLICE, x_eta, x_alpha, x_mu);
    double b = table_at(t + (long)(c + 1) * N_SLICE, x_eta, x_alpha, x_mu);
    return a + tc * (b - a);
}

/* Print the array `name` of n_coat slices per ndf, 5 decimals. */
static void write_array(FILE *fp, const char *decl, const float *table, int n_coat)
{
    fprintf(fp, "%s = {\n", decl);
    for (int n = 0; n < 2; n++) {
        fprintf(fp, "  {\n");
        for (int q = 0; q < n_coat; q++) {
            if (n_coat > 1) fprintf(fp, "   {\n");
            for (int k = 0; k < ENERGY_N_ETA; k++) {
                fprintf(fp, "    {\n");
                for (int j = 0; j < ENERGY_N_ALPHA; j++) {
                    fprintf(fp, "      {");
                    for (int i = 0; i < ENERGY_N_MU; i++)
                        fprintf(fp, "%s%.5ff,", i % 8 ? " " : "\n        ",
                                table[(((long)(n * n_coat + q) * ENERGY_N_ETA + k) *
                                           ENERGY_N_ALPHA + j) * ENERGY_N_MU + i]);
                    fprintf(fp, "\n      },\n");
                }
                fprintf(fp, "    },\n");
            }
            if (n_coat > 1) fprintf(fp, "   },\n");
        }
        fprintf(fp, "  },\n");
    }
    fprintf(fp, "};\n\n");
}

/* Print the stats array `decl` of n entries. */
static void write_stats(FILE *fp, const char *decl, const energy_fit_stat *st, int n)
{
    fprintf(fp, "%s = {\n", decl);
    for (int i = 0; i < n; i++)
        fprintf(fp, "    {\"%s\", %.3ef, %.3ef, %.3ef, %.3ef, %.3ef},\n", st[i].name, st[i].worst,
                st[i].rms, st[i].worst_mu01, st[i].worst_typical, st[i].sim_stderr);
    fprintf(fp, "};\n");
}

/* The temporary file PATH.tmp (its name into tmp) for writing, or NULL. */
static FILE *open_temp(const char *path, char *tmp, size_t size)
{
    if ((size_t)snprintf(tmp, size, "%s.tmp", path) >= size)
        return NULL;
    return fopen(tmp, "w");
}

/* Close the temporary file tmp and rename it over path; -1 (and tmp
 * removed) when writing or the rename failed. */
static int finish_file(FILE *fp, const char *tmp, const char *path)
{
    int bad = ferror(fp);
    bad |= fclose(fp) != 0;
    if (bad || rename(tmp, path) != 0) {
        remove(tmp);
        return -1;
    }
    return 0;
}

/* energy_trap_ms_table.c: D and K1 of the compensated base under a rough
 * coat, and their four stats. */
static int write_ms_file(const char *path, const char *command, const float *D, const float *K1,
                         const energy_fit_stat *st)
{
    char tmp[4096];
    FILE *fp = open_temp(path, tmp, sizeof tmp);
    if (!fp)
        return -1;
    fprintf(fp, "/*\n * runtime/src/lobes/energy_trap_ms_table.c - GENERATED by tools/fit "
                "(mtl_fit_trap --table ms);\n * do not edit.\n *\n * Command (from the build "
                "directory):\n *   %s\n *\n * energy_trap_ms_D and energy_trap_ms_K1 of "
                "energy.h: the model in tools/fit/trap.h,\n * errors in tools/fit/README.md.\n"
                " */\n#include \"energy.h\"\n\n", command);
    write_array(fp, "const float energy_trap_ms_D[2][ENERGY_N_TRAP_COAT][ENERGY_N_ETA]"
                    "[ENERGY_N_ALPHA][ENERGY_N_MU]", D, ENERGY_N_TRAP_COAT);
    write_array(fp, "const float energy_trap_ms_K1[2][ENERGY_N_TRAP_COAT][ENERGY_N_ETA]"
                    "[ENERGY_N_ALPHA][ENERGY_N_MU]", K1, ENERGY_N_TRAP_COAT);
    fprintf(fp, "/* Worst and RMS |table - simulation| at the cell centres, the worst over "
                "mu >= 0.1,\n * over mu >= 0.1 and eta >= ENERGY_TYPICAL_ETA, and the largest "
                "standard error\n * of the node simulations: D beckmann, D ggx, K1 beckmann, K1 "
                "ggx. */\n");
    write_stats(fp, "const energy_fit_stat energy_trap_ms_stats[4]", st, 4);
    return finish_file(fp, tmp, path);
}

/* energy_trap_table.c: D of the single-scattering base under a smooth coat
 * (one slice per ndf), and its two stats. */
static int write_file(const char *path, const char *command, const float *table,
                      const energy_fit_stat *st)
{
    char tmp[4096];
    FILE *fp = open_temp(path, tmp, sizeof tmp);
    if (!fp)
        return -1;
    fprintf(fp, "/*\n * runtime/src/lobes/energy_trap_table.c - GENERATED by tools/fit "
                "(mtl_fit_trap); do not\n * edit.\n *\n * Command (from the build directory):\n"
                " *   %s\n *\n * energy_trap_table of energy.h: the model in tools/fit/trap.h, "
                "errors in\n * tools/fit/README.md.\n */\n#include \"energy.h\"\n\n",
            command);
    write_array(fp, "const float energy_trap_table[2][ENERGY_N_ETA][ENERGY_N_ALPHA][ENERGY_N_MU]",
                table, 1);
    fprintf(fp, "/* Worst and RMS |table - simulation| at the cell centres, the worst over "
                "mu >= 0.1,\n * over mu >= 0.1 and eta >= ENERGY_TYPICAL_ETA, and the largest "
                "standard error\n * of the node simulations. */\n");
    write_stats(fp, "const energy_fit_stat energy_trap_stats[2]", st, 2);
    return finish_file(fp, tmp, path);
}

/* The errors of one quantity (get: D or K1 of a point) of one ndf's table
 * (n_coat slices) against the checks. */
static void measure(const char *name, const float *table, int n_coat, const point *nodes,
                    long n_nodes, const point *checks, long n_checks, int k1,
                    energy_fit_stat *st)
{
    double worst = 0, sq = 0, w01 = 0, wtyp = 0, se = 0;
    long cnt = 0;
    for (long q = 0; q < n_nodes; q++)
        se = fmax(se, k1 ? nodes[q].r.K1_se : nodes[q].r.D_se);
    for (long q = 0; q < n_checks; q++) {
        const point *c = &checks[q];
        if (c->c.alpha < MTL_DELTA_ALPHA) continue; /* the runtime's delta lobes */
        double xe = energy_eta_coord((float)c->c.eta), xa = energy_alpha_coord((float)c->c.alpha),
               xm = energy_mu_coord((float)c->c.mu);
        double tv = n_coat > 1
                        ? table4_at(table, energy_trap_coat_coord((float)c->c.coat_alpha), xe, xa, xm)
                        : table_at(table, xe, xa, xm);
        double e = fabs(tv - (k1 ? c->r.K1 : c->r.D));
        worst = fmax(worst, e), sq += e * e, cnt++;
        if (c->c.mu >= 0.1) w01 = fmax(w01, e);
        if (c->c.mu >= 0.1 && c->c.eta >= ENERGY_TYPICAL_ETA) wtyp = fmax(wtyp, e);
    }
    st->name = name;
    st->worst = (float)worst, st->rms = (float)sqrt(sq / (cnt ? cnt : 1));
    st->worst_mu01 = (float)w01, st->worst_typical = (float)wtyp;
    st->sim_stderr = (float)se;
    printf("%-20s worst %.2e  rms %.2e  worst mu>=0.1 %.2e  typical %.2e  node se %.1e\n",
           st->name, worst, st->rms, w01, wtyp, se);
}

int main(int argc, char **argv)
{
    const char *out = NULL;
    long walks = 0;
    int threads = DEFAULT_THREADS, ms = 0;
    uint64_t seed = 1;
    char command[COMMAND_MAX];
    const char *name = strrchr(argv[0], '/');
    snprintf(command, sizeof command, "tools/fit/%s", name ? name + 1 : argv[0]);
    for (int i = 1; i < argc; i++) {
        size_t used = strlen(command);
        snprintf(command + used, sizeof command - used, " %s", argv[i]);
    }
    for (int i = 1; i < argc; i += 2) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (v && !strcmp(a, "-o")) out = v;
        else if (v && !strcmp(a, "--walks")) walks = atol(v);
        else if (v && !strcmp(a, "--threads")) threads = atoi(v);
        else if (v && !strcmp(a, "--seed")) seed = strtoull(v, NULL, 10);
        else if (v && !strcmp(a, "--table") && (!strcmp(v, "ss") || !strcmp(v, "ms")))
            ms = !strcmp(v, "ms");
        else {
            fprintf(stderr, "usage: mtl_fit_trap [--table ss|ms] [-o FILE.c] [--walks N] "
                            "[--threads T] [--seed S]\n");
            return 2;
        }
    }
    if (walks <= 0) walks = ms ? DEFAULT_WALKS_MS : DEFAULT_WALKS;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    const int n_coat = ms ? ENERGY_N_TRAP_COAT : 1, n_coat_checks = ms ? ENERGY_N_TRAP_COAT - 1 : 1;
    const long n_all = 2L * n_coat * N_SLICE, m_all = 2L * n_coat_checks * N_SLICE_CHECKS;
    point *nodes = calloc((size_t)n_all, sizeof *nodes), *checks = calloc((size_t)m_all, sizeof *checks);
    float *table = calloc((size_t)n_all, sizeof *table), *k1 = calloc((size_t)n_all, sizeof *k1);
    if (!nodes || !checks || !table || !k1)
        return 1;
    long n = 0;
    for (int d = 0; d < 2; d++)
        for (int q = 0; q < n_coat; q++)
            for (int k = 0; k < ENERGY_N_ETA; k++)
                for (int j = 0; j < ENERGY_N_ALPHA; j++)
                    for (int i = 0; i < ENERGY_N_MU; i++, n++)
                        fill(&nodes[n], ndfs[d], energy_mu_node(i), energy_alpha_node(j),
                             energy_eta_node(k), ms ? energy_trap_coat_node(q) : 0, ms,
                             fit_hash(seed ^ fit_hash((uint64_t)n)));
    long m = 0;
    for (int d = 0; d < 2; d++)
        for (int q = 0; q < n_coat_checks; q++)
            for (int k = 0; k + 1 < ENERGY_N_ETA; k += 2)
                for (int j = 0; j + 1 < ENERGY_N_ALPHA; j += 2)
                    for (int i = 0; i + 1 < ENERGY_N_MU; i++, m++)
                        fill(&checks[m], ndfs[d], mu_at(i + 0.5), alpha_at(j + 0.5),
                             eta_at(k + 0.5), ms ? coat_at(q + 0.5) : 0, ms,
                             fit_hash(~seed ^ fit_hash((uint64_t)m)));
    printf("%s table: %ld node and %ld check simulations of %ld walks, %d threads\n",
           ms ? "ms" : "ss", n, m, walks, threads);
    fflush(stdout);
    run_points(nodes, n, walks, threads);
    run_points(checks, m, walks, threads);
    for (long q = 0; q < n; q++) {
        table[q] = (float)(floor(nodes[q].r.D * 1e5 + 0.5) / 1e5);
        k1[q] = (float)(floor(nodes[q].r.K1 * 1e5 + 0.5) / 1e5);
    }
    energy_fit_stat st[4];
    static const char *const names[2][4] = {{"trap_D_beckmann", "trap_D_ggx"},
                                            {"trap_ms_D_beckmann", "trap_ms_D_ggx",
                                             "trap_ms_K1_beckmann", "trap_ms_K1_ggx"}};
    const long nd = n / 2, md = m / 2;
    for (int d = 0; d < 2; d++) {
        int slot = d; /* in table order: beckmann, ggx (MTL_NDF_*) */
        measure(names[ms][slot], table + d * nd, n_coat, nodes + d * nd, nd, checks + d * md, md,
                0, &st[slot]);
        if (ms)
            measure(names[1][2 + slot], k1 + d * nd, n_coat, nodes + d * nd, nd,
                    checks + d * md, md, 1, &st[2 + slot]);
    }
    int rc = 0;
    if (out && (ms ? write_ms_file(out, command, table, k1, st)
                   : write_file(out, command, table, st)) != 0) {
        fprintf(stderr, "mtl_fit_trap: cannot write %s\n", out);
        rc = 1;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%s in %.1f s\n", rc ? "FAILED" : (out ? "written" : "done"),
           (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec));
    free(nodes), free(checks), free(table), free(k1);
    return rc;
}
