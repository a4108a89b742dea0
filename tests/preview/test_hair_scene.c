/*
 * test_hair_scene.c - the hair preview's ball of fibres (hair_scene.h): the
 * BVH finds the same nearest fibre as testing every segment, for camera-like
 * rays and rays from inside the ball; the any-hit query agrees; a hit's h is
 * in [-1, 1] and its tangent a unit vector; the ball is dense enough that
 * most rays through its middle hit a fibre; the geometry is the same every
 * time it is made.
 */
#include <math.h>
#include <stdio.h>

#include "hair_scene.h"
#include "harness.h"
#include "rng.h"

#define RAYS 3000

static vec3 uniform_dir(pcg32 *r)
{
    float z = 1 - 2 * pcg32_float(r), phi = 6.2831853f * pcg32_float(r);
    float s = sqrtf(fmaxf(0, 1 - z * z));
    return vec3_make(s * cosf(phi), z, s * sinf(phi));
}

/* Rays from a sphere of radius 3 around the ball toward points inside it,
 * and rays from points inside it in any direction. */
static ray test_ray(pcg32 *r, int k)
{
    vec3 centre = vec3_make(0, 1, 0);
    if (k % 2 == 0) {
        vec3 from = vec3_madd(centre, uniform_dir(r), 3.0f);
        vec3 to = vec3_madd(centre, uniform_dir(r), 0.9f * pcg32_float(r));
        ray out = {from, vec3_normalize(vec3_sub(to, from))};
        return out;
    }
    ray out = {vec3_madd(centre, uniform_dir(r), pcg32_float(r)), uniform_dir(r)};
    return out;
}

static void test_bvh_matches_brute_force(const hair_world *w)
{
    pcg32 rng;
    pcg32_seed_pixel(&rng, 11, 0);
    int hits = 0, through_middle = 0, middle = 0, mismatches = 0, joints = 0;
    for (int k = 0; k < RAYS; k++) {
        ray r = test_ray(&rng, k);
        uint32_t ignore = k % 3 == 0 ? (uint32_t)k : HAIR_NO_CURVE;
        hair_hit a, b;
        int ha = hair_world_intersect(w, &r, 1e30f, ignore, &a);
        int hb = hair_world_intersect_all(w, &r, 1e30f, ignore, &b);
        /* Where two segments of a curve meet, their rounded ends can give the
         * same t: either is the nearest hit. */
        int same = ha == hb && (!ha || (a.curve == b.curve && a.t == b.t &&
                                        (a.segment != b.segment || a.h == b.h)));
        joints += ha && hb && a.segment != b.segment;
        if (!same && mismatches++ < 5)
            printf("ray %d: bvh %d (t %g curve %u), brute force %d (t %g curve %u)\n", k, ha,
                   ha ? a.t : 0, ha ? a.curve : 0, hb, hb ? b.t : 0, hb ? b.curve : 0);
        CHECK_EQ_INT(hair_world_occluded(w, &r, 1e30f, ignore), hb);
        if (ha) {
            hits++;
            CHECK(a.h >= -1 && a.h <= 1 && isfinite(a.t) && a.t > 0);
            CHECK(fabsf(vec3_dot(a.tangent, a.tangent) - 1) < 1e-5f);
            CHECK(a.curve != ignore && a.curve < hair_world_curves(w));
        }
        /* A camera ray aimed within 0.4 of the centre crosses the ball's middle. */
        if (k % 2 == 0) {
            vec3 oc = vec3_sub(vec3_make(0, 1, 0), r.origin);
            float along = vec3_dot(oc, r.dir);
            vec3 miss = vec3_madd(oc, r.dir, -along);
            if (vec3_dot(miss, miss) < 0.16f) middle++, through_middle += ha;
        }
    }
    printf("%d of %d rays hit a fibre; %d of %d through the middle; %d mismatches; %d ties "
           "at a joint\n", hits, RAYS, through_middle, middle, mismatches, joints);
    CHECK_EQ_INT(mismatches, 0);
    CHECK(middle > 100);
    CHECK_MSG(through_middle >= 0.9 * middle, "only %d of %d rays through the middle hit",
              through_middle, middle);
}

static void test_repeatable(const hair_world *w)
{
    hair_world *again = NULL;
    mtl_error err = {{0}};
    CHECK_EQ_INT(hair_world_create(&again, &err), 0);
    if (!again) return;
    CHECK_EQ_INT(hair_world_segments(again), hair_world_segments(w));
    pcg32 rng;
    pcg32_seed_pixel(&rng, 12, 0);
    for (int k = 0; k < 200; k++) {
        ray r = test_ray(&rng, k);
        hair_hit a, b;
        int ha = hair_world_intersect(w, &r, 1e30f, HAIR_NO_CURVE, &a);
        int hb = hair_world_intersect(again, &r, 1e30f, HAIR_NO_CURVE, &b);
        CHECK(ha == hb && (!ha || (a.t == b.t && a.curve == b.curve)));
    }
    hair_world_destroy(&again);
    CHECK(again == NULL);
}

int main(void)
{
    hair_world *w = NULL;
    mtl_error err = {{0}};
    CHECK_EQ_INT(hair_world_create(&w, &err), 0);
    if (!w) return test_summary("test_hair_scene");
    printf("%u curves, %u segments\n", hair_world_curves(w), hair_world_segments(w));
    test_bvh_matches_brute_force(w);
    test_repeatable(w);
    hair_world_destroy(&w);
    return test_summary("test_hair_scene");
}
