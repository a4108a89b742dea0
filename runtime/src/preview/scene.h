/*
 * runtime/src/preview/scene.h - the preview's world: a unit ball on a grey
 * checker ground disc, a pinhole camera framed for it, and the contact-sheet
 * layout that gives every block its own cell with the same ball and camera.
 *
 * World frame as envmap.h: +y up. The ball has radius 1 and centre (0, 1, 0),
 * so it touches the ground y = 0 at the origin; the camera looks at it from
 * +z, a little above.
 */
#ifndef MTL_PREVIEW_SCENE_H
#define MTL_PREVIEW_SCENE_H

#include <math.h>
#include <stdint.h>

#include "mtl/block.h"
#include "mtl/bsdf.h"

typedef mtl_vec3 vec3;

static inline vec3 vec3_make(float x, float y, float z) { vec3 v = {x, y, z}; return v; }
static inline vec3 vec3_add(vec3 a, vec3 b) { return vec3_make(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline vec3 vec3_sub(vec3 a, vec3 b) { return vec3_make(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline vec3 vec3_scale(vec3 a, float s) { return vec3_make(a.x * s, a.y * s, a.z * s); }
static inline float vec3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline vec3 vec3_cross(vec3 a, vec3 b)
{
    return vec3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline vec3 vec3_normalize(vec3 a)
{
    float l = sqrtf(vec3_dot(a, a));
    return l > 0 ? vec3_scale(a, 1.0f / l) : vec3_make(0, 0, 0);
}
/* a + s b */
static inline vec3 vec3_madd(vec3 a, vec3 b, float s)
{
    return vec3_make(a.x + s * b.x, a.y + s * b.y, a.z + s * b.z);
}

typedef struct ray {
    vec3 origin;
    vec3 dir; /* unit */
} ray;

/* What a ray hit. */
typedef enum hit_kind { HIT_NONE = 0, HIT_BALL = 1, HIT_GROUND = 2 } hit_kind;

typedef struct hit {
    hit_kind kind;
    float t;      /* distance along the ray */
    vec3 point;
    vec3 normal;  /* geometric normal, unit, outward (ball) or +y (ground) */
    /* Filled by scene_shading_frame only (shadow rays do not need them): */
    vec3 tangent; /* ball: d point / d azimuth about +y; ground: +x */
    float u, v;   /* ball: azimuth / 2 pi and polar angle / pi; ground: x and z */
} hit;

/* A pinhole camera: eye, and the image-plane axes at unit distance, scaled
 * by the half field of view. */
typedef struct camera {
    vec3 eye;
    vec3 forward, right, up; /* right and up already scaled by tan(half fov) */
} camera;

/* The cell layout of the image: one cell for a ball, cols x rows for a grid. */
typedef struct layout {
    uint32_t width, height;    /* the whole image */
    uint32_t cols, rows;       /* cells */
    uint32_t cell_w, cell_h;   /* pixels per cell */
    uint32_t origin_x, origin_y; /* top left of the first cell (the sheet is centred) */
    uint32_t cells_used;       /* blocks placed, <= cols * rows */
} layout;

typedef struct scene {
    layout grid;
    camera cam;
    int has_ground;
    const mtl_block *const *blocks; /* one per cell */
    uint32_t block_count;
} scene;

/* Place `cells` balls on a width x height image (cells 1: the whole image);
 * the layout with the largest square-ish cells wins. */
void scene_layout(layout *l, uint32_t width, uint32_t height, uint32_t cells);

/* The camera framed for the ball in a cell of aspect `aspect` (w / h). */
void scene_camera(camera *c, float aspect);

/* The cell of pixel (x, y) and the pixel's position inside it; -1 when the
 * pixel is in no used cell (margins and empty cells render black). */
int scene_cell_of(const layout *l, uint32_t x, uint32_t y, uint32_t *cx, uint32_t *cy);

/* The camera ray through cell pixel (cx + jx, cy + jy), jx, jy in [0, 1). */
ray scene_camera_ray(const scene *s, uint32_t cx, uint32_t cy, float jx, float jy);

/* The nearest hit of r with t in (0, tmax); kind HIT_NONE when none. */
hit scene_intersect(const scene *s, const ray *r, float tmax);

/* The nearest hit of r with the ball alone (no ground), t in (0, tmax); from
 * inside the ball, its far side. kind HIT_NONE when none. For the walk. */
hit scene_intersect_ball(const ray *r, float tmax);

/* Every crossing of the segment org + t dir, t in [0, tmax] (dir unit), with
 * the ball's surface, nearest first: fills out[0..n-1] (point, outward
 * normal, t; kind HIT_BALL) and returns n in [0, 2]. For probe rays. */
int scene_ball_segment(vec3 org, vec3 dir, float tmax, hit out[2]);

/* The ground alone (when the scene has one): 1 with *h filled (kind
 * HIT_GROUND) for a hit with t in (0, tmax), else 0. The hair scene's
 * fibres stand on it. */
int scene_intersect_ground(const scene *s, const ray *r, float tmax, hit *h);

/* Fill the tangent and surface coordinates of a hit that is to be shaded. */
void scene_shading_frame(hit *h);

/* Albedo of the ground checker at a ground hit. */
mtl_rgb scene_ground_albedo(const hit *h);

/* A ray leaving hit point h in direction `dir`, its origin nudged off the
 * surface to the side `dir` goes. */
ray scene_spawn(const hit *h, vec3 dir);

#endif /* MTL_PREVIEW_SCENE_H */
