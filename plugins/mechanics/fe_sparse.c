/* fe_sparse.c - node-block sparse pattern, assembly, CHOLMOD and UMFPACK. */
#include "fe_sparse.h"

#include <cholmod.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <umfpack.h>

/* Column 3j+c holds, in row order, the 3 rows of every lower-numbered
 * neighbour node i of j (ascending), then rows 3j .. 3j+c. So entry
 * (3i+r, 3j+c) sits at cstart[j] + 3 c nlow[j] + c(c+1)/2 + 3 rank + r,
 * where rank is i's place among j's lower neighbours (nlow[j] for i = j). */
struct fe_sparse {
    size_t   nn, n, ne;
    int32_t *nlow, *cstart;     /* per node */
    int32_t *low;               /* lower neighbours, per node from lowptr */
    int32_t *lowptr;
    int32_t *rank;              /* 16 per element: rank of tet[a] below tet[b], -1 if tet[a] > tet[b] */
    const int32_t *tet;         /* borrowed for assembly */
    cholmod_common c;
    cholmod_sparse *A;
    cholmod_factor *L;
    int      factor_valid;      /* L holds a Cholesky factor of some earlier values */
    double  *w;                 /* 4 n: PCG work */
    /* UMFPACK: the full matrix, built on first use */
    SuiteSparse_long *fp, *fi; /* the long version: the int one runs out of memory near 1e5 unknowns */
    int32_t *fmap;
    double  *fx;
    void    *sym, *num;
    double   umf_control[UMFPACK_CONTROL];
    fe_sparse_stats st;
};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Sorted unique (j << 32 | i) for every element edge with i < j. */
static uint64_t *edge_keys(size_t ne, const int32_t *tet, size_t *nk)
{
    uint64_t *k = malloc(6 * ne * sizeof *k);
    if (!k)
        return NULL;
    size_t m = 0;
    for (size_t e = 0; e < ne; e++)
        for (int a = 0; a < 4; a++)
            for (int b = a + 1; b < 4; b++) {
                uint64_t i = (uint32_t)tet[4 * e + a], j = (uint32_t)tet[4 * e + b];
                k[m++] = i < j ? (j << 32 | i) : (i << 32 | j);
            }
    qsort(k, m, sizeof *k, cmp_u64);
    size_t u = 0;
    for (size_t q = 0; q < m; q++)
        if (u == 0 || k[q] != k[u - 1])
            k[u++] = k[q];
    *nk = u;
    return k;
}

static int32_t find_rank(const fe_sparse *S, int32_t i, int32_t j)
{
    if (i == j)
        return S->nlow[j];
    int32_t lo = S->lowptr[j], hi = S->lowptr[j + 1] - 1;
    while (lo <= hi) {
        int32_t mid = (lo + hi) / 2;
        if (S->low[mid] == i)
            return mid - S->lowptr[j];
        if (S->low[mid] < i)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1; /* not reached for a pattern built from the same tets */
}

static int build_lists(fe_sparse *S, size_t ne, const int32_t *tet)
{
    size_t nk = 0;
    uint64_t *k = edge_keys(ne, tet, &nk);
    S->nlow = calloc(S->nn, sizeof *S->nlow);
    S->cstart = malloc((S->nn + 1) * sizeof *S->cstart);
    S->lowptr = malloc((S->nn + 1) * sizeof *S->lowptr);
    S->low = malloc((nk ? nk : 1) * sizeof *S->low);
    if (!k || !S->nlow || !S->cstart || !S->lowptr || !S->low) {
        free(k);
        return -1;
    }
    for (size_t q = 0; q < nk; q++) {
        S->nlow[k[q] >> 32]++;
        S->low[q] = (int32_t)(k[q] & 0xffffffffu); /* keys sorted by j then i */
    }
    free(k);
    S->lowptr[0] = 0, S->cstart[0] = 0;
    for (size_t j = 0; j < S->nn; j++) {
        S->lowptr[j + 1] = S->lowptr[j] + S->nlow[j];
        S->cstart[j + 1] = S->cstart[j] + 9 * S->nlow[j] + 6;
    }
    return 0;
}

static int build_ranks(fe_sparse *S, size_t ne, const int32_t *tet)
{
    S->rank = malloc(16 * ne * sizeof *S->rank);
    if (!S->rank)
        return -1;
    for (size_t e = 0; e < ne; e++)
        for (int a = 0; a < 4; a++)
            for (int b = 0; b < 4; b++) {
                int32_t i = tet[4 * e + a], j = tet[4 * e + b];
                S->rank[16 * e + 4 * a + b] = i <= j ? find_rank(S, i, j) : -1;
            }
    return 0;
}

static int build_cholmod(fe_sparse *S)
{
    cholmod_start(&S->c);
    S->c.supernodal = CHOLMOD_SUPERNODAL;
    S->c.print = 0;
    size_t nnz = (size_t)S->cstart[S->nn];
    S->A = cholmod_allocate_sparse(S->n, S->n, nnz, 1, 1, 1, CHOLMOD_REAL, &S->c);
    if (!S->A)
        return -1;
    int *Ap = S->A->p, *Ai = S->A->i;
    for (size_t j = 0; j < S->nn; j++)
        for (int c = 0; c < 3; c++) {
            int p = S->cstart[j] + 3 * c * S->nlow[j] + c * (c + 1) / 2;
            Ap[3 * j + c] = p;
            for (int32_t q = S->lowptr[j]; q < S->lowptr[j + 1]; q++)
                for (int r = 0; r < 3; r++)
                    Ai[p++] = 3 * S->low[q] + r;
            for (int r = 0; r <= c; r++)
                Ai[p++] = (int)(3 * j) + r;
        }
    Ap[S->n] = (int)nnz;
    S->st.n = S->n, S->st.nnz = nnz;
    return 0;
}

fe_sparse *fe_sparse_create(size_t nn, size_t ne, const int32_t *tet, bct_error *err)
{
    fe_sparse *S = calloc(1, sizeof *S);
    if (!S)
        return bct_error_set(err, "sparse: out of memory"), NULL;
    S->nn = nn, S->n = 3 * nn, S->ne = ne, S->tet = tet;
    if (build_lists(S, ne, tet) || build_ranks(S, ne, tet) ||
        (size_t)S->cstart[nn] > (size_t)INT32_MAX / 2 || build_cholmod(S)) {
        fe_sparse_destroy(S);
        return bct_error_set(err, "sparse: out of memory for the pattern of %zu nodes", nn), NULL;
    }
    return S;
}

void fe_sparse_destroy(fe_sparse *S)
{
    if (!S)
        return;
    if (S->A) {
        cholmod_free_sparse(&S->A, &S->c);
        if (S->L)
            cholmod_free_factor(&S->L, &S->c);
        cholmod_finish(&S->c);
    }
    if (S->num)
        umfpack_dl_free_numeric(&S->num);
    if (S->sym)
        umfpack_dl_free_symbolic(&S->sym);
    free(S->fp), free(S->fi), free(S->fmap), free(S->fx), free(S->w);
    free(S->nlow), free(S->cstart), free(S->low), free(S->lowptr), free(S->rank);
    free(S);
}

void fe_sparse_zero(fe_sparse *S)
{
    memset(S->A->x, 0, (size_t)S->cstart[S->nn] * sizeof(double));
}

void fe_sparse_add_element(fe_sparse *S, size_t e, const double *Ke, const uint8_t *fixed)
{
    double *x = S->A->x;
    const int32_t *t = &S->tet[4 * e];
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) {
            int32_t rk = S->rank[16 * e + 4 * a + b], j = t[b];
            if (rk < 0)
                continue;
            for (int c = 0; c < 3; c++) {
                if (fixed && fixed[3 * j + c])
                    continue;
                int p = S->cstart[j] + 3 * c * S->nlow[j] + c * (c + 1) / 2 + 3 * rk;
                for (int r = 0; r < 3 && (t[a] != j || r <= c); r++)
                    if (!(fixed && fixed[3 * t[a] + r]))
                        x[p + r] += Ke[(3 * a + r) * 12 + 3 * b + c];
            }
        }
}

static int diag_pos(const fe_sparse *S, size_t dof)
{
    size_t j = dof / 3;
    int c = (int)(dof % 3);
    return S->cstart[j] + 3 * c * S->nlow[j] + c * (c + 1) / 2 + 3 * S->nlow[j] + c;
}

void fe_sparse_add_diag(fe_sparse *S, size_t dof, double v)
{
    ((double *)S->A->x)[diag_pos(S, dof)] += v;
}

double fe_sparse_diag(const fe_sparse *S, size_t dof)
{
    return ((double *)S->A->x)[diag_pos(S, dof)];
}

void fe_sparse_multiply(const fe_sparse *S, const double *x, double *y)
{
    const int *Ap = S->A->p, *Ai = S->A->i;
    const double *Ax = S->A->x;
    memset(y, 0, S->n * sizeof *y);
    for (size_t col = 0; col < S->n; col++)
        for (int p = Ap[col]; p < Ap[col + 1]; p++) {
            size_t row = (size_t)Ai[p];
            y[row] += Ax[p] * x[col];
            if (row != col)
                y[col] += Ax[p] * x[row];
        }
}

/* ---- CHOLMOD ----------------------------------------------------------- */

/* x = L^-T L^-1 b with the current factor. */
static int factor_solve(fe_sparse *S, const double *b, double *x)
{
    cholmod_dense *B = cholmod_allocate_dense(S->n, 1, S->n, CHOLMOD_REAL, &S->c);
    if (!B)
        return -1;
    memcpy(B->x, b, S->n * sizeof(double));
    cholmod_dense *X = cholmod_solve(CHOLMOD_A, S->L, B, &S->c);
    int ok = X != NULL;
    if (ok)
        memcpy(x, X->x, S->n * sizeof(double));
    cholmod_free_dense(&B, &S->c);
    cholmod_free_dense(&X, &S->c);
    return ok ? 0 : -1;
}

/* 0 solved, 1 not positive definite, -1 failure. */
static int cholmod_path(fe_sparse *S, const double *b, double *x)
{
    if (!S->L) {
        double t = now();
        S->L = cholmod_analyze(S->A, &S->c);
        S->st.t_analyse += now() - t;
        if (!S->L)
            return -1;
        S->st.lnz = S->c.lnz, S->st.flops = S->c.fl;
    }
    double t = now();
    cholmod_factorize(S->A, S->L, &S->c);
    S->st.t_factor += now() - t;
    S->st.factorisations++;
    S->factor_valid = 0;
    if (S->c.status == CHOLMOD_NOT_POSDEF || S->L->minor < S->L->n)
        return 1;
    if (S->c.status < CHOLMOD_OK)
        return -1;
    S->factor_valid = 1;
    t = now();
    int rc = factor_solve(S, b, x);
    S->st.t_solve += now() - t;
    return rc;
}

/* ---- UMFPACK ----------------------------------------------------------- */

/* The full matrix from the upper triangle; fmap[k] = upper index of full
 * entry k. Rows come out ascending per column (see the loop order). */
static int build_full(fe_sparse *S)
{
    const int *Ap = S->A->p, *Ai = S->A->i;
    size_t n = S->n, nu = (size_t)Ap[n], nf = 2 * nu - n;
    S->fp = calloc(n + 1, sizeof *S->fp);
    S->fi = malloc(nf * sizeof *S->fi);
    S->fmap = malloc(nf * sizeof *S->fmap);
    S->fx = malloc(nf * sizeof *S->fx);
    SuiteSparse_long *cur = malloc(n * sizeof *cur);
    if (!S->fp || !S->fi || !S->fmap || !S->fx || !cur) {
        free(cur);
        return -1;
    }
    for (size_t col = 0; col < n; col++)
        for (int p = Ap[col]; p < Ap[col + 1]; p++) {
            S->fp[col + 1]++;
            if ((size_t)Ai[p] != col)
                S->fp[Ai[p] + 1]++;
        }
    for (size_t col = 0; col < n; col++)
        S->fp[col + 1] += S->fp[col], cur[col] = S->fp[col];
    for (size_t col = 0; col < n; col++)
        for (int p = Ap[col]; p < Ap[col + 1]; p++) {
            size_t row = (size_t)Ai[p];
            S->fi[cur[col]] = (SuiteSparse_long)row, S->fmap[cur[col]++] = p;
            if (row != col)
                S->fi[cur[row]] = (SuiteSparse_long)col, S->fmap[cur[row]++] = p;
        }
    free(cur);
    return 0;
}

/* UMFPACK status, UMFPACK_OK (0) when solved. */
static int umfpack_path(fe_sparse *S, const double *b, double *x)
{
    double t = now();
    if (!S->fp && build_full(S))
        return UMFPACK_ERROR_out_of_memory;
    /* The tangent is symmetric in pattern and nearly in value: the symmetric
     * strategy orders A + A' as Cholesky would, instead of COLAMD's fill. */
    umfpack_dl_defaults(S->umf_control);
    S->umf_control[UMFPACK_STRATEGY] = UMFPACK_STRATEGY_SYMMETRIC;
    int rc = S->sym ? UMFPACK_OK
                    : umfpack_dl_symbolic((SuiteSparse_long)S->n, (SuiteSparse_long)S->n, S->fp, S->fi, NULL, &S->sym, S->umf_control, NULL);
    if (rc != UMFPACK_OK)
        return rc;
    S->st.t_analyse += now() - t;
    t = now();
    const double *Ax = S->A->x;
    size_t nf = (size_t)S->fp[S->n];
    for (size_t k = 0; k < nf; k++)
        S->fx[k] = Ax[S->fmap[k]];
    if (S->num)
        umfpack_dl_free_numeric(&S->num);
    rc = umfpack_dl_numeric(S->fp, S->fi, S->fx, S->sym, &S->num, S->umf_control, NULL);
    S->st.t_factor += now() - t;
    S->st.factorisations++;
    S->st.umfpack_used++;
    if (rc != UMFPACK_OK)
        return rc;
    t = now();
    rc = umfpack_dl_solve(UMFPACK_A, S->fp, S->fi, S->fx, x, b, S->num, S->umf_control, NULL);
    S->st.t_solve += now() - t;
    return rc;
}

static double dot(const double *a, const double *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += a[i] * b[i];
    return s;
}

/* Conjugate gradients on the current values, preconditioned by the factor
 * of earlier values (the tangent of an earlier Newton iteration or of the
 * last equilibrium): when the tangent changed little, a few triangular
 * solves replace a factorisation. Returns iterations, or -1 when
 * ||A x - b|| <= tol ||b|| is not reached in maxit (or A is not SPD). */
static int pcg(fe_sparse *S, const double *b, double *x, double tol, int maxit)
{
    size_t n = S->n;
    if (!S->w && !(S->w = malloc(4 * n * sizeof(double))))
        return -1;
    double *r = S->w, *z = r + n, *p = z + n, *q = p + n, bn = sqrt(dot(b, b, n));
    memset(x, 0, n * sizeof *x);
    if (bn == 0)
        return 0;
    memcpy(r, b, n * sizeof *r);
    if (factor_solve(S, r, z))
        return -1;
    memcpy(p, z, n * sizeof *p);
    double rz = dot(r, z, n);
    for (int it = 1; it <= maxit; it++) {
        fe_sparse_multiply(S, p, q);
        double pq = dot(p, q, n);
        if (!(pq > 0))
            return -1;
        double a = rz / pq;
        for (size_t i = 0; i < n; i++)
            x[i] += a * p[i], r[i] -= a * q[i];
        if (sqrt(dot(r, r, n)) <= tol * bn)
            return it;
        if (factor_solve(S, r, z))
            return -1;
        double rz1 = dot(r, z, n);
        for (size_t i = 0; i < n; i++)
            p[i] = z[i] + rz1 / rz * p[i];
        rz = rz1;
    }
    return -1;
}

int fe_sparse_solve_reuse(fe_sparse *S, int solver, const double *b, double *x, double tol, bct_error *err)
{
    /* At most 30 CG iterations (about the cost of one factorisation at 1e5
     * unknowns); a solve that needed more than 15 marks the factor as aged,
     * so the next one refactorises. In the benchmark this fixed rule beat a
     * cost-balanced one (80 against 211 CG iterations, same factorisations). */
    if (solver == FE_SOLVER_CHOLMOD && S->factor_valid) {
        double t = now();
        int it = pcg(S, b, x, tol, 30);
        S->st.t_solve += now() - t;
        if (it >= 0) {
            S->st.pcg_solves++, S->st.pcg_iters += it;
            if (it > 15)
                S->factor_valid = 0;
            return 0;
        }
    }
    return fe_sparse_solve(S, solver, b, x, err);
}

int fe_sparse_solve(fe_sparse *S, int solver, const double *b, double *x, bct_error *err)
{
    if (solver == FE_SOLVER_CHOLMOD) {
        int rc = cholmod_path(S, b, x);
        if (rc == 0)
            return 0;
        if (rc < 0)
            return bct_error_set(err, "CHOLMOD failed (status %d) on the %zu-unknown tangent", S->c.status, S->n);
        S->st.cholmod_fallbacks++; /* not positive definite: LU instead */
    }
    int rc = umfpack_path(S, b, x);
    if (rc == UMFPACK_ERROR_out_of_memory)
        return bct_error_set(err, "UMFPACK ran out of memory on the %zu-unknown tangent", S->n);
    if (rc != UMFPACK_OK)
        return bct_error_set(err, "UMFPACK could not factorise the %zu-unknown tangent (status %d%s)", S->n, rc,
                             rc == UMFPACK_WARNING_singular_matrix ? ": singular" : "");
    return 0;
}

const fe_sparse_stats *fe_sparse_get_stats(const fe_sparse *S)
{
    return &S->st;
}
