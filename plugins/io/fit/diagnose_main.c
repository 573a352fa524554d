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
    "a JSON summary and a residual PNG.\n"
    "  --until DAY  fit visits up to DAY only; held out = the later visits\n"
    "               (without it: leave-one-out)\n"
    "  --lattice N  fitting lattice N^3 (default 30; 0 = the config's)\n"
    "  --seeds S    ensemble size, common random numbers (default 4)\n"
    "  --json OUT   default diagnose.json; PNG and extended config beside it\n"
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

int main(int argc, char **argv)
{
    const char *T = "bct-diagnose", *json = "diagnose.json", *png = NULL, *ext = NULL;
    diag_opts o = {.setup = {.lattice = 30, .seeds = 4}, .until = NAN};
    for (int i = 1; i < argc; i++) {
        const char *a, *n;
        int rc = cli_option(T, usage, argc, argv, &i, &a, &n);
        if (rc || (rc = cli_setup_option(T, a, n, &o.setup)) == 2)
            return rc == 1 ? 0 : rc;
        if (rc)
            continue;
        if (!strcmp(a, "--data"))
            o.data = n;
        else if (!strcmp(a, "--json"))
            json = n;
        else if (!strcmp(a, "--png"))
            png = n;
        else if (!strcmp(a, "--extended"))
            ext = n;
        else if (!strcmp(a, "--until")) {
            if (cli_number(n, &o.until))
                return cli_usage_error(T, "--until `%s`: a day", n);
        } else if (!strcmp(a, "--only")) {
            if (!(o.candidates = parse_only(n)))
                return cli_usage_error(T, "--only `%s`: causes from lag,decay,contraction,seroma,strain,"
                                          "radiotherapy,us_bias", n);
        } else
            return cli_usage_error(T, "unknown option %s", a);
    }
    if (!o.setup.config || !o.data)
        return cli_usage_error(T, "--config and --data are required");
    char *png_d = png ? NULL : beside(json, ".png"), *ext_d = ext ? NULL : beside(json, "-extended.ini");
    png = png ? png : png_d, ext = ext ? ext : ext_d;
    bct_error err = {0};
    diag_report rep;
    int rc = diag_run(&o, &rep, &err) || diag_write_config(&rep, rep.selected, ext, &err) ||
             diag_write_png(&rep, png, &err) || diag_write_json(&rep, json, ext, png, &err);
    if (rc) {
        fprintf(stderr, "%s: %s\n", T, err.msg);
    } else {
        diag_print(&rep, stdout);
        printf("json: %s\npng: %s\nextended config: %s (bct run %s)\n", json, png, ext, ext);
    }
    diag_report_free(&rep);
    free(png_d), free(ext_d), free((void *)o.setup.over);
    /* The PNG's text loaded fonts: free cairo's and fontconfig's caches so
     * leak checkers see only our leaks (as bct-plot does). */
    cairo_debug_reset_static_data();
    FcFini();
    return rc ? 1 : 0;
}
