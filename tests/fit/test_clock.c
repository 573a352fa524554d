/* test_clock.c - the fit's clock (issue 16, part 2): a model that reads
 * day-valued keys is run at the fitted step length, so those keys mean
 * physical days. The model is the reduced CA (diagnose.ini, 20^3, 2 seeds:
 * 0.2 s) with a seroma floor resorbed in days (domain.seroma_fill = 1,
 * seroma_tau_days = 20): its curve in steps depends on the step length.
 * The "measured" series is that model's own mean curve at TRUE_DT = 0.4
 * days per step (run as bct synth runs it, the fit's seeds, noise-free,
 * with its closure day), and the fit starts from the config's 0.5:
 *   - with the seroma the floor governs the curve in days (dt itself is
 *     then not identified), so the fitted model must reproduce the series
 *     (chi^2 < 1) and its closure day within 5%. The old fitter ran
 *     dt_days = 1 whatever dt it fitted, the seroma resorbing in steps:
 *     chi^2 55.9, closure on day 74 against 97, and its curve did not
 *     move with the clock (clock_free);
 *   - without the seroma the model reads no clock: the second pass gives
 *     the same curve bit for bit, clock_free is 1 and dt is TRUE_DT;
 *   - the extended config's lag is written in days (x steps x dt). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

#include "data.h"
#include "fit.h"

int check_failures;

static const double TRUE_DT = 0.4; /* days per step of the series */
static double truth_closure;       /* its closure day */
static const double days[] = {0, 7, 14, 21, 28, 42, 56, 70};
enum { NDAYS = 8 };

/* The series of the model (setup s at TRUE_DT) at days[], into path. */
static int write_truth(const char *path, const fit_setup *s, bct_error *err)
{
    fit_curve c;
    char dt[64];
    const char *extra[1] = {dt};
    snprintf(dt, sizeof dt, "domain.dt_days=%g", TRUE_DT); /* as bct synth runs its generator */
    if (fit_model_run(s, extra, 1, &c, err))
        return -1;
    truth_closure = (c.n - 1) * TRUE_DT;
    FILE *f = fopen(path, "w");
    if (!f)
        return bct_error_set(err, "cannot write %s", path);
    fprintf(f, "day,volume_cm3\n");
    for (int i = 0; i < NDAYS; i++)
        fprintf(f, "%g,%.12g\n", days[i], fit_curve_at(&c, OBS_VOLUME, days[i] / TRUE_DT, -1));
    if (truth_closure > days[NDAYS - 1])
        fprintf(f, "%g,%.12g\n", truth_closure, 0.0); /* closed */
    fprintf(stderr, "truth: %d steps to closure at %g d/step (%g days)\n", c.n, TRUE_DT, c.n * TRUE_DT);
    fit_curve_free(&c);
    return fclose(f);
}

/* The baseline fitted to the truth of the config with overrides over. */
static int baseline(const char *config, const char *dir, const char *name, const char *const *over, int nover,
                    fit_result *b, fit_problem *p, bct_data **d, bct_error *err)
{
    char path[600];
    snprintf(path, sizeof path, "%s/%s.csv", dir, name);
    fit_setup s = {.config = config, .over = over, .nover = nover, .lattice = 20, .seeds = 2, .seed0 = 1,
                   .r0_mm = 20, .v0_cm3 = 4 * M_PI * 8000 / 3 / 1000};
    if (write_truth(path, &s, err) || !(*d = bct_data_read(path, err)) || fit_problem_init(p, *d, &s, err) ||
        fit_problem_train_until(p, NAN, err))
        return -1;
    p->validate_seeds = 0;
    CHECK(fabs(p->dt_ref - 0.5) < 1e-12, "%s: the first clock is the config's dt_days 0.5, got %g", name, p->dt_ref);
    if (fit_cause(p, CAUSE_NONE, NULL, b, err))
        return -1;
    fprintf(stderr, "%s: dt %.4f (true %g), chi2 %.3g, %d ensembles, clock_free %d\n", name, b->dt, TRUE_DT,
            b->chi2, b->evaluations, b->clock_free);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_fit_clock CONFIG WORKDIR\n");
        return 2;
    }
    bct_error err = {0};
    fit_problem p;
    fit_result b;
    bct_data *d = NULL;

    const char *seroma[] = {"domain.seroma_fill=1", "domain.seroma_tau_days=20"};
    if (baseline(argv[1], argv[2], "seroma", seroma, 2, &b, &p, &d, &err)) {
        fprintf(stderr, "FAIL seroma: %s\n", err.msg);
        return 1;
    }
    /* the floor binds: the curve in days is the seroma's, dt is not identified */
    double closure = (b.curve.n - 1) * b.dt;
    fprintf(stderr, "seroma: the fitted model closes on day %.1f (truth %.1f)\n", closure, truth_closure);
    CHECK(b.chi2 < 1, "seroma: chi2 %.3g of a noise-free series of the model itself, want < 1", b.chi2);
    CHECK(fabs(closure / truth_closure - 1) < 0.05, "seroma: closure on day %.1f, want %.1f within 5%%", closure,
          truth_closure);
    CHECK(fabs(p.setup.step_days - 0.5) < 1e-12, "the problem's own clock stays the config's, got %g",
          p.setup.step_days);
    CHECK(!b.clock_free, "seroma: the model reads its clock, but clock_free = 1");
    CHECK(fabs(b.dt / b.clock - 1) <= 0.03, "seroma: the curve ran at %g d/step, the fitted dt is %g: not within 3%%",
          b.clock, b.dt);
    CHECK(b.evaluations >= 1 && b.evaluations <= 4, "seroma: %d passes, want 1-4", b.evaluations);
    fit_result_free(&b);
    fit_problem_free(&p);
    bct_data_destroy(d);

    if (baseline(argv[1], argv[2], "plain", NULL, 0, &b, &p, &d, &err)) {
        fprintf(stderr, "FAIL plain: %s\n", err.msg);
        return 1;
    }
    CHECK(b.clock_free, "plain: the reduced CA reads no clock, but clock_free = 0");
    CHECK(b.evaluations == 2, "plain: %d passes, want 2 (the second one's curve is the first's)", b.evaluations);
    CHECK(fabs(b.dt / TRUE_DT - 1) < 0.01, "plain: dt %.4f d/step, want %g within 1%%", b.dt, TRUE_DT);

    /* the extended config: a lag of 5 steps at the fitted dt, in days */
    b.cause = CAUSE_LAG, b.theta_model = 5, b.dt = 0.8;
    int n = 0;
    char **v = fit_result_overrides(&p, &b, &n);
    CHECK(v && n == 2 && !strcmp(v[1], "healing.t_lag_days=4"), "lag overrides: %s", v && n > 1 ? v[1] : "(none)");
    fit_strv_free(v, n);
    b.cause = CAUSE_NONE;
    fit_result_free(&b);
    fit_problem_free(&p);
    bct_data_destroy(d);
    return check_failures ? 1 : 0;
}
