/* fit_main.c - bct-fit: calibrates the healing model to a measured series
 * (fit.h): dt_days always, plus one mechanism's parameter if asked. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fit.h"
#include "kinetics.h"

static const char *usage =
    "usage: bct fit --config C --data D [--cause NAME] [--until DAY] [--set section.key=value ...]\n"
    "               [--lattice N] [--seeds S] [--first-seed K] [--mech-voxel-mm MM] [--curve OUT.csv]\n"
    "               [--from-surgery] [--volume-error F]\n"
    "Weighted least squares of the model (config C, rescaled to the first visit's\n"
    "cavity on an N^3 fitting lattice, averaged over S seeds with common random\n"
    "numbers) to the data: dt_days, and with --cause the mechanism's parameter\n"
    "(lag decay contraction seroma strain radiotherapy us_bias). Prints the\n"
    "estimates with standard errors, the residuals and the fitted curve. The weights'\n"
    "noise scale is estimated from the baseline's residuals (sd_ columns ignored).\n"
    "  --until DAY   fit the visits up to DAY only (the thesis: --until 13)\n"
    CLI_SURGERY_HELP
    "  --mech-voxel-mm MM  FE mechanics mesh of a coupled config (default 10; 0 = the config's)\n"
    "  --curve OUT   the fitted curve (day, model mean, seed sd) as CSV; for a\n"
    "                figure: bct run the config with the printed --set values, then\n"
    "                bct plot RECORD --data D\n"
    "  -c is --config, -d --data, -s --set; --opt=value works too; --version\n"
    "example:\n"
    "  bct fit --config examples/diagnose.ini --data examples/thesis_table_4_1.csv --until 13\n";

static int write_curve(const fit_problem *p, const fit_result *r, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "# fitted curve (bct fit, cause %s, dt_days %.6g)\nday", cause_name[r->cause], r->dt);
    for (int q = 0; q < OBS_N; q++)
        if (p->use[q])
            fprintf(f, ",%s,sd_%s", obs_column[q], obs_column[q]);
    fprintf(f, "\n");
    for (int t = 0; t < r->curve.n; t++) {
        fprintf(f, "%.6g", p->t0 + t * r->dt);
        for (int q = 0; q < OBS_N; q++) {
            /* from surgery every volume scales with the fitted initial one */
            double s = q == OBS_VOLUME && p->setup.from_surgery ? r->bias : 1;
            if (p->use[q])
                fprintf(f, ",%.6g,%.4g", s * r->curve.mean[t][q] + (q >= OBS_CX ? p->d->y[0][q] : 0),
                        s * r->curve.sdev[t][q]);
        }
        fprintf(f, "\n");
    }
    return fclose(f);
}

static void report(const fit_problem *p, const fit_result *r)
{
    const bct_data *d = p->d;
    printf("cause %s: dt_days = %.5g +- %.2g", cause_name[r->cause], r->dt, r->dt_se);
    if (r->cause != CAUSE_NONE)
        printf(", %s = %.5g +- %.2g", fit_cause_key(p->setup.family, r->cause, 0), r->theta, r->theta_se);
    if (p->setup.from_surgery)
        printf("\ninitial volume (at surgery, fitted) V0 = %.4g cm^3", fit_initial_volume(p, r));
    printf("\nchi2 = %.4g over %d residuals (%d parameters), %d ensembles of %d seeds, fitting lattice r = %.4g mm\n",
           r->chi2, r->nres, r->k, r->evaluations, r->curve.seeds, p->r_fit);
    bct_error err = {0}; /* the config was read before: no error expected */
    if (fit_kinetics_report(stdout, p->setup.config, p->setup.over, p->setup.nover, r->dt, r->dt_se, &err))
        fprintf(stderr, "bct fit: %s\n", err.msg);
    printf("%6s %-14s %10s %10s %8s %s\n", "day", "column", "measured", "model", "z", "");
    for (size_t i = 0; i < d->n; i++)
        for (int q = 0; q < OBS_N; q++) {
            if (!p->use[q] || isnan(d->y[i][q]))
                continue;
            double m = fit_predict(p, r, i, q);
            printf("%6g %-14s %10.4g %10.4g %+8.2f %s\n", d->day[i], obs_column[q], d->y[i][q], m,
                   (d->y[i][q] - m) / fit_sigma_total(p, r, i, q),
                   i < p->first ? "(initial cavity)" : p->train[i] ? "fitted" : "predicted");
        }
}

/* What bct fit reads besides the setup (the user_data of its callbacks). */
typedef struct fit_args {
    int cause;
    double until;
} fit_args;

static gboolean fit_option(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    fit_args *f = data;
    if (!strcmp(name, "--cause") && (f->cause = cause_index(value)) < 0)
        return bct_cli_bad_value(error, "unknown cause `%s`", value);
    if (!strcmp(name, "--until") && cli_number(value, &f->until))
        return bct_cli_bad_value(error, "--until `%s`: a day", value);
    return TRUE;
}

int main(int argc, char **argv)
{
    const char *T = "bct-fit", *data = NULL, *curve = NULL;
    fit_setup s = {.lattice = 30, .seeds = 4};
    fit_args f = {.cause = CAUSE_NONE, .until = NAN};
    char **sets = NULL, **ops;
    GOptionEntry entries[CLI_SETUP_NOPTS + 5] = {
        {"data", 'd', 0, G_OPTION_ARG_FILENAME, &data, NULL, NULL},
        {"curve", 0, 0, G_OPTION_ARG_FILENAME, &curve, NULL, NULL},
        {"cause", 0, 0, G_OPTION_ARG_CALLBACK, fit_option, NULL, NULL},
        {"until", 0, 0, G_OPTION_ARG_CALLBACK, fit_option, NULL, NULL},
    };
    cli_setup_entries(&s, &sets, entries + 4);
    bct_cli cli = {.name = T, .usage_text = usage, .entries = entries, .data = &f};
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (cli_setup_finish(&cli, &s, sets))
        return BCT_CLI_USAGE;
    if (!s.config || !data)
        return bct_cli_error(&cli, "--config and --data are required");
    int cause = f.cause;
    double until = f.until;
    bct_error err = {0};
    bct_data *d = bct_data_read(data, &err);
    fit_problem p = {0};
    fit_result b = {0}, r = {0};
    rc = !d || fit_problem_init(&p, d, &s, &err) || fit_problem_train_until(&p, until, &err);
    rc = rc || fit_cause(&p, CAUSE_NONE, NULL, &b, &err);
    if (!rc) {
        fit_estimate_noise(&p, &b);
        fit_print_noise(&p, stdout);
    }
    rc = rc || (cause != CAUSE_NONE && fit_cause(&p, cause, &b, &r, &err));
    if (!rc) {
        const fit_result *best = cause != CAUSE_NONE ? &r : &b;
        report(&p, best);
        if (curve && write_curve(&p, best, curve))
            rc = bct_error_set(&err, "%s: cannot write", curve);
        else if (curve)
            printf("curve: %s\n", curve);
    }
    if (rc)
        fprintf(stderr, "%s: %s\n", T, err.msg);
    fit_result_free(&b), fit_result_free(&r);
    fit_problem_free(&p);
    bct_data_destroy(d);
    return rc ? 1 : 0;
}
