/* fit.h - weighted least squares of the healing model to measured data
 * (issue 8): the baseline (time scale dt_days only) and one candidate
 * mechanism at a time (dt_days + its parameter). The stochastic CA is
 * averaged over an ensemble with common random numbers (model.h).
 *
 * dt_days is profiled out: the model runs in CA steps, so for one ensemble
 * curve the best dt is a cheap 1-D search over the curve (no rerun). The
 * mechanism parameter is searched in model units (steps, mm/step, ...) on a
 * grid refined by golden section (GSL gsl_min), each point one ensemble. */
#ifndef BCT_FIT_FIT_H
#define BCT_FIT_FIT_H

#include <stdio.h>

#include "data.h"
#include "model.h"

enum {
    CAUSE_NONE, CAUSE_LAG, CAUSE_DECAY, CAUSE_CONTRACTION, CAUSE_SEROMA,
    CAUSE_STRAIN, CAUSE_RADIOTHERAPY, CAUSE_US_BIAS, CAUSE_N
};
extern const char *const cause_name[CAUSE_N];
/* The config key of each cause's fitted parameter (physical units); the
 * strain cause's is the family's (fit_cause_key). */
extern const char *const cause_key[CAUSE_N];
/* cause's key for healing family f ("healing.alpha1" or
 * "healing.beta1_mm_per_day" for CAUSE_STRAIN); with strip, without the
 * "healing." section. */
const char *fit_cause_key(const fit_family *f, int cause, int strip);
int cause_index(const char *name);

/* The most config overrides one result's run takes: a cause's (up to
 * three: radiotherapy's factor and window) and a pair's second cause. */
enum { FIT_OVERRIDES = 8 };

typedef struct fit_problem {
    const bct_data *d;
    fit_setup setup;
    int    use[OBS_N];          /* columns fitted */
    unsigned char *train;       /* per visit: 1 = in the fit (visit 0 only with from_surgery:
                                   otherwise it is the initial cavity) */
    size_t first;               /* the first visit that can be fitted: 1, or 0 with from_surgery */
    double t0;                  /* the model's t = 0 in the data's days: the first visit's day,
                                   or 0 (surgery) with from_surgery */
    double t_c_days;            /* contraction onset (fixed, default 14) */
    double rt_start_days, rt_end_days; /* radiotherapy window (fixed, clinical) */
    double r_fit;               /* site radius of the fitting lattice, mm */
    int    has_strain;          /* the config has a mechanics role (a strain field) */
    int    any_method;          /* some visit gives its method (else us_bias: every visit after the first) */
    double dt_ref;              /* the clock: days per step the model runs with (fit_setup.step_days,
                                   its day-valued keys then physical days) and fixed-day events are
                                   placed with; the config's dt_days until a fit sets it */
    int    grid, refine;        /* parameter search: grid points, golden steps */
    int    single_pass;         /* 1: fixed-day events placed with the baseline's dt only (faster; default: until the fitted dt agrees) */
    int    validate_seeds;      /* fresh ensemble the result is re-run on (0 = none; default 4S) */
    /* Measurement noise: sd = kappa[q] x the prior's shape (fit_sigma).
     * kappa is 1 until fit_estimate_noise sets it from the baseline's
     * residuals; the file's sd_ columns are never used (a generator wrote
     * them in every synthetic series). */
    double kappa[OBS_N];
    /* A second mechanism held at model parameter with_x in every run of
     * this problem while `cause` is searched (a pair: diagnose.c's second
     * step). CAUSE_NONE (the default) = none; not us_bias. */
    int    with_cause;
    double with_x;
    int    noise_dof[OBS_N];    /* degrees of freedom behind kappa[q] (0 = the prior) */
    int    noise_pooled[OBS_N]; /* 1: too few values in q's group, the pooled estimate */
    int    sd_ignored;          /* the file gives sd_ columns, which the fit ignores */
} fit_problem;

typedef struct fit_result {
    int    cause;
    int    with_cause;          /* a pair: the mechanism held fixed beside cause (CAUSE_NONE = none) */
    double with_theta, with_theta_model; /* its parameter, physical (cause_key) and model units */
    double dt, dt_se;           /* days per CA step (fitting lattice) */
    double theta, theta_se;     /* the cause's parameter, physical units (cause_key) */
    double theta_model;         /* the same in model units */
    int    weakest;             /* 1: the best parameter is the weakest effect tried:
                                   the end of the search range nearest the cause's
                                   neutral value (within a quarter grid step) */
    double bias;                /* us_bias; with from_surgery the fitted initial volume over
                                   the first visit's (the scale of every volume); 1 otherwise */
    double chi2;
    int    nres, k;             /* residuals fitted, parameters */
    double aic;                 /* chi2 + 2k */
    int    evaluations;         /* ensembles run */
    int    validated;           /* chi2 and curve from the fresh validation seed set */
    int    infeasible;          /* search ensembles whose model run failed (taken as chi^2 = inf:
                                   the parameter is outside what the model can run) */
    char   infeasible_msg[512]; /* the first such run's error; "" = none */
    double clock;               /* the step length (days) its curve ran at (the last pass's) */
    int    clock_free;          /* 1: the baseline's curve in steps did not change with the clock:
                                   the model reads no day-valued key (no clock passes needed) */
    fit_curve curve;            /* the best ensemble (owned) */
    /* Every ensemble the search ran (owned), at model parameter tried_x[k]:
     * the leave-one-out refits the parameter over them without the
     * held-out visit, and the profile of chi^2 is read from them. */
    fit_curve *tried;
    double *tried_x;
    int    ntried;
} fit_result;

/* The profile of chi^2 over a cause's parameter (dt profiled at each point)
 * on the search's ensembles: its 95% interval (Delta chi^2 <= 3.84, one
 * parameter) in physical units, whether the data bound it inside the
 * searched range on each side, and Delta chi^2 at the weakest effect tried
 * (the neutral end): below 3.84 the data cannot exclude "no effect". */
typedef struct fit_profile {
    double lo, hi;              /* physical units (cause_key) */
    int    bounded_lo, bounded_hi;
    double delta_weakest;       /* chi^2(weakest tried) - chi^2(best) */
    int    points;
} fit_profile;

/* Fills the default problem: every present column, every visit but the
 * first trained, search 7 + 8. train is allocated (fit_problem_free). */
int  fit_problem_init(fit_problem *p, const bct_data *d, const fit_setup *s, bct_error *err);
void fit_problem_free(fit_problem *p);
/* Trains on the visits after the first up to day until (NaN: all). -1 with
 * err naming the file when nothing is left to fit: fewer than two visits,
 * none by until, or none with a value the fit uses. */
int  fit_problem_train_until(fit_problem *p, double until, bct_error *err);

/* Sets the clock: p->dt_ref = dt_ref days per step, and the run's step
 * length (p->setup.step_days) to it for a per-step healing family (1 for
 * levelset, whose rates the fitted dt scales). Every day-valued key of the
 * model (domain.seroma_tau_days, TGF's per-day rates, the mechanics' scar
 * days, the mechanisms' days) is then read in physical days. */
void fit_set_clock(fit_problem *p, double dt_ref);

/* Fits cause (CAUSE_NONE = the baseline) given the baseline's result b
 * (NULL for the baseline itself). Caller frees r->curve (fit_result_free). */
int  fit_cause(const fit_problem *p, int cause, const fit_result *b, fit_result *r, bct_error *err);
void fit_result_free(fit_result *r);
/* Re-runs r at its estimate on the validation seed set (p->validate_seeds,
 * common to all causes) and takes chi^2, dt and predictions from it: the
 * search's best of many ensembles is biased low (the winner's curse).
 * fit_cause does this itself unless validate_seeds is 0. */
int  fit_validate(const fit_problem *p, fit_result *r, bct_error *err);

/* 0 when cause cannot be fitted with from_surgery: an ultrasound bias on
 * every volume is the same scale as the unknown initial volume, and a wall
 * speed (mm/day) or a seroma floor (mm^3) needs the cavity's size in mm,
 * which the lattice only has up to that scale. 1 otherwise. */
int fit_cause_fits_from_surgery(const fit_problem *p, int cause);
/* The days from the model's t = 0 (surgery with from_surgery, else the
 * first visit) until r's mean volume is half its initial one: a time
 * scale in days that does not depend on the fitting lattice (dt absorbs
 * the lattice, fit_lattice_scale). NaN when the curve never gets there.
 * Its standard error is r->dt_se / r->dt of it (the curve's shape fixed). */
double fit_half_volume_days(const fit_result *r);
/* With from_surgery, the fitted volume at surgery (day 0), cm^3: the
 * model's initial volume times r's fitted scale; NaN otherwise. */
double fit_initial_volume(const fit_problem *p, const fit_result *r);
/* The model's value for visit i, column q under result r (NaN when the column
 * cannot be predicted: a centroid without the first visit's centroid). */
double fit_predict(const fit_problem *p, const fit_result *r, size_t i, int q);
/* The same from seed k's curve alone (the spread over seeds). */
double fit_predict_seed(const fit_problem *p, const fit_result *r, size_t i, int q, int k);
/* 1 when visit i, column q enters chi^2 and held-out scores (measured, used,
 * and no centroid of a cavity below 5% of its initial volume). */
int fit_counts(const fit_problem *p, size_t i, int q);
/* The measurement uncertainty of visit i, column q: kappa[q] x the prior's
 * shape (volumes 10% + 0.1 cm^3, diameters 1 mm + 5%, centroids 1 mm). */
double fit_sigma(const fit_problem *p, size_t i, int q);
/* Estimates kappa (volume, diameter and centroid groups) from the
 * baseline's residuals b with a degrees-of-freedom correction, then refits
 * b's dt with those weights; twice (the weights move dt). */
void fit_estimate_noise(fit_problem *p, fit_result *b);
/* One line: the noise estimate (kappa, its degrees of freedom) and, when
 * the file gives sd_ columns, that they are ignored. */
void fit_print_noise(const fit_problem *p, FILE *out);
/* -2 log likelihood (without the 2 pi constant) of r's fitted residuals
 * with one noise scale (times the weights' per-column shape and kappa)
 * at its maximum for r itself: every model pays for its own noise
 * estimate (*groups: scales estimated, 1 or 0, counted as parameters). Model comparison uses
 * this, not chi^2 at the baseline's kappa: a baseline that misfits would
 * otherwise inflate the noise every candidate is judged against. */
double fit_nll(const fit_problem *p, const fit_result *r, int *groups);
/* chi^2, dt (and bias) of r refitted at the current weights. */
void fit_rescore(const fit_problem *p, fit_result *r);
/* r refitted on the visits of mask only, its parameter included: the best of
 * r's tried ensembles, each with its dt (and bias) profiled. *out shares r's
 * curves (do not free it). */
void fit_refit_all(const fit_problem *p, const unsigned char *mask, const fit_result *r, fit_result *out);
/* Appends copies of src's tried ensembles to dst's (dst owns them): a
 * pair's leave-one-out then refits over both causes' searches. Its tried_x
 * then mix two causes' units: profile dst before. -1 out of memory. */
int fit_result_add_tried(fit_result *dst, const fit_result *src);
/* The profile of r's parameter (a cause other than the baseline). */
void fit_profile_param(const fit_problem *p, const fit_result *r, fit_profile *pr);
/* What weights a residual: the measurement uncertainty, the model's own
 * scatter (one patient is one realisation: the ensemble's seed spread at
 * that time) and, for diameters, the fitting lattice's resolution (2r)^2/12. */
double fit_sigma_total(const fit_problem *p, const fit_result *r, size_t i, int q);
/* Refits dt (and the bias) on the curve of r with the visits of mask only,
 * keeping the mechanism parameter: for the leave-one-out check. */
void fit_refit_time(const fit_problem *p, const unsigned char *mask, fit_result *r);

/* The model overrides that make r a runnable config in days (mechanism keys,
 * dt_days). *n strings, caller frees with fit_strv_free. */
char **fit_result_overrides(const fit_problem *p, const fit_result *r, int *n);

#endif
