/*
 * runtime/src/lobes/fibre.h - the longitudinal scattering function of a fibre,
 * shared by the fuzz lobe (lobes/fuzz.c) and the hair model (hair/hair.c):
 * d'Eon et al. 2011's Mp in log space, its sampler (d'Eon et al. 2013), and the
 * log-space Bessel and sinh helpers they need (REFERENCES.md sec. 9 and 16).
 *
 * Angles are longitudinal: theta is measured from the plane perpendicular to
 * the fibre axis, so sin(theta) is the component of a direction along the axis
 * and cos(theta) >= 0. Everything is double precision and pure.
 */
#ifndef MTL_FIBRE_H
#define MTL_FIBRE_H

/* ln I0(x) for x >= 0 (modified Bessel function of the first kind, order 0):
 * the power series below 15, the asymptotic series with its correction terms
 * outside the 1/2 above (the pbrt-v4 LogI0 error is not repeated). */
double fibre_log_i0(double x);

/* ln sinh(y) for y > 0, without overflow. */
double fibre_log_sinh(double y);

/* d'Eon et al. 2011 longitudinal scattering function Mp(theta_i, theta_o; v)
 * = exp(-sin_i sin_o / v) I0(cos_i cos_o / v) / (2 v sinh(1 / v)), evaluated
 * in log space; v > 0 is the longitudinal variance. Its integral against
 * cos(theta_i) d(theta_i) over [-pi/2, pi/2] is 1 for every theta_o. */
double fibre_mp(double sin_i, double cos_i, double sin_o, double cos_o, double v);

/* sin(theta_i) drawn from Mp(., theta_o; v) with two uniform numbers u0, u1 in
 * [0, 1] (d'Eon et al. 2013): cos t = 1 + v ln(u0 + (1 - u0) e^(-2/v)),
 * sin_i = -cos t sin_o + sin t cos(2 pi u1) cos_o, clamped to [-1, 1]. */
double fibre_sample_mp(double v, double sin_o, double cos_o, double u0, double u1);

#endif /* MTL_FIBRE_H */
