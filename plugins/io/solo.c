/* solo.c - `bct run --in-process`: the whole coupling in one process, no bus.
 * Same plugins, same schedule, same record as a run over LCM (the test
 * framework.e2e.inprocess checks that the cavities agree bit for bit); it
 * exists for that check, for debugging a model under gdb/valgrind, and for
 * machines without multicast. */
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "inproc.h"
#include "run_record.h"
#include "solo.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec / 1e9;
}

int bct_solo_run(const bct_config *cfg, const char *run_id, const char *rec_path, int force,
                 volatile sig_atomic_t *stop)
{
    bct_error err = {0};
    bct_inproc *ip = bct_inproc_create(cfg, &err);
    if (!ip) {
        fprintf(stderr, "bct: %s\n", err.msg);
        return 2;
    }
    const char *versions[BCT_NROLES];
    bct_inproc_versions(ip, versions);
    bct_record *rec = NULL;
    /* Refused at once; created after step 0, whose fields give their raw units. */
    if (cfg->hdf5 && bct_record_check_path(rec_path, force, &err) < 0) {
        fprintf(stderr, "bct: %s\n", err.msg);
        bct_inproc_destroy(ip);
        return 2;
    }
    int tty = isatty(2), rc = 0;
    double t0 = now_s(), v0 = 0;
    bct_inproc_result res;
    for (;;) {
        if (bct_inproc_step(ip, &res, &err)) {
            fprintf(stderr, "\nbct: step %d failed: %s\n", res.sched.step, err.msg);
            rc = 1;
            break;
        }
        const bct_grid *first[BCT_FIELDS] = {res.strain, res.tgf};
        if (cfg->hdf5 && !rec && !(rec = bct_run_record_create(cfg, run_id, versions, rec_path, force, first, &err))) {
            fprintf(stderr, "\nbct: %s\n", err.msg);
            rc = 2;
            break;
        }
        if (rec && bct_record_append(rec, res.sched.step, res.sched.t_days, res.cavity, res.strain,
                                     res.tgf, res.wall_s, &err)) {
            fprintf(stderr, "\nbct: %s\n", err.msg);
            rc = 1;
            break;
        }
        if (res.sched.step == 0)
            v0 = res.cavity->volume_mm3;
        if (tty || res.ended || res.sched.step % 10 == 0)
            fprintf(stderr, "%sstep %4d  t = %6.1f d  cavity %9.1f mm^3 (%5.1f%%)  %5.1f s%s",
                    tty ? "\r" : "", res.sched.step, res.sched.t_days, res.cavity->volume_mm3,
                    v0 > 0 ? 100 * res.cavity->volume_mm3 / v0 : 0, now_s() - t0, tty && !res.ended ? "" : "\n");
        if (res.ended) {
            fprintf(stderr, "bct: run ended: %s; %.2f s wall (in-process)\n", res.why, now_s() - t0);
            break;
        }
        if (*stop) {
            fprintf(stderr, "\nbct: interrupted after step %d\n", res.sched.step);
            rc = 130;
            break;
        }
    }
    if (rec && bct_record_close(rec, &err)) {
        fprintf(stderr, "bct: %s\n", err.msg);
        rc = rc ? rc : 1;
    }
    bct_inproc_destroy(ip);
    return rc;
}
