/*
 * tests/reference/test_ref_interface.c - the reference's rough dielectric
 * interface on its own (ref_interface.c):
 *   - compensated, it keeps all the energy from either side: the mean of its
 *     own sample weights f |cos| / pdf is 1 within 3 standard errors (plus the
 *     table's interpolation error TABLE_SLACK);
 *   - uncompensated, the same estimator agrees with the quadrature of the
 *     single scattering (sampler against quadrature);
 *   - uncompensated, it loses energy at alpha = 1 (the test has power);
 *   - the energy form is reciprocal, f(a, b) / n_b^2 = f(b, a) / n_a^2,
 *     compensation lobes included (REFERENCES.md sec. 1.3).
 */
#include "ref_test.h"

#define SAMPLES_BASE 200000
#define SAMPLES_MIN 20000
#define SIGMAS 3.0
/* Interpolation error of the E(mu) table between its nodes (uniform in
 * sqrt(mu), 64 nodes): a deterministic bias of the compensation's energy. */
#define TABLE_SLACK 5e-4
/* Quadrature nodes per axis for the single-scattering reference. */
#define QUAD_N 256
#define RECIP_PAIRS 2000
#define RECIP_TOL 1e-9

static const double alphas[] = {0.05, 0.3, 0.7, 1.0};
static const double etas[] = {1.33, 1.5, 2.4};
static const double mus[] = {1.0, 0.5, 0.1};

/* Mean weight of n samples of the interface from wo; failed samples are 0. */
static ref_estimate sampled_albedo(const ref_interface *s, ref_vec wo, long n, uint64_t seed)
{
    ref_rng rng;
    ref_accum a = {0};
    ref_rng_seed(&rng, seed, 7);
    for (long i = 0; i < n; i++) {
        double u[3] = {ref_rng_next(&rng), ref_rng_next(&rng), ref_rng_next(&rng)};
        ref_sample smp;
        double w = ref_interface_sample(s, wo, u, &smp) ? smp.weight : 0.0;
        double v[3] = {w, w, w};
        ref_accum_add(&a, v);
    }
    return ref_accum_get(&a);
}

static void check_energy(double alpha, double eta, long n)
{
    ref_interface c, ss;
    CHECK(ref_interface_init(&c, alpha, eta, 1) == 0);
    CHECK(ref_interface_init(&ss, alpha, eta, 0) == 0);
    for (int side = 0; side < 2; side++)
        for (size_t k = 0; k < sizeof mus / sizeof mus[0]; k++) {
            ref_vec wo = ref_dir(mus[k], 0.3);
            if (side) wo.z = -wo.z;
            ref_estimate e = sampled_albedo(&c, wo, n, 11 + k);
            double d = fabs(e.mean[0] - 1.0);
            printf("%s compensated a=%.2f eta=%.2f side=%d mu=%.2f: E = %.5f +- %.5f\n",
                   d <= SIGMAS * e.se[0] + TABLE_SLACK ? "PASS" : "FAIL", alpha, eta, side,
                   mus[k], e.mean[0], e.se[0]);
            CHECK_MSG(d <= SIGMAS * e.se[0] + TABLE_SLACK, "energy %.6f", e.mean[0]);
            double r, t;
            ref_interface_ss_albedo(&ss, side, mus[k], QUAD_N, &r, &t);
            ref_estimate q = sampled_albedo(&ss, wo, n, 29 + k);
            double dq = fabs(q.mean[0] - (r + t));
            printf("%s single-scattering sampler vs quadrature: %.5f +- %.5f vs %.5f\n",
                   dq <= SIGMAS * q.se[0] + 1e-4 ? "PASS" : "FAIL", q.mean[0], q.se[0], r + t);
            CHECK_MSG(dq <= SIGMAS * q.se[0] + 1e-4, "ss %.6f vs %.6f", q.mean[0], r + t);
        }
}

/* Control: without compensation a rough interface must measurably lose energy. */
static void check_control(long n)
{
    ref_interface ss;
    CHECK(ref_interface_init(&ss, 1.0, 1.5, 0) == 0);
    ref_estimate e = sampled_albedo(&ss, ref_dir(0.1, 0.3), n, 5);
    int lost = e.mean[0] < 1.0 - SIGMAS * e.se[0] - TABLE_SLACK;
    printf("%s control: uncompensated a=1 eta=1.5 mu=0.1 loses energy: E = %.5f +- %.5f\n",
           lost ? "PASS" : "FAIL", e.mean[0], e.se[0]);
    CHECK(lost);
}

static void check_reciprocity(double alpha, double eta)
{
    ref_interface c;
    ref_rng rng;
    CHECK(ref_interface_init(&c, alpha, eta, 1) == 0);
    ref_rng_seed(&rng, 3, 9);
    double worst = 0;
    for (int i = 0; i < RECIP_PAIRS; i++) {
        ref_vec a = ref_dir(2.0 * ref_rng_next(&rng) - 1.0, 2.0 * REF_PI * ref_rng_next(&rng));
        ref_vec b = ref_dir(2.0 * ref_rng_next(&rng) - 1.0, 2.0 * REF_PI * ref_rng_next(&rng));
        double na = a.z > 0 ? 1.0 : eta, nb = b.z > 0 ? 1.0 : eta;
        double fab = ref_interface_eval(&c, a, b, NULL) / (nb * nb);
        double fba = ref_interface_eval(&c, b, a, NULL) / (na * na);
        double scale = fmax(fabs(fab), fabs(fba));
        if (scale > 0) worst = fmax(worst, fabs(fab - fba) / scale);
    }
    printf("%s reciprocity a=%.2f eta=%.2f: worst relative difference %.3g\n",
           worst <= RECIP_TOL ? "PASS" : "FAIL", alpha, eta, worst);
    CHECK_MSG(worst <= RECIP_TOL, "reciprocity %.3g", worst);
}

int main(void)
{
    long n = ref_test_count(SAMPLES_BASE, SAMPLES_MIN);
    for (size_t i = 0; i < sizeof alphas / sizeof alphas[0]; i++)
        for (size_t j = 0; j < sizeof etas / sizeof etas[0]; j++) {
            check_energy(alphas[i], etas[j], n);
            check_reciprocity(alphas[i], etas[j]);
        }
    check_control(n);
    return test_summary("ref-interface");
}
