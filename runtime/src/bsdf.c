/*
 * runtime/src/bsdf.c - the BSDF dispatcher: the shading frame, the compact
 * list of a block's active lobes, lobe selection, one-sample MIS and reverse
 * pdfs (mtl/bsdf.h).
 *
 * The world-to-local frame change happens once here; every lobe works in its
 * local frame (runtime/src/lobes/lobe.h). A specular lobe with
 * Bump-To-Roughness moments (b2r.h) turns once more, into the frame of its
 * footprint's mean normal ("Bump-To-Roughness frame" below). Lobe selection follows the course
 * notes sec. 3.1 and REFERENCES.md sec. 13: probabilities from an importance
 * estimate of wo alone, floored so that every lobe that can be non-zero can
 * be picked; with MIS the sampled direction gets the value and pdf of the
 * whole mixture (Veach 1997, one-sample model with the balance heuristic). The
 * one function select_probabilities gives the probabilities to sample, eval
 * and pdf alike, and is called again with wi for the reverse pdfs. Delta lobes
 * are only ever sampled; they add nothing to eval and pdf.
 *
 * Layering: the clearcoat is the top layer, and its Beer-Lambert absorption
 * (specular_coat_transmittance) multiplies the value of every other lobe.
 * With energy compensation on (clearcoatEnergyCompensation,
 * specularEnergyCompensation), the clearcoat and the two speculars are
 * attenuating layers: each lobe beneath one is multiplied by the reciprocal
 * factor of layering.c (lobe.h, "layer attenuation"), and its selection
 * weight by 1 - c lum(E(mu)) of each layer above it (issue 5: the same fits).
 *
 * A BSDF with one lobe skips the mixture (its selection probability is 1 in
 * both directions, so the sums are the lobe itself); benchmarks: `mtl bench`.
 */
#include <stddef.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "lobes/lobe.h"
#include "lobes/b2r.h"
#include "lobes/energy.h"
#include "mtl/bsdf.h"

/* Smallest selection probability of a lobe that can be non-zero, before the
 * renormalisation: a lobe with P = 0 but f != 0 loses its energy on
 * BSDF-sampled paths (REFERENCES.md sec. 13, "Floor it"). */
#define SELECT_FLOOR 1e-3f
/* Estimates are capped here, so that ten of them sum without overflow. */
#define SELECT_WEIGHT_MAX 1e30f
/* Below this sum the estimates are noise (denormal gains): 1 / sum would
 * overflow, so the selection is uniform instead. */
#define SELECT_SUM_MIN 1e-30f

/* |w|^2 within this of 1 counts as unit length (about 4 ulp of the length):
 * such directions, which is what callers pass, skip the sqrt and divide. */
#define UNIT_TOLERANCE 1e-6f

/* |n.t| below this counts as perpendicular: (n.t)^2 = 1e-8 is under half an
 * ulp of 1, so t - n (n.t) keeps unit length without a division. */
#define ORTHO_TOLERANCE 1e-4f

/* A tangent within asin(1e-3) of the normal counts as parallel to it (its
 * direction is then lost in the rounding of t - n (n.t)), squared. */
#define TANGENT_MIN_SIN2 1e-6f

/* The largest float below 1: a remapped uniform number must stay in [0, 1). */
#define ONE_MINUS_EPSILON 0x1.fffffep-1f

/* The storage is reinterpreted as bsdf_impl; may_alias tells GCC and Clang
 * that the caller's mtl_bsdf and our view of it are the same object. */
#if defined(__GNUC__)
#define BSDF_MAY_ALIAS __attribute__((may_alias))
#else
#define BSDF_MAY_ALIAS
#endif

/* The state of any lobe kind; the three specular lobes share one. */
typedef union lobe_state_any {
    diffuse_state diffuse;
    back_diffuse_state back_diffuse;
    specular_state specular;
    iridescence_state iridescence;
    fuzz_state fuzz;
    subsurface_state subsurface;
    single_scatter_state single_scatter;
    glass_state glass;
} lobe_state_any;

/* Most attenuating layers: the clearcoat, the specular, the rough specular. */
#define MAX_LAYERS 3
/* Transfer nodes per layer (energy.h ENERGY_N_TRANSFER; checked at setup). */
#define ENERGY_N_TRANSFER_NODES 16
/* Glossy lobes beneath a layer: the clearcoat over specular, rough specular
 * and iridescence (the speculars cover no glossy lobe with a transfer). */
#define MAX_SCALINGS 3
/* Fresnel tables: one per lobe of the specular family. */
#define MAX_FRESNEL_TABLES 3
#define MAX_KC 3 /* specular, roughSpecular, clearcoat */

/* One set-up lobe of the compact list. */
typedef struct bsdf_lobe {
    int kind;             /* mtl_lobe */
    uint32_t flags;       /* MTL_BSDF_* its setup returned (never 0 in the list) */
    int has_density;      /* can be non-zero in eval/pdf: not a pure delta lobe */
    float fixed_weight;   /* selection weight of the wo-independent modes */
    int layered;          /* beneath at least one attenuating layer */
    int joined;           /* layered, and every layer above it has strength (atten) 1: its
                             factor with both directions above the surface is separable,
                             H(wo) H(wi) (times the coat darkening), dir_terms.half[k][JOINED] */
    int dark_layer;       /* the j whose coat darkening the joined factor carries, or -1 */
    int layer_index;      /* its j in bsdf_impl.layer when it is a layer, else -1 */
    float beta;           /* its spread for the layer factors (layer_beta; 1 diffuse) */
    int has_transfer;     /* a glossy lobe with a transfer slice (layer_solve_scaling) */
    transfer_slice transfer;
    signed char g_slot[MAX_LAYERS]; /* its row of bsdf_impl.scaling beneath layer j, or -1 */
    int has_albedo;       /* `albedo` is set: the coat darkens the lobe */
    rgb albedo;           /* its average albedo per channel (lobe_albedo_rgb); a lobe
                             with a trap row: layer_trap_row's b */
    rgb dark_rho;         /* albedo clamped to [0, 1], as layer_darkening clamps it */
    unsigned char under[MAX_LAYERS]; /* beneath bsdf_impl.layer[j] (layer_covers) */
    unsigned char dark_grey; /* albedo has one value in all three channels */
    unsigned char direct;    /* LOBE_DIRECT_*: how mixture_sums calls its eval */
    int bumped;           /* a specular lobe with Bump-To-Roughness moments: it works in
                             its own frame (bump_t, bump_b, bump_n), given in the
                             shading frame; a flat lobe (0) in the shading frame */
    vec3 bump_t, bump_b, bump_n;
    int ftab;             /* its Fresnel table in FTABS (specular family, tabulated), or -1 */
    int kc_slot;          /* its Kulla-Conty terms in the direction table: dir_terms.kc[2 s ..
                             2 s + 1] and MS_ROWS(d)[s] (specular_eval_tab), or -1 */
    float kc_norm;        /* MS_ROWS(d)[kc_slot].norm */
    lobe_state_any state;
} bsdf_lobe;

/* bsdf_lobe.direct: the flat specular family and the diffuse lobe, whose
 * evals mixture_sums calls itself, and the rest (lobe_eval_call). */
enum { LOBE_DIRECT_NONE, LOBE_DIRECT_SPECULAR, LOBE_DIRECT_DIFFUSE };

/* bsdf_impl.lone_specular: not a lone specular-family lobe; one, sampled by
 * specular_sample_ft; one with neither a delta nor a multiple-scattering
 * part, sampled by specular_sample_visible (what specular_sample_ft would
 * call for it). */
enum { LONE_NONE, LONE_SPECULAR, LONE_VISIBLE };

/* What one direction w (local, unit) gives every call that uses it: the
 * selection probabilities P(w), the diffuse lobe's EON term for w, and
 * 1 - E(w) of each attenuating layer. */
typedef struct dir_terms {
    vec3 w;
    float deficit;                 /* diffuse_deficit(w.z); 0 without a diffuse lobe */
    rgb layer_out[MAX_LAYERS];     /* 1 - specular_energy(layer j, w.z); 1 below the surface */
    float P[MTL_LOBE_REAL_COUNT];  /* select_probabilities(w) */
    int halves;                    /* half is filled in (w above the surface, halves asked) */
    float kc[2 * MAX_KC + 2];      /* {1 - Et(mu), q(mu)} of each tabulated Kulla-Conty lobe
                                      (bsdf_lobe.kc_slot; lobe.h); zero below the surface */
    layer_half half[MTL_LOBE_REAL_COUNT][MAX_LAYERS + 1]; /* of lobe k beneath layer j, when
                                      lobes[k].under[j] (layer_half_at); [k][JOINED] when
                                      lobes[k].joined: the product of its halves' h, and
                                      the k of its dark_layer (0 without one) */
} dir_terms;

/* The direction table (mtl_bsdf_options.tabulate): the terms of
 * MTL_BSDF_TABLE_NODES cosines, one record of tab_rec floats each (at most
 * DIR_TABLE_REC_MAX): the EON term, 1 - E of each layer, the selection
 * probabilities, then the layer halves of the lobes beneath layers, 4 floats
 * each (h, k), at offsets that are multiples of 4. */
#define DIR_TABLE_REC_MAX 24

/* The slot of a lobe's joined half in dir_terms.half[k]. */
#define JOINED MAX_LAYERS

/* The terms of the wo given to mtl_bsdf_set_wo. */
typedef struct wo_cache {
    int valid;       /* set by mtl_bsdf_set_wo, cleared by setup */
    int usable;      /* wo was a usable direction (to_local succeeded) */
    mtl_vec3 wo;     /* world space, as passed: reused only for the same bits */
    dir_terms terms;
} wo_cache;

/* What mtl_bsdf holds. */
typedef struct BSDF_MAY_ALIAS bsdf_impl {
    /* The shading frame, orthonormal and right-handed (t x b = n). */
#if defined(__SSE2__)
    float frame_col[3][4];           /* its columns (t.x, b.x, n.x, 0), (t.y, b.y, n.y, 0),
                                        (t.z, b.z, n.z, 0): to_local's SSE form */
    float frame_row[3][4];           /* its rows t, b, n as (x, y, z, 0): to_world's */
#else
    vec3 normal, tangent, bitangent;
#endif
    mtl_bsdf_options opt;
    int count;                       /* lobes in use */
    int density_count;               /* lobes with has_density */
    int coat;                        /* index of an absorbing clearcoat, or -1 */
    int diffuse;                     /* index of the diffuse lobe, or -1 */
    int eon;                         /* the same when it is EON (sigma > 0), else -1:
                                        Lambert has no per-direction terms */
    int lambert;                     /* the only lobe is a Lambert diffuse */
    int lone_specular;               /* LONE_*: the only lobe is a flat lobe of the specular
                                        family (bsdf_lobe.direct LOBE_DIRECT_SPECULAR), which
                                        mtl_bsdf_sample hands to the lobe's sampler itself */
    int layer_count;                 /* attenuating layers (specular atten > 0) */
    int layer[MAX_LAYERS];           /* their lobe indices, clearcoat first */
    int scaling_count;               /* rows of scaling (and trap) in use */
    rgb lambert_value;               /* its value, sanitised */
    int trapped[MAX_SCALINGS];       /* trap[s] is in use: scaling row s is a glossy lobe
                                        with an albedo beneath the (darkening) clearcoat */
    int layer_rowed[MAX_LAYERS];     /* layer_row[j] holds layer j's energy row */
    int tabulated;                   /* terms_of interpolates the direction table for
                                        directions above the surface */
    int tab_rec;                     /* floats per node of the table */
    int tab_p;                       /* offset of P[0 .. count) in a record */
    int tab_pairs;                   /* halves in a record */
    unsigned char tab_pair_dst[MTL_LOBE_REAL_COUNT * MAX_LAYERS]; /* half p of a record:
                                        k (MAX_LAYERS + 1) + j, j = JOINED for a joined lobe */
    unsigned char tab_pair_src[MTL_LOBE_REAL_COUNT * MAX_LAYERS]; /* half p: its offset */
    const float *tab_shared;         /* the table of the BSDF this one was set up from
                                        (mtl_bsdf_setup_from), or NULL: tab_own */
    const struct bsdf_lobe *lobes_shared; /* the lobes of the tabulated BSDF this one was
                                        set up from, or NULL: lobes (LOBES) */
    int ftab_count;                  /* Fresnel tables made (bsdf_lobe.ftab) */
    const fresnel_table *ftab_shared; /* the Fresnel tables of the BSDF this one was set
                                        up from, or NULL: ftab_own (FTABS) */
    int kc_count;                    /* lobes with a kc_slot (tabulated only) */
    int tab_kc;                      /* offset of their terms in a record */
    const specular_ms_row *ms_shared; /* the rows of the BSDF this one was set up from, or
                                        NULL: ms_own (MS_ROWS) */
    /* From here on, mtl_bsdf_setup_from copies only the rows in use. */
    bsdf_lobe lobes[MTL_LOBE_REAL_COUNT];
    rgb scaling[MAX_SCALINGS][ENERGY_N_TRANSFER_NODES]; /* g of a glossy lobe beneath a
                                        layer (layer_solve_scaling) */
    float trap[MAX_SCALINGS][ENERGY_N_MU]; /* its coat darkening K at the table nodes of
                                        mu (layer_trap_row), when trapped */
    rgb layer_row[MAX_LAYERS][ENERGY_N_MU]; /* 1 - specular_energy of layer j at the table
                                        nodes (specular_energy_row), when layer_rowed[j] */
    wo_cache cache;                  /* mtl_bsdf_setup_from does not copy it */
    /* The direction table when this BSDF made it (tabulated, tab_shared NULL):
     * MTL_BSDF_TABLE_NODES records of tab_rec floats. Not copied by
     * mtl_bsdf_setup_from, whose copies point at it (tab_shared). */
    float tab_own[MTL_BSDF_TABLE_NODES * DIR_TABLE_REC_MAX];
    /* The Fresnel tables when this BSDF made them (ftab_shared NULL): one per
     * lobe of the specular family with a physical Fresnel. Not copied by
     * mtl_bsdf_setup_from, whose copies point at them (ftab_shared). */
    fresnel_table ftab_own[MAX_FRESNEL_TABLES];
    /* The Kulla-Conty rows of the kc_slot lobes when this BSDF made the
     * table; shared like it (ms_shared). */
    specular_ms_row ms_own[MAX_KC];
} bsdf_impl;

_Static_assert(ENERGY_N_TRANSFER_NODES == ENERGY_N_TRANSFER, "transfer nodes");
_Static_assert(sizeof(bsdf_impl) <= MTL_BSDF_STORAGE, "raise MTL_BSDF_STORAGE in mtl/bsdf.h");
_Static_assert(_Alignof(bsdf_impl) <= _Alignof(mtl_bsdf), "mtl_bsdf is under-aligned");

/* The lobe list in use: a copy of a tabulated BSDF (mtl_bsdf_setup_from)
 * reads its prepared BSDF's, which it does not copy. */
#define LOBES(d) ((d)->lobes_shared ? (d)->lobes_shared : (d)->lobes)
/* The Fresnel tables in use: a copy reads its prepared BSDF's. */
#define FTABS(d) ((d)->ftab_shared ? (d)->ftab_shared : (d)->ftab_own)
#define MS_ROWS(d) ((d)->ms_shared ? (d)->ms_shared : (d)->ms_own)
_Static_assert(SPECULAR_MS_NODES == MTL_BSDF_TABLE_NODES, "the rows lie on the table's nodes");

/* Lobe l's Fresnel table, or NULL: its exact Fresnel. */
static inline const fresnel_table *lobe_ftab(const bsdf_impl *d, const bsdf_lobe *l)
{
    return l->ftab >= 0 ? FTABS(d) + l->ftab : NULL;
}

static bsdf_impl *impl(mtl_bsdf *b) { return (bsdf_impl *)(void *)b->opaque.bytes; }
static const bsdf_impl *impl_const(const mtl_bsdf *b)
{
    return (const bsdf_impl *)(const void *)b->opaque.bytes;
}

/* ------------------------------------------------------------ frame -- */

/* a made unit length (a itself when it already is); zero when a is zero or
 * not finite (NaN fails the tolerance test and then v3_normalize). */
static inline vec3 unit(vec3 a)
{
    if (fabsf(v3_dot(a, a) - 1.0f) <= UNIT_TOLERANCE) return a;
    return v3_normalize(a);
}

static inline int is_zero(vec3 a) { return a.x == 0 && a.y == 0 && a.z == 0; }

/* Any unit vector perpendicular to the unit n: Duff et al. 2017, "Building an
 * Orthonormal Basis, Revisited" (JCGT 6(1)), listing 3, first column. */
static vec3 any_perpendicular(vec3 n)
{
    float sign = copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    return v3(1.0f + sign * n.x * n.x * a, sign * n.x * n.y * a, -sign * n.x);
}

/* t minus its component along the unit n (one Gram-Schmidt step). */
static vec3 reject_from(vec3 t, vec3 n) { return v3_sub(t, v3_scale(n, v3_dot(n, t))); }

/* The frame n, t, b = n x t into d (with SSE, as its columns). Each column
 * is stored in one 16-byte move, so that the loads of to_local right after
 * a setup are forwarded from the store (four separate stores would stall a
 * 16-byte load until they retire). */
static inline void set_frame(bsdf_impl *d, vec3 n, vec3 t)
{
    vec3 b = v3_cross(n, t);
#if defined(__SSE2__)
    _mm_storeu_ps(d->frame_col[0], _mm_setr_ps(t.x, b.x, n.x, 0.0f));
    _mm_storeu_ps(d->frame_col[1], _mm_setr_ps(t.y, b.y, n.y, 0.0f));
    _mm_storeu_ps(d->frame_col[2], _mm_setr_ps(t.z, b.z, n.z, 0.0f));
    _mm_storeu_ps(d->frame_row[0], _mm_setr_ps(t.x, t.y, t.z, 0.0f));
    _mm_storeu_ps(d->frame_row[1], _mm_setr_ps(b.x, b.y, b.z, 0.0f));
    _mm_storeu_ps(d->frame_row[2], _mm_setr_ps(n.x, n.y, n.z, 0.0f));
#else
    d->normal = n;
    d->tangent = t;
    d->bitangent = b;
#endif
}

/* The frame of sp: unit normal, the tangent Gram-Schmidt'ed against it (any
 * perpendicular when it is zero, (nearly) parallel or not finite), b = n x t.
 * The step is done twice ("twice is enough", Parlett 1980, sec. 6.9) so that
 * t.n is at rounding level even when t was close to n. Returns 0 when the
 * normal is unusable. */
static int build_frame_general(bsdf_impl *d, const mtl_shading_point *sp)
{
    vec3 n = unit(sp->normal);
    if (is_zero(n)) return 0;
    vec3 t = sp->tangent;
    float nt = v3_dot(n, t);
    if (fabsf(v3_dot(t, t) - 1.0f) <= UNIT_TOLERANCE && fabsf(nt) <= ORTHO_TOLERANCE) {
        /* an orthonormal tangent (see build_frame) to a normal made unit here */
        set_frame(d, n, reject_from(t, n));
        return 1;
    }
    vec3 r = reject_from(t, n);
    float t2 = v3_dot(t, t), r2 = v3_dot(r, r);
    if (r2 > TANGENT_MIN_SIN2 * t2 && t2 <= 3.0e38f)
        t = unit(reject_from(v3_normalize(r), n));
    else
        t = v3(0, 0, 0);
    if (is_zero(t)) t = any_perpendicular(n);
    set_frame(d, n, t);
    return 1;
}

/* build_frame_general, with the renderer's frame (what callers pass) first:
 * a unit normal and a unit tangent perpendicular to it. One Gram-Schmidt
 * step leaves t unit to rounding, since its length is sqrt(1 - nt^2) and
 * nt^2 is below half an ulp of 1. The same frame as the general path would
 * make of such input (unit() returns a unit normal as it is). */
static inline int build_frame(bsdf_impl *d, const mtl_shading_point *sp)
{
    vec3 n = sp->normal, t = sp->tangent;
    float nt = v3_dot(n, t);
    if (!(fabsf(v3_dot(n, n) - 1.0f) <= UNIT_TOLERANCE &&
          fabsf(v3_dot(t, t) - 1.0f) <= UNIT_TOLERANCE && fabsf(nt) <= ORTHO_TOLERANCE))
        return build_frame_general(d, sp);
    set_frame(d, n, v3_sub(t, v3_scale(n, nt))); /* reject_from(t, n) */
    return 1;
}

/* w in the local frame, unit length; 0 when w is zero or not finite. The
 * length is tested (and if need be made 1) before the rotation: the frame is
 * orthonormal, so a unit w stays unit to rounding, and a lobe that needs only
 * w.z (Lambert) needs one dot product, not three. */
static inline int to_local(const bsdf_impl *d, vec3 w, vec3 *out)
{
    if (!(fabsf(v3_dot(w, w) - 1.0f) <= UNIT_TOLERANCE)) { /* unit(w), tested only when */
        w = v3_normalize(w);                                /* it may be zero */
        if (is_zero(w)) return 0;
    }
#if defined(__SSE2__)
    /* the three dot products as (x c0 + y c1) + z c2 over the columns: the
     * same operations in the same order, so the same bits */
    __m128 r = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(w.x), _mm_loadu_ps(d->frame_col[0])),
                                     _mm_mul_ps(_mm_set1_ps(w.y), _mm_loadu_ps(d->frame_col[1]))),
                          _mm_mul_ps(_mm_set1_ps(w.z), _mm_loadu_ps(d->frame_col[2])));
    /* the lanes taken in registers: a store and reloads would add a
     * store-forwarding delay to every caller's chain */
    *out = v3(_mm_cvtss_f32(r), _mm_cvtss_f32(_mm_shuffle_ps(r, r, 1)),
              _mm_cvtss_f32(_mm_movehl_ps(r, r)));
#else
    *out = v3(v3_dot(w, d->tangent), v3_dot(w, d->bitangent), v3_dot(w, d->normal));
#endif
    return 1;
}

static inline vec3 to_world(const bsdf_impl *d, vec3 l)
{
#if defined(__SSE2__)
    /* (t l.x + b l.y) + n l.z, as the form below, over the rows */
    __m128 r = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_loadu_ps(d->frame_row[0]), _mm_set1_ps(l.x)),
                                     _mm_mul_ps(_mm_loadu_ps(d->frame_row[1]), _mm_set1_ps(l.y))),
                          _mm_mul_ps(_mm_loadu_ps(d->frame_row[2]), _mm_set1_ps(l.z)));
    return v3(_mm_cvtss_f32(r), _mm_cvtss_f32(_mm_shuffle_ps(r, r, 1)),
              _mm_cvtss_f32(_mm_movehl_ps(r, r)));
#else
    return v3_add(v3_add(v3_scale(d->tangent, l.x), v3_scale(d->bitangent, l.y)),
                  v3_scale(d->normal, l.z));
#endif
}

/* --------------------------------------------------------- dispatch -- */
/* One switch per lobe function: the accepted exception to the function
 * length rule (STYLE.md). */

/* A specular lobe of `family`: flat, or with Bump-To-Roughness moments
 * (b2r.h) the lobe that b2r_combine makes of them and the lobe's own widths,
 * in the frame of the mean normal and the principal tangent. */
static uint32_t specular_lobe_setup(bsdf_lobe *l, const mtl_params *p, specular_family family)
{
    float m[MTL_BUMP_MOMENTS];
    l->bumped = specular_bump_moments(p, family, m);
    if (!l->bumped) return (uint32_t)specular_setup(&l->state.specular, p, family);
    microfacet own = specular_own_microfacet(p, family);
    b2r_lobe bump;
    b2r_combine(m, own.ndf, own.alpha_x, own.alpha_y, &bump);
    l->bump_n = bump.normal;
    l->bump_t = bump.tangent;
    l->bump_b = v3_cross(bump.normal, bump.tangent);
    return (uint32_t)specular_setup_widths(&l->state.specular, p, family, bump.roughness,
                                           bump.anisotropy);
}

static uint32_t lobe_setup(bsdf_lobe *l, const mtl_params *p)
{
    lobe_state_any *s = &l->state;
    l->bumped = 0;
    switch (l->kind) {
    case MTL_LOBE_DIFFUSE: return (uint32_t)diffuse_setup(&s->diffuse, p);
    case MTL_LOBE_BACK_DIFFUSE: return (uint32_t)back_diffuse_setup(&s->back_diffuse, p);
    case MTL_LOBE_SPECULAR: return specular_lobe_setup(l, p, SPECULAR_PRIMARY);
    case MTL_LOBE_ROUGH_SPECULAR: return specular_lobe_setup(l, p, SPECULAR_ROUGH);
    case MTL_LOBE_CLEARCOAT: return specular_lobe_setup(l, p, SPECULAR_CLEARCOAT);
    case MTL_LOBE_IRIDESCENCE: return (uint32_t)iridescence_setup(&s->iridescence, p);
    case MTL_LOBE_FUZZ: return (uint32_t)fuzz_setup(&s->fuzz, p);
    case MTL_LOBE_SUBSURFACE: return (uint32_t)subsurface_setup(&s->subsurface, p);
    case MTL_LOBE_SINGLE_SCATTER: return (uint32_t)single_scatter_setup(&s->single_scatter, p);
    case MTL_LOBE_GLASS: return (uint32_t)glass_setup(&s->glass, p);
    default: return 0;
    }
}

/* ----------------------------------------- Bump-To-Roughness frame -- */
/* A bumped lobe (bsdf_lobe.bumped) works in the frame of its mean normal:
 * directions in the shading frame turn into it on the way in, a sampled one
 * back on the way out. It reflects only where both directions are above the
 * shading surface too: a direction above the mean normal's plane but below
 * the shading normal's is under the surface the map lies on, so there the
 * lobe is zero (eval, pdf and weight) and sample() rejects it (returns 0). */

static inline vec3 into_bump(const bsdf_lobe *l, vec3 w)
{
    return v3(v3_dot(w, l->bump_t), v3_dot(w, l->bump_b), v3_dot(w, l->bump_n));
}

static inline vec3 out_of_bump(const bsdf_lobe *l, vec3 w)
{
    return v3_add(v3_add(v3_scale(l->bump_t, w.x), v3_scale(l->bump_b, w.y)),
                  v3_scale(l->bump_n, w.z));
}

static void bumped_eval(const bsdf_lobe *l, vec3 wo, vec3 wi, mtl_transport mode, lobe_eval *out)
{
    if (!(wo.z > 0) || !(wi.z > 0)) {
        memset(out, 0, sizeof *out);
        return;
    }
    specular_eval(&l->state.specular, into_bump(l, wo), into_bump(l, wi), mode, out);
}

static int bumped_sample(const bsdf_lobe *l, vec3 wo, const float u[3], mtl_transport mode,
                         lobe_sample *out)
{
    memset(out, 0, sizeof *out);
    if (!(wo.z > 0) || !specular_sample(&l->state.specular, into_bump(l, wo), u, mode, out))
        return 0;
    out->wi = out_of_bump(l, out->wi);
    if (out->wi.z > 0) return 1;
    memset(out, 0, sizeof *out);
    return 0;
}

static float bumped_pdf(const bsdf_lobe *l, vec3 wo, vec3 wi, mtl_transport mode)
{
    lobe_eval e;
    bumped_eval(l, wo, wi, mode, &e);
    return e.pdf;
}

static float bumped_weight(const bsdf_lobe *l, vec3 wo)
{
    return wo.z > 0 ? specular_weight(&l->state.specular, into_bump(l, wo)) : 0;
}

/* The diffuse lobe takes the EON terms d_o, d_i of wo and wi (dir_terms). */
static void lobe_eval_call(const bsdf_lobe *l, const fresnel_table *ft, vec3 wo, vec3 wi,
                           float d_o, float d_i, mtl_transport mode, lobe_eval *out)
{
    if (l->bumped) {
        bumped_eval(l, wo, wi, mode, out);
        return;
    }
    const lobe_state_any *s = &l->state;
    switch (l->kind) {
    case MTL_LOBE_DIFFUSE: diffuse_eval_deficit(&s->diffuse, wo, wi, d_o, d_i, out); return;
    case MTL_LOBE_BACK_DIFFUSE: back_diffuse_eval(&s->back_diffuse, wo, wi, mode, out); return;
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_CLEARCOAT: specular_eval_ft(&s->specular, ft, wo, wi, mode, out); return;
    case MTL_LOBE_IRIDESCENCE: iridescence_eval(&s->iridescence, wo, wi, mode, out); return;
    case MTL_LOBE_FUZZ: fuzz_eval(&s->fuzz, wo, wi, mode, out); return;
    case MTL_LOBE_SUBSURFACE: subsurface_eval(&s->subsurface, wo, wi, mode, out); return;
    case MTL_LOBE_SINGLE_SCATTER:
        single_scatter_eval(&s->single_scatter, wo, wi, mode, out);
        return;
    case MTL_LOBE_GLASS: glass_eval(&s->glass, wo, wi, mode, out); return;
    default: memset(out, 0, sizeof *out); return;
    }
}

/* Lobe l of d at (wo, wi): the flat specular family's and the diffuse
 * lobe's evals called directly (bsdf_lobe.direct), the others through
 * lobe_eval_call; the specular family with its Fresnel table, if any. */
static inline void lobe_eval_at(const bsdf_impl *d, const bsdf_lobe *l, vec3 wo, vec3 wi,
                                float d_o, float d_i, lobe_eval *out)
{
    if (l->direct == LOBE_DIRECT_SPECULAR)
        specular_eval_ft(&l->state.specular, lobe_ftab(d, l), wo, wi, d->opt.mode, out);
    else if (l->direct == LOBE_DIRECT_DIFFUSE)
        diffuse_eval_deficit(&l->state.diffuse, wo, wi, d_o, d_i, out);
    else
        lobe_eval_call(l, lobe_ftab(d, l), wo, wi, d_o, d_i, d->opt.mode, out);
}

/* The diffuse lobe takes wo's EON term from o and writes the sampled
 * direction's to *d_i; the other lobes leave *d_i alone. */
static int lobe_sample_call(const bsdf_lobe *l, const fresnel_table *ft, const dir_terms *o,
                            const float u[3], mtl_transport mode, lobe_sample *out, float *d_i)
{
    const lobe_state_any *s = &l->state;
    vec3 wo = o->w;
    if (l->bumped) return bumped_sample(l, wo, u, mode, out);
    switch (l->kind) {
    case MTL_LOBE_DIFFUSE: return diffuse_sample_deficit(&s->diffuse, wo, u, o->deficit, out, d_i);
    case MTL_LOBE_BACK_DIFFUSE: return back_diffuse_sample(&s->back_diffuse, wo, u, mode, out);
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_CLEARCOAT: return specular_sample_ft(&s->specular, ft, wo, u, mode, out);
    case MTL_LOBE_IRIDESCENCE: return iridescence_sample(&s->iridescence, wo, u, mode, out);
    case MTL_LOBE_FUZZ: return fuzz_sample(&s->fuzz, wo, u, mode, out);
    case MTL_LOBE_SUBSURFACE: return subsurface_sample(&s->subsurface, wo, u, mode, out);
    case MTL_LOBE_SINGLE_SCATTER:
        return single_scatter_sample(&s->single_scatter, wo, u, mode, out);
    case MTL_LOBE_GLASS: return glass_sample(&s->glass, wo, u, mode, out);
    default: memset(out, 0, sizeof *out); return 0;
    }
}

static float lobe_pdf_call(const bsdf_lobe *l, vec3 wo, vec3 wi, mtl_transport mode)
{
    const lobe_state_any *s = &l->state;
    if (l->bumped) return bumped_pdf(l, wo, wi, mode);
    switch (l->kind) {
    case MTL_LOBE_DIFFUSE: return diffuse_pdf(&s->diffuse, wo, wi, mode);
    case MTL_LOBE_BACK_DIFFUSE: return back_diffuse_pdf(&s->back_diffuse, wo, wi, mode);
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_CLEARCOAT: return specular_pdf(&s->specular, wo, wi, mode);
    case MTL_LOBE_IRIDESCENCE: return iridescence_pdf(&s->iridescence, wo, wi, mode);
    case MTL_LOBE_FUZZ: return fuzz_pdf(&s->fuzz, wo, wi, mode);
    case MTL_LOBE_SUBSURFACE: return subsurface_pdf(&s->subsurface, wo, wi, mode);
    case MTL_LOBE_SINGLE_SCATTER: return single_scatter_pdf(&s->single_scatter, wo, wi, mode);
    case MTL_LOBE_GLASS: return glass_pdf(&s->glass, wo, wi, mode);
    default: return 0;
    }
}

/* deficit: the diffuse lobe's EON term for wo (dir_terms). */
static float lobe_weight_call(const bsdf_lobe *l, vec3 wo, float deficit)
{
    const lobe_state_any *s = &l->state;
    if (l->bumped) return bumped_weight(l, wo);
    switch (l->kind) {
    case MTL_LOBE_DIFFUSE: return diffuse_weight_deficit(&s->diffuse, wo, deficit);
    case MTL_LOBE_BACK_DIFFUSE: return back_diffuse_weight(&s->back_diffuse, wo);
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_CLEARCOAT: return specular_weight(&s->specular, wo);
    case MTL_LOBE_IRIDESCENCE: return iridescence_weight(&s->iridescence, wo);
    case MTL_LOBE_FUZZ: return fuzz_weight(&s->fuzz, wo);
    case MTL_LOBE_SUBSURFACE: return subsurface_weight(&s->subsurface, wo);
    case MTL_LOBE_SINGLE_SCATTER: return single_scatter_weight(&s->single_scatter, wo);
    case MTL_LOBE_GLASS: return glass_weight(&s->glass, wo);
    default: return 0;
    }
}

/* ------------------------------------------------- albedo estimates -- */
/* MTL_SELECT_ALBEDO: what the lobe would reflect with its colours alone, with
 * no dependence on wo (so it is computed once, at setup). */

/* A specular lobe's colour: the face colour (reflectance at normal
 * incidence) in artistic mode; in physical mode the tint times the
 * normal-incidence reflectance of its IOR, ((n-1)^2 + k^2)/((n+1)^2 + k^2)
 * (REFERENCES.md sec. 3.4, Gulbrandsen's inverse), which is wo-independent. */
static float specular_albedo(const specular_state *s)
{
    if (s->fresnel_mode != MTL_FRESNEL_PHYSICAL) return rgb_luminance(s->face);
    rgb f0 = fresnel_conductor(1.0f, s->eta, s->k);
    return rgb_luminance(rgb_mul(s->face, f0));
}

/* Glass: the normal-incidence split of its single IOR into reflection F0 and
 * refraction 1 - F0, each times its gain (and the refraction tint). */
static float glass_albedo(const glass_state *s)
{
    float f0 = s->index_matched ? 0.0f : fresnel_dielectric(1.0f, s->eta);
    return s->reflection_gain * f0 +
           s->refraction_gain * (1.0f - f0) * rgb_luminance(s->refraction_color);
}

/* Iridescence: its face gain, times the primary (normal-incidence) colour of
 * the artistic ramp. */
static float iridescence_albedo(const iridescence_state *s)
{
    if (s->mode == MTL_IRIDESCENCE_PHYSICAL) return s->face_gain;
    return s->face_gain * rgb_luminance(s->primary);
}

static float lobe_albedo(const bsdf_lobe *l)
{
    const lobe_state_any *s = &l->state;
    switch (l->kind) {
    case MTL_LOBE_DIFFUSE: return rgb_luminance(s->diffuse.albedo);
    case MTL_LOBE_BACK_DIFFUSE: return rgb_luminance(s->back_diffuse.albedo);
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_CLEARCOAT: return specular_albedo(&s->specular);
    case MTL_LOBE_IRIDESCENCE: return iridescence_albedo(&s->iridescence);
    case MTL_LOBE_FUZZ: return rgb_luminance(s->fuzz.color);
    case MTL_LOBE_SUBSURFACE: return rgb_luminance(s->subsurface.albedo);
    case MTL_LOBE_SINGLE_SCATTER: return rgb_luminance(s->single_scatter.albedo);
    case MTL_LOBE_GLASS: return glass_albedo(&s->glass);
    default: return 0;
    }
}

/* -------------------------------------------------------- selection -- */

/* Selection probabilities P[0..count) for direction w (local, unit): the
 * importance estimates normalised, each floored at SELECT_FLOOR, then
 * renormalised (REFERENCES.md sec. 13). Every lobe in the list can be
 * non-zero, so every lobe is floored. Since max(w_k / sum, eps) =
 * max(w_k, eps sum) / sum, flooring at eps sum and normalising once is the
 * same and takes one division. When no estimate is positive (or they
 * overflow) the selection is uniform, which is what the floor gives. */
static void select_among_several(const bsdf_impl *d, const dir_terms *t,
                                 float P[MTL_LOBE_REAL_COUNT])
{
    const bsdf_lobe *L = LOBES(d);
    float sum = 0.0f, below[MAX_LAYERS];
    int fresnel = d->opt.selection == MTL_SELECT_FRESNEL;
    for (int j = 0; fresnel && j < d->layer_count; j++) /* 1 - c lum(E(w)) */
        below[j] = clampf(1 - L[d->layer[j]].state.specular.atten *
                                  (1 - rgb_luminance(t->layer_out[j])),
                          0, 1);
    for (int k = 0; k < d->count; k++) {
        const bsdf_lobe *l = &L[k];
        float wk;
        if (!fresnel)
            wk = l->fixed_weight;
        else if (l->layer_index >= 0) /* specular_weight: lum(specular_energy(w)) */
            wk = t->w.z > 0 ? 1 - rgb_luminance(t->layer_out[l->layer_index]) : 0;
        else
            wk = lobe_weight_call(l, t->w, t->deficit);
        for (int j = 0; fresnel && l->layered && j < d->layer_count; j++)
            if (l->under[j]) wk *= below[j];
        wk = sanitize_nonneg(wk);
        P[k] = wk < SELECT_WEIGHT_MAX ? wk : SELECT_WEIGHT_MAX;
        sum += P[k];
    }
    if (!(sum > SELECT_SUM_MIN)) {
        for (int k = 0; k < d->count; k++) P[k] = 1.0f / (float)d->count;
        return;
    }
    float least = SELECT_FLOOR * sum, total = 0.0f;
    for (int k = 0; k < d->count; k++) {
        P[k] = P[k] > least ? P[k] : least; /* not fmaxf: a libm call at -O2 */
        total += P[k];
    }
    float inv_total = 1.0f / total;
    for (int k = 0; k < d->count; k++) P[k] *= inv_total;
}

/* select_among_several, or 1 for a single lobe (floored and renormalised,
 * a lone lobe's probability is 1), without the call. */
static inline void select_probabilities(const bsdf_impl *d, const dir_terms *t,
                                        float P[MTL_LOBE_REAL_COUNT])
{
    if (d->count == 1)
        P[0] = 1.0f;
    else
        select_among_several(d, t, P);
}

/* Does anything need the diffuse lobe's EON term of a direction: its
 * evaluation (need_eval) or its selection weight? */
static inline int needs_deficit(const bsdf_impl *d, int need_eval)
{
    return d->eon >= 0 &&
           (need_eval || (d->count > 1 && d->opt.selection == MTL_SELECT_FRESNEL));
}

/* 1 - E(mu) of layer j: from its row, or specular_energy itself. */
static inline rgb layer_out_at(const bsdf_impl *d, int j, float mu)
{
    if (d->layer_rowed[j]) return energy_row_at(d->layer_row[j], mu);
    rgb e = specular_energy(&LOBES(d)[d->layer[j]].state.specular, mu);
    return rgb_make(1 - e.r, 1 - e.g, 1 - e.b);
}

/* The layer halves of w (above the surface) for every layered lobe. */
static void halves_of(const bsdf_impl *d, dir_terms *t)
{
    const bsdf_lobe *L = LOBES(d);
    float mu = t->w.z;
    for (int k = 0; k < d->count; k++) {
        const bsdf_lobe *l = &L[k];
        if (!l->layered) continue;
        for (int j = 0; j < d->layer_count; j++) {
            if (!l->under[j]) continue;
            rgb G;
            if (l->g_slot[j] >= 0) G = layer_scaling_at(d->scaling[l->g_slot[j]], mu);
            float K = -1;
            if (l->g_slot[j] >= 0 && d->trapped[l->g_slot[j]])
                K = energy_trap_at(d->trap[l->g_slot[j]], mu);
            layer_half_at(&L[d->layer[j]].state.specular, t->layer_out[j], mu, l->beta,
                          l->g_slot[j] >= 0 ? &G : NULL, l->has_albedo, K, &t->half[k][j]);
        }
        if (!l->joined) continue;
        layer_half *h = &t->half[k][JOINED];
        h->h = rgb_gray(1);
        for (int j = 0; j < d->layer_count; j++)
            if (l->under[j]) h->h = rgb_mul(h->h, t->half[k][j].h);
        h->k = l->dark_layer >= 0 ? t->half[k][l->dark_layer].k : 0;
    }
}

/* The terms of the local unit direction w into *t. known is w's EON term when
 * the caller has it already (a diffuse sample), or negative. need_eval: the
 * terms will be used to evaluate (the layer halves and the EON term), not
 * only for probabilities. */
static inline void terms_exact(const bsdf_impl *d, vec3 w, float known, int need_eval,
                               dir_terms *t)
{
    t->w = w;
    t->deficit = 0.0f;
    if (known >= 0.0f)
        t->deficit = known;
    else if (needs_deficit(d, need_eval))
        t->deficit = diffuse_deficit(&LOBES(d)[d->eon].state.diffuse, w.z);
    for (int j = 0; j < d->layer_count; j++)
        t->layer_out[j] = w.z > 0 ? layer_out_at(d, j, w.z) : rgb_gray(1);
    t->halves = need_eval && w.z > 0 && d->layer_count > 0;
    if (t->halves) halves_of(d, t);
    if (d->kc_count > 0) memset(t->kc, 0, sizeof t->kc); /* (below the surface) */
    select_probabilities(d, t, t->P);
}

/* ------------------------------------------------- direction table -- */
/* Every per-direction term of a mixture without Bump-To-Roughness lobes is a
 * function of the direction's cosine mu alone (the lobes' selection weights,
 * the EON term, the layers' 1 - E and the layer halves), so it can be
 * tabulated at setup and interpolated (table_coord): the table
 * replaces the per-direction work of terms_exact by one interpolation of a
 * record. Its error against terms_exact is measured in
 * tests/runtime/test_bsdf_table.c. */

static const float *dir_table(const bsdf_impl *d)
{
    return d->tab_shared ? d->tab_shared : d->tab_own;
}

/* The table's coordinate of a cosine: mu^(1/4) on [0, N - 1]. Several
 * terms grow like 1/sqrt(mu) toward grazing (the layer halves' spread law
 * and the Fresnel rise); their relative interpolation error per cell goes
 * like (h / sqrt(mu))^2 for nodes evenly spaced in sqrt(mu), the energy
 * tables' coordinate, and like (2 h / mu^(1/4))^2 in this one. Measured
 * (test_bsdf_table, the worst over the library): with 32 nodes in sqrt(mu)
 * 2.5 % (CarPaint at mu_o < 0.01), with 64 nodes 1.1 %, with 64 nodes in
 * mu^(1/4) 0.62 % (CarPaint; RMS 5.4e-4, albedo 4e-7; 0.55 % with the later
 * trapped-light darkening); a grid geometric in
 * mu was worse near the normal (8 % with 32 nodes). */
static inline float table_coord(float mu)
{
    return sqrtf(sqrtf(mu < 1 ? mu : 1)) * (MTL_BSDF_TABLE_NODES - 1);
}

/* The cosine of node n: (n / (N - 1))^4, node 0 just above the horizon (its
 * terms are the limit mu -> 0+; at mu = 0 the layers' terms are those of a
 * direction below the surface). */
static float table_node_mu(int n)
{
    float t = (float)n / (MTL_BSDF_TABLE_NODES - 1);
    return n == 0 ? 1e-8f : (t * t) * (t * t);
}

/* A flat, compensated, non-delta lobe of the specular family, whose
 * Kulla-Conty terms the table can hold. */
static int lobe_kc_candidate(const bsdf_lobe *l)
{
    const specular_state *s = &l->state.specular;
    return l->direct == LOBE_DIRECT_SPECULAR && !s->is_delta && s->ms_norm > 0;
}

/* The record layout of d's mixture; 0 when it does not fit. */
static int table_layout(bsdf_impl *d)
{
    int r = 1 + 3 * d->layer_count;  /* the EON term, then each layer's 1 - E */
    d->tab_p = r;
    r += d->count;
    r = (r + 3) & ~3;
    d->tab_pairs = 0;
    for (int k = 0; k < d->count; k++) {
        const bsdf_lobe *l = &d->lobes[k];
        for (int j = 0; j <= MAX_LAYERS; j++) {
            int used = l->joined ? j == JOINED
                                 : l->layered && j < d->layer_count && l->under[j];
            if (!used) continue;
            if (r + 4 <= DIR_TABLE_REC_MAX) { /* (else refused below) */
                d->tab_pair_dst[d->tab_pairs] = (unsigned char)(k * (MAX_LAYERS + 1) + j);
                d->tab_pair_src[d->tab_pairs++] = (unsigned char)r;
            }
            r += 4;
        }
    }
    /* the Kulla-Conty terms, when they fit (else the lobes keep their exact ones) */
    int kc = 0;
    for (int k = 0; k < d->count; k++) kc += lobe_kc_candidate(&d->lobes[k]);
    int kc_room = kc == 0 ? 0 : kc <= 2 ? 4 : 8;
    d->kc_count = kc <= MAX_KC && r + kc_room <= DIR_TABLE_REC_MAX ? kc : 0;
    d->tab_kc = r;
    if (d->kc_count > 0) r += kc_room;
    d->tab_rec = r;
    /* terms_from_table copies P[0 .. MTL_LOBE_REAL_COUNT) and the 3 layers'
     * 1 - E whatever the counts: they must lie within the record's room */
    return r <= DIR_TABLE_REC_MAX && d->tab_p + MTL_LOBE_REAL_COUNT <= DIR_TABLE_REC_MAX;
}

/* A Fresnel table (specular_fresnel_table) for each flat lobe of the
 * specular family whose table is within its tolerance. */
static void build_fresnel_tables(bsdf_impl *d)
{
    for (int k = 0; k < d->count && d->ftab_count < MAX_FRESNEL_TABLES; k++) {
        bsdf_lobe *l = &d->lobes[k];
        if (l->direct != LOBE_DIRECT_SPECULAR) continue; /* not the flat specular family */
        if (specular_fresnel_table(&l->state.specular, &d->ftab_own[d->ftab_count]))
            l->ftab = d->ftab_count++;
    }
}

/* Fill d->tab_own from terms_exact at the nodes; sets d->tabulated. */
static void build_table(bsdf_impl *d)
{
    d->tabulated = 0;
    d->tab_shared = NULL;
    if (d->count < 2) return; /* a lone lobe has no mixture terms */
    for (int k = 0; k < d->count; k++)
        if (LOBES(d)[k].bumped) return; /* its weight depends on the whole direction */
    if (!table_layout(d)) {
        d->kc_count = 0;
        return;
    }
    float share[MAX_KC][MTL_BSDF_TABLE_NODES]; /* q at the nodes */
    int slot = 0;
    for (int k = 0; k < d->count && slot < d->kc_count; k++) {
        bsdf_lobe *l = &d->lobes[k];
        if (!lobe_kc_candidate(l)) continue;
        /* (a zero row when it has no Kulla-Conty part after all: none is added) */
        (void)specular_ms_row_build(&l->state.specular, &d->ms_own[slot], share[slot]);
        l->kc_slot = slot;
        l->kc_norm = d->ms_own[slot++].norm;
    }
    memset(d->tab_own, 0, sizeof d->tab_own); /* the room past each record too */
    for (int n = 0; n < MTL_BSDF_TABLE_NODES; n++) {
        float mu = table_node_mu(n);
        dir_terms t;
        terms_exact(d, v3(sqrtf(1 - mu * mu), 0, mu), -1.0f, 1, &t);
        float *rec = d->tab_own + n * d->tab_rec;
        rec[0] = t.deficit;
        for (int j = 0; j < d->layer_count; j++) {
            rec[1 + 3 * j] = t.layer_out[j].r;
            rec[2 + 3 * j] = t.layer_out[j].g;
            rec[3 + 3 * j] = t.layer_out[j].b;
        }
        for (int k = 0; k < d->count; k++) rec[d->tab_p + k] = t.P[k];
        const layer_half *half = &t.half[0][0];
        for (int p = 0; p < d->tab_pairs; p++)
            memcpy(rec + d->tab_pair_src[p], half + d->tab_pair_dst[p], sizeof *half);
        for (int q = 0; q < d->kc_count; q++) {
            rec[d->tab_kc + 2 * q] = d->ms_own[q].g[n];
            rec[d->tab_kc + 2 * q + 1] = share[q][n];
        }
    }
    d->tabulated = 1;
}

/* dst[0 .. n) = a + f (b - a) for n = 4 (one SSE vector) or fewer, straight
 * from the table into the terms, so that no store is read back narrower or
 * misaligned (a store-forwarding stall, which an intermediate record had). */
static inline void lerp4(float *dst, const float *a, const float *b, float f)
{
#if defined(__SSE2__)
    __m128 va = _mm_loadu_ps(a), vb = _mm_loadu_ps(b);
    _mm_storeu_ps(dst, _mm_add_ps(va, _mm_mul_ps(_mm_set1_ps(f), _mm_sub_ps(vb, va))));
#else
    for (int o = 0; o < 4; o++) dst[o] = a[o] + f * (b[o] - a[o]);
#endif
}

static inline float lerp1(const float *a, const float *b, float f) { return *a + f * (*b - *a); }

_Static_assert(DIR_TABLE_REC_MAX % 4 == 0, "records are whole SSE vectors");
_Static_assert(sizeof(layer_half) == 4 * sizeof(float), "a half is 4 floats of a record");
_Static_assert(sizeof(rgb) == 3 * sizeof(float), "rgb is 3 floats");
_Static_assert(MTL_LOBE_REAL_COUNT == 10, "P is copied as 4 + 4 + 2 floats");

/* The records *a, *b around mu > 0 and the weight of *b. */
static inline float table_cell(const bsdf_impl *d, float mu, const float **a, const float **b)
{
    int i;
    float f = energy_cell(table_coord(mu), MTL_BSDF_TABLE_NODES, &i);
    *a = dir_table(d) + i * d->tab_rec;
    *b = *a + d->tab_rec;
    return f;
}

/* The terms of w (above the surface) interpolated from the table: the P and
 * layer parts in whole vectors as far as the counts need them (the entries
 * past count and layer_count, which no call reads, are left as they are; the
 * table is zeroed past its records, and a record's room lies inside tab_own),
 * one vector per half. A mixture without an EON lobe has a zero EON term in
 * every record, so it gets 0 without the lookup (the same value). */
static void terms_from_table(const bsdf_impl *d, vec3 w, dir_terms *t)
{
    const float *a, *b;
    float f = table_cell(d, w.z, &a, &b);
    t->w = w;
    t->deficit = d->eon >= 0 ? lerp1(a, b, f) : 0.0f;
    float *lo = &t->layer_out[0].r; /* 9 floats: 1 - E of the 3 layers */
    if (d->layer_count > 0) lerp4(lo, a + 1, b + 1, f);
    if (d->layer_count > 1) lerp4(lo + 4, a + 5, b + 5, f);
    if (d->layer_count > 2) lo[8] = lerp1(a + 9, b + 9, f);
    int p = d->tab_p;
    lerp4(t->P, a + p, b + p, f);
    if (d->count > 4) {
        lerp4(t->P + 4, a + p + 4, b + p + 4, f);
        t->P[8] = lerp1(a + p + 8, b + p + 8, f);
        t->P[9] = lerp1(a + p + 9, b + p + 9, f);
    }
    if (d->kc_count > 0) lerp4(t->kc, a + d->tab_kc, b + d->tab_kc, f);
    if (d->kc_count > 2) lerp4(t->kc + 4, a + d->tab_kc + 4, b + d->tab_kc + 4, f);
    t->halves = d->layer_count > 0;
    float *half = &t->half[0][0].h.r;
    for (int q = 0; q < d->tab_pairs; q++) {
        int src = d->tab_pair_src[q];
        lerp4(half + 4 * d->tab_pair_dst[q], a + src, b + src, f);
    }
}

/* The terms of the local unit direction w into *t: from the table when d
 * has one and w is above the surface (known is then not used: the table's
 * EON term is the one every call sees), else terms_exact. */
static inline void terms_of(const bsdf_impl *d, vec3 w, float known, int need_eval, dir_terms *t)
{
    if (d->tabulated && w.z > 0)
        terms_from_table(d, w, t);
    else
        terms_exact(d, w, known, need_eval, t);
}

/* The Kulla-Conty terms of w (dir_terms.kc) alone, as terms_of gives them. */
static void kc_terms(const bsdf_impl *d, vec3 w, float kc[2 * MAX_KC + 2])
{
    memset(kc, 0, (2 * MAX_KC + 2) * sizeof *kc);
    if (!(d->tabulated && w.z > 0)) return;
    const float *a, *b;
    float f = table_cell(d, w.z, &a, &b);
    lerp4(kc, a + d->tab_kc, b + d->tab_kc, f);
    if (d->kc_count > 2) lerp4(kc + 4, a + d->tab_kc + 4, b + d->tab_kc + 4, f);
}

/* a and b have the same bits (memcmp's answer, compared in registers). */
static inline int same_bits(mtl_vec3 a, mtl_vec3 b)
{
    uint32_t x[3], y[3];
    memcpy(x, &a, sizeof x);
    memcpy(y, &b, sizeof y);
    return ((x[0] ^ y[0]) | (x[1] ^ y[1]) | (x[2] ^ y[2])) == 0;
}

/* The terms of the world direction wo: mtl_bsdf_set_wo's when wo has the same
 * bits, else computed into *own. NULL when wo is zero or not finite. */
static inline const dir_terms *wo_terms(const bsdf_impl *d, mtl_vec3 wo, int need_eval,
                                 dir_terms *own)
{
    if (d->cache.valid && same_bits(wo, d->cache.wo))
        return d->cache.usable ? &d->cache.terms : NULL;
    vec3 lo;
    if (!to_local(d, wo, &lo)) return NULL;
    terms_of(d, lo, -1.0f, need_eval, own);
    return own;
}

/* The lobe whose slice of [0, 1) holds *u0, and *u0 remapped to [0, 1)
 * inside that slice, so the lobe can reuse it: u' = (u0 - cdf_lo) / P_k. */
static int pick_lobe(const float P[MTL_LOBE_REAL_COUNT], int count, float *u0)
{
    float lo = 0.0f;
    int k = 0;
    while (k < count - 1 && *u0 >= lo + P[k]) lo += P[k++];
    float remapped = (*u0 - lo) / P[k];
    *u0 = clampf_nan(remapped, 0.0f, ONE_MINUS_EPSILON, 0.0f);
    return k;
}

/* ------------------------------------------------------------ setup -- */

static rgb sanitize_rgb(rgb c)
{
    return rgb_make(sanitize_nonneg(c.r), sanitize_nonneg(c.g), sanitize_nonneg(c.b));
}

/* Both result structs keep the value and the pdf side by side, so that
 * put_result can store them in one move. */
_Static_assert(offsetof(mtl_bsdf_eval_result, pdf) == offsetof(mtl_bsdf_eval_result, value) + 12,
               "eval result: pdf after the value");
_Static_assert(offsetof(mtl_bsdf_sample_result, pdf) ==
                   offsetof(mtl_bsdf_sample_result, value) + 12,
               "sample result: pdf after the value");

/* The value f and the pdfs sanitised (sanitize_rgb, sanitize_nonneg) into
 * *value, *pdf_out and *pdf_rev_out. With SSE the value and the pdf, which
 * both result structs keep side by side (pdf_out == value + 12 bytes,
 * asserted above), take one compare-and-mask and one store: the same numbers
 * (a -0 stays -0, as sanitize_nonneg keeps it) without a branch. */
static inline void put_result(mtl_rgb *value, float *pdf_out, float *pdf_rev_out, rgb f,
                              float pdf, float pdf_rev)
{
#if defined(__SSE2__)
    (void)pdf_out;
    __m128 x = _mm_setr_ps(f.r, f.g, f.b, pdf);
    __m128 ok = _mm_and_ps(_mm_cmpge_ps(x, _mm_setzero_ps()), _mm_cmple_ps(x, _mm_set1_ps(3.0e38f)));
    _mm_storeu_ps((float *)(void *)value, _mm_and_ps(ok, x));
#else
    *value = sanitize_rgb(f);
    *pdf_out = sanitize_nonneg(pdf);
#endif
    *pdf_rev_out = sanitize_nonneg(pdf_rev);
}

static mtl_bsdf_options sanitize_options(const mtl_bsdf_options *opt)
{
    mtl_bsdf_options o;
    memset(&o, 0, sizeof o);
    if (!opt) return o;
    if (opt->selection == MTL_SELECT_ALBEDO || opt->selection == MTL_SELECT_UNIFORM)
        o.selection = opt->selection;
    o.no_mis = opt->no_mis != 0;
    if (opt->mode == MTL_TRANSPORT_IMPORTANCE) o.mode = MTL_TRANSPORT_IMPORTANCE;
    return o;
}

static int lobe_is_specular(int kind);

/* Append lobe `kind` to d's list when its setup says it can contribute. */
static void add_lobe(bsdf_impl *d, int kind, const mtl_params *p)
{
    bsdf_lobe *l = &d->lobes[d->count];
    l->kind = kind;
    l->ftab = -1;
    l->kc_slot = -1;
    l->kc_norm = 0;
    l->flags = lobe_setup(l, p);
    if (l->flags == 0) return;
    l->direct = (unsigned char)(kind == MTL_LOBE_DIFFUSE ? LOBE_DIRECT_DIFFUSE
                                : lobe_is_specular(kind) && !l->bumped ? LOBE_DIRECT_SPECULAR
                                                                       : LOBE_DIRECT_NONE);
    l->has_density = (l->flags & (MTL_BSDF_DIFFUSE | MTL_BSDF_GLOSSY)) != 0;
    l->fixed_weight = 1.0f;
    if (d->opt.selection == MTL_SELECT_ALBEDO) l->fixed_weight = sanitize_nonneg(lobe_albedo(l));
    d->density_count += l->has_density;
    if (kind == MTL_LOBE_DIFFUSE) d->diffuse = d->count;
    if (kind == MTL_LOBE_CLEARCOAT && (l->state.specular.absorption.r > 0 ||
                                       l->state.specular.absorption.g > 0 ||
                                       l->state.specular.absorption.b > 0))
        d->coat = d->count;
    d->count++;
}

/* A lobe's spread for layer_factor: 1 for the diffuse-like forms, the
 * layer_beta of its width for the glossy ones (the specular family, glass,
 * iridescence), 0 for a delta lobe. */
static float lobe_beta(const bsdf_lobe *l)
{
    const microfacet *m = NULL;
    int delta = 0;
    switch (l->kind) {
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_CLEARCOAT:
        m = &l->state.specular.mf, delta = l->state.specular.is_delta;
        break;
    case MTL_LOBE_GLASS: m = &l->state.glass.mf, delta = l->state.glass.is_delta; break;
    case MTL_LOBE_IRIDESCENCE:
        m = &l->state.iridescence.mf, delta = l->state.iridescence.is_delta;
        break;
    default: return 1;
    }
    return delta ? 0 : layer_beta(sqrtf(m->alpha_x * m->alpha_y));
}

/* One of the three lobes of the specular family (specular_state). */
static int lobe_is_specular(int kind)
{
    return kind == MTL_LOBE_SPECULAR || kind == MTL_LOBE_ROUGH_SPECULAR ||
           kind == MTL_LOBE_CLEARCOAT;
}

/* The microfacet of a glossy, non-delta lobe of the specular family or the
 * iridescence, else NULL. */
static const microfacet *lobe_microfacet(const bsdf_lobe *l)
{
    switch (l->kind) {
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR:
    case MTL_LOBE_CLEARCOAT:
        return l->state.specular.is_delta ? NULL : &l->state.specular.mf;
    case MTL_LOBE_IRIDESCENCE:
        return l->state.iridescence.is_delta ? NULL : &l->state.iridescence.mf;
    default: return NULL;
    }
}

/* The transfer slice of a glossy reflection lobe beneath a layer (the
 * specular family and iridescence, not delta); 0 for the others, which use
 * the beta law (1 for diffuse-like lobes: Kelemen's form). */
static int lobe_transfer(const bsdf_lobe *l, transfer_slice *out)
{
    const microfacet *m = lobe_microfacet(l);
    if (!m) return 0;
    *out = layer_transfer_slice(m->ndf, sqrtf(m->alpha_x * m->alpha_y));
    return 1;
}

/* A lobe's average albedo per channel for the coat darkening: the diffuse
 * colour; for a specular lobe its average Fresnel (specular_energy's
 * average where it has one). Returns 0 for the other lobes (no darkening). */
static int lobe_albedo_rgb(const bsdf_lobe *l, rgb *out)
{
    switch (l->kind) {
    case MTL_LOBE_DIFFUSE: *out = l->state.diffuse.albedo; return 1;
    case MTL_LOBE_SUBSURFACE: *out = l->state.subsurface.albedo; return 1;
    case MTL_LOBE_SPECULAR:
    case MTL_LOBE_ROUGH_SPECULAR: *out = specular_average_fresnel(&l->state.specular); return 1;
    default: return 0;
    }
}

/* The attenuating layers (a clearcoat or specular with atten > 0, top
 * first) and, for every lobe, which of them it lies beneath (layering.c). */
static void find_layers(bsdf_impl *d)
{
    static const int order[MAX_LAYERS] = {MTL_LOBE_CLEARCOAT, MTL_LOBE_SPECULAR,
                                          MTL_LOBE_ROUGH_SPECULAR};
    for (int k = 0; k < d->count; k++) {
        bsdf_lobe *l = &d->lobes[k];
        l->layered = l->joined = 0;
        l->layer_index = l->dark_layer = -1;
    }
    for (int r = 0; r < MAX_LAYERS; r++)
        for (int k = 0; k < d->count; k++)
            if (LOBES(d)[k].kind == order[r] && LOBES(d)[k].state.specular.atten > 0)
                d->layer[d->layer_count++] = k;
    if (d->layer_count == 0) return; /* compensation off: nothing below costs anything */
    int needs_nodes[MAX_LAYERS] = {0, 0, 0};
    /* 1 - E of each layer at the transfer nodes (layer_transfer_node_mu): the
     * solve's input, needed at setup only */
    rgb layer_nodes[MAX_LAYERS][ENERGY_N_TRANSFER_NODES];
    for (int k = 0; k < d->count; k++) {
        bsdf_lobe *l = &d->lobes[k];
        int darkened = 0;
        for (int j = 0; j < MAX_LAYERS; j++) {
            l->under[j] = j < d->layer_count &&
                          layer_covers(LOBES(d)[d->layer[j]].kind, l->kind);
            if (!l->under[j]) continue;
            l->layered = 1;
            darkened |= LOBES(d)[d->layer[j]].state.specular.k_rough > 0;
        }
        if (!l->layered) continue;
        l->beta = lobe_beta(l);
        l->has_transfer = lobe_transfer(l, &l->transfer);
        /* only beneath a darkening layer (k_rough > 0) is the albedo used: a
         * conductor's average Fresnel is a 16-point quadrature */
        l->has_albedo = darkened && lobe_albedo_rgb(l, &l->albedo);
        for (int j = 0; l->has_albedo && lobe_is_specular(l->kind) && j < d->layer_count; j++)
            if (l->under[j] && LOBES(d)[d->layer[j]].state.specular.k_rough > 0)
                layer_under_coat(&LOBES(d)[d->layer[j]].state.specular, &l->state.specular);
        for (int j = 0; j < d->layer_count; j++)
            needs_nodes[j] |= l->has_transfer && l->under[j];
        /* joined: every layer above at full strength, at most one darkening */
        l->joined = 1;
        for (int j = 0; j < d->layer_count; j++) {
            const specular_state *c = &d->lobes[d->layer[j]].state.specular;
            if (!l->under[j]) continue;
            if (c->atten != 1) l->joined = 0;
            if (l->has_albedo && c->k_rough > 0) {
                if (l->dark_layer >= 0) l->joined = 0;
                l->dark_layer = j;
            }
        }
    }
    for (int j = 0; j < d->layer_count; j++) {
        d->lobes[d->layer[j]].layer_index = j;
        rgb *row = d->layer_row[j];
        d->layer_rowed[j] = specular_energy_row(&LOBES(d)[d->layer[j]].state.specular, row);
        for (int i = 0; d->layer_rowed[j] && i < ENERGY_N_MU; i++)
            row[i] = rgb_make(1 - row[i].r, 1 - row[i].g, 1 - row[i].b);
        for (int n = 0; needs_nodes[j] && n < ENERGY_N_TRANSFER_NODES; n++)
            layer_nodes[j][n] = layer_out_at(d, j, layer_transfer_node_mu(n));
    }
    d->scaling_count = 0;
    for (int k = 0; k < d->count; k++) {
        bsdf_lobe *l = &d->lobes[k];
        for (int j = 0; j < MAX_LAYERS; j++) {
            l->g_slot[j] = -1;
            if (!l->layered || !l->has_transfer || j >= d->layer_count ||
                !l->under[j] || d->scaling_count >= MAX_SCALINGS)
                continue;
            int slot = d->scaling_count++;
            l->g_slot[j] = (signed char)slot;
            layer_solve_scaling(&l->transfer, layer_nodes[j], d->scaling[slot]);
            const specular_state *coat = &LOBES(d)[d->layer[j]].state.specular;
            const microfacet *m = lobe_microfacet(l);
            d->trapped[slot] = l->has_albedo && coat->k_rough > 0 && m;
            if (d->trapped[slot])
                layer_trap_row(coat, &l->state.specular, m, &l->transfer, layer_nodes[j],
                               d->scaling[slot], d->trap[slot], &l->albedo);

        }
    }
    for (int k = 0; k < d->count; k++) { /* the albedo is final (layer_trap_row's b) */
        bsdf_lobe *l = &d->lobes[k];
        l->dark_rho = rgb_make(clampf(l->albedo.r, 0, 1), clampf(l->albedo.g, 0, 1),
                               clampf(l->albedo.b, 0, 1));
        l->dark_grey = (unsigned char)(l->albedo.r == l->albedo.g && l->albedo.g == l->albedo.b);
    }
}

/* Set up b for block at sp; see mtl/bsdf.h. */
int mtl_bsdf_setup(mtl_bsdf *b, const mtl_block *block, const mtl_shading_point *sp,
                   const mtl_bsdf_options *opt)
{
    if (!b) return 0;
    bsdf_impl *d = impl(b);
    d->opt = sanitize_options(opt);
    d->count = 0;
    d->density_count = 0;
    d->coat = -1;
    d->diffuse = d->eon = -1;
    d->lambert = 0;
    d->lone_specular = LONE_NONE;
    d->layer_count = 0;
    d->scaling_count = 0;
    d->tabulated = 0;
    d->tab_shared = NULL;
    d->lobes_shared = NULL;
    d->ftab_count = 0;
    d->ftab_shared = NULL;
    d->kc_count = 0;
    d->ms_shared = NULL;
    d->cache.valid = 0;
    if (!block || !sp || !build_frame(d, sp)) return 0;
    uint32_t active = block->active_lobes;
    const mtl_params *params = &block->params;
    mtl_params varied; /* a pattern program's values at sp (mtl/pattern.h) */
    if (block->program.op_count != 0) {
        (void)mtl_pattern_run(block, sp, opt ? opt->textures : NULL, &varied);
        active &= mtl_block_compute_active(&varied);
        params = &varied;
    }
    for (int kind = 0; kind < MTL_LOBE_REAL_COUNT && (active >> kind) != 0; kind++)
        if (active & (1u << kind)) add_lobe(d, kind, params);
    if (d->diffuse >= 0 && LOBES(d)[d->diffuse].state.diffuse.sigma > 0) d->eon = d->diffuse;
    find_layers(d);
    if (d->count == 1 && d->diffuse == 0 && d->eon < 0) {
        d->lambert = 1; /* what diffuse_eval's value is, sanitised as eval_into does */
        d->lambert_value = sanitize_rgb(rgb_scale(LOBES(d)[0].state.diffuse.albedo, MTL_INV_PI));
    }
    if (d->count == 1 && LOBES(d)[0].direct == LOBE_DIRECT_SPECULAR && !LOBES(d)[0].layered) {
        const specular_state *ss = &LOBES(d)[0].state.specular;
        d->lone_specular = !ss->is_delta && !(ss->ms_norm > 0) ? LONE_VISIBLE : LONE_SPECULAR;
    }
    if (opt && opt->tabulate) {
        build_fresnel_tables(d);
        build_table(d);
    }
    return d->count;
}

/* What lies between the frame and the lobe list of p, into d. In 16-byte
 * moves rather than memcpy: for its few hundred bytes GCC emits `rep movsq`, whose start-up
 * cost on x86 is several times the moves' (perf: a quarter of
 * mtl_bsdf_setup_from). */
static inline void copy_header(bsdf_impl *d, const bsdf_impl *p)
{
    /* from opt on: the frame before it is set by build_frame, or unused
     * after a failed set-up (set_empty) */
    enum { HEADER = offsetof(bsdf_impl, lobes) };
    unsigned char *t = (unsigned char *)d;
    const unsigned char *s = (const unsigned char *)p;
    size_t i = offsetof(bsdf_impl, opt);
#if defined(__SSE2__)
    for (; i + 16 <= HEADER; i += 16)
        _mm_storeu_si128((__m128i *)(void *)(t + i), _mm_loadu_si128((const __m128i *)(const void *)(s + i)));
#endif
    if (i < HEADER) memcpy(t + i, s + i, HEADER - i);
}

/* d shades nothing (a failed set-up): no lobe, and none of the lone-lobe
 * paths that eval and sample take before they look at the count. */
static void set_empty(bsdf_impl *d)
{
    d->count = d->density_count = 0;
    d->lambert = 0;
    d->lone_specular = LONE_NONE;
    d->cache.valid = 0;
}

/* Set up b from a prepared BSDF; see mtl/bsdf.h. Only the used part is
 * copied: the header after the frame (which is built here), the lobes and
 * energy rows in use. */
int mtl_bsdf_setup_from(mtl_bsdf *b, const mtl_bsdf *prepared, const mtl_shading_point *sp)
{
    if (!b) return 0;
    bsdf_impl *d = impl(b);
    if (!prepared || !sp || impl_const(prepared)->count <= 0) {
        set_empty(d);
        return 0;
    }
    const bsdf_impl *p = impl_const(prepared);
    if (d != p) {
        copy_header(d, p);
        if (p->tabulated) {
            /* the lobes and the table are read where they are; the rows serve
             * only terms_exact above the surface, which the table replaces */
            d->tab_shared = dir_table(p);
            d->lobes_shared = LOBES(p);
            d->ms_shared = MS_ROWS(p);
        } else {
            memcpy(d->lobes, p->lobes, (size_t)p->count * sizeof(bsdf_lobe));
            memcpy(d->layer_row, p->layer_row, (size_t)p->layer_count * sizeof d->layer_row[0]);
            memcpy(d->scaling, p->scaling, (size_t)p->scaling_count * sizeof d->scaling[0]);
            memcpy(d->trap, p->trap, (size_t)p->scaling_count * sizeof d->trap[0]);
        }
        if (p->ftab_count > 0) d->ftab_shared = FTABS(p); /* read where they are */
    }
    d->cache.valid = 0;
    if (!build_frame(d, sp)) {
        set_empty(d);
        return 0;
    }
    return d->count;
}

/* See mtl/bsdf.h. */
int mtl_bsdf_is_tabulated(const mtl_bsdf *b)
{
    return b && (impl_const(b)->tabulated || impl_const(b)->ftab_count > 0);
}

/* Compute what depends on wo alone once; see mtl/bsdf.h. */
void mtl_bsdf_set_wo(mtl_bsdf *b, mtl_vec3 wo)
{
    bsdf_impl *d = impl(b);
    d->cache.valid = 0;
    if (d->count == 0) return;
    vec3 lo;
    d->cache.usable = to_local(d, wo, &lo);
    if (d->cache.usable) terms_of(d, lo, -1.0f, 1, &d->cache.terms);
    d->cache.wo = wo;
    d->cache.valid = 1;
}

/* ------------------------------------------------------------- eval -- */

/* The clearcoat is the top layer (PxrSurface: "a top glazed layer"): light
 * reaching any other lobe crosses it on the way in and out, so every other
 * lobe's value is multiplied by the coat's Beer-Lambert transmittance
 * exp(-sigma d (1/mu_i' + 1/mu_o')) (REFERENCES.md sec. 4). Returns 0 when
 * lobe k needs no factor, else 1 with the factor in *t. */
static int coat_factor(const bsdf_impl *d, int k, vec3 wo, vec3 wi, rgb *t)
{
    if (d->coat < 0 || k == d->coat) return 0;
    *t = specular_coat_transmittance(&LOBES(d)[d->coat].state.specular, wo, wi);
    return 1;
}

/* layer_coat_darkening(k_o, k_i, &l->albedo) with the albedo's clamp and
 * grey test made at setup (dark_rho, dark_grey): the same arithmetic. */
static inline rgb joined_darkening(const bsdf_lobe *l, float k_o, float k_i)
{
    float k = k_o * k_i;
    if (k_o < 0 || k_i < 0) return layer_trapped_darkening(k, &l->albedo);
    const rgb *r = &l->dark_rho;
    if (l->dark_grey) return rgb_gray(layer_darkening_unit(k, r->g));
    return rgb_make(layer_darkening_unit(k, r->r), layer_darkening_unit(k, r->g),
                    layer_darkening_unit(k, r->b));
}

/* The product of the layer factors (layering.c) of lobe k for the
 * directions of o and i. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline rgb layer_product(const bsdf_impl *d, int k, const dir_terms *o, const dir_terms *i)
{
    rgb a = rgb_gray(1);
    int both_top = o->halves && i->halves;
    const bsdf_lobe *L = LOBES(d), *l = &L[k];
    if (both_top && l->joined) { /* the layers' factors h_o h_i d with strength 1, at once */
        const layer_half *ho = &o->half[k][JOINED], *hi = &i->half[k][JOINED];
        a = rgb_mul(ho->h, hi->h);
        if (l->dark_layer >= 0) a = rgb_mul(a, joined_darkening(l, ho->k, hi->k));
        return rgb_make(sanitize_nonneg(a.r), sanitize_nonneg(a.g), sanitize_nonneg(a.b));
    }
    for (int j = 0; j < d->layer_count; j++) {
        if (!l->under[j]) continue;
        a = rgb_mul(a, layer_join(&L[d->layer[j]].state.specular, o->layer_out[j],
                                  i->layer_out[j], both_top, &o->half[k][j], &i->half[k][j],
                                  l->has_albedo ? &l->albedo : NULL));
    }
    return a;
}

/* Where mixture_sums writes: straight into the caller's result record, so
 * that no temporary is copied through memory. lobe_value may be NULL. */
typedef struct mixture_out {
    rgb *value;      /* as put_result's arguments */
    float *pdf, *pdf_rev;
    rgb *lobe_value; /* [MTL_LOBE_REAL_COUNT], by mtl_lobe */
} mixture_out;

/* The sums over the lobes with a density (delta lobes give nothing):
 * value = sum f_j(wo, wi), pdf = sum P_j(wo) p_j(wi | wo) and pdf_rev =
 * sum P_j(wi) p_j(wo | wi), P from select_probabilities (REFERENCES.md sec. 13),
 * here in the dir_terms o of wo and i of wi. Lobe `skip` (or -1) is taken
 * from *known instead of being evaluated again. */
static inline void mixture_sums(const bsdf_impl *d, const dir_terms *o, const dir_terms *i,
                                int skip, const lobe_eval *known, const mixture_out *out)
{
    const bsdf_lobe *L = LOBES(d);
    /* The lobes' calls first, then their factors, then the sums (in the same
     * order, so the same bits): no running sum is live across a call, where
     * every SSE register would be spilled and reloaded. */
    lobe_eval e[MTL_LOBE_REAL_COUNT];
    for (int k = 0; k < d->count; k++) {
        if (!L[k].has_density) continue;
        /* lobe_eval_at written out: with the call GCC makes this loop about
         * 2 % slower (a McQueen vertex, callgrind +1.3 % instructions) */
        if (k == skip)
            e[k] = *known;
        else if (L[k].direct == LOBE_DIRECT_SPECULAR && L[k].kc_slot >= 0)
            specular_eval_tab(&L[k].state.specular, lobe_ftab(d, &L[k]), o->w, i->w,
                              &o->kc[2 * L[k].kc_slot], &i->kc[2 * L[k].kc_slot], L[k].kc_norm,
                              &e[k]);
        else if (L[k].direct == LOBE_DIRECT_SPECULAR)
            specular_eval_ft(&L[k].state.specular, lobe_ftab(d, &L[k]), o->w, i->w, d->opt.mode,
                             &e[k]);
        else if (L[k].direct == LOBE_DIRECT_DIFFUSE)
            diffuse_eval_deficit(&L[k].state.diffuse, o->w, i->w, o->deficit, i->deficit, &e[k]);
        else
            lobe_eval_call(&L[k], lobe_ftab(d, &L[k]), o->w, i->w, o->deficit, i->deficit,
                           d->opt.mode, &e[k]);
    }
    rgb coat_t = rgb_gray(1);
    int coated = coat_factor(d, -1, o->w, i->w, &coat_t);
    if (coated || d->layer_count > 0) /* (a plastic has neither) */
        for (int k = 0; k < d->count; k++) {
            if (!L[k].has_density) continue;
            if (coated && k != d->coat) e[k].f = rgb_mul(e[k].f, coat_t);
            if (L[k].layered) e[k].f = rgb_mul(e[k].f, layer_product(d, k, o, i));
        }
    rgb value = {0, 0, 0};
    float pdf = 0.0f, pdf_rev = 0.0f;
    for (int k = 0; k < d->count; k++) {
        if (!L[k].has_density) continue;
        if (out->lobe_value) out->lobe_value[L[k].kind] = sanitize_rgb(e[k].f);
        value = rgb_add(value, e[k].f);
        pdf += o->P[k] * e[k].pdf;
        pdf_rev += i->P[k] * e[k].pdf_rev;
    }
    put_result(out->value, out->pdf, out->pdf_rev, value, pdf, pdf_rev);
}

static void zero_eval_result(mtl_bsdf_eval_result *out)
{
    out->value = rgb_gray(0);
    out->pdf = out->pdf_reverse = 0;
}

/* The local cosine of the world direction w, as to_local would give it; 0
 * (below every lobe) when w is zero or not finite. */
static inline float local_cos(const bsdf_impl *d, vec3 w)
{
    w = unit(w);
#if defined(__SSE2__)
    return v3_dot(w, v3(d->frame_col[0][2], d->frame_col[1][2], d->frame_col[2][2]));
#else
    return v3_dot(w, d->normal);
#endif
}

/* A lone Lambert lobe: diffuse_eval needs only the two cosines, and its
 * value was worked out at setup (REFERENCES.md sec. 6: sigma = 0). The
 * same results as the general path, bit for bit. */
static inline void lambert_eval(const bsdf_impl *d, mtl_vec3 wo, mtl_vec3 wi,
                                mtl_bsdf_eval_result *out, rgb *lobe_value)
{
    float co = local_cos(d, wo), ci = local_cos(d, wi);
    if (!(co > 0 && ci > 0)) {
        zero_eval_result(out);
        return;
    }
    out->value = d->lambert_value;
    out->pdf = ci * MTL_INV_PI;
    out->pdf_reverse = co * MTL_INV_PI;
    if (lobe_value) lobe_value[MTL_LOBE_DIFFUSE] = out->value;
}

/* A lone lobe: its selection probability is 1 both ways, so the sums are
 * the lobe itself. */
static void eval_single(const bsdf_impl *d, mtl_vec3 wo, mtl_vec3 wi, mtl_bsdf_eval_result *out,
                        rgb *lobe_value)
{
    const bsdf_lobe *L = LOBES(d);
    vec3 lo, li;
    if (d->density_count == 0 || !to_local(d, wo, &lo) || !to_local(d, wi, &li)) {
        zero_eval_result(out);
        return;
    }
    float d_o = 0.0f, d_i = 0.0f;
    if (d->eon >= 0) {
        d_o = diffuse_deficit(&L[0].state.diffuse, lo.z);
        d_i = diffuse_deficit(&L[0].state.diffuse, li.z);
    }
    lobe_eval e;
    lobe_eval_at(d, &L[0], lo, li, d_o, d_i, &e);
    put_result(&out->value, &out->pdf, &out->pdf_reverse, e.f, e.pdf, e.pdf_rev);
    if (lobe_value) lobe_value[L[0].kind] = out->value;
}

/* Several lobes: the mixture sums with the terms of both directions. */
static void eval_mixture(const bsdf_impl *d, mtl_vec3 wo, mtl_vec3 wi, mtl_bsdf_eval_result *out,
                         rgb *lobe_value)
{
    vec3 li;
    dir_terms own_o, ti;
    const dir_terms *o;
    if (d->density_count == 0 || !(o = wo_terms(d, wo, 1, &own_o)) || !to_local(d, wi, &li)) {
        zero_eval_result(out);
        return;
    }
    terms_of(d, li, -1.0f, 1, &ti);
    mixture_out m = {&out->value, &out->pdf, &out->pdf_reverse, lobe_value};
    mixture_sums(d, o, &ti, -1, NULL, &m);
}

/* The whole evaluation; lobe_value (or NULL) gets each lobe's share. The
 * three cases are separate functions so that the lone Lambert lobe, inlined
 * here, does not pay for the stack frame of the mixture. */
static inline void eval_into(const bsdf_impl *d, mtl_vec3 wo, mtl_vec3 wi,
                             mtl_bsdf_eval_result *out, rgb *lobe_value)
{
    if (d->lambert)
        lambert_eval(d, wo, wi, out, lobe_value);
    else if (d->count == 1)
        eval_single(d, wo, wi, out, lobe_value);
    else
        eval_mixture(d, wo, wi, out, lobe_value);
}

/* Evaluate the BSDF for (wo, wi); see mtl/bsdf.h. */
void mtl_bsdf_eval(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi, mtl_bsdf_eval_result *out)
{
    eval_into(impl_const(b), wo, wi, out, NULL);
}

/* Evaluate the BSDF and each lobe's share; see mtl/bsdf.h. */
void mtl_bsdf_eval_lobes(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi, mtl_bsdf_eval_result *out,
                         mtl_rgb lobe_value[MTL_LOBE_REAL_COUNT])
{
    for (int k = 0; k < MTL_LOBE_REAL_COUNT; k++) lobe_value[k] = rgb_gray(0);
    eval_into(impl_const(b), wo, wi, out, lobe_value);
}

/* The pdf of sampling wi from wo; see mtl/bsdf.h. */
float mtl_bsdf_pdf(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi)
{
    const bsdf_impl *d = impl_const(b);
    const bsdf_lobe *L = LOBES(d);
    vec3 lo, li;
    if (d->count == 1) { /* P = 1; 0 + x as the sum below gives it (-0 becomes +0) */
        if (d->density_count == 0) return 0;
        if (d->lambert) {
            float co = local_cos(d, wo), ci = local_cos(d, wi);
            return sanitize_nonneg(0.0f + ((co > 0 && ci > 0) ? ci * MTL_INV_PI : 0));
        }
        if (!to_local(d, wo, &lo) || !to_local(d, wi, &li)) return 0;
        return sanitize_nonneg(0.0f + lobe_pdf_call(&L[0], lo, li, d->opt.mode));
    }
    dir_terms own;
    const dir_terms *o;
    if (d->density_count == 0 || !(o = wo_terms(d, wo, 0, &own)) || !to_local(d, wi, &li))
        return 0;
    float pdf = 0.0f, kc_i[2 * MAX_KC + 2];
    if (d->kc_count > 0) kc_terms(d, li, kc_i);
    for (int k = 0; k < d->count; k++) {
        const bsdf_lobe *l = &L[k];
        if (!l->has_density) continue;
        if (l->kc_slot >= 0) {
            lobe_eval e;
            int q = 2 * l->kc_slot;
            specular_eval_tab(&l->state.specular, lobe_ftab(d, l), o->w, li, &o->kc[q], &kc_i[q],
                              l->kc_norm, &e);
            pdf += o->P[k] * e.pdf;
        } else {
            pdf += o->P[k] * lobe_pdf_call(l, o->w, li, d->opt.mode);
        }
    }
    return sanitize_nonneg(pdf);
}

/* Selection probabilities for wo; see mtl/bsdf.h. */
void mtl_bsdf_lobe_probabilities(const mtl_bsdf *b, mtl_vec3 wo,
                                 float prob[MTL_LOBE_REAL_COUNT])
{
    for (int k = 0; k < MTL_LOBE_REAL_COUNT; k++) prob[k] = 0.0f;
    const bsdf_impl *d = impl_const(b);
    dir_terms own;
    const dir_terms *o;
    if (d->count == 0 || !(o = wo_terms(d, wo, 0, &own))) return;
    for (int k = 0; k < d->count; k++) prob[LOBES(d)[k].kind] = o->P[k];
}

/* ----------------------------------------------------------- sample -- */

/* Fill *out from the lobe sample s of lobe k (o: the terms of wo; d_i: the
 * EON term of s->wi when the lobe gave it, else negative): a delta event or
 * no MIS keeps the lobe's own value with the pdf times the selection
 * probabilities (from wo forward, from wi in reverse, course notes sec. 3.1);
 * with MIS a non-delta event gets the whole mixture. */
static void finish_sample(const bsdf_impl *d, const dir_terms *o, int k, const lobe_sample *s,
                          float d_i, mtl_bsdf_sample_result *out)
{
    const bsdf_lobe *L = LOBES(d);
    /* A lone lobe is its own mixture: the sums would give back s itself. */
    int alone = (s->flags & MTL_BSDF_SPECULAR) || d->opt.no_mis || d->count == 1;
    dir_terms ti;
    if (alone && d->count == 1)
        ti.P[0] = 1.0f; /* select_probabilities of a lone lobe, without its terms */
    else
        terms_of(d, s->wi, d_i, !alone || L[k].layered, &ti);
    lobe_eval known = {s->f, s->pdf, s->pdf_rev};
    if (d->tabulated && k == d->eon && s->wi.z > 0) {
        /* the lobe's value used the exact EON term of wi; eval will see the
         * table's, so the sample takes that one too */
        lobe_eval_at(d, &L[k], o->w, s->wi, o->deficit, ti.deficit, &known);
    }
    if (L[k].kc_slot >= 0) {
        /* the sampler gave the single-scattering record (specular_sample_tab,
         * never a delta event) */
        int q = 2 * L[k].kc_slot;
        specular_add_ms_tab(&L[k].state.specular, o->w, s->wi, &o->kc[q], &ti.kc[q],
                            L[k].kc_norm, &known);
    }
    if (alone) {
        rgb t, f = known.f;
        if (coat_factor(d, k, o->w, s->wi, &t)) f = rgb_mul(f, t);
        if (L[k].layered) f = rgb_mul(f, layer_product(d, k, o, &ti));
        put_result(&out->value, &out->pdf, &out->pdf_reverse, f, o->P[k] * known.pdf,
                   ti.P[k] * known.pdf_rev);
        return;
    }
    mixture_out m = {&out->value, &out->pdf, &out->pdf_reverse, NULL};
    mixture_sums(d, o, &ti, k, &known, &m);
}

/* u clamped to [0, 1) for the lobe samplers, NaN to 0: clampf_nan(u[i], 0,
 * ONE_MINUS_EPSILON, 0), with SSE in one compare, mask and minimum. uu has
 * room for four. */
static inline void clamp_u(const float u[3], float uu[4])
{
#if defined(__SSE2__)
    __m128 x = _mm_setr_ps(u[0], u[1], u[2], 0.0f);
    x = _mm_and_ps(_mm_cmpge_ps(x, _mm_setzero_ps()), x); /* NaN and x < 0 to +0 */
    _mm_storeu_ps(uu, _mm_min_ps(x, _mm_set1_ps(ONE_MINUS_EPSILON)));
#else
    for (int i = 0; i < 3; i++) uu[i] = clampf_nan(u[i], 0.0f, ONE_MINUS_EPSILON, 0.0f);
#endif
}

/* A lone flat lobe of the specular family (bsdf_impl.lone_specular): what
 * the general path below gives it, bit for bit, without the mixture's
 * bookkeeping. Its selection probability is 1 both ways; it is the top
 * layer, so no coat or layer factor applies. */
#if defined(__GNUC__)
__attribute__((noinline)) /* its own small frame, not the mixture's */
#endif
static int sample_lone_specular(const bsdf_impl *d, mtl_vec3 wo, const float u[3],
                                mtl_bsdf_sample_result *out)
{
    const bsdf_lobe *l = LOBES(d);
    vec3 lo;
    float uu[4];
    lobe_sample s;
    if (!u || !to_local(d, wo, &lo)) goto none;
    clamp_u(u, uu);
    const specular_state *ss = &l->state.specular;
    const fresnel_table *ft = lobe_ftab(d, l);
    /* specular_sample_ft rejects wo.z <= 0 (lo is finite), then calls
     * specular_sample_visible with u clamped to [0, 1], as uu already is */
    int ok = d->lone_specular == LONE_VISIBLE
                 ? lo.z > 0 && specular_sample_visible(ss, ft, lo, uu[0], uu[1], &s)
                 : specular_sample_ft(ss, ft, lo, uu, d->opt.mode, &s);
    /* the pdf put_result keeps, positive: (0, 3e38] (it makes others 0) */
    if (!ok || !(s.pdf > 0.0f && s.pdf <= 3.0e38f)) goto none;
    if (!(fabsf(v3_dot(s.wi, s.wi) - 1.0f) <= UNIT_TOLERANCE)) { /* unit(s.wi) */
        s.wi = v3_normalize(s.wi);
        if (is_zero(s.wi)) goto none;
    }
    put_result(&out->value, &out->pdf, &out->pdf_reverse, s.f, s.pdf, s.pdf_rev);
    out->wi = to_world(d, s.wi);
    out->flags = s.flags;
    out->eta = 1.0f; /* the specular family only reflects: its samplers give 1 */
    out->lobe = l->kind;
    return 1;
none:
    memset(out, 0, sizeof *out);
    return 0;
}

/* The general sample: lobe selection, then the lobe's sample finished by
 * finish_sample. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int sample_general(const bsdf_impl *d, mtl_vec3 wo, const float u[3],
                          mtl_bsdf_sample_result *out)
{
    memset(out, 0, sizeof *out);
    const bsdf_lobe *L = LOBES(d);
    dir_terms own;
    const dir_terms *o;
    if (d->count == 0 || !u || !(o = wo_terms(d, wo, 1, &own))) return 0;
    float uu[4];
    clamp_u(u, uu);
    /* a lone lobe's slice is all of [0, 1): u0 would come back unchanged */
    int k = d->count == 1 ? 0 : pick_lobe(o->P, d->count, &uu[0]);
    lobe_sample s;
    float d_i = -1.0f;
    if (L[k].kc_slot >= 0) { /* its pdf is known with wi's terms (finish_sample) */
        if (!specular_sample_tab(&L[k].state.specular, lobe_ftab(d, &L[k]), o->w, uu,
                                 o->kc[2 * L[k].kc_slot + 1], &MS_ROWS(d)[L[k].kc_slot], &s))
            return 0;
    } else if (!lobe_sample_call(&L[k], lobe_ftab(d, &L[k]), o, uu, d->opt.mode, &s, &d_i) ||
               !(s.pdf > 0.0f)) {
        return 0;
    }
    if (!(fabsf(v3_dot(s.wi, s.wi) - 1.0f) <= UNIT_TOLERANCE)) { /* unit(s.wi) */
        vec3 wi = v3_normalize(s.wi);
        if (is_zero(wi)) return 0;
        d_i = -1.0f; /* the lobe's term was for the unnormalised wi */
        s.wi = wi;
    }
    vec3 wi = s.wi;
    finish_sample(d, o, k, &s, d_i, out);
    if (!(out->pdf > 0.0f)) {
        memset(out, 0, sizeof *out);
        return 0;
    }
    out->wi = to_world(d, wi);
    out->flags = s.flags;
    out->eta = s.eta > 0.0f && s.eta <= 3.0e38f ? s.eta : 1.0f;
    out->lobe = L[k].kind;
    return 1;
}

/* Sample a direction for wo; see mtl/bsdf.h. */
int mtl_bsdf_sample(const mtl_bsdf *b, mtl_vec3 wo, const float u[3],
                    mtl_bsdf_sample_result *out)
{
    const bsdf_impl *d = impl_const(b);
    return d->lone_specular ? sample_lone_specular(d, wo, u, out) : sample_general(d, wo, u, out);
}
