/* test_noise.c - the fitter estimates the measurement noise from the data
 * and ignores the file's sd_ column (issue 16). 400 visits (0.1 d apart, V
 * from 60 to 12 cm^3) of a made-up exponential closure with Gaussian
 * errors of sd s x (0.1 V + 0.1 cm^3)
 * (the prior's shape, s = 0.4, seeded GSL), and an sd_volume_cm3 column
 * that lies (99 cm^3): kappa must come out s within 3 standard errors
 * (s / sqrt(2 dof)), whatever the column says; fit_nll must count one
 * noise scale and equal sum log(sigma^2) + n at its own maximum. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "check.h"

#include "data.h"
#include "exp_curve.h"
#include "fit.h"

int check_failures;

enum { ROWS = 400, STEPS = 2000 };
static const double DT = 0.5, TAU = 50, S = 0.4; /* days per step, steps, noise scale */

static int write_series(const char *path)
{
    FILE *f = fopen(path, "w");
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!f || !rng)
        return -1;
    gsl_rng_set(rng, 7);
    fprintf(f, "day,volume_cm3,sd_volume_cm3\n60,60,99\n");
    for (int i = 1; i < ROWS; i++) {
        double day = 60 + i * 0.1, v = 60 * exp(-(day - 60) / (DT * TAU));
        fprintf(f, "%.2f,%.12g,99\n", day, v + gsl_ran_gaussian(rng, S * (0.1 * v + 0.1)));
    }
    gsl_rng_free(rng);
    return fclose(f);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_fit_noise CONFIG WORKDIR\n");
        return 2;
    }
    char path[600];
    snprintf(path, sizeof path, "%s/noise.csv", argv[2]);
    CHECK(write_series(path) == 0, "cannot write %s", path);
    bct_error err = {0};
    bct_data *d = bct_data_read(path, &err);
    CHECK(d != NULL, "%s", err.msg);
    if (!d)
        return 1;
    fit_setup s = {.config = argv[1], .lattice = 30, .seeds = 1};
    fit_problem p;
    CHECK(fit_problem_init(&p, d, &s, &err) == 0, "fit_problem_init: %s", err.msg);
    CHECK(p.sd_ignored == 1 && p.kappa[OBS_VOLUME] == 1, "sd_ignored %d, kappa before %g", p.sd_ignored,
          p.kappa[OBS_VOLUME]);
    /* the model's curve, made here, without seed spread */
    fit_result r = exp_curve_result(STEPS, TAU);
    fit_rescore(&p, &r);
    fit_estimate_noise(&p, &r);
    double k = p.kappa[OBS_VOLUME], se = S / sqrt(2.0 * (ROWS - 2));
    CHECK(fabs(k - S) < 3 * se && p.noise_dof[OBS_VOLUME] == ROWS - 2 && !p.noise_pooled[OBS_VOLUME],
          "kappa %.4g on %d dof (want %g +- %.3g on %d)", k, p.noise_dof[OBS_VOLUME], S, 3 * se, ROWS - 2);
    CHECK(fabs(r.dt / DT - 1) < 0.01, "dt %.5g (want %g)", r.dt, DT);
    /* fit_nll at its own ML scale: sum e^2 / sigma^2 = n, so nll = sum log sigma^2 + n */
    int g = 0;
    double nll = fit_nll(&p, &r, &g), km = 0, sl = 0, se2 = 0;
    for (size_t i = 1; i < d->n; i++) {
        double a = 0.1 * fabs(d->y[i][OBS_VOLUME]) + 0.1, e = d->y[i][OBS_VOLUME] - fit_predict(&p, &r, i, OBS_VOLUME);
        se2 += e * e / (a * a), sl += log(a * a);
    }
    km = sqrt(se2 / (ROWS - 1)); /* the ML scale in closed form (no model variance) */
    double want = sl + (ROWS - 1) * log(km * km) + (ROWS - 1);
    CHECK(g == 1 && fabs(nll - want) < 1e-3 * fabs(want), "fit_nll %.6g with %d group(s) (want %.6g, 1)", nll, g,
          want);
    printf("kappa %.4g (want %g +- %.3g, sd_ column 99 cm^3 ignored), dt %.5g, -2 log L %.6g\n", k, S, se, r.dt,
           nll);
    fit_result_free(&r);
    fit_problem_free(&p);
    bct_data_destroy(d);
    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    return check_failures ? 1 : 0;
}
