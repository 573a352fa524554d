/* bench_fe.c - figures for the FE mechanics plugins: DOFs, Newton iterations
 * per load step, assembly / factorisation / solve times for the default
 * phantom and a finer one, CHOLMOD against UMFPACK on the same tangent, the
 * re-solve after one healing step, and what the nonlinearity changes
 * (linear-elastic vs neohookean). Prints; never fails on time.
 * Usage: bench_fe [fine_voxel_mm (3.6)] [default_voxel_mm (5)]
 *        bench_fe resolve [voxel_mm (3.6)]: the gravity solve and the
 *        re-solve only (a few minutes less).
 *        bench_fe limits | gravity V [auto|direct|mg] [key=value] |
 *        agree V | scale [mg|direct] | why V | block V [direct|mg] [file] |
 *        labels V FILE (the phantom as an HDF5 label file):
 *        mechanics at scale (fe_scale.c).
 *        bench_fe coupled INI RECORD.h5 [section.key=value ...]: the
 *        mechanics of a coupled run replayed from its record (fe_coupled.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cavity.h"
#include "fe_plugin.h"
#include "fe_coupled.h"
#include "fe_scale.h"

/* The healing side's default domain: 60^3 sites of radius 0.5 mm, wound
 * sphere of 20 mm at the box centre. */
static bct_domain domain(void)
{
    bct_domain d = bct_domain_cube(60, 0.5, 20);
    d.run_id = "bench";
    return d;
}

/* Empty sites within radius of the wound centre; caller frees c->i. */
static void cavity(const bct_domain *d, double radius, bct_cavity *c)
{
    if (fe_lattice_sphere(d, NULL, radius, c))
        fprintf(stderr, "bench_fe: out of memory\n");
}

/* The plugin at voxel mm with linear_solver = solver and up to 4 more
 * key=value pairs (NULL-terminated). */
static fe_plugin_state *make_kv(int law, const char *voxel, const char *solver, const char *const *more)
{
    char v[64], s[64];
    snprintf(v, sizeof v, "voxel_mm=%s", voxel);
    snprintf(s, sizeof s, "linear_solver=%s", solver);
    const char *kv[6] = {v, s};
    int n = 2;
    while (more && more[n - 2] && n < 6)
        kv[n] = more[n - 2], n++;
    bct_params *p = bct_params_create("bench", "mechanics", kv, n);
    static bct_domain d; /* the plugin keeps a pointer to it (it was a local: garbage seroma settings) */
    d = domain();
    bct_error err = {0};
    void *self = NULL;
    if (fe_plugin_create(law, &d, p, &self, &err))
        fprintf(stderr, "bench_fe: %s\n", err.msg);
    bct_params_destroy(p);
    return self;
}

/* The plugin as it always was here: the direct solver. */
static fe_plugin_state *make(int law, const char *voxel, const char *solver)
{
    const char *const more[] = {"solver=direct", NULL};
    return make_kv(law, voxel, solver, more);
}

/* Figures of one solve: the sparse statistics accumulate over the run, so
 * *prev (the statistics after the previous solve) is subtracted. */
static void report(const char *what, const fe_plugin_state *st, double wall, fe_sparse_stats *prev)
{
    const fe_model *M = st->M;
    const fe_sparse_stats *ss = fe_sparse_get_stats(M->K);
    printf("  %-28s %7.2f s  Newton iterations per load step:", what, wall);
    for (int s = 0; s < M->log.load_steps && s < FE_MAX_LOG; s++)
        printf(" %d", M->log.iters[s]);
    printf("\n  %-28s assembly %.2f s, factorisations %d (%.2f s), solves %.2f s, CG solves %d (%d iterations), "
           "near-block updates %d (%.2f s), CHOLMOD->UMFPACK fallbacks %d\n",
           "", M->log.t_assemble, ss->factorisations - prev->factorisations, ss->t_factor - prev->t_factor,
           ss->t_solve - prev->t_solve, ss->pcg_solves - prev->pcg_solves, ss->pcg_iters - prev->pcg_iters,
           ss->near_updates - prev->near_updates, ss->t_near - prev->t_near,
           ss->cholmod_fallbacks - prev->cholmod_fallbacks);
    *prev = *ss;
}

static int step(fe_plugin_state *st, int n, const bct_cavity *cav, bct_outputs *out)
{
    bct_inputs in;
    memset(&in, 0, sizeof in);
    memset(out, 0, sizeof *out);
    in.step = n, in.cavity = cav;
    bct_error err = {0};
    if (fe_plugin_step(st, &in, out, &err)) {
        fprintf(stderr, "bench_fe: step %d: %s\n", n, err.msg);
        return -1;
    }
    return 0;
}

/* The re-solve against a gravity solve from zero of the healed mesh: the
 * largest nodal displacement difference. */
static void compare_fresh(const fe_plugin_state *re, const char *voxel, const bct_cavity *cav)
{
    fe_plugin_state *st = make(FE_NEOHOOKEAN, voxel, "cholmod");
    bct_outputs out;
    if (!st || step(st, 0, cav, &out))
        return;
    double dmax = 0, umax = 0;
    for (size_t i = 0; i < 3 * st->mesh->nn; i++)
        if (st->M->node_on[i / 3])
            dmax = fmax(dmax, fabs(st->M->u[i] - re->M->u[i])), umax = fmax(umax, fabs(st->M->u[i]));
    const fe_sparse_stats *ss = fe_sparse_get_stats(st->M->K);
    printf("  re-solve vs gravity solve from zero of the healed mesh (%.2f s; %d factorisations, %.2f s; %d CG "
           "iterations; L %.3g entries, %.3g flops; near block %zu): largest nodal displacement difference %.2g mm "
           "(largest displacement %.2f mm)\n", st->t_last_solve, ss->factorisations, ss->t_factor, ss->pcg_iters,
           ss->lnz, ss->flops, ss->m_near, 1e3 * dmax, 1e3 * umax);
    fe_plugin_destroy(st);
}

/* Gravity solve from zero with the healing side's wound cavity (20 mm, as
 * the coupled run sends it at step 0), then one healing step later (19 mm:
 * about one layer of sites refilled); fresh: also the healed mesh solved
 * from zero, for comparison. */
static void coupled(const char *voxel, int fresh)
{
    fe_plugin_state *st = make(FE_NEOHOOKEAN, voxel, "cholmod");
    if (!st)
        return;
    const fe_sparse_stats *ss = fe_sparse_get_stats(st->M->K);
    printf("neohookean, voxel %s mm: %zu nodes, %zu tetrahedra, %zu DOFs, %zu stored tangent entries\n", voxel,
           st->mesh->nn, st->mesh->ne, 3 * st->mesh->nn, ss->nnz);
    bct_domain d = domain();
    bct_cavity c20, c19;
    cavity(&d, 20, &c20);
    cavity(&d, 19, &c19);
    bct_outputs out;
    fe_sparse_stats prev;
    memset(&prev, 0, sizeof prev);
    if (step(st, 0, &c20, &out) == 0) {
        printf("  CHOLMOD analysis (%.2f s): L has %.3g entries, %.3g flops per factorisation; near block (nodes of "
               "removed elements, ordered last) %zu unknowns\n", ss->t_analyse, ss->lnz, ss->flops, ss->m_near);
        report("gravity solve (from zero)", st, st->t_last_solve, &prev);
        double u[3];
        fe_plugin_nipple(st, u);
        printf("  nipple displacement (%.2f, %.2f, %.2f) mm, max E %.1f J/m^3\n", 1e3 * u[0], 1e3 * u[1], 1e3 * u[2],
               out.metric);
    }
    if (step(st, 1, &c19, &out) == 0) {
        report("re-solve: one healing step", st, st->t_last_solve, &prev);
        if (fresh)
            compare_fresh(st, voxel, &c19);
    }
    free(c20.i), free(c19.i);
    fe_plugin_destroy(st);
}

/* One factorisation and solve of the same (linear, first) tangent. */
static void solvers(const char *voxel)
{
    static const char *const names[] = {"cholmod", "umfpack"};
    printf("one tangent, voxel %s mm:\n", voxel);
    for (int q = 0; q < 2; q++) {
        fe_plugin_state *st = make(FE_LINEAR, voxel, names[q]);
        bct_outputs out;
        if (!st || step(st, 0, NULL, &out))
            continue;
        const fe_sparse_stats *ss = fe_sparse_get_stats(st->M->K);
        printf("  %-8s analyse %.2f s, factorise %.2f s, solve %.3f s (%zu DOFs)\n", names[q], ss->t_analyse,
               ss->t_factor, ss->t_solve, 3 * st->mesh->nn);
        fe_plugin_destroy(st);
    }
}

/* What the nonlinearity changes: nipple displacement, and the normalised E
 * within 6 mm of the wound cavity's wall. */
static void laws(const char *voxel)
{
    bct_domain d = domain();
    bct_cavity c20;
    cavity(&d, 20, &c20);
    fe_plugin_state *st[2] = {make(FE_NEOHOOKEAN, voxel, "cholmod"), make(FE_LINEAR, voxel, "cholmod")};
    double u[2][3], num = 0, den = 0, emax[2];
    float *v[2];
    bct_outputs out[2];
    for (int q = 0; q < 2; q++) {
        if (!st[q] || step(st[q], 0, &c20, &out[q]))
            return;
        fe_plugin_nipple(st[q], u[q]);
        v[q] = out[q].grid.values, emax[q] = out[q].grid.max_value;
    }
    const bct_hcp *h = &st[0]->map.hcp;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                double x[3], r2 = 0;
                bct_hcp_position(h, i, j, k, x);
                for (int a = 0; a < 3; a++)
                    r2 += (x[a] - d.wound_center_mm[a]) * (x[a] - d.wound_center_mm[a]);
                if (r2 < 400 || r2 > 26 * 26)
                    continue;
                size_t s = bct_hcp_index(h, i, j, k);
                double a = v[0][s] * emax[0], b = v[1][s] * emax[1];
                num += (a - b) * (a - b), den += a * a;
            }
    printf("linear-elastic vs neohookean, voxel %s mm, wound cavity 20 mm:\n", voxel);
    printf("  nipple displacement: neohookean (%.2f, %.2f, %.2f) mm, linear (%.2f, %.2f, %.2f) mm, difference %.2f mm\n",
           1e3 * u[0][0], 1e3 * u[0][1], 1e3 * u[0][2], 1e3 * u[1][0], 1e3 * u[1][1], 1e3 * u[1][2],
           1e3 * hypot(hypot(u[0][0] - u[1][0], u[0][1] - u[1][1]), u[0][2] - u[1][2]));
    printf("  strain energy within 6 mm of the cavity wall: relative L2 difference %.3f; max E %.1f vs %.1f J/m^3\n",
           sqrt(num / den), emax[0], emax[1]);
    free(c20.i);
    fe_plugin_destroy(st[0]), fe_plugin_destroy(st[1]);
}

/* The phantom against the same phantom with skin as soft as fat: Newton
 * iterations, fill and time (why the phantom costs more than a block). */
static void why(const char *voxel)
{
    fe_scale_limits();
    fe_scale_gravity(voxel, "direct", NULL, NULL);
    fe_scale_gravity(voxel, "direct", "mu_skin_kPa=1", NULL);
    fe_scale_gravity(voxel, "mg", NULL, NULL);
    fe_scale_gravity(voxel, "mg", "mu_skin_kPa=1", NULL);
}

/* bench_fe's modes for mechanics at scale; 1 when argv named none. */
static int scale_modes(int argc, char **argv)
{
    static const char *const sizes[] = {"3.6", "2.5", "1.8"};
    const char *v = argc > 2 ? argv[2] : "3.6";
    if (!strcmp(argv[1], "limits"))
        fe_scale_limits();
    else if (!strcmp(argv[1], "gravity")) {
        fe_scale_limits();
        double t = fe_scale_gravity(v, argc > 3 ? argv[3] : "auto", argc > 4 ? argv[4] : NULL, NULL);
        printf("  goals: 128k DOF gravity solve <= 10 s, 1M DOF <= 60 s; this one %.2f s\n", t);
    } else if (!strcmp(argv[1], "agree"))
        fe_scale_agree(v);
    else if (!strcmp(argv[1], "scale"))
        fe_scale_sizes(argv[0], 3, sizes, argc > 2 ? argv[2] : "mg");
    else if (!strcmp(argv[1], "why"))
        why(v);
    else if (!strcmp(argv[1], "labels") && argc > 3)
        fe_scale_write_labels(v, argv[3]);
    else if (!strcmp(argv[1], "block")) {
        fe_scale_limits();
        fe_scale_block(v, argc > 3 ? argv[3] : "direct", argc > 4 ? argv[4] : NULL);
    }
    else
        return 1;
    return 0;
}

int main(int argc, char **argv)
{
    setvbuf(stdout, NULL, _IOLBF, 0); /* figures appear as they are measured */
    if (argc > 1 && scale_modes(argc, argv) == 0)
        return 0;
    if (argc > 3 && !strcmp(argv[1], "coupled"))
        return fe_coupled_replay(argv[2], argv[3], (const char *const *)argv + 4, argc - 4);
    if (argc > 1 && !strcmp(argv[1], "resolve")) {
        coupled(argc > 2 ? argv[2] : "3.6", 1);
        return 0;
    }
    if (argc > 1 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
        printf("usage: bench_fe [fine_voxel_mm (3.6)] [default_voxel_mm (5)]\n"
               "       bench_fe resolve [voxel_mm (3.6)]   gravity solve and one healing re-solve only\n"
               "       bench_fe coupled INI RECORD.h5 [section.key=value ...]\n"
               "                the mechanics of a coupled run (bct run --in-process INI wrote RECORD.h5)\n"
               "                replayed from the record's cavities: per mechanics step wall (s), Newton and\n"
               "                CG iterations, multigrid setups, assembly and line search (s), cavity volume\n"
               "                (mm^3) against the record's\n"
               "       bench_fe limits | gravity | agree | scale | why | block | labels: mechanics at scale\n");
        return 0;
    }
    const char *fine = argc > 1 ? argv[1] : "3.6", *def = argc > 2 ? argv[2] : "5";
    coupled(def, 0);
    laws(def);
    solvers(def);
    coupled(fine, 0);
    solvers(fine);
    return 0;
}
