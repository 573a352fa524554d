/* test_resume.c - bct_record_reopen: a record is cut back to a checkpoint
 * step and a resumed run appends to it. Written whole (10 steps) then cut to
 * step 6, and written by a child SIGKILLed mid-run then cut to an earlier step
 * and to its last row; after new steps with different values every row,
 * cavity and field reads back as the old run's up to the cut and the new
 * run's after it, no step is doubled, repeated steps are still refused, and
 * the XDMF sidecar references exactly the datasets' rows. Reopening a
 * foreign, newer or missing file fails with the file named.
 * Usage: test_resume WORKDIR */
#include "check.h"
#include "synth.h"
#include "tooltest.h"
#include "record.h"
#include "xdmf_check.h"

#include <hdf5.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

int check_failures = 0;
static char dir[512];
#define NEW_SHAPES 25         /* the resumed run's cavities: another shrink rate */

static const char *in_dir(const char *name)
{
    return tt_path(dir, name);
}

/* ---- the resumed run's values: all different from synth.c's ------------- */

static float new_strain(int step, int i, int j, int k)
{
    return (float)(i + j + k) * 0.5f + 1000.0f + (float)step;
}

static float new_tgf(int step, int i, int j, int k)
{
    return -(float)(i * k) - (float)step;
}

static void new_row(int step, const bct_cavity *c, bct_record_row *row)
{
    syn_row(step, NEW_SHAPES, c, row);
    row->strain_max = 500.0 + step;
    row->wall_s[1] = 9.0;
}

/* One step of the resumed run: cavity, both fields over the whole lattice
 * (TGF every step, unlike synth.c), row. */
static int new_step(bct_record *r, int step, bct_error *err)
{
    bct_hcp h;
    syn_lattice(&h);
    float *e = malloc(h.n * sizeof *e), *t = malloc(h.n * sizeof *t);
    for (size_t s = 0; s < h.n; s++) {
        int i, j, k;
        bct_hcp_ijk(&h, s, &i, &j, &k);
        e[s] = new_strain(step, i, j, k);
        t[s] = new_tgf(step, i, j, k);
    }
    bct_grid ge = { .layout = BCT_GRID_LATTICE, .nx = SYN_NX, .ny = SYN_NY, .nz = SYN_NZ,
                    .max_value = 500.0 + step, .values = e };
    bct_grid gt = ge;
    gt.values = t;
    gt.max_value = 600.0 + step;
    bct_cavity c;
    bct_record_row row;
    syn_cavity(step, NEW_SHAPES, &c);
    new_row(step, &c, &row);
    int rc = bct_record_cavity(r, step, &c, err);
    if (rc == 0)
        rc = bct_record_field(r, "strain_energy", step, &ge, err);
    if (rc == 0)
        rc = bct_record_field(r, "tgf", step, &gt, err);
    if (rc == 0)
        rc = bct_record_step(r, &row, err);
    bct_record_cavity_free(&c);
    free(e);
    free(t);
    return rc;
}

/* ---- what the file must hold: old run through `kept`, new run after ------ */

typedef struct expect {
    int old_shapes;             /* nsteps argument the old run used */
    int32_t kept, last;         /* last old step kept, last step written */
} expect;

static int same_row(const bct_record_row *a, const bct_record_row *b)
{
    return a->step == b->step && a->t_days == b->t_days && a->volume_mm3 == b->volume_mm3 &&
           a->centroid_mm[2] == b->centroid_mm[2] && a->diameters_mm[0] == b->diameters_mm[0] &&
           a->cells == b->cells && a->strain_max == b->strain_max &&
           a->wall_s[1] == b->wall_s[1] && a->closed == b->closed;
}

static void check_rows(bct_record_reader *rd, const expect *x)
{
    size_t n, bad = 0;
    const bct_record_row *rows = bct_record_reader_rows(rd, &n);
    CHECK(n == (size_t)x->last + 1, "%zu rows, want %d", n, x->last + 1);
    CHECK(bct_record_reader_last_step(rd) == x->last, "reader's last step %d, want %d",
          bct_record_reader_last_step(rd), x->last);
    for (size_t s = 0; s < n; s++) {
        bct_cavity c;
        bct_record_row want;
        int old = (int32_t)s <= x->kept;
        syn_cavity((int)s, old ? x->old_shapes : NEW_SHAPES, &c);
        if (old)
            syn_row((int)s, x->old_shapes, &c, &want);
        else
            new_row((int)s, &c, &want);
        bct_record_cavity_free(&c);
        bad += !same_row(&rows[s], &want);
    }
    CHECK(bad == 0, "%zu of %zu rows are not the old run's up to step %d and the new run's "
          "after it", bad, n, x->kept);
}

static int same_sites(const bct_cavity *a, const bct_cavity *b)
{
    int same = a->n == b->n;
    for (int32_t q = 0; same && q < a->n; q++)
        same = a->i[q] == b->i[q] && a->j[q] == b->j[q] && a->k[q] == b->k[q];
    return same;
}

static void check_cavities(bct_record_reader *rd, const expect *x)
{
    size_t n, bad = 0, order = 0;
    const int32_t *steps = bct_record_reader_cavity_steps(rd, &n);
    CHECK(n == (size_t)x->last + 1, "%zu cavity entries, want one per step (%d)", n, x->last + 1);
    for (size_t e = 0; e < n; e++)
        order += steps[e] != (int32_t)e;
    CHECK(order == 0, "cavity entries are steps 0..%d once each (%zu out of place)", x->last,
          order);
    for (int32_t s = 0; s <= x->last; s++) {
        bct_cavity got, want;
        bct_error err = { 0 };
        syn_cavity(s, s <= x->kept ? x->old_shapes : NEW_SHAPES, &want);
        int rc = bct_record_reader_cavity(rd, s, &got, &err);
        bad += rc != 1 || !same_sites(&got, &want);
        bct_record_cavity_free(&got);
        bct_record_cavity_free(&want);
    }
    CHECK(bad == 0, "%zu cavities differ from the run that wrote their step", bad);
}

/* Field steps: strain every step; TGF every other step in the old run, every
 * step in the new one. */
static void check_field_steps(bct_record_reader *rd, const expect *x)
{
    size_t ne, nt, bad = 0, at = 0;
    const int32_t *se = bct_record_reader_field_steps(rd, "strain_energy", &ne);
    const int32_t *st = bct_record_reader_field_steps(rd, "tgf", &nt);
    CHECK(ne == (size_t)x->last + 1, "%zu strain fields, want %d", ne, x->last + 1);
    for (size_t e = 0; e < ne; e++)
        bad += se[e] != (int32_t)e;
    for (int32_t s = 0; s <= x->last; s++)
        if (s > x->kept || s % 2 == 0)
            bad += at >= nt || st[at++] != s;
    CHECK(bad == 0 && at == nt, "field step indexes: %zu wrong, tgf %zu entries, want %zu", bad,
          nt, at);
}

static size_t field_errors(bct_record_reader *rd, const char *name, int32_t s, const expect *x)
{
    float *v = NULL;
    double mx = 0;
    bct_error err = { 0 };
    if (bct_record_reader_field(rd, name, s, &v, &mx, &err) != 1)
        return 1;
    int old = s <= x->kept, tgf = strcmp(name, "tgf") == 0;
    double want_max = old ? (tgf ? 2.0 : 100.0 + s) : (tgf ? 600.0 : 500.0) + s;
    size_t bad = mx != want_max;
    bct_hcp h;
    syn_lattice(&h);
    for (size_t q = 0; q < h.n; q++) {
        int i, j, k;
        bct_hcp_ijk(&h, q, &i, &j, &k);
        float want = !old ? (tgf ? new_tgf(s, i, j, k) : new_strain(s, i, j, k))
                   : tgf ? (syn_tgf_in_box(i, j, k) ? syn_tgf(s, i, j, k) : 0.0f)
                         : syn_strain(s, i, j, k);
        bad += v[q] != want;
    }
    free(v);
    return bad;
}

static void check_fields(bct_record_reader *rd, const expect *x)
{
    size_t bad = 0;
    for (int32_t s = 0; s <= x->last; s++) {
        bad += field_errors(rd, "strain_energy", s, x);
        if (s > x->kept || s % 2 == 0)
            bad += field_errors(rd, "tgf", s, x);
    }
    CHECK(bad == 0, "%zu field values or maxima differ from the run that wrote their step", bad);
}

static void check_xdmf(const char *h5, const char *xdmf, const expect *x)
{
    xdmf_summary s;
    int grids = x->last + 1;
    xdmf_check(xdmf, h5, &s);
    CHECK(s.parsed && s.version3 && s.collection == 1 && s.grids == grids && s.times_ok == grids &&
          s.times_increase && s.first_step == 0 && s.last_step == x->last,
          "%s: %d grids of steps 0..%d with their times (got %d grids, %d..%d, %d times ok)",
          xdmf, grids, x->last, s.grids, s.first_step, s.last_step, s.times_ok);
    /* Each grid: its cavity, its strain energy and the latest tgf. */
    CHECK(s.attributes == 3 * grids && s.values_ok == 2 * grids && s.values_checked == 2 * grids &&
          s.cavities_ok == grids,
          "%s: %d attributes, each the reader's cavity or field of its step (got %d, %d + %d ok)", xdmf,
          3 * grids, s.attributes, s.values_ok, s.cavities_ok);
    CHECK(s.refs == 2 * grids + s.attributes && s.refs_ok == s.refs,
          "%s: every reference names a dataset with its true dimensions (%d of %d)", xdmf,
          s.refs_ok, s.refs);
}

static void check_record(const char *path, const char *xdmf, const expect *x)
{
    bct_error err = { 0 };
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(rd != NULL, "open the resumed record: %s", err.msg);
    if (!rd)
        return;
    CHECK(bct_record_reader_complete(rd) == 1, "%s was closed by the resumed writer", path);
    check_rows(rd, x);
    check_cavities(rd, x);
    check_field_steps(rd, x);
    check_fields(rd, x);
    bct_record_reader_close(rd);
    check_xdmf(path, xdmf, x);
}

/* ---- resuming ------------------------------------------------------------ */

/* Reopens path keeping steps <= keep, checks the refusal of a step that is
 * not new, appends new steps up to last, closes. Returns the kept last step. */
static int32_t resume(const char *path, int32_t keep, int32_t last, char *xdmf, size_t xn)
{
    bct_error err = { 0 };
    bct_record *r = bct_record_reopen(path, keep, &err);
    CHECK(r != NULL, "reopen %s keeping step %d: %s", path, keep, err.msg);
    if (!r)
        return -2;
    int32_t kept = bct_record_last_step(r);
    snprintf(xdmf, xn, "%s", bct_record_xdmf_path(r));
    bct_record_row row = { .step = kept, .t_days = kept * SYN_DT };
    CHECK(kept < 0 || (bct_record_step(r, &row, &err) == -1 &&
                       strstr(err.msg, "recorded after step")),
          "step %d is already in the reopened record and must be refused: %s", kept, err.msg);
    for (int32_t s = kept + 1; s <= last; s++)
        if (new_step(r, s, &err) < 0) {
            CHECK(0, "append step %d after reopen: %s", s, err.msg);
            break;
        }
    CHECK(bct_record_close(r, &err) == 0, "close: %s", err.msg);
    return kept;
}

static void test_closed_record(void)
{
    bct_error err = { 0 };
    const char *path = in_dir("resume.h5");
    CHECK(syn_write(path, 10, &err) == 0, "write 10 steps: %s", err.msg);
    /* The new run must really differ where it overwrites: */
    bct_cavity a, b;
    syn_cavity(8, 10, &a);
    syn_cavity(8, NEW_SHAPES, &b);
    CHECK(a.n != b.n, "old and new cavities of step 8 differ (%d vs %d sites)", a.n, b.n);
    bct_record_cavity_free(&a);
    bct_record_cavity_free(&b);
    char xdmf[700];
    int32_t kept = resume(path, 6, 12, xdmf, sizeof xdmf);
    CHECK(kept == 6, "last step after reopening with keep_through 6: %d", kept);
    expect x = { .old_shapes = 10, .kept = 6, .last = 12 };
    check_record(path, xdmf, &x);
    /* Reopen once more without dropping anything: a plain continuation. */
    kept = resume(path, 1000, 14, xdmf, sizeof xdmf);
    CHECK(kept == 12, "keep_through past the end keeps every row: last step %d", kept);
    x.last = 14;
    check_record(path, xdmf, &x);
    /* Keep nothing: the record starts over (lattice and meta stay). */
    kept = resume(path, -1, 3, xdmf, sizeof xdmf);
    CHECK(kept == -1, "keep_through -1 leaves no row: last step %d", kept);
    x.kept = -1;
    x.last = 3;
    check_record(path, xdmf, &x);
}

/* Runs a writer, SIGKILLs it delay_us after step `until` was acknowledged;
 * returns the last acknowledged step. */
static int32_t killed_record(const char *path, int32_t until, int delay_us)
{
    int fd, status;
    int pid = syn_spawn_writer(path, &fd);
    CHECK(pid > 0, "fork the writer");
    if (pid <= 0)
        return -1;
    int32_t acked = syn_wait_acks(fd, until);
    usleep((useconds_t)delay_us);
    acked = syn_kill_writer(pid, fd, acked, &status);
    CHECK(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL, "writer died of SIGKILL");
    return acked;
}

static void test_killed_record(int32_t until, int delay_us, int to_checkpoint)
{
    char name[64], xdmf[700];
    snprintf(name, sizeof name, "killed_%d.h5", (int)until);
    const char *path = in_dir(name);
    int32_t acked = killed_record(path, until, delay_us);
    printf("killed the writer after %d finished steps\n", acked + 1);
    /* Either back to an earlier checkpoint, or on from the last row (which
     * drops the cavity/fields of a step the kill interrupted). */
    int32_t keep = to_checkpoint ? until - 5 : INT32_MAX;
    int32_t kept = resume(path, keep, acked + 6, xdmf, sizeof xdmf);
    CHECK(to_checkpoint ? kept == keep : kept >= acked,
          "reopened killed record ends at step %d (keep %d, acknowledged %d)", kept, keep, acked);
    expect x = { .old_shapes = 40, .kept = kept, .last = acked + 6 };
    check_record(path, xdmf, &x);
    if (system("command -v h5dump >/dev/null 2>&1") == 0) {
        char cmd[800];
        snprintf(cmd, sizeof cmd, "h5dump -d /series/step '%s' >/dev/null", path);
        CHECK(system(cmd) == 0, "h5dump reads the resumed record without h5clear: %s", cmd);
    }
}

/* ---- refusals -------------------------------------------------------------- */

static void expect_refused(const char *path, const char *what)
{
    bct_error err = { 0 };
    bct_record *r = bct_record_reopen(path, 3, &err);
    CHECK(r == NULL, "reopening %s must fail", path);
    bct_record_close(r, NULL);
    CHECK(strstr(err.msg, path) && strstr(err.msg, what), "message must name %s and say '%s': %s",
          path, what, err.msg);
}

static void test_refusals(void)
{
    const char *foreign = in_dir("foreign.h5");
    hid_t f = H5Fcreate(foreign, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t n = 4;
    hid_t s = H5Screate_simple(1, &n, NULL);
    hid_t d = H5Dcreate2(f, "temperature", H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT,
                         H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
    expect_refused(foreign, "not a bct record");
    expect_refused(in_dir("missing.h5"), "No such file");
    const char *newer = in_dir("newer.h5");
    bct_error err = { 0 };
    CHECK(syn_write(newer, 2, &err) == 0, "%s", err.msg);
    f = H5Fopen(newer, H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    int v = BCT_RECORD_FORMAT_VERSION + 1;
    H5Awrite(a, H5T_NATIVE_INT, &v);
    H5Aclose(a);
    H5Fclose(f);
    expect_refused(newer, "newer");
}

int main(int argc, char **argv)
{
    snprintf(dir, sizeof dir, "%s", argc > 1 ? argv[1] : ".");
    mkdir(dir, 0755);
    test_closed_record();
    test_killed_record(20, 0, 1);
    test_killed_record(30, 700, 0);
    test_killed_record(25, 1500, 0);
    test_refusals();
    if (check_failures)
        fprintf(stderr, "test_resume: %d failures\n", check_failures);
    else
        printf("test_resume: ok\n");
    return check_failures ? 1 : 0;
}
