/* exp_curve.h - a made-up model curve for the fit tests that need no
 * simulation: V = 60 exp(-t / tau) cm^3 per step, no seed spread. */
#ifndef BCT_TESTS_FIT_EXP_CURVE_H
#define BCT_TESTS_FIT_EXP_CURVE_H

#include "fit.h"

/* A baseline result (dt to be fitted) holding the curve over steps steps;
 * caller frees with fit_result_free. */
fit_result exp_curve_result(int steps, double tau_steps);

#endif
