/*
 * test_specular_glass.c - Fresnel (fresnel.c), the specular lobes
 * (specular.c) and the glass lobe (glass.c):
 *   - Fresnel against textbook formulas evaluated here in double;
 *   - sample() agrees with eval()/pdf() for the direction it returns;
 *   - reciprocity of the specular BRDF, generalised reciprocity of glass;
 *   - two-estimator furnaces (an independent quadrature of eval vs the lobe's
 *     own importance sampling) and pdf normalisation (quadrature of pdf vs the
 *     sampler's success rate);
 *   - smooth glass R + T = 1, delta and index-matched regimes;
 *   - 10^6 random parameter/direction combinations, with NaN/Inf parameters,
 *     z = 0 and wo = +-wi: nothing non-finite or negative leaves a lobe.
 */
#include <complex.h>
#include <float.h>
#include <stdint.h>

#include "harness.h"
#include "lobe_test.h"
#include "fresnel_ref.h"
#include "energy.h"

/* ------------------------------------------------------------ helpers -- */

static vec3 random_dir(void) { return dir_at(2 * rnd() - 1, 2 * PI_D * rnd()); }
static vec3 random_upper(void) { return dir_at(1 - rnd(), 2 * PI_D * rnd()); }

static double rel(double a, double b)
{
    return fabs(a - b) / fmax(fmax(fabs(a), fabs(b)), 1e-30);
}

/* Relative agreement with an absolute floor (for values near zero). */
static int close_rel(double a, double b, double tol, double floor)
{
    return fabs(a - b) <= tol * fmax(fabs(a), fabs(b)) + floor;
}

static int rgb_close(rgb a, rgb b, double tol, double floor)
{
    return close_rel(a.r, b.r, tol, floor) && close_rel(a.g, b.g, tol, floor) &&
           close_rel(a.b, b.b, tol, floor);
}

/* One specular family's settings. */
typedef struct spec_cfg {
    int mode, ndf;
    rgb face, edge;
    float shape, ior, k, roughness, anisotropy;
} spec_cfg;

#define SET_SPEC_(p, P, c)                                               \
    do {                                                                 \
        (p)->P##FresnelMode = (c)->mode;                                 \
        (p)->P##ModelType = (c)->ndf;                                    \
        (p)->P##FaceColor = (c)->face;                                   \
        (p)->P##EdgeColor = (c)->edge;                                   \
        (p)->P##FresnelShape = (c)->shape;                               \
        (p)->P##Ior = rgb_make((c)->ior, (c)->ior * 1.1f, (c)->ior * 1.2f); \
        (p)->P##ExtinctionCoeff = rgb_make((c)->k, (c)->k * 0.5f, (c)->k * 0.25f); \
        (p)->P##Roughness = (c)->roughness;                              \
        (p)->P##Anisotropy = (c)->anisotropy;                            \
    } while (0)

static int setup_spec(specular_state *s, specular_family f, const spec_cfg *c)
{
    mtl_params p;
    mtl_params_default(&p);
    if (f == SPECULAR_ROUGH)
        SET_SPEC_(&p, roughSpecular, c);
    else if (f == SPECULAR_CLEARCOAT)
        SET_SPEC_(&p, clearcoat, c);
    else
        SET_SPEC_(&p, specular, c);
    return specular_setup(s, &p, f);
}

static spec_cfg white_conductor(int ndf, float roughness, float anisotropy)
{
    spec_cfg c = {MTL_FRESNEL_ARTISTIC, ndf, {1, 1, 1}, {1, 1, 1}, 5, 1.5f, 0, roughness,
                  anisotropy};
    return c;
}

static int setup_glass(glass_state *s, float ior, float roughness, float anisotropy, float rg,
                       float tg, rgb color)
{
    mtl_params p;
    mtl_params_default(&p);
    p.glassIor = ior;
    p.glassRoughness = roughness;
    p.glassAnisotropy = anisotropy;
    p.reflectionGain = rg;
    p.refractionGain = tg;
    p.refractionColor = color;
    return glass_setup(s, &p);
}

/* ------------------------------------------------------ energy rows -- */

/* specular_energy_row, read by energy_row_at, against specular_energy for
 * the lobes it applies to: artistic (shape 5 and not), coloured, and the
 * physical dielectric coat, GGX and Beckmann, smooth to rough; every other
 * lobe gets no row. */
static void test_specular_energy_row(void)
{
    static const float rough[] = {0.05f, 0.1f, 0.3f, 0.6f, 1.0f};
    static const int ndfs[] = {MTL_NDF_GGX, MTL_NDF_BECKMANN};
    double worst = 0, worst_grazing = 0;
    int cases = 0;
    for (int n = 0; n < 2; n++)
        for (size_t r = 0; r < sizeof rough / sizeof rough[0]; r++)
            for (int v = 0; v < 4; v++) {
                int ndf = ndfs[n];
                spec_cfg c = white_conductor(ndf, rough[r], 0);
                cases++;
                if (v == 1) c.face = rgb_make(0.04f, 0.04f, 0.04f);
                if (v == 2) c.face = rgb_make(0.9f, 0.2f, 0.1f);
                if (v == 3) c.mode = MTL_FRESNEL_PHYSICAL, c.face = rgb_gray(1);
                mtl_params p;
                mtl_params_default(&p);
                SET_SPEC_(&p, clearcoat, &c);
                p.clearcoatIor = rgb_gray(1.5f);
                p.clearcoatEnergyCompensation = 1;
                p.specularEnergyCompensation = 1;
                specular_state s;
                CHECK(specular_setup(&s, &p, SPECULAR_CLEARCOAT));
                rgb row[ENERGY_N_MU];
                if (!specular_energy_row(&s, row)) {
                    CHECK_MSG(0, "no row for case ndf %d r %g v %d", ndf, rough[r], v);
                    continue;
                }
                for (int i = 0; i <= 400; i++) {
                    float mu = (float)i / 400;
                    rgb a = energy_row_at(row, mu), b = specular_energy(&s, mu);
                    double d = fmax(fabs(a.r - b.r), fmax(fabs(a.g - b.g), fabs(a.b - b.b)));
                    if (mu >= 0.05f) worst = fmax(worst, d);
                    else worst_grazing = fmax(worst_grazing, d);
                }
            }
    printf("energy rows: %d lobes, worst |row - specular_energy| %.2e (mu >= 0.05), "
           "%.2e (mu < 0.05)\n", cases, worst, worst_grazing);
    CHECK_EQ_INT(cases, 40);
    CHECK_MSG(worst <= 1e-5, "mu >= 0.05: worst %.2e", worst);
    /* below, in the first cells, the Catmull-Rom slices of smooth lobes are
     * clamped inside a cell: 2.8e-4 measured */
    CHECK_MSG(worst_grazing <= 5e-4, "mu < 0.05: worst %.2e", worst_grazing);
    /* no row: a lobe with no fits in use, a Fresnel shape other than 5 */
    for (int v = 0; v < 2; v++) {
        mtl_params p;
        mtl_params_default(&p);
        spec_cfg c = white_conductor(MTL_NDF_GGX, 0.3f, 0);
        c.shape = v ? 3 : 5;
        SET_SPEC_(&p, specular, &c);
        p.specularEnergyCompensation = (float)v;
        specular_state s;
        rgb row[ENERGY_N_MU];
        CHECK(specular_setup(&s, &p, SPECULAR_PRIMARY));
        CHECK(s.uses_fits == v && !specular_energy_row(&s, row));
    }
}

/* ------------------------------------------------------------ Fresnel -- */

/* Textbook unpolarised Fresnel from Snell's law, media n1 (incident side)
 * and n2, in double. */
static double textbook_dielectric(double cos_i, double eta)
{
    double n1 = 1, n2 = eta, c = cos_i;
    if (c < 0) {
        n1 = eta;
        n2 = 1;
        c = -c;
    }
    double sin_t = n1 / n2 * sqrt(fmax(0, 1 - c * c));
    if (sin_t >= 1)
        return 1;
    double ct = sqrt(1 - sin_t * sin_t);
    double rs = (n1 * c - n2 * ct) / (n1 * c + n2 * ct);
    double rp = (n1 * ct - n2 * c) / (n1 * ct + n2 * c);
    return 0.5 * (rs * rs + rp * rp);
}

static const float test_etas[] = {1.0001f, 1.33f, 1.5f, 2.4f, 1 / 1.5f, 0.2f, 4.0f};
#define N_ETAS 7

static void test_fresnel_dielectric(void)
{
    int bad = 0;
    for (int e = 0; e < N_ETAS; e++)
        for (int i = 0; i <= 400; i++) {
            double c = (float)(-1 + i / 200.0);
            double ref = textbook_dielectric(c, test_etas[e]);
            float F = fresnel_dielectric((float)c, test_etas[e]);
            bad += !(fabs(F - ref) < 2e-6 + 1e-5 * ref) || !(F >= 0 && F <= 1);
        }
    CHECK_MSG(bad == 0, "%d dielectric Fresnel values differ from the textbook", bad);
    CHECK_NEAR(fresnel_dielectric(1, 1.5f), 0.04, 1e-7);
    CHECK(fresnel_dielectric(0, 1.5f) == 1);
    CHECK(fresnel_dielectric(-0.2f, 1.5f) == 1); /* TIR from inside */
    CHECK(fresnel_dielectric(0.2f, 1 / 1.5f) == 1);
    CHECK(fresnel_dielectric(0.5f, 1) == 0);
    CHECK(fresnel_dielectric(NAN, 1.5f) == 1 && fresnel_dielectric(0.5f, NAN) == 0);
    CHECK(isfinite(fresnel_dielectric(0.5f, INFINITY)) && isfinite(fresnel_dielectric(0.5f, 0)));
}

static void test_fresnel_conductor(void)
{
    int bad = 0;
    for (int e = 0; e < N_ETAS; e++)
        for (int i = 0; i <= 200; i++) {
            float c = i / 200.0f;
            rgb n = rgb_gray(test_etas[e]);
            rgb F = fresnel_conductor(c, n, rgb_gray(0));
            bad += !(fabs(F.g - fresnel_dielectric(c, test_etas[e])) < 2e-6);
        }
    CHECK_MSG(bad == 0, "%d conductor(k = 0) values differ from the dielectric", bad);
    /* gold-like, silver-like (n < 1) and a strong absorber */
    static const float nk[][2] = {{0.18f, 3.42f}, {0.05f, 4.2f}, {1.37f, 1.77f}, {2.9f, 5.0f},
                                  {1.5f, 0.01f}, {0.3f, 0.0f}};
    bad = 0;
    for (int j = 0; j < 6; j++)
        for (int i = 0; i <= 200; i++) {
            double c = i / 200.0;
            rgb F = fresnel_conductor((float)c, rgb_gray(nk[j][0]), rgb_gray(nk[j][1]));
            bad += !(fabs(F.r - textbook_conductor(c, nk[j][0], nk[j][1])) < 1e-5);
        }
    CHECK_MSG(bad == 0, "%d conductor values differ from the complex Fresnel equations", bad);
    double n = 0.18, k = 3.42, f0 = ((n - 1) * (n - 1) + k * k) / ((n + 1) * (n + 1) + k * k);
    CHECK_NEAR(fresnel_conductor(1, rgb_gray(0.18f), rgb_gray(3.42f)).r, f0, 1e-6);
    CHECK_NEAR(fresnel_conductor(0, rgb_gray(0.18f), rgb_gray(3.42f)).b, 1, 1e-6);
    CHECK_NEAR(fresnel_conductor(0, rgb_gray(1), rgb_gray(0)).r, 1, 1e-6);
    /* the vector path gives the plain C lanes' bits */
    bad = 0;
    for (int j = 0; j < 5; j++)
        for (int i = 0; i <= 200; i++) {
            float c = i / 200.0f, ln[4] = {nk[j][0], 0.5f, 2.0f, 1}, lk[4] = {nk[j][1], 3, 0.1f, 1e-3f};
            float F[4];
            fresnel_conductor_lanes_scalar(c, ln, lk, F);
            rgb G = fresnel_conductor(c, rgb_make(ln[0], ln[1], ln[2]), rgb_make(lk[0], lk[1], lk[2]));
            bad += F[0] != G.r || F[1] != G.g || F[2] != G.b;
        }
    CHECK_MSG(bad == 0, "%d conductor values differ between the vector and the plain path", bad);
    rgb junk = fresnel_conductor(NAN, rgb_make(NAN, INFINITY, -1), rgb_make(NAN, INFINITY, -1));
    CHECK(junk.r >= 0 && junk.r <= 1 && junk.g >= 0 && junk.g <= 1 && junk.b >= 0 && junk.b <= 1);
}

static void test_fresnel_artistic(void)
{
    rgb face = rgb_make(0.04f, 0.5f, 1), edge = rgb_make(1, 0.2f, 0);
    rgb F = fresnel_artistic(1, face, edge, 5);
    CHECK(F.r == 0.04f && F.g == 0.5f && F.b == 1);
    F = fresnel_artistic(0, face, edge, 5);
    CHECK(F.r == 1 && fabsf(F.g - 0.2f) < 1e-7f && F.b == 0);
    F = fresnel_artistic(0.5f, face, edge, 5);
    CHECK_NEAR(F.r, 0.04 + 0.96 / 32, 1e-6);
    F = fresnel_artistic(0.3f, rgb_gray(2), rgb_gray(-1), 1); /* clamped */
    CHECK(F.r >= 0 && F.r <= 1);
    F = fresnel_artistic(NAN, face, edge, NAN);
    CHECK(isfinite(F.r) && isfinite(F.g) && isfinite(F.b));
}

static void test_refract(void)
{
    for (int i = 0; i < 1000; i++) {
        vec3 w = random_dir(), m = v3(0, 0, 1), t;
        float eta = test_etas[i % N_ETAS];
        int ok = refract_dir(w, m, eta, &t);
        double n1 = w.z > 0 ? 1 : eta, n2 = w.z > 0 ? eta : 1;
        double sin_i = sqrt(fmax(0, 1 - (double)w.z * w.z));
        if (n1 / n2 * sin_i >= 1.0001) {
            CHECK(!ok && t.x == 0 && t.y == 0 && t.z == 0);
        } else if (n1 / n2 * sin_i < 0.9999) {
            double sin_t = sqrt(fmax(0, 1 - (double)t.z * t.z));
            CHECK(ok && t.z * w.z < 0 && fabs(v3_length(t) - 1) < 1e-5);
            CHECK_NEAR(n2 * sin_t, n1 * sin_i, 1e-4);
            CHECK(t.x * w.x <= 0 && t.y * w.y <= 0); /* tangential part reverses */
        }
    }
    vec3 t;
    CHECK(!refract_dir(v3(0, 0, 1), v3(0, 0, 1), NAN, &t));
}

/* ----------------------------------------------------------- specular -- */

static const spec_cfg spec_cfgs[] = {
    {MTL_FRESNEL_ARTISTIC, MTL_NDF_GGX, {0.04f, 0.5f, 1}, {1, 1, 1}, 5, 1.5f, 0, 0.2f, 0},
    {MTL_FRESNEL_ARTISTIC, MTL_NDF_BECKMANN, {0.9f, 0.6f, 0.3f}, {1, 0.9f, 0.8f}, 3, 1.5f, 0, 0.5f,
     0.9f},
    {MTL_FRESNEL_PHYSICAL, MTL_NDF_GGX, {1, 1, 1}, {0, 0, 0}, 5, 0.18f, 3.42f, 0.6f, -0.5f},
    {MTL_FRESNEL_PHYSICAL, MTL_NDF_BECKMANN, {1, 0.8f, 1}, {0, 0, 0}, 5, 1.5f, 0, 1.0f, 0.3f},
    {MTL_FRESNEL_PHYSICAL, MTL_NDF_GGX, {1, 1, 1}, {0, 0, 0}, 5, 2.4f, 0, 0.05f, -0.9f},
};
#define N_SPEC_CFGS 5

/* For random wo and u, the returned f, pdf and pdf_rev equal eval/pdf for
 * the returned wi (1e-4 relative). */
static void test_specular_consistency(void)
{
    int bad = 0, ok = 0;
    for (int c = 0; c < N_SPEC_CFGS; c++)
        for (int fam = 0; fam < 3; fam++) {
            specular_state s;
            CHECK(setup_spec(&s, (specular_family)fam, &spec_cfgs[c]) ==
                  (MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY));
            for (int i = 0; i < 4000; i++) {
                vec3 wo = random_upper();
                float u[3] = {rndf(), rndf(), rndf()};
                lobe_sample r;
                lobe_eval e;
                if (!specular_sample(&s, wo, u, MTL_TRANSPORT_RADIANCE, &r))
                    continue;
                ok++;
                specular_eval(&s, wo, r.wi, MTL_TRANSPORT_RADIANCE, &e);
                float p = specular_pdf(&s, wo, r.wi, MTL_TRANSPORT_RADIANCE);
                float prev = specular_pdf(&s, r.wi, wo, MTL_TRANSPORT_IMPORTANCE);
                bad += !(rgb_close(r.f, e.f, 1e-4, 0) && rel(r.pdf, e.pdf) < 1e-4 &&
                         rel(r.pdf, p) < 1e-4 && rel(r.pdf_rev, prev) < 1e-4 &&
                         r.flags == (MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY) && r.eta == 1);
            }
        }
    CHECK_MSG(bad == 0, "%d of %d specular samples disagree with eval/pdf", bad, ok);
    CHECK(ok > 40000);
}

/* The GGX lobe beneath a coat (lobe.h under_coat) against the same BRDF in
 * double: D, the height-correlated G2 and the artistic Fresnel at the cosine
 * refracted into the coat, c' = c + u (sqrt(1 - (1 - c^2) / eta^2) - c). The
 * lobe takes c^2 as |h|^2 / 4 beside c = |h| / 2 (specular_eval_ggx), so that
 * the refraction does not wait for c's square root: this measures that the
 * value stays at float rounding. */
static double ggx_lambda_d(double ax, double ay, vec3 w)
{
    double t2 = (ax * ax * w.x * w.x + ay * ay * w.y * w.y) / ((double)w.z * w.z);
    return 0.5 * (sqrt(1 + t2) - 1);
}

static void test_specular_under_coat_reference(void)
{
    static const float rough[] = {0.05f, 0.25f, 0.4f, 0.8f}, aniso[] = {0, 0.5f, -0.9f};
    static const float etas[] = {1.33f, 1.5f, 2.0f}, blend[] = {0.25f, 1};
    double worst = 0;
    int n = 0;
    for (int r = 0; r < 4; r++)
        for (int a = 0; a < 3; a++)
            for (int e = 0; e < 3; e++)
                for (int b = 0; b < 2; b++) {
                    spec_cfg c = {MTL_FRESNEL_ARTISTIC, MTL_NDF_GGX, {0.636f, 0.5f, 0.1f},
                                  {0.706f, 0.9f, 1}, 5, 1.5f, 0, rough[r], aniso[a]};
                    specular_state s;
                    setup_spec(&s, SPECULAR_PRIMARY, &c);
                    s.under_coat = blend[b];
                    s.under_coat_inv_eta2 = 1 / (etas[e] * etas[e]);
                    double ax = s.mf.alpha_x, ay = s.mf.alpha_y;
                    for (int i = 0; i < 2000; i++) {
                        vec3 wo = random_upper(), wi = random_upper();
                        lobe_eval got;
                        specular_eval(&s, wo, wi, MTL_TRANSPORT_RADIANCE, &got);
                        double hx = (double)wo.x + wi.x, hy = (double)wo.y + wi.y,
                               hz = (double)wo.z + wi.z, l = sqrt(hx * hx + hy * hy + hz * hz);
                        double mx = hx / l, my = hy / l, mz = hz / l;
                        double q = mx * mx / (ax * ax) + my * my / (ay * ay) + mz * mz;
                        double D = 1 / (PI_D * ax * ay * q * q);
                        double G2 = 1 / (1 + ggx_lambda_d(ax, ay, wo) + ggx_lambda_d(ax, ay, wi));
                        double co = 0.5 * l, in = sqrt(1 - (1 - co * co) * s.under_coat_inv_eta2);
                        double cc = co + s.under_coat * (in - co), x = 1 - fmin(fmax(cc, 0), 1);
                        double w5 = x * x * x * x * x, base = D * G2 / (4.0 * wo.z * wi.z);
                        const float *fc = &s.face.r, *ec = &s.edge.r, *fg = &got.f.r;
                        for (int k = 0; k < 3; k++) {
                            double want = (fc[k] + (ec[k] - fc[k]) * w5) * base;
                            if (want > 1e-6) worst = fmax(worst, rel(fg[k], want));
                        }
                        n++;
                    }
                }
    printf("GGX beneath a coat against double: worst relative error %.2e over %d pairs\n", worst,
           n);
    CHECK_MSG(worst < 2e-5, "GGX beneath a coat: worst relative error %.3g", worst);
}

/* f(wo, wi) = f(wi, wo) for the specular BRDF. */
static void test_specular_reciprocity(void)
{
    int bad = 0;
    for (int c = 0; c < N_SPEC_CFGS; c++) {
        specular_state s;
        setup_spec(&s, SPECULAR_PRIMARY, &spec_cfgs[c]);
        for (int i = 0; i < 20000; i++) {
            vec3 wo = random_upper(), wi = random_upper();
            lobe_eval a, b;
            specular_eval(&s, wo, wi, MTL_TRANSPORT_RADIANCE, &a);
            specular_eval(&s, wi, wo, MTL_TRANSPORT_RADIANCE, &b);
            bad += !rgb_close(a.f, b.f, 1e-4, 1e-30) || !close_rel(a.pdf_rev, b.pdf, 1e-6, 0);
        }
    }
    CHECK_MSG(bad == 0, "%d specular pairs not reciprocal", bad);
}

/* Directional albedo E(wo) = int f mu_i dw_i by the midpoint rule in
 * (mu_i, phi_i) over the upper hemisphere: independent of sampling. */
static double specular_albedo_quadrature(const specular_state *s, vec3 wo, int n)
{
    double sum = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double mu = (i + 0.5) / n;
            lobe_eval e;
            specular_eval(s, wo, dir_at(mu, 2 * PI_D * (j + 0.5) / n), MTL_TRANSPORT_RADIANCE, &e);
            sum += e.f.g * mu;
        }
    return sum * 2 * PI_D / ((double)n * n);
}

/* The lobe's importance-sampled estimate of the albedo; *sigma its standard
 * error. */
static double specular_albedo_sampled(const specular_state *s, vec3 wo, int n, double *sigma)
{
    double sum = 0, sum2 = 0;
    for (int i = 0; i < n; i++) {
        float u[3] = {rndf(), rndf(), rndf()};
        lobe_sample r;
        double w = 0;
        if (specular_sample(s, wo, u, MTL_TRANSPORT_RADIANCE, &r))
            w = r.f.g * r.wi.z / r.pdf;
        sum += w;
        sum2 += w * w;
    }
    double mean = sum / n;
    *sigma = sqrt(fmax(sum2 / n - mean * mean, 0) / n);
    return mean;
}

/* White furnace of the F = 1 GGX conductor at roughness 0.6 (alpha 0.36):
 * quadrature vs the lobe's own sampling; single scattering, so E < 1. */
static void test_specular_furnace(void)
{
    static const double mus[] = {1.0, 0.5, 0.1};
    spec_cfg cfgs[] = {white_conductor(MTL_NDF_GGX, 0.6f, 0),
                       white_conductor(MTL_NDF_BECKMANN, 0.6f, 0),
                       white_conductor(MTL_NDF_GGX, 0.6f, 0.8f)};
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 3; i++) {
            specular_state s;
            setup_spec(&s, SPECULAR_PRIMARY, &cfgs[c]);
            vec3 wo = dir_at(mus[i], 0.4);
            double sigma, q = specular_albedo_quadrature(&s, wo, 600);
            double m = specular_albedo_sampled(&s, wo, 100000, &sigma);
            if (c == 0)
                printf("white GGX conductor r = 0.6, mu = %.1f: albedo %.5f (quadrature), "
                       "%.5f +- %.5f (sampled)\n", mus[i], q, m, sigma);
            CHECK_MSG(fabs(q - m) < 4 * sigma + 2e-3,
                      "cfg %d mu %g: quadrature %.5f vs sampled %.5f", c, mus[i], q, m);
            CHECK(q < 1 && q > 0.5);
        }
}

/* The pdf integrates to the sampler's success fraction (reflected
 * directions below the horizon are rejected). */
static void test_specular_pdf_integral(void)
{
    spec_cfg cfgs[] = {white_conductor(MTL_NDF_GGX, 0.6f, 0.5f),
                       white_conductor(MTL_NDF_BECKMANN, 0.7f, 0)};
    for (int c = 0; c < 2; c++)
        for (int i = 0; i < 2; i++) {
            specular_state s;
            setup_spec(&s, SPECULAR_PRIMARY, &cfgs[c]);
            vec3 wo = dir_at(i ? 0.2 : 0.8, 1.0);
            int n = 500, hits = 0, trials = 100000;
            double sum = 0;
            for (int a = 0; a < n; a++)
                for (int b = 0; b < n; b++)
                    sum += specular_pdf(&s, wo, dir_at((a + 0.5) / n, 2 * PI_D * (b + 0.5) / n),
                                        MTL_TRANSPORT_RADIANCE);
            sum *= 2 * PI_D / ((double)n * n);
            for (int t = 0; t < trials; t++) {
                float u[3] = {rndf(), rndf(), rndf()};
                lobe_sample r;
                hits += specular_sample(&s, wo, u, MTL_TRANSPORT_RADIANCE, &r);
            }
            double frac = (double)hits / trials, se = sqrt(frac * (1 - frac) / trials);
            CHECK_MSG(fabs(sum - frac) < 4 * se + 2e-3 && sum <= 1.001,
                      "cfg %d: int pdf %.5f vs success fraction %.5f", c, sum, frac);
        }
}

/* Delta lobes: the mirror with f = F(mu_o)/mu_i, pdf 1; eval and pdf 0. */
static void test_specular_delta(void)
{
    spec_cfg c = {MTL_FRESNEL_PHYSICAL, MTL_NDF_GGX, {1, 1, 1}, {0, 0, 0}, 5, 1.5f, 0, 0.01f, 0};
    specular_state s;
    CHECK(setup_spec(&s, SPECULAR_CLEARCOAT, &c) == (MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR));
    vec3 wo = dir_at(0.6, 0.3);
    float u[3] = {0.3f, 0.6f, 0.9f};
    lobe_sample r;
    lobe_eval e;
    CHECK(specular_sample(&s, wo, u, MTL_TRANSPORT_RADIANCE, &r) == 1);
    CHECK(r.wi.x == -wo.x && r.wi.y == -wo.y && r.wi.z == wo.z);
    CHECK(r.pdf == 1 && r.flags == (MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR));
    CHECK(rel(r.f.r * r.wi.z, fresnel_dielectric(0.6f, 1.5f)) < 1e-5);
    CHECK(rel(r.f.b * r.wi.z, fresnel_dielectric(0.6f, 1.8f)) < 1e-5);
    specular_eval(&s, wo, r.wi, MTL_TRANSPORT_RADIANCE, &e);
    CHECK(e.f.r == 0 && e.pdf == 0 && e.pdf_rev == 0);
    CHECK(specular_pdf(&s, wo, r.wi, MTL_TRANSPORT_RADIANCE) == 0);
    CHECK(specular_sample(&s, dir_at(-0.5, 0), u, MTL_TRANSPORT_RADIANCE, &r) == 0);
}

/* Weights, black lobes and the physical dielectric tint. */
static void test_specular_weight(void)
{
    spec_cfg c = {MTL_FRESNEL_PHYSICAL, MTL_NDF_GGX, {0.5f, 0.5f, 0.5f}, {0, 0, 0}, 5, 1.5f, 0,
                  0.3f, 0};
    specular_state s;
    setup_spec(&s, SPECULAR_ROUGH, &c);
    double F = 0.2126 * fresnel_dielectric(0.7f, 1.5f) + 0.7152 * fresnel_dielectric(0.7f, 1.65f) +
               0.0722 * fresnel_dielectric(0.7f, 1.8f);
    CHECK(rel(specular_weight(&s, dir_at(0.7, 1)), 0.5 * F) < 1e-5);
    CHECK(specular_weight(&s, dir_at(-0.7, 1)) == 0);
    c.face = rgb_gray(0);
    CHECK(setup_spec(&s, SPECULAR_ROUGH, &c) == 0);
    c.mode = MTL_FRESNEL_ARTISTIC;
    c.edge = rgb_gray(0.5f);
    CHECK(setup_spec(&s, SPECULAR_ROUGH, &c) != 0); /* artistic: the edge alone lights it */
    CHECK(rel(specular_weight(&s, dir_at(0.5, 0)), 0.5 / 32) < 1e-5);
}

/* Clearcoat Beer-Lambert: exp(-sigma d (1/mu_i' + 1/mu_o')), symmetric. */
static void test_coat_transmittance(void)
{
    mtl_params p;
    mtl_params_default(&p);
    p.clearcoatFaceColor = rgb_gray(1);
    p.clearcoatIor = rgb_make(1.4f, 1.5f, 1.6f);
    p.clearcoatThickness = 2;
    p.clearcoatAbsorptionTint = rgb_make(0.1f, 0.2f, 0.0f);
    specular_state s;
    specular_setup(&s, &p, SPECULAR_CLEARCOAT);
    rgb t = specular_coat_transmittance(&s, v3(0, 0, 1), v3(0, 0, 1));
    CHECK(rel(t.r, exp(-0.1 * 2 * 2)) < 1e-5 && rel(t.g, exp(-0.2 * 2 * 2)) < 1e-5 && t.b == 1);
    vec3 a = dir_at(0.3, 1), b = dir_at(0.8, 2);
    double mu_a = sqrt(1 - (1 - 0.09) / 2.25), mu_b = sqrt(1 - (1 - 0.64) / 2.25);
    t = specular_coat_transmittance(&s, a, b);
    rgb t2 = specular_coat_transmittance(&s, b, a);
    CHECK(rel(t.r, exp(-0.2 * (1 / mu_a + 1 / mu_b))) < 1e-5);
    CHECK(t.r == t2.r && t.g == t2.g);
    specular_setup(&s, &p, SPECULAR_PRIMARY);
    t = specular_coat_transmittance(&s, a, b);
    CHECK(t.r == 1 && t.g == 1 && t.b == 1);
}

/* -------------------------------------------------------------- glass -- */

typedef struct glass_cfg {
    float ior, roughness, anisotropy, rg, tg;
    rgb color;
} glass_cfg;

static const glass_cfg glass_cfgs[] = {
    {1.5f, 0.3f, 0, 1, 1, {1, 1, 1}},
    {1 / 1.5f, 0.5f, 0.6f, 1, 1, {1, 1, 1}},
    {1.33f, 0.7f, -0.9f, 0.5f, 1, {0.9f, 0.5f, 0.2f}},
    {2.4f, 0.2f, 0, 1, 0.3f, {1, 1, 1}},
    {1.0015f, 0.4f, 0, 1, 1, {1, 1, 1}},
    {1.5f, 1.0f, 0, 0, 1, {1, 1, 1}},
};
#define N_GLASS_CFGS 6

static int setup_glass_cfg(glass_state *s, const glass_cfg *c)
{
    return setup_glass(s, c->ior, c->roughness, c->anisotropy, c->rg, c->tg, c->color);
}

/* sample() vs eval()/pdf() for wo on both sides, in both modes. */
static void test_glass_consistency(void)
{
    int bad = 0, ok = 0, trans = 0;
    for (int c = 0; c < N_GLASS_CFGS; c++) {
        glass_state s;
        CHECK(setup_glass_cfg(&s, &glass_cfgs[c]) & MTL_BSDF_GLOSSY);
        for (int i = 0; i < 20000; i++) {
            mtl_transport mode = i & 1 ? MTL_TRANSPORT_IMPORTANCE : MTL_TRANSPORT_RADIANCE;
            vec3 wo = random_dir();
            float u[3] = {rndf(), rndf(), rndf()};
            lobe_sample r;
            lobe_eval e;
            if (!glass_sample(&s, wo, u, mode, &r))
                continue;
            ok++;
            int t = r.wi.z * wo.z < 0;
            trans += t;
            glass_eval(&s, wo, r.wi, mode, &e);
            float p = glass_pdf(&s, wo, r.wi, mode);
            float prev = glass_pdf(&s, r.wi, wo, mode == MTL_TRANSPORT_RADIANCE
                                                     ? MTL_TRANSPORT_IMPORTANCE
                                                     : MTL_TRANSPORT_RADIANCE);
            uint32_t flags = (t ? MTL_BSDF_TRANSMISSION : MTL_BSDF_REFLECTION) | MTL_BSDF_GLOSSY;
            float eta = t ? (wo.z > 0 ? s.eta : 1 / s.eta) : 1;
            bad += !(rgb_close(r.f, e.f, 1e-4, 0) && rel(r.pdf, e.pdf) < 1e-4 &&
                     rel(r.pdf, p) < 1e-4 && rel(r.pdf_rev, prev) < 1e-4 && r.flags == flags &&
                     r.eta == eta && e.pdf_rev == prev);
        }
    }
    CHECK_MSG(bad == 0, "%d of %d glass samples disagree with eval/pdf", bad, ok);
    CHECK(ok > 80000 && trans > 20000);
}

/*
 * Generalised reciprocity (Veach 1997 sec. 5.2). In radiance mode, with n_o
 * and n_i the IORs on the sides of wo and wi (1 outside, eta inside):
 *     f(wo, wi) / n_o^2 = f(wi, wo) / n_i^2.
 * And the adjoint: f_importance(wo, wi) = f_radiance(wi, wo); reflection is
 * plainly symmetric; pdf_rev(wo, wi) = pdf(wi, wo) bit for bit.
 */
static void test_glass_reciprocity(void)
{
    int bad = 0, n = 0;
    for (int c = 0; c < N_GLASS_CFGS; c++) {
        glass_state s;
        setup_glass_cfg(&s, &glass_cfgs[c]);
        for (int i = 0; i < 20000; i++) {
            vec3 wo = random_dir(), wi = random_dir();
            lobe_eval a, b, adj;
            glass_eval(&s, wo, wi, MTL_TRANSPORT_RADIANCE, &a);
            glass_eval(&s, wi, wo, MTL_TRANSPORT_RADIANCE, &b);
            glass_eval(&s, wo, wi, MTL_TRANSPORT_IMPORTANCE, &adj);
            double n_o = wo.z > 0 ? 1 : s.eta, n_i = wi.z > 0 ? 1 : s.eta;
            double floor = 1e-6; /* the lobes peak at f ~ 1 / alpha^2 >= 1 */
            rgb lhs = rgb_scale(a.f, (float)(1 / (n_o * n_o)));
            rgb rhs = rgb_scale(b.f, (float)(1 / (n_i * n_i)));
            n += a.f.r > 0;
            bad += !rgb_close(lhs, rhs, 2e-4, floor) || !rgb_close(adj.f, b.f, 2e-4, floor) ||
                   a.pdf_rev != glass_pdf(&s, wi, wo, MTL_TRANSPORT_IMPORTANCE);
        }
    }
    CHECK_MSG(bad == 0, "%d glass pairs violate the reciprocity rules", bad);
    CHECK(n > 50000);
}

/* Albedo int (f |mu_i|) dw over the whole sphere by the midpoint rule in
 * (mu, phi); and the integral of the pdf. */
static void glass_quadrature(const glass_state *s, vec3 wo, mtl_transport mode, int n,
                             double *albedo, double *pdf_int)
{
    double sa = 0, sp = 0;
    for (int i = 0; i < 2 * n; i++)
        for (int j = 0; j < n; j++) {
            double mu = -1 + (i + 0.5) / n;
            vec3 wi = dir_at(mu, 2 * PI_D * (j + 0.5) / n);
            lobe_eval e;
            glass_eval(s, wo, wi, mode, &e);
            sa += e.f.g * fabs(mu);
            sp += e.pdf;
        }
    *albedo = sa * 2 * PI_D / ((double)n * n);
    *pdf_int = sp * 2 * PI_D / ((double)n * n);
}

/* Two-estimator furnace for rough glass: quadrature of eval vs the lobe's
 * sampling, in importance mode (where a lossless interface has albedo
 * <= 1), and the pdf integral vs the success fraction. */
static void test_glass_furnace(void)
{
    static const float iors[] = {1.5f, 1 / 1.5f};
    static const float rough[] = {0.45f, 0.8f};
    static const double mus[] = {0.9, 0.4, -0.4, -0.9};
    for (int e = 0; e < 2; e++)
        for (int r = 0; r < 2; r++)
            for (int m = 0; m < 4; m++) {
                glass_state s;
                setup_glass(&s, iors[e], rough[r], 0.3f, 1, 1, rgb_gray(1));
                vec3 wo = dir_at(mus[m], 0.8);
                double q, pint, sum = 0, sum2 = 0;
                int n = 100000, hits = 0;
                glass_quadrature(&s, wo, MTL_TRANSPORT_IMPORTANCE, 500, &q, &pint);
                for (int i = 0; i < n; i++) {
                    float u[3] = {rndf(), rndf(), rndf()};
                    lobe_sample rs;
                    double w = 0;
                    if (glass_sample(&s, wo, u, MTL_TRANSPORT_IMPORTANCE, &rs)) {
                        w = rs.f.g * fabs(rs.wi.z) / rs.pdf;
                        hits++;
                    }
                    sum += w;
                    sum2 += w * w;
                }
                double mean = sum / n, se = sqrt(fmax(sum2 / n - mean * mean, 0) / n);
                double frac = (double)hits / n, fse = sqrt(frac * (1 - frac) / n);
                CHECK_MSG(fabs(q - mean) < 4 * se + 3e-3 && q <= 1.003,
                          "glass eta %g r %g mu %g: albedo quadrature %.5f vs sampled %.5f",
                          iors[e], rough[r], mus[m], q, mean);
                CHECK_MSG(fabs(pint - frac) < 4 * fse + 3e-3 && pint <= 1.003,
                          "glass eta %g r %g mu %g: int pdf %.5f vs success fraction %.5f",
                          iors[e], rough[r], mus[m], pint, frac);
            }
}

/* Smooth glass: R + T = 1 exactly in importance mode, and F + eta'^2 T = 1
 * in radiance mode, from both sides and through TIR. */
static void test_glass_smooth(void)
{
    glass_state s;
    CHECK(setup_glass(&s, 1.5f, 0, 0, 1, 1, rgb_gray(1)) ==
          (MTL_BSDF_REFLECTION | MTL_BSDF_TRANSMISSION | MTL_BSDF_SPECULAR));
    int bad = 0;
    for (int i = -100; i <= 100; i++) {
        if (i == 0)
            continue;
        vec3 wo = dir_at(i / 100.0 - (i > 0 ? 0.005 : -0.005), 0.1 * i);
        for (int mode = 0; mode < 2; mode++) {
            float u_r[3] = {0, 0, 0}, u_t[3] = {0, 0, 0.99999994f};
            lobe_sample r, t;
            int has_r = glass_sample(&s, wo, u_r, (mtl_transport)mode, &r);
            int has_t = glass_sample(&s, wo, u_t, (mtl_transport)mode, &t);
            double F = fresnel_dielectric(wo.z, 1.5f), etap = wo.z > 0 ? 1.5 : 1 / 1.5;
            has_r = has_r && (r.flags & MTL_BSDF_REFLECTION);   /* u = 0 may still refract */
            has_t = has_t && (t.flags & MTL_BSDF_TRANSMISSION); /* under TIR it reflects */
            double er = has_r ? r.f.g * fabs(r.wi.z) : 0, et = has_t ? t.f.g * fabs(t.wi.z) : 0;
            if (mode == MTL_TRANSPORT_RADIANCE)
                et *= etap * etap;
            double pr = has_r ? r.pdf : 0, pt = has_t ? t.pdf : 0;
            bad += !(fabs(er + et - 1) < 2e-6 && fabs(er - F) < 1e-6 && fabs(pr + pt - 1) < 1e-6);
            bad += has_r &&
                   !(r.flags == (MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR) && r.wi.z == wo.z);
            bad += has_t && !(t.flags == (MTL_BSDF_TRANSMISSION | MTL_BSDF_SPECULAR) &&
                                       t.wi.z * wo.z < 0 && (float)t.eta == (float)etap);
            lobe_eval e;
            glass_eval(&s, wo, r.wi, (mtl_transport)mode, &e);
            bad += e.f.g != 0 || e.pdf != 0;
        }
    }
    CHECK_MSG(bad == 0, "%d smooth glass R + T failures", bad);
}

/* Index-matched glass is a pass-through: wi = -wo, f = tg c / |mu_i|. */
static void test_glass_index_matched(void)
{
    glass_state s;
    CHECK(setup_glass(&s, 1.0005f, 0.5f, 0, 1, 0.5f, rgb_make(1, 0.5f, 0.25f)) ==
          (MTL_BSDF_TRANSMISSION | MTL_BSDF_SPECULAR));
    vec3 wo = dir_at(-0.3, 1);
    float u[3] = {0.1f, 0.2f, 0.3f};
    lobe_sample r;
    CHECK(glass_sample(&s, wo, u, MTL_TRANSPORT_RADIANCE, &r) == 1);
    CHECK(r.wi.x == -wo.x && r.wi.z == -wo.z && r.pdf == 1);
    CHECK(rel(r.f.g * fabs(r.wi.z), 0.25) < 1e-6);
    CHECK(glass_pdf(&s, wo, r.wi, MTL_TRANSPORT_RADIANCE) == 0);
    CHECK(rel(glass_weight(&s, wo), 0.5 * (0.2126 + 0.7152 * 0.5 + 0.0722 * 0.25)) < 1e-5);
    CHECK(setup_glass(&s, 1.0005f, 0.5f, 0, 1, 0, rgb_gray(1)) == 0);
    CHECK(setup_glass(&s, 1.5f, 0.5f, 0, 0, 0, rgb_gray(1)) == 0);
    CHECK(setup_glass(&s, 1.5f, 0.5f, 0, 1, 0, rgb_gray(1)) ==
          (MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY));
    double F = fresnel_dielectric(0.5f, 1.5f);
    setup_glass(&s, 1.5f, 0.5f, 0, 0.5f, 1, rgb_gray(0.5f));
    CHECK(rel(glass_weight(&s, dir_at(0.5, 0)), 0.5 * F + 0.5 * (1 - F)) < 1e-5);
}

/* --------------------------------------------------------------- fuzz -- */

static float special_float(void)
{
    static const float pool[] = {NAN, INFINITY, -INFINITY, -1, 0, 1e-4f, 0.0316f, 0.0317f, 0.2f,
                                 0.5f, 1, 1.0001f, 1.33f, 2.4f, 1 / 1.5f, 5, 1e30f, -0.9f, 0.9f,
                                 1e-39f, 1.0005f, 20};
    if (rnd() < 0.4)
        return (float)rnd();
    return pool[(int)(rnd() * (sizeof pool / sizeof pool[0]))];
}

static rgb special_rgb(void)
{
    if (rnd() < 0.5) {
        float v = special_float();
        return rgb_make(v, v, v);
    }
    return rgb_make(special_float(), special_float(), special_float());
}

static int32_t special_enum(void)
{
    static const int32_t pool[] = {0, 1, 0, 1, 7, -3};
    return pool[(int)(rnd() * 6)];
}

static void fuzz_params(mtl_params *p)
{
    mtl_params_default(p);
#define FUZZ_SPEC_(P)                                                                 \
    p->P##FresnelMode = special_enum(), p->P##ModelType = special_enum(),             \
    p->P##FaceColor = special_rgb(), p->P##EdgeColor = special_rgb(),                 \
    p->P##FresnelShape = special_float(), p->P##Ior = special_rgb(),                  \
    p->P##ExtinctionCoeff = special_rgb(), p->P##Roughness = special_float(),         \
    p->P##Anisotropy = special_float()
    FUZZ_SPEC_(specular);
    FUZZ_SPEC_(roughSpecular);
    FUZZ_SPEC_(clearcoat);
#undef FUZZ_SPEC_
    p->clearcoatThickness = special_float();
    p->clearcoatAbsorptionTint = special_rgb();
    p->reflectionGain = special_float();
    p->refractionGain = special_float();
    p->refractionColor = special_rgb();
    p->glassRoughness = special_float();
    p->glassAnisotropy = special_float();
    p->glassIor = special_float();
}

static vec3 special_dir(vec3 other)
{
    switch ((int)(rnd() * 12)) {
    case 0: return v3(0, 0, 1);
    case 1: return v3(0, 0, -1);
    case 2: return dir_at(0, 2 * PI_D * rnd()); /* z = 0 */
    case 3: return other;                       /* wo = wi */
    case 4: return v3_neg(other);               /* wo = -wi */
    case 5: return v3(-other.x, -other.y, other.z);
    case 6: return dir_at(rnd() < 0.5 ? 1e-4 : -1e-4, 2 * PI_D * rnd());
    case 7: return v3(0.6f, 0.8f, rnd() < 0.5 ? 1e-30f : -1e-39f);
    case 8: return v3(NAN, 0, 1);
    default: return random_dir();
    }
}

static int finite_nonneg(float x) { return isfinite(x) && x >= 0; }
static int rgb_ok(rgb c) { return finite_nonneg(c.r) && finite_nonneg(c.g) && finite_nonneg(c.b); }

static int eval_ok(const lobe_eval *e)
{
    return rgb_ok(e->f) && finite_nonneg(e->pdf) && finite_nonneg(e->pdf_rev);
}

static int sample_ok(int got, const lobe_sample *r)
{
    if (!got)
        return r->f.r == 0 && r->f.g == 0 && r->f.b == 0 && r->pdf == 0 && r->pdf_rev == 0;
    return rgb_ok(r->f) && r->pdf > 0 && isfinite(r->pdf) && finite_nonneg(r->pdf_rev) &&
           fabsf(v3_length(r->wi) - 1) < 1e-3f && r->flags != 0 && r->eta > 0 && isfinite(r->eta);
}

static int fuzz_specular(const specular_state *s, vec3 wo, vec3 wi, const float u[3])
{
    lobe_eval e;
    lobe_sample r;
    specular_eval(s, wo, wi, (mtl_transport)(u[2] < 0.5f), &e);
    int got = specular_sample(s, wo, u, MTL_TRANSPORT_RADIANCE, &r);
    return eval_ok(&e) && sample_ok(got, &r) && finite_nonneg(specular_pdf(s, wo, wi, 0)) &&
           finite_nonneg(specular_weight(s, wo)) && rgb_ok(specular_coat_transmittance(s, wo, wi));
}

static int fuzz_glass(const glass_state *s, vec3 wo, vec3 wi, const float u[3])
{
    lobe_eval e;
    lobe_sample r;
    mtl_transport mode = (mtl_transport)(u[0] < 0.5f);
    glass_eval(s, wo, wi, mode, &e);
    int got = glass_sample(s, wo, u, mode, &r);
    return eval_ok(&e) && sample_ok(got, &r) && finite_nonneg(glass_pdf(s, wo, wi, mode)) &&
           finite_nonneg(glass_weight(s, wo));
}

/* 62500 parameter sets x 16 direction pairs = 10^6 combinations per lobe. */
static void test_fuzz(void)
{
    int bad = 0, reported = 0;
    for (int i = 0; i < 62500; i++) {
        mtl_params p;
        fuzz_params(&p);
        specular_state s;
        glass_state g;
        specular_setup(&s, &p, (specular_family)(i % 3));
        glass_setup(&g, &p);
        for (int j = 0; j < 16; j++) {
            vec3 wo = special_dir(random_dir());
            vec3 wi = special_dir(wo);
            float u[3] = {rndf(), rndf(), rndf()};
            if (j == 0)
                u[0] = u[1] = 0;
            if (j == 1)
                u[0] = u[1] = u[2] = 0.99999994f;
            int ok = fuzz_specular(&s, wo, wi, u) & fuzz_glass(&g, wo, wi, u);
            if (!ok && reported++ < 5)
                fprintf(stderr, "fuzz: bad output, set %d pair %d wo (%g %g %g) wi (%g %g %g)\n",
                        i, j, wo.x, wo.y, wo.z, wi.x, wi.y, wi.z);
            bad += !ok;
        }
    }
    CHECK_MSG(bad == 0, "%d of 10^6 fuzz combinations produced invalid output", bad);
}

int main(void)
{
    test_fresnel_dielectric();
    test_fresnel_conductor();
    test_fresnel_artistic();
    test_refract();
    test_specular_consistency();
    test_specular_reciprocity();
    test_specular_furnace();
    test_specular_pdf_integral();
    test_specular_delta();
    test_specular_weight();
    test_specular_energy_row();
    test_coat_transmittance();
    test_glass_consistency();
    test_glass_reciprocity();
    test_glass_furnace();
    test_glass_smooth();
    test_glass_index_matched();
    test_fuzz();
    test_specular_under_coat_reference(); /* last: it draws from the shared stream */
    return test_summary("test_specular_glass");
}
