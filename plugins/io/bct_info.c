/* bct_info.c - `bct-info RECORD` (called by `bct info`): a summary of a run
 * record: run id, plugins per role, steps, days, closure, initial and final
 * cavity volume, where the wall time went per role, and the healed-breast
 * outcome when the mechanics reported one. Exit 0 on success,
 * 1 when the record cannot be read (the message names it), 2 on bad usage.
 * --verify reads every dataset in full and prints OK or corrupt per dataset:
 * exit 1 when one is corrupt. --snapshot OUT copies a (live) record to a
 * closed file h5dump opens. */
#include "cli_opts.h"
#include "record.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f)
{
    fputs("usage: bct-info [--config | --verify | --snapshot OUT] RECORD\n"
          "Summarises a bct run record (HDF5): run id, seed, lattice, plugins per role,\n"
          "steps and simulated days, whether and when the cavity closed, initial and\n"
          "final cavity volume, and the wall time per role (sum and mean per step).\n"
          "A record whose writer has not closed it (running, or killed) is read in\n"
          "SWMR mode and reported as not closed by the writer.\n"
          "When the mechanics reported a healed-breast outcome (record group /outcome),\n"
          "a block \"healed breast\" gives the last one (dent depth and area, volume\n"
          "deficit, nipple displacement, BRA, pBRA, pLBC, pUNR, seroma, each with its\n"
          "unit) and a table of dent, deficit, BRA and seroma per mechanics step.\n"
          "--config prints only the run's configuration (the INI text it ran with).\n"
          "--verify reads every dataset in full, so that each chunk's checksum\n"
          "(Fletcher32) is checked, and prints OK or corrupt (and why) per dataset;\n"
          "exit code 1 when one is corrupt or the file does not open.\n"
          "--snapshot OUT copies the record as it stands to the new file OUT, which\n"
          "h5dump and h5ls open: they cannot open a record while its run writes it.\n"
          "\n"
          "example:\n"
          "  bct-info runs/default-1a2b3c.h5\n"
          "  bct-info --config runs/default-1a2b3c.h5 > rerun.ini\n"
          "  bct-info --verify runs/default-1a2b3c.h5\n"
          "  bct-info --snapshot now.h5 runs/default-1a2b3c.h5 && h5dump -d /series/step now.h5\n", f);
}

static void print_plugins(const bct_record_meta *m)
{
    printf("plugins    :");
    for (int r = 0; r < 3; r++) {
        if (m->plugins[r])
            printf(" %s=%s %s", bct_record_role_names[r], m->plugins[r],
                   m->plugin_versions[r] && m->plugin_versions[r][0] ? m->plugin_versions[r] : "");
        else
            printf(" %s=(none)", bct_record_role_names[r]);
        printf("%s", r < 2 ? ";" : "\n");
    }
}

static void print_closure(const bct_record_row *rows, size_t n)
{
    for (size_t s = 0; s < n; s++)
        if (rows[s].closed) {
            printf("closure    : closed at step %d, day %.6g\n", (int)rows[s].step, rows[s].t_days);
            return;
        }
    printf("closure    : not closed by step %d, day %.6g\n", n ? (int)rows[n - 1].step : 0,
           n ? rows[n - 1].t_days : 0.0);
}

static void print_volumes(const bct_record_row *rows, size_t n)
{
    if (n == 0) {
        printf("volume     : no steps recorded\n");
        return;
    }
    double v0 = rows[0].volume_mm3, v1 = rows[n - 1].volume_mm3;
    printf("volume     : initial %.6g mm^3 (%.4g cm^3), final %.6g mm^3 (%.4g cm^3), "
           "final/initial %.4g\n", v0, v0 / 1000, v1, v1 / 1000, v0 > 0 ? v1 / v0 : 0.0);
    printf("diameters  : final %.4g x %.4g x %.4g mm (x, y, z)\n", rows[n - 1].diameters_mm[0],
           rows[n - 1].diameters_mm[1], rows[n - 1].diameters_mm[2]);
}

static void print_wall(const bct_record_row *rows, size_t n)
{
    double sum[3] = { 0 }, total = 0;
    for (size_t s = 0; s < n; s++)
        for (int r = 0; r < 3; r++)
            sum[r] += rows[s].wall_s[r];
    total = sum[0] + sum[1] + sum[2];
    printf("wall time  : %-10s %12s %12s %7s\n", "role", "sum s", "mean s/step", "share");
    for (int r = 0; r < 3; r++)
        printf("             %-10s %12.6g %12.6g %6.1f%%\n", bct_record_role_names[r], sum[r],
               n ? sum[r] / n : 0.0, total > 0 ? 100 * sum[r] / total : 0.0);
}

/* "value unit" of outcome quantity q (no unit for the ratios of unit "1");
 * one of four static buffers, so up to four fit in one printf. */
static const char *quantity(const double *v, int q)
{
    static char buf[4][64];
    static int next;
    char *b = buf[next++ % 4];
    const char *u = bct_outcome_units[q];
    int ratio = strcmp(u, "1") == 0;
    snprintf(b, sizeof buf[0], "%.4g%s%s", v[q], ratio ? "" : " ", ratio ? "" : u);
    return b;
}

static void print_outcome_last(const bct_record_reader *rd, int32_t step)
{
    double v[BCT_OUTCOME_N];
    bct_record_reader_outcome(rd, step, v);
    printf("healed breast (mechanics step %d, day %.6g):\n", (int)step,
           bct_record_reader_step_day(rd, step));
    printf("  dent depth          %s, area beyond 2 mm %s\n", quantity(v, BCT_OUT_DENT_DEPTH),
           quantity(v, BCT_OUT_DENT_AREA));
    printf("  volume deficit      %s\n", quantity(v, BCT_OUT_VOLUME_DEFICIT));
    printf("  nipple displacement (dx, dy, dz) = (%.4g, %.4g, %.4g) %s\n", v[BCT_OUT_NIPPLE_DX],
           v[BCT_OUT_NIPPLE_DY], v[BCT_OUT_NIPPLE_DZ], bct_outcome_units[BCT_OUT_NIPPLE_DX]);
    printf("  BRA %s, pBRA %s, pLBC %s, pUNR %s\n", quantity(v, BCT_OUT_BRA), quantity(v, BCT_OUT_PBRA),
           quantity(v, BCT_OUT_PLBC), quantity(v, BCT_OUT_PUNR));
    printf("  seroma              volume %s, pressure %s\n", quantity(v, BCT_OUT_SEROMA_VOLUME),
           quantity(v, BCT_OUT_SEROMA_PRESSURE));
    printf("  cavity (deformed)   %s, scar %s, mean skin distance %s\n",
           quantity(v, BCT_OUT_CAVITY_VOLUME), quantity(v, BCT_OUT_SCAR_VOLUME),
           quantity(v, BCT_OUT_SKIN_MEAN));
}

/* One line per mechanics step; at most about 20 (evenly spaced, the last always). */
static void print_outcome_table(const bct_record_reader *rd, const int32_t *steps, size_t n)
{
    size_t every = n > 20 ? (n + 19) / 20 : 1;
    printf("outcome    : %6s %8s %12s %15s %8s %14s\n", "step", "day", "dent mm", "deficit cm^3",
           "BRA mm", "seroma mm^3");
    for (size_t e = 0; e < n; e++) {
        double v[BCT_OUTCOME_N];
        if ((e % every && e != n - 1) || !bct_record_reader_outcome(rd, steps[e], v))
            continue;
        printf("             %6d %8.4g %12.4g %15.4g %8.4g %14.6g\n", (int)steps[e],
               bct_record_reader_step_day(rd, steps[e]), v[BCT_OUT_DENT_DEPTH],
               v[BCT_OUT_VOLUME_DEFICIT], v[BCT_OUT_BRA], v[BCT_OUT_SEROMA_VOLUME]);
    }
}

static void print_outcome(const bct_record_reader *rd)
{
    size_t n;
    const int32_t *steps = bct_record_reader_outcome_steps(rd, &n);
    if (n == 0)
        return; /* no mechanics outcome (or a record from before /outcome) */
    print_outcome_last(rd, steps[n - 1]);
    print_outcome_table(rd, steps, n);
}

/* The bct that wrote the record; records older than the attributes do not say. */
static void print_writer(const bct_record_reader *rd)
{
    char *version = bct_record_reader_root_string(rd, "bct_version");
    char *commit = bct_record_reader_root_string(rd, "bct_commit");
    if (version)
        printf("written by : bct %s (commit %s)\n", version, commit ? commit : "unknown");
    else
        printf("written by : not recorded (a bct older than its version attributes)\n");
    free(version);
    free(commit);
}

static void print_record(const char *path, const bct_record_reader *rd)
{
    const bct_record_meta *m = bct_record_reader_meta(rd);
    size_t n, nc, ne, nt;
    const bct_record_row *rows = bct_record_reader_rows(rd, &n);
    bct_record_reader_cavity_steps(rd, &nc);
    bct_record_reader_field_steps(rd, "strain_energy", &ne);
    bct_record_reader_field_steps(rd, "tgf", &nt);
    printf("record     : %s (format %d, %s)\n", path, bct_record_reader_format_version(rd),
           bct_record_reader_complete(rd) ? "closed by the writer"
                                          : "NOT closed by the writer: still running or killed; "
                                            "h5dump needs `h5clear -s` on a killed one");
    printf("run id     : %s\n", m->run_id);
    print_writer(rd);
    printf("seed       : %llu\n", (unsigned long long)m->seed);
    printf("lattice    : %d x %d x %d sites, r = %g mm, dt = %g d\n", m->dims[0], m->dims[1],
           m->dims[2], m->site_radius_mm, m->dt_days);
    printf("wound      : centre (%g, %g, %g) mm, radius %g mm", m->wound_center_mm[0],
           m->wound_center_mm[1], m->wound_center_mm[2], m->wound_radius_mm);
    if (m->wound_axes_mm[0] > 0)
        printf(" (of the volume of an ellipsoid, semi-axes %g x %g x %g mm)", m->wound_axes_mm[0],
               m->wound_axes_mm[1], m->wound_axes_mm[2]);
    printf("\n");
    print_plugins(m);
    if (n)
        printf("steps      : %zu (step %d to %d)\ndays       : %.6g to %.6g d\n", n,
               (int)rows[0].step, (int)rows[n - 1].step, rows[0].t_days, rows[n - 1].t_days);
    else
        printf("steps      : 0\n");
    print_closure(rows, n);
    print_volumes(rows, n);
    printf("stored     : %zu cavities, strain_energy at %zu steps, tgf at %zu steps\n", nc, ne, nt);
    print_wall(rows, n);
    print_outcome(rd);
}

static void print_verified(const char *name, const char *why, void *ctx)
{
    (void)ctx;
    if (why)
        printf("corrupt  /%s: %s\n", name, why);
    else
        printf("OK       /%s\n", name);
}

/* bct-info --verify RECORD: 0 when every dataset reads back, else 1. */
static int verify(const char *path)
{
    bct_error err = { 0 };
    int bad = bct_record_verify(path, print_verified, NULL, &err);
    if (bad < 0) {
        fprintf(stderr, "bct-info: %s\n", err.msg);
        return 1;
    }
    if (bad)
        fprintf(stderr, "bct-info: %s: %d dataset(s) corrupt\n", path, bad);
    else
        printf("%s: every dataset reads back (checksums hold)\n", path);
    return bad ? 1 : 0;
}

/* bct-info --snapshot OUT RECORD: 0 when OUT was written, else 1. */
static int snapshot(const char *out, const char *path)
{
    bct_error err = { 0 };
    if (bct_record_snapshot(path, out, 0, &err) < 0) {
        fprintf(stderr, "bct-info: %s\n", err.msg);
        return 1;
    }
    printf("%s\n", out);
    return 0;
}

int main(int argc, char **argv)
{
    int config = 0, check = 0;
    const char *snap = NULL;      /* owned by cli_opts until exit */
    const GOptionEntry entries[] = {
        {"config", 0, 0, G_OPTION_ARG_NONE, &config, NULL, NULL},
        {"verify", 0, 0, G_OPTION_ARG_NONE, &check, NULL, NULL},
        {"snapshot", 0, 0, G_OPTION_ARG_FILENAME, &snap, NULL, "OUT"},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    bct_cli cli = {.name = "bct-info", .usage = usage, .entries = entries,
                   .min_operands = 1, .max_operands = 1, .operands = "RECORD"};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (config + check + (snap != NULL) > 1)
        return bct_cli_error(&cli, "--config, --verify and --snapshot exclude each other");
    const char *path = ops[0];
    if (check)
        return verify(path);
    if (snap)
        return snapshot(snap, path);
    bct_error err = { 0 };
    bct_record_reader *rd = bct_record_open(path, &err);
    if (!rd) {
        fprintf(stderr, "bct-info: %s\n", err.msg);
        return 1;
    }
    if (config)
        fputs(bct_record_reader_meta(rd)->config_text, stdout);
    else
        print_record(path, rd);
    bct_record_reader_close(rd);
    return 0;
}
