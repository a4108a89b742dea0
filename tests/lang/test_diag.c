/*
 * test_diag.c - diagnostics: the exact printed form (header, source line,
 * caret line), tabs and unprintable bytes, end-of-file spans, notes, caps and
 * the closing "not shown" line.
 */
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/lang.h"

/* Everything mtl_diags_print writes, as a malloc'd string. */
static char *printed(const mtl_diags *d, const mtl_sources *s)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&buf, &len);
    if (!out) return NULL;
    mtl_diags_print(d, s, out);
    fclose(out);
    return buf;
}

static void check_printed(const mtl_diags *d, const mtl_sources *s, const char *want, int line)
{
    char *got = printed(d, s);
    test_checks_run++;
    if (!got || strcmp(got, want) != 0) {
        test_checks_failed++;
        fprintf(stderr, "%s:%d: printed diagnostics differ\n--- got:\n%s--- want:\n%s---\n",
                __FILE__, line, got ? got : "(null)", want);
    }
    free(got);
}
#define CHECK_PRINTED(d, s, want) check_printed(d, s, want, __LINE__)

static mtl_span span(uint32_t source, uint32_t offset, uint32_t length)
{
    mtl_span sp = {source, offset, length};
    return sp;
}

static void test_basic_format(void)
{
    mtl_sources s = {0};
    mtl_diags d = {0};
    const char *text = "material A {\n    diffuse { x = 1; }\n}\n";
    mtl_sources_add(&s, "examples/a.mtl", text, strlen(text));
    uint32_t x = (uint32_t)(strstr(text, "x =") - text);
    mtl_diag *e = mtl_diag_report(&d, MTL_SEV_ERROR, span(0, x, 1), "unknown parameter '%s'", "x");
    CHECK(e != NULL);
    mtl_diag_report(&d, MTL_SEV_WARNING, span(0, x, 5), "odd %d", 42);
    mtl_diag_report(&d, MTL_SEV_NOTE, span(0, 0, 8), "material here");
    mtl_diag_report_nospan(&d, MTL_SEV_ERROR, "cannot read '%s': gone", "b.mtl");
    CHECK_EQ_INT(d.errors, 2);
    CHECK_EQ_INT(d.warnings, 1);
    CHECK_EQ_INT(d.count, 4);
    CHECK_PRINTED(&d, &s,
                  "examples/a.mtl:2:15: error: unknown parameter 'x'\n"
                  "    diffuse { x = 1; }\n"
                  "              ^\n"
                  "examples/a.mtl:2:15: warning: odd 42\n"
                  "    diffuse { x = 1; }\n"
                  "              ^~~~~\n"
                  "examples/a.mtl:1:1: note: material here\n"
                  "material A {\n"
                  "^~~~~~~~\n"
                  "mtl: error: cannot read 'b.mtl': gone\n");
    mtl_diags_free(&d);
    CHECK_EQ_INT(d.count, 0);
    CHECK_EQ_INT(d.errors, 0);
    CHECK_PRINTED(&d, &s, "");
    mtl_sources_free(&s);
}

static void test_caret_clipping(void)
{
    mtl_sources s = {0};
    mtl_diags d = {0};
    const char *text = "abc def\nxyz";
    mtl_sources_add(&s, "c.mtl", text, strlen(text));
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 4, 100), "long span"); /* past the line end */
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 2, 0), "empty span");
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 8, 3), "second line");
    CHECK_PRINTED(&d, &s,
                  "c.mtl:1:5: error: long span\n"
                  "abc def\n"
                  "    ^~~\n"
                  "c.mtl:1:3: error: empty span\n"
                  "abc def\n"
                  "  ^\n"
                  "c.mtl:2:1: error: second line\n"
                  "xyz\n"
                  "^~~\n");
    mtl_diags_free(&d);
    mtl_sources_free(&s);
}

/* A line longer than the window prints a window around the column, with the
 * caret still under the spanned text. */
static void test_long_line_window(void)
{
    mtl_sources s = {0};
    mtl_diags d = {0};
    char text[1001];
    for (int i = 0; i < 1000; i++) text[i] = (char)('a' + i % 26);
    text[1000] = 0;
    mtl_sources_add(&s, "w.mtl", text, 1000);
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 500, 3), "in the middle");
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 10, 2), "near the start");
    char *got = printed(&d, &s);
    CHECK(got != NULL);
    if (got) {
        /* header, "..." + 160 bytes from offset 440 + "...", caret at 3 + 60 + 1 */
        char want_line[200], want_caret[80];
        snprintf(want_line, sizeof want_line, "...%.160s...\n", text + 440);
        snprintf(want_caret, sizeof want_caret, "%*s^~~\n", 63, "");
        CHECK(strncmp(got, "w.mtl:1:501: error: in the middle\n", 34) == 0);
        const char *l2 = strchr(got, '\n') + 1;
        CHECK(strncmp(l2, want_line, strlen(want_line)) == 0);
        const char *l3 = strchr(l2, '\n') + 1;
        CHECK(strncmp(l3, want_caret, strlen(want_caret)) == 0);
        const char *l5 = strchr(strchr(l3, '\n') + 1, '\n') + 1;
        snprintf(want_line, sizeof want_line, "%.160s...\n", text);
        CHECK(strncmp(l5, want_line, strlen(want_line)) == 0);
        free(got);
    }
    mtl_diags_free(&d);
    mtl_sources_free(&s);
}

static void test_tabs_and_bytes(void)
{
    mtl_sources s = {0};
    mtl_diags d = {0};
    const char text[] = "\tx\x01y \xc3\xa9z\x7f\r\nnext";
    mtl_sources_add(&s, "t.mtl", text, sizeof text - 1);
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 1, 1), "at x");
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 7, 1), "at z");
    CHECK_PRINTED(&d, &s,
                  "t.mtl:1:2: error: at x\n"
                  " x?y ??z?\n"
                  " ^\n"
                  "t.mtl:1:8: error: at z\n"
                  " x?y ??z?\n"
                  "       ^\n");
    mtl_diags_free(&d);
    mtl_sources_free(&s);
}

static void test_eof_spans(void)
{
    mtl_sources s = {0};
    mtl_diags d = {0};
    mtl_sources_add(&s, "n.mtl", "ab\n", 3);   /* ends with a newline */
    mtl_sources_add(&s, "m.mtl", "ab", 2);     /* does not */
    mtl_sources_add(&s, "e.mtl", "", 0);       /* empty */
    mtl_sources_add(&s, "r.mtl", "x\r\n", 3);  /* CRLF */
    mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 3, 0), "eof");
    mtl_diag_report(&d, MTL_SEV_ERROR, span(1, 2, 0), "eof");
    mtl_diag_report(&d, MTL_SEV_ERROR, span(2, 0, 0), "eof");
    mtl_diag_report(&d, MTL_SEV_ERROR, span(3, 3, 0), "eof");
    CHECK_PRINTED(&d, &s,
                  "n.mtl:1:3: error: eof\n"
                  "ab\n"
                  "  ^\n"
                  "m.mtl:1:3: error: eof\n"
                  "ab\n"
                  "  ^\n"
                  "e.mtl:1:1: error: eof\n"
                  "\n"
                  "^\n"
                  "r.mtl:1:2: error: eof\n"
                  "x\n"
                  " ^\n");
    mtl_diags_free(&d);
    mtl_sources_free(&s);
}

static void test_notes(void)
{
    mtl_sources s = {0};
    mtl_diags d = {0};
    mtl_sources_add(&s, "one.mtl", "material A {}\n", 14);
    mtl_sources_add(&s, "two.mtl", "\n\nmaterial A {}\n", 16);
    mtl_diag *e = mtl_diag_report(&d, MTL_SEV_ERROR, span(1, 11, 1), "duplicate material 'A'");
    CHECK(e != NULL);
    mtl_diag_note_add(e, span(0, 9, 1), "first defined here");
    for (int i = 0; i < MTL_DIAG_NOTES_MAX + 2; i++) mtl_diag_note_add(e, span(0, 0, 1), "n%d", i);
    CHECK_EQ_INT(e->note_count, MTL_DIAG_NOTES_MAX);
    mtl_diag_note_add(NULL, span(0, 0, 1), "ignored");
    CHECK_PRINTED(&d, &s,
                  "two.mtl:3:10: error: duplicate material 'A'\n"
                  "material A {}\n"
                  "         ^\n"
                  "one.mtl:1:10: note: first defined here\n"
                  "material A {}\n"
                  "         ^\n"
                  "one.mtl:1:1: note: n0\n"
                  "material A {}\n"
                  "^\n"
                  "one.mtl:1:1: note: n1\n"
                  "material A {}\n"
                  "^\n"
                  "one.mtl:1:1: note: n2\n"
                  "material A {}\n"
                  "^\n");
    mtl_diags_free(&d);
    /* A span into an unknown source prints like a diagnostic without one. */
    mtl_diag_report(&d, MTL_SEV_WARNING, span(7, 0, 1), "where?");
    CHECK_PRINTED(&d, &s, "mtl: warning: where?\n");
    CHECK_PRINTED(&d, NULL, "mtl: warning: where?\n");
    mtl_diags_free(&d);
    mtl_sources_free(&s);
}

static void test_caps(void)
{
    mtl_sources s = {0};
    mtl_sources_add(&s, "k.mtl", "x", 1);
    mtl_diags d = {0};
    d.max_errors = 2;
    for (int i = 0; i < 5; i++) {
        mtl_diag *e = mtl_diag_report(&d, MTL_SEV_ERROR, span(0, 0, 1), "e%d", i);
        CHECK((e != NULL) == (i < 2));
    }
    mtl_diag_report(&d, MTL_SEV_WARNING, span(0, 0, 1), "w");
    CHECK_EQ_INT(d.errors, 5);
    CHECK_EQ_INT(d.warnings, 1);
    CHECK_EQ_INT(d.count, 3);
    CHECK_PRINTED(&d, &s,
                  "k.mtl:1:1: error: e0\nx\n^\n"
                  "k.mtl:1:1: error: e1\nx\n^\n"
                  "k.mtl:1:1: warning: w\nx\n^\n"
                  "3 more errors not shown\n");
    d.max_warnings = 1;
    mtl_diag_report(&d, MTL_SEV_WARNING, span(0, 0, 1), "w2");
    mtl_diag_report(&d, MTL_SEV_WARNING, span(0, 0, 1), "w3");
    char *got = printed(&d, &s);
    CHECK(got && strstr(got, "\n3 more errors and 2 more warnings not shown\n") != NULL);
    free(got);
    mtl_diags_free(&d);
    CHECK_EQ_INT(d.max_errors, 2); /* the caps stay */

    mtl_diags w = {0};
    w.max_warnings = 1;
    mtl_diag_report_nospan(&w, MTL_SEV_WARNING, "a");
    mtl_diag_report_nospan(&w, MTL_SEV_WARNING, "b");
    mtl_diag_report_nospan(&w, MTL_SEV_ERROR, "c");
    CHECK_PRINTED(&w, &s, "mtl: warning: a\nmtl: error: c\n1 more warning not shown\n");
    mtl_diags_free(&w);

    mtl_diags z = {0}; /* zero-filled: default caps 20 and 50 */
    for (int i = 0; i < 25; i++) mtl_diag_report_nospan(&z, MTL_SEV_ERROR, "e");
    for (int i = 0; i < 51; i++) mtl_diag_report_nospan(&z, MTL_SEV_WARNING, "w");
    CHECK_EQ_INT(z.count, MTL_DIAG_DEFAULT_MAX_ERRORS + MTL_DIAG_DEFAULT_MAX_WARNINGS);
    got = printed(&z, &s);
    CHECK(got && strstr(got, "\n5 more errors and 1 more warning not shown\n") != NULL);
    free(got);
    mtl_diags_free(&z);
    mtl_sources_free(&s);
    CHECK(mtl_diag_report(NULL, MTL_SEV_ERROR, span(0, 0, 0), "nowhere") == NULL);
}

static void test_long_message(void)
{
    mtl_diags d = {0};
    char longer[600];
    memset(longer, 'm', sizeof longer - 1);
    longer[sizeof longer - 1] = '\0';
    mtl_diag *e = mtl_diag_report_nospan(&d, MTL_SEV_ERROR, "%s", longer);
    CHECK(e != NULL);
    CHECK_EQ_INT(strlen(e->message), MTL_DIAG_MESSAGE_MAX - 1);
    CHECK_EQ_INT(e->has_span, 0);
    mtl_diags_free(&d);
}

int main(void)
{
    test_basic_format();
    test_caret_clipping();
    test_long_line_window();
    test_tabs_and_bytes();
    test_eof_spans();
    test_notes();
    test_caps();
    test_long_message();
    return test_summary("test_diag");
}
