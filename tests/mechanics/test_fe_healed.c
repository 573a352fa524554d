/* test_fe_healed.c - the healed-breast mechanics against analytic solutions
 * (each case prints its error): a free cube with isotropic growth is
 * stress-free with the exact edge length; a pressurised spherical cavity
 * (the seroma's volume constraint) against Lame's thick sphere; a
 * contracting spherical inclusion against Eshelby's solution; an element
 * born in a deformed state carries no force. Then the plugin: the healed
 * breast keeps a dent, larger with contraction. Run as: test_fe_healed <case>. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cavity.h"
#include "fe_plugin.h"
#include "fe_testutil.h"

static const double MU = 1e3, NU = 0.3; /* Pa */

static double lambda_of(double mu, double nu)
{
    return 2 * mu * nu / (1 - 2 * nu);
}

/* Scales element e's reference shape by theta about its centroid. */
static void scale_natural(fe_model *M, size_t e, double theta)
{
    double X[4][3], c[3] = {0, 0, 0};
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++) {
            X[a][d] = M->mesh->X[3 * (size_t)M->mesh->tet[4 * e + a] + d];
            c[d] += 0.25 * X[a][d];
        }
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++)
            X[a][d] = c[d] + theta * (X[a][d] - c[d]);
    CHECK(fe_model_set_natural(M, e, X, M->mass[e]) == 0, "set_natural of element %zu", e);
}

static size_t node_at(const fe_mesh *m, double x, double y, double z)
{
    size_t best = 0;
    double bd = 1e300;
    for (size_t a = 0; a < m->nn; a++) {
        double d = hypot(hypot(m->X[3 * a] - x, m->X[3 * a + 1] - y), m->X[3 * a + 2] - z);
        if (d < bd)
            bd = d, best = a;
    }
    return best;
}

/* A free cube whose every element grows (or shrinks) by theta: the exact
 * solution is u = (theta - 1)(X - c), stress-free. Rigid motions are
 * removed by 6 constraints the exact solution satisfies. */
static int test_growth_cube(void)
{
    const int n[3] = {4, 4, 4};
    const double thetas[] = {1.1, 0.85};
    for (int q = 0; q < 2; q++) {
        fe_mesh *m = fe_test_box(n, 10.0, FE_FAT);
        fe_model_opts o = fe_test_opts(FE_NEOHOOKEAN, MU, lambda_of(MU, NU), 1000);
        bct_error err = {0};
        fe_model *M = fe_model_create(m, &o, &err);
        double th = thetas[q], L = 0.04, c = 0.02;
        for (size_t e = 0; e < m->ne; e++)
            scale_natural(M, e, th);
        size_t n0 = node_at(m, c, c, c), nx = node_at(m, L, c, c), ny = node_at(m, c, L, c);
        for (int d = 0; d < 3; d++)
            fe_model_fix(M, n0, d, 0);
        fe_model_fix(M, nx, 1, 0), fe_model_fix(M, nx, 2, 0), fe_model_fix(M, ny, 2, 0);
        CHECK(fe_model_solve(M, 1, 1, &err) == 0, "growth cube solve: %s", err.msg);
        size_t a0 = node_at(m, 0, c, c), a1 = node_at(m, L, c, c);
        double edge = (m->X[3 * a1] + M->u[3 * a1]) - (m->X[3 * a0] + M->u[3 * a0]);
        double smax = 0, s[3][3], eps[3][3];
        for (size_t e = 0; e < m->ne; e++) {
            fe_model_stress_strain(M, e, s, eps);
            for (int i = 0; i < 9; i++)
                smax = fmax(smax, fabs(s[i / 3][i % 3]));
        }
        printf("growth_cube: theta %.2f: edge %.12f mm (exact %.12f), error %.2e; max |stress| %.2e Pa\n", th,
               1e3 * edge, 1e3 * th * L, fabs(edge - th * L) / (th * L), smax);
        CHECK(fabs(edge - th * L) < 1e-9 * L, "edge %g vs %g", edge, th * L);
        CHECK(smax < 1e-6 * MU, "a freely grown cube is stressed: %g Pa", smax);
        fe_model_destroy(M);
        fe_mesh_destroy(m);
    }
    return 0;
}

/* A block of 1 mm voxels with a sphere of radius a_mm at its centre; the
 * outer faces fixed. Returns the model; *a_eff = radius of the sphere of
 * the selected elements' volume, *R_eq that of the block's volume. */
typedef struct sphere_block {
    fe_mesh *m;
    fe_model *M;
    uint8_t *in;
    double c, a_eff, R_eq;
} sphere_block;

static void sphere_block_make(sphere_block *b, int n, double a_mm, int law)
{
    const int dims[3] = {n, n, n};
    b->m = fe_test_box(dims, 1.0, FE_FAT);
    fe_model_opts o = fe_test_opts(law, MU, lambda_of(MU, NU), 1000);
    o.max_newton = 60;
    bct_error err = {0};
    b->M = fe_model_create(b->m, &o, &err);
    b->in = calloc(b->m->ne, 1);
    b->c = 0.5e-3 * n;
    double v = 0, L = 1e-3 * n;
    for (size_t e = 0; e < b->m->ne; e++) {
        double x[3];
        fe_mesh_centroid(b->m, e, x);
        if (hypot(hypot(x[0] - b->c, x[1] - b->c), x[2] - b->c) < 1e-3 * a_mm)
            b->in[e] = 1, v += b->M->Vref[e];
    }
    b->a_eff = cbrt(3 * v / (4 * M_PI));
    b->R_eq = cbrt(3 * L * L * L / (4 * M_PI));
    for (size_t a = 0; a < b->m->nn; a++)
        for (int d = 0; d < 3; d++)
            if (b->m->X[3 * a + d] < 1e-9 || b->m->X[3 * a + d] > L - 1e-9)
                for (int k = 0; k < 3; k++)
                    fe_model_fix(b->M, a, k, 0);
}

static void sphere_block_free(sphere_block *b)
{
    fe_model_destroy(b->M);
    fe_mesh_destroy(b->m);
    free(b->in);
}

/* Mean over nodes with r in [r1, r2] of the radial displacement divided by
 * the analytic u(r) = A r + B / r^2. */
static double radial_ratio(const sphere_block *b, double r1, double r2, double A, double B)
{
    double s = 0;
    int k = 0;
    for (size_t a = 0; a < b->m->nn; a++) {
        double d[3], r;
        for (int q = 0; q < 3; q++)
            d[q] = b->m->X[3 * a + q] - b->c;
        r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (r < r1 || r > r2)
            continue;
        double ur = (b->M->u[3 * a] * d[0] + b->M->u[3 * a + 1] * d[1] + b->M->u[3 * a + 2] * d[2]) / r;
        s += ur / (A * r + B / (r * r)), k++;
    }
    return k ? s / k : NAN;
}

/* The seroma's constraint: fluid elements in a spherical cavity held at
 * 1.001 times its volume. Lame's thick sphere (outer radius R fixed): u =
 * A r + B/r^2, A = -B/R^3, and sigma_rr(a) = -p gives B = p / ((3 lambda +
 * 2 mu)/R^3 + 4 mu/a^3), with p the multiplier the solve found. Also the
 * pressure itself against the one that makes the volume change. */
static int test_lame(void)
{
    sphere_block b;
    sphere_block_make(&b, 24, 4.0, FE_LINEAR);
    double v0 = 0;
    for (size_t e = 0; e < b.m->ne; e++)
        if (b.in[e]) {
            b.M->fluid[e] = 1, b.M->own[e] = 1, b.M->mu_e[e] = 1e-4 * MU, b.M->lam_e[e] = 0;
            v0 += b.M->Vref[e];
        }
    b.M->v_target = 1.001 * v0;
    bct_error err = {0};
    CHECK(fe_model_solve(b.M, 1, 1, &err) == 0, "lame solve: %s", err.msg);
    double p = b.M->p, a = b.a_eff, R = b.R_eq, lam = lambda_of(MU, NU);
    double B = p / ((3 * lam + 2 * MU) / (R * R * R) + 4 * MU / (a * a * a)), A = -B / (R * R * R);
    /* Lame's volume change for that p: dV = 4 pi a^2 u(a) */
    double u_a = A * a + B / (a * a), dv_an = 4 * M_PI * a * a * u_a;
    double ratio = radial_ratio(&b, 1.8 * a, 2.2 * a, A, B);
    printf("lame: a = %.3f mm, R = %.2f mm, p = %.4f Pa; volume held %.3e (target 1e-3); u(2a) FE / Lame = %.4f; "
           "dV(p) Lame / imposed = %.4f\n",
           1e3 * a, 1e3 * R, p, fe_model_fluid_volume(b.M) / v0 - 1, ratio, dv_an / (0.001 * v0));
    CHECK(fabs(fe_model_fluid_volume(b.M) / v0 - 1.001) < 1e-6, "the volume constraint does not hold");
    CHECK(p > 0, "an expanded seroma must push: p = %g", p);
    CHECK(fabs(ratio - 1) < 0.08, "u(2a) off Lame's by %.1f%%", 100 * (ratio - 1));
    CHECK(fabs(dv_an / (0.001 * v0) - 1) < 0.15, "p vs volume change off by %.1f%%", 100 * (dv_an / (0.001 * v0) - 1));
    sphere_block_free(&b);
    return 0;
}

/* A spherical inclusion contracting by theta = 1 - 1e-3 (eigenstrain e* =
 * -1e-3) in a block of the same material fixed at R: inside u = C r,
 * outside u = A r + B/r^2 with B = 3K e* a^3 / (3K + 4 mu), A = -B/R^3,
 * C = B (1/a^3 - 1/R^3), 3K = 3 lambda + 2 mu (Eshelby: C = e* (1+nu)/
 * (3(1-nu)) for R -> infinity). */
static int test_eshelby(void)
{
    sphere_block b;
    sphere_block_make(&b, 24, 4.0, FE_LINEAR);
    const double es = -1e-3;
    for (size_t e = 0; e < b.m->ne; e++)
        if (b.in[e])
            scale_natural(b.M, e, 1 + es);
    bct_error err = {0};
    CHECK(fe_model_solve(b.M, 1, 1, &err) == 0, "eshelby solve: %s", err.msg);
    double a = b.a_eff, R = b.R_eq, K3 = 3 * lambda_of(MU, NU) + 2 * MU;
    double B = K3 * es * a * a * a / (K3 + 4 * MU), A = -B / (R * R * R), C = B * (1 / (a * a * a) - 1 / (R * R * R));
    double out = radial_ratio(&b, 1.8 * a, 2.2 * a, A, B);
    double in = radial_ratio(&b, 0.3 * a, 0.7 * a, C, 0);
    double inf = es * (1 + NU) / (3 * (1 - NU));
    printf("eshelby: a = %.3f mm, R = %.2f mm; inside strain analytic %.4e (infinite medium %.4e); FE / analytic "
           "inside %.4f, at 2a %.4f\n",
           1e3 * a, 1e3 * R, C, inf, in, out);
    CHECK(fabs(in - 1) < 0.08, "inclusion strain off Eshelby's by %.1f%%", 100 * (in - 1));
    CHECK(fabs(out - 1) < 0.10, "matrix displacement off Eshelby's by %.1f%%", 100 * (out - 1));
    sphere_block_free(&b);
    return 0;
}

/* A cavity under gravity deforms; its elements, born in that deformed
 * state, carry no force at birth; born in the reference (the old rule)
 * they do. */
static int test_birth_force(void)
{
    sphere_block b;
    sphere_block_make(&b, 16, 4.0, FE_NEOHOOKEAN);
    b.M->o.gravity[2] = -9.81;
    for (size_t e = 0; e < b.m->ne; e++)
        b.M->active[e] = !b.in[e];
    bct_error err = {0};
    CHECK(fe_model_solve(b.M, 2, 1, &err) == 0, "cavity solve: %s", err.msg);
    double fmax_born = 0, fmax_ref = 0, umax = 0, f[12], ue[12];
    for (size_t e = 0; e < b.m->ne; e++)
        if (b.in[e])
            b.M->active[e] = 1, b.M->born[e] = 1;
    fe_model_give_birth(b.M);
    for (size_t e = 0; e < b.m->ne; e++) {
        if (!b.in[e])
            continue;
        for (int a = 0; a < 4; a++)
            for (int d = 0; d < 3; d++) {
                double u = b.M->u[3 * (size_t)b.m->tet[4 * e + a] + d];
                ue[3 * a + d] = u - b.M->off[12 * e + 3 * a + d];
                umax = fmax(umax, fabs(u));
            }
        fe_tet_force(FE_NEOHOOKEAN, MU, lambda_of(MU, NU), (const double(*)[3])(b.M->dN + 12 * e), b.M->V0[e], ue,
                     f, NULL, NULL);
        for (int i = 0; i < 12; i++)
            fmax_born = fmax(fmax_born, fabs(f[i]));
        double X[4][3], dN[4][3];
        for (int a = 0; a < 4; a++)
            for (int d = 0; d < 3; d++)
                X[a][d] = b.m->X[3 * (size_t)b.m->tet[4 * e + a] + d], ue[3 * a + d] += b.M->off[12 * e + 3 * a + d];
        double V = fe_tet_geometry(X, dN);
        fe_tet_force(FE_NEOHOOKEAN, MU, lambda_of(MU, NU), (const double(*)[3])dN, V, ue, f, NULL, NULL);
        for (int i = 0; i < 12; i++)
            fmax_ref = fmax(fmax_ref, fabs(f[i]));
    }
    printf("birth_force: cavity wall moved up to %.3f mm; largest nodal force of an element at birth: born deformed "
           "%.2e N, born in the reference %.2e N\n",
           1e3 * umax, fmax_born, fmax_ref);
    CHECK(umax > 1e-5, "the cavity did not deform");
    CHECK(fmax_born < 1e-12 * fmax(fmax_ref, 1e-300) + 1e-15, "an element born deformed carries %g N", fmax_born);
    CHECK(fmax_ref > 1e-9, "born in the reference it should carry force (%g N)", fmax_ref);
    sphere_block_free(&b);
    return 0;
}

/* ---- the plugin: a cavity that heals in steps on the phantom ---------- */

/* Heals a cavity of radius r0 (mm) in 5 steps of 8 days down to r0/5, then
 * closed; returns the outcome of the last step. */
static bct_outcome heal_from(double r0, const char *const *kv, size_t n, const bct_domain *d)
{
    bct_params *p = bct_params_create("test.conf", "mechanics", kv, n);
    void *self = NULL;
    bct_error err = {0};
    bct_outcome res;
    memset(&res, 0, sizeof res);
    CHECK(fe_plugin_create(FE_NEOHOOKEAN, d, p, &self, &err) == 0, "create: %s", err.msg);
    bct_params_destroy(p);
    if (!self)
        return res;
    for (int s = 0; s < 6; s++) {
        bct_cavity c;
        CHECK(fe_lattice_sphere(d, NULL, r0 * (5 - s) / 5, &c) == 0, "cavity");
        bct_inputs in = {.step = 8 * s, .t_days = 8.0 * s, .dt_days = 1, .cavity = &c};
        bct_outputs out;
        memset(&out, 0, sizeof out);
        CHECK(fe_plugin_step(self, &in, &out, &err) == 0, "step %d: %s", s, err.msg);
        if (out.grid.outcome)
            res = *out.grid.outcome;
        free(c.i);
    }
    fe_plugin_destroy(self);
    return res;
}

static bct_outcome heal(const char *const *kv, size_t n, const bct_domain *d)
{
    return heal_from(20, kv, n, d);
}

static void print_outcome(const char *what, const bct_outcome *o)
{
    printf("healed: %-28s dent %.3f mm, area > 2 mm %.2f cm^2, mean %+.3f mm, volume deficit %.2f cm^3, nipple "
           "(%+.2f, %+.2f, %+.2f) mm, BRA %.2f mm, pBRA %.4f, pUNR %.4f\n",
           what, o->values[BCT_OUT_DENT_DEPTH], o->values[BCT_OUT_DENT_AREA], o->values[BCT_OUT_SKIN_MEAN],
           o->values[BCT_OUT_VOLUME_DEFICIT], o->values[BCT_OUT_NIPPLE_DX], o->values[BCT_OUT_NIPPLE_DY],
           o->values[BCT_OUT_NIPPLE_DZ], o->values[BCT_OUT_BRA], o->values[BCT_OUT_PBRA], o->values[BCT_OUT_PUNR]);
}

static int test_healed(void)
{
    bct_domain d = fe_test_domain();
    static const char *const legacy[] = {"voxel_mm=8", "birth=reference", "scar=no", "contraction=0"};
    static const char *const born[] = {"voxel_mm=8", "contraction=0"};
    static const char *const contracted[] = {"voxel_mm=8", "contraction=0.15"};
    bct_outcome o0 = heal(legacy, 4, &d), o1 = heal(born, 2, &d), o2 = heal(contracted, 2, &d);
    print_outcome("birth in the reference:", &o0);
    print_outcome("born deformed:", &o1);
    print_outcome("born deformed, contraction:", &o2);
    /* The old rule returns the pre-op breast: the mesh's own noise. */
    CHECK(o0.values[BCT_OUT_DENT_DEPTH] < 0.05, "birth in the reference left a %g mm dent", o0.values[BCT_OUT_DENT_DEPTH]);
    CHECK(o1.values[BCT_OUT_DENT_DEPTH] > 10 * fmax(o0.values[BCT_OUT_DENT_DEPTH], 0.01),
          "tissue born deformed leaves no deformity (%g mm)", o1.values[BCT_OUT_DENT_DEPTH]);
    CHECK(o2.values[BCT_OUT_DENT_DEPTH] > o1.values[BCT_OUT_DENT_DEPTH], "contraction did not deepen the dent");
    CHECK(o2.values[BCT_OUT_VOLUME_DEFICIT] > o1.values[BCT_OUT_VOLUME_DEFICIT], "contraction did not add deficit");
    CHECK(o0.n_skin > 100, "skin nodes %d", o0.n_skin);
    bct_outcome small = heal_from(12, contracted, 2, &d);
    print_outcome("12 mm cavity, contraction:", &small);
    CHECK(small.values[BCT_OUT_DENT_DEPTH] < o2.values[BCT_OUT_DENT_DEPTH], "a smaller cavity left a deeper dent");
    CHECK(small.values[BCT_OUT_VOLUME_DEFICIT] < o2.values[BCT_OUT_VOLUME_DEFICIT], "a smaller cavity left more deficit");
    return 0;
}

/* Active-layer sites (tissue sites next to an empty wound site) that read
 * E = 0 at step 0: the element rule against the nodal one (issue: 20% at
 * 5 mm voxels). */
static int test_sampling(void)
{
    bct_domain d = bct_domain_cube(60, 0.5, 20);
    d.dt_days = 0.5, d.seed = 1, d.run_id = "test";
    static const char *const rules[2][2] = {{"strain_sampling=element", "outcome=no"},
                                            {"strain_sampling=nodal", "outcome=no"}};
    double zero[2] = {0, 0};
    bct_cavity c;
    CHECK(fe_lattice_sphere(&d, NULL, 20, &c) == 0, "cavity");
    bct_hcp h;
    bct_hcp_init(&h, d.nx, d.ny, d.nz, d.site_radius_mm, d.origin_mm);
    uint8_t *empty = calloc(h.n, 1);
    for (int32_t q = 0; q < c.n; q++)
        empty[bct_hcp_index(&h, c.i[q], c.j[q], c.k[q])] = 1;
    for (int r = 0; r < 2; r++) {
        bct_params *p = bct_params_create("test.conf", "mechanics", rules[r], 2);
        void *self = NULL;
        bct_error err = {0};
        CHECK(fe_plugin_create(FE_NEOHOOKEAN, &d, p, &self, &err) == 0, "create: %s", err.msg);
        bct_params_destroy(p);
        bct_inputs in = {.step = 0, .cavity = &c};
        bct_outputs out;
        memset(&out, 0, sizeof out);
        CHECK(fe_plugin_step(self, &in, &out, &err) == 0, "step: %s", err.msg);
        size_t layer = 0, nz = 0, nb[BCT_HCP_NB];
        for (size_t s = 0; s < h.n; s++) {
            int i, j, k, edge = 0;
            if (empty[s])
                continue;
            bct_hcp_ijk(&h, s, &i, &j, &k);
            int m = bct_hcp_neighbors(&h, i, j, k, nb);
            for (int q = 0; q < m; q++)
                edge |= empty[nb[q]];
            if (edge)
                layer++, nz += out.grid.values[s] == 0;
        }
        zero[r] = layer ? (double)nz / layer : 1;
        printf("sampling: %s: %zu of %zu active-layer sites read E = 0 (%.1f%%)\n", rules[r][0], nz, layer, 100 * zero[r]);
        fe_plugin_destroy(self);
    }
    CHECK(zero[1] == 0, "nodal sampling leaves %.1f%% of the active layer at E = 0", 100 * zero[1]);
    CHECK(zero[0] > 0.05, "the element rule was expected to miss part of the layer (%.1f%%)", 100 * zero[0]);
    free(empty), free(c.i);
    return 0;
}

int main(int argc, char **argv)
{
    static const fe_test_case cases[] = {{"growth_cube", test_growth_cube}, {"lame", test_lame},
                                         {"eshelby", test_eshelby},         {"birth_force", test_birth_force},
                                         {"healed", test_healed},           {"sampling", test_sampling}};
    return fe_test_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
