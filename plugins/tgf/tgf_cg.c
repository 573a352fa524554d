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
 * and the ghosts without a test per site; the diagonal is kept per site and
 * a cavity change updates it around the changed sites only; the iterations
 * run in float inside a refinement loop in double (tgf_cg_solve), and each
 * makes two sweeps over the vectors (direction_and_apply, update_residual). */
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
    double *d;                  /* padded: A_ii on tissue, for the residual in double */
    float *df, *dinvf;          /* padded: A_ii and 1/A_ii in float, for the inner CG */
    tgf_run *run;
    size_t nrun, caprun;
    long unknowns;
    double *x;                  /* the iterate, padded, 0 off tissue */
    float *r, *p, *q, *e;       /* inner CG vectors (e: the correction), padded, 0 off tissue */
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

/* Zeroed memory with its pages mapped now: calloc maps them lazily, which
 * would put their page faults into the first step instead of create. The
 * stores are volatile because a compiler may turn malloc + memset into
 * that same calloc. */
static void *touched(size_t n, size_t size)
{
    volatile unsigned char *p = calloc(n, size);
    for (size_t i = 0; p && i < n * size; i += 4096)
        p[i] = 0;
    return (void *)p;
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
    g->x = touched(N, sizeof *g->x), g->d = touched(N, sizeof *g->d);
    g->df = touched(N, sizeof *g->df), g->dinvf = touched(N, sizeof *g->dinvf);
    g->r = touched(N, sizeof *g->r), g->p = touched(N, sizeof *g->p);
    g->q = touched(N, sizeof *g->q), g->e = touched(N, sizeof *g->e);
    if (!g->tissue || !g->cnt || !g->empty || !g->x || !g->d || !g->df || !g->dinvf || !g->r ||
        !g->p || !g->q || !g->e) {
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
    g->df[P] = (float)g->d[P];
    g->dinvf[P] = g->tissue[P] ? (float)g->dinvtab[g->cnt[P]] : 0.0f;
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
        g->x[P] = 0.0, g->p[P] = 0.0f;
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

/* The tissue runs in increasing padded index (direction_and_apply relies
 * on it). */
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

/* ---- the residual, in double ---------------------------------------------- */

/* Two sites at a time here, four in the inner solve: -O2 without
 * -ffast-math vectorizes no loop with a floating-point sum, so the sites
 * are grouped by hand with GCC/Clang vector types (SSE2 on x86-64, NEON on
 * arm64). Sums run in the lanes per run and in double across runs: a fixed
 * order. */
typedef double v2 __attribute__((vector_size(2 * sizeof(double))));

static inline v2 ld2(const double *p)
{
    v2 v;
    memcpy(&v, p, sizeof v);    /* an unaligned load */
    return v;
}

/* Sum of x over the 12 neighbours of q (x = 0 off tissue); a tree, since a
 * chain of 11 dependent adds would be the loop's critical path. */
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

/* r = b - A x on run u in double, kept in float for the inner solve; adds
 * |b|^2, |r|^2 and r.D^-1 r to s[0..2] (lane 0 for an odd last site). */
static void residual_run(tgf_cg *g, const tgf_run *u, const double *b, v2 s[3])
{
    const long *dl = g->delta[u->c];
    const double *x = g->x, *d = g->d;
    long q = u->q, end = u->q + u->n, off = u->s - u->q;   /* b[off + q]: b at padded q */
    for (; q + 2 <= end; q += 2) {
        v2 bv = ld2(b + (off + q)), rv = bv - (ld2(d + q) * ld2(x + q) - g->w * nsum2(x + q, dl));
        v2 dinv = {g->dinvf[q], g->dinvf[q + 1]};
        g->r[q] = (float)rv[0], g->r[q + 1] = (float)rv[1];
        s[0] += bv * bv, s[1] += rv * rv, s[2] += rv * rv * dinv;
    }
    if (q < end) {
        double bq = b[off + q], rq = bq - (d[q] * x[q] - g->w * nsum(x + q, dl));
        g->r[q] = (float)rq;
        s[0][0] += bq * bq, s[1][0] += rq * rq, s[2][0] += rq * rq * g->dinvf[q];
    }
}

/* r = b - A x on the tissue runs; returns |r|^2, sets *bb = |b|^2 and
 * *rz = r.D^-1 r. */
static double residual(tgf_cg *g, const double *b, double *bb, double *rz)
{
    v2 s[3] = {{0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}};
    for (size_t u = 0; u < g->nrun; u++)
        residual_run(g, &g->run[u], b, s);
    *bb = s[0][0] + s[0][1], *rz = s[2][0] + s[2][1];
    return s[1][0] + s[1][1];
}

/* x += e + alpha p: the inner solve's correction, its last step folded in. */
static void correct(tgf_cg *g, double alpha)
{
    for (size_t u = 0; u < g->nrun; u++)
        for (long q = g->run[u].q; q < g->run[u].q + g->run[u].n; q++)
            g->x[q] += (double)g->e[q] + alpha * (double)g->p[q];
}

/* ---- the inner solve, in float ------------------------------------------- */

typedef float v4 __attribute__((vector_size(4 * sizeof(float))));

static inline v4 ld4(const float *p)
{
    v4 v;
    memcpy(&v, p, sizeof v);    /* an unaligned load */
    return v;
}

static inline void st4(float *p, v4 v)
{
    memcpy(p, &v, sizeof v);
}

static inline double lanes(v4 v)
{
    return (double)((v[0] + v[1]) + (v[2] + v[3]));
}

static inline float nsumf(const float *pq, const long *dl)
{
    return ((pq[dl[0]] + pq[dl[1]]) + (pq[dl[2]] + pq[dl[3]])) +
           ((pq[dl[4]] + pq[dl[5]]) + (pq[dl[6]] + pq[dl[7]])) +
           ((pq[dl[8]] + pq[dl[9]]) + (pq[dl[10]] + pq[dl[11]]));
}

/* The same at the sites q ... q+3. */
static inline v4 nsum4(const float *pq, const long *dl)
{
    return ((ld4(pq + dl[0]) + ld4(pq + dl[1])) + (ld4(pq + dl[2]) + ld4(pq + dl[3]))) +
           ((ld4(pq + dl[4]) + ld4(pq + dl[5])) + (ld4(pq + dl[6]) + ld4(pq + dl[7]))) +
           ((ld4(pq + dl[8]) + ld4(pq + dl[9])) + (ld4(pq + dl[10]) + ld4(pq + dl[11])));
}

/* q = A p over run u, returning its part of p.q. */
static double apply_run(tgf_cg *g, const tgf_run *u)
{
    const long *dl = g->delta[u->c];
    const float *p = g->p, *df = g->df, w = (float)g->w;
    float *q = g->q, tail = 0.0f;
    long i = u->q, end = u->q + u->n;
    v4 acc = {0.0f, 0.0f, 0.0f, 0.0f};
    for (; i + 4 <= end; i += 4) {
        v4 pv = ld4(p + i), qv = ld4(df + i) * pv - w * nsum4(p + i, dl);
        st4(q + i, qv);
        acc += pv * qv;
    }
    for (; i < end; i++) {
        q[i] = df[i] * p[i] - w * nsumf(p + i, dl);
        tail += p[i] * q[i];
    }
    return lanes(acc) + tail;
}

/* Sweep 1 of an iteration, for one run: the previous step's e += alpha p,
 * then the new direction p = D^-1 r + beta p. */
static void direction_run(tgf_cg *g, const tgf_run *u, float alpha, float beta)
{
    float *e = g->e, *p = g->p;
    const float *r = g->r, *dinv = g->dinvf;
    long i = u->q, end = u->q + u->n;
    for (; i + 4 <= end; i += 4) {
        v4 pv = ld4(p + i);
        st4(e + i, ld4(e + i) + alpha * pv);
        st4(p + i, ld4(r + i) * ld4(dinv + i) + beta * pv);
    }
    for (; i < end; i++) {
        e[i] += alpha * p[i];
        p[i] = r[i] * dinv[i] + beta * p[i];
    }
}

/* Sweep 1, fused: the new p is needed at q's neighbours before A p at q, and
 * they lie within `reach` of q; so the direction update runs ahead of the
 * operator by that much, and both share one sweep. Returns p.Ap. In the
 * first iteration (alpha = beta = 0) p is stale, so it is zeroed first. */
static double direction_and_apply(tgf_cg *g, float alpha, float beta, int first)
{
    size_t ahead = 0;
    double pq = 0.0;
    for (size_t u = 0; first && u < g->nrun; u++)
        memset(g->p + g->run[u].q, 0, (size_t)g->run[u].n * sizeof *g->p);
    for (size_t u = 0; u < g->nrun; u++) {
        long last = g->run[u].q + g->run[u].n - 1 + g->reach;
        for (; ahead < g->nrun && g->run[ahead].q <= last; ahead++)
            direction_run(g, &g->run[ahead], alpha, beta);
        pq += apply_run(g, &g->run[u]);
    }
    return pq;
}

/* Sweep 2: r -= alpha A p; sets r.r and r.D^-1 r. */
static void update_residual(tgf_cg *g, float alpha, double *rr, double *rz)
{
    float *r = g->r;
    const float *q = g->q, *dinv = g->dinvf;
    double a = 0.0, z = 0.0;
    for (size_t u = 0; u < g->nrun; u++) {
        long i = g->run[u].q, end = i + g->run[u].n;
        v4 av = {0.0f, 0.0f, 0.0f, 0.0f}, zv = av;
        for (; i + 4 <= end; i += 4) {
            v4 rv = ld4(r + i) - alpha * ld4(q + i);
            st4(r + i, rv);
            av += rv * rv, zv += rv * rv * ld4(dinv + i);
        }
        for (; i < end; i++) {
            r[i] -= alpha * q[i];
            a += r[i] * r[i], z += r[i] * r[i] * dinv[i];
        }
        a += lanes(av), z += lanes(zv);
    }
    *rr = a, *rz = z;
}

/* Jacobi-preconditioned CG in float on A e = r (r as residual() left it,
 * with |r|^2 = rr, r.D^-1 r = rz) from e = 0, until its own residual has
 * |r|^2 <= tol2. Counts iterations in *it; sets *alpha, the last step
 * (e lacks alpha p). Returns 0, or -1 with a message. */
static int inner(tgf_cg *g, double rr, double rz, double tol2, long *it, long maxit, double *alpha,
                 bct_error *err)
{
    for (size_t u = 0; u < g->nrun; u++)
        memset(g->e + g->run[u].q, 0, (size_t)g->run[u].n * sizeof *g->e);
    double a = 0.0, beta = 0.0;
    for (int k = 0; rr > tol2; k++, (*it)++) {
        if (*it >= maxit || !isfinite(rr))
            return bct_error_set(err, "tgf-implicit: CG did not converge in %ld iterations", *it);
        double pq = direction_and_apply(g, (float)a, (float)beta, k == 0);
        if (!(pq > 0))          /* A is SPD: only breakdown or NaN input land here */
            return bct_error_set(err, "tgf-implicit: CG breakdown (p'Ap = %g) at iteration %ld", pq, *it);
        a = rz / pq;
        double rz1;
        update_residual(g, (float)a, &rr, &rz1);
        beta = rz1 / rz, rz = rz1;
    }
    *alpha = a;
    return 0;
}

/* ---- the solve ------------------------------------------------------------ */

/* How far one inner solve takes the residual at most: float carries ~7
 * digits, and CG's recursive residual drifts from the true one by about
 * eps_float * cond(A) ~ 1e-6 of where it started. */
static const double inner_reduction = 1e-5;
enum { MAX_REFINEMENTS = 40 };

/* Mixed precision (iterative refinement): the residual and x in double,
 * the correction A e = r from CG in float, which moves half the bytes and
 * does four sites per vector operation; repeated until the double residual
 * meets |r| <= rtol |b|, so the answer is as exact as a double CG's. Each
 * CG iteration makes two sweeps: direction + operator + p.Ap, then
 * residual + r.r + r.z. */
int tgf_cg_solve(tgf_cg *g, const double *b, double *x, double rtol, long *iters, bct_error *err)
{
    const bct_hcp *h = &g->h;
    for (size_t u = 0; u < g->nrun; u++)  /* the rest of g->x is 0 already */
        memcpy(g->x + g->run[u].q, x + g->run[u].s, (size_t)g->run[u].n * sizeof *x);
    double bb, rz, rr = residual(g, b, &bb, &rz), tol2 = rtol * rtol * bb;
    long it = 0, maxit = 10 * (long)h->n + 100;
    for (int m = 0; !(rr <= tol2); m++) {  /* a NaN residual enters too, and fails */
        double alpha = 0.0, red2 = inner_reduction * inner_reduction;
        if (m == MAX_REFINEMENTS || !isfinite(rr))
            return bct_error_set(err, "tgf-implicit: CG did not reach cg_rtol = %g in %ld iterations", rtol, it);
        if (inner(g, rr, rz, fmax(0.5 * tol2, red2 * rr), &it, maxit, &alpha, err))
            return -1;
        correct(g, alpha);
        rr = residual(g, b, &bb, &rz);
    }
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            memcpy(x + bct_hcp_index(h, 0, j, k), g->x + pad(g, 0, j, k), (size_t)h->nx * sizeof *x);
    *iters += it;
    return 0;
}

void tgf_cg_destroy(tgf_cg *g)
{
    if (!g)
        return;
    free(g->tissue), free(g->cnt), free(g->empty), free(g->run);
    free(g->x), free(g->d), free(g->df), free(g->dinvf);
    free(g->r), free(g->p), free(g->q), free(g->e);
    free(g);
}
