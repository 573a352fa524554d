/* diagnose_main.c - bct-diagnose: names the mechanism a measured series says
 * the model lacks, and measures the gain (diagnose.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cairo.h>
#include <fontconfig/fontconfig.h>

#include "cli.h"
#include "diagnose.h"

static const char *usage =
    "usage: bct diagnose --config C --data D [--json OUT] [--until DAY] [--set section.key=value ...]\n"
    "                    [--lattice N] [--seeds S] [--png P] [--extended X.ini] [--only cause,...]\n"
    "Fits the baseline (dt_days), shows its residuals and their pattern, fits every\n"
    "candidate mechanism (lag decay contraction seroma strain radiotherapy us_bias),\n"
    "selects by held-out prediction and AICc (or `none`), writes the extended config,\n"
    "a JSON summary and a residual PNG. The measurement noise is estimated from the\n"
    "baseline's residuals (the file's sd_ columns are ignored); leave-one-out refits\n"
    "every parameter; the profile of each cause's parameter says what the data identify.\n"
    "  --until DAY  fit visits up to DAY only; held out = the later visits\n"
    "               (without it: leave-one-out)\n"
    "  --lattice N  fitting lattice N^3 (default 30; 0 = the config's)\n"
    "  --seeds S    ensemble size, common random numbers (default 4)\n"
    "  --mech-voxel-mm MM  FE mechanics mesh of a coupled config (default 10; 0 = the config's)\n"
    "  --json OUT   default diagnose.json; PNG and extended config beside it\n"
    "  -c is --config, -d --data, -o --json, -s --set; --opt=value works too; --version\n"
    "example:\n"
    "  bct diagnose --config examples/diagnose.ini --data examples/thesis_table_4_1.csv \\\n"
    "               --until 13 --json out/thesis.json\n";

/* PATH with its .json suffix replaced by suffix. Caller frees. */
static char *beside(const char *json, const char *suffix)
{
    size_t n = strlen(json);
    if (n > 5 && !strcmp(json + n - 5, ".json"))
        n -= 5;
    char *p = malloc(n + strlen(suffix) + 1);
    if (p)
        memcpy(p, json, n), strcpy(p + n, suffix);
    return p;
}

static unsigned parse_only(const char *s)
{
    unsigned m = 0;
    char *c = strdup(s), *save = NULL;
    for (char *t = strtok_r(c, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        int k = cause_index(t);
        if (k <= 0) {
            free(c);
            return 0;
        }
        m |= 1u << k;
    }
    free(c);
    return m;
}

static gboolean diagnose_option(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    diag_opts *o = data;
    if (!strcmp(name, "--until") && cli_number(value, &o->until))
        return bct_cli_bad_value(error, "--until `%s`: a day", value);
    if (!strcmp(name, "--only") && !(o->candidates = parse_only(value)))
        return bct_cli_bad_value(error, "--only `%s`: causes from lag,decay,contraction,seroma,strain,"
                                        "radiotherapy,us_bias", value);
    return TRUE;
}

int main(int argc, char **argv)
{
    const char *T = "bct-diagnose", *json = "diagnose.json", *png = NULL, *ext = NULL;
    diag_opts o = {.setup = {.lattice = 30, .seeds = 4}, .until = NAN};
    char **sets = NULL, **ops;
    GOptionEntry entries[CLI_SETUP_NOPTS + 7] = {
        {"data", 'd', 0, G_OPTION_ARG_FILENAME, &o.data, NULL, NULL},
        {"json", 'o', 0, G_OPTION_ARG_FILENAME, &json, NULL, NULL},
        {"png", 0, 0, G_OPTION_ARG_FILENAME, &png, NULL, NULL},
        {"extended", 0, 0, G_OPTION_ARG_FILENAME, &ext, NULL, NULL},
        {"until", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
        {"only", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
    };
    cli_setup_entries(&o.setup, &sets, entries + 6);
    bct_cli cli = {.name = T, .usage_text = usage, .entries = entries, .data = &o};
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (cli_setup_finish(&cli, &o.setup, sets))
        return BCT_CLI_USAGE;
    if (!o.setup.config || !o.data)
        return bct_cli_error(&cli, "--config and --data are required");
    char *png_d = png ? NULL : beside(json, ".png"), *ext_d = ext ? NULL : beside(json, "-extended.ini");
    png = png ? png : png_d, ext = ext ? ext : ext_d;
    bct_error err = {0};
    diag_report rep;
    rc = diag_run(&o, &rep, &err) || diag_write_config(&rep, rep.selected, ext, &err) ||
             diag_write_png(&rep, png, &err) || diag_write_json(&rep, json, ext, png, &err);
    if (rc) {
        fprintf(stderr, "%s: %s\n", T, err.msg);
    } else {
        diag_print(&rep, stdout);
        printf("json: %s\npng: %s\nextended config: %s (bct run %s)\n", json, png, ext, ext);
    }
    diag_report_free(&rep);
    free(png_d), free(ext_d);
    /* The PNG's text loaded fonts: free cairo's and fontconfig's caches so
     * leak checkers see only our leaks (as bct-plot does). */
    cairo_debug_reset_static_data();
    FcFini();
    return rc ? 1 : 0;
}
