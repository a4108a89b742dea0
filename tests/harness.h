/*
 * tests/harness.h - the in-tree test harness: small assertion macros that
 * print the expression, both values and file:line on failure, and a summary.
 *
 * Use: CHECK(cond); CHECK_EQ_INT(a, b); CHECK_NEAR(a, b, tol); CHECK_STR(a, b);
 * then `return test_summary("name");` from main. Each test executable is one
 * meson test; it fails (exit 1) when any check failed.
 */
#ifndef MTL_TEST_HARNESS_H
#define MTL_TEST_HARNESS_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int test_checks_run;
static int test_checks_failed;

#define TEST_FAIL_AT_(...)                                          \
    do {                                                            \
        test_checks_failed++;                                       \
        fprintf(stderr, "%s:%d: check failed: ", __FILE__, __LINE__); \
        fprintf(stderr, __VA_ARGS__);                               \
        fputc('\n', stderr);                                        \
    } while (0)

#define CHECK(cond)                                   \
    do {                                              \
        test_checks_run++;                            \
        if (!(cond)) TEST_FAIL_AT_("%s", #cond);      \
    } while (0)

#define CHECK_MSG(cond, ...)                          \
    do {                                              \
        test_checks_run++;                            \
        if (!(cond)) TEST_FAIL_AT_(__VA_ARGS__);      \
    } while (0)

#define CHECK_EQ_INT(a, b)                                                          \
    do {                                                                            \
        long long va_ = (long long)(a), vb_ = (long long)(b);                       \
        test_checks_run++;                                                          \
        if (va_ != vb_) TEST_FAIL_AT_("%s == %s (%lld vs %lld)", #a, #b, va_, vb_); \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                           \
    do {                                                                                \
        double va_ = (double)(a), vb_ = (double)(b), vt_ = (double)(tol);               \
        test_checks_run++;                                                              \
        if (!(fabs(va_ - vb_) <= vt_))                                                  \
            TEST_FAIL_AT_("%s ~= %s (%.9g vs %.9g, tol %.3g)", #a, #b, va_, vb_, vt_); \
    } while (0)

#define CHECK_STR(a, b)                                                                 \
    do {                                                                                \
        const char *va_ = (a), *vb_ = (b);                                              \
        test_checks_run++;                                                              \
        if (!va_ || !vb_ || strcmp(va_, vb_) != 0)                                      \
            TEST_FAIL_AT_("%s == %s (\"%s\" vs \"%s\")", #a, #b, va_ ? va_ : "(null)", \
                          vb_ ? vb_ : "(null)");                                        \
    } while (0)

static inline int test_summary(const char *name)
{
    printf("%s: %d checks, %d failed\n", name, test_checks_run, test_checks_failed);
    if (test_checks_run == 0) {
        fprintf(stderr, "%s: no checks ran\n", name);
        return 1;
    }
    return test_checks_failed ? 1 : 0;
}

#endif /* MTL_TEST_HARNESS_H */
