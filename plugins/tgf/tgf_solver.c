/* tgf_solver.c - assembly of the implicit TGF matrix on the HCP lattice and
 * its Cholesky factorisation with CHOLMOD (SuiteSparse_long interface, so
 * the 120^3 lattice fits). */
#include "tgf_solver.h"

#include "tgf_cg.h"

#include <cholmod.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct tgf_solver {
    bct_hcp h;
    int kind, pattern, outer_fixed;
    double cg_rtol;
    tgf_cg *cg;                 /* TGF_SOLVER_CG: no sparse matrix at all */
    int factored;               /* CG: the operator is set */
    cholmod_common cm;
    cholmod_sparse *A;          /* upper triangle (stype = 1), sorted columns */
    cholmod_factor *L;
    cholmod_dense *B, *X, *Y, *E;
    SuiteSparse_long *unk;      /* site -> unknown, -1 on cavity sites (REANALYZE) */
    SuiteSparse_long *site;     /* unknown -> site */
    unsigned char *empty;       /* mask the current A was built for */
    tgf_times t;
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

tgf_solver *tgf_solver_create(const bct_hcp *h, int kind, int pattern, int outer_fixed,
                              double cg_rtol, bct_error *err)
{
    tgf_solver *s = calloc(1, sizeof *s);
    if (!s) {
        bct_error_set(err, "tgf-implicit: out of memory");
        return NULL;
    }
    s->h = *h;
    s->kind = kind;
    s->cg_rtol = cg_rtol;
    s->pattern = pattern;
    s->outer_fixed = outer_fixed;
    s->unk = malloc(h->n * sizeof *s->unk);
    s->site = malloc(h->n * sizeof *s->site);
    s->empty = calloc(h->n, 1);
    if (kind == TGF_SOLVER_CG)
        s->cg = tgf_cg_create(h, outer_fixed);
    if (!s->unk || !s->site || !s->empty || (kind == TGF_SOLVER_CG && !s->cg)) {
        tgf_cg_destroy(s->cg);
        free(s->unk), free(s->site), free(s->empty), free(s);
        bct_error_set(err, "tgf-implicit: out of memory for a %zu-site lattice", h->n);
        return NULL;
    }
    cholmod_l_start(&s->cm);
    s->cm.print = 0;            /* errors come back through bct_error, not stdout */

    return s;
}

/* Numbers the unknowns: every site (FIXED) or the tissue sites (REANALYZE). */
static SuiteSparse_long number_unknowns(tgf_solver *s, const unsigned char *empty)
{
    SuiteSparse_long n = 0;
    for (size_t q = 0; q < s->h.n; q++) {
        int keep = s->pattern == TGF_PATTERN_FIXED || !empty[q];
        s->unk[q] = keep ? n : -1;
        if (keep)
            s->site[n++] = (SuiteSparse_long)q;
    }
    return n;
}

/* Row indices (< u) of the upper-triangle column u, ascending. */
static int column_rows(const tgf_solver *s, SuiteSparse_long u, SuiteSparse_long rows[BCT_HCP_NB])
{
    int i, j, k, m = 0;
    size_t nb[BCT_HCP_NB];
    bct_hcp_ijk(&s->h, (size_t)s->site[u], &i, &j, &k);
    int n = bct_hcp_neighbors(&s->h, i, j, k, nb);
    for (int q = 0; q < n; q++) {
        SuiteSparse_long v = s->unk[nb[q]];
        if (v < 0 || v >= u)
            continue;
        int p = m++;
        while (p > 0 && rows[p - 1] > v) /* insertion sort of <= 12 entries */
            rows[p] = rows[p - 1], p--;
        rows[p] = v;
    }
    return m;
}

/* Builds the pattern of A (values filled later). */
static int build_pattern(tgf_solver *s, SuiteSparse_long n, bct_error *err)
{
    cholmod_l_free_sparse(&s->A, &s->cm);
    s->A = cholmod_l_allocate_sparse(n, n, (size_t)n * 7, 1, 1, 1, CHOLMOD_REAL, &s->cm);
    if (!s->A)
        return bct_error_set(err, "tgf-implicit: cannot allocate a %ld-unknown matrix", (long)n);
    SuiteSparse_long *Ap = s->A->p, *Ai = s->A->i, nz = 0;
    for (SuiteSparse_long u = 0; u < n; u++) {
        SuiteSparse_long rows[BCT_HCP_NB];
        int m = column_rows(s, u, rows);
        Ap[u] = nz;
        for (int q = 0; q < m; q++)
            Ai[nz++] = rows[q];
        Ai[nz++] = u;           /* diagonal last: the largest row index */
    }
    Ap[n] = nz;
    s->t.unknowns = (long)n;
    return 0;
}

/* Fills the values of A from the mask; see the matrix in tgf_solver.h. */
static void fill_values(tgf_solver *s, const unsigned char *empty, double diag, double w)
{
    SuiteSparse_long n = (SuiteSparse_long)s->A->ncol, *Ap = s->A->p, *Ai = s->A->i;
    double *Ax = s->A->x;
    for (SuiteSparse_long u = 0; u < n; u++) {
        size_t q = (size_t)s->site[u], nb[BCT_HCP_NB];
        int i, j, k, tissue = 0;
        bct_hcp_ijk(&s->h, q, &i, &j, &k);
        int m = bct_hcp_neighbors(&s->h, i, j, k, nb);
        for (int r = 0; r < m; r++)
            tissue += !empty[nb[r]];
        for (SuiteSparse_long p = Ap[u]; p < Ap[u + 1] - 1; p++) {
            size_t t = (size_t)s->site[Ai[p]];
            Ax[p] = (empty[q] || empty[t]) ? 0.0 : -w;
        }
        if (empty[q]) {
            Ax[Ap[u + 1] - 1] = 1.0;    /* decoupled cavity site (FIXED only) */
            continue;
        }
        /* Missing neighbours: dropped (no-flux) or held at c = 0 (fixed). */
        int ghosts = s->outer_fixed ? BCT_HCP_NB - m : 0;
        Ax[Ap[u + 1] - 1] = diag + w * (tissue + ghosts);
    }
}

static int analyze(tgf_solver *s, bct_error *err)
{
    double t0 = now_s();
    cholmod_l_free_factor(&s->L, &s->cm);
    s->L = cholmod_l_analyze(s->A, &s->cm);
    if (!s->L)
        return bct_error_set(err, "tgf-implicit: cholmod_analyze failed (status %d)", s->cm.status);
    s->t.analyze_s += now_s() - t0;
    s->t.analyses++;
    s->t.unknowns = (long)s->A->ncol;
    s->t.lnz = s->cm.lnz;
    s->t.flops = s->cm.fl;

    return 0;
}

int tgf_solver_analyze(tgf_solver *s, const unsigned char *empty, bct_error *err)
{
    SuiteSparse_long n = number_unknowns(s, empty);
    if (n == 0)
        return bct_error_set(err, "tgf-implicit: the cavity fills the whole lattice, no tissue to solve on");
    if (build_pattern(s, n, err))
        return -1;
    fill_values(s, empty, 1.0, 1.0);
    memcpy(s->empty, empty, s->h.n);
    return analyze(s, err);
}

int tgf_solver_factor(tgf_solver *s, const unsigned char *empty, int pattern_changed,
                      double diag, double w, bct_error *err)
{
    double t0 = now_s();
    if (s->kind == TGF_SOLVER_CG) {
        if (tgf_cg_set(s->cg, empty, diag, w))
            return bct_error_set(err, "tgf-implicit: out of memory for the CG operator");
        s->t.assemble_s += now_s() - t0;
        s->t.unknowns = tgf_cg_unknowns(s->cg);
        s->factored = 1;
        return 0;
    }
    int fresh = !s->A || (s->pattern == TGF_PATTERN_REANALYZE && pattern_changed);
    if (fresh) {
        SuiteSparse_long n = number_unknowns(s, empty);
        if (n == 0)
            return bct_error_set(err, "tgf-implicit: the cavity fills the whole lattice, no tissue to solve on");
        if (build_pattern(s, n, err))
            return -1;
    }
    fill_values(s, empty, diag, w);
    memcpy(s->empty, empty, s->h.n);
    s->t.assemble_s += now_s() - t0;
    if ((fresh || !s->L) && analyze(s, err))
        return -1;
    t0 = now_s();
    if (!cholmod_l_factorize(s->A, s->L, &s->cm) || s->cm.status == CHOLMOD_NOT_POSDEF)
        return bct_error_set(err, "tgf-implicit: the TGF matrix is not positive definite (column %ld); "
                                  "lambda_per_day = 0 in steady mode needs outer = fixed and tissue touching the box",
                             (long)s->L->minor);
    s->t.factor_s += now_s() - t0;
    s->t.factorizations++;
    return 0;
}

int tgf_solver_solve(tgf_solver *s, const double *b, double *x, bct_error *err)
{
    if (s->kind == TGF_SOLVER_CG) {
        if (!s->factored)
            return bct_error_set(err, "tgf-implicit: solve before factor");
        double t0 = now_s();
        int rc = tgf_cg_solve(s->cg, b, x, s->cg_rtol, &s->t.cg_iterations, err);
        s->t.solve_s += now_s() - t0;
        s->t.solves++;
        return rc;
    }
    if (!s->L)
        return bct_error_set(err, "tgf-implicit: solve before factor");
    double t0 = now_s();
    SuiteSparse_long n = (SuiteSparse_long)s->A->ncol;
    if (s->B && s->B->nrow != (size_t)n)
        cholmod_l_free_dense(&s->B, &s->cm);    /* the tissue count changed */
    if (!s->B && !(s->B = cholmod_l_zeros((size_t)n, 1, CHOLMOD_REAL, &s->cm)))
        return bct_error_set(err, "tgf-implicit: out of memory for the right-hand side");
    double *Bx = s->B->x;
    for (SuiteSparse_long u = 0; u < n; u++)
        Bx[u] = s->empty[s->site[u]] ? 0.0 : b[s->site[u]];
    if (!cholmod_l_solve2(CHOLMOD_A, s->L, s->B, NULL, &s->X, NULL, &s->Y, &s->E, &s->cm))
        return bct_error_set(err, "tgf-implicit: cholmod_solve failed (status %d)", s->cm.status);
    const double *Xx = s->X->x;
    for (size_t q = 0; q < s->h.n; q++)
        x[q] = 0.0;
    for (SuiteSparse_long u = 0; u < n; u++)
        x[s->site[u]] = s->empty[s->site[u]] ? 0.0 : Xx[u];
    s->t.solve_s += now_s() - t0;
    s->t.solves++;
    return 0;
}

const tgf_times *tgf_solver_times(const tgf_solver *s)
{
    return &s->t;
}

void tgf_solver_destroy(tgf_solver *s)
{
    if (!s)
        return;
    cholmod_l_free_sparse(&s->A, &s->cm);
    cholmod_l_free_factor(&s->L, &s->cm);
    cholmod_l_free_dense(&s->B, &s->cm);
    cholmod_l_free_dense(&s->X, &s->cm);
    cholmod_l_free_dense(&s->Y, &s->cm);
    cholmod_l_free_dense(&s->E, &s->cm);
    cholmod_l_finish(&s->cm);
    tgf_cg_destroy(s->cg);
    free(s->unk), free(s->site), free(s->empty);
    free(s);
}
