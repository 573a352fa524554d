/* component.c - bct-component, the generic host of one model plugin.
 *
 * It loads the plugin of its role (libltdl), creates it from the config,
 * then follows the scheduler: on BEGIN(n) it waits until the inputs the
 * scheduler named have arrived (asking publishers to resend what went
 * missing), calls the plugin's step(), publishes the output and DONE(n).
 * Every [run] checkpoint_every steps it saves the plugin's state and that
 * output before reporting DONE; on RESTORE(c) (or started with --restore
 * after a crash) it reloads checkpoint c and publishes its output again.
 * It exits on END/ABORT, or when the scheduler falls silent. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "checkpoint.h"
#include "msgconv.h"
#include "output_check.h"
#include "plugin_load.h"
#include "proc.h"

#define INBOX 6

typedef struct component {
    bct_config *cfg;
    int role;
    char name[64];
    bct_loaded_plugin lp;
    void *self;
    bct_bus *bus;
    bct_bus_msg *inbox[BCT_NIN][INBOX];
    int has_pending;
    bct_step_t pending;          /* strings not kept */
    bct_resend resend;           /* of the pending step's inputs */
    int32_t producer_done[BCT_NROLES]; /* last step each role reported done */
    int32_t done_step;
    bct_step_done_t last_done;
    char last_message[1024];
    int64_t last_sched_us;
    int started;
    int failed;
    int32_t begun;               /* latest BEGIN seen, -1 before the first */
    int32_t floor[BCT_NIN];          /* oldest input step the latest BEGIN named, -1 none */
    const char *ckpt_dir;        /* NULL: no checkpoints */
    int awaiting_restore;        /* restarted: only RESTORE moves us on */
    bct_output_copy restored;    /* output of the checkpoint last loaded */
} component;

static void usage(FILE *f)
{
    fprintf(f, "usage: bct-component --config FILE [--set section.key=value]... --role ROLE --run-id ID\n"
               "                     [--name NAME] [--checkpoint-dir DIR [--restore]]\n"
               "\n"
               "Hosts the model plugin that [ROLE] plugin = NAME selects in FILE and runs it\n"
               "step by step as the scheduler says, over LCM. Normally started by 'bct run';\n"
               "start it by hand to place a model on another host of the same LAN.\n"
               "--checkpoint-dir keeps checkpoints there; --restore starts from the latest.\n"
               "Plugins are searched on BCT_PLUGIN_PATH, then %s.\n"
               "\n"
               "example: bct-component --config run.ini --role healing --run-id demo-1\n",
            bct_plugin_search_path());
}

/* Which inputs the role reads in step m, as the input step per channel. */
static int32_t needed_step(const component *c, const bct_step_t *m, int ch)
{
    if (c->role == BCT_ROLE_HEALING)
        return ch == BCT_IN_STRAIN ? m->strain_step : ch == BCT_IN_TGF ? m->tgf_step : -1;
    return ch == BCT_IN_CAVITY ? m->cavity_step : -1;
}

static bct_bus_msg *find_input(component *c, int ch, int32_t step)
{
    for (int s = 0; s < INBOX; s++) {
        bct_bus_msg *m = c->inbox[ch][s];
        if (m && ((bct_grid3d_t *)m->msg)->step == step) /* step sits at the same place in every type */
            return m;
    }
    return NULL;
}

/* Keeps the message in the channel's inbox, replacing the oldest step. */
static void store_input(component *c, int ch, bct_bus_msg *m, int32_t step)
{
    int slot = 0;
    int32_t oldest = INT32_MAX;
    for (int s = 0; s < INBOX; s++) {
        bct_bus_msg *o = c->inbox[ch][s];
        int32_t os = o ? ((bct_grid3d_t *)o->msg)->step : INT32_MIN;
        if (o && os == step) {
            bct_bus_msg_destroy(m); /* a duplicate (resend): keep the first */
            return;
        }
        if (os < oldest)
            oldest = os, slot = s;
    }
    bct_bus_msg_destroy(c->inbox[ch][slot]);
    c->inbox[ch][slot] = m;
}

/* An input the scheduler can still name: a step of this run, at most two
 * past the latest BEGIN seen (a producer runs at most one ahead; one more
 * for a BEGIN lost on the way to us), not older than
 * what the latest BEGIN already named (those steps are never named again;
 * a rollback clears the floor). A stray old step would evict a needed one
 * from the inbox, a forged future one would wait there for its step. */
static int check_input_step(const component *c, int ch, int32_t step, bct_error *err)
{
    if (step < 0 || step > c->cfg->max_steps)
        return bct_error_set(err, "step %d is not a step of this run (0..%ld)", step, c->cfg->max_steps);
    if (c->begun >= 0 && step > c->begun + 2)
        return bct_error_set(err, "step %d is from the future: the scheduler is at step %d", step, c->begun);
    if (c->floor[ch] >= 0 && step < c->floor[ch])
        return bct_error_set(err, "step %d is from the past: step %d already needs step %d", step,
                             c->begun, c->floor[ch]);
    return 0;
}

static void on_input(component *c, bct_bus_msg *m)
{
    bct_error err = {0};
    int ch = bct_in_of_msg(m);
    int bad = bct_data_msg_check(m, &c->cfg->domain, &err);
    if (!bad)
        bad = check_input_step(c, ch, ((bct_grid3d_t *)m->msg)->step, &err);
    if (bad) {
        fprintf(stderr, "%s: rejected %s message: %s\n", c->name, m->channel, err.msg);
        bct_bus_count_rejected(c->bus);
        bct_bus_msg_destroy(m);
        return;
    }
    store_input(c, ch, m, ((bct_grid3d_t *)m->msg)->step);
}

static void publish_done(component *c, int32_t step, int status, const char *message, double wall,
                         uint64_t in_digest, uint64_t out_digest, const bct_outputs *out)
{
    snprintf(c->last_message, sizeof c->last_message, "%s", message);
    c->last_done = (bct_step_done_t){
        .step = step, .name = c->name, .role = (char *)bct_role_names[c->role],
        .status = (int8_t)status, .message = c->last_message, .wall_s = wall,
        .input_digest = (int64_t)in_digest, .output_digest = (int64_t)out_digest,
        .closed = (int8_t)(out && c->role == BCT_ROLE_HEALING && out->cavity.closed),
        .volume_mm3 = out && c->role == BCT_ROLE_HEALING ? out->cavity.volume_mm3 : 0,
    };
    bct_bus_publish_done(c->bus, &c->last_done);
}

static void publish_output(component *c, int32_t step, const bct_outputs *out)
{
    if (c->role == BCT_ROLE_HEALING) {
        bct_cavity_t m;
        bct_cavity_to_msg(&out->cavity, step, &m);
        bct_bus_publish_cavity(c->bus, &m);
    } else {
        bct_grid3d_t m;
        bct_grid_to_msg(&out->grid, step, &m);
        bct_bus_publish_grid(c->bus, c->role == BCT_ROLE_TGF ? BCT_CH_TGF : BCT_CH_STRAIN, &m);
    }
}

/* Runs the pending step if every input it needs has arrived. */
static void try_compute(component *c)
{
    bct_grid_msg_view views[BCT_NIN];
    bct_cavity cav;
    bct_inputs in = {.step = c->pending.step, .t_days = c->pending.t_days, .dt_days = c->pending.dt_days};
    uint64_t in_digest = BCT_FNV_INIT;
    for (int ch = 0; ch < BCT_NIN; ch++) {
        int32_t need = needed_step(c, &c->pending, ch);
        if (need < 0)
            continue;
        bct_bus_msg *m = find_input(c, ch, need);
        if (!m) {
            /* Still being computed: wait (a dead producer is the scheduler's
             * business). Done but not here: lost on the way, ask again. */
            if (c->producer_done[bct_in_producer[ch]] < need)
                return;
            char msg[256];
            if (bct_resend_ask(c->bus, &c->resend, ch, need, msg, sizeof msg)) {
                /* Never compute on missing data: give up, say what is missing. */
                fprintf(stderr, "%s: step %d: %s\n", c->name, c->pending.step, msg);
                c->has_pending = 0;
                c->done_step = c->pending.step; /* a repeated BEGIN gets this DONE again */
                c->failed = 1;
                publish_done(c, c->pending.step, BCT_STEP_DONE_T_ERROR, msg, 0, 0, 0, NULL);
            }
            return;
        }
        if (ch == BCT_IN_CAVITY) {
            bct_cavity_view(m->msg, &cav);
            in.cavity = &cav;
            in_digest = bct_cavity_digest(in_digest, &cav);
        } else {
            bct_grid_view(m->msg, &views[ch]);
            in_digest = bct_grid_digest(in_digest, &views[ch].grid);
            if (ch == BCT_IN_STRAIN)
                in.strain = &views[ch].grid;
            else
                in.tgf = &views[ch].grid;
        }
    }
    bct_outputs out;
    bct_error err = {0};
    memset(&out, 0, sizeof out);
    int64_t t0 = bct_now_us();
    int rc = c->lp.ops->step(c->self, &in, &out, &err) ||
             bct_output_check(c->lp.ops, &c->cfg->domain, c->role, in.step, &out, &err);
    double wall = (double)(bct_now_us() - t0) / 1e6;
    c->has_pending = 0;
    c->done_step = in.step;
    if (rc) {
        fprintf(stderr, "%s: step %d failed: %s\n", c->name, in.step, err.msg);
        c->failed = 1;
        publish_done(c, in.step, BCT_STEP_DONE_T_ERROR, err.msg, wall, in_digest, 0, NULL);
        return;
    }
    publish_output(c, in.step, &out);
    if (c->ckpt_dir && c->cfg->checkpoint_every > 0 && in.step % c->cfg->checkpoint_every == 0) {
        bct_output_copy ko = {.step = in.step, .is_cavity = c->role == BCT_ROLE_HEALING,
                              .grid = out.grid, .cavity = out.cavity};
        if (bct_checkpoint_write(c->ckpt_dir, bct_role_names[c->role], in.step, c->lp.ops, c->self, &ko, &err)) {
            fprintf(stderr, "%s: %s\n", c->name, err.msg);
            c->failed = 1;
            publish_done(c, in.step, BCT_STEP_DONE_T_ERROR, err.msg, wall, in_digest, 0, NULL);
            return;
        }
    }
    uint64_t out_digest = c->role == BCT_ROLE_HEALING ? bct_cavity_digest(BCT_FNV_INIT, &out.cavity)
                                                      : bct_grid_digest(BCT_FNV_INIT, &out.grid);
    publish_done(c, in.step, BCT_STEP_DONE_T_OK, "", wall, in_digest, out_digest, &out);
    bct_bus_set_progress(c->bus, in.step, wall);
}

/* Reloads checkpoint `step` and publishes the output it kept, so that the
 * consumers of the steps after it find their inputs again. */
static int restore(component *c, int32_t step, bct_error *err)
{
    bct_output_copy_clear(&c->restored);
    if (bct_checkpoint_read(c->ckpt_dir, bct_role_names[c->role], step, c->lp.ops, c->self, &c->restored, err))
        return -1;
    if (c->restored.step >= 0) {
        bct_outputs out;
        memset(&out, 0, sizeof out);
        out.grid = c->restored.grid;
        out.cavity = c->restored.cavity;
        publish_output(c, c->restored.step, &out);
    }
    for (int ch = 0; ch < BCT_NIN; ch++)
        for (int s = 0; s < INBOX; s++) {
            bct_bus_msg_destroy(c->inbox[ch][s]);
            c->inbox[ch][s] = NULL;
        }
    c->has_pending = 0;
    c->done_step = step;
    for (int ch = 0; ch < BCT_NIN; ch++)
        c->floor[ch] = -1;
    bct_bus_set_progress(c->bus, step, 0);
    return 0;
}

static void on_restore(component *c, const bct_step_t *m)
{
    bct_error err = {0};
    if (c->done_step == m->step && c->last_done.step == m->step && !strcmp(c->last_message, "restored")) {
        bct_bus_publish_done(c->bus, &c->last_done); /* our answer was lost */
        return;
    }
    if (!c->ckpt_dir || restore(c, m->step, &err)) {
        fprintf(stderr, "%s: cannot roll back to step %d: %s\n", c->name, m->step,
                c->ckpt_dir ? err.msg : "no --checkpoint-dir");
        c->failed = 1;
        publish_done(c, m->step, BCT_STEP_DONE_T_ERROR, c->ckpt_dir ? err.msg : "no checkpoints", 0, 0, 0, NULL);
        return;
    }
    fprintf(stderr, "%s: rolled back to the checkpoint of step %d\n", c->name, m->step);
    publish_done(c, m->step, BCT_STEP_DONE_T_OK, "restored", 0, 0, 0, NULL);
}

/* Returns 1 when the run is over for this component. */
static int on_step(component *c, const bct_step_t *m)
{
    if (m->phase == BCT_STEP_T_END)
        return 1;
    if (m->phase == BCT_STEP_T_ABORT) {
        fprintf(stderr, "%s: run aborted: %s\n", c->name, m->reason);
        return 1;
    }
    c->started = 1;
    if (m->phase == BCT_STEP_T_RESTORE) {
        c->awaiting_restore = 0;
        on_restore(c, m);
        return 0;
    }
    if (m->step > c->begun)
        c->begun = m->step;
    if (c->awaiting_restore)
        return 0; /* the run is ahead of our checkpoint until it rolls back */
    if (!(m->roles & (1 << c->role)))
        return 0;
    if (m->step == c->done_step) {
        bct_bus_publish_done(c->bus, &c->last_done); /* our DONE was lost */
        return 0;
    }
    if (m->step > c->done_step && (!c->has_pending || m->step > c->pending.step)) {
        c->pending = *m;
        c->pending.run_id = c->pending.reason = NULL;
        c->has_pending = 1;
        for (int ch = 0; ch < BCT_NIN; ch++)
            if (needed_step(c, m, ch) > c->floor[ch])
                c->floor[ch] = needed_step(c, m, ch);
        bct_resend_reset(&c->resend);
    }
    return 0;
}

static int handle(component *c, bct_bus_msg *m)
{
    int over = 0;
    switch (m->type) {
    case BCT_MSG_STEP:
        over = on_step(c, m->msg);
        break;
    case BCT_MSG_DONE: {
        bct_step_done_t *d = m->msg;
        int r = bct_role_index(d->role);
        if (r >= 0 && d->status == BCT_STEP_DONE_T_OK && d->step > c->producer_done[r])
            c->producer_done[r] = d->step;
        break;
    }
    case BCT_MSG_GRID:
    case BCT_MSG_CAVITY:
        on_input(c, m);
        return 0; /* kept or freed by on_input */
    default:
        break;
    }
    bct_bus_msg_destroy(m);
    return over;
}

static int run(component *c)
{
    int64_t last_hello = 0, t_start = bct_now_us();
    c->last_sched_us = bct_now_us();
    while (!bct_proc_stop) {
        bct_bus_msg *m = bct_bus_next(c->bus, 20);
        if (m && handle(c, m))
            return c->failed ? 1 : 0;
        if (c->has_pending)
            try_compute(c);
        int64_t now = bct_now_us(), seen = bct_bus_last_seen(c->bus, "scheduler");
        if (seen > c->last_sched_us)
            c->last_sched_us = seen;
        /* Hello until the run starts, then every 2 s for monitors that join late. */
        if (now - last_hello > (c->started ? 2000000 : 500000)) {
            bct_proc_hello(c->bus, bct_role_names[c->role], c->lp.ops->name, c->lp.ops->version, c->done_step);
            last_hello = now;
        }
        double silent = (double)(now - c->last_sched_us) / 1e6;
        double limit = c->started ? c->cfg->heartbeat_timeout_s : c->cfg->startup_timeout_s;
        if (silent > limit && (c->started || now - t_start > limit * 1e6)) {
            fprintf(stderr, "%s: no heartbeat from the scheduler for %.1f s (timeout %.1f s); "
                    "last finished step %d; exiting\n", c->name, silent, limit, c->done_step);
            return 3;
        }
    }
    fprintf(stderr, "%s: stopped by signal\n", c->name);
    return 130;
}

/* Loads the plugin, creates it, opens the bus. Returns 0 or the exit code. */
static int start(component *c, const bct_proc_args *a)
{
    bct_error err = {0};
    const char *role = a->role ? a->role : "";
    c->role = bct_role_index(role);
    if (c->role < 0) {
        fprintf(stderr, "bct-component: --role '%s': expected mechanics, tgf or healing\n", role);
        return 2;
    }
    snprintf(c->name, sizeof c->name, "%s", a->name ? a->name : role);
    c->ckpt_dir = a->checkpoint_dir;
    c->cfg = bct_proc_config("bct-component", a);
    if (!c->cfg)
        return 2;
    if (!c->cfg->role[c->role].present) {
        fprintf(stderr, "bct-component: %s has no [%s] section\n", a->config, role);
        return 2;
    }
    if (bct_plugin_open(c->cfg->role[c->role].plugin, role, &c->lp, &err)) {
        fprintf(stderr, "bct-component: %s\n", err.msg);
        return 2;
    }
    bct_params *p = bct_config_params(c->cfg, c->role);
    c->cfg->domain.run_id = a->run_id;
    int rc = c->lp.ops->create(&c->cfg->domain, p, &c->self, &err) || bct_params_check_unused(p, &err);
    bct_params_destroy(p);
    if (rc) {
        fprintf(stderr, "bct-component: %s (plugin %s)\n", err.msg, c->lp.path);
        return 2;
    }
    bct_bus_options o;
    bct_proc_bus_options(c->cfg, a->run_id, c->name, role, &o);
    c->bus = bct_bus_create(&o, &err);
    if (!c->bus) {
        fprintf(stderr, "bct-component: %s\n", err.msg);
        return 2;
    }
    bct_bus_subscribe(c->bus, BCT_CH_STEP, BCT_MSG_STEP);
    bct_bus_subscribe(c->bus, BCT_CH_HEARTBEAT, BCT_MSG_HEARTBEAT);
    bct_bus_subscribe(c->bus, BCT_CH_DONE, BCT_MSG_DONE);
    if (c->role == BCT_ROLE_HEALING) {
        bct_bus_subscribe(c->bus, BCT_CH_STRAIN, BCT_MSG_GRID);
        bct_bus_subscribe(c->bus, BCT_CH_TGF, BCT_MSG_GRID);
    } else {
        bct_bus_subscribe(c->bus, BCT_CH_CAVITY, BCT_MSG_CAVITY);
    }
    if (a->restore) {
        int32_t latest = c->ckpt_dir ? bct_checkpoint_latest(c->ckpt_dir, role) : -1;
        if (latest < 0 || restore(c, latest, &err)) {
            fprintf(stderr, "bct-component: --restore: %s\n", latest < 0 ? "no checkpoint found" : err.msg);
            return 2;
        }
        fprintf(stderr, "%s: restarted from the checkpoint of step %d\n", c->name, latest);
        c->awaiting_restore = 1;
    }
    return 0;
}

static void finish(component *c)
{
    bct_bus_destroy(c->bus);
    for (int ch = 0; ch < BCT_NIN; ch++)
        for (int s = 0; s < INBOX; s++)
            bct_bus_msg_destroy(c->inbox[ch][s]);
    if (c->self)
        c->lp.ops->destroy(c->self);
    bct_output_copy_clear(&c->restored);
    bct_plugin_close(&c->lp);
    bct_config_destroy(c->cfg);
}

int main(int argc, char **argv)
{
    bct_proc_args a;
    component c;
    memset(&c, 0, sizeof c);
    c.done_step = -1;
    c.begun = -1;
    for (int ch = 0; ch < BCT_NIN; ch++)
        c.floor[ch] = -1;
    c.restored.step = -1;
    if (bct_proc_parse(argc, argv, &a, usage))
        return 2;
    bct_proc_signals();
    int rc = start(&c, &a);
    if (!rc)
        rc = run(&c);
    finish(&c);
    return rc;
}
