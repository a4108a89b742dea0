/*
 * tools/sss/sss_tool.h - mtl_sss, the subsurface tool: the walk's albedo
 * inversion table (sss_table.c) and the model cost/error chart (sss_chart.c).
 * Shared here: a small random number generator, the flat semi-infinite medium
 * the walks run in (z < 0, surface z = 0), and slab estimators.
 */
#ifndef MTL_SSS_TOOL_H
#define MTL_SSS_TOOL_H

#include <stdint.h>

#include "mtl/bssrdf.h"

/* PCG32 (O'Neill 2014): state and stream. */
typedef struct sss_rng {
    uint64_t state, inc;
} sss_rng;
void sss_rng_seed(sss_rng *r, uint64_t seed, uint64_t stream);
float sss_rng_float(void *rng); /* [0, 1), usable as mtl_bssrdf_walk_ops.uniform */

/* The surface z = 0 above the medium: intersect for mtl_bssrdf_walk_ops. */
int sss_plane_intersect(void *user, mtl_vec3 org, mtl_vec3 dir, float tmax, float *t, mtl_vec3 *n);

/* Total reflectance of channel 0 of b in the slab, Lambertian entry at the
 * origin: mean and standard error over n walks. */
void sss_slab_albedo(const mtl_bssrdf *b, long n, uint64_t seed, double *mean, double *se);

/* Seconds of process CPU time. */
double sss_cpu_seconds(void);

typedef struct sss_options {
    double effort; /* scales walk counts; 1: the documented run */
    int threads;   /* table: worker threads (1 or 2) */
} sss_options;

/* Write the inversion table as C source to `path` (temp file, then rename).
 * Returns 0, or -1 after a message on stderr. */
int sss_table_write(const char *path, const sss_options *o);

/* Write subsurface.svg and subsurface.csv into out_dir and print the figures. */
int sss_chart_write(const char *out_dir, const sss_options *o);

#endif /* MTL_SSS_TOOL_H */
