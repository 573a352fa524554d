/* cli_opts.h - the command line of every bct tool, on GLib's option parser
 * (GOptionContext): --opt=value and --opt value, -h/--help printing the
 * tool's own usage, --version, and one wording and one exit code for every
 * usage error ("bct-plot: unknown option --bogus", exit 2). */
#ifndef BCT_CLI_OPTS_H
#define BCT_CLI_OPTS_H

#include <glib.h>
#include <stdio.h>

/* Exit code of a usage error (unknown option, missing or bad value). */
#define BCT_CLI_USAGE 2

/* One tool's command line. */
typedef struct bct_cli {
    const char *name;               /* in messages and --version: "bct run", "bct-plot" */
    void (*usage)(FILE *f);         /* prints the usage, ending with an example */
    const char *usage_text;         /* or the usage as one text (when usage is NULL) */
    const GOptionEntry *entries;    /* the tool's options, {NULL}-terminated; -h and
                                     * --version are added here. Strings are
                                     * G_OPTION_ARG_FILENAME(_ARRAY): the bytes as
                                     * given, no charset conversion (no tool sets a
                                     * locale, and a path need not be UTF-8) */
    void *data;                     /* user_data of G_OPTION_ARG_CALLBACK entries */
    int min_operands;               /* fewer are a usage error: "NAME: OPERANDS needed" */
    int max_operands;               /* more are a usage error; -1: any number */
    const char *operands;           /* what they are, for that message: "RECORD" */
    int stop_at_operand;            /* options end at the first operand (bct COMMAND ...) */
} bct_cli;

/* Parses the arguments argv[0..argc-1] (those after the program's or the
 * command's name; argv itself is not changed). Returns -1 when the tool goes
 * on: *nops and *ops hold the operands, in order, and every string option's
 * value is in its arg_data. Both stay valid until exit: this module owns
 * them and frees them at exit. Otherwise returns the code the tool exits
 * with: 0 after printing the usage (-h, --help) or the version (--version)
 * on stdout; BCT_CLI_USAGE after "NAME: what is wrong" and the usage's
 * synopsis on stderr, for an unknown option, a missing or bad value, fewer
 * operands than min_operands or more than max_operands. An error that a
 * callback sets is printed as its message says. */
int bct_cli_parse(const bct_cli *cli, int argc, char **argv, int *nops, char ***ops);

/* Appends the strings of list (a repeatable option's value, may be NULL)
 * to out[*n ..], at most max in all. 0, or BCT_CLI_USAGE after "NAME: more
 * than MAX OPTION". */
int bct_cli_append(const bct_cli *cli, const char *option, char **list, const char **out, int max, int *n);

/* A usage error found after parsing ("two records needed"): "NAME: message"
 * and the usage's synopsis (its "usage:" lines) on stderr. Returns
 * BCT_CLI_USAGE. */
int bct_cli_error(const bct_cli *cli, const char *fmt, ...) G_GNUC_PRINTF(2, 3);

/* For a G_OPTION_ARG_CALLBACK's bad value: sets *error to the message that
 * bct_cli_parse prints after "NAME: ". Returns FALSE, the callback's result. */
gboolean bct_cli_bad_value(GError **error, const char *fmt, ...) G_GNUC_PRINTF(2, 3);

/* A copy of a callback's value (GLib frees the value after the callback),
 * owned by this module until exit. */
const char *bct_cli_keep(const char *value);

/* The version line: "NAME VERSION (commit COMMIT)". */
void bct_cli_print_version(const char *name, FILE *f);

#endif
