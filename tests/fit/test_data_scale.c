/* test_data_scale.c - 10^5 visits are read and fitted in linear time. Every
 * chi^2 asked each visit whether the file gives a method by scanning all
 * visits (is_us in plugins/io/fit/fit.c), so one dt profile (~100 chi^2) of
 * 10^5 rows was ~10^12 steps: hours. The test asserts what the fit finds and
 * prints the times; ctest's TIMEOUT (60 s) is what catches quadratic time,
 * with a margin of ~100 over the linear code. bench/ holds no timing gate. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"

#include "data.h"
#include "exp_curve.h"
#include "fit.h"

int check_failures;

enum { ROWS = 100000, STEPS = 4000 };
static const double DT = 0.5, TAU = 50; /* days per step, steps */

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ROWS visits 0.01 d apart of V = 60 exp(-day / (DT TAU)), one per line. */
static int write_series(const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "# %d visits of an exponential closure\nday,volume_cm3\n", ROWS);
    for (int i = 0; i < ROWS; i++)
        fprintf(f, "%.2f,%.12g\n", i * 0.01, 60 * exp(-i * 0.01 / (DT * TAU)));
    return fclose(f);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_fit_data_scale CONFIG WORKDIR\n");
        return 2;
    }
    char path[600];
    snprintf(path, sizeof path, "%s/scale.csv", argv[2]);
    CHECK(write_series(path) == 0, "cannot write %s", path);
    bct_error err = {0};
    double t0 = now_s();
    bct_data *d = bct_data_read(path, &err);
    double t_read = now_s() - t0;
    CHECK(d && d->n == ROWS && d->day[ROWS - 1] == 999.99 && d->src_line[ROWS - 1] == ROWS + 2,
          "read %zu visits (want %d): %s", d ? d->n : 0, ROWS, d ? "" : err.msg);
    if (!d)
        return 1;
    fit_setup s = {.config = argv[1], .lattice = 30, .seeds = 1};
    fit_problem p;
    CHECK(fit_problem_init(&p, d, &s, &err) == 0, "fit_problem_init: %s", err.msg);
    /* the model's curve, made here: the same exponential per step */
    fit_result r = exp_curve_result(STEPS, TAU);
    t0 = now_s();
    fit_refit_time(&p, p.train, &r);
    double t_fit = now_s() - t0;
    CHECK(fabs(r.dt / DT - 1) < 1e-3 && r.nres == ROWS - 1, "dt = %.6g days per step over %d residuals "
          "(want %g over %d)", r.dt, r.nres, DT, ROWS - 1);
    printf("%d visits: read in %.3f s, dt profiled in %.3f s (dt %.6g, chi2 %.3g)\n", ROWS, t_read, t_fit, r.dt,
           r.chi2);
    fit_result_free(&r);
    fit_problem_free(&p);
    bct_data_destroy(d);
    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    return check_failures ? 1 : 0;
}
