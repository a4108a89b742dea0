/*
 * fuzz_parse.c - libFuzzer target for the lexer and the parser: any bytes
 * lex to a token stream that ends with EOF after at most one token per byte,
 * parse to a file (never NULL but for out of memory), and every error is
 * stored or counted; the diagnostics print. Never a crash or a hang.
 * Built with -Dfuzzers=true (clang); the normal build replays the corpus
 * (replay.c). Run: build-fuzz/tests/fuzz/fuzz_parse CORPUS -max_total_time=60
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "mtl/lang.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Lex the whole source: progress on every token, EOF at the end. */
static void lex_all(const mtl_sources *s, uint32_t id)
{
    mtl_diags d = {0};
    mtl_lexer lx;
    mtl_lex_init(&lx, s, id, &d);
    size_t tokens = 0;
    for (;;) {
        mtl_token t = mtl_lex_next(&lx);
        if (t.span.offset + t.span.length > s->items[id].length) abort();
        if (t.kind == MTL_TOK_NUMBER && t.number != t.number) abort();
        if (t.kind == MTL_TOK_EOF) break;
        if (++tokens > (size_t)s->items[id].length + 1) abort(); /* no progress */
    }
    mtl_diags_free(&d);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static FILE *sink;
    if (!sink) sink = fopen("/dev/null", "w");
    mtl_sources s = {0};
    mtl_diags d = {0};
    mtl_arena a = {0};
    int id = mtl_sources_add(&s, "fuzz.mtl", (const char *)data, size);
    if (id < 0) {
        if (size <= MTL_SOURCE_MAX_BYTES) abort(); /* only the size limit refuses */
        return 0;
    }
    lex_all(&s, (uint32_t)id);
    mtl_file *f = mtl_parse(&a, &s, (uint32_t)id, &d);
    if (!f && !d.out_of_memory && a.bytes < (1u << 30)) abort();
    if (d.count > d.errors + d.warnings) abort(); /* the counts cover what is stored */
    if (sink) mtl_diags_print(&d, &s, sink);
    mtl_arena_free(&a);
    mtl_diags_free(&d);
    mtl_sources_free(&s);
    return 0;
}
