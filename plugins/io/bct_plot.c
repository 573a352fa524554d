/* bct_plot.c - `bct-plot RECORD --out DIR` (called by `bct plot`): the
 * pictures of a run as PNG files (cairo): cavity volume and diameters over
 * days with measured points (thesis fig. 4.2/4.4), centroid displacement,
 * cavity cross-sections on the three central planes (fig. 4.1/4.3), and
 * strain-energy / TGF slices through the cavity centre with a colour bar,
 * and the healed breast when the mechanics reported it (plot_outcome.c).
 * Exit 0 on success, 1 on an unreadable record/CSV or a missing step, 2 on
 * bad usage. */
#include "cli_opts.h"
#include "plot_axes.h"
#include "plot_outcome.h"
#include "record.h"
#include "data.h"
#include "cavity.h"
#include "hcp.h"

#include <fontconfig/fontconfig.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PANELS_W 1500
#define PANELS_H 580

typedef struct options {
    const char *record, *out, *data;
    int32_t steps[64];
    int nsteps;                  /* 0 = first, middle and last */
    int series, sections, fields, outcome;
    int force;                   /* overwrite existing PNGs */
} options;

/* Measured points (read by bct fit's reader, data.h); NaN where not
 * measured. The arrays are owned by the plot_ctx: measured_free. */
typedef struct measured {
    size_t n;
    double *day, *volume_cm3, *diam_mm[3];
} measured;

typedef struct plot_ctx {
    options opt;
    bct_record_reader *rd;
    const bct_record_meta *meta;
    const bct_record_row *rows;
    size_t nrows;
    bct_hcp h;
    measured data;
    int written;
} plot_ctx;

static void usage(FILE *f)
{
    fputs("usage: bct-plot RECORD --out DIR [--data MEASURED.csv] [--steps S1,S2,...]\n"
          "                [--what series,sections,fields,outcome] [--format png|pdf|svg] [--force]\n"
          "Draws the pictures of a bct run record as PNG files (and a PLY) in DIR:\n"
          "  series:   volume.png (cavity volume vs days), diameters.png (x, y, z diameters\n"
          "            vs days), centroid.png (centroid displacement vs days); measured\n"
          "            points from --data are overlaid (the measured data of bct fit:\n"
          "            CSV or HDF5 with day, volume_cm3, diam_x_mm, diam_y_mm, diam_z_mm;\n"
          "            an empty cell is not measured; lines starting with # are comments)\n"
          "  sections: sections_stepN.png, tissue and cavity sites on the three central\n"
          "            planes through the initial wound centre (sites within half a layer)\n"
          "  fields:   strain_energy_stepN.png, tgf_stepN.png, slices through the cavity\n"
          "            centre with a colour bar (the latest stored field at or before N)\n"
          "  outcome:  when the mechanics reported a healed-breast outcome (record group\n"
          "            /outcome), for its last step: skin_distance.png (the signed distance\n"
          "            healed - pre-op skin on the healed skin nodes in three views, frontal\n"
          "            x-z from +y, lateral y-z from +x, top x-y from +z, nearer nodes on top,\n"
          "            blue inward / white 0 / red outward, colour bar in mm), contours.png\n"
          "            (frontal and lateral silhouettes, pre-op grey against healed; changes\n"
          "            too small to see are multiplied by 2, 5, 10, ..., the factor in the\n"
          "            legend),\n"
          "            outcome.png (dent depth, volume deficit and BRA over days) and\n"
          "            skin_healed.ply (ASCII PLY of the healed skin: x y z,\n"
          "            signed_distance_mm and its colour, for ParaView or CloudCompare);\n"
          "            nothing for a record without an outcome\n"
          "--steps picks the steps for sections and fields (default: first, middle, last).\n"
          "--format pdf or svg writes every figure as a vector PDF or SVG instead, the\n"
          "names ending .pdf or .svg (volume.pdf, ...).\n"
          "Existing PNG and PLY files are not overwritten unless --force is given.\n"
          "-o is --out, -d --data, -f --force; --opt=value works too; --version.\n"
          "\n"
          "example:\n"
          "  bct-plot runs/default-1a2b3c.h5 --out figures --data shared/data/thesis_table_4_1.csv \\\n"
          "           --steps 0,40,85\n", f);
}

/* --steps and --what, checked as they are read. */
static gboolean plot_option(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    options *o = data;
    double v[64];
    if (!strcmp(name, "--steps")) {
        int n = plot_parse_list(value, v, 64);
        for (int i = 0; i < n; i++) {
            if (!(v[i] >= 0 && v[i] <= INT32_MAX && v[i] == floor(v[i])))
                n = -1;
            else
                o->steps[i] = (int32_t)v[i];
        }
        o->nsteps = n > 0 ? n : 0;
        if (n <= 0)
            return bct_cli_bad_value(error, "--steps %s: step numbers S1,S2,... (at most 64)", value);
    } else if (!strcmp(name, "--what")) {
        o->series = strstr(value, "series") != NULL;
        o->sections = strstr(value, "sections") != NULL;
        o->fields = strstr(value, "fields") != NULL;
        o->outcome = strstr(value, "outcome") != NULL;
        if (!(o->series || o->sections || o->fields || o->outcome))
            return bct_cli_bad_value(error, "--what %s: series, sections, fields or outcome", value);
    }
    return TRUE;
}

/* -1 to go on, else the exit code (0 after --help or --version, 2 after a
 * usage error, message printed). */
static int parse_args(options *o, int argc, char **argv)
{
    memset(o, 0, sizeof *o);
    o->out = ".";
    o->series = o->sections = o->fields = o->outcome = 1;
    const GOptionEntry entries[] = {
        {"out", 'o', 0, G_OPTION_ARG_FILENAME, &o->out, NULL, NULL},
        {"data", 'd', 0, G_OPTION_ARG_FILENAME, &o->data, NULL, NULL},
        {"steps", 0, 0, G_OPTION_ARG_CALLBACK, plot_option, NULL, NULL},
        {"what", 0, 0, G_OPTION_ARG_CALLBACK, plot_option, NULL, NULL},
        {"format", 0, 0, G_OPTION_ARG_CALLBACK, plot_format_option, NULL, NULL},
        {"force", 'f', 0, G_OPTION_ARG_NONE, &o->force, NULL, NULL},
        {NULL, 0, 0, 0, NULL, NULL, NULL},
    };
    bct_cli cli = {.name = "bct-plot", .usage = usage, .entries = entries, .data = o,
                   .min_operands = 1, .max_operands = 1, .operands = "RECORD"};
    char **ops;
    int nops, rc = bct_cli_parse(&cli, argc - 1, argv + 1, &nops, &ops);
    if (rc >= 0)
        return rc;
    o->record = ops[0];
    return -1;
}

/* ---- measured data ------------------------------------------------------ */

static void measured_free(measured *m)
{
    free(m->day), free(m->volume_cm3);
    for (int a = 0; a < 3; a++)
        free(m->diam_mm[a]);
    memset(m, 0, sizeof *m);
}

/* The measured series through the reader bct fit uses (data.h), so that
 * both tools accept and refuse the same files with the same messages; the
 * columns the figures show are copied out of it. */
static int read_measured(const char *path, measured *m)
{
    bct_error err = { 0 };
    bct_data *d = bct_data_read(path, &err);
    if (!d) {
        fprintf(stderr, "bct-plot: %s\n", err.msg);
        return -1;
    }
    size_t n = d->n, sz = n * sizeof(double);
    m->n = n;
    m->day = malloc(sz), m->volume_cm3 = malloc(sz);
    for (int a = 0; a < 3; a++)
        m->diam_mm[a] = malloc(sz);
    int ok = m->day && m->volume_cm3 && m->diam_mm[0] && m->diam_mm[1] && m->diam_mm[2];
    for (size_t i = 0; ok && i < n; i++) {
        m->day[i] = d->day[i];
        m->volume_cm3[i] = d->y[i][OBS_VOLUME];
        for (int a = 0; a < 3; a++)
            m->diam_mm[a][i] = d->y[i][OBS_DX + a];
    }
    bct_data_destroy(d);
    if (!ok) {
        measured_free(m);
        fprintf(stderr, "bct-plot: %s: out of memory\n", path);
        return -1;
    }
    return 0;
}

/* ---- output ------------------------------------------------------------- */

static int save_figure(plot_ctx *p, cairo_surface_t *s, const char *name)
{
    if (plot_save_figure(s, p->opt.out, name, p->opt.force) < 0)
        return -1;
    p->written++;
    return 0;
}

/* ---- series figures ----------------------------------------------------- */

static double last_day(const plot_ctx *p)
{
    double t = p->nrows ? p->rows[p->nrows - 1].t_days : 1;
    for (size_t i = 0; i < p->data.n; i++)
        if (p->data.day[i] > t)
            t = p->data.day[i];
    return t;
}

static int plot_volume(plot_ctx *p)
{
    size_t n = p->nrows;
    double *t = malloc((n + 1) * sizeof *t), *v = malloc((n + 1) * sizeof *v), vmax = 0;
    for (size_t i = 0; i < n; i++) {
        t[i] = p->rows[i].t_days;
        v[i] = p->rows[i].volume_mm3 / 1000;
        vmax = fmax(vmax, v[i]);
    }
    for (size_t i = 0; i < p->data.n; i++)
        if (!isnan(p->data.volume_cm3[i]))
            vmax = fmax(vmax, p->data.volume_cm3[i]);
    plot_axes a;
    cairo_surface_t *s = plot_series_begin(&a, last_day(p), 0, vmax * 1.05, "Cavity volume",
                                      "cavity volume (cm\xc2\xb3)");
    plot_line(&a, t, v, n, plot_palette[0], 2.2, 0);
    plot_legend_entry e[2] = { { "simulation", plot_palette[0], 2.2, 0, -1 },
                               { "measured", plot_palette[1], 0, 0, 0 } };
    plot_markers(&a, p->data.day, p->data.volume_cm3, p->data.n, plot_palette[1], 0, 6);
    plot_legend(&a, e, p->data.n ? 2 : 1, 0);
    cairo_destroy(a.cr);
    free(t);
    free(v);
    return save_figure(p, s, "volume.png");
}

/* Diameters and centroid are undefined once the cavity is empty: NaN breaks the line. */
static double while_open(const bct_record_row *r, double v)
{
    return r->volume_mm3 > 0 ? v : NAN;
}

static int plot_diameters(plot_ctx *p)
{
    size_t n = p->nrows;
    double *t = malloc((n + 1) * sizeof *t), *d[3], dmax = 0;
    for (int a = 0; a < 3; a++)
        d[a] = malloc((n + 1) * sizeof *d[a]);
    for (size_t i = 0; i < n; i++) {
        t[i] = p->rows[i].t_days;
        for (int a = 0; a < 3; a++) {
            d[a][i] = while_open(&p->rows[i], p->rows[i].diameters_mm[a]);
            dmax = isnan(d[a][i]) ? dmax : fmax(dmax, d[a][i]);
        }
    }
    for (size_t i = 0; i < p->data.n; i++)
        for (int a = 0; a < 3; a++)
            if (!isnan(p->data.diam_mm[a][i]))
                dmax = fmax(dmax, p->data.diam_mm[a][i]);
    plot_axes ax;
    cairo_surface_t *s = plot_series_begin(&ax, last_day(p), 0, dmax * 1.05, "Cavity diameters",
                                      "diameter (mm)");
    static const char *const names[3] = { "x diameter", "y diameter", "z diameter" };
    static const char *const mnames[3] = { "measured x", "measured y", "measured z" };
    plot_legend_entry e[6];
    size_t ne = 0;
    for (int a = 0; a < 3; a++) {
        plot_line(&ax, t, d[a], n, plot_palette[a], 2.2, a == 2);
        e[ne++] = (plot_legend_entry){ names[a], plot_palette[a], 2.2, a == 2, -1 };
    }
    /* Equal measured columns (from radius_cm) are one point set, drawn once. */
    int same = p->data.n > 0;
    for (size_t i = 0; i < p->data.n; i++)
        same &= p->data.diam_mm[0][i] == p->data.diam_mm[2][i] ||
                (isnan(p->data.diam_mm[0][i]) && isnan(p->data.diam_mm[2][i]));
    for (int a = 0; a < (same ? 1 : 3) && p->data.n; a++) {
        plot_rgb c = same ? (plot_rgb){ 0.2, 0.2, 0.2 } : plot_palette[a];
        plot_markers(&ax, p->data.day, p->data.diam_mm[a], p->data.n, c, 1 + a, 6);
        e[ne++] = (plot_legend_entry){ same ? "measured (2 x radius)" : mnames[a], c, 0, 0, 1 + a };
    }
    plot_legend(&ax, e, ne, 0);
    cairo_destroy(ax.cr);
    free(t);
    for (int a = 0; a < 3; a++)
        free(d[a]);
    return save_figure(p, s, "diameters.png");
}

static int plot_centroid(plot_ctx *p)
{
    size_t n = p->nrows;
    double *t = malloc((n + 1) * sizeof *t), *d[3], lo = 0, hi = 0;
    for (int a = 0; a < 3; a++)
        d[a] = malloc((n + 1) * sizeof *d[a]);
    for (size_t i = 0; i < n; i++) {
        t[i] = p->rows[i].t_days;
        for (int a = 0; a < 3; a++) {
            double v = p->rows[i].centroid_mm[a] - p->rows[0].centroid_mm[a];
            d[a][i] = while_open(&p->rows[i], v);
            if (!isnan(d[a][i])) {
                lo = fmin(lo, v);
                hi = fmax(hi, v);
            }
        }
    }
    double pad = fmax(0.05 * (hi - lo), 0.1);
    plot_axes ax;
    cairo_surface_t *s = plot_series_begin(&ax, n ? p->rows[n - 1].t_days : 1, lo - pad, hi + pad,
                                      "Cavity centroid displacement from day 0",
                                      "displacement (mm)");
    static const char *const names[3] = { "x", "y", "z" };
    plot_legend_entry e[3];
    for (int a = 0; a < 3; a++) {
        plot_line(&ax, t, d[a], n, plot_palette[a], 2.2, a == 2);
        e[a] = (plot_legend_entry){ names[a], plot_palette[a], 2.2, a == 2, -1 };
    }
    plot_legend(&ax, e, 3, 1);
    cairo_destroy(ax.cr);
    free(t);
    for (int a = 0; a < 3; a++)
        free(d[a]);
    return save_figure(p, s, "centroid.png");
}

/* ---- planes through the lattice ----------------------------------------- */

/* Plane q: normal axis, in-plane axes u, v, and its name. */
static const int PLANE_N[3] = { 2, 1, 0 }, PLANE_U[3] = { 0, 0, 1 }, PLANE_V[3] = { 1, 2, 2 };
static const char *const AXIS[3] = { "x", "y", "z" };

/* Half the layer spacing along each axis (eq. 3.1: 2r, sqrt3 r, 2 sqrt6/3 r):
 * a site belongs to the plane when it lies within it, so that each layer of
 * sites appears in exactly one picture. */
static double half_layer(const bct_hcp *h, int axis)
{
    static const double f[3] = { 1.0, 0.8660254037844386, 0.816496580927726 };
    return f[axis] * h->r;
}

static int in_plane(const bct_hcp *h, const double x[3], int q, const double c[3])
{
    double d = x[PLANE_N[q]] - c[PLANE_N[q]], hl = half_layer(h, PLANE_N[q]);
    /* A centre exactly between two layers (the default wound is) belongs to
     * the lower one; the margin absorbs rounding so that one layer always does. */
    return d >= -hl * (1 + 1e-9) && d < hl * (1 - 1e-9);
}

/* Slot q of the three plane panels of a PANELS_W x PANELS_H figure. */
static void panel_layout(plot_panel *p, cairo_t *cr, int q, double u0, double u1, double v0,
                         double v1, double right_pad)
{
    plot_panel_layout(p, cr, q, 3, PANELS_W, PANELS_H, u0, u1, v0, v1, right_pad);
}

static void lattice_bounds(const bct_hcp *h, double lo[3], double hi[3])
{
    double ext[3];
    bct_hcp_extent(h, ext);
    for (int d = 0; d < 3; d++) {
        lo[d] = h->origin[d] - h->r;
        hi[d] = h->origin[d] + ext[d] + h->r;
    }
}

/* Frame of plane q's panel: "x-y plane, z = 7.0 mm", axes in mm. */
static void panel_frame(const plot_panel *pn, int q, const double c[3])
{
    int u = PLANE_U[q], v = PLANE_V[q];
    char title[128], xl[32], yl[32];
    snprintf(title, sizeof title, "%s-%s plane, %s = %.1f mm", AXIS[u], AXIS[v],
             AXIS[PLANE_N[q]], c[PLANE_N[q]]);
    snprintf(xl, sizeof xl, "%s (mm)", AXIS[u]);
    snprintf(yl, sizeof yl, "%s (mm)", AXIS[v]);
    plot_frame(&pn->a, title, xl, yl);
}

/* The initial wound's outline in plane (u, v): an ellipse of semi-axes
 * au, av (a circle when they are equal). The path is built in scaled
 * coordinates and stroked after the restore, so the line keeps its width. */
static void wound_outline(cairo_t *cr, const plot_panel *p, double u, double v, double au, double av)
{
    cairo_save(cr);
    cairo_translate(cr, plot_px(&p->a, u), plot_py(&p->a, v));
    cairo_scale(cr, au * p->scale, av * p->scale);
    cairo_new_sub_path(cr);
    cairo_arc(cr, 0, 0, 1, 0, 2 * M_PI);
    cairo_restore(cr);
}

/* ---- cross-sections ------------------------------------------------------ */

/* 1 at the cavity sites of step (c gets the cavity; free it with
 * bct_record_cavity_free); NULL with a message when there is none. Caller
 * frees the mask. */
static unsigned char *cavity_mask(plot_ctx *p, int32_t step, bct_cavity *c, int quiet)
{
    bct_error err = { 0 };
    int rc = bct_record_reader_cavity(p->rd, step, c, &err);
    if (rc <= 0) {
        if (!quiet)
            fprintf(stderr, "bct-plot: %s\n", rc < 0 ? err.msg : "no cavity stored for that step");
        return NULL;
    }
    unsigned char *mask = calloc(p->h.n, 1);
    if (mask && bct_cavity_mask(c, &p->h, mask, &err) < 0) {
        fprintf(stderr, "bct-plot: %s: step %d: %s\n", p->opt.record, (int)step, err.msg);
        free(mask);
        bct_record_cavity_free(c);
        return NULL;
    }
    return mask;
}

static void section_panel(plot_ctx *p, cairo_t *cr, int q, const unsigned char *mask,
                          const double c[3], double t_days)
{
    double lo[3], hi[3], R = p->meta->wound_radius_mm;
    for (int a = 0; a < 3; a++) /* an ellipsoid: its longest semi-axis */
        R = fmax(R, p->meta->wound_axes_mm[a]);
    lattice_bounds(&p->h, lo, hi);
    int u = PLANE_U[q], v = PLANE_V[q];
    /* Zoom on the wound: 1.6 initial radii around the centre, inside the lattice. */
    double w = fmax(1.6 * R, 4 * p->h.r);
    plot_panel pn;
    panel_layout(&pn, cr, q, fmax(lo[u], c[u] - w), fmin(hi[u], c[u] + w), fmax(lo[v], c[v] - w),
                 fmin(hi[v], c[v] + w), 0);
    cairo_save(cr);
    cairo_rectangle(cr, pn.a.x0, pn.a.y0, pn.a.w, pn.a.h);
    cairo_clip(cr);
    for (int pass = 0; pass < 2; pass++) {
        for (size_t s = 0; s < p->h.n; s++) {
            int i, j, k;
            double x[3];
            bct_hcp_ijk(&p->h, s, &i, &j, &k);
            bct_hcp_position(&p->h, i, j, k, x);
            if (mask[s] == pass && in_plane(&p->h, x, q, c))
                plot_disc(cr, &pn, x[u], x[v], 0.92 * p->h.r);
        }
        if (pass == 0)
            cairo_set_source_rgb(cr, 0.93, 0.80, 0.70);     /* tissue */
        else
            cairo_set_source_rgb(cr, 0.12, 0.25, 0.45);     /* cavity */
        cairo_fill(cr);
    }
    double dash[2] = { 6, 4 };
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgb(cr, 0.84, 0.37, 0.0);
    cairo_set_line_width(cr, 2);
    const double *ax = p->meta->wound_axes_mm;
    if (ax[0] > 0)
        wound_outline(cr, &pn, c[u], c[v], ax[u], ax[v]);
    else
        wound_outline(cr, &pn, c[u], c[v], p->meta->wound_radius_mm, p->meta->wound_radius_mm);
    cairo_stroke(cr);
    cairo_restore(cr);
    panel_frame(&pn, q, c);
}

/* One row of swatches under the panels. */
static void section_legend(cairo_t *cr)
{
    double x = PANELS_W / 2.0 - 230, y = PANELS_H - 22;
    cairo_save(cr);
    static const char *const lab[3] = { "tissue site", "cavity site", "initial wound" };
    const plot_rgb col[3] = { { 0.93, 0.80, 0.70 }, { 0.12, 0.25, 0.45 }, { 0.84, 0.37, 0.0 } };
    for (int i = 0; i < 3; i++, x += 155) {
        cairo_new_sub_path(cr);
        cairo_arc(cr, x + 8, y, 7, 0, 2 * M_PI);
        cairo_set_source_rgb(cr, col[i].r, col[i].g, col[i].b);
        if (i < 2) {
            cairo_fill(cr);
        } else {
            double dash[2] = { 4, 3 };
            cairo_set_dash(cr, dash, 2, 0);
            cairo_set_line_width(cr, 2);
            cairo_stroke(cr);
            cairo_set_dash(cr, NULL, 0, 0);
        }
        cairo_set_source_rgb(cr, 0, 0, 0);
        plot_text(cr, x + 22, y, 13, 0, 0.5, 0, lab[i]);
    }
    cairo_restore(cr);
}

static const bct_record_row *row_of(const plot_ctx *p, int32_t step)
{
    for (size_t i = p->nrows; i-- > 0;)
        if (p->rows[i].step == step)
            return &p->rows[i];
    return NULL;
}

static int plot_sections(plot_ctx *p, int32_t step)
{
    bct_cavity cav;
    unsigned char *mask = cavity_mask(p, step, &cav, 0);
    if (!mask) {
        fprintf(stderr, "bct-plot: %s: step %d has no cavity to draw\n", p->opt.record, (int)step);
        return -1;
    }
    const bct_record_row *row = row_of(p, step);
    double t = row ? row->t_days : step * p->meta->dt_days;
    cairo_surface_t *s = plot_figure_create(PANELS_W, PANELS_H);
    cairo_t *cr = cairo_create(s);
    plot_background(cr, PANELS_W, PANELS_H);
    char title[256], name[64];
    snprintf(title, sizeof title, "Cavity cross-sections through the initial wound centre: "
             "step %d, day %.4g, volume %.4g cm\xc2\xb3", (int)step, t, cav.volume_mm3 / 1000);
    plot_text(cr, PANELS_W / 2.0, 14, 19, 0.5, 0, 0, title);
    for (int q = 0; q < 3; q++)
        section_panel(p, cr, q, mask, p->meta->wound_center_mm, t);
    section_legend(cr);
    cairo_destroy(cr);
    free(mask);
    bct_record_cavity_free(&cav);
    snprintf(name, sizeof name, "sections_step%04d.png", (int)step);
    return save_figure(p, s, name);
}

/* ---- field slices -------------------------------------------------------- */

/* The stored field step at or before step (multirate runs skip steps); -1 if none. */
static int32_t field_step_for(const plot_ctx *p, const char *name, int32_t step)
{
    size_t n;
    const int32_t *st = bct_record_reader_field_steps(p->rd, name, &n);
    int32_t best = -1;
    for (size_t i = 0; i < n; i++)
        if (st[i] <= step && st[i] > best)
            best = st[i];
    return best;
}

static void value_range(const plot_ctx *p, const float *v, const double c[3], double *lo,
                        double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t s = 0; s < p->h.n; s++) {
        int i, j, k;
        double x[3];
        bct_hcp_ijk(&p->h, s, &i, &j, &k);
        bct_hcp_position(&p->h, i, j, k, x);
        if (in_plane(&p->h, x, 0, c) || in_plane(&p->h, x, 1, c) || in_plane(&p->h, x, 2, c)) {
            *lo = fmin(*lo, v[s]);
            *hi = fmax(*hi, v[s]);
        }
    }
    if (!(*hi > *lo)) {
        *lo = isfinite(*lo) ? *lo : 0;
        *hi = *lo + 1;
    }
    plot_nice_range(lo, hi, 6);     /* the colour bar ends on ticks */
}

static void field_panel(plot_ctx *p, cairo_t *cr, int q, const float *v, const unsigned char *mask,
                        const double c[3], double lo, double hi)
{
    double blo[3], bhi[3];
    lattice_bounds(&p->h, blo, bhi);
    /* Clip at the outermost site centres: no half-empty border. */
    for (int d = 0; d < 3; d++) {
        blo[d] += p->h.r;
        bhi[d] -= p->h.r;
    }
    int u = PLANE_U[q], w = PLANE_V[q];
    plot_panel pn;
    panel_layout(&pn, cr, q, blo[u], bhi[u], blo[w], bhi[w], 150);
    cairo_save(cr);
    cairo_rectangle(cr, pn.a.x0, pn.a.y0, pn.a.w, pn.a.h);
    cairo_clip(cr);
    for (size_t s = 0; s < p->h.n; s++) {
        int i, j, k;
        double x[3];
        bct_hcp_ijk(&p->h, s, &i, &j, &k);
        bct_hcp_position(&p->h, i, j, k, x);
        if (!in_plane(&p->h, x, q, c))
            continue;
        /* Cavity sites hold no tissue: grey, so the field is read on tissue. */
        plot_rgb col = mask && mask[s] ? (plot_rgb){ 0.82, 0.82, 0.82 }
                                       : plot_colormap((v[s] - lo) / (hi - lo));
        /* 1.35 r closes the gaps between discs in every plane of the lattice. */
        plot_disc(cr, &pn, x[u], x[w], 1.35 * p->h.r);
        cairo_set_source_rgb(cr, col.r, col.g, col.b);
        cairo_fill(cr);
    }
    cairo_restore(cr);
    panel_frame(&pn, q, c);
}

static const char *field_title(const char *name)
{
    return strcmp(name, "tgf") == 0 ? "TGF-\xce\xb2 concentration" : "Strain energy";
}

/* Slice centre: the cavity centroid of the step, the wound centre once closed. */
static void slice_centre(const plot_ctx *p, int32_t step, double c[3])
{
    const bct_record_row *row = row_of(p, step);
    for (int d = 0; d < 3; d++)
        c[d] = row && row->volume_mm3 > 0 ? row->centroid_mm[d] : p->meta->wound_center_mm[d];
}

static int plot_field(plot_ctx *p, const char *name, int32_t step)
{
    int32_t fs = field_step_for(p, name, step);
    if (fs < 0) {
        fprintf(stderr, "bct-plot: %s: no %s field at or before step %d; skipped\n",
                p->opt.record, name, (int)step);
        return 0;
    }
    float *v;
    double vmax_raw = 0, c[3], lo, hi;
    bct_error err = { 0 };
    if (bct_record_reader_field(p->rd, name, fs, &v, &vmax_raw, &err) != 1) {
        fprintf(stderr, "bct-plot: %s\n", err.msg);
        return -1;
    }
    bct_cavity cav = { 0 };
    unsigned char *mask = cavity_mask(p, step, &cav, 1);
    slice_centre(p, step, c);
    value_range(p, v, c, &lo, &hi);
    cairo_surface_t *s = plot_figure_create(PANELS_W, PANELS_H);
    cairo_t *cr = cairo_create(s);
    plot_background(cr, PANELS_W, PANELS_H);
    const bct_record_row *row = row_of(p, fs);
    char title[256], label[256], fname[96];
    snprintf(title, sizeof title, "%s through the cavity centre: step %d, day %.4g", field_title(name),
             (int)fs, row ? row->t_days : fs * p->meta->dt_days);
    plot_text(cr, PANELS_W / 2.0, 14, 19, 0.5, 0, 0, title);
    snprintf(label, sizeof label, "maximum before normalisation %.4g; grey: cavity sites of "
             "step %d", vmax_raw, (int)step);
    plot_text(cr, PANELS_W / 2.0, 42, 14, 0.5, 0, 0, label);
    for (int q = 0; q < 3; q++)
        field_panel(p, cr, q, v, mask, c, lo, hi);
    snprintf(label, sizeof label, "%s (%s)", name, bct_record_reader_field_unit(p->rd, name));
    plot_colorbar(cr, PANELS_W - 125, 90, 22, PANELS_H - 170, lo, hi, label);
    cairo_destroy(cr);
    free(v);
    free(mask);
    bct_record_cavity_free(&cav);
    snprintf(fname, sizeof fname, "%s_step%04d.png", name, (int)step);
    return save_figure(p, s, fname);
}

/* ---- driver --------------------------------------------------------------- */

/* Default steps: first, middle and last stored cavity. */
static void default_steps(plot_ctx *p)
{
    size_t n;
    const int32_t *st = bct_record_reader_cavity_steps(p->rd, &n);
    if (n == 0)
        return;
    size_t pick[3] = { 0, n / 2, n - 1 };
    for (int i = 0; i < 3; i++)
        if (p->opt.nsteps == 0 || p->opt.steps[p->opt.nsteps - 1] != st[pick[i]])
            p->opt.steps[p->opt.nsteps++] = st[pick[i]];
}

static int check_steps(const plot_ctx *p)
{
    size_t n;
    const int32_t *st = bct_record_reader_cavity_steps(p->rd, &n);
    for (int i = 0; i < p->opt.nsteps; i++) {
        int found = 0;
        for (size_t k = 0; k < n && !found; k++)
            found = st[k] == p->opt.steps[i];
        if (!found) {
            fprintf(stderr, "bct-plot: %s: step %d is not in the record (cavities stored for "
                    "%zu steps, %d to %d)\n", p->opt.record, (int)p->opt.steps[i], n,
                    n ? (int)st[0] : 0, n ? (int)st[n - 1] : 0);
            return -1;
        }
    }
    return 0;
}

static int run(plot_ctx *p)
{
    int rc = 0;
    /* Bad steps are refused before anything is written. */
    if (p->opt.nsteps == 0)
        default_steps(p);
    if ((p->opt.sections || p->opt.fields) && check_steps(p) < 0)
        return -1;
    if (p->opt.series && (plot_volume(p) < 0 || plot_diameters(p) < 0 || plot_centroid(p) < 0))
        return -1;
    for (int i = 0; i < p->opt.nsteps && rc == 0; i++) {
        if (p->opt.sections)
            rc |= plot_sections(p, p->opt.steps[i]);
        for (int f = 0; f < BCT_FIELDS && p->opt.fields; f++)
            rc |= plot_field(p, bct_record_field_names[f], p->opt.steps[i]);
    }
    if (rc == 0 && p->opt.outcome)
        rc = plot_outcome(p->rd, p->opt.record, p->opt.out, p->opt.force, &p->written);
    return rc;
}

static int open_all(plot_ctx *p)
{
    bct_error err = { 0 };
    p->rd = bct_record_open(p->opt.record, &err);
    if (!p->rd) {
        fprintf(stderr, "bct-plot: %s\n", err.msg);
        return -1;
    }
    p->meta = bct_record_reader_meta(p->rd);
    p->rows = bct_record_reader_rows(p->rd, &p->nrows);
    if (bct_hcp_init(&p->h, p->meta->dims[0], p->meta->dims[1], p->meta->dims[2],
                     p->meta->site_radius_mm, p->meta->origin_mm) < 0) {
        fprintf(stderr, "bct-plot: %s: bad lattice parameters\n", p->opt.record);
        return -1;
    }
    if (p->opt.data && read_measured(p->opt.data, &p->data) < 0)
        return -1;
    return plot_make_dir(p->opt.out);
}

int main(int argc, char **argv)
{
    plot_ctx p;
    memset(&p, 0, sizeof p);
    int a = parse_args(&p.opt, argc, argv);
    if (a >= 0)
        return a;
    int rc = open_all(&p) < 0 ? 1 : (run(&p) < 0 ? 1 : 0);
    bct_record_reader_close(p.rd);
    measured_free(&p.data);
    /* Free cairo's and fontconfig's caches so leak checkers see only our leaks. */
    cairo_debug_reset_static_data();
    FcFini();
    return rc;
}
