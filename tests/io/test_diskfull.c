/* test_diskfull.c - a full disk at record creation and at a checkpoint
 * (issue "Reliability, round two", item 10). A file size limit
 * (RLIMIT_FSIZE, SIGXFSZ ignored: writes fail with EFBIG) in a forked child
 * stands in for a full disk; no tmpfs is needed. The error must name the file
 * and the cause ("File too large"), and creation must leave either no file or
 * one that opens (before: "cannot write /lattice/xyz" with no cause, and a
 * partial file that did not open; a checkpoint said only "disk full?"). */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "checkpoint.h"
#include "synth.h"

int check_failures;

static void limit_file_size(rlim_t bytes)
{
    struct rlimit lim = { bytes, bytes };
    signal(SIGXFSZ, SIG_IGN);
    setrlimit(RLIMIT_FSIZE, &lim);
}

/* Runs fn(arg) in a child under a file size limit; its exit status. */
static int in_child(rlim_t limit, int (*fn)(const char *), const char *arg)
{
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        limit_file_size(limit);
        int rc = fn(arg);
        fflush(stdout);
        _exit(rc);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

/* Child: creating a 60^3 record (2.6 MB of /lattice/xyz) must fail naming
 * path and the cause. 0 = as expected. */
static int create_child(const char *path)
{
    bct_record_meta m;
    bct_error err = { 0 };
    syn_meta(&m);
    m.dims[0] = m.dims[1] = m.dims[2] = 60;
    bct_record *r = bct_record_create(path, &m, 1, &err);
    printf("create %s: %s\n", path, r ? "succeeded" : err.msg);
    if (r)
        return 1;
    return strstr(err.msg, path) && strstr(err.msg, strerror(EFBIG)) ? 0 : 2;
}

/* What a failed creation leaves: nothing, or a record that opens. */
static void check_left(const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return;
    bct_error err = { 0 };
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(rd, "a failed creation left %s (%lld bytes) that does not open: %s", path,
          (long long)st.st_size, err.msg);
    if (rd)
        bct_record_reader_close(rd);
}

static void test_create(const char *dir)
{
    const rlim_t limits[] = { 2048, 65536, 1 << 20 };
    for (int i = 0; i < 3; i++) {
        char path[600];
        snprintf(path, sizeof path, "%s/create_%d.h5", dir, i);
        unlink(path);
        int rc = in_child(limits[i], create_child, path);
        CHECK(rc == 0, "limit %lu: creation must fail naming %s and '%s' (child %d)",
              (unsigned long)limits[i], path, strerror(EFBIG), rc);
        check_left(path);
    }
}

static int put_big(void *self, bct_state_writer *w)
{
    (void)self;
    size_t n = 4 << 20;
    unsigned char *blob = malloc(n);
    for (size_t i = 0; i < n; i++)
        blob[i] = (unsigned char)(i * 2654435761u >> 13);
    int rc = w->put(w->ctx, "big", blob, n);
    free(blob);
    return rc;
}

/* Child: a 4 MB checkpoint under a 256 kB limit fails with the cause. */
static int ckpt_child(const char *dir)
{
    bct_plugin ops = { .name = "big-state", .role = "healing", .save = put_big };
    bct_output_copy out;
    bct_error err = { 0 };
    bct_output_copy_init(&out);
    int rc = bct_checkpoint_write(dir, "healing", 5, &ops, NULL, &out, &err);
    printf("checkpoint: %s\n", rc ? err.msg : "written");
    return rc && strstr(err.msg, dir) && strstr(err.msg, strerror(EFBIG)) ? 0 : 1;
}

static void test_checkpoint(const char *dir)
{
    char ck[600];
    snprintf(ck, sizeof ck, "%s/ckpt", dir);
    mkdir(ck, 0755);
    int rc = in_child(256 << 10, ckpt_child, ck);
    CHECK(rc == 0, "a checkpoint on a full disk must fail naming the file and '%s' (child %d)",
          strerror(EFBIG), rc);
    CHECK(bct_checkpoint_latest(ck, "healing") < 0, "no checkpoint may be left after the failure");
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : ".";
    mkdir(dir, 0755);
    test_create(dir);
    test_checkpoint(dir);
    if (check_failures)
        fprintf(stderr, "test_diskfull: %d failures\n", check_failures);
    else
        printf("test_diskfull: ok\n");
    return check_failures ? 1 : 0;
}
