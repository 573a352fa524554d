/* test_kinetics.c - ca-hcp's physical kinetics (plugins/common/ca_kinetics.h):
 * the conversion's numbers and scalings, the errors at its limits, and the
 * convergence claim: at the same physical rates, the 20 mm wound's volume
 * curve on the 30^3 lattice (r = 1 mm) agrees with the 60^3 one (r = 0.5 mm)
 * within the seed spread, where the old lattice keys differ by many spreads. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ca_run.h"


static int fails;

/* a == b within tol, both printed when not */
#define NEAR(a, b, tol) CHECK(fabs((a) - (b)) <= (tol), "%.17g vs %.17g", (double)(a), (double)(b))

static void conversion(void)
{
    ca_kinetics k = ca_kinetics_default();
    ca_lattice_rates L;
    char why[512];
    /* the defaults are the thesis' lattice values at r = 0.5 mm, dt = 0.5 d */
    NEAR(k.front_mm_per_day, 0.05 * 2 * sqrt(2.0 / 3) * 0.5 / 0.5, 1e-12);
    NEAR(k.mitosis_per_day, 0.1, 1e-12);
    NEAR(k.mobility_mm2_per_day, 2.0 / 3, 1e-12);
    NEAR(k.redistribution_mm, sqrt(15.0), 1e-12);
    CHECK(ca_kinetics_to_lattice(&k, 0.5, 0.5, 0.5, &L, why, sizeof why) == 0, "conversion");
    NEAR(L.p_edge, 0.05, 1e-12);
    NEAR(L.alpha0, 0.05, 1e-12);
    NEAR(L.alpha1, 0.05, 1e-12);
    CHECK(L.mobility_steps == 4 && L.redistribution_steps == 30, "conversion");
    /* halving r: the front's probability doubles (dt/r), mobility and
     * redistribution steps x4 (1/r^2), mitosis unchanged */
    CHECK(ca_kinetics_to_lattice(&k, 0.25, 0.5, 0.5, &L, why, sizeof why) == 0, "conversion");
    NEAR(L.p_edge, 0.1, 1e-12);
    NEAR(L.alpha0, 0.05, 1e-12);
    CHECK(L.mobility_steps == 16 && L.redistribution_steps == 120, "conversion");
    /* doubling dt: probabilities and mobility steps x2, redistribution not */
    CHECK(ca_kinetics_to_lattice(&k, 0.5, 1.0, 0.5, &L, why, sizeof why) == 0, "conversion");
    NEAR(L.p_edge, 0.1, 1e-12);
    NEAR(L.alpha0, 0.1, 1e-12);
    CHECK(L.mobility_steps == 8 && L.redistribution_steps == 30, "conversion");
    /* r = 1 mm: 1 mobility step, 7.5 redistribution steps round to 8 and
     * the realised length is returned */
    CHECK(ca_kinetics_to_lattice(&k, 1.0, 0.5, 0.5, &L, why, sizeof why) == 0, "conversion");
    CHECK(L.mobility_steps == 1 && L.redistribution_steps == 8, "conversion");
    NEAR(L.redistribution_mm, sqrt(16.0), 1e-12);
    /* the limits */
    CHECK(ca_kinetics_to_lattice(&k, 0.02, 0.5, 0.5, &L, why, sizeof why) == -1 && strstr(why, "p_edge"), "conversion");
    CHECK(ca_kinetics_to_lattice(&k, 0.5, 6.0, 0.5, &L, why, sizeof why) == -1 && strstr(why, "alpha0 + alpha1"), "conversion");
    /* from_lattice inverts to_lattice */
    ca_kinetics b = ca_kinetics_from_lattice(0.05, 0.05, 0.05, 4, 30, 0.5, 0.5, 0.5);
    NEAR(b.front_mm_per_day, k.front_mm_per_day, 1e-15);
}

/* ca_create with kv on an n^3 box of site radius r; returns the error text
 * (empty when it was created). */
static const char *create_error(int n, double r, const char *const *kv, size_t nkv)
{
    static bct_error err;
    memset(&err, 0, sizeof err);
    bct_domain d = bct_domain_cube(n, r, n * r * 2 / 3);
    d.dt_days = 0.5, d.seed = 1;
    bct_params *p = bct_params_create("kin.ini", "healing", kv, nkv);
    ca *c = NULL;
    if (!ca_create(&d, p, &c, &err))
        bct_params_check_unused(p, &err);
    ca_destroy(c);
    bct_params_destroy(p);
    return err.msg;
}

static void errors(void)
{
    const char *a[] = {"kinetics=physical", "p_edge=0.05"};
    CHECK(strstr(create_error(12, 0.5, a, 2), "p_edge is a lattice parameter") != NULL, "message: %s", create_error(12, 0.5, a, 2));
    const char *b[] = {"kinetics=physical", "mobility_steps=4", "mobility_mm2_per_day=1"};
    CHECK(strstr(create_error(12, 0.5, b, 3), "both given") != NULL, "message: %s", create_error(12, 0.5, b, 3));
    const char *c[] = {"kinetics=physical", "active_layer_mm=0.4"};
    CHECK(strstr(create_error(12, 0.5, c, 2), "too coarse for the layer") != NULL, "message: %s", create_error(12, 0.5, c, 2));
    const char *d[] = {"kinetics=physical", "front_mm_per_day=50"};
    CHECK(strstr(create_error(12, 0.5, d, 2), "p_edge = ") != NULL, "message: %s", create_error(12, 0.5, d, 2));
    const char *e[] = {"front_mm_per_day=0.1"}; /* lattice kinetics: not a key */
    CHECK(strstr(create_error(12, 0.5, e, 1), "front_mm_per_day") != NULL, "message: %s", create_error(12, 0.5, e, 1));
    const char *f[] = {"kinetics=physical"};
    CHECK(create_error(12, 0.5, f, 1)[0] == 0, "defaults refused: %s", create_error(12, 0.5, f, 1));
    printf("errors: %s\n", create_error(12, 0.5, a, 2));
}

/* Mean V/V0 at whole days over S seeds, and its seed sd. */
static void curve(int n, double r, const char *const *kv, size_t nkv, int S, double *mean, double *sd, int days)
{
    static double v[8][200];
    for (int k = 0; k < S; k++) {
        bct_domain d = bct_domain_cube(n, r, 20);
        d.dt_days = 0.5, d.seed = (uint64_t)(k + 1);
        ca *c = ca_run_make(&d, kv, nkv);
        double n0 = (double)c->n_cav;
        bct_error err = {0};
        for (int t = 0; t <= days; t++) {
            v[k][t] = (double)c->n_cav / n0;
            for (int s = 0; s < 2 && c->n_cav > 0; s++)
                if (ca_step(c, NULL, NULL, &err))
                    fprintf(stderr, "%s\n", err.msg), fails++;
        }
        ca_destroy(c);
    }
    for (int t = 0; t <= days; t++) {
        double m = 0, q = 0;
        for (int k = 0; k < S; k++)
            m += v[k][t] / S;
        for (int k = 0; k < S; k++)
            q += (v[k][t] - m) * (v[k][t] - m);
        mean[t] = m, sd[t] = S > 1 ? sqrt(q / (S - 1)) : 0;
    }
}

/* The largest |difference| of two curves, and the seed spread there. */
static double max_diff(const double *a, const double *sa, const double *b, const double *sb, int days, double *sd)
{
    double m = 0;
    for (int t = 0; t <= days; t++)
        if (fabs(a[t] - b[t]) > m)
            m = fabs(a[t] - b[t]), *sd = hypot(sa[t], sb[t]);
    return m;
}

/* At r = 0.5 mm and dt = 0.5 d the default physical rates are the thesis'
 * lattice defaults: the same cavities, step for step. */
static void same_as_thesis(void)
{
    bct_domain d = bct_domain_cube(40, 0.5, 10);
    d.dt_days = 0.5, d.seed = 3;
    const char *phys[] = {"kinetics=physical"}, *lat[] = {"redistribution_steps=30"}; /* Dx/2 of 60^3 */
    ca *a = ca_run_make(&d, phys, 1), *b = ca_run_make(&d, lat, 1);
    bct_error err = {0};
    int same = 1, t;
    for (t = 0; t < 40 && same && a->n_cav > 0; t++) {
        ca_step(a, NULL, NULL, &err), ca_step(b, NULL, NULL, &err);
        same = a->n_cav == b->n_cav && !memcmp(a->u, b->u, a->h.n);
    }
    CHECK(same, "physical defaults and lattice defaults differ at step %d", t);
    printf("physical defaults = thesis lattice defaults for %d steps (40^3, 10 mm wound)\n", t);
    ca_destroy(a), ca_destroy(b);
}

static void convergence(int S)
{
    enum { DAYS = 60 };
    double m30[DAYS + 1], s30[DAYS + 1], m60[DAYS + 1], s60[DAYS + 1], sd = 0;
    const char *phys[] = {"kinetics=physical"};
    curve(30, 1.0, phys, 1, S, m30, s30, DAYS);
    curve(60, 0.5, phys, 1, S, m60, s60, DAYS);
    double d = max_diff(m30, s30, m60, s60, DAYS, &sd);
    printf("physical: max |V/V0 (30^3, r 1) - V/V0 (60^3, r 0.5)| = %.4f, seed spread there %.4f (%d seeds)\n", d,
           sd, S);
    CHECK(d < 2 * sd + 0.004, "30^3 vs 60^3 differ by %.4f > 2 x %.4f + 0.004", d, sd);
    /* the old keys unchanged on both lattices: the coarse one closes ~25% sooner */
    const char *lat[] = {"active_layer_mm=2"};
    double l30[DAYS + 1], ls30[DAYS + 1];
    curve(30, 1.0, lat, 1, S, l30, ls30, DAYS);
    double dl = max_diff(l30, ls30, m60, s60, DAYS, &sd);
    printf("lattice keys: max |difference| = %.4f, seed spread there %.4f\n", dl, sd);
    CHECK(dl > 0.05 && dl > 5 * sd, "the old keys differ by only %.4f (spread %.4f)", dl, sd);
}

int main(void)
{
    conversion();
    errors();
    same_as_thesis();
    convergence(ca_run_sanitized() ? 2 : 4);
    printf(fails || check_failures ? "kinetics: FAILED\n" : "kinetics: ok\n");
    return fails || check_failures ? 1 : 0;
}
