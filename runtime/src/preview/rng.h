/*
 * runtime/src/preview/rng.h - the preview's random numbers: PCG32 (O'Neill
 * 2014, "PCG: A Family of Simple Fast Space-Efficient Statistically Good
 * Algorithms for Random Number Generation", pcg32_random_r / pcg32_srandom_r)
 * with one stream per pixel, seeded through SplitMix64 (Steele, Lea and Flood
 * 2014) from (seed, pixel index).
 *
 * A pixel's samples are drawn in order from its own generator, so sample s of
 * pixel p depends only on (seed, p, s): never on tiles or threads.
 */
#ifndef MTL_PREVIEW_RNG_H
#define MTL_PREVIEW_RNG_H

#include <stdint.h>

typedef struct pcg32 {
    uint64_t state;
    uint64_t inc; /* stream selector; always odd */
} pcg32;

/* SplitMix64's finaliser: a bijective 64-bit mix. */
static inline uint64_t splitmix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

static inline uint32_t pcg32_next(pcg32 *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ull + r->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

/* The generator of pixel `pixel` for `seed`: state and stream both hashed
 * from the pair, so neighbouring pixels get unrelated streams. */
static inline void pcg32_seed_pixel(pcg32 *r, uint64_t seed, uint64_t pixel)
{
    uint64_t h = splitmix64(seed ^ splitmix64(pixel));
    r->state = 0;
    r->inc = (splitmix64(h) << 1u) | 1u;
    (void)pcg32_next(r);
    r->state += h;
    (void)pcg32_next(r);
}

/* A float in [0, 1): the top 24 bits, so 1 - 2^-24 is the largest value. */
static inline float pcg32_float(pcg32 *r)
{
    return (float)(pcg32_next(r) >> 8) * 0x1p-24f;
}

#endif /* MTL_PREVIEW_RNG_H */
