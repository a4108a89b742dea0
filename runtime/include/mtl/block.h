/*
 * mtl/block.h - the compiled material: one flat PxrSurface parameter block.
 *
 * A block is a plain, position-independent record: the parameters of the ten
 * lobes (mtl/schema.h), the mask of lobes that are active, and a table that maps
 * every parameter back to the .mtl source that gave it its value. A block has
 * a kind: a surface (the ten lobes; mtl/bsdf.h evaluates it) or hair (the
 * fibre model's parameter group, lobe "hair"; mtl/hair_block.h turns it into
 * mtl_hair_params). The compiler
 * produces blocks; the runtime reads them and never parses text.
 *
 * What varies over the surface (uv expressions, textures) is a pattern
 * program (mtl_program below; mtl/pattern.h runs it): a straight-line list of
 * register operations that overwrite some parameter slots per shading point.
 * A block whose parameters are all constant has an empty program.
 *
 * File form (.mtlb), all integers little-endian:
 *   header (48 bytes): magic "MTLB\r\n\x1a\n", u32 format version, u32 header size,
 *   u32 schema hash (mtl_schema_hash), u32 parameter slot count, u32 span count,
 *   u32 string bytes, u32 program bytes (0: no pattern program), u32 active-lobe
 *   mask, u32 payload size, u32 CRC-32 of the payload;
 *   payload: surface name (64 bytes), u32 kind (mtl_block_kind), parameter slots (4 bytes each, IEEE-754
 *   floats or int32 enums), spans (16 bytes each), string bytes, then the
 *   program when its byte count is not 0: u32 op count, u32 constant count,
 *   u32 register count, u32 texture count, the constants (4 bytes each), the
 *   textures (12 bytes each: u32 path offset, u32 colour-space offset, u32
 *   channel count), the ops (8 bytes each, the fields of mtl_program_op in order).
 *   The checksum covers all of the payload, program included.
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

/* Format version written by this build; the reader accepts only this one.
 * 2: the program section (version 1 blocks had none and are refused).
 * 3: the Bump-To-Roughness slope moments of the three specular lobes in the
 *    parameter slots (mtl/schema.h), texture table entries of up to 16
 *    channels (a slope-moment map has 5), and the block kind after the
 *    surface name (surface or hair). */
#define MTL_BLOCK_VERSION 3u
/* Bytes of the surface name, including its NUL. */
#define MTL_BLOCK_NAME_MAX 64
/* Bytes of the string pool (source file paths of the span table). */
#define MTL_BLOCK_STRINGS_MAX 4096
/* mtl_span_ref.source of a parameter no source bound: it has its default. */
#define MTL_SPAN_NONE 0xffffffffu
/* Size of the fixed file header. */
#define MTL_BLOCK_HEADER_SIZE 48u

/* ---- pattern programs ---- */

/* Bounds of a program; the reader refuses anything larger. */
#define MTL_PROGRAM_MAX_OPS 1024
#define MTL_PROGRAM_MAX_CONSTANTS 192
#define MTL_PROGRAM_MAX_REGISTERS 256 /* register indices are bytes */
#define MTL_PROGRAM_MAX_TEXTURES 16
/* Channels of a texture table entry (a TEX op's first channel is 4 bits). */
#define MTL_PROGRAM_MAX_TEXTURE_CHANNELS 16
/* Channels one TEX op reads (5: a slope-moment map in one lookup). */
#define MTL_PROGRAM_MAX_TEX_COUNT 8
/* Registers 0..5 hold the shading point's inputs before the first op: u, v,
 * du/dx, dv/dx, du/dy, dv/dy (mtl_shading_point in mtl/bsdf.h). The constants
 * follow (register MTL_PROGRAM_INPUTS + i holds constants[i]); the ops' results
 * use the registers after them. */
#define MTL_PROGRAM_INPUTS 6
enum {
    MTL_REG_U = 0,
    MTL_REG_V = 1,
    MTL_REG_DUDX = 2,
    MTL_REG_DVDX = 3,
    MTL_REG_DUDY = 4,
    MTL_REG_DVDY = 5
};

/* The operations, X(NAME, sources, spelling). Every op writes register dst
 * from registers src[0..sources), except STORE, which writes parameter slot
 * dst (mtl_params as an array of 32-bit slots; never an enum's slot) from
 * src[0], clamped to the parameter's documented range [lo, hi] (schema.h),
 * a NaN becoming the parameter's default. Every register value is finite: a
 * result that is NaN becomes 0, one past +-FLT_MAX is clamped to it.
 *   ADD SUB MUL      a + b, a - b, a * b
 *   DIV              a / b, and 0 where b is 0
 *   MIN MAX          the smaller, the larger
 *   NEG              -a
 *   MIX              a + (b - a) c
 *   CLAMP            min(max(a, b), c)
 *   SMOOTHSTEP       t = clamp((c - a) / (b - a), 0, 1), t^2 (3 - 2 t); edges a, b;
 *                    where a = b it is the step c >= a
 *   POW              a^b for a >= 0 (0^0 = 1, 0^-1 = +inf made FLT_MAX); 0 for a < 0
 *   SQRT             sqrt(max(a, 0))
 *   LOG              ln(max(a, 1e-6))          (the LOG blend domain's floor)
 *   EXP              e^a
 *   TEX              a filtered lookup of texture table entry `texture` at
 *                    (s, t) = (src[0], src[1]) with the derivatives
 *                    ds/dx = du/dx * src[2], dt/dx = dv/dx * src[3],
 *                    ds/dy = du/dy * src[2], dt/dy = dv/dy * src[3]
 *                    (src[2], src[3]: the texture's constant uv scale); writes
 *                    registers dst .. dst + count - 1 (the channel byte holds the
 *                    first channel in its high four bits, the count
 *                    1..MTL_PROGRAM_MAX_TEX_COUNT in its low four); mtl/pattern.h says what a failed lookup gives
 *   STORE            slot dst = clamp(src[0]) */
#define MTL_OPCODE_LIST(X)     \
    X(ADD, 2, "add")           \
    X(SUB, 2, "sub")           \
    X(MUL, 2, "mul")           \
    X(DIV, 2, "div")           \
    X(MIN, 2, "min")           \
    X(MAX, 2, "max")           \
    X(NEG, 1, "neg")           \
    X(MIX, 3, "mix")           \
    X(CLAMP, 3, "clamp")       \
    X(SMOOTHSTEP, 3, "smoothstep") \
    X(POW, 2, "pow")           \
    X(SQRT, 1, "sqrt")         \
    X(LOG, 1, "log")           \
    X(EXP, 1, "exp")           \
    X(TEX, 4, "tex")           \
    X(STORE, 1, "store")

typedef enum mtl_opcode {
#define MTL_X_(name, n, s) MTL_OP_##name,
    MTL_OPCODE_LIST(MTL_X_)
#undef MTL_X_
    MTL_OP_COUNT
} mtl_opcode;

/* One operation; 8 bytes, no padding. */
typedef struct mtl_program_op {
    uint8_t code;     /* mtl_opcode */
    uint8_t dst;      /* register written; STORE: the parameter slot */
    uint8_t src[4];   /* source registers; unused ones are 0 */
    uint8_t texture;  /* TEX: index in mtl_program.textures; else 0 */
    uint8_t channels; /* TEX: first channel << 4 | channel count
                         (1..MTL_PROGRAM_MAX_TEX_COUNT); else 0 */
} mtl_program_op;

/* A texture the program reads. The strings are in the block's string pool. */
typedef struct mtl_texture_ref {
    uint32_t path;       /* offset of the image path (resolved when compiled, relative to
                            the .mtl file that names it, or absolute) in mtl_block.strings */
    uint32_t colorspace; /* offset of the OCIO colour space of its colour channels
                            ("srgb_texture", "raw", ...) in mtl_block.strings */
    uint32_t channels;   /* channels of the image file when compiled,
                            1..MTL_PROGRAM_MAX_TEXTURE_CHANNELS */
} mtl_texture_ref;

/* The pattern program of a block. Zero-filled (op_count 0) is the empty
 * program of a constant block. */
typedef struct mtl_program {
    uint32_t op_count;       /* 0: no program */
    uint32_t constant_count; /* <= MTL_PROGRAM_MAX_CONSTANTS */
    uint32_t register_count; /* registers the program uses, inputs and constants
                                included, <= MTL_PROGRAM_MAX_REGISTERS */
    uint32_t texture_count;  /* <= MTL_PROGRAM_MAX_TEXTURES */
    float constants[MTL_PROGRAM_MAX_CONSTANTS];         /* finite */
    mtl_texture_ref textures[MTL_PROGRAM_MAX_TEXTURES];
    mtl_program_op ops[MTL_PROGRAM_MAX_OPS];
} mtl_program;

/* The spelling of an opcode in listings ("add"), or NULL. */
const char *mtl_opcode_name(uint32_t code);

/* Number of source registers an opcode reads (src[0..n)); 0 for an unknown one. */
int mtl_opcode_sources(uint32_t code);

/* The lobes whose parameter slots the program stores into (bit per mtl_lobe;
 * the surface lobes and hair, never GLOBAL). */
uint32_t mtl_program_lobes(const mtl_program *p);

/* Non-zero when the program stores into a slot of parameter `id`. */
int mtl_program_writes(const mtl_program *p, mtl_param_id id);

/* The parameter that owns 32-bit slot `slot` of mtl_params, or -1. */
int mtl_param_of_slot(uint32_t slot);

/* Where a parameter's value came from in .mtl text. */
typedef struct mtl_span_ref {
    uint32_t source; /* offset of the file path in mtl_block.strings, or MTL_SPAN_NONE */
    uint32_t line;   /* 1-based line of the binding; 0 when source is MTL_SPAN_NONE */
    uint32_t column; /* 1-based column in bytes; 0 when source is MTL_SPAN_NONE */
    uint32_t length; /* length in bytes of the binding's text */
} mtl_span_ref;

/* What a block describes. */
typedef enum mtl_block_kind {
    MTL_BLOCK_SURFACE = 0, /* the ten PxrSurface lobes (a stack of surface layers) */
    MTL_BLOCK_HAIR = 1     /* a hair fibre: the parameters of lobe "hair" (a stack of
                              hair layers); the surface lobes are unused and inactive */
} mtl_block_kind;

/* "surface" or "hair" (the JSON form's "kind"), or NULL for another value. */
const char *mtl_block_kind_name(uint32_t kind);

/* A compiled surface. Zero-filling is not a valid block: start from
 * mtl_block_init. */
typedef struct mtl_block {
    char surface[MTL_BLOCK_NAME_MAX];    /* NUL-terminated surface name */
    uint32_t kind;                       /* mtl_block_kind; MTL_BLOCK_SURFACE by default */
    uint32_t active_lobes;               /* bit (1u << lobe) per active lobe; never the
                                            GLOBAL bit; see mtl_block_kind_active */
    mtl_params params;                   /* every parameter's flattened value */
    mtl_span_ref spans[MTL_PARAM_COUNT]; /* per parameter id: where its value came from */
    uint32_t strings_used;               /* bytes of strings in use */
    char strings[MTL_BLOCK_STRINGS_MAX]; /* NUL-terminated strings back to back */
    mtl_program program;                 /* what varies per point; empty for a constant
                                            block. A slot the program stores into holds
                                            its parameter's default in `params` */
} mtl_block;

/* Defaults for every parameter, no spans, no strings, name "", kind surface,
 * and the active mask that the defaults imply. */
void mtl_block_init(mtl_block *b);

/* The surface-lobe mask that b->params imply: a lobe is active when the
 * parameters that scale it (its WEIGHT parameters, with its colour where the
 * lobe has one) are not all zero. Pure function of params; never the GLOBAL
 * or HAIR bit. */
uint32_t mtl_block_compute_active(const mtl_params *p);

/* The active mask of a block of kind `kind` with parameters p: for a surface,
 * mtl_block_compute_active(p); for hair, the HAIR bit when the fibre scatters
 * (hairGainR, hairGainTT or hairGainTRT above 0, or both hairResidualGain and
 * hairEnergyCompensation above 0), else 0. 0 for an unknown kind. */
uint32_t mtl_block_kind_active(uint32_t kind, const mtl_params *p);

/* Check every field: a known kind, finite values, hard ranges and enum indices of every
 * parameter (mtl/schema.h), a NUL-terminated name, span offsets inside the
 * string pool, the program (counts within bounds, known opcodes, every register
 * read written before, slots of non-enum parameters, texture indices and
 * channels inside the table, finite constants, texture strings in the pool),
 * and an active mask equal to mtl_block_kind_active plus the lobes the
 * program stores into (mtl_program_lobes), where a surface block's program
 * stores no hair parameter and a hair block's no surface-lobe one. Returns 0,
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
 * becomes MTL_SPAN_NONE and the active mask is recomputed. A parameter the
 * program writes is refused (it varies per point), and so is a hair parameter
 * of a surface block or a surface-lobe parameter of a hair block (the global
 * parameters belong to both). Returns 0 or -1. */
int mtl_block_set_param(mtl_block *b, const char *name, const char *value, int *clamped,
                        mtl_error *err);

/* The JSON form: {"format": "mtl-block", "version": N, "surface": NAME,
 * "kind": "surface" or "hair", "activeLobes": [...], "lobes": {for a surface
 * the ten lobes, for hair the one lobe "hair"; each {"active": bool, params by
 * PxrSurface/PxrMarschnerHair name}}, "surfaceWide": {the global parameters}, "sources": {param:
 * "file:line:col"}, "program": {"instructions": N, and when N > 0 "registers",
 * "constants", "textures" and "listing", one line of text per op}}. A
 * parameter the program writes prints as the string "varying" (per channel for
 * a colour). Floats print with enough digits to round-trip. Returns a
 * malloc'ed NUL-terminated string (free with free()), or NULL when out of memory. */
char *mtl_block_to_json(const mtl_block *b);

#ifdef __cplusplus
}
#endif

#endif /* MTL_BLOCK_H */
