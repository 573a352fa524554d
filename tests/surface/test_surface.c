/* test_surface.c - surface registration and distances (issue 12) on an
 * analytic breast-like skin (breast_surface.h): the scan is sampled at other
 * points than the model, over the front only (partial coverage), moved by a
 * known rigid misplacement, with and without sensor noise and a hidden dent.
 * ICP must recover the transform (rotation within 1 degree, translation
 * within 1 mm, noise-free), the signed distance must find the dent with its
 * depth and place, bad input must be refused with a message, and PLY must
 * read back whatever way it was written. */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "breast_surface.h"
#include "check.h"

int check_failures;

typedef struct fixture {
    bct_cloud *model;
    bct_kdtree *tree;
    double *normals;
} fixture;

static double dent_center[3];
static double dent5(const double x[3])
{
    double r2 = 0;
    for (int a = 0; a < 3; a++)
        r2 += (x[a] - dent_center[a]) * (x[a] - dent_center[a]);
    return -5.0 * exp(-r2 / (2 * 12.0 * 12.0));   /* 5 mm deep, sigma 12 mm */
}

static double translation_error(const bct_rigid *A, const bct_rigid *B)
{
    double s = 0;
    for (int a = 0; a < 3; a++)
        s += (A->t[a] - B->t[a]) * (A->t[a] - B->t[a]);
    return sqrt(s);
}

/* Registers a scan made with T_true; checks the recovered transform. */
static void recover(const fixture *f, const char *what, double sigma, double angle, const double axis[3],
                    const double t[3], double rot_tol, double tr_tol, unsigned long seed)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, seed);
    bct_rigid Tt;
    rigid_from(angle, axis, t, &Tt);
    bct_cloud *scan = breast_scan(rng, 20000, 60, sigma, NULL, &Tt);
    bct_icp_opts o;
    bct_icp_defaults(&o);
    bct_icp_result r, r2;
    bct_error err = {0};
    int rc = bct_icp(f->model, f->normals, f->tree, scan, &o, &r, &err);
    CHECK(rc == 0, "%s: %s", what, err.msg);
    double re = rotation_error_deg(&r.T, &Tt), te = translation_error(&r.T, &Tt);
    printf("%-34s rotation error %.4f deg, translation error %.4f mm, %d iterations, residual %.3f mm\n", what,
           re, te, r.iterations, r.rms_mm);
    CHECK(re < rot_tol, "%s: rotation off by %.3f deg (tolerance %.2f)", what, re, rot_tol);
    CHECK(te < tr_tol, "%s: translation off by %.3f mm (tolerance %.2f)", what, te, tr_tol);
    if (sigma > 0) {
        double *d = malloc(scan->n * sizeof *d), ss = 0;
        bct_signed_distance(f->model, f->normals, f->tree, scan, &r.T, d);
        for (size_t i = 0; i < scan->n; i++)
            ss += d[i] * d[i];
        double rms = sqrt(ss / scan->n);
        printf("%-34s RMS signed distance %.3f mm for sensor noise %.2f mm\n", what, rms, sigma);
        /* The model's own sampling adds ~0.1 mm; 10% either way. */
        CHECK(fabs(rms - sigma) < 0.1 * sigma + 0.1, "%s: RMS %.3f mm, noise %.2f mm", what, rms, sigma);
        free(d);
    }
    CHECK(bct_icp(f->model, f->normals, f->tree, scan, &o, &r2, &err) == 0 && !memcmp(&r.T, &r2.T, sizeof r.T),
          "%s: a second registration of the same data differs", what);
    bct_cloud_destroy(scan);
    gsl_rng_free(rng);
}

/* Random misplacements (seeded): rotations up to 90 degrees about random
 * axes, translations up to 100 mm per axis, noise-free (within 1 degree and
 * 1 mm, the bar) and with 1.5 mm noise (within 1 degree and 2 mm:
 * the translation is that of the frame's origin, the chest wall's centre
 * 60-70 mm behind the scan, where a 0.7 degree rotation error alone moves
 * 0.8 mm). */
static void random_misplacements(const fixture *f, int count)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 2026);
    double worst_r[2] = {0, 0}, worst_t[2] = {0, 0};
    for (int k = 0; k < count; k++) {
        double axis[3], t[3];
        for (int a = 0; a < 3; a++)
            axis[a] = gsl_rng_uniform(rng) - 0.5, t[a] = 200 * (gsl_rng_uniform(rng) - 0.5);
        double angle = 90 * gsl_rng_uniform(rng);
        bct_rigid Tt;
        rigid_from(angle, axis, t, &Tt);
        for (int noisy = 0; noisy < 2; noisy++) {
            bct_cloud *scan = breast_scan(rng, 10000, 60, noisy ? 1.5 : 0, NULL, &Tt);
            bct_icp_opts o;
            bct_icp_defaults(&o);
            bct_icp_result r;
            bct_error err = {0};
            int rc = bct_icp(f->model, f->normals, f->tree, scan, &o, &r, &err);
            double re = rotation_error_deg(&r.T, &Tt), te = translation_error(&r.T, &Tt);
            CHECK(rc == 0 && re < 1 && te < (noisy ? 2 : 1), "misplacement %d (%.1f deg, noise %s): rotation off %.3f deg, "
                  "translation %.3f mm: %s", k, angle, noisy ? "1.5 mm" : "none", re, te, err.msg);
            worst_r[noisy] = fmax(worst_r[noisy], re), worst_t[noisy] = fmax(worst_t[noisy], te);
            bct_cloud_destroy(scan);
        }
    }
    printf("%d random misplacements (up to 90 deg, 100 mm): worst rotation error %.4f / %.4f deg, translation "
           "%.4f / %.4f mm (noise-free / 1.5 mm noise)\n", count, worst_r[0], worst_r[1], worst_t[0], worst_t[1]);
    gsl_rng_free(rng);
}

/* A 5 mm dent hidden in the scan is found: depth, place, and the rest flat. */
static void find_dent(const fixture *f)
{
    double n[3];
    breast_point(35 * M_PI / 180, 200 * M_PI / 180, dent_center, n);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 7);
    bct_rigid Tt;
    rigid_from(8, (double[]){1, -1, 0.5}, (double[]){-5, 10, 3}, &Tt);
    bct_cloud *scan = breast_scan(rng, 20000, 60, 0, dent5, &Tt);
    bct_icp_opts o;
    bct_icp_defaults(&o);
    bct_icp_result r;
    bct_error err = {0};
    CHECK(bct_icp(f->model, f->normals, f->tree, scan, &o, &r, &err) == 0, "dent: %s", err.msg);
    double *d = malloc(scan->n * sizeof *d), dmin = 0, at[3] = {0}, far_ss = 0;
    size_t far_n = 0;
    bct_signed_distance(f->model, f->normals, f->tree, scan, &r.T, d);
    for (size_t i = 0; i < scan->n; i++) {
        double y[3], r2 = 0;
        bct_rigid_apply(&r.T, scan->xyz + 3 * i, y);
        for (int a = 0; a < 3; a++)
            r2 += (y[a] - dent_center[a]) * (y[a] - dent_center[a]);
        if (d[i] < dmin)
            dmin = d[i], memcpy(at, y, sizeof at);
        if (r2 > 50.0 * 50.0)
            far_ss += d[i] * d[i], far_n++;
    }
    double off = sqrt((at[0] - dent_center[0]) * (at[0] - dent_center[0]) +
                      (at[1] - dent_center[1]) * (at[1] - dent_center[1]) +
                      (at[2] - dent_center[2]) * (at[2] - dent_center[2]));
    double far_rms = sqrt(far_ss / (far_n ? far_n : 1));
    /* The deepest point lies |dmin| inside the surface: its offset along
     * the skin is what places the dent. */
    off = sqrt(fmax(off * off - dmin * dmin, 0));
    printf("dent 5 mm deep: deepest %.3f mm, %.2f mm along the skin from the dent's centre; RMS %.3f mm beyond 50 mm of it; "
           "rotation error %.3f deg\n", dmin, off, far_rms, rotation_error_deg(&r.T, &Tt));
    CHECK(dmin < -4.5 && dmin > -5.5, "dent: deepest point %.3f mm, expected -5 +- 0.5", dmin);
    CHECK(off < 5, "dent: deepest point %.2f mm from the dent", off);
    CHECK(far_rms < 0.3, "dent: away from it the scan should lie on the model (RMS %.3f mm)", far_rms);
    CHECK(rotation_error_deg(&r.T, &Tt) < 1, "dent: the dent pulled the registration by %.3f deg",
          rotation_error_deg(&r.T, &Tt));
    free(d);
    bct_cloud_destroy(scan);
    gsl_rng_free(rng);
}

static void refusals(const fixture *f)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 3);
    bct_rigid I, far;
    bct_rigid_identity(&I);
    rigid_from(0, (double[]){0, 0, 1}, (double[]){0, 500, 0}, &far);
    bct_icp_opts o;
    bct_icp_defaults(&o);
    bct_icp_result r;
    bct_error err = {0};
    bct_cloud *tiny = breast_scan(rng, 50, 60, 0, NULL, &I);
    CHECK(bct_icp(f->model, f->normals, f->tree, tiny, &o, &r, &err) != 0 && strstr(err.msg, "too few points"),
          "a 50-point scan: '%s'", err.msg);
    bct_cloud *away = breast_scan(rng, 5000, 60, 0, NULL, &far);
    o.init = BCT_INIT_NONE;
    err.msg[0] = 0;
    CHECK(bct_icp(f->model, f->normals, f->tree, away, &o, &r, &err) != 0 && strstr(err.msg, "too far apart"),
          "a scan 500 mm away without a start: '%s'", err.msg);
    printf("refused: %s\n", err.msg);
    bct_cloud_destroy(tiny), bct_cloud_destroy(away);
    gsl_rng_free(rng);
}

/* ---- PLY ---------------------------------------------------------------------------- */

static void put(FILE *f, const void *v, int size, int swap)
{
    unsigned char b[8];
    memcpy(b, v, (size_t)size);
    for (int i = 0; i < size; i++)
        fputc(b[swap ? size - 1 - i : i], f);
}

/* The points of c in format fmt, with a normal, a colour, a face element
 * after the vertices and a comment: what scanners write. */
static void write_ply(const char *path, const bct_cloud *c, const char *fmt)
{
    FILE *f = fopen(path, "wb");
    int bin = strcmp(fmt, "ascii") != 0, swap = !strcmp(fmt, "binary_big_endian");
    fprintf(f, "ply\nformat %s 1.0\ncomment test\nelement vertex %zu\nproperty double x\nproperty double y\n"
            "property float z\nproperty float nx\nproperty uchar red\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n", fmt, c->n);
    for (size_t i = 0; i < c->n; i++) {
        float z = (float)c->xyz[3 * i + 2], nx = 0.5f;
        unsigned char red = 200;
        if (!bin) {
            fprintf(f, "%.17g %.17g %.9g 0.5 200\n", c->xyz[3 * i], c->xyz[3 * i + 1], (double)z);
            continue;
        }
        put(f, &c->xyz[3 * i], 8, swap), put(f, &c->xyz[3 * i + 1], 8, swap);
        put(f, &z, 4, swap), put(f, &nx, 4, swap), put(f, &red, 1, swap);
    }
    if (!bin)
        fprintf(f, "3 0 1 2\n");
    fclose(f);
}

static void ply_files(const char *dir)
{
    bct_cloud *c = breast_model(30, 10, 60);
    const char *fmts[] = {"ascii", "binary_little_endian", "binary_big_endian"};
    for (int k = 0; k < 3; k++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/c-%d.ply", dir, k);
        write_ply(path, c, fmts[k]);
        bct_error err = {0};
        bct_cloud *r = bct_cloud_read(path, &err);
        CHECK(r && r->n == c->n, "%s: read %zu points of %zu: %s", fmts[k], r ? r->n : 0, c->n, err.msg);
        double worst = 0;
        for (size_t i = 0; r && i < 3 * c->n; i++)
            worst = fmax(worst, fabs(r->xyz[i] - c->xyz[i]));
        CHECK(worst < 1e-5, "%s: coordinates differ by %g mm", fmts[k], worst);
        bct_cloud_destroy(r);
    }
    /* Bad input names the file and the line. */
    char path[1024];
    snprintf(path, sizeof path, "%s/bad.ply", dir);
    FILE *f = fopen(path, "w");
    fprintf(f, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
            "end_header\n1 2 3\n4 five 6\n");
    fclose(f);
    bct_error err = {0};
    CHECK(!bct_cloud_read(path, &err) && strstr(err.msg, "bad.ply:9: vertex 1: property 1 is not a number"),
          "a bad vertex line: '%s'", err.msg);
    snprintf(path, sizeof path, "%s/bad.xyz", dir);
    f = fopen(path, "w");
    fprintf(f, "# x y z\n1 2 3\n1,2\n");
    fclose(f);
    CHECK(!bct_cloud_read(path, &err) && strstr(err.msg, "bad.xyz:3: expected x y z (mm), column 3"),
          "a short XYZ line: '%s'", err.msg);
    bct_cloud_destroy(c);
}

/* --write DIR: the files of tests/surface/cli.sh: model.xyz (the model),
 * scan.ply (binary: a 1 mm-noise scan, 12 deg / 25 mm off) and far.xyz (a
 * scan 500 mm away). */
static int write_files(const char *dir)
{
    char path[1024];
    bct_cloud *model = breast_model(89, 1, 2);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 11);
    bct_rigid T, far;
    rigid_from(12, (double[]){0.3, 0.5, 0.8}, (double[]){12, -8, 20}, &T);
    rigid_from(0, (double[]){0, 0, 1}, (double[]){0, 500, 0}, &far);
    bct_cloud *scan = breast_scan(rng, 30000, 60, 1.0, NULL, &T), *away = breast_scan(rng, 3000, 60, 0, NULL, &far);
    snprintf(path, sizeof path, "%s/model.xyz", dir);
    FILE *f = fopen(path, "w");
    for (size_t i = 0; f && i < model->n; i++)
        fprintf(f, "%.9g %.9g %.9g\n", model->xyz[3 * i], model->xyz[3 * i + 1], model->xyz[3 * i + 2]);
    if (f)
        fclose(f);
    snprintf(path, sizeof path, "%s/scan.ply", dir);
    write_ply(path, scan, "binary_little_endian");
    snprintf(path, sizeof path, "%s/far.xyz", dir);
    f = fopen(path, "w");
    for (size_t i = 0; f && i < away->n; i++)
        fprintf(f, "%.9g,%.9g,%.9g\n", away->xyz[3 * i], away->xyz[3 * i + 1], away->xyz[3 * i + 2]);
    if (f)
        fclose(f);
    bct_cloud_destroy(model), bct_cloud_destroy(scan), bct_cloud_destroy(away);
    gsl_rng_free(rng);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && !strcmp(argv[1], "--write")) {
        mkdir(argv[2], 0777);
        return write_files(argv[2]);
    }
    const char *dir = argc > 1 ? argv[1] : "work_surface";
    mkdir(dir, 0777);
    fixture f = {.model = breast_model(89, 1, 2)};
    bct_error err = {0};
    f.tree = bct_kdtree_create(f.model, &err);
    f.normals = bct_cloud_normals(f.model, f.tree, 12);
    printf("model: %zu points\n", f.model->n);
    const double axis[3] = {0.3, 0.5, 0.8}, t[3] = {12, -8, 20};
    recover(&f, "clean, 12 deg / 25 mm off", 0, 12, axis, t, 1, 1, 1);
    recover(&f, "clean, 60 deg / 150 mm off", 0, 60, (double[]){-0.7, 0.2, 0.4},
            (double[]){100, -80, 90}, 1, 1, 2);
    recover(&f, "noise 1 mm", 1.0, 12, axis, t, 1, 1, 4);
    recover(&f, "noise 2 mm", 2.0, 12, axis, t, 1, 1, 5);
    random_misplacements(&f, 10);
    find_dent(&f);
    refusals(&f);
    ply_files(dir);
    free(f.normals);
    bct_kdtree_destroy(f.tree);
    bct_cloud_destroy(f.model);
    return check_failures ? 1 : 0;
}
