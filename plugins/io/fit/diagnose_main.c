/* diagnose_main.c - bct-diagnose: names the mechanism a measured series says
 * the model lacks, and measures the gain (diagnose.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cairo.h>
#include <fontconfig/fontconfig.h>

#include "cli.h"
#include "cohort.h"
#include "cohort_par.h"
#include "diagnose.h"

static const char *usage =
    "usage: bct diagnose --config C --data D [--json OUT] [--until DAY] [--set section.key=value ...]\n"
    "                    [--lattice N] [--seeds S] [--png P] [--extended X.ini] [--only cause,...]\n"
    "                    [--strict-loo] [--no-pairs] [--from-surgery] [--volume-error F]\n"
    "       bct diagnose --config C --cohort DIR [--out OUTDIR] [--ranks N] [the options above]\n"
    "Fits the baseline (dt_days), shows its residuals and their pattern, fits every\n"
    "candidate mechanism (lag decay contraction seroma strain radiotherapy us_bias),\n"
    "selects by held-out prediction and AICc (or `none`), writes the extended config,\n"
    "a JSON summary and a residual PNG. The measurement noise is estimated from the\n"
    "baseline's residuals (the file's sd_ columns are ignored); leave-one-out refits\n"
    "every parameter; the profile of each cause's parameter says what the data identify.\n"
    "  --until DAY  fit visits up to DAY only; held out = the later visits\n"
    "               (without it: leave-one-out)\n"
    "  --strict-loo leave-one-out reruns every search without the left-out visit\n"
    "               (noise, dt, the parameter: x visits the cost); default: the\n"
    "               parameter refitted over the search's own ensembles\n"
    "  --no-pairs   no second step: by default, when two causes each improve the\n"
    "               fit, the best is held and the other searched beside it, and\n"
    "               the pair (\"lag+seroma\") is named if it earns its parameter\n"
    "  --lattice N  fitting lattice N^3 (default 30; 0 = the config's)\n"
    "  --seeds S    ensemble size, common random numbers (default 4)\n"
    CLI_SURGERY_HELP
    "  --mech-voxel-mm MM  FE mechanics mesh of a coupled config (default 10; 0 = the config's)\n"
    "  --json OUT   default diagnose.json; PNG and extended config beside it\n"
    "  --grid G --refine R --validate-seeds V  the search's size (default 7, 8, 4 x seeds)\n"
    "cohort (issue 16): one diagnosis per series (*.csv, *.h5, *.hdf5) in DIR, each\n"
    "with its own OUTDIR/<name>.json, .png, -extended.ini, and OUTDIR/cohort.json,\n"
    "cohort.tsv (every patient's verdict or error), timing.tsv (rank, seconds).\n"
    "Exit code 0, 3 when some series failed (named; the others' results are\n"
    "written), 1 on a cohort error, 2 on a usage error.\n"
    "  --out OUTDIR default cohort-diagnosis\n"
    "  --ranks N    N MPI ranks on this machine (Open MPI, in a private network\n"
    "               namespace with loopback only: bct-mpi-local); on a cluster run\n"
    "               bct-diagnose-mpi with the same options under mpirun or srun\n"
    "  -c is --config, -d --data, -o --json, -s --set; --opt=value works too; --version\n"
    "example:\n"
    "  bct diagnose --config examples/diagnose.ini --data examples/thesis_table_4_1.csv \\\n"
    "               --until 13 --json out/thesis.json\n"
    "  bct diagnose --config examples/diagnose.ini --cohort patients/ --out out/cohort --ranks 2\n";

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

/* The search-size options: a positive count. */
static int cli_count(const char *s, int *v)
{
    double x;
    if (cli_number(s, &x) || x < 1 || x > 1000 || x != (int)x)
        return -1;
    *v = (int)x;
    return 0;
}

/* --ranks N: main's, not a diagnosis option (the callbacks' data is diag_opts). */
static int ranks = 1;

static gboolean diagnose_option(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    diag_opts *o = data;
    if (!strcmp(name, "--grid") && (cli_count(value, &o->grid) || o->grid < 3))
        return bct_cli_bad_value(error, "--grid `%s`: a count from 3", value);
    if (!strcmp(name, "--refine") && cli_count(value, &o->refine))
        return bct_cli_bad_value(error, "--refine `%s`: a count from 1", value);
    if (!strcmp(name, "--validate-seeds") && cli_count(value, &o->validate_seeds))
        return bct_cli_bad_value(error, "--validate-seeds `%s`: a count from 1", value);
    if (!strcmp(name, "--ranks") && cli_count(value, &ranks))
        return bct_cli_bad_value(error, "--ranks `%s`: a count from 1", value);
    if (!strcmp(name, "--until") && cli_number(value, &o->until))
        return bct_cli_bad_value(error, "--until `%s`: a day", value);
    if (!strcmp(name, "--only") && !(o->candidates = parse_only(value)))
        return bct_cli_bad_value(error, "--only `%s`: causes from lag,decay,contraction,seroma,strain,"
                                        "radiotherapy,us_bias", value);
    return TRUE;
}

/* --ranks N: this command again as bct-diagnose-mpi on N local ranks,
 * launched by bct-mpi-local (a private network namespace with loopback
 * only, shared-memory transports) from this binary's directory. Returns
 * only on failure. */
static int exec_ranks(const char *T, int argc, char **argv)
{
    char self[1024], n[16];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    if (len <= 0)
        return fprintf(stderr, "%s: --ranks: cannot find my own directory\n", T), 1;
    self[len] = 0;
    *strrchr(self, '/') = 0;
    char *launcher = g_strdup_printf("%s/bct-mpi-local", self), *mpi = g_strdup_printf("%s/bct-diagnose-mpi", self);
    if (access(mpi, X_OK))
        return fprintf(stderr, "%s: --ranks %d: no %s (bct was built without MPI: install "
                               "libopenmpi-dev openmpi-bin and rebuild)\n", T, ranks, mpi), 1;
    char **args = calloc((size_t)argc + 4, sizeof *args);
    int k = 0;
    snprintf(n, sizeof n, "%d", ranks);
    args[k++] = launcher, args[k++] = n, args[k++] = mpi;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--ranks")) {
            i++;
            continue;
        }
        if (strncmp(argv[i], "--ranks=", 8))
            args[k++] = argv[i];
    }
    fflush(NULL);
    execv(launcher, args);
    fprintf(stderr, "%s: --ranks: cannot run %s\n", T, launcher);
    free(args), g_free(launcher), g_free(mpi);
    return 1;
}

static int diagnose_main(int argc, char **argv, int rank, int size)
{
    const char *T = cohort_par_is_mpi() ? "bct-diagnose-mpi" : "bct-diagnose", *json = "diagnose.json";
    const char *png = NULL, *ext = NULL, *cohort = NULL, *out = "cohort-diagnosis";
    diag_opts o = {.setup = {.lattice = 30, .seeds = 4}, .until = NAN};
    char **sets = NULL, **ops;
    GOptionEntry entries[CLI_SETUP_NOPTS + 15] = {
        {"data", 'd', 0, G_OPTION_ARG_FILENAME, &o.data, NULL, NULL},
        {"json", 'o', 0, G_OPTION_ARG_FILENAME, &json, NULL, NULL},
        {"png", 0, 0, G_OPTION_ARG_FILENAME, &png, NULL, NULL},
        {"extended", 0, 0, G_OPTION_ARG_FILENAME, &ext, NULL, NULL},
        {"until", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
        {"only", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
        {"strict-loo", 0, 0, G_OPTION_ARG_NONE, &o.strict_loo, NULL, NULL},
        {"no-pairs", 0, 0, G_OPTION_ARG_NONE, &o.no_pairs, NULL, NULL},
        {"cohort", 0, 0, G_OPTION_ARG_FILENAME, &cohort, NULL, NULL},
        {"out", 0, 0, G_OPTION_ARG_FILENAME, &out, NULL, NULL},
        {"ranks", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
        {"grid", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
        {"refine", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
        {"validate-seeds", 0, 0, G_OPTION_ARG_CALLBACK, diagnose_option, NULL, NULL},
    };
    cli_setup_entries(&o.setup, &sets, entries + 14);
    bct_cli cli = {.name = T, .usage_text = usage, .entries = entries, .data = &o};
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (cli_setup_finish(&cli, &o.setup, sets))
        return BCT_CLI_USAGE;
    if (cohort) {
        if (!o.setup.config || o.data)
            return bct_cli_error(&cli, "--cohort needs --config and no --data (the series are DIR's)");
        if (ranks > 1 && cohort_par_is_mpi())
            return bct_cli_error(&cli, "--ranks is for bct-diagnose; under mpirun or srun the ranks are theirs");
        if (ranks > 1)
            return exec_ranks(T, argc, argv);
        cohort_opts co = {.diag = o, .dir = cohort, .out = out};
        rc = cohort_run(&co, rank, size);
        cairo_debug_reset_static_data();
        FcFini();
        return rc;
    }
    if (cohort_par_is_mpi())
        return bct_cli_error(&cli, "bct-diagnose-mpi diagnoses a --cohort; one series is bct diagnose's");
    if (!o.setup.config || !o.data)
        return bct_cli_error(&cli, "--config and --data (or --cohort) are required");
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

int main(int argc, char **argv)
{
    int rank = 0, size = 1;
    if (cohort_par_init(&argc, &argv, &rank, &size))
        return 1;
    /* Rank 0 prints the help and the cohort's table; N copies of them help nobody. */
    if (rank > 0 && !freopen("/dev/null", "w", stdout))
        return 1;
    int rc = diagnose_main(argc, argv, rank, size);
    cohort_par_finish();
    return rc;
}
