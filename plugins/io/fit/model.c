/* model.c - runs the healing model for the fitting layer (model.h). */
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <glib.h>
#include <omp.h>

#include "config.h"
#include "inproc.h"
#include "kinetics.h"

/* Wall-clock seconds (GLib's monotonic clock). */
static double now_s(void)
{
    return (double)g_get_monotonic_time() / 1e6;
}

void fit_setup_from_data(fit_setup *s, const bct_data *d)
{
    const double *y = d->y[0];
    double v = y[OBS_VOLUME];
    memset(s->axes_mm, 0, sizeof s->axes_mm);
    if (isnan(v) && y[OBS_DX] > 0 && y[OBS_DY] > 0 && y[OBS_DZ] > 0) {
        /* the ellipsoid of the three diameters, mm^3 -> cm^3 */
        v = M_PI / 6 * y[OBS_DX] * y[OBS_DY] * y[OBS_DZ] / 1000;
        for (int a = 0; a < 3; a++)
            s->axes_mm[a] = y[OBS_DX + a] / 2;
    }
    s->v0_cm3 = v;
    s->r0_mm = cbrt(3 * v * 1000 / (4 * M_PI));
}

void fit_setup_scale_volume(fit_setup *s, double factor)
{
    double l = cbrt(factor);
    s->v0_cm3 *= factor, s->r0_mm *= l;
    for (int a = 0; a < 3; a++)
        s->axes_mm[a] *= l;
}

void fit_strv_free(char **v, int n)
{
    for (int i = 0; v && i < n; i++)
        free(v[i]);
    free(v);
}

static char *fmt(const char *f, const char *k, double x)
{
    char buf[256];
    snprintf(buf, sizeof buf, f, k, x);
    return strdup(buf);
}

/* ca-hcp: alpha1 of eq. 3.8 (1/step, with alpha0 = 0.05 in diagnose.ini).
 * levelset: beta1_mm_per_day, the strain part of the front speed (its
 * beta0 is 0.37 mm/day); the same range relative to the constant part. */
static const fit_family families[] = {
    {"ca-hcp", "healing.alpha1", 0.005, 0.9, "healing.alpha1=0.1", 1, 0, 1},
    {"levelset", "healing.beta1_mm_per_day", 0.037, 6.7, "healing.beta1_mm_per_day=0.74", 0, 1, 0},
};
/* ca-hcp with kinetics = physical (kinetics.h): the strain part as a rate,
 * per day of the config's time scale (alpha1 = rate x the config's dt, the
 * same range as alpha1 at dt = 0.5 d). */
static const fit_family physical_family = {
    "ca-hcp", "healing.mitosis_strain_per_day", 0.01, 1.8, "healing.mitosis_strain_per_day=0.2", 1, 0, 1};

static const fit_family *family_named(const char *plugin)
{
    for (size_t i = 0; i < sizeof families / sizeof families[0]; i++)
        if (plugin && !strcmp(plugin, families[i].plugin))
            return &families[i];
    return NULL;
}

static const fit_family *config_family(const bct_config *c, const char *config, bct_error *err)
{
    const char *plugin = c->role[BCT_ROLE_HEALING].plugin;
    const fit_family *f = fit_kinetics_physical(c) ? &physical_family : family_named(plugin);
    if (!f)
        bct_error_set(err, "%s: [healing] plugin = %s: bct fit, diagnose and synth drive ca-hcp or levelset",
                      config, plugin ? plugin : "(none)");
    return f;
}

const fit_family *fit_family_of(const char *config, const char *const *over, int nover, bct_error *err)
{
    bct_config *c = bct_config_load(config, NULL, over, nover, err);
    if (!c)
        return NULL;
    const fit_family *f = config_family(c, config, err);
    bct_config_destroy(c);
    return f;
}

/* The config's geometry: lattice size, wound radius and layer width in
 * lattice steps (0 for a model without one; negative: -(its width in mm),
 * kept in mm because the config's rates are physical, fit_kinetics_physical),
 * and its healing family. */
static int config_geometry(const fit_setup *s, int *nx, double *wound_steps, double *layer_steps,
                           const fit_family **fam, bct_error *err)
{
    bct_config *c = bct_config_load(s->config, NULL, s->over, s->nover, err);
    if (!c)
        return -1;
    double r = c->domain.site_radius_mm, layer = 0;
    *nx = c->domain.nx;
    *wound_steps = c->domain.wound_radius_mm / (2 * r);
    /* a family set by the caller wins: synth's --set may name the plugin */
    if (!(*fam = s->family ? s->family : config_family(c, s->config, err))) {
        bct_config_destroy(c);
        return -1;
    }
    bct_params *p = (*fam)->layer_mm ? bct_config_params(c, BCT_ROLE_HEALING) : NULL;
    int rc = p ? bct_params_double(p, "active_layer_mm", 2.0, 0, 1e4, &layer, err) : 0;
    *layer_steps = layer / (2 * r);
    if (!rc && p && fit_kinetics_physical(c))
        *layer_steps = -layer;
    bct_params_destroy(p);
    bct_config_destroy(c);
    return rc;
}

/* Geometry of the fitting lattice: N and r from the config's wound in steps. */
static int fit_geometry(const fit_setup *s, int *N, double *r, double *layer_mm, const fit_family **fam,
                        bct_error *err)
{
    int nx;
    double ws, ls;
    if (config_geometry(s, &nx, &ws, &ls, fam, err))
        return -1;
    *N = s->lattice > 0 ? s->lattice : nx;
    /* the wound keeps its size relative to the box, in lattice steps; the
     * site radius makes it the measured size in mm (an ellipsoid: its widest
     * semi-axis, so that it fits the box as the config's sphere does) */
    double wound_steps = ws * *N / nx, widest = s->r0_mm;
    for (int a = 0; a < 3; a++)
        widest = fmax(widest, s->axes_mm[a]);
    *r = widest / (2 * wound_steps);
    *layer_mm = ls < 0 ? -ls : ls * 2 * *r * *N / nx;
    return 0;
}

double fit_model_site_radius(const fit_setup *s, bct_error *err)
{
    int N;
    double r, l;
    const fit_family *f;
    return fit_geometry(s, &N, &r, &l, &f, err) ? -1 : r;
}

/* The last value a user override gives key ("section.key"), NULL if none. */
static const char *user_value(const fit_setup *s, const char *key)
{
    const char *v = NULL;
    size_t n = strlen(key);
    for (int i = 0; i < s->nover; i++)
        if (!strncmp(s->over[i], key, n) && s->over[i][n] == '=')
            v = s->over[i] + n + 1;
    return v;
}

static int is_fe(const char *plugin)
{
    return plugin && (!strcmp(plugin, "neohookean") || !strcmp(plugin, "linear-elastic"));
}

static void copy_name(char *dst, size_t n, const bct_config *c, int role)
{
    const char *p = c->role[role].present && c->role[role].plugin ? c->role[role].plugin : "";
    snprintf(dst, n, "%s", p);
}

int fit_model_info_get(const fit_setup *s, fit_model_info *info, bct_error *err)
{
    memset(info, 0, sizeof *info);
    info->voxel_mm = info->config_voxel_mm = NAN;
    bct_config *c = bct_config_load(s->config, NULL, s->over, s->nover, err);
    if (!c)
        return -1;
    copy_name(info->mechanics, sizeof info->mechanics, c, BCT_ROLE_MECHANICS);
    copy_name(info->tgf, sizeof info->tgf, c, BCT_ROLE_TGF);
    copy_name(info->healing, sizeof info->healing, c, BCT_ROLE_HEALING);
    info->every = c->role[BCT_ROLE_MECHANICS].present ? c->role[BCT_ROLE_MECHANICS].every : 0;
    info->coupled = is_fe(info->mechanics);
    int rc = 0;
    if (info->coupled) {
        bct_params *p = bct_config_params(c, BCT_ROLE_MECHANICS);
        rc = p ? bct_params_double(p, "voxel_mm", 5, 0.5, 50, &info->config_voxel_mm, err) : 0;
        bct_params_destroy(p);
        info->voxel_mm = s->mech_voxel_mm > 0 && !user_value(s, "mechanics.voxel_mm") ? s->mech_voxel_mm
                                                                                     : info->config_voxel_mm;
    }
    bct_config_destroy(c);
    return rc;
}

static int config_is_fe(const fit_setup *s)
{
    bct_error err = {0};
    bct_config *c = bct_config_load(s->config, NULL, s->over, s->nover, &err);
    int fe = c && is_fe(c->role[BCT_ROLE_MECHANICS].present ? c->role[BCT_ROLE_MECHANICS].plugin : NULL);
    bct_config_destroy(c);
    return fe;
}

/* The coupled model's mesh for the fit: the FE voxel at s->mech_voxel_mm
 * unless the user set mechanics.voxel_mm. The mesh is in mm and independent
 * of the lattice, so only its cost and accuracy change (README, "The
 * coupled model"). Part of the fitted model (the extended config keeps it).
 * NULL: no FE mechanics, or nothing to change; caller frees. */
static char *mechanics_mesh(const fit_setup *s)
{
    if (!(s->mech_voxel_mm > 0) || user_value(s, "mechanics.voxel_mm") || !config_is_fe(s))
        return NULL;
    return fmt("mechanics.%s=%.17g", "voxel_mm", s->mech_voxel_mm);
}

/* What a fitting run of the coupled model need not compute, appended to v
 * (room for 3): the outcome (its pre-op gravity solve) and the run-on to
 * the next mechanics step after closure; the fit reads the cavity only.
 * And how it solves: the multigrid, which `solver = auto` picks only from
 * 40k DOFs (the tests' CHOLMOD records), on the fitting mesh too (10 mm,
 * 7k DOFs): CHOLMOD's triangular solves on an earlier factor were half of
 * a fitting run's CPU, and the multigrid cut the ensemble's CPU by 38%
 * (bench_fit_coupled, 4 seeds: 6.9 -> 4.3 s). Not part of the model: the
 * volume curve stays what it was (bench_fit_coupled, max difference 0 on
 * seeds 1-4, to the 4 decimals printed), and the extended config keeps
 * the config's values. Returns the number appended. */
static int mechanics_run_only(const fit_setup *s, char **v)
{
    int m = 0;
    if (!config_is_fe(s))
        return 0;
    if (!user_value(s, "mechanics.outcome"))
        v[m++] = strdup("mechanics.outcome=no");
    if (!user_value(s, "run.end_on_mechanics"))
        v[m++] = strdup("run.end_on_mechanics=no");
    if (!user_value(s, "mechanics.solver"))
        v[m++] = strdup("mechanics.solver=mg");
    return m;
}

char **fit_model_overrides(const fit_setup *s, const char *const *extra, int nextra, int *n, bct_error *err)
{
    int N;
    double r, layer_mm;
    const fit_family *fam;
    if (fit_geometry(s, &N, &r, &layer_mm, &fam, err))
        return NULL;
    int m = 0, cap = s->nover + nextra + 20;
    char **v = calloc((size_t)cap, sizeof *v);
    if (!v)
        return NULL;
    for (int i = 0; i < s->nover; i++)
        v[m++] = strdup(s->over[i]);
    char buf[256];
    const char *ax[3] = {"nx", "ny", "nz"};
    for (int a = 0; a < 3; a++) {
        snprintf(buf, sizeof buf, "domain.%s=%d", ax[a], N);
        v[m++] = strdup(buf);
    }
    v[m++] = fmt("domain.%s=%.17g", "site_radius_mm", r);
    v[m++] = fmt("domain.%s=%.17g", "wound_radius_mm", s->r0_mm);
    if (s->axes_mm[0] > 0) {
        const char *key[3] = {"wound_semi_axis_mm_x", "wound_semi_axis_mm_y", "wound_semi_axis_mm_z"};
        for (int a = 0; a < 3; a++)
            v[m++] = fmt("domain.%s=%.17g", key[a], s->axes_mm[a]);
    }
    /* the step length the run's day-valued keys are read with (model.h) */
    v[m++] = fmt("domain.%s=%.17g", "dt_days", s->step_days > 0 ? s->step_days : 1.0);
    double kdt = fit_kinetics_step_days(s->config, s->over, s->nover, err);
    if (kdt < 0) {
        fit_strv_free(v, m);
        return NULL;
    }
    if (kdt > 0) /* physical rates: converted at the config's step (kinetics.h) */
        v[m++] = fmt("healing.%s=%.17g", "kinetics_dt_days", kdt);
    if (fam->layer_mm)
        v[m++] = fmt("healing.%s=%.17g", "active_layer_mm", layer_mm + 1e-9);
    char *mesh = mechanics_mesh(s);
    if (mesh)
        v[m++] = mesh;
    snprintf(buf, sizeof buf, "run.max_steps=%d", s->max_steps > 0 ? s->max_steps : 400);
    v[m++] = strdup(buf);
    v[m++] = strdup("run.max_days=0");
    for (int i = 0; i < nextra; i++)
        v[m++] = strdup(extra[i]);
    for (int i = 0; i < m; i++)
        if (!v[i]) {
            fit_strv_free(v, m);
            bct_error_set(err, "fit: out of memory");
            return NULL;
        }
    *n = m;
    return v;
}

void fit_curve_free(fit_curve *c)
{
    free(c->mean), free(c->sdev), free(c->seed);
    memset(c, 0, sizeof *c);
}

int fit_curve_copy(fit_curve *dst, const fit_curve *src)
{
    size_t n = (size_t)(src->n > 0 ? src->n : 1), S = (size_t)(src->seeds > 0 ? src->seeds : 1);
    *dst = *src;
    dst->mean = malloc(n * sizeof *dst->mean);
    dst->sdev = malloc(n * sizeof *dst->sdev);
    dst->seed = malloc(n * S * sizeof *dst->seed);
    if (!dst->mean || !dst->sdev || !dst->seed) {
        fit_curve_free(dst);
        return -1;
    }
    memcpy(dst->mean, src->mean, (size_t)src->n * sizeof *dst->mean);
    memcpy(dst->sdev, src->sdev, (size_t)src->n * sizeof *dst->sdev);
    if (src->seed)
        memcpy(dst->seed, src->seed, (size_t)src->n * S * sizeof *dst->seed);
    return 0;
}

typedef struct run_rows {
    int n, cap;
    double (*o)[OBS_N];
} run_rows;

static int rows_push(run_rows *r, const bct_cavity *cav)
{
    if (r->n == r->cap) {
        int cap = r->cap ? 2 * r->cap : 128;
        void *p = realloc(r->o, (size_t)cap * sizeof *r->o);
        if (!p)
            return -1;
        r->o = p, r->cap = cap;
    }
    double *o = r->o[r->n++];
    o[OBS_VOLUME] = cav->volume_mm3 / 1000;
    for (int a = 0; a < 3; a++) {
        o[OBS_DX + a] = cav->n ? cav->diameters_mm[a] : 0;
        o[OBS_CX + a] = cav->centroid_mm[a];
    }
    return 0;
}

static int copy_rows(run_rows *dst, const run_rows *src)
{
    dst->o = malloc((size_t)(src->n ? src->n : 1) * sizeof *dst->o);
    if (!dst->o)
        return -1;
    memcpy(dst->o, src->o, (size_t)src->n * sizeof *dst->o);
    dst->n = dst->cap = src->n;
    return 0;
}

/* Loading a config and creating or destroying a run load plugins with
 * libltdl, which keeps global state (lt_dlerror, its handle list) and is
 * not thread-safe; bct_plugin_search_path has a static buffer. So the
 * seeds of an ensemble, run on threads, take this lock for those calls
 * only: the steps themselves touch nothing shared (every plugin instance
 * owns its state, its GSL generator and its CHOLMOD workspace). */
static GMutex load_lock;

/* Model runs made by this process (fit_model_runs), counted atomically:
 * seeds run on threads. */
static gint runs_made;

long fit_model_runs(void)
{
    return g_atomic_int_get(&runs_made);
}

/* A failing ensemble is infeasible whatever its other seeds give (fit.c
 * takes its chi^2 as inf), so once seed k has failed the seeds after it
 * stop: the unstarted ones are not run, the running ones stop at their
 * next step. The seeds before k go on: the error reported is the first
 * failing seed's in seed order, and that seed is never stopped (only a
 * seed after a failed one is), so the message does not depend on the
 * threads or their timing. Which later seeds had started does: the count
 * of runs made (fit_model_runs) of a failing ensemble is not fixed. */
typedef struct seed_stop {
    gint first_failed;          /* lowest failed seed index so far; S = none */
} seed_stop;

static int seed_stopped(seed_stop *st, int k)
{
    return g_atomic_int_get(&st->first_failed) < k;
}

static void seed_failed(seed_stop *st, int k)
{
    gint f;
    while ((f = g_atomic_int_get(&st->first_failed)) > k && !g_atomic_int_compare_and_exchange(&st->first_failed, f, k))
        ;
}

/* One run of the config c (seed k): its cavity at every step until it
 * ends. 1 when stopped because an earlier seed failed (no error set). */
static int run_one(const bct_config *c, int k, seed_stop *st, run_rows *r, bct_error *err)
{
    if (seed_stopped(st, k))
        return 1;
    g_mutex_lock(&load_lock);
    g_atomic_int_inc(&runs_made);
    bct_inproc *ip = bct_inproc_create(c, err);
    g_mutex_unlock(&load_lock);
    if (!ip)
        return -1;
    bct_inproc_result res;
    int rc = 0;
    double cen[3] = {0, 0, 0};
    for (;;) {
        if ((rc = bct_inproc_step(ip, &res, err)))
            break;
        if ((rc = rows_push(r, res.cavity)) != 0) {
            bct_error_set(err, "fit: out of memory");
            break;
        }
        double *o = r->o[r->n - 1];
        for (int a = 0; a < 3; a++) { /* the closed cavity keeps its last centroid */
            if (r->n == 1 || res.cavity->n > 0)
                cen[a] = o[OBS_CX + a];
            o[OBS_CX + a] = cen[a];
        }
        if (res.ended)
            break;
        if (seed_stopped(st, k)) {
            rc = 1;
            break;
        }
    }
    g_mutex_lock(&load_lock);
    bct_inproc_destroy(ip);
    g_mutex_unlock(&load_lock);
    return rc;
}

/* Seed k of the ensemble (run.seed = seed0 + k): the config with the
 * overrides all[0 .. nv-1] and its own seed, run into r. Thread-safe.
 * -1 failed (err set, and st told), 1 stopped (an earlier seed failed). */
static int run_seed(const fit_setup *s, char *const *all, int nv, int k, seed_stop *st, run_rows *r,
                    bct_error *err)
{
    const char **ov = malloc((size_t)(nv + 1) * sizeof *ov);
    char seed[64];
    if (!ov) {
        seed_failed(st, k);
        return bct_error_set(err, "fit: out of memory");
    }
    memcpy(ov, all, (size_t)nv * sizeof *ov);
    snprintf(seed, sizeof seed, "run.seed=%d", k + (s->seed0 > 0 ? s->seed0 : 1));
    ov[nv] = seed;
    g_mutex_lock(&load_lock);
    bct_config *c = bct_config_load(s->config, NULL, ov, nv + 1, err);
    g_mutex_unlock(&load_lock);
    int rc = c ? run_one(c, k, st, r, err) : -1;
    g_mutex_lock(&load_lock);
    bct_config_destroy(c);
    g_mutex_unlock(&load_lock);
    free(ov);
    if (rc < 0)
        seed_failed(st, k);
    return rc;
}

/* Threads for an ensemble of S seeds: s->threads, or OpenMP's default
 * (OMP_NUM_THREADS, else the cores), at most S. */
static int ensemble_threads(const fit_setup *s, int S)
{
    int t = s->threads > 0 ? s->threads : omp_get_max_threads();
    return t < 1 ? 1 : t > S ? S : t;
}

/* Runs seeds 0..S-1 into runs[], on threads (each seed is independent, so
 * the curves do not depend on the thread count: fit_threads); a
 * deterministic family runs seed 0 once and copies it. The first failing
 * seed's error goes to err. */
static int run_seeds(const fit_setup *s, const fit_family *fam, char *const *all, int nv, int S, run_rows *runs,
                     bct_error *err)
{
    int n = fam->deterministic ? 1 : S, rc = 0;
    bct_error *errs = calloc((size_t)n, sizeof *errs);
    int *rcs = calloc((size_t)n, sizeof *rcs);
    if (!errs || !rcs) {
        free(errs), free(rcs);
        return bct_error_set(err, "fit: out of memory");
    }
    int T = ensemble_threads(s, n);
    /* OpenBLAS (Debian's libblas, under CHOLMOD and LAPACK in the FE
     * plugin) starts threads of its own: two seeds each factorising on two
     * BLAS threads oversubscribe two cores (a 20^3 coupled ensemble took
     * 7.0 s on 2 seed threads against 2.1 s on 1; 1.34 s with BLAS on one
     * thread). OpenBLAS reads this when the plugin first loads it; a
     * user's own setting wins. */
    if (T > 1)
        setenv("OPENBLAS_NUM_THREADS", "1", 0);
    seed_stop st = {n};
#pragma omp parallel for schedule(dynamic, 1) num_threads(T)
    for (int k = 0; k < n; k++)
        rcs[k] = run_seed(s, all, nv, k, &st, &runs[k], &errs[k]);
    for (int k = 0; k < n && !rc; k++)
        if (rcs[k] < 0) {
            *err = errs[k];
            rc = -1;
        }
    for (int k = n; k < S && !rc; k++) /* the same curve for every seed: spread 0 */
        if ((rc = copy_rows(&runs[k], &runs[0])))
            bct_error_set(err, "fit: out of memory");
    free(errs), free(rcs);
    return rc;
}


static int accumulate(fit_curve *out, run_rows *runs, int S, const fit_setup *s, bct_error *err)
{
    int n = 0;
    for (int k = 0; k < S; k++)
        n = runs[k].n > n ? runs[k].n : n;
    out->n = n;
    out->mean = calloc((size_t)n, sizeof *out->mean);
    out->sdev = calloc((size_t)n, sizeof *out->sdev);
    out->seed = calloc((size_t)n * S, sizeof *out->seed);
    out->seeds = S;
    if (!out->mean || !out->sdev || !out->seed)
        return bct_error_set(err, "fit: out of memory");
    for (int k = 0; k < S; k++) {
        double scale = runs[k].o[0][OBS_VOLUME] > 0 ? s->v0_cm3 / runs[k].o[0][OBS_VOLUME] : 1;
        double c0[3] = {runs[k].o[0][OBS_CX], runs[k].o[0][OBS_CY], runs[k].o[0][OBS_CZ]};
        for (int t = 0; t < n; t++) {
            const double *o = runs[k].o[t < runs[k].n ? t : runs[k].n - 1];
            for (int q = 0; q < OBS_N; q++) {
                double y = q == OBS_VOLUME ? o[q] * scale : q >= OBS_CX ? o[q] - c0[q - OBS_CX] : o[q];
                out->seed[k * n + t][q] = y;
                out->mean[t][q] += y / S;
                out->sdev[t][q] += y * y / S;
            }
        }
    }
    for (int t = 0; t < n; t++)
        for (int q = 0; q < OBS_N; q++) {
            double v = out->sdev[t][q] - out->mean[t][q] * out->mean[t][q];
            out->sdev[t][q] = v > 0 ? sqrt(v * S / (S > 1 ? S - 1 : 1)) : 0;
        }
    return 0;
}

int fit_model_run(const fit_setup *s, const char *const *extra, int nextra, fit_curve *out, bct_error *err)
{
    memset(out, 0, sizeof *out);
    double t0 = now_s();
    int nv, S = s->seeds > 0 ? s->seeds : 1, rc = 0;
    char **v = fit_model_overrides(s, extra, nextra, &nv, err);
    if (!v)
        return -1;
    char **all = realloc(v, (size_t)(nv + 4) * sizeof *v); /* + mechanics_run_only */
    run_rows *runs = calloc((size_t)S, sizeof *runs);
    if (!all || !runs) {
        fit_strv_free(all ? all : v, nv);
        free(runs);
        return bct_error_set(err, "fit: out of memory");
    }
    const fit_family *fam = s->family ? s->family : fit_family_of(s->config, s->over, s->nover, err);
    nv += mechanics_run_only(s, all + nv);
    rc = !fam || run_seeds(s, fam, all, nv, S, runs, err);
    if (!rc)
        rc = accumulate(out, runs, S, s, err);
    for (int k = 0; k < S; k++)
        free(runs[k].o);
    free(runs);
    fit_strv_free(all, nv);
    out->seconds = now_s() - t0;
    return rc ? -1 : 0;
}

/* Linear interpolation of rows m at fractional step x. The bounds are
 * compared in double before the cast: (int)x of a step past INT_MAX (a day
 * of 1e9 at dt 0.01) is undefined and indexed far outside the curve. */
static double interpolate(double (*m)[OBS_N], int n, int obs, double x)
{
    if (!(x > 0))
        return m[0][obs];
    if (x >= n - 1)
        return m[n - 1][obs];
    int i = (int)x;
    double f = x - i;
    return (1 - f) * m[i][obs] + f * m[i + 1][obs];
}

double fit_curve_at(const fit_curve *c, int obs, double x, int seed)
{
    return interpolate(seed < 0 ? c->mean : c->seed + (size_t)seed * c->n, c->n, obs, x);
}

double fit_curve_sd_at(const fit_curve *c, int obs, double x)
{
    return interpolate(c->sdev, c->n, obs, x);
}
