/*
 * tests/hair/test_hair_furnace.c - white furnace of the hair model
 * (REFERENCES.md sec. 1.2, 16): with sigma_a = 0, every gain and the energy
 * compensation 1, the integral of S(wo, .) over the sphere is 1 for every wo
 * and h. Three checks:
 *   1. d'Eon's Mp alone integrates to 1 (against cos theta_i d theta_i) to
 *      1e-4 at v from 5e-4 to 10 (composite Simpson, 20000 panels);
 *   2. an independent quadrature of mtl_hair_eval (nested adaptive Simpson,
 *      tests/hair/hair_test.h; it never calls the sampler) gives 1 within
 *      0.2 % over roughness {0.05, 0.1, 0.3, 0.6, 1} x h x tilt x both
 *      residual models; the pdf integrates to 1 as well;
 *   3. the model's own importance sampling (mean of value / pdf) gives 1
 *      within 0.2 % on a larger grid. For a white fibre value / pdf is the sum
 *      of the attenuations, 1, in every sample, so this check is of the
 *      sample weights and of lost samples; the densities' normalisation is
 *      what check 2 and the chi-square test (test_hair_chi2) establish.
 * Argument "K/N" runs shard K of N of check 2.
 */
#include <stdio.h>

#include "../../runtime/src/hair/hair_internal.h"
#include "../../runtime/src/lobes/fibre.h"
#include "hair_test.h"

#define FURNACE_TOL 0.002

/* 1. int Mp(theta_i, theta_o; v) cos(theta_i) d theta_i over [-pi/2, pi/2]. */
static void check_mp_normalisation(stat_tally *t)
{
    const double vs[] = {5e-4, 1e-3, 5e-3, 0.01, 0.02, 0.05, 0.1, 0.3, 1, 10};
    const double thetas[] = {0, 0.5, 1.2, 1.5};
    const int n = 20000;
    double worst = 0;
    for (unsigned a = 0; a < sizeof vs / sizeof vs[0]; a++) {
        for (unsigned b = 0; b < sizeof thetas / sizeof thetas[0]; b++) {
            double so = sin(thetas[b]), co = cos(thetas[b]), sum = 0, h = HT_PI / n;
            for (int k = 0; k <= n; k++) {
                double th = -HT_PI / 2 + k * h, w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
                sum += w * fibre_mp(sin(th), cos(th), so, co, vs[a]) * cos(th);
            }
            sum *= h / 3;
            worst = fmax(worst, fabs(sum - 1));
            if (fabs(sum - 1) > 1e-4)
                stat_report(t, 0, "Mp normalisation v=%g theta_o=%g: %.7f", vs[a], thetas[b], sum);
        }
    }
    stat_report(t, worst <= 1e-4, "Mp normalisation, v in [5e-4, 10], 4 theta_o: max |int - 1| = %.2e (tol 1e-4)", worst);
}

/* 1b. The residual densities alone integrate to 1 over the sphere (their
 * weight in a white fibre, A_3, is too small for check 2 to see a
 * normalisation error in them): midpoint rule, 2000 x 2000 in (theta, dphi). */
static void check_residual_normalisation(stat_tally *t)
{
    const int n = 2000;
    for (int m = 0; m < 2; m++) {
        double sum = 0, dt = HT_PI / n, dp = 2 * HT_PI / n;
        for (int a = 0; a < n; a++) {
            double th = -HT_PI / 2 + (a + 0.5) * dt, inner = 0;
            for (int b = 0; b < n; b++)
                inner += hair_residual_density(m, cos(th), -HT_PI + (b + 0.5) * dp);
            sum += inner * dp * cos(th) * dt;
        }
        stat_report(t, fabs(sum - 1) <= 1e-5, "residual density %s: integral %.8f (tol 1e-5)",
                    m ? "kajiya" : "zinke", sum);
    }
}

/* 2. The independent quadrature over the grid. */
static void check_quadrature(stat_tally *t, int shard, int nshards)
{
    const double rough[] = {0.05, 0.1, 0.3, 0.6, 1};
    const double hs[] = {-1, -0.3, 0.6, 1};
    const double tilts[] = {0, 10};
    const double theta_o[] = {0, 0.6, 1.2, -1.0};
    int idx = 0;
    for (int r = 0; r < 5; r++)
        for (int hi = 0; hi < 4; hi++)
            for (int ti = 0; ti < 2; ti++, idx++) {
                if (idx % nshards != shard - 1)
                    continue;
                int model = (idx / 2) % 2;
                mtl_hair_params p = ht_white(rough[r], tilts[ti], model);
                mtl_hair_state s;
                mtl_hair_setup(&s, &p, (float)hs[hi]);
                double th = theta_o[idx % 4];
                mtl_vec3 wo = ht_dir(th, 0.3);
                int panels = rough[r] < 0.08 ? 320 : (rough[r] < 0.2 ? 160 : 48);
                double out[4];
                long evals;
                double t0 = stat_seconds();
                ht_sphere_integral(&s, wo, panels, 2e-5, out, &evals);
                double worst = fmax(fabs(out[0] - 1), fmax(fabs(out[1] - 1), fabs(out[2] - 1)));
                stat_report(t, worst <= FURNACE_TOL && fabs(out[3] - 1) <= FURNACE_TOL,
                            "furnace quadrature r=%.2f h=%+.1f tilt=%g %s theta_o=%+.1f: "
                            "S %.6f %.6f %.6f pdf %.6f (%ld evals, %.2f s)",
                            rough[r], hs[hi], tilts[ti], model ? "kajiya" : "zinke", th, out[0],
                            out[1], out[2], out[3], evals, stat_seconds() - t0);
            }
}

/* 3. Importance sampling: the mean of value / pdf. */
static void check_sampled(stat_tally *t)
{
    const double rough[] = {0.05, 0.1, 0.3, 0.6, 1};
    const double hs[] = {-1, -0.999999, -0.5, 0, 0.3, 0.8, 1};
    const double tilts[] = {-10, 0, 2, 10};
    const double theta_o[] = {-1.5, -0.7, 0, 0.4, 1.1, 1.5707963};
    long n = stat_count(4000, 200);
    stat_rng rng;
    stat_rng_seed(&rng, 7, 1);
    double worst = 0;
    long cases = 0;
    for (int r = 0; r < 5; r++)
        for (int hi = 0; hi < 7; hi++)
            for (int ti = 0; ti < 4; ti++)
                for (int oi = 0; oi < 6; oi++, cases++) {
                    mtl_hair_params p = ht_white(rough[r], tilts[ti], (int)(cases % 2));
                    mtl_hair_state s;
                    mtl_hair_setup(&s, &p, (float)hs[hi]);
                    mtl_vec3 wo = ht_dir(theta_o[oi], 2 * HT_PI * stat_rng_double(&rng));
                    double sum[3] = {0, 0, 0};
                    for (long k = 0; k < n; k++) {
                        float u[4] = {stat_rng_float(&rng), stat_rng_float(&rng),
                                      stat_rng_float(&rng), stat_rng_float(&rng)};
                        mtl_vec3 wi;
                        mtl_rgb v;
                        float pdf;
                        if (mtl_hair_sample(&s, wo, u, &wi, &v, &pdf) && pdf > 0) {
                            sum[0] += v.r / pdf, sum[1] += v.g / pdf, sum[2] += v.b / pdf;
                        }
                    }
                    for (int c = 0; c < 3; c++) {
                        double e = fabs(sum[c] / n - 1);
                        if (e > worst)
                            worst = e;
                        if (e > FURNACE_TOL)
                            stat_report(t, 0, "furnace sampled r=%.2f h=%g tilt=%g theta_o=%g: %.6f",
                                        rough[r], hs[hi], tilts[ti], theta_o[oi], sum[c] / n);
                    }
                }
    stat_report(t, worst <= FURNACE_TOL,
                "furnace sampled: %ld cases (r x h x tilt x theta_o), %ld samples each: max |E - 1| = %.2e (tol %.3f)",
                cases, n, worst, FURNACE_TOL);
}

int main(int argc, char **argv)
{
    int shard, nshards;
    if (stat_shard_parse(argc, argv, &shard, &nshards) != 0)
        return 2;
    stat_tally t = {0, 0, 0};
    double t0 = stat_seconds();
    if (shard == 1) {
        check_mp_normalisation(&t);
        check_residual_normalisation(&t);
        check_sampled(&t);
    }
    check_quadrature(&t, shard, nshards);
    return stat_finish(&t, "test_hair_furnace", t0);
}
