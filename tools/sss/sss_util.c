/*
 * tools/sss/sss_util.c - random numbers, the flat medium and slab estimators
 * of mtl_sss.
 */
#include <math.h>
#include <time.h>

#include "sss_tool.h"

void sss_rng_seed(sss_rng *r, uint64_t seed, uint64_t stream)
{
    r->state = 0;
    r->inc = (stream << 1u) | 1u;
    (void)sss_rng_float(r);
    r->state += seed;
    (void)sss_rng_float(r);
}

static uint32_t rng_u32(sss_rng *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ULL + r->inc;
    uint32_t xs = (uint32_t)(((old >> 18u) ^ old) >> 27u), rot = (uint32_t)(old >> 59u);
    return (xs >> rot) | (xs << ((-rot) & 31));
}

float sss_rng_float(void *rng) { return (float)(rng_u32(rng) >> 8) * 0x1p-24f; }

int sss_plane_intersect(void *user, mtl_vec3 org, mtl_vec3 dir, float tmax, float *t, mtl_vec3 *n)
{
    (void)user;
    if (!(dir.z > 0))
        return 0;
    float th = org.z < 0 ? -org.z / dir.z : 0;
    if (!(th < tmax))
        return 0;
    *t = th;
    n->x = 0, n->y = 0, n->z = 1;
    return 1;
}

void sss_slab_albedo(const mtl_bssrdf *b, long n, uint64_t seed, double *mean, double *se)
{
    sss_rng rng;
    sss_rng_seed(&rng, seed, 7);
    mtl_bssrdf_walk_ops ops = {sss_plane_intersect, sss_rng_float, &rng, 0};
    mtl_vec3 up = {0, 0, 1}, o = {0, 0, 0};
    double s = 0, s2 = 0;
    for (long i = 0; i < n; i++) {
        mtl_vec3 w = mtl_bssrdf_entry_direction(up, sss_rng_float(&rng), sss_rng_float(&rng));
        mtl_bssrdf_walk_result res;
        if (mtl_bssrdf_walk(b, &ops, o, w, &res)) {
            s += res.weight.r;
            s2 += (double)res.weight.r * res.weight.r;
        }
    }
    *mean = s / n;
    *se = sqrt(fmax(0, s2 / n - *mean * *mean) / (n > 1 ? n - 1 : 1));
}

double sss_cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
