/* test_threads.c - an ensemble's seeds run on threads (model.c), and the
 * curves must not depend on how many: fit_model_run on 1 and on 2 threads
 * gives bit-identical per-seed, mean and spread arrays, for the reduced
 * model (CONFIG, the CA with a prescribed field) and, when given, a coupled
 * one (COUPLED: FE + TGF + CA, whose mechanics' own OpenMP runs nested in
 * a seed's thread). The wall times are printed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

#include "model.h"

int check_failures;

static int same_curves(const fit_curve *a, const fit_curve *b)
{
    size_t n = (size_t)a->n * OBS_N * sizeof(double);
    return a->n == b->n && a->seeds == b->seeds && !memcmp(a->mean, b->mean, n) && !memcmp(a->sdev, b->sdev, n) &&
           !memcmp(a->seed, b->seed, n * (size_t)a->seeds);
}

static void check_config(const char *config, int lattice, const char *const *over, int nover)
{
    fit_setup s = {.config = config, .lattice = lattice, .seeds = 4, .over = over, .nover = nover,
                   .r0_mm = 20, .v0_cm3 = 4.0 / 3 * M_PI * 8};
    fit_curve c[2];
    bct_error err = {0};
    for (int t = 0; t < 2; t++) {
        s.threads = t + 1;
        CHECK(fit_model_run(&s, NULL, 0, &c[t], &err) == 0, "%s on %d thread(s): %s", config, t + 1, err.msg);
    }
    CHECK(c[0].n > 10 && same_curves(&c[0], &c[1]), "%s: curves on 1 and 2 threads differ (%d, %d steps)", config,
          c[0].n, c[1].n);
    printf("%s (%d^3, 4 seeds): %d steps, bit-identical; %.2f s on 1 thread, %.2f s on 2\n", config, lattice,
           c[0].n, c[0].seconds, c[1].seconds);
    fit_curve_free(&c[0]), fit_curve_free(&c[1]);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_fit_threads CONFIG [COUPLED]\n");
        return 2;
    }
    check_config(argv[1], 20, NULL, 0);
    if (argc > 2) {
        /* a coarse FE mesh keeps the test short; the TGF layer must
         * stay wider than the 20^3 lattice's spacing (3 mm) */
        const char *over[] = {"mechanics.voxel_mm=15", "tgf.layer_mm=4"};
        check_config(argv[2], 20, over, 2);
    }
    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    return check_failures ? 1 : 0;
}
