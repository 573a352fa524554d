/* cli.h - argument helpers shared by bct-synth, bct-fit and bct-diagnose
 * (options parsed by cli_opts.h). */
#ifndef BCT_FIT_CLI_H
#define BCT_FIT_CLI_H

#include "cli_opts.h"

/* Parses "0,7,14.5" into a malloc'd array; returns the count, -1 on a bad list. */
int cli_doubles(const char *list, double **out);
/* atof with a check: the whole string is a number. Returns 0 or -1. */
int cli_number(const char *s, double *v);

struct fit_setup;
/* The options of the model setup shared by bct fit and bct diagnose, as
 * e[0 .. CLI_SETUP_NOPTS-1]: --config/-c and --lattice, --seeds, --first-seed,
 * --from-surgery, --volume-error, --mech-voxel-mm (default FIT_MECH_VOXEL_MM; 0 = the
 * config's mesh) into s, --set/-s (repeatable) into *sets. An s->seed0 of 0 becomes 1, what
 * it means, so that --first-seed 0 is refused. */
#define CLI_SETUP_NOPTS 8
/* The --help lines of --from-surgery and --volume-error, which bct fit
 * and bct diagnose share (a string literal, for their usage texts). */
#define CLI_SURGERY_HELP \
    "  --from-surgery   days count from surgery and the first visit is weeks\n" \
    "                   after it (a planning CT): the initial volume is fitted\n" \
    "                   too (volumes only; no contraction, seroma or us_bias)\n" \
    "  --volume-error F the volumes' measurement sd is F x the volume, a\n" \
    "                   published error (0.12: CT contouring, Yang et al. 2010),\n" \
    "                   instead of the estimate from the residuals\n"

void cli_setup_entries(struct fit_setup *s, char ***sets, GOptionEntry *e);
/* After parsing: checks the ranges of s's numbers and points s at the --set
 * list sets (owned by cli_opts). 0, or BCT_CLI_USAGE after a message. */
int cli_setup_finish(const bct_cli *cli, struct fit_setup *s, char **sets);

#endif
