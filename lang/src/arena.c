/*
 * arena.c - the bump allocator that owns everything of one compile.
 *
 * Memory comes in chunks from calloc, so every allocation is already zeroed.
 * Small requests share the newest chunk; a request too large for a standard
 * chunk gets a chunk of its own, placed behind the newest one so the space
 * left in the newest chunk stays usable. Size arithmetic is checked for
 * overflow before it is done.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mtl/lang.h"

/* Every allocation starts on this boundary (enough for any C scalar type). */
#define ARENA_ALIGN 16u
/* Payload bytes of a standard chunk. */
#define ARENA_CHUNK_BYTES ((size_t)64 << 10)
/* Requests above this get a chunk of their own instead of a standard one. */
#define ARENA_LARGE_BYTES (ARENA_CHUNK_BYTES / 4)
/* The limit when mtl_arena.limit is 0. */
#define ARENA_DEFAULT_LIMIT ((size_t)1 << 30)

struct mtl_arena_chunk {
    struct mtl_arena_chunk *next; /* older chunk */
    size_t used;                  /* payload bytes taken */
    size_t capacity;              /* payload bytes in total */
};

/* Offset of the payload from the chunk header, a multiple of ARENA_ALIGN. */
#define ARENA_HEADER_BYTES \
    ((sizeof(struct mtl_arena_chunk) + ARENA_ALIGN - 1) & ~(size_t)(ARENA_ALIGN - 1))

static unsigned char *payload(struct mtl_arena_chunk *c)
{
    return (unsigned char *)c + ARENA_HEADER_BYTES;
}

/* Bytes needed in chunk `c` (padding included) for `size` aligned bytes, or
 * SIZE_MAX when they do not fit. */
static size_t fit(struct mtl_arena_chunk *c, size_t size)
{
    uintptr_t at = (uintptr_t)(payload(c) + c->used);
    size_t pad = (size_t)(-at & (ARENA_ALIGN - 1));
    size_t room = c->capacity - c->used;
    if (pad > room || size > room - pad) return SIZE_MAX;
    return pad + size;
}

/* A new chunk with room for `size` aligned bytes, or NULL. */
static struct mtl_arena_chunk *grow(size_t size)
{
    size_t capacity = size > ARENA_LARGE_BYTES ? size + ARENA_ALIGN : ARENA_CHUNK_BYTES;
    if (capacity < size || capacity > SIZE_MAX - ARENA_HEADER_BYTES) return NULL;
    struct mtl_arena_chunk *c = calloc(1, ARENA_HEADER_BYTES + capacity);
    if (!c) return NULL;
    c->capacity = capacity;
    return c;
}

/* Take `size` bytes from chunk `c`, which has room for them. */
static void *take(struct mtl_arena_chunk *c, size_t size)
{
    size_t need = fit(c, size);
    unsigned char *p = payload(c) + c->used + (need - size);
    c->used += need;
    return p;
}

/* Zeroed, 16-byte aligned memory of `size` bytes from arena `a`, or NULL when
 * the arena's limit would be passed or the system is out of memory. A
 * request of 0 bytes returns a valid, distinct pointer. */
void *mtl_arena_alloc(mtl_arena *a, size_t size)
{
    if (!a) return NULL;
    size_t limit = a->limit ? a->limit : ARENA_DEFAULT_LIMIT;
    if (size == 0) size = 1;
    if (size > SIZE_MAX - ARENA_ALIGN) return NULL;
    size = (size + ARENA_ALIGN - 1) & ~(size_t)(ARENA_ALIGN - 1);
    if (size > limit || a->bytes > limit - size) return NULL;
    if (a->head && fit(a->head, size) != SIZE_MAX) {
        a->bytes += size;
        return take(a->head, size);
    }
    struct mtl_arena_chunk *c = grow(size);
    if (!c) return NULL;
    if (size > ARENA_LARGE_BYTES && a->head) {
        c->next = a->head->next; /* keep the newest chunk's free space in use */
        a->head->next = c;
    } else {
        c->next = a->head;
        a->head = c;
    }
    a->bytes += size;
    return take(c, size);
}

/* A NUL-terminated copy of s[0..len) in arena `a`, or NULL (out of memory,
 * limit, or s NULL with len > 0). */
char *mtl_arena_strndup(mtl_arena *a, const char *s, size_t len)
{
    if (len == SIZE_MAX || (!s && len > 0)) return NULL;
    char *copy = mtl_arena_alloc(a, len + 1);
    if (!copy) return NULL;
    if (len) memcpy(copy, s, len);
    copy[len] = '\0';
    return copy;
}

/* Free every chunk of `a`; it is then an empty arena with the same limit. */
void mtl_arena_free(mtl_arena *a)
{
    if (!a) return;
    struct mtl_arena_chunk *c = a->head;
    while (c) {
        struct mtl_arena_chunk *next = c->next;
        free(c);
        c = next;
    }
    a->head = NULL;
    a->bytes = 0;
}
