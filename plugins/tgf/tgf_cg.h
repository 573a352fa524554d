/* tgf_cg.h - matrix-free conjugate gradients for the TGF matrix of
 * tgf_solver.h on the whole HCP box: the 12-neighbour stencil is applied
 * straight from the lattice's index deltas, so a cavity change costs one
 * pass over the diagonal instead of a sparse-matrix assembly. Cavity sites
 * hold 0 in every vector. */
#ifndef TGF_CG_H
#define TGF_CG_H

#include "bct_plugin.h"
#include "hcp.h"

typedef struct tgf_cg tgf_cg;

/* Returns the CG state for lattice h (copied) or NULL (out of memory).
 * Caller owns it: free with tgf_cg_destroy. */
tgf_cg *tgf_cg_create(const bct_hcp *h, int outer_fixed);

/* Sets the operator: A_ii = diag + w*(#tissue neighbours [+ #outside-box
 * neighbours if outer fixed]), A_ij = -w between tissue neighbours. Only
 * the sites where empty differs from the last call cost work. Returns 0, or
 * -1 when out of memory. */
int tgf_cg_set(tgf_cg *g, const unsigned char *empty, double diag, double w);

/* Number of tissue sites (unknowns) of the last tgf_cg_set. */
long tgf_cg_unknowns(const tgf_cg *g);

/* Solves A x = b (all h->n sites; b ignored and x set to 0 on the cavity),
 * Jacobi-preconditioned, from the initial guess in x, until
 * |r| <= rtol*|b| for the residual r computed in double (the iterations
 * themselves run in float, inside iterative refinement). Adds the
 * iterations to *iters. Returns 0 or -1 with a message (no convergence,
 * breakdown, NaN). */
int tgf_cg_solve(tgf_cg *g, const double *b, double *x, double rtol, long *iters, bct_error *err);

void tgf_cg_destroy(tgf_cg *g);

#endif
