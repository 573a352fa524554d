/* fe_sparse.c - node-block sparse pattern, assembly, CHOLMOD and UMFPACK,
 * CG on an earlier factor, and the near block that lets that factor serve
 * after elements came back. */
#include "fe_sparse.h"

#include <cholmod.h>
#include "fe_mg.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <umfpack.h>

/* BLAS and LAPACK (Fortran interface; OpenBLAS in practice) for the dense
 * near block. */
void dlauum_(const char *uplo, const int *n, double *a, const int *lda, int *info);
void dtrmv_(const char *uplo, const char *trans, const char *diag, const int *n, const double *a, const int *lda,
            double *x, const int *incx);
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a, const int *lda, double *b,
             const int *ldb, int *info);

/* The near block (fe_sparse_set_near): m unknowns ordered last in L, so
 * that L = [L_FF 0; L_NF L_NN] and L_NN L_NN' is their Schur complement. */
typedef struct fe_near {
    uint8_t *flag;              /* n: unknown is near; NULL: no near block */
    int32_t *idx;               /* n: place in the near block, -1 outside */
    int      m;                 /* near unknowns (LAPACK's int) */
    double  *Lnn;               /* m x m, column-major: L_NN in the lower triangle; the upper one
                                   holds the strict lower part of L_NN L_NN', transposed */
    double  *sdiag;             /* m: the diagonal of L_NN L_NN' */
    double  *Snew;              /* m x m: the corrected block, then its factor */
    double  *Ax0;               /* values of A at the last factorisation */
    int      snn_valid;         /* L_NN L_NN' is stored for the current factor */
    int      stale;             /* fe_sparse_mark_changed since the last CG */
    int      on;                /* Snew factors the corrected block: precondition with it */
    cholmod_dense *B, *X, *Y, *E; /* cholmod_solve2 right-hand side, solution, workspaces */
} fe_near;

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
    fe_near  nb;                /* near block, ordered last (fe_sparse_set_near) */
    /* UMFPACK: the full matrix, built on first use */
    SuiteSparse_long *fp, *fi; /* the long version: the int one runs out of memory near 1e5 unknowns */
    int32_t *fmap;
    double  *fx;
    void    *sym, *num;
    double   umf_control[UMFPACK_CONTROL];
    /* FE_SOLVER_MG: the full matrix in rows (= columns: symmetric), its
     * values gathered from A through full_map, and the hierarchy */
    int32_t *grid;              /* 3 per node; NULL: no multigrid */
    const uint8_t *dirichlet;   /* n, borrowed (fe_sparse_set_grid): prescribed unknowns */
    fe_csr   full;
    int64_t *full_map;          /* full entry -> entry of A */
    fe_mg   *mg;
    int      mg_valid;          /* hierarchy of some earlier values */
    int      full_current;      /* full holds A's values (none assembled since the copy); cleared by
                                   fe_sparse_zero, with which every assembly starts (add_element_part
                                   runs on threads and leaves it alone), and by add_diag */
    double   mg_rate0;          /* log of CG's residual reduction per iteration right after the setup */
    double   relres;            /* relative residual of the last CG */
    int      truncated;         /* the last CG stopped at negative curvature */
    fe_sparse_stats st;
};

static void near_free(fe_sparse *S);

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
        near_free(S);
        cholmod_free_sparse(&S->A, &S->c);
        if (S->L)
            cholmod_free_factor(&S->L, &S->c);
        cholmod_finish(&S->c);
    }
    if (S->num)
        umfpack_dl_free_numeric(&S->num);
    if (S->sym)
        umfpack_dl_free_symbolic(&S->sym);
    fe_mg_destroy(S->mg), fe_csr_free(&S->full);
    free(S->grid), free(S->full_map);
    free(S->fp), free(S->fi), free(S->fmap), free(S->fx), free(S->w);
    free(S->nlow), free(S->cstart), free(S->low), free(S->lowptr), free(S->rank);
    free(S);
}

void fe_sparse_zero(fe_sparse *S)
{
    S->full_current = 0;
    memset(S->A->x, 0, (size_t)S->cstart[S->nn] * sizeof(double));
}

void fe_sparse_add_element_part(fe_sparse *S, size_t e, const double *Ke, const uint8_t *fixed, int part,
                                int nparts)
{
    double *x = S->A->x;
    const int32_t *t = &S->tet[4 * e];
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) {
            int32_t rk = S->rank[16 * e + 4 * a + b], j = t[b];
            if (rk < 0 || fe_sparse_node_part(j, nparts) != part)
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

void fe_sparse_add_element(fe_sparse *S, size_t e, const double *Ke, const uint8_t *fixed)
{
    fe_sparse_add_element_part(S, e, Ke, fixed, 0, 1);
}

const double *fe_sparse_values(const fe_sparse *S, size_t *nnz)
{
    *nnz = S->st.nnz;
    return S->A->x;
}

static int diag_pos(const fe_sparse *S, size_t dof)
{
    size_t j = dof / 3;
    int c = (int)(dof % 3);
    return S->cstart[j] + 3 * c * S->nlow[j] + c * (c + 1) / 2 + 3 * S->nlow[j] + c;
}

void fe_sparse_add_diag(fe_sparse *S, size_t dof, double v)
{
    S->full_current = 0;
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

/* ---- near block ------------------------------------------------------- */

static void near_free(fe_sparse *S)
{
    fe_near *nb = &S->nb;
    free(nb->flag), free(nb->idx), free(nb->Lnn), free(nb->sdiag), free(nb->Snew), free(nb->Ax0);
    cholmod_free_dense(&nb->B, &S->c), cholmod_free_dense(&nb->X, &S->c);
    cholmod_free_dense(&nb->Y, &S->c), cholmod_free_dense(&nb->E, &S->c);
    memset(nb, 0, sizeof *nb);
}

/* CHOLMOD's own ordering (METIS or AMD, its choice) with the near unknowns
 * moved to the end: the ordering of the rest is kept, and the near block's
 * Schur complement becomes the trailing block of L. No postorder, which
 * could move far unknowns between near ones. */
static cholmod_factor *analyse_near_last(fe_sparse *S)
{
    cholmod_factor *L0 = cholmod_analyze(S->A, &S->c);
    int *perm = malloc(S->n * sizeof *perm);
    if (!L0 || !perm) {
        cholmod_free_factor(&L0, &S->c), free(perm);
        return NULL;
    }
    const int *p0 = L0->Perm;
    size_t k = 0;
    for (int near = 0; near < 2; near++)
        for (size_t q = 0; q < S->n; q++)
            if (!S->nb.flag[p0[q]] == !near)
                perm[k++] = p0[q];
    cholmod_free_factor(&L0, &S->c);
    int nmethods = S->c.nmethods, ordering = S->c.method[0].ordering, post = S->c.postorder;
    S->c.nmethods = 1, S->c.method[0].ordering = CHOLMOD_GIVEN, S->c.postorder = 0;
    cholmod_factor *L = cholmod_analyze_p(S->A, perm, NULL, 0, &S->c);
    S->c.nmethods = nmethods, S->c.method[0].ordering = ordering, S->c.postorder = post;
    free(perm);
    return L;
}

/* Keeps the near block only where it pays: its dense factorisation (m^3/3
 * flops, one per change of the element set) at most a tenth of a sparse
 * one, L_NN L_NN' (m^3, once per factor) at most one, and its two m x m
 * matrices (with room to spare) no larger than L. Otherwise, or out of memory, frees it: the
 * solves are then only slower. */
static void near_alloc(fe_sparse *S)
{
    fe_near *nb = &S->nb;
    double m = nb->m;
    const int *last = (const int *)S->L->Perm + (S->n - (size_t)nb->m);
    int keep = m * m * m / 3 <= S->c.fl / 10 && 3 * m * m <= S->c.lnz;
    for (size_t q = 0; keep && q < (size_t)nb->m; q++)
        keep = nb->flag[last[q]]; /* CHOLMOD kept them last */
    size_t mm = keep ? (size_t)nb->m * (size_t)nb->m : 0;
    if (keep) {
        nb->Lnn = malloc(mm * sizeof(double)), nb->sdiag = malloc((size_t)nb->m * sizeof(double));
        nb->Snew = malloc(mm * sizeof(double)), nb->Ax0 = malloc(S->st.nnz * sizeof(double));
        nb->B = cholmod_allocate_dense(S->n, 1, S->n, CHOLMOD_REAL, &S->c);
    }
    if (!keep || !nb->Lnn || !nb->sdiag || !nb->Snew || !nb->Ax0 || !nb->B) {
        near_free(S);
        return;
    }
    for (size_t q = 0; q < S->n; q++)
        nb->idx[q] = -1;
    for (size_t q = 0; q < (size_t)nb->m; q++)
        nb->idx[last[q]] = (int32_t)q;
    S->st.m_near = (size_t)nb->m;
}

/* After a factorisation: L_NN from the supernodes holding the last m
 * columns (each supernode stores its rows s[pi..] and a column-major block
 * at x + px), and the values it factorised. */
static void near_extract(fe_sparse *S)
{
    fe_near *nb = &S->nb;
    const cholmod_factor *L = S->L;
    const int *super = L->super, *pi = L->pi, *px = L->px, *ls = L->s;
    const double *lx = L->x;
    size_t m = (size_t)nb->m, n0 = S->n - m;
    memset(nb->Lnn, 0, m * m * sizeof(double));
    for (size_t sn = 0; sn < L->nsuper; sn++) {
        size_t k1 = (size_t)super[sn], k2 = (size_t)super[sn + 1], nsrow = (size_t)(pi[sn + 1] - pi[sn]);
        for (size_t k = k1 > n0 ? k1 : n0; k < k2; k++)
            for (size_t q = k - k1; q < nsrow; q++)
                nb->Lnn[(size_t)ls[pi[sn] + q] - n0 + (k - n0) * m] = lx[(size_t)px[sn] + (k - k1) * nsrow + q];
    }
    memcpy(nb->Ax0, S->A->x, S->st.nnz * sizeof(double));
    nb->snn_valid = 0, nb->on = 0;
}

/* L_NN L_NN', kept for the corrections of this factor in Lnn's unused
 * upper triangle and sdiag (one m x m matrix less: 80 MB at m = 3159). LAPACK
 * multiplies triangles only as U U' (dlauum, m^3/3 flops against dsyrk's
 * m^3); with J the reversal, L L' = J (U U') J for U = J L J, upper. Snew
 * is the work space. */
static void near_schur(fe_near *nb)
{
    const int m = nb->m;
    int info = 0;
    size_t mz = (size_t)m, r = mz - 1;
    for (size_t j = 0; j < mz; j++)
        for (size_t i = 0; i <= j; i++)
            nb->Snew[i + j * mz] = nb->Lnn[(r - i) + (r - j) * mz];
    dlauum_("U", &m, nb->Snew, &m, &info); /* info != 0 only for bad arguments */
    for (size_t j = 0; j < mz; j++) {
        nb->sdiag[j] = nb->Snew[(r - j) + (r - j) * mz];
        for (size_t i = j + 1; i < mz; i++) /* (L L')[i][j] = (U U')[r-i][r-j] */
            nb->Lnn[j + i * mz] = nb->Snew[(r - i) + (r - j) * mz];
    }
    nb->snn_valid = 1;
}

/* Snew's lower triangle = the stored L_NN L_NN'. */
static void near_schur_load(fe_near *nb)
{
    size_t mz = (size_t)nb->m;
    for (size_t j = 0; j < mz; j++) {
        nb->Snew[j + j * mz] = nb->sdiag[j];
        for (size_t i = j + 1; i < mz; i++)
            nb->Snew[i + j * mz] = nb->Lnn[j + i * mz];
    }
}

/* Snew = L_NN L_NN' + (A - A0) on the near block, factorised: the Schur
 * complement of the near block in the matrix whose far part is the one last
 * factorised and whose near block is the current one (K_NN - K_NF K_FF^-1
 * K_FN with K_FF, K_NF old: L_NN L_NN' = K0_NN - K0_NF K0_FF^-1 K0_FN).
 * Returns 0, or -1 when it is not positive definite. */
static int near_update(fe_sparse *S)
{
    fe_near *nb = &S->nb;
    int m = nb->m, info = 0;
    if (!nb->snn_valid)
        near_schur(nb);
    near_schur_load(nb);
    const int *Ap = S->A->p, *Ai = S->A->i;
    const double *Ax = S->A->x;
    for (size_t col = 0; col < S->n; col++) {
        int32_t kc = nb->idx[col];
        for (int p = Ap[col]; kc >= 0 && p < Ap[col + 1]; p++) {
            int32_t kr = nb->idx[Ai[p]], hi = kr > kc ? kr : kc, lo = kr > kc ? kc : kr;
            if (kr >= 0) /* each pair once in A's upper triangle; Snew's lower one */
                nb->Snew[(size_t)hi + (size_t)lo * (size_t)m] += Ax[p] - nb->Ax0[p];
        }
    }
    dpotrf_("L", &m, nb->Snew, &m, &info);
    return info == 0 ? 0 : -1;
}

/* z = P^-1 r for P = [K0_FF K0_FN; K0_NF K_NN] (near_update): with
 * y = L^-1 r the forward solve of the old factor, P's own forward solve
 * differs only in its near part, y_N' = Lnew^-1 L_NN y_N; and its backward
 * solve is L's with L_NN' x_N = L_NN' Snew^-1 L_NN y_N in the near part. */
static int near_solve(fe_sparse *S, const double *r, double *z)
{
    fe_near *nb = &S->nb;
    const int *perm = S->L->Perm;
    int m = nb->m, one = 1, info = 0;
    double *b = nb->B->x;
    for (size_t k = 0; k < S->n; k++)
        b[k] = r[perm[k]];
    if (!cholmod_solve2(CHOLMOD_L, S->L, nb->B, NULL, &nb->X, NULL, &nb->Y, &nb->E, &S->c))
        return -1;
    double *yn = (double *)nb->X->x + (S->n - (size_t)m);
    dtrmv_("L", "N", "N", &m, nb->Lnn, &m, yn, &one);
    dpotrs_("L", &m, &one, nb->Snew, &m, yn, &m, &info);
    dtrmv_("L", "T", "N", &m, nb->Lnn, &m, yn, &one);
    if (info || !cholmod_solve2(CHOLMOD_Lt, S->L, nb->X, NULL, &nb->B, NULL, &nb->Y, &nb->E, &S->c))
        return -1;
    b = nb->B->x;
    for (size_t k = 0; k < S->n; k++)
        z[perm[k]] = b[k];
    return 0;
}

void fe_sparse_set_near(fe_sparse *S, const uint8_t *near)
{
    if (S->L || S->nb.flag)
        return;
    int m = 0;
    for (size_t q = 0; q < S->n; q++)
        m += near[q] != 0;
    if (m == 0)
        return;
    S->nb.flag = malloc(S->n), S->nb.idx = malloc(S->n * sizeof *S->nb.idx);
    if (!S->nb.flag || !S->nb.idx) {
        near_free(S);
        return;
    }
    for (size_t q = 0; q < S->n; q++)
        S->nb.flag[q] = near[q] != 0;
    S->nb.m = m;
}

void fe_sparse_mark_changed(fe_sparse *S)
{
    S->nb.stale = 1;
    /* The multigrid's coarse operators are Galerkin products of the old
     * values: after the cavity changed, CG on the old hierarchy took 44-87
     * iterations for the first system of the default coupled run's steps
     * 40-60 (against 6-10 on a new one) before its rate test threw it away;
     * a setup costs about 10 iterations. */
    S->mg_valid = 0;
}

/* 0 solved, 1 not positive definite, -1 failure. */
static int cholmod_path(fe_sparse *S, const double *b, double *x)
{
    if (!S->L) {
        double t = now();
        S->L = S->nb.flag ? analyse_near_last(S) : cholmod_analyze(S->A, &S->c);
        S->st.t_analyse += now() - t;
        if (!S->L)
            return -1;
        S->st.lnz = S->c.lnz, S->st.flops = S->c.fl;
        if (S->nb.flag)
            near_alloc(S);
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
    if (S->nb.flag)
        near_extract(S);
    t = now();
    int rc = factor_solve(S, b, x);
    S->st.t_solve += now() - t;
    return rc;
}

/* ---- UMFPACK ----------------------------------------------------------- */

/* The full matrix (both triangles) from the upper one, as compressed
 * columns, which are its rows too; map[k] = upper index of full entry k.
 * Rows come out ascending per column (see the loop order). */
static int full_pattern(const fe_sparse *S, fe_csr *F, int64_t **map)
{
    const int *Ap = S->A->p, *Ai = S->A->i;
    size_t n = S->n, nu = (size_t)Ap[n], nf = 2 * nu - n;
    F->n = F->ncol = n;
    F->p = calloc(n + 1, sizeof *F->p);
    F->j = malloc(nf * sizeof *F->j);
    F->x = malloc(nf * sizeof *F->x);
    *map = malloc(nf * sizeof **map);
    int64_t *cur = malloc(n * sizeof *cur);
    if (!F->p || !F->j || !F->x || !*map || !cur) {
        free(cur), free(*map), fe_csr_free(F);
        *map = NULL;
        return -1;
    }
    for (size_t col = 0; col < n; col++)
        for (int p = Ap[col]; p < Ap[col + 1]; p++) {
            F->p[col + 1]++;
            if ((size_t)Ai[p] != col)
                F->p[Ai[p] + 1]++;
        }
    for (size_t col = 0; col < n; col++)
        F->p[col + 1] += F->p[col], cur[col] = F->p[col];
    for (size_t col = 0; col < n; col++)
        for (int p = Ap[col]; p < Ap[col + 1]; p++) {
            size_t row = (size_t)Ai[p];
            F->j[cur[col]] = (int32_t)row, (*map)[cur[col]++] = p;
            if (row != col)
                F->j[cur[row]] = (int32_t)col, (*map)[cur[row]++] = p;
        }
    free(cur);
    return 0;
}

/* UMFPACK's copy of the full matrix (its long indices). */
static int build_full(fe_sparse *S)
{
    fe_csr F;
    int64_t *map = NULL;
    memset(&F, 0, sizeof F);
    if (full_pattern(S, &F, &map))
        return -1;
    size_t n = S->n, nf = (size_t)F.p[n];
    S->fp = malloc((n + 1) * sizeof *S->fp);
    S->fi = malloc(nf * sizeof *S->fi);
    S->fmap = malloc(nf * sizeof *S->fmap);
    S->fx = F.x;
    F.x = NULL;
    if (S->fp && S->fi && S->fmap) {
        for (size_t k = 0; k <= n; k++)
            S->fp[k] = (SuiteSparse_long)F.p[k];
        for (size_t k = 0; k < nf; k++)
            S->fi[k] = F.j[k], S->fmap[k] = (int32_t)map[k];
    }
    free(map), fe_csr_free(&F);
    return S->fp && S->fi && S->fmap ? 0 : -1;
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

/* The preconditioner: the multigrid V-cycle, or the earlier factor with
 * its near block corrected when that is on. */
static int precondition(fe_sparse *S, int mg, const double *r, double *z)
{
    if (mg)
        return fe_mg_apply(S->mg, r, z), 0;
    return S->nb.on ? near_solve(S, r, z) : factor_solve(S, r, z);
}

/* The multigrid path multiplies with the full matrix in rows (threads) and
 * sums in fixed blocks; the factor's path keeps the serial upper-triangle
 * product and sums of before, so its results stay bit for bit. */
static void pcg_multiply(const fe_sparse *S, int mg, const double *p, double *q)
{
    if (mg)
        fe_csr_multiply(&S->full, p, q);
    else
        fe_sparse_multiply(S, p, q);
}

static double pcg_dot(int mg, const double *a, const double *b, size_t n)
{
    return mg ? fe_mg_dot(a, b, n) : dot(a, b, n);
}

/* Conjugate gradients on the current values, preconditioned by the
 * multigrid (mg) or by the factor of earlier values (the tangent of an
 * earlier Newton iteration or of the last equilibrium): when the tangent
 * changed little, a few triangular solves replace a factorisation. Returns
 * iterations, or -1 when ||A x - b|| <= tol ||b|| is not reached in maxit
 * (or A is not SPD). S->relres: the relative residual reached. */
static int pcg(fe_sparse *S, int mg, const double *b, double *x, double tol, int maxit, int warm)
{
    size_t n = S->n;
    if (!S->w && !(S->w = malloc(4 * n * sizeof(double))))
        return -1;
    double *r = S->w, *z = r + n, *p = z + n, *q = p + n, bn = sqrt(pcg_dot(mg, b, b, n));
    S->relres = 0, S->truncated = 0;
    if (!warm || bn == 0)
        memset(x, 0, n * sizeof *x);
    if (bn == 0)
        return 0;
    memcpy(r, b, n * sizeof *r);
    if (warm) { /* r = b - A x0 */
        pcg_multiply(S, mg, x, q);
        for (size_t i = 0; i < n; i++)
            r[i] -= q[i];
        if ((S->relres = sqrt(pcg_dot(mg, r, r, n)) / bn) <= tol)
            return 0;
    }
    if (precondition(S, mg, r, z))
        return -1;
    memcpy(p, z, n * sizeof *p);
    double rz = pcg_dot(mg, r, z, n);
    for (int it = 1; it <= maxit; it++) {
        pcg_multiply(S, mg, p, q);
        double pq = pcg_dot(mg, p, q, n);
        if (!(pq > 0) && mg && isfinite(pq)) {
            /* Negative curvature: the tangent is indefinite here (far from
             * equilibrium). Truncated Newton-CG (Steihaug; Nocedal & Wright,
             * Numerical optimization, alg. 7.1): the iterate so far, a
             * descent direction, or on the first iteration the
             * preconditioned residual; the line search takes it from there. */
            if (it == 1)
                memcpy(x, z, n * sizeof *x);
            S->truncated = 1;
            return it;
        }
        if (!(pq > 0))
            return -1;
        double a = rz / pq;
        long nl = (long)n;
#pragma omp parallel for schedule(static) if (mg && nl > FE_MG_THREADS_FROM)
        for (long i = 0; i < nl; i++)
            x[i] += a * p[i], r[i] -= a * q[i];
        S->relres = sqrt(pcg_dot(mg, r, r, n)) / bn;
        if (S->relres <= tol)
            return it;
        if (precondition(S, mg, r, z))
            return -1;
        double rz1 = pcg_dot(mg, r, z, n);
#pragma omp parallel for schedule(static) if (mg && nl > FE_MG_THREADS_FROM)
        for (long i = 0; i < nl; i++)
            p[i] = z[i] + rz1 / rz * p[i];
        rz = rz1;
    }
    return -1;
}

/* ---- multigrid ---------------------------------------------------------- */

int fe_sparse_set_grid(fe_sparse *S, const int32_t *ijk, const uint8_t *dirichlet)
{
    S->dirichlet = dirichlet;
    free(S->grid);
    S->grid = malloc(3 * S->nn * sizeof *S->grid);
    if (!S->grid)
        return -1;
    memcpy(S->grid, ijk, 3 * S->nn * sizeof *ijk);
    return 0;
}

/* The full matrix's values from A, and, when the hierarchy is stale, its
 * setup. Unknowns whose rows are diagonal are masked (Dirichlet, orphan):
 * the multigrid does not interpolate them. */
static int mg_prepare(fe_sparse *S)
{
    if (!S->full.p && full_pattern(S, &S->full, &S->full_map))
        return -1;
    /* The seroma's bordered step solves twice with one tangent: the second
     * solve needs neither the copy nor the refresh. */
    if (S->full_current && S->mg_valid)
        return 0;
    const double *Ax = S->A->x;
    long nf = (long)S->full.p[S->n];
#pragma omp parallel for schedule(static) if (nf > 200000)
    for (long k = 0; k < nf; k++)
        S->full.x[k] = Ax[S->full_map[k]];
    S->full_current = 1;
    if (S->mg_valid) {
        fe_mg_refresh(S->mg); /* its finest level smooths with the current values */
        return 0;
    }
    double t = now();
    uint8_t *mask = malloc(S->n);
    if (!S->mg)
        S->mg = fe_mg_create(S->nn, S->grid);
    if (!mask || !S->mg) {
        free(mask);
        return -1;
    }
    for (size_t i = 0; i < S->n; i++) {
        mask[i] = 1;
        for (int64_t q = S->full.p[i]; q < S->full.p[i + 1] && mask[i]; q++)
            mask[i] = (size_t)S->full.j[q] == i || S->full.x[q] == 0;
    }
    int rc = fe_mg_setup(S->mg, &S->full, mask, S->dirichlet);
    free(mask);
    const fe_mg_info *in = fe_mg_get_info(S->mg);
    S->st.mg_setups++, S->st.t_mg_setup += now() - t;
    S->st.mg_levels = in->levels, S->st.mg_complexity = in->complexity, S->st.mg_coarsest = in->n[in->levels - 1];
    S->st.mg_blocked = in->blocked_levels;
    S->mg_valid = rc == 0;
    S->mg_rate0 = 0;
    return rc;
}

/* A setup costs about as much as 10 CG iterations (0.1 s against 11 ms at
 * 50k DOFs): a solve that took no more than that keeps the hierarchy
 * whatever its rate. Rates are not comparable between tolerances (CG's
 * first iterations reduce the residual fastest): in the default coupled
 * run a 9-iteration solve to 1.2e-3 after a 4-iteration one to 3e-3 failed
 * the rate test, and a setup was bought for the 2-iteration solve after it. */
#define MG_REBUILD_ITERS 10

/* CG with the multigrid to tol. The hierarchy of earlier values is kept
 * while CG converges at least 0.6 times as fast per iteration (in log of the
 * residual) as right after its setup, or needs at most MG_REBUILD_ITERS
 * iterations; otherwise the next solve sets it up anew (and so does the
 * first after fe_sparse_mark_changed). Returns 0, or -1 when CG fails with
 * a fresh hierarchy. */
static int mg_path(fe_sparse *S, const double *b, double *x, double tol, int warm)
{
    for (int attempt = 0; attempt < 2; attempt++) {
        int fresh = !S->mg_valid;
        if (mg_prepare(S))
            return -1;
        double t = now();
        int it = pcg(S, 1, b, x, tol, 400, warm && attempt == 0);
        S->st.t_mg_solve += now() - t;
        if (it >= 0 && S->truncated) {
            S->st.mg_solves++, S->st.mg_iters += it, S->st.mg_truncated++;
            return 0;
        }
        if (it > 0 && S->relres > 0) { /* a warm start may need none: no rate then */
            double rate = log(S->relres) / it;
            if (fresh || S->mg_rate0 == 0)
                S->mg_rate0 = rate;
            else if (rate > 0.6 * S->mg_rate0 && it > MG_REBUILD_ITERS)
                S->mg_valid = 0;
        }
        if (it >= 0) {
            S->st.mg_solves++, S->st.mg_iters += it;
            return 0;
        }
        if (fresh)
            return -1;
        S->mg_valid = 0; /* an old hierarchy failed: once more with a new one */
    }
    return -1;
}

int fe_sparse_solve_reuse(fe_sparse *S, int solver, const double *b, double *x, double tol, bct_error *err)
{
    if (solver == FE_SOLVER_MG)
        return fe_sparse_solve_mg(S, b, x, tol, 0, err);
    /* At most 30 CG iterations (about the cost of one factorisation at 1e5
     * unknowns); a solve that needed more than 15 marks the factor as aged,
     * so the next one refactorises. In the benchmark this fixed rule beat a
     * cost-balanced one (80 against 211 CG iterations, same factorisations). */
    if (solver == FE_SOLVER_CHOLMOD && S->factor_valid) {
        if (S->nb.stale && S->nb.flag) {
            double t = now();
            S->nb.on = near_update(S) == 0;
            S->st.t_near += now() - t;
            S->st.near_updates++;
        }
        S->nb.stale = 0;
        double t = now();
        int it = pcg(S, 0, b, x, tol, 30, 0);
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

/* CG with the multigrid; when that fails (no grid, an indefinite tangent,
 * out of memory), CHOLMOD with its UMFPACK fallback. */
int fe_sparse_solve_mg(fe_sparse *S, const double *b, double *x, double tol, int warm, bct_error *err)
{
    if (S->grid && mg_path(S, b, x, tol, warm) == 0)
        return 0;
    S->st.mg_fallbacks++;
    return fe_sparse_solve(S, FE_SOLVER_CHOLMOD, b, x, err);
}

int fe_sparse_solve(fe_sparse *S, int solver, const double *b, double *x, bct_error *err)
{
    if (solver == FE_SOLVER_MG)
        return fe_sparse_solve_mg(S, b, x, 1e-10, 0, err);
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

const fe_csr *fe_sparse_full(const fe_sparse *S)
{
    return S->full.p ? &S->full : NULL;
}

fe_mg *fe_sparse_mg(const fe_sparse *S)
{
    return S->mg_valid ? S->mg : NULL;
}
