/* ca_kinetics.c - physical healing rates <-> ca-hcp lattice parameters
 * (the derivation and the limits are in ca_kinetics.h). */
#include "ca_kinetics.h"

#include <math.h>
#include <stdio.h>

#define STEPS_MAX 100000 /* the range of mobility_steps / redistribution_steps keys */

/* Spacing of close-packed planes of spheres of radius r: how far a face
 * advances when every edge site on it is filled. */
static double plane_spacing(double r)
{
    return 2.0 * sqrt(2.0 / 3.0) * r;
}

/* Heat-equation "time" (mm^2) of one eq. 3.6 iteration: lambda a^2 / 6. */
static double iteration_mm2(double r, double lambda)
{
    double a = 2.0 * r;
    return lambda * a * a / 6.0;
}

ca_kinetics ca_kinetics_from_lattice(double p_edge, double alpha0, double alpha1, int mobility_steps,
                                     int redistribution_steps, double r_mm, double dt_days,
                                     double lambda)
{
    ca_kinetics k;
    double t1 = iteration_mm2(r_mm, lambda);
    k.front_mm_per_day = p_edge * plane_spacing(r_mm) / dt_days;
    k.mitosis_per_day = alpha0 / dt_days;
    k.mitosis_strain_per_day = alpha1 / dt_days;
    k.mobility_mm2_per_day = mobility_steps * t1 / dt_days;
    k.redistribution_mm = sqrt(6.0 * redistribution_steps * t1);
    return k;
}

ca_kinetics ca_kinetics_default(void)
{
    return ca_kinetics_from_lattice(0.05, 0.05, 0.05, 4, 30, 0.5, 0.5, 0.5);
}

/* round(x) as a step count, or -1 beyond STEPS_MAX. */
static int step_count(double x)
{
    return x > STEPS_MAX ? -1 : (int)floor(x + 0.5);
}

int ca_kinetics_to_lattice(const ca_kinetics *k, double r_mm, double dt_days, double lambda,
                           ca_lattice_rates *out, char *why, size_t n)
{
    double t1 = iteration_mm2(r_mm, lambda);
    out->p_edge = k->front_mm_per_day * dt_days / plane_spacing(r_mm);
    out->alpha0 = k->mitosis_per_day * dt_days;
    out->alpha1 = k->mitosis_strain_per_day * dt_days;
    if (out->p_edge > 1) {
        snprintf(why, n,
                 "front_mm_per_day = %g needs p_edge = %g > 1 at site radius %g mm and dt %g days: the front "
                 "cannot move more than one plane spacing (%g mm) per step; use r >= %g mm or a smaller dt",
                 k->front_mm_per_day, out->p_edge, r_mm, dt_days, plane_spacing(r_mm),
                 k->front_mm_per_day * dt_days / (2.0 * sqrt(2.0 / 3.0)));
        return -1;
    }
    if (out->alpha0 + out->alpha1 > 1) {
        snprintf(why, n,
                 "mitosis_per_day + mitosis_strain_per_day = %g needs alpha0 + alpha1 = %g > 1 at dt %g days "
                 "(eq. 3.8 is a probability per step): use dt <= %g days",
                 k->mitosis_per_day + k->mitosis_strain_per_day, out->alpha0 + out->alpha1, dt_days,
                 1.0 / (k->mitosis_per_day + k->mitosis_strain_per_day));
        return -1;
    }
    out->mobility_steps = step_count(k->mobility_mm2_per_day * dt_days / t1);
    out->redistribution_steps = step_count(k->redistribution_mm * k->redistribution_mm / (6.0 * t1));
    if (out->mobility_steps < 0 || out->redistribution_steps < 0) {
        snprintf(why, n,
                 "at site radius %g mm, mobility_mm2_per_day = %g and redistribution_mm = %g need %g and %g "
                 "eq. 3.6 iterations per step (at most %d)",
                 r_mm, k->mobility_mm2_per_day, k->redistribution_mm, k->mobility_mm2_per_day * dt_days / t1,
                 k->redistribution_mm * k->redistribution_mm / (6.0 * t1), STEPS_MAX);
        return -1;
    }
    out->mobility_mm2_per_day = out->mobility_steps * t1 / dt_days;
    out->redistribution_mm = sqrt(6.0 * out->redistribution_steps * t1);
    return 0;
}
