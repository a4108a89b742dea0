/*
 * block_json.c - the JSON form of a block (mtl/block.h), for people and tools.
 *
 * Output is pretty-printed with two-space indents and a fixed key order, so two
 * equal blocks always print identically. Integer-valued floats print as
 * integers ("500"); others in the fewest significant digits that read back as
 * the same float (at most nine, as "%.9g" would); a non-finite value, which
 * a valid block never holds, prints as null so the output stays valid JSON.
 * Strings are escaped; bytes that are not valid UTF-8 print as \u00XX.
 */
#include "block_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A growable output buffer; once an allocation fails it stops growing and the
 * result is NULL. */
typedef struct json_out {
    char *data;
    size_t len, cap;
    int failed;
} json_out;

static void put(json_out *j, const char *s, size_t n)
{
    if (j->failed)
        return;
    if (j->len + n + 1 > j->cap) {
        size_t cap = j->cap ? j->cap : 4096;
        while (j->len + n + 1 > cap)
            cap *= 2;
        char *grown = realloc(j->data, cap);
        if (!grown) {
            j->failed = 1;
            return;
        }
        j->data = grown;
        j->cap = cap;
    }
    memcpy(j->data + j->len, s, n);
    j->len += n;
    j->data[j->len] = '\0';
}

static void put_text(json_out *j, const char *s)
{
    put(j, s, strlen(s));
}

static void put_indent(json_out *j, int level)
{
    static const char spaces[] = "            ";
    put(j, spaces, (size_t)(2 * level) < sizeof spaces - 1 ? (size_t)(2 * level)
                                                          : sizeof spaces - 1);
}

/* Length of the valid UTF-8 sequence at s (1 to 4), or 0 when it is not one. */
static int utf8_length(const unsigned char *s)
{
    int n = s[0] < 0x80 ? 1 : s[0] >= 0xc2 && s[0] <= 0xdf ? 2
            : (s[0] & 0xf0) == 0xe0                        ? 3
            : s[0] >= 0xf0 && s[0] <= 0xf4                 ? 4
                                                           : 0;
    for (int i = 1; i < n; i++) {
        if ((s[i] & 0xc0) != 0x80)
            return 0;
    }
    if (n == 3 && ((s[0] == 0xe0 && s[1] < 0xa0) || (s[0] == 0xed && s[1] >= 0xa0)))
        return 0; /* overlong, or a UTF-16 surrogate */
    if (n == 4 && ((s[0] == 0xf0 && s[1] < 0x90) || (s[0] == 0xf4 && s[1] >= 0x90)))
        return 0; /* overlong, or past U+10FFFF */
    return n;
}

static void put_string(json_out *j, const char *s)
{
    const unsigned char *p = (const unsigned char *)s;
    put(j, "\"", 1);
    while (*p) {
        int n = utf8_length(p);
        char esc[8];
        if (*p == '"' || *p == '\\') {
            esc[0] = '\\';
            esc[1] = (char)*p;
            put(j, esc, 2);
        } else if (n == 0 || *p < 0x20 || *p == 0x7f) {
            snprintf(esc, sizeof esc, "\\u%04x", (unsigned)*p);
            put(j, esc, 6);
        } else {
            put(j, (const char *)p, (size_t)n);
            p += n;
            continue;
        }
        p++;
    }
    put(j, "\"", 1);
}

/* The shortest "%.Ng" that reads back as v; JSON null for NaN and infinities. */
static void put_float(json_out *j, float v)
{
    char text[32];
    if (!isfinite(v)) {
        put_text(j, "null");
        return;
    }
    if (v == floorf(v) && fabsf(v) < 1e15f) {
        snprintf(text, sizeof text, "%.0f", (double)v); /* 500, not 5e+02 */
    } else {
        for (int digits = 1; digits <= 9; digits++) {
            snprintf(text, sizeof text, "%.*g", digits, (double)v);
            if (strtof(text, NULL) == v)
                break;
        }
    }
    for (char *c = text; *c; c++) {
        if (*c == ',')
            *c = '.'; /* a locale with a decimal comma */
    }
    put_text(j, text);
}

/* Non-zero when the program stores into slot `slot`. */
static int slot_varies(const mtl_program *pr, uint32_t slot)
{
    for (uint32_t i = 0; i < pr->op_count && i < MTL_PROGRAM_MAX_OPS; i++)
        if (pr->ops[i].code == MTL_OP_STORE && pr->ops[i].dst == slot)
            return 1;
    return 0;
}

static void put_value(json_out *j, const mtl_block *b, mtl_param_id id)
{
    const mtl_param_info *row = mtl_param_get(id);
    float v[3] = {0.0f, 0.0f, 0.0f};
    mtl_params_get(&b->params, id, v);
    if (row->type != MTL_TYPE_COLOR && slot_varies(&b->program, row->slot)) {
        put_text(j, "\"varying\"");
    } else if (row->type == MTL_TYPE_COLOR) {
        put(j, "[", 1);
        for (int c = 0; c < 3; c++) {
            if (slot_varies(&b->program, row->slot + (uint32_t)c))
                put_text(j, "\"varying\"");
            else
                put_float(j, v[c]);
            put_text(j, c < 2 ? ", " : "]");
        }
    } else if (row->type == MTL_TYPE_ENUM) {
        uint32_t len = 0;
        const char *word = mtl_enum_word(row->enumset, (int)v[0], &len);
        char buf[64];
        snprintf(buf, sizeof buf, "%.*s", (int)len, word ? word : "");
        if (word)
            put_string(j, buf);
        else
            put_text(j, "null");
    } else {
        put_float(j, v[0]);
    }
}

/* `"name": value` lines for every parameter of `lobe`, after `first` lines
 * already written at this level (0 or 1, for the comma). */
static void put_lobe_params(json_out *j, const mtl_block *b, mtl_lobe lobe, int level, int first)
{
    int written = first;
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_param_info *row = mtl_param_get((mtl_param_id)i);
        if (row->lobe != lobe)
            continue;
        put_text(j, written++ ? ",\n" : "\n");
        put_indent(j, level);
        put_string(j, row->name);
        put_text(j, ": ");
        put_value(j, b, (mtl_param_id)i);
    }
    put_text(j, "\n");
}

/* Does the JSON form list `lobe` for a block of this kind? The ten surface
 * lobes for a surface, the one hair lobe for hair. */
static int lobe_of_kind(uint32_t kind, int lobe)
{
    return kind == MTL_BLOCK_HAIR ? lobe == MTL_LOBE_HAIR : lobe < MTL_LOBE_REAL_COUNT;
}

static void put_active_list(json_out *j, uint32_t kind, uint32_t mask)
{
    int written = 0;
    put_text(j, "  \"activeLobes\": [");
    for (int lobe = 0; lobe < MTL_LOBE_COUNT; lobe++) {
        if (!lobe_of_kind(kind, lobe) || !(mask & (1u << lobe)))
            continue;
        put_text(j, written++ ? ", " : "");
        put_string(j, mtl_lobe_name((mtl_lobe)lobe));
    }
    put_text(j, "],\n");
}

static void put_lobes(json_out *j, const mtl_block *b)
{
    put_text(j, "  \"lobes\": {\n");
    int last = -1;
    for (int lobe = 0; lobe < MTL_LOBE_COUNT; lobe++)
        if (lobe_of_kind(b->kind, lobe)) last = lobe;
    for (int lobe = 0; lobe < MTL_LOBE_COUNT; lobe++) {
        if (!lobe_of_kind(b->kind, lobe))
            continue;
        put_indent(j, 2);
        put_string(j, mtl_lobe_name((mtl_lobe)lobe));
        put_text(j, ": {\n      \"active\": ");
        put_text(j, (b->active_lobes & (1u << lobe)) ? "true" : "false");
        put_lobe_params(j, b, (mtl_lobe)lobe, 3, 1);
        put_indent(j, 2);
        put_text(j, lobe < last ? "},\n" : "}\n");
    }
    put_text(j, "  },\n");
}

static void put_sources(json_out *j, const mtl_block *b)
{
    int written = 0;
    put_text(j, "  \"sources\": {");
    for (int i = 0; i < MTL_PARAM_COUNT; i++) {
        const mtl_span_ref *s = &b->spans[i];
        if (s->source == MTL_SPAN_NONE)
            continue;
        const char *file = mtl_block_string(b, s->source);
        size_t cap = (file ? strlen(file) : 1) + 32;
        char *where = malloc(cap);
        if (!where) {
            j->failed = 1;
            return;
        }
        snprintf(where, cap, "%s:%lu:%lu", file ? file : "?", (unsigned long)s->line,
                 (unsigned long)s->column);
        put_text(j, written++ ? ",\n    " : "\n    ");
        put_string(j, mtl_param_get((mtl_param_id)i)->name);
        put_text(j, ": ");
        put_string(j, where);
        free(where);
    }
    put_text(j, written ? "\n  },\n" : "},\n");
}

/* A source register in a listing: an input's name, a constant's value, or rN. */
static void reg_text(const mtl_program *pr, unsigned r, char *buf, size_t cap)
{
    static const char *const inputs[MTL_PROGRAM_INPUTS] = {"u", "v", "dudx", "dvdx", "dudy",
                                                           "dvdy"};
    if (r < MTL_PROGRAM_INPUTS) {
        snprintf(buf, cap, "%s", inputs[r]);
    } else if (r - MTL_PROGRAM_INPUTS < pr->constant_count &&
               r - MTL_PROGRAM_INPUTS < MTL_PROGRAM_MAX_CONSTANTS) {
        json_out num = {NULL, 0, 0, 0};
        put_float(&num, pr->constants[r - MTL_PROGRAM_INPUTS]);
        snprintf(buf, cap, "%s", num.data ? num.data : "?");
        free(num.data);
    } else {
        snprintf(buf, cap, "r%u", r);
    }
}

/* One op as listing text: "r12 = mul u 0.5", "store specularRoughness r12",
 * "r20..r22 = tex 0 r7 r8 4 4 (channels 0..2)". */
static void op_text(const mtl_program *pr, const mtl_program_op *op, char *buf, size_t cap)
{
    const char *name = mtl_opcode_name(op->code);
    char src[4][40];
    for (int k = 0; k < 4; k++) reg_text(pr, op->src[k], src[k], sizeof src[k]);
    if (!name) {
        snprintf(buf, cap, "invalid op %u", op->code);
    } else if (op->code == MTL_OP_STORE) {
        int id = mtl_param_of_slot(op->dst);
        const mtl_param_info *row = id >= 0 ? mtl_param_get((mtl_param_id)id) : NULL;
        static const char channel[3] = {'r', 'g', 'b'};
        if (row && row->type == MTL_TYPE_COLOR)
            snprintf(buf, cap, "store %s.%c %s", row->name, channel[(op->dst - row->slot) % 3],
                     src[0]);
        else
            snprintf(buf, cap, "store %s %s", row ? row->name : "?", src[0]);
    } else if (op->code == MTL_OP_TEX) {
        unsigned first = op->channels >> 4, count = op->channels & 15u;
        unsigned last = count ? count - 1 : 0;
        snprintf(buf, cap, "r%u..r%u = tex %u %s %s %s %s (channels %u..%u)", op->dst,
                 op->dst + last, op->texture, src[0], src[1], src[2], src[3], first,
                 first + last);
    } else {
        int n = snprintf(buf, cap, "r%u = %s", op->dst, name);
        for (int k = 0; k < mtl_opcode_sources(op->code) && n > 0 && (size_t)n < cap; k++)
            n += snprintf(buf + n, cap - (size_t)n, " %s", src[k]);
    }
}

static void put_program_textures(json_out *j, const mtl_block *b)
{
    const mtl_program *pr = &b->program;
    put_text(j, ",\n    \"textures\": [");
    for (uint32_t i = 0; i < pr->texture_count && i < MTL_PROGRAM_MAX_TEXTURES; i++) {
        const char *path = mtl_block_string(b, pr->textures[i].path);
        const char *space = mtl_block_string(b, pr->textures[i].colorspace);
        char channels[16];
        snprintf(channels, sizeof channels, "%lu", (unsigned long)pr->textures[i].channels);
        put_text(j, i ? ",\n      {\"path\": " : "\n      {\"path\": ");
        put_string(j, path ? path : "");
        put_text(j, ", \"colorspace\": ");
        put_string(j, space ? space : "");
        put_text(j, ", \"channels\": ");
        put_text(j, channels);
        put_text(j, "}");
    }
    put_text(j, pr->texture_count ? "\n    ]" : "]");
}

/* "program": the op count, and for a non-empty program its registers,
 * constants, textures and a listing of the ops. */
static void put_program(json_out *j, const mtl_block *b)
{
    const mtl_program *pr = &b->program;
    char text[256];
    snprintf(text, sizeof text, "  \"program\": {\n    \"instructions\": %lu",
             (unsigned long)pr->op_count);
    put_text(j, text);
    if (pr->op_count == 0) {
        put_text(j, "\n  }\n");
        return;
    }
    snprintf(text, sizeof text, ",\n    \"registers\": %lu,\n    \"constants\": [",
             (unsigned long)pr->register_count);
    put_text(j, text);
    for (uint32_t i = 0; i < pr->constant_count && i < MTL_PROGRAM_MAX_CONSTANTS; i++) {
        put_text(j, i ? ", " : "");
        put_float(j, pr->constants[i]);
    }
    put_text(j, "]");
    put_program_textures(j, b);
    put_text(j, ",\n    \"listing\": [");
    for (uint32_t i = 0; i < pr->op_count && i < MTL_PROGRAM_MAX_OPS; i++) {
        op_text(pr, &pr->ops[i], text, sizeof text);
        put_text(j, i ? ",\n      " : "\n      ");
        put_string(j, text);
    }
    put_text(j, "\n    ]\n  }\n");
}

/* The block as a JSON document (see mtl/block.h); NULL when out of memory. */
char *mtl_block_to_json(const mtl_block *b)
{
    json_out j = {NULL, 0, 0, 0};
    char surface[MTL_BLOCK_NAME_MAX];
    char version[32];
    snprintf(surface, sizeof surface, "%.*s", MTL_BLOCK_NAME_MAX - 1, b->surface);
    snprintf(version, sizeof version, "%u", MTL_BLOCK_VERSION);
    put_text(&j, "{\n  \"format\": \"mtl-block\",\n  \"version\": ");
    put_text(&j, version);
    put_text(&j, ",\n  \"surface\": ");
    put_string(&j, surface);
    put_text(&j, ",\n  \"kind\": ");
    const char *kind = mtl_block_kind_name(b->kind);
    if (kind)
        put_string(&j, kind);
    else
        put_text(&j, "null");
    put_text(&j, ",\n");
    put_active_list(&j, b->kind, b->active_lobes);
    put_lobes(&j, b);
    put_text(&j, "  \"surfaceWide\": {");
    put_lobe_params(&j, b, MTL_LOBE_GLOBAL, 2, 0);
    put_text(&j, "  },\n");
    put_sources(&j, b);
    put_program(&j, b);
    put_text(&j, "}\n");
    if (j.failed) {
        free(j.data);
        return NULL;
    }
    return j.data;
}
