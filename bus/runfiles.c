/* runfiles.c - the files of a run (see runfiles.h). */
#include "runfiles.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int bct_run_id_check(const char *id, bct_error *err)
{
    size_t n = strlen(id);
    int ok = n >= 1 && n <= BCT_RUN_ID_MAX && id[0] != '.';
    for (size_t i = 0; ok && i < n; i++)
        ok = (id[i] >= 'A' && id[i] <= 'Z') || (id[i] >= 'a' && id[i] <= 'z') ||
             (id[i] >= '0' && id[i] <= '9') || strchr("._-", id[i]);
    if (ok)
        return 0;
    /* %.120s: the id may be long or hold a newline; enough to recognise it. */
    return bct_error_set(err, "run id '%.120s'%s (%zu characters): a run id is 1 to %d characters of "
                         "[A-Za-z0-9._-], not starting with '.'", id, n > 120 ? "..." : "", n,
                         BCT_RUN_ID_MAX);
}

static int write_all(int fd, const char *text)
{
    size_t len = strlen(text), done = 0;
    while (done < len) {
        ssize_t w = write(fd, text + done, len - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return -1;
        done += (size_t)w;
    }
    return 0;
}

int bct_write_new_file(const char *path, const char *text, bct_error *err)
{
    size_t n = strlen(path) + 16;
    char *tmp = malloc(n);
    if (!tmp)
        return bct_error_set(err, "%s: out of memory", path);
    snprintf(tmp, n, "%s.tmp-XXXXXX", path);
    int fd = mkstemp(tmp); /* O_CREAT | O_EXCL, in path's directory */
    int rc = fd < 0 ? -1 : 0;
    if (!rc)
        rc = fchmod(fd, 0644) || write_all(fd, text) || fsync(fd) ? -1 : 0;
    if (fd >= 0 && close(fd) != 0)
        rc = -1;
    if (!rc)
        rc = rename(tmp, path) ? -1 : 0;
    if (rc) {
        int e = errno;
        if (fd >= 0)
            unlink(tmp);
        bct_error_set(err, "cannot write %s: %s", path, strerror(e));
    }
    free(tmp);
    return rc;
}

int bct_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int bct_path_taken(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0;
}
