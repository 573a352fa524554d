/* bench_surface_diag.c - the confusion table of `bct surface diagnose`
 * (issue 12): synthetic scans made by the FE model with a hidden cause
 * (none; stiffness x 0.5, 0.7, 1.6; posture supine, prone; imaged prone or
 * supine; skin modulus x 0.5, 0.7, 1.6), seen from the front only, with sensor noise and a random rigid
 * misplacement, each diagnosed from scratch. Prints per scan the named
 * cause, its estimate, the RMS before and after and the cost; then the
 * table hidden x named. Never fails.
 * usage: bench_surface_diag CONFIG NOISE_MM SEEDS [WORKDIR] */
#include <glib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "surface_diagnose.h"

static const double scales[3] = {0.5, 0.7, 1.6};
static const char *const post[3] = {"supine", "prone", "supine"};
static const char *const imaged[3] = {"prone", "supine", "prone"};

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: bench_surface_diag CONFIG NOISE_MM SEEDS [WORKDIR]\n");
        return 2;
    }
    const char *work = argc > 4 ? argv[4] : "bench_surface_diag";
    double noise = atof(argv[2]);
    int seeds = atoi(argv[3]), table[SURF_CAUSE_N][SURF_CAUSE_N] = {{0}};
    g_mkdir_with_parents(work, 0755);
    printf("config %s, noise %.2f mm, %d seeds per hidden cause; front only (y >= 20 mm), 10 deg / 20 mm "
           "misplacement\n", argv[1], noise, seeds);
    printf("%-10s %-7s %4s | %-10s %-9s %9s %9s %9s %6s %8s\n", "hidden", "value", "seed", "named", "value",
           "RMS0 (mm)", "RMS1 (mm)", "noise(mm)", "runs", "time (s)");
    for (int cause = 0; cause < SURF_CAUSE_N; cause++)
        for (int s = 1; s <= seeds; s++) {
            surface_synth_opts o;
            surface_synth_defaults(&o);
            o.config = argv[1], o.cause = cause, o.noise_mm = noise, o.seed = (unsigned long)(100 + s);
            o.scale = scales[(s - 1) % 3];
            o.posture = cause == SURF_CAUSE_UNLOADED ? imaged[(s - 1) % 3] : post[(s - 1) % 3];
            bct_error err = {0};
            bct_cloud *scan = surface_synth(&o, NULL, NULL, &err);
            char path[4096], val[32];
            snprintf(path, sizeof path, "%s/scan_%s_%d.ply", work, surface_cause_name[cause], s);
            if (!scan || bct_cloud_write_ply(path, scan, NULL, 1, "bench", &err)) {
                fprintf(stderr, "bench_surface_diag: %s\n", err.msg);
                return 1;
            }
            bct_cloud_destroy(scan);
            surf_opts so;
            surface_diagnose_defaults(&so);
            so.config = argv[1], so.scan = path;
            surf_report rep;
            if (surface_diagnose_run(&so, &rep, &err)) {
                fprintf(stderr, "bench_surface_diag: %s\n", err.msg);
                return 1;
            }
            int runs = 0;
            for (int k = 0; k < SURF_CAUSE_N; k++)
                runs += rep.c[k].runs;
            if (cause == SURF_CAUSE_STIFFNESS || cause == SURF_CAUSE_SKIN)
                snprintf(val, sizeof val, "%.2f", o.scale);
            else
                snprintf(val, sizeof val, "%s", cause ? o.posture : "-");
            printf("%-10s %-7s %4d | %-10s %-9s %9.3f %9.3f %9.3f %6d %8.1f\n", surface_cause_name[cause], val, s,
                   surface_cause_name[rep.selected], rep.c[rep.selected].value, rep.c[0].rms_mm,
                   rep.c[rep.selected].rms_mm, rep.noise_mm, runs, rep.seconds);
            fflush(stdout);
            table[cause][rep.selected]++;
        }
    printf("\nconfusion (rows hidden, columns named), %d scans each:\n%-10s", seeds, "");
    for (int k = 0; k < SURF_CAUSE_N; k++)
        printf(" %10s", surface_cause_name[k]);
    printf("\n");
    for (int c = 0; c < SURF_CAUSE_N; c++) {
        printf("%-10s", surface_cause_name[c]);
        for (int k = 0; k < SURF_CAUSE_N; k++)
            printf(" %10d", table[c][k]);
        printf("\n");
    }
    return 0;
}
