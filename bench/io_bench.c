/* io_bench.c - what a thesis-scale run record costs: writes a synthetic
 * 60 x 60 x 60 record shaped like the thesis' patient (60 cm^3 wound closing
 * to ~10 cm^3 in 43 days, faster from below; strain-energy and TGF fields
 * every step), then prints the file size, compression, the time per step of
 * writing and flushing, and the time to read it back. The record it leaves
 * is a realistic input for bct-plot and bct-info. Prints, never fails on time.
 * Usage: io_bench OUT.h5 [N] [STEPS] */
#include "record.h"
#include "cavity.h"
#include "hcp.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

typedef struct demo {
    bct_hcp h;
    double center[3], R0, dt;
    float *e, *c;
    int32_t *i, *j, *k;
    size_t *sites;
} demo;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* Semi-axes (x, y, z) and centre of the cavity ellipsoid at day t: the volume
 * follows 60 cm^3 * exp(-t / 24.5 d) (close to thesis table 4.1), z shrinks
 * faster (a_z = a_x^1.5 relative) and the top stays put, so the centroid moves up. */
static void ellipsoid(const demo *d, double t, double ax[3], double c[3])
{
    double f = exp(-t / (3.5 * 24.5));
    ax[0] = ax[1] = d->R0 * f;
    ax[2] = d->R0 * pow(f, 1.5);
    memcpy(c, d->center, 3 * sizeof *c);
    c[2] = d->center[2] + d->R0 - ax[2];
}

/* Fields of day t and the cavity (sites inside the ellipsoid), summarised by
 * the shared cavity geometry (plugins/common/cavity.h). */
static void fill_step(demo *d, double t, bct_cavity *cav)
{
    double ax[3], c[3];
    size_t n = 0;
    ellipsoid(d, t, ax, c);
    memset(cav, 0, sizeof *cav);
    for (size_t s = 0; s < d->h.n; s++) {
        int i, j, k;
        double x[3], rho2 = 0;
        bct_hcp_ijk(&d->h, s, &i, &j, &k);
        bct_hcp_position(&d->h, i, j, k, x);
        for (int a = 0; a < 3; a++)
            rho2 += (x[a] - c[a]) * (x[a] - c[a]) / (ax[a] * ax[a]);
        double rho = sqrt(rho2), edge = (rho - 1) * ax[0];
        d->e[s] = (float)(0.5 * (1 - tanh((x[2] - d->center[2]) / 6)));
        d->c[s] = rho > 1 ? (float)exp(-edge * edge / 9) : 0.0f;
        if (rho <= 1)
            d->sites[n++] = s;
    }
    bct_cavity_fill(cav, &d->h, d->sites, n, d->i, d->j, d->k);
}

static int write_step(bct_record *r, demo *d, int32_t s, double *t_write, bct_error *err)
{
    bct_cavity cav;
    double t = s * d->dt;
    fill_step(d, t, &cav);
    int n = d->h.nx;
    bct_grid g = { .layout = BCT_GRID_LATTICE, .nx = n, .ny = d->h.ny, .nz = d->h.nz,
                   .unit = "1", .max_value = 3.5, .values = d->e };
    bct_record_row row = { .step = s, .t_days = t, .volume_mm3 = cav.volume_mm3,
                           .cells = cav.cells, .strain_max = 3.5, .closed = cav.closed,
                           .wall_s = { 0.8, 0.05, 0.02 } };
    memcpy(row.centroid_mm, cav.centroid_mm, sizeof row.centroid_mm);
    memcpy(row.diameters_mm, cav.diameters_mm, sizeof row.diameters_mm);
    double t0 = now();
    int rc = bct_record_cavity(r, s, &cav, err);
    if (rc == 0)
        rc = bct_record_field(r, "strain_energy", s, &g, err);
    g.values = d->c;
    g.max_value = 1;
    if (rc == 0)
        rc = bct_record_field(r, "tgf", s, &g, err);
    if (rc == 0)
        rc = bct_record_step(r, &row, err);
    *t_write += now() - t0;
    return rc;
}

static void read_back(const char *path, int32_t last)
{
    bct_error err = { 0 };
    double t0 = now();
    bct_record_reader *rd = bct_record_open(path, &err);
    double t1 = now();
    if (!rd) {
        printf("read back failed: %s\n", err.msg);
        return;
    }
    float *v = NULL;
    bct_cavity c;
    bct_record_reader_field(rd, "strain_energy", last / 2, &v, NULL, &err);
    double t2 = now();
    bct_record_reader_cavity(rd, 0, &c, &err);
    double t3 = now();
    printf("open + series/index load: %.1f ms; one field: %.1f ms; cavity of step 0 (%d sites): "
           "%.1f ms\n", 1e3 * (t1 - t0), 1e3 * (t2 - t1), (int)c.n, 1e3 * (t3 - t2));
    free(v);
    bct_record_cavity_free(&c);
    bct_record_reader_close(rd);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: io_bench OUT.h5 [N=60] [STEPS=87]\n");
        return 2;
    }
    int n = argc > 2 ? atoi(argv[2]) : 60, steps = argc > 3 ? atoi(argv[3]) : 87;
    demo d;
    const double o[3] = { 0, 0, 0 };
    double ext[3];
    bct_hcp_init(&d.h, n, n, n, 75.0 / (2 * n), o);
    bct_hcp_extent(&d.h, ext);
    for (int a = 0; a < 3; a++)
        d.center[a] = ext[a] / 2;
    d.R0 = 24.3;                    /* 60 cm^3 sphere */
    d.dt = 0.5;
    d.e = malloc(d.h.n * sizeof *d.e);
    d.c = malloc(d.h.n * sizeof *d.c);
    d.i = malloc(d.h.n * sizeof *d.i);
    d.j = malloc(d.h.n * sizeof *d.j);
    d.k = malloc(d.h.n * sizeof *d.k);
    d.sites = malloc(d.h.n * sizeof *d.sites);
    bct_record_meta m = { .run_id = "bench-io", .config_text = "[run]\nname = io bench\n",
                          .seed = 1, .plugins = { "synthetic", "synthetic", "synthetic" },
                          .plugin_versions = { "0", "0", "0" }, .dims = { n, n, n },
                          .site_radius_mm = d.h.r, .wound_radius_mm = d.R0, .dt_days = d.dt };
    memcpy(m.wound_center_mm, d.center, sizeof d.center);
    bct_error err = { 0 };
    double t0 = now(), t_write = 0;
    bct_record *r = bct_record_create(argv[1], &m, 1, &err);
    double t_create = now() - t0;
    int rc = r ? 0 : -1;
    for (int32_t s = 0; s < steps && rc == 0; s++)
        rc = write_step(r, &d, s, &t_write, &err);
    if (r && bct_record_close(r, rc ? NULL : &err) < 0)
        rc = -1;
    if (rc < 0) {
        printf("io_bench: %s\n", err.msg);
        return 1;
    }
    struct stat st;
    stat(argv[1], &st);
    double raw = (double)steps * 2 * d.h.n * 4 / 1e6;
    printf("lattice %d^3 (%zu sites), %d steps, 2 float fields + cavity per step\n", n, d.h.n, steps);
    printf("create: %.1f ms; write+flush per step: %.2f ms (%.1f MB/s of raw field data)\n",
           1e3 * t_create, 1e3 * t_write / steps, raw / t_write);
    printf("file: %.1f MB for %.1f MB of raw field data offered (raw / file %.2f; a field unchanged since its last row is not stored again)\n", st.st_size / 1e6,
           raw, raw / (st.st_size / 1e6));
    read_back(argv[1], steps - 1);
    free(d.e);
    free(d.c);
    free(d.i);
    free(d.j);
    free(d.k);
    free(d.sites);
    return 0;
}
