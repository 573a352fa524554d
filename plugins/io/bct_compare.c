/* bct_compare.c - `bct-compare A.h5 B.h5` (called by `bct compare`): two run
 * records side by side, typically one mechanics healed by two models (a
 * ca-hcp run and its `bct replay --swap healing=levelset`). Prints per record
 * its healing plugin, rows and closure day; over the days both records cover,
 * the cavity volume, diameters and centroid displacement of both and their
 * difference B - A; and summary figures (max and rms volume difference, the
 * largest centroid difference, the closure-day difference), also as JSON with
 * --json. With --out, three PNG figures showing both records. Exit 0 on
 * success, 1 when a record cannot be read (the message names it) or an output
 * cannot be written, 2 on bad usage. */
#include "json_out.h"
#include "plot_axes.h"
#include "record.h"

#include <fontconfig/fontconfig.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_DAYS 256
#define DEFAULT_ROWS 15
/* Days closer than this are one day: t_days = step * dt rounds differently
 * in records of different dt. */
#define DAY_EPS 1e-9

typedef struct options {
    const char *path[2], *out, *json;
    int every;                      /* table: every N-th day; 0 = about DEFAULT_ROWS rows */
    double days[MAX_DAYS];          /* table: these days instead (ndays > 0) */
    int ndays;
    int force;                      /* overwrite existing outputs */
} options;

/* One record and what is derived from its rows. */
typedef struct side {
    const char *path, *label;       /* label: "A" or "B" */
    bct_record_reader *rd;
    const bct_record_meta *meta;
    const bct_record_row *rows;
    size_t n;
    char healing[128];              /* "plugin version" */
    double v0_cm3;                  /* volume of the first row */
    double closure_day;             /* first closed day; without closure the minimum's */
    int closed;
} side;

/* The compared quantities of one record at one day (NaN: undefined there). */
typedef struct sample {
    double v_cm3, diam_mm[3], disp_mm[3];
} sample;

typedef struct summary {
    double lo, hi;                  /* the shared days */
    double max_dv_cm3, max_dv_day, rms_dv_cm3;
    double max_ddisp_mm, max_ddisp_day;
    double closure_diff_days;
} summary;

typedef struct cmp {
    options opt;
    side s[2];
    double *days;                   /* the union of both records' shared days; owned */
    size_t ndays;
    summary sum;
} cmp;

/* A value of row i of a record: component comp of a quantity, in display units. */
typedef double (*row_value)(const side *s, size_t i, int comp);

static void usage(FILE *f)
{
    fputs("usage: bct-compare A.h5 B.h5 [--every N | --days D1,D2,...] [--out DIR]\n"
          "                   [--format png|pdf|svg] [--json FILE] [--force]\n"
          "Compares two bct run records, e.g. one healing model against another on the\n"
          "same mechanics. Prints, per record, the healing plugin, rows, days, dt,\n"
          "lattice, day-0 volume and closure day (the first day the cavity is closed;\n"
          "without closure, the day of its smallest volume); notes when the lattices,\n"
          "time steps or wounds differ (records are compared in days and mm) and when a\n"
          "writer has not closed its record (still running or killed: read as far as\n"
          "written). Then, over the days both records cover, both interpolated linearly\n"
          "onto the union of their days: volume (cm^3), centroid displacement from day 0\n"
          "(mm) and the x, y, z diameters (mm) of A and B and the difference B - A; and\n"
          "the summary: max |dV| (cm^3 and % of A's day-0 volume), rms dV over time,\n"
          "max distance between the two centroid displacements (mm), closure-day\n"
          "difference B - A (days).\n"
          "  --every N      print every N-th of those days (default: about 15 rows; the\n"
          "                 last day always); the summary uses every day\n"
          "  --days LIST    print these days instead (days outside the shared ones skipped)\n"
          "  --out DIR      write compare_volume.png, compare_diameters.png,\n"
          "                 compare_centroid.png (both records, A solid, B dashed)\n"
          "  --format F     png (default), pdf or svg: the figures' format and extension\n"
          "  --json FILE    write the summary figures as JSON\n"
          "  --force        overwrite existing PNG and JSON files (refused otherwise)\n"
          "  -o is --out, -f --force; --opt=value works too; --version\n"
          "\n"
          "example:\n"
          "  bct replay runs/ca-1a2b.h5 --swap healing=levelset --run-id ls\n"
          "  bct-compare runs/ca-1a2b.h5 ls.h5 --out figures --json compare.json\n", f);
}

/* ---- arguments -------------------------------------------------------------- */

/* --days and --every, checked as they are read. */
static gboolean compare_option(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    options *o = data;
    if (!strcmp(name, "--days")) {
        o->ndays = plot_parse_list(value, o->days, MAX_DAYS);
        for (int i = 0; i < o->ndays; i++)
            if (!(o->days[i] >= 0))
                o->ndays = -1;
        if (o->ndays <= 0)
            return bct_cli_bad_value(error, "--days %s: days >= 0, D1,D2,... (at most %d)", value, MAX_DAYS);
    } else if (!strcmp(name, "--every")) {
        char *end;
        long v = strtol(value, &end, 10);
        if (end == value || *end || v < 1 || v > 1000000)
            return bct_cli_bad_value(error, "--every %s: a whole number from 1 to 1000000", value);
        o->every = (int)v;
    }
    return TRUE;
}

/* -1 to go on, else the exit code (0 after --help or --version, 2 after a
 * usage error, message printed). */
static int parse_args(options *o, int argc, char **argv)
{
    const GOptionEntry entries[] = {
        {"out", 'o', 0, G_OPTION_ARG_FILENAME, &o->out, NULL, NULL},
        {"json", 0, 0, G_OPTION_ARG_FILENAME, &o->json, NULL, NULL},
        {"every", 0, 0, G_OPTION_ARG_CALLBACK, compare_option, NULL, NULL},
        {"days", 0, 0, G_OPTION_ARG_CALLBACK, compare_option, NULL, NULL},
        {"format", 0, 0, G_OPTION_ARG_CALLBACK, plot_format_option, NULL, NULL},
        {"force", 'f', 0, G_OPTION_ARG_NONE, &o->force, NULL, NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    bct_cli cli = {.name = "bct-compare", .usage = usage, .entries = entries, .data = o,
                   .min_operands = 2, .max_operands = 2, .operands = "two records, A.h5 and B.h5,"};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    if (o->every && o->ndays)
        return bct_cli_error(&cli, "--every and --days exclude each other");
    o->path[0] = ops[0];
    o->path[1] = ops[1];
    return -1;
}

/* ---- one record ------------------------------------------------------------- */

static double volume_cm3(const side *s, size_t i, int comp)
{
    (void)comp;
    return s->rows[i].volume_mm3 / 1000;
}

/* Diameters and centroid are undefined once the cavity is empty: NaN. */
static double diameter_mm(const side *s, size_t i, int axis)
{
    return s->rows[i].volume_mm3 > 0 ? s->rows[i].diameters_mm[axis] : NAN;
}

static double displacement_mm(const side *s, size_t i, int axis)
{
    const bct_record_row *r = &s->rows[i];
    return r->volume_mm3 > 0 ? r->centroid_mm[axis] - s->rows[0].centroid_mm[axis] : NAN;
}

/* get(s, ., comp) at day t: the row's value on a row's day, linear between
 * the two rows around t otherwise (NaN when one is NaN or t is outside). */
static double interp(const side *s, row_value get, int comp, double t)
{
    if (t < s->rows[0].t_days - DAY_EPS)
        return NAN;
    size_t lo = 0, hi = s->n;       /* lo: the last row with t_days <= t */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (s->rows[mid].t_days <= t + DAY_EPS)
            lo = mid;
        else
            hi = mid;
    }
    double t0 = s->rows[lo].t_days;
    if (fabs(t - t0) <= DAY_EPS)
        return get(s, lo, comp);
    if (lo + 1 >= s->n)
        return NAN;
    double w = (t - t0) / (s->rows[lo + 1].t_days - t0);
    return (1 - w) * get(s, lo, comp) + w * get(s, lo + 1, comp);
}

static void sample_at(const side *s, double t, sample *out)
{
    out->v_cm3 = interp(s, volume_cm3, 0, t);
    for (int a = 0; a < 3; a++) {
        out->diam_mm[a] = interp(s, diameter_mm, a, t);
        out->disp_mm[a] = interp(s, displacement_mm, a, t);
    }
}

static double magnitude(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* The first day the cavity is closed (the closed flag, or a volume at the
 * rounding level of V0: a level-set volume need not be exactly 0); without
 * one, the day of the smallest volume, so two unclosed runs still compare. */
static void find_closure(side *s)
{
    size_t imin = 0;
    for (size_t i = 0; i < s->n; i++) {
        if (s->rows[i].closed || s->rows[i].volume_mm3 <= 1e-9 * s->rows[0].volume_mm3) {
            s->closed = 1;
            s->closure_day = s->rows[i].t_days;
            return;
        }
        if (s->rows[i].volume_mm3 < s->rows[imin].volume_mm3)
            imin = i;
    }
    s->closure_day = s->rows[imin].t_days;
}

static int open_side(side *s, const char *path, const char *label)
{
    bct_error err = { 0 };
    s->path = path;
    s->label = label;
    s->rd = bct_record_open(path, &err);
    if (!s->rd) {
        fprintf(stderr, "bct-compare: %s\n", err.msg);
        return -1;
    }
    s->meta = bct_record_reader_meta(s->rd);
    s->rows = bct_record_reader_rows(s->rd, &s->n);
    if (s->n == 0) {
        fprintf(stderr, "bct-compare: %s: the record has no rows: nothing to compare\n", path);
        return -1;
    }
    const char *p = s->meta->plugins[BCT_ROLE_HEALING], *v = s->meta->plugin_versions[BCT_ROLE_HEALING];
    snprintf(s->healing, sizeof s->healing, "%s%s%s", p ? p : "(none)", v && v[0] ? " " : "",
             v ? v : "");
    s->v0_cm3 = s->rows[0].volume_mm3 / 1000;
    find_closure(s);
    return 0;
}

/* ---- both records ----------------------------------------------------------- */

/* c->days: the days of both records within the days both cover, ascending,
 * each once (the union grid: both curves are linear between its days, so
 * maxima and the rms of the difference are exact). -1 out of memory. */
static int build_days(cmp *c)
{
    const side *a = &c->s[0], *b = &c->s[1];
    c->sum.lo = fmax(a->rows[0].t_days, b->rows[0].t_days);
    c->sum.hi = fmin(a->rows[a->n - 1].t_days, b->rows[b->n - 1].t_days);
    c->days = malloc((a->n + b->n) * sizeof *c->days);
    if (!c->days)
        return -1;
    for (size_t i = 0, j = 0; i < a->n || j < b->n;) {
        int from_a = j >= b->n || (i < a->n && a->rows[i].t_days <= b->rows[j].t_days);
        double t = from_a ? a->rows[i++].t_days : b->rows[j++].t_days;
        if (t < c->sum.lo - DAY_EPS || t > c->sum.hi + DAY_EPS)
            continue;
        if (c->ndays == 0 || t - c->days[c->ndays - 1] > DAY_EPS)
            c->days[c->ndays++] = t;
    }
    return 0;
}

/* Distance between the two centroid displacements (NaN where a cavity is closed). */
static double disp_diff(const sample *a, const sample *b)
{
    double d[3];
    for (int k = 0; k < 3; k++)
        d[k] = b->disp_mm[k] - a->disp_mm[k];
    return magnitude(d);
}

/* The summary over every union day. rms dV is over time: dV is linear on each
 * interval of the grid, so the integral of dV^2 is exact there. */
static void summarise(cmp *c)
{
    summary *m = &c->sum;
    double integral = 0, prev = 0;
    m->max_dv_cm3 = m->max_dv_day = m->rms_dv_cm3 = NAN;
    m->max_ddisp_mm = m->max_ddisp_day = NAN;
    for (size_t k = 0; k < c->ndays; k++) {
        sample a, b;
        sample_at(&c->s[0], c->days[k], &a);
        sample_at(&c->s[1], c->days[k], &b);
        double dv = b.v_cm3 - a.v_cm3, dd = disp_diff(&a, &b);
        if (k == 0 || fabs(dv) > m->max_dv_cm3) {
            m->max_dv_cm3 = fabs(dv);
            m->max_dv_day = c->days[k];
        }
        if (!isnan(dd) && (isnan(m->max_ddisp_mm) || dd > m->max_ddisp_mm)) {
            m->max_ddisp_mm = dd;
            m->max_ddisp_day = c->days[k];
        }
        if (k > 0)
            integral += (c->days[k] - c->days[k - 1]) * (prev * prev + prev * dv + dv * dv) / 3;
        prev = dv;
    }
    double span = m->hi - m->lo;
    if (c->ndays)
        m->rms_dv_cm3 = span > 0 ? sqrt(integral / span) : fabs(prev);
    m->closure_diff_days = c->s[1].closure_day - c->s[0].closure_day;
}

/* ---- the printout ----------------------------------------------------------- */

/* A right-aligned number of a table, "-" when undefined. */
static void cell(double v, int width, int prec)
{
    if (isfinite(v))
        printf(" %*.*f", width, prec, v);
    else
        printf(" %*s", width, "-");
}

static void print_records(const cmp *c)
{
    printf("     %-20s %5s %15s %7s %22s %10s %-22s %s\n", "healing plugin", "rows", "days (d)",
           "dt (d)", "lattice (site radius)", "V0 (cm^3)", "  closure", "record");
    for (int k = 0; k < 2; k++) {
        const side *s = &c->s[k];
        const bct_record_meta *m = s->meta;
        char days[64], lat[64], clo[64];
        snprintf(days, sizeof days, "%.6g to %.6g", s->rows[0].t_days, s->rows[s->n - 1].t_days);
        snprintf(lat, sizeof lat, "%d x %d x %d (%g mm)", m->dims[0], m->dims[1], m->dims[2],
                 m->site_radius_mm);
        snprintf(clo, sizeof clo, s->closed ? "day %.6g d" : "none (min. day %.6g d)", s->closure_day);
        printf("%-4s %-20s %5zu %15s %7.4g %22s %10.4f   %-20s %s%s\n", s->label, s->healing, s->n,
               days, m->dt_days, lat, s->v0_cm3, clo, s->path,
               bct_record_reader_complete(s->rd) ? "" : "  [NOT closed by the writer]");
    }
}

static int same3(const double a[3], const double b[3])
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Says what differs between the two records beyond the healing model. */
static void print_notes(const cmp *c)
{
    const bct_record_meta *a = c->s[0].meta, *b = c->s[1].meta;
    const char *ma = a->plugins[BCT_ROLE_MECHANICS], *mb = b->plugins[BCT_ROLE_MECHANICS];
    printf("mechanics: A %s, B %s\n", ma ? ma : "(none)", mb ? mb : "(none)");
    if (a->dims[0] != b->dims[0] || a->dims[1] != b->dims[1] || a->dims[2] != b->dims[2] ||
        a->site_radius_mm != b->site_radius_mm || !same3(a->origin_mm, b->origin_mm))
        printf("note: the lattices differ (see above): compared in days and mm\n");
    if (a->dt_days != b->dt_days)
        printf("note: the time steps differ (A %g d, B %g d): compared in days\n", a->dt_days,
               b->dt_days);
    if (a->wound_radius_mm != b->wound_radius_mm || !same3(a->wound_center_mm, b->wound_center_mm) ||
        !same3(a->wound_axes_mm, b->wound_axes_mm))
        printf("note: the initial wounds differ (A radius %g mm, B %g mm)\n", a->wound_radius_mm,
               b->wound_radius_mm);
    for (int k = 0; k < 2; k++)
        if (!bct_record_reader_complete(c->s[k].rd))
            printf("note: %s (%s) was NOT closed by its writer (still running, or killed): "
                   "compared as far as written\n", c->s[k].label, c->s[k].path);
}

/* The days the tables show into out (room for c->ndays or opt.ndays); their count. */
static size_t table_days(const cmp *c, double *out)
{
    size_t n = 0;
    if (c->opt.ndays) {
        for (int i = 0; i < c->opt.ndays; i++) {
            double t = c->opt.days[i];
            if (t >= c->sum.lo - DAY_EPS && t <= c->sum.hi + DAY_EPS)
                out[n++] = t;
            else
                printf("note: day %g is outside the shared days: skipped\n", t);
        }
        return n;
    }
    size_t every = c->opt.every ? (size_t)c->opt.every : (c->ndays + DEFAULT_ROWS - 1) / DEFAULT_ROWS;
    for (size_t k = 0; k < c->ndays; k++)
        if (k % (every ? every : 1) == 0 || k == c->ndays - 1)
            out[n++] = c->days[k];
    return n;
}

static void print_volume_table(const cmp *c, const double *days, size_t n)
{
    printf("\nvolume and centroid displacement from day 0, B - A "
           "(%% of V0: of A's day-0 volume):\n");
    printf("%9s %11s %11s %11s %9s %12s %12s %14s\n", "day (d)", "V_A (cm^3)", "V_B (cm^3)",
           "dV (cm^3)", "dV (%V0)", "disp_A (mm)", "disp_B (mm)", "|dA-dB| (mm)");
    for (size_t k = 0; k < n; k++) {
        sample a, b;
        sample_at(&c->s[0], days[k], &a);
        sample_at(&c->s[1], days[k], &b);
        double dv = b.v_cm3 - a.v_cm3;
        printf("%9.4g", days[k]);
        cell(a.v_cm3, 11, 4);
        cell(b.v_cm3, 11, 4);
        cell(dv, 11, 4);
        cell(c->s[0].v0_cm3 > 0 ? 100 * dv / c->s[0].v0_cm3 : NAN, 9, 2);
        cell(magnitude(a.disp_mm), 12, 3);
        cell(magnitude(b.disp_mm), 12, 3);
        cell(disp_diff(&a, &b), 14, 3);
        printf("\n");
    }
}

static void print_diameter_table(const cmp *c, const double *days, size_t n)
{
    printf("\ndiameters x, y, z (mm), B - A (\"-\": the cavity is closed):\n");
    printf("%9s %8s %8s %8s %8s %8s %8s %8s %8s %8s\n", "day (d)", "A x", "A y", "A z", "B x",
           "B y", "B z", "B-A x", "B-A y", "B-A z");
    for (size_t k = 0; k < n; k++) {
        sample a, b;
        sample_at(&c->s[0], days[k], &a);
        sample_at(&c->s[1], days[k], &b);
        printf("%9.4g", days[k]);
        for (int q = 0; q < 9; q++) {
            const double *d = q < 3 ? a.diam_mm : b.diam_mm;
            cell(q < 6 ? d[q % 3] : b.diam_mm[q % 3] - a.diam_mm[q % 3], 8, 2);
        }
        printf("\n");
    }
}

static void print_summary(const cmp *c)
{
    const summary *m = &c->sum;
    const side *a = &c->s[0], *b = &c->s[1];
    printf("\nsummary, B - A over the shared days %.6g to %.6g d (both interpolated linearly "
           "onto the union of their days, %zu days):\n", m->lo, m->hi, c->ndays);
    printf("  max |dV|               %.6g cm^3 = %.6g %% of V0 (A, %.6g cm^3), at day %.6g d\n",
           m->max_dv_cm3, a->v0_cm3 > 0 ? 100 * m->max_dv_cm3 / a->v0_cm3 : NAN, a->v0_cm3,
           m->max_dv_day);
    printf("  rms dV                 %.6g cm^3 (over time)\n", m->rms_dv_cm3);
    if (isnan(m->max_ddisp_mm))
        printf("  max |d centroid disp|  undefined (no shared day with both cavities open)\n");
    else
        printf("  max |d centroid disp|  %.6g mm, at day %.6g d (days with both cavities open)\n",
               m->max_ddisp_mm, m->max_ddisp_day);
    printf("  closure day            A %.6g d%s, B %.6g d%s: B - A = %.6g d%s\n", a->closure_day,
           a->closed ? "" : " (not closed: min. volume)", b->closure_day,
           b->closed ? "" : " (not closed: min. volume)", m->closure_diff_days,
           a->closed && b->closed ? "" : " (not both closed)");
}

/* ---- JSON --------------------------------------------------------------------- */

static void json_side(JsonBuilder *b, const char *key, const side *s)
{
    json_builder_set_member_name(b, key);
    json_builder_begin_object(b);
    bct_json_string(b, "path", s->path);
    bct_json_string(b, "healing", s->meta->plugins[BCT_ROLE_HEALING]);
    bct_json_int(b, "rows", (long long)s->n);
    bct_json_bool(b, "complete", bct_record_reader_complete(s->rd));
    bct_json_bool(b, "closed", s->closed);
    bct_json_number(b, "dt_days", s->meta->dt_days);
    bct_json_number(b, "v0_cm3", s->v0_cm3);
    bct_json_number(b, "closure_day", s->closure_day);
    json_builder_end_object(b);
}

static int write_json(const cmp *c)
{
    const summary *m = &c->sum;
    JsonBuilder *b = json_builder_new();
    json_builder_begin_object(b);
    json_side(b, "a", &c->s[0]);
    json_side(b, "b", &c->s[1]);
    bct_json_string(b, "grid", "union of both records' days");
    bct_json_int(b, "days", (long long)c->ndays);
    bct_json_number(b, "shared_from_day", m->lo);
    bct_json_number(b, "shared_to_day", m->hi);
    bct_json_number(b, "max_abs_dV_cm3", m->max_dv_cm3);
    bct_json_number(b, "max_abs_dV_percent_of_v0_a",
                    c->s[0].v0_cm3 > 0 ? 100 * m->max_dv_cm3 / c->s[0].v0_cm3 : NAN);
    bct_json_number(b, "max_abs_dV_day", m->max_dv_day);
    bct_json_number(b, "rms_dV_cm3", m->rms_dv_cm3);
    bct_json_number(b, "max_centroid_disp_diff_mm", m->max_ddisp_mm);
    bct_json_number(b, "max_centroid_disp_diff_day", m->max_ddisp_day);
    bct_json_number(b, "closure_day_diff_days", m->closure_diff_days);
    bct_json_bool(b, "both_closed", c->s[0].closed && c->s[1].closed);
    json_builder_end_object(b);
    bct_error err = { 0 };
    int rc = bct_json_write(b, c->opt.json, &err);
    g_object_unref(b);
    if (rc) {
        fprintf(stderr, "bct-compare: %s\n", err.msg);
        return -1;
    }
    printf("%s\n", c->opt.json);
    return 0;
}

/* ---- figures ------------------------------------------------------------------ */

static const char *const FIGURES[3] = { "compare_volume.png", "compare_diameters.png",
                                        "compare_centroid.png" };

/* Every output may be written (so a refusal leaves nothing half done). */
static int check_outputs(const cmp *c)
{
    char path[4096];
    for (int f = 0; f < 3 && c->opt.out; f++)
        if (plot_output_path(path, sizeof path, c->opt.out, FIGURES[f], c->opt.force) < 0)
            return -1;
    return c->opt.json ? plot_may_write(c->opt.json, c->opt.force) : 0;
}

/* Smallest and largest defined value of get over both records, and the last day. */
static void value_range(const cmp *c, row_value get, int ncomp, double *lo, double *hi,
                        double *tmax)
{
    *lo = *hi = *tmax = 0;
    for (int k = 0; k < 2; k++)
        for (size_t i = 0; i < c->s[k].n; i++) {
            *tmax = fmax(*tmax, c->s[k].rows[i].t_days);
            for (int q = 0; q < ncomp; q++) {
                double v = get(&c->s[k], i, q);
                *lo = isnan(v) ? *lo : fmin(*lo, v);
                *hi = isnan(v) ? *hi : fmax(*hi, v);
            }
        }
}

/* Component q of get over the record's own rows (not interpolated). -1 out of memory. */
static int draw_record(const plot_axes *a, const side *s, row_value get, int q, plot_rgb col,
                       int dashed)
{
    double *t = malloc(s->n * sizeof *t), *y = malloc(s->n * sizeof *y);
    if (!t || !y) {
        free(t);
        free(y);
        return -1;
    }
    for (size_t i = 0; i < s->n; i++) {
        t[i] = s->rows[i].t_days;
        y[i] = get(s, i, q);
    }
    plot_line(a, t, y, s->n, col, 2.2, dashed);
    free(t);
    free(y);
    return 0;
}

/* Legend: one component (ncomp 1) is coloured by record; several are coloured
 * by component and two grey entries tell the records apart. */
static void pair_legend(const plot_axes *a, const cmp *c, const char *const *comp, int ncomp,
                        int left)
{
    plot_legend_entry e[5];
    char name[2][192];
    size_t n = 0;
    for (int q = 0; q < ncomp && ncomp > 1; q++)
        e[n++] = (plot_legend_entry){ comp[q], plot_palette[q], 2.2, 0, -1 };
    for (int k = 0; k < 2; k++) {
        const char *base = strrchr(c->s[k].path, '/');
        snprintf(name[k], sizeof name[k], "%s: %s (%s)", c->s[k].label, c->s[k].healing,
                 base ? base + 1 : c->s[k].path);
        plot_rgb col = ncomp > 1 ? (plot_rgb){ 0.35, 0.35, 0.35 } : plot_palette[k];
        e[n++] = (plot_legend_entry){ name[k], col, 2.2, k == 1, -1 };
    }
    plot_legend(a, e, n, left);
}

/* One figure of both records, A solid, B dashed. */
static int plot_pair(const cmp *c, int fig, const char *title, const char *ylabel, row_value get,
                     const char *const *comp, int ncomp, int legend_left)
{
    double lo, hi, tmax;
    value_range(c, get, ncomp, &lo, &hi, &tmax);
    double pad = 0.05 * (hi - lo);
    plot_axes a;
    cairo_surface_t *sf = plot_series_begin(&a, tmax, lo < 0 ? lo - pad : 0, hi + pad, title, ylabel);
    int rc = 0;
    for (int k = 0; k < 2; k++)
        for (int q = 0; q < ncomp; q++)
            rc |= draw_record(&a, &c->s[k], get, q, plot_palette[ncomp > 1 ? q : k], k == 1);
    pair_legend(&a, c, comp, ncomp, legend_left);
    cairo_destroy(a.cr);
    if (rc < 0) {
        cairo_surface_destroy(sf);
        fprintf(stderr, "bct-compare: out of memory drawing %s\n", FIGURES[fig]);
        return -1;
    }
    return plot_save_figure(sf, c->opt.out, FIGURES[fig], c->opt.force);
}

static int plot_all(const cmp *c)
{
    static const char *const axes[3] = { "x", "y", "z" };
    static const char *const diam[3] = { "x diameter", "y diameter", "z diameter" };
    if (plot_make_dir(c->opt.out) < 0)
        return -1;
    if (plot_pair(c, 0, "Cavity volume", "cavity volume (cm\xc2\xb3)", volume_cm3, NULL, 1, 0) < 0 ||
        plot_pair(c, 1, "Cavity diameters", "diameter (mm)", diameter_mm, diam, 3, 0) < 0 ||
        plot_pair(c, 2, "Cavity centroid displacement from day 0", "displacement (mm)",
                  displacement_mm, axes, 3, 1) < 0)
        return -1;
    return 0;
}

/* ---- driver ------------------------------------------------------------------- */

static int run(cmp *c)
{
    if (open_side(&c->s[0], c->opt.path[0], "A") < 0 || open_side(&c->s[1], c->opt.path[1], "B") < 0)
        return -1;
    if (check_outputs(c) < 0)
        return -1;
    if (build_days(c) < 0) {
        fprintf(stderr, "bct-compare: out of memory\n");
        return -1;
    }
    summarise(c);
    print_records(c);
    print_notes(c);
    if (c->ndays == 0) {
        printf("no shared days: A covers %.6g to %.6g d, B %.6g to %.6g d\n",
               c->s[0].rows[0].t_days, c->s[0].rows[c->s[0].n - 1].t_days,
               c->s[1].rows[0].t_days, c->s[1].rows[c->s[1].n - 1].t_days);
    } else {
        double *shown = malloc((c->ndays + MAX_DAYS) * sizeof *shown);
        if (!shown) {
            fprintf(stderr, "bct-compare: out of memory\n");
            return -1;
        }
        size_t n = table_days(c, shown);
        print_volume_table(c, shown, n);
        print_diameter_table(c, shown, n);
        free(shown);
        print_summary(c);
    }
    if (c->opt.json && write_json(c) < 0)
        return -1;
    return c->opt.out ? plot_all(c) : 0;
}

int main(int argc, char **argv)
{
    cmp c;
    memset(&c, 0, sizeof c);
    plot_program = "bct-compare";
    int a = parse_args(&c.opt, argc, argv);
    if (a >= 0)
        return a;
    int rc = run(&c) < 0 ? 1 : 0;
    for (int k = 0; k < 2; k++)
        bct_record_reader_close(c.s[k].rd);
    free(c.days);
    if (c.opt.out) {
        /* Free cairo's and fontconfig's caches so leak checkers see only ours. */
        cairo_debug_reset_static_data();
        FcFini();
    }
    return rc;
}
