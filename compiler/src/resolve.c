/*
 * compiler/src/resolve.c - checking material definitions against the schema.
 *
 * For each material: unique parameter names and enum words, constant defaults
 * of the declared type inside the declared range, known lobe names (once
 * each), bindings that name a parameter of their own lobe (once each), and
 * binding expressions that fold with the parameters' defaults. The result is
 * the material's binding table, used by the lowering.
 */
#include <string.h>

#include "internal.h"

static int same_name(const mtl_name *a, const mtl_name *b)
{
    return a->length == b->length && memcmp(a->text, b->text, a->length) == 0;
}

static void report_duplicate(mtl_compiler *c, const mtl_name *now, const mtl_name *first,
                             const char *what)
{
    mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, now->span, "duplicate %s '%s'", what,
                                  now->text);
    mtl_diag_note_add(g, first->span, "'%s' was first declared here", first->text);
}

/* Fold a range bound; a range applies per channel, so it is a float. */
static int range_bound(mtl_compiler *c, const mtl_expr *e, double *out)
{
    static const expect want = {VALUE_FLOAT, MTL_ENUMSET_NONE, NULL};
    value v = eval_expr(c, e, NULL, want);
    if (v.type == VALUE_ERROR) return -1;
    if (v.type != VALUE_FLOAT) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span, "a range bound must be a float");
        return -1;
    }
    if (value_varies(&v)) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "a range bound must be a constant, not vary over the surface");
        return -1;
    }
    *out = v.v[0];
    return 0;
}

static int check_range(mtl_compiler *c, const mtl_param_decl *p, param_range *r)
{
    if (!p->range_lo) return 0;
    if (p->type == MTL_PTYPE_ENUM) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, p->range_lo->span,
                        "an enum parameter has no range");
        return -1;
    }
    if (range_bound(c, p->range_lo, &r->lo) != 0 || range_bound(c, p->range_hi, &r->hi) != 0)
        return -1;
    if (r->lo > r->hi) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, p->range_lo->span,
                        "empty range: %g is greater than %g", r->lo, r->hi);
        return -1;
    }
    r->present = 1;
    return 0;
}

static int check_enum_words(mtl_compiler *c, const mtl_param_decl *p)
{
    int status = 0;
    for (uint32_t i = 0; i < p->enum_word_count; i++)
        for (uint32_t j = 0; j < i; j++)
            if (same_name(&p->enum_words[i], &p->enum_words[j])) {
                report_duplicate(c, &p->enum_words[i], &p->enum_words[j], "enum word");
                status = -1;
            }
    return status;
}

static value default_of(const mtl_param_decl *p)
{
    value v;
    memset(&v, 0, sizeof v);
    v.type = p->type == MTL_PTYPE_FLOAT ? VALUE_FLOAT
             : p->type == MTL_PTYPE_COLOR ? VALUE_COLOR : VALUE_WORD;
    if (p->type == MTL_PTYPE_ENUM && p->enum_word_count) {
        v.text = p->enum_words[0].text;
        v.length = p->enum_words[0].length;
    }
    return v;
}

static int check_param(mtl_compiler *c, material_sym *m, uint32_t i)
{
    const mtl_param_decl *p = &m->decl->params[i];
    int status = 0;
    for (uint32_t j = 0; j < i; j++)
        if (same_name(&p->name, &m->decl->params[j].name)) {
            report_duplicate(c, &p->name, &m->decl->params[j].name, "parameter");
            status = -1;
        }
    if (p->type == MTL_PTYPE_ENUM && check_enum_words(c, p) != 0) status = -1;
    if (check_range(c, p, &m->ranges[i]) != 0) status = -1;
    m->defaults[i] = default_of(p);
    if (p->default_value) {
        expect want = {p->type == MTL_PTYPE_ENUM ? VALUE_WORD : VALUE_FLOAT, MTL_ENUMSET_NONE, p};
        value v = eval_expr(c, p->default_value, NULL, want);
        if (coerce_param(c, v, p, &m->ranges[i], p->default_value->span, &m->defaults[i]) != 0)
            status = -1;
    }
    return status;
}

static void unknown_lobe(mtl_compiler *c, const mtl_name *n)
{
    const char *cands[MTL_LOBE_COUNT];
    for (int i = 0; i < MTL_LOBE_COUNT; i++) cands[i] = mtl_lobe_name((mtl_lobe)i);
    const char *hint = compiler_suggest(n->text, n->length, cands, MTL_LOBE_COUNT);
    if (hint)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span, "unknown lobe '%s'; did you mean '%s'?",
                        n->text, hint);
    else
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span,
                        "unknown lobe '%s' (lobes: diffuse, backDiffuse, specular, "
                        "roughSpecular, clearcoat, iridescence, fuzz, subsurface, "
                        "singleScatter, glass, global, hair)", n->text);
}

static void unknown_binding(mtl_compiler *c, const mtl_name *n, mtl_lobe lobe)
{
    const char *own[MTL_PARAM_COUNT + 2], *all[MTL_PARAM_COUNT];
    uint32_t n_own = 0;
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)i);
        all[i] = info->name;
        if (info->lobe == lobe) own[n_own++] = info->name;
    }
    if (lobe != MTL_LOBE_GLOBAL) own[n_own++] = "presence";
    if (bump_binding_name(lobe)) own[n_own++] = bump_binding_name(lobe);
    const char *hint = compiler_suggest(n->text, n->length, own, n_own);
    if (!hint) hint = compiler_suggest(n->text, n->length, all, MTL_PARAM_COUNT);
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span,
                    "unknown parameter '%s' in lobe '%s'%s%s%s", n->text, mtl_lobe_name(lobe),
                    hint ? "; did you mean '" : "", hint ? hint : "", hint ? "'?" : "");
}

/* The binding's schema parameter, or -1 after a diagnostic; -2 for
 * `presence`, -3 for the lobe's `...BumpToRoughness` map. */
static int binding_target(mtl_compiler *c, const mtl_binding *b, mtl_lobe lobe)
{
    if (lobe != MTL_LOBE_GLOBAL && strcmp(b->name.text, "presence") == 0) return -2;
    const char *bump = bump_binding_name(lobe);
    if (bump && strcmp(b->name.text, bump) == 0) return -3;
    int id = mtl_param_find(b->name.text, b->name.length);
    if (id < 0) {
        unknown_binding(c, &b->name, lobe);
        return -1;
    }
    const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
    if (info->lobe != lobe && (info->lobe == MTL_LOBE_HAIR) != (lobe == MTL_LOBE_HAIR)) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, b->name.span,
                        info->lobe == MTL_LOBE_HAIR
                            ? "'%s' is a hair parameter: it belongs in a 'hair' block, not '%s'"
                            : "'%s' is a parameter of surface lobe '%s', not of 'hair'",
                        info->name,
                        info->lobe == MTL_LOBE_HAIR ? mtl_lobe_name(lobe)
                                                    : mtl_lobe_name(info->lobe));
        return -1;
    }
    if (mtl_bump_moment_of((mtl_param_id)id) >= 0) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, b->name.span,
                        "'%s' is read from a slope-moment map: bind %s = b2r(\"map.tx\") "
                        "in lobe '%s' instead", info->name,
                        bump_binding_name(info->lobe), mtl_lobe_name(info->lobe));
        return -1;
    }
    if (info->lobe != lobe) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, b->name.span,
                        "'%s' belongs to lobe '%s', not '%s'", info->name,
                        mtl_lobe_name(info->lobe), mtl_lobe_name(lobe));
        return -1;
    }
    return id;
}

static int bind(mtl_compiler *c, material_sym *m, const mtl_binding *b, mtl_lobe lobe)
{
    int id = binding_target(c, b, lobe);
    if (id == -1) return -1;
    const mtl_binding **slot = id == -2   ? &m->presence[lobe]
                               : id == -3 ? &m->bump[lobe]
                                          : &m->binding[id];
    if (*slot) {
        mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, b->name.span,
                                      "'%s' is bound twice in lobe '%s'", b->name.text,
                                      mtl_lobe_name(lobe));
        mtl_diag_note_add(g, (*slot)->name.span, "first bound here");
        return -1;
    }
    *slot = b;
    return 0;
}

static int check_lobe_block(mtl_compiler *c, material_sym *m, uint32_t index)
{
    const mtl_lobe_block *lb = &m->decl->lobes[index];
    int lobe = mtl_lobe_find(lb->lobe.text, lb->lobe.length);
    if (lobe < 0) {
        unknown_lobe(c, &lb->lobe);
        return -1;
    }
    if (m->lobe_block[lobe] >= 0) {
        const mtl_lobe_block *first = &m->decl->lobes[m->lobe_block[lobe]];
        report_duplicate(c, &lb->lobe, &first->lobe, "lobe block");
        return -1;
    }
    m->lobe_block[lobe] = (int)index;
    int status = 0;
    for (uint32_t i = 0; i < lb->binding_count; i++)
        if (bind(c, m, &lb->bindings[i], (mtl_lobe)lobe) != 0) status = -1;
    return status;
}

/* A material speaks for hair or for surface lobes, never both (a `global`
 * block goes with either): the second kind's block is an error with a note
 * at the first. */
static int check_material_kind(mtl_compiler *c, const material_sym *m)
{
    int hair = m->lobe_block[MTL_LOBE_HAIR], surface = -1;
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++)
        if (m->lobe_block[l] >= 0 && (surface < 0 || m->lobe_block[l] < surface))
            surface = m->lobe_block[l];
    if (hair < 0 || surface < 0) return 0;
    const mtl_name *later = &m->decl->lobes[hair > surface ? hair : surface].lobe;
    const mtl_name *first = &m->decl->lobes[hair > surface ? surface : hair].lobe;
    mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, later->span,
                                  "material '%s' mixes a hair block with surface lobes: a "
                                  "material speaks for hair or for surface lobes, not both",
                                  m->decl->name.text);
    mtl_diag_note_add(g, first->span, "'%s' block here", first->text);
    return -1;
}

/* Fold every binding with the defaults, so that `mtl check` finds type and
 * range errors in materials no surface uses. Warnings wait for the lowering. */
static int check_bindings_fold(mtl_compiler *c, material_sym *m)
{
    param_env env;
    if (env_build(c, m, NULL, &env) != 0) return -1;
    int status = 0;
    sym scratch[3], unit;
    c->quiet_warnings++;
    for (int id = 0; id < MTL_PARAM_COUNT; id++)
        if (m->binding[id] &&
            eval_to_schema(c, m->binding[id]->value, &env, (mtl_param_id)id, scratch) != 0)
            status = -1;
    sym moments[MTL_BUMP_MOMENTS];
    for (int l = 0; l < MTL_LOBE_COUNT; l++) {
        if (m->presence[l] &&
            eval_unit(c, m->presence[l]->value, &env, "presence", &unit) != 0)
            status = -1;
        if (m->bump[l] && eval_b2r(c, m->bump[l]->value, &env, moments) != 0) status = -1;
    }
    c->quiet_warnings--;
    return status;
}

static int alloc_tables(mtl_compiler *c, material_sym *m)
{
    uint32_t n = m->decl->param_count + 1;
    m->defaults = mtl_arena_alloc(&c->arena, n * sizeof(value));
    m->ranges = mtl_arena_alloc(&c->arena, n * sizeof(param_range));
    for (int l = 0; l < MTL_LOBE_COUNT; l++) m->lobe_block[l] = -1;
    return m->defaults && m->ranges ? 0 : -1;
}

/* Check material m once; returns 0 when its definition has no errors. */
int resolve_material(mtl_compiler *c, material_sym *m)
{
    if (m->checked) return m->ok ? 0 : -1;
    m->checked = 1;
    if (limits_check_material(c, m->decl) != 0 || alloc_tables(c, m) != 0) return -1;
    int status = 0;
    for (uint32_t i = 0; i < m->decl->param_count; i++)
        if (check_param(c, m, i) != 0) status = -1;
    for (uint32_t i = 0; i < m->decl->lobe_count; i++)
        if (check_lobe_block(c, m, i) != 0) status = -1;
    if (status == 0 && check_material_kind(c, m) != 0) status = -1;
    if (status == 0 && check_bindings_fold(c, m) != 0) status = -1;
    if (status == 0 && m->decl->lobe_count == 0 && c->diags.errors == 0)
        mtl_diag_report(&c->diags, MTL_SEV_WARNING, m->decl->name.span,
                        "material '%s' speaks for no lobe: it has no effect in a stack",
                        m->decl->name.text);
    m->ok = status == 0;
    return status;
}

/* Check every material defined in f. Returns 0 when all are fine. */
int resolve_file_materials(mtl_compiler *c, const mtl_file *f)
{
    int status = 0;
    for (uint32_t i = 0; i < f->material_count; i++) {
        const mtl_name *n = &f->materials[i].name;
        material_sym *m = compiler_find_material(c, n->text, n->length);
        if (m && m->decl == &f->materials[i] && resolve_material(c, m) != 0) status = -1;
    }
    return status;
}
