/*
 * compiler/src/lower.c - flattening a surface's layer stack into one block.
 *
 * Per lobe L, bottom to top (lang/SPEC.md, "over"): a layer that speaks for L
 * with a = mask * presence_L takes the lobe's coverage A to A' = a + (1 - a) A.
 * WEIGHT parameters are premultiplied: v' = a v_layer + (1 - a) v_below, from 0
 * below the bottom layer. Every other blendable parameter mixes with
 * w = a / A' in its blend domain (schema.h). Surface-wide enums are not
 * blended: the layers that set one must agree.
 *
 * Every slot is a sym: a constant, folded in double exactly as a constant
 * stack always was, or a pattern IR node when a mask, presence or value
 * varies over the surface; the blends of varying values are IR operations
 * (pattern_ir.c), which the surface's block stores through its program.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

/* Floor of a length before its logarithm is taken (LOG domain). */
#define LOG_DOMAIN_FLOOR 1e-6

typedef struct stack {
    mtl_params params;               /* the surface-wide enum choices */
    sym slot[MTL_PARAM_SLOTS];       /* every numeric slot's value */
    sym coverage[MTL_LOBE_COUNT];
    const mtl_binding *enum_setter[MTL_PARAM_COUNT]; /* who set a surface-wide choice */
    const mtl_layer *enum_layer[MTL_PARAM_COUNT];
    uint8_t lobe_params[MTL_LOBE_COUNT][MTL_PARAM_COUNT]; /* param ids of each lobe */
    uint32_t lobe_param_count[MTL_LOBE_COUNT];
    const mtl_layer *first_of_kind[2]; /* the first surface layer and hair layer, by
                                          mtl_block_kind; a stack has one kind only */
} stack;

/* ------------------------------------------------------ blend domains -- */

static double mix(double a, double b, double w) { return a + (b - a) * w; }

/* A microfacet roughness through its width alpha = r^2, which mixes linearly
 * (ALPHA domain; tools/study chart 3). */
static double blend_alpha(double below, double up, double w)
{
    double v = mix(below * below, up * up, w);
    return v > 0 ? sqrt(v) : 0;
}

static double blend_log(double below, double up, double w)
{
    if (below == up) return below;
    double lb = log(below > LOG_DOMAIN_FLOOR ? below : LOG_DOMAIN_FLOOR);
    double lu = log(up > LOG_DOMAIN_FLOOR ? up : LOG_DOMAIN_FLOOR);
    return exp(mix(lb, lu, w));
}

static float blend(mtl_blend domain, double below, double up, double a, double w)
{
    switch (domain) {
    case MTL_BLEND_WEIGHT: return (float)(a * up + (1 - a) * below);
    case MTL_BLEND_LINEAR: return (float)mix(below, up, w);
    case MTL_BLEND_ALPHA: return (float)blend_alpha(below, up, w);
    case MTL_BLEND_LOG: return (float)blend_log(below, up, w);
    default: return (float)up;
    }
}

static int same_sym(sym x, sym y) { return x.node == y.node && (x.node || x.k == y.k); }

/* blend() of syms: the constant formula when nothing varies, else the same
 * formula as pattern operations (WEIGHT a v_up + (1 - a) v_below is
 * mix(v_below, v_up, a); the VM's LOG has the same 1e-6 floor). */
static sym blend_sym(mtl_compiler *c, mtl_blend domain, sym below, sym up, sym a, sym w)
{
    if (!below.node && !up.node && !a.node && !w.node)
        return sym_const(blend(domain, below.k, up.k, a.k, w.k));
    switch (domain) {
    case MTL_BLEND_WEIGHT: return ir_op(c, MTL_OP_MIX, below, up, a);
    case MTL_BLEND_LINEAR: return ir_op(c, MTL_OP_MIX, below, up, w);
    case MTL_BLEND_ALPHA:
        return ir_op1(c, MTL_OP_SQRT, ir_op(c, MTL_OP_MIX, ir_op2(c, MTL_OP_MUL, below, below),
                                            ir_op2(c, MTL_OP_MUL, up, up), w));
    case MTL_BLEND_LOG:
        if (same_sym(below, up)) return below;
        return ir_op1(c, MTL_OP_EXP, ir_op(c, MTL_OP_MIX, ir_op1(c, MTL_OP_LOG, below),
                                           ir_op1(c, MTL_OP_LOG, up), w));
    default: return up;
    }
}

/* -------------------------------------------------------------- spans -- */

static void record_span(mtl_compiler *c, mtl_block *out, mtl_param_id id, mtl_span span)
{
    const mtl_source *src = &c->sources.items[span.source];
    uint32_t line, col;
    mtl_sources_position(&c->sources, span.source, span.offset, &line, &col);
    uint32_t off = mtl_block_intern(out, src->path);
    mtl_span_ref *r = &out->spans[id];
    if (off == MTL_SPAN_NONE) {
        memset(r, 0, sizeof *r);
        r->source = MTL_SPAN_NONE;
        return;
    }
    r->source = off;
    r->line = line;
    r->column = col;
    r->length = span.length;
}

/* ------------------------------------------------- surface-wide enums -- */

static void enum_word_text(const mtl_param_info *info, float index, char *buf, size_t cap)
{
    uint32_t len = 0;
    const char *w = mtl_enum_word(info->enumset, (int)index, &len);
    snprintf(buf, cap, "%.*s", (int)len, w ? w : "?");
}

static int set_surface_wide(mtl_compiler *c, stack *st, mtl_param_id id, const mtl_binding *b,
                            const mtl_layer *layer, sym word)
{
    float choice = (float)word.k; /* an enum word is always a constant */
    float now[3];
    mtl_params_get(&st->params, id, now);
    const mtl_param_info *info = mtl_param_get(id);
    if (st->enum_setter[id] && now[0] != choice) {
        char mine[32], theirs[32];
        enum_word_text(info, choice, mine, sizeof mine);
        enum_word_text(info, now[0], theirs, sizeof theirs);
        mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, b->span,
                                      "layers disagree on surface-wide '%s': '%s' here (layer "
                                      "'%s')", info->name, mine, layer->material.text);
        mtl_diag_note_add(g, st->enum_setter[id]->span, "'%s' set here (layer '%s')", theirs,
                          st->enum_layer[id]->material.text);
        return -1;
    }
    float v[3] = {choice, choice, choice};
    mtl_params_set(&st->params, id, v);
    st->enum_setter[id] = b;
    st->enum_layer[id] = layer;
    return 0;
}

/* ------------------------------------------------------------- layers -- */

/* The layer's own value of parameter id: its binding folded, the moment of
 * its slope-moment map (`moments`, NULL when the lobe has no map), or the
 * schema default. */
static int layer_value(mtl_compiler *c, const material_sym *m, const param_env *env,
                       const sym *moments, mtl_param_id id, sym out[3])
{
    const mtl_param_info *info = mtl_param_get(id);
    int moment = mtl_bump_moment_of(id);
    if (moment >= 0 && moments) {
        out[0] = out[1] = out[2] = moments[moment];
        return 0;
    }
    if (!m->binding[id]) {
        for (int i = 0; i < 3; i++) out[i] = sym_const(info->def[info->slots == 3 ? i : 0]);
        return 0;
    }
    if (eval_to_schema(c, m->binding[id]->value, env, id, out) != 0) return -1;
    if (info->blend == MTL_BLEND_NONE && out[0].node) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, m->binding[id]->value->span,
                        "'%s' is a surface-wide choice: it cannot vary over the surface",
                        info->name);
        return -1;
    }
    return 0;
}

typedef struct layer_ctx {
    const material_sym *m;
    const param_env *env;
    const mtl_layer *layer;
    sym mask;
} layer_ctx;

static void blend_param(mtl_compiler *c, stack *st, mtl_param_id id, const sym up[3], sym a,
                        sym w)
{
    const mtl_param_info *info = mtl_param_get(id);
    for (uint32_t i = 0; i < info->slots; i++) {
        sym *v = &st->slot[info->slot + i];
        *v = blend_sym(c, info->blend, *v, up[i], a, w);
    }
}

/* The coverage a' = a + (1 - a) A after a layer of coverage a, and the weight
 * w = a / A' (0 where A' is 0), exactly as constants when nothing varies. */
static void cover_sym(mtl_compiler *c, sym a, sym below, sym *cover, sym *w)
{
    if (!a.node && !below.node) {
        double A = a.k + (1 - a.k) * below.k;
        *cover = sym_const(A);
        *w = sym_const(A > 0 ? a.k / A : 0);
        return;
    }
    *cover = ir_op(c, MTL_OP_MIX, below, sym_const(1), a);
    *w = ir_op2(c, MTL_OP_DIV, a, *cover);
}

static int lower_lobe(mtl_compiler *c, stack *st, const layer_ctx *lc, mtl_lobe lobe,
                      mtl_block *out)
{
    sym presence = sym_const(1), cover, w;
    if (lc->m->presence[lobe] &&
        eval_unit(c, lc->m->presence[lobe]->value, lc->env, "presence", &presence) != 0)
        return -1;
    sym a = lc->mask.node || presence.node ? ir_op2(c, MTL_OP_MUL, lc->mask, presence)
                                           : sym_const(lc->mask.k * presence.k);
    cover_sym(c, a, st->coverage[lobe], &cover, &w);
    int status = 0;
    sym moments[MTL_BUMP_MOMENTS];
    const mtl_binding *bump = lc->m->bump[lobe];
    if (bump && eval_b2r(c, bump->value, lc->env, moments) != 0) return -1;
    for (uint32_t k = 0; k < st->lobe_param_count[lobe]; k++) {
        mtl_param_id id = (mtl_param_id)st->lobe_params[lobe][k];
        const mtl_param_info *info = mtl_param_get(id);
        sym up[3];
        if (layer_value(c, lc->m, lc->env, bump ? moments : NULL, id, up) != 0) {
            status = -1;
            continue;
        }
        const mtl_binding *b = mtl_bump_moment_of(id) >= 0 ? bump : lc->m->binding[id];
        if (info->blend == MTL_BLEND_NONE) {
            if (b && set_surface_wide(c, st, id, b, lc->layer, up[0]) != 0) status = -1;
            if (b) record_span(c, out, id, b->span);
            continue;
        }
        blend_param(c, st, id, up, a, w);
        if (a.node || a.k > 0) record_span(c, out, id, b ? b->span : lc->layer->span);
    }
    st->coverage[lobe] = cover;
    return status;
}

static material_sym *layer_material(mtl_compiler *c, const mtl_layer *layer)
{
    const mtl_name *n = &layer->material;
    material_sym *m = compiler_find_material(c, n->text, n->length);
    if (m) return m;
    const mtl_surface_decl *s = compiler_find_surface(c, n->text, n->length);
    if (s) {
        mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span,
                                      "'%s' is a surface, not a material: layers are "
                                      "instances of materials", n->text);
        mtl_diag_note_add(g, s->name.span, "surface '%s' is defined here", n->text);
        return NULL;
    }
    const char *hint = compiler_suggest_material(c, n->text, n->length);
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span, "unknown material '%s'%s%s%s", n->text,
                    hint ? "; did you mean '" : "", hint ? hint : "", hint ? "'?" : "");
    return NULL;
}

/* What mtl_compiler_layer_info reports of a layer whose mask folded to `mask`. */
static void record_layer(mtl_compiler *c, const mtl_layer *layer, sym mask,
                         mtl_layer_info *info)
{
    mtl_span at = layer->material.span;
    info->material = layer->material.text;
    info->mask = mask.node ? -1.0f : (float)mask.k;
    info->file = c->sources.items[at.source].path;
    mtl_sources_position(&c->sources, at.source, at.offset, &info->line, &info->column);
}

/* The kind of block a material's layers make: hair when it has a hair block,
 * surface when it speaks for a surface lobe, -1 when it speaks for neither
 * (only `global`, which goes in a stack of either kind). */
static int material_kind(const material_sym *m)
{
    if (m->lobe_block[MTL_LOBE_HAIR] >= 0) return MTL_BLOCK_HAIR;
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++)
        if (m->lobe_block[l] >= 0) return MTL_BLOCK_SURFACE;
    return -1;
}

/* A stack is all hair or all surface: a layer of the other kind than one
 * below it is an error at it, with a note at the first layer of that kind. */
static int check_layer_kind(mtl_compiler *c, stack *st, const mtl_layer *layer,
                            const material_sym *m)
{
    int kind = material_kind(m);
    if (kind < 0) return 0;
    const mtl_layer *other = st->first_of_kind[!kind];
    if (!other) {
        if (!st->first_of_kind[kind]) st->first_of_kind[kind] = layer;
        return 0;
    }
    mtl_diag *g = mtl_diag_report(
        &c->diags, MTL_SEV_ERROR, layer->material.span,
        "layer '%s' is %s, but this stack has %s layers: a stack is all hair or all surface",
        layer->material.text, kind == MTL_BLOCK_HAIR ? "hair" : "a surface",
        kind == MTL_BLOCK_HAIR ? "surface" : "hair");
    mtl_diag_note_add(g, other->material.span, "%s layer '%s' here",
                      kind == MTL_BLOCK_HAIR ? "surface" : "hair", other->material.text);
    return -1;
}

static int lower_layer(mtl_compiler *c, stack *st, const mtl_layer *layer, mtl_block *out,
                       mtl_layer_info *info)
{
    material_sym *m = layer_material(c, layer);
    if (!m || resolve_material(c, m) != 0 || check_layer_kind(c, st, layer, m) != 0) return -1;
    param_env env;
    layer_ctx lc = {m, &env, layer, sym_const(1.0)};
    int status = env_build(c, m, layer, &env);
    if (layer->mask && eval_unit(c, layer->mask, NULL, "mask", &lc.mask) != 0) status = -1;
    record_layer(c, layer, lc.mask, info);
    if (status != 0) return -1;
    for (int lobe = 0; lobe < MTL_LOBE_COUNT; lobe++)
        if (m->lobe_block[lobe] >= 0 && lower_lobe(c, st, &lc, (mtl_lobe)lobe, out) != 0)
            status = -1;
    return status;
}

/* ------------------------------------------------------------ surface -- */

/* Defaults, with every real lobe's weights at 0 and no coverage: nothing is
 * below the bottom layer. The global pseudo-lobe starts fully covered. */
static void stack_init(stack *st)
{
    memset(st, 0, sizeof *st);
    mtl_params_default(&st->params);
    static const float zero[3] = {0, 0, 0};
    for (int id = 0; id < MTL_PARAM_COUNT; id++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
        st->lobe_params[info->lobe][st->lobe_param_count[info->lobe]++] = (uint8_t)id;
        if (info->blend == MTL_BLEND_WEIGHT && info->lobe != MTL_LOBE_GLOBAL)
            mtl_params_set(&st->params, (mtl_param_id)id, zero);
        float v[3];
        mtl_params_get(&st->params, (mtl_param_id)id, v);
        for (uint32_t i = 0; i < info->slots; i++) st->slot[info->slot + i] = sym_const(v[i]);
    }
    for (int l = 0; l < MTL_LOBE_COUNT; l++) st->coverage[l] = sym_const(0);
    st->coverage[MTL_LOBE_GLOBAL] = sym_const(1);
}

static int surface_header(mtl_compiler *c, const mtl_surface_decl *s, mtl_block *out)
{
    mtl_block_init(out);
    if (s->name.length >= MTL_BLOCK_NAME_MAX) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, s->name.span,
                        "surface name is %u bytes long; the limit is %d", s->name.length,
                        MTL_BLOCK_NAME_MAX - 1);
        return -1;
    }
    memcpy(out->surface, s->name.text, s->name.length);
    out->surface[s->name.length] = 0;
    if (s->layer_count == 0) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, s->name.span, "surface '%s' has no layers",
                        s->name.text);
        return -1;
    }
    return 0;
}

/* Blends of in-range values stay in range, up to float rounding (a square root
 * of a sum, a logarithm); snap what rounding pushed past the documented range
 * so that every block the compiler writes validates. */
static void snap_to_ranges(mtl_params *p)
{
    for (int id = 0; id < MTL_PARAM_COUNT; id++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
        if (info->type == MTL_TYPE_ENUM) continue;
        float v[3];
        mtl_params_get(p, (mtl_param_id)id, v);
        for (uint32_t i = 0; i < info->slots; i++)
            v[i] = v[i] < info->lo ? info->lo : (v[i] > info->hi ? info->hi : v[i]);
        mtl_params_set(p, (mtl_param_id)id, v);
    }
}

/* The constants into st->params; a varying slot gets its parameter's default
 * there, or its largest value (hi) when `as_high`, which makes a lobe active
 * whenever some point can make it so. */
static void constants_into(const stack *st, int as_high, mtl_params *p)
{
    *p = st->params;
    for (int id = 0; id < MTL_PARAM_COUNT; id++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)id);
        if (info->type == MTL_TYPE_ENUM) continue;
        float v[3];
        for (uint32_t i = 0; i < info->slots; i++) {
            sym x = st->slot[info->slot + i];
            v[i] = !x.node ? (float)x.k : as_high ? info->hi : info->def[info->slots == 3 ? i : 0];
        }
        mtl_params_set(p, (mtl_param_id)id, v);
    }
}

/* The stack into the block: constants in params, the varying slots of lobes
 * that can be active into the program; a varying slot of a lobe that is off
 * everywhere is dropped (its lobe is never set up). */
static int finish_block(mtl_compiler *c, stack *st, mtl_block *out)
{
    mtl_params high;
    constants_into(st, 1, &high);
    uint32_t can_be_active = mtl_block_kind_active(out->kind, &high);
    for (int s = 0; s < MTL_PARAM_SLOTS; s++) {
        const mtl_param_info *info = mtl_param_get((mtl_param_id)mtl_param_of_slot((uint32_t)s));
        if (st->slot[s].node && info->lobe != MTL_LOBE_GLOBAL &&
            !(can_be_active & (1u << info->lobe)))
            st->slot[s] = sym_const(info->def[info->slots == 3 ? (uint32_t)s - info->slot : 0]);
    }
    constants_into(st, 0, &out->params);
    snap_to_ranges(&out->params);
    int status = ir_emit(c, st->slot, out);
    out->active_lobes =
        mtl_block_kind_active(out->kind, &out->params) | mtl_program_lobes(&out->program);
    return status;
}

/* Flatten surface s into *out and record its layers. Returns 0, or -1 after
 * diagnostics. */
int lower_surface(mtl_compiler *c, const mtl_surface_decl *s, mtl_block *out)
{
    c->layers = NULL;
    c->layer_count = 0;
    c->surface_span = s->name.span;
    if (limits_check_surface(c, s) != 0 || surface_header(c, s, out) != 0) return -1;
    stack *st = mtl_arena_alloc(&c->arena, sizeof *st);
    mtl_layer_info *layers = mtl_arena_alloc(&c->arena, s->layer_count * sizeof *layers);
    if (!st || !layers) return -1;
    stack_init(st);
    int status = 0;
    for (uint32_t i = 0; i < s->layer_count; i++)
        if (lower_layer(c, st, &s->layers[i], out, &layers[i]) != 0) status = -1;
    c->layers = layers;
    c->layer_count = s->layer_count;
    out->kind = st->first_of_kind[MTL_BLOCK_HAIR] ? MTL_BLOCK_HAIR : MTL_BLOCK_SURFACE;
    if (status == 0) return finish_block(c, st, out);
    constants_into(st, 0, &out->params); /* what was folded, for callers that look */
    snap_to_ranges(&out->params);
    out->active_lobes = mtl_block_kind_active(out->kind, &out->params);
    return status;
}
