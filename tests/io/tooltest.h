/* tooltest.h - small helpers the io tests share: paths in the work
 * directory, running a tool and checking its output. */
#ifndef BCT_TEST_TOOLTEST_H
#define BCT_TEST_TOOLTEST_H

#include <stddef.h>

/* "dir/name" in one of 8 rotating static buffers, so that a few can be
 * passed to one call. */
const char *tt_path(const char *dir, const char *name);
/* Runs cmd with the shell, its stdout and stderr into out (n bytes,
 * NUL-terminated); returns its exit status, 128 when it did not exit. */
int tt_run(const char *cmd, char *out, size_t n);
/* CHECKs (check.h) that out contains want, showing out when not. */
void tt_expect(const char *out, const char *want);

#endif
