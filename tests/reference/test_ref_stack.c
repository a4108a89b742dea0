/*
 * tests/reference/test_ref_stack.c - the physical stack (ref_stack.c), one
 * section per meson test (argv[1]):
 *   energy       a white, non-absorbing coat (several alpha and eta) over a
 *                white Lambert base keeps the energy: albedo 1 within 3
 *                standard errors and within 0.5 %; a single-scattering coat
 *                (the control) measurably does not.
 *   identity     a smooth coat of eta 1.0001 leaves the base unchanged: f and
 *                albedo of the stack equal the base's within errors and the
 *                physics of eta = 1.0001 (IDENTITY_SLACK).
 *   black        over a black base the stack reflects what the coat alone
 *                reflects: its albedo equals the quadrature of the interface
 *                (single scattering + the compensation's reflected share), and
 *                its f equals the interface's f exactly.
 *   consistency  the f estimate integrated over wi (cosine sampling) equals
 *                the sampling-only albedo estimate, coloured bases and
 *                absorption included: two estimators that share only the
 *                interface and the base.
 * Every comparison is in units of the combined standard error; a case prints
 * one PASS/FAIL line with both values.
 */
#include <string.h>

#include "ref_test.h"

#define SIGMAS 3.0
#define ENERGY_TOL 0.005
/* The interface's E(mu) table interpolation error (test_ref_interface.c). */
#define TABLE_SLACK 5e-4
/* eta = 1.0001 is not eta = 1: f changes by the 1 / eta^2 compression and
 * the internal reflection (~2e-4) and directions bend by < 1e-3 rad. */
#define IDENTITY_SLACK 1e-3
/* Quadrature nodes per axis of the interface's reflectance. */
#define QUAD_N 256

#define WHITE_LAMBERT "diffuseColor=1"
#define BLACK "diffuseGain=0"
#define RED_LAMBERT "diffuseColor=0.8,0.4,0.2"
#define GLOSSY "diffuseGain=0;specularFaceColor=0.9,0.6,0.3;specularEdgeColor=1;" \
               "specularRoughness=0.5"
#define PLASTIC "diffuseColor=0.5,0.3,0.1;specularFaceColor=0.04;specularEdgeColor=1;" \
                "specularRoughness=0.3"
#define METAL "diffuseGain=0;specularFaceColor=0.95,0.64,0.54;specularEdgeColor=1;" \
              "specularRoughness=0.3"

static ref_stack make_stack(double alpha, double eta, double tau_r, double tau_g, double tau_b,
                            int single, const char *base)
{
    ref_stack s;
    ref_stack_params p = {alpha, eta, {tau_r, tau_g, tau_b}, single};
    mtl_block b = ref_test_block(base);
    if (ref_stack_init(&s, &p, &b)) {
        fprintf(stderr, "stack a=%g eta=%g refused\n", alpha, eta);
        exit(1);
    }
    return s;
}

/* ---- energy ---- */

/* The energy cases run in batches until the standard error is below
 * ENERGY_SE_TARGET (so that 3 standard errors stay inside ENERGY_TOL) or the
 * sample budget is spent. */
#define ENERGY_BATCH 25000
#define ENERGY_SE_TARGET 0.0012
#define ENERGY_BUDGET 1500000

static ref_estimate energy_estimate(const ref_stack *s, ref_vec wo, long batch, long budget,
                                    uint64_t seed)
{
    ref_rng rng;
    ref_accum acc = {0};
    ref_estimate e = {0};
    ref_rng_seed(&rng, seed, 0xe7);
    while (acc.n < budget) {
        for (long i = 0; i < batch; i++) {
            double v[3];
            ref_stack_albedo_sample(s, wo, &rng, v);
            ref_accum_add(&acc, v);
        }
        e = ref_accum_get(&acc);
        if (e.se[0] <= ENERGY_SE_TARGET) break;
    }
    return e;
}

/* Within 3 standard errors (plus the table slack) always; within ENERGY_TOL
 * whenever the estimate is precise enough to tell, which the full-scale run
 * must be (the sanitizer build's smaller budget may not be). */
static void energy_case(const ref_stack *s, double alpha, double eta, double mu, long batch,
                        long budget, uint64_t seed)
{
    ref_estimate e = energy_estimate(s, ref_dir(mu, 0.4), batch, budget, seed);
    double d = fabs(e.mean[0] - 1.0), bound = SIGMAS * e.se[0] + TABLE_SLACK;
    int precise = bound <= ENERGY_TOL;
    int ok = d <= bound && (!precise || d <= ENERGY_TOL);
    printf("%s energy a=%.2f eta=%.2f mu=%.2f: albedo %.5f +- %.5f (%ld walks)%s\n",
           ok ? "PASS" : "FAIL", alpha, eta, mu, e.mean[0], e.se[0], e.n,
           precise ? "" : " [not precise enough for the 0.5 % bound at this scale]");
    CHECK_MSG(ok, "white stack albedo %.6f +- %.6f", e.mean[0], e.se[0]);
    if (ref_test_scale() >= 1) CHECK_MSG(precise, "standard error %.5f too large", e.se[0]);
}

static void energy(void)
{
    static const double alphas[] = {0.0, 0.1, 0.5, 1.0}, etas[] = {1.33, 1.5, 2.0};
    static const double mus[] = {1.0, 0.5, 0.1};
    long batch = ref_test_count(ENERGY_BATCH, 5000);
    long budget = ref_test_count(ENERGY_BUDGET, 40000);
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 3; j++) {
            ref_stack s = make_stack(alphas[i], etas[j], 0, 0, 0, 0, WHITE_LAMBERT);
            for (int k = 0; k < 3; k++)
                energy_case(&s, alphas[i], etas[j], mus[k], batch, budget, 100 + 10 * i + k);
        }
    ref_stack c = make_stack(1.0, 1.5, 0, 0, 0, 1, WHITE_LAMBERT);
    ref_estimate e = ref_stack_albedo(&c, ref_dir(0.5, 0.4), batch, 7);
    int lost = e.mean[0] < 1.0 - SIGMAS * e.se[0] - TABLE_SLACK;
    printf("%s control: single-scattering coat a=1 eta=1.5 mu=0.5 loses energy: %.5f +- %.5f\n",
           lost ? "PASS" : "FAIL", e.mean[0], e.se[0]);
    CHECK(lost);
}

/* ---- identity ---- */

static void identity_case(const char *name, const char *base, long n)
{
    ref_stack s = make_stack(0.0, 1.0001, 0, 0, 0, 0, base);
    mtl_block b = ref_test_block(base);
    mtl_bsdf bb;
    mtl_shading_point sp = ref_shading_point();
    mtl_bsdf_setup(&bb, &b, &sp, NULL);
    static const double mus[][2] = {{0.9, 0.7}, {0.5, 0.3}, {0.3, 0.8}, {0.7, 0.2}};
    for (int k = 0; k < 4; k++) {
        ref_vec wo = ref_dir(mus[k][0], 0.2), wi = ref_dir(mus[k][1], 2.5 + k);
        ref_estimate f = ref_stack_f(&s, wo, wi, n / 10, 40 + k);
        double fb[3], zero[3] = {0, 0, 0};
        ref_bsdf_eval(&bb, wo, wi, fb);
        double slack = IDENTITY_SLACK * fmax(fb[0], fmax(fb[1], fb[2]));
        double sig = ref_test_sigmas(f.mean, f.se, fb, zero, slack);
        printf("%s identity %s f(mu_o=%.1f, mu_i=%.1f): stack %.5f %.5f %.5f base %.5f %.5f %.5f"
               " (%.2f sigma beyond slack)\n", sig <= SIGMAS ? "PASS" : "FAIL", name, mus[k][0],
               mus[k][1], f.mean[0], f.mean[1], f.mean[2], fb[0], fb[1], fb[2], sig);
        CHECK_MSG(sig <= SIGMAS, "identity f %.3f sigma", sig);
    }
    ref_vec wo = ref_dir(0.6, 0.2);
    ref_estimate a = ref_stack_albedo(&s, wo, n, 50), ab = ref_bsdf_albedo(&bb, wo, n, 51);
    double sig = ref_test_sigmas(a.mean, a.se, ab.mean, ab.se, IDENTITY_SLACK);
    printf("%s identity %s albedo(mu_o=0.6): stack %.5f %.5f %.5f base %.5f %.5f %.5f\n",
           sig <= SIGMAS ? "PASS" : "FAIL", name, a.mean[0], a.mean[1], a.mean[2], ab.mean[0],
           ab.mean[1], ab.mean[2]);
    CHECK_MSG(sig <= SIGMAS, "identity albedo %.3f sigma", sig);
}

static void identity(void)
{
    long n = ref_test_count(200000, 40000);
    identity_case("red lambert", RED_LAMBERT, n);
    identity_case("glossy r=0.5", GLOSSY, n);
}

/* ---- black ---- */

static void black(void)
{
    static const double alphas[] = {0.0, 0.2, 0.7}, etas[] = {1.5, 2.4};
    static const double mus[] = {0.9, 0.4, 0.1};
    long n = ref_test_count(100000, 40000);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 2; j++) {
            ref_stack s = make_stack(alphas[i], etas[j], 0, 0, 0, 0, BLACK);
            CHECK(s.base_black);
            for (int k = 0; k < 3; k++) {
                ref_vec wo = ref_dir(mus[k], 0.4), wi = ref_dir(0.6, 3.0);
                ref_estimate a = ref_stack_albedo(&s, wo, n, 200 + k);
                double q = ref_interface_reflectance(&s.coat, mus[k], QUAD_N);
                double d = fabs(a.mean[0] - q);
                int ok = d <= SIGMAS * a.se[0] + 1e-4;
                printf("%s black a=%.2f eta=%.2f mu=%.2f: stack albedo %.5f +- %.5f, coat"
                       " quadrature %.5f\n", ok ? "PASS" : "FAIL", alphas[i], etas[j], mus[k],
                       a.mean[0], a.se[0], q);
                CHECK_MSG(ok, "black base %.6f vs %.6f", a.mean[0], q);
                ref_estimate f = ref_stack_f(&s, wo, wi, 1, 1 + k);
                double fc = ref_interface_eval(&s.coat, wo, wi, NULL);
                CHECK_MSG(f.mean[1] == fc, "black f %.9g vs %.9g", f.mean[1], fc);
            }
        }
}

/* ---- consistency ---- */

/* Integral of the f estimate times cos over the hemisphere by cosine
 * sampling: pi f per sample, one walk each. */
static ref_estimate integrate_f(const ref_stack *s, ref_vec wo, long n, uint64_t seed)
{
    ref_rng rng;
    ref_accum acc = {0};
    ref_rng_seed(&rng, seed, 77);
    for (long i = 0; i < n; i++) {
        double u1 = ref_rng_next(&rng), u2 = ref_rng_next(&rng), v[3];
        ref_vec wi = ref_dir(sqrt(1.0 - u1), 2.0 * REF_PI * u2);
        ref_stack_eval(s, wo, wi, &rng, v);
        for (int c = 0; c < 3; c++) v[c] *= REF_PI;
        ref_accum_add(&acc, v);
    }
    return ref_accum_get(&acc);
}

static void consistency_case(const char *name, ref_stack s, double mu, long n)
{
    ref_vec wo = ref_dir(mu, 0.9);
    ref_estimate fi = integrate_f(&s, wo, n, 300), a = ref_stack_albedo(&s, wo, n, 301);
    if (s.coat.smooth) /* the delta reflection is in the albedo, not in f */
        for (int c = 0; c < 3; c++) a.mean[c] -= ref_fresnel(mu, s.coat.eta);
    double sig = ref_test_sigmas(fi.mean, fi.se, a.mean, a.se, 0.0);
    printf("%s consistency %s mu=%.2f: int f cos %.5f %.5f %.5f (+- %.5f), albedo %.5f %.5f"
           " %.5f (+- %.5f): %.2f sigma\n", sig <= SIGMAS ? "PASS" : "FAIL", name, mu,
           fi.mean[0], fi.mean[1], fi.mean[2], fi.se[0], a.mean[0], a.mean[1], a.mean[2],
           a.se[0], sig);
    CHECK_MSG(sig <= SIGMAS, "consistency %s %.3f sigma", name, sig);
}

static void consistency(void)
{
    long n = ref_test_count(150000, 30000);
    consistency_case("a=0.3 eta=1.5 white lambert", make_stack(0.3, 1.5, 0, 0, 0, 0,
                     WHITE_LAMBERT), 0.7, n);
    consistency_case("a=0.3 eta=1.5 white lambert", make_stack(0.3, 1.5, 0, 0, 0, 0,
                     WHITE_LAMBERT), 0.2, n);
    consistency_case("a=0.1 eta=1.5 tau plastic", make_stack(0.1, 1.5, 0.1, 0.3, 0.6, 0,
                     PLASTIC), 0.5, n);
    consistency_case("smooth eta=1.5 tau red lambert", make_stack(0.0, 1.5, 0.2, 0.1, 0.05, 0,
                     RED_LAMBERT), 0.5, n);
    consistency_case("a=0.6 eta=2 metal", make_stack(0.6, 2.0, 0, 0, 0, 0, METAL), 0.3, n);
    consistency_case("a=0.05 eta=1.5 glossy", make_stack(0.05, 1.5, 0, 0, 0, 0, GLOSSY), 0.8,
                     n);
}

int main(int argc, char **argv)
{
    const char *part = argc > 1 ? argv[1] : "all";
    int all = !strcmp(part, "all");
    if (all || !strcmp(part, "energy")) energy();
    if (all || !strcmp(part, "identity")) identity();
    if (all || !strcmp(part, "black")) black();
    if (all || !strcmp(part, "consistency")) consistency();
    return test_summary(part);
}
