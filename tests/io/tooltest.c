/* tooltest.c - the shared io test helpers of tooltest.h. */
#include "tooltest.h"
#include "check.h"

#include <stdio.h>
#include <string.h>
#include <sys/wait.h>

const char *tt_path(const char *dir, const char *name)
{
    static char buf[8][600];
    static int next = 0;
    char *b = buf[next++ % 8];
    snprintf(b, sizeof buf[0], "%s/%s", dir, name);
    return b;
}

int tt_run(const char *cmd, char *out, size_t n)
{
    char full[4096];
    snprintf(full, sizeof full, "%s 2>&1", cmd);
    FILE *p = popen(full, "r");
    size_t got = p ? fread(out, 1, n - 1, p) : 0;
    out[got] = 0;
    int st = p ? pclose(p) : -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

void tt_expect(const char *out, const char *want)
{
    CHECK(strstr(out, want) != NULL, "output lacks \"%s\":\n%s", want, out);
}
