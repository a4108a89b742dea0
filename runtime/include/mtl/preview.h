/*
 * mtl/preview.h - path-traced previews of compiled blocks.
 *
 * mtl_preview_render renders a material ball (a unit sphere on a grey checker
 * ground) lit by an environment, or a contact sheet of several balls, with a
 * unidirectional path tracer: BSDF sampling and luminance-importance-sampled
 * environment light combined by multiple importance sampling (power
 * heuristic), Russian roulette and a depth limit. The result is a
 * scene-linear (lin_rec709) float image, optionally with per-lobe and
 * per-mask AOVs and the per-pixel variance of the estimate;
 * mtl_preview_write_exr, mtl_preview_write_display and mtl_preview_write_data
 * save it (the display writer goes through an OpenColorIO display and view,
 * mtl/color.h; the data writer through none).
 *
 * Shading: the frame is the geometric normal with the tangent along the
 * sphere's azimuth. A ball whose block has a glass lobe is a solid (outward
 * normal, so that refraction knows in from out); any other ball is a thin
 * two-sided shell (normal turned toward the viewer), which only shows where a
 * cut-out (presence < 1) lets the camera see its inside. The ground is the
 * renderer's own grey checker Lambert, never the material under test.
 *
 * Determinism: every pixel draws from its own random stream, seeded from
 * (seed, pixel index), and its samples are taken in order by one thread, so
 * the same options give a bit-identical image for any thread count.
 *
 * Thread safety: mtl_preview_render is re-entrant and uses no global state; it
 * runs its own worker threads (pthreads) and returns when they have all ended.
 * The blocks it is given are only read. The library never prints: progress
 * goes to a callback and errors to an mtl_error.
 */
#ifndef MTL_PREVIEW_H
#define MTL_PREVIEW_H

#include <signal.h>
#include <stdint.h>

#include "mtl/block.h"
#include "mtl/bsdf.h"
#include "mtl/color.h"
#include "mtl/error.h"
#include "mtl/schema.h"

#ifdef __cplusplus
extern "C" {
#endif

/* mtl_preview_render's return value when the cancel flag stopped it. */
#define MTL_PREVIEW_CANCELLED 1

/* Largest width or height, in pixels. */
#define MTL_PREVIEW_MAX_SIZE 16384
/* Largest sample count per pixel. */
#define MTL_PREVIEW_MAX_SPP 1048576
/* Largest path depth (scattering events per camera path). */
#define MTL_PREVIEW_MAX_DEPTH 1024
/* Most worker threads. */
#define MTL_PREVIEW_MAX_THREADS 256
/* Most blocks (balls) in one render. */
#define MTL_PREVIEW_MAX_BLOCKS 1024
/* Most named masks in one render. */
#define MTL_PREVIEW_MAX_MASKS 256
/* Longest AOV name, including the NUL. */
#define MTL_PREVIEW_AOV_NAME_MAX 96
/* The prefix of a mask AOV's name: "mask.NAME". */
#define MTL_PREVIEW_MASK_PREFIX "mask."

/* The light. */
typedef enum mtl_preview_env {
    MTL_PREVIEW_ENV_STUDIO = 0,  /* built-in procedural studio: soft boxes, a horizon (default) */
    MTL_PREVIEW_ENV_FURNACE = 1, /* uniform radiance furnace_radiance from every direction */
    MTL_PREVIEW_ENV_FILE = 2,    /* the equirectangular EXR/HDR image env_path (via OIIO) */
    MTL_PREVIEW_ENV_SKY = 3      /* built-in exterior daylight: blue sky, a sun disc of 2.5
                                    degrees radius at 35 degrees elevation, dark earth */
} mtl_preview_env;

/* What is rendered. */
typedef enum mtl_preview_scene {
    MTL_PREVIEW_SCENE_BALL = 0, /* one ball with blocks[0] (default); for a hair block
                                   (kind MTL_BLOCK_HAIR) the ball of fibres of HAIR */
    MTL_PREVIEW_SCENE_GRID = 1, /* a contact sheet: one cell, one ball per block (surface
                                   blocks only) */
    MTL_PREVIEW_SCENE_HAIR = 2  /* a ball of procedural fibres (5000 curves of 8 segments
                                   grown from a sphere, each a ray-facing ribbon of radius
                                   0.0045, in a BVH) made of one hair block, on the ground;
                                   the fibre model of mtl/hair.h. The block must be constant
                                   (no pattern program), and no AOVs are rendered */
} mtl_preview_scene;

/* Whether the ground plane is there. */
typedef enum mtl_preview_ground {
    MTL_PREVIEW_GROUND_AUTO = 0, /* there, except in the furnace (default) */
    MTL_PREVIEW_GROUND_ON = 1,
    MTL_PREVIEW_GROUND_OFF = 2
} mtl_preview_ground;

/* How the subsurface lobe is rendered (docs/subsurface.md, "In the preview"). */
typedef enum mtl_preview_subsurface {
    MTL_PREVIEW_SUBSURFACE_AUTO = 0,    /* the BSSRDF of mtl/bssrdf.h (probe rays for jensen,
                                           deon and burley, a random walk for pathTraced),
                                           blended to its Lambert equivalent where the mean
                                           free path is below the pixel footprint
                                           (mtl_bssrdf_lod_weight; default) */
    MTL_PREVIEW_SUBSURFACE_BSSRDF = 1,  /* the BSSRDF at every footprint (no LOD) */
    MTL_PREVIEW_SUBSURFACE_LAMBERT = 2  /* the BSDF's Lambert equivalent only (what a renderer
                                           that embeds only mtl/bsdf.h gets) */
} mtl_preview_subsurface;

/* A named constant mask, such as one layer's mask (mtl_compiler_layer_info),
 * rendered as the AOV "mask.NAME" (see mtl_preview_aov). */
typedef struct mtl_preview_mask {
    const char *name; /* NUL-terminated, not empty, distinct among the render's masks, at most
                         MTL_PREVIEW_AOV_NAME_MAX - 1 - strlen(MTL_PREVIEW_MASK_PREFIX) bytes */
    float value;      /* the mask, [0, 1] */
} mtl_preview_mask;

/* Progress: `done` of `total` tiles finished. Called from the render threads,
 * one call at a time (serialised by the renderer), after each tile; it should
 * return quickly. */
typedef void (*mtl_preview_progress_fn)(void *user, uint32_t done, uint32_t total);

/* Render options. Zero-filled is valid: every field says its default. */
typedef struct mtl_preview_options {
    uint32_t width;  /* image width in pixels, [1, MTL_PREVIEW_MAX_SIZE]; 0: 256 */
    uint32_t height; /* image height in pixels, [1, MTL_PREVIEW_MAX_SIZE]; 0: 256 */
    uint32_t spp;    /* camera samples (paths) per pixel, [1, MTL_PREVIEW_MAX_SPP]; 0: 64 */
    uint32_t max_depth; /* most scattering events per path, [1, MTL_PREVIEW_MAX_DEPTH]; 0: 8.
                           Russian roulette starts after the third. */
    uint32_t threads;   /* worker threads, [1, MTL_PREVIEW_MAX_THREADS]; 0: the online CPUs */
    uint64_t seed;      /* random seed; any value (default 0) */

    mtl_preview_env env;       /* default MTL_PREVIEW_ENV_STUDIO */
    const char *env_path;      /* MTL_PREVIEW_ENV_FILE: the image; otherwise unused */
    float env_rotation;        /* turn of the environment about +y, degrees; default 0 */
    float furnace_radiance;    /* MTL_PREVIEW_ENV_FURNACE: radiance, >= 0; 0: 1 */

    mtl_preview_scene scene;   /* default MTL_PREVIEW_SCENE_BALL */
    mtl_preview_ground ground; /* default MTL_PREVIEW_GROUND_AUTO */
    int hair_unshadowed;       /* HAIR: non-zero lights every fibre unoccluded: rays after
                                  the camera's see neither fibres nor ground, so a path ends
                                  at its first scattering event (direct light without
                                  shadows); 0 (default): full paths with shadows */
    const char *const *labels; /* GRID: one label per block (NULL entries: none), drawn by
                                  mtl_preview_write_display; NULL: no labels */

    uint32_t aov_lobes; /* bit (1u << mtl_lobe) per lobe AOV wanted (see
                           mtl_preview_image.aovs); 0: none. The GLOBAL bit is ignored. */
    const mtl_preview_mask *masks; /* mask_count masks, one mask AOV each (after the lobe
                                      AOVs, in this order); NULL: none */
    uint32_t mask_count;           /* entries in masks, [0, MTL_PREVIEW_MAX_MASKS]; 0: none */
    int want_variance;  /* non-zero: fill mtl_preview_image.variance */
    mtl_bsdf_options bsdf; /* the ball's BSDF options: lobe selection strategy and
                              one-sample MIS on or off (all zero: Fresnel-estimate
                              selection with MIS, the default); `mode` is ignored,
                              the preview traces radiance; `textures` serves the
                              pattern programs of every block that block_textures
                              does not serve (their uv is the ball's azimuth / 2 pi
                              and polar angle / pi, with a footprint from each
                              pixel's ray cone) */
    mtl_preview_subsurface subsurface; /* default MTL_PREVIEW_SUBSURFACE_AUTO */
    const mtl_texture_sampler *const *block_textures; /* NULL, or one entry per block
                              (in the order of the blocks): the sampler of that block's
                              pattern program, whose texture indices are the block's
                              own (mtl_texture_bind, mtl/texture.h); a NULL entry
                              takes bsdf.textures */

    volatile sig_atomic_t *cancel; /* non-NULL: checked before each tile; when it becomes
                                      non-zero the render stops and returns
                                      MTL_PREVIEW_CANCELLED. NULL: never cancelled. */
    mtl_preview_progress_fn progress; /* NULL: no progress reports */
    void *progress_user;              /* first argument of progress */
} mtl_preview_options;

/* What an AOV holds. */
typedef enum mtl_preview_aov_kind {
    MTL_PREVIEW_AOV_LOBE = 0, /* scene-linear light through one lobe */
    MTL_PREVIEW_AOV_MASK = 1  /* a mask: data in [0, 1], not colour */
} mtl_preview_aov_kind;

/* One AOV: a named RGB image the size of the beauty image.
 *
 * Lobe AOVs ("diffuse", "specular", ... as mtl_lobe_name): the part of the
 * pixel's radiance that left the camera ray's first scattering event through
 * that lobe, when that event is on a ball (not on the ground). The direct
 * light there is split by each lobe's value f_L(wo, wi); everything carried
 * on along the BSDF-sampled direction is split by the lobe's share
 * f_L / f at that direction (a delta sample belongs to its lobe alone). Each
 * AOV is thus an unbiased estimate of the light the lobe reflects, and the
 * lobe AOVs sum, up to noise, to the beauty image minus the background and
 * the ground seen directly.
 *
 * Mask AOVs ("mask.NAME", one per mtl_preview_options.masks entry): the
 * mask's value times the pixel's ball coverage, the fraction of its camera
 * samples whose first scattering event is on a ball (a ray that a cut-out let
 * through counts where it scatters next): 0 on the ground and the background,
 * the value where the pixel is all ball. Grey (R = G = B), in [0, 1]. A mask
 * applies to every ball of a contact sheet. */
typedef struct mtl_preview_aov {
    char name[MTL_PREVIEW_AOV_NAME_MAX]; /* NUL-terminated: a lobe name, or "mask.NAME" */
    mtl_preview_aov_kind kind;           /* a lobe's light, or a mask */
    float *pixels; /* width * height * 3 floats: scene-linear (LOBE), data (MASK) */
} mtl_preview_aov;

/* A label of the contact sheet. */
typedef struct mtl_preview_label {
    char text[MTL_BLOCK_NAME_MAX]; /* NUL-terminated */
    int x, y;                      /* top left of the text, pixels */
    int size;                      /* text height, pixels */
} mtl_preview_label;

/* A finished render. Free with mtl_preview_image_free. */
typedef struct mtl_preview_image {
    uint32_t width, height; /* pixels */
    uint32_t spp;           /* samples per pixel used */
    float *beauty;   /* width * height * 3 floats: scene-linear lin_rec709 radiance, rows top
                        to bottom; the mean of spp paths per pixel */
    float *variance; /* NULL unless want_variance: per pixel and channel the estimated
                        variance of that mean (sample variance / spp) */
    uint32_t aov_count;         /* entries in aovs */
    mtl_preview_aov *aovs;      /* the lobe AOVs in mtl_lobe order, then the mask AOVs in
                                   mtl_preview_options.masks order; NULL when none */
    uint32_t label_count;       /* entries in labels */
    mtl_preview_label *labels;  /* GRID labels, or NULL */
    uint64_t camera_samples;  /* paths traced: width * height * spp */
    uint64_t invalid_samples; /* paths whose radiance was NaN, infinite or negative and
                                 that were counted as black (0 in a correct renderer) */
    double seconds;           /* wall-clock time of the render (not of setup) */
    uint32_t threads;         /* worker threads used */
} mtl_preview_image;

/* Render `block_count` blocks (BALL: exactly 1; GRID: 1 to
 * MTL_PREVIEW_MAX_BLOCKS) with options `opt` (NULL: defaults) into *out.
 * Returns 0 with *out filled; MTL_PREVIEW_CANCELLED when opt->cancel stopped
 * it; or -1 with a message (bad options, an unreadable environment image, out
 * of memory, a thread that could not start). On anything but 0, *out is
 * zeroed and owns nothing. */
int mtl_preview_render(const mtl_block *const *blocks, uint32_t block_count,
                       const mtl_preview_options *opt, mtl_preview_image *out, mtl_error *err);

/* Free what *img owns and zero it. A zeroed image does nothing. */
void mtl_preview_image_free(mtl_preview_image *img);

/* Write the beauty image as the RGB channels of a float EXR at `path`, and
 * each AOV as layer NAME (NAME.R, NAME.G, NAME.B; a mask's "mask.NAME.R",
 * ...), as rendered, atomically (on failure nothing is left at path).
 * Returns 0 or -1. */
int mtl_preview_write_exr(const mtl_preview_image *img, const char *path, mtl_error *err);

/* Convert `pixels` (NULL: the beauty image; else width * height * 3
 * scene-linear floats, e.g. an AOV) through `display`/`view` of config `cfg`
 * (mtl_color_to_display), draw the labels (where OIIO can draw text), and write
 * an 8-bit image (PNG, or the format path's extension names) atomically.
 * Returns 0 or -1 (an unknown display or view, an unwritable path). */
int mtl_preview_write_display(const mtl_preview_image *img, const float *pixels,
                              const mtl_color_config *cfg, const char *display,
                              const char *view, const char *path, mtl_error *err);

/* Write `pixels` (width * height * 3 floats of data, e.g. a mask AOV) as an
 * 8-bit image (PNG, or the format path's extension names) with no colour
 * conversion and no labels: each value clamped to [0, 1], times 255, rounded
 * (NaN is 0). Atomic. Returns 0 or -1 (no pixels, an unwritable path). */
int mtl_preview_write_data(const mtl_preview_image *img, const float *pixels, const char *path,
                           mtl_error *err);

#ifdef __cplusplus
}
#endif

#endif /* MTL_PREVIEW_H */
