/*
 * tools/fit/trap.h - what a dielectric coat traps over a glossy base: the
 * simulation behind energy_trap_table (runtime/src/lobes/energy.h).
 *
 * Light enters a smooth coat of relative IOR eta at cosine mu, refracts to
 * mu', and bounces between a single-scattering microfacet base (GGX or
 * Beckmann, width alpha, white, height-correlated Smith G2) and the coat's
 * underside, which sends back the Fresnel part F(cos) of every bounce (all
 * of it beyond the critical angle). With a base albedo rho per bounce the
 * escaping energy is W(rho) = sum_b q_b rho^b (1 - F_b); the extra loss
 * over the first bounce is D(rho) = W(rho) / (rho W(1)), and
 *   K = (1 - D) / (1 - rho D)
 * is the return probability that makes the one-parameter form (1 - K) /
 * (1 - rho K) exact at rho and at 1 (the runtime's coat darkening). The
 * table keeps D (well estimated: the walks of both albedos share their
 * random numbers); K amplifies its noise by (1 - rho) / (1 - rho D)^2. A
 * mirror base gives K = F(mu') exactly. The coat's roughness is left out:
 * the interface is smooth.
 */
#ifndef MTL_FIT_TRAP_H
#define MTL_FIT_TRAP_H

#include <stdint.h>

#include "fit_sim.h"

typedef struct trap_case {
    int ndf;      /* FIT_GGX or FIT_BECKMANN */
    double mu;    /* cosine outside, in [0, 1] */
    double alpha; /* base width; 0 is the mirror (exact) */
    double eta;   /* coat IOR over the outside, > 1 (1: nothing is trapped) */
    double rho;   /* base albedo per bounce of the fit, in (0, 1) */
} trap_case;

typedef struct trap_result {
    double D;     /* the extra-bounce factor D(rho), in (0, 1] */
    double D_se;  /* its standard error over independent batches */
    double K;     /* the return probability (1 - D) / (1 - rho D), in [0, 1] */
} trap_result;

/* Simulate case c with n walks (in 8 batches, seeded by seed). Returns 1,
 * or 0 (D = 1, K = 0) when nothing is trapped or rho is not in (0, 1). */
int trap_simulate(const trap_case *c, long n, uint64_t seed, trap_result *out);

#endif /* MTL_FIT_TRAP_H */
