/* fe_mg.h - a multigrid preconditioner for the mechanics tangent on the
 * voxel hierarchy: each coarser level is the node lattice of every second
 * voxel corner, the prolongation is trilinear interpolation per displacement
 * component (which reproduces the rigid-body modes exactly, being linear in
 * x), and the coarse operators are Galerkin products P' A P, so the skin,
 * the cavity and the Dirichlet nodes are seen by every level through A
 * itself. Chebyshev smoothing (point Jacobi; its products in single
 * precision by 3 x 3 node blocks, see fe_mg_set_kernel), a dense Cholesky on the
 * coarsest level (|eigen|-decomposition where that is indefinite). One
 * V-cycle is symmetric (positive definite where the tangent is): a CG
 * preconditioner. Deterministic for any number of threads (rows are
 * independent; no reductions across threads). */
#ifndef FE_MG_H
#define FE_MG_H

#include <stddef.h>
#include <stdint.h>

/* A square sparse matrix in compressed rows, full (both triangles) for the
 * symmetric operators here. */
typedef struct fe_csr {
    size_t   n;
    int64_t *p;         /* n + 1 */
    int32_t *j;         /* p[n] column indices */
    double  *x;         /* p[n] values */
    size_t   ncol;      /* columns (n for a square one) */
    float   *xf;        /* the values in single precision (the V-cycle's), or NULL */
} fe_csr;

/* Loops shorter than this run on one thread: under load, a parallel region
 * on a few thousand rows costs more in waiting for the other thread than it
 * saves (mechanics_scale_mg_uniaxial, 2187 DOFs: 14 s wall for 5 s of CPU).
 * The results do not depend on it (rows are independent, sums in blocks). */
#define FE_MG_THREADS_FROM 20000

/* y = A x, rows split across threads. */
void fe_csr_multiply(const fe_csr *A, const double *x, double *y);
void fe_csr_free(fe_csr *A);

typedef struct fe_mg fe_mg;

typedef struct fe_mg_info {
    int    levels;
    size_t n[16];         /* unknowns per level */
    size_t nnz[16];       /* stored entries per level */
    double complexity;    /* sum of nnz over the levels / nnz of the finest */
    int    blocked_levels; /* smoothed levels multiplied by 3 x 3 node blocks */
} fe_mg_info;

/* The hierarchy for unknowns 3 node + c with lattice coordinates ijk (3 per
 * node, voxel-corner indices). Caller owns: fe_mg_destroy. NULL when out of
 * memory. */
fe_mg *fe_mg_create(size_t nn, const int32_t *ijk);
void   fe_mg_destroy(fe_mg *G);

/* Builds the coarse operators of the fine matrix A (borrowed; it must stay
 * valid while the hierarchy is applied). Unknowns with mask[dof] != 0 are
 * not interpolated (Dirichlet or orphan: their rows in A are diagonal);
 * those with fixed[dof] != 0 (may be NULL) are Dirichlet: interpolation
 * falls to 0 towards them, while it extrapolates past missing ones.
 * Returns 0, or -1 (out of memory). */
int fe_mg_setup(fe_mg *G, const fe_csr *A, const uint8_t *mask, const uint8_t *fixed);

/* The finest level's single-precision values from A's current ones (after
 * A was refilled; the coarser levels keep those of the setup). */
void fe_mg_refresh(fe_mg *G);

/* z = one V-cycle applied to r (z = B r, B symmetric positive definite). */
void fe_mg_apply(fe_mg *G, const double *r, double *z);

const fe_mg_info *fe_mg_get_info(const fe_mg *G);

/* How the V-cycle multiplies (single precision, sums in double). AUTO (the
 * default): by 3 x 3 node blocks with AVX where the CPU has it and a
 * level's unknowns come in node triples, else by rows; BLOCKS: the blocks in plain
 * C, the same bits (the AVX kernel does the same operations lane by lane);
 * ROWS: compressed rows, one index an entry (the products before the
 * blocks). For tests and benchmarks; set after fe_mg_setup, it applies to
 * the hierarchy set up and to later setups. Returns 0, or -1 out of
 * memory. */
enum { FE_MG_KERNEL_AUTO = 0, FE_MG_KERNEL_BLOCKS = 1, FE_MG_KERNEL_ROWS = 2 };
int fe_mg_set_kernel(fe_mg *G, int kernel);

/* a . b summed in fixed blocks of 4096 terms, so the same for any number
 * of threads. */
double fe_mg_dot(const double *a, const double *b, size_t n);

#endif
