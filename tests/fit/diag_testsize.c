/* diag_testsize.c - the hidden-effect tests' test-sized diagnosis (diag_testsize.h). */
#include "diag_testsize.h"

#include <math.h>

static int run(const diag_opts *o, int verbose, diag_report *rep)
{
    bct_error err = {0};
    if (diag_run(o, rep, &err)) {
        fprintf(stderr, "diagnose: %s\n", err.msg);
        return -1;
    }
    if (verbose)
        diag_print(rep, stdout);
    return 0;
}

int diag_testsize_run(const char *config, const char *path, int validate_seeds, int verbose, diag_report *rep)
{
    diag_opts o = {.setup = {.config = config, .lattice = 30, .seeds = 2}, .data = path,
                   .until = NAN, .grid = 5, .refine = 5, .single_pass = 1, .validate_seeds = validate_seeds};
    return run(&o, verbose, rep);
}

int diag_testsize_run_pairs(const char *config, const char *path, int no_pairs, int verbose, diag_report *rep)
{
    diag_opts o = {.setup = {.config = config, .lattice = 30, .seeds = 2}, .data = path, .until = NAN,
                   .grid = 7, .refine = 5, .single_pass = 1, .validate_seeds = 16, .no_pairs = no_pairs};
    return run(&o, verbose, rep);
}
