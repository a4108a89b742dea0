/*
 * tests/concurrency/test_threads.c - one loaded block shared by many
 * threads (issue 7): THREADS threads set up, sample, evaluate and take pdfs
 * of the same blocks at the same time, each on its share of a fixed list of
 * shading points and directions, and every result must equal, bit for bit,
 * what one thread computes alone. The blocks are the McQueen car paint
 * (examples/mcqueen_constant.mtl, clearcoat compensation on; also set up
 * from one shared BSDF prepared once, mtl_bsdf_setup_from, with and without
 * its direction table, whose copies read the prepared lobes in place) and the
 * patterned paint (a pattern program run at every set-up). Built with -Db_sanitize=thread (tests/run.sh
 * does, for this test), ThreadSanitizer also reports any data race.
 */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/bsdf.h"
#include "mtl/compiler.h"

#define THREADS 4
#define CASES 4000

/* One shading point and the numbers a vertex needs. */
typedef struct vertex_case {
    mtl_shading_point sp;
    mtl_vec3 wo, wi;
    float u[3];
} vertex_case;

/* What a vertex gives, compared byte for byte (every field is 4 bytes: no
 * padding). */
typedef struct vertex_out {
    int lobes, sampled;
    mtl_bsdf_sample_result s;
    mtl_bsdf_eval_result e;
    float pdf;
} vertex_out;

typedef struct job {
    const mtl_block *block;
    const mtl_bsdf *prepared; /* NULL: mtl_bsdf_setup at every point */
    const vertex_case *cases;
    vertex_out *out;
    int first, count;
} job;

static uint64_t rng_state = 0x6a09e667f3bcc909ull;
static float rnd(void)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (float)((rng_state >> 40) * (1.0 / 16777216.0));
}

static mtl_vec3 random_dir(int upper)
{
    float z = upper ? rnd() : 2 * rnd() - 1, phi = 6.2831853f * rnd(), r = sqrtf(1 - z * z);
    mtl_vec3 v = {r * cosf(phi), r * sinf(phi), z};
    return v;
}

static void one_vertex(const job *j, int i)
{
    const vertex_case *c = &j->cases[i];
    vertex_out *o = &j->out[i];
    memset(o, 0, sizeof *o);
    mtl_bsdf b;
    o->lobes = j->prepared ? mtl_bsdf_setup_from(&b, j->prepared, &c->sp)
                           : mtl_bsdf_setup(&b, j->block, &c->sp, NULL);
    if (o->lobes <= 0) return;
    mtl_bsdf_set_wo(&b, c->wo);
    o->sampled = mtl_bsdf_sample(&b, c->wo, c->u, &o->s);
    mtl_bsdf_eval(&b, c->wo, c->wi, &o->e);
    o->pdf = mtl_bsdf_pdf(&b, c->wo, c->wi);
}

static void *run(void *arg)
{
    const job *j = arg;
    for (int i = j->first; i < j->first + j->count; i++) one_vertex(j, i);
    return NULL;
}

/* The same cases on THREADS threads at once and on one thread: equal bytes. */
static void check_block(const char *name, const mtl_block *block, const mtl_bsdf *prepared,
                        const vertex_case *cases)
{
    vertex_out *alone = calloc(CASES, sizeof *alone), *shared = calloc(CASES, sizeof *shared);
    if (!alone || !shared) {
        CHECK_MSG(0, "out of memory");
        free(alone), free(shared);
        return;
    }
    job serial = {block, prepared, cases, alone, 0, CASES};
    run(&serial);
    pthread_t t[THREADS];
    job jobs[THREADS];
    int started = 0;
    for (int k = 0; k < THREADS; k++) {
        jobs[k] = (job){block, prepared, cases, shared, k * (CASES / THREADS), CASES / THREADS};
        if (pthread_create(&t[k], NULL, run, &jobs[k]) == 0) started++;
        else run(&jobs[k]);
    }
    for (int k = 0; k < started; k++) pthread_join(t[k], NULL);
    int differ = 0, sampled = 0;
    for (int i = 0; i < CASES; i++) {
        differ += memcmp(&alone[i], &shared[i], sizeof alone[i]) != 0;
        sampled += alone[i].sampled;
    }
    CHECK_MSG(differ == 0, "%s: %d of %d vertices differ between 1 and %d threads", name, differ,
              CASES, THREADS);
    CHECK_MSG(sampled > CASES / 2, "%s: only %d of %d samples succeeded", name, sampled, CASES);
    printf("%s %s: %d vertices on %d threads, %d differ from one thread (%d sampled)\n",
           differ ? "FAIL" : "PASS", name, CASES, THREADS, differ, sampled);
    free(alone), free(shared);
}

static int compile(mtl_compiler *c, const char *file, const char *surface, mtl_block *out)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/examples/%s", MTL_SOURCE_DIR, file);
    mtl_compiler_reset(c);
    int rc = mtl_compiler_compile(c, path, surface, out);
    CHECK_MSG(rc == 0, "cannot compile %s", path);
    return rc;
}

int main(void)
{
    static vertex_case cases[CASES];
    for (int i = 0; i < CASES; i++) {
        vertex_case *c = &cases[i];
        memset(c, 0, sizeof *c);
        c->sp.normal = random_dir(0);
        c->sp.tangent = random_dir(0);
        c->sp.u = rnd(), c->sp.v = rnd();
        c->sp.dudx = c->sp.dvdy = 1e-3f;
        /* directions around the normal's side, some below it */
        mtl_vec3 n = c->sp.normal, a = random_dir(0), b = random_dir(0);
        float sa = a.x * n.x + a.y * n.y + a.z * n.z;
        c->wo = i % 7 ? (mtl_vec3){a.x * (sa < 0 ? -1 : 1), a.y * (sa < 0 ? -1 : 1),
                                   a.z * (sa < 0 ? -1 : 1)}
                      : a;
        c->wi = b;
        for (int k = 0; k < 3; k++) c->u[k] = rnd();
    }
    mtl_compiler *c = mtl_compiler_create(NULL);
    if (!c) return 1;
    mtl_block mcqueen, patterned;
    int ok_m = compile(c, "mcqueen_constant.mtl", "McQueen", &mcqueen) == 0;
    int ok_p = compile(c, "patterned_paint.mtl", NULL, &patterned) == 0;
    mtl_compiler_destroy(&c);
    if (ok_m) {
        check_block("McQueen, mtl_bsdf_setup", &mcqueen, NULL, cases);
        mtl_bsdf prepared;
        mtl_shading_point sp = {{0, 0, 1}, {1, 0, 0}, 0, 0, 0, 0, 0, 0, 0};
        CHECK(mtl_bsdf_setup(&prepared, &mcqueen, &sp, NULL) > 0);
        check_block("McQueen, mtl_bsdf_setup_from one shared BSDF", &mcqueen, &prepared, cases);
        /* a tabulated prepared BSDF: its copies read its lobes and table in place */
        mtl_bsdf tabulated;
        mtl_bsdf_options opt;
        memset(&opt, 0, sizeof opt);
        opt.tabulate = 1;
        CHECK(mtl_bsdf_setup(&tabulated, &mcqueen, &sp, &opt) > 0);
        CHECK(mtl_bsdf_is_tabulated(&tabulated));
        check_block("McQueen, mtl_bsdf_setup_from one shared tabulated BSDF", &mcqueen,
                    &tabulated, cases);
    }
    if (ok_p) {
        CHECK(patterned.program.op_count > 0);
        check_block("patterned paint (pattern program)", &patterned, NULL, cases);
    }
    return test_summary("test_threads");
}
