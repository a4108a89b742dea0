/*
 * tests/runtime/lobe_test.h - what the lobe tests share: a deterministic
 * xorshift64* generator (Vigna 2016) and directions from (mu, phi).
 * Define LOBE_TEST_SEED before including to start from another state.
 */
#ifndef MTL_LOBE_TEST_H
#define MTL_LOBE_TEST_H

#include <math.h>
#include <stdint.h>

#include "lobe.h"

#ifndef LOBE_TEST_SEED
#define LOBE_TEST_SEED 0x9e3779b97f4a7c15ull
#endif

#define PI_D 3.14159265358979323846

static uint64_t rng_state = LOBE_TEST_SEED;

/* xorshift64* in [0, 1), 53 bits. */
static inline double rnd(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}

/* rnd() as a float, kept below 1 after rounding. */
static inline float rndf(void)
{
    float u = (float)rnd();
    return u < 1.0f ? u : 0.99999994f;
}

/* The unit direction with cosine mu to +z and azimuth phi. */
static inline vec3 dir_at(double mu, double phi)
{
    double s = sqrt(fmax(0.0, 1 - mu * mu));
    return v3((float)(s * cos(phi)), (float)(s * sin(phi)), (float)mu);
}

#endif /* MTL_LOBE_TEST_H */
