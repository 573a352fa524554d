/* diag_testsize.h - the hidden-effect tests' diagnosis: bct diagnose's
 * selection with a test-sized search (30^3 fitting lattice, 2 seeds, grid
 * 5 + 5 golden steps, one pass for the fixed-day causes), shared by
 * test_hidden.c and test_outside.c. */
#ifndef BCT_TESTS_FIT_DIAG_TESTSIZE_H
#define BCT_TESTS_FIT_DIAG_TESTSIZE_H

#include "diagnose.h"

/* Diagnoses the series at path with config's model; validate_seeds: the
 * validation ensemble (16 = the tool's default). verbose prints the full
 * report. Fills *rep (caller frees with diag_report_free, also on error);
 * -1 with the error printed. */
int diag_testsize_run(const char *config, const char *path, int validate_seeds, int verbose, diag_report *rep);
/* The same with the tool's grid (7 points: the test size's 5 put no
 * seroma floor between 14% and 50% of V0) and, with no_pairs, without the
 * second step (two effects at once): the selection before it. */
int diag_testsize_run_pairs(const char *config, const char *path, int no_pairs, int verbose, diag_report *rep);

#endif
