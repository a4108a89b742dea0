/*
 * test_bsdf_table.c - the direction table (mtl_bsdf_options.tabulate,
 * runtime/src/bsdf.c "direction table") against the exact per-direction
 * terms it replaces.
 *
 * For every standard material and the McQueen stack, over PAIRS direction
 * pairs (wo, wi cosine-distributed over the upper hemisphere, random
 * frames), the tabulated BSDF is compared with the same block set up
 * without the table:
 *   - pointwise: the relative difference of the value (per channel), the pdf
 *     and the reverse pdf, against max(exact, FLOOR x the case's mean), worst
 *     and RMS; the worst must stay within MAX_REL, the RMS within RMS_REL;
 *   - in energy: the mean of f cos / pdf_cosine (a directional-albedo
 *     estimate shared by both, the same pairs), relative difference within
 *     ALBEDO_REL.
 * A lone lobe with a physical Fresnel (Metal) is tabulated too, for its
 * Fresnel table (specular_fresnel_table), and measured the same way.
 * Also: a mixture of two or more lobes is tabulated, a lone lobe without a
 * Fresnel table is not (and gives the same bits with the option), Metal's
 * is; mtl_bsdf_setup_from a tabulated
 * prepared BSDF is tabulated and gives the same bits as mtl_bsdf_setup with
 * the option at the same point; and every tabulated result is finite and
 * non-negative. The figures are printed (they are the table's measured
 * error, docs/runtime.md).
 */
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "compile_util.h"
#include "mtl/bsdf.h"

#ifndef MTL_SOURCE_DIR
#define MTL_SOURCE_DIR "."
#endif

#define PI_D 3.14159265358979323846
#define PAIRS 20000
/* The bounds: chosen as what a renderer may not notice (a 1 % change of
 * one pixel's BSDF value, 0.1 % of the mean), not from the measurement. */
#define MAX_REL 1e-2
#define RMS_REL 1e-3
#define ALBEDO_REL 1e-3
/* Values below this fraction of the case's mean count against the floor. */
#define FLOOR 1e-2

static uint64_t rng_state = 0x2545f4914f6cdd1dull;
static double rnd(void)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

/* Cosine-distributed in the frame (t, b, n). */
static mtl_vec3 cosine_dir(mtl_vec3 t, mtl_vec3 b, mtl_vec3 n)
{
    double r = sqrt(rnd()), p = 2 * PI_D * rnd();
    double x = r * cos(p), y = r * sin(p), z = sqrt(fmax(0, 1 - r * r));
    mtl_vec3 w = {(float)(x * t.x + y * b.x + z * n.x), (float)(x * t.y + y * b.y + z * n.y),
                  (float)(x * t.z + y * b.z + z * n.z)};
    return w;
}

static mtl_vec3 cross(mtl_vec3 a, mtl_vec3 b)
{
    mtl_vec3 c = {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
    return c;
}

/* A random orthonormal frame. */
static void random_frame(mtl_shading_point *sp, mtl_vec3 *t, mtl_vec3 *b)
{
    memset(sp, 0, sizeof *sp);
    double z = 1 - 2 * rnd(), p = 2 * PI_D * rnd(), r = sqrt(fmax(0, 1 - z * z));
    mtl_vec3 n = {(float)(r * cos(p)), (float)(r * sin(p)), (float)z};
    mtl_vec3 a = fabsf(n.x) < 0.9f ? (mtl_vec3){1, 0, 0} : (mtl_vec3){0, 1, 0};
    mtl_vec3 tt = cross(a, n);
    float l = sqrtf(tt.x * tt.x + tt.y * tt.y + tt.z * tt.z);
    tt.x /= l, tt.y /= l, tt.z /= l;
    sp->normal = n;
    sp->tangent = tt;
    *t = tt;
    *b = cross(n, tt);
}

static int finite_nonneg(float x) { return x >= 0 && x <= 3.0e38f; }

typedef struct errors {
    double worst, sum2;
    long n;
} errors;

static void add_error(errors *e, double tab, double exact, double floor)
{
    double d = fabs(tab - exact) / fmax(fabs(exact), floor);
    if (d > e->worst) e->worst = d;
    e->sum2 += d * d;
    e->n++;
}

typedef struct pair {
    mtl_shading_point sp;
    mtl_vec3 wo, wi;
} pair;

static pair pairs[PAIRS];

static void make_pairs(void)
{
    for (int i = 0; i < PAIRS; i++) {
        mtl_vec3 t, b;
        random_frame(&pairs[i].sp, &t, &b);
        pairs[i].wo = cosine_dir(t, b, pairs[i].sp.normal);
        pairs[i].wi = cosine_dir(t, b, pairs[i].sp.normal);
    }
}

static float cosine(const pair *p, mtl_vec3 w)
{
    mtl_vec3 n = p->sp.normal;
    return w.x * n.x + w.y * n.y + w.z * n.z;
}

/* Exact against tabulated for one block; returns 1 when it was tabulated. */
static int compare_block(const char *name, const mtl_block *blk, double *worst_all)
{
    mtl_bsdf_options plain, tab;
    memset(&plain, 0, sizeof plain);
    tab = plain;
    tab.tabulate = 1;
    mtl_bsdf be, bt;
    int n = mtl_bsdf_setup(&be, blk, &pairs[0].sp, &plain);
    (void)mtl_bsdf_setup(&bt, blk, &pairs[0].sp, &tab);
    if (n < 2 && !mtl_bsdf_is_tabulated(&bt)) {
        mtl_bsdf_eval_result e0, e1;
        memset(&e0, 0, sizeof e0), memset(&e1, 0, sizeof e1);
        mtl_bsdf_eval(&be, pairs[0].wo, pairs[0].wi, &e0);
        mtl_bsdf_eval(&bt, pairs[0].wo, pairs[0].wi, &e1);
        CHECK_MSG(memcmp(&e0, &e1, sizeof e0) == 0, "%s: same bits without a table", name);
        printf("%-28s %d lobe, not tabulated\n", name, n);
        return 0;
    }
    if (!mtl_bsdf_is_tabulated(&bt)) {
        printf("%-28s %d lobes, not tabulated (its terms do not fit the table)\n", name, n);
        return 0;
    }
    /* the mean exact value, for the floor */
    double mean = 0;
    static mtl_bsdf_eval_result ex[PAIRS];
    for (int i = 0; i < PAIRS; i++) {
        (void)mtl_bsdf_setup(&be, blk, &pairs[i].sp, &plain);
        mtl_bsdf_eval(&be, pairs[i].wo, pairs[i].wi, &ex[i]);
        mean += (ex[i].value.r + ex[i].value.g + ex[i].value.b) / (3.0 * PAIRS);
    }
    errors ev = {0, 0, 0}, ep = {0, 0, 0};
    double alb_e = 0, alb_t = 0, pdf_mean = 0;
    for (int i = 0; i < PAIRS; i++) pdf_mean += (ex[i].pdf + ex[i].pdf_reverse) / (2.0 * PAIRS);
    int bad = 0, differ = 0;
    mtl_bsdf copy;
    for (int i = 0; i < PAIRS; i++) {
        const pair *p = &pairs[i];
        mtl_bsdf_setup_from(&copy, &bt, &p->sp);
        mtl_bsdf_eval_result et;
        memset(&et, 0, sizeof et);
        mtl_bsdf_eval(&copy, p->wo, p->wi, &et);
        if (i % 97 == 0) { /* the copy against a tabulated set-up at this point */
            mtl_bsdf own;
            mtl_bsdf_eval_result eo;
            memset(&eo, 0, sizeof eo);
            (void)mtl_bsdf_setup(&own, blk, &p->sp, &tab);
            mtl_bsdf_eval(&own, p->wo, p->wi, &eo);
            differ += memcmp(&eo, &et, sizeof eo) != 0 || !mtl_bsdf_is_tabulated(&copy);
        }
        bad += !finite_nonneg(et.value.r) || !finite_nonneg(et.value.g) ||
               !finite_nonneg(et.value.b) || !finite_nonneg(et.pdf) ||
               !finite_nonneg(et.pdf_reverse);
        add_error(&ev, et.value.r, ex[i].value.r, FLOOR * mean);
        add_error(&ev, et.value.g, ex[i].value.g, FLOOR * mean);
        add_error(&ev, et.value.b, ex[i].value.b, FLOOR * mean);
        add_error(&ep, et.pdf, ex[i].pdf, FLOOR * pdf_mean);
        add_error(&ep, et.pdf_reverse, ex[i].pdf_reverse, FLOOR * pdf_mean);
        /* f cos / (cos / pi): the albedo estimate of cosine-distributed wi */
        double ci = cosine(p, p->wi), w = ci > 0 ? PI_D : 0;
        alb_e += w * (ex[i].value.r + ex[i].value.g + ex[i].value.b) / (3.0 * PAIRS);
        alb_t += w * (et.value.r + et.value.g + et.value.b) / (3.0 * PAIRS);
    }
    double rv = sqrt(ev.sum2 / (double)ev.n), rp = sqrt(ep.sum2 / (double)ep.n);
    double da = alb_e > 0 ? fabs(alb_t - alb_e) / alb_e : 0;
    printf("%-28s %d %s: value worst %.2e rms %.2e | pdfs worst %.2e rms %.2e | "
           "albedo %.4f vs %.4f (rel %.1e)\n",
           name, n, n == 1 ? "lobe" : "lobes", ev.worst, rv, ep.worst, rp, alb_t, alb_e, da);
    CHECK_MSG(bad == 0, "%s: %d non-finite or negative results", name, bad);
    CHECK_MSG(differ == 0, "%s: %d setup_from copies differ from a tabulated set-up", name,
              differ);
    CHECK_MSG(ev.worst <= MAX_REL && ep.worst <= MAX_REL, "%s: worst %.3g / %.3g > %g", name,
              ev.worst, ep.worst, MAX_REL);
    CHECK_MSG(rv <= RMS_REL && rp <= RMS_REL, "%s: rms %.3g / %.3g > %g", name, rv, rp, RMS_REL);
    CHECK_MSG(da <= ALBEDO_REL, "%s: albedo differs by %.3g > %g", name, da, ALBEDO_REL);
    double w = fmax(ev.worst, ep.worst);
    if (w > *worst_all) *worst_all = w;
    return 1;
}

static int is_mtl(const char *s)
{
    size_t n = strlen(s);
    return n > 4 && strcmp(s + n - 4, ".mtl") == 0;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int main(void)
{
    make_pairs();
    const char *dir = MTL_SOURCE_DIR "/stdlib_materials";
    DIR *d = opendir(dir);
    CHECK_MSG(d != NULL, "cannot open %s", dir);
    if (!d) return test_summary("test_bsdf_table");
    char *names[64];
    int count = 0;
    for (struct dirent *e; (e = readdir(d)) && count < 64;)
        if (is_mtl(e->d_name)) names[count++] = strdup(e->d_name);
    closedir(d);
    qsort(names, (size_t)count, sizeof *names, by_name);
    int tabulated = 0, multi = 0, lone_tabulated = 0;
    double worst = 0;
    static mtl_block blk;
    for (int i = 0; i < count; i++) {
        char path[1024], surface[64];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        snprintf(surface, sizeof surface, "%.*s", (int)(strlen(names[i]) - 4), names[i]);
        free(names[i]);
        if (compile_surface_file(path, NULL, &blk) != 0) continue;
        if (blk.kind != MTL_BLOCK_SURFACE) continue; /* hair: tests/hair */
        int tab = compare_block(surface, &blk, &worst);
        mtl_bsdf probe;
        mtl_shading_point sp = pairs[0].sp;
        int lone = mtl_bsdf_setup(&probe, &blk, &sp, NULL) < 2;
        multi += !lone;
        if (lone) {
            lone_tabulated += tab;
            if (strcmp(surface, "Metal") == 0)
                CHECK_MSG(tab, "Metal (a lone conductor) has its Fresnel table");
        } else {
            tabulated += tab;
        }
    }
    if (compile_surface_file(MTL_SOURCE_DIR "/examples/mcqueen_constant.mtl", NULL, &blk) ==
        0) {
        tabulated += compare_block("McQueen", &blk, &worst);
        multi++;
    }
    /* Mixtures with the Kulla-Conty compensation on: the table holds its
     * lobes' 1 - E and sampling share (lobe.h, the Kulla-Conty lobe of a
     * tabulated mixture), and the lobe is built on the table's grid. */
    static const struct {
        const char *file, *label, *set[3][2];
    } comp[] = {
        {"CarPaint", "CarPaint compensated",
         {{"specularEnergyCompensation", "1"}, {"clearcoatRoughness", "0.4"}, {NULL, NULL}}},
        {"Plastic", "Plastic compensated r 0.6",
         {{"specularEnergyCompensation", "1"}, {"specularRoughness", "0.6"}, {NULL, NULL}}},
        {"Rubber", "Rubber compensated beckmann",
         {{"specularEnergyCompensation", "1"}, {"roughSpecularModelType", "beckmann"},
          {NULL, NULL}}},
    };
    for (size_t c = 0; c < sizeof comp / sizeof comp[0]; c++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/%s.mtl", dir, comp[c].file);
        if (compile_surface_file(path, NULL, &blk) != 0) continue;
        int ok = 1;
        for (int k = 0; k < 3 && comp[c].set[k][0]; k++) {
            mtl_error err;
            ok &= mtl_block_set_param(&blk, comp[c].set[k][0], comp[c].set[k][1], NULL, &err) == 0;
        }
        CHECK_MSG(ok, "%s: the settings apply", comp[c].label);
        if (!ok) continue;
        tabulated += compare_block(comp[c].label, &blk, &worst);
        multi++;
    }
    printf("%d of %d mixtures tabulated, %d lone lobes; worst relative difference %.2e "
           "(bound %g)\n",
           tabulated, multi, lone_tabulated, worst, MAX_REL);
    CHECK_MSG(tabulated == multi, "every mixture of the library fits the table");
    return test_summary("test_bsdf_table");
}
