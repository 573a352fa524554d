/* test_kinetics_fit.c - the fitted physical rate does not depend on the
 * fitting lattice (issue 16): the same series (kinetics_data.csv) fitted on
 * the 30^3 and the 60^3 fitting lattices with kinetics = physical gives the
 * same rate scale s (every rate of the config times s, plugins/io/fit/
 * kinetics.h) within the seed spread; with the old lattice keys the fitted
 * dt differs by far more (the "1.34x" of the issue). Each seed is fitted on
 * its own (dt by golden section on log dt, least squares on the volumes),
 * so the spread is that of one realisation.
 *   test_kinetics_fit PHYSICAL.ini LATTICE.ini DATA.csv */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "data.h"
#include "kinetics.h"
#include "model.h"

int check_failures;

/* Sum of squared volume residuals of seed k's curve at dt days per step. */
static double sse(const fit_curve *c, const bct_data *d, int k, double dt)
{
    double s = 0;
    for (size_t i = 1; i < d->n; i++) {
        double m = fit_curve_at(c, OBS_VOLUME, (d->day[i] - d->day[0]) / dt, k) - d->y[i][OBS_VOLUME];
        s += m * m;
    }
    return s;
}

/* Golden section on log dt in [log 0.05, log 20] days per step. */
static double fit_dt(const fit_curve *c, const bct_data *d, int k)
{
    double a = log(0.05), b = log(20), g = (sqrt(5) - 1) / 2;
    double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = sse(c, d, k, exp(x1)), f2 = sse(c, d, k, exp(x2));
    while (b - a > 1e-7) {
        if (f1 < f2)
            b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = sse(c, d, k, exp(x1));
        else
            a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = sse(c, d, k, exp(x2));
    }
    return exp((a + b) / 2);
}

/* Per-seed fitted "config step / fitted dt" on an N^3 fitting lattice:
 * their mean and sd. For the lattice config the step is 1 (the dt itself
 * inverted), so both read as a rate scale. */
static void scale_on(const char *config, const bct_data *d, int N, int S, double step, double *mean, double *sd)
{
    fit_setup s = {.config = config, .lattice = N, .seeds = S, .max_steps = 400};
    fit_setup_from_data(&s, d);
    fit_curve c;
    bct_error err = {0};
    if (fit_model_run(&s, NULL, 0, &c, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        exit(2);
    }
    double v[64], m = 0, q = 0;
    for (int k = 0; k < S; k++)
        v[k] = step / fit_dt(&c, d, k), m += v[k] / S;
    for (int k = 0; k < S; k++)
        q += (v[k] - m) * (v[k] - m);
    *mean = m, *sd = sqrt(q / (S - 1));
    printf("  %-28s %2d^3 (r = %.3g mm): rate scale %.4f, seed sd %.4f (%d seeds, %.1f s)\n", config, N,
           fit_model_site_radius(&s, &err), m, *sd, S, c.seconds);
    fit_curve_free(&c);
}

int main(int argc, char **argv)
{
    if (argc != 4)
        return fprintf(stderr, "usage: test_kinetics_fit PHYSICAL.ini LATTICE.ini DATA.csv\n"), 2;
    bct_error err = {0};
    bct_data *d = bct_data_read(argv[3], &err);
    if (!d)
        return fprintf(stderr, "%s\n", err.msg), 2;
    int S = getenv("BCT_SANITIZE") && atoi(getenv("BCT_SANITIZE")) ? 3 : 4;
    double step = fit_kinetics_step_days(argv[1], NULL, 0, &err);
    CHECK(step == 0.5, "%s: physical config step %g, expected 0.5", argv[1], step);
    CHECK(fit_kinetics_step_days(argv[2], NULL, 0, &err) == 0, "%s reads as physical", argv[2]);
    double m30, s30, m60, s60, l30, ls30, l60, ls60;
    printf("physical rates (kinetics = physical):\n");
    scale_on(argv[1], d, 30, S, step, &m30, &s30);
    scale_on(argv[1], d, 60, S, step, &m60, &s60);
    printf("old lattice keys (1 / fitted dt):\n");
    scale_on(argv[2], d, 30, S, 1, &l30, &ls30);
    scale_on(argv[2], d, 60, S, 1, &l60, &ls60);
    double spread = hypot(s30, s60);
    printf("physical: 30^3 / 60^3 = %.4f, |difference| %.4f against the seed spread %.4f\n", m30 / m60,
           fabs(m30 - m60), spread);
    printf("lattice keys: dt_30 / dt_60 = %.4f, |difference| %.4f against the seed spread %.4f\n", l60 / l30,
           fabs(l30 - l60), hypot(ls30, ls60));
    CHECK(fabs(m30 - m60) < spread, "physical rate scales differ by %.4f >= the seed spread %.4f",
          fabs(m30 - m60), spread);
    /* the data are the 60^3 model at the default rates: scale 1 */
    CHECK(fabs(m60 - 1) < 0.03, "60^3 rate scale %.4f is not 1 +- 0.03", m60);
    CHECK(fabs(l30 - l60) > 5 * hypot(ls30, ls60), "the lattice keys' dt agree: the test cannot tell");
    bct_data_destroy(d);
    printf(check_failures ? "kinetics fit: FAILED\n" : "kinetics fit: ok\n");
    return check_failures ? 1 : 0;
}
