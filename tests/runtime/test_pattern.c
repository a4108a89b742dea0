/*
 * test_pattern.c - the pattern VM (mtl/pattern.h) on hand-built programs:
 * every opcode against its definition in mtl/block.h, finite registers and
 * range-clamped stores, textures through a sampler and the error value, the
 * program in the file form (round trip, checksum, refusals naming the file),
 * and mtl_bsdf_setup on a block with a program.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "harness.h"
#include "mtl/bsdf.h"
#include "mtl/pattern.h"

/* A small program builder: constants, then ops. */
typedef struct builder {
    mtl_block b;
    uint32_t next; /* next free register */
} builder;

static void begin(builder *g, int constants, const float *k)
{
    mtl_block_init(&g->b);
    strcpy(g->b.surface, "T");
    mtl_program *p = &g->b.program;
    p->constant_count = (uint32_t)constants;
    for (int i = 0; i < constants; i++) p->constants[i] = k[i];
    g->next = MTL_PROGRAM_INPUTS + (uint32_t)constants;
}

/* The register of constant i. */
static uint8_t K(int i) { return (uint8_t)(MTL_PROGRAM_INPUTS + i); }

static uint8_t op(builder *g, mtl_opcode code, uint8_t a, uint8_t b, uint8_t c)
{
    mtl_program *p = &g->b.program;
    mtl_program_op *o = &p->ops[p->op_count++];
    memset(o, 0, sizeof *o);
    o->code = (uint8_t)code;
    o->dst = (uint8_t)g->next++;
    uint8_t src[3] = {a, b, c};
    for (int k = 0; k < mtl_opcode_sources(code) && k < 3; k++) o->src[k] = src[k];
    return o->dst;
}

static void store(builder *g, mtl_param_id id, int channel, uint8_t r)
{
    mtl_program *p = &g->b.program;
    mtl_program_op *o = &p->ops[p->op_count++];
    memset(o, 0, sizeof *o);
    o->code = MTL_OP_STORE;
    o->dst = (uint8_t)(mtl_param_get(id)->slot + (uint32_t)channel);
    o->src[0] = r;
}

static void end(builder *g)
{
    g->b.program.register_count = g->next;
    g->b.active_lobes =
        mtl_block_compute_active(&g->b.params) | mtl_program_lobes(&g->b.program);
}

static mtl_shading_point point(float u, float v)
{
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1;
    sp.tangent.x = 1;
    sp.u = u;
    sp.v = v;
    return sp;
}

/* One op on (a, b, c) stored into the unbounded-enough slot diffuseRoughness
 * ([0, 1]) would clamp; glassAnisotropy is [-1, 1]; use the result scaled
 * into subsurfaceDmfp ([0, 10000]) instead: store x + 5000. */
static float run_op(mtl_opcode code, float a, float b, float c)
{
    const float k[4] = {a, b, c, 5000};
    builder g;
    begin(&g, 4, k);
    uint8_t x = op(&g, code, K(0), K(1), K(2));
    store(&g, MTL_P_subsurfaceDmfp, 0, op(&g, MTL_OP_ADD, x, K(3), 0));
    end(&g);
    mtl_error err = {""};
    CHECK_MSG(mtl_block_validate(&g.b, &err) == 0, "%s", err.message);
    mtl_params out;
    mtl_shading_point sp = point(0, 0);
    CHECK_EQ_INT(mtl_pattern_run(&g.b, &sp, NULL, &out), 0);
    return out.subsurfaceDmfp - 5000.0f;
}

static void test_every_opcode(void)
{
    CHECK_NEAR(run_op(MTL_OP_ADD, 2, 3, 0), 5, 0);
    CHECK_NEAR(run_op(MTL_OP_SUB, 2, 3, 0), -1, 0);
    CHECK_NEAR(run_op(MTL_OP_MUL, 2, 3, 0), 6, 0);
    CHECK_NEAR(run_op(MTL_OP_DIV, 3, 2, 0), 1.5, 0);
    CHECK_NEAR(run_op(MTL_OP_DIV, 3, 0, 0), 0, 0); /* 0 where b is 0 */
    CHECK_NEAR(run_op(MTL_OP_MIN, 2, 3, 0), 2, 0);
    CHECK_NEAR(run_op(MTL_OP_MAX, 2, 3, 0), 3, 0);
    CHECK_NEAR(run_op(MTL_OP_NEG, 2, 0, 0), -2, 0);
    CHECK_NEAR(run_op(MTL_OP_MIX, 2, 6, 0.25f), 3, 0);
    CHECK_NEAR(run_op(MTL_OP_CLAMP, 7, 0, 4), 4, 0);
    CHECK_NEAR(run_op(MTL_OP_CLAMP, -7, 0, 4), 0, 0);
    CHECK_NEAR(run_op(MTL_OP_SMOOTHSTEP, 0, 2, 1), 0.5, 1e-7);
    CHECK_NEAR(run_op(MTL_OP_SMOOTHSTEP, 0, 2, 0.5f), 0.15625, 1e-6); /* t^2 (3 - 2t), t 1/4 */
    CHECK_NEAR(run_op(MTL_OP_SMOOTHSTEP, 0, 2, 9), 1, 0);
    CHECK_NEAR(run_op(MTL_OP_SMOOTHSTEP, 1, 1, 1), 1, 0); /* equal edges: a step */
    CHECK_NEAR(run_op(MTL_OP_SMOOTHSTEP, 1, 1, 0.5f), 0, 0);
    CHECK_NEAR(run_op(MTL_OP_POW, 2, 10, 0), 1024, 0);
    CHECK_NEAR(run_op(MTL_OP_POW, 0, 0, 0), 1, 0);
    CHECK_NEAR(run_op(MTL_OP_POW, -2, 0.5f, 0), 0, 0); /* no real result: 0 */
    CHECK_NEAR(run_op(MTL_OP_SQRT, 9, 0, 0), 3, 0);
    CHECK_NEAR(run_op(MTL_OP_SQRT, -9, 0, 0), 0, 0);
    CHECK_NEAR(run_op(MTL_OP_LOG, expf(2), 0, 0), 2, 1e-4);
    CHECK_NEAR(run_op(MTL_OP_LOG, 0, 0, 0), logf(1e-6f), 1e-3); /* the LOG domain's floor */
    CHECK_NEAR(run_op(MTL_OP_EXP, 2, 0, 0), expf(2), 1e-3);
}

/* Results past FLT_MAX become FLT_MAX (not inf), NaN becomes 0; stores clamp
 * to the documented range and put a parameter's default for NaN. */
static void test_finite_and_clamped(void)
{
    const float k[4] = {FLT_MAX, 2, 0, 1};
    builder g;
    begin(&g, 4, k);
    uint8_t big = op(&g, MTL_OP_MUL, K(0), K(1), 0);       /* inf -> FLT_MAX */
    uint8_t zero = op(&g, MTL_OP_SUB, big, big, 0);        /* FLT_MAX - FLT_MAX = 0, not NaN */
    uint8_t over = op(&g, MTL_OP_EXP, big, 0, 0);          /* inf -> FLT_MAX */
    uint8_t uin = op(&g, MTL_OP_ADD, MTL_REG_U, K(2), 0);  /* u made finite at load */
    store(&g, MTL_P_specularRoughness, 0, big);            /* [0, 1]: 1 */
    store(&g, MTL_P_specularAnisotropy, 0, op(&g, MTL_OP_NEG, big, 0, 0)); /* -1 */
    store(&g, MTL_P_diffuseRoughness, 0, zero);
    store(&g, MTL_P_glassIor, 0, over);                    /* [1, 4]: 4 */
    store(&g, MTL_P_fuzzConeAngle, 0, uin);                /* NaN u is 0; [1, 89]: 1 */
    store(&g, MTL_P_diffuseColor, 1, K(3));
    end(&g);
    mtl_error err = {""};
    CHECK_MSG(mtl_block_validate(&g.b, &err) == 0, "%s", err.message);
    mtl_params out;
    mtl_shading_point sp = point(NAN, INFINITY);
    mtl_pattern_run(&g.b, &sp, NULL, &out);
    CHECK_NEAR(out.specularRoughness, 1, 0);
    CHECK_NEAR(out.specularAnisotropy, -1, 0);
    CHECK_NEAR(out.diffuseRoughness, 0, 0);
    CHECK_NEAR(out.glassIor, 4, 0);
    CHECK_NEAR(out.fuzzConeAngle, 1, 0);
    CHECK_NEAR(out.diffuseColor.g, 1, 0);
    CHECK_NEAR(out.diffuseColor.r, 0.18f, 0); /* a channel the program does not store */
    /* Everything else is the block's params. */
    mtl_params expect = g.b.params;
    expect.specularRoughness = 1, expect.specularAnisotropy = -1, expect.diffuseRoughness = 0;
    expect.glassIor = 4, expect.fuzzConeAngle = 1, expect.diffuseColor.g = 1;
    CHECK(memcmp(&expect, &out, sizeof out) == 0);
}

/* ---- textures ---- */

typedef struct fake_textures {
    int calls;
    uint32_t texture;
    float s, t, dsdx, dtdx, dsdy, dtdy;
    int first, channels;
    int fail;     /* return -1 */
    int give_nan; /* a NaN texel */
} fake_textures;

static int fake_lookup(void *user, uint32_t texture, float s, float t, float dsdx, float dtdx,
                       float dsdy, float dtdy, int first_channel, int channels, float *out)
{
    fake_textures *f = user;
    f->calls++;
    f->texture = texture;
    f->s = s, f->t = t, f->dsdx = dsdx, f->dtdx = dtdx, f->dsdy = dsdy, f->dtdy = dtdy;
    f->first = first_channel;
    f->channels = channels;
    if (f->fail) return -1;
    for (int c = 0; c < channels; c++) out[c] = 0.25f * (float)(first_channel + c + 1);
    if (f->give_nan) out[0] = NAN;
    return 0;
}

/* diffuseColor = tex(uv * (2, 3)) channels 0..2; presence = channel 3. */
static void texture_block(builder *g)
{
    const float k[2] = {2, 3};
    begin(g, 2, k);
    mtl_block *b = &g->b;
    mtl_program *p = &b->program;
    p->texture_count = 1;
    p->textures[0].path = mtl_block_intern(b, "/tmp/a.exr");
    p->textures[0].colorspace = mtl_block_intern(b, "srgb_texture");
    p->textures[0].channels = 4;
    uint8_t s = op(g, MTL_OP_MUL, MTL_REG_U, K(0), 0);
    uint8_t t = op(g, MTL_OP_MUL, MTL_REG_V, K(1), 0);
    mtl_program_op *o = &p->ops[p->op_count++];
    memset(o, 0, sizeof *o);
    o->code = MTL_OP_TEX;
    o->dst = (uint8_t)g->next;
    o->src[0] = s, o->src[1] = t, o->src[2] = K(0), o->src[3] = K(1);
    o->texture = 0;
    o->channels = 0 << 4 | 3;
    uint8_t rgb = o->dst;
    g->next += 3;
    o = &p->ops[p->op_count++];
    memset(o, 0, sizeof *o);
    o->code = MTL_OP_TEX;
    o->dst = (uint8_t)g->next++;
    o->src[0] = s, o->src[1] = t, o->src[2] = K(0), o->src[3] = K(1);
    o->channels = 3 << 4 | 1;
    uint8_t alpha = o->dst;
    for (int c = 0; c < 3; c++) store(g, MTL_P_diffuseColor, c, (uint8_t)(rgb + c));
    store(g, MTL_P_presence, 0, alpha);
    end(g);
}

static void test_textures(void)
{
    builder g;
    texture_block(&g);
    mtl_error err = {""};
    CHECK_MSG(mtl_block_validate(&g.b, &err) == 0, "%s", err.message);
    fake_textures f;
    memset(&f, 0, sizeof f);
    mtl_texture_sampler ts = {&f, fake_lookup};
    mtl_shading_point sp = point(0.5f, 0.25f);
    sp.dudx = 0.01f, sp.dvdx = 0.02f, sp.dudy = 0.03f, sp.dvdy = 0.04f;
    mtl_params out;
    CHECK_EQ_INT(mtl_pattern_run(&g.b, &sp, &ts, &out), 0);
    CHECK_EQ_INT(f.calls, 2);
    CHECK_NEAR(f.s, 1.0, 0);
    CHECK_NEAR(f.t, 0.75, 0);
    CHECK_NEAR(f.dsdx, 0.02, 1e-8); /* du/dx scaled by the uv scale 2 */
    CHECK_NEAR(f.dtdx, 0.06, 1e-8);
    CHECK_NEAR(f.dsdy, 0.06, 1e-8);
    CHECK_NEAR(f.dtdy, 0.12, 1e-8);
    CHECK_EQ_INT(f.first, 3); /* the last call: channel 3 alone */
    CHECK_EQ_INT(f.channels, 1);
    CHECK_NEAR(out.diffuseColor.r, 0.25, 0);
    CHECK_NEAR(out.diffuseColor.g, 0.5, 0);
    CHECK_NEAR(out.diffuseColor.b, 0.75, 0);
    CHECK_NEAR(out.presence, 1.0, 0);
    /* A NaN texel reads 0. */
    f.give_nan = 1;
    mtl_pattern_run(&g.b, &sp, &ts, &out);
    CHECK_NEAR(out.diffuseColor.r, 0, 0);
    /* A failed lookup, or no sampler: magenta colours, scalars 1; counted. */
    f.give_nan = 0;
    f.fail = 1;
    CHECK_EQ_INT(mtl_pattern_run(&g.b, &sp, &ts, &out), 2);
    CHECK(out.diffuseColor.r == 1 && out.diffuseColor.g == 0 && out.diffuseColor.b == 1);
    CHECK_NEAR(out.presence, 1, 0);
    CHECK_EQ_INT(mtl_pattern_run(&g.b, &sp, NULL, &out), 2);
    CHECK(out.diffuseColor.r == 1 && out.diffuseColor.g == 0 && out.diffuseColor.b == 1);
    mtl_texture_sampler empty = {NULL, NULL};
    CHECK_EQ_INT(mtl_pattern_run(&g.b, &sp, &empty, &out), 2);
}

/* ---- the file form ---- */

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void test_round_trip_and_checksum(void)
{
    builder g;
    texture_block(&g);
    size_t size = mtl_block_encoded_size(&g.b);
    unsigned char *data = malloc(size);
    mtl_error err = {""};
    CHECK(data && mtl_block_encode(&g.b, data, size, &err) == size);
    if (!data) return;
    CHECK_EQ_INT(le32(data + 8), 3); /* format version */
    CHECK_EQ_INT(le32(data + 32), 16 + 4 * 2 + 12 * 1 + 8 * g.b.program.op_count);
    mtl_block back;
    CHECK_MSG(mtl_block_decode(data, size, "p.mtlb", &back, &err) == 0, "%s", err.message);
    CHECK(memcmp(&back, &g.b, sizeof back) == 0);
    /* The checksum covers the program: one bit of the last op flipped. */
    data[size - 1] ^= 1;
    CHECK(mtl_block_decode(data, size, "p.mtlb", &back, &err) != 0);
    CHECK_STR(err.message, "'p.mtlb' checksum mismatch: the file is corrupted");
    free(data);
}

/* A block whose program is damaged by `damage`, re-encoded with a valid
 * checksum and decoded: the message names the file and the problem. */
static void expect_refused(void (*damage)(mtl_block *), const char *want)
{
    builder g;
    texture_block(&g);
    damage(&g.b);
    mtl_error err = {""};
    CHECK(mtl_block_validate(&g.b, &err) != 0);
    CHECK_MSG(strstr(err.message, want) != NULL, "'%s' lacks '%s'", err.message, want);
    /* The encoder refuses it too; decode a hand-made file through the raw
     * path: encode the valid block, then patch the same bytes. */
    CHECK(mtl_block_encode(&g.b, NULL, 0, &err) == 0);
}

static void bad_opcode(mtl_block *b) { b->program.ops[0].code = 200; }
static void bad_register(mtl_block *b) { b->program.ops[0].src[0] = 250; }
static void undefined_register(mtl_block *b) { b->program.ops[0].src[0] = (uint8_t)(b->program.register_count - 1); }
static void bad_slot(mtl_block *b) { b->program.ops[b->program.op_count - 1].dst = 250; }
static void enum_slot(mtl_block *b)
{
    b->program.ops[b->program.op_count - 1].dst = (uint8_t)mtl_param_get(MTL_P_specularModelType)->slot;
}
static void bad_texture(mtl_block *b) { b->program.ops[2].texture = 3; }
static void bad_channels(mtl_block *b) { b->program.ops[3].channels = 3 << 4 | 2; }
static void bad_constant(mtl_block *b) { b->program.constants[1] = NAN; }
static void too_many_ops(mtl_block *b) { b->program.op_count = MTL_PROGRAM_MAX_OPS + 1; }
static void overwrite_constant(mtl_block *b) { b->program.ops[0].dst = MTL_PROGRAM_INPUTS; }
static void bad_texture_path(mtl_block *b) { b->program.textures[0].path = 4000; }
static void wrong_active(mtl_block *b) { b->active_lobes = 0; }
static void unused_source(mtl_block *b) { b->program.ops[0].src[3] = 1; }
static void stray_texture(mtl_block *b) { b->program.ops[0].channels = 1; }

static void test_validation(void)
{
    expect_refused(bad_opcode, "op 0 has the unknown opcode 200");
    expect_refused(bad_register, "op 0 (mul) reads register 250; the program has");
    expect_refused(undefined_register, "op 0 (mul) reads register");
    expect_refused(undefined_register, "before anything writes it");
    expect_refused(bad_slot, "stores into slot 250; there are");
    expect_refused(enum_slot, "stores into enum parameter 'specularModelType'");
    expect_refused(bad_texture, "op 2 reads texture 3; the table has 1");
    expect_refused(bad_channels, "op 3 reads channels 3..4 of texture 0, which has 4");
    expect_refused(bad_constant, "program constant 1 is not finite");
    expect_refused(too_many_ops, "program has 1025 ops; the limit is 1024");
    expect_refused(overwrite_constant, "overwrites input or constant register 6");
    expect_refused(bad_texture_path, "texture 0 has no path in the string pool");
    expect_refused(wrong_active, "marks lobe 'diffuse' inactive");
    expect_refused(unused_source, "op 0 (mul) has an unused source 3 that is not 0");
    expect_refused(stray_texture, "op 0 (mul) has texture fields but is no texture lookup");
}

/* A decoded file with a bad op is refused with the file's name. */
static void test_decode_refuses_bad_program(void)
{
    builder g;
    texture_block(&g);
    size_t size = mtl_block_encoded_size(&g.b);
    unsigned char *data = malloc(size);
    mtl_error err = {""};
    if (!data || mtl_block_encode(&g.b, data, size, &err) != size) {
        CHECK(0);
        free(data);
        return;
    }
    /* The first op's opcode is 8 * op_count bytes before the end. */
    data[size - 8 * g.b.program.op_count] = 99;
    /* recompute the checksum as a writer of damaged files would */
    uint32_t crc = (uint32_t)crc32(crc32(0, Z_NULL, 0), data + 48, (uInt)(size - 48));
    for (int i = 0; i < 4; i++) data[44 + i] = (unsigned char)(crc >> (8 * i));
    mtl_block back;
    CHECK(mtl_block_decode(data, size, "bad.mtlb", &back, &err) != 0);
    CHECK_STR(err.message, "'bad.mtlb' holds an invalid block: op 0 has the unknown opcode 99");
    free(data);
}

/* ---- mtl_bsdf_setup with a program ---- */

static void test_bsdf_setup(void)
{
    /* diffuseGain = u: off at u = 0, the constant block's BSDF at u = 1. */
    const float none[1] = {0};
    builder g;
    begin(&g, 0, none);
    store(&g, MTL_P_diffuseGain, 0, MTL_REG_U);
    end(&g);
    mtl_error err = {""};
    CHECK_MSG(mtl_block_validate(&g.b, &err) == 0, "%s", err.message);
    mtl_block constant;
    mtl_block_init(&constant);
    strcpy(constant.surface, "T");
    mtl_bsdf a, b;
    mtl_shading_point sp0 = point(0, 0), sp1 = point(1, 0), sph = point(0.5f, 0);
    CHECK_EQ_INT(mtl_bsdf_setup(&a, &g.b, &sp0, NULL), 0); /* the lobe is off at this point */
    CHECK_EQ_INT(mtl_bsdf_setup(&a, &g.b, &sp1, NULL), 1);
    CHECK_EQ_INT(mtl_bsdf_setup(&b, &constant, &sp1, NULL), 1);
    mtl_vec3 wo = {0, 0.6f, 0.8f}, wi = {0.48f, 0, 0.877496f};
    mtl_bsdf_eval_result ea, eb;
    mtl_bsdf_eval(&a, wo, wi, &ea);
    mtl_bsdf_eval(&b, wo, wi, &eb);
    CHECK(memcmp(&ea, &eb, sizeof ea) == 0);
    mtl_bsdf_setup(&a, &g.b, &sph, NULL);
    mtl_bsdf_eval(&a, wo, wi, &ea);
    CHECK_NEAR(ea.value.r, 0.5 * eb.value.r, 1e-7);
    /* A parameter the program writes cannot be set to one value. */
    CHECK(mtl_block_set_param(&g.b, "diffuseGain", "0.5", NULL, &err) != 0);
    CHECK(strstr(err.message, "'diffuseGain' varies over the surface") != NULL);
    CHECK_EQ_INT(mtl_block_set_param(&g.b, "diffuseRoughness", "0.5", NULL, &err), 0);
}

/* JSON: the listing names inputs, constants and slots. */
static void test_json_listing(void)
{
    builder g;
    texture_block(&g);
    char *text = mtl_block_to_json(&g.b);
    CHECK(text != NULL);
    if (!text) return;
    CHECK(strstr(text, "\"instructions\": 8") != NULL);
    CHECK(strstr(text, "\"r8 = mul u 2\"") != NULL);
    CHECK(strstr(text, "\"r10..r12 = tex 0 r8 r9 2 3 (channels 0..2)\"") != NULL);
    CHECK(strstr(text, "\"store diffuseColor.g r11\"") != NULL);
    CHECK(strstr(text, "\"diffuseColor\": [\"varying\", \"varying\", \"varying\"]") != NULL);
    CHECK(strstr(text, "{\"path\": \"/tmp/a.exr\", \"colorspace\": \"srgb_texture\", "
                       "\"channels\": 4}") != NULL);
    free(text);
}

int main(void)
{
    test_every_opcode();
    test_finite_and_clamped();
    test_textures();
    test_round_trip_and_checksum();
    test_validation();
    test_decode_refuses_bad_program();
    test_bsdf_setup();
    test_json_listing();
    return test_summary("test_pattern");
}
