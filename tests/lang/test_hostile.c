/*
 * test_hostile.c - input meant to break the lexer and parser: every byte
 * value, unterminated constructs at the end of the file, 200,000-deep
 * nesting of each bracket and of unary minus, megabytes of random tokens, a
 * 1 MB line, an empty file and a file of NULs. Each must end promptly with
 * the right number of errors (at least one, none for the empty file) and
 * without a crash; printing the diagnostics must work too.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "harness.h"
#include "mtl/lang.h"

/* Each case must finish well within this (seconds of processor time),
 * sanitizers included. */
#define CASE_SECONDS 5.0
#define NESTING 200000

typedef struct outcome {
    uint32_t errors;
    uint32_t stored;
    int parsed; /* mtl_parse returned a file */
    double seconds;
} outcome;

/* Parse text[0..len) with an error cap (0: default), print the diagnostics
 * to a scratch stream, and tell how it went. */
static outcome run(const char *text, size_t len, uint32_t max_errors)
{
    outcome o = {0, 0, 0, 0};
    clock_t start = clock();
    mtl_sources s = {0};
    mtl_diags d = {0};
    mtl_arena a = {0};
    d.max_errors = max_errors;
    int id = mtl_sources_add(&s, "hostile.mtl", text, len);
    CHECK(id == 0);
    mtl_file *f = mtl_parse(&a, &s, (uint32_t)id, &d);
    o.parsed = f != NULL;
    FILE *out = tmpfile();
    if (out) {
        mtl_diags_print(&d, &s, out);
        fclose(out);
    }
    o.errors = d.errors;
    o.stored = d.count;
    mtl_arena_free(&a);
    mtl_diags_free(&d);
    mtl_sources_free(&s);
    o.seconds = (double)(clock() - start) / CLOCKS_PER_SEC;
    CHECK_MSG(o.seconds < CASE_SECONDS, "a case took %.2f s", o.seconds);
    CHECK(o.parsed);
    return o;
}

static outcome run_text(const char *text) { return run(text, strlen(text), 0); }

/* xorshift32: a fixed-seed generator, so every run sees the same input. */
static uint32_t next_random(uint32_t *state)
{
    uint32_t x = *state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return *state = x;
}

static void test_every_byte(void)
{
    char all[256];
    for (int i = 0; i < 256; i++) all[i] = (char)i;
    outcome o = run(all, sizeof all, 0);
    CHECK(o.errors >= 1);

    /* Each byte alone, and inside a valid binding. */
    int missing = 0;
    for (int b = 0; b < 256; b++) {
        char one = (char)b;
        outcome lone = run(&one, 1, 0);
        int harmless = b == ' ' || b == '\t' || b == '\r' || b == '\n';
        if (harmless) CHECK_EQ_INT(lone.errors, 0);
        if (!harmless && lone.errors == 0) missing++;

        char text[64];
        int len = snprintf(text, sizeof text, "material A { global { x = 1 %c 2; } }", 'q');
        *strchr(text, 'q') = (char)b; /* the byte between the operands */
        outcome mid = run(text, (size_t)len, 0);
        int is_operator = b == '+' || b == '-' || b == '*' || b == '/';
        if (!is_operator) CHECK_MSG(mid.errors >= 1, "byte 0x%02x between operands passed", b);
        else CHECK_EQ_INT(mid.errors, 0);
    }
    CHECK_EQ_INT(missing, 0);
}

static void test_unterminated_at_end(void)
{
    static const char *cases[] = {
        "material A { /* no end",
        "/*",
        "material A { global { x = \"no end",
        "import \"",
        "\"",
        "material A { global { x = (1 + ",
        "material A { global { x = f(1, ",
        "material A { param float x [0, ",
        "material A { param enum(a, ",
        "surface S = A { x: 1, ",
        "surface S { layers { A mask ",
        "material",
        "surface S =",
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        outcome o = run_text(cases[i]);
        CHECK_MSG(o.errors >= 1, "no error for: %s", cases[i]);
        CHECK(o.errors <= 3);
    }
}

/* `prefix`, then `unit` NESTING times, then `suffix`. */
static outcome run_nested(const char *prefix, const char *unit, const char *suffix)
{
    size_t p = strlen(prefix), u = strlen(unit), s = strlen(suffix);
    size_t len = p + u * NESTING + s;
    char *text = malloc(len);
    memcpy(text, prefix, p);
    for (size_t i = 0; i < NESTING; i++) memcpy(text + p + i * u, unit, u);
    memcpy(text + p + u * NESTING, suffix, s);
    outcome o = run(text, len, 0);
    free(text);
    return o;
}

static void test_deep_nesting(void)
{
    static const char *units[] = {"(", "[", "{", "-", "f(", ")", "]", "}", "- ", "((1+"};
    static const char *places[][2] = {
        {"", ""},
        {"material A { global { x = ", "1; } }"},
        {"material A { param float x = ", "; }"},
        {"material A { param float x [", "0, 1]; }"},
        {"surface S = A { x: ", "1 };"},
        {"surface S { layers { A mask ", "; } }"},
        {"material A { ", " }"},
        {"material A { diffuse { ", " } }"},
    };
    for (size_t u = 0; u < sizeof units / sizeof units[0]; u++) {
        for (size_t p = 0; p < sizeof places / sizeof places[0]; p++) {
            outcome o = run_nested(places[p][0], units[u], places[p][1]);
            CHECK_MSG(o.errors >= 1 && o.errors <= 4, "unit '%s' place %zu: %u errors",
                      units[u], p, o.errors);
        }
    }
    /* The diagnostic for deep parentheses is the depth limit, given once. */
    size_t len = NESTING + 64;
    char *text = malloc(len);
    int at = sprintf(text, "material A { global { x = ");
    memset(text + at, '(', NESTING);
    outcome o = run(text, (size_t)at + NESTING, 0);
    CHECK(o.errors >= 1 && o.errors <= 3);
    free(text);
}

/* A random mix of the language's tokens, some garbage, white space and
 * comments; `len` bytes. */
static char *random_tokens(size_t len, uint32_t seed)
{
    static const char *pieces[] = {
        "import", "material", "surface", "param", "float", "color", "enum", "over", "mask",
        "layers", "{", "}", "(", ")", "[", "]", ",", ";", ":", "=", "+", "-", "*", "/",
        "diffuse", "diffuseGain", "rgb", "srgb", "mix", "x", "CarPaint", "global", "1", "0.5",
        ".25", "1e3", "1e999", "\"str\"", "\"esc\\q\"", "\"open", "// line\n", "/* c */",
        "@", "\x01", "\xff\xfe", "\0", "\n", "\t", " ", "  ", "\r\n", "{{", "}}", "((", "))",
        "-1", "a: 1,", "x = 1;", "mask 0.3", "over A", "layers {", "param float",
    };
    const size_t count = sizeof pieces / sizeof pieces[0];
    char *text = malloc(len);
    size_t at = 0;
    uint32_t state = seed;
    while (at < len) {
        uint32_t r = next_random(&state);
        const char *piece = pieces[r % count];
        size_t n = piece[0] ? strlen(piece) : 1; /* "\0" is one NUL byte */
        for (size_t i = 0; i < n && at < len; i++) text[at++] = piece[i];
        if (at < len && (r >> 16) % 3) text[at++] = ' ';
    }
    return text;
}

static void test_random_tokens(void)
{
    size_t len = 3u << 20;
    char *text = random_tokens(len, 0x2545F491u);
    outcome capped = run(text, len, 0); /* stops at the default cap */
    CHECK(capped.errors > MTL_DIAG_DEFAULT_MAX_ERRORS);
    CHECK_EQ_INT(capped.stored, MTL_DIAG_DEFAULT_MAX_ERRORS);

    /* The whole text, without diagnostics (no cap stops it): lexer and parser
     * see every byte. */
    clock_t start = clock();
    mtl_sources s = {0};
    mtl_arena a = {0};
    mtl_sources_add(&s, "random.mtl", text, len);
    mtl_file *f = mtl_parse(&a, &s, 0, NULL);
    CHECK(f != NULL);
    mtl_lexer lx;
    mtl_lex_init(&lx, &s, 0, NULL);
    size_t tokens = 0;
    uint32_t last = 0;
    int backwards = 0;
    for (mtl_token t = mtl_lex_next(&lx); t.kind != MTL_TOK_EOF; t = mtl_lex_next(&lx)) {
        if (t.span.offset < last) backwards++;
        last = t.span.offset + t.span.length;
        tokens++;
    }
    CHECK(tokens > 100000);
    CHECK_EQ_INT(backwards, 0);
    double seconds = (double)(clock() - start) / CLOCKS_PER_SEC;
    CHECK_MSG(seconds < 2 * CASE_SECONDS, "random tokens took %.2f s", seconds);
    mtl_arena_free(&a);
    mtl_sources_free(&s);

    /* A few seeds with a large cap: many errors, each stored and printed. */
    for (uint32_t seed = 1; seed <= 4; seed++) {
        char *small = random_tokens(64u << 10, seed * 0x9E3779B9u);
        outcome o = run(small, 64u << 10, 2000);
        CHECK(o.errors >= 1);
        free(small);
    }
    free(text);
}

static void test_long_line(void)
{
    /* 1 MB of bindings on one line: parses cleanly. */
    size_t len = 1u << 20;
    char *text = malloc(len + 64);
    size_t at = (size_t)sprintf(text, "material A { global { ");
    while (at < len) at += (size_t)sprintf(text + at, "x = 1 + 2 * y; ");
    at += (size_t)sprintf(text + at, "} }");
    outcome ok = run(text, at, 0);
    CHECK_EQ_INT(ok.errors, 0);

    /* The same line with an error at its end: the whole line is printed. */
    at -= 3;
    at += (size_t)sprintf(text + at, "z = ; } }");
    outcome bad = run(text, at, 0);
    CHECK_EQ_INT(bad.errors, 1);

    /* One 1 MB identifier, and one 1 MB run of invalid bytes. */
    memset(text, 'a', len);
    outcome ident = run(text, len, 0);
    CHECK_EQ_INT(ident.errors, 1);
    memset(text, '#', len);
    outcome junk = run(text, len, 0);
    CHECK_EQ_INT(junk.errors, 1);
    free(text);
}

static void test_empty_and_nul(void)
{
    outcome empty = run("", 0, 0);
    CHECK_EQ_INT(empty.errors, 0);
    outcome blank = run_text(" \n\t\r\n// only a comment\n/* and another */");
    CHECK_EQ_INT(blank.errors, 0);

    size_t len = 1u << 20;
    char *nuls = calloc(len, 1);
    outcome o = run(nuls, len, 0);
    CHECK_EQ_INT(o.errors, 1); /* one run of invalid bytes */
    free(nuls);

    char mixed[] = "material A {\0} surface S = A;";
    outcome m = run(mixed, sizeof mixed - 1, 0);
    CHECK(m.errors >= 1);
}

int main(void)
{
    clock_t start = clock();
    test_every_byte();
    test_unterminated_at_end();
    test_deep_nesting();
    test_random_tokens();
    test_long_line();
    test_empty_and_nul();
    printf("test_hostile: %.2f s of processor time\n",
           (double)(clock() - start) / CLOCKS_PER_SEC);
    return test_summary("test_hostile");
}
