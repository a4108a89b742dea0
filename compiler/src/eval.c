/*
 * compiler/src/eval.c - folding expressions to constants, with types.
 *
 * Arithmetic is done in double and every result is checked: nothing folds to
 * NaN or Inf (an error says which operation did), and -0.0 keeps its sign.
 * Values reach a 32-bit block slot only through eval_to_schema, which checks
 * the schema's hard range (error) and documented range (warning, clamped).
 */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

static value error_value(void)
{
    value v;
    memset(&v, 0, sizeof v);
    v.type = VALUE_ERROR;
    return v;
}

static value float_value(double x)
{
    value v = error_value();
    v.type = VALUE_FLOAT;
    v.v[0] = v.v[1] = v.v[2] = x;
    return v;
}

static value color_value(double r, double g, double b)
{
    value v = float_value(r);
    v.type = VALUE_COLOR;
    v.v[1] = g;
    v.v[2] = b;
    return v;
}

static const expect want_number = {VALUE_FLOAT, MTL_ENUMSET_NONE, NULL};

static const char *type_name(value_type t)
{
    switch (t) {
    case VALUE_FLOAT: return "a float";
    case VALUE_COLOR: return "a color";
    case VALUE_WORD: return "an enum word";
    case VALUE_STRING: return "a string";
    case VALUE_VEC2: return "a 2-vector (uv)";
    default: return "an invalid value";
    }
}

static value fail(mtl_compiler *c, mtl_span span, const char *msg)
{
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "%s", msg);
    return error_value();
}

/* The value, or an error when a channel is not finite. */
static value check_finite(mtl_compiler *c, value v, mtl_span span, const char *what)
{
    for (int i = 0; i < 3; i++) {
        if (v.node[i]) continue; /* varies: the VM keeps it finite */
        if (isnan(v.v[i]))
            return mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "%s is not a number", what),
                   error_value();
        if (isinf(v.v[i]))
            return mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "%s overflows to infinity",
                                   what),
                   error_value();
    }
    return v;
}

static int is_numeric(value v)
{
    return v.type == VALUE_FLOAT || v.type == VALUE_COLOR || v.type == VALUE_VEC2;
}

/* ------------------------------------------------ channels and nodes -- */

/* Channel i of v as a scalar of the pattern IR. */
static sym chan(const value *v, int i)
{
    sym x = {v->node[i], v->node[i] ? 0.0 : v->v[i]};
    return x;
}

static void set_chan(value *v, int i, sym x)
{
    v->node[i] = x.node;
    v->v[i] = x.node ? 0.0 : x.k;
}

/* Non-zero when some channel of v varies per shading point. */
int value_varies(const value *v)
{
    return v->node[0] || v->node[1] || v->node[2];
}

/* Channels an operation computes for a result of type t; a float's one
 * channel is copied to the other two, a 2-vector's third is 0. */
static int channels_of(value_type t)
{
    return t == VALUE_COLOR ? 3 : t == VALUE_VEC2 ? 2 : 1;
}

static void finish_channels(value *v)
{
    if (v->type == VALUE_FLOAT) {
        for (int i = 1; i < 3; i++) v->v[i] = v->v[0], v->node[i] = v->node[0];
    } else if (v->type == VALUE_VEC2) {
        v->v[2] = 0;
        v->node[2] = 0;
    }
}

/* The type of an operation on args: a colour or 2-vector when one is, a float
 * otherwise; a colour with a 2-vector is an error. */
static value_type result_type(mtl_compiler *c, const mtl_expr *at, const value *args, uint32_t n)
{
    int color = 0, vec2 = 0;
    for (uint32_t i = 0; i < n; i++) {
        color |= args[i].type == VALUE_COLOR;
        vec2 |= args[i].type == VALUE_VEC2;
    }
    if (color && vec2) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, at->span,
                        "cannot combine a color with a 2-vector (uv); select a channel "
                        "(uv.x, uv.y)");
        return VALUE_ERROR;
    }
    return color ? VALUE_COLOR : vec2 ? VALUE_VEC2 : VALUE_FLOAT;
}

static value typed_value(value_type t)
{
    value v = error_value();
    v.type = t;
    return v;
}

static value need_numeric(mtl_compiler *c, value v, mtl_span span)
{
    if (v.type == VALUE_ERROR || is_numeric(v)) return v;
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "expected a number or color here, found %s",
                    type_name(v.type));
    return error_value();
}

/* ------------------------------------------------------- identifiers -- */

static int env_find(const param_env *env, const char *name, uint32_t len)
{
    if (!env) return -1;
    for (uint32_t i = 0; i < env->material->param_count; i++) {
        const mtl_name *n = &env->material->params[i].name;
        if (n->length == len && memcmp(n->text, name, len) == 0) return (int)i;
    }
    return -1;
}

static value eval_ident(mtl_compiler *c, const mtl_expr *e, const param_env *env, expect want)
{
    const mtl_name *n = &e->u.ident;
    int i = env_find(env, n->text, n->length);
    if (i >= 0) return env->values[i];
    if (want.type == VALUE_WORD) {
        value v = error_value();
        v.type = VALUE_WORD;
        v.text = n->text;
        v.length = n->length;
        return v;
    }
    if (n->length == 2 && memcmp(n->text, "uv", 2) == 0) { /* the surface coordinates */
        value uv = typed_value(VALUE_VEC2);
        set_chan(&uv, 0, ir_input(c, MTL_REG_U));
        set_chan(&uv, 1, ir_input(c, MTL_REG_V));
        return uv;
    }
    const char *cands[256] = {NULL};
    uint32_t count = 0;
    for (uint32_t k = 0; env && k < env->material->param_count && count < 256; k++)
        cands[count++] = env->material->params[k].name.text;
    const char *hint = compiler_suggest(n->text, n->length, cands, count);
    if (hint)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "unknown name '%s'; did you mean '%s'?", n->text, hint);
    else if (env)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "unknown name '%s': not a parameter of material '%s'", n->text,
                        env->material->name.text);
    else
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "unknown name '%s': only constants are allowed here", n->text);
    return error_value();
}

/* ---------------------------------------------------------- operators -- */

static value eval_unary(mtl_compiler *c, const mtl_expr *e, const param_env *env)
{
    value v = need_numeric(c, eval_expr(c, e->u.unary.operand, env, want_number),
                           e->u.unary.operand->span);
    if (v.type == VALUE_ERROR) return v;
    for (int i = 0; i < 3; i++) {
        if (v.node[i])
            set_chan(&v, i, ir_op1(c, MTL_OP_NEG, chan(&v, i)));
        else
            v.v[i] = -v.v[i];
    }
    return v;
}

static double apply_op(char op, double a, double b)
{
    switch (op) {
    case '+': return a + b;
    case '-': return a - b;
    case '*': return a * b;
    default: return a / b;
    }
}

static value eval_binary(mtl_compiler *c, const mtl_expr *e, const param_env *env)
{
    const mtl_expr *l = e->u.binary.lhs, *r = e->u.binary.rhs;
    value a = need_numeric(c, eval_expr(c, l, env, want_number), l->span);
    value b = need_numeric(c, eval_expr(c, r, env, want_number), r->span);
    if (a.type == VALUE_ERROR || b.type == VALUE_ERROR) return error_value();
    value pair[2] = {a, b};
    value out = typed_value(result_type(c, e, pair, 2));
    if (out.type == VALUE_ERROR) return out;
    static const mtl_opcode ops[4] = {MTL_OP_ADD, MTL_OP_SUB, MTL_OP_MUL, MTL_OP_DIV};
    char op = e->u.binary.op;
    for (int i = 0; i < channels_of(out.type); i++) {
        if (op == '/' && !b.node[i] && b.v[i] == 0.0)
            return fail(c, r->span, "division by zero");
        if (!a.node[i] && !b.node[i])
            out.v[i] = apply_op(op, a.v[i], b.v[i]);
        else
            set_chan(&out, i, ir_op2(c, ops[op == '+' ? 0 : op == '-' ? 1 : op == '*' ? 2 : 3],
                                     chan(&a, i), chan(&b, i)));
    }
    finish_channels(&out);
    return check_finite(c, out, e->span, "the result of this operation");
}

/* ---------------------------------------------------------- builtins -- */

typedef value (*builtin_fn)(mtl_compiler *c, const mtl_expr *call, value *args);

typedef struct builtin {
    const char *name;
    uint32_t min_args, max_args;
    builtin_fn fn;
} builtin;

static value make_rgb(mtl_compiler *c, const mtl_expr *call, value *args)
{
    uint32_t n = call->u.call.arg_count;
    if (n == 2) return fail(c, call->span, "rgb() and srgb() take 1 or 3 arguments, got 2");
    for (uint32_t i = 0; i < n; i++)
        if (args[i].type != VALUE_FLOAT)
            return mtl_diag_report(&c->diags, MTL_SEV_ERROR, call->u.call.args[i].value->span,
                                   "expected a float channel, found %s",
                                   type_name(args[i].type)),
                   error_value();
    value out = color_value(0, 0, 0);
    for (int i = 0; i < 3; i++) set_chan(&out, i, chan(&args[n == 1 ? 0 : i], 0));
    return out;
}

static int color_ready(mtl_compiler *c, mtl_span span)
{
    if (c->color) return 1;
    mtl_error err = {{0}};
    if (!c->color_failed && mtl_color_config_create(c->ocio_config, &c->color, &err) == 0)
        return 1;
    if (!c->color_failed)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "cannot convert srgb(): %s",
                        err.message);
    c->color_failed = 1;
    return 0;
}

static value make_srgb(mtl_compiler *c, const mtl_expr *call, value *args)
{
    value v = make_rgb(c, call, args);
    if (v.type == VALUE_ERROR) return v;
    if (value_varies(&v))
        return fail(c, call->span, "srgb() takes constant values (a colour that varies in "
                                   "sRGB is a texture with colorspace: \"srgb_texture\")");
    if (!color_ready(c, call->span)) return error_value();
    float rgb[3] = {(float)v.v[0], (float)v.v[1], (float)v.v[2]};
    mtl_error err = {{0}};
    if (mtl_color_convert(c->color, "srgb_texture", mtl_color_working_space(), rgb, 1, &err) != 0)
        return mtl_diag_report(&c->diags, MTL_SEV_ERROR, call->span, "srgb(): %s", err.message),
               error_value();
    return check_finite(c, color_value(rgb[0], rgb[1], rgb[2]), call->span, "srgb()");
}

static value require_numbers(mtl_compiler *c, const mtl_expr *call, value *args)
{
    for (uint32_t i = 0; i < call->u.call.arg_count; i++)
        if (need_numeric(c, args[i], call->u.call.args[i].value->span).type == VALUE_ERROR)
            return error_value();
    return float_value(0);
}

/* The result of a channel-wise builtin: its type from the arguments, every
 * channel folded by `fold` when all its arguments are constants, else the
 * pattern op `op`. fold returns 0, or -1 after reporting an error. */
typedef int (*fold_fn)(mtl_compiler *c, const mtl_expr *call, const double *x, double *out);

static value channelwise(mtl_compiler *c, const mtl_expr *call, value *args, uint32_t n,
                         mtl_opcode op, fold_fn fold_channel, const char *what)
{
    if (require_numbers(c, call, args).type == VALUE_ERROR) return error_value();
    value out = typed_value(result_type(c, call, args, n));
    if (out.type == VALUE_ERROR) return out;
    for (int i = 0; i < channels_of(out.type); i++) {
        double x[3] = {0, 0, 0};
        sym in[3] = {sym_const(0), sym_const(0), sym_const(0)};
        int varies = 0;
        for (uint32_t k = 0; k < n; k++) {
            x[k] = args[k].v[i];
            in[k] = chan(&args[k], i);
            varies |= args[k].node[i] != 0;
        }
        if (varies) {
            set_chan(&out, i, ir_op(c, op, in[0], in[1], in[2]));
        } else if (fold_channel(c, call, x, &out.v[i]) != 0) {
            return error_value();
        }
    }
    finish_channels(&out);
    return check_finite(c, out, call->span, what);
}

static int fold_mix(mtl_compiler *c, const mtl_expr *call, const double *x, double *out)
{
    *out = x[0] + (x[1] - x[0]) * x[2];
    return 0;
}

static int fold_clamp(mtl_compiler *c, const mtl_expr *call, const double *x, double *out)
{
    *out = x[0] < x[1] ? x[1] : (x[0] > x[2] ? x[2] : x[0]);
    return 0;
}

static int fold_min(mtl_compiler *c, const mtl_expr *call, const double *x, double *out)
{
    *out = x[0] < x[1] ? x[0] : x[1];
    return 0;
}

static int fold_max(mtl_compiler *c, const mtl_expr *call, const double *x, double *out)
{
    *out = x[0] > x[1] ? x[0] : x[1];
    return 0;
}

static int fold_pow(mtl_compiler *c, const mtl_expr *call, const double *x, double *out)
{
    if (x[0] == 0.0 && x[1] < 0.0)
        return fail(c, call->span, "pow() of 0 to a negative power"), -1;
    if (x[0] < 0.0 && x[1] != floor(x[1]))
        return fail(c, call->span,
                    "pow() of a negative number to a fractional power is not a real number"),
               -1;
    *out = pow(x[0], x[1]);
    return 0;
}

/* smoothstep(e0, e1, x): 0 below e0, 1 above e1, 3t^2 - 2t^3 between. */
static int fold_smoothstep(mtl_compiler *c, const mtl_expr *call, const double *x, double *out)
{
    if (x[0] == x[1]) {
        *out = x[2] >= x[0] ? 1 : 0;
        return 0;
    }
    double t = (x[2] - x[0]) / (x[1] - x[0]);
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    *out = t * t * (3 - 2 * t);
    return 0;
}

static value eval_mix(mtl_compiler *c, const mtl_expr *call, value *args)
{
    return channelwise(c, call, args, 3, MTL_OP_MIX, fold_mix, "mix()");
}

static value eval_clamp(mtl_compiler *c, const mtl_expr *call, value *args)
{
    return channelwise(c, call, args, 3, MTL_OP_CLAMP, fold_clamp, "clamp()");
}

static value eval_min(mtl_compiler *c, const mtl_expr *call, value *args)
{
    return channelwise(c, call, args, 2, MTL_OP_MIN, fold_min, "min()");
}

static value eval_max(mtl_compiler *c, const mtl_expr *call, value *args)
{
    return channelwise(c, call, args, 2, MTL_OP_MAX, fold_max, "max()");
}

static value eval_pow(mtl_compiler *c, const mtl_expr *call, value *args)
{
    return channelwise(c, call, args, 2, MTL_OP_POW, fold_pow, "pow()");
}

static value eval_smoothstep(mtl_compiler *c, const mtl_expr *call, value *args)
{
    return channelwise(c, call, args, 3, MTL_OP_SMOOTHSTEP, fold_smoothstep, "smoothstep()");
}

/* Relative luminance Y of a working-space (lin_rec709) colour: the Rec. 709
 * weights (ITU-R BT.709-6, item 3.2), exact for Rec. 709 primaries. */
static const double luminance_weight[3] = {0.2126, 0.7152, 0.0722};

static value eval_luminance(mtl_compiler *c, const mtl_expr *call, value *args)
{
    if (args[0].type == VALUE_FLOAT) return args[0]; /* a grey is its own luminance */
    if (args[0].type != VALUE_COLOR)
        return mtl_diag_report(&c->diags, MTL_SEV_ERROR, call->u.call.args[0].value->span,
                               "luminance() takes a color, found %s", type_name(args[0].type)),
               error_value();
    value out = float_value(0);
    if (!value_varies(&args[0])) {
        out.v[0] = luminance_weight[0] * args[0].v[0] + luminance_weight[1] * args[0].v[1] +
                   luminance_weight[2] * args[0].v[2];
    } else {
        sym y = sym_const(0);
        for (int i = 0; i < 3; i++)
            y = ir_op2(c, MTL_OP_ADD, y,
                       ir_op2(c, MTL_OP_MUL, chan(&args[0], i), sym_const(luminance_weight[i])));
        set_chan(&out, 0, y);
    }
    finish_channels(&out);
    return out;
}

static const builtin builtins[] = {
    {"rgb", 1, 3, make_rgb},         {"srgb", 1, 3, make_srgb},
    {"mix", 3, 3, eval_mix},         {"clamp", 3, 3, eval_clamp},
    {"min", 2, 2, eval_min},         {"max", 2, 2, eval_max},
    {"pow", 2, 2, eval_pow},         {"smoothstep", 3, 3, eval_smoothstep},
    {"luminance", 1, 1, eval_luminance},
};

#define BUILTIN_COUNT (sizeof builtins / sizeof builtins[0])

/* ------------------------------------------------------------ select -- */

/* The words of the enum `sel` was drawn from, or NULL when unknown. */
static const mtl_param_decl *selector_param(const mtl_expr *sel, const param_env *env)
{
    if (sel->kind != MTL_EXPR_IDENT) return NULL;
    int i = env_find(env, sel->u.ident.text, sel->u.ident.length);
    return i >= 0 && env->material->params[i].type == MTL_PTYPE_ENUM ? &env->material->params[i]
                                                                     : NULL;
}

static int word_in(const mtl_param_decl *p, const char *w, uint32_t len)
{
    for (uint32_t i = 0; i < p->enum_word_count; i++)
        if (p->enum_words[i].length == len && memcmp(p->enum_words[i].text, w, len) == 0)
            return 1;
    return 0;
}

static int select_covers(mtl_compiler *c, const mtl_expr *e, const mtl_param_decl *p, int has_default)
{
    int ok = 1;
    for (uint32_t i = 1; i < e->u.call.arg_count; i++) {
        const mtl_name *n = &e->u.call.args[i].name;
        if (n->text && strcmp(n->text, "default") != 0 && !word_in(p, n->text, n->length)) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span,
                            "'%s' is not a word of enum parameter '%s'", n->text, p->name.text);
            ok = 0;
        }
    }
    for (uint32_t w = 0; !has_default && w < p->enum_word_count; w++) {
        int found = 0;
        for (uint32_t i = 1; i < e->u.call.arg_count; i++) {
            const mtl_name *n = &e->u.call.args[i].name;
            if (n->text && n->length == p->enum_words[w].length &&
                memcmp(n->text, p->enum_words[w].text, n->length) == 0)
                found = 1;
        }
        if (!found) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                            "select() has no case for '%s' and no default", p->enum_words[w].text);
            ok = 0;
        }
    }
    return ok;
}

static value eval_select(mtl_compiler *c, const mtl_expr *e, const param_env *env, expect want)
{
    if (e->u.call.arg_count < 2 || e->u.call.args[0].name.text)
        return fail(c, e->span, "select() takes an enum parameter, then word: value cases");
    const mtl_expr *sel = e->u.call.args[0].value;
    const mtl_param_decl *p = selector_param(sel, env);
    if (!p) return fail(c, sel->span, "the first argument of select() must be an enum parameter");
    value key = eval_expr(c, sel, env, want);
    int has_default = 0, ok = 1;
    value chosen = error_value(), fallback = error_value();
    for (uint32_t i = 1; i < e->u.call.arg_count; i++) {
        const mtl_arg *a = &e->u.call.args[i];
        if (!a->name.text) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->value->span,
                            "select() cases are written 'word: value'");
            ok = 0;
            continue;
        }
        value v = eval_expr(c, a->value, env, want);
        if (v.type == VALUE_ERROR) ok = 0;
        if (strcmp(a->name.text, "default") == 0) {
            has_default = 1;
            fallback = v;
        } else if (key.type == VALUE_WORD && key.length == a->name.length &&
                   memcmp(key.text, a->name.text, key.length) == 0) {
            chosen = v;
        }
    }
    if (!select_covers(c, e, p, has_default) || !ok || key.type == VALUE_ERROR) return error_value();
    return chosen.type != VALUE_ERROR ? chosen : fallback;
}

/* ------------------------------------------------------------- calls -- */

static const builtin *find_builtin(const mtl_name *n)
{
    for (size_t i = 0; i < BUILTIN_COUNT; i++)
        if (strcmp(builtins[i].name, n->text) == 0) return &builtins[i];
    return NULL;
}

static value unknown_function(mtl_compiler *c, const mtl_name *n)
{
    const char *cands[BUILTIN_COUNT + 2];
    for (size_t i = 0; i < BUILTIN_COUNT; i++) cands[i] = builtins[i].name;
    cands[BUILTIN_COUNT] = "select";
    cands[BUILTIN_COUNT + 1] = "texture";
    const char *hint = compiler_suggest(n->text, n->length, cands, BUILTIN_COUNT + 2);
    if (hint)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span,
                        "unknown function '%s'; did you mean '%s'?", n->text, hint);
    else
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, n->span, "unknown function '%s'", n->text);
    return error_value();
}

static value eval_call(mtl_compiler *c, const mtl_expr *e, const param_env *env, expect want)
{
    const mtl_name *n = &e->u.call.callee;
    if (strcmp(n->text, "select") == 0) return eval_select(c, e, env, want);
    if (strcmp(n->text, "texture") == 0) return eval_texture(c, e, env);
    if (strcmp(n->text, "b2r") == 0) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "b2r() is a slope-moment map, not a value: it is only the whole value "
                        "of specularBumpToRoughness, roughSpecularBumpToRoughness or "
                        "clearcoatBumpToRoughness");
        return error_value();
    }
    const builtin *b = find_builtin(n);
    if (!b) return unknown_function(c, n);
    uint32_t argc = e->u.call.arg_count;
    if (argc < b->min_args || argc > b->max_args) {
        if (b->min_args == b->max_args)
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span, "%s() takes %u arguments, got %u",
                            b->name, b->min_args, argc);
        else
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                            "%s() takes %u to %u arguments, got %u", b->name, b->min_args,
                            b->max_args, argc);
        return error_value();
    }
    value args[3];
    int ok = 1;
    for (uint32_t i = 0; i < argc; i++) {
        const mtl_arg *a = &e->u.call.args[i];
        if (a->name.text) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->name.span,
                            "%s() takes no named arguments", b->name);
            ok = 0;
        }
        args[i] = eval_expr(c, a->value, env, want_number);
        if (args[i].type == VALUE_ERROR) ok = 0;
    }
    return ok ? b->fn(c, e, args) : error_value();
}

/* ---------------------------------------------------------- channels -- */

/* Channel k of v as a float. */
static value channel_value(value v, int k)
{
    value out = float_value(0);
    set_chan(&out, 0, chan(&v, k));
    finish_channels(&out);
    return out;
}

/* x.name: r g b of a colour, x y of a 2-vector. */
static value eval_member(mtl_compiler *c, const mtl_expr *e, const param_env *env)
{
    const mtl_name *m = &e->u.member.member;
    value v = eval_expr(c, e->u.member.operand, env, want_number);
    if (v.type == VALUE_ERROR) return v;
    static const char *const names[2] = {"rgb", "xy"};
    if (v.type != VALUE_COLOR && v.type != VALUE_VEC2)
        return mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->u.member.operand->span,
                               "'.%s' selects a channel, but this is %s (channels belong to "
                               "colors: .r .g .b, and to uv: .x .y)", m->text, type_name(v.type)),
               error_value();
    const char *set = names[v.type == VALUE_VEC2];
    const char *at = m->length == 1 ? strchr(set, m->text[0]) : NULL;
    if (!at)
        return mtl_diag_report(&c->diags, MTL_SEV_ERROR, m->span,
                               "%s has no channel '%s' (its channels are %s)", type_name(v.type),
                               m->text, v.type == VALUE_VEC2 ? ".x .y" : ".r .g .b"),
               error_value();
    return channel_value(v, (int)(at - set));
}

/* x[i]: channel i (a constant whole number) of a colour or 2-vector. */
static value eval_index(mtl_compiler *c, const mtl_expr *e, const param_env *env)
{
    value v = eval_expr(c, e->u.index.operand, env, want_number);
    value i = eval_expr(c, e->u.index.index, env, want_number);
    if (v.type == VALUE_ERROR || i.type == VALUE_ERROR) return error_value();
    int n = v.type == VALUE_COLOR ? 3 : v.type == VALUE_VEC2 ? 2 : 0;
    if (!n)
        return mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->u.index.operand->span,
                               "[ ] selects a channel, but this is %s", type_name(v.type)),
               error_value();
    if (i.type != VALUE_FLOAT || value_varies(&i) || i.v[0] != floor(i.v[0]) || i.v[0] < 0 ||
        i.v[0] >= n)
        return mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->u.index.index->span,
                               "a channel index of %s is a constant 0 to %d", type_name(v.type),
                               n - 1),
               error_value();
    return channel_value(v, (int)i.v[0]);
}

/* Fold `e` in the parameter environment `env` (NULL: constants only). Errors
 * are reported and give VALUE_ERROR. */
value eval_expr(mtl_compiler *c, const mtl_expr *e, const param_env *env, expect want)
{
    switch (e->kind) {
    case MTL_EXPR_NUMBER: return check_finite(c, float_value(e->u.number), e->span, "this number");
    case MTL_EXPR_STRING: {
        value v = error_value();
        v.type = VALUE_STRING;
        v.text = e->u.string.text;
        v.length = e->u.string.length;
        return v;
    }
    case MTL_EXPR_IDENT: return eval_ident(c, e, env, want);
    case MTL_EXPR_UNARY: return eval_unary(c, e, env);
    case MTL_EXPR_BINARY: return eval_binary(c, e, env);
    case MTL_EXPR_CALL: return eval_call(c, e, env, want);
    case MTL_EXPR_MEMBER: return eval_member(c, e, env);
    case MTL_EXPR_INDEX: return eval_index(c, e, env);
    }
    return error_value();
}

/* ------------------------------------------------ into schema slots -- */

static int schema_word(mtl_compiler *c, value v, const mtl_param_info *info, mtl_span span,
                       float out[3])
{
    int idx = v.type == VALUE_WORD ? mtl_enum_find(info->enumset, v.text, v.length) : -1;
    if (idx >= 0) {
        out[0] = out[1] = out[2] = (float)idx;
        return 0;
    }
    char words[160] = "", copies[8][32];
    const char *cands[8];
    int n = mtl_enum_word_count(info->enumset);
    for (int i = 0; i < n && i < 8; i++) {
        uint32_t len;
        const char *w = mtl_enum_word(info->enumset, i, &len);
        size_t used = strlen(words);
        snprintf(words + used, sizeof words - used, "%s%.*s", i ? ", " : "", (int)len, w);
        snprintf(copies[i], sizeof copies[i], "%.*s", (int)len, w);
        cands[i] = copies[i];
    }
    if (v.type != VALUE_WORD) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "'%s' takes one of %s, found %s",
                        info->name, words, type_name(v.type));
        return -1;
    }
    const char *hint = compiler_suggest(v.text, v.length, cands, (uint32_t)(n < 8 ? n : 8));
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                    "'%.*s' is not a value of '%s' (one of %s)%s%s%s", (int)v.length, v.text,
                    info->name, words, hint ? "; did you mean '" : "", hint ? hint : "",
                    hint ? "'?" : "");
    return -1;
}

/* The hard range of the constant channels: impossible values are errors. */
static int schema_hard_ok(mtl_compiler *c, const mtl_param_info *info, const value *v, int n,
                          mtl_span span)
{
    for (int i = 0; i < n; i++) {
        if (v->node[i]) continue;
        double x = v->v[i];
        if (fabs(x) > FLT_MAX) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                            "'%s' = %g is too large for a 32-bit float", info->name, x);
            return 0;
        }
        if ((info->hard == MTL_HARD_POSITIVE && !(x > 0)) ||
            (info->hard == MTL_HARD_NONNEG && x < 0)) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "'%s' must be %s, got %g",
                            info->name, info->hard == MTL_HARD_POSITIVE ? "> 0" : ">= 0", x);
            return 0;
        }
    }
    return 1;
}

/* Clamp every channel into [lo, hi]: a constant with a warning, a varying one
 * by a clamp in the pattern program (the documented range lies inside the
 * hard range, so a clamped varying value is always possible). */
static void clamp_channels(mtl_compiler *c, const char *name, double lo, double hi, value *v,
                           int n, mtl_span span)
{
    int clamped = 0;
    double was = 0;
    for (int i = 0; i < n; i++) {
        if (v->node[i]) {
            set_chan(v, i, ir_op(c, MTL_OP_CLAMP, chan(v, i), sym_const(lo), sym_const(hi)));
        } else if (v->v[i] < lo || v->v[i] > hi) {
            if (!clamped) was = v->v[i];
            clamped = 1;
            v->v[i] = v->v[i] < lo ? lo : hi;
        }
    }
    if (clamped && !c->quiet_warnings)
        mtl_diag_report(&c->diags, MTL_SEV_WARNING, span,
                        "'%s' = %g is outside its range [%g, %g]; clamped", name, was, lo, hi);
}

/* Fold `e` into the slots of schema parameter `id`: type check, hard range
 * (error), documented range (warning, clamped); a channel that varies comes
 * back as a pattern node, clamped to the range. Returns 0, or -1 on error. */
int eval_to_schema(mtl_compiler *c, const mtl_expr *e, const param_env *env, mtl_param_id id,
                   sym out[3])
{
    const mtl_param_info *info = mtl_param_get(id);
    expect want = {VALUE_FLOAT, info->enumset, NULL};
    if (info->type == MTL_TYPE_ENUM) want.type = VALUE_WORD;
    if (info->type == MTL_TYPE_COLOR) want.type = VALUE_COLOR;
    value v = eval_expr(c, e, env, want);
    if (v.type == VALUE_ERROR) return -1;
    if (info->type == MTL_TYPE_ENUM) {
        float word[3];
        if (schema_word(c, v, info, e->span, word) != 0) return -1;
        for (int i = 0; i < 3; i++) out[i] = sym_const(word[i]);
        return 0;
    }
    if (v.type == VALUE_VEC2 || !is_numeric(v) ||
        (info->type == MTL_TYPE_FLOAT && v.type == VALUE_COLOR)) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span, "'%s' is %s, found %s", info->name,
                        info->type == MTL_TYPE_FLOAT ? "a float" : "a color", type_name(v.type));
        return -1;
    }
    int n = info->type == MTL_TYPE_COLOR ? 3 : 1;
    if (!schema_hard_ok(c, info, &v, n, e->span)) return -1;
    clamp_channels(c, info->name, info->lo, info->hi, &v, n, e->span);
    for (int i = 0; i < 3; i++) {
        sym x = chan(&v, n == 3 ? i : 0);
        out[i] = x.node ? x : sym_const((float)x.k);
    }
    return 0;
}

/* Fold `e` to a float in [0, 1] (`what` names it in messages); outside the
 * range is a warning and clamped, a varying value is clamped by the program.
 * Returns 0, or -1 on error. */
int eval_unit(mtl_compiler *c, const mtl_expr *e, const param_env *env, const char *what,
              sym *out)
{
    value v = eval_expr(c, e, env, want_number);
    if (v.type == VALUE_ERROR) return -1;
    if (v.type != VALUE_FLOAT) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span, "%s is a float, found %s", what,
                        type_name(v.type));
        return -1;
    }
    if (v.node[0]) {
        *out = ir_op(c, MTL_OP_CLAMP, chan(&v, 0), sym_const(0), sym_const(1));
        return 0;
    }
    double x = v.v[0];
    if (x < 0 || x > 1) {
        if (!c->quiet_warnings)
            mtl_diag_report(&c->diags, MTL_SEV_WARNING, e->span,
                            "%s = %g is outside [0, 1]; clamped", what, x);
        x = x < 0 ? 0 : 1;
    }
    *out = sym_const(x);
    return 0;
}

/* Convert a folded value to material parameter p's type and range (warning and
 * clamp outside the documented range). Returns 0, or -1 on error. */
int coerce_param(mtl_compiler *c, value v, const mtl_param_decl *p, const param_range *r,
                 mtl_span span, value *out)
{
    if (v.type == VALUE_ERROR) return -1;
    static const value_type wanted[] = {VALUE_FLOAT, VALUE_COLOR, VALUE_WORD};
    value_type want = wanted[p->type];
    if (want == VALUE_COLOR && v.type == VALUE_FLOAT) v.type = VALUE_COLOR;
    if (v.type != want) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "parameter '%s' is %s, found %s",
                        p->name.text, type_name(want), type_name(v.type));
        return -1;
    }
    if (want == VALUE_WORD && !word_in(p, v.text, v.length)) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                        "'%.*s' is not a word of enum parameter '%s'", (int)v.length, v.text,
                        p->name.text);
        return -1;
    }
    if (want != VALUE_WORD && r && r->present)
        clamp_channels(c, p->name.text, r->lo, r->hi, &v, want == VALUE_COLOR ? 3 : 1, span);
    *out = v;
    return 0;
}

static int override_index(mtl_compiler *c, const mtl_material_decl *m, const mtl_override *o)
{
    for (uint32_t i = 0; i < m->param_count; i++)
        if (m->params[i].name.length == o->name.length &&
            memcmp(m->params[i].name.text, o->name.text, o->name.length) == 0)
            return (int)i;
    const char *cands[256];
    uint32_t n = 0;
    for (uint32_t i = 0; i < m->param_count && n < 256; i++) cands[n++] = m->params[i].name.text;
    const char *hint = compiler_suggest(o->name.text, o->name.length, cands, n);
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, o->name.span,
                    "material '%s' has no parameter '%s'%s%s%s", m->name.text, o->name.text,
                    hint ? "; did you mean '" : "", hint ? hint : "", hint ? "'?" : "");
    return -1;
}

/* The parameter values of one instance of m: its defaults with the layer's
 * overrides folded in. `layer` may be NULL (defaults only). Returns 0 or -1. */
int env_build(mtl_compiler *c, material_sym *m, const mtl_layer *layer, param_env *env)
{
    const mtl_material_decl *d = m->decl;
    env->material = d;
    env->values = mtl_arena_alloc(&c->arena, (d->param_count + 1) * sizeof(value));
    if (!env->values) return -1;
    memcpy(env->values, m->defaults, d->param_count * sizeof(value));
    int status = 0;
    for (uint32_t i = 0; layer && i < layer->override_count; i++) {
        const mtl_override *o = &layer->overrides[i];
        int k = override_index(c, d, o);
        for (uint32_t j = 0; k >= 0 && j < i; j++)
            if (layer->overrides[j].name.length == o->name.length &&
                memcmp(layer->overrides[j].name.text, o->name.text, o->name.length) == 0) {
                mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, o->name.span,
                                              "parameter '%s' is overridden twice", o->name.text);
                mtl_diag_note_add(g, layer->overrides[j].name.span, "first override here");
                k = -1;
            }
        const mtl_param_decl *p = k >= 0 ? &d->params[k] : NULL;
        expect want = {p && p->type == MTL_PTYPE_ENUM ? VALUE_WORD : VALUE_FLOAT,
                       MTL_ENUMSET_NONE, p};
        value v = p ? eval_expr(c, o->value, NULL, want) : error_value();
        if (!p || coerce_param(c, v, p, &m->ranges[k], o->value->span, &env->values[k]) != 0)
            status = -1;
    }
    return status;
}
