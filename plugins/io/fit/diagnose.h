/* diagnose.h - what the model gets wrong on a measured series, which
 * candidate mechanism explains it, and how much better the extended model
 * predicts what the fit did not see (issue 8, `bct diagnose`).
 *
 * 1. fit the baseline (dt only); residuals and their pattern;
 * 2. fit every candidate (dt + its parameter);
 *    The measurement noise is estimated from the baseline's residuals
 *    (fit_estimate_noise), never read from the file;
 * 3. held-out error: with `until`, the visits after it; otherwise
 *    leave-one-out (every parameter refitted without the left-out visit:
 *    dt profiled on each ensemble the search ran, the mechanism parameter
 *    the best of them);
 * 4. what the data identify: the profile of chi^2 over each cause's
 *    parameter (fit_profile_param);
 * 5. select: the lowest AICc, if it beats the baseline's by more than
 *    `min_delta` (default 4: a margin for the ensemble noise and the fitting
 *    lattice's own model error, measured on null data) AND predicts the
 *    held-out visits better (RMSE of the main column and standardised) AND
 *    its profile excludes the weakest effect tried (Delta chi^2 > 3.84);
 *    otherwise `none`, with the reason (why_none).
 *    Confidence: the Akaike weight of the answer among baseline + candidates;
 * 6. two effects at once (diag_pairs): when the best cause's AICc beats
 *    the baseline's by the margin, it is held at its estimate and every
 *    other mechanism is searched beside it; the best pair is named
 *    ("lag+seroma", the dominant one first) when it earns its extra
 *    parameter by the same rules against the best single cause
 *    (why_not_pair); otherwise step 5's answer stands. */
#ifndef BCT_FIT_DIAGNOSE_H
#define BCT_FIT_DIAGNOSE_H

#include <stdio.h>

#include "fit.h"

typedef struct diag_score {
    fit_result r;
    int    tried;
    double heldout_rmse[OBS_N], heldout_max[OBS_N]; /* data units; NaN = none */
    double heldout_z;           /* RMS of standardised held-out residuals */
    double heldout_rmse_sd;     /* spread of the main column's held-out RMSE over seeds */
    int    n_heldout;
    double aicc, weight;
    fit_profile prof;           /* causes other than the baseline */
    double seconds, cpu_seconds;/* cost: wall and process CPU time of its search and re-run */
    long   runs;                /* cost: model runs (one seed each) of its search and re-run */
    char   failed[1024];        /* a candidate whose model run failed (its error); "" = none */
} diag_score;

typedef struct diag_pattern {
    int    sign_runs, n_resid;  /* runs of equal sign in the main column's residuals */
    double trend_per_day;       /* slope of standardised residuals against time */
    double anisotropy_mm;       /* mean residual of diam_z minus that of diam_x, diam_y */
    double centroid_drift_mm[3];/* data minus model centroid at the last visit */
} diag_pattern;

typedef struct diag_report {
    fit_problem p;
    bct_data *d;
    double until;               /* NaN = leave-one-out */
    int    main_obs;            /* the column the gain is reported in */
    diag_score s[CAUSE_N];      /* [CAUSE_NONE] = the baseline */
    diag_pattern pattern;
    int    selected;            /* CAUSE_*; CAUSE_NONE = none */
    int    weakest;             /* the best AICc's cause when its parameter is the
                                   weakest effect tried and so was not named; else NONE */
    double confidence, delta_ic;
    const char *why_none;       /* why `refused`, best by AICc, was not named (NULL: named, or none better) */
    int    refused;
    double seconds;
    int    strict_loo;          /* diag_opts' */
    fit_model_info model;       /* what was run: coupled FE model or not, mesh, period */
    /* Two effects at once: the best pair fitted (pair.r.with_cause the
     * dominant cause held fixed, pair.r.cause the second one searched);
     * pair.tried = 0: no pair was fitted. */
    diag_score pair;
    int    pairs_tried;         /* pairs fitted (the best is kept in pair) */
    int    pair_named;          /* 1: the answer is the pair (selected = its dominant cause) */
    const char *pair_why_not;   /* why the pair was not named (NULL: named, or none fitted) */
    char   pair_name[32];       /* "lag+seroma" */
} diag_report;

typedef struct diag_opts {
    fit_setup setup;            /* config, overrides, lattice, seeds */
    const char *data;
    double until;               /* NaN = none */
    double min_delta;           /* AICc margin a mechanism must earn (default 4) */
    unsigned candidates;        /* bit c: try cause c (0 = all that apply) */
    int    grid, refine;        /* parameter search (0 = fit.h defaults 7, 8) */
    int    validate_seeds;      /* 0 = 4 x seeds */
    int    single_pass;         /* see fit_problem */
    int    strict_loo;          /* 1: leave-one-out reruns every search without the left-out
                                   visit (noise, dt, the parameter; x visits the cost) */
    int    no_pairs;            /* 1: no second step (two effects at once, diag_pairs) */
} diag_opts;

/* Runs the whole diagnosis. Caller frees with diag_report_free. */
int  diag_run(const diag_opts *o, diag_report *rep, bct_error *err);
void diag_report_free(diag_report *rep);
/* The answer's scores: the pair's when a pair is named, else the selected
 * cause's (the baseline's for none). Points into rep. */
const diag_score *diag_answer(const diag_report *rep);
/* The answer's name: "none", a cause or a pair ("lag+seroma"). Points into
 * rep or static storage. */
const char *diag_answer_name(const diag_report *rep);

/* Outputs: JSON (issue 8's schema), the human-readable table, the residual
 * PNG, the extended config (runnable: `bct run PATH`). */
int  diag_write_json(const diag_report *rep, const char *path, const char *extended, const char *png,
                     bct_error *err);
void diag_print(const diag_report *rep, FILE *out);
int  diag_write_png(const diag_report *rep, const char *path, bct_error *err);
int  diag_write_config(const diag_report *rep, int cause, const char *path, bct_error *err);

#endif
