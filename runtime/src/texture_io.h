/*
 * runtime/src/texture_io.h - what the texture system (texture.c) and the
 * texture tools (`mtl texgen`, `mtl b2r`) need from OpenImageIO: N-channel
 * float images in and out, tiled MIP textures, and OIIO's TextureSystem.
 *
 * The functions live in the OpenImageIO module libmtl_image.so (texture_io.cpp,
 * beside preview/image_io.cpp) and are reached through one table, found by
 * texture_io_get() with the same loader as image_io.h. No exception crosses
 * into C; every failing call returns -1 (or NULL) with a message naming the
 * file. Writers are atomic: a temporary file in the destination's folder, then
 * rename; a failed write leaves nothing at the destination.
 */
#ifndef MTL_TEXTURE_IO_H
#define MTL_TEXTURE_IO_H

#include <stddef.h>
#include <stdint.h>

#include "mtl/error.h"
#include "mtl/texture.h"

#ifdef __cplusplus
extern "C" {
#endif

/* An N-channel float image (mtl/texture.h). */
typedef mtl_texture_image texture_image;

/* Most channels a texture file may have (the lookups' limit as well). */
#define TEXTURE_IO_MAX_CHANNELS MTL_TEXTURE_MAX_CHANNELS

typedef mtl_texture_bits texture_bits;
#define TEXTURE_BITS_8 MTL_TEXTURE_BITS_8
#define TEXTURE_BITS_16 MTL_TEXTURE_BITS_16
#define TEXTURE_BITS_FLOAT MTL_TEXTURE_BITS_FLOAT

/* Filtered lookup coordinates: s, t and the footprint derivatives. */
typedef struct texture_io_coords {
    float s, t, dsdx, dtdx, dsdy, dtdy;
} texture_io_coords;

#define MTL_TEXTURE_IO_API_VERSION 1u
#define MTL_TEXTURE_IO_ENTRY "mtl_texture_io_api"

typedef struct texture_io_api {
    uint32_t version; /* MTL_TEXTURE_IO_API_VERSION */
    /* Read every channel of the first subimage as float, values as stored (no
     * colour conversion; 8- and 16-bit files map to [0, 1]). */
    int (*read)(const char *path, texture_image *out, mtl_error *err);
    /* 1 when `path` is a tiled file with MIP levels (a texture OIIO's
     * TextureSystem reads as is), 0 otherwise or when it cannot be read. */
    int (*is_mip)(const char *path);
    /* Write `img` atomically in `bits`, format by the extension; `names`
     * (img->channels of them, or NULL for R, G, B, A, then c4...) name the
     * channels. */
    int (*write)(const char *path, const texture_image *img, texture_bits bits,
                 const char *const *names, mtl_error *err);
    /* Write `img` atomically as a tiled float MIP texture (OIIO make_texture,
     * 64 x 64 tiles, zip). Every level is the box-filtered (plain average)
     * reduction of the one above, so the levels are linear in the texels.
     * `names` as for write. */
    int (*write_mip)(const char *path, const texture_image *img, const char *const *names,
                     mtl_error *err);
    /* Free the pixels of an image from read and zero it. */
    void (*free_image)(texture_image *img);
    /* A private OIIO TextureSystem, or NULL with a message. */
    void *(*ts_create)(mtl_error *err);
    void (*ts_destroy)(void *ts);
    /* Open `path` in ts: its TextureHandle (valid until ts_destroy), with the
     * number of channels and the size of level 0; NULL with a message. The
     * file itself is closed again (its header stays cached), so that a file
     * that disappears before its pixels are read fails the lookups. */
    void *(*ts_open)(void *ts, const char *path, int *channels, uint32_t *width,
                     uint32_t *height, mtl_error *err);
    /* A filtered lookup (bilinear within a level, footprint-aware MIP
     * filtering, periodic wrap) of `count` channels from `first` into out.
     * 0, or -1 with OIIO's message in msg[cap] (msg may be NULL). Does not
     * allocate when it succeeds. */
    int (*ts_lookup)(void *ts, void *handle, const texture_io_coords *c, int first, int count,
                     float *out, char *msg, size_t cap);
} texture_io_api;

/* The module's texture table, loaded on first use (see image_io_loader.c);
 * NULL with the reason in *err when the module cannot be loaded. */
const texture_io_api *texture_io_get(mtl_error *err);

#ifdef __cplusplus
}
#endif

#endif /* MTL_TEXTURE_IO_H */
