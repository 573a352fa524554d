/* output_check.c - checking a plugin's output on the host side (see
 * output_check.h). A plugin is someone else's code: a cavity with dims 0 or
 * a NaN in a strain field must stop the run where it was made, naming the
 * plugin, rather than in a consumer that cannot say who was at fault. */
#include "output_check.h"

#include <math.h>
#include <stdio.h>

static const char *const role_names[BCT_NROLES] = {"mechanics", "tgf", "healing"};

static int finite3(const double v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

int bct_cavity_check(const bct_cavity *c, const bct_domain *d, bct_error *err)
{
    if (c->dims[0] != d->nx || c->dims[1] != d->ny || c->dims[2] != d->nz)
        return bct_error_set(err, "lattice %dx%dx%d, this run has %dx%dx%d", c->dims[0], c->dims[1],
                             c->dims[2], d->nx, d->ny, d->nz);
    if (c->n < 0)
        return bct_error_set(err, "negative count %d", c->n);
    if (c->n > 0 && (!c->i || !c->j || !c->k))
        return bct_error_set(err, "%d sites without site arrays", c->n);
    for (int32_t s = 0; s < c->n; s++)
        if (c->i[s] < 0 || c->j[s] < 0 || c->k[s] < 0 || c->i[s] >= d->nx || c->j[s] >= d->ny ||
            c->k[s] >= d->nz)
            return bct_error_set(err, "site %d (%d,%d,%d) outside the lattice (%dx%dx%d)", s, c->i[s],
                                 c->j[s], c->k[s], d->nx, d->ny, d->nz);
    if (!isfinite(c->volume_mm3) || c->volume_mm3 < 0)
        return bct_error_set(err, "volume %g mm^3 is not a finite value >= 0", c->volume_mm3);
    if (!finite3(c->centroid_mm) || !finite3(c->diameters_mm))
        return bct_error_set(err, "centroid or diameters not finite");
    if ((c->closed != 0) != (c->n == 0))
        return bct_error_set(err, "closed = %d with %d sites left", c->closed, c->n);
    return 0;
}

static int outcome_check(const bct_outcome *o, bct_error *err)
{
    for (int q = 0; q < BCT_OUTCOME_N; q++)
        if (!isfinite(o->values[q]))
            return bct_error_set(err, "outcome %s is not finite", bct_outcome_names[q]);
    if (o->n_skin < 0 || (o->n_skin > 0 && !o->skin))
        return bct_error_set(err, "outcome has %d skin nodes and %s skin array", o->n_skin,
                             o->skin ? "a" : "no");
    for (int32_t i = 0; i < o->n_skin * BCT_SKIN_STRIDE; i++)
        if (!isfinite(o->skin[i]))
            return bct_error_set(err, "outcome skin node %d value %d is not finite", i / BCT_SKIN_STRIDE,
                                 i % BCT_SKIN_STRIDE);
    return 0;
}

int bct_grid_check(const bct_grid *g, const bct_domain *d, bct_error *err)
{
    if (g->nx < 1 || g->ny < 1 || g->nz < 1)
        return bct_error_set(err, "dims %dx%dx%d", g->nx, g->ny, g->nz);
    if (g->layout == BCT_GRID_LATTICE) {
        if (g->offset[0] < 0 || g->offset[1] < 0 || g->offset[2] < 0 || g->nx > d->nx - g->offset[0] ||
            g->ny > d->ny - g->offset[1] || g->nz > d->nz - g->offset[2])
            return bct_error_set(err, "sub-box %d+%d, %d+%d, %d+%d outside the %dx%dx%d lattice",
                                 g->offset[0], g->nx, g->offset[1], g->ny, g->offset[2], g->nz, d->nx, d->ny,
                                 d->nz);
    } else if (g->layout == BCT_GRID_REGULAR) {
        for (int a = 0; a < 3; a++)
            if (!(g->spacing_mm[a] > 0) || !isfinite(g->spacing_mm[a]) || !isfinite(g->origin_mm[a]))
                return bct_error_set(err, "regular grid spacing %g mm or origin along axis %d invalid",
                                     g->spacing_mm[a], a);
    } else {
        return bct_error_set(err, "layout %d is neither lattice nor regular", g->layout);
    }
    if (!g->values)
        return bct_error_set(err, "no values");
    size_t n = (size_t)g->nx * g->ny * g->nz;
    for (size_t i = 0; i < n; i++)
        if (!isfinite(g->values[i]))
            return bct_error_set(err, "value %zu is not finite", i);
    return g->outcome ? outcome_check(g->outcome, err) : 0;
}

int bct_output_check(const bct_plugin *ops, const bct_domain *d, int role, int32_t step,
                     const bct_outputs *out, bct_error *err)
{
    bct_error why = {0};
    int rc = role == BCT_ROLE_HEALING ? bct_cavity_check(&out->cavity, d, &why)
                                      : bct_grid_check(&out->grid, d, &why);
    if (rc)
        return bct_error_set(err, "plugin '%s' (%s) returned a bad %s at step %d: %s",
                             ops && ops->name ? ops->name : "?", role_names[role],
                             role == BCT_ROLE_HEALING ? "cavity" : "grid", step, why.msg);
    return 0;
}
