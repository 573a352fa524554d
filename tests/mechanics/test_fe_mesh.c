/* test_fe_mesh.c - the mesher (fe_mesh.c, slab by slab) against its oracle
 * (mesh_reference.c, the whole corner lattice at once): the same nodes,
 * tetrahedra, labels, chest wall and skin surface bit for bit, on the
 * phantom and on random label volumes; point location against the oracle's
 * voxel table; and a sparse 384^3 volume meshed under an address-space limit
 * that the whole corner lattice (456 MB) would exceed.
 * Run as: test_fe_mesh <case>. */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fe_testutil.h"
#include "mesh_reference.h"

/* 1 when the mesher's arrays equal the oracle's. */
static int same_mesh(const fe_mesh *m, const mesh_reference *r, const char *what)
{
    CHECK(m->nn == r->nn && m->ne == r->ne, "%s: %zu nodes / %zu elements, oracle %zu / %zu", what, m->nn, m->ne, r->nn,
          r->ne);
    if (m->nn != r->nn || m->ne != r->ne)
        return 0;
    int ok = !memcmp(m->X, r->X, 3 * m->nn * sizeof *m->X) && !memcmp(m->tet, r->tet, 4 * m->ne * sizeof *m->tet) &&
             !memcmp(m->label, r->label, m->ne) && !memcmp(m->chest, r->chest, m->nn) &&
             !memcmp(m->surface, r->surface, m->nn);
    CHECK(ok, "%s: the mesh differs from the oracle's", what);
    return ok;
}

/* Every voxel's first element, from the mesh's row index, against the oracle's table. */
static void same_index(const fe_mesh *m, const mesh_reference *r, const fe_labels *L, gsl_rng *rng, const char *what)
{
    long wrong = 0, inside = 0, tried = 20000;
    for (long q = 0; q < tried; q++) {
        int ijk[3];
        double x[3];
        for (int d = 0; d < 3; d++) {
            ijk[d] = (int)gsl_rng_uniform_int(rng, (unsigned long)L->n[d]);
            x[d] = m->origin_m[d] + (ijk[d] + 0.05 + 0.9 * gsl_rng_uniform(rng)) * m->h_m[d];
        }
        int32_t want = r->vox_elem[(size_t)ijk[0] + (size_t)L->n[0] * (ijk[1] + (size_t)L->n[1] * ijk[2])];
        long e = fe_mesh_locate(m, x);
        inside += want >= 0;
        wrong += want < 0 ? e != -1 : !(e >= want && e < want + 6);
    }
    printf("%s: %ld random points, %ld in tissue, %ld located wrongly\n", what, tried, inside, wrong);
    CHECK(wrong == 0, "%s: %ld points located in the wrong voxel", what, wrong);
}

static int test_phantom(void)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    for (int q = 0; q < 2; q++) {
        fe_phantom ph = {{100, 90, 95}, 2, 0.6, q ? 7 : 5};
        double scale;
        bct_error err = {0};
        fe_labels *L = fe_labels_phantom(&ph, &scale, &err);
        fe_mesh *m = fe_mesh_from_labels(L, scale, &err);
        mesh_reference *r = mesh_reference_create(L);
        char what[64];
        snprintf(what, sizeof what, "phantom %g mm", ph.voxel_mm);
        printf("%s: %zu nodes, %zu tetrahedra\n", what, m->nn, m->ne);
        if (same_mesh(m, r, what))
            same_index(m, r, L, rng, what);
        mesh_reference_destroy(r);
        fe_mesh_destroy(m);
        fe_labels_destroy(L);
    }
    gsl_rng_free(rng);
    return 0;
}

/* Random labels (all five, air the most common) in boxes whose rows span
 * one and several 64-bit words of the location index. */
static int test_random(void)
{
    static const int dims[3][3] = {{9, 7, 5}, {70, 6, 4}, {130, 3, 8}};
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 7);
    for (int q = 0; q < 3; q++) {
        double h[3] = {1, 1.5, 2}, org[3] = {-3, 0, 4};
        fe_labels *L = fe_labels_create(dims[q], h, org);
        size_t nv = (size_t)dims[q][0] * dims[q][1] * dims[q][2];
        for (size_t v = 0; v < nv; v++) {
            unsigned long u = gsl_rng_uniform_int(rng, 9);
            L->v[v] = (uint8_t)(u < 4 ? FE_AIR : u - 4 < FE_NLABEL ? u - 4 : FE_FAT);
        }
        bct_error err = {0};
        fe_mesh *m = fe_mesh_from_labels(L, 1.0, &err);
        CHECK(m != NULL, "random volume %d: %s", q, err.msg);
        mesh_reference *r = mesh_reference_create(L);
        char what[64];
        snprintf(what, sizeof what, "random %dx%dx%d", dims[q][0], dims[q][1], dims[q][2]);
        if (m && same_mesh(m, r, what))
            same_index(m, r, L, rng, what);
        mesh_reference_destroy(r);
        fe_mesh_destroy(m);
        fe_labels_destroy(L);
    }
    gsl_rng_free(rng);
    return 0;
}

static long vm_bytes(void)
{
    long pages = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f && fscanf(f, "%ld", &pages) != 1)
        pages = 0;
    if (f)
        fclose(f);
    return pages * sysconf(_SC_PAGESIZE);
}

/* A 384^3 volume (57 MB of labels) of air around a 24^3 block of fat on a
 * muscle layer. The child meshes it with its address space limited to what
 * it has plus 160 MB: the corner lattice and voxel table of the old mesher
 * (456 MB) do not fit, the slab walk (two 0.6 MB corner planes, a 7 MB
 * location index) does. Not under AddressSanitizer (its shadow memory needs
 * the address space). */
static int test_sparse(void)
{
    if (getenv("BCT_SANITIZE")) {
        printf("sparse: skipped under the sanitizers (address-space limit)\n");
        return 0;
    }
    int n[3] = {384, 384, 384};
    double h[3] = {0.5, 0.5, 0.5};
    fe_labels *L = fe_labels_create(n, h, NULL);
    CHECK(L != NULL, "out of memory for the labels");
    if (!L)
        return 0;
    for (int k = 180; k < 204; k++)
        for (int j = 180; j < 205; j++)
            for (int i = 180; i < 204; i++)
                L->v[i + (size_t)n[0] * (j + (size_t)n[1] * k)] = j == 180 ? FE_MUSCLE : FE_FAT;
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        long limit = vm_bytes() + (160L << 20);
        struct rlimit rl = {(rlim_t)limit, (rlim_t)limit};
        setrlimit(RLIMIT_AS, &rl);
        bct_error err = {0};
        fe_mesh *m = fe_mesh_from_labels(L, 1.0, &err);
        if (!m)
            printf("sparse: %s\n", err.msg);
        else
            printf("sparse: 384^3 voxels meshed within %ld MB of address space: %zu nodes, %zu tetrahedra\n",
                   limit >> 20, m->nn, m->ne);
        fflush(stdout);
        _exit(m && m->ne == 6UL * 24 * 24 * 24 ? 0 : 1);
    }
    int status = 1;
    waitpid(pid, &status, 0);
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0, "the sparse volume did not mesh within the limit");
    fe_labels_destroy(L);
    return 0;
}

int main(int argc, char **argv)
{
    static const fe_test_case cases[] = {{"phantom", test_phantom}, {"random", test_random}, {"sparse", test_sparse}};
    return fe_test_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
