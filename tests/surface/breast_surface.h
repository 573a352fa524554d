/* breast_surface.h - an analytic breast-like skin for the surface tests: a
 * half-ellipsoid in front of the chest wall (y >= 0, mm, RAS as the mesh)
 * whose semi-axes differ medially and laterally, above and below (so that
 * no rotation maps it onto itself, as no real breast does), sampled on a
 * parameter grid (the model) or at random (a scan). */
#ifndef BCT_BREAST_SURFACE_H
#define BCT_BREAST_SURFACE_H

#include <gsl/gsl_rng.h>

#include "register.h"

/* The point and the outward unit normal at polar angle t (0 = the front
 * pole) and azimuth p. */
void breast_point(double t, double p, double x[3], double n[3]);

/* The model: t in [0, tmax_deg] by dt_deg, p by dp_deg. Caller owns it. */
bct_cloud *breast_model(double tmax_deg, double dt_deg, double dp_deg);

/* A scan: n points uniform in (cos t, p) for t <= tmax_deg (a scanner sees
 * the front, not the chest wall), each moved along its normal by
 * dent(x) + noise N(0, sigma) (mm), then by the inverse of T (the scan's own
 * frame). dent may be NULL. Caller owns it. */
bct_cloud *breast_scan(gsl_rng *rng, size_t n, double tmax_deg, double sigma, double (*dent)(const double x[3]),
                       const bct_rigid *T);

/* T: rotation of angle_deg about axis (normalised here), then translation t. */
void rigid_from(double angle_deg, const double axis[3], const double t[3], bct_rigid *T);

/* Angle (deg) of A^T B: how far two rotations differ. */
double rotation_error_deg(const bct_rigid *A, const bct_rigid *B);

#endif
