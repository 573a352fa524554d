/* fe_sparse.h - the global tangent of the mechanics plugins: a symmetric
 * sparse matrix (upper triangle, compressed columns) whose pattern is built
 * once from the mesh connectivity, refilled every Newton iteration, and
 * factorised with CHOLMOD (supernodal Cholesky; the symbolic analysis is done
 * once) or, when the tangent is not positive definite or UMFPACK is asked
 * for, with UMFPACK on the full matrix (its symbolic analysis also once).
 * Newton systems go first to CG on an earlier factor; the unknowns of the
 * cavity's nodes (the near block) are ordered last so that, when elements
 * come back, that factor is corrected by a small dense one instead of being
 * replaced. */
#ifndef FE_SPARSE_H
#define FE_SPARSE_H

#include <stddef.h>
#include <stdint.h>

#include "bct_plugin.h"

/* FE_SOLVER_MG: CG preconditioned by the voxel-hierarchy multigrid
 * (fe_mg.h); needs fe_sparse_set_grid, and falls back to CHOLMOD when CG
 * fails (an indefinite tangent). */
enum { FE_SOLVER_CHOLMOD = 0, FE_SOLVER_UMFPACK = 1, FE_SOLVER_MG = 2 };

typedef struct fe_sparse fe_sparse;

typedef struct fe_sparse_stats {
    size_t n, nnz;          /* unknowns, stored upper entries */
    int    factorisations, cholmod_fallbacks, umfpack_used;
    double lnz, flops;      /* CHOLMOD's analysis: entries of L, flops per factorisation */
    int    pcg_solves, pcg_iters; /* solves done by CG on an earlier factor */
    size_t m_near;          /* unknowns of the near block (ordered last), 0: none */
    int    near_updates;    /* near-block refactorisations (fe_sparse_mark_changed) */
    double t_analyse, t_factor, t_solve, t_near; /* seconds, accumulated */
    /* multigrid */
    int    mg_setups, mg_solves, mg_iters, mg_fallbacks;
    int    mg_truncated;    /* CG solves stopped at negative curvature (an indefinite tangent) */
    double t_mg_setup, t_mg_solve; /* seconds, accumulated; t_mg_solve includes CG */
    int    mg_levels;
    double mg_complexity;   /* stored entries of all levels / of the finest */
    size_t mg_coarsest;     /* unknowns of the coarsest (dense) level */
    int    mg_blocked;      /* smoothed levels multiplied by 3 x 3 node blocks (fe_mg_set_kernel) */
} fe_sparse_stats;

/* Pattern of 3 unknowns per node for all ne tetrahedra (4 nodes each; the
 * caller may later skip elements, never add new ones). Caller owns. */
fe_sparse *fe_sparse_create(size_t nn, size_t ne, const int32_t *tet, bct_error *err);
void       fe_sparse_destroy(fe_sparse *S);

void fe_sparse_zero(fe_sparse *S);
/* Adds the 12x12 element matrix Ke of element e, skipping rows and columns
 * whose dof is fixed (fixed[dof] != 0; may be NULL). */
void fe_sparse_add_element(fe_sparse *S, size_t e, const double *Ke, const uint8_t *fixed);
/* The same restricted to the columns of the nodes of part (of nparts, see
 * fe_sparse_node_part): threads that each own a part and add the elements
 * in the same order fill every entry in that order, as one thread would. */
void fe_sparse_add_element_part(fe_sparse *S, size_t e, const double *Ke, const uint8_t *fixed, int part,
                                int nparts);
/* The part owning node j: blocks of 64 nodes dealt round, so that the
 * nodes of a run of consecutive elements spread over all the parts. */
static inline int fe_sparse_node_part(int32_t j, int nparts)
{
    return (int)(((uint32_t)j >> 6) % (uint32_t)nparts);
}
/* The stored values (upper triangle, CHOLMOD's order; tests). */
const double *fe_sparse_values(const fe_sparse *S, size_t *nnz);
void fe_sparse_add_diag(fe_sparse *S, size_t dof, double v);
double fe_sparse_diag(const fe_sparse *S, size_t dof);
/* y = A x for the stored symmetric matrix (tests). */
void fe_sparse_multiply(const fe_sparse *S, const double *x, double *y);

/* Factorises the current values and solves A x = b. With FE_SOLVER_CHOLMOD a
 * matrix that is not positive definite goes to UMFPACK (counted in stats).
 * Returns 0, or -1 with a message (singular matrix). */
int fe_sparse_solve(fe_sparse *S, int solver, const double *b, double *x, bct_error *err);

/* As fe_sparse_solve, but first tries conjugate gradients preconditioned by
 * the last CHOLMOD factor (of earlier values) to ||A x - b|| <= tol ||b||;
 * factorises only when that fails or the factor is missing or has aged. */
int fe_sparse_solve_reuse(fe_sparse *S, int solver, const double *b, double *x, double tol, bct_error *err);

/* CG preconditioned by the multigrid to ||A x - b|| <= tol ||b||, its
 * hierarchy kept over solves while CG converges well with it. Where the
 * tangent is indefinite CG stops at the negative curvature and returns the
 * descent direction it has (truncated Newton); CHOLMOD when CG fails
 * otherwise (no convergence, no hierarchy). warm: x holds the first guess (else CG starts from 0). */
int fe_sparse_solve_mg(fe_sparse *S, const double *b, double *x, double tol, int warm, bct_error *err);

/* The near block: unknowns (near[dof] != 0) whose rows and columns may
 * change a lot between solves, the nodes of the elements a cavity removed.
 * Must come before the first CHOLMOD factorisation, which then orders them
 * last; later calls are ignored. With them last, the trailing block L_NN
 * of the factor gives their Schur complement L_NN L_NN', so a new near block
 * costs a dense factorisation of that size instead of a new sparse one. */
void fe_sparse_set_near(fe_sparse *S, const uint8_t *near);

/* The values of the near block changed a lot (elements came back or went):
 * the next fe_sparse_solve_reuse corrects the preconditioner's near block to
 * the current values before its CG, and the next multigrid solve builds a
 * new hierarchy. */
void fe_sparse_mark_changed(fe_sparse *S);

/* Lattice coordinates of the nodes (3 per node, voxel-corner indices),
 * copied: what FE_SOLVER_MG coarsens; dirichlet (3 per node, borrowed, read
 * at each multigrid setup; may be NULL): the prescribed unknowns. Returns
 * 0 or -1 (out of memory). */
int fe_sparse_set_grid(fe_sparse *S, const int32_t *ijk, const uint8_t *dirichlet);

const fe_sparse_stats *fe_sparse_get_stats(const fe_sparse *S);

/* For benchmarks: the full matrix the multigrid path multiplies with and
 * its hierarchy (NULL before the first multigrid solve); borrowed. */
const struct fe_csr *fe_sparse_full(const fe_sparse *S);
struct fe_mg *fe_sparse_mg(const fe_sparse *S);

#endif
