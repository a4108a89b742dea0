/*
 * tests/bench/lobe_bench.c - what the lobes cost without the dispatcher:
 * ns per call of the lobe functions themselves (runtime/src/lobes/lobe.h),
 * in their local frame, next to the same lobe through the public API
 * (mtl_bsdf_eval: world-to-local frame change of both directions, the
 * result record, sanitising). The difference is the dispatcher's share;
 * `mtl bench` times the API only.
 *
 * Method as in `mtl bench`: inputs drawn before timing, 1024 of them cycled
 * through, results fed to a volatile sink, median of 9 runs of 2^16 calls.
 * Run: build/tests/bench/bench_lobes
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lobes/lobe.h"
#include "mtl/block.h"
#include "mtl/bsdf.h"

#define INPUTS 1024u
#define CALLS (1u << 16)
#define REPEAT 9

static vec3 wo_in[INPUTS], wi_in[INPUTS];

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

/* Cosine-distributed directions from a fixed LCG, as `mtl bench` draws them. */
static void make_inputs(void)
{
    uint64_t x = 20170801u;
    for (unsigned i = 0; i < 2 * INPUTS; i++) {
        x = x * 6364136223846793005ull + 1442695040888963407ull;
        double u0 = (double)(x >> 40) / (double)(1ull << 24);
        x = x * 6364136223846793005ull + 1442695040888963407ull;
        double u1 = (double)(x >> 40) / (double)(1ull << 24);
        double r = sqrt(u0), phi = 2 * 3.14159265358979323846 * u1;
        vec3 v = v3((float)(r * cos(phi)), (float)(r * sin(phi)), (float)sqrt(1 - u0));
        if (i < INPUTS) wo_in[i] = v;
        else wi_in[i - INPUTS] = v;
    }
}

typedef void (*eval_fn)(const void *state, vec3 wo, vec3 wi, lobe_eval *out);

static void diffuse_thunk(const void *s, vec3 wo, vec3 wi, lobe_eval *out)
{
    diffuse_eval(s, wo, wi, MTL_TRANSPORT_RADIANCE, out);
}

static void specular_thunk(const void *s, vec3 wo, vec3 wi, lobe_eval *out)
{
    specular_eval(s, wo, wi, MTL_TRANSPORT_RADIANCE, out);
}

static int compare(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median ns per lobe-kernel call. */
static double time_kernel(eval_fn f, const void *state)
{
    double runs[REPEAT];
    volatile float sink = 0;
    for (int r = 0; r < REPEAT; r++) {
        float acc = 0;
        double t0 = now_ns();
        for (unsigned i = 0; i < CALLS; i++) {
            lobe_eval e;
            f(state, wo_in[i & (INPUTS - 1)], wi_in[i & (INPUTS - 1)], &e);
            acc += e.f.g + e.pdf;
        }
        runs[r] = (now_ns() - t0) / CALLS;
        sink = acc;
    }
    (void)sink;
    qsort(runs, REPEAT, sizeof *runs, compare);
    return runs[REPEAT / 2];
}

/* Median ns per mtl_bsdf_eval of a block, frame normal +z. */
static double time_api(const mtl_block *block)
{
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1, sp.tangent.x = 1;
    mtl_bsdf b;
    mtl_bsdf_setup(&b, block, &sp, NULL);
    double runs[REPEAT];
    volatile float sink = 0;
    for (int r = 0; r < REPEAT; r++) {
        float acc = 0;
        double t0 = now_ns();
        for (unsigned i = 0; i < CALLS; i++) {
            mtl_bsdf_eval_result e;
            mtl_bsdf_eval(&b, wo_in[i & (INPUTS - 1)], wi_in[i & (INPUTS - 1)], &e);
            acc += e.value.g + e.pdf;
        }
        runs[r] = (now_ns() - t0) / CALLS;
        sink = acc;
    }
    (void)sink;
    qsort(runs, REPEAT, sizeof *runs, compare);
    return runs[REPEAT / 2];
}

static void set(mtl_block *b, const char *name, const char *value)
{
    mtl_error err;
    if (mtl_block_set_param(b, name, value, NULL, &err) != 0) {
        fprintf(stderr, "bench_lobes: %s=%s: %s\n", name, value, err.message);
        exit(1);
    }
}

static void row(const char *name, eval_fn f, const void *state, const mtl_block *block)
{
    double k = time_kernel(f, state), a = time_api(block);
    printf("%-28s %8.1f %8.1f %8.1f\n", name, k, a, a - k);
}

int main(void)
{
    make_inputs();
    printf("bench_lobes: ns per eval, single thread, median of %d runs of %u calls\n"
           "command: build/tests/bench/bench_lobes\n\n%-28s %8s %8s %8s\n", REPEAT, CALLS,
           "lobe", "kernel", "api", "dispatch");
    mtl_block lambert;
    mtl_block_init(&lambert);
    set(&lambert, "diffuseColor", "0.5");
    diffuse_state ds;
    diffuse_setup(&ds, &lambert.params);
    row("diffuse (Lambert)", diffuse_thunk, &ds, &lambert);
    static const char *const conductor[][2] = {
        {"diffuseGain", "0"}, {"specularFresnelMode", "physical"}, {"specularFaceColor", "1"},
        {"specularIor", "0.18,0.42,1.37"}, {"specularExtinctionCoeff", "3.42,2.35,1.77"},
        {"specularRoughness", "0.3"}};
    mtl_block metal;
    mtl_block_init(&metal);
    for (size_t i = 0; i < sizeof conductor / sizeof conductor[0]; i++)
        set(&metal, conductor[i][0], conductor[i][1]);
    specular_state ss;
    specular_setup(&ss, &metal.params, SPECULAR_PRIMARY);
    row("specular (GGX conductor)", specular_thunk, &ss, &metal);
    mtl_block dielectric;
    mtl_block_init(&dielectric);
    set(&dielectric, "diffuseGain", "0");
    set(&dielectric, "specularFaceColor", "0.04");
    set(&dielectric, "specularEdgeColor", "1");
    set(&dielectric, "specularRoughness", "0.3");
    specular_setup(&ss, &dielectric.params, SPECULAR_PRIMARY);
    row("specular (GGX dielectric)", specular_thunk, &ss, &dielectric);
    return 0;
}
