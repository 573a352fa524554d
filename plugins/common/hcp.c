/* hcp.c - HCP lattice geometry (thesis eq. 3.1) and its neighbour offsets. */
#include "hcp.h"

#include <math.h>

void bct_hcp_position(const bct_hcp *h, int i, int j, int k, double x[3])
{
    x[0] = h->origin[0] + h->r * (2.0 * i + ((j + k) % 2));
    x[1] = h->origin[1] + h->r * sqrt(3.0) * (j + (k % 2) / 3.0);
    x[2] = h->origin[2] + h->r * 2.0 * sqrt(6.0) / 3.0 * k;
}

/* For a reference site of parity class (pj, pk), keep every offset within
 * +-2 whose site lies at exactly 2r: eq. 3.1 then yields the 12 neighbours. */
static int derive_offsets(bct_hcp *h, int pj, int pk, int off[BCT_HCP_NB][3])
{
    int j0 = 2 + pj, k0 = 2 + pk, n = 0; /* away from 0 so j0+dj >= 0 */
    double x0[3];
    bct_hcp_position(h, 2, j0, k0, x0);
    for (int dk = -2; dk <= 2; dk++)
        for (int dj = -2; dj <= 2; dj++)
            for (int di = -2; di <= 2; di++) {
                double x[3];
                bct_hcp_position(h, 2 + di, j0 + dj, k0 + dk, x);
                double d = sqrt((x[0] - x0[0]) * (x[0] - x0[0]) + (x[1] - x0[1]) * (x[1] - x0[1]) +
                                (x[2] - x0[2]) * (x[2] - x0[2]));
                if (fabs(d - 2.0 * h->r) < 1e-9 * h->r) {
                    if (n == BCT_HCP_NB)
                        return -1;
                    off[n][0] = di, off[n][1] = dj, off[n][2] = dk;
                    n++;
                }
            }
    return n == BCT_HCP_NB ? 0 : -1;
}

int bct_hcp_init(bct_hcp *h, int nx, int ny, int nz, double r, const double origin[3])
{
    if (nx < 1 || ny < 1 || nz < 1 || !(r > 0))
        return -1;
    h->nx = nx, h->ny = ny, h->nz = nz;
    h->r = r;
    for (int a = 0; a < 3; a++)
        h->origin[a] = origin ? origin[a] : 0.0;
    h->n = (size_t)nx * ny * nz;
    for (int c = 0; c < 4; c++) {
        if (derive_offsets(h, c & 1, c >> 1, h->off[c]))
            return -1;
        for (int m = 0; m < BCT_HCP_NB; m++)
            h->delta[c][m] = h->off[c][m][0] + (long)nx * (h->off[c][m][1] + (long)ny * h->off[c][m][2]);
    }
    return 0;
}

int bct_hcp_neighbors(const bct_hcp *h, int i, int j, int k, size_t out[BCT_HCP_NB])
{
    int c = bct_hcp_class(j, k), n = 0;
    for (int m = 0; m < BCT_HCP_NB; m++) {
        int a = i + h->off[c][m][0], b = j + h->off[c][m][1], d = k + h->off[c][m][2];
        if (a < 0 || b < 0 || d < 0 || a >= h->nx || b >= h->ny || d >= h->nz)
            continue;
        out[n++] = bct_hcp_index(h, a, b, d);
    }
    return n;
}

double bct_hcp_site_volume(const bct_hcp *h)
{
    return 4.0 * sqrt(2.0) * h->r * h->r * h->r;
}

void bct_hcp_extent(const bct_hcp *h, double ext[3])
{
    ext[0] = h->r * (2.0 * (h->nx - 1) + 1.0);
    ext[1] = h->r * sqrt(3.0) * ((h->ny - 1) + 1.0 / 3.0);
    ext[2] = h->r * 2.0 * sqrt(6.0) / 3.0 * (h->nz - 1);
}
