/* test_tgf.c - verification of the tgf-implicit plugin (thesis eq. 3.2/3.7):
 * analytic steady state and its convergence order, decay and conservation of
 * mass, symmetry, restart, the two CHOLMOD pattern strategies, and the
 * error messages of bad input. One executable, one subcommand per ctest. */
#include "tgf_harness.h"
#include "tgf.h"
#include "tgf_layer.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

int check_failures;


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
                            "source_per_day=0", "solver=cholmod", ks, NULL};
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
                        "source_per_day=0", "substeps=3", "solver=cholmod", NULL};
    double m0, m = mass_after(&d, kv, 0.5, 5, &m0);
    printf("no-flux, lambda = 0, no source, CHOLMOD: M0 = %.15g  M(2.5 days) = %.15g  rel. drift %.2e\n",
           m0, m, fabs(m - m0) / m0);
    CHECK(fabs(m - m0) < 1e-12 * m0, "mass not conserved: %.17g -> %.17g", m0, m);
    /* CG conserves mass to its residual: 15 solves at cg_rtol = 1e-12. */
    const char *kc[] = {"nu_mm2_per_day=2", "lambda_per_day=0", "layer_mm=0.5",
                        "source_per_day=0", "substeps=3", "solver=cg", "cg_rtol=1e-12", NULL};
    double c0, c = mass_after(&d, kc, 0.5, 5, &c0);
    printf("  the same with CG (cg_rtol 1e-12): rel. drift %.2e\n", fabs(c - c0) / c0);
    CHECK(fabs(c - c0) < 1e-9 * c0, "CG mass drift %.3g", fabs(c - c0) / c0);
    /* Control: with c = 0 held outside the box the same run must lose mass. */
    const char *kf[] = {"nu_mm2_per_day=2", "lambda_per_day=0", "layer_mm=0.5",
                        "source_per_day=0", "substeps=3", "outer=fixed", NULL};
    double f0, f = mass_after(&d, kf, 0.5, 5, &f0);
    printf("  control, outer = fixed: M0 = %.6g  M = %.6g\n", f0, f);
    CHECK(f < 0.99 * f0, "outer = fixed did not drain mass: %g -> %g", f0, f);
}

/* ---- symmetry -------------------------------------------------------------
 * c(rho) along the six half-axes through the wound centre, from the sites
 * within 1.2 r of each axis (the lattice has no site row along y or z, so
 * the profile is a linear interpolation in rho). Returns the largest
 * difference between any two half-axis profiles, relative to max c. */
typedef struct sample {
    double rho, c;
} sample;

static int by_rho(const void *a, const void *b)
{
    double x = ((const sample *)a)->rho, y = ((const sample *)b)->rho;
    return (x > y) - (x < y);
}

static double interp(const sample *s, int n, double rho)
{
    for (int q = 1; q < n; q++)
        if (s[q].rho >= rho) {
            double t = (rho - s[q - 1].rho) / (s[q].rho - s[q - 1].rho);
            return s[q - 1].c + t * (s[q].c - s[q - 1].c);
        }
    return NAN;
}

/* Where the profile s (sorted by rho) first falls below level, beyond rho0. */
static double crossing(const sample *s, int n, double rho0, double level)
{
    for (double rho = rho0; rho < s[n - 1].rho; rho += 0.002) {
        double c = interp(s, n, rho);
        if (c < level)
            return rho;
    }
    return NAN;
}

/* Spread (max - min, mm) over the six half-axes of the radius where c falls
 * to a quarter of its maximum: the TGF analogue of the thesis' three
 * diameters. */
static double axis_spread(const bct_domain *d, const bct_grid *g, double peak)
{
    bct_hcp h;
    harness_hcp(&h, d);
    sample *s[6];
    int n[6] = {0};
    for (int a = 0; a < 6; a++)
        s[a] = malloc(h.n * sizeof **s);
    for (size_t q = 0; q < h.n; q++) {
        int i, j, k;
        double x[3], rho2 = 0;
        bct_hcp_ijk(&h, q, &i, &j, &k);
        bct_hcp_position(&h, i, j, k, x);
        for (int b = 0; b < 3; b++)
            x[b] -= d->wound_center_mm[b], rho2 += x[b] * x[b];
        for (int a = 0; a < 3; a++) {
            if (rho2 - x[a] * x[a] > 1.44 * h.r * h.r || x[a] == 0)
                continue;
            int half = 2 * a + (x[a] < 0);
            s[half][n[half]++] = (sample){sqrt(rho2), g->values[q]};
        }
    }
    double lo = INFINITY, hi = -INFINITY;
    printf("   quarter-max radius on +x -x +y -y +z -z:");
    for (int a = 0; a < 6; a++) {
        qsort(s[a], n[a], sizeof *s[a], by_rho);
        double x = crossing(s[a], n[a], d->wound_radius_mm + 0.45, 0.25 * peak);
        printf(" %.3f", x);
        lo = fmin(lo, x), hi = fmax(hi, x);
        free(s[a]);
    }
    printf(" mm\n");
    return hi - lo;
}

static double symmetric_run(bct_domain *d, const char *outer, double *peak)
{
    char ko[32];
    snprintf(ko, sizeof ko, "outer=%s", outer);
    const char *kv[] = {"nu_mm2_per_day=1", "lambda_per_day=4", "layer_mm=0.45", "mode=steady",
                        "solver=cg", ko, NULL};
    bct_error err = {0};
    void *t = harness_create(d, kv, &err);
    CHECK(t != NULL, "%s", err.msg);
    if (!t)
        return NAN;
    bct_outputs out;
    CHECK(harness_step(t, 0, 0.0, NULL, &out, &err) == 0, "%s", err.msg);
    *peak = out.metric;
    double sp = axis_spread(d, &out.grid, out.metric);
    bct_plugin_entry()->destroy(t);
    return sp;
}

static void test_symmetry(void)
{
    /* R = 1.23 mm is no multiple of a lattice distance: no site sits on the
     * sphere, where rounding would decide between the two sides. */
    double rs[2] = {0.15, 0.1}, sp[2], peak;
    bct_domain d;
    for (int q = 0; q < 2; q++) {
        harness_domain(&d, rs[q], 4.2, 1.23);
        sp[q] = symmetric_run(&d, "noflux", &peak);
        printf("centred spherical wound, r = %.2f: max c %.5f, spread of the six radii %.3f mm "
               "(lattice spacing 2r = %.2f)\n", rs[q], peak, sp[q], 2 * rs[q]);
        CHECK(sp[q] < rs[q], "half-axis radii spread %.3f mm over half a lattice spacing", sp[q]);
    }
    CHECK(sp[1] < sp[0], "the anisotropy did not shrink under refinement: %g -> %g", sp[0], sp[1]);
    /* Control: the wound 2.4 mm towards +z with c = 0 held outside the box:
     * the +z radius must now fall short of the others. */
    d.wound_center_mm[2] += 2.4;
    double sc = symmetric_run(&d, "fixed", &peak);
    printf("  control (wound off-centre towards a fixed-value face): spread %.3f mm\n", sc);
    CHECK(sc > 3 * sp[1], "the control did not break the symmetry: %g", sc);
}

/* ---- restart, strategies, modes ---------------------------------------- */

static const double radii[] = {1.2, 1.1, 1.0, 0.85, 0.7};

/* Steps 0..last with the shrinking cavities of radii[]; returns the plugin. */
static void *run_shrinking(const bct_domain *d, const char *const *kv, int first, int last, void *t)
{
    bct_error err = {0};
    if (!t)
        t = harness_create(d, kv, &err);
    CHECK(t != NULL, "%s", err.msg);
    for (int s = first; t && s <= last; s++) {
        bct_cavity c;
        harness_cavity_sphere(&c, d, radii[s]);
        bct_outputs out;
        CHECK(harness_step(t, s, s ? 0.5 : 0.0, s ? &c : NULL, &out, &err) == 0, "%s", err.msg);
        harness_cavity_free(&c);
    }
    return t;
}

static double max_diff(const double *a, const double *b, size_t n)
{
    double m = 0;
    for (size_t q = 0; q < n; q++)
        m = fmax(m, fabs(a[q] - b[q]));
    return m;
}

/* One more step of dt 0.5 with the cavity of radius radii[ri]. */
static void step_with(const bct_domain *d, void *t, int s, int ri)
{
    bct_cavity c;
    bct_error err = {0};
    bct_outputs out;
    harness_cavity_sphere(&c, d, radii[ri]);
    CHECK(harness_step(t, s, 0.5, &c, &out, &err) == 0, "%s", err.msg);
    harness_cavity_free(&c);
}

static void restart_with(const char *solver)
{
    bct_domain d;
    harness_domain(&d, 0.2, 2.5, 1.2);
    bct_hcp h;
    harness_hcp(&h, &d);
    const char *kv[] = {"nu_mm2_per_day=1", "lambda_per_day=1", "layer_mm=0.4", "substeps=2", solver, NULL};
    void *a = run_shrinking(&d, kv, 0, 4, NULL);
    void *b = run_shrinking(&d, kv, 0, 2, NULL);
    harness_store st;
    CHECK(harness_save(b, &st) == 0, "save failed");
    bct_plugin_entry()->destroy(b);
    bct_error err = {0};
    void *c = harness_create(&d, kv, &err);
    CHECK(harness_load(c, &st) == 0, "load failed");
    run_shrinking(&d, kv, 3, 4, c);
    double *fa = malloc(h.n * sizeof *fa), *fc = malloc(h.n * sizeof *fc);
    harness_get_field(a, fa, h.n), harness_get_field(c, fc, h.n);
    printf("%s: restart after step 2: max |c - c_restarted| at step 4 = %.3g, total c %.4f\n",
           solver, max_diff(fa, fc, h.n), sum(fa, h.n));
    CHECK(memcmp(fa, fc, h.n * sizeof *fa) == 0, "restarted run differs from the straight one");
    CHECK(sum(fa, h.n) > 0, "the field is zero: nothing was compared");
    /* Loading into an instance that already ran (a, at step 4), then a step
     * whose cavity equals the checkpoint's: the solver must not reuse the
     * pattern of a's own last cavity. Reference: the fresh instance c after
     * loading the same checkpoint. */
    harness_store s4;
    CHECK(harness_save(c, &s4) == 0, "save failed");
    void *e = harness_create(&d, kv, &err);
    CHECK(harness_load(e, &s4) == 0 && harness_load(a, &st) == 0, "load failed");
    step_with(&d, a, 3, 3);     /* a: step-2 state + radius 0.85 */
    harness_load(a, &s4);       /* a: step-4 state, radius 0.7 mask, a's pattern radius 0.85 */
    step_with(&d, a, 5, 4), step_with(&d, e, 5, 4);
    harness_get_field(a, fa, h.n), harness_get_field(e, fc, h.n);
    printf("%s: load into a used instance: max |diff| %.3g\n", solver, max_diff(fa, fc, h.n));
    CHECK(memcmp(fa, fc, h.n * sizeof *fa) == 0, "load into a used instance differs from a fresh one");
    /* A checkpoint of another lattice is refused. */
    bct_domain o;
    harness_domain(&o, 0.15, 2.5, 1.2);
    void *f = harness_create(&o, kv, &err);
    CHECK(f != NULL, "%s", err.msg);
    CHECK(f && harness_load(f, &st) == -1, "load accepted a checkpoint of another lattice");
    harness_store_free(&st), harness_store_free(&s4);
    free(fa), free(fc);
    bct_plugin_entry()->destroy(a), bct_plugin_entry()->destroy(c), bct_plugin_entry()->destroy(e);
    if (f)
        bct_plugin_entry()->destroy(f);
}

static void test_restart(void)
{
    restart_with("solver=cg");
    restart_with("solver=cholmod");
}

static void test_pattern(void)
{
    bct_domain d;
    harness_domain(&d, 0.2, 2.5, 1.2);
    bct_hcp h;
    harness_hcp(&h, &d);
    const char *kf[] = {"layer_mm=0.4", "solver=cholmod", "pattern=fixed", NULL};
    const char *kr[] = {"layer_mm=0.4", "solver=cholmod", "pattern=reanalyze", NULL};
    const char *kc[] = {"layer_mm=0.4", "solver=cg", "cg_rtol=1e-13", NULL};
    void *t[3] = {run_shrinking(&d, kf, 0, 4, NULL), run_shrinking(&d, kr, 0, 4, NULL),
                  run_shrinking(&d, kc, 0, 4, NULL)};
    double *f[3];
    for (int q = 0; q < 3; q++) {
        f[q] = malloc(h.n * sizeof *f[q]);
        harness_get_field(t[q], f[q], h.n);
    }
    const tgf_times *tf = tgf_plugin_times(t[0]), *tr = tgf_plugin_times(t[1]);
    double mx = 0;
    for (size_t q = 0; q < h.n; q++)
        mx = fmax(mx, f[0][q]);
    printf("shrinking cavity, 4 steps: fixed pattern %ld analyses / %ld factorisations, "
           "re-analysis %ld / %ld; max c %.5f\n", tf->analyses, tf->factorizations,
           tr->analyses, tr->factorizations, mx);
    printf("  max |fixed - reanalyze| = %.2e, max |fixed - cg| = %.2e\n",
           max_diff(f[0], f[1], h.n), max_diff(f[0], f[2], h.n));
    /* step 0 publishes the zero field; steps 1-4 each bring a new cavity */
    CHECK(tf->analyses == 1 && tf->factorizations == 4, "fixed pattern: %ld analyses, %ld factorisations",
          tf->analyses, tf->factorizations);
    CHECK(tr->analyses == 4 && tr->factorizations == 4, "re-analysis: %ld analyses, %ld factorisations",
          tr->analyses, tr->factorizations);
    CHECK(mx > 0.1, "field too small to compare: %g", mx);
    CHECK(max_diff(f[0], f[1], h.n) < 1e-12 * mx, "the two CHOLMOD strategies disagree");
    CHECK(max_diff(f[0], f[2], h.n) < 1e-9 * mx, "CG disagrees with CHOLMOD");
    for (int q = 0; q < 3; q++)
        free(f[q]), bct_plugin_entry()->destroy(t[q]);
}

/* A long transient reaches the steady state; step 0 of a transient run
 * publishes the initial (zero) field. The fixed point of implicit Euler is
 * the steady state exactly, so the check (1e-6 of max c) is one of the
 * discretisation: both solves run at cg_rtol 1e-10, since the default 1e-6
 * leaves algebraic differences of that same order (2.8e-7 here). */
static void test_modes(void)
{
    bct_domain d;
    harness_domain(&d, 0.2, 2.5, 1.2);
    const char *kt[] = {"layer_mm=0.4", "substeps=40", "cg_rtol=1e-10", NULL};
    const char *ks[] = {"layer_mm=0.4", "mode=steady", "cg_rtol=1e-10", NULL};
    bct_error err = {0};
    void *t = harness_create(&d, kt, &err), *s = harness_create(&d, ks, &err);
    bct_outputs ot, os;
    CHECK(harness_step(t, 0, 0.0, NULL, &ot, &err) == 0 && ot.metric == 0, "step 0 is not the zero field");
    CHECK(harness_step(t, 1, 40.0, NULL, &ot, &err) == 0, "%s", err.msg);
    CHECK(harness_step(s, 0, 0.0, NULL, &os, &err) == 0, "%s", err.msg);
    double dm = 0;
    size_t n = (size_t)d.nx * d.ny * d.nz;
    for (size_t q = 0; q < n; q++)
        dm = fmax(dm, fabs(ot.grid.values[q] - os.grid.values[q]));
    printf("transient (40 days, lambda = 1/day) vs steady: max c %.6f vs %.6f, max |diff| %.2e\n",
           ot.metric, os.metric, dm);
    CHECK(os.metric > 0.1 && dm < 1e-6 * os.metric, "transient did not reach the steady state: %g", dm);
    CHECK(strcmp(os.grid.quantity, "tgf") == 0 && os.grid.layout == BCT_GRID_LATTICE &&
          os.grid.nx == d.nx && os.grid.ny == d.ny && os.grid.nz == d.nz,
          "output grid is not the whole lattice with quantity tgf");
    bct_plugin_entry()->destroy(t), bct_plugin_entry()->destroy(s);
}

/* ---- bad input ------------------------------------------------------------ */

static void expect_create_error(const bct_domain *d, const char *const *kv, const char *needle)
{
    bct_error err = {0};
    void *t = harness_create(d, kv, &err);
    printf("  %-28s -> %s\n", kv[0], err.msg);
    CHECK(t == NULL, "accepted %s", kv[0]);
    CHECK(strstr(err.msg, needle) != NULL, "message for %s does not name '%s': %s", kv[0], needle, err.msg);
    if (t)
        bct_plugin_entry()->destroy(t);
}

static void expect_step_error(const bct_domain *d, double dt, const bct_cavity *c, const char *needle)
{
    const char *kv[] = {"layer_mm=0.5", NULL};
    bct_error err = {0};
    void *t = harness_create(d, kv, &err);
    bct_outputs out;
    int rc = t ? harness_step(t, 1, dt, c, &out, &err) : 0;
    printf("  step (%s) -> %s\n", needle, err.msg);
    CHECK(rc == -1 && strstr(err.msg, needle), "step error does not name '%s': %s", needle, err.msg);
    if (t)
        bct_plugin_entry()->destroy(t);
}

static void test_badinput(void)
{
    bct_domain d;
    harness_domain(&d, 0.25, 2.0, 0.8);
    printf("bad input:\n");
    expect_create_error(&d, (const char *[]){"nu_mm2_per_day=-1", NULL}, "nu_mm2_per_day");
    expect_create_error(&d, (const char *[]){"lambda_per_day=-0.5", NULL}, "lambda_per_day");
    expect_create_error(&d, (const char *[]){"layer_mm=50", NULL}, "layer_mm");
    expect_create_error(&d, (const char *[]){"layer_mm=0.1", NULL}, "layer_mm");
    expect_create_error(&d, (const char *[]){"substeps=0", "layer_mm=0.5", NULL}, "substeps");
    expect_create_error(&d, (const char *[]){"mode=explicit", "layer_mm=0.5", NULL}, "mode");
    expect_create_error(&d, (const char *[]){"lambda_per_day=0", "mode=steady", "layer_mm=0.5", NULL},
                        "lambda_per_day");
    expect_create_error(&d, (const char *[]){"nu=1", "layer_mm=0.5", NULL}, "nu");
    bct_cavity c;
    harness_cavity_sphere(&c, &d, 0.8);
    c.dims[2] += 1;
    expect_step_error(&d, 0.5, &c, "dims");
    c.dims[2] -= 1;
    c.i[0] = d.nx + 3;
    expect_step_error(&d, 0.5, &c, "outside");
    c.i[0] = 0;
    c.site_radius_mm *= 2;
    expect_step_error(&d, 0.5, &c, "site_radius_mm");
    expect_step_error(&d, -1.0, NULL, "dt_days");
    harness_cavity_free(&c);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_tgf analytic|decay|mass|symmetry|restart|pattern|modes|badinput\n");
        return 2;
    }
    const char *w = argv[1];
    if (strcmp(w, "analytic") == 0)
        test_analytic();
    else if (strcmp(w, "decay") == 0)
        test_decay();
    else if (strcmp(w, "mass") == 0)
        test_mass();
    else if (strcmp(w, "symmetry") == 0)
        test_symmetry();
    else if (strcmp(w, "restart") == 0)
        test_restart();
    else if (strcmp(w, "pattern") == 0)
        test_pattern();
    else if (strcmp(w, "modes") == 0)
        test_modes();
    else if (strcmp(w, "badinput") == 0)
        test_badinput();
    else {
        fprintf(stderr, "test_tgf: unknown test '%s'\n", w);
        return 2;
    }
    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    return check_failures ? 1 : 0;
}
