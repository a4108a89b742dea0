/*
 * test_lobes_basic.c - properties of the diffuse-like, fuzz, iridescence and
 * single-scatter lobes (runtime/src/lobes/lobe.h), checked through the lobe
 * functions themselves:
 *   - sample consistency: sample's f, pdf and pdf_rev equal eval's for its wi;
 *   - pdf normalisation: the integral of pdf over the sphere is <= 1;
 *   - white furnace: Lambert and EON with rho = 1 reflect 1 (+-0.2 %), EON's
 *     albedo matches its analytic form, back diffuse reflects rho;
 *   - energy bounds: fuzz <= gain, single scatter <= albedo, iridescence <= 1;
 *   - iridescence with a film of thickness 0 equals the substrate's Fresnel lobe;
 *   - reciprocity where the lobe is reciprocal (fuzz: its symmetric part);
 *   - sigma = 0 EON is Lambert bit for bit;
 *   - no NaN, Inf or negative value over 10^6 random parameter and direction
 *     combinations, with NaN / Inf parameters, z = 0 and wo = +-wi.
 * Albedos come from a midpoint quadrature over (cos theta, phi) that shares no
 * code with the lobes' sampling (REFERENCES.md sec. 1.2, 1.3).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "lobe_test.h"

/* ------------------------------------------------------------ helpers -- */


/* One state for any of the lobes under test. */
typedef union any_state {
    diffuse_state diffuse;
    back_diffuse_state back;
    subsurface_state sss;
    single_scatter_state ss;
    fuzz_state fuzz;
    iridescence_state irid;
} any_state;

/* The lobe functions behind one signature (radiance transport throughout). */
typedef struct lobe_api {
    const char *name;
    mtl_lobe lobe;
    int (*setup)(any_state *s, const mtl_params *p);
    void (*eval)(const any_state *s, vec3 wo, vec3 wi, lobe_eval *out);
    int (*sample)(const any_state *s, vec3 wo, const float u[3], lobe_sample *out);
    float (*pdf)(const any_state *s, vec3 wo, vec3 wi);
    float (*weight)(const any_state *s, vec3 wo);
} lobe_api;

#define WRAP(X, field)                                                                   \
    static int X##_w_setup(any_state *s, const mtl_params *p) { return X##_setup(&s->field, p); } \
    static void X##_w_eval(const any_state *s, vec3 wo, vec3 wi, lobe_eval *o)          \
    {                                                                                    \
        X##_eval(&s->field, wo, wi, MTL_TRANSPORT_RADIANCE, o);                          \
    }                                                                                    \
    static int X##_w_sample(const any_state *s, vec3 wo, const float u[3], lobe_sample *o) \
    {                                                                                    \
        return X##_sample(&s->field, wo, u, MTL_TRANSPORT_RADIANCE, o);                  \
    }                                                                                    \
    static float X##_w_pdf(const any_state *s, vec3 wo, vec3 wi)                         \
    {                                                                                    \
        return X##_pdf(&s->field, wo, wi, MTL_TRANSPORT_RADIANCE);                       \
    }                                                                                    \
    static float X##_w_weight(const any_state *s, vec3 wo) { return X##_weight(&s->field, wo); }

WRAP(diffuse, diffuse)
WRAP(back_diffuse, back)
WRAP(subsurface, sss)
WRAP(single_scatter, ss)
WRAP(fuzz, fuzz)
WRAP(iridescence, irid)

#define API(X, L) {#X, L, X##_w_setup, X##_w_eval, X##_w_sample, X##_w_pdf, X##_w_weight}

static const lobe_api DIFFUSE = API(diffuse, MTL_LOBE_DIFFUSE);
static const lobe_api BACK = API(back_diffuse, MTL_LOBE_BACK_DIFFUSE);
static const lobe_api SSS = API(subsurface, MTL_LOBE_SUBSURFACE);
static const lobe_api SS = API(single_scatter, MTL_LOBE_SINGLE_SCATTER);
static const lobe_api FUZZ = API(fuzz, MTL_LOBE_FUZZ);
static const lobe_api IRID = API(iridescence, MTL_LOBE_IRIDESCENCE);

static vec3 random_dir(void)
{
    return dir_at(2.0 * rndf() - 1, 2 * PI_D * rndf());
}

static int finite_nonneg(float x)
{
    return x >= 0 && x <= 3.0e38f;
}

static int rgb_ok(rgb c)
{
    return finite_nonneg(c.r) && finite_nonneg(c.g) && finite_nonneg(c.b);
}

/* |a - b| <= rel max(|a|, |b|) + 1e-30. */
static int near_rel(double a, double b, double rel)
{
    return fabs(a - b) <= rel * fmax(fabs(a), fabs(b)) + 1e-30;
}

static int rgb_near_rel(rgb a, rgb b, double rel)
{
    return near_rel(a.r, b.r, rel) && near_rel(a.g, b.g, rel) && near_rel(a.b, b.b, rel);
}

static mtl_params defaults(void)
{
    mtl_params p;
    mtl_params_default(&p);
    return p;
}

/* --------------------------------------------------------- quadrature -- */

/* Directional albedo, integral of f(wo, wi) |mu_i| over the hemisphere on
 * side `side` (+1 upper, -1 lower), and the integral of pdf over the same
 * hemisphere, by an n_mu x n_phi midpoint rule in (mu, phi). */
typedef struct quad_result {
    double albedo[3];
    double pdf_mass;
} quad_result;

static quad_result quadrature_grid(const lobe_api *api, const any_state *s, vec3 wo, int side,
                                   int n_mu, int n_phi)
{
    static double cs[4096], sn[4096];
    quad_result q = {{0, 0, 0}, 0};
    double dmu = 1.0 / n_mu, dphi = 2 * PI_D / n_phi, w = dmu * dphi;
    for (int j = 0; j < n_phi && j < 4096; j++) {
        cs[j] = cos((j + 0.5) * dphi);
        sn[j] = sin((j + 0.5) * dphi);
    }
    for (int i = 0; i < n_mu; i++) {
        double mu = side * (i + 0.5) * dmu, st = sqrt(1 - mu * mu);
        for (int j = 0; j < n_phi && j < 4096; j++) {
            lobe_eval e;
            api->eval(s, wo, v3((float)(st * cs[j]), (float)(st * sn[j]), (float)mu), &e);
            q.albedo[0] += e.f.r * fabs(mu) * w;
            q.albedo[1] += e.f.g * fabs(mu) * w;
            q.albedo[2] += e.f.b * fabs(mu) * w;
            q.pdf_mass += e.pdf * w;
        }
    }
    return q;
}

static quad_result quadrature(const lobe_api *api, const any_state *s, vec3 wo, int side, int n)
{
    return quadrature_grid(api, s, wo, side, n, 2 * n);
}

/* Luminance of the quadrature albedo over both hemispheres, and the pdf mass. */
static double sphere_albedo(const lobe_api *api, const any_state *s, vec3 wo, int n_mu,
                            int n_phi, double *pdf_mass, double rgb_out[3])
{
    quad_result up = quadrature_grid(api, s, wo, 1, n_mu, n_phi);
    quad_result down = quadrature_grid(api, s, wo, -1, n_mu, n_phi);
    for (int c = 0; c < 3; c++)
        rgb_out[c] = up.albedo[c] + down.albedo[c];
    *pdf_mass = up.pdf_mass + down.pdf_mass;
    return 0.2126 * rgb_out[0] + 0.7152 * rgb_out[1] + 0.0722 * rgb_out[2];
}

/* The lobe's own estimator of the albedo luminance: mean of f |mu_i| / pdf over
 * n samples (failed samples count 0); *accept receives the success fraction. */
static double sampled_albedo(const lobe_api *api, const any_state *s, vec3 wo, int n,
                             double *accept)
{
    double sum = 0;
    int ok = 0;
    for (int k = 0; k < n; k++) {
        float u[3] = {rndf(), rndf(), rndf()};
        lobe_sample smp;
        if (!api->sample(s, wo, u, &smp) || !(smp.pdf > 0))
            continue;
        ok++;
        sum += rgb_luminance(smp.f) * fabsf(smp.wi.z) / smp.pdf;
    }
    *accept = (double)ok / n;
    return sum / n;
}

/* ------------------------------------------------ sample consistency -- */

/* n samples from wo: each returned (f, pdf, pdf_rev) equals eval and pdf at the
 * returned wi to 1e-4 relative; delta samples are flagged and absent from eval. */
static void check_sample_consistency(const lobe_api *api, const any_state *s, vec3 wo, int n)
{
    int bad = 0, delta_bad = 0;
    for (int k = 0; k < n; k++) {
        float u[3] = {rndf(), rndf(), rndf()};
        lobe_sample smp;
        if (!api->sample(s, wo, u, &smp))
            continue;
        lobe_eval e;
        api->eval(s, wo, smp.wi, &e);
        if (smp.flags & MTL_BSDF_SPECULAR) {
            delta_bad += e.pdf != 0 || e.f.r != 0 || e.f.g != 0 || e.f.b != 0;
            continue;
        }
        float pdf = api->pdf(s, wo, smp.wi);
        bad += !rgb_near_rel(smp.f, e.f, 1e-4) || !near_rel(smp.pdf, e.pdf, 1e-4) ||
               !near_rel(smp.pdf_rev, e.pdf_rev, 1e-4) || pdf != e.pdf ||
               !(smp.pdf > 0) || !(fabsf(v3_length(smp.wi) - 1) < 1e-4f);
    }
    CHECK_MSG(bad == 0, "%s: %d of %d samples disagree with eval (wo.z %g)", api->name, bad, n,
              wo.z);
    CHECK_MSG(delta_bad == 0, "%s: delta samples visible to eval", api->name);
}

/* -------------------------------------------------- sample histogram -- */

/* Sampled directions binned in (mu, phi - phi_o) on one hemisphere against the
 * counts the pdf predicts (a coarse form of the chi-square test of sec. 1.1:
 * bins with fewer than 5 expected samples are pooled, and the statistic must
 * stay below dof + 6 sqrt(2 dof), about 6 sigma). */
/* The sub-grid resolves lobes down to ~0.02 rad in phi: a microfacet lobe at
 * grazing wo is ~2 mu_o alpha wide in azimuth, so it needs alpha >= 0.25 there. */
enum { H_MU = 8, H_PHI = 16, H_SUB_MU = 32, H_SUB_PHI = 32, H_N = 100000 };

static void histogram_expected(const lobe_api *api, const any_state *s, vec3 wo, int side,
                               double phi_o, double e[H_MU][H_PHI])
{
    double dmu = 1.0 / (H_MU * H_SUB_MU), dphi = 2 * PI_D / (H_PHI * H_SUB_PHI);
    for (int i = 0; i < H_MU * H_SUB_MU; i++)
        for (int j = 0; j < H_PHI * H_SUB_PHI; j++) {
            vec3 w = dir_at(side * (i + 0.5) * dmu, phi_o + (j + 0.5) * dphi);
            e[i / H_SUB_MU][j / H_SUB_PHI] += api->pdf(s, wo, w) * dmu * dphi * H_N;
        }
}

static void histogram_observed(const lobe_api *api, const any_state *s, vec3 wo, int side,
                               double phi_o, double o[H_MU][H_PHI])
{
    for (int k = 0; k < H_N; k++) {
        float u[3] = {rndf(), rndf(), rndf()};
        lobe_sample smp;
        if (!api->sample(s, wo, u, &smp) || (smp.flags & MTL_BSDF_SPECULAR))
            continue;
        double rel = atan2(smp.wi.y, smp.wi.x) - phi_o, mu = side * smp.wi.z;
        rel -= 2 * PI_D * floor(rel / (2 * PI_D));
        int i = (int)(mu * H_MU), j = (int)(rel / (2 * PI_D) * H_PHI);
        if (i >= 0 && i < H_MU && j >= 0 && j < H_PHI)
            o[i][j] += 1;
    }
}

static void check_histogram(const lobe_api *api, const any_state *s, vec3 wo, int side)
{
    static double e[H_MU][H_PHI], o[H_MU][H_PHI];
    memset(e, 0, sizeof e);
    memset(o, 0, sizeof o);
    double phi_o = atan2(wo.y, wo.x), chi2 = 0, pool_e = 0, pool_o = 0;
    histogram_expected(api, s, wo, side, phi_o, e);
    histogram_observed(api, s, wo, side, phi_o, o);
    int bins = 0;
    for (int i = 0; i < H_MU * H_PHI; i++) {
        double ei = e[i / H_PHI][i % H_PHI], oi = o[i / H_PHI][i % H_PHI];
        if (ei < 5) {
            pool_e += ei;
            pool_o += oi;
        } else {
            chi2 += (oi - ei) * (oi - ei) / ei;
            bins++;
        }
    }
    if (pool_e >= 5)
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e, bins++;
    double dof = bins - 1;
    CHECK_MSG(bins > 1 && chi2 < dof + 6 * sqrt(2 * dof),
              "%s: sample histogram off its pdf (chi2 %.1f, dof %.0f, wo.z %g)", api->name, chi2,
              dof, wo.z);
}

/* ----------------------------------------------------- parameter sets -- */

static mtl_params diffuse_params(float rho, float sigma)
{
    mtl_params p = defaults();
    p.diffuseGain = 1;
    p.diffuseColor = (mtl_rgb){rho, rho, rho};
    p.diffuseRoughness = sigma;
    return p;
}

static mtl_params fuzz_params(float cone)
{
    mtl_params p = defaults();
    p.fuzzGain = 1;
    p.fuzzColor = (mtl_rgb){1, 1, 1};
    p.fuzzConeAngle = cone;
    return p;
}

static mtl_params ss_params(float g, float eta)
{
    mtl_params p = defaults();
    p.singlescatterGain = 1;
    p.singlescatterColor = (mtl_rgb){1, 1, 1};
    p.singlescatterDirectionality = g;
    p.singlescatterIor = eta;
    return p;
}

static mtl_params irid_params(int mode, float rough, float d_nm, float film, float substrate)
{
    mtl_params p = defaults();
    p.iridescenceMode = mode;
    p.iridescenceFaceGain = p.iridescenceEdgeGain = 1;
    p.iridescenceRoughness = rough;
    p.iridescenceThickness = d_nm;
    p.iridescenceFilmIor = film;
    p.iridescenceSubstrateIor = substrate;
    p.iridescencePrimaryColor = (mtl_rgb){1, 0.8f, 0.2f};
    p.iridescenceSecondaryColor = (mtl_rgb){0.1f, 0.5f, 1};
    p.iridescenceScale = 2.5f;
    return p;
}

static const float TEST_MUS[] = {1.0f, 0.5f, 0.05f, 1e-4f};
#define N_MUS ((int)(sizeof TEST_MUS / sizeof TEST_MUS[0]))

/* ------------------------------------------------------------ diffuse -- */

/* EON's directional albedo, written out independently of diffuse.c (Portsmouth
 * et al. 2024; MaterialX mx_oren_nayar_compensated_diffuse_dir_albedo):
 * E = mix(rho_ms, rho, E_FON), E_FON = A + (sigma A / pi) G(mu). */
static double eon_albedo_reference(double rho, double sigma, double mu)
{
    double A = 1 / (1 + (0.5 - 2 / (3 * PI_D)) * sigma);
    double avg = A * (1 + (2.0 / 3 - 28 / (15 * PI_D)) * sigma);
    double S = sqrt(1 - mu * mu), th = acos(mu);
    double G = S * (th - S * mu) + (2.0 / 3) * (mu > 0 ? (S / mu) * (1 - S * S * S) - S : -1);
    double e = A + sigma * A / PI_D * G;
    double ms = rho * rho * avg / (1 - rho * (1 - avg));
    return ms + (rho - ms) * e;
}

static void test_diffuse_furnace(void)
{
    static const float sigmas[] = {0, 0.3f, 0.7f, 1};
    double worst = 0;
    for (int a = 0; a < 4; a++)
        for (int m = 0; m < N_MUS; m++) {
            any_state s;
            mtl_params p = diffuse_params(1, sigmas[a]);
            CHECK(DIFFUSE.setup(&s, &p) != 0);
            vec3 wo = dir_at(TEST_MUS[m], 0.3);
            quad_result q = quadrature(&DIFFUSE, &s, wo, 1, 256);
            CHECK_MSG(fabs(q.albedo[1] - 1) < 2e-3, "EON furnace sigma %g mu %g: %.6f",
                      sigmas[a], TEST_MUS[m], q.albedo[1]);
            CHECK_MSG(q.pdf_mass <= 1 + 1e-3, "diffuse pdf mass %.6f", q.pdf_mass);
            worst = fmax(worst, fabs(q.albedo[1] - 1));
            CHECK_NEAR(DIFFUSE.weight(&s, wo), 1, 1e-4);
        }
    printf("diffuse: white furnace |E - 1| <= %.2e (Lambert and EON)\n", worst);
    /* Coloured EON against its analytic albedo, and the weight against it. */
    for (int m = 0; m < 3; m++) {
        any_state s;
        mtl_params p = diffuse_params(0.5f, 0.8f);
        DIFFUSE.setup(&s, &p);
        vec3 wo = dir_at(TEST_MUS[m], 1.0);
        quad_result q = quadrature(&DIFFUSE, &s, wo, 1, 256);
        double ref = eon_albedo_reference(0.5, 0.8, TEST_MUS[m]);
        CHECK_MSG(fabs(q.albedo[0] - ref) < 2e-3 * ref, "EON albedo %.6f vs analytic %.6f",
                  q.albedo[0], ref);
        CHECK_NEAR(DIFFUSE.weight(&s, wo), ref, 1e-4);
    }
}

/* sigma = 0 is Lambert bit for bit; sigma -> 0 tends to it continuously. */
static void test_diffuse_lambert_limit(void)
{
    any_state s, t, l;
    mtl_params p = diffuse_params(0.7f, 0);
    p.diffuseColor = (mtl_rgb){0.7f, 0.3f, 0.05f};
    DIFFUSE.setup(&s, &p);
    p.diffuseRoughness = 1e-6f;
    DIFFUSE.setup(&t, &p);
    mtl_params q = defaults();
    q.subsurfaceGain = 1;
    q.subsurfaceColor = p.diffuseColor;
    SSS.setup(&l, &q);
    rgb lambert = rgb_scale(rgb_make(0.7f, 0.3f, 0.05f), MTL_INV_PI);
    int exact = 1, close = 1;
    for (int k = 0; k < 10000; k++) {
        vec3 wo = random_dir(), wi = random_dir();
        wo.z = fabsf(wo.z) + 1e-3f;
        wi.z = fabsf(wi.z) + 1e-3f;
        wo = v3_normalize(wo);
        wi = v3_normalize(wi);
        lobe_eval a, b, c;
        DIFFUSE.eval(&s, wo, wi, &a);
        DIFFUSE.eval(&t, wo, wi, &b);
        SSS.eval(&l, wo, wi, &c);
        exact &= memcmp(&a.f, &lambert, sizeof lambert) == 0 && memcmp(&c.f, &lambert,
                                                                       sizeof lambert) == 0;
        close &= rgb_near_rel(a.f, b.f, 1e-4);
    }
    CHECK_MSG(exact, "sigma = 0 diffuse (and subsurface) differ from rho / pi");
    CHECK_MSG(close, "sigma = 1e-6 is not continuous with Lambert");
}

static void test_back_diffuse(void)
{
    any_state s;
    mtl_params p = defaults();
    p.diffuseBackGain = 0.8f;
    p.diffuseBackColor = (mtl_rgb){0.9f, 0.5f, 0.25f};
    CHECK(BACK.setup(&s, &p) == (MTL_BSDF_TRANSMISSION | MTL_BSDF_DIFFUSE));
    for (int m = 0; m < N_MUS; m++)
        for (int side = -1; side <= 1; side += 2) {
            vec3 wo = dir_at(side * TEST_MUS[m], 2.0);
            quad_result through = quadrature(&BACK, &s, wo, -side, 128);
            quad_result same = quadrature(&BACK, &s, wo, side, 64);
            CHECK_NEAR(through.albedo[0], 0.72, 1e-4);
            CHECK_NEAR(through.albedo[2], 0.2, 1e-4);
            CHECK_NEAR(through.pdf_mass, 1, 1e-3);
            CHECK(same.albedo[0] == 0 && same.pdf_mass == 0);
            check_sample_consistency(&BACK, &s, wo, 2000);
            if (m == 1)
                check_histogram(&BACK, &s, wo, -side);
        }
    printf("back diffuse: albedo = rho (0.72, 0.4, 0.2) on the far side, 0 on the near side\n");
}

/* --------------------------------------------------------------- fuzz -- */

/* Fuzz albedo <= gain (in fact <= gain / 2), the pdf mass equals the fraction
 * of samples that land above the surface, and the sampled albedo estimate
 * agrees with the quadrature (the two estimators of sec. 1.2). */
static void test_fuzz(void)
{
    static const float cones[] = {1, 8, 30, 89};
    printf("fuzz albedo (gain 1) by cone angle / mu_o:");
    for (int c = 0; c < 4; c++)
        for (int m = 0; m < N_MUS; m++) {
            any_state s;
            mtl_params p = fuzz_params(cones[c]);
            CHECK(FUZZ.setup(&s, &p) == (MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY));
            vec3 wo = dir_at(TEST_MUS[m], 0.7);
            double mass, col[3];
            /* N_R is smooth in phi; Mp can be 1 degree wide near the horizon. */
            double e = sphere_albedo(&FUZZ, &s, wo, 4096, 64, &mass, col);
            double accept, est = sampled_albedo(&FUZZ, &s, wo, 40000, &accept);
            printf("%s %g/%g: %.4f", m == 0 ? "\n " : ",", cones[c], TEST_MUS[m], e);
            CHECK_MSG(e <= 0.5 + 1e-3, "fuzz albedo %.5f > gain / 2", e);
            CHECK_MSG(mass <= 1 + 1e-3, "fuzz pdf mass %.5f", mass);
            CHECK_MSG(fabs(mass - accept) < 0.01 + 1e-3 * cones[c],
                      "fuzz cone %g mu %g: pdf mass %.4f, accepted %.4f", cones[c],
                      TEST_MUS[m], mass, accept);
            CHECK_MSG(fabs(est - e) < 0.03 * e + 2e-3, "fuzz cone %g mu %g: %.5f vs %.5f",
                      cones[c], TEST_MUS[m], est, e);
            /* The weight's estimate of the albedo is within 30 % + 0.006. */
            float w = FUZZ.weight(&s, wo);
            CHECK_MSG(fabs(w - e) < 0.3 * e + 6e-3, "fuzz weight %.4f vs albedo %.4f", w, e);
            check_sample_consistency(&FUZZ, &s, wo, 2000);
            if ((cones[c] >= 8 && m == 2) || (cones[c] >= 30 && m == 1))
                check_histogram(&FUZZ, &s, wo, 1);
        }
    printf("\n");
}

/* wo along the normal has no azimuth. The lobe must not depend on how the
 * tangent frame is turned about N: f(N, wi) is the same for wi turned about N
 * (it was not when phi_o = 0 was picked: 0.0118 against 0.00034 for one pair
 * at cone 45); the sampler, which then draws phi uniformly, agrees with eval
 * and with the quadrature albedo. */
static void test_fuzz_along_normal(void)
{
    static const float cones[] = {8, 45};
    for (int c = 0; c < 2; c++) {
        any_state s;
        mtl_params p = fuzz_params(cones[c]);
        CHECK(FUZZ.setup(&s, &p) != 0);
        vec3 wo = v3(0, 0, 1);
        double worst = 0;
        for (int k = 0; k < 64; k++) {
            vec3 wi = dir_at(0.05 + 0.9 * (k % 8) / 7.0, 0.37 * k);
            lobe_eval a, b;
            FUZZ.eval(&s, wo, wi, &a);
            for (int r = 1; r < 6; r++) {
                double t = 1.1 * r, ct = cos(t), st = sin(t);
                vec3 turned = v3((float)(ct * wi.x - st * wi.y), (float)(st * wi.x + ct * wi.y),
                                 wi.z);
                FUZZ.eval(&s, wo, turned, &b);
                double d = fabs(a.f.g - b.f.g) / fmax(a.f.g, 1e-12);
                if (d > worst) worst = d;
            }
        }
        CHECK_MSG(worst < 1e-4, "fuzz cone %g, wo = N: value turned about N differs by %.3g",
                  cones[c], worst);
        double mass, col[3];
        double e = sphere_albedo(&FUZZ, &s, wo, 4096, 64, &mass, col);
        double accept, est = sampled_albedo(&FUZZ, &s, wo, 40000, &accept);
        CHECK_MSG(fabs(est - e) < 0.03 * e + 2e-3, "fuzz cone %g, wo = N: sampled %.5f vs %.5f",
                  cones[c], est, e);
        CHECK_MSG(fabs(mass - accept) < 0.01, "fuzz cone %g, wo = N: pdf mass %.4f, accepted %.4f",
                  cones[c], mass, accept);
        check_sample_consistency(&FUZZ, &s, wo, 2000);
    }
}

/* ------------------------------------------------------ single scatter -- */

/* Unpolarised dielectric reflectance from outside, written out for the test. */
static double fresnel_ref(double c, double eta)
{
    double s2 = (1 - c * c) / (eta * eta);
    if (s2 >= 1)
        return 1;
    double ct = sqrt(1 - s2);
    double rp = (eta * c - ct) / (eta * c + ct), rs = (c - eta * ct) / (c + eta * ct);
    return 0.5 * (rp * rp + rs * rs);
}

/* Hanrahan-Krueger directional albedo at mu_o integrated over the INSIDE solid
 * angle, where the eta^2 of the outside measure has cancelled (sec. 12):
 *   E = a Ft(mu_o) * integral Ft(mu_i) p mu_i' / (mu_i' + mu_o') dw_i'
 * over the inside directions that leave the surface (mu_i' > cos theta_c). */
static double ss_albedo_reference(double mu_o, double g, double eta)
{
    double so = sqrt(1 - mu_o * mu_o), mo = sqrt(1 - so * so / (eta * eta));
    double mu_c = eta > 1 ? sqrt(1 - 1 / (eta * eta)) : 0, sum = 0;
    int n = 400, nphi = 200;
    for (int i = 0; i < n; i++) {
        double mi = mu_c + (1 - mu_c) * (i + 0.5) / n, si = sqrt(1 - mi * mi);
        double mu_i = sqrt(fmax(0.0, 1 - eta * eta * si * si));
        double ft = 1 - fresnel_ref(mu_i, eta);
        for (int j = 0; j < nphi; j++) {
            double phi = 2 * PI_D * (j + 0.5) / nphi;
            /* propagation down along (-si cos phi, -si sin phi, -mi), up along
             * (so / eta, 0, mo) */
            double c = -si * cos(phi) * so / eta - mi * mo;
            double d = 1 + g * g - 2 * g * c;
            double p = (1 - g * g) / (4 * PI_D * d * sqrt(d));
            sum += ft * p * mi / (mi + mo) * (1 - mu_c) / n * 2 * PI_D / nphi;
        }
    }
    return (1 - fresnel_ref(mu_o, eta)) * sum;
}

static void test_single_scatter(void)
{
    static const float gs[] = {0, -0.5f, 0.9f, -0.9f, 0.99f};
    static const float etas[] = {1.3f, 1.0001f, 2.4f, 1 / 1.5f};
    for (int a = 0; a < 5; a++)
        for (int b = 0; b < 4; b++)
            for (int m = 0; m < N_MUS; m++) {
                any_state s;
                mtl_params p = ss_params(gs[a], etas[b]);
                CHECK(SS.setup(&s, &p) != 0);
                vec3 wo = dir_at(TEST_MUS[m], -0.4);
                quad_result q = quadrature(&SS, &s, wo, 1, 256);
                CHECK_MSG(q.albedo[1] <= 1 + 1e-3, "single scatter g %g eta %g mu %g: %.5f",
                          gs[a], etas[b], TEST_MUS[m], q.albedo[1]);
                /* The grid resolves the phase function's peak for g in [-0.5, 0.9]. */
                if (etas[b] >= 1 && gs[a] > -0.8f && gs[a] < 0.95f && m < 3) {
                    double ref = ss_albedo_reference(TEST_MUS[m], gs[a], etas[b]);
                    CHECK_MSG(fabs(q.albedo[1] - ref) < 5e-3 * ref + 1e-5,
                              "single scatter g %g eta %g mu %g: %.5f vs inside-measure %.5f",
                              gs[a], etas[b], TEST_MUS[m], q.albedo[1], ref);
                }
                if (a == 0 && b == 0)
                    printf("single scatter albedo (albedo 1, g 0, eta 1.3), mu_o %g: %.5f, "
                           "weight %.5f\n", TEST_MUS[m], q.albedo[1], SS.weight(&s, wo));
                check_sample_consistency(&SS, &s, wo, 1000);
            }
}

/* -------------------------------------------------------- iridescence -- */

/* The substrate-only lobe, from the microfacet and Fresnel functions. */
static float substrate_lobe(const microfacet *mf, float eta, vec3 wo, vec3 wi)
{
    vec3 h = v3_normalize(v3_add(wo, wi));
    return fresnel_dielectric(v3_dot(wo, h), eta) * microfacet_D(mf, h) *
           microfacet_G2(mf, wo, wi) / (4 * wo.z * wi.z);
}

/* A film thinner than 1 nm is the substrate's Fresnel lobe; at 1.5 nm it is
 * still within 1 % of it (the film fades in continuously). */
static void test_iridescence_thin_film_limit(void)
{
    int bad = 0, far = 0;
    for (int k = 0; k < 20000; k++) {
        float d = (k & 1) ? 0.5f : 0, sub = 1.2f + 1.3f * rndf();
        any_state s, t;
        mtl_params p = irid_params(MTL_IRIDESCENCE_PHYSICAL, 0.5f, d, 1.8f, sub);
        IRID.setup(&s, &p);
        p.iridescenceThickness = 1.5f;
        IRID.setup(&t, &p);
        vec3 wo = random_dir(), wi = random_dir();
        wo.z = fabsf(wo.z);
        wi.z = fabsf(wi.z);
        lobe_eval e, e2;
        IRID.eval(&s, wo, wi, &e);
        IRID.eval(&t, wo, wi, &e2);
        if (!(wo.z > 1e-6f && wi.z > 1e-6f))
            continue;
        float ref = substrate_lobe(&s.irid.mf, sub, wo, wi);
        bad += !near_rel(e.f.r, ref, 1e-5) || !near_rel(e.f.g, ref, 1e-5) ||
               !near_rel(e.f.b, ref, 1e-5);
        far += !rgb_near_rel(e.f, e2.f, 1e-2);
    }
    CHECK_MSG(bad == 0, "iridescence d < 1 nm differs from the substrate lobe in %d cases", bad);
    CHECK_MSG(far == 0, "iridescence d = 1.5 nm is far from d = 0 in %d cases", far);
}

/* Energy <= 1 per channel for physical films, by quadrature at roughness 0.6,
 * and the lobe's own estimator agreeing with that quadrature. */
static void test_iridescence_energy_physical(void)
{
    static const float ds[] = {250, 800, 3000};
    static const float films[] = {1.33f, 2.0f, 1.1f}, subs[] = {1.5f, 1.2f, 3.0f};
    double worst = 0;
    for (int k = 0; k < 3 * 3 * 2; k++) {
        int a = k / 6, b = (k / 2) % 3, m = 2 * (k % 2);
        any_state s;
        mtl_params p = irid_params(MTL_IRIDESCENCE_PHYSICAL, 0.6f, ds[a], films[b], subs[b]);
        CHECK(IRID.setup(&s, &p) == (MTL_BSDF_REFLECTION | MTL_BSDF_GLOSSY));
        vec3 wo = dir_at(TEST_MUS[m], 0.1);
        quad_result q = quadrature(&IRID, &s, wo, 1, 192);
        for (int c = 0; c < 3; c++) {
            CHECK_MSG(q.albedo[c] <= 1 + 2e-3, "iridescence d %g mu %g: %.5f", ds[a],
                      TEST_MUS[m], q.albedo[c]);
            worst = fmax(worst, q.albedo[c]);
        }
        CHECK(q.pdf_mass <= 1 + 2e-3);
        double lum = 0.2126 * q.albedo[0] + 0.7152 * q.albedo[1] + 0.0722 * q.albedo[2];
        double accept, est = sampled_albedo(&IRID, &s, wo, 20000, &accept);
        CHECK_MSG(fabs(est - lum) < 0.03 * lum + 1e-3,
                  "iridescence d %g mu %g: sampled %.5f vs quadrature %.5f", ds[a], TEST_MUS[m],
                  est, lum);
        check_sample_consistency(&IRID, &s, wo, 1000);
    }
    printf("iridescence (physical, roughness 0.6): largest channel albedo %.4f\n", worst);
}

/* Energy <= 1 by the lobe's own estimator over roughness, mode and mu_o, with
 * sample consistency and, where the grid resolves the lobe, the histogram. */
static void test_iridescence_energy_sweep(void)
{
    static const float roughs[] = {0.05f, 0.5f, 1.0f};
    for (int r = 0; r < 3; r++)
        for (int mode = 0; mode < 2; mode++)
            for (int m = 0; m < N_MUS; m++) {
                any_state s;
                mtl_params p = irid_params(mode, roughs[r], 450, 1.33f, 1.5f);
                IRID.setup(&s, &p);
                vec3 wo = dir_at(TEST_MUS[m], 0.1);
                double accept, est = sampled_albedo(&IRID, &s, wo, 20000, &accept);
                CHECK_MSG(est <= 1.02, "iridescence r %g mode %d mu %g: %.4f", roughs[r], mode,
                          TEST_MUS[m], est);
                if (mode == MTL_IRIDESCENCE_ARTISTIC && r > 0 && (m == 0 || m == 2))
                    check_histogram(&IRID, &s, wo, 1);
                check_sample_consistency(&IRID, &s, wo, 1000);
            }
}

/* Exact Airy reflectance of air / film (n2, thickness d metres) / substrate (n3)
 * at wavenumber nu (1/m) for one polarisation (0: p, 1: s), from the summed
 * amplitudes r = (r12 + r23 e^(i delta)) / (1 + r12 r23 e^(i delta)),
 * delta = 2 pi nu 2 n2 d cos(theta2); no TIR (n2, n3 >= 1). */
static double airy_exact(double nu, double ct1, double n2, double n3, double d, int pol)
{
    double st2 = 1 - ct1 * ct1;
    double ct2 = sqrt(1 - st2 / (n2 * n2)), ct3 = sqrt(1 - st2 / (n3 * n3));
    double r12 = pol == 0 ? (n2 * ct1 - ct2) / (n2 * ct1 + ct2)
                          : (ct1 - n2 * ct2) / (ct1 + n2 * ct2);
    double r23 = pol == 0 ? (n3 * ct2 - n2 * ct3) / (n3 * ct2 + n2 * ct3)
                          : (n2 * ct2 - n3 * ct3) / (n2 * ct2 + n3 * ct3);
    double delta = 2 * PI_D * nu * 2 * n2 * d * ct2;
    double nr = r12 + r23 * cos(delta), ni = r23 * sin(delta);
    double dr = 1 + r12 * r23 * cos(delta), di = r12 * r23 * sin(delta);
    return (nr * nr + ni * ni) / (dr * dr + di * di);
}

/* The film colour by brute-force spectral integration: XYZ matching functions
 * modelled (in wavenumber) by the Gaussians whose Fourier transforms Belcour &
 * Barla fit, w(nu) ~ exp(-(nu - pos)^2 / (4 var)), the exact Airy R(nu) averaged
 * over p and s, then the same XYZ -> Rec. 709 (E -> D65 Bradford) matrix. */
static rgb airy_spectral_reference(double ct1, double n2, double n3, double d)
{
    static const double pos[4] = {1.6810e6, 1.7953e6, 2.2084e6, 2.2399e6};
    static const double var[4] = {4.3278e9, 9.3046e9, 6.6121e9, 4.5282e9};
    static const double amp[4] = {0.84620218, 1, 1, 0.15379782};
    static const int chan[4] = {0, 1, 2, 0};
    double xyz[3] = {0, 0, 0};
    for (int g = 0; g < 4; g++) {
        double sd = sqrt(2 * var[g]), sum = 0, norm = 0;
        for (int k = 0; k < 4000; k++) {
            double nu = pos[g] + sd * (-8 + 16 * (k + 0.5) / 4000);
            double w = exp(-(nu - pos[g]) * (nu - pos[g]) / (4 * var[g]));
            sum += w * 0.5 * (airy_exact(nu, ct1, n2, n3, d, 0) + airy_exact(nu, ct1, n2, n3, d, 1));
            norm += w;
        }
        xyz[chan[g]] += amp[g] * sum / norm;
    }
    double r = 3.1466577 * xyz[0] - 1.6664638 * xyz[1] - 0.4801939 * xyz[2];
    double gg = -0.9955216 * xyz[0] + 1.9557567 * xyz[1] + 0.0397649 * xyz[2];
    double b = 0.0635948 * xyz[0] - 0.2145632 * xyz[1] + 1.1509684 * xyz[2];
    return rgb_make((float)fmin(1, fmax(0, r)), (float)fmin(1, fmax(0, gg)),
                    (float)fmin(1, fmax(0, b)));
}

/* F(mu_o) of a smooth (delta) iridescence lobe: f mu_i / pdf of its one sample. */
static rgb delta_fresnel(const mtl_params *p, float mu)
{
    any_state s;
    IRID.setup(&s, p);
    lobe_sample smp;
    IRID.sample(&s, dir_at(mu, 0.4), (float[3]){0.5f, 0.5f, 0.5f}, &smp);
    return rgb_scale(smp.f, smp.wi.z / smp.pdf);
}

/* The lobe's Airy colour against the brute-force spectral sum (which checks the
 * series, phases and OPD; the truncation at m = 3 is far below the tolerance),
 * and a film with the substrate's IOR against the plain dielectric Fresnel. */
static void test_iridescence_airy(void)
{
    static const float ds[] = {100, 300, 550, 900};
    static const float films[] = {1.33f, 1.8f, 2.4f}, subs[] = {1.5f, 1.2f, 1.5f};
    static const float mus[] = {1, 0.7f, 0.3f};
    double worst = 0;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 3; b++)
            for (int m = 0; m < 3; m++) {
                mtl_params p = irid_params(MTL_IRIDESCENCE_PHYSICAL, 0, ds[a], films[b], subs[b]);
                rgb f = delta_fresnel(&p, mus[m]);
                rgb ref = airy_spectral_reference(mus[m], films[b], subs[b], ds[a] * 1e-9);
                double e = fmax(fabs(f.r - ref.r), fmax(fabs(f.g - ref.g), fabs(f.b - ref.b)));
                worst = fmax(worst, e);
                CHECK_MSG(e < 5e-4, "Airy d %g film %g sub %g mu %g: (%.4f %.4f %.4f) vs "
                          "(%.4f %.4f %.4f)", ds[a], films[b], subs[b], mus[m], f.r, f.g, f.b,
                          ref.r, ref.g, ref.b);
            }
    printf("iridescence: Airy colour vs brute-force spectral sum, max |diff| %.2e\n", worst);
    for (int m = 0; m < 3; m++) {
        mtl_params p = irid_params(MTL_IRIDESCENCE_PHYSICAL, 0, 500, 1.5f, 1.5f);
        rgb f = delta_fresnel(&p, mus[m]);
        float ref = fresnel_dielectric(mus[m], 1.5f);
        CHECK(near_rel(f.r, ref, 1e-4) && near_rel(f.g, ref, 1e-4) && near_rel(f.b, ref, 1e-4));
    }
}

/* Roughness 0 is a delta lobe: sample gives the mirror direction with f |cos| / pdf = F,
 * eval and pdf give 0. */
static void test_iridescence_delta(void)
{
    any_state s;
    mtl_params p = irid_params(MTL_IRIDESCENCE_ARTISTIC, 0, 500, 1.33f, 1.5f);
    CHECK(IRID.setup(&s, &p) == (MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR));
    vec3 wo = dir_at(0.5, 1.0);
    float u[3] = {0.3f, 0.6f, 0.1f};
    lobe_sample smp;
    CHECK(IRID.sample(&s, wo, u, &smp) == 1);
    CHECK(smp.flags == (MTL_BSDF_REFLECTION | MTL_BSDF_SPECULAR) && smp.pdf == 1);
    CHECK_NEAR(smp.wi.x, -wo.x, 1e-7);
    CHECK_NEAR(smp.wi.z, wo.z, 1e-7);
    CHECK(rgb_ok(smp.f) && smp.f.r * smp.wi.z <= 1 + 1e-6f);
    lobe_eval e;
    IRID.eval(&s, wo, smp.wi, &e);
    CHECK(e.f.r == 0 && e.pdf == 0 && IRID.pdf(&s, wo, smp.wi) == 0);
    check_sample_consistency(&IRID, &s, wo, 100);
}

/* ---------------------------------------------- consistency, reciprocity -- */

/* Sample consistency and pdf mass <= 1 for the cosine-sampled lobes. */
static void test_cosine_lobes(void)
{
    mtl_params ps[5];
    const lobe_api *apis[5] = {&DIFFUSE, &DIFFUSE, &DIFFUSE, &SSS, &SS};
    ps[0] = diffuse_params(0.6f, 0);
    ps[1] = diffuse_params(0.6f, 0.5f);
    ps[2] = diffuse_params(1, 1);
    ps[3] = defaults();
    ps[3].subsurfaceGain = 0.5f;
    ps[4] = ss_params(0.5f, 1.5f);
    for (int k = 0; k < 5; k++)
        for (int m = 0; m < N_MUS; m++) {
            any_state s;
            CHECK(apis[k]->setup(&s, &ps[k]) != 0);
            vec3 wo = dir_at(TEST_MUS[m], 2.5);
            check_sample_consistency(apis[k], &s, wo, 4000);
            if (m == 1)
                check_histogram(apis[k], &s, wo, 1);
            double mass, col[3];
            sphere_albedo(apis[k], &s, wo, 128, 256, &mass, col);
            CHECK_MSG(fabs(mass - 1) < 1e-3, "%s pdf mass %.5f", apis[k]->name, mass);
            CHECK(apis[k]->sample(&s, v3(0.6f, 0.8f, 0), (float[3]){0.5f, 0.5f, 0}, &(lobe_sample){0}) == 0);
        }
}

/* f(wo, wi) == f(wi, wo) and pdf_rev(wo, wi) == pdf(wi, wo), to 1e-4. For the fuzz
 * lobe only its symmetric part f / cos_theta_fibre(wi) is reciprocal (sec. 9). */
static void check_reciprocity(const lobe_api *api, const mtl_params *p, int is_fuzz)
{
    any_state s;
    api->setup(&s, p);
    int bad = 0;
    for (int k = 0; k < 20000; k++) {
        vec3 wo = random_dir(), wi = random_dir();
        if (api == &BACK)
            wi.z = -fabsf(wi.z), wo.z = fabsf(wo.z);
        else
            wi.z = fabsf(wi.z), wo.z = fabsf(wo.z);
        if (fabsf(wo.z) < 1e-3f || fabsf(wi.z) < 1e-3f)
            continue;
        lobe_eval a, b;
        api->eval(&s, wo, wi, &a);
        api->eval(&s, wi, wo, &b);
        rgb fa = a.f, fb = b.f;
        if (is_fuzz) {
            fa = rgb_scale(fa, 1 / sqrtf(wi.x * wi.x + wi.y * wi.y));
            fb = rgb_scale(fb, 1 / sqrtf(wo.x * wo.x + wo.y * wo.y));
        }
        bad += !rgb_near_rel(fa, fb, 1e-4) || !near_rel(a.pdf_rev, b.pdf, 1e-4);
    }
    CHECK_MSG(bad == 0, "%s: %d reciprocity failures", api->name, bad);
}

/* The fuzz lobe's importance-mode value is its adjoint: f_imp(wo, wi) = f_rad(wi, wo),
 * with the same pdf as in radiance mode (sec. 13). */
static void test_fuzz_adjoint(void)
{
    any_state s;
    mtl_params p = fuzz_params(25);
    FUZZ.setup(&s, &p);
    int bad = 0;
    for (int k = 0; k < 20000; k++) {
        vec3 wo = random_dir(), wi = random_dir();
        wo.z = fabsf(wo.z);
        wi.z = fabsf(wi.z);
        lobe_eval rad, imp;
        fuzz_eval(&s.fuzz, wi, wo, MTL_TRANSPORT_RADIANCE, &rad);
        fuzz_eval(&s.fuzz, wo, wi, MTL_TRANSPORT_IMPORTANCE, &imp);
        lobe_sample smp;
        float u[3] = {rndf(), rndf(), rndf()};
        if (fuzz_sample(&s.fuzz, wo, u, MTL_TRANSPORT_IMPORTANCE, &smp)) {
            lobe_eval e;
            fuzz_eval(&s.fuzz, wo, smp.wi, MTL_TRANSPORT_IMPORTANCE, &e);
            bad += !rgb_near_rel(smp.f, e.f, 1e-4) || !near_rel(smp.pdf, e.pdf, 1e-4);
        }
        bad += !rgb_near_rel(rad.f, imp.f, 1e-4) || !near_rel(rad.pdf_rev, imp.pdf, 1e-4);
    }
    CHECK_MSG(bad == 0, "fuzz: %d adjoint mismatches", bad);
}

static void test_reciprocity(void)
{
    mtl_params p = diffuse_params(0.8f, 0.6f);
    p.diffuseColor = (mtl_rgb){0.9f, 0.4f, 0.1f};
    check_reciprocity(&DIFFUSE, &p, 0);
    p = diffuse_params(1, 1);
    check_reciprocity(&DIFFUSE, &p, 0);
    p = defaults();
    p.diffuseBackGain = 1;
    check_reciprocity(&BACK, &p, 0);
    p = defaults();
    p.subsurfaceGain = 1;
    check_reciprocity(&SSS, &p, 0);
    p = ss_params(0.6f, 1.5f);
    check_reciprocity(&SS, &p, 0);
    p = irid_params(MTL_IRIDESCENCE_PHYSICAL, 0.4f, 600, 1.6f, 1.4f);
    check_reciprocity(&IRID, &p, 0);
    p = irid_params(MTL_IRIDESCENCE_ARTISTIC, 0.4f, 600, 1.6f, 1.4f);
    check_reciprocity(&IRID, &p, 0);
    p = fuzz_params(20);
    check_reciprocity(&FUZZ, &p, 1);
}

/* ------------------------------------------------------------ NaN fuzz -- */

static float special_float(void)
{
    static const float v[] = {NAN, INFINITY, -INFINITY, -1, 0, -0.0f, 1e-4f, 1, 1.0001f,
                              1.33f, 2.4f, 1 / 1.5f, 5, 89, 3000, 1e30f, -1e30f, 1e-38f,
                              0.99f, -0.99f, 1e-3f, 0.0316f};
    return v[(int)(rndf() * (sizeof v / sizeof v[0]))];
}

/* Every parameter of `lobe` set to a random value in its documented range, or to
 * a special value (NaN, +-Inf, bounds, out-of-range); enums to any small integer. */
static void randomize_params(mtl_params *p, mtl_lobe lobe)
{
    for (int id = 0; id < MTL_PARAM_COUNT; id++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
        if (info->lobe != lobe)
            continue;
        for (uint32_t k = 0; k < info->slots; k++) {
            unsigned char *slot = (unsigned char *)p + 4 * (info->slot + k);
            if (info->type == MTL_TYPE_ENUM) {
                int32_t e = (int32_t)(rndf() * 7) - 2;
                memcpy(slot, &e, 4);
                continue;
            }
            float x = rndf() < 0.5f ? info->lo + (info->hi - info->lo) * rndf() : special_float();
            memcpy(slot, &x, 4);
        }
    }
}

/* A direction for the fuzzer: random, +-z, in the surface, equal, opposite or
 * mirrored to `other`, or grazing. */
static vec3 fuzz_dir(vec3 other)
{
    switch ((int)(rndf() * 8)) {
    case 0: return v3(0, 0, 1);
    case 1: return v3(0, 0, -1);
    case 2: return dir_at(0, 2 * PI_D * rndf());
    case 3: return other;
    case 4: return v3_neg(other);
    case 5: return v3(-other.x, -other.y, other.z);
    case 6: return dir_at((rndf() < 0.5f ? 1 : -1) * 1e-7 * pow(1e3, rndf()), 2 * PI_D * rndf());
    default: return random_dir();
    }
}

static int sample_ok(int ret, const lobe_sample *smp)
{
    if (!ret)
        return smp->pdf == 0 && smp->f.r == 0 && smp->f.g == 0 && smp->f.b == 0;
    return rgb_ok(smp->f) && finite_nonneg(smp->pdf) && finite_nonneg(smp->pdf_rev) &&
           fabsf(v3_length(smp->wi) - 1) < 1e-3f;
}

/* One random configuration through setup, eval, sample, pdf and weight; 1 if every
 * output is finite and >= 0. */
static int fuzz_once(const lobe_api *api)
{
    mtl_params p = defaults();
    randomize_params(&p, api->lobe);
    any_state s;
    api->setup(&s, &p);
    vec3 wo = fuzz_dir(random_dir());
    vec3 wi = fuzz_dir(wo);
    float u[3] = {rndf(), rndf(), rndf()};
    if (rndf() < 0.1f)
        u[(int)(rndf() * 3)] = rndf() < 0.5f ? 0 : 0.99999994f;
    lobe_eval e;
    lobe_sample smp;
    api->eval(&s, wo, wi, &e);
    int ret = api->sample(&s, wo, u, &smp);
    float pdf = api->pdf(&s, wo, wi), w = api->weight(&s, wo);
    return rgb_ok(e.f) && finite_nonneg(e.pdf) && finite_nonneg(e.pdf_rev) &&
           sample_ok(ret, &smp) && finite_nonneg(pdf) && finite_nonneg(w);
}

static void test_nan_fuzz(void)
{
    const lobe_api *apis[6] = {&DIFFUSE, &BACK, &SSS, &SS, &FUZZ, &IRID};
    int bad[6] = {0};
    for (int k = 0; k < 1000000; k++)
        bad[k % 6] += !fuzz_once(apis[k % 6]);
    for (int l = 0; l < 6; l++)
        CHECK_MSG(bad[l] == 0, "%s: %d NaN/Inf/negative outputs in the fuzz", apis[l]->name,
                  bad[l]);
}

/* acos_unit (lobe.h), the polynomial acos EON uses, against libm's acos in
 * double: the published bound is 2e-8 rad; in float it is float rounding. */
static void test_acos_unit(void)
{
    double worst = 0;
    for (int i = 0; i <= 100000; i++) {
        float x = (float)i / 100000.0f;
        double e = fabs((double)acos_unit(x) - acos((double)x));
        worst = e > worst ? e : worst;
    }
    printf("acos_unit: worst error %.3g rad over [0, 1]\n", worst);
    CHECK(worst < 5e-7);
}

/* sincos_quarter and sincos_turn (lobe.h), the polynomial sine and cosine of
 * the samplers, against libm in double. The Taylor remainder is 1.6e-9 on
 * [-pi/4, pi/4]; what is left is float rounding of x, the products and, for
 * sincos_turn, of 2 pi u itself (float u has 24 bits: 2 pi ulp(u) ~ 4e-7
 * near u = 1). */
static void test_sincos(void)
{
    double worst_q = 0, worst_t = 0;
    for (int i = 0; i <= 200000; i++) {
        float x = (float)(-0.78539816 + 1.5707963 * i / 200000.0), sn, cs;
        sincos_quarter(x, &sn, &cs);
        double e = fmax(fabs(sn - sin((double)x)), fabs(cs - cos((double)x)));
        worst_q = e > worst_q ? e : worst_q;
    }
    for (int i = 0; i < 1000000; i++) {
        float u = (float)i / 1000000.0f, sn, cs;
        sincos_turn(u, &sn, &cs);
        double a = 2 * 3.14159265358979323846 * (double)u;
        double e = fmax(fabs(sn - sin(a)), fabs(cs - cos(a)));
        worst_t = e > worst_t ? e : worst_t;
    }
    float sn, cs;
    sincos_turn(NAN, &sn, &cs);
    printf("sincos_quarter: worst error %.3g; sincos_turn: %.3g\n", worst_q, worst_t);
    CHECK(worst_q < 2e-7);
    CHECK(worst_t < 5e-7);
    CHECK(fabsf(sn) < 2e-7f && fabsf(cs - 1) < 2e-7f); /* NaN is taken as u = 0 */
}

int main(void)
{
    test_acos_unit();
    test_sincos();
    test_diffuse_furnace();
    test_diffuse_lambert_limit();
    test_back_diffuse();
    test_cosine_lobes();
    test_fuzz();
    test_single_scatter();
    test_iridescence_thin_film_limit();
    test_iridescence_energy_physical();
    test_iridescence_energy_sweep();
    test_iridescence_delta();
    test_iridescence_airy();
    test_reciprocity();
    test_fuzz_adjoint();
    test_nan_fuzz();
    /* last: it draws from the shared random stream, and the tests above keep
     * the directions they have always drawn */
    test_fuzz_along_normal();
    return test_summary("test_lobes_basic");
}
