/* test_plugins.c - tiny deterministic plugins that exist to test the
 * framework (not models): which inputs each step saw, failures on demand.
 * Built three times, once per role (BCT_TEST_ROLE = 0 mechanics, 1 tgf,
 * 2 healing), plus once with a wrong ABI number (BCT_TEST_BAD_ABI).
 *
 * Parameters (all roles): trace = FILE (append "step S in a=b ..." lines),
 * fail_at_step = N (step() returns an error), sleep_ms = N (per step),
 * crash_at_step = N (abort() inside step: a dying process),
 * bad_output = dims|volume|site|closed|nan at bad_at_step = N (the output
 * of that step is corrupted the named way: the host must refuse it).
 * healing: shrink = sites removed per step (default 10).
 * mechanics: outcome = yes attaches a healed-breast outcome to the grid:
 * values[q] = q + step / 4, and 3 skin nodes at x = 10, 20, 30 mm moved
 * inward by step / 2 mm (signed distance -step / 2). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bct_plugin.h"

static const char *const bad_kinds[] = {"none", "dims", "volume", "site", "closed", "nan", NULL};

typedef struct tp {
    bct_domain dom;
    char trace[512];
    long fail_at, crash_at, sleep_ms, shrink, bad_at;
    int bad;                     /* index in bad_kinds; 0 = none */
    int32_t n, cap;              /* healing: current empty sites */
    int32_t *i, *j, *k;
    float *values;               /* mechanics/tgf: 4x4x4 sub-box */
    int with_outcome;            /* mechanics: attach an outcome */
    bct_outcome outcome;
    float skin[3 * BCT_SKIN_STRIDE];
    double sum_in;
} tp;

static int create(const bct_domain *d, bct_params *p, void **self, bct_error *err)
{
    tp *t = calloc(1, sizeof *t);
    const char *trace;
    t->dom = *d;
    if (bct_params_string(p, "trace", "", &trace, err) ||
        bct_params_int(p, "fail_at_step", -1, -1, 1 << 30, &t->fail_at, err) ||
        bct_params_int(p, "crash_at_step", -1, -1, 1 << 30, &t->crash_at, err) ||
        bct_params_int(p, "sleep_ms", 0, 0, 100000, &t->sleep_ms, err) ||
        bct_params_int(p, "shrink", 10, 1, 1 << 30, &t->shrink, err) ||
        bct_params_choice(p, "bad_output", "none", bad_kinds, &t->bad, err) ||
        bct_params_int(p, "bad_at_step", -1, -1, 1 << 30, &t->bad_at, err) ||
        (BCT_TEST_ROLE == 0 && bct_params_bool(p, "outcome", 0, &t->with_outcome, err))) {
        free(t);
        return -1;
    }
    snprintf(t->trace, sizeof t->trace, "%s", trace);
    t->cap = 100;
    t->n = t->cap;
    t->i = malloc(sizeof(int32_t) * (size_t)t->cap);
    t->j = malloc(sizeof(int32_t) * (size_t)t->cap);
    t->k = malloc(sizeof(int32_t) * (size_t)t->cap);
    for (int32_t s = 0; s < t->cap; s++) {
        t->i[s] = s % 10, t->j[s] = (s / 10) % 10, t->k[s] = 1;
    }
    t->values = calloc(64, sizeof(float));
    *self = t;
    return 0;
}

static void trace_line(tp *t, const bct_inputs *in, const char *role)
{
    if (!t->trace[0])
        return;
    FILE *f = fopen(t->trace, "a");
    if (!f)
        return;
    fprintf(f, "%s %d", role, in->step);
    if (in->strain)
        fprintf(f, " strain=%d", (int)in->strain->values[0]);
    if (in->tgf)
        fprintf(f, " tgf=%d", (int)in->tgf->values[0]);
    if (in->cavity)
        fprintf(f, " cavity=%d", in->cavity->n);
    fprintf(f, "\n");
    fclose(f);
}

static int common_step(tp *t, const bct_inputs *in, const char *role, bct_error *err)
{
    trace_line(t, in, role);
    if (t->sleep_ms)
        usleep((useconds_t)t->sleep_ms * 1000);
    if (in->step == t->crash_at)
        abort();
    if (in->step == t->fail_at)
        return bct_error_set(err, "test plugin %s: failing at step %d as asked", role, in->step);
    return 0;
}

/* The outcome of step (test-mech outcome = yes), in t's own storage. */
static const bct_outcome *make_outcome(tp *t, int32_t step)
{
    for (int q = 0; q < BCT_OUTCOME_N; q++)
        t->outcome.values[q] = q + step / 4.0;
    for (int n = 0; n < 3; n++) {
        float *x = t->skin + n * BCT_SKIN_STRIDE;
        float d = -0.5f * (float)step;
        x[0] = x[3] = 10.0f * (float)(n + 1), x[1] = 50, x[2] = 0;
        x[4] = 50 + d, x[5] = 0, x[6] = d, x[7] = 1;
    }
    t->outcome.n_skin = 3;
    t->outcome.skin = t->skin;
    return &t->outcome;
}

/* Mechanics and TGF: a 4x4x4 lattice sub-box whose first value is the step
 * (so the trace of the consumer shows which step it got). */
static int step_field(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    tp *t = self;
    if (common_step(t, in, BCT_TEST_ROLE == 0 ? "mechanics" : "tgf", err))
        return -1;
    for (int s = 0; s < 64; s++)
        t->values[s] = s ? (float)((in->cavity ? in->cavity->n : 0) % 7) : (float)in->step;
    out->grid = (bct_grid){.layout = BCT_GRID_LATTICE, .offset = {1, 1, 1}, .nx = 4, .ny = 4, .nz = 4,
                           .quantity = "test", .unit = "1", .max_value = in->step, .unit_raw = "1",
                           .values = t->values,
                           .outcome = t->with_outcome ? make_outcome(t, in->step) : NULL};
    out->metric = in->step;
    if (in->step == t->bad_at && t->bad == 1)
        out->grid.nx = 0;
    if (in->step == t->bad_at && t->bad == 5)
        t->values[5] = 0.0f / 0.0f;
    return 0;
}

/* bad_output for healing: the cavity of this step made wrong one way. */
static void corrupt_cavity(tp *t, bct_cavity *c)
{
    if (t->bad == 1)
        c->dims[0] = 0, c->volume_mm3 = -1;
    else if (t->bad == 2)
        c->volume_mm3 = -1;
    else if (t->bad == 3 && c->n > 0)
        t->i[0] = t->dom.nx;
    else if (t->bad == 4)
        c->closed = !c->closed;
    else if (t->bad == 5)
        c->centroid_mm[1] = 0.0 / 0.0;
}

/* Healing: a cavity of 100 sites that loses `shrink` sites per step. */
static int step_heal(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    tp *t = self;
    if (common_step(t, in, "healing", err))
        return -1;
    if (in->step > 0)
        t->n = t->n > t->shrink ? t->n - (int32_t)t->shrink : 0;
    double v = 4.0 * 1.4142135623730951 * t->dom.site_radius_mm * t->dom.site_radius_mm * t->dom.site_radius_mm;
    out->cavity = (bct_cavity){
        .dims = {t->dom.nx, t->dom.ny, t->dom.nz}, .site_radius_mm = t->dom.site_radius_mm,
        .volume_mm3 = v * t->n, .centroid_mm = {1, 2, 3}, .diameters_mm = {4, 5, 6},
        .cells = (int64_t)t->dom.nx * t->dom.ny * t->dom.nz - t->n, .closed = t->n == 0,
        .n = t->n, .i = t->i, .j = t->j, .k = t->k,
    };
    if (in->step == t->bad_at)
        corrupt_cavity(t, &out->cavity);
    return 0;
}

/* Checkpoints: the healing test plugin's state is its cavity size. */
static int save(void *self, bct_state_writer *w)
{
    tp *t = self;
    return w->put(w->ctx, "n", &t->n, sizeof t->n);
}

static int load(void *self, bct_state_reader *r)
{
    tp *t = self;
    return r->get(r->ctx, "n", &t->n, sizeof t->n);
}

static void destroy(void *self)
{
    tp *t = self;
    free(t->i);
    free(t->j);
    free(t->k);
    free(t->values);
    free(t);
}

static const bct_plugin plugin = {
#ifdef BCT_TEST_BAD_ABI
    .abi = 99,
#else
    .abi = BCT_PLUGIN_ABI,
#endif
    .name = BCT_TEST_NAME,
    .role = BCT_TEST_ROLE == 0 ? "mechanics" : BCT_TEST_ROLE == 1 ? "tgf" : "healing",
    .version = "test-1",
    .create = create,
    .step = BCT_TEST_ROLE == 2 ? step_heal : step_field,
    .save = BCT_TEST_ROLE == 2 ? save : NULL,
    .load = BCT_TEST_ROLE == 2 ? load : NULL,
    .destroy = destroy,
};

const bct_plugin *bct_plugin_entry(void)
{
    return &plugin;
}
