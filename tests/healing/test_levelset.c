/* test_levelset.c - the level-set healing model (plugin levelset), in
 * process:
 *  sphere      constant normal speed, no strain, no TGF cut-off, no
 *              curvature: R(t) = R0 - V t; the radius error at three
 *              resolutions, the observed order; the error must shrink;
 *  halfspace   E = Emax for z < Dz/2, 0 above (chapter 4.1): the centroid
 *              moves toward +z, as with the CA; without strain it stays;
 *  resolution  fixed physical parameters, three resolutions: the volume
 *              curve V(t)/V0 converges (the differences shrink);
 *  resume      save after some steps, load into a new instance, go on:
 *              the same cavities as the uninterrupted run;
 *  seroma      with the run's seroma, the cavity stops at the fluid volume;
 *  curvature   mean-curvature flow alone: R^2 = R0^2 - 4 eps t;
 *  tgf         active_layer = tgf: no front motion where TGF < c_min;
 *  ellipsoid   the domain's ellipsoidal wound is the initial zero level set;
 *  mechanisms  ca-hcp's candidate mechanisms (lag, decay, radiotherapy,
 *              contraction) on a sphere against their closed forms; at
 *              neutral values bit for bit the model without them.
 *   test_levelset MODE PLUGIN_SO */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ca_run.h"
#include "levelset.h"

static levelset *make(const bct_domain *d, const char *const *kv, size_t nkv)
{
    bct_params *p = bct_params_create("test.ini", "healing", kv, nkv);
    bct_error err = {0};
    ls_params q;
    levelset *l = NULL;
    if (ls_read_params(&q, d, p, &err) || bct_params_check_unused(p, &err) || ls_create(d, &q, &l, &err)) {
        fprintf(stderr, "levelset: %s\n", err.msg);
        exit(2);
    }
    bct_params_destroy(p);
    return l;
}

static void step(levelset *l, const bct_grid *strain, double dt)
{
    bct_error err = {0};
    if (ls_step(l, strain, NULL, dt, &err)) {
        fprintf(stderr, "ls_step: %s\n", err.msg);
        exit(2);
    }
}

/* A box of n sites per axis with site radius r (a cube of about the same
 * physical size at every resolution), wound radius R at its centre. */
static bct_domain domain(int n, double r, double R)
{
    bct_domain d = bct_domain_cube(n, r, R);
    d.dt_days = 0.5;
    d.seed = 1;
    d.run_id = "test";
    return d;
}

/* ---- sphere ---- */

static void sphere_order(const char *order)
{
    const double R0 = 8, V = 1, T = 4; /* R(T) = 4 mm */
    const double rr[3] = {0.5, 0.35, 0.25};
    double e[3];
    const char *const kv[] = {"beta0_mm_per_day=1", "beta1_mm_per_day=0", order};
    for (int q = 0; q < 3; q++) {
        int n = (int)lround(12.5 / rr[q]); /* ~25 mm box */
        bct_domain d = domain(n, rr[q], R0);
        levelset *l = make(&d, kv, 3);
        e[q] = 0;
        for (int s = 1; s * d.dt_days <= T + 1e-9; s++) {
            step(l, NULL, d.dt_days);
            double R = ls_radius(l, d.wound_center_mm), ex = R0 - V * s * d.dt_days;
            e[q] = fmax(e[q], fabs(R - ex));
        }
        printf("sphere %s: grid %.2f mm (%dx%dx%d nodes): max |R - (R0 - V t)| over %g days = %.4f mm\n", order,
               l->dx, l->gx, l->gy, l->gz, T, e[q]);
        ls_destroy(l);
    }
    for (int q = 1; q < 3; q++)
        printf("sphere %s: observed order %.2f (grid %.2f -> %.2f mm)\n", order,
               log(e[q - 1] / e[q]) / log(rr[q - 1] / rr[q]), 2 * rr[q - 1], 2 * rr[q]);
    CHECK(e[1] < e[0] && e[2] < e[1], "%s: radius error does not shrink with the grid: %g %g %g", order, e[0], e[1],
          e[2]);
    CHECK(e[2] < 0.25, "%s: radius error on the finest grid %g mm >= 0.25 mm", order, e[2]);
}

/* first-order Godunov + Euler, and the default ENO2 + Heun */
static void sphere(void)
{
    sphere_order("order=1");
    sphere_order("order=2");
}

/* ---- half space ---- */

typedef struct trace {
    int    closed_at, half_at;
    double frac[401], cz[401], cx[401], cy[401];
    double seconds;
} trace;

static void run_trace(levelset *l, const bct_grid *strain, double dt, int max_steps, trace *t)
{
    bct_cavity_geom g, g0;
    bct_cavity_geometry(&l->h, l->cav, l->n_cav, &g0);
    memset(t, 0, sizeof *t);
    t->closed_at = t->half_at = -1;
    t->frac[0] = 1, t->cx[0] = g0.centroid_mm[0], t->cy[0] = g0.centroid_mm[1], t->cz[0] = g0.centroid_mm[2];
    for (int s = 1; s <= max_steps && s <= 400; s++) {
        if (l->n_cav)
            step(l, strain, dt);
        bct_cavity_geometry(&l->h, l->cav, l->n_cav, &g);
        t->frac[s] = g.volume_mm3 / g0.volume_mm3;
        t->cx[s] = l->n_cav ? g.centroid_mm[0] : t->cx[s - 1];
        t->cy[s] = l->n_cav ? g.centroid_mm[1] : t->cy[s - 1];
        t->cz[s] = l->n_cav ? g.centroid_mm[2] : t->cz[s - 1];
        if (t->half_at < 0 && t->frac[s] <= 0.5)
            t->half_at = s;
        if (t->closed_at < 0 && !l->n_cav)
            t->closed_at = s;
    }
}

static void halfspace(void)
{
    bct_domain d = ca_run_domain(60, 20, 1);
    static trace th, tn;
    levelset *l = make(&d, NULL, 0);
    bct_grid g;
    ca_run_halfspace(&l->h, &g);
    run_trace(l, &g, d.dt_days, 400, &th);
    ls_destroy(l);
    free(g.values);
    l = make(&d, NULL, 0);
    run_trace(l, NULL, d.dt_days, 400, &tn);
    ls_destroy(l);
    int hs = th.half_at, hn = tn.half_at;
    CHECK(hs > 0 && hn > 0 && th.closed_at > 0 && tn.closed_at > 0, "no half volume / closure (%d %d %d %d)", hs, hn,
          th.closed_at, tn.closed_at);
    if (hs <= 0 || hn <= 0)
        return;
    double dz = th.cz[hs] - th.cz[0], dxy = hypot(th.cx[hs] - th.cx[0], th.cy[hs] - th.cy[0]);
    double dzn = tn.cz[hn] - tn.cz[0];
    printf("halfspace: half volume at step %d, centroid shift +z %.2f mm (x/y %.2f mm); closed at step %d\n", hs, dz,
           dxy, th.closed_at);
    printf("no stress: half volume at step %d, centroid shift z %.3f mm; closed at step %d (ca-hcp: 108)\n", hn, dzn,
           tn.closed_at);
    CHECK(dz > 1, "half-space centroid shift %g mm toward +z is not > 1 mm", dz);
    CHECK(dxy < 0.5, "half-space centroid moved %g mm sideways", dxy);
    CHECK(fabs(dzn) < 0.5, "no-stress centroid moved %g mm in z", dzn);
    CHECK(th.closed_at < tn.closed_at, "the half space does not close sooner (%d vs %d)", th.closed_at, tn.closed_at);
    CHECK(abs(tn.closed_at - 108) <= 8, "no-stress closure at step %d, not within 8 steps of ca-hcp's 108",
          tn.closed_at);
}

/* ---- resolution ---- */

static void resolution(void)
{
    const double rr[3] = {0.5, 0.35, 0.25};
    static trace t[3];
    for (int q = 0; q < 3; q++) {
        bct_domain d = domain((int)lround(12.5 / rr[q]), rr[q], 8);
        levelset *l = make(&d, NULL, 0);
        run_trace(l, NULL, d.dt_days, 60, &t[q]);
        printf("resolution: r = %.2f mm: closed at step %d, V/V0 at steps 10, 20, 30: %.4f %.4f %.4f\n", rr[q],
               t[q].closed_at, t[q].frac[10], t[q].frac[20], t[q].frac[30]);
        ls_destroy(l);
    }
    double dif[2] = {0, 0};
    for (int q = 0; q < 2; q++)
        for (int s = 0; s <= 60; s++)
            dif[q] = fmax(dif[q], fabs(t[q].frac[s] - t[q + 1].frac[s]));
    printf("resolution: max |V/V0 difference| r 0.50 vs 0.35: %.4f, 0.35 vs 0.25: %.4f\n", dif[0], dif[1]);
    CHECK(dif[1] < dif[0], "the volume curve does not converge: %g then %g", dif[0], dif[1]);
    CHECK(dif[1] < 0.03, "finest difference %g >= 0.03", dif[1]);
}

/* ---- resume: the plugin's save / load ---- */

static void resume(const char *so)
{
    const bct_plugin *pl = ca_run_load_plugin(so);
    CHECK(!strcmp(pl->name, "levelset") && !strcmp(pl->role, "healing"), "plugin %s role %s", pl->name, pl->role);
    bct_domain d = ca_run_domain(40, 12, 1);
    bct_error err = {0};
    bct_params *p = bct_params_create("test.ini", "healing", NULL, 0);
    void *a, *b;
    CHECK(!pl->create(&d, p, &a, &err) && !pl->create(&d, p, &b, &err), "create: %s", err.msg);
    ca_run_store st = {.n = 0};
    bct_state_writer w = {&st, ca_run_put};
    bct_state_reader r = {&st, ca_run_get};
    bct_outputs oa, ob;
    int same = 1, closed = 0;
    for (int s = 0; s <= 80; s++) {
        bct_inputs in = {.step = s, .t_days = s * d.dt_days, .dt_days = d.dt_days};
        memset(&oa, 0, sizeof oa), memset(&ob, 0, sizeof ob);
        pl->step(a, &in, &oa, &err);
        if (s == 20)
            CHECK(!pl->save(a, &w) && !pl->load(b, &r), "save/load");
        if (s > 20) {
            pl->step(b, &in, &ob, &err);
            same &= ca_run_same_cavity(&oa.cavity, &ob.cavity);
            closed = oa.cavity.closed;
        }
    }
    printf("resume: saved at step 20, loaded into a new instance: cavities %s to step 80 (closed %d)\n",
           same ? "identical" : "DIFFER", closed);
    CHECK(same, "the resumed instance's cavities differ");
    CHECK(closed, "the 12 mm wound did not close in 80 steps");
    /* a state of another grid is refused */
    for (int i = 0; i < st.n; i++)
        if (!strcmp(st.b[i].name, "dims"))
            ((int64_t *)st.b[i].data)[0]++;
    CHECK(pl->load(b, &r) == -1, "load accepted a state of another grid");
    pl->destroy(a), pl->destroy(b);
    bct_params_destroy(p);
    ca_run_store_free(&st);
}

/* ---- the run's seroma floor ---- */

static void seroma(void)
{
    bct_domain d = ca_run_domain(40, 12, 1);
    d.seroma_fill = 0.3, d.seroma_tau_days = 1e6, d.seroma_end_fill = 0.01;
    levelset *l = make(&d, NULL, 0);
    static trace t;
    run_trace(l, NULL, d.dt_days, 120, &t);
    double fmin_ = t.frac[120];
    printf("seroma: fluid 30%% of the wound (no resorption): V/V0 stays at %.3f after 120 steps\n", fmin_);
    CHECK(t.closed_at < 0 && fmin_ <= 0.3 && fmin_ > 0.2, "V/V0 = %g with a 0.3 seroma floor", fmin_);
    ls_destroy(l);
}

/* ---- curvature: a sphere under mean-curvature flow alone ---- */

/* beta0 = beta1 = 0, epsilon = 0.5 mm^2/day: kappa = 2/R, so
 * dR/dt = -2 eps / R and R(t)^2 = R0^2 - 4 eps t. */
static void curvature(void)
{
    const double R0 = 6, eps = 0.5, T = 8;
    static const char *const kv[] = {"beta0_mm_per_day=0", "beta1_mm_per_day=0", "curvature_mm2_per_day=0.5"};
    bct_domain d = domain(40, 0.35, R0);
    levelset *l = make(&d, kv, 3);
    double e = 0;
    for (int s = 1; s * d.dt_days <= T + 1e-9; s++) {
        step(l, NULL, d.dt_days);
        double ex = sqrt(R0 * R0 - 4 * eps * s * d.dt_days);
        e = fmax(e, fabs(ls_radius(l, d.wound_center_mm) - ex));
    }
    printf("curvature: R0 %g mm, eps %g mm^2/day, %g days (R %g -> %.3f mm), %ld substeps: max radius error %.4f mm\n",
           R0, eps, T, R0, sqrt(R0 * R0 - 4 * eps * T), l->substeps, e);
    CHECK(e < 0.15, "mean-curvature flow radius error %g mm >= 0.15 mm", e);
    ls_destroy(l);
}

/* ---- the growth-factor cut-off: F = [TGF >= c_min] ---- */

static void tgf(void)
{
    static const char *const kv[] = {"active_layer=tgf", "c_min=0.5"};
    bct_domain d = ca_run_domain(40, 12, 1);
    levelset *l = make(&d, kv, 2);
    bct_grid g; /* TGF = 1 above the wound's centre plane, 0 below */
    ca_run_halfspace(&l->h, &g);
    for (size_t s = 0; s < l->h.n; s++)
        g.values[s] = 1.0f - g.values[s];
    g.quantity = "tgf", g.unit = "1";
    bct_cavity_geom g0, g1;
    bct_cavity_geometry(&l->h, l->cav, l->n_cav, &g0);
    double zmin0 = 1e30, zmin1 = 1e30, x[3];
    for (size_t w = 0; w < l->n_cav; w++) {
        int i, j, k;
        bct_hcp_ijk(&l->h, l->cav[w], &i, &j, &k);
        bct_hcp_position(&l->h, i, j, k, x);
        zmin0 = fmin(zmin0, x[2]);
    }
    bct_error err = {0};
    for (int s = 0; s < 20; s++)
        CHECK(!ls_step(l, NULL, &g, d.dt_days, &err), "ls_step: %s", err.msg);
    bct_cavity_geometry(&l->h, l->cav, l->n_cav, &g1);
    for (size_t w = 0; w < l->n_cav; w++) {
        int i, j, k;
        bct_hcp_ijk(&l->h, l->cav[w], &i, &j, &k);
        bct_hcp_position(&l->h, i, j, k, x);
        zmin1 = fmin(zmin1, x[2]);
    }
    printf("tgf: F = 0 below the mid-plane: after 20 steps V/V0 = %.3f, lowest cavity site %.2f -> %.2f mm, "
           "centroid z %+.2f mm\n",
           g1.volume_mm3 / g0.volume_mm3, zmin0, zmin1, g1.centroid_mm[2] - g0.centroid_mm[2]);
    CHECK(g1.volume_mm3 < 0.9 * g0.volume_mm3, "the cavity did not close where TGF >= c_min");
    CHECK(zmin1 == zmin0, "the front moved where TGF < c_min (lowest site %g -> %g)", zmin0, zmin1);
    CHECK(g1.centroid_mm[2] < g0.centroid_mm[2], "closing from above must move the centroid down");
    CHECK(ls_step(l, NULL, NULL, d.dt_days, &err) == -1 && strstr(err.msg, "needs a TGF input"),
          "active_layer = tgf without a TGF input: %s", err.msg);
    free(g.values);
    ls_destroy(l);
}

/* ---- an ellipsoidal wound: the initial level set is the domain's ---- */

static void ellipsoid(void)
{
    bct_domain d = ca_run_domain(60, 15, 1);
    d.wound_axes_mm[0] = 18, d.wound_axes_mm[1] = 14, d.wound_axes_mm[2] = 10;
    levelset *l = make(&d, NULL, 0);
    size_t same = 0;
    for (size_t w = 0, c = 0; w < l->n_wound && c < l->n_cav; w++)
        if (l->wound_sites[w] == l->cav[c])
            same++, c++;
    printf("ellipsoid 18 x 14 x 10 mm: %zu of the %zu wound sites inside the initial zero level set\n", same,
           l->n_wound);
    CHECK(l->n_cav == same && (double)same > 0.99 * (double)l->n_wound, "initial cavity %zu / %zu wound sites",
          same, l->n_wound);
    static trace t;
    run_trace(l, NULL, d.dt_days, 200, &t);
    printf("ellipsoid: closed at step %d (smallest semi-axis 10 mm / 0.37 mm/day = step %.0f)\n", t.closed_at,
           10 / 0.37 / d.dt_days);
    CHECK(t.closed_at > 0 && fabs(t.closed_at - 10 / 0.37 / d.dt_days) < 8, "ellipsoid closed at %d", t.closed_at);
    ls_destroy(l);
}

/* ---- ca-hcp's candidate mechanisms (mechanisms.h) ---- */

/* R after T days of a sphere (R0 = 8 mm, beta0 = 1 mm/day, dt 0.5 d, grid
 * 0.7 mm) with one mechanism on, against the closed form of the speed that
 * mechanism gives: the rate factor is piecewise constant over each step
 * (evaluated at its start, as in ca-hcp), contraction adds its speed. */
typedef struct mech_case { const char *name, *kv[3]; double T, R; } mech_case;

static double mech_radius(const char *const *kv, size_t n, double T, double **phi, size_t *gn)
{
    bct_domain d = domain(36, 0.35, 8);
    const char *all[6] = {"beta0_mm_per_day=1", "beta1_mm_per_day=0"};
    for (size_t i = 0; i < n; i++)
        all[2 + i] = kv[i];
    levelset *l = make(&d, all, 2 + n);
    for (int s = 1; s * d.dt_days <= T + 1e-9; s++)
        step(l, NULL, d.dt_days);
    double R = ls_radius(l, d.wound_center_mm);
    *gn = l->gn;
    *phi = malloc(l->gn * sizeof(double));
    memcpy(*phi, l->phi, l->gn * sizeof(double));
    ls_destroy(l);
    return R;
}

static void mechanisms(void)
{
    /* decay: R0 - sum_k dt exp(-k dt / tau), k = 0..7 */
    double decay = 0;
    for (int k = 0; k < 8; k++)
        decay += 0.5 * exp(-0.5 * k / 2.0);
    const mech_case cases[] = {
        {"none", {NULL}, 4, 8 - 4},
        {"lag", {"t_lag_days=2"}, 4, 8 - 2},
        {"decay", {"tau_days=2"}, 4, 8 - decay},
        {"radiotherapy", {"rt_factor=0.2", "rt_start_days=1", "rt_end_days=3"}, 4, 8 - (1 + 0.2 * 2 + 1)},
        {"contraction", {"contraction_mm_per_day=0.5", "t_c_days=1"}, 3, 8 - 3 - 0.5 * 2},
    };
    double *base = NULL, *phi = NULL;
    size_t gn = 0, gn2 = 0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        size_t n = 0;
        while (n < 3 && cases[c].kv[n])
            n++;
        double R = mech_radius(cases[c].kv, n, cases[c].T, &phi, &gn);
        printf("mechanisms: %-12s R(%g d) = %.3f mm, closed form %.3f mm (error %.3f mm)\n", cases[c].name,
               cases[c].T, R, cases[c].R, R - cases[c].R);
        CHECK(fabs(R - cases[c].R) < 0.12, "%s: R = %g mm, closed form %g mm", cases[c].name, R, cases[c].R);
        if (c == 0)
            base = phi;
        else
            free(phi);
    }
    /* every key at its neutral value changes nothing, bit for bit */
    const char *neutral[] = {"t_lag_days=0", "tau_days=0", "rt_factor=1"};
    mech_radius(neutral, 3, 4, &phi, &gn2);
    CHECK(gn2 == gn && memcmp(phi, base, gn * sizeof(double)) == 0, "neutral mechanism keys changed phi");
    free(phi), free(base);
}

int main(int argc, char **argv)
{
    const char *m = argc > 1 ? argv[1] : "";
    if (!strcmp(m, "sphere"))
        sphere();
    else if (!strcmp(m, "halfspace"))
        halfspace();
    else if (!strcmp(m, "resolution"))
        resolution();
    else if (!strcmp(m, "resume") && argc > 2)
        resume(argv[2]);
    else if (!strcmp(m, "seroma"))
        seroma();
    else if (!strcmp(m, "curvature"))
        curvature();
    else if (!strcmp(m, "tgf"))
        tgf();
    else if (!strcmp(m, "ellipsoid"))
        ellipsoid();
    else if (!strcmp(m, "mechanisms"))
        mechanisms();
    else {
        fprintf(stderr, "usage: %s sphere|halfspace|resolution|seroma|curvature|tgf|ellipsoid|resume PLUGIN_SO\n", argv[0]);
        return 2;
    }
    printf("levelset %s: %d failure(s)\n", m, check_failures);
    return check_failures ? 1 : 0;
}
