/* cohort_mpi.c - the MPI engine of cohort_par.h (Open MPI from Debian,
 * any MPI-3 library): ranks of MPI_COMM_WORLD, point-to-point messages.
 * Linked only into bct-diagnose-mpi. */
#include "cohort_par.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <mpi.h>

void cohort_par_nap(void)
{
    struct timespec t = {0, 20 * 1000 * 1000}; /* 20 ms: a patient takes seconds to minutes */
    nanosleep(&t, NULL);
}

static void wait_politely(MPI_Request *r)
{
    for (int done = 0;;) {
        MPI_Test(r, &done, MPI_STATUS_IGNORE);
        if (done)
            return;
        cohort_par_nap();
    }
}

/* FUNNELED: rank 0 diagnoses its own patients on a second thread, which
 * never calls MPI (cohort.c). */
int cohort_par_init(int *argc, char ***argv, int *rank, int *size)
{
    int got;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &got) != MPI_SUCCESS || got < MPI_THREAD_FUNNELED) {
        fprintf(stderr, "bct-diagnose-mpi: MPI_Init_thread (FUNNELED) failed\n");
        return -1;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, size);
    return 0;
}

int cohort_par_is_mpi(void) { return 1; }

int cohort_par_send(int dest, const void *buf, size_t n, int tag)
{
    if (n > INT_MAX) {
        fprintf(stderr, "bct-diagnose-mpi: a message of %zu bytes is over MPI's int count\n", n);
        return -1;
    }
    MPI_Request r;
    if (MPI_Isend(buf, (int)n, MPI_BYTE, dest, tag, MPI_COMM_WORLD, &r) != MPI_SUCCESS)
        return -1;
    wait_politely(&r);
    return 0;
}

int cohort_par_probe(int *src, int *tag, size_t *n)
{
    MPI_Status st;
    int flag = 0, count = 0;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag)
        return 0;
    MPI_Get_count(&st, MPI_BYTE, &count);
    *src = st.MPI_SOURCE, *tag = st.MPI_TAG, *n = (size_t)count;
    return 1;
}

int cohort_par_recv(int src, void **buf, size_t *n, int *tag)
{
    MPI_Status st;
    int flag = 0, count;
    for (;;) {
        MPI_Iprobe(src, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (flag)
            break;
        cohort_par_nap();
    }
    MPI_Get_count(&st, MPI_BYTE, &count);
    if (!(*buf = malloc(count ? (size_t)count : 1)))
        return -1;
    MPI_Recv(*buf, count, MPI_BYTE, src, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    *n = (size_t)count, *tag = st.MPI_TAG;
    return 0;
}

void cohort_par_abort(int code)
{
    MPI_Abort(MPI_COMM_WORLD, code);
}

void cohort_par_finish(void)
{
    MPI_Finalize();
}
