/* test_from_surgery.c - a series that starts weeks after surgery (a
 * planning CT, issue 16 part 5): with from_surgery the fitter takes day 0
 * as the model's t = 0 and fits the unknown initial volume with dt. The
 * data are a made-up exponential closure V0 exp(-day / (DT TAU)) with V0 =
 * 90 cm^3, seen at days 20, 35, 50 and 70 only: noise-free, the fit must
 * return V0, dt and the half-volume time DT TAU ln 2 to 0.1%; with 8% Gaussian errors (seeded GSL) and the
 * error given (volume_error 0.08), dt within three of its own standard
 * errors and V0 within 25%. Without from_surgery the first visit is the
 * initial cavity (not fitted, t = 0 at day 20); with it, two visits are refused and
 * a diameter column is refused by name. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "check.h"

#include "data.h"
#include "exp_curve.h"
#include "fit.h"

int check_failures;

enum { STEPS = 2000 };
static const double DT = 0.5, TAU = 50, V0 = 90; /* days per step, steps, cm^3 at surgery */
static const double days[] = {20, 35, 50, 70};

static int write_series(const char *path, int n, double noise, const char *extra)
{
    FILE *f = fopen(path, "w");
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!f || !rng)
        return -1;
    gsl_rng_set(rng, 11);
    fprintf(f, "day,volume_cm3%s\n", extra ? ",diam_x_mm" : "");
    for (int i = 0; i < n; i++) {
        double v = V0 * exp(-days[i] / (DT * TAU));
        fprintf(f, "%g,%.12g%s\n", days[i], v * (1 + gsl_ran_gaussian(rng, noise)), extra ? extra : "");
    }
    gsl_rng_free(rng);
    return fclose(f);
}

/* Fits the exponential curve to the series at path; returns 0 and r. */
static int fit_series(const char *path, const char *config, int from_surgery, double error, fit_problem *p,
                      fit_result *r, bct_data **d, bct_error *err)
{
    if (!(*d = bct_data_read(path, err)))
        return -1;
    fit_setup s = {.config = config, .lattice = 30, .seeds = 1, .from_surgery = from_surgery,
                   .volume_error = error};
    if (fit_problem_init(p, *d, &s, err) || fit_problem_train_until(p, NAN, err))
        return -1;
    *r = exp_curve_result(STEPS, TAU);
    fit_rescore(p, r);
    fit_estimate_noise(p, r);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_fit_from_surgery CONFIG WORKDIR\n");
        return 2;
    }
    char path[600];
    bct_error err = {0};
    fit_problem p;
    fit_result r;
    bct_data *d = NULL;

    snprintf(path, sizeof path, "%s/exact.csv", argv[2]);
    CHECK(write_series(path, 4, 0, NULL) == 0, "cannot write %s", path);
    CHECK(fit_series(path, argv[1], 1, 0, &p, &r, &d, &err) == 0, "%s", err.msg);
    double v0 = fit_initial_volume(&p, &r);
    CHECK(fabs(v0 / V0 - 1) < 1e-3 && fabs(r.dt / DT - 1) < 1e-3,
          "noise-free: V0 %.5g cm^3 (want %g), dt %.5g (want %g)", v0, V0, r.dt, DT);
    CHECK(p.train[0] == 1 && p.first == 0 && p.t0 == 0, "the first visit is fitted, t0 = 0");
    double th = fit_half_volume_days(&r), want = DT * TAU * log(2);
    CHECK(fabs(th / want - 1) < 1e-3, "half-volume time %.5g d (want %.5g)", th, want);
    printf("noise-free, from surgery: V0 %.5g cm^3 (true %g), dt %.5g d/step (true %g)\n", v0, V0, r.dt, DT);
    fit_result_free(&r), fit_problem_free(&p), bct_data_destroy(d);

    /* read the old way, the day-20 visit is the initial cavity: no V0 */
    CHECK(fit_series(path, argv[1], 0, 0, &p, &r, &d, &err) == 0, "%s", err.msg);
    CHECK(isnan(fit_initial_volume(&p, &r)) && p.train[0] == 0 && p.first == 1 && p.t0 == 20,
          "from the first visit: train[0] %d, first %zu, t0 %g", p.train[0], p.first, p.t0);
    fit_result_free(&r), fit_problem_free(&p), bct_data_destroy(d);

    snprintf(path, sizeof path, "%s/noisy.csv", argv[2]);
    CHECK(write_series(path, 4, 0.08, NULL) == 0, "cannot write %s", path);
    CHECK(fit_series(path, argv[1], 1, 0.08, &p, &r, &d, &err) == 0, "%s", err.msg);
    v0 = fit_initial_volume(&p, &r);
    CHECK(p.noise_dof[OBS_VOLUME] == -1 && p.kappa[OBS_VOLUME] == 1, "the given error is used as is");
    CHECK(fabs(r.dt - DT) < 3 * r.dt_se && r.dt_se > 0 && r.dt_se < 0.5 * DT,
          "8%% noise: dt %.4g +- %.2g (want %g)", r.dt, r.dt_se, DT);
    CHECK(fabs(v0 / V0 - 1) < 0.25, "8%% noise: V0 %.4g cm^3 (want %g within 25%%)", v0, V0);
    printf("8%% noise, error given: V0 %.4g cm^3, dt %.4g +- %.2g d/step\n", v0, r.dt, r.dt_se);
    fit_result_free(&r), fit_problem_free(&p), bct_data_destroy(d);

    snprintf(path, sizeof path, "%s/two.csv", argv[2]);
    CHECK(write_series(path, 2, 0, NULL) == 0, "cannot write %s", path);
    CHECK(fit_series(path, argv[1], 1, 0, &p, &r, &d, &err) != 0 && strstr(err.msg, "at least three") &&
              strstr(err.msg, "two.csv"), "two visits from surgery: `%s`", err.msg);
    fit_problem_free(&p), bct_data_destroy(d);

    snprintf(path, sizeof path, "%s/diam.csv", argv[2]);
    err.msg[0] = 0;
    CHECK(write_series(path, 4, 0, ",30") == 0, "cannot write %s", path);
    CHECK(fit_series(path, argv[1], 1, 0, &p, &r, &d, &err) != 0 && strstr(err.msg, "diam_x_mm") &&
              strstr(err.msg, "diam.csv"), "a diameter from surgery: `%s`", err.msg);
    fit_problem_free(&p), bct_data_destroy(d);

    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    return check_failures ? 1 : 0;
}
