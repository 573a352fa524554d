/* cli.c - argument helpers of the fitting tools (cli.h). */
#include "cli.h"

#include "model.h"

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

void cli_setup_entries(fit_setup *s, char ***sets, GOptionEntry *e)
{
    const GOptionEntry setup[CLI_SETUP_NOPTS] = {
        {"config", 'c', 0, G_OPTION_ARG_FILENAME, &s->config, NULL, NULL},
        {"set", 's', 0, G_OPTION_ARG_FILENAME_ARRAY, sets, NULL, NULL},
        {"lattice", 0, 0, G_OPTION_ARG_INT, &s->lattice, NULL, NULL},
        {"seeds", 0, 0, G_OPTION_ARG_INT, &s->seeds, NULL, NULL},
        {"first-seed", 0, 0, G_OPTION_ARG_INT, &s->seed0, NULL, NULL},
        {"from-surgery", 0, 0, G_OPTION_ARG_NONE, &s->from_surgery, NULL, NULL},
        {"volume-error", 0, 0, G_OPTION_ARG_DOUBLE, &s->volume_error, NULL, NULL},
        {"mech-voxel-mm", 0, 0, G_OPTION_ARG_DOUBLE, &s->mech_voxel_mm, NULL, NULL},
    };
    memcpy(e, setup, sizeof setup);
    if (!s->seed0)
        s->seed0 = 1; /* what 0 means (model.h), so that a given 0 is refused */
    if (!s->mech_voxel_mm)
        s->mech_voxel_mm = FIT_MECH_VOXEL_MM; /* a given 0: the config's own mesh */
}

static int int_in(const bct_cli *cli, const char *opt, int v, int lo, int hi, int zero_ok)
{
    if ((v < lo || v > hi) && !(zero_ok && v == 0))
        return bct_cli_error(cli, "%s %d: an integer in %d..%d%s", opt, v, lo, hi, zero_ok ? " or 0" : "");
    return 0;
}

int cli_setup_finish(const bct_cli *cli, fit_setup *s, char **sets)
{
    s->over = (const char *const *)sets;
    s->nover = sets ? (int)g_strv_length(sets) : 0;
    if (s->volume_error < 0 || s->volume_error > 1)
        return bct_cli_error(cli, "--volume-error %g: a fraction of the volume in (0, 1] (0.12 = 12%%)",
                             s->volume_error);
    if (int_in(cli, "--lattice", s->lattice, 8, 1000, 1) || int_in(cli, "--seeds", s->seeds, 1, 1000, 0) ||
        int_in(cli, "--first-seed", s->seed0, 1, 1000000000, 0))
        return BCT_CLI_USAGE;
    if (s->mech_voxel_mm != 0 && !(s->mech_voxel_mm >= 0.5 && s->mech_voxel_mm <= 50)) {
        bct_cli_error(cli, "--mech-voxel-mm %g: mm in 0.5..50, or 0 for the config's mesh", s->mech_voxel_mm);
        return BCT_CLI_USAGE;
    }
    return 0;
}
