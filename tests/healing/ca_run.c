/* ca_run.c - helpers shared by the healing tests (see ca_run.h). */
#include "ca_run.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int check_failures = 0;

int ca_run_sanitized(void)
{
    const char *s = getenv("BCT_SANITIZE");
    return s && strcmp(s, "1") == 0;
}

bct_domain ca_run_domain(int n, double radius_mm, uint64_t seed)
{
    bct_domain d = bct_domain_cube(n, 0.5, radius_mm);
    d.dt_days = 0.5;
    d.seed = seed;
    d.run_id = "test";
    return d;
}

ca *ca_run_make(const bct_domain *d, const char *const *kv, size_t nkv)
{
    bct_params *p = bct_params_create("test.ini", "healing", kv, nkv);
    bct_error err = {0};
    ca *c = NULL;
    if (ca_create(d, p, &c, &err) || bct_params_check_unused(p, &err)) {
        fprintf(stderr, "ca_create: %s\n", err.msg);
        exit(2);
    }
    bct_params_destroy(p);
    return c;
}

static void record(ca *c, ca_trace *t, int s, double v0)
{
    bct_cavity_geom g;
    bct_cavity_geometry(&c->h, c->cav, c->n_cav, &g);
    t->frac[s] = v0 > 0 ? g.volume_mm3 / v0 : 0;
    memcpy(t->centroid[s], g.centroid_mm, sizeof g.centroid_mm);
    memcpy(t->diam[s], g.diameters_mm, sizeof g.diameters_mm);
}

void ca_run_trace(ca *c, const bct_grid *strain, int max_steps, ca_trace *t)
{
    struct timespec a, b;
    bct_cavity_geom g0;
    bct_cavity_geometry(&c->h, c->cav, c->n_cav, &g0);
    memset(t, 0, sizeof *t);
    t->closed_at = -1;
    record(c, t, 0, g0.volume_mm3);
    if (max_steps > CA_RUN_MAX)
        max_steps = CA_RUN_MAX;
    clock_gettime(CLOCK_MONOTONIC, &a);
    int s;
    for (s = 1; s <= max_steps && c->n_cav > 0; s++) {
        bct_error err = {0};
        if (ca_step(c, strain, NULL, &err)) {
            fprintf(stderr, "ca_step: %s\n", err.msg);
            exit(2);
        }
        record(c, t, s, g0.volume_mm3);
        if (c->n_cav == 0 && t->closed_at < 0)
            t->closed_at = s;
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    t->steps = s - 1;
    t->seconds = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
}

void ca_run_halfspace(const bct_hcp *h, bct_grid *g)
{
    memset(g, 0, sizeof *g);
    g->layout = BCT_GRID_LATTICE;
    g->nx = h->nx, g->ny = h->ny, g->nz = h->nz;
    g->values = malloc(h->n * sizeof(float));
    g->quantity = "strain_energy_normalised";
    g->unit = "1";
    g->max_value = 1;
    double ext[3];
    bct_hcp_extent(h, ext);
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                double x[3];
                bct_hcp_position(h, i, j, k, x);
                g->values[bct_hcp_index(h, i, j, k)] = x[2] - h->origin[2] < ext[2] / 2 ? 1.0f : 0.0f;
            }
}

int ca_run_put(void *ctx, const char *name, const void *data, size_t size)
{
    ca_run_store *s = ctx;
    if (s->n == (int)(sizeof s->b / sizeof s->b[0]))
        return -1;
    ca_run_blob *b = &s->b[s->n++];
    snprintf(b->name, sizeof b->name, "%s", name);
    b->data = malloc(size);
    memcpy(b->data, data, size);
    b->size = size;
    return 0;
}

int ca_run_get(void *ctx, const char *name, void *data, size_t size)
{
    ca_run_store *s = ctx;
    for (int i = 0; i < s->n; i++)
        if (!strcmp(s->b[i].name, name) && s->b[i].size == size) {
            memcpy(data, s->b[i].data, size);
            return 0;
        }
    return -1;
}

void ca_run_store_free(ca_run_store *s)
{
    for (int i = 0; i < s->n; i++)
        free(s->b[i].data);
    s->n = 0;
}

const bct_plugin *ca_run_load_plugin(const char *path)
{
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        exit(2);
    }
    bct_plugin_entry_fn entry = (bct_plugin_entry_fn)dlsym(h, BCT_PLUGIN_ENTRY);
    if (!entry) {
        fprintf(stderr, "%s: no %s\n", path, BCT_PLUGIN_ENTRY);
        exit(2);
    }
    return entry();
}

int ca_run_same_cavity(const bct_cavity *a, const bct_cavity *b)
{
    return a->n == b->n && a->cells == b->cells && a->volume_mm3 == b->volume_mm3 &&
           !memcmp(a->i, b->i, (size_t)a->n * 4) && !memcmp(a->j, b->j, (size_t)a->n * 4) &&
           !memcmp(a->k, b->k, (size_t)a->n * 4) && !memcmp(a->diameters_mm, b->diameters_mm, sizeof a->diameters_mm);
}
