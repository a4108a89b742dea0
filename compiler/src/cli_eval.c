/*
 * compiler/src/cli_eval.c - `mtl eval` and `mtl albedo`: a block's BSDF at one
 * pair of directions, and its directional albedo by Monte Carlo, in the local
 * frame (normal +z, tangent +x) of the runtime's public API (mtl/bsdf.h).
 *
 *   mtl eval FILE --wo X,Y,Z --wi X,Y,Z   value (without the cosine), pdf,
 *                                         reverse pdf, each active lobe's value
 *   mtl albedo FILE --mu M                reflection, transmission and total
 *                                         albedo at cos(theta_o) = M, RGB, with
 *                                         standard errors
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "mtl/texture.h"
#include "mtl/bsdf.h"

#define PI_D 3.14159265358979323846

/* Default and largest --samples of `mtl albedo`. */
#define ALBEDO_DEFAULT_SAMPLES 1000000u
#define ALBEDO_MAX_SAMPLES 1e10
/* Default --seed. */
#define DEFAULT_SEED 1u

/* ----------------------------------------------------------- parsing -- */

/* Parse a whole number in [lo, hi]; see cli.h. */
int cli_parse_count(const cli_command *cmd, const char *option, const char *text, double lo,
                    double hi, uint64_t *out)
{
    char *end = NULL;
    double v = text[0] ? strtod(text, &end) : NAN;
    if (!end || *end != 0 || !(v >= lo && v <= hi) || v != floor(v))
        return cli_usage_error(cmd, "--%s expects a whole number in [%.0f, %.0f], got '%s'",
                               option, lo, hi, text);
    *out = (uint64_t)v;
    return CLI_EXIT_OK;
}

static int parse_real(const cli_command *cmd, const char *option, const char *text, double lo,
                      double hi, double *out)
{
    char *end = NULL;
    double v = text[0] ? strtod(text, &end) : NAN;
    if (!end || *end != 0 || !(v >= lo && v <= hi))
        return cli_usage_error(cmd, "--%s expects a number in [%g, %g], got '%s'", option, lo,
                               hi, text);
    *out = v;
    return CLI_EXIT_OK;
}

/* "X,Y,Z" with three finite numbers, normalised; a zero vector is an error. */
static int parse_direction(const cli_command *cmd, const char *option, const char *text,
                           mtl_vec3 *out)
{
    double c[3];
    const char *p = text;
    for (int i = 0; i < 3; i++) {
        char *end = NULL;
        c[i] = strtod(p, &end);
        int want = i < 2 ? ',' : 0;
        if (end == p || *end != want || !isfinite(c[i]))
            return cli_usage_error(cmd, "--%s expects X,Y,Z, got '%s'", option, text);
        p = end + 1;
    }
    double len = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    if (!(len > 1e-12) || !isfinite(len))
        return cli_usage_error(cmd, "--%s must not be the zero vector", option);
    out->x = (float)(c[0] / len), out->y = (float)(c[1] / len), out->z = (float)(c[2] / len);
    return CLI_EXIT_OK;
}

static int required(const cli_command *cmd, const cli_args *args, cli_option_id id,
                    const char *name)
{
    if (args->value[id]) return CLI_EXIT_OK;
    return cli_usage_error(cmd, "'mtl %s' needs --%s", cmd->name, name);
}

/* ------------------------------------------------------------ output -- */

static void print_json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            printf("\\%c", c);
        else if (c < 0x20)
            printf("\\u%04x", c);
        else
            putchar(c);
    }
    putchar('"');
}

static void print_triple(double a, double b, double c, int json)
{
    if (json)
        printf("[%.9g, %.9g, %.9g]", a, b, c);
    else
        printf("%.9g %.9g %.9g", a, b, c);
}

static void print_vec(mtl_vec3 v, int json) { print_triple(v.x, v.y, v.z, json); }
static void print_rgb(mtl_rgb c, int json) { print_triple(c.r, c.g, c.b, json); }

/* --uv U,V (default 0,0): the surface coordinates of the shading point. */
static int parse_uv(const cli_command *cmd, const cli_args *args, float uv[2])
{
    uv[0] = uv[1] = 0.0f;
    const char *text = args->value[CLI_OPT_UV];
    if (!text) return CLI_EXIT_OK;
    const char *p = text;
    for (int i = 0; i < 2; i++) {
        char *end = NULL;
        double x = strtod(p, &end);
        if (end == p || *end != (i == 0 ? ',' : 0) || !isfinite(x) || fabs(x) > 1e30)
            return cli_usage_error(cmd, "--uv expects U,V (two finite numbers), got '%s'", text);
        uv[i] = (float)x;
        p = end + 1;
    }
    return CLI_EXIT_OK;
}

/* The BSDF at the local frame of the command line: normal +z, tangent +x,
 * at surface coordinates uv (what a pattern program sees), with a point
 * sample of the block's textures (bound to a texture system of its own; a
 * texture that cannot be read is warned about once and reads the error
 * value). */
static int setup_local(mtl_bsdf *b, const mtl_block *block, const float uv[2])
{
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1.0f;
    sp.tangent.x = 1.0f;
    sp.u = uv[0], sp.v = uv[1];
    if (block->program.texture_count == 0) return mtl_bsdf_setup(b, block, &sp, NULL);
    mtl_error err = {{0}};
    mtl_texture_system *ts = mtl_texture_system_create(NULL, &err);
    mtl_texture_binding bind;
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    if (!ts)
        fprintf(stderr, "mtl: warning: no texture system (%s): textures read the error value\n",
                err.message);
    else if (mtl_texture_bind(ts, block, &bind, &err) >= 0)
        opt.textures = &bind.sampler;
    int lobes = mtl_bsdf_setup(b, block, &sp, &opt);
    mtl_error w;
    while (ts && mtl_texture_system_take_warning(ts, &w))
        fprintf(stderr, "mtl: warning: %s\n", w.message);
    mtl_texture_system_destroy(ts);
    return lobes;
}

/* -------------------------------------------------------------- eval -- */

static void print_eval_text(const mtl_block *block, mtl_vec3 wo, mtl_vec3 wi,
                            const mtl_bsdf_eval_result *r, const mtl_rgb *lobe,
                            const float *prob)
{
    printf("surface      %s\nwo           ", block->surface);
    print_vec(wo, 0);
    printf("\nwi           ");
    print_vec(wi, 0);
    printf("\nvalue        ");
    print_rgb(r->value, 0);
    printf("\npdf          %.9g\npdf_reverse  %.9g\n", r->pdf, r->pdf_reverse);
    for (int k = 0; k < MTL_LOBE_REAL_COUNT; k++) {
        if (!(block->active_lobes & (1u << k))) continue;
        printf("lobe %-15s ", mtl_lobe_name((mtl_lobe)k));
        print_rgb(lobe[k], 0);
        printf("  probability %.6g\n", prob[k]);
    }
}

static void print_eval_json(const mtl_block *block, mtl_vec3 wo, mtl_vec3 wi,
                            const mtl_bsdf_eval_result *r, const mtl_rgb *lobe,
                            const float *prob)
{
    printf("{\"surface\": ");
    print_json_string(block->surface);
    printf(", \"wo\": ");
    print_vec(wo, 1);
    printf(", \"wi\": ");
    print_vec(wi, 1);
    printf(", \"value\": ");
    print_rgb(r->value, 1);
    printf(", \"pdf\": %.9g, \"pdfReverse\": %.9g, \"lobes\": {", r->pdf, r->pdf_reverse);
    const char *sep = "";
    for (int k = 0; k < MTL_LOBE_REAL_COUNT; k++) {
        if (!(block->active_lobes & (1u << k))) continue;
        printf("%s\"%s\": {\"value\": ", sep, mtl_lobe_name((mtl_lobe)k));
        print_rgb(lobe[k], 1);
        printf(", \"probability\": %.9g}", prob[k]);
        sep = ", ";
    }
    printf("}}\n");
}

/* eval and albedo work on the surface BSDF (mtl/bsdf.h): a hair block, whose
 * fibre frame and offset h that API has no place for, is refused. */
static int refuse_hair(const char *path, const mtl_block *b, const char *what)
{
    if (b->kind != MTL_BLOCK_HAIR) return CLI_EXIT_OK;
    return cli_input_error("%s: surface '%s' is hair; 'mtl %s' evaluates surface BSDFs "
                           "(preview hair with 'mtl preview')", path, b->surface, what);
}

/* `mtl eval FILE --wo X,Y,Z --wi X,Y,Z`. */
int cli_run_eval(const cli_command *cmd, const cli_args *args)
{
    mtl_vec3 wo, wi;
    int rc = required(cmd, args, CLI_OPT_WO, "wo");
    if (rc == CLI_EXIT_OK) rc = required(cmd, args, CLI_OPT_WI, "wi");
    if (rc == CLI_EXIT_OK) rc = parse_direction(cmd, "wo", args->value[CLI_OPT_WO], &wo);
    if (rc == CLI_EXIT_OK) rc = parse_direction(cmd, "wi", args->value[CLI_OPT_WI], &wi);
    float uv[2];
    if (rc == CLI_EXIT_OK) rc = parse_uv(cmd, args, uv);
    if (rc != CLI_EXIT_OK) return rc;
    mtl_block block;
    rc = cli_load_block(args, args->files[0], &block);
    if (rc == CLI_EXIT_OK) rc = refuse_hair(args->files[0], &block, "eval");
    if (rc != CLI_EXIT_OK) return rc;
    mtl_bsdf bsdf;
    setup_local(&bsdf, &block, uv);
    mtl_bsdf_eval_result r;
    mtl_rgb lobe[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_eval_lobes(&bsdf, wo, wi, &r, lobe);
    float prob[MTL_LOBE_REAL_COUNT];
    mtl_bsdf_lobe_probabilities(&bsdf, wo, prob);
    if (args->json)
        print_eval_json(&block, wo, wi, &r, lobe, prob);
    else
        print_eval_text(&block, wo, wi, &r, lobe, prob);
    return CLI_EXIT_OK;
}

/* ------------------------------------------------------------ albedo -- */

/* Sums of one estimate per channel: its mean and standard error follow. */
typedef struct tally {
    double sum[3], sum_sq[3];
} tally;

typedef struct albedo_options {
    double mu;
    uint64_t samples, seed;
    int uniform; /* --estimator uniform */
} albedo_options;

typedef struct albedo_result {
    tally reflection, transmission, total;
    uint64_t failed; /* samples the BSDF did not produce */
} albedo_result;

static void tally_add(tally *t, const double w[3])
{
    for (int c = 0; c < 3; c++) {
        t->sum[c] += w[c];
        t->sum_sq[c] += w[c] * w[c];
    }
}

/* Mean and standard error of the mean of n samples of channel c. */
static void tally_stats(const tally *t, int c, uint64_t n, double *mean, double *stderr_mean)
{
    double m = t->sum[c] / (double)n;
    double var = n > 1 ? (t->sum_sq[c] - (double)n * m * m) / (double)(n - 1) : 0.0;
    *mean = m;
    *stderr_mean = var > 0 ? sqrt(var / (double)n) : 0.0;
}

/* One estimate f |cos wi| / pdf from the BSDF's own sampler (delta samples
 * included). Returns 0 when nothing was sampled. */
static int estimate_bsdf(const mtl_bsdf *b, mtl_vec3 wo, cli_rng *rng, double w[3],
                         mtl_vec3 *wi)
{
    float u[3] = {cli_rng_float(rng), cli_rng_float(rng), cli_rng_float(rng)};
    mtl_bsdf_sample_result s;
    if (!mtl_bsdf_sample(b, wo, u, &s) || !(s.pdf > 0)) return 0;
    double k = fabs((double)s.wi.z) / (double)s.pdf;
    w[0] = s.value.r * k, w[1] = s.value.g * k, w[2] = s.value.b * k;
    *wi = s.wi;
    return 1;
}

/* One estimate f |cos wi| 4 pi with wi uniform on the sphere: z = 1 - 2u,
 * phi = 2 pi u' (Archimedes' hat-box theorem). Misses delta lobes. */
static int estimate_uniform(const mtl_bsdf *b, mtl_vec3 wo, cli_rng *rng, double w[3],
                            mtl_vec3 *wi)
{
    double z = 1.0 - 2.0 * cli_rng_float(rng), phi = 2.0 * PI_D * cli_rng_float(rng);
    double r = sqrt(fmax(0.0, 1.0 - z * z));
    mtl_vec3 d = {(float)(r * cos(phi)), (float)(r * sin(phi)), (float)z};
    mtl_bsdf_eval_result e;
    mtl_bsdf_eval(b, wo, d, &e);
    double k = fabs(z) * 4.0 * PI_D;
    w[0] = e.value.r * k, w[1] = e.value.g * k, w[2] = e.value.b * k;
    *wi = d;
    return 1;
}

static void run_albedo(const mtl_bsdf *b, const albedo_options *o, mtl_vec3 wo,
                       albedo_result *res)
{
    memset(res, 0, sizeof *res);
    cli_rng rng;
    cli_rng_seed(&rng, o->seed, 0);
    for (uint64_t i = 0; i < o->samples; i++) {
        double w[3] = {0, 0, 0};
        mtl_vec3 wi = {0, 0, 0};
        int ok = o->uniform ? estimate_uniform(b, wo, &rng, w, &wi)
                            : estimate_bsdf(b, wo, &rng, w, &wi);
        if (!ok) {
            res->failed++;
            continue;
        }
        /* Reflection: wi on the side of wo; a grazing wi carries no energy. */
        tally_add(wi.z * wo.z > 0 ? &res->reflection : &res->transmission, w);
        tally_add(&res->total, w);
    }
}

static void print_tally_text(const char *name, const tally *t, uint64_t n)
{
    printf("%-13s", name);
    for (int c = 0; c < 3; c++) {
        double m, se;
        tally_stats(t, c, n, &m, &se);
        printf("  %.6f +- %.6f", m, se);
    }
    putchar('\n');
}

static void print_tally_json(const char *name, const tally *t, uint64_t n)
{
    double m[3], se[3];
    for (int c = 0; c < 3; c++) tally_stats(t, c, n, &m[c], &se[c]);
    printf(", \"%s\": {\"value\": ", name);
    print_triple(m[0], m[1], m[2], 1);
    printf(", \"stderr\": ");
    print_triple(se[0], se[1], se[2], 1);
    putchar('}');
}

static void print_albedo(const mtl_block *block, const albedo_options *o, mtl_vec3 wo,
                         const albedo_result *r, int json)
{
    const char *est = o->uniform ? "uniform" : "bsdf";
    unsigned long long n = (unsigned long long)o->samples;
    if (json) {
        printf("{\"surface\": ");
        print_json_string(block->surface);
        printf(", \"mu\": %.9g, \"wo\": ", o->mu);
        print_vec(wo, 1);
        printf(", \"estimator\": \"%s\", \"samples\": %llu, \"seed\": %llu, \"failed\": %llu",
               est, n, (unsigned long long)o->seed, (unsigned long long)r->failed);
        print_tally_json("reflection", &r->reflection, o->samples);
        print_tally_json("transmission", &r->transmission, o->samples);
        print_tally_json("total", &r->total, o->samples);
        printf("}\n");
        return;
    }
    printf("surface      %s\nmu           %.9g (wo ", block->surface, o->mu);
    print_vec(wo, 0);
    printf(")\nestimator    %s, %llu samples, seed %llu, %llu failed\n", est, n,
           (unsigned long long)o->seed, (unsigned long long)r->failed);
    printf("%-13s  %-20s  %-20s  %-20s\n", "", "red", "green", "blue");
    print_tally_text("reflection", &r->reflection, o->samples);
    print_tally_text("transmission", &r->transmission, o->samples);
    print_tally_text("total", &r->total, o->samples);
}

static int parse_albedo_options(const cli_command *cmd, const cli_args *args,
                                albedo_options *o)
{
    const char *const *v = args->value;
    memset(o, 0, sizeof *o);
    o->samples = ALBEDO_DEFAULT_SAMPLES;
    o->seed = DEFAULT_SEED;
    int rc = required(cmd, args, CLI_OPT_MU, "mu");
    if (rc == CLI_EXIT_OK) rc = parse_real(cmd, "mu", v[CLI_OPT_MU], -1, 1, &o->mu);
    if (rc == CLI_EXIT_OK && v[CLI_OPT_SAMPLES])
        rc = cli_parse_count(cmd, "samples", v[CLI_OPT_SAMPLES], 1, ALBEDO_MAX_SAMPLES,
                             &o->samples);
    if (rc == CLI_EXIT_OK && v[CLI_OPT_SEED])
        rc = cli_parse_count(cmd, "seed", v[CLI_OPT_SEED], 0, 9007199254740992.0, &o->seed);
    if (rc != CLI_EXIT_OK || !v[CLI_OPT_ESTIMATOR]) return rc;
    if (strcmp(v[CLI_OPT_ESTIMATOR], "uniform") == 0)
        o->uniform = 1;
    else if (strcmp(v[CLI_OPT_ESTIMATOR], "bsdf") != 0)
        return cli_usage_error(cmd, "--estimator expects 'bsdf' or 'uniform', got '%s'",
                               v[CLI_OPT_ESTIMATOR]);
    return CLI_EXIT_OK;
}

/* `mtl albedo FILE --mu M`: wo in the xz plane at cos(theta_o) = M. */
int cli_run_albedo(const cli_command *cmd, const cli_args *args)
{
    albedo_options o;
    int rc = parse_albedo_options(cmd, args, &o);
    float uv[2];
    if (rc == CLI_EXIT_OK) rc = parse_uv(cmd, args, uv);
    if (rc != CLI_EXIT_OK) return rc;
    mtl_block block;
    rc = cli_load_block(args, args->files[0], &block);
    if (rc == CLI_EXIT_OK) rc = refuse_hair(args->files[0], &block, "albedo");
    if (rc != CLI_EXIT_OK) return rc;
    mtl_bsdf bsdf;
    setup_local(&bsdf, &block, uv);
    mtl_vec3 wo = {(float)sqrt(fmax(0.0, 1.0 - o.mu * o.mu)), 0.0f, (float)o.mu};
    albedo_result r;
    run_albedo(&bsdf, &o, wo, &r);
    print_albedo(&block, &o, wo, &r, args->json);
    return CLI_EXIT_OK;
}
