/* proc.c - helpers shared by bct-scheduler, bct-component and bct-logger. */
#include "proc.h"

#include <signal.h>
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
    signal(SIGPIPE, SIG_IGN);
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
