/* test_hidden.c - hide an effect in data, diagnose blind, find it (issue 8).
 * For every mechanism and for `none`: bct synth's model (the full 60^3
 * lattice of examples/diagnose.ini) with the effect switched on, sampled on
 * six clinic days with measurement noise, written to a file whose name and
 * content carry nothing of the effect; then the diagnosis on the 30^3
 * fitting lattice must select the hidden cause (`none` on null data), fit
 * its parameter near the truth and predict the held-out visits better.
 *
 *   test_fit_hidden CONFIG TMPDIR quick
 *   test_fit_hidden CONFIG TMPDIR confusion LEVEL...
 *   test_fit_hidden CONFIG TMPDIR case EFFECT SEED LEVEL
 *   test_fit_hidden CONFIG TMPDIR cross GENERATOR_CONFIG EFFECT...
 * quick (ctest fit_hidden): none, lag, seroma, us_bias once (seed 11, low
 * noise), strict; confusion and cross are run by bench/fit_confusion.sh,
 * not by ctest (13 min of CI's CPU). confusion: every effect at each LEVEL, two seeds each (low:
 * 21, 22, strict: hidden == named, parameter near truth, gain; moderate:
 * 23, 24, strict but for decay <-> radiotherapy; clinic: 21, 22, reported,
 * only a gain is required), prints the
 * confusion table (plugins/io/fit/README.md); case: one case with the
 * diagnosis' full report; cross: each EFFECT once (seed 11, low noise,
 * strict), the data made by GENERATOR_CONFIG's healing model and diagnosed
 * with CONFIG's: a generator outside the fitted model's family (the
 * level-set model against the CA; BCT_VERBOSE=1 prints the reports).
 * BCT_SANITIZE=1: quick with none and lag only, validation on 4 seeds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diag_testsize.h"
#include "synth.h"

static int fails;

/* The truth of each default effect (synth_default_effect) in the units
 * diagnose reports, and how near the estimate must come (relative). */
static double truth(int e, double v0_cm3)
{
    static const double t[CAUSE_N] = {0, 7, 20, 0.5, 0, 0.1, 0.2, 0.7};
    return e == CAUSE_SEROMA ? 0.12 * v0_cm3 * 1000 : t[e];
}
static const double tolerance[CAUSE_N] = {0, 0.3, 0.5, 0.7, 0.35, 1.0, 0.5, 0.15};

/* Measurement noise (volume relative, diameters and centroid in mm) and
 * the seeds a level gets. At low noise the data decide and the test is
 * strict. At moderate noise too, except that decay and radiotherapy
 * (rates x exp(-t/20 d), rates x 0.2 from day 21) may be named for each
 * other: on six visits they fit within 2-4 AICc of each other (README), so
 * there the other of the pair with a gain is accepted. At clinic noise two
 * causes can explain a series alike, so it is reported, and only the null
 * verdict and a real gain of whatever is named are required. */
typedef struct noise { const char *name; double vol, diam, cen; int strict, pair_ok, seed0, seeds; } noise;
enum { N_LEVELS = 3 };
static const noise levels[N_LEVELS] = {{"low", 0.03, 0.5, 0.3, 1, 0, 21, 2},
                                       {"moderate", 0.05, 1.0, 0.6, 1, 1, 23, 2},
                                       {"clinic", 0.08, 1.5, 1.0, 0, 0, 21, 2}};

static int alike(int a, int b)
{
    return (a == CAUSE_DECAY && b == CAUSE_RADIOTHERAPY) || (a == CAUSE_RADIOTHERAPY && b == CAUSE_DECAY);
}

static const noise *level(const char *name)
{
    for (int i = 0; i < N_LEVELS; i++)
        if (!strcmp(name, levels[i].name))
            return &levels[i];
    return NULL;
}

static int verbose;
static int cross_family;        /* cross: data from another model family */

/* Data from gen (the generator's config), diagnosed with config. */
static int run_case(const char *config, const char *gen, const char *tmp, int effect, long seed, const noise *nz,
                    int small, int *selected)
{
    static const double days[] = {0, 7, 14, 28, 42, 56};
    synth_opts so = {.config = gen, .effect = effect, .days = days, .ndays = 6, .v0_cm3 = 60,
                     .noise_volume = nz->vol, .noise_diam_mm = nz->diam, .noise_centroid_mm = nz->cen,
                     .columns = 0x7f, .seed = seed};
    bct_error err = {0};
    char path[1024];
    snprintf(path, sizeof path, "%s/patient.csv", tmp);
    bct_data *d = synth_make(&so, &err);
    if (!d || bct_data_write_csv(d, path, "cavity series", &err)) {
        fprintf(stderr, "synth %s: %s\n", cause_name[effect], err.msg);
        bct_data_destroy(d);
        return -1;
    }
    bct_data_destroy(d);
    /* test-sized search; the validation ensemble has the tool's default
     * size (16 seeds) */
    diag_report rep;
    if (diag_testsize_run(config, path, small ? 4 : 16, verbose, &rep)) {
        diag_report_free(&rep);
        return -1;
    }
    int sel = *selected = rep.selected, q = rep.main_obs;
    const diag_score *s = &rep.s[sel], *b = &rep.s[CAUSE_NONE];
    double th = s->r.theta, tr = truth(effect, 60);
    int ok_sel = sel == effect, ok_par = effect == CAUSE_NONE || fabs(th - tr) <= tolerance[effect] * tr;
    int ok_gain = effect == CAUSE_NONE || s->heldout_rmse[q] < b->heldout_rmse[q];
    int strict = effect == CAUSE_NONE || nz->strict, pair = nz->pair_ok && alike(effect, sel);
    if (!strict || pair)
        ok_sel = ok_par = 1, ok_gain = sel != CAUSE_NONE && s->heldout_rmse[q] < b->heldout_rmse[q];
    /* Null data from another model family: the baseline's curve shape
     * misfits, and a weak mechanism may absorb it (the level set's data on
     * the CA: contraction 0.02 mm/day, confidence 0.25). bct cannot tell
     * that from a weak effect; it must not claim to: confidence < 0.5. */
    int family_misfit = cross_family && effect == CAUSE_NONE && sel != CAUSE_NONE;
    if (family_misfit)
        ok_sel = rep.confidence < 0.5;
    printf("  hidden %-12s seed %ld noise %-8s -> %-12s conf %.2f dAICc %5.1f  param %-10.4g (truth %-8.4g) heldout %.3g -> %.3g "
           "cm^3  %.0f s %s\n",
           cause_name[effect], seed, nz->name, cause_name[sel], rep.confidence, rep.delta_ic, effect ? th : 0, tr,
           b->heldout_rmse[q], s->heldout_rmse[q], rep.seconds,
           !(ok_sel && ok_par && ok_gain) ? "FAILED"
           : sel == effect                 ? "ok"
           : family_misfit                 ? "ok (another model family: named with confidence < 0.5)"
           : pair                          ? "ok (decay and radiotherapy alike at this noise)"
                                           : "ok (not strict: clinic noise)");
    fflush(stdout);
    diag_report_free(&rep);
    return ok_sel && ok_par && ok_gain ? 0 : 1;
}

static void print_table(int table[CAUSE_N][CAUSE_N], const int *effects, int n_eff)
{
    printf("\n| hidden \\ named |");
    for (int c = 0; c < CAUSE_N; c++)
        printf(" %s |", cause_name[c]);
    printf("\n|---|");
    for (int c = 0; c < CAUSE_N; c++)
        printf("---|");
    printf("\n");
    for (int k = 0; k < n_eff; k++) {
        printf("| %s |", cause_name[effects[k]]);
        for (int c = 0; c < CAUSE_N; c++)
            printf(" %d |", table[effects[k]][c]);
        printf("\n");
    }
}

/* Every effect at one noise level, each seed of the level (seed0, ...). */
static void run_level(const char *config, const char *tmp, const noise *nz, int table[CAUSE_N][CAUSE_N])
{
    int t[CAUSE_N][CAUSE_N] = {{0}}, all[CAUSE_N];
    for (int e = 0; e < CAUSE_N; e++) {
        all[e] = e;
        for (int k = 0; k < nz->seeds; k++) {
            int sel = -1;
            fails += run_case(config, config, tmp, e, nz->seed0 + k, nz, 0, &sel) != 0;
            if (sel >= 0)
                t[e][sel]++, table[e][sel]++;
        }
    }
    printf("\nnoise %s (volume %g%%, diameters %g mm, centroid %g mm), %d seed(s) per effect:", nz->name,
           100 * nz->vol, nz->diam, nz->cen, nz->seeds);
    print_table(t, all, CAUSE_N);
}

/* Each effect once (seed 11, low noise, strict): data from gen, diagnosed
 * with config; prints the table. Returns the exit code. */
static int run_effects(const char *config, const char *gen, const char *tmp, const int *eff, int n_eff, int small,
                       const char *what)
{
    int table[CAUSE_N][CAUSE_N] = {{0}};
    for (int k = 0; k < n_eff; k++) {
        int sel = -1;
        fails += run_case(config, gen, tmp, eff[k], 11, &levels[0], small, &sel) != 0;
        if (sel >= 0)
            table[eff[k]][sel]++;
    }
    print_table(table, eff, n_eff);
    if (fails)
        printf("%s: %d case(s) failed\n", what, fails);
    else
        printf("%s: all cases passed\n", what);
    return fails ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc < 4)
        return fprintf(stderr, "usage: test_fit_hidden CONFIG TMPDIR quick|confusion LEVEL...|case E SEED LEVEL\n"), 2;
    int small = getenv("BCT_SANITIZE") && !strcmp(getenv("BCT_SANITIZE"), "1");
    if (!strcmp(argv[3], "case") && argc >= 7 && level(argv[6]) && cause_index(argv[4]) >= 0) {
        int sel = -1;
        verbose = 1;
        return run_case(argv[1], argv[1], argv[2], cause_index(argv[4]), atol(argv[5]), level(argv[6]), small, &sel) ? 1 : 0;
    }
    if (!strcmp(argv[3], "cross") && argc >= 6) {
        /* data made by the model of argv[4], diagnosed with argv[1]'s */
        int eff[CAUSE_N], n_eff = 0;
        for (int i = 5; i < argc && n_eff < CAUSE_N; i++)
            if ((eff[n_eff++] = cause_index(argv[i])) < 0)
                return fprintf(stderr, "test_fit_hidden: unknown cause %s\n", argv[i]), 2;
        verbose = getenv("BCT_VERBOSE") != NULL;
        cross_family = 1;
        return run_effects(argv[1], argv[4], argv[2], eff, n_eff, small, "fit cross");
    }
    if (!strcmp(argv[3], "confusion")) {
        int table[CAUSE_N][CAUSE_N] = {{0}};
        for (int i = 4; i < argc; i++) {
            if (!level(argv[i]))
                return fprintf(stderr, "test_fit_hidden: unknown noise level %s\n", argv[i]), 2;
            run_level(argv[1], argv[2], level(argv[i]), table);
        }
        printf(fails ? "%d case(s) failed\n" : "fit confusion: all cases passed\n", fails);
        return fails ? 1 : 0;
    }
    /* quick: four effects of different kinds (none, a rate change, a floor, a
     * measurement bias), seed 11 at low noise; under the sanitizers two */
    static const int quick[] = {CAUSE_NONE, CAUSE_LAG, CAUSE_SEROMA, CAUSE_US_BIAS};
    return run_effects(argv[1], argv[1], argv[2], quick, small ? 2 : 4, small, "fit hidden");
}
