/*
 * test_parse.c - the parser: the example of the language brief parses into
 * the expected AST (names, counts, layer order of both surface forms,
 * spans); expressions; material docs; every syntax error message, exactly;
 * several errors per run, recovery, and the error cap.
 */
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/lang.h"

typedef struct parsed {
    mtl_sources sources;
    mtl_diags diags;
    mtl_arena arena;
    mtl_file *file;
} parsed;

static void parse_len(parsed *p, const char *text, size_t len, uint32_t max_errors)
{
    memset(p, 0, sizeof *p);
    p->diags.max_errors = max_errors;
    int id = mtl_sources_add(&p->sources, "test.mtl", text, len);
    p->file = mtl_parse(&p->arena, &p->sources, (uint32_t)id, &p->diags);
}

static void parse_text(parsed *p, const char *text) { parse_len(p, text, strlen(text), 0); }

static void done(parsed *p)
{
    mtl_arena_free(&p->arena);
    mtl_diags_free(&p->diags);
    mtl_sources_free(&p->sources);
}

/* 1 when `span` covers exactly `want` in the parsed text. */
static int covers(const parsed *p, mtl_span span, const char *want)
{
    const char *text = p->sources.items[span.source].text;
    return span.length == strlen(want) && memcmp(text + span.offset, want, span.length) == 0;
}

#define CHECK_SPAN(p, span, want)                                                           \
    CHECK_MSG(covers(p, span, want), "span %u+%u is \"%.*s\", want \"%s\"", (span).offset, \
              (span).length, (int)(span).length,                                           \
              (p)->sources.items[(span).source].text + (span).offset, want)

static const char example[] =
    "// Car paint: a diffuse base, metallic flakes, and a clear polyurethane coat.\n"
    "import \"Dirt.mtl\";\n"
    "\n"
    "material CarPaint {\n"
    "    param color base = srgb(0.70, 0.02, 0.01) \"Paint colour\";\n"
    "    param float flakeRoughness = 0.35 [0, 1] \"Roughness of the metallic flakes\";\n"
    "    param enum(ggx, beckmann) ndf = ggx;\n"
    "\n"
    "    diffuse {\n"
    "        diffuseGain = 1;\n"
    "        diffuseColor = base * 0.6;\n"
    "    }\n"
    "    specular {\n"
    "        specularFaceColor = mix(base, rgb(1), 0.2);\n"
    "        specularEdgeColor = rgb(1.0);\n"
    "        specularRoughness = flakeRoughness;\n"
    "    }\n"
    "    clearcoat {\n"
    "        clearcoatFaceColor = rgb(0.04);\n"
    "        clearcoatEdgeColor = rgb(1);\n"
    "        clearcoatRoughness = 0.02;\n"
    "        presence = 1;          // per-lobe presence (coverage of this lobe in this layer)\n"
    "    }\n"
    "}\n"
    "\n"
    "surface McQueen = Dirt { amount: 0.4 } mask 0.3\n"
    "             over Sticker {} mask 1\n"
    "             over CarPaint { base: srgb(0.8, 0.01, 0.01) };\n"
    "\n"
    "surface SameThing {                 // bottom to top\n"
    "    layers {\n"
    "        CarPaint { base: srgb(0.8, 0.01, 0.01) };\n"
    "        Sticker mask 1;\n"
    "        Dirt { amount: 0.4 } mask 0.3;\n"
    "    }\n"
    "}\n";

static void check_number(const mtl_expr *e, double value)
{
    CHECK(e != NULL);
    if (!e) return;
    CHECK_EQ_INT(e->kind, MTL_EXPR_NUMBER);
    CHECK_NEAR(e->u.number, value, 1e-12);
}

static void check_call(const mtl_expr *e, const char *callee, uint32_t args)
{
    CHECK(e != NULL);
    if (!e) return;
    CHECK_EQ_INT(e->kind, MTL_EXPR_CALL);
    CHECK_STR(e->u.call.callee.text, callee);
    CHECK_EQ_INT(e->u.call.arg_count, args);
}

static void check_example_params(const parsed *p, const mtl_material_decl *m)
{
    CHECK_EQ_INT(m->param_count, 3);
    if (m->param_count != 3) return;
    const mtl_param_decl *base = &m->params[0], *flake = &m->params[1], *ndf = &m->params[2];
    CHECK_EQ_INT(base->type, MTL_PTYPE_COLOR);
    CHECK_STR(base->name.text, "base");
    CHECK_SPAN(p, base->name.span, "base");
    check_call(base->default_value, "srgb", 3);
    CHECK_SPAN(p, base->default_value->span, "srgb(0.70, 0.02, 0.01)");
    check_number(base->default_value->u.call.args[2].value, 0.01);
    CHECK(base->default_value->u.call.args[0].name.text == NULL);
    CHECK(base->range_lo == NULL && base->range_hi == NULL);
    CHECK_STR(base->doc, "Paint colour");
    CHECK_SPAN(p, base->span, "param color base = srgb(0.70, 0.02, 0.01) \"Paint colour\";");

    CHECK_EQ_INT(flake->type, MTL_PTYPE_FLOAT);
    check_number(flake->default_value, 0.35);
    check_number(flake->range_lo, 0);
    check_number(flake->range_hi, 1);
    CHECK_STR(flake->doc, "Roughness of the metallic flakes");

    CHECK_EQ_INT(ndf->type, MTL_PTYPE_ENUM);
    CHECK_EQ_INT(ndf->enum_word_count, 2);
    if (ndf->enum_word_count == 2) {
        CHECK_STR(ndf->enum_words[0].text, "ggx");
        CHECK_STR(ndf->enum_words[1].text, "beckmann");
        CHECK_SPAN(p, ndf->enum_words[1].span, "beckmann");
    }
    CHECK(ndf->default_value && ndf->default_value->kind == MTL_EXPR_IDENT);
    CHECK_STR(ndf->default_value->u.ident.text, "ggx");
    CHECK(ndf->doc == NULL);
}

static void check_example_lobes(const parsed *p, const mtl_material_decl *m)
{
    CHECK_EQ_INT(m->lobe_count, 3);
    if (m->lobe_count != 3) return;
    static const char *names[] = {"diffuse", "specular", "clearcoat"};
    static const uint32_t counts[] = {2, 3, 4};
    for (int i = 0; i < 3; i++) {
        CHECK_STR(m->lobes[i].lobe.text, names[i]);
        CHECK_SPAN(p, m->lobes[i].lobe.span, names[i]);
        CHECK_EQ_INT(m->lobes[i].binding_count, counts[i]);
    }
    const mtl_lobe_block *diffuse = &m->lobes[0], *specular = &m->lobes[1];
    CHECK_SPAN(p, diffuse->span,
               "diffuse {\n        diffuseGain = 1;\n        diffuseColor = base * 0.6;\n    }");
    const mtl_binding *color = &diffuse->bindings[1];
    CHECK_STR(color->name.text, "diffuseColor");
    CHECK_EQ_INT(color->name.length, 12);
    CHECK_SPAN(p, color->span, "diffuseColor = base * 0.6;");
    CHECK_SPAN(p, color->value->span, "base * 0.6");
    CHECK_EQ_INT(color->value->kind, MTL_EXPR_BINARY);
    CHECK_EQ_INT(color->value->u.binary.op, '*');
    CHECK_STR(color->value->u.binary.lhs->u.ident.text, "base");
    check_number(color->value->u.binary.rhs, 0.6);

    const mtl_expr *face = specular->bindings[0].value;
    check_call(face, "mix", 3);
    CHECK_SPAN(p, face->span, "mix(base, rgb(1), 0.2)");
    check_call(face->u.call.args[1].value, "rgb", 1);
    CHECK_SPAN(p, face->u.call.args[1].value->span, "rgb(1)");
    CHECK_STR(m->lobes[2].bindings[3].name.text, "presence");
}

static void check_layer(const parsed *p, const mtl_layer *l, const char *material,
                        uint32_t overrides, double mask)
{
    CHECK_STR(l->material.text, material);
    CHECK_SPAN(p, l->material.span, material);
    CHECK_EQ_INT(l->override_count, overrides);
    if (mask < 0) CHECK(l->mask == NULL);
    else check_number(l->mask, mask);
}

static void check_example_surface(const parsed *p, const mtl_surface_decl *s, const char *name)
{
    CHECK_STR(s->name.text, name);
    CHECK_EQ_INT(s->layer_count, 3);
    if (s->layer_count != 3) return;
    /* Bottom to top in both forms. */
    check_layer(p, &s->layers[0], "CarPaint", 1, -1);
    check_layer(p, &s->layers[1], "Sticker", 0, 1);
    check_layer(p, &s->layers[2], "Dirt", 1, 0.3);
    const mtl_override *base = &s->layers[0].overrides[0];
    CHECK_STR(base->name.text, "base");
    check_call(base->value, "srgb", 3);
    CHECK_SPAN(p, base->span, "base: srgb(0.8, 0.01, 0.01)");
    CHECK_STR(s->layers[2].overrides[0].name.text, "amount");
    check_number(s->layers[2].overrides[0].value, 0.4);
    CHECK_SPAN(p, s->layers[2].span, "Dirt { amount: 0.4 } mask 0.3");
}

static void test_example(void)
{
    parsed p;
    parse_text(&p, example);
    CHECK(p.file != NULL);
    CHECK_EQ_INT(p.diags.errors, 0);
    CHECK_EQ_INT(p.diags.warnings, 0);
    const mtl_file *f = p.file;
    if (!f) return;
    CHECK_EQ_INT(f->source, 0);
    CHECK_EQ_INT(f->import_count, 1);
    CHECK_STR(f->imports[0].path, "Dirt.mtl");
    CHECK_SPAN(&p, f->imports[0].path_span, "\"Dirt.mtl\"");
    CHECK_SPAN(&p, f->imports[0].span, "import \"Dirt.mtl\";");
    CHECK_EQ_INT(f->material_count, 1);
    const mtl_material_decl *m = &f->materials[0];
    CHECK_STR(m->name.text, "CarPaint");
    CHECK_SPAN(&p, m->name.span, "CarPaint");
    CHECK(m->doc == NULL); /* the comment is above the import, not the material */
    CHECK(covers(&p, (mtl_span){0, m->span.offset, 18}, "material CarPaint "));
    CHECK_EQ_INT(m->span.offset + m->span.length, strstr(example, "}\n\nsurface") + 1 - example);
    check_example_params(&p, m);
    check_example_lobes(&p, m);
    CHECK_EQ_INT(f->surface_count, 2);
    if (f->surface_count == 2) {
        check_example_surface(&p, &f->surfaces[0], "McQueen");
        check_example_surface(&p, &f->surfaces[1], "SameThing");
        CHECK_SPAN(&p, f->surfaces[0].layers[1].span, "Sticker {} mask 1");
        CHECK_SPAN(&p, f->surfaces[1].layers[1].span, "Sticker mask 1");
        const mtl_span s0 = f->surfaces[0].span;
        CHECK(covers(&p, (mtl_span){0, s0.offset, 15}, "surface McQueen"));
        CHECK_EQ_INT(p.sources.items[0].text[s0.offset + s0.length - 1], ';');
        const mtl_span s1 = f->surfaces[1].span;
        CHECK_EQ_INT(s1.offset + s1.length, sizeof example - 2); /* the final '}' */
    }
    done(&p);
}

static void test_expressions(void)
{
    parsed p;
    parse_text(&p, "material M { global {\n"
                   "  a = 1 + 2 * 3;\n"
                   "  b = 1 - 2 - 3;\n"
                   "  c = -2 * 3;\n"
                   "  d = (1 + 2) * 3;\n"
                   "  e = select(ndf, ggx: 1, beckmann: 2, default: -(3));\n"
                   "  f = \"q\\\"x\\\\y\\nz\\tw\";\n"
                   "  g = --x / f();\n"
                   "} }");
    CHECK_EQ_INT(p.diags.errors, 0);
    const mtl_binding *b = p.file->materials[0].lobes[0].bindings;
    CHECK_EQ_INT(p.file->materials[0].lobes[0].binding_count, 7);
    const mtl_expr *a = b[0].value; /* 1 + (2 * 3) */
    CHECK(a->kind == MTL_EXPR_BINARY && a->u.binary.op == '+');
    CHECK(a->u.binary.rhs->kind == MTL_EXPR_BINARY && a->u.binary.rhs->u.binary.op == '*');
    CHECK_SPAN(&p, a->u.binary.rhs->span, "2 * 3");
    const mtl_expr *sub = b[1].value; /* (1 - 2) - 3 */
    CHECK(sub->u.binary.lhs->kind == MTL_EXPR_BINARY);
    check_number(sub->u.binary.rhs, 3);
    const mtl_expr *c = b[2].value; /* (-2) * 3 */
    CHECK(c->kind == MTL_EXPR_BINARY && c->u.binary.lhs->kind == MTL_EXPR_UNARY);
    CHECK_EQ_INT(c->u.binary.lhs->u.unary.op, '-');
    CHECK_SPAN(&p, c->u.binary.lhs->span, "-2");
    const mtl_expr *d = b[3].value;
    CHECK_SPAN(&p, d->span, "(1 + 2) * 3");
    CHECK_SPAN(&p, d->u.binary.lhs->span, "(1 + 2)");
    const mtl_expr *e = b[4].value;
    check_call(e, "select", 4);
    CHECK(e->u.call.args[0].name.text == NULL);
    CHECK_STR(e->u.call.args[1].name.text, "ggx");
    CHECK_SPAN(&p, e->u.call.args[2].name.span, "beckmann");
    CHECK_STR(e->u.call.args[3].name.text, "default");
    CHECK_SPAN(&p, e->u.call.args[3].value->span, "-(3)");
    const mtl_expr *f = b[5].value;
    CHECK_EQ_INT(f->kind, MTL_EXPR_STRING);
    CHECK_STR(f->u.string.text, "q\"x\\y\nz\tw");
    CHECK_EQ_INT(f->u.string.length, 9);
    const mtl_expr *g = b[6].value;
    CHECK(g->kind == MTL_EXPR_BINARY && g->u.binary.op == '/');
    CHECK(g->u.binary.lhs->kind == MTL_EXPR_UNARY &&
          g->u.binary.lhs->u.unary.operand->kind == MTL_EXPR_UNARY);
    check_call(g->u.binary.rhs, "f", 0);
    CHECK(g->u.binary.rhs->u.call.args == NULL);
    done(&p);
}

static void test_docs_and_small_forms(void)
{
    parsed p;
    parse_text(&p, "// A plain plastic.\n"
                   "//   Indented text stays.\n"
                   "  //\n"
                   "material Plastic {}\n"
                   "// Not attached: a blank line follows.\n"
                   "\n"
                   "material Bare { param float x; param color c [0, 2]; }\n"
                   "// Attached\r\n"
                   "\tmaterial Tab { }\n"
                   "/* block */ material NotFirst {}\n"
                   "surface One = Plastic;\n"
                   "surface Trailing = Bare { x: 1, c: 2, } over Tab {};\n"
                   "surface Empty { layers { } }\n");
    CHECK_EQ_INT(p.diags.errors, 0);
    const mtl_file *f = p.file;
    CHECK_EQ_INT(f->material_count, 4);
    CHECK_STR(f->materials[0].doc, "A plain plastic.\n  Indented text stays.\n");
    CHECK(f->materials[1].doc == NULL);
    CHECK_STR(f->materials[2].doc, "Attached");
    CHECK(f->materials[3].doc == NULL);
    const mtl_material_decl *bare = &f->materials[1];
    CHECK_EQ_INT(bare->param_count, 2);
    CHECK(bare->params[0].default_value == NULL && bare->params[0].range_lo == NULL);
    CHECK(bare->params[1].default_value == NULL && bare->params[1].range_hi != NULL);
    CHECK_EQ_INT(bare->lobe_count, 0);
    CHECK(bare->lobes == NULL);
    CHECK_EQ_INT(f->surface_count, 3);
    CHECK_EQ_INT(f->surfaces[0].layer_count, 1);
    CHECK_EQ_INT(f->surfaces[1].layer_count, 2);
    CHECK_STR(f->surfaces[1].layers[0].material.text, "Tab");
    CHECK_EQ_INT(f->surfaces[1].layers[1].override_count, 2);
    CHECK_EQ_INT(f->surfaces[2].layer_count, 0);
    done(&p);

    parse_text(&p, "");
    CHECK(p.file != NULL);
    CHECK_EQ_INT(p.diags.errors, 0);
    CHECK_EQ_INT(p.file->import_count + p.file->material_count + p.file->surface_count, 0);
    done(&p);
}

typedef struct error_case {
    const char *text;
    const char *message;
    uint32_t line, column;
} error_case;

static const error_case error_cases[] = {
    {"material 12 {}", "expected identifier (material name) after 'material', found number", 1, 10},
    {"material A { diffuse { diffuseGain = 1 } }", "expected ';' after binding, found '}'", 1, 40},
    {"material A {\n diffuse { x = 1; }\n",
     "expected '}' to close 'material' at line 1, found end of file", 2, 20},
    {"material A {\n diffuse {\n  x = 1;\n specular { y = 2; }\n}",
     "expected '}' to close lobe block 'diffuse' at line 2, found identifier 'specular'", 4, 2},
    {"material A {\n diffuse {\n  x = 1;\n param float y;\n}",
     "expected '}' to close lobe block 'diffuse' at line 2, found 'param'", 4, 2},
    {"material A {\n diffuse { }\nsurface S = A;",
     "expected '}' to close 'material' at line 1, found 'surface'", 3, 1},
    {"material A { diffuse { x = mix(1, 2; } }",
     "expected ')' to close 'mix(' at line 1, found ';'", 1, 36},
    {"material A { diffuse { x = f(a b); } }",
     "expected ')' to close 'f(' at line 1, found identifier 'b'", 1, 32},
    {"material A { diffuse {\n x = (1 + 2; } }", "expected ')' to close '(' at line 2, found ';'",
     2, 12},
    {"material A { param float x [0, 1; }", "expected ']' to close '[' at line 1, found ';'", 1, 33},
    {"material A { param float x [0 1]; }", "expected ',' between the range bounds, found number",
     1, 31},
    {"surface S = A { x: 1 y: 2 };",
     "expected '}' to close instance of 'A' at line 1, found identifier 'y'", 1, 22},
    {"surface S { layers { A; B } }", "expected ';' after layer, found '}'", 1, 27},
    {"surface S {\n layers { A; }", "expected '}' to close 'surface' at line 1, found end of file",
     2, 15},
    {"surface S { layers {\n A;", "expected '}' to close 'layers' at line 1, found end of file",
     2, 4},
    {"import foo;", "expected string (import path) after 'import', found identifier 'foo'", 1, 8},
    {"import \"a\"", "expected ';' after import, found end of file", 1, 11},
    {"material A { param int x; }",
     "expected type ('float', 'color' or 'enum') after 'param', found identifier 'int'", 1, 20},
    {"material A { param float 1; }",
     "expected identifier (parameter name) after 'float', found number", 1, 26},
    {"material A { param color; }",
     "expected identifier (parameter name) after 'color', found ';'", 1, 25},
    {"material A { param enum(a) 1; }",
     "expected identifier (parameter name) after 'enum(...)', found number", 1, 28},
    {"material A { param enum x; }", "expected '(' after 'enum', found identifier 'x'", 1, 25},
    {"material A { param enum(a, ) x; }", "expected identifier (enum word) after ',', found ')'",
     1, 28},
    {"material A { param enum() x; }", "expected identifier (enum word) after '(', found ')'", 1,
     25},
    {"material A { param enum(a b) x; }",
     "expected ')' to close 'enum(' at line 1, found identifier 'b'", 1, 27},
    {"material A { param float x = 1 2; }",
     "expected ';' after parameter declaration, found number", 1, 32},
    {"material A {\n param float y\n}", "expected ';' after parameter declaration, found '}'", 3,
     1},
    {"material A { diffuse x = 1; }", "expected '{' after lobe name 'diffuse', found identifier 'x'",
     1, 22},
    {"material A { diffuse { 1 = 2; } }",
     "expected identifier (parameter name) in lobe block 'diffuse', found number", 1, 24},
    {"material A { diffuse { x 2; } }", "expected '=' after 'x', found number", 1, 26},
    {"material A { diffuse { x = ; } }", "expected expression after '=', found ';'", 1, 28},
    {"material A { diffuse { x = 1 + ; } }", "expected expression after '+', found ';'", 1, 32},
    {"material A { diffuse { x = 2 * ); } }", "expected expression after '*', found ')'", 1, 32},
    {"material A { diffuse { x = \"s\" \"t\"; } }", "expected ';' after binding, found string", 1,
     32},
    {"material A { ; }", "expected 'param', a lobe block or '}' in material 'A', found ';'", 1, 14},
    {"material A ;", "expected '{' after material name 'A', found ';'", 1, 12},
    {"surface 1", "expected identifier (surface name) after 'surface', found number", 1, 9},
    {"surface S A;", "expected '=' or '{' after surface name 'S', found identifier 'A'", 1, 11},
    {"surface S = ;", "expected identifier (material name) after '=', found ';'", 1, 13},
    {"surface S = A over ;", "expected identifier (material name) after 'over', found ';'", 1, 20},
    {"surface S = A B;", "expected 'over' or ';' after layer, found identifier 'B'", 1, 15},
    {"surface S = A mask 1", "expected 'over' or ';' after layer, found end of file", 1, 21},
    {"surface S { A; }", "expected 'layers' in surface 'S', found identifier 'A'", 1, 13},
    {"surface S { layers A; }", "expected '{' after 'layers', found identifier 'A'", 1, 20},
    {"surface S { layers { 1; } }", "expected identifier (material name) in 'layers', found number",
     1, 22},
    {"surface S = A { 1: 2 };",
     "expected identifier (parameter name) in instance of 'A', found number", 1, 17},
    {"surface S = A { x 2 };", "expected ':' after parameter name 'x', found number", 1, 19},
    {"surface S = A mask ;", "expected expression after 'mask', found ';'", 1, 20},
    {"}", "expected 'import', 'material' or 'surface', found '}'", 1, 1},
    {"foo", "expected 'import', 'material' or 'surface', found identifier 'foo'", 1, 1},
    {"over", "expected 'import', 'material' or 'surface', found 'over'", 1, 1},
    {"material A { diffuse { x = 1 "
     "abcdefghijabcdefghijabcdefghijabcdefghijabcdefghij; } }",
     "expected ';' after binding, found identifier 'abcdefghijabcdefghijabcdefghijabcdefghij...'",
     1, 30},
};

static void test_error_messages(void)
{
    for (size_t i = 0; i < sizeof error_cases / sizeof error_cases[0]; i++) {
        const error_case *c = &error_cases[i];
        parsed p;
        parse_text(&p, c->text);
        CHECK(p.file != NULL);
        CHECK_MSG(p.diags.errors >= 1 && p.diags.count >= 1, "no error for: %s", c->text);
        if (p.diags.count >= 1) {
            const mtl_diag *d = &p.diags.items[0];
            uint32_t line, column;
            mtl_sources_position(&p.sources, d->span.source, d->span.offset, &line, &column);
            CHECK_MSG(strcmp(d->message, c->message) == 0, "for: %s\n  got:  %s\n  want: %s",
                      c->text, d->message, c->message);
            CHECK_MSG(line == c->line && column == c->column, "for: %s\n  at %u:%u, want %u:%u",
                      c->text, line, column, c->line, c->column);
            CHECK_EQ_INT(d->severity, MTL_SEV_ERROR);
            CHECK(d->has_span);
        }
        done(&p);
    }
}

static void test_depth_limits(void)
{
    /* 256 levels are fine, the 257th is diagnosed at its '('. */
    size_t n = 300;
    char *text = malloc(2 * n + 64);
    for (size_t levels = 256; levels <= 257; levels++) {
        size_t len = (size_t)sprintf(text, "material A { global { x = ");
        memset(text + len, '(', levels);
        len += levels;
        text[len++] = '1';
        memset(text + len, ')', levels);
        len += levels;
        len += (size_t)sprintf(text + len, "; } }");
        parsed p;
        parse_len(&p, text, len, 0);
        if (levels == 256) {
            CHECK_EQ_INT(p.diags.errors, 0);
        } else {
            CHECK_EQ_INT(p.diags.errors, 1);
            CHECK_STR(p.diags.items[0].message, "expression nested too deeply (limit 256)");
            CHECK_EQ_INT(p.diags.items[0].span.offset, 26 + 256);
        }
        done(&p);
    }
    free(text);

    /* A long operator chain makes a tall tree: bounded too. */
    size_t terms = MTL_PARSE_MAX_EXPR_HEIGHT + 10;
    text = malloc(2 * terms + 64);
    size_t len = (size_t)sprintf(text, "material A { global { x = 1");
    for (size_t i = 0; i < terms; i++) len += (size_t)sprintf(text + len, "+1");
    len += (size_t)sprintf(text + len, "; y = 2; } }");
    parsed p;
    parse_len(&p, text, len, 0);
    CHECK_EQ_INT(p.diags.errors, 1);
    CHECK_STR(p.diags.items[0].message, "expression too complex (more than 1024 levels of operators)");
    CHECK_EQ_INT(p.file->materials[0].lobes[0].binding_count, 1); /* y survives */
    done(&p);
    free(text);
}

static void test_several_errors(void)
{
    parsed p;
    parse_text(&p, "material Broken {\n"
                   "    diffuse {\n"
                   "        diffuseGain = ;\n"
                   "        diffuseColor = rgb(0.5);\n"
                   "        diffuseRoughness = 0.1\n"
                   "    }\n"
                   "    specular { specularRoughness = 0.3; }\n"
                   "}\n"
                   "material 7 { diffuse { a = 1; } }\n"
                   "material Good { clearcoat { clearcoatRoughness = 0.1; } }\n"
                   "surface S = Good over ;\n"
                   "surface T = Good;\n");
    static const char *want[] = {
        "expected expression after '=', found ';'",
        "expected ';' after binding, found '}'",
        "expected identifier (material name) after 'material', found number",
        "expected identifier (material name) after 'over', found ';'",
    };
    CHECK_EQ_INT(p.diags.errors, 4);
    for (uint32_t i = 0; i < 4 && i < p.diags.count; i++)
        CHECK_STR(p.diags.items[i].message, want[i]);
    const mtl_file *f = p.file;
    CHECK_EQ_INT(f->material_count, 2);
    CHECK_STR(f->materials[0].name.text, "Broken");
    CHECK_EQ_INT(f->materials[0].lobe_count, 2);
    CHECK_EQ_INT(f->materials[0].lobes[0].binding_count, 1); /* diffuseColor */
    CHECK_STR(f->materials[0].lobes[0].bindings[0].name.text, "diffuseColor");
    CHECK_EQ_INT(f->materials[0].lobes[1].binding_count, 1);
    CHECK_STR(f->materials[1].name.text, "Good");
    CHECK_EQ_INT(f->surface_count, 2);
    CHECK_STR(f->surfaces[1].name.text, "T");
    CHECK_EQ_INT(f->surfaces[1].layer_count, 1);
    done(&p);

    /* A lexical error is reported once; the parser recovers without a second message. */
    parse_text(&p, "material A { diffuse { x = 1 @ 2; y = 3; z = \"open; } }\n} }\nmaterial B {}");
    CHECK_EQ_INT(p.diags.errors, 2);
    CHECK_STR(p.diags.items[0].message, "invalid character '@'");
    CHECK_STR(p.diags.items[1].message, "unterminated string literal");
    CHECK_EQ_INT(p.file->material_count, 2);
    CHECK_EQ_INT(p.file->materials[0].lobes[0].binding_count, 1);
    done(&p);
}

static void test_error_cap(void)
{
    char text[4096] = "";
    for (int i = 0; i < 30; i++) strcat(text, "material A { diffuse { x = ; } }\n");
    parsed p;
    parse_len(&p, text, strlen(text), 5);
    CHECK_EQ_INT(p.diags.errors, 6); /* the sixth passes the cap and stops the parse */
    CHECK_EQ_INT(p.diags.count, 5);
    CHECK(p.file != NULL);
    CHECK(p.file->material_count <= 6);
    done(&p);

    parse_len(&p, text, strlen(text), 100);
    CHECK_EQ_INT(p.diags.errors, 30);
    CHECK_EQ_INT(p.file->material_count, 30);
    done(&p);

    /* Without diagnostics the parse still ends and returns a file. */
    mtl_sources s = {0};
    mtl_arena a = {0};
    mtl_sources_add(&s, "x", text, strlen(text));
    mtl_file *f = mtl_parse(&a, &s, 0, NULL);
    CHECK(f && f->material_count == 30);
    mtl_arena_free(&a);
    mtl_sources_free(&s);
}

static void test_out_of_memory(void)
{
    /* An arena too small for the AST: NULL, reported, nothing leaked. */
    mtl_sources s = {0};
    mtl_diags d = {0};
    mtl_sources_add(&s, "big", example, sizeof example - 1);
    for (size_t limit = 64; limit < 8192; limit *= 2) {
        mtl_arena a = {0};
        a.limit = limit;
        mtl_file *f = mtl_parse(&a, &s, 0, &d);
        CHECK(f == NULL);
        mtl_arena_free(&a);
    }
    CHECK(d.errors >= 1);
    CHECK_STR(d.items[0].message, "out of memory while parsing");
    mtl_diags_free(&d);
    mtl_sources_free(&s);
}

int main(void)
{
    test_example();
    test_expressions();
    test_docs_and_small_forms();
    test_error_messages();
    test_depth_limits();
    test_several_errors();
    test_error_cap();
    test_out_of_memory();
    return test_summary("test_parse");
}
