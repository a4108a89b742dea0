/*
 * tests/hair/test_hair_groom.c - the multiple-scattering colour inversion of
 * hairColorSource volume (mtl_hair_sigma_a_from_color, fitted by
 * tools/hair/mtl_hair_groom fit) checked against a fresh render of
 * the groom it was fitted to: the preview's ball of fibres in the white
 * furnace, through the preview's own integrator (tools/hair/groom.c). For
 * requested colours at two azimuthal roughnesses, the perceived colour
 * (groom.h: the mean radiance of the camera paths whose first event is on a
 * fibre) must match the request within the fit's stated error
 * (GROOM_FIT_TOL, docs/hair.md) plus four standard errors of this run. The
 * image size, sample count and seeds differ from the fit's.
 */
#include <stdio.h>

#include "groom.h"
#include "hair_test.h"

/* The committed fit's stated error (docs/hair.md, the `mtl_hair_groom fit`
 * run that produced the coefficients): at most 0.0042 over its 108 points,
 * plus the error of interpolating between its curves in beta_n (0.0055 at
 * twice the grid's spacing; linear interpolation's error goes with the
 * square of the spacing, so about 0.0014 at the grid's), rounded up. */
#define GROOM_FIT_TOL 0.006

int main(void)
{
    stat_tally t = {0, 0, 0};
    double t0 = stat_seconds();
    /* a roughness of the fit's grid and two between its curves */
    const float betas[] = {0.3f, 0.85f, 0.55f};
    const mtl_rgb asks[] = {{0.8f, 0.6f, 0.34f}, {0.3f, 0.17f, 0.09f}, {0.55f, 0.17f, 0.07f}};
    groom_setup g = {GROOM_FURNACE, 40, (uint32_t)stat_count(128, 8), 8, 64, 9001, 2, 0};
    for (int b = 0; b < 3; b++) {
        mtl_hair_params p;
        mtl_hair_params_default(&p);
        p.color_source = MTL_HAIR_COLOR_VOLUME;
        p.roughness_azimuthal = betas[b];
        p.color = asks[b];
        double c[3], e[3];
        mtl_error err = {{0}};
        g.seed = 9001 + 100 * (uint64_t)b;
        if (groom_perceived_colour(&p, &g, c, e, &err) != 0) {
            stat_report(&t, 0, "groom colour: %s", err.message);
            continue;
        }
        const double want[3] = {asks[b].r, asks[b].g, asks[b].b};
        double worst;
        int pass = ht_colour_within(c, e, asks[b], GROOM_FIT_TOL, &worst);
        stat_report(&t, pass, "groom colour beta_n=%.2f (furnace, %ux%u, %u spp in %u batches): "
                    "asked %.3f %.3f %.3f, obtained %.4f %.4f %.4f (+- %.4f %.4f %.4f); max "
                    "|diff| %.4f, tol %.3f + 4 sigma", betas[b], g.size, g.size, g.spp,
                    g.batches, want[0], want[1], want[2], c[0], c[1], c[2], e[0], e[1], e[2],
                    worst, GROOM_FIT_TOL);
    }
    return stat_finish(&t, "test_hair_groom", t0);
}
