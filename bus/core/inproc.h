/* inproc.h - runs a config's plugins in one process, with the same schedule
 * (schedule.h) and the same inputs as a run over the bus. What it is for:
 * tests that a coupled run on the bus gives bit for bit the cavities of the
 * in-process run, and tools (fitting, synthetic data) that need many fast
 * runs without processes or sockets. */
#ifndef BCT_INPROC_H
#define BCT_INPROC_H

#include "config.h"
#include "schedule.h"

typedef struct bct_inproc bct_inproc;

/* What one step produced. Pointers are owned by the runner and valid until
 * the next bct_inproc_step. strain/tgf are NULL when the role did not compute. */
typedef struct bct_inproc_result {
    bct_schedule sched;
    const bct_cavity *cavity;
    const bct_grid *strain, *tgf;
    uint64_t cavity_digest;
    double wall_s[BCT_NROLES];
    int ended;                   /* closed, max_steps or max_days */
    char why[256];
} bct_inproc_result;

/* Loads and creates every plugin of c (c must outlive the runner).
 * Caller owns: bct_inproc_destroy. NULL with err on failure. */
bct_inproc *bct_inproc_create(const bct_config *c, bct_error *err);
/* Computes the next step (0 first). Returns 0, or -1 with err. */
int bct_inproc_step(bct_inproc *ip, bct_inproc_result *res, bct_error *err);
/* The plugin versions by role (NULL where a role is absent), for the
 * record; the strings belong to the plugins, valid until destroy. */
void bct_inproc_versions(const bct_inproc *ip, const char *versions[BCT_NROLES]);
void bct_inproc_destroy(bct_inproc *ip);

#endif
