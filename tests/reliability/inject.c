/* inject.c - publishes malformed but well-typed messages into a running
 * coupling (raw lcm_publish with the run's run_id, as a buggy or hostile
 * process on the LAN would) and then reads the components' heartbeats until
 * each reports the rejections it should have counted.
 *
 * Once the scheduler has begun step 3 it sends, each once:
 *   healing (BCT_STRAIN/BCT_TGF): a 4x4x4 grid carrying 10 values; a grid
 *     with a NaN; a grid of step 1000 (> max_steps); a strain of step 0;
 *   mechanics and tgf (BCT_CAVITY): a cavity whose count is -1 (encoded by
 *     hand: lcm-gen cannot write it); sites outside the lattice; a cavity
 *     of step 0 (the past) and one of step begun+10 (the future).
 * usage: inject RUN_ID
 * Prints "rejected healing=H mechanics=M tgf=T logger=L"; exit 0 when each
 * is >= 4 within 15 s, 1 otherwise. */
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bct_cavity_t.h"
#include "bct_grid3d_t.h"
#include "bct_heartbeat_t.h"
#include "bct_step_t.h"

enum { HEAL, MECH, TGF, LOG, NROLE };
static const char *const role_name[NROLE] = {"healing", "mechanics", "tgf", "logger"};
/* The logger checks only the step it is recording (3): the 4x4x4 grid, the
 * NaN, the sites outside and the count of -1 (a decode error) are its four. */
static const int want[NROLE] = {4, 4, 4, 4};

typedef struct state {
    const char *run_id;
    int32_t begun;
    int64_t rejected[NROLE];
} state;

static void on_step(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    state *s = user;
    bct_step_t m;
    if (bct_step_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0)
        return;
    if (!strcmp(m.run_id, s->run_id) && m.phase == BCT_STEP_T_BEGIN && m.step > s->begun)
        s->begun = m.step;
    bct_step_t_decode_cleanup(&m);
}

static void on_heartbeat(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    state *s = user;
    bct_heartbeat_t m;
    if (bct_heartbeat_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0)
        return;
    for (int r = 0; r < NROLE; r++)
        if (!strcmp(m.run_id, s->run_id) && !strcmp(m.name, role_name[r]) && m.rejected > s->rejected[r])
            s->rejected[r] = m.rejected;
    bct_heartbeat_t_decode_cleanup(&m);
}

/* seq 0: older than anything a real publisher sent, so the injected
 * messages do not move the receivers' loss counting. */
static void send_grid(lcm_t *lcm, const char *run_id, const char *ch, int32_t step, int32_t n, float bad)
{
    static float v[64];
    for (int i = 0; i < 64; i++)
        v[i] = 0.25f;
    v[5] = bad;
    bct_grid3d_t g = {.run_id = (char *)run_id, .step = step, .quantity = "test", .unit = "1", .unit_raw = "1",
                      .layout = BCT_GRID3D_T_LATTICE, .offset = {1, 1, 1}, .nx = 4, .ny = 4, .nz = 4,
                      .n = n, .values = v};
    bct_grid3d_t_publish(lcm, ch, &g);
}

static int encode_cavity(uint8_t *buf, const char *run_id, int32_t step, int32_t bad_i)
{
    static int32_t i[10], j[10], k[10];
    for (int s = 0; s < 10; s++)
        i[s] = s, j[s] = 1, k[s] = 1;
    i[3] = bad_i;
    bct_cavity_t c = {.run_id = (char *)run_id, .step = step, .dims = {12, 12, 12}, .site_radius_mm = 0.5,
                      .n = 10, .i = i, .j = j, .k = k};
    int len = bct_cavity_t_encoded_size(&c);
    bct_cavity_t_encode(buf, 0, len, &c);
    return len;
}

static void inject(lcm_t *lcm, const state *s)
{
    static uint8_t buf[4096];
    int32_t now = s->begun;
    send_grid(lcm, s->run_id, "BCT_STRAIN", now, 10, 0.5f);          /* dims vs payload */
    send_grid(lcm, s->run_id, "BCT_TGF", now, 64, NAN);              /* NaN */
    send_grid(lcm, s->run_id, "BCT_STRAIN", 1000, 64, 0.5f);         /* not a step of the run */
    send_grid(lcm, s->run_id, "BCT_STRAIN", 0, 64, 0.5f);            /* the past */
    int len = encode_cavity(buf, s->run_id, now, 100);
    lcm_publish(lcm, "BCT_CAVITY", buf, (unsigned)len);              /* outside the lattice */
    len = encode_cavity(buf, s->run_id, now, 2);
    /* n is the int32 before the 3 x 10 sites: -1, sites left as padding. */
    uint8_t *n = buf + len - 3 * 10 * 4 - 4;
    n[0] = n[1] = n[2] = n[3] = 0xff;
    lcm_publish(lcm, "BCT_CAVITY", buf, (unsigned)len);              /* negative count */
    len = encode_cavity(buf, s->run_id, 0, 2);
    lcm_publish(lcm, "BCT_CAVITY", buf, (unsigned)len);              /* the past */
    len = encode_cavity(buf, s->run_id, now + 10, 2);
    lcm_publish(lcm, "BCT_CAVITY", buf, (unsigned)len);              /* the future */
    printf("injected at step %d\n", now);
    fflush(stdout);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec / 1e9;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: inject RUN_ID\n");
        return 2;
    }
    state s = {.run_id = argv[1], .begun = -1};
    lcm_t *lcm = lcm_create(NULL);
    if (!lcm) {
        fprintf(stderr, "inject: cannot open LCM\n");
        return 2;
    }
    lcm_subscribe(lcm, "BCT_STEP", on_step, &s);
    lcm_subscribe(lcm, "BCT_HEARTBEAT", on_heartbeat, &s);
    int sent = 0, ok = 0;
    double t0 = now_s();
    while (now_s() - t0 < 15 && !ok) {
        lcm_handle_timeout(lcm, 50);
        if (!sent && s.begun >= 3) {
            inject(lcm, &s);
            sent = 1;
        }
        ok = sent;
        for (int r = 0; r < NROLE; r++)
            ok = ok && s.rejected[r] >= want[r];
    }
    printf("rejected healing=%lld mechanics=%lld tgf=%lld logger=%lld (want >= %d each)\n",
           (long long)s.rejected[HEAL], (long long)s.rejected[MECH], (long long)s.rejected[TGF],
           (long long)s.rejected[LOG], want[HEAL]);
    lcm_destroy(lcm);
    return ok ? 0 : 1;
}
