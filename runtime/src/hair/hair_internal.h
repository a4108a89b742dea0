/*
 * runtime/src/hair/hair_internal.h - the hair model's state and the pieces
 * that tests reach directly (the residual lobes' densities, the per-wo
 * attenuations). Not a public header: mtl/hair.h is the API.
 */
#ifndef MTL_HAIR_INTERNAL_H
#define MTL_HAIR_INTERNAL_H

#include "mtl/hair.h"

/* Lobes of the model, in sampling order. */
enum { HAIR_R = 0, HAIR_TT = 1, HAIR_TRT = 2, HAIR_GLINT = 3, HAIR_RESIDUAL = 4, HAIR_LOBES = 5 };

/* What mtl_hair_setup prepares: clamped parameters and what depends on them
 * and on h, not on wo. */
typedef struct hair_model {
    double sigma_a[3];     /* absorption per unit radius */
    double eta;            /* fibre IOR in [1, 3] */
    double h, gamma_o;     /* offset and asin(h) */
    double cos_gamma_o;    /* sqrt(1 - h^2) */
    double v[3];           /* Mp variances of R, TT, TRT (glints use TRT's) */
    double sin_shift[3];   /* sin and cos of the tilt shifts -2a, +a, +4a */
    double cos_shift[3];
    double s;              /* logistic scale of R, TT, TRT */
    double s_glint;        /* logistic scale of each glint peak */
    double glint_gain;     /* fraction of TRT moved into the glints */
    double gain[3];        /* R, TT, TRT */
    double residual;       /* residual_gain * energy_compensation */
    int residual_model;    /* mtl_hair_residual_model */
} hair_model;

/* Everything that depends on wo. */
typedef struct hair_terms {
    double sin_o, cos_o, phi_o;
    double A[HAIR_LOBES][3]; /* attenuations, gains applied */
    double prob[HAIR_LOBES]; /* lobe selection probabilities (sum 1, or all 0) */
    double Phi[3];           /* azimuthal centre of R, TT, TRT */
    double phi_glint;        /* glint peaks at dphi = +-phi_glint */
} hair_terms;

/* The attenuations and selection probabilities of m for a view direction with
 * longitudinal sine and cosine sin_o, cos_o (cos_o >= 0) and azimuth phi_o. */
void hair_terms_make(const hair_model *m, double sin_o, double cos_o, double phi_o,
                     hair_terms *t);

/* Density over the sphere of wi (solid angle, integrates to 1) of the residual
 * lobe `model` at longitudinal cosine cos_i of wi and azimuth difference dphi. */
double hair_residual_density(int model, double cos_i, double dphi);

/* The single-fibre colour of one channel (mtl_hair_fibre_color). */
double hair_fibre_color_channel(double sigma_a, double eta);

#endif /* MTL_HAIR_INTERNAL_H */
