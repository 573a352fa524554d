/* test_live.c - reading a record while its writer appends (the forked
 * synthetic writer of synth.h, acknowledging every finished step):
 *  - bct-info summarises it as not closed by the writer;
 *  - bct-info --snapshot OUT copies it to a closed file that h5dump reads,
 *    holding every step acknowledged before the copy (h5dump cannot open
 *    the live file: HDF5 1.10.8's tools have no SWMR read; shown, not
 *    asserted);
 *  - h5py reads it live in SWMR mode (swmr=True) and sees it grow after a
 *    refresh (skipped without Debian's /usr/bin/python3 and python3-h5py).
 * Usage: test_live BCT_INFO WORKDIR */
#include "check.h"
#include "synth.h"
#include "tooltest.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int check_failures = 0;
static const char *info, *dir;

/* The number of rows h5dump prints for /series/step of path, -1 if it fails. */
static long dumped_rows(const char *path)
{
    char cmd[4096], out[65536];
    snprintf(cmd, sizeof cmd, "h5dump -d /series/step -y -w 0 -o '%s.txt' '%s' > /dev/null 2>&1 && cat '%s.txt'",
             path, path, path);
    if (tt_run(cmd, out, sizeof out) != 0)
        return -1;
    long n = 0;
    for (const char *p = out; *p; p++)
        n += *p == ',';
    return strlen(out) > 0 ? n + 1 : 0;
}

static void test_info_and_snapshot(const char *live, int32_t acked)
{
    char cmd[2048], out[16384], snap[1100];
    snprintf(cmd, sizeof cmd, "'%s' '%s'", info, live);
    CHECK(tt_run(cmd, out, sizeof out) == 0 && strstr(out, "NOT closed by the writer"),
          "bct-info on the live record:\n%s", out);
    snprintf(cmd, sizeof cmd, "h5dump -H '%s' > /dev/null 2>&1", live);
    printf("h5dump on the live record: exit %d (HDF5 1.10.8 opens no file a SWMR writer holds)\n", system(cmd));
    snprintf(snap, sizeof snap, "%s/snapshot.h5", dir);
    remove(snap);
    snprintf(cmd, sizeof cmd, "'%s' --snapshot '%s' '%s'", info, snap, live);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "bct-info --snapshot of the live record:\n%s", out);
    long rows = dumped_rows(snap);
    CHECK(rows >= acked + 1, "h5dump reads %ld rows of the snapshot; %d steps were acknowledged before it",
          rows, (int)acked + 1);
    snprintf(cmd, sizeof cmd, "'%s' --snapshot '%s' '%s'", info, snap, live);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, "exists"), "an existing snapshot is refused:\n%s", out);
}

/* h5py, SWMR read: the rows now, then after the writer went on and a refresh. */
static void test_h5py(const char *live, int fd)
{
    if (access("/usr/bin/python3", X_OK) != 0 || system("/usr/bin/python3 -c 'import h5py' 2> /dev/null") != 0) {
        printf("test_live: h5py not installed (Debian python3-h5py): the SWMR read check is skipped\n");
        return;
    }
    char script[1024], cmd[4096], out[4096];
    snprintf(script, sizeof script, "%s/swmr.py", dir);
    FILE *f = fopen(script, "w");
    /* Refreshed every 0.1 s until the dataset grows (10 s at most). */
    fputs("import sys, time, h5py\n"
          "f = h5py.File(sys.argv[1], 'r', libver='latest', swmr=True)\n"
          "d = f['series/step']\n"
          "n = len(d)\n"
          "print(n, flush=True)\n"
          "for _ in range(100):\n"
          "    time.sleep(0.1)\n"
          "    d.refresh()\n"
          "    if len(d) > n:\n"
          "        break\n"
          "u = d.attrs['units']\n"
          "print(len(d), u.decode() if isinstance(u, bytes) else u)\n",
          f);
    fclose(f);
    int32_t before = syn_wait_acks(fd, 0);
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 '%s' '%s'", script, live);
    FILE *p = popen(cmd, "r");
    long n1 = -1, n2 = -1;
    char units[64] = "";
    if (p && fgets(out, sizeof out, p))
        n1 = atol(out);
    if (p && fgets(out, sizeof out, p))
        sscanf(out, "%ld %63s", &n2, units);
    int rc = p ? pclose(p) : -1;
    CHECK(rc == 0 && n1 >= before + 1 && n2 > n1 && !strcmp(units, "1"),
          "h5py SWMR read of the live record: exit %d, %ld rows then %ld after a refresh (acknowledged %d), units `%s`",
          rc, n1, n2, (int)before + 1, units);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: test_live BCT_INFO WORKDIR\n");
        return 2;
    }
    info = argv[1];
    dir = argv[2];
    mkdir(dir, 0755);
    char live[1024];
    snprintf(live, sizeof live, "%s/live.h5", dir);
    int fd, status;
    int pid = syn_spawn_writer(live, &fd);
    CHECK(pid > 0, "fork the writer");
    if (pid <= 0)
        return 1;
    int32_t acked = syn_wait_acks(fd, 5);
    test_info_and_snapshot(live, acked);
    test_h5py(live, fd);
    syn_kill_writer(pid, fd, acked, &status);
    if (check_failures)
        fprintf(stderr, "test_live: %d failures\n", check_failures);
    else
        printf("test_live: ok\n");
    return check_failures ? 1 : 0;
}
