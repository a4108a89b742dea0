/*
 * tests/bench/compile_bench.c - how long a compile takes, and how its memory
 * grows with the number of layers. Not a test: it prints numbers.
 *
 *   bench_compile [--json] [--repeat N] [--batch N] [--max-layers N] [ROOT]
 *
 * ROOT is the repository (default: the source tree this was built from).
 * 1. examples/mcqueen_constant.mtl: N compiles with mtl_compiler_reset between them,
 *    timed in batches with CLOCK_MONOTONIC; median, p90 and minimum of the
 *    per-compile time of each batch, in microseconds. Every compile reads the
 *    file and its imports again (from the page cache).
 * 2. A synthetic stack, generated in memory, of 10, 100, 1,000 and 10,000
 *    layers (four materials alternating, with masks and overrides), compiled
 *    with mtl_compiler_compile_text: median milliseconds per compile, and two
 *    memory measures, each taken over one compile by a fresh compiler:
 *      heap: bytes the compile still holds when it returns (its arena, sources
 *            and diagnostics, freed by the next reset), sampled with glibc's
 *            mallinfo2 (uordblks + hblkhd) right before and after the compile;
 *      maxrss: growth of the process's peak resident set (getrusage
 *            ru_maxrss) over that compile; sizes run in increasing order, and
 *            0 means the compile stayed below an earlier peak.
 *    The "d" columns divide the growth from one size to the next by the
 *    layers added: constant columns mean time and memory are linear.
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#if defined(__GLIBC__)
#include <malloc.h>
#if __GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33)
#define HAVE_MALLINFO2 1
#endif
#endif

#include "mtl/compiler.h"

#ifndef MTL_SOURCE_DIR
#define MTL_SOURCE_DIR "."
#endif

/* Time spent on each synthetic size at least, and the fewest runs of it. */
#define STACK_MIN_SECONDS 0.25
#define STACK_MIN_RUNS 3
#define STACK_MAX_RUNS 1000

static const uint32_t stack_sizes[] = {10, 100, 1000, 10000};
#define STACK_SIZE_COUNT (sizeof stack_sizes / sizeof stack_sizes[0])

typedef struct bench_options {
    const char *root;
    uint32_t repeat;     /* McQueen compiles in all */
    uint32_t batch;      /* compiles per timed batch */
    uint32_t max_layers; /* largest synthetic stack */
    int json;
} bench_options;

typedef struct mcqueen_result {
    uint32_t compiles, batches, batch_size;
    double median_us, p90_us, min_us; /* per compile */
} mcqueen_result;

typedef struct stack_result {
    uint32_t layers;
    size_t text_bytes;
    uint32_t runs;
    double median_ms;    /* per compile */
    double heap_bytes;   /* held after the compile (mallinfo2); < 0: unavailable */
    long maxrss_delta_kib;
    double slope_us;     /* compile time per layer added since the previous size */
    double slope_heap;   /* heap bytes per layer added since the previous size */
} stack_result;

/* A growable text buffer; `failed` records an allocation failure. */
typedef struct text_buffer {
    char *data;
    size_t length, capacity;
    int failed;
} text_buffer;

static void append(text_buffer *t, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static void append(text_buffer *t, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (t->failed || n < 0) return;
    if (t->length + (size_t)n + 1 > t->capacity) {
        size_t cap = (t->capacity ? t->capacity * 2 : 4096) + (size_t)n + 1;
        char *p = realloc(t->data, cap);
        if (!p) {
            t->failed = 1;
            return;
        }
        t->data = p, t->capacity = cap;
    }
    va_start(ap, fmt);
    vsnprintf(t->data + t->length, t->capacity - t->length, fmt, ap);
    va_end(ap);
    t->length += (size_t)n;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Nearest-rank percentile p in [0, 1] of n sorted values. */
static double percentile(const double *sorted, size_t n, double p)
{
    size_t rank = (size_t)(p * (double)n + 0.999999);
    if (rank < 1) rank = 1;
    if (rank > n) rank = n;
    return sorted[rank - 1];
}

static double heap_in_use(void)
{
#if defined(HAVE_MALLINFO2)
    struct mallinfo2 mi = mallinfo2();
    return (double)mi.uordblks + (double)mi.hblkhd;
#else
    return -1;
#endif
}

static long peak_rss_kib(void)
{
    struct rusage ru;
    return getrusage(RUSAGE_SELF, &ru) == 0 ? ru.ru_maxrss : 0;
}

static int compile_failed(mtl_compiler *c, int rc, const char *what)
{
    if (rc == 0) return 0;
    fprintf(stderr, "bench_compile: compiling %s failed:\n", what);
    mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), stderr);
    return 1;
}

static mtl_compiler *create_compiler(const bench_options *o)
{
    char stdlib_dir[4096];
    snprintf(stdlib_dir, sizeof stdlib_dir, "%s/stdlib_materials", o->root);
    mtl_compile_options opt;
    memset(&opt, 0, sizeof opt);
    opt.stdlib_dir = stdlib_dir; /* copied by mtl_compiler_create */
    return mtl_compiler_create(&opt);
}

/* Time one batch of `count` compiles of `path`; seconds per compile. */
static double time_batch(mtl_compiler *c, const char *path, uint32_t count, mtl_block *block,
                         int *failed)
{
    double start = now_seconds();
    for (uint32_t i = 0; i < count && !*failed; i++) {
        mtl_compiler_reset(c);
        *failed = mtl_compiler_compile(c, path, NULL, block) != 0;
    }
    return (now_seconds() - start) / (double)count;
}

static int summarise_batches(double *per_compile, uint32_t batches, mcqueen_result *r)
{
    qsort(per_compile, batches, sizeof *per_compile, compare_doubles);
    r->median_us = 1e6 * percentile(per_compile, batches, 0.5);
    r->p90_us = 1e6 * percentile(per_compile, batches, 0.9);
    r->min_us = 1e6 * per_compile[0];
    return 0;
}

static int bench_mcqueen(mtl_compiler *c, const char *path, const bench_options *o,
                         mcqueen_result *r)
{
    mtl_block block;
    mtl_block_init(&block);
    if (compile_failed(c, mtl_compiler_compile(c, path, NULL, &block), path)) return -1;
    r->batch_size = o->batch < o->repeat ? o->batch : o->repeat;
    r->batches = o->repeat / r->batch_size;
    r->compiles = r->batches * r->batch_size;
    double *per_compile = calloc(r->batches, sizeof *per_compile);
    if (!per_compile) return -1;
    int failed = 0;
    for (uint32_t b = 0; b < r->batches && !failed; b++)
        per_compile[b] = time_batch(c, path, r->batch_size, &block, &failed);
    if (failed) compile_failed(c, -1, path);
    else summarise_batches(per_compile, r->batches, r);
    free(per_compile);
    return failed ? -1 : 0;
}

static void append_materials(text_buffer *t)
{
    append(t, "// Synthetic stack for bench_compile: four materials alternating.\n"
              "material Base {\n"
              "    param color tint = rgb(0.5, 0.3, 0.2) \"Base colour\";\n"
              "    param float rough = 0.4 [0, 1];\n"
              "    diffuse { diffuseGain = 1; diffuseColor = tint; }\n"
              "    specular { specularFaceColor = rgb(0.04); specularEdgeColor = rgb(1);\n"
              "               specularRoughness = rough; }\n"
              "}\n"
              "material Coat {\n"
              "    param float rough = 0.05 [0, 1];\n"
              "    clearcoat { clearcoatFaceColor = rgb(0.04); clearcoatEdgeColor = rgb(1);\n"
              "                clearcoatRoughness = rough; }\n"
              "}\n"
              "material Grime {\n"
              "    param float amount = 0.5 [0, 1];\n"
              "    diffuse { diffuseGain = 1 - 0.5 * amount; diffuseColor = rgb(0.2, 0.15, 0.1); }\n"
              "    specular { specularFaceColor = rgb(0.02); specularEdgeColor = rgb(0.3);\n"
              "               specularRoughness = 0.5 + 0.4 * amount; }\n"
              "    clearcoat { clearcoatFaceColor = rgb(0); clearcoatEdgeColor = rgb(0); }\n"
              "}\n"
              "material Sheen {\n"
              "    fuzz { fuzzGain = 0.3; fuzzColor = rgb(0.9, 0.9, 1); }\n"
              "}\n");
}

/* Layer k (bottom first): the materials in turn, masks in (0, 1], and an
 * override that varies with k. */
static void append_layer(text_buffer *t, uint32_t k)
{
    double mask = (double)((k * 37u) % 8u + 1u) / 8.0;
    double value = 0.2 + 0.05 * (double)(k % 10u);
    if (k == 0) mask = 1;
    switch (k % 4u) {
    case 0: append(t, "        Base { rough: %.2f } mask %.3f;\n", value, mask); break;
    case 1: append(t, "        Coat mask %.3f;\n", mask); break;
    case 2: append(t, "        Grime { amount: %.2f } mask %.3f;\n", value, mask); break;
    default: append(t, "        Sheen mask %.3f;\n", mask); break;
    }
}

static void generate_stack(text_buffer *t, uint32_t layers)
{
    t->length = 0;
    append_materials(t);
    append(t, "surface Synthetic {\n    layers {\n");
    for (uint32_t k = 0; k < layers; k++) append_layer(t, k);
    append(t, "    }\n}\n");
}

static int compile_text(mtl_compiler *c, const text_buffer *t, mtl_block *block)
{
    mtl_compiler_reset(c);
    return mtl_compiler_compile_text(c, "<synthetic>", t->data, t->length, NULL, block);
}

/* The memory measures, over one compile by a fresh compiler that has done
 * one tiny compile first (so that one-time set-up is not counted). */
static int measure_memory(const bench_options *o, const text_buffer *t, stack_result *r)
{
    static const char warm_up[] = "material W { diffuse { diffuseGain = 1; } }\n";
    mtl_block block;
    mtl_compiler *c = create_compiler(o);
    if (!c) return -1;
    int rc = mtl_compiler_compile_text(c, "<warm-up>", warm_up, sizeof warm_up - 1, NULL, &block);
    mtl_compiler_reset(c);
    long rss_before = peak_rss_kib();
    double heap_before = heap_in_use();
    if (rc == 0) rc = mtl_compiler_compile_text(c, "<synthetic>", t->data, t->length, NULL, &block);
    double heap_after = heap_in_use();
    r->maxrss_delta_kib = peak_rss_kib() - rss_before;
    r->heap_bytes = heap_before < 0 ? -1 : heap_after - heap_before;
    rc = compile_failed(c, rc, "the synthetic stack") ? -1 : 0;
    mtl_compiler_destroy(&c);
    return rc;
}

static int bench_stack(mtl_compiler *c, const bench_options *o, text_buffer *t, uint32_t layers,
                       stack_result *r)
{
    double times[STACK_MAX_RUNS];
    memset(r, 0, sizeof *r);
    mtl_block block;
    generate_stack(t, layers);
    if (t->failed) return -1;
    r->layers = layers, r->text_bytes = t->length;
    if (measure_memory(o, t, r) != 0) return -1;
    double spent = 0;
    uint32_t runs = 0;
    while (runs < STACK_MAX_RUNS && (runs < STACK_MIN_RUNS || spent < STACK_MIN_SECONDS)) {
        double start = now_seconds();
        if (compile_text(c, t, &block) != 0) return -1;
        times[runs++] = now_seconds() - start;
        spent += times[runs - 1];
    }
    qsort(times, runs, sizeof times[0], compare_doubles);
    r->runs = runs;
    r->median_ms = 1e3 * percentile(times, runs, 0.5);
    return 0;
}

static void append_command(text_buffer *t, int argc, char **argv)
{
    for (int i = 0; i < argc; i++) {
        int plain = argv[i][0] && strspn(argv[i], "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOP"
                                                   "QRSTUVWXYZ0123456789-_./=,:+@") ==
                                     strlen(argv[i]);
        append(t, plain ? "%s%s" : "%s'%s'", i ? " " : "", argv[i]);
    }
}

#if defined(__clang__)
#define BUILT_WITH "clang " __clang_version__
#elif defined(__GNUC__)
#define BUILT_WITH "gcc " __VERSION__
#else
#define BUILT_WITH "an unknown C compiler"
#endif
#if defined(__OPTIMIZE__)
#define BUILT_OPTIMISED "optimised"
#else
#define BUILT_OPTIMISED "NOT optimised"
#endif

/* Growth per added layer from the previous size to this one, so that a
 * constant column means linear growth. The first size has no slope. */
static void fill_slopes(stack_result *s, size_t count)
{
    for (size_t i = 1; i < count; i++) {
        double added = (double)(s[i].layers - s[i - 1].layers);
        s[i].slope_us = 1e3 * (s[i].median_ms - s[i - 1].median_ms) / added;
        s[i].slope_heap = (s[i].heap_bytes - s[i - 1].heap_bytes) / added;
    }
}

static void print_stack_row(const stack_result *r, int first)
{
    printf("%8u %9.1f %6u %11.3f %9.2f ", r->layers, (double)r->text_bytes / 1024, r->runs,
           r->median_ms, 1e3 * r->median_ms / r->layers);
    if (first) printf("%9s ", "-");
    else printf("%9.2f ", r->slope_us);
    if (r->heap_bytes < 0) printf("%10s %11s ", "n/a", "n/a");
    else if (first) printf("%10.1f %11s ", r->heap_bytes / 1024, "-");
    else printf("%10.1f %11.0f ", r->heap_bytes / 1024, r->slope_heap);
    printf("%11ld\n", r->maxrss_delta_kib);
}

static void print_table(const char *command, const mcqueen_result *m, const stack_result *s,
                        size_t count)
{
    printf("# command: %s\n# built with %s, %s\n", command, BUILT_WITH, BUILT_OPTIMISED);
    printf("\nexamples/mcqueen_constant.mtl: %u compiles in %u batches of %u\n", m->compiles,
           m->batches, m->batch_size);
    printf("  per compile: median %.1f us, p90 %.1f us, min %.1f us\n", m->median_us,
           m->p90_us, m->min_us);
    printf("\nsynthetic stack, mtl_compiler_compile_text; d = growth per added layer\n"
           "  heap: bytes the compile holds when it returns (mallinfo2 uordblks + hblkhd)\n"
           "  maxrss: growth of the peak resident set over the first compile (ru_maxrss)\n");
    printf("%8s %9s %6s %11s %9s %9s %10s %11s %11s\n", "layers", "text KiB", "runs",
           "ms/compile", "us/layer", "d us/lyr", "heap KiB", "d heap B/l", "maxrss KiB");
    for (size_t i = 0; i < count; i++) print_stack_row(&s[i], i == 0);
}

static void print_json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\') printf("\\%c", ch);
        else if (ch < 0x20) printf("\\u%04x", ch);
        else putchar(ch);
    }
    putchar('"');
}

static void print_json(const char *command, const mcqueen_result *m, const stack_result *s,
                       size_t count)
{
    printf("{\"command\": ");
    print_json_string(command);
    printf(",\n \"built_with\": \"%s, %s\"", BUILT_WITH, BUILT_OPTIMISED);
    printf(",\n \"heap_measure\": \"mallinfo2 uordblks+hblkhd held after the compile\",\n");
    printf(" \"maxrss_measure\": \"getrusage ru_maxrss growth over the first compile\",\n");
    printf(" \"mcqueen\": {\"compiles\": %u, \"batches\": %u, \"batch_size\": %u, "
           "\"median_us\": %.3f, \"p90_us\": %.3f, \"min_us\": %.3f},\n \"stack\": [",
           m->compiles, m->batches, m->batch_size, m->median_us, m->p90_us, m->min_us);
    for (size_t i = 0; i < count; i++) {
        const stack_result *r = &s[i];
        printf("%s\n  {\"layers\": %u, \"text_bytes\": %zu, \"runs\": %u, \"ms_per_compile\": "
               "%.6f, \"heap_bytes\": %.0f, \"maxrss_delta_kib\": %ld",
               i ? "," : "", r->layers, r->text_bytes, r->runs, r->median_ms, r->heap_bytes,
               r->maxrss_delta_kib);
        if (i > 0)
            printf(", \"us_per_added_layer\": %.4f, \"heap_bytes_per_added_layer\": %.1f",
                   r->slope_us, r->slope_heap);
        putchar('}');
    }
    printf("\n ]\n}\n");
}

static int parse_count(const char *flag, const char *text, uint32_t *out)
{
    char *end;
    unsigned long v = text ? strtoul(text, &end, 10) : 0;
    if (!text || *end || v == 0 || v > 100000000ul) {
        fprintf(stderr, "bench_compile: %s needs a positive count\n", flag);
        return -1;
    }
    *out = (uint32_t)v;
    return 0;
}

static void usage(FILE *out)
{
    fputs("usage: bench_compile [--json] [--repeat N] [--batch N] [--max-layers N] [ROOT]\n"
          "  ROOT        repository root (default: " MTL_SOURCE_DIR ")\n"
          "  --repeat N  compiles of examples/mcqueen_constant.mtl (default 2000)\n"
          "  --batch N   compiles per timed batch (default 100)\n"
          "  --max-layers N  largest synthetic stack (default 10000)\n"
          "  --json      machine-readable output\n",
          out);
}

static int parse_args(int argc, char **argv, bench_options *o)
{
    *o = (bench_options){MTL_SOURCE_DIR, 2000, 100, 10000, 0};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *next = i + 1 < argc ? argv[i + 1] : NULL;
        int rc = 0;
        if (strcmp(a, "--json") == 0) o->json = 1;
        else if (strcmp(a, "--repeat") == 0) rc = parse_count(a, next, &o->repeat), i++;
        else if (strcmp(a, "--batch") == 0) rc = parse_count(a, next, &o->batch), i++;
        else if (strcmp(a, "--max-layers") == 0) rc = parse_count(a, next, &o->max_layers), i++;
        else if (strcmp(a, "--help") == 0) return usage(stdout), 1;
        else if (a[0] != '-') o->root = a;
        else rc = -1, fprintf(stderr, "bench_compile: unknown option '%s'\n", a);
        if (rc != 0) return usage(stderr), -1;
    }
    return 0;
}

static int run_stacks(mtl_compiler *c, const bench_options *o, stack_result *s, size_t *count)
{
    text_buffer text = {0};
    int rc = 0;
    *count = 0;
    for (size_t i = 0; i < STACK_SIZE_COUNT && stack_sizes[i] <= o->max_layers && !rc; i++) {
        rc = bench_stack(c, o, &text, stack_sizes[i], &s[*count]);
        if (rc == 0) (*count)++;
    }
    free(text.data);
    fill_slopes(s, *count);
    return rc;
}

/* Run both benchmarks and print the table (or JSON); 0 on success. */
int main(int argc, char **argv)
{
    bench_options o;
    int rc = parse_args(argc, argv, &o);
    if (rc != 0) return rc < 0 ? 2 : 0;
    char path[4096];
    mtl_compiler *c = create_compiler(&o);
    if (!c) return fprintf(stderr, "bench_compile: out of memory\n"), 1;
    snprintf(path, sizeof path, "%s/examples/mcqueen_constant.mtl", o.root);
    mcqueen_result m = {0};
    stack_result s[STACK_SIZE_COUNT];
    size_t count = 0;
    rc = bench_mcqueen(c, path, &o, &m);
    if (rc == 0) rc = run_stacks(c, &o, s, &count);
    mtl_compiler_destroy(&c);
    if (rc != 0) return 1;
    text_buffer command = {0};
    append_command(&command, argc, argv);
    if (o.json) print_json(command.failed ? "" : command.data, &m, s, count);
    else print_table(command.failed ? "" : command.data, &m, s, count);
    free(command.data);
    return 0;
}
