/* test_tgf.c - verification of the tgf-implicit plugin (thesis eq. 3.2/3.7):
 * analytic steady state and its convergence order, decay and conservation of
 * mass, symmetry, restart, the two CHOLMOD pattern strategies, and the
 * error messages of bad input. One executable, one subcommand per ctest. */
#include "tgf_harness.h"
#include "tgf_layer.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (!(cond)) {                                                          \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);     \
            fprintf(stderr, __VA_ARGS__);                                       \
            fputc('\n', stderr);                                                \
            failures++;                                                         \
        }                                                                       \
    } while (0)

static int sanitized(void)
{
    const char *s = getenv("BCT_SANITIZE");
    return s && strcmp(s, "1") == 0;
}

static double dist_to_center(const bct_hcp *h, const bct_domain *d, size_t q)
{
    int i, j, k;
    double x[3], s = 0;
    bct_hcp_ijk(h, q, &i, &j, &k);
    bct_hcp_position(h, i, j, k, x);
    for (int a = 0; a < 3; a++)
        s += (x[a] - d->wound_center_mm[a]) * (x[a] - d->wound_center_mm[a]);
    return sqrt(s);
}

/* ---- analytic steady state ------------------------------------------------
 * (lambda - nu*Lap) c = chi on rho > R0, chi = 1 for R0 < rho < R1, c'(R0) = 0,
 * c -> 0 at infinity. With kappa = sqrt(lambda/nu) and g+-(rho) =
 * exp(+-kappa*(rho - R1))/rho (the modified-Helmholtz radial solutions):
 *   R0 < rho < R1: c = 1/lambda + A g+ + B g-,   rho > R1: c = D g-.
 * A, B, D from c'(R0) = 0 and continuity of c and c' at R1. */
typedef struct shell {
    double R0, R1, kappa, lambda, A, B, D;
} shell;

static double gp(const shell *s, double x) { return exp(s->kappa * (x - s->R1)) / x; }
static double gm(const shell *s, double x) { return exp(-s->kappa * (x - s->R1)) / x; }
static double dgp(const shell *s, double x) { return gp(s, x) * (s->kappa - 1.0 / x); }
static double dgm(const shell *s, double x) { return gm(s, x) * (-s->kappa - 1.0 / x); }

static double det3(double m[3][3])
{
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

static void shell_init(shell *s, double nu, double lambda, double R0, double R1)
{
    s->R0 = R0, s->R1 = R1, s->lambda = lambda, s->kappa = sqrt(lambda / nu);
    double M[3][3] = {{dgp(s, R0), dgm(s, R0), 0},
                      {gp(s, R1), gm(s, R1), -gm(s, R1)},
                      {dgp(s, R1), dgm(s, R1), -dgm(s, R1)}};
    double rhs[3] = {0, -1.0 / lambda, 0}, x[3], D = det3(M);
    for (int c = 0; c < 3; c++) { /* Cramer's rule */
        double T[3][3];
        memcpy(T, M, sizeof T);
        for (int r = 0; r < 3; r++)
            T[r][c] = rhs[r];
        x[c] = det3(T) / D;
    }
    s->A = x[0], s->B = x[1], s->D = x[2];
}

static double shell_c(const shell *s, double rho)
{
    if (rho < s->R1)
        return 1.0 / s->lambda + s->A * gp(s, rho) + s->B * gm(s, rho);
    return s->D * gm(s, rho);
}

/* Relative RMS error (to the analytic peak) over the tissue sites with
 * rho < R1 + 4/kappa, for the lattice of site radius r. With check_cholmod
 * the CG field is also compared with the CHOLMOD one. */
static double steady_error(double r, double nu, double lambda, double R, double L, int check_cholmod,
                           double *alt_err)
{
    double ell = sqrt(nu / lambda), half = R + L + 6.5 * ell;
    bct_domain d;
    harness_domain(&d, r, half, R);
    char knu[64], kla[64], kly[64];
    snprintf(knu, sizeof knu, "nu_mm2_per_day=%g", nu);
    snprintf(kla, sizeof kla, "lambda_per_day=%g", lambda);
    snprintf(kly, sizeof kly, "layer_mm=%g", L);
    const char *kv[] = {knu, kla, kly, "mode=steady", "solver=cg", "cg_rtol=1e-11", NULL};
    bct_error err = {0};
    void *t = harness_create(&d, kv, &err);
    CHECK(t != NULL, "%s", err.msg);
    if (!t)
        return NAN;
    bct_outputs out;
    int rc = harness_step(t, 0, 0.0, NULL, &out, &err);
    CHECK(rc == 0, "%s", err.msg);
    bct_hcp h;
    harness_hcp(&h, &d);
    /* The continuum problem with the volume-equivalent radii of the
     * discrete cavity and cavity+layer: removes the jitter of the staircase
     * (which sites happen to fall inside R) but not its O(a) shape error. */
    unsigned char *empty = malloc(h.n), *chi = malloc(h.n);
    long ncav = tgf_cavity_mask(&h, &d, NULL, empty, &err);
    long nlay = tgf_active_layer(&h, empty, L, chi);
    free(empty), free(chi);
    double vs = bct_hcp_site_volume(&h);
    double R0 = cbrt(3.0 * ncav * vs / (4 * M_PI)), R1 = cbrt(3.0 * (ncav + nlay) * vs / (4 * M_PI));
    shell s;
    shell_init(&s, nu, lambda, R0, R1);
    double peak = shell_c(&s, R0), se = 0, emax = 0;
    long m = 0;
    for (size_t q = 0; q < h.n; q++) {
        double rho = dist_to_center(&h, &d, q);
        if (rho <= R || rho > R + L + 4 * ell)
            continue;
        double e = (out.grid.values[q] - shell_c(&s, rho)) / peak;
        se += e * e, m++;
        emax = fmax(emax, fabs(e));
    }
    /* Had the stencil been sum_j(c_j - c_i)/a^2, the lattice would solve the
     * problem with nu/2: measure the distance to that one too. */
    shell alt;
    shell_init(&alt, nu / 2, lambda, R0, R1);
    double sa = 0;
    for (size_t q = 0; q < h.n; q++) {
        double rho = dist_to_center(&h, &d, q);
        if (rho > R && rho <= R + L + 4 * ell)
            sa += pow((out.grid.values[q] - shell_c(&alt, rho)) / peak, 2);
    }
    *alt_err = sqrt(sa / m);
    printf("  r = %.4f mm  R0_eq %.4f R1_eq %.4f  sites %7zu  peak %.5f  max(c) %.5f  rms err %.3e  max err %.3e"
           "  (vs the nu/2 solution: %.3e)\n",
           r, R0, R1, h.n, peak, out.metric, sqrt(se / m), emax, *alt_err);
    if (check_cholmod) {
        kv[4] = "solver=cholmod";
        void *u = harness_create(&d, kv, &err);
        bct_outputs o2;
        CHECK(u && harness_step(u, 0, 0.0, NULL, &o2, &err) == 0, "%s", err.msg);
        double dmax = 0;
        for (size_t q = 0; u && q < h.n; q++)
            dmax = fmax(dmax, fabs(o2.grid.values[q] - out.grid.values[q]));
        printf("  CHOLMOD vs CG at r = %.4f: max |diff| = %.2e\n", r, dmax);
        CHECK(dmax < 1e-6 * peak, "CHOLMOD and CG steady fields differ by %g", dmax);
        if (u)
            bct_plugin_entry()->destroy(u);
    }
    bct_plugin_entry()->destroy(t);
    return sqrt(se / m);
}

/* Least-squares slope of log(err) against log(r). */
static double fitted_order(const double *r, const double *e, int n)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int q = 0; q < n; q++) {
        double x = log(r[q]), y = log(e[q]);
        sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

static void test_analytic(void)
{
    /* ell = sqrt(nu/lambda) = 0.5 mm; wound R = 1.5 mm, layer 0.5 mm. */
    double nu = 1.0, lambda = 4.0, R = 1.5, L = 0.5;
    double rs[] = {0.2, 0.14, 0.1, 0.07}, e[4], alt[4];
    int n = sanitized() ? 3 : 4;
    printf("steady state vs analytic spherical-shell solution, nu=%g lambda=%g R0=%g R1=%g\n",
           nu, lambda, R, R + L);
    for (int q = 0; q < n; q++)
        e[q] = steady_error(rs[q], nu, lambda, R, L, q == 0, &alt[q]);
    for (int q = 1; q < n; q++)
        printf("  observed order %.4f -> %.4f: %.2f\n", rs[q - 1], rs[q],
               log(e[q - 1] / e[q]) / log(rs[q - 1] / rs[q]));
    double p = fitted_order(rs, e, n);
    printf("  fitted order over all levels: %.2f (expected between 1, the staircase shape of\n"
           "  the cavity and layer, and 2, the interior stencil)\n", p);
    CHECK(e[n - 1] < 0.6 * e[0], "error did not shrink under refinement: %g -> %g", e[0], e[n - 1]);
    CHECK(p > 0.8 && p < 2.5, "observed order %.2f outside [0.8, 2.5]", p);
    CHECK(e[n - 1] < 0.012, "finest relative rms error %.3g >= 1.2%%", e[n - 1]);
    CHECK(alt[n - 1] > 5 * e[n - 1], "the 1/(2a^2) factor is not clearly better than 1/a^2: %g vs %g",
          e[n - 1], alt[n - 1]);
}

/* A seeded random field in [0, 1) on every site (the plugin zeroes the
 * cavity). Caller frees. */
static double *random_field(size_t n, unsigned long seed)
{
    gsl_rng *g = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(g, seed);
    double *v = malloc(n * sizeof *v);
    for (size_t q = 0; q < n; q++)
        v[q] = gsl_rng_uniform(g);
    gsl_rng_free(g);
    return v;
}

static double sum(const double *v, size_t n)
{
    double s = 0;
    for (size_t q = 0; q < n; q++)
        s += v[q];
    return s;
}

/* Mass after one healing step of dt from a random field, no source. */
static double mass_after(const bct_domain *d, const char *const *kv, double dt, int steps,
                         double *m0)
{
    bct_error err = {0};
    bct_hcp h;
    harness_hcp(&h, d);
    void *t = harness_create(d, kv, &err);
    CHECK(t != NULL, "%s", err.msg);
    if (!t)
        return NAN;
    double *v = random_field(h.n, 42), m = NAN;
    bct_outputs out;
    /* step 0 fixes the cavity (and zeroes c there), then the mass is taken */
    CHECK(harness_set_field(t, d, v) == 0, "load failed");
    CHECK(harness_step(t, 0, 0.0, NULL, &out, &err) == 0, "%s", err.msg);
    CHECK(harness_get_field(t, v, h.n) == 0, "save failed");
    *m0 = sum(v, h.n);
    for (int s = 1; s <= steps; s++)
        CHECK(harness_step(t, s, dt, NULL, &out, &err) == 0, "%s", err.msg);
    CHECK(harness_get_field(t, v, h.n) == 0, "save failed");
    m = sum(v, h.n);
    free(v);
    bct_plugin_entry()->destroy(t);
    return m;
}

static void test_decay(void)
{
    bct_domain d;
    harness_domain(&d, 0.25, 2.0, 0.8);
    double lambda = 1.0, T = 1.0, e[5], hs[5];
    int N[5] = {4, 8, 16, 32, 64};
    printf("decay without source, lambda = %g /day, T = %g day, no-flux\n", lambda, T);
    for (int q = 0; q < 5; q++) {
        char ks[32];
        snprintf(ks, sizeof ks, "substeps=%d", N[q]);
        const char *kv[] = {"nu_mm2_per_day=1", "lambda_per_day=1", "layer_mm=0.5",
                            "source_per_day=0", ks, NULL};
        double m0, m = mass_after(&d, kv, T, 1, &m0);
        hs[q] = T / N[q];
        double euler = pow(1.0 + lambda * hs[q], -N[q]);
        e[q] = fabs(m / m0 - exp(-lambda * T));
        printf("  substeps %2d  M/M0 = %.10f  exp(-lambda t) = %.10f  err %.3e  (1+lambda h)^-N = %.10f\n",
               N[q], m / m0, exp(-lambda * T), e[q], euler);
        /* no-flux Laplacian has zero column sums: mass follows the scalar recursion */
        CHECK(fabs(m / m0 - euler) < 1e-11, "mass %.15g differs from (1+lambda h)^-N %.15g", m / m0, euler);
        CHECK(e[q] < 0.5 * lambda * lambda * T * hs[q] * exp(-lambda * T) * 1.2,
              "time-discretisation error %g larger than the first-order bound", e[q]);
    }
    for (int q = 1; q < 5; q++) {
        double p = log(e[q - 1] / e[q]) / log(hs[q - 1] / hs[q]);
        printf("  observed order in dt: %.3f\n", p);
        /* the h^2 term fades as h shrinks: the order tends to 1 from below */
        CHECK(p > 0.9 && p < 1.05, "observed order %.3f is not first order", p);
        if (q == 4)
            CHECK(p > 0.97, "finest observed order %.3f not close to 1", p);
    }
}

static void test_mass(void)
{
    bct_domain d;
    harness_domain(&d, 0.25, 2.0, 0.8);
    const char *kv[] = {"nu_mm2_per_day=2", "lambda_per_day=0", "layer_mm=0.5",
                        "source_per_day=0", "substeps=3", NULL};
    double m0, m = mass_after(&d, kv, 0.5, 5, &m0);
    printf("no-flux, lambda = 0, no source: M0 = %.15g  M(2.5 days) = %.15g  rel. drift %.2e\n",
           m0, m, fabs(m - m0) / m0);
    CHECK(fabs(m - m0) < 1e-12 * m0, "mass not conserved: %.17g -> %.17g", m0, m);
    /* Control: with c = 0 held outside the box the same run must lose mass. */
    const char *kf[] = {"nu_mm2_per_day=2", "lambda_per_day=0", "layer_mm=0.5",
                        "source_per_day=0", "substeps=3", "outer=fixed", NULL};
    double f0, f = mass_after(&d, kf, 0.5, 5, &f0);
    printf("  control, outer = fixed: M0 = %.6g  M = %.6g\n", f0, f);
    CHECK(f < 0.99 * f0, "outer = fixed did not drain mass: %g -> %g", f0, f);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_tgf analytic|decay|mass|symmetry|restart|pattern|badinput\n");
        return 2;
    }
    const char *w = argv[1];
    if (strcmp(w, "analytic") == 0)
        test_analytic();
    else if (strcmp(w, "decay") == 0)
        test_decay();
    else if (strcmp(w, "mass") == 0)
        test_mass();
    else {
        fprintf(stderr, "test_tgf: unknown test '%s'\n", w);
        return 2;
    }
    if (failures)
        fprintf(stderr, "%d check(s) failed\n", failures);
    return failures ? 1 : 0;
}
