/* levelset_plugin.c - plugin `levelset` (role healing) behind the operations
 * table: builds the level set from the domain, advances
 * it one coupled step per scheduled step, reports the cavity exactly as
 * ca-hcp does (bct_cavity_fill), and saves / loads phi for resume. */
#include <stdlib.h>
#include <string.h>

#include "cavity.h"
#include "levelset.h"

static int op_create(const bct_domain *dom, bct_params *p, void **self, bct_error *err)
{
    ls_params q;
    levelset *l;
    if (ls_read_params(&q, dom, p, err) || ls_create(dom, &q, &l, err))
        return -1;
    *self = l;
    return 0;
}

static int op_step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    levelset *l = self;
    if (in->step > 0 && l->n_cav > 0 && ls_step(l, in->strain, in->tgf, in->dt_days, err))
        return -1;
    if (in->step > 0)
        l->metric = in->strain ? in->strain->max_value : 0.0;
    bct_cavity_fill(&out->cavity, &l->h, l->cav, l->n_cav, l->oi, l->oj, l->ok);
    out->metric = l->metric;
    return 0;
}

/* Checkpoint: the grid dims, phi, the step and substep counters, the metric. */
static int op_save(void *self, bct_state_writer *w)
{
    levelset *l = self;
    int64_t dims[3] = {l->gx, l->gy, l->gz};
    int64_t sub = l->substeps;
    if (w->put(w->ctx, "dims", dims, sizeof dims) || w->put(w->ctx, "phi", l->phi, l->gn * sizeof(double)) ||
        w->put(w->ctx, "step", &l->step, sizeof l->step) || w->put(w->ctx, "substeps", &sub, sizeof sub) ||
        w->put(w->ctx, "metric", &l->metric, sizeof l->metric))
        return -1;
    return 0;
}

static int op_load(void *self, bct_state_reader *r)
{
    levelset *l = self;
    int64_t dims[3], want[3] = {l->gx, l->gy, l->gz}, sub;
    if (r->get(r->ctx, "dims", dims, sizeof dims) || memcmp(dims, want, sizeof dims))
        return -1;
    double *phi = malloc(l->gn * sizeof(double));
    if (!phi || r->get(r->ctx, "phi", phi, l->gn * sizeof(double)) ||
        r->get(r->ctx, "step", &l->step, sizeof l->step) || r->get(r->ctx, "substeps", &sub, sizeof sub) ||
        r->get(r->ctx, "metric", &l->metric, sizeof l->metric)) {
        free(phi);
        return -1;
    }
    memcpy(l->phi, phi, l->gn * sizeof(double));
    free(phi);
    l->substeps = (long)sub;
    ls_update_cavity(l);
    return 0;
}

static void op_destroy(void *self)
{
    ls_destroy(self);
}

static const bct_plugin levelset_plugin = {
    .abi = BCT_PLUGIN_ABI,
    .name = "levelset",
    .role = "healing",
    .version = "1.0",
    .create = op_create,
    .step = op_step,
    .save = op_save,
    .load = op_load,
    .destroy = op_destroy,
};

const bct_plugin *bct_plugin_entry(void)
{
    return &levelset_plugin;
}
