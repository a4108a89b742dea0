/*
 * runtime/src/preview/bssrdf_event.c - subsurface scattering in the preview:
 * the BSSRDF event of a ball hit (see bssrdf_event.h for the estimator).
 */
#include "bssrdf_event.h"

#include <string.h>

/* How far inside the surface a walk starts: clears the entry point's own
 * surface for the ball's intersection (float positions near 1 carry ~1e-7
 * absolute error) while staying well below any mean free path the preview
 * resolves (a pixel footprint is ~1e-2 scene units; the LOD makes a shorter
 * path Lambert). */
#define WALK_ENTRY_OFFSET 1e-5f
/* Below this cosine between the exit's and the entry's normals M is the half
 * turn about a tangent (the rotation axis of the general formula vanishes). */
#define OPPOSITE_NORMALS_COS -0.9999f

typedef mtl_rgb rgb;

static rgb rgb_make(float r, float g, float b) { rgb c = {r, g, b}; return c; }
static float rgb_get(rgb c, int i) { return i == 0 ? c.r : (i == 1 ? c.g : c.b); }
static void rgb_put(rgb *c, int i, float v)
{
    if (i == 0) c->r = v;
    else if (i == 1) c->g = v;
    else c->b = v;
}
static int rgb_finite_nonneg(rgb c)
{
    return isfinite(c.r) && isfinite(c.g) && isfinite(c.b) && c.r >= 0 && c.g >= 0 && c.b >= 0;
}

/* An orthonormal basis (t, s, n) for unit n: Duff et al. 2017, "Building an
 * Orthonormal Basis, Revisited" (JCGT 6(1)), listing 3. */
static void frame_of(vec3 n, vec3 *t, vec3 *s)
{
    float sign = copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z), b = n.x * n.y * a;
    *t = vec3_make(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    *s = vec3_make(b, sign + n.y * n.y * a, -n.y);
}

static vec3 to_world(const sss_vertex *v, vec3 l)
{
    return vec3_madd(vec3_madd(vec3_scale(v->t, l.x), v->s, l.y), v->n, l.z);
}

static vec3 to_local(const sss_vertex *v, vec3 w)
{
    return vec3_make(vec3_dot(w, v->t), vec3_dot(w, v->s), vec3_dot(w, v->n));
}

static const float luminance_weight[3] = {0.2126f, 0.7152f, 0.0722f};

/* lod, norm and p_event from the set-up BSSRDF and the lobe's selection
 * probability: p_event = P * sum_c Y_c gain A_c W_c / sum_c Y_c gain A_c. */
static int event_weights(sss_vertex *v, float p_subsurface)
{
    double with_profile = 0, all = 0;
    for (int c = 0; c < 3; c++) {
        const mtl_bssrdf_channel *ch = &v->b.ch[c];
        double a = (double)luminance_weight[c] * v->b.gain * ch->albedo;
        all += a;
        if (!(v->b.active & (1u << c))) continue;
        with_profile += a * ch->lod_weight;
        rgb_put(&v->lod, c, ch->lod_weight);
        rgb_put(&v->norm, c, 1.0f / (v->b.gain * ch->albedo));
    }
    float p = all > 0 ? (float)(p_subsurface * (with_profile / all)) : 0;
    v->p_event = p < 1 ? p : 1;
    return v->p_event > 0 && rgb_finite_nonneg(v->norm);
}

int sss_event_begin(const mtl_bssrdf *prepared, const mtl_params *params, const hit *h, vec3 wo,
                    float footprint, const mtl_bsdf *bsdf, sss_vertex *v)
{
    memset(v, 0, sizeof *v);
    if (!(vec3_dot(h->normal, wo) > 0)) return 0; /* seen from inside: BSDF only */
    int n;
    if (prepared) {
        n = mtl_bssrdf_setup_from(&v->b, prepared, footprint);
    } else {
        mtl_bssrdf_params bp;
        mtl_bssrdf_params_from_block(params, &bp);
        n = mtl_bssrdf_setup(&v->b, &bp, footprint);
    }
    if (n == 0) return 0;
    float prob[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_lobe_probabilities(bsdf, wo, prob);
    v->point = h->point;
    v->n = h->normal;
    frame_of(v->n, &v->t, &v->s);
    return event_weights(v, prob[MTL_LOBE_SUBSURFACE]);
}

/* --------------------------------------------------------- probe rays -- */

/* Diffusion models: one probe segment, one of its crossings with the ball
 * uniformly, weighted by mtl_bssrdf_eval over the probe pdf / crossings. */
static int probe_exit(const sss_vertex *v, pcg32 *rng, hit *exit, rgb *weight)
{
    float u[4] = {pcg32_float(rng), pcg32_float(rng), pcg32_float(rng), pcg32_float(rng)};
    mtl_bssrdf_probe pr;
    if (!mtl_bssrdf_sample_probe(&v->b, u, &pr)) return 0;
    vec3 org = vec3_add(v->point, to_world(v, pr.origin));
    vec3 dir = vec3_normalize(to_world(v, pr.dir));
    hit crossings[2];
    int n = scene_ball_segment(org, dir, pr.length, crossings);
    if (n == 0) return 0;
    int k = n == 1 ? 0 : (pcg32_float(rng) < 0.5f ? 0 : 1);
    vec3 d = vec3_sub(crossings[k].point, v->point);
    float pdf = mtl_bssrdf_probe_pdf(&v->b, to_local(v, d), to_local(v, crossings[k].normal));
    pdf /= (float)n;
    if (!(pdf > 0)) return 0;
    rgb e = mtl_bssrdf_eval(&v->b, sqrtf(vec3_dot(d, d)));
    *weight = rgb_make(e.r / pdf, e.g / pdf, e.b / pdf);
    *exit = crossings[k];
    return rgb_finite_nonneg(*weight);
}

/* ---------------------------------------------------------- the walk -- */

static int walk_intersect(void *user, mtl_vec3 org, mtl_vec3 dir, float tmax, float *t,
                          mtl_vec3 *n)
{
    (void)user;
    ray r = {org, dir};
    hit h = scene_intersect_ball(&r, tmax);
    if (h.kind == HIT_NONE) return 0;
    *t = h.t;
    *n = h.normal;
    return 1;
}

static float walk_uniform(void *user) { return pcg32_float((pcg32 *)user); }

/* pathTraced: a walk from a cosine entry just inside x_o. */
static int walk_exit(const sss_vertex *v, pcg32 *rng, hit *exit, rgb *weight)
{
    float u1 = pcg32_float(rng), u2 = pcg32_float(rng);
    vec3 w = mtl_bssrdf_entry_direction(v->n, u1, u2);
    vec3 start = vec3_madd(v->point, v->n, -WALK_ENTRY_OFFSET);
    mtl_bssrdf_walk_ops ops = {walk_intersect, walk_uniform, rng, 0};
    mtl_bssrdf_walk_result res;
    if (!mtl_bssrdf_walk(&v->b, &ops, start, w, &res)) return 0;
    memset(exit, 0, sizeof *exit);
    exit->kind = HIT_BALL;
    exit->point = res.position;
    exit->normal = vec3_normalize(res.normal);
    *weight = res.weight;
    return rgb_finite_nonneg(*weight) && vec3_dot(exit->normal, exit->normal) > 0;
}

int sss_event_exit(const sss_vertex *v, pcg32 *rng, hit *exit, mtl_rgb *weight)
{
    int ok = v->b.model == MTL_SSS_PATH_TRACED ? walk_exit(v, rng, exit, weight)
                                               : probe_exit(v, rng, exit, weight);
    for (int c = 0; ok && c < 3; c++)
        if (!(v->b.active & (1u << c))) rgb_put(weight, c, 0);
    return ok;
}

/* ------------------------------------------------------ exit factor -- */

/* M: the rotation taking unit `from` to unit `to`, applied to w (Rodrigues,
 * with axis from x to and the cosine c: w c + a x w + a (a.w) / (1 + c)). */
static vec3 rotate_between(vec3 from, vec3 to, vec3 w)
{
    float c = vec3_dot(from, to);
    if (c < OPPOSITE_NORMALS_COS) {
        vec3 t, s;
        frame_of(from, &t, &s);
        return vec3_sub(vec3_scale(t, 2.0f * vec3_dot(t, w)), w); /* half turn about t */
    }
    vec3 a = vec3_cross(from, to);
    vec3 r = vec3_add(vec3_scale(w, c), vec3_cross(a, w));
    return vec3_normalize(vec3_madd(r, a, vec3_dot(a, w) / (1.0f + c)));
}

mtl_rgb sss_event_exit_factor(const sss_vertex *v, const mtl_bsdf *bsdf, vec3 wo, vec3 n_exit,
                              vec3 wi)
{
    rgb none = {0, 0, 0};
    if (!(vec3_dot(n_exit, wi) > 0)) return none;
    vec3 wl = rotate_between(n_exit, v->n, wi);
    mtl_bsdf_eval_result ev;
    rgb lobe[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_eval_lobes(bsdf, wo, wl, &ev, lobe);
    rgb f = lobe[MTL_LOBE_SUBSURFACE], k;
    for (int c = 0; c < 3; c++) rgb_put(&k, c, rgb_get(f, c) * rgb_get(v->norm, c));
    return rgb_finite_nonneg(k) ? k : none;
}

vec3 sss_event_exit_direction(vec3 n, float u0, float u1, float *pdf)
{
    vec3 t, s;
    frame_of(n, &t, &s);
    float r = sqrtf(u0), phi = 6.28318530717959f * u1;
    float z = sqrtf(fmaxf(0.0f, 1.0f - u0));
    *pdf = z * 0.318309886183791f;
    return vec3_normalize(vec3_madd(vec3_madd(vec3_scale(t, r * cosf(phi)), s, r * sinf(phi)), n, z));
}
