/* params.c - bct_error and bct_params: how a plugin reads its config section
 * with types, ranges and messages that name the file, section, key and line. */
#include "bct_plugin.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

int bct_error_set(bct_error *err, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
        err->code = -1;
    }
    return -1;
}

static bct_param *find(bct_params *p, const char *key)
{
    for (size_t i = 0; i < p->n; i++)
        if (strcmp(p->items[i].key, key) == 0) {
            p->items[i].used = 1;
            return &p->items[i];
        }
    return NULL;
}

/* "file:line: [section] key" - where a bad value came from. */
static const char *where(const bct_params *p, const bct_param *it, char *buf, size_t n)
{
    if (it->line > 0)
        snprintf(buf, n, "%s:%d: [%s] %s", p->file ? p->file : "(config)",
                 it->line, p->section, it->key);
    else
        snprintf(buf, n, "%s: [%s] %s (from --set)", p->file ? p->file : "(config)",
                 p->section, it->key);
    return buf;
}

int bct_params_double(bct_params *p, const char *key, double def,
                      double lo, double hi, double *out, bct_error *err)
{
    bct_param *it = find(p, key);
    char w[512];
    if (!it) {
        *out = def;
        return 0;
    }
    char *end;
    errno = 0;
    double v = strtod(it->value, &end);
    while (*end == ' ' || *end == '\t')
        end++;
    if (end == it->value || *end || errno || !isfinite(v))
        return bct_error_set(err, "%s: '%s' is not a number", where(p, it, w, sizeof w), it->value);
    if (v < lo || v > hi)
        return bct_error_set(err, "%s = %g is out of range [%g, %g]",
                             where(p, it, w, sizeof w), v, lo, hi);
    *out = v;
    return 0;
}

int bct_params_int(bct_params *p, const char *key, long def,
                   long lo, long hi, long *out, bct_error *err)
{
    bct_param *it = find(p, key);
    char w[512];
    if (!it) {
        *out = def;
        return 0;
    }
    char *end;
    errno = 0;
    long v = strtol(it->value, &end, 10);
    while (*end == ' ' || *end == '\t')
        end++;
    if (end == it->value || *end || errno)
        return bct_error_set(err, "%s: '%s' is not an integer", where(p, it, w, sizeof w), it->value);
    if (v < lo || v > hi)
        return bct_error_set(err, "%s = %ld is out of range [%ld, %ld]",
                             where(p, it, w, sizeof w), v, lo, hi);
    *out = v;
    return 0;
}

int bct_params_bool(bct_params *p, const char *key, int def, int *out, bct_error *err)
{
    static const char *const choices[] = {"no", "yes", "false", "true", "off", "on", "0", "1", NULL};
    int c;
    if (bct_params_choice(p, key, def ? "yes" : "no", choices, &c, err))
        return -1;
    *out = c % 2;
    return 0;
}

int bct_params_string(bct_params *p, const char *key, const char *def,
                      const char **out, bct_error *err)
{
    bct_param *it = find(p, key);
    *out = it ? it->value : def;
    return 0;
}

int bct_params_choice(bct_params *p, const char *key, const char *def,
                      const char *const *choices, int *out, bct_error *err)
{
    bct_param *it = find(p, key);
    const char *v = it ? it->value : def;
    char list[512] = "", w[512];
    for (int i = 0; choices[i]; i++) {
        if (strcasecmp(v, choices[i]) == 0) {
            *out = i;
            return 0;
        }
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", i ? ", " : "", choices[i]);
    }
    if (!it)
        return bct_error_set(err, "[%s] %s: default '%s' is not one of %s", p->section, key, v, list);
    return bct_error_set(err, "%s = '%s' is not one of: %s", where(p, it, w, sizeof w), v, list);
}

int bct_params_check_unused(const bct_params *p, bct_error *err)
{
    char w[512];
    for (size_t i = 0; i < p->n; i++)
        if (!p->items[i].used)
            return bct_error_set(err, "%s: unknown key", where(p, &p->items[i], w, sizeof w));
    return 0;
}

bct_params *bct_params_create(const char *file, const char *section,
                              const char *const *kv, size_t n)
{
    bct_params *p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    p->file = strdup(file ? file : "(built-in)");
    p->section = strdup(section ? section : "");
    for (size_t i = 0; i < n; i++) {
        const char *eq = strchr(kv[i], '=');
        if (!eq)
            continue;
        char *key = strndup(kv[i], (size_t)(eq - kv[i]));
        bct_params_set(p, key, eq + 1, 0);
        free(key);
    }
    return p;
}

int bct_params_set(bct_params *p, const char *key, const char *value, int line)
{
    for (size_t i = 0; i < p->n; i++)
        if (strcmp(p->items[i].key, key) == 0) {
            free(p->items[i].value);
            p->items[i].value = strdup(value);
            p->items[i].line = line;
            return 0;
        }
    bct_param *items = realloc(p->items, (p->n + 1) * sizeof *items);
    if (!items)
        return -1;
    p->items = items;
    p->items[p->n++] = (bct_param){strdup(key), strdup(value), line, 0};
    return 0;
}

void bct_params_destroy(bct_params *p)
{
    if (!p)
        return;
    for (size_t i = 0; i < p->n; i++) {
        free(p->items[i].key);
        free(p->items[i].value);
    }
    free(p->items);
    free((char *)p->file);
    free((char *)p->section);
    free(p);
}
