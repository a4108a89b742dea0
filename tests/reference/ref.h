/*
 * tests/reference/ref.h - the layering references of issue 5 (validation code,
 * not the fast path): a physical stack and closure-space mixing.
 *
 *   Physical stack: position-free Monte Carlo (Guo, Hasan & Zhao 2018,
 *     "Position-free Monte Carlo simulation for arbitrary layered BSDFs"; the
 *     algorithm of pbrt-v4's LayeredBxDF, rewritten) of a rough dielectric coat
 *     (GGX, IOR eta, optional Beer-Lambert absorption between the interfaces)
 *     over an arbitrary base: any mtl_block, evaluated and sampled only through
 *     the public mtl_bsdf API. It gives unbiased one-sample estimates of
 *     f(wo, wi) and of the directional albedo, with unbounded depth (Russian
 *     roulette). Its coat interface is the reference's own rough dielectric
 *     (Walter et al. 2007, height-correlated GGX, VNDF sampling) made
 *     energy-conserving by a reciprocal Kulla-Conty compensation whose tables it
 *     computes itself at init by quadrature (ref_interface.c): a white,
 *     non-absorbing stack keeps all its energy.
 *   Closure-space mixing: f = m f_A + (1 - m) f_B of two blocks, what a mask m
 *     means physically for a pixel that A covers to the fraction m.
 *
 * Nothing here shares code with runtime/src: the references must be able to
 * disagree with the runtime. Directions are local: +z is the normal, both wo
 * (toward the viewer) and wi (toward the light) point away from the surface.
 * Thread safety: every object is plain data; set-up objects are read-only in
 * the eval/sample calls, which take their random numbers from the caller.
 */
#ifndef MTL_REF_H
#define MTL_REF_H

#include <stdint.h>

#include "mtl/block.h"
#include "mtl/bsdf.h"

#define REF_PI 3.14159265358979323846

/* ------------------------------------------------------------- maths -- */

typedef struct ref_vec {
    double x, y, z;
} ref_vec;

/* PCG32 (O'Neill 2014); the reference's own generator. */
typedef struct ref_rng {
    uint64_t state, inc;
} ref_rng;

/* Seed r; distinct streams give independent sequences. */
void ref_rng_seed(ref_rng *r, uint64_t seed, uint64_t stream);
/* Uniform double in [0, 1) with 53 random bits. */
double ref_rng_next(ref_rng *r);

/* Unit vector with cosine mu to +z and azimuth phi. */
ref_vec ref_dir(double mu, double phi);
/* Conversions to and from the API's float vectors. */
mtl_vec3 ref_to_mtl(ref_vec v);
ref_vec ref_from_mtl(mtl_vec3 v);

/* Unpolarised Fresnel reflectance of a smooth dielectric (REFERENCES.md
 * sec. 3.1): cos_i is signed, > 0 for incidence from the side of index 1,
 * eta = index of the other side; flipped for cos_i < 0. 1 under TIR. */
double ref_fresnel(double cos_i, double eta);

/* ------------------------------------------------ rough dielectric -- */

/* Roughness below which the interface is perfectly smooth (a delta BSDF):
 * the GGX peak D(n) = 1 / (pi alpha^2) exceeds 3e5 there and float eval of
 * the microfacet form is no longer meaningful (pbrt's EffectivelySmooth). */
#define REF_SMOOTH_ALPHA 1e-3
/* Table nodes of the single-scattering albedo, uniform in sqrt(mu) from 0 to 1. */
#define REF_TABLE_N 64

/* A rough dielectric interface between index 1 (z > 0, "outside") and eta
 * (z < 0, "inside"). f is in the energy (importance) form, without the
 * 1 / eta'^2 radiance scaling of transmission, so that the albedo
 * integral of f(wo, .) |cos| is 1 for a lossless interface from either
 * side; a reflection off a stack crosses the interface twice and the
 * scalings cancel, so stacks need no mode. */
typedef struct ref_interface {
    double alpha;         /* GGX width, isotropic */
    double eta;           /* index inside over outside, > 0, != 1 */
    int smooth;           /* alpha < REF_SMOOTH_ALPHA: delta R and T only */
    int compensated;      /* the multiple-scattering lobes are on */
    double E[2][REF_TABLE_N]; /* single-scattering R + T albedo per side (0 outside, 1
                                 inside) at mu = (k / (N - 1))^2 (mu = 0: 1e-6) */
    double Eavg[2];       /* 2 int E(mu) mu dmu of the interpolated table, per side */
    double Favg_out;      /* 2 int F(mu) mu dmu from outside */
    double share_t[2];    /* fraction of the missing energy of each side that the
                             compensation sends through the interface */
    double c_r[2], c_t[2]; /* constants of the compensation lobes per side of wo */
} ref_interface;

/* Set up the interface and compute its tables (about 0.1 s). `compensate`
 * zero leaves the single-scattering interface (for controls and studies).
 * Returns 0, or -1 for alpha outside [0, 1] or eta outside [1.0001, 4]. */
int ref_interface_init(ref_interface *s, double alpha, double eta, int compensate);

/* f(wo, wi) of the non-delta part and, in *pdf (may be NULL), the density with
 * which ref_interface_sample produces wi from wo (solid angle). */
double ref_interface_eval(const ref_interface *s, ref_vec wo, ref_vec wi, double *pdf);

/* A sampled direction: weight = f |cos wi| / pdf, or for a delta event the
 * value of the delta over its probability. */
typedef struct ref_sample {
    ref_vec wi;
    double weight;
    double pdf; /* solid-angle pdf, or the discrete probability of a delta event */
    int delta;
} ref_sample;

/* Sample wi from wo with uniform numbers u[0..2]. Returns 1, or 0 (nothing
 * sampled, *out zeroed). */
int ref_interface_sample(const ref_interface *s, ref_vec wo, const double u[3],
                         ref_sample *out);

/* The single-scattering albedo table lookup of `side` (0 outside) at |mu|. */
double ref_interface_table(const ref_interface *s, int side, double mu);

/* Quadrature of the single-scattering albedo from wo = ref_dir(mu, 0) on
 * `side`, split into reflection (*refl) and transmission (*trans): a midpoint
 * rule of n x n nodes over the visible-normal sampler's unit square. */
void ref_interface_ss_albedo(const ref_interface *s, int side, double mu, int n, double *refl,
                             double *trans);

/* What the whole interface reflects from outside at mu (> 0): the quadrature
 * of the single scattering plus the compensation's reflected share, exact. */
double ref_interface_reflectance(const ref_interface *s, double mu, int n);

/* --------------------------------------------------- physical stack -- */

typedef struct ref_stack_params {
    double coat_alpha;     /* GGX alpha of the coat, [0, 1] (< REF_SMOOTH_ALPHA: smooth) */
    double coat_eta;       /* coat IOR over the outside, [1.0001, 4] */
    double coat_tau[3];    /* sigma * thickness per channel: optical depth at normal
                              incidence, >= 0 (0: no absorption) */
    int single_scattering; /* non-zero: no compensation of the coat (a control) */
} ref_stack_params;

/* A coat over a base block. The base sees the directions inside the coat. */
typedef struct ref_stack {
    ref_interface coat;
    double tau[3];
    int base_black;    /* the base set up no lobe */
    mtl_bsdf base;     /* the base, shading frame normal +z, tangent +x */
} ref_stack;

/* Set up the stack over `base` (copied into the BSDF; base may be freed). */
int ref_stack_init(ref_stack *s, const ref_stack_params *p, const mtl_block *base);

/* One unbiased estimate of f(wo, wi) (RGB, into out[0..2]) for wo and wi both
 * above the surface; 0 otherwise. The coat's own reflection is evaluated
 * exactly; the light through the coat by one random walk from wo with
 * next-event connections to wi, combined by the power heuristic. */
void ref_stack_eval(const ref_stack *s, ref_vec wo, ref_vec wi, ref_rng *rng, double out[3]);

/* One sampled exit of the stack (ref_stack_sample). */
typedef struct ref_stack_exit {
    int ok;           /* the walk left through the top; all else is 0 when it did not */
    ref_vec wi;       /* the exit direction, above the surface */
    double weight[3]; /* f |cos wi| / pdf of the whole walk (its throughput) */
    int vertices;     /* base vertices on the way (0: the coat's own reflection) */
    int delta;        /* the smooth coat's mirror reflection (a delta event) */
} ref_stack_exit;

/* One random walk from wo (above the surface) that only samples: the coat,
 * then base and coat in turn, Russian roulette as in ref_stack_eval, until
 * it leaves through the top (out->ok), is absorbed, leaves through the base
 * or is ended. What a renderer's BSDF sample of the stack is: its weight is
 * unbiased, but the walk has no pdf in closed form (ref_stack_pdf). */
void ref_stack_sample(const ref_stack *s, ref_vec wo, ref_rng *rng, ref_stack_exit *out);

/* One unbiased estimate of the directional albedo at wo: ref_stack_sample's
 * weight when it leaves through the top, 0 when it does not. */
void ref_stack_albedo_sample(const ref_stack *s, ref_vec wo, ref_rng *rng, double out[3]);

/* One estimate of the density (solid angle, wo and wi above the surface; 0
 * otherwise) with which ref_stack_sample leaves at wi, for the weights of
 * multiple importance sampling, which a walk does not give: the non-delta
 * exits with at most one base vertex, unbiased for those (the coat's own
 * reflection exactly; through the coat, one sampled entry and base sample,
 * then the coat's exit density at wi; a smooth coat's way in and out is
 * deterministic and the estimate exact). Deeper exits are left out, as
 * pbrt-v4's LayeredBxDF::PDF leaves them out; a renderer calls this for
 * the light's direction and for the sampled one (its PathIntegrator does,
 * for a BSDF whose pdf is only proportional). */
double ref_stack_pdf(const ref_stack *s, ref_vec wo, ref_vec wi, ref_rng *rng);

/* ------------------------------------------------------- estimates -- */

/* Mean and standard error per channel. */
typedef struct ref_estimate {
    double mean[3], se[3];
    long n;
} ref_estimate;

/* Accumulator of ref_estimate. */
typedef struct ref_accum {
    double sum[3], sum2[3];
    long n;
} ref_accum;

void ref_accum_add(ref_accum *a, const double v[3]);
ref_estimate ref_accum_get(const ref_accum *a);

/* n-walk estimates with seed `seed` (deterministic). */
ref_estimate ref_stack_albedo(const ref_stack *s, ref_vec wo, long n, uint64_t seed);
ref_estimate ref_stack_f(const ref_stack *s, ref_vec wo, ref_vec wi, long n, uint64_t seed);

/* ---------------------------------------------- closure-space mixing -- */

/* Two set-up blocks mixed by area: f = m f_a + (1 - m) f_b. */
typedef struct ref_mix {
    mtl_bsdf a, b;
    double m;
} ref_mix;

/* The shading point of every reference: normal +z, tangent +x. */
mtl_shading_point ref_shading_point(void);

/* A block from mtl_block_init and then `settings`, a list "name=value;..."
 * of mtl_block_set_param assignments (values as that function reads them;
 * clamping to the documented range is allowed). Returns 0, or -1 with a
 * message in *err naming the bad assignment. */
int ref_block_make(mtl_block *b, const char *settings, mtl_error *err);

/* Set up the mix of blocks a and b at mask m in [0, 1] (clamped). */
void ref_mix_init(ref_mix *x, const mtl_block *a, const mtl_block *b, double m);
/* f(wo, wi) of the mix (RGB). */
void ref_mix_eval(const ref_mix *x, ref_vec wo, ref_vec wi, double out[3]);
/* f(wo, wi) of one block through mtl_bsdf (RGB). */
void ref_bsdf_eval(const mtl_bsdf *b, ref_vec wo, ref_vec wi, double out[3]);
/* Directional albedo of a set-up BSDF at wo: the mean of f |cos| / pdf over n
 * of its own samples (delta samples included), seed deterministic. */
ref_estimate ref_bsdf_albedo(const mtl_bsdf *b, ref_vec wo, long n, uint64_t seed);
/* The mix's albedo: m A_a + (1 - m) A_b from n samples of each. */
ref_estimate ref_mix_albedo(const ref_mix *x, ref_vec wo, long n, uint64_t seed);

#endif /* MTL_REF_H */
