/*
 * tests/subsurface/test_sss_walk.c - the random walk of mtl/bssrdf.h in a flat
 * semi-infinite medium (surface z = 0, medium z < 0):
 *   1. albedo inversion round trip: for requested A (and g, bleed, including
 *      values between the table's nodes), the walk's simulated total
 *      reflectance under Lambertian entry is A within 1 % (seeds fixed, the
 *      standard error kept below 0.25 % of A);
 *   2. zero- and single-scatter events against closed forms: the zero-scatter
 *      transmission of a slab of thickness h, and the single-scatter
 *      reflectance of a half-space under normal incidence, for exponential
 *      (alpha (1 - ln 2) / 2) and bleed flights (quadrature);
 *   3. spectral MIS: a coloured medium (extinctions 1 : 3 : 10) gives each
 *      channel the albedo of its own grey medium;
 *   4. the walk against diffusion where diffusion holds (albedo 0.99, 2 to 4.5
 *      diffusion lengths from the source): d'Eon's better dipole for the same
 *      medium within 8 % (plus 3 standard errors of the walk) per radial bin.
 * The sharding argument "K/N" splits part 1.
 */
#include <stdio.h>
#include <stdlib.h>

#include "harness.h"
#include "sss_test.h"
#include "stat.h"

/* Slab albedo of channel c under Lambertian entry (or normal when normal != 0). */
static void slab(const mtl_bssrdf *b, int c, long n, uint64_t seed, int normal, double *mean,
                 double *se)
{
    sss_rng rng;
    sss_rng_seed(&rng, seed, 0);
    mtl_bssrdf_walk_ops ops = {sss_plane_intersect, sss_rng_float, &rng, 0};
    mtl_vec3 up = {0, 0, 1}, o = {0, 0, 0}, down = {0, 0, -1};
    double s = 0, s2 = 0;
    for (long i = 0; i < n; i++) {
        mtl_vec3 w = normal ? down : mtl_bssrdf_entry_direction(up, sss_rng_float(&rng), sss_rng_float(&rng));
        mtl_bssrdf_walk_result r;
        if (mtl_bssrdf_walk(b, &ops, o, w, &r)) {
            double v = rgb_at(r.weight, c);
            s += v, s2 += v * v;
        }
    }
    *mean = s / n;
    *se = sqrt(fmax(0, s2 / n - *mean * *mean) / (n - 1));
}

static void test_round_trip(int shard, int nshards)
{
    static const float As[] = {0.1f, 0.3f, 0.5f, 0.7f, 0.85f, 0.95f, 0.99f};
    /* (g, bleed): nodes of the table and points between them */
    static const float gb[][2] = {{0, 0}, {0.35f, 0.4f}, {-0.6f, 1}, {0.8f, 0}, {0.8f, 1}, {0.5f, 0.6f}};
    enum { NGB = sizeof gb / sizeof *gb };
    /* MTL_STAT_SCALE < 1 (the sanitizer build) runs every (1/scale)-th case at
     * full count rather than every case with a noise near the 1 % limit */
    int stride = stat_scale() < 1 ? (int)lround(1 / fmax(stat_scale(), 0.01)) : 1;
    double worst = 0;
    int idx = 0, ran = 0;
    for (int ig = 0; ig < NGB; ig++)
        for (int ia = 0; ia < 7; ia++, idx++) {
            if (idx % nshards != shard - 1 || (idx / nshards) % stride != 0)
                continue; /* every shard keeps its first case */
            float A = As[ia];
            mtl_bssrdf_params p = {.model = MTL_SSS_PATH_TRACED, .albedo = {A, 0, 0},
                                   .dmfp = {1, 0, 0}, .gain = 1, .directionality = gb[ig][0],
                                   .bleed = gb[ig][1]};
            mtl_bssrdf b;
            CHECK(mtl_bssrdf_setup(&b, &p, 0) == 1);
            /* SE <= 0.15 % of A, n >= (1 - A) / (A 0.0015^2) (weights 0 or ~1), so
             * that noise (4.5 SE at the limit) cannot hide a 0.3 % table error */
            long n = (long)((1 - A) / (A * 0.0015 * 0.0015)) + 2000;
            double mean, se;
            slab(&b, 0, n, 77 + idx, 0, &mean, &se);
            double rel = fabs(mean - A) / A;
            worst = fmax(worst, rel);
            ran++;
            CHECK_MSG(rel <= 0.01, "walk round trip A %g g %g bleed %g: simulated %.5f +- %.5f "
                      "(alpha %.6f)", A, gb[ig][0], gb[ig][1], mean, se, b.ch[0].single_albedo);
            printf("round trip A %.2f g %+.2f bleed %.1f: simulated %.5f +- %.5f (%+.2f %%)\n", A,
                   gb[ig][0], gb[ig][1], mean, se, 100 * (mean / A - 1));
        }
    printf("walk albedo round trip: %d cases, worst |A_sim - A| / A = %.4f (limit 0.01)\n", ran,
           worst);
}

/* Zero scatter: a slab of optical thickness tau below the surface; normal
 * entry; the fraction leaving through the bottom without scattering is the
 * survival of the first (surface) flight: e^-tau, or (1 + tau/c)^-(beta - 1). */
typedef struct slab2 {
    float h;
} slab2;

static int slab_hit(void *user, mtl_vec3 o, mtl_vec3 d, float tmax, float *t, mtl_vec3 *n)
{
    float h = ((slab2 *)user)->h, th;
    if (d.z > 0) th = -o.z / d.z, n->z = 1;
    else if (d.z < 0) th = (-h - o.z) / d.z, n->z = -1;
    else return 0;
    if (!(th < tmax)) return 0;
    *t = th > 0 ? th : 0;
    n->x = 0, n->y = 0;
    return 1;
}

typedef struct walk_rng {
    slab2 geo;
    sss_rng rng;
} walk_rng;

static float wr_uniform(void *u) { return sss_rng_float(&((walk_rng *)u)->rng); }
static int wr_hit(void *u, mtl_vec3 o, mtl_vec3 d, float tmax, float *t, mtl_vec3 *n)
{
    return slab_hit(&((walk_rng *)u)->geo, o, d, tmax, t, n);
}

static void test_zero_scatter(void)
{
    static const float bleeds[] = {0, 0.5f, 1};
    long n = stat_count(400000, 40000);
    for (int ib = 0; ib < 3; ib++) {
        float st[3] = {2, 0, 0}, al[3] = {0.7f, 0, 0};
        mtl_bssrdf b;
        mtl_bssrdf_setup_medium(&b, st, al, 0.3f, bleeds[ib]);
        walk_rng w = {{0.4f}, {0, 0}};
        sss_rng_seed(&w.rng, 5 + ib, 0);
        mtl_bssrdf_walk_ops ops = {wr_hit, wr_uniform, &w, 0};
        mtl_vec3 o = {0, 0, 0}, down = {0, 0, -1};
        long through = 0;
        for (long i = 0; i < n; i++) {
            mtl_bssrdf_walk_result r;
            if (mtl_bssrdf_walk(&b, &ops, o, down, &r) && r.bounces == 0 && r.position.z < -0.2f)
                through++;
        }
        double tau = 2 * 0.4, beta = b.beta, c = beta - 1;
        double ref = beta > 0 ? pow(1 + tau / c, -(beta - 1)) : exp(-tau);
        double est = (double)through / n, se = sqrt(est * (1 - est) / n);
        CHECK_MSG(fabs(est - ref) <= 4 * se, "zero scatter bleed %g: %.5f +- %.5f, closed form %.5f",
                  bleeds[ib], est, se, ref);
        printf("zero-scatter transmission, optical depth 0.8, bleed %g: %.5f +- %.5f (closed form %.5f)\n",
               bleeds[ib], est, se, ref);
    }
}

/* Single scatter of a half-space, normal incidence, isotropic phase:
 * R1 = alpha int_0^inf p_s(z) int_0^1 T(z / mu) / 2 dmu dz. */
typedef struct ss_ctx {
    double beta, z;
} ss_ctx;
static double law_surface_pdf(double beta, double z)
{
    return beta > 0 ? pow(1 + z / (beta - 1), -beta) : exp(-z);
}
static double law_medium_survival(double beta, double t)
{
    return beta > 0 ? pow(1 + t / (beta - 1), -beta) : exp(-t);
}
static double ss_inner(void *ctx, double mu)
{
    ss_ctx *s = ctx;
    return mu > 0 ? 0.5 * law_medium_survival(s->beta, s->z / mu) : 0;
}
static double ss_outer(void *ctx, double z)
{
    ss_ctx *s = ctx;
    s->z = z;
    return law_surface_pdf(s->beta, z) * radial_integral(ss_inner, s, 1e-3, 1, 40);
}

static void test_single_scatter(void)
{
    static const float bleeds[] = {0, 0.5f, 1};
    long n = stat_count(1000000, 100000);
    for (int ib = 0; ib < 3; ib++) {
        float st[3] = {1, 0, 0}, al[3] = {0.6f, 0, 0};
        mtl_bssrdf b;
        mtl_bssrdf_setup_medium(&b, st, al, 0, bleeds[ib]);
        sss_rng rng;
        sss_rng_seed(&rng, 31 + ib, 0);
        mtl_bssrdf_walk_ops ops = {sss_plane_intersect, sss_rng_float, &rng, 0};
        mtl_vec3 o = {0, 0, 0}, down = {0, 0, -1};
        double s = 0, s2 = 0;
        for (long i = 0; i < n; i++) {
            mtl_bssrdf_walk_result r;
            if (mtl_bssrdf_walk(&b, &ops, o, down, &r) && r.bounces == 1)
                s += r.weight.r, s2 += (double)r.weight.r * r.weight.r;
        }
        double est = s / n, se = sqrt(fmax(0, s2 / n - est * est) / n);
        ss_ctx ctx = {b.beta, 0};
        double ref = 0.6 * radial_integral(ss_outer, &ctx, 1e-4, 2000, 200);
        if (ib == 0)
            CHECK_NEAR(ref, 0.6 * (1 - log(2.0)) / 2, 1e-5); /* the quadrature itself */
        CHECK_MSG(fabs(est - ref) <= 4 * se, "single scatter bleed %g: %.5f +- %.5f, reference %.5f",
                  bleeds[ib], est, se, ref);
        printf("single-scatter reflectance, alpha 0.6, bleed %g: %.5f +- %.5f (reference %.5f)\n",
               bleeds[ib], est, se, ref);
    }
}

static void test_spectral(void)
{
    float st[3] = {1, 3, 10}, al[3] = {0.9f, 0.6f, 0.99f};
    mtl_bssrdf b;
    mtl_bssrdf_setup_medium(&b, st, al, 0.2f, 0.3f);
    long n = stat_count(300000, 30000);
    for (int c = 0; c < 3; c++) {
        double m, se, mg, seg;
        slab(&b, c, n, 4242, 0, &m, &se);
        float st1[3] = {st[c], 0, 0}, al1[3] = {al[c], 0, 0};
        mtl_bssrdf grey;
        mtl_bssrdf_setup_medium(&grey, st1, al1, 0.2f, 0.3f);
        slab(&grey, 0, n, 999, 0, &mg, &seg);
        CHECK_MSG(fabs(m - mg) <= 4 * sqrt(se * se + seg * seg),
                  "spectral MIS channel %d: %.5f +- %.5f, grey %.5f +- %.5f", c, m, se, mg, seg);
        printf("spectral MIS, channel %d: coloured medium %.5f +- %.5f, grey medium %.5f +- %.5f\n",
               c, m, se, mg, seg);
    }
}

/* Walk against the better dipole: isotropic, index-matched, sigma_t = 1,
 * alpha = 0.99, normal incidence; exit density per area in annuli. */
static void test_diffusion(void)
{
    const double alpha = 0.99;
    float st[3] = {1, 0, 0}, al[3] = {(float)alpha, 0, 0};
    mtl_bssrdf w;
    mtl_bssrdf_setup_medium(&w, st, al, 0, 0);
    /* bins in diffusion lengths of d'Eon: sigma_tr = sqrt(sigma_a / D), D = (2 sigma_a + sigma_s)/3 */
    double sa = 1 - alpha, D = (2 * sa + alpha) / 3, str = sqrt(sa / D), ld = 1 / str;
    enum { NB = 6 };
    double edges[NB + 1], sum[NB] = {0}, sum2[NB] = {0};
    for (int k = 0; k <= NB; k++)
        edges[k] = ld * (2 + 2.5 * k / NB); /* 2 to 4.5 diffusion lengths */
    long n = stat_count(1500000, 150000);
    sss_rng rng;
    sss_rng_seed(&rng, 2024, 0);
    mtl_bssrdf_walk_ops ops = {sss_plane_intersect, sss_rng_float, &rng, 0};
    mtl_vec3 o = {0, 0, 0}, down = {0, 0, -1};
    for (long i = 0; i < n; i++) {
        mtl_bssrdf_walk_result r;
        if (!mtl_bssrdf_walk(&w, &ops, o, down, &r)) continue;
        double rr = hypot(r.position.x, r.position.y);
        for (int k = 0; k < NB; k++)
            if (rr >= edges[k] && rr < edges[k + 1])
                sum[k] += r.weight.r, sum2[k] += (double)r.weight.r * r.weight.r;
    }
    /* the dipole: A from its own closed form for the same medium, so that the
     * inversion lands on alpha' = 0.99 and sigma'_t = 1 */
    mtl_bssrdf_params p = {.model = MTL_SSS_DEON, .albedo = {0.5f, 0, 0}, .dmfp = {1, 0, 0},
                           .gain = 1, .ior = 1};
    double lo = 0, hi = 1; /* find A whose inversion gives alpha' = 0.99 */
    for (int i = 0; i < 40; i++) {
        p.albedo.r = (float)(0.5 * (lo + hi));
        mtl_bssrdf t;
        mtl_bssrdf_setup(&t, &p, 0);
        if (t.ch[0].single_albedo < alpha) lo = p.albedo.r; else hi = p.albedo.r;
    }
    mtl_bssrdf dip;
    mtl_bssrdf_setup(&dip, &p, 0);
    CHECK_NEAR(dip.ch[0].sigma_t, 1, 1e-6);
    CHECK_NEAR(dip.ch[0].sigma_tr, str, 1e-4);
    double worst = 0;
    for (int k = 0; k < NB; k++) {
        double area = TPI * (edges[k + 1] * edges[k + 1] - edges[k] * edges[k]);
        double est = sum[k] / n / area, se = sqrt(fmax(0, sum2[k] / n - (sum[k] / n) * (sum[k] / n)) / n) / area;
        double rm = 0.5 * (edges[k] + edges[k + 1]), q = 0;
        for (int j = 0; j < 16; j++) { /* the annulus mean of the dipole, midpoint rule */
            double r = edges[k] + (edges[k + 1] - edges[k]) * (j + 0.5) / 16;
            q += 2 * TPI * r * mtl_bssrdf_profile(&dip, (float)r).r * (edges[k + 1] - edges[k]) / 16;
        }
        double ref = q / area, rel = est / ref - 1;
        worst = fmax(worst, fabs(rel));
        printf("walk vs better dipole, r = %.2f L: walk %.4e +- %.1e, dipole %.4e, ratio - 1 = %+.3f\n",
               rm / ld, est, se, ref, rel);
        /* 8 % for the model, plus three standard errors of the walk's estimate */
        CHECK_MSG(fabs(rel) <= 0.08 + 3 * se / ref && (stat_scale() < 1 || se < 0.04 * est),
                  "walk vs dipole at r %.2f L: %+.3f (walk SE %.3f)", rm / ld, rel, se / ref);
    }
    printf("walk vs better dipole, alpha 0.99, 2-4.5 diffusion lengths: worst relative difference %.3f "
           "(limit 0.08 + 3 SE)\n", worst);
}

int main(int argc, char **argv)
{
    int k = 1, n = 1;
    if (argc > 1 && sscanf(argv[1], "%d/%d", &k, &n) != 2) {
        fprintf(stderr, "usage: %s [K/N]\n", argv[0]);
        return 2;
    }
    test_round_trip(k, n);
    if (k == 1) {
        test_zero_scatter();
        test_single_scatter();
    }
    if (k == n) {
        test_spectral();
        test_diffusion();
    }
    return test_summary("test_sss_walk");
}
