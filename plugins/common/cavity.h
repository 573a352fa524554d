/* cavity.h - geometry of a wound cavity on the HCP lattice (DESIGN 7.1): the
 * initial wound sphere, and the summary every role reports for a set of
 * empty wound sites (volume, centroid, three diameters, cell count).
 * Healing produces cavities, mechanics/TGF/io read them: one definition.
 *
 * Definitions (lattice frame, mm, positions of eq. 3.1 including origin):
 *  volume    = n * site volume (4*sqrt2*r^3).
 *  centroid  = mean position of the empty sites.
 *  diameter along axis a (x, y or z) = (max - min of coordinate a over the
 *    empty sites whose distance from the line through the centroid parallel
 *    to axis a is at most one lattice spacing 2r) + the lattice spacing along
 *    a (2r, sqrt3*r, 2*sqrt6/3*r for x, y, z: "plus one site"). A sphere of
 *    radius R gives 2R within about one spacing; an empty tube gives 0.
 *  cells     = lattice sites minus empty sites (every non-cavity site holds
 *    a cell in the CA's model). */
#ifndef BCT_CAVITY_H
#define BCT_CAVITY_H

#include <stddef.h>
#include <stdint.h>

#include "bct_plugin.h"
#include "hcp.h"

typedef struct bct_cavity_geom {
    size_t n;                 /* empty sites */
    double volume_mm3;
    double centroid_mm[3];
    double diameters_mm[3];
} bct_cavity_geom;

/* Sites within radius_mm of center_mm (lattice frame): the initial wound of a
 * lumpectomy (thesis fig. 3.5). *sites is malloc'd, in increasing index
 * order, owned by the caller (free it). Returns 0, or -1 with a message. */
int bct_cavity_wound(const bct_hcp *h, const double center_mm[3], double radius_mm,
                     size_t **sites, size_t *n, bct_error *err);

/* The same for the ellipsoid of semi-axes axes_mm[] (along x, y, z) about
 * center_mm: the thesis' cavity set from three measured diameters. */
int bct_cavity_wound_ellipsoid(const bct_hcp *h, const double center_mm[3], const double axes_mm[3],
                               size_t **sites, size_t *n, bct_error *err);

/* A domain of n^3 sites of radius site_radius_mm with a wound sphere of
 * wound_radius_mm at the box centre; dt, seed and run id 0/NULL for the
 * caller to set. What the tests and benchmarks build their models on. */
bct_domain bct_domain_cube(int n, double site_radius_mm, double wound_radius_mm);

/* The initial wound of domain d: its ellipsoid when d->wound_axes_mm is set,
 * else its sphere. Ownership as bct_cavity_wound. */
int bct_domain_wound(const bct_hcp *h, const bct_domain *d, size_t **sites, size_t *n, bct_error *err);

/* Summary of the empty sites sites[0..n-1] (any order). */
void bct_cavity_geometry(const bct_hcp *h, const size_t *sites, size_t n, bct_cavity_geom *g);

/* Fills every field of c from the empty sites: the summary, dims, radius,
 * origin, cells, closed (n == 0), and c->i/j/k pointing to the caller's
 * arrays i, j, k (capacity >= n each; the caller keeps ownership). */
void bct_cavity_fill(bct_cavity *c, const bct_hcp *h, const size_t *sites, size_t n,
                     int32_t *i, int32_t *j, int32_t *k);

/* Sets mask[idx] = 1 for every site of c (mask has h->n bytes, not cleared
 * here). Returns how many sites were set, or -1 with a message if c's dims
 * differ from h's or a site lies outside the lattice. */
long bct_cavity_mask(const bct_cavity *c, const bct_hcp *h, unsigned char *mask, bct_error *err);

/* The fraction of the initial cavity volume the seroma still holds at
 * t_days (bct_domain's seroma keys): seroma_fill exp(-t / tau), and 0 once
 * that falls below seroma_end_fill or when there is no seroma. */
double bct_seroma_fraction(const bct_domain *d, double t_days);

#endif
