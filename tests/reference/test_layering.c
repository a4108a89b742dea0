/*
 * tests/reference/test_layering.c - the runtime's energy compensation
 * (issue 5) through the public API, one section per meson test (argv[1]):
 *   white    white lobes with full compensation against 1, the albedo of
 *            any white, non-absorbing stack, within the 0.5 %: a
 *            white clearcoat (physical IOR 1.5 and artistic F0 0.04, rough
 *            0 to 0.4) over a white GGX or Beckmann conductor (rough 0.1 to
 *            1; the attenuation is the scaling solved on the 16 nodes of the
 *            transfer table, layering.c; measured worst -0.47 %) or over a
 *            white Lambert (Kelemen's form; what is left is the tables' fit
 *            error), and a dielectric specular over a white Lambert. In
 *            every case the compensated albedo is also closer to 1 than the
 *            uncompensated one (which counts the coat's energy twice) at
 *            every mu.
 *   recip    with compensation on, f(wo, wi) = f(wi, wo) to 1e-4 relative
 *            for reflection, and the transmission of the back diffuse lobe
 *            under the coat, over a grid of direction pairs (no fuzz: it is
 *            not reciprocal by design, README).
 *   stack    car paint (a clearcoat of IOR 1.5 over a red and over a
 *            near-white rough conductor) against the physical stack of
 *            ref_stack.c: the mean absolute directional-albedo error over
 *            mu_o with compensation on is below the error with it off and
 *            below STACK_BOUND. Measured 0.0025 (red) and 0.0053 (near
 *            white; 0.0165 and 0.028 before the coat darkening took the
 *            light trapped under the coat from the compensated base's walk
 *            beneath a rough coat, energy_trap_ms_D/K1, with the first and
 *            the later returns apart and the first solved per direction,
 *            layer_trap_row; the base's Fresnel is taken at the refracted
 *            cosine).
 *            MTL_LAYERING_VERBOSE=1 prints every mu.
 *   trap     the trapped-light walk of tools/fit/trap.c against the stack
 *            (test_trap).
 * Every case prints one PASS/FAIL line with its figures.
 */
#include <string.h>

#include "energy.h"
#include "ref_test.h"
#include "trap.h"

#define SIGMAS 3.0
/* The target for white stacks. */
#define WHITE_TOL 0.005
#define RECIP_TOL 1e-4
/* The present model's bound (the target is 0.02): measured 0.0025
 * and 0.0053, and 0.0025-0.0028 and 0.0048-0.0055 over MTL_STAT_SCALE 0.5 to
 * 2 (standard errors 0.0007-0.0015; 0.0027 and 0.0063 with se 0.003 at the
 * sanitizer build's 0.05). 0.008 is the largest at scale 1 plus 0.0025,
 * about twice the largest se at scale 0.5 and three times the spread over the
 * scales; the test adds SIGMAS standard errors on top. It keeps the model from
 * getting worse unnoticed. */
#define STACK_BOUND 0.008

static const double mus[] = {1.0, 0.7, 0.4, 0.2, 0.1};
#define N_MU (sizeof mus / sizeof mus[0])

/* Directional albedo (mean over the channels) of `settings` at mu. */
static ref_estimate albedo_of(const char *settings, double mu, long n, uint64_t seed)
{
    mtl_block blk = ref_test_block(settings);
    mtl_shading_point sp = ref_shading_point();
    mtl_bsdf b;
    mtl_bsdf_setup(&b, &blk, &sp, NULL);
    return ref_bsdf_albedo(&b, ref_dir(mu, 0), n, seed);
}

#define COAT_PHYS "clearcoatFresnelMode=physical;clearcoatFaceColor=1;clearcoatIor=1.5;"
#define COAT_ART "clearcoatFaceColor=0.04;clearcoatEdgeColor=1;"
#define WHITE_METAL "diffuseGain=0;specularFaceColor=1;specularEdgeColor=1;"
#define WHITE_LAMBERT "diffuseGain=1;diffuseColor=1;"
#define FULL "specularEnergyCompensation=1;clearcoatEnergyCompensation=1;"

typedef struct white_case {
    const char *name, *settings;
    double tol; /* WHITE_TOL (every case today) */
} white_case;

static void test_white(void)
{
    static const white_case cases[] = {
        {"phys coat r0.05 / metal r0.3", COAT_PHYS "clearcoatRoughness=0.05;" WHITE_METAL
                                                   "specularRoughness=0.3;", WHITE_TOL},
        {"phys coat r0.3 / metal r0.3", COAT_PHYS "clearcoatRoughness=0.3;" WHITE_METAL
                                                  "specularRoughness=0.3;", WHITE_TOL},
        {"phys coat r0.3 / metal r0.7", COAT_PHYS "clearcoatRoughness=0.3;" WHITE_METAL
                                                  "specularRoughness=0.7;", WHITE_TOL},
        {"phys coat r0 / metal r0.5", COAT_PHYS "clearcoatRoughness=0;" WHITE_METAL
                                                "specularRoughness=0.5;", WHITE_TOL},
        {"art coat r0.02 / metal r0.35", COAT_ART "clearcoatRoughness=0.02;" WHITE_METAL
                                                  "specularRoughness=0.35;", WHITE_TOL},
        {"art coat r0.2 / metal r0.1", COAT_ART "clearcoatRoughness=0.2;" WHITE_METAL
                                                "specularRoughness=0.1;", WHITE_TOL},
        {"phys coat r0.1 / metal r1", COAT_PHYS "clearcoatRoughness=0.1;" WHITE_METAL
                                              "specularRoughness=1;", WHITE_TOL},
        {"art coat r0.4 / metal r0.6", COAT_ART "clearcoatRoughness=0.4;" WHITE_METAL
                                               "specularRoughness=0.6;", WHITE_TOL},
        {"phys coat r0.1 / beckmann metal r0.4", COAT_PHYS "clearcoatRoughness=0.1;"
         WHITE_METAL "specularModelType=beckmann;specularRoughness=0.4;", WHITE_TOL},
        {"phys coat r0.2 / lambert", COAT_PHYS "clearcoatRoughness=0.2;" WHITE_LAMBERT, WHITE_TOL},
        {"art coat r0.02 / lambert", COAT_ART "clearcoatRoughness=0.02;" WHITE_LAMBERT, WHITE_TOL},
        {"spec ior 1.5 r0.3 / lambert", WHITE_LAMBERT "specularFresnelMode=physical;"
                                        "specularFaceColor=1;specularIor=1.5;"
                                        "specularRoughness=0.3;", WHITE_TOL},
    };
    long n = ref_test_count(4e5, 40000);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char on[1200], off[1024];
        snprintf(on, sizeof on, "%s" FULL, cases[i].settings);
        snprintf(off, sizeof off, "%s", cases[i].settings);
        double worst = 0, worst_mu = 1, worst_off = 0;
        int ok = 1, better = 1;
        for (size_t m = 0; m < N_MU; m++) {
            ref_estimate e = albedo_of(on, mus[m], n, 17 + m);
            ref_estimate c = albedo_of(off, mus[m], n, 17 + m);
            for (int ch = 0; ch < 3; ch++) {
                double d = e.mean[ch] - 1, d_off = c.mean[ch] - 1;
                if (fabs(d) > fabs(worst)) worst = d, worst_mu = mus[m];
                worst_off = fmax(worst_off, fabs(d_off));
                if (fabs(d) > cases[i].tol + SIGMAS * e.se[ch]) ok = 0;
                if (!(fabs(d) < fabs(d_off))) better = 0;
            }
        }
        CHECK_MSG(ok && better, "%s: worst E - 1 = %+.5f at mu %.2f (bound %.3f), off %.5f",
                  cases[i].name, worst, worst_mu, cases[i].tol, worst_off);
        printf("%s white %-30s worst E - 1 = %+.5f (mu %.2f, bound %.3f); off: worst %.5f\n",
               ok && better ? "PASS" : "FAIL", cases[i].name, worst, worst_mu, cases[i].tol,
               worst_off);
    }
}

/* f(wo, wi) against f(wi, wo) through mtl_bsdf_eval. */
static void test_recip(void)
{
    static const char *cases[] = {
        COAT_PHYS "clearcoatRoughness=0.3;" WHITE_METAL "specularRoughness=0.4;" FULL,
        COAT_ART "clearcoatRoughness=0.1;diffuseColor=0.8,0.3,0.1;specularFaceColor=0.04;"
                 "specularEdgeColor=1;specularRoughness=0.5;roughSpecularFaceColor=0.1;"
                 "roughSpecularEdgeColor=0.5;roughSpecularRoughness=0.8;" FULL,
        COAT_PHYS "clearcoatRoughness=0.2;diffuseGain=0.5;diffuseBackGain=0.5;" FULL,
        COAT_PHYS "clearcoatRoughness=0.5;clearcoatThickness=0.5;"
                  "clearcoatAbsorptionTint=0.2,0.5,0.9;specularFresnelMode=physical;"
                  "specularFaceColor=1;specularIor=1.8;specularExtinctionCoeff=3;" FULL,
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mtl_block blk = ref_test_block(cases[i]);
        mtl_shading_point sp = ref_shading_point();
        mtl_bsdf b;
        mtl_bsdf_setup(&b, &blk, &sp, NULL);
        double worst = 0;
        int pairs = 0;
        for (int a = 1; a <= 9; a++)
            for (int c = 1; c <= 9; c++)
                for (int ph = 0; ph < 6; ph++) {
                    double mo = a / 10.0, mi = c / 10.0 * (ph % 2 ? -1 : 1);
                    mtl_vec3 wo = ref_to_mtl(ref_dir(mo, 0.3));
                    mtl_vec3 wi = ref_to_mtl(ref_dir(mi, 0.3 + ph * 1.1));
                    mtl_bsdf_eval_result f, r;
                    mtl_bsdf_eval(&b, wo, wi, &f);
                    mtl_bsdf_eval(&b, wi, wo, &r);
                    const float *x = &f.value.r, *y = &r.value.r;
                    for (int ch = 0; ch < 3; ch++) {
                        double scale = fmax(fabs(x[ch]), fabs(y[ch]));
                        if (scale > 1e-6) worst = fmax(worst, fabs(x[ch] - y[ch]) / scale);
                    }
                    pairs++;
                }
        CHECK_MSG(worst <= RECIP_TOL, "case %zu: worst relative asymmetry %.2e", i, worst);
        printf("%s recip case %zu: %d pairs, worst relative |f(wo,wi) - f(wi,wo)| %.2e\n",
               worst <= RECIP_TOL ? "PASS" : "FAIL", i, pairs, worst);
    }
}

/* Mean absolute albedo error (over mu_o and RGB) of the fast block against
 * the physical stack of the same coat over the base block. */
static void test_stack(void)
{
    static const char *bases[] = {
        "diffuseGain=0;specularFaceColor=0.9,0.2,0.1;specularEdgeColor=1;specularRoughness=0.35;",
        "diffuseGain=0;specularFaceColor=0.95;specularEdgeColor=1;specularRoughness=0.3;",
    };
    const double coat_r = 0.2, coat_eta = 1.5;
    long n_fast = ref_test_count(2e5, 20000), n_ref = ref_test_count(2e5, 20000);
    for (size_t i = 0; i < sizeof bases / sizeof bases[0]; i++) {
        char base[512], on[1200], off[1024];
        snprintf(base, sizeof base, "%sspecularEnergyCompensation=1", bases[i]);
        mtl_block bb = ref_test_block(base);
        ref_stack st;
        ref_stack_params sp = {0};
        sp.coat_alpha = coat_r * coat_r;
        sp.coat_eta = coat_eta;
        if (ref_stack_init(&st, &sp, &bb)) {
            CHECK_MSG(0, "ref_stack_init failed");
            return;
        }
        snprintf(off, sizeof off, "%s" COAT_PHYS "clearcoatRoughness=%g;clearcoatModelType=ggx",
                 bases[i], coat_r);
        snprintf(on, sizeof on, "%s;" FULL, off);
        double err_on = 0, err_off = 0, se_sum = 0;
        for (size_t m = 0; m < N_MU; m++) {
            ref_estimate r = ref_stack_albedo(&st, ref_dir(mus[m], 0), n_ref, 99 + m);
            ref_estimate a = albedo_of(on, mus[m], n_fast, 5 + m);
            ref_estimate b = albedo_of(off, mus[m], n_fast, 5 + m);
            if (getenv("MTL_LAYERING_VERBOSE"))
                printf("  base %zu mu %.2f: stack %.4f fast on %.4f off %.4f (green)\n", i,
                       mus[m], r.mean[1], a.mean[1], b.mean[1]);
            for (int ch = 0; ch < 3; ch++) {
                err_on += fabs(a.mean[ch] - r.mean[ch]);
                err_off += fabs(b.mean[ch] - r.mean[ch]);
                se_sum += r.se[ch] + a.se[ch];
            }
        }
        err_on /= 3 * N_MU, err_off /= 3 * N_MU, se_sum /= 3 * N_MU;
        int ok = err_on <= STACK_BOUND + SIGMAS * se_sum && err_on < err_off;
        CHECK_MSG(ok, "base %zu: mean |dA| on %.4f, off %.4f", i, err_on, err_off);
        printf("%s stack base %zu: mean |A_fast - A_stack| compensation on %.4f, off %.4f "
               "(se %.4f)\n", ok ? "PASS" : "FAIL", i, err_on, err_off, se_sum);
    }
}

/* The stack's albedo at mu of a coat (GGX alpha r^2, IOR eta) over a grey
 * conductor of Fresnel f (face = edge = f, GGX roughness br, compensation on
 * as the runtime's base: the model of mtl_fit_trap --table ms), and over
 * nothing (f = 0: the coat's own reflection). */
static ref_estimate stack_grey(double f, double br, double r, double eta, int ms, double mu,
                               long n)
{
    char s[512];
    snprintf(s, sizeof s, "diffuseGain=0;specularFresnelMode=artistic;specularFaceColor=%g;"
             "specularEdgeColor=%g;specularRoughness=%g;specularModelType=ggx;"
             "specularEnergyCompensation=%d", f, f, br, ms);
    mtl_block b = ref_test_block(s);
    static ref_stack st; /* large: not on the stack */
    ref_stack_params p = {0};
    p.coat_alpha = r * r;
    p.coat_eta = eta;
    if (ref_stack_init(&st, &p, &b)) {
        fprintf(stderr, "ref_stack_init failed\n");
        exit(1);
    }
    return ref_stack_albedo(&st, ref_dir(mu, 0), n, 41);
}

/* The walk of tools/fit/trap.c (energy_trap_table, energy_trap_ms_*) against
 * the physical stack: D = W(rho) / (rho W(1)), the darkening of the bounces
 * after the first, is what the stack's grey base of Fresnel rho loses beyond
 * rho, (A(rho) - R) / (rho (A(1) - R)) with R the coat's own reflection.
 * Smooth and rough coats, IOR 1.5 and 1.8, the compensated base (the ms
 * table's model) and, as a control, the single-scattering one (the first
 * table's). Before the walk had the compensated base and the coat's
 * roughness, the first table's walk was 0.06-0.12 above the stack's D for
 * chart 2's base (README). */
#define TRAP_TOL 0.012
static void test_trap(void)
{
    typedef struct trap_config { double r, eta, br; int ms; } trap_config;
    static const trap_config cfg[] = {
        {0, 1.8, 0.4, 1}, {0.4, 1.8, 0.4, 1}, {0.2, 1.5, 0.3, 1}, {0.4, 1.8, 0.4, 0},
    };
    static const double tmus[] = {0.95, 0.7, 0.4, 0.15};
    const double rho = ENERGY_TRAP_RHO;
    long n = ref_test_count(4e5, 40000), walks = ref_test_count(1 << 17, 8192);
    for (size_t k = 0; k < sizeof cfg / sizeof cfg[0]; k++) {
        const trap_config *c = &cfg[k];
        double worst = 0, worst_mu = 0;
        int ok = 1;
        for (size_t m = 0; m < sizeof tmus / sizeof tmus[0]; m++) {
            ref_estimate r0 = stack_grey(0, c->br, c->r, c->eta, c->ms, tmus[m], n);
            ref_estimate r1 = stack_grey(1, c->br, c->r, c->eta, c->ms, tmus[m], n);
            ref_estimate rr = stack_grey(rho, c->br, c->r, c->eta, c->ms, tmus[m], n);
            double a1 = r1.mean[1] - r0.mean[1], ar = rr.mean[1] - r0.mean[1];
            double d = ar / (rho * a1);
            /* the three share their seed; this ignores the correlation (larger) */
            double se = d * sqrt(pow((rr.se[1] + r0.se[1]) / ar, 2) +
                                 pow((r1.se[1] + r0.se[1]) / a1, 2));
            trap_case tc = {FIT_GGX, tmus[m], c->br * c->br, c->eta, rho, c->r * c->r, c->ms};
            trap_result w;
            trap_simulate(&tc, walks, 0x51a + m, &w);
            double diff = w.D - d, tol = TRAP_TOL + SIGMAS * sqrt(se * se + w.D_se * w.D_se);
            if (fabs(diff) > fabs(worst)) worst = diff, worst_mu = tmus[m];
            if (fabs(diff) > tol) ok = 0;
            if (getenv("MTL_LAYERING_VERBOSE"))
                printf("  coat r %g eta %g base r %g %s mu %.2f: D stack %.4f +- %.4f walk %.4f "
                       "+- %.4f\n", c->r, c->eta, c->br, c->ms ? "comp" : "ss", tmus[m], d, se,
                       w.D, w.D_se);
        }
        CHECK_MSG(ok, "trap coat r %g eta %g base r %g %s: worst D_walk - D_stack %+.4f at mu %.2f",
                  c->r, c->eta, c->br, c->ms ? "compensated" : "single-scattering", worst,
                  worst_mu);
        printf("%s trap coat r %-3g IOR %g over grey metal r %g (%s base): worst D_walk - D_stack "
               "%+.4f (mu %.2f, bound %.3f)\n", ok ? "PASS" : "FAIL", c->r, c->eta, c->br,
               c->ms ? "compensated" : "single-scattering", worst, worst_mu, TRAP_TOL);
    }
}

int main(int argc, char **argv)
{
    const char *part = argc > 1 ? argv[1] : "";
    if (!strcmp(part, "white")) test_white();
    else if (!strcmp(part, "recip")) test_recip();
    else if (!strcmp(part, "stack")) test_stack();
    else if (!strcmp(part, "trap")) test_trap();
    else {
        fprintf(stderr, "usage: test_layering white|recip|stack|trap\n");
        return 2;
    }
    return test_summary("test_layering");
}
