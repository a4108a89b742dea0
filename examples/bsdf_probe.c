/*
 * examples/bsdf_probe.c - set up a block's BSDF at one shading point and
 * sample a few directions from it, using only the public API (pkg-config mtl).
 *
 *   bsdf_probe FILE [MU [COUNT]]
 *
 * FILE is a .mtl file (its default surface is compiled) or a .mtlb block.
 * The shading point has a tilted normal, to show that directions are world
 * space; wo makes the angle acos(MU) (default 0.5) with it. For each of COUNT
 * (default 8) samples it prints the lobe that was picked, the direction, the
 * weight f |cos| / pdf a path tracer would multiply its throughput by, and
 * checks that mtl_bsdf_eval agrees with what sample returned.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mtl/bsdf.h>
#include <mtl/compiler.h>

static int load(const char *path, mtl_block *b)
{
    size_t n = strlen(path);
    if (n > 5 && strcmp(path + n - 5, ".mtlb") == 0) {
        mtl_error err;
        if (mtl_block_read_file(path, b, &err) == 0) return 0;
        fprintf(stderr, "bsdf_probe: %s\n", err.message);
        return -1;
    }
    mtl_compiler *c = mtl_compiler_create(NULL);
    if (!c) return -1;
    int rc = mtl_compiler_compile(c, path, NULL, b);
    mtl_diags_print(mtl_compiler_diags(c), mtl_compiler_sources(c), stderr);
    mtl_compiler_destroy(&c);
    return rc;
}

static mtl_vec3 vec(float x, float y, float z)
{
    mtl_vec3 v = {x, y, z};
    return v;
}

/* A tiny xorshift generator: deterministic numbers in [0, 1). */
static float next_uniform(unsigned *state)
{
    *state ^= *state << 13;
    *state ^= *state >> 17;
    *state ^= *state << 5;
    return (float)(*state >> 8) / 16777216.0f;
}

static void print_probabilities(const mtl_bsdf *bsdf, mtl_vec3 wo)
{
    float prob[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_lobe_probabilities(bsdf, wo, prob);
    printf("lobe selection for wo:");
    for (int k = 0; k < MTL_LOBE_REAL_COUNT; k++)
        if (prob[k] > 0) printf(" %s %.3f", mtl_lobe_name((mtl_lobe)k), prob[k]);
    printf("\n");
}

static void probe(const mtl_bsdf *bsdf, mtl_vec3 n, mtl_vec3 wo, int count)
{
    unsigned state = 12345u;
    for (int i = 0; i < count; i++) {
        float u[3] = {next_uniform(&state), next_uniform(&state), next_uniform(&state)};
        mtl_bsdf_sample_result s;
        if (!mtl_bsdf_sample(bsdf, wo, u, &s)) {
            printf("%2d  no sample\n", i);
            continue;
        }
        float cos_i = fabsf(s.wi.x * n.x + s.wi.y * n.y + s.wi.z * n.z);
        float k = cos_i / s.pdf;
        printf("%2d  %-14s wi (%+.3f %+.3f %+.3f)  weight (%.3f %.3f %.3f)  %s", i,
               mtl_lobe_name((mtl_lobe)s.lobe), s.wi.x, s.wi.y, s.wi.z, s.value.r * k,
               s.value.g * k, s.value.b * k,
               (s.flags & MTL_BSDF_TRANSMISSION) ? "transmission" : "reflection");
        if (s.flags & MTL_BSDF_SPECULAR) {
            printf(" (delta)\n");
            continue;
        }
        mtl_bsdf_eval_result e;
        mtl_bsdf_eval(bsdf, wo, s.wi, &e);
        printf("  eval pdf %.4g vs sample pdf %.4g\n", e.pdf, s.pdf);
    }
}

int main(int argc, char **argv)
{
    float mu = argc > 2 ? (float)atof(argv[2]) : 0.5f;
    int count = argc > 3 ? atoi(argv[3]) : 8;
    if (argc < 2 || argc > 4 || !(mu >= -1 && mu <= 1) || count < 0) {
        fprintf(stderr, "usage: bsdf_probe FILE [MU in [-1, 1] [COUNT >= 0]]\n");
        return 2;
    }
    mtl_block *block = malloc(sizeof *block);
    if (!block || load(argv[1], block) != 0) {
        free(block);
        return 1;
    }
    /* A normal tilted 30 degrees about x, and a tangent along x. */
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal = vec(0, -0.5f, 0.8660254f);
    sp.tangent = vec(1, 0, 0);
    mtl_bsdf bsdf;
    int lobes = mtl_bsdf_setup(&bsdf, block, &sp, NULL);
    printf("%s: %d lobe(s) set up\n", block->surface, lobes);
    /* wo at angle acos(mu) from the normal, in the plane of the normal and x. */
    float s = sqrtf(1 - mu * mu);
    mtl_vec3 wo = vec(s, mu * sp.normal.y, mu * sp.normal.z);
    print_probabilities(&bsdf, wo);
    probe(&bsdf, sp.normal, wo, count);
    free(block);
    return 0;
}
