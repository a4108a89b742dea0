/*
 * source.c - source buffers: the text of every file of a compile, each with
 * a table of line starts so that byte offsets map to lines and columns.
 *
 * A line ends at '\n'. The final '\n' of a text does not start a new line, so
 * "a\n" has one line and its end-of-file position is just after the 'a'.
 */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "mtl/lang.h"

/* Name used when a source is added without a path. */
#define SOURCE_UNNAMED "<input>"

/* Build the line-start table of `src` (text and length already set). */
static int index_lines(mtl_source *src)
{
    uint32_t count = 1;
    for (uint32_t i = 0; i + 1 < src->length; i++)
        if (src->text[i] == '\n') count++;
    src->line_starts = malloc(sizeof(uint32_t) * count);
    if (!src->line_starts) return -1;
    uint32_t line = 0;
    src->line_starts[line++] = 0;
    for (uint32_t i = 0; i + 1 < src->length; i++)
        if (src->text[i] == '\n') src->line_starts[line++] = i + 1;
    src->line_count = count;
    return 0;
}

/* Make room for one more source in `s`. */
static int reserve(mtl_sources *s)
{
    if (s->count < s->capacity) return 0;
    if (s->capacity > UINT32_MAX / 2 - 1) return -1;
    uint32_t capacity = s->capacity ? s->capacity * 2 : 8;
    mtl_source *items = realloc(s->items, sizeof(mtl_source) * capacity);
    if (!items) return -1;
    s->items = items;
    s->capacity = capacity;
    return 0;
}

static char *copy_string(const char *str)
{
    size_t len = strlen(str);
    char *copy = malloc(len + 1);
    if (copy) memcpy(copy, str, len + 1);
    return copy;
}

/* Add a copy of text[0..len) (followed by a NUL) under `path` (NULL: a
 * placeholder name). Returns the new source id, or -1 when out of memory or
 * when len > MTL_SOURCE_MAX_BYTES. */
int mtl_sources_add(mtl_sources *s, const char *path, const char *text, size_t len)
{
    if (!s || len > MTL_SOURCE_MAX_BYTES || (!text && len > 0) || reserve(s) < 0) return -1;
    mtl_source src = {0};
    src.path = copy_string(path ? path : SOURCE_UNNAMED);
    src.text = malloc(len + 1);
    if (!src.path || !src.text) goto fail;
    if (len) memcpy(src.text, text, len);
    src.text[len] = '\0';
    src.length = (uint32_t)len;
    if (index_lines(&src) < 0) goto fail;
    s->items[s->count] = src;
    return (int)s->count++;
fail:
    free(src.path);
    free(src.text);
    return -1;
}

static void say(char *err_buf, size_t err_cap, const char *path, const char *reason)
{
    if (err_buf && err_cap) snprintf(err_buf, err_cap, "cannot read '%s': %s", path, reason);
}

/* The reason text of an errno value, without strerror's shared buffer. */
static void say_errno(char *err_buf, size_t err_cap, const char *path, int err)
{
    char reason[128];
    if (strerror_r(err, reason, sizeof reason) != 0)
        snprintf(reason, sizeof reason, "error %d", err);
    say(err_buf, err_cap, path, reason);
}

static void say_too_large(char *err_buf, size_t err_cap, const char *path)
{
    char reason[64];
    snprintf(reason, sizeof reason, "file is larger than %u MiB", MTL_SOURCE_MAX_BYTES >> 20);
    say(err_buf, err_cap, path, reason);
}

/* Read all of `f` into a malloc'd buffer; *len gets its size. Reads at most
 * one byte more than MTL_SOURCE_MAX_BYTES. Returns NULL with errno set, or
 * with errno 0 when the file is too large. */
static char *slurp(FILE *f, size_t *len)
{
    size_t size = 0, capacity = 1 << 16;
    char *buf = malloc(capacity);
    while (buf) {
        size += fread(buf + size, 1, capacity - size, f);
        if (ferror(f)) break;
        if (size < capacity) {
            *len = size;
            return buf;
        }
        if (size > MTL_SOURCE_MAX_BYTES) {
            errno = 0;
            break;
        }
        size_t next = capacity * 2 > MTL_SOURCE_MAX_BYTES ? MTL_SOURCE_MAX_BYTES + 2 : capacity * 2;
        char *bigger = realloc(buf, next);
        if (!bigger) break;
        buf = bigger;
        capacity = next;
    }
    int saved = errno;
    free(buf);
    errno = saved;
    return NULL;
}

/* Open `path` for reading as a regular file (or a pipe); NULL with err_buf
 * filled when that is not possible. */
static FILE *open_source(const char *path, char *err_buf, size_t err_cap)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        say_errno(err_buf, err_cap, path, errno);
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st) == 0) {
        if (S_ISDIR(st.st_mode)) say_errno(err_buf, err_cap, path, EISDIR);
        else if (S_ISREG(st.st_mode) && st.st_size > (off_t)MTL_SOURCE_MAX_BYTES)
            say_too_large(err_buf, err_cap, path);
        else return f;
        fclose(f);
        return NULL;
    }
    return f;
}

/* Read the file at `path` and add it under that path. Returns the source id,
 * or -1 with "cannot read 'path': reason" in err_buf (err_cap bytes). */
int mtl_sources_load(mtl_sources *s, const char *path, char *err_buf, size_t err_cap)
{
    if (!path) path = "";
    FILE *f = open_source(path, err_buf, err_cap);
    if (!f) return -1;
    size_t len = 0;
    errno = 0;
    char *text = slurp(f, &len);
    int err = errno;
    fclose(f);
    if (!text && err) say_errno(err_buf, err_cap, path, err);
    if (!text && !err) say_too_large(err_buf, err_cap, path);
    if (!text) return -1;
    int id = mtl_sources_add(s, path, text, len);
    free(text);
    if (id < 0 && len > MTL_SOURCE_MAX_BYTES) say_too_large(err_buf, err_cap, path);
    else if (id < 0) say(err_buf, err_cap, path, "out of memory");
    return id;
}

/* 1-based line and byte column of `offset` in source `id`. An offset past the
 * end counts as the end; the end of a text that finishes with a newline is
 * just after the last character of the last line. Unknown ids give 1:1. */
void mtl_sources_position(const mtl_sources *s, uint32_t id, uint32_t offset, uint32_t *line,
                          uint32_t *column)
{
    uint32_t l = 1, c = 1;
    if (s && id < s->count) {
        const mtl_source *src = &s->items[id];
        if (offset > src->length) offset = src->length;
        if (offset == src->length && offset > 0 && src->text[offset - 1] == '\n') {
            offset--;
            if (offset > 0 && src->text[offset - 1] == '\r') offset--;
        }
        uint32_t lo = 0, hi = src->line_count; /* the answer is in [lo, hi) */
        while (hi - lo > 1) {
            uint32_t mid = lo + (hi - lo) / 2;
            if (src->line_starts[mid] <= offset) lo = mid;
            else hi = mid;
        }
        l = lo + 1;
        c = offset - src->line_starts[lo] + 1;
    }
    if (line) *line = l;
    if (column) *column = c;
}

/* Free every source of `s`; it is then an empty, reusable set. */
void mtl_sources_free(mtl_sources *s)
{
    if (!s) return;
    for (uint32_t i = 0; i < s->count; i++) {
        free(s->items[i].path);
        free(s->items[i].text);
        free(s->items[i].line_starts);
    }
    free(s->items);
    s->items = NULL;
    s->count = s->capacity = 0;
}
