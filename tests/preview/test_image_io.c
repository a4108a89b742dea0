/*
 * test_image_io.c - the OIIO shim of the preview: exact float EXR round trips
 * with layers, 8-bit PNG values, atomic writes that leave nothing behind on
 * failure, grey expansion and alpha dropping, messages that name the file,
 * and text drawing that either draws or says it cannot.
 */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "image_io.h"

static char folder[256];

/* A file name in the test's temporary folder (static buffer per slot). */
static const char *in_folder(const char *name, int slot)
{
    static char paths[4][520];
    snprintf(paths[slot], sizeof paths[slot], "%.255s/%.255s", folder, name);
    return paths[slot];
}

/* Entries of the test folder other than . and .., and how many. */
static int folder_entries(char names[][128], int max)
{
    DIR *d = opendir(folder);
    int n = 0;
    for (struct dirent *e; d && (e = readdir(d));) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (n < max)
            snprintf(names[n], 128, "%.127s", e->d_name);
        n++;
    }
    if (d)
        closedir(d);
    return n;
}

static int folder_has_temp_files(void)
{
    char names[32][128];
    int n = folder_entries(names, 32);
    for (int i = 0; i < n && i < 32; i++) {
        if (names[i][0] == '.')
            return 1;
    }
    return 0;
}

/* xorshift32: deterministic test data. */
static uint32_t rng_state = 12345u;
static float random_float(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return (float)(rng_state >> 8) / 16777216.0f;
}

static void write_bytes(const char *path, const void *bytes, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(bytes, 1, n, f);
        fclose(f);
    }
}

static void test_exr_round_trip(void)
{
    enum { W = 7, H = 5, N = W * H * 3 };
    float beauty[N], albedo[N];
    for (int i = 0; i < N; i++) {
        beauty[i] = (random_float() - 0.25f) * 1000.0f; /* negative, large, fractional */
        albedo[i] = random_float() * 1e-6f;              /* tiny values survive too */
    }
    beauty[4] = 0.0f;
    beauty[5] = -0.0f;
    /* Beauty given second: the writer still puts R, G, B first. */
    image_layer layers[2] = {{"albedo", albedo}, {"beauty", beauty}};
    const char *path = in_folder("round.exr", 0);
    mtl_error err = {""};
    CHECK_EQ_INT(image_write_exr(path, W, H, layers, 2, &err), 0);
    CHECK_STR(err.message, "");
    image_rgb img = {0, 0, NULL};
    CHECK_EQ_INT(image_read(path, &img, &err), 0);
    CHECK_EQ_INT(img.width, W);
    CHECK_EQ_INT(img.height, H);
    CHECK(img.pixels && memcmp(img.pixels, beauty, sizeof beauty) == 0);
    image_free(&img);
    CHECK(img.pixels == NULL && img.width == 0);
    CHECK_EQ_INT(image_read_layer(path, "albedo", &img, &err), 0);
    CHECK(img.pixels && memcmp(img.pixels, albedo, sizeof albedo) == 0);
    image_free(&img);
    CHECK_EQ_INT(image_read_layer(path, "beauty", &img, &err), 0);
    CHECK(img.pixels && memcmp(img.pixels, beauty, sizeof beauty) == 0);
    image_free(&img);
    CHECK_EQ_INT(image_read_layer(path, "normal", &img, &err), -1);
    CHECK(strstr(err.message, "round.exr") && strstr(err.message, "normal"));
    CHECK(img.pixels == NULL);
    /* Overwriting an existing file works and leaves no temporary behind. */
    CHECK_EQ_INT(image_write_exr(path, W, H, layers + 1, 1, &err), 0);
    CHECK(!folder_has_temp_files());
}

static void test_exr_refusals(void)
{
    float px[3] = {1, 2, 3};
    image_layer twice[2] = {{"beauty", px}, {"beauty", px}};
    image_layer unnamed[1] = {{"", px}};
    mtl_error err = {""};
    const char *path = in_folder("refused.exr", 0);
    CHECK_EQ_INT(image_write_exr(path, 1, 1, twice, 2, &err), -1);
    CHECK(strstr(err.message, "refused.exr") && strstr(err.message, "twice"));
    CHECK_EQ_INT(image_write_exr(path, 1, 1, unnamed, 1, &err), -1);
    CHECK_EQ_INT(image_write_exr(path, 1, 1, twice, 0, &err), -1);
    CHECK_EQ_INT(image_write_exr(path, 0, 1, twice, 1, &err), -1);
    CHECK(strstr(err.message, "refused.exr"));
    CHECK(access(path, F_OK) != 0);
}

static void test_png_values(void)
{
    enum { W = 4, H = 3, N = W * H * 3 };
    float rgb[N];
    int expect[N];
    for (int i = 0; i < N; i++) {
        expect[i] = (i * 23) % 256;
        rgb[i] = expect[i] / 255.0f;
    }
    rgb[0] = -0.5f, expect[0] = 0;  /* clamped */
    rgb[1] = 2.0f, expect[1] = 255;
    rgb[2] = NAN, expect[2] = 0;    /* NaN is black */
    rgb[3] = 0.5f, expect[3] = 128; /* rounded, not truncated */
    const char *path = in_folder("display.png", 0);
    mtl_error err = {""};
    CHECK_EQ_INT(image_write_display(path, W, H, rgb, &err), 0);
    CHECK_STR(err.message, "");
    image_rgb img = {0, 0, NULL};
    CHECK_EQ_INT(image_read(path, &img, &err), 0);
    CHECK_EQ_INT(img.width, W);
    CHECK_EQ_INT(img.height, H);
    for (int i = 0; img.pixels && i < N; i++)
        CHECK_MSG(lroundf(img.pixels[i] * 255.0f) == expect[i], "byte %d: read %g, expected %d/255",
                  i, (double)img.pixels[i], expect[i]);
    image_free(&img);
    CHECK(!folder_has_temp_files());
}

static void test_atomic_failures(void)
{
    char before[32][128];
    int count_before = folder_entries(before, 32);
    float rgb[3] = {0.5f, 0.5f, 0.5f};
    image_layer layer = {"beauty", rgb};
    mtl_error err = {""};
    /* A folder that does not exist: refused, nothing created. */
    const char *missing = in_folder("missing/out.exr", 0);
    CHECK_EQ_INT(image_write_exr(missing, 1, 1, &layer, 1, &err), -1);
    CHECK(strstr(err.message, "missing/out.exr") != NULL);
    CHECK(access(in_folder("missing", 1), F_OK) != 0);
    CHECK_EQ_INT(image_write_display(in_folder("missing/out.png", 0), 1, 1, rgb, &err), -1);
    CHECK(strstr(err.message, "missing/out.png") != NULL);
    /* A format OIIO cannot write: the temporary file is removed again. */
    const char *odd = in_folder("out.not-a-format", 0);
    CHECK_EQ_INT(image_write_display(odd, 1, 1, rgb, &err), -1);
    CHECK(strstr(err.message, "out.not-a-format") != NULL);
    char after[32][128];
    CHECK_EQ_INT(folder_entries(after, 32), count_before);
    CHECK(access(odd, F_OK) != 0);
    CHECK(!folder_has_temp_files());
}

static void test_bad_inputs(void)
{
    mtl_error err = {""};
    image_rgb img = {0, 0, NULL};
    const char *missing = in_folder("nothing-here.exr", 0);
    CHECK_EQ_INT(image_read(missing, &img, &err), -1);
    CHECK(strstr(err.message, "nothing-here.exr") != NULL);
    const char *garbage = in_folder("garbage.exr", 0);
    write_bytes(garbage, "this is not an image at all\n", 28);
    CHECK_EQ_INT(image_read(garbage, &img, &err), -1);
    CHECK(strstr(err.message, "garbage.exr") != NULL);
    CHECK(img.pixels == NULL);
    /* A PNG signature followed by junk. */
    const char *broken = in_folder("broken.png", 0);
    write_bytes(broken, "\x89PNG\r\n\x1a\n\0\0\0\rIHDRjunkjunkjunk", 28);
    CHECK_EQ_INT(image_read(broken, &img, &err), -1);
    CHECK(strstr(err.message, "broken.png") != NULL);
    const char *empty = in_folder("empty.png", 0);
    write_bytes(empty, "", 0);
    CHECK_EQ_INT(image_read(empty, &img, &err), -1);
    CHECK(strstr(err.message, "empty.png") != NULL);
    CHECK_EQ_INT(image_read(NULL, &img, &err), -1);
    CHECK_EQ_INT(image_read(garbage, NULL, &err), -1);
    image_free(NULL);
}

/* Grey (PGM) is expanded to RGB; alpha (32-bit TGA) is dropped. */
static void test_grey_and_alpha(void)
{
    const char *grey = in_folder("grey.pgm", 0);
    write_bytes(grey, "P5\n2 1\n255\n\x33\xcc", 13);
    mtl_error err = {""};
    image_rgb img = {0, 0, NULL};
    CHECK_EQ_INT(image_read(grey, &img, &err), 0);
    CHECK_EQ_INT(img.width, 2);
    CHECK_EQ_INT(img.height, 1);
    for (int c = 0; img.pixels && c < 3; c++) {
        CHECK_EQ_INT(lroundf(img.pixels[c] * 255.0f), 0x33);
        CHECK_EQ_INT(lroundf(img.pixels[3 + c] * 255.0f), 0xcc);
    }
    image_free(&img);
    /* Uncompressed true-colour TGA, 2 x 1, BGRA, top-left origin, opaque. */
    unsigned char tga[18 + 8] = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 1, 0, 32, 0x28,
                                 10, 20, 30, 255, 40, 50, 60, 255};
    const char *rgba = in_folder("alpha.tga", 0);
    write_bytes(rgba, tga, sizeof tga);
    CHECK_EQ_INT(image_read(rgba, &img, &err), 0);
    int expect[6] = {30, 20, 10, 60, 50, 40};
    for (int i = 0; img.pixels && i < 6; i++)
        CHECK_EQ_INT(lroundf(img.pixels[i] * 255.0f), expect[i]);
    image_free(&img);
}

static void test_draw_text(void)
{
    enum { W = 96, H = 32 };
    static float pixels[W * H * 3];
    const float white[3] = {1.0f, 1.0f, 1.0f};
    int drawn = image_draw_text(pixels, W, H, 2, 2, "mtl 0.18", 16, white);
    CHECK(drawn == 0 || drawn == -1);
    double sum = 0.0;
    for (int i = 0; i < W * H * 3; i++)
        sum += pixels[i];
    if (drawn == 0)
        CHECK_MSG(sum > 10.0, "text drawn but only %g of ink", sum);
    else
        CHECK_MSG(sum == 0.0, "text not drawn but %g of ink", sum);
    printf("image_draw_text: %s\n", drawn == 0 ? "drew" : "no font here");
    /* Off the image, tiny or NULL: no crash, no write outside the buffer. */
    image_draw_text(pixels, W, H, W + 50, -200, "far away", 12, white);
    image_draw_text(pixels, W, H, -30, 20, "clipped", 40, white);
    CHECK_EQ_INT(image_draw_text(pixels, W, H, 0, 0, NULL, 12, white), -1);
    CHECK_EQ_INT(image_draw_text(NULL, W, H, 0, 0, "x", 12, white), -1);
}

static void remove_folder(void)
{
    char names[32][128];
    int n = folder_entries(names, 32);
    for (int i = 0; i < n && i < 32; i++)
        remove(in_folder(names[i], 0));
    rmdir(folder);
}

int main(void)
{
    const char *tmp = getenv("TMPDIR");
    snprintf(folder, sizeof folder, "%s/mtl_image_io_XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(folder)) {
        perror("mkdtemp");
        return 1;
    }
    test_exr_round_trip();
    test_exr_refusals();
    test_png_values();
    test_atomic_failures();
    test_bad_inputs();
    test_grey_and_alpha();
    test_draw_text();
    remove_folder();
    return test_summary("test_image_io");
}
