/* runlock.c - the lock that makes one process tree the only writer of a run
 * (see runlock.h). HDF5's own file locking is not used: HDF5_USE_FILE_LOCKING
 * can switch it off, a SWMR writer drops it, and it would not cover the
 * checkpoint directory or the config. */
#include "runlock.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

struct bct_runlock {
    int fd;         /* open, flock()ed exclusively; inherited by children */
    char *path;     /* BASE.lock, owned */
    pid_t owner;    /* the process that took it: only it removes the file */
};

/* The pid the holder wrote into the lock file, 0 if none yet. */
static long holder_pid(int fd)
{
    char buf[32] = {0};
    ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
    return n > 0 ? strtol(buf, NULL, 10) : 0;
}

static int refuse(bct_error *err, const char *path, int fd)
{
    long pid = holder_pid(fd);
    if (pid > 0)
        return bct_error_set(err, "%s: the run is being written by another process (pid %ld); "
                             "refusing a second writer", path, pid);
    return bct_error_set(err, "%s: the run is being written by another process (pid not yet "
                         "written); refusing a second writer", path);
}

/* 1 when path still names the file open on fd: a holder that was ending
 * may have removed it between our open and our flock. */
static int still_linked(const char *path, int fd)
{
    struct stat a, b;
    return fstat(fd, &a) == 0 && lstat(path, &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

/* One attempt: 1 locked, 0 raced with a remover (try again), -1 error. */
static int try_lock(const char *path, int *fdp, bct_error *err)
{
    int fd = open(path, O_RDWR | O_CREAT | O_NOFOLLOW, 0644);
    if (fd < 0)
        return bct_error_set(err, "%s: cannot create the run's lock file: %s", path,
                             errno == ELOOP ? "it is a symbolic link" : strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        if (e == EWOULDBLOCK)
            refuse(err, path, fd);
        else
            bct_error_set(err, "%s: cannot lock: %s", path, strerror(e));
        close(fd);
        return -1;
    }
    if (!still_linked(path, fd)) {
        close(fd);
        return 0;
    }
    *fdp = fd;
    return 1;
}

static int write_pid(int fd)
{
    char buf[32];
    int n = snprintf(buf, sizeof buf, "%ld\n", (long)getpid());
    return ftruncate(fd, 0) == 0 && pwrite(fd, buf, (size_t)n, 0) == n ? 0 : -1;
}

bct_runlock *bct_runlock_create(const char *base, bct_error *err)
{
    bct_runlock *l = calloc(1, sizeof *l);
    size_t n = strlen(base) + 6;
    if (!l || !(l->path = malloc(n))) {
        free(l);
        bct_error_set(err, "%s.lock: out of memory", base);
        return NULL;
    }
    snprintf(l->path, n, "%s.lock", base);
    int got = 0;
    for (int attempt = 0; attempt < 5 && got == 0; attempt++)
        got = try_lock(l->path, &l->fd, err);
    if (got == 0)
        bct_error_set(err, "%s: keeps being removed by another process; not locked", l->path);
    l->owner = getpid();
    if (got == 1 && write_pid(l->fd) != 0) {
        bct_error_set(err, "%s: cannot write our pid into it: %s", l->path, strerror(errno));
        bct_runlock_destroy(l);
        return NULL;
    }
    if (got != 1) {
        free(l->path);
        free(l);
        return NULL;
    }
    return l;
}

void bct_runlock_destroy(bct_runlock *l)
{
    if (!l)
        return;
    /* Unlink before the release, so a process that opened the old file
     * sees it is gone (still_linked) and retries on a fresh one. A forked
     * child's copy (same memory, not the owner) only closes its descriptor. */
    if (getpid() == l->owner)
        unlink(l->path);
    close(l->fd);
    free(l->path);
    free(l);
}
