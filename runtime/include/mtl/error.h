/*
 * mtl/error.h - the error record every fallible mtl call fills in.
 *
 * Library code never prints and never exits: a failing call returns -1 and,
 * when the caller passed a non-NULL mtl_error, writes a one-line message that
 * names the file (if any) and what is wrong. Thread safety: none needed; each
 * caller owns its record.
 */
#ifndef MTL_ERROR_H
#define MTL_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

/* Maximum length of an error message, including the NUL. */
#define MTL_ERROR_MAX 512

typedef struct mtl_error {
    /* NUL-terminated, human-readable; empty when no error was recorded. */
    char message[MTL_ERROR_MAX];
} mtl_error;

/* printf-style: write a message into *err (no-op when err is NULL). Returns -1
 * so that callers can `return mtl_error_set(err, ...)`. */
int mtl_error_set(mtl_error *err, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#ifdef __cplusplus
}
#endif

#endif /* MTL_ERROR_H */
