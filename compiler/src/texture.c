/*
 * compiler/src/texture.c - texture("file", colorspace: ..., channel: ...,
 * scale: ..., offset: ...) in .mtl expressions (lang/SPEC.md sec. 16).
 *
 * The file is found relative to the .mtl file that names it and its header
 * read through the OpenImageIO module (image_io.h, loaded only when a
 * texture is compiled), so that a missing file or a channel it does not have
 * is an error at compile time; the colour space is checked with OpenColorIO.
 * A lookup becomes one TEX node of the pattern IR per distinct (file, colour
 * space, channels, uv transform); its result varies per shading point.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "image_io.h"
#include "internal.h"

/* Channel names of texture("...", channel: "x"). */
static const char texture_channel_names[] = "rgba";

typedef struct texture_args {
    const mtl_expr *path;
    const mtl_arg *colorspace, *channel, *scale, *offset;
} texture_args;

static value tex_error(void)
{
    value v;
    memset(&v, 0, sizeof v);
    v.type = VALUE_ERROR;
    return v;
}

static int arg_is(const mtl_arg *a, const char *name) { return strcmp(a->name.text, name) == 0; }

/* Sort the arguments: the file first, then the named options, once each. */
static int split_args(mtl_compiler *c, const mtl_expr *e, texture_args *t)
{
    memset(t, 0, sizeof *t);
    static const char *const names[4] = {"colorspace", "channel", "scale", "offset"};
    int ok = 1;
    for (uint32_t i = 0; i < e->u.call.arg_count; i++) {
        const mtl_arg *a = &e->u.call.args[i];
        if (!a->name.text) {
            if (i == 0) t->path = a->value;
            else ok = 0, mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->value->span,
                                         "texture() takes the file, then named options "
                                         "(colorspace:, channel:, scale:, offset:)");
            continue;
        }
        const mtl_arg **slot = arg_is(a, "colorspace") ? &t->colorspace
                               : arg_is(a, "channel")  ? &t->channel
                               : arg_is(a, "scale")    ? &t->scale
                               : arg_is(a, "offset")   ? &t->offset
                                                       : NULL;
        if (!slot) {
            const char *hint = compiler_suggest(a->name.text, a->name.length, names, 4);
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->name.span,
                            "texture() has no option '%s'%s%s%s", a->name.text,
                            hint ? "; did you mean '" : "", hint ? hint : "", hint ? "'?" : "");
            ok = 0;
        } else if (*slot) {
            mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->name.span,
                                          "texture() option '%s' is given twice", a->name.text);
            mtl_diag_note_add(g, (*slot)->name.span, "first given here");
            ok = 0;
        } else {
            *slot = a;
        }
    }
    if (!t->path || t->path->kind != MTL_EXPR_STRING) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, t->path ? t->path->span : e->span,
                        "texture() takes the image file as a string first: "
                        "texture(\"dirt.exr\", ...)");
        return 0;
    }
    return ok;
}

/* `path` resolved relative to the folder of the source that names it, as a
 * canonical path in the arena; NULL after an error at the path's span. */
static const char *resolve_path(mtl_compiler *c, const mtl_expr *path)
{
    const char *name = path->u.string.text;
    const char *from = c->sources.items[path->span.source].path;
    const char *slash = strrchr(from, '/');
    size_t dir = name[0] == '/' || !slash ? 0 : (size_t)(slash - from) + 1;
    size_t len = strlen(name);
    char *joined = mtl_arena_alloc(&c->arena, dir + len + 1);
    if (!joined) return NULL;
    memcpy(joined, from, dir);
    memcpy(joined + dir, name, len + 1);
    char *real = NULL;
    if (c->sandbox_root_count) {
        /* the folder of the source: joined up to its last '/' */
        char *folder = mtl_arena_strndup(&c->arena, joined, dir > 1 ? dir - 1 : dir);
        if (!folder) return NULL;
        if (sandbox_resolve(c, path->span, "texture", name, folder, &real) < 0) return NULL;
    } else {
        real = realpath(joined, NULL);
    }
    if (!real) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, path->span,
                        "cannot find texture '%s' (looked for '%s')", name, joined);
        return NULL;
    }
    char *kept = mtl_arena_strndup(&c->arena, real, strlen(real));
    free(real);
    return kept;
}

/* A constant float option (scale:, offset:), `fallback` when absent. */
static int constant_option(mtl_compiler *c, const mtl_arg *a, const param_env *env,
                           double fallback, double *out)
{
    *out = fallback;
    if (!a) return 0;
    static const expect want = {VALUE_FLOAT, MTL_ENUMSET_NONE, NULL};
    value v = eval_expr(c, a->value, env, want);
    if (v.type == VALUE_ERROR) return -1;
    if (v.type != VALUE_FLOAT || value_varies(&v)) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->value->span,
                        "texture() option '%s' is a constant float", a->name.text);
        return -1;
    }
    *out = v.v[0];
    return 0;
}

/* The channel: option as an index, or -1 (none) / -2 (error). */
static int channel_option(mtl_compiler *c, const mtl_arg *a, const param_env *env)
{
    if (!a) return -1;
    if (a->value->kind == MTL_EXPR_STRING) {
        const char *w = a->value->u.string.text;
        const char *at = a->value->u.string.length == 1 ? strchr(texture_channel_names, w[0])
                                                         : NULL;
        if (at && *at) return (int)(at - texture_channel_names);
    } else {
        static const expect want = {VALUE_FLOAT, MTL_ENUMSET_NONE, NULL};
        value v = eval_expr(c, a->value, env, want);
        if (v.type == VALUE_ERROR) return -2;
        if (v.type == VALUE_FLOAT && !value_varies(&v) && v.v[0] >= 0 && v.v[0] <= 3 &&
            v.v[0] == (int)v.v[0])
            return (int)v.v[0];
    }
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->value->span,
                    "texture() channel: is \"r\", \"g\", \"b\", \"a\" or a number 0 to 3");
    return -2;
}

/* Check that OCIO knows `space` (a conversion of one pixel to the working
 * space); an error at `span` otherwise. */
static int colorspace_known(mtl_compiler *c, const char *space, mtl_span span)
{
    if (!c->color) {
        mtl_error err = {{0}};
        if (c->color_failed || mtl_color_config_create(c->ocio_config, &c->color, &err) != 0) {
            if (!c->color_failed)
                mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                                "cannot check the texture's colour space: %s", err.message);
            c->color_failed = 1;
            return 0;
        }
    }
    float px[3] = {0.5f, 0.5f, 0.5f};
    mtl_error err = {{0}};
    if (mtl_color_convert(c->color, space, mtl_color_working_space(), px, 1, &err) == 0) return 1;
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, span, "texture() colorspace: %s", err.message);
    return 0;
}

/* The colour space: given (a known OCIO space), or "raw" for a one-channel
 * read; a colour read must name one. NULL after an error. */
static const char *colorspace_option(mtl_compiler *c, const mtl_expr *call, const mtl_arg *a,
                                     int colour)
{
    if (!a) {
        if (colour)
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, call->span,
                            "texture() of colour channels needs colorspace: (\"srgb_texture\" "
                            "for 8-bit sRGB images, \"lin_rec709\" for linear ones, \"raw\" "
                            "for data)");
        return colour ? NULL : "raw";
    }
    if (a->value->kind != MTL_EXPR_STRING) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->value->span,
                        "texture() colorspace: is a string naming an OpenColorIO colour space");
        return NULL;
    }
    const char *space = a->value->u.string.text;
    if (!colorspace_known(c, space, a->value->span)) return NULL;
    if (!colour && strcmp(space, "raw") != 0) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->value->span,
                        "a single texture channel is data: its colorspace can only be \"raw\"");
        return NULL;
    }
    return space;
}

/* The compile's index of (path, space, channels), added when new; -1 when
 * the table is full (diagnosed at `span`). */
static int texture_index(mtl_compiler *c, const char *path, const char *space, uint32_t channels,
                         mtl_span span)
{
    for (uint32_t i = 0; i < c->texture_count; i++)
        if (strcmp(c->textures[i].path, path) == 0 &&
            strcmp(c->textures[i].colorspace, space) == 0)
            return (int)i;
    if (c->texture_count >= MTL_PROGRAM_MAX_TEXTURES) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, span,
                        "more than %d distinct textures in one compile", MTL_PROGRAM_MAX_TEXTURES);
        return -1;
    }
    compile_texture *t = &c->textures[c->texture_count];
    t->path = path;
    t->colorspace = space;
    t->channels = channels;
    return (int)c->texture_count++;
}

/* The lookup of `count` channels from `first` of compile texture `index` at
 * uv * scale + offset, as a float (count 1) or colour value. */
static value lookup_value(mtl_compiler *c, const mtl_expr *e, int index, int first, int count,
                          double scale, double offset)
{
    sym s = ir_op2(c, MTL_OP_ADD, ir_op2(c, MTL_OP_MUL, ir_input(c, MTL_REG_U), sym_const(scale)),
                   sym_const(offset));
    sym t = ir_op2(c, MTL_OP_ADD, ir_op2(c, MTL_OP_MUL, ir_input(c, MTL_REG_V), sym_const(scale)),
                   sym_const(offset));
    uint32_t tex = ir_texture(c, (uint32_t)index, first, count, s, t, scale, scale);
    value out = tex_error();
    out.type = count == 3 ? VALUE_COLOR : VALUE_FLOAT;
    for (int i = 0; i < 3; i++) out.node[i] = ir_channel(c, tex, count == 3 ? i : 0).node;
    if (!out.node[0]) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "the surface's expressions are too many for one pattern program");
        return tex_error();
    }
    return out;
}

/* The image's channel count, and `channel` checked against it; -1 after an error. */
static int image_channels(mtl_compiler *c, const texture_args *t, const char *path, int channel)
{
    uint32_t channels = 0;
    mtl_error err = {{0}};
    if (image_info(path, &channels, NULL, NULL, &err) != 0) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, t->path->span, "cannot read texture: %s",
                        err.message);
        return -1;
    }
    if (channel >= (int)channels) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, t->channel->value->span,
                        "texture '%s' has %u channel%s; it has no channel %d ('%c')",
                        t->path->u.string.text, channels, channels == 1 ? "" : "s", channel,
                        texture_channel_names[channel]);
        return -1;
    }
    return (int)channels;
}

/* texture(...): a float or colour that varies per shading point. */
value eval_texture(mtl_compiler *c, const mtl_expr *e, const param_env *env)
{
    texture_args t;
    if (!split_args(c, e, &t)) return tex_error();
    const char *path = resolve_path(c, t.path);
    int channel = channel_option(c, t.channel, env);
    double scale, offset;
    int options = constant_option(c, t.scale, env, 1, &scale) |
                  constant_option(c, t.offset, env, 0, &offset);
    if (!path || channel == -2 || options) return tex_error();
    int channels = image_channels(c, &t, path, channel);
    if (channels < 0) return tex_error();
    int colour = channel < 0 && channels >= 3;
    const char *space = colorspace_option(c, e, t.colorspace, colour);
    if (!space) return tex_error();
    uint32_t kept = channels > MTL_PROGRAM_MAX_TEXTURE_CHANNELS ? MTL_PROGRAM_MAX_TEXTURE_CHANNELS
                                                                : (uint32_t)channels;
    int index = texture_index(c, path, space, kept, e->span);
    if (index < 0) return tex_error();
    return lookup_value(c, e, index, channel < 0 ? 0 : channel, colour ? 3 : 1, scale, offset);
}

/* ------------------------------------------------ Bump-To-Roughness -- */

/* The binding name of a specular lobe's slope-moment map; see internal.h. */
const char *bump_binding_name(mtl_lobe lobe)
{
    switch (lobe) {
    case MTL_LOBE_SPECULAR: return "specularBumpToRoughness";
    case MTL_LOBE_ROUGH_SPECULAR: return "roughSpecularBumpToRoughness";
    case MTL_LOBE_CLEARCOAT: return "clearcoatBumpToRoughness";
    default: return NULL;
    }
}

/* The file and the scale: and offset: options of b2r(...); 0, or -1 after a
 * diagnostic. */
static int split_b2r_args(mtl_compiler *c, const mtl_expr *e, texture_args *t)
{
    memset(t, 0, sizeof *t);
    int ok = 1;
    for (uint32_t i = 0; i < e->u.call.arg_count; i++) {
        const mtl_arg *a = &e->u.call.args[i];
        const mtl_arg **slot = !a->name.text           ? NULL
                               : arg_is(a, "scale")  ? &t->scale
                               : arg_is(a, "offset") ? &t->offset
                                                       : NULL;
        if (!a->name.text && i == 0) {
            t->path = a->value;
        } else if (!slot) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->name.text ? a->name.span : a->value->span,
                            "b2r() takes the slope-moment map, then the named options scale: "
                            "and offset:");
            ok = 0;
        } else if (*slot) {
            mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, a->name.span,
                                          "b2r() option '%s' is given twice", a->name.text);
            mtl_diag_note_add(g, (*slot)->name.span, "first given here");
            ok = 0;
        } else {
            *slot = a;
        }
    }
    if (!t->path || t->path->kind != MTL_EXPR_STRING) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, t->path ? t->path->span : e->span,
                        "b2r() takes the slope-moment map as a string first: "
                        "b2r(\"flakes_b2r.tx\", ...)");
        return -1;
    }
    return ok ? 0 : -1;
}

/* The compile's texture index of the slope-moment map at `path` (named by
 * the string `file`): it must have MTL_BUMP_MOMENTS channels; -1 after an
 * error at the file's span. */
static int b2r_map_index(mtl_compiler *c, const mtl_expr *file, const char *path,
                         mtl_span call)
{
    uint32_t channels = 0;
    mtl_error err = {{0}};
    if (image_info(path, &channels, NULL, NULL, &err) != 0) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, file->span, "cannot read texture: %s",
                        err.message);
        return -1;
    }
    if (channels != MTL_BUMP_MOMENTS) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, file->span,
                        "'%s' has %u channel%s; a slope-moment map has %d (mean_x mean_y xx yy "
                        "xy: make one with mtl b2r NORMALMAP -o MAP.tx)",
                        file->u.string.text, channels, channels == 1 ? "" : "s",
                        MTL_BUMP_MOMENTS);
        return -1;
    }
    return texture_index(c, path, "raw", channels, call);
}

/* The five moments of a slope-moment map; see internal.h. The map is read
 * raw (moments are data) in one lookup of its five channels. */
int eval_b2r(mtl_compiler *c, const mtl_expr *e, const param_env *env, sym out[])
{
    if (e->kind != MTL_EXPR_CALL || strcmp(e->u.call.callee.text, "b2r") != 0) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "a BumpToRoughness binding takes a slope-moment map: "
                        "b2r(\"flakes_b2r.tx\", scale: 1, offset: 0) (made by mtl b2r)");
        return -1;
    }
    texture_args t;
    if (split_b2r_args(c, e, &t) != 0) return -1;
    const char *path = resolve_path(c, t.path);
    double scale, offset;
    int options = constant_option(c, t.scale, env, 1, &scale) |
                  constant_option(c, t.offset, env, 0, &offset);
    if (!path || options) return -1;
    int index = b2r_map_index(c, t.path, path, e->span);
    if (index < 0) return -1;
    sym s = ir_op2(c, MTL_OP_ADD, ir_op2(c, MTL_OP_MUL, ir_input(c, MTL_REG_U), sym_const(scale)),
                   sym_const(offset));
    sym tt = ir_op2(c, MTL_OP_ADD, ir_op2(c, MTL_OP_MUL, ir_input(c, MTL_REG_V), sym_const(scale)),
                    sym_const(offset));
    uint32_t tex = ir_texture(c, (uint32_t)index, 0, MTL_BUMP_MOMENTS, s, tt, scale, scale);
    for (int k = 0; k < MTL_BUMP_MOMENTS; k++) out[k] = ir_channel(c, tex, k);
    if (!out[0].node) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, e->span,
                        "the surface's expressions are too many for one pattern program");
        return -1;
    }
    return 0;
}
