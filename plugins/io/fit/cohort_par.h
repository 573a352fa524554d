/* cohort_par.h - the one seam between `bct diagnose --cohort` and the
 * distributed engine: MPI ranks (cohort_mpi.c, Open MPI) or a single
 * process (cohort_serial.c). cohort.c calls only these; which file is
 * linked decides the binary: bct-diagnose (serial) or bct-diagnose-mpi.
 *
 * Only rank 0 writes files; every other rank sends its patients' results
 * to rank 0 as one byte buffer each (cohort.c packs them). */
#ifndef BCT_FIT_COHORT_PAR_H
#define BCT_FIT_COHORT_PAR_H

#include <stddef.h>

/* Starts the engine; *rank in [0, *size). 0, or -1 after a message. */
int  cohort_par_init(int *argc, char ***argv, int *rank, int *size);
/* 1 in the MPI binary, 0 in the serial one. */
int  cohort_par_is_mpi(void);
/* A worker's result for rank 0 (tag: the patient's index). Blocks until
 * rank 0 has it, sleeping between checks so that a waiting rank does not
 * spin on a core another rank needs. 0, or -1. */
int  cohort_par_send(const void *buf, size_t n, int tag);
/* On rank 0: the next message from rank src; *buf malloc'd (caller frees),
 * *tag its patient. 0, or -1. */
int  cohort_par_recv(int src, void **buf, size_t *n, int *tag);
/* Ends every rank with code (rank 0 cannot write: nobody would receive). */
void cohort_par_abort(int code);
void cohort_par_finish(void);

#endif
