/*
 * tools/hair/groom.c - the perceived colour of the preview's groom; see
 * groom.h. It builds the hair scene as mtl_preview_render does (layout,
 * camera, ground, environment, the ball of fibres) and calls the preview's
 * integrator_pixel for every pixel, rows shared among threads.
 */
#include "groom.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "envmap.h"
#include "hair_scene.h"
#include "integrator.h"
#include "scene.h"

#define GROOM_MAX_THREADS 64

typedef struct groom_job {
    const integrator *it;
    uint32_t size;
    double disc;
    atomic_uint next_row;
    double fibre[3], coverage; /* guarded by lock */
    pthread_mutex_t lock;
} groom_job;

static void *worker(void *arg)
{
    groom_job *j = arg;
    for (;;) {
        uint32_t y = atomic_fetch_add(&j->next_row, 1u);
        if (y >= j->size) return NULL;
        double f[3] = {0, 0, 0}, cov = 0;
        for (uint32_t x = 0; x < j->size; x++) {
            double dx = x + 0.5 - 0.5 * j->size, dy = y + 0.5 - 0.5 * j->size;
            double r_disc = 0.5 * j->disc * j->size;
            if (j->disc > 0 && dx * dx + dy * dy > r_disc * r_disc) continue;
            pixel_result r;
            integrator_pixel(j->it, x, y, &r);
            f[0] += r.fibre.r, f[1] += r.fibre.g, f[2] += r.fibre.b, cov += r.coverage;
        }
        pthread_mutex_lock(&j->lock);
        for (int c = 0; c < 3; c++) j->fibre[c] += f[c];
        j->coverage += cov;
        pthread_mutex_unlock(&j->lock);
    }
}

/* One image: the sums of fibre radiance and of coverage over its pixels. */
static int render_batch(const integrator *it, uint32_t size, double disc, uint32_t threads,
                        double fibre[3], double *coverage, mtl_error *e)
{
    groom_job j;
    memset(&j, 0, sizeof j);
    j.it = it, j.size = size, j.disc = disc;
    atomic_init(&j.next_row, 0u);
    pthread_mutex_init(&j.lock, NULL);
    pthread_t tid[GROOM_MAX_THREADS];
    uint32_t started = 0, n = threads < 1 ? 1 : threads;
    if (n > GROOM_MAX_THREADS) n = GROOM_MAX_THREADS;
    for (; started + 1 < n; started++)
        if (pthread_create(&tid[started], NULL, worker, &j) != 0) break;
    (void)worker(&j);
    for (uint32_t i = 0; i < started; i++) pthread_join(tid[i], NULL);
    pthread_mutex_destroy(&j.lock);
    for (int c = 0; c < 3; c++) fibre[c] = j.fibre[c];
    *coverage = j.coverage;
    if (!(j.coverage > 0)) return mtl_error_set(e, "groom: no camera path met a fibre");
    return 0;
}

int groom_fibre_radiance(const mtl_hair_params *params, const groom_setup *g, double out[3],
                         double err[3], double *coverage, mtl_error *e)
{
    if (!params || !g || g->size < 8 || g->batches < 2 || g->spp < g->batches)
        return mtl_error_set(e, "groom: need an image of 8 pixels or more, 2 batches or more "
                                "and at least one sample per batch");
    mtl_hair_params p = *params;
    mtl_hair_resolve_absorption(&p); /* as the preview does, once per render */
    scene world;
    memset(&world, 0, sizeof world);
    scene_layout(&world.grid, g->size, g->size, 1);
    scene_camera(&world.cam, (float)world.grid.cell_w / (float)world.grid.cell_h);
    world.has_ground = g->light != GROOM_FURNACE;
    world.block_count = 1;
    envmap *env = NULL;
    hair_world *hair = NULL;
    int rc = g->light == GROOM_FURNACE  ? envmap_create_constant(1.0f, &env, e)
             : g->light == GROOM_STUDIO ? envmap_create_studio(&env, e)
                                        : envmap_create_sky(&env, e);
    if (rc == 0) rc = hair_world_create(&hair, e);
    double sum[3] = {0, 0, 0}, cov_sum = 0, r_sum[3] = {0, 0, 0}, r_sq[3] = {0, 0, 0};
    uint32_t spp = g->spp / g->batches;
    for (uint32_t b = 0; rc == 0 && b < g->batches; b++) {
        integrator it;
        memset(&it, 0, sizeof it);
        it.world = &world, it.env = env, it.spp = spp, it.max_depth = g->max_depth;
        it.seed = g->seed + b, it.hair = hair, it.hair_params = &p, it.hair_presence = 1.0f;
        double f[3], cov;
        rc = render_batch(&it, g->size, g->disc, g->threads, f, &cov, e);
        if (rc != 0) break;
        for (int c = 0; c < 3; c++) {
            double r = f[c] / cov;
            sum[c] += f[c], r_sum[c] += r, r_sq[c] += r * r;
        }
        cov_sum += cov;
    }
    if (rc == 0) {
        double k = g->batches;
        for (int c = 0; c < 3; c++) {
            out[c] = sum[c] / cov_sum;
            double m = r_sum[c] / k, var = (r_sq[c] - k * m * m) / (k - 1);
            err[c] = sqrt(fmax(0.0, var) / k);
        }
        if (coverage) *coverage = cov_sum / (k * (double)g->size * g->size); /* of all pixels */
    }
    envmap_destroy(&env);
    hair_world_destroy(&hair);
    return rc;
}

int groom_perceived_colour(const mtl_hair_params *p, const groom_setup *g, double out[3],
                           double err[3], mtl_error *e)
{
    if (groom_fibre_radiance(p, g, out, err, NULL, e) != 0) return -1;
    if (g->light == GROOM_FURNACE) return 0;
    mtl_hair_params white = *p;
    white.color_source = MTL_HAIR_COLOR_ABSORPTION;
    white.sigma_a = (mtl_rgb){0, 0, 0};
    double w[3], we[3];
    if (groom_fibre_radiance(&white, g, w, we, NULL, e) != 0) return -1;
    for (int c = 0; c < 3; c++) {
        double r = out[c] / w[c];
        err[c] = r * sqrt(pow(err[c] / out[c], 2) + pow(we[c] / w[c], 2));
        out[c] = r;
    }
    return 0;
}
