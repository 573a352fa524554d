/* proc.c - helpers shared by bct-scheduler, bct-component and bct-logger. */
#include "proc.h"

#include "cli_opts.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

volatile int bct_proc_stop;

void bct_proc_bus_options(const bct_config *c, const char *run_id, const char *name,
                          const char *role, bct_bus_options *o)
{
    memset(o, 0, sizeof *o);
    o->url = c->url && *c->url ? c->url : NULL;
    o->run_id = run_id;
    o->name = name;
    o->role = role;
    o->history = (int)c->history;
    o->chunk_bytes = (int)c->chunk_bytes;
    o->queue_capacity = (int)c->queue_capacity;
    o->heartbeat_ms = (int)c->heartbeat_ms;
    o->pace_us = (int)c->pace_us;
}

static void on_signal(int sig)
{
    bct_proc_stop = sig;
}

void bct_proc_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL); /* the logger closes its record on a hangup too */
    signal(SIGPIPE, SIG_IGN);
}

const char *const bct_in_channel[BCT_NIN] = {BCT_CH_STRAIN, BCT_CH_TGF, BCT_CH_CAVITY};
const int bct_in_producer[BCT_NIN] = {BCT_ROLE_MECHANICS, BCT_ROLE_TGF, BCT_ROLE_HEALING};

int bct_in_of_msg(const bct_bus_msg *m)
{
    if (m->type == BCT_MSG_CAVITY)
        return BCT_IN_CAVITY;
    return strcmp(m->channel, BCT_CH_TGF) == 0 ? BCT_IN_TGF : BCT_IN_STRAIN;
}

void bct_resend_reset(bct_resend *r)
{
    r->last_us = 0;
    r->requests = 0;
}

int bct_resend_ask(bct_bus *bus, bct_resend *r, int ch, int32_t step, char *msg, size_t n)
{
    int64_t now = bct_now_us();
    if (now - r->last_us < BCT_RESEND_RETRY_US)
        return 0;
    if (++r->requests > BCT_RESEND_MAX) {
        snprintf(msg, n, "input %s of step %d still missing after %d resend requests", bct_in_channel[ch], step,
                 BCT_RESEND_MAX);
        return -1;
    }
    bct_bus_request(bus, bct_in_channel[ch], step);
    r->last_us = now;
    return 0;
}

void bct_proc_hello(bct_bus *bus, const char *role, const char *plugin, const char *version,
                    int32_t last_step)
{
    char host[64];
    gethostname(host, sizeof host);
    host[sizeof host - 1] = 0;
    bct_hello_t h = {
        .step = last_step, .name = (char *)bct_bus_name(bus), .role = (char *)role,
        .plugin = (char *)(plugin ? plugin : ""), .plugin_version = (char *)(version ? version : ""),
        .pid = (int32_t)getpid(), .host = host,
    };
    bct_bus_publish_hello(bus, &h);
}

int bct_proc_parse(int argc, char **argv, bct_proc_args *a, void (*usage)(FILE *))
{
    memset(a, 0, sizeof *a);
    a->resume_from = -1;
    char **sets = NULL, **ops;
    const GOptionEntry entries[] = {
        {"config", 0, 0, G_OPTION_ARG_FILENAME, &a->config, NULL, NULL},
        {"set", 's', 0, G_OPTION_ARG_FILENAME_ARRAY, &sets, NULL, NULL},
        {"run-id", 0, 0, G_OPTION_ARG_FILENAME, &a->run_id, NULL, NULL},
        {"role", 0, 0, G_OPTION_ARG_FILENAME, &a->role, NULL, NULL},
        {"name", 0, 0, G_OPTION_ARG_FILENAME, &a->name, NULL, NULL},
        {"out", 'o', 0, G_OPTION_ARG_FILENAME, &a->out, NULL, NULL},
        {"checkpoint-dir", 0, 0, G_OPTION_ARG_FILENAME, &a->checkpoint_dir, NULL, NULL},
        {"resume-from", 0, 0, G_OPTION_ARG_INT, &a->resume_from, NULL, NULL},
        {"force", 0, 0, G_OPTION_ARG_NONE, &a->force, NULL, NULL},
        {"quiet", 0, 0, G_OPTION_ARG_NONE, &a->quiet, NULL, NULL},
        {"restore", 0, 0, G_OPTION_ARG_NONE, &a->restore, NULL, NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    const char *slash = strrchr(argv[0], '/');
    bct_cli cli = {.name = slash ? slash + 1 : argv[0], .usage = usage, .entries = entries};
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc == 0)
        exit(0);
    if (rc > 0)
        return -1;
    if (bct_cli_append(&cli, "--set", sets, a->sets, 64, &a->nsets))
        return -1;
    if (!a->config || !a->run_id) {
        usage(stderr);
        return -1;
    }
    return 0;
}

bct_config *bct_proc_config(const char *prog, const bct_proc_args *a)
{
    bct_error err = {0};
    bct_config *c = bct_config_load(a->config, NULL, a->sets, a->nsets, &err);
    if (!c)
        fprintf(stderr, "%s: %s\n", prog, err.msg);
    return c;
}
