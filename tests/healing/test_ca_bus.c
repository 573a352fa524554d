/* test_ca_bus.c - end to end on the bus: `bct run` of the two chapter-4
 * examples (scheduler + prescribed + ca-hcp + HDF5 logger processes) records
 * exactly the cavities the in-process run gives with the same seed: every
 * step's empty sites (/cavity/ijk), cell count and volume.
 *   test_ca_bus BCT EXAMPLES_DIR      (BCT_PLUGIN_PATH set by ctest) */
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ca_run.h"

#define STEPS 30

static void *read_all(hid_t f, const char *name, hid_t type, size_t elem, hsize_t *n)
{
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    if (d < 0)
        return NULL;
    hid_t s = H5Dget_space(d);
    hsize_t dims[2] = {0, 1};
    int rank = H5Sget_simple_extent_dims(s, dims, NULL);
    *n = dims[0] * (rank == 2 ? dims[1] : 1);
    void *buf = malloc(*n * elem + 8);
    if (H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
        free(buf);
        buf = NULL;
    }
    H5Sclose(s);
    H5Dclose(d);
    return buf;
}

static void check_case(const char *bct, const char *dir, const char *name, int seed, int half)
{
    char out[] = "/tmp/bct-ca-bus-XXXXXX", cmd[2048], rec[700];
    CHECK(mkdtemp(out) != NULL, "mkdtemp");
    /* a hung run must fail the test, not hang it: SIGINT aborts it orderly */
    snprintf(cmd, sizeof cmd,
             "timeout -s INT %d %s run %s/%s.ini --set run.seed=%d --set run.max_steps=%d "
             "--set logger.hdf5=yes --run-id bus --output %s > %s/log.txt 2>&1",
             ca_run_sanitized() ? 90 : 60, bct, dir, name, seed, STEPS, out, out);
    int rc = system(cmd);
    CHECK(rc == 0, "%s: bct run exited %d (see %s/log.txt)", name, rc, out);
    snprintf(rec, sizeof rec, "%s/bus.h5", out); /* record = RUNID.h5 */
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fopen(rec, H5F_ACC_RDONLY, H5P_DEFAULT);
    CHECK(f >= 0, "%s: no record %s", name, rec);
    if (f < 0)
        return;
    hsize_t nc, no, ni, ns, nv;
    int32_t *counts = read_all(f, "/cavity/counts", H5T_NATIVE_INT32, 4, &nc);
    int64_t *offs = read_all(f, "/cavity/offsets", H5T_NATIVE_INT64, 8, &no);
    int32_t *ijk = read_all(f, "/cavity/ijk", H5T_NATIVE_INT32, 4, &ni);
    int32_t *steps = read_all(f, "/cavity/steps", H5T_NATIVE_INT32, 4, &ns);
    double *vol = read_all(f, "/series/volume_mm3", H5T_NATIVE_DOUBLE, 8, &nv);
    CHECK(counts && offs && ijk && steps && vol && nc == STEPS + 1 && nv == STEPS + 1,
          "%s: record datasets (counts %llu, volume %llu)", name, (unsigned long long)nc, (unsigned long long)nv);
    if (counts && offs && ijk && steps && vol && nc == STEPS + 1) {
        bct_domain d = ca_run_domain(60, 20, (uint64_t)seed);
        ca *c = ca_run_make(&d, NULL, 0);
        bct_grid g, *gp = NULL;
        if (half)
            ca_run_halfspace(&c->h, &g), gp = &g;
        bct_error err = {0};
        int bad = -1;
        for (int s = 0; s <= STEPS && bad < 0; s++) {
            if (s > 0)
                ca_step(c, gp, NULL, &err);
            bct_cavity_geom geo;
            bct_cavity_geometry(&c->h, c->cav, c->n_cav, &geo);
            int same = steps[s] == s && (size_t)counts[s] == c->n_cav && vol[s] == geo.volume_mm3;
            for (size_t x = 0; same && x < c->n_cav; x++) {
                int i, j, k;
                bct_hcp_ijk(&c->h, c->cav[x], &i, &j, &k);
                const int32_t *p = ijk + 3 * (offs[s] + (int64_t)x);
                same = p[0] == i && p[1] == j && p[2] == k;
            }
            if (!same)
                bad = s;
        }
        CHECK(bad < 0, "%s seed %d: the bus run's cavity differs from in-process at step %d", name, seed, bad);
        printf("%s seed %d: %d steps on the bus, every cavity identical to the in-process run\n", name, seed,
               STEPS);
        if (half)
            free(g.values);
        ca_destroy(c);
    }
    free(counts), free(offs), free(ijk), free(steps), free(vol);
    H5Fclose(f);
    if (!check_failures) {
        snprintf(cmd, sizeof cmd, "rm -rf %s", out);
        if (system(cmd) != 0)
            fprintf(stderr, "could not remove %s\n", out);
    }
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: %s BCT EXAMPLES_DIR\n", argv[0]);
        return 2;
    }
    check_case(argv[1], argv[2], "ca-nostress", 3, 0);
    check_case(argv[1], argv[2], "ca-halfspace", 2, 1);
    printf("bus: %d failure(s)\n", check_failures);
    return check_failures ? 1 : 0;
}
