/* test_compare.c - bct-compare as a user runs it, on two records whose
 * curves are known in closed form: A (dt 0.5 d, days 0..10, ca-hcp) has
 * V = 40 cm^3 (1 - t/8), B (dt 0.25 d, days 0..9, another lattice, levelset)
 * V = 40 cm^3 (1 - t/6), both 0 after closure; A's centroid moves 0.1 mm/d
 * in z, B's 0.05 mm/d in x. Over the shared days 0..9 the printed summary
 * must be max |dV| = 10 cm^3 (25 % of V0) at day 6, rms dV = 40/sqrt(54)
 * cm^3, max centroid difference sqrt(0.0125) * 5.75 mm (the last day both
 * cavities are open), closure day 6 - 8 = -2 d; A against A all 0; a killed
 * writer's record is read and flagged; PNGs and JSON are written, not
 * overwritten without --force; exit 1 for a missing record (named), 2 for
 * bad usage. Usage: test_compare BCT_COMPARE WORKDIR */
#include "check.h"
#include "synth.h"
#include "tooltest.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int check_failures = 0;
static const char *tool, *dir;

#define V0_MM3 40000.0

/* One closed-form record: volume V0 (1 - t/t_close), 0 from t_close on;
 * diameters 40, 36, 32 mm scaled alike; centroid moving by vel mm/d. */
typedef struct shape {
    const char *plugin;
    double dt, t_close, vel[3];
    int nsteps, nx;
} shape;

static void shape_row(const shape *s, int step, bct_record_row *row)
{
    static const double d0[3] = { 40, 36, 32 }, c0[3] = { 10, 9.5, 7 };
    double t = step * s->dt, f = fmax(0, 1 - t / s->t_close);
    memset(row, 0, sizeof *row);
    row->step = step;
    row->t_days = t;
    row->volume_mm3 = V0_MM3 * f;
    for (int a = 0; a < 3; a++) {
        row->diameters_mm[a] = d0[a] * f;
        row->centroid_mm[a] = f > 0 ? c0[a] + s->vel[a] * t : 0;
    }
    row->cells = (int64_t)(row->volume_mm3 / 10);
    row->closed = f == 0;
}

static void write_shape(const char *path, const shape *s)
{
    bct_record_meta m;
    bct_error err = { 0 };
    syn_meta(&m);
    m.plugins[BCT_ROLE_HEALING] = s->plugin;
    m.dt_days = s->dt;
    m.dims[0] = s->nx;
    bct_record *r = bct_record_create(path, &m, 1, &err);
    CHECK(r != NULL, "%s", err.msg);
    for (int k = 0; r && k < s->nsteps; k++) {
        bct_record_row row;
        shape_row(s, k, &row);
        CHECK(bct_record_step(r, &row, &err) == 0, "%s", err.msg);
    }
    CHECK(bct_record_close(r, &err) == 0, "%s", err.msg);
}

/* The number after the first occurrence of label in out; NaN if absent. */
static double number_after(const char *out, const char *label)
{
    const char *p = strstr(out, label);
    return p ? strtod(p + strlen(label), NULL) : NAN;
}

static void expect_near(const char *out, const char *label, double want, double tol)
{
    double got = number_after(out, label);
    CHECK(fabs(got - want) <= tol, "\"%s\" %.9g, want %.9g:\n%s", label, got, want, out);
}

static int run_compare(const char *args, char *out, size_t n)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "'%s' %s", tool, args);
    return tt_run(cmd, out, n);
}

static void test_known(const char *a, const char *b)
{
    char args[2048], out[32768];
    snprintf(args, sizeof args, "'%s' '%s'", a, b);
    CHECK(run_compare(args, out, sizeof out) == 0, "A B exit status:\n%s", out);
    expect_near(out, "max |dV|", 10.0, 1e-6);
    expect_near(out, "cm^3 =", 25.0, 1e-6);
    expect_near(out, "V0 (A,", 40.0, 1e-9);
    expect_near(out, "V0 (A, 40 cm^3), at day", 6.0, 1e-9);
    expect_near(out, "rms dV", 40 / sqrt(54.0), 1e-5);
    expect_near(out, "max |d centroid disp|", sqrt(0.0125) * 5.75, 1e-5);
    expect_near(out, "mm, at day", 5.75, 1e-9);
    expect_near(out, "B - A = ", -2.0, 1e-9);
    tt_expect(out, "A 8 d, B 6 d");
    tt_expect(out, "shared days 0 to 9 d");
    tt_expect(out, "union of their days, 37 days");
    tt_expect(out, "ca-hcp 1.2.3");
    tt_expect(out, "levelset");
    tt_expect(out, "note: the lattices differ");
    tt_expect(out, "note: the time steps differ (A 0.5 d, B 0.25 d)");
    CHECK(strstr(out, "NOT closed") == NULL, "complete records are not flagged:\n%s", out);
}

/* The numbers of the first table row after the header line ending in header. */
static int table_row(const char *out, const char *header, int skip, double *v, int nv)
{
    const char *p = strstr(out, header);
    if (!p)
        return 0;
    p += strlen(header);
    for (int k = 0; k < skip && p; k++)
        p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL;
    int got = 0;
    for (char *end; p && got < nv; p = end) {
        v[got] = strtod(p, &end);
        if (end == p)
            break;
        got++;
    }
    return got;
}

/* Rows of the volume table: lines between its header and the blank line. */
static int table_rows(const char *out)
{
    const char *p = strstr(out, "|dA-dB| (mm)\n");
    int n = 0;
    for (p = p ? strchr(p, '\n') + 1 : NULL; p && *p && *p != '\n'; p = strchr(p, '\n') + 1)
        n++;
    return n;
}

static void test_table(const char *a, const char *b)
{
    char args[2048], out[32768];
    double v[10];
    snprintf(args, sizeof args, "'%s' '%s' --days 3,6", a, b);
    CHECK(run_compare(args, out, sizeof out) == 0, "--days exit status:\n%s", out);
    /* Day 6: A 40 (1 - 6/8) = 10 cm^3, B closed, dV -10 cm^3 = -25 %. */
    CHECK(table_row(out, "|dA-dB| (mm)\n", 1, v, 5) == 5 && v[0] == 6 && fabs(v[1] - 10) < 1e-4 &&
          fabs(v[2]) < 1e-4 && fabs(v[3] + 10) < 1e-4 && fabs(v[4] + 25) < 1e-2,
          "volume row of day 6:\n%s", out);
    /* Day 3: diameters A 0.625 x (40, 36, 32), B 0.5 x; B - A = -0.125 x. */
    CHECK(table_row(out, "B-A z\n", 0, v, 10) == 10 && v[0] == 3 && fabs(v[1] - 25) < 1e-2 &&
          fabs(v[5] - 18) < 1e-2 && fabs(v[7] + 5) < 1e-2 && fabs(v[9] + 4) < 1e-2,
          "diameter row of day 3:\n%s", out);
    snprintf(args, sizeof args, "'%s' '%s'", a, b);
    run_compare(args, out, sizeof out);
    /* 37 shared days, every 3rd (about 15 rows): days 0, 0.75, ..., 9. */
    CHECK(table_rows(out) == 13, "default rows %d:\n%s", table_rows(out), out);
    snprintf(args, sizeof args, "'%s' '%s' --every 4", a, b);
    run_compare(args, out, sizeof out);
    CHECK(table_rows(out) == 10, "--every 4 rows %d:\n%s", table_rows(out), out);
}

static void test_self(const char *a)
{
    char args[2048], out[32768];
    snprintf(args, sizeof args, "'%s' '%s'", a, a);
    CHECK(run_compare(args, out, sizeof out) == 0, "A A exit status:\n%s", out);
    expect_near(out, "max |dV|", 0, 0);
    expect_near(out, "rms dV", 0, 0);
    expect_near(out, "max |d centroid disp|", 0, 0);
    expect_near(out, "B - A = ", 0, 0);
    tt_expect(out, "shared days 0 to 10 d");
    CHECK(strstr(out, "note:") == NULL, "no notes for one record twice:\n%s", out);
}

/* A writer SIGKILLed after step 5: read, flagged, equal to the whole run so far. */
static void test_killed(void)
{
    char args[2048], out[32768];
    const char *whole = tt_path(dir, "whole.h5"), *killed = tt_path(dir, "killed.h5");
    bct_error err = { 0 };
    CHECK(syn_write(whole, 40, &err) == 0, "%s", err.msg);
    int fd, status;
    int pid = syn_spawn_writer(killed, &fd);
    int32_t acked = syn_kill_writer(pid, fd, syn_wait_acks(fd, 5), &status);
    snprintf(args, sizeof args, "'%s' '%s'", whole, killed);
    CHECK(run_compare(args, out, sizeof out) == 0, "killed record exit status:\n%s", out);
    tt_expect(out, "[NOT closed by the writer]");
    tt_expect(out, "note: B (");
    tt_expect(out, "was NOT closed by its writer");
    expect_near(out, "max |dV|", 0, 0);
    double to = number_after(out, "shared days 0 to");
    CHECK(to >= acked * SYN_DT && to < 20, "shared days up to %g, acknowledged %d:\n%s", to,
          (int)acked, out);
}

static void test_outputs(const char *a, const char *b)
{
    char args[4096], out[32768], json[8192];
    const char *fig = tt_path(dir, "fig"), *js = tt_path(dir, "cmp.json");
    remove(js);
    snprintf(args, sizeof args, "'%s' '%s' --out '%s' --json '%s' --force", a, b, fig, js);
    CHECK(run_compare(args, out, sizeof out) == 0, "--out exit status:\n%s", out);
    /* A is drawn in blue (0, 114, 178), B dashed in vermillion (213, 94, 0). */
    long blue = tt_check_png(tt_path(fig, "compare_volume.png"), 900, 600, 0, 114, 178);
    long red = tt_check_png(tt_path(fig, "compare_volume.png"), 900, 600, 213, 94, 0);
    CHECK(blue > 300 && red > 150, "both records on compare_volume.png: %ld, %ld", blue, red);
    tt_check_png(tt_path(fig, "compare_diameters.png"), 900, 600, 0, 114, 178);
    tt_check_png(tt_path(fig, "compare_centroid.png"), 900, 600, 0, 114, 178);
    tt_expect(out, "/fig/compare_centroid.png");
    FILE *f = fopen(js, "r");
    size_t n = f ? fread(json, 1, sizeof json - 1, f) : 0;
    json[n] = 0;
    if (f)
        fclose(f);
    expect_near(json, "\"max_abs_dV_cm3\" : ", 10, 1e-6);
    expect_near(json, "\"max_abs_dV_percent_of_v0_a\" : ", 25, 1e-6);
    expect_near(json, "\"rms_dV_cm3\" : ", 40 / sqrt(54.0), 1e-6);
    expect_near(json, "\"max_centroid_disp_diff_mm\" : ", sqrt(0.0125) * 5.75, 1e-6);
    expect_near(json, "\"closure_day_diff_days\" : ", -2, 1e-9);
    tt_expect(json, "\"both_closed\" : true");
    tt_expect(json, "\"healing\" : \"levelset\"");
}

static void test_refusals(const char *a, const char *b)
{
    char args[4096], out[32768];
    const char *fig = tt_path(dir, "fig"), *js = tt_path(dir, "new.json");
    remove(js);
    snprintf(args, sizeof args, "'%s' '%s' --out '%s' --json '%s'", a, b, fig, js);
    CHECK(run_compare(args, out, sizeof out) == 1 && strstr(out, "compare_volume.png: exists") &&
          strstr(out, "--force"), "existing PNG refused:\n%s", out);
    CHECK(access(js, F_OK) != 0, "a refusal writes nothing (%s exists)", js);
    snprintf(args, sizeof args, "'%s' '%s' --json '%s'", a, b, tt_path(dir, "cmp.json"));
    CHECK(run_compare(args, out, sizeof out) == 1 && strstr(out, "cmp.json: exists"),
          "existing JSON refused:\n%s", out);
    const char *nope = tt_path(dir, "nope.h5");
    snprintf(args, sizeof args, "'%s' '%s'", a, nope);
    CHECK(run_compare(args, out, sizeof out) == 1 && strstr(out, nope), "missing B:\n%s", out);
    snprintf(args, sizeof args, "'%s' '%s'", nope, b);
    CHECK(run_compare(args, out, sizeof out) == 1 && strstr(out, nope), "missing A:\n%s", out);
    static const char *const bad[] = { "", "'%s'", "'%s' '%s' --every 0", "'%s' '%s' --bogus 1",
                                       "'%s' '%s' --days x", "'%s' '%s' --every 2 --days 1",
                                       "'%s' '%s' third.h5" };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(args, sizeof args, bad[i], a, b);
        CHECK(run_compare(args, out, sizeof out) == 2 && strstr(out, "usage"), "bad usage %s:\n%s",
              args, out);
    }
    CHECK(run_compare("--help", out, sizeof out) == 0 && strstr(out, "example"), "--help:\n%s", out);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: test_compare BCT_COMPARE WORKDIR\n");
        return 2;
    }
    tool = argv[1];
    dir = argv[2];
    mkdir(dir, 0755);
    const shape sa = { "ca-hcp", 0.5, 8, { 0, 0, 0.1 }, 21, SYN_NX };
    const shape sb = { "levelset", 0.25, 6, { 0.05, 0, 0 }, 37, 30 };
    char a[1024], b[1024];
    snprintf(a, sizeof a, "%s/a.h5", dir);
    snprintf(b, sizeof b, "%s/b.h5", dir);
    write_shape(a, &sa);
    write_shape(b, &sb);
    test_known(a, b);
    test_table(a, b);
    test_self(a);
    test_killed();
    test_outputs(a, b);
    test_refusals(a, b);
    if (check_failures)
        fprintf(stderr, "test_compare: %d failures\n", check_failures);
    else
        printf("test_compare: ok\n");
    return check_failures ? 1 : 0;
}
