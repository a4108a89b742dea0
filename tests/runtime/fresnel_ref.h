/*
 * tests/runtime/fresnel_ref.h - the conductor Fresnel reference the lobe
 * tests share: the Fresnel equations with a complex IOR (as pbrt-v4's
 * FrComplex writes them), in complex double arithmetic, independent of the
 * runtime's real-arithmetic (Lagarde) form and of its table.
 */
#ifndef MTL_FRESNEL_REF_H
#define MTL_FRESNEL_REF_H

#include <complex.h>

static inline double norm2c(double complex z) { return creal(z) * creal(z) + cimag(z) * cimag(z); }

/* Unpolarised reflectance at cosine c for the complex IOR n + ik. */
static inline double textbook_conductor(double c, double n, double k)
{
    double complex eta = n + k * I;
    double complex cos_t = csqrt(1 - (1 - c * c) / (eta * eta));
    double complex r_par = (eta * c - cos_t) / (eta * c + cos_t);
    double complex r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    return 0.5 * (norm2c(r_par) + norm2c(r_perp));
}

#endif
