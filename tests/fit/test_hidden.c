/* test_hidden.c - hide an effect in data, diagnose blind, find it (issue 8).
 * For every mechanism and for `none`: bct synth's model (the full 60^3
 * lattice of examples/diagnose.ini) with the effect switched on, sampled on
 * six clinic days with measurement noise, written to a file whose name and
 * content carry nothing of the effect; then the diagnosis on the 30^3
 * fitting lattice must select the hidden cause (`none` on null data), fit
 * its parameter near the truth and predict the held-out visits better.
 *
 *   test_fit_hidden CONFIG TMPDIR quick|confusion
 * quick: none, lag, seroma, us_bias once (seed 11, low noise), strict;
 * confusion (label slow): every effect with seeds 21 (clinic noise) and 22
 * (low noise), prints the confusion table (plugins/fit/README.md). Strict
 * (hidden == named, parameter near truth, gain) at low noise and for null
 * data; at clinic noise something must be named and gain.
 * BCT_SANITIZE=1: quick with none and lag only, validation on 4 seeds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose.h"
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

typedef struct noise { const char *name; double vol, diam, cen; } noise;
static const noise levels[2] = {{"clinic", 0.08, 1.5, 1.0}, {"low", 0.03, 0.5, 0.3}};

static int run_case(const char *config, const char *tmp, int effect, long seed, const noise *nz, int small,
                    int *selected)
{
    static const double days[] = {0, 7, 14, 28, 42, 56};
    synth_opts so = {.config = config, .effect = effect, .days = days, .ndays = 6, .v0_cm3 = 60,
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
    /* test-sized search: 5 grid points + 5 golden steps on 2 seeds; the
     * validation ensemble has the tool's default size (16 seeds) */
    diag_opts o = {.setup = {.config = config, .lattice = 30, .seeds = 2}, .data = path,
                   .until = NAN, .grid = 5, .refine = 5, .single_pass = 1, .validate_seeds = small ? 4 : 16};
    diag_report rep;
    if (diag_run(&o, &rep, &err)) {
        fprintf(stderr, "diagnose: %s\n", err.msg);
        diag_report_free(&rep);
        return -1;
    }
    int sel = *selected = rep.selected, q = rep.main_obs;
    const diag_score *s = &rep.s[sel], *b = &rep.s[CAUSE_NONE];
    double th = s->r.theta, tr = truth(effect, 60);
    int ok_sel = sel == effect, ok_par = effect == CAUSE_NONE || fabs(th - tr) <= tolerance[effect] * tr;
    int ok_gain = effect == CAUSE_NONE || s->heldout_rmse[q] < b->heldout_rmse[q];
    /* at clinic noise (8% volumes) two causes can explain a series alike
     * (README: the confusion table); there only the null verdict and a real
     * gain of whatever is named are required */
    int strict = effect == CAUSE_NONE || nz == &levels[1];
    if (!strict)
        ok_sel = ok_par = 1, ok_gain = sel != CAUSE_NONE && s->heldout_rmse[q] < b->heldout_rmse[q];
    printf("  hidden %-12s seed %ld noise %-6s -> %-12s conf %.2f dAICc %5.1f  param %-10.4g (truth %-8.4g) heldout %.3g -> %.3g "
           "cm^3  %.0f s %s\n",
           cause_name[effect], seed, nz->name, cause_name[sel], rep.confidence, rep.delta_ic, effect ? th : 0, tr,
           b->heldout_rmse[q], s->heldout_rmse[q], rep.seconds,
           !(ok_sel && ok_par && ok_gain) ? "FAILED" : sel == effect ? "ok" : "ok (not strict: clinic noise)");
    fflush(stdout);
    diag_report_free(&rep);
    return ok_sel && ok_par && ok_gain ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc < 4)
        return fprintf(stderr, "usage: test_fit_hidden CONFIG TMPDIR quick|confusion\n"), 2;
    int small = getenv("BCT_SANITIZE") && !strcmp(getenv("BCT_SANITIZE"), "1");
    int confusion = !strcmp(argv[3], "confusion");
    /* quick: four effects of different kinds (none, a rate change, a floor, a
     * measurement bias); under the sanitizers two */
    static const int quick[] = {CAUSE_NONE, CAUSE_LAG, CAUSE_SEROMA, CAUSE_US_BIAS};
    int table[CAUSE_N][CAUSE_N] = {{0}}, n_eff = confusion ? CAUSE_N : small ? 2 : 4;
    for (int k = 0; k < n_eff; k++) {
        int e = confusion ? k : quick[k];
        for (int rep = 0; rep < (confusion ? 2 : 1); rep++) {
            /* quick: low noise; confusion: clinic, then low */
            const noise *nz = confusion ? &levels[rep % 2] : &levels[1];
            int sel = -1, rc = run_case(argv[1], argv[2], e, 11 + rep + 10 * (long)confusion, nz, small, &sel);
            fails += rc != 0;
            if (sel >= 0)
                table[e][sel]++;
        }
    }
    printf("\n| hidden \\ named |");
    for (int c = 0; c < CAUSE_N; c++)
        printf(" %s |", cause_name[c]);
    printf("\n|---|");
    for (int c = 0; c < CAUSE_N; c++)
        printf("---|");
    printf("\n");
    for (int k = 0; k < n_eff; k++) {
        int e = confusion ? k : quick[k];
        printf("| %s |", cause_name[e]);
        for (int c = 0; c < CAUSE_N; c++)
            printf(" %d |", table[e][c]);
        printf("\n");
    }
    printf(fails ? "%d case(s) failed\n" : "fit hidden: all cases passed\n", fails);
    return fails ? 1 : 0;
}
