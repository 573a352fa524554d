/* plot_axes.h - just enough of a plotting library on cairo for bct-plot and
 * bct-compare: a rectangular axes with "nice" ticks, labels and a title, data
 * lines and markers in data coordinates, a legend, a colour map with a colour
 * bar, series figures over days and PNG, PDF or SVG output that never
 * overwrites; and the command-line helpers the two tools share. */
#ifndef BCT_PLOT_AXES_H
#define BCT_PLOT_AXES_H

#include <cairo.h>
#include <stddef.h>

#include "cli_opts.h"

typedef struct plot_rgb { double r, g, b; } plot_rgb;

typedef struct plot_axes {
    cairo_t *cr;
    double x0, y0, w, h;            /* plot area on the surface, px, top-left */
    double xmin, xmax, ymin, ymax;  /* data range shown */
    int grid;                       /* light grid lines at the ticks (plots, not images) */
} plot_axes;

/* A colour-blind-safe palette (Okabe-Ito) for series. */
extern const plot_rgb plot_palette[6];

/* Picks a tick step of 1, 2 or 5 x 10^k giving at most about n ticks. */
double plot_nice_step(double lo, double hi, int n);
/* Widens [*lo, *hi] to whole tick steps (and a degenerate range to a unit one). */
void plot_nice_range(double *lo, double *hi, int n);

/* Fills the surface white. */
void plot_background(cairo_t *cr, int width, int height);
/* Black text at (x, y); align 0/0.5/1 = left/centre/right (top/middle/bottom) of its ink. */
void plot_text(cairo_t *cr, double x, double y, double size, double align_x, double align_y,
               double angle, const char *text);

/* Frame, grid, ticks with numbers, axis labels and title for a. */
void plot_frame(const plot_axes *a, const char *title, const char *xlabel, const char *ylabel);

double plot_px(const plot_axes *a, double x);
double plot_py(const plot_axes *a, double y);

/* Polyline through the points (NaN breaks it), clipped to the axes. */
void plot_line(const plot_axes *a, const double *x, const double *y, size_t n, plot_rgb c,
               double width, int dashed);
/* Markers: 0 circle, 1 square, 2 triangle, 3 diamond; filled with c, dark edge. */
void plot_markers(const plot_axes *a, const double *x, const double *y, size_t n, plot_rgb c,
                  int shape, double size);

/* Legend box in the top-right corner (or top-left when left) of a. Each entry
 * has a line (dashed or not, width 0 = none) and/or a marker (shape < 0 = none). */
typedef struct plot_legend_entry {
    const char *label;
    plot_rgb    color;
    double      line_width;
    int         dashed;
    int         marker;
} plot_legend_entry;
void plot_legend(const plot_axes *a, const plot_legend_entry *e, size_t n, int left);

/* Perceptually uniform map of t in [0, 1] (viridis, piecewise linear). */
plot_rgb plot_colormap(double t);
/* Diverging map of t in [0, 1]: blue at 0, white at 0.5, red at 1 (for signed
 * values, t = 0.5 + v / (2 max|v|), so 0 is white). */
plot_rgb plot_diverging(double t);
/* A colour channel in [0, 1] as the byte a PLY or PNG stores (clamped). */
unsigned char plot_byte(double c);
/* Vertical colour bar at (x, y) of size w x h for [vmin, vmax] with ticks and
 * label, in viridis (plot_colorbar) or in a given map of [0, 1]. */
void plot_colorbar(cairo_t *cr, double x, double y, double w, double h, double vmin,
                   double vmax, const char *label);
void plot_colorbar_map(cairo_t *cr, double x, double y, double w, double h, double vmin,
                       double vmax, const char *label, plot_rgb (*map)(double t));

/* An image panel: axes with one scale (px per mm) on both axes. */
typedef struct plot_panel {
    plot_axes a;
    double scale;
} plot_panel;
/* Fits the data window [u0,u1] x [v0,v1] into slot q of nslots side-by-side
 * slots of a width x height figure (right_pad px kept free on the right, e.g.
 * for a colour bar), with equal scales; grid off (images, not plots). */
void plot_panel_layout(plot_panel *p, cairo_t *cr, int q, int nslots, double width, double height,
                       double u0, double u1, double v0, double v1, double right_pad);
/* Adds a disc of radius rad (data units) at (u, v) to cr's path. */
void plot_disc(cairo_t *cr, const plot_panel *p, double u, double v, double rad);

/* A comma-separated list of numbers ("0,40,85") into v, at most max of them:
 * the count, or -1 when s is empty, malformed or has more (--steps, --days). */
int plot_parse_list(const char *s, double *v, int max);

/* The program named in this library's messages ("bct-plot" unless the
 * program using it sets its own name first). */
extern const char *plot_program;

/* --format png|pdf|svg (a GOption callback, cli_opts.h): the format of every
 * figure written after it; PNG when not given. */
gboolean plot_format_option(const gchar *name, const gchar *value, gpointer data, GError **error);
/* A blank width x height px figure to draw on in that format (caller owns
 * it; plot_save_figure writes and destroys it): an image for PNG, a PDF or
 * SVG document in memory otherwise. */
cairo_surface_t *plot_figure_create(int width, int height);

/* A series figure over days: PLOT_SERIES_W x PLOT_SERIES_H px, white, with a
 * framed axes a over days [0, xmax] and [ymin, ymax] (both widened to nice
 * ticks), x labelled "time after surgery (days)". a->cr draws on the returned
 * surface, which the caller owns: cairo_destroy(a->cr), then plot_save_figure it. */
#define PLOT_SERIES_W 900
#define PLOT_SERIES_H 600
cairo_surface_t *plot_series_begin(plot_axes *a, double xmax, double ymin, double ymax,
                                   const char *title, const char *ylabel);

/* Creates the output directory dir unless it exists. 0, or -1 (message). */
int plot_make_dir(const char *dir);
/* 0 when path may be written: it does not exist, or force; -1 (message on
 * stderr naming it) otherwise. */
int plot_may_write(const char *path, int force);
/* The path dir/name into buf, a name's .png replaced by the format's
 * extension (.pdf, .svg); -1 (message on stderr) when the file exists and
 * force is 0: figures never overwrite a file unless asked. */
int plot_output_path(char *buf, size_t n, const char *dir, const char *name, int force);
/* Writes the figure s (plot_figure_create) as dir/name in the format
 * (plot_output_path's name), prints the path, destroys s. 0 or -1 (message). */
int plot_save_figure(cairo_surface_t *s, const char *dir, const char *name, int force);

#endif
