/*
 * compiler/src/cli_bench.c - `mtl bench`: how long the runtime's BSDF calls
 * take (mtl/bsdf.h), single-threaded, in nanoseconds per call.
 *
 * Cases: each lobe alone (blocks built in code: mtl_block_init, the default
 * diffuse turned off, then mtl_block_set_param turns one lobe on), each
 * standard material (the .mtl files of stdlib_materials compiled), and the McQueen car
 * paint of examples/mcqueen_constant.mtl. For each case: setup, eval, sample and pdf,
 * and the work of one path vertex (setup + one sample + one eval), plainly
 * and with mtl_bsdf_set_wo first (vertex+wo), which lets the sample and the
 * eval share what depends on wo alone, and that with the set-up copied from a
 * BSDF prepared once (vertex+from, mtl_bsdf_setup_from; not for a block with a
 * pattern program, which varies per point: "-"); and mtl_pattern_run alone
 * (pattern: the block's program at one shading point, its uv drawn uniformly
 * in [0, 1)^2; for a block with an empty program only the parameter copy),
 * with the program's instruction count (ops). mtl_bsdf_setup runs a program
 * only when the block has one: the setup column of a constant block runs none.
 * The textured McQueen (examples/mcqueen.mtl) reads its real textures through
 * OpenImageIO: its blocks' textures are bound to one texture system
 * (mtl_texture_bind) and every call gets that sampler, with a footprint of
 * 1e-3 in u and v (a filtered lookup across MIP levels). Its textures are
 * made by examples/mcqueen_textures.sh (examples/mcqueen.sh runs it); when
 * they are missing the case is left out with a note, never timed on the
 * error path.
 *
 * Method: the inputs (shading frames, directions, uniform numbers) are drawn
 * once before any timing, so the random-number cost is not measured; each
 * timed run makes BENCH_CALLS calls cycling through them and feeds every
 * result into a volatile sink so that no call can be optimised away; the
 * figure is the median of --repeat runs, after one untimed warm-up run.
 */
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>

#include "cli.h"
#include "mtl/bsdf.h"
#include "mtl/texture.h"

#ifndef MTL_SOURCE_DIR
#define MTL_SOURCE_DIR "."
#endif

/* Precomputed inputs, cycled through (a power of two, for the mask); more
 * than fit the branch predictor's history, fewer than spill the L1 cache. */
#define BENCH_INPUTS 1024u
#define BENCH_INPUT_MASK (BENCH_INPUTS - 1u)
/* Calls per timed run: ~1 ms at 15 ns, far above the clock's resolution. */
#define BENCH_CALLS (1u << 16)
#define BENCH_DEFAULT_REPEAT 5u
#define BENCH_MAX_REPEAT 1000.0
/* Most cases: lobe presets, standard materials and McQueen. */
#define BENCH_MAX_CASES 64
/* Seed of the inputs, fixed so that every run times the same work. */
#define BENCH_SEED 20170801u

#define PI_D 3.14159265358979323846

typedef enum measure {
    MEASURE_SETUP,
    MEASURE_EVAL,
    MEASURE_SAMPLE,
    MEASURE_PDF,
    MEASURE_VERTEX,
    MEASURE_VERTEX_WO,
    MEASURE_VERTEX_FROM,
    MEASURE_PATTERN,
    MEASURE_EVAL_TABLE,
    MEASURE_SAMPLE_TABLE,
    MEASURE_VERTEX_TABLE,
    MEASURE_FROM_EVAL_TABLE,
    MEASURE_COUNT
} measure;

static const char *const measure_names[MEASURE_COUNT] = {
    "setup", "eval", "sample", "pdf", "vertex", "vertex+wo", "vertex+from", "pattern",
    "eval+tab", "sample+tab", "vertex+tab", "from+eval"};

/* The inputs every case is timed with. eval, sample and pdf use the frame
 * normal +z, tangent +x with wo and wi; setup and the vertex use the random
 * frames sp with the same directions rotated into them (vwo, vwi). */
typedef struct bench_inputs {
    mtl_shading_point sp[BENCH_INPUTS];
    mtl_vec3 wo[BENCH_INPUTS], wi[BENCH_INPUTS];
    mtl_vec3 vwo[BENCH_INPUTS], vwi[BENCH_INPUTS];
    float u[BENCH_INPUTS][3];
} bench_inputs;

typedef struct bench_case {
    char name[80];
    const char *kind; /* "lobe", "material", "surface", "pattern" or "textured" */
    mtl_block block;
    mtl_bsdf_options opt; /* every call's options: the block's texture sampler, if any */
    int lobes;        /* lobes set up */
    double ns[MEASURE_COUNT];
} bench_case;

typedef struct bench_set {
    bench_case cases[BENCH_MAX_CASES];
    int count;
    mtl_texture_system *textures;  /* NULL: no case reads textures */
    mtl_texture_binding binding;   /* of the textured case (here, not in the case: cases are
                                      copied by filter_cases, the sampler points at it) */
    char note[512];                /* a case left out, and why; "" when none */
    double floor_ns;               /* the call floor (run_empty_eval), median of the repeats */
} bench_set;

/* A lobe alone (or, last, all ten at once): its name and the --set
 * assignments that turn it on. */
typedef struct lobe_preset {
    const char *name;
    const char *sets[16]; /* NULL-terminated */
} lobe_preset;

static const lobe_preset lobe_presets[] = {
    {"diffuse (Lambert)", {"diffuseColor=0.5", NULL}},
    {"diffuse (Oren-Nayar 0.5)", {"diffuseColor=0.5", "diffuseRoughness=0.5", NULL}},
    {"backDiffuse", {"diffuseGain=0", "diffuseBackGain=1", NULL}},
    {"specular (GGX dielectric)",
     {"diffuseGain=0", "specularFaceColor=0.04", "specularEdgeColor=1", "specularRoughness=0.3",
      NULL}},
    {"specular (GGX conductor)",
     {"diffuseGain=0", "specularFresnelMode=physical", "specularFaceColor=1",
      "specularIor=0.18,0.42,1.37", "specularExtinctionCoeff=3.42,2.35,1.77",
      "specularRoughness=0.3", NULL}},
    {"specular (GGX aniso 0.5)",
     {"diffuseGain=0", "specularFaceColor=0.04", "specularEdgeColor=1", "specularRoughness=0.3",
      "specularAnisotropy=0.5", NULL}},
    {"specular (Beckmann)",
     {"diffuseGain=0", "specularFaceColor=0.04", "specularEdgeColor=1", "specularRoughness=0.3",
      "specularModelType=beckmann", NULL}},
    {"specular (smooth, delta)",
     {"diffuseGain=0", "specularFaceColor=0.04", "specularEdgeColor=1", "specularRoughness=0",
      NULL}},
    {"roughSpecular", {"diffuseGain=0", "roughSpecularFaceColor=0.04",
                       "roughSpecularEdgeColor=1", NULL}},
    {"clearcoat (r 0.1, absorbing)",
     {"diffuseGain=0", "clearcoatFaceColor=0.04", "clearcoatEdgeColor=1",
      "clearcoatRoughness=0.1", "clearcoatThickness=0.5", "clearcoatAbsorptionTint=0.2,0.4,0.8",
      NULL}},
    {"iridescence (artistic)", {"diffuseGain=0", "iridescenceFaceGain=1", NULL}},
    {"iridescence (physical)",
     {"diffuseGain=0", "iridescenceFaceGain=1", "iridescenceMode=physical", NULL}},
    {"fuzz", {"diffuseGain=0", "fuzzGain=1", NULL}},
    {"subsurface", {"diffuseGain=0", "subsurfaceGain=1", NULL}},
    {"singleScatter", {"diffuseGain=0", "singlescatterGain=1", NULL}},
    {"glass (rough 0.3)",
     {"diffuseGain=0", "reflectionGain=1", "refractionGain=1", "glassRoughness=0.3", NULL}},
    {"glass (smooth, delta)",
     {"diffuseGain=0", "reflectionGain=1", "refractionGain=1", "glassRoughness=0", NULL}},
    /* The worst case a block can be: every lobe active, rough where it can be. */
    {"all ten lobes (worst case)",
     {"diffuseRoughness=0.5", "diffuseBackGain=0.5", "specularFaceColor=0.04",
      "specularEdgeColor=1", "roughSpecularFaceColor=0.04", "roughSpecularEdgeColor=1",
      "clearcoatFaceColor=0.04", "clearcoatEdgeColor=1", "iridescenceFaceGain=0.5",
      "fuzzGain=0.5", "subsurfaceGain=0.5", "singlescatterGain=0.5", "reflectionGain=0.5",
      "refractionGain=0.5", NULL}},
};

#define LOBE_PRESET_COUNT (sizeof lobe_presets / sizeof lobe_presets[0])

/* ------------------------------------------------------------ inputs -- */

/* Cosine-distributed direction over the upper hemisphere (Malley's method). */
static mtl_vec3 cosine_direction(cli_rng *rng)
{
    double r = sqrt(cli_rng_float(rng)), phi = 2.0 * PI_D * cli_rng_float(rng);
    double z = sqrt(fmax(0.0, 1.0 - r * r));
    mtl_vec3 v = {(float)(r * cos(phi)), (float)(r * sin(phi)), (float)z};
    return v;
}

static mtl_vec3 sphere_direction(cli_rng *rng)
{
    double z = 1.0 - 2.0 * cli_rng_float(rng), phi = 2.0 * PI_D * cli_rng_float(rng);
    double r = sqrt(fmax(0.0, 1.0 - z * z));
    mtl_vec3 v = {(float)(r * cos(phi)), (float)(r * sin(phi)), (float)z};
    return v;
}

static mtl_vec3 vscale(mtl_vec3 a, float s)
{
    mtl_vec3 v = {a.x * s, a.y * s, a.z * s};
    return v;
}

static mtl_vec3 vadd3(mtl_vec3 a, mtl_vec3 b, mtl_vec3 c)
{
    mtl_vec3 v = {a.x + b.x + c.x, a.y + b.y + c.y, a.z + b.z + c.z};
    return v;
}

static float vdot(mtl_vec3 a, mtl_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

/* A random shading frame (normal and tangent uniform on the sphere), and its
 * tangent and bitangent as the runtime builds them: the tangent made
 * orthonormal to the normal, b = n x t. */
static void random_frame(cli_rng *rng, mtl_shading_point *sp, mtl_vec3 t_b[2])
{
    memset(sp, 0, sizeof *sp);
    mtl_vec3 n = sphere_direction(rng), t;
    float len;
    do { /* a tangent (nearly) parallel to n is redrawn */
        t = sphere_direction(rng);
        float d = vdot(n, t);
        t.x -= d * n.x, t.y -= d * n.y, t.z -= d * n.z;
        len = sqrtf(vdot(t, t));
    } while (!(len > 1e-2f));
    t = vscale(t, 1.0f / len);
    mtl_vec3 b = {n.y * t.z - n.z * t.y, n.z * t.x - n.x * t.z, n.x * t.y - n.y * t.x};
    sp->normal = n, sp->tangent = t;
    t_b[0] = t, t_b[1] = b;
}

static void make_inputs(bench_inputs *in)
{
    cli_rng rng;
    cli_rng_seed(&rng, BENCH_SEED, 0);
    for (uint32_t i = 0; i < BENCH_INPUTS; i++) {
        mtl_vec3 tb[2];
        random_frame(&rng, &in->sp[i], tb);
        in->wo[i] = cosine_direction(&rng);
        in->wi[i] = cosine_direction(&rng);
        mtl_vec3 n = in->sp[i].normal;
        in->vwo[i] = vadd3(vscale(tb[0], in->wo[i].x), vscale(tb[1], in->wo[i].y),
                           vscale(n, in->wo[i].z));
        in->vwi[i] = vadd3(vscale(tb[0], in->wi[i].x), vscale(tb[1], in->wi[i].y),
                           vscale(n, in->wi[i].z));
        for (int k = 0; k < 3; k++) in->u[i][k] = cli_rng_float(&rng);
    }
    /* uv and a footprint from a stream of their own: the frames and directions
     * are the ones every earlier version timed */
    cli_rng uv;
    cli_rng_seed(&uv, BENCH_SEED, 1);
    for (uint32_t i = 0; i < BENCH_INPUTS; i++) {
        in->sp[i].u = (float)cli_rng_float(&uv);
        in->sp[i].v = (float)cli_rng_float(&uv);
        in->sp[i].dudx = in->sp[i].dvdy = 1e-3f;
    }
}

/* ------------------------------------------------------------ timing -- */

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static void up_frame(mtl_shading_point *sp)
{
    memset(sp, 0, sizeof *sp);
    sp->normal.z = 1.0f;
    sp->tangent.x = 1.0f;
}

/* One timed run of `calls` calls of measure m; returns ns per call. */
static double run_setup(const mtl_block *blk, const mtl_bsdf_options *opt,
                        const bench_inputs *in, uint32_t calls)
{
    volatile float sink = 0;
    mtl_bsdf b;
    float acc = 0;
    double t0 = now_ns();
    for (uint32_t i = 0; i < calls; i++)
        acc += (float)mtl_bsdf_setup(&b, blk, &in->sp[i & BENCH_INPUT_MASK], opt);
    double t1 = now_ns();
    sink = acc;
    (void)sink;
    return (t1 - t0) / calls;
}

/* The eval loop, for mtl_bsdf_eval and for the empty function of its
 * signature (the call floor): inlined with a constant `fn`, so each is a
 * direct call in the same loop. */
typedef void (*eval_fn)(const mtl_bsdf *, mtl_vec3, mtl_vec3, mtl_bsdf_eval_result *);
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline double eval_loop(eval_fn fn, const mtl_bsdf *b, const bench_inputs *in,
                               uint32_t calls)
{
    volatile float sink = 0;
    mtl_bsdf_eval_result r;
    float acc = 0;
    double t0 = now_ns();
    for (uint32_t i = 0; i < calls; i++) {
        uint32_t j = i & BENCH_INPUT_MASK;
        fn(b, in->wo[j], in->wi[j], &r);
        acc += r.value.g + r.pdf;
    }
    double t1 = now_ns();
    sink = acc;
    (void)sink;
    return (t1 - t0) / calls;
}

static double run_eval(const mtl_bsdf *b, const bench_inputs *in, uint32_t calls)
{
    return eval_loop(mtl_bsdf_eval, b, in, calls);
}

static double run_sample(const mtl_bsdf *b, const bench_inputs *in, uint32_t calls)
{
    volatile float sink = 0;
    mtl_bsdf_sample_result s;
    float acc = 0;
    double t0 = now_ns();
    for (uint32_t i = 0; i < calls; i++) {
        uint32_t j = i & BENCH_INPUT_MASK;
        mtl_bsdf_sample(b, in->wo[j], in->u[j], &s);
        acc += s.pdf;
    }
    double t1 = now_ns();
    sink = acc;
    (void)sink;
    return (t1 - t0) / calls;
}

static double run_pdf(const mtl_bsdf *b, const bench_inputs *in, uint32_t calls)
{
    volatile float sink = 0;
    float acc = 0;
    double t0 = now_ns();
    for (uint32_t i = 0; i < calls; i++) {
        uint32_t j = i & BENCH_INPUT_MASK;
        acc += mtl_bsdf_pdf(b, in->wo[j], in->wi[j]);
    }
    double t1 = now_ns();
    sink = acc;
    (void)sink;
    return (t1 - t0) / calls;
}

/* How a timed path vertex sets up its BSDF. */
typedef enum vertex_mode {
    VERTEX_PLAIN, /* mtl_bsdf_setup */
    VERTEX_WO,    /* mtl_bsdf_setup, then mtl_bsdf_set_wo(wo) */
    VERTEX_FROM   /* mtl_bsdf_setup_from the prepared BSDF, then mtl_bsdf_set_wo(wo) */
} vertex_mode;

/* A path vertex: set up at a new point, sample the next direction, and
 * evaluate the BSDF toward a light sample. Every mode gives the same results;
 * `prepared` (VERTEX_FROM) is the case's BSDF at the reference frame. */
static double run_vertex(const mtl_block *blk, const mtl_bsdf_options *opt,
                         const mtl_bsdf *prepared, vertex_mode mode, const bench_inputs *in,
                         uint32_t calls)
{
    volatile float sink = 0;
    mtl_bsdf b;
    mtl_bsdf_sample_result s;
    mtl_bsdf_eval_result r;
    float acc = 0;
    double t0 = now_ns();
    for (uint32_t i = 0; i < calls; i++) {
        uint32_t j = i & BENCH_INPUT_MASK;
        if (mode == VERTEX_FROM)
            mtl_bsdf_setup_from(&b, prepared, &in->sp[j]);
        else
            mtl_bsdf_setup(&b, blk, &in->sp[j], opt);
        if (mode != VERTEX_PLAIN) mtl_bsdf_set_wo(&b, in->vwo[j]);
        mtl_bsdf_sample(&b, in->vwo[j], in->u[j], &s);
        mtl_bsdf_eval(&b, in->vwo[j], in->vwi[j], &r);
        acc += s.pdf + r.pdf;
    }
    double t1 = now_ns();
    sink = acc;
    (void)sink;
    return (t1 - t0) / calls;
}

/* An empty function of mtl_bsdf_eval's signature (it writes its result
 * from its inputs and does nothing else), kept out of line and out of
 * interprocedural analysis so that it is called as a library function is. */
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((noipa))
#else
__attribute__((noinline))
#endif
static void empty_eval(const mtl_bsdf *b, mtl_vec3 wo, mtl_vec3 wi, mtl_bsdf_eval_result *out)
{
    (void)b;
    out->value.r = wo.x, out->value.g = wo.z, out->value.b = wi.x;
    out->pdf = wi.z, out->pdf_reverse = wo.y;
}

/* run_eval's loop around empty_eval: the floor every eval figure includes
 * (the call, the argument passing, the loads of the inputs, the sink). */
static double run_empty_eval(const bench_inputs *in, uint32_t calls)
{
    return eval_loop(empty_eval, NULL, in, calls);
}

/* mtl_bsdf_setup_from `prepared` at each input point, then one eval: the
 * set-up and eval of a constant block's hit in a renderer. */
static double run_from_eval(const mtl_bsdf *prepared, const bench_inputs *in, uint32_t calls)
{
    volatile float sink = 0;
    mtl_bsdf b;
    mtl_bsdf_eval_result r;
    float acc = 0;
    double t0 = now_ns();
    for (uint32_t i = 0; i < calls; i++) {
        uint32_t j = i & BENCH_INPUT_MASK;
        mtl_bsdf_setup_from(&b, prepared, &in->sp[j]);
        mtl_bsdf_eval(&b, in->vwo[j], in->vwi[j], &r);
        acc += r.value.g + r.pdf;
    }
    double t1 = now_ns();
    sink = acc;
    (void)sink;
    return (t1 - t0) / calls;
}

/* The block's pattern program at each input point (mtl_pattern_run). */
static double run_pattern(const mtl_block *blk, const mtl_bsdf_options *opt,
                          const bench_inputs *in, uint32_t calls)
{
    volatile float sink = 0;
    mtl_params p;
    float acc = 0;
    double t0 = now_ns();
    for (uint32_t i = 0; i < calls; i++) {
        mtl_pattern_run(blk, &in->sp[i & BENCH_INPUT_MASK], opt->textures, &p);
        acc += p.diffuseGain + p.specularRoughness;
    }
    double t1 = now_ns();
    sink = acc;
    (void)sink;
    return (t1 - t0) / calls;
}

static double run_once(measure m, const bench_case *c, const mtl_bsdf *b,
                       const mtl_bsdf *tab, const bench_inputs *in, uint32_t calls)
{
    const mtl_block *blk = &c->block;
    const mtl_bsdf_options *opt = &c->opt;
    switch (m) {
    case MEASURE_SETUP: return run_setup(blk, opt, in, calls);
    case MEASURE_EVAL: return run_eval(b, in, calls);
    case MEASURE_SAMPLE: return run_sample(b, in, calls);
    case MEASURE_PDF: return run_pdf(b, in, calls);
    case MEASURE_VERTEX: return run_vertex(blk, opt, b, VERTEX_PLAIN, in, calls);
    case MEASURE_VERTEX_WO: return run_vertex(blk, opt, b, VERTEX_WO, in, calls);
    case MEASURE_VERTEX_FROM: return run_vertex(blk, opt, b, VERTEX_FROM, in, calls);
    case MEASURE_PATTERN: return run_pattern(blk, opt, in, calls);
    case MEASURE_EVAL_TABLE: return run_eval(tab, in, calls);
    case MEASURE_SAMPLE_TABLE: return run_sample(tab, in, calls);
    case MEASURE_VERTEX_TABLE: return run_vertex(blk, opt, tab, VERTEX_FROM, in, calls);
    case MEASURE_FROM_EVAL_TABLE: return run_from_eval(tab, in, calls);
    default: return 0;
    }
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The median of runs[0 .. repeat), which it sorts. */
static double median_of(double *runs, uint32_t repeat)
{
    qsort(runs, repeat, sizeof *runs, compare_doubles);
    return repeat % 2 ? runs[repeat / 2] : 0.5 * (runs[repeat / 2 - 1] + runs[repeat / 2]);
}

/* Median ns per call of `repeat` timed runs, after a warm-up run. */
static double time_measure(measure m, const bench_case *c, const mtl_bsdf *b,
                           const mtl_bsdf *tab, const bench_inputs *in, uint32_t repeat,
                           double *runs)
{
    run_once(m, c, b, tab, in, BENCH_INPUTS);
    for (uint32_t r = 0; r < repeat; r++) runs[r] = run_once(m, c, b, tab, in, BENCH_CALLS);
    return median_of(runs, repeat);
}

/* The call floor: median of `repeat` runs of run_empty_eval after a warm-up. */
static double time_floor(const bench_inputs *in, uint32_t repeat, double *runs)
{
    run_empty_eval(in, BENCH_INPUTS);
    for (uint32_t r = 0; r < repeat; r++) runs[r] = run_empty_eval(in, BENCH_CALLS);
    return median_of(runs, repeat);
}

static void time_case(bench_case *c, const bench_inputs *in, uint32_t repeat, double *runs)
{
    mtl_shading_point sp;
    up_frame(&sp);
    mtl_bsdf b, tab;
    c->lobes = mtl_bsdf_setup(&b, &c->block, &sp, &c->opt);
    mtl_bsdf_options topt = c->opt;
    topt.tabulate = 1;
    (void)mtl_bsdf_setup(&tab, &c->block, &sp, &topt);
    for (int m = 0; m < MEASURE_COUNT; m++) {
        int prepared = m == MEASURE_VERTEX_FROM || m >= MEASURE_EVAL_TABLE;
        int table = m >= MEASURE_EVAL_TABLE;
        if ((prepared && c->block.program.op_count) || (table && !mtl_bsdf_is_tabulated(&tab)))
            c->ns[m] = -1; /* a prepared BSDF does not hold for a varying block; no table */
        else
            c->ns[m] = time_measure((measure)m, c, &b, &tab, in, repeat, runs);
    }
}

/* ------------------------------------------------------------- cases -- */

static bench_case *new_case(bench_set *set, const char *kind, const char *name)
{
    if (set->count >= BENCH_MAX_CASES) return NULL;
    bench_case *c = &set->cases[set->count];
    memset(c, 0, sizeof *c);
    c->kind = kind;
    size_t n = strlen(name);
    n = n < sizeof c->name - 1 ? n : sizeof c->name - 1;
    memcpy(c->name, name, n); /* the memset above wrote the terminator */
    return c;
}

static int add_lobe_case(bench_set *set, const lobe_preset *p)
{
    bench_case *c = new_case(set, "lobe", p->name);
    if (!c) return cli_input_error("too many benchmark cases");
    mtl_block_init(&c->block);
    snprintf(c->block.surface, sizeof c->block.surface, "%s", p->name);
    for (int i = 0; p->sets[i]; i++) {
        const char *eq = strchr(p->sets[i], '=');
        char name[64];
        snprintf(name, sizeof name, "%.*s", (int)(eq - p->sets[i]), p->sets[i]);
        mtl_error err = {{0}};
        if (mtl_block_set_param(&c->block, name, eq + 1, NULL, &err) != 0)
            return cli_input_error("bench preset '%s': %s: %s", p->name, p->sets[i],
                                   err.message);
    }
    set->count++;
    return CLI_EXIT_OK;
}

/* Compile `path` with the standard materials of `stdlib_dir` into a case. */
static int add_compiled_case(bench_set *set, const char *kind, const char *name,
                             const char *path, const char *stdlib_dir)
{
    bench_case *c = new_case(set, kind, name);
    if (!c) return cli_input_error("too many benchmark cases");
    cli_args a;
    memset(&a, 0, sizeof a);
    a.stdlib_dir = stdlib_dir;
    int rc = cli_load_block(&a, path, &c->block);
    /* The cases time the surface BSDF: a hair material is not one. */
    if (rc == CLI_EXIT_OK && c->block.kind != MTL_BLOCK_HAIR) set->count++;
    return rc;
}

/* Texture lookups (TEX operations) of a block's program. */
static uint32_t texture_lookups(const mtl_block *b)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < b->program.op_count; i++) n += b->program.ops[i].code == MTL_OP_TEX;
    return n;
}

/* Failed lookups of the case's program over every input point. */
static int failed_lookups(const bench_case *c, const bench_inputs *in)
{
    int failed = 0;
    mtl_params p;
    for (uint32_t i = 0; i < BENCH_INPUTS; i++)
        failed += mtl_pattern_run(&c->block, &in->sp[i], c->opt.textures, &p);
    return failed;
}

/* The textured McQueen with its real textures bound through OIIO; left out
 * with a note in set->note when it does not compile (its textures missing)
 * or its textures cannot be opened. */
static int add_textured_case(bench_set *set, const char *path, const char *stdlib_dir)
{
    bench_case *c = new_case(set, "textured", "McQueen (mcqueen.mtl), textured");
    if (!c) return cli_input_error("too many benchmark cases");
    cli_args a;
    memset(&a, 0, sizeof a);
    a.stdlib_dir = stdlib_dir;
    if (cli_load_block(&a, path, &c->block) != CLI_EXIT_OK) {
        snprintf(set->note, sizeof set->note, "%s left out: it does not compile (make its "
                 "textures: sh examples/mcqueen_textures.sh build/compiler/mtl build/textures)",
                 path);
        return CLI_EXIT_OK;
    }
    mtl_error err = {{0}};
    if (!set->textures) set->textures = mtl_texture_system_create(NULL, &err);
    if (!set->textures || mtl_texture_bind(set->textures, &c->block, &set->binding, &err) != 0) {
        snprintf(set->note, sizeof set->note, "%s left out: %.400s", path, err.message);
        return CLI_EXIT_OK;
    }
    c->opt.textures = &set->binding.sampler;
    set->count++;
    return CLI_EXIT_OK;
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int ends_with_mtl(const char *s)
{
    size_t n = strlen(s);
    return n > 4 && strcmp(s + n - 4, ".mtl") == 0;
}

/* The *.mtl files of dir, sorted, in names[0..*count). */
static int list_materials(const char *dir, char **names, int max, int *count)
{
    DIR *d = opendir(dir);
    if (!d) return cli_input_error("cannot open the standard material folder '%s'", dir);
    *count = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL && *count < max;) {
        if (!ends_with_mtl(e->d_name)) continue;
        names[*count] = strdup(e->d_name);
        if (names[*count]) (*count)++;
    }
    closedir(d);
    qsort(names, (size_t)*count, sizeof *names, compare_names);
    return CLI_EXIT_OK;
}

static int add_material_cases(bench_set *set, const char *dir)
{
    char *names[BENCH_MAX_CASES];
    int count = 0;
    int rc = list_materials(dir, names, BENCH_MAX_CASES, &count);
    for (int i = 0; i < count; i++) {
        char path[4096], name[80];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        snprintf(name, sizeof name, "%.*s", (int)(strlen(names[i]) - 4), names[i]);
        if (rc == CLI_EXIT_OK) rc = add_compiled_case(set, "material", name, path, dir);
        free(names[i]);
    }
    return rc;
}

static int build_cases(bench_set *set, const char *stdlib_dir)
{
    set->count = 0;
    set->textures = NULL;
    set->note[0] = 0;
    for (size_t i = 0; i < LOBE_PRESET_COUNT; i++) {
        int rc = add_lobe_case(set, &lobe_presets[i]);
        if (rc != CLI_EXIT_OK) return rc;
    }
    int rc = add_material_cases(set, stdlib_dir);
    if (rc != CLI_EXIT_OK) return rc;
    rc = add_compiled_case(set, "surface", "McQueen (mcqueen_constant.mtl)",
                           MTL_SOURCE_DIR "/examples/mcqueen_constant.mtl", stdlib_dir);
    if (rc != CLI_EXIT_OK) return rc;
    rc = add_compiled_case(set, "pattern", "PatternedPaint (patterned_paint)",
                           MTL_SOURCE_DIR "/examples/patterned_paint.mtl", stdlib_dir);
    if (rc != CLI_EXIT_OK) return rc;
    return add_textured_case(set, MTL_SOURCE_DIR "/examples/mcqueen.mtl", stdlib_dir);
}

/* ------------------------------------------------------------ output -- */

/* The CPU model from /proc/cpuinfo ("model name"), or "unknown". */
static void cpu_model(char *out, size_t size)
{
    snprintf(out, size, "unknown");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f) return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        char *colon = strchr(line, ':');
        if (strncmp(line, "model name", 10) != 0 || !colon) continue;
        colon += 1 + strspn(colon + 1, " \t");
        colon[strcspn(colon, "\n")] = 0;
        snprintf(out, size, "%s", colon);
        break;
    }
    fclose(f);
}

static void print_json_text(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') putchar('\\');
        if (c >= 0x20) putchar(c);
    }
    putchar('"');
}

static void print_command_line(const cli_args *args, int json)
{
    char line[1024];
    size_t n = (size_t)snprintf(line, sizeof line, "mtl");
    for (int i = 1; i < args->argc && n < sizeof line; i++)
        n += (size_t)snprintf(line + n, sizeof line - n, " %s", args->argv[i]);
    if (json)
        print_json_text(line);
    else
        fputs(line, stdout);
}

static void print_table(const bench_set *set, const cli_args *args, const char *cpu,
                        const char *arch, uint32_t repeat)
{
    printf("mtl bench: %s, %s\ncommand: ", arch, cpu);
    print_command_line(args, 0);
    printf("\nns per call, single thread, median of %u runs of %u calls; wo, wi\n"
           "cosine-distributed over the upper hemisphere; vertex = setup + sample + eval;\n"
           "vertex+wo = the same with mtl_bsdf_set_wo after the setup;\n"
           "vertex+from = vertex+wo with mtl_bsdf_setup_from a BSDF prepared once\n"
           "(- for a block with a pattern program); ops = pattern program instructions,\n"
           "pattern = mtl_pattern_run per shading point, uv uniform in [0, 1)^2;\n"
           "+tab = the same calls on a BSDF prepared with mtl_bsdf_options.tabulate\n"
           "(vertex+tab: vertex+from it; from+eval: mtl_bsdf_setup_from it, then one eval;\n"
           "- where the BSDF has no table)\n"
           "call floor: %.1f ns per call (an empty function of mtl_bsdf_eval's signature in\n"
           "eval's loop: the call, its arguments, the inputs' loads and the sink, which\n"
           "every eval figure includes)\n\n",
           repeat, BENCH_CALLS, set->floor_ns);
    printf("%-9s %-34s %5s %4s", "kind", "case", "lobes", "ops");
    for (int m = 0; m < MEASURE_COUNT; m++) printf(" %8s", measure_names[m]);
    putchar('\n');
    int constant = 0;
    for (int i = 0; i < set->count; i++) {
        const bench_case *c = &set->cases[i];
        constant += c->block.program.op_count == 0;
        printf("%-9s %-34s %5d %4u", c->kind, c->name, c->lobes, c->block.program.op_count);
        for (int m = 0; m < MEASURE_COUNT; m++) {
            if (c->ns[m] < 0)
                printf(" %8s", "-");
            else
                printf(" %8.1f", c->ns[m]);
        }
        putchar('\n');
    }
    printf("\n%d of %d cases have an empty pattern program (0 ops): mtl_bsdf_setup runs no "
           "program for them.\n", constant, set->count);
    for (int i = 0; i < set->count; i++) {
        const bench_case *c = &set->cases[i];
        if (c->opt.textures)
            printf("%s: %u texture lookups per shading point through OpenImageIO "
                   "(mtl_texture_lookup, footprint 1e-3 in u and v), all of them answered.\n",
                   c->name, texture_lookups(&c->block));
    }
    if (set->note[0]) printf("note: %s\n", set->note);
}

static void print_json(const bench_set *set, const cli_args *args, const char *cpu,
                       const char *arch, uint32_t repeat)
{
    printf("{\"machine\": {\"arch\": ");
    print_json_text(arch);
    printf(", \"cpu\": ");
    print_json_text(cpu);
    printf("}, \"command\": ");
    print_command_line(args, 1);
    printf(", \"repeat\": %u, \"calls\": %u, \"unit\": \"ns per call\", \"call_floor\": %.3f, "
           "\"cases\": [",
           repeat, BENCH_CALLS, set->floor_ns);
    for (int i = 0; i < set->count; i++) {
        const bench_case *c = &set->cases[i];
        printf("%s\n  {\"kind\": \"%s\", \"name\": ", i ? "," : "", c->kind);
        print_json_text(c->name);
        printf(", \"lobes\": %d, \"ops\": %u, \"texture_lookups\": %u", c->lobes,
               c->block.program.op_count, texture_lookups(&c->block));
        for (int m = 0; m < MEASURE_COUNT; m++) {
            if (c->ns[m] < 0)
                printf(", \"%s\": null", measure_names[m]);
            else
                printf(", \"%s\": %.3f", measure_names[m], c->ns[m]);
        }
        putchar('}');
    }
    printf("\n], \"note\": ");
    print_json_text(set->note);
    printf("}\n");
}

/* Keep only the cases whose name contains `filter` (NULL: all). */
static void filter_cases(bench_set *set, const char *filter)
{
    if (!filter) return;
    int kept = 0;
    for (int i = 0; i < set->count; i++)
        if (strstr(set->cases[i].name, filter)) set->cases[kept++] = set->cases[i];
    set->count = kept;
}

/* Leave out (with a note) a textured case whose lookups fail: its timing
 * would be the error path's. */
static void drop_failing_lookups(bench_set *set, const bench_inputs *in)
{
    int kept = 0;
    for (int i = 0; i < set->count; i++) {
        const bench_case *c = &set->cases[i];
        int failed = c->opt.textures ? failed_lookups(c, in) : 0;
        if (failed)
            snprintf(set->note, sizeof set->note, "%s left out: %d of its %u texture lookups "
                     "failed", c->name, failed, BENCH_INPUTS * texture_lookups(&c->block));
        else
            set->cases[kept++] = set->cases[i];
    }
    set->count = kept;
}

/* Time every case and print the table (or JSON) with the machine. */
static void time_and_print(bench_set *set, bench_inputs *in, const cli_args *args,
                           uint32_t repeat, double *runs)
{
    filter_cases(set, args->value[CLI_OPT_FILTER]);
    make_inputs(in);
    drop_failing_lookups(set, in);
    set->floor_ns = time_floor(in, repeat, runs);
    for (int i = 0; i < set->count; i++) time_case(&set->cases[i], in, repeat, runs);
    struct utsname u;
    char cpu[256];
    cpu_model(cpu, sizeof cpu);
    const char *arch = uname(&u) == 0 ? u.machine : "unknown";
    if (args->json)
        print_json(set, args, cpu, arch, repeat);
    else
        print_table(set, args, cpu, arch, repeat);
}

/* `mtl bench [--json] [--repeat N] [--stdlib DIR] [--filter TEXT]`. */
int cli_run_bench(const cli_command *cmd, const cli_args *args)
{
    if (args->file_count > 0)
        return cli_usage_error(cmd, "'mtl bench' takes no operands, got '%s'", args->files[0]);
    uint64_t repeat = BENCH_DEFAULT_REPEAT;
    if (args->value[CLI_OPT_REPEAT] &&
        cli_parse_count(cmd, "repeat", args->value[CLI_OPT_REPEAT], 1, BENCH_MAX_REPEAT,
                        &repeat) != CLI_EXIT_OK)
        return CLI_EXIT_USAGE;
    const char *stdlib_dir = args->stdlib_dir ? args->stdlib_dir
                                              : MTL_SOURCE_DIR "/stdlib_materials";
    bench_set *set = malloc(sizeof *set);
    bench_inputs *in = malloc(sizeof *in);
    double *runs = malloc((size_t)repeat * sizeof *runs);
    if (set) set->textures = NULL;
    int rc = set && in && runs ? build_cases(set, stdlib_dir) : cli_input_error("out of memory");
    if (rc == CLI_EXIT_OK) time_and_print(set, in, args, (uint32_t)repeat, runs);
    if (set) mtl_texture_system_destroy(set->textures);
    free(runs);
    free(in);
    free(set);
    return rc;
}
