/*
 * mtl/texture.h - filtered texture lookups through OpenImageIO, with the
 * colour conversion to the working space done once per texture.
 *
 * A texture system opens image files and answers filtered, MIP-mapped,
 * footprint-aware lookups (OIIO's TextureSystem: bilinear within a level,
 * anisotropic filtering across levels, periodic wrap in s and t).
 *
 * Colour: a texture opened with a colour space other than "raw" is converted
 * ONCE, at mtl_texture_open, from that space to the working space lin_rec709
 * (mtl/color.h, OpenColorIO), and stored as a tiled float MIP texture in the
 * cache folder; lookups read the converted texels and convert nothing. The
 * cache file is named by a 64-bit hash of the source file's bytes, the
 * colour space and the colour config file's bytes (FOLDER/BASE-HASH.tx), so
 * an edited source, another space or another config makes a new entry, and
 * it is written atomically (temporary file, then rename), so concurrent
 * processes share it safely. The first three channels are converted as RGB;
 * a 1- or 2-channel image converts its first channel as grey (R = G = B);
 * every other channel (alpha, data) is kept as is. "raw" converts nothing: a
 * raw file that is already a tiled MIP texture (e.g. from `mtl b2r`) is read
 * in place; any other raw file is made into a MIP texture in the cache.
 *
 * Cache folder: $MTL_TEXTURE_CACHE when set and not empty, else
 * $XDG_CACHE_HOME/mtl/textures, else $HOME/.cache/mtl/textures (created when
 * missing).
 *
 * Missing textures: a lookup that cannot be answered (the file the system
 * reads disappeared or became unreadable before its texels were loaded, an
 * invalid handle, or channels the texture does not have) returns -1 and
 * writes the error colour MTL_TEXTURE_ERROR_COLOR into out, and the first
 * failure of each texture records one warning naming the file, which
 * mtl_texture_system_take_warning hands out. Library code never prints.
 *
 * Thread safety: mtl_texture_lookup may be called from any number of threads
 * at once, also while another thread opens textures (mtl_texture_open is
 * serialised by the system's mutex; handles are published only once
 * complete). mtl_texture_system_take_warning may be called from any thread.
 * Creating and destroying a system must not race with other uses of it.
 */
#ifndef MTL_TEXTURE_H
#define MTL_TEXTURE_H

#include "mtl/block.h"
#include "mtl/error.h"
#include "mtl/pattern.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Most textures one system holds; mtl_texture_open fails beyond it. */
#define MTL_TEXTURE_MAX_TEXTURES 4096
/* Most channels of a texture and of one lookup. */
#define MTL_TEXTURE_MAX_CHANNELS 16
/* Widest and tallest texture mtl_texture_open accepts, in texels (level 0).
 * An image it must read whole to convert (anything but a raw MIP texture) is
 * also refused beyond 2^28 texels in all, before its pixels are read. */
#define MTL_TEXTURE_MAX_SIDE 65536

/* The error colour of a failed lookup, by output channel: magenta (1, 0, 1)
 * for RGB, then 1 for every further channel; a one-channel lookup (a mask)
 * gets 1, so a missing mask shows its layer everywhere. Output channel i
 * gets 0 when i == 1 and 1 otherwise. */
#define MTL_TEXTURE_ERROR_COLOR(i) ((i) == 1 ? 0.0f : 1.0f)

/* A set of open textures and their OIIO TextureSystem; opaque. */
typedef struct mtl_texture_system mtl_texture_system;

/* What mtl_texture_info reports about an open texture. */
typedef struct mtl_texture_info {
    const char *path;       /* the file given to mtl_texture_open (valid while ts lives) */
    const char *read_path;  /* the file lookups read: the cache entry, or path itself */
    const char *colorspace; /* the colour space it was opened with */
    int channels;           /* channels of the texture, in [1, MTL_TEXTURE_MAX_CHANNELS] */
    unsigned width, height; /* size of MIP level 0 in texels, >= 1 */
} mtl_texture_info;

/* A new texture system. `ocio_config` names the OpenColorIO configuration
 * used for the conversions; NULL takes the project default
 * (mtl_color_config_create(NULL, ...)). Returns NULL with a message in *err
 * when the config, the OpenImageIO module or the cache folder is unusable. */
mtl_texture_system *mtl_texture_system_create(const char *ocio_config, mtl_error *err);

/* Free a system, its textures and its OIIO TextureSystem (NULL: no-op).
 * Handles of it become invalid. Cache files stay. */
void mtl_texture_system_destroy(mtl_texture_system *ts);

/* Open the image file `path` whose texels are in colour space `colorspace`
 * (a name, alias or role of the config; "raw" for data: masks, normals,
 * moments). Converts and caches it as described above. On success returns a
 * handle >= 0 and, when `channels` is not NULL, sets *channels to the
 * texture's channel count. Returns -1 with a message naming the file when it
 * is missing, unreadable, has no pixels or more than MTL_TEXTURE_MAX_CHANNELS
 * channels, when the colour space is unknown (the message lists the config's
 * spaces), or when the cache cannot be written. Opening the same file with
 * the same colour space twice returns the same handle. */
int mtl_texture_open(mtl_texture_system *ts, const char *path, const char *colorspace,
                     int *channels, mtl_error *err);

/* Filtered lookup of `channels` channels (>= 1), starting at channel
 * `first_channel` (>= 0), of texture `handle` at texture coordinates (s, t)
 * (s across, t down the image, [0, 1] covering it once; wrapped
 * periodically), with the footprint given by the derivatives of s and t along
 * the two pixel axes (dsdx, dtdx, dsdy, dtdy; zero: the finest level,
 * bilinearly interpolated, so a texel centre ((i + 0.5) / width,
 * (j + 0.5) / height) returns texel (i, j) exactly). Writes `channels` floats
 * to out. Returns 0; or -1 when the lookup cannot be answered (see the file
 * comment), out then holds MTL_TEXTURE_ERROR_COLOR. No allocation on success. */
int mtl_texture_lookup(const mtl_texture_system *ts, int handle, float s, float t, float dsdx,
                       float dtdx, float dsdy, float dtdy, int first_channel, int channels,
                       float *out);

/* Describe open texture `handle` into *info. Returns 0, or -1 with a message
 * for an invalid handle. */
int mtl_texture_info_get(const mtl_texture_system *ts, int handle, mtl_texture_info *info,
                         mtl_error *err);

/* Move the oldest recorded warning (one per texture that failed a lookup)
 * into *out and return 1; return 0 when there is none (out is then left
 * empty). The queue keeps the first 64 warnings; later ones are counted and
 * reported by one final "N more texture warnings" entry. */
int mtl_texture_system_take_warning(mtl_texture_system *ts, mtl_error *out);

/* ---------------------------------------------------- block binding -- */

/* The textures of one block's pattern program (mtl_program.textures), opened
 * in a texture system, and the sampler (mtl/pattern.h) that serves them:
 * pass &binding.sampler as mtl_bsdf_options.textures or to mtl_pattern_run.
 * Its lookup calls mtl_texture_lookup with the handle of the table entry, so
 * lookups wrap periodically in s and t (the texture system's wrap) and filter
 * with the footprint the program passes. sampler.user points at the binding
 * itself: do not copy or move a binding once bound. Zero-filled: no entries
 * (every lookup fails). Thread safety: after mtl_texture_bind returns, any
 * number of threads may look up through it at once. */
typedef struct mtl_texture_binding {
    mtl_texture_sampler sampler;      /* what the pattern VM calls */
    const mtl_texture_system *system; /* the system the handles belong to */
    uint32_t count;                   /* entries: the block's texture_count */
    int handles[MTL_PROGRAM_MAX_TEXTURES]; /* per table entry: its handle, or -1 when it
                                             could not be opened (its lookups then fail
                                             and read the error value, mtl/pattern.h) */
} mtl_texture_binding;

/* Open every entry of block->program.textures in `ts`, each with its colour
 * space (its path and colour space from the block's string pool), and fill
 * *out with the handles and the sampler. An entry that cannot be opened (the
 * file is missing or unreadable since the block was compiled, an unknown
 * colour space, or fewer channels than the block was compiled for) gets
 * handle -1 and records one warning naming the file in the system's queue
 * (mtl_texture_system_take_warning; the same failure of the same file, from
 * any block, is recorded once); the binding is usable all the same, that
 * entry's lookups reading the error value. Returns the number of entries that
 * could not be opened (0: all were), with the first one's message (naming the
 * file) in *err; or -1 with a message when ts, block or out is NULL. */
int mtl_texture_bind(mtl_texture_system *ts, const mtl_block *block, mtl_texture_binding *out,
                     mtl_error *err);

/* ------------------------------------------------------- image files -- */
/* N-channel float image files through OpenImageIO, for the texture tools
 * (`mtl texgen`, `mtl b2r`) and tests. Every writer is atomic (a temporary
 * file beside the destination, then rename; a failed write leaves nothing)
 * and picks the format by the file's extension. */

/* An N-channel float image owned by its creator (free with
 * mtl_texture_image_free when it came from mtl_texture_image_read). */
typedef struct mtl_texture_image {
    unsigned width, height; /* texels, >= 1 */
    unsigned channels;      /* in [1, MTL_TEXTURE_MAX_CHANNELS] */
    float *pixels;          /* width * height * channels floats, rows top to bottom,
                               channels interleaved */
} mtl_texture_image;

/* Pixel formats of mtl_texture_image_write. */
typedef enum mtl_texture_bits {
    MTL_TEXTURE_BITS_8 = 8,      /* unsigned 8-bit; values clamped to [0, 1] */
    MTL_TEXTURE_BITS_16 = 16,    /* unsigned 16-bit; values clamped to [0, 1] */
    MTL_TEXTURE_BITS_FLOAT = 32  /* 32-bit float */
} mtl_texture_bits;

/* Read every channel of `path` as float, values as stored (no colour
 * conversion; 8- and 16-bit files map to [0, 1]). 0, or -1 with a message
 * naming the file (*out is then zeroed). */
int mtl_texture_image_read(const char *path, mtl_texture_image *out, mtl_error *err);

/* Write `img` to `path` in `bits`. `names` (img->channels strings, or NULL
 * for Y; Y, A; R, G, B; R, G, B, A; ...) name the channels. 0, or -1 with a
 * message naming the file. */
int mtl_texture_image_write(const char *path, const mtl_texture_image *img,
                            mtl_texture_bits bits, const char *const *names, mtl_error *err);

/* Write `img` to `path` as a tiled, MIP-mapped float texture (64 x 64 tiles,
 * periodic wrap modes) that mtl_texture_open reads in place when opened
 * "raw". Each coarser level is the box-filtered (plain average) reduction of
 * the one above, so a MIP level of any channel is the mean of the finest
 * texels it covers: filtering is linear in the stored values. */
int mtl_texture_image_write_mip(const char *path, const mtl_texture_image *img,
                                const char *const *names, mtl_error *err);

/* Free the pixels of an image from mtl_texture_image_read and zero it
 * (NULL: no-op). */
void mtl_texture_image_free(mtl_texture_image *img);

#ifdef __cplusplus
}
#endif

#endif /* MTL_TEXTURE_H */
