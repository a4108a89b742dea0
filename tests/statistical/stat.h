/*
 * tests/statistical/stat.h - the statistical verifier of the BSDF: shared
 * pieces of the chi-square, consistency, furnace, reciprocity and stability
 * tests (REFERENCES.md sec. 1).
 *
 * Everything here works through the public API only (mtl/bsdf.h, mtl/block.h,
 * mtl/compiler.h): a test case is a block made by mtl_block_init and
 * mtl_block_set_param (one lobe alone) or compiled from stdlib_materials/NAME.mtl.
 * The numerical tools (sphere grid, adaptive cubature, incomplete gamma,
 * Pearson chi-square) share no code with the lobes.
 *
 * Sample counts scale with the environment variable MTL_STAT_SCALE (float,
 * default 1; sanitizer builds use e.g. 0.05); the parameter grid never does.
 */
#ifndef MTL_STAT_H
#define MTL_STAT_H

#include <stdint.h>

#include "mtl/block.h"
#include "mtl/bsdf.h"

#define STAT_PI 3.14159265358979323846

/* ------------------------------------------------------------ random -- */

/* PCG32 (O'Neill 2014, "PCG: A family of simple fast space-efficient
 * statistically good algorithms for random number generation"). */
typedef struct stat_rng {
    uint64_t state, inc;
} stat_rng;

/* Seed a generator; distinct `stream`s give independent sequences. */
void stat_rng_seed(stat_rng *r, uint64_t seed, uint64_t stream);
/* The next 32 random bits. */
uint32_t stat_rng_u32(stat_rng *r);
/* Uniform float in [0, 1), 24 random bits. */
float stat_rng_float(stat_rng *r);
/* Uniform double in [0, 1), 53 random bits. */
double stat_rng_double(stat_rng *r);
/* Three uniform floats for mtl_bsdf_sample. */
void stat_rng_u3(stat_rng *r, float u[3]);

/* ------------------------------------------------------- run control -- */

/* MTL_STAT_SCALE from the environment (default 1, clamped to [1e-4, 100]). */
double stat_scale(void);
/* max(minimum, round(base * stat_scale())). */
long stat_count(double base, long minimum);
/* Seconds since an arbitrary fixed point (monotonic clock). */
double stat_seconds(void);

/* Shard selection from argv[1] "K/N" (1-based K); "1/1" when absent. Returns
 * 0, or -1 with a message on stderr for a malformed argument. */
int stat_shard_parse(int argc, char **argv, int *k, int *n);

/* Whether a case named `name` runs: MTL_STAT_FILTER (a substring of case
 * names, for re-running one failure) unset, empty, or found in name. */
int stat_selected(const char *name);

/* Failure bookkeeping: every test case prints one line and counts. */
typedef struct stat_tally {
    long cases, failed, infos;
} stat_tally;

/* Print "PASS|FAIL <fmt...>" on stdout and count it in *t. Returns pass. */
int stat_report(stat_tally *t, int pass, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Print "INFO <fmt...>" (not a pass/fail verdict). */
void stat_info(stat_tally *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Print the tally and the elapsed time; returns the process exit code. */
int stat_finish(const stat_tally *t, const char *test_name, double t_start);

/* -------------------------------------------------------- directions -- */

/* Unit vector with cosine mu to +z and azimuth phi. */
mtl_vec3 stat_dir(double mu, double phi);
/* Mirror of w about the +z normal. */
mtl_vec3 stat_mirror(mtl_vec3 w);
/* Refraction of w through a smooth interface at z = 0 with index 1 above and
 * `ior` below (Snell's law). Returns 0 under total internal reflection. */
int stat_refract(mtl_vec3 w, double ior, mtl_vec3 *out);
/* Uniform direction on the unit sphere. */
mtl_vec3 stat_uniform_sphere(stat_rng *r);
/* Angle between two (unit) directions, in radians. */
double stat_angle(mtl_vec3 a, mtl_vec3 b);
/* |a - b| <= rel * max(|a|, |b|) + abs_floor. */
int stat_close(double a, double b, double rel, double abs_floor);

/* Unpolarised dielectric Fresnel reflectance (REFERENCES.md sec. 3.1), written
 * here independently of the runtime: cos_i > 0 is incidence from the side of
 * index 1, eta the index on the other side. Returns 1 under TIR. */
double stat_fresnel_dielectric(double cos_i, double eta);

/* ---------------------------------------------------- sphere and grid -- */

/* The equal-area grid: nz bands uniform in z = cos(theta) over [-1, 1] times
 * nphi sectors uniform in phi. nz is even so that the horizon z = 0 is a band
 * edge: reflection pdfs jump there and a cell must not straddle the jump. */
typedef struct stat_grid {
    int nz, nphi;
} stat_grid;

/* The grid for n samples: about `per_cell` expected samples per cell, between
 * 16 x 32 and 64 x 128 cells. */
stat_grid stat_grid_for(long n, double per_cell);
/* Cell index of direction w, or -1 when w is not a finite non-zero vector. */
int stat_grid_cell(const stat_grid *g, mtl_vec3 w);

/* An integrand of up to STAT_MAX_CH channels at direction w (unit). */
#define STAT_MAX_CH 4
typedef void (*stat_integrand)(void *ctx, mtl_vec3 w, double out[STAT_MAX_CH]);

/* Adaptive cubature over the cells of a grid: a tensor Simpson rule in
 * (theta, phi) with the sin(theta) Jacobian; each cell is refined
 * globally adaptively (the region with the largest error is halved along the
 * axis the integrand varies along) until its total error estimate is below
 * tol_rel |I| + tol_abs on every channel. Cells near a `seed` direction (a
 * known lobe peak: mirror, refraction, ...) are split at least `seed_depth`
 * times first, so that a peak narrower than the nodes is not missed. */
typedef struct stat_region stat_region;
typedef struct stat_quad {
    stat_integrand f;
    void *ctx;
    int nch;
    double tol_rel, tol_abs;
    const mtl_vec3 *seeds;
    int nseeds;
    int seed_depth; /* binary levels for seeded cells (0: none) */
    int max_depth;  /* deepest binary level of refinement */
    long evals;     /* integrand evaluations so far (output) */
    long budget;    /* stop refining beyond this many evaluations in all */
    long cell_budget; /* ... or in one cell (an integrand with float noise
                         never meets a tight tolerance; 0: no limit) */
    int budget_hit; /* output: a refinement stopped before converging */
    stat_region *regions; /* work space (zero-initialise; stat_quad_release) */
    int regions_cap;
} stat_quad;

/* Free the work space of q. */
void stat_quad_release(stat_quad *q);

/* Integral of q->f over cell `cell` of g into out[0..nch-1], starting at least
 * `min_depth` binary levels deep (on top of seeding). *err gets the error
 * estimate (sum over the final regions of their largest change). */
void stat_quad_cell(stat_quad *q, const stat_grid *g, int cell, int min_depth, double *out,
                    double *err);
/* Integral over the whole sphere (all cells of g); err as above, summed. */
void stat_quad_sphere(stat_quad *q, const stat_grid *g, double *out, double *err);

/* ------------------------------------------------------- chi-square -- */

/* Regularised upper incomplete gamma Q(a, x) = Gamma(a, x) / Gamma(a). */
double stat_gamma_q(double a, double x);
/* p-value of a Pearson statistic chi2 with dof degrees of freedom. */
double stat_chi2_pvalue(double chi2, int dof);
/* Sidak-corrected per-test significance: 1 - (1 - alpha)^(1/ntests). */
double stat_sidak(double alpha, long ntests);

/* Expected counts of a density over the cells of g for n samples. The
 * histograms in obs[0..nobs-1] only guide where the cubature refines harder:
 * a cell whose count disagrees with its first estimate, or that holds samples
 * where the estimate is ~0, is integrated again deeper (the result converges
 * to the true integral either way, so the data cannot bias it). */
typedef struct stat_expected {
    double *count;    /* per cell, n * integral */
    double integral;  /* integral of the density over the sphere */
    double quad_err;  /* error estimate of `integral` */
    long evals;
    int budget_hit;
} stat_expected;

void stat_expected_compute(const stat_grid *g, stat_integrand density, void *ctx,
                           const mtl_vec3 *seeds, int nseeds, long n, const long *const *obs,
                           int nobs, stat_expected *out);
void stat_expected_free(stat_expected *e);

/* The result of one goodness-of-fit test. */
typedef struct stat_chi2_result {
    double chi2, pvalue, alpha;
    int dof;
    double integral;         /* of the density */
    double missing_observed; /* fraction of samples without a histogram direction */
    double mass_pvalue;      /* two-sided binomial test of that fraction against
                                1 - integral (the pdf's missing mass) */
    int pass;
    char why[160];           /* first reason of a failure, or "" */
    char worst[240];         /* the cells that disagree most: where, observed, expected */
} stat_chi2_result;

/* Pearson chi-square of histogram obs (cells of g) plus a "missing" category
 * (missing samples of n: failed or delta) against e: cells with expected < 5
 * are pooled (in order of expected count) until each pool reaches 5. Fails
 * also when the fraction of missing samples disagrees with the density's
 * missing mass (binomial z-test at alpha), when the density integrates above 1,
 * or when samples fall into cells whose expected count is ~0. */
void stat_chi2_run(const stat_grid *g, const long *obs, long missing, long n,
                   const stat_expected *e, double alpha, stat_chi2_result *r);

/* ------------------------------------------------------ test cases -- */

/* Bits of stat_case.mus: the viewing cosines of the grid. */
enum { MU_1 = 1u << 0, MU_05 = 1u << 1, MU_005 = 1u << 2, MU_1E4 = 1u << 3 };
#define MU_ALL (MU_1 | MU_05 | MU_005 | MU_1E4)
#define MU_MID (MU_05 | MU_005)
#define MU_COUNT 4

/* Bits of stat_case.flags. */
enum {
    CASE_BELOW = 1u << 0,     /* also view from below the surface (transmissive) */
    CASE_DELTA = 1u << 1,     /* a delta (perfectly smooth) lobe: no chi-square */
    CASE_ONE = 1u << 2,       /* white furnace must give 1 +- 0.2 % */
    CASE_ART_F = 1u << 3,     /* delta specular: albedo = artistic Fresnel at mu_o */
    CASE_GLASS_F = 1u << 4,   /* smooth glass: reflected part = dielectric Fresnel */
    CASE_MATERIAL = 1u << 5,  /* a stdlib material as a whole */
    CASE_NONRECIP = 1u << 6   /* holds fuzz, not reciprocal by design (README.md) */
};

typedef struct stat_case {
    char name[96];
    int lobe;        /* the one lobe (mtl_lobe), or -1 for a material */
    unsigned mus;    /* MU_* */
    unsigned flags;  /* CASE_* */
    mtl_block block;
} stat_case;

/* One viewing direction of a case. */
typedef struct stat_unit {
    const stat_case *c;
    mtl_vec3 wo;
    double mu; /* signed cosine of wo */
} stat_unit;

/* Build every case: each lobe alone over its own parameters, then every
 * stdlib material (and a few variants). Returns the count, or -1 after a
 * message on stderr. *out is malloc'ed (free with free()). */
int stat_cases_build(stat_case **out);
/* Expand cases into (case, direction) units. Returns the count; *out is
 * malloc'ed. */
int stat_units_build(const stat_case *cases, int ncases, stat_unit **out);

/* The shading point of every test: normal +z, tangent +x. */
mtl_shading_point stat_shading_point(void);
/* MTL_STAT_TABULATE is set (not "0"): BSDFs are set up with their direction
 * table (mtl_bsdf_options.tabulate). */
int stat_tabulate(void);
/* Set up b for the case's block with the given MIS and transport mode (and
 * the direction table when stat_tabulate). */
int stat_bsdf_setup(mtl_bsdf *b, const stat_case *c, int no_mis, mtl_transport mode);

/* An evaluation with each lobe's share (mtl_bsdf_eval_lobes). */
typedef struct stat_eval {
    mtl_bsdf_eval_result r;
    mtl_rgb lobe_value[MTL_LOBE_REAL_COUNT];
} stat_eval;

static inline void stat_eval_lobes(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi, stat_eval *e)
{
    mtl_bsdf_eval_lobes(b, wo, wi, &e->r, e->lobe_value);
}
/* The relative IOR of the case's glass lobe (glassIor as stored), or 0 when
 * the block has no active glass. */
double stat_case_glass_ior(const stat_case *c);
/* Directions where the case's lobes peak for view direction w: mirror,
 * straight through, refraction into and out of glass. Returns count
 * (<= 8). */
int stat_case_seeds(const stat_case *c, mtl_vec3 w, mtl_vec3 seeds[8]);

/* Index of refraction on the side of w: 1 above the surface, ior below. */
double stat_side_ior(mtl_vec3 w, double ior);

#endif /* MTL_STAT_H */
