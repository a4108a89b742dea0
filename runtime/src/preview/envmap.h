/*
 * runtime/src/preview/envmap.h - environment light for previews: an
 * equirectangular (lat-long) HDR image, a built-in procedural studio (soft
 * boxes and a horizon), or the uniform white furnace, importance-sampled by
 * luminance (piecewise-constant 2-D distribution over the lat-long pixels,
 * with the sin(theta) Jacobian).
 *
 * World frame: +y is up. A pixel (u, v) of the map, u and v in [0, 1), is the
 * direction with theta = pi v from +y and azimuth phi = 2 pi u about +y:
 * (sin theta cos phi, cos theta, -sin theta sin phi), before `rotation`.
 * An envmap is immutable after envmap_create_*: any number of threads may
 * evaluate and sample it.
 */
#ifndef MTL_ENVMAP_H
#define MTL_ENVMAP_H

#include <stdint.h>

#include "mtl/bsdf.h"
#include "mtl/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct envmap envmap;

/* From an image file read with OIIO (EXR or HDR, equirectangular, scene-linear
 * lin_rec709). Refuses unreadable, empty, non-finite or negative images with
 * a message. `rotation` turns the map about +y, in degrees. */
int envmap_create_file(const char *path, float rotation, envmap **out, mtl_error *err);
/* The built-in studio: a dim grey gradient sky, a horizon, a ground bounce and
 * two or three soft rectangular light boxes; resolution 512 x 256. */
int envmap_create_studio(envmap **out, mtl_error *err);
/* The built-in sky: a blue daylight sky, a warm sun disc of 2.5 degrees radius
 * at 35 degrees elevation (front left), dark earth below the horizon;
 * resolution 512 x 256. */
int envmap_create_sky(envmap **out, mtl_error *err);
/* A uniform environment of radiance `value` in every direction. */
int envmap_create_constant(float value, envmap **out, mtl_error *err);
void envmap_destroy(envmap **e);

/* Radiance arriving from direction w (unit, world space; the light is seen
 * looking along w): the nearest pixel, no filtering, so that radiance is
 * constant over the same cells as the pdf. A zero or non-finite w gives 0. */
mtl_rgb envmap_eval(const envmap *e, mtl_vec3 w);
/* Solid-angle pdf of envmap_sample producing w: p(u, v) / (2 pi^2 sin theta)
 * for image maps, exactly 1 / (4 pi) for the constant map (and for an image
 * that is black everywhere). 0 where the map is black and within sin theta
 * < 1e-6 of the poles. */
float envmap_pdf(const envmap *e, mtl_vec3 w);
/* Sample a direction with u in [0, 1)^2 (u1 picks the row, u0 the column;
 * values outside are clamped); returns the radiance and sets *w and *pdf
 * (solid angle). The value and pdf are exactly envmap_eval(*w) and
 * envmap_pdf(*w). In the rare case that the sample lands where envmap_pdf is
 * 0 (at a pole), *pdf is 0 and the value black: callers skip such a sample.
 * w and pdf must not be NULL. */
mtl_rgb envmap_sample(const envmap *e, float u0, float u1, mtl_vec3 *w, float *pdf);

#ifdef __cplusplus
}
#endif

#endif /* MTL_ENVMAP_H */
