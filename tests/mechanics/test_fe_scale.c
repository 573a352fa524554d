/* test_fe_scale.c - mechanics at scale: threaded assembly gives the tangent
 * and residual of one thread bit for bit, and the multigrid path (CG with
 * the voxel-hierarchy multigrid) agrees with CHOLMOD within the Newton
 * tolerance on the analytic cases (uniaxial stretch, patch test, column
 * under self-weight) and on a coarse phantom, also in a re-solve after the
 * cavity changed (mg_resolve). The V-cycle's products by 3 x 3 node
 * blocks: the AVX kernel gives the plain kernel's bits, and both the
 * compressed rows' V-cycle within rounding (mg_blocks). Run as:
 * test_fe_scale <case>. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "cavity.h"
#include "fe_mg.h"
#include "fe_plugin.h"
#include "fe_testutil.h"

/* A phantom under gravity at voxel mm (skin 30 kPa, as the plugin's
 * default), chest wall and skin bands fixed. Caller destroys both. */
static fe_model *phantom_model(double voxel, int solver, fe_mesh **mesh)
{
    fe_phantom ph = {{60, 55, 60}, 2, 0.6, voxel};
    double skin_scale;
    bct_error err = {0};
    fe_labels *L = fe_labels_phantom(&ph, &skin_scale, &err);
    *mesh = fe_mesh_from_labels(L, skin_scale, &err);
    fe_labels_destroy(L);
    fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, 1000, 9000, 1000);
    o.mat[FE_SKIN].mu = 30e3, o.mat[FE_SKIN].lambda = 270e3;
    o.gravity[2] = -9.81;
    o.tol = 1e-8;
    o.solver = solver;
    o.reuse_factor = 1;
    fe_model *M = fe_model_create(*mesh, &o, &err);
    fe_model_fix_anatomy(M, 10e-3);
    return M;
}

/* The tangent and residual at a deformed state (a fixed pattern of up to
 * 0.1 mm on a 4 mm phantom, above the size from which assembly uses
 * threads) assembled with 1, 2 and 3 threads: memcmp-identical. */
static int test_threads(void)
{
    fe_mesh *m;
    fe_model *M = phantom_model(4, FE_SOLVER_CHOLMOD, &m);
    size_t nnz, n = 3 * m->nn;
    CHECK(m->ne > FE_THREADS_FROM, "%zu elements: assembly would not use threads", m->ne);
    for (size_t i = 0; i < n; i++)
        M->u[i] = 1e-4 * sin(0.37 * (double)i);
    double *K1 = NULL, *R1 = malloc(n * sizeof *R1);
    int max_threads = omp_get_max_threads();
    for (int nt = 1; nt <= 3; nt++) {
        omp_set_num_threads(nt);
        CHECK(fe_model_assemble(M, 0.7) == 0, "assembly failed");
        const double *K = fe_sparse_values(M->K, &nnz);
        if (nt == 1) {
            K1 = malloc(nnz * sizeof *K1);
            memcpy(K1, K, nnz * sizeof *K1), memcpy(R1, M->R, n * sizeof *R1);
            continue;
        }
        int same_K = memcmp(K1, K, nnz * sizeof *K1) == 0, same_R = memcmp(R1, M->R, n * sizeof *R1) == 0;
        double rn = 0;
        for (size_t i = 0; i < n; i++)
            rn += M->R[i] * M->R[i];
        printf("threads: %d threads against 1 (%zu elements): tangent (%zu entries) %s, residual (%zu, norm %.3e N) "
               "%s\n", nt, m->ne, nnz, same_K ? "bit-identical" : "DIFFERS", n, sqrt(rn),
               same_R ? "bit-identical" : "DIFFERS");
        CHECK(same_K && same_R, "threaded assembly differs from one thread");
    }
    omp_set_num_threads(max_threads);
    free(K1), free(R1);
    fe_model_destroy(M);
    fe_mesh_destroy(m);
    /* The multigrid path: the same gravity solve with 1 and 2 threads. */
    double *u1 = NULL;
    for (int nt = 1; nt <= 2; nt++) {
        omp_set_num_threads(nt);
        M = phantom_model(4, FE_SOLVER_MG, &m);
        bct_error err = {0};
        CHECK(fe_model_solve(M, 1, 1, &err) == 0, "%s", err.msg);
        if (nt == 1)
            u1 = malloc(n * sizeof *u1), memcpy(u1, M->u, n * sizeof *u1);
        else {
            int same = memcmp(u1, M->u, n * sizeof *u1) == 0;
            printf("threads: multigrid gravity solve (%zu DOFs), 2 threads against 1: displacements %s\n", n,
                   same ? "bit-identical" : "DIFFER");
            CHECK(same, "the multigrid path depends on the number of threads");
        }
        fe_model_destroy(M);
        fe_mesh_destroy(m);
    }
    omp_set_num_threads(max_threads);
    free(u1);
    return 0;
}

/* Largest |u_a - u_b| over the dofs, and largest |u_a|. */
static double max_diff(const double *a, const double *b, size_t n, double *amax)
{
    double d = 0;
    *amax = 0;
    for (size_t i = 0; i < n; i++)
        d = fmax(d, fabs(a[i] - b[i])), *amax = fmax(*amax, fabs(a[i]));
    return d;
}

/* The multigrid was used (levels, solves) and never fell back. */
static void check_mg_used(const fe_model *M, const char *what)
{
    const fe_sparse_stats *st = fe_sparse_get_stats(M->K);
    printf("%s: multigrid %d levels, %d setups, %d CG solves, %d iterations, %d fallbacks\n", what, st->mg_levels,
           st->mg_setups, st->mg_solves, st->mg_iters, st->mg_fallbacks);
    CHECK(st->mg_levels >= 2 && st->mg_solves > 0 && st->mg_fallbacks == 0 && st->factorisations == 0,
          "%s: the multigrid path was not what solved", what);
}

/* Uniaxial stretch 1.4 of a neo-Hookean cube (8^3 voxels, symmetry
 * planes): the stress against the analytic one, and the two paths. */
static int test_mg_uniaxial(void)
{
    double mu = 1000, lambda = 9000, l1 = 1.4, L = 0.01, u[2][3 * 9 * 9 * 9], s11 = 0;
    int n[3] = {8, 8, 8};
    for (int q = 0; q < 2; q++) {
        fe_mesh *m = fe_test_box(n, 10.0 / 8, FE_FAT);
        fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, mu, lambda, 0);
        o.solver = q ? FE_SOLVER_MG : FE_SOLVER_CHOLMOD;
        bct_error err = {0};
        fe_model *M = fe_model_create(m, &o, &err);
        fe_test_fix_symmetry(M, L, (l1 - 1) * L);
        /* 8 load steps: with 4, the first iterate of a step (only the end
         * face moved) has an indefinite tangent, CHOLMOD hands it to
         * UMFPACK and the multigrid's CG stops at the negative curvature. */
        CHECK(fe_model_solve(M, 8, 1, &err) == 0, "%s", err.msg);
        double worst = 0, s[3][3], eps[3][3];
        fe_model_stress_strain(M, 0, s, eps);
        s11 = s[0][0];
        for (size_t e = 0; e < m->ne; e++) {
            fe_model_stress_strain(M, e, s, eps);
            worst = fmax(worst, fabs(s[0][0] - s11) / s11);
        }
        printf("mg_uniaxial (%s): sigma11 %.6f Pa, spread %.2e\n", q ? "multigrid" : "CHOLMOD", s11, worst);
        CHECK(worst < 1e-7, "stress not homogeneous: %g", worst);
        if (q)
            check_mg_used(M, "mg_uniaxial");
        memcpy(u[q], M->u, 3 * m->nn * sizeof(double));
        fe_model_destroy(M);
        fe_mesh_destroy(m);
    }
    double umax, d = max_diff(u[0], u[1], 3 * 9 * 9 * 9, &umax);
    printf("mg_uniaxial: multigrid vs CHOLMOD largest displacement difference %.2e mm of %.3f mm\n", 1e3 * d,
           1e3 * umax);
    CHECK(d < 1e-7 * umax, "paths disagree by %g m", d);
    return 0;
}

/* Patch test on a perturbed 10^3 box: every boundary node follows u = A X
 * and the interior must too, with the multigrid path. */
static int test_mg_patch(void)
{
    int n[3] = {10, 10, 10};
    double h = 1.0, A[3][3] = {{0.10, 0.03, -0.02}, {0.01, -0.05, 0.04}, {0.02, 0.02, 0.07}}, Lb = 10e-3;
    fe_mesh *m = fe_test_box(n, h, FE_FAT);
    for (size_t a = 0; a < m->nn; a++) { /* deterministic perturbation of the interior */
        double *x = &m->X[3 * a];
        int interior = 1;
        for (int d = 0; d < 3; d++)
            interior &= x[d] > 1e-9 && x[d] < Lb - 1e-9;
        for (int d = 0; d < 3 && interior; d++)
            x[d] += 0.1e-3 * h * sin(1.7 * (double)a + d);
    }
    fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, 1000, 4000, 0);
    o.solver = FE_SOLVER_MG;
    bct_error err = {0};
    fe_model *M = fe_model_create(m, &o, &err);
    for (size_t a = 0; a < m->nn; a++) {
        const double *x = &m->X[3 * a];
        int boundary = 0;
        for (int d = 0; d < 3; d++)
            boundary |= x[d] < 1e-9 || x[d] > Lb - 1e-9;
        for (int d = 0; boundary && d < 3; d++)
            fe_model_fix(M, a, d, A[d][0] * x[0] + A[d][1] * x[1] + A[d][2] * x[2]);
    }
    CHECK(fe_model_solve(M, 2, 1, &err) == 0, "%s", err.msg);
    double du = 0;
    for (size_t a = 0; a < m->nn; a++)
        for (int d = 0; d < 3; d++) {
            const double *x = &m->X[3 * a];
            du = fmax(du, fabs(M->u[3 * a + d] - (A[d][0] * x[0] + A[d][1] * x[1] + A[d][2] * x[2])));
        }
    printf("mg_patch: max interior displacement error %.2e m (displacements ~1e-3 m)\n", du);
    CHECK(du < 1e-11, "patch test fails with the multigrid: %g m", du);
    check_mg_used(M, "mg_patch");
    fe_model_destroy(M);
    fe_mesh_destroy(m);
    return 0;
}

/* Column (4 x 4 x 48 voxels of 2.5 mm) on rollers under its own weight,
 * linear: the top against rho g H^2 / 2E, and the two paths. */
static int test_mg_column(void)
{
    int n[3] = {4, 4, 48};
    double h = 2.5, mu = 1000, lambda = 2000, rho = 1000, g = 9.81, top[2];
    for (int q = 0; q < 2; q++) {
        fe_mesh *m = fe_test_box(n, h, FE_FAT);
        fe_model_opts o = fe_test_opts(FE_LINEAR, mu, lambda, rho);
        o.gravity[2] = -g;
        o.solver = q ? FE_SOLVER_MG : FE_SOLVER_CHOLMOD;
        bct_error err = {0};
        fe_model *M = fe_model_create(m, &o, &err);
        size_t itop = 0;
        for (size_t a = 0; a < m->nn; a++) {
            const double *x = &m->X[3 * a];
            int cx = fabs(x[0] - 2 * h * 1e-3) < 1e-9, cy = fabs(x[1] - 2 * h * 1e-3) < 1e-9;
            if (x[2] < 1e-9) {
                fe_model_fix(M, a, 2, 0);
                if (cx && cy)
                    fe_model_fix(M, a, 0, 0), fe_model_fix(M, a, 1, 0);
                if (cy && x[0] > 2.5 * h * 1e-3)
                    fe_model_fix(M, a, 1, 0);
            }
            if (cx && cy && x[2] > n[2] * h * 1e-3 - 1e-9)
                itop = a;
        }
        CHECK(fe_model_solve(M, 1, 1, &err) == 0, "%s", err.msg);
        top[q] = M->u[3 * itop + 2];
        if (q)
            check_mg_used(M, "mg_column");
        fe_model_destroy(M);
        fe_mesh_destroy(m);
    }
    double H = n[2] * h * 1e-3, E = mu * (3 * lambda + 2 * mu) / (lambda + mu), an = -rho * g * H * H / (2 * E);
    printf("mg_column: top CHOLMOD %.7f mm, multigrid %.7f mm, analytic %.5f mm (%.2f%%)\n", 1e3 * top[0],
           1e3 * top[1], 1e3 * an, 100 * (top[1] / an - 1));
    CHECK(fabs(top[1] / an - 1) < 0.02, "column off the analytic value by %.2f%%", 100 * (top[1] / an - 1));
    CHECK(fabs(top[1] - top[0]) < 1e-7 * fabs(top[0]), "paths disagree: %g m", top[1] - top[0]);
    return 0;
}

/* The phantom (6 mm voxels, stiff skin) under gravity: both paths. */
static int test_mg_phantom(void)
{
    double *u[2] = {NULL, NULL}, umax = 0, d = 0;
    size_t n = 0;
    for (int q = 0; q < 2; q++) {
        fe_mesh *m;
        fe_model *M = phantom_model(6, q ? FE_SOLVER_MG : FE_SOLVER_CHOLMOD, &m);
        bct_error err = {0};
        CHECK(fe_model_solve(M, 2, 1, &err) == 0, "%s", err.msg);
        n = 3 * m->nn;
        u[q] = malloc(n * sizeof(double));
        memcpy(u[q], M->u, n * sizeof(double));
        if (q)
            check_mg_used(M, "mg_phantom");
        fe_model_destroy(M);
        fe_mesh_destroy(m);
    }
    d = max_diff(u[0], u[1], n, &umax);
    printf("mg_phantom: %zu DOFs, multigrid vs CHOLMOD largest nodal difference %.2e mm of %.2f mm\n", n, 1e3 * d,
           1e3 * umax);
    CHECK(d < 1e-4 * 1e-3, "paths disagree by %g mm", 1e3 * d);
    free(u[0]), free(u[1]);
    return 0;
}

/* A re-solve on the multigrid path after part of a cavity healed (radius
 * 12 -> 9 mm in the 6 mm phantom): it builds a new hierarchy for the
 * changed tangent (the old one's Galerkin operators still have the old
 * cavity: in the default coupled run CG then took 44-87 iterations for the
 * first system instead of 6-10), and it lands where a solve from zero of
 * the healed mesh lands, within the Newton tolerance. */
static int resolve_model(double radius_mm, fe_mesh **m, fe_model **M)
{
    static const double c[3] = {10e-3, 25e-3, -10e-3};
    bct_error err = {0};
    *M = phantom_model(6, FE_SOLVER_MG, m);
    memset((*M)->active, 1, (*m)->ne);
    CHECK(fe_cavity_sphere(*M, c, 1e-3 * radius_mm, &err) > 0, "cavity: %s", err.msg);
    return 0;
}

static int test_mg_resolve(void)
{
    fe_mesh *m, *m2;
    fe_model *M, *F;
    bct_error err = {0};
    static const double c[3] = {10e-3, 25e-3, -10e-3};
    if (resolve_model(12, &m, &M) || resolve_model(9, &m2, &F))
        return 1;
    CHECK(fe_model_solve(M, 2, 1, &err) == 0, "solve with the 12 mm cavity: %s", err.msg);
    fe_sparse_stats s0 = *fe_sparse_get_stats(M->K);
    memset(M->active, 1, m->ne);
    CHECK(fe_cavity_sphere(M, c, 9e-3, &err) > 0, "cavity: %s", err.msg);
    CHECK(fe_model_solve(M, 2, 0, &err) == 0, "re-solve with the 9 mm cavity: %s", err.msg);
    const fe_sparse_stats *s1 = fe_sparse_get_stats(M->K);
    int setups = s1->mg_setups - s0.mg_setups, solves = s1->mg_solves - s0.mg_solves;
    int iters = s1->mg_iters - s0.mg_iters;
    CHECK(fe_model_solve(F, 2, 1, &err) == 0, "solve from zero with the 9 mm cavity: %s", err.msg);
    double umax, d = max_diff(M->u, F->u, 3 * m->nn, &umax);
    printf("mg_resolve: %zu DOFs, re-solve 12 -> 9 mm: %d Newton iterations, %d multigrid setups, %d CG solves, %d "
           "iterations (%.1f a solve); against the solve from zero of the healed mesh %.2e mm of %.2f mm\n",
           3 * m->nn, M->log.iters[0], setups, solves, iters, solves ? (double)iters / solves : 0, 1e3 * d,
           1e3 * umax);
    check_mg_used(M, "mg_resolve");
    /* Measured: 5.2 CG iterations a solve; on the old cavity's hierarchy 43.5
     * (until the rate test threw it away after the first solve). */
    CHECK(setups >= 1 && iters <= 15 * solves, "the re-solve used the hierarchy of the old cavity (%d setups, %d "
          "CG iterations in %d solves)", setups, iters, solves);
    CHECK(d < 1e-4 * 1e-3, "re-solve and solve from zero disagree by %g mm", 1e3 * d);
    fe_model_destroy(M), fe_model_destroy(F);
    fe_mesh_destroy(m), fe_mesh_destroy(m2);
    return 0;
}

/* One V-cycle of G applied to r with the given kernel, into z; its wall
 * seconds. */
static double vcycle_with(fe_mg *G, int kernel, const double *r, double *z)
{
    if (fe_mg_set_kernel(G, kernel))
        return -1;
    double t = omp_get_wtime();
    fe_mg_apply(G, r, z);
    return omp_get_wtime() - t;
}

/* The 4 mm phantom's hierarchy after a gravity solve (at its last
 * tangent): one V-cycle on a fixed residual with the three kernels. A
 * block entry in the wrong row or column moves the result by O(1); the
 * summation order (three column sums a block row against four partial
 * sums a row) by rounding only. */
static int test_mg_blocks(void)
{
    fe_mesh *m;
    fe_model *M = phantom_model(4, FE_SOLVER_MG, &m);
    bct_error err = {0};
    CHECK(fe_model_solve(M, 1, 1, &err) == 0, "%s", err.msg);
    fe_mg *G = fe_sparse_mg(M->K);
    CHECK(G != NULL, "no multigrid hierarchy after a multigrid solve");
    size_t n = fe_sparse_full(M->K)->n;
    double *r = malloc(n * sizeof *r), *z[3];
    for (size_t i = 0; i < n; i++)
        r[i] = sin(0.37 * (double)i) + 0.5 * cos(0.011 * (double)i);
    double t[3];
    for (int k = 0; k < 3; k++) {
        z[k] = malloc(n * sizeof(double));
        t[k] = vcycle_with(G, k, r, z[k]);
        CHECK(t[k] >= 0, "kernel %d: out of memory", k);
        if (k == FE_MG_KERNEL_AUTO) {
            const fe_mg_info *in = fe_mg_get_info(G);
            CHECK(!__builtin_cpu_supports("avx") || in->blocked_levels == in->levels - 1, "%d of %d smoothed levels by node blocks",
                  in->blocked_levels, in->levels - 1);
        }
    }
    double zmax, d = max_diff(z[FE_MG_KERNEL_AUTO], z[FE_MG_KERNEL_ROWS], n, &zmax);
    int same = memcmp(z[FE_MG_KERNEL_AUTO], z[FE_MG_KERNEL_BLOCKS], n * sizeof(double)) == 0;
    printf("mg_blocks: %zu DOFs, %d levels; one V-cycle %.4f s by blocks (AVX where the CPU has it), %.4f s by "
           "blocks in plain C, %.4f s by rows; AVX against plain C %s; blocks against rows largest difference "
           "%.2e of %.2e\n", n, fe_mg_get_info(G)->levels, t[0], t[1], t[2], same ? "bit-identical" : "DIFFER",
           d, zmax);
    CHECK(same, "the AVX kernel differs from the plain one");
    /* Measured: 7e-16 of the largest entry. */
    CHECK(d <= 1e-10 * zmax && zmax > 0, "blocks and rows differ by %g of %g", d, zmax);
    CHECK(fe_mg_set_kernel(G, FE_MG_KERNEL_AUTO) == 0, "out of memory");
    for (int k = 0; k < 3; k++)
        free(z[k]);
    free(r);
    fe_model_destroy(M);
    fe_mesh_destroy(m);
    return 0;
}

int main(int argc, char **argv)
{
    static const fe_test_case cases[] = {{"threads", test_threads},     {"mg_uniaxial", test_mg_uniaxial},
                                         {"mg_patch", test_mg_patch},   {"mg_column", test_mg_column},
                                         {"mg_phantom", test_mg_phantom}, {"mg_resolve", test_mg_resolve},
                                         {"mg_blocks", test_mg_blocks}};
    return fe_test_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
