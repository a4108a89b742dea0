/*
 * runtime/src/preview/preview.c - mtl/preview.h: options, the scene set-up,
 * tiles handed to worker threads by an atomic counter, cancellation and
 * progress, and the EXR and display writers.
 */
#include "mtl/preview.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "envmap.h"
#include "hair_scene.h"
#include "image_io.h"
#include "mtl/hair_block.h"
#include "integrator.h"
#include "scene.h"

/* Option defaults (mtl/preview.h). */
#define DEFAULT_SIZE 256
#define DEFAULT_SPP 64
#define DEFAULT_MAX_DEPTH 8
/* Tiles are TILE_SIZE pixels square: small enough to balance two to a few
 * dozen threads on a 256 x 256 image, large enough that the counter is cold. */
#define TILE_SIZE 16

/* Options with every default filled in. */
typedef struct resolved {
    mtl_preview_options o;
    int ground;
} resolved;

static uint32_t online_cpus(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (n > MTL_PREVIEW_MAX_THREADS ? MTL_PREVIEW_MAX_THREADS : (uint32_t)n);
}

static int check_range(uint32_t v, uint32_t hi, const char *what, mtl_error *err)
{
    if (v > hi) return mtl_error_set(err, "preview: %s %u is above the limit %u", what, v, hi);
    return 0;
}

static int check_mask(const mtl_preview_mask *m, uint32_t index, mtl_error *err)
{
    size_t room = MTL_PREVIEW_AOV_NAME_MAX - 1 - strlen(MTL_PREVIEW_MASK_PREFIX);
    if (!m->name || !m->name[0])
        return mtl_error_set(err, "preview: mask %u has no name", index);
    if (strlen(m->name) > room)
        return mtl_error_set(err, "preview: mask name '%.24s...' is longer than %zu bytes",
                             m->name, room);
    if (!(m->value >= 0 && m->value <= 1))
        return mtl_error_set(err, "preview: mask '%s' is %g, outside [0, 1]", m->name,
                             (double)m->value);
    return 0;
}

/* Every mask named, in [0, 1], and no name twice. */
static int check_masks(const mtl_preview_options *o, mtl_error *err)
{
    if (o->mask_count > MTL_PREVIEW_MAX_MASKS)
        return mtl_error_set(err, "preview: %u masks is above the limit %u", o->mask_count,
                             MTL_PREVIEW_MAX_MASKS);
    if (o->mask_count && !o->masks)
        return mtl_error_set(err, "preview: %u masks but no mask list", o->mask_count);
    for (uint32_t i = 0; i < o->mask_count; i++) {
        if (check_mask(&o->masks[i], i, err) != 0) return -1;
        for (uint32_t j = 0; j < i; j++)
            if (strcmp(o->masks[i].name, o->masks[j].name) == 0)
                return mtl_error_set(err, "preview: two masks are named '%s'", o->masks[i].name);
    }
    return 0;
}

/* Defaults for zeros, then the limits of every field. */
static int resolve_options(const mtl_preview_options *in, resolved *r, mtl_error *err)
{
    memset(r, 0, sizeof *r);
    if (in) r->o = *in;
    mtl_preview_options *o = &r->o;
    if (!o->width) o->width = DEFAULT_SIZE;
    if (!o->height) o->height = DEFAULT_SIZE;
    if (!o->spp) o->spp = DEFAULT_SPP;
    if (!o->max_depth) o->max_depth = DEFAULT_MAX_DEPTH;
    if (!o->threads) o->threads = online_cpus();
    if (o->furnace_radiance == 0) o->furnace_radiance = 1;
    if (check_range(o->width, MTL_PREVIEW_MAX_SIZE, "width", err) ||
        check_range(o->height, MTL_PREVIEW_MAX_SIZE, "height", err) ||
        check_range(o->spp, MTL_PREVIEW_MAX_SPP, "samples per pixel", err) ||
        check_range(o->max_depth, MTL_PREVIEW_MAX_DEPTH, "maximum depth", err) ||
        check_range(o->threads, MTL_PREVIEW_MAX_THREADS, "thread count", err))
        return -1;
    if (!(o->furnace_radiance >= 0 && o->furnace_radiance < 3e38f))
        return mtl_error_set(err, "preview: furnace radiance must be finite and >= 0");
    if (!isfinite(o->env_rotation))
        return mtl_error_set(err, "preview: environment rotation must be finite");
    if ((unsigned)o->env > MTL_PREVIEW_ENV_SKY || (unsigned)o->scene > MTL_PREVIEW_SCENE_HAIR ||
        (unsigned)o->ground > MTL_PREVIEW_GROUND_OFF ||
        (unsigned)o->subsurface > MTL_PREVIEW_SUBSURFACE_LAMBERT)
        return mtl_error_set(err, "preview: unknown environment, scene, ground or subsurface "
                                  "setting");
    if (o->env == MTL_PREVIEW_ENV_FILE && (!o->env_path || !o->env_path[0]))
        return mtl_error_set(err, "preview: an environment file was asked for but none named");
    r->ground = o->ground == MTL_PREVIEW_GROUND_ON ||
                (o->ground == MTL_PREVIEW_GROUND_AUTO && o->env != MTL_PREVIEW_ENV_FURNACE);
    o->aov_lobes &= (1u << MTL_LOBE_REAL_COUNT) - 1u;
    if (!o->mask_count) o->masks = NULL;
    return check_masks(o, err);
}

/* The hair scene's one block: hair, constant, and no AOVs asked for. */
static int check_hair_block(const mtl_block *b, const resolved *r, mtl_error *err)
{
    if (b->kind != MTL_BLOCK_HAIR)
        return mtl_error_set(err, "preview: the hair scene renders a hair block; '%.63s' is a "
                             "surface", b->surface);
    if (b->program.op_count != 0)
        return mtl_error_set(err, "preview: the hair scene renders constant hair blocks; "
                             "'%.63s' has a pattern program (its parameters vary)", b->surface);
    if (r->o.aov_lobes || r->o.mask_count)
        return mtl_error_set(err, "preview: the hair scene renders no lobe or mask AOVs");
    return 0;
}

/* A hair block on a ball, or in a contact sheet of balls, is an error. */
static int check_surface_block(const mtl_block *b, mtl_error *err)
{
    if (b->kind == MTL_BLOCK_HAIR)
        return mtl_error_set(err, "preview: '%.63s' is a hair block: a ball of a contact "
                             "sheet shows surfaces only (render hair with the hair scene)",
                             b->surface);
    return 0;
}

static int check_blocks(const mtl_block *const *blocks, uint32_t count, const resolved *r,
                        mtl_error *err)
{
    if (!blocks || count == 0) return mtl_error_set(err, "preview: no block to render");
    if (r->o.scene != MTL_PREVIEW_SCENE_GRID && count != 1)
        return mtl_error_set(err, "preview: the %s scene renders one block, got %u",
                             r->o.scene == MTL_PREVIEW_SCENE_HAIR ? "hair" : "ball", count);
    if (count > MTL_PREVIEW_MAX_BLOCKS)
        return mtl_error_set(err, "preview: %u blocks is above the limit %u", count,
                             MTL_PREVIEW_MAX_BLOCKS);
    for (uint32_t i = 0; i < count; i++)
        if (!blocks[i]) return mtl_error_set(err, "preview: block %u is NULL", i);
    if (r->o.scene == MTL_PREVIEW_SCENE_HAIR) return check_hair_block(blocks[0], r, err);
    for (uint32_t i = 0; i < count; i++)
        if (check_surface_block(blocks[i], err) != 0) return -1;
    return 0;
}

/* The fibre of a hair block with its absorption worked out once (the
 * inversions are far too slow for every hit; mtl/hair.h). */
static void hair_fibre(const mtl_block *b, mtl_hair_params *p)
{
    (void)mtl_hair_params_from_block(b, p, NULL);
    mtl_hair_resolve_absorption(p);
}

static int create_env(const resolved *r, envmap **env, mtl_error *err)
{
    switch (r->o.env) {
    case MTL_PREVIEW_ENV_FILE:
        return envmap_create_file(r->o.env_path, r->o.env_rotation, env, err);
    case MTL_PREVIEW_ENV_FURNACE:
        return envmap_create_constant(r->o.furnace_radiance, env, err);
    case MTL_PREVIEW_ENV_SKY:
        return envmap_create_sky(env, err);
    case MTL_PREVIEW_ENV_STUDIO: break;
    }
    return envmap_create_studio(env, err);
}

void mtl_preview_image_free(mtl_preview_image *img)
{
    if (!img) return;
    free(img->beauty);
    free(img->variance);
    for (uint32_t i = 0; i < img->aov_count; i++) free(img->aovs[i].pixels);
    free(img->aovs);
    free(img->labels);
    memset(img, 0, sizeof *img);
}

static uint32_t lobe_aov_count(uint32_t lobes)
{
    uint32_t n = 0;
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++) n += (lobes >> l) & 1u;
    return n;
}

/* Append an AOV of n floats; 0, or -1 when out of memory. */
static int add_aov(mtl_preview_image *img, mtl_preview_aov_kind kind, const char *prefix,
                   const char *name, size_t n)
{
    mtl_preview_aov *a = &img->aovs[img->aov_count++];
    snprintf(a->name, sizeof a->name, "%s%s", prefix, name);
    a->kind = kind;
    return (a->pixels = calloc(n, sizeof(float))) != NULL ? 0 : -1;
}

/* The AOVs asked for: lobes in mtl_lobe order, then masks in option order. */
static int alloc_aovs(const resolved *r, mtl_preview_image *img, size_t n)
{
    uint32_t count = lobe_aov_count(r->o.aov_lobes) + r->o.mask_count;
    if (!count) return 0;
    if (!(img->aovs = calloc(count, sizeof *img->aovs))) return -1;
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++)
        if ((r->o.aov_lobes & (1u << l)) &&
            add_aov(img, MTL_PREVIEW_AOV_LOBE, "", mtl_lobe_name((mtl_lobe)l), n) != 0)
            return -1;
    for (uint32_t m = 0; m < r->o.mask_count; m++)
        if (add_aov(img, MTL_PREVIEW_AOV_MASK, MTL_PREVIEW_MASK_PREFIX, r->o.masks[m].name,
                    n) != 0)
            return -1;
    return 0;
}

/* Buffers of the result, and the names of the AOVs asked for. */
static int alloc_image(const resolved *r, mtl_preview_image *img, mtl_error *err)
{
    size_t n = (size_t)r->o.width * r->o.height * 3;
    img->width = r->o.width;
    img->height = r->o.height;
    img->spp = r->o.spp;
    img->beauty = calloc(n, sizeof(float));
    int ok = img->beauty != NULL;
    if (r->o.want_variance) ok = ok && (img->variance = calloc(n, sizeof(float))) != NULL;
    ok = ok && alloc_aovs(r, img, n) == 0;
    if (!ok) {
        mtl_preview_image_free(img);
        return mtl_error_set(err, "preview: out of memory for a %ux%u image", r->o.width,
                             r->o.height);
    }
    return 0;
}

/* A label per used cell, at its bottom left, from opt->labels. */
static int place_labels(const resolved *r, const layout *l, mtl_preview_image *img, mtl_error *err)
{
    if (r->o.scene != MTL_PREVIEW_SCENE_GRID || !r->o.labels) return 0;
    img->labels = calloc(l->cells_used, sizeof *img->labels);
    if (!img->labels) return mtl_error_set(err, "preview: out of memory for labels");
    int size = (int)(l->cell_h / 12);
    size = size < 9 ? 9 : (size > 32 ? 32 : size);
    int pad = size / 3 + 1;
    for (uint32_t i = 0; i < l->cells_used; i++) {
        if (!r->o.labels[i] || !r->o.labels[i][0]) continue;
        mtl_preview_label *lb = &img->labels[img->label_count++];
        snprintf(lb->text, sizeof lb->text, "%s", r->o.labels[i]);
        lb->x = (int)(l->origin_x + (i % l->cols) * l->cell_w) + pad;
        lb->y = (int)(l->origin_y + (i / l->cols + 1) * l->cell_h) - size - pad;
        lb->size = size;
    }
    return 0;
}

/* ------------------------------------------------------------ threads -- */

typedef struct render_job {
    const integrator *it;
    mtl_preview_image *img;
    const mtl_preview_options *opt;
    uint32_t aov_lobes;
    uint32_t tiles_x, tile_count;
    atomic_uint next_tile;
    uint32_t tiles_done; /* under progress_lock */
    atomic_int cancelled;
    atomic_ullong invalid;
    pthread_mutex_t progress_lock;
} render_job;

static void store_rgb(float *dst, size_t i, mtl_rgb c)
{
    dst[3 * i] = c.r, dst[3 * i + 1] = c.g, dst[3 * i + 2] = c.b;
}

/* Pixel i of every image from its estimate: beauty, variance, the lobe AOVs,
 * then each mask times the coverage. */
static void store_pixel(render_job *job, size_t i, const pixel_result *px)
{
    mtl_preview_image *img = job->img;
    store_rgb(img->beauty, i, px->mean);
    if (img->variance) store_rgb(img->variance, i, px->variance);
    uint32_t a = 0;
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++)
        if (job->aov_lobes & (1u << l)) store_rgb(img->aovs[a++].pixels, i, px->lobe[l]);
    for (uint32_t m = 0; m < job->opt->mask_count; m++) {
        float v = job->opt->masks[m].value * px->coverage;
        mtl_rgb grey = {v, v, v};
        store_rgb(img->aovs[a++].pixels, i, grey);
    }
}

static void render_tile(render_job *job, uint32_t tile)
{
    mtl_preview_image *img = job->img;
    uint32_t x0 = (tile % job->tiles_x) * TILE_SIZE, y0 = (tile / job->tiles_x) * TILE_SIZE;
    uint32_t x1 = x0 + TILE_SIZE < img->width ? x0 + TILE_SIZE : img->width;
    uint32_t y1 = y0 + TILE_SIZE < img->height ? y0 + TILE_SIZE : img->height;
    unsigned long long invalid = 0;
    for (uint32_t y = y0; y < y1; y++) {
        for (uint32_t x = x0; x < x1; x++) {
            pixel_result px;
            integrator_pixel(job->it, x, y, &px);
            store_pixel(job, (size_t)y * img->width + x, &px);
            invalid += px.invalid;
        }
    }
    atomic_fetch_add(&job->invalid, invalid);
}

/* Count the tile under the lock, so that the callback sees done grow by one
 * per call. */
static void report_progress(render_job *job)
{
    if (!job->opt->progress) return;
    pthread_mutex_lock(&job->progress_lock);
    uint32_t done = ++job->tiles_done;
    job->opt->progress(job->opt->progress_user, done, job->tile_count);
    pthread_mutex_unlock(&job->progress_lock);
}

/* Take tiles until none is left or the caller cancels. */
static void *render_worker(void *arg)
{
    render_job *job = arg;
    for (;;) {
        if (job->opt->cancel && *job->opt->cancel) {
            atomic_store(&job->cancelled, 1);
            break;
        }
        unsigned tile = atomic_fetch_add(&job->next_tile, 1u);
        if (tile >= job->tile_count) break;
        render_tile(job, tile);
        report_progress(job);
    }
    return NULL;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Run `threads` workers (the calling thread is one of them). */
static int run_workers(render_job *job, uint32_t threads, mtl_error *err)
{
    pthread_t tids[MTL_PREVIEW_MAX_THREADS];
    uint32_t started = 0;
    int rc = 0;
    for (; started + 1 < threads; started++) {
        if (pthread_create(&tids[started], NULL, render_worker, job) != 0) {
            atomic_store(&job->cancelled, 1);
            atomic_store(&job->next_tile, job->tile_count);
            rc = mtl_error_set(err, "preview: cannot start render thread %u", started + 1);
            break;
        }
    }
    if (rc == 0) render_worker(job);
    for (uint32_t i = 0; i < started; i++) pthread_join(tids[i], NULL);
    return rc;
}

static int render_image(const integrator *it, const resolved *r, mtl_preview_image *img,
                        mtl_error *err)
{
    render_job job;
    memset(&job, 0, sizeof job);
    job.it = it;
    job.img = img;
    job.opt = &r->o;
    job.aov_lobes = r->o.aov_lobes;
    job.tiles_x = (img->width + TILE_SIZE - 1) / TILE_SIZE;
    job.tile_count = job.tiles_x * ((img->height + TILE_SIZE - 1) / TILE_SIZE);
    atomic_init(&job.next_tile, 0u);
    atomic_init(&job.cancelled, 0);
    atomic_init(&job.invalid, 0ull);
    pthread_mutex_init(&job.progress_lock, NULL);
    uint32_t threads = r->o.threads < job.tile_count ? r->o.threads : job.tile_count;
    double t0 = now_seconds();
    int rc = run_workers(&job, threads, err);
    img->seconds = now_seconds() - t0;
    pthread_mutex_destroy(&job.progress_lock);
    img->threads = threads;
    img->invalid_samples = atomic_load(&job.invalid);
    img->camera_samples = (uint64_t)img->width * img->height * img->spp;
    if (rc == 0 && atomic_load(&job.cancelled)) rc = MTL_PREVIEW_CANCELLED;
    return rc;
}

int mtl_preview_render(const mtl_block *const *blocks, uint32_t block_count,
                       const mtl_preview_options *opt, mtl_preview_image *out, mtl_error *err)
{
    if (!out) return mtl_error_set(err, "preview: no output image");
    memset(out, 0, sizeof *out);
    resolved r;
    if (resolve_options(opt, &r, err) != 0) return -1;
    /* A hair block's ball is the ball of fibres. */
    if (r.o.scene == MTL_PREVIEW_SCENE_BALL && blocks && block_count == 1 && blocks[0] &&
        blocks[0]->kind == MTL_BLOCK_HAIR)
        r.o.scene = MTL_PREVIEW_SCENE_HAIR;
    if (check_blocks(blocks, block_count, &r, err) != 0) return -1;
    scene world;
    memset(&world, 0, sizeof world);
    scene_layout(&world.grid, r.o.width, r.o.height, block_count);
    scene_camera(&world.cam, (float)world.grid.cell_w / (float)world.grid.cell_h);
    world.has_ground = r.ground;
    world.blocks = blocks;
    world.block_count = block_count;
    envmap *env = NULL;
    hair_world *hair = NULL;
    mtl_hair_params fibre;
    memset(&fibre, 0, sizeof fibre);
    if (r.o.scene == MTL_PREVIEW_SCENE_HAIR) {
        if (hair_world_create(&hair, err) != 0) return -1;
        hair_fibre(blocks[0], &fibre);
    }
    if (create_env(&r, &env, err) != 0) {
        hair_world_destroy(&hair);
        return -1;
    }
    mtl_bsdf_options bsdf = r.o.bsdf;
    bsdf.mode = MTL_TRANSPORT_RADIANCE;
    /* Each block's BSDF set up once (its lobe set-up does not depend on the
     * point) and copied at every hit: identical results, and the set-up of
     * a coated material is most of a hit's shading cost. */
    mtl_bsdf *prepared = malloc((size_t)block_count * sizeof *prepared);
    mtl_bsdf_options *block_bsdf = malloc((size_t)block_count * sizeof *block_bsdf);
    mtl_bssrdf *bssrdf = malloc((size_t)block_count * sizeof *bssrdf);
    if (!prepared || !block_bsdf || !bssrdf) {
        free(prepared), free(block_bsdf), free(bssrdf);
        envmap_destroy(&env);
        hair_world_destroy(&hair);
        return mtl_error_set(err, "preview: out of memory for %u materials", block_count);
    }
    mtl_shading_point up;
    memset(&up, 0, sizeof up);
    up.normal.z = 1.0f, up.tangent.x = 1.0f;
    for (uint32_t i = 0; i < block_count; i++) {
        block_bsdf[i] = bsdf;
        if (r.o.block_textures && r.o.block_textures[i])
            block_bsdf[i].textures = r.o.block_textures[i];
        /* the prepared BSDF with its direction table (mtl_bsdf_options.tabulate):
         * the hits of a constant block share it through mtl_bsdf_setup_from */
        mtl_bsdf_options tabulated = block_bsdf[i];
        tabulated.tabulate = 1;
        (void)mtl_bsdf_setup(&prepared[i], blocks[i], &up, &tabulated);
        /* the subsurface model inverted once, without LOD (mtl_bssrdf_setup_from) */
        mtl_bssrdf_params bp;
        mtl_bssrdf_params_from_block(&blocks[i]->params, &bp);
        (void)mtl_bssrdf_setup(&bssrdf[i], &bp, 0);
    }
    /* the camera's up axis is scaled by tan(half fov): a cell's height spans 2 |up| */
    float spread = 2.0f * sqrtf(vec3_dot(world.cam.up, world.cam.up)) / (float)world.grid.cell_h;
    integrator it = {&world, env, r.o.spp, r.o.max_depth, r.o.seed, r.o.aov_lobes != 0,
                     bsdf, block_bsdf, prepared, bssrdf, r.o.subsurface, spread, r.o.cancel,
                     hair, &fibre, blocks[0]->params.presence, r.o.hair_unshadowed};
    int rc = alloc_image(&r, out, err);
    if (rc == 0) rc = place_labels(&r, &world.grid, out, err);
    if (rc == 0) rc = render_image(&it, &r, out, err);
    free(prepared), free(block_bsdf), free(bssrdf);
    envmap_destroy(&env);
    hair_world_destroy(&hair);
    if (rc != 0) mtl_preview_image_free(out);
    return rc;
}

/* ------------------------------------------------------------ writers -- */

int mtl_preview_write_exr(const mtl_preview_image *img, const char *path, mtl_error *err)
{
    if (!img || !img->beauty) return mtl_error_set(err, "preview: no image to write");
    image_layer *layers = malloc((1 + (size_t)img->aov_count) * sizeof *layers);
    if (!layers) return mtl_error_set(err, "preview: out of memory");
    layers[0].name = "beauty";
    layers[0].pixels = img->beauty;
    for (uint32_t i = 0; i < img->aov_count; i++) {
        layers[1 + i].name = img->aovs[i].name;
        layers[1 + i].pixels = img->aovs[i].pixels;
    }
    int rc = image_write_exr(path, img->width, img->height, layers, 1 + img->aov_count, err);
    free(layers);
    return rc;
}

/* Labels in display values: a dark shadow one pixel down-right, then white. */
static void draw_labels(const mtl_preview_image *img, float *rgb)
{
    static const float shadow[3] = {0.05f, 0.05f, 0.05f}, white[3] = {0.95f, 0.95f, 0.95f};
    for (uint32_t i = 0; i < img->label_count; i++) {
        const mtl_preview_label *l = &img->labels[i];
        if (image_draw_text(rgb, img->width, img->height, l->x + 1, l->y + 1, l->text, l->size,
                            shadow) != 0)
            return; /* no font here: no labels */
        (void)image_draw_text(rgb, img->width, img->height, l->x, l->y, l->text, l->size, white);
    }
}

int mtl_preview_write_display(const mtl_preview_image *img, const float *pixels,
                              const mtl_color_config *cfg, const char *display,
                              const char *view, const char *path, mtl_error *err)
{
    if (!img || !img->beauty) return mtl_error_set(err, "preview: no image to write");
    size_t n = (size_t)img->width * img->height;
    float *rgb = malloc(n * 3 * sizeof(float));
    if (!rgb) return mtl_error_set(err, "preview: out of memory");
    memcpy(rgb, pixels ? pixels : img->beauty, n * 3 * sizeof(float));
    int rc = mtl_color_to_display(cfg, display, view, rgb, n, err);
    if (rc == 0) {
        for (size_t i = 0; i < n * 3; i++) rgb[i] = rgb[i] > 0 ? (rgb[i] < 1 ? rgb[i] : 1) : 0;
        draw_labels(img, rgb);
        rc = image_write_display(path, img->width, img->height, rgb, err);
    }
    free(rgb);
    return rc;
}

int mtl_preview_write_data(const mtl_preview_image *img, const float *pixels, const char *path,
                           mtl_error *err)
{
    if (!img || !pixels) return mtl_error_set(err, "preview: no image to write");
    return image_write_display(path, img->width, img->height, pixels, err);
}
