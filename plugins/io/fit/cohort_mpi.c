/* cohort_mpi.c - the MPI engine of cohort_par.h (Open MPI from Debian,
 * any MPI-3 library): ranks of MPI_COMM_WORLD, point-to-point messages to
 * rank 0. Linked only into bct-diagnose-mpi. */
#include "cohort_par.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include <mpi.h>

/* Open MPI's blocking calls poll a core at 100%: a rank that waits for
 * rank 0 would take the core rank 0 computes on when ranks outnumber
 * cores (and on this 2-core machine under load). Waits test and sleep. */
static void nap(void)
{
    struct timespec t = {0, 20 * 1000 * 1000}; /* 20 ms: nothing here is latency-bound */
    nanosleep(&t, NULL);
}

static void wait_politely(MPI_Request *r)
{
    int done = 0;
    for (;;) {
        MPI_Test(r, &done, MPI_STATUS_IGNORE);
        if (done)
            return;
        nap();
    }
}

int cohort_par_init(int *argc, char ***argv, int *rank, int *size)
{
    if (MPI_Init(argc, argv) != MPI_SUCCESS) {
        fprintf(stderr, "bct-diagnose-mpi: MPI_Init failed\n");
        return -1;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, size);
    return 0;
}

int cohort_par_is_mpi(void) { return 1; }

int cohort_par_send(const void *buf, size_t n, int tag)
{
    if (n > INT_MAX) {
        fprintf(stderr, "bct-diagnose-mpi: a patient's result of %zu bytes is over MPI's int count\n", n);
        return -1;
    }
    MPI_Request r;
    MPI_Issend(buf, (int)n, MPI_BYTE, 0, tag, MPI_COMM_WORLD, &r);
    wait_politely(&r);
    return 0;
}

int cohort_par_recv(int src, void **buf, size_t *n, int *tag)
{
    MPI_Status st;
    int flag = 0, count;
    for (;;) {
        MPI_Iprobe(src, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (flag)
            break;
        nap();
    }
    MPI_Get_count(&st, MPI_BYTE, &count);
    *buf = malloc(count ? (size_t)count : 1);
    if (!*buf)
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
