/*
 * mtl/lang.h - the .mtl language: arenas, source buffers and spans,
 * diagnostics, tokens, the AST and the parser.
 *
 * lang knows nothing of lobes or the block schema: names of lobes and
 * parameters are plain identifiers here and are checked by the compiler.
 * Thread safety: every object is owned by one compile; distinct objects may be
 * used from distinct threads.
 */
#ifndef MTL_LANG_H
#define MTL_LANG_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------- arena -- */

/* A bump allocator: everything of one compile lives in one arena and is freed
 * at once. Zero-filled is a valid empty arena. */
typedef struct mtl_arena {
    struct mtl_arena_chunk *head; /* newest chunk */
    size_t bytes;                 /* total bytes handed out */
    size_t limit;                 /* refuse to grow past this many bytes; 0: 1 GiB */
} mtl_arena;

/* Zeroed, 16-byte aligned memory, or NULL when the limit is hit or malloc fails. */
void *mtl_arena_alloc(mtl_arena *a, size_t size);
/* A NUL-terminated copy of s[0..len), or NULL. */
char *mtl_arena_strndup(mtl_arena *a, const char *s, size_t len);
/* Free every chunk; the arena is empty and reusable afterwards. */
void mtl_arena_free(mtl_arena *a);

/* ------------------------------------------------------ sources, spans -- */

/* A range of bytes in one source buffer. */
typedef struct mtl_span {
    uint32_t source; /* index in mtl_sources */
    uint32_t offset; /* byte offset of the first byte */
    uint32_t length; /* length in bytes (0 for an end-of-file position) */
} mtl_span;

/* One loaded source text. */
typedef struct mtl_source {
    char *path;            /* as given (or resolved) */
    char *text;            /* the bytes, NUL-terminated (the text may contain NULs) */
    uint32_t length;       /* bytes of text, without the final NUL */
    uint32_t *line_starts; /* byte offset of each line's first byte */
    uint32_t line_count;   /* >= 1 */
} mtl_source;

/* The set of sources of one compile. Zero-filled is a valid empty set. */
typedef struct mtl_sources {
    mtl_source *items;
    uint32_t count;
    uint32_t capacity;
} mtl_sources;

/* Largest source file accepted, in bytes. */
#define MTL_SOURCE_MAX_BYTES (64u << 20)

/* Add a copy of text[0..len) under `path`. Returns the new source id, or -1
 * when out of memory or len > MTL_SOURCE_MAX_BYTES. */
int mtl_sources_add(mtl_sources *s, const char *path, const char *text, size_t len);
/* Read the file at `path` and add it. Returns the id, or -1 with a message in
 * err_buf (err_cap bytes) naming the file and the reason. */
int mtl_sources_load(mtl_sources *s, const char *path, char *err_buf, size_t err_cap);
/* 1-based line and column (in bytes) of a byte offset of source `id`. */
void mtl_sources_position(const mtl_sources *s, uint32_t id, uint32_t offset, uint32_t *line,
                          uint32_t *column);
/* Free everything; the set is empty and reusable afterwards. */
void mtl_sources_free(mtl_sources *s);

/* ---------------------------------------------------------- diagnostics -- */

typedef enum mtl_severity { MTL_SEV_ERROR, MTL_SEV_WARNING, MTL_SEV_NOTE } mtl_severity;

#define MTL_DIAG_MESSAGE_MAX 256
#define MTL_DIAG_NOTES_MAX 4

/* A secondary location of a diagnostic ("first defined here"). */
typedef struct mtl_diag_note {
    mtl_span span;
    char message[MTL_DIAG_MESSAGE_MAX];
} mtl_diag_note;

/* One diagnostic: a severity, the span it points at, and a message. */
typedef struct mtl_diag {
    mtl_severity severity;
    mtl_span span;
    int has_span; /* 0 for diagnostics about no text (e.g. a file that cannot be read) */
    char message[MTL_DIAG_MESSAGE_MAX];
    mtl_diag_note notes[MTL_DIAG_NOTES_MAX];
    uint32_t note_count;
} mtl_diag;

/* The caps of a zero-filled mtl_diags. */
#define MTL_DIAG_DEFAULT_MAX_ERRORS 20
#define MTL_DIAG_DEFAULT_MAX_WARNINGS 50

/* Diagnostics collected by one compile. Zero-filled is valid (default caps). */
typedef struct mtl_diags {
    mtl_diag *items;
    uint32_t count, capacity;
    uint32_t errors, warnings;     /* all reported, including those past the cap */
    uint32_t max_errors;           /* keep at most this many errors; 0: 20 */
    uint32_t max_warnings;         /* keep at most this many warnings; 0: 50 */
    int out_of_memory;             /* set when a diagnostic could not be stored */
} mtl_diags;

/* Report a diagnostic at `span`. Returns the stored diagnostic (to add notes
 * to), or NULL when past the cap or out of memory; counts it either way. */
mtl_diag *mtl_diag_report(mtl_diags *d, mtl_severity sev, mtl_span span, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* Report a diagnostic that points at no text. */
mtl_diag *mtl_diag_report_nospan(mtl_diags *d, mtl_severity sev, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Add a note to a stored diagnostic (no-op when diag is NULL or full). */
void mtl_diag_note_add(mtl_diag *diag, mtl_span span, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Print every stored diagnostic to `out`:
 *   file:line:col: error: message
 *    <the source line>
 *    <spaces>^~~~
 * then each note the same way with "note:"; then, when some were past the cap,
 * a line saying how many more errors and warnings there were. Non-printable
 * bytes of the source line print as '?', tabs as one space (keeping the caret
 * aligned). */
void mtl_diags_print(const mtl_diags *d, const mtl_sources *s, FILE *out);
/* Free the stored diagnostics; counts reset. */
void mtl_diags_free(mtl_diags *d);

/* ---------------------------------------------------------------- tokens -- */

/* X(KIND, spelling): keywords and punctuation have their spelling; the other
 * kinds have a description used in messages. */
#define MTL_TOKEN_LIST(X)            \
    X(EOF, "end of file")            \
    X(IDENT, "identifier")           \
    X(NUMBER, "number")              \
    X(STRING, "string")              \
    X(KW_IMPORT, "import")           \
    X(KW_MATERIAL, "material")       \
    X(KW_SURFACE, "surface")         \
    X(KW_PARAM, "param")             \
    X(KW_FLOAT, "float")             \
    X(KW_COLOR, "color")             \
    X(KW_ENUM, "enum")               \
    X(KW_OVER, "over")               \
    X(KW_MASK, "mask")               \
    X(KW_LAYERS, "layers")           \
    X(LBRACE, "{")                   \
    X(RBRACE, "}")                   \
    X(LPAREN, "(")                   \
    X(RPAREN, ")")                   \
    X(LBRACKET, "[")                 \
    X(RBRACKET, "]")                 \
    X(COMMA, ",")                    \
    X(SEMI, ";")                     \
    X(COLON, ":")                    \
    X(ASSIGN, "=")                   \
    X(PLUS, "+")                     \
    X(MINUS, "-")                    \
    X(STAR, "*")                     \
    X(SLASH, "/")                    \
    X(DOT, ".")                      \
    X(ERROR, "invalid token")

typedef enum mtl_token_kind {
#define MTL_X_(k, s) MTL_TOK_##k,
    MTL_TOKEN_LIST(MTL_X_)
#undef MTL_X_
    MTL_TOK_COUNT
} mtl_token_kind;

/* Spelling (or description) of a token kind. */
const char *mtl_token_name(mtl_token_kind k);

typedef struct mtl_token {
    mtl_token_kind kind;
    mtl_span span;
    double number; /* MTL_TOK_NUMBER: the value (finite; overflow is diagnosed) */
} mtl_token;

/* The lexer over one source. Comments: `// ...` to end of line and `/ * ... * /`
 * (not nested). Strings: "..." with \" \\ \n \t escapes, on one line. */
typedef struct mtl_lexer {
    const char *text;
    uint32_t length;
    uint32_t pos;
    uint32_t source;
    mtl_diags *diags;
} mtl_lexer;

void mtl_lex_init(mtl_lexer *lx, const mtl_sources *s, uint32_t source, mtl_diags *d);
/* The next token. Bad bytes are diagnosed once per run and skipped; the lexer
 * always makes progress and ends with MTL_TOK_EOF. A run of bad bytes and an
 * unterminated string each come back as one MTL_TOK_ERROR token (already
 * diagnosed: the parser gives it no second message); a number out of range
 * comes back as the number 0; an unterminated block comment ends the text. */
mtl_token mtl_lex_next(mtl_lexer *lx);

/* ------------------------------------------------------------------ AST -- */

/* A name with the span of its spelling. `text` is NUL-terminated, in the arena. */
typedef struct mtl_name {
    const char *text;
    uint32_t length;
    mtl_span span;
} mtl_name;

typedef enum mtl_expr_kind {
    MTL_EXPR_NUMBER, /* number */
    MTL_EXPR_STRING, /* string literal (escapes resolved) */
    MTL_EXPR_IDENT,  /* a parameter, enum word or other name */
    MTL_EXPR_UNARY,  /* -x */
    MTL_EXPR_BINARY, /* x + y, x - y, x * y, x / y */
    MTL_EXPR_CALL,   /* f(a, b, name: c) */
    MTL_EXPR_MEMBER, /* x.name: a channel of a colour (r g b) or of uv (x y) */
    MTL_EXPR_INDEX   /* x[i]: a channel by number */
} mtl_expr_kind;

typedef struct mtl_expr mtl_expr;

/* A call argument; positional when name.text is NULL. */
typedef struct mtl_arg {
    mtl_name name;
    mtl_expr *value;
} mtl_arg;

struct mtl_expr {
    mtl_expr_kind kind;
    mtl_span span; /* the whole expression */
    union {
        double number;                                        /* NUMBER */
        struct { const char *text; uint32_t length; } string; /* STRING */
        mtl_name ident;                                       /* IDENT */
        struct { char op; mtl_expr *operand; } unary;         /* UNARY: op '-' */
        struct { char op; mtl_expr *lhs, *rhs; } binary;      /* BINARY: + - * / */
        struct { mtl_name callee; mtl_arg *args; uint32_t arg_count; } call; /* CALL */
        struct { mtl_expr *operand; mtl_name member; } member;  /* MEMBER */
        struct { mtl_expr *operand; mtl_expr *index; } index;   /* INDEX */
    } u;
};

typedef enum mtl_param_type { MTL_PTYPE_FLOAT, MTL_PTYPE_COLOR, MTL_PTYPE_ENUM } mtl_param_type;

/* `param TYPE NAME [= default] [[lo, hi]] ["doc"];` */
typedef struct mtl_param_decl {
    mtl_span span;          /* the whole declaration */
    mtl_param_type type;
    mtl_name name;
    mtl_name *enum_words;   /* ENUM: the words of enum(a, b, c) */
    uint32_t enum_word_count;
    mtl_expr *default_value; /* NULL: 0, black, or the first enum word */
    mtl_expr *range_lo;      /* NULL when no range was given */
    mtl_expr *range_hi;
    const char *doc;         /* NULL when none */
} mtl_param_decl;

/* `NAME = expr;` inside a lobe block. */
typedef struct mtl_binding {
    mtl_span span; /* the whole statement */
    mtl_name name;
    mtl_expr *value;
} mtl_binding;

/* `LOBE { bindings }` inside a material; the lobe name is checked later. */
typedef struct mtl_lobe_block {
    mtl_span span;
    mtl_name lobe;
    mtl_binding *bindings;
    uint32_t binding_count;
} mtl_lobe_block;

/* `material NAME { param... lobe-block... }` */
typedef struct mtl_material_decl {
    mtl_span span;
    mtl_name name;
    const char *doc; /* text of the // comment lines right above, or NULL */
    mtl_param_decl *params;
    uint32_t param_count;
    mtl_lobe_block *lobes;
    uint32_t lobe_count;
} mtl_material_decl;

/* `NAME: expr` in an instance's braces. */
typedef struct mtl_override {
    mtl_span span;
    mtl_name name;
    mtl_expr *value;
} mtl_override;

/* One layer of a surface: an instance of a material with overrides and a mask. */
typedef struct mtl_layer {
    mtl_span span;
    mtl_name material;
    mtl_override *overrides;
    uint32_t override_count;
    mtl_expr *mask; /* NULL: 1 */
} mtl_layer;

/* `surface NAME = A over B;` or `surface NAME { layers { B; A; } }`.
 * Layers are stored bottom to top in both forms. */
typedef struct mtl_surface_decl {
    mtl_span span;
    mtl_name name;
    mtl_layer *layers;
    uint32_t layer_count;
} mtl_surface_decl;

/* `import "path";` */
typedef struct mtl_import {
    mtl_span span;
    const char *path;
    mtl_span path_span;
} mtl_import;

/* One parsed file; every array is in source order. */
typedef struct mtl_file {
    uint32_t source;
    mtl_import *imports;
    uint32_t import_count;
    mtl_material_decl *materials;
    uint32_t material_count;
    mtl_surface_decl *surfaces;
    uint32_t surface_count;
} mtl_file;

/* Parser limits: deeper nesting or longer lists are diagnosed, not followed. */
#define MTL_PARSE_MAX_DEPTH 256
#define MTL_PARSE_MAX_ITEMS 100000
/* No expression tree mtl_parse returns is deeper than this many nodes (a long
 * operator chain such as 1+1+...+1 is diagnosed), so code that walks the AST
 * may recurse over expressions. */
#define MTL_PARSE_MAX_EXPR_HEIGHT 1024

/* Parse source `source` of `s`. Always returns a file (possibly partial) unless
 * out of memory (NULL); syntax errors go to `d`, several per run, with recovery
 * at statement and declaration boundaries. */
mtl_file *mtl_parse(mtl_arena *a, const mtl_sources *s, uint32_t source, mtl_diags *d);

#ifdef __cplusplus
}
#endif

#endif /* MTL_LANG_H */
