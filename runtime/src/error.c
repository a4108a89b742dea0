/*
 * error.c - filling in mtl_error records.
 */
#include "mtl/error.h"

#include <stdarg.h>
#include <stdio.h>

/* Format the message into err->message, truncating to MTL_ERROR_MAX - 1 bytes.
 * A NULL err is allowed and ignored. Always returns -1. */
int mtl_error_set(mtl_error *err, const char *fmt, ...)
{
    if (!err)
        return -1;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    if (n < 0)
        err->message[0] = '\0';
    return -1;
}
