/* diag_testsize.c - the hidden-effect tests' test-sized diagnosis (diag_testsize.h). */
#include "diag_testsize.h"

#include <math.h>

int diag_testsize_run(const char *config, const char *path, int validate_seeds, int verbose, diag_report *rep)
{
    bct_error err = {0};
    diag_opts o = {.setup = {.config = config, .lattice = 30, .seeds = 2}, .data = path,
                   .until = NAN, .grid = 5, .refine = 5, .single_pass = 1, .validate_seeds = validate_seeds};
    if (diag_run(&o, rep, &err)) {
        fprintf(stderr, "diagnose: %s\n", err.msg);
        return -1;
    }
    if (verbose)
        diag_print(rep, stdout);
    return 0;
}
