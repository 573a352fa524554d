/* synth_main.c - bct-synth: writes a synthetic measured series with a hidden
 * effect (synth.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fit.h"
#include "synth.h"

static const char *usage =
    "usage: bct synth --config C --effect NAME [--set section.key=value ...] --days LIST\n"
    "                 [--noise K=V ...] [--seed S] [--v0-cm3 V] [--lattice N]\n"
    "                 [--columns volume,diam,centroid] --out D.csv|D.h5\n"
    "Runs the model of config C with one mechanism switched on and writes what a\n"
    "clinic would measure on the given days (the first day is the operation: saline\n"
    "volume; later visits: ultrasound). Nothing in the file names the effect.\n"
    "  --effect    none lag decay contraction seroma strain radiotherapy us_bias\n"
    "              (default strengths: t_lag_days=7, tau_days=20,\n"
    "              contraction_mm_per_day=0.5 from t_c_days of C (14), seroma 12%% of V0,\n"
    "              alpha1=0.1, rt_factor=0.2 in C's window, us_bias=0.7; --set overrides)\n"
    "  --noise     volume=REL (relative sd, default 0.05), diam=MM (1), centroid=MM (0.5)\n"
    "  --v0-cm3    initial cavity volume (default 60, the thesis' patient)\n"
    "  --lattice   N^3 sites (default: the config's)\n"
    "  --seed      model and noise seed (default 1)\n"
    "  -c is --config, -o --out, -s --set; --opt=value works too; --version\n"
    "example:\n"
    "  bct synth --config examples/diagnose.ini --effect lag --set healing.t_lag_days=6 \\\n"
    "            --days 0,7,14,28,42,56 --noise volume=0.05 --seed 3 --out patient.csv\n";

static int parse_noise(synth_opts *o, const char *kv)
{
    double v;
    const char *eq = strchr(kv, '=');
    if (!eq || cli_number(eq + 1, &v) || v < 0)
        return -1;
    if (!strncmp(kv, "volume=", 7))
        o->noise_volume = v;
    else if (!strncmp(kv, "diam=", 5))
        o->noise_diam_mm = v;
    else if (!strncmp(kv, "centroid=", 9))
        o->noise_centroid_mm = v;
    else
        return -1;
    return 0;
}

static int parse_columns(const char *s)
{
    int c = 0;
    if (strstr(s, "volume"))
        c |= 1 << OBS_VOLUME;
    if (strstr(s, "diam"))
        c |= 1 << OBS_DX | 1 << OBS_DY | 1 << OBS_DZ;
    if (strstr(s, "centroid"))
        c |= 1 << OBS_CX | 1 << OBS_CY | 1 << OBS_CZ;
    return c;
}

/* What bct synth's callbacks fill: the options and the days. */
typedef struct synth_args {
    synth_opts o;
    double *days;               /* malloc'd, freed by main */
} synth_args;

/* One option of bct synth with a value to check. */
static gboolean synth_option(const gchar *a, const gchar *n, gpointer data, GError **error)
{
    synth_opts *o = &((synth_args *)data)->o;
    double **days = &((synth_args *)data)->days;
    double v;
    if (!strcmp(a, "--effect")) {
        if ((o->effect = cause_index(n)) < 0)
            return bct_cli_bad_value(error, "unknown effect `%s`", n);
    } else if (!strcmp(a, "--days")) {
        free(*days);
        *days = NULL;
        if ((o->ndays = cli_doubles(n, days)) < 1)
            return bct_cli_bad_value(error, "--days `%s`: a comma-separated list of numbers", n);
    } else if (!strcmp(a, "--noise")) {
        if (parse_noise(o, n))
            return bct_cli_bad_value(error, "--noise `%s`: volume=REL, diam=MM or centroid=MM", n);
    } else if (!strcmp(a, "--seed")) {
        if (cli_number(n, &v) || v < 1 || v > 2e9)
            return bct_cli_bad_value(error, "--seed `%s`: a positive integer", n);
        o->seed = (long)v;
    } else if (!strcmp(a, "--v0-cm3")) {
        if (cli_number(n, &o->v0_cm3) || o->v0_cm3 <= 0)
            return bct_cli_bad_value(error, "--v0-cm3 `%s`: a volume > 0", n);
    } else if (!strcmp(a, "--lattice")) {
        if (cli_number(n, &v) || v < 8 || v > 1000)
            return bct_cli_bad_value(error, "--lattice `%s`: 8..1000", n);
        o->lattice = (int)v;
    } else if (!strcmp(a, "--columns")) {
        if (!(o->columns = parse_columns(n)))
            return bct_cli_bad_value(error, "--columns `%s`: volume, diam, centroid", n);
    }
    return TRUE;
}

/* Reads and checks bct synth's arguments into sa, *out and *set: -1 to go
 * on, else the exit code (message printed). sa->days is malloc'd either way. */
static int parse_args(int argc, char **argv, synth_args *sa, const char **out, char ***set)
{
    const GOptionEntry entries[] = {
        {"config", 'c', 0, G_OPTION_ARG_FILENAME, &sa->o.config, NULL, NULL},
        {"out", 'o', 0, G_OPTION_ARG_FILENAME, out, NULL, NULL},
        {"set", 's', 0, G_OPTION_ARG_FILENAME_ARRAY, set, NULL, NULL},
        {"effect", 0, 0, G_OPTION_ARG_CALLBACK, synth_option, NULL, NULL},
        {"days", 0, 0, G_OPTION_ARG_CALLBACK, synth_option, NULL, NULL},
        {"noise", 0, 0, G_OPTION_ARG_CALLBACK, synth_option, NULL, NULL},
        {"seed", 0, 0, G_OPTION_ARG_CALLBACK, synth_option, NULL, NULL},
        {"v0-cm3", 0, 0, G_OPTION_ARG_CALLBACK, synth_option, NULL, NULL},
        {"lattice", 0, 0, G_OPTION_ARG_CALLBACK, synth_option, NULL, NULL},
        {"columns", 0, 0, G_OPTION_ARG_CALLBACK, synth_option, NULL, NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    bct_cli cli = {.name = "bct-synth", .usage_text = usage, .entries = entries, .data = sa};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    const synth_opts *o = &sa->o;
    const double *days = sa->days;
    if (!o->config || o->effect < 0 || !days || !*out)
        return bct_cli_error(&cli, "--config, --effect, --days and --out are required");
    for (int i = 1; i < o->ndays; i++)
        if (!(days[i] > days[i - 1]))
            return bct_cli_error(&cli, "--days must increase");
    /* the readers' bound: a series synth writes must read back */
    if (!(days[0] >= 0) || days[o->ndays - 1] > BCT_DATA_MAX_DAY)
        return bct_cli_error(&cli, "--days: from 0 to %d", BCT_DATA_MAX_DAY);
    return -1;
}

int main(int argc, char **argv)
{
    const char *T = "bct-synth", *out = NULL;
    synth_args sa = {.o = {.effect = -1, .v0_cm3 = 60, .noise_volume = 0.05, .noise_diam_mm = 1,
                           .noise_centroid_mm = 0.5, .columns = 0x7f, .seed = 1}};
    char **set = NULL;
    int rc = parse_args(argc, argv, &sa, &out, &set);
    if (rc >= 0) {
        free(sa.days);
        return rc;
    }
    synth_opts o = sa.o;
    o.days = sa.days, o.set = (const char *const *)set, o.nset = set ? (int)g_strv_length(set) : 0;
    bct_error err = {0};
    bct_data *d = synth_make(&o, &err);
    size_t len = strlen(out);
    int h5 = len > 3 && !strcmp(out + len - 3, ".h5");
    rc = !d || (h5 ? bct_data_write_h5(d, out, &err)
                : bct_data_write_csv(d, out, "synthetic cavity series (bct synth)", &err));
    if (rc)
        fprintf(stderr, "%s: %s\n", T, err.msg);
    else
        printf("%s: %zu visits -> %s\n", T, d->n, out);
    bct_data_destroy(d);
    free(sa.days);
    return rc ? 1 : 0;
}
