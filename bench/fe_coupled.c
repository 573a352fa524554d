/* fe_coupled.c - bench_fe's replay of a coupled run's mechanics: the
 * mechanics plugin alone, fed the cavities a record of `bct run` holds, at
 * the steps the schedule ran it, so that the cost of each coupled solve can
 * be taken apart (Newton iterations, CG iterations, multigrid setups,
 * assembly, line search) and a change to the solver checked against the
 * record's outcome (the cavity volume the plugin printed at every step). */
#include "fe_coupled.h"

#include <glib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "fe_plugin.h"
#include "record.h"

static double now(void)
{
    return (double)g_get_monotonic_time() / 1e6;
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

/* The cavity volume (mm^3) the record's outcome gives for a step, NaN if none. */
static double recorded_cavity(const bct_record_reader *rd, int32_t step)
{
    double v[BCT_OUTCOME_N];
    return bct_record_reader_outcome(rd, step, v) == 1 ? v[BCT_OUT_CAVITY_VOLUME] : NAN;
}

int fe_coupled_replay(const char *ini, const char *h5, const char *const *ov, int nov)
{
    bct_error err = {0};
    bct_record_reader *rd = bct_record_open(h5, &err);
    if (!rd) {
        fprintf(stderr, "bench_fe coupled: %s\n", err.msg);
        return 1;
    }
    bct_config *cfg = NULL;
    double t0 = now();
    fe_plugin_state *st = plugin_from(ini, ov, nov, &cfg);
    if (!st) {
        bct_record_reader_close(rd);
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
    size_t nsteps = 0;
    const int32_t *steps = bct_record_reader_cavity_steps(rd, &nsteps);
    for (size_t q = 0; q < nsteps && !rc; q++) {
        int32_t n = steps[q];
        if (n % every)
            continue;
        bct_cavity cav; /* the schedule: step n reads healing's step n - 1 */
        if (bct_record_reader_cavity(rd, n == 0 ? 0 : n - 1, &cav, &err) != 1)
            break;
        bct_inputs in = {.step = n, .t_days = bct_record_reader_step_day(rd, n), .dt_days = cfg->domain.dt_days,
                         .cavity = &cav};
        bct_outputs out;
        memset(&out, 0, sizeof out);
        double t = now();
        if (fe_plugin_step(st, &in, &out, &err)) {
            fprintf(stderr, "bench_fe coupled: step %d: %s\n", n, err.msg);
            rc = 1;
        } else {
            double w = now() - t, cv = out.grid.outcome ? out.grid.outcome->values[BCT_OUT_CAVITY_VOLUME] : NAN;
            double rec = recorded_cavity(rd, n);
            total += w;
            if (isfinite(rec))
                worst = fmax(worst, fabs(cv - rec));
            print_step(n, st, w, &prev, cv, rec);
        }
        bct_record_cavity_free(&cav);
    }
    if (err.msg[0] && !rc)
        fprintf(stderr, "bench_fe coupled: %s\n", err.msg);
    printf("mechanics steps: %.2f s; largest difference to the recorded cavity volume %.3g mm^3\n", total, worst);
    fe_plugin_destroy(st);
    bct_config_destroy(cfg);
    bct_record_reader_close(rd);
    return rc;
}
