/* data.h - measured cavity data (issue 8): a series of visits, each with a
 * day and any of volume, three perpendicular diameters and the centroid,
 * optional uncertainties and the measuring method. Read from CSV or from
 * HDF5 with the same columns; written by bct synth. */
#ifndef BCT_FIT_DATA_H
#define BCT_FIT_DATA_H

#include <stddef.h>

#include "bct_plugin.h"

enum {
    OBS_VOLUME, /* volume_cm3 */
    OBS_DX, OBS_DY, OBS_DZ, /* diam_x_mm ... */
    OBS_CX, OBS_CY, OBS_CZ, /* centroid_x_mm ... */
    OBS_N
};
enum { METHOD_NONE, METHOD_SALINE, METHOD_US, METHOD_CT, METHOD_MRI, METHOD_N };

/* The largest day a series may hold: ten years of follow-up. Beyond it a day
 * is a wrong unit (seconds, a date) rather than a visit, and its step index
 * on the fitting lattice would overflow. */
#define BCT_DATA_MAX_DAY 3650

extern const char *const obs_column[OBS_N];    /* "volume_cm3", ... */
extern const char *const obs_unit[OBS_N];      /* "cm^3", "mm", ... */
extern const char *const method_name[METHOD_N]; /* "", "saline", "us", ... */

typedef struct bct_data {
    char   *file;
    size_t  n;                  /* visits */
    double *day;                /* increasing */
    double (*y)[OBS_N];         /* NaN = not measured */
    double (*sd)[OBS_N];        /* NaN = no uncertainty given */
    int    *method;             /* METHOD_* per visit */
    int     has[OBS_N];         /* column present with at least one value */
    int    *src_line;           /* CSV line (or HDF5 row + 1) of each visit */
} bct_data;

/* Reads path: HDF5 when it ends in .h5/.hdf5, CSV otherwise. Errors name the
 * file and the line (CSV) or dataset and row (HDF5). Caller owns the result:
 * bct_data_destroy. */
bct_data *bct_data_read(const char *path, bct_error *err);
bct_data *bct_data_read_csv(const char *path, bct_error *err);
bct_data *bct_data_read_h5(const char *path, bct_error *err);
/* Writes d as CSV (with the given comment lines, may be NULL) or HDF5. */
int bct_data_write_csv(const bct_data *d, const char *path, const char *comment, bct_error *err);
int bct_data_write_h5(const bct_data *d, const char *path, bct_error *err);

/* An empty series of n visits (all NaN). Caller owns it. */
bct_data *bct_data_alloc(size_t n);
void bct_data_destroy(bct_data *d);

#endif
