/* tgf_cg.c - matrix-free Jacobi-preconditioned CG on the HCP lattice for
 * the implicit TGF step (thesis eq. 3.2/3.7, see tgf_solver.h).
 *
 * The vectors live on the lattice padded with one layer of ghost sites that
 * always hold 0, so every site has its 12 neighbours at fixed index deltas
 * and the stencil loop has no boundary case. A ghost or cavity neighbour
 * adds 0 to the sum; what the boundary rule changes is only the diagonal. */
#include "tgf_cg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct tgf_cg {
    bct_hcp h;
    int outer_fixed;
    double w;
    long NX, NY;                /* padded dims (nx+2, ny+2) */
    size_t N;                   /* padded site count */
    long delta[4][BCT_HCP_NB];  /* neighbour index deltas in the padded layout */
    unsigned char *tissue;      /* padded; 0 on ghosts and the cavity */
    unsigned char *inbox;       /* padded; how many of a site's 12 neighbours are in the box */
    double *d, *dinv;           /* diagonal and its inverse, 0 off tissue */
    double *x, *r, *p, *q;      /* CG vectors, padded, 0 off tissue */
};

static size_t pad(const tgf_cg *g, int i, int j, int k)
{
    return (size_t)(i + 1) + (size_t)g->NX * ((size_t)(j + 1) + (size_t)g->NY * (size_t)(k + 1));
}

tgf_cg *tgf_cg_create(const bct_hcp *h, int outer_fixed)
{
    tgf_cg *g = calloc(1, sizeof *g);
    if (!g)
        return NULL;
    g->h = *h;
    g->outer_fixed = outer_fixed;
    g->NX = h->nx + 2, g->NY = h->ny + 2;
    g->N = (size_t)g->NX * (size_t)g->NY * (size_t)(h->nz + 2);
    for (int c = 0; c < 4; c++)
        for (int m = 0; m < BCT_HCP_NB; m++)
            g->delta[c][m] = h->off[c][m][0] + g->NX * (h->off[c][m][1] + g->NY * h->off[c][m][2]);
    size_t N = g->N;
    g->tissue = calloc(N, 1), g->inbox = calloc(N, 1);
    g->d = calloc(N, sizeof *g->d), g->dinv = calloc(N, sizeof *g->dinv);
    g->x = calloc(N, sizeof *g->x), g->r = calloc(N, sizeof *g->r);
    g->p = calloc(N, sizeof *g->p), g->q = calloc(N, sizeof *g->q);
    if (!g->tissue || !g->inbox || !g->d || !g->dinv || !g->x || !g->r || !g->p || !g->q) {
        tgf_cg_destroy(g);
        return NULL;
    }
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                size_t nb[BCT_HCP_NB];
                g->inbox[pad(g, i, j, k)] = (unsigned char)bct_hcp_neighbors(h, i, j, k, nb);
            }
    return g;
}

void tgf_cg_set(tgf_cg *g, const unsigned char *empty, double diag, double w)
{
    const bct_hcp *h = &g->h;
    g->w = w;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++)
                g->tissue[pad(g, i, j, k)] = !empty[bct_hcp_index(h, i, j, k)];
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            const long *dl = g->delta[bct_hcp_class(j, k)];
            size_t q0 = pad(g, 0, j, k);
            for (size_t q = q0; q < q0 + (size_t)h->nx; q++) {
                g->d[q] = g->dinv[q] = 0.0;
                if (!g->tissue[q])
                    continue;
                int tissue = 0;     /* ghosts are not tissue */
                for (int m = 0; m < BCT_HCP_NB; m++)
                    tissue += g->tissue[(long)q + dl[m]];
                /* missing neighbours: dropped (no-flux) or held at c = 0 */
                g->d[q] = diag + w * (tissue + (g->outer_fixed ? BCT_HCP_NB - g->inbox[q] : 0));
                g->dinv[q] = g->d[q] > 0 ? 1.0 / g->d[q] : 0.0;
            }
        }
}

/* y = A x on the tissue sites (x = 0 elsewhere), returning x.y. */
static double apply(const tgf_cg *g, const double *x, double *y)
{
    const bct_hcp *h = &g->h;
    double xy = 0.0, w = g->w;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            const long *dl = g->delta[bct_hcp_class(j, k)];
            size_t q0 = pad(g, 0, j, k);
            for (size_t q = q0; q < q0 + (size_t)h->nx; q++) {
                if (!g->tissue[q]) {
                    y[q] = 0.0;
                    continue;
                }
                const double *xq = x + q;
                double s = xq[dl[0]] + xq[dl[1]] + xq[dl[2]] + xq[dl[3]] + xq[dl[4]] + xq[dl[5]] +
                           xq[dl[6]] + xq[dl[7]] + xq[dl[8]] + xq[dl[9]] + xq[dl[10]] + xq[dl[11]];
                y[q] = g->d[q] * x[q] - w * s;
                xy += x[q] * y[q];
            }
        }
    return xy;
}

/* Lattice layout <-> padded layout; off-tissue entries are 0. */
static void gather(const tgf_cg *g, const double *v, double *V)
{
    const bct_hcp *h = &g->h;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                size_t P = pad(g, i, j, k);
                V[P] = g->tissue[P] ? v[bct_hcp_index(h, i, j, k)] : 0.0;
            }
}

static void scatter(const tgf_cg *g, const double *V, double *v)
{
    const bct_hcp *h = &g->h;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++)
                v[bct_hcp_index(h, i, j, k)] = V[pad(g, i, j, k)];
}

/* Each pass over the vectors does all the work it can: 3 per iteration
 * (direction from the preconditioned residual, operator + p.Ap, update +
 * r.r + r.z), so z = D^-1 r is never stored. */
int tgf_cg_solve(tgf_cg *g, const double *b, double *x, double rtol, long *iters, bct_error *err)
{
    size_t N = g->N;
    const double *dinv = g->dinv;
    double *X = g->x, *r = g->r, *p = g->p, *q = g->q, bn = 0.0, rr = 0.0, rz = 0.0;
    gather(g, x, X);
    gather(g, b, r);            /* r = b for now */
    apply(g, X, q);
    for (size_t m = 0; m < N; m++) {
        bn += r[m] * r[m];
        r[m] -= q[m];
        rr += r[m] * r[m], rz += r[m] * r[m] * dinv[m];
    }
    double tol2 = rtol * rtol * bn, beta = 0.0;
    long it = 0, maxit = 10 * (long)g->h.n + 100;
    for (; rr > tol2; it++) {
        if (it == maxit || !isfinite(rr))
            return bct_error_set(err, "tgf-implicit: CG did not reach cg_rtol = %g in %ld iterations", rtol, it);
        if (it == 0)            /* p holds stale data before the first iteration */
            for (size_t m = 0; m < N; m++)
                p[m] = r[m] * dinv[m];
        else
            for (size_t m = 0; m < N; m++)
                p[m] = r[m] * dinv[m] + beta * p[m];
        double pq = apply(g, p, q);
        if (!(pq > 0))          /* A is SPD: only breakdown or NaN input land here */
            return bct_error_set(err, "tgf-implicit: CG breakdown (p'Ap = %g) at iteration %ld", pq, it);
        double alpha = rz / pq, rz1 = 0.0;
        rr = 0.0;
        for (size_t m = 0; m < N; m++) {
            X[m] += alpha * p[m], r[m] -= alpha * q[m];
            rr += r[m] * r[m], rz1 += r[m] * r[m] * dinv[m];
        }
        beta = rz1 / rz, rz = rz1;
    }
    scatter(g, X, x);
    *iters += it;
    return 0;
}

void tgf_cg_destroy(tgf_cg *g)
{
    if (!g)
        return;
    free(g->tissue), free(g->inbox), free(g->d), free(g->dinv);
    free(g->x), free(g->r), free(g->p), free(g->q);
    free(g);
}
