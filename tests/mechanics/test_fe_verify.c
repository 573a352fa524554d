/* test_fe_verify.c - verification of the FE core against analytic answers:
 * uniaxial stretch (neo-Hookean stress), patch test on an irregular mesh,
 * self-weight column (linear elasticity), Newton's quadratic convergence,
 * rigid-rotation invariance, bad input. Run as: test_fe_verify <case>. */
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fe_testutil.h"
#include "fe_unload.h"

/* Compressible neo-Hookean under uniaxial stretch l1 with free sides:
 * tau22 = mu (l2^2 - 1) + lambda ln(l1 l2^2) = 0 fixes l2 (scalar Newton);
 * then sigma11 = (mu (l1^2 - 1) + lambda ln J) / J. */
static double uniaxial_l2(double mu, double lambda, double l1)
{
    double l2 = 1;
    for (int it = 0; it < 100; it++) {
        double f = mu * (l2 * l2 - 1) + lambda * log(l1 * l2 * l2);
        double df = 2 * mu * l2 + 2 * lambda / l2;
        l2 -= f / df;
    }
    return l2;
}

static int test_uniaxial(void)
{
    double mu = 1000, lambda = 9000, l1 = 1.4, L = 0.01;
    int n[3] = {3, 3, 3};
    fe_mesh *m = fe_test_box(n, 10.0 / 3, FE_FAT);
    fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, mu, lambda, 0);
    bct_error err = {0};
    fe_model *M = fe_model_create(m, &o, &err);
    fe_test_fix_symmetry(M, L, (l1 - 1) * L);
    CHECK(fe_model_solve(M, 4, 1, &err) == 0, "%s", err.msg);
    double l2 = uniaxial_l2(mu, lambda, l1), J = l1 * l2 * l2;
    double s11 = (mu * (l1 * l1 - 1) + lambda * log(J)) / J;
    double worst = 0, lat = 0;
    for (size_t e = 0; e < m->ne; e++) {
        double s[3][3], eps[3][3];
        fe_model_stress_strain(M, e, s, eps);
        worst = fmax(worst, fabs(s[0][0] - s11) / s11);
        worst = fmax(worst, (fabs(s[1][1]) + fabs(s[2][2]) + fabs(s[0][1]) + fabs(s[1][2]) + fabs(s[0][2])) / s11);
    }
    for (size_t a = 0; a < m->nn; a++)
        lat = fmax(lat, fabs(M->u[3 * a + 1] - (l2 - 1) * m->X[3 * a + 1]));
    printf("uniaxial: l1 %.2f l2 %.6f analytic sigma11 %.6f Pa, worst relative stress error %.2e, lateral error %.2e m\n",
           l1, l2, s11, worst, lat);
    CHECK(worst < 1e-8, "stress error %g", worst);
    CHECK(lat < 1e-12, "lateral displacement error %g m", lat);
    fe_model_destroy(M);
    fe_mesh_destroy(m);
    return 0;
}


/* Patch test: perturbed interior nodes, every boundary node prescribed by
 * u = A X; the interior must follow the same homogeneous field exactly and
 * every element must carry the same stress, for both laws. */
static void patch_case(int law, double scale)
{
    int n[3] = {3, 3, 3};
    double h = 10.0 / 3, A[3][3] = {{0.10, 0.03, -0.02}, {0.01, -0.05, 0.04}, {0.02, 0.02, 0.07}};
    fe_mesh *m = fe_test_box(n, h, FE_FAT);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 5);
    double L = 1e-2;
    for (size_t a = 0; a < m->nn; a++) {
        double *x = &m->X[3 * a];
        int interior = 1;
        for (int d = 0; d < 3; d++)
            interior &= x[d] > 1e-9 && x[d] < L - 1e-9;
        for (int d = 0; d < 3 && interior; d++)
            x[d] += (gsl_rng_uniform(rng) - 0.5) * 0.4e-3 * h;
    }
    gsl_rng_free(rng);
    fe_model_opts o = fe_test_opts(law, 1000, 4000, 0);
    bct_error err = {0};
    fe_model *M = fe_model_create(m, &o, &err);
    CHECK(M != NULL, "%s", err.msg);
    for (size_t a = 0; a < m->nn; a++) {
        const double *x = &m->X[3 * a];
        int boundary = 0;
        for (int d = 0; d < 3; d++)
            boundary |= x[d] < 1e-9 || x[d] > L - 1e-9;
        for (int d = 0; boundary && d < 3; d++)
            fe_model_fix(M, a, d, scale * (A[d][0] * x[0] + A[d][1] * x[1] + A[d][2] * x[2]));
    }
    CHECK(fe_model_solve(M, 2, 1, &err) == 0, "%s", err.msg);
    double du = 0, ds = 0, s0[3][3], eps[3][3];
    for (size_t a = 0; a < m->nn; a++)
        for (int d = 0; d < 3; d++) {
            const double *x = &m->X[3 * a];
            du = fmax(du, fabs(M->u[3 * a + d] - scale * (A[d][0] * x[0] + A[d][1] * x[1] + A[d][2] * x[2])));
        }
    fe_model_stress_strain(M, 0, s0, eps);
    for (size_t e = 1; e < m->ne; e++) {
        double s[3][3];
        fe_model_stress_strain(M, e, s, eps);
        for (int i = 0; i < 9; i++)
            ds = fmax(ds, fabs(s[i / 3][i % 3] - s0[i / 3][i % 3]));
    }
    double smax = 0;
    for (int i = 0; i < 9; i++)
        smax = fmax(smax, fabs(s0[i / 3][i % 3]));
    printf("patch (%s, |A| x %.1f): max interior displacement error %.2e m, stress spread %.2e of %.3g Pa\n",
           law == FE_LINEAR ? "linear" : "neo-Hookean", scale, du, ds / smax, smax);
    CHECK(du < 1e-12, "displacement error %g m", du);
    CHECK(ds < 1e-8 * smax, "stress spread %g Pa", ds);
    fe_model_destroy(M);
    fe_mesh_destroy(m);
}

static int test_patch(void)
{
    patch_case(FE_LINEAR, 1.0);
    patch_case(FE_NEOHOOKEAN, 1.0);
    patch_case(FE_NEOHOOKEAN, 4.0);
    return 0;
}

/* A column (2 x 2 x nz voxels) standing on rollers under its own weight:
 * sigma_zz = -rho g (H - z), free sides, so the top sinks by
 * rho g H^2 / (2 E) (Timoshenko & Goodier, sec. 97). */
static double column_top(int law, double g, int nz, double *analytic)
{
    int n[3] = {2, 2, nz};
    double h = 5.0, mu = 1000, lambda = 2000, rho = 1000;
    fe_mesh *m = fe_test_box(n, h, FE_FAT);
    fe_model_opts o = fe_test_opts(law, mu, lambda, rho);
    o.gravity[2] = -g;
    bct_error err = {0};
    fe_model *M = fe_model_create(m, &o, &err);
    size_t top = 0;
    for (size_t a = 0; a < m->nn; a++) {
        const double *x = &m->X[3 * a];
        int cx = fabs(x[0] - h * 1e-3) < 1e-9, cy = fabs(x[1] - h * 1e-3) < 1e-9;
        if (x[2] < 1e-9) {
            fe_model_fix(M, a, 2, 0);
            if (cx && cy)
                fe_model_fix(M, a, 0, 0), fe_model_fix(M, a, 1, 0);
            if (cy && x[0] > 1.5 * h * 1e-3)
                fe_model_fix(M, a, 1, 0);
        }
        if (cx && cy && x[2] > nz * h * 1e-3 - 1e-9)
            top = a;
    }
    CHECK(fe_model_solve(M, 1, 1, &err) == 0, "%s", err.msg);
    double H = nz * h * 1e-3, E = mu * (3 * lambda + 2 * mu) / (lambda + mu);
    *analytic = -rho * g * H * H / (2 * E);
    double uz = M->u[3 * top + 2];
    fe_model_destroy(M);
    fe_mesh_destroy(m);
    return uz;
}

static int test_column(void)
{
    double an, lin = column_top(FE_LINEAR, 9.81, 12, &an);
    printf("column: linear FE top displacement %.5f mm, analytic %.5f mm (%.2f%%)\n", 1e3 * lin, 1e3 * an,
           100 * (lin / an - 1));
    CHECK(fabs(lin / an - 1) < 0.02, "linear column off by %.2f%%", 100 * (lin / an - 1));
    /* As the load goes to zero the neo-Hookean answer tends to the linear
     * one: the relative difference falls like the load (10x per decade). */
    double prev = 1e300, a, nh = 0;
    for (double g = 9.81; g > 0.005; g /= 10) {
        double ln = column_top(FE_LINEAR, g, 12, &a);
        nh = column_top(FE_NEOHOOKEAN, g, 12, &a);
        double dev = fabs(nh / ln - 1);
        printf("column: g %.4f m/s^2: neo-Hookean/linear - 1 = %+.3e, neo-Hookean/analytic - 1 = %+.3e\n", g,
               nh / ln - 1, nh / a - 1);
        CHECK(prev > 1e299 || dev < 0.15 * prev, "difference %g does not shrink with the load (before %g)", dev, prev);
        prev = dev;
    }
    CHECK(prev < 2e-4, "small-load neo-Hookean column differs from linear by %g", prev);
    CHECK(fabs(nh / a - 1) < 0.02, "small-load neo-Hookean column off the analytic value by %g", fabs(nh / a - 1));
    return 0;
}

/* Newton near the solution: r_{k+1} ~ C r_k^2. A coarse phantom under
 * gravity in one load step, direct solves (no factor reuse). */
static int test_newton(void)
{
    fe_phantom ph = {{60, 55, 60}, 2, 0.6, 10};
    double skin_scale;
    bct_error err = {0};
    fe_labels *L = fe_labels_phantom(&ph, &skin_scale, &err);
    fe_mesh *m = fe_mesh_from_labels(L, skin_scale, &err);
    fe_labels_destroy(L);
    fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, 1000, 9000, 1000);
    o.mat[FE_SKIN].mu = 30e3, o.mat[FE_SKIN].lambda = 270e3;
    o.gravity[2] = -9.81;
    o.tol = 1e-13;
    fe_model *M = fe_model_create(m, &o, &err);
    fe_model_fix_anatomy(M, 10e-3);
    CHECK(fe_model_solve(M, 1, 1, &err) == 0, "%s", err.msg);
    /* rho_k = r_k / r_0. Quadratic: rho_k <= C rho_{k-1}^2 with a modest C
     * once rho_{k-1} < 1e-2 (a linear rate of 0.1 would break it within
     * two steps). Steps that reach the rounding floor (1e-12) are not judged. */
    const fe_solve_log *lg = &M->log;
    int judged = 0;
    printf("newton: iteration 0 residual %.3e N\n", lg->res[0]);
    for (int k = 1; k < lg->n_res; k++) {
        double rk = lg->res[k] / lg->res[0], rp = lg->res[k - 1] / lg->res[0];
        printf("newton: iteration %d residual %.3e N, rho_k / rho_{k-1} = %.3e, rho_k / rho_{k-1}^2 = %.3e\n", k,
               lg->res[k], rk / rp, rk / (rp * rp));
        if (rp < 1e-2 && rk > 1e-12) {
            judged++;
            CHECK(rk <= 10 * rp * rp, "iteration %d not quadratic: rho %g after %g", k, rk, rp);
        }
    }
    CHECK(judged >= 1, "no iteration in the quadratic range");
    CHECK(lg->res[lg->n_res - 1] <= 1e-12 * lg->res[0], "did not reach the tolerance");
    fe_model_destroy(M);
    fe_mesh_destroy(m);
    return 0;
}

/* A rigid rotation Q of mesh and gravity: u' = Q u and the same E. */
static int test_rotation(void)
{
    int n[3] = {2, 3, 4};
    fe_mesh *m[2] = {fe_test_box(n, 5, FE_FAT), fe_test_box(n, 5, FE_FAT)};
    double c = cos(0.7), s = sin(0.7), c2 = cos(-1.1), s2 = sin(-1.1);
    double Rz[3][3] = {{c, -s, 0}, {s, c, 0}, {0, 0, 1}}, Rx[3][3] = {{1, 0, 0}, {0, c2, -s2}, {0, s2, c2}}, Q[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            Q[i][j] = Rx[i][0] * Rz[0][j] + Rx[i][1] * Rz[1][j] + Rx[i][2] * Rz[2][j];
    for (size_t a = 0; a < m[1]->nn; a++) {
        double x[3];
        memcpy(x, &m[1]->X[3 * a], sizeof x);
        for (int i = 0; i < 3; i++)
            m[1]->X[3 * a + i] = Q[i][0] * x[0] + Q[i][1] * x[1] + Q[i][2] * x[2];
    }
    fe_model *M[2];
    bct_error err = {0};
    double g[3] = {0.3, -2.0, -9.0};
    for (int r = 0; r < 2; r++) {
        fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, 1000, 6000, 1000);
        for (int i = 0; i < 3; i++)
            o.gravity[i] = r ? Q[i][0] * g[0] + Q[i][1] * g[1] + Q[i][2] * g[2] : g[i];
        M[r] = fe_model_create(m[r], &o, &err);
        for (size_t a = 0; a < m[0]->nn; a++)
            if (m[0]->X[3 * a + 2] < 1e-9) /* the same nodes: the unrotated base */
                for (int d = 0; d < 3; d++)
                    fe_model_fix(M[r], a, d, 0);
        CHECK(fe_model_solve(M[r], 2, 1, &err) == 0, "%s", err.msg);
    }
    double du = 0, umax = 0, dE = 0, Emax = 0;
    for (size_t a = 0; a < m[0]->nn; a++)
        for (int i = 0; i < 3; i++) {
            const double *u = &M[0]->u[3 * a];
            du = fmax(du, fabs(M[1]->u[3 * a + i] - (Q[i][0] * u[0] + Q[i][1] * u[1] + Q[i][2] * u[2])));
            umax = fmax(umax, fabs(u[i]));
        }
    for (size_t e = 0; e < m[0]->ne; e++) {
        double E0 = fe_model_element_energy(M[0], e), E1 = fe_model_element_energy(M[1], e);
        dE = fmax(dE, fabs(E1 - E0)), Emax = fmax(Emax, E0);
    }
    printf("rotation: max |u' - Q u| %.2e of %.3g m, max |E' - E| %.2e of %.3g J/m^3\n", du, umax, dE, Emax);
    CHECK(umax > 1e-4, "the load did nothing");
    CHECK(du < 1e-9 * umax, "displacement not rotated: %g", du);
    CHECK(dE < 1e-8 * Emax, "strain energy depends on the frame: %g", dE);
    for (int r = 0; r < 2; r++)
        fe_model_destroy(M[r]), fe_mesh_destroy(m[r]);
    return 0;
}

/* The thesis' form on the principal values (gsl_eigen_symm, fe_effective),
 * which fe_strain_energy replaced by the tensors' deviators: the same E on
 * 10 000 random symmetric tensor pairs, deviatoric parts from 1e-6 to 1e3 of
 * the hydrostatic ones. Both forms lose about eps x (mean / deviator) in the
 * differences of the principal values, so the bound is 1e-12 plus 1e-14 x
 * that ratio of either tensor (measured worst: printed). */
static void principal(const double A[3][3], double p[3])
{
    double a[9];
    memcpy(a, A, sizeof a);
    gsl_matrix_view m = gsl_matrix_view_array(a, 3, 3);
    gsl_vector_view v = gsl_vector_view_array(p, 3);
    gsl_eigen_symm_workspace *w = gsl_eigen_symm_alloc(3);
    gsl_eigen_symm(&m.matrix, &v.vector, w);
    gsl_eigen_symm_free(w);
}

/* A random symmetric tensor; returns (|mean| + deviator scale) / deviator scale. */
static double random_symmetric(gsl_rng *rng, double A[3][3])
{
    double dev = pow(10, -6 + 9 * gsl_rng_uniform(rng)), hyd = gsl_rng_uniform(rng) - 0.5;
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++)
            A[i][j] = A[j][i] = dev * (gsl_rng_uniform(rng) - 0.5) + (i == j ? hyd : 0);
    return (fabs(hyd) + dev) / dev;
}

static int energy_oracle(void)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 7);
    double worst = 0, worst_of_bound = 0;
    for (int k = 0; k < 10000; k++) {
        double s[3][3], e[3][3], ps[3], pe[3];
        double ratio = fmax(random_symmetric(rng, s), random_symmetric(rng, e));
        principal(s, ps);
        principal(e, pe);
        double ref = fe_effective(ps, 1.0 / sqrt(2.0)) * fe_effective(pe, sqrt(2.0) / 3.0);
        double rel = fabs(fe_strain_energy(s, e) - ref) / ref, bound = 1e-12 + 1e-14 * ratio;
        worst = fmax(worst, rel);
        worst_of_bound = fmax(worst_of_bound, rel / bound);
    }
    gsl_rng_free(rng);
    printf("energy from deviators against principal values: worst relative difference %.2e, %.3f of its bound\n",
           worst, worst_of_bound);
    CHECK(worst_of_bound <= 1, "E from deviators differs from the principal values' beyond the bound (x %g)",
          worst_of_bound);
    return 0;
}

/* Eq. 3.3-3.5 on known tensors: uniaxial stress s and strain e give
 * s_eff = s and e_eff = 2/3 (e1 - e2) * ... ; hydrostatic states give 0. */
static int test_energy_formula(void)
{
    double s[3][3] = {{3, 0, 0}, {0, 0, 0}, {0, 0, 0}}, e[3][3] = {{0.2, 0, 0}, {0, -0.1, 0}, {0, 0, -0.1}};
    double E = fe_strain_energy(s, e);
    /* s_eff = 1/sqrt2 sqrt(9 + 0 + 9) = 3; e_eff = sqrt2/3 sqrt(0.09 + 0 + 0.09) = 0.2 */
    printf("energy formula: E = %.12f (expect 0.6)\n", E);
    CHECK(fabs(E - 0.6) < 1e-12, "E = %g", E);
    double hyd[3][3] = {{2, 0, 0}, {0, 2, 0}, {0, 0, 2}};
    CHECK(fe_strain_energy(hyd, e) < 1e-12, "hydrostatic stress has no effective stress");
    /* A rotated tensor has the same principal values. */
    double c = cos(0.4), sn = sin(0.4), R[3][3] = {{c, -sn, 0}, {sn, c, 0}, {0, 0, 1}}, sr[3][3], er[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            sr[i][j] = er[i][j] = 0;
            for (int k = 0; k < 3; k++)
                for (int l = 0; l < 3; l++)
                    sr[i][j] += R[i][k] * s[k][l] * R[j][l], er[i][j] += R[i][k] * e[k][l] * R[j][l];
        }
    CHECK(fabs(fe_strain_energy(sr, er) - 0.6) < 1e-12, "E not frame-independent");
    return energy_oracle();
}

static int test_bad_input(void)
{
    int n[3] = {2, 2, 2};
    fe_mesh *m = fe_test_box(n, 5, FE_FAT);
    int32_t t = m->tet[4 * 3 + 1];
    m->tet[4 * 3 + 1] = m->tet[4 * 3 + 2], m->tet[4 * 3 + 2] = t;
    fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, 1000, 4000, 1000);
    bct_error err = {0};
    fe_model *M = fe_model_create(m, &o, &err);
    printf("bad input: inverted element -> \"%s\"\n", err.msg);
    CHECK(M == NULL && strstr(err.msg, "element 3 is inverted"), "inverted element accepted: %s", err.msg);
    fe_mesh_destroy(m);
    /* Labels: unknown values and missing classes. */
    double h[3] = {5, 5, 5};
    fe_labels *L = fe_labels_create(n, h, NULL);
    memset(L->v, FE_FAT, 8);
    CHECK(fe_labels_check_anatomy(L, &err) < 0 && strstr(err.msg, "missing labels: no skin"), "%s", err.msg);
    printf("bad input: no skin -> \"%s\"\n", err.msg);
    L->v[0] = FE_SKIN;
    CHECK(fe_labels_check_anatomy(L, &err) < 0 && strstr(err.msg, "missing labels: no muscle"), "%s", err.msg);
    printf("bad input: no muscle -> \"%s\"\n", err.msg);
    L->v[1] = 9;
    CHECK(fe_labels_check_anatomy(L, &err) < 0 && strstr(err.msg, "unknown label 9"), "%s", err.msg);
    CHECK(fe_mesh_from_labels(L, 1, &err) == NULL && strstr(err.msg, "unknown label 9"), "%s", err.msg);
    fe_labels_destroy(L);
    return 0;
}

/* CHOLMOD refuses an indefinite matrix and UMFPACK solves it; on an SPD
 * tangent both give the same answer. */
static int test_solvers(void)
{
    int n[3] = {1, 1, 1};
    fe_mesh *m = fe_test_box(n, 5, FE_FAT);
    bct_error err = {0};
    fe_sparse *S = fe_sparse_create(m->nn, m->ne, m->tet, &err);
    fe_sparse_zero(S);
    double b[24], x[24];
    for (int i = 0; i < 24; i++)
        fe_sparse_add_diag(S, i, i == 5 ? -2.0 : 1.0), b[i] = 1;
    CHECK(fe_sparse_solve(S, FE_SOLVER_CHOLMOD, b, x, &err) == 0, "%s", err.msg);
    const fe_sparse_stats *st = fe_sparse_get_stats(S);
    printf("solvers: indefinite diagonal: CHOLMOD fallbacks %d, UMFPACK used %d, x5 = %g\n", st->cholmod_fallbacks,
           st->umfpack_used, x[5]);
    CHECK(st->cholmod_fallbacks == 1 && st->umfpack_used == 1, "no fallback");
    CHECK(fabs(x[5] + 0.5) < 1e-15 && fabs(x[0] - 1) < 1e-15, "wrong solution");
    fe_sparse_destroy(S);
    fe_mesh_destroy(m);
    int nb[3] = {2, 2, 6};
    double u[2];
    for (int q = 0; q < 2; q++) {
        fe_mesh *mb = fe_test_box(nb, 5, FE_FAT);
        fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, 1000, 4000, 1000);
        o.solver = q ? FE_SOLVER_UMFPACK : FE_SOLVER_CHOLMOD;
        o.gravity[0] = -9.81;
        fe_model *M = fe_model_create(mb, &o, &err);
        for (size_t a = 0; a < mb->nn; a++)
            if (mb->X[3 * a + 2] < 1e-9)
                for (int d = 0; d < 3; d++)
                    fe_model_fix(M, a, d, 0);
        CHECK(fe_model_solve(M, 2, 1, &err) == 0, "%s", err.msg);
        u[q] = M->u[3 * (mb->nn - 1)];
        CHECK(fe_sparse_get_stats(M->K)->umfpack_used == (q ? fe_sparse_get_stats(M->K)->factorisations : 0),
              "solver choice not honoured");
        fe_model_destroy(M);
        fe_mesh_destroy(mb);
    }
    printf("solvers: bending column tip u_x: CHOLMOD %.9f mm, UMFPACK %.9f mm\n", 1e3 * u[0], 1e3 * u[1]);
    CHECK(fabs(u[0] - u[1]) < 1e-9 * fabs(u[0]) && fabs(u[0]) > 1e-4, "solvers disagree");
    return 0;
}

/* The moved reference and the unloaded shape (fe_unload.h) on a coarse
 * phantom imaged prone: the reference moved by D is stress-free at zero
 * load (the hook); the unloaded shape found by the fixed point, loaded
 * prone again in a fresh model, comes back onto the imaged mesh within the
 * tolerance; and it is not the imaged shape (it moved by about the sag). */
static int test_unload(void)
{
    fe_phantom ph = {{60, 55, 60}, 2, 0.6, 8};
    double skin_scale;
    bct_error err = {0};
    fe_labels *L = fe_labels_phantom(&ph, &skin_scale, &err);
    fe_mesh *m = fe_mesh_from_labels(L, skin_scale, &err);
    fe_labels_destroy(L);
    fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, 1000, 9000, 1000);
    o.mat[FE_SKIN].mu = 30e3, o.mat[FE_SKIN].lambda = 270e3;
    o.tol = 1e-8;
    o.reuse_factor = 1;
    fe_model *M = fe_model_create(m, &o, &err), *M2 = fe_model_create(m, &o, &err);
    fe_model_fix_anatomy(M, 10e-3), fe_model_fix_anatomy(M2, 10e-3);
    size_t n = 3 * m->nn;
    double *D = malloc(n * sizeof *D), prone[3] = {0, 9.81, 0};
    fe_unload_log lg;
    int rc = fe_unload(M, prone, 2, 40, 1e-5, D, &lg, &err);
    CHECK(rc == 0, "fe_unload: %s", err.msg);
    printf("unload: %d solves, sag %.3f mm, offset %.3f mm, misfit %.5f mm, %.2f s\n", lg.iterations, lg.first_mm,
           lg.max_offset_mm, lg.misfit_mm, lg.seconds);
    CHECK(lg.first_mm > 1 && lg.max_offset_mm > 0.5 * lg.first_mm && lg.max_offset_mm < 2 * lg.first_mm,
          "sag %.3f mm, offset %.3f mm", lg.first_mm, lg.max_offset_mm);
    /* The hook alone: at zero load the moved reference is the equilibrium. */
    CHECK(fe_model_set_reference_offset(M2, D, &err) == 0, "%s", err.msg);
    memcpy(M2->u, D, n * sizeof *D);
    double r0 = fe_model_residual_norm(M2);
    CHECK(r0 < 1e-12, "rest state of the moved reference: residual %g N", r0);
    /* Loaded prone again, from the rest state: the imaged mesh. */
    memcpy(M2->o.gravity, prone, sizeof prone);
    CHECK(fe_model_solve(M2, 2, 1, &err) == 0, "%s", err.msg);
    double worst = 0;
    for (size_t i = 0; i < n; i++)
        worst = fmax(worst, fabs(M2->u[i]));
    printf("unload: loaded prone again, largest |x - x_imaged| %.5f mm\n", 1e3 * worst);
    CHECK(worst < 2e-5, "the unloaded shape loaded prone is %.5f mm off the imaged one", 1e3 * worst);
    free(D);
    fe_model_destroy(M), fe_model_destroy(M2);
    fe_mesh_destroy(m);
    return 0;
}

int main(int argc, char **argv)
{
    static const fe_test_case cases[] = {{"uniaxial", test_uniaxial}, {"patch", test_patch},       {"column", test_column},
                 {"newton", test_newton},     {"rotation", test_rotation}, {"energy", test_energy_formula},
                 {"bad_input", test_bad_input}, {"solvers", test_solvers}, {"unload", test_unload}};
    return fe_test_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
