/*
 * test_fresnel_table.c - the Fresnel table of a specular-family lobe
 * (specular_fresnel_table, fresnel_table_eval in runtime/src/lobes/lobe.h;
 * made when mtl_bsdf_options.tabulate is set) against the Fresnel equations
 * written independently in complex double arithmetic (fresnel_ref.h).
 *
 * Over the physical parameter box (per channel n from 0.02 to 5 and k from
 * 0 to 10, log-spaced, the three channels different), the six measured
 * metals of stdlib_materials/Metal.mtl, dielectrics, and lobes beneath a
 * clearcoat (the Fresnel at the cosine refracted into the coat):
 *   - a table the lobe accepts is within FRESNEL_TABLE_TOL of the
 *     reference at TEST_POINTS cosines drawn over [0, 1] and at 0 and 1, not
 *     only at the check points the lobe used (the bound is that tolerance,
 *     plus REF_SLACK for the single-precision exact form the table was
 *     fitted to);
 *   - every measured metal, and every conductor with k >= 0.5 in the box,
 *     is accepted (the table serves the materials it is made for);
 *   - artistic Fresnel and dielectric channels below IOR 1 (the kink of
 *     total internal reflection) are refused;
 *   - fresnel_table_eval of NaN, infinite, negative and above-1 cosines is
 *     finite and within [0, 1].
 * The worst difference and the acceptance count are printed: they are the
 * table's measured error (docs/runtime.md).
 */
#include <stdio.h>

#include "harness.h"
#include "lobe_test.h"
#include "fresnel_ref.h"

/* Cosines drawn per accepted table. */
#define TEST_POINTS 4000
/* What the float exact form the table is fitted to may differ from the
 * double reference (its measured error in test_specular_glass is ~1e-6). */
#define REF_SLACK 1e-5

typedef struct case_ior {
    double n[3], k[3];
} case_ior;

static double worst_diff = 0;
static int accepted = 0, offered = 0;

/* A physical specular lobe of IOR c, beneath a coat of IOR coat_eta when
 * that is > 1 (the state's refraction fields, as layer_under_coat sets them). */
static void make_lobe(specular_state *s, const case_ior *c, double coat_eta)
{
    mtl_params p;
    mtl_params_default(&p);
    p.specularFresnelMode = MTL_FRESNEL_PHYSICAL;
    p.specularFaceColor = rgb_gray(1);
    p.specularRoughness = 0.3f;
    p.specularIor = rgb_make((float)c->n[0], (float)c->n[1], (float)c->n[2]);
    p.specularExtinctionCoeff = rgb_make((float)c->k[0], (float)c->k[1], (float)c->k[2]);
    CHECK(specular_setup(s, &p, SPECULAR_PRIMARY) != 0);
    if (coat_eta > 1) {
        s->under_coat = 1;
        s->under_coat_inv_eta2 = (float)(1 / (coat_eta * coat_eta));
    }
}

/* The reference at cosine c: refracted into the coat first when there is one. */
static double reference_at(const specular_state *s, const case_ior *ci, int l, double c)
{
    if (s->under_coat > 0) c = sqrt(fmax(0, 1 - (1 - c * c) * s->under_coat_inv_eta2));
    return textbook_conductor(c, (float)ci->n[l], (float)ci->k[l]);
}

/* Offer the lobe a table; check it when accepted. Returns acceptance. */
static int check_case(const case_ior *ci, double coat_eta, const char *what)
{
    specular_state s;
    make_lobe(&s, ci, coat_eta);
    fresnel_table t;
    offered++;
    if (!specular_fresnel_table(&s, &t)) return 0;
    accepted++;
    double worst = 0;
    for (int i = 0; i < TEST_POINTS + 2; i++) {
        float c = i == TEST_POINTS ? 0.0f : (i == TEST_POINTS + 1 ? 1.0f : rndf());
        rgb F = fresnel_table_eval(&t, c);
        const float Fl[3] = {F.r, F.g, F.b};
        for (int l = 0; l < 3; l++) {
            double d = fabs(Fl[l] - reference_at(&s, ci, l, c));
            if (d > worst) worst = d;
        }
    }
    if (worst > worst_diff) worst_diff = worst;
    CHECK_MSG(worst <= FRESNEL_TABLE_TOL + REF_SLACK,
              "%s n (%g %g %g) k (%g %g %g) coat %g: table differs by %.3g", what, ci->n[0],
              ci->n[1], ci->n[2], ci->k[0], ci->k[1], ci->k[2], coat_eta, worst);
    return 1;
}

static void test_metals(void)
{
    /* stdlib_materials/Metal.mtl: gold, silver, copper, aluminium, chrome, iron */
    static const case_ior metals[] = {
        {{0.14, 0.43, 1.38}, {3.697, 2.455, 1.914}}, {{0.05, 0.06, 0.04}, {4.483, 3.586, 2.657}},
        {{0.22, 1.02, 1.24}, {3.747, 2.577, 2.397}}, {{1.572, 1.073, 0.608}, {7.735, 6.784, 5.368}},
        {{3.535, 2.901, 2.145}, {4.348, 4.231, 3.862}}, {{2.92, 2.95, 2.57}, {3.10, 2.93, 2.77}}};
    for (size_t m = 0; m < sizeof metals / sizeof metals[0]; m++) {
        CHECK_MSG(check_case(&metals[m], 0, "metal"), "metal %zu: no table", m);
        CHECK_MSG(check_case(&metals[m], 1.5, "metal beneath a coat"),
                  "metal %zu beneath a coat: no table", m);
    }
}

/* The box: channel l's n and k are a step apart along their grids. */
static void test_box(void)
{
    int conductors = 0, conductors_accepted = 0;
    for (double n = 0.02; n <= 5; n *= 1.25)
        for (int kk = -1; kk < 24; kk++) {
            double k = kk < 0 ? 0 : 0.01 * pow(10, kk / 8.0); /* 0, then 0.01 .. 10^1 */
            if (k > 10) break;
            case_ior ci;
            for (int l = 0; l < 3; l++) {
                ci.n[l] = fmin(5, n * pow(1.25, l));
                ci.k[l] = fmin(10, k * pow(1.2, l));
            }
            int kink = 0;
            for (int l = 0; l < 3; l++) kink |= ci.k[l] == 0 && (float)ci.n[l] < 1;
            int ok = check_case(&ci, 0, "box");
            if (kink) CHECK_MSG(!ok, "n %g k 0: a dielectric below IOR 1 was tabulated", n);
            if (ci.k[0] >= 0.5) conductors++, conductors_accepted += ok;
            (void)check_case(&ci, 1.5, "box beneath a coat");
        }
    printf("conductors with k >= 0.5: %d of %d tabulated\n", conductors_accepted, conductors);
    CHECK_MSG(conductors_accepted == conductors, "%d conductors with k >= 0.5 not tabulated",
              conductors - conductors_accepted);
}

static void test_refusals_and_hostile(void)
{
    specular_state s;
    mtl_params p;
    mtl_params_default(&p);
    p.specularFaceColor = rgb_gray(0.04f);
    CHECK(specular_setup(&s, &p, SPECULAR_PRIMARY) != 0);
    fresnel_table t;
    CHECK_MSG(!specular_fresnel_table(&s, &t), "an artistic Fresnel was tabulated");

    case_ior gold = {{0.14, 0.43, 1.38}, {3.697, 2.455, 1.914}};
    make_lobe(&s, &gold, 0);
    CHECK(specular_fresnel_table(&s, &t));
    const float hostile[] = {NAN, INFINITY, -INFINITY, -1.0f, -1e-30f, 1.0000001f, 2.0f, 1e30f};
    for (size_t i = 0; i < sizeof hostile / sizeof hostile[0]; i++) {
        rgb F = fresnel_table_eval(&t, hostile[i]);
        CHECK_MSG(F.r >= 0 && F.r <= 1 && F.g >= 0 && F.g <= 1 && F.b >= 0 && F.b <= 1,
                  "cosine %g gives (%g %g %g)", hostile[i], F.r, F.g, F.b);
    }
}

int main(void)
{
    test_metals();
    test_box();
    test_refusals_and_hostile();
    printf("%d of %d lobes tabulated; worst difference from the reference %.3g (bound %g)\n",
           accepted, offered, worst_diff, FRESNEL_TABLE_TOL + REF_SLACK);
    return test_summary("test_fresnel_table");
}
