/*
 * test_color.c - colour conversion through OpenColorIO with the shipped
 * config: reference values, round trips, errors, and concurrent use.
 */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "mtl/color.h"

#define CONFIG_PATH MTL_SOURCE_DIR "/runtime/config.ocio"

static mtl_color_config *config;

static void grey(float *rgb, size_t n, float v)
{
    for (size_t i = 0; i < 3 * n; i++)
        rgb[i] = v;
}

static void test_reference_values(void)
{
    mtl_error err = {""};
    float rgb[6];
    grey(rgb, 2, 0.5f);
    CHECK_EQ_INT(mtl_color_convert(config, "srgb_texture", "lin_rec709", rgb, 2, &err), 0);
    CHECK_STR(err.message, "");
    for (int i = 0; i < 6; i++)
        CHECK_NEAR(rgb[i], 0.214041, 1e-5);
    grey(rgb, 2, 0.18f);
    CHECK_EQ_INT(mtl_color_to_display(config, "sRGB", "Standard", rgb, 2, &err), 0);
    for (int i = 0; i < 6; i++)
        CHECK_NEAR(rgb[i], 0.46136, 1e-4);
    /* The ACES view tone-maps: mid grey lands lower than the plain curve, in (0, 1). */
    grey(rgb, 1, 0.18f);
    CHECK_EQ_INT(mtl_color_to_display(config, "sRGB", "ACES", rgb, 1, &err), 0);
    for (int i = 0; i < 3; i++)
        CHECK(rgb[i] > 0.2f && rgb[i] < 0.46f);
    CHECK_NEAR(rgb[0], rgb[2], 1e-3);
    grey(rgb, 1, 0.37f);
    CHECK_EQ_INT(mtl_color_to_display(config, "sRGB", "Raw", rgb, 1, &err), 0);
    CHECK(rgb[0] == 0.37f && rgb[1] == 0.37f && rgb[2] == 0.37f);
    CHECK_STR(mtl_color_working_space(), "lin_rec709");
}

static void test_round_trips(void)
{
    static const char *const spaces[] = {"srgb_texture", "ACEScg", "ACES2065-1", "ACEScct", "raw"};
    mtl_error err = {""};
    for (size_t s = 0; s < sizeof spaces / sizeof spaces[0]; s++) {
        float rgb[3] = {0.7f, 0.02f, 0.3f};
        CHECK_EQ_INT(mtl_color_convert(config, "lin_rec709", spaces[s], rgb, 1, &err), 0);
        CHECK_EQ_INT(mtl_color_convert(config, spaces[s], "lin_rec709", rgb, 1, &err), 0);
        CHECK_NEAR(rgb[0], 0.7, 1e-4);
        CHECK_NEAR(rgb[1], 0.02, 1e-4);
        CHECK_NEAR(rgb[2], 0.3, 1e-4);
    }
    /* White stays white between the ACES spaces and Rec.709 (Bradford D60 to D65). */
    float white[3] = {1, 1, 1};
    CHECK_EQ_INT(mtl_color_convert(config, "ACEScg", "lin_rec709", white, 1, &err), 0);
    for (int i = 0; i < 3; i++)
        CHECK_NEAR(white[i], 1, 1e-3);
    /* A saturated ACEScg red is outside Rec.709: negative green and blue. */
    float red[3] = {1, 0, 0};
    CHECK_EQ_INT(mtl_color_convert(config, "ACEScg", "lin_rec709", red, 1, &err), 0);
    CHECK(red[0] > 1 && red[1] < 0 && red[2] < 0);
    /* Roles and aliases resolve. */
    float v[3] = {0.5f, 0.5f, 0.5f};
    CHECK_EQ_INT(mtl_color_convert(config, "color_picking", "scene_linear", v, 1, &err), 0);
    CHECK_NEAR(v[0], 0.214041, 1e-5);
    CHECK_EQ_INT(mtl_color_convert(config, "lin_rec709", "lin_rec709", NULL, 0, &err), 0);
}

static void test_errors(void)
{
    mtl_error err = {""};
    float rgb[3] = {0.5f, 0.25f, 0.125f};
    CHECK_EQ_INT(mtl_color_convert(config, "nope", "lin_rec709", rgb, 1, &err), -1);
    CHECK(strstr(err.message, "unknown colour space 'nope'") == err.message);
    CHECK(strstr(err.message, "lin_rec709 ACEScg ACES2065-1 ACEScct srgb_texture raw") != NULL);
    CHECK(rgb[0] == 0.5f && rgb[1] == 0.25f && rgb[2] == 0.125f);
    CHECK_EQ_INT(mtl_color_convert(config, "lin_rec709", "sRGB-ish", rgb, 1, &err), -1);
    CHECK(strstr(err.message, "unknown colour space 'sRGB-ish'") == err.message);
    CHECK_EQ_INT(mtl_color_to_display(config, "P3", "Standard", rgb, 1, &err), -1);
    CHECK(strstr(err.message, "unknown display 'P3'") == err.message);
    CHECK(strstr(err.message, "it has: sRGB") != NULL);
    CHECK_EQ_INT(mtl_color_to_display(config, "sRGB", "Filmic", rgb, 1, &err), -1);
    CHECK_STR(err.message, "display 'sRGB' has no view 'Filmic'; it has: Standard ACES Raw");
    CHECK_EQ_INT(mtl_color_convert(NULL, "raw", "raw", rgb, 1, &err), -1);
    CHECK_EQ_INT(mtl_color_convert(config, "raw", "raw", NULL, 1, &err), -1);
    CHECK(rgb[0] == 0.5f);

    mtl_color_config *bad = (mtl_color_config *)&err;
    CHECK_EQ_INT(mtl_color_config_create("/nonexistent/config.ocio", &bad, &err), -1);
    CHECK(bad == NULL);
    CHECK(strstr(err.message, "cannot load colour config '/nonexistent/config.ocio': ") ==
          err.message);
    CHECK_EQ_INT(mtl_color_config_create(MTL_SOURCE_DIR "/meson.build", &bad, &err), -1);
    CHECK(bad == NULL);
    CHECK(strstr(err.message, "cannot load colour config '") == err.message);
    mtl_color_config_destroy(&bad);
    mtl_color_config_destroy(NULL);
}

/* With no path: $OCIO first, then the installed or source-tree copy. */
static void test_default_path(void)
{
    mtl_error err = {""};
    mtl_color_config *c = NULL;
    CHECK_EQ_INT(setenv("OCIO", CONFIG_PATH, 1), 0);
    CHECK_EQ_INT(mtl_color_config_create(NULL, &c, &err), 0);
    CHECK_STR(mtl_color_config_path(c), CONFIG_PATH);
    mtl_color_config_destroy(&c);
    CHECK(c == NULL);
    CHECK_EQ_INT(unsetenv("OCIO"), 0);
    CHECK_EQ_INT(mtl_color_config_create(NULL, &c, &err), 0);
    const char *path = mtl_color_config_path(c);
    CHECK(strcmp(path, CONFIG_PATH) == 0 || strcmp(path, MTL_DATA_DIR "/config.ocio") == 0);
    mtl_color_config_destroy(&c);
}

#define THREAD_PIXELS 4096
#define THREAD_ROUNDS 20

typedef struct worker {
    int display; /* 0: srgb_texture to lin_rec709; 1: to the sRGB display */
    int failures;
} worker;

static void *convert_many(void *arg)
{
    worker *w = arg;
    float *rgb = malloc(3 * THREAD_PIXELS * sizeof *rgb);
    if (!rgb) {
        w->failures++;
        return NULL;
    }
    for (int round = 0; round < THREAD_ROUNDS; round++) {
        mtl_error err = {""};
        grey(rgb, THREAD_PIXELS, w->display ? 0.18f : 0.5f);
        int rc = w->display ? mtl_color_to_display(config, "sRGB", "Standard", rgb, THREAD_PIXELS,
                                                   &err)
                            : mtl_color_convert(config, "srgb_texture", "lin_rec709", rgb,
                                                THREAD_PIXELS, &err);
        float want = w->display ? 0.46136f : 0.214041f;
        w->failures += rc != 0;
        for (int i = 0; i < 3 * THREAD_PIXELS; i++)
            w->failures += !(fabsf(rgb[i] - want) <= 1e-4f);
    }
    free(rgb);
    return NULL;
}

static void test_threads(void)
{
    /* A fresh config, so that the threads race to fill its cache. */
    mtl_error err = {""};
    mtl_color_config *shared = config;
    CHECK_EQ_INT(mtl_color_config_create(CONFIG_PATH, &config, &err), 0);
    pthread_t threads[4];
    worker workers[4];
    for (int i = 0; i < 4; i++) {
        workers[i] = (worker){i % 2, 0};
        CHECK_EQ_INT(pthread_create(&threads[i], NULL, convert_many, &workers[i]), 0);
    }
    for (int i = 0; i < 4; i++) {
        pthread_join(threads[i], NULL);
        CHECK_EQ_INT(workers[i].failures, 0);
    }
    mtl_color_config_destroy(&config);
    config = shared;
}

int main(void)
{
    mtl_error err = {""};
    CHECK_EQ_INT(mtl_color_config_create(CONFIG_PATH, &config, &err), 0);
    CHECK_STR(err.message, "");
    if (!config) {
        fprintf(stderr, "%s\n", err.message);
        return test_summary("test_color");
    }
    test_reference_values();
    test_round_trips();
    test_errors();
    test_default_path();
    test_threads();
    mtl_color_config_destroy(&config);
    return test_summary("test_color");
}
