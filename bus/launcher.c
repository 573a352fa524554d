/* launcher.c - `bct`, the command a researcher types.
 *
 *   bct run CONFIG [--set section.key=value ...]   run a coupled simulation
 *   bct plot | info | compare | ...                 tools on records
 *
 * `bct run` validates the whole config, creates a private network namespace
 * (DESIGN section 10: LCM multicast never leaves this machine's loopback),
 * starts the logger, one bct-component per role and the scheduler as child
 * processes, forwards Ctrl-C/SIGTERM/SIGHUP to the scheduler as an orderly
 * ABORT, watches the scheduler's heartbeat and every child's pid (a death
 * aborts the run at once, naming it), and never leaves a child behind:
 * children die with the launcher (PR_SET_PDEATHSIG) and are killed after a
 * grace period otherwise. */
#include <errno.h>
#include <glib.h>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "checkpoint.h"
#include "cli_opts.h"
#include "config.h"
#include "inproc.h"
#include "plugin_load.h"
#include "proc.h"
#include "record.h"
#include "replay.h"
#include "runfiles.h"
#include "runlock.h"
#include "solo.h"

#define MAX_CHILD 8

typedef struct child {
    const char *what;           /* "scheduler", "healing", "logger" */
    pid_t pid;
    int status;
    int exited;
    int service;                /* runs until told to stop (lcm-logger) */
    int role;                   /* model role, -1 for the others */
    int restarts;
    int64_t exited_us;          /* when it was reaped (bct_now_us) */
    long maxrss_kb;             /* peak resident memory (wait4) */
} child;

static volatile sig_atomic_t got_signal;
static char bindir[1024];
/* The run's lock (runlock.h), owned by this process from the moment the
 * run's paths are known until exit (release_lock, atexit), whichever of
 * cmd_run's returns is taken. */
static bct_runlock *run_lock;
/* bct replay: the record played back (never an output) and the replay's
 * config text, which cmd_run loads and writes as the new run's NAME-ID.ini. */
static const char *replay_input;
static char *replay_text;

static void release_lock(void)
{
    bct_runlock_destroy(run_lock);
    run_lock = NULL;
}

static void on_signal(int sig)
{
    got_signal = sig;
}

static void usage_main(FILE *f)
{
    fprintf(f,
        "bct - breast conservative therapy healing, as a co-simulation over LCM\n"
        "\n"
        "usage: bct COMMAND [ARGS]   (bct help COMMAND, or bct COMMAND --help: its usage)\n"
        "       bct --version\n"
        "\n"
        "commands:\n"
        "  run CONFIG      run a coupled simulation\n"
        "  replay RECORD   play a recorded run back, or re-run another healing model\n"
        "                  against its recorded mechanics\n"
        "  check CONFIG    validate a config and its plugins without running\n"
        "  monitor         live view of a running coupling (or of a growing record)\n"
        "  info RECORD     summary of a recorded run (--verify: every dataset checked)\n"
        "  plot RECORD     figures of a recorded run (PNG, PDF or SVG)\n"
        "  compare A B     two records side by side: volume, diameters, centroid, closure\n"
        "  synth           a synthetic measured series with a hidden effect\n"
        "  fit             calibrate the healing model to a measured series\n"
        "  diagnose        name the mechanism a measured series says the model lacks\n"
        "                  (--cohort DIR: many patients' series, on MPI ranks)\n"
        "  surface         compare MODEL SCAN: a surface scan registered to the model's skin;\n"
        "                  synth, diagnose: synthetic scans, the cause of the misfit\n"
        "  help [COMMAND]  this text, or COMMAND's usage\n"
        "\n"
        "example:\n"
        "  bct run examples/default.ini --set run.seed=7\n"
        "  bct info default-*.h5\n");
}

static void usage_run(FILE *f)
{
    fprintf(f,
        "usage: bct run CONFIG [options]\n"
        "\n"
        "Runs the coupled simulation CONFIG describes: the scheduler, one process per\n"
        "[mechanics]/[tgf]/[healing] section and the HDF5 logger, talking LCM inside\n"
        "a private network namespace. Prints a progress line; Ctrl-C aborts cleanly.\n"
        "The record goes to [run] output (default: .) as NAME-RUNID.h5, with the\n"
        "effective config beside it as NAME-RUNID.ini.\n"
        "\n"
        "options:\n"
        "  -s, --set section.key=value  override a config key (repeatable)\n"
        "  --run-id ID               run id (default: NAME-<time>-<pid>): 1 to 100 characters\n"
        "                            of [A-Za-z0-9._-], not starting with '.'\n"
        "  -o, --output DIR          where the record goes (overrides [run] output)\n"
        "  --host-network            use the host network (multi-host runs) instead of\n"
        "                            a private namespace; honours LCM_DEFAULT_URL\n"
        "  --force                   replace an existing record and config (never while\n"
        "                            another run holds RUNID.lock beside them)\n"
        "  --resume RECORD.h5        continue a stopped or killed run from its newest\n"
        "                            checkpoint, into the same record (no CONFIG)\n"
        "  --monitor                 show the live monitor in place of the progress line\n"
        "  --in-process              run every plugin in this one process, no bus\n"
        "                            (same schedule and record; for checks and debugging)\n"
        "  --opt=value works as --opt value; -h, --help this text; --version\n"
        "\n"
        "exit codes: 0 run ended (closed, max_steps, max_days), 1 aborted (a component\n"
        "failed, fell silent or died), 2 bad config or plugin, 3 the scheduler died or\n"
        "fell silent, 130 interrupted (SIGINT, SIGTERM, SIGHUP).\n"
        "\n"
        "example:\n"
        "  bct run examples/ca-nostress.ini --set run.seed=3 --set domain.nx=40\n");
}

static int find_bindir(void)
{
    ssize_t n = readlink("/proc/self/exe", bindir, sizeof bindir - 1);
    if (n <= 0)
        return -1;
    bindir[n] = 0;
    char *slash = strrchr(bindir, '/');
    if (slash)
        *slash = 0;
    return 0;
}

/* Runs a short command and waits for it; returns its exit status. */
static int run_cmd(char *const argv[])
{
    pid_t pid = fork();
    if (pid == 0) {
        int fd = open("/dev/null", O_WRONLY);
        if (fd >= 0)
            dup2(fd, 2);
        execvp(argv[0], argv);
        _exit(127);
    }
    int st = 0;
    waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int write_map(const char *path, const char *text)
{
    int fd = open(path, O_WRONLY);
    if (fd < 0)
        return -1;
    ssize_t n = write(fd, text, strlen(text));
    close(fd);
    return n == (ssize_t)strlen(text) ? 0 : -1;
}

/* A network namespace of our own with multicast on loopback (DESIGN 10). */
static int private_network(void)
{
    if (geteuid() == 0) {
        if (unshare(CLONE_NEWNET) != 0) {
            fprintf(stderr, "bct: unshare(CLONE_NEWNET): %s\n", strerror(errno));
            return -1;
        }
    } else {
        uid_t uid = geteuid();
        gid_t gid = getegid();
        char map[64];
        if (unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) {
            fprintf(stderr, "bct: cannot create a private network namespace (%s); "
                    "run as root, enable user namespaces, or use --host-network\n", strerror(errno));
            return -1;
        }
        snprintf(map, sizeof map, "0 %u 1", (unsigned)uid);
        write_map("/proc/self/uid_map", map);
        write_map("/proc/self/setgroups", "deny");
        snprintf(map, sizeof map, "0 %u 1", (unsigned)gid);
        write_map("/proc/self/gid_map", map);
    }
    char *up[] = {"ip", "link", "set", "lo", "up", NULL};
    char *mc[] = {"ip", "link", "set", "lo", "multicast", "on", NULL};
    char *rt[] = {"ip", "route", "add", "224.0.0.0/4", "dev", "lo", NULL};
    if (run_cmd(up) || run_cmd(mc) || run_cmd(rt)) {
        fprintf(stderr, "bct: could not set up loopback multicast in the namespace "
                "(is iproute2's 'ip' installed?)\n");
        return -1;
    }
    return 0;
}

/* Starts prog from our own directory, or from PATH when prog has a '-' prefix
 * "lcm-" (LCM's own tools). */
static pid_t spawn(const char *prog, char *const args[])
{
    char path[1200];
    if (strncmp(prog, "lcm-", 4) == 0)
        snprintf(path, sizeof path, "/usr/bin/%s", prog);
    else
        snprintf(path, sizeof path, "%s/%s", bindir, prog);
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid == 0) {
        /* Own process group: the terminal's Ctrl-C reaches the launcher only,
         * which turns it into an orderly abort. Die with the launcher. */
        setpgid(0, 0);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(1);
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        /* Not the launcher's LCM sockets: a restarted component would hold
         * a multicast socket nobody reads. */
        for (int fd = 3; fd < 1024; fd++)
            close(fd);
        execv(path, args);
        fprintf(stderr, "bct: cannot start %s: %s\n", path, strerror(errno));
        _exit(127);
    }
    return pid;
}

/* The monitor shares the terminal: same process group, so q and Ctrl-C work. */
static pid_t spawn_monitor(char *const args[])
{
    char path[1200];
    snprintf(path, sizeof path, "%s/bct-monitor", bindir);
    pid_t pid = fork();
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        execv(path, args);
        _exit(127);
    }
    return pid;
}

static int all_exited(child *c, int n)
{
    for (int i = 0; i < n; i++)
        if (!c[i].exited)
            return 0;
    return 1;
}

static void reap(child *c, int n, int block)
{
    int st;
    pid_t pid;
    struct rusage ru;
    while ((pid = wait4(-1, &st, block ? 0 : WNOHANG, &ru)) > 0) {
        for (int i = 0; i < n; i++)
            if (c[i].pid == pid) {
                c[i].exited = 1;
                c[i].status = st;
                c[i].exited_us = bct_now_us();
                if (ru.ru_maxrss > c[i].maxrss_kb)
                    c[i].maxrss_kb = ru.ru_maxrss;
            }
        block = 0;
    }
}

static void memory_summary(const child *c, int n)
{
    fprintf(stderr, "bct: peak memory:");
    for (int i = 0; i < n; i++)
        fprintf(stderr, " %s %.1f MB%s", c[i].what, c[i].maxrss_kb / 1024.0, i + 1 < n ? "," : "\n");
}

static void kill_all(child *c, int n, int sig)
{
    for (int i = 0; i < n; i++)
        if (!c[i].exited)
            kill(c[i].pid, sig);
}

/* Waits for all children up to grace_s, then SIGTERM, then SIGKILL. */
static void wind_down(child *c, int n, double grace_s)
{
    for (int pass = 0; pass < 3 && !all_exited(c, n); pass++) {
        struct timespec t0, t;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        do {
            reap(c, n, 0);
            usleep(10000);
            clock_gettime(CLOCK_MONOTONIC, &t);
        } while (!all_exited(c, n) && (t.tv_sec - t0.tv_sec) + (t.tv_nsec - t0.tv_nsec) / 1e9 < grace_s);
        if (!all_exited(c, n))
            kill_all(c, n, pass == 0 ? SIGTERM : SIGKILL);
    }
    while (!all_exited(c, n))
        reap(c, n, 1);
}

static int exit_code(const child *c)
{
    if (WIFEXITED(c->status))
        return WEXITSTATUS(c->status);
    return 128 + (WIFSIGNALED(c->status) ? WTERMSIG(c->status) : 0);
}

/* How a child ended, for messages: "signal 9" or "exit code 130". */
static void died_how(const child *c, char *buf, size_t n)
{
    if (WIFSIGNALED(c->status))
        snprintf(buf, n, "signal %d", WTERMSIG(c->status));
    else
        snprintf(buf, n, "exit code %d", exit_code(c));
}

/* "component 'healing' (pid 12)", "the logger (pid 13)", ... */
static void child_name(const child *c, char *buf, size_t n)
{
    if (c->role >= 0)
        snprintf(buf, n, "component '%s' (pid %d)", c->what, (int)c->pid);
    else
        snprintf(buf, n, "the %s (pid %d)", c->what, (int)c->pid);
}

/* What the launcher hears on the bus: the scheduler's heartbeats, because
 * the scheduler is watched like every other process (a stopped scheduler
 * used to hang bct run for as long as it stayed stopped), and the END or
 * ABORT after which children are expected to exit. */
typedef struct watch {
    bct_bus *bus;               /* NULL when the bus could not be opened */
    int ending;                 /* END or ABORT seen */
    int32_t sched_step;         /* last step the scheduler finished */
    int64_t start_us;
} watch;

static void watch_open(watch *w, const bct_config *cfg, const char *run_id)
{
    bct_bus_options o;
    bct_error err = {0};
    memset(w, 0, sizeof *w);
    w->sched_step = -1;
    w->start_us = bct_now_us();
    bct_proc_bus_options(cfg, run_id, "launcher", "launcher", &o);
    o.heartbeat_ms = 0; /* nobody watches the launcher: its children die with it */
    w->bus = bct_bus_create(&o, &err);
    if (!w->bus) {
        fprintf(stderr, "bct: %s; the scheduler is watched by its pid only\n", err.msg);
        return;
    }
    bct_bus_subscribe(w->bus, BCT_CH_HEARTBEAT, BCT_MSG_HEARTBEAT);
    bct_bus_subscribe(w->bus, BCT_CH_STEP, BCT_MSG_STEP);
}

static void watch_drain(watch *w)
{
    bct_bus_msg *m;
    while (w->bus && (m = bct_bus_next(w->bus, 0))) {
        if (m->type == BCT_MSG_STEP) {
            int8_t phase = ((bct_step_t *)m->msg)->phase;
            w->ending |= phase == BCT_STEP_T_END || phase == BCT_STEP_T_ABORT;
        } else if (m->type == BCT_MSG_HEARTBEAT && !strcmp(((bct_heartbeat_t *)m->msg)->name, "scheduler")) {
            w->sched_step = ((bct_heartbeat_t *)m->msg)->step;
        }
        bct_bus_msg_destroy(m);
    }
}

/* How long the scheduler has been silent when that is longer than its limit
 * (startup_timeout_s before its first heartbeat, heartbeat_timeout_s after),
 * else 0. *limit gets the limit. */
static double sched_silent(const watch *w, const bct_config *cfg, double *limit)
{
    if (!w->bus)
        return 0;
    int64_t seen = bct_bus_last_seen(w->bus, "scheduler");
    double silent = (double)(bct_now_us() - (seen ? seen : w->start_us)) / 1e6;
    *limit = seen ? cfg->heartbeat_timeout_s : cfg->startup_timeout_s;
    return silent > *limit ? silent : 0;
}

/* Sends the ABORT the scheduler would send, three times like its own: every
 * component and the logger obey it at once (the logger closes the record),
 * and a living scheduler aborts too, naming the reason. */
static void watch_abort(watch *w, const char *reason)
{
    fprintf(stderr, "%sbct: %s; aborting the run\n", isatty(2) ? "\n" : "", reason);
    if (!w->bus)
        return;
    bct_step_t m = {.step = w->sched_step + 1, .phase = BCT_STEP_T_ABORT, .reason = (char *)reason,
                    .strain_step = -1, .tgf_step = -1, .cavity_step = -1};
    for (int i = 0; i < 3; i++) {
        bct_bus_publish_step(w->bus, &m);
        usleep(20000);
    }
    w->ending = 1;
}

typedef struct run_opts {
    const char *config, *run_id, *output;
    const char *sets[64];
    int nsets, host_network, force, in_process, monitor;
    const char *resume;         /* --resume RECORD */
    char resume_ini[1200];
} run_opts;

/* The command whose options parse_run reads: bct run, or bct check
 * (cmd_check sets them), for messages and -h. */
static const char *run_name = "bct run";
static void (*run_usage)(FILE *f) = usage_run;

#define RUN_NOPTS 8

/* run's options, storing into o (and the --set values into *sets). */
static void run_entries(run_opts *o, char ***sets, GOptionEntry e[RUN_NOPTS + 1])
{
    const GOptionEntry all[RUN_NOPTS + 1] = {
        {"set", 's', 0, G_OPTION_ARG_FILENAME_ARRAY, sets, NULL, NULL},
        {"run-id", 0, 0, G_OPTION_ARG_FILENAME, &o->run_id, NULL, NULL},
        {"output", 'o', 0, G_OPTION_ARG_FILENAME, &o->output, NULL, NULL},
        {"host-network", 0, 0, G_OPTION_ARG_NONE, &o->host_network, NULL, NULL},
        {"force", 0, 0, G_OPTION_ARG_NONE, &o->force, NULL, NULL},
        {"resume", 0, 0, G_OPTION_ARG_FILENAME, &o->resume, NULL, NULL},
        {"monitor", 0, 0, G_OPTION_ARG_NONE, &o->monitor, NULL, NULL},
        {"in-process", 0, 0, G_OPTION_ARG_NONE, &o->in_process, NULL, NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    memcpy(e, all, sizeof all);
}

/* Fills o from run's (or check's) arguments; -h and --version print and
 * exit 0. 0, or -1 after a message. */
static int parse_run(int argc, char **argv, run_opts *o)
{
    char **sets = NULL, **ops;
    int nops;
    GOptionEntry entries[RUN_NOPTS + 1];
    run_entries(o, &sets, entries);
    bct_cli cli = {.name = run_name, .usage = run_usage, .entries = entries, .max_operands = 1};
    int rc = bct_cli_parse(&cli, argc, argv, &nops, &ops);
    if (rc == 0)
        exit(0);
    if (rc > 0 || bct_cli_append(&cli, "--set", sets, o->sets, 64, &o->nsets))
        return -1;
    o->config = nops ? ops[0] : NULL;
    if (o->resume) {
        /* A resumed run is the recorded run: its own effective config, no changes. */
        size_t n = strlen(o->resume);
        if (o->config || o->nsets || o->run_id || o->output || n < 4 || strcmp(o->resume + n - 3, ".h5")) {
            fprintf(stderr, "bct run --resume RECORD.h5 takes no CONFIG, --set, --run-id or --output: "
                    "it continues the recorded run as it was configured\n");
            return -1;
        }
        snprintf(o->resume_ini, sizeof o->resume_ini, "%.*s.ini", (int)(n - 3), o->resume);
        o->config = o->resume_ini;
    }
    if (!o->config) {
        run_usage(stderr);
        return -1;
    }
    return 0;
}

/* 1 when every role of c has an intact checkpoint of step s; names each bad
 * one (missing is not named: a role may not have reached s). */
static int intact_everywhere(const bct_config *c, const char *ckdir, int32_t s)
{
    int all = 1;
    for (int r = 0; r < BCT_NROLES; r++) {
        bct_error err = {0};
        if (!c->role[r].present)
            continue;
        if (!bct_checkpoint_exists(ckdir, bct_role_names[r], s))
            all = 0;
        else if (bct_checkpoint_verify(ckdir, bct_role_names[r], s, &err)) {
            fprintf(stderr, "bct: --resume: not using %s\n", err.msg);
            all = 0;
        }
    }
    return all;
}

/* The step to resume RECORD from: the newest intact checkpoint that every
 * role of c has, at or before the record's last step, verified before the
 * logger truncates anything; -1 (said) when there is none: the run starts
 * again from step 0. A record that cannot be read (a kill while the logger
 * created it) keeps no step: it is moved aside, not overwritten. -2 when
 * even that fails. */
static int32_t resume_step(const bct_config *c, const char *record, const char *ckdir)
{
    bct_error err = {0};
    int32_t last = -1;
    char aside[1400];
    bct_record_reader *rd = bct_record_open(record, &err);
    int readable = rd != NULL;
    if (rd) {
        last = bct_record_reader_last_step(rd);
        bct_record_reader_close(rd);
    } else if (access(record, F_OK) == 0) {
        snprintf(aside, sizeof aside, "%s.unreadable", record);
        if (rename(record, aside) != 0) {
            fprintf(stderr, "bct: --resume: %s; cannot move it to %s: %s\n", err.msg, aside, strerror(errno));
            return -2;
        }
        fprintf(stderr, "bct: --resume: %s; moved to %s\n", err.msg, aside);
    }
    for (int32_t s = last; c->checkpoint_every > 0 && s >= 0; s--) {
        if (s % c->checkpoint_every == 0 && intact_everywhere(c, ckdir, s)) {
            fprintf(stderr, "bct: resuming %s from the checkpoint of step %d (record had %d steps)\n", record, s,
                    last + 1);
            return s;
        }
    }
    fprintf(stderr, "bct: --resume: no intact checkpoint in %s that every role has at or before step %d "
            "(record %s); starting again from step 0\n", ckdir, last, readable ? "read" : "missing or unreadable");
    return -1;
}

/* Every plugin must load with the right role and ABI before anything starts. */
static int check_plugins(const bct_config *c)
{
    for (int r = 0; r < BCT_NROLES; r++) {
        if (!c->role[r].present)
            continue;
        bct_loaded_plugin lp;
        bct_error err = {0};
        if (bct_plugin_open(c->role[r].plugin, bct_role_names[r], &lp, &err)) {
            fprintf(stderr, "bct: %s: [%s] plugin = %s: %s\n", c->file, bct_role_names[r],
                    c->role[r].plugin, err.msg);
            return -1;
        }
        bct_plugin_close(&lp);
    }
    return 0;
}

/* Starts prog with --config, the --set overrides, --run-id, [--role role]
 * and nextra extra arguments. */
static pid_t spawn_proc(const char *prog, const run_opts *o, const char *run_id, const char *role,
                        char *const *extra, int nextra)
{
    char *args[2 * 64 + 20];
    int a = 0;
    args[a++] = (char *)prog;
    args[a++] = "--config";
    args[a++] = (char *)o->config;
    for (int i = 0; i < o->nsets; i++) {
        args[a++] = "--set";
        args[a++] = (char *)o->sets[i];
    }
    args[a++] = "--run-id";
    args[a++] = (char *)run_id;
    if (role) {
        args[a++] = "--role";
        args[a++] = (char *)role;
    }
    for (int i = 0; i < nextra; i++)
        args[a++] = extra[i];
    args[a] = NULL;
    return spawn(prog, args);
}

/* The launcher's view of a run on the bus while the scheduler lives. */
typedef struct supervisor {
    child *ch;
    int n, isched;
    const bct_config *cfg;
    const run_opts *o;
    const char *run_id;
    char **ckargs;
    int nck;
    watch w;
    int acted;                  /* the run is being stopped: a signal forwarded or an abort sent */
    int sched_killed;           /* by the watchdog */
    int rc;
} supervisor;

/* Ctrl-C, SIGTERM or SIGHUP: the scheduler aborts the run in order. */
static void forward_signal(supervisor *s)
{
    fprintf(stderr, "\nbct: %s: aborting the run\n", strsignal(got_signal));
    kill(s->ch[s->isched].pid, SIGTERM);
    s->acted = 1;
}

/* A child that died while the run goes on aborts it at once, naming it,
 * instead of at the scheduler's heartbeat timeout. Its exit is believed
 * 200 ms after it, so that an END or ABORT it obeyed has reached us too. */
static void child_died(supervisor *s, child *c)
{
    /* Exit code 3: it found the scheduler silent, which check_scheduler names. */
    if (c->service || s->w.ending || exit_code(c) == 0 || exit_code(c) == 3 || bct_now_us() - c->exited_us < 200000)
        return;
    char name[96], how[32], reason[192];
    child_name(c, name, sizeof name);
    died_how(c, how, sizeof how);
    snprintf(reason, sizeof reason, "%s died (%s)", name, how);
    watch_abort(&s->w, reason);
    if (!s->w.bus)
        kill(s->ch[s->isched].pid, SIGTERM); /* no bus: the scheduler stops on a signal instead */
    s->acted = 1;
    s->rc = 1;
}

/* A component that dies before the run starts (bad parameters) ends it;
 * one that dies later is started again from its checkpoint when
 * [run] restart = yes (the scheduler rolls every process back); any other
 * death aborts the run. */
static void check_children(supervisor *s)
{
    for (int i = 0; i < s->n && !s->acted; i++) {
        child *c = &s->ch[i];
        char how[32];
        if (i == s->isched || !c->exited)
            continue;
        died_how(c, how, sizeof how);
        if (exit_code(c) == 2 && !c->restarts) {
            fprintf(stderr, "bct: %s could not start (see above); stopping the run\n", c->what);
            kill(s->ch[s->isched].pid, SIGTERM);
            s->acted = 1;
            s->rc = 2;
        } else if (s->cfg->restart && c->role >= 0 && c->restarts < 3 && exit_code(c) != 0) {
            fprintf(stderr, "bct: %s (pid %d) died (%s); restarting it from its last checkpoint\n",
                    c->what, (int)c->pid, how);
            c->exited = 0;
            c->restarts++;
            c->pid = spawn_proc("bct-component", s->o, s->run_id, bct_role_names[c->role], s->ckargs, s->nck + 1);
        } else {
            child_died(s, c);
        }
    }
}

/* 1 when pid is stopped (SIGSTOP, a debugger): state T or t in /proc/PID/stat. */
static int proc_stopped(pid_t pid)
{
    char path[64], buf[512];
    snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f)
        fclose(f);
    buf[n] = 0;
    const char *paren = strrchr(buf, ')'); /* the command name may hold spaces */
    return paren && paren[1] == ' ' && (paren[2] == 'T' || paren[2] == 't');
}

/* A stopped or hung scheduler can no longer end the run: abort it in its
 * stead and kill it (SIGKILL: a stopped process takes no other signal).
 * Silence alone is not proof: heavy datagram loss (85% in framework.e2e.loss)
 * silences a running scheduler too, and it names the loss itself when it
 * aborts. So a stopped one is acted on at the timeout, a running one (its
 * heartbeats come from the bus thread, whatever its main loop does) only
 * after four timeouts. */
static void check_scheduler(supervisor *s)
{
    child *sc = &s->ch[s->isched];
    double limit, silent = sched_silent(&s->w, s->cfg, &limit);
    if (sc->exited || s->sched_killed || silent == 0)
        return;
    if (!proc_stopped(sc->pid) && silent < 4 * limit)
        return;
    char reason[192];
    snprintf(reason, sizeof reason, "the scheduler (pid %d) silent for %.1f s (timeout %.1f s)", (int)sc->pid,
             silent, limit);
    watch_abort(&s->w, reason);
    kill(sc->pid, SIGKILL);
    s->sched_killed = s->acted = 1;
    s->rc = 3;
}

/* The scheduler killed by a signal left the run without its ABORT. */
static void check_sched_exit(supervisor *s)
{
    child *sc = &s->ch[s->isched];
    if (s->sched_killed || !WIFSIGNALED(sc->status))
        return;
    char how[32], reason[192];
    died_how(sc, how, sizeof how);
    snprintf(reason, sizeof reason, "the scheduler (pid %d) died (%s)", (int)sc->pid, how);
    watch_abort(&s->w, reason);
    s->rc = 3;
}

/* Watches every child until the scheduler exits; returns the exit code the
 * launcher decided on, 0 when the scheduler's own code stands. */
static int supervise(supervisor *s)
{
    watch_open(&s->w, s->cfg, s->run_id);
    while (!s->ch[s->isched].exited) {
        reap(s->ch, s->n, 0);
        watch_drain(&s->w);
        if (got_signal && !s->acted)
            forward_signal(s);
        check_scheduler(s);
        check_children(s);
        usleep(20000);
    }
    check_sched_exit(s);
    bct_bus_destroy(s->w.bus);
    return s->rc;
}

/* Parses run's arguments, loads the config and checks its plugins: NULL
 * after printing what is wrong. */
static bct_config *load_run(int argc, char **argv, run_opts *o)
{
    bct_error err = {0};
    memset(o, 0, sizeof *o);
    if (parse_run(argc, argv, o))
        return NULL;
    bct_config *cfg = replay_text ? bct_config_load(NULL, replay_text, o->sets, o->nsets, &err)
                                  : bct_config_load(o->config, NULL, o->sets, o->nsets, &err);
    if (!cfg) {
        fprintf(stderr, "bct: %s\n", err.msg);
        return NULL;
    }
    if (replay_text) { /* name the replay's config after its record in messages */
        free(cfg->file);
        cfg->file = strdup(o->config);
    }
    if (check_plugins(cfg)) {
        bct_config_destroy(cfg);
        return NULL;
    }
    return cfg;
}

/* The run id into id (n > NAME_MAX): the resumed record's file name, or
 * --run-id, or NAME-<time>-<pid>; a new run's id must follow the rule of
 * runfiles.h (it names files in the output directory). -1 after a message. */
static int make_run_id(const run_opts *o, const bct_config *cfg, char *id, size_t n)
{
    bct_error err = {0};
    if (o->resume) {
        const char *slash = strrchr(o->resume, '/'), *name = slash ? slash + 1 : o->resume;
        snprintf(id, n, "%.*s", (int)strlen(name) - 3, name);
        return 0;
    }
    const char *candidate = o->run_id;
    char made[256];
    if (!candidate) {
        time_t now = time(NULL);
        struct tm tm;
        char stamp[32];
        gmtime_r(&now, &tm);
        strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
        snprintf(made, sizeof made, "%.200s-%s-%d", cfg->name, stamp, (int)getpid());
        candidate = made;
    }
    if (bct_run_id_check(candidate, &err)) {
        fprintf(stderr, "bct: %s%s\n", o->run_id ? "--run-id: " : "[run] name makes ", err.msg);
        return -1;
    }
    snprintf(id, n, "%s", candidate);
    return 0;
}

/* Takes the run's lock (held until exit) and refuses what would make an
 * input an output or overwrite files without --force. 0, or -1 after a
 * message. Nothing of the run is opened for writing before this. */
static int claim_outputs(const run_opts *o, const char *base, const char *ini, const char *rec)
{
    bct_error err = {0};
    if (!(run_lock = bct_runlock_create(base, &err))) {
        fprintf(stderr, "bct: %s\n", err.msg);
        return -1;
    }
    atexit(release_lock);
    const char *inputs[] = {replay_input, o->resume ? NULL : o->config};
    for (int i = 0; i < 2; i++)
        if (inputs[i] && (bct_same_file(inputs[i], rec) || bct_same_file(inputs[i], ini))) {
            fprintf(stderr, "bct: %s is an input of this run and would be one of its outputs (%s, %s); "
                    "use another --run-id or --output\n", inputs[i], rec, ini);
            return -1;
        }
    if (!o->force && !o->resume && (bct_path_taken(rec) || bct_path_taken(ini))) {
        fprintf(stderr, "bct: %s exists; not overwriting it (use --force or another --run-id)\n",
                bct_path_taken(rec) ? rec : ini);
        return -1;
    }
    return 0;
}

/* The files of one run, all OUTPUT/ID.*. Owned strings: run_paths_clear. */
typedef struct run_paths {
    char *outdir, *base, *ini, *rec, *ckdir, *lcmlog;
} run_paths;

static void run_paths_clear(run_paths *p)
{
    g_free(p->outdir), g_free(p->base), g_free(p->ini), g_free(p->rec), g_free(p->ckdir), g_free(p->lcmlog);
    memset(p, 0, sizeof *p);
}

/* Creates the output directory (a resumed run's is its record's) and names
 * the run's files in it. 0, or -1 after a message. */
static int run_paths_make(const run_opts *o, const bct_config *cfg, const char *run_id, run_paths *p)
{
    p->outdir = o->resume ? g_path_get_dirname(o->resume) : g_strdup(o->output ? o->output : cfg->output);
    if (mkdir(p->outdir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "bct: [run] output = %s: %s\n", p->outdir, strerror(errno));
        return -1;
    }
    p->base = g_strdup_printf("%s/%s", p->outdir, run_id);
    p->ini = g_strdup_printf("%s.ini", p->base);
    p->rec = g_strdup_printf("%s.h5", p->base);
    p->ckdir = g_strdup_printf("%s.ckpt", p->base);
    p->lcmlog = g_strdup_printf("%s.lcmlog", p->base);
    return 0;
}

/* Everything before the first process starts: the run id, the files, the
 * lock, the effective config beside the record. 0, or -1 after a message. */
static int prepare_run(run_opts *o, const bct_config *cfg, char *run_id, size_t n, run_paths *p)
{
    if (o->resume && o->in_process) {
        fprintf(stderr, "bct: --resume runs on the bus, not --in-process\n");
        return -1;
    }
    if (make_run_id(o, cfg, run_id, n) || run_paths_make(o, cfg, run_id, p) ||
        claim_outputs(o, p->base, p->ini, p->rec))
        return -1;
    if (!o->resume) {
        char *text = bct_config_to_text(cfg);
        bct_error err = {0};
        int rc = bct_write_new_file(p->ini, text, &err);
        free(text);
        if (rc) {
            fprintf(stderr, "bct: %s\n", err.msg);
            return -1;
        }
    }
    if (replay_text)
        o->config = p->ini; /* the children read the replay's config from there */
    return 0;
}

/* Ctrl-C, SIGTERM and SIGHUP set got_signal: the run stops in order (a
 * closed terminal too, rather than by the default kill). */
static void catch_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
}

static int run_in_process(const run_opts *o, const bct_config *cfg, const char *run_id, const run_paths *p)
{
    catch_signals();
    fprintf(stderr, "bct: run %s (in-process)\n", run_id);
    int rc = bct_solo_run(cfg, run_id, p->rec, o->force, &got_signal);
    if (cfg->hdf5 && access(p->rec, F_OK) == 0)
        fprintf(stderr, "bct: record %s\n", p->rec);
    return rc;
}

/* The processes of a run on the bus, in ch (MAX_CHILD): the logger, one
 * component per role, lcm-logger, the scheduler (its index in *isched) and
 * the monitor. Children read the user's file and the same overrides, so
 * that their messages name the user's lines; the .ini beside the record is
 * the effective config for whoever re-runs it. Returns the count. */
static int spawn_run(const run_opts *o, const bct_config *cfg, const char *run_id, const run_paths *p,
                     const char *resume_arg, char **ckargs, int nck, child *ch, int *isched)
{
    int n = 0, resumed = strcmp(resume_arg, "-1") != 0;
    memset(ch, 0, MAX_CHILD * sizeof *ch);
    for (int i = 0; i < MAX_CHILD; i++)
        ch[i].role = -1;
    if (cfg->hdf5) {
        char *extra[] = {"--out", p->rec, "--resume-from", (char *)resume_arg, "--force"};
        ch[n].what = "logger";
        /* Resuming with no checkpoint is a fresh run over the old record. */
        ch[n++].pid = spawn_proc("bct-logger", o, run_id, NULL, extra, resumed ? 4 : o->force || o->resume ? 5 : 2);
    }
    for (int r = 0; r < BCT_NROLES; r++) {
        if (!cfg->role[r].present)
            continue;
        ch[n].what = bct_role_names[r];
        ch[n].role = r;
        ch[n++].pid = spawn_proc("bct-component", o, run_id, bct_role_names[r], ckargs, nck);
    }
    if (cfg->lcm_log) {
        /* LCM's own logger, so lcm-logplayer and lcm-spy work on the traffic. */
        const char *url = cfg->url && *cfg->url ? cfg->url : getenv("LCM_DEFAULT_URL") ? getenv("LCM_DEFAULT_URL")
                        : "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
        char *urlopt = g_strdup_printf("--lcm-url=%s", url);
        char *args[] = {"lcm-logger", "--quiet", "-f", urlopt, p->lcmlog, NULL};
        ch[n].what = "lcm-logger";
        ch[n].service = 1;
        ch[n++].pid = spawn("lcm-logger", args);
        g_free(urlopt);
    }
    *isched = n;
    ch[n].what = "scheduler";
    char *sextra[] = {"--resume-from", (char *)resume_arg, "--quiet"};
    int nse = o->resume ? 2 : 0;
    if (o->monitor)
        sextra[nse++] = "--quiet";
    ch[n++].pid = spawn_proc("bct-scheduler", o, run_id, NULL, sextra, nse);
    if (o->monitor) {
        char *margs[] = {"bct-monitor", "--run-id", (char *)run_id, "--exit-on-end", NULL};
        ch[n].what = "monitor";
        ch[n].service = 1;
        ch[n++].pid = spawn_monitor(margs);
    }
    return n;
}

/* After the scheduler exits: stop the services, let the rest leave, and
 * decide the exit code (the scheduler's, or 1 when another process failed). */
static int finish_run(const run_opts *o, const bct_config *cfg, const run_paths *p, child *ch, int n,
                      int isched, int rc)
{
    usleep(o->monitor ? 1000000 : 200000); /* the last END reaches lcm-logger, the monitor shows it */
    for (int i = 0; i < n; i++)
        if (ch[i].service && !ch[i].exited)
            kill(ch[i].pid, SIGINT);
    wind_down(ch, n, cfg->heartbeat_timeout_s + 3.0); /* after an ABORT they leave at once; this is the fallback */
    if (!rc)
        rc = exit_code(&ch[isched]);
    memory_summary(ch, n);
    for (int i = 0; i < n; i++)
        if (i != isched && !ch[i].service && exit_code(&ch[i]) != 0 && rc == 0) {
            fprintf(stderr, "bct: %s exited with code %d\n", ch[i].what, exit_code(&ch[i]));
            rc = 1;
        }
    if (cfg->hdf5 && access(p->rec, F_OK) == 0)
        fprintf(stderr, "bct: record %s\n", p->rec);
    if (cfg->lcm_log && access(p->lcmlog, F_OK) == 0)
        fprintf(stderr, "bct: LCM event log %s (lcm-logplayer, lcm-spy)\n", p->lcmlog);
    return rc;
}

static int run_on_bus(const run_opts *o, const bct_config *cfg, const char *run_id, const run_paths *p)
{
    if (!o->host_network && private_network())
        return 2;
    int32_t from = -1;
    if (o->resume && (from = resume_step(cfg, p->rec, p->ckdir)) < -1)
        return 2;
    if (cfg->checkpoint_every > 0 && mkdir(p->ckdir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "bct: cannot create %s: %s\n", p->ckdir, strerror(errno));
        return 2;
    }
    fprintf(stderr, "bct: run %s%s; watch it with: bct monitor%s%.0d\n", run_id,
            o->host_network ? " (host network)" : "", o->host_network ? "" : " --netns ",
            o->host_network ? 0 : (int)getpid());
    catch_signals();
    char resume_arg[16];
    snprintf(resume_arg, sizeof resume_arg, "%d", from);
    char *ckargs[] = {"--checkpoint-dir", p->ckdir, "--restore"};
    int nck = cfg->checkpoint_every > 0 ? 2 : 0, isched;
    child ch[MAX_CHILD];
    int n = spawn_run(o, cfg, run_id, p, resume_arg, ckargs, nck, ch, &isched);
    supervisor sv = {.ch = ch, .n = n, .isched = isched, .cfg = cfg, .o = o, .run_id = run_id,
                     .ckargs = ckargs, .nck = nck};
    return finish_run(o, cfg, p, ch, n, isched, supervise(&sv));
}

/* bct run CONFIG ...: exit 0 when the run ended as configured, 1 when it
 * failed or was stopped, 2 when it could not start. */
static int cmd_run(int argc, char **argv)
{
    run_opts o;
    bct_config *cfg = load_run(argc, argv, &o);
    if (!cfg)
        return 2;
    char run_id[256];
    run_paths p = {0};
    int rc = prepare_run(&o, cfg, run_id, sizeof run_id, &p) ? 2
           : o.in_process ? run_in_process(&o, cfg, run_id, &p)
                          : run_on_bus(&o, cfg, run_id, &p);
    run_paths_clear(&p);
    bct_config_destroy(cfg);
    return rc;
}

static void usage_replay(FILE *f)
{
    fprintf(f,
        "usage: bct replay RECORD [--swap healing=PLUGIN] [--speed S] [run options]\n"
        "\n"
        "Plays a recorded run back on the bus: the recorded strain-energy and TGF\n"
        "fields (and cavities) are published step by step by the playback plugins\n"
        "recorded-mechanics, recorded-tgf and recorded-healing, into a new record.\n"
        "With --swap healing=PLUGIN that healing model computes against the recorded\n"
        "mechanics and TGF streams, without re-solving them; --set healing.key=value\n"
        "sets its parameters. The same plugin and seed reproduce the recorded cavities\n"
        "bit for bit. --speed 0 (default) runs as fast as the consumers keep up, 1 at\n"
        "the recorded pace, 10 ten times faster. Other options as for 'bct run'.\n"
        "\n"
        "example:\n"
        "  bct replay out/default-1.h5 --swap healing=ca-hcp --set healing.alpha1=0\n");
}

/* What bct replay reads itself; run's options are handed on to cmd_run. */
typedef struct replay_args {
    const char *swap;           /* the healing plugin, or NULL */
    double speed;
    GPtrArray *rest;            /* run's options, as given, for cmd_run */
} replay_args;

static gboolean replay_swap(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    if (strncmp(value, "healing=", 8) != 0 || !value[8])
        return bct_cli_bad_value(error, "--swap %s: only healing=PLUGIN can be swapped", value);
    ((replay_args *)data)->swap = bct_cli_keep(value + 8);
    return TRUE;
}

static gboolean replay_speed(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    char *end;
    double v = strtod(value, &end);
    if (end == value || *end || !(v >= 0))
        return bct_cli_bad_value(error, "--speed %s: expected a factor >= 0", value);
    ((replay_args *)data)->speed = v;
    return TRUE;
}

/* One of run's options, kept in order for cmd_run to parse. */
static gboolean replay_hand_on(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    replay_args *r = data;
    g_ptr_array_add(r->rest, (char *)bct_cli_keep(name));
    if (value)
        g_ptr_array_add(r->rest, (char *)bct_cli_keep(value));
    return TRUE;
}

/* replay's options: --swap, --speed and run's, which replay_hand_on keeps. */
static void replay_entries(GOptionEntry e[RUN_NOPTS + 3])
{
    run_opts dummy;
    char **sets;
    const GOptionEntry own[2] = {
        {"swap", 0, G_OPTION_FLAG_FILENAME, G_OPTION_ARG_CALLBACK, replay_swap, NULL, NULL},
        {"speed", 0, 0, G_OPTION_ARG_CALLBACK, replay_speed, NULL, NULL},
    };
    memcpy(e, own, sizeof own);
    run_entries(&dummy, &sets, e + 2);
    for (int i = 2; i < RUN_NOPTS + 2; i++) {
        e[i].flags |= e[i].arg == G_OPTION_ARG_NONE ? G_OPTION_FLAG_NO_ARG : G_OPTION_FLAG_FILENAME;
        e[i].arg = G_OPTION_ARG_CALLBACK;
        e[i].arg_data = (void *)replay_hand_on;
    }
}

/* bct replay RECORD ...: writes the replay config beside the new record and
 * runs it as bct run would. */
static int cmd_replay(int argc, char **argv)
{
    replay_args r = {.rest = g_ptr_array_new()};
    GOptionEntry entries[RUN_NOPTS + 3];
    replay_entries(entries);
    bct_cli cli = {.name = "bct replay", .usage = usage_replay, .entries = entries, .data = &r,
                   .min_operands = 1, .max_operands = 1, .operands = "RECORD"};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc, argv, &nops, &ops);
    if (rc >= 0) {
        g_ptr_array_free(r.rest, TRUE);
        return rc;
    }
    const char *record = ops[0];
    bct_error err = {0};
    char label[1200];
    if (!(replay_text = bct_replay_config(record, r.swap, r.speed, &err))) {
        fprintf(stderr, "bct replay: %s\n", err.msg);
        g_ptr_array_free(r.rest, TRUE);
        return 2;
    }
    /* No file beside the input (its directory may be read-only): cmd_run
     * writes the config as the new run's NAME-ID.ini, under its lock. */
    replay_input = record;
    snprintf(label, sizeof label, "%s (replay config)", record);
    g_ptr_array_insert(r.rest, 0, label);
    rc = cmd_run((int)r.rest->len, (char **)r.rest->pdata);
    free(replay_text);
    replay_text = NULL;
    g_ptr_array_free(r.rest, TRUE);
    return rc;
}

/* bct TOOL ARGS -> exec bct-TOOL ARGS from the same directory. */
static int cmd_tool(const char *tool, int argc, char **argv)
{
    char path[1200], prog[64];
    snprintf(prog, sizeof prog, "bct-%s", tool);
    snprintf(path, sizeof path, "%s/%s", bindir, prog);
    char **args = calloc((size_t)argc + 2, sizeof *args);
    args[0] = prog;
    for (int i = 0; i < argc; i++)
        args[i + 1] = argv[i];
    execv(path, args);
    fprintf(stderr, "bct: '%s' is not a bct command (no %s): see bct --help\n", tool, path);
    free(args);
    return 2;
}

static void usage_check(FILE *f)
{
    fprintf(f,
        "usage: bct check CONFIG [--set section.key=value ...]\n"
        "\n"
        "Validates CONFIG (with the overrides) and loads its plugins, checking each\n"
        "one's role and ABI; starts nothing. Takes the options of 'bct run'.\n"
        "exit codes: 0 OK, 2 bad config or plugin.\n"
        "\n"
        "example:\n"
        "  bct check examples/default.ini --set healing.p_edg=0.2\n");
}

static int cmd_check(int argc, char **argv)
{
    run_name = "bct check";
    run_usage = usage_check;
    run_opts o;
    bct_config *cfg = load_run(argc, argv, &o);
    if (!cfg)
        return 2;
    /* Create and destroy every plugin with the config's parameters, so a
     * value only create() can judge is refused here, not by bct run. */
    bct_error err = {0};
    bct_inproc *ip = bct_inproc_create(cfg, &err);
    if (!ip) {
        fprintf(stderr, "bct: %s\n", err.msg);
        bct_config_destroy(cfg);
        return 2;
    }
    bct_inproc_destroy(ip);
    printf("%s: config and plugins OK (each plugin created and destroyed)\n", o.config);
    bct_config_destroy(cfg);
    return 0;
}

/* bct help [COMMAND]: the general usage, or that command's own. */
static int cmd_help(int argc, char **argv)
{
    if (argc == 0) {
        usage_main(stdout);
        return 0;
    }
    if (!strcmp(argv[0], "run"))
        usage_run(stdout);
    else if (!strcmp(argv[0], "replay"))
        usage_replay(stdout);
    else if (!strcmp(argv[0], "check"))
        usage_check(stdout);
    else if (!strcmp(argv[0], "help"))
        usage_main(stdout);
    else {
        char *help[] = {"--help"};
        return cmd_tool(argv[0], 1, help);
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (find_bindir()) {
        fprintf(stderr, "bct: cannot find my own directory\n");
        return 2;
    }
    /* bct's own options (-h, --version) stand before the command. */
    bct_cli cli = {.name = "bct", .usage = usage_main, .max_operands = -1, .stop_at_operand = 1};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (nops == 0) {
        usage_main(stderr);
        return 2;
    }
    const char *cmd = ops[0];
    if (!strcmp(cmd, "run"))
        return cmd_run(nops - 1, ops + 1);
    if (!strcmp(cmd, "replay"))
        return cmd_replay(nops - 1, ops + 1);
    if (!strcmp(cmd, "check"))
        return cmd_check(nops - 1, ops + 1);
    if (!strcmp(cmd, "help"))
        return cmd_help(nops - 1, ops + 1);
    return cmd_tool(cmd, nops - 1, ops + 1);
}
