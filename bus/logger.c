/* logger.c - bct-logger, the HDF5 recorder process every run starts.
 *
 * It listens to the whole coupling; for each step the scheduler begins it
 * waits for that step's DONE of every computing role, the cavity and the
 * fields computed in that step, writes them to the record (bct_record_*),
 * flushes, and only then reports its own DONE: so every step the scheduler
 * counts as finished is on disk. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>


#include "msgconv.h"
#include "plugin_load.h"
#include "proc.h"
#include "run_record.h"


typedef struct logger {
    bct_config *cfg;
    const char *run_id, *out;
    int force;
    bct_bus *bus;
    bct_record *rec;
    char *plugin_version[BCT_NROLES];
    int has_pending;
    int32_t step, roles;
    double t_days;
    bct_bus_msg *in[BCT_NIN];        /* inputs of the pending step */
    bct_step_done_t done[BCT_NROLES];
    int have_done[BCT_NROLES];
    int64_t last_sched_us;
    bct_resend resend;           /* of the pending step's inputs */
    int started;
    int failed;
    int32_t last_written;        /* last step in the record, -1 = none */
    int last_status;             /* of the last DONE sent, repeated if it was lost */
    char last_msg[sizeof ((bct_error *)0)->msg]; /* holds any bct_error message whole */
} logger;

static void usage(FILE *f)
{
    fprintf(f, "usage: bct-logger --config FILE [--set section.key=value]... --run-id ID --out RECORD.h5 [--force]\n"
               "\n"
               "Records a running coupling to one HDF5 file (SWMR, flushed every step):\n"
               "the config, seed, plugins, the per-step series, cavities and fields.\n"
               "Normally started by 'bct run'. Refuses to overwrite RECORD.h5 without --force.\n"
               "\n"
               "example: bct-logger --config run.ini --run-id demo-1 --out demo-1.h5\n");
}

/* Created with the first step to record, whose grids give the fields' raw
 * units (J/m^3 from the mechanics), which SWMR allows no later. */
static int create_record(logger *l, bct_error *err)
{
    bct_grid_msg_view g[2];
    const bct_grid *first[BCT_FIELDS] = {NULL, NULL};
    for (int ch = BCT_IN_STRAIN; ch <= BCT_IN_TGF; ch++)
        if (l->in[ch]) {
            bct_grid_view(l->in[ch]->msg, &g[ch]);
            first[ch == BCT_IN_STRAIN ? BCT_FIELD_STRAIN_ENERGY : BCT_FIELD_TGF] = &g[ch].grid;
        }
    l->rec = bct_run_record_create(l->cfg, l->run_id, (const char *const *)l->plugin_version, l->out,
                                   l->force, first, err);
    return l->rec ? 0 : -1;
}

static void clear_pending(logger *l)
{
    for (int ch = 0; ch < BCT_NIN; ch++) {
        bct_bus_msg_destroy(l->in[ch]);
        l->in[ch] = NULL;
    }
    for (int r = 0; r < BCT_NROLES; r++) {
        if (l->have_done[r])
            bct_step_done_t_decode_cleanup(&l->done[r]);
        l->have_done[r] = 0;
    }
    l->has_pending = 0;
}

/* Which inputs step n must bring: the cavity always, fields of active roles. */
static int needs(const logger *l, int ch)
{
    if (ch == BCT_IN_CAVITY)
        return 1;
    int role = ch == BCT_IN_STRAIN ? BCT_ROLE_MECHANICS : BCT_ROLE_TGF;
    return (l->roles >> role) & 1;
}

static int write_step(logger *l, bct_error *err)
{
    bct_cavity cav;
    bct_grid_msg_view g[2];
    double wall[BCT_NROLES];
    bct_cavity_view(l->in[BCT_IN_CAVITY]->msg, &cav);
    for (int ch = BCT_IN_STRAIN; ch <= BCT_IN_TGF; ch++)
        if (l->in[ch])
            bct_grid_view(l->in[ch]->msg, &g[ch]);
    for (int r = 0; r < BCT_NROLES; r++)
        wall[r] = l->have_done[r] ? l->done[r].wall_s : 0;
    return bct_record_append(l->rec, l->step, l->t_days, &cav, l->in[BCT_IN_STRAIN] ? &g[BCT_IN_STRAIN].grid : NULL,
                             l->in[BCT_IN_TGF] ? &g[BCT_IN_TGF].grid : NULL, wall, err);
}

static void report(logger *l, int status, const char *message)
{
    l->last_status = status;
    if (message != l->last_msg)
        snprintf(l->last_msg, sizeof l->last_msg, "%s", message);
    bct_step_done_t d = {
        .step = l->step, .name = "logger", .role = "logger", .status = (int8_t)status,
        .message = (char *)message,
    };
    bct_bus_publish_done(l->bus, &d);
}

static void try_write(logger *l)
{
    for (int ch = 0; ch < BCT_NIN; ch++)
        if (needs(l, ch) && !l->in[ch]) {
            /* Ask again only for what its producer reported done: the rest is
             * still being computed. */
            char msg[256];
            if (l->have_done[bct_in_producer[ch]] && bct_resend_ask(l->bus, &l->resend, ch, l->step, msg, sizeof msg)) {
                fprintf(stderr, "bct-logger: %s\n", msg); /* record nothing incomplete, say so */
                l->failed = 1;
                report(l, BCT_STEP_DONE_T_ERROR, msg);
                clear_pending(l);
            }
            return;
        }
    for (int r = 0; r < BCT_NROLES; r++)
        if (((l->roles >> r) & 1) && !l->have_done[r])
            return;
    bct_error err = {0};
    if (l->step <= l->last_written) {
        /* Recomputed after a roll-back: the record has it, bit for bit. */
        report(l, BCT_STEP_DONE_T_OK, "");
        clear_pending(l);
        return;
    }
    if (!l->rec && create_record(l, &err)) {
        fprintf(stderr, "bct-logger: %s\n", err.msg);
        l->failed = 1;
        report(l, BCT_STEP_DONE_T_ERROR, err.msg);
        clear_pending(l);
        return;
    }
    if (write_step(l, &err)) {
        fprintf(stderr, "bct-logger: step %d: %s\n", l->step, err.msg);
        l->failed = 1;
        report(l, BCT_STEP_DONE_T_ERROR, err.msg);
    } else {
        l->last_written = l->step;
        report(l, BCT_STEP_DONE_T_OK, "");
        bct_bus_set_progress(l->bus, l->step, 0);
    }
    clear_pending(l);
}

static int32_t msg_step(const bct_bus_msg *m)
{
    return ((const bct_grid3d_t *)m->msg)->step; /* same place in every type */
}

static int on_step(logger *l, const bct_step_t *s, int32_t *done_step)
{
    if (s->phase == BCT_STEP_T_RESTORE) {
        /* Every process rolls back to checkpoint s->step: the steps after it
         * come again and are already in the record up to last_written. */
        clear_pending(l);
        l->started = 1;
        l->step = s->step;
        *done_step = s->step;
        report(l, BCT_STEP_DONE_T_OK, "restored");
        return 0;
    }
    if (s->phase != BCT_STEP_T_BEGIN)
        return 1;
    l->started = 1;
    if (!(s->roles & BCT_STEP_T_ROLE_LOGGER))
        return 0;
    if (s->step == *done_step && !l->has_pending) {
        report(l, l->last_status, l->last_msg);  /* our DONE was lost */
        return 0;
    }
    if (s->step > *done_step && (!l->has_pending || s->step > l->step)) {
        clear_pending(l);
        l->has_pending = 1;
        l->step = s->step;
        l->roles = s->roles;
        l->t_days = s->t_days;
        bct_resend_reset(&l->resend);
        *done_step = s->step - 1;
    }
    return 0;
}

/* Returns 1 when the run is over. */
static int handle(logger *l, bct_bus_msg *m, int32_t *done_step)
{
    int over = 0;
    if (m->type == BCT_MSG_STEP) {
        over = on_step(l, m->msg, done_step);
    } else if (m->type == BCT_MSG_HELLO) {
        bct_hello_t *h = m->msg;
        int r = bct_role_index(h->role);
        if (r >= 0 && !l->plugin_version[r])
            l->plugin_version[r] = strdup(h->plugin_version);
    } else if (m->type == BCT_MSG_DONE) {
        bct_step_done_t *d = m->msg;
        int r = bct_role_index(d->role);
        if (l->has_pending && r >= 0 && d->step == l->step && !l->have_done[r]) {
            l->done[r] = *d;      /* take the strings over */
            l->have_done[r] = 1;
            free(m->msg);
            m->msg = NULL;
            free(m);
            return 0;
        }
    } else if ((m->type == BCT_MSG_GRID || m->type == BCT_MSG_CAVITY) && l->has_pending &&
               msg_step(m) == l->step) {
        int ch = bct_in_of_msg(m);
        bct_error err = {0};
        int bad = bct_data_msg_check(m, &l->cfg->domain, &err);
        if (bad) {
            fprintf(stderr, "bct-logger: rejected %s message: %s\n", m->channel, err.msg);
            bct_bus_count_rejected(l->bus);  /* in its heartbeats, so the run's summary counts it */
        }
        if (!bad && !l->in[ch]) {
            l->in[ch] = m;
            return 0;
        }
    }
    bct_bus_msg_destroy(m);
    return over;
}

static int run(logger *l)
{
    int32_t done_step = -1;
    int64_t last_hello = 0;
    l->last_sched_us = bct_now_us();
    while (!bct_proc_stop) {
        bct_bus_msg *m = bct_bus_next(l->bus, 20);
        if (m && handle(l, m, &done_step))
            return l->failed ? 1 : 0;
        if (l->has_pending) {
            int32_t s = l->step;
            try_write(l);
            if (!l->has_pending)
                done_step = s;
        }
        int64_t now = bct_now_us(), seen = bct_bus_last_seen(l->bus, "scheduler");
        if (seen > l->last_sched_us)
            l->last_sched_us = seen;
        /* Hello until the run starts, then every 2 s for monitors that join late. */
        if (now - last_hello > (l->started ? 2000000 : 500000)) {
            bct_proc_hello(l->bus, "logger", "hdf5", "1", -1);
            last_hello = now;
        }
        double silent = (double)(now - l->last_sched_us) / 1e6;
        double limit = l->started ? l->cfg->heartbeat_timeout_s : l->cfg->startup_timeout_s;
        if (silent > limit) {
            fprintf(stderr, "bct-logger: no heartbeat from the scheduler for %.1f s; closing the record "
                    "after step %d\n", silent, done_step);
            return 3;
        }
    }
    return 130;
}

int main(int argc, char **argv)
{
    logger l;
    bct_error err = {0};
    bct_proc_args a;
    memset(&l, 0, sizeof l);
    l.last_written = -1;
    if (bct_proc_parse(argc, argv, &a, usage))
        return 2;
    if (!a.out) {
        usage(stderr);
        return 2;
    }
    l.run_id = a.run_id;
    l.out = a.out;
    l.force = a.force;
    l.cfg = bct_proc_config("bct-logger", &a);
    if (!l.cfg)
        return 2;
    if (!l.force && a.resume_from < 0 && access(l.out, F_OK) == 0) {
        fprintf(stderr, "bct-logger: %s exists; not overwriting it (use --force)\n", l.out);
        return 2;
    }
    /* Plugin versions for the record: from the plugins themselves where this
     * host has them (no race with hellos), else from the components' hellos. */
    for (int r = 0; r < BCT_NROLES; r++) {
        bct_loaded_plugin lp;
        if (l.cfg->role[r].present && bct_plugin_open(l.cfg->role[r].plugin, bct_role_names[r], &lp, &err) == 0) {
            l.plugin_version[r] = strdup(lp.ops->version ? lp.ops->version : "");
            bct_plugin_close(&lp);
        }
    }
    if (a.resume_from >= 0) {
        /* Resume: the record keeps the steps up to the checkpoint. */
        l.rec = bct_record_reopen(l.out, a.resume_from, &err);
        if (!l.rec) {
            fprintf(stderr, "bct-logger: %s\n", err.msg);
            return 2;
        }
        l.last_written = bct_record_last_step(l.rec);
    }
    bct_bus_options o;
    bct_proc_bus_options(l.cfg, l.run_id, "logger", "logger", &o);
    l.bus = bct_bus_create(&o, &err);
    if (!l.bus) {
        fprintf(stderr, "bct-logger: %s\n", err.msg);
        return 2;
    }
    bct_proc_signals();
    bct_bus_subscribe(l.bus, BCT_CH_STEP, BCT_MSG_STEP);
    bct_bus_subscribe(l.bus, BCT_CH_HEARTBEAT, BCT_MSG_HEARTBEAT);
    bct_bus_subscribe(l.bus, BCT_CH_HELLO, BCT_MSG_HELLO);
    bct_bus_subscribe(l.bus, BCT_CH_DONE, BCT_MSG_DONE);
    bct_bus_subscribe(l.bus, BCT_CH_CAVITY, BCT_MSG_CAVITY);
    bct_bus_subscribe(l.bus, BCT_CH_STRAIN, BCT_MSG_GRID);
    bct_bus_subscribe(l.bus, BCT_CH_TGF, BCT_MSG_GRID);
    int rc = run(&l);
    clear_pending(&l);
    if (l.rec && bct_record_close(l.rec, &err)) {
        fprintf(stderr, "bct-logger: %s\n", err.msg);
        rc = rc ? rc : 1;
    }
    bct_bus_destroy(l.bus);
    for (int r = 0; r < BCT_NROLES; r++)
        free(l.plugin_version[r]);
    bct_config_destroy(l.cfg);
    return rc;
}
