/* runlock.h - one writer per run: an exclusive lock on BASE.lock, beside the
 * record BASE.h5, its config BASE.ini and its checkpoints BASE.ckpt/, held by
 * the launcher from before it opens any of them for writing until it exits
 * (`bct run`, `--in-process`, `--resume`, `bct replay`). */
#ifndef BCT_RUNLOCK_H
#define BCT_RUNLOCK_H

#include "bct_plugin.h"

typedef struct bct_runlock bct_runlock;

/* Takes the lock of the run whose files start with base, or returns NULL
 * with err naming the lock file and the holder's pid (another run writes
 * these files) or the system error. The lock is flock(2) on BASE.lock
 * (created O_NOFOLLOW, our pid written into it): the kernel releases it when
 * the last process holding the descriptor dies, so SIGKILL leaves no stale
 * lock. The descriptor is inherited by the children the caller starts (the
 * logger and components write the record and checkpoints), so the lock
 * lasts as long as the last of them. Caller owns the result. */
bct_runlock *bct_runlock_create(const char *base, bct_error *err);

/* Removes the lock file (while still holding it; only in the process that
 * created the lock) and releases this process' descriptor. NULL is allowed. */
void bct_runlock_destroy(bct_runlock *l);

#endif
