/* test_hostile.c - hostile files are refused with a message naming the file,
 * without a crash and without a large allocation (hostile.sh runs this under
 * an address-space limit, or under ASan with allocations above 512 MB fatal):
 *  - a run record truncated at 1/8 .. 7/8 of its length and one byte short;
 *  - a record whose /series/step declares 10^12 rows, whose lattice_dims
 *    claim 10^4 x 10^4 x 10^4 sites, whose field has another shape;
 *  - a label volume (mechanics labels_file) with a label outside 0..4 and
 *    one whose dataset declares 10^4 x 10^4 x 10^4 voxels.
 * usage: test_hostile WORKDIR */
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"

#include "plugin_load.h"
#include "record.h"

int check_failures;
static const char *work;

static const char *in_work(const char *name)
{
    static char path[8][1024];
    static int next;
    char *p = path[next++ % 8];
    snprintf(p, sizeof path[0], "%s/%s", work, name);
    return p;
}

/* A valid 6x6x6 record of three steps. */
static void write_record(const char *path)
{
    bct_domain d = {.nx = 6, .ny = 6, .nz = 6, .site_radius_mm = 0.5, .wound_radius_mm = 1,
                    .wound_center_mm = {2.5, 2, 2}, .dt_days = 0.5, .seed = 1, .run_id = "hostile"};
    bct_record_meta m = {0};
    bct_error err = {0};
    bct_record_meta_from_domain(&m, &d);
    m.config_text = "[healing]\nplugin = ca-hcp\n";
    bct_record *r = bct_record_create(path, &m, 1, &err);
    static float v[216];
    int32_t i[3] = {1, 2, 1}, j[3] = {1, 1, 2}, k[3] = {1, 1, 1};
    for (int step = 0; r && step < 3; step++) {
        bct_cavity c = {.dims = {6, 6, 6}, .site_radius_mm = 0.5, .n = 3 - step, .i = i, .j = j, .k = k};
        bct_grid g = {.layout = BCT_GRID_LATTICE, .nx = 6, .ny = 6, .nz = 6, .values = v};
        bct_record_row row = {.step = step, .t_days = 0.5 * step};
        if (bct_record_cavity(r, step, &c, &err) || bct_record_field(r, "strain_energy", step, &g, &err) ||
            bct_record_field(r, "tgf", step, &g, &err) || bct_record_step(r, &row, &err))
            break;
    }
    if (!r || bct_record_close(r, &err)) {
        fprintf(stderr, "cannot write the test record: %s\n", err.msg);
        exit(1);
    }
}

/* Opens path and expects a refusal naming it that contains `want`. */
static void expect_refused(const char *path, const char *want, const char *what)
{
    bct_error err = {0};
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(!rd, "%s: opened", what);
    if (rd) {
        bct_record_reader_close(rd);
        return;
    }
    CHECK(strstr(err.msg, path) && (!want || strstr(err.msg, want)), "%s: message '%s' lacks the file or '%s'",
          what, err.msg, want ? want : "");
    printf("refused %-28s %s\n", what, err.msg);
}

static void test_truncated(void)
{
    const char *good = in_work("good.h5"), *cut = in_work("cut.h5");
    write_record(good);
    FILE *f = fopen(good, "rb");
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *buf = malloc((size_t)n);
    CHECK(fread(buf, 1, (size_t)n, f) == (size_t)n, "cannot read %s", good);
    fclose(f);
    long lens[] = {n / 8, n / 4, n / 2, 3 * n / 4, 7 * n / 8, n - 1};
    for (size_t i = 0; i < sizeof lens / sizeof *lens; i++) {
        char what[64];
        f = fopen(cut, "wb");
        fwrite(buf, 1, (size_t)lens[i], f);
        fclose(f);
        snprintf(what, sizeof what, "truncated to %ld of %ld", lens[i], n);
        expect_refused(cut, NULL, what);
    }
    free(buf);
}

/* Copies the good record and edits it with HDF5 directly. */
static hid_t hostile_copy(const char *name)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "cp '%s' '%s'", in_work("good.h5"), in_work(name));
    if (system(cmd) != 0)
        exit(1);
    return H5Fopen(in_work(name), H5F_ACC_RDWR, H5P_DEFAULT);
}

static void test_huge_and_misshapen(void)
{
    /* 10^12 rows: extendible, so HDF5 accepts it and stores nothing. */
    hid_t f = hostile_copy("rows.h5");
    hid_t ds = H5Dopen2(f, "/series/step", H5P_DEFAULT);
    hsize_t rows = 1000000000000ULL;
    CHECK(H5Dset_extent(ds, &rows) >= 0, "cannot declare 10^12 rows");
    H5Dclose(ds);
    H5Fclose(f);
    expect_refused(in_work("rows.h5"), "1000000000000 rows", "10^12 rows in /series/step");

    f = hostile_copy("dims.h5");
    int dims[3] = {10000, 10000, 10000};
    hid_t a = H5Aopen(f, "lattice_dims", H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, dims);
    H5Aclose(a);
    H5Fclose(f);
    expect_refused(in_work("dims.h5"), "lattice_dims", "lattice of 10^12 sites");

    /* A field with a fifth axis: HDF5 would write 2x the row into our buffer. */
    f = hostile_copy("shape.h5");
    H5Ldelete(f, "/fields/tgf", H5P_DEFAULT);
    hsize_t d5[5] = {3, 6, 6, 6, 2};
    hid_t sp = H5Screate_simple(5, d5, NULL);
    ds = H5Dcreate2(f, "/fields/tgf", H5T_NATIVE_FLOAT, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Fclose(f);
    expect_refused(in_work("shape.h5"), "rank 5", "field of rank 5");
}

/* A unit label declared 1 MiB long: not one bct wrote, so the reader opens
 * the record but treats the unit as unknown instead of allocating it. */
static void test_huge_label(void)
{
    hid_t f = hostile_copy("label.h5");
    hid_t ds = H5Dopen2(f, "/fields/tgf", H5P_DEFAULT);
    H5Adelete(ds, "unit");
    size_t n = 1 << 20;
    char *text = calloc(n, 1);
    memset(text, 'x', n - 1);
    hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR);
    H5Tset_size(t, n);
    hid_t a = H5Acreate2(ds, "unit", t, sp, H5P_DEFAULT, H5P_DEFAULT);
    CHECK(a >= 0 && H5Awrite(a, t, text) >= 0, "cannot write a 1 MiB unit attribute");
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
    H5Dclose(ds);
    H5Fclose(f);
    free(text);
    bct_error err = {0};
    bct_record_reader *rd = bct_record_open(in_work("label.h5"), &err);
    CHECK(rd, "record with a 1 MiB unit label refused: %s", err.msg);
    if (rd) {
        const char *u = bct_record_reader_field_unit(rd, "tgf");
        CHECK(u && strlen(u) == 0, "1 MiB unit label read back (%zu bytes), expected unknown (\"\")",
              u ? strlen(u) : 0);
        bct_record_reader_close(rd);
    }
}

static void write_labels(const char *path, const hsize_t d[3], uint8_t fill, int chunked)
{
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t sp = H5Screate_simple(3, d, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (chunked) {
        hsize_t ch[3] = {16, 16, 16};
        H5Pset_chunk(dcpl, 3, ch);
    }
    hid_t ds = H5Dcreate2(f, "labels", H5T_STD_U8LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (!chunked) {
        size_t n = (size_t)(d[0] * d[1] * d[2]);
        uint8_t *v = malloc(n);
        for (size_t i = 0; i < n; i++)
            v[i] = i % 3 == 0 ? 4 : i % 3 == 1 ? 1 : 3; /* muscle, fat, skin */
        v[n / 2] = fill;
        H5Dwrite(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
        free(v);
    }
    double h[3] = {1, 1, 1};
    hsize_t three = 3;
    hid_t asp = H5Screate_simple(1, &three, NULL);
    hid_t a = H5Acreate2(ds, "voxel_mm", H5T_NATIVE_DOUBLE, asp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, h);
    H5Aclose(a);
    H5Sclose(asp);
    H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(sp);
    H5Fclose(f);
}

/* Creates the neohookean plugin on labels_file = path, as bct-component does. */
static void expect_labels_refused(const char *path, const char *want, const char *what)
{
    bct_loaded_plugin lp;
    bct_error err = {0};
    if (bct_plugin_open("neohookean", "mechanics", &lp, &err)) {
        CHECK(0, "cannot load the neohookean plugin: %s", err.msg);
        return;
    }
    char kv[1100];
    snprintf(kv, sizeof kv, "labels_file=%s", path);
    const char *kvs[] = {kv};
    bct_params *p = bct_params_create("hostile.ini", "mechanics", kvs, 1);
    bct_domain d = {.nx = 12, .ny = 12, .nz = 12, .site_radius_mm = 0.5, .wound_radius_mm = 1,
                    .wound_center_mm = {5, 5, 4}, .dt_days = 0.5, .seed = 1, .run_id = "hostile"};
    void *self = NULL;
    int rc = lp.ops->create(&d, p, &self, &err);
    CHECK(rc != 0, "%s: accepted", what);
    if (rc == 0)
        lp.ops->destroy(self);
    else {
        CHECK(strstr(err.msg, path) && strstr(err.msg, want), "%s: message '%s' lacks the file or '%s'", what,
              err.msg, want);
        printf("refused %-28s %s\n", what, err.msg);
    }
    bct_params_destroy(p);
    bct_plugin_close(&lp);
}

static void test_labels(void)
{
    hsize_t small[3] = {8, 8, 8}, huge[3] = {10000, 10000, 10000};
    write_labels(in_work("label7.h5"), small, 7, 0);
    expect_labels_refused(in_work("label7.h5"), "label 7", "label 7 in a label volume");
    write_labels(in_work("label255.h5"), small, 255, 0);
    expect_labels_refused(in_work("label255.h5"), "label 255", "label 255 in a label volume");
    write_labels(in_work("labelhuge.h5"), huge, 0, 1);
    expect_labels_refused(in_work("labelhuge.h5"), "10000", "10^12 voxels declared");
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_hostile WORKDIR\n");
        return 2;
    }
    work = argv[1];
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    test_truncated();
    test_huge_and_misshapen();
    test_huge_label();
    test_labels();
    if (check_failures) {
        fprintf(stderr, "hostile: %d checks failed\n", check_failures);
        return 1;
    }
    printf("hostile: all files refused\n");
    return 0;
}
