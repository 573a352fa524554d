/* monitor.c - bct-monitor (`bct monitor`): a live view of a running coupling.
 *
 * Joins the bus of a run (the namespace of a `bct run`, given by its pid, or
 * the current network) and shows, refreshed twice a second: the processes
 * alive (name, role, plugin, pid, host, last heartbeat), the step, simulated
 * days, cavity volume and its trend, diameters, centroid drift, max strain
 * energy, per-process step time, message rates, losses and resends.
 * With --record it follows a growing HDF5 record instead.
 *
 * The numbers shown are those of one step: the cavity's own step and that
 * step's day (a cavity arrives after the BEGIN of the next step's
 * mechanics, not with it), the percentage against that run's step-0 cavity
 * (never a later cavity the monitor happened to see first), and what the
 * current step still waits for. The screen is at most 80 columns wide. */
#include <fcntl.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli_opts.h"
#include "proc.h"
#include "record.h"

#define MAXP 16

typedef struct proc_view {
    char name[64], role[32], plugin[64], version[32], host[64];
    int32_t pid, step;
    int64_t seen_us;
    double step_wall;
    int64_t sent, received, lost, asked, served, rejected;
    int64_t rate_base_sent, rate_base_us;
    double rate;                /* messages/s sent */
} proc_view;

enum { T_RING = 32 };           /* days of the last BEGINs, by step */

typedef struct monitor {
    char run_id[160];
    proc_view p[MAXP];
    int np;
    int32_t step;               /* the scheduler's current step (last BEGIN) */
    double t_days;
    int32_t cav_step;           /* the step of the cavity shown */
    double cav_t_days;
    double volume, volume0, diam[3], centroid[3], centroid0[3], strain_max;
    char strain_unit[32];
    int32_t step_of_t[T_RING];
    double t_of_step[T_RING];
    int32_t roles, done;        /* bits (1 << role) computing the current step, done with it */
    double vol_hist[8], day_hist[8];
    int nhist;
    int have_cavity, have_v0, have_strain, began, ended;
    char end_reason[256];
    int tty;
} monitor;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: bct monitor [--netns PID] [--run-id ID] [--once] [--exit-on-end]\n"
        "       bct monitor --record RECORD.h5 [--once]\n"
        "\n"
        "Shows a running coupling live: processes alive (name, role, plugin, pid,\n"
        "host, last heartbeat), step, simulated days, cavity volume and its trend,\n"
        "diameters, centroid drift, max strain energy, step times, message rates,\n"
        "losses and resends. --netns PID joins the private network namespace of the\n"
        "'bct run' with that pid (bct run prints it); without it the monitor listens\n"
        "on this network (LCM_DEFAULT_URL). --record follows a growing record file.\n"
        "--once prints one screen after 2 s and exits. q or Ctrl-C leaves.\n"
        "\n"
        "example:\n"
        "  bct run examples/default.ini &      # prints: monitor with bct monitor --netns 4242\n"
        "  bct monitor --netns 4242\n");
}

static proc_view *proc_of(monitor *m, const char *name)
{
    for (int i = 0; i < m->np; i++)
        if (!strcmp(m->p[i].name, name))
            return &m->p[i];
    if (m->np == MAXP)
        return NULL;
    proc_view *p = &m->p[m->np++];
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "%s", name);
    return p;
}

static void on_heartbeat(monitor *m, const bct_heartbeat_t *h)
{
    proc_view *p = proc_of(m, h->name);
    if (!p)
        return;
    int64_t now = bct_now_us();
    snprintf(p->role, sizeof p->role, "%s", h->role);
    snprintf(p->host, sizeof p->host, "%s", h->host);
    p->pid = h->pid;
    p->step = h->step;
    p->seen_us = now;
    p->step_wall = h->step_wall_s;
    p->sent = h->msgs_sent, p->received = h->msgs_received, p->lost = h->msgs_lost;
    p->asked = h->resends_asked, p->served = h->resends_served, p->rejected = h->rejected;
    if (now - p->rate_base_us >= 1000000) {
        if (p->rate_base_us)
            p->rate = (double)(p->sent - p->rate_base_sent) / ((double)(now - p->rate_base_us) / 1e6);
        p->rate_base_us = now;
        p->rate_base_sent = p->sent;
    }
    snprintf(m->run_id, sizeof m->run_id, "%s", h->run_id);
}

/* The day step ended, from its BEGIN (NaN if the monitor did not see it). */
static double day_of(const monitor *m, int32_t step)
{
    int k = (int)((uint32_t)step % T_RING);
    return m->step_of_t[k] == step ? m->t_of_step[k] : NAN;
}

static void note_begin(monitor *m, int32_t step, double t_days)
{
    int k = (int)((uint32_t)step % T_RING);
    m->step_of_t[k] = step;
    m->t_of_step[k] = t_days;
}

/* A cavity of step `step` (day t): shown with that step's numbers. The
 * initial volume is the step-0 cavity's and nothing else. */
static void on_cavity(monitor *m, const bct_cavity_t *c, int32_t step, double t)
{
    if (step == 0) {
        m->volume0 = c->volume_mm3;
        memcpy(m->centroid0, c->centroid_mm, sizeof m->centroid0);
        m->have_v0 = 1;
    }
    if (!m->have_cavity && !m->have_v0)
        memcpy(m->centroid0, c->centroid_mm, sizeof m->centroid0);
    m->have_cavity = 1;
    m->cav_step = step;
    m->cav_t_days = t;
    m->volume = c->volume_mm3;
    memcpy(m->diam, c->diameters_mm, sizeof m->diam);
    if (c->n > 0)
        memcpy(m->centroid, c->centroid_mm, sizeof m->centroid);
    if (isnan(t))
        return;
    int k = m->nhist < 8 ? m->nhist++ : 7;
    if (k == 7 && m->nhist == 8) {
        memmove(m->vol_hist, m->vol_hist + 1, 7 * sizeof(double));
        memmove(m->day_hist, m->day_hist + 1, 7 * sizeof(double));
    }
    m->vol_hist[k] = c->volume_mm3;
    m->day_hist[k] = t;
}

static int role_bit(const char *role)
{
    static const char *const names[] = {"mechanics", "tgf", "healing"};
    const int32_t bits[] = {BCT_STEP_T_ROLE_MECHANICS, BCT_STEP_T_ROLE_TGF, BCT_STEP_T_ROLE_HEALING};
    for (int r = 0; r < 3; r++)
        if (!strcmp(role, names[r]))
            return bits[r];
    return 0;
}

static void on_step(monitor *m, const bct_step_t *s)
{
    if (s->phase == BCT_STEP_T_BEGIN) {
        if (s->step != m->step || !m->began)
            m->done = 0;
        m->began = 1;
        m->step = s->step;
        m->t_days = s->t_days;
        m->roles = s->roles & (BCT_STEP_T_ROLE_MECHANICS | BCT_STEP_T_ROLE_TGF | BCT_STEP_T_ROLE_HEALING);
        note_begin(m, s->step, s->t_days);
    } else if (s->phase != BCT_STEP_T_RESTORE) {
        m->ended = s->phase;
        snprintf(m->end_reason, sizeof m->end_reason, "%s", s->reason);
    }
}

static void on_message(monitor *m, bct_bus_msg *msg)
{
    switch (msg->type) {
    case BCT_MSG_HEARTBEAT:
        on_heartbeat(m, msg->msg);
        break;
    case BCT_MSG_HELLO: {
        bct_hello_t *h = msg->msg;
        proc_view *p = proc_of(m, h->name);
        if (p) {
            snprintf(p->plugin, sizeof p->plugin, "%s", h->plugin);
            snprintf(p->version, sizeof p->version, "%s", h->plugin_version);
            snprintf(p->role, sizeof p->role, "%s", h->role);
            p->pid = h->pid;
            p->seen_us = bct_now_us();
        }
        break;
    }
    case BCT_MSG_STEP:
        on_step(m, msg->msg);
        break;
    case BCT_MSG_DONE: {
        bct_step_done_t *d = msg->msg;
        if (d->step == m->step && d->status == BCT_STEP_DONE_T_OK)
            m->done |= role_bit(d->role);
        break;
    }
    case BCT_MSG_CAVITY: {
        bct_cavity_t *c = msg->msg;
        on_cavity(m, c, c->step, day_of(m, c->step));
        break;
    }
    case BCT_MSG_GRID: {
        bct_grid3d_t *g = msg->msg;
        m->strain_max = g->max_value;
        snprintf(m->strain_unit, sizeof m->strain_unit, "%s", g->unit_raw);
        m->have_strain = 1;
        break;
    }
    default:
        break;
    }
}

/* Volume change per day over the kept history (negative = closing). */
static double trend(const monitor *m)
{
    if (m->nhist < 2 || m->day_hist[m->nhist - 1] <= m->day_hist[0])
        return 0;
    return (m->vol_hist[m->nhist - 1] - m->vol_hist[0]) / (m->day_hist[m->nhist - 1] - m->day_hist[0]);
}

/* The cavity of the step shown, against the step-0 cavity. */
static void draw_cavity(const monitor *m)
{
    if (!m->have_cavity) {
        printf("step %d   cavity: waiting for healing (the initial wound)\n", m->began ? m->step : 0);
        return;
    }
    char t[32] = "t = ? days", pct[32] = "initial not seen";
    if (!isnan(m->cav_t_days))
        snprintf(t, sizeof t, "t = %.1f days", m->cav_t_days);
    if (m->have_v0 && m->volume0 > 0)
        snprintf(pct, sizeof pct, "%.1f%% of initial", 100 * m->volume / m->volume0);
    printf("step %d   %s   cavity %.1f mm^3 (%s)\n", m->cav_step, t, m->volume, pct);
    printf("trend %+.1f mm^3/day   diameters x %.1f  y %.1f  z %.1f mm\n", trend(m), m->diam[0], m->diam[1],
           m->diam[2]);
    double drift = sqrt(pow(m->centroid[0] - m->centroid0[0], 2) + pow(m->centroid[1] - m->centroid0[1], 2) +
                        pow(m->centroid[2] - m->centroid0[2], 2));
    printf("centroid drift %.2f mm (dz %+.2f mm)", drift, m->centroid[2] - m->centroid0[2]);
    if (m->have_strain)
        printf("   max strain energy %.3g %s", m->strain_max, m->strain_unit);
    printf("\n");
}

/* What the current step waits for, or how the run ended. */
static void draw_status(const monitor *m)
{
    if (m->ended) {
        printf("run %s: %.60s\n", m->ended == BCT_STEP_T_END ? "ended" : "aborted", m->end_reason);
        return;
    }
    if (!m->began) {
        printf("waiting for the scheduler to begin step 0\n");
        return;
    }
    static const char *const names[] = {"mechanics", "tgf", "healing"};
    const int32_t bits[] = {BCT_STEP_T_ROLE_MECHANICS, BCT_STEP_T_ROLE_TGF, BCT_STEP_T_ROLE_HEALING};
    char wait[64] = "";
    for (int r = 0; r < 3; r++)
        if (m->roles & bits[r] & ~m->done)
            snprintf(wait + strlen(wait), sizeof wait - strlen(wait), "%s%s", *wait ? ", " : "", names[r]);
    int gravity = m->step == 0 && (m->roles & BCT_STEP_T_ROLE_MECHANICS & ~m->done);
    printf("step %d: %s%s%s\n", m->step, *wait ? "waiting for " : "logging", wait,
           gravity ? " (gravity solve)" : "");
}

/* Processes: who, where, alive; after a normal end a silent process has
 * ended, not failed. Then their traffic. 76 and 63 columns. */
static void draw_procs(const monitor *m, int64_t now)
{
    printf("%-9s %-9s %-17s %7s %-8s %7s %5s %7s\n", "process", "role", "plugin", "pid", "host", "last hb",
           "step", "step s");
    for (int i = 0; i < m->np; i++) {
        const proc_view *p = &m->p[i];
        char plugin[128], hb[16];
        snprintf(plugin, sizeof plugin, "%s%s%s", p->plugin, p->version[0] ? " " : "", p->version);
        double ago = p->seen_us ? (double)(now - p->seen_us) / 1e6 : -1;
        if (ago > 3)
            snprintf(hb, sizeof hb, "%s", m->ended == BCT_STEP_T_END ? "ended" : "SILENT");
        else
            snprintf(hb, sizeof hb, "%5.1f s", ago);
        printf("%-9.9s %-9.9s %-17.17s %7d %-8.8s %7s %5d %7.3f\n", p->name, p->role, plugin, p->pid, p->host, hb,
               p->step, p->step_wall);
    }
    printf("\n%-9s %7s %10s %10s %6s %7s %8s\n", "process", "msg/s", "sent", "received", "lost", "resends",
           "rejected");
    for (int i = 0; i < m->np; i++) {
        const proc_view *p = &m->p[i];
        printf("%-9.9s %7.1f %10lld %10lld %6lld %7lld %8lld\n", p->name, p->rate, (long long)p->sent,
               (long long)p->received, (long long)p->lost, (long long)(p->asked + p->served),
               (long long)p->rejected);
    }
}

static void draw(monitor *m)
{
    int64_t now = bct_now_us();
    if (m->tty)
        printf("\033[H\033[2J");
    printf("bct monitor   run %.60s\n\n", m->run_id[0] ? m->run_id : "(waiting for a run)");
    draw_cavity(m);
    if (m->np || m->began || m->ended) {
        draw_status(m);
        printf("\n");
        draw_procs(m, now);
    }
    fflush(stdout);
}

static int join_netns(const char *pid)
{
    char path[64];
    snprintf(path, sizeof path, "/proc/%s/ns/net", pid);
    int fd = open(path, O_RDONLY);
    if (fd < 0 || setns(fd, CLONE_NEWNET) != 0) {
        fprintf(stderr, "bct monitor: cannot join the network namespace of pid %s (%s): is it a "
                "running 'bct run', and are you root?\n", pid, path);
        return -1;
    }
    close(fd);
    return 0;
}

/* Record mode: the series of a growing record, refreshed every second. */
static int follow_record(const char *path, int once)
{
    bct_error err = {0};
    bct_record_reader *rd = bct_record_open(path, &err);
    if (!rd) {
        fprintf(stderr, "bct monitor: %s\n", err.msg);
        return 1;
    }
    monitor m;
    memset(&m, 0, sizeof m);
    m.tty = isatty(1) && !once;
    snprintf(m.run_id, sizeof m.run_id, "%s (record %s)", bct_record_reader_meta(rd)->run_id, path);
    snprintf(m.strain_unit, sizeof m.strain_unit, "%s", bct_record_reader_field_raw_unit(rd, "strain_energy"));
    for (;;) {
        size_t n;
        const bct_record_row *rows = bct_record_reader_rows(rd, &n);
        m.nhist = 0;
        for (size_t i = 0; i < n; i++) {
            bct_cavity_t c = {.volume_mm3 = rows[i].volume_mm3, .n = rows[i].closed ? 0 : 1};
            memcpy(c.centroid_mm, rows[i].centroid_mm, sizeof c.centroid_mm);
            memcpy(c.diameters_mm, rows[i].diameters_mm, sizeof c.diameters_mm);
            m.strain_max = rows[i].strain_max;
            m.have_strain = 1;
            on_cavity(&m, &c, rows[i].step, rows[i].t_days);
        }
        draw(&m);
        if (once || bct_record_reader_complete(rd) || bct_proc_stop)
            break;
        sleep(1);
        if (bct_record_reader_refresh(rd, &err)) {
            fprintf(stderr, "bct monitor: %s\n", err.msg);
            break;
        }
    }
    bct_record_reader_close(rd);
    return 0;
}

int main(int argc, char **argv)
{
    const char *netns = NULL, *run_id = "*", *record = NULL;
    int once = 0, exit_on_end = 0;
    const GOptionEntry entries[] = {
        {"netns", 0, 0, G_OPTION_ARG_FILENAME, &netns, NULL, NULL},
        {"run-id", 0, 0, G_OPTION_ARG_FILENAME, &run_id, NULL, NULL},
        {"record", 0, 0, G_OPTION_ARG_FILENAME, &record, NULL, NULL},
        {"once", 0, 0, G_OPTION_ARG_NONE, &once, NULL, NULL},
        {"exit-on-end", 0, 0, G_OPTION_ARG_NONE, &exit_on_end, NULL, NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    bct_cli cli = {.name = "bct monitor", .usage = usage, .entries = entries};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    bct_proc_signals();
    if (record)
        return follow_record(record, once);
    if (netns && join_netns(netns))
        return 2;
    bct_error err = {0};
    bct_bus_options o = {.run_id = run_id, .name = "monitor", .role = "monitor", .heartbeat_ms = 0};
    bct_bus *bus = bct_bus_create(&o, &err);
    if (!bus) {
        fprintf(stderr, "bct monitor: %s\n", err.msg);
        return 2;
    }
    bct_bus_subscribe(bus, BCT_CH_HELLO, BCT_MSG_HELLO);
    bct_bus_subscribe(bus, BCT_CH_HEARTBEAT, BCT_MSG_HEARTBEAT);
    bct_bus_subscribe(bus, BCT_CH_STEP, BCT_MSG_STEP);
    bct_bus_subscribe(bus, BCT_CH_DONE, BCT_MSG_DONE);
    bct_bus_subscribe(bus, BCT_CH_CAVITY, BCT_MSG_CAVITY);
    bct_bus_subscribe(bus, BCT_CH_STRAIN, BCT_MSG_GRID);
    monitor m;
    memset(&m, 0, sizeof m);
    m.tty = isatty(1) && !once;
    int64_t start = bct_now_us(), last_draw = 0;
    if (m.tty)
        fcntl(0, F_SETFL, fcntl(0, F_GETFL) | O_NONBLOCK);
    while (!bct_proc_stop) {
        bct_bus_msg *msg = bct_bus_next(bus, 50);
        if (msg) {
            on_message(&m, msg);
            bct_bus_msg_destroy(msg);
        }
        int64_t now = bct_now_us();
        if (once && now - start > 2000000)
            break;
        if (!once && now - last_draw > 500000) {
            draw(&m);
            last_draw = now;
        }
        char c;
        if (m.tty && read(0, &c, 1) == 1 && (c == 'q' || c == 'Q'))
            break;
        if (exit_on_end && m.ended && now - last_draw < 600000 && last_draw)
            break;
    }
    draw(&m);
    bct_bus_destroy(bus);
    return 0;
}
