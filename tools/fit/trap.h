/*
 * tools/fit/trap.h - what a dielectric coat traps over a glossy base: the
 * simulation behind energy_trap_table and energy_trap_ms_D/K1
 * (runtime/src/lobes/energy.h).
 *
 * Light enters a coat of relative IOR eta at cosine mu, refracts to mu',
 * and bounces between a microfacet base (GGX or Beckmann, width alpha,
 * white, height-correlated Smith G2) and the coat's underside, which sends
 * back the Fresnel part F(cos) of every bounce (all of it beyond the
 * critical angle). With a base albedo rho per bounce the escaping energy is
 * W(rho) = sum_b q_b rho^b (1 - F_b); the extra loss over the first bounce
 * is D(rho) = W(rho) / (rho W(1)), and
 *   K = (1 - D) / (1 - rho D)
 * is the return probability that makes the one-parameter form (1 - K) /
 * (1 - rho K) exact at rho and at 1. The table keeps D (well estimated: the
 * walks of both albedos share their random numbers); K amplifies its noise
 * by (1 - rho) / (1 - rho D)^2. A mirror base under a smooth coat gives K =
 * F(mu') exactly.
 *
 * The first table (energy_trap_table) has a smooth coat and a
 * single-scattering base. The second (--table ms) has the base the runtime
 * has with specularEnergyCompensation 1: the single scattering plus its
 * Kulla-Conty lobe (the written ms tables; with a Fresnel rho that lobe's
 * bounce has the albedo rho^2 Eavg / (1 - rho (1 - Eavg)), as
 * energy_kc_fresnel_factor), and a rough GGX coat of width coat_alpha: the
 * way in through a visible normal of its top (weight 1 - F), the underside
 * through visible normals (escaping 1 - F at each, a reflection that still
 * travels up meets it again: energy-conserving, as the stack's compensated
 * coat). It also keeps K1, the share of the light that the first bounce
 * sends back down, so that a coloured base can take a first and a later
 * return apart: D(rho) = 1 - K1 + K1 rho (1 - K2) / (1 - rho K2). A single
 * K fitted at rho 0.9 darkens a dark channel (rho 0.1) by 1 - K, far more
 * than the first bounce does (tools/fit/README.md).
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
    double coat_alpha; /* GGX width of the coat, [0, 1]; 0: smooth (the walk of the
                          first table, bit for bit) */
    int ms;       /* the base carries the runtime's Kulla-Conty compensation lobe
                     (specularEnergyCompensation 1); 0: single scattering */
} trap_case;

typedef struct trap_result {
    double D;     /* the extra-bounce factor D(rho), in (0, 1] */
    double D_se;  /* its standard error over independent batches */
    double K;     /* the return probability (1 - D) / (1 - rho D), in [0, 1] */
    double K1;    /* the first return: 1 - (what escapes after the first bounce) /
                     W(1), in [0, 1]; D(rho) -> 1 - K1 as rho -> 0 */
    double K1_se; /* its standard error over the batches */
} trap_result;

/* Simulate case c with n walks (in 8 batches, seeded by seed). Returns 1,
 * or 0 (D = 1, K = 0) when nothing is trapped or rho is not in (0, 1). */
int trap_simulate(const trap_case *c, long n, uint64_t seed, trap_result *out);

#endif /* MTL_FIT_TRAP_H */
