/* test_outcome.c - the healed-breast outcome in the record and the tools: a
 * record written through bct_record_append with outcomes at steps 0, 3, 6
 * reads back the identical values and skin at those steps and none at the
 * others; bct_record_reopen(keep_through) drops the outcome rows (values and
 * skin) of later steps and the resumed run appends new ones; a record from
 * before /outcome opens with no outcome, bct info and bct plot work on it,
 * and resuming it adds the group; bct info prints the "healed breast" block;
 * bct plot writes skin_distance.png, contours.png, outcome.png and a PLY with
 * one vertex per skin node; recorded-mechanics (bct replay) plays the
 * outcome back with the strain grid of its step.
 * Usage: test_outcome BCT_INFO BCT_PLOT WORKDIR */
#include "check.h"
#include "plugin_load.h"
#include "synth.h"
#include "tooltest.h"

#include <cairo.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int check_failures = 0;
static const char *info, *plot, *dir;
#define NSTEPS 8                /* outcomes at 0, 3, 6 */

static const char *in_dir(const char *name)
{
    return tt_path(dir, name);
}

/* The outcome steps of path are exactly want[0..n). */
static void check_steps(bct_record_reader *rd, const int32_t *want, size_t n, const char *what)
{
    size_t got;
    const int32_t *st = bct_record_reader_outcome_steps(rd, &got);
    CHECK(got == n, "%s: %zu outcome steps, want %zu", what, got, n);
    for (size_t e = 0; e < n && e < got; e++)
        CHECK(st[e] == want[e], "%s: outcome entry %zu is step %d, want %d", what, e, st[e], want[e]);
}

/* Values and skin of step s read back bit for bit. */
static void check_step(bct_record_reader *rd, int32_t s)
{
    bct_outcome want;
    syn_outcome(s, &want);
    double v[BCT_OUTCOME_N];
    CHECK(bct_record_reader_outcome(rd, s, v) == 1, "step %d has no outcome", s);
    CHECK(memcmp(v, want.values, sizeof v) == 0, "step %d: values differ (dent %g, want %g)", s,
          v[BCT_OUT_DENT_DEPTH], want.values[BCT_OUT_DENT_DEPTH]);
    float *skin;
    int32_t n;
    bct_error err = { 0 };
    CHECK(bct_record_reader_outcome_skin(rd, s, &skin, &n, &err) == 1, "step %d skin: %s", s, err.msg);
    CHECK(n == SYN_SKIN_N && skin && memcmp(skin, want.skin, sizeof(float) * SYN_SKIN_N * BCT_SKIN_STRIDE) == 0,
          "step %d: skin differs (%d nodes)", s, n);
    free(skin);
    free((float *)want.skin);
}

static void check_absent(bct_record_reader *rd, int32_t s)
{
    double v[BCT_OUTCOME_N];
    float *skin = (float *)1;
    int32_t n = -1;
    bct_error err = { 0 };
    CHECK(bct_record_reader_outcome(rd, s, v) == 0, "step %d has an outcome", s);
    CHECK(bct_record_reader_outcome_skin(rd, s, &skin, &n, &err) == 0 && skin == NULL && n == 0,
          "step %d has skin", s);
}

static bct_record_reader *open_or_fail(const char *path)
{
    bct_error err = { 0 };
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(rd != NULL, "open %s: %s", path, err.msg);
    return rd;
}

static void test_append_read(const char *rec)
{
    bct_error err = { 0 };
    CHECK(syn_write_outcome(rec, NSTEPS, &err) == 0, "write: %s", err.msg);
    bct_record_reader *rd = open_or_fail(rec);
    if (!rd)
        return;
    const int32_t want[3] = { 0, 3, 6 };
    check_steps(rd, want, 3, "written");
    for (int e = 0; e < 3; e++)
        check_step(rd, want[e]);
    check_absent(rd, 1);
    check_absent(rd, 7);
    size_t nf;
    bct_record_reader_field_steps(rd, "strain_energy", &nf);
    CHECK(nf >= 1, "the strain field went missing");
    bct_record_reader_close(rd);
}

/* Rows of /outcome/<name> read straight from the file. */
static long long h5_rows(const char *path, const char *name)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = f < 0 ? -1 : H5Dopen2(f, name, H5P_DEFAULT);
    hid_t sp = d < 0 ? -1 : H5Dget_space(d);
    hsize_t dims[2] = { 0, 0 };
    if (sp >= 0)
        H5Sget_simple_extent_dims(sp, dims, NULL);
    if (sp >= 0)
        H5Sclose(sp);
    if (d >= 0)
        H5Dclose(d);
    if (f >= 0)
        H5Fclose(f);
    return sp < 0 ? -1 : (long long)dims[0];
}

static void test_reopen(const char *rec)
{
    bct_error err = { 0 };
    CHECK(syn_write_outcome(rec, NSTEPS, &err) == 0, "write: %s", err.msg);
    bct_record *r = bct_record_reopen(rec, 4, &err);
    CHECK(r != NULL, "reopen: %s", err.msg);
    CHECK(bct_record_close(r, &err) == 0, "close: %s", err.msg);
    CHECK(h5_rows(rec, "/outcome/skin") == 2 * SYN_SKIN_N, "skin rows %lld after keep_through 4, want %d",
          h5_rows(rec, "/outcome/skin"), 2 * SYN_SKIN_N);
    CHECK(h5_rows(rec, "/outcome/dent_depth_mm") == 2 && h5_rows(rec, "/outcome/skin_counts") == 2,
          "outcome rows not cut to 2");
    bct_record_reader *rd = open_or_fail(rec);
    const int32_t kept[2] = { 0, 3 }, resumed[3] = { 0, 3, 6 };
    if (rd) {
        check_steps(rd, kept, 2, "kept through 4");
        check_step(rd, 3);
        check_absent(rd, 6);
        bct_record_reader_close(rd);
    }
    /* The resumed run writes steps 5.. again; step 6 gets its outcome back. */
    r = bct_record_reopen(rec, 4, &err);
    for (int s = 5; r && s < NSTEPS; s++)
        CHECK(syn_append_outcome(r, s, NSTEPS, &err) == 0, "append %d: %s", s, err.msg);
    CHECK(r && bct_record_close(r, &err) == 0, "resume: %s", err.msg);
    rd = open_or_fail(rec);
    if (rd) {
        check_steps(rd, resumed, 3, "resumed");
        check_step(rd, 6);
        bct_record_reader_close(rd);
    }
}

/* A record as written before /outcome existed: the group removed. */
static void make_old(const char *rec)
{
    bct_error err = { 0 };
    CHECK(syn_write(rec, 5, &err) == 0, "write: %s", err.msg);
    hid_t f = H5Fopen(rec, H5F_ACC_RDWR, H5P_DEFAULT);
    CHECK(f >= 0 && H5Ldelete(f, "/outcome", H5P_DEFAULT) >= 0, "cannot remove /outcome");
    if (f >= 0)
        H5Fclose(f);
}

static void test_old_record(const char *rec)
{
    char cmd[2048], out[16384];
    make_old(rec);
    bct_record_reader *rd = open_or_fail(rec);
    if (rd) {
        check_steps(rd, NULL, 0, "old record");
        check_absent(rd, 0);
        bct_record_reader_close(rd);
    }
    snprintf(cmd, sizeof cmd, "'%s' '%s'", info, rec);
    CHECK(tt_run(cmd, out, sizeof out) == 0 && strstr(out, "steps      : 5"), "bct info on an old record:\n%s", out);
    CHECK(strstr(out, "healed breast") == NULL, "bct info shows an outcome the record lacks:\n%s", out);
    const char *pd = in_dir("plots_old");
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s' --force", plot, rec, pd);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "bct plot on an old record:\n%s", out);
    struct stat st;
    CHECK(stat(in_dir("plots_old/volume.png"), &st) == 0, "no volume.png for an old record");
    CHECK(stat(in_dir("plots_old/skin_distance.png"), &st) != 0, "skin_distance.png without an outcome");
    /* Resuming it adds the group, and the new steps carry their outcomes. */
    bct_error err = { 0 };
    bct_record *r = bct_record_reopen(rec, 4, &err);
    CHECK(r != NULL, "reopen an old record: %s", err.msg);
    CHECK(r && syn_append_outcome(r, 6, NSTEPS, &err) == 0, "append to an old record: %s", err.msg);
    CHECK(r && bct_record_close(r, &err) == 0, "close: %s", err.msg);
    rd = open_or_fail(rec);
    const int32_t want[1] = { 6 };
    if (rd) {
        check_steps(rd, want, 1, "old record resumed");
        check_step(rd, 6);
        bct_record_reader_close(rd);
    }
}

static void test_info(const char *rec)
{
    char cmd[2048], out[16384], want[256];
    snprintf(cmd, sizeof cmd, "'%s' '%s'", info, rec);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "bct-info exit status:\n%s", out);
    bct_outcome o;
    syn_outcome(6, &o);
    free((float *)o.skin);
    tt_expect(out, "healed breast (mechanics step 6, day 3):");
    snprintf(want, sizeof want, "dent depth          %.4g mm, area beyond 2 mm 6.75 cm^2",
             o.values[BCT_OUT_DENT_DEPTH]);
    tt_expect(out, want);
    tt_expect(out, "volume deficit      7.75 cm^3");
    tt_expect(out, "nipple displacement (dx, dy, dz) = (8.75, 9.75, 10.75) mm");
    tt_expect(out, "BRA 11.75 mm, pBRA 12.75, pLBC 13.75, pUNR 14.75");
    tt_expect(out, "seroma              volume 0.75 mm^3, pressure 1.75 Pa");
    tt_expect(out, "cavity (deformed)   2.75 mm^3, scar 3.75 mm^3, mean skin distance 4.75 mm");
    /* The table: one line per outcome step (0, 3, 6), step 3 at day 1.5. */
    syn_outcome(3, &o);
    free((float *)o.skin);
    snprintf(want, sizeof want, "%6d %8.4g %12.4g %15.4g", 3, 1.5, o.values[BCT_OUT_DENT_DEPTH],
             7 + 3 / 8.0);
    tt_expect(out, want);
    int lines = 0;
    for (const char *l = strstr(out, "outcome    :"); l && (l = strchr(l, '\n')) && l[1] == ' '; l++)
        lines++;
    CHECK(lines == 3, "outcome table has %d lines, want 3:\n%s", lines, out);
}

/* Pixels of png that are clearly blue (a dent) and clearly red. */
static void count_hues(const char *png, long *blue, long *red)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(png);
    *blue = *red = 0;
    if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
        int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
        int stride = cairo_image_surface_get_stride(s);
        const unsigned char *d = cairo_image_surface_get_data(s);
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                const unsigned char *p = d + y * stride + 4 * x; /* B G R A (little endian) */
                *blue += p[0] > p[2] + 80;
                *red += p[2] > p[0] + 80;
            }
    }
    cairo_surface_destroy(s);
}

static void check_ply(const char *path)
{
    FILE *f = fopen(path, "r");
    CHECK(f != NULL, "no %s", path);
    if (!f)
        return;
    char line[512];
    int vertices = -1, rows = 0, header = 1, inward = 0;
    while (fgets(line, sizeof line, f)) {
        if (header) {
            sscanf(line, "element vertex %d", &vertices);
            header = strncmp(line, "end_header", 10) != 0;
            continue;
        }
        float x, y, z, d;
        unsigned r, g, b;
        if (sscanf(line, "%f %f %f %f %u %u %u", &x, &y, &z, &d, &r, &g, &b) == 7) {
            rows++;
            inward += d < 0 && b > r;
        }
    }
    fclose(f);
    CHECK(vertices == SYN_SKIN_N && rows == SYN_SKIN_N, "PLY: %d vertices declared, %d rows, want %d",
          vertices, rows, SYN_SKIN_N);
    CHECK(inward > 0, "PLY: no dented vertex coloured blue");
}

static void test_plot(const char *rec)
{
    char cmd[2048], out[16384];
    const char *pd = in_dir("plots");
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s' --what outcome --force", plot, rec, pd);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "bct-plot exit status:\n%s", out);
    static const char *const files[] = { "skin_distance.png", "contours.png", "outcome.png",
                                         "skin_healed.ply" };
    for (int i = 0; i < 4; i++) {
        struct stat st;
        char path[700];
        snprintf(path, sizeof path, "%s/%s", pd, files[i]);
        CHECK(stat(path, &st) == 0 && st.st_size > 1000, "%s missing or tiny", path);
    }
    char path[700];
    snprintf(path, sizeof path, "%s/skin_healed.ply", pd);
    check_ply(path);
    long blue, red;
    snprintf(path, sizeof path, "%s/skin_distance.png", pd);
    count_hues(path, &blue, &red);
    /* The dent (and the blue half of the colour bar) is blue; nothing moved outward, so
     * red shows in the colour bar only. */
    CHECK(blue > 2000, "skin_distance.png: %ld blue pixels", blue);
    CHECK(red > 500 && red < blue, "skin_distance.png: %ld red pixels (blue %ld)", red, blue);
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s' --what outcome", plot, rec, pd);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, "refusing to overwrite"),
          "bct-plot overwrote without --force:\n%s", out);
}

/* recorded-mechanics on rec: step 3 brings its outcome, step 4 none. */
static void test_playback(const char *rec)
{
    bct_loaded_plugin lp;
    bct_error err = { 0 };
    if (bct_plugin_open("recorded-mechanics", "mechanics", &lp, &err) < 0) {
        CHECK(0, "recorded-mechanics: %s", err.msg);
        return;
    }
    char kv[700];
    snprintf(kv, sizeof kv, "record=%s", rec);
    const char *const kvs[1] = { kv };
    bct_params *p = bct_params_create("test", "mechanics", kvs, 1);
    bct_domain d = { .nx = SYN_NX, .ny = SYN_NY, .nz = SYN_NZ, .site_radius_mm = SYN_R };
    void *self = NULL;
    CHECK(lp.ops->create(&d, p, &self, &err) == 0, "create: %s", err.msg);
    for (int32_t s = 3; self && s <= 4; s++) {
        bct_inputs in = { .step = s };
        bct_outputs out;
        memset(&out, 0, sizeof out);
        CHECK(lp.ops->step(self, &in, &out, &err) == 0, "step %d: %s", s, err.msg);
        const bct_outcome *o = out.grid.outcome;
        if (s == 4) {
            CHECK(o == NULL, "step 4 played back with an outcome");
            continue;
        }
        bct_outcome want;
        syn_outcome(s, &want);
        CHECK(o && memcmp(o->values, want.values, sizeof want.values) == 0 && o->n_skin == SYN_SKIN_N &&
                  memcmp(o->skin, want.skin, sizeof(float) * SYN_SKIN_N * BCT_SKIN_STRIDE) == 0,
              "step 3 played back without its recorded outcome");
        free((float *)want.skin);
    }
    if (self)
        lp.ops->destroy(self);
    bct_params_destroy(p);
    bct_plugin_close(&lp);
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: test_outcome BCT_INFO BCT_PLOT WORKDIR\n");
        return 2;
    }
    info = argv[1], plot = argv[2], dir = argv[3];
    mkdir(dir, 0755);
    const char *rec = in_dir("outcome.h5");
    test_append_read(rec);
    test_info(rec);
    test_plot(rec);
    test_playback(rec);
    test_reopen(in_dir("resume.h5"));
    test_old_record(in_dir("old.h5"));
    if (check_failures) {
        fprintf(stderr, "%d check(s) failed\n", check_failures);
        return 1;
    }
    printf("outcome: all checks passed\n");
    return 0;
}
