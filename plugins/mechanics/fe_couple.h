/* fe_couple.h - where the mechanics mesh meets the healing lattice: the
 * lumpectomy (a sphere, then the cavity of each step), and the strain energy
 * sampled at the lattice sites (thesis fig. 3.4: the 3D matrix of E sent to
 * the CA).
 *
 * Frames: the lattice frame (mm, bct_domain) maps to the mesh's reference
 * (zero-gravity) frame by a translation that puts the domain's wound centre
 * on the tumour centre. The lattice is attached to the reference
 * configuration: a site is a material point, as the total Lagrangian mesh.
 *
 * Cavity rule: an element is removed when its reference centroid falls in the
 * region of an empty cavity site, that region being the site's Voronoi cell
 * (the points nearer to it than to any other site: the cell the site's
 * sphere stands for, of volume 4 sqrt2 r^3). */
#ifndef FE_COUPLE_H
#define FE_COUPLE_H

#include "fe_model.h"
#include "hcp.h"

typedef struct fe_map {
    bct_hcp hcp;
    double  shift_m[3];     /* mesh point = 1e-3 * lattice point + shift */
} fe_map;

/* -1 if the domain's lattice is invalid. tumour_mm in the mesh frame. */
int  fe_map_init(fe_map *mp, const bct_domain *dom, const double tumour_mm[3], bct_error *err);
void fe_map_site(const fe_map *mp, int i, int j, int k, double x_m[3]);
/* Linear index of the site whose Voronoi cell holds mesh point x, or -1
 * outside the lattice box. */
long fe_map_nearest(const fe_map *mp, const double x_m[3]);

/* Activates every element, then removes those whose centroid lies within
 * radius of centre (m). Errors when the centre is not in the tissue or the
 * sphere would cut skin elements (a lumpectomy keeps the skin). Returns the
 * number removed or -1. */
long fe_cavity_sphere(fe_model *M, const double centre_m[3], double radius_m, bct_error *err);

/* Activates every element, then removes those in the region of an empty
 * site of cav (see the rule above). Errors on sites outside the lattice and
 * on a cavity whose centroid lies outside the breast. *empty (caller frees)
 * receives the site mask. Returns the number removed or -1. */
long fe_cavity_lattice(fe_model *M, const fe_map *mp, const bct_cavity *cav, uint8_t **empty, bct_error *err);

/* values[site] = E of the active element holding the site's mapped point,
 * 0 outside, in removed elements and at empty sites (empty may be NULL);
 * then divided by the maximum, returned in *max (J/m^3). Eelem: per element. */
void fe_sample_lattice(const fe_model *M, const fe_map *mp, const double *Eelem, const uint8_t *empty,
                       float *values, double *max);

/* The same from the tissue that is there: E at the nodes is the volume-
 * weighted mean of the present elements around them (tissue[e] != 0), and a
 * site takes the linear interpolation of its reference element's nodal
 * values over the nodes that have one, so a site in tissue next to a removed
 * element still reads the strain of the tissue around it. Sites in empty
 * cavity sites and outside the mesh get 0. Not normalised: values in J/m^3,
 * *max their maximum. Returns -1 when out of memory. */
int fe_sample_lattice_nodal(const fe_model *M, const fe_map *mp, const double *Eelem, const uint8_t *tissue,
                             const uint8_t *empty, double *values, double *max);

/* The lattice sites of d within radius_mm of the wound centre moved by
 * shift_mm (lattice frame), as a cavity message: a first cavity, or one for
 * tests and benches. c->i owns one block holding i, j and k: free(c->i).
 * Returns -1 when out of memory. */
int fe_lattice_sphere(const bct_domain *d, const double shift_mm[3], double radius_mm, bct_cavity *c);

#endif
