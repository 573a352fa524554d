/* sample.c - bct_grid values at HCP lattice sites (direct or trilinear). */
#include "sample.h"

#include <math.h>

int bct_sample_check(const bct_grid *g, const char *what, bct_error *err)
{
    if (!g->values)
        return bct_error_set(err, "%s: grid has no values", what);
    if (g->nx < 1 || g->ny < 1 || g->nz < 1)
        return bct_error_set(err, "%s: grid dims %dx%dx%d must be >= 1", what, g->nx, g->ny, g->nz);
    if (g->layout == BCT_GRID_LATTICE)
        return 0;
    if (g->layout != BCT_GRID_REGULAR)
        return bct_error_set(err, "%s: unknown grid layout %d", what, g->layout);
    for (int a = 0; a < 3; a++)
        if (!(g->spacing_mm[a] > 0))
            return bct_error_set(err, "%s: grid spacing_mm[%d] = %g must be > 0", what, a,
                                 g->spacing_mm[a]);
    return 0;
}

static float lattice_value(const bct_grid *g, int i, int j, int k)
{
    int a = i - g->offset[0], b = j - g->offset[1], c = k - g->offset[2];
    if (a < 0 || b < 0 || c < 0 || a >= g->nx || b >= g->ny || c >= g->nz)
        return 0.0f;
    return g->values[(size_t)a + (size_t)g->nx * ((size_t)b + (size_t)g->ny * (size_t)c)];
}

/* Cell index and weight of coordinate t along an axis of n points, clamped. */
static void axis_locate(double t, int n, int *i0, double *w)
{
    if (n == 1 || t <= 0) {
        *i0 = 0, *w = 0;
        return;
    }
    if (t >= n - 1) {
        *i0 = n - 2, *w = 1;
        return;
    }
    *i0 = (int)floor(t);
    *w = t - *i0;
}

static float regular_value(const bct_grid *g, const double x[3])
{
    int n[3] = {g->nx, g->ny, g->nz}, i0[3];
    double w[3];
    for (int a = 0; a < 3; a++)
        axis_locate((x[a] - g->origin_mm[a]) / g->spacing_mm[a], n[a], &i0[a], &w[a]);
    double v = 0;
    for (int c = 0; c < 8; c++) {
        int id[3];
        double wt = 1;
        for (int a = 0; a < 3; a++) {
            int up = (c >> a) & 1;
            id[a] = i0[a] + (n[a] > 1 ? up : 0);
            wt *= up ? w[a] : 1 - w[a];
        }
        if (wt == 0)
            continue;
        v += wt * g->values[(size_t)id[0] + (size_t)g->nx * ((size_t)id[1] + (size_t)g->ny * (size_t)id[2])];
    }
    return (float)v;
}

float bct_sample_site(const bct_grid *g, const bct_hcp *h, int i, int j, int k)
{
    if (g->layout == BCT_GRID_LATTICE)
        return lattice_value(g, i, j, k);
    double x[3];
    bct_hcp_position(h, i, j, k, x);
    return regular_value(g, x);
}

float bct_grid_max(const bct_grid *g)
{
    size_t n = (size_t)g->nx * g->ny * g->nz;
    float m = 0;
    for (size_t s = 0; s < n; s++)
        if (g->values[s] > m)
            m = g->values[s];
    return m;
}

int bct_sample_lattice(const bct_grid *g, const bct_hcp *h, int normalise, float *out,
                       const char *what, bct_error *err)
{
    if (bct_sample_check(g, what, err))
        return -1;
    float m = 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                float v = bct_sample_site(g, h, i, j, k);
                out[bct_hcp_index(h, i, j, k)] = v;
                if (v > m)
                    m = v;
            }
    if (normalise && m > 0)
        for (size_t s = 0; s < h->n; s++)
            out[s] /= m;
    return 0;
}
