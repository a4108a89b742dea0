/*
 * tests/bench/pattern_bench.c - what a textured block's pattern program and
 * set-up cost per shading point, in wall time and in the thread's CPU time.
 *
 * `mtl bench` times with the wall clock, which on a loaded machine counts the
 * time the thread waits for a core. This benchmark times the same two calls
 * as its "pattern" and "setup" columns (mtl_pattern_run, mtl_bsdf_setup) with
 * both clocks, CLOCK_MONOTONIC and CLOCK_THREAD_CPUTIME_ID, so that two
 * blocks can be compared while other jobs share the cores.
 *
 * Usage: bench_pattern [--repeat N] FILE.mtl [FILE.mtl ...]
 * Each file's default surface is compiled (stdlib: the source tree's), its
 * textures bound to one texture system (mtl_texture_bind); the inputs are
 * 1024 shading points with uv uniform in [0, 1)^2 and a footprint of 1e-3 in
 * u and v (mtl bench's), drawn before any timing; each timed run makes 16384
 * calls cycling through them; the figure is the median of N runs (default
 * 15) after an untimed warm-up run. A block whose lookups fail is not timed.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mtl/bsdf.h"
#include "mtl/compiler.h"
#include "mtl/pattern.h"
#include "mtl/texture.h"

#ifndef MTL_SOURCE_DIR
#define MTL_SOURCE_DIR "."
#endif

#define INPUTS 1024u
#define CALLS 16384u
#define MAX_REPEAT 1001

static volatile float sink;

static double seconds(clockid_t clock)
{
    struct timespec ts;
    clock_gettime(clock, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof v[0], by_value);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

typedef struct timing {
    double wall_ns, cpu_ns;
} timing;

/* One run of CALLS calls of kind (0: pattern, 1: setup); ns per call. */
static timing run_once(const mtl_block *b, const mtl_shading_point *sp,
                       const mtl_bsdf_options *opt, int kind)
{
    mtl_params p;
    mtl_bsdf bsdf;
    double w0 = seconds(CLOCK_MONOTONIC), c0 = seconds(CLOCK_THREAD_CPUTIME_ID);
    for (uint32_t i = 0; i < CALLS; i++) {
        const mtl_shading_point *s = &sp[i & (INPUTS - 1)];
        if (kind == 0) {
            (void)mtl_pattern_run(b, s, opt->textures, &p);
            sink += p.specularRoughness;
        } else {
            sink += (float)mtl_bsdf_setup(&bsdf, b, s, opt);
        }
    }
    double c1 = seconds(CLOCK_THREAD_CPUTIME_ID), w1 = seconds(CLOCK_MONOTONIC);
    timing t = {1e9 * (w1 - w0) / CALLS, 1e9 * (c1 - c0) / CALLS};
    return t;
}

static timing run_median(const mtl_block *b, const mtl_shading_point *sp,
                         const mtl_bsdf_options *opt, int kind, int repeat)
{
    static double wall[MAX_REPEAT], cpu[MAX_REPEAT];
    (void)run_once(b, sp, opt, kind); /* warm-up: texture tiles, caches */
    for (int r = 0; r < repeat; r++) {
        timing t = run_once(b, sp, opt, kind);
        wall[r] = t.wall_ns, cpu[r] = t.cpu_ns;
    }
    timing m = {median(wall, repeat), median(cpu, repeat)};
    return m;
}

static void make_inputs(mtl_shading_point *sp)
{
    uint32_t s = 20170801u;
    for (uint32_t i = 0; i < INPUTS; i++) {
        memset(&sp[i], 0, sizeof sp[i]);
        s = s * 1664525u + 1013904223u;
        sp[i].u = (float)(s >> 8) / 16777216.0f;
        s = s * 1664525u + 1013904223u;
        sp[i].v = (float)(s >> 8) / 16777216.0f;
        sp[i].normal.z = 1, sp[i].tangent.x = 1;
        sp[i].dudx = sp[i].dvdy = 1e-3f;
    }
}

/* Compile, bind and time one file; 0, or -1 when it cannot be timed. */
static int bench_file(mtl_texture_system *ts, const char *path, const mtl_shading_point *sp,
                      int repeat)
{
    mtl_compile_options o;
    memset(&o, 0, sizeof o);
    o.stdlib_dir = MTL_SOURCE_DIR "/stdlib_materials";
    mtl_compiler *c = mtl_compiler_create(&o);
    mtl_block b;
    int rc = c ? mtl_compiler_compile(c, path, NULL, &b) : -1;
    if (rc != 0 && c) mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), stderr);
    mtl_compiler_destroy(&c);
    if (rc != 0) return -1;
    mtl_texture_binding bind;
    mtl_error err = {{0}};
    if (mtl_texture_bind(ts, &b, &bind, &err) != 0) {
        fprintf(stderr, "bench_pattern: %s: %s; not timed\n", path, err.message);
        return -1;
    }
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.textures = &bind.sampler;
    mtl_params p;
    for (uint32_t i = 0; i < INPUTS; i++)
        if (mtl_pattern_run(&b, &sp[i], opt.textures, &p) != 0) {
            fprintf(stderr, "bench_pattern: %s: a lookup failed; not timed\n", path);
            return -1;
        }
    timing pat = run_median(&b, sp, &opt, 0, repeat), set = run_median(&b, sp, &opt, 1, repeat);
    printf("%-40s %4u %3u  %9.1f %9.1f  %9.1f %9.1f\n", path, b.program.op_count,
           b.program.texture_count, pat.wall_ns, pat.cpu_ns, set.wall_ns, set.cpu_ns);
    return 0;
}

static void print_load(const char *when)
{
    FILE *f = fopen("/proc/loadavg", "r");
    char line[128] = "?";
    if (f) {
        if (!fgets(line, sizeof line, f)) snprintf(line, sizeof line, "?\n");
        fclose(f);
    }
    printf("load average %s: %s", when, line);
}

int main(int argc, char **argv)
{
    int repeat = 15, first = 1;
    if (argc > 2 && strcmp(argv[1], "--repeat") == 0) {
        repeat = atoi(argv[2]);
        first = 3;
    }
    if (first >= argc || repeat < 1 || repeat > MAX_REPEAT) {
        fprintf(stderr, "usage: bench_pattern [--repeat N (1..%d)] FILE.mtl [FILE.mtl ...]\n",
                MAX_REPEAT);
        return 2;
    }
    printf("command:");
    for (int i = 0; i < argc; i++) printf(" %s", argv[i]);
    printf("\nns per shading point, single thread, median of %d runs of %u calls; "
           "uv uniform, footprint 1e-3\n", repeat, CALLS);
    print_load("before");
    mtl_error err = {{0}};
    mtl_texture_system *ts = mtl_texture_system_create(NULL, &err);
    if (!ts) {
        fprintf(stderr, "bench_pattern: %s\n", err.message);
        return 1;
    }
    static mtl_shading_point sp[INPUTS];
    make_inputs(sp);
    printf("%-40s %4s %3s  %9s %9s  %9s %9s\n", "file", "ops", "tex", "pat wall", "pat cpu",
           "setup wall", "setup cpu");
    int failed = 0;
    for (int i = first; i < argc; i++) failed |= bench_file(ts, argv[i], sp, repeat) != 0;
    print_load("after");
    mtl_texture_system_destroy(ts);
    return failed;
}
