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
    unsigned char *empty;       /* the mask of the last tgf_cg_set, lattice layout */
    double diag;                /* A_ii = diag + w*cnt, as d holds it */
    double dtab[BCT_HCP_NB + 1], dinvtab[BCT_HCP_NB + 1]; /* A_ii and 1/A_ii by cnt */
    unsigned char *cnt;         /* padded; diagonal class: tissue neighbours [+ outside-box ones if fixed] */
    double *d, *dinv;           /* padded: A_ii and 1/A_ii on tissue */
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

/* Zeroed memory, written once here: calloc's lazily mapped pages would
 * put their page faults into the first step instead of create. */
static void *touched(size_t n, size_t size)
{
    void *p = malloc(n * size);
    if (p)
        memset(p, 0, n * size);
    return p;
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
    g->tissue = touched(N, 1), g->cnt = touched(N, 1), g->empty = malloc(h->n);
    g->x = touched(N, sizeof *g->x), g->r = touched(N, sizeof *g->r);
    g->p = touched(N, sizeof *g->p), g->q = touched(N, sizeof *g->q);
    g->d = touched(N, sizeof *g->d), g->dinv = touched(N, sizeof *g->dinv);
    if (!g->tissue || !g->cnt || !g->empty || !g->x || !g->r || !g->p || !g->q || !g->d || !g->dinv) {
        tgf_cg_destroy(g);
        return NULL;
    }
    init_counts(g, outer_fixed);
    memset(g->empty, 1, h->n);  /* as tissue says: no site is tissue yet */
    return g;
}

/* A_ii and its inverse at P from the current tables (0 off tissue). */
static void refresh(tgf_cg *g, long P)
{
    g->d[P] = g->tissue[P] ? g->dtab[g->cnt[P]] : 0.0;
    g->dinv[P] = g->tissue[P] ? g->dinvtab[g->cnt[P]] : 0.0;
}

/* Site P turns tissue (t = 1) or cavity (t = 0): its neighbours' counts and
 * diagonals follow, and a cavity site must read as 0 in x and p for the
 * stencil. */
static void flip(tgf_cg *g, long P, int c, int t)
{
    g->tissue[P] = (unsigned char)t;
    for (int m = 0; m < BCT_HCP_NB; m++) {
        g->cnt[P + g->delta[c][m]] += t ? 1 : -1;   /* ghosts' counts are never read */
        if (g->have)            /* the first set refreshes every site anyway */
            refresh(g, P + g->delta[c][m]);
    }
    refresh(g, P);
    if (!t)
        g->x[P] = g->p[P] = 0.0;
}

/* Flips the sites whose state differs from empty, skipping the rows that
 * did not change; returns how many. */
static long update_mask(tgf_cg *g, const unsigned char *empty)
{
    const bct_hcp *h = &g->h;
    long flips = 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++) {
            size_t S0 = bct_hcp_index(h, 0, j, k);
            const unsigned char *e = empty + S0;
            if (memcmp(e, g->empty + S0, (size_t)h->nx) == 0)
                continue;
            memcpy(g->empty + S0, e, (size_t)h->nx);
            long P0 = (long)pad(g, 0, j, k);
            for (int i = 0; i < h->nx; i++)
                if (g->tissue[P0 + i] == e[i]) {  /* tissue == empty: differs */
                    flip(g, P0 + i, bct_hcp_class(j, k), !e[i]);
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

/* The tables of A_ii = diag + w*cnt; returns 1 if they changed. */
static int set_tables(tgf_cg *g, double diag, double w)
{
    if (g->have && diag == g->diag && w == g->w)
        return 0;
    g->diag = diag, g->w = w;
    for (int m = 0; m <= BCT_HCP_NB; m++) {
        g->dtab[m] = diag + w * m;
        g->dinvtab[m] = g->dtab[m] > 0 ? 1.0 / g->dtab[m] : 0.0;
    }
    return 1;
}

/* A cavity change costs work only around the flipped sites (flip() keeps
 * d there current) plus one scan for the runs; a new diag or w (another
 * dt) rewrites the whole diagonal. */
int tgf_cg_set(tgf_cg *g, const unsigned char *empty, double diag, double w)
{
    int retable = set_tables(g, diag, w);
    if (update_mask(g, empty) || !g->have) {
        if (build_runs(g))
            return -1;
        g->have = 1;
    }
    for (size_t u = 0; retable && u < g->nrun; u++)
        for (long q = g->run[u].q; q < g->run[u].q + g->run[u].n; q++)
            refresh(g, q);
    return 0;
}

long tgf_cg_unknowns(const tgf_cg *g)
{
    return g->unknowns;
}

/* Two sites at a time: -O2 without -ffast-math vectorizes no loop with a
 * floating-point sum, so the pairs are written out with GCC/Clang vector
 * types (SSE2 on x86-64, NEON on arm64). The sums then run in two lanes:
 * a fixed order, only a different rounding than one lane. */
typedef double v2 __attribute__((vector_size(2 * sizeof(double))));

static inline v2 ld2(const double *p)
{
    v2 v;
    memcpy(&v, p, sizeof v);    /* an unaligned load */
    return v;
}

static inline void st2(double *p, v2 v)
{
    memcpy(p, &v, sizeof v);
}

static inline double lanes(v2 v)
{
    return v[0] + v[1];
}

/* Sum of x over the 12 neighbours of q; a tree, since a chain of 11
 * dependent adds would be the loop's critical path. */
static inline double nsum(const double *xq, const long *dl)
{
    return ((xq[dl[0]] + xq[dl[1]]) + (xq[dl[2]] + xq[dl[3]])) +
           ((xq[dl[4]] + xq[dl[5]]) + (xq[dl[6]] + xq[dl[7]])) +
           ((xq[dl[8]] + xq[dl[9]]) + (xq[dl[10]] + xq[dl[11]]));
}

/* The same at the sites q and q+1. */
static inline v2 nsum2(const double *xq, const long *dl)
{
    return ((ld2(xq + dl[0]) + ld2(xq + dl[1])) + (ld2(xq + dl[2]) + ld2(xq + dl[3]))) +
           ((ld2(xq + dl[4]) + ld2(xq + dl[5])) + (ld2(xq + dl[6]) + ld2(xq + dl[7]))) +
           ((ld2(xq + dl[8]) + ld2(xq + dl[9])) + (ld2(xq + dl[10]) + ld2(xq + dl[11])));
}

/* y = A x over run u, returning its part of x.y (x = 0 off tissue). */
static double apply_run(const tgf_cg *g, const tgf_run *u, const double *x, double *y)
{
    const long *dl = g->delta[u->c];
    long q = u->q, end = u->q + u->n;
    double w = g->w, xy = 0.0;
    v2 acc = {0.0, 0.0};
    for (; q + 2 <= end; q += 2) {
        v2 xv = ld2(x + q), yv = ld2(g->d + q) * xv - w * nsum2(x + q, dl);
        st2(y + q, yv);
        acc += xv * yv;
    }
    if (q < end) {
        y[q] = g->d[q] * x[q] - w * nsum(x + q, dl);
        xy = x[q] * y[q];
    }
    return lanes(acc) + xy;
}

/* Copies x of the lattice layout into the padded X on the tissue runs (the
 * rest of X is 0 already), then r = b - A X (A X first lands in r, run by
 * run); returns |b|^2, r.r, r.z. */
static void residual(tgf_cg *g, const double *b, const double *x, double *bb, double *rr, double *rz)
{
    for (size_t u = 0; u < g->nrun; u++)
        memcpy(g->x + g->run[u].q, x + g->run[u].s, (size_t)g->run[u].n * sizeof *x);
    double sb = 0.0, sr = 0.0, sz = 0.0, *r = g->r;
    for (size_t u = 0; u < g->nrun; u++) {
        const tgf_run *v = &g->run[u];
        apply_run(g, v, g->x, r);
        for (long m = 0; m < v->n; m++) {
            double bq = b[v->s + m], rq = bq - r[v->q + m];
            r[v->q + m] = rq;
            sb += bq * bq, sr += rq * rq, sz += rq * rq * g->dinv[v->q + m];
        }
    }
    *bb = sb, *rr = sr, *rz = sz;
}

/* Pass 1 of an iteration, for one run: the previous step's x += alpha p,
 * then the new direction p = D^-1 r + beta p. */
static void direction_run(tgf_cg *g, const tgf_run *u, double alpha, double beta)
{
    double *x = g->x, *p = g->p;
    const double *r = g->r;
    long q = u->q, end = u->q + u->n;
    for (; q + 2 <= end; q += 2) {
        v2 pv = ld2(p + q);
        st2(x + q, ld2(x + q) + alpha * pv);
        st2(p + q, ld2(r + q) * ld2(g->dinv + q) + beta * pv);
    }
    if (q < end) {
        x[q] += alpha * p[q];
        p[q] = r[q] * g->dinv[q] + beta * p[q];
    }
}

/* Pass 1, fused: the new p is needed at q's neighbours before A p at q, and
 * they lie within `reach` of q; so the direction update runs ahead of the
 * operator by that much, and both share one sweep. Returns p.Ap. In the
 * first iteration (alpha = beta = 0) p is stale, so it is zeroed first. */
static double direction_and_apply(tgf_cg *g, double alpha, double beta, int first)
{
    size_t ahead = 0;
    double pq = 0.0;
    for (size_t u = 0; first && u < g->nrun; u++)
        memset(g->p + g->run[u].q, 0, (size_t)g->run[u].n * sizeof *g->p);
    for (size_t u = 0; u < g->nrun; u++) {
        long last = g->run[u].q + g->run[u].n - 1 + g->reach;
        for (; ahead < g->nrun && g->run[ahead].q <= last; ahead++)
            direction_run(g, &g->run[ahead], alpha, beta);
        pq += apply_run(g, &g->run[u], g->p, g->q);
    }
    return pq;
}

/* Pass 2: r -= alpha A p; sets r.r and r.z. */
static void update_residual(tgf_cg *g, double alpha, double *rr, double *rz)
{
    double *r = g->r, a = 0.0, z = 0.0;
    v2 av = {0.0, 0.0}, zv = {0.0, 0.0};
    for (size_t u = 0; u < g->nrun; u++) {
        long q = g->run[u].q, end = q + g->run[u].n;
        for (; q + 2 <= end; q += 2) {
            v2 rv = ld2(r + q) - alpha * ld2(g->q + q);
            st2(r + q, rv);
            av += rv * rv, zv += rv * rv * ld2(g->dinv + q);
        }
        if (q < end) {
            r[q] -= alpha * g->q[q];
            a += r[q] * r[q], z += r[q] * r[q] * g->dinv[q];
        }
    }
    *rr = lanes(av) + a, *rz = lanes(zv) + z;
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
    free(g->tissue), free(g->cnt), free(g->empty), free(g->run);
    free(g->x), free(g->r), free(g->p), free(g->q), free(g->d), free(g->dinv);
    free(g);
}
