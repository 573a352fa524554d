/* tgf_layer.c - cavity mask and active layer chi_al (thesis eq. 3.2/3.7) on
 * the HCP lattice of eq. 3.1. */
#include "tgf_layer.h"

#include <math.h>
#include <string.h>

/* The initial wound: every site whose centre lies within the sphere. */
static long sphere_mask(const bct_hcp *h, const bct_domain *dom, unsigned char *empty)
{
    double R2 = dom->wound_radius_mm * dom->wound_radius_mm;
    long n = 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                double x[3], d2 = 0;
                bct_hcp_position(h, i, j, k, x);
                for (int a = 0; a < 3; a++)
                    d2 += (x[a] - dom->wound_center_mm[a]) * (x[a] - dom->wound_center_mm[a]);
                empty[bct_hcp_index(h, i, j, k)] = d2 <= R2;
                n += d2 <= R2;
            }
    return n;
}

long tgf_cavity_mask(const bct_hcp *h, const bct_domain *dom, const bct_cavity *cav,
                     unsigned char *empty, bct_error *err)
{
    memset(empty, 0, h->n);
    if (!cav)
        return sphere_mask(h, dom, empty);
    if (cav->dims[0] != h->nx || cav->dims[1] != h->ny || cav->dims[2] != h->nz)
        return bct_error_set(err, "tgf-implicit: cavity.dims = %dx%dx%d does not match the domain lattice %dx%dx%d",
                             cav->dims[0], cav->dims[1], cav->dims[2], h->nx, h->ny, h->nz);
    /* 0 means "not filled in" by a producer that only sends sites. */
    if (cav->site_radius_mm != 0 && fabs(cav->site_radius_mm - h->r) > 1e-9 * h->r)
        return bct_error_set(err, "tgf-implicit: cavity.site_radius_mm = %g does not match the domain's site_radius_mm = %g",
                             cav->site_radius_mm, h->r);
    if (cav->n < 0 || (cav->n > 0 && (!cav->i || !cav->j || !cav->k)))
        return bct_error_set(err, "tgf-implicit: cavity.n = %d with missing i/j/k arrays", (int)cav->n);
    long n = 0;
    for (int32_t m = 0; m < cav->n; m++) {
        int i = cav->i[m], j = cav->j[m], k = cav->k[m];
        if (i < 0 || j < 0 || k < 0 || i >= h->nx || j >= h->ny || k >= h->nz)
            return bct_error_set(err, "tgf-implicit: cavity site %d = (%d,%d,%d) lies outside the %dx%dx%d lattice",
                                 (int)m, i, j, k, h->nx, h->ny, h->nz);
        size_t s = bct_hcp_index(h, i, j, k);
        n += !empty[s];
        empty[s] = 1;
    }
    return n;
}

/* An empty site can be nearest to some tissue site only if it touches
 * tissue or the box boundary: otherwise one of its 12 neighbours (all empty)
 * lies closer, because the 12 directions leave no angular gap of 60 degrees
 * or more. So only these "edge" sites need scanning. */
static int is_edge(const bct_hcp *h, const unsigned char *empty, int i, int j, int k)
{
    size_t nb[BCT_HCP_NB];
    int m = bct_hcp_neighbors(h, i, j, k, nb);
    if (m < BCT_HCP_NB)
        return 1;
    for (int q = 0; q < m; q++)
        if (!empty[nb[q]])
            return 1;
    return 0;
}

/* Marks the tissue sites within layer_mm of empty site (i,j,k). */
static void mark_ball(const bct_hcp *h, const unsigned char *empty, double L, int i, int j, int k,
                      unsigned char *chi)
{
    /* Index reach per axis from the spacings of eq. 3.1, +1 for the
     * parity shifts of x and y. */
    int ri = (int)ceil(L / (2.0 * h->r)) + 1;
    int rj = (int)ceil(L / (sqrt(3.0) * h->r)) + 1;
    int rk = (int)ceil(L / (2.0 * sqrt(6.0) / 3.0 * h->r)) + 1;
    double L2 = L * L * (1 + 1e-9), x0[3];
    bct_hcp_position(h, i, j, k, x0);
    for (int c = k - rk; c <= k + rk; c++) {
        if (c < 0 || c >= h->nz)
            continue;
        for (int b = j - rj; b <= j + rj; b++) {
            if (b < 0 || b >= h->ny)
                continue;
            for (int a = i - ri; a <= i + ri; a++) {
                if (a < 0 || a >= h->nx)
                    continue;
                size_t s = bct_hcp_index(h, a, b, c);
                if (empty[s] || chi[s])
                    continue;
                double x[3];
                bct_hcp_position(h, a, b, c, x);
                double d2 = (x[0] - x0[0]) * (x[0] - x0[0]) + (x[1] - x0[1]) * (x[1] - x0[1]) +
                            (x[2] - x0[2]) * (x[2] - x0[2]);
                chi[s] = d2 <= L2;
            }
        }
    }
}

long tgf_active_layer(const bct_hcp *h, const unsigned char *empty, double layer_mm,
                      unsigned char *chi)
{
    memset(chi, 0, h->n);
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++)
                if (empty[bct_hcp_index(h, i, j, k)] && is_edge(h, empty, i, j, k))
                    mark_ball(h, empty, layer_mm, i, j, k, chi);
    long n = 0;
    for (size_t s = 0; s < h->n; s++)
        n += chi[s];
    return n;
}
