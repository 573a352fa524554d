/* cli.c - argument helpers of the fitting tools (cli.h). */
#include "cli.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int cli_number(const char *s, double *v)
{
    char *end;
    *v = strtod(s, &end);
    return end == s || *end ? -1 : 0;
}

int cli_doubles(const char *list, double **out)
{
    int n = 1;
    for (const char *p = list; *p; p++)
        n += *p == ',';
    double *v = malloc((size_t)n * sizeof *v);
    char *copy = strdup(list), *save = NULL;
    int k = 0;
    for (char *t = copy ? strtok_r(copy, ",", &save) : NULL; t && v; t = strtok_r(NULL, ",", &save))
        if (k >= n || cli_number(t, &v[k++])) {
            k = -1;
            break;
        }
    free(copy);
    if (k != n) {
        free(v);
        return -1;
    }
    *out = v;
    return n;
}

void cli_push(const char ***v, int *n, const char *s)
{
    const char **w = realloc(*v, (size_t)(*n + 1) * sizeof *w);
    if (!w)
        abort();
    w[(*n)++] = s;
    *v = w;
}

int cli_usage_error(const char *tool, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", tool);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, " (see %s --help)\n", tool);
    return 2;
}
