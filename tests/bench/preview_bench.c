/*
 * preview_bench.c - camera samples per second of the preview renderer for
 * the McQueen ball (examples/mcqueen_constant.mtl, surface McQueen) at 256 x 256 in the
 * studio environment, depth up to 8 with Russian roulette, with 1 and 2
 * threads, and the scaling between them. Not a test: it prints numbers.
 *
 *   preview_bench [SPP [REPEATS]]     defaults 64 and 3; the best run counts
 *
 * A camera sample is one full path (camera ray, every bounce, light sample
 * and shadow ray per bounce). Each run also prints the CPU time it used over
 * its wall time, the cores it actually had: on a shared machine other work
 * steals cores, and a 2-thread run that got 1.0 cores cannot scale.
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "mtl/compiler.h"
#include "mtl/preview.h"

#define BENCH_SIZE 256

static int compile_mcqueen(mtl_block *b)
{
    mtl_compiler *c = mtl_compiler_create(NULL);
    if (!c) return -1;
    int rc = mtl_compiler_compile(c, MTL_SOURCE_DIR "/examples/mcqueen_constant.mtl", "McQueen", b);
    if (rc != 0) mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), stderr);
    mtl_compiler_destroy(&c);
    return rc;
}

static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Best samples per second of `repeats` renders with `threads` threads. */
static double best_rate(const mtl_block *b, uint32_t threads, uint32_t spp, int repeats)
{
    double best = 0;
    for (int i = 0; i < repeats; i++) {
        mtl_preview_options o = {0};
        o.width = o.height = BENCH_SIZE;
        o.spp = spp;
        o.threads = threads;
        mtl_preview_image img;
        mtl_error err = {{0}};
        const mtl_block *blocks[1] = {b};
        double cpu0 = cpu_seconds();
        int rc = mtl_preview_render(blocks, 1, &o, &img, &err);
        double cpu = cpu_seconds() - cpu0;
        if (rc != 0) {
            fprintf(stderr, "preview_bench: %s\n", err.message);
            return 0;
        }
        double rate = (double)img.camera_samples / img.seconds;
        printf("  %u thread%s: %.3f s, %.3f M camera samples/s, %.2f cores used\n", threads,
               threads == 1 ? " " : "s", img.seconds, rate / 1e6, cpu / img.seconds);
        if (rate > best) best = rate;
        mtl_preview_image_free(&img);
    }
    return best;
}

static double load_average(void)
{
    double load = -1;
    FILE *f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf", &load) != 1) load = -1;
        fclose(f);
    }
    return load;
}

int main(int argc, char **argv)
{
    uint32_t spp = argc > 1 ? (uint32_t)strtoul(argv[1], NULL, 10) : 64;
    int repeats = argc > 2 ? atoi(argv[2]) : 3;
    if (spp == 0 || repeats < 1) {
        fprintf(stderr, "usage: %s [SPP [REPEATS]]\n", argv[0]);
        return 2;
    }
    mtl_block b;
    mtl_block_init(&b);
    if (compile_mcqueen(&b) != 0) return 1;
    printf("preview_bench: McQueen ball, %dx%d, %u spp, studio, max depth 8, load %.2f\n",
           BENCH_SIZE, BENCH_SIZE, spp, load_average());
    double one = best_rate(&b, 1, spp, repeats);
    double two = best_rate(&b, 2, spp, repeats);
    if (one <= 0 || two <= 0) return 1;
    printf("best: 1 thread %.3f M/s, 2 threads %.3f M/s, scaling %.2fx (load %.2f)\n",
           one / 1e6, two / 1e6, two / one, load_average());
    return 0;
}
