/* surface_plot.c - three views of a registered scan coloured by its signed
 * distance to the model (see surface_plot.h). Painter's order: the points
 * nearer the viewer are drawn last. */
#include "surface_plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "plot_axes.h"

#define W 1500
#define H 620

static const struct { int u, v, depth; const char *title; } VIEWS[3] = {
    {0, 2, 1, "frontal (x-z), from +y"},
    {1, 2, 0, "lateral (y-z), from +x"},
    {0, 1, 2, "top (x-y), from +z"},
};

typedef struct ord {
    double d;
    size_t i;
} ord;

static int by_d(const void *a, const void *b)
{
    double x = ((const ord *)a)->d, y = ((const ord *)b)->d;
    return (x > y) - (x < y);
}

static int view_panel(cairo_t *cr, const bct_cloud *c, const double *d, double vmax, double rad, int q)
{
    int u = VIEWS[q].u, v = VIEWS[q].v, z = VIEWS[q].depth;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    ord *o = malloc((c->n + 1) * sizeof *o);
    if (!o)
        return -1;
    for (size_t i = 0; i < c->n; i++) {
        const double *x = c->xyz + 3 * i;
        lo[0] = fmin(lo[0], x[u]), hi[0] = fmax(hi[0], x[u]);
        lo[1] = fmin(lo[1], x[v]), hi[1] = fmax(hi[1], x[v]);
        o[i] = (ord){x[z], i};
    }
    qsort(o, c->n, sizeof *o, by_d);
    plot_panel pn;
    plot_panel_layout(&pn, cr, q, 3, W, H, lo[0] - 5, hi[0] + 5, lo[1] - 5, hi[1] + 5, 150);
    cairo_save(cr);
    cairo_rectangle(cr, pn.a.x0, pn.a.y0, pn.a.w, pn.a.h);
    cairo_clip_preserve(cr);
    cairo_set_source_rgb(cr, 0.80, 0.80, 0.80);
    cairo_fill(cr);
    for (size_t k = 0; k < c->n; k++) {
        const double *x = c->xyz + 3 * o[k].i;
        plot_rgb col = plot_diverging(0.5 + d[o[k].i] / (2 * vmax));
        plot_disc(cr, &pn, x[u], x[v], fmax(rad, 0.8 / pn.scale));
        cairo_set_source_rgb(cr, col.r, col.g, col.b);
        cairo_fill(cr);
    }
    cairo_restore(cr);
    free(o);
    char xl[16], yl[16];
    snprintf(xl, sizeof xl, "%c (mm)", "xyz"[u]);
    snprintf(yl, sizeof yl, "%c (mm)", "xyz"[v]);
    plot_frame(&pn.a, VIEWS[q].title, xl, yl);
    return 0;
}

int surface_plot_views(const bct_cloud *c, const double *d, double vmax, double rad_mm, const char *title,
                       const char *dir, const char *name, int force)
{
    cairo_surface_t *sf = plot_figure_create(W, H);
    cairo_t *cr = cairo_create(sf);
    plot_background(cr, W, H);
    plot_text(cr, W / 2.0, 10, 19, 0.5, 0, 0, title);
    plot_text(cr, W / 2.0, 36, 14, 0.5, 0, 0,
              "scan registered to the model (model frame); blue: scan inside the model, red: outside");
    int rc = 0;
    for (int q = 0; q < 3 && rc == 0; q++)
        rc = view_panel(cr, c, d, vmax, rad_mm, q);
    plot_colorbar_map(cr, W - 125, 90, 22, H - 170, -vmax, vmax, "signed distance (mm), + outward",
                      plot_diverging);
    cairo_destroy(cr);
    if (rc) {
        cairo_surface_destroy(sf);
        fprintf(stderr, "%s: out of memory for %zu points\n", plot_program, c->n);
        return -1;
    }
    return plot_save_figure(sf, dir, name, force);
}
