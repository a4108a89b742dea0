/*
 * pattern.c - the pattern VM (mtl/pattern.h): one pass over a validated
 * block's straight-line program, registers on the stack.
 *
 * Every result is made finite as it is written (NaN to 0, overflow to
 * +-FLT_MAX), so that no op can feed NaN or infinity to the next; a store
 * clamps to the parameter's documented range, which lies inside its hard
 * range (mtl/schema.h), so every value written is valid for the lobes.
 */
#include "mtl/pattern.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "mtl/bsdf.h"

/* The floor under a logarithm: the LOG blend domain's (lang/SPEC.md sec. 10). */
#define LOG_FLOOR 1e-6f

/* Documented range and default of every 32-bit slot, from the schema rows. */
typedef struct slot_limits {
    float lo, hi, def;
} slot_limits;

#define LIMITS_FLOAT_(lo, hi, d0, d1, d2) {(float)(lo), (float)(hi), (float)(d0)},
#define LIMITS_ENUM_(lo, hi, d0, d1, d2) {(float)(lo), (float)(hi), (float)(d0)},
#define LIMITS_COLOR_(lo, hi, d0, d1, d2) \
    {(float)(lo), (float)(hi), (float)(d0)}, {(float)(lo), (float)(hi), (float)(d1)}, \
    {(float)(lo), (float)(hi), (float)(d2)},
#define LIMITS_(name, type, lobe, blend, d0, d1, d2, lo, hi, ...) \
    LIMITS_##type##_(lo, hi, d0, d1, d2)
static const slot_limits slot_limit[MTL_PARAM_SLOTS] = {MTL_PARAM_LIST(LIMITS_)};
#undef LIMITS_
#undef LIMITS_FLOAT_
#undef LIMITS_ENUM_
#undef LIMITS_COLOR_

/* The error texel of a failed lookup, channel by channel of the result. */
static const float error_texel[MTL_PROGRAM_MAX_TEX_COUNT] = {1.0f, 0.0f, 1.0f, 1.0f,
                                                             1.0f, 1.0f, 1.0f, 1.0f};

/* x made finite: NaN is 0, beyond +-FLT_MAX is +-FLT_MAX. */
static inline float finite(float x)
{
    if (x != x) return 0.0f;
    return x > FLT_MAX ? FLT_MAX : (x < -FLT_MAX ? -FLT_MAX : x);
}

static inline float smoothstep(float e0, float e1, float x)
{
    if (e0 == e1) return x >= e0 ? 1.0f : 0.0f;
    float t = (x - e0) / (e1 - e0);
    t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
    return t * t * (3.0f - 2.0f * t);
}

/* A negative base has no real power: 0 (the compiler refuses constant ones). */
static inline float safe_pow(float x, float y)
{
    return x < 0.0f ? 0.0f : powf(x, y);
}

/* One TEX op: the sampler's texels, or the error texel; returns 1 on failure. */
static int texture_op(const mtl_program_op *op, float *r, const mtl_texture_sampler *ts)
{
    int first = op->channels >> 4, count = op->channels & 15;
    float s = r[op->src[0]], t = r[op->src[1]], ks = r[op->src[2]], kt = r[op->src[3]];
    float texel[MTL_PROGRAM_MAX_TEX_COUNT];
    int failed = !ts || !ts->lookup ||
                 ts->lookup(ts->user, op->texture, s, t, r[MTL_REG_DUDX] * ks,
                            r[MTL_REG_DVDX] * kt, r[MTL_REG_DUDY] * ks, r[MTL_REG_DVDY] * kt,
                            first, count, texel) != 0;
    for (int c = 0; c < count; c++) r[op->dst + c] = failed ? error_texel[c] : finite(texel[c]);
    return failed;
}

static inline void store(const mtl_program_op *op, const float *r, unsigned char *slots)
{
    const slot_limits *l = &slot_limit[op->dst];
    float v = r[op->src[0]];
    v = v != v ? l->def : (v < l->lo ? l->lo : (v > l->hi ? l->hi : v));
    memcpy(slots + 4u * op->dst, &v, sizeof v);
}

/* The inputs, made finite, then the constants. */
static void load_registers(const mtl_program *p, const mtl_shading_point *sp, float *r)
{
    r[MTL_REG_U] = sp ? finite(sp->u) : 0.0f;
    r[MTL_REG_V] = sp ? finite(sp->v) : 0.0f;
    r[MTL_REG_DUDX] = sp ? finite(sp->dudx) : 0.0f;
    r[MTL_REG_DVDX] = sp ? finite(sp->dvdx) : 0.0f;
    r[MTL_REG_DUDY] = sp ? finite(sp->dudy) : 0.0f;
    r[MTL_REG_DVDY] = sp ? finite(sp->dvdy) : 0.0f;
    memcpy(r + MTL_PROGRAM_INPUTS, p->constants, p->constant_count * sizeof(float));
}

/* Run block's program at sp into *out; see mtl/pattern.h. The op switch is
 * the one long function here, like the lexer's. */
int mtl_pattern_run(const mtl_block *block, const mtl_shading_point *sp,
                    const mtl_texture_sampler *textures, mtl_params *out)
{
    *out = block->params;
    const mtl_program *p = &block->program;
    if (p->op_count == 0) return 0;
    float r[MTL_PROGRAM_MAX_REGISTERS];
    unsigned char *slots = (unsigned char *)out;
    int failed = 0;
    load_registers(p, sp, r);
    for (uint32_t i = 0; i < p->op_count; i++) {
        const mtl_program_op *op = &p->ops[i];
        float a = r[op->src[0]], b = r[op->src[1]], c = r[op->src[2]], x;
        switch (op->code) {
        case MTL_OP_ADD: x = a + b; break;
        case MTL_OP_SUB: x = a - b; break;
        case MTL_OP_MUL: x = a * b; break;
        case MTL_OP_DIV: x = b != 0.0f ? a / b : 0.0f; break;
        case MTL_OP_MIN: x = a < b ? a : b; break;
        case MTL_OP_MAX: x = a > b ? a : b; break;
        case MTL_OP_NEG: x = -a; break;
        case MTL_OP_MIX: x = a + (b - a) * c; break;
        case MTL_OP_CLAMP: x = a < b ? b : (a > c ? c : a); break;
        case MTL_OP_SMOOTHSTEP: x = smoothstep(a, b, c); break;
        case MTL_OP_POW: x = safe_pow(a, b); break;
        case MTL_OP_SQRT: x = a > 0.0f ? sqrtf(a) : 0.0f; break;
        case MTL_OP_LOG: x = logf(a > LOG_FLOOR ? a : LOG_FLOOR); break;
        case MTL_OP_EXP: x = expf(a); break;
        case MTL_OP_TEX: failed += texture_op(op, r, textures); continue;
        case MTL_OP_STORE: store(op, r, slots); continue;
        default: continue; /* validated programs have no other opcode */
        }
        r[op->dst] = finite(x);
    }
    return failed;
}
