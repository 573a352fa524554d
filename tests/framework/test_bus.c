/* test_bus.c - the bus over real LCM UDP multicast (run inside netns-run):
 * every message type survives encode/decode, payloads of 1 KB to 8 MB
 * arrive whole (chunked), another run's traffic is ignored, seq gaps count
 * as losses, and a message missed entirely is recovered with resend_t. */
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bus.h"

static int failures;

static void check(int cond, const char *what)
{
    if (!cond) {
        failures++;
        fprintf(stderr, "FAIL: %s\n", what);
    }
}

static bct_bus *open_bus(const char *run, const char *name)
{
    bct_error err = {0};
    bct_bus_options o = {.run_id = run, .name = name, .role = "test", .heartbeat_ms = -1};
    bct_bus *b = bct_bus_create(&o, &err);
    if (!b) {
        fprintf(stderr, "cannot open bus: %s\n", err.msg);
        exit(1);
    }
    return b;
}

/* Next message of a type within timeout_ms (others dropped), NULL if none. */
static bct_bus_msg *wait_for(bct_bus *b, bct_msg_type t, int timeout_ms)
{
    int64_t end = bct_now_us() + timeout_ms * 1000LL;
    while (bct_now_us() < end) {
        bct_bus_msg *m = bct_bus_next(b, 20);
        if (m && m->type == t)
            return m;
        bct_bus_msg_destroy(m);
    }
    return NULL;
}

/* As a component waits for an input: asks for a resend when it is late. */
static bct_bus_msg *wait_grid(bct_bus *b, int step, int timeout_ms)
{
    int64_t end = bct_now_us() + timeout_ms * 1000LL, next_ask = bct_now_us() + 300000;
    while (bct_now_us() < end) {
        bct_bus_msg *m = bct_bus_next(b, 20);
        if (m && m->type == BCT_MSG_GRID && ((bct_grid3d_t *)m->msg)->step == step)
            return m;
        bct_bus_msg_destroy(m);
        if (bct_now_us() > next_ask) {
            bct_bus_request(b, BCT_CH_STRAIN, step);
            next_ask = bct_now_us() + 300000;
        }
    }
    return NULL;
}

static void test_small_types(bct_bus *a, bct_bus *b)
{
    bct_step_t s = {.step = 7, .phase = BCT_STEP_T_BEGIN, .t_days = 3.5, .dt_days = 0.5,
                    .roles = 5, .strain_step = 7, .tgf_step = -1, .cavity_step = 6, .reason = "why"};
    bct_bus_publish_step(a, &s);
    bct_bus_msg *m = wait_for(b, BCT_MSG_STEP, 2000);
    check(m != NULL, "step_t arrives");
    if (m) {
        bct_step_t *r = m->msg;
        check(r->step == 7 && r->t_days == 3.5 && r->roles == 5 && r->tgf_step == -1 &&
                  r->cavity_step == 6 && !strcmp(r->reason, "why") && !strcmp(r->run_id, "runA"),
              "step_t fields round-trip");
    }
    bct_bus_msg_destroy(m);

    bct_step_done_t d = {.step = 3, .name = "healing", .role = "healing", .status = 1,
                         .message = "boom", .wall_s = 0.25, .input_digest = -5, .closed = 1, .volume_mm3 = 9};
    bct_bus_publish_done(a, &d);
    m = wait_for(b, BCT_MSG_DONE, 2000);
    check(m && ((bct_step_done_t *)m->msg)->status == 1 && !strcmp(((bct_step_done_t *)m->msg)->message, "boom") &&
              ((bct_step_done_t *)m->msg)->input_digest == -5 && ((bct_step_done_t *)m->msg)->volume_mm3 == 9,
          "step_done_t round-trips");
    bct_bus_msg_destroy(m);

    bct_hello_t h = {.step = -1, .name = "mechanics", .role = "mechanics", .plugin = "p",
                     .plugin_version = "1.2", .pid = 42, .host = "h"};
    bct_bus_publish_hello(a, &h);
    m = wait_for(b, BCT_MSG_HELLO, 2000);
    check(m && ((bct_hello_t *)m->msg)->pid == 42 && !strcmp(((bct_hello_t *)m->msg)->plugin_version, "1.2"),
          "hello_t round-trips");
    bct_bus_msg_destroy(m);

    int32_t ii[3] = {1, 2, 3}, jj[3] = {4, 5, 6}, kk[3] = {7, 8, 9};
    bct_cavity_t c = {.step = 2, .dims = {10, 11, 12}, .site_radius_mm = 0.5, .volume_mm3 = 8.5,
                      .centroid_mm = {1, 2, 3}, .diameters_mm = {4, 5, 6}, .cells = 99, .n = 3,
                      .i = ii, .j = jj, .k = kk};
    bct_bus_publish_cavity(a, &c);
    m = wait_for(b, BCT_MSG_CAVITY, 2000);
    check(m && ((bct_cavity_t *)m->msg)->n == 3 && ((bct_cavity_t *)m->msg)->k[2] == 9 &&
              ((bct_cavity_t *)m->msg)->dims[2] == 12 && ((bct_cavity_t *)m->msg)->diameters_mm[1] == 5,
          "cavity_t round-trips");
    bct_bus_msg_destroy(m);
}

/* A grid of n floats, values[i] = i * 0.5 + step. */
static void publish_grid(bct_bus *a, int step, int n, float *v)
{
    for (int i = 0; i < n; i++)
        v[i] = (float)(i * 0.5 + step);
    bct_grid3d_t g = {.step = step, .quantity = "q", .unit = "1", .unit_raw = "J/m^3",
                      .layout = BCT_GRID3D_T_REGULAR, .nx = n, .ny = 1, .nz = 1, .n = n, .values = v};
    bct_bus_publish_grid(a, BCT_CH_STRAIN, &g);
}

static void test_sizes(bct_bus *a, bct_bus *b)
{
    const int sizes[] = {256, 16384, 262144, 2097152}; /* 1 KB, 64 KB, 1 MB, 8 MB of floats */
    float *v = malloc(sizeof(float) * 2097152);
    for (int s = 0; s < 4; s++) {
        publish_grid(a, 100 + s, sizes[s], v);
        bct_bus_msg *m = wait_grid(b, 100 + s, 10000);
        int ok = m && ((bct_grid3d_t *)m->msg)->n == sizes[s] && ((bct_grid3d_t *)m->msg)->step == 100 + s;
        for (int i = 0; ok && i < sizes[s]; i += 997)
            ok = ((bct_grid3d_t *)m->msg)->values[i] == (float)(i * 0.5 + 100 + s);
        char what[64];
        snprintf(what, sizeof what, "grid of %d bytes arrives whole", sizes[s] * 4);
        check(ok, what);
        bct_bus_msg_destroy(m);
    }
    free(v);
}

static void test_foreign(bct_bus *b)
{
    bct_bus *other = open_bus("runB", "intruder");
    bct_bus_stats st0, st1;
    bct_bus_stats_get(b, &st0);
    bct_step_t s = {.step = 1, .phase = BCT_STEP_T_ABORT, .reason = "not yours"};
    bct_bus_publish_step(other, &s);
    bct_bus_msg *m = wait_for(b, BCT_MSG_STEP, 500);
    check(m == NULL, "a step of another run_id is not delivered");
    bct_bus_msg_destroy(m);
    bct_bus_stats_get(b, &st1);
    check(st1.rejected > st0.rejected, "the foreign message is counted as rejected");
    bct_bus_destroy(other);
}

static void test_loss_count(bct_bus *b)
{
    /* Raw LCM, to forge a gap in seq on BCT_STEP. */
    lcm_t *l = lcm_create(NULL);
    bct_bus_stats st0, st1;
    bct_bus_stats_get(b, &st0);
    for (int64_t seq = 1000; seq <= 1010; seq += 5) { /* 1000, 1005, 1010: 8 lost */
        bct_step_t s = {.run_id = "runA", .step = 1, .seq = seq, .phase = 1, .reason = ""};
        bct_step_t_publish(l, BCT_CH_STEP, &s);
        bct_bus_msg_destroy(wait_for(b, BCT_MSG_STEP, 1000));
    }
    bct_bus_stats_get(b, &st1);
    /* The first forged seq also jumps from the bus' own last seq; count from there. */
    check(st1.lost - st0.lost >= 8, "seq gaps are counted as losses");
    lcm_destroy(l);
}

static void test_resend(bct_bus *a)
{
    /* c subscribes only after the grid was sent: it missed it entirely. */
    float *v = malloc(sizeof(float) * 300000);
    publish_grid(a, 555, 300000, v);
    bct_bus *c = open_bus("runA", "late");
    bct_bus_subscribe(c, BCT_CH_STRAIN, BCT_MSG_GRID);
    usleep(100000);
    check(wait_for(c, BCT_MSG_GRID, 200) == NULL, "the late subscriber has nothing yet");
    bct_bus_request(c, BCT_CH_STRAIN, 555);
    bct_bus_msg *m = wait_for(c, BCT_MSG_GRID, 3000);
    check(m && ((bct_grid3d_t *)m->msg)->step == 555 && ((bct_grid3d_t *)m->msg)->n == 300000 &&
              ((bct_grid3d_t *)m->msg)->values[299999] == (float)(299999 * 0.5 + 555),
          "a missed 1.2 MB grid is recovered with resend_t from the publisher's history");
    bct_bus_msg_destroy(m);
    bct_bus_stats st;
    bct_bus_stats_get(a, &st);
    check(st.resends_served >= 1, "the publisher counts the resend it served");
    bct_bus_destroy(c);
    free(v);
}

int main(void)
{
    bct_bus *a = open_bus("runA", "pub"), *b = open_bus("runA", "sub");
    bct_bus_subscribe(b, BCT_CH_STEP, BCT_MSG_STEP);
    bct_bus_subscribe(b, BCT_CH_DONE, BCT_MSG_DONE);
    bct_bus_subscribe(b, BCT_CH_HELLO, BCT_MSG_HELLO);
    bct_bus_subscribe(b, BCT_CH_CAVITY, BCT_MSG_CAVITY);
    bct_bus_subscribe(b, BCT_CH_STRAIN, BCT_MSG_GRID);
    usleep(50000);
    test_small_types(a, b);
    test_sizes(a, b);
    test_foreign(b);
    test_loss_count(b);
    test_resend(a);
    bct_bus_destroy(a);
    bct_bus_destroy(b);
    printf("%s\n", failures ? "test_bus: FAILED" : "test_bus: all checks passed");
    return failures ? 1 : 0;
}
