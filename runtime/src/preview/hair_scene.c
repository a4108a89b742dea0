/*
 * runtime/src/preview/hair_scene.c - the ball of fibres and its BVH; see
 * hair_scene.h.
 */
#include "hair_scene.h"

#include <float.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"

/* The ball of fibres: roots on a sphere of radius ROOT_RADIUS about the ball
 * scene's ball centre (0, 1, 0), CURVES curves of SEGMENTS straight segments
 * of total length FIBRE_LENGTH, so that the tips reach about the ball scene's
 * unit radius and the camera frames both alike. FIBRE_RADIUS is about a
 * third of a pixel of a 256-pixel render (the frame is ~2.9 units high). */
#define BALL_CENTRE_Y 1.0f
#define ROOT_RADIUS 0.5f
#define CURVES 5000u
#define SEGMENTS 8u
#define FIBRE_LENGTH 0.46f
#define FIBRE_RADIUS 0.0045f
/* Growth: each segment turns by a random kink of CURL (relative to its unit
 * direction) and droops by GRAVITY times its fraction along the curve. */
#define CURL 0.35f
#define GRAVITY 0.25f
/* The fixed seed of the geometry (any value; never the render's seed). */
#define GEOMETRY_SEED 0x6861697262616c6cull
/* Segments per BVH leaf; the depth after which splits halve by count (so
 * that no tree is deeper than MIDPOINT_DEPTH + log2 of the segments), and the
 * traversal stack, deeper than any tree. */
#define LEAF_SEGMENTS 4u
#define MIDPOINT_DEPTH 32u
#define STACK_DEPTH 64
/* Rays nearly parallel to a segment (1 - cos^2 below this) miss it: they
 * could only graze its rounded end, which its neighbour covers. */
#define PARALLEL_EPSILON 1e-7f

typedef struct bvh_node {
    float lo[3], hi[3];
    uint32_t first; /* leaf: first segment index; inner: index of the right child */
    uint32_t count; /* leaf: segments (> 0); inner: 0 (the left child is the next node) */
} bvh_node;

struct hair_world {
    uint32_t segment_count;
    vec3 *a, *b;          /* segment ends, root side first */
    uint32_t *curve;      /* the curve of each segment */
    bvh_node *nodes;
    uint32_t node_count;
};

/* ------------------------------------------------------------ growing -- */

/* A uniform direction on the sphere from two numbers in [0, 1). */
static vec3 sphere_direction(float u0, float u1)
{
    float z = 1.0f - 2.0f * u0, r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    float phi = 6.28318530717959f * u1;
    return vec3_make(r * cosf(phi), z, r * sinf(phi));
}

static vec3 random_direction(pcg32 *rng)
{
    float u0 = pcg32_float(rng);
    return sphere_direction(u0, pcg32_float(rng));
}

/* One curve from a root on the root sphere: segments k of w->a, w->b. */
static void grow_curve(hair_world *w, uint32_t c, pcg32 *rng)
{
    vec3 centre = vec3_make(0, BALL_CENTRE_Y, 0);
    vec3 n = random_direction(rng);
    vec3 p = vec3_madd(centre, n, ROOT_RADIUS);
    vec3 dir = n;
    float step = FIBRE_LENGTH / (float)SEGMENTS;
    for (uint32_t k = 0; k < SEGMENTS; k++) {
        vec3 kink = random_direction(rng);
        float droop = GRAVITY * (float)(k + 1) / (float)SEGMENTS;
        dir = vec3_normalize(vec3_add(vec3_madd(dir, kink, CURL), vec3_make(0, -droop, 0)));
        vec3 q = vec3_madd(p, dir, step);
        if (q.y < FIBRE_RADIUS) q.y = FIBRE_RADIUS; /* never into the ground */
        uint32_t i = c * SEGMENTS + k;
        w->a[i] = p, w->b[i] = q, w->curve[i] = c;
        p = q;
    }
}

/* ---------------------------------------------------------------- BVH -- */

static float axis_of(vec3 v, int axis) { return axis == 0 ? v.x : axis == 1 ? v.y : v.z; }

static float centroid(const hair_world *w, uint32_t i, int axis)
{
    return 0.5f * (axis_of(w->a[i], axis) + axis_of(w->b[i], axis));
}

static void swap_segments(hair_world *w, uint32_t i, uint32_t j)
{
    vec3 t = w->a[i]; w->a[i] = w->a[j]; w->a[j] = t;
    t = w->b[i]; w->b[i] = w->b[j]; w->b[j] = t;
    uint32_t c = w->curve[i]; w->curve[i] = w->curve[j]; w->curve[j] = c;
}

/* Bounds of segments [first, first + count), widened by the fibre radius. */
static void bound_segments(const hair_world *w, uint32_t first, uint32_t count, bvh_node *n)
{
    for (int k = 0; k < 3; k++) n->lo[k] = FLT_MAX, n->hi[k] = -FLT_MAX;
    for (uint32_t i = first; i < first + count; i++)
        for (int k = 0; k < 3; k++) {
            float lo = fminf(axis_of(w->a[i], k), axis_of(w->b[i], k)) - FIBRE_RADIUS;
            float hi = fmaxf(axis_of(w->a[i], k), axis_of(w->b[i], k)) + FIBRE_RADIUS;
            n->lo[k] = fminf(n->lo[k], lo), n->hi[k] = fmaxf(n->hi[k], hi);
        }
}

/* Split [first, first + count) at the middle of its centroids' widest axis;
 * half by count when every centroid falls on one side. Returns the split. */
static uint32_t partition(hair_world *w, uint32_t first, uint32_t count, uint32_t depth)
{
    if (depth >= MIDPOINT_DEPTH) return first + count / 2;
    float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (uint32_t i = first; i < first + count; i++)
        for (int k = 0; k < 3; k++)
            lo[k] = fminf(lo[k], centroid(w, i, k)), hi[k] = fmaxf(hi[k], centroid(w, i, k));
    int axis = 0;
    for (int k = 1; k < 3; k++)
        if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
    float mid = 0.5f * (lo[axis] + hi[axis]);
    uint32_t split = first;
    for (uint32_t i = first; i < first + count; i++)
        if (centroid(w, i, axis) < mid) swap_segments(w, i, split++);
    if (split == first || split == first + count) split = first + count / 2;
    return split;
}

/* Build the subtree of [first, first + count) at node index *next. */
static void build(hair_world *w, uint32_t first, uint32_t count, uint32_t depth, uint32_t *next)
{
    bvh_node *n = &w->nodes[(*next)++];
    bound_segments(w, first, count, n);
    if (count <= LEAF_SEGMENTS) {
        n->first = first, n->count = count;
        return;
    }
    uint32_t split = partition(w, first, count, depth);
    n->count = 0;
    build(w, first, split - first, depth + 1, next);
    n->first = *next;
    build(w, split, first + count - split, depth + 1, next);
}

int hair_world_create(hair_world **out, mtl_error *err)
{
    *out = NULL;
    hair_world *w = calloc(1, sizeof *w);
    uint32_t n = CURVES * SEGMENTS;
    if (w) {
        w->segment_count = n;
        w->a = malloc(n * sizeof *w->a);
        w->b = malloc(n * sizeof *w->b);
        w->curve = malloc(n * sizeof *w->curve);
        w->nodes = malloc(2 * n * sizeof *w->nodes); /* a binary tree of n leaves at most */
    }
    if (!w || !w->a || !w->b || !w->curve || !w->nodes) {
        hair_world_destroy(&w);
        return mtl_error_set(err, "preview: out of memory for the ball of fibres");
    }
    pcg32 rng;
    pcg32_seed_pixel(&rng, GEOMETRY_SEED, 0);
    for (uint32_t c = 0; c < CURVES; c++) grow_curve(w, c, &rng);
    build(w, 0, n, 0, &w->node_count);
    *out = w;
    return 0;
}

void hair_world_destroy(hair_world **w)
{
    if (!w || !*w) return;
    free((*w)->a), free((*w)->b), free((*w)->curve), free((*w)->nodes);
    free(*w);
    *w = NULL;
}

uint32_t hair_world_curves(const hair_world *w) { return w ? CURVES : 0; }
uint32_t hair_world_segments(const hair_world *w) { return w ? w->segment_count : 0; }

/* ----------------------------------------------------------- tracing -- */

/* Slab test of a node against the ray (inv: 1 / dir per axis) in (0, tmax):
 * the entry distance, or -1 for a miss. */
static float hit_box(const bvh_node *n, vec3 o, const float inv[3], float tmax)
{
    float t0 = 0.0f, t1 = tmax;
    for (int k = 0; k < 3; k++) {
        float ta = (n->lo[k] - axis_of(o, k)) * inv[k], tb = (n->hi[k] - axis_of(o, k)) * inv[k];
        if (ta > tb) { float s = ta; ta = tb; tb = s; }
        t0 = ta > t0 ? ta : t0;
        t1 = tb < t1 ? tb : t1;
        if (t0 > t1) return -1.0f;
    }
    return t0;
}

/* The ray against segment i as a ray-facing ribbon of radius FIBRE_RADIUS:
 * the closest approach of the ray to the axis (the segment point clamped to
 * the ends), a hit when it is nearer than the radius and in (0, tmax). */
static int hit_segment(const hair_world *w, uint32_t i, const ray *r, float tmax, hair_hit *out)
{
    vec3 axis = vec3_sub(w->b[i], w->a[i]);
    float len = sqrtf(vec3_dot(axis, axis));
    if (!(len > 0)) return 0;
    vec3 T = vec3_scale(axis, 1.0f / len), w0 = vec3_sub(r->origin, w->a[i]);
    float b = vec3_dot(r->dir, T), d = vec3_dot(r->dir, w0), e = vec3_dot(T, w0);
    float denom = 1.0f - b * b;
    if (denom < PARALLEL_EPSILON) return 0;
    float s = (e - b * d) / denom;
    float t;
    if (s < 0 || s > len) {
        s = s < 0 ? 0 : len;
        t = vec3_dot(vec3_sub(vec3_madd(w->a[i], T, s), r->origin), r->dir);
    } else {
        t = (b * e - d) / denom;
    }
    if (!(t > 0 && t < tmax)) return 0;
    vec3 on_ray = vec3_madd(r->origin, r->dir, t);
    vec3 offset = vec3_sub(on_ray, vec3_madd(w->a[i], T, s));
    if (!(vec3_dot(offset, offset) < FIBRE_RADIUS * FIBRE_RADIUS)) return 0;
    /* The frame's y axis: z is wo = -dir across the fibre, y = z x T (see
     * hair_integrator's fibre_frame); h is the offset along it. */
    vec3 side = vec3_normalize(vec3_cross(vec3_scale(r->dir, -1.0f), T));
    float h = vec3_dot(offset, side) / FIBRE_RADIUS;
    out->t = t;
    out->point = on_ray;
    out->tangent = T;
    out->h = h < -1 ? -1 : (h > 1 ? 1 : h);
    out->curve = w->curve[i];
    out->segment = i;
    return 1;
}

/* Front-to-back traversal: the nearer child first, the farther one on the
 * stack with its entry distance, skipped once a nearer hit is known. With
 * `any` the first hit ends it. */
static int traverse(const hair_world *w, const ray *r, float tmax, uint32_t ignore, int any,
                    hair_hit *out)
{
    float inv[3] = {1.0f / r->dir.x, 1.0f / r->dir.y, 1.0f / r->dir.z};
    uint32_t stack[STACK_DEPTH];
    float entry[STACK_DEPTH];
    uint32_t top = 0, node = 0;
    int found = 0;
    if (hit_box(&w->nodes[0], r->origin, inv, tmax) < 0) return 0;
    for (;;) {
        const bvh_node *n = &w->nodes[node];
        if (n->count) {
            for (uint32_t i = n->first; i < n->first + n->count; i++)
                if (w->curve[i] != ignore && hit_segment(w, i, r, tmax, out)) {
                    tmax = out->t, found = 1;
                    if (any) return 1;
                }
        } else {
            uint32_t left = node + 1, right = n->first;
            float tl = hit_box(&w->nodes[left], r->origin, inv, tmax);
            float tr = hit_box(&w->nodes[right], r->origin, inv, tmax);
            if (tl >= 0 && tr >= 0) {
                uint32_t near = tl <= tr ? left : right, far = tl <= tr ? right : left;
                stack[top] = far, entry[top++] = tl <= tr ? tr : tl; /* depth < STACK_DEPTH */
                node = near;
                continue;
            }
            if (tl >= 0 || tr >= 0) {
                node = tl >= 0 ? left : right;
                continue;
            }
        }
        for (;;) {
            if (top == 0) return found;
            node = stack[--top];
            if (entry[top] < tmax) break;
        }
    }
}

int hair_world_intersect(const hair_world *w, const ray *r, float tmax, uint32_t ignore,
                         hair_hit *out)
{
    return traverse(w, r, tmax, ignore, 0, out);
}

int hair_world_occluded(const hair_world *w, const ray *r, float tmax, uint32_t ignore)
{
    hair_hit scratch;
    return traverse(w, r, tmax, ignore, 1, &scratch);
}

int hair_world_intersect_all(const hair_world *w, const ray *r, float tmax, uint32_t ignore,
                             hair_hit *out)
{
    int found = 0;
    for (uint32_t i = 0; i < w->segment_count; i++)
        if (w->curve[i] != ignore && hit_segment(w, i, r, tmax, out)) tmax = out->t, found = 1;
    return found;
}
