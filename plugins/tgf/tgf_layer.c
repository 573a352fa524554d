/* tgf_layer.c - cavity mask and active layer chi_al (thesis eq. 3.2/3.7) on
 * the HCP lattice of eq. 3.1. */
#include "tgf_layer.h"

#include "cavity.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Prefixes the shared library's message with the plugin's name. */
static long named(bct_error *err)
{
    if (err) {
        char msg[sizeof err->msg];
        memcpy(msg, err->msg, sizeof msg);
        bct_error_set(err, "tgf-implicit: %.1000s", msg);
    }
    return -1;
}

static long count(const bct_hcp *h, const unsigned char *empty)
{
    long n = 0;
    for (size_t q = 0; q < h->n; q++)
        n += empty[q];
    return n;
}

/* Cavity sites come from the shared definitions in plugins/common/cavity.h
 * (the same initial sphere and site lists as the healing CA). */
long tgf_cavity_mask(const bct_hcp *h, const bct_domain *dom, const bct_cavity *cav,
                     unsigned char *empty, bct_error *err)
{
    memset(empty, 0, h->n);
    if (!cav) {
        size_t *sites = NULL, n = 0;
        if (bct_cavity_wound(h, dom->wound_center_mm, dom->wound_radius_mm, &sites, &n, err))
            return named(err);
        for (size_t m = 0; m < n; m++)
            empty[sites[m]] = 1;
        free(sites);
        return (long)n;
    }
    /* 0 means "not filled in" by a producer that only sends sites. */
    if (cav->site_radius_mm != 0 && fabs(cav->site_radius_mm - h->r) > 1e-9 * h->r)
        return bct_error_set(err, "tgf-implicit: cavity.site_radius_mm = %g does not match the domain's site_radius_mm = %g",
                             cav->site_radius_mm, h->r);
    if (cav->n < 0 || (cav->n > 0 && (!cav->i || !cav->j || !cav->k)))
        return bct_error_set(err, "tgf-implicit: cavity.n = %d with missing i/j/k arrays", (int)cav->n);
    if (bct_cavity_mask(cav, h, empty, err) < 0)
        return named(err);
    return count(h, empty);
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

/* The offsets (di,dj,dk) of the sites within L of a site of parity class
 * c = (j%2) + 2*(k%2): the displacement of eq. 3.1 depends only on them and
 * on c. Returns how many, written to off (malloc'd, caller frees). */
static int ball_offsets(const bct_hcp *h, double L, int c, int (**off)[3])
{
    /* Index reach per axis from the spacings of eq. 3.1, +1 for the
     * parity shifts of x and y. */
    int ri = (int)ceil(L / (2.0 * h->r)) + 1;
    int rj = (int)ceil(L / (sqrt(3.0) * h->r)) + 1;
    int rk = (int)ceil(L / (2.0 * sqrt(6.0) / 3.0 * h->r)) + 1;
    int n = 0, j0 = 2 * rj + (c & 1), k0 = 2 * rk + (c >> 1);
    double L2 = L * L * (1 + 1e-9), x0[3];
    *off = malloc((size_t)(2 * ri + 1) * (2 * rj + 1) * (2 * rk + 1) * sizeof **off);
    if (!*off)
        return -1;
    bct_hcp_position(h, ri, j0, k0, x0);
    for (int dk = -rk; dk <= rk; dk++)
        for (int dj = -rj; dj <= rj; dj++)
            for (int di = -ri; di <= ri; di++) {
                double x[3];
                bct_hcp_position(h, ri + di, j0 + dj, k0 + dk, x);
                double d2 = (x[0] - x0[0]) * (x[0] - x0[0]) + (x[1] - x0[1]) * (x[1] - x0[1]) +
                            (x[2] - x0[2]) * (x[2] - x0[2]);
                if (d2 <= L2 && (di || dj || dk))
                    (*off)[n][0] = di, (*off)[n][1] = dj, (*off)[n][2] = dk, n++;
            }
    return n;
}

/* Marks the tissue sites among the n offsets off around (i,j,k). */
static void mark_ball(const bct_hcp *h, const unsigned char *empty, int (*off)[3], int n,
                      int i, int j, int k, unsigned char *chi)
{
    for (int m = 0; m < n; m++) {
        int a = i + off[m][0], b = j + off[m][1], c = k + off[m][2];
        if (a < 0 || b < 0 || c < 0 || a >= h->nx || b >= h->ny || c >= h->nz)
            continue;
        size_t s = bct_hcp_index(h, a, b, c);
        if (!empty[s])
            chi[s] = 1;
    }
}

long tgf_active_layer(const bct_hcp *h, const unsigned char *empty, double layer_mm,
                      unsigned char *chi)
{
    int (*off[4])[3] = {NULL}, n[4];
    memset(chi, 0, h->n);
    for (int c = 0; c < 4; c++)
        if ((n[c] = ball_offsets(h, layer_mm, c, &off[c])) < 0) {
            for (int q = 0; q < c; q++)
                free(off[q]);
            return -1;
        }
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            int c = bct_hcp_class(j, k);
            for (int i = 0; i < h->nx; i++)
                if (empty[bct_hcp_index(h, i, j, k)] && is_edge(h, empty, i, j, k))
                    mark_ball(h, empty, off[c], n[c], i, j, k, chi);
        }
    for (int c = 0; c < 4; c++)
        free(off[c]);
    long m = 0;
    for (size_t s = 0; s < h->n; s++)
        m += chi[s];
    return m;
}
