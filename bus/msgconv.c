/* msgconv.c - conversions and sanity checks between ABI and message structs. */
#include "msgconv.h"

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

/* The healed-breast outcome part of a grid message: all or nothing, whole
 * skin nodes, finite numbers. */
static int outcome_msg_check(const bct_grid3d_t *m, bct_error *err)
{
    if (m->n_outcome != 0 && m->n_outcome != BCT_OUTCOME_N)
        return bct_error_set(err, "grid step %d: %d outcome values, expected 0 or %d", m->step,
                             m->n_outcome, BCT_OUTCOME_N);
    if (m->n_skin < 0 || m->n_skin % BCT_SKIN_STRIDE != 0)
        return bct_error_set(err, "grid step %d: %d skin floats, not a multiple of %d per node",
                             m->step, m->n_skin, BCT_SKIN_STRIDE);
    if (m->n_skin > 0 && m->n_outcome == 0)
        return bct_error_set(err, "grid step %d: %d skin nodes without outcome values", m->step,
                             m->n_skin / BCT_SKIN_STRIDE);
    for (int32_t i = 0; i < m->n_outcome; i++)
        if (!isfinite(m->outcome[i]))
            return bct_error_set(err, "grid step %d: outcome %s is not finite", m->step,
                                 bct_outcome_names[i]);
    for (int32_t i = 0; i < m->n_skin; i++)
        if (!isfinite(m->skin[i]))
            return bct_error_set(err, "grid step %d: skin node %d value %d is not finite", m->step,
                                 i / BCT_SKIN_STRIDE, i % BCT_SKIN_STRIDE);
    return 0;
}

int bct_grid_msg_check(const bct_grid3d_t *m, const bct_domain *d, bct_error *err)
{
    /* nx*ny first and compared with n, so no product overflows (fuzz_msg). */
    int64_t nxy = (int64_t)m->nx * m->ny;
    if (m->nx < 1 || m->ny < 1 || m->nz < 1 || nxy > m->n || nxy * m->nz != m->n)
        return bct_error_set(err, "grid step %d: dims %dx%dx%d do not match %d values", m->step,
                             m->nx, m->ny, m->nz, m->n);
    if (m->layout == BCT_GRID3D_T_LATTICE) {
        /* Subtracting from the lattice size keeps a hostile offset near
         * INT_MAX from overflowing (fuzz_msg found offset + nx). */
        if (m->offset[0] < 0 || m->offset[1] < 0 || m->offset[2] < 0 ||
            m->nx > d->nx - m->offset[0] || m->ny > d->ny - m->offset[1] || m->nz > d->nz - m->offset[2])
            return bct_error_set(err, "grid step %d: sub-box %d+%d, %d+%d, %d+%d outside the %dx%dx%d lattice",
                                 m->step, m->offset[0], m->nx, m->offset[1], m->ny, m->offset[2], m->nz,
                                 d->nx, d->ny, d->nz);
    } else if (m->layout != BCT_GRID3D_T_REGULAR) {
        return bct_error_set(err, "grid step %d: unknown layout %d", m->step, m->layout);
    }
    for (int32_t i = 0; i < m->n; i++)
        if (!isfinite(m->values[i]))
            return bct_error_set(err, "grid step %d: value %d is not finite", m->step, i);
    return outcome_msg_check(m, err);
}

int bct_cavity_msg_check(const bct_cavity_t *m, const bct_domain *d, bct_error *err)
{
    if (m->n < 0)
        return bct_error_set(err, "cavity step %d: negative count %d", m->step, m->n);
    if (m->dims[0] != d->nx || m->dims[1] != d->ny || m->dims[2] != d->nz)
        return bct_error_set(err, "cavity step %d: lattice %dx%dx%d, this run has %dx%dx%d", m->step,
                             m->dims[0], m->dims[1], m->dims[2], d->nx, d->ny, d->nz);
    for (int32_t s = 0; s < m->n; s++)
        if (m->i[s] < 0 || m->j[s] < 0 || m->k[s] < 0 || m->i[s] >= d->nx || m->j[s] >= d->ny ||
            m->k[s] >= d->nz)
            return bct_error_set(err, "cavity step %d: site %d (%d,%d,%d) outside the lattice", m->step,
                                 s, m->i[s], m->j[s], m->k[s]);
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
