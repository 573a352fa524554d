/* tgf_cg.c - matrix-free Jacobi-preconditioned CG on the HCP lattice for
 * the implicit TGF step (thesis eq. 3.2/3.7, see tgf_solver.h). */
#include "tgf_cg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct tgf_cg {
    bct_hcp h;
    int outer_fixed;
    double w;
    unsigned char *empty;
    double *d;                  /* diagonal, 0 on the cavity */
    double *dinv;               /* Jacobi preconditioner 1/d, 0 on the cavity */
    double *r, *z, *p, *q;      /* CG vectors, all sites */
};

tgf_cg *tgf_cg_create(const bct_hcp *h, int outer_fixed)
{
    tgf_cg *g = calloc(1, sizeof *g);
    if (!g)
        return NULL;
    g->h = *h;
    g->outer_fixed = outer_fixed;
    g->empty = calloc(h->n, 1);
    g->d = calloc(h->n, sizeof *g->d), g->dinv = calloc(h->n, sizeof *g->dinv);
    g->r = calloc(h->n, sizeof *g->r), g->z = calloc(h->n, sizeof *g->z);
    g->p = calloc(h->n, sizeof *g->p), g->q = calloc(h->n, sizeof *g->q);
    if (!g->empty || !g->d || !g->dinv || !g->r || !g->z || !g->p || !g->q) {
        tgf_cg_destroy(g);
        return NULL;
    }
    return g;
}

void tgf_cg_set(tgf_cg *g, const unsigned char *empty, double diag, double w)
{
    const bct_hcp *h = &g->h;
    memcpy(g->empty, empty, h->n);
    g->w = w;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                size_t q = bct_hcp_index(h, i, j, k), nb[BCT_HCP_NB];
                if (empty[q]) {
                    g->d[q] = g->dinv[q] = 0.0;
                    continue;
                }
                int m = bct_hcp_neighbors(h, i, j, k, nb), tissue = 0;
                for (int a = 0; a < m; a++)
                    tissue += !empty[nb[a]];
                /* missing neighbours: dropped (no-flux) or held at c = 0 */
                g->d[q] = diag + w * (tissue + (g->outer_fixed ? BCT_HCP_NB - m : 0));
                g->dinv[q] = g->d[q] > 0 ? 1.0 / g->d[q] : 0.0;
            }
}

/* y = A x for x = 0 on the cavity, returning x.y: a cavity neighbour adds
 * nothing, so the sum runs over all in-box neighbours; interior rows use the
 * lattice's index deltas. */
static double apply(const tgf_cg *g, const double *x, double *y)
{
    const bct_hcp *h = &g->h;
    double xy = 0.0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            const long *dl = h->delta[bct_hcp_class(j, k)];
            int inner = j > 0 && k > 0 && j < h->ny - 1 && k < h->nz - 1;
            size_t q0 = bct_hcp_index(h, 0, j, k);
            for (int i = 0; i < h->nx; i++) {
                size_t q = q0 + (size_t)i;
                if (g->empty[q]) {
                    y[q] = 0.0;
                    continue;
                }
                double s = 0.0;
                if (inner && i > 0 && i < h->nx - 1) {
                    const double *xq = x + q;
                    for (int m = 0; m < BCT_HCP_NB; m++)
                        s += xq[dl[m]];
                } else {
                    size_t nb[BCT_HCP_NB];
                    int n = bct_hcp_neighbors(h, i, j, k, nb);
                    for (int m = 0; m < n; m++)
                        s += x[nb[m]];
                }
                y[q] = g->d[q] * x[q] - g->w * s;
                xy += x[q] * y[q];
            }
        }
    return xy;
}

/* Each pass over the vectors does all the work it can: 4 passes per
 * iteration (preconditioner + r.z, direction, operator + p.Ap, update + r.r). */
int tgf_cg_solve(tgf_cg *g, const double *b, double *x, double rtol, long *iters, bct_error *err)
{
    size_t n = g->h.n;
    double *r = g->r, *z = g->z, *p = g->p, *q = g->q, bn = 0.0, rr = 0.0, rz = 0.0;
    for (size_t m = 0; m < n; m++)
        if (g->empty[m])
            x[m] = 0.0;
    apply(g, x, q);
    for (size_t m = 0; m < n; m++) {
        double bm = g->empty[m] ? 0.0 : b[m];
        r[m] = bm - q[m];
        bn += bm * bm, rr += r[m] * r[m];
    }
    double tol2 = rtol * rtol * bn;
    long it = 0, maxit = 10 * (long)n + 100;
    for (; rr > tol2; it++) {
        if (it == maxit || !isfinite(rr))
            return bct_error_set(err, "tgf-implicit: CG did not reach cg_rtol = %g in %ld iterations", rtol, it);
        double rz1 = 0.0;
        for (size_t m = 0; m < n; m++) {
            z[m] = r[m] * g->dinv[m];
            rz1 += r[m] * z[m];
        }
        double beta = it ? rz1 / rz : 0.0;
        for (size_t m = 0; m < n; m++)
            p[m] = it ? z[m] + beta * p[m] : z[m];  /* p is uninitialised at it 0 */
        rz = rz1;
        double pq = apply(g, p, q);
        if (!(pq > 0))          /* A is SPD: only breakdown or NaN input land here */
            return bct_error_set(err, "tgf-implicit: CG breakdown (p'Ap = %g) at iteration %ld", pq, it);
        double alpha = rz / pq;
        rr = 0.0;
        for (size_t m = 0; m < n; m++) {
            x[m] += alpha * p[m], r[m] -= alpha * q[m];
            rr += r[m] * r[m];
        }
    }
    *iters += it;
    return 0;
}

void tgf_cg_destroy(tgf_cg *g)
{
    if (!g)
        return;
    free(g->empty), free(g->d), free(g->dinv);
    free(g->r), free(g->z), free(g->p), free(g->q);
    free(g);
}
