/* cloud.h - point clouds in mm: a surface scan or a model's skin nodes,
 * read from PLY (ASCII, binary little or big endian) or XYZ text, and
 * written back as a PLY with a signed distance per point and its colour. */
#ifndef BCT_CLOUD_H
#define BCT_CLOUD_H

#include <stddef.h>

#include "bct_plugin.h"

typedef struct bct_cloud {
    size_t  n;
    double *xyz;                /* 3 n, x y z of point i at 3 i */
} bct_cloud;

/* n points, all 0. Caller owns: bct_cloud_destroy. NULL when out of memory. */
bct_cloud *bct_cloud_create(size_t n);
void bct_cloud_destroy(bct_cloud *c);

/* Reads path: PLY when it starts with "ply", otherwise XYZ text (x y z per
 * line, separated by spaces, tabs or commas; '#' comments; further columns
 * ignored). Only the vertex element's x, y, z are read; faces and other
 * properties are skipped. Caller owns the result; NULL with a message that
 * names the file and the line (or, in binary PLY, the vertex). */
bct_cloud *bct_cloud_read(const char *path, bct_error *err);

/* Writes c as ASCII PLY with property signed_distance_mm = value[i] (may be
 * NULL) coloured blue-white-red over [-vmax, vmax], and comment. 0, or -1
 * with a message. */
int bct_cloud_write_ply(const char *path, const bct_cloud *c, const double *value, double vmax,
                        const char *comment, bct_error *err);

#endif
