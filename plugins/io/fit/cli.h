/* cli.h - argument helpers shared by bct-synth, bct-fit and bct-diagnose. */
#ifndef BCT_FIT_CLI_H
#define BCT_FIT_CLI_H

/* Parses "0,7,14.5" into a malloc'd array; returns the count, -1 on a bad list. */
int cli_doubles(const char *list, double **out);
/* atof with a check: the whole string is a number. Returns 0 or -1. */
int cli_number(const char *s, double *v);
/* Appends s to the growing list *v (count *n). */
void cli_push(const char ***v, int *n, const char *s);
/* Prints "bct-TOOL: message" to stderr and returns 2 (usage error). */
int cli_usage_error(const char *tool, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The start of every option loop: argv[*i] is an option; --help prints usage.
 * Returns 0 with *opt and *val set (*i advanced past the value), 1 after --help,
 * 2 on a missing value (message printed). */
int cli_option(const char *tool, const char *usage, int argc, char **argv, int *i, const char **opt,
               const char **val);

struct fit_setup;
/* The options of the model setup shared by bct fit and bct diagnose:
 * --config, --set, --lattice, --seeds, --first-seed. Returns 1 when opt was
 * one of them, 0 when not, 2 on a bad value (message printed). */
int cli_setup_option(const char *tool, const char *opt, const char *val, struct fit_setup *s);

#endif
