/*
 * test_source.c - the arena (alignment, zeroing, limits, overflow) and the
 * source buffers (copies, line tables, positions, file loading and its
 * error messages).
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "mtl/lang.h"

static int all_zero(const unsigned char *p, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (p[i]) return 0;
    return 1;
}

static void test_arena_alignment_and_zeroing(void)
{
    mtl_arena a = {0};
    for (size_t size = 0; size < 300; size++) {
        unsigned char *p = mtl_arena_alloc(&a, size);
        CHECK(p != NULL);
        CHECK_EQ_INT((uintptr_t)p % 16, 0);
        CHECK(all_zero(p, size));
        memset(p, 0xab, size); /* must not disturb other allocations */
    }
    /* A large block, then small ones: all aligned, zeroed, distinct. */
    unsigned char *big = mtl_arena_alloc(&a, 1 << 20);
    CHECK(big != NULL && (uintptr_t)big % 16 == 0 && all_zero(big, 1 << 20));
    unsigned char *x = mtl_arena_alloc(&a, 8), *y = mtl_arena_alloc(&a, 8);
    CHECK(x && y && x != y && (uintptr_t)y % 16 == 0);
    CHECK(a.bytes >= (1 << 20) + 32);
    mtl_arena_free(&a);
    CHECK(a.head == NULL);
    CHECK_EQ_INT(a.bytes, 0);
    CHECK(mtl_arena_alloc(&a, 10) != NULL); /* reusable after free */
    mtl_arena_free(&a);
}

static void test_arena_limits(void)
{
    mtl_arena a = {0};
    a.limit = 1000;
    CHECK(mtl_arena_alloc(&a, 2000) == NULL);
    CHECK(mtl_arena_alloc(&a, 500) != NULL);
    CHECK(mtl_arena_alloc(&a, 500) == NULL); /* 512 + 512 > 1000 */
    CHECK(mtl_arena_alloc(&a, 400) != NULL);
    CHECK(mtl_arena_alloc(&a, SIZE_MAX) == NULL);
    CHECK(mtl_arena_alloc(&a, SIZE_MAX - 8) == NULL);
    CHECK(mtl_arena_strndup(&a, "x", SIZE_MAX) == NULL);
    CHECK(mtl_arena_alloc(NULL, 1) == NULL);
    mtl_arena_free(&a);
    CHECK_EQ_INT(a.limit, 1000);

    mtl_arena b = {0}; /* default limit 1 GiB */
    CHECK(mtl_arena_alloc(&b, ((size_t)1 << 30) + 1) == NULL);
    CHECK(mtl_arena_alloc(&b, SIZE_MAX / 2) == NULL);
    mtl_arena_free(&b);
}

static void test_arena_strndup(void)
{
    mtl_arena a = {0};
    char *s = mtl_arena_strndup(&a, "hello world", 5);
    CHECK_STR(s, "hello");
    char *e = mtl_arena_strndup(&a, NULL, 0);
    CHECK_STR(e, "");
    CHECK(mtl_arena_strndup(&a, NULL, 3) == NULL);
    char with_nul[] = {'a', '\0', 'b'};
    char *n = mtl_arena_strndup(&a, with_nul, 3);
    CHECK(n && n[0] == 'a' && n[1] == '\0' && n[2] == 'b' && n[3] == '\0');
    mtl_arena_free(&a);
}

static void test_sources_add(void)
{
    mtl_sources s = {0};
    const char text[] = "one\ntwo\r\n\nfour";
    int id = mtl_sources_add(&s, "a.mtl", text, sizeof text - 1);
    CHECK_EQ_INT(id, 0);
    const mtl_source *src = &s.items[0];
    CHECK_STR(src->path, "a.mtl");
    CHECK_EQ_INT(src->length, sizeof text - 1);
    CHECK_EQ_INT(src->text[src->length], '\0');
    CHECK(src->text != text && memcmp(src->text, text, src->length) == 0);
    CHECK_EQ_INT(src->line_count, 4);
    CHECK_EQ_INT(src->line_starts[0], 0);
    CHECK_EQ_INT(src->line_starts[1], 4);
    CHECK_EQ_INT(src->line_starts[2], 9);
    CHECK_EQ_INT(src->line_starts[3], 10);

    CHECK_EQ_INT(mtl_sources_add(&s, NULL, "", 0), 1);
    CHECK_STR(s.items[1].path, "<input>");
    CHECK_EQ_INT(s.items[1].line_count, 1);
    CHECK_EQ_INT(mtl_sources_add(&s, "b", "x\n", 2), 2);
    CHECK_EQ_INT(s.items[2].line_count, 1); /* a final newline starts no line */
    CHECK_EQ_INT(mtl_sources_add(&s, "big", "", (size_t)MTL_SOURCE_MAX_BYTES + 1), -1);
    CHECK_EQ_INT(mtl_sources_add(&s, "bad", NULL, 4), -1);
    CHECK_EQ_INT(s.count, 3);
    /* Growth keeps earlier sources intact. */
    for (int i = 0; i < 40; i++) CHECK_EQ_INT(mtl_sources_add(&s, "n", "q", 1), 3 + i);
    CHECK_STR(s.items[0].path, "a.mtl");
    mtl_sources_free(&s);
    CHECK_EQ_INT(s.count, 0);
    CHECK_EQ_INT(mtl_sources_add(&s, "again", "z", 1), 0);
    mtl_sources_free(&s);
}

static void position(const mtl_sources *s, uint32_t id, uint32_t offset, uint32_t line,
                     uint32_t column)
{
    uint32_t l = 0, c = 0;
    mtl_sources_position(s, id, offset, &l, &c);
    CHECK_MSG(l == line && c == column, "offset %u: %u:%u, expected %u:%u", offset, l, c, line,
              column);
}

static void test_positions(void)
{
    mtl_sources s = {0};
    mtl_sources_add(&s, "p", "ab\ncd\r\n\nx", 9);
    position(&s, 0, 0, 1, 1);
    position(&s, 0, 1, 1, 2);
    position(&s, 0, 2, 1, 3); /* the newline itself */
    position(&s, 0, 3, 2, 1);
    position(&s, 0, 5, 2, 3);
    position(&s, 0, 7, 3, 1);
    position(&s, 0, 8, 4, 1);
    position(&s, 0, 9, 4, 2);   /* end of file, after the 'x' */
    position(&s, 0, 500, 4, 2); /* past the end counts as the end */
    mtl_sources_add(&s, "q", "ab\n", 3);
    position(&s, 1, 3, 1, 3); /* end after a final newline: after the 'b' */
    mtl_sources_add(&s, "r", "ab\r\n", 4);
    position(&s, 2, 4, 1, 3);
    mtl_sources_add(&s, "e", "", 0);
    position(&s, 3, 0, 1, 1);
    position(&s, 99, 5, 1, 1); /* unknown source */

    /* Binary search over many lines of different lengths. */
    char *text = malloc(200000);
    uint32_t len = 0, starts[5000];
    for (uint32_t line = 0; line < 5000; line++) {
        starts[line] = len;
        for (uint32_t k = 0; k < line % 37; k++) text[len++] = 'a';
        text[len++] = '\n';
    }
    mtl_sources_add(&s, "many", text, len);
    CHECK_EQ_INT(s.items[4].line_count, 5000);
    int bad = 0;
    for (uint32_t line = 0; line < 5000; line++) {
        uint32_t l, c;
        mtl_sources_position(&s, 4, starts[line] + (line % 37) / 2, &l, &c);
        if (l != line + 1 || c != (line % 37) / 2 + 1) bad++;
    }
    CHECK_EQ_INT(bad, 0);
    free(text);
    mtl_sources_free(&s);
}

static void test_load(void)
{
    mtl_sources s = {0};
    char err[256] = "";
    char path[] = "/tmp/mtl_test_source_XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    const char body[] = "material A {}\n";
    CHECK(write(fd, body, sizeof body - 1) == (ssize_t)(sizeof body - 1));
    close(fd);
    int id = mtl_sources_load(&s, path, err, sizeof err);
    CHECK_EQ_INT(id, 0);
    CHECK_STR(s.items[0].path, path);
    CHECK_STR(s.items[0].text, body);
    unlink(path);

    CHECK_EQ_INT(mtl_sources_load(&s, "/nonexistent/dir/x.mtl", err, sizeof err), -1);
    CHECK_STR(err, "cannot read '/nonexistent/dir/x.mtl': No such file or directory");
    CHECK_EQ_INT(mtl_sources_load(&s, "/tmp", err, sizeof err), -1);
    CHECK_STR(err, "cannot read '/tmp': Is a directory");
    CHECK_EQ_INT(mtl_sources_load(&s, "/nonexistent", NULL, 0), -1); /* no buffer: fine */
    char tiny[12];
    CHECK_EQ_INT(mtl_sources_load(&s, "/nonexistent", tiny, sizeof tiny), -1);
    CHECK_STR(tiny, "cannot read");
    CHECK_EQ_INT(s.count, 1);
    mtl_sources_free(&s);
}

static void test_load_too_large(void)
{
    mtl_sources s = {0};
    char err[256] = "";
    char path[] = "/tmp/mtl_test_large_XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    /* A sparse file one byte over the limit: refused without reading it. */
    CHECK(ftruncate(fd, (off_t)MTL_SOURCE_MAX_BYTES + 1) == 0);
    close(fd);
    CHECK_EQ_INT(mtl_sources_load(&s, path, err, sizeof err), -1);
    char want[300];
    snprintf(want, sizeof want, "cannot read '%s': file is larger than 64 MiB", path);
    CHECK_STR(err, want);
    unlink(path);
    mtl_sources_free(&s);
}

int main(void)
{
    test_arena_alignment_and_zeroing();
    test_arena_limits();
    test_arena_strndup();
    test_sources_add();
    test_positions();
    test_load();
    test_load_too_large();
    return test_summary("test_source");
}
