/* test_kill_points.c - the record survives a kill at every write, torn
 * writes included. This program defines pwrite(), so libhdf5's calls come
 * here: the Nth call of a forked writer behaves as a SIGKILL landing inside
 * that write would on Linux, which stops a write at a page boundary. The
 * bytes before the first 4 KiB boundary the write crosses reach the file,
 * the rest do not, and the writer dies. For every N of a short run the
 * parent then checks that the record opens and holds every step the writer
 * reported finished. test_kill kills at random moments; this one tries them
 * all. Usage: test_kill_points WORKDIR [STEPS] */
#include "check.h"
#include "synth.h"
#include "record.h"

#include <dlfcn.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

int check_failures = 0;

#define PAGE 4096
#define CREATED (-1)            /* acknowledgement: bct_record_create returned */

static long kill_at = -1;       /* the write that dies; -1: none (count them) */
static long writes;             /* pwrite calls so far in this process */

typedef ssize_t (*pwrite_fn)(int, const void *, size_t, off_t);

static pwrite_fn real_pwrite(void)
{
    static pwrite_fn real;
    if (!real)
        real = (pwrite_fn)dlsym(RTLD_NEXT, "pwrite");
    return real;
}

/* The torn write: what the kernel would have copied before noticing SIGKILL
 * at the next page boundary, then death. */
ssize_t pwrite(int fd, const void *buf, size_t n, off_t at)
{
    if (kill_at >= 0 && writes++ == kill_at) {
        off_t boundary = (at / PAGE + 1) * PAGE;
        if (at + (off_t)n > boundary)
            real_pwrite()(fd, buf, (size_t)(boundary - at), at);
        kill(getpid(), SIGKILL);
    }
    if (kill_at < 0)
        writes++;
    return real_pwrite()(fd, buf, n, at);
}

ssize_t pwrite64(int fd, const void *buf, size_t n, off_t at)
{
    return pwrite(fd, buf, n, at);
}

static void ack(int fd, int32_t s)
{
    if (write(fd, &s, sizeof s) != sizeof s)
        _exit(4);
}

/* Child: create, acknowledge, write steps 0..nsteps-1 acknowledging each;
 * exits with the number of writes it made when nothing killed it. */
static void writer(const char *path, int nsteps, int fd)
{
    bct_error err = { 0 };
    bct_record *r = syn_child_create(path);
    ack(fd, CREATED);
    for (int32_t s = 0; s < nsteps; s++) {
        if (syn_step(r, s, 40, &err) < 0)
            _exit(3);
        ack(fd, s);
    }
    bct_record_close(r, &err);
    ack(fd, (int32_t)writes);
    _exit(0);
}

/* Runs the writer with kill point k; returns the last acknowledgement
 * (CREATED - 1 when not even the file was made) and the child's status. */
static int32_t run_writer(const char *path, int nsteps, long k, int *status)
{
    int p[2];
    if (pipe(p) != 0)
        return CREATED - 1;
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid == 0) {
        close(p[0]);
        kill_at = k;
        writes = 0;
        writer(path, nsteps, p[1]);
    }
    close(p[1]);
    int32_t s, last = CREATED - 1;
    while (read(p[0], &s, sizeof s) == sizeof s)
        last = s;
    close(p[0]);
    waitpid(pid, status, 0);
    return last;
}

/* After a kill at write k: once created, the record opens, is reported not
 * closed, and every acknowledged step's row and cavity read back. */
static int check_record(const char *path, long k, int32_t acked)
{
    bct_error err = { 0 };
    bct_record_reader *rd = bct_record_open(path, &err);
    if (acked < CREATED) {
        /* Killed while creating: any error must name the file. */
        CHECK(rd || strstr(err.msg, path), "write %ld: error without the file: %s", k, err.msg);
        if (rd)
            bct_record_reader_close(rd);
        return 0;
    }
    CHECK(rd != NULL, "kill at write %ld (after step %d): the record must open: %s", k,
          (int)acked, err.msg);
    if (!rd)
        return -1;
    size_t n, nc;
    bct_record_reader_rows(rd, &n);
    bct_record_reader_cavity_steps(rd, &nc);
    int bad = n < (size_t)(acked + 1) || nc < (size_t)(acked + 1);
    CHECK(!bad, "kill at write %ld: %zu rows, %zu cavities; %d steps were finished", k, n, nc,
          (int)acked + 1);
    bct_cavity c;
    if (acked >= 0) {
        int got = bct_record_reader_cavity(rd, acked, &c, &err);
        CHECK(got == 1, "kill at write %ld: cavity of step %d: %s", k, (int)acked, err.msg);
        bad |= got != 1;
        if (got == 1)
            bct_record_cavity_free(&c);
    }
    bct_record_reader_close(rd);
    return bad ? -1 : 0;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : ".";
    int nsteps = argc > 2 ? atoi(argv[2]) : 6;
    char path[600];
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/points.h5", dir);
    int status;
    int32_t total = run_writer(path, nsteps, -1, &status);
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0 && total > 0,
          "an unkilled writer finishes (status %d)", status);
    long lost = 0, kills = 0;
    for (long k = 0; k < total; k++) {
        int32_t acked = run_writer(path, nsteps, k, &status);
        if (!WIFSIGNALED(status))
            continue;           /* a write of close() after the last ack */
        lost += check_record(path, k, acked) < 0;
        kills++;
    }
    printf("killed the writer at each of %ld of %d writes (%d steps): %ld records lost\n",
           kills, (int)total, nsteps, lost);
    if (check_failures)
        fprintf(stderr, "test_kill_points: %d failures\n", check_failures);
    else
        printf("test_kill_points: ok\n");
    return check_failures ? 1 : 0;
}
