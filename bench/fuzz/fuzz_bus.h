/* fuzz_bus.h - the in-process bus the message and chunk fuzz targets feed.
 *
 * Included by a target after bus/bus.c itself (#include "bus.c"), so the
 * target reaches the bus' static receive path (on_raw -> decode, run_id
 * filter, chunk reassembly, resend service) exactly as LCM's thread calls
 * it, and nothing is added to bus.h for fuzzing. The bus runs on LCM's
 * in-process "memq://" provider: no socket, no network namespace needed. */
#ifndef BCT_FUZZ_BUS_H
#define BCT_FUZZ_BUS_H

#include <stdio.h>
#include <stdlib.h>

#include "msgconv.h"

#define FUZZ_RUN_ID "fuzz"
/* Small chunks so a few hundred bytes already make a multi-chunk message. */
#define FUZZ_CHUNK_BYTES 128

/* The lattice the checks compare against: 12^3 sites, like the e2e tests. */
static const bct_domain fuzz_domain = {.nx = 12, .ny = 12, .nz = 12, .site_radius_mm = 0.5};

/* Creates the bus once per process, subscribed like a healing component
 * and a mechanics component at once. Caller never frees it (libFuzzer
 * keeps the process until the end). */
static bct_bus *fuzz_bus_get(void)
{
    static bct_bus *bus;
    if (bus)
        return bus;
    bct_error err = {0};
    bct_bus_options o = {.url = "memq://", .run_id = FUZZ_RUN_ID, .name = "fuzz",
                         .role = "healing", .chunk_bytes = FUZZ_CHUNK_BYTES, .heartbeat_ms = 0};
    bus = bct_bus_create(&o, &err);
    if (!bus) {
        fprintf(stderr, "fuzz: %s\n", err.msg);
        abort();
    }
    bct_bus_subscribe(bus, BCT_CH_HELLO, BCT_MSG_HELLO);
    bct_bus_subscribe(bus, BCT_CH_HEARTBEAT, BCT_MSG_HEARTBEAT);
    bct_bus_subscribe(bus, BCT_CH_STEP, BCT_MSG_STEP);
    bct_bus_subscribe(bus, BCT_CH_DONE, BCT_MSG_DONE);
    bct_bus_subscribe(bus, BCT_CH_STRAIN, BCT_MSG_GRID);
    bct_bus_subscribe(bus, BCT_CH_CAVITY, BCT_MSG_CAVITY);
    return bus;
}

/* Feeds one datagram to the bus as LCM's receive thread would. */
static void fuzz_bus_receive(bct_bus *bus, const char *channel, const uint8_t *buf, size_t len)
{
    lcm_recv_buf_t rb = {.data = (void *)buf, .data_size = (uint32_t)len, .recv_utime = 0, .lcm = bus->lcm};
    on_raw(&rb, channel, bus);
}

/* Reads every byte a consumer would read, so ASan sees any overrun. */
static size_t fuzz_touch(const char *s)
{
    return s ? strlen(s) : 0;
}

/* Takes every delivered message off the queue and does what a component
 * or the logger does with it: the sanity checks, then the digests. */
static void fuzz_bus_drain(bct_bus *bus)
{
    bct_bus_msg *m;
    volatile size_t sink = 0;
    while ((m = bct_bus_next(bus, 0))) {
        bct_error err = {0};
        sink += fuzz_touch(((msg_head *)m->msg)->run_id);
        if (m->type == BCT_MSG_GRID && bct_grid_msg_check(m->msg, &fuzz_domain, &err) == 0) {
            bct_grid_msg_view v;
            bct_grid_view(m->msg, &v);
            const bct_grid *g = &v.grid;
            sink += bct_grid_digest(BCT_FNV_INIT, g) + fuzz_touch(g->quantity) + fuzz_touch(g->unit) +
                    fuzz_touch(g->unit_raw);
            /* The last skin float a consumer reads (compared, not converted: a
             * negative float to size_t is undefined). */
            if (g->outcome && g->outcome->n_skin > 0)
                sink += g->outcome->skin[(size_t)g->outcome->n_skin * BCT_SKIN_STRIDE - 1] > 0;
        } else if (m->type == BCT_MSG_CAVITY && bct_cavity_msg_check(m->msg, &fuzz_domain, &err) == 0) {
            bct_cavity c;
            bct_cavity_view(m->msg, &c);
            sink += bct_cavity_digest(BCT_FNV_INIT, &c);
        } else if (m->type == BCT_MSG_STEP) {
            sink += fuzz_touch(((bct_step_t *)m->msg)->reason);
        } else if (m->type == BCT_MSG_DONE) {
            bct_step_done_t *d = m->msg;
            sink += fuzz_touch(d->name) + fuzz_touch(d->role) + fuzz_touch(d->message);
        } else if (m->type == BCT_MSG_HELLO) {
            bct_hello_t *h = m->msg;
            sink += fuzz_touch(h->name) + fuzz_touch(h->plugin) + fuzz_touch(h->host);
        }
        bct_bus_msg_destroy(m);
    }
    (void)sink;
}

/* Forgets partial messages, seq and liveness bookkeeping, so every input
 * starts from the same state and a crash replays from its file alone. */
static void fuzz_bus_reset(bct_bus *bus)
{
    pthread_mutex_lock(&bus->mu);
    for (int i = 0; i < MAX_PARTIAL; i++) {
        free(bus->part[i].buf);
        free(bus->part[i].got);
        memset(&bus->part[i], 0, sizeof bus->part[i]);
    }
    bus->nseqs = bus->nseen = 0;
    pthread_mutex_unlock(&bus->mu);
}

#endif
