/* test_wire.c - regression tests for what fuzzing found in the bus' receive
 * path (bench/fuzz/fuzz_msg, fuzz_chunk): every well-formed message of each
 * type is delivered; a datagram whose lengths lie (negative, 2^30, larger
 * than the message, strings without NUL, every truncation, trailing bytes)
 * is rejected and counted, never decoded; chunks that disagree with their
 * message are dropped; forged seqs near INT64_MAX do not overflow the loss
 * count; grid dims whose product overflows are refused. Runs the bus in
 * process (memq://, as the fuzz targets do), no network. */
#include "bus.c"
#include "fuzz_bus.h"
#include "check.h"

#include <math.h>

int check_failures;

static uint8_t buf[65536];
static float values[64];
static int32_t sites[3][30];

static int64_t rejected(bct_bus *bus)
{
    bct_bus_stats st;
    bct_bus_stats_get(bus, &st);
    return st.rejected;
}

/* Feeds a datagram; returns the number of messages it delivered. */
static int feed(bct_bus *bus, const char *channel, const uint8_t *b, size_t n)
{
    int got = 0;
    bct_bus_msg *m;
    fuzz_bus_receive(bus, channel, b, n);
    while ((m = bct_bus_next(bus, 0))) {
        got++;
        bct_bus_msg_destroy(m);
    }
    fuzz_bus_reset(bus);
    return got;
}

static int encode_grid(int32_t n)
{
    for (int s = 0; s < 64; s++)
        values[s] = (float)s;
    bct_grid3d_t g = {.run_id = FUZZ_RUN_ID, .step = 1, .quantity = "q", .unit = "1", .unit_raw = "1",
                      .layout = BCT_GRID3D_T_LATTICE, .nx = 4, .ny = 4, .nz = 4, .n = n, .values = values};
    int len = bct_grid3d_t_encoded_size(&g);
    bct_grid3d_t_encode(buf, 0, len, &g);
    return len;
}

static int encode_cavity(void)
{
    bct_cavity_t c = {.run_id = FUZZ_RUN_ID, .step = 1, .dims = {12, 12, 12}, .n = 30,
                      .i = sites[0], .j = sites[1], .k = sites[2]};
    int len = bct_cavity_t_encoded_size(&c);
    bct_cavity_t_encode(buf, 0, len, &c);
    return len;
}

/* Offset of the int32 `n` of an encoded 4x4x4 grid without an outcome: just
 * before the values, which the two zero counts n_outcome and n_skin follow. */
static size_t grid_count_at(int len)
{
    return (size_t)len - 64 * 4 - 4 - 2 * 4;
}

static void put_i32(uint8_t *p, int32_t v)
{
    p[0] = (uint8_t)((uint32_t)v >> 24), p[1] = (uint8_t)((uint32_t)v >> 16);
    p[2] = (uint8_t)((uint32_t)v >> 8), p[3] = (uint8_t)v;
}

static void test_every_type_delivered(bct_bus *bus)
{
    int len;
    int64_t r0 = rejected(bus);
    bct_hello_t h = {.run_id = FUZZ_RUN_ID, .name = "a", .role = "b", .plugin = "", .plugin_version = "", .host = ""};
    len = bct_hello_t_encoded_size(&h), bct_hello_t_encode(buf, 0, len, &h);
    CHECK(feed(bus, BCT_CH_HELLO, buf, (size_t)len) == 1, "hello not delivered");
    bct_heartbeat_t hb = {.run_id = FUZZ_RUN_ID, .name = "a", .role = "b", .host = ""};
    len = bct_heartbeat_t_encoded_size(&hb), bct_heartbeat_t_encode(buf, 0, len, &hb);
    CHECK(feed(bus, BCT_CH_HEARTBEAT, buf, (size_t)len) == 1, "heartbeat not delivered");
    bct_step_t st = {.run_id = FUZZ_RUN_ID, .phase = BCT_STEP_T_BEGIN, .reason = ""};
    len = bct_step_t_encoded_size(&st), bct_step_t_encode(buf, 0, len, &st);
    CHECK(feed(bus, BCT_CH_STEP, buf, (size_t)len) == 1, "step not delivered");
    bct_step_done_t d = {.run_id = FUZZ_RUN_ID, .name = "a", .role = "b", .message = "m"};
    len = bct_step_done_t_encoded_size(&d), bct_step_done_t_encode(buf, 0, len, &d);
    CHECK(feed(bus, BCT_CH_DONE, buf, (size_t)len) == 1, "done not delivered");
    len = encode_grid(64);
    CHECK(feed(bus, BCT_CH_STRAIN, buf, (size_t)len) == 1, "grid not delivered");
    len = encode_cavity();
    CHECK(feed(bus, BCT_CH_CAVITY, buf, (size_t)len) == 1, "cavity not delivered");
    CHECK(rejected(bus) == r0, "valid messages counted as rejected (%lld)", (long long)(rejected(bus) - r0));
}

static void test_lying_lengths(bct_bus *bus)
{
    int len = encode_grid(64);
    static uint8_t copy[65536];
    int32_t counts[] = {-1, INT32_MIN, 1 << 29, 1 << 30, (1 << 30) + 1, INT32_MAX, 65};
    for (size_t i = 0; i < sizeof counts / sizeof *counts; i++) {
        memcpy(copy, buf, (size_t)len);
        put_i32(copy + grid_count_at(len), counts[i]);
        int64_t r0 = rejected(bus);
        CHECK(feed(bus, BCT_CH_STRAIN, copy, (size_t)len) == 0, "grid with n = %d delivered", counts[i]);
        CHECK(rejected(bus) == r0 + 1, "grid with n = %d not counted as rejected", counts[i]);
    }
    /* run_id is the first string, right after the 8-byte fingerprint. */
    int32_t slen[] = {-1, 0, INT32_MAX, 1 << 30, len};
    for (size_t i = 0; i < sizeof slen / sizeof *slen; i++) {
        memcpy(copy, buf, (size_t)len);
        put_i32(copy + 8, slen[i]);
        int64_t r0 = rejected(bus);
        CHECK(feed(bus, BCT_CH_STRAIN, copy, (size_t)len) == 0 && rejected(bus) == r0 + 1,
              "string length %d accepted", slen[i]);
    }
    memcpy(copy, buf, (size_t)len);
    copy[8 + 4 + 4] = 'x'; /* "fuzz\0" -> "fuzzx": no NUL */
    CHECK(feed(bus, BCT_CH_STRAIN, copy, (size_t)len) == 0, "string without NUL delivered");
    for (int cut = 0; cut < len; cut++)
        CHECK(feed(bus, BCT_CH_STRAIN, buf, (size_t)cut) == 0, "grid cut at %d of %d bytes delivered", cut, len);
    memcpy(copy, buf, (size_t)len);
    copy[len] = 0;
    CHECK(feed(bus, BCT_CH_STRAIN, copy, (size_t)len + 1) == 0, "grid with a trailing byte delivered");
    /* The same for the cavity's three arrays. */
    len = encode_cavity();
    memcpy(copy, buf, (size_t)len);
    put_i32(copy + len - 3 * 30 * 4 - 4, -30);
    CHECK(feed(bus, BCT_CH_CAVITY, copy, (size_t)len) == 0, "cavity with n = -30 delivered");
}

/* Encodes chunk `index` of the grid message in buf as its own datagram. */
static int chunk_of(const uint8_t *msg, int total, int index, int count, int size, int64_t msg_seq, uint8_t *out)
{
    bct_chunk_t c = {.run_id = FUZZ_RUN_ID, .step = 1, .seq = index, .publisher = "p", .channel = BCT_CH_STRAIN,
                     .msg_seq = msg_seq, .total_size = total, .index = index, .count = count, .size = size,
                     .data = (uint8_t *)msg + (size_t)index * FUZZ_CHUNK_BYTES};
    int n = bct_chunk_t_encoded_size(&c);
    bct_chunk_t_encode(out, 0, n, &c);
    return n;
}

static void test_chunks(bct_bus *bus)
{
    static uint8_t msg[4096], dg[4096], big[8192];
    int total = encode_grid(64), count = (total + FUZZ_CHUNK_BYTES - 1) / FUZZ_CHUNK_BYTES, n, got = 0;
    memcpy(msg, buf, (size_t)total);
    CHECK(count >= 3, "grid of %d bytes is not several chunks", total);
    /* Chunk 0, then a chunk of the same message claiming a bigger one. */
    n = chunk_of(msg, total, 0, count, FUZZ_CHUNK_BYTES, 9, dg);
    fuzz_bus_receive(bus, BCT_CH_STRAIN ".CHUNK", dg, (size_t)n);
    n = chunk_of(big, 40 * FUZZ_CHUNK_BYTES, 39, 40, FUZZ_CHUNK_BYTES, 9, dg);
    fuzz_bus_receive(bus, BCT_CH_STRAIN ".CHUNK", dg, (size_t)n);
    /* A chunk shorter than its place. */
    n = chunk_of(msg, total, 1, count, 3, 9, dg);
    int64_t r0 = rejected(bus);
    fuzz_bus_receive(bus, BCT_CH_STRAIN ".CHUNK", dg, (size_t)n);
    CHECK(rejected(bus) == r0 + 1, "short chunk not rejected");
    /* The rest, right: the message arrives whole. */
    for (int i = 1; i < count; i++) {
        int size = total - i * FUZZ_CHUNK_BYTES < FUZZ_CHUNK_BYTES ? total - i * FUZZ_CHUNK_BYTES : FUZZ_CHUNK_BYTES;
        n = chunk_of(msg, total, i, count, size, 9, dg);
        fuzz_bus_receive(bus, BCT_CH_STRAIN ".CHUNK", dg, (size_t)n);
    }
    bct_bus_msg *m;
    while ((m = bct_bus_next(bus, 0))) {
        bct_grid3d_t *g = m->msg;
        bct_error err = {0};
        CHECK(m->type == BCT_MSG_GRID && g->n == 64 && g->values[63] == 63.0f &&
              bct_grid_msg_check(g, &fuzz_domain, &err) == 0, "reassembled grid differs: %s", err.msg);
        got++;
        bct_bus_msg_destroy(m);
    }
    CHECK(got == 1, "reassembled %d messages, expected 1", got);
    fuzz_bus_reset(bus);
}

/* First chunks of three messages, each declaring 400 MiB: at most 1 GiB is
 * held for partial messages, so the third drops the oldest (a forged stream
 * cannot reserve 16 x 512 MiB). */
static void test_partial_budget(bct_bus *bus)
{
    static uint8_t dg[4096], data[FUZZ_CHUNK_BYTES];
    int total = 400 << 20, count = total / FUZZ_CHUNK_BYTES;
    bct_bus_stats before, after;
    bct_bus_stats_get(bus, &before);
    for (int m = 0; m < 3; m++) {
        int n = chunk_of(data, total, 0, count, FUZZ_CHUNK_BYTES, 100 + m, dg);
        fuzz_bus_receive(bus, BCT_CH_STRAIN ".CHUNK", dg, (size_t)n);
    }
    bct_bus_stats_get(bus, &after);
    int64_t held = 0;
    int used = 0;
    for (int i = 0; i < MAX_PARTIAL; i++) {
        held += bus->part[i].used ? bus->part[i].total : 0;
        used += bus->part[i].used && bus->part[i].msg_seq == 100;
    }
    CHECK(after.partials_dropped - before.partials_dropped == 1 && held <= MAX_PARTIAL_BYTES && used == 0,
          "3 x 400 MiB partials: %lld dropped (want 1), %lld bytes held, oldest kept %d",
          (long long)(after.partials_dropped - before.partials_dropped), (long long)held, used);
    fuzz_bus_reset(bus);
}

static void test_forged_seq(bct_bus *bus)
{
    bct_bus_stats before, after;
    bct_bus_stats_get(bus, &before);
    bct_heartbeat_t hb = {.run_id = FUZZ_RUN_ID, .name = "forger", .role = "b", .host = ""};
    int64_t seqs[] = {1, INT64_MAX, 2, INT64_MIN, 3, 4};
    for (size_t i = 0; i < sizeof seqs / sizeof *seqs; i++) {
        hb.seq = seqs[i];
        int len = bct_heartbeat_t_encoded_size(&hb);
        bct_heartbeat_t_encode(buf, 0, len, &hb);
        fuzz_bus_receive(bus, BCT_CH_HEARTBEAT, buf, (size_t)len);
    }
    fuzz_bus_drain(bus);
    bct_bus_stats_get(bus, &after);
    CHECK(after.lost - before.lost == 0, "forged seqs counted %lld losses", (long long)(after.lost - before.lost));
    fuzz_bus_reset(bus);
}

static void test_grid_dims_overflow(void)
{
    bct_grid3d_t g = {.step = 1, .layout = BCT_GRID3D_T_REGULAR, .nx = 1 << 30, .ny = 1 << 30, .nz = 1 << 30,
                      .n = 64, .values = values};
    bct_error err = {0};
    CHECK(bct_grid_msg_check(&g, &fuzz_domain, &err) != 0 && strstr(err.msg, "do not match"),
          "grid 2^30 x 2^30 x 2^30 with 64 values accepted: '%s'", err.msg);
    g.nx = 4, g.ny = 4, g.nz = -4;
    CHECK(bct_grid_msg_check(&g, &fuzz_domain, &err) != 0, "negative nz accepted");
}

/* A sub-box offset near INT_MAX (fuzz_msg, CI of 2026-12-13): offset + nx
 * overflowed int before it was compared; UBSan fails this in build-asan. */
static void test_grid_offset_overflow(void)
{
    bct_grid3d_t g = {.step = 1, .layout = BCT_GRID3D_T_LATTICE, .nx = 4, .ny = 4, .nz = 4, .n = 64,
                      .offset = {2147483647, 0, 0}, .values = values};
    bct_error err = {0};
    CHECK(bct_grid_msg_check(&g, &fuzz_domain, &err) != 0 && strstr(err.msg, "outside"),
          "sub-box at offset 2^31-1 accepted: '%s'", err.msg);
    g.offset[0] = 0, g.offset[2] = 2147483647 - 2;
    CHECK(bct_grid_msg_check(&g, &fuzz_domain, &err) != 0 && strstr(err.msg, "outside"),
          "sub-box at z offset 2^31-3 accepted: '%s'", err.msg);
    g.offset[2] = 0;
    CHECK(bct_grid_msg_check(&g, &fuzz_domain, &err) == 0, "a 4^3 sub-box at the origin refused: %s", err.msg);
}

/* A 4^3 strain grid with an outcome of 3 skin nodes, as a plugin makes it. */
static float skin[3 * BCT_SKIN_STRIDE];
static bct_outcome outcome;
static void grid_with_outcome(bct_grid *g)
{
    for (int s = 0; s < 64; s++)
        values[s] = (float)s;
    for (int v = 0; v < BCT_OUTCOME_N; v++)
        outcome.values[v] = 0.25 * v - 1;
    for (int f = 0; f < 3 * BCT_SKIN_STRIDE; f++)
        skin[f] = (float)f * 1.5f - 7;
    outcome.n_skin = 3, outcome.skin = skin;
    *g = (bct_grid){.layout = BCT_GRID_LATTICE, .nx = 4, .ny = 4, .nz = 4, .quantity = "q", .unit = "1",
                    .unit_raw = "J/m^3", .max_value = 2, .values = values, .outcome = &outcome};
}

/* The outcome goes out with bct_grid_to_msg, over the (in-process) wire, and
 * comes back through bct_grid_view bit for bit. */
static void test_outcome_round_trip(bct_bus *bus)
{
    bct_grid g;
    grid_with_outcome(&g);
    bct_grid3d_t m;
    bct_grid_to_msg(&g, 1, &m);
    m.run_id = FUZZ_RUN_ID;
    CHECK(m.n_outcome == BCT_OUTCOME_N && m.n_skin == 3 * BCT_SKIN_STRIDE, "to_msg: %d outcome, %d skin",
          m.n_outcome, m.n_skin);
    int len = bct_grid3d_t_encoded_size(&m);
    bct_grid3d_t_encode(buf, 0, len, &m);
    fuzz_bus_receive(bus, BCT_CH_STRAIN, buf, (size_t)len);
    bct_bus_msg *got = bct_bus_next(bus, 0);
    CHECK(got && got->type == BCT_MSG_GRID, "grid with an outcome not delivered");
    if (got) {
        bct_error err = {0};
        CHECK(bct_grid_msg_check(got->msg, &fuzz_domain, &err) == 0, "grid with an outcome refused: %s", err.msg);
        bct_grid_msg_view v;
        bct_grid_view(got->msg, &v);
        const bct_outcome *o = v.grid.outcome;
        CHECK(o == &v.outcome, "the view's outcome is not its own storage");
        CHECK(o && memcmp(o->values, outcome.values, sizeof outcome.values) == 0, "outcome values differ");
        CHECK(o && o->n_skin == 3 && memcmp(o->skin, skin, sizeof skin) == 0, "skin differs (%d nodes)",
              o ? o->n_skin : -1);
        CHECK(v.grid.values[63] == 63 && v.grid.max_value == 2, "grid values differ");
        bct_bus_msg_destroy(got);
    }
    /* No outcome: the view says so. */
    len = encode_grid(64);
    fuzz_bus_receive(bus, BCT_CH_STRAIN, buf, (size_t)len);
    got = bct_bus_next(bus, 0);
    if (got) {
        bct_grid_msg_view v;
        bct_grid_view(got->msg, &v);
        CHECK(v.grid.outcome == NULL, "a grid without outcome viewed with one");
        bct_bus_msg_destroy(got);
    }
    fuzz_bus_reset(bus);
}

/* Refused with a reason: a partial list, a broken skin stride, skin without
 * values, NaN or infinity anywhere in it; a lying skin count on the wire. */
static void test_outcome_malformed(bct_bus *bus)
{
    bct_grid g;
    grid_with_outcome(&g);
    bct_grid3d_t m;
    bct_error err = {0};
    struct { int n_outcome, n_skin, nan_at; const char *why; } bad[] = {
        {3, 24, -1, "3 outcome values, expected 0 or"},
        {BCT_OUTCOME_N, 7, -1, "7 skin floats, not a multiple of 8"},
        {BCT_OUTCOME_N, -8, -1, "-8 skin floats"},
        {0, 24, -1, "3 skin nodes without outcome values"},
        {BCT_OUTCOME_N, 24, 5, "outcome dent_depth_mm is not finite"},
        {BCT_OUTCOME_N, 24, 100 + 14, "skin node 1 value 6 is not finite"},
    };
    for (size_t b = 0; b < sizeof bad / sizeof *bad; b++) {
        grid_with_outcome(&g);
        bct_grid_to_msg(&g, 1, &m);
        m.n_outcome = bad[b].n_outcome, m.n_skin = bad[b].n_skin;
        if (bad[b].nan_at >= 100)
            skin[bad[b].nan_at - 100] = INFINITY;
        else if (bad[b].nan_at >= 0)
            outcome.values[bad[b].nan_at] = NAN;
        err.msg[0] = 0;
        CHECK(bct_grid_msg_check(&m, &fuzz_domain, &err) != 0 && strstr(err.msg, bad[b].why),
              "case %zu: want '%s', got '%s'", b, bad[b].why, err.msg);
    }
    grid_with_outcome(&g);
    bct_grid_to_msg(&g, 1, &m);
    m.run_id = FUZZ_RUN_ID;
    int len = bct_grid3d_t_encoded_size(&m);
    bct_grid3d_t_encode(buf, 0, len, &m);
    static uint8_t copy[65536];
    int32_t counts[] = {-8, 25, 1 << 29, INT32_MAX};
    for (size_t i = 0; i < sizeof counts / sizeof *counts; i++) {
        memcpy(copy, buf, (size_t)len);
        put_i32(copy + len - (int)sizeof skin - 4, counts[i]); /* n_skin, before the skin floats */
        int64_t r0 = rejected(bus);
        CHECK(feed(bus, BCT_CH_STRAIN, copy, (size_t)len) == 0 && rejected(bus) == r0 + 1,
              "grid with n_skin = %d delivered or not counted", counts[i]);
    }
    for (int cut = len - (int)sizeof skin - 8 - 8 * BCT_OUTCOME_N; cut < len; cut++)
        CHECK(feed(bus, BCT_CH_STRAIN, buf, (size_t)cut) == 0, "outcome grid cut at %d of %d delivered", cut, len);
}

int main(void)
{
    bct_bus *bus = fuzz_bus_get();
    test_every_type_delivered(bus);
    test_lying_lengths(bus);
    test_chunks(bus);
    test_forged_seq(bus);
    test_partial_budget(bus);
    test_grid_dims_overflow();
    test_grid_offset_overflow();
    test_outcome_round_trip(bus);
    test_outcome_malformed(bus);
    bct_bus_destroy(bus);
    if (check_failures)
        return 1;
    printf("wire: all checks passed\n");
    return 0;
}
