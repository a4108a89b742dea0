/*
 * tools/fit/fit_sim.h - the independent simulation behind the energy tables
 * (runtime/src/lobes/energy.h): directional albedos of single-scattering
 * microfacet reflection and of rough dielectric interfaces, estimated by
 * randomised quasi-Monte Carlo with a standard error.
 *
 * Shares no code with the runtime lobes: its own D, Lambda, Fresnel,
 * refraction and visible-normal sampler, in double precision, for the same
 * model (alpha = r^2, isotropic GGX or Beckmann, height-correlated Smith
 * G2 = 1 / (1 + L(wo) + L(wi)) for reflection and transmission, Walter et
 * al. 2007 eqs. 20-21). Used by mtl_fit and by tests/fits.
 */
#ifndef MTL_FIT_SIM_H
#define MTL_FIT_SIM_H

#include <stdint.h>

#include "energy.h" /* ENERGY_N_TRANSFER only: no lobe code is used */

/* The NDFs, numbered as MTL_NDF_* in mtl/schema.h. */
enum { FIT_BECKMANN = 0, FIT_GGX = 1 };

/* How microfacet normals are drawn. VNDF (Heitz 2018, GGX only) gives the
 * lowest variance; NDF (D(m) m.z, both NDFs) is the cross-check. */
enum { FIT_PROPOSAL_VNDF = 0, FIT_PROPOSAL_NDF = 1 };

typedef struct fit_case {
    int ndf;          /* FIT_GGX or FIT_BECKMANN */
    int proposal;     /* FIT_PROPOSAL_*; VNDF with Beckmann falls back to NDF */
    double mu;        /* cosine of wo, in (0, 1]; ignored when average */
    double alpha;     /* microfacet width, > 0 */
    double eta;       /* IOR beyond the interface over this side's; 0: no
                       * interface, reflection with F = 1 (the ms model) */
    int average;      /* 1: the cosine-weighted average 2 int E mu dmu */
    int transfer;     /* 1: also split R over the hat basis of the reflected
                       * cosine (fit_result.bin); directional cases only */
    int schlick;      /* 1 (with eta 0): the Schlick edge term, F = (1 - wo.m)^5
                       * (wo.m clamped to [0, 1]) instead of F = 1 */
} fit_case;

/* Basis functions of the layer transfer table (energy_transfer_table in
 * energy.h, whose ENERGY_N_TRANSFER is the one definition of their count):
 * hats in t = sqrt(mu) at t_k = k / (FIT_N_TRANSFER - 1), which sum to 1 on
 * [0, 1]. */
#define FIT_N_TRANSFER ENERGY_N_TRANSFER

typedef struct fit_value {
    double mean;      /* estimate */
    double se;        /* standard error, from independent replicates */
} fit_value;

typedef struct fit_result {
    fit_value R;      /* reflected energy */
    fit_value T;      /* transmitted energy (0 for the ms model) */
    fit_value E;      /* R + T */
    fit_value bin[FIT_N_TRANSFER]; /* transfer cases: int f_r phi_k(mu_i) mu_i
                       * dw_i, the reflected energy landing in basis
                       * function k; the bins sum to R. 0 otherwise */
} fit_result;

/* Smallest cosine simulated: a node at mu = 0 is simulated here (the limit;
 * E changes by less than the noise between 0 and this for alpha >= 1e-3). */
#define FIT_MU_MIN 1e-6

/* Estimate the albedos of case c with `replicates` (>= 2) independent
 * digital shifts of 2^log2_n Sobol' points each; the result depends only on
 * (c, log2_n, replicates, seed). */
void fit_simulate(const fit_case *c, int log2_n, int replicates, uint64_t seed,
                  fit_result *out);

/* The transfer basis function k in [0, FIT_N_TRANSFER) at cosine mu
 * (clamped to [0, 1]): max(0, 1 - |(FIT_N_TRANSFER - 1) sqrt(mu) - k|). */
double fit_transfer_basis(int k, double mu);

/* Exact unpolarised dielectric reflectance at cosine c in [0, 1] on this
 * side, eta = far IOR over near IOR (1 under TIR). */
double fit_fresnel(double c, double eta);

/* A 64-bit hash (splitmix64 finaliser) for deriving seeds. */
uint64_t fit_hash(uint64_t x);

#endif /* MTL_FIT_SIM_H */
