/* test_outside.c - hidden effects in data made outside the fitter's model
 * family (issue 16, part 4), diagnosed blind with the CA.
 *
 * Two generators, neither of them the fitter's forward model:
 *  - `analytic`: a law written for this test. Its null is a wound wall that
 *    advances at a constant speed and closes the sphere at T = 60 d (an
 *    assumption: the default coupled run closes at day 60), V(t) = V0 (1 -
 *    t/T)^3. The effect is applied to the law: lag (V = V0 until 10 d, then
 *    the law of t - 10 d), seroma (V = max(law, Vf), Vf = 30% of V0, reached
 *    near day 20), us_bias (every volume after the first x 0.7), both lag and
 *    seroma, and `slow`: the bi-exponential V0 (a e^(-t/tau1) + (1 - a)
 *    e^(-t/tau2)), a = 0.5, tau1 = 12 d, tau2 = 40 d, shaped near the
 *    thesis' table 4.1 (53% left at day 13, 18% at day 43). That law was
 *    this generator's null until it named `radiotherapy` on 6 visits: 12%
 *    of V0 is left at day 58, where both healing models (and the front
 *    law) have closed, so against bct's models it is a slower late phase,
 *    not a null. Found means decay or radiotherapy, the two slow-late causes;
 *    which of them cannot be told (README);
 *  - `levelset`: the level-set healing model (plugins/healing/levelset*.c)
 *    through bct synth without noise, effects lag 7 d, seroma 12% of V0, both.
 * Designs of 3-4 visits on irregular clinic days, volume only or diameters
 * only (a sphere's diameter from the analytic volume), and of 6 visits
 * (days 0, 6, 15, 27, 41, 58: diam6, vol6, both6 = volume and diameters); log-normal noise
 * (relative sd 3%, 8%, 15%) and an outlier level (8% and one visit after
 * the first x 1.6 in volume, x 1.6^(1/3) in diameters). The fitter is told
 * nothing of the noise: the file has no sd_ column.
 *
 *   test_fit_outside CONFIG LEVELSET_CONFIG TMPDIR ci
 *   test_fit_outside CONFIG LEVELSET_CONFIG TMPDIR pair [old]
 *   test_fit_outside CONFIG LEVELSET_CONFIG TMPDIR series GEN EFFECT DESIGN LEVEL SEED OUT.csv
 *   test_fit_outside CONFIG LEVELSET_CONFIG TMPDIR table [GEN...]
 *   test_fit_outside CONFIG LEVELSET_CONFIG TMPDIR case GEN EFFECT DESIGN LEVEL SEED
 * ci: null data from both generators give `none` at every noise level (the
 * requirement);
 * table: the confusion table (bench/fit_confusion.sh, README: diam4 at low,
 * clinic and outlier noise, seed 31); case: one
 * case with the full diagnosis report. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "diag_testsize.h"
#include "synth.h"

enum { E_NONE, E_LAG, E_SEROMA, E_BIAS, E_BOTH, E_SLOW, E_N };
static const char *const effect_name[E_N] = {"none", "lag", "seroma", "us_bias", "lag+seroma", "slow"};
enum { VOL = 1 << OBS_VOLUME, DIAM = 1 << OBS_DX | 1 << OBS_DY | 1 << OBS_DZ };

typedef struct design { const char *name; double days[6]; int ndays, columns; } design;
static const design designs[] = {{"vol4", {0, 9, 23, 47}, 4, VOL},
                                 {"diam4", {0, 11, 26, 52}, 4, DIAM},
                                 {"vol3", {0, 13, 43}, 3, VOL},
                                 {"diam6", {0, 6, 15, 27, 41, 58}, 6, DIAM},
                                 {"vol6", {0, 6, 15, 27, 41, 58}, 6, VOL},
                                 {"both6", {0, 6, 15, 27, 41, 58}, 6, VOL | DIAM}};
enum { N_DESIGNS = 6 };

typedef struct level { const char *name; double rel; int outlier; } level;
static const level levels[] = {{"low", 0.03, 0}, {"moderate", 0.08, 0}, {"clinic", 0.15, 0}, {"outlier", 0.08, 1}};
enum { N_LEVELS = 4 };

static const double V0 = 60; /* cm^3, the thesis' patient */

static const double T_CLOSE = 60; /* d, the front law's closing day */

/* The analytic law's volume at day t with effect e (cm^3, before the
 * measurement's bias): the front law, or the bi-exponential of `slow`. */
static double analytic_volume(int e, double t)
{
    if (e == E_SLOW)
        return V0 * (0.5 * exp(-t / 12) + 0.5 * exp(-t / 40));
    double lag = e == E_LAG || e == E_BOTH ? 10 : 0, tt = t > lag ? t - lag : 0;
    double v = tt < T_CLOSE ? V0 * pow(1 - tt / T_CLOSE, 3) : 0;
    if (e == E_SEROMA || e == E_BOTH)
        v = fmax(v, 0.3 * V0);
    return v;
}

static double sphere_diam_mm(double v_cm3)
{
    return 2 * cbrt(3 * v_cm3 * 1000 / (4 * M_PI));
}

static bct_data *make_analytic(int e, const design *ds)
{
    bct_data *d = bct_data_alloc((size_t)ds->ndays);
    for (int i = 0; d && i < ds->ndays; i++) {
        double v = analytic_volume(e, ds->days[i]);
        d->day[i] = ds->days[i];
        d->method[i] = i == 0 ? METHOD_SALINE : METHOD_US;
        if (ds->columns & VOL)
            d->y[i][OBS_VOLUME] = v * (e == E_BIAS && i > 0 ? 0.7 : 1), d->has[OBS_VOLUME] = 1;
        for (int q = OBS_DX; q <= OBS_DZ && (ds->columns & DIAM); q++)
            d->y[i][q] = sphere_diam_mm(v), d->has[q] = 1;
    }
    return d;
}

/* The level-set model's series without noise (bct synth, 60^3). */
static bct_data *make_levelset(const char *lsconfig, int e, const design *ds, long seed)
{
    static const char *const seroma[] = {"healing.seroma_mm3=7200"};
    if (e == E_SLOW) {
        fprintf(stderr, "synth levelset: `slow` is the analytic law's effect only\n");
        return NULL;
    }
    int cause = e == E_LAG || e == E_BOTH ? CAUSE_LAG : e == E_SEROMA ? CAUSE_SEROMA
              : e == E_BIAS ? CAUSE_US_BIAS : CAUSE_NONE;
    synth_opts so = {.config = lsconfig, .effect = cause, .set = e == E_BOTH ? seroma : NULL,
                     .nset = e == E_BOTH, .days = ds->days, .ndays = ds->ndays, .v0_cm3 = V0,
                     .columns = ds->columns, .seed = seed};
    bct_error err = {0};
    bct_data *d = synth_make(&so, &err);
    if (!d)
        fprintf(stderr, "synth levelset %s: %s\n", effect_name[e], err.msg);
    return d;
}

/* Log-normal measurement noise on every value but the first visit's volume
 * (the saline fill); at the outlier level one later visit is off by x 1.6
 * in volume. No sd is written. */
static void add_noise(bct_data *d, const level *lv, long seed)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, (unsigned long)seed * 104729UL + 3);
    size_t out = d->n > 1 ? 1 + gsl_rng_uniform_int(rng, d->n - 1) : 0;
    for (size_t i = 0; i < d->n; i++)
        for (int q = 0; q <= OBS_DZ; q++) {
            d->sd[i][q] = NAN;
            if (isnan(d->y[i][q]) || (i == 0 && q == OBS_VOLUME))
                continue;
            d->y[i][q] *= exp(gsl_ran_gaussian(rng, lv->rel));
            if (lv->outlier && i == out)
                d->y[i][q] *= q == OBS_VOLUME ? 1.6 : cbrt(1.6);
        }
    gsl_rng_free(rng);
}

/* Which answers count as finding effect e: sel the named cause (a pair's
 * dominant one), second a pair's other cause (CAUSE_NONE: no pair). One
 * effect: that cause alone; two: the dominant one, or both. */
static int found(int e, int sel, int second)
{
    int one = second == CAUSE_NONE;
    switch (e) {
    case E_NONE: return sel == CAUSE_NONE;
    case E_LAG: return one && sel == CAUSE_LAG;
    case E_SEROMA: return one && sel == CAUSE_SEROMA;
    case E_BIAS: return one && sel == CAUSE_US_BIAS;
    case E_SLOW: return one && (sel == CAUSE_DECAY || sel == CAUSE_RADIOTHERAPY);
    default:
        return (sel == CAUSE_LAG && (one || second == CAUSE_SEROMA)) ||
               (sel == CAUSE_SEROMA && (one || second == CAUSE_LAG));
    }
}

/* The answer of a report as found() takes it: the pair's second cause. */
static int second_of(const diag_report *rep)
{
    return rep->pair_named ? rep->pair.r.cause : CAUSE_NONE;
}

static int verbose;

/* Writes the series of one case (generator gen, effect e, design ds,
 * noise lv and seed) to path; -1 with the error printed. */
static int write_series(const char *lsconfig, const char *path, int gen, int e, const design *ds, const level *lv,
                        long seed)
{
    bct_error err = {0};
    bct_data *d = gen ? make_levelset(lsconfig, e, ds, seed) : make_analytic(e, ds);
    if (!d)
        return -1;
    add_noise(d, lv, seed);
    int rc = bct_data_write_csv(d, path, "cavity series", &err);
    if (rc)
        fprintf(stderr, "%s\n", err.msg);
    bct_data_destroy(d);
    return rc ? -1 : 0;
}

/* One case: generate, diagnose blind on the 30^3 fitting lattice with the
 * test-sized search of test_hidden.c; returns the named cause (-1: error),
 * a pair's second cause in *second. */
static int run_case(const char *config, const char *lsconfig, const char *tmp, int gen, int e, const design *ds,
                    const level *lv, long seed, int *second)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/series.csv", tmp);
    if (write_series(lsconfig, path, gen, e, ds, lv, seed))
        return -1;
    diag_report rep;
    if (diag_testsize_run(config, path, 16, verbose, &rep)) {
        diag_report_free(&rep);
        return -1;
    }
    int sel = rep.selected, q = rep.main_obs;
    *second = second_of(&rep);
    printf("| %s | %s | %s | %s | %ld | %s | %s | %.3g | %.3g | %.3g -> %.3g %s | %.0f s |\n",
           gen ? "levelset" : "analytic", effect_name[e], ds->name, lv->name, seed, diag_answer_name(&rep),
           rep.why_none ? cause_name[rep.refused] : rep.pair_why_not ? rep.pair_name : "-", rep.p.kappa[q],
           rep.delta_ic, rep.s[0].heldout_rmse[q], diag_answer(&rep)->heldout_rmse[q], obs_unit[q], rep.seconds);
    fflush(stdout);
    diag_report_free(&rep);
    return sel;
}

static void header(void)
{
    printf("| generator | hidden | design | noise | seed | named | refused | kappa | Delta AICc | held-out RMSE baseline -> "
           "named | time |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
}

static int design_of(const char *s)
{
    for (int k = 0; k < N_DESIGNS; k++)
        if (!strcmp(s, designs[k].name))
            return k;
    return -1;
}

static int level_of(const char *s)
{
    for (int k = 0; k < N_LEVELS; k++)
        if (!strcmp(s, levels[k].name))
            return k;
    return -1;
}

/* What CI asserts: `none` on null data at every noise level (both
 * generators; diameters, where AICc can pay for a parameter, and volumes;
 * and the 6-visit design with volume and diameters, where the old
 * bi-exponential null named radiotherapy), and the one effect that 6 visits
 * find outside the family: the bi-exponential's slower late phase (`slow`)
 * named as decay or radiotherapy. No other hidden effect is asserted found:
 * on the 4-visit designs the CA's curve shape misses the generators by as
 * much as the effects change the diameters, or names another cause (the
 * table), and a test that required it would fail honestly. */
static int ci(const char *config, const char *ls, const char *tmp)
{
    static const struct { int gen, e, design, level; } cases[] = {
        {0, E_NONE, 1, 0}, {0, E_NONE, 1, 1}, {0, E_NONE, 1, 2}, {0, E_NONE, 1, 3},
        {0, E_NONE, 0, 2}, {0, E_NONE, 5, 0}, {0, E_SLOW, 5, 0}, {1, E_NONE, 1, 0}, {1, E_NONE, 0, 3}};
    int fails = 0;
    header();
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        int second, sel = run_case(config, ls, tmp, cases[k].gen, cases[k].e, &designs[cases[k].design],
                                   &levels[cases[k].level], 31, &second);
        if (sel < 0 || !found(cases[k].e, sel, second)) {
            printf("FAILED: %s expected, %s named\n", effect_name[cases[k].e], sel < 0 ? "error" : cause_name[sel]);
            fails++;
        }
    }
    printf(fails ? "fit outside: %d case(s) failed\n" : "fit outside: all cases passed\n", fails);
    return fails ? 1 : 0;
}

/* 1 when the pair's config overrides (those of its extended config) set
 * both causes' keys. */
static int pair_keys_ok(const diag_report *rep)
{
    int n, found_a = 0, found_b = 0;
    char **v = fit_result_overrides(&rep->p, &rep->pair.r, &n);
    const char *ka = fit_cause_key(rep->p.setup.family, rep->pair.r.with_cause, 0),
               *kb = fit_cause_key(rep->p.setup.family, rep->pair.r.cause, 0);
    for (int i = 0; v && i < n; i++) {
        printf("  pair override: %s\n", v[i]);
        found_a |= !strncmp(v[i], ka, strlen(ka)) && v[i][strlen(ka)] == '=';
        found_b |= !strncmp(v[i], kb, strlen(kb)) && v[i][strlen(kb)] == '=';
    }
    fit_strv_free(v, n);
    return found_a && found_b;
}

/* Two effects at once (ctest fit_outside_pair): the level-set model with a
 * 7-day lag and a seroma of 12% of V0, 6 visits on clinic days with volume
 * and diameters, 3% log-normal noise, must name the dominant effect or
 * both, and the second step must have fitted pairs, said why it named
 * no pair when it did not, and its pair's extended config must set both
 * causes' keys; the same design with nothing hidden must give
 * `none`. The tool's grid (7), 2 seeds. `pair old` runs the selection
 * without the second step (--no-pairs), which fails the pair check. */
static int pair_test(const char *config, const char *ls, const char *tmp, int no_pairs)
{
    static const int effects[] = {E_BOTH, E_NONE};
    const design *ds = &designs[5];
    int fails = 0;
    char path[1024];
    snprintf(path, sizeof path, "%s/pair.csv", tmp);
    header();
    for (int k = 0; k < 2; k++) {
        diag_report rep = {0};
        int e = effects[k], sel = -1, second = CAUSE_NONE;
        if (!write_series(ls, path, 1, e, ds, &levels[0], 31) && !diag_testsize_run_pairs(config, path, no_pairs, 0, &rep)) {
            sel = rep.selected, second = second_of(&rep);
            printf("| levelset | %s | %s | low | 31 | %s | %s | %.3g | %.3g | %.3g -> %.3g %s | %.0f s |\n",
                   effect_name[e], ds->name, diag_answer_name(&rep), rep.pair_why_not ? rep.pair_name : "-",
                   rep.p.kappa[rep.main_obs], rep.delta_ic, rep.s[0].heldout_rmse[rep.main_obs],
                   diag_answer(&rep)->heldout_rmse[rep.main_obs], obs_unit[rep.main_obs], rep.seconds);
            if (rep.pair_why_not)
                printf("  pair %s not named: %s\n", rep.pair_name, rep.pair_why_not);
            /* two effects: the second step ran (pairs beside the dominant cause) and gave its reason */
            if (e == E_BOTH && !(rep.pairs_tried > 0 && (rep.pair_named || rep.pair_why_not))) {
                printf("FAILED: no pair was fitted beside %s\n", cause_name[sel]);
                fails++;
            } else if (e == E_BOTH && !pair_keys_ok(&rep)) {
                printf("FAILED: the pair's extended config lacks a cause's key\n");
                fails++;
            }
        }
        diag_report_free(&rep);
        if (sel < 0 || !found(e, sel, second)) {
            printf("FAILED: %s expected, %s named\n", effect_name[e], sel < 0 ? "error" : cause_name[sel]);
            fails++;
        }
    }
    printf(fails ? "fit outside pair: %d case(s) failed\n" : "fit outside pair: all cases passed\n", fails);
    return fails ? 1 : 0;
}

/* The confusion table: every effect x design x noise level of each
 * generator named (default both), seed 31. */
static void table(const char *config, const char *ls, const char *tmp, int ngen, char **gens)
{
    int count[2][E_N][CAUSE_N] = {{{0}}};
    header();
    for (int g = 0; g < 2; g++) {
        int on = ngen == 0;
        for (int k = 0; k < ngen; k++)
            on |= !strcmp(gens[k], g ? "levelset" : "analytic");
        /* diam4 at low, clinic and outlier noise. Volume-only designs of 3-4
         * visits (vol4, vol3) fit 2-3 values: a cause's AICc is undefined
         * (n <= k + 1) and the answer is always `none, cannot decide`
         * (fit_outside asserts one); us_bias is invisible in diameters. */
        static const int tlv[] = {0, 2, 3};
        for (int e = 0; on && e < E_N; e++)
            for (int j = 0; j < 3 && e != E_BIAS && !(g && e == E_SLOW); j++) {
                int second, sel = run_case(config, ls, tmp, g, e, &designs[1], &levels[tlv[j]], 31, &second);
                if (sel >= 0)
                    count[g][e][sel]++;
            }
    }
    for (int g = 0; g < 2; g++) {
        printf("\n%s | hidden \\ named |", g ? "levelset" : "analytic");
        for (int c = 0; c < CAUSE_N; c++)
            printf(" %s |", cause_name[c]);
        printf("\n");
        for (int e = 0; e < E_N - g; e++) { /* the level set has no `slow` (the last effect) */
            printf("| %s |", effect_name[e]);
            for (int c = 0; c < CAUSE_N; c++)
                printf(" %d |", count[g][e][c]);
            printf("\n");
        }
    }
}

int main(int argc, char **argv)
{
    if (argc < 5)
        return fprintf(stderr, "usage: test_fit_outside CONFIG LEVELSET_CONFIG TMPDIR ci|table [GEN...]|case GEN "
                               "EFFECT DESIGN LEVEL SEED\n"), 2;
    if (!strcmp(argv[4], "ci"))
        return ci(argv[1], argv[2], argv[3]);
    if (!strcmp(argv[4], "pair"))
        return pair_test(argv[1], argv[2], argv[3], argc > 5 && !strcmp(argv[5], "old"));
    if (!strcmp(argv[4], "table")) {
        table(argv[1], argv[2], argv[3], argc - 5, argv + 5);
        return 0;
    }
    if (!strcmp(argv[4], "series") && argc >= 11) { /* the case's series only, to argv[10] */
        int e = -1, ds = design_of(argv[7]), lv = level_of(argv[8]);
        for (int k = 0; k < E_N; k++)
            e = !strcmp(argv[6], effect_name[k]) ? k : e;
        if (e < 0 || ds < 0 || lv < 0)
            return fprintf(stderr, "test_fit_outside: unknown effect, design or level\n"), 2;
        return write_series(argv[2], argv[10], !strcmp(argv[5], "levelset"), e, &designs[ds], &levels[lv],
                            atol(argv[9])) ? 1 : 0;
    }
    if (!strcmp(argv[4], "case") && argc >= 10) {
        int e = -1, ds = design_of(argv[7]), lv = level_of(argv[8]);
        for (int k = 0; k < E_N; k++)
            e = !strcmp(argv[6], effect_name[k]) ? k : e;
        if (e < 0 || ds < 0 || lv < 0)
            return fprintf(stderr, "test_fit_outside: unknown effect, design or level\n"), 2;
        verbose = 1;
        header();
        int second, sel = run_case(argv[1], argv[2], argv[3], !strcmp(argv[5], "levelset"), e, &designs[ds],
                                   &levels[lv], atol(argv[9]), &second);
        return sel < 0 ? 1 : found(e, sel, second) ? 0 : 1;
    }
    return fprintf(stderr, "test_fit_outside: unknown mode %s\n", argv[4]), 2;
}
