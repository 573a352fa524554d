/* msgconv.c - conversions and sanity checks between ABI and message structs. */
#include "msgconv.h"
#include "output_check.h"

#include <math.h>
#include <string.h>

void bct_grid_view(const bct_grid3d_t *m, bct_grid_msg_view *v)
{
    bct_grid *g = &v->grid;
    memset(v, 0, sizeof *v);
    g->layout = m->layout;
    for (int a = 0; a < 3; a++) {
        g->offset[a] = m->offset[a];
        g->origin_mm[a] = m->origin_mm[a];
        g->spacing_mm[a] = m->spacing_mm[a];
    }
    g->nx = m->nx, g->ny = m->ny, g->nz = m->nz;
    g->quantity = m->quantity;
    g->unit = m->unit;
    g->max_value = m->max_value;
    g->unit_raw = m->unit_raw;
    g->values = m->values;
    /* bct_grid_msg_check allows n_outcome 0 or BCT_OUTCOME_N only. */
    if (m->n_outcome == BCT_OUTCOME_N) {
        memcpy(v->outcome.values, m->outcome, sizeof v->outcome.values);
        v->outcome.n_skin = m->n_skin / BCT_SKIN_STRIDE;
        v->outcome.skin = m->skin;
        g->outcome = &v->outcome;
    }
}

void bct_grid_to_msg(const bct_grid *g, int32_t step, bct_grid3d_t *m)
{
    memset(m, 0, sizeof *m);
    m->step = step;
    m->quantity = (char *)(g->quantity ? g->quantity : "");
    m->unit = (char *)(g->unit ? g->unit : "");
    m->unit_raw = (char *)(g->unit_raw ? g->unit_raw : "");
    m->layout = (int8_t)g->layout;
    for (int a = 0; a < 3; a++) {
        m->offset[a] = g->offset[a];
        m->origin_mm[a] = g->origin_mm[a];
        m->spacing_mm[a] = g->spacing_mm[a];
    }
    m->nx = g->nx, m->ny = g->ny, m->nz = g->nz;
    m->max_value = g->max_value;
    m->n = g->nx * g->ny * g->nz;
    m->values = g->values;
    if (g->outcome) {
        /* LCM's encoder takes non-const arrays; it only reads them. */
        m->n_outcome = BCT_OUTCOME_N;
        m->outcome = (double *)g->outcome->values;
        m->n_skin = g->outcome->n_skin * BCT_SKIN_STRIDE;
        m->skin = (float *)g->outcome->skin;
    }
}

void bct_cavity_view(const bct_cavity_t *m, bct_cavity *c)
{
    memset(c, 0, sizeof *c);
    for (int a = 0; a < 3; a++) {
        c->dims[a] = m->dims[a];
        c->origin_mm[a] = m->origin_mm[a];
        c->centroid_mm[a] = m->centroid_mm[a];
        c->diameters_mm[a] = m->diameters_mm[a];
    }
    c->site_radius_mm = m->site_radius_mm;
    c->volume_mm3 = m->volume_mm3;
    c->cells = m->cells;
    c->closed = m->closed;
    c->n = m->n;
    c->i = m->i, c->j = m->j, c->k = m->k;
}

void bct_cavity_to_msg(const bct_cavity *c, int32_t step, bct_cavity_t *m)
{
    memset(m, 0, sizeof *m);
    m->step = step;
    for (int a = 0; a < 3; a++) {
        m->dims[a] = c->dims[a];
        m->origin_mm[a] = c->origin_mm[a];
        m->centroid_mm[a] = c->centroid_mm[a];
        m->diameters_mm[a] = c->diameters_mm[a];
    }
    m->site_radius_mm = c->site_radius_mm;
    m->volume_mm3 = c->volume_mm3;
    m->cells = c->cells;
    m->closed = (int8_t)c->closed;
    m->n = c->n;
    m->i = c->i, m->j = c->j, m->k = c->k;
}

/* What only a message can get wrong, before it is seen as a grid: its
 * value count against its dims, and the outcome all or nothing in whole
 * skin nodes (the view relies on both). */
static int grid_msg_shape(const bct_grid3d_t *m, bct_error *err)
{
    /* nx*ny first and compared with n, so no product overflows (fuzz_msg). */
    int64_t nxy = (int64_t)m->nx * m->ny;
    if (m->nx < 1 || m->ny < 1 || m->nz < 1 || nxy > m->n || nxy * m->nz != m->n)
        return bct_error_set(err, "dims %dx%dx%d do not match %d values", m->nx, m->ny, m->nz, m->n);
    if (m->n_outcome != 0 && m->n_outcome != BCT_OUTCOME_N)
        return bct_error_set(err, "%d outcome values, expected 0 or %d", m->n_outcome, BCT_OUTCOME_N);
    if (m->n_skin < 0 || m->n_skin % BCT_SKIN_STRIDE != 0)
        return bct_error_set(err, "%d skin floats, not a multiple of %d per node", m->n_skin, BCT_SKIN_STRIDE);
    if (m->n_skin > 0 && m->n_outcome == 0)
        return bct_error_set(err, "%d skin nodes without outcome values", m->n_skin / BCT_SKIN_STRIDE);
    return 0;
}

/* The rest is what the host checks of a plugin's own output (bus/core/
 * output_check.c): the same rules whether a grid was made here or arrived. */
int bct_grid_msg_check(const bct_grid3d_t *m, const bct_domain *d, bct_error *err)
{
    bct_error why = {0};
    bct_grid_msg_view v;
    int rc = grid_msg_shape(m, &why);
    if (!rc) {
        bct_grid_view(m, &v);
        rc = bct_grid_check(&v.grid, d, &why);
    }
    return rc ? bct_error_set(err, "grid step %d: %s", m->step, why.msg) : 0;
}

int bct_cavity_msg_check(const bct_cavity_t *m, const bct_domain *d, bct_error *err)
{
    bct_error why = {0};
    bct_cavity c;
    bct_cavity_view(m, &c);
    if (bct_cavity_check(&c, d, &why))
        return bct_error_set(err, "cavity step %d: %s", m->step, why.msg);
    return 0;
}

int bct_data_msg_check(const bct_bus_msg *m, const bct_domain *d, bct_error *err)
{
    if (m->type == BCT_MSG_CAVITY)
        return bct_cavity_msg_check(m->msg, d, err);
    if (m->type == BCT_MSG_GRID)
        return bct_grid_msg_check(m->msg, d, err);
    return bct_error_set(err, "a %s message is not a grid or a cavity", m->channel);
}
