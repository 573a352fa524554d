/* tgf_solver.h - the SPD linear systems of the implicit TGF step on the HCP
 * lattice, solved with SuiteSparse CHOLMOD.
 *
 * The matrix, for tissue sites i with tissue neighbours j (thesis eq. 3.2
 * discretised, see plugins/tgf/README.md):
 *   A_ii = diag + w * (#tissue neighbours of i + #outside-box neighbours if outer fixed)
 *   A_ij = -w
 * which is (diag*I - w*sum_j(c_j - c_i)); with w = coef * nu/(2a^2), a = 2r,
 * it is diag*I - coef*nu*Lap. Cavity sites carry no unknown.
 *
 * Two ways to keep CHOLMOD's symbolic analysis:
 *  TGF_PATTERN_FIXED: the matrix spans the whole box; cavity sites are
 *    decoupled identity rows (their couplings stored as explicit zeros), so
 *    the pattern never changes and one cholmod_analyze serves every step.
 *  TGF_PATTERN_REANALYZE: the matrix spans only the tissue sites, and is
 *    re-analysed whenever the cavity changes.
 *
 * TGF_SOLVER_CG replaces CHOLMOD by matrix-free conjugate gradients with a
 * Jacobi preconditioner (tgf_cg.h) on the same operator, warm-started from
 * the previous field: the implicit-Euler matrix is I + O(h*nu/a^2), so well
 * conditioned that a few iterations suffice (README, "Solvers and speed"). */
#ifndef TGF_SOLVER_H
#define TGF_SOLVER_H

#include "bct_plugin.h"
#include "hcp.h"

enum { TGF_PATTERN_FIXED = 0, TGF_PATTERN_REANALYZE = 1 };
enum { TGF_SOLVER_CHOLMOD = 0, TGF_SOLVER_CG = 1 };

/* Cumulative wall-clock seconds and counts, for the bench and the README. */
typedef struct tgf_times {
    double analyze_s, factor_s, solve_s, assemble_s;
    long   analyses, factorizations, solves;
    long   unknowns;        /* size of the last analysed matrix */
    double lnz, flops;      /* CHOLMOD's nnz(L) and factor flop count, last analysis */
    long   cg_iterations;   /* summed over all CG solves */
} tgf_times;

typedef struct tgf_solver tgf_solver;

/* Returns a solver (kind TGF_SOLVER_*) for lattice h (copied), or NULL with
 * a message; cg_rtol is the CG stopping rule |r| <= cg_rtol*|b|. The caller
 * owns it: free with tgf_solver_destroy. */
tgf_solver *tgf_solver_create(const bct_hcp *h, int kind, int pattern, int outer_fixed,
                              double cg_rtol, bct_error *err);

/* Assembles A for the tissue sites (empty[s] == 0) and factors it: analysis
 * first if there is none yet or, in TGF_PATTERN_REANALYZE, if
 * pattern_changed. Returns 0, or -1 with a message (matrix not positive
 * definite, out of memory). */
int tgf_solver_factor(tgf_solver *s, const unsigned char *empty, int pattern_changed,
                      double diag, double w, bct_error *err);

/* Only the numbering, the pattern and CHOLMOD's symbolic analysis for the
 * mask (all values 1): nnz(L) and the factor's flop count land in the
 * times, for a lattice too large to factor in a benchmark. */
int tgf_solver_analyze(tgf_solver *s, const unsigned char *empty, bct_error *err);

/* Solves A x = b with the last factorisation; b and x span all h->n sites
 * (x is 0 on empty sites, b there is ignored). x must not alias b: on entry
 * it is CG's initial guess (ignored by CHOLMOD). */
int tgf_solver_solve(tgf_solver *s, const double *b, double *x, bct_error *err);

const tgf_times *tgf_solver_times(const tgf_solver *s);
void tgf_solver_destroy(tgf_solver *s);

#endif
