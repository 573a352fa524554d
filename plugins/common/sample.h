/* sample.h - reading a bct_grid (strain energy, TGF) at the HCP lattice
 * sites, so every consumer interprets the two grid layouts of bct_plugin.h
 * the same way.
 *  BCT_GRID_LATTICE: direct lookup in the sub-box that starts at offset[];
 *    sites outside the sub-box read 0.
 *  BCT_GRID_REGULAR: trilinear interpolation at the site's eq. 3.1 position
 *    (lattice frame, mm); positions outside the grid are clamped to its
 *    nearest face/edge/corner value. */
#ifndef BCT_SAMPLE_H
#define BCT_SAMPLE_H

#include "bct_plugin.h"
#include "hcp.h"

/* 0 if g can be sampled (values present, dims >= 1, known layout, positive
 * spacing for a regular grid), else -1 with a message naming what (prefixed
 * by what, e.g. "strain"). */
int bct_sample_check(const bct_grid *g, const char *what, bct_error *err);

/* The value of g at site (i,j,k); g must have passed bct_sample_check. */
float bct_sample_site(const bct_grid *g, const bct_hcp *h, int i, int j, int k);

/* Largest value of g->values (0 for an empty grid). */
float bct_grid_max(const bct_grid *g);

/* Fills out[h->n] with g at every site. With normalise, divides by the
 * largest sampled value when it is > 0 (E/Emax of eq. 3.8). Returns 0, or -1
 * with a message. */
int bct_sample_lattice(const bct_grid *g, const bct_hcp *h, int normalise, float *out,
                       const char *what, bct_error *err);

#endif
