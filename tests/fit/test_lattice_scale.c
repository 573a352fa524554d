/* test_lattice_scale.c - the coarse fitting lattice stands in for the full
 * one: the volume-fraction curve of the 30^3 model (wound and layer scaled
 * with the box, model.h) agrees with the 60^3 thesis lattice's after one
 * time scale is fitted (dt_days absorbs it), within the seed spread. The
 * time ratio is printed: dt_30 = ratio * dt_60. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

static double misfit(const fit_curve *full, const fit_curve *coarse, double ratio, double *maxd, double *sd)
{
    double sum = 0;
    *maxd = 0, *sd = 0;
    int n = 0;
    for (int t = 0; t < full->n; t++) {
        double a = full->mean[t][0] / full->mean[0][0];
        double b = fit_curve_at(coarse, 0, t / ratio, -1) / coarse->mean[0][0];
        sum += (a - b) * (a - b), n++;
        if (fabs(a - b) > *maxd)
            *maxd = fabs(a - b), *sd = hypot(full->sdev[t][0], fit_curve_sd_at(coarse, 0, t / ratio)) / full->mean[0][0];
    }
    return sum / n;
}

int main(int argc, char **argv)
{
    int small = getenv("BCT_SANITIZE") && !strcmp(getenv("BCT_SANITIZE"), "1");
    fit_setup s = {.config = argv[1], .seeds = small ? 1 : 3, .max_steps = 400, .r0_mm = 20, .v0_cm3 = 33.51};
    fit_curve full, coarse;
    bct_error err = {0};
    if (fit_model_run(&s, NULL, 0, &full, &err))
        return fprintf(stderr, "%s\n", err.msg), 1;
    s.lattice = 30, s.seeds = small ? 2 : 6;
    if (fit_model_run(&s, NULL, 0, &coarse, &err))
        return fprintf(stderr, "%s\n", err.msg), 1;
    double best = INFINITY, ratio = 1, maxd = 0, sd = 0, m, d;
    for (double k = 0.8; k <= 2.0; k += 0.001) {
        double v = misfit(&full, &coarse, k, &m, &d);
        if (v < best)
            best = v, ratio = k, maxd = m, sd = d;
    }
    double mean_sd = 0;
    for (int t = 0; t < full.n; t++)
        mean_sd += full.sdev[t][0] / full.mean[0][0] / full.n;
    printf("60^3: closed after %d steps (%.1f s); 30^3: %d steps (%.1f s); time ratio %.3f\n", full.n - 1,
           full.seconds, coarse.n - 1, coarse.seconds, ratio);
    printf("volume fraction: rms difference %.4f, max %.4f (seed spread there %.4f), mean 60^3 seed sd %.4f\n",
           sqrt(best), maxd, sd, mean_sd);
    int fails = 0;
    /* within the seed spread: the largest gap below 3 spreads + 0.005 (the
     * 60^3 spread alone is ~0.003 of V0) and the closure-step ratio near the
     * fitted one */
    if (!(maxd < 3 * sd + 0.005))
        fprintf(stderr, "FAILED: max difference %.4f >= 3 x %.4f + 0.005\n", maxd, sd), fails++;
    double closure_ratio = (double)(full.n - 1) / (coarse.n - 1);
    if (!(fabs(closure_ratio - ratio) < 0.12 * ratio))
        fprintf(stderr, "FAILED: closure ratio %.3f vs fitted %.3f\n", closure_ratio, ratio), fails++;
    fit_curve_free(&full), fit_curve_free(&coarse);
    printf(fails ? "fit lattice scale: FAILED\n" : "fit lattice scale: agrees\n");
    return fails ? 1 : 0;
}
