/*
 * tests/statistical/test_stability.c - no NaN, Inf or negative number ever
 * leaves the BSDF (REFERENCES.md sec. 0.2, 1.3 "NaN fuzzing"), whatever the
 * parameters, directions and shading frame:
 *
 *   parameters: every schema parameter drawn uniformly from its documented
 *       range (often exactly at a bound or 0), a few set through
 *       mtl_block_set_param; then, to simulate a hostile caller, NaN, +-Inf,
 *       0, -0, huge, tiny, negative values and out-of-set enum indices
 *       written straight into block.params, and sometimes an active mask that
 *       disagrees with the parameters;
 *   directions: random, z = 0, +-z, wo = wi, wo = -wi, mirror and refracted
 *       pairs, zero vectors, NaN and Inf components, unnormalised (1e-30 to
 *       1e30), denormal components;
 *   frames: the canonical one, random rotations, and degenerate normals and
 *       tangents (zero, NaN, parallel, unnormalised);
 *   uniform numbers: random and 0, 0.5, the largest float below 1;
 *   options: every fourth set-up prepares the direction table
 *       (mtl_bsdf_options.tabulate).
 *
 * Checked: setup's lobe count; eval's value, per-lobe values, pdf and reverse
 * pdf; mtl_bsdf_pdf; sample's record (unit finite wi, finite values, pdf > 0
 * when it returns 1, a zeroed record when it returns 0); lobe probabilities.
 * Built twice (STAB_PART 0: random parameter boxes; 1: the test grid and the
 * stdlib materials under hostile injection) so that the two run in parallel.
 * At MTL_STAT_SCALE 1 each part makes 5e6 eval, pdf and sample calls (1e7
 * together), plus the set-ups and lobe-probability calls.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

#ifndef STAB_PART
#define STAB_PART 0
#endif

/* Set-ups per part at MTL_STAT_SCALE 1, direction pairs per set-up, and
 * evaluations per pair (eval, pdf, sample; lobe probabilities come on top):
 * 210000 * 8 * 3 = 5.04e6 per part, 1e7 for the two. */
#define SETUPS_BASE 210000
#define SETUPS_MIN 2000
#define PAIRS_PER_SETUP 8
#define EVALS_PER_PAIR 3
/* Failures printed in full. */
#define EXAMPLES_MAX 8

static const float hostile_floats[] = {NAN, INFINITY, -INFINITY, 0.0f, -0.0f, 1e30f, -1e30f,
                                       FLT_MAX, -FLT_MAX, 1e-40f, -1.0f, 1e-30f, 1e10f};
static const int32_t hostile_enums[] = {-1, 2, 4, 99, INT32_MAX, INT32_MIN};
#define HOSTILE_FLOATS ((int)(sizeof hostile_floats / sizeof hostile_floats[0]))
#define HOSTILE_ENUMS ((int)(sizeof hostile_enums / sizeof hostile_enums[0]))

/* What one set-up was made of, for the failure report. */
typedef struct scenario {
    long iteration;
    char injected[320];
    mtl_shading_point sp;
    mtl_bsdf_options opt;
    mtl_block block;
} scenario;

typedef struct stats {
    long calls, evals, failures, examples; /* evals: eval, pdf and sample calls */
} stats;

static uint32_t below(stat_rng *r, uint32_t n)
{
    return stat_rng_u32(r) % n;
}

/* ---- parameters ---- */

/* A value of the documented range [lo, hi]: a bound, 0, or uniform. */
static float box_value(stat_rng *r, float lo, float hi)
{
    uint32_t k = below(r, 20);
    if (k == 0) return lo;
    if (k == 1) return hi;
    if (k == 2 && lo <= 0 && hi >= 0) return 0;
    if (k == 3) return lo + (hi - lo) * 1e-4f;
    return lo + (hi - lo) * stat_rng_float(r);
}

/* Every parameter from its range; every 16th through mtl_block_set_param. */
static void random_params(stat_rng *r, mtl_block *b)
{
    for (int id = 0; id < MTL_PARAM_COUNT; id++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
        float v[3] = {0, 0, 0};
        if (info->type == MTL_TYPE_ENUM)
            v[0] = (float)below(r, (uint32_t)mtl_enum_word_count(info->enumset));
        else
            for (uint32_t s = 0; s < info->slots; s++) v[s] = box_value(r, info->lo, info->hi);
        if (info->type == MTL_TYPE_FLOAT && below(r, 16) == 0) {
            char text[32];
            snprintf(text, sizeof text, "%.9g", v[0]);
            if (mtl_block_set_param(b, info->name, text, NULL, NULL) == 0) continue;
        }
        mtl_params_set(&b->params, (mtl_param_id)id, v);
    }
    b->active_lobes = mtl_block_compute_active(&b->params);
}

/* Write k hostile values straight into random slots; note them in `log`. */
static void inject(stat_rng *r, mtl_block *b, int k, char *log, size_t size)
{
    size_t used = strlen(log);
    for (int i = 0; i < k; i++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)below(r, MTL_PARAM_COUNT));
        uint32_t slot = info->slot + below(r, info->slots);
        unsigned char *at = (unsigned char *)&b->params + 4u * slot;
        if (info->type == MTL_TYPE_ENUM) {
            int32_t e = hostile_enums[below(r, HOSTILE_ENUMS)];
            memcpy(at, &e, 4);
            used += (size_t)snprintf(log + used, used < size ? size - used : 0, "%s=%d ",
                                     info->name, (int)e);
        } else {
            float f = hostile_floats[below(r, HOSTILE_FLOATS)];
            memcpy(at, &f, 4);
            used += (size_t)snprintf(log + used, used < size ? size - used : 0, "%s[%u]=%g ",
                                     info->name, slot - info->slot, f);
        }
        if (used >= size) break;
    }
}

/* Usually the mask the parameters imply; sometimes one that disagrees. */
static void hostile_mask(stat_rng *r, mtl_block *b, char *log, size_t size)
{
    uint32_t k = below(r, 50);
    if (k < 4) b->active_lobes = below(r, 1u << MTL_LOBE_REAL_COUNT);
    else if (k == 4) b->active_lobes = 0xffffffffu;
    else b->active_lobes = mtl_block_compute_active(&b->params);
    if (k <= 4) {
        size_t used = strlen(log);
        if (used < size) snprintf(log + used, size - used, "active_lobes=0x%x ", b->active_lobes);
    }
}

/* ---- directions and frames ---- */

static mtl_vec3 vec(float x, float y, float z)
{
    mtl_vec3 v = {x, y, z};
    return v;
}

/* One direction of the hostile menu (other: the pair's other direction). */
static mtl_vec3 direction(stat_rng *r, mtl_vec3 other, int first)
{
    static const float scales[] = {1e-30f, 1e-10f, 3.0f, 1e10f, 1e30f};
    static const float tiny[] = {1e-8f, -1e-8f, 1e-20f, -1e-20f, 1e-40f, -1e-45f};
    mtl_vec3 u = stat_uniform_sphere(r);
    float phi = 6.2831853f * stat_rng_float(r);
    switch (below(r, 24)) {
    case 0: return vec(cosf(phi), sinf(phi), 0.0f);
    case 1: return vec(0, 0, below(r, 2) ? 1.0f : -1.0f);
    case 2: return vec(0, 0, 0);
    case 3: return vec(NAN, u.y, u.z);
    case 4: return vec(u.x, below(r, 2) ? INFINITY : -INFINITY, u.z);
    case 5: {
        float s = scales[below(r, 5)];
        return vec(u.x * s, u.y * s, u.z * s);
    }
    case 6: return vec(cosf(phi), sinf(phi), tiny[below(r, 6)]);
    case 7: return vec(1e-40f, -1e-42f, 1e-45f);
    case 8: return first ? u : other;
    case 9: return first ? u : vec(-other.x, -other.y, -other.z);
    case 10: return first ? u : stat_mirror(other);
    case 11: {
        mtl_vec3 t;
        return !first && stat_refract(other, 1.5, &t) ? t : u;
    }
    default: return u;
    }
}

/* Canonical, rotated, or degenerate shading frame. */
static mtl_shading_point frame(stat_rng *r)
{
    mtl_shading_point sp = stat_shading_point();
    uint32_t k = below(r, 40);
    if (k < 6) {
        sp.normal = stat_uniform_sphere(r);
        sp.tangent = stat_uniform_sphere(r);
    } else if (k == 6) sp.normal = vec(0, 0, 0);
    else if (k == 7) sp.normal = vec(NAN, 0, 1);
    else if (k == 8) sp.normal = vec(0, 0, 1e-20f);
    else if (k == 9) sp.normal = vec(0, 3e20f, 0);
    else if (k == 10) sp.tangent = vec(0, 0, 0);
    else if (k == 11) sp.tangent = vec(0, 0, -1);
    else if (k == 12) sp.tangent = vec(INFINITY, 0, NAN);
    return sp;
}

static void uniforms(stat_rng *r, float u[3])
{
    static const float special[] = {0.0f, 0.5f, 0x1.fffffep-1f, 1e-30f};
    stat_rng_u3(r, u);
    for (int i = 0; i < 3; i++)
        if (below(r, 16) == 0) u[i] = special[below(r, 4)];
}

/* ---- checks ---- */

static int good(float x)
{
    return isfinite(x) && x >= 0;
}

static int good_rgb(mtl_rgb c)
{
    return good(c.r) && good(c.g) && good(c.b);
}

/* Print one failure with everything needed to reproduce it. */
static void report_failure(stats *st, const scenario *sc, const char *what, mtl_vec3 wo,
                           mtl_vec3 wi, const float *u)
{
    st->failures++;
    if (st->examples++ >= EXAMPLES_MAX) return;
    printf("FAIL stability part %d iteration %ld: %s\n     wo=(%g,%g,%g) wi=(%g,%g,%g)", STAB_PART,
           sc->iteration, what, wo.x, wo.y, wo.z, wi.x, wi.y, wi.z);
    if (u) printf(" u=(%a,%a,%a)", u[0], u[1], u[2]);
    printf("\n     normal=(%g,%g,%g) tangent=(%g,%g,%g) selection=%d no_mis=%d mode=%d "
           "tabulate=%d\n     injected: %s\n", sc->sp.normal.x, sc->sp.normal.y,
           sc->sp.normal.z, sc->sp.tangent.x, sc->sp.tangent.y, sc->sp.tangent.z,
           (int)sc->opt.selection, sc->opt.no_mis, (int)sc->opt.mode, sc->opt.tabulate,
           sc->injected[0] ? sc->injected : "(none)");
    if (st->examples == 1) {
        char *json = mtl_block_to_json(&sc->block);
        printf("     block: %s\n", json ? json : "(out of memory)");
        free(json);
    }
}

static void check_eval(stats *st, const scenario *sc, const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi)
{
    mtl_bsdf_eval_result e;
    stat_eval el;
    mtl_bsdf_eval(b, wo, wi, &e);
    stat_eval_lobes(b, wo, wi, &el);
    int ok = good_rgb(e.value) && good(e.pdf) && good(e.pdf_reverse);
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++) ok = ok && good_rgb(el.lobe_value[l]);
    if (!ok) report_failure(st, sc, "eval: NaN/Inf/negative value, lobe value or pdf", wo, wi, NULL);
    float p = mtl_bsdf_pdf(b, wo, wi);
    if (!good(p)) report_failure(st, sc, "mtl_bsdf_pdf: NaN/Inf/negative", wo, wi, NULL);
    st->calls += 2;
    st->evals += 2;
}

/* A successful sample: unit finite wi, finite values, pdf > 0, known lobe. */
static int sample_ok(const mtl_bsdf_sample_result *s)
{
    double len = sqrt((double)s->wi.x * s->wi.x + (double)s->wi.y * s->wi.y +
                      (double)s->wi.z * s->wi.z);
    return isfinite(len) && fabs(len - 1) < 1e-3 && good_rgb(s->value) && good(s->pdf) &&
           s->pdf > 0 && good(s->pdf_reverse) && isfinite(s->eta) && s->eta > 0 &&
           (s->flags & (MTL_BSDF_REFLECTION | MTL_BSDF_TRANSMISSION)) != 0 && s->lobe >= 0 &&
           s->lobe < MTL_LOBE_REAL_COUNT;
}

static void check_sample(stats *st, const scenario *sc, const mtl_bsdf *b, mtl_vec3 wo,
                         stat_rng *r)
{
    float u[3];
    uniforms(r, u);
    mtl_bsdf_sample_result s;
    int ret = mtl_bsdf_sample(b, wo, u, &s);
    if (ret == 1 && !sample_ok(&s)) {
        char what[200];
        snprintf(what, sizeof what, "sample returned 1 with a bad record: value (%g,%g,%g) pdf %g "
                 "pdf_reverse %g eta %g flags 0x%x lobe %d", s.value.r, s.value.g, s.value.b,
                 s.pdf, s.pdf_reverse, s.eta, s.flags, s.lobe);
        report_failure(st, sc, what, wo, s.wi, u);
    }
    if (ret == 0 && (s.value.r != 0 || s.value.g != 0 || s.value.b != 0 || s.pdf != 0))
        report_failure(st, sc, "sample returned 0 without zeroing the record", wo, s.wi, u);
    if (ret != 0 && ret != 1) report_failure(st, sc, "sample returned neither 0 nor 1", wo, wo, u);
    float p[MTL_LOBE_REAL_COUNT];
    double sum = 0;
    int ok = 1;
    mtl_bsdf_lobe_probabilities(b, wo, p);
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++) {
        ok = ok && good(p[l]);
        sum += p[l];
    }
    if (!ok || sum > 1 + 1e-4) {
        char what[200];
        int used = snprintf(what, sizeof what, "lobe probabilities bad (sum %g):", sum);
        for (int l = 0; l < MTL_LOBE_REAL_COUNT && used < (int)sizeof what; l++)
            used += snprintf(what + used, sizeof what - (size_t)used, " %g", p[l]);
        report_failure(st, sc, what, wo, wo, NULL);
    }
    st->calls += 2;
    st->evals++;
}

/* Bump-To-Roughness moments of every specular lobe: each a hostile float
 * (NaN, Inf, huge, ...) or a valid one, straight into the slots. */
static void hostile_moments(stat_rng *r, mtl_block *b, char *log, size_t size)
{
    static const mtl_lobe lobes[3] = {MTL_LOBE_SPECULAR, MTL_LOBE_ROUGH_SPECULAR,
                                      MTL_LOBE_CLEARCOAT};
    for (int l = 0; l < 3; l++)
        for (int k = 0; k < MTL_BUMP_MOMENTS; k++) {
            float f = below(r, 2) ? hostile_floats[below(r, HOSTILE_FLOATS)]
                                  : stat_rng_float(r) - 0.5f;
            float v[3] = {f, f, f};
            mtl_params_set(&b->params, (mtl_param_id)mtl_bump_param(lobes[l], k), v);
        }
    size_t n = strlen(log);
    if (n < size) snprintf(log + n, size - n, "[hostile bump moments] ");
}

/* ---- one set-up ---- */

/* The block of iteration i: a random box (part 0) or a grid case (part 1),
 * then hostile injections. */
static void make_block(stat_rng *r, scenario *sc, const stat_case *cases, int ncases)
{
    sc->injected[0] = '\0';
    if (STAB_PART == 0 || ncases <= 0) {
        mtl_block_init(&sc->block);
        random_params(r, &sc->block);
    } else {
        sc->block = cases[sc->iteration % ncases].block;
        snprintf(sc->injected, sizeof sc->injected, "[case %s] ",
                 cases[sc->iteration % ncases].name);
    }
    uint32_t k = below(r, 4);
    if (k > 0) inject(r, &sc->block, (int)k, sc->injected, sizeof sc->injected);
    if (below(r, 8) == 0) hostile_moments(r, &sc->block, sc->injected, sizeof sc->injected);
    hostile_mask(r, &sc->block, sc->injected, sizeof sc->injected);
}

static void one_setup(stats *st, stat_rng *r, scenario *sc, const stat_case *cases, int ncases)
{
    make_block(r, sc, cases, ncases);
    sc->sp = frame(r);
    memset(&sc->opt, 0, sizeof sc->opt);
    sc->opt.selection = (mtl_lobe_selection)below(r, 3);
    sc->opt.no_mis = (int)below(r, 2);
    sc->opt.mode = (mtl_transport)below(r, 2);
    sc->opt.tabulate = sc->iteration % 4 == 3; /* every fourth: the direction table */
    mtl_bsdf b;
    int n = mtl_bsdf_setup(&b, &sc->block, &sc->sp, &sc->opt);
    st->calls++;
    if (n < 0 || n > MTL_LOBE_REAL_COUNT)
        report_failure(st, sc, "setup returned an impossible lobe count", vec(0, 0, 0),
                       vec(0, 0, 0), NULL);
    for (int i = 0; i < PAIRS_PER_SETUP; i++) {
        mtl_vec3 wo = direction(r, vec(0, 0, 1), 1), wi = direction(r, wo, 0);
        if (below(r, 2)) {
            mtl_vec3 t = wo;
            wo = wi;
            wi = t;
        }
        check_eval(st, sc, &b, wo, wi);
        check_sample(st, sc, &b, wo, r);
    }
}

int main(void)
{
    double t0 = stat_seconds();
    stat_case *cases = NULL;
    int ncases = STAB_PART == 1 ? stat_cases_build(&cases) : 0;
    if (ncases < 0) return 1;
    long setups = stat_count(SETUPS_BASE, SETUPS_MIN);
    stat_rng r;
    stat_rng_seed(&r, 0x57ab1e + (uint64_t)STAB_PART, 99);
    stats st = {0, 0, 0, 0};
    scenario *sc = malloc(sizeof *sc);
    for (long i = 0; i < setups; i++) {
        sc->iteration = i;
        one_setup(&st, &r, sc, cases, ncases);
    }
    free(sc);
    free(cases);
    stat_tally t = {0, 0, 0};
    stat_report(&t, st.failures == 0, "stability part %d (%s): %ld set-ups, %ld eval/pdf/sample "
                "calls (target %ld), %ld calls in all, %ld failures", STAB_PART,
                STAB_PART == 0 ? "random parameter boxes" : "grid and stdlib under injection",
                setups, st.evals, (long)(SETUPS_BASE * PAIRS_PER_SETUP * EVALS_PER_PAIR *
                                         stat_scale()), st.calls, st.failures);
    return stat_finish(&t, STAB_PART == 0 ? "stat-stability-a" : "stat-stability-b", t0);
}
