/* cavity.c - the initial wound (sphere or ellipsoid) and the cavity summary of cavity.h. */
#include "cavity.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Inside the ellipsoid of semi-axes ax about c. A sphere keeps the plain
 * |x - c|^2 <= r^2 test, so sphere wounds are bit-identical to before. */
static int inside(const double x[3], const double c[3], const double ax[3])
{
    double q = 0;
    if (ax[0] == ax[1] && ax[1] == ax[2]) {
        for (int a = 0; a < 3; a++)
            q += (x[a] - c[a]) * (x[a] - c[a]);
        return q <= ax[0] * ax[0];
    }
    for (int a = 0; a < 3; a++)
        q += (x[a] - c[a]) * (x[a] - c[a]) / (ax[a] * ax[a]);
    return q <= 1;
}

int bct_cavity_wound(const bct_hcp *h, const double center_mm[3], double radius_mm,
                     size_t **sites, size_t *n, bct_error *err)
{
    const double ax[3] = {radius_mm, radius_mm, radius_mm};
    if (!(radius_mm >= 0))
        return bct_error_set(err, "cavity: wound radius %g mm must be >= 0", radius_mm);
    return bct_cavity_wound_ellipsoid(h, center_mm, ax, sites, n, err);
}

bct_domain bct_domain_cube(int n, double site_radius_mm, double wound_radius_mm)
{
    bct_domain d;
    memset(&d, 0, sizeof d);
    d.nx = d.ny = d.nz = n;
    d.site_radius_mm = site_radius_mm;
    bct_hcp h;
    double ext[3];
    bct_hcp_init(&h, n, n, n, site_radius_mm, NULL);
    bct_hcp_extent(&h, ext);
    for (int a = 0; a < 3; a++)
        d.wound_center_mm[a] = ext[a] / 2;
    d.wound_radius_mm = wound_radius_mm;
    return d;
}

int bct_domain_wound(const bct_hcp *h, const bct_domain *d, size_t **sites, size_t *n, bct_error *err)
{
    if (d->wound_axes_mm[0] > 0 || d->wound_axes_mm[1] > 0 || d->wound_axes_mm[2] > 0)
        return bct_cavity_wound_ellipsoid(h, d->wound_center_mm, d->wound_axes_mm, sites, n, err);
    return bct_cavity_wound(h, d->wound_center_mm, d->wound_radius_mm, sites, n, err);
}

int bct_cavity_wound_ellipsoid(const bct_hcp *h, const double center_mm[3], const double axes_mm[3],
                               size_t **sites, size_t *n, bct_error *err)
{
    for (int a = 0; a < 3; a++)
        if (!(axes_mm[a] >= 0) || (axes_mm[a] == 0 && axes_mm[(a + 1) % 3] != 0))
            return bct_error_set(err, "cavity: wound semi-axes %g, %g, %g mm must be all > 0 (or all 0)",
                                 axes_mm[0], axes_mm[1], axes_mm[2]);
    size_t cap = 1024, m = 0;
    size_t *s = malloc(cap * sizeof *s);
    if (!s)
        return bct_error_set(err, "cavity: out of memory");
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                double x[3];
                bct_hcp_position(h, i, j, k, x);
                if (!inside(x, center_mm, axes_mm))
                    continue;
                if (m == cap) {
                    size_t *t = realloc(s, 2 * cap * sizeof *s);
                    if (!t) {
                        free(s);
                        return bct_error_set(err, "cavity: out of memory");
                    }
                    s = t, cap *= 2;
                }
                s[m++] = bct_hcp_index(h, i, j, k);
            }
    *sites = s;
    *n = m;
    return 0;
}

/* Spacing of the lattice planes along each axis (eq. 3.1). */
static void axis_spacing(const bct_hcp *h, double sp[3])
{
    sp[0] = 2.0 * h->r;
    sp[1] = sqrt(3.0) * h->r;
    sp[2] = 2.0 * sqrt(6.0) / 3.0 * h->r;
}

void bct_cavity_geometry(const bct_hcp *h, const size_t *sites, size_t n, bct_cavity_geom *g)
{
    g->n = n;
    g->volume_mm3 = (double)n * bct_hcp_site_volume(h);
    for (int a = 0; a < 3; a++)
        g->centroid_mm[a] = g->diameters_mm[a] = 0;
    if (n == 0)
        return;
    for (size_t s = 0; s < n; s++) {
        int i, j, k;
        double x[3];
        bct_hcp_ijk(h, sites[s], &i, &j, &k);
        bct_hcp_position(h, i, j, k, x);
        for (int a = 0; a < 3; a++)
            g->centroid_mm[a] += x[a];
    }
    for (int a = 0; a < 3; a++)
        g->centroid_mm[a] /= (double)n;
    /* Diameters: extent of the empty sites in a tube of radius 2r around
     * each axis line through the centroid, plus one plane spacing. */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double tube2 = 4.0 * h->r * h->r * (1 + 1e-9), sp[3];
    for (size_t s = 0; s < n; s++) {
        int i, j, k;
        double x[3], d[3];
        bct_hcp_ijk(h, sites[s], &i, &j, &k);
        bct_hcp_position(h, i, j, k, x);
        for (int a = 0; a < 3; a++)
            d[a] = x[a] - g->centroid_mm[a];
        for (int a = 0; a < 3; a++) {
            int b = (a + 1) % 3, c = (a + 2) % 3;
            if (d[b] * d[b] + d[c] * d[c] > tube2)
                continue;
            lo[a] = fmin(lo[a], x[a]);
            hi[a] = fmax(hi[a], x[a]);
        }
    }
    axis_spacing(h, sp);
    for (int a = 0; a < 3; a++)
        g->diameters_mm[a] = hi[a] >= lo[a] ? hi[a] - lo[a] + sp[a] : 0.0;
}

void bct_cavity_fill(bct_cavity *c, const bct_hcp *h, const size_t *sites, size_t n,
                     int32_t *i, int32_t *j, int32_t *k)
{
    bct_cavity_geom g;
    bct_cavity_geometry(h, sites, n, &g);
    c->dims[0] = h->nx, c->dims[1] = h->ny, c->dims[2] = h->nz;
    c->site_radius_mm = h->r;
    for (int a = 0; a < 3; a++) {
        c->origin_mm[a] = h->origin[a];
        c->centroid_mm[a] = g.centroid_mm[a];
        c->diameters_mm[a] = g.diameters_mm[a];
    }
    c->volume_mm3 = g.volume_mm3;
    c->cells = (int64_t)(h->n - n);
    c->closed = n == 0;
    c->n = (int32_t)n;
    for (size_t s = 0; s < n; s++) {
        int a, b, d;
        bct_hcp_ijk(h, sites[s], &a, &b, &d);
        i[s] = a, j[s] = b, k[s] = d;
    }
    c->i = i, c->j = j, c->k = k;
}

long bct_cavity_mask(const bct_cavity *c, const bct_hcp *h, unsigned char *mask, bct_error *err)
{
    if (c->dims[0] != h->nx || c->dims[1] != h->ny || c->dims[2] != h->nz)
        return bct_error_set(err, "cavity: dims %dx%dx%d differ from the lattice %dx%dx%d",
                             c->dims[0], c->dims[1], c->dims[2], h->nx, h->ny, h->nz);
    for (int32_t s = 0; s < c->n; s++) {
        int i = c->i[s], j = c->j[s], k = c->k[s];
        if (i < 0 || j < 0 || k < 0 || i >= h->nx || j >= h->ny || k >= h->nz)
            return bct_error_set(err, "cavity: site %d (%d,%d,%d) lies outside the lattice",
                                 (int)s, i, j, k);
        mask[bct_hcp_index(h, i, j, k)] = 1;
    }
    return c->n;
}

double bct_seroma_fraction(const bct_domain *d, double t_days)
{
    if (!(d->seroma_fill > 0))
        return 0;
    double f = d->seroma_fill * exp(-t_days / d->seroma_tau_days);
    return f < d->seroma_end_fill ? 0 : f;
}
