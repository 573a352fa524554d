/* cohort_serial.c - the single-process engine of cohort_par.h: one rank,
 * nothing to send (bct-diagnose; bct-diagnose-mpi links cohort_mpi.c). */
#include "cohort_par.h"

#include <stdlib.h>

int cohort_par_init(int *argc, char ***argv, int *rank, int *size)
{
    (void)argc, (void)argv;
    *rank = 0, *size = 1;
    return 0;
}

int cohort_par_is_mpi(void) { return 0; }

/* With one rank there is nobody to talk to: never called. */
int cohort_par_send(int dest, const void *buf, size_t n, int tag)
{
    (void)dest, (void)buf, (void)n, (void)tag;
    return -1;
}

int cohort_par_probe(int *src, int *tag, size_t *n)
{
    (void)src, (void)tag, (void)n;
    return 0;
}

int cohort_par_recv(int src, void **buf, size_t *n, int *tag)
{
    (void)src, (void)buf, (void)n, (void)tag;
    return -1;
}

void cohort_par_nap(void) {}

void cohort_par_abort(int code) { exit(code); }

void cohort_par_finish(void) {}
