/*
 * tests/subsurface/test_sss_profiles.c - the diffusion profiles of
 * mtl/bssrdf.h (Jensen, d'Eon, Burley):
 *   1. normalisation: int R(r) 2 pi r dr (independent quadrature) equals the
 *      albedo the profile was inverted for, to 1e-3 relative, over a grid of
 *      albedos, dmfps and IORs;
 *   2. the radial pdf integrates to 1, and rmax leaves MTL_BSSRDF_TAIL outside;
 *   3. chi-square of mtl_bssrdf_sample_radius against mtl_bssrdf_radius_pdf;
 *   4. probe rays: against a sphere tangent at the entry point, the probe
 *      estimator (n hits, one picked, weight n eval / probe_pdf) gives the
 *      profile's energy within the sphere's chord range (Archimedes: the cap
 *      of chord rho has area pi rho^2, so it is int_0^{2 Rs} R 2 pi rho drho).
 */
#include <stdio.h>
#include <stdlib.h>

#include "harness.h"
#include "sss_test.h"
#include "stat.h"

static const char *model_name[] = {"jensen", "deon", "burley"};

typedef struct prof_ctx {
    const mtl_bssrdf *b;
    int c;
} prof_ctx;

static double energy_density(void *ctx, double r)
{
    prof_ctx *p = ctx;
    return 2 * TPI * r * rgb_at(mtl_bssrdf_profile(p->b, (float)r), p->c);
}

static double pdf_density(void *ctx, double r)
{
    prof_ctx *p = ctx;
    return mtl_bssrdf_radius_pdf(p->b, p->c, (float)r);
}

static int setup_grey(mtl_bssrdf *b, int model, float A, float ld, float ior)
{
    mtl_bssrdf_params p = {.model = model, .albedo = {A, A, A}, .dmfp = {ld, ld, ld}, .gain = 1,
                           .ior = ior};
    return mtl_bssrdf_setup(b, &p, 0);
}

static void test_normalisation(void)
{
    static const float As[] = {0.001f, 0.01f, 0.05f, 0.1f, 0.2f, 0.3f, 0.5f, 0.7f, 0.8f,
                               0.9f, 0.95f, 0.99f, 0.999f};
    static const float lds[] = {1e-4f, 0.1f, 1, 10, 1e4f};
    static const float iors[] = {1, 1.4f, 2.5f};
    double worst[3] = {0, 0, 0};
    for (int m = 0; m < 3; m++)
        for (unsigned ia = 0; ia < sizeof As / sizeof *As; ia++)
            for (unsigned il = 0; il < sizeof lds / sizeof *lds; il++)
                for (unsigned ii = 0; ii < 3; ii++) {
                    mtl_bssrdf b;
                    CHECK(setup_grey(&b, m, As[ia], lds[il], iors[ii]) == 3);
                    prof_ctx ctx = {&b, 1};
                    double ld = lds[il], far = 400 * ld + 40 * b.ch[1].rmax;
                    double I = radial_integral(energy_density, &ctx, 1e-7 * ld, far, 300);
                    double rel = fabs(I - As[ia]) / As[ia];
                    worst[m] = fmax(worst[m], rel);
                    CHECK_MSG(rel <= 1e-3, "%s A %g ld %g ior %g: integral %.7g", model_name[m],
                              As[ia], ld, iors[ii], I);
                    double P = radial_integral(pdf_density, &ctx, 1e-7 * ld, far, 300);
                    CHECK_MSG(fabs(P - 1) <= 1e-4, "%s A %g ld %g: pdf integral %.7g", model_name[m],
                              As[ia], ld, P);
                    /* rmax: the energy beyond it is MTL_BSSRDF_TAIL of the total */
                    double rm = b.ch[1].rmax;
                    double out = interval_integral(pdf_density, &ctx, rm, far, 200);
                    CHECK_MSG(fabs(out - MTL_BSSRDF_TAIL) <= 2e-5, "%s A %g ld %g: beyond rmax %.6g",
                              model_name[m], As[ia], ld, out);
                }
    printf("normalisation, worst |int R 2 pi r dr - A| / A: jensen %.2e, deon %.2e, burley %.2e\n",
           worst[0], worst[1], worst[2]);
}

/* 40 log-spaced bins between 1e-3 l_d and 40 l_d, plus the two ends. */
#define NBINS 42
static double bin_edge(double ld, int i)
{
    if (i <= 0) return 0;
    if (i >= NBINS) return INFINITY;
    return ld * 1e-3 * pow(4e4, (i - 1) / (double)(NBINS - 2));
}

static double chi2_one(int m, float A, float ld, long n, uint64_t seed, int *dof_out)
{
    mtl_bssrdf b;
    setup_grey(&b, m, A, ld, 1.4f);
    prof_ctx ctx = {&b, 0};
    long obs[NBINS] = {0};
    sss_rng rng;
    sss_rng_seed(&rng, seed, 0);
    for (long i = 0; i < n; i++) {
        double r = mtl_bssrdf_sample_radius(&b, 0, sss_rng_float(&rng));
        int k = 0;
        while (k < NBINS - 1 && r >= bin_edge(ld, k + 1)) k++;
        obs[k]++;
    }
    double exp_[NBINS], chi2 = 0, eo = 0, ee = 0;
    int dof = 0;
    double far = 400.0 * ld + 40.0 * b.ch[0].rmax; /* the dipoles' tail reaches ~rmax / A */
    for (int k = 0; k < NBINS; k++) {
        double lo = bin_edge(ld, k), hi = fmin(bin_edge(ld, k + 1), far);
        exp_[k] = n * (lo == 0 ? radial_integral(pdf_density, &ctx, 1e-6 * hi, hi, 8)
                               : interval_integral(pdf_density, &ctx, lo, hi, k == NBINS - 1 ? 200 : 4));
    }
    /* merge bins with an expectation below 20 into their neighbour (the chi-square
     * law of the statistic needs well-filled bins at small sample counts) */
    for (int k = 0; k < NBINS; k++) {
        eo += obs[k], ee += exp_[k];
        if (ee >= 20 || k == NBINS - 1) {
            chi2 += (eo - ee) * (eo - ee) / fmax(ee, 1e-300);
            dof++;
            eo = ee = 0;
        }
    }
    *dof_out = dof - 1;
    return chi2;
}

static void test_chi2(void)
{
    static const float As[] = {0.05f, 0.5f, 0.9f, 0.99f};
    const int ntests = 3 * 4;
    double alpha = stat_sidak(0.01, ntests), worst_p = 1;
    long n = stat_count(200000, 20000);
    for (int m = 0; m < 3; m++)
        for (int ia = 0; ia < 4; ia++) {
            int dof;
            double chi2 = chi2_one(m, As[ia], 2.0f, n, 1234 + 17 * ia + 101 * m, &dof);
            double p = stat_chi2_pvalue(chi2, dof);
            if (p < worst_p)
                printf("  chi-square %s A %g: %.1f with %d dof, p %.3g\n", model_name[m], As[ia], chi2,
                       dof, p);
            worst_p = fmin(worst_p, p);
            CHECK_MSG(p >= alpha, "%s A %g: chi2 %.1f dof %d p %.3g < %.3g", model_name[m], As[ia],
                      chi2, dof, p, alpha);
        }
    printf("chi-square of radius sampling: %d tests, %ld samples each, smallest p %.3g "
           "(Sidak threshold %.2e)\n", ntests, n, worst_p, alpha);
}

/* Probe segment against the sphere of radius rs centred at (0, 0, -rs). */
static int sphere_hits(mtl_vec3 o, mtl_vec3 d, float len, double rs, double t[2])
{
    double oc[3] = {o.x, o.y, o.z + rs};
    double bq = oc[0] * d.x + oc[1] * d.y + oc[2] * d.z;
    double cq = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - rs * rs;
    double disc = bq * bq - cq;
    if (disc <= 0) return 0;
    double s = sqrt(disc);
    int n = 0;
    for (int k = -1; k <= 1; k += 2) {
        double th = -bq + k * s;
        if (th >= 0 && th <= len) t[n++] = th;
    }
    return n;
}

static void test_probe_sphere(void)
{
    long n = stat_count(400000, 40000);
    for (int m = 0; m < 3; m++) {
        mtl_bssrdf_params p = {.model = m, .albedo = {0.8f, 0.5f, 0.2f}, .dmfp = {1.0f, 0.5f, 0.25f},
                               .gain = 0.75f, .ior = 1.4f};
        mtl_bssrdf b;
        mtl_bssrdf_setup(&b, &p, 0);
        double rs = 0.3 * b.rmax, sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
        sss_rng rng;
        sss_rng_seed(&rng, 99 + m, 0);
        for (long i = 0; i < n; i++) {
            float u[4] = {sss_rng_float(&rng), sss_rng_float(&rng), sss_rng_float(&rng), sss_rng_float(&rng)};
            mtl_bssrdf_probe pr;
            double t[2];
            if (!mtl_bssrdf_sample_probe(&b, u, &pr)) continue;
            int nh = sphere_hits(pr.origin, pr.dir, pr.length, rs, t);
            if (nh == 0) continue;
            double th = t[nh == 2 && sss_rng_float(&rng) < 0.5f ? 1 : 0];
            mtl_vec3 h = {pr.origin.x + (float)th * pr.dir.x, pr.origin.y + (float)th * pr.dir.y,
                          pr.origin.z + (float)th * pr.dir.z};
            mtl_vec3 nrm = {h.x / (float)rs, h.y / (float)rs, (h.z + (float)rs) / (float)rs};
            double pdf = mtl_bssrdf_probe_pdf(&b, h, nrm) / nh;
            mtl_rgb e = mtl_bssrdf_eval(&b, sqrtf(h.x * h.x + h.y * h.y + h.z * h.z));
            for (int c = 0; c < 3; c++) {
                double w = pdf > 0 ? rgb_at(e, c) / pdf : 0;
                sum[c] += w, sum2[c] += w * w;
            }
        }
        for (int c = 0; c < 3; c++) {
            prof_ctx ctx = {&b, c};
            double ref = p.gain * radial_integral(energy_density, &ctx, 1e-7, 2 * rs, 200);
            double mean = sum[c] / n, se = sqrt(fmax(0, sum2[c] / n - mean * mean) / n);
            CHECK_MSG(fabs(mean - ref) <= 4 * se + 1e-4 * ref,
                      "%s probe sphere channel %d: estimate %.5f +- %.5f, reference %.5f",
                      model_name[m], c, mean, se, ref);
            printf("probe rays against a sphere (rs = 0.3 rmax), %s channel %d: %.5f +- %.5f, "
                   "reference %.5f\n", model_name[m], c, mean, se, ref);
        }
    }
}

int main(void)
{
    test_normalisation();
    test_chi2();
    test_probe_sphere();
    return test_summary("test_sss_profiles");
}
