/* tooltest.h - small helpers the io tests share: paths in the work
 * directory, running a tool and checking its output and its PNG figures. */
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

/* Pixels of a PNG that are close to colour (r, g, b) in 0..255 (cairo reads
 * it back; *w, *h get its size); -1 if unreadable. */
long tt_count_color(const char *png, int *w, int *h, int r, int g, int b);
/* CHECKs that path is a PNG file (signature) of want_w x want_h pixels that
 * is not blank; returns its pixels close to (r, g, b). */
long tt_check_png(const char *path, int want_w, int want_h, int r, int g, int b);

#endif
