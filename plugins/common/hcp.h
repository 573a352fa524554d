/* hcp.h - the hexagonal close-packed lattice of thesis eq. 3.1, shared by the
 * healing, TGF and mechanics plugins so that all of them index sites alike.
 *
 * Site (i,j,k), 0 <= i < nx etc., sits at
 *   origin + r * (2i + (j+k)%2,  sqrt3*(j + (k%2)/3),  2*sqrt6/3 * k)
 * and has linear index i + nx*(j + ny*k). Every interior site has 12
 * neighbours at distance 2r: 6 in its plane, 3 above, 3 below. Which (di,dj,dk)
 * offsets those are depends on the parities of j and k; bct_hcp_init derives
 * them by search rather than trusting a hand-written table. */
#ifndef BCT_HCP_H
#define BCT_HCP_H

#include <stddef.h>
#include <stdint.h>

#define BCT_HCP_NB 12

typedef struct bct_hcp {
    int    nx, ny, nz;
    double r;                       /* site radius, mm */
    double origin[3];               /* mm */
    size_t n;                       /* nx*ny*nz */
    /* Neighbour offsets per parity class c = (j%2) + 2*(k%2). */
    int    off[4][BCT_HCP_NB][3];
    /* The same offsets as linear index deltas (valid for interior sites). */
    long   delta[4][BCT_HCP_NB];
} bct_hcp;

/* Fills h; returns 0, or -1 if a dimension is < 1 or r <= 0. */
int bct_hcp_init(bct_hcp *h, int nx, int ny, int nz, double r, const double origin[3]);

static inline size_t bct_hcp_index(const bct_hcp *h, int i, int j, int k)
{
    return (size_t)i + (size_t)h->nx * ((size_t)j + (size_t)h->ny * (size_t)k);
}

static inline void bct_hcp_ijk(const bct_hcp *h, size_t idx, int *i, int *j, int *k)
{
    *i = (int)(idx % (size_t)h->nx);
    idx /= (size_t)h->nx;
    *j = (int)(idx % (size_t)h->ny);
    *k = (int)(idx / (size_t)h->ny);
}

static inline int bct_hcp_class(int j, int k)
{
    return (j & 1) + 2 * (k & 1);
}

/* Position of site (i,j,k) in mm (eq. 3.1). */
void bct_hcp_position(const bct_hcp *h, int i, int j, int k, double x[3]);

/* Indices of the in-domain neighbours of (i,j,k) into out[12]; returns how
 * many (12 inside, fewer on the boundary of the box). */
int bct_hcp_neighbors(const bct_hcp *h, int i, int j, int k, size_t out[BCT_HCP_NB]);

/* 1 when all 12 neighbours lie inside the box. */
static inline int bct_hcp_interior(const bct_hcp *h, int i, int j, int k)
{
    return i > 0 && j > 0 && k > 0 && i < h->nx - 1 && j < h->ny - 1 && k < h->nz - 1;
}

/* Space taken by one site: 4*sqrt2*r^3 (packing fraction pi/(3*sqrt2)). */
double bct_hcp_site_volume(const bct_hcp *h);

/* Extent of the lattice box in mm along each axis (max position - min). */
void bct_hcp_extent(const bct_hcp *h, double ext[3]);

#endif
