/*
 * tests/texture/test_texture.c - mtl/texture.h: exact texels at their
 * centres, the sRGB conversion done at open, the average under a huge
 * footprint, the open errors, a texture that disappears after open (error
 * colour, one warning), and concurrent lookups from two threads.
 *
 * Usage: test_texture WORK_DIR (files are written there; the cache folder is
 * $MTL_TEXTURE_CACHE, which meson sets to a folder of the build tree).
 */
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "mtl/texture.h"
#include "texture_io.h"

static char work[1024];
static const texture_io_api *io;

/* A deterministic value for texel (x, y), channel c. */
static float texel_value(unsigned x, unsigned y, unsigned c)
{
    uint32_t h = (x * 73856093u) ^ (y * 19349663u) ^ (c * 83492791u);
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return (float)(h & 0xffff) / 65535.0f;
}

/* Write a W x H x C image of texel_value (or `fill` when >= 0) to work/name. */
static void write_image(const char *name, unsigned w, unsigned h, unsigned c, float fill,
                        int mip, char *path, size_t cap)
{
    snprintf(path, cap, "%s/%s", work, name);
    float *px = malloc(sizeof(float) * w * h * c);
    for (unsigned y = 0; y < h; y++)
        for (unsigned x = 0; x < w; x++)
            for (unsigned k = 0; k < c; k++)
                px[(y * w + x) * c + k] = fill >= 0 ? fill : texel_value(x, y, k);
    texture_image img = {w, h, c, px};
    mtl_error err = {{0}};
    int rc = mip ? io->write_mip(path, &img, NULL, &err)
                 : io->write(path, &img, TEXTURE_BITS_FLOAT, NULL, &err);
    CHECK_MSG(rc == 0, "writing %s: %s", path, err.message);
    free(px);
}

static void test_texel_centres(mtl_texture_system *ts)
{
    char path[1200];
    write_image("grid.exr", 4, 4, 3, -1, 0, path, sizeof path);
    mtl_error err = {{0}};
    int channels = 0;
    int h = mtl_texture_open(ts, path, "raw", &channels, &err);
    CHECK_MSG(h >= 0, "open: %s", err.message);
    CHECK_EQ_INT(channels, 3);
    CHECK_EQ_INT(mtl_texture_open(ts, path, "raw", NULL, &err), h); /* same handle */
    double worst = 0;
    for (unsigned y = 0; y < 4; y++) {
        for (unsigned x = 0; x < 4; x++) {
            float out[3];
            int rc = mtl_texture_lookup(ts, h, (x + 0.5f) / 4, (y + 0.5f) / 4, 0, 0, 0, 0, 0, 3,
                                        out);
            CHECK_EQ_INT(rc, 0);
            for (unsigned c = 0; c < 3; c++) {
                double d = fabs(out[c] - texel_value(x, y, c));
                worst = d > worst ? d : worst;
            }
        }
    }
    printf("texel centres: worst |lookup - texel| = %.3g over 4x4x3\n", worst);
    CHECK(worst == 0);
    float two[2];
    CHECK_EQ_INT(mtl_texture_lookup(ts, h, 0.125f, 0.125f, 0, 0, 0, 0, 1, 2, two), 0);
    CHECK(two[0] == texel_value(0, 0, 1) && two[1] == texel_value(0, 0, 2));
    /* Channels the texture does not have: error colour, one warning. */
    float four[4];
    CHECK_EQ_INT(mtl_texture_lookup(ts, h, 0.5f, 0.5f, 0, 0, 0, 0, 0, 4, four), -1);
    CHECK(four[0] == 1 && four[1] == 0 && four[2] == 1 && four[3] == 1);
    mtl_error w;
    CHECK_EQ_INT(mtl_texture_system_take_warning(ts, &w), 1);
    CHECK(strstr(w.message, "grid.exr") != NULL);
    printf("warning: %s\n", w.message);
    CHECK_EQ_INT(mtl_texture_system_take_warning(ts, &w), 0);
    CHECK_EQ_INT(mtl_texture_lookup(ts, 99, 0.5f, 0.5f, 0, 0, 0, 0, 0, 3, four), -1);
    CHECK(four[0] == 1 && four[1] == 0 && four[2] == 1);
}

static void test_srgb(mtl_texture_system *ts)
{
    char path[1200];
    write_image("half.exr", 8, 8, 3, 0.5f, 0, path, sizeof path);
    mtl_error err = {{0}};
    int h = mtl_texture_open(ts, path, "srgb_texture", NULL, &err);
    CHECK_MSG(h >= 0, "open: %s", err.message);
    float out[3] = {0, 0, 0};
    CHECK_EQ_INT(mtl_texture_lookup(ts, h, 0.3f, 0.7f, 0.01f, 0, 0, 0.01f, 0, 3, out), 0);
    printf("srgb_texture 0.5 -> %.6f %.6f %.6f (0.214041 expected)\n", out[0], out[1], out[2]);
    for (int c = 0; c < 3; c++)
        CHECK_NEAR(out[c], 0.214041, 2e-6);
    mtl_texture_info info;
    CHECK_EQ_INT(mtl_texture_info_get(ts, h, &info, &err), 0);
    CHECK(strcmp(info.read_path, path) != 0); /* a converted cache entry */
    /* The same source as raw is another entry, unconverted. */
    int raw = mtl_texture_open(ts, path, "raw", NULL, &err);
    CHECK(raw >= 0 && raw != h);
    CHECK_EQ_INT(mtl_texture_lookup(ts, raw, 0.3f, 0.7f, 0, 0, 0, 0, 0, 1, out), 0);
    CHECK(out[0] == 0.5f);
    /* A grey (one-channel) sRGB texture converts its channel as grey. */
    write_image("half1.exr", 4, 4, 1, 0.5f, 0, path, sizeof path);
    int g = mtl_texture_open(ts, path, "srgb", NULL, &err); /* an alias */
    CHECK_MSG(g >= 0, "open: %s", err.message);
    CHECK_EQ_INT(mtl_texture_lookup(ts, g, 0.5f, 0.5f, 0, 0, 0, 0, 0, 1, out), 0);
    CHECK_NEAR(out[0], 0.214041, 2e-6);
}

static void test_average(mtl_texture_system *ts)
{
    char path[1200];
    write_image("avg.exr", 64, 64, 1, -1, 0, path, sizeof path);
    double mean = 0;
    for (unsigned y = 0; y < 64; y++)
        for (unsigned x = 0; x < 64; x++)
            mean += texel_value(x, y, 0) / 4096.0;
    mtl_error err = {{0}};
    int h = mtl_texture_open(ts, path, "raw", NULL, &err);
    CHECK_MSG(h >= 0, "open: %s", err.message);
    float out = 0;
    CHECK_EQ_INT(mtl_texture_lookup(ts, h, 0.37f, 0.61f, 4, 0, 0, 4, 0, 1, &out), 0);
    printf("footprint 4x the texture: %.7f, texel mean %.7f\n", out, mean);
    CHECK_NEAR(out, mean, 2e-6);
}

static void test_open_errors(mtl_texture_system *ts)
{
    mtl_error err = {{0}};
    char path[1200];
    snprintf(path, sizeof path, "%s/no-such-texture.exr", work);
    CHECK_EQ_INT(mtl_texture_open(ts, path, "raw", NULL, &err), -1);
    printf("missing: %s\n", err.message);
    CHECK(strstr(err.message, "no-such-texture.exr") != NULL);
    write_image("ok.exr", 2, 2, 3, 0.25f, 0, path, sizeof path);
    CHECK_EQ_INT(mtl_texture_open(ts, path, "srgb_texure", NULL, &err), -1);
    printf("unknown space: %s\n", err.message);
    CHECK(strstr(err.message, "srgb_texure") != NULL && strstr(err.message, "ok.exr") != NULL);
    CHECK(strstr(err.message, "srgb_texture") != NULL); /* lists the spaces there are */
    snprintf(path, sizeof path, "%s/garbage.png", work);
    FILE *f = fopen(path, "wb");
    fputs("not a png at all", f);
    fclose(f);
    CHECK_EQ_INT(mtl_texture_open(ts, path, "raw", NULL, &err), -1);
    printf("unreadable: %s\n", err.message);
    CHECK(strstr(err.message, "garbage.png") != NULL);
    CHECK_EQ_INT(mtl_texture_open(ts, path, NULL, NULL, &err), -1);
}

/* A texture whose file goes away after open, before its texels are read. */
static void test_deleted(mtl_texture_system *ts, const char *name, const char *space, int mip)
{
    char path[1200];
    write_image(name, 32, 32, 3, -1, mip, path, sizeof path);
    mtl_error err = {{0}};
    int h = mtl_texture_open(ts, path, space, NULL, &err);
    CHECK_MSG(h >= 0, "open: %s", err.message);
    mtl_texture_info info;
    CHECK_EQ_INT(mtl_texture_info_get(ts, h, &info, &err), 0);
    CHECK_EQ_INT(unlink(info.read_path), 0);
    float out[3] = {0, 0, 0};
    CHECK_EQ_INT(mtl_texture_lookup(ts, h, 0.5f, 0.5f, 0, 0, 0, 0, 0, 3, out), -1);
    CHECK(out[0] == 1 && out[1] == 0 && out[2] == 1);
    CHECK_EQ_INT(mtl_texture_lookup(ts, h, 0.2f, 0.5f, 0.1f, 0, 0, 0.1f, 0, 3, out), -1);
    mtl_error w;
    CHECK_EQ_INT(mtl_texture_system_take_warning(ts, &w), 1);
    printf("after deleting %s: %s\n", info.read_path, w.message);
    CHECK(strstr(w.message, name) != NULL);
    CHECK_EQ_INT(mtl_texture_system_take_warning(ts, &w), 0); /* one warning only */
}

typedef struct thread_job {
    const mtl_texture_system *ts;
    int handle;
    unsigned seed;
    int wrong;
} thread_job;

static void *lookup_thread(void *arg)
{
    thread_job *j = arg;
    uint32_t r = j->seed;
    for (int i = 0; i < 200000; i++) {
        r = r * 1664525u + 1013904223u;
        unsigned x = (r >> 8) % 64, y = (r >> 20) % 64;
        float out[3];
        if (mtl_texture_lookup(j->ts, j->handle, (x + 0.5f) / 64, (y + 0.5f) / 64, 0, 0, 0, 0,
                               0, 3, out) != 0 ||
            out[0] != texel_value(x, y, 0) || out[2] != texel_value(x, y, 2))
            j->wrong++;
    }
    return NULL;
}

static void test_threads(mtl_texture_system *ts)
{
    char path[1200];
    write_image("threads.exr", 64, 64, 3, -1, 0, path, sizeof path);
    mtl_error err = {{0}};
    int h = mtl_texture_open(ts, path, "raw", NULL, &err);
    CHECK_MSG(h >= 0, "open: %s", err.message);
    thread_job jobs[2] = {{ts, h, 1, 0}, {ts, h, 2, 0}};
    pthread_t t[2];
    for (int i = 0; i < 2; i++)
        pthread_create(&t[i], NULL, lookup_thread, &jobs[i]);
    for (int i = 0; i < 2; i++)
        pthread_join(t[i], NULL);
    printf("two threads, 2 x 200000 lookups: %d and %d wrong\n", jobs[0].wrong, jobs[1].wrong);
    CHECK_EQ_INT(jobs[0].wrong + jobs[1].wrong, 0);
    /* The cost of a filtered RGB lookup with a footprint of 1.5 texels
     * (printed, not checked: the machine is shared). */
    struct timespec t0, t1;
    float out[3], sum = 0;
    const int n = 1000000;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < n; i++) {
        float u = (float)(i % 977) / 977.0f, v = (float)(i % 613) / 613.0f;
        mtl_texture_lookup(ts, h, u, v, 1.5f / 64, 0, 0, 1.5f / 64, 0, 3, out);
        sum += out[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / n;
    printf("filtered RGB lookup: %.0f ns each (%d lookups, one thread; checksum %.3f)\n", ns, n,
           sum / n);
}

int main(int argc, char **argv)
{
    snprintf(work, sizeof work, "%s/texture-work", argc > 1 ? argv[1] : ".");
    mkdir(work, 0777);
    mtl_error err = {{0}};
    io = texture_io_get(&err);
    CHECK_MSG(io != NULL, "%s", err.message);
    if (!io)
        return test_summary("texture");
    mtl_texture_system *ts = mtl_texture_system_create(NULL, &err);
    CHECK_MSG(ts != NULL, "create: %s", err.message);
    if (!ts)
        return test_summary("texture");
    test_texel_centres(ts);
    test_srgb(ts);
    test_average(ts);
    test_open_errors(ts);
    test_deleted(ts, "gone.tx", "raw", 1);         /* a raw MIP texture, read in place */
    test_deleted(ts, "gone_srgb.exr", "srgb_texture", 0); /* its converted cache entry */
    test_threads(ts);
    mtl_texture_system_destroy(ts);
    return test_summary("texture");
}
