/* test_data.c - the measured-data reader (plugins/io/fit/data.h): CSV and HDF5
 * with the same columns, the thesis' table 4.1, and bad rows refused with
 * the file and line in the message. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

#include "data.h"
#include "model.h"

int check_failures;

static const char *tmpdir;

static char *write_file(const char *name, const char *text)
{
    static char path[4][512];
    static int k;
    char *p = path[k++ & 3];
    snprintf(p, 512, "%s/%s", tmpdir, name);
    FILE *f = fopen(p, "w");
    fputs(text, f);
    fclose(f);
    return p;
}

/* The reader must refuse text with a message containing want (file:line). */
static void expect_error(const char *name, const char *text, const char *want)
{
    bct_error err = {0};
    char *p = write_file(name, text);
    bct_data *d = bct_data_read(p, &err);
    CHECK(d == NULL, "%s", "");
    char full[600];
    snprintf(full, sizeof full, want, p);
    if (!strstr(err.msg, full)) {
        fprintf(stderr, "  %s: message `%s` lacks `%s`\n", name, err.msg, full);
        check_failures++;
    }
    bct_data_destroy(d);
}

static void test_thesis(const char *path)
{
    bct_error err = {0};
    bct_data *d = bct_data_read(path, &err);
    CHECK(d != NULL, "%s", "");
    if (!d) {
        fprintf(stderr, "  %s\n", err.msg);
        return;
    }
    CHECK(d->n == 3, "%s", "");
    CHECK(d->day[0] == 0 && d->day[1] == 13 && d->day[2] == 43, "%s", "");
    CHECK(d->y[0][OBS_VOLUME] == 60 && d->y[1][OBS_VOLUME] == 34.5 && d->y[2][OBS_VOLUME] == 8.5, "%s", "");
    CHECK(d->has[OBS_VOLUME] && !d->has[OBS_DX] && !d->has[OBS_CX], "%s", "");
    CHECK(isnan(d->sd[1][OBS_VOLUME]) && d->method[1] == METHOD_NONE, "%s", "");
    bct_data_destroy(d);
}

static void test_full_and_h5(void)
{
    const char *csv = "# a synthetic series\n"
                      "day,volume_cm3,sd_volume_cm3,diam_x_mm,diam_y_mm,diam_z_mm,centroid_x_mm,centroid_y_mm,"
                      "centroid_z_mm,method\n"
                      "2,50,5,45,46,44,1,2,3,saline\n"
                      "\n"
                      "9, 30.5 ,3,,38,36,1.5,2,3.5,us\n"
                      "# comment in between\n"
                      "20,10,1,25,26,24,,,,mri\n";
    bct_error err = {0};
    bct_data *d = bct_data_read(write_file("full.csv", csv), &err);
    CHECK(d != NULL, "%s", "");
    if (!d) {
        fprintf(stderr, "  %s\n", err.msg);
        return;
    }
    CHECK(d->n == 3 && d->day[0] == 2, "%s", ""); /* a series may start after surgery */
    CHECK(d->y[1][OBS_VOLUME] == 30.5 && d->sd[1][OBS_VOLUME] == 3 && isnan(d->y[1][OBS_DX]), "%s", "");
    CHECK(d->method[0] == METHOD_SALINE && d->method[1] == METHOD_US && d->method[2] == METHOD_MRI, "%s", "");
    CHECK(isnan(d->y[2][OBS_CX]) && d->y[1][OBS_CZ] == 3.5 && d->src_line[2] == 7, "%s", "");
    char h5[512];
    snprintf(h5, sizeof h5, "%s/full.h5", tmpdir);
    CHECK(bct_data_write_h5(d, h5, &err) == 0, "%s", "");
    bct_data *e = bct_data_read(h5, &err);
    CHECK(e != NULL, "%s", "");
    if (e) {
        CHECK(e->n == d->n, "%s", "");
        for (size_t i = 0; i < d->n && i < e->n; i++) {
            CHECK(e->day[i] == d->day[i] && e->method[i] == d->method[i], "%s", "");
            for (int q = 0; q < OBS_N; q++) {
                CHECK((isnan(e->y[i][q]) && isnan(d->y[i][q])) || e->y[i][q] == d->y[i][q], "%s", "");
                CHECK((isnan(e->sd[i][q]) && isnan(d->sd[i][q])) || e->sd[i][q] == d->sd[i][q], "%s", "");
            }
        }
    }
    /* CSV round trip */
    char back[512];
    snprintf(back, sizeof back, "%s/back.csv", tmpdir);
    CHECK(bct_data_write_csv(d, back, "round trip", &err) == 0, "%s", "");
    bct_data *f = bct_data_read(back, &err);
    CHECK(f && f->n == 3 && f->y[2][OBS_DZ] == 24 && f->method[1] == METHOD_US && f->sd[0][OBS_VOLUME] == 5, "%s", "");
    bct_data_destroy(f);
    bct_data_destroy(e);
    bct_data_destroy(d);
}

static void test_errors(void)
{
    expect_error("e1.csv", "day,volume_cm3\n0,60\n13,abc\n", "%s:3: field 2 (`abc`) is not a number");
    expect_error("e2.csv", "# c\nday,volume_cm3\n0,60\n13,30\n13,20\n", "%s:5: day 13 is not after");
    expect_error("e3.csv", "day,volume_cm3\n0,60\n5,30,1\n", "%s:3: 3 fields, the header has 2");
    expect_error("e4.csv", "day,volume_cm3,method\n0,60,saline\n5,30,xray\n", "%s:3: method `xray`");
    expect_error("e5.csv", "day,volume_cm3\n0,60\n5,-3\n", "%s:3: volume_cm3 = -3 must be >= 0");
    expect_error("e6.csv", "day,volume_cm3,sd_volume_cm3\n0,60,1\n5,30,0\n", "%s:3: sd_volume_cm3 = 0 must be > 0");
    expect_error("e7.csv", "day,volume_cm3,sd_volume_cm3\n0,60,1\n5,,2\n", "%s:3: sd_volume_cm3 given without");
    expect_error("e8.csv", "volume_cm3\n60\n", "%s:1: the header has no `day` column");
    expect_error("e9.csv", "day,volume_cm3,sd_radius\n0,1,1\n", "%s:1: column sd_radius");
    expect_error("e10.csv", "day,diam_x_mm\n0,40\n", "%s: needs volume_cm3 or all three");
    expect_error("e11.csv", "day,volume_cm3\n0,\n4,30\n", "%s: the first visit (line 2) must give");
    expect_error("e12.csv", "day,volume_cm3\n-1,60\n", "%s:2: day = -1 must be");
    expect_error("e13.csv", "# only comments\n", "%s: no header line");
    expect_error("e14.csv", "day,volume_cm3,volume_cm3\n0,1,1\n", "%s:1: column volume_cm3 appears twice");
    bct_error err = {0};
    CHECK(bct_data_read("/nonexistent/x.csv", &err) == NULL && strstr(err.msg, "/nonexistent/x.csv: cannot open"), "%s", "");
    CHECK(bct_data_read("/nonexistent/x.h5", &err) == NULL && strstr(err.msg, "/nonexistent/x.h5: cannot open"), "%s", "");
    /* HDF5: a column of the wrong length is named */
    bct_data *d = bct_data_alloc(2);
    d->day[0] = 0, d->day[1] = 5, d->y[0][OBS_VOLUME] = 10, d->y[1][OBS_VOLUME] = 20; /* grows */
    d->has[OBS_VOLUME] = 1;
    char h5[512];
    snprintf(h5, sizeof h5, "%s/bad.h5", tmpdir);
    CHECK(bct_data_write_h5(d, h5, &err) == 0, "%s", "");
    bct_data *e = bct_data_read(h5, &err);
    CHECK(e != NULL, "%s", ""); /* growth is legal data */
    bct_data_destroy(e);
    d->day[1] = 0; /* not increasing: row 2 */
    CHECK(bct_data_write_h5(d, h5, &err) == 0, "%s", "");
    CHECK(bct_data_read(h5, &err) == NULL && strstr(err.msg, "bad.h5: row 2: day 0 is not after"), "%s", "");
    bct_data_destroy(d);
}

/* A series whose first visit has three diameters and no volume: the model's
 * initial cavity is the ellipsoid with those axes (issue 8), on the fitting
 * lattice of examples/diagnose.ini, and its measured diameters at step 0 are
 * the data's within a lattice spacing. */
static void test_initial_ellipsoid(const char *examples)
{
    const char *csv = "day,diam_x_mm,diam_y_mm,diam_z_mm\n0,50,40,30\n10,40,33,25\n";
    bct_error err = {0};
    bct_data *d = bct_data_read(write_file("ellipsoid.csv", csv), &err);
    CHECK(d != NULL, "ellipsoid series refused: %s", err.msg);
    if (!d)
        return;
    char config[600];
    snprintf(config, sizeof config, "%s/diagnose.ini", examples);
    fit_setup s = {.config = config, .lattice = 30, .seeds = 1, .max_steps = 2};
    fit_setup_from_data(&s, d);
    double v = M_PI / 6 * 50 * 40 * 30 / 1000;
    CHECK(s.axes_mm[0] == 25 && s.axes_mm[1] == 20 && s.axes_mm[2] == 15 && fabs(s.v0_cm3 - v) < 1e-12 &&
          fabs(s.r0_mm - cbrt(25.0 * 20 * 15)) < 1e-9, "setup: semi-axes %g %g %g, v0 %g cm^3, r0 %g mm",
          s.axes_mm[0], s.axes_mm[1], s.axes_mm[2], s.v0_cm3, s.r0_mm);
    fit_curve c;
    if (fit_model_run(&s, NULL, 0, &c, &err) == 0) {
        double r = fit_model_site_radius(&s, &err);
        printf("initial ellipsoid on the 30^3 fitting lattice (r %.3f mm): diameters %.1f %.1f %.1f mm "
               "(data 50 40 30)\n", r, c.mean[0][OBS_DX], c.mean[0][OBS_DY], c.mean[0][OBS_DZ]);
        for (int a = 0; a < 3; a++)
            CHECK(fabs(c.mean[0][OBS_DX + a] - (50 - 10 * a)) <= 2 * r + 1e-9,
                  "step-0 diameter %d = %.2f mm, data %d mm", a, c.mean[0][OBS_DX + a], 50 - 10 * a);
        fit_curve_free(&c);
    } else {
        CHECK(0, "model run from the ellipsoid failed: %s", err.msg);
    }
    /* A volume on the first visit keeps the thesis' sphere. */
    d->y[0][OBS_VOLUME] = 60;
    fit_setup_from_data(&s, d);
    CHECK(s.axes_mm[0] == 0 && s.v0_cm3 == 60, "a first-visit volume must give the sphere");
    bct_data_destroy(d);
}


/* Input that used to change the data instead of being refused (issue
 * "Reliability, round two", item 4). */
static void test_changed_data(void)
{
    /* A comment of 4095+ characters: its tail (`20,5`) became a visit. */
    size_t n = 6000;
    char *text = malloc(n + 64);
    strcpy(text, "day,volume_cm3\n0,60\n#");
    size_t k = strlen(text);
    memset(text + k, 'x', 4094);
    strcpy(text + k + 4094, "20,5\n30,10\n");
    bct_error err = {0};
    bct_data *d = bct_data_read(write_file("long_comment.csv", text), &err);
    CHECK(d && d->n == 2 && d->day[1] == 30 && d->src_line[1] == 4,
          "a 4099-character comment line: %zu visits (want 2: days 0 and 30 at line 4): %s",
          d ? d->n : 0, d ? "" : err.msg);
    bct_data_destroy(d);
    free(text);
    /* NaN and infinities are refused, named by line and column; an empty
     * cell stays the one way to say "not measured". */
    expect_error("nan.csv", "day,volume_cm3\n0,60\n5,nan\n10,20\n",
                 "%s:3: volume_cm3 = `nan` is not a finite number (an empty cell means not measured)");
    expect_error("nan2.csv", "day,volume_cm3,sd_volume_cm3\n0,60,1\n5,30,-INF\n",
                 "%s:3: sd_volume_cm3 = `-INF` is not a finite number");
    expect_error("nan3.csv", "day,volume_cm3\n0,60\nNaN,30\n", "%s:3: day = `NaN` is not a finite number");
    /* A day beyond ten years: refused (it overflowed the step index). */
    expect_error("big_day.csv", "day,volume_cm3\n0,60\n1e9,30\n",
                 "%s:3: day = 1e+09 is beyond 3650 (ten years of follow-up, the largest day read)");
    expect_error("big_day2.csv", "day,volume_cm3\n0,60\n3650.5,30\n", "%s:3: day = 3650.5 is beyond 3650");
    d = bct_data_read(write_file("ten_years.csv", "day,volume_cm3\n0,60\n3650,30\n"), &err);
    CHECK(d && d->n == 2 && d->day[1] == 3650, "day 3650 is the bound, accepted: %s", d ? "" : err.msg);
    bct_data_destroy(d);
    /* the same bound for HDF5 */
    d = bct_data_alloc(2);
    d->day[0] = 0, d->day[1] = 1e9, d->y[0][OBS_VOLUME] = 10, d->y[1][OBS_VOLUME] = 5, d->has[OBS_VOLUME] = 1;
    char h5[512];
    snprintf(h5, sizeof h5, "%s/big_day.h5", tmpdir);
    CHECK(bct_data_write_h5(d, h5, &err) == 0, "%s", "");
    bct_data *e = bct_data_read(h5, &err);
    CHECK(!e && strstr(err.msg, "big_day.h5: row 2: day = 1e+09 is beyond 3650"), "HDF5 day 1e9: %s", err.msg);
    bct_data_destroy(e);
    bct_data_destroy(d);
    /* The model's curve far beyond its end (a day of 1e9 at dt 0.01 is step
     * 1e11, past INT_MAX): its last value, no overflow. */
    double mean[3][OBS_N] = {{60}, {30}, {10}}, sd[3][OBS_N] = {{0}};
    fit_curve c = {.n = 3, .mean = mean, .sdev = sd, .seeds = 1, .seed = mean};
    CHECK(fit_curve_at(&c, OBS_VOLUME, 1e11, -1) == 10 && fit_curve_at(&c, OBS_VOLUME, 1e11, 0) == 10 &&
          fit_curve_sd_at(&c, OBS_VOLUME, 1e11) == 0 && fit_curve_at(&c, OBS_VOLUME, 1.5, -1) == 20 &&
          fit_curve_at(&c, OBS_VOLUME, NAN, -1) == 60, "fit_curve_at beyond the end / at NaN");
}

int main(int argc, char **argv)
{
    tmpdir = argc > 2 ? argv[2] : "/tmp";
    test_thesis(argv[1]);
    char examples[512];
    snprintf(examples, sizeof examples, "%s", argv[1]);
    char *slash = strrchr(examples, '/');
    if (slash)
        *slash = 0;
    test_initial_ellipsoid(examples);
    test_full_and_h5();
    test_errors();
    test_changed_data();
    if (check_failures)
        fprintf(stderr, "%d check(s) failed\n", check_failures);
    else
        printf("fit data: all checks passed\n");
    return check_failures ? 1 : 0;
}
