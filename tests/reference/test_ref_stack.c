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
 *   pdf          ref_stack_pdf against the exits of ref_stack_sample: per bin
 *                of (mu, forward or back), the mass of the estimated density
 *                (directions of a defensive mixture, proposal_sample) equals
 *                the share of the walks that
 *                leave there, not by the smooth mirror, with at most one
 *                base vertex (rough and smooth coats, Lambert, glossy and
 *                metal bases); the estimate without the base term (the
 *                coat alone) fails the same comparison; finite and >= 0 at
 *                grazing and degenerate directions.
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

/* ---- pdf ---- */

#define PDF_MU_BINS 8
#define PDF_BINS (2 * PDF_MU_BINS)
/* Per bin, the comparison in combined standard errors; 16 bins per case and
 * 6 cases: a bound with a per-bin false failure rate near 6e-5. */
#define PDF_SIGMAS 4.0

/* Bin of direction w: PDF_MU_BINS in mu, then forward (x >= 0; wo has
 * azimuth pi, so its mirror is at x > 0) or back. */
static int pdf_bin(ref_vec w)
{
    int m = (int)(w.z * PDF_MU_BINS);
    m = m < 0 ? 0 : m >= PDF_MU_BINS ? PDF_MU_BINS - 1 : m;
    return m + (w.x >= 0 ? 0 : PDF_MU_BINS);
}

/* The directions at which the density's mass is estimated: a defensive
 * mixture of the uniform hemisphere and two cosine-power lobes about the
 * mirror direction r of wo, where a sharp coat (its reflection, and the way
 * through it and back off a glossy base) puts its peaks; uniform directions
 * alone give the mass of a peak of alpha 0.04 heavy-tailed errors that the
 * sample variance does not show. */
#define PROPOSAL_UNIFORM 0.4
static const double PROPOSAL_EXPONENT[2] = {30, 400};

static double lobe_density(ref_vec r, ref_vec w, double n)
{
    double c = r.x * w.x + r.y * w.y + r.z * w.z;
    return c > 0 ? (n + 1) / (2 * REF_PI) * pow(c, n) : 0.0;
}

static double proposal_density(ref_vec r, ref_vec w)
{
    double lobes = 0.5 * (lobe_density(r, w, PROPOSAL_EXPONENT[0]) +
                          lobe_density(r, w, PROPOSAL_EXPONENT[1]));
    return PROPOSAL_UNIFORM / (2 * REF_PI) + (1 - PROPOSAL_UNIFORM) * lobes;
}

/* A direction of proposal_density; 0 when it falls below the surface (the
 * density is then defective, which the estimate allows: it counts 0). */
static int proposal_sample(ref_vec r, ref_rng *rng, ref_vec *w)
{
    double u = ref_rng_next(rng), a = ref_rng_next(rng), b = ref_rng_next(rng);
    if (u < PROPOSAL_UNIFORM) {
        *w = ref_dir(a, 2 * REF_PI * b);
        return 1;
    }
    double n = PROPOSAL_EXPONENT[u < PROPOSAL_UNIFORM + 0.5 * (1 - PROPOSAL_UNIFORM) ? 0 : 1];
    double c = pow(a, 1 / (n + 1)), sn = sqrt(fmax(0.0, 1 - c * c)), phi = 2 * REF_PI * b;
    /* an orthonormal basis (t, q, r) about r (Duff et al. 2017) */
    double sg = r.z >= 0 ? 1.0 : -1.0, k = -1 / (sg + r.z), m = r.x * r.y * k;
    ref_vec t = {1 + sg * r.x * r.x * k, sg * m, -sg * r.x}, q = {m, sg + r.y * r.y * k, -r.y};
    double x = sn * cos(phi), y = sn * sin(phi);
    *w = (ref_vec){x * t.x + y * q.x + c * r.x, x * t.y + y * q.y + c * r.y,
                   x * t.z + y * q.z + c * r.z};
    return w->z > 0;
}

/* Largest |z| over the bins of the density's mass (coat_only: without the
 * base term) against the exit histogram. */
static double pdf_case_sigmas(const ref_stack *s, ref_vec wo, long n, int coat_only,
                              double *mass_total, double *hist_total, double *deeper)
{
    double m1[PDF_BINS] = {0}, m2[PDF_BINS] = {0}, h[PDF_BINS] = {0};
    ref_vec r = {-wo.x, -wo.y, wo.z};
    ref_rng rng;
    ref_rng_seed(&rng, 901, coat_only ? 2 : 1);
    *deeper = 0;
    for (long i = 0; i < n; i++) {
        ref_stack_exit e;
        ref_stack_sample(s, wo, &rng, &e);
        if (!e.ok || e.delta) continue;
        if (e.vertices <= 1) h[pdf_bin(e.wi)] += 1;
        else *deeper += 1.0 / (double)n;
    }
    for (long i = 0; i < n; i++) {
        ref_vec wi;
        if (!proposal_sample(r, &rng, &wi)) continue;
        double p;
        if (coat_only) {
            ref_interface_eval(&s->coat, wo, wi, &p);
            if (s->coat.smooth) p = 0;
        } else {
            p = ref_stack_pdf(s, wo, wi, &rng);
        }
        double x = p / proposal_density(r, wi);
        int b = pdf_bin(wi);
        m1[b] += x;
        m2[b] += x * x;
    }
    double worst = 0;
    *mass_total = *hist_total = 0;
    for (int b = 0; b < PDF_BINS; b++) {
        double m = m1[b] / (double)n, vm = fmax(m2[b] / (double)n - m * m, 0) / (double)n;
        double q = h[b] / (double)n, vq = q * (1 - q) / (double)n;
        double se = sqrt(vm + vq), d = fabs(m - q);
        worst = fmax(worst, se > 0 ? d / se : (d > 0 ? INFINITY : 0));
        *mass_total += m;
        *hist_total += q;
    }
    return worst;
}

static void pdf_case(const char *name, ref_stack s, double mu, long n)
{
    ref_vec wo = ref_dir(mu, REF_PI);
    double mass, hist, deeper, cm, ch, cd;
    double sig = pdf_case_sigmas(&s, wo, n, 0, &mass, &hist, &deeper);
    double control = pdf_case_sigmas(&s, wo, n, 1, &cm, &ch, &cd);
    int ok = sig <= PDF_SIGMAS, control_fails = control > PDF_SIGMAS;
    printf("%s pdf %s mu=%.2f: mass %.4f, exits with <= 1 base vertex %.4f (deeper %.4f);"
           " worst bin %.2f sigma; coat alone %.2f sigma (mass %.4f)%s\n",
           ok && control_fails ? "PASS" : "FAIL", name, mu, mass, hist, deeper, sig, control, cm,
           control_fails ? "" : " [control does not fail]");
    CHECK_MSG(ok, "pdf %s: %.3f sigma", name, sig);
    CHECK_MSG(control_fails, "pdf %s: the coat-only control passes (%.3f sigma)", name, control);
}

/* Finite, >= 0 at directions where estimates fail: grazing, the horizon,
 * below, NaN. */
static void pdf_edges(void)
{
    ref_stack st[2] = {make_stack(0.04, 1.5, 0, 0, 0, 0, METAL),
                       make_stack(0.0, 1.5, 0, 0, 0, 0, WHITE_LAMBERT)};
    const double mus[] = {1e-6, 1e-3, 0.5, 1.0, 0.0, -0.3, NAN};
    const int nm = (int)(sizeof mus / sizeof mus[0]);
    ref_rng rng;
    ref_rng_seed(&rng, 5, 5);
    int bad = 0, zero_below = 1;
    for (int k = 0; k < 2; k++)
        for (int a = 0; a < nm; a++)
            for (int b = 0; b < nm; b++)
                for (int r = 0; r < 50; r++) {
                    ref_vec wo = ref_dir(mus[a], 0.3), wi = ref_dir(mus[b], 2.0 + r);
                    double p = ref_stack_pdf(&st[k], wo, wi, &rng);
                    if (!(p >= 0) || !isfinite(p)) bad++;
                    if (!(mus[a] > 0 && mus[b] > 0) && p != 0) zero_below = 0;
                }
    printf("%s pdf edges: %d non-finite or negative; %s at or below the horizon\n",
           bad == 0 && zero_below ? "PASS" : "FAIL", bad, zero_below ? "0" : "not 0");
    CHECK_MSG(bad == 0, "%d bad pdf values", bad);
    CHECK_MSG(zero_below, "pdf not 0 at or below the horizon");
}

static void pdf(void)
{
    long n = ref_test_count(600000, 150000);
    pdf_case("a=0.3 eta=1.5 metal", make_stack(0.3, 1.5, 0, 0, 0, 0, METAL), 0.7, n);
    pdf_case("a=0.3 eta=1.5 metal", make_stack(0.3, 1.5, 0, 0, 0, 0, METAL), 0.2, n);
    pdf_case("a=0.3 eta=1.5 white lambert", make_stack(0.3, 1.5, 0, 0, 0, 0, WHITE_LAMBERT),
             0.5, n);
    pdf_case("a=0.5 eta=1.8 glossy", make_stack(0.5, 1.8, 0, 0, 0, 0, GLOSSY), 0.4, n);
    pdf_case("smooth eta=1.5 tau red lambert", make_stack(0.0, 1.5, 0.2, 0.1, 0.05, 0,
             RED_LAMBERT), 0.6, n);
    pdf_case("smooth eta=1.5 metal", make_stack(0.0, 1.5, 0, 0, 0, 0, METAL), 0.3, n);
    pdf_edges();
}

int main(int argc, char **argv)
{
    const char *part = argc > 1 ? argv[1] : "all";
    int all = !strcmp(part, "all");
    if (all || !strcmp(part, "energy")) energy();
    if (all || !strcmp(part, "identity")) identity();
    if (all || !strcmp(part, "black")) black();
    if (all || !strcmp(part, "consistency")) consistency();
    if (all || !strcmp(part, "pdf")) pdf();
    return test_summary(part);
}
