/* surface_plot.h - the signed distance of a registered scan in three views
 * with a colour bar in mm (like thesis fig. 4.5). */
#ifndef BCT_SURFACE_PLOT_H
#define BCT_SURFACE_PLOT_H

#include "cloud.h"

/* Draws the points of c, one disc of radius rad_mm each, coloured by d over
 * [-vmax, vmax] (blue inward, red outward), in frontal, lateral and top
 * views; writes dir/name (PNG). 0, or -1 with a message on stderr. */
int surface_plot_views(const bct_cloud *c, const double *d, double vmax, double rad_mm, const char *title,
                       const char *dir, const char *name, int force);

#endif
