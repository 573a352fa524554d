/* tgf_harness.c - see tgf_harness.h. */
#include "tgf_harness.h"

#include "cavity.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void harness_hcp(bct_hcp *h, const bct_domain *d)
{
    bct_hcp_init(h, d->nx, d->ny, d->nz, d->site_radius_mm, d->origin_mm);
}

void harness_domain(bct_domain *d, double r, double half_mm, double wound_r_mm)
{
    memset(d, 0, sizeof *d);
    d->site_radius_mm = r;
    /* spacings along x, y, z of eq. 3.1; odd counts so a site sits mid-box */
    d->nx = 2 * (int)ceil(half_mm / (2.0 * r)) + 1;
    d->ny = 2 * (int)ceil(half_mm / (sqrt(3.0) * r)) + 1;
    d->nz = 2 * (int)ceil(half_mm / (2.0 * sqrt(6.0) / 3.0 * r)) + 1;
    bct_hcp h;
    harness_hcp(&h, d);
    bct_hcp_position(&h, d->nx / 2, d->ny / 2, d->nz / 2, d->wound_center_mm);
    d->wound_radius_mm = wound_r_mm;
    d->dt_days = 1.0;
    d->seed = 1;
    d->run_id = "test";
}

void *harness_create(const bct_domain *d, const char *const *kv, bct_error *err)
{
    size_t n = 0;
    while (kv && kv[n])
        n++;
    bct_params *p = bct_params_create("test.ini", "tgf", kv, n);
    void *self = NULL;
    const bct_plugin *pl = bct_plugin_entry();
    int rc = pl->create(d, p, &self, err);
    if (rc == 0 && bct_params_check_unused(p, err)) {
        pl->destroy(self);
        self = NULL, rc = -1;
    }
    bct_params_destroy(p);
    return rc ? NULL : self;
}

int harness_step(void *self, int step, double dt, const bct_cavity *cav,
                 bct_outputs *out, bct_error *err)
{
    bct_inputs in = {.step = step, .t_days = step * dt, .dt_days = dt, .cavity = cav};
    memset(out, 0, sizeof *out);
    return bct_plugin_entry()->step(self, &in, out, err);
}

void harness_cavity_sphere(bct_cavity *c, const bct_domain *d, double radius_mm)
{
    bct_hcp h;
    harness_hcp(&h, d);
    size_t *sites = NULL, n = 0;
    bct_cavity_wound(&h, d->wound_center_mm, radius_mm, &sites, &n, NULL);
    int32_t *i = malloc((n + 1) * sizeof *i), *j = malloc((n + 1) * sizeof *j), *k = malloc((n + 1) * sizeof *k);
    bct_cavity_fill(c, &h, sites, n, i, j, k);
    free(sites);
}

void harness_cavity_free(bct_cavity *c)
{
    free(c->i), free(c->j), free(c->k);
    memset(c, 0, sizeof *c);
}

static int store_put(void *ctx, const char *name, const void *data, size_t size)
{
    harness_store *st = ctx;
    if (st->n == 8)
        return -1;
    snprintf(st->names[st->n], sizeof st->names[0], "%s", name);
    st->data[st->n] = malloc(size);
    memcpy(st->data[st->n], data, size);
    st->size[st->n++] = size;
    return 0;
}

static int store_get(void *ctx, const char *name, void *data, size_t size)
{
    harness_store *st = ctx;
    for (int q = 0; q < st->n; q++)
        if (strcmp(st->names[q], name) == 0) {
            if (st->size[q] != size)
                return -1;
            memcpy(data, st->data[q], size);
            return 0;
        }
    return -1;
}

int harness_save(void *self, harness_store *st)
{
    memset(st, 0, sizeof *st);
    bct_state_writer w = {st, store_put};
    return bct_plugin_entry()->save(self, &w);
}

int harness_load(void *self, harness_store *st)
{
    bct_state_reader r = {st, store_get};
    return bct_plugin_entry()->load(self, &r);
}

void harness_store_free(harness_store *st)
{
    for (int q = 0; q < st->n; q++)
        free(st->data[q]);
    st->n = 0;
}

int harness_set_field(void *self, const bct_domain *d, const double *values)
{
    (void)d;
    harness_store st;
    if (harness_save(self, &st))
        return -1;
    for (int q = 0; q < st.n; q++)
        if (strcmp(st.names[q], "tgf.c") == 0)
            memcpy(st.data[q], values, st.size[q]);
    int rc = harness_load(self, &st);
    harness_store_free(&st);
    return rc;
}

int harness_get_field(void *self, double *values, size_t n)
{
    harness_store st;
    int rc = -1;
    if (harness_save(self, &st))
        return -1;
    for (int q = 0; q < st.n; q++)
        if (strcmp(st.names[q], "tgf.c") == 0 && st.size[q] == n * sizeof *values) {
            memcpy(values, st.data[q], st.size[q]);
            rc = 0;
        }
    harness_store_free(&st);
    return rc;
}

double harness_sum(const bct_grid *g)
{
    double s = 0;
    size_t n = (size_t)g->nx * g->ny * g->nz;
    for (size_t q = 0; q < n; q++)
        s += g->values[q];
    return s;
}
