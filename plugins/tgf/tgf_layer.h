/* tgf_layer.h - the geometry the TGF equation needs on the HCP lattice: which
 * sites are empty cavity (no unknown there), and which tissue sites form the
 * active layer chi_al of thesis eq. 3.2/3.7 (within layer_mm of the wound
 * edge). Pure geometry, no solver. */
#ifndef TGF_LAYER_H
#define TGF_LAYER_H

#include "bct_plugin.h"
#include "hcp.h"

/* Fills empty[h->n] (1 = empty cavity site, 0 = tissue) from cav, or, when
 * cav is NULL, from the initial wound sphere of dom (sites whose centre lies
 * within wound_radius_mm of wound_center_mm). Returns the number of empty
 * sites, or -1 with a message naming the field when cav does not match the
 * lattice (dims, site radius, indices out of range). */
long tgf_cavity_mask(const bct_hcp *h, const bct_domain *dom, const bct_cavity *cav,
                     unsigned char *empty, bct_error *err);

/* Fills chi[h->n]: 1 on tissue sites whose distance to the nearest empty
 * site is <= layer_mm, 0 elsewhere (and on empty sites). Returns the number
 * of active-layer sites, or -1 when out of memory. */
long tgf_active_layer(const bct_hcp *h, const unsigned char *empty, double layer_mm,
                      unsigned char *chi);

#endif
