/*
 * block.c - the block record: initialisation, the active-lobe rules,
 * validation, the string pool, and single-parameter overrides.
 */
#include "block_internal.h"
#include "mtl/suggest.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Longest parameter value text set_param accepts. */
#define VALUE_TEXT_MAX 256

static const char channel_names[3] = {'r', 'g', 'b'};

static uint32_t lobe_bit(mtl_lobe lobe)
{
    return 1u << (unsigned)lobe;
}

static int any_positive(mtl_rgb c)
{
    return c.r > 0.0f || c.g > 0.0f || c.b > 0.0f;
}

/* A specular-family lobe (specular, roughSpecular, clearcoat) reflects when its
 * Fresnel colours can be non-zero. Artistic mode blends face to edge, so either
 * colour lights it; physical mode computes the reflectance from the IOR and
 * uses the face colour as a tint, so the face colour alone decides. */
static int specular_active(int32_t fresnel_mode, mtl_rgb face, mtl_rgb edge)
{
    if (fresnel_mode == MTL_FRESNEL_PHYSICAL)
        return any_positive(face);
    return any_positive(face) || any_positive(edge);
}

/* The active-lobe mask that p implies. NaN compares false and so never makes
 * a lobe active. The GLOBAL bit is never set. */
uint32_t mtl_block_compute_active(const mtl_params *p)
{
    uint32_t mask = 0;
    /* diffuse: scaled by diffuseGain and coloured by diffuseColor. */
    if (p->diffuseGain > 0.0f && any_positive(p->diffuseColor))
        mask |= lobe_bit(MTL_LOBE_DIFFUSE);
    /* backDiffuse: scaled by diffuseBackGain, coloured by diffuseBackColor. */
    if (p->diffuseBackGain > 0.0f && any_positive(p->diffuseBackColor))
        mask |= lobe_bit(MTL_LOBE_BACK_DIFFUSE);
    /* specular, roughSpecular, clearcoat: their Fresnel colours (see above). */
    if (specular_active(p->specularFresnelMode, p->specularFaceColor, p->specularEdgeColor))
        mask |= lobe_bit(MTL_LOBE_SPECULAR);
    if (specular_active(p->roughSpecularFresnelMode, p->roughSpecularFaceColor,
                        p->roughSpecularEdgeColor))
        mask |= lobe_bit(MTL_LOBE_ROUGH_SPECULAR);
    if (specular_active(p->clearcoatFresnelMode, p->clearcoatFaceColor, p->clearcoatEdgeColor))
        mask |= lobe_bit(MTL_LOBE_CLEARCOAT);
    /* iridescence: either of its two gains; its colours only shape the ramp. */
    if (p->iridescenceFaceGain > 0.0f || p->iridescenceEdgeGain > 0.0f)
        mask |= lobe_bit(MTL_LOBE_IRIDESCENCE);
    /* fuzz: scaled by fuzzGain and coloured by fuzzColor. */
    if (p->fuzzGain > 0.0f && any_positive(p->fuzzColor))
        mask |= lobe_bit(MTL_LOBE_FUZZ);
    /* subsurface: scaled by subsurfaceGain, albedo subsurfaceColor. */
    if (p->subsurfaceGain > 0.0f && any_positive(p->subsurfaceColor))
        mask |= lobe_bit(MTL_LOBE_SUBSURFACE);
    /* singleScatter: scaled by singlescatterGain, albedo singlescatterColor. */
    if (p->singlescatterGain > 0.0f && any_positive(p->singlescatterColor))
        mask |= lobe_bit(MTL_LOBE_SINGLE_SCATTER);
    /* glass: its reflection alone, or a refraction whose tint passes light. */
    if (p->reflectionGain > 0.0f ||
        (p->refractionGain > 0.0f && any_positive(p->refractionColor)))
        mask |= lobe_bit(MTL_LOBE_GLASS);
    return mask;
}

/* A hair fibre scatters when one of its specular lobes has a gain, or when
 * the residual has both its gain and the compensation that feeds it
 * (mtl/hair.h: the residual is residual_gain * energy_compensation * A3).
 * The fibre colour never turns it off: R does not depend on it. */
static int hair_active(const mtl_params *p)
{
    return p->hairGainR > 0.0f || p->hairGainTT > 0.0f || p->hairGainTRT > 0.0f ||
           (p->hairResidualGain > 0.0f && p->hairEnergyCompensation > 0.0f);
}

/* The mask of a block of this kind: the surface lobes, or the hair bit. */
uint32_t mtl_block_kind_active(uint32_t kind, const mtl_params *p)
{
    if (kind == MTL_BLOCK_SURFACE)
        return mtl_block_compute_active(p);
    if (kind == MTL_BLOCK_HAIR)
        return hair_active(p) ? lobe_bit(MTL_LOBE_HAIR) : 0u;
    return 0u;
}

/* "surface", "hair", or NULL. */
const char *mtl_block_kind_name(uint32_t kind)
{
    return kind == MTL_BLOCK_SURFACE ? "surface" : kind == MTL_BLOCK_HAIR ? "hair" : NULL;
}

/* Defaults, no spans, no strings, an empty name, and the implied mask. Every
 * byte is set, so two initialised blocks compare equal with memcmp. */
void mtl_block_init(mtl_block *b)
{
    memset(b, 0, sizeof *b);
    mtl_params_default(&b->params);
    for (int i = 0; i < MTL_PARAM_COUNT; i++)
        b->spans[i].source = MTL_SPAN_NONE;
    b->kind = MTL_BLOCK_SURFACE;
    b->active_lobes = mtl_block_compute_active(&b->params);
}

/* ---- validation ---- */

/* The name needs a NUL inside its 64 bytes and no control bytes before it. */
static int check_name(const mtl_block *b, mtl_error *err)
{
    const char *nul = memchr(b->surface, '\0', sizeof b->surface);
    if (!nul)
        return mtl_error_set(err, "surface name is not NUL-terminated within %d bytes",
                             MTL_BLOCK_NAME_MAX);
    for (const char *c = b->surface; c < nul; c++) {
        unsigned char byte = (unsigned char)*c;
        if (byte < 0x20 || byte == 0x7f)
            return mtl_error_set(err, "surface name contains the control byte 0x%02x at %d",
                                 byte, (int)(c - b->surface));
    }
    return 0;
}

static const char *channel_suffix(const mtl_param_info *row, int c, char buf[16])
{
    if (row->type != MTL_TYPE_COLOR)
        return "";
    memcpy(buf, " (channel ", 10);
    buf[10] = channel_names[c];
    buf[11] = ')';
    buf[12] = '\0';
    return buf;
}

/* Finite, inside the hard range, and inside the documented range [lo, hi]. */
static int check_number(const mtl_param_info *row, int c, float v, mtl_error *err)
{
    char ch[16];
    const char *in = channel_suffix(row, c, ch);
    if (!isfinite(v))
        return mtl_error_set(err, "parameter '%s' is not a finite number (%g%s)", row->name,
                             (double)v, in);
    if (row->hard == MTL_HARD_NONNEG && v < 0.0f)
        return mtl_error_set(err, "parameter '%s' must be >= 0, got %.9g%s", row->name,
                             (double)v, in);
    if (row->hard == MTL_HARD_POSITIVE && !(v > 0.0f))
        return mtl_error_set(err, "parameter '%s' must be > 0, got %.9g%s", row->name,
                             (double)v, in);
    if (v < row->lo || v > row->hi)
        return mtl_error_set(err, "parameter '%s' is %.9g%s, outside its range [%g, %g]",
                             row->name, (double)v, in, (double)row->lo, (double)row->hi);
    return 0;
}

static int check_param(const mtl_params *p, int id, mtl_error *err)
{
    const mtl_param_info *row = mtl_param_get((mtl_param_id)id);
    const unsigned char *base = (const unsigned char *)p + 4u * row->slot;
    if (row->type == MTL_TYPE_ENUM) {
        int32_t index;
        memcpy(&index, base, sizeof index);
        int count = mtl_enum_word_count(row->enumset);
        if (index < 0 || index >= count)
            return mtl_error_set(err, "parameter '%s' has enum index %ld, outside 0..%d",
                                 row->name, (long)index, count - 1);
        return 0;
    }
    for (uint32_t c = 0; c < row->slots; c++) {
        float v;
        memcpy(&v, base + 4u * c, sizeof v);
        if (check_number(row, (int)c, v, err))
            return -1;
    }
    return 0;
}

static int check_strings(const mtl_block *b, mtl_error *err)
{
    if (b->strings_used > MTL_BLOCK_STRINGS_MAX)
        return mtl_error_set(err, "string pool uses %lu bytes; it holds at most %d",
                             (unsigned long)b->strings_used, MTL_BLOCK_STRINGS_MAX);
    if (b->strings_used > 0 && b->strings[b->strings_used - 1] != '\0')
        return mtl_error_set(err, "string pool does not end with a NUL");
    return 0;
}

/* A span has no source and no position, or a source at the start of a pool
 * string and a 1-based position. Needs check_strings first. */
static int check_span(const mtl_block *b, int id, mtl_error *err)
{
    const mtl_span_ref *s = &b->spans[id];
    const char *name = mtl_param_get((mtl_param_id)id)->name;
    if (s->source == MTL_SPAN_NONE) {
        if (s->line != 0 || s->column != 0)
            return mtl_error_set(err, "source span of '%s' has no file but line %lu column %lu",
                                 name, (unsigned long)s->line, (unsigned long)s->column);
        return 0;
    }
    if (s->source >= b->strings_used)
        return mtl_error_set(err, "source span of '%s' names string %lu, past the pool's %lu bytes",
                             name, (unsigned long)s->source, (unsigned long)b->strings_used);
    if (s->source > 0 && b->strings[s->source - 1] != '\0')
        return mtl_error_set(err, "source span of '%s' names offset %lu, inside a string",
                             name, (unsigned long)s->source);
    if (s->line == 0 || s->column == 0)
        return mtl_error_set(err, "source span of '%s' has line %lu column %lu; both are 1-based",
                             name, (unsigned long)s->line, (unsigned long)s->column);
    return 0;
}

/* A surface block's program stores no hair parameter, a hair block's no
 * surface-lobe parameter (global ones belong to both). */
static int check_program_kind(const mtl_block *b, mtl_error *err)
{
    uint32_t written = mtl_program_lobes(&b->program);
    uint32_t foreign = b->kind == MTL_BLOCK_HAIR ? written & ~lobe_bit(MTL_LOBE_HAIR)
                                                 : written & lobe_bit(MTL_LOBE_HAIR);
    if (!foreign)
        return 0;
    int lobe = 0;
    while (!(foreign & (1u << lobe)))
        lobe++;
    return mtl_error_set(err, "the pattern program of a %s block stores parameters of lobe '%s'",
                         mtl_block_kind_name(b->kind), mtl_lobe_name((mtl_lobe)lobe));
}

/* The constants' lobes, and the lobes the program writes: those vary per
 * point and are set up wherever the program leaves them non-zero. */
static int check_active(const mtl_block *b, mtl_error *err)
{
    uint32_t implied = mtl_block_kind_active(b->kind, &b->params) | mtl_program_lobes(&b->program);
    if (b->active_lobes == implied)
        return 0;
    int lobe = 0;
    while (!((b->active_lobes ^ implied) & (1u << lobe)))
        lobe++;
    const char *marked = (b->active_lobes & (1u << lobe)) ? "active" : "inactive";
    const char *made = (implied & (1u << lobe)) ? "active" : "inactive";
    const char *name = mtl_lobe_name((mtl_lobe)lobe);
    if (!name)
        return mtl_error_set(err, "active-lobe mask 0x%lx marks bit %d %s, but there is no such lobe",
                             (unsigned long)b->active_lobes, lobe, marked);
    return mtl_error_set(err, "active-lobe mask 0x%lx marks lobe '%s' %s, but its parameters "
                         "make it %s", (unsigned long)b->active_lobes, name, marked, made);
}

/* Check every field; the first problem found is reported. Values must lie in
 * the documented range [lo, hi], not only the hard range: the compiler and
 * mtl_block_set_param clamp to it, so a value outside it means the block was
 * not made by them (or was damaged). */
int mtl_block_validate(const mtl_block *b, mtl_error *err)
{
    if (check_name(b, err))
        return -1;
    if (!mtl_block_kind_name(b->kind))
        return mtl_error_set(err, "block kind %lu is neither 0 (surface) nor 1 (hair)",
                             (unsigned long)b->kind);
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        if (check_param(&b->params, i, err))
            return -1;
    }
    if (check_strings(b, err))
        return -1;
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        if (check_span(b, i, err))
            return -1;
    }
    if (program_validate(b, err) || check_program_kind(b, err))
        return -1;
    return check_active(b, err);
}

/* ---- the string pool ---- */

/* Offset of s in the pool, appending it unless an equal string is there. */
uint32_t mtl_block_intern(mtl_block *b, const char *s)
{
    if (!s || b->strings_used > MTL_BLOCK_STRINGS_MAX)
        return MTL_SPAN_NONE;
    size_t len = strlen(s);
    uint32_t off = 0;
    while (off < b->strings_used) {
        size_t have = strnlen(b->strings + off, b->strings_used - off);
        if (off + have == b->strings_used)
            break; /* an unterminated tail: never match or extend it */
        if (have == len && memcmp(b->strings + off, s, len) == 0)
            return off;
        off += (uint32_t)have + 1;
    }
    if (off != b->strings_used || len + 1 > MTL_BLOCK_STRINGS_MAX - (size_t)b->strings_used)
        return MTL_SPAN_NONE;
    memcpy(b->strings + off, s, len + 1);
    b->strings_used += (uint32_t)len + 1;
    return off;
}

/* The NUL-terminated string starting at `off`, or NULL. */
const char *mtl_block_string(const mtl_block *b, uint32_t off)
{
    if (off == MTL_SPAN_NONE || b->strings_used > MTL_BLOCK_STRINGS_MAX ||
        off >= b->strings_used)
        return NULL;
    if (off > 0 && b->strings[off - 1] != '\0')
        return NULL;
    if (!memchr(b->strings + off, '\0', b->strings_used - off))
        return NULL;
    return b->strings + off;
}

/* ---- overrides ---- */

/* The parameter name closest to `name`, or NULL when none is close. */
static const char *closest_param(const char *name)
{
    const char *names[MTL_PARAM_COUNT];
    for (int i = 0; i < MTL_PARAM_COUNT; i++) names[i] = mtl_param_get((mtl_param_id)i)->name;
    return mtl_suggest(name, (uint32_t)strlen(name), names, MTL_PARAM_COUNT);
}

static int unknown_param(const char *name, mtl_error *err)
{
    const char *hint = closest_param(name);
    if (hint)
        return mtl_error_set(err, "unknown parameter '%.200s'; did you mean '%s'?", name, hint);
    return mtl_error_set(err, "unknown parameter '%.200s'", name);
}

/* Parse the text [s, e) as one number, allowing blanks around it. 0 on
 * success, 1 when it is not a number, 2 when it is not finite as a float. */
static int parse_number(const char *s, const char *e, float *out)
{
    char buf[VALUE_TEXT_MAX];
    while (s < e && (*s == ' ' || *s == '\t'))
        s++;
    while (e > s && (e[-1] == ' ' || e[-1] == '\t'))
        e--;
    size_t len = (size_t)(e - s);
    if (len == 0 || len >= sizeof buf)
        return 1;
    memcpy(buf, s, len);
    buf[len] = '\0';
    char *end;
    double d = strtod(buf, &end);
    if (end != buf + len)
        return 1;
    float f = (float)d;
    if (!isfinite(d) || !isfinite(f))
        return 2;
    *out = f;
    return 0;
}

static int parse_float(const mtl_param_info *row, const char *value, float v[3], mtl_error *err)
{
    int rc = parse_number(value, value + strlen(value), &v[0]);
    if (rc == 1)
        return mtl_error_set(err, "'%s' takes a number, got '%.200s'", row->name, value);
    if (rc == 2)
        return mtl_error_set(err, "'%s' must be a finite number, got '%.200s'", row->name, value);
    return 0;
}

/* "r,g,b", or one number for all three channels. */
static int parse_color(const mtl_param_info *row, const char *value, float v[3], mtl_error *err)
{
    const char *parts[4] = {value, NULL, NULL, NULL};
    int count = 1;
    for (const char *c = value; *c && count <= 3; c++) {
        if (*c == ',')
            parts[count++] = c + 1;
    }
    if (count != 1 && count != 3)
        return mtl_error_set(err, "'%s' takes r,g,b or one number, got '%.200s'", row->name, value);
    for (int i = 0; i < count; i++) {
        const char *end = i + 1 < count ? parts[i + 1] - 1 : parts[i] + strlen(parts[i]);
        int rc = parse_number(parts[i], end, &v[i]);
        if (rc == 1)
            return mtl_error_set(err, "'%s' takes r,g,b or one number, got '%.200s'", row->name,
                                 value);
        if (rc == 2)
            return mtl_error_set(err, "'%s' must be a finite number, got '%.200s'", row->name,
                                 value);
    }
    if (count == 1)
        v[1] = v[2] = v[0];
    return 0;
}

static int parse_enum(const mtl_param_info *row, const char *value, float v[3], mtl_error *err)
{
    int index = mtl_enum_find(row->enumset, value, (uint32_t)strlen(value));
    if (index >= 0) {
        v[0] = (float)index;
        return 0;
    }
    char words[256] = "";
    size_t used = 0;
    uint32_t len;
    const char *w;
    for (int i = 0; (w = mtl_enum_word(row->enumset, i, &len)) != NULL; i++) {
        if (used + len + 2 > sizeof words)
            break;
        if (i > 0)
            words[used++] = ' ';
        memcpy(words + used, w, len);
        used += len;
        words[used] = '\0';
    }
    return mtl_error_set(err, "'%s' takes one of: %s", row->name, words);
}

/* Refuse values outside the hard range; the message names the bad channel's value. */
static int check_hard(const mtl_param_info *row, const float v[3], mtl_error *err)
{
    if (row->type == MTL_TYPE_ENUM)
        return 0;
    for (uint32_t c = 0; c < row->slots; c++) {
        if (row->hard == MTL_HARD_NONNEG && v[c] < 0.0f)
            return mtl_error_set(err, "'%s' must be >= 0, got %g", row->name, (double)v[c]);
        if (row->hard == MTL_HARD_POSITIVE && v[c] <= 0.0f)
            return mtl_error_set(err, "'%s' must be > 0, got %g", row->name, (double)v[c]);
    }
    return 0;
}

/* Clamp every channel to [lo, hi]; 1 when any channel moved. */
static int clamp_range(const mtl_param_info *row, float v[3])
{
    int moved = 0;
    if (row->type == MTL_TYPE_ENUM)
        return 0;
    for (uint32_t c = 0; c < row->slots; c++) {
        if (v[c] < row->lo) {
            v[c] = row->lo;
            moved = 1;
        } else if (v[c] > row->hi) {
            v[c] = row->hi;
            moved = 1;
        }
    }
    return moved;
}

/* Parse, check and store one parameter; b is unchanged on failure. */
int mtl_block_set_param(mtl_block *b, const char *name, const char *value, int *clamped,
                        mtl_error *err)
{
    if (clamped)
        *clamped = 0;
    if (!name || !value)
        return mtl_error_set(err, "a parameter override needs a name and a value");
    int id = mtl_param_find(name, (uint32_t)strlen(name));
    if (id < 0)
        return unknown_param(name, err);
    const mtl_param_info *row = mtl_param_get((mtl_param_id)id);
    if (row->lobe != MTL_LOBE_GLOBAL && (row->lobe == MTL_LOBE_HAIR) != (b->kind == MTL_BLOCK_HAIR))
        return mtl_error_set(err, "'%s' is a %s parameter; this is a %s block", row->name,
                             row->lobe == MTL_LOBE_HAIR ? "hair" : "surface-lobe",
                             b->kind == MTL_BLOCK_HAIR ? "hair" : "surface");
    if (mtl_program_writes(&b->program, (mtl_param_id)id))
        return mtl_error_set(err, "'%s' varies over the surface (the block's pattern program "
                             "writes it); it cannot be set to one value", row->name);
    float v[3] = {0.0f, 0.0f, 0.0f};
    int rc = row->type == MTL_TYPE_ENUM    ? parse_enum(row, value, v, err)
             : row->type == MTL_TYPE_COLOR ? parse_color(row, value, v, err)
                                           : parse_float(row, value, v, err);
    if (rc || check_hard(row, v, err))
        return -1;
    int moved = clamp_range(row, v);
    mtl_params_set(&b->params, (mtl_param_id)id, v);
    b->spans[id] = (mtl_span_ref){MTL_SPAN_NONE, 0, 0, 0};
    b->active_lobes = mtl_block_kind_active(b->kind, &b->params) | mtl_program_lobes(&b->program);
    if (clamped)
        *clamped = moved;
    return 0;
}
