/*
 * tests/reference/ref_mix.c - closure-space mixing: what a mask m means
 * physically for a pixel that layer A covers to the fraction m and layer B
 * to the rest. Light reflected from the pixel is the area-weighted sum of the
 * two closures, f = m f_A + (1 - m) f_B, and so is the albedo; the
 * parameter-space "over" of the compiler is judged against this (issue 5,
 * chart 3). Both closures go through the public mtl_bsdf API.
 */
#include <math.h>
#include <string.h>

#include "ref.h"

/* Largest float below 1 (see ref_stack.c). */
#define FLOAT_BELOW_ONE 0.99999994f

mtl_shading_point ref_shading_point(void)
{
    mtl_shading_point sp = {.normal = {0, 0, 1}, .tangent = {1, 0, 0}};
    return sp;
}

void ref_mix_init(ref_mix *x, const mtl_block *a, const mtl_block *b, double m)
{
    mtl_shading_point sp = ref_shading_point();
    (void)mtl_bsdf_setup(&x->a, a, &sp, NULL);
    (void)mtl_bsdf_setup(&x->b, b, &sp, NULL);
    x->m = fmin(fmax(m, 0.0), 1.0);
}

void ref_bsdf_eval(const mtl_bsdf *b, ref_vec wo, ref_vec wi, double out[3])
{
    mtl_bsdf_eval_result r;
    mtl_bsdf_eval(b, ref_to_mtl(wo), ref_to_mtl(wi), &r);
    out[0] = r.value.r;
    out[1] = r.value.g;
    out[2] = r.value.b;
}

void ref_mix_eval(const ref_mix *x, ref_vec wo, ref_vec wi, double out[3])
{
    double fa[3], fb[3];
    ref_bsdf_eval(&x->a, wo, wi, fa);
    ref_bsdf_eval(&x->b, wo, wi, fb);
    for (int c = 0; c < 3; c++) out[c] = x->m * fa[c] + (1.0 - x->m) * fb[c];
}

/* Mean of f |cos| / pdf over the BSDF's own samples; a failed sample counts
 * as 0 (its probability is the pdf's missing mass). */
ref_estimate ref_bsdf_albedo(const mtl_bsdf *b, ref_vec wo, long n, uint64_t seed)
{
    ref_rng rng;
    ref_accum acc = {0};
    ref_rng_seed(&rng, seed, 0xa1b);
    mtl_vec3 o = ref_to_mtl(wo);
    for (long i = 0; i < n; i++) {
        float u[3];
        for (int k = 0; k < 3; k++) u[k] = fminf((float)ref_rng_next(&rng), FLOAT_BELOW_ONE);
        mtl_bsdf_sample_result r;
        double v[3] = {0, 0, 0};
        if (mtl_bsdf_sample(b, o, u, &r) && r.pdf > 0) {
            double k = fabs((double)r.wi.z) / r.pdf;
            v[0] = r.value.r * k;
            v[1] = r.value.g * k;
            v[2] = r.value.b * k;
        }
        ref_accum_add(&acc, v);
    }
    return ref_accum_get(&acc);
}

ref_estimate ref_mix_albedo(const ref_mix *x, ref_vec wo, long n, uint64_t seed)
{
    ref_estimate a = ref_bsdf_albedo(&x->a, wo, n, seed);
    ref_estimate b = ref_bsdf_albedo(&x->b, wo, n, seed + 1);
    ref_estimate e = {.n = 2 * n};
    double m = x->m;
    for (int c = 0; c < 3; c++) {
        e.mean[c] = m * a.mean[c] + (1.0 - m) * b.mean[c];
        e.se[c] = sqrt(m * m * a.se[c] * a.se[c] + (1.0 - m) * (1.0 - m) * b.se[c] * b.se[c]);
    }
    return e;
}

/* Longest "name=value" assignment of ref_block_make. */
#define SETTING_MAX 256

int ref_block_make(mtl_block *b, const char *settings, mtl_error *err)
{
    mtl_block_init(b);
    for (const char *p = settings; p && *p;) {
        const char *end = strchr(p, ';');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        char item[SETTING_MAX];
        if (len >= sizeof item) return mtl_error_set(err, "setting too long: %.40s", p);
        memcpy(item, p, len);
        item[len] = 0;
        char *eq = strchr(item, '=');
        if (len > 0) {
            if (!eq) return mtl_error_set(err, "setting without '=': %s", item);
            *eq = 0;
            if (mtl_block_set_param(b, item, eq + 1, NULL, err)) return -1;
        }
        p = end ? end + 1 : p + len;
    }
    return 0;
}
