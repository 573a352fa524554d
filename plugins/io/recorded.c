/* recorded.c - plugins that play a recorded run back instead of computing:
 * `recorded-mechanics` and `recorded-tgf` publish the strain-energy / TGF
 * fields of a record step by step (recorded-mechanics with the healed-breast
 * outcome of the steps that have one), `recorded-healing` its cavities. With
 * them, `bct replay` re-runs another healing model against recorded
 * mechanics without re-solving it, or republishes a whole run on the bus.
 * Built three times from this file, BCT_RECORDED_ROLE = 0, 1, 2.
 *
 * Parameters: record = FILE (a bct HDF5 record, required);
 * speed = 0 (as fast as the consumers go) or a factor on the recorded wall
 * time of each step (1 = as recorded, 2 = twice as fast). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bct_plugin.h"
#include "record.h"

static const char *const FIELD[] = {"strain_energy", "tgf", ""};

typedef struct recorded {
    bct_record_reader *rd;
    char path[1024];
    double speed;
    bct_domain dom;
    float *values;
    bct_cavity cav;
    bct_outcome outcome;        /* of the last step, its skin owned below */
    float *skin;
} recorded;

static int create(const bct_domain *d, bct_params *p, void **self, bct_error *err)
{
    const char *path;
    double speed;
    if (bct_params_string(p, "record", NULL, &path, err) ||
        bct_params_double(p, "speed", 0, 0, 1e6, &speed, err))
        return -1;
    if (!path || !*path)
        return bct_error_set(err, "%s: [%s] record: the record file to play back is required",
                             p->file, p->section);
    bct_record_reader *rd = bct_record_open(path, err);
    if (!rd)
        return -1;
    const bct_record_meta *m = bct_record_reader_meta(rd);
    if (m->dims[0] != d->nx || m->dims[1] != d->ny || m->dims[2] != d->nz ||
        m->site_radius_mm != d->site_radius_mm) {
        bct_error_set(err, "%s: lattice %dx%dx%d r = %g mm, this run has %dx%dx%d r = %g mm", path,
                      m->dims[0], m->dims[1], m->dims[2], m->site_radius_mm, d->nx, d->ny, d->nz,
                      d->site_radius_mm);
        bct_record_reader_close(rd);
        return -1;
    }
    recorded *r = calloc(1, sizeof *r);
    r->rd = rd;
    r->speed = speed;
    r->dom = *d;
    snprintf(r->path, sizeof r->path, "%s", path);
    *self = r;
    return 0;
}

/* Sleeps the recorded wall time of this role's step, scaled by 1/speed. */
static void pace(recorded *r, int32_t step)
{
    size_t n;
    const bct_record_row *rows = bct_record_reader_rows(r->rd, &n);
    if (r->speed <= 0)
        return;
    for (size_t i = 0; i < n; i++)
        if (rows[i].step == step) {
            double s = rows[i].wall_s[BCT_RECORDED_ROLE] / r->speed;
            if (s > 0)
                usleep((useconds_t)(s * 1e6));
            return;
        }
}

/* The latest recorded step at or before step, -1 if none: a replayed model
 * that heals slower than the recorded one keeps the last recorded field. */
static int32_t field_step(recorded *r, int32_t step)
{
    size_t n;
    const int32_t *steps = bct_record_reader_field_steps(r->rd, FIELD[BCT_RECORDED_ROLE], &n);
    int32_t best = -1;
    for (size_t i = 0; steps && i < n; i++)
        if (steps[i] <= step && steps[i] > best)
            best = steps[i];
    return best;
}

/* The recorded outcome of step, attached to g (which points into r). */
static int attach_outcome(recorded *r, int32_t step, bct_grid *g, bct_error *err)
{
    free(r->skin);
    r->skin = NULL;
    if (!bct_record_reader_outcome(r->rd, step, r->outcome.values))
        return 0;
    if (bct_record_reader_outcome_skin(r->rd, step, &r->skin, &r->outcome.n_skin, err) < 0)
        return -1;
    r->outcome.skin = r->skin;
    g->outcome = &r->outcome;
    return 0;
}

static int step_field(recorded *r, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    double max;
    free(r->values);
    r->values = NULL;
    int32_t at = field_step(r, in->step);
    int found = at < 0 ? 0 : bct_record_reader_field(r->rd, FIELD[BCT_RECORDED_ROLE], at, &r->values, &max, err);
    if (found < 0)
        return -1;
    if (!found)
        return bct_error_set(err, "%s: no %s field at or before step %d", r->path,
                             FIELD[BCT_RECORDED_ROLE], in->step);
    out->grid = (bct_grid){.layout = BCT_GRID_LATTICE, .nx = r->dom.nx, .ny = r->dom.ny, .nz = r->dom.nz,
                           .quantity = BCT_RECORDED_ROLE == 0 ? "strain_energy_normalised" : "tgf",
                           .unit = "1", .max_value = max, .unit_raw = BCT_RECORDED_ROLE == 0 ? "J/m^3" : "1",
                           .values = r->values};
    out->metric = max;
    return BCT_RECORDED_ROLE == 0 ? attach_outcome(r, in->step, &out->grid, err) : 0;
}

static int step_cavity(recorded *r, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    bct_record_cavity_free(&r->cav);
    int found = bct_record_reader_cavity(r->rd, in->step, &r->cav, err);
    if (found < 0)
        return -1;
    if (!found)
        return bct_error_set(err, "%s: no cavity at step %d", r->path, in->step);
    out->cavity = r->cav;
    return 0;
}

static int step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    recorded *r = self;
    pace(r, in->step);
    return BCT_RECORDED_ROLE == 2 ? step_cavity(r, in, out, err) : step_field(r, in, out, err);
}

static void destroy(void *self)
{
    recorded *r = self;
    bct_record_reader_close(r->rd);
    bct_record_cavity_free(&r->cav);
    free(r->values);
    free(r->skin);
    free(r);
}

static const bct_plugin plugin = {
    .abi = BCT_PLUGIN_ABI,
    .name = BCT_RECORDED_NAME,
    .role = BCT_RECORDED_ROLE == 0 ? "mechanics" : BCT_RECORDED_ROLE == 1 ? "tgf" : "healing",
    .version = "1",
    .create = create,
    .step = step,
    .destroy = destroy,
};

const bct_plugin *bct_plugin_entry(void)
{
    return &plugin;
}
