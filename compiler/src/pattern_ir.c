/*
 * compiler/src/pattern_ir.c - what varies per shading point, as a DAG of
 * scalar operations, and its emission as a block's pattern program.
 *
 * Nodes are hash-consed as they are made, so equal subexpressions are one
 * node (common-subexpression elimination); an operation on constants folds
 * at once and the identities x + 0, x * 1, x * 0, mix(a, b, 0 or 1),
 * mix(a, a, t), mix(0, 1, t), sqrt(x)^2 for x >= 0, and a clamp of a value
 * already inside its bounds simplify (constant folding; every node carries
 * interval bounds of its values for the last two). Operands always have smaller ids
 * than the nodes that use them, so ids are a topological order: emission
 * walks them once to find what the stored slots need (dead-code
 * elimination), then once to allocate registers by last use and write the ops.
 * Only the slots of lobes that may be active are stored (lower.c), so
 * nothing is computed for an inactive lobe.
 */
#include <float.h>
#include <math.h>
#include <string.h>

#include "internal.h"

/* Nodes of one compile; a surface needs far fewer. */
#define IR_MAX_NODES 16384u
#define IR_HASH_SLOTS (2u * IR_MAX_NODES)

/* Node kinds past the VM's opcodes. */
enum { IR_CONST = MTL_OP_COUNT, IR_INPUT, IR_CHAN };

typedef struct ir_node {
    uint8_t op;        /* mtl_opcode, IR_CONST, IR_INPUT or IR_CHAN */
    uint8_t texture;   /* TEX: index in the compile's texture table */
    uint8_t channels;  /* TEX: first channel << 4 | count */
    uint32_t arg[4];   /* operand nodes; INPUT: arg[0] is the register; CHAN: the TEX
                          node and the channel */
    float k;           /* CONST: the value */
    double lo, hi;     /* bounds of every value the node can take (interval arithmetic);
                          not part of its identity: equal nodes have equal bounds */
} ir_node;

struct pattern_ir {
    ir_node *nodes; /* nodes[0] is unused: node 0 means "constant" in a sym */
    uint32_t count;
    uint32_t *hash; /* node ids by hash, 0: empty */
    int full;       /* IR_MAX_NODES reached (reported at emission) */
};

static pattern_ir *ir_get(mtl_compiler *c)
{
    if (c->ir) return c->ir;
    pattern_ir *ir = mtl_arena_alloc(&c->arena, sizeof *ir);
    if (!ir) return NULL;
    ir->nodes = mtl_arena_alloc(&c->arena, IR_MAX_NODES * sizeof *ir->nodes);
    ir->hash = mtl_arena_alloc(&c->arena, IR_HASH_SLOTS * sizeof *ir->hash);
    if (!ir->nodes || !ir->hash) return NULL;
    ir->count = 1;
    c->ir = ir;
    return ir;
}

static uint32_t node_hash(const ir_node *n)
{
    uint32_t h = 2166136261u, kb;
    memcpy(&kb, &n->k, 4);
    uint32_t words[7] = {n->op | (uint32_t)n->texture << 8 | (uint32_t)n->channels << 16,
                         n->arg[0], n->arg[1], n->arg[2], n->arg[3], kb, 0};
    for (int i = 0; i < 6; i++) h = (h ^ words[i]) * 16777619u;
    return h;
}

static int same_node(const ir_node *a, const ir_node *b)
{
    return a->op == b->op && a->texture == b->texture && a->channels == b->channels &&
           memcmp(a->arg, b->arg, sizeof a->arg) == 0 && memcmp(&a->k, &b->k, 4) == 0;
}

/* ------------------------------------------------------------ bounds -- */

static double min2(double a, double b) { return a < b ? a : b; }
static double max2(double a, double b) { return a > b ? a : b; }

/* The bounds of a product of two intervals (infinite bounds stay infinite;
 * 0 * inf counts as inf, which only widens the result). */
static void bound_mul(double alo, double ahi, double blo, double bhi, double *lo, double *hi)
{
    double p[4] = {alo * blo, alo * bhi, ahi * blo, ahi * bhi};
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int i = 0; i < 4; i++) {
        if (isnan(p[i])) p[i] = i & 1 ? INFINITY : -INFINITY, *lo = -INFINITY, *hi = INFINITY;
        *lo = min2(*lo, p[i]);
        *hi = max2(*hi, p[i]);
    }
}

/* n->lo, n->hi from its operands' bounds; unknown is (-inf, inf). The VM keeps
 * values within +-FLT_MAX, which these bounds contain. */
static void bound_node(const pattern_ir *ir, ir_node *n)
{
    const ir_node *a = &ir->nodes[n->arg[0]], *b = &ir->nodes[n->arg[1]],
                  *t = &ir->nodes[n->arg[2]];
    n->lo = -INFINITY;
    n->hi = INFINITY;
    switch (n->op) {
    case IR_CONST: n->lo = n->hi = n->k; break;
    case MTL_OP_ADD: n->lo = a->lo + b->lo, n->hi = a->hi + b->hi; break;
    case MTL_OP_SUB: n->lo = a->lo - b->hi, n->hi = a->hi - b->lo; break;
    case MTL_OP_MUL: bound_mul(a->lo, a->hi, b->lo, b->hi, &n->lo, &n->hi); break;
    case MTL_OP_MIN: n->lo = min2(a->lo, b->lo), n->hi = min2(a->hi, b->hi); break;
    case MTL_OP_MAX: n->lo = max2(a->lo, b->lo), n->hi = max2(a->hi, b->hi); break;
    case MTL_OP_NEG: n->lo = -a->hi, n->hi = -a->lo; break;
    case MTL_OP_MIX: /* a hull of a and b when t is in [0, 1] */
        if (t->lo >= 0 && t->hi <= 1) n->lo = min2(a->lo, b->lo), n->hi = max2(a->hi, b->hi);
        break;
    case MTL_OP_CLAMP: /* min(max(a, b), t) is monotone in each operand */
        n->lo = min2(max2(a->lo, b->lo), t->lo);
        n->hi = min2(max2(a->hi, b->hi), t->hi);
        break;
    case MTL_OP_SMOOTHSTEP: n->lo = 0, n->hi = 1; break;
    case MTL_OP_SQRT: n->lo = a->lo > 0 ? sqrt(a->lo) : 0, n->hi = a->hi > 0 ? sqrt(a->hi) : 0; break;
    case MTL_OP_EXP: n->lo = 0; break;
    case MTL_OP_POW: n->lo = 0; break;
    default: break;
    }
    if (isnan(n->lo)) n->lo = -INFINITY;
    if (isnan(n->hi)) n->hi = INFINITY;
}

/* The id of a node equal to *n, made if there is none; 0 when out of room. */
static uint32_t intern(mtl_compiler *c, const ir_node *n)
{
    pattern_ir *ir = ir_get(c);
    if (!ir) return 0;
    uint32_t at = node_hash(n) & (IR_HASH_SLOTS - 1u);
    while (ir->hash[at]) {
        if (same_node(&ir->nodes[ir->hash[at]], n)) return ir->hash[at];
        at = (at + 1) & (IR_HASH_SLOTS - 1u);
    }
    if (ir->count >= IR_MAX_NODES) {
        ir->full = 1;
        return 0;
    }
    ir->nodes[ir->count] = *n;
    bound_node(ir, &ir->nodes[ir->count]);
    ir->hash[at] = ir->count;
    return ir->count++;
}

sym sym_const(double k)
{
    sym s = {0, k};
    return s;
}

static sym sym_node(uint32_t node)
{
    sym s = {node, 0};
    return s;
}

/* A constant as a node: finite, in the VM's float precision. */
static uint32_t const_node(mtl_compiler *c, double k)
{
    ir_node n;
    memset(&n, 0, sizeof n);
    n.op = IR_CONST;
    n.k = k > FLT_MAX ? FLT_MAX : (k < -FLT_MAX ? -FLT_MAX : (float)k);
    if (n.k == 0.0f) n.k = 0.0f; /* one zero node for 0 and -0 */
    return intern(c, &n);
}

static uint32_t node_of(mtl_compiler *c, sym s)
{
    return s.node ? s.node : const_node(c, s.k);
}

/* The input register `reg` (MTL_REG_U, ...). */
sym ir_input(mtl_compiler *c, int reg)
{
    ir_node n;
    memset(&n, 0, sizeof n);
    n.op = IR_INPUT;
    n.arg[0] = (uint32_t)reg;
    return sym_node(intern(c, &n));
}

static int is_k(sym s, double k) { return s.node == 0 && s.k == k; }

static int same_sym(sym a, sym b) { return a.node == b.node && (a.node || a.k == b.k); }

/* The VM's operation on constants, in double (mtl/block.h). */
static double fold(mtl_opcode op, double a, double b, double t)
{
    switch (op) {
    case MTL_OP_ADD: return a + b;
    case MTL_OP_SUB: return a - b;
    case MTL_OP_MUL: return a * b;
    case MTL_OP_DIV: return b != 0 ? a / b : 0;
    case MTL_OP_MIN: return a < b ? a : b;
    case MTL_OP_MAX: return a > b ? a : b;
    case MTL_OP_NEG: return -a;
    case MTL_OP_MIX: return a + (b - a) * t;
    case MTL_OP_CLAMP: return a < b ? b : (a > t ? t : a);
    case MTL_OP_SMOOTHSTEP: {
        if (a == b) return t >= a ? 1 : 0;
        double x = (t - a) / (b - a);
        x = x < 0 ? 0 : (x > 1 ? 1 : x);
        return x * x * (3 - 2 * x);
    }
    case MTL_OP_POW: return a < 0 ? 0 : pow(a, b);
    case MTL_OP_SQRT: return a > 0 ? sqrt(a) : 0;
    case MTL_OP_LOG: return log(a > 1e-6 ? a : 1e-6);
    case MTL_OP_EXP: return exp(a);
    default: return 0;
    }
}

static double finite_or_zero(double x)
{
    if (isnan(x)) return 0;
    return x > FLT_MAX ? FLT_MAX : (x < -FLT_MAX ? -FLT_MAX : x);
}

/* Identities that hold for every finite x; returns 1 with *out when one applies. */
static int simplify(const pattern_ir *ir, mtl_opcode op, sym a, sym b, sym t, sym *out)
{
    switch (op) {
    case MTL_OP_CLAMP: /* a clamp its operand's bounds already satisfy */
        if (a.node && !b.node && !t.node && ir->nodes[a.node].lo >= b.k &&
            ir->nodes[a.node].hi <= t.k)
            return *out = a, 1;
        return 0;
    case MTL_OP_ADD:
        if (is_k(a, 0)) return *out = b, 1;
        if (is_k(b, 0)) return *out = a, 1;
        return 0;
    case MTL_OP_SUB: return is_k(b, 0) ? (*out = a, 1) : 0;
    case MTL_OP_MUL:
        if (is_k(a, 0) || is_k(b, 0)) return *out = sym_const(0), 1;
        if (a.node && a.node == b.node && ir->nodes[a.node].op == MTL_OP_SQRT &&
            ir->nodes[ir->nodes[a.node].arg[0]].lo >= 0) /* sqrt(x)^2 = x for x >= 0 */
            return *out = sym_node(ir->nodes[a.node].arg[0]), 1;
        if (is_k(a, 1)) return *out = b, 1;
        if (is_k(b, 1)) return *out = a, 1;
        return 0;
    case MTL_OP_DIV:
        if (is_k(a, 0)) return *out = sym_const(0), 1;
        return is_k(b, 1) ? (*out = a, 1) : 0;
    case MTL_OP_MIN:
    case MTL_OP_MAX: return same_sym(a, b) ? (*out = a, 1) : 0;
    case MTL_OP_MIX:
        if (is_k(t, 0) || same_sym(a, b)) return *out = a, 1;
        if (is_k(a, 0) && is_k(b, 1)) return *out = t, 1;
        return is_k(t, 1) ? (*out = b, 1) : 0;
    default: return 0;
    }
}

static int commutative(mtl_opcode op)
{
    return op == MTL_OP_ADD || op == MTL_OP_MUL || op == MTL_OP_MIN || op == MTL_OP_MAX;
}

/* op applied to up to three operands (unused ones: sym_const(0)). */
sym ir_op(mtl_compiler *c, mtl_opcode op, sym a, sym b, sym t)
{
    int sources = mtl_opcode_sources(op);
    if (!a.node && (sources < 2 || !b.node) && (sources < 3 || !t.node))
        return sym_const(finite_or_zero(fold(op, a.k, b.k, t.k)));
    sym out;
    pattern_ir *ir = ir_get(c);
    if (!ir) return sym_const(0);
    if (simplify(ir, op, a, b, t, &out)) return out;
    ir_node n;
    memset(&n, 0, sizeof n);
    n.op = (uint8_t)op;
    n.arg[0] = node_of(c, a);
    if (sources > 1) n.arg[1] = node_of(c, b);
    if (sources > 2) n.arg[2] = node_of(c, t);
    if (commutative(op) && n.arg[0] > n.arg[1]) {
        uint32_t x = n.arg[0];
        n.arg[0] = n.arg[1];
        n.arg[1] = x;
    }
    return sym_node(intern(c, &n));
}

sym ir_op2(mtl_compiler *c, mtl_opcode op, sym a, sym b)
{
    return ir_op(c, op, a, b, sym_const(0));
}

sym ir_op1(mtl_compiler *c, mtl_opcode op, sym a)
{
    return ir_op(c, op, a, sym_const(0), sym_const(0));
}

/* A lookup of `count` channels from `first` of compile texture `texture` at
 * (s, t) with the constant uv scale (ks, kt); returns the TEX node (0 when out
 * of room). Channel k of the result is ir_channel(c, tex, k). */
uint32_t ir_texture(mtl_compiler *c, uint32_t texture, int first, int count, sym s, sym t,
                    double ks, double kt)
{
    ir_node n;
    memset(&n, 0, sizeof n);
    n.op = MTL_OP_TEX;
    n.texture = (uint8_t)texture;
    n.channels = (uint8_t)(first << 4 | count);
    n.arg[0] = node_of(c, s);
    n.arg[1] = node_of(c, t);
    n.arg[2] = const_node(c, ks);
    n.arg[3] = const_node(c, kt);
    return intern(c, &n);
}

sym ir_channel(mtl_compiler *c, uint32_t tex, int k)
{
    ir_node n;
    memset(&n, 0, sizeof n);
    n.op = IR_CHAN;
    n.arg[0] = tex;
    n.arg[1] = (uint32_t)k;
    return sym_node(tex ? intern(c, &n) : 0);
}

/* ------------------------------------------------------------ emission -- */

typedef struct emitter {
    mtl_compiler *c;
    const ir_node *nodes;
    uint32_t count;
    uint8_t *live;
    uint32_t *last_use; /* the node at which a value is used last */
    int32_t *reg;       /* register of each node, -1: none yet */
    uint8_t in_use[MTL_PROGRAM_MAX_REGISTERS];
    uint32_t temp_base;  /* first register that is neither an input nor a constant */
    uint32_t high_water; /* registers used, for register_count */
    uint32_t tex_map[MTL_PROGRAM_MAX_TEXTURES]; /* compile texture -> block texture + 1 */
    mtl_program *prog;
    int failed;
} emitter;

static int node_sources(const ir_node *n)
{
    if (n->op == MTL_OP_TEX) return 4;
    if (n->op == IR_CHAN) return 1;
    return mtl_opcode_sources(n->op);
}

/* The node whose register holds n's value: a channel's TEX. */
static uint32_t holder(const emitter *em, uint32_t n)
{
    return em->nodes[n].op == IR_CHAN ? em->nodes[n].arg[0] : n;
}

/* Liveness from the roots, then the last use of every live value. */
static void mark_live(emitter *em, const sym *slots)
{
    for (uint32_t s = 0; s < (uint32_t)MTL_PARAM_SLOTS; s++)
        if (slots[s].node) {
            em->live[slots[s].node] = 1;
            em->last_use[holder(em, slots[s].node)] = holder(em, slots[s].node);
        }
    for (uint32_t n = em->count; n-- > 1;)
        if (em->live[n])
            for (int k = 0; k < node_sources(&em->nodes[n]); k++) em->live[em->nodes[n].arg[k]] = 1;
    for (uint32_t n = 1; n < em->count; n++) {
        if (!em->live[n] || em->nodes[n].op == IR_CHAN) continue;
        if (em->last_use[n] < n) em->last_use[n] = n;
        for (int k = 0; k < node_sources(&em->nodes[n]); k++) {
            uint32_t h = holder(em, em->nodes[n].arg[k]);
            if (em->last_use[h] < n) em->last_use[h] = n;
        }
    }
}

static void fail(emitter *em, const char *what, unsigned long have, unsigned long limit)
{
    if (em->failed) return;
    em->failed = 1;
    mtl_diag_report(&em->c->diags, MTL_SEV_ERROR, em->c->surface_span,
                    "the surface's pattern program needs %lu %s; the limit is %lu "
                    "(simplify its expressions or textures)", have, what, limit);
}

/* Constants and inputs get fixed registers before any op. */
static void place_fixed(emitter *em)
{
    mtl_program *p = em->prog;
    for (uint32_t n = 1; n < em->count; n++) {
        if (!em->live[n]) continue;
        if (em->nodes[n].op == IR_INPUT) em->reg[n] = (int32_t)em->nodes[n].arg[0];
        if (em->nodes[n].op != IR_CONST) continue;
        if (p->constant_count >= MTL_PROGRAM_MAX_CONSTANTS) {
            fail(em, "constants", p->constant_count + 1ul, MTL_PROGRAM_MAX_CONSTANTS);
            return;
        }
        em->reg[n] = (int32_t)(MTL_PROGRAM_INPUTS + p->constant_count);
        p->constants[p->constant_count++] = em->nodes[n].k;
    }
    em->temp_base = MTL_PROGRAM_INPUTS + p->constant_count;
    em->high_water = em->temp_base;
}

/* `count` consecutive free registers; -1 when there are none. */
static int32_t take_registers(emitter *em, uint32_t count)
{
    for (uint32_t r = em->temp_base; r + count <= MTL_PROGRAM_MAX_REGISTERS; r++) {
        uint32_t k = 0;
        while (k < count && !em->in_use[r + k]) k++;
        if (k < count) continue;
        for (k = 0; k < count; k++) em->in_use[r + k] = 1;
        if (r + count > em->high_water) em->high_water = r + count;
        return (int32_t)r;
    }
    fail(em, "registers", MTL_PROGRAM_MAX_REGISTERS + 1ul, MTL_PROGRAM_MAX_REGISTERS);
    return -1;
}

static void release(emitter *em, uint32_t n)
{
    uint32_t count = em->nodes[n].op == MTL_OP_TEX ? (em->nodes[n].channels & 15u) : 1u;
    if (em->reg[n] < (int32_t)em->temp_base) return; /* inputs and constants stay */
    for (uint32_t k = 0; k < count; k++) em->in_use[em->reg[n] + (int32_t)k] = 0;
}

static mtl_program_op *new_op(emitter *em)
{
    if (em->prog->op_count >= MTL_PROGRAM_MAX_OPS) {
        fail(em, "operations", MTL_PROGRAM_MAX_OPS + 1ul, MTL_PROGRAM_MAX_OPS);
        return NULL;
    }
    mtl_program_op *op = &em->prog->ops[em->prog->op_count++];
    memset(op, 0, sizeof *op);
    return op;
}

static int32_t reg_of(const emitter *em, uint32_t n)
{
    const ir_node *x = &em->nodes[n];
    return x->op == IR_CHAN ? em->reg[x->arg[0]] + (int32_t)x->arg[1] : em->reg[n];
}

/* Stores of every slot whose value is node n (or a channel of TEX node n). */
static void emit_stores(emitter *em, const sym *slots, uint32_t n)
{
    for (uint32_t s = 0; s < (uint32_t)MTL_PARAM_SLOTS; s++) {
        if (!slots[s].node || holder(em, slots[s].node) != n) continue;
        mtl_program_op *op = new_op(em);
        if (!op) return;
        op->code = MTL_OP_STORE;
        op->dst = (uint8_t)s;
        op->src[0] = (uint8_t)reg_of(em, slots[s].node);
    }
}

/* The block's index of compile texture `t`, adding it to the block's table. */
static int block_texture(emitter *em, uint32_t t, mtl_block *out)
{
    if (em->tex_map[t]) return (int)em->tex_map[t] - 1;
    mtl_program *p = em->prog;
    const compile_texture *ct = &em->c->textures[t];
    mtl_texture_ref *ref = &p->textures[p->texture_count];
    ref->path = mtl_block_intern(out, ct->path);
    ref->colorspace = mtl_block_intern(out, ct->colorspace);
    ref->channels = ct->channels;
    if (ref->path == MTL_SPAN_NONE || ref->colorspace == MTL_SPAN_NONE) {
        fail(em, "string bytes", MTL_BLOCK_STRINGS_MAX + 1ul, MTL_BLOCK_STRINGS_MAX);
        return -1;
    }
    em->tex_map[t] = ++p->texture_count;
    return (int)p->texture_count - 1;
}

static void emit_node(emitter *em, uint32_t n, mtl_block *out)
{
    const ir_node *x = &em->nodes[n];
    int sources = node_sources(x);
    for (int k = 0; k < sources; k++) { /* sources read before dst is written */
        uint32_t h = holder(em, x->arg[k]);
        if (em->last_use[h] == n) release(em, h);
    }
    uint32_t count = x->op == MTL_OP_TEX ? (x->channels & 15u) : 1u;
    em->reg[n] = take_registers(em, count);
    mtl_program_op *op = em->reg[n] < 0 ? NULL : new_op(em);
    if (!op) return;
    op->code = x->op;
    op->dst = (uint8_t)em->reg[n];
    for (int k = 0; k < sources; k++) op->src[k] = (uint8_t)reg_of(em, x->arg[k]);
    if (x->op == MTL_OP_TEX) {
        int t = block_texture(em, x->texture, out);
        op->texture = (uint8_t)(t < 0 ? 0 : t);
        op->channels = x->channels;
    }
}

/* An emitter over the IR's nodes (arena), or NULL when out of memory. */
static emitter *emitter_new(mtl_compiler *c, const pattern_ir *ir, mtl_program *prog)
{
    emitter *em = mtl_arena_alloc(&c->arena, sizeof *em);
    if (!em) return NULL;
    em->c = c;
    em->nodes = ir->nodes;
    em->count = ir->count;
    em->prog = prog;
    em->live = mtl_arena_alloc(&c->arena, ir->count);
    em->last_use = mtl_arena_alloc(&c->arena, ir->count * sizeof *em->last_use);
    em->reg = mtl_arena_alloc(&c->arena, ir->count * sizeof *em->reg);
    return em->live && em->last_use && em->reg ? em : NULL;
}

/* Write the program that stores every slot whose value in `slots` is a node
 * (slots of lobes that can never be active must already be constants) into
 * out->program. Returns 0, or -1 after a diagnostic. */
int ir_emit(mtl_compiler *c, const sym *slots, mtl_block *out)
{
    memset(&out->program, 0, sizeof out->program);
    pattern_ir *ir = c->ir;
    if (ir && ir->full) { /* a node that could not be made read as 0: nothing is trusted */
        mtl_diag_report_nospan(&c->diags, MTL_SEV_ERROR,
                               "the expressions of this compile need more than %u pattern "
                               "nodes; simplify them", IR_MAX_NODES);
        return -1;
    }
    int any = 0;
    for (int s = 0; s < MTL_PARAM_SLOTS; s++) any |= slots[s].node != 0;
    if (!any || !ir) return 0;
    emitter *em = emitter_new(c, ir, &out->program);
    if (!em) return -1;
    mark_live(em, slots);
    place_fixed(em);
    for (uint32_t n = 1; n < em->count && !em->failed; n++) {
        if (!em->live[n]) continue;
        uint8_t op = em->nodes[n].op;
        if (op < MTL_OP_COUNT) emit_node(em, n, out);
        if (op == IR_CHAN) continue;
        emit_stores(em, slots, n);
        if (op < MTL_OP_COUNT && em->last_use[n] == n) release(em, n);
    }
    if (em->failed) {
        memset(&out->program, 0, sizeof out->program);
        return -1;
    }
    out->program.register_count = em->high_water;
    return 0;
}
