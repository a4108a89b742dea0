/*
 * runtime/src/preview/integrator.c - the path tracer of the preview; see
 * integrator.h for the estimator.
 */
#include "integrator.h"

#include <string.h>

#include "bssrdf_event.h"
#include "rng.h"

/* Russian roulette: starts once this many scattering events are behind the
 * path; survival is the throughput luminance clamped to [RR_MIN, RR_MAX], so
 * that dim paths still survive sometimes (no bias, bounded weight 1 / RR_MIN)
 * and bright ones can still end (bounded path length). */
#define RR_START_DEPTH 3
#define RR_MIN 0.05f
#define RR_MAX 0.95f
/* Most cut-out surfaces one ray passes through (two per ball; the bound only
 * stops a pathological loop). */
#define MAX_PASSES 16
/* Samples between two reads of the cancel flag (a few milliseconds of work). */
#define CANCEL_CHECK_SAMPLES 1024
/* No hit beyond this distance: the scene is a few units across. */
#define RAY_TMAX 1e30f

static const float inv_pi = 0.318309886183791f;
static const float two_pi = 6.28318530717959f;
static const float pi = 3.14159265358979f;
/* Smallest sin(theta) the ball's du footprint divides by: at the poles u
 * wraps around a point and its derivative has no useful bound. */
#define FOOTPRINT_MIN_SIN 1e-3f

typedef mtl_rgb rgb;

static rgb rgb_make(float r, float g, float b) { rgb c = {r, g, b}; return c; }
static rgb rgb_mul(rgb a, rgb b) { return rgb_make(a.r * b.r, a.g * b.g, a.b * b.b); }
static rgb rgb_scale(rgb a, float s) { return rgb_make(a.r * s, a.g * s, a.b * s); }
static rgb rgb_add(rgb a, rgb b) { return rgb_make(a.r + b.r, a.g + b.g, a.b + b.b); }
static rgb rgb_sub(rgb a, rgb b) { return rgb_make(a.r - b.r, a.g - b.g, a.b - b.b); }
static int rgb_is_black(rgb a) { return !(a.r > 0 || a.g > 0 || a.b > 0); }
static float rgb_luminance(rgb c) { return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b; }
/* a / b per channel, 0 where b is not positive. */
static rgb rgb_ratio(rgb a, rgb b)
{
    return rgb_make(b.r > 0 ? a.r / b.r : 0, b.g > 0 ? a.g / b.g : 0, b.b > 0 ? a.b / b.b : 0);
}
static int rgb_valid(rgb a)
{
    return isfinite(a.r) && isfinite(a.g) && isfinite(a.b) && a.r >= 0 && a.g >= 0 && a.b >= 0;
}

/* Veach's power heuristic with beta = 2, written as 1 / (1 + (b/a)^2) so that
 * large pdfs do not overflow when squared. */
static float power_heuristic(float pdf_a, float pdf_b)
{
    if (!(pdf_a > 0)) return 0;
    if (!(pdf_b > 0)) return 1;
    float r = pdf_b / pdf_a;
    return 1.0f / (1.0f + r * r);
}

/* What a cell's ball is made of: its block, the BSDF prepared for it (NULL:
 * set up at each hit) and its options (with the block's texture sampler). */
typedef struct material {
    const mtl_block *block;
    const mtl_bsdf *prepared;
    const mtl_bsdf_options *opt;
    int subsurface;              /* trace the BSSRDF of the block's subsurface lobe */
    const mtl_bssrdf *bssrdf;    /* its BSSRDF set up once at footprint 0 (NULL: set up
                                    at each hit from the pattern program's values) */
} material;

/* The material at a hit: the block's BSDF on a ball, the checker Lambert on
 * the ground. */
typedef struct surface {
    const hit *at;
    int is_ball;
    rgb albedo; /* ground */
    mtl_bsdf bsdf; /* ball */
    mtl_shading_point sp; /* ball: where bsdf was set up */
} surface;

/* The ball is a solid when its block refracts (the glass lobe needs the
 * outward normal to tell entering from leaving); otherwise it is a thin
 * two-sided shell, whose shading normal faces the viewer, so that the inside
 * seen through a cut-out is shaded rather than black. */
/* The uv derivatives of a footprint `width` (scene units, the ray cone's
 * width at the hit) on the ball or the ground, axis-aligned: image x along u,
 * y along v. On the unit ball u = azimuth / 2 pi changes by 1 / (2 pi sin
 * theta) per unit length, v = polar angle / pi by 1 / pi; the ground's uv is
 * its (x, z). An isotropic estimate: the footprint is not projected on the
 * surface, which the texture filter's anisotropy would need. */
static void uv_footprint(const hit *h, float width, mtl_shading_point *sp)
{
    if (h->kind == HIT_GROUND) {
        sp->dudx = width, sp->dvdy = width;
        return;
    }
    float sin_theta = sqrtf(fmaxf(0.0f, 1.0f - h->normal.y * h->normal.y));
    sp->dudx = width / (two_pi * fmaxf(sin_theta, FOOTPRINT_MIN_SIN));
    sp->dvdy = width / pi;
}

static void surface_setup(surface *s, hit *h, const mtl_block *block, const mtl_bsdf *prepared,
                          vec3 wo, const mtl_bsdf_options *opt, float width)
{
    scene_shading_frame(h);
    s->at = h;
    s->is_ball = h->kind == HIT_BALL;
    if (!s->is_ball) {
        s->albedo = scene_ground_albedo(h);
        return;
    }
    vec3 n = h->normal;
    int solid = (block->active_lobes & (1u << MTL_LOBE_GLASS)) != 0;
    if (!solid && vec3_dot(n, wo) < 0) n = vec3_scale(n, -1.0f);
    mtl_shading_point sp = {n, h->tangent, h->u, h->v, width, 0, 0, 0, 0};
    uv_footprint(h, width, &sp);
    s->sp = sp;
    if (prepared)
        (void)mtl_bsdf_setup_from(&s->bsdf, prepared, &sp);
    else
        (void)mtl_bsdf_setup(&s->bsdf, block, &sp, opt);
}

/* f and pdf of the ground's Lambert: albedo / pi on the upper side only. */
static void ground_eval(const surface *s, vec3 wo, vec3 wi, mtl_bsdf_eval_result *out)
{
    float co = wo.y, ci = wi.y;
    int upper = co > 0 && ci > 0;
    out->value = upper ? rgb_scale(s->albedo, inv_pi) : rgb_make(0, 0, 0);
    out->pdf = upper ? ci * inv_pi : 0;
}

/* Cosine-weighted hemisphere about +y (Malley's method on a uniform disc). */
static int ground_sample(const surface *s, vec3 wo, const float u[3], mtl_bsdf_sample_result *out)
{
    memset(out, 0, sizeof *out);
    if (!(wo.y > 0)) return 0;
    float r = sqrtf(u[0]), phi = two_pi * u[1];
    float y = sqrtf(fmaxf(0.0f, 1.0f - u[0]));
    if (!(y > 0)) return 0;
    out->wi = vec3_make(r * cosf(phi), y, r * sinf(phi));
    out->value = rgb_scale(s->albedo, inv_pi);
    out->pdf = y * inv_pi;
    out->flags = MTL_BSDF_REFLECTION | MTL_BSDF_DIFFUSE;
    out->eta = 1;
    out->lobe = MTL_LOBE_DIFFUSE;
    return 1;
}

/* f and pdf at s; lobe_value (NULL: not wanted; only asked for on the ball)
 * gets each lobe's share. */
static void surface_eval(const surface *s, vec3 wo, vec3 wi, mtl_bsdf_eval_result *out,
                         rgb *lobe_value)
{
    if (s->is_ball && lobe_value)
        mtl_bsdf_eval_lobes(&s->bsdf, wo, wi, out, lobe_value);
    else if (s->is_ball)
        mtl_bsdf_eval(&s->bsdf, wo, wi, out);
    else
        ground_eval(s, wo, wi, out);
}

static int surface_sample(const surface *s, vec3 wo, pcg32 *rng, mtl_bsdf_sample_result *out)
{
    float u[3] = {pcg32_float(rng), pcg32_float(rng), pcg32_float(rng)};
    return s->is_ball ? mtl_bsdf_sample(&s->bsdf, wo, u, out) : ground_sample(s, wo, u, out);
}

/* The ball's presence at hit h: the block's, or what its pattern program
 * gives there (the textures of `opt`). */
static float presence_at(const mtl_block *block, const hit *h, const mtl_bsdf_options *opt)
{
    if (block->program.op_count == 0) return block->params.presence;
    hit at = *h;
    scene_shading_frame(&at);
    mtl_shading_point sp = {at.normal, at.tangent, at.u, at.v, 0, 0, 0, 0, 0};
    mtl_params p;
    (void)mtl_pattern_run(block, &sp, opt->textures, &p);
    return p.presence;
}

/* Whether a ray that hit the ball skips it: with probability 1 - presence. */
static int passes_through(const mtl_block *block, const hit *h, const mtl_bsdf_options *opt,
                          pcg32 *rng)
{
    float presence = presence_at(block, h, opt);
    return presence < 1.0f && pcg32_float(rng) >= presence;
}

/* Visibility of the environment from hit `from` along wi: 0 behind the
 * ground or an opaque ball, times 1 - presence per cut-out surface crossed. */
static float transmittance(const integrator *it, const material *m, const hit *from, vec3 wi)
{
    ray r = scene_spawn(from, wi);
    float t = 1.0f;
    for (int i = 0; i < MAX_PASSES; i++) {
        hit h = scene_intersect(it->world, &r, RAY_TMAX);
        if (h.kind == HIT_NONE) return t;
        if (h.kind == HIT_GROUND) return 0;
        t *= 1.0f - presence_at(m->block, &h, m->opt);
        if (!(t > 0)) return 0;
        r = scene_spawn(&h, wi);
    }
    return 0;
}

/* f at s without the BSSRDF's share of the subsurface lobe: lobe_value's
 * subsurface entry and value lose lod * f_ss (lod NULL: nothing to remove). */
static void remove_bssrdf_share(const rgb *lod, mtl_bsdf_eval_result *ev,
                                rgb lobe_value[MTL_LOBE_REAL_COUNT])
{
    rgb cut = rgb_mul(*lod, lobe_value[MTL_LOBE_SUBSURFACE]);
    lobe_value[MTL_LOBE_SUBSURFACE] = rgb_sub(lobe_value[MTL_LOBE_SUBSURFACE], cut);
    ev->value = rgb_sub(ev->value, cut);
    ev->value = rgb_make(fmaxf(ev->value.r, 0), fmaxf(ev->value.g, 0), fmaxf(ev->value.b, 0));
}

/* Light sampling at surface s: one environment sample, weighted against the
 * BSDF's pdf, times `weight`. `lobes` (NULL: not wanted) receives each lobe's
 * share. `lod` (NULL: none) is the BSSRDF's share of the subsurface lobe,
 * left out of f here (bssrdf_event.h). */
static rgb direct_light(const integrator *it, const material *m, const surface *s, vec3 wo,
                        pcg32 *rng, rgb *lobes, const rgb *lod, float weight)
{
    rgb none = {0, 0, 0};
    float u0 = pcg32_float(rng), u1 = pcg32_float(rng), pdf_light = 0;
    vec3 wi;
    rgb le = envmap_sample(it->env, u0, u1, &wi, &pdf_light);
    if (!(pdf_light > 0) || rgb_is_black(le)) return none;
    mtl_bsdf_eval_result ev;
    rgb lobe_value[MTL_LOBE_REAL_COUNT];
    surface_eval(s, wo, wi, &ev, (lobes || lod) ? lobe_value : NULL);
    if (lod) remove_bssrdf_share(lod, &ev, lobe_value);
    if (rgb_is_black(ev.value)) return none;
    float vis = transmittance(it, m, s->at, wi);
    if (!(vis > 0)) return none;
    float cos_i = fabsf(vec3_dot(s->at->normal, wi));
    float scale = weight * cos_i * vis * power_heuristic(pdf_light, ev.pdf) / pdf_light;
    if (lobes)
        for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++)
            lobes[l] = rgb_add(lobes[l], rgb_scale(rgb_mul(lobe_value[l], le), scale));
    return rgb_scale(rgb_mul(ev.value, le), scale);
}

/* Light found by a BSDF-sampled (or camera) ray that left the scene. */
static rgb escaped(const integrator *it, vec3 dir, int after_delta, float bsdf_pdf)
{
    rgb le = envmap_eval(it->env, dir);
    if (after_delta) return le;
    return rgb_scale(le, power_heuristic(bsdf_pdf, envmap_pdf(it->env, dir)));
}

/* The lobe shares of the first scattering event: f_L / f at the sampled
 * direction, or all of it for the lobe of a delta sample. */
static void primary_shares(const surface *s, vec3 wo, const mtl_bsdf_sample_result *sm,
                           const rgb *lod, rgb share[MTL_LOBE_REAL_COUNT])
{
    memset(share, 0, sizeof(rgb) * MTL_LOBE_REAL_COUNT);
    if (sm->flags & MTL_BSDF_SPECULAR) {
        if (sm->lobe >= 0 && sm->lobe < MTL_LOBE_REAL_COUNT) share[sm->lobe] = rgb_make(1, 1, 1);
        return;
    }
    mtl_bsdf_eval_result ev;
    rgb lobe_value[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_eval_lobes(&s->bsdf, wo, sm->wi, &ev, lobe_value);
    if (lod) remove_bssrdf_share(lod, &ev, lobe_value);
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++) share[l] = rgb_ratio(lobe_value[l], ev.value);
}

/* Per-path record of what the AOVs need. */
typedef struct path_aov {
    rgb *lobes;                     /* NULL: no lobe AOVs; else MTL_LOBE_REAL_COUNT sums */
    int on_ball;                    /* the first scattering event is on a ball (coverage) */
    int split;                      /* the lobe shares of that event are known */
    rgb share[MTL_LOBE_REAL_COUNT]; /* its lobe shares */
    rgb before;                     /* radiance gathered up to and including its light sample */
} path_aov;

/* Russian roulette on throughput *beta; returns 0 when the path ends. */
static int roulette(rgb *beta, pcg32 *rng)
{
    float q = fminf(RR_MAX, fmaxf(RR_MIN, rgb_luminance(*beta)));
    if (pcg32_float(rng) >= q) return 0;
    *beta = rgb_scale(*beta, 1.0f / q);
    return 1;
}

/* The subsurface state of ball hit s, when its BSSRDF event is possible:
 * footprint `width` (none with MTL_PREVIEW_SUBSURFACE_BSSRDF). */
static int subsurface_begin(const integrator *it, const material *m, const surface *s, vec3 wo,
                            float width, sss_vertex *sv)
{
    float footprint = it->subsurface == MTL_PREVIEW_SUBSURFACE_BSSRDF ? 0 : width;
    if (m->bssrdf) return sss_event_begin(m->bssrdf, NULL, s->at, wo, footprint, &s->bsdf, sv);
    mtl_params p;
    (void)mtl_pattern_run(m->block, &s->sp, m->opt->textures, &p);
    return sss_event_begin(NULL, &p, s->at, wo, footprint, &s->bsdf, sv);
}

/* Light sampling at a BSSRDF exit: a Lambertian with the factor of
 * sss_event_exit_factor, weighted against the cosine continuation. */
static rgb exit_direct_light(const integrator *it, const material *m, const surface *s, vec3 wo,
                             const sss_vertex *sv, const hit *exit, pcg32 *rng)
{
    rgb none = {0, 0, 0};
    float u0 = pcg32_float(rng), u1 = pcg32_float(rng), pdf_light = 0;
    vec3 wi;
    rgb le = envmap_sample(it->env, u0, u1, &wi, &pdf_light);
    if (!(pdf_light > 0) || rgb_is_black(le)) return none;
    float cos_i = vec3_dot(exit->normal, wi);
    if (!(cos_i > 0)) return none;
    rgb k = sss_event_exit_factor(sv, &s->bsdf, wo, exit->normal, wi);
    if (rgb_is_black(k)) return none;
    float vis = transmittance(it, m, exit, wi);
    if (!(vis > 0)) return none;
    float scale = cos_i * vis * power_heuristic(pdf_light, cos_i * inv_pi) / pdf_light;
    return rgb_scale(rgb_mul(k, le), scale);
}

/* The path's state between scattering events. */
typedef struct path_state {
    rgb sum, beta;   /* radiance gathered, throughput */
    int after_delta; /* the last event was a delta sample */
    float bsdf_pdf;  /* the density of the last sampled direction (MIS at the next hit) */
    ray next;        /* the ray to the next event */
} path_state;

/* The BSSRDF event at ball hit s: find an exit, light it, continue with a
 * cosine direction from it. `aov` (NULL: not the AOV's event) gets all of the
 * event's light in the subsurface lobe. Returns 0 when the path ends. */
static int bssrdf_event(const integrator *it, const material *m, const surface *s, vec3 wo,
                        const sss_vertex *sv, pcg32 *rng, path_aov *aov, path_state *ps)
{
    hit exit;
    rgb w;
    if (!sss_event_exit(sv, rng, &exit, &w)) return 0;
    ps->beta = rgb_mul(ps->beta, rgb_scale(w, 1.0f / sv->p_event));
    rgb direct = rgb_mul(ps->beta, exit_direct_light(it, m, s, wo, sv, &exit, rng));
    ps->sum = rgb_add(ps->sum, direct);
    if (aov) {
        aov->lobes[MTL_LOBE_SUBSURFACE] = rgb_add(aov->lobes[MTL_LOBE_SUBSURFACE], direct);
        memset(aov->share, 0, sizeof aov->share);
        aov->share[MTL_LOBE_SUBSURFACE] = rgb_make(1, 1, 1);
        aov->split = 1;
        aov->before = ps->sum;
    }
    float u0 = pcg32_float(rng), u1 = pcg32_float(rng), pdf = 0;
    vec3 wi = sss_event_exit_direction(exit.normal, u0, u1, &pdf);
    if (!(pdf > 0)) return 0;
    rgb k = sss_event_exit_factor(sv, &s->bsdf, wo, exit.normal, wi);
    ps->beta = rgb_mul(ps->beta, rgb_scale(k, vec3_dot(exit.normal, wi) / pdf));
    ps->after_delta = 0;
    ps->bsdf_pdf = pdf;
    ps->next = scene_spawn(&exit, wi);
    return 1;
}

/* sm's value without the BSSRDF's share `lod` of the subsurface lobe: with
 * MIS the whole BSDF minus lod f_ss at sm->wi; without, the chosen lobe's
 * value, scaled by 1 - lod if it is the subsurface. Delta samples keep it. */
static void sample_without_bssrdf(const integrator *it, const surface *s, vec3 wo, const rgb *lod,
                                  mtl_bsdf_sample_result *sm)
{
    if (sm->flags & MTL_BSDF_SPECULAR) return;
    if (it->bsdf.no_mis) {
        if (sm->lobe == MTL_LOBE_SUBSURFACE)
            sm->value = rgb_mul(sm->value, rgb_sub(rgb_make(1, 1, 1), *lod));
        return;
    }
    mtl_bsdf_eval_result ev;
    rgb lobe_value[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_eval_lobes(&s->bsdf, wo, sm->wi, &ev, lobe_value);
    remove_bssrdf_share(lod, &ev, lobe_value);
    sm->value = ev.value;
}

/* The BSDF event at surface s (ball or ground): light sampling, then a
 * BSDF-sampled continuation, times `weight` (1 / the probability of this
 * event); `lod` (NULL: none) is the BSSRDF's share, left out of f. Returns 0
 * when the path ends. */
static int bsdf_event(const integrator *it, const material *m, const surface *s, vec3 wo,
                      const rgb *lod, float weight, pcg32 *rng, path_aov *aov, path_state *ps)
{
    ps->sum = rgb_add(ps->sum, rgb_mul(ps->beta, direct_light(it, m, s, wo, rng,
                                                              aov ? aov->lobes : NULL, lod,
                                                              weight)));
    mtl_bsdf_sample_result sm;
    if (!surface_sample(s, wo, rng, &sm) || !(sm.pdf > 0)) return 0;
    if (lod) sample_without_bssrdf(it, s, wo, lod, &sm);
    if (aov) {
        primary_shares(s, wo, &sm, lod, aov->share);
        aov->split = 1;
        aov->before = ps->sum;
    }
    float cos_i = fabsf(vec3_dot(s->at->normal, sm.wi));
    ps->beta = rgb_mul(ps->beta, rgb_scale(sm.value, weight * cos_i / sm.pdf));
    ps->after_delta = (sm.flags & MTL_BSDF_SPECULAR) != 0;
    ps->bsdf_pdf = sm.pdf;
    /* Without one-sample MIS, sm.pdf is the chosen lobe's alone; the
     * light-sampling weight needs the density with which the BSDF as a
     * whole produced wi, the mixture pdf. */
    if (s->is_ball && it->bsdf.no_mis && !ps->after_delta)
        ps->bsdf_pdf = mtl_bsdf_pdf(&s->bsdf, wo, sm.wi);
    ps->next = scene_spawn(s->at, sm.wi);
    return 1;
}

/* One scattering event at hit h: the BSSRDF event with its probability when
 * the hit has one, else (or otherwise) the BSDF event. Returns 0 when the
 * path ends. */
static int scatter(const integrator *it, const material *m, hit *h, float width, int first,
                   pcg32 *rng, path_aov *aov, path_state *ps)
{
    surface s;
    vec3 wo = vec3_scale(ps->next.dir, -1.0f);
    surface_setup(&s, h, m->block, m->prepared, wo, m->opt, width);
    if (first) aov->on_ball = s.is_ball;
    path_aov *primary = first && aov->lobes && s.is_ball ? aov : NULL;
    sss_vertex sv;
    int sss = s.is_ball && m->subsurface && subsurface_begin(it, m, &s, wo, width, &sv);
    if (!sss) return bsdf_event(it, m, &s, wo, NULL, 1.0f, rng, primary, ps);
    if (pcg32_float(rng) < sv.p_event) return bssrdf_event(it, m, &s, wo, &sv, rng, primary, ps);
    return bsdf_event(it, m, &s, wo, &sv.lod, 1.0f / (1.0f - sv.p_event), rng, primary, ps);
}

/* Radiance along camera ray r in the cell of material m. */
static rgb radiance(const integrator *it, const material *m, ray r, pcg32 *rng, path_aov *aov)
{
    path_state ps = {{0, 0, 0}, {1, 1, 1}, 1, 0, r};
    int passes = 0;
    float travelled = 0; /* path length from the camera: the ray cone's width */
    for (uint32_t depth = 0;;) {
        hit h = scene_intersect(it->world, &ps.next, RAY_TMAX);
        if (h.kind == HIT_NONE) {
            rgb le = escaped(it, ps.next.dir, ps.after_delta, ps.bsdf_pdf);
            ps.sum = rgb_add(ps.sum, rgb_mul(ps.beta, le));
            break;
        }
        travelled += h.t;
        if (h.kind == HIT_BALL && passes < MAX_PASSES &&
            passes_through(m->block, &h, m->opt, rng)) {
            passes++;
            ps.next = scene_spawn(&h, ps.next.dir);
            continue;
        }
        if (depth >= it->max_depth) break;
        if (!scatter(it, m, &h, travelled * it->pixel_spread, depth == 0, rng, aov, &ps)) break;
        depth++;
        if (rgb_is_black(ps.beta)) break;
        if (depth >= RR_START_DEPTH && !roulette(&ps.beta, rng)) break;
    }
    return ps.sum;
}

/* ------------------------------------------------------- hair scene -- */

/* A vertex of a hair-scene path: a fibre or the ground. */
typedef struct hair_vertex {
    int on_fibre;
    hair_hit fibre;
    hit ground;
    vec3 x, y, z; /* fibre frame: +x the tangent, +z toward wo across the fibre */
    mtl_hair_state state;
} hair_vertex;

/* The nearest fibre or ground hit of r (fibres other than `ignore`); 0 when
 * the ray leaves the scene. `see_fibres` 0: the ground alone. */
static int hair_trace(const integrator *it, const ray *r, uint32_t ignore, int see_fibres,
                      hair_vertex *v)
{
    float tmax = RAY_TMAX;
    v->on_fibre = see_fibres && hair_world_intersect(it->hair, r, tmax, ignore, &v->fibre);
    if (v->on_fibre) tmax = v->fibre.t;
    if (scene_intersect_ground(it->world, r, tmax, &v->ground)) v->on_fibre = 0;
    else if (!v->on_fibre) return 0;
    return 1;
}

/* The fibre frame at a hit seen from wo: z is wo's part across the tangent. */
static void fibre_frame(hair_vertex *v, vec3 wo)
{
    vec3 x = v->fibre.tangent;
    v->x = x;
    v->z = vec3_normalize(vec3_madd(wo, x, -vec3_dot(wo, x)));
    v->y = vec3_cross(v->z, x);
}

static vec3 to_fibre(const hair_vertex *v, vec3 w)
{
    return vec3_make(vec3_dot(w, v->x), vec3_dot(w, v->y), vec3_dot(w, v->z));
}

static vec3 from_fibre(const hair_vertex *v, vec3 w)
{
    return vec3_madd(vec3_madd(vec3_scale(v->x, w.x), v->y, w.y), v->z, w.z);
}

/* Where a ray leaving vertex v starts, and which curve it must not hit. */
static ray hair_spawn(const hair_vertex *v, vec3 dir, uint32_t *ignore)
{
    *ignore = v->on_fibre ? v->fibre.curve : HAIR_NO_CURVE;
    if (v->on_fibre) {
        ray r = {v->fibre.point, dir};
        return r;
    }
    return scene_spawn(&v->ground, dir);
}

/* Whether the camera or a bounce ray skips a fibre: probability 1 - presence. */
static int hair_passes(const integrator *it, pcg32 *rng)
{
    return it->hair_presence < 1.0f && pcg32_float(rng) >= it->hair_presence;
}

/* Visibility of the environment from v along wi: 0 behind the ground, times
 * 1 - presence per fibre crossed (none with hair_unshadowed). */
static float hair_transmittance(const integrator *it, const hair_vertex *from, vec3 wi)
{
    if (it->hair_unshadowed) return 1.0f;
    uint32_t ignore;
    ray r = hair_spawn(from, wi, &ignore);
    if (it->hair_presence >= 1.0f) {
        hit g;
        return scene_intersect_ground(it->world, &r, RAY_TMAX, &g) ||
                       hair_world_occluded(it->hair, &r, RAY_TMAX, ignore)
                   ? 0.0f
                   : 1.0f;
    }
    float t = 1.0f;
    for (int i = 0; i < MAX_PASSES; i++) {
        hair_vertex v;
        if (!hair_trace(it, &r, ignore, 1, &v)) return t;
        if (!v.on_fibre) return 0;
        t *= 1.0f - it->hair_presence;
        if (!(t > 0)) return 0;
        r = hair_spawn(&v, wi, &ignore);
    }
    return 0;
}

/* S (fibre) or f cos (ground) and the pdf of wi at v. */
static rgb hair_vertex_eval(const hair_vertex *v, vec3 wo, vec3 wi, float *pdf)
{
    if (v->on_fibre) {
        rgb value;
        mtl_hair_eval(&v->state, to_fibre(v, wo), to_fibre(v, wi), &value, pdf);
        return value;
    }
    int upper = wo.y > 0 && wi.y > 0;
    *pdf = upper ? wi.y * inv_pi : 0;
    return upper ? rgb_scale(scene_ground_albedo(&v->ground), wi.y * inv_pi) : rgb_make(0, 0, 0);
}

/* Sample wi at v: *weight is value / pdf (with the ground's cosine). */
static int hair_vertex_sample(const hair_vertex *v, vec3 wo, pcg32 *rng, vec3 *wi, rgb *weight,
                              float *pdf)
{
    float u[4];
    for (int k = 0; k < 4; k++) u[k] = pcg32_float(rng);
    if (v->on_fibre) {
        vec3 local;
        rgb value;
        if (!mtl_hair_sample(&v->state, to_fibre(v, wo), u, &local, &value, pdf) || !(*pdf > 0))
            return 0;
        *wi = from_fibre(v, local);
        *weight = rgb_scale(value, 1.0f / *pdf);
        return 1;
    }
    surface g;
    g.at = &v->ground, g.is_ball = 0, g.albedo = scene_ground_albedo(&v->ground);
    mtl_bsdf_sample_result sm;
    if (!ground_sample(&g, wo, u, &sm) || !(sm.pdf > 0)) return 0;
    *wi = sm.wi, *pdf = sm.pdf;
    *weight = rgb_scale(sm.value, sm.wi.y / sm.pdf);
    return 1;
}

/* One environment sample at v, weighted against v's sampling pdf. */
static rgb hair_direct(const integrator *it, const hair_vertex *v, vec3 wo, pcg32 *rng)
{
    rgb none = {0, 0, 0};
    float u0 = pcg32_float(rng), u1 = pcg32_float(rng), pdf_light = 0, pdf = 0;
    vec3 wi;
    rgb le = envmap_sample(it->env, u0, u1, &wi, &pdf_light);
    if (!(pdf_light > 0) || rgb_is_black(le)) return none;
    rgb f = hair_vertex_eval(v, wo, wi, &pdf);
    if (rgb_is_black(f)) return none;
    float vis = hair_transmittance(it, v, wi);
    if (!(vis > 0)) return none;
    return rgb_scale(rgb_mul(f, le), vis * power_heuristic(pdf_light, pdf) / pdf_light);
}

/* Radiance along camera ray r in the hair scene; *on_fibre: whether the
 * first scattering event is on a fibre. */
static rgb hair_radiance(const integrator *it, ray r, pcg32 *rng, int *on_fibre)
{
    rgb sum = {0, 0, 0}, beta = {1, 1, 1};
    float bsdf_pdf = 0;
    int from_camera = 1, passes = 0;
    uint32_t ignore = HAIR_NO_CURVE;
    for (uint32_t depth = 0;;) {
        hair_vertex v;
        int see_fibres = depth == 0 || !it->hair_unshadowed;
        if (!hair_trace(it, &r, ignore, see_fibres, &v) || (depth > 0 && it->hair_unshadowed)) {
            rgb le = envmap_eval(it->env, r.dir);
            if (!from_camera) le = rgb_scale(le, power_heuristic(bsdf_pdf, envmap_pdf(it->env, r.dir)));
            sum = rgb_add(sum, rgb_mul(beta, le));
            break;
        }
        if (v.on_fibre && passes < MAX_PASSES && hair_passes(it, rng)) {
            passes++;
            r = hair_spawn(&v, r.dir, &ignore);
            continue;
        }
        if (depth == 0) *on_fibre = v.on_fibre;
        if (depth >= it->max_depth) break;
        vec3 wo = vec3_scale(r.dir, -1.0f), wi;
        if (v.on_fibre) {
            fibre_frame(&v, wo);
            (void)mtl_hair_setup(&v.state, it->hair_params, v.fibre.h);
        }
        sum = rgb_add(sum, rgb_mul(beta, hair_direct(it, &v, wo, rng)));
        rgb weight;
        if (!hair_vertex_sample(&v, wo, rng, &wi, &weight, &bsdf_pdf)) break;
        beta = rgb_mul(beta, weight);
        from_camera = 0;
        depth++;
        if (rgb_is_black(beta)) break;
        if (depth >= RR_START_DEPTH && !roulette(&beta, rng)) break;
        r = hair_spawn(&v, wi, &ignore);
    }
    return sum;
}

/* Running sums of one pixel's samples. */
typedef struct pixel_sums {
    double sum[3], sq[3];                   /* radiance and its square, valid paths */
    double lobes[MTL_LOBE_REAL_COUNT][3];   /* lobe AOVs, valid paths */
    uint32_t on_ball;                       /* paths whose first event is on a ball */
    uint32_t invalid;                       /* paths of NaN, infinite or negative radiance */
} pixel_sums;

/* Add the split of one path's radiance to the AOV sums. */
static void add_path_aovs(const path_aov *aov, rgb total, double sums[][3])
{
    rgb after = rgb_sub(total, aov->before);
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++) {
        rgb v = aov->lobes[l];
        if (aov->split) v = rgb_add(v, rgb_mul(aov->share[l], after));
        sums[l][0] += v.r, sums[l][1] += v.g, sums[l][2] += v.b;
    }
}

/* Count one path of radiance l. Coverage is geometry: an invalid path counts
 * there too, and as black everywhere else. */
static void add_sample(pixel_sums *ps, const path_aov *aov, rgb l)
{
    ps->on_ball += (uint32_t)aov->on_ball;
    if (!rgb_valid(l)) {
        ps->invalid++;
        return;
    }
    ps->sum[0] += l.r, ps->sum[1] += l.g, ps->sum[2] += l.b;
    ps->sq[0] += (double)l.r * l.r, ps->sq[1] += (double)l.g * l.g;
    ps->sq[2] += (double)l.b * l.b;
    if (aov->lobes) add_path_aovs(aov, l, ps->lobes);
}

/* Mean and variance of the mean from the sums of n values and squares. */
static void finish_moments(const double sum[3], const double sq[3], uint32_t n, pixel_result *out)
{
    double m[3], v[3];
    for (int c = 0; c < 3; c++) {
        m[c] = sum[c] / n;
        v[c] = n > 1 ? (sq[c] - sum[c] * m[c]) / ((double)n * (n - 1)) : 0;
        if (v[c] < 0) v[c] = 0;
    }
    out->mean = rgb_make((float)m[0], (float)m[1], (float)m[2]);
    out->variance = rgb_make((float)v[0], (float)v[1], (float)v[2]);
}

/* The pixel's estimates from the sums of n paths. */
static void finish_pixel(const pixel_sums *ps, uint32_t n, int want_aovs, pixel_result *out)
{
    finish_moments(ps->sum, ps->sq, n, out);
    out->invalid = ps->invalid;
    out->coverage = (float)((double)ps->on_ball / n);
    for (int l = 0; want_aovs && l < MTL_LOBE_REAL_COUNT; l++)
        out->lobe[l] = rgb_make((float)(ps->lobes[l][0] / n), (float)(ps->lobes[l][1] / n),
                                (float)(ps->lobes[l][2] / n));
}

/* A pixel of the hair scene: the same streams, sums and moments as a ball's. */
static void hair_pixel(const integrator *it, uint32_t x, uint32_t y, pixel_result *out)
{
    uint32_t cx, cy;
    if (scene_cell_of(&it->world->grid, x, y, &cx, &cy) < 0) return;
    pcg32 rng;
    pcg32_seed_pixel(&rng, it->seed, (uint64_t)y * it->world->grid.width + x);
    pixel_sums ps;
    memset(&ps, 0, sizeof ps);
    double fibre[3] = {0, 0, 0};
    for (uint32_t s = 0; s < it->spp; s++) {
        if (s % CANCEL_CHECK_SAMPLES == CANCEL_CHECK_SAMPLES - 1 && it->cancel && *it->cancel)
            break;
        path_aov aov = {NULL, 0, 0, {{0, 0, 0}}, {0, 0, 0}};
        float jx = pcg32_float(&rng), jy = pcg32_float(&rng);
        rgb l = hair_radiance(it, scene_camera_ray(it->world, cx, cy, jx, jy), &rng,
                              &aov.on_ball);
        add_sample(&ps, &aov, l);
        if (aov.on_ball && rgb_valid(l)) fibre[0] += l.r, fibre[1] += l.g, fibre[2] += l.b;
    }
    finish_pixel(&ps, it->spp, 0, out);
    out->fibre = rgb_make((float)(fibre[0] / it->spp), (float)(fibre[1] / it->spp),
                          (float)(fibre[2] / it->spp));
}

void integrator_pixel(const integrator *it, uint32_t x, uint32_t y, pixel_result *out)
{
    if (it->hair) {
        memset(out, 0, sizeof *out);
        hair_pixel(it, x, y, out);
        return;
    }
    memset(out, 0, sizeof *out);
    uint32_t cx, cy;
    int cell = scene_cell_of(&it->world->grid, x, y, &cx, &cy);
    if (cell < 0) return;
    material m = {it->world->blocks[cell], NULL, &it->block_bsdf[cell], 0, NULL};
    /* a block with a pattern program varies per point: set up at every hit */
    int constant = m.block->program.op_count == 0;
    if (it->prepared && constant) m.prepared = &it->prepared[cell];
    m.subsurface = it->subsurface != MTL_PREVIEW_SUBSURFACE_LAMBERT &&
                   (m.block->active_lobes & (1u << MTL_LOBE_SUBSURFACE)) != 0;
    if (m.subsurface && constant) m.bssrdf = &it->bssrdf[cell];
    pcg32 rng;
    pcg32_seed_pixel(&rng, it->seed, (uint64_t)y * it->world->grid.width + x);
    pixel_sums ps;
    memset(&ps, 0, sizeof ps);
    rgb lobes[MTL_LOBE_REAL_COUNT];
    for (uint32_t s = 0; s < it->spp; s++) {
        if (s % CANCEL_CHECK_SAMPLES == CANCEL_CHECK_SAMPLES - 1 && it->cancel && *it->cancel)
            break;
        path_aov aov = {it->want_aovs ? lobes : NULL, 0, 0, {{0, 0, 0}}, {0, 0, 0}};
        if (aov.lobes) memset(lobes, 0, sizeof lobes);
        float jx = pcg32_float(&rng), jy = pcg32_float(&rng);
        rgb l = radiance(it, &m, scene_camera_ray(it->world, cx, cy, jx, jy), &rng, &aov);
        add_sample(&ps, &aov, l);
    }
    finish_pixel(&ps, it->spp, it->want_aovs, out);
}
