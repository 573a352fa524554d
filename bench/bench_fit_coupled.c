/* bench_fit_coupled.c - what a cheaper mechanics costs the coupled model's
 * volume curve on the fitting lattice (plugins/io/fit/README.md, "The
 * coupled model"). Runs the ensemble of the config (fit_model_run: the
 * fitter's rescaling, seeds 1..S) once per variant, a variant being a
 * comma-separated list of section.key=value overrides ("-" = none), and
 * prints for each its wall and CPU time (all threads) and, against the first variant (the
 * reference), the largest difference of the mean V/V0 over the steps, its
 * rms and the reference's seed spread of V/V0 (largest over the steps).
 * Never fails on time.
 *   bench_fit_coupled CONFIG V0_CM3 LATTICE SEEDS VARIANT...
 *   bench_fit_coupled examples/default.ini 60 30 4 mechanics.voxel_mm=5 mechanics.voxel_mm=10 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "model.h"

/* Splits a variant into overrides (pointers into the modified copy s). */
static int split(char *s, char **v, int cap)
{
    int n = 0;
    if (!strcmp(s, "-"))
        return 0;
    for (char *save = NULL, *t = strtok_r(s, ",", &save); t && n < cap; t = strtok_r(NULL, ",", &save))
        v[n++] = t;
    return n;
}

static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Largest |V_c(a t) - V_r(t)| / V0 over the reference's steps. */
static double misfit(const fit_curve *c, const fit_curve *r, double a, double v0, double *rms)
{
    double mx = 0, sq = 0;
    for (int t = 0; t < r->n; t++) {
        double e = (fit_curve_at(c, OBS_VOLUME, a * t, -1) - fit_curve_at(r, OBS_VOLUME, t, -1)) / v0;
        mx = fmax(mx, fabs(e)), sq += e * e;
    }
    *rms = sqrt(sq / (r->n > 0 ? r->n : 1));
    return mx;
}

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: bench_fit_coupled CONFIG V0_CM3 LATTICE SEEDS VARIANT...\n");
        return 2;
    }
    fit_setup s = {.config = argv[1], .lattice = atoi(argv[3]), .seeds = atoi(argv[4]), .seed0 = 1};
    s.v0_cm3 = atof(argv[2]);
    s.r0_mm = cbrt(3 * s.v0_cm3 * 1000 / (4 * M_PI));
    fit_curve ref = {0};
    printf("variant\twall_s\tcpu_s\tsteps\tmax_dV_V0\trms_dV_V0\tref_seed_sd_V_V0\ttime_ratio\tmax_dV_V0_ratio\trms_ratio\n");
    for (int k = 5; k < argc; k++) {
        char *copy = strdup(argv[k]), *over[32];
        int n = split(copy, over, 32);
        bct_error err = {0};
        fit_curve c;
        double c0 = cpu_s();
        if (fit_model_run(&s, (const char *const *)over, n, &c, &err)) {
            fprintf(stderr, "bench_fit_coupled: %s: %s\n", argv[k], err.msg);
            return 1;
        }
        const fit_curve *r = k == 5 ? &c : &ref;
        double sd = 0, rms, rms_a, best_a = 1, best = INFINITY;
        for (int t = 0; t < r->n; t++)
            sd = fmax(sd, fit_curve_sd_at(r, OBS_VOLUME, t) / s.v0_cm3);
        double mx = misfit(&c, r, 1, s.v0_cm3, &rms);
        for (double a = 0.6; a <= 1.6; a += 0.002) {
            double e = misfit(&c, r, a, s.v0_cm3, &rms_a);
            if (e < best)
                best = e, best_a = a;
        }
        misfit(&c, r, best_a, s.v0_cm3, &rms_a);
        printf("%s\t%.1f\t%.1f\t%d\t%.4f\t%.4f\t%.4f\t%.3f\t%.4f\t%.4f\n", argv[k], c.seconds, cpu_s() - c0, c.n, mx, rms, sd, best_a,
               best, rms_a);
        fflush(stdout);
        if (k == 5)
            ref = c;
        else
            fit_curve_free(&c);
        free(copy);
    }
    fit_curve_free(&ref);
    return 0;
}
