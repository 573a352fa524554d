/* plot_axes.c - axes, ticks, lines, markers, legends, colour bars, image
 * panels, series figures and PNG, PDF or SVG output on cairo for the scientific figures
 * of bct-plot and bct-compare. */
#include "plot_axes.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

const char *plot_program = "bct-plot";

const plot_rgb plot_palette[6] = {
    { 0.000, 0.447, 0.698 },    /* blue */
    { 0.835, 0.369, 0.000 },    /* vermillion */
    { 0.000, 0.620, 0.451 },    /* bluish green */
    { 0.800, 0.475, 0.655 },    /* reddish purple */
    { 0.902, 0.624, 0.000 },    /* orange */
    { 0.337, 0.706, 0.914 },    /* sky blue */
};

double plot_nice_step(double lo, double hi, int n)
{
    double range = hi - lo;
    if (!(range > 0))
        return 1;
    double raw = range / (n > 1 ? n - 1 : 1);
    double p = pow(10, floor(log10(raw)));
    double m = raw / p;
    return p * (m <= 1 ? 1 : m <= 2 ? 2 : m <= 5 ? 5 : 10);
}

void plot_nice_range(double *lo, double *hi, int n)
{
    if (!(*hi > *lo)) {
        double c = *lo, d = fabs(c) > 0 ? fabs(c) * 0.1 : 1;
        *lo = c - d;
        *hi = c + d;
    }
    double s = plot_nice_step(*lo, *hi, n);
    *lo = floor(*lo / s + 1e-9) * s;
    *hi = ceil(*hi / s - 1e-9) * s;
}

void plot_background(cairo_t *cr, int width, int height)
{
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_rectangle(cr, 0, 0, width, height);
    cairo_fill(cr);
}

void plot_text(cairo_t *cr, double x, double y, double size, double align_x, double align_y,
               double angle, const char *text)
{
    cairo_text_extents_t e;
    cairo_save(cr);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, text, &e);
    cairo_set_source_rgb(cr, 0, 0, 0);     /* all text is black */
    cairo_translate(cr, x, y);
    cairo_rotate(cr, angle);
    /* align 0 = left/top, 0.5 = centre, 1 = right/bottom of the ink box. */
    cairo_move_to(cr, -e.x_bearing - align_x * e.width, -e.y_bearing - align_y * e.height);
    cairo_show_text(cr, text);
    cairo_restore(cr);
}

double plot_px(const plot_axes *a, double x)
{
    return a->x0 + (x - a->xmin) / (a->xmax - a->xmin) * a->w;
}

double plot_py(const plot_axes *a, double y)
{
    return a->y0 + a->h - (y - a->ymin) / (a->ymax - a->ymin) * a->h;
}

/* Tick label: drop a trailing ".0" and print -0 as 0. */
static void tick_label(double v, double step, char *buf, size_t n)
{
    if (fabs(v) < step * 1e-6)
        v = 0;
    int digits = step >= 1 ? 0 : (int)ceil(-log10(step) - 1e-9);
    snprintf(buf, n, "%.*f", digits, v);
}

/* Grid line, tick mark and number for every tick of one axis (0 = x, 1 = y). */
static void frame_ticks(const plot_axes *a, int yaxis)
{
    cairo_t *cr = a->cr;
    double lo = yaxis ? a->ymin : a->xmin, hi = yaxis ? a->ymax : a->xmax;
    double s = plot_nice_step(lo, hi, yaxis ? 7 : 8);
    for (double v = ceil(lo / s - 1e-9) * s; v <= hi + s * 1e-9; v += s) {
        double p = yaxis ? plot_py(a, v) : plot_px(a, v);
        /* Segments as (x0, y0, x1, y1): the grid line, then the tick. */
        double g[4] = { p, a->y0, p, a->y0 + a->h }, t[4] = { p, a->y0 + a->h, p, a->y0 + a->h + 6 };
        if (yaxis) {
            double gy[4] = { a->x0, p, a->x0 + a->w, p }, ty[4] = { a->x0 - 6, p, a->x0, p };
            memcpy(g, gy, sizeof g);
            memcpy(t, ty, sizeof t);
        }
        char buf[32];
        if (a->grid) {
            cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
            cairo_move_to(cr, g[0], g[1]);
            cairo_line_to(cr, g[2], g[3]);
            cairo_stroke(cr);
        }
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_move_to(cr, t[0], t[1]);
        cairo_line_to(cr, t[2], t[3]);
        cairo_stroke(cr);
        tick_label(v, s, buf, sizeof buf);
        if (yaxis)
            plot_text(cr, a->x0 - 10, p, 13, 1, 0.5, 0, buf);
        else
            plot_text(cr, p, a->y0 + a->h + 10, 13, 0.5, 0, 0, buf);
    }
}

void plot_frame(const plot_axes *a, const char *title, const char *xlabel, const char *ylabel)
{
    cairo_t *cr = a->cr;
    cairo_save(cr);
    cairo_set_line_width(cr, 1);
    frame_ticks(a, 0);
    frame_ticks(a, 1);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.2);
    cairo_rectangle(cr, a->x0, a->y0, a->w, a->h);
    cairo_stroke(cr);
    plot_text(cr, a->x0 + a->w / 2, a->y0 + a->h + 34, 15, 0.5, 0, 0, xlabel);
    plot_text(cr, a->x0 - 62, a->y0 + a->h / 2, 15, 0.5, 1, -M_PI / 2, ylabel);
    plot_text(cr, a->x0 + a->w / 2, a->y0 - 14, 17, 0.5, 1, 0, title);
    cairo_restore(cr);
}

static void clip_to(const plot_axes *a)
{
    cairo_rectangle(a->cr, a->x0, a->y0, a->w, a->h);
    cairo_clip(a->cr);
}

void plot_line(const plot_axes *a, const double *x, const double *y, size_t n, plot_rgb c,
               double width, int dashed)
{
    cairo_t *cr = a->cr;
    cairo_save(cr);
    clip_to(a);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_set_line_width(cr, width);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    double dash[2] = { 7, 4 };
    cairo_set_dash(cr, dash, dashed ? 2 : 0, 0);
    int pen = 0;
    for (size_t i = 0; i < n; i++) {
        if (isnan(x[i]) || isnan(y[i])) {
            pen = 0;
            continue;
        }
        if (pen)
            cairo_line_to(cr, plot_px(a, x[i]), plot_py(a, y[i]));
        else
            cairo_move_to(cr, plot_px(a, x[i]), plot_py(a, y[i]));
        pen = 1;
    }
    cairo_stroke(cr);
    cairo_restore(cr);
}

static void marker_path(cairo_t *cr, double x, double y, int shape, double s)
{
    if (shape == 1) {
        cairo_rectangle(cr, x - s, y - s, 2 * s, 2 * s);
    } else if (shape == 2) {
        cairo_move_to(cr, x, y - 1.2 * s);
        cairo_line_to(cr, x + 1.1 * s, y + 0.8 * s);
        cairo_line_to(cr, x - 1.1 * s, y + 0.8 * s);
        cairo_close_path(cr);
    } else if (shape == 3) {
        cairo_move_to(cr, x, y - 1.3 * s);
        cairo_line_to(cr, x + 1.3 * s, y);
        cairo_line_to(cr, x, y + 1.3 * s);
        cairo_line_to(cr, x - 1.3 * s, y);
        cairo_close_path(cr);
    } else {
        cairo_new_sub_path(cr);
        cairo_arc(cr, x, y, s, 0, 2 * M_PI);
    }
}

static void marker_at(cairo_t *cr, double x, double y, plot_rgb c, int shape, double size)
{
    marker_path(cr, x, y, shape, size);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 1.2);
    cairo_stroke(cr);
}

void plot_markers(const plot_axes *a, const double *x, const double *y, size_t n, plot_rgb c,
                  int shape, double size)
{
    cairo_save(a->cr);
    clip_to(a);
    for (size_t i = 0; i < n; i++)
        if (!isnan(x[i]) && !isnan(y[i]))
            marker_at(a->cr, plot_px(a, x[i]), plot_py(a, y[i]), c, shape, size);
    cairo_restore(a->cr);
}

static double legend_width(cairo_t *cr, const plot_legend_entry *e, size_t n)
{
    double w = 0;
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 13);
    for (size_t i = 0; i < n; i++) {
        cairo_text_extents_t t;
        cairo_text_extents(cr, e[i].label, &t);
        if (t.x_advance > w)
            w = t.x_advance;
    }
    return w + 56;
}

void plot_legend(const plot_axes *a, const plot_legend_entry *e, size_t n, int left)
{
    cairo_t *cr = a->cr;
    cairo_save(cr);
    double w = legend_width(cr, e, n), h = 22.0 * (double)n + 10;
    double x = left ? a->x0 + 10 : a->x0 + a->w - w - 10, y = a->y0 + 10;
    cairo_rectangle(cr, x, y, w, h);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    for (size_t i = 0; i < n; i++) {
        double yy = y + 16 + 22.0 * (double)i;
        if (e[i].line_width > 0) {
            double dash[2] = { 7, 4 };
            cairo_set_dash(cr, dash, e[i].dashed ? 2 : 0, 0);
            cairo_set_source_rgb(cr, e[i].color.r, e[i].color.g, e[i].color.b);
            cairo_set_line_width(cr, e[i].line_width);
            cairo_move_to(cr, x + 8, yy);
            cairo_line_to(cr, x + 40, yy);
            cairo_stroke(cr);
            cairo_set_dash(cr, NULL, 0, 0);
        }
        if (e[i].marker >= 0)
            marker_at(cr, x + 24, yy, e[i].color, e[i].marker, 5);
        cairo_set_source_rgb(cr, 0, 0, 0);
        plot_text(cr, x + 48, yy, 13, 0, 0.5, 0, e[i].label);
    }
    cairo_restore(cr);
}

/* Viridis at 9 evenly spaced stops. */
static const plot_rgb VIRIDIS[9] = {
    { 0.267, 0.005, 0.329 }, { 0.278, 0.175, 0.483 }, { 0.229, 0.322, 0.546 },
    { 0.173, 0.449, 0.558 }, { 0.128, 0.567, 0.551 }, { 0.153, 0.680, 0.504 },
    { 0.362, 0.786, 0.388 }, { 0.678, 0.864, 0.190 }, { 0.993, 0.906, 0.144 },
};

plot_rgb plot_colormap(double t)
{
    if (!(t > 0))
        t = 0;
    if (t > 1)
        t = 1;
    double u = t * 8;
    int i = (int)floor(u);
    if (i >= 8)
        return VIRIDIS[8];
    double f = u - i;
    plot_rgb a = VIRIDIS[i], b = VIRIDIS[i + 1];
    return (plot_rgb){ a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b) };
}

/* Blue (0.13, 0.40, 0.67) - white - red (0.70, 0.09, 0.17), the ends of
 * ColorBrewer's RdBu, linear in each half. */
plot_rgb plot_diverging(double t)
{
    static const plot_rgb blue = { 0.129, 0.400, 0.675 }, red = { 0.698, 0.094, 0.169 };
    t = t > 0 ? (t < 1 ? t : 1) : 0;
    const plot_rgb *e = t < 0.5 ? &blue : &red;
    double f = fabs(2 * t - 1);     /* 0 at white, 1 at the end colour */
    return (plot_rgb){ 1 + f * (e->r - 1), 1 + f * (e->g - 1), 1 + f * (e->b - 1) };
}

void plot_colorbar(cairo_t *cr, double x, double y, double w, double h, double vmin,
                   double vmax, const char *label)
{
    plot_colorbar_map(cr, x, y, w, h, vmin, vmax, label, plot_colormap);
}

void plot_colorbar_map(cairo_t *cr, double x, double y, double w, double h, double vmin,
                       double vmax, const char *label, plot_rgb (*map)(double t))
{
    cairo_save(cr);
    for (int p = 0; p < (int)h; p++) {
        plot_rgb c = map(1.0 - (p + 0.5) / h);
        cairo_set_source_rgb(cr, c.r, c.g, c.b);
        cairo_rectangle(cr, x, y + p, w, 1.5);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, x, y, w, h);
    cairo_stroke(cr);
    if (!(vmax > vmin))
        vmax = vmin + 1;
    double s = plot_nice_step(vmin, vmax, 6);
    for (double v = ceil(vmin / s - 1e-9) * s; v <= vmax + s * 1e-9; v += s) {
        double yy = y + h - (v - vmin) / (vmax - vmin) * h;
        char buf[32];
        cairo_move_to(cr, x + w, yy);
        cairo_line_to(cr, x + w + 5, yy);
        cairo_stroke(cr);
        tick_label(v, s, buf, sizeof buf);
        plot_text(cr, x + w + 8, yy, 12, 0, 0.5, 0, buf);
    }
    plot_text(cr, x + w + 62, y + h / 2, 14, 0.5, 0, M_PI / 2, label);
    cairo_restore(cr);
}

void plot_panel_layout(plot_panel *p, cairo_t *cr, int q, int nslots, double width, double height,
                       double u0, double u1, double v0, double v1, double right_pad)
{
    double slot_w = (width - right_pad) / nslots, avail_w = slot_w - 110, avail_h = height - 150;
    double sc = fmin(avail_w / (u1 - u0), avail_h / (v1 - v0));
    memset(p, 0, sizeof *p);
    p->scale = sc;
    p->a.cr = cr;
    p->a.w = (u1 - u0) * sc;
    p->a.h = (v1 - v0) * sc;
    p->a.x0 = q * slot_w + 85 + (avail_w - p->a.w) / 2;
    p->a.y0 = 80 + (avail_h - p->a.h) / 2;
    p->a.xmin = u0;
    p->a.xmax = u1;
    p->a.ymin = v0;
    p->a.ymax = v1;
}

void plot_disc(cairo_t *cr, const plot_panel *p, double u, double v, double rad)
{
    cairo_new_sub_path(cr);
    cairo_arc(cr, plot_px(&p->a, u), plot_py(&p->a, v), rad * p->scale, 0, 2 * M_PI);
}

int plot_parse_list(const char *s, double *v, int max)
{
    int n = 0;
    while (*s) {
        char *end;
        double x = strtod(s, &end);
        if (end == s || n == max || (*end && *end != ','))
            return -1;
        v[n++] = x;
        s = *end ? end + 1 : end;
    }
    return n ? n : -1;
}

cairo_surface_t *plot_series_begin(plot_axes *a, double xmax, double ymin, double ymax,
                                   const char *title, const char *ylabel)
{
    cairo_surface_t *s = plot_figure_create(PLOT_SERIES_W, PLOT_SERIES_H);
    a->cr = cairo_create(s);
    plot_background(a->cr, PLOT_SERIES_W, PLOT_SERIES_H);
    a->x0 = 95;
    a->y0 = 50;
    a->w = PLOT_SERIES_W - 95 - 30;
    a->h = PLOT_SERIES_H - 50 - 75;
    a->xmin = 0;
    a->xmax = xmax > 0 ? xmax : 1;
    a->ymin = ymin;
    a->ymax = ymax;
    a->grid = 1;
    plot_nice_range(&a->xmin, &a->xmax, 8);
    plot_nice_range(&a->ymin, &a->ymax, 7);
    plot_frame(a, title, "time after surgery (days)", ylabel);
    return s;
}

int plot_make_dir(const char *dir)
{
    if (mkdir(dir, 0755) != 0 && errno != EEXIST) {
        fprintf(stderr, "%s: %s: cannot create the output directory: %s\n", plot_program, dir,
                strerror(errno));
        return -1;
    }
    return 0;
}

int plot_may_write(const char *path, int force)
{
    struct stat st;
    if (!force && stat(path, &st) == 0) {
        fprintf(stderr, "%s: %s: exists; refusing to overwrite it without --force\n", plot_program,
                path);
        return -1;
    }
    return 0;
}

/* The format every figure is written in (--format). */
typedef enum { FORMAT_PNG, FORMAT_PDF, FORMAT_SVG } figure_format;
static figure_format format = FORMAT_PNG;
static const char *const format_ext[] = { "png", "pdf", "svg" };

gboolean plot_format_option(const gchar *name, const gchar *value, gpointer data, GError **error)
{
    for (int f = FORMAT_PNG; f <= FORMAT_SVG; f++)
        if (strcmp(value, format_ext[f]) == 0) {
            format = (figure_format)f;
            return TRUE;
        }
    return bct_cli_bad_value(error, "--format %s: png, pdf or svg", value);
}

/* A PDF or SVG figure is written into memory as it is drawn and to its
 * file when saved (its name is known only then): the buffer is the
 * surface's user data. */
static const cairo_user_data_key_t buffer_key;

static cairo_status_t append(void *buffer, const unsigned char *data, unsigned int n)
{
    g_byte_array_append(buffer, data, n);
    return CAIRO_STATUS_SUCCESS;
}

static void free_buffer(void *buffer)
{
    g_byte_array_unref(buffer);
}

cairo_surface_t *plot_figure_create(int width, int height)
{
    if (format == FORMAT_PNG)
        return cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
    GByteArray *buffer = g_byte_array_new();
    cairo_surface_t *s = format == FORMAT_PDF ? cairo_pdf_surface_create_for_stream(append, buffer, width, height)
                                              : cairo_svg_surface_create_for_stream(append, buffer, width, height);
    cairo_surface_set_user_data(s, &buffer_key, buffer, free_buffer);
    return s;
}

int plot_output_path(char *buf, size_t n, const char *dir, const char *name, int force)
{
    size_t len = strlen(name);
    if (len > 4 && strcmp(name + len - 4, ".png") == 0)
        snprintf(buf, n, "%s/%.*s.%s", dir, (int)(len - 4), name, format_ext[format]);
    else
        snprintf(buf, n, "%s/%s", dir, name);
    return plot_may_write(buf, force);
}

/* Ends the PDF or SVG document s and writes it to path. */
static cairo_status_t write_vector(cairo_surface_t *s, const char *path)
{
    cairo_surface_finish(s);
    cairo_status_t st = cairo_surface_status(s);
    if (st != CAIRO_STATUS_SUCCESS)
        return st;
    GByteArray *buffer = cairo_surface_get_user_data(s, &buffer_key);
    FILE *f = fopen(path, "wb");
    if (!f)
        return CAIRO_STATUS_WRITE_ERROR;
    size_t n = fwrite(buffer->data, 1, buffer->len, f);
    return fclose(f) != 0 || n != buffer->len ? CAIRO_STATUS_WRITE_ERROR : CAIRO_STATUS_SUCCESS;
}

int plot_save_figure(cairo_surface_t *s, const char *dir, const char *name, int force)
{
    char path[4096];
    if (plot_output_path(path, sizeof path, dir, name, force) < 0) {
        cairo_surface_destroy(s);
        return -1;
    }
    cairo_status_t st = format == FORMAT_PNG ? cairo_surface_write_to_png(s, path) : write_vector(s, path);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS) {
        fprintf(stderr, "%s: %s: cannot write: %s\n", plot_program, path,
                cairo_status_to_string(st));
        return -1;
    }
    printf("%s\n", path);
    return 0;
}

unsigned char plot_byte(double c)
{
    return (unsigned char)lround(255 * fmin(fmax(c, 0), 1));
}
