/* bench_bus.c - what the bus delivers against bare LCM, inside a private
 * network namespace (run it through tests/framework/netns-run).
 *
 * For payloads of 1 KB, 64 KB, 1 MB and 8 MB: a burst of messages from one
 * publisher to one subscriber (LCM queue capacity 1000), bare
 * lcm_publish/lcm_handle and through libbctbus side by side; delivered
 * share, MB/s, and the round-trip time of one message (ping-pong). Prints
 * figures; never fails on time. */
#include <lcm/lcm.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bus.h"

typedef struct bare_rx {
    lcm_t *lcm;
    int stop;
    int received;
    int64_t last_us;
    const char *echo;           /* republish on this channel (ping-pong) */
} bare_rx;

static void on_bare(const lcm_recv_buf_t *rbuf, const char *ch, void *u)
{
    bare_rx *r = u;
    r->received++;
    r->last_us = bct_now_us();
    if (r->echo)
        lcm_publish(r->lcm, r->echo, rbuf->data, rbuf->data_size);
}

static void *bare_loop(void *arg)
{
    bare_rx *r = arg;
    while (!__atomic_load_n(&r->stop, __ATOMIC_ACQUIRE))
        lcm_handle_timeout(r->lcm, 20);
    return NULL;
}

static const char *url(int big)
{
    return big ? "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304" : "udpm://239.255.76.67:7667?ttl=0";
}

/* Bare LCM burst of count messages of size bytes; pace_us between them. */
static void bare_burst(int size, int count, int pace_us, int bigbuf, double *share, double *mbs)
{
    lcm_t *tx = lcm_create(url(bigbuf));
    bare_rx r = {.lcm = lcm_create(url(bigbuf))};
    lcm_subscription_t *s = lcm_subscribe(r.lcm, "BENCH", on_bare, &r);
    lcm_subscription_set_queue_capacity(s, 1000);
    pthread_t th;
    pthread_create(&th, NULL, bare_loop, &r);
    usleep(50000);
    uint8_t *buf = calloc(1, (size_t)size);
    int64_t t0 = bct_now_us();
    for (int i = 0; i < count; i++) {
        lcm_publish(tx, "BENCH", buf, (unsigned)size);
        if (pace_us)
            usleep((useconds_t)pace_us);
    }
    while (bct_now_us() - (r.last_us > t0 ? r.last_us : t0) < 300000 && r.received < count)
        usleep(10000);
    __atomic_store_n(&r.stop, 1, __ATOMIC_RELEASE);
    pthread_join(th, NULL);
    *share = (double)r.received / count;
    *mbs = r.received ? (double)r.received * size / 1e6 / ((double)(r.last_us - t0) / 1e6) : 0;
    lcm_unsubscribe(r.lcm, s);
    lcm_destroy(r.lcm);
    lcm_destroy(tx);
    free(buf);
}

/* Bare LCM ping-pong: median round trip in ms of one message of size. */
static double bare_rtt(int size)
{
    lcm_t *a = lcm_create(url(1));
    bare_rx echo = {.lcm = lcm_create(url(1)), .echo = "PONG"}, back = {.lcm = a};
    lcm_subscribe(echo.lcm, "PING", on_bare, &echo);
    lcm_subscribe(a, "PONG", on_bare, &back);
    pthread_t th;
    pthread_create(&th, NULL, bare_loop, &echo);
    usleep(50000);
    uint8_t *buf = calloc(1, (size_t)size);
    double best[15];
    int n = 0;
    for (int i = 0; i < 15; i++) {
        int before = back.received;
        int64_t t0 = bct_now_us();
        lcm_publish(a, "PING", buf, (unsigned)size);
        while (back.received == before && bct_now_us() - t0 < 500000)
            lcm_handle_timeout(a, 50);
        if (back.received > before)
            best[n++] = (double)(bct_now_us() - t0) / 1e3;
    }
    __atomic_store_n(&echo.stop, 1, __ATOMIC_RELEASE);
    pthread_join(th, NULL);
    lcm_destroy(echo.lcm);
    lcm_destroy(a);
    free(buf);
    if (!n)
        return -1;
    for (int i = 0; i < n; i++) /* median by selection */
        for (int j = i + 1; j < n; j++)
            if (best[j] < best[i]) {
                double t = best[i];
                best[i] = best[j];
                best[j] = t;
            }
    return best[n / 2];
}

static bct_bus *open_bus(const char *name, int history)
{
    bct_error err = {0};
    bct_bus_options o = {.run_id = "bench", .name = name, .role = "bench", .history = history,
                         .heartbeat_ms = 0};
    bct_bus *b = bct_bus_create(&o, &err);
    if (!b) {
        fprintf(stderr, "bench_bus: %s\n", err.msg);
        exit(1);
    }
    return b;
}

static void publish(bct_bus *b, const char *ch, int step, int nfloats, float *v)
{
    bct_grid3d_t g = {.step = step, .quantity = "bench", .unit = "1", .unit_raw = "1",
                      .nx = nfloats, .ny = 1, .nz = 1, .n = nfloats, .values = v};
    bct_bus_publish_grid(b, ch, &g);
}

/* Bus burst: count grids; the receiver asks for what it missed, as a
 * component does, until everything is there (or 10 s). */
static void bus_burst(int size, int count, double *share, double *mbs, int64_t *resends)
{
    int nf = (size - 100) / 4 > 1 ? (size - 100) / 4 : 1;
    bct_bus *tx = open_bus("tx", count), *rx = open_bus("rx", 8);
    bct_bus_subscribe(rx, "BENCH", BCT_MSG_GRID);
    usleep(50000);
    float *v = calloc((size_t)nf, sizeof(float));
    char *got = calloc((size_t)count, 1);
    int received = 0;
    int64_t t0 = bct_now_us(), last = t0, last_req = t0;
    for (int i = 0; i < count; i++)
        publish(tx, "BENCH", i, nf, v);
    while (received < count && bct_now_us() - t0 < 10000000) {
        bct_bus_msg *m = bct_bus_next(rx, 5);
        if (m) {
            int st = ((bct_grid3d_t *)m->msg)->step;
            if (st >= 0 && st < count && !got[st]) {
                got[st] = 1;
                received++;
                last = bct_now_us();
            }
            bct_bus_msg_destroy(m);
        } else if (bct_now_us() - last > 20000 && bct_now_us() - last_req > 20000) {
            for (int i = 0; i < count; i++)   /* idle: ask for the holes */
                if (!got[i])
                    bct_bus_request(rx, "BENCH", i);
            last_req = bct_now_us();
        }
    }
    bct_bus_stats st;
    bct_bus_stats_get(rx, &st);
    *resends = st.resends_asked;
    *share = (double)received / count;
    *mbs = received ? (double)received * size / 1e6 / ((double)(last - t0) / 1e6) : 0;
    bct_bus_destroy(tx);
    bct_bus_destroy(rx);
    free(v);
    free(got);
}

typedef struct echo_ctx {
    bct_bus *b;
    int stop;
} echo_ctx;

static void *bus_echo(void *arg)
{
    echo_ctx *e = arg;
    while (!__atomic_load_n(&e->stop, __ATOMIC_ACQUIRE)) {
        bct_bus_msg *m = bct_bus_next(e->b, 20);
        if (m) {
            bct_grid3d_t *g = m->msg;
            publish(e->b, "PONG", g->step, g->n, g->values);
            bct_bus_msg_destroy(m);
        }
    }
    return NULL;
}

static double bus_rtt(int size)
{
    int nf = (size - 100) / 4 > 1 ? (size - 100) / 4 : 1;
    echo_ctx e = {.b = open_bus("echo", 8)};
    bct_bus *a = open_bus("ping", 8);
    bct_bus_subscribe(e.b, "PING", BCT_MSG_GRID);
    bct_bus_subscribe(a, "PONG", BCT_MSG_GRID);
    pthread_t th;
    pthread_create(&th, NULL, bus_echo, &e);
    usleep(50000);
    float *v = calloc((size_t)nf, sizeof(float));
    double t[15];
    int n = 0;
    for (int i = 0; i < 15; i++) {
        int64_t t0 = bct_now_us();
        publish(a, "PING", i, nf, v);
        bct_bus_msg *m = NULL;
        while (!m && bct_now_us() - t0 < 1000000)
            m = bct_bus_next(a, 50);
        if (m)
            t[n++] = (double)(bct_now_us() - t0) / 1e3;
        bct_bus_msg_destroy(m);
    }
    __atomic_store_n(&e.stop, 1, __ATOMIC_RELEASE);
    pthread_join(th, NULL);
    bct_bus_destroy(e.b);
    bct_bus_destroy(a);
    free(v);
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++)
            if (t[j] < t[i]) {
                double x = t[i];
                t[i] = t[j];
                t[j] = x;
            }
    return n ? t[n / 2] : -1;
}

int main(void)
{
    const int sizes[] = {1000, 64000, 1000000, 8000000};
    const int counts[] = {2000, 500, 100, 20};
    const int paces[] = {0, 0, 5000, 50000};
    const char *names[] = {"1 KB", "64 KB", "1 MB", "8 MB"};
    printf("bus vs bare LCM %s, UDP multicast on loopback in a private namespace\n", "1.3.1");
    printf("%-6s %6s | %-22s %-22s %-22s | %-26s | %s\n", "size", "count", "bare default buf",
           "bare recv_buf 4 MiB", "bare paced", "bus (chunks+resend)", "round trip ms: bare / bus");
    for (int s = 0; s < 4; s++) {
        double sh[4], mb[4], rb, rbus;
        int64_t resends;
        bare_burst(sizes[s], counts[s], 0, 0, &sh[0], &mb[0]);
        bare_burst(sizes[s], counts[s], 0, 1, &sh[1], &mb[1]);
        if (paces[s])
            bare_burst(sizes[s], counts[s], paces[s], 1, &sh[2], &mb[2]);
        bus_burst(sizes[s], counts[s], &sh[3], &mb[3], &resends);
        rb = bare_rtt(sizes[s]);
        rbus = bus_rtt(sizes[s]);
        char paced[64] = "-";
        if (paces[s])
            snprintf(paced, sizeof paced, "%5.1f%% %7.1f MB/s", 100 * sh[2], mb[2]);
        printf("%-6s %6d | %5.1f%% %7.1f MB/s     %5.1f%% %7.1f MB/s     %-22s | %5.1f%% %7.1f MB/s %4lld rq | %6.2f / %6.2f (x%.2f)\n",
               names[s], counts[s], 100 * sh[0], mb[0], 100 * sh[1], mb[1], paced, 100 * sh[3], mb[3],
               (long long)resends, rb, rbus, rb > 0 ? rbus / rb : 0);
        fflush(stdout);
    }
    /* The coupling's case: one grid per step, and the overhead where bare LCM
     * delivers everything (1 MB paced at one per 5 ms). */
    double sh, mb, shb, mbb;
    int64_t rq;
    bare_burst(1000000, 100, 5000, 1, &shb, &mbb);
    int64_t t0 = bct_now_us();
    bct_bus *tx = open_bus("tx", 8), *rx = open_bus("rx", 8);
    bct_bus_subscribe(rx, "BENCH", BCT_MSG_GRID);
    usleep(50000);
    float *v = calloc(250000, sizeof(float));
    int got = 0;
    t0 = bct_now_us();
    int64_t last = t0;
    for (int i = 0; i < 100; i++) {
        publish(tx, "BENCH", i, 249975, v);
        usleep(5000);
        bct_bus_msg *m;
        while ((m = bct_bus_next(rx, 0))) {
            got++;
            last = bct_now_us();
            bct_bus_msg_destroy(m);
        }
    }
    bct_bus_msg *m;
    while (got < 100 && (m = bct_bus_next(rx, 300))) {
        got++;
        last = bct_now_us();
        bct_bus_msg_destroy(m);
    }
    sh = got / 100.0;
    mb = got * 1.0 / ((double)(last - t0) / 1e6);
    bct_bus_destroy(tx);
    bct_bus_destroy(rx);
    free(v);
    (void)rq;
    printf("\npaced 1 MB x 100 at one per 5 ms: bare %5.1f%% %6.1f MB/s, bus %5.1f%% %6.1f MB/s: overhead %+.1f%% in throughput\n",
           100 * shb, mbb, 100 * sh, mb, mbb > 0 ? 100 * (mbb - mb) / mbb : 0);
    return 0;
}
