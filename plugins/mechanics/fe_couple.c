/* fe_couple.c - lumpectomy, cavity mapping and strain-energy sampling. */
#include "fe_couple.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int fe_map_init(fe_map *mp, const bct_domain *dom, const double tumour_mm[3], bct_error *err)
{
    if (bct_hcp_init(&mp->hcp, dom->nx, dom->ny, dom->nz, dom->site_radius_mm, dom->origin_mm))
        return bct_error_set(err, "mechanics: invalid healing lattice %dx%dx%d, site radius %g mm", dom->nx, dom->ny,
                             dom->nz, dom->site_radius_mm);
    for (int d = 0; d < 3; d++)
        mp->shift_m[d] = 1e-3 * (tumour_mm[d] - dom->wound_center_mm[d]);
    return 0;
}

void fe_map_site(const fe_map *mp, int i, int j, int k, double x_m[3])
{
    bct_hcp_position(&mp->hcp, i, j, k, x_m);
    for (int d = 0; d < 3; d++)
        x_m[d] = 1e-3 * x_m[d] + mp->shift_m[d];
}

/* Inverts eq. 3.1 approximately, then takes the nearest of the 27 sites
 * around the guess: that is the Voronoi cell. */
long fe_map_nearest(const fe_map *mp, const double x_m[3])
{
    const bct_hcp *h = &mp->hcp;
    double p[3];
    for (int d = 0; d < 3; d++)
        p[d] = (1e3 * (x_m[d] - mp->shift_m[d]) - h->origin[d]) / h->r;
    int k0 = (int)lround(p[2] / (2.0 * sqrt(6.0) / 3.0));
    int j0 = (int)lround(p[1] / sqrt(3.0) - (k0 & 1) / 3.0);
    int i0 = (int)lround((p[0] - ((j0 + k0) & 1)) / 2.0);
    long best = -1;
    double bd = 1e300;
    for (int dk = -1; dk <= 1; dk++)
        for (int dj = -1; dj <= 1; dj++)
            for (int di = -1; di <= 1; di++) {
                int i = i0 + di, j = j0 + dj, k = k0 + dk;
                if (i < 0 || j < 0 || k < 0 || i >= h->nx || j >= h->ny || k >= h->nz)
                    continue;
                double s[3];
                fe_map_site(mp, i, j, k, s);
                double d2 = (s[0] - x_m[0]) * (s[0] - x_m[0]) + (s[1] - x_m[1]) * (s[1] - x_m[1]) +
                            (s[2] - x_m[2]) * (s[2] - x_m[2]);
                if (d2 < bd)
                    bd = d2, best = (long)bct_hcp_index(h, i, j, k);
            }
    /* A point beyond the box's last site by more than a cell is outside. */
    return bd <= 4.0 * 1e-6 * h->r * h->r ? best : -1;
}

long fe_cavity_sphere(fe_model *M, const double c[3], double radius, bct_error *err)
{
    const fe_mesh *m = M->mesh;
    memset(M->active, 1, m->ne);
    if (fe_mesh_locate(m, c) < 0)
        return bct_error_set(err, "mechanics: the cavity centre (%g, %g, %g) mm lies outside the breast tissue",
                             1e3 * c[0], 1e3 * c[1], 1e3 * c[2]);
    long removed = 0;
    for (size_t e = 0; e < m->ne; e++) {
        double x[3];
        fe_mesh_centroid(m, e, x);
        if (hypot(hypot(x[0] - c[0], x[1] - c[1]), x[2] - c[2]) >= radius)
            continue;
        if (m->label[e] == FE_SKIN)
            return bct_error_set(err, "mechanics: the cavity sphere (centre %g, %g, %g mm, radius %g mm) reaches the skin",
                                 1e3 * c[0], 1e3 * c[1], 1e3 * c[2], 1e3 * radius);
        M->active[e] = 0;
        removed++;
    }
    return removed;
}

static uint8_t *empty_mask(const fe_map *mp, const bct_cavity *cav, double centroid[3], bct_error *err)
{
    const bct_hcp *h = &mp->hcp;
    uint8_t *empty = calloc(h->n, 1);
    if (!empty)
        return bct_error_set(err, "mechanics: out of memory for the cavity mask"), NULL;
    memset(centroid, 0, 3 * sizeof(double));
    for (int32_t q = 0; q < cav->n; q++) {
        int i = cav->i[q], j = cav->j[q], k = cav->k[q];
        if (i < 0 || j < 0 || k < 0 || i >= h->nx || j >= h->ny || k >= h->nz) {
            free(empty);
            return bct_error_set(err, "mechanics: cavity site %d (%d, %d, %d) lies outside the %dx%dx%d lattice", q, i,
                                 j, k, h->nx, h->ny, h->nz), NULL;
        }
        empty[bct_hcp_index(h, i, j, k)] = 1;
        double x[3];
        fe_map_site(mp, i, j, k, x);
        for (int d = 0; d < 3; d++)
            centroid[d] += x[d] / cav->n;
    }
    return empty;
}

long fe_cavity_lattice(fe_model *M, const fe_map *mp, const bct_cavity *cav, uint8_t **empty_out, bct_error *err)
{
    const fe_mesh *m = M->mesh;
    double cen[3];
    uint8_t *empty = empty_mask(mp, cav, cen, err);
    if (!empty)
        return -1;
    if (cav->n > 0 && fe_mesh_locate(m, cen) < 0) {
        free(empty);
        return bct_error_set(err, "mechanics: the cavity (%d sites, centroid %g, %g, %g mm in the mesh frame) lies "
                             "outside the breast tissue", cav->n, 1e3 * cen[0], 1e3 * cen[1], 1e3 * cen[2]);
    }
    memset(M->active, 1, m->ne);
    long removed = 0;
    for (size_t e = 0; e < m->ne && cav->n > 0; e++) {
        double x[3];
        fe_mesh_centroid(m, e, x);
        long s = fe_map_nearest(mp, x);
        if (s >= 0 && empty[s])
            M->active[e] = 0, removed++;
    }
    *empty_out = empty;
    return removed;
}

/* Visits every lattice site with the reference element holding its mapped
 * point (-1 outside the mesh or at an empty cavity site); the value the
 * visitor returns goes to out[site], their maximum to *max. */
typedef double (*site_value_fn)(const fe_model *M, long e, const double x[3], void *ctx);

static void visit_sites(const fe_model *M, const fe_map *mp, const uint8_t *empty, site_value_fn fn, void *ctx,
                        double *out, double *max)
{
    const bct_hcp *h = &mp->hcp;
    double mx = 0;
    /* Sites on their own (the visitors only read the model); a maximum
     * does not depend on the order. */
#pragma omp parallel for schedule(static) reduction(max : mx) if ((long)h->n > FE_THREADS_FROM)
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                size_t s = bct_hcp_index(h, i, j, k);
                double x[3];
                fe_map_site(mp, i, j, k, x);
                long e = empty && empty[s] ? -1 : fe_mesh_locate(M->mesh, x);
                out[s] = fn(M, e, x, ctx);
                mx = fmax(mx, out[s]);
            }
    *max = mx;
}

/* The element rule: E of the present element holding the site. */
static double element_value(const fe_model *M, long e, const double x[3], void *ctx)
{
    (void)x;
    return e >= 0 && M->active[e] ? ((const double *)ctx)[e] : 0;
}

void fe_sample_lattice(const fe_model *M, const fe_map *mp, const double *Eelem, const uint8_t *empty,
                       float *values, double *max)
{
    size_t n = mp->hcp.n;
    double *v = malloc(n * sizeof *v), mx;
    if (!v) { /* out of memory: no strain rather than a crash */
        memset(values, 0, n * sizeof *values);
        *max = 0;
        return;
    }
    visit_sites(M, mp, empty, element_value, (void *)Eelem, v, &mx);
    for (size_t s = 0; s < n; s++) /* float first, then / max: the rounding of the first version */
        values[s] = mx > 0 ? (float)((float)v[s] / mx) : (float)v[s];
    free(v);
    *max = mx;
}

/* Nodal E: volume-weighted mean over the present tissue elements; wsum[a]
 * = 0 marks a node without tissue. Caller frees both (NULL: no memory). */
static double *nodal_energy(const fe_model *M, const double *Eelem, const uint8_t *tissue, double **wsum)
{
    const fe_mesh *m = M->mesh;
    double *En = calloc(m->nn, sizeof *En), *w = calloc(m->nn, sizeof *w);
    if (!En || !w) {
        free(En), free(w);
        return NULL;
    }
    for (size_t e = 0; e < m->ne; e++)
        if (tissue[e])
            for (int a = 0; a < 4; a++) {
                int32_t n = m->tet[4 * e + a];
                En[n] += M->Vref[e] * Eelem[e], w[n] += M->Vref[e];
            }
    for (size_t n = 0; n < m->nn; n++)
        if (w[n] > 0)
            En[n] /= w[n];
    *wsum = w;
    return En;
}

/* Linear interpolation in reference element e at x over its nodes that
 * have a value (weights renormalised); 0 when none has. */
static double interpolate(const fe_mesh *m, size_t e, const double x[3], const double *En, const double *w)
{
    double X[4][3], dN[4][3], N[4], sum = 0, v = 0;
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++)
            X[a][d] = m->X[3 * (size_t)m->tet[4 * e + a] + d];
    fe_tet_geometry(X, dN);
    for (int a = 0; a < 4; a++) {
        N[a] = a == 0;
        for (int d = 0; d < 3; d++)
            N[a] += dN[a][d] * (x[d] - X[0][d]);
        N[a] = fmax(0, N[a]);
    }
    for (int a = 0; a < 4; a++)
        if (w[m->tet[4 * e + a]] > 0)
            sum += N[a], v += N[a] * En[m->tet[4 * e + a]];
    if (sum > 0)
        return v / sum;
    for (int a = 0; a < 4; a++) /* the site sits on the face of the nodes without a value */
        if (w[m->tet[4 * e + a]] > 0)
            sum += 1, v += En[m->tet[4 * e + a]];
    return sum > 0 ? v / sum : 0;
}

typedef struct nodal_ctx {
    const double *En, *w;
} nodal_ctx;

static double nodal_value(const fe_model *M, long e, const double x[3], void *ctx)
{
    const nodal_ctx *c = ctx;
    return e >= 0 ? interpolate(M->mesh, (size_t)e, x, c->En, c->w) : 0;
}

int fe_sample_lattice_nodal(const fe_model *M, const fe_map *mp, const double *Eelem, const uint8_t *tissue,
                            const uint8_t *empty, double *values, double *max)
{
    double *w, *En = nodal_energy(M, Eelem, tissue, &w);
    if (!En)
        return -1;
    nodal_ctx c = {En, w};
    visit_sites(M, mp, empty, nodal_value, &c, values, max);
    free(En), free(w);
    return 0;
}

int fe_lattice_sphere(const bct_domain *d, const double shift_mm[3], double radius_mm, bct_cavity *c)
{
    bct_hcp h;
    memset(c, 0, sizeof *c);
    if (bct_hcp_init(&h, d->nx, d->ny, d->nz, d->site_radius_mm, d->origin_mm))
        return -1;
    c->i = malloc(3 * h.n * sizeof(int32_t));
    if (!c->i)
        return -1;
    c->j = c->i + h.n, c->k = c->i + 2 * h.n;
    c->dims[0] = d->nx, c->dims[1] = d->ny, c->dims[2] = d->nz;
    c->site_radius_mm = d->site_radius_mm;
    for (int k = 0; k < d->nz; k++)
        for (int j = 0; j < d->ny; j++)
            for (int i = 0; i < d->nx; i++) {
                double x[3], r2 = 0;
                bct_hcp_position(&h, i, j, k, x);
                for (int a = 0; a < 3; a++) {
                    double dx = x[a] - d->wound_center_mm[a] - (shift_mm ? shift_mm[a] : 0);
                    r2 += dx * dx;
                }
                if (r2 < radius_mm * radius_mm)
                    c->i[c->n] = i, c->j[c->n] = j, c->k[c->n] = k, c->n++;
            }
    return 0;
}
