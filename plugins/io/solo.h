/* solo.h - running a config in one process (bct run --in-process). */
#ifndef BCT_SOLO_H
#define BCT_SOLO_H

#include <signal.h>

#include "config.h"

/* Runs c to its end, recording to rec_path when [logger] hdf5 = yes.
 * Returns bct run's exit codes: 0 ended, 1 failed, 2 could not start,
 * 130 stopped through *stop. */
int bct_solo_run(const bct_config *c, const char *run_id, const char *rec_path, int force,
                 volatile sig_atomic_t *stop);

#endif
