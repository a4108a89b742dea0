/*
 * lex.c - the lexer: bytes of one source to tokens (lang/grammar.ebnf, the
 * "Lexical" part).
 *
 * Every problem is diagnosed here, once, and the lexer always moves forward:
 * a run of invalid bytes and an unterminated string come back as one
 * MTL_TOK_ERROR token (the parser recovers without a second message); a
 * number out of range comes back as the number 0; an unterminated block
 * comment ends the token stream.
 */
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mtl/lang.h"

/* Spellings and descriptions, one per token kind, from the one token list.
 * The kinds after MTL_TOK_STRING and before MTL_TOK_ERROR are the keywords
 * and punctuation, spelled as written; keyword and punctuation lookup scan
 * them, so a token added to the list is lexed without another table. */
static const char *const token_names[] = {
#define MTL_X_(k, s) s,
    MTL_TOKEN_LIST(MTL_X_)
#undef MTL_X_
};

/* Numbers whose spelling fits here are converted from a stack copy. */
#define LEX_NUMBER_BUFFER 128
/* At most this much of a bad number is quoted in its message. */
#define LEX_QUOTE_MAX 32

/* The spelling of a keyword or punctuation kind, or the description of the
 * others ("identifier", "end of file", ...); "?" for an invalid kind. */
const char *mtl_token_name(mtl_token_kind k)
{
    if ((unsigned)k >= (unsigned)MTL_TOK_COUNT) return "?";
    return token_names[k];
}

/* Start lexing source `source` of `s`, reporting to `d` (may be NULL). An
 * unknown source lexes as an empty text. */
void mtl_lex_init(mtl_lexer *lx, const mtl_sources *s, uint32_t source, mtl_diags *d)
{
    memset(lx, 0, sizeof *lx);
    lx->text = "";
    lx->source = source;
    lx->diags = d;
    if (s && source < s->count) {
        lx->text = s->items[source].text;
        lx->length = s->items[source].length;
    }
}

static int is_digit(int c) { return c >= '0' && c <= '9'; }
static int is_ident_start(int c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
static int is_ident_char(int c) { return is_ident_start(c) || is_digit(c); }
static int is_space(int c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

/* The byte at pos + ahead, or 0 past the end (the text may hold NULs too, so
 * callers compare positions with the length where it matters). */
static int peek(const mtl_lexer *lx, uint32_t ahead)
{
    uint32_t at = lx->pos + ahead;
    return at < lx->length ? (unsigned char)lx->text[at] : 0;
}

static mtl_span span_at(const mtl_lexer *lx, uint32_t offset, uint32_t length)
{
    mtl_span span = {lx->source, offset, length};
    return span;
}

static mtl_token make(const mtl_lexer *lx, mtl_token_kind kind, uint32_t start)
{
    mtl_token t = {kind, span_at(lx, start, lx->pos - start), 0.0};
    return t;
}

/* Skip a block comment whose "/ *" is at pos. Returns 0 when it is not closed
 * (diagnosed; the lexer is then at the end). */
static int skip_block_comment(mtl_lexer *lx)
{
    uint32_t start = lx->pos;
    lx->pos += 2;
    while (lx->pos + 1 < lx->length) {
        if (lx->text[lx->pos] == '*' && lx->text[lx->pos + 1] == '/') {
            lx->pos += 2;
            return 1;
        }
        lx->pos++;
    }
    lx->pos = lx->length;
    mtl_diag_report(lx->diags, MTL_SEV_ERROR, span_at(lx, start, 2), "unterminated comment");
    return 0;
}

/* Skip white space and comments. Returns 0 when an unterminated comment ended
 * the text. */
static int skip_blank(mtl_lexer *lx)
{
    while (lx->pos < lx->length) {
        int c = peek(lx, 0);
        if (is_space(c)) {
            lx->pos++;
        } else if (c == '/' && peek(lx, 1) == '/') {
            while (lx->pos < lx->length && lx->text[lx->pos] != '\n') lx->pos++;
        } else if (c == '/' && peek(lx, 1) == '*') {
            if (!skip_block_comment(lx)) return 0;
        } else {
            break;
        }
    }
    return 1;
}

/* The keyword kind spelled text[0..len), or MTL_TOK_IDENT. */
static mtl_token_kind keyword(const char *text, uint32_t len)
{
    for (int k = MTL_TOK_STRING + 1; k < MTL_TOK_ERROR; k++)
        if (token_names[k][0] == text[0] && strncmp(token_names[k], text, len) == 0 &&
            token_names[k][len] == '\0')
            return (mtl_token_kind)k;
    return MTL_TOK_IDENT;
}

static mtl_token lex_ident(mtl_lexer *lx)
{
    uint32_t start = lx->pos;
    while (lx->pos < lx->length && is_ident_char(peek(lx, 0))) lx->pos++;
    return make(lx, keyword(lx->text + start, lx->pos - start), start);
}

/* A copy of the spelling for messages, cut with "..." when long. */
static void quote(char *buf, size_t cap, const char *text, uint32_t len)
{
    if (len > LEX_QUOTE_MAX) snprintf(buf, cap, "%.*s...", LEX_QUOTE_MAX, text);
    else snprintf(buf, cap, "%.*s", (int)len, text);
}

/* strtod of text[0..len), which the lexer has checked to be a number in the
 * grammar's form, read in the "C" notation whatever the process locale. */
static double convert(const char *text, uint32_t len, int *ok)
{
    char stack[LEX_NUMBER_BUFFER];
    char *copy = len < sizeof stack ? stack : malloc((size_t)len + 1);
    *ok = 0;
    if (!copy) return 0.0;
    memcpy(copy, text, len);
    copy[len] = '\0';
    const char *point = localeconv()->decimal_point;
    char *dot = memchr(copy, '.', len);
    if (dot && point && point[0] && point[1] == '\0') *dot = point[0];
    char *end = NULL;
    double value = strtod(copy, &end);
    *ok = end == copy + len && isfinite(value);
    if (copy != stack) free(copy);
    return value;
}

/* NUMBER = digit {digit} ["." {digit}] [exponent] | "." digit {digit} [exponent];
 * exponent = ("e" | "E") ["+" | "-"] digit {digit}. */
static mtl_token lex_number(mtl_lexer *lx)
{
    uint32_t start = lx->pos;
    while (is_digit(peek(lx, 0))) lx->pos++;
    if (peek(lx, 0) == '.') {
        lx->pos++;
        while (is_digit(peek(lx, 0))) lx->pos++;
    }
    int e = peek(lx, 0), sign = peek(lx, 1);
    uint32_t digits_at = (sign == '+' || sign == '-') ? 2 : 1;
    if ((e == 'e' || e == 'E') && is_digit(peek(lx, digits_at))) {
        lx->pos += digits_at;
        while (is_digit(peek(lx, 0))) lx->pos++;
    }
    mtl_token t = make(lx, MTL_TOK_NUMBER, start);
    int ok;
    t.number = convert(lx->text + start, t.span.length, &ok);
    if (!ok) {
        char shown[LEX_QUOTE_MAX + 4];
        quote(shown, sizeof shown, lx->text + start, t.span.length);
        mtl_diag_report(lx->diags, MTL_SEV_ERROR, t.span, "number '%s' is out of range", shown);
        t.number = 0.0;
    }
    return t;
}

/* Diagnose the escape "\c" at pos unless it is one of \" \\ \n \t. */
static void check_escape(mtl_lexer *lx)
{
    int c = peek(lx, 1);
    if (c == '"' || c == '\\' || c == 'n' || c == 't') return;
    mtl_span span = span_at(lx, lx->pos, 2);
    if (c >= 0x20 && c < 0x7f)
        mtl_diag_report(lx->diags, MTL_SEV_ERROR, span, "invalid escape '\\%c' in string", c);
    else
        mtl_diag_report(lx->diags, MTL_SEV_ERROR, span,
                        "invalid escape in string: '\\' followed by byte 0x%02x", c);
}

/* Where the string whose opening quote is at `start` ends: just after its
 * closing quote (*closed = 1), or at the end of its line (*closed = 0). */
static uint32_t string_end(const mtl_lexer *lx, uint32_t start, int *closed)
{
    uint32_t at = start + 1;
    *closed = 0;
    while (at < lx->length && lx->text[at] != '\n') {
        char c = lx->text[at];
        if (c == '"') {
            *closed = 1;
            return at + 1;
        }
        if (c == '\\' && at + 1 < lx->length && lx->text[at + 1] != '\n') at++;
        at++;
    }
    return at;
}

/* STRING = '"' { any byte but '"', '\', newline | '\' ( '"' | '\' | "n" | "t" ) } '"'.
 * Unterminated on its line: diagnosed at the opening quote, and returned as
 * MTL_TOK_ERROR up to the end of the line. */
static mtl_token lex_string(mtl_lexer *lx)
{
    uint32_t start = lx->pos;
    int closed;
    uint32_t end = string_end(lx, start, &closed);
    if (!closed) {
        mtl_diag_report(lx->diags, MTL_SEV_ERROR, span_at(lx, start, 1),
                        "unterminated string literal");
        lx->pos = end;
        mtl_token t = make(lx, MTL_TOK_ERROR, start);
        if (t.span.length > 1 && lx->text[end - 1] == '\r') t.span.length--;
        return t;
    }
    for (lx->pos = start + 1; lx->pos < end - 1; lx->pos++) {
        if (lx->text[lx->pos] != '\\') continue;
        check_escape(lx);
        lx->pos++; /* the escaped byte */
    }
    lx->pos = end;
    return make(lx, MTL_TOK_STRING, start);
}

/* The kind of a one-byte punctuation token, or MTL_TOK_ERROR. */
static mtl_token_kind punctuation(int c)
{
    if (c <= ' ' || c >= 0x7f || is_ident_start(c) || is_digit(c)) return MTL_TOK_ERROR;
    for (int k = MTL_TOK_STRING + 1; k < MTL_TOK_ERROR; k++)
        if ((unsigned char)token_names[k][0] == c && token_names[k][1] == '\0')
            return (mtl_token_kind)k;
    return MTL_TOK_ERROR;
}

/* 1 when a token, white space or a comment can start at pos. */
static int starts_something(const mtl_lexer *lx)
{
    int c = peek(lx, 0);
    return is_space(c) || is_ident_start(c) || is_digit(c) || c == '"' ||
           (c == '.' && is_digit(peek(lx, 1))) || punctuation(c) != MTL_TOK_ERROR;
}

/* A run of bytes that start nothing: one diagnostic, one MTL_TOK_ERROR. */
static mtl_token lex_invalid(mtl_lexer *lx)
{
    uint32_t start = lx->pos;
    int c = peek(lx, 0);
    do lx->pos++;
    while (lx->pos < lx->length && !starts_something(lx));
    mtl_token t = make(lx, MTL_TOK_ERROR, start);
    if (c > 0x20 && c < 0x7f && c != '\'' && c != '\\')
        mtl_diag_report(lx->diags, MTL_SEV_ERROR, t.span, "invalid character '%c'", c);
    else
        mtl_diag_report(lx->diags, MTL_SEV_ERROR, t.span, "invalid character '\\x%02x'", c);
    return t;
}

/* The next token of `lx`; MTL_TOK_EOF (with an empty span at the end) once
 * the text is used up, and on every call after that. */
mtl_token mtl_lex_next(mtl_lexer *lx)
{
    if (!skip_blank(lx) || lx->pos >= lx->length) {
        lx->pos = lx->length;
        return make(lx, MTL_TOK_EOF, lx->length);
    }
    int c = peek(lx, 0);
    if (is_ident_start(c)) return lex_ident(lx);
    if (is_digit(c) || (c == '.' && is_digit(peek(lx, 1)))) return lex_number(lx);
    if (c == '"') return lex_string(lx);
    mtl_token_kind kind = punctuation(c);
    if (kind == MTL_TOK_ERROR) return lex_invalid(lx);
    uint32_t start = lx->pos++;
    return make(lx, kind, start);
}
