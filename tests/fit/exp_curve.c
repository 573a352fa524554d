/* exp_curve.c - the fit tests' made-up exponential curve (exp_curve.h). */
#include "exp_curve.h"

#include <math.h>
#include <stdlib.h>

fit_result exp_curve_result(int steps, double tau_steps)
{
    fit_result r = {.cause = CAUSE_NONE, .bias = 1, .k = 1};
    r.curve.n = steps, r.curve.seeds = 1;
    r.curve.mean = calloc((size_t)steps, sizeof *r.curve.mean);
    r.curve.sdev = calloc((size_t)steps, sizeof *r.curve.sdev);
    r.curve.seed = calloc((size_t)steps, sizeof *r.curve.seed);
    for (int t = 0; t < steps && r.curve.mean && r.curve.seed && r.curve.sdev; t++)
        r.curve.mean[t][OBS_VOLUME] = r.curve.seed[t][OBS_VOLUME] = 60 * exp(-t / tau_steps);
    return r;
}
