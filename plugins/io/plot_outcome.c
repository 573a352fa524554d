/* plot_outcome.c - bct-plot's pictures of the healed breast from a record's
 * /outcome: the signed skin distance in three views (like thesis fig. 4.5),
 * the pre-op and healed silhouettes, dent depth / volume deficit / BRA over
 * days, and the healed skin as an ASCII PLY point cloud. */
#include "plot_outcome.h"
#include "plot_axes.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define VIEWS_W 1500
#define VIEWS_H 580
#define CONT_W 1200
#define CONT_H 620
#define SER_W 1500
#define SER_H 500
#define SIL_BINS 90

/* Offsets of a skin node's fields (BCT_SKIN_STRIDE floats, bct_plugin.h). */
enum { SK_PRE = 0, SK_HEALED = 3, SK_DIST = 6, SK_AREA = 7 };

/* The skin nodes of one outcome step. */
typedef struct skin {
    float  *v;                  /* n x BCT_SKIN_STRIDE, owned (bct_record_reader_outcome_skin) */
    int32_t n, step;
    double  day;
} skin;

/* A view: horizontal axis u, vertical axis v, seen from +depth (so a larger
 * depth coordinate is nearer and is drawn later). u increases to the right
 * in every view, so the frontal view is the mirror image of what an observer
 * at +y sees; the axes say which way is which. */
typedef struct view {
    int u, v, depth;
    const char *title;
} view;
static const view VIEWS[3] = {
    { 0, 2, 1, "frontal (x-z), from anterior +y" },
    { 1, 2, 0, "lateral (y-z), from +x" },
    { 0, 1, 2, "top (x-y), from superior +z" },
};
static const char *const AXIS_NAME[3] = { "x", "y", "z" };

static const float *node(const skin *s, int32_t i)
{
    return s->v + (size_t)i * BCT_SKIN_STRIDE;
}

/* The window of the pre-op and healed positions on axes u and v, padded. */
static void skin_window(const skin *s, int u, int v, double lo[2], double hi[2])
{
    lo[0] = lo[1] = INFINITY;
    hi[0] = hi[1] = -INFINITY;
    for (int32_t i = 0; i < s->n; i++)
        for (int o = SK_PRE; o <= SK_HEALED; o += SK_HEALED) {
            const float *x = node(s, i) + o;
            lo[0] = fmin(lo[0], x[u]), hi[0] = fmax(hi[0], x[u]);
            lo[1] = fmin(lo[1], x[v]), hi[1] = fmax(hi[1], x[v]);
        }
    for (int a = 0; a < 2; a++) {
        double pad = fmax(0.05 * (hi[a] - lo[a]), 1);
        lo[a] -= pad, hi[a] += pad;
    }
}

/* The colour scale's half range: max |distance| rounded up to a tick, so
 * that the map is symmetric about 0 (white). */
static double distance_range(const skin *s)
{
    double m = 0;
    for (int32_t i = 0; i < s->n; i++)
        m = fmax(m, fabs(node(s, i)[SK_DIST]));
    if (!(m > 0))
        return 1;
    double lo = -m, hi = m;
    plot_nice_range(&lo, &hi, 6);
    return fmax(-lo, hi);
}

static plot_rgb distance_colour(double d, double vmax)
{
    return plot_diverging(0.5 + d / (2 * vmax));
}

typedef struct depth_idx {
    float   d;
    int32_t i;
} depth_idx;

static int by_depth(const void *a, const void *b)
{
    float x = ((const depth_idx *)a)->d, y = ((const depth_idx *)b)->d;
    return (x > y) - (x < y);
}

/* The healed nodes from far to near along axis depth: painter's order.
 * Caller frees; NULL when out of memory. */
static depth_idx *painter_order(const skin *s, int depth)
{
    depth_idx *o = malloc(((size_t)s->n + 1) * sizeof *o);
    if (!o)
        return NULL;
    for (int32_t i = 0; i < s->n; i++)
        o[i] = (depth_idx){ node(s, i)[SK_HEALED + depth], i };
    qsort(o, (size_t)s->n, sizeof *o, by_depth);
    return o;
}

static void frame_view(const plot_panel *pn, const view *w)
{
    char xl[16], yl[16];
    snprintf(xl, sizeof xl, "%s (mm)", AXIS_NAME[w->u]);
    snprintf(yl, sizeof yl, "%s (mm)", AXIS_NAME[w->v]);
    plot_frame(&pn->a, w->title, xl, yl);
}

/* View q of the healed skin: one disc per node, of the node's area (a little
 * larger, so neighbours close the surface), coloured by its distance. */
static int distance_panel(cairo_t *cr, const skin *s, int q, double vmax)
{
    const view *w = &VIEWS[q];
    double lo[2], hi[2];
    skin_window(s, w->u, w->v, lo, hi);
    plot_panel pn;
    plot_panel_layout(&pn, cr, q, 3, VIEWS_W, VIEWS_H, lo[0], hi[0], lo[1], hi[1], 150);
    depth_idx *ord = painter_order(s, w->depth);
    if (!ord)
        return -1;
    cairo_save(cr);
    cairo_rectangle(cr, pn.a.x0, pn.a.y0, pn.a.w, pn.a.h);
    cairo_clip_preserve(cr);
    /* Grey ground, so that unmoved (white) skin shows; a faint edge per node
     * shows the surface where neighbours have the same colour. */
    cairo_set_source_rgb(cr, 0.80, 0.80, 0.80);
    cairo_fill(cr);
    cairo_set_line_width(cr, 0.5);
    for (int32_t k = 0; k < s->n; k++) {
        const float *x = node(s, ord[k].i);
        double r = fmax(1.2 * sqrt(fmax(x[SK_AREA], 0) / M_PI), 0.8 / pn.scale);
        plot_rgb c = distance_colour(x[SK_DIST], vmax);
        plot_disc(cr, &pn, x[SK_HEALED + w->u], x[SK_HEALED + w->v], r);
        cairo_set_source_rgb(cr, c.r, c.g, c.b);
        cairo_fill_preserve(cr);
        cairo_set_source_rgba(cr, 0, 0, 0, 0.25);
        cairo_stroke(cr);
    }
    cairo_restore(cr);
    free(ord);
    frame_view(&pn, w);
    return 0;
}

static int plot_skin_distance(const skin *s, double vmax, const char *dir, int force)
{
    cairo_surface_t *sf = plot_figure_create(VIEWS_W, VIEWS_H);
    cairo_t *cr = cairo_create(sf);
    plot_background(cr, VIEWS_W, VIEWS_H);
    char title[256];
    snprintf(title, sizeof title, "Healed skin: signed distance to the pre-operative skin, "
             "step %d, day %.4g", (int)s->step, s->day);
    plot_text(cr, VIEWS_W / 2.0, 14, 19, 0.5, 0, 0, title);
    plot_text(cr, VIEWS_W / 2.0, 42, 14, 0.5, 0, 0,
              "blue: inward (a dent), white: unchanged, red: outward; nearer nodes on top");
    int rc = 0;
    for (int q = 0; q < 3 && rc == 0; q++)
        rc = distance_panel(cr, s, q, vmax);
    plot_colorbar_map(cr, VIEWS_W - 125, 90, 22, VIEWS_H - 170, -vmax, vmax,
                      "signed distance (mm), + outward", plot_diverging);
    cairo_destroy(cr);
    if (rc < 0) {
        cairo_surface_destroy(sf);
        fprintf(stderr, "bct-plot: out of memory for %d skin nodes\n", (int)s->n);
        return -1;
    }
    return plot_save_figure(sf, dir, "skin_distance.png", force);
}

/* The silhouette of the skin positions at offset o projected on (u, v): in
 * each of nb angle bins around c the farthest point, in angle order and
 * closed (the first point repeated). That outlines a star-shaped set, which a
 * breast seen from the front or the side is; a convex hull would bridge a
 * dent or the inframammary fold. nb falls with the node count (16 nodes a
 * bin, 16 to SIL_BINS bins), and a bin whose farthest point lies more than
 * 15% inside both neighbours' is dropped: in a sparse set such a bin holds
 * only interior points, while a real dent is wide and shallow. Empty bins are
 * skipped. xs, ys hold SIL_BINS + 1 points; returns how many were set. */
static size_t silhouette(const skin *s, int o, int u, int v, const double c[2], double *xs,
                         double *ys)
{
    int nb = s->n / 16 < 16 ? 16 : s->n / 16 > SIL_BINS ? SIL_BINS : s->n / 16;
    double best[SIL_BINS];
    int32_t who[SIL_BINS];
    for (int b = 0; b < nb; b++)
        best[b] = -1;
    for (int32_t i = 0; i < s->n; i++) {
        const float *x = node(s, i) + o;
        double du = x[u] - c[0], dv = x[v] - c[1], r2 = du * du + dv * dv;
        int b = (int)((atan2(dv, du) + M_PI) / (2 * M_PI) * nb);
        b = b < nb ? b : nb - 1;
        if (r2 > best[b])
            best[b] = r2, who[b] = i;
    }
    size_t k = 0;
    for (int b = 0; b < nb; b++) {
        double prev = best[(b + nb - 1) % nb], next = best[(b + 1) % nb];
        if (best[b] < 0 || sqrt(best[b]) < 0.85 * fmin(sqrt(fmax(prev, 0)), sqrt(fmax(next, 0))))
            continue;
        xs[k] = node(s, who[b])[o + u];
        ys[k++] = node(s, who[b])[o + v];
    }
    if (k)
        xs[k] = xs[0], ys[k] = ys[0], k++;
    return k;
}

/* A dent of a millimetre vanishes in a 200 mm outline: the factor (1, 2,
 * 5, 10, 20, ...) that makes the largest skin displacement about 4% of the
 * breast's extent, 1 when it already is. */
static double exaggeration(const skin *s)
{
    double dmax = 0, lo = INFINITY, hi = -INFINITY;
    for (int32_t i = 0; i < s->n; i++) {
        const float *x = node(s, i);
        double d = 0;
        for (int c = 0; c < 3; c++)
            d += (x[SK_HEALED + c] - x[SK_PRE + c]) * (x[SK_HEALED + c] - x[SK_PRE + c]);
        dmax = fmax(dmax, sqrt(d));
        lo = fmin(lo, x[SK_PRE + 2]), hi = fmax(hi, x[SK_PRE + 2]);
    }
    double want = 0.04 * (hi - lo), k = 1;
    static const double steps[] = { 1, 2, 5 };
    for (int e = 0; dmax > 0 && k * dmax < want && e < 30; e++)
        k = steps[e % 3] * pow(10, e / 3);
    return k > 1 && k * dmax > want ? k : 1;
}

/* The skin with its healed positions moved k times as far from the pre-op
 * ones (k = 1: a plain copy). Caller frees the returned copy's v. */
static skin exaggerate(const skin *s, double k)
{
    skin e = *s;
    e.v = malloc((size_t)s->n * BCT_SKIN_STRIDE * sizeof *e.v);
    if (!e.v)
        return e;
    memcpy(e.v, s->v, (size_t)s->n * BCT_SKIN_STRIDE * sizeof *e.v);
    for (int32_t i = 0; i < s->n; i++)
        for (int c = 0; c < 3; c++) {
            float *x = e.v + (size_t)i * BCT_SKIN_STRIDE;
            x[SK_HEALED + c] = (float)(x[SK_PRE + c] + k * (x[SK_HEALED + c] - x[SK_PRE + c]));
        }
    return e;
}

/* View q (frontal or lateral): the pre-op outline against the healed one,
 * both binned around the pre-op centroid so that equal angles compare. */
static void contour_panel(cairo_t *cr, const skin *s, int q, double gain)
{
    const view *w = &VIEWS[q];
    double lo[2], hi[2], c[2] = { 0, 0 }, xs[SIL_BINS + 1], ys[SIL_BINS + 1];
    skin_window(s, w->u, w->v, lo, hi);
    plot_panel pn;
    plot_panel_layout(&pn, cr, q, 2, CONT_W, CONT_H, lo[0], hi[0], lo[1], hi[1], 0);
    for (int32_t i = 0; i < s->n; i++)
        c[0] += node(s, i)[SK_PRE + w->u] / s->n, c[1] += node(s, i)[SK_PRE + w->v] / s->n;
    static const plot_rgb pre = { 0.25, 0.25, 0.25 };
    size_t k = silhouette(s, SK_PRE, w->u, w->v, c, xs, ys);
    plot_line(&pn.a, xs, ys, k, pre, 2.0, 1);
    k = silhouette(s, SK_HEALED, w->u, w->v, c, xs, ys);
    plot_line(&pn.a, xs, ys, k, plot_palette[1], 2.4, 0);
    frame_view(&pn, w);
    char healed[96];
    if (gain > 1)
        snprintf(healed, sizeof healed, "healed, day %.4g, changes x %g", s->day, gain);
    else
        snprintf(healed, sizeof healed, "healed, day %.4g", s->day);
    plot_legend_entry e[2] = { { "pre-operative", pre, 2.0, 1, -1 },
                               { healed, plot_palette[1], 2.4, 0, -1 } };
    plot_legend(&pn.a, e, 2, q == 1); /* lateral: the front (+y) is on the right */
}

static int plot_contours(const skin *s, const char *dir, int force)
{
    cairo_surface_t *sf = plot_figure_create(CONT_W, CONT_H);
    cairo_t *cr = cairo_create(sf);
    plot_background(cr, CONT_W, CONT_H);
    char title[256];
    snprintf(title, sizeof title, "Breast contours, pre-operative and healed: step %d, day %.4g",
             (int)s->step, s->day);
    plot_text(cr, CONT_W / 2.0, 14, 19, 0.5, 0, 0, title);
    double k = exaggeration(s);
    skin e = exaggerate(s, k);
    if (!e.v)
        k = 1, e = *s;
    for (int q = 0; q < 2; q++)
        contour_panel(cr, &e, q, k);
    if (e.v != s->v)
        free(e.v);
    cairo_destroy(cr);
    return plot_save_figure(sf, dir, "contours.png", force);
}

/* Panel k of three side by side: quantity y over days t. */
static void series_panel(cairo_t *cr, int k, const double *t, const double *y, size_t n,
                         const char *title, const char *ylabel)
{
    plot_axes a = { .cr = cr, .x0 = k * SER_W / 3.0 + 85, .y0 = 50, .w = SER_W / 3.0 - 115,
                    .h = SER_H - 50 - 75, .xmin = 0, .xmax = 1, .ymin = 0, .ymax = 0, .grid = 1 };
    for (size_t e = 0; e < n; e++) {
        a.xmax = fmax(a.xmax, t[e]);
        a.ymin = fmin(a.ymin, y[e]);
        a.ymax = fmax(a.ymax, y[e] * 1.05);
    }
    plot_nice_range(&a.xmin, &a.xmax, 6);
    plot_nice_range(&a.ymin, &a.ymax, 6);
    plot_frame(&a, title, "time after surgery (days)", ylabel);
    plot_line(&a, t, y, n, plot_palette[k], 2.2, 0);
    plot_markers(&a, t, y, n, plot_palette[k], 0, 5);
}

static int plot_outcome_series(bct_record_reader *rd, const int32_t *steps, size_t n,
                               const char *dir, int force)
{
    static const int q[3] = { BCT_OUT_DENT_DEPTH, BCT_OUT_VOLUME_DEFICIT, BCT_OUT_BRA };
    static const char *const title[3] = { "Dent depth", "Volume deficit", "Breast retraction (BRA)" };
    static const char *const ylabel[3] = { "dent depth (mm)", "volume deficit (cm\xc2\xb3)", "BRA (mm)" };
    double *t = malloc((n + 1) * sizeof *t), *y = malloc(3 * (n + 1) * sizeof *y);
    if (!t || !y) {
        free(t);
        free(y);
        fprintf(stderr, "bct-plot: out of memory for %zu outcome steps\n", n);
        return -1;
    }
    for (size_t e = 0; e < n; e++) {
        double v[BCT_OUTCOME_N];
        bct_record_reader_outcome(rd, steps[e], v);
        t[e] = bct_record_reader_step_day(rd, steps[e]);
        for (int k = 0; k < 3; k++)
            y[k * (n + 1) + e] = v[q[k]];
    }
    cairo_surface_t *sf = plot_figure_create(SER_W, SER_H);
    cairo_t *cr = cairo_create(sf);
    plot_background(cr, SER_W, SER_H);
    for (int k = 0; k < 3; k++)
        series_panel(cr, k, t, y + k * (n + 1), n, title[k], ylabel[k]);
    cairo_destroy(cr);
    free(t);
    free(y);
    return plot_save_figure(sf, dir, "outcome.png", force);
}

/* skin_healed.ply: the healed nodes with their distance and its colour. */
static int write_ply(const skin *s, double vmax, const char *dir, int force)
{
    char path[4096];
    if (plot_output_path(path, sizeof path, dir, "skin_healed.ply", force) < 0)
        return -1;
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "bct-plot: %s: cannot write: %s\n", path, strerror(errno));
        return -1;
    }
    fprintf(f, "ply\nformat ascii 1.0\n"
            "comment bct healed skin, step %d, day %g: x y z mm (mesh frame), signed distance to "
            "the pre-operative skin mm (+ outward), colour blue-white-red over +-%g mm\n"
            "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
            "property float signed_distance_mm\nproperty uchar red\nproperty uchar green\n"
            "property uchar blue\nend_header\n", (int)s->step, s->day, vmax, (int)s->n);
    for (int32_t i = 0; i < s->n; i++) {
        const float *x = node(s, i);
        plot_rgb c = distance_colour(x[SK_DIST], vmax);
        fprintf(f, "%.9g %.9g %.9g %.9g %u %u %u\n", x[SK_HEALED], x[SK_HEALED + 1],
                x[SK_HEALED + 2], x[SK_DIST], plot_byte(c.r), plot_byte(c.g), plot_byte(c.b));
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) {
        fprintf(stderr, "bct-plot: %s: cannot write: %s\n", path, strerror(errno));
        return -1;
    }
    printf("%s\n", path);
    return 0;
}

/* The figures of the skin of the last outcome step; -1 at the first failure. */
static int plot_skin(const skin *s, const char *dir, int force, int *written)
{
    double vmax = distance_range(s);
    if (plot_skin_distance(s, vmax, dir, force) < 0)
        return -1;
    ++*written;
    if (plot_contours(s, dir, force) < 0)
        return -1;
    ++*written;
    if (write_ply(s, vmax, dir, force) < 0)
        return -1;
    ++*written;
    return 0;
}

int plot_outcome(bct_record_reader *rd, const char *record_path, const char *dir, int force,
                 int *written)
{
    size_t n;
    const int32_t *steps = bct_record_reader_outcome_steps(rd, &n);
    if (n == 0)
        return 0;
    skin s = { .step = steps[n - 1], .day = bct_record_reader_step_day(rd, steps[n - 1]) };
    bct_error err = { 0 };
    if (bct_record_reader_outcome_skin(rd, s.step, &s.v, &s.n, &err) < 0) {
        fprintf(stderr, "bct-plot: %s\n", err.msg);
        return -1;
    }
    int rc = plot_outcome_series(rd, steps, n, dir, force);
    *written += rc == 0;
    if (rc == 0 && s.n == 0)
        fprintf(stderr, "bct-plot: %s: the outcome of step %d has no skin nodes: no skin "
                "figures\n", record_path, (int)s.step);
    else if (rc == 0)
        rc = plot_skin(&s, dir, force, written);
    free(s.v);
    return rc;
}
