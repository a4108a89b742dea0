/*
 * tools/hair/groom.h - the perceived colour of the preview's groom (the ball
 * of fibres of runtime/src/preview/hair_scene.c), measured with the preview's
 * own hair estimator (runtime/src/preview/integrator.c) and camera.
 *
 * Definition (docs/hair.md, "Perceived colour"): render the hair scene
 * (camera and framing of `mtl preview --scene hair`, square image) and take
 * the mean radiance of the camera paths whose first scattering event is on a
 * fibre: sum over pixels of pixel_result.fibre / sum of pixel_result.coverage.
 * Under the white furnace (radiance 1, no ground) that is the groom's perceived
 * colour. Under any other light it is divided by the same mean for a white
 * groom (sigma_a = 0, every other parameter equal) under that light: 1 for a
 * white groom by construction, and equal to the furnace definition there
 * (a white groom reflects 1 in the furnace).
 *
 * The render is split into `batches` images of spp / batches samples with
 * seeds seed, seed + 1, ...: independent estimates whose spread gives the
 * standard error.
 */
#ifndef MTL_TOOLS_HAIR_GROOM_H
#define MTL_TOOLS_HAIR_GROOM_H

#include <stdint.h>

#include "mtl/error.h"
#include "mtl/hair.h"

/* The light of a measurement, as the preview's environments. */
typedef enum groom_light {
    GROOM_FURNACE = 0, /* constant 1, no ground (row d of the Figure 14 grid) */
    GROOM_STUDIO = 1,  /* the built-in studio and its ground (row e) */
    GROOM_SKY = 2      /* the built-in sky and sun and the ground (row f) */
} groom_light;

/* How a measurement is rendered. */
typedef struct groom_setup {
    groom_light light;
    uint32_t size;     /* image width and height, pixels (the fibre width does not depend
                          on it: the geometry is in world units) */
    uint32_t spp;      /* samples per pixel in all, split over the batches */
    uint32_t batches;  /* independent images (at least 2) */
    uint32_t max_depth; /* path depth (the grid uses 64) */
    uint64_t seed;     /* seed of the first batch */
    uint32_t threads;  /* worker threads (1 or more) */
    double disc;       /* 0: every pixel; else only the pixels within a centred disc of
                          this diameter as a fraction of the image (the grid's centre
                          disc is 0.2) */
} groom_setup;

/* The mean fibre radiance (not divided by a white groom's) of fibres `p`,
 * whose colour source is resolved as the preview does (fibre colour, melanin,
 * volume colour or absorption). out[c] the mean, err[c] its standard error;
 * *coverage (NULL: not wanted) the mean fibre coverage of the image. Returns
 * 0, or -1 with a message. */
int groom_fibre_radiance(const mtl_hair_params *p, const groom_setup *g, double out[3],
                         double err[3], double *coverage, mtl_error *e);

/* The perceived colour as defined above: groom_fibre_radiance, divided (for
 * a light other than the furnace) by that of the same fibres with sigma_a 0.
 * The error includes both renders' standard errors. */
int groom_perceived_colour(const mtl_hair_params *p, const groom_setup *g, double out[3],
                           double err[3], mtl_error *e);

#endif /* MTL_TOOLS_HAIR_GROOM_H */
