/* tgf.c - the `tgf-implicit` plugin: growth-factor concentration c of thesis
 * eq. 3.2/3.7,  dc/dt - nu*Lap(c) + lambda*c = s*chi_al,  on the tissue sites
 * of the healing HCP lattice, implicit Euler in time (or the steady state),
 * no-flux at the cavity surface and, by default, at the box boundary.
 * Parameters, defaults and their sources: plugins/tgf/README.md. */
#include "bct_plugin.h"
#include "hcp.h"
#include "tgf_layer.h"
#include "tgf.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { MODE_TRANSIENT = 0, MODE_STEADY = 1 };
enum { OUTER_NOFLUX = 0, OUTER_FIXED = 1 };

typedef struct tgf {
    bct_hcp h;
    bct_domain dom;
    double nu, lambda, layer_mm, source;
    long substeps;
    int mode, outer, pattern, solver;
    double cg_rtol;
    unsigned char *empty;       /* current cavity mask */
    unsigned char *mask;        /* scratch: the mask of the incoming step */
    unsigned char *chi;         /* active layer chi_al */
    int have_mask;
    double *c;                  /* the field, all sites, 0 on the cavity */
    double *b;                  /* right-hand side scratch */
    float *out;                 /* published copy of c */
    tgf_solver *lin;
    int factored;               /* the factor matches (diag, w, mask) */
    int loaded;                 /* load() replaced the mask behind the solver's back */
    double f_diag, f_w;
} tgf;

static void tgf_destroy(void *self)
{
    tgf *t = self;
    if (!t)
        return;
    tgf_solver_destroy(t->lin);
    free(t->empty), free(t->mask), free(t->chi);
    free(t->c), free(t->b), free(t->out);
    free(t);
}

static const char *const modes[] = {"transient", "steady", NULL};
static const char *const outers[] = {"noflux", "fixed", NULL};
static const char *const patterns[] = {"fixed", "reanalyze", NULL};
static const char *const solvers[] = {"cholmod", "cg", NULL};

static int read_params(tgf *t, bct_params *p, bct_error *err)
{
    if (bct_params_double(p, "nu_mm2_per_day", 1.0, 0.0, 1e6, &t->nu, err) ||
        bct_params_double(p, "lambda_per_day", 1.0, 0.0, 1e6, &t->lambda, err) ||
        bct_params_double(p, "layer_mm", 2.5, 0.0, 1e6, &t->layer_mm, err) ||
        bct_params_double(p, "source_per_day", 1.0, 0.0, 1e6, &t->source, err) ||
        bct_params_int(p, "substeps", 1, 1, 100000, &t->substeps, err) ||
        bct_params_choice(p, "mode", "transient", modes, &t->mode, err) ||
        bct_params_choice(p, "outer", "noflux", outers, &t->outer, err) ||
        bct_params_choice(p, "pattern", "reanalyze", patterns, &t->pattern, err) ||
        bct_params_choice(p, "solver", "cg", solvers, &t->solver, err) ||
        bct_params_double(p, "cg_rtol", 1e-6, 1e-15, 1e-2, &t->cg_rtol, err))
        return -1;
    return 0;
}

/* Checks that need the lattice: the layer must hold at least the first
 * shell of neighbours (2r) and fit in the box; a steady state must exist. */
static int check_params(const tgf *t, bct_error *err)
{
    double ext[3];
    bct_hcp_extent(&t->h, ext);
    double lo = fmin(ext[0], fmin(ext[1], ext[2]));
    if (t->layer_mm > lo)
        return bct_error_set(err, "tgf-implicit: layer_mm = %g is wider than the domain (smallest extent %g mm)",
                             t->layer_mm, lo);
    if (t->layer_mm < 2.0 * t->h.r * (1 - 1e-9))
        return bct_error_set(err, "tgf-implicit: layer_mm = %g is narrower than the lattice spacing 2r = %g mm, "
                                  "the active layer would be empty", t->layer_mm, 2.0 * t->h.r);
    if (t->mode == MODE_STEADY && t->lambda == 0 && t->outer == OUTER_NOFLUX)
        return bct_error_set(err, "tgf-implicit: lambda_per_day = 0 with mode = steady and outer = noflux "
                                  "has no steady state (set lambda_per_day > 0 or outer = fixed)");
    return 0;
}

static int allocate(tgf *t, bct_error *err)
{
    size_t n = t->h.n;
    t->empty = calloc(n, 1), t->mask = calloc(n, 1), t->chi = calloc(n, 1);
    t->c = calloc(n, sizeof *t->c), t->b = calloc(n, sizeof *t->b);
    t->out = calloc(n, sizeof *t->out);
    if (!t->empty || !t->mask || !t->chi || !t->c || !t->b || !t->out)
        return bct_error_set(err, "tgf-implicit: out of memory for a %zu-site lattice", n);
    t->lin = tgf_solver_create(&t->h, t->solver, t->pattern, t->outer == OUTER_FIXED, t->cg_rtol, err);
    return t->lin ? 0 : -1;
}

/* On success *self is the plugin state, owned by the host: free with
 * tgf_destroy. */
static int tgf_create(const bct_domain *dom, bct_params *p, void **self, bct_error *err)
{
    if (!dom)
        return bct_error_set(err, "tgf-implicit: no domain");
    tgf *t = calloc(1, sizeof *t);
    if (!t)
        return bct_error_set(err, "tgf-implicit: out of memory");
    t->dom = *dom;
    if (bct_hcp_init(&t->h, dom->nx, dom->ny, dom->nz, dom->site_radius_mm, dom->origin_mm)) {
        tgf_destroy(t);
        return bct_error_set(err, "tgf-implicit: bad domain lattice %dx%dx%d with site_radius_mm = %g",
                             dom->nx, dom->ny, dom->nz, dom->site_radius_mm);
    }
    if (read_params(t, p, err) || check_params(t, err) || allocate(t, err)) {
        tgf_destroy(t);
        return -1;
    }
    *self = t;
    return 0;
}

/* Takes the cavity of this step (or the initial sphere / the last one when
 * there is none) and, if it changed, the new active layer. Sites that turn
 * empty lose their concentration; sites that turn tissue start at c = 0. */
static int update_geometry(tgf *t, const bct_cavity *cav, int *changed, bct_error *err)
{
    *changed = 0;
    if (!cav && t->have_mask)
        return 0;
    if (tgf_cavity_mask(&t->h, &t->dom, cav, t->mask, err) < 0)
        return -1;
    if (t->have_mask && memcmp(t->mask, t->empty, t->h.n) == 0)
        return 0;
    memcpy(t->empty, t->mask, t->h.n);
    t->have_mask = 1;
    *changed = 1;
    if (tgf_active_layer(&t->h, t->empty, t->layer_mm, t->chi) < 0)
        return bct_error_set(err, "tgf-implicit: out of memory for the active layer");
    for (size_t q = 0; q < t->h.n; q++)
        if (t->empty[q])
            t->c[q] = 0.0;
    return 0;
}

/* Factors diag*I - coef*nu*Lap unless the current factor already is it. */
static int ensure_factor(tgf *t, int changed, double diag, double coef, bct_error *err)
{
    double a = 2.0 * t->h.r;
    double w = coef * t->nu / (2.0 * a * a);  /* Lap c_i ~ sum_j (c_j - c_i)/(2a^2) */
    if (t->factored && !changed && diag == t->f_diag && w == t->f_w)
        return 0;
    t->factored = 0;
    /* after load() the solver's pattern may belong to another cavity */
    if (tgf_solver_factor(t->lin, t->empty, changed || t->loaded, diag, w, err))
        return -1;
    t->factored = 1, t->loaded = 0, t->f_diag = diag, t->f_w = w;
    return 0;
}

/* Steady mode: (lambda - nu*Lap) c = s*chi_al. */
static int solve_steady(tgf *t, int changed, bct_error *err)
{
    if (ensure_factor(t, changed, t->lambda, 1.0, err))
        return -1;
    for (size_t q = 0; q < t->h.n; q++)
        t->b[q] = t->source * t->chi[q];
    return tgf_solver_solve(t->lin, t->b, t->c, err);
}

/* Transient mode, implicit Euler with h = dt/substeps:
 * (1 + h*lambda - h*nu*Lap) c^{m+1} = c^m + h*s*chi_al. */
static int advance(tgf *t, int changed, double dt, bct_error *err)
{
    double h = dt / (double)t->substeps;
    if (ensure_factor(t, changed, 1.0 + h * t->lambda, h, err))
        return -1;
    for (long m = 0; m < t->substeps; m++) {
        for (size_t q = 0; q < t->h.n; q++)
            t->b[q] = t->c[q] + h * t->source * t->chi[q];
        if (tgf_solver_solve(t->lin, t->b, t->c, err))
            return -1;
    }
    return 0;
}

static void publish(tgf *t, bct_outputs *out)
{
    double mx = 0.0;
    for (size_t q = 0; q < t->h.n; q++) {
        t->out[q] = (float)t->c[q];
        mx = t->c[q] > mx ? t->c[q] : mx;   /* fmax is a call per site at -O2 */
    }
    memset(&out->grid, 0, sizeof out->grid);
    out->grid.layout = BCT_GRID_LATTICE;
    out->grid.nx = t->h.nx, out->grid.ny = t->h.ny, out->grid.nz = t->h.nz;
    out->grid.quantity = "tgf";
    out->grid.unit = "a.u.";        /* c in units of (source rate x 1 day), README */
    out->grid.unit_raw = "a.u.";
    out->grid.max_value = mx;
    out->grid.values = t->out;
    out->metric = mx;
}

/* One healing step: geometry from in->cavity, then the field over
 * in->dt_days (dt = 0, as at step 0, publishes the current field). */
static int tgf_step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    tgf *t = self;
    int changed;
    if (!(in->dt_days >= 0) || !isfinite(in->dt_days))
        return bct_error_set(err, "tgf-implicit: dt_days = %g at step %d must be finite and >= 0",
                             in->dt_days, (int)in->step);
    if (update_geometry(t, in->cavity, &changed, err))
        return -1;
    int rc = 0;
    if (t->mode == MODE_STEADY)
        rc = solve_steady(t, changed, err);
    else if (in->dt_days > 0)
        rc = advance(t, changed, in->dt_days, err);
    if (rc)
        return -1;
    publish(t, out);
    return 0;
}

/* Checkpoint: the field and the cavity mask it lives on. */
static int tgf_save(void *self, bct_state_writer *w)
{
    tgf *t = self;
    int32_t dims[3] = {t->h.nx, t->h.ny, t->h.nz};
    if (w->put(w->ctx, "tgf.dims", dims, sizeof dims) ||
        w->put(w->ctx, "tgf.c", t->c, t->h.n * sizeof *t->c))
        return -1;
    if (t->have_mask && w->put(w->ctx, "tgf.empty", t->empty, t->h.n))
        return -1;
    return 0;
}

static int tgf_load(void *self, bct_state_reader *r)
{
    tgf *t = self;
    int32_t dims[3];
    if (r->get(r->ctx, "tgf.dims", dims, sizeof dims) ||
        dims[0] != t->h.nx || dims[1] != t->h.ny || dims[2] != t->h.nz)
        return -1;
    if (r->get(r->ctx, "tgf.c", t->c, t->h.n * sizeof *t->c))
        return -1;
    t->factored = 0, t->loaded = 1;
    t->have_mask = r->get(r->ctx, "tgf.empty", t->empty, t->h.n) == 0;
    if (t->have_mask) {
        if (tgf_active_layer(&t->h, t->empty, t->layer_mm, t->chi) < 0)
            return -1;
        for (size_t q = 0; q < t->h.n; q++)
            if (t->empty[q])
                t->c[q] = 0.0;
    }
    return 0;
}

const tgf_times *tgf_plugin_times(void *self)
{
    return tgf_solver_times(((tgf *)self)->lin);
}

static const bct_plugin tgf_plugin = {
    .abi = BCT_PLUGIN_ABI,
    .name = "tgf-implicit",
    .role = "tgf",
    .version = "1.0",
    .create = tgf_create,
    .step = tgf_step,
    .save = tgf_save,
    .load = tgf_load,
    .destroy = tgf_destroy,
};

const bct_plugin *bct_plugin_entry(void)
{
    return &tgf_plugin;
}
