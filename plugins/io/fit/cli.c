/* cli.c - argument helpers of the fitting tools (cli.h). */
#include "cli.h"

#include "model.h"

#include <stdarg.h>
#include <stdint.h>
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

int cli_option(const char *tool, const char *usage, int argc, char **argv, int *i, const char **opt,
               const char **val)
{
    *opt = argv[*i];
    if (!strcmp(*opt, "--help") || !strcmp(*opt, "-h"))
        return fputs(usage, stdout), 1;
    if (*i + 1 >= argc)
        return cli_usage_error(tool, "%s needs a value", *opt);
    *val = argv[++*i];
    return 0;
}

static int int_in(const char *tool, const char *opt, const char *val, double lo, double hi, int zero_ok, int *out)
{
    double v;
    if (cli_number(val, &v) || v != (double)(int64_t)v || ((v < lo || v > hi) && !(zero_ok && v == 0)))
        return cli_usage_error(tool, "%s `%s`: an integer in %g..%g%s", opt, val, lo, hi, zero_ok ? " or 0" : "");
    *out = (int)v;
    return 1;
}

int cli_setup_option(const char *tool, const char *opt, const char *val, struct fit_setup *s)
{
    if (!strcmp(opt, "--config"))
        return s->config = val, 1;
    if (!strcmp(opt, "--set"))
        return cli_push((const char ***)&s->over, &s->nover, val), 1;
    if (!strcmp(opt, "--lattice"))
        return int_in(tool, opt, val, 8, 1000, 1, &s->lattice);
    if (!strcmp(opt, "--seeds"))
        return int_in(tool, opt, val, 1, 1000, 0, &s->seeds);
    if (!strcmp(opt, "--first-seed"))
        return int_in(tool, opt, val, 1, 1e9, 0, &s->seed0);
    return 0;
}
