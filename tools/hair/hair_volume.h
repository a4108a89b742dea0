/*
 * tools/hair/hair_volume.h - the hair volume that the project's multiple-
 * scattering colour inversion is fitted to (docs/hair.md, "Volume colour"):
 * a semi-infinite slab z < 0 filled with isotropically oriented fibres, lit by
 * a uniform white sky above and seen along the slab normal. Its reflectance
 * per channel is the groom's perceived colour.
 *
 * The walk: exponential free flights of unit mean (the slab is semi-infinite
 * and homogeneous, so the scale does not matter); at each collision a fibre
 * orientation T is drawn with density proportional to its cross-section
 * |sin(d, T)| for the ray direction d, an offset h uniform in [-1, 1], and the
 * new direction from mtl_hair_sample with wo = -d in that fibre's frame; the
 * path weight is multiplied by value / pdf; the path ends when it leaves
 * through z = 0 (scoring its weight) or by Russian roulette.
 */
#ifndef MTL_HAIR_VOLUME_H
#define MTL_HAIR_VOLUME_H

#include <stdint.h>

#include "mtl/hair.h"

/* The volume's reflectance for fibres `p` (its colour source as given):
 * `paths` walks seeded by `seed`. out[c] the mean, err[c] its standard error;
 * *events gets the mean collision count per path (NULL: not wanted). */
void hair_volume_reflectance(const mtl_hair_params *p, long paths, uint64_t seed, double out[3],
                             double err[3], double *events);

#endif /* MTL_HAIR_VOLUME_H */
