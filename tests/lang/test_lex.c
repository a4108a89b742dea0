/*
 * test_lex.c - the lexer: every token kind, numbers, strings and escapes,
 * comments, spans and positions, and each lexical error with its message.
 */
#include <locale.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/lang.h"

#define MAX_TOKENS 64

/* The tokens of `text`, up to and including EOF, with the diagnostics. */
typedef struct lexed {
    mtl_sources sources;
    mtl_diags diags;
    mtl_token tokens[MAX_TOKENS];
    int count;
} lexed;

static void lex_all(lexed *out, const char *text, size_t len)
{
    memset(out, 0, sizeof *out);
    mtl_sources_add(&out->sources, "lex.mtl", text, len);
    mtl_lexer lx;
    mtl_lex_init(&lx, &out->sources, 0, &out->diags);
    do {
        out->tokens[out->count] = mtl_lex_next(&lx);
    } while (out->tokens[out->count++].kind != MTL_TOK_EOF && out->count < MAX_TOKENS);
}

static void lex_text(lexed *out, const char *text) { lex_all(out, text, strlen(text)); }

static void done(lexed *l)
{
    mtl_diags_free(&l->diags);
    mtl_sources_free(&l->sources);
}

/* The spelling of token i. */
static int spelled(const lexed *l, int i, const char *want)
{
    const mtl_token *t = &l->tokens[i];
    return strlen(want) == t->span.length &&
           memcmp(l->sources.items[0].text + t->span.offset, want, t->span.length) == 0;
}

static void test_token_names(void)
{
    CHECK_STR(mtl_token_name(MTL_TOK_EOF), "end of file");
    CHECK_STR(mtl_token_name(MTL_TOK_IDENT), "identifier");
    CHECK_STR(mtl_token_name(MTL_TOK_KW_MATERIAL), "material");
    CHECK_STR(mtl_token_name(MTL_TOK_LBRACE), "{");
    CHECK_STR(mtl_token_name(MTL_TOK_SLASH), "/");
    CHECK_STR(mtl_token_name(MTL_TOK_ERROR), "invalid token");
    CHECK_STR(mtl_token_name(MTL_TOK_COUNT), "?");
    CHECK_STR(mtl_token_name((mtl_token_kind)-1), "?");
}

/* Each keyword and punctuation kind lexes back from its own spelling. */
static void test_every_spelling(void)
{
    for (int k = MTL_TOK_KW_IMPORT; k < MTL_TOK_ERROR; k++) {
        lexed l;
        lex_text(&l, mtl_token_name((mtl_token_kind)k));
        CHECK_MSG(l.count == 2 && (int)l.tokens[0].kind == k && l.tokens[1].kind == MTL_TOK_EOF,
                  "kind %d ('%s') lexed as %d", k, mtl_token_name((mtl_token_kind)k),
                  (int)l.tokens[0].kind);
        CHECK_EQ_INT(l.diags.errors, 0);
        done(&l);
    }
}

static void test_every_kind_in_context(void)
{
    lexed l;
    lex_text(&l, "import material surface param float color enum over mask layers "
                 "{}()[],;:=+-*/. name 12 \"s\"");
    static const mtl_token_kind want[] = {
        MTL_TOK_KW_IMPORT, MTL_TOK_KW_MATERIAL, MTL_TOK_KW_SURFACE, MTL_TOK_KW_PARAM,
        MTL_TOK_KW_FLOAT,  MTL_TOK_KW_COLOR,    MTL_TOK_KW_ENUM,    MTL_TOK_KW_OVER,
        MTL_TOK_KW_MASK,   MTL_TOK_KW_LAYERS,   MTL_TOK_LBRACE,     MTL_TOK_RBRACE,
        MTL_TOK_LPAREN,    MTL_TOK_RPAREN,      MTL_TOK_LBRACKET,   MTL_TOK_RBRACKET,
        MTL_TOK_COMMA,     MTL_TOK_SEMI,        MTL_TOK_COLON,      MTL_TOK_ASSIGN,
        MTL_TOK_PLUS,      MTL_TOK_MINUS,       MTL_TOK_STAR,       MTL_TOK_SLASH,
        MTL_TOK_DOT,       MTL_TOK_IDENT,     MTL_TOK_NUMBER,      MTL_TOK_STRING,     MTL_TOK_EOF,
    };
    int n = (int)(sizeof want / sizeof want[0]);
    CHECK_EQ_INT(l.count, n);
    for (int i = 0; i < n && i < l.count; i++)
        CHECK_MSG(l.tokens[i].kind == want[i], "token %d: kind %d, want %d", i,
                  (int)l.tokens[i].kind, (int)want[i]);
    CHECK_EQ_INT(l.diags.errors, 0);
    done(&l);
}

static void test_identifiers(void)
{
    lexed l;
    lex_text(&l, "_a1 Material importx global x_ Z9 a-b");
    CHECK_EQ_INT(l.count, 10);
    for (int i = 0; i < 7; i++) CHECK_EQ_INT(l.tokens[i].kind, MTL_TOK_IDENT);
    CHECK(spelled(&l, 0, "_a1"));
    CHECK(spelled(&l, 1, "Material")); /* keywords are case-sensitive */
    CHECK(spelled(&l, 2, "importx"));
    CHECK_EQ_INT(l.tokens[7].kind, MTL_TOK_MINUS);
    CHECK(spelled(&l, 8, "b"));
    done(&l);

    /* Identifiers may be of any length. */
    size_t len = 100000;
    char *id = malloc(len + 1);
    memset(id, 'q', len);
    id[len] = '\0';
    lex_all(&l, id, len);
    CHECK_EQ_INT(l.count, 2);
    CHECK_EQ_INT(l.tokens[0].kind, MTL_TOK_IDENT);
    CHECK_EQ_INT(l.tokens[0].span.length, len);
    done(&l);
    free(id);
}

static void test_numbers(void)
{
    lexed l;
    lex_text(&l, "1 1.5 .5 1e-3 2E+2 1. 0.25e1 007 3e2 1e 1.5.5 4x");
    static const double want[] = {1, 1.5, 0.5, 1e-3, 200, 1, 2.5, 7, 300, 1};
    for (int i = 0; i < 10; i++) {
        CHECK_EQ_INT(l.tokens[i].kind, MTL_TOK_NUMBER);
        CHECK_NEAR(l.tokens[i].number, want[i], 1e-15);
    }
    CHECK(spelled(&l, 3, "1e-3"));
    CHECK(spelled(&l, 4, "2E+2"));
    CHECK(spelled(&l, 5, "1."));
    CHECK(spelled(&l, 9, "1"));
    CHECK_EQ_INT(l.tokens[10].kind, MTL_TOK_IDENT); /* the 'e' of "1e" */
    CHECK(spelled(&l, 11, "1.5"));
    CHECK(spelled(&l, 12, ".5"));
    CHECK(spelled(&l, 13, "4"));
    CHECK(spelled(&l, 14, "x"));
    CHECK_EQ_INT(l.diags.errors, 0);
    done(&l);

    /* Tiny values underflow to zero (finite, no error); long fractions are fine. */
    char tiny[400] = "0.";
    memset(tiny + 2, '0', 350);
    strcpy(tiny + 352, "1");
    lex_text(&l, tiny);
    CHECK_EQ_INT(l.tokens[0].kind, MTL_TOK_NUMBER);
    CHECK_EQ_INT(l.tokens[0].span.length, 353);
    CHECK(l.tokens[0].number >= 0 && l.tokens[0].number < 1e-300);
    CHECK_EQ_INT(l.diags.errors, 0);
    done(&l);
}

static void test_numbers_any_locale(void)
{
    /* The notation is the "C" one whatever the process locale. */
    const char *names[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8"};
    int switched = 0;
    for (int i = 0; i < 4 && !switched; i++) switched = setlocale(LC_NUMERIC, names[i]) != NULL;
    lexed l;
    lex_text(&l, "1.25 2.5e-1");
    CHECK_NEAR(l.tokens[0].number, 1.25, 0);
    CHECK_NEAR(l.tokens[1].number, 0.25, 0);
    CHECK_EQ_INT(l.diags.errors, 0);
    done(&l);
    setlocale(LC_NUMERIC, "C");
}

static void test_strings(void)
{
    lexed l;
    lex_text(&l, "\"plain\" \"a\\\"b\\\\c\\nd\\te\" \"\" \"with // and /* inside\"");
    CHECK_EQ_INT(l.count, 5);
    for (int i = 0; i < 4; i++) CHECK_EQ_INT(l.tokens[i].kind, MTL_TOK_STRING);
    CHECK(spelled(&l, 0, "\"plain\""));
    CHECK(spelled(&l, 1, "\"a\\\"b\\\\c\\nd\\te\""));
    CHECK(spelled(&l, 2, "\"\""));
    CHECK(spelled(&l, 3, "\"with // and /* inside\""));
    CHECK_EQ_INT(l.diags.errors, 0);
    done(&l);
}

static void test_comments_and_blanks(void)
{
    lexed l;
    lex_text(&l, "// first\na /* one */ b /* multi\nline */c//end\n\t\r\n d // no newline");
    CHECK_EQ_INT(l.count, 5);
    CHECK(spelled(&l, 0, "a"));
    CHECK(spelled(&l, 1, "b"));
    CHECK(spelled(&l, 2, "c"));
    CHECK(spelled(&l, 3, "d"));
    CHECK_EQ_INT(l.tokens[4].kind, MTL_TOK_EOF);
    CHECK_EQ_INT(l.diags.errors, 0);
    done(&l);

    lex_text(&l, "a/b/**/c /* /* not nested */ d");
    CHECK_EQ_INT(l.count, 6);
    CHECK_EQ_INT(l.tokens[1].kind, MTL_TOK_SLASH);
    CHECK(spelled(&l, 3, "c"));
    CHECK(spelled(&l, 4, "d"));
    done(&l);

    lex_text(&l, "");
    CHECK_EQ_INT(l.count, 1);
    CHECK_EQ_INT(l.tokens[0].kind, MTL_TOK_EOF);
    done(&l);
}

static void test_spans_and_positions(void)
{
    lexed l;
    const char *text = "material  Ab {\r\n\tx = 1.5;\n}";
    lex_text(&l, text);
    CHECK_EQ_INT(l.count, 9);
    CHECK_EQ_INT(l.tokens[0].span.offset, 0);
    CHECK_EQ_INT(l.tokens[0].span.length, 8);
    CHECK_EQ_INT(l.tokens[1].span.offset, 10);
    CHECK_EQ_INT(l.tokens[1].span.length, 2);
    CHECK_EQ_INT(l.tokens[5].span.offset, 21);
    CHECK_EQ_INT(l.tokens[5].span.length, 3);
    uint32_t line, col;
    mtl_sources_position(&l.sources, 0, l.tokens[3].span.offset, &line, &col); /* x */
    CHECK_EQ_INT(line, 2);
    CHECK_EQ_INT(col, 2);
    mtl_sources_position(&l.sources, 0, l.tokens[7].span.offset, &line, &col); /* } */
    CHECK_EQ_INT(line, 3);
    CHECK_EQ_INT(col, 1);
    const mtl_token *eof = &l.tokens[8];
    CHECK_EQ_INT(eof->kind, MTL_TOK_EOF);
    CHECK_EQ_INT(eof->span.offset, strlen(text));
    CHECK_EQ_INT(eof->span.length, 0);
    for (int i = 0; i < l.count; i++) CHECK_EQ_INT(l.tokens[i].span.source, 0);
    done(&l);

    /* After the end, the lexer keeps returning EOF. */
    mtl_sources s = {0};
    mtl_sources_add(&s, "e", "x", 1);
    mtl_lexer lx;
    mtl_lex_init(&lx, &s, 0, NULL);
    CHECK_EQ_INT(mtl_lex_next(&lx).kind, MTL_TOK_IDENT);
    for (int i = 0; i < 3; i++) CHECK_EQ_INT(mtl_lex_next(&lx).kind, MTL_TOK_EOF);
    mtl_lex_init(&lx, &s, 5, NULL); /* unknown source: empty */
    CHECK_EQ_INT(mtl_lex_next(&lx).kind, MTL_TOK_EOF);
    mtl_sources_free(&s);
}

/* One error with `message` at [offset, offset + length). */
static void check_one_error(const lexed *l, const char *message, uint32_t offset, uint32_t length)
{
    CHECK_EQ_INT(l->diags.errors, 1);
    if (l->diags.count < 1) return;
    const mtl_diag *d = &l->diags.items[0];
    CHECK_STR(d->message, message);
    CHECK_EQ_INT(d->severity, MTL_SEV_ERROR);
    CHECK_EQ_INT(d->span.offset, offset);
    CHECK_EQ_INT(d->span.length, length);
}

static void test_unterminated(void)
{
    lexed l;
    lex_text(&l, "x \"abc\ny");
    check_one_error(&l, "unterminated string literal", 2, 1);
    CHECK_EQ_INT(l.count, 4);
    CHECK_EQ_INT(l.tokens[1].kind, MTL_TOK_ERROR);
    CHECK_EQ_INT(l.tokens[1].span.length, 4); /* to the end of the line */
    CHECK(spelled(&l, 2, "y"));
    done(&l);

    lex_text(&l, "\"abc\\");
    check_one_error(&l, "unterminated string literal", 0, 1);
    CHECK_EQ_INT(l.tokens[0].kind, MTL_TOK_ERROR);
    CHECK_EQ_INT(l.tokens[1].kind, MTL_TOK_EOF);
    done(&l);

    lex_text(&l, "\"ab\\q\r\n");
    check_one_error(&l, "unterminated string literal", 0, 1); /* no escape error as well */
    CHECK_EQ_INT(l.tokens[0].span.length, 5);
    done(&l);

    lex_text(&l, "a /* b\n c");
    check_one_error(&l, "unterminated comment", 2, 2);
    CHECK_EQ_INT(l.count, 2); /* the token stream ends */
    CHECK_EQ_INT(l.tokens[1].kind, MTL_TOK_EOF);
    done(&l);

    lex_text(&l, "/*/");
    check_one_error(&l, "unterminated comment", 0, 2);
    done(&l);
}

static void test_invalid_characters(void)
{
    lexed l;
    lex_all(&l, "a \x01\x02\x03 b", 7);
    check_one_error(&l, "invalid character '\\x01'", 2, 3);
    CHECK_EQ_INT(l.count, 4);
    CHECK_EQ_INT(l.tokens[1].kind, MTL_TOK_ERROR);
    CHECK(spelled(&l, 2, "b"));
    done(&l);

    lex_text(&l, "x @ y");
    check_one_error(&l, "invalid character '@'", 2, 1);
    done(&l);

    lex_text(&l, "x = 1 \xc3\xa9;"); /* UTF-8: one run */
    check_one_error(&l, "invalid character '\\xc3'", 6, 2);
    CHECK_EQ_INT(l.tokens[4].kind, MTL_TOK_SEMI);
    done(&l);

    lex_text(&l, "a.b uv.5 .x"); /* a dot before a digit starts a number */
    CHECK_EQ_INT(l.diags.errors, 0);
    CHECK_EQ_INT(l.count, 8);
    CHECK_EQ_INT(l.tokens[1].kind, MTL_TOK_DOT);
    CHECK_EQ_INT(l.tokens[4].kind, MTL_TOK_NUMBER);
    CHECK_EQ_INT(l.tokens[5].kind, MTL_TOK_DOT);
    CHECK(spelled(&l, 6, "x"));
    done(&l);

    lex_text(&l, "#$%.5");
    check_one_error(&l, "invalid character '#'", 0, 3);
    CHECK_EQ_INT(l.tokens[1].kind, MTL_TOK_NUMBER);
    done(&l);

    lex_all(&l, "\0\0\0", 3);
    check_one_error(&l, "invalid character '\\x00'", 0, 3);
    done(&l);

    lex_text(&l, "@ @");
    CHECK_EQ_INT(l.diags.errors, 2); /* separate runs */
    done(&l);

    lex_text(&l, "'\\");
    check_one_error(&l, "invalid character '\\x27'", 0, 2);
    done(&l);
}

static void test_number_errors(void)
{
    lexed l;
    lex_text(&l, "x = 1e999;");
    check_one_error(&l, "number '1e999' is out of range", 4, 5);
    CHECK_EQ_INT(l.tokens[2].kind, MTL_TOK_NUMBER);
    CHECK_NEAR(l.tokens[2].number, 0, 0);
    CHECK_EQ_INT(l.tokens[3].kind, MTL_TOK_SEMI);
    done(&l);

    char big[420];
    memset(big, '9', 400);
    big[400] = '\0';
    lex_text(&l, big);
    check_one_error(&l, "number '99999999999999999999999999999999...' is out of range", 0, 400);
    CHECK_EQ_INT(l.count, 2);
    done(&l);

    lex_text(&l, "1.7976931348623157e308 1.8e308");
    check_one_error(&l, "number '1.8e308' is out of range", 23, 7);
    CHECK(l.tokens[0].number > 1.79e308);
    done(&l);
}

static void test_escape_errors(void)
{
    lexed l;
    lex_text(&l, "\"a\\qb\"");
    check_one_error(&l, "invalid escape '\\q' in string", 2, 2);
    CHECK_EQ_INT(l.tokens[0].kind, MTL_TOK_STRING);
    CHECK_EQ_INT(l.tokens[0].span.length, 6);
    done(&l);

    lex_all(&l, "\"\\\x01\"", 4);
    check_one_error(&l, "invalid escape in string: '\\' followed by byte 0x01", 1, 2);
    done(&l);

    lex_text(&l, "\"\\x\\y\"");
    CHECK_EQ_INT(l.diags.errors, 2);
    done(&l);
}

int main(void)
{
    test_token_names();
    test_every_spelling();
    test_every_kind_in_context();
    test_identifiers();
    test_numbers();
    test_numbers_any_locale();
    test_strings();
    test_comments_and_blanks();
    test_spans_and_positions();
    test_unterminated();
    test_invalid_characters();
    test_number_errors();
    test_escape_errors();
    return test_summary("test_lex");
}
