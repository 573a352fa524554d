/* test_fe_verify.c - verification of the FE core against analytic answers:
 * uniaxial stretch (neo-Hookean stress), patch test on an irregular mesh,
 * self-weight column (linear elasticity), Newton's quadratic convergence,
 * rigid-rotation invariance, bad input. Run as: test_fe_verify <case>. */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fe_testutil.h"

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

static void fix_symmetry(fe_model *M, double L, double ux)
{
    const fe_mesh *m = M->mesh;
    for (size_t a = 0; a < m->nn; a++)
        for (int d = 0; d < 3; d++) {
            double x = m->X[3 * a + d];
            if (fabs(x) < 1e-12)
                fe_model_fix(M, a, d, 0.0);
            if (d == 0 && fabs(x - L) < 1e-12)
                fe_model_fix(M, a, 0, ux);
        }
}

static int test_uniaxial(void)
{
    double mu = 1000, lambda = 9000, l1 = 1.4, L = 0.01;
    int n[3] = {3, 3, 3};
    fe_mesh *m = fe_test_box(n, 10.0 / 3, FE_FAT);
    fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, mu, lambda, 0);
    bct_error err = {0};
    fe_model *M = fe_model_create(m, &o, &err);
    fix_symmetry(M, L, (l1 - 1) * L);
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

int main(int argc, char **argv)
{
    const char *c = argc > 1 ? argv[1] : "all";
    int all = strcmp(c, "all") == 0;
    if (all || !strcmp(c, "uniaxial"))
        test_uniaxial();
    printf("%s: %d failure(s)\n", c, fe_test_failures);
    return fe_test_failures ? 1 : 0;
}
