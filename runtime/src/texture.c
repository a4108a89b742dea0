/*
 * runtime/src/texture.c - mtl/texture.h: the texture table, the colour
 * conversion cache and the warnings, over the OpenImageIO module's
 * TextureSystem (texture_io.h) and OpenColorIO (mtl/color.h).
 *
 * Opening converts a texture once (read every channel, convert RGB to the
 * working space, write a tiled float MIP texture into the cache folder) and
 * hands the result to OIIO's TextureSystem; lookups only filter.
 */
#include "mtl/texture.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "mtl/color.h"
#include "texture_io.h"

/* Warnings kept before further ones are only counted. */
#define WARNING_QUEUE 64
/* Bytes read at a time while hashing a file. */
#define HASH_CHUNK 65536
/* Version of the cache entries' form: bump it when the conversion changes. */
#define CACHE_FORM "mtl-texture-cache-1"

typedef struct texture_entry {
    char *path, *read_path, *colorspace;
    void *handle;       /* OIIO TextureHandle */
    int channels;
    unsigned width, height;
    atomic_int warned;  /* a warning was recorded for this texture */
} texture_entry;

struct mtl_texture_system {
    const texture_io_api *io;
    void *oiio;                 /* OIIO TextureSystem */
    mtl_color_config *colors;
    uint64_t config_hash;       /* of the colour config file's bytes */
    char *cache_dir;
    pthread_mutex_t open_lock;  /* serialises mtl_texture_open */
    texture_entry *entries[MTL_TEXTURE_MAX_TEXTURES];
    atomic_int count;           /* entries published (release / acquire) */
    pthread_mutex_t warn_lock;  /* guards the warning queue */
    char warnings[WARNING_QUEUE][MTL_ERROR_MAX];
    int warn_first, warn_count;
    unsigned warn_dropped;
    uint64_t failed_binds[WARNING_QUEUE]; /* hashes of (path, space) whose bind failed and
                                             was warned about (under warn_lock) */
    int failed_bind_count;
};

/* ------------------------------------------------------------ hashing -- */

/* A 64-bit hash of a byte stream, fed in pieces: each byte is mixed in with
 * a multiply-xorshift step (the finaliser constants of splitmix64). */
static uint64_t hash_bytes(uint64_t h, const unsigned char *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0xbf58476d1ce4e5b9ull;
        h ^= h >> 31;
    }
    return h;
}

static uint64_t hash_text(uint64_t h, const char *s)
{
    return hash_bytes(h, (const unsigned char *)s, strlen(s) + 1);
}

/* Hash the bytes of file `path` into *out; 0, or -1 with a message. */
static int hash_file(const char *path, uint64_t seed, uint64_t *out, mtl_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return mtl_error_set(err, "cannot open texture '%s': %s", path, strerror(errno));
    unsigned char *buf = malloc(HASH_CHUNK);
    if (!buf) {
        fclose(f);
        return mtl_error_set(err, "out of memory reading '%s'", path);
    }
    uint64_t h = seed;
    size_t n;
    while ((n = fread(buf, 1, HASH_CHUNK, f)) > 0)
        h = hash_bytes(h, buf, n);
    int bad = ferror(f);
    free(buf);
    fclose(f);
    if (bad)
        return mtl_error_set(err, "cannot read texture '%s'", path);
    *out = h;
    return 0;
}

/* ------------------------------------------------------------ folders -- */

static char *dup_text(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

/* mkdir -p `dir` (modified in place and restored); 0 or -1 with a message. */
static int make_dirs(char *dir, mtl_error *err)
{
    for (char *p = dir + 1;; p++) {
        if (*p != '/' && *p != 0)
            continue;
        char c = *p;
        *p = 0;
        int bad = mkdir(dir, 0777) != 0 && errno != EEXIST;
        *p = c;
        if (bad)
            return mtl_error_set(err, "cannot create the texture cache folder '%s': %s", dir,
                                 strerror(errno));
        if (c == 0)
            return 0;
    }
}

/* The cache folder (see mtl/texture.h), created; NULL with a message. */
static char *cache_folder(mtl_error *err)
{
    const char *env = getenv("MTL_TEXTURE_CACHE");
    const char *xdg = getenv("XDG_CACHE_HOME");
    const char *home = getenv("HOME");
    char path[4096];
    if (env && *env)
        snprintf(path, sizeof path, "%s", env);
    else if (xdg && *xdg)
        snprintf(path, sizeof path, "%s/mtl/textures", xdg);
    else if (home && *home)
        snprintf(path, sizeof path, "%s/.cache/mtl/textures", home);
    else {
        mtl_error_set(err, "no texture cache folder: set MTL_TEXTURE_CACHE (or HOME)");
        return NULL;
    }
    if (make_dirs(path, err) != 0)
        return NULL;
    char *d = dup_text(path);
    if (!d)
        mtl_error_set(err, "out of memory");
    return d;
}

/* ---------------------------------------------------------- the system -- */

/* Create a system; see mtl/texture.h. */
mtl_texture_system *mtl_texture_system_create(const char *ocio_config, mtl_error *err)
{
    const texture_io_api *io = texture_io_get(err);
    if (!io)
        return NULL;
    mtl_texture_system *ts = calloc(1, sizeof *ts);
    if (!ts) {
        mtl_error_set(err, "out of memory creating a texture system");
        return NULL;
    }
    pthread_mutex_init(&ts->open_lock, NULL);
    pthread_mutex_init(&ts->warn_lock, NULL);
    atomic_init(&ts->count, 0);
    ts->io = io;
    if (mtl_color_config_create(ocio_config, &ts->colors, err) != 0 ||
        hash_file(mtl_color_config_path(ts->colors), 0x6d746c, &ts->config_hash, err) != 0 ||
        !(ts->cache_dir = cache_folder(err)) || !(ts->oiio = io->ts_create(err))) {
        mtl_texture_system_destroy(ts);
        return NULL;
    }
    return ts;
}

static void entry_free(texture_entry *e)
{
    if (!e)
        return;
    free(e->path);
    free(e->read_path);
    free(e->colorspace);
    free(e);
}

/* Free a system; see mtl/texture.h. */
void mtl_texture_system_destroy(mtl_texture_system *ts)
{
    if (!ts)
        return;
    int n = atomic_load(&ts->count);
    for (int i = 0; i < n; i++)
        entry_free(ts->entries[i]);
    if (ts->oiio)
        ts->io->ts_destroy(ts->oiio);
    mtl_color_config_destroy(&ts->colors);
    free(ts->cache_dir);
    pthread_mutex_destroy(&ts->open_lock);
    pthread_mutex_destroy(&ts->warn_lock);
    free(ts);
}

/* --------------------------------------------------------- conversion -- */

/* Convert the colour channels of img in place from `space` to the working
 * space: channels 0-2 as RGB, or channel 0 as grey for 1 or 2 channels. */
static int convert_image(const mtl_texture_system *ts, texture_image *img, const char *space,
                         const char *path, mtl_error *err)
{
    size_t count = (size_t)img->width * img->height, nc = img->channels;
    float *rgb = malloc(count * 3 * sizeof *rgb);
    if (!rgb)
        return mtl_error_set(err, "out of memory converting '%s'", path);
    int colour = nc >= 3;
    for (size_t i = 0; i < count; i++) {
        for (size_t c = 0; c < 3; c++)
            rgb[3 * i + c] = img->pixels[i * nc + (colour ? c : 0)];
    }
    int rc = mtl_color_convert(ts->colors, space, mtl_color_working_space(), rgb, count, err);
    for (size_t i = 0; rc == 0 && i < count; i++) {
        for (size_t c = 0; c < (colour ? 3u : 1u); c++)
            img->pixels[i * nc + c] = rgb[3 * i + c];
    }
    free(rgb);
    return rc;
}

/* Make the cache entry `cache` from `path`: read, convert (unless raw),
 * write a MIP texture atomically. */
static int build_cache(const mtl_texture_system *ts, const char *path, const char *space,
                       const char *cache, mtl_error *err)
{
    texture_image img;
    if (ts->io->read(path, &img, err) != 0)
        return -1;
    int rc = 0;
    if (strcmp(space, "raw") != 0)
        rc = convert_image(ts, &img, space, path, err);
    if (rc == 0)
        rc = ts->io->write_mip(cache, &img, NULL, err);
    ts->io->free_image(&img);
    return rc;
}

/* The file lookups read for (path, space), made when missing; malloc'ed,
 * or NULL with a message. */
static char *read_path_for(const mtl_texture_system *ts, const char *path, const char *space,
                           mtl_error *err)
{
    if (strcmp(space, "raw") == 0 && ts->io->is_mip(path))
        return dup_text(path);
    uint64_t h = hash_text(hash_text(ts->config_hash, CACHE_FORM), space);
    if (hash_file(path, h, &h, err) != 0)
        return NULL;
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    size_t stem = strcspn(base, ".");
    char cache[4096];
    snprintf(cache, sizeof cache, "%s/%.*s-%016llx.tx", ts->cache_dir, (int)(stem > 64 ? 64 : stem),
             base, (unsigned long long)h);
    if (access(cache, R_OK) != 0 && build_cache(ts, path, space, cache, err) != 0)
        return NULL;
    char *d = dup_text(cache);
    if (!d)
        mtl_error_set(err, "out of memory");
    return d;
}

/* ------------------------------------------------------------ opening -- */

static int find_entry(const mtl_texture_system *ts, const char *path, const char *space)
{
    int n = atomic_load_explicit(&ts->count, memory_order_acquire);
    for (int i = 0; i < n; i++) {
        if (strcmp(ts->entries[i]->path, path) == 0 &&
            strcmp(ts->entries[i]->colorspace, space) == 0)
            return i;
    }
    return -1;
}

/* Check the arguments of mtl_texture_open and the colour space. */
static int check_open(const mtl_texture_system *ts, const char *path, const char *space,
                      mtl_error *err)
{
    if (!ts || !path || !path[0])
        return mtl_error_set(err, "mtl_texture_open needs a texture system and a file name");
    if (!space || !space[0])
        return mtl_error_set(err, "texture '%s': no colour space given (use \"raw\" for data)",
                             path);
    mtl_error why;
    why.message[0] = 0;
    if (mtl_color_convert(ts->colors, space, mtl_color_working_space(), NULL, 0, &why) != 0)
        return mtl_error_set(err, "texture '%s': %s", path, why.message);
    if (access(path, R_OK) != 0)
        return mtl_error_set(err, "cannot open texture '%s': %s", path, strerror(errno));
    return 0;
}

/* Open, convert and cache the texture; the body of mtl_texture_open under
 * the open lock. */
static int open_locked(mtl_texture_system *ts, const char *path, const char *space,
                       mtl_error *err)
{
    int found = find_entry(ts, path, space);
    if (found >= 0)
        return found;
    int n = atomic_load(&ts->count);
    if (n >= MTL_TEXTURE_MAX_TEXTURES)
        return mtl_error_set(err, "cannot open texture '%s': more than %d textures", path,
                             MTL_TEXTURE_MAX_TEXTURES);
    texture_entry *e = calloc(1, sizeof *e);
    if (!e || !(e->path = dup_text(path)) || !(e->colorspace = dup_text(space))) {
        entry_free(e);
        return mtl_error_set(err, "out of memory opening '%s'", path);
    }
    atomic_init(&e->warned, 0);
    e->read_path = read_path_for(ts, path, space, err);
    if (e->read_path)
        e->handle = ts->io->ts_open(ts->oiio, e->read_path, &e->channels, &e->width,
                                    &e->height, err);
    if (e->handle && (e->width > MTL_TEXTURE_MAX_SIDE || e->height > MTL_TEXTURE_MAX_SIDE)) {
        mtl_error_set(err, "texture '%s' is %u x %u texels; the limit is %d on a side", path,
                      e->width, e->height, MTL_TEXTURE_MAX_SIDE);
        e->handle = NULL; /* handles belong to the OIIO system */
    }
    if (!e->handle) {
        entry_free(e);
        return -1;
    }
    ts->entries[n] = e;
    atomic_store_explicit(&ts->count, n + 1, memory_order_release);
    return n;
}

/* Open a texture; see mtl/texture.h. */
int mtl_texture_open(mtl_texture_system *ts, const char *path, const char *colorspace,
                     int *channels, mtl_error *err)
{
    if (check_open(ts, path, colorspace, err) != 0)
        return -1;
    pthread_mutex_lock(&ts->open_lock);
    int h = open_locked(ts, path, colorspace, err);
    pthread_mutex_unlock(&ts->open_lock);
    if (h >= 0 && channels)
        *channels = ts->entries[h]->channels;
    return h;
}

/* ------------------------------------------------------------ lookups -- */

/* Queue a warning (the warning lock is taken here). */
static void push_warning(mtl_texture_system *ts, const char *fmt, const char *a, const char *b)
{
    pthread_mutex_lock(&ts->warn_lock);
    if (ts->warn_count < WARNING_QUEUE) {
        int slot = (ts->warn_first + ts->warn_count) % WARNING_QUEUE;
        snprintf(ts->warnings[slot], MTL_ERROR_MAX, fmt, a, b);
        ts->warn_count++;
    } else {
        ts->warn_dropped++;
    }
    pthread_mutex_unlock(&ts->warn_lock);
}

/* Fill out with the error colour and return -1. */
static int error_color(int channels, float *out)
{
    for (int i = 0; out && i < channels && i < MTL_TEXTURE_MAX_CHANNELS; i++)
        out[i] = MTL_TEXTURE_ERROR_COLOR(i);
    return -1;
}

/* Record the one warning of texture e, the first time it fails. */
static void warn_once(const mtl_texture_system *cts, texture_entry *e, const char *why)
{
    if (atomic_exchange(&e->warned, 1))
        return;
    /* The queue is the system's only mutable state during lookups; it has
     * its own lock (see the thread-safety note in mtl/texture.h). */
    mtl_texture_system *ts = (mtl_texture_system *)cts;
    push_warning(ts, "texture '%s' is unavailable (%.300s); its lookups show the error colour",
                 e->path, why);
}

/* A filtered lookup; see mtl/texture.h. */
int mtl_texture_lookup(const mtl_texture_system *ts, int handle, float s, float t, float dsdx,
                       float dtdx, float dsdy, float dtdy, int first_channel, int channels,
                       float *out)
{
    if (!ts || !out || channels < 1 || channels > MTL_TEXTURE_MAX_CHANNELS || handle < 0 ||
        handle >= atomic_load_explicit(&ts->count, memory_order_acquire))
        return error_color(channels, out);
    texture_entry *e = ts->entries[handle];
    if (first_channel < 0 || first_channel + channels > e->channels) {
        warn_once(ts, e, "a lookup asked for channels it does not have");
        return error_color(channels, out);
    }
    texture_io_coords c = {s, t, dsdx, dtdx, dsdy, dtdy};
    if (!(isfinite(s) && isfinite(t)))
        c.s = c.t = 0, c.dsdx = c.dtdx = c.dsdy = c.dtdy = 0;
    char why[256];
    if (ts->io->ts_lookup(ts->oiio, e->handle, &c, first_channel, channels, out, why,
                          sizeof why) != 0) {
        warn_once(ts, e, why);
        return error_color(channels, out);
    }
    return 0;
}

/* ------------------------------------------------------------ binding -- */

/* The sampler's lookup: table entry `texture` of the bound block. */
static int binding_lookup(void *user, uint32_t texture, float s, float t, float dsdx,
                          float dtdx, float dsdy, float dtdy, int first_channel, int channels,
                          float *out)
{
    const mtl_texture_binding *b = user;
    if (texture >= b->count || b->handles[texture] < 0)
        return -1;
    return mtl_texture_lookup(b->system, b->handles[texture], s, t, dsdx, dtdx, dsdy, dtdy,
                              first_channel, channels, out) == 0 ? 0 : -1;
}

/* Whether (path, space) is a bind failure not warned about yet; marks it. */
static int first_bind_failure(mtl_texture_system *ts, const char *path, const char *space)
{
    uint64_t h = hash_text(hash_text(0x6d746c62696e64ull, path), space);
    int first = 1;
    pthread_mutex_lock(&ts->warn_lock);
    for (int i = 0; i < ts->failed_bind_count && first; i++)
        first = ts->failed_binds[i] != h;
    if (first && ts->failed_bind_count < WARNING_QUEUE)
        ts->failed_binds[ts->failed_bind_count++] = h;
    pthread_mutex_unlock(&ts->warn_lock);
    return first;
}

/* Open table entry `ref` of block; the handle, or -1 with a message. */
static int bind_entry(mtl_texture_system *ts, const mtl_block *block, const mtl_texture_ref *ref,
                      mtl_error *err)
{
    const char *path = mtl_block_string(block, ref->path);
    const char *space = mtl_block_string(block, ref->colorspace);
    int channels = 0;
    int h = mtl_texture_open(ts, path, space, &channels, err);
    if (h >= 0 && channels < (int)ref->channels) {
        mtl_error_set(err, "texture '%s' has %d channel%s; the block was compiled when it had "
                      "%u", path, channels, channels == 1 ? "" : "s", ref->channels);
        h = -1;
    }
    if (h < 0 && first_bind_failure(ts, path ? path : "", space ? space : ""))
        push_warning(ts, "%.400s; its lookups show the error colour%s", err->message,
                     " (magenta colours, masks 1)");
    return h;
}

/* Bind a block's textures; see mtl/texture.h. */
int mtl_texture_bind(mtl_texture_system *ts, const mtl_block *block, mtl_texture_binding *out,
                     mtl_error *err)
{
    if (!out)
        return mtl_error_set(err, "mtl_texture_bind needs a binding to fill");
    memset(out, 0, sizeof *out);
    if (!ts || !block)
        return mtl_error_set(err, "mtl_texture_bind needs a texture system and a block");
    out->sampler.user = out;
    out->sampler.lookup = binding_lookup;
    out->system = ts;
    out->count = block->program.texture_count;
    int failed = 0;
    for (uint32_t i = 0; i < out->count; i++) {
        mtl_error why = {{0}};
        out->handles[i] = bind_entry(ts, block, &block->program.textures[i], &why);
        if (out->handles[i] < 0 && failed++ == 0 && err)
            *err = why;
    }
    return failed;
}

/* Describe a texture; see mtl/texture.h. */
int mtl_texture_info_get(const mtl_texture_system *ts, int handle, mtl_texture_info *info,
                         mtl_error *err)
{
    if (!ts || !info || handle < 0 ||
        handle >= atomic_load_explicit(&ts->count, memory_order_acquire))
        return mtl_error_set(err, "invalid texture handle %d", handle);
    const texture_entry *e = ts->entries[handle];
    info->path = e->path;
    info->read_path = e->read_path;
    info->colorspace = e->colorspace;
    info->channels = e->channels;
    info->width = e->width;
    info->height = e->height;
    return 0;
}

/* Take the oldest warning; see mtl/texture.h. */
int mtl_texture_system_take_warning(mtl_texture_system *ts, mtl_error *out)
{
    if (out)
        out->message[0] = 0;
    if (!ts)
        return 0;
    int taken = 0;
    pthread_mutex_lock(&ts->warn_lock);
    if (ts->warn_count > 0) {
        if (out)
            snprintf(out->message, MTL_ERROR_MAX, "%s", ts->warnings[ts->warn_first]);
        ts->warn_first = (ts->warn_first + 1) % WARNING_QUEUE;
        ts->warn_count--;
        taken = 1;
    } else if (ts->warn_dropped > 0) {
        if (out)
            snprintf(out->message, MTL_ERROR_MAX, "%u more texture warnings", ts->warn_dropped);
        ts->warn_dropped = 0;
        taken = 1;
    }
    pthread_mutex_unlock(&ts->warn_lock);
    return taken;
}

/* -------------------------------------------------------- image files -- */

/* Read an image file; see mtl/texture.h. */
int mtl_texture_image_read(const char *path, mtl_texture_image *out, mtl_error *err)
{
    if (out)
        memset(out, 0, sizeof *out);
    const texture_io_api *io = texture_io_get(err);
    return io ? io->read(path, out, err) : -1;
}

/* Write an image file atomically; see mtl/texture.h. */
int mtl_texture_image_write(const char *path, const mtl_texture_image *img,
                            mtl_texture_bits bits, const char *const *names, mtl_error *err)
{
    const texture_io_api *io = texture_io_get(err);
    return io ? io->write(path, img, bits, names, err) : -1;
}

/* Write a box-filtered MIP texture atomically; see mtl/texture.h. */
int mtl_texture_image_write_mip(const char *path, const mtl_texture_image *img,
                                const char *const *names, mtl_error *err)
{
    const texture_io_api *io = texture_io_get(err);
    return io ? io->write_mip(path, img, names, err) : -1;
}

/* Free an image from mtl_texture_image_read; see mtl/texture.h. */
void mtl_texture_image_free(mtl_texture_image *img)
{
    if (!img)
        return;
    const texture_io_api *io = texture_io_get(NULL);
    if (io) {
        io->free_image(img);
        return;
    }
    free(img->pixels);
    memset(img, 0, sizeof *img);
}
