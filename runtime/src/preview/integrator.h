/*
 * runtime/src/preview/integrator.h - the preview's unidirectional path
 * tracer: one pixel at a time, from its own random stream.
 *
 * Per scattering event: environment light sampling and BSDF sampling,
 * combined with the power heuristic (Veach 1997, sec. 9.2.4, beta = 2); a
 * delta (MTL_BSDF_SPECULAR) sample takes no part in MIS and the light it finds
 * counts in full. Russian roulette after the third event, with survival
 * probability the throughput's luminance clamped to [RR_MIN, RR_MAX].
 * Subsurface: at a ball hit with a subsurface lobe, the BSSRDF event
 * (bssrdf_event.h: probe rays or the random walk, then the exit lit as a
 * Lambertian) is taken with its probability, else the BSDF without the
 * BSSRDF's share; a hit whose subsurface is all Lambert at its footprint is
 * shaded by the BSDF alone, exactly as without subsurface.
 * Presence (cut-out): a ball hit is skipped with probability 1 - presence
 * (the ray goes on, the depth does not count it); shadow rays multiply by
 * 1 - presence instead.
 */
#ifndef MTL_PREVIEW_INTEGRATOR_H
#define MTL_PREVIEW_INTEGRATOR_H

#include <signal.h>
#include <stdint.h>

#include "envmap.h"
#include "hair_scene.h"
#include "mtl/bssrdf.h"
#include "mtl/hair.h"
#include "mtl/preview.h"
#include "scene.h"

typedef struct integrator {
    const scene *world;
    const envmap *env;
    uint32_t spp;
    uint32_t max_depth;
    uint64_t seed;
    int want_aovs; /* non-zero: fill pixel_result.lobe */
    mtl_bsdf_options bsdf; /* the ball's BSDF options (mtl_preview_options.bsdf) */
    const mtl_bsdf_options *block_bsdf; /* per block (world->blocks order): bsdf with the
                                           block's own texture sampler */
    const mtl_bsdf *prepared; /* per block (world->blocks order): its BSDF set up once
                                 with these options, copied at every hit
                                 (mtl_bsdf_setup_from); NULL: set up at each hit */
    const mtl_bssrdf *bssrdf; /* per block (world->blocks order): its subsurface lobe's
                                 BSSRDF set up at footprint 0 (mtl_bssrdf_setup_from at
                                 each hit; blocks with a pattern program set up there) */
    mtl_preview_subsurface subsurface; /* how the subsurface lobe is traced */
    float pixel_spread; /* width of a pixel's ray cone per unit distance from the camera
                           (the uv footprint of pattern programs); 0: point samples */
    volatile sig_atomic_t *cancel; /* non-NULL: a pixel stops early once it is set (the
                                      render is then thrown away) */
    /* The hair scene (mtl/preview.h, MTL_PREVIEW_SCENE_HAIR): when `hair` is not
     * NULL, every pixel sees the ball of fibres instead of world's ball. */
    const hair_world *hair;
    const mtl_hair_params *hair_params; /* the fibre, its absorption resolved
                                           (MTL_HAIR_COLOR_ABSORPTION) */
    float hair_presence;                /* the block's presence: cut-out of every fibre */
    int hair_unshadowed;                /* non-zero: rays after the camera's see no fibre
                                           and no ground (light reaches every fibre) */
} integrator;

/* The hair scene's estimator, per scattering event on a fibre: one
 * environment sample and one mtl_hair_sample, combined with the power
 * heuristic, the fibre frame +x along the segment's tangent and +z toward wo
 * across it, the offset h from the hit (hair_scene.h); no cosine (the fibre
 * scattering function S includes it, mtl/hair.h). The ground is the ball
 * scene's checker Lambert; presence is a cut-out, as for the ball. */

/* One pixel's estimate. */
typedef struct pixel_result {
    mtl_rgb mean;     /* mean radiance of the spp paths */
    mtl_rgb variance; /* variance of that mean: sample variance / spp (0 when spp is 1) */
    mtl_rgb lobe[MTL_LOBE_REAL_COUNT]; /* per-lobe AOVs (mtl/preview.h); only with want_aovs */
    float coverage;   /* fraction of the spp camera paths whose first scattering event is on
                         a ball, [0, 1] (the mask AOVs, mtl/preview.h) */
    uint32_t invalid; /* paths whose radiance was not finite and >= 0 (counted as 0) */
    mtl_rgb fibre;    /* hair scene only: the sum of the radiance of the valid paths whose
                         first scattering event is on a fibre, over spp (0 elsewhere): with
                         coverage, the mean radiance of the fibres the pixel sees is
                         fibre / coverage (tools/hair/groom.c, docs/hair.md) */
} pixel_result;

/* Trace every sample of pixel (x, y) of the image. Pixels in no cell of the
 * layout are black. Every CANCEL_CHECK_SAMPLES samples the cancel flag is
 * read, so that even a pixel of a million samples stops within moments.
 * Reads only shared immutable data: any number of threads may call it at once. */
void integrator_pixel(const integrator *it, uint32_t x, uint32_t y, pixel_result *out);

#endif /* MTL_PREVIEW_INTEGRATOR_H */
