/* mkseeds.c - writes the seed corpus of the fuzz targets (committed under
 * bench/fuzz/corpus/<target>/; rerun only when a message type changes):
 * one valid datagram of every message type for fuzz_msg, a grid and a cavity
 * cut into chunks (in order, shuffled, with a duplicate) for fuzz_chunk, and
 * a small 4x4x4 record for fuzz_record. The config seeds are INI files
 * written by hand.
 * usage: mkseeds CORPUS_DIR */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "bus.h"
#include "record.h"

#define CB 128 /* FUZZ_CHUNK_BYTES of fuzz_bus.h */

static const char *corpus;

static void put(const char *target, const char *name, const void *a, size_t na, const void *b, size_t nb)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", corpus, target);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/%s/%s", corpus, target, name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(a, 1, na, f) != na || (nb && fwrite(b, 1, nb, f) != nb)) {
        perror(path);
        exit(1);
    }
    fclose(f);
}

/* Encoded message into buf (static, big enough for the seeds). */
#define ENCODE(type, m, buf, n) \
    do { n = type##_encoded_size(m); type##_encode(buf, 0, n, m); } while (0)

static uint8_t enc[65536];
static float values[64];
static double outcome[15];   /* BCT_OUTCOME_N */
static float skin[2 * 8];    /* two skin nodes of BCT_SKIN_STRIDE floats */
static int32_t ci[30], cj[30], ck[30];

/* A strain grid with a healed-breast outcome, so the seeds reach its checks. */
static bct_grid3d_t seed_grid(void)
{
    for (int s = 0; s < 64; s++)
        values[s] = (float)s / 8;
    for (int s = 0; s < 15; s++)
        outcome[s] = s - 3.5;
    for (int s = 0; s < 16; s++)
        skin[s] = (float)s / 4;
    return (bct_grid3d_t){.run_id = "fuzz", .step = 1, .seq = 5, .quantity = "strain_energy_normalised",
                          .unit = "1", .layout = BCT_GRID3D_T_LATTICE, .offset = {1, 1, 1},
                          .spacing_mm = {1, 1, 1}, .nx = 4, .ny = 4, .nz = 4, .max_value = 2.5,
                          .unit_raw = "J/m^3", .n = 64, .values = values, .n_outcome = 15,
                          .outcome = outcome, .n_skin = 16, .skin = skin};
}

static bct_cavity_t seed_cavity(void)
{
    for (int s = 0; s < 30; s++)
        ci[s] = s % 10, cj[s] = s / 10, ck[s] = 1;
    return (bct_cavity_t){.run_id = "fuzz", .step = 1, .seq = 6, .dims = {12, 12, 12}, .site_radius_mm = 0.5,
                          .volume_mm3 = 10.6, .centroid_mm = {1, 2, 3}, .diameters_mm = {4, 5, 6},
                          .cells = 1698, .n = 30, .i = ci, .j = cj, .k = ck};
}

static void msg_seed(const char *name, uint8_t type, const uint8_t *buf, int n)
{
    put("fuzz_msg", name, &type, 1, buf, (size_t)n);
}

static void msg_seeds(void)
{
    int n;
    bct_hello_t h = {.run_id = "fuzz", .step = -1, .seq = 1, .name = "healing", .role = "healing",
                     .plugin = "ca-hcp", .plugin_version = "1", .pid = 42, .host = "h"};
    ENCODE(bct_hello_t, &h, enc, n); msg_seed("hello", 0, enc, n);
    bct_heartbeat_t hb = {.run_id = "fuzz", .step = 3, .seq = 2, .name = "tgf", .role = "tgf", .pid = 7,
                          .host = "h", .utime = 1, .msgs_sent = 9, .rejected = 1, .step_wall_s = 0.1};
    ENCODE(bct_heartbeat_t, &hb, enc, n); msg_seed("heartbeat", 1, enc, n);
    bct_step_t st = {.run_id = "fuzz", .step = 4, .seq = 3, .phase = BCT_STEP_T_BEGIN, .t_days = 2,
                     .dt_days = 0.5, .roles = 15, .strain_step = 4, .tgf_step = 4, .cavity_step = 3, .reason = ""};
    ENCODE(bct_step_t, &st, enc, n); msg_seed("step", 2, enc, n);
    bct_step_done_t d = {.run_id = "fuzz", .step = 4, .seq = 4, .name = "mechanics", .role = "mechanics",
                         .message = "", .wall_s = 0.2, .input_digest = 1, .output_digest = 2};
    ENCODE(bct_step_done_t, &d, enc, n); msg_seed("done", 3, enc, n);
    bct_grid3d_t g = seed_grid();
    ENCODE(bct_grid3d_t, &g, enc, n); msg_seed("grid", 4, enc, n);
    bct_cavity_t c = seed_cavity();
    ENCODE(bct_cavity_t, &c, enc, n); msg_seed("cavity", 5, enc, n);
    int32_t missing[2] = {0, 2};
    bct_resend_t r = {.run_id = "fuzz", .step = 3, .seq = 7, .requester = "healing", .publisher = "",
                      .channel = "BCT_TGF", .msg_seq = -1, .nmissing = 2, .missing = missing};
    ENCODE(bct_resend_t, &r, enc, n); msg_seed("resend", 6, enc, n);
}

/* Cuts an encoded message into chunk datagrams, in the order given. */
static void chunk_seed(const char *name, uint8_t sel, const uint8_t *msg, int len, const int *order, int norder)
{
    static uint8_t out[65536];
    size_t pos = 0;
    int count = (len + CB - 1) / CB;
    for (int o = 0; o < norder; o++) {
        int i = order[o] % count, size = len - i * CB < CB ? len - i * CB : CB, n;
        bct_chunk_t c = {.run_id = "fuzz", .step = 1, .seq = 100 + o, .publisher = "mechanics",
                         .channel = sel % 2 ? BCT_CH_CAVITY : BCT_CH_STRAIN, .msg_seq = 5,
                         .total_size = len, .index = i, .count = count, .size = size,
                         .data = (uint8_t *)msg + i * CB};
        ENCODE(bct_chunk_t, &c, out + pos + 2, n);
        out[pos] = (uint8_t)(n & 0xff), out[pos + 1] = (uint8_t)(n >> 8);
        pos += 2 + (size_t)n;
    }
    put("fuzz_chunk", name, &sel, 1, out, pos);
    if (sel == 0) /* the same datagram also seeds the decoder target */
        put("fuzz_msg", "chunk", (uint8_t[]){7}, 1, out + 2, (size_t)(out[0] | out[1] << 8));
}

static void chunk_seeds(void)
{
    static uint8_t grid[4096], cav[4096];
    int ng, nc;
    bct_grid3d_t g = seed_grid();
    bct_cavity_t c = seed_cavity();
    ENCODE(bct_grid3d_t, &g, grid, ng);
    ENCODE(bct_cavity_t, &c, cav, nc);
    int in_order[] = {0, 1, 2, 3}, shuffled[] = {3, 1, 1, 0, 2};
    chunk_seed("grid-in-order", 0, grid, ng, in_order, 4);
    chunk_seed("grid-shuffled-dup", 0, grid, ng, shuffled, 5);
    chunk_seed("grid-missing-one", 0, grid, ng, in_order, 3);
    chunk_seed("cavity-in-order", 1, cav, nc, in_order, 4);
}

static void record_seed(const char *path)
{
    bct_domain d = {.nx = 4, .ny = 4, .nz = 4, .site_radius_mm = 0.5, .wound_radius_mm = 1,
                    .wound_center_mm = {1.5, 1.5, 1.5}, .dt_days = 0.5, .seed = 1, .run_id = "fuzz"};
    bct_record_meta m = {0};
    bct_error err = {0};
    bct_record_meta_from_domain(&m, &d);
    m.config_text = "[healing]\nplugin = ca-hcp\n";
    m.plugins[BCT_ROLE_HEALING] = "ca-hcp";
    m.plugin_versions[BCT_ROLE_HEALING] = "1";
    bct_record *r = bct_record_create(path, &m, 1, &err);
    seed_grid(); /* fills outcome[] and skin[] */
    static float v[64];
    int32_t i[3] = {1, 2, 1}, j[3] = {1, 1, 2}, k[3] = {1, 1, 1};
    for (int step = 0; r && step < 2; step++) {
        bct_cavity c = {.dims = {4, 4, 4}, .site_radius_mm = 0.5, .volume_mm3 = 3 - step,
                        .cells = 61 + step, .n = 3 - step, .i = i, .j = j, .k = k};
        for (int s = 0; s < 64; s++)
            v[s] = (float)(s % 5) / 4;
        bct_grid g = {.layout = BCT_GRID_LATTICE, .nx = 4, .ny = 4, .nz = 4, .quantity = "tgf",
                      .unit = "1", .unit_raw = "ng/ml", .max_value = 1, .values = v};
        bct_record_row row = {.step = step, .t_days = 0.5 * step, .volume_mm3 = c.volume_mm3, .cells = c.cells};
        /* The outcome of seed_grid (two skin nodes), so the reader's outcome paths are seeded. */
        bct_outcome o = {.n_skin = 2, .skin = skin};
        memcpy(o.values, outcome, sizeof o.values);
        if (bct_record_cavity(r, step, &c, &err) || bct_record_field(r, "strain_energy", step, &g, &err) ||
            bct_record_outcome(r, step, &o, &err) || bct_record_field(r, "tgf", step, &g, &err) ||
            bct_record_step(r, &row, &err))
            break;
    }
    if (!r || bct_record_close(r, &err)) {
        fprintf(stderr, "mkseeds: %s\n", err.msg);
        exit(1);
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: mkseeds CORPUS_DIR\n");
        return 2;
    }
    corpus = argv[1];
    mkdir(corpus, 0755);
    msg_seeds();
    chunk_seeds();
    char path[512];
    snprintf(path, sizeof path, "%s/fuzz_record", corpus);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/fuzz_record/record-4x4x4", corpus);
    record_seed(path);
    return 0;
}
