/* tgf_cg.c - matrix-free Jacobi-preconditioned CG on the HCP lattice for
 * the implicit TGF step (thesis eq. 3.2/3.7, see tgf_solver.h).
 *
 * The vectors live on the lattice padded with one layer of ghost sites that
 * always hold 0, so every site has its 12 neighbours at fixed index deltas
 * and the stencil loop has no boundary case. A ghost or cavity neighbour
 * adds 0 to the sum; what the boundary rule changes is only the diagonal.
 *
 * Speed (plugins/tgf/README.md, "Solvers and speed"): the loops run over
 * runs of consecutive tissue sites in a lattice row, so they skip the cavity
 * and the ghosts without a test per site; the diagonal is a table indexed by
 * a site's neighbour count, so a cavity change updates counts around the
 * changed sites only; and an iteration makes two passes over the vectors
 * instead of three (see iterate()). */
#include "tgf_cg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Consecutive tissue sites of one lattice row: padded start q, lattice
 * start s, length n, parity class c (which fixes the stencil deltas). */
typedef struct tgf_run {
    long q, s;
    int n, c;
} tgf_run;

struct tgf_cg {
    bct_hcp h;
    double w;
    long NX, NY;                /* padded dims (nx+2, ny+2) */
    size_t N;                   /* padded site count */
    long delta[4][BCT_HCP_NB];  /* neighbour index deltas in the padded layout */
    long reach;                 /* largest |delta| */
    int have;                   /* the mask has been set once */
    unsigned char *tissue;      /* padded; 0 on ghosts and the cavity */
    unsigned char *cnt;         /* padded; diagonal class: tissue neighbours [+ outside-box ones if fixed] */
    double dtab[BCT_HCP_NB + 1], dinvtab[BCT_HCP_NB + 1]; /* A_ii and 1/A_ii by cnt */
    tgf_run *run;
    size_t nrun, caprun;
    long unknowns;
    double *x, *r, *p, *q;      /* CG vectors, padded, 0 off tissue */
};

static size_t pad(const tgf_cg *g, int i, int j, int k)
{
    return (size_t)(i + 1) + (size_t)g->NX * ((size_t)(j + 1) + (size_t)g->NY * (size_t)(k + 1));
}

/* Padded deltas of the lattice's neighbour offsets, and their reach. */
static void set_deltas(tgf_cg *g)
{
    const bct_hcp *h = &g->h;
    for (int c = 0; c < 4; c++)
        for (int m = 0; m < BCT_HCP_NB; m++) {
            long d = h->off[c][m][0] + g->NX * (h->off[c][m][1] + g->NY * h->off[c][m][2]);
            g->delta[c][m] = d;
            g->reach = labs(d) > g->reach ? labs(d) : g->reach;
        }
}

/* With outer = fixed a missing box neighbour counts as a site at c = 0, so
 * it adds w to the diagonal from the start: cnt begins at that number. */
static void init_counts(tgf_cg *g, int outer_fixed)
{
    const bct_hcp *h = &g->h;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                size_t nb[BCT_HCP_NB];
                int in = bct_hcp_neighbors(h, i, j, k, nb);
                g->cnt[pad(g, i, j, k)] = (unsigned char)(outer_fixed ? BCT_HCP_NB - in : 0);
            }
}

tgf_cg *tgf_cg_create(const bct_hcp *h, int outer_fixed)
{
    tgf_cg *g = calloc(1, sizeof *g);
    if (!g)
        return NULL;
    g->h = *h;
    g->NX = h->nx + 2, g->NY = h->ny + 2;
    g->N = (size_t)g->NX * (size_t)g->NY * (size_t)(h->nz + 2);
    set_deltas(g);
    size_t N = g->N;
    g->tissue = calloc(N, 1), g->cnt = calloc(N, 1);
    g->x = calloc(N, sizeof *g->x), g->r = calloc(N, sizeof *g->r);
    g->p = calloc(N, sizeof *g->p), g->q = calloc(N, sizeof *g->q);
    if (!g->tissue || !g->cnt || !g->x || !g->r || !g->p || !g->q) {
        tgf_cg_destroy(g);
        return NULL;
    }
    init_counts(g, outer_fixed);
    return g;
}

/* Site P turns tissue (t = 1) or cavity (t = 0): its neighbours' counts
 * follow, and a cavity site must read as 0 in x and p for the stencil. */
static void flip(tgf_cg *g, size_t P, int c, int t)
{
    g->tissue[P] = (unsigned char)t;
    for (int m = 0; m < BCT_HCP_NB; m++)
        g->cnt[(long)P + g->delta[c][m]] += t ? 1 : -1;   /* ghosts' counts are never read */
    if (!t)
        g->x[P] = g->p[P] = 0.0;
}

/* Flips the sites whose state differs from empty; returns how many. */
static long update_mask(tgf_cg *g, const unsigned char *empty)
{
    const bct_hcp *h = &g->h;
    long flips = 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            const unsigned char *e = empty + bct_hcp_index(h, 0, j, k);
            size_t P0 = pad(g, 0, j, k);
            int c = bct_hcp_class(j, k);
            for (int i = 0; i < h->nx; i++)
                if (g->tissue[P0 + i] == e[i]) {  /* tissue == empty: differs */
                    flip(g, P0 + i, c, !e[i]);
                    flips++;
                }
        }
    return flips;
}

static int push_run(tgf_cg *g, tgf_run r)
{
    if (g->nrun == g->caprun) {
        size_t cap = g->caprun ? 2 * g->caprun : 1024;
        tgf_run *nr = realloc(g->run, cap * sizeof *nr);
        if (!nr)
            return -1;
        g->run = nr, g->caprun = cap;
    }
    g->run[g->nrun++] = r;
    g->unknowns += r.n;
    return 0;
}

/* The tissue runs in increasing padded index (iterate() relies on it). */
static int build_runs(tgf_cg *g)
{
    const bct_hcp *h = &g->h;
    g->nrun = 0, g->unknowns = 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            size_t P0 = pad(g, 0, j, k), S0 = bct_hcp_index(h, 0, j, k);
            for (int i = 0; i < h->nx;) {
                if (!g->tissue[P0 + i]) {
                    i++;
                    continue;
                }
                int i0 = i;
                while (i < h->nx && g->tissue[P0 + i])
                    i++;
                tgf_run r = {(long)(P0 + i0), (long)(S0 + i0), i - i0, bct_hcp_class(j, k)};
                if (push_run(g, r))
                    return -1;
            }
        }
    return 0;
}

int tgf_cg_set(tgf_cg *g, const unsigned char *empty, double diag, double w)
{
    g->w = w;
    for (int m = 0; m <= BCT_HCP_NB; m++) {
        g->dtab[m] = diag + w * m;
        g->dinvtab[m] = g->dtab[m] > 0 ? 1.0 / g->dtab[m] : 0.0;
    }
    if (update_mask(g, empty) == 0 && g->have)
        return 0;
    g->have = 1;
    return build_runs(g);
}

long tgf_cg_unknowns(const tgf_cg *g)
{
    return g->unknowns;
}

/* (A x)_q on tissue site q of a run of class c (x = 0 off tissue). */
static inline double stencil(const tgf_cg *g, const double *x, long q, int c)
{
    const long *dl = g->delta[c];
    const double *xq = x + q;
    /* summed as a tree: a chain of 11 dependent adds would be the loop's
     * critical path */
    double s = ((xq[dl[0]] + xq[dl[1]]) + (xq[dl[2]] + xq[dl[3]])) +
               ((xq[dl[4]] + xq[dl[5]]) + (xq[dl[6]] + xq[dl[7]])) +
               ((xq[dl[8]] + xq[dl[9]]) + (xq[dl[10]] + xq[dl[11]]));
    return g->dtab[g->cnt[q]] * xq[0] - g->w * s;
}

/* y = A x over run u, returning its part of x.y. */
static double apply_run(const tgf_cg *g, const tgf_run *u, const double *x, double *y)
{
    double xy = 0.0;
    for (long q = u->q; q < u->q + u->n; q++) {
        y[q] = stencil(g, x, q, u->c);
        xy += x[q] * y[q];
    }
    return xy;
}

/* Copies x of the lattice layout into the padded X on the tissue runs (the
 * rest of X is 0 already), then r = b - A X; returns |b|^2, r.r, r.z. */
static void residual(tgf_cg *g, const double *b, const double *x, double *bb, double *rr, double *rz)
{
    for (size_t u = 0; u < g->nrun; u++)
        memcpy(g->x + g->run[u].q, x + g->run[u].s, (size_t)g->run[u].n * sizeof *x);
    double sb = 0.0, sr = 0.0, sz = 0.0;
    for (size_t u = 0; u < g->nrun; u++) {
        const tgf_run *v = &g->run[u];
        for (long m = 0; m < v->n; m++) {
            long q = v->q + m;
            double bq = b[v->s + m], rq = bq - stencil(g, g->x, q, v->c);
            g->r[q] = rq;
            sb += bq * bq, sr += rq * rq, sz += rq * rq * g->dinvtab[g->cnt[q]];
        }
    }
    *bb = sb, *rr = sr, *rz = sz;
}

/* Pass 1 of an iteration, for one run: the previous step's x += alpha p,
 * then the new direction p = D^-1 r + beta p (first: p = D^-1 r). */
static void direction_run(tgf_cg *g, const tgf_run *u, double alpha, double beta, int first)
{
    double *x = g->x, *p = g->p;
    const double *r = g->r;
    long q0 = u->q, q1 = u->q + u->n;
    if (first) {                /* p holds stale data before the first iteration */
        for (long q = q0; q < q1; q++)
            p[q] = r[q] * g->dinvtab[g->cnt[q]];
        return;
    }
    for (long q = q0; q < q1; q++) {
        x[q] += alpha * p[q];
        p[q] = r[q] * g->dinvtab[g->cnt[q]] + beta * p[q];
    }
}

/* Pass 1, fused: the new p is needed at q's neighbours before A p at q, and
 * they lie within `reach` of q; so the direction update runs ahead of the
 * operator by that much, and both share one sweep. Returns p.Ap. */
static double direction_and_apply(tgf_cg *g, double alpha, double beta, int first)
{
    size_t ahead = 0;
    double pq = 0.0;
    for (size_t u = 0; u < g->nrun; u++) {
        long last = g->run[u].q + g->run[u].n - 1 + g->reach;
        for (; ahead < g->nrun && g->run[ahead].q <= last; ahead++)
            direction_run(g, &g->run[ahead], alpha, beta, first);
        pq += apply_run(g, &g->run[u], g->p, g->q);
    }
    return pq;
}

/* Pass 2: r -= alpha A p; sets r.r and r.z. */
static void update_residual(tgf_cg *g, double alpha, double *rr, double *rz)
{
    double a = 0.0, z = 0.0, *r = g->r;
    for (size_t u = 0; u < g->nrun; u++) {
        const tgf_run *v = &g->run[u];
        for (long q = v->q; q < v->q + v->n; q++) {
            r[q] -= alpha * g->q[q];
            a += r[q] * r[q], z += r[q] * r[q] * g->dinvtab[g->cnt[q]];
        }
    }
    *rr = a, *rz = z;
}

/* The last x += alpha p, written straight into the lattice layout x (the
 * cavity sites of x get 0). */
static void finish(tgf_cg *g, double alpha, int moved, double *x)
{
    const bct_hcp *h = &g->h;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            memcpy(x + bct_hcp_index(h, 0, j, k), g->x + pad(g, 0, j, k), (size_t)h->nx * sizeof *x);
    if (!moved)                 /* no iteration: p is stale */
        return;
    for (size_t u = 0; u < g->nrun; u++) {
        const tgf_run *v = &g->run[u];
        for (long m = 0; m < v->n; m++)
            x[v->s + m] += alpha * g->p[v->q + m];
    }
}

/* Preconditioned CG (z = D^-1 r never stored), two sweeps per iteration:
 * direction + operator + p.Ap, then residual + r.r + r.z. x is updated one
 * iteration late, inside the first sweep, and finally in finish(). */
int tgf_cg_solve(tgf_cg *g, const double *b, double *x, double rtol, long *iters, bct_error *err)
{
    double bn, rr, rz, alpha = 0.0, beta = 0.0;
    residual(g, b, x, &bn, &rr, &rz);
    double tol2 = rtol * rtol * bn;
    long it = 0, maxit = 10 * (long)g->h.n + 100;
    for (; rr > tol2; it++) {
        if (it == maxit || !isfinite(rr))
            return bct_error_set(err, "tgf-implicit: CG did not reach cg_rtol = %g in %ld iterations", rtol, it);
        double pq = direction_and_apply(g, alpha, beta, it == 0);
        if (!(pq > 0))          /* A is SPD: only breakdown or NaN input land here */
            return bct_error_set(err, "tgf-implicit: CG breakdown (p'Ap = %g) at iteration %ld", pq, it);
        alpha = rz / pq;
        double rz1;
        update_residual(g, alpha, &rr, &rz1);
        beta = rz1 / rz, rz = rz1;
    }
    finish(g, alpha, it > 0, x);
    *iters += it;
    return 0;
}

void tgf_cg_destroy(tgf_cg *g)
{
    if (!g)
        return;
    free(g->tissue), free(g->cnt), free(g->run);
    free(g->x), free(g->r), free(g->p), free(g->q);
    free(g);
}
