/*
 * mtl/bsdf.h - evaluating and sampling a compiled block at a shading point.
 *
 * mtl_bsdf_setup turns a block (mtl/block.h) and a shading frame into a BSDF
 * that holds only the block's active lobes. eval, sample and pdf then work
 * with world-space directions that point away from the surface (wo toward the
 * viewer, wi toward the light). Values are BSDF values f, without the cosine.
 *
 * Lobe selection (course notes sec. 3.1): each active lobe gets an importance
 * estimate from wo alone (an approximate Fresnel at the macro cosine); sample
 * picks a lobe by it and, with one-sample MIS (default), returns the value and
 * pdf of the whole BSDF for the sampled direction. Reverse pdfs recompute the
 * selection from wi. Delta (perfectly smooth) lobes appear only in sample,
 * flagged MTL_BSDF_SPECULAR, never in eval or pdf.
 *
 * No call here allocates, locks or touches global state; a block may be shared
 * by any number of threads, and an mtl_bsdf belongs to the thread that set it up.
 */
#ifndef MTL_BSDF_H
#define MTL_BSDF_H

#include <stdint.h>

#include "mtl/block.h"
#include "mtl/pattern.h"
#include "mtl/schema.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mtl_vec3 {
    float x, y, z;
} mtl_vec3;

/* Which way light is carried along the path: radiance (camera paths; the
 * default) or importance (light paths). Only refraction differs. */
typedef enum mtl_transport {
    MTL_TRANSPORT_RADIANCE = 0,
    MTL_TRANSPORT_IMPORTANCE = 1
} mtl_transport;

/* Flags of a sampled direction. */
enum {
    MTL_BSDF_REFLECTION = 1u << 0,
    MTL_BSDF_TRANSMISSION = 1u << 1,
    MTL_BSDF_DIFFUSE = 1u << 2,
    MTL_BSDF_GLOSSY = 1u << 3,
    MTL_BSDF_SPECULAR = 1u << 4 /* a delta lobe: pdf is a discrete probability */
};

/* How sample() picks a lobe. */
typedef enum mtl_lobe_selection {
    MTL_SELECT_FRESNEL = 0, /* albedo with an approximate Fresnel from wo (default) */
    MTL_SELECT_ALBEDO = 1,  /* albedo (gain x colour) only, no Fresnel */
    MTL_SELECT_UNIFORM = 2  /* every active lobe equally */
} mtl_lobe_selection;

/* Options; zero-filled is the default. */
typedef struct mtl_bsdf_options {
    mtl_lobe_selection selection; /* default MTL_SELECT_FRESNEL */
    int no_mis;                   /* non-zero: sample returns only the chosen lobe's value,
                                     and its pdf times its selection probability */
    mtl_transport mode;           /* default radiance */
    const mtl_texture_sampler *textures; /* the textures a block's pattern program reads
                                     (mtl/pattern.h); NULL: none, every texture reads the
                                     visible error value (magenta colours, scalars 1) */
    int tabulate;                 /* non-zero: mtl_bsdf_setup also tabulates what each
                                     direction gives the mixture (selection
                                     probabilities, the diffuse lobe's EON term, the
                                     layer factors' halves: functions of the cosine
                                     alone) at MTL_BSDF_TABLE_NODES cosines, and eval,
                                     sample and pdf interpolate them (docs/runtime.md,
                                     "Direction table"). The set-up costs about that many
                                     directions' work more, so this is for a BSDF
                                     prepared once per block for mtl_bsdf_setup_from,
                                     whose copies then share the table. No direction
                                     table (the exact terms) for a single lobe, a lobe
                                     with Bump-To-Roughness moments, or a mixture whose
                                     terms do not fit it. Also, each flat specular,
                                     roughSpecular or clearcoat lobe with a physical
                                     Fresnel gets a Fresnel table (a cubic per 1/16 of the
                                     cosine, kept only within 1e-3 of the exact Fresnel;
                                     docs/runtime.md, "Fresnel table"), a lone lobe too. */
} mtl_bsdf_options;

/* Cosines of the direction table (mtl_bsdf_options.tabulate): nodes evenly
 * spaced in mu^(1/4) from 0 to 1. */
#define MTL_BSDF_TABLE_NODES 64

/* The shading point. */
typedef struct mtl_shading_point {
    mtl_vec3 normal;  /* shading normal, unit length (normalised if not) */
    mtl_vec3 tangent; /* direction of anisotropy and the x axis of Bump-To-Roughness
                         slopes (along +u, the textures' +s); made orthonormal to the
                         normal; zero or parallel to the normal: any perpendicular vector */
    float u, v;       /* surface coordinates: the `uv` of a block's pattern program */
    float footprint;  /* pixel footprint in scene units (reserved; 0: none) */
    float dudx, dvdx; /* derivatives of u and v along the image x axis (one pixel step):
                         the texture filter footprint of the program; 0: point sample */
    float dudy, dvdy; /* the same along the image y axis */
} mtl_shading_point;

/* Bytes of storage of a set-up BSDF (sizeof of the runtime's state, checked
 * when the runtime is built). */
#define MTL_BSDF_STORAGE 19888

/* A BSDF set up at one shading point. Plain storage: put it on the stack. */
typedef struct mtl_bsdf {
    union {
        unsigned char bytes[MTL_BSDF_STORAGE];
        double align_; /* alignment only */
    } opaque;
} mtl_bsdf;

/* The result of mtl_bsdf_eval. */
typedef struct mtl_bsdf_eval_result {
    mtl_rgb value;       /* sum of the active non-delta lobes' f(wo, wi) */
    float pdf;           /* pdf sample() has of producing wi from wo (solid angle) */
    float pdf_reverse;   /* pdf of producing wo from wi, selection recomputed from wi */
} mtl_bsdf_eval_result;

/* The result of mtl_bsdf_sample. */
typedef struct mtl_bsdf_sample_result {
    mtl_vec3 wi;        /* sampled direction, world space, unit */
    mtl_rgb value;      /* f(wo, wi): with MIS the whole BSDF, else the chosen lobe */
    float pdf;          /* with MIS the mixture pdf, else the chosen lobe's pdf times its
                           selection probability; for delta samples a discrete probability */
    float pdf_reverse;  /* the reverse pdf of the same kind */
    uint32_t flags;     /* MTL_BSDF_* of the sampled event */
    float eta;          /* relative IOR crossed (1 for reflection) */
    int lobe;           /* the mtl_lobe that was sampled */
} mtl_bsdf_sample_result;

/* Set up b for `block` at `sp` with options `opt` (NULL: defaults). Only the
 * block's active lobes are prepared; invalid or non-finite parameters are
 * clamped, never propagated. A block with a pattern program first runs it at
 * sp (mtl_pattern_run, with opt->textures) and is set up from the values it
 * gives; a lobe the program turns off at sp is not set up. A specular,
 * rough specular or clearcoat lobe whose Bump-To-Roughness slope moments
 * (mtl/schema.h) are not all 0 becomes the lobe of the footprint: its
 * roughness combined with the moments' covariance, about their mean normal
 * (docs/textures.md); it is 0 for directions below the shading surface.
 * Returns the number of lobes set up (0: the BSDF is black). */
int mtl_bsdf_setup(mtl_bsdf *b, const mtl_block *block, const mtl_shading_point *sp,
                   const mtl_bsdf_options *opt);

/* Set up b at sp by copying `prepared`, a BSDF that mtl_bsdf_setup set up
 * for the same block and options at any other (valid) shading point, and
 * changing only the shading frame. The lobe set-up of a block depends on its
 * parameters alone, so the result is identical, bit for bit, to
 * mtl_bsdf_setup(b, block, sp, opt) for a block with an empty pattern program
 * (a block with a program varies per point: set it up with mtl_bsdf_setup at
 * every point instead); it skips all the per-lobe work (clamps,
 * tables, the energy compensation's solve), which for a coated material is
 * most of the set-up. `prepared` is only read: one may serve every thread.
 * Returns what mtl_bsdf_setup would: the active lobe count, or 0 when sp's
 * normal is unusable or `prepared` has no lobes (including a prepared BSDF
 * whose own set-up failed). Any wo given to mtl_bsdf_set_wo on `prepared` is
 * not carried over. */
int mtl_bsdf_setup_from(mtl_bsdf *b, const mtl_bsdf *prepared, const mtl_shading_point *sp);

/* Non-zero when b interpolates a table (mtl_bsdf_options.tabulate was set and
 * the mixture has a direction table, or a lobe has a Fresnel table). A BSDF
 * set up from a tabulated `prepared` refers to prepared's tables (and, with a
 * direction table, its lobes) instead of copying them (the copy is then the
 * frame and a few counts): keep `prepared` alive and unchanged while such
 * copies are in use. */
int mtl_bsdf_is_tabulated(const mtl_bsdf *b);

/* Optional: compute, once, what depends on wo alone (the frame change of wo,
 * the selection probabilities P(wo), per-lobe terms such as EON's directional
 * albedo at wo) for the eval, sample, pdf and lobe_probabilities calls on b
 * that follow. A call whose wo has exactly the same bits as this one reuses
 * them; any other wo is handled as if this call had not been made, so results
 * are identical either way: this only saves time when a path vertex samples
 * and evaluates (light samples) with the same wo. Reverse pdfs still compute
 * the selection from wi. mtl_bsdf_setup forgets the wo; calling this again
 * replaces it. Not thread-safe with other calls on the same b (an mtl_bsdf
 * belongs to one thread anyway). */
void mtl_bsdf_set_wo(mtl_bsdf *b, mtl_vec3 wo);

/* Evaluate value, pdf and reverse pdf for the pair (wo, wi). Degenerate input
 * (zero or non-finite directions) gives zeros. */
void mtl_bsdf_eval(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi, mtl_bsdf_eval_result *out);

/* mtl_bsdf_eval, and each lobe's share of the value: lobe_value[l] is lobe l's
 * f(wo, wi) (an mtl_lobe index; zero for inactive and delta lobes), and the
 * lobe values sum to out->value. For per-lobe AOVs and tools; costs more than
 * mtl_bsdf_eval, which the path-tracing loop should call. */
void mtl_bsdf_eval_lobes(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi, mtl_bsdf_eval_result *out,
                         mtl_rgb lobe_value[MTL_LOBE_REAL_COUNT]);

/* Sample a direction for wo with the uniform numbers u[0..2] in [0, 1).
 * Returns 1 with *out filled, or 0 (and *out zeroed) when nothing was sampled. */
int mtl_bsdf_sample(const mtl_bsdf *b, mtl_vec3 wo, const float u[3],
                    mtl_bsdf_sample_result *out);

/* The pdf mtl_bsdf_eval would return, without evaluating values. */
float mtl_bsdf_pdf(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi);

/* Selection probability of each lobe for wo (zeros for inactive lobes); the
 * values sum to 1 unless the BSDF is black. */
void mtl_bsdf_lobe_probabilities(const mtl_bsdf *b, mtl_vec3 wo,
                                 float prob[MTL_LOBE_REAL_COUNT]);

#ifdef __cplusplus
}
#endif

#endif /* MTL_BSDF_H */
