/* fe_coupled.c - bench_fe's replay of a coupled run's mechanics: the
 * mechanics plugin alone, fed the cavities a record of `bct run` holds, at
 * the steps the schedule ran it, so that the cost of each coupled solve can
 * be taken apart (Newton iterations, CG iterations, multigrid setups,
 * assembly, line search) and a change to the solver checked against the
 * record's outcome (the cavity volume the plugin printed at every step). */
#include "fe_coupled.h"

#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "config.h"
#include "fe_plugin.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The record's cavities: per recorded step its sites (ijk, 3 per site). */
typedef struct record {
    long     nsteps;
    int32_t *steps;
    int64_t *offsets, *counts;
    int32_t *ijk;
    double  *t_days;
    long     nout;           /* the mechanics steps' outcome rows */
    int32_t *out_step;
    double  *out_cavity;     /* mm^3 */
} record;

/* Reads a whole 1-D or 2-D dataset of the given memory type into a new
 * buffer of elem bytes per value; *n gets the first dimension. */
static void *read_all(hid_t f, const char *name, hid_t type, size_t elem, long *n)
{
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    if (d < 0)
        return NULL;
    hid_t sp = H5Dget_space(d);
    hsize_t dims[2] = {0, 1};
    int rank = H5Sget_simple_extent_dims(sp, dims, NULL);
    size_t count = (size_t)dims[0] * (rank > 1 ? (size_t)dims[1] : 1);
    void *buf = malloc(count ? count * elem : 1);
    if (buf && H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        free(buf), buf = NULL;
    H5Sclose(sp), H5Dclose(d);
    if (n)
        *n = (long)dims[0];
    return buf;
}

static void record_free(record *r)
{
    free(r->steps), free(r->offsets), free(r->counts), free(r->ijk), free(r->t_days);
    free(r->out_step), free(r->out_cavity);
}

static int record_read(const char *path, record *r)
{
    memset(r, 0, sizeof *r);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
        return -1;
    long n = 0;
    r->steps = read_all(f, "/cavity/steps", H5T_NATIVE_INT32, 4, &r->nsteps);
    r->offsets = read_all(f, "/cavity/offsets", H5T_NATIVE_INT64, 8, NULL);
    r->counts = read_all(f, "/cavity/counts", H5T_NATIVE_INT64, 8, NULL);
    r->ijk = read_all(f, "/cavity/ijk", H5T_NATIVE_INT32, 4, NULL);
    r->t_days = read_all(f, "/series/t_days", H5T_NATIVE_DOUBLE, 8, &n);
    r->out_step = read_all(f, "/outcome/step", H5T_NATIVE_INT32, 4, &r->nout);
    r->out_cavity = read_all(f, "/outcome/cavity_volume_mm3", H5T_NATIVE_DOUBLE, 8, NULL);
    H5Fclose(f);
    if (!r->steps || !r->offsets || !r->counts || !r->ijk || !r->t_days || n < r->nsteps) {
        record_free(r);
        return -1;
    }
    return 0;
}

/* The cavity of recorded row q as a bct_cavity (i, j, k: caller frees c->i). */
static int cavity_of(const record *r, long q, bct_cavity *c)
{
    memset(c, 0, sizeof *c);
    c->n = (int32_t)r->counts[q];
    c->i = malloc(3 * (size_t)(c->n ? c->n : 1) * sizeof *c->i);
    if (!c->i)
        return -1;
    c->j = c->i + c->n, c->k = c->j + c->n;
    const int32_t *s = r->ijk + 3 * r->offsets[q];
    for (int32_t p = 0; p < c->n; p++)
        c->i[p] = s[3 * p], c->j[p] = s[3 * p + 1], c->k[p] = s[3 * p + 2];
    return 0;
}

static long row_of_step(const record *r, int32_t step)
{
    for (long q = 0; q < r->nsteps; q++)
        if (r->steps[q] == step)
            return q;
    return -1;
}

static double recorded_cavity(const record *r, int32_t step)
{
    for (long q = 0; q < r->nout && r->out_step && r->out_cavity; q++)
        if (r->out_step[q] == step)
            return r->out_cavity[q];
    return NAN;
}

/* One coupled solve's figures: the sparse statistics and the model's log
 * accumulate, so *prev (those after the previous step) is subtracted. */
static void print_step(int32_t step, const fe_plugin_state *st, double wall, fe_sparse_stats *prev, double cav,
                       double rec)
{
    const fe_model *M = st->M;
    const fe_sparse_stats *s = fe_sparse_get_stats(M->K);
    int newton = 0;
    for (int q = 0; q < M->log.load_steps && q < FE_MAX_LOG; q++)
        newton += M->log.iters[q];
    printf("%5d %7.3f %6.3f %3d %2d %4d %4d %3d %6.3f %6.3f %6.3f %6.3f %12.4f %12.4f %9.2g\n", step, wall,
           st->t_last_solve, M->log.load_steps, newton, s->mg_solves - prev->mg_solves, s->mg_iters - prev->mg_iters,
           s->mg_setups - prev->mg_setups, s->t_mg_setup - prev->t_mg_setup, s->t_mg_solve - prev->t_mg_solve,
           st->t_last_solve > 0 ? M->log.t_assemble : 0, st->t_last_solve > 0 ? M->log.t_line : 0, cav, rec,
           cav - rec);
    *prev = *s;
    if (st->t_last_solve > 0) {
        printf("      Newton residuals of the last load step (N):");
        for (int q = 0; q < M->log.n_res; q++)
            printf(" %.3g", M->log.res[q]);
        printf("; seroma pressure %.4g Pa\n", M->p);
    }
}

/* The domain and the mechanics parameters of config path (its overrides
 * as bct run takes them), the plugin created from them. */
static fe_plugin_state *plugin_from(const char *path, const char *const *ov, int nov, bct_config **cfg)
{
    bct_error err = {0};
    *cfg = bct_config_load(path, NULL, ov, nov, &err);
    if (!*cfg) {
        fprintf(stderr, "bench_fe coupled: %s\n", err.msg);
        return NULL;
    }
    int law = strcmp((*cfg)->role[BCT_ROLE_MECHANICS].plugin, "linear-elastic") ? FE_NEOHOOKEAN : FE_LINEAR;
    bct_params *p = bct_config_params(*cfg, BCT_ROLE_MECHANICS);
    void *self = NULL;
    if (fe_plugin_create(law, &(*cfg)->domain, p, &self, &err))
        fprintf(stderr, "bench_fe coupled: %s\n", err.msg);
    bct_params_destroy(p);
    return self;
}

int fe_coupled_replay(const char *ini, const char *h5, const char *const *ov, int nov)
{
    record r;
    if (record_read(h5, &r)) {
        fprintf(stderr, "bench_fe coupled: %s: not a record of bct run (needs /cavity/{steps,offsets,counts,ijk} "
                "and /series/t_days)\n", h5);
        return 1;
    }
    bct_config *cfg = NULL;
    double t0 = now();
    fe_plugin_state *st = plugin_from(ini, ov, nov, &cfg);
    if (!st) {
        record_free(&r);
        bct_config_destroy(cfg);
        return 1;
    }
    printf("mechanics replay of %s (%s): %zu DOFs, create %.2f s\n", h5, ini, 3 * st->mesh->nn, now() - t0);
    printf(" step  wall_s solve_s lsteps newton cg_solves cg_iters mg_setups setup_s cg_s assemble_s line_s "
           "cavity_mm3 recorded_mm3 difference\n");
    int every = cfg->role[BCT_ROLE_MECHANICS].every > 0 ? cfg->role[BCT_ROLE_MECHANICS].every : 1;
    fe_sparse_stats prev;
    memset(&prev, 0, sizeof prev);
    double total = 0, worst = 0;
    int rc = 0;
    for (long q = 0; q < r.nsteps && !rc; q++) {
        int32_t n = r.steps[q];
        if (n % every)
            continue;
        long qc = row_of_step(&r, n == 0 ? 0 : n - 1); /* the schedule: step n reads healing's step n - 1 */
        bct_cavity cav;
        if (qc < 0 || cavity_of(&r, qc, &cav))
            break;
        bct_inputs in = {.step = n, .t_days = r.t_days[q], .dt_days = cfg->domain.dt_days, .cavity = &cav};
        bct_outputs out;
        memset(&out, 0, sizeof out);
        bct_error err = {0};
        double t = now();
        if (fe_plugin_step(st, &in, &out, &err)) {
            fprintf(stderr, "bench_fe coupled: step %d: %s\n", n, err.msg);
            rc = 1;
        } else {
            double w = now() - t, cv = out.grid.outcome ? out.grid.outcome->values[BCT_OUT_CAVITY_VOLUME] : NAN;
            double rec = recorded_cavity(&r, n);
            total += w;
            if (isfinite(rec))
                worst = fmax(worst, fabs(cv - rec));
            print_step(n, st, w, &prev, cv, rec);
        }
        free(cav.i);
    }
    printf("mechanics steps: %.2f s; largest difference to the recorded cavity volume %.3g mm^3\n", total, worst);
    fe_plugin_destroy(st);
    bct_config_destroy(cfg);
    record_free(&r);
    return rc;
}
