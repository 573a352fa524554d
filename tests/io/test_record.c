/* test_record.c - the record library: write a synthetic record, read every
 * number back, refuse overwrite without force, refuse foreign, truncated,
 * non-HDF5, newer-version and missing files with messages naming them, check
 * the XDMF sidecar's structure against the HDF5 file, and let h5dump read it.
 * Usage: test_record WORKDIR */
#include "check.h"
#include "synth.h"
#include "tooltest.h"
#include "record.h"
#include "xdmf_check.h"

#include <glib.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int check_failures = 0;
static char dir[512];
#define NSTEPS 7

static const char *in_dir(const char *name)
{
    return tt_path(dir, name);
}

static void check_meta(const bct_record_reader *rd)
{
    const bct_record_meta *m = bct_record_reader_meta(rd);
    bct_record_meta want;
    syn_meta(&want);
    CHECK(strcmp(m->run_id, "syn-0001") == 0, "run_id %s", m->run_id);
    CHECK(strcmp(m->config_text, want.config_text) == 0, "config text differs");
    CHECK(m->seed == 12345678901234ULL, "seed %llu", (unsigned long long)m->seed);
    CHECK(m->plugins[BCT_ROLE_HEALING] && strcmp(m->plugins[BCT_ROLE_HEALING], "ca-hcp") == 0,
          "healing plugin");
    CHECK(strcmp(m->plugin_versions[BCT_ROLE_HEALING], "1.2.3") == 0, "healing version");
    CHECK(strcmp(m->plugins[BCT_ROLE_MECHANICS], "prescribed") == 0, "mechanics plugin");
    CHECK(m->plugins[BCT_ROLE_TGF] == NULL, "tgf role absent must read as NULL");
    CHECK(m->dims[0] == SYN_NX && m->dims[1] == SYN_NY && m->dims[2] == SYN_NZ, "dims");
    CHECK(m->site_radius_mm == SYN_R && m->dt_days == SYN_DT, "radius/dt");
    CHECK(m->wound_center_mm[1] == 9.5 && m->wound_radius_mm == SYN_WOUND, "wound");
    CHECK(bct_record_reader_format_version(rd) == BCT_RECORD_FORMAT_VERSION, "version");
    CHECK(bct_record_reader_complete(rd) == 1, "closed record must read as complete");
    CHECK(strstr(bct_record_reader_units(rd), "volume_mm3: mm^3") != NULL, "units attribute");
}

static void check_rows(const bct_record_reader *rd)
{
    size_t n;
    const bct_record_row *rows = bct_record_reader_rows(rd, &n);
    CHECK(n == NSTEPS, "rows %zu", n);
    for (size_t s = 0; s < n; s++) {
        bct_cavity c;
        bct_record_row want;
        syn_cavity((int)s, NSTEPS, &c);
        syn_row((int)s, NSTEPS, &c, &want);
        bct_record_cavity_free(&c);
        CHECK(memcmp(&rows[s], &want, sizeof want) == 0 ||
              (rows[s].step == want.step && rows[s].volume_mm3 == want.volume_mm3 &&
               rows[s].centroid_mm[2] == want.centroid_mm[2] && rows[s].cells == want.cells &&
               rows[s].wall_s[1] == want.wall_s[1] && rows[s].closed == want.closed &&
               rows[s].diameters_mm[0] == want.diameters_mm[0] &&
               rows[s].strain_max == want.strain_max && rows[s].t_days == want.t_days),
              "row %zu differs", s);
    }
    CHECK(n > 0 && rows[0].volume_mm3 > 100 && rows[n - 1].volume_mm3 < rows[0].volume_mm3,
          "the synthetic cavity shrinks (%g -> %g)", n ? rows[0].volume_mm3 : 0,
          n ? rows[n - 1].volume_mm3 : 0);
}

static void check_cavities(bct_record_reader *rd)
{
    size_t n;
    const int32_t *steps = bct_record_reader_cavity_steps(rd, &n);
    CHECK(n == NSTEPS && steps[3] == 3, "cavity steps");
    for (int s = 0; s < NSTEPS; s += 3) {
        bct_cavity got, want;
        bct_error err = { 0 };
        syn_cavity(s, NSTEPS, &want);
        int rc = bct_record_reader_cavity(rd, s, &got, &err);
        CHECK(rc == 1, "cavity of step %d: rc %d %s", s, rc, err.msg);
        CHECK(got.n == want.n, "cavity %d: %d sites, want %d", s, got.n, want.n);
        int same = got.n == want.n;
        for (int32_t q = 0; same && q < got.n; q++)
            same = got.i[q] == want.i[q] && got.j[q] == want.j[q] && got.k[q] == want.k[q];
        CHECK(same, "cavity %d sites differ", s);
        CHECK(got.volume_mm3 == want.volume_mm3 && got.dims[1] == SYN_NY, "cavity %d summary", s);
        bct_record_cavity_free(&got);
        bct_record_cavity_free(&want);
    }
    bct_cavity none;
    CHECK(bct_record_reader_cavity(rd, 99, &none, NULL) == 0, "absent step must give 0");
}

static void check_fields(bct_record_reader *rd)
{
    size_t ne, nt;
    const int32_t *se = bct_record_reader_field_steps(rd, "strain_energy", &ne);
    const int32_t *st = bct_record_reader_field_steps(rd, "tgf", &nt);
    CHECK(ne == NSTEPS && nt == (NSTEPS + 1) / 2 && st[1] == 2 && se[6] == 6, "field steps");
    float *v;
    double mx;
    bct_error err = { 0 };
    CHECK(bct_record_reader_field(rd, "strain_energy", 5, &v, &mx, &err) == 1, "%s", err.msg);
    bct_hcp h;
    syn_lattice(&h);
    size_t bad = 0;
    for (size_t s = 0; v && s < h.n; s++) {
        int i, j, k;
        bct_hcp_ijk(&h, s, &i, &j, &k);
        bad += v[s] != syn_strain(5, i, j, k);
    }
    CHECK(bad == 0 && mx == 105.0, "strain energy of step 5: %zu wrong values, max %g", bad, mx);
    free(v);
    CHECK(bct_record_reader_field(rd, "tgf", 4, &v, &mx, &err) == 1, "%s", err.msg);
    bad = 0;
    for (size_t s = 0; v && s < h.n; s++) {
        int i, j, k;
        bct_hcp_ijk(&h, s, &i, &j, &k);
        float want = syn_tgf_in_box(i, j, k) ? syn_tgf(4, i, j, k) : 0.0f;
        bad += v[s] != want;
    }
    CHECK(bad == 0 && mx == 2.0, "tgf of step 4 (sub-box expanded): %zu wrong", bad);
    free(v);
    CHECK(bct_record_reader_field(rd, "tgf", 3, &v, &mx, &err) == 0 && v == NULL,
          "tgf of step 3 was never written");
    CHECK(bct_record_reader_field(rd, "pressure", 3, &v, &mx, &err) == -1 &&
          strstr(err.msg, "pressure"), "unknown field name must be an error: %s", err.msg);
}

static void test_roundtrip(void)
{
    bct_error err = { 0 };
    const char *path = in_dir("syn.h5");
    CHECK(syn_write(path, NSTEPS, &err) == 0, "write: %s", err.msg);
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(rd != NULL, "open: %s", err.msg);
    if (!rd)
        return;
    check_meta(rd);
    check_rows(rd);
    check_cavities(rd);
    check_fields(rd);
    bct_record_reader_close(rd);
}

static void test_overwrite(void)
{
    bct_error err = { 0 };
    bct_record_meta m;
    syn_meta(&m);
    const char *path = in_dir("syn.h5");
    struct stat before, after;
    stat(path, &before);
    bct_record *r = bct_record_create(path, &m, 0, &err);
    CHECK(r == NULL, "existing record must not be overwritten without force");
    CHECK(strstr(err.msg, path) && strstr(err.msg, "refusing"), "message: %s", err.msg);
    stat(path, &after);
    CHECK(before.st_size == after.st_size && before.st_mtime == after.st_mtime,
          "refused create must leave the file alone");
    bct_record_reader *rd = bct_record_open(path, &err);
    size_t n = 0;
    if (rd)
        bct_record_reader_rows(rd, &n);
    CHECK(n == NSTEPS, "old record intact after a refused overwrite: %zu rows", n);
    bct_record_reader_close(rd);
    const char *p2 = in_dir("force.h5");
    CHECK(syn_write(p2, 2, &err) == 0 && syn_write(p2, 3, &err) == 0, "force: %s", err.msg);
    rd = bct_record_open(p2, &err);
    n = 0;
    if (rd)
        bct_record_reader_rows(rd, &n);
    CHECK(n == 3, "forced overwrite holds the new 3 rows, got %zu", n);
    bct_record_reader_close(rd);
}

static void test_meta_from_domain(void)
{
    bct_domain d = { .nx = 5, .ny = 6, .nz = 7, .site_radius_mm = 0.75,
                     .origin_mm = { 1, 2, 3 }, .wound_center_mm = { 4, 5, 6 },
                     .wound_radius_mm = 2.5, .dt_days = 0.25, .seed = 99, .run_id = "dom" };
    bct_record_meta m = { 0 };
    bct_record_meta_from_domain(&m, &d);
    CHECK(m.dims[0] == 5 && m.dims[1] == 6 && m.dims[2] == 7 && m.site_radius_mm == 0.75 &&
          m.origin_mm[2] == 3 && m.wound_center_mm[1] == 5 && m.wound_radius_mm == 2.5 &&
          m.dt_days == 0.25 && m.seed == 99 && strcmp(m.run_id, "dom") == 0,
          "meta from domain");
}

static void test_step_order(void)
{
    bct_error err = { 0 };
    bct_record_meta m;
    syn_meta(&m);
    const char *path = in_dir("order.h5");
    bct_record *r = bct_record_create(path, &m, 1, &err);
    CHECK(r != NULL, "%s", err.msg);
    if (!r)
        return;
    bct_record_row row = { .step = 3, .t_days = 1.5 };
    CHECK(bct_record_step(r, &row, &err) == 0, "%s", err.msg);
    row.step = 3;
    CHECK(bct_record_step(r, &row, &err) == -1 && strstr(err.msg, "step 3 recorded after step 3") &&
          strstr(err.msg, path), "a repeated step must be refused: %s", err.msg);
    row.step = 4;
    CHECK(bct_record_step(r, &row, &err) == 0, "%s", err.msg);
    CHECK(bct_record_close(r, &err) == 0, "%s", err.msg);
    bct_record_reader *rd = bct_record_open(path, &err);
    size_t n = 0;
    const bct_record_row *rows = rd ? bct_record_reader_rows(rd, &n) : NULL;
    CHECK(n == 2 && rows[0].step == 3 && rows[1].step == 4, "rows after a refused step: %zu", n);
    size_t nf;
    bct_record_reader_field_steps(rd, "tgf", &nf);
    CHECK(nf == 0, "no fields were written");
    bct_record_reader_close(rd);
}

/* Opens path expecting refusal; the message must name it and contain what. */
static void expect_refused(const char *path, const char *what)
{
    bct_error err = { 0 };
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(rd == NULL, "%s must be refused", path);
    bct_record_reader_close(rd);
    CHECK(strstr(err.msg, path) != NULL, "message must name %s: %s", path, err.msg);
    CHECK(strstr(err.msg, what) != NULL, "message for %s must say '%s': %s", path, what, err.msg);
}

static void make_foreign(const char *path)
{
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t n = 4;
    double v[4] = { 1, 2, 3, 4 };
    hid_t s = H5Screate_simple(1, &n, NULL);
    hid_t d = H5Dcreate2(f, "temperature", H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT,
                         H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
}

static void make_truncated(const char *from, const char *to)
{
    FILE *in = fopen(from, "rb"), *out = fopen(to, "wb");
    fseek(in, 0, SEEK_END);
    long n = ftell(in) / 2;
    fseek(in, 0, SEEK_SET);
    char *buf = malloc((size_t)n);
    CHECK(fread(buf, 1, (size_t)n, in) == (size_t)n, "read %s", from);
    fwrite(buf, 1, (size_t)n, out);
    free(buf);
    fclose(in);
    fclose(out);
}

static void make_newer(const char *from, const char *to)
{
    bct_error err;
    CHECK(syn_write(to, 2, &err) == 0, "%s", err.msg);
    hid_t f = H5Fopen(to, H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    int v = BCT_RECORD_FORMAT_VERSION + 1;
    H5Awrite(a, H5T_NATIVE_INT, &v);
    H5Aclose(a);
    H5Fclose(f);
}

static void test_bad_files(void)
{
    make_foreign(in_dir("foreign.h5"));
    expect_refused(in_dir("foreign.h5"), "not a bct record");
    make_truncated(in_dir("syn.h5"), in_dir("truncated.h5"));
    expect_refused(in_dir("truncated.h5"), "truncated");
    FILE *f = fopen(in_dir("notes.txt"), "w");
    fputs("day,volume\n0,60\n", f);
    fclose(f);
    expect_refused(in_dir("notes.txt"), "not an HDF5 file");
    make_newer(in_dir("syn.h5"), in_dir("newer.h5"));
    expect_refused(in_dir("newer.h5"), "newer");
    expect_refused(in_dir("missing.h5"), "No such file");
}

/* ---- XDMF: resolved as a reader would, against the HDF5 file ------------ */

static void test_xdmf(void)
{
    xdmf_summary x;
    xdmf_check(in_dir("syn.xdmf"), in_dir("syn.h5"), &x);
    CHECK(x.parsed && x.version3, "syn.xdmf is readable, well formed and XDMF 3.0");
    CHECK(x.collection == 1 && x.grids == NSTEPS && x.times == NSTEPS && x.times_increase,
          "one temporal collection of %d grids with increasing times (got %d, %d)", NSTEPS,
          x.grids, x.times);
    CHECK(x.topology_ok == NSTEPS && x.geometry_ok == NSTEPS && x.cells_ok == NSTEPS,
          "hexahedra and geometry per grid: %d %d %d", x.topology_ok, x.geometry_ok, x.cells_ok);
    /* Every grid: its cavity, the strain energy and the latest tgf (every other step). */
    CHECK(x.attributes == 3 * NSTEPS, "cavity, strain and tgf on every grid: %d", x.attributes);
    CHECK(x.refs == 2 * NSTEPS + x.attributes && x.refs_ok == x.refs,
          "every HDF reference names a dataset with its dimensions: %d of %d", x.refs_ok, x.refs);
    CHECK(x.values_checked == 2 * NSTEPS && x.values_ok == x.values_checked,
          "every field attribute is that step's field: %d of %d", x.values_ok, x.values_checked);
    CHECK(x.cavities == NSTEPS && x.cavities_ok == NSTEPS, "every cavity attribute is that step's cavity: %d of %d",
          x.cavities_ok, x.cavities);
    CHECK(x.times_ok == NSTEPS, "every grid's Time is its step's t_days: %d", x.times_ok);
    gchar *text = NULL;
    const char *g5 = g_file_get_contents(in_dir("syn.xdmf"), &text, NULL, NULL) ? strstr(text, "<Grid Name=\"step_5\"") : NULL;
    const char *g6 = g5 ? strstr(g5, "<Grid Name=\"step_6\"") : NULL;
    const char *slot = g5 ? strstr(g5, "syn.xdmf.hdf5:/tgf/slot_2<") : NULL;
    CHECK(g5 && g6 && slot && slot < g6, "step 5 shows the tgf of step 4 (slot 2)");
    g_free(text);
}

static void test_h5dump(void)
{
    if (system("command -v h5dump >/dev/null 2>&1") != 0) {
        printf("h5dump not installed: skipping the h5dump check\n");
        return;
    }
    char cmd[1400];
    snprintf(cmd, sizeof cmd, "h5dump -d /series/cells -d /series/step '%s'", in_dir("syn.h5"));
    FILE *p = popen(cmd, "r");
    char buf[8192] = { 0 };
    size_t n = fread(buf, 1, sizeof buf - 1, p);
    int rc = pclose(p);
    buf[n] = 0;
    CHECK(rc == 0, "h5dump exit status %d", rc);
    CHECK(strstr(buf, "DATASET \"/series/step\"") && strstr(buf, "0, 1, 2, 3, 4, 5, 6"),
          "h5dump shows the steps: %s", buf);
    snprintf(cmd, sizeof cmd, "h5dump -A '%s' >/dev/null", in_dir("syn.h5"));
    CHECK(system(cmd) == 0, "h5dump -A reads every attribute");
}

int main(int argc, char **argv)
{
    snprintf(dir, sizeof dir, "%s", argc > 1 ? argv[1] : ".");
    mkdir(dir, 0755);
    test_roundtrip();
    test_overwrite();
    test_step_order();
    test_meta_from_domain();
    test_bad_files();
    test_xdmf();
    test_h5dump();
    if (check_failures)
        fprintf(stderr, "test_record: %d failures\n", check_failures);
    else
        printf("test_record: ok\n");
    return check_failures ? 1 : 0;
}
