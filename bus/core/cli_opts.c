/* cli_opts.c - GOptionContext glue shared by every bct tool (cli_opts.h). */
#include "cli_opts.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "bct_version.h"

/* Strings GLib allocated for options, operand arrays and kept callback
 * values: owned here, freed at exit (so that leak checkers see none). */
static GPtrArray *kept;

static void free_kept(void)
{
    if (kept)
        g_ptr_array_free(kept, TRUE);
    kept = NULL;
}

static void keep(void *p)
{
    if (!kept) {
        kept = g_ptr_array_new_with_free_func(g_free);
        atexit(free_kept);
    }
    g_ptr_array_add(kept, p);
}

const char *bct_cli_keep(const char *value)
{
    char *copy = g_strdup(value);
    keep(copy);
    return copy;
}

static GQuark cli_error_quark(void)
{
    return g_quark_from_static_string("bct-cli-error");
}

gboolean bct_cli_bad_value(GError **error, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *msg = g_strdup_vprintf(fmt, ap);
    va_end(ap);
    g_set_error_literal(error, cli_error_quark(), 0, msg);
    g_free(msg);
    return FALSE;
}

void bct_cli_print_version(const char *name, FILE *f)
{
    fprintf(f, "%s %s (commit %s)\n", name, BCT_VERSION, BCT_GIT_COMMIT);
}

static void print_usage(const bct_cli *cli, FILE *f)
{
    if (cli->usage)
        cli->usage(f);
    else if (cli->usage_text)
        fputs(cli->usage_text, f);
}

/* The usage's synopsis (its "usage:" line and the indented lines that go
 * on with it) and where the rest is: the error stays in view above it. */
static void print_synopsis(const bct_cli *cli, FILE *f)
{
    char *text = NULL;
    size_t n = 0;
    FILE *m = open_memstream(&text, &n);
    if (m) {
        print_usage(cli, m);
        fclose(m);
    }
    const char *start = text ? strstr(text, "usage:") : NULL;
    if (start) {
        const char *end = strchr(start, '\n');
        while (end && end[1] == ' ')
            end = strchr(end + 1, '\n');
        fprintf(f, "%.*s\n", end ? (int)(end - start) : (int)strlen(start), start);
    }
    fprintf(f, "(%s --help: all of its usage, with an example)\n", cli->name);
    free(text);
}

int bct_cli_error(const bct_cli *cli, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", cli->name);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    print_synopsis(cli, stderr);
    return BCT_CLI_USAGE;
}

/* GLib's message in our words: "unknown option --bogus" (without a value
 * given as --bogus=1), "missing argument for --set"; a callback's as it is. */
static int report(const bct_cli *cli, const GError *e)
{
    const char *msg = e->message, *unknown = "Unknown option ";
    if (e->domain == G_OPTION_ERROR && e->code == G_OPTION_ERROR_UNKNOWN_OPTION &&
        g_str_has_prefix(msg, unknown)) {
        const char *opt = msg + strlen(unknown);
        return bct_cli_error(cli, "unknown option %.*s", (int)strcspn(opt, "="), opt);
    }
    if (e->domain == G_OPTION_ERROR && g_ascii_isupper(msg[0]))
        return bct_cli_error(cli, "%c%s", g_ascii_tolower(msg[0]), msg + 1);
    return bct_cli_error(cli, "%s", msg);
}

/* Where a string or string-array option stores its value. */
static int stores_strings(const GOptionEntry *e)
{
    return e->arg == G_OPTION_ARG_STRING || e->arg == G_OPTION_ARG_FILENAME ||
           e->arg == G_OPTION_ARG_STRING_ARRAY || e->arg == G_OPTION_ARG_FILENAME_ARRAY;
}

static size_t count_entries(const GOptionEntry *e)
{
    size_t n = 0;
    while (e && e[n].long_name)
        n++;
    return n;
}

/* Takes ownership of what GLib stored: an entry's pointer that changed
 * during parsing is GLib's (an unchanged one is the tool's default). */
static void keep_values(const GOptionEntry *e, size_t n, void *const *before)
{
    for (size_t i = 0; i < n; i++) {
        if (!stores_strings(&e[i]))
            continue;
        void *now = *(void **)e[i].arg_data;
        if (!now || now == before[i])
            continue;
        if (e[i].arg == G_OPTION_ARG_STRING_ARRAY || e[i].arg == G_OPTION_ARG_FILENAME_ARRAY)
            for (char **s = now; *s; s++)
                keep(*s);
        keep(now);
    }
}

static GOptionContext *make_context(const bct_cli *cli, gboolean *help, gboolean *version)
{
    const GOptionEntry common[] = {
        {"help", 'h', 0, G_OPTION_ARG_NONE, help, "print the usage", NULL},
        {"version", 0, 0, G_OPTION_ARG_NONE, version, "print the version and commit", NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    GOptionContext *ctx = g_option_context_new(NULL);
    GOptionGroup *main_group = g_option_group_new(NULL, NULL, NULL, cli->data, NULL);
    if (cli->entries)
        g_option_group_add_entries(main_group, cli->entries);
    g_option_group_add_entries(main_group, common);
    g_option_context_set_main_group(ctx, main_group);
    g_option_context_set_help_enabled(ctx, FALSE); /* ours: the tool's own usage */
    g_option_context_set_strict_posix(ctx, cli->stop_at_operand != 0);
    return ctx;
}

int bct_cli_parse(const bct_cli *cli, int argc, char **argv, int *nops, char ***ops)
{
    gboolean help = FALSE, version = FALSE;
    size_t n = count_entries(cli->entries);
    void **before = g_new0(void *, n + 1);
    for (size_t i = 0; i < n; i++)
        if (stores_strings(&cli->entries[i]))
            before[i] = *(void **)cli->entries[i].arg_data;
    /* GLib wants a program name first and rearranges the array it parses. */
    int nargs = argc + 1;
    char **args = g_new0(char *, (size_t)argc + 2);
    args[0] = (char *)cli->name;
    memcpy(args + 1, argv, (size_t)argc * sizeof *args);
    keep(args);
    GOptionContext *ctx = make_context(cli, &help, &version);
    GError *err = NULL;
    int ok = g_option_context_parse(ctx, &nargs, &args, &err);
    g_option_context_free(ctx);
    keep_values(cli->entries, n, before);
    g_free(before);
    if (!ok) {
        int rc = report(cli, err);
        g_error_free(err);
        return rc;
    }
    if (help) {
        print_usage(cli, stdout);
        return 0;
    }
    if (version) {
        bct_cli_print_version(cli->name, stdout);
        return 0;
    }
    if (nargs - 1 < cli->min_operands)
        return bct_cli_error(cli, "%s needed", cli->operands);
    if (cli->max_operands >= 0 && nargs - 1 > cli->max_operands)
        return bct_cli_error(cli, "unexpected argument '%s'", args[1 + cli->max_operands]);
    *nops = nargs - 1;
    *ops = args + 1;
    return -1;
}

int bct_cli_append(const bct_cli *cli, const char *option, char **list, const char **out, int max, int *n)
{
    for (char **s = list; s && *s; s++) {
        if (*n == max)
            return bct_cli_error(cli, "more than %d %s", max, option);
        out[(*n)++] = *s;
    }
    return 0;
}
