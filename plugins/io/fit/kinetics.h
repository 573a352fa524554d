/* kinetics.h - the fitting layer's view of ca-hcp's physical kinetics
 * ([healing] kinetics = physical, plugins/common/ca_kinetics.h): whether a
 * config uses it, and the physical rates a fitted time scale stands for.
 *
 * The model runs in steps (dt_days = 1, model.h), and ca-hcp converts the
 * config's rates at the fitting lattice's own site radius and the config's
 * step dt_c (healing.kinetics_dt_days: p_edge ~ dt/r, alpha ~ dt,
 * redistribution steps ~ 1/r^2, mobility_steps per step; the layer width
 * stays in mm). A fitted dt (days per model step) then means every rate of
 * the config scaled by s = dt_c / dt: the rates' ratios are the config's
 * (assumed), their common scale is what the data identify. When
 * the CA converges in r (plugins/healing/README.md, "Physical kinetics"),
 * s does not depend on the fitting lattice. */
#ifndef BCT_FIT_KINETICS_H
#define BCT_FIT_KINETICS_H

#include <stdio.h>

#include "config.h"

/* 1 when the config's healing plugin is ca-hcp with kinetics = physical. */
int fit_kinetics_physical(const bct_config *c);

/* The config's dt_days when it is physical (the fitter's model then
 * converts the rates at that step, healing.kinetics_dt_days, while it runs
 * in steps of dt_days = 1), else 0; -1 with err when it cannot be read. */
double fit_kinetics_step_days(const char *config, const char *const *over, int nover, bct_error *err);

/* Prints, when the config (with the user's overrides) is physical, the
 * rates that the fitted dt +- dt_se stands for ("rates (kinetics =
 * physical): front_mm_per_day = ... +- ..." and the other rates); nothing
 * otherwise. Returns 0, or -1 with err when the config cannot be read. */
int fit_kinetics_report(FILE *f, const char *config, const char *const *over, int nover, double dt,
                        double dt_se, bct_error *err);

#endif
