/* runfiles.h - naming and creating the files of a run (NAME-ID.h5, .ini, ...):
 * the run id rule, exclusive creation, and "an input is never an output". */
#ifndef BCT_RUNFILES_H
#define BCT_RUNFILES_H

#include "bct_plugin.h"

/* Run ids name files inside the output directory, so they are 1 to
 * BCT_RUN_ID_MAX characters of [A-Za-z0-9._-], not starting with '.'
 * (no "..", '/', newline or hidden file; never cut to fit a buffer). */
#define BCT_RUN_ID_MAX 100

/* 0 if id follows the rule; -1 with err naming the id and the rule. */
int bct_run_id_check(const char *id, bct_error *err);

/* Writes text to path as a file of our own: a new temporary file beside it
 * (O_EXCL, so never through a planted symlink) renamed over path, which
 * replaces whatever path was (a symlink itself, not its target). Returns 0,
 * or -1 with err naming path and the system error (no temporary is left). */
int bct_write_new_file(const char *path, const char *text, bct_error *err);

/* 1 when both paths exist and are the same file (device and inode: names,
 * symlinks and hard links do not matter), else 0. */
int bct_same_file(const char *a, const char *b);

/* 1 when path exists as any kind of entry, a dangling symlink included. */
int bct_path_taken(const char *path);

#endif
