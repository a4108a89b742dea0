/*
 * runtime/src/preview/image_io.h - image files through OpenImageIO (one C++
 * shim, image_io.cpp, behind this C header; no exception crosses into C).
 *
 * Images are float RGB (3 channels, scene-linear unless said otherwise), rows
 * top to bottom. Writers are atomic: a temporary file in the same folder, then
 * rename; on any failure nothing is left at the destination.
 */
#ifndef MTL_IMAGE_IO_H
#define MTL_IMAGE_IO_H

#include <stddef.h>
#include <stdint.h>

#include "mtl/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A float RGB image owned by the caller (free with image_free). */
typedef struct image_rgb {
    uint32_t width, height;
    float *pixels; /* width * height * 3 floats */
} image_rgb;

/* One named layer of a multi-layer EXR: "beauty" is written as R,G,B; any
 * other name as NAME.R, NAME.G, NAME.B. */
typedef struct image_layer {
    const char *name;
    const float *pixels; /* width * height * 3 floats */
} image_layer;

/* Read any image OIIO reads (EXR, HDR, PNG, ...) as float RGB (grey images
 * are expanded, alpha dropped). Values are as stored: no colour conversion.
 * Returns 0, or -1 with a message naming the file. */
int image_read(const char *path, image_rgb *out, mtl_error *err);

/* Read one layer of a multi-layer image as float RGB: "beauty" or NULL reads
 * as image_read does; any other NAME reads the channels NAME.R, NAME.G, NAME.B
 * (an error naming the file and the layer when they are missing). */
int image_read_layer(const char *path, const char *layer, image_rgb *out, mtl_error *err);

/* Write a scene-linear multi-layer float EXR (half or float: float; zip
 * compression), beauty's R,G,B first. Layer names must be distinct and not
 * empty. Returns 0, or -1 with a message naming the file. */
int image_write_exr(const char *path, uint32_t width, uint32_t height,
                    const image_layer *layers, uint32_t layer_count, mtl_error *err);

/* Write 8-bit RGB (values already display-encoded in [0, 1]; clamped, rounded;
 * NaN is 0) as PNG (or any format the path's extension names that OIIO
 * writes). Returns 0, or -1 with a message naming the file. */
int image_write_display(const char *path, uint32_t width, uint32_t height, const float *rgb,
                        mtl_error *err);

/* Draw `text` into an RGB float image at pixel (x, y) (top left of the text),
 * in colour rgb[3], `size` pixels high, using OIIO's render_text. Returns 0, or
 * -1 when OIIO has no font here (callers then leave the label out). */
int image_draw_text(float *pixels, uint32_t width, uint32_t height, int x, int y,
                    const char *text, int size, const float rgb[3]);

/* The channel count, width and height of the image at `path`, from its
 * header (the pixels are not read); any output may be NULL. Returns 0, or -1
 * with a message naming the file. */
int image_info(const char *path, uint32_t *channels, uint32_t *width, uint32_t *height,
               mtl_error *err);

/* Free the pixels of an image from image_read and zero *img (NULL: no-op). */
void image_free(image_rgb *img);

/* The functions above live in a separately loaded module, libmtl_image.so
 * (image_io.cpp, linked with OpenImageIO), found by image_io_loader.c on first
 * use: $MTL_IMAGE_MODULE, then the installed module folder, then the build
 * tree's. Linking OpenImageIO costs every program about 0.3 s of start-up, so
 * `mtl check` and `mtl compile` never load it. The module exports one symbol,
 * MTL_IMAGE_IO_ENTRY, returning this table. */
#define MTL_IMAGE_IO_API_VERSION 2u
#define MTL_IMAGE_IO_ENTRY "mtl_image_io_api"

typedef struct image_io_api {
    uint32_t version; /* MTL_IMAGE_IO_API_VERSION */
    int (*read_layer)(const char *path, const char *layer, image_rgb *out, mtl_error *err);
    int (*write_exr)(const char *path, uint32_t width, uint32_t height,
                     const image_layer *layers, uint32_t layer_count, mtl_error *err);
    int (*write_display)(const char *path, uint32_t width, uint32_t height, const float *rgb,
                         mtl_error *err);
    int (*draw_text)(float *pixels, uint32_t width, uint32_t height, int x, int y,
                     const char *text, int size, const float rgb[3]);
    void (*free_image)(image_rgb *img);
    int (*info)(const char *path, uint32_t *channels, uint32_t *width, uint32_t *height,
                mtl_error *err); /* since version 2 */
} image_io_api;

#ifdef __cplusplus
}
#endif

#endif /* MTL_IMAGE_IO_H */
