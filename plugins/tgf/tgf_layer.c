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
        if (bct_domain_wound(h, dom, &sites, &n, err))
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

/* The active layer works on a copy of the mask padded by the ball's index
 * reach on every side, so that neither the edge test nor the ball marking
 * needs a bounds check: each is a list of fixed index deltas. */
enum { CELL_TISSUE = 0, CELL_EMPTY = 1, CELL_OUTSIDE = 2, CELL_NEAR = 4 };

typedef struct grid {
    int m[3];                   /* margin per axis */
    long P[3];                  /* padded dims */
    unsigned char *cell;        /* CELL_* bits, padded */
} grid;

static long gidx(const grid *g, int i, int j, int k)
{
    return (i + g->m[0]) + g->P[0] * ((j + g->m[1]) + g->P[1] * (long)(k + g->m[2]));
}

static long gdelta(const grid *g, int di, int dj, int dk)
{
    return di + g->P[0] * (dj + g->P[1] * (long)dk);
}

/* Index reach of the ball of radius L per axis, from the spacings of eq.
 * 3.1, +1 for the parity shifts of x and y. */
static void ball_reach(const bct_hcp *h, double L, int reach[3])
{
    reach[0] = (int)ceil(L / (2.0 * h->r)) + 1;
    reach[1] = (int)ceil(L / (sqrt(3.0) * h->r)) + 1;
    reach[2] = (int)ceil(L / (2.0 * sqrt(6.0) / 3.0 * h->r)) + 1;
}

/* The padded mask: the box holds CELL_EMPTY / CELL_TISSUE, the margin
 * CELL_OUTSIDE. Returns -1 when out of memory. */
static int grid_init(grid *g, const bct_hcp *h, const unsigned char *empty, const int reach[3])
{
    int n[3] = {h->nx, h->ny, h->nz};
    for (int a = 0; a < 3; a++)
        g->m[a] = reach[a], g->P[a] = n[a] + 2L * reach[a];
    g->cell = malloc((size_t)(g->P[0] * g->P[1] * g->P[2]));
    if (!g->cell)
        return -1;
    memset(g->cell, CELL_OUTSIDE, (size_t)(g->P[0] * g->P[1] * g->P[2]));
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            const unsigned char *e = empty + bct_hcp_index(h, 0, j, k);
            unsigned char *c = g->cell + gidx(g, 0, j, k);
            for (int i = 0; i < h->nx; i++)
                c[i] = e[i] ? CELL_EMPTY : CELL_TISSUE;
        }
    return 0;
}

/* The deltas (in g) of the sites within L of a site of parity class
 * c = (j%2) + 2*(k%2): the displacement of eq. 3.1 depends only on the
 * offsets and on c. Returns how many, written to off (malloc'd, caller
 * frees), or -1 when out of memory. */
static int ball_deltas(const bct_hcp *h, const grid *g, double L, int c, long **off)
{
    int ri = g->m[0], rj = g->m[1], rk = g->m[2];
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
                    (*off)[n++] = gdelta(g, di, dj, dk);
            }
    return n;
}

/* An empty site can be nearest to some tissue site only if it touches
 * tissue or the box boundary: otherwise one of its 12 neighbours (all empty)
 * lies closer, because the 12 directions leave no angular gap of 60 degrees
 * or more. So only these "edge" sites need scanning. */
static int is_edge(const unsigned char *cell, const long nb[BCT_HCP_NB])
{
    for (int m = 0; m < BCT_HCP_NB; m++)
        if ((cell[nb[m]] & 3) != CELL_EMPTY)
            return 1;
    return 0;
}

/* Marks CELL_NEAR around every edge site of row (j,k). */
static void mark_row(const bct_hcp *h, grid *g, int j, int k, const long nb[BCT_HCP_NB], const long *off,
                     int noff)
{
    unsigned char *c = g->cell + gidx(g, 0, j, k);
    for (int i = 0; i < h->nx; i++) {
        if ((c[i] & 3) != CELL_EMPTY || !is_edge(c + i, nb))
            continue;
        for (int m = 0; m < noff; m++)
            c[i + off[m]] |= CELL_NEAR;
    }
}

/* chi = 1 on the tissue sites marked near; returns their number. */
static long collect(const bct_hcp *h, const grid *g, unsigned char *chi)
{
    long n = 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            const unsigned char *c = g->cell + gidx(g, 0, j, k);
            unsigned char *x = chi + bct_hcp_index(h, 0, j, k);
            for (int i = 0; i < h->nx; i++) {
                x[i] = c[i] == (CELL_TISSUE | CELL_NEAR);
                n += x[i];
            }
        }
    return n;
}

long tgf_active_layer(const bct_hcp *h, const unsigned char *empty, double layer_mm,
                      unsigned char *chi)
{
    int reach[3], n[4], ok = 1;
    long *off[4] = {NULL}, nb[4][BCT_HCP_NB];
    grid g;
    ball_reach(h, layer_mm, reach);
    if (grid_init(&g, h, empty, reach))
        return -1;
    for (int c = 0; c < 4; c++) {
        ok = ok && (n[c] = ball_deltas(h, &g, layer_mm, c, &off[c])) >= 0;
        for (int m = 0; m < BCT_HCP_NB; m++)
            nb[c][m] = gdelta(&g, h->off[c][m][0], h->off[c][m][1], h->off[c][m][2]);
    }
    long count = -1;
    if (ok) {
        for (int k = 0; k < h->nz; k++)
            for (int j = 0; j < h->ny; j++) {
                int c = bct_hcp_class(j, k);
                mark_row(h, &g, j, k, nb[c], off[c], n[c]);
            }
        count = collect(h, &g, chi);
    }
    for (int c = 0; c < 4; c++)
        free(off[c]);
    free(g.cell);
    return count;
}
