/* bench_surface.c - the time of `bct surface compare`'s work on a scan of
 * 100k points (issue 12 asks for under 2 s): building the model's k-d tree
 * and normals, the principal-axis starts, ICP, and the signed distances.
 * Uses the analytic breast-like skin of tests/surface. Prints; never fails
 * on time. */
#include <gsl/gsl_rng.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <time.h>

#include "breast_surface.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec / 1e9;
}

int main(int argc, char **argv)
{
    size_t n = argc > 1 ? strtoul(argv[1], NULL, 10) : 100000;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 1);
    bct_rigid T;
    rigid_from(20, (double[]){0.3, 0.5, 0.8}, (double[]){30, -20, 40}, &T);
    double t0 = now_s();
    bct_cloud *model = breast_model(89, 1, 2);
    bct_cloud *scan = breast_scan(rng, n, 60, 1.5, NULL, &T);
    double t1 = now_s();
    bct_error err = {0};
    bct_kdtree *tree = bct_kdtree_create(model, &err);
    double *normals = bct_cloud_normals(model, tree, 12);
    double t2 = now_s();
    bct_icp_opts o;
    bct_icp_defaults(&o);
    bct_icp_result r;
    int rc = bct_icp(model, normals, tree, scan, &o, &r, &err);
    double t3 = now_s();
    double *d = malloc(scan->n * sizeof *d);
    bct_signed_distance(model, normals, tree, scan, &r.T, d);
    double t4 = now_s();
    printf("bench_surface: model %zu points, scan %zu points (noise 1.5 mm, 20 deg / 54 mm off)%s\n", model->n,
           scan->n, rc ? " REGISTRATION FAILED" : "");
    printf("  model tree + normals %.3f s\n  registration (%d starts, %d ICP steps) %.3f s\n"
           "  signed distances %.3f s\n  total %.3f s (target: under 2 s); making the data %.3f s\n",
           t2 - t1, r.init_tried, r.iterations, t3 - t2, t4 - t3, t4 - t1, t1 - t0);
    printf("  rotation error %.4f deg, translation error %.4f mm, residual %.3f mm\n", rotation_error_deg(&r.T, &T),
           sqrt((r.T.t[0] - T.t[0]) * (r.T.t[0] - T.t[0]) + (r.T.t[1] - T.t[1]) * (r.T.t[1] - T.t[1]) +
                (r.T.t[2] - T.t[2]) * (r.T.t[2] - T.t[2])), r.rms_mm);
    free(d), free(normals);
    bct_kdtree_destroy(tree);
    bct_cloud_destroy(model), bct_cloud_destroy(scan);
    gsl_rng_free(rng);
    return 0;
}
