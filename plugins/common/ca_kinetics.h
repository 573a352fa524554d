/* ca_kinetics.h - the physical parametrisation of ca-hcp (issue 16): healing
 * rates in mm/day, 1/day and mm^2/day, and the one function that turns them
 * into the CA's lattice parameters for a site radius r and a step dt.
 *
 * Derivation from the CA's rules (thesis section 3.2), a = 2r the neighbour
 * distance, h = 2 sqrt(2/3) r the spacing of close-packed planes, v_s =
 * 4 sqrt2 r^3 the site volume:
 *
 *   edge front (alg. 3.1): a division fills one site; on a close-packed face
 *     the edge holds 1/(2 sqrt3 r^2) cells per mm^2, so the face advances
 *     p_edge * v_s / (2 sqrt3 r^2) = p_edge * h per step:
 *         p_edge = front_mm_per_day * dt / h              (scales as dt / r)
 *   active-layer mitosis (eq. 3.8): each layer cell divides with probability
 *     alpha per step, its daughter fills one cavity site (alg. 3.3), so the
 *     expected divisions per cell per day are alpha / dt:
 *         alpha0 = mitosis_per_day * dt,  alpha1 = mitosis_strain_per_day * dt
 *     (no r: the layer is active_layer_mm thick, already physical)
 *   mobility (eq. 3.6 + alg. 3.2): one iteration adds lambda * (mean of the 12
 *     neighbours - p) = lambda a^2/6 * Laplacian(p) + O(a^4): a heat-equation
 *     step of "time" lambda a^2 / 6 mm^2. N_d iterations and a threshold that
 *     keeps the cell count are the volume-preserving MBO scheme (Merriman,
 *     Bence, Osher 1994), whose interface moves by mean curvature with
 *     coefficient D = N_d lambda a^2 / (6 dt) mm^2/day:
 *         mobility_steps = round(6 D dt / (lambda a^2))   (scales as dt / r^2)
 *   redistribution (alg. 3.3): N iterations of eq. 3.6 spread a dividing
 *     cell's indicator over an RMS distance l = sqrt(6 N lambda a^2 / 6):
 *         redistribution_steps = round(l^2 / (lambda a^2))  (scales as 1 / r^2)
 *     a length, not a rate: the redistribution is instantaneous in the CA.
 *
 * Limits. p_edge <= 1 needs h >= front * dt: the refinement stops at
 * r = front dt / (2 sqrt(2/3)) (0.025 mm for the default at dt = 0.5 d).
 * alpha0 + alpha1 <= 1 needs dt <= 1 / (mitosis + mitosis_strain), any r.
 * The step counts are integers: rounding changes D and l by up to half an
 * iteration (the realised values are returned); a count below 1/2 rounds to
 * 0 and switches the stage off, which limits how coarse the lattice can be.
 * The cost of one day grows as r^-5 for mobility and redistribution (r^-2
 * iterations over r^-3 sites) and r^-2 for edge and layer (their surfaces). */
#ifndef BCT_CA_KINETICS_H
#define BCT_CA_KINETICS_H

#include <stddef.h>

typedef struct ca_kinetics {
    double front_mm_per_day;        /* alg. 3.1: edge front speed */
    double mitosis_per_day;         /* eq. 3.8: alpha0 / dt */
    double mitosis_strain_per_day;  /* eq. 3.8: alpha1 / dt at E = Emax */
    double mobility_mm2_per_day;    /* eq. 3.6 + alg. 3.2: curvature coefficient D */
    double redistribution_mm;       /* alg. 3.3: RMS spread l of eq. 3.6 */
} ca_kinetics;

typedef struct ca_lattice_rates {
    double p_edge, alpha0, alpha1;
    int    mobility_steps, redistribution_steps;
    double mobility_mm2_per_day;    /* D realised by the integer step count */
    double redistribution_mm;       /* l realised by the integer step count */
} ca_lattice_rates;

/* The thesis' lattice defaults (p_edge = alpha0 = alpha1 = 0.05, N_d = 4,
 * redistribution N_d = Dx/2 = 30, lambda = 0.5) read on its 60^3 lattice
 * (r = 0.5 mm) at dt = 0.5 day: front 0.0816 mm/day, mitosis 0.1 /day,
 * strain mitosis 0.1 /day, mobility 0.667 mm^2/day, redistribution 3.87 mm.
 * dt = 0.5 day itself is an assumption (no source, examples/default.ini). */
ca_kinetics ca_kinetics_default(void);

/* The conversion (see above). r_mm > 0, dt_days > 0, lambda in (0, 1].
 * Returns 0, or -1 with a sentence in why (size n) naming the quantity
 * that leaves its range and the limit (p_edge > 1, alpha0 + alpha1 > 1,
 * a step count above 100000). */
int ca_kinetics_to_lattice(const ca_kinetics *k, double r_mm, double dt_days, double lambda,
                           ca_lattice_rates *out, char *why, size_t n);

/* The inverse: the physical rates that lattice parameters stand for at r
 * and dt (step counts as given, no rounding). */
ca_kinetics ca_kinetics_from_lattice(double p_edge, double alpha0, double alpha1, int mobility_steps,
                                     int redistribution_steps, double r_mm, double dt_days,
                                     double lambda);

#endif
