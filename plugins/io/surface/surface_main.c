/* surface_main.c - bct-surface (`bct surface compare`): a surface scan
 * against the model's skin. Registers the scan without markers (principal
 * axes, then point-to-plane ICP on FLANN's k-d tree), prints the transform,
 * the iterations and the residual, and the signed distance of every scan
 * point to the model along the model's normals (mean, RMS, max); draws it in
 * three views and writes the coloured scan as PLY (ParaView, CloudCompare). */
#include <cairo.h>
#include <fontconfig/fontconfig.h>
#include <glib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_opts.h"
#include "plot_axes.h"
#include "record.h"
#include "register.h"
#include "surface_diagnose.h"
#include "surface_plot.h"
#include "surface_synth.h"

typedef struct opts {
    const char *state, *scan_state, *init, *out; /* from the command line: owned by cli_opts until exit */
    int max_iter, force, no_icp;
} opts;

static const char *USAGE_EXAMPLE =
    "MODEL is the model's skin: a bct record (.h5; the skin of its last outcome step)\n"
    "or a point cloud; SCAN the measured surface: PLY (ASCII or binary) or XYZ text,\n"
    "or a record (a synthetic scan: its skin, --scan-state).\n"
    "Both in mm.\n\nexample:\n"
    "  bct surface compare out/default-1.h5 scan.ply --state preop --out out/surface";

/* The skin of a record's last outcome step, healed or pre-op positions. */
static bct_cloud *record_skin(const char *path, int preop, bct_error *err)
{
    bct_record_reader *rd = bct_record_open(path, err);
    if (!rd)
        return NULL;
    size_t ns;
    const int32_t *steps = bct_record_reader_outcome_steps(rd, &ns);
    float *skin = NULL;
    int32_t n = 0;
    bct_cloud *c = NULL;
    if (!ns)
        bct_error_set(err, "%s: no outcome (the skin is written by the mechanics plugin)", path);
    else if (bct_record_reader_outcome_skin(rd, steps[ns - 1], &skin, &n, err) == 1 &&
             (c = bct_cloud_create((size_t)n)))
        for (int32_t i = 0; i < n; i++)
            for (int a = 0; a < 3; a++)
                c->xyz[3 * i + a] = skin[(size_t)i * BCT_SKIN_STRIDE + (preop ? 0 : 3) + a];
    if (ns)
        fprintf(stderr, "%s: %s skin of step %d: %d points\n", path, preop ? "pre-operative" : "healed",
                (int)steps[ns - 1], (int)n);
    free(skin);
    bct_record_reader_close(rd);
    return c;
}

static bct_cloud *read_model(const char *path, int preop, bct_error *err)
{
    size_t n = strlen(path);
    if (n > 3 && !strcmp(path + n - 3, ".h5"))
        return record_skin(path, preop, err);
    return bct_cloud_read(path, err);
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The statistics of d over the scan; the colour range (a nice max |d|). */
static double report_distance(const bct_cloud *scan, const double *d)
{
    double s = 0, ss = 0, mx = 0;
    size_t at = 0;
    double *sorted = malloc(scan->n * sizeof *sorted);
    for (size_t i = 0; i < scan->n; i++) {
        s += d[i], ss += d[i] * d[i];
        if (fabs(d[i]) > mx)
            mx = fabs(d[i]), at = i;
        if (sorted)
            sorted[i] = d[i];
    }
    printf("signed distance of the scan to the model along its normals (mm, + outward), %zu points:\n", scan->n);
    printf("  mean %+.3f mm, RMS %.3f mm, max |d| %.3f mm (at %.1f %.1f %.1f mm, model frame)\n", s / scan->n,
           sqrt(ss / scan->n), mx, scan->xyz[3 * at], scan->xyz[3 * at + 1], scan->xyz[3 * at + 2]);
    if (sorted) {
        qsort(sorted, scan->n, sizeof *sorted, by_value);
        printf("  5th / 50th / 95th percentile %+.3f / %+.3f / %+.3f mm\n", sorted[scan->n / 20],
               sorted[scan->n / 2], sorted[scan->n - 1 - scan->n / 20]);
        free(sorted);
    }
    double lo = -fmax(mx, 1e-3), hi = fmax(mx, 1e-3);
    plot_nice_range(&lo, &hi, 6);
    return fmax(-lo, hi);
}

static void report_transform(const bct_icp_result *r)
{
    const double *R = r->T.R;
    double ax[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]}, l = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    for (int a = 0; a < 3 && l > 0; a++)
        ax[a] /= l;
    printf("registration: point-to-plane ICP, %d iterations", r->iterations);
    if (r->init_tried)
        printf(" from the best of %d principal-axis starts", r->init_tried);
    printf("\n  scan -> model: rotation %.3f deg about (%.3f, %.3f, %.3f), translation (%.3f, %.3f, %.3f) mm\n",
           bct_rigid_angle_deg(&r->T), ax[0], ax[1], ax[2], r->T.t[0], r->T.t[1], r->T.t[2]);
    for (int a = 0; a < 3; a++)
        printf("  | %9.6f %9.6f %9.6f | %9.3f |\n", R[3 * a], R[3 * a + 1], R[3 * a + 2], r->T.t[a]);
    printf("  residual %.3f mm (point-to-plane RMS of the pairs kept); %.1f%% of the scan within 10 mm\n",
           r->rms_mm, 100 * r->overlap);
}

/* Half the median distance between neighbouring scan points: the disc size. */
static double point_radius(const bct_cloud *scan)
{
    bct_error err = {0};
    bct_kdtree *t = bct_kdtree_create(scan, &err);
    size_t m = scan->n < 2000 ? scan->n : 2000;
    int *idx = malloc(2 * m * sizeof *idx);
    double *d2 = malloc(2 * m * sizeof *d2), r = 1;
    if (t && idx && d2) {
        bct_kdtree_knn(t, scan->xyz, m, 2, idx, d2);
        for (size_t i = 0; i < m; i++)
            d2[i] = sqrt(d2[2 * i + 1]);
        qsort(d2, m, sizeof *d2, by_value);
        r = 0.6 * d2[m / 2];
    }
    free(idx), free(d2);
    bct_kdtree_destroy(t);
    return r;
}

/* Registers, measures, draws; 0, 1 when it could not (message), 2 bad input. */
static int compare(const char *model_path, const char *scan_path, const opts *o)
{
    bct_error err = {0};
    bct_cloud *model = read_model(model_path, !strcmp(o->state, "preop"), &err), *scan = NULL;
    bct_kdtree *tree = NULL;
    double *normals = NULL, *d = NULL;
    int rc = 2;
    if (!model || !(scan = read_model(scan_path, !strcmp(o->scan_state, "preop"), &err)) || !(tree = bct_kdtree_create(model, &err)) ||
        !(normals = bct_cloud_normals(model, tree, 12))) {
        fprintf(stderr, "bct surface: %s\n", err.msg[0] ? err.msg : "out of memory");
        goto done;
    }
    fprintf(stderr, "scan: %s: %zu points\n", scan_path, scan->n);
    bct_icp_opts io;
    bct_icp_defaults(&io);
    io.init = !strcmp(o->init, "none") ? BCT_INIT_NONE : BCT_INIT_PCA;
    io.max_iter = o->max_iter;
    bct_icp_result r = {0};
    bct_rigid_identity(&r.T);
    if (o->no_icp)
        printf("registration: none (--no-icp: the scan is in the model's frame)\n");
    else if (bct_icp(model, normals, tree, scan, &io, &r, &err)) {
        fprintf(stderr, "bct surface: %s: %s\n", scan_path, err.msg);
        rc = 1;
        goto done;
    }
    if (!o->no_icp)
        report_transform(&r);
    d = malloc(scan->n * sizeof *d);
    bct_cloud *moved = bct_cloud_create(scan->n);
    if (!d || !moved) {
        bct_cloud_destroy(moved);
        goto done;
    }
    bct_signed_distance(model, normals, tree, scan, &r.T, d);
    for (size_t i = 0; i < scan->n; i++)
        bct_rigid_apply(&r.T, scan->xyz + 3 * i, moved->xyz + 3 * i);
    double vmax = report_distance(moved, d); /* the place of the largest |d| in the model frame */
    char title[512], ply[4096];
    const char *sb = strrchr(scan_path, '/'), *mb = strrchr(model_path, '/');
    snprintf(title, sizeof title, "Scan %s against the model %s: signed distance", sb ? sb + 1 : scan_path,
             mb ? mb + 1 : model_path);
    rc = plot_make_dir(o->out) || surface_plot_views(moved, d, vmax, point_radius(moved), title, o->out,
                                                     "surface_distance.png", o->force) ? 1 : 0;
    if (!rc && plot_output_path(ply, sizeof ply, o->out, "scan_registered.ply", o->force) == 0) {
        if (bct_cloud_write_ply(ply, moved, d, vmax, "bct surface compare: scan in the model frame, mm; "
                                "signed distance to the model along its normals, mm (+ outward)", &err)) {
            fprintf(stderr, "bct surface: %s\n", err.msg);
            rc = 1;
        } else {
            printf("%s\n", ply);
        }
    } else if (!rc) {
        rc = 1;
    }
    bct_cloud_destroy(moved);
done:
    free(d), free(normals);
    bct_kdtree_destroy(tree);
    bct_cloud_destroy(scan), bct_cloud_destroy(model);
    return rc;
}

static void usage(FILE *f)
{
    fprintf(f, "usage: bct surface compare MODEL SCAN [--state healed|preop] [--scan-state healed|preop]\n"
               "                           [--init pca|none] [--max-iter N] [--no-icp] [--out DIR]\n"
               "                           [--format png|pdf|svg] [--force]\n"
               "\n"
               "Registers the surface scan SCAN to the model's skin MODEL without markers\n"
               "(centroids and principal axes, then point-to-plane ICP), prints the transform,\n"
               "the iterations and the residual, and the signed distance of every scan point\n"
               "to the model along its normals (mean, RMS, max; + outward); writes DIR/\n"
               "surface_distance.png (three views, colour bar in mm) and DIR/scan_registered.ply\n"
               "(the scan in the model frame with its distance and colour).\n"
               "\n"
               "  --state S     which skin of a record: healed (default) or preop\n"
               "  --scan-state S  the same for a record given as SCAN (a synthetic scan):\n"
               "                healed (default) or preop\n"
               "  --init I      start: pca (default, the best of 24 principal-axis starts) or\n"
               "                none (the clouds are already roughly aligned)\n"
               "  --max-iter N  ICP steps at most (60)\n"
               "  --no-icp      no registration: the scan is already in the model's frame (a\n"
               "                rigid registration absorbs part of any real change of shape)\n"
               "  -o, --out DIR output directory (.)\n"
               "  --format F    figure format: png (default), pdf or svg\n"
               "  --force       overwrite existing files\n"
               "\n%s\n", USAGE_EXAMPLE);
}

int main(int argc, char **argv)
{
    opts o = {.max_iter = 60};
    GOptionEntry entries[] = {
        {"state", 0, 0, G_OPTION_ARG_FILENAME, &o.state, "which skin of a record", "S"},
        {"scan-state", 0, 0, G_OPTION_ARG_FILENAME, &o.scan_state, "which skin of a record as the scan", "S"},
        {"init", 0, 0, G_OPTION_ARG_FILENAME, &o.init, "initial alignment", "I"},
        {"max-iter", 0, 0, G_OPTION_ARG_INT, &o.max_iter, "ICP steps at most", "N"},
        {"out", 'o', 0, G_OPTION_ARG_FILENAME, &o.out, "output directory", "DIR"},
        {"format", 0, 0, G_OPTION_ARG_CALLBACK, (void *)plot_format_option, "figure format", "F"},
        {"no-icp", 0, 0, G_OPTION_ARG_NONE, &o.no_icp, "no registration: the scan is in the model's frame", NULL},
        {"force", 0, 0, G_OPTION_ARG_NONE, &o.force, "overwrite existing files", NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL}};
    plot_program = "bct surface";
    if (argc > 1 && !strcmp(argv[1], "diagnose"))
        return surface_diagnose_main(argc - 1, argv + 1);
    if (argc > 1 && !strcmp(argv[1], "synth"))
        return surface_synth_main(argc - 1, argv + 1);
    bct_cli cli = {.name = "bct surface", .usage = usage, .entries = entries, .min_operands = 3,
                   .max_operands = 3, .operands = "compare MODEL SCAN"};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (strcmp(ops[0], "compare"))
        return bct_cli_error(&cli, "'%s' is not a surface command (compare, synth, diagnose)", ops[0]);
    if (o.state && strcmp(o.state, "healed") && strcmp(o.state, "preop"))
        return bct_cli_error(&cli, "--state %s: expected healed or preop", o.state);
    if (o.scan_state && strcmp(o.scan_state, "healed") && strcmp(o.scan_state, "preop"))
        return bct_cli_error(&cli, "--scan-state %s: expected healed or preop", o.scan_state);
    if (o.init && strcmp(o.init, "pca") && strcmp(o.init, "none"))
        return bct_cli_error(&cli, "--init %s: expected pca or none", o.init);
    if (o.max_iter < 1 || o.max_iter > 10000)
        return bct_cli_error(&cli, "--max-iter %d: expected 1..10000", o.max_iter);
    o.state = o.state ? o.state : "healed";
    o.scan_state = o.scan_state ? o.scan_state : "healed";
    o.init = o.init ? o.init : "pca";
    o.out = o.out ? o.out : ".";
    rc = compare(ops[1], ops[2], &o);
    /* The figure's text loaded fonts: free cairo's and fontconfig's caches
     * so that leak checkers see only our own leaks (as bct-plot does). */
    cairo_debug_reset_static_data();
    FcFini();
    return rc;
}
