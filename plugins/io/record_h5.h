/* record_h5.h - private HDF5 helpers shared by the record writer and reader:
 * turning the HDF5 error stack into a bct_error, attributes, extendible
 * datasets that grow by whole rows, ragged tables indexed per entry (the
 * cavity sites, the skin nodes) and the /outcome group's handles. Not part
 * of the public API. */
#ifndef BCT_RECORD_H5_H
#define BCT_RECORD_H5_H

#include <hdf5.h>

#include "record.h"

/* The per-step series: name, element kind, columns, where in a row, unit.
 * One table for writer and reader so the two cannot drift apart. */
enum { RH5_I32, RH5_I64, RH5_F64 };
typedef struct rh5_series {
    const char *name;
    int         kind;
    int         cols;
    size_t      offset;         /* offsetof(bct_record_row, ...) */
    const char *unit;           /* the free-text `unit` attribute of format 1 */
    const char *units;          /* CF `units` (UDUNITS spelling); NULL = the raw strain unit */
} rh5_series;
#define RH5_NSERIES 11
extern const rh5_series rh5_series_table[RH5_NSERIES];
hid_t rh5_native(int kind);

/* Disables HDF5's automatic error printing (process-wide). */
void rh5_quiet(void);

/* Formats "<path>: <what>[: <strerror of the failed system call>] (HDF5:
 * <innermost HDF5 messages>)" into err and clears the stack; returns -1. */
int rh5_fail(bct_error *err, const char *path, const char *what);

/* A unit as a plugin spells it ("J/m^3", "mm^3", "ng/ml", "a.u.") in the
 * UDUNITS spelling CF's `units` attribute takes ("J m-3", "mm3", "ng ml-1",
 * "1"); "" and NULL are "1". */
void rh5_udunits(const char *unit, char *out, size_t n);
/* Writes the CF `units` attribute of obj: rh5_udunits(unit). */
int rh5_attr_units(hid_t obj, const char *unit);

/* Opens a record read-only; a file whose writer has not closed it (running
 * or killed) only opens in SWMR read mode, which also tells it is not
 * complete (*complete = 0). -1 with err (may be NULL) naming the file. */
hid_t rh5_open_read(const char *path, int *complete, bct_error *err);

/* Root/object attributes. Strings are fixed-length, NUL-terminated ASCII. */
int rh5_attr_string(hid_t obj, const char *name, const char *value);
int rh5_attr_doubles(hid_t obj, const char *name, const double *v, hsize_t n);
int rh5_attr_ints(hid_t obj, const char *name, const int *v, hsize_t n);
int rh5_attr_u64(hid_t obj, const char *name, uint64_t v);

/* Reads a string attribute into a malloc'ed string (caller frees); NULL if
 * absent or not a string. */
char *rh5_read_attr_string(hid_t obj, const char *name);
/* Reads exactly n numbers of an attribute as type mem (H5T_NATIVE_*); -1 if absent. */
int rh5_read_attr(hid_t obj, const char *name, hid_t mem, void *out, hsize_t n);

/* The record's file-space page (paged aggregation, record.c). */
#define RH5_PAGE 4096

/* Creates an extendible dataset of shape (0, tail...) with chunks of
 * chunk_rows rows (fewer when an unfiltered chunk would not fit one page),
 * deflated when deflate > 0, with a Fletcher32 checksum per chunk.
 * rank = 1 + ntail. */
hid_t rh5_create_ext(hid_t loc, const char *name, hid_t type, int ntail,
                     const hsize_t *tail, hsize_t chunk_rows, int deflate);

/* Appends nrows rows at row `at` (the dataset's current length). */
int rh5_append(hid_t ds, hid_t mem, hsize_t at, hsize_t nrows, const void *buf);

/* Reads rows [from, from+nrows) of a dataset into buf. */
int rh5_read_rows(hid_t ds, hid_t mem, hsize_t from, hsize_t nrows, void *buf);

/* Current number of rows (first dimension); -1 on error. */
long long rh5_rows(hid_t ds);

/* Shrinks (or grows) a dataset to nrows rows (H5Dset_extent on dimension 0). */
int rh5_set_rows(hid_t ds, hsize_t nrows);

/* A ragged table: the rows (n x cols) of all entries concatenated in data,
 * indexed per entry by off (int64, first row) and cnt (int32, rows):
 * /cavity/ijk and /outcome/skin. */
typedef struct rh5_ragged {
    hid_t data, off, cnt;
} rh5_ragged;

/* Creates data (cols columns, deflated chunks of chunk_rows rows), off and
 * cnt as name, <off_name>, <cnt_name> in loc; -1 if one fails. */
int rh5_ragged_create(rh5_ragged *t, hid_t loc, const char *name, hid_t type, hsize_t cols,
                      hsize_t chunk_rows, const char *off_name, const char *cnt_name);
/* Appends entry `entry` (nrows rows of buf, at data row `first`): the rows
 * first and the index after them, so a reader that sees the index entry
 * sees its rows. */
int rh5_ragged_append(const rh5_ragged *t, hid_t mem, hsize_t entry, hsize_t first,
                      int32_t nrows, const void *buf);
/* The data row where the first n entries end; -1 on error. */
long long rh5_ragged_end(const rh5_ragged *t, hsize_t n);
/* Shrinks the index to n entries and data to rows rows. */
int rh5_ragged_truncate(const rh5_ragged *t, hsize_t n, hsize_t rows);
/* Closes the three datasets that are open and zeroes t. */
void rh5_ragged_close(rh5_ragged *t);

/* Opens /group/name; -1 (and no HDF5 error) when it does not exist. */
hid_t rh5_open_ds(hid_t file, const char *group, const char *name);
/* Opens /fields/<f>, <f>_step and <f>_max of field f; -1 if one is missing. */
int rh5_open_field(hid_t file, int f, hid_t *values, hid_t *steps, hid_t *maxes);
/* Opens /cavity/ijk, offsets, counts, steps; -1 if one is missing. */
int rh5_open_cavity(hid_t file, rh5_ragged *ijk, hid_t *steps);

/* The /outcome group (optional: records before it have none). */
typedef struct rh5_outcome {
    hid_t step;                 /* /outcome/step, int32 */
    hid_t value[BCT_OUTCOME_N]; /* /outcome/<bct_outcome_names[i]>, float64 */
    rh5_ragged skin;            /* /outcome/skin (rows x BCT_SKIN_STRIDE), skin_offsets, skin_counts */
} rh5_outcome;
/* Opens every /outcome dataset: 1 when all are there, 0 when the record has
 * no /outcome group (nothing open), -1 when the group lacks one. */
int rh5_open_outcome(hid_t file, rh5_outcome *o);
/* Closes what is open and zeroes o. */
void rh5_outcome_close(rh5_outcome *o);

#endif
