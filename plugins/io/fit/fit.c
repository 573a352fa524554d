/* fit.c - calibration of the healing model (fit.h): the profiled time scale,
 * the grid + golden-section search of a mechanism's parameter, uncertainties
 * from the curvature of chi^2. */
#include "fit.h"

#include "config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_min.h>
#include <gsl/gsl_roots.h>

const char *const cause_name[CAUSE_N] = {"none", "lag", "decay", "contraction", "seroma",
                                         "strain", "radiotherapy", "us_bias"};
const char *const cause_key[CAUSE_N] = {"", "healing.t_lag_days", "healing.tau_days",
                                        "healing.contraction_mm_per_day", "healing.seroma_mm3",
                                        "healing.alpha1", "healing.rt_factor", "us_bias"};

const char *fit_cause_key(const fit_family *f, int cause, int strip)
{
    const char *k = cause == CAUSE_STRAIN && f ? f->strain_key : cause_key[cause];
    return strip && strchr(k, '.') ? strchr(k, '.') + 1 : k;
}

int cause_index(const char *name)
{
    for (int c = 0; c < CAUSE_N; c++)
        if (!strcmp(name, cause_name[c]))
            return c;
    return -1;
}

void fit_set_clock(fit_problem *p, double dt_ref)
{
    p->dt_ref = dt_ref;
    p->setup.step_days = p->setup.family && p->setup.family->per_step ? dt_ref : 1;
}

/* The fixed-day facts of the config's [healing]: contraction onset and the
 * radiotherapy window (the mechanisms' own keys, read with their defaults). */
static int fixed_days(fit_problem *p, bct_error *err)
{
    bct_config *c = bct_config_load(p->setup.config, NULL, p->setup.over, p->setup.nover, err);
    if (!c)
        return -1;
    bct_params *h = bct_config_params(c, BCT_ROLE_HEALING);
    int rc = h && (bct_params_double(h, "t_c_days", 14, 0, 1e4, &p->t_c_days, err) ||
                   bct_params_double(h, "rt_start_days", 0, 0, 1e4, &p->rt_start_days, err) ||
                   bct_params_double(h, "rt_end_days", 0, 0, 1e4, &p->rt_end_days, err));
    p->has_strain = c->role[BCT_ROLE_MECHANICS].present;
    fit_set_clock(p, c->domain.dt_days > 0 ? c->domain.dt_days : 1); /* the first guess of dt */
    bct_params_destroy(h);
    bct_config_destroy(c);
    return rc ? -1 : 0;
}

int fit_problem_init(fit_problem *p, const bct_data *d, const fit_setup *s, bct_error *err)
{
    memset(p, 0, sizeof *p);
    p->d = d;
    p->setup = *s;
    fit_setup_from_data(&p->setup, d);
    if (!p->setup.family &&
        !(p->setup.family = fit_family_of(s->config, s->over, s->nover, err)))
        return -1;
    for (int q = 0; q < OBS_N; q++)
        p->use[q] = d->has[q] && (q < OBS_CX || !isnan(d->y[0][q]));
    if (s->from_surgery && (!d->has[OBS_VOLUME] || isnan(d->y[0][OBS_VOLUME])))
        return bct_error_set(err, "%s: --from-surgery fits volumes: the file needs volume_cm3, the first "
                             "visit's too", d->file ? d->file : "data");
    for (int q = OBS_VOLUME + 1; s->from_surgery && q < OBS_N; q++)
        if (p->use[q])
            return bct_error_set(err, "%s: --from-surgery fits volumes only (a diameter's or a centroid's "
                                 "scale at surgery is unknown too); the file gives %s", d->file ? d->file : "data",
                                 obs_column[q]);
    p->train = calloc(d->n, 1);
    if (!p->train)
        return bct_error_set(err, "fit: out of memory");
    p->first = s->from_surgery ? 0 : 1;
    p->t0 = s->from_surgery ? 0 : d->day[0];
    for (size_t i = 0; i < d->n; i++) {
        p->train[i] = i >= p->first;
        p->any_method |= d->method[i] != METHOD_NONE;
        for (int q = 0; q < OBS_N; q++)
            p->sd_ignored |= !isnan(d->sd[i][q]);
    }
    for (int q = 0; q < OBS_N; q++)
        p->kappa[q] = 1;
    p->t_c_days = 14;
    p->grid = 7, p->refine = 8;
    p->validate_seeds = 4 * (s->seeds > 0 ? s->seeds : 1);
    if ((p->r_fit = fit_model_site_radius(&p->setup, err)) < 0)
        return -1;
    return fixed_days(p, err);
}

int fit_problem_train_until(fit_problem *p, double until, bct_error *err)
{
    const bct_data *d = p->d;
    size_t ntrain = 0, nvalues = 0;
    if (d->n < 2)
        return bct_error_set(err, "%s: %zu visit: a fit needs at least two (the first sets the initial cavity, "
                             "a later one the time scale dt_days)", d->file ? d->file : "data", d->n);
    if (p->setup.from_surgery && d->n < 3)
        return bct_error_set(err, "%s: %zu visits: --from-surgery fits the initial volume and dt_days, so it "
                             "needs at least three", d->file ? d->file : "data", d->n);
    for (size_t i = p->first; i < d->n; i++) {
        ntrain += p->train[i] = isnan(until) || d->day[i] <= until;
        for (int q = 0; q < OBS_N && p->train[i]; q++)
            nvalues += fit_counts(p, i, q);
    }
    if (ntrain == 0)
        return bct_error_set(err, "%s: no visit after the first (day %g) on or before --until %g to fit",
                             d->file ? d->file : "data", d->day[0], until);
    if (nvalues == 0)
        return bct_error_set(err, "%s: the visits after the first measure nothing the fit uses "
                             "(a volume, a diameter, or a centroid the first visit also gives)",
                             d->file ? d->file : "data");
    return 0;
}

void fit_problem_free(fit_problem *p)
{
    free(p->train);
    p->train = NULL;
}

void fit_result_free(fit_result *r)
{
    fit_curve_free(&r->curve);
    for (int k = 0; k < r->ntried; k++)
        fit_curve_free(&r->tried[k]);
    free(r->tried), free(r->tried_x);
    r->tried = NULL, r->tried_x = NULL, r->ntried = 0;
}

/* Keeps a copy of curve c, tried at model parameter x, in r's list. */
static int keep_tried(fit_result *r, const fit_curve *c, double x)
{
    fit_curve *t = realloc(r->tried, (size_t)(r->ntried + 1) * sizeof *t);
    if (t)
        r->tried = t;
    double *tx = t ? realloc(r->tried_x, (size_t)(r->ntried + 1) * sizeof *tx) : NULL;
    if (tx)
        r->tried_x = tx;
    if (!t || !tx || fit_curve_copy(&r->tried[r->ntried], c))
        return -1;
    r->tried_x[r->ntried++] = x;
    return 0;
}

int fit_result_add_tried(fit_result *dst, const fit_result *src)
{
    for (int k = 0; k < src->ntried; k++)
        if (keep_tried(dst, &src->tried[k], src->tried_x[k]))
            return -1;
    return 0;
}

/* The shape of the measurement uncertainty (how it grows with the value):
 * ultrasound volumes ~10% + 0.1 cm^3, diameters 1 mm + 5%, centroids 1 mm.
 * Only the shape is assumed; its scale kappa is estimated from the data
 * (fit_estimate_noise). The file's sd_ columns are ignored. */
static double prior_sigma(const fit_problem *p, size_t i, int q)
{
    double y = fabs(p->d->y[i][q]);
    if (q == OBS_VOLUME && p->setup.volume_error > 0)
        return p->setup.volume_error * y; /* given: a published error */
    if (q == OBS_VOLUME)
        return 0.1 * y + 0.1;
    return q <= OBS_DZ ? 1.0 + 0.05 * y : 1.0;
}

double fit_sigma(const fit_problem *p, size_t i, int q)
{
    return p->kappa[q] * prior_sigma(p, i, q);
}

int fit_counts(const fit_problem *p, size_t i, int q)
{
    const bct_data *d = p->d;
    if (!p->use[q] || isnan(d->y[i][q]))
        return 0;
    /* the centroid of an almost closed cavity is a random walk of its last
     * sites: not a measurement of where healing goes */
    if (q >= OBS_CX && !isnan(d->y[i][OBS_VOLUME]) && d->y[i][OBS_VOLUME] < 0.05 * p->setup.v0_cm3)
        return 0;
    return 1;
}

/* Which visits the ultrasound bias applies to: method us, or when the file
 * gives no method at all, every visit after the first (the thesis' table).
 * Whether it gives one is p->any_method, found once: scanning every visit
 * here made each chi^2 quadratic in the visits (10^5 rows: hours). */
static int is_us(const fit_problem *p, size_t i)
{
    return p->any_method ? p->d->method[i] == METHOD_US : i > 0;
}

/* Which volumes the fitted scale multiplies: the ultrasound ones (us_bias),
 * or with from_surgery all of them (the unknown initial volume). */
static int scaled(const fit_problem *p, size_t i)
{
    return p->setup.from_surgery || is_us(p, i);
}

static double model_value(const fit_problem *p, const fit_curve *c, double dt, double bias, size_t i, int q,
                          int seed)
{
    const bct_data *d = p->d;
    double x = (d->day[i] - p->t0) / dt, m = fit_curve_at(c, q, x, seed);
    if (q == OBS_VOLUME && scaled(p, i))
        m *= bias;
    /* the diameters start from the first visit's, as the volume does (the
     * lattice's planes make the three axes of one sphere differ by a spacing) */
    if (q >= OBS_DX && q <= OBS_DZ && !isnan(d->y[0][q]) && c->mean[0][q] > 0)
        m *= d->y[0][q] / c->mean[0][q];
    if (q >= OBS_CX)
        m += d->y[0][q];
    return m;
}

/* One realisation's scatter, at least: a cavity surface is rough by about a
 * site, its centroid wanders by half a millimetre (4-8 seeds underestimate
 * it). */
static const double process_floor_mm[OBS_N] = {0, 1, 1, 1, 0.5, 0.5, 0.5};

/* The model's part of a residual's variance: its seed spread (with the
 * floor) and, for diameters, the lattice's resolution (2r)^2/12. */
static double model_var(const fit_problem *p, const fit_curve *c, double dt, size_t i, int q)
{
    double m = fit_curve_sd_at(c, q, (p->d->day[i] - p->t0) / dt);
    m = fmax(m, process_floor_mm[q]);
    double res = q >= OBS_DX && q <= OBS_DZ ? 4 * p->r_fit * p->r_fit / 12 : 0;
    return m * m + res;
}

static double sigma_total(const fit_problem *p, const fit_curve *c, double dt, size_t i, int q)
{
    double s = fit_sigma(p, i, q);
    return sqrt(s * s + model_var(p, c, dt, i, q));
}

double fit_sigma_total(const fit_problem *p, const fit_result *r, size_t i, int q)
{
    return sigma_total(p, &r->curve, r->dt, i, q);
}

int fit_cause_fits_from_surgery(const fit_problem *p, int cause)
{
    return !p->setup.from_surgery ||
           (cause != CAUSE_US_BIAS && cause != CAUSE_CONTRACTION && cause != CAUSE_SEROMA);
}

double fit_half_volume_days(const fit_result *r)
{
    const fit_curve *c = &r->curve;
    double v0 = c->n > 0 ? c->mean[0][OBS_VOLUME] : NAN;
    for (int t = 1; t < c->n; t++) {
        double a = c->mean[t - 1][OBS_VOLUME], b = c->mean[t][OBS_VOLUME];
        if (b <= 0.5 * v0)
            return r->dt * (t - 1 + (a - 0.5 * v0) / (a - b));
    }
    return NAN;
}

double fit_initial_volume(const fit_problem *p, const fit_result *r)
{
    if (!p->setup.from_surgery || r->curve.n < 1)
        return NAN;
    return r->bias * r->curve.mean[0][OBS_VOLUME];
}

double fit_predict(const fit_problem *p, const fit_result *r, size_t i, int q)
{
    return model_value(p, &r->curve, r->dt, r->bias, i, q, -1);
}

double fit_predict_seed(const fit_problem *p, const fit_result *r, size_t i, int q, int k)
{
    return model_value(p, &r->curve, r->dt, r->bias, i, q, k);
}

/* chi^2 of one curve at one dt; with_bias: the best bias in closed form
 * (weighted scale of the ultrasound volumes), returned in *bias. */
static double chi2_at(const fit_problem *p, const unsigned char *mask, const fit_curve *c, double dt,
                      int with_bias, double *bias, int *nres)
{
    const bct_data *d = p->d;
    double b = 1, sum = 0;
    if ((with_bias || p->setup.from_surgery) && p->use[OBS_VOLUME]) {
        double num = 0, den = 0;
        for (size_t i = 0; i < d->n; i++) {
            if (!mask[i] || isnan(d->y[i][OBS_VOLUME]) || !scaled(p, i))
                continue;
            double m = model_value(p, c, dt, 1, i, OBS_VOLUME, -1), w = 1 / pow(sigma_total(p, c, dt, i, OBS_VOLUME), 2);
            num += w * m * d->y[i][OBS_VOLUME], den += w * m * m;
        }
        /* an ultrasound bias in 0.2..5; an initial volume up to 20 times
         * the first visit's (weeks after surgery most of it has healed) */
        double hi = p->setup.from_surgery ? 20 : 5;
        b = den > 0 ? num / den : 1;
        b = b < 0.2 ? 0.2 : b > hi ? hi : b;
    }
    int n = 0;
    for (size_t i = 0; i < d->n; i++)
        for (int q = 0; q < OBS_N; q++) {
            if (!mask[i] || !fit_counts(p, i, q))
                continue;
            double r = (d->y[i][q] - model_value(p, c, dt, b, i, q, -1)) / sigma_total(p, c, dt, i, q);
            sum += r * r, n++;
        }
    if (bias)
        *bias = b;
    if (nres)
        *nres = n;
    return sum;
}

typedef struct time_fn {
    const fit_problem *p;
    const unsigned char *mask;
    const fit_curve *c;
    int with_bias;
} time_fn;

static double time_obj(double logdt, void *ctx)
{
    time_fn *t = ctx;
    return chi2_at(t->p, t->mask, t->c, exp(logdt), t->with_bias, NULL, NULL);
}

/* Brent minimisation of f on [a, b] from the bracket m, with the values
 * there already known (fa, fm, fb); falls back to m when GSL finds no
 * interior minimum. */
static double minimise_1d_from(double (*f)(double, void *), void *ctx, double a, double fa, double m, double fm,
                               double b, double fb, int iters, double *fmin)
{
    *fmin = fm;
    if (!(fm < fa && fm < fb))
        return m;
    gsl_function F = {f, ctx};
    gsl_min_fminimizer *s = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    if (gsl_min_fminimizer_set_with_values(s, &F, m, fm, a, fa, b, fb) == GSL_SUCCESS)
        for (int k = 0; k < iters; k++) {
            if (gsl_min_fminimizer_iterate(s) != GSL_SUCCESS)
                break;
            if (gsl_min_test_interval(gsl_min_fminimizer_x_lower(s), gsl_min_fminimizer_x_upper(s), 1e-4, 0) ==
                GSL_SUCCESS)
                break;
        }
    m = gsl_min_fminimizer_x_minimum(s);
    *fmin = gsl_min_fminimizer_f_minimum(s);
    gsl_set_error_handler(old);
    gsl_min_fminimizer_free(s);
    return m;
}

/* The same, evaluating f at a, m and b first (a cheap f: the dt profile). */
static double minimise_1d(double (*f)(double, void *), void *ctx, double a, double m, double b, int iters,
                          double *fmin)
{
    return minimise_1d_from(f, ctx, a, f(a, ctx), m, f(m, ctx), b, f(b, ctx), iters, fmin);
}

/* The best dt (and bias) for one curve: a log grid over 0.01..50 days per
 * step, refined. Returns chi^2. */
static double profile_time(const fit_problem *p, const unsigned char *mask, const fit_curve *c, int with_bias,
                           double *dt, double *bias, int *nres)
{
    enum { G = 64 };
    time_fn t = {p, mask, c, with_bias};
    double lo = log(0.01), hi = log(50), best = INFINITY;
    int ib = 0;
    for (int g = 0; g < G; g++) {
        double v = time_obj(lo + (hi - lo) * g / (G - 1), &t);
        if (v < best)
            best = v, ib = g;
    }
    double h = (hi - lo) / (G - 1), x = lo + h * ib, fmin;
    if (ib > 0 && ib < G - 1)
        x = minimise_1d(time_obj, &t, x - h, x, x + h, 40, &fmin);
    *dt = exp(x);
    return chi2_at(p, mask, c, *dt, with_bias, bias, nres);
}

void fit_refit_time(const fit_problem *p, const unsigned char *mask, fit_result *r)
{
    r->chi2 = profile_time(p, mask, &r->curve, r->cause == CAUSE_US_BIAS, &r->dt, &r->bias, &r->nres);
}

/* ---- a cause's parameter in model units ---- */

typedef struct search {
    const fit_problem *p;
    int cause;
    double lo, hi;              /* in the search variable */
    int logscale;
    double r0_steps_rate;       /* baseline: mm of radius closed per step */
    double nb;                  /* baseline steps to closure */
    fit_curve best;             /* the best ensemble so far */
    fit_result *keep;           /* every ensemble run goes to keep->tried */
    double best_chi2, best_dt, best_x;
    int evaluations;
    bct_error *err;
    int failed;                 /* out of memory: the search stops */
    int infeasible;             /* ensembles whose model run failed (chi^2 = inf there) */
    char infeasible_msg[512];   /* the first one's error */
} search;

/* The neutral end of a cause's range is its high end (a long tau, an
 * rt_factor near 1); else the low end. */
static int weak_is_hi(int cause)
{
    return cause == CAUSE_DECAY || cause == CAUSE_RADIOTHERAPY;
}

static void search_range(search *s, const fit_result *b)
{
    double nb = s->nb, v0 = s->p->setup.v0_cm3 * 1000, rate = s->p->setup.r0_mm / nb;
    switch (s->cause) {
    case CAUSE_LAG: s->lo = 0.3, s->hi = 0.6 * nb, s->logscale = 0; break;
    case CAUSE_DECAY: s->lo = log(0.1 * nb), s->hi = log(20 * nb), s->logscale = 1; break;
    case CAUSE_CONTRACTION: s->lo = log(0.02 * rate), s->hi = log(2 * rate), s->logscale = 1; break;
    case CAUSE_SEROMA: s->lo = log(0.003 * v0), s->hi = log(0.5 * v0), s->logscale = 1; break;
    case CAUSE_STRAIN:
        s->lo = s->p->setup.family->strain_lo, s->hi = s->p->setup.family->strain_hi, s->logscale = 0;
        break;
    case CAUSE_RADIOTHERAPY: s->lo = 0, s->hi = 0.98, s->logscale = 0; break;
    default: s->lo = s->hi = 0;
    }
    (void)b;
}

/* The [healing] overrides of a cause at model parameter x (model units:
 * steps, mm/step), for a run whose steps are p->setup.step_days long
 * (the clock, fit_set_clock): a model time is x steps of it. The fixed-day
 * events are days at the clock dt_ref: unchanged when the run's steps are
 * the clock (a per-step family), in steps of dt_ref when the run keeps
 * dt_days = 1. */
static int one_cause_overrides(const fit_problem *p, int cause, double x, char buf[][128])
{
    double dr = p->dt_ref > 0 ? p->dt_ref : 1, run = p->setup.step_days > 0 ? p->setup.step_days : 1;
    double ev = run / dr; /* event days -> the run's days */
    switch (cause) {
    case CAUSE_LAG: snprintf(buf[0], 128, "healing.t_lag_days=%.17g", x * run); return 1;
    case CAUSE_DECAY: snprintf(buf[0], 128, "healing.tau_days=%.17g", x * run); return 1;
    case CAUSE_CONTRACTION:
        snprintf(buf[0], 128, "healing.contraction_mm_per_day=%.17g", x / run);
        snprintf(buf[1], 128, "healing.t_c_days=%.17g", p->t_c_days * ev);
        return 2;
    case CAUSE_SEROMA: snprintf(buf[0], 128, "healing.seroma_mm3=%.17g", x); return 1;
    case CAUSE_STRAIN: snprintf(buf[0], 128, "%s=%.17g", p->setup.family->strain_key, x); return 1;
    case CAUSE_RADIOTHERAPY:
        snprintf(buf[0], 128, "healing.rt_factor=%.17g", x);
        snprintf(buf[1], 128, "healing.rt_start_days=%.17g", p->rt_start_days * ev);
        snprintf(buf[2], 128, "healing.rt_end_days=%.17g", p->rt_end_days * ev);
        return 3;
    default: return 0;
    }
}

/* cause's overrides at x followed by those of the cause held fixed beside
 * it (p->with_cause at p->with_x: a pair, diagnose.c), in the same model
 * units: both mean the same steps whatever the clock. buf: FIT_OVERRIDES. */
static int cause_overrides(const fit_problem *p, int cause, double x, char buf[FIT_OVERRIDES][128])
{
    int n = one_cause_overrides(p, cause, x, buf);
    if (p->with_cause != CAUSE_NONE && p->with_cause != cause)
        n += one_cause_overrides(p, p->with_cause, p->with_x, buf + n);
    return n;
}

/* The override strings of buf as the array fit_model_run takes. */
static void override_ptrs(char buf[FIT_OVERRIDES][128], const char *extra[FIT_OVERRIDES])
{
    for (int k = 0; k < FIT_OVERRIDES; k++)
        extra[k] = buf[k];
}

static double search_obj(double x, void *ctx)
{
    search *s = ctx;
    if (s->failed)
        return INFINITY;
    char buf[FIT_OVERRIDES][128];
    const char *extra[FIT_OVERRIDES];
    override_ptrs(buf, extra);
    double mx = s->logscale ? exp(x) : x, dt, bias;
    int n = cause_overrides(s->p, s->cause, mx, buf);
    fit_curve c;
    if (fit_model_run(&s->p->setup, extra, n, &c, s->err)) {
        /* The model itself fails at this parameter (the coupled model's FE
         * Newton under a long lag or a short decay, with the seroma fluid
         * resorbing): infeasible, chi^2 = inf, and the search goes on over
         * the rest of the range; the result says so (fit_result.infeasible). */
        if (!s->infeasible++)
            snprintf(s->infeasible_msg, sizeof s->infeasible_msg, "%.500s", s->err->msg);
        s->err->msg[0] = 0, s->err->code = 0;
        return INFINITY;
    }
    s->evaluations++;
    double v = profile_time(s->p, s->p->train, &c, 0, &dt, &bias, NULL);
    if (s->keep && keep_tried(s->keep, &c, mx)) {
        fit_curve_free(&c);
        bct_error_set(s->err, "fit: out of memory");
        s->failed = 1;
        return INFINITY;
    }
    if (v < s->best_chi2) {
        fit_curve_free(&s->best);
        s->best = c, s->best_chi2 = v, s->best_dt = dt, s->best_x = x;
    } else {
        fit_curve_free(&c);
    }
    return v;
}

/* Physical value of the model parameter mx at dt days per step. */
static double to_physical(int cause, double mx, double dt)
{
    switch (cause) {
    case CAUSE_LAG:
    case CAUSE_DECAY: return mx * dt;
    case CAUSE_CONTRACTION: return mx / dt;
    default: return mx;
    }
}

/* Standard error of the search variable from a parabola through chi^2 at the
 * optimum and +-h (Delta chi^2 = 1), scaled up by chi^2/dof when the fit is
 * worse than the stated uncertainties. */
static double curvature_se(double fm, double fa, double fb, double h, double scale)
{
    double c2 = (fa + fb - 2 * fm) / (h * h);
    return c2 > 0 ? sqrt(2 / c2) * scale : INFINITY;
}

static int search_cause(const fit_problem *p, int cause, const fit_result *b, fit_result *r, bct_error *err)
{
    search s = {.p = p, .cause = cause, .best_chi2 = INFINITY, .err = err, .keep = r};
    s.nb = b->curve.n > 1 ? b->curve.n - 1 : 1;
    search_range(&s, b);
    int G = p->grid > 2 ? p->grid : 3, ib = -1;
    double *f = malloc(sizeof(double) * (size_t)G), h = (s.hi - s.lo) / (G - 1), fmin;
    if (!f)
        return bct_error_set(err, "fit: out of memory");
    /* The grid from the neutral end outwards; past the first point where
     * the model fails the effect is only stronger, so the rest is taken as
     * infeasible unrun (a failing coupled run is the dearest: fail fast). */
    int hi_first = weak_is_hi(cause), stop = 0;
    for (int k = 0; k < G; k++) {
        int g = hi_first ? G - 1 - k : k, before = s.infeasible;
        f[g] = stop ? INFINITY : search_obj(s.lo + h * g, &s);
        stop |= s.infeasible > before;
        if (ib < 0 || f[g] < f[ib] || (f[g] == f[ib] && g < ib)) /* ties: the lower point, as before */
            ib = g;
    }
    double x = s.lo + h * ib;
    if (!s.failed && ib > 0 && ib < G - 1 && isfinite(f[ib]) && isfinite(f[ib - 1]) && isfinite(f[ib + 1]))
        /* the bracket's values are the grid's: each an ensemble already
         * run (re-running them cost 3 ensembles a search, bit-identical) */
        minimise_1d_from(search_obj, &s, x - h, f[ib - 1], x, f[ib], x + h, f[ib + 1], p->refine, &fmin);
    free(f);
    if (!s.failed && !(s.best_chi2 < INFINITY)) /* nowhere feasible: the candidate fails */
        s.failed = 1, bct_error_set(err, "%s", s.infeasible_msg[0] ? s.infeasible_msg : "fit: no feasible point");
    if (s.failed) {
        fit_curve_free(&s.best);
        fit_result_free(r);
        return -1;
    }
    r->curve = s.best;
    r->clock = p->dt_ref;
    r->chi2 = profile_time(p, p->train, &r->curve, 0, &r->dt, &r->bias, &r->nres);
    double mx = s.logscale ? exp(s.best_x) : s.best_x;
    r->theta_model = mx;
    r->theta = to_physical(cause, mx, r->dt);
    r->evaluations = s.evaluations;
    /* uncertainty: two more ensembles at +-h/4 around the optimum */
    double hh = h / 4, xa = s.best_x - hh, xb = s.best_x + hh;
    search s2 = s;
    s2.best = (fit_curve){0}, s2.best_chi2 = INFINITY;
    double fa = xa >= s.lo ? search_obj(xa, &s2) : NAN, fb = xb <= s.hi ? search_obj(xb, &s2) : NAN;
    fit_curve_free(&s2.best);
    r->evaluations += s2.evaluations - s.evaluations;
    r->infeasible = s2.infeasible;
    snprintf(r->infeasible_msg, sizeof r->infeasible_msg, "%s", s2.infeasible ? s2.infeasible_msg : "");
    int dof = r->nres - 2;
    double scale = dof > 0 && r->chi2 / dof > 1 ? sqrt(r->chi2 / dof) : 1;
    double se = !isfinite(fa) || !isfinite(fb) ? INFINITY : curvature_se(r->chi2, fa, fb, hh, scale);
    r->weakest = weak_is_hi(cause) ? xb > s.hi : xa < s.lo;
    /* back to physical units (log-scale variables: relative) */
    r->theta_se = s.logscale ? r->theta * se : to_physical(cause, se, r->dt);
    return 0;
}

static double dt_se(const fit_problem *p, const fit_result *r)
{
    time_fn t = {p, p->train, &r->curve, r->cause == CAUSE_US_BIAS};
    double x = log(r->dt), h = 0.02, fm = time_obj(x, &t), fa = time_obj(x - h, &t), fb = time_obj(x + h, &t);
    int dof = r->nres - r->k;
    double scale = dof > 0 && r->chi2 / dof > 1 ? sqrt(r->chi2 / dof) : 1;
    return r->dt * curvature_se(fm, fa, fb, h, scale);
}

/* The winner's curse: the search kept the best of many noisy ensembles, so
 * its chi^2 is biased low (seed sets alone move the baseline's chi^2 by
 * ~+-4 on six visits). The result is therefore re-run at its estimate on a
 * fresh seed set, the same for every cause (common random numbers), and
 * that ensemble gives chi^2, dt and every prediction. */
static int validate(const fit_problem *p, fit_result *r, bct_error *err)
{
    fit_setup s = p->setup;
    s.seed0 = 100001, s.seeds = p->validate_seeds;
    fit_problem q = *p;
    fit_set_clock(&q, r->dt);
    q.with_cause = r->with_cause, q.with_x = r->with_theta_model; /* a pair's fixed cause */
    s.step_days = q.setup.step_days;
    char buf[FIT_OVERRIDES][128];
    const char *extra[FIT_OVERRIDES];
    override_ptrs(buf, extra);
    int n = r->cause == CAUSE_NONE || r->cause == CAUSE_US_BIAS ? 0 : cause_overrides(&q, r->cause, r->theta_model, buf);
    fit_curve c;
    if (fit_model_run(&s, extra, n, &c, err))
        return -1;
    fit_curve_free(&r->curve);
    r->curve = c;
    r->evaluations++;
    r->clock = q.dt_ref;
    r->chi2 = profile_time(p, p->train, &r->curve, r->cause == CAUSE_US_BIAS, &r->dt, &r->bias, &r->nres);
    if (r->cause == CAUSE_US_BIAS)
        r->theta = r->theta_model = r->bias;
    else
        r->theta = to_physical(r->cause, r->theta_model, r->dt);
    return 0;
}

/* The first guess of dt for placing a fixed-day event (contraction onset,
 * radiotherapy window) in steps: the baseline's curve fitted to the visits
 * before the event only, which the cause leaves alone; the baseline's own
 * dt when no visit precedes the event. The baseline's dt over all visits
 * can be 60% off (a radiotherapy plateau slows it, contraction speeds it),
 * and an event placed that far off fits worse than a rival cause. */
static double pre_event_dt(const fit_problem *p, int cause, const fit_result *b)
{
    const bct_data *d = p->d;
    double start = cause == CAUSE_CONTRACTION ? p->t_c_days : p->rt_start_days, dt, bias;
    unsigned char *mask = calloc(d->n, 1);
    int n = 0, q = p->use[OBS_VOLUME] ? OBS_VOLUME : OBS_DX;
    for (size_t i = p->first; mask && i < d->n; i++)
        n += mask[i] = p->train[i] && d->day[i] - p->t0 <= start && fit_counts(p, i, q);
    /* with from_surgery one visit is matched by the initial volume at any dt */
    int enough = n > (p->setup.from_surgery ? 1 : 0);
    if (enough)
        profile_time(p, mask, &b->curve, 0, &dt, &bias, NULL);
    free(mask);
    return enough ? dt : b->dt;
}

/* The clock's passes: a fit whose model reads its clock (fixed-day events,
 * the day-valued keys of a coupled model) is repeated until the fitted dt
 * agrees with the clock it ran at, within 3%, at most 4 passes in all.
 * The next clock is the geometric mean of the last and its fitted dt (the
 * plain fitted dt made a contraction case alternate 0.72 <-> 0.59). */
static int clock_agrees(double dt_ref, double dt)
{
    return fabs(dt / dt_ref - 1) <= 0.03;
}

static double next_clock(double dt_ref, double dt)
{
    return sqrt(dt_ref * dt);
}

enum { CLOCK_PASSES = 4 };

/* The clock's passes of a result at its parameter (the baseline, us_bias,
 * or a cause at r->theta_model), one ensemble each: run at the clock
 * q->dt_ref, profile dt, move the clock, until they agree. From pass k0
 * (0: run the first one too; 1: r already holds the run at q->dt_ref). A
 * pass whose curve is the last one's bit for bit means that the model reads
 * no clock (the reduced model): the passes stop and r->clock_free says so,
 * so that the causes skip theirs. A cause's pass whose model run fails
 * (the FE at another clock) ends the passes and keeps the last result. */
static int clock_passes(fit_problem *q, int cause, fit_result *r, int k0, bct_error *err)
{
    int wb = cause == CAUSE_US_BIAS, mech = cause != CAUSE_NONE && !wb;
    for (int k = k0; k < CLOCK_PASSES; k++) {
        if (k > 0) {
            if (q->single_pass || clock_agrees(q->dt_ref, r->dt))
                break;
            fit_set_clock(q, next_clock(q->dt_ref, r->dt));
        }
        char buf[FIT_OVERRIDES][128];
        const char *extra[FIT_OVERRIDES];
        override_ptrs(buf, extra);
        int n = mech ? cause_overrides(q, cause, r->theta_model, buf) : 0;
        fit_curve c;
        if (fit_model_run(&q->setup, extra, n, &c, err)) {
            if (!mech || k == 0)
                return -1;
            err->msg[0] = 0, err->code = 0;
            break;
        }
        r->evaluations++;
        r->clock = q->dt_ref;
        int same = k > 0 && c.n == r->curve.n && !memcmp(c.mean, r->curve.mean, (size_t)c.n * sizeof *c.mean);
        fit_curve_free(&r->curve);
        r->curve = c;
        r->chi2 = profile_time(q, q->train, &r->curve, wb, &r->dt, &r->bias, &r->nres);
        if (mech)
            r->theta = to_physical(cause, r->theta_model, r->dt);
        if (same && !mech) {
            r->clock_free = 1;
            break;
        }
    }
    return 0;
}

static int fixed_day_passes(fit_problem *q, int cause, const fit_result *b, fit_result *r, bct_error *err)
{
    for (int k = 1; k < CLOCK_PASSES && !clock_agrees(q->dt_ref, r->dt); k++) {
        fit_result r2;
        memset(&r2, 0, sizeof r2);
        r2.cause = cause, r2.bias = 1, r2.k = r->k; /* a pair's: its fixed cause kept */
        r2.with_cause = r->with_cause, r2.with_theta_model = r->with_theta_model;
        double last = q->dt_ref;
        fit_set_clock(q, next_clock(q->dt_ref, r->dt));
        if (search_cause(q, cause, b, &r2, err)) {
            /* nowhere feasible at the new clock (the coupled FE): the last
             * pass stands, its clock recorded in r->clock; out of memory
             * still stops */
            if (strstr(err->msg, "out of memory")) {
                fit_result_free(r);
                return -1;
            }
            err->msg[0] = 0, err->code = 0;
            fit_set_clock(q, last);
            return 0;
        }
        r2.evaluations += r->evaluations;
        fit_result_free(r);
        *r = r2;
    }
    return 0;
}

/* What follows from the ensemble a result keeps: AIC, the dt and bias
 * uncertainties (the mechanism parameter's came from the search). */
static void finish(const fit_problem *p, fit_result *r)
{
    r->aic = r->chi2 + 2 * r->k;
    r->with_theta = r->with_cause != CAUSE_NONE ? to_physical(r->with_cause, r->with_theta_model, r->dt) : NAN;
    r->dt_se = dt_se(p, r);
    if (r->cause == CAUSE_US_BIAS) {
        /* bias uncertainty: curvature of chi^2 in b at the fitted dt */
        double sum = 0;
        for (size_t i = 0; i < p->d->n; i++)
            if (p->train[i] && is_us(p, i) && p->use[OBS_VOLUME] && !isnan(p->d->y[i][OBS_VOLUME])) {
                double m = model_value(p, &r->curve, r->dt, 1, i, OBS_VOLUME, -1);
                sum += pow(m / sigma_total(p, &r->curve, r->dt, i, OBS_VOLUME), 2);
            }
        r->theta_se = sum > 0 ? 1 / sqrt(sum) : INFINITY;
    }
}

int fit_cause(const fit_problem *p, int cause, const fit_result *b, fit_result *r, bct_error *err)
{
    memset(r, 0, sizeof *r);
    r->cause = cause, r->bias = 1, r->k = (cause == CAUSE_NONE ? 1 : 2) + p->setup.from_surgery;
    if (p->with_cause != CAUSE_NONE) { /* a pair: the fixed cause's parameter counts too */
        if (cause == CAUSE_NONE || cause == CAUSE_US_BIAS || cause == p->with_cause)
            return bct_error_set(err, "fit: a pair is two mechanisms (not %s with %s)", cause_name[cause],
                                 cause_name[p->with_cause]);
        r->with_cause = p->with_cause, r->with_theta_model = p->with_x, r->k++;
    }
    if (!fit_cause_fits_from_surgery(p, cause))
        return bct_error_set(err, "cause %s cannot be fitted with --from-surgery: %s", cause_name[cause],
                             cause == CAUSE_US_BIAS ? "a bias on every volume is the fitted initial volume"
                                                    : "it needs the cavity's size in mm at surgery, unknown");
    fit_problem q = *p;
    if (cause == CAUSE_NONE || cause == CAUSE_US_BIAS) {
        if (b) /* us_bias: at the baseline's clock, whose passes told whether the model reads one */
            fit_set_clock(&q, b->dt), q.single_pass |= b->clock_free;
        if (clock_passes(&q, cause, r, 0, err)) {
            fit_result_free(r);
            return -1;
        }
        r->clock_free |= b && b->clock_free;
        if (keep_tried(r, &r->curve, 0)) {
            fit_result_free(r);
            return bct_error_set(err, "fit: out of memory");
        }
        r->theta = r->theta_model = r->bias;
    } else {
        int fixed = cause == CAUSE_CONTRACTION || cause == CAUSE_RADIOTHERAPY;
        fit_set_clock(&q, fixed ? pre_event_dt(p, cause, b) : b->dt);
        if (search_cause(&q, cause, b, r, err))
            return -1;
        /* Fixed-day events are re-searched at the fitted dt until the two
         * agree (an event placed 60% off fits worse than a rival cause);
         * in a model that reads its clock otherwise (a coupled one's
         * seroma, TGF and scar) the best parameter is re-run at it, one
         * ensemble a pass: re-searching would repeat a search of up to 17
         * ensembles (a coupled lag search is 280 s of CPU at 10 mm, 4
         * seeds), and its fresh-seed re-run is at its own fitted dt anyway. */
        if (fixed && !p->single_pass && fixed_day_passes(&q, cause, b, r, err))
            return -1;
        if (!fixed && !b->clock_free && clock_passes(&q, cause, r, 1, err))
            return -1;
        r->clock_free = b->clock_free;
    }
    if (p->validate_seeds > 0)
        return fit_validate(p, r, err);
    finish(p, r);
    return 0;
}

int fit_validate(const fit_problem *p, fit_result *r, bct_error *err)
{
    if (validate(p, r, err)) {
        fit_result_free(r);
        return -1;
    }
    r->validated = 1;
    finish(p, r);
    return 0;
}

void fit_rescore(const fit_problem *p, fit_result *r)
{
    fit_refit_time(p, p->train, r);
    finish(p, r);
}

/* ---- the noise level, estimated from the baseline's residuals ---- */

/* The residuals of one column group (volume; diameters; centroids) under
 * the baseline b: e^2, the prior shape a^2 and the model's variance m^2. */
typedef struct noise_fn {
    int n;
    double *e2, *a2, *m2;       /* room for every residual (3 per visit per group) */
    double dof;
} noise_fn;

static double noise_obj(double logk, void *ctx)
{
    noise_fn *f = ctx;
    double k2 = exp(2 * logk), sum = 0;
    for (int j = 0; j < f->n; j++)
        sum += f->e2[j] / (k2 * f->a2[j] + f->m2[j]);
    return sum - f->dof;
}

/* with_kappa: the shape times the current kappa (fit_sigma), else the prior's shape. */
static void noise_collect(const fit_problem *p, const fit_result *b, int q0, int q1, int with_kappa, noise_fn *f)
{
    f->n = 0;
    for (size_t i = 0; i < p->d->n; i++)
        for (int q = q0; q <= q1; q++) {
            if (!p->train[i] || !fit_counts(p, i, q))
                continue;
            double e = p->d->y[i][q] - fit_predict(p, b, i, q);
            f->e2[f->n] = e * e;
            f->a2[f->n] = pow(with_kappa ? fit_sigma(p, i, q) : prior_sigma(p, i, q), 2);
            f->m2[f->n++] = model_var(p, &b->curve, b->dt, i, q);
        }
}

/* kappa with sum e^2 / (kappa^2 a^2 + m^2) = dof (a moment estimate: the
 * standardised residuals' mean square equals one per degree of freedom),
 * by GSL's Brent root finder on log kappa in [0.02, 50]; at a bound when
 * the residuals are smaller (larger) than even that scale explains. */
static double noise_solve(noise_fn *f)
{
    double lo = log(0.02), hi = log(50);
    if (noise_obj(lo, f) <= 0)
        return exp(lo);
    if (noise_obj(hi, f) >= 0)
        return exp(hi);
    gsl_function F = {noise_obj, f};
    gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    double x = 0.5 * (lo + hi);
    if (s && gsl_root_fsolver_set(s, &F, lo, hi) == GSL_SUCCESS)
        for (int it = 0; it < 100; it++) {
            if (gsl_root_fsolver_iterate(s) != GSL_SUCCESS)
                break;
            x = gsl_root_fsolver_root(s);
            if (gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s), 1e-6, 0) ==
                GSL_SUCCESS)
                break;
        }
    gsl_set_error_handler(old);
    gsl_root_fsolver_free(s);
    return exp(x);
}

/* One estimate of every group's kappa: a group with at least two degrees
 * of freedom (its share of n - k) gets its own; the others the pooled one;
 * with no degree of freedom at all, the prior (kappa 1). */
static void noise_once(fit_problem *p, const fit_result *b)
{
    static const int g0[3] = {OBS_VOLUME, OBS_DX, OBS_CX}, g1[3] = {OBS_VOLUME, OBS_DZ, OBS_CZ};
    size_t cap = p->d->n * OBS_N + 1;
    double *buf = malloc(3 * cap * sizeof *buf), kg[3] = {1, 1, 1};
    if (!buf)
        return; /* out of memory: the prior stays */
    noise_fn f = {0, buf, buf + cap, buf + 2 * cap, 0}, all = f;
    int own[3] = {0}, dof[3] = {0}, n = 0;
    for (int g = 0; g < 3; g++) {
        noise_collect(p, b, g0[g], g1[g], 0, &f);
        n += f.n;
    }
    for (int g = 0; g < 3; g++) {
        noise_collect(p, b, g0[g], g1[g], 0, &f);
        f.dof = n > 0 ? f.n * (double)(n - b->k) / n : 0;
        if (f.dof >= 2)
            kg[g] = noise_solve(&f), own[g] = 1, dof[g] = (int)lround(f.dof);
    }
    noise_collect(p, b, OBS_VOLUME, OBS_CZ, 0, &all);
    all.dof = n - b->k;
    double pooled = all.dof >= 1 ? noise_solve(&all) : 1;
    for (int g = 0; g < 3; g++)
        for (int q = g0[g]; q <= g1[g]; q++) {
            p->kappa[q] = own[g] ? kg[g] : pooled;
            p->noise_dof[q] = own[g] ? dof[g] : all.dof >= 1 ? (int)all.dof : 0;
            p->noise_pooled[q] = !own[g];
        }
    free(buf);
}

void fit_print_noise(const fit_problem *p, FILE *out)
{
    static const char *const what[3] = {"volume 10% + 0.1 cm^3", "diameters 1 mm + 5%", "centroids 1 mm"};
    static const int q0[3] = {OBS_VOLUME, OBS_DX, OBS_CX};
    fprintf(out, "noise (%s):", p->setup.volume_error > 0 ? "volumes given; any other column estimated"
                                                           : "estimated from the baseline's residuals, prior shape x kappa");
    for (int g = 0, sep = 0; g < 3; g++) {
        int q = q0[g];
        if (!p->use[q])
            continue;
        if (p->noise_dof[q] < 0) {
            fprintf(out, "%s volume %.3g%% (given: --volume-error, a published error)", sep++ ? ";" : "",
                    100 * p->setup.volume_error);
            continue;
        }
        fprintf(out, "%s %s x %.3g", sep++ ? ";" : "", what[g], p->kappa[q]);
        if (p->noise_dof[q] == 0)
            fprintf(out, " (no degree of freedom: the prior, an assumption)");
        else
            fprintf(out, " (%s%d dof)", p->noise_pooled[q] ? "pooled, " : "", p->noise_dof[q]);
    }
    fprintf(out, "\n");
    if (p->sd_ignored)
        fprintf(out, "note: %s gives sd_ columns; the fit ignores them (the noise is estimated from the data)\n",
                p->d->file ? p->d->file : "the data");
}

double fit_nll(const fit_problem *p, const fit_result *r, int *groups)
{
    size_t cap = p->d->n * OBS_N + 1;
    double *buf = malloc(3 * cap * sizeof *buf), nll = 0;
    *groups = 0;
    if (!buf)
        return NAN;
    /* one scale over every column, times the baseline's kappa per group
     * (their relative sizes): a scale per group on 5-15 residuals let a model that fits one
     * group closely (kappa at its floor) buy tens of log-likelihood units */
    noise_fn f = {0, buf, buf + cap, buf + 2 * cap, 0};
    noise_collect(p, r, OBS_VOLUME, OBS_CZ, 1, &f);
    if (f.n > 0) {
        f.dof = f.n; /* maximum likelihood: one per residual */
        double k2 = pow(noise_solve(&f), 2);
        for (int j = 0; j < f.n; j++) {
            double v = k2 * f.a2[j] + f.m2[j];
            nll += log(v) + f.e2[j] / v;
        }
        *groups = 1;
    }
    free(buf);
    return nll;
}

void fit_estimate_noise(fit_problem *p, fit_result *b)
{
    for (int pass = 0; pass < 2; pass++) {
        noise_once(p, b);
        if (p->setup.volume_error > 0) /* given, not estimated */
            p->kappa[OBS_VOLUME] = 1, p->noise_dof[OBS_VOLUME] = -1, p->noise_pooled[OBS_VOLUME] = 0;
        fit_rescore(p, b);
    }
}

/* ---- the leave-one-out refit and the profile, on the tried ensembles ---- */

void fit_refit_all(const fit_problem *p, const unsigned char *mask, const fit_result *r, fit_result *out)
{
    *out = *r;
    if (r->ntried == 0) {
        fit_refit_time(p, mask, out);
        return;
    }
    int us = r->cause == CAUSE_US_BIAS;
    double best = INFINITY;
    for (int k = 0; k < r->ntried; k++) {
        double dt, bias;
        int n;
        double c2 = profile_time(p, mask, &r->tried[k], us, &dt, &bias, &n);
        if (!(c2 < best))
            continue;
        best = c2;
        out->curve = r->tried[k], out->dt = dt, out->bias = bias, out->chi2 = c2, out->nres = n;
        out->theta_model = us ? bias : r->tried_x[k];
        out->theta = us ? bias : to_physical(r->cause, r->tried_x[k], dt);
    }
}

/* us_bias: chi^2 is quadratic in the bias at fixed dt, so the interval is
 * +-1.96 se and "no effect" is the bias 1 with dt refitted. */
static void profile_bias(const fit_problem *p, const fit_result *r, fit_profile *pr)
{
    double dt, bias;
    pr->lo = r->theta - 1.96 * r->theta_se, pr->hi = r->theta + 1.96 * r->theta_se;
    pr->bounded_lo = pr->bounded_hi = isfinite(r->theta_se);
    pr->delta_weakest = profile_time(p, p->train, &r->curve, 0, &dt, &bias, NULL) - r->chi2;
    pr->points = 0;
}

void fit_profile_param(const fit_problem *p, const fit_result *r, fit_profile *pr)
{
    memset(pr, 0, sizeof *pr);
    pr->lo = pr->hi = pr->delta_weakest = NAN;
    if (r->cause == CAUSE_US_BIAS) {
        profile_bias(p, r, pr);
        return;
    }
    int n = r->ntried, kb = -1, kw = -1, weak_hi = weak_is_hi(r->cause);
    double *c2 = malloc(sizeof(double) * (size_t)(n ? n : 1)), *dt = malloc(sizeof(double) * (size_t)(n ? n : 1));
    if (!c2 || !dt || n < 2) {
        free(c2), free(dt);
        return;
    }
    for (int k = 0; k < n; k++) {
        double bias;
        c2[k] = profile_time(p, p->train, &r->tried[k], 0, &dt[k], &bias, NULL);
        if (kb < 0 || c2[k] < c2[kb])
            kb = k;
        if (kw < 0 || (weak_hi ? r->tried_x[k] > r->tried_x[kw] : r->tried_x[k] < r->tried_x[kw]))
            kw = k;
    }
    /* the 95% set: every tried point within 3.84 of the best; bounded on a
     * side when some point beyond it on that side is outside the set */
    double xlo = r->tried_x[kb], xhi = xlo;
    int klo = kb, khi = kb;
    for (int k = 0; k < n; k++)
        if (c2[k] - c2[kb] <= 3.84) {
            if (r->tried_x[k] < xlo)
                xlo = r->tried_x[k], klo = k;
            if (r->tried_x[k] > xhi)
                xhi = r->tried_x[k], khi = k;
        }
    for (int k = 0; k < n; k++)
        if (c2[k] - c2[kb] > 3.84) {
            pr->bounded_lo |= r->tried_x[k] < xlo;
            pr->bounded_hi |= r->tried_x[k] > xhi;
        }
    pr->lo = to_physical(r->cause, xlo, dt[klo]), pr->hi = to_physical(r->cause, xhi, dt[khi]);
    pr->delta_weakest = c2[kw] - c2[kb];
    pr->points = n;
    free(c2), free(dt);
}

char **fit_result_overrides(const fit_problem *p, const fit_result *r, int *n)
{
    char buf[FIT_OVERRIDES][128];
    char **v = calloc(FIT_OVERRIDES + 2, sizeof *v);
    int m = 0;
    if (!v)
        return NULL;
    snprintf(buf[0], 128, "domain.dt_days=%.6g", r->dt);
    v[m++] = strdup(buf[0]);
    if (r->cause != CAUSE_NONE && r->cause != CAUSE_US_BIAS) {
        fit_problem q = *p;
        fit_set_clock(&q, r->dt); /* written in days: the fit's model units at its dt */
        q.setup.step_days = r->dt;
        q.with_cause = r->with_cause, q.with_x = r->with_theta_model; /* a pair: both causes' keys */
        int k = cause_overrides(&q, r->cause, r->theta_model, buf);
        for (int i = 0; i < k; i++)
            v[m++] = strdup(buf[i]);
    }
    *n = m;
    return v;
}
