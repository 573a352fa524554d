/* output_check.h - the host's one check of what a plugin's step returned,
 * before anything uses or publishes it (in-process and on the bus alike). */
#ifndef BCT_OUTPUT_CHECK_H
#define BCT_OUTPUT_CHECK_H

#include "bct_plugin.h"

/* Checks the member of out that role fills: for healing the cavity (the
 * domain's lattice, sites inside it, a finite non-negative volume, finite
 * centroid and diameters, closed exactly when no site is left); for
 * mechanics and tgf the grid (positive dims, a lattice sub-box inside the
 * lattice or a regular grid with positive spacing, finite values, and a
 * finite outcome). Returns 0, or -1 with a message that names the plugin,
 * its role and the step. */
int bct_output_check(const bct_plugin *ops, const bct_domain *d, int role, int32_t step,
                     const bct_outputs *out, bct_error *err);

/* The parts without the plugin's name ("site 3 (60,0,1) outside the lattice
 * (60x60x60)"); also used on what arrives over the bus (bus/msgconv.c). */
int bct_cavity_check(const bct_cavity *c, const bct_domain *d, bct_error *err);
int bct_grid_check(const bct_grid *g, const bct_domain *d, bct_error *err);

#endif
