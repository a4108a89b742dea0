/*
 * mtl/block.h - the compiled material: one flat PxrSurface parameter block.
 *
 * A block is a plain, position-independent record: the parameters of the ten
 * lobes (mtl/schema.h), the mask of lobes that are active, and a table that maps
 * every parameter back to the .mtl source that gave it its value. The compiler
 * produces blocks; the runtime reads them and never parses text.
 *
 * File form (.mtlb), all integers little-endian:
 *   header (48 bytes): magic "MTLB\r\n\x1a\n", u32 format version, u32 header size,
 *   u32 schema hash (mtl_schema_hash), u32 parameter slot count, u32 span count,
 *   u32 string bytes, u32 program bytes (0: no pattern program), u32 active-lobe
 *   mask, u32 payload size, u32 CRC-32 of the payload;
 *   payload: surface name (64 bytes), parameter slots (4 bytes each, IEEE-754
 *   floats or int32 enums), spans (16 bytes each), string bytes.
 * The reader refuses a file that is truncated, corrupted (checksum), foreign
 * (magic), of another format version or schema, or whose values are invalid.
 *
 * Thread safety: a block is plain data; once loaded it is immutable and may be
 * shared by any number of threads.
 */
#ifndef MTL_BLOCK_H
#define MTL_BLOCK_H

#include <stddef.h>
#include <stdint.h>

#include "mtl/error.h"
#include "mtl/schema.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Format version written by this build; the reader accepts only this one. */
#define MTL_BLOCK_VERSION 1u
/* Bytes of the surface name, including its NUL. */
#define MTL_BLOCK_NAME_MAX 64
/* Bytes of the string pool (source file paths of the span table). */
#define MTL_BLOCK_STRINGS_MAX 4096
/* mtl_span_ref.source of a parameter no source bound: it has its default. */
#define MTL_SPAN_NONE 0xffffffffu
/* Size of the fixed file header. */
#define MTL_BLOCK_HEADER_SIZE 48u

/* Where a parameter's value came from in .mtl text. */
typedef struct mtl_span_ref {
    uint32_t source; /* offset of the file path in mtl_block.strings, or MTL_SPAN_NONE */
    uint32_t line;   /* 1-based line of the binding; 0 when source is MTL_SPAN_NONE */
    uint32_t column; /* 1-based column in bytes; 0 when source is MTL_SPAN_NONE */
    uint32_t length; /* length in bytes of the binding's text */
} mtl_span_ref;

/* A compiled surface. Zero-filling is not a valid block: start from
 * mtl_block_init. */
typedef struct mtl_block {
    char surface[MTL_BLOCK_NAME_MAX];    /* NUL-terminated surface name */
    uint32_t active_lobes;               /* bit (1u << lobe) per active lobe; never the
                                            GLOBAL bit; see mtl_block_compute_active */
    mtl_params params;                   /* every parameter's flattened value */
    mtl_span_ref spans[MTL_PARAM_COUNT]; /* per parameter id: where its value came from */
    uint32_t strings_used;               /* bytes of strings in use */
    char strings[MTL_BLOCK_STRINGS_MAX]; /* NUL-terminated strings back to back */
} mtl_block;

/* Defaults for every parameter, no spans, no strings, name "", and the active
 * mask that the defaults imply. */
void mtl_block_init(mtl_block *b);

/* The active-lobe mask that b->params imply: a lobe is active when the
 * parameters that scale it (its WEIGHT parameters, with its colour where the
 * lobe has one) are not all zero. Pure function of params. */
uint32_t mtl_block_compute_active(const mtl_params *p);

/* Check every field: finite values, hard ranges and enum indices of every
 * parameter (mtl/schema.h), a NUL-terminated name, span offsets inside the
 * string pool, and an active mask equal to mtl_block_compute_active. Returns 0,
 * or -1 with a message naming the first bad field.
 * Values must also lie inside their documented range [lo, hi]: the compiler
 * and mtl_block_set_param clamp to it, so a block holds only clamped values.
 * The name may not hold control bytes; a span with a source has a 1-based
 * line and column, one without has line and column 0. */
int mtl_block_validate(const mtl_block *b, mtl_error *err);

/* Append a NUL-terminated string to the pool and return its offset, reusing an
 * equal string already there; MTL_SPAN_NONE when the pool is full. */
uint32_t mtl_block_intern(mtl_block *b, const char *s);

/* The string at pool offset `off`, or NULL when off is MTL_SPAN_NONE or invalid. */
const char *mtl_block_string(const mtl_block *b, uint32_t off);

/* Size in bytes of b's file form. */
size_t mtl_block_encoded_size(const mtl_block *b);

/* Encode b into buf (capacity cap >= mtl_block_encoded_size(b)). Returns the
 * number of bytes written, or 0 with a message when b is invalid or cap small. */
size_t mtl_block_encode(const mtl_block *b, void *buf, size_t cap, mtl_error *err);

/* Decode and validate a file image of `size` bytes. `name` is used in messages
 * (a path, or a label such as "<memory>"). Returns 0, or -1 with a message. */
int mtl_block_decode(const void *data, size_t size, const char *name, mtl_block *out,
                     mtl_error *err);

/* Write b to `path` atomically: a temporary file in the same folder, then
 * rename. On failure nothing is left at `path` that was not there before. */
int mtl_block_write_file(const mtl_block *b, const char *path, mtl_error *err);

/* Read and validate the block file at `path`. */
int mtl_block_read_file(const char *path, mtl_block *out, mtl_error *err);

/* Override one parameter after lowering (the `--set NAME=VALUE` of the CLI):
 * `value` is a number, `r,g,b` (a number also sets all three channels of a
 * colour), or an enum word. The value is checked against the hard range (error)
 * and the documented range (clamped; *clamped set to 1 when not NULL); the span
 * becomes MTL_SPAN_NONE and the active mask is recomputed. Returns 0 or -1. */
int mtl_block_set_param(mtl_block *b, const char *name, const char *value, int *clamped,
                        mtl_error *err);

/* The JSON form: {"format": "mtl-block", "version": N, "surface": NAME,
 * "activeLobes": [...], "lobes": {ten lobes, each {"active": bool, params by
 * PxrSurface name}}, "surfaceWide": {the global parameters}, "sources": {param:
 * "file:line:col"}}. Floats print with enough digits to round-trip. Returns a
 * malloc'ed NUL-terminated string (free with free()), or NULL when out of memory. */
char *mtl_block_to_json(const mtl_block *b);

#ifdef __cplusplus
}
#endif

#endif /* MTL_BLOCK_H */
