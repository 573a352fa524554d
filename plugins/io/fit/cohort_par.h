/* cohort_par.h - the one seam between `bct diagnose --cohort` and the
 * distributed engine: MPI ranks (cohort_mpi.c, Open MPI) or a single
 * process (cohort_serial.c). cohort.c calls only these; which file is
 * linked decides the binary: bct-diagnose (serial) or bct-diagnose-mpi.
 *
 * Only rank 0's main thread calls these after init (MPI_THREAD_FUNNELED):
 * rank 0 hands out patients and writes every file, the other ranks ask for
 * work and send their results as byte buffers (cohort.c packs them).
 * Every wait tests and sleeps: Open MPI's blocking calls poll a core at
 * 100%, and a waiting rank would take the core another rank computes on
 * when ranks outnumber cores (this 2-core machine under load). */
#ifndef BCT_FIT_COHORT_PAR_H
#define BCT_FIT_COHORT_PAR_H

#include <stddef.h>

/* Starts the engine; *rank in [0, *size). 0, or -1 after a message. */
int  cohort_par_init(int *argc, char ***argv, int *rank, int *size);
/* 1 in the MPI binary, 0 in the serial one. */
int  cohort_par_is_mpi(void);
/* Sends n bytes to rank dest with tag; returns when buf may be reused. 0, or -1. */
int  cohort_par_send(int dest, const void *buf, size_t n, int tag);
/* 1 when a message waits (its source, tag and size in *src, *tag, *n), 0 when none. */
int  cohort_par_probe(int *src, int *tag, size_t *n);
/* The next message from src (any tag), waiting for it; *buf malloc'd
 * (caller frees), *tag its tag. 0, or -1. */
int  cohort_par_recv(int src, void **buf, size_t *n, int *tag);
/* Sleeps a little: what a rank does between probes. */
void cohort_par_nap(void);
/* Ends every rank with code (rank 0 cannot write: nobody would receive). */
void cohort_par_abort(int code);
void cohort_par_finish(void);

#endif
