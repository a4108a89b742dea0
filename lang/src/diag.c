/*
 * diag.c - diagnostics: collected as data during a compile, printed once by
 * the caller in the form
 *
 *   path:line:col: error: message
 *   <the source line>
 *   <col - 1 spaces>^~~~
 *
 * Errors and warnings past their caps are counted but not stored; printing
 * ends with a line that says how many were not shown.
 */
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "mtl/lang.h"

#define DIAG_DEFAULT_MAX_ERRORS ((uint32_t)MTL_DIAG_DEFAULT_MAX_ERRORS)
#define DIAG_DEFAULT_MAX_WARNINGS ((uint32_t)MTL_DIAG_DEFAULT_MAX_WARNINGS)

static uint32_t max_errors(const mtl_diags *d)
{
    return d->max_errors ? d->max_errors : DIAG_DEFAULT_MAX_ERRORS;
}

static uint32_t max_warnings(const mtl_diags *d)
{
    return d->max_warnings ? d->max_warnings : DIAG_DEFAULT_MAX_WARNINGS;
}

/* Count a diagnostic of severity `sev`; 1 when it is within its cap (notes
 * that stand alone are kept while the store is smaller than both caps). */
static int admit(mtl_diags *d, mtl_severity sev)
{
    if (sev == MTL_SEV_ERROR) return ++d->errors <= max_errors(d);
    if (sev == MTL_SEV_WARNING) return ++d->warnings <= max_warnings(d);
    return d->count < max_errors(d) + max_warnings(d);
}

/* A fresh, zeroed slot at the end of d->items, or NULL. */
static mtl_diag *push(mtl_diags *d)
{
    if (d->count == d->capacity) {
        if (d->capacity > UINT32_MAX / 2) return NULL;
        uint32_t capacity = d->capacity ? d->capacity * 2 : 16;
        mtl_diag *items = realloc(d->items, sizeof(mtl_diag) * capacity);
        if (!items) return NULL;
        d->items = items;
        d->capacity = capacity;
    }
    mtl_diag *diag = &d->items[d->count++];
    memset(diag, 0, sizeof *diag);
    return diag;
}

static mtl_diag *report(mtl_diags *d, mtl_severity sev, const mtl_span *span, const char *fmt,
                        va_list ap)
{
    if (!d || !admit(d, sev)) return NULL;
    mtl_diag *diag = push(d);
    if (!diag) {
        d->out_of_memory = 1;
        return NULL;
    }
    diag->severity = sev;
    if (span) diag->span = *span;
    diag->has_span = span != NULL;
    if (fmt) vsnprintf(diag->message, sizeof diag->message, fmt, ap);
    return diag;
}

/* Report a diagnostic of severity `sev` at `span` with a printf-style message
 * (cut at MTL_DIAG_MESSAGE_MAX - 1 bytes). Returns the stored diagnostic, or
 * NULL when it is past its cap or memory ran out; it is counted either way.
 * `d` may be NULL (nothing happens). */
mtl_diag *mtl_diag_report(mtl_diags *d, mtl_severity sev, mtl_span span, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mtl_diag *diag = report(d, sev, &span, fmt, ap);
    va_end(ap);
    return diag;
}

/* As mtl_diag_report, for a diagnostic about no text (printed "mtl: ..."). */
mtl_diag *mtl_diag_report_nospan(mtl_diags *d, mtl_severity sev, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mtl_diag *diag = report(d, sev, NULL, fmt, ap);
    va_end(ap);
    return diag;
}

/* Add a note at `span` to `diag`; nothing happens when diag is NULL or already
 * has MTL_DIAG_NOTES_MAX notes. */
void mtl_diag_note_add(mtl_diag *diag, mtl_span span, const char *fmt, ...)
{
    if (!diag || diag->note_count >= MTL_DIAG_NOTES_MAX) return;
    mtl_diag_note *note = &diag->notes[diag->note_count++];
    note->span = span;
    va_list ap;
    va_start(ap, fmt);
    if (fmt) vsnprintf(note->message, sizeof note->message, fmt, ap);
    else note->message[0] = '\0';
    va_end(ap);
}

static const char *severity_word(mtl_severity sev)
{
    switch (sev) {
    case MTL_SEV_ERROR: return "error";
    case MTL_SEV_WARNING: return "warning";
    default: return "note";
    }
}

/* Length of the line that starts at `start` of `src`, without its '\n' and
 * the '\r' of a "\r\n". */
static uint32_t line_length(const mtl_source *src, uint32_t start)
{
    uint32_t end = start;
    while (end < src->length && src->text[end] != '\n') end++;
    if (end < src->length && end > start && src->text[end - 1] == '\r') end--;
    return end - start;
}

/* The source line, each byte as one character (so the caret lines up). */
static void print_line(const char *text, uint32_t length, FILE *out)
{
    for (uint32_t i = 0; i < length; i++) {
        unsigned char c = (unsigned char)text[i];
        if (c == '\t') c = ' ';
        else if (c < 0x20 || c >= 0x7f) c = '?';
        fputc(c, out);
    }
    fputc('\n', out);
}

/* The caret under column `column` and tildes along the rest of the span on
 * this line. */
static void print_caret(uint32_t column, uint32_t span_length, uint32_t rest, FILE *out)
{
    for (uint32_t i = 1; i < column; i++) fputc(' ', out);
    fputc('^', out);
    uint32_t marked = span_length < rest ? span_length : rest;
    for (uint32_t i = 1; i < marked; i++) fputc('~', out);
    fputc('\n', out);
}

/* Widest piece of a source line printed under a diagnostic; longer lines
 * (minified or generated text, a megabyte on one line) show a window around
 * the column, marked with "..." at the cut ends. */
#define DIAG_LINE_WINDOW 160u
/* How much of the window lies before the column. */
#define DIAG_LINE_LEAD 60u

static void print_windowed(const char *line, uint32_t length, uint32_t column,
                           uint32_t span_length, FILE *out)
{
    uint32_t col0 = column - 1 < length ? column - 1 : length;
    uint32_t start = col0 > DIAG_LINE_LEAD ? col0 - DIAG_LINE_LEAD : 0;
    uint32_t width = length - start < DIAG_LINE_WINDOW ? length - start : DIAG_LINE_WINDOW;
    uint32_t lead = start ? 3 : 0;
    if (start) fputs("...", out);
    for (uint32_t i = 0; i < width; i++) {
        unsigned char c = (unsigned char)line[start + i];
        fputc(c == '\t' ? ' ' : (c < 0x20 || c >= 0x7f) ? '?' : c, out);
    }
    fputs(start + width < length ? "...\n" : "\n", out);
    uint32_t rest = col0 < start + width ? start + width - col0 : 0;
    print_caret(col0 - start + lead + 1, span_length, rest, out);
}

/* One diagnostic or note: the header line, and for a span the source line and
 * its caret line. */
static void print_one(const mtl_sources *s, int has_span, mtl_span span, mtl_severity sev,
                      const char *message, FILE *out)
{
    if (!has_span || !s || span.source >= s->count) {
        fprintf(out, "mtl: %s: %s\n", severity_word(sev), message);
        return;
    }
    const mtl_source *src = &s->items[span.source];
    uint32_t line, column;
    mtl_sources_position(s, span.source, span.offset, &line, &column);
    fprintf(out, "%s:%u:%u: %s: %s\n", src->path, line, column, severity_word(sev), message);
    uint32_t start = src->line_starts[line - 1];
    uint32_t length = line_length(src, start);
    if (length > DIAG_LINE_WINDOW) {
        print_windowed(src->text + start, length, column, span.length, out);
        return;
    }
    print_line(src->text + start, length, out);
    uint32_t rest = column - 1 < length ? length - (column - 1) : 0;
    print_caret(column, span.length, rest, out);
}

static void print_plural(uint32_t n, const char *one, const char *many, FILE *out)
{
    fprintf(out, "%u more %s", n, n == 1 ? one : many);
}

/* The closing line about diagnostics that were counted but not stored. */
static void print_dropped(const mtl_diags *d, FILE *out)
{
    uint32_t stored_errors = 0, stored_warnings = 0;
    for (uint32_t i = 0; i < d->count; i++) {
        if (d->items[i].severity == MTL_SEV_ERROR) stored_errors++;
        if (d->items[i].severity == MTL_SEV_WARNING) stored_warnings++;
    }
    uint32_t errors = d->errors > stored_errors ? d->errors - stored_errors : 0;
    uint32_t warnings = d->warnings > stored_warnings ? d->warnings - stored_warnings : 0;
    if (!errors && !warnings) return;
    if (errors) print_plural(errors, "error", "errors", out);
    if (errors && warnings) fputs(" and ", out);
    if (warnings) print_plural(warnings, "warning", "warnings", out);
    fputs(" not shown\n", out);
}

/* Print every stored diagnostic of `d`, each followed by its notes, then the
 * count of those past the caps, to `out`. `s` gives the paths and lines. */
void mtl_diags_print(const mtl_diags *d, const mtl_sources *s, FILE *out)
{
    if (!d || !out) return;
    for (uint32_t i = 0; i < d->count; i++) {
        const mtl_diag *diag = &d->items[i];
        print_one(s, diag->has_span, diag->span, diag->severity, diag->message, out);
        for (uint32_t n = 0; n < diag->note_count && n < MTL_DIAG_NOTES_MAX; n++)
            print_one(s, 1, diag->notes[n].span, MTL_SEV_NOTE, diag->notes[n].message, out);
    }
    print_dropped(d, out);
}

/* Free the stored diagnostics of `d` and reset its counts; the caps stay. */
void mtl_diags_free(mtl_diags *d)
{
    if (!d) return;
    free(d->items);
    d->items = NULL;
    d->count = d->capacity = 0;
    d->errors = d->warnings = 0;
    d->out_of_memory = 0;
}
