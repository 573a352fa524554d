/* checkpoint.h - a component's state after step c on disk: the plugin's
 * named blobs (its save() op) and the output it last published, in one
 * HDF5 file per role and step, <dir>/<role>-<c>.h5, written to a temporary
 * name and renamed so that a kill never leaves half a checkpoint. */
#ifndef BCT_CHECKPOINT_H
#define BCT_CHECKPOINT_H

#include "bct_plugin.h"
#include "output.h"

/* Saves plugin state (ops->save may be NULL: no state) and out for step c,
 * then removes checkpoints of this role older than the previous one.
 * Returns 0 or -1 with err naming the file. */
int bct_checkpoint_write(const char *dir, const char *role, int32_t c, const bct_plugin *ops,
                         void *self, const bct_output_copy *out, bct_error *err);

/* The latest complete checkpoint step of role in dir, -1 if none. */
int32_t bct_checkpoint_latest(const char *dir, const char *role);

/* 1 when role has a complete checkpoint of step c in dir. */
int bct_checkpoint_exists(const char *dir, const char *role, int32_t c);

/* Restores the plugin (ops->load) from checkpoint c and fills out with the
 * kept output (an owned copy: free with bct_output_copy_clear). */
int bct_checkpoint_read(const char *dir, const char *role, int32_t c, const bct_plugin *ops,
                        void *self, bct_output_copy *out, bct_error *err);

#endif
