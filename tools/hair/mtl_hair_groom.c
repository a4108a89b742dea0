/*
 * tools/hair/mtl_hair_groom.c - measures the perceived colour of the
 * preview's groom (groom.h, docs/hair.md "Perceived colour") for a set of
 * requested colours with hairColorSource volume, and prints requested against
 * obtained per channel, under the white furnace, the studio (interior) or the
 * sky (exterior).
 *
 * Usage: mtl_hair_groom [--light furnace|studio|sky] [--size N] [--spp N]
 *                       [--batches K] [--seed S] [--beta-n B] [--threads T]
 *                       [--source volume|slab]
 * (defaults furnace, 48, 64, 8, 1, 0.3, 2, volume). --source slab asks the
 * slab inversion (mtl_hair_sigma_a_from_slab_color) instead, as absorption.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "groom.h"

typedef struct request {
    const char *name;
    float rgb[3];
} request;

static const request requests[] = {
    {"grey 0.1", {0.1f, 0.1f, 0.1f}},   {"grey 0.3", {0.3f, 0.3f, 0.3f}},
    {"grey 0.5", {0.5f, 0.5f, 0.5f}},   {"grey 0.7", {0.7f, 0.7f, 0.7f}},
    {"grey 0.9", {0.9f, 0.9f, 0.9f}},   {"blond", {0.80f, 0.60f, 0.34f}},
    {"brown", {0.30f, 0.17f, 0.09f}},   {"red", {0.55f, 0.17f, 0.07f}},
    {"black", {0.05f, 0.04f, 0.035f}},  {"ash blue", {0.35f, 0.45f, 0.6f}},
};
#define REQUESTS (sizeof requests / sizeof requests[0])

static int parse_u32(const char *s, uint32_t lo, uint32_t hi, uint32_t *out)
{
    char *end = NULL;
    unsigned long v = strtoul(s, &end, 10);
    if (!end || *end || v < lo || v > hi) return -1;
    *out = (uint32_t)v;
    return 0;
}

static int usage(void)
{
    fprintf(stderr, "usage: mtl_hair_groom [--light furnace|studio|sky] [--size N] [--spp N] "
                    "[--batches K] [--seed S] [--beta-n B] [--threads T] [--source volume|slab]\n");
    return 2;
}

int main(int argc, char **argv)
{
    groom_setup g = {GROOM_FURNACE, 48, 64, 8, 64, 1, 2};
    float beta_n = 0.3f;
    int slab = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!v) return usage();
        i++;
        if (!strcmp(a, "--light")) {
            if (!strcmp(v, "furnace")) g.light = GROOM_FURNACE;
            else if (!strcmp(v, "studio")) g.light = GROOM_STUDIO;
            else if (!strcmp(v, "sky")) g.light = GROOM_SKY;
            else return usage();
        } else if (!strcmp(a, "--size")) {
            if (parse_u32(v, 8, 4096, &g.size)) return usage();
        } else if (!strcmp(a, "--spp")) {
            if (parse_u32(v, 2, 1u << 20, &g.spp)) return usage();
        } else if (!strcmp(a, "--batches")) {
            if (parse_u32(v, 2, 1024, &g.batches)) return usage();
        } else if (!strcmp(a, "--threads")) {
            if (parse_u32(v, 1, 64, &g.threads)) return usage();
        } else if (!strcmp(a, "--seed")) {
            uint32_t s;
            if (parse_u32(v, 0, 0xffffffffu, &s)) return usage();
            g.seed = s;
        } else if (!strcmp(a, "--beta-n")) {
            char *end = NULL;
            beta_n = strtof(v, &end);
            if (!end || *end || !(beta_n >= 0.01f && beta_n <= 1)) return usage();
        } else if (!strcmp(a, "--source")) {
            if (!strcmp(v, "volume")) slab = 0;
            else if (!strcmp(v, "slab")) slab = 1;
            else return usage();
        } else {
            return usage();
        }
    }
    if (g.spp < g.batches) return usage();
    static const char *const lights[] = {"furnace", "studio", "sky"};
    printf("mtl_hair_groom --light %s --size %u --spp %u --batches %u --seed %llu --beta-n %.2f "
           "--source %s\n", lights[g.light], g.size, g.spp, g.batches,
           (unsigned long long)g.seed, beta_n, slab ? "slab" : "volume");
    printf("| request | asked | obtained (+- 1 s.e.) | obtained / asked |\n|---|---|---|---|\n");
    clock_t t0 = clock();
    double worst = 0, sq = 0;
    int n = 0;
    for (size_t r = 0; r < REQUESTS; r++) {
        mtl_hair_params p;
        mtl_hair_params_default(&p);
        p.roughness_azimuthal = beta_n;
        p.color = (mtl_rgb){requests[r].rgb[0], requests[r].rgb[1], requests[r].rgb[2]};
        p.color_source = MTL_HAIR_COLOR_VOLUME;
        if (slab) {
            p.sigma_a = mtl_hair_sigma_a_from_slab_color(p.color, beta_n);
            p.color_source = MTL_HAIR_COLOR_ABSORPTION;
        }
        double c[3], e[3];
        mtl_error err = {{0}};
        if (groom_perceived_colour(&p, &g, c, e, &err) != 0) {
            fprintf(stderr, "mtl_hair_groom: %s\n", err.message);
            return 1;
        }
        const float *a = requests[r].rgb;
        printf("| %s | %.3f %.3f %.3f | %.4f %.4f %.4f (+- %.4f %.4f %.4f) | %.2f %.2f %.2f |\n",
               requests[r].name, a[0], a[1], a[2], c[0], c[1], c[2], e[0], e[1], e[2],
               c[0] / a[0], c[1] / a[1], c[2] / a[2]);
        fflush(stdout);
        for (int k = 0; k < 3; k++) {
            if (!strcmp(requests[r].name, "black")) continue; /* below the groom's floor */
            double d = fabs(c[k] - a[k]);
            worst = fmax(worst, d), sq += d * d, n++;
        }
    }
    printf("|obtained - asked| over the channels of every request but black: max %.4f, RMS "
           "%.4f (%.0f s CPU)\n", worst, sqrt(sq / n), (double)(clock() - t0) / CLOCKS_PER_SEC);
    return 0;
}
