/* test_mechanisms.c - the candidate mechanisms of ca-hcp
 * (plugins/healing/mechanisms.h): off at their neutral values gives the
 * thesis' CA bit for bit; each one, switched on, does what its rule says. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ca_run.h"
#include "cavity.h"

enum { N = 30 };

static ca *make(uint64_t seed, const char *const *kv, size_t nkv)
{
    bct_domain d = ca_run_domain(N, 10, seed);
    d.dt_days = 0.5;
    return ca_run_make(&d, kv, nkv);
}

/* Runs a and b side by side and reports the first step their lattices differ, -1 if never. */
static int first_difference(ca *a, ca *b, int steps)
{
    bct_error err = {0};
    for (int s = 1; s <= steps; s++) {
        ca_step(a, NULL, NULL, &err), ca_step(b, NULL, NULL, &err);
        if (memcmp(a->u, b->u, a->h.n))
            return s;
    }
    return -1;
}

static void test_neutral(void)
{
    const char *kv[] = {"t_lag_days=0", "tau_days=0", "rt_factor=1", "rt_start_days=3", "rt_end_days=9",
                        "contraction_mm_per_day=0", "t_c_days=2", "seroma_mm3=0"};
    for (uint64_t seed = 1; seed <= 2; seed++) {
        ca *a = make(seed, NULL, 0), *b = make(seed, kv, sizeof kv / sizeof *kv);
        int s = first_difference(a, b, 60);
        CHECK(s == -1, "neutral mechanism values differ from the default at step %d (seed %d)", s, (int)seed);
        ca_destroy(a), ca_destroy(b);
    }
}

/* Steps [from, to) (1-based CA steps) leave the cavity as it is: no division at all. */
static void expect_frozen(ca *c, int from, int to, const char *what)
{
    bct_error err = {0};
    for (int s = 1; s < to; s++) {
        size_t before = c->n_cav;
        ca_step(c, NULL, NULL, &err);
        if (s >= from) {
            CHECK(c->n_cav == before && c->last_edge_divisions == 0 && c->last_layer_divisions == 0,
                  "%s: step %d changed the cavity %zu -> %zu", what, s, before, c->n_cav);
        } else {
            CHECK(c->n_cav < before, "%s: step %d should heal (%zu -> %zu)", what, s, before, c->n_cav);
        }
    }
    size_t before = c->n_cav;
    ca_step(c, NULL, NULL, &err);
    CHECK(c->n_cav < before, "%s: healing resumes at step %d", what, to);
}

static void test_lag_and_rt(void)
{
    const char *lag[] = {"t_lag_days=5"}; /* dt 0.5: steps starting at t < 5 d, i.e. CA steps 1..10 */
    ca *c = make(3, lag, 1);
    expect_frozen(c, 1, 11, "lag");
    ca_destroy(c);
    const char *rt[] = {"rt_factor=0", "rt_start_days=4", "rt_end_days=8"}; /* steps 9..16 */
    c = make(3, rt, 3);
    expect_frozen(c, 9, 17, "radiotherapy");
    ca_destroy(c);
}

static void test_decay(void)
{
    /* rate x exp(-t/tau): over days 10-20 with tau = 5 d the divisions are
     * exp(-2..-4) ~ 5% of the baseline's, before day 1 ~90-100% */
    const char *kv[] = {"tau_days=5"};
    ca *a = make(4, NULL, 0), *b = make(4, kv, 1);
    bct_error err = {0};
    double early[2] = {0, 0}, late[2] = {0, 0};
    for (int s = 1; s <= 40; s++) {
        ca_step(a, NULL, NULL, &err), ca_step(b, NULL, NULL, &err);
        double da = (double)(a->last_edge_divisions + a->last_layer_divisions);
        double db = (double)(b->last_edge_divisions + b->last_layer_divisions);
        if (s <= 2)
            early[0] += da, early[1] += db;
        if (s > 20)
            late[0] += da, late[1] += db;
    }
    CHECK(early[1] > 0.85 * early[0], "decay: early divisions %g vs %g", early[1], early[0]);
    CHECK(late[1] < 0.2 * late[0] && late[1] > 0, "decay: late divisions %g vs %g", late[1], late[0]);
    ca_destroy(a), ca_destroy(b);
}

/* Empty sites with a cell neighbour (the boundary layer the rule fills). */
static size_t boundary(const ca *c)
{
    size_t n = 0, nb[BCT_HCP_NB];
    for (size_t w = 0; w < c->n_cav; w++) {
        int i, j, k;
        bct_hcp_ijk(&c->h, c->cav[w], &i, &j, &k);
        int m = bct_hcp_neighbors(&c->h, i, j, k, nb), any = 0;
        for (int q = 0; q < m; q++)
            any |= c->u[nb[q]];
        n += any;
    }
    return n;
}

static void test_contraction(void)
{
    /* no proliferation, wall speed 0.5 mm/day, dt 0.5, 2r = 1 mm: q = 0.25 of
     * the boundary per step from day 3 (CA step 7) on; nothing before */
    const char *kv[] = {"p_edge=0", "alpha0=0", "alpha1=0", "mobility_steps=0", "contraction_mm_per_day=0.5",
                        "t_c_days=3"}; /* no mobility: the boundary counted here is the one the rule sees */
    ca *c = make(5, kv, 6);
    bct_error err = {0};
    size_t filled = 0, offered = 0;
    for (int s = 1; s <= 20; s++) {
        size_t before = c->n_cav, b = boundary(c);
        ca_step(c, NULL, NULL, &err);
        if (s <= 6)
            CHECK(c->n_cav == before, "contraction before t_c: step %d %zu -> %zu", s, before, c->n_cav);
        else
            filled += before - c->n_cav, offered += b;

    }
    double f = (double)filled / (double)offered, sd = sqrt(0.25 * 0.75 / (double)offered);
    CHECK(fabs(f - 0.25) < 4 * sd, "contraction fills %.4f of the boundary per step, want 0.25 +- %.4f", f, 4 * sd);
    ca_destroy(c);
}

static void test_seroma(void)
{
    /* 10 mm wound ~ 4190 mm^3; floor at 1000 mm^3 */
    const char *kv[] = {"seroma_mm3=1000"};
    ca *c = make(6, kv, 1);
    bct_error err = {0};
    double vs = bct_hcp_site_volume(&c->h), floor_hit = -1;
    for (int s = 1; s <= 150; s++) {
        double before = (double)c->n_cav * vs;
        ca_step(c, NULL, NULL, &err);
        double v = (double)c->n_cav * vs;
        if (before <= 1000)
            CHECK(v == before, "seroma: step %d moved below the floor %g -> %g", s, before, v);
        if (v <= 1000 && floor_hit < 0)
            floor_hit = v;
    }
    /* one step overshoots the floor by at most that step's fill (~10% here) */
    CHECK(floor_hit > 800 && floor_hit <= 1000, "seroma: stopped at %g mm^3", floor_hit);
    ca_destroy(c);
}

/* The run's seroma ([domain] seroma_*): the cavity never falls more than
 * one step's fill below the resorbing fluid volume (while that is above a
 * tenth of the wound), and closes once the fluid is gone. */
static void test_run_seroma(void)
{
    bct_domain d = ca_run_domain(N, 10, 7);
    d.dt_days = 0.5, d.seroma_fill = 0.8, d.seroma_tau_days = 20, d.seroma_end_fill = 0.01;
    ca *c = ca_run_make(&d, NULL, 0);
    bct_error err = {0};
    double vs = bct_hcp_site_volume(&c->h), v0 = (double)c->n_wound * vs, worst = 1e300;
    int closed_at = -1, held = 0;
    for (int s = 1; s <= 250 && closed_at < 0; s++) {
        double floor = bct_seroma_fraction(&d, (s - 1) * d.dt_days) * v0;
        double before = (double)c->n_cav * vs;
        ca_step(c, NULL, NULL, &err);
        double v = (double)c->n_cav * vs;
        if (floor > 0 && before <= floor) {
            CHECK(v == before, "run seroma: step %d moved below the fluid %g -> %g (floor %g)", s, before, v, floor);
            held++;
        }
        if (floor > 0.1 * v0) /* a step fills a few % of a large cavity, more of a small one */
            worst = fmin(worst, v / floor);
        if (c->n_cav == 0)
            closed_at = s;
    }
    printf("run seroma: held at the fluid volume in %d steps, cavity / fluid >= %.3f, closed at step %d (fluid gone "
           "at day %.1f)\n", held, worst, closed_at, d.seroma_tau_days * log(d.seroma_fill / d.seroma_end_fill));
    CHECK(held > 10, "the fluid never held the cavity (%d steps)", held);
    CHECK(worst > 0.85, "the cavity fell to %.3f of the fluid volume", worst);
    CHECK(closed_at > 0 && closed_at * d.dt_days >= d.seroma_tau_days * log(d.seroma_fill / d.seroma_end_fill) - 1,
          "closed at step %d, before the fluid was gone", closed_at);
    ca_destroy(c);
}

static void expect_refused(const char *kv, const char *want)
{
    bct_domain d = ca_run_domain(N, 10, 1);
    d.dt_days = 0.5;
    bct_params *p = bct_params_create("x.ini", "healing", &kv, 1);
    bct_error err = {0};
    ca *c = NULL;
    CHECK(ca_create(&d, p, &c, &err) != 0 && strstr(err.msg, want), "%s: got `%s`", kv, err.msg);
    ca_destroy(c);
    bct_params_destroy(p);
}

int main(void)
{
    test_neutral();
    test_lag_and_rt();
    test_decay();
    test_contraction();
    test_seroma();
    test_run_seroma();
    expect_refused("rt_factor=1.5", "rt_factor");
    expect_refused("rt_end_days=-1", "rt_end_days");
    expect_refused("tau_days=0.0001", "tau_days");
    expect_refused("seroma_mm3=-2", "seroma_mm3");
    expect_refused("contraction_mm_per_day=1000", "contraction_mm_per_day");
    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    else
        printf("fit mechanisms: all checks passed\n");
    return check_failures ? 1 : 0;
}
