/*
 * tests/hair/test_hair_volume.c - the slab's multiple-scattering colour
 * inversion (mtl_hair_sigma_a_from_slab_color, fitted by
 * tools/hair/mtl_hair_fit) checked
 * against a fresh simulation of the volume it was fitted to
 * (tools/hair/hair_volume.c: a semi-infinite slab of random fibres under a
 * white sky, seen along its normal): for requested groom colours at two
 * azimuthal roughnesses, the simulated perceived colour must match the
 * request within the fit's stated error (VOLUME_FIT_TOL, docs/hair.md) plus
 * four standard errors of this run. Seeds differ from the fit's.
 */
#include <stdio.h>

#include "hair_test.h"
#include "hair_volume.h"

/* Largest colour error of the committed fit over its points (docs/hair.md,
 * the mtl_hair_fit run that produced the coefficients: 0.0085), rounded up. */
#define VOLUME_FIT_TOL 0.01

int main(void)
{
    stat_tally t = {0, 0, 0};
    double t0 = stat_seconds();
    const float betas[] = {0.3f, 0.8f};
    const mtl_rgb asks[] = {{0.75f, 0.45f, 0.2f}, {0.3f, 0.12f, 0.06f}};
    long paths = stat_count(6000, 1000);
    for (int b = 0; b < 2; b++) {
        mtl_hair_params p;
        mtl_hair_params_default(&p);
        p.color_source = MTL_HAIR_COLOR_ABSORPTION;
        p.roughness_azimuthal = betas[b];
        p.sigma_a = mtl_hair_sigma_a_from_slab_color(asks[b], betas[b]);
        double c[3], e[3], ev;
        hair_volume_reflectance(&p, paths, 4242 + (uint64_t)b, c, e, &ev);
        const double want[3] = {asks[b].r, asks[b].g, asks[b].b};
        double worst;
        int pass = ht_colour_within(c, e, asks[b], VOLUME_FIT_TOL, &worst);
        stat_report(&t, pass, "slab colour beta_n=%.1f: asked %.3f %.3f %.3f, simulated %.4f "
                    "%.4f %.4f (+- %.4f %.4f %.4f, %ld paths, %.0f collisions a path); max "
                    "|diff| %.4f, tol %.3f + 4 sigma", betas[b], want[0], want[1], want[2],
                    c[0], c[1], c[2], e[0], e[1], e[2], paths, ev, worst, VOLUME_FIT_TOL);
    }
    return stat_finish(&t, "test_hair_volume", t0);
}
