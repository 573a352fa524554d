/* test_tools.c - bct-info and bct-plot as a user runs them: on a synthetic
 * record, bct-info prints the right numbers, bct-plot writes PNGs of the
 * expected sizes whose pixels show the measured points and a cavity that
 * shrinks; bad input gives the documented exit codes and messages naming
 * the file. bct-info --verify: every dataset OK on the record as written;
 * one bit flipped in the stored data of a series, the cavity sites, a field
 * or the lattice (h5flip) is reported corrupt, the others OK, exit 1 (before
 * the checksums a flipped value read back as a wrong number).
 * bct-plot --data reads measured data with bct fit's reader: a file with an
 * empty cell or a bad number is refused by both with the same message (file
 * and line); bct-plot's own strtok reader skipped the empty cell and
 * plotted the next column's radius as a volume.
 * Usage: test_tools BCT_INFO BCT_PLOT H5FLIP BCT_FIT FIT_CONFIG WORKDIR */
#include "check.h"
#include "synth.h"
#include "tooltest.h"

#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int check_failures = 0;
static const char *info, *plot, *flip, *fit, *fit_config, *dir;
#define NSTEPS 9


static void test_info(const char *rec)
{
    char cmd[2048], out[16384], want[256];
    snprintf(cmd, sizeof cmd, "'%s' '%s'", info, rec);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "bct-info exit status:\n%s", out);
    tt_expect(out, "run id     : syn-0001");
    tt_expect(out, "closed by the writer");
    tt_expect(out, "healing=ca-hcp 1.2.3");
    tt_expect(out, "tgf=(none)");
    tt_expect(out, "steps      : 9 (step 0 to 8)");
    tt_expect(out, "days       : 0 to 4 d");
    bct_cavity c0, c8;
    syn_cavity(0, NSTEPS, &c0);
    syn_cavity(NSTEPS - 1, NSTEPS, &c8);
    snprintf(want, sizeof want, "initial %.6g mm^3", c0.volume_mm3);
    tt_expect(out, want);
    snprintf(want, sizeof want, "final %.6g mm^3", c8.volume_mm3);
    tt_expect(out, want);
    CHECK(c0.volume_mm3 > 100 && c8.volume_mm3 < c0.volume_mm3, "synthetic volumes");
    /* The cavity first closes at the first step with no site left. */
    int closed_at = -1;
    for (int s = 0; s < NSTEPS && closed_at < 0; s++) {
        bct_cavity c;
        syn_cavity(s, NSTEPS, &c);
        if (c.n == 0)
            closed_at = s;
        bct_record_cavity_free(&c);
    }
    if (closed_at >= 0)
        snprintf(want, sizeof want, "closed at step %d, day %g", closed_at, closed_at * SYN_DT);
    else
        snprintf(want, sizeof want, "not closed by step 8");
    tt_expect(out, want);
    /* tgf wall time 0.125 * (s + 1): sum over 9 steps 5.625 s, mean 0.625 s. */
    tt_expect(out, "tgf               5.625        0.625");
    tt_expect(out, "mechanics          2.25         0.25");
    bct_record_cavity_free(&c0);
    bct_record_cavity_free(&c8);
}

static void test_info_errors(void)
{
    char cmd[2048], out[8192], path[1024];
    snprintf(path, sizeof path, "%s/nope.h5", dir);
    snprintf(cmd, sizeof cmd, "'%s' '%s'", info, path);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, path) && strstr(out, "No such file"),
          "missing file: %s", out);
    snprintf(path, sizeof path, "%s/foreign.h5", dir);
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(H5Gcreate2(f, "series", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    H5Fclose(f);
    snprintf(cmd, sizeof cmd, "'%s' '%s'", info, path);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, path) && strstr(out, "not a bct record"),
          "foreign file: %s", out);
    snprintf(cmd, sizeof cmd, "'%s' --config '%s/tools.h5'", info, dir);
    CHECK(tt_run(cmd, out, sizeof out) == 0 && strncmp(out, "[run]\nname = synthetic\n", 23) == 0,
          "--config prints the INI text: %s", out);
    snprintf(cmd, sizeof cmd, "'%s' --help", info);
    CHECK(tt_run(cmd, out, sizeof out) == 0 && strstr(out, "example"), "--help: %s", out);
    snprintf(cmd, sizeof cmd, "'%s'", info);
    CHECK(tt_run(cmd, out, sizeof out) == 2 && strstr(out, "usage"), "no argument: %s", out);
}

/* A copy of rec with one bit of dataset ds flipped: --verify names it. */
static void test_verify_flip(const char *rec, const char *ds)
{
    char cmd[4096], out[16384], want[256];
    const char *copy = tt_path(dir, "flipped.h5");
    snprintf(cmd, sizeof cmd, "cp '%s' '%s' && '%s' '%s' %s", rec, copy, flip, copy, ds);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "h5flip %s: %s", ds, out);
    snprintf(cmd, sizeof cmd, "'%s' --verify '%s'", info, copy);
    CHECK(tt_run(cmd, out, sizeof out) == 1, "--verify after a flip in %s: exit status:\n%s", ds, out);
    snprintf(want, sizeof want, "corrupt  %s: data error detected by Fletcher32 checksum", ds);
    tt_expect(out, want);
    tt_expect(out, "1 dataset(s) corrupt");
    tt_expect(out, strcmp(ds, "/series/step") ? "OK       /series/step\n" : "OK       /series/t_days\n");
}

static void test_verify(const char *rec)
{
    char cmd[2048], out[16384];
    snprintf(cmd, sizeof cmd, "'%s' --verify '%s'", info, rec);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "--verify of an intact record: exit status:\n%s", out);
    tt_expect(out, "OK       /series/volume_mm3\n");
    tt_expect(out, "OK       /lattice/xyz\n");
    tt_expect(out, "every dataset reads back");
    CHECK(!strstr(out, "corrupt"), "--verify of an intact record: %s", out);
    const char *flipped[] = {"/series/volume_mm3", "/cavity/ijk", "/fields/strain_energy", "/lattice/xyz"};
    for (size_t i = 0; i < sizeof flipped / sizeof *flipped; i++)
        test_verify_flip(rec, flipped[i]);
    snprintf(cmd, sizeof cmd, "'%s' --verify '%s/nope.h5'", info, dir);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, "nope.h5"), "--verify of a missing file: %s", out);
}

static const char *figpath(const char *name)
{
    return tt_path(tt_path(dir, "fig"), name);
}

static void test_plot(const char *rec)
{
    char cmd[4096], out[16384], csv[1024];
    snprintf(csv, sizeof csv, "%s/measured.csv", dir);
    FILE *f = fopen(csv, "w");
    fputs("# synthetic measurements\nday,volume_cm3,radius_cm\n0,0.14,0.32\n2,0.07,0.25\n", f);
    fclose(f);
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s/fig' --data '%s' --steps 0,4 --force", plot, rec, dir,
             csv);
    CHECK(tt_run(cmd, out, sizeof out) == 0, "bct-plot exit status:\n%s", out);
    /* Measured points are drawn in vermillion (213, 94, 0). */
    CHECK(tt_check_png(figpath("volume.png"), 900, 600, 213, 94, 0) > 50, "measured points on volume.png");
    tt_check_png(figpath("diameters.png"), 900, 600, 0, 114, 178);
    tt_check_png(figpath("centroid.png"), 900, 600, 0, 114, 178);
    /* Cavity sites are drawn in (31, 64, 115): fewer at step 4 than at step 0. */
    long c0 = tt_check_png(figpath("sections_step0000.png"), 1500, 580, 31, 64, 115);
    long c4 = tt_check_png(figpath("sections_step0004.png"), 1500, 580, 31, 64, 115);
    CHECK(c0 > 1000 && c4 < c0 * 0.7, "cavity pixels shrink: step 0 %ld, step 4 %ld", c0, c4);
    tt_check_png(figpath("strain_energy_step0000.png"), 1500, 580, 253, 231, 37);
    tt_check_png(figpath("tgf_step0004.png"), 1500, 580, 68, 1, 84);
    tt_expect(out, "/fig/tgf_step0004.png");
}

static void test_plot_errors(const char *rec)
{
    char cmd[4096], out[8192], png[1100];
    snprintf(png, sizeof png, "%s/fig2/volume.png", dir);
    remove(png);
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s/fig2' --steps 99", plot, rec, dir);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, "step 99 is not in the record") &&
          strstr(out, rec), "missing step: %s", out);
    CHECK(access(png, F_OK) != 0, "a refused step must leave nothing written (%s)", png);
    snprintf(cmd, sizeof cmd, "'%s' '%s/nope.h5' --out '%s/fig2'", plot, dir, dir);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, "nope.h5"), "missing record: %s", out);
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s/fig2' --data '%s/none.csv'", plot, rec, dir, dir);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, "none.csv"), "missing csv: %s", out);
    /* The figures of test_plot exist: refused without --force, redone with it. */
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s/fig' --steps 0 --what series", plot, rec, dir);
    CHECK(tt_run(cmd, out, sizeof out) == 1 && strstr(out, "fig/volume.png: exists") &&
          strstr(out, "--force"), "existing PNG refused: %s", out);
    snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s/fig' --steps 0 --what series --force", plot,
             rec, dir);
    CHECK(tt_run(cmd, out, sizeof out) == 0 && strstr(out, "fig/centroid.png"), "--force: %s", out);
    snprintf(cmd, sizeof cmd, "'%s' '%s' --bogus 1", plot, rec);
    CHECK(tt_run(cmd, out, sizeof out) == 2 && strstr(out, "usage"), "bad option: %s", out);
    snprintf(cmd, sizeof cmd, "'%s' --help", plot);
    CHECK(tt_run(cmd, out, sizeof out) == 0 && strstr(out, "example"), "--help: %s", out);
}

/* The message after "TOOL: " on the first line of out ("" if none). */
static const char *message_of(char *out, const char *tool)
{
    char *m = strstr(out, tool);
    if (!m)
        return "";
    m += strlen(tool);
    m[strcspn(m, "\n")] = 0;
    return m;
}

/* CSV files bct fit refuses: bct-plot refuses them too, with fit's words. */
static void test_plot_data_refused(const char *rec)
{
    static const char *const bad[][2] = {
        /* the empty volume cell: plotted as volume 0.32 cm^3 before */
        {"empty_cell.csv", "day,volume_cm3,radius_cm\n0,,0.32\n2,0.07,0.25\n"},
        {"bad_number.csv", "# visits\nday,volume_cm3\n0,0.14\n2,0.1O\n"},
        {"days_back.csv", "day,volume_cm3\n0,0.14\n4,0.1\n2,0.07\n"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        char csv[1100], cmd[4096], pout[8192], fout[8192];
        snprintf(csv, sizeof csv, "%s/%s", dir, bad[i][0]);
        FILE *f = fopen(csv, "w");
        fputs(bad[i][1], f);
        fclose(f);
        snprintf(cmd, sizeof cmd, "'%s' '%s' --out '%s/fig3' --data '%s' --what series", plot, rec, dir, csv);
        int prc = tt_run(cmd, pout, sizeof pout);
        snprintf(cmd, sizeof cmd, "'%s' --config '%s' --data '%s'", fit, fit_config, csv);
        int frc = tt_run(cmd, fout, sizeof fout);
        const char *pm = message_of(pout, "bct-plot: "), *fm = message_of(fout, "bct-fit: ");
        CHECK(frc == 1 && strstr(fm, csv), "bct-fit refuses %s naming it: exit %d, `%s`", bad[i][0], frc, fm);
        CHECK(prc == 1, "bct-plot --data %s: exit %d, want 1:\n%s", bad[i][0], prc, pout);
        CHECK(*fm && !strcmp(pm, fm), "bct-plot and bct-fit differ on %s:\n  plot: %s\n  fit:  %s", bad[i][0],
              pm, fm);
    }
    char png[1100];
    snprintf(png, sizeof png, "%s/fig3/volume.png", dir);
    CHECK(access(png, F_OK) != 0, "refused data must leave no figure (%s)", png);
}

int main(int argc, char **argv)
{
    if (argc != 7) {
        fprintf(stderr, "usage: test_tools BCT_INFO BCT_PLOT H5FLIP BCT_FIT FIT_CONFIG WORKDIR\n");
        return 2;
    }
    info = argv[1];
    plot = argv[2];
    flip = argv[3];
    fit = argv[4];
    fit_config = argv[5];
    dir = argv[6];
    mkdir(dir, 0755);
    char rec[1024];
    bct_error err = { 0 };
    snprintf(rec, sizeof rec, "%s/tools.h5", dir);
    CHECK(syn_write(rec, NSTEPS, &err) == 0, "%s", err.msg);
    test_info(rec);
    test_info_errors();
    test_verify(rec);
    test_plot(rec);
    test_plot_errors(rec);
    test_plot_data_refused(rec);
    if (check_failures)
        fprintf(stderr, "test_tools: %d failures\n", check_failures);
    else
        printf("test_tools: ok\n");
    return check_failures ? 1 : 0;
}
