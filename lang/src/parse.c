/*
 * parse.c - the parser: tokens of one source to the AST of mtl/lang.h.
 *
 * Recursive descent with one function per rule of lang/grammar.ebnf, the
 * rule written above it. The parser checks syntax only: lobe and parameter
 * names are plain identifiers here.
 *
 * Errors. A message says what was expected and what was found; an unclosed
 * bracket says what it was closing and on which line that began. After an
 * error the parser is "in panic" and says nothing more until it has
 * recovered: inside a block it skips to the next ';' (consumed) or '}' at the
 * block's own brace depth, at the top level to the next declaration keyword.
 * Tokens the lexer already diagnosed (MTL_TOK_ERROR) never get a second
 * message. Parsing stops once the errors pass the diagnostics' cap.
 *
 * Limits. Parentheses, unary minus and calls nest at most MTL_PARSE_MAX_DEPTH
 * deep, expression trees are at most MTL_PARSE_MAX_EXPR_HEIGHT high, and a
 * list holds at most MTL_PARSE_MAX_ITEMS items; nothing here recurses on
 * braces, so hostile input cannot exhaust the stack.
 *
 * Lists are gathered on one scratch stack (a growable array, freed at the
 * end of the parse) and copied to the arena when complete; a list begun
 * inside another is finished before the outer list grows again.
 */
#include <assert.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "mtl/lang.h"

#if defined(__GNUC__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

/* Names longer than this are cut in messages. */
#define QUOTE_MAX 40
/* Alignment of each list on the scratch stack. */
#define SCRATCH_ALIGN 16u

/* Every expression node is allocated with its height (1 for a leaf), which
 * bounds the depth of the tree. `expr` is the first member, so a pointer to
 * it is a pointer to the whole. */
typedef struct tall_expr {
    mtl_expr expr;
    uint32_t height;
} tall_expr;

typedef struct parser {
    mtl_arena *arena;
    const mtl_sources *sources;
    mtl_diags *diags;
    uint32_t source;
    mtl_lexer lexer;
    mtl_token tok;      /* the current token */
    mtl_token ahead;    /* the token after it, when has_ahead */
    int has_ahead;
    mtl_token prev;     /* the token consumed last */
    uint32_t braces;    /* '{' consumed minus '}' consumed */
    uint32_t depth;     /* nesting of the expression being parsed */
    int range_follows;  /* in a parameter default outside brackets: '[' starts the
                           range, not an index */
    int panic;          /* an error was reported and not yet recovered from */
    int stopped;        /* too many errors or out of memory: only EOF from now on */
    int out_of_memory;
    unsigned char *scratch;
    size_t scratch_used, scratch_cap;
} parser;

/* A list being gathered on the scratch stack. */
typedef struct item_list {
    size_t base;    /* scratch offset before the list (restored when it ends) */
    size_t mark;    /* scratch offset of the first item */
    size_t size;    /* bytes per item */
    uint32_t count;
    int full;       /* the item limit was reached and diagnosed */
} item_list;

/* One declaration of a file, or one item of a material's body, while the
 * list they are in is being gathered. */
enum { ITEM_NONE, ITEM_IMPORT, ITEM_MATERIAL, ITEM_SURFACE, ITEM_PARAM, ITEM_LOBE };

typedef struct decl_item {
    int kind;
    union {
        mtl_import import;
        mtl_material_decl material;
        mtl_surface_decl surface;
    } u;
} decl_item;

typedef struct body_item {
    int kind;
    union {
        mtl_param_decl param;
        mtl_lobe_block lobe;
    } u;
} body_item;

static mtl_expr *parse_expr(parser *p);

/* ----------------------------------------------------------- tokens -- */

static int errors_past_cap(const parser *p)
{
    if (!p->diags) return 0;
    uint32_t cap = p->diags->max_errors ? p->diags->max_errors : MTL_DIAG_DEFAULT_MAX_ERRORS;
    return p->diags->errors > cap;
}

/* End the parse: from now on the current token is the end of the file. */
static void stop(parser *p)
{
    p->stopped = 1;
    p->has_ahead = 0;
    p->tok.kind = MTL_TOK_EOF;
    p->tok.span.source = p->source;
    p->tok.span.offset = p->lexer.length;
    p->tok.span.length = 0;
}

static void out_of_memory(parser *p)
{
    p->out_of_memory = 1;
    stop(p);
}

/* Consume the current token, keeping count of the braces passed. */
static void advance(parser *p)
{
    if (p->tok.kind == MTL_TOK_LBRACE) p->braces++;
    if (p->tok.kind == MTL_TOK_RBRACE && p->braces > 0) p->braces--;
    p->prev = p->tok;
    if (p->stopped) return;
    if (p->has_ahead) p->tok = p->ahead;
    else p->tok = mtl_lex_next(&p->lexer);
    p->has_ahead = 0;
    if (errors_past_cap(p)) stop(p);
}

/* The kind of the token after the current one. */
static mtl_token_kind peek_kind(parser *p)
{
    if (p->stopped) return MTL_TOK_EOF;
    if (!p->has_ahead) p->ahead = mtl_lex_next(&p->lexer);
    p->has_ahead = 1;
    return p->ahead.kind;
}

static int accept(parser *p, mtl_token_kind kind)
{
    if (p->tok.kind != kind) return 0;
    advance(p);
    return 1;
}

static int is_declaration_keyword(mtl_token_kind kind)
{
    return kind == MTL_TOK_KW_IMPORT || kind == MTL_TOK_KW_MATERIAL || kind == MTL_TOK_KW_SURFACE;
}

/* 1 at a token that ends any block: '}', a declaration keyword, the end. */
static int at_block_end(const parser *p)
{
    mtl_token_kind k = p->tok.kind;
    return k == MTL_TOK_RBRACE || k == MTL_TOK_EOF || is_declaration_keyword(k);
}

/* From the start of `first` to the end of `last`. */
static mtl_span span_to(mtl_span first, mtl_span last)
{
    uint32_t end = last.offset + last.length;
    if (end > first.offset) first.length = end - first.offset;
    return first;
}

static uint32_t line_of(const parser *p, mtl_span span)
{
    uint32_t line, column;
    mtl_sources_position(p->sources, span.source, span.offset, &line, &column);
    return line;
}

/* ------------------------------------------------------ diagnostics -- */

/* Report an error at `at` unless one was reported and not yet recovered
 * from; the parser is in panic afterwards. */
static void PRINTF_LIKE(3, 4) report(parser *p, mtl_span at, const char *fmt, ...)
{
    if (p->panic || p->stopped) {
        p->panic = 1;
        return;
    }
    p->panic = 1;
    char message[MTL_DIAG_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    mtl_diag_report(p->diags, MTL_SEV_ERROR, at, "%s", message);
    if (errors_past_cap(p)) stop(p);
}

/* How a token reads in "found ...": 'spelling', identifier 'x', number, ... */
static void describe(const parser *p, const mtl_token *t, char *buf, size_t cap)
{
    const char *text = p->lexer.text + t->span.offset;
    uint32_t len = t->span.length;
    switch (t->kind) {
    case MTL_TOK_IDENT:
        if (len > QUOTE_MAX) snprintf(buf, cap, "identifier '%.*s...'", QUOTE_MAX, text);
        else snprintf(buf, cap, "identifier '%.*s'", (int)len, text);
        break;
    case MTL_TOK_EOF:
    case MTL_TOK_NUMBER:
    case MTL_TOK_STRING:
    case MTL_TOK_ERROR:
        snprintf(buf, cap, "%s", mtl_token_name(t->kind));
        break;
    default:
        snprintf(buf, cap, "'%s'", mtl_token_name(t->kind));
        break;
    }
}

/* Report "expected <what>, found <current token>" at the current token. A
 * token the lexer already diagnosed only puts the parser in panic. */
static void PRINTF_LIKE(2, 3) expected(parser *p, const char *fmt, ...)
{
    if (p->tok.kind == MTL_TOK_ERROR) {
        p->panic = 1;
        return;
    }
    char what[MTL_DIAG_MESSAGE_MAX], found[QUOTE_MAX + 32];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    describe(p, &p->tok, found, sizeof found);
    report(p, p->tok.span, "expected %s, found %s", what, found);
}

/* Consume a token of `kind`, or report "expected 'kind' <context>". */
static int PRINTF_LIKE(3, 4) expect(parser *p, mtl_token_kind kind, const char *fmt, ...)
{
    if (accept(p, kind)) return 1;
    char context[MTL_DIAG_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(context, sizeof context, fmt, ap);
    va_end(ap);
    expected(p, "'%s' %s", mtl_token_name(kind), context);
    return 0;
}

/* Consume the `kind` that closes `what`, opened at `opener`, or report
 * "expected ')' to close '(' at line N". */
static int expect_close(parser *p, mtl_token_kind kind, const char *what, mtl_span opener)
{
    if (accept(p, kind)) return 1;
    expected(p, "'%s' to close %s at line %u", mtl_token_name(kind), what, line_of(p, opener));
    return 0;
}

/* Skip to the next ';' (consumed) or '}' (left in place) at brace depth
 * `level`, or to a declaration keyword or the end; then report again. */
static void recover(parser *p, uint32_t level)
{
    for (;;) {
        mtl_token_kind k = p->tok.kind;
        if (k == MTL_TOK_EOF || is_declaration_keyword(k)) break;
        if (k == MTL_TOK_RBRACE && p->braces <= level) break;
        int semicolon = k == MTL_TOK_SEMI && p->braces <= level;
        advance(p);
        if (semicolon) break;
    }
    p->panic = 0;
}

/* Skip to the next declaration keyword or the end (top-level recovery). */
static void skip_to_declaration(parser *p)
{
    while (p->tok.kind != MTL_TOK_EOF && !is_declaration_keyword(p->tok.kind)) advance(p);
    p->panic = 0;
    p->braces = 0;
}

/* ---------------------------------------------------- scratch lists -- */

static void list_begin(parser *p, item_list *l, size_t size)
{
    l->base = p->scratch_used;
    p->scratch_used = (p->scratch_used + SCRATCH_ALIGN - 1) & ~(size_t)(SCRATCH_ALIGN - 1);
    l->mark = p->scratch_used;
    l->size = size;
    l->count = 0;
    l->full = 0;
}

static int reserve_scratch(parser *p, size_t more)
{
    if (p->scratch_cap >= p->scratch_used && p->scratch_cap - p->scratch_used >= more) return 1;
    size_t cap = p->scratch_cap ? p->scratch_cap : 4096;
    while (cap < p->scratch_used || cap - p->scratch_used < more) {
        if (cap > SIZE_MAX / 2) return 0;
        cap *= 2;
    }
    unsigned char *grown = realloc(p->scratch, cap);
    if (!grown) return 0;
    p->scratch = grown;
    p->scratch_cap = cap;
    return 1;
}

/* Append `item` to `l`, the newest list on the scratch stack. Past
 * MTL_PARSE_MAX_ITEMS the item is dropped and the list diagnosed once. */
static void list_push(parser *p, item_list *l, const void *item, const char *what, mtl_span at)
{
    assert(p->scratch_used == l->mark + l->size * l->count);
    if (l->count >= MTL_PARSE_MAX_ITEMS) {
        if (!l->full && !p->stopped)
            mtl_diag_report(p->diags, MTL_SEV_ERROR, at, "too many %s (limit %d)", what,
                            MTL_PARSE_MAX_ITEMS);
        l->full = 1;
        if (errors_past_cap(p)) stop(p);
        return;
    }
    if (!reserve_scratch(p, l->size)) {
        out_of_memory(p);
        return;
    }
    memcpy(p->scratch + p->scratch_used, item, l->size);
    p->scratch_used += l->size;
    l->count++;
}

/* Copy the items of `l` to the arena (in reverse order when `reversed`) and
 * pop it from the scratch stack. NULL for an empty list; *count gets the
 * number of items copied. */
static void *list_finish(parser *p, item_list *l, int reversed, uint32_t *count)
{
    void *out = NULL;
    *count = 0;
    if (l->count) out = mtl_arena_alloc(p->arena, l->size * l->count);
    if (l->count && !out) out_of_memory(p);
    for (uint32_t i = 0; out && i < l->count; i++) {
        uint32_t from = reversed ? l->count - 1 - i : i;
        memcpy((unsigned char *)out + l->size * i, p->scratch + l->mark + l->size * from, l->size);
    }
    if (out) *count = l->count;
    p->scratch_used = l->base;
    return out;
}

/* ------------------------------------------------------------ names -- */

/* The current token (an identifier) as a name; consumes it. */
static int take_name(parser *p, mtl_name *out)
{
    const char *text = p->lexer.text + p->tok.span.offset;
    out->text = mtl_arena_strndup(p->arena, text, p->tok.span.length);
    if (!out->text) {
        out_of_memory(p);
        return 0;
    }
    out->length = p->tok.span.length;
    out->span = p->tok.span;
    advance(p);
    return 1;
}

/* An identifier as a name, or "expected identifier (<role>) <context>". */
static int PRINTF_LIKE(4, 5) expect_name(parser *p, mtl_name *out, const char *role,
                                         const char *fmt, ...)
{
    if (p->tok.kind == MTL_TOK_IDENT) return take_name(p, out);
    char context[MTL_DIAG_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(context, sizeof context, fmt, ap);
    va_end(ap);
    expected(p, "identifier (%s) %s", role, context);
    return 0;
}

/* The text of the string token at `span`, escapes resolved (\n \t \" \\;
 * any other escaped byte stands for itself, the lexer diagnosed it). */
static char *unescape(parser *p, mtl_span span, uint32_t *length)
{
    const char *text = p->lexer.text + span.offset + 1;
    uint32_t n = span.length >= 2 ? span.length - 2 : 0, o = 0;
    char *out = mtl_arena_alloc(p->arena, (size_t)n + 1);
    if (!out) {
        out_of_memory(p);
        return NULL;
    }
    for (uint32_t i = 0; i < n; i++) {
        char c = text[i];
        if (c == '\\' && i + 1 < n) {
            c = text[++i];
            if (c == 'n') c = '\n';
            else if (c == 't') c = '\t';
        }
        out[o++] = c;
    }
    out[o] = '\0';
    if (length) *length = o;
    return out;
}

/* ------------------------------------------------------ expressions -- */

static uint32_t height(const mtl_expr *e)
{
    return ((const tall_expr *)(const void *)e)->height;
}

static uint32_t max_u32(uint32_t a, uint32_t b) { return a > b ? a : b; }

/* A new expression node of `height`, or NULL (too high: diagnosed). */
static mtl_expr *node(parser *p, mtl_expr_kind kind, mtl_span span, uint32_t h)
{
    if (h > MTL_PARSE_MAX_EXPR_HEIGHT) {
        report(p, span, "expression too complex (more than %d levels of operators)",
               MTL_PARSE_MAX_EXPR_HEIGHT);
        return NULL;
    }
    tall_expr *t = mtl_arena_alloc(p->arena, sizeof *t);
    if (!t) {
        out_of_memory(p);
        return NULL;
    }
    t->expr.kind = kind;
    t->expr.span = span;
    t->height = h;
    return &t->expr;
}

/* One more level of nesting at `at`, or 0 past MTL_PARSE_MAX_DEPTH. */
static int enter(parser *p, mtl_span at)
{
    if (p->depth >= MTL_PARSE_MAX_DEPTH) {
        report(p, at, "expression nested too deeply (limit %d)", MTL_PARSE_MAX_DEPTH);
        return 0;
    }
    p->depth++;
    return 1;
}

static void leave(parser *p) { p->depth--; }

static mtl_expr *binary(parser *p, char op, mtl_expr *lhs, mtl_expr *rhs)
{
    uint32_t h = 1 + max_u32(height(lhs), height(rhs));
    mtl_expr *e = node(p, MTL_EXPR_BINARY, span_to(lhs->span, rhs->span), h);
    if (e) {
        e->u.binary.op = op;
        e->u.binary.lhs = lhs;
        e->u.binary.rhs = rhs;
    }
    return e;
}

/* arg = [ IDENT ":" ] expr ; */
static int parse_arg(parser *p, mtl_arg *out)
{
    if (p->tok.kind == MTL_TOK_IDENT && peek_kind(p) == MTL_TOK_COLON) {
        if (!take_name(p, &out->name)) return 0;
        advance(p); /* ":" */
    }
    out->value = parse_expr(p);
    return out->value != NULL;
}

/* The arguments of a call, up to (not including) what follows the last. */
static int parse_args(parser *p, mtl_arg **args, uint32_t *count, uint32_t *h)
{
    item_list l;
    list_begin(p, &l, sizeof(mtl_arg));
    int ok = 1;
    if (p->tok.kind != MTL_TOK_RPAREN) {
        do {
            mtl_arg arg = {{0}, 0};
            ok = parse_arg(p, &arg);
            if (!ok) break;
            *h = max_u32(*h, height(arg.value));
            list_push(p, &l, &arg, "arguments", arg.value->span);
        } while (accept(p, MTL_TOK_COMMA));
    }
    *args = list_finish(p, &l, 0, count);
    return ok;
}

/* call = IDENT "(" [ arg { "," arg } ] ")" ; */
static mtl_expr *parse_call(parser *p)
{
    mtl_name callee;
    if (!enter(p, p->tok.span)) return NULL;
    if (!take_name(p, &callee)) {
        leave(p);
        return NULL;
    }
    advance(p); /* "(" */
    mtl_arg *args;
    uint32_t count, h = 0;
    int range_follows = p->range_follows;
    p->range_follows = 0;
    int ok = parse_args(p, &args, &count, &h);
    p->range_follows = range_follows;
    leave(p);
    char what[QUOTE_MAX + 8];
    snprintf(what, sizeof what, "'%.*s('", QUOTE_MAX, callee.text);
    if (!ok || !expect_close(p, MTL_TOK_RPAREN, what, callee.span)) return NULL;
    mtl_expr *e = node(p, MTL_EXPR_CALL, span_to(callee.span, p->prev.span), h + 1);
    if (e) {
        e->u.call.callee = callee;
        e->u.call.args = args;
        e->u.call.arg_count = count;
    }
    return e;
}

/* "(" expr ")": the inner expression, its span widened to the parentheses. */
static mtl_expr *parse_paren(parser *p)
{
    mtl_span open = p->tok.span;
    if (!enter(p, open)) return NULL;
    advance(p);
    int range_follows = p->range_follows;
    p->range_follows = 0;
    mtl_expr *inner = parse_expr(p);
    p->range_follows = range_follows;
    leave(p);
    if (!inner || !expect_close(p, MTL_TOK_RPAREN, "'('", open)) return NULL;
    inner->span = span_to(open, p->prev.span);
    return inner;
}

static mtl_expr *parse_leaf(parser *p)
{
    mtl_token t = p->tok;
    mtl_expr *e = node(p, t.kind == MTL_TOK_NUMBER ? MTL_EXPR_NUMBER : MTL_EXPR_STRING, t.span, 1);
    if (!e) return NULL;
    if (t.kind == MTL_TOK_NUMBER) {
        e->u.number = t.number;
    } else {
        e->u.string.text = unescape(p, t.span, &e->u.string.length);
        if (!e->u.string.text) return NULL;
    }
    advance(p);
    return e;
}

static mtl_expr *parse_ident(parser *p)
{
    mtl_expr *e = node(p, MTL_EXPR_IDENT, p->tok.span, 1);
    if (!e || !take_name(p, &e->u.ident)) return NULL;
    return e;
}

/* primary = NUMBER | STRING | IDENT | call | "(" expr ")" ; */
static mtl_expr *parse_primary(parser *p)
{
    switch (p->tok.kind) {
    case MTL_TOK_NUMBER:
    case MTL_TOK_STRING: return parse_leaf(p);
    case MTL_TOK_IDENT: return peek_kind(p) == MTL_TOK_LPAREN ? parse_call(p) : parse_ident(p);
    case MTL_TOK_LPAREN: return parse_paren(p);
    default: break;
    }
    mtl_token_kind k = p->prev.kind;
    if (k > MTL_TOK_STRING && k != MTL_TOK_ERROR)
        expected(p, "expression after '%s'", mtl_token_name(k));
    else
        expected(p, "expression");
    return NULL;
}

/* "." IDENT after `operand`: a channel by name. */
static mtl_expr *parse_member(parser *p, mtl_expr *operand)
{
    advance(p); /* "." */
    mtl_expr *e = node(p, MTL_EXPR_MEMBER, operand->span, height(operand) + 1);
    if (!e || !expect_name(p, &e->u.member.member, "channel name", "after '.'")) return NULL;
    e->u.member.operand = operand;
    e->span = span_to(operand->span, e->u.member.member.span);
    return e;
}

/* "[" expr "]" after `operand`: a channel by number. */
static mtl_expr *parse_index(parser *p, mtl_expr *operand)
{
    mtl_span open = p->tok.span;
    if (!enter(p, open)) return NULL;
    advance(p); /* "[" */
    mtl_expr *index = parse_expr(p);
    leave(p);
    if (!index || !expect_close(p, MTL_TOK_RBRACKET, "'['", open)) return NULL;
    uint32_t h = 1 + max_u32(height(operand), height(index));
    mtl_expr *e = node(p, MTL_EXPR_INDEX, span_to(operand->span, p->prev.span), h);
    if (e) {
        e->u.index.operand = operand;
        e->u.index.index = index;
    }
    return e;
}

/* postfix = primary { "." IDENT | "[" expr "]" } ; */
static mtl_expr *parse_postfix(parser *p)
{
    mtl_expr *e = parse_primary(p);
    while (e && (p->tok.kind == MTL_TOK_DOT ||
                 (p->tok.kind == MTL_TOK_LBRACKET && !p->range_follows)))
        e = p->tok.kind == MTL_TOK_DOT ? parse_member(p, e) : parse_index(p, e);
    return e;
}

/* unary = "-" unary | postfix ; */
static mtl_expr *parse_unary(parser *p)
{
    if (p->tok.kind != MTL_TOK_MINUS) return parse_postfix(p);
    mtl_span op = p->tok.span;
    if (!enter(p, op)) return NULL;
    advance(p);
    mtl_expr *operand = parse_unary(p);
    leave(p);
    if (!operand) return NULL;
    mtl_expr *e = node(p, MTL_EXPR_UNARY, span_to(op, operand->span), height(operand) + 1);
    if (e) {
        e->u.unary.op = '-';
        e->u.unary.operand = operand;
    }
    return e;
}

/* term = unary { ( "*" | "/" ) unary } ; */
static mtl_expr *parse_term(parser *p)
{
    mtl_expr *lhs = parse_unary(p);
    while (lhs && (p->tok.kind == MTL_TOK_STAR || p->tok.kind == MTL_TOK_SLASH)) {
        char op = p->tok.kind == MTL_TOK_STAR ? '*' : '/';
        advance(p);
        mtl_expr *rhs = parse_unary(p);
        lhs = rhs ? binary(p, op, lhs, rhs) : NULL;
    }
    return lhs;
}

/* expr = term { ( "+" | "-" ) term } ; */
static mtl_expr *parse_expr(parser *p)
{
    mtl_expr *lhs = parse_term(p);
    while (lhs && (p->tok.kind == MTL_TOK_PLUS || p->tok.kind == MTL_TOK_MINUS)) {
        char op = p->tok.kind == MTL_TOK_PLUS ? '+' : '-';
        advance(p);
        mtl_expr *rhs = parse_term(p);
        lhs = rhs ? binary(p, op, lhs, rhs) : NULL;
    }
    return lhs;
}

/* --------------------------------------------------------- surfaces -- */

/* override = IDENT ":" expr ; */
static int parse_override(parser *p, const mtl_name *material, mtl_override *out)
{
    if (!expect_name(p, &out->name, "parameter name", "in instance of '%.*s'", QUOTE_MAX,
                     material->text))
        return 0;
    if (!expect(p, MTL_TOK_COLON, "after parameter name '%.*s'", QUOTE_MAX, out->name.text))
        return 0;
    out->value = parse_expr(p);
    out->span = span_to(out->name.span, p->prev.span);
    return out->value != NULL;
}

/* The "{" [ override { "," override } [ "," ] ] "}" part of a layer. */
static int parse_overrides(parser *p, mtl_layer *out)
{
    advance(p); /* "{" */
    item_list l;
    list_begin(p, &l, sizeof(mtl_override));
    int ok = 1;
    while (ok && p->tok.kind != MTL_TOK_RBRACE) {
        mtl_override o = {{0}, {0}, 0};
        ok = parse_override(p, &out->material, &o);
        if (ok) list_push(p, &l, &o, "overrides", o.span);
        if (ok && !accept(p, MTL_TOK_COMMA)) break;
    }
    out->overrides = list_finish(p, &l, 0, &out->override_count);
    char what[QUOTE_MAX + 24];
    snprintf(what, sizeof what, "instance of '%.*s'", QUOTE_MAX, out->material.text);
    return ok && expect_close(p, MTL_TOK_RBRACE, what, out->material.span);
}

/* layer = IDENT [ "{" [ override { "," override } [ "," ] ] "}" ] [ "mask" expr ] ; */
static int parse_layer(parser *p, mtl_layer *out, const char *where)
{
    if (!expect_name(p, &out->material, "material name", "%s", where)) return 0;
    int ok = 1;
    if (p->tok.kind == MTL_TOK_LBRACE) ok = parse_overrides(p, out);
    if (ok && accept(p, MTL_TOK_KW_MASK)) {
        out->mask = parse_expr(p);
        ok = out->mask != NULL;
    }
    out->span = span_to(out->material.span, p->prev.span);
    return ok;
}

/* stack = layer { "over" layer } ;   (top first; stored bottom first) */
static int parse_stack(parser *p, mtl_surface_decl *out)
{
    item_list l;
    list_begin(p, &l, sizeof(mtl_layer));
    const char *where = "after '='";
    int ok;
    for (;;) {
        mtl_layer layer;
        memset(&layer, 0, sizeof layer);
        ok = parse_layer(p, &layer, where);
        if (layer.material.text) list_push(p, &l, &layer, "layers", layer.span);
        if (!ok || !accept(p, MTL_TOK_KW_OVER)) break;
        where = "after 'over'";
    }
    out->layers = list_finish(p, &l, 1, &out->layer_count);
    if (ok && !accept(p, MTL_TOK_SEMI)) {
        expected(p, "'over' or ';' after layer");
        ok = 0;
    }
    return ok;
}

/* layers_block = "layers" "{" { layer ";" } "}" ;   (bottom first) */
static int parse_layers_block(parser *p, mtl_surface_decl *out)
{
    if (p->tok.kind != MTL_TOK_KW_LAYERS) {
        expected(p, "'layers' in surface '%.*s'", QUOTE_MAX, out->name.text);
        return 0;
    }
    mtl_span keyword = p->tok.span;
    advance(p);
    if (!expect(p, MTL_TOK_LBRACE, "after 'layers'")) return 0;
    uint32_t level = p->braces;
    item_list l;
    list_begin(p, &l, sizeof(mtl_layer));
    while (!at_block_end(p)) {
        mtl_layer layer;
        memset(&layer, 0, sizeof layer);
        int ok = parse_layer(p, &layer, "in 'layers'") && expect(p, MTL_TOK_SEMI, "after layer");
        if (layer.material.text) list_push(p, &l, &layer, "layers", layer.span);
        if (!ok) recover(p, level);
    }
    out->layers = list_finish(p, &l, 0, &out->layer_count);
    return expect_close(p, MTL_TOK_RBRACE, "'layers'", keyword);
}

/* surface = "surface" IDENT ( "=" stack ";" | "{" layers_block "}" ) ; */
static int parse_surface(parser *p, mtl_surface_decl *out)
{
    mtl_span start = p->tok.span;
    advance(p);
    int ok = expect_name(p, &out->name, "surface name", "after 'surface'");
    if (!ok) return 0;
    if (accept(p, MTL_TOK_ASSIGN)) {
        ok = parse_stack(p, out);
    } else if (accept(p, MTL_TOK_LBRACE)) {
        ok = parse_layers_block(p, out) && expect_close(p, MTL_TOK_RBRACE, "'surface'", start);
    } else {
        expected(p, "'=' or '{' after surface name '%.*s'", QUOTE_MAX, out->name.text);
        ok = 0;
    }
    out->span = span_to(start, p->prev.span);
    return ok;
}

/* -------------------------------------------------------- materials -- */

/* binding = IDENT "=" expr ";" ; */
static int parse_binding(parser *p, const mtl_name *lobe, mtl_binding *out)
{
    if (!expect_name(p, &out->name, "parameter name", "in lobe block '%.*s'", QUOTE_MAX,
                     lobe->text))
        return 0;
    if (!expect(p, MTL_TOK_ASSIGN, "after '%.*s'", QUOTE_MAX, out->name.text)) return 0;
    out->value = parse_expr(p);
    if (!out->value || !expect(p, MTL_TOK_SEMI, "after binding")) return 0;
    out->span = span_to(out->name.span, p->prev.span);
    return 1;
}

/* 1 where a lobe block's bindings end: the end of any block, 'param', or
 * the start of the next lobe block (its '}' is missing then). */
static int at_lobe_end(parser *p)
{
    if (at_block_end(p) || p->tok.kind == MTL_TOK_KW_PARAM) return 1;
    return p->tok.kind == MTL_TOK_IDENT && peek_kind(p) == MTL_TOK_LBRACE;
}

static void parse_bindings(parser *p, mtl_lobe_block *out)
{
    uint32_t level = p->braces;
    item_list l;
    list_begin(p, &l, sizeof(mtl_binding));
    while (!at_lobe_end(p)) {
        mtl_binding b;
        memset(&b, 0, sizeof b);
        uint32_t before = p->tok.span.offset;
        if (parse_binding(p, &out->lobe, &b)) list_push(p, &l, &b, "bindings", b.span);
        else recover(p, level);
        if (p->tok.span.offset == before && !p->stopped && !at_lobe_end(p)) advance(p);
    }
    out->bindings = list_finish(p, &l, 0, &out->binding_count);
}

/* lobe_block = IDENT "{" { binding } "}" ;
 * Returns 0 when there is no block (no '{' after the name). An unclosed
 * block is diagnosed and ends where the next item of the material begins. */
static int parse_lobe_block(parser *p, mtl_lobe_block *out)
{
    if (!take_name(p, &out->lobe)) return 0;
    if (p->tok.kind != MTL_TOK_LBRACE) {
        expected(p, "'{' after lobe name '%.*s'", QUOTE_MAX, out->lobe.text);
        return 0;
    }
    uint32_t outer = p->braces;
    advance(p);
    parse_bindings(p, out);
    char what[QUOTE_MAX + 24];
    snprintf(what, sizeof what, "lobe block '%.*s'", QUOTE_MAX, out->lobe.text);
    if (!expect_close(p, MTL_TOK_RBRACE, what, out->lobe.span)) {
        p->braces = outer; /* carry on as if it were closed */
        p->panic = 0;
    }
    out->span = span_to(out->lobe.span, p->prev.span);
    return 1;
}

/* range = "[" expr "," expr "]" ; */
static int parse_range(parser *p, mtl_param_decl *out)
{
    mtl_span open = p->tok.span;
    advance(p);
    mtl_expr *lo = parse_expr(p);
    if (!lo || !expect(p, MTL_TOK_COMMA, "between the range bounds")) return 0;
    mtl_expr *hi = parse_expr(p);
    if (!hi || !expect_close(p, MTL_TOK_RBRACKET, "'['", open)) return 0;
    out->range_lo = lo;
    out->range_hi = hi;
    return 1;
}

/* The words of "enum" "(" IDENT { "," IDENT } ")". */
static int parse_enum_words(parser *p, mtl_param_decl *out)
{
    mtl_span keyword = p->tok.span;
    advance(p);
    if (!expect(p, MTL_TOK_LPAREN, "after 'enum'")) return 0;
    item_list l;
    list_begin(p, &l, sizeof(mtl_name));
    int ok;
    do {
        mtl_name word = {0, 0, {0, 0, 0}};
        const char *where = p->prev.kind == MTL_TOK_LPAREN ? "after '('" : "after ','";
        ok = expect_name(p, &word, "enum word", "%s", where);
        if (ok) list_push(p, &l, &word, "enum words", word.span);
    } while (ok && accept(p, MTL_TOK_COMMA));
    out->enum_words = list_finish(p, &l, 0, &out->enum_word_count);
    return ok && expect_close(p, MTL_TOK_RPAREN, "'enum('", keyword);
}

/* type = "float" | "color" | "enum" "(" IDENT { "," IDENT } ")" ;
 * Returns where the parameter name is expected ("after 'float'"), or NULL. */
static const char *parse_type(parser *p, mtl_param_decl *out)
{
    switch (p->tok.kind) {
    case MTL_TOK_KW_FLOAT:
        out->type = MTL_PTYPE_FLOAT;
        advance(p);
        return "after 'float'";
    case MTL_TOK_KW_COLOR:
        out->type = MTL_PTYPE_COLOR;
        advance(p);
        return "after 'color'";
    case MTL_TOK_KW_ENUM:
        out->type = MTL_PTYPE_ENUM;
        return parse_enum_words(p, out) ? "after 'enum(...)'" : NULL;
    default:
        expected(p, "type ('float', 'color' or 'enum') after 'param'");
        return NULL;
    }
}

/* What follows a parameter's name: [ "=" expr ] [ range ] [ STRING ] ";". */
static int parse_param_rest(parser *p, mtl_param_decl *out)
{
    if (accept(p, MTL_TOK_ASSIGN)) {
        p->range_follows = 1;
        out->default_value = parse_expr(p);
        p->range_follows = 0;
        if (!out->default_value) return 0;
    }
    if (p->tok.kind == MTL_TOK_LBRACKET && !parse_range(p, out)) return 0;
    if (p->tok.kind == MTL_TOK_STRING) {
        out->doc = unescape(p, p->tok.span, NULL);
        if (!out->doc) return 0;
        advance(p);
    }
    return expect(p, MTL_TOK_SEMI, "after parameter declaration");
}

/* param_decl = "param" type IDENT [ "=" expr ] [ range ] [ STRING ] ";" ; */
static int parse_param(parser *p, mtl_param_decl *out)
{
    mtl_span start = p->tok.span;
    advance(p);
    const char *where = parse_type(p, out);
    int ok = where && expect_name(p, &out->name, "parameter name", "%s", where) &&
             parse_param_rest(p, out);
    out->span = span_to(start, p->prev.span);
    return ok;
}

/* One `param_decl | lobe_block` of a material's body into *item. */
static int parse_body_item(parser *p, const mtl_material_decl *m, body_item *item)
{
    if (p->tok.kind == MTL_TOK_KW_PARAM) {
        int ok = parse_param(p, &item->u.param);
        if (item->u.param.name.text) item->kind = ITEM_PARAM;
        return ok;
    }
    if (p->tok.kind == MTL_TOK_IDENT) {
        int ok = parse_lobe_block(p, &item->u.lobe);
        if (ok) item->kind = ITEM_LOBE;
        return ok;
    }
    expected(p, "'param', a lobe block or '}' in material '%.*s'", QUOTE_MAX, m->name.text);
    return 0;
}

/* Room in the arena for `count` items of `size` bytes (NULL for none). */
static void *array(parser *p, uint32_t count, size_t size)
{
    if (!count) return NULL;
    void *out = mtl_arena_alloc(p->arena, size * count);
    if (!out) out_of_memory(p);
    return out;
}

/* Split the gathered body items into the material's two arrays. */
static void split_body(parser *p, item_list *l, mtl_material_decl *m)
{
    const body_item *items = (const body_item *)(const void *)(p->scratch + l->mark);
    uint32_t params = 0;
    for (uint32_t i = 0; i < l->count; i++)
        if (items[i].kind == ITEM_PARAM) params++;
    m->params = array(p, params, sizeof(mtl_param_decl));
    m->lobes = array(p, l->count - params, sizeof(mtl_lobe_block));
    for (uint32_t i = 0; !p->out_of_memory && i < l->count; i++) {
        if (items[i].kind == ITEM_PARAM) m->params[m->param_count++] = items[i].u.param;
        else m->lobes[m->lobe_count++] = items[i].u.lobe;
    }
    p->scratch_used = l->base;
}

/* { param_decl | lobe_block } up to the material's closing brace. */
static void parse_material_body(parser *p, mtl_material_decl *m)
{
    uint32_t level = p->braces;
    item_list l;
    list_begin(p, &l, sizeof(body_item));
    while (!at_block_end(p)) {
        body_item item;
        memset(&item, 0, sizeof item);
        uint32_t before = p->tok.span.offset;
        int ok = parse_body_item(p, m, &item);
        if (item.kind != ITEM_NONE) list_push(p, &l, &item, "items in a material", p->prev.span);
        if (!ok) recover(p, level);
        if (p->tok.span.offset == before && !p->stopped && !at_block_end(p)) advance(p);
    }
    split_body(p, &l, m);
}

static int is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

/* Where the text of line `line` (0-based) of `src` begins after blanks, and
 * (in *end) where it ends before its newline and trailing blanks. */
static uint32_t line_text(const mtl_source *src, uint32_t line, uint32_t *end)
{
    uint32_t at = src->line_starts[line];
    uint32_t stop_at = line + 1 < src->line_count ? src->line_starts[line + 1] : src->length;
    while (stop_at > at && (src->text[stop_at - 1] == '\n' || is_blank(src->text[stop_at - 1])))
        stop_at--;
    while (at < stop_at && is_blank(src->text[at])) at++;
    *end = stop_at;
    return at;
}

static int is_comment_line(const mtl_source *src, uint32_t line)
{
    uint32_t end, at = line_text(src, line, &end);
    return end - at >= 2 && src->text[at] == '/' && src->text[at + 1] == '/';
}

/* Append the comment text of line `line` (without "//" and one space). */
static uint32_t copy_comment(const mtl_source *src, uint32_t line, char *out)
{
    uint32_t end, at = line_text(src, line, &end) + 2;
    if (at < end && src->text[at] == ' ') at++;
    if (out) memcpy(out, src->text + at, end - at);
    return end - at;
}

/* The `//` comment lines right above the `material` keyword at `keyword`
 * (which must begin its line), joined with newlines; NULL when none. */
static const char *material_doc(parser *p, mtl_span keyword)
{
    if (!p->sources || keyword.source >= p->sources->count) return NULL;
    const mtl_source *src = &p->sources->items[keyword.source];
    uint32_t line = line_of(p, keyword) - 1, first = line, size = 0;
    for (uint32_t i = src->line_starts[line]; i < keyword.offset; i++)
        if (!is_blank(src->text[i])) return NULL;
    while (first > 0 && is_comment_line(src, first - 1)) first--;
    if (first == line) return NULL;
    for (uint32_t l = first; l < line; l++) size += copy_comment(src, l, NULL) + 1;
    char *doc = mtl_arena_alloc(p->arena, size);
    if (!doc) {
        out_of_memory(p);
        return NULL;
    }
    uint32_t at = 0;
    for (uint32_t l = first; l < line; l++) {
        at += copy_comment(src, l, doc + at);
        doc[at++] = '\n';
    }
    doc[at - 1] = '\0';
    return doc;
}

/* material = "material" IDENT "{" { param_decl | lobe_block } "}" ; */
static int parse_material(parser *p, mtl_material_decl *out)
{
    mtl_span start = p->tok.span;
    advance(p);
    if (!expect_name(p, &out->name, "material name", "after 'material'")) return 0;
    out->doc = material_doc(p, start);
    out->span = span_to(start, p->prev.span);
    if (!expect(p, MTL_TOK_LBRACE, "after material name '%.*s'", QUOTE_MAX, out->name.text))
        return 0;
    parse_material_body(p, out);
    int ok = expect_close(p, MTL_TOK_RBRACE, "'material'", start);
    out->span = span_to(start, p->prev.span);
    return ok;
}

/* ------------------------------------------------------------- file -- */

/* import = "import" STRING ";" ; */
static int parse_import(parser *p, mtl_import *out)
{
    mtl_span start = p->tok.span;
    advance(p);
    if (p->tok.kind != MTL_TOK_STRING) {
        expected(p, "string (import path) after 'import'");
        return 0;
    }
    out->path_span = p->tok.span;
    out->path = unescape(p, p->tok.span, NULL);
    if (!out->path) return 0;
    advance(p);
    if (!expect(p, MTL_TOK_SEMI, "after import")) return 0;
    out->span = span_to(start, p->prev.span);
    return 1;
}

/* One `import | material | surface` into *item. */
static int parse_declaration(parser *p, decl_item *item)
{
    int ok;
    switch (p->tok.kind) {
    case MTL_TOK_KW_IMPORT:
        ok = parse_import(p, &item->u.import);
        if (ok) item->kind = ITEM_IMPORT;
        return ok;
    case MTL_TOK_KW_MATERIAL:
        ok = parse_material(p, &item->u.material);
        if (item->u.material.name.text) item->kind = ITEM_MATERIAL;
        return ok;
    case MTL_TOK_KW_SURFACE:
        ok = parse_surface(p, &item->u.surface);
        if (item->u.surface.name.text) item->kind = ITEM_SURFACE;
        return ok;
    default:
        expected(p, "'import', 'material' or 'surface'");
        return 0;
    }
}

/* Split the gathered declarations into the file's three arrays. */
static void split_file(parser *p, item_list *l, mtl_file *file)
{
    const decl_item *items = (const decl_item *)(const void *)(p->scratch + l->mark);
    uint32_t counts[ITEM_SURFACE + 1] = {0};
    for (uint32_t i = 0; i < l->count; i++) counts[items[i].kind]++;
    file->imports = array(p, counts[ITEM_IMPORT], sizeof(mtl_import));
    file->materials = array(p, counts[ITEM_MATERIAL], sizeof(mtl_material_decl));
    file->surfaces = array(p, counts[ITEM_SURFACE], sizeof(mtl_surface_decl));
    for (uint32_t i = 0; !p->out_of_memory && i < l->count; i++) {
        const decl_item *it = &items[i];
        if (it->kind == ITEM_IMPORT) file->imports[file->import_count++] = it->u.import;
        if (it->kind == ITEM_MATERIAL) file->materials[file->material_count++] = it->u.material;
        if (it->kind == ITEM_SURFACE) file->surfaces[file->surface_count++] = it->u.surface;
    }
    p->scratch_used = l->base;
}

/* file = { import | material | surface } ; */
static void parse_file(parser *p, mtl_file *file)
{
    item_list l;
    list_begin(p, &l, sizeof(decl_item));
    while (p->tok.kind != MTL_TOK_EOF) {
        decl_item item;
        memset(&item, 0, sizeof item);
        int ok = parse_declaration(p, &item);
        if (item.kind != ITEM_NONE) list_push(p, &l, &item, "declarations", p->prev.span);
        if (!ok) skip_to_declaration(p);
    }
    split_file(p, &l, file);
}

/* Parse source `source` of `s` into a file in arena `a`, with syntax errors
 * reported to `d` (may be NULL). Returns the file, partial after errors, or
 * NULL when memory ran out (also reported to `d`). */
mtl_file *mtl_parse(mtl_arena *a, const mtl_sources *s, uint32_t source, mtl_diags *d)
{
    mtl_file *file = mtl_arena_alloc(a, sizeof *file);
    if (!file) {
        mtl_diag_report_nospan(d, MTL_SEV_ERROR, "out of memory while parsing");
        return NULL;
    }
    file->source = source;
    parser p;
    memset(&p, 0, sizeof p);
    p.arena = a;
    p.sources = s;
    p.diags = d;
    p.source = source;
    mtl_lex_init(&p.lexer, s, source, d);
    p.prev.kind = MTL_TOK_EOF;
    p.tok = mtl_lex_next(&p.lexer);
    if (errors_past_cap(&p)) stop(&p);
    parse_file(&p, file);
    free(p.scratch);
    if (!p.out_of_memory) return file;
    mtl_diag_report_nospan(d, MTL_SEV_ERROR, "out of memory while parsing");
    return NULL;
}
