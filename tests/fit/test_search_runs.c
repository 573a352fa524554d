/* test_search_runs.c - what a cause's search costs in model runs (issue 16,
 * "Speed and scale"): no ensemble is run twice, and a failing ensemble
 * stops its later seeds. The model is the reduced CA (diagnose.ini, 20^3,
 * 2 seeds: about 0.1 s an ensemble):
 *   - a lag search on a series with a hidden lag of 8 steps refines its
 *     grid minimum with Brent's method; the bracket's three values are the
 *     grid's (they were run again before: 3 ensembles a search), so every
 *     tried parameter is a different one and the runs made are exactly
 *     seeds x ensembles;
 *   - an ensemble whose first seed fails (a key out of range, refused when
 *     the run is created) on one thread makes one run, not four, and says
 *     why (the key). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

#include "data.h"
#include "fit.h"

int check_failures;

static const double days[] = {0, 7, 14, 21, 28, 42, 56};
enum { NDAYS = 7, SEEDS = 2 };

/* The mean curve of the model with a lag of 8 steps at 0.5 d/step on
 * seeds 51-52 (not the fit's), at days[], into path. */
static int write_truth(const char *path, const fit_setup *s, bct_error *err)
{
    fit_setup t = *s;
    t.seed0 = 51, t.step_days = 0.5;
    const char *extra[1] = {"healing.t_lag_days=4"};
    fit_curve c;
    if (fit_model_run(&t, extra, 1, &c, err))
        return -1;
    FILE *f = fopen(path, "w");
    if (!f) {
        fit_curve_free(&c);
        return bct_error_set(err, "cannot write %s", path);
    }
    fprintf(f, "day,volume_cm3\n");
    for (int i = 0; i < NDAYS; i++)
        fprintf(f, "%g,%.12g\n", days[i], fit_curve_at(&c, OBS_VOLUME, days[i] / 0.5, -1));
    fit_curve_free(&c);
    return fclose(f);
}

/* 1 when no two of the n values are within a relative 1e-9 of each other. */
static int all_distinct(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++)
            if (fabs(x[i] - x[j]) <= 1e-9 * fmax(fabs(x[i]), 1e-300))
                return 0;
    return 1;
}

static void check_search(const char *config, const char *dir)
{
    char path[600];
    snprintf(path, sizeof path, "%s/lag8.csv", dir);
    fit_setup s = {.config = config, .lattice = 20, .seeds = SEEDS, .seed0 = 1, .r0_mm = 20,
                   .v0_cm3 = 4 * M_PI * 8000 / 3 / 1000};
    bct_error err = {0};
    fit_problem p;
    fit_result b, r;
    bct_data *d = NULL;
    if (write_truth(path, &s, &err) || !(d = bct_data_read(path, &err)) || fit_problem_init(&p, d, &s, &err) ||
        fit_problem_train_until(&p, NAN, &err) || (p.validate_seeds = 0, fit_cause(&p, CAUSE_NONE, NULL, &b, &err))) {
        CHECK(0, "the baseline: %s", err.msg);
        bct_data_destroy(d);
        return;
    }
    long runs0 = fit_model_runs();
    if (fit_cause(&p, CAUSE_LAG, &b, &r, &err)) {
        CHECK(0, "the lag search: %s", err.msg);
    } else {
        long runs = fit_model_runs() - runs0;
        printf("lag search: %d ensembles, %ld model runs, %d tried, lag %.2f steps (hidden 8)\n", r.evaluations, runs,
               r.ntried, r.theta_model);
        CHECK(r.ntried > p.grid + 2, "the grid's minimum is refined: %d ensembles tried, want more than %d",
              r.ntried, p.grid + 2);
        CHECK(all_distinct(r.tried_x, r.ntried), "every tried lag is a new one (%d tried)", r.ntried);
        CHECK(runs == (long)SEEDS * r.evaluations, "%ld model runs for %d ensembles of %d seeds", runs,
              r.evaluations, SEEDS);
        CHECK(r.theta_model > 4 && r.theta_model < 12, "lag %.2f steps, want the hidden 8 within 4", r.theta_model);
        fit_result_free(&r);
    }
    fit_result_free(&b);
    fit_problem_free(&p);
    bct_data_destroy(d);
}

static void check_failing(const char *config)
{
    fit_setup s = {.config = config, .lattice = 20, .seeds = 4, .seed0 = 1, .threads = 1, .r0_mm = 20,
                   .v0_cm3 = 4 * M_PI * 8000 / 3 / 1000};
    const char *extra[1] = {"healing.p_edge=7"};
    bct_error err = {0};
    fit_curve c;
    long runs0 = fit_model_runs();
    int rc = fit_model_run(&s, extra, 1, &c, &err);
    long runs = fit_model_runs() - runs0;
    printf("failing ensemble: rc %d, %ld model run(s): %s\n", rc, runs, err.msg);
    CHECK(rc == -1, "p_edge = 7 fails, rc %d", rc);
    CHECK(strstr(err.msg, "p_edge") != NULL, "the error names the key: %s", err.msg);
    CHECK(runs == 1, "seeds 2-4 are not run after seed 1 failed: %ld runs", runs);
    if (rc == 0)
        fit_curve_free(&c);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_fit_search_runs CONFIG WORKDIR\n");
        return 2;
    }
    check_search(argv[1], argv[2]);
    check_failing(argv[1]);
    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    return check_failures ? 1 : 0;
}
