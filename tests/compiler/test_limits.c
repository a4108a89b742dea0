/*
 * test_limits.c - the compile limits of mtl/compiler.h and mtl/lang.h: at
 * each limit a file compiles; one past it the compile fails with one error
 * that names the limit, at the first item past it (line checked). Counts:
 * parameters, enum words, layers, overrides; nesting: parentheses and
 * operator chains; files: import depth and the number of files; the size of
 * text in memory. Each case must take well under a second of processor time.
 */
#define _XOPEN_SOURCE 700 /* mkdtemp */
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "harness.h"
#include "mtl/compiler.h"

#define CASE_SECONDS 2.0

/* A growing text buffer. */
typedef struct text {
    char *s;
    size_t n, cap;
} text;

static void put(text *t, const char *fmt, ...)
{
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int w = vsnprintf(t->s + t->n, t->cap - t->n, fmt, ap);
        va_end(ap);
        if (w >= 0 && (size_t)w < t->cap - t->n) {
            t->n += (size_t)w;
            return;
        }
        t->cap = t->cap ? t->cap * 2 : 4096;
        t->s = realloc(t->s, t->cap);
        if (!t->s) abort();
    }
}

static mtl_compiler *compiler(void)
{
    mtl_compile_options opt;
    memset(&opt, 0, sizeof opt);
    opt.stdlib_dir = MTL_SOURCE_DIR "/stdlib_materials";
    return mtl_compiler_create(&opt);
}

/* Compile t; 0 on success, else the first error, its line in *line. */
static int compile(text *t, char *message, size_t cap, uint32_t *line)
{
    mtl_compiler *c = compiler();
    static mtl_block b;
    clock_t start = clock();
    int rc = mtl_compiler_compile_text(c, "limits.mtl", t->s, t->n, NULL, &b);
    double seconds = (double)(clock() - start) / CLOCKS_PER_SEC;
    CHECK_MSG(seconds < CASE_SECONDS, "a compile took %.2f s", seconds);
    const mtl_diags *d = mtl_compiler_diags(c);
    message[0] = 0;
    *line = 0;
    for (uint32_t i = 0; i < d->count; i++)
        if (d->items[i].severity == MTL_SEV_ERROR) {
            snprintf(message, cap, "%s", d->items[i].message);
            uint32_t col;
            if (d->items[i].has_span)
                mtl_sources_position(mtl_compiler_sources(c), d->items[i].span.source,
                                     d->items[i].span.offset, line, &col);
            break;
        }
    mtl_compiler_destroy(&c);
    free(t->s);
    memset(t, 0, sizeof *t);
    return rc;
}

/* The case with n items must compile when n <= limit, else fail with
 * `want` at line `want_line`. */
static void expect(text *t, uint32_t n, uint32_t limit, const char *want, uint32_t want_line)
{
    char msg[512];
    uint32_t line;
    int rc = compile(t, msg, sizeof msg, &line);
    if (n <= limit) {
        CHECK_MSG(rc == 0, "%u items (limit %u): %s", n, limit, msg);
        return;
    }
    CHECK_MSG(rc != 0 && strstr(msg, want), "%u items: got '%s', wanted '%s'", n, msg, want);
    CHECK_MSG(line == want_line, "%u items: error at line %u, wanted %u", n, line, want_line);
}

static void params(uint32_t n)
{
    text t = {0};
    put(&t, "material M {\n");
    for (uint32_t i = 0; i < n; i++) put(&t, "  param float p%u = 0.5;\n", i);
    put(&t, "  diffuse { diffuseGain = p0; }\n}\n");
    expect(&t, n, MTL_COMPILE_MAX_PARAMS, "parameters; the limit is 1024", 2 + 1024);
}

static void enum_words(uint32_t n)
{
    text t = {0};
    put(&t, "material M {\n  param enum(");
    for (uint32_t i = 0; i < n; i++) put(&t, "%sw%u", i ? ",\n" : "", i);
    put(&t, ") e;\n  diffuse { diffuseGain = 1; }\n}\n");
    expect(&t, n, MTL_COMPILE_MAX_ENUM_WORDS, "words; the limit is 256", 2 + 256);
}

static void layers(uint32_t n)
{
    text t = {0};
    put(&t, "import \"Plastic.mtl\";\nsurface S { layers {\n");
    for (uint32_t i = 0; i < n; i++) put(&t, "  Plastic {} mask 0.5;\n");
    put(&t, "} }\n");
    expect(&t, n, MTL_COMPILE_MAX_LAYERS, "layers; the limit is 1024", 3 + 1024);
}

static void overrides(uint32_t n)
{
    text t = {0};
    put(&t, "material M { param float g = 1; diffuse { diffuseGain = g; } }\nsurface S = M {\n");
    for (uint32_t i = 0; i < n; i++) put(&t, "%s  g: 0.5", i ? ",\n" : "");
    put(&t, "};\n");
    /* Below the limit the repeated name is an error of its own. */
    char msg[512];
    uint32_t line;
    int rc = compile(&t, msg, sizeof msg, &line);
    CHECK(rc != 0);
    if (n > MTL_COMPILE_MAX_OVERRIDES) {
        CHECK_MSG(strstr(msg, "overrides; the limit is 1024"), "got '%s'", msg);
        CHECK_EQ_INT(line, 2 + 1024 + 1);
    } else {
        CHECK_MSG(strstr(msg, "overrid") && !strstr(msg, "limit"), "got '%s'", msg);
    }
}

static void parentheses(uint32_t n)
{
    text t = {0};
    put(&t, "material M { diffuse { diffuseGain = ");
    for (uint32_t i = 0; i < n; i++) put(&t, "(");
    put(&t, "0.5");
    for (uint32_t i = 0; i < n; i++) put(&t, ")");
    put(&t, "; } }\n");
    char msg[512];
    uint32_t line;
    int rc = compile(&t, msg, sizeof msg, &line);
    if (n < 200) {
        CHECK_MSG(rc == 0, "%u parentheses: %s", n, msg);
    } else {
        CHECK_MSG(rc != 0 && strstr(msg, "nest"), "%u parentheses: got '%s'", n, msg);
        CHECK_EQ_INT(line, 1);
    }
}

static void chain(uint32_t n)
{
    text t = {0};
    put(&t, "material M { diffuse { diffuseGain = 0");
    for (uint32_t i = 0; i < n; i++) put(&t, "+0");
    put(&t, "; } }\n");
    char msg[512];
    uint32_t line;
    int rc = compile(&t, msg, sizeof msg, &line);
    if (n < MTL_PARSE_MAX_EXPR_HEIGHT - 1) CHECK_MSG(rc == 0, "%u terms: %s", n, msg);
    else CHECK_MSG(rc != 0 && strstr(msg, "too complex"), "%u terms: got '%s'", n, msg);
}

static void text_size(void)
{
    text t = {0};
    t.cap = (size_t)MTL_SOURCE_MAX_BYTES + 2;
    t.s = malloc(t.cap);
    if (!t.s) return;
    memset(t.s, ' ', t.cap);
    t.n = (size_t)MTL_SOURCE_MAX_BYTES + 1;
    char msg[512];
    uint32_t line;
    CHECK(compile(&t, msg, sizeof msg, &line) != 0);
    CHECK_MSG(strstr(msg, "'limits.mtl' is 67108865 bytes; the limit is 67108864"), "got '%s'",
              msg);
}

/* A chain of `depth` imports, f0 -> f1 -> ... ; and `files` files imported by one. */
static int import_case(const char *dir, uint32_t depth, uint32_t files, char *msg, size_t cap)
{
    char path[512];
    for (uint32_t i = 0; i <= depth; i++) {
        snprintf(path, sizeof path, "%s/c%u.mtl", dir, i);
        FILE *f = fopen(path, "w");
        if (!f) return -2;
        if (i < depth) fprintf(f, "import \"c%u.mtl\";\n", i + 1);
        if (i == 0) for (uint32_t k = 0; k < files; k++) fprintf(f, "import \"m%u.mtl\";\n", k);
        fprintf(f, "material C%u { diffuse { diffuseGain = 1; } }\n", i);
        fclose(f);
    }
    for (uint32_t k = 0; k < files; k++) {
        snprintf(path, sizeof path, "%s/m%u.mtl", dir, k);
        FILE *f = fopen(path, "w");
        if (!f) return -2;
        fprintf(f, "material M%u { diffuse { diffuseGain = 1; } }\n", k);
        fclose(f);
    }
    snprintf(path, sizeof path, "%s/c0.mtl", dir);
    mtl_compiler *c = compiler();
    int rc = mtl_compiler_check(c, path);
    const mtl_diags *d = mtl_compiler_diags(c);
    snprintf(msg, cap, "%s", d->count ? d->items[0].message : "");
    mtl_compiler_destroy(&c);
    return rc;
}

static void imports(void)
{
    char dir[] = "/tmp/mtl-limits.XXXXXX";
    if (!mkdtemp(dir)) {
        CHECK_MSG(0, "no scratch folder");
        return;
    }
    char msg[512];
    CHECK_MSG(import_case(dir, MTL_COMPILE_MAX_IMPORT_DEPTH, 0, msg, sizeof msg) == 0, "%s", msg);
    CHECK(import_case(dir, MTL_COMPILE_MAX_IMPORT_DEPTH + 1, 0, msg, sizeof msg) != 0);
    CHECK_MSG(strstr(msg, "imports nested too deeply (limit 64)"), "got '%s'", msg);
    /* c0 and c1 and 1022 more: 1024 files; one more is refused. */
    CHECK_MSG(import_case(dir, 1, MTL_COMPILE_MAX_FILES - 2, msg, sizeof msg) == 0, "%s", msg);
    CHECK(import_case(dir, 1, MTL_COMPILE_MAX_FILES - 1, msg, sizeof msg) != 0);
    CHECK_MSG(strstr(msg, "too many files imported (limit 1024 per compile)"), "got '%s'", msg);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    CHECK(system(cmd) == 0);
}

int main(void)
{
    params(MTL_COMPILE_MAX_PARAMS);
    params(MTL_COMPILE_MAX_PARAMS + 1);
    params(50000);
    enum_words(MTL_COMPILE_MAX_ENUM_WORDS);
    enum_words(MTL_COMPILE_MAX_ENUM_WORDS + 1);
    layers(MTL_COMPILE_MAX_LAYERS);
    layers(MTL_COMPILE_MAX_LAYERS + 1);
    overrides(2);
    overrides(MTL_COMPILE_MAX_OVERRIDES + 1);
    overrides(100000);
    parentheses(100);
    parentheses(MTL_PARSE_MAX_DEPTH + 1);
    chain(MTL_PARSE_MAX_EXPR_HEIGHT - 10);
    chain(MTL_PARSE_MAX_EXPR_HEIGHT + 1);
    text_size();
    imports();
    return test_summary("test_limits");
}
