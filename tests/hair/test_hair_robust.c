/*
 * tests/hair/test_hair_robust.c - stability and reciprocity of the hair model.
 *
 * Stability (REFERENCES.md sec. 1.3, 18.2): >= 1e6 evals and >= 1e6 samples
 * over random and hostile parameters (NaN, +-Inf, out-of-range values and
 * enums, roughness 0 and 1, tilt extremes, h = +-1 exactly, NaN h) and
 * directions (random, +-tangent, wi = +-wo, zero, NaN, Inf, not unit):
 * every value and pdf finite and >= 0, every sampled direction unit length
 * with a positive pdf, and eval/pdf of that direction agreeing.
 *
 * Reciprocity (docs/hair.md): for a fibre, reciprocity is the symmetry of the
 * scattering cross-section, cos(theta_o) S(wi -> wo) = cos(theta_i) S(wo -> wi).
 * Checked where the model has it: the Zinke and Kajiya residual densities, and
 * d'Eon's Mp (symmetric in its two directions). The specular lobes as a whole
 * are not reciprocal (their attenuations and tilt shift are functions of wo
 * and the offset h seen from wo); their h-averaged asymmetry is measured and
 * printed as INFO, not asserted.
 */
#include <stdio.h>

#include "../../runtime/src/hair/hair_internal.h"
#include "../../runtime/src/lobes/fibre.h"
#include "hair_test.h"

/* A hostile or ordinary float: special values a quarter of the time. */
static float pick(stat_rng *r, float lo, float hi)
{
    const float special[] = {NAN, INFINITY, -INFINITY, 0, -1, 1e30f, -1e30f, 1, 1e-30f};
    float u = stat_rng_float(r);
    if (u < 0.25f)
        return special[stat_rng_u32(r) % 9];
    if (u < 0.35f)
        return stat_rng_u32(r) % 2 ? lo : hi;
    return lo + (hi - lo) * stat_rng_float(r);
}

static mtl_hair_params random_params(stat_rng *r)
{
    mtl_hair_params p;
    mtl_hair_params_default(&p);
    p.color_source = (mtl_hair_color_source)(stat_rng_u32(r) % 6); /* 4, 5: invalid */
    p.color = (mtl_rgb){pick(r, 0, 1), pick(r, 0, 1), pick(r, 0, 1)};
    p.sigma_a = (mtl_rgb){pick(r, 0, 50), pick(r, 0, 50), pick(r, 0, 50)};
    p.eumelanin = pick(r, 0, 10);
    p.pheomelanin = pick(r, 0, 10);
    p.eta = pick(r, 1, 3);
    p.cuticle_tilt_deg = pick(r, -10, 10);
    p.roughness_longitudinal = pick(r, 0, 1);
    p.roughness_azimuthal = pick(r, 0, 1);
    p.glint_gain = pick(r, 0, 1);
    p.glint_width_deg = pick(r, 1, 60);
    p.residual_gain = pick(r, 0, 1);
    p.residual_model = (mtl_hair_residual_model)(stat_rng_u32(r) % 3);
    p.energy_compensation = pick(r, 0, 1);
    p.gain_r = pick(r, 0, 1);
    p.gain_tt = pick(r, 0, 1);
    p.gain_trt = pick(r, 0, 1);
    return p;
}

static float random_h(stat_rng *r)
{
    const float special[] = {-1, 1, 0, NAN, INFINITY, -INFINITY, 0.999999f, -0.999999f, 2};
    return stat_rng_float(r) < 0.4f ? special[stat_rng_u32(r) % 9] : 2 * stat_rng_float(r) - 1;
}

/* A direction: random unit most of the time, else an edge case. */
static mtl_vec3 random_dir(stat_rng *r, mtl_vec3 other)
{
    switch (stat_rng_u32(r) % 16) {
    case 0: return (mtl_vec3){1, 0, 0};
    case 1: return (mtl_vec3){-1, 0, 0};
    case 2: return other;
    case 3: return (mtl_vec3){-other.x, -other.y, -other.z};
    case 4: return (mtl_vec3){0, 0, 0};
    case 5: return (mtl_vec3){NAN, 0, 1};
    case 6: return (mtl_vec3){INFINITY, 0, 0};
    case 7: return (mtl_vec3){3, -2, 1e-3f}; /* not unit */
    case 8: return (mtl_vec3){1, 1e-30f, 0};  /* nearly the tangent */
    default: return stat_uniform_sphere(r);
    }
}

static int good_rgb(mtl_rgb v)
{
    return isfinite(v.r) && isfinite(v.g) && isfinite(v.b) && v.r >= 0 && v.g >= 0 && v.b >= 0;
}

static void check_stability(stat_tally *t)
{
    stat_rng r;
    stat_rng_seed(&r, 99, 3);
    long n_sets = stat_count(25000, 2000), evals = 0, samples = 0, bad = 0, produced = 0;
    for (long k = 0; k < n_sets; k++) {
        mtl_hair_params p = random_params(&r);
        mtl_hair_state s;
        mtl_hair_setup(&s, &p, random_h(&r));
        mtl_vec3 wo = random_dir(&r, (mtl_vec3){0, 1, 0});
        for (int j = 0; j < 40; j++) {
            mtl_vec3 wi = random_dir(&r, wo);
            mtl_rgb v;
            float pdf;
            mtl_hair_eval(&s, wo, wi, &v, &pdf);
            evals++;
            if (!good_rgb(v) || !(isfinite(pdf) && pdf >= 0))
                bad++;
            float u[4];
            for (int c = 0; c < 4; c++)
                u[c] = stat_rng_u32(&r) % 50 ? stat_rng_float(&r) : (stat_rng_u32(&r) % 2 ? NAN : 1);
            mtl_vec3 ws;
            samples++;
            if (mtl_hair_sample(&s, wo, u, &ws, &v, &pdf)) {
                produced++;
                double len = sqrt((double)ws.x * ws.x + (double)ws.y * ws.y + (double)ws.z * ws.z);
                float pe = mtl_hair_pdf(&s, wo, ws);
                if (!good_rgb(v) || !(isfinite(pdf) && pdf > 0) || fabs(len - 1) > 1e-5 || pe != pdf)
                    bad++;
            } else if (!(v.r == 0 && v.g == 0 && v.b == 0 && pdf == 0)) {
                bad++;
            }
        }
    }
    stat_report(t, bad == 0 && evals >= (long)(1e6 * fmin(1.0, stat_scale())) - 1,
                "stability: %ld evals, %ld samples (%ld produced) over %ld hostile parameter "
                "sets: %ld bad (NaN/Inf/negative, non-unit, or pdf != eval)", evals, samples,
                produced, n_sets, bad);
}

/* The specified edges one by one: h = +-1 exactly, roughness 0 and 1, tilt
 * -10 and 10, wo = +-tangent, for every residual model. */
static void check_edges(stat_tally *t)
{
    stat_rng r;
    stat_rng_seed(&r, 5, 5);
    const float hs[] = {-1, 1}, rough[] = {0, 1}, tilts[] = {-10, 10};
    const mtl_vec3 wos[] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0.6f, 0, 0.8f}};
    long bad = 0, count = 0;
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++)
            for (int c = 0; c < 2; c++)
                for (int d = 0; d < 4; d++)
                    for (int m = 0; m < 2; m++) {
                        mtl_hair_params p = ht_white(rough[b], tilts[c], m);
                        p.sigma_a = (mtl_rgb){0, 0.5f, 3};
                        mtl_hair_state s;
                        mtl_hair_setup(&s, &p, hs[a]);
                        for (int k = 0; k < 2000; k++, count++) {
                            float u[4] = {stat_rng_float(&r), stat_rng_float(&r),
                                          stat_rng_float(&r), stat_rng_float(&r)};
                            mtl_vec3 wi;
                            mtl_rgb v;
                            float pdf;
                            int ok = mtl_hair_sample(&s, wos[d], u, &wi, &v, &pdf);
                            if (ok && (!good_rgb(v) || !(pdf > 0 && isfinite(pdf))))
                                bad++;
                            mtl_hair_eval(&s, wos[d], stat_uniform_sphere(&r), &v, &pdf);
                            if (!good_rgb(v) || !(pdf >= 0 && isfinite(pdf)))
                                bad++;
                        }
                    }
    stat_report(t, bad == 0, "edges (h = +-1, roughness 0/1, tilt +-10, wo = +-tangent): %ld "
                "calls x 2, %ld bad", count, bad);
}

/* Reciprocity of the residual densities and of Mp. */
static void check_reciprocity(stat_tally *t)
{
    stat_rng r;
    stat_rng_seed(&r, 11, 2);
    double worst_res = 0, worst_mp = 0;
    for (int k = 0; k < 100000; k++) {
        mtl_vec3 a = stat_uniform_sphere(&r), b = stat_uniform_sphere(&r);
        double ca = sqrt((double)a.y * a.y + (double)a.z * a.z), cb = sqrt((double)b.y * b.y + (double)b.z * b.z);
        double pa = atan2(a.z, a.y), pb = atan2(b.z, b.y);
        for (int m = 0; m < 2; m++) {
            double fwd = cb * hair_residual_density(m, ca, pa - pb); /* wo = b, wi = a */
            double rev = ca * hair_residual_density(m, cb, pb - pa);
            worst_res = fmax(worst_res, fabs(fwd - rev) / fmax(1e-300, fmax(fwd, rev)));
        }
        double v = 1e-3 * pow(1e4, stat_rng_double(&r));
        double m1 = fibre_mp(a.x, ca, b.x, cb, v), m2 = fibre_mp(b.x, cb, a.x, ca, v);
        if (m1 > 1e-300 || m2 > 1e-300)
            worst_mp = fmax(worst_mp, fabs(m1 - m2) / fmax(m1, m2));
    }
    stat_report(t, worst_res <= 1e-12, "reciprocity of the residual densities (Zinke, Kajiya): "
                "cos_o D(wo->wi) = cos_i D(wi->wo), max rel. diff %.1e (tol 1e-12)", worst_res);
    stat_report(t, worst_mp <= 1e-12, "Mp symmetric in (theta_i, theta_o), v in [1e-3, 10]: max "
                "rel. diff %.1e (tol 1e-12)", worst_mp);
}

/* h-averaged S (48 nodes in gamma = asin h, weight cos gamma / 2). */
static double s_bar(const mtl_hair_params *p, mtl_vec3 wo, mtl_vec3 wi)
{
    double sum = 0;
    const int n = 48;
    for (int k = 0; k < n; k++) {
        double g = -HT_PI / 2 + HT_PI * (k + 0.5) / n;
        mtl_hair_state s;
        mtl_hair_setup(&s, p, (float)sin(g));
        mtl_rgb v;
        mtl_hair_eval(&s, wo, wi, &v, NULL);
        sum += v.g * cos(g) * (HT_PI / n) / 2;
    }
    return sum;
}

/* The measured asymmetry of the whole, h-averaged model (INFO). */
static void measure_asymmetry(stat_tally *t, double tilt)
{
    stat_rng r;
    stat_rng_seed(&r, 21, 4);
    double sum = 0, wsum = 0, worst = 0;
    mtl_hair_params p = ht_white(0.3, tilt, MTL_HAIR_RESIDUAL_ZINKE);
    p.glint_gain = 0;
    for (int k = 0; k < 400; k++) {
        mtl_vec3 a = stat_uniform_sphere(&r), b = stat_uniform_sphere(&r);
        double ca = sqrt((double)a.y * a.y + (double)a.z * a.z), cb = sqrt((double)b.y * b.y + (double)b.z * b.z);
        double fwd = cb * s_bar(&p, b, a), rev = ca * s_bar(&p, a, b);
        double d = fabs(fwd - rev), m = 0.5 * (fwd + rev);
        sum += d, wsum += m;
        if (m > 1e-3)
            worst = fmax(worst, d / m);
    }
    stat_info(t, "asymmetry of the h-averaged model (r 0.3, tilt %g, no absorption): "
              "sum|cos_o S(wi->wo) - cos_i S(wo->wi)| / sum(mean) = %.3f, worst pair %.2f",
              tilt, sum / wsum, worst);
}

int main(void)
{
    stat_tally t = {0, 0, 0};
    double t0 = stat_seconds();
    check_stability(&t);
    check_edges(&t);
    check_reciprocity(&t);
    measure_asymmetry(&t, 0);
    measure_asymmetry(&t, 2);
    return stat_finish(&t, "test_hair_robust", t0);
}
