/* fe_mg.c - the voxel-hierarchy multigrid preconditioner (fe_mg.h):
 * trilinear prolongation, Galerkin coarse operators, Chebyshev smoothing,
 * a dense coarsest solve. */
#include "fe_mg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define MG_HAVE_AVX 1
#endif

/* LAPACK (OpenBLAS in practice) for the coarsest level. */
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a, const int *lda, double *b,
             const int *ldb, int *info);
void dsyev_(const char *jobz, const char *uplo, const int *n, double *a, const int *lda, double *w, double *work,
            const int *lwork, int *info);
void dgemv_(const char *trans, const int *m, const int *n, const double *alpha, const double *a, const int *lda,
            const double *x, const int *incx, const double *beta, double *y, const int *incy);

#define MG_MAX_LEVELS 16
/* The coarsest level is solved densely once it has at most 1000 unknowns
 * (8 MB, read twice per V-cycle: at 1833 unknowns, 27 MB, the dense solve
 * cost as much as a product with the 128k-DOF tangent). */
#define MG_COARSEST 1000
/* Chebyshev on D^-1 A: degree 3 over [lmax / 30, lmax], the usual choice for
 * elasticity smoothers (Adams, Brezina, Hu & Tuminaro, J. Comput. Phys. 188
 * (2003) 593: ratio 30). */
#define MG_CHEB_DEGREE 3
#define MG_CHEB_RATIO 30.0

/* A level's operator by 3 x 3 node blocks in single precision (the
 * V-cycle's products): block row I holds unknowns 3I .. 3I + 2, one node's
 * displacement, each stored block 9 floats, zeros where A has no entry,
 * column by column within a block (entry (r, c) at 3c + r), so a
 * block times x is three columns of three rows, the rows in the lanes of
 * one vector register. One index for 9 entries instead of one each, and x
 * read as three consecutive values: 4.4 bytes an entry instead of 8 (the
 * blocked format of PETSc's BAIJ matrices, for the same reason). v has one
 * float past the last block (0): the vector load of a block's last column
 * reads four. */
typedef struct mg_bsr {
    size_t   nb;          /* block rows */
    int64_t *p;           /* nb + 1 */
    int32_t *j;           /* block columns, sorted within a row */
    float   *v;           /* 9 per block */
    int      avx;         /* multiply with bsr_row_avx (the same bits as bsr_row) */
} mg_bsr;

typedef struct mg_level {
    fe_csr   A;           /* level 0: the caller's (borrowed arrays); coarser: owned */
    fe_csr   P, R;        /* prolongation from the next level to this one, and P' */
    mg_bsr   B;           /* A by node blocks when its unknowns come in node triples, else B.p NULL */
    double  *dinv;        /* inverse diagonal */
    double   lmax;        /* upper bound of the spectrum of D^-1 A */
    int32_t *ijk;         /* 3 per unknown: lattice coordinates of its node on this level */
    int8_t  *comp;        /* per unknown: displacement component */
    double  *b, *x, *t, *d; /* right-hand side, solution, residual, Chebyshev direction */
    /* Dirichlet ghosts: the fixed unknowns (level 0) and those of them at
     * the even points of each coarser lattice: parents of value 0. */
    int32_t *gijk;        /* 3 per ghost */
    int8_t  *gcomp;
    size_t   ng;
} mg_level;

struct fe_mg {
    int        nlev;
    mg_level   L[MG_MAX_LEVELS];
    double    *dense;     /* coarsest operator's Cholesky factor, column-major lower, or its
                           * eigenvectors when it is indefinite (eig != NULL) */
    double    *eig;       /* 1 / |eigenvalue| of an indefinite coarsest operator */
    int        ndense;
    int        kernel;    /* FE_MG_KERNEL_* */
    fe_mg_info info;
};

/* ---- compressed rows ---------------------------------------------------- */

void fe_csr_free(fe_csr *A)
{
    free(A->p), free(A->j), free(A->x), free(A->xf);
    memset(A, 0, sizeof *A);
}

void fe_csr_multiply(const fe_csr *A, const double *x, double *y)
{
    const int64_t *p = A->p;
    const int32_t *j = A->j;
    const double *v = A->x;
    long n = (long)A->n;
    /* One sum a row, not row_dot_f's four: the CG's iterates, and so a
     * coupled run's healing, keep the bits they had (a default run's
     * record of 40 steps is bit for bit the one before). With four sums a
     * 5 mm fitting ensemble (bench_fit_coupled, 4 seeds) took another path,
     * on which the FE Newton failed; the code before did not fail there. */
#pragma omp parallel for schedule(static) if (n > FE_MG_THREADS_FROM)
    for (long i = 0; i < n; i++) {
        double s = 0;
        for (int64_t q = p[i]; q < p[i + 1]; q++)
            s += v[q] * x[j[q]];
        y[i] = s;
    }
}

/* Row q0 .. q1 of a single-precision matrix times x. Four partial sums:
 * with one, every entry waited for the addition before it (4 cycles of
 * latency an entry: the product ran at about 1 ns an entry, not bound by
 * memory traffic, README "Mechanics at scale"); the order is fixed, so the
 * bits do not depend on the threads. */
static inline double row_dot_f(const float *v, const int32_t *j, const double *x, int64_t q0, int64_t q1)
{
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int64_t q = q0;
    for (; q + 4 <= q1; q += 4) {
        s0 += (double)v[q] * x[j[q]];
        s1 += (double)v[q + 1] * x[j[q + 1]];
        s2 += (double)v[q + 2] * x[j[q + 2]];
        s3 += (double)v[q + 3] * x[j[q + 3]];
    }
    for (; q < q1; q++)
        s0 += (double)v[q] * x[j[q]];
    return (s0 + s1) + (s2 + s3);
}

/* y = A x, or y = b - A x when b (one pass: the bits of the product and a
 * subtraction), with the single-precision values: the V-cycle is a
 * preconditioner, and its products move 8 bytes an entry instead of 12. */
static void csr_apply_f(const fe_csr *A, const double *b, const double *x, double *y)
{
    const int64_t *p = A->p;
    const int32_t *j = A->j;
    const float *v = A->xf;
    long n = (long)A->n;
#pragma omp parallel for schedule(static) if (n > FE_MG_THREADS_FROM)
    for (long i = 0; i < n; i++) {
        double s = row_dot_f(v, j, x, p[i], p[i + 1]);
        y[i] = b ? b[i] - s : s;
    }
}

/* A->xf = A->x rounded to single precision (allocated on first use). */
static int csr_single(fe_csr *A)
{
    long nz = (long)A->p[A->n];
    if (!A->xf && !(A->xf = malloc((size_t)(nz ? nz : 1) * sizeof *A->xf)))
        return -1;
#pragma omp parallel for schedule(static) if (nz > FE_MG_THREADS_FROM)
    for (long q = 0; q < nz; q++)
        A->xf[q] = (float)A->x[q];
    return 0;
}

/* ---- 3 x 3 node blocks ------------------------------------------------- */

/* Scratch for one thread's block rows: where[J] is the position of block
 * column J in the row being built; seen[J] the last row that met J (only
 * to build the pattern: NULL for a refill of the values). */
typedef struct bsr_scratch {
    int64_t *where;
    int64_t *seen;
} bsr_scratch;

static int scratch_create(bsr_scratch *w, size_t nb, int pattern)
{
    w->where = malloc((nb ? nb : 1) * sizeof *w->where);
    w->seen = pattern ? malloc((nb ? nb : 1) * sizeof *w->seen) : NULL;
    for (size_t J = 0; w->seen && J < nb; J++)
        w->seen[J] = -1;
    return w->where && (w->seen || !pattern) ? 0 : -1;
}

static void scratch_destroy(bsr_scratch *w)
{
    free(w->where), free(w->seen);
}

/* Block row I of a level whose unknowns come in node triples (3I + c,
 * c = 0, 1, 2): its distinct block columns J = column / 3, sorted (an
 * insertion sort: a row has 15 of them on the finest level, a few dozen
 * further down), into cols; returns their count. */
static int64_t bsr_row_columns(const fe_csr *A, size_t I, int32_t *cols, bsr_scratch *w)
{
    int64_t m = 0;
    for (size_t i = 3 * I; i < 3 * I + 3; i++)
        for (int64_t q = A->p[i]; q < A->p[i + 1]; q++) {
            int32_t J = A->j[q] / 3, k = (int32_t)m;
            if (w->seen[J] == (int64_t)I)
                continue;
            w->seen[J] = (int64_t)I;
            for (; k > 0 && cols[k - 1] > J; k--)
                cols[k] = cols[k - 1];
            cols[k] = J, m++;
        }
    return m;
}

/* Block row I's values from A's, rounded to single precision as
 * csr_single rounds them, zeros where A has no entry. */
static void bsr_row_values(const fe_csr *A, mg_bsr *B, size_t I, bsr_scratch *w)
{
    float *v = B->v + 9 * B->p[I];
    for (int64_t t = B->p[I]; t < B->p[I + 1]; t++)
        w->where[B->j[t]] = t - B->p[I];
    memset(v, 0, 9 * (size_t)(B->p[I + 1] - B->p[I]) * sizeof *v);
    for (int c = 0; c < 3; c++) {
        size_t i = 3 * I + (size_t)c;
        for (int64_t q = A->p[i]; q < A->p[i + 1]; q++)
            v[9 * w->where[A->j[q] / 3] + 3 * (A->j[q] % 3) + c] = (float)A->x[q];
    }
}

/* The longest row of A. */
static int64_t csr_max_row(const fe_csr *A)
{
    int64_t m = 0;
    for (size_t i = 0; i < A->n; i++)
        if (A->p[i + 1] - A->p[i] > m)
            m = A->p[i + 1] - A->p[i];
    return m;
}

/* One pass over the block rows, on threads, each with its own scratch:
 * 0 counts every row's blocks into B->p[I + 1], 1 fills the block columns
 * and the values, 2 the values only. Returns 0, or -1 out of memory. */
static int bsr_pass(mg_bsr *B, const fe_csr *A, int what)
{
    long nb = (long)B->nb;
    int64_t width = 3 * csr_max_row(A) + 1;
    int failed = 0;
#pragma omp parallel if (3 * nb > FE_MG_THREADS_FROM) reduction(| : failed)
    {
        bsr_scratch w;
        int32_t *cols = malloc((size_t)width * sizeof *cols);
        failed = scratch_create(&w, B->nb, what < 2) || !cols;
#pragma omp for schedule(static)
        for (long I = 0; I < nb; I++) {
            if (failed)
                continue;
            if (what == 0)
                B->p[I + 1] = bsr_row_columns(A, (size_t)I, cols, &w);
            if (what == 1)
                memcpy(B->j + B->p[I], cols, (size_t)bsr_row_columns(A, (size_t)I, cols, &w) * sizeof *cols);
            if (what >= 1)
                bsr_row_values(A, B, (size_t)I, &w);
        }
        scratch_destroy(&w), free(cols);
    }
    return failed ? -1 : 0;
}

/* B = A by node blocks (pattern and values). A level's unknowns must come
 * in node triples (level_blocked). Returns 0, or -1 out of memory. */
static int bsr_build(mg_bsr *B, const fe_csr *A)
{
    B->nb = A->n / 3;
    B->p = calloc(B->nb + 1, sizeof *B->p);
    if (!B->p || bsr_pass(B, A, 0))
        return -1;
    for (size_t I = 0; I < B->nb; I++)
        B->p[I + 1] += B->p[I];
    size_t nbk = B->p[B->nb] ? (size_t)B->p[B->nb] : 1;
    B->j = malloc(nbk * sizeof *B->j), B->v = malloc((9 * nbk + 1) * sizeof *B->v);
    if (!B->j || !B->v)
        return -1;
    B->v[9 * nbk] = 0;
    return bsr_pass(B, A, 1);
}

/* B's values from A's (A refilled with the same pattern). */
static int bsr_refill(mg_bsr *B, const fe_csr *A)
{
    return bsr_pass(B, A, 2);
}

static void bsr_free(mg_bsr *B)
{
    free(B->p), free(B->j), free(B->v);
    memset(B, 0, sizeof *B);
}

/* Block row I of y = A x (or b - A x): for each of its blocks, column c
 * times x_c added to sum c (the three rows in turn), then y = (sum 0 +
 * sum 1) + sum 2. Three sums, each taking a block's column in one go, so no
 * sum waits for the one before it entry by entry. */
static void bsr_row(const mg_bsr *B, long I, const double *b, const double *x, double *y)
{
    double s[3][3] = {{0}};
    for (int64_t t = B->p[I]; t < B->p[I + 1]; t++) {
        const float *a = B->v + 9 * t;
        const double *xj = x + 3 * (size_t)B->j[t];
        for (int c = 0; c < 3; c++)
            for (int r = 0; r < 3; r++)
                s[c][r] += (double)a[3 * c + r] * xj[c];
    }
    for (int r = 0; r < 3; r++) {
        double v = (s[0][r] + s[1][r]) + s[2][r];
        y[3 * I + r] = b ? b[3 * I + r] - v : v;
    }
}

#ifdef MG_HAVE_AVX
/* bsr_row with the rows in the lanes of AVX registers (the fourth lane
 * reads the next column's first entry and is dropped): the same
 * operations in the same order, lane by lane, so the same bits as
 * bsr_row, on any machine. No FMA for that reason. */
__attribute__((target("avx"))) static void bsr_row_avx(const mg_bsr *B, long I, const double *b, const double *x,
                                                      double *y)
{
    __m256d s0 = _mm256_setzero_pd(), s1 = s0, s2 = s0;
    for (int64_t t = B->p[I]; t < B->p[I + 1]; t++) {
        const float *a = B->v + 9 * t;
        const double *xj = x + 3 * (size_t)B->j[t];
        s0 = _mm256_add_pd(s0, _mm256_mul_pd(_mm256_cvtps_pd(_mm_loadu_ps(a)), _mm256_broadcast_sd(xj)));
        s1 = _mm256_add_pd(s1, _mm256_mul_pd(_mm256_cvtps_pd(_mm_loadu_ps(a + 3)), _mm256_broadcast_sd(xj + 1)));
        s2 = _mm256_add_pd(s2, _mm256_mul_pd(_mm256_cvtps_pd(_mm_loadu_ps(a + 6)), _mm256_broadcast_sd(xj + 2)));
    }
    double v[4];
    _mm256_storeu_pd(v, _mm256_add_pd(_mm256_add_pd(s0, s1), s2));
    for (int r = 0; r < 3; r++)
        y[3 * I + r] = b ? b[3 * I + r] - v[r] : v[r];
}
#endif

/* y = A x, or y = b - A x when b, by node blocks, a block row a thread. */
static void bsr_apply(const mg_bsr *B, const double *b, const double *x, double *y)
{
    long nb = (long)B->nb;
#ifdef MG_HAVE_AVX
    if (B->avx) {
#pragma omp parallel for schedule(static) if (3 * nb > FE_MG_THREADS_FROM)
        for (long I = 0; I < nb; I++)
            bsr_row_avx(B, I, b, x, y);
        return;
    }
#endif
#pragma omp parallel for schedule(static) if (3 * nb > FE_MG_THREADS_FROM)
    for (long I = 0; I < nb; I++)
        bsr_row(B, I, b, x, y);
}

/* One row of C = A B (Gustavson): columns in order of first appearance,
 * each sum in the order of A's row then B's rows, so the result does not
 * depend on the thread that computes it. mark[k]: position of column k in
 * the row being built, or -1; left at -1. Count only when cj is NULL. */
static int64_t matmul_row(const fe_csr *A, const fe_csr *B, size_t i, int64_t *mark, int32_t *cj, double *cx)
{
    int64_t len = 0;
    for (int64_t qa = A->p[i]; qa < A->p[i + 1]; qa++) {
        int32_t k = A->j[qa];
        double a = A->x[qa];
        for (int64_t qb = B->p[k]; qb < B->p[k + 1]; qb++) {
            int32_t c = B->j[qb];
            if (mark[c] < 0) {
                mark[c] = len;
                if (cj)
                    cj[len] = c, cx[len] = 0;
                len++;
            }
            if (cj)
                cx[mark[c]] += a * B->x[qb];
        }
    }
    for (int64_t q = 0; cj && q < len; q++)
        mark[cj[q]] = -1;
    return len;
}

/* Counting pass without the values: clears mark by a second sweep. */
static int64_t matmul_count(const fe_csr *A, const fe_csr *B, size_t i, int64_t *mark)
{
    int64_t len = matmul_row(A, B, i, mark, NULL, NULL);
    for (int64_t qa = A->p[i]; qa < A->p[i + 1]; qa++)
        for (int64_t qb = B->p[A->j[qa]]; qb < B->p[A->j[qa] + 1]; qb++)
            mark[B->j[qb]] = -1;
    return len;
}

/* One pass of C = A B over all rows, each thread with its own marks:
 * counts into C->p[i + 1], or (fill) the entries at C->p[i]. 1 when out of
 * memory. */
static int matmul_pass(const fe_csr *A, const fe_csr *B, fe_csr *C, int fill)
{
    long n = (long)A->n;
    int fail = 0;
#pragma omp parallel reduction(| : fail) if (n > FE_MG_THREADS_FROM)
    {
        int64_t *mark = malloc(B->ncol * sizeof *mark);
        fail = !mark;
        for (size_t k = 0; mark && k < B->ncol; k++)
            mark[k] = -1;
#pragma omp for schedule(static)
        for (long i = 0; i < n; i++) {
            if (mark && fill)
                matmul_row(A, B, (size_t)i, mark, C->j + C->p[i], C->x + C->p[i]);
            else if (mark)
                C->p[i + 1] = matmul_count(A, B, (size_t)i, mark);
        }
        free(mark);
    }
    return fail;
}

/* C = A B. Returns 0 or -1 (out of memory). */
static int csr_matmul(const fe_csr *A, const fe_csr *B, fe_csr *C)
{
    C->n = A->n, C->ncol = B->ncol;
    C->p = calloc(A->n + 1, sizeof *C->p);
    if (!C->p || matmul_pass(A, B, C, 0))
        return fe_csr_free(C), -1;
    for (size_t i = 0; i < A->n; i++)
        C->p[i + 1] += C->p[i];
    C->j = malloc((size_t)(C->p[A->n] ? C->p[A->n] : 1) * sizeof *C->j);
    C->x = malloc((size_t)(C->p[A->n] ? C->p[A->n] : 1) * sizeof *C->x);
    if (!C->j || !C->x || matmul_pass(A, B, C, 1))
        return fe_csr_free(C), -1;
    return 0;
}

/* T = A' (counting sort: rows of T in ascending column order of A). */
static int csr_transpose(const fe_csr *A, fe_csr *T)
{
    T->n = A->ncol, T->ncol = A->n;
    T->p = calloc(T->n + 1, sizeof *T->p);
    int64_t nz = A->p[A->n], *cur = malloc((T->n + 1) * sizeof *cur);
    T->j = malloc((size_t)(nz ? nz : 1) * sizeof *T->j);
    T->x = malloc((size_t)(nz ? nz : 1) * sizeof *T->x);
    if (!T->p || !cur || !T->j || !T->x) {
        free(cur);
        return fe_csr_free(T), -1;
    }
    for (int64_t q = 0; q < nz; q++)
        T->p[A->j[q] + 1]++;
    for (size_t c = 0; c < T->n; c++)
        T->p[c + 1] += T->p[c];
    memcpy(cur, T->p, (T->n + 1) * sizeof *cur);
    for (size_t i = 0; i < A->n; i++)
        for (int64_t q = A->p[i]; q < A->p[i + 1]; q++) {
            int64_t w = cur[A->j[q]]++;
            T->j[w] = (int32_t)i, T->x[w] = A->x[q];
        }
    free(cur);
    return 0;
}

/* ---- vectors: fixed blocks, so sums do not depend on the thread count -- */

#define MG_BLOCK 4096

static double dot(const double *a, const double *b, size_t n)
{
    long nb = (long)((n + MG_BLOCK - 1) / MG_BLOCK);
    double *part = malloc((size_t)(nb ? nb : 1) * sizeof *part), s = 0;
    if (!part) { /* serial, the same order as the blocks below */
        for (size_t i = 0; i < n; i++)
            s += a[i] * b[i];
        return s;
    }
#pragma omp parallel for schedule(static) if (n > FE_MG_THREADS_FROM)
    for (long k = 0; k < nb; k++) {
        size_t i1 = (size_t)(k + 1) * MG_BLOCK < n ? (size_t)(k + 1) * MG_BLOCK : n;
        double t = 0;
        for (size_t i = (size_t)k * MG_BLOCK; i < i1; i++)
            t += a[i] * b[i];
        part[k] = t;
    }
    for (long k = 0; k < nb; k++)
        s += part[k];
    free(part);
    return s;
}

/* ---- the hierarchy ---------------------------------------------------- */

fe_mg *fe_mg_create(size_t nn, const int32_t *ijk)
{
    fe_mg *G = calloc(1, sizeof *G);
    mg_level *l = G ? &G->L[0] : NULL;
    if (!G)
        return NULL;
    l->ijk = malloc(9 * nn * sizeof *l->ijk), l->comp = malloc(3 * nn);
    if (!l->ijk || !l->comp) {
        fe_mg_destroy(G);
        return NULL;
    }
    for (size_t q = 0; q < 3 * nn; q++) {
        memcpy(l->ijk + 3 * q, ijk + 3 * (q / 3), 3 * sizeof *ijk);
        l->comp[q] = (int8_t)(q % 3);
    }
    l->A.n = 3 * nn;
    return G;
}

static void level_free(mg_level *l, int own_A)
{
    bsr_free(&l->B);
    if (own_A)
        fe_csr_free(&l->A);
    else
        free(l->A.xf), l->A.xf = NULL; /* the caller's matrix, the hierarchy's single copy */
    fe_csr_free(&l->P), fe_csr_free(&l->R);
    free(l->dinv), free(l->b), free(l->x), free(l->t), free(l->d);
    l->dinv = l->b = l->x = l->t = l->d = NULL;
}

void fe_mg_destroy(fe_mg *G)
{
    if (!G)
        return;
    for (int k = 0; k < MG_MAX_LEVELS; k++) {
        level_free(&G->L[k], k > 0);
        free(G->L[k].ijk), free(G->L[k].comp), free(G->L[k].gijk), free(G->L[k].gcomp);
    }
    free(G->dense), free(G->eig);
    free(G);
}

/* The coarse points of fine coordinate i: i/2 (weight 1) when even, the two
 * neighbours (1/2 each) when odd. Returns their count. */
static int parents(int32_t i, int32_t c[2], double w[2])
{
    if (i % 2 == 0)
        return c[0] = i / 2, w[0] = 1, 1;
    return c[0] = (i - 1) / 2, c[1] = (i + 1) / 2, w[0] = w[1] = 0.5, 2;
}

/* Slot of lattice point c (coarse coordinates), component comp. */
static size_t slot_index(const int32_t dim[3], int32_t i, int32_t j, int32_t k, int comp)
{
    return 3 * ((size_t)i + (size_t)dim[0] * ((size_t)j + (size_t)dim[1] * (size_t)k)) + (size_t)comp;
}

static int all_even(const int32_t *c)
{
    return c[0] % 2 == 0 && c[1] % 2 == 0 && c[2] % 2 == 0;
}

/* Coarse unknowns: the unmasked fine unknowns at even lattice points (every
 * second node along each axis), numbered in lattice order; slot[] maps the
 * coarse lattice (x fastest, then component) to them, SLOT_FIXED where a
 * Dirichlet ghost sits, -1 where there is nothing. Being fine unknowns
 * themselves, they make P contain the identity on them, so P has full rank
 * and P' A P stays positive definite. */
enum { SLOT_FIXED = -2 };

static int32_t *coarse_slots(const mg_level *f, const uint8_t *mask, int32_t dim[3], size_t *nc)
{
    dim[0] = dim[1] = dim[2] = 1;
    for (size_t q = 0; q < f->A.n + f->ng; q++)
        for (int a = 0; a < 3; a++) {
            int32_t c = q < f->A.n ? f->ijk[3 * q + a] : f->gijk[3 * (q - f->A.n) + a];
            if (c / 2 + 2 > dim[a])
                dim[a] = c / 2 + 2;
        }
    size_t ns = 3 * (size_t)dim[0] * dim[1] * dim[2];
    int32_t *slot = malloc(ns * sizeof *slot);
    if (!slot)
        return NULL;
    for (size_t s = 0; s < ns; s++)
        slot[s] = -1;
    for (size_t q = 0; q < f->A.n; q++) {
        const int32_t *c = f->ijk + 3 * q;
        if (!(mask && mask[q]) && all_even(c))
            slot[slot_index(dim, c[0] / 2, c[1] / 2, c[2] / 2, f->comp[q])] = 0;
    }
    for (size_t g = 0; g < f->ng; g++) {
        const int32_t *c = f->gijk + 3 * g;
        if (all_even(c))
            slot[slot_index(dim, c[0] / 2, c[1] / 2, c[2] / 2, f->gcomp[g])] = SLOT_FIXED;
    }
    *nc = 0;
    for (size_t s = 0; s < ns; s++)
        if (slot[s] == 0)
            slot[s] = (int32_t)(*nc)++;
    return slot;
}

/* The coarse level's ghosts: the fine ones at even points, halved. */
static int coarse_ghosts(const mg_level *f, mg_level *c)
{
    size_t ng = 0;
    free(c->gijk), free(c->gcomp);
    c->gijk = malloc(3 * (f->ng ? f->ng : 1) * sizeof *c->gijk), c->gcomp = malloc(f->ng ? f->ng : 1);
    if (!c->gijk || !c->gcomp)
        return -1;
    for (size_t g = 0; g < f->ng; g++)
        if (all_even(f->gijk + 3 * g)) {
            for (int a = 0; a < 3; a++)
                c->gijk[3 * ng + a] = f->gijk[3 * g + a] / 2;
            c->gcomp[ng++] = f->gcomp[g];
        }
    c->ng = ng;
    return 0;
}

/* The coarse level's coordinates and components from its slots. */
static int coarse_coords(mg_level *c, const int32_t *slot, const int32_t dim[3], size_t nc)
{
    free(c->ijk), free(c->comp);
    c->ijk = malloc(3 * (nc ? nc : 1) * sizeof *c->ijk), c->comp = malloc(nc ? nc : 1);
    if (!c->ijk || !c->comp)
        return -1;
    size_t ns = 3 * (size_t)dim[0] * dim[1] * dim[2];
    for (size_t s = 0; s < ns; s++) {
        if (slot[s] < 0)
            continue;
        size_t node = s / 3, q = (size_t)slot[s];
        c->ijk[3 * q] = (int32_t)(node % (size_t)dim[0]);
        c->ijk[3 * q + 1] = (int32_t)(node / (size_t)dim[0] % (size_t)dim[1]);
        c->ijk[3 * q + 2] = (int32_t)(node / ((size_t)dim[0] * dim[1]));
        c->comp[q] = (int8_t)(s % 3);
    }
    return 0;
}

/* P (fine x coarse): trilinear weights, none for masked fine unknowns.
 * Parents that are Dirichlet ghosts take their weight as the value 0 (the
 * interpolant falls to 0 at a fixed face); parents that do not exist
 * (outside the tissue, in the cavity) give theirs to the present ones, so
 * that constants (and rigid motions away from the edges) stay exact. With
 * the first rule for missing parents too, the block's fixed faces were
 * fine; with the second for fixed ones, CG on the block needed 160
 * iterations a solve instead of about 10. */
static int build_prolongation(mg_level *f, mg_level *c, const uint8_t *mask)
{
    int32_t dim[3];
    size_t nc = 0;
    int32_t *slot = coarse_slots(f, mask, dim, &nc);
    fe_csr *P = &f->P;
    P->n = f->A.n, P->ncol = nc;
    P->p = malloc((P->n + 1) * sizeof *P->p);
    P->j = malloc(8 * (P->n ? P->n : 1) * sizeof *P->j);
    P->x = malloc(8 * (P->n ? P->n : 1) * sizeof *P->x);
    if (!slot || !P->p || !P->j || !P->x || coarse_coords(c, slot, dim, nc) || coarse_ghosts(f, c)) {
        free(slot);
        return -1;
    }
    int64_t k = 0;
    P->p[0] = 0;
    for (size_t q = 0; q < P->n; q++) {
        int64_t k0 = k;
        double wsum = 0;
        int32_t cc[3][2];
        double w[3][2];
        int m[3];
        for (int a = 0; a < 3; a++)
            m[a] = parents(f->ijk[3 * q + a], cc[a], w[a]);
        for (int x = 0; x < m[0] && !(mask && mask[q]); x++)
            for (int y = 0; y < m[1]; y++)
                for (int z = 0; z < m[2]; z++) {
                    int32_t cq = slot[slot_index(dim, cc[0][x], cc[1][y], cc[2][z], f->comp[q])];
                    double wt = w[0][x] * w[1][y] * w[2][z];
                    if (cq >= 0)
                        P->j[k] = cq, P->x[k++] = wt;
                    if (cq >= 0 || cq == SLOT_FIXED)
                        wsum += wt;
                }
        for (int64_t t = k0; t < k; t++)
            P->x[t] /= wsum;
        P->p[q + 1] = k;
    }
    free(slot);
    c->A.n = nc;
    return 0;
}

/* dinv and work vectors of a level whose A is set. */
static int level_vectors(mg_level *l)
{
    size_t n = l->A.n ? l->A.n : 1;
    free(l->dinv), free(l->b), free(l->x), free(l->t), free(l->d);
    l->dinv = malloc(n * sizeof(double)), l->b = malloc(n * sizeof(double)), l->x = malloc(n * sizeof(double));
    l->t = malloc(n * sizeof(double)), l->d = malloc(n * sizeof(double));
    if (!l->dinv || !l->b || !l->x || !l->t || !l->d)
        return -1;
    for (size_t i = 0; i < l->A.n; i++) {
        double dg = 0;
        for (int64_t q = l->A.p[i]; q < l->A.p[i + 1]; q++)
            if ((size_t)l->A.j[q] == i)
                dg += l->A.x[q];
        l->dinv[i] = dg > 0 ? 1.0 / dg : 0.0;
    }
    return 0;
}

/* Whether level l's unknowns come in node triples: 3m + c is component c
 * of one node. Level 0's always do; a coarser one does unless a node kept
 * only some of its components (a mask by component). */
static int level_blocked(const mg_level *l)
{
    if (l->A.n % 3)
        return 0;
    for (size_t q = 0; q < l->A.n; q++)
        if (l->comp[q] != (int8_t)(q % 3) || memcmp(l->ijk + 3 * q, l->ijk + 3 * (q - q % 3), 3 * sizeof *l->ijk))
            return 0;
    return 1;
}

/* Level l's single-precision operator: by node blocks where it has them
 * and the kernel is not FE_MG_KERNEL_ROWS. */
static int level_single(mg_level *l, int kernel)
{
    int avx = 0;
#ifdef MG_HAVE_AVX
    avx = kernel == FE_MG_KERNEL_AUTO && __builtin_cpu_supports("avx");
#endif
    bsr_free(&l->B);
    /* Without AVX the blocks in plain C are slower than the rows
     * (mg_blocks: 0.0057 s against 0.0035 s a V-cycle at 24k DOFs). */
    if (kernel == FE_MG_KERNEL_ROWS || (kernel == FE_MG_KERNEL_AUTO && !avx) || !level_blocked(l))
        return csr_single(&l->A);
    free(l->A.xf), l->A.xf = NULL;
    if (bsr_build(&l->B, &l->A))
        return -1;
    l->B.avx = avx;
    return 0;
}

/* y = A x, or y = b - A x when b, on level l in single precision. */
static void level_apply(const mg_level *l, const double *b, const double *x, double *y)
{
    if (l->B.p)
        bsr_apply(&l->B, b, x, y);
    else
        csr_apply_f(&l->A, b, x, y);
}

/* The largest eigenvalue of D^-1 A: 30 power iterations from a
 * pseudo-random start (a fixed sequence, so deterministic; a smooth start
 * has too little of the top of the spectrum, and the estimate fell short
 * on finer meshes: Chebyshev then amplifies what lies above it, and CG on
 * the 126k-DOF block took 134 iterations a solve instead of 4), the Rayleigh
 * quotient in the D inner product raised by 20%, and never above the
 * Gershgorin bound max_i sum_j |a_ij| / a_ii. The products are the
 * V-cycle's own (single precision: level_single first), the sums in fixed
 * blocks: 30 products in double on one thread's vector loops were a
 * quarter of a setup. */
static void estimate_lmax(mg_level *l)
{
    size_t n = l->A.n;
    long nl = (long)n;
    double *v = l->t, *w = l->d, *dv = l->x, lam = 1, gersh = 0;
    uint64_t r = 88172645463325252ULL;
    for (size_t i = 0; i < n; i++) {
        r ^= r << 13, r ^= r >> 7, r ^= r << 17; /* xorshift64 */
        v[i] = (double)(r >> 11) / 9007199254740992.0 - 0.5;
        double row = 0;
        for (int64_t q = l->A.p[i]; q < l->A.p[i + 1]; q++)
            row += fabs(l->A.x[q]);
        gersh = fmax(gersh, row * l->dinv[i]);
    }
    const double *dinv = l->dinv;
    for (int it = 0; it < 30; it++) {
        level_apply(l, NULL, v, w);
#pragma omp parallel for schedule(static) if (nl > FE_MG_THREADS_FROM)
        for (long i = 0; i < nl; i++)
            w[i] *= dinv[i], dv[i] = dinv[i] > 0 ? v[i] / dinv[i] : 0;
        double num = dot(dv, w, n), den = dot(dv, v, n); /* D-weighted: v' A v / v' D v */
        lam = den > 0 ? num / den : 1;
        double nw = sqrt(dot(w, w, n));
#pragma omp parallel for schedule(static) if (nl > FE_MG_THREADS_FROM)
        for (long i = 0; i < nl; i++)
            v[i] = nw > 0 ? w[i] / nw : v[i];
    }
    l->lmax = fmin(1.2 * lam, gersh > 0 ? gersh : 1.2 * lam);
}

/* An indefinite coarsest operator (the tangent far from equilibrium):
 * V |L| V', SPD, so the V-cycle stays a CG preconditioner; eigenvalues
 * below 1e-12 of the largest are dropped. */
static int dense_indefinite(fe_mg *G, int n)
{
    int info = 0, lwork = -1;
    double wq = 0;
    G->eig = malloc((size_t)n * sizeof *G->eig);
    if (!G->eig)
        return -1;
    dsyev_("V", "L", &n, G->dense, &n, G->eig, &wq, &lwork, &info);
    lwork = (int)wq;
    double *work = malloc((size_t)(lwork > 1 ? lwork : 1) * sizeof *work), big = 0;
    if (!work)
        return -1;
    dsyev_("V", "L", &n, G->dense, &n, G->eig, work, &lwork, &info);
    free(work);
    for (int i = 0; i < n; i++)
        big = fmax(big, fabs(G->eig[i]));
    for (int i = 0; i < n; i++)
        G->eig[i] = fabs(G->eig[i]) > 1e-12 * big ? 1 / fabs(G->eig[i]) : 0;
    return info == 0 ? 0 : -1;
}

/* The coarsest operator densely factorised (Cholesky, or the eigenvalue
 * decomposition when it is not positive definite). */
static int dense_setup(fe_mg *G, const mg_level *l)
{
    int n = (int)l->A.n, info = 0;
    free(G->dense), free(G->eig);
    G->eig = NULL, G->dense = NULL;
    G->ndense = n;
    if (l->A.n > 8 * MG_COARSEST) /* coarsening stalled: no 100 MB+ dense matrix; the caller falls back */
        return -1;
    G->dense = calloc((size_t)n * (size_t)(n ? n : 1), sizeof(double));
    if (!G->dense)
        return -1;
    for (int pass = 0; pass < 2; pass++) {
        for (int i = 0; i < n; i++)
            for (int64_t q = l->A.p[i]; q < l->A.p[i + 1]; q++)
                G->dense[(size_t)i + (size_t)l->A.j[q] * (size_t)n] += l->A.x[q];
        if (pass == 1)
            return dense_indefinite(G, n);
        if (n > 0)
            dpotrf_("L", &n, G->dense, &n, &info);
        if (info == 0)
            return 0;
        memset(G->dense, 0, (size_t)n * (size_t)n * sizeof(double));
    }
    return -1;
}

/* x = the coarsest operator's inverse (or |.| inverse) applied to x. */
static void dense_solve(const fe_mg *G, double *x, double *t)
{
    int m = G->ndense, one = 1, info = 0;
    double d1 = 1, d0 = 0;
    if (m == 0)
        return;
    if (!G->eig) {
        dpotrs_("L", &m, &one, G->dense, &m, x, &m, &info);
        return;
    }
    dgemv_("T", &m, &m, &d1, G->dense, &m, x, &one, &d0, t, &one);
    for (int i = 0; i < m; i++)
        t[i] *= G->eig[i];
    dgemv_("N", &m, &m, &d1, G->dense, &m, t, &one, &d0, x, &one);
}

/* Level k + 1 from level k: P, R = P', A_c = R (A P). Smoothing P by a
 * damped Jacobi step (smoothed aggregation) was tried: at 128k DOF it took
 * CG from 222 to 199 iterations but the setup from 2 to 31 s (operator
 * complexity 1.23 -> 1.96). */
static int coarsen(fe_mg *G, int k, const uint8_t *mask)
{
    mg_level *f = &G->L[k], *c = &G->L[k + 1];
    fe_csr AP;
    memset(&AP, 0, sizeof AP);
    if (build_prolongation(f, c, mask) || csr_transpose(&f->P, &f->R) || csr_matmul(&f->A, &f->P, &AP))
        return fe_csr_free(&AP), -1;
    int rc = csr_matmul(&f->R, &AP, &c->A);
    fe_csr_free(&AP);
    return rc;
}

/* Level 0's ghosts: its fixed unknowns. */
static int fine_ghosts(mg_level *l, const uint8_t *fixed)
{
    size_t ng = 0;
    for (size_t q = 0; fixed && q < l->A.n; q++)
        ng += fixed[q] != 0;
    free(l->gijk), free(l->gcomp);
    l->gijk = malloc(3 * (ng ? ng : 1) * sizeof *l->gijk), l->gcomp = malloc(ng ? ng : 1);
    if (!l->gijk || !l->gcomp)
        return -1;
    l->ng = 0;
    for (size_t q = 0; fixed && q < l->A.n; q++)
        if (fixed[q]) {
            memcpy(l->gijk + 3 * l->ng, l->ijk + 3 * q, 3 * sizeof *l->gijk);
            l->gcomp[l->ng++] = l->comp[q];
        }
    return 0;
}

int fe_mg_setup(fe_mg *G, const fe_csr *A, const uint8_t *mask, const uint8_t *fixed)
{
    for (int k = 0; k < MG_MAX_LEVELS; k++)
        level_free(&G->L[k], k > 0);
    G->L[0].A.n = A->n;
    if (fine_ghosts(&G->L[0], fixed))
        return -1;
    G->L[0].A = *A;
    G->L[0].A.xf = NULL;
    G->nlev = 1;
    G->info.blocked_levels = 0;
    double nnz0 = (double)A->p[A->n], nnz = nnz0;
    for (;;) {
        int k = G->nlev - 1;
        mg_level *l = &G->L[k];
        if (level_vectors(l))
            return -1;
        G->info.n[k] = l->A.n, G->info.nnz[k] = (size_t)l->A.p[l->A.n];
        if (G->nlev == MG_MAX_LEVELS || l->A.n <= MG_COARSEST || (k > 0 && l->A.n > 0.7 * G->L[k - 1].A.n))
            break; /* coarse enough, or no longer coarsening */
        if (coarsen(G, k, k == 0 ? mask : NULL))
            return -1;
        G->nlev++;
        nnz += (double)G->L[k + 1].A.p[G->L[k + 1].A.n];
    }
    for (int k = 0; k < G->nlev - 1; k++) {
        if (level_single(&G->L[k], G->kernel) || csr_single(&G->L[k].P) || csr_single(&G->L[k].R))
            return -1;
        estimate_lmax(&G->L[k]);
        G->info.blocked_levels += G->L[k].B.p != NULL;
    }
    G->info.levels = G->nlev, G->info.complexity = nnz / nnz0;
    return dense_setup(G, &G->L[G->nlev - 1]);
}

/* Chebyshev smoothing of A x = b on level l (Saad, Iterative methods, alg.
 * 12.1, on D^-1 A over [lmax / ratio, lmax]); x = 0 on entry when zero. */
static void chebyshev(mg_level *l, int zero)
{
    size_t n = l->A.n;
    double b_ = l->lmax, a_ = b_ / MG_CHEB_RATIO, theta = 0.5 * (b_ + a_), delta = 0.5 * (b_ - a_);
    double sigma = theta / delta, rho = 1 / sigma;
    double *x = l->x, *r = l->t, *d = l->d;
    const double *b = l->b, *dinv = l->dinv;
    long nl = (long)n;
    for (int k = 0; k < MG_CHEB_DEGREE; k++) {
        /* The first residual is b itself when x = 0. */
        const double *rk = zero && k == 0 ? b : r;
        if (rk == r)
            level_apply(l, b, x, r);
        if (k == 0) {
#pragma omp parallel for schedule(static) if (nl > FE_MG_THREADS_FROM)
            for (long i = 0; i < nl; i++)
                d[i] = dinv[i] * rk[i] / theta, x[i] = (zero ? 0 : x[i]) + d[i];
            continue;
        }
        double rho1 = 1 / (2 * sigma - rho);
#pragma omp parallel for schedule(static) if (nl > FE_MG_THREADS_FROM)
        for (long i = 0; i < nl; i++)
            d[i] = rho1 * rho * d[i] + 2 * rho1 / delta * dinv[i] * r[i], x[i] += d[i];
        rho = rho1;
    }
}

/* l->x = V-cycle(l->b). */
static void vcycle(fe_mg *G, int k)
{
    mg_level *l = &G->L[k];
    size_t n = l->A.n;
    if (k == G->nlev - 1) {
        memcpy(l->x, l->b, n * sizeof *l->x);
        dense_solve(G, l->x, l->t);
        return;
    }
    mg_level *c = &G->L[k + 1];
    chebyshev(l, 1);
    level_apply(l, l->b, l->x, l->t);
    csr_apply_f(&l->R, NULL, l->t, c->b);
    vcycle(G, k + 1);
    csr_apply_f(&l->P, NULL, c->x, l->t);
    double *x = l->x, *t = l->t;
    long nl = (long)n;
#pragma omp parallel for schedule(static) if (nl > FE_MG_THREADS_FROM)
    for (long i = 0; i < nl; i++)
        x[i] += t[i];
    chebyshev(l, 0);
}

void fe_mg_refresh(fe_mg *G)
{
    /* Out of memory leaves the last values: still a preconditioner, CG
     * converges on it, only more slowly. */
    if (G->nlev > 1 && G->L[0].B.p)
        (void)bsr_refill(&G->L[0].B, &G->L[0].A);
    else if (G->nlev > 1)
        csr_single(&G->L[0].A);
}

void fe_mg_apply(fe_mg *G, const double *r, double *z)
{
    mg_level *l = &G->L[0];
    memcpy(l->b, r, l->A.n * sizeof *r);
    vcycle(G, 0);
    memcpy(z, l->x, l->A.n * sizeof *z);
}

int fe_mg_set_kernel(fe_mg *G, int kernel)
{
    G->kernel = kernel;
    G->info.blocked_levels = 0;
    for (int k = 0; k < G->nlev - 1; k++) {
        if (level_single(&G->L[k], kernel))
            return -1;
        G->info.blocked_levels += G->L[k].B.p != NULL;
    }
    return 0;
}

const fe_mg_info *fe_mg_get_info(const fe_mg *G)
{
    return &G->info;
}

double fe_mg_dot(const double *a, const double *b, size_t n)
{
    return dot(a, b, n);
}
