/* mechanisms.h - candidate healing mechanisms the thesis' CA lacks, each a
 * switchable part of ca-hcp that bct diagnose can try on measured data
 * (issue 8). Each is off at its neutral value, and then changes nothing:
 * no extra random draw, no changed probability, so the default CA stays bit
 * for bit the thesis' CA. Times count from the start of the run (day 0 = the
 * first observation the cavity was built from).
 *
 *   lag           no proliferation before t_lag_days (inflammatory phase)
 *   decay         proliferation x exp(-t/tau_days) (remodelling)
 *   radiotherapy  proliferation x rt_factor during [rt_start_days, rt_end_days)
 *   contraction   from t_c_days the cavity wall moves in at
 *                 contraction_mm_per_day (myofibroblasts): each empty site
 *                 with a cell neighbour is filled with probability
 *                 v*dt/(2r) per step, lattice-independent in mm/day
 *   seroma        the cavity stops closing at seroma_mm3 (residual fluid);
 *                 the run's own seroma ([domain] seroma_*) is a resorbing floor
 * "Proliferation" = p_edge (alg. 3.1) and alpha0, alpha1 (eq. 3.8).
 * Strain-driven mitosis (alpha1 with a strain field) is the CA's own. */
#ifndef BCT_MECHANISMS_H
#define BCT_MECHANISMS_H

#include <stddef.h>

#include <gsl/gsl_rng.h>

#include "bct_plugin.h"
#include "hcp.h"

typedef struct ca_mech {
    double dt_days;             /* from the domain: days per CA step */
    double t_lag_days;          /* 0 = off */
    double tau_days;            /* 0 = off (infinite) */
    double rt_factor;           /* 1 = off */
    double rt_start_days, rt_end_days;
    double contraction_mm_per_day; /* 0 = off */
    double t_c_days;
    double seroma_mm3;          /* 0 = off */
    bct_domain dom;             /* the run's seroma (bct_seroma_fraction); a copy */
} ca_mech;

/* Reads the mechanism keys of [healing] (ranges checked, errors name the key). */
int ca_mech_read(ca_mech *m, const bct_domain *dom, bct_params *p, bct_error *err);
/* 1 when at least one proliferation modifier is on. */
int ca_mech_modifies_rates(const ca_mech *m);
/* The proliferation factor for the CA step that starts at step `step`. */
double ca_mech_rate_factor(const ca_mech *m, long step);
/* 1 when the cavity (n_cav sites of site volume vs) is at the seroma floor:
 * the step changes nothing. */
int ca_mech_halted(const ca_mech *m, long step, size_t n_cav, size_t n_wound, double vs);
/* Contraction after the four stages of step `step`: fills empty sites that
 * have a cell neighbour (taken as they are when the rule starts, in index
 * order, one uniform draw each). cav: the n_cav empty sites, increasing.
 * Returns the sites filled; u is updated, the caller recomputes the cavity. */
size_t ca_mech_contract(const ca_mech *m, long step, const bct_hcp *h, unsigned char *u,
                        const size_t *cav, size_t n_cav, size_t *scratch, gsl_rng *rng);

#endif
