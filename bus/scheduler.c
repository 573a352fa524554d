/* scheduler.c - bct-scheduler: owns simulated time (DESIGN section 4).
 *
 * For each step n it publishes BEGIN(n) naming the roles that compute and
 * the input step each must consume, then waits for DONE(n) from each of
 * them and from the logger. It ends the run when healing reports the cavity
 * closed or at max_steps/max_days, and aborts it with a message naming the
 * component and the step when one fails, falls silent or exceeds the step
 * timeout. Schemes: sequential (Gauss-Seidel), parallel (Jacobi), and
 * multirate through [role] every = k. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "proc.h"
#include "schedule.h"

#define MAX_PEERS 8
#define LOGGER BCT_NROLES       /* peer index of the logger */

typedef struct peer {
    const char *name;           /* "mechanics", "tgf", "healing", "logger" */
    int required;
    int hello;
    int32_t hello_step;         /* step announced in its last hello */
    int32_t pid;                /* as last heard */
    int32_t run_pid;            /* the process the run started with */
    int64_t last_seen_us;
    int done;                   /* DONE received for the current step */
    bct_heartbeat_t traffic;    /* counters of its last heartbeat (strings unused) */
} peer;

typedef struct scheduler {
    bct_config *cfg;
    bct_bus *bus;
    peer peers[BCT_NROLES + 1];
    int closed;
    double volume_mm3, volume0_mm3;
    int tty, quiet;
    int32_t resume_from;
    int rebegin;                /* a peer's heartbeat says it finished a step whose DONE we lack */
    int64_t t0_us;
    char abort_reason[1024];
} scheduler;

static void usage(FILE *f)
{
    fprintf(f, "usage: bct-scheduler --config FILE [--set section.key=value]... --run-id ID\n"
               "\n"
               "Runs the coupled time stepping of the run described by FILE over LCM: waits\n"
               "for every component and the logger to say hello, then steps them until the\n"
               "cavity closes or [run] max_steps / max_days. Normally started by 'bct run'.\n"
               "Exit code 0 when the run ended, 1 when it aborted, 130 when interrupted.\n"
               "\n"
               "example: bct-scheduler --config run.ini --run-id demo-1\n");
}

static void fill_begin(const scheduler *s, int32_t n, bct_step_t *m)
{
    bct_schedule sc;
    bct_schedule_step(s->cfg, n, &sc);
    memset(m, 0, sizeof *m);
    m->step = n;
    m->phase = BCT_STEP_T_BEGIN;
    m->dt_days = s->cfg->domain.dt_days;
    m->t_days = sc.t_days;
    m->reason = "";
    m->roles = sc.roles;
    if (s->peers[LOGGER].required)
        m->roles |= BCT_STEP_T_ROLE_LOGGER;
    m->strain_step = sc.strain_step;
    m->tgf_step = sc.tgf_step;
    m->cavity_step = sc.cavity_step;
}

static void publish_phase(scheduler *s, int32_t n, int8_t phase, const char *reason)
{
    bct_step_t m;
    fill_begin(s, n, &m);
    m.phase = phase;
    m.reason = (char *)reason;
    /* END/ABORT are sent three times: a lost one must not leave a component
     * waiting for its heartbeat timeout. */
    for (int i = 0; i < 3; i++) {
        bct_bus_publish_step(s->bus, &m);
        usleep(20000);
    }
}

static peer *peer_named(scheduler *s, const char *name)
{
    for (int p = 0; p <= BCT_NROLES; p++)
        if (s->peers[p].required && strcmp(s->peers[p].name, name) == 0)
            return &s->peers[p];
    return NULL;
}

/* Bookkeeping of one message; returns -1 when a component reports an error. */
static int on_message(scheduler *s, bct_bus_msg *m, int32_t n)
{
    peer *p;
    if (m->type == BCT_MSG_HELLO && (p = peer_named(s, ((bct_hello_t *)m->msg)->name))) {
        p->hello = 1;
        p->hello_step = ((bct_hello_t *)m->msg)->step;
        p->pid = ((bct_hello_t *)m->msg)->pid;
        p->last_seen_us = bct_now_us();
    } else if (m->type == BCT_MSG_HEARTBEAT && (p = peer_named(s, ((bct_heartbeat_t *)m->msg)->name))) {
        p->last_seen_us = bct_now_us();
        p->pid = ((bct_heartbeat_t *)m->msg)->pid;
        p->traffic = *(bct_heartbeat_t *)m->msg;
        p->traffic.run_id = p->traffic.name = p->traffic.role = p->traffic.host = NULL;
        /* It reports progress after its DONE, so that DONE was lost: a
         * repeated BEGIN gets it again now, not at the next periodic one. */
        if (n >= 0 && !p->done && p->traffic.step >= n)
            s->rebegin = 1;
    } else if (m->type == BCT_MSG_STEP && ((bct_step_t *)m->msg)->phase == BCT_STEP_T_ABORT) {
        /* Not ours (we send ABORT only on the way out): bct run saw a
         * process of the run die, at once, by its pid. */
        if (n >= 0)
            snprintf(s->abort_reason, sizeof s->abort_reason, "%s during step %d", ((bct_step_t *)m->msg)->reason, n);
        else
            snprintf(s->abort_reason, sizeof s->abort_reason, "%s", ((bct_step_t *)m->msg)->reason);
        return -1;
    } else if (m->type == BCT_MSG_DONE) {
        bct_step_done_t *d = m->msg;
        p = peer_named(s, d->name);
        if (!p || d->step != n)
            return 0;
        p->last_seen_us = bct_now_us();
        if (d->status != BCT_STEP_DONE_T_OK) {
            snprintf(s->abort_reason, sizeof s->abort_reason, "component '%s' (pid %d) failed at step %d: %s",
                     d->name, p->pid, n, d->message);
            return -1;
        }
        p->done = 1;
        if (strcmp(d->role, "healing") == 0) {
            s->closed = d->closed;
            s->volume_mm3 = d->volume_mm3;
            if (n == 0)
                s->volume0_mm3 = d->volume_mm3;
        }
    }
    return 0;
}

/* -1 (with abort_reason) when a required process has been silent too long;
 * with [run] restart = yes a silent component is not fatal: its index + 1
 * is returned and the launcher restarts it. */
static int check_alive(scheduler *s, int32_t n)
{
    int64_t now = bct_now_us();
    for (int p = 0; p <= BCT_NROLES; p++) {
        peer *q = &s->peers[p];
        int64_t seen = q->required ? bct_bus_last_seen(s->bus, q->name) : 0;
        if (seen > q->last_seen_us)
            q->last_seen_us = seen;
        if (q->required && q->run_pid && q->pid != q->run_pid) {
            /* Another process now answers to this name: the old one died
             * and was restarted faster than the heartbeat timeout. */
            if (s->cfg->restart && p != LOGGER) {
                fprintf(stderr, "%sbct-scheduler: component '%s' was restarted (pid %d, was %d) during step %d\n",
                        s->tty ? "\n" : "", q->name, q->pid, q->run_pid, n);
                return p + 1;
            }
            snprintf(s->abort_reason, sizeof s->abort_reason,
                     "component '%s' (pid %d) was replaced by pid %d during step %d", q->name, q->run_pid, q->pid, n);
            return -1;
        }
        double silent = (double)(now - q->last_seen_us) / 1e6;
        if (q->required && silent > s->cfg->heartbeat_timeout_s) {
            if (s->cfg->restart && p != LOGGER) {
                fprintf(stderr, "%sbct-scheduler: component '%s' (pid %d) silent for %.1f s during step %d; "
                        "waiting for its restart\n", s->tty ? "\n" : "", q->name, q->pid, silent, n);
                return p + 1;
            }
            snprintf(s->abort_reason, sizeof s->abort_reason,
                     "component '%s' (pid %d) silent for %.1f s during step %d (heartbeat timeout %.1f s)",
                     q->name, q->pid, silent, n, s->cfg->heartbeat_timeout_s);
            return -1;
        }
    }
    return 0;
}

static int wait_hellos(scheduler *s)
{
    int64_t t0 = bct_now_us();
    for (;;) {
        int missing = 0;
        for (int p = 0; p <= BCT_NROLES; p++)
            missing += s->peers[p].required && !s->peers[p].hello;
        if (!missing) {
            for (int p = 0; p <= BCT_NROLES; p++)
                s->peers[p].run_pid = s->peers[p].pid;
            return 0;
        }
        if (bct_proc_stop) {
            snprintf(s->abort_reason, sizeof s->abort_reason, "interrupted before the run started");
            return -1;
        }
        if ((double)(bct_now_us() - t0) / 1e6 > s->cfg->startup_timeout_s) {
            char list[256] = "";
            for (int p = 0; p <= BCT_NROLES; p++)
                if (s->peers[p].required && !s->peers[p].hello)
                    snprintf(list + strlen(list), sizeof list - strlen(list), " %s", s->peers[p].name);
            snprintf(s->abort_reason, sizeof s->abort_reason,
                     "no hello within %.0f s from:%s", s->cfg->startup_timeout_s, list);
            return -1;
        }
        bct_bus_msg *m = bct_bus_next(s->bus, 50);
        int rc = m ? on_message(s, m, -1) : 0;
        bct_bus_msg_destroy(m);
        if (rc)
            return -1;
    }
}

static void progress(scheduler *s, int32_t n, int final)
{
    if (s->quiet)
        return;
    double t = n * s->cfg->domain.dt_days;
    double el = (double)(bct_now_us() - s->t0_us) / 1e6;
    double frac = s->volume0_mm3 > 0 ? s->volume_mm3 / s->volume0_mm3 : 0;
    double eta = n > 0 && s->cfg->max_steps > 0 ? el / (n + 1) * (double)(s->cfg->max_steps - n) : 0;
    if (s->tty) {
        fprintf(stderr, "\rstep %4d/%ld  t = %6.1f d  cavity %9.1f mm^3 (%5.1f%%)  %5.1f s  ETA <= %4.0f s %s",
                n, s->cfg->max_steps, t, s->volume_mm3, 100 * frac, el, eta, final ? "\n" : "");
    } else if (final || n % 10 == 0) {
        fprintf(stderr, "step %d/%ld  t = %.1f d  cavity %.1f mm^3 (%.1f%%)  %.1f s\n", n,
                s->cfg->max_steps, t, s->volume_mm3, 100 * frac, el);
    }
}

/* While a step runs long (the first gravity solve takes seconds), say who
 * it waits for: after 1 s, then every 5 s, so that `bct run` shows life
 * from the first second with or without a terminal. */
static void waiting(scheduler *s, int32_t n, double waited_s)
{
    char list[256] = "";
    for (int p = 0; p <= BCT_NROLES; p++)
        if (!s->peers[p].done)
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s%s", *list ? ", " : "",
                     s->peers[p].name,
                     n == 0 && !strcmp(s->peers[p].name, "mechanics") ? " (the first gravity solve)" : "");
    if (s->tty)
        fprintf(stderr, "\rstep %4d: waiting for %s, %.0f s\033[K", n, list, waited_s);
    else
        fprintf(stderr, "step %d: waiting for %s, %.0f s\n", n, list, waited_s);
}

/* BEGIN is repeated while a step runs: a process that lost it (or whose
 * DONE was lost: a repeated BEGIN makes it send its DONE again) waits at
 * most this long. At 0.25 s a 5% datagram loss cost 1.5-3x the clean run
 * (framework.e2e.loss), nearly all of it in these waits; a BEGIN is a few
 * dozen bytes, and a process that has it ignores the copy. */
#define BEGIN_REPEAT_US 50000

/* Runs step n to completion (phase BEGIN), or the roll-back of every
 * process to checkpoint n (phase RESTORE): 0 done, -1 abort (reason set),
 * k > 0 when peer k-1 died and is to be restarted. */
static int run_step(scheduler *s, int32_t n, int8_t phase)
{
    bct_step_t begin;
    fill_begin(s, n, &begin);
    if (phase == BCT_STEP_T_RESTORE) {
        begin.phase = phase;
        begin.roles = 0;
        for (int p = 0; p <= BCT_NROLES; p++)
            if (s->peers[p].required)
                begin.roles |= 1 << p;
    }
    for (int p = 0; p <= BCT_NROLES; p++)
        s->peers[p].done = !(s->peers[p].required && (begin.roles & (1 << p)));
    int64_t start = bct_now_us(), last_begin = 0, last_note = start;
    for (;;) {
        int64_t now = bct_now_us();
        /* Repeated: a lost BEGIN or DONE costs BEGIN_REPEAT_US at most. */
        if (now - last_begin > BEGIN_REPEAT_US || (s->rebegin && phase == BCT_STEP_T_BEGIN && now - last_begin > 20000)) {
            bct_bus_publish_step(s->bus, &begin);
            last_begin = now;
            s->rebegin = 0;
        }
        bct_bus_msg *m = bct_bus_next(s->bus, 20);
        if (m) {
            int rc = on_message(s, m, n);
            bct_bus_msg_destroy(m);
            if (rc)
                return -1;
        }
        int all = 1;
        for (int p = 0; p <= BCT_NROLES; p++)
            all &= s->peers[p].done;
        if (all)
            break;
        if (!s->quiet && now - last_note > (last_note == start ? 1000000 : 5000000)) {
            waiting(s, n, (double)(now - start) / 1e6);
            last_note = now;
        }
        if (bct_proc_stop) {
            snprintf(s->abort_reason, sizeof s->abort_reason, "interrupted by signal during step %d", n);
            return -1;
        }
        int dead = check_alive(s, n);
        if (dead)
            return dead;
        if ((double)(now - start) / 1e6 > s->cfg->step_timeout_s) {
            char list[256] = "";
            for (int p = 0; p <= BCT_NROLES; p++)
                if (!s->peers[p].done)
                    snprintf(list + strlen(list), sizeof list - strlen(list), " %s", s->peers[p].name);
            snprintf(s->abort_reason, sizeof s->abort_reason, "step %d exceeded the step timeout of %.1f s; waiting for:%s",
                     n, s->cfg->step_timeout_s, list);
            return -1;
        }
    }
    bct_bus_set_progress(s->bus, n, (double)(bct_now_us() - start) / 1e6);
    return 0;
}

/* Waits for the restarted peer's hello (a new pid) and returns the step of
 * the checkpoint it restored, or -1 with abort_reason. */
static int32_t await_restart(scheduler *s, int k, int32_t n)
{
    peer *q = &s->peers[k];
    int32_t dead_pid = q->run_pid;
    int64_t t0 = bct_now_us();
    q->hello = 0; /* the dead process says no more hellos: the next is the new one's */
    while ((double)(bct_now_us() - t0) / 1e6 < s->cfg->startup_timeout_s && !bct_proc_stop) {
        bct_bus_msg *m = bct_bus_next(s->bus, 50);
        int rc = m ? on_message(s, m, -2) : 0;
        bct_bus_msg_destroy(m);
        if (rc)
            return -1;
        if (q->hello && q->pid != dead_pid) {
            q->run_pid = q->pid;
            if (q->hello_step < 0) {
                snprintf(s->abort_reason, sizeof s->abort_reason, "component '%s' restarted at step %d "
                         "but has no checkpoint to restore ([run] checkpoint_every)", q->name, n);
                return -1;
            }
            fprintf(stderr, "bct-scheduler: component '%s' is back (pid %d) with the checkpoint of step %d\n",
                    q->name, q->pid, q->hello_step);
            return q->hello_step;
        }
    }
    snprintf(s->abort_reason, sizeof s->abort_reason, "component '%s' (pid %d) died during step %d and did not "
             "come back within %.0f s", q->name, dead_pid, n, s->cfg->startup_timeout_s);
    return -1;
}

/* The step every process rolls back to after a restart: the restarted
 * peer's newest checkpoint, but never one of step n, the step in progress.
 * Its checkpoint can exist (a component writes it while computing step n and
 * may die right after), but step n is not finished, so the logger has not
 * recorded it, and a roll-back to it would leave that row out of the record.
 * The checkpoint before it is kept on every role (bct_checkpoint_write keeps
 * two). -1 with abort_reason when no finished step has a checkpoint. */
static int32_t rollback_step(scheduler *s, int k, int32_t newest, int32_t n)
{
    int32_t every = s->cfg->checkpoint_every, c = newest < n ? newest : n - 1;
    if (every > 0)
        c -= c % every;
    if (c < 0)
        snprintf(s->abort_reason, sizeof s->abort_reason, "component '%s' died during step %d, before any "
                 "finished step had a checkpoint", s->peers[k].name, n);
    return c;
}

/* What the bus did during the run, from every process' last heartbeat. */
static void traffic_summary(const scheduler *s)
{
    bct_bus_stats me;
    bct_bus_stats_get(s->bus, &me);
    int64_t lost = me.lost, asked = me.resends_asked, served = me.resends_served, rejected = me.rejected;
    for (int p = 0; p <= BCT_NROLES; p++)
        if (s->peers[p].required) {
            lost += s->peers[p].traffic.msgs_lost;
            asked += s->peers[p].traffic.resends_asked;
            served += s->peers[p].traffic.resends_served;
            rejected += s->peers[p].traffic.rejected;
        }
    fprintf(stderr, "bct-scheduler: bus: %lld messages lost and %lld resends asked, %lld served; %lld rejected\n",
            (long long)lost, (long long)asked, (long long)served, (long long)rejected);
}

static int run(scheduler *s)
{
    char reason[256];
    s->t0_us = bct_now_us();
    if (wait_hellos(s)) {
        fprintf(stderr, "bct-scheduler: aborting: %s\n", s->abort_reason);
        publish_phase(s, 0, BCT_STEP_T_ABORT, s->abort_reason);
        return bct_proc_stop ? 130 : 1;
    }
    int32_t n0 = 0;
    if (s->resume_from >= 0) {
        /* bct run --resume: everyone reloads checkpoint c, then step c+1. */
        if (run_step(s, s->resume_from, BCT_STEP_T_RESTORE) != 0) {
            fprintf(stderr, "bct-scheduler: aborting: cannot resume from step %d: %s\n", s->resume_from,
                    s->abort_reason[0] ? s->abort_reason : "a component died");
            publish_phase(s, s->resume_from, BCT_STEP_T_ABORT, "cannot resume");
            return 1;
        }
        fprintf(stderr, "bct-scheduler: resumed from the checkpoint of step %d\n", s->resume_from);
        n0 = s->resume_from + 1;
        /* A run killed after its last step but before it closed: the newest
         * checkpoint is that last step, and there is nothing to run. */
        bct_schedule_ends(s->cfg, s->resume_from, s->closed, reason, sizeof reason);
        if (reason[0]) {
            publish_phase(s, s->resume_from, BCT_STEP_T_END, reason);
            fprintf(stderr, "bct-scheduler: run ended: %s, at the checkpoint resumed from\n", reason);
            traffic_summary(s);
            return 0;
        }
    }
    for (int32_t n = n0;; n++) {
        int rc = run_step(s, n, BCT_STEP_T_BEGIN);
        while (rc > 0) {             /* a component died; restart = yes */
            int32_t c = await_restart(s, rc - 1, n);
            if (c >= 0)
                c = rollback_step(s, rc - 1, c, n);
            rc = c < 0 ? -1 : run_step(s, c, BCT_STEP_T_RESTORE);
            if (rc == 0) {
                fprintf(stderr, "bct-scheduler: every process rolled back to step %d; going on\n", c);
                n = c;
                break;
            }
        }
        if (rc < 0) {
            if (s->tty)
                fprintf(stderr, "\n");
            fprintf(stderr, "bct-scheduler: aborting: %s\n", s->abort_reason);
            publish_phase(s, n, BCT_STEP_T_ABORT, s->abort_reason);
            traffic_summary(s);
            return bct_proc_stop ? 130 : 1;
        }

        bct_schedule_ends(s->cfg, n, s->closed, reason, sizeof reason);
        progress(s, n, reason[0] != 0);
        if (reason[0]) {
            publish_phase(s, n, BCT_STEP_T_END, reason);
            fprintf(stderr, "bct-scheduler: run ended: %s; %.2f s wall\n", reason,
                    (double)(bct_now_us() - s->t0_us) / 1e6);
            traffic_summary(s);
            return 0;
        }
    }
}

int main(int argc, char **argv)
{
    bct_proc_args a;
    bct_error err = {0};
    if (bct_proc_parse(argc, argv, &a, usage))
        return 2;
    const char *run_id = a.run_id;
    scheduler s;
    memset(&s, 0, sizeof s);
    s.cfg = bct_proc_config("bct-scheduler", &a);
    if (!s.cfg)
        return 2;
    s.tty = isatty(2);
    s.quiet = a.quiet;
    s.resume_from = a.resume_from;
    for (int r = 0; r < BCT_NROLES; r++)
        s.peers[r] = (peer){.name = bct_role_names[r], .required = s.cfg->role[r].present};
    s.peers[LOGGER] = (peer){.name = "logger", .required = s.cfg->hdf5};
    bct_bus_options o;
    bct_proc_bus_options(s.cfg, run_id, "scheduler", "scheduler", &o);
    s.bus = bct_bus_create(&o, &err);
    if (!s.bus) {
        fprintf(stderr, "bct-scheduler: %s\n", err.msg);
        bct_config_destroy(s.cfg);
        return 2;
    }
    bct_proc_signals();
    bct_bus_subscribe(s.bus, BCT_CH_HELLO, BCT_MSG_HELLO);
    bct_bus_subscribe(s.bus, BCT_CH_HEARTBEAT, BCT_MSG_HEARTBEAT);
    bct_bus_subscribe(s.bus, BCT_CH_DONE, BCT_MSG_DONE);
    bct_bus_subscribe(s.bus, BCT_CH_STEP, BCT_MSG_STEP); /* bct run's ABORT */
    int rc = run(&s);
    bct_bus_destroy(s.bus);
    bct_config_destroy(s.cfg);
    return rc;
}
