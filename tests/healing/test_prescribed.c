/* test_prescribed.c - plugin `prescribed` through its .so (argv[1]):
 * none gives E = 0; halfspace gives 1 exactly at the sites with z < Dz/2;
 * file reads lattice (with offset) and regular (trilinear) HDF5 datasets and
 * normalises by the max; bad patterns, files, datasets and attributes are
 * errors naming the key, file or dataset; and the halfspace grid driven
 * through the ca-hcp plugin (argv[2]) gives the same cavities as the test
 * helper's own half-space grid. */
#include <dlfcn.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ca_run.h"

static const bct_plugin *load(const char *path)
{
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        exit(2);
    }
    return ((bct_plugin_entry_fn)dlsym(h, BCT_PLUGIN_ENTRY))();
}

static const bct_plugin *pl;

/* create with kv; returns self or NULL with err filled. */
static void *make(const bct_domain *d, const char *const *kv, size_t n, bct_error *err)
{
    bct_params *p = bct_params_create("mech.ini", "mechanics", kv, n);
    void *self = NULL;
    int rc = pl->create(d, p, &self, err);
    if (rc == 0 && bct_params_check_unused(p, err)) {
        pl->destroy(self);
        self = NULL;
    }
    bct_params_destroy(p);
    return rc ? NULL : self;
}

static void test_patterns(void)
{
    bct_domain d = ca_run_domain(16, 4, 1);
    bct_error err = {0};
    bct_inputs in = {.step = 1};
    bct_outputs out;
    const char *none[] = {"pattern=none"}, *half[] = {"pattern=halfspace"};
    void *a = make(&d, none, 1, &err), *b = make(&d, half, 1, &err);
    CHECK(a && b, "create: %s", err.msg);
    CHECK(!strcmp(pl->role, "mechanics") && !strcmp(pl->name, "prescribed"), "table");
    memset(&out, 0, sizeof out);
    pl->step(a, &in, &out, &err);
    size_t n = 16 * 16 * 16, nz = 0, ones = 0;
    for (size_t s = 0; s < n; s++)
        nz += out.grid.values[s] != 0;
    CHECK(nz == 0 && out.grid.max_value == 0, "none: %zu nonzero values", nz);
    CHECK(out.grid.layout == BCT_GRID_LATTICE && out.grid.nx == 16 && out.grid.nz == 16 &&
              !strcmp(out.grid.quantity, "strain_energy_normalised") && !strcmp(out.grid.unit, "1"),
          "grid description");
    pl->step(b, &in, &out, &err);
    bct_hcp h;
    bct_hcp_init(&h, 16, 16, 16, 0.5, NULL);
    double ext[3];
    bct_hcp_extent(&h, ext);
    for (int k = 0; k < 16; k++)
        for (int j = 0; j < 16; j++)
            for (int i = 0; i < 16; i++) {
                double x[3];
                bct_hcp_position(&h, i, j, k, x);
                float want = x[2] < ext[2] / 2 ? 1.0f : 0.0f, got = out.grid.values[bct_hcp_index(&h, i, j, k)];
                CHECK(got == want, "halfspace at (%d,%d,%d): %g", i, j, k, got);
                ones += got == 1.0f;
            }
    CHECK(ones == n / 2 && out.grid.max_value == 1 && out.metric == 1, "halfspace: %zu ones of %zu", ones, n);
    pl->destroy(a);
    pl->destroy(b);
}

static void write_h5(const char *file, const char *dset, const float *v, int nx, int ny, int nz,
                     const char *layout, const int *offset, const double *origin, const double *spacing)
{
    hid_t f = H5Fcreate(file, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t dims[3] = {(hsize_t)nz, (hsize_t)ny, (hsize_t)nx}, three = 3;
    hid_t sp = H5Screate_simple(3, dims, NULL);
    hid_t ds = H5Dcreate2(f, dset, H5T_NATIVE_FLOAT, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    hid_t as = H5Screate_simple(1, &three, NULL);
    if (layout) {
        hid_t st = H5Tcopy(H5T_C_S1), s1 = H5Screate(H5S_SCALAR);
        H5Tset_size(st, strlen(layout) + 1);
        hid_t a = H5Acreate2(ds, "layout", st, s1, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, st, layout);
        H5Aclose(a), H5Sclose(s1), H5Tclose(st);
    }
    if (offset) {
        hid_t a = H5Acreate2(ds, "offset", H5T_NATIVE_INT, as, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_INT, offset);
        H5Aclose(a);
    }
    if (origin) {
        hid_t a = H5Acreate2(ds, "origin_mm", H5T_NATIVE_DOUBLE, as, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_DOUBLE, origin);
        H5Aclose(a);
    }
    if (spacing) {
        hid_t a = H5Acreate2(ds, "spacing_mm", H5T_NATIVE_DOUBLE, as, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_DOUBLE, spacing);
        H5Aclose(a);
    }
    H5Sclose(as), H5Dclose(ds), H5Sclose(sp), H5Fclose(f);
}

static void expect(const bct_domain *d, const char *const *kv, size_t n, const char *needle)
{
    bct_error err = {0};
    void *s = make(d, kv, n, &err);
    CHECK(!s && strstr(err.msg, needle), "%s: expected an error naming '%s', got '%s'", kv[0], needle, err.msg);
    if (s)
        pl->destroy(s);
}

static void test_file(void)
{
    char dir[] = "/tmp/bct-prescribed-XXXXXX", f1[300], f2[300], kf1[320], kf2[320];
    CHECK(mkdtemp(dir) != NULL, "mkdtemp");
    snprintf(f1, sizeof f1, "%s/lattice.h5", dir);
    snprintf(f2, sizeof f2, "%s/regular.h5", dir);
    bct_domain d = ca_run_domain(12, 3, 1);
    bct_hcp h;
    bct_hcp_init(&h, 12, 12, 12, 0.5, NULL);
    /* lattice sub-box 4x3x2 at offset (5,6,7), values 1..24 (max 24) */
    float v[24];
    for (int x = 0; x < 24; x++)
        v[x] = (float)(x + 1);
    int off[3] = {5, 6, 7};
    write_h5(f1, "/strain_energy", v, 4, 3, 2, "lattice", off, NULL, NULL);
    snprintf(kf1, sizeof kf1, "file=%s", f1);
    const char *k1[] = {"pattern=file", kf1};
    bct_error err = {0};
    void *s = make(&d, k1, 2, &err);
    CHECK(s != NULL, "lattice file: %s", err.msg);
    if (s) {
        bct_inputs in = {.step = 1};
        bct_outputs out;
        memset(&out, 0, sizeof out);
        pl->step(s, &in, &out, &err);
        CHECK(out.grid.max_value == 24, "raw max %g", out.grid.max_value);
        CHECK(out.grid.values[bct_hcp_index(&h, 5, 6, 7)] == 1.0f / 24 &&
                  out.grid.values[bct_hcp_index(&h, 8, 8, 8)] == 1.0f &&
                  out.grid.values[bct_hcp_index(&h, 4, 6, 7)] == 0.0f,
              "lattice values placed at the offset and normalised");
        pl->destroy(s);
    }
    /* regular grid of f = x + 2y + 3z on a 1 mm grid covering the lattice */
    enum { N = 16 };
    static float r[N * N * N];
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++)
                r[i + N * (j + N * k)] = (float)(i + 2 * j + 3 * k);
    double org[3] = {0, 0, 0}, sp[3] = {1, 1, 1};
    write_h5(f2, "/e", r, N, N, N, "regular", NULL, org, sp);
    snprintf(kf2, sizeof kf2, "file=%s", f2);
    const char *k2[] = {"pattern=file", kf2, "dataset=/e"};
    s = make(&d, k2, 3, &err);
    CHECK(s != NULL, "regular file: %s", err.msg);
    if (s) {
        bct_inputs in = {.step = 1};
        bct_outputs out;
        memset(&out, 0, sizeof out);
        pl->step(s, &in, &out, &err);
        double worst = 0, m = out.grid.max_value;
        for (int k = 0; k < 12; k++)
            for (int j = 0; j < 12; j++)
                for (int i = 0; i < 12; i++) {
                    double x[3];
                    bct_hcp_position(&h, i, j, k, x);
                    double want = (x[0] + 2 * x[1] + 3 * x[2]) / m;
                    worst = fmax(worst, fabs(out.grid.values[bct_hcp_index(&h, i, j, k)] - want));
                }
        CHECK(worst < 1e-5, "regular grid sampled with error %g", worst);
        pl->destroy(s);
    }
    /* errors */
    const char *e1[] = {"pattern=file", "file=/nonexistent/strain.h5"};
    expect(&d, e1, 2, "/nonexistent/strain.h5");
    const char *e2[] = {"pattern=file", kf1, "dataset=/nothere"};
    expect(&d, e2, 3, "/nothere");
    const char *e3[] = {"pattern=file"};
    expect(&d, e3, 1, "file");
    const char *e4[] = {"pattern=spiral"};
    expect(&d, e4, 1, "pattern");
    const char *e5[] = {"pattern=halfspace", "emax=3"};
    expect(&d, e5, 2, "emax");
    write_h5(f2, "/e", r, N, N, N, "regular", NULL, org, NULL);
    expect(&d, k2, 3, "spacing_mm");
    write_h5(f2, "/e", r, N, N, N, "spherical", NULL, NULL, NULL);
    expect(&d, k2, 3, "spherical");
    unlink(f1), unlink(f2), rmdir(dir);
}

/* prescribed halfspace -> ca-hcp through both tables = the helper's grid. */
static void test_coupled(const char *ca_path)
{
    const bct_plugin *ca_pl = load(ca_path);
    bct_domain d = ca_run_domain(30, 10, 3);
    bct_error err = {0};
    const char *half[] = {"pattern=halfspace"};
    void *m = make(&d, half, 1, &err);
    bct_params *p = bct_params_create("t.ini", "healing", NULL, 0);
    void *hs = NULL;
    CHECK(m && ca_pl->create(&d, p, &hs, &err) == 0, "create: %s", err.msg);
    bct_params_destroy(p);
    ca *ref = ca_run_make(&d, NULL, 0);
    bct_grid g;
    ca_run_halfspace(&ref->h, &g);
    int same = 1, s;
    for (s = 0; s <= 40 && same; s++) {
        bct_inputs in = {.step = s};
        bct_outputs mo, ho;
        memset(&mo, 0, sizeof mo), memset(&ho, 0, sizeof ho);
        pl->step(m, &in, &mo, &err);
        in.strain = &mo.grid;
        CHECK(ca_pl->step(hs, &in, &ho, &err) == 0, "step %d: %s", s, err.msg);
        if (s > 0)
            ca_step(ref, &g, NULL, &err);
        same = (size_t)ho.cavity.n == ref->n_cav;
        for (int32_t x = 0; same && x < ho.cavity.n; x++) {
            int i, j, k;
            bct_hcp_ijk(&ref->h, ref->cav[x], &i, &j, &k);
            same = ho.cavity.i[x] == i && ho.cavity.j[x] == j && ho.cavity.k[x] == k;
        }
    }
    CHECK(same, "coupled prescribed+ca-hcp differs from the in-process run at step %d", s - 1);
    free(g.values);
    ca_destroy(ref);
    ca_pl->destroy(hs);
    pl->destroy(m);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: %s prescribed.so ca-hcp.so\n", argv[0]);
        return 2;
    }
    pl = load(argv[1]);
    test_patterns();
    test_file();
    test_coupled(argv[2]);
    printf("prescribed: %d failure(s)\n", check_failures);
    return check_failures ? 1 : 0;
}
