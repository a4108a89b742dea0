/*
 * test_texture_limits.c - mtl_texture_open refuses absurd sizes with a
 * message that names the file, without reading the pixels: a PNG whose
 * header claims 200000 x 200000 texels (a 100-byte file), and a raw MIP
 * texture one texel wider than MTL_TEXTURE_MAX_SIDE; one exactly at the
 * limit opens. Argument: a scratch folder.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <zlib.h>

#include "harness.h"
#include "mtl/texture.h"

static void be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

/* One PNG chunk: length, type, data, CRC of type and data. */
static void chunk(FILE *f, const char *type, const uint8_t *data, uint32_t n)
{
    uint8_t head[8], crc[4];
    be32(head, n);
    memcpy(head + 4, type, 4);
    uLong c = crc32(crc32(0L, Z_NULL, 0), (const Bytef *)type, 4);
    if (n) c = crc32(c, data, n);
    be32(crc, (uint32_t)c);
    fwrite(head, 1, 8, f);
    if (n) fwrite(data, 1, n, f);
    fwrite(crc, 1, 4, f);
}

/* A grey 8-bit PNG whose header says w x h, with almost no pixel data. */
static int write_claiming_png(const char *path, uint32_t w, uint32_t h)
{
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    uint8_t ihdr[13] = {0};
    be32(ihdr, w);
    be32(ihdr + 4, h);
    ihdr[8] = 8; /* bit depth; colour type 0 (grey) */
    uint8_t raw[64] = {0}, packed[128];
    uLongf n = sizeof packed;
    compress(packed, &n, raw, sizeof raw);
    fwrite(sig, 1, 8, f);
    chunk(f, "IHDR", ihdr, 13);
    chunk(f, "IDAT", packed, (uint32_t)n);
    chunk(f, "IEND", NULL, 0);
    return fclose(f);
}

static int write_strip_mip(const char *path, unsigned width)
{
    mtl_texture_image img = {width, 1, 1, calloc(width, sizeof(float))};
    mtl_error err = {{0}};
    if (!img.pixels) return -1;
    int rc = mtl_texture_image_write_mip(path, &img, NULL, &err);
    free(img.pixels);
    CHECK_MSG(rc == 0, "write_mip: %s", err.message);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_texture_limits SCRATCH_FOLDER\n");
        return 2;
    }
    char png[1024], wide[1024], edge[1024];
    snprintf(png, sizeof png, "%s/claims_200000.png", argv[1]);
    snprintf(wide, sizeof wide, "%s/wide_65537.tx", argv[1]);
    snprintf(edge, sizeof edge, "%s/wide_65536.tx", argv[1]);
    mtl_error err = {{0}};
    mtl_texture_system *ts = mtl_texture_system_create(NULL, &err);
    CHECK_MSG(ts != NULL, "texture system: %s", err.message);
    if (!ts) return test_summary("test_texture_limits");

    CHECK(write_claiming_png(png, 200000, 200000) == 0);
    clock_t start = clock();
    err.message[0] = 0;
    CHECK(mtl_texture_open(ts, png, "srgb_texture", NULL, &err) < 0);
    double seconds = (double)(clock() - start) / CLOCKS_PER_SEC;
    CHECK_MSG(strstr(err.message, png) && strstr(err.message, "200000"), "got '%s'", err.message);
    CHECK_MSG(seconds < 2.0, "refusing took %.2f s", seconds);

    if (write_strip_mip(wide, MTL_TEXTURE_MAX_SIDE + 1) == 0) {
        err.message[0] = 0;
        CHECK(mtl_texture_open(ts, wide, "raw", NULL, &err) < 0);
        CHECK_MSG(strstr(err.message, wide) &&
                      strstr(err.message, "65537 x 1 texels; the limit is 65536 on a side"),
                  "got '%s'", err.message);
    }
    if (write_strip_mip(edge, MTL_TEXTURE_MAX_SIDE) == 0) {
        int channels = 0;
        err.message[0] = 0;
        CHECK_MSG(mtl_texture_open(ts, edge, "raw", &channels, &err) >= 0, "at the limit: %s",
                  err.message);
        CHECK_EQ_INT(channels, 1);
    }
    mtl_texture_system_destroy(ts);
    return test_summary("test_texture_limits");
}
