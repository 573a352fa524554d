/* synth.c - writes the synthetic record of synth.h. */
#include "synth.h"
#include "cavity.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *CONFIG = "[run]\nname = synthetic\n[healing]\nplugin = ca-hcp\n";

void syn_meta(bct_record_meta *m)
{
    memset(m, 0, sizeof *m);
    m->run_id = "syn-0001";
    m->config_text = CONFIG;
    m->seed = 12345678901234ULL;
    m->plugins[BCT_ROLE_MECHANICS] = "prescribed";
    m->plugin_versions[BCT_ROLE_MECHANICS] = "0.1";
    m->plugins[BCT_ROLE_HEALING] = "ca-hcp";
    m->plugin_versions[BCT_ROLE_HEALING] = "1.2.3";
    m->dims[0] = SYN_NX;
    m->dims[1] = SYN_NY;
    m->dims[2] = SYN_NZ;
    m->site_radius_mm = SYN_R;
    m->wound_center_mm[0] = 10.0;
    m->wound_center_mm[1] = 9.5;
    m->wound_center_mm[2] = 7.0;
    m->wound_radius_mm = SYN_WOUND;
    m->dt_days = SYN_DT;
}

void syn_lattice(bct_hcp *h)
{
    const double o[3] = { 0, 0, 0 };
    bct_hcp_init(h, SYN_NX, SYN_NY, SYN_NZ, SYN_R, o);
}

double syn_radius(int step, int nsteps)
{
    /* Steps past nsteps repeat the shapes (long-running writers in test_kill). */
    return SYN_WOUND * (1.0 - (double)(step % nsteps) / nsteps);
}

void syn_cavity(int step, int nsteps, bct_cavity *c)
{
    bct_hcp h;
    bct_record_meta m;
    size_t *sites = NULL, n = 0;
    syn_lattice(&h);
    syn_meta(&m);
    memset(c, 0, sizeof *c);
    /* The sphere and its summary come from the shared cavity geometry. */
    bct_cavity_wound(&h, m.wound_center_mm, syn_radius(step, nsteps), &sites, &n, NULL);
    int32_t *i = malloc((n + 1) * sizeof *i), *j = malloc((n + 1) * sizeof *j),
            *k = malloc((n + 1) * sizeof *k);
    bct_cavity_fill(c, &h, sites, n, i, j, k);
    free(sites);
}

void syn_row(int step, int nsteps, const bct_cavity *c, bct_record_row *row)
{
    memset(row, 0, sizeof *row);
    row->step = step;
    row->t_days = step * SYN_DT;
    row->volume_mm3 = c->volume_mm3;
    memcpy(row->centroid_mm, c->centroid_mm, sizeof row->centroid_mm);
    memcpy(row->diameters_mm, c->diameters_mm, sizeof row->diameters_mm);
    row->cells = c->cells;
    row->strain_max = 100.0 + step;
    row->wall_s[0] = 0.25;
    row->wall_s[1] = 0.125 * (step + 1);
    row->wall_s[2] = 0.5;
    row->closed = c->closed;
}

float syn_strain(int step, int i, int j, int k)
{
    /* Maximal below the wound centre, zero above (thesis section 4.2 case). */
    return k < SYN_NZ / 2 ? 1.0f - 0.0625f * (float)(step % 4) : 0.0f;
}

float syn_tgf(int step, int i, int j, int k)
{
    return (float)(i + 100 * j + 10000 * k) * 0.25f + (float)step;
}

int syn_tgf_in_box(int i, int j, int k)
{
    return i >= 2 && i < 12 && j >= 3 && j < 12 && k >= 4 && k < 12;
}

float *syn_strain_lattice(int step)
{
    bct_hcp h;
    syn_lattice(&h);
    float *e = malloc(h.n * sizeof *e);
    for (size_t s = 0; e && s < h.n; s++) {
        int i, j, k;
        bct_hcp_ijk(&h, s, &i, &j, &k);
        e[s] = syn_strain(step, i, j, k);
    }
    return e;
}

static int write_fields(bct_record *r, int step, bct_error *err)
{
    float *e = syn_strain_lattice(step), *t = malloc(10 * 9 * 8 * sizeof *t);
    for (int k = 0; k < 8; k++)
        for (int j = 0; j < 9; j++)
            for (int i = 0; i < 10; i++)
                t[i + 10 * (j + 9 * k)] = syn_tgf(step, i + 2, j + 3, k + 4);
    bct_grid ge = { .layout = BCT_GRID_LATTICE, .nx = SYN_NX, .ny = SYN_NY, .nz = SYN_NZ,
                    .quantity = "strain_energy", .unit = "1", .max_value = 100.0 + step,
                    .values = e };
    bct_grid gt = { .layout = BCT_GRID_LATTICE, .offset = { 2, 3, 4 }, .nx = 10, .ny = 9,
                    .nz = 8, .quantity = "tgf", .unit = "1", .max_value = 2.0, .values = t };
    int rc = bct_record_field(r, "strain_energy", step, &ge, err);
    /* TGF only every other step, so the two field indexes differ. */
    if (rc == 0 && step % 2 == 0)
        rc = bct_record_field(r, "tgf", step, &gt, err);
    free(e);
    free(t);
    return rc;
}

int syn_step(bct_record *r, int step, int nsteps, bct_error *err)
{
    bct_cavity c;
    bct_record_row row;
    syn_cavity(step, nsteps, &c);
    syn_row(step, nsteps, &c, &row);
    int rc = bct_record_cavity(r, step, &c, err);
    if (rc == 0)
        rc = write_fields(r, step, err);
    if (rc == 0)
        rc = bct_record_step(r, &row, err);
    bct_record_cavity_free(&c);
    return rc;
}

int syn_write_with(const char *path, int nsteps, const bct_record_meta *m, syn_step_fn step,
                   bct_error *err)
{
    bct_record *r = bct_record_create(path, m, 1, err);
    if (!r)
        return -1;
    for (int s = 0; s < nsteps; s++)
        if (step(r, s, nsteps, err) < 0) {
            bct_record_close(r, NULL);
            return -1;
        }
    return bct_record_close(r, err);
}

int syn_write(const char *path, int nsteps, bct_error *err)
{
    bct_record_meta m;
    syn_meta(&m);
    return syn_write_with(path, nsteps, &m, syn_step, err);
}

bct_record *syn_child_create(const char *path)
{
    bct_error err = { 0 };
    bct_record_meta m;
    syn_meta(&m);
    bct_record *r = bct_record_create(path, &m, 1, &err);
    if (!r) {
        fprintf(stderr, "child: %s\n", err.msg);
        _exit(2);
    }
    return r;
}

/* The child of syn_spawn_writer: never returns. */
static void writer_child(const char *path, int fd)
{
    bct_error err = { 0 };
    bct_record *r = syn_child_create(path);
    for (int32_t s = 0; s < 100000; s++) {
        if (syn_step(r, s, 40, &err) < 0) {
            fprintf(stderr, "child: %s\n", err.msg);
            _exit(3);
        }
        if (write(fd, &s, sizeof s) != sizeof s)
            _exit(4);
    }
    _exit(0);
}

int syn_spawn_writer(const char *path, int *ack_fd)
{
    int p[2];
    if (pipe(p) != 0)
        return -1;
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid == 0) {
        close(p[0]);
        writer_child(path, p[1]);
    }
    close(p[1]);
    *ack_fd = p[0];
    return (int)pid;
}

int32_t syn_wait_acks(int fd, int32_t until)
{
    int32_t s = -1;
    while (s < until && read(fd, &s, sizeof s) == sizeof s)
        ;
    return s;
}

int32_t syn_kill_writer(int pid, int fd, int32_t acked, int *status)
{
    kill((pid_t)pid, SIGKILL);
    int32_t s;
    while (read(fd, &s, sizeof s) == sizeof s)
        acked = s;
    waitpid((pid_t)pid, status, 0);
    close(fd);
    return acked;
}
