/*
 * tests/bench/bsdf_hash.c - one hash of every bit that mtl_bsdf_eval,
 * mtl_bsdf_sample and mtl_bsdf_pdf return for a fixed set of inputs, per
 * block and per way of setting it up. A change that is meant to change no
 * result (a faster path, a different instruction sequence) prints the same
 * lines before and after; build both and diff their output:
 *
 *   build/tests/bench/bsdf_hash BLOCK.mtlb ...
 *
 * Make the blocks with `mtl compile FILE.mtl -o BLOCK.mtlb [--set ...]`. The
 * inputs are the same every run: directions uniform on the sphere, with
 * hostile ones mixed in (zero, NaN, length 3, on the horizon, wi the mirror
 * of wo) and uniform numbers with NaN, -3, -0 and 1 among them. Each block is
 * hashed four ways: exact and tabulated (mtl_bsdf_options.tabulate), each
 * set up once at a fixed frame or copied with mtl_bsdf_setup_from to a
 * varying frame (every other point with mtl_bsdf_set_wo).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "mtl/block.h"
#include "mtl/bsdf.h"

#define HASH_POINTS 200000
#define FNV_OFFSET 1469598103934665603ull
#define FNV_PRIME 1099511628211ull

typedef struct hash_state {
    uint64_t h;     /* FNV-1a of the bytes seen */
    uint32_t rng;   /* the inputs' linear congruential generator */
} hash_state;

static void hash_bytes(hash_state *s, const void *p, size_t n)
{
    const unsigned char *c = p;
    for (size_t i = 0; i < n; i++) s->h = (s->h ^ c[i]) * FNV_PRIME;
}

static float next_uniform(hash_state *s)
{
    s->rng = s->rng * 1664525u + 1013904223u;
    return (float)(s->rng >> 8) * (1.0f / 16777216.0f);
}

/* Direction i: uniform on the sphere, or now and then a hostile one. */
static mtl_vec3 next_direction(hash_state *s, int i)
{
    float z = 2 * next_uniform(s) - 1, phi = 6.2831853f * next_uniform(s);
    float r = sqrtf(fmaxf(0.0f, 1 - z * z));
    mtl_vec3 v = {r * cosf(phi), r * sinf(phi), z};
    if (i % 97 == 0) v.z = 0;
    if (i % 89 == 0) v.x = NAN;
    if (i % 83 == 0) v.x *= 3, v.y *= 3, v.z *= 3;
    if (i % 79 == 0) v.x = v.y = v.z = 0;
    return v;
}

static void next_uniforms(hash_state *s, int i, float u[3])
{
    for (int k = 0; k < 3; k++) u[k] = next_uniform(s);
    if (i % 101 == 0) u[0] = NAN;
    if (i % 103 == 0) u[1] = 1.0f;
    if (i % 107 == 0) u[2] = -0.0f;
    if (i % 109 == 0) u[0] = -3.0f;
}

/* One point's eval, sample and pdf for wo into the hash. */
static void hash_point(hash_state *s, const mtl_bsdf *b, int i, mtl_vec3 wo)
{
    mtl_vec3 wi = next_direction(s, i + 1);
    if (i % 7 == 0) wi.x = -wo.x, wi.y = -wo.y, wi.z = wo.z;
    float u[3];
    next_uniforms(s, i, u);
    mtl_bsdf_eval_result e;
    mtl_bsdf_sample_result r;
    memset(&r, 0, sizeof r);
    mtl_bsdf_eval(b, wo, wi, &e);
    int ok = mtl_bsdf_sample(b, wo, u, &r);
    float pdf = mtl_bsdf_pdf(b, wo, wi);
    hash_bytes(s, &e, sizeof e);
    hash_bytes(s, &ok, sizeof ok);
    hash_bytes(s, &r, sizeof r);
    hash_bytes(s, &pdf, sizeof pdf);
}

/* The hash of block blk set up one way: tabulated or not, and copied to
 * varying frames (mtl_bsdf_setup_from) or not. */
static uint64_t hash_block(const mtl_block *blk, int tabulate, int copied)
{
    static mtl_bsdf prepared, copy; /* large: not on the stack */
    hash_state s = {FNV_OFFSET, 777u};
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1;
    sp.tangent.x = 1;
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.tabulate = tabulate;
    mtl_bsdf_setup(&prepared, blk, &sp, &opt);
    for (int i = 0; i < HASH_POINTS; i++) {
        const mtl_bsdf *b = &prepared;
        mtl_vec3 wo = next_direction(&s, i);
        if (copied) {
            mtl_shading_point q = sp;
            q.normal.x = 0.3f * next_uniform(&s);
            mtl_bsdf_setup_from(&copy, &prepared, &q);
            if (i & 1) mtl_bsdf_set_wo(&copy, wo); /* the cached terms for the same wo */
            b = &copy;
        }
        hash_point(&s, b, i, wo);
    }
    return s.h;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: bsdf_hash BLOCK.mtlb ...\n");
        return 2;
    }
    for (int a = 1; a < argc; a++) {
        mtl_block blk;
        mtl_error err;
        if (mtl_block_read_file(argv[a], &blk, &err)) {
            fprintf(stderr, "bsdf_hash: %s: %s\n", argv[a], err.message);
            return 1;
        }
        for (int tab = 0; tab < 2; tab++)
            for (int copied = 0; copied < 2; copied++)
                printf("%s %s %s %016llx\n", argv[a], tab ? "tabulated" : "exact",
                       copied ? "setup_from" : "setup",
                       (unsigned long long)hash_block(&blk, tab, copied));
    }
    return 0;
}
