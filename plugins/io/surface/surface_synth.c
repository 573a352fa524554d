/* surface_synth.c - synthetic surface scans with a hidden cause, and the
 * `bct surface synth` tool (surface_synth.h). */
#include "surface_synth.h"

#include <glib.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_opts.h"

const char *const surface_cause_name[SURF_CAUSE_N] = {"none", "stiffness", "posture", "unloaded", "skin"};

int surface_cause_index(const char *name)
{
    for (int c = 0; c < SURF_CAUSE_N; c++)
        if (!strcmp(name, surface_cause_name[c]))
            return c;
    return -1;
}

void surface_synth_defaults(surface_synth_opts *o)
{
    memset(o, 0, sizeof *o);
    o->config = "examples/default.ini";
    o->scale = 1;
    o->posture = "supine";
    o->seed = 1;
    o->noise_mm = 1.5;
    o->min_y_mm = 20;
    o->points = 5000;
    o->rotate_deg = 10;
    o->shift_mm = 20;
}

/* The plugin's defaults of the two moduli (plugins/mechanics/fe_plugin.c,
 * read_materials), for configs that do not set them. */
#define SURF_MU_FAT_KPA 1.0
#define SURF_MU_GLAND_KPA 1.5
#define SURF_MU_SKIN_KPA 30.0

int surface_cause_overrides(const char *config, int cause, double scale, const char *posture, char buf[][128],
                            bct_error *err)
{
    if (cause == SURF_CAUSE_STIFFNESS) {
        double fat, gland;
        if (surface_fe_param(config, NULL, 0, "mu_fat_kPa", SURF_MU_FAT_KPA, &fat, err) ||
            surface_fe_param(config, NULL, 0, "mu_gland_kPa", SURF_MU_GLAND_KPA, &gland, err))
            return -1;
        snprintf(buf[0], 128, "mechanics.mu_fat_kPa=%.9g", scale * fat);
        snprintf(buf[1], 128, "mechanics.mu_gland_kPa=%.9g", scale * gland);
        return 2;
    }
    if (cause == SURF_CAUSE_SKIN) {
        double skin;
        if (surface_fe_param(config, NULL, 0, "mu_skin_kPa", SURF_MU_SKIN_KPA, &skin, err))
            return -1;
        snprintf(buf[0], 128, "mechanics.mu_skin_kPa=%.9g", scale * skin);
        return 1;
    }
    if (cause == SURF_CAUSE_POSTURE || cause == SURF_CAUSE_UNLOADED) {
        snprintf(buf[0], 128, "mechanics.%s=%s", cause == SURF_CAUSE_POSTURE ? "gravity_dir" : "imaged_posture",
                 posture);
        if (cause == SURF_CAUSE_POSTURE)
            return 1;
        /* 0.05 mm: well below the 1-2 mm a scanner resolves; fewer inverse
         * iteration solves than the plugin's 0.01 mm default. */
        snprintf(buf[1], 128, "mechanics.unload_tol_mm=0.05");
        return 2;
    }
    return 0;
}

/* A rotation of angle_deg about a uniformly random axis through c, then a
 * shift of length shift_mm in a uniformly random direction. */
static void random_rigid(gsl_rng *r, double angle_deg, double shift_mm, const double c[3], bct_rigid *T)
{
    double ax[3], dir[3];
    gsl_ran_dir_3d(r, &ax[0], &ax[1], &ax[2]);
    gsl_ran_dir_3d(r, &dir[0], &dir[1], &dir[2]);
    double a = angle_deg * M_PI / 180, w[3] = {a * ax[0], a * ax[1], a * ax[2]}, *R = T->R;
    bct_rotation_of(w, R);
    for (int i = 0; i < 3; i++)
        T->t[i] = c[i] + shift_mm * dir[i] - (R[3 * i] * c[0] + R[3 * i + 1] * c[1] + R[3 * i + 2] * c[2]);
}

/* The seen points of skin (y >= min_y), at most o->points of them drawn
 * without replacement, each moved along its normal by N(0, noise). */
static bct_cloud *observe(const bct_cloud *skin, const surface_synth_opts *o, gsl_rng *r, bct_error *err)
{
    bct_kdtree *t = bct_kdtree_create(skin, err);
    double *nrm = t ? bct_cloud_normals(skin, t, 12) : NULL;
    size_t *seen = malloc(skin->n * sizeof *seen), ns = 0;
    bct_cloud *scan = NULL;
    if (nrm && seen) {
        for (size_t i = 0; i < skin->n; i++)
            if (skin->xyz[3 * i + 1] >= o->min_y_mm)
                seen[ns++] = i;
        size_t m = o->points && o->points < ns ? o->points : ns;
        size_t *pick = malloc((m ? m : 1) * sizeof *pick);
        if (pick && m && (scan = bct_cloud_create(m))) {
            gsl_ran_choose(r, pick, m, seen, ns, sizeof *seen);
            for (size_t k = 0; k < m; k++) {
                double e = o->noise_mm > 0 ? gsl_ran_gaussian(r, o->noise_mm) : 0;
                for (int a = 0; a < 3; a++)
                    scan->xyz[3 * k + a] = skin->xyz[3 * pick[k] + a] + e * nrm[3 * pick[k] + a];
            }
        } else if (!m) {
            bct_error_set(err, "no skin point has y >= %g mm (the front the scan sees)", o->min_y_mm);
        }
        free(pick);
    }
    free(seen), free(nrm);
    bct_kdtree_destroy(t);
    return scan;
}

bct_cloud *surface_synth(const surface_synth_opts *o, bct_rigid *T, surface_fe_cost *cost, bct_error *err)
{
    char buf[4][128];
    const char *over[4];
    int n = surface_cause_overrides(o->config, o->cause, o->scale, o->posture, buf, err);
    if (n < 0)
        return NULL;
    for (int i = 0; i < n; i++)
        over[i] = buf[i];
    bct_cloud *skin = surface_fe_skin(o->config, over, n, cost, err), *scan = NULL;
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (skin && r) {
        gsl_rng_set(r, o->seed);
        scan = observe(skin, o, r, err);
    }
    if (scan) {
        double c[3] = {0, 0, 0};
        for (size_t i = 0; i < scan->n; i++)
            for (int a = 0; a < 3; a++)
                c[a] += scan->xyz[3 * i + a] / scan->n;
        bct_rigid M;
        random_rigid(r, o->rotate_deg, o->shift_mm, c, &M);
        for (size_t i = 0; i < scan->n; i++) {
            double x[3];
            bct_rigid_apply(&M, scan->xyz + 3 * i, x);
            memcpy(scan->xyz + 3 * i, x, sizeof x);
        }
        if (T)
            *T = M;
    }
    gsl_rng_free(r);
    bct_cloud_destroy(skin);
    return scan;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: bct surface synth OUT.ply [--config FILE] [--cause none|stiffness|skin|posture|unloaded]\n"
               "                         [--scale S] [--posture standing|supine|prone] [--seed N]\n"
               "                         [--noise-mm SD] [--min-y-mm Y] [--points N] [--rotate-deg A]\n"
               "                         [--shift-mm D] [--force]\n"
               "\n"
               "A synthetic surface scan of the pre-operative breast made by the FE model of\n"
               "FILE's [mechanics] section with a hidden cause: stiffness (mu_fat_kPa and\n"
               "mu_gland_kPa times S), skin (mu_skin_kPa times S), posture (the scan taken\n"
               "with gravity_dir = P), unloaded\n"
               "(the geometry was imaged under load in posture P: imaged_posture = P, then\n"
               "loaded in the config's posture) or none. Only the front is seen (y >= Y mm,\n"
               "not the chest wall), N skin nodes drawn without replacement, each moved along\n"
               "the skin normal by N(0, SD) mm, then the whole scan rotated by A degrees about\n"
               "a random axis through its centroid and shifted by D mm in a random direction;\n"
               "every draw from GSL's mt19937 seeded with N. Prints the misplacement.\n"
               "\n"
               "  --config FILE  mechanics config (examples/default.ini)\n"
               "  --cause C      the hidden cause (none)\n"
               "  --scale S      stiffness or skin modulus factor (2)\n"
               "  --posture P    posture of the cause (supine for posture, prone for unloaded)\n"
               "  --seed N       generator seed (1)\n"
               "  --noise-mm SD  sensor noise along the normal, mm (1.5)\n"
               "  --min-y-mm Y   the scan sees y >= Y, mm (20)\n"
               "  --points N     points at most (5000; 0: every seen node)\n"
               "  --rotate-deg A misplacement angle, degrees (10)\n"
               "  --shift-mm D   misplacement shift, mm (20)\n"
               "  --force        overwrite OUT.ply\n"
               "\nexample:\n  bct surface synth scan.ply --cause stiffness --scale 2 --seed 3\n"
               "  bct surface diagnose scan.ply --json diag.json\n");
}

int surface_synth_main(int argc, char **argv)
{
    surface_synth_opts o;
    surface_synth_defaults(&o);
    const char *cause = NULL, *posture = NULL, *config = NULL;
    double scale = 2;
    int seed = 1, points = 5000, force = 0;
    GOptionEntry entries[] = {
        {"config", 0, 0, G_OPTION_ARG_FILENAME, &config, "mechanics config", "FILE"},
        {"cause", 0, 0, G_OPTION_ARG_STRING, &cause, "hidden cause", "C"},
        {"scale", 0, 0, G_OPTION_ARG_DOUBLE, &scale, "stiffness factor", "S"},
        {"posture", 0, 0, G_OPTION_ARG_STRING, &posture, "posture of the cause", "P"},
        {"seed", 0, 0, G_OPTION_ARG_INT, &seed, "seed", "N"},
        {"noise-mm", 0, 0, G_OPTION_ARG_DOUBLE, &o.noise_mm, "noise sd, mm", "SD"},
        {"min-y-mm", 0, 0, G_OPTION_ARG_DOUBLE, &o.min_y_mm, "coverage, mm", "Y"},
        {"points", 0, 0, G_OPTION_ARG_INT, &points, "points at most", "N"},
        {"rotate-deg", 0, 0, G_OPTION_ARG_DOUBLE, &o.rotate_deg, "misplacement angle, deg", "A"},
        {"shift-mm", 0, 0, G_OPTION_ARG_DOUBLE, &o.shift_mm, "misplacement shift, mm", "D"},
        {"force", 0, 0, G_OPTION_ARG_NONE, &force, "overwrite", NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL}};
    bct_cli cli = {.name = "bct surface synth", .usage = usage, .entries = entries, .min_operands = 1,
                   .max_operands = 1, .operands = "OUT.ply"};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    o.cause = cause ? surface_cause_index(cause) : SURF_CAUSE_NONE;
    if (o.cause < 0)
        return bct_cli_error(&cli, "--cause %s: expected none, stiffness, skin, posture or unloaded", cause);
    posture = posture ? posture : o.cause == SURF_CAUSE_UNLOADED ? "prone" : "supine";
    if (strcmp(posture, "standing") && strcmp(posture, "supine") && strcmp(posture, "prone"))
        return bct_cli_error(&cli, "--posture %s: expected standing, supine or prone", posture);
    if (!(scale > 0.05 && scale < 20))
        return bct_cli_error(&cli, "--scale %g: expected 0.05..20", scale);
    if (!(o.noise_mm >= 0 && o.noise_mm < 50) || points < 0 || seed < 0)
        return bct_cli_error(&cli, "--noise-mm 0..50, --points and --seed >= 0");
    if (!force && g_file_test(ops[0], G_FILE_TEST_EXISTS))
        return bct_cli_error(&cli, "%s exists (--force to overwrite)", ops[0]);
    o.config = config ? config : o.config;
    o.posture = posture, o.scale = scale, o.seed = (unsigned long)seed, o.points = (size_t)points;
    bct_error err = {0};
    bct_rigid T;
    surface_fe_cost cost = {0};
    bct_cloud *scan = surface_synth(&o, &T, &cost, &err);
    if (!scan) {
        fprintf(stderr, "bct surface synth: %s\n", err.msg);
        return strstr(err.msg, o.config) ? 2 : 1;
    }
    char comment[512];
    snprintf(comment, sizeof comment, "bct surface synth: cause %s, %zu points, noise %g mm, seed %d; mm", cause ? cause : "none",
             scan->n, o.noise_mm, seed);
    rc = bct_cloud_write_ply(ops[0], scan, NULL, 1, comment, &err) ? 1 : 0;
    if (rc)
        fprintf(stderr, "bct surface synth: %s\n", err.msg);
    else
        printf("%s: %zu points (%s), FE %d run, %.2f s\nmisplacement (model -> scan): rotation %.3f deg, "
               "translation (%.3f, %.3f, %.3f) mm\n", ops[0], scan->n, surface_cause_name[o.cause], cost.runs,
               cost.seconds, bct_rigid_angle_deg(&T), T.t[0], T.t[1], T.t[2]);
    bct_cloud_destroy(scan);
    return rc;
}
