/* ca_plugin.c - plugin `ca-hcp` (role healing): the thesis' CA behind the
 * operations table. Reads its parameters, builds the initial wound from the
 * domain, runs one CA step per scheduled step and reports the cavity. */
#include "ca.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cavity.h"
#include "sample.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The key of p named key, or NULL when the config does not set it. */
static const bct_param *param_set(const bct_params *p, const char *key)
{
    for (size_t i = 0; i < p->n; i++)
        if (!strcmp(p->items[i].key, key))
            return &p->items[i];
    return NULL;
}

/* "file:line: " of a key, or "" when it came from --set (line 0). */
static const char *where(const bct_params *p, const bct_param *it)
{
    static char buf[512];
    if (it->line > 0)
        snprintf(buf, sizeof buf, "%s:%d: ", p->file ? p->file : "config", it->line);
    else
        buf[0] = 0;
    return buf;
}

/* kinetics = physical: the rates in physical units (ca_kinetics.h), turned
 * into the lattice parameters for this domain's r and dt. The lattice keys
 * they replace are refused, so a config says each rate once. */
static int read_physical(ca_params *q, const bct_domain *dom, bct_params *p, bct_error *err)
{
    static const char *const lattice_keys[] = {"p_edge", "alpha0", "alpha1", "redistribution_steps", NULL};
    for (int i = 0; lattice_keys[i]; i++) {
        const bct_param *it = param_set(p, lattice_keys[i]);
        if (it)
            return bct_error_set(err, "%s[%s] %s is a lattice parameter: with kinetics = physical give "
                                 "the rate (front_mm_per_day, mitosis_per_day, mitosis_strain_per_day, "
                                 "redistribution_mm; mobility as mobility_steps or mobility_mm2_per_day)",
                                 where(p, it), p->section, lattice_keys[i]);
    }
    /* Mobility: mobility_steps (default 4, per step whatever r: the lattice-scale
     * smoothing that sets the edge's roughness, so the edge front converges) or
     * mobility_mm2_per_day (a curvature coefficient D, N_d ~ dt/r^2: converges
     * only once sqrt(N_d lambda/6) 2r is well above 2r; README, "Physical kinetics"). */
    const bct_param *steps = param_set(p, "mobility_steps"), *diff = param_set(p, "mobility_mm2_per_day");
    if (steps && diff)
        return bct_error_set(err, "%s[%s] mobility_mm2_per_day and mobility_steps both given: choose one",
                             where(p, diff), p->section);
    long nd = 4;
    ca_kinetics k = ca_kinetics_default();
    if (bct_params_int(p, "mobility_steps", 4, 0, 10000, &nd, err) ||
        bct_params_double(p, "front_mm_per_day", k.front_mm_per_day, 0, 1e3, &k.front_mm_per_day, err) ||
        bct_params_double(p, "mitosis_per_day", k.mitosis_per_day, 0, 1e3, &k.mitosis_per_day, err) ||
        bct_params_double(p, "mitosis_strain_per_day", k.mitosis_strain_per_day, 0, 1e3,
                          &k.mitosis_strain_per_day, err) ||
        bct_params_double(p, "mobility_mm2_per_day", k.mobility_mm2_per_day, 0, 1e4, &k.mobility_mm2_per_day,
                          err) ||
        bct_params_double(p, "redistribution_mm", k.redistribution_mm, 0, 1e4, &k.redistribution_mm, err))
        return -1;
    /* the step the rates are converted at: the run's, unless the fitter runs
     * its model in steps (dt_days = 1) of a config whose step is another */
    double dt;
    if (bct_params_double(p, "kinetics_dt_days", dom->dt_days > 0 ? dom->dt_days : 1, 1e-6, 1e4, &dt, err))
        return -1;
    if (!diff)
        k.mobility_mm2_per_day = 0; /* given in steps: nothing to convert */
    ca_lattice_rates L;
    char why[512];
    if (ca_kinetics_to_lattice(&k, dom->site_radius_mm, dt, q->lambda, &L, why, sizeof why))
        return bct_error_set(err, "[%s] kinetics = physical: %s", p->section, why);
    q->kin = k;
    q->p_edge = L.p_edge, q->alpha0 = L.alpha0, q->alpha1 = L.alpha1;
    q->mobility_steps = diff ? L.mobility_steps : (int)nd;
    q->redistribution_steps = L.redistribution_steps;
    q->kin.mobility_mm2_per_day = diff ? L.mobility_mm2_per_day : -1; /* -1: given in steps */
    return 0;
}

/* Parameters (section [healing]); defaults are the thesis' values, and the
 * two free ones (mobility_steps, active_layer_mm) are calibrated so that the
 * 60^3 / radius-20 no-stress cavity is "almost closed" at step 85. */
static int read_params(ca_params *q, const bct_domain *dom, bct_params *p, bct_error *err)
{
    static const char *const layers[] = {"geometric", "tgf", NULL};
    static const char *const impls[] = {"fast", "reference", NULL};
    static const char *const kinetics[] = {"lattice", "physical", NULL};
    long nd = 0, nr = 0, band, seed_offset;
    if (bct_params_choice(p, "kinetics", "lattice", kinetics, &q->kinetics, err) ||
        bct_params_double(p, "lambda", 0.5, 1e-6, 1, &q->lambda, err))
        return -1;
    if (q->kinetics == CA_KINETICS_PHYSICAL) {
        if (read_physical(q, dom, p, err))
            return -1;
    } else if (bct_params_double(p, "p_edge", 0.05, 0, 1, &q->p_edge, err) ||
               bct_params_int(p, "mobility_steps", 4, 0, 10000, &nd, err) ||
               bct_params_double(p, "alpha0", 0.05, 0, 1, &q->alpha0, err) ||
               bct_params_double(p, "alpha1", 0.05, 0, 1, &q->alpha1, err) ||
               bct_params_int(p, "redistribution_steps", dom->nx / 2, 0, 100000, &nr, err))
        return -1;
    if (bct_params_choice(p, "active_layer", "geometric", layers, &q->active_layer, err) ||
        bct_params_double(p, "active_layer_mm", 2.0, 0, 1e4, &q->active_layer_mm, err) ||
        bct_params_double(p, "c_min", 0.5, -1e300, 1e300, &q->c_min, err) ||
        bct_params_int(p, "redistribution_band_sites", 0, 0, 100000, &band, err) ||
        bct_params_double(p, "noise", 1e-3, 0, 1, &q->noise, err) ||
        bct_params_int(p, "seed_offset", 0, 0, 2147483647L, &seed_offset, err) ||
        bct_params_choice(p, "impl", "fast", impls, &q->impl, err))
        return -1;
    if (q->alpha0 + q->alpha1 > 1)
        return bct_error_set(err, "[%s] alpha0 + alpha1 = %g must be <= 1 (a probability, eq. 3.8)",
                             p->section, q->alpha0 + q->alpha1);
    if (q->kinetics == CA_KINETICS_LATTICE) {
        q->mobility_steps = (int)nd;
        q->redistribution_steps = (int)nr;
    }
    q->redistribution_band = (int)band;
    /* Geometric active layer: cells within active_layer_mm, counted in
     * lattice steps of 2r (graph distance through cells from the cavity). */
    double steps = q->active_layer_mm / (2.0 * dom->site_radius_mm);
    if (steps > 254)
        return bct_error_set(err, "[%s] active_layer_mm = %g is more than 254 lattice steps",
                             p->section, q->active_layer_mm);
    /* physical: the nearest whole number of steps (error <= r, not 2r); the
     * old keys keep the floor, so existing configs run as before */
    q->layer_sites = q->kinetics == CA_KINETICS_PHYSICAL ? (int)floor(steps + 0.5) : (int)(steps + 1e-9);
    /* physical rates on a lattice too coarse for the layer: no silent zero */
    if (q->kinetics == CA_KINETICS_PHYSICAL && q->active_layer == CA_LAYER_GEOMETRIC && q->layer_sites == 0 &&
        q->alpha0 + q->alpha1 > 0)
        return bct_error_set(err, "[%s] kinetics = physical: active_layer_mm = %g is thinner than one lattice "
                             "step (2r = %g mm): the lattice is too coarse for the layer's mitosis",
                             p->section, q->active_layer_mm, 2.0 * dom->site_radius_mm);
    q->seed = dom->seed * 0x9e3779b97f4a7c15ULL + 0x6865616cULL + (uint64_t)seed_offset;
    return 0;
}

static int check_domain(const bct_domain *d, bct_error *err)
{
    if (d->nx < 3 || d->ny < 3 || d->nz < 3)
        return bct_error_set(err, "ca-hcp: domain %dx%dx%d: each dimension must be >= 3", d->nx, d->ny, d->nz);
    if ((double)d->nx * d->ny * d->nz > 4.0e9)
        return bct_error_set(err, "ca-hcp: domain %dx%dx%d has more than 4e9 sites", d->nx, d->ny, d->nz);
    if (!(d->site_radius_mm > 0))
        return bct_error_set(err, "ca-hcp: domain site_radius_mm = %g must be > 0", d->site_radius_mm);
    if (!(d->wound_radius_mm >= 0))
        return bct_error_set(err, "ca-hcp: domain wound_radius_mm = %g must be >= 0", d->wound_radius_mm);
    return 0;
}

static int alloc_state(ca *c, bct_error *err)
{
    size_t n = c->h.n;
    c->u = malloc(n);
    c->wound = calloc(n, 1);
    c->mark = calloc(n, 1);
    c->buf[0] = calloc(n, sizeof(float));
    c->buf[1] = calloc(n, sizeof(float));
    c->list = malloc(n * sizeof(size_t));
    c->list2 = malloc(n * sizeof(size_t));
    c->list3 = malloc(n * sizeof(size_t));
    c->keys = malloc(n * sizeof(uint64_t));
    c->keys2 = malloc(n * sizeof(uint64_t));
    c->cav = malloc((c->n_wound ? c->n_wound : 1) * sizeof(size_t));
    c->oi = malloc((c->n_wound ? c->n_wound : 1) * sizeof(int32_t));
    c->oj = malloc((c->n_wound ? c->n_wound : 1) * sizeof(int32_t));
    c->ok = malloc((c->n_wound ? c->n_wound : 1) * sizeof(int32_t));
    c->rng = gsl_rng_alloc(gsl_rng_mt19937);
    int bad = !c->u || !c->wound || !c->mark || !c->buf[0] || !c->buf[1] || !c->list || !c->list2 ||
              !c->list3 || !c->keys || !c->keys2 || !c->cav || !c->oi || !c->oj || !c->ok || !c->rng;
    for (int s = 0; s < 3; s++)
        bad |= ca_spans_alloc(&c->sp[s], &c->h) != 0;
    return bad ? bct_error_set(err, "ca-hcp: out of memory for a %dx%dx%d lattice", c->h.nx, c->h.ny, c->h.nz) : 0;
}

int ca_create(const bct_domain *dom, bct_params *p, ca **out, bct_error *err)
{
    *out = NULL;
    if (check_domain(dom, err))
        return -1;
    ca *c = calloc(1, sizeof *c);
    if (!c)
        return bct_error_set(err, "ca-hcp: out of memory");
    if (read_params(&c->par, dom, p, err) || ca_mech_read(&c->mech, dom, p, err) ||
        bct_hcp_init(&c->h, dom->nx, dom->ny, dom->nz, dom->site_radius_mm, dom->origin_mm) ||
        bct_domain_wound(&c->h, dom, &c->wound_sites, &c->n_wound, err) ||
        alloc_state(c, err) || (c->par.impl == CA_IMPL_REFERENCE && ca_ref_init(c, err))) {
        if (!err || !err->code)
            bct_error_set(err, "ca-hcp: cannot build the HCP lattice");
        ca_destroy(c);
        return -1;
    }
    for (int cl = 0; cl < 4; cl++)
        for (int m = 0; m < BCT_HCP_NB; m++)
            for (int a = 0; a < 3; a++)
                if (c->h.off[cl][m][a] < -1 || c->h.off[cl][m][a] > 1) {
                    ca_destroy(c);
                    return bct_error_set(err, "ca-hcp: HCP offset outside +-1 (band dilation assumes it)");
                }
    /* Omega_wound: the initial sphere, empty; every other site holds a cell */
    memset(c->u, 1, c->h.n);
    for (size_t w = 0; w < c->n_wound; w++)
        c->wound[c->wound_sites[w]] = 1, c->u[c->wound_sites[w]] = 0;
    gsl_rng_set(c->rng, (unsigned long)(c->par.seed & 0xffffffffUL));
    ca_update_cavity(c);
    *out = c;
    return 0;
}

void ca_destroy(ca *c)
{
    if (!c)
        return;
    free(c->u), free(c->wound), free(c->mark), free(c->buf[0]), free(c->buf[1]);
    free(c->list), free(c->list2), free(c->list3), free(c->keys), free(c->keys2);
    free(c->cav), free(c->oi), free(c->oj), free(c->ok), free(c->wound_sites), free(c->nb);
    for (int s = 0; s < 3; s++)
        ca_spans_free(&c->sp[s]);
    if (c->rng)
        gsl_rng_free(c->rng);
    free(c);
}

void ca_update_cavity(ca *c)
{
    size_t n = 0;
    for (size_t w = 0; w < c->n_wound; w++)
        if (!c->u[c->wound_sites[w]])
            c->cav[n++] = c->wound_sites[w];
    c->n_cav = n;
}

/* One CA step: the four stages of section 3.2 in the thesis' order. */
int ca_step(ca *c, const bct_grid *strain, const bct_grid *tgf, bct_error *err)
{
    if (strain && bct_sample_check(strain, "ca-hcp: strain input", err))
        return -1;
    if (tgf && bct_sample_check(tgf, "ca-hcp: tgf input", err))
        return -1;
    if (c->par.active_layer == CA_LAYER_TGF && !tgf)
        return bct_error_set(err, "ca-hcp: active_layer = tgf needs a TGF input ([tgf] section)");
    if (ca_mech_halted(&c->mech, (long)c->step, c->n_cav, c->n_wound, bct_hcp_site_volume(&c->h))) {
        c->step++; /* seroma floor: nothing moves */
        return 0;
    }
    c->strain = strain, c->tgf = tgf;
    c->strain_max = strain ? bct_grid_max(strain) : 0.0f;
    int ref = c->par.impl == CA_IMPL_REFERENCE;
    ca_params kept = c->par; /* mechanisms scale this step's rates only */
    if (ca_mech_modifies_rates(&c->mech)) {
        double f = ca_mech_rate_factor(&c->mech, (long)c->step);
        c->par.p_edge *= f, c->par.alpha0 *= f, c->par.alpha1 *= f;
    }
    double t[5];
    t[0] = now_s();
    c->last_edge_divisions = ref ? ca_ref_edge_mitosis(c) : ca_edge_mitosis(c);
    ca_update_cavity(c);
    t[1] = now_s();
    ref ? ca_ref_cell_mobility(c) : ca_cell_mobility(c);
    ca_update_cavity(c);
    t[2] = now_s();
    size_t n_div = ref ? ca_ref_active_layer_mitosis(c) : ca_active_layer_mitosis(c);
    c->last_layer_divisions = n_div;
    t[3] = now_s();
    c->last_filled = ref ? ca_ref_cell_redistribution(c, c->list2, n_div)
                         : ca_cell_redistribution(c, c->list2, n_div);
    ca_update_cavity(c);
    if (ca_mech_contract(&c->mech, (long)c->step, &c->h, c->u, c->cav, c->n_cav, c->list3, c->rng))
        ca_update_cavity(c);
    c->par = kept;
    t[4] = now_s();
    for (int s = 0; s < 4; s++)
        c->stage_seconds[s] += t[s + 1] - t[s];
    c->step++;
    c->strain = c->tgf = NULL;
    return 0;
}

/* ---- operations table ---- */

static int op_create(const bct_domain *dom, bct_params *p, void **self, bct_error *err)
{
    ca *c;
    if (ca_create(dom, p, &c, err))
        return -1;
    *self = c;
    return 0;
}

static int op_step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    ca *c = self;
    if (in->step > 0 && c->n_cav > 0 && ca_step(c, in->strain, in->tgf, err))
        return -1;
    if (in->step > 0)
        c->metric = in->strain ? in->strain->max_value : 0.0;
    bct_cavity_fill(&out->cavity, &c->h, c->cav, c->n_cav, c->oi, c->oj, c->ok);
    out->metric = c->metric;
    return 0;
}

/* Checkpoint: u, the step counter, the metric and the raw GSL state, so a
 * restored run continues bit-identically. */
static int op_save(void *self, bct_state_writer *w)
{
    ca *c = self;
    int64_t dims[4] = {c->h.nx, c->h.ny, c->h.nz, (int64_t)gsl_rng_size(c->rng)};
    if (w->put(w->ctx, "dims", dims, sizeof dims) || w->put(w->ctx, "u", c->u, c->h.n) ||
        w->put(w->ctx, "step", &c->step, sizeof c->step) ||
        w->put(w->ctx, "metric", &c->metric, sizeof c->metric) ||
        w->put(w->ctx, "rng", gsl_rng_state(c->rng), gsl_rng_size(c->rng)))
        return -1;
    return 0;
}

static int op_load(void *self, bct_state_reader *r)
{
    ca *c = self;
    int64_t dims[4], want[4] = {c->h.nx, c->h.ny, c->h.nz, (int64_t)gsl_rng_size(c->rng)};
    if (r->get(r->ctx, "dims", dims, sizeof dims) || memcmp(dims, want, sizeof dims))
        return -1;
    unsigned char *u = malloc(c->h.n);
    if (!u || r->get(r->ctx, "u", u, c->h.n) || r->get(r->ctx, "step", &c->step, sizeof c->step) ||
        r->get(r->ctx, "metric", &c->metric, sizeof c->metric) ||
        r->get(r->ctx, "rng", gsl_rng_state(c->rng), gsl_rng_size(c->rng))) {
        free(u);
        return -1;
    }
    /* cells outside the wound are never removed: refuse a state that does */
    for (size_t s = 0; s < c->h.n; s++)
        if ((!c->wound[s] && u[s] != 1) || u[s] > 1) {
            free(u);
            return -1;
        }
    memcpy(c->u, u, c->h.n);
    free(u);
    ca_update_cavity(c);
    return 0;
}

static void op_destroy(void *self)
{
    ca_destroy(self);
}

static const bct_plugin ca_hcp_plugin = {
    .abi = BCT_PLUGIN_ABI,
    .name = "ca-hcp",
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
    return &ca_hcp_plugin;
}
