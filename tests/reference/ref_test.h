/*
 * tests/reference/ref_test.h - shared bits of the reference tests: sample
 * counts scaled by MTL_STAT_SCALE (as tests/statistical: 0.05 in the
 * sanitizer build), blocks from settings, and a verdict line per case.
 */
#ifndef MTL_REF_TEST_H
#define MTL_REF_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "harness.h"
#include "ref.h"

/* MTL_STAT_SCALE (default 1), clamped to [1e-4, 100]. */
static inline double ref_test_scale(void)
{
    const char *s = getenv("MTL_STAT_SCALE");
    double v = s && *s ? atof(s) : 1.0;
    return v > 0 ? fmin(fmax(v, 1e-4), 100.0) : 1.0;
}

/* max(minimum, base * scale): the minimum keeps the standard errors of the
 * sanitizer build small enough for the absolute bounds of the tests. */
static inline long ref_test_count(double base, long minimum)
{
    long n = (long)(base * ref_test_scale() + 0.5);
    return n < minimum ? minimum : n;
}

/* A block from settings, or exit(1) with the message: a test grid that does
 * not build is a failure of the test itself. */
static inline mtl_block ref_test_block(const char *settings)
{
    mtl_block b;
    mtl_error err = {{0}};
    if (ref_block_make(&b, settings, &err)) {
        fprintf(stderr, "bad test block \"%s\": %s\n", settings, err.message);
        exit(1);
    }
    return b;
}

/* The largest channel difference in units of the combined standard error. */
static inline double ref_test_sigmas(const double a[3], const double sa[3], const double b[3],
                                     const double sb[3], double slack)
{
    double worst = 0;
    for (int c = 0; c < 3; c++) {
        double se = sqrt(sa[c] * sa[c] + sb[c] * sb[c]);
        double d = fmax(0.0, fabs(a[c] - b[c]) - slack);
        worst = fmax(worst, se > 0 ? d / se : (d > 0 ? INFINITY : 0));
    }
    return worst;
}

#endif /* MTL_REF_TEST_H */
