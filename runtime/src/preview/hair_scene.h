/*
 * runtime/src/preview/hair_scene.h - the hair preview's world: a ball of
 * procedural fibres (curves grown from a sphere, each a chain of straight
 * segments) with a bounding volume hierarchy over the segments, on the ball
 * scene's ground and seen by its camera (scene.h).
 *
 * A fibre segment is intersected as a ribbon of its width that faces the ray
 * (as pbrt-v4's flat curves do, sec. 6.7): the ray hits it where its closest
 * approach to the segment's axis is within the fibre radius, and the offset
 * across the fibre, h in [-1, 1], is that signed distance over the radius.
 * The segment's ends are rounded (the closest point is clamped to the
 * segment), so consecutive segments join without gaps.
 *
 * The geometry is made from a fixed seed: every render, seed and thread count
 * sees the same fibres. A hair_world is immutable once made; any number of
 * threads may intersect it.
 */
#ifndef MTL_PREVIEW_HAIR_SCENE_H
#define MTL_PREVIEW_HAIR_SCENE_H

#include <stdint.h>

#include "mtl/error.h"
#include "scene.h"

/* No curve: a ray that ignores none. */
#define HAIR_NO_CURVE UINT32_MAX

typedef struct hair_world hair_world;

/* A fibre hit. */
typedef struct hair_hit {
    float t;        /* distance along the ray (its closest approach to the axis) */
    vec3 point;     /* the ray's point at t */
    vec3 tangent;   /* unit segment direction, root to tip: the fibre frame's +x */
    float h;        /* offset across the fibre as seen along the ray, [-1, 1] */
    uint32_t curve; /* the curve hit */
    uint32_t segment; /* the segment hit (an index of the world's own order) */
} hair_hit;

/* The ball of fibres: curve_count curves of segments_per_curve segments each,
 * grown from a sphere around the ball scene's ball centre. Returns 0, or -1
 * with a message when out of memory. */
int hair_world_create(hair_world **out, mtl_error *err);
void hair_world_destroy(hair_world **w);

/* Number of curves and of segments. */
uint32_t hair_world_curves(const hair_world *w);
uint32_t hair_world_segments(const hair_world *w);

/* The nearest fibre hit of r with t in (0, tmax), skipping curve `ignore`
 * (HAIR_NO_CURVE: none; a ray leaving a fibre ignores that fibre). Returns 1
 * with *out filled, or 0. */
int hair_world_intersect(const hair_world *w, const ray *r, float tmax, uint32_t ignore,
                         hair_hit *out);

/* Whether any fibre but `ignore` crosses r with t in (0, tmax) (a shadow ray
 * of opaque fibres: the first hit found ends the search). */
int hair_world_occluded(const hair_world *w, const ray *r, float tmax, uint32_t ignore);

/* hair_world_intersect without the BVH: every segment tested, in order (the
 * reference the BVH is tested against; slow). */
int hair_world_intersect_all(const hair_world *w, const ray *r, float tmax, uint32_t ignore,
                             hair_hit *out);

#endif /* MTL_PREVIEW_HAIR_SCENE_H */
