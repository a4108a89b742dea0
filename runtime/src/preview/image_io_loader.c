/*
 * runtime/src/preview/image_io_loader.c - the image_io.h functions, forwarded
 * to the OpenImageIO module (libmtl_image.so) loaded on first use.
 *
 * The module is looked for at $MTL_IMAGE_MODULE, then in the installed module
 * folder (MTL_MODULE_DIR), then in the build tree (MTL_BUILD_MODULE_DIR). It is
 * loaded once per process under pthread_once, and never unloaded.
 */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "image_io.h"
#include "../texture_io.h"

#ifndef MTL_MODULE_DIR
#define MTL_MODULE_DIR ""
#endif
#ifndef MTL_BUILD_MODULE_DIR
#define MTL_BUILD_MODULE_DIR ""
#endif

#define MODULE_FILE "libmtl_image.so"

static pthread_once_t load_once = PTHREAD_ONCE_INIT;
static const image_io_api *loaded_api;  /* written once, under load_once */
static char load_failure[MTL_ERROR_MAX]; /* why loading failed, likewise */
static void *loaded_module;              /* the dlopen handle, likewise */

static void *open_module(const char *dir, char *tried, size_t cap)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, MODULE_FILE);
    if (access(path, R_OK) != 0) return NULL;
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) snprintf(tried, cap, "cannot load '%.200s': %.200s", path, dlerror());
    return h;
}

static void *find_module(char *why, size_t cap)
{
    const char *env = getenv("MTL_IMAGE_MODULE");
    if (env && *env) {
        void *h = dlopen(env, RTLD_NOW | RTLD_LOCAL);
        if (!h) snprintf(why, cap, "cannot load $MTL_IMAGE_MODULE '%.200s': %.200s", env, dlerror());
        return h;
    }
    snprintf(why, cap, "the OpenImageIO module %s is in neither '%s' nor '%s' (set "
             "MTL_IMAGE_MODULE to its path)", MODULE_FILE, MTL_MODULE_DIR, MTL_BUILD_MODULE_DIR);
    void *h = MTL_MODULE_DIR[0] ? open_module(MTL_MODULE_DIR, why, cap) : NULL;
    if (!h && MTL_BUILD_MODULE_DIR[0]) h = open_module(MTL_BUILD_MODULE_DIR, why, cap);
    return h;
}

static void load_module(void)
{
    void *h = find_module(load_failure, sizeof load_failure);
    if (!h) return;
    loaded_module = h;
    const image_io_api *(*entry)(void);
    void *sym = dlsym(h, MTL_IMAGE_IO_ENTRY);
    memcpy(&entry, &sym, sizeof entry);
    const image_io_api *api = sym ? entry() : NULL;
    if (!api || api->version != MTL_IMAGE_IO_API_VERSION) {
        snprintf(load_failure, sizeof load_failure,
                 "the image module has no usable entry point '%s' (version %u expected)",
                 MTL_IMAGE_IO_ENTRY, MTL_IMAGE_IO_API_VERSION);
        return;
    }
    loaded_api = api;
}

/* The module's table, or NULL with the reason in *err. */
static const image_io_api *api(mtl_error *err)
{
    pthread_once(&load_once, load_module);
    if (!loaded_api) mtl_error_set(err, "image I/O unavailable: %s", load_failure);
    return loaded_api;
}

/* Read an image as float RGB; see image_io.h. */
int image_read(const char *path, image_rgb *out, mtl_error *err)
{
    return image_read_layer(path, NULL, out, err);
}

/* Read one layer of an image as float RGB; see image_io.h. */
int image_read_layer(const char *path, const char *layer, image_rgb *out, mtl_error *err)
{
    const image_io_api *a = api(err);
    if (!a) {
        if (out) memset(out, 0, sizeof *out);
        return -1;
    }
    return a->read_layer(path, layer, out, err);
}

/* Write a multi-layer float EXR atomically; see image_io.h. */
int image_write_exr(const char *path, uint32_t width, uint32_t height,
                    const image_layer *layers, uint32_t layer_count, mtl_error *err)
{
    const image_io_api *a = api(err);
    return a ? a->write_exr(path, width, height, layers, layer_count, err) : -1;
}

/* Write display-encoded RGB as 8 bits a channel, atomically; see image_io.h. */
int image_write_display(const char *path, uint32_t width, uint32_t height, const float *rgb,
                        mtl_error *err)
{
    const image_io_api *a = api(err);
    return a ? a->write_display(path, width, height, rgb, err) : -1;
}

/* Draw a label; -1 when the module or a font is missing; see image_io.h. */
int image_draw_text(float *pixels, uint32_t width, uint32_t height, int x, int y,
                    const char *text, int size, const float rgb[3])
{
    const image_io_api *a = api(NULL);
    return a ? a->draw_text(pixels, width, height, x, y, text, size, rgb) : -1;
}

/* An image's channel count and size from its header; see image_io.h. */
int image_info(const char *path, uint32_t *channels, uint32_t *width, uint32_t *height,
               mtl_error *err)
{
    const image_io_api *a = api(err);
    return a ? a->info(path, channels, width, height, err) : -1;
}

/* Free an image from image_read; see image_io.h. */
void image_free(image_rgb *img)
{
    if (!img) return;
    const image_io_api *a = api(NULL);
    if (a) {
        a->free_image(img);
        return;
    }
    free(img->pixels);
    memset(img, 0, sizeof *img);
}

/* The module's texture table (texture_io.h), looked up once in the same
 * module as the image table. */
static pthread_once_t texture_once = PTHREAD_ONCE_INIT;
static const texture_io_api *loaded_texture_api; /* written once, under texture_once */

static void load_texture_api(void)
{
    pthread_once(&load_once, load_module);
    if (!loaded_module) return;
    const texture_io_api *(*entry)(void);
    void *sym = dlsym(loaded_module, MTL_TEXTURE_IO_ENTRY);
    memcpy(&entry, &sym, sizeof entry);
    const texture_io_api *t = sym ? entry() : NULL;
    if (t && t->version == MTL_TEXTURE_IO_API_VERSION) loaded_texture_api = t;
}

/* The texture table, or NULL with the reason in *err; see texture_io.h. */
const texture_io_api *texture_io_get(mtl_error *err)
{
    pthread_once(&texture_once, load_texture_api);
    if (loaded_texture_api) return loaded_texture_api;
    if (!loaded_module)
        mtl_error_set(err, "texture I/O unavailable: %s", load_failure);
    else
        mtl_error_set(err, "texture I/O unavailable: the image module has no usable entry "
                      "point '%s' (version %u expected)", MTL_TEXTURE_IO_ENTRY,
                      MTL_TEXTURE_IO_API_VERSION);
    return NULL;
}
