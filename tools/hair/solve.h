/*
 * tools/hair/solve.h - the small dense solve of the two hair fits' normal
 * equations (mtl_hair_fit, mtl_hair_groom fit).
 */
#ifndef MTL_TOOLS_HAIR_SOLVE_H
#define MTL_TOOLS_HAIR_SOLVE_H

#include <math.h>

/* Solve the n x n system a x = y (a row-major, n at most 8) by Gaussian
 * elimination with partial pivoting; a and y are overwritten. Returns 0
 * when a is singular. */
static inline int hair_fit_solve(int n, double *a, double *y, double *x)
{
    for (int i = 0; i < n; i++) {
        int piv = i;
        for (int r = i + 1; r < n; r++)
            if (fabs(a[r * n + i]) > fabs(a[piv * n + i])) piv = r;
        if (fabs(a[piv * n + i]) < 1e-300) return 0;
        for (int c = 0; c < n; c++) {
            double t = a[i * n + c];
            a[i * n + c] = a[piv * n + c], a[piv * n + c] = t;
        }
        double t = y[i];
        y[i] = y[piv], y[piv] = t;
        for (int r = i + 1; r < n; r++) {
            double m = a[r * n + i] / a[i * n + i];
            for (int c = i; c < n; c++) a[r * n + c] -= m * a[i * n + c];
            y[r] -= m * y[i];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = y[i];
        for (int c = i + 1; c < n; c++) s -= a[i * n + c] * x[c];
        x[i] = s / a[i * n + i];
    }
    return 1;
}

#endif /* MTL_TOOLS_HAIR_SOLVE_H */
