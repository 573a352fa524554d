/* test_kill.c - the record survives its writer: a child writes steps and
 * reports each finished one through a pipe; the parent follows the growing
 * file in SWMR read mode, then SIGKILLs the child mid-run and checks that the
 * file opens and holds every step reported before the kill. Then a writer
 * that hits "disk full" (RLIMIT_FSIZE) gets a bct_error naming the file
 * instead of crashing. Usage: test_kill WORKDIR */
#include "check.h"
#include "synth.h"
#include "record.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

int check_failures = 0;

static void follow_growing(const char *path, int fd)
{
    bct_error err = { 0 };
    int32_t acked = syn_wait_acks(fd, 4);
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(rd != NULL, "open while the writer runs: %s", err.msg);
    if (!rd)
        return;
    size_t n1, n2;
    bct_record_reader_rows(rd, &n1);
    CHECK(bct_record_reader_complete(rd) == 0, "a record being written is not complete");
    CHECK(n1 >= (size_t)acked + 1, "SWMR reader sees %zu rows, %d were acknowledged", n1, acked + 1);
    /* Wait for steps the first look cannot have seen. */
    acked = syn_wait_acks(fd, (int32_t)n1 + 5);
    CHECK(bct_record_reader_refresh(rd, &err) == 0, "refresh: %s", err.msg);
    bct_record_reader_rows(rd, &n2);
    CHECK(n2 >= (size_t)acked + 1 && n2 > n1, "after refresh %zu rows (before %zu, acked %d)",
          n2, n1, acked + 1);
    bct_record_reader_close(rd);
}

static void check_killed(const char *path, int32_t acked)
{
    bct_error err = { 0 };
    bct_record_reader *rd = bct_record_open(path, &err);
    CHECK(rd != NULL, "a SIGKILLed record must open: %s", err.msg);
    if (!rd)
        return;
    size_t n;
    const bct_record_row *rows = bct_record_reader_rows(rd, &n);
    CHECK(n >= (size_t)acked + 1, "killed record holds %zu rows; %d were finished", n, acked + 1);
    CHECK(bct_record_reader_complete(rd) == 0, "a killed record is reported as not closed");
    size_t bad = 0;
    for (size_t s = 0; s < n; s++) {
        bct_cavity c;
        bct_record_row want;
        syn_cavity((int)s, 40, &c);
        syn_row((int)s, 40, &c, &want);
        bct_record_cavity_free(&c);
        bad += rows[s].step != want.step || rows[s].volume_mm3 != want.volume_mm3 ||
               rows[s].cells != want.cells || rows[s].wall_s[1] != want.wall_s[1];
    }
    CHECK(bad == 0, "%zu of %zu rows differ from what was written", bad, n);
    size_t nc, nf;
    bct_record_reader_cavity_steps(rd, &nc);
    bct_record_reader_field_steps(rd, "strain_energy", &nf);
    CHECK(nc >= (size_t)acked + 1 && nf >= (size_t)acked + 1, "cavities %zu, fields %zu", nc, nf);
    bct_cavity c;
    CHECK(bct_record_reader_cavity(rd, acked, &c, &err) == 1 && c.n > 0,
          "cavity of the last finished step reads back: %s", err.msg);
    bct_record_cavity_free(&c);
    float *v = NULL;
    CHECK(bct_record_reader_field(rd, "strain_energy", acked, &v, NULL, &err) == 1 &&
          v[0] == syn_strain(acked, 0, 0, 0), "field of the last step: %s", err.msg);
    free(v);
    bct_record_reader_close(rd);
}

/* Standard tools open a killed SWMR file once h5clear resets its status flags. */
static void check_h5clear(const char *path, const char *dir)
{
    if (system("command -v h5clear >/dev/null 2>&1 && command -v h5dump >/dev/null 2>&1") != 0)
        return;
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cp '%s' '%s/cleared.h5' && h5clear -s '%s/cleared.h5' && "
             "h5dump -d /series/step '%s/cleared.h5' >/dev/null", path, dir, dir, dir);
    CHECK(system(cmd) == 0, "h5clear -s then h5dump on a killed record: %s", cmd);
}

/* One round: kill after step `until` was acknowledged plus delay_us, so the
 * kill lands at different points inside a step. */
static void test_sigkill(const char *dir, int32_t until, int delay_us)
{
    char path[600];
    snprintf(path, sizeof path, "%s/killed_%d.h5", dir, (int)until);
    int fd, status;
    int pid = syn_spawn_writer(path, &fd);
    CHECK(pid > 0, "fork the writer");
    if (pid <= 0)
        return;
    follow_growing(path, fd);
    int32_t acked = syn_wait_acks(fd, until);
    usleep((useconds_t)delay_us);
    acked = syn_kill_writer(pid, fd, acked, &status);
    CHECK(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL, "child died of SIGKILL");
    printf("killed the writer after %d finished steps\n", acked + 1);
    check_killed(path, acked);
    check_h5clear(path, dir);
}

/* Child: a file size limit a few hundred KB above the new record's size
 * stands in for a full disk; writes fail with EFBIG. Exit 0 when a write
 * failed with a message naming the file and nothing crashed. */
static void full_child(const char *path)
{
    bct_error err = { 0 };
    bct_record *r = syn_child_create(path);
    struct stat st;
    stat(path, &st);
    struct rlimit lim = { (rlim_t)st.st_size + 300000, (rlim_t)st.st_size + 300000 };
    signal(SIGXFSZ, SIG_IGN);
    setrlimit(RLIMIT_FSIZE, &lim);
    int failed = 0;
    for (int s = 0; s < 2000 && !failed; s++)
        failed = syn_step(r, s, 40, &err) < 0;
    bct_error cerr = { 0 };
    bct_record_close(r, &cerr);
    printf("disk full: %s\n", err.msg);
    fflush(stdout);
    _exit(failed && strstr(err.msg, path) ? 0 : 1);
}

static void test_disk_full(const char *dir)
{
    char path[600];
    snprintf(path, sizeof path, "%s/full.h5", dir);
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0)
        full_child(path);
    int status;
    waitpid(pid, &status, 0);
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 0,
          "a full disk must give an error naming the file, not a crash (status %d)", status);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : ".";
    mkdir(dir, 0755);
    test_sigkill(dir, 20, 0);
    test_sigkill(dir, 30, 700);
    test_sigkill(dir, 45, 2300);
    test_disk_full(dir);
    if (check_failures)
        fprintf(stderr, "test_kill: %d failures\n", check_failures);
    else
        printf("test_kill: ok\n");
    return check_failures ? 1 : 0;
}
