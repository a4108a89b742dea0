/*
 * block_program.c - the pattern program of a block (mtl/block.h): opcode
 * names, which slots and lobes it writes, and its validation.
 *
 * Validation is what lets the VM (pattern.c) run a program with no checks of
 * its own: every register it reads was written before, every index is inside
 * its table, and no store reaches an enum slot.
 */
#include "block_internal.h"

#include <math.h>
#include <string.h>

#define OP_NAME_(name, n, s) s,
static const char *const op_names[MTL_OP_COUNT] = {MTL_OPCODE_LIST(OP_NAME_)};
#undef OP_NAME_

#define OP_SOURCES_(name, n, s) n,
static const uint8_t op_sources[MTL_OP_COUNT] = {MTL_OPCODE_LIST(OP_SOURCES_)};
#undef OP_SOURCES_

/* The owner of every 32-bit slot, from the schema's rows. */
#define OWNER_FLOAT_(name) MTL_P_##name,
#define OWNER_ENUM_(name) MTL_P_##name,
#define OWNER_COLOR_(name) MTL_P_##name, MTL_P_##name, MTL_P_##name,
#define OWNER_(name, type, ...) OWNER_##type##_(name)
static const uint8_t slot_owner[MTL_PARAM_SLOTS] = {MTL_PARAM_LIST(OWNER_)};
#undef OWNER_
#undef OWNER_FLOAT_
#undef OWNER_ENUM_
#undef OWNER_COLOR_

_Static_assert(sizeof(mtl_program_op) == 8, "an op is 8 bytes");
_Static_assert(MTL_PARAM_SLOTS <= 256, "slots are addressed by a byte");
_Static_assert(MTL_PARAM_COUNT <= 256, "slot owners are bytes");

/* The spelling of an opcode, or NULL. */
const char *mtl_opcode_name(uint32_t code)
{
    return code < MTL_OP_COUNT ? op_names[code] : NULL;
}

/* Number of source registers an opcode reads (0 for an unknown one). */
int mtl_opcode_sources(uint32_t code)
{
    return code < MTL_OP_COUNT ? op_sources[code] : 0;
}

/* The parameter that owns slot `slot`, or -1. */
int mtl_param_of_slot(uint32_t slot)
{
    return slot < (uint32_t)MTL_PARAM_SLOTS ? slot_owner[slot] : -1;
}

/* The lobes whose slots the program stores into. */
uint32_t mtl_program_lobes(const mtl_program *p)
{
    uint32_t lobes = 0;
    uint32_t n = p->op_count < MTL_PROGRAM_MAX_OPS ? p->op_count : MTL_PROGRAM_MAX_OPS;
    for (uint32_t i = 0; i < n; i++) {
        const mtl_program_op *op = &p->ops[i];
        int id = op->code == MTL_OP_STORE ? mtl_param_of_slot(op->dst) : -1;
        if (id >= 0) lobes |= 1u << mtl_param_get((mtl_param_id)id)->lobe;
    }
    return lobes & (((1u << MTL_LOBE_REAL_COUNT) - 1u) | (1u << MTL_LOBE_HAIR));
}

/* Non-zero when the program stores into a slot of parameter id. */
int mtl_program_writes(const mtl_program *p, mtl_param_id id)
{
    uint32_t n = p->op_count < MTL_PROGRAM_MAX_OPS ? p->op_count : MTL_PROGRAM_MAX_OPS;
    for (uint32_t i = 0; i < n; i++)
        if (p->ops[i].code == MTL_OP_STORE && mtl_param_of_slot(p->ops[i].dst) == (int)id)
            return 1;
    return 0;
}

/* ---- validation ---- */

static int check_counts(const mtl_program *p, mtl_error *err)
{
    if (p->op_count == 0) {
        if (p->constant_count || p->texture_count || p->register_count)
            return mtl_error_set(err, "empty program with %lu constants, %lu textures and %lu "
                                 "registers", (unsigned long)p->constant_count,
                                 (unsigned long)p->texture_count,
                                 (unsigned long)p->register_count);
        return 0;
    }
    if (p->op_count > MTL_PROGRAM_MAX_OPS)
        return mtl_error_set(err, "program has %lu ops; the limit is %d",
                             (unsigned long)p->op_count, MTL_PROGRAM_MAX_OPS);
    if (p->constant_count > MTL_PROGRAM_MAX_CONSTANTS)
        return mtl_error_set(err, "program has %lu constants; the limit is %d",
                             (unsigned long)p->constant_count, MTL_PROGRAM_MAX_CONSTANTS);
    if (p->texture_count > MTL_PROGRAM_MAX_TEXTURES)
        return mtl_error_set(err, "program has %lu textures; the limit is %d",
                             (unsigned long)p->texture_count, MTL_PROGRAM_MAX_TEXTURES);
    if (p->register_count > MTL_PROGRAM_MAX_REGISTERS ||
        p->register_count < MTL_PROGRAM_INPUTS + p->constant_count)
        return mtl_error_set(err, "program declares %lu registers; it needs %lu to %d",
                             (unsigned long)p->register_count,
                             (unsigned long)(MTL_PROGRAM_INPUTS + p->constant_count),
                             MTL_PROGRAM_MAX_REGISTERS);
    for (uint32_t i = 0; i < p->constant_count; i++)
        if (!isfinite(p->constants[i]))
            return mtl_error_set(err, "program constant %lu is not finite", (unsigned long)i);
    return 0;
}

static int check_textures(const mtl_block *b, mtl_error *err)
{
    const mtl_program *p = &b->program;
    for (uint32_t i = 0; i < p->texture_count; i++) {
        const mtl_texture_ref *t = &p->textures[i];
        if (!mtl_block_string(b, t->path) || !b->strings[t->path])
            return mtl_error_set(err, "texture %lu has no path in the string pool",
                                 (unsigned long)i);
        if (!mtl_block_string(b, t->colorspace) || !b->strings[t->colorspace])
            return mtl_error_set(err, "texture %lu has no colour space in the string pool",
                                 (unsigned long)i);
        if (t->channels < 1 || t->channels > MTL_PROGRAM_MAX_TEXTURE_CHANNELS)
            return mtl_error_set(err, "texture %lu has %lu channels; 1 to %d are allowed",
                                 (unsigned long)i, (unsigned long)t->channels,
                                 MTL_PROGRAM_MAX_TEXTURE_CHANNELS);
    }
    return 0;
}

/* Sources read registers already defined; returns the first bad one or -1. */
static int undefined_source(const mtl_program_op *op, const uint8_t *defined)
{
    for (int s = 0; s < op_sources[op->code]; s++)
        if (!defined[op->src[s]]) return op->src[s];
    return -1;
}

static int check_tex(const mtl_program *p, uint32_t i, uint8_t *defined, mtl_error *err)
{
    const mtl_program_op *op = &p->ops[i];
    uint32_t first = op->channels >> 4, count = op->channels & 15u;
    if (op->texture >= p->texture_count)
        return mtl_error_set(err, "op %lu reads texture %u; the table has %lu",
                             (unsigned long)i, op->texture, (unsigned long)p->texture_count);
    if (count < 1 || count > MTL_PROGRAM_MAX_TEX_COUNT ||
        first + count > p->textures[op->texture].channels)
        return mtl_error_set(err, "op %lu reads channels %lu..%lu of texture %u, which has %lu",
                             (unsigned long)i, (unsigned long)first,
                             (unsigned long)(first + count) - 1, op->texture,
                             (unsigned long)p->textures[op->texture].channels);
    if (op->dst < MTL_PROGRAM_INPUTS + p->constant_count)
        return mtl_error_set(err, "op %lu (tex) overwrites input or constant register %u",
                             (unsigned long)i, op->dst);
    if ((uint32_t)op->dst + count > p->register_count)
        return mtl_error_set(err, "op %lu writes registers %u..%lu; the program has %lu",
                             (unsigned long)i, op->dst, (unsigned long)(op->dst + count - 1),
                             (unsigned long)p->register_count);
    for (uint32_t c = 0; c < count; c++) defined[op->dst + c] = 1;
    return 0;
}

static int check_store(uint32_t i, const mtl_program_op *op, mtl_error *err)
{
    int id = mtl_param_of_slot(op->dst);
    if (id < 0)
        return mtl_error_set(err, "op %lu stores into slot %u; there are %d", (unsigned long)i,
                             op->dst, MTL_PARAM_SLOTS);
    if (mtl_param_get((mtl_param_id)id)->type == MTL_TYPE_ENUM)
        return mtl_error_set(err, "op %lu stores into enum parameter '%s'", (unsigned long)i,
                             mtl_param_get((mtl_param_id)id)->name);
    return 0;
}

static int check_op(const mtl_program *p, uint32_t i, uint8_t *defined, mtl_error *err)
{
    const mtl_program_op *op = &p->ops[i];
    if (op->code >= MTL_OP_COUNT)
        return mtl_error_set(err, "op %lu has the unknown opcode %u", (unsigned long)i, op->code);
    for (int s = op_sources[op->code]; s < 4; s++)
        if (op->src[s] != 0)
            return mtl_error_set(err, "op %lu (%s) has an unused source %d that is not 0",
                                 (unsigned long)i, op_names[op->code], s);
    if (op->code != MTL_OP_TEX && (op->texture != 0 || op->channels != 0))
        return mtl_error_set(err, "op %lu (%s) has texture fields but is no texture lookup",
                             (unsigned long)i, op_names[op->code]);
    for (int s = 0; s < op_sources[op->code]; s++)
        if (op->src[s] >= p->register_count)
            return mtl_error_set(err, "op %lu (%s) reads register %u; the program has %lu",
                                 (unsigned long)i, op_names[op->code], op->src[s],
                                 (unsigned long)p->register_count);
    int bad = undefined_source(op, defined);
    if (bad >= 0)
        return mtl_error_set(err, "op %lu (%s) reads register %d before anything writes it",
                             (unsigned long)i, op_names[op->code], bad);
    if (op->code == MTL_OP_STORE) return check_store(i, op, err);
    if (op->code == MTL_OP_TEX) return check_tex(p, i, defined, err);
    if (op->dst >= p->register_count)
        return mtl_error_set(err, "op %lu (%s) writes register %u; the program has %lu",
                             (unsigned long)i, op_names[op->code], op->dst,
                             (unsigned long)p->register_count);
    if (op->dst < MTL_PROGRAM_INPUTS + p->constant_count)
        return mtl_error_set(err, "op %lu (%s) overwrites input or constant register %u",
                             (unsigned long)i, op_names[op->code], op->dst);
    defined[op->dst] = 1;
    return 0;
}

/* Check b->program; see mtl_block_validate. Returns 0 or -1 with a message. */
int program_validate(const mtl_block *b, mtl_error *err)
{
    const mtl_program *p = &b->program;
    if (check_counts(p, err) || check_textures(b, err)) return -1;
    uint8_t defined[MTL_PROGRAM_MAX_REGISTERS];
    memset(defined, 0, sizeof defined);
    for (uint32_t r = 0; r < MTL_PROGRAM_INPUTS + p->constant_count; r++) defined[r] = 1;
    for (uint32_t i = 0; i < p->op_count; i++)
        if (check_op(p, i, defined, err)) return -1;
    return 0;
}
