/*
 * block_io.c - the .mtlb file form (mtl/block.h): encoding, checked decoding,
 * and atomic file writes.
 *
 * Every integer is written and read byte by byte in little-endian order, so the
 * format does not depend on the host's byte order or alignment. Floats travel
 * as their IEEE-754 bit patterns.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include "mtl/block.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

static const unsigned char block_magic[8] = {'M', 'T', 'L', 'B', '\r', '\n', 0x1a, '\n'};

/* Byte offsets of the header fields after the magic. */
enum {
    AT_VERSION = 8,
    AT_HEADER_SIZE = 12,
    AT_SCHEMA_HASH = 16,
    AT_SLOT_COUNT = 20,
    AT_SPAN_COUNT = 24,
    AT_STRING_BYTES = 28,
    AT_PROGRAM_BYTES = 32,
    AT_ACTIVE_LOBES = 36,
    AT_PAYLOAD_SIZE = 40,
    AT_PAYLOAD_CRC = 44
};

/* Bytes of one span in the file: source, line, column, length. */
#define SPAN_FILE_SIZE 16u
/* Largest file mtl_block_read_file loads; real blocks are a few KiB. */
#define BLOCK_FILE_MAX ((size_t)16 << 20)

_Static_assert(AT_PAYLOAD_CRC + 4 == MTL_BLOCK_HEADER_SIZE, "header layout is 48 bytes");

static void put_u32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v & 0xffu);
    p[1] = (unsigned char)((v >> 8) & 0xffu);
    p[2] = (unsigned char)((v >> 16) & 0xffu);
    p[3] = (unsigned char)((v >> 24) & 0xffu);
}

static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* Bytes of the program section's counts, one constant, one texture, one op. */
#define PROGRAM_HEAD_SIZE 16u
#define TEXTURE_FILE_SIZE 12u
#define OP_FILE_SIZE 8u

/* Payload bytes for a block whose pool holds `string_bytes` and whose
 * program section has `program_bytes`. */
static size_t payload_size(size_t string_bytes, size_t program_bytes)
{
    return MTL_BLOCK_NAME_MAX + 4u + 4u * (size_t)MTL_PARAM_SLOTS +
           SPAN_FILE_SIZE * (size_t)MTL_PARAM_COUNT + string_bytes + program_bytes;
}

/* Bytes of a program section with these counts; 0 for an empty program. */
static size_t program_size(uint32_t ops, uint32_t constants, uint32_t textures)
{
    if (ops == 0)
        return 0;
    return PROGRAM_HEAD_SIZE + 4u * (size_t)constants + TEXTURE_FILE_SIZE * (size_t)textures +
           OP_FILE_SIZE * (size_t)ops;
}

static size_t block_program_size(const mtl_block *b)
{
    const mtl_program *p = &b->program;
    return program_size(p->op_count, p->constant_count, p->texture_count);
}

static uint32_t payload_crc(const unsigned char *payload, size_t size)
{
    uLong crc = crc32(0L, Z_NULL, 0);
    return (uint32_t)crc32(crc, payload, (uInt)size);
}

/* Size in bytes of b's file form. */
size_t mtl_block_encoded_size(const mtl_block *b)
{
    return MTL_BLOCK_HEADER_SIZE + payload_size(b->strings_used, block_program_size(b));
}

/* The program section: counts, constants, textures, ops. */
static void encode_program(const mtl_program *pr, unsigned char *p)
{
    if (pr->op_count == 0)
        return;
    put_u32(p, pr->op_count);
    put_u32(p + 4, pr->constant_count);
    put_u32(p + 8, pr->register_count);
    put_u32(p + 12, pr->texture_count);
    p += PROGRAM_HEAD_SIZE;
    for (uint32_t i = 0; i < pr->constant_count; i++, p += 4) {
        uint32_t word;
        memcpy(&word, &pr->constants[i], 4);
        put_u32(p, word);
    }
    for (uint32_t i = 0; i < pr->texture_count; i++, p += TEXTURE_FILE_SIZE) {
        put_u32(p, pr->textures[i].path);
        put_u32(p + 4, pr->textures[i].colorspace);
        put_u32(p + 8, pr->textures[i].channels);
    }
    for (uint32_t i = 0; i < pr->op_count; i++, p += OP_FILE_SIZE) {
        const mtl_program_op *op = &pr->ops[i];
        p[0] = op->code;
        p[1] = op->dst;
        memcpy(p + 2, op->src, 4);
        p[6] = op->texture;
        p[7] = op->channels;
    }
}

/* The name padded with zeros, the kind, the slots, the spans, then the pool. */
static void encode_payload(const mtl_block *b, unsigned char *p)
{
    size_t name_len = strnlen(b->surface, MTL_BLOCK_NAME_MAX);
    memset(p, 0, MTL_BLOCK_NAME_MAX);
    memcpy(p, b->surface, name_len);
    p += MTL_BLOCK_NAME_MAX;
    put_u32(p, b->kind);
    p += 4;
    const unsigned char *slots = (const unsigned char *)&b->params;
    for (int i = 0; i < MTL_PARAM_SLOTS; i++, p += 4) {
        uint32_t word;
        memcpy(&word, slots + 4 * i, 4);
        put_u32(p, word);
    }
    for (int i = 0; i < MTL_PARAM_COUNT; i++, p += SPAN_FILE_SIZE) {
        put_u32(p, b->spans[i].source);
        put_u32(p + 4, b->spans[i].line);
        put_u32(p + 8, b->spans[i].column);
        put_u32(p + 12, b->spans[i].length);
    }
    memcpy(p, b->strings, b->strings_used);
    encode_program(&b->program, p + b->strings_used);
}

static void encode_header(const mtl_block *b, unsigned char *h, const unsigned char *payload)
{
    size_t payload_bytes = payload_size(b->strings_used, block_program_size(b));
    memcpy(h, block_magic, sizeof block_magic);
    put_u32(h + AT_VERSION, MTL_BLOCK_VERSION);
    put_u32(h + AT_HEADER_SIZE, MTL_BLOCK_HEADER_SIZE);
    put_u32(h + AT_SCHEMA_HASH, mtl_schema_hash());
    put_u32(h + AT_SLOT_COUNT, (uint32_t)MTL_PARAM_SLOTS);
    put_u32(h + AT_SPAN_COUNT, (uint32_t)MTL_PARAM_COUNT);
    put_u32(h + AT_STRING_BYTES, b->strings_used);
    put_u32(h + AT_PROGRAM_BYTES, (uint32_t)block_program_size(b));
    put_u32(h + AT_ACTIVE_LOBES, b->active_lobes);
    put_u32(h + AT_PAYLOAD_SIZE, (uint32_t)payload_bytes);
    put_u32(h + AT_PAYLOAD_CRC, payload_crc(payload, payload_bytes));
}

/* Encode a valid b into buf; 0 with a message when b is invalid or cap small. */
size_t mtl_block_encode(const mtl_block *b, void *buf, size_t cap, mtl_error *err)
{
    mtl_error why;
    if (mtl_block_validate(b, &why)) {
        mtl_error_set(err, "cannot encode an invalid block: %s", why.message);
        return 0;
    }
    size_t size = mtl_block_encoded_size(b);
    if (!buf || cap < size) {
        mtl_error_set(err, "cannot encode the block: it needs %zu bytes, the buffer has %zu", size,
                      buf ? cap : (size_t)0);
        return 0;
    }
    unsigned char *bytes = buf;
    encode_payload(b, bytes + MTL_BLOCK_HEADER_SIZE);
    encode_header(b, bytes, bytes + MTL_BLOCK_HEADER_SIZE);
    return size;
}

/* ---- decoding ---- */

/* Magic, version and header size: is this a block file this build can read? */
static int check_identity(const unsigned char *d, size_t size, const char *name, mtl_error *err)
{
    if (size < MTL_BLOCK_HEADER_SIZE)
        return mtl_error_set(err, "'%s' is truncated: %zu bytes, a block header needs %u", name,
                             size, MTL_BLOCK_HEADER_SIZE);
    if (memcmp(d, block_magic, sizeof block_magic) != 0)
        return mtl_error_set(err, "'%s' is not an mtl block file (bad magic)", name);
    uint32_t version = get_u32(d + AT_VERSION);
    if (version != MTL_BLOCK_VERSION)
        return mtl_error_set(err, "'%s' is block format version %lu; this mtl reads version %u",
                             name, (unsigned long)version, MTL_BLOCK_VERSION);
    uint32_t header_size = get_u32(d + AT_HEADER_SIZE);
    if (header_size != MTL_BLOCK_HEADER_SIZE)
        return mtl_error_set(err, "'%s' has a %lu-byte header; version %u headers are %u bytes",
                             name, (unsigned long)header_size, MTL_BLOCK_VERSION,
                             MTL_BLOCK_HEADER_SIZE);
    return 0;
}

/* Schema hash and counts: does the layout match this build's? */
static int check_layout(const unsigned char *d, const char *name, mtl_error *err)
{
    uint32_t hash = get_u32(d + AT_SCHEMA_HASH), ours = mtl_schema_hash();
    if (hash != ours)
        return mtl_error_set(err, "'%s' was built with a different parameter schema "
                             "(hash %08lx; this mtl's is %08lx)", name, (unsigned long)hash,
                             (unsigned long)ours);
    uint32_t slots = get_u32(d + AT_SLOT_COUNT), spans = get_u32(d + AT_SPAN_COUNT);
    if (slots != (uint32_t)MTL_PARAM_SLOTS || spans != (uint32_t)MTL_PARAM_COUNT)
        return mtl_error_set(err, "'%s' has %lu parameter slots and %lu spans; this mtl's schema "
                             "has %d and %d", name, (unsigned long)slots, (unsigned long)spans,
                             MTL_PARAM_SLOTS, MTL_PARAM_COUNT);
    uint32_t strings = get_u32(d + AT_STRING_BYTES);
    if (strings > MTL_BLOCK_STRINGS_MAX)
        return mtl_error_set(err, "'%s' has a %lu-byte string pool; the limit is %d bytes", name,
                             (unsigned long)strings, MTL_BLOCK_STRINGS_MAX);
    uint32_t program = get_u32(d + AT_PROGRAM_BYTES);
    size_t largest = program_size(MTL_PROGRAM_MAX_OPS, MTL_PROGRAM_MAX_CONSTANTS,
                                  MTL_PROGRAM_MAX_TEXTURES);
    if (program > largest)
        return mtl_error_set(err, "'%s' declares a %lu-byte pattern program; the largest is %zu",
                             name, (unsigned long)program, largest);
    return 0;
}

/* The program section's counts against their bounds and the declared size.
 * Needs check_payload first (the section's bytes are present). */
static int check_program(const unsigned char *d, const char *name, mtl_error *err)
{
    uint32_t declared = get_u32(d + AT_PROGRAM_BYTES);
    if (declared == 0)
        return 0;
    if (declared < PROGRAM_HEAD_SIZE)
        return mtl_error_set(err, "'%s' has a %lu-byte pattern program, too short for its counts",
                             name, (unsigned long)declared);
    const unsigned char *p = d + MTL_BLOCK_HEADER_SIZE + payload_size(get_u32(d + AT_STRING_BYTES), 0);
    uint32_t ops = get_u32(p), constants = get_u32(p + 4), textures = get_u32(p + 12);
    if (ops == 0 || ops > MTL_PROGRAM_MAX_OPS || constants > MTL_PROGRAM_MAX_CONSTANTS ||
        textures > MTL_PROGRAM_MAX_TEXTURES)
        return mtl_error_set(err, "'%s' has a pattern program of %lu ops, %lu constants and %lu "
                             "textures; 1..%d, at most %d and %d are allowed", name,
                             (unsigned long)ops, (unsigned long)constants,
                             (unsigned long)textures, MTL_PROGRAM_MAX_OPS,
                             MTL_PROGRAM_MAX_CONSTANTS, MTL_PROGRAM_MAX_TEXTURES);
    if (program_size(ops, constants, textures) != declared)
        return mtl_error_set(err, "'%s' declares a %lu-byte pattern program, but its counts "
                             "make %zu", name, (unsigned long)declared,
                             program_size(ops, constants, textures));
    return 0;
}

static void decode_program(const unsigned char *p, mtl_program *pr)
{
    pr->op_count = get_u32(p);
    pr->constant_count = get_u32(p + 4);
    pr->register_count = get_u32(p + 8);
    pr->texture_count = get_u32(p + 12);
    p += PROGRAM_HEAD_SIZE;
    for (uint32_t i = 0; i < pr->constant_count; i++, p += 4) {
        uint32_t word = get_u32(p);
        memcpy(&pr->constants[i], &word, 4);
    }
    for (uint32_t i = 0; i < pr->texture_count; i++, p += TEXTURE_FILE_SIZE) {
        pr->textures[i].path = get_u32(p);
        pr->textures[i].colorspace = get_u32(p + 4);
        pr->textures[i].channels = get_u32(p + 8);
    }
    for (uint32_t i = 0; i < pr->op_count; i++, p += OP_FILE_SIZE) {
        mtl_program_op *op = &pr->ops[i];
        op->code = p[0];
        op->dst = p[1];
        memcpy(op->src, p + 2, 4);
        op->texture = p[6];
        op->channels = p[7];
    }
}

/* Payload size against the counts and the bytes present, then the checksum. */
static int check_payload(const unsigned char *d, size_t size, const char *name, mtl_error *err)
{
    size_t expected = payload_size(get_u32(d + AT_STRING_BYTES), get_u32(d + AT_PROGRAM_BYTES));
    uint32_t declared = get_u32(d + AT_PAYLOAD_SIZE);
    if (declared != expected)
        return mtl_error_set(err, "'%s' declares a %lu-byte payload, but its counts make %zu", name,
                             (unsigned long)declared, expected);
    size_t present = size - MTL_BLOCK_HEADER_SIZE;
    if (present < expected)
        return mtl_error_set(err, "'%s' is truncated: %zu bytes of %zu", name, size,
                             MTL_BLOCK_HEADER_SIZE + expected);
    if (present > expected)
        return mtl_error_set(err, "'%s' has %zu unexpected bytes after the block", name,
                             present - expected);
    if (payload_crc(d + MTL_BLOCK_HEADER_SIZE, expected) != get_u32(d + AT_PAYLOAD_CRC))
        return mtl_error_set(err, "'%s' checksum mismatch: the file is corrupted", name);
    return 0;
}

/* Unpack a checked payload into out. The name is copied up to its NUL and
 * zero-padded, so that decoded blocks are byte-for-byte canonical. */
static void decode_payload(const unsigned char *d, mtl_block *out)
{
    const unsigned char *p = d + MTL_BLOCK_HEADER_SIZE;
    memset(out, 0, sizeof *out);
    memcpy(out->surface, p, MTL_BLOCK_NAME_MAX);
    size_t name_len = strnlen(out->surface, MTL_BLOCK_NAME_MAX);
    memset(out->surface + name_len, 0, MTL_BLOCK_NAME_MAX - name_len);
    p += MTL_BLOCK_NAME_MAX;
    out->kind = get_u32(p);
    p += 4;
    unsigned char *slots = (unsigned char *)&out->params;
    for (int i = 0; i < MTL_PARAM_SLOTS; i++, p += 4) {
        uint32_t word = get_u32(p);
        memcpy(slots + 4 * i, &word, 4);
    }
    for (int i = 0; i < MTL_PARAM_COUNT; i++, p += SPAN_FILE_SIZE) {
        out->spans[i].source = get_u32(p);
        out->spans[i].line = get_u32(p + 4);
        out->spans[i].column = get_u32(p + 8);
        out->spans[i].length = get_u32(p + 12);
    }
    out->strings_used = get_u32(d + AT_STRING_BYTES);
    memcpy(out->strings, p, out->strings_used);
    if (get_u32(d + AT_PROGRAM_BYTES) != 0)
        decode_program(p + out->strings_used, &out->program);
    out->active_lobes = get_u32(d + AT_ACTIVE_LOBES);
}

/* Check the image in the order the header is laid out, then decode and
 * validate. *out is unspecified on failure. */
int mtl_block_decode(const void *data, size_t size, const char *name, mtl_block *out,
                     mtl_error *err)
{
    const unsigned char *d = data;
    if (!name)
        name = "<memory>";
    if (!d && size > 0)
        return mtl_error_set(err, "'%s' has no data", name);
    if (check_identity(d, size, name, err) || check_layout(d, name, err) ||
        check_payload(d, size, name, err) || check_program(d, name, err))
        return -1;
    decode_payload(d, out);
    mtl_error why;
    if (mtl_block_validate(out, &why))
        return mtl_error_set(err, "'%s' holds an invalid block: %s", name, why.message);
    return 0;
}

/* ---- files ---- */

static int fail_errno(mtl_error *err, const char *verb, const char *path, int code)
{
    char reason[128];
    if (strerror_r(code, reason, sizeof reason) != 0)
        snprintf(reason, sizeof reason, "error %d", code);
    return mtl_error_set(err, "cannot %s '%s': %s", verb, path, reason);
}

/* Flush the folder that holds `path`, so that the rename survives a crash.
 * Best effort: a failure here does not undo a completed write. */
static void sync_folder(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t len = slash ? (size_t)(slash - path) : 0;
    char *folder = malloc(len + 2);
    if (!folder)
        return;
    if (!slash)
        memcpy(folder, ".", 2);
    else if (len == 0)
        memcpy(folder, "/", 2);
    else {
        memcpy(folder, path, len);
        folder[len] = '\0';
    }
    int fd = open(folder, O_RDONLY | O_DIRECTORY);
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
    free(folder);
}

/* Write, flush, sync and close the temporary file; 0 or an errno code.
 * f is closed in every case. The file takes the mode of the file it replaces,
 * or 0644 for a new one. */
static int fill_temp(FILE *f, const char *path, const void *data, size_t size)
{
    struct stat st;
    mode_t mode = stat(path, &st) == 0 && S_ISREG(st.st_mode) ? (st.st_mode & 07777) : 0644;
    int code = 0;
    if (fchmod(fileno(f), mode) != 0 || fwrite(data, 1, size, f) != size || fflush(f) != 0 ||
        fsync(fileno(f)) != 0)
        code = errno ? errno : EIO;
    if (fclose(f) != 0 && code == 0)
        code = errno ? errno : EIO;
    return code;
}

static int write_replacing(const char *path, const void *data, size_t size,
                           mtl_error *err);

/* Write data straight into an existing file that is not a regular file (a
 * character device such as /dev/null, a FIFO, a socket): renaming a
 * temporary file over it would replace the device node with a plain file
 * (as root, /dev/null itself), and such a file has no half-written state to
 * guard against. 0 or an errno code. */
static int write_stream(const char *path, const void *data, size_t size)
{
    int fd = open(path, O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) return errno;
    const unsigned char *p = data;
    int code = 0;
    while (size > 0) {
        ssize_t n = write(fd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            code = n < 0 ? errno : EIO;
            break;
        }
        p += n;
        size -= (size_t)n;
    }
    if (close(fd) != 0 && code == 0) code = errno;
    return code;
}

/* Write data to a temporary file beside path, then rename it over path. A
 * path that is a symbolic link is written through: the file it names is
 * replaced and the link stays. A path that exists and is neither a regular
 * file nor a folder is written straight into (write_stream). */
static int write_atomically(const char *path, const void *data, size_t size, mtl_error *err)
{
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
        int code = write_stream(path, data, size);
        return code ? fail_errno(err, "write", path, code) : 0;
    }
    char *target = NULL;
    if (lstat(path, &st) == 0 && S_ISLNK(st.st_mode) && (target = realpath(path, NULL)))
        path = target;
    int rc = write_replacing(path, data, size, err);
    free(target);
    return rc;
}

/* write_atomically for a path that is a regular file or does not exist yet. */
static int write_replacing(const char *path, const void *data, size_t size, mtl_error *err)
{
    size_t path_len = strlen(path);
    char *temp = malloc(path_len + sizeof ".XXXXXX");
    if (!temp)
        return mtl_error_set(err, "cannot write '%s': out of memory", path);
    memcpy(temp, path, path_len);
    memcpy(temp + path_len, ".XXXXXX", sizeof ".XXXXXX");
    int fd = mkstemp(temp);
    int code = fd < 0 ? errno : 0;
    if (fd >= 0) {
        errno = 0;
        FILE *f = fdopen(fd, "wb");
        if (!f) {
            code = errno;
            close(fd);
        } else {
            code = fill_temp(f, path, data, size);
        }
        if (code == 0 && rename(temp, path) != 0)
            code = errno;
        if (code != 0)
            unlink(temp);
    }
    free(temp);
    if (code != 0)
        return fail_errno(err, "write", path, code);
    sync_folder(path);
    return 0;
}

/* Encode b in memory and write it atomically to path. */
int mtl_block_write_file(const mtl_block *b, const char *path, mtl_error *err)
{
    mtl_error why;
    if (!path)
        return mtl_error_set(err, "cannot write a block file: no path");
    if (mtl_block_validate(b, &why))
        return mtl_error_set(err, "cannot write '%s': invalid block: %s", path, why.message);
    size_t size = mtl_block_encoded_size(b);
    unsigned char *buf = malloc(size);
    if (!buf)
        return mtl_error_set(err, "cannot write '%s': out of memory", path);
    int rc = -1;
    if (mtl_block_encode(b, buf, size, &why) == size)
        rc = write_atomically(path, buf, size, err);
    else
        mtl_error_set(err, "cannot write '%s': %s", path, why.message);
    free(buf);
    return rc;
}

/* Read all of fd, at most BLOCK_FILE_MAX + 1 bytes (one more than a file may
 * have, so that the caller sees a file that grew past the limit). NULL with an
 * errno code in *code on failure. */
static unsigned char *read_all(int fd, size_t hint, size_t *size, int *code)
{
    size_t cap = hint + 1, used = 0;
    unsigned char *buf = malloc(cap);
    while (buf && used < BLOCK_FILE_MAX + 1) {
        if (used == cap) {
            size_t grown = cap * 2 > BLOCK_FILE_MAX + 1 ? BLOCK_FILE_MAX + 1 : cap * 2;
            unsigned char *bigger = realloc(buf, grown);
            if (!bigger) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = bigger;
            cap = grown;
        }
        ssize_t n = read(fd, buf + used, cap - used);
        if (n == 0)
            break;
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            *code = errno;
            free(buf);
            return NULL;
        }
        used += (size_t)n;
    }
    if (!buf)
        *code = ENOMEM;
    *size = used;
    return buf;
}

/* Read the whole file at path (a regular file of at most 16 MiB) and decode it. */
int mtl_block_read_file(const char *path, mtl_block *out, mtl_error *err)
{
    if (!path)
        return mtl_error_set(err, "cannot read a block file: no path");
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return fail_errno(err, "read", path, errno);
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int code = errno;
        close(fd);
        return fail_errno(err, "read", path, code);
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        return mtl_error_set(err, "cannot read '%s': not a regular file", path);
    }
    if ((unsigned long long)st.st_size > BLOCK_FILE_MAX) {
        close(fd);
        return mtl_error_set(err, "'%s' is %llu bytes; a block file is at most 16 MiB", path,
                             (unsigned long long)st.st_size);
    }
    size_t size = 0;
    int code = 0;
    unsigned char *data = read_all(fd, (size_t)st.st_size, &size, &code);
    close(fd);
    if (!data)
        return fail_errno(err, "read", path, code);
    int rc = size > BLOCK_FILE_MAX
                 ? mtl_error_set(err, "'%s' is over 16 MiB; a block file is far smaller", path)
                 : mtl_block_decode(data, size, path, out, err);
    free(data);
    return rc;
}
