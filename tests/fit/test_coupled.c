/* test_coupled.c - bct diagnose on the coupled FE + TGF + CA model
 * (examples/default.ini) with a tiny design: the diagnosis completes, says
 * it ran the coupled mechanics on the mesh it was given, reports a cost per
 * candidate that adds up to the model runs made, names `none` on a null
 * series of the same coupled model, and the strain cause (alpha1 of
 * eq. 3.8) moves the curve through the FE field.
 *   test_fit_coupled CONFIG TMPDIR */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose.h"
#include "synth.h"

static int failures;

static void check(int ok, const char *what)
{
    printf("%s: %s\n", ok ? "ok" : "FAIL", what);
    failures += !ok;
}

/* The tiny design: a 20^3 fitting lattice, a 15 mm FE mesh (instead of
 * 5 mm: 50 301 DOFs), 2 seeds. tgf's layer_mm (2.5) is not rescaled with
 * the lattice (only ca-hcp's active_layer_mm is) and would be narrower
 * than the 3.6 mm spacing of 20^3: 4 mm here. */
enum { LATTICE = 20 };
#define VOXEL_MM 15.0
static const char *mesh_set[] = {"mechanics.voxel_mm=15", "tgf.layer_mm=4"};
static const char *const layer_set[] = {"tgf.layer_mm=4"};

/* The null series: the coupled model itself (on the same mesh), 6 visits,
 * volume and diameters, 5% / 1 mm noise. */
static int make_null(const char *config, const char *path)
{
    static const double days[] = {0, 7, 14, 28, 42, 56};
    synth_opts so = {.config = config, .effect = CAUSE_NONE, .set = mesh_set, .nset = 2, .days = days, .ndays = 6,
                     .v0_cm3 = 60, .noise_volume = 0.05, .noise_diam_mm = 1, .columns = 0x0f,
                     .lattice = LATTICE, .seed = 5};
    bct_error err = {0};
    bct_data *d = synth_make(&so, &err);
    int rc = !d || bct_data_write_csv(d, path, "coupled null series", &err);
    if (rc)
        fprintf(stderr, "synth: %s\n", err.msg);
    bct_data_destroy(d);
    return rc;
}

/* Steps to closure and the volume at step 20 with alpha1 = a. */
static int strain_run(const char *config, double a, int *steps, double *v20)
{
    char set[64];
    snprintf(set, sizeof set, "healing.alpha1=%g", a);
    const char *extra[] = {set};
    fit_setup s = {.config = config, .over = layer_set, .nover = 1, .lattice = LATTICE, .seeds = 1, .seed0 = 1,
                   .mech_voxel_mm = VOXEL_MM, .v0_cm3 = 60};
    s.r0_mm = cbrt(3 * 60e3 / (4 * M_PI));
    fit_curve c;
    bct_error err = {0};
    if (fit_model_run(&s, extra, 1, &c, &err)) {
        fprintf(stderr, "run: %s\n", err.msg);
        return -1;
    }
    *steps = c.n, *v20 = fit_curve_at(&c, OBS_VOLUME, 20, -1);
    fit_curve_free(&c);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_fit_coupled CONFIG TMPDIR\n");
        return 2;
    }
    char path[1024], json[1100];
    snprintf(path, sizeof path, "%s/coupled_null.csv", argv[2]);
    snprintf(json, sizeof json, "%s/coupled_null.json", argv[2]);
    if (make_null(argv[1], path))
        return 1;

    /* strain acts through the FE field: more alpha1, faster closure */
    int n_lo, n_hi;
    double v_lo, v_hi;
    if (strain_run(argv[1], 0.005, &n_lo, &v_lo) || strain_run(argv[1], 0.9, &n_hi, &v_hi))
        return 1;
    printf("alpha1 0.005: closed after %d steps, V(20) = %.2f cm^3; alpha1 0.9: %d steps, V(20) = %.2f cm^3\n",
           n_lo, v_lo, n_hi, v_hi);
    check(n_hi < n_lo && v_hi < v_lo - 1, "alpha1 0.9 heals faster than 0.005 through the FE strain field");

    long runs0 = fit_model_runs();
    diag_opts o = {.setup = {.config = argv[1], .over = layer_set, .nover = 1, .lattice = LATTICE, .seeds = 2,
                             .mech_voxel_mm = VOXEL_MM},
                   .data = path, .until = NAN, .grid = 3, .refine = 2, .single_pass = 1, .validate_seeds = 4,
                   .candidates = 1u << CAUSE_LAG | 1u << CAUSE_STRAIN};
    diag_report rep;
    bct_error err = {0};
    int rc = diag_run(&o, &rep, &err);
    check(rc == 0, "the coupled diagnosis completes");
    if (rc) {
        fprintf(stderr, "diagnose: %s\n", err.msg);
        diag_report_free(&rep);
        return 1;
    }
    diag_print(&rep, stdout);
    check(rep.model.coupled && !strcmp(rep.model.mechanics, "neohookean") && !strcmp(rep.model.tgf, "tgf-implicit"),
          "it ran the coupled model (neohookean + tgf-implicit)");
    check(rep.model.voxel_mm == VOXEL_MM && rep.model.config_voxel_mm == 5 && rep.model.every == 10,
          "on the mesh it was given (15 mm, config 5 mm), solved every 10 steps");
    long runs = 0;
    int costs_ok = 1;
    for (int c = 0; c < CAUSE_N; c++) {
        const diag_score *s = &rep.s[c];
        if (!s->tried)
            continue;
        printf("cost %-8s %3ld model runs, %.1f s wall, %.1f s CPU\n", cause_name[c], s->runs, s->seconds,
               s->cpu_seconds);
        costs_ok &= s->runs >= (long)o.setup.seeds * s->r.evaluations && s->seconds > 0 && s->cpu_seconds > 0;
        runs += s->runs;
    }
    if (rep.pair.tried) /* two effects at once: the pairs' cost, all in rep.pair */
        printf("cost %-8s %3ld model runs, %.1f s wall, %.1f s CPU\n", rep.pair_name, rep.pair.runs,
               rep.pair.seconds, rep.pair.cpu_seconds);
    runs += rep.pair.runs;
    check(rep.s[CAUSE_STRAIN].tried && rep.s[CAUSE_LAG].tried, "strain and lag were tried");
    check(costs_ok, "every cause reports its cost (runs >= seeds x ensembles, seconds > 0)");
    check(runs == fit_model_runs() - runs0, "the costs add up to the model runs made");
    check(rep.selected == CAUSE_NONE, "none is named on the coupled model's own null series");
    if (diag_write_json(&rep, json, "x.ini", "x.png", &err) == 0) {
        FILE *f = fopen(json, "r");
        char buf[1 << 16];
        size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
        buf[n] = 0;
        if (f)
            fclose(f);
        check(strstr(buf, "\"coupled\" : true") && strstr(buf, "\"mechanics_voxel_mm\" : 15") &&
                  strstr(buf, "\"model_runs\""),
              "the JSON says coupled, the mesh and the model runs");
    } else {
        check(0, "the JSON is written");
    }
    diag_report_free(&rep);
    printf("%s\n", failures ? "FAILED" : "all passed");
    return failures ? 1 : 0;
}
