/* checkpoint.h - a component's state after step c on disk: the plugin's
 * named blobs (its save() op) and the output it last published, in one
 * HDF5 file per role and step, <dir>/<role>-<c>.h5, written to a temporary
 * name, fsynced and renamed so that a kill never leaves half a checkpoint,
 * each dataset with a checksum, verified before it is used. */
#ifndef BCT_CHECKPOINT_H
#define BCT_CHECKPOINT_H

#include "bct_plugin.h"
#include "output.h"

/* Saves plugin state (ops->save may be NULL: no state) and out for step c,
 * then removes checkpoints of this role older than the previous one, and any
 * newer than c (left by a run that was resumed from an earlier step).
 * Returns 0 or -1 with err naming the file. */
int bct_checkpoint_write(const char *dir, const char *role, int32_t c, const bct_plugin *ops,
                         void *self, const bct_output_copy *out, bct_error *err);

/* The latest complete checkpoint step of role in dir that verifies
 * (bct_checkpoint_verify; a corrupt one is named on stderr and skipped),
 * -1 if none. */
int32_t bct_checkpoint_latest(const char *dir, const char *role);

/* 0 when role's checkpoint of step c is there and intact: it opens, its step
 * attribute says c and every dataset reads back (each chunk's Fletcher32
 * checksum and every object header's and chunk index's checksum hold).
 * Else -1 with err naming the file and why (missing, unreadable or truncated,
 * the first corrupt dataset). */
int bct_checkpoint_verify(const char *dir, const char *role, int32_t c, bct_error *err);

/* 1 when role has a complete checkpoint of step c in dir. */
int bct_checkpoint_exists(const char *dir, const char *role, int32_t c);

/* Verifies checkpoint c, restores the plugin (ops->load) from it and fills
 * out with the kept output (an owned copy: free with bct_output_copy_clear). */
int bct_checkpoint_read(const char *dir, const char *role, int32_t c, const bct_plugin *ops,
                        void *self, bct_output_copy *out, bct_error *err);

#endif
