/*
 * test_microfacet.c - the microfacet core (runtime/src/lobes/microfacet.c):
 * normalisation of D and of the visible-normal density by an independent
 * slope-space quadrature, golden Beckmann and GGX values (Mitsuba 0.6 data,
 * as pinned by mitsuba3 src/render/tests/test_microfacet.py), the
 * roughness/anisotropy map, the visible-normal samplers against the density
 * they claim (moments of m by Monte Carlo vs quadrature), and degenerate
 * inputs.
 */
#include <float.h>
#include <stdint.h>

#include "harness.h"
#define LOBE_TEST_SEED 0x853c49e6748fea9bull
#include "lobe_test.h"

/* ------------------------------------------------------------ helpers -- */

/* A distribution with the given widths as they are (no clamping). */
static microfacet mf_widths(int ndf, float ax, float ay)
{
    microfacet d = {ndf, ax, ay, 1 / ax, 1 / ay};
    return d;
}

static microfacet make_mf(int ndf, double alpha, double anisotropy)
{
    int delta = 0;
    return microfacet_make(ndf, (float)sqrt(alpha), (float)anisotropy, &delta);
}

/* A function of the microfacet normal, integrated by quad_normals. */
typedef double (*normal_fn)(const microfacet *d, vec3 wo, vec3 m, int k);

/*
 * The integral of g(m) over the upper hemisphere of normals, by the midpoint
 * rule in stretched slope space: slopes (x, y) = (ax rho cos phi,
 * ay rho sin phi), rho = tan(beta), so that dw = cos^3(theta_m) dx dy and
 * dx dy = ax ay rho drho dphi. Independent of the library's code paths.
 */
static double quad_normals(const microfacet *d, vec3 wo, normal_fn g, int k, int nb, int np)
{
    double sum = 0, db = 0.5 * PI_D / nb, dp = 2 * PI_D / np;
    for (int i = 0; i < nb; i++) {
        double beta = (i + 0.5) * db, rho = tan(beta);
        double jr = rho / (cos(beta) * cos(beta));
        for (int j = 0; j < np; j++) {
            double phi = (j + 0.5) * dp;
            double sx = d->alpha_x * rho * cos(phi), sy = d->alpha_y * rho * sin(phi);
            double n = sqrt(1 + sx * sx + sy * sy);
            vec3 m = v3((float)(-sx / n), (float)(-sy / n), (float)(1 / n));
            sum += g(d, wo, m, k) * d->alpha_x * d->alpha_y * jr / (n * n * n);
        }
    }
    return sum * db * dp;
}

static double projected_D(const microfacet *d, vec3 wo, vec3 m, int k)
{
    return microfacet_D(d, m) * m.z;
}

/* The k-th test moment of m: 1, mx, my, mz, mx^2, my^2, mx my. */
static double moment(vec3 m, int k)
{
    switch (k) {
    case 0: return 1;
    case 1: return m.x;
    case 2: return m.y;
    case 3: return m.z;
    case 4: return (double)m.x * m.x;
    case 5: return (double)m.y * m.y;
    default: return (double)m.x * m.y;
    }
}
#define MOMENTS 7

static double visible_moment(const microfacet *d, vec3 wo, vec3 m, int k)
{
    return microfacet_pdf_visible(d, wo, m) * moment(m, k);
}

static const char *ndf_name(int ndf) { return ndf == MTL_NDF_GGX ? "GGX" : "Beckmann"; }

/* -------------------------------------------------------------- tests -- */

/* Widths tested, and anisotropy values (through microfacet_make). */
static const double alphas[] = {0.05, 0.3, 1.0};
static const double anisos[] = {0.0, 0.9, -0.5};

/* The integral of D(m) m.z over the hemisphere is 1 (REFERENCES.md sec. 2.4). */
static void test_D_normalisation(void)
{
    for (int ndf = 0; ndf <= 1; ndf++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) {
                microfacet d = make_mf(ndf, alphas[a], anisos[b]);
                double v = quad_normals(&d, v3(0, 0, 1), projected_D, 0, 400, 200);
                CHECK_MSG(fabs(v - 1) < 1e-4, "%s alpha %g aniso %g: int D cos = %.6f",
                          ndf_name(ndf), alphas[a], anisos[b], v);
            }
}

/* The integral of D_wo(m) is 1 for mu in {1, 0.5, 0.1, 0.01}: a test of Lambda. */
static void test_visible_normalisation(void)
{
    static const double mus[] = {1.0, 0.5, 0.1, 0.01};
    for (int ndf = 0; ndf <= 1; ndf++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                for (int i = 0; i < 4; i++) {
                    microfacet d = make_mf(ndf, alphas[a], anisos[b]);
                    vec3 wo = dir_at(mus[i], 0.7);
                    double v = quad_normals(&d, wo, visible_moment, 0, 400, 400);
                    CHECK_MSG(fabs(v - 1) < 1e-4,
                              "%s alpha %g aniso %g mu %g: int D_wo = %.6f", ndf_name(ndf),
                              alphas[a], anisos[b], mus[i], v);
                }
}

static double rel(double a, double b) { return fabs(a - b) / fmax(fabs(b), 1e-30); }

/* Beckmann D and Smith G1 against Mitsuba 0.6 data. */
static void test_golden_beckmann(void)
{
    microfacet iso = mf_widths(MTL_NDF_BECKMANN, 0.1f, 0.1f);
    microfacet aniso = mf_widths(MTL_NDF_BECKMANN, 0.1f, 0.3f);
    CHECK(rel(microfacet_D(&iso, v3(0, 0, 1)), 31.8309879) < 1e-5);
    CHECK(rel(microfacet_D(&iso, dir_at(cos(0.1), 0)), 11.86709118) < 1e-5);
    CHECK(rel(microfacet_D(&iso, dir_at(cos(0.1), 2.0)), 11.86709118) < 1e-5);
    CHECK(rel(microfacet_D(&iso, dir_at(cos(PI_D / 19), PI_D / 2)), 2.07673073) < 1e-5);
    CHECK(rel(microfacet_D(&aniso, dir_at(cos(0.1), 0)), 3.95569706) < 1e-5);
    CHECK(rel(microfacet_D(&aniso, dir_at(cos(PI_D / 19), PI_D / 2)), 8.22650051) < 1e-5);
    CHECK(rel(microfacet_D(&aniso, dir_at(cos(2 * PI_D / 19), PI_D / 2)), 3.57923722) < 1e-5);
    /* G1 at theta = 0.98 pi/2, alpha = 0.1. Mitsuba's 0.67333597 comes from
     * Walter's rational fit (< 0.35 % error); ours is the exact erf form, whose
     * value by the formula in double is pinned below. */
    vec3 w = dir_at(cos(0.98 * PI_D / 2), 1.0);
    double a = 1 / (0.1 * tan(0.98 * PI_D / 2));
    double exact = 1 / (1 + 0.5 * (erf(a) - 1) + exp(-a * a) / (2 * a * sqrt(PI_D)));
    CHECK(rel(microfacet_G1(&iso, w), 0.67333597) < 0.0035);
    CHECK(rel(microfacet_G1(&iso, w), exact) < 1e-5);
    /* anisotropic: phi = 0 sees alpha_x = 0.1 */
    CHECK(rel(microfacet_G1(&aniso, dir_at(cos(0.98 * PI_D / 2), 0)), exact) < 1e-5);
}

/* GGX G1 against Mitsuba 0.6 data and the closed form in mu. */
static void test_golden_ggx(void)
{
    microfacet iso = mf_widths(MTL_NDF_GGX, 0.1f, 0.1f);
    microfacet aniso = mf_widths(MTL_NDF_GGX, 0.1f, 0.3f);
    vec3 w = dir_at(cos(0.98 * PI_D / 2), 0);
    CHECK(rel(microfacet_G1(&iso, w), 0.46130955) < 1e-5);
    CHECK(rel(microfacet_G1(&aniso, w), 0.46130955) < 1e-5);
    CHECK(rel(microfacet_D(&iso, v3(0, 0, 1)), 1 / (PI_D * 0.01)) < 1e-5);
    for (int i = 1; i <= 20; i++) {
        double mu = i / 20.0, al = 0.37;
        microfacet d = mf_widths(MTL_NDF_GGX, (float)al, (float)al);
        double g1 = 2 * mu / (mu + sqrt(al * al + (1 - al * al) * mu * mu));
        CHECK(rel(microfacet_G1(&d, dir_at(mu, 0.3 * i)), g1) < 1e-5);
        vec3 wi = dir_at(1 - mu / 2, 1.1 * i);
        double g2 = 1 / (1 / g1 - 1 + 1 / microfacet_G1(&d, wi));
        CHECK(rel(microfacet_G2(&d, dir_at(mu, 0.3 * i), wi), g2) < 1e-5);
    }
}

/* alpha = r^2, the anisotropy map, the delta switch and the clamps. */
static void test_make(void)
{
    int delta = -1;
    microfacet d = microfacet_make(MTL_NDF_GGX, 0.5f, 0, &delta);
    CHECK(d.ndf == MTL_NDF_GGX && delta == 0);
    CHECK_NEAR(d.alpha_x, 0.25, 1e-7);
    CHECK_NEAR(d.alpha_y, 0.25, 1e-7);
    d = microfacet_make(MTL_NDF_BECKMANN, 0.5f, 0.9f, &delta);
    double aspect = sqrt(1 - 0.9 * 0.9);
    CHECK(d.ndf == MTL_NDF_BECKMANN);
    CHECK_NEAR(d.alpha_x, 0.25 / aspect, 1e-6);
    CHECK_NEAR(d.alpha_y, 0.25 * aspect, 1e-6);
    d = microfacet_make(MTL_NDF_GGX, 0.5f, -0.9f, &delta);
    CHECK_NEAR(d.alpha_x, 0.25 * aspect, 1e-6);
    CHECK_NEAR(d.alpha_y, 0.25 / aspect, 1e-6);
    d = microfacet_make(7, 0.03f, 0, &delta); /* alpha 9e-4: delta; junk ndf -> GGX */
    CHECK(delta == 1 && d.ndf == MTL_NDF_GGX);
    d = microfacet_make(MTL_NDF_GGX, 0.0317f, 0, &delta); /* alpha 1.005e-3 */
    CHECK(delta == 0);
    d = microfacet_make(MTL_NDF_GGX, NAN, NAN, &delta);
    CHECK(delta == 1 && d.alpha_x >= MTL_MIN_ALPHA && d.alpha_y >= MTL_MIN_ALPHA);
    d = microfacet_make(MTL_NDF_GGX, 0.04f, 1.0f, &delta); /* one narrow axis */
    CHECK(delta == 0 && d.alpha_y >= MTL_MIN_ALPHA && d.alpha_x > d.alpha_y);
    d = microfacet_make(MTL_NDF_GGX, INFINITY, -INFINITY, &delta);
    CHECK(delta == 0 && isfinite(d.alpha_x) && isfinite(d.alpha_y));
}

/* Monte Carlo moments of sampled normals vs quadrature of D_wo: the sampler
 * draws exactly the density microfacet_pdf_visible describes. */
static void check_sampler(const microfacet *d, vec3 wo, int n, const char *what)
{
    double sum[MOMENTS] = {0}, sum2[MOMENTS] = {0};
    int bad = 0;
    for (int s = 0; s < n; s++) {
        vec3 m = microfacet_sample_visible(d, wo, rndf(), rndf());
        if (!(m.z > 0) || fabs(v3_length(m) - 1) > 1e-4 || !(v3_dot(m, wo) >= -1e-6))
            bad++;
        for (int k = 0; k < MOMENTS; k++) {
            double g = moment(m, k);
            sum[k] += g;
            sum2[k] += g * g;
        }
    }
    CHECK_MSG(bad == 0, "%s: %d sampled normals invalid or back-facing", what, bad);
    for (int k = 1; k < MOMENTS; k++) {
        double mean = sum[k] / n, var = fmax(sum2[k] / n - mean * mean, 0);
        double ref = quad_normals(d, wo, visible_moment, k, 300, 300);
        double tol = 5 * sqrt(var / n) + 1e-3 * fabs(ref) + 2e-4;
        CHECK_MSG(fabs(mean - ref) < tol, "%s: moment %d sampled %.6f, quadrature %.6f (tol %.2g)",
                  what, k, mean, ref, tol);
    }
}

static void test_sampling(void)
{
    static const double mus[] = {1.0, 0.5, 0.05};
    char what[128];
    for (int ndf = 0; ndf <= 1; ndf++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 2; b++)
                for (int i = 0; i < 3; i++) {
                    microfacet d = make_mf(ndf, alphas[a], anisos[b]);
                    vec3 wo = dir_at(mus[i], 0.7);
                    snprintf(what, sizeof what, "%s alpha %g aniso %g mu %g", ndf_name(ndf),
                             alphas[a], anisos[b], mus[i]);
                    check_sampler(&d, wo, 40000, what);
                }
}

/* A wo below the surface samples the visible normals of -wo. */
static void test_flipped_wo(void)
{
    for (int ndf = 0; ndf <= 1; ndf++) {
        microfacet d = make_mf(ndf, 0.2, 0.5);
        vec3 wo = dir_at(0.4, 2.0);
        for (int s = 0; s < 100; s++) {
            float u0 = rndf(), u1 = rndf();
            vec3 a = microfacet_sample_visible(&d, wo, u0, u1);
            vec3 b = microfacet_sample_visible(&d, v3_neg(wo), u0, u1);
            CHECK(a.x == b.x && a.y == b.y && a.z == b.z);
            CHECK(microfacet_pdf_visible(&d, wo, a) == microfacet_pdf_visible(&d, v3_neg(wo), a));
        }
    }
}

/* z = 0, back-facing normals, NaN and extreme inputs give finite values. */
static void test_degenerate(void)
{
    int bad = 0;
    for (int ndf = 0; ndf <= 1; ndf++) {
        microfacet ds[] = {mf_widths(ndf, MTL_MIN_ALPHA, MTL_DELTA_ALPHA),
                           mf_widths(ndf, 1e-3f, 1e-3f), mf_widths(ndf, 3.2f, 3.2f),
                           mf_widths(ndf, 0.5f, 0.5f)};
        for (int i = 0; i < 4; i++) {
            const microfacet *d = &ds[i];
            CHECK(microfacet_D(d, v3(1, 0, 0)) == 0);
            CHECK(microfacet_D(d, v3(0, 0, -1)) == 0);
            CHECK(microfacet_G1(d, v3(1, 0, 0)) < 1e-6f);
            CHECK(microfacet_G1(d, v3(0, 0, 1)) == 1);
            CHECK(microfacet_pdf_visible(d, v3(1, 0, 0), v3(0, 0, 1)) == 0);
            CHECK(isfinite(microfacet_G2(d, v3(1, 0, 0), v3(0, 1, 0))));
            vec3 ws[] = {v3(1, 0, 0), v3(0, 0, 1), v3(0, 0, -1), v3(0.6f, 0.8f, 1e-30f),
                         v3(NAN, 0, 1), v3(0, 0, 0), dir_at(1e-4, 1), dir_at(-0.3, 2)};
            for (int a = 0; a < 8; a++)
                for (int b = 0; b < 8; b++) {
                    float D = microfacet_D(d, ws[b]), G = microfacet_G2(d, ws[a], ws[b]);
                    float p = microfacet_pdf_visible(d, ws[a], ws[b]);
                    vec3 m = microfacet_sample_visible(d, ws[a], b / 8.0f, 0.99999994f);
                    bad += !(isfinite(D) && D >= 0 && isfinite(G) && G >= 0 && G <= 1 &&
                             isfinite(p) && p >= 0 && m.z > 0 && isfinite(m.x + m.y));
                }
        }
    }
    CHECK_MSG(bad == 0, "%d degenerate microfacet outputs not finite/valid", bad);
}

/* The specular lobe's sampled direction, microfacet_sample_reflect as it is
 * (specular_sample takes it without normalising from wo.z >= 1/64), against the mirror of
 * microfacet_sample_visible's facet normal about wo, made in double: it skips
 * the normal's square root (2 (wo.n) n / |n|^2 - wo), so it may differ from
 * the float path at rounding level only. Measured: the worst angle (the chord
 * between the directions), the worst | |wi| - 1 |, and how often | |wi|^2 - 1 |
 * exceeds the BSDF's unit tolerance 1e-6 (mtl_bsdf_sample then normalises
 * wi), over GGX widths from 1e-3 to 1 and anisotropy, beside those of the
 * float path it replaces, v3_normalize(reflect_dir(wo, m)). */
static double chord_to(vec3 a, const double r[3])
{
    double x = a.x - r[0], y = a.y - r[1], z = a.z - r[2];
    return sqrt(x * x + y * y + z * z);
}

static void test_sample_reflect(void)
{
    static const double ggx_widths[][2] = {{1e-3, 1e-3}, {0.01, 0.01}, {0.0625, 0.0625},
                                           {0.16, 0.16}, {0.5, 0.5},   {1, 1},
                                           {0.02, 0.5},  {1, 0.05}};
    double worst = 0, worst_float = 0, worst_len = 0, worst_len_float = 0;
    int n = 0, off_unit = 0;
    for (int a = 0; a < 8; a++) {
        microfacet m = mf_widths(MTL_NDF_GGX, (float)ggx_widths[a][0], (float)ggx_widths[a][1]);
        for (int i = 0; i < 20000; i++) {
            vec3 wo = dir_at(i == 0 ? 1e-4 : 1 - rnd(), 2 * PI_D * rnd());
            float u0 = rndf(), u1 = rndf();
            vec3 got = microfacet_sample_reflect(&m, wo, u0, u1, NULL);
            off_unit += !(fabsf(v3_dot(got, got) - 1.0f) <= 1e-6f);
            vec3 h = microfacet_sample_visible(&m, wo, u0, u1);
            double c = (double)wo.x * h.x + (double)wo.y * h.y + (double)wo.z * h.z;
            double r[3] = {2 * c * h.x - wo.x, 2 * c * h.y - wo.y, 2 * c * h.z - wo.z};
            double len = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
            for (int k = 0; k < 3; k++) r[k] /= len;
            worst = fmax(worst, chord_to(got, r));
            vec3 old = v3_normalize(reflect_dir(wo, h));
            worst_float = fmax(worst_float, chord_to(old, r));
            worst_len = fmax(worst_len, fabs(sqrt((double)got.x * got.x + (double)got.y * got.y +
                                                  (double)got.z * got.z) - 1));
            worst_len_float = fmax(worst_len_float, fabs(sqrt((double)old.x * old.x +
                                                              (double)old.y * old.y +
                                                              (double)old.z * old.z) - 1));
            n++;
        }
    }
    printf("GGX sampled mirror directions: worst angle %.2e rad, worst | |wi| - 1 | %.2e, "
           "%d of %d beyond the unit tolerance (the float path with the normal's square "
           "root: %.2e, %.2e)\n", worst, worst_len, off_unit, n, worst_float, worst_len_float);
    CHECK_MSG(worst < 1e-6, "sampled mirror direction: worst angle %.3g rad", worst);
    /* | |wi| - 1 | < 5e-7 keeps | |wi|^2 - 1 | within the BSDF's unit tolerance 1e-6 */
    CHECK_MSG(worst_len < 5e-7, "sampled mirror direction: worst | |wi| - 1 | %.3g", worst_len);
    CHECK_MSG(off_unit * 1e4 <= n, "sampled mirror direction: %d of %d beyond the unit tolerance",
              off_unit, n);
}

int main(void)
{
    test_make();
    test_golden_beckmann();
    test_golden_ggx();
    test_D_normalisation();
    test_visible_normalisation();
    test_sampling();
    test_flipped_wo();
    test_degenerate();
    test_sample_reflect(); /* last: it draws from the shared stream */
    return test_summary("test_microfacet");
}
