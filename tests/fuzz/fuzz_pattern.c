/*
 * fuzz_pattern.c - libFuzzer target for the pattern VM (mtl/pattern.h) and
 * the BSDF it feeds: a program from the fuzz bytes, if it validates, runs at
 * shading points with ordinary and hostile inputs (NaN, infinities, huge uv
 * and derivatives) and a texture sampler that returns hostile texels. Every
 * run must give parameters that pass mtl_block_validate as a constant block
 * (finite, inside the hard and documented ranges, enums in their sets), and
 * the BSDF set up from them must give finite, non-negative values and pdfs.
 *
 * Input: a .mtlb file image (its checksum made right, so the fuzzer reaches
 * the checks behind it), or raw bytes read as
 *   u8 constant count (mod 33), u8 texture count (mod 5), u8 texel mode,
 *   the constants (4-byte floats; a non-finite one becomes its bits' low 16
 *   as a whole number), one channel byte per texture (1 + b mod 4), then 8-byte ops.
 * Built with -Dfuzzers=true (clang); the normal build replays the corpus
 * (replay.c). Run: build-fuzz/tests/fuzz/fuzz_pattern CORPUS -max_total_time=60
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <zlib.h>

#include "mtl/block.h"
#include "mtl/bsdf.h"
#include "mtl/pattern.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Texels a hostile sampler returns, chosen by the mode byte and the lookup. */
static const float hostile[8] = {NAN, INFINITY, -INFINITY, 1e30f, -1.0f, 0.5f, FLT_MAX, 1e-42f};

typedef struct sampler_state {
    uint8_t mode;
    uint32_t calls;
} sampler_state;

static int lookup(void *user, uint32_t texture, float s, float t, float dsdx, float dtdx,
                  float dsdy, float dtdy, int first, int channels, float *out)
{
    sampler_state *st = user;
    (void)s, (void)t, (void)dsdx, (void)dtdx, (void)dsdy, (void)dtdy;
    uint32_t k = st->mode + texture * 3u + (uint32_t)first + st->calls++;
    for (int c = 0; c < channels; c++) out[c] = hostile[(k + (uint32_t)c) & 7u];
    return (st->mode & 0x80) && (k & 1u) ? -1 : 0; /* some lookups fail */
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* A .mtlb image, checksum fixed; 0 when it decoded. */
static int from_block_file(const uint8_t *data, size_t size, mtl_block *b)
{
    if (size < MTL_BLOCK_HEADER_SIZE || size > (1u << 20) || memcmp(data, "MTLB", 4) != 0)
        return -1;
    uint8_t *fixed = malloc(size);
    if (!fixed) return -1;
    memcpy(fixed, data, size);
    uint32_t crc = (uint32_t)crc32(crc32(0L, Z_NULL, 0), fixed + MTL_BLOCK_HEADER_SIZE,
                                   (uInt)(size - MTL_BLOCK_HEADER_SIZE));
    for (int i = 0; i < 4; i++) fixed[44 + i] = (uint8_t)(crc >> (8 * i));
    mtl_error err;
    int rc = mtl_block_decode(fixed, size, "fuzz", b, &err);
    free(fixed);
    return rc;
}

/* Raw bytes as a program on a default block (see the file comment). */
static void from_raw(const uint8_t *data, size_t size, mtl_block *b)
{
    mtl_block_init(b);
    if (size < 3) return;
    mtl_program *p = &b->program;
    uint32_t nc = data[0] % 33u, nt = data[1] % 5u, at = 3;
    for (uint32_t i = 0; i < nc && at + 4 <= size; i++, at += 4) {
        uint32_t bits = le32(data + at);
        float f;
        memcpy(&f, &bits, sizeof f);
        p->constants[p->constant_count++] = isfinite(f) ? f : (float)(bits & 0xffffu);
    }
    for (uint32_t i = 0; i < nt && at < size; i++, at++) {
        p->textures[i].path = mtl_block_intern(b, i & 1 ? "a.exr" : "b.png");
        p->textures[i].colorspace = mtl_block_intern(b, i & 2 ? "raw" : "srgb_texture");
        p->textures[i].channels = 1u + data[at] % 4u;
        p->texture_count++;
    }
    for (; at + 8 <= size && p->op_count < MTL_PROGRAM_MAX_OPS; at += 8)
        memcpy(&p->ops[p->op_count++], data + at, 8);
    if (p->op_count == 0) {
        memset(p, 0, sizeof *p);
        return;
    }
    p->register_count = MTL_PROGRAM_MAX_REGISTERS;
    b->active_lobes = mtl_block_compute_active(&b->params) | mtl_program_lobes(p);
}

/* out must be a valid constant block's parameters. */
static void check_params(const mtl_block *b, const mtl_params *out)
{
    static mtl_block flat;
    mtl_error err;
    flat = *b;
    flat.params = *out;
    memset(&flat.program, 0, sizeof flat.program);
    flat.active_lobes = mtl_block_kind_active(b->kind, out); /* surface lobes, or hair */
    if (mtl_block_validate(&flat, &err) != 0) abort();
}

static int finite_rgb(mtl_rgb c)
{
    return isfinite(c.r) && isfinite(c.g) && isfinite(c.b) && c.r >= 0 && c.g >= 0 && c.b >= 0;
}

/* The BSDF at sp (with its direction table when `tabulate`): finite,
 * non-negative values and pdfs in a few directions. */
static void check_bsdf(const mtl_block *b, const mtl_shading_point *sp,
                       const mtl_texture_sampler *ts, int tabulate)
{
    static const mtl_vec3 dirs[4] = {{0, 0, 1}, {0.6f, 0, 0.8f}, {-0.8f, 0.1f, 0.59f},
                                     {0.3f, 0.4f, -0.866f}};
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.textures = ts;
    opt.tabulate = tabulate;
    mtl_bsdf bsdf;
    if (mtl_bsdf_setup(&bsdf, b, sp, &opt) == 0) return;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            mtl_bsdf_eval_result r;
            mtl_bsdf_eval(&bsdf, dirs[i], dirs[j], &r);
            if (!finite_rgb(r.value) || !(r.pdf >= 0) || !isfinite(r.pdf) ||
                !(r.pdf_reverse >= 0) || !isfinite(r.pdf_reverse))
                abort();
        }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static mtl_block block;
    static const float uvs[6][2] = {{0, 0}, {0.5f, 0.25f}, {1, 1}, {-3, 7}, {NAN, INFINITY},
                                    {1e30f, -1e30f}};
    if (from_block_file(data, size, &block) != 0) from_raw(data, size, &block);
    mtl_error err;
    if (mtl_block_validate(&block, &err) != 0) return 0;
    sampler_state st = {size > 2 ? data[2] : 0, 0};
    mtl_texture_sampler ts = {&st, lookup};
    for (int i = 0; i < 6; i++) {
        mtl_shading_point sp;
        memset(&sp, 0, sizeof sp);
        sp.normal.z = 1;
        sp.tangent.x = 1;
        sp.u = uvs[i][0];
        sp.v = uvs[i][1];
        sp.dudx = sp.dvdy = i < 3 ? 0.01f : uvs[i][1];
        sp.dvdx = sp.dudy = i < 3 ? 0 : uvs[i][0];
        mtl_params out;
        mtl_pattern_run(&block, &sp, i & 1 ? &ts : NULL, &out);
        check_params(&block, &out);
        if (i < 4) check_bsdf(&block, &sp, i & 1 ? &ts : NULL, i == 2);
    }
    return 0;
}
