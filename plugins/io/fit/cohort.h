/* cohort.h - `bct diagnose --cohort DIR`: one diagnosis (diagnose.h) per
 * patient's series in DIR, each with its own result, and one summary
 * naming every patient's verdict (issue 16, "Speed and scale").
 *
 * Work unit: one patient's whole diagnosis. Patients (files sorted by
 * name) are handed out by rank 0 to whichever rank is free (self-
 * scheduling), each with the same options and seeds whatever rank runs it,
 * so every result is bit-identical to the serial run's for any rank count
 * and order (the cohort test compares the bytes). Rank 0 writes every
 * file: the others send theirs (cohort_par.h).
 *
 * OUT/<stem>.json, OUT/<stem>.png, OUT/<stem>-extended.ini per patient (as
 * bct diagnose writes them; the JSON's `seconds` is null: run time is not a
 * result), OUT/cohort.json and OUT/cohort.tsv (every patient's verdict or
 * error), OUT/timing.tsv (each patient's rank and wall time: the one file
 * that differs between runs). */
#ifndef BCT_FIT_COHORT_H
#define BCT_FIT_COHORT_H

#include "diagnose.h"

typedef struct cohort_opts {
    diag_opts diag;             /* every patient's diagnosis; diag.data unused */
    const char *dir;            /* one series per patient: *.csv, *.h5, *.hdf5 */
    const char *out;            /* output directory (created) */
} cohort_opts;

/* Exit codes of a cohort run (the tool's): every patient diagnosed; a
 * cohort-level error (no such DIR, no series in it, OUT not writable); some
 * patients' series failed (each named on stderr and in cohort.json), the
 * others' results written. */
enum { COHORT_OK = 0, COHORT_ERROR = 1, COHORT_SOME_FAILED = 3 };

/* Runs this rank's share of the cohort (rank 0 also gathers and writes).
 * Returns an exit code above (on ranks other than 0: 0 or COHORT_ERROR). */
int cohort_run(const cohort_opts *o, int rank, int size);

#endif
