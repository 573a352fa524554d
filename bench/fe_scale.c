/* fe_scale.c - bench_fe's figures for mechanics at scale: the machine's
 * limits measured in the same run (DGEMM through OpenBLAS, a STREAM triad),
 * the gravity solve of the phantom with each linear solver and where its
 * time goes against those limits, the homogeneous block against the
 * phantom (why the phantom costs more), and the scaling in DOF of the
 * multigrid path (each size in a process of its own, so that its peak
 * memory is its own). Prints; never fails on time. */
#include "fe_scale.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cavity.h"
#include "fe_mg.h"
#include "fe_plugin.h"

void dgemm_(const char *ta, const char *tb, const int *m, const int *n, const int *k, const double *alpha,
            const double *a, const int *lda, const double *b, const int *ldb, const double *beta, double *c,
            const int *ldc);

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Peak resident memory of this process, MB. */
static double peak_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss / 1024.0;
}

static double g_gflops, g_gbs; /* the limits, once measured */

/* DGEMM n = 2000 (1.6e10 flops), best of 3: the flop rate CHOLMOD's
 * supernodes can reach at most. */
static double measure_dgemm(void)
{
    int n = 2000;
    double one = 1, zero = 0, best = 1e300;
    double *a = malloc(sizeof(double) * n * n), *b = malloc(sizeof(double) * n * n), *c = malloc(sizeof(double) * n * n);
    if (!a || !b || !c)
        return free(a), free(b), free(c), 0;
    for (long i = 0; i < (long)n * n; i++)
        a[i] = 1.0 / (1 + i % 13), b[i] = 1.0 / (1 + i % 7), c[i] = 0;
    for (int rep = 0; rep < 3; rep++) {
        double t = now();
        dgemm_("N", "N", &n, &n, &n, &one, a, &n, b, &n, &zero, c, &n);
        best = fmin(best, now() - t);
    }
    free(a), free(b), free(c);
    return 2.0 * n * n * (double)n / best / 1e9;
}

/* STREAM triad a = b + s c on 3 x 160 MB, both cores, best of 5: 24 bytes
 * per element (STREAM's count, without write-allocate). */
static double measure_triad(void)
{
    long n = 20000000;
    double *a = malloc(sizeof(double) * n), *b = malloc(sizeof(double) * n), *c = malloc(sizeof(double) * n), best = 1e300;
    if (!a || !b || !c)
        return free(a), free(b), free(c), 0;
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; i++)
        a[i] = 0, b[i] = 1, c[i] = 2;
    for (int rep = 0; rep < 5; rep++) {
        double t = now();
#pragma omp parallel for schedule(static)
        for (long i = 0; i < n; i++)
            a[i] = b[i] + 3.0 * c[i];
        best = fmin(best, now() - t);
    }
    double r = a[n / 2];
    free(a), free(b), free(c);
    return r > 0 ? 24.0 * n / best / 1e9 : 0;
}

/* Measured in a child process, so that the 480 MB of the triad do not
 * count in the peak memory printed for the solves. */
void fe_scale_limits(void)
{
    int fd[2];
    double v[2] = {0, 0};
    if (pipe(fd) == 0) {
        fflush(stdout);
        pid_t pid = fork();
        if (pid == 0) {
            v[0] = measure_dgemm(), v[1] = measure_triad();
            _exit(write(fd[1], v, sizeof v) == sizeof v ? 0 : 1);
        }
        if (pid > 0 && read(fd[0], v, sizeof v) != sizeof v)
            v[0] = v[1] = 0;
        if (pid > 0)
            waitpid(pid, NULL, 0);
        close(fd[0]), close(fd[1]);
    }
    g_gflops = v[0], g_gbs = v[1];
    printf("machine limits (this run): DGEMM %.1f GFLOP/s (OpenBLAS, n = 2000), STREAM triad %.1f GB/s\n", g_gflops,
           g_gbs);
}

/* The plugin: phantom at voxel mm, solver kind, no outcome (one gravity
 * solve from zero per step 0), extra key=value pairs. */
static fe_plugin_state *plugin(const char *voxel, const char *kind, const char *extra)
{
    char v[64], s[64];
    snprintf(v, sizeof v, "voxel_mm=%s", voxel);
    snprintf(s, sizeof s, "solver=%s", kind);
    const char *kv[4] = {v, s, "outcome=no", extra};
    bct_params *p = bct_params_create("bench", "mechanics", kv, extra ? 4 : 3);
    static bct_domain d; /* the plugin keeps a pointer to it */
    d = bct_domain_cube(60, 0.5, 20);
    d.run_id = "bench";
    bct_error err = {0};
    void *self = NULL;
    if (fe_plugin_create(FE_NEOHOOKEAN, &d, p, &self, &err))
        fprintf(stderr, "bench_fe: %s\n", err.msg);
    bct_params_destroy(p);
    return self;
}

/* Time of one fine-level product and one V-cycle, and what the product
 * moves (12 bytes an entry, 16 a row) against the triad. */
static void mg_rates(const fe_sparse *K)
{
    const fe_csr *A = fe_sparse_full(K);
    fe_mg *G = fe_sparse_mg(K);
    if (!A || !G)
        return;
    double *x = malloc(A->n * sizeof *x), *y = malloc(A->n * sizeof *y);
    if (!x || !y)
        return free(x), free(y);
    for (size_t i = 0; i < A->n; i++)
        x[i] = 1.0 / (1 + i % 11);
    double t = now();
    for (int r = 0; r < 10; r++)
        fe_csr_multiply(A, x, y);
    double tm = (now() - t) / 10, gb = (12.0 * A->p[A->n] + 16.0 * A->n) / tm / 1e9;
    t = now();
    for (int r = 0; r < 3; r++)
        fe_mg_apply(G, x, y);
    double tv = (now() - t) / 3;
    printf("  matrix-vector product %.4f s = %.1f GB/s (%.0f%% of the triad); one V-cycle %.3f s = %.1f products\n", tm,
           gb, g_gbs > 0 ? 100 * gb / g_gbs : 0, tv, tv / tm);
    free(x), free(y);
}

/* Where the time of the last solve went, and each phase against its limit. */
static void phases(const fe_model *M, double wall)
{
    const fe_sparse_stats *ss = fe_sparse_get_stats(M->K);
    int newton = 0;
    for (int s = 0; s < M->log.load_steps && s < FE_MAX_LOG; s++)
        newton += M->log.iters[s];
    printf("  gravity solve %.2f s wall (%.2f in the model): %d load steps, %d Newton iterations (", wall,
           M->log.t_total, M->log.load_steps, newton);
    for (int s = 0; s < M->log.load_steps && s < FE_MAX_LOG; s++)
        printf("%s%d", s ? " + " : "", M->log.iters[s]);
    int nass = M->log.n_tangent + M->log.n_residual;
    printf(")\n  assembly %.2f s (%.2f s per assembly, %d assemblies: %d with the tangent, %d of the residual only), "
           "line search %.2f s\n", M->log.t_assemble, M->log.t_assemble / (nass ? nass : 1), nass, M->log.n_tangent,
           M->log.n_residual, M->log.t_line);
    if (ss->factorisations) {
        double rate = ss->flops * ss->factorisations / ss->t_factor / 1e9;
        printf("  CHOLMOD: symbolic %.2f s; %d numeric factorisations %.2f s (%.1f GFLOP/s = %.0f%% of DGEMM; L %.3g "
               "entries, %.3g flops each); triangular solves and CG %.2f s (%d CG solves, %d iterations); fallbacks %d\n",
               ss->t_analyse, ss->factorisations, ss->t_factor, rate, g_gflops > 0 ? 100 * rate / g_gflops : 0,
               ss->lnz, ss->flops, ss->t_solve, ss->pcg_solves, ss->pcg_iters, ss->cholmod_fallbacks);
    }
    if (ss->mg_setups)
        printf("  multigrid: %d levels (coarsest %zu unknowns, operator complexity %.2f, %d of %d smoothed by 3 x 3 "
               "node blocks); %d setups %.2f s; %d CG "
               "solves %.2f s, %d iterations (%.1f per solve); stopped at negative curvature %d; fallbacks to CHOLMOD %d\n",
               ss->mg_levels, ss->mg_coarsest, ss->mg_complexity, ss->mg_blocked, ss->mg_levels - 1, ss->mg_setups,
               ss->t_mg_setup, ss->mg_solves,
               ss->t_mg_solve, ss->mg_iters, ss->mg_solves ? (double)ss->mg_iters / ss->mg_solves : 0,
               ss->mg_truncated, ss->mg_fallbacks);
    mg_rates(M->K);
}

/* One gravity solve of the phantom at voxel mm with solver kind; prints
 * its figures and the goal; u_out (3 nn, may be NULL) gets the answer. */
double fe_scale_gravity(const char *voxel, const char *kind, const char *extra, double **u_out)
{
    double t0 = now();
    fe_plugin_state *st = plugin(voxel, kind, extra);
    if (!st)
        return -1;
    double t_mesh = now() - t0;
    size_t dofs = 3 * st->mesh->nn;
    printf("phantom, voxel %s mm, solver %s%s%s: %zu nodes, %zu tetrahedra, %zu DOFs (mesh and model %.2f s)\n", voxel,
           kind, extra ? ", " : "", extra ? extra : "", st->mesh->nn, st->mesh->ne, dofs, t_mesh);
    bct_domain d = bct_domain_cube(60, 0.5, 20);
    bct_cavity c20;
    bct_inputs in;
    bct_outputs out;
    bct_error err = {0};
    memset(&in, 0, sizeof in);
    fe_lattice_sphere(&d, NULL, 20, &c20);
    in.cavity = &c20;
    double t = now();
    int rc = fe_plugin_step(st, &in, &out, &err);
    double wall = now() - t;
    free(c20.i);
    if (rc) {
        printf("  failed: %s\n", err.msg);
        fe_plugin_destroy(st);
        return -1;
    }
    phases(st->M, wall);
    double u[3];
    fe_plugin_nipple(st, u);
    printf("  nipple displacement (%.4f, %.4f, %.4f) mm; peak memory %.0f MB (%.2f kB per DOF)\n", 1e3 * u[0],
           1e3 * u[1], 1e3 * u[2], peak_mb(), 1024 * peak_mb() / dofs);
    if (u_out && (*u_out = malloc(dofs * sizeof **u_out)))
        memcpy(*u_out, st->M->u, dofs * sizeof **u_out);
    fe_plugin_destroy(st);
    return wall;
}

/* Largest nodal difference between the two paths on the same phantom. */
void fe_scale_agree(const char *voxel)
{
    double *ud = NULL, *um = NULL;
    fe_scale_gravity(voxel, "direct", NULL, &ud);
    fe_scale_gravity(voxel, "mg", NULL, &um);
    fe_plugin_state *st = plugin(voxel, "direct", NULL); /* for the node count only */
    if (ud && um && st) {
        double dmax = 0, umax = 0;
        for (size_t i = 0; i < 3 * st->mesh->nn; i++)
            dmax = fmax(dmax, fabs(ud[i] - um[i])), umax = fmax(umax, fabs(ud[i]));
        printf("direct vs multigrid, voxel %s mm: largest nodal displacement difference %.2g mm (largest "
               "displacement %.2f mm)\n", voxel, 1e3 * dmax, 1e3 * umax);
    }
    fe_plugin_destroy(st);
    free(ud), free(um);
}

/* Each size in a process of its own (bench_fe gravity V mg), one after the
 * other, so that peak memory and time are each size's. */
void fe_scale_sizes(const char *self, int n, const char *const *voxels, const char *kind)
{
    for (int k = 0; k < n; k++) {
        fflush(stdout);
        pid_t pid = fork();
        if (pid == 0) {
            execl(self, self, "gravity", voxels[k], kind, (char *)NULL);
            _exit(127);
        }
        int status = 0;
        if (pid > 0)
            waitpid(pid, &status, 0);
    }
}

/* The peer's block (bench/fenics_block.py): 100 x 60 x 100 mm of one
 * neo-Hookean material, mu = 1 kPa, nu = 0.45, rho = 1000 kg/m^3, gravity
 * -z, the chest wall y = 0 and the faces z = 0 and z = 100 mm fixed, two
 * load steps, Newton to 1e-8. Caller destroys both. */
static fe_model *block_model(double h_mm, int solver, fe_mesh **mesh)
{
    int n[3] = {(int)lround(100 / h_mm), (int)lround(60 / h_mm), (int)lround(100 / h_mm)};
    double h[3] = {h_mm, h_mm, h_mm};
    fe_labels *L = fe_labels_create(n, h, NULL);
    bct_error err = {0};
    if (!L)
        return NULL;
    memset(L->v, FE_FAT, (size_t)n[0] * n[1] * n[2]);
    *mesh = fe_mesh_from_labels(L, 1.0, &err);
    fe_labels_destroy(L);
    fe_model_opts o;
    memset(&o, 0, sizeof o);
    o.law = FE_NEOHOOKEAN;
    for (int l = 0; l < FE_NLABEL; l++)
        o.mat[l].mu = 1e3, o.mat[l].lambda = fe_lame_lambda(1e3, 0.45), o.mat[l].rho = 1000;
    o.gravity[2] = -9.81, o.max_newton = 30, o.tol = 1e-8, o.solver = solver, o.reuse_factor = 1;
    fe_model *M = *mesh ? fe_model_create(*mesh, &o, &err) : NULL;
    for (size_t a = 0; M && a < (*mesh)->nn; a++) {
        const double *x = &(*mesh)->X[3 * a];
        if (x[1] < 1e-9 || x[2] < 1e-9 || x[2] > 0.1 - 1e-9)
            for (int d = 0; d < 3; d++)
                fe_model_fix(M, a, d, 0);
    }
    return M;
}

/* The block solved; its node positions and displacements (mm) written to
 * path when given, for the peer to compare. */
void fe_scale_block(const char *voxel, const char *kind, const char *path)
{
    fe_mesh *m = NULL;
    int solver = !strcmp(kind, "mg") ? FE_SOLVER_MG : FE_SOLVER_CHOLMOD;
    double t0 = now();
    fe_model *M = block_model(atof(voxel), solver, &m);
    bct_error err = {0};
    if (!M) {
        printf("block: cannot build the model\n");
        return;
    }
    double t1 = now();
    int rc = fe_model_solve(M, 2, 1, &err);
    double wall = now() - t1;
    printf("block 100 x 60 x 100 mm, voxel %s mm, %s: %zu DOFs (mesh and model %.2f s)\n", voxel,
           solver == FE_SOLVER_MG ? "multigrid" : "CHOLMOD", 3 * m->nn, t1 - t0);
    if (rc)
        printf("  failed: %s\n", err.msg);
    else
        phases(M, wall);
    FILE *f = path && !rc ? fopen(path, "w") : NULL;
    if (f) {
        fprintf(f, "# bct block voxel %s mm: solve %.3f s; x y z ux uy uz (mm)\n", voxel, wall);
        for (size_t a = 0; a < m->nn; a++)
            fprintf(f, "%.6f %.6f %.6f %.9e %.9e %.9e\n", 1e3 * m->X[3 * a], 1e3 * m->X[3 * a + 1],
                    1e3 * m->X[3 * a + 2], 1e3 * M->u[3 * a], 1e3 * M->u[3 * a + 1], 1e3 * M->u[3 * a + 2]);
        fclose(f);
    }
    fe_model_destroy(M);
    fe_mesh_destroy(m);
}

/* The phantom at voxel mm written as a label file (labels_file), for a run
 * from a file of patient-resolution size. */
void fe_scale_write_labels(const char *voxel, const char *path)
{
    fe_phantom ph = {{100, 90, 95}, 2, 0.6, atof(voxel)};
    double skin_scale;
    bct_error err = {0};
    fe_labels *L = fe_labels_phantom(&ph, &skin_scale, &err);
    if (!L || fe_labels_write_h5(L, path, &err))
        printf("labels: %s\n", err.msg);
    else
        printf("labels: %s: %d x %d x %d voxels of %s mm (the default phantom; a file's skin is not rescaled)\n",
               path, L->n[0], L->n[1], L->n[2], voxel);
    fe_labels_destroy(L);
}
