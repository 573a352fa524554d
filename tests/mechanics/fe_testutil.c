/* fe_testutil.c - small meshes and options for the mechanics tests. */
#include "fe_testutil.h"

#include <math.h>
#include <string.h>

#include "cavity.h"

int check_failures;

fe_mesh *fe_test_box(const int n[3], double size_mm, int lab)
{
    double h[3] = {size_mm, size_mm, size_mm};
    fe_labels *L = fe_labels_create(n, h, NULL);
    memset(L->v, lab, (size_t)n[0] * n[1] * n[2]);
    bct_error err = {0};
    fe_mesh *m = fe_mesh_from_labels(L, 1.0, &err);
    if (!m)
        fprintf(stderr, "fe_test_box: %s\n", err.msg);
    fe_labels_destroy(L);
    return m;
}

void fe_test_fix_symmetry(fe_model *M, double L, double ux)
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

fe_model_opts fe_test_opts(int law, double mu, double lambda, double rho)
{
    fe_model_opts o;
    memset(&o, 0, sizeof o);
    o.law = law;
    for (int l = 0; l < FE_NLABEL; l++)
        o.mat[l].mu = mu, o.mat[l].lambda = lambda, o.mat[l].rho = rho;
    o.max_newton = 40;
    o.tol = 1e-10;
    o.solver = FE_SOLVER_CHOLMOD;
    return o;
}

bct_domain fe_test_domain(void)
{
    bct_domain d = bct_domain_cube(30, 1.0, 20);
    d.dt_days = 1;
    d.seed = 1;
    d.run_id = "test";
    return d;
}

int fe_test_main(int argc, char **argv, const fe_test_case *cases, size_t n)
{
    const char *c = argc > 1 ? argv[1] : "all";
    int found = 0;
    for (size_t q = 0; q < n; q++)
        if (!strcmp(c, "all") || !strcmp(c, cases[q].name))
            cases[q].fn(), found = 1;
    if (!found) {
        fprintf(stderr, "unknown case %s\n", c);
        return 2;
    }
    printf("%s: %d failure(s)\n", c, check_failures);
    return check_failures ? 1 : 0;
}
