/* test_surface_diag.c - surface scans made by the FE model (issue 12, tests
 * that hide an effect), on tests/surface/small.ini (8 mm voxels):
 *   icp        a noise-free front-only scan, rigidly misplaced by 15 deg and
 *              25 mm: ICP recovers the transform within 1 deg and 1 mm;
 *   none, stiffness, skin, posture, unloaded
 *              a scan with that hidden cause, 1 mm noise, misplaced by 10 deg
 *              and 20 mm: diagnose names it and recovers its parameter;
 *   skinsoft   a softer skin (x0.5) at 1.5 mm noise: named, or the report
 *              says that stiffness and skin are not told apart.
 * Run as: test_surface_diag CONFIG WORKDIR CASE. */
#include <glib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "surface_diagnose.h"

int check_failures;

/* Angle (deg) and translation (mm) of the composition A after B: the
 * identity when A undoes B. */
static void residual_motion(const bct_rigid *A, const bct_rigid *B, double *deg, double *mm)
{
    bct_rigid C;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            C.R[3 * i + j] = 0;
            for (int k = 0; k < 3; k++)
                C.R[3 * i + j] += A->R[3 * i + k] * B->R[3 * k + j];
        }
        C.t[i] = A->t[i];
        for (int k = 0; k < 3; k++)
            C.t[i] += A->R[3 * i + k] * B->t[k];
    }
    *deg = bct_rigid_angle_deg(&C);
    *mm = sqrt(C.t[0] * C.t[0] + C.t[1] * C.t[1] + C.t[2] * C.t[2]);
}

/* The scan's points are where the model's skin is, so the misfit of the
 * recovered transform is measured at them: the largest distance between a
 * point moved by (recovered o applied) and itself, over the scan's extent.
 * Reported with the transform's own translation, which for a rotation
 * about a distant origin mixes in the angle. */
static int icp_case(const char *config, double noise, double max_deg, double max_mm)
{
    surface_synth_opts o;
    surface_synth_defaults(&o);
    o.config = config, o.noise_mm = noise, o.rotate_deg = 15, o.shift_mm = 25, o.seed = 11, o.points = 0;
    bct_error err = {0};
    bct_rigid M;
    bct_cloud *scan = surface_synth(&o, &M, NULL, &err), *skin = surface_fe_skin(config, NULL, 0, NULL, &err);
    CHECK(scan && skin, "%s", err.msg);
    if (!scan || !skin)
        return 1;
    bct_kdtree *t = bct_kdtree_create(skin, &err);
    double *nrm = bct_cloud_normals(skin, t, 12);
    bct_icp_opts io;
    bct_icp_defaults(&io);
    bct_icp_result r;
    CHECK(bct_icp(skin, nrm, t, scan, &io, &r, &err) == 0, "%s", err.msg);
    double deg, mm, worst = 0;
    residual_motion(&r.T, &M, &deg, &mm);
    for (size_t i = 0; i < scan->n; i++) { /* back in the model frame: how far from where it was */
        double p[3], q[3];
        bct_rigid_apply(&r.T, scan->xyz + 3 * i, p);
        bct_rigid inv; /* M^-1 p0 = p0 for the original point p0 = M^-1 scan_i */
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                inv.R[3 * a + b] = M.R[3 * b + a];
        for (int a = 0; a < 3; a++)
            inv.t[a] = -(inv.R[3 * a] * M.t[0] + inv.R[3 * a + 1] * M.t[1] + inv.R[3 * a + 2] * M.t[2]);
        bct_rigid_apply(&inv, scan->xyz + 3 * i, q);
        worst = fmax(worst, sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                 (p[2] - q[2]) * (p[2] - q[2])));
    }
    printf("icp, noise %.1f mm: %zu scan points, %d iterations, residual %.4f mm; recovered o applied: %.4f deg, "
           "%.4f mm; largest point error %.4f mm\n", noise, scan->n, r.iterations, r.rms_mm, deg, mm, worst);
    CHECK(deg < max_deg, "rotation off by %.3f deg", deg);
    CHECK(mm < max_mm && worst < max_mm, "translation off by %.3f mm (points by up to %.3f mm)", mm, worst);
    free(nrm);
    bct_kdtree_destroy(t);
    bct_cloud_destroy(scan), bct_cloud_destroy(skin);
    return 0;
}

/* Noise-free: within 1 deg and 1 mm (the bar; the scan's points
 * are model nodes, so ICP finds the transform to round-off). With 1.5 mm
 * of noise on only 425 points (8 mm voxels): within 2 deg and 2 mm
 * (measured 1.04 deg, 0.24 mm at the origin, 1.53 mm at the farthest scan
 * point, seed 11). */
static int test_icp(const char *config)
{
    return icp_case(config, 0, 1, 1) | icp_case(config, 1.5, 2, 2);
}

/* Makes the scan o describes and writes it to WORK/scan_NAME.ply, whose
 * path goes to path; 0, or 1 after a failed check. */
static int write_scan(const surface_synth_opts *o, const char *work, const char *name, char *path, size_t n)
{
    bct_error err = {0};
    bct_cloud *scan = surface_synth(o, NULL, NULL, &err);
    CHECK(scan, "%s", err.msg);
    if (!scan)
        return 1;
    snprintf(path, n, "%s/scan_%s.ply", work, name);
    int rc = bct_cloud_write_ply(path, scan, NULL, 1, "test", &err);
    CHECK(rc == 0, "%s", err.msg);
    bct_cloud_destroy(scan);
    return rc != 0;
}

/* Hidden cause, its parameter; the named cause and the estimate. */
static int test_cause(const char *config, const char *work, int cause)
{
    surface_synth_opts o;
    surface_synth_defaults(&o);
    o.config = config, o.cause = cause, o.noise_mm = 1, o.seed = 5;
    /* The skin: a stiffer one (x2), whose effect on the sag at these 8 mm
     * voxels (the layer's modulus scaled by 2/8) stands above 1 mm noise. */
    o.scale = cause == SURF_CAUSE_SKIN ? 2.0 : 0.5, o.posture = cause == SURF_CAUSE_UNLOADED ? "prone" : "supine";
    bct_error err = {0};
    char path[4096];
    if (write_scan(&o, work, surface_cause_name[cause], path, sizeof path))
        return 1;
    surf_opts so;
    surface_diagnose_defaults(&so);
    so.config = config, so.scan = path;
    surf_report rep;
    CHECK(surface_diagnose_run(&so, &rep, &err) == 0, "%s", err.msg);
    surface_diagnose_print(&rep, stdout);
    CHECK(rep.selected == cause, "hidden %s, named %s", surface_cause_name[cause], surface_cause_name[rep.selected]);
    const surf_cand *c = &rep.c[rep.selected];
    /* The noise is estimated, not read: the named model's RMS, within 10%
     * of the 1 mm drawn (425 points: its own sampling error is 3.4%). */
    CHECK(fabs(rep.noise_mm - 1) < 0.1, "noise estimate %.3f mm for 1 mm", rep.noise_mm);
    if (cause == SURF_CAUSE_STIFFNESS || cause == SURF_CAUSE_SKIN) {
        /* 10%: about three times the white-noise standard error bct prints
         * (2%), which understates the error of correlated residuals; measured
         * 5.5% off at seed 5, 0.8-7% over the bench's seeds at 1.5 mm noise
         * (README, Surface validation). */
        /* The skin's: 20%. Measured 14% off for x2 hidden here (2.283,
         * white-noise SE 1.8%) and 16% for x0.5 (0.579, SE 5.4%): a stiffer
         * skin and stiffer fat and gland lower the sag alike (stiffness
         * x1.485 fits this scan to 1.007 mm against the skin's 0.986), so
         * part of the skin's effect goes to the wrong modulus and to the
         * registration, and the skin modulus is the less well told of the
         * two. */
        double s = exp(c->theta), tol = cause == SURF_CAUSE_SKIN ? 0.2 : 0.1;
        CHECK(fabs(s / o.scale - 1) < tol, "%s scale %.4f for %.2f (tolerance %.0f%%)", surface_cause_name[cause], s,
              o.scale, 100 * tol);
    }
    if (cause == SURF_CAUSE_POSTURE || cause == SURF_CAUSE_UNLOADED)
        CHECK(!strcmp(c->value, o.posture), "posture %s for %s", c->value, o.posture);
    if (cause != SURF_CAUSE_NONE)
        CHECK(c->held_rms_mm < rep.c[SURF_CAUSE_NONE].held_rms_mm, "held out %.3f mm, baseline %.3f mm",
              c->held_rms_mm, rep.c[SURF_CAUSE_NONE].held_rms_mm);
    snprintf(path, sizeof path, "%s/extended_%s.ini", work, surface_cause_name[cause]);
    CHECK(surface_diagnose_config(&rep, rep.selected, path, &err) == 0, "%s", err.msg);
    gchar *text = NULL;
    g_file_get_contents(path, &text, NULL, NULL);
    for (int i = 0; i < c->nover && text; i++) {
        const char *kv = strchr(c->over[i], '.') + 1; /* "key=value" of [mechanics] */
        char want[160];
        snprintf(want, sizeof want, "%.*s", (int)(strchr(kv, '=') - kv), kv);
        CHECK(strstr(text, want), "%s lacks %s", path, want);
    }
    g_free(text);
    snprintf(path, sizeof path, "%s/diag_%s.json", work, surface_cause_name[cause]);
    CHECK(surface_diagnose_json(&rep, path, "extended.ini", &err) == 0, "%s", err.msg);
    return 0;
}

/* A softer skin (x0.5, 1.5 mm noise, seed 101 of bench_surface_diag) deepens
 * the sag as softer fat and gland do. There the skin fitted 0.46 with the
 * best AICc and held-out RMS but uneven fold gains (t 1.19), and stiffness
 * (t 2.17) was named without a word about the skin. Either the skin is
 * named, or the report says the two are not told apart: never a silent
 * wrong answer. */
static int test_skin_or_rival(const char *config, const char *work)
{
    surface_synth_opts o;
    surface_synth_defaults(&o);
    o.config = config, o.cause = SURF_CAUSE_SKIN, o.noise_mm = 1.5, o.seed = 101, o.scale = 0.5;
    bct_error err = {0};
    char path[4096];
    if (write_scan(&o, work, "skinsoft", path, sizeof path))
        return 1;
    surf_opts so;
    surface_diagnose_defaults(&so);
    so.config = config, so.scan = path;
    so.candidates = 1u << SURF_CAUSE_STIFFNESS | 1u << SURF_CAUSE_SKIN;
    surf_report rep;
    CHECK(surface_diagnose_run(&so, &rep, &err) == 0, "%s", err.msg);
    surface_diagnose_print(&rep, stdout);
    CHECK(rep.selected == SURF_CAUSE_SKIN || (rep.selected == SURF_CAUSE_STIFFNESS && rep.apart[SURF_CAUSE_SKIN]),
          "hidden skin x0.5: named %s, skin %s", surface_cause_name[rep.selected],
          rep.apart[SURF_CAUSE_SKIN] ? "not told apart" : "not reported as a rival");
    CHECK(rep.c[SURF_CAUSE_SKIN].tried && fabs(exp(rep.c[SURF_CAUSE_SKIN].theta) / 0.5 - 1) < 0.2,
          "skin scale %.4f for 0.5 (tolerance 20%%)", exp(rep.c[SURF_CAUSE_SKIN].theta));
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: test_surface_diag CONFIG WORKDIR icp|none|stiffness|skin|posture|unloaded|skinsoft\n");
        return 2;
    }
    g_mkdir_with_parents(argv[2], 0755);
    int c = surface_cause_index(argv[3]);
    if (!strcmp(argv[3], "icp"))
        test_icp(argv[1]);
    else if (!strcmp(argv[3], "skinsoft"))
        test_skin_or_rival(argv[1], argv[2]);
    else if (c >= 0)
        test_cause(argv[1], argv[2], c);
    else
        return fprintf(stderr, "unknown case %s\n", argv[3]), 2;
    printf("%s: %d failure(s)\n", argv[3], check_failures);
    return check_failures ? 1 : 0;
}
