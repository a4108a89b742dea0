/*
 * tests/reference/test_ref_mix.c - closure-space mixing (ref_mix.c):
 *   - the ends: m = 1 is A and m = 0 is B, value for value;
 *   - a block mixed with itself is itself at every m (to float rounding);
 *   - the mix's albedo (m A_a + (1 - m) A_b from each block's own importance
 *     sampling) equals the cosine-sampled integral of the mix's f: two
 *     estimators that share only mtl_bsdf_eval, within 3 standard errors.
 */
#include "ref_test.h"

#define SIGMAS 3.0
#define PAIRS 500
#define SELF_TOL 1e-6

#define BLOCK_A "diffuseColor=0.8,0.2,0.1;specularFaceColor=0.04;specularEdgeColor=1;" \
                "specularRoughness=0.2"
#define BLOCK_B "diffuseColor=0.1,0.3,0.6;specularFaceColor=0.5;specularEdgeColor=1;" \
                "specularRoughness=0.6"

static ref_vec random_upper(ref_rng *r)
{
    return ref_dir(1e-3 + (1.0 - 1e-3) * ref_rng_next(r), 2.0 * REF_PI * ref_rng_next(r));
}

static void check_ends_and_self(const mtl_block *a, const mtl_block *b)
{
    ref_mix one, zero, self;
    ref_mix_init(&one, a, b, 1.0);
    ref_mix_init(&zero, a, b, 0.0);
    ref_mix_init(&self, a, a, 0.37);
    ref_rng rng;
    ref_rng_seed(&rng, 1, 2);
    double worst_end = 0, worst_self = 0;
    for (int i = 0; i < PAIRS; i++) {
        ref_vec wo = random_upper(&rng), wi = random_upper(&rng);
        double m1[3], m0[3], ms[3], fa[3], fb[3];
        ref_mix_eval(&one, wo, wi, m1);
        ref_mix_eval(&zero, wo, wi, m0);
        ref_mix_eval(&self, wo, wi, ms);
        ref_bsdf_eval(&one.a, wo, wi, fa);
        ref_bsdf_eval(&one.b, wo, wi, fb);
        for (int c = 0; c < 3; c++) {
            worst_end = fmax(worst_end, fmax(fabs(m1[c] - fa[c]), fabs(m0[c] - fb[c])));
            worst_self = fmax(worst_self, fabs(ms[c] - fa[c]) / fmax(fa[c], 1e-30));
        }
    }
    printf("%s mix ends: worst difference %.3g\n", worst_end == 0 ? "PASS" : "FAIL", worst_end);
    CHECK(worst_end == 0);
    printf("%s mix of a block with itself: worst relative difference %.3g\n",
           worst_self <= SELF_TOL ? "PASS" : "FAIL", worst_self);
    CHECK(worst_self <= SELF_TOL);
}

/* Cosine-sampled integral of the mix's f |cos|. */
static ref_estimate integrate_mix(const ref_mix *x, ref_vec wo, long n, uint64_t seed)
{
    ref_rng rng;
    ref_accum acc = {0};
    ref_rng_seed(&rng, seed, 3);
    for (long i = 0; i < n; i++) {
        double u1 = ref_rng_next(&rng), u2 = ref_rng_next(&rng), v[3];
        ref_mix_eval(x, wo, ref_dir(sqrt(1.0 - u1), 2.0 * REF_PI * u2), v);
        for (int c = 0; c < 3; c++) v[c] *= REF_PI;
        ref_accum_add(&acc, v);
    }
    return ref_accum_get(&acc);
}

static void check_albedo(const mtl_block *a, const mtl_block *b, long n)
{
    static const double masks[] = {0.0, 0.3, 0.8, 1.0}, mus[] = {0.9, 0.4};
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 2; k++) {
            ref_mix x;
            ref_mix_init(&x, a, b, masks[i]);
            ref_vec wo = ref_dir(mus[k], 0.5);
            ref_estimate is = ref_mix_albedo(&x, wo, n, 10 + k), q = integrate_mix(&x, wo, n, 20);
            double sig = ref_test_sigmas(is.mean, is.se, q.mean, q.se, 0.0);
            printf("%s mix albedo m=%.1f mu=%.1f: sampled %.5f %.5f %.5f, integrated %.5f %.5f"
                   " %.5f: %.2f sigma\n", sig <= SIGMAS ? "PASS" : "FAIL", masks[i], mus[k],
                   is.mean[0], is.mean[1], is.mean[2], q.mean[0], q.mean[1], q.mean[2], sig);
            CHECK_MSG(sig <= SIGMAS, "mix albedo %.3f sigma", sig);
        }
}

int main(void)
{
    mtl_block a = ref_test_block(BLOCK_A), b = ref_test_block(BLOCK_B);
    check_ends_and_self(&a, &b);
    check_albedo(&a, &b, ref_test_count(200000, 20000));
    return test_summary("ref-mix");
}
