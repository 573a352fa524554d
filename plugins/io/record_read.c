/* record_read.c - opens a run record for bct-info, bct-plot, replay and
 * resume: checks that it is a bct record this program can read, loads the
 * meta data, the series and the indexes, and reads cavities and fields of
 * single steps on demand. Follows a growing file in SWMR read mode. */
#include "record.h"
#include "record_h5.h"
#include "h5check.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define NSTR (4 + 2 * BCT_ROLES + 2 * BCT_FIELDS)
/* Limits a hostile file cannot talk us past: [run] max_steps and [domain]
 * nx/ny/nz allow no more, so a real record never has more. */
#define MAX_ROWS 10000000LL
#define MAX_DIM  2048
#define STR_FIELD_UNIT (4 + 2 * BCT_ROLES)
#define STR_RAW_UNIT (STR_FIELD_UNIT + BCT_FIELDS)
/* No breast mesh has more skin nodes than this. */
#define MAX_SKIN_NODES 10000000

/* The index of a ragged table (rh5_ragged) as read: per entry its step,
 * first row and row count. Arrays owned by the reader. */
typedef struct ragged_index {
    int32_t *step, *count;
    int64_t *first;
    size_t   n;
} ragged_index;

struct bct_record_reader {
    char   *path;
    hid_t   file;
    int     complete, version;
    bct_record_meta meta;
    char   *strs[NSTR];             /* owned strings behind meta and units */
    size_t  nsites;
    hid_t   series[RH5_NSERIES];
    hid_t   field[BCT_FIELDS], fstep_ds[BCT_FIELDS], fmax_ds[BCT_FIELDS];
    rh5_ragged cav;                 /* /cavity/ijk, offsets, counts */
    hid_t   cav_steps;
    bct_record_row *rows;
    size_t  nrows;
    ragged_index cavix;
    int     has_outcome;            /* 0: a record from before /outcome */
    rh5_outcome out;
    ragged_index outix;             /* /outcome/step and the skin index */
    double *out_values;             /* outix.n x BCT_OUTCOME_N */
    int32_t *fstep[BCT_FIELDS];
    double  *fmax[BCT_FIELDS];
    size_t  nf[BCT_FIELDS];
};

/* Opens read-only, in SWMR read mode when the writer has not closed it. */
static int open_file(bct_record_reader *rd, bct_error *err)
{
    rd->file = rh5_open_read(rd->path, &rd->complete, err);
    return rd->file < 0 ? -1 : 0;
}

/* A dataset must have the rank and trailing dims the writer gives it and at
 * most max_rows rows. HDF5 reads every column the file declares into our
 * buffer, so another shape would write past it (and a rank above 4 past
 * record_h5.c's dims[4]); 10^12 declared rows would be allocated. */
static int check_shape(const bct_record_reader *rd, hid_t ds, const char *name, int rank,
                       const hsize_t *tail, long long max_rows, bct_error *err)
{
    hid_t sp = H5Dget_space(ds);
    int r = sp < 0 ? -1 : H5Sget_simple_extent_ndims(sp);
    hsize_t d[4] = {0, 0, 0, 0};
    if (r == rank)
        H5Sget_simple_extent_dims(sp, d, NULL);
    if (sp >= 0)
        H5Sclose(sp);
    if (r != rank)
        return bct_error_set(err, "%s: %s has rank %d, a bct record has %d", rd->path, name, r, rank);
    for (int a = 1; a < rank; a++)
        if (d[a] != tail[a - 1])
            return bct_error_set(err, "%s: %s has %llu entries along axis %d, a bct record has %llu",
                                 rd->path, name, (unsigned long long)d[a], a,
                                 (unsigned long long)tail[a - 1]);
    if (max_rows >= 0 && d[0] > (hsize_t)max_rows)
        return bct_error_set(err, "%s: %s declares %llu rows, more than a run can have (%lld)",
                             rd->path, name, (unsigned long long)d[0], max_rows);
    return 0;
}

static int check_outcome_shapes(const bct_record_reader *rd, bct_error *err)
{
    hsize_t stride = BCT_SKIN_STRIDE;
    char name[96];
    for (int i = 0; i < BCT_OUTCOME_N; i++)
        if ((snprintf(name, sizeof name, "/outcome/%s", bct_outcome_names[i]),
             check_shape(rd, rd->out.value[i], name, 1, NULL, MAX_ROWS, err)))
            return -1;
    return check_shape(rd, rd->out.step, "/outcome/step", 1, NULL, MAX_ROWS, err) ||
           check_shape(rd, rd->out.skin.data, "/outcome/skin", 2, &stride, -1, err) ||
           check_shape(rd, rd->out.skin.off, "/outcome/skin_offsets", 1, NULL, MAX_ROWS, err) ||
           check_shape(rd, rd->out.skin.cnt, "/outcome/skin_counts", 1, NULL, MAX_ROWS, err) ? -1 : 0;
}

static int check_shapes(const bct_record_reader *rd, bct_error *err)
{
    const int *n = rd->meta.dims;
    hsize_t three = 3, lattice[3] = {(hsize_t)n[2], (hsize_t)n[1], (hsize_t)n[0]};
    char name[96];
    for (int s = 0; s < RH5_NSERIES; s++) {
        hsize_t cols = (hsize_t)rh5_series_table[s].cols;
        snprintf(name, sizeof name, "/series/%s", rh5_series_table[s].name);
        if (check_shape(rd, rd->series[s], name, cols > 1 ? 2 : 1, &cols, MAX_ROWS, err))
            return -1;
    }
    for (int f = 0; f < BCT_FIELDS; f++)
        if ((snprintf(name, sizeof name, "/fields/%s", bct_record_field_names[f]),
             check_shape(rd, rd->field[f], name, 4, lattice, MAX_ROWS, err)) ||
            check_shape(rd, rd->fstep_ds[f], "a field step index", 1, NULL, MAX_ROWS, err) ||
            check_shape(rd, rd->fmax_ds[f], "a field maximum index", 1, NULL, MAX_ROWS, err))
            return -1;
    if (check_shape(rd, rd->cav.data, "/cavity/ijk", 2, &three, -1, err) ||
        check_shape(rd, rd->cav.off, "/cavity/offsets", 1, NULL, MAX_ROWS, err) ||
        check_shape(rd, rd->cav.cnt, "/cavity/counts", 1, NULL, MAX_ROWS, err) ||
        check_shape(rd, rd->cav_steps, "/cavity/steps", 1, NULL, MAX_ROWS, err))
        return -1;
    return rd->has_outcome ? check_outcome_shapes(rd, err) : 0;
}

static int open_datasets(bct_record_reader *rd, bct_error *err)
{
    for (int s = 0; s < RH5_NSERIES; s++)
        if ((rd->series[s] = rh5_open_ds(rd->file, "series", rh5_series_table[s].name)) < 0)
            return bct_error_set(err, "%s: not a complete bct record: /series/%s is missing",
                                 rd->path, rh5_series_table[s].name);
    for (int f = 0; f < BCT_FIELDS; f++) {
        if (rh5_open_field(rd->file, f, &rd->field[f], &rd->fstep_ds[f], &rd->fmax_ds[f]) < 0)
            return bct_error_set(err, "%s: not a complete bct record: /fields/%s is missing",
                                 rd->path, bct_record_field_names[f]);
        rd->strs[STR_FIELD_UNIT + f] = rh5_read_attr_string(rd->field[f], "unit");
        rd->strs[STR_RAW_UNIT + f] = rh5_read_attr_string(rd->fmax_ds[f], "units");
    }
    if (rh5_open_cavity(rd->file, &rd->cav, &rd->cav_steps) < 0)
        return bct_error_set(err, "%s: not a complete bct record: /cavity is missing", rd->path);
    if ((rd->has_outcome = rh5_open_outcome(rd->file, &rd->out)) < 0)
        return bct_error_set(err, "%s: not a complete bct record: /outcome lacks a dataset "
                             "(step, skin, skin_offsets, skin_counts or one per quantity)", rd->path);
    return check_shapes(rd, err);
}

/* Owned copy of a string attribute; "" when absent (optional attributes). */
static const char *keep_string(bct_record_reader *rd, int slot, const char *name)
{
    rd->strs[slot] = rh5_read_attr_string(rd->file, name);
    return rd->strs[slot];
}

static int read_meta(bct_record_reader *rd, bct_error *err)
{
    bct_record_meta *m = &rd->meta;
    if (rh5_read_attr(rd->file, "format_version", H5T_NATIVE_INT, &rd->version, 1) < 0)
        return bct_error_set(err, "%s: not a bct record (HDF5 file without a format_version "
                             "attribute at /)", rd->path);
    if (rd->version > BCT_RECORD_FORMAT_VERSION)
        return bct_error_set(err, "%s: record format_version %d is newer than this program "
                             "reads (%d); use a newer bct", rd->path, rd->version,
                             BCT_RECORD_FORMAT_VERSION);
    if (rd->version < 1)
        return bct_error_set(err, "%s: invalid record format_version %d", rd->path, rd->version);
    m->run_id = keep_string(rd, 0, "run_id");
    m->config_text = keep_string(rd, 1, "config");
    keep_string(rd, 2, "units");
    for (int r = 0; r < BCT_ROLES; r++) {
        char key[64];
        snprintf(key, sizeof key, "plugin_%s", bct_record_role_names[r]);
        m->plugins[r] = keep_string(rd, 4 + 2 * r, key);
        snprintf(key, sizeof key, "plugin_version_%s", bct_record_role_names[r]);
        m->plugin_versions[r] = keep_string(rd, 5 + 2 * r, key);
    }
    int rc = rh5_read_attr(rd->file, "seed", H5T_NATIVE_UINT64, &m->seed, 1) |
             rh5_read_attr(rd->file, "lattice_dims", H5T_NATIVE_INT, m->dims, 3) |
             rh5_read_attr(rd->file, "site_radius_mm", H5T_NATIVE_DOUBLE, &m->site_radius_mm, 1) |
             rh5_read_attr(rd->file, "origin_mm", H5T_NATIVE_DOUBLE, m->origin_mm, 3) |
             rh5_read_attr(rd->file, "wound_center_mm", H5T_NATIVE_DOUBLE, m->wound_center_mm, 3) |
             rh5_read_attr(rd->file, "wound_radius_mm", H5T_NATIVE_DOUBLE, &m->wound_radius_mm, 1) |
             rh5_read_attr(rd->file, "dt_days", H5T_NATIVE_DOUBLE, &m->dt_days, 1);
    /* Records older than ellipsoidal wounds lack the semi-axes: a sphere. */
    if (rh5_read_attr(rd->file, "wound_semi_axes_mm", H5T_NATIVE_DOUBLE, m->wound_axes_mm, 3))
        memset(m->wound_axes_mm, 0, sizeof m->wound_axes_mm);
    if (rc || !m->run_id || !m->config_text)
        return bct_error_set(err, "%s: not a complete bct record: root attributes (run_id, "
                             "config, seed, lattice) are missing", rd->path);
    if (m->dims[0] < 1 || m->dims[1] < 1 || m->dims[2] < 1 || m->dims[0] > MAX_DIM ||
        m->dims[1] > MAX_DIM || m->dims[2] > MAX_DIM)
        return bct_error_set(err, "%s: bad lattice_dims %d x %d x %d", rd->path,
                             m->dims[0], m->dims[1], m->dims[2]);
    rd->nsites = (size_t)m->dims[0] * (size_t)m->dims[1] * (size_t)m->dims[2];
    return 0;
}

/* Reads a whole 1-D dataset of n rows into a fresh array (caller frees). */
static void *read_column(hid_t ds, hid_t mem, size_t size, size_t n)
{
    void *buf = malloc((n ? n : 1) * size);
    if (buf && rh5_read_rows(ds, mem, 0, n, buf) < 0) {
        free(buf);
        return NULL;
    }
    return buf;
}

static int load_rows(bct_record_reader *rd)
{
    long long n = -1;
    for (int s = 0; s < RH5_NSERIES; s++) {
        long long m = rh5_rows(rd->series[s]);
        if (m < 0)
            return -1;
        if (n < 0 || m < n)
            n = m;
    }
    bct_record_row *rows = calloc((size_t)n + 1, sizeof *rows);
    double *buf = malloc(((size_t)n + 1) * 3 * sizeof *buf);
    int rc = rows && buf ? 0 : -1;
    for (int s = 0; s < RH5_NSERIES && rc == 0; s++) {
        const rh5_series *d = &rh5_series_table[s];
        size_t size = (d->kind == RH5_I32 ? 4 : 8) * (size_t)d->cols;
        rc = rh5_read_rows(rd->series[s], rh5_native(d->kind), 0, (hsize_t)n, buf);
        for (long long r = 0; rc == 0 && r < n; r++)
            memcpy((char *)&rows[r] + d->offset, (char *)buf + (size_t)r * size, size);
    }
    free(buf);
    if (rc < 0) {
        free(rows);
        return -1;
    }
    free(rd->rows);
    rd->rows = rows;
    rd->nrows = (size_t)n;
    return 0;
}

static void ragged_index_free(ragged_index *ix)
{
    free(ix->step);
    free(ix->first);
    free(ix->count);
    memset(ix, 0, sizeof *ix);
}

/* The index of a ragged table with its steps dataset: the shortest of
 * steps/offsets/counts (and limit, when >= 0) wins (kill mid-append). A
 * -1 with err unset is an HDF5 failure. */
static int load_ragged(bct_record_reader *rd, const rh5_ragged *t, hid_t steps, long long limit,
                       size_t max_count, const char *what, ragged_index *ix, bct_error *err)
{
    long long a = rh5_rows(steps), b = rh5_rows(t->off), c = rh5_rows(t->cnt);
    long long rows = rh5_rows(t->data);
    if (a < 0 || b < 0 || c < 0 || rows < 0)
        return -1;
    long long m = a < b ? (a < c ? a : c) : (b < c ? b : c);
    size_t n = (size_t)(limit >= 0 && limit < m ? limit : m);
    ragged_index_free(ix);
    ix->step = read_column(steps, H5T_NATIVE_INT32, 4, n);
    ix->first = read_column(t->off, H5T_NATIVE_INT64, 8, n);
    ix->count = read_column(t->cnt, H5T_NATIVE_INT32, 4, n);
    if (!ix->step || !ix->first || !ix->count)
        return -1;
    /* Entries whose rows did not all reach the file are dropped. */
    while (n > 0 && ix->first[n - 1] + ix->count[n - 1] > rows)
        n--;
    /* A hostile index (negative, overlapping the end, more rows than an
     * entry can have) would make us allocate or read what is not there. */
    for (size_t e = 0; e < n; e++)
        if (ix->first[e] < 0 || ix->count[e] < 0 || ix->first[e] > rows - ix->count[e] ||
            (size_t)ix->count[e] > max_count)
            return bct_error_set(err, "%s: %s entry %zu claims rows %lld + %d of %lld "
                                 "(at most %zu per entry): not a bct record", rd->path, what, e,
                                 (long long)ix->first[e], (int)ix->count[e], rows, max_count);
    ix->n = n;
    return 0;
}

/* The outcome index and every step's values; rows all columns hold. */
static int load_outcome(bct_record_reader *rd, bct_error *err)
{
    long long n = rh5_rows(rd->out.step);
    for (int i = 0; i < BCT_OUTCOME_N && n >= 0; i++) {
        long long m = rh5_rows(rd->out.value[i]);
        n = m < n ? m : n;
    }
    if (n < 0)
        return -1;
    int rc = load_ragged(rd, &rd->out.skin, rd->out.step, n, MAX_SKIN_NODES, "/outcome/skin",
                         &rd->outix, err);
    if (rc < 0)
        return rc;
    size_t k = rd->outix.n;
    double *v = malloc((k + 1) * BCT_OUTCOME_N * sizeof *v), *col = malloc((k + 1) * sizeof *col);
    rc = v && col ? 0 : -1;
    for (int i = 0; rc == 0 && i < BCT_OUTCOME_N; i++) {
        rc = rh5_read_rows(rd->out.value[i], H5T_NATIVE_DOUBLE, 0, k, col);
        for (size_t e = 0; rc == 0 && e < k; e++)
            v[e * BCT_OUTCOME_N + (size_t)i] = col[e];
    }
    free(col);
    if (rc < 0) {
        free(v);
        return -1;
    }
    free(rd->out_values);
    rd->out_values = v;
    return 0;
}

static int load_field_index(bct_record_reader *rd, int f)
{
    long long a = rh5_rows(rd->fstep_ds[f]), b = rh5_rows(rd->fmax_ds[f]);
    long long c = rh5_rows(rd->field[f]);
    if (a < 0 || b < 0 || c < 0)
        return -1;
    size_t n = (size_t)(a < b ? (a < c ? a : c) : (b < c ? b : c));
    free(rd->fstep[f]);
    free(rd->fmax[f]);
    rd->fstep[f] = read_column(rd->fstep_ds[f], H5T_NATIVE_INT32, 4, n);
    rd->fmax[f] = read_column(rd->fmax_ds[f], H5T_NATIVE_DOUBLE, 8, n);
    rd->nf[f] = n;
    return rd->fstep[f] && rd->fmax[f] ? 0 : -1;
}

static int load_all(bct_record_reader *rd, bct_error *err)
{
    if (load_rows(rd) < 0)
        return rh5_fail(err, rd->path, "cannot read /series");
    bct_error why = {0};
    if (load_ragged(rd, &rd->cav, rd->cav_steps, -1, rd->nsites, "/cavity", &rd->cavix, &why) < 0 ||
        (rd->has_outcome && load_outcome(rd, &why) < 0)) {
        if (!why.msg[0])
            return rh5_fail(err, rd->path, "cannot read /cavity or /outcome");
        if (err)
            *err = why;
        return -1;
    }
    for (int f = 0; f < BCT_FIELDS; f++)
        if (load_field_index(rd, f) < 0)
            return rh5_fail(err, rd->path, "cannot read /fields");
    return 0;
}

/* Explains why path cannot be opened before HDF5 gets to say it less clearly. */
static int check_path(const char *path, bct_error *err)
{
    if (access(path, R_OK) != 0)
        return bct_error_set(err, "%s: cannot read the record: %s", path, strerror(errno));
    htri_t h = H5Fis_hdf5(path);
    if (h == 0)
        return bct_error_set(err, "%s: not an HDF5 file (no HDF5 signature), so not a bct record",
                             path);
    return 0;
}

/* The first read of a growing record can meet the writer's flush of a step
 * as a refresh can (io_live in a loaded CI run: "cannot read /series"), so
 * it is tried again the same way (bct_record_reader_refresh). */
static int load_first(bct_record_reader *rd, bct_error *err)
{
    int rc = load_all(rd, err);
    if (rc == 0 || rd->complete)
        return rc;
    return bct_record_reader_refresh(rd, err);
}

bct_record_reader *bct_record_open(const char *path, bct_error *err)
{
    rh5_quiet();
    if (check_path(path, err) < 0)
        return NULL;
    bct_record_reader *rd = calloc(1, sizeof *rd);
    if (!rd || !(rd->path = strdup(path))) {
        free(rd);
        bct_error_set(err, "%s: out of memory", path);
        return NULL;
    }
    if (open_file(rd, err) < 0 || read_meta(rd, err) < 0 || open_datasets(rd, err) < 0 ||
        load_first(rd, err) < 0) {
        bct_record_reader_close(rd);
        return NULL;
    }
    return rd;
}

int bct_record_verify(const char *path, bct_record_verify_fn each, void *ctx, bct_error *err)
{
    rh5_quiet();
    if (check_path(path, err) < 0)
        return -1;
    /* Only the file is opened: a corrupt series would fail bct_record_open
     * before the walk could name it. */
    bct_record_reader rd = {.path = (char *)path};
    if (open_file(&rd, err) < 0)
        return -1;
    int n = bct_h5_verify(rd.file, each, ctx);
    H5Fclose(rd.file);
    return n < 0 ? bct_error_set(err, "%s: the record's datasets cannot be listed", path) : n;
}

static void close_all(hid_t *h, int n)
{
    for (int i = 0; i < n; i++)
        if (h[i] > 0)
            H5Dclose(h[i]);
}

void bct_record_reader_close(bct_record_reader *rd)
{
    if (!rd)
        return;
    close_all(rd->series, RH5_NSERIES);
    close_all(rd->field, BCT_FIELDS);
    close_all(rd->fstep_ds, BCT_FIELDS);
    close_all(rd->fmax_ds, BCT_FIELDS);
    rh5_ragged_close(&rd->cav);
    close_all(&rd->cav_steps, 1);
    rh5_outcome_close(&rd->out);
    if (rd->file > 0)
        H5Fclose(rd->file);
    for (int s = 0; s < NSTR; s++)
        free(rd->strs[s]);
    for (int f = 0; f < BCT_FIELDS; f++) {
        free(rd->fstep[f]);
        free(rd->fmax[f]);
    }
    free(rd->rows);
    ragged_index_free(&rd->cavix);
    ragged_index_free(&rd->outix);
    free(rd->out_values);
    free(rd->path);
    free(rd);
}

static int refresh_once(bct_record_reader *rd, bct_error *err)
{
    if (!rd->complete) {
        hid_t all[RH5_NSERIES + 3 * BCT_FIELDS + 4 + BCT_OUTCOME_N + 4];
        int n = 0;
        for (int s = 0; s < RH5_NSERIES; s++)
            all[n++] = rd->series[s];
        for (int f = 0; f < BCT_FIELDS; f++) {
            all[n++] = rd->field[f];
            all[n++] = rd->fstep_ds[f];
            all[n++] = rd->fmax_ds[f];
        }
        all[n++] = rd->cav.data;
        all[n++] = rd->cav.off;
        all[n++] = rd->cav.cnt;
        all[n++] = rd->cav_steps;
        if (rd->has_outcome) {
            for (int i = 0; i < BCT_OUTCOME_N; i++)
                all[n++] = rd->out.value[i];
            all[n++] = rd->out.step;
            all[n++] = rd->out.skin.data;
            all[n++] = rd->out.skin.off;
            all[n++] = rd->out.skin.cnt;
        }
        for (int i = 0; i < n; i++)
            if (H5Drefresh(all[i]) < 0)
                return rh5_fail(err, rd->path, "cannot refresh the growing record");
    }
    return load_all(rd, err);
}

/* A read that meets the writer's flush of a step can fail its checksums for
 * longer than the SWMR read attempts wait (io_kill saw it in 1 of 25 runs):
 * a growing file is tried again for about 0.1 s before it counts as
 * unreadable. */
int bct_record_reader_refresh(bct_record_reader *rd, bct_error *err)
{
    for (int attempt = 0;; attempt++) {
        int rc = refresh_once(rd, err);
        if (rc == 0 || rd->complete || attempt == 4)
            return rc;
        usleep(20000);
    }
}

const bct_record_meta *bct_record_reader_meta(const bct_record_reader *rd)
{
    return &rd->meta;
}

int bct_record_reader_format_version(const bct_record_reader *rd)
{
    return rd->version;
}

int bct_record_reader_complete(const bct_record_reader *rd)
{
    return rd->complete;
}

const char *bct_record_reader_field_unit(const bct_record_reader *rd, const char *name)
{
    int f = bct_record_field_index(name);
    const char *u = f < 0 ? NULL : rd->strs[STR_FIELD_UNIT + f];
    return u ? u : "";
}

char *bct_record_reader_root_string(const bct_record_reader *rd, const char *name)
{
    return rh5_read_attr_string(rd->file, name);
}

const char *bct_record_reader_field_raw_unit(const bct_record_reader *rd, const char *name)
{
    int f = bct_record_field_index(name);
    const char *u = f < 0 ? NULL : rd->strs[STR_RAW_UNIT + f];
    return u ? u : "";
}

const char *bct_record_reader_units(const bct_record_reader *rd)
{
    return rd->strs[2] ? rd->strs[2] : "";
}

const bct_record_row *bct_record_reader_rows(const bct_record_reader *rd, size_t *n)
{
    *n = rd->nrows;
    return rd->rows;
}

int32_t bct_record_reader_last_step(const bct_record_reader *rd)
{
    return rd->nrows ? rd->rows[rd->nrows - 1].step : -1;
}

double bct_record_reader_step_day(const bct_record_reader *rd, int32_t step)
{
    for (size_t r = rd->nrows; r-- > 0;)
        if (rd->rows[r].step == step)
            return rd->rows[r].t_days;
    return step * rd->meta.dt_days;
}

const int32_t *bct_record_reader_cavity_steps(const bct_record_reader *rd, size_t *n)
{
    *n = rd->cavix.n;
    return rd->cavix.step;
}

const int32_t *bct_record_reader_field_steps(const bct_record_reader *rd, const char *name,
                                             size_t *n)
{
    int f = bct_record_field_index(name);
    *n = f < 0 ? 0 : rd->nf[f];
    return f < 0 ? NULL : rd->fstep[f];
}

/* Last entry of step in list (a step written twice: the later one wins). */
static long find_step(const int32_t *list, size_t n, int32_t step)
{
    for (size_t i = n; i-- > 0;)
        if (list[i] == step)
            return (long)i;
    return -1;
}

static void fill_summary(const bct_record_reader *rd, int32_t step, bct_cavity *c)
{
    memcpy(c->dims, rd->meta.dims, sizeof c->dims);
    c->site_radius_mm = rd->meta.site_radius_mm;
    memcpy(c->origin_mm, rd->meta.origin_mm, sizeof c->origin_mm);
    for (size_t r = rd->nrows; r-- > 0;)
        if (rd->rows[r].step == step) {
            const bct_record_row *w = &rd->rows[r];
            c->volume_mm3 = w->volume_mm3;
            memcpy(c->centroid_mm, w->centroid_mm, sizeof c->centroid_mm);
            memcpy(c->diameters_mm, w->diameters_mm, sizeof c->diameters_mm);
            c->cells = w->cells;
            c->closed = w->closed;
            return;
        }
}

int bct_record_reader_cavity(bct_record_reader *rd, int32_t step, bct_cavity *c,
                             bct_error *err)
{
    memset(c, 0, sizeof *c);
    long e = find_step(rd->cavix.step, rd->cavix.n, step);
    if (e < 0)
        return 0;
    fill_summary(rd, step, c);
    int32_t n = rd->cavix.count[e];
    int32_t *ijk = malloc(((size_t)n + 1) * 3 * sizeof *ijk);
    c->i = malloc(((size_t)n + 1) * sizeof *c->i);
    c->j = malloc(((size_t)n + 1) * sizeof *c->j);
    c->k = malloc(((size_t)n + 1) * sizeof *c->k);
    if (!ijk || !c->i || !c->j || !c->k) {
        free(ijk);
        bct_record_cavity_free(c);
        return bct_error_set(err, "%s: out of memory for a cavity of %d sites", rd->path, (int)n);
    }
    if (rh5_read_rows(rd->cav.data, H5T_NATIVE_INT32, (hsize_t)rd->cavix.first[e], (hsize_t)n, ijk) < 0) {
        free(ijk);
        bct_record_cavity_free(c);
        return rh5_fail(err, rd->path, "cannot read /cavity/ijk");
    }
    for (int32_t s = 0; s < n; s++) {
        c->i[s] = ijk[3 * s];
        c->j[s] = ijk[3 * s + 1];
        c->k[s] = ijk[3 * s + 2];
        if (c->i[s] < 0 || c->j[s] < 0 || c->k[s] < 0 || c->i[s] >= c->dims[0] ||
            c->j[s] >= c->dims[1] || c->k[s] >= c->dims[2]) {
            bct_error_set(err, "%s: cavity of step %d: site %d (%d,%d,%d) outside the %dx%dx%d "
                          "lattice", rd->path, step, (int)s, c->i[s], c->j[s], c->k[s],
                          c->dims[0], c->dims[1], c->dims[2]);
            free(ijk);
            bct_record_cavity_free(c);
            return -1;
        }
    }
    c->n = n;
    free(ijk);
    return 1;
}

void bct_record_cavity_free(bct_cavity *c)
{
    free(c->i);
    free(c->j);
    free(c->k);
    c->i = c->j = c->k = NULL;
    c->n = 0;
}

int bct_record_reader_field(bct_record_reader *rd, const char *name, int32_t step,
                            float **values, double *max_value, bct_error *err)
{
    *values = NULL;
    int f = bct_record_field_index(name);
    if (f < 0)
        return bct_error_set(err, "%s: unknown field '%s' (strain_energy or tgf)", rd->path,
                             name ? name : "(null)");
    long e = find_step(rd->fstep[f], rd->nf[f], step);
    if (e < 0)
        return 0;
    float *v = malloc(rd->nsites * sizeof *v);
    if (!v)
        return bct_error_set(err, "%s: out of memory for a field", rd->path);
    if (rh5_read_rows(rd->field[f], H5T_NATIVE_FLOAT, (hsize_t)e, 1, v) < 0) {
        free(v);
        return rh5_fail(err, rd->path, "cannot read a field");
    }
    if (max_value)
        *max_value = rd->fmax[f][e];
    *values = v;
    return 1;
}

const int32_t *bct_record_reader_outcome_steps(const bct_record_reader *rd, size_t *n)
{
    *n = rd->outix.n;
    return rd->outix.step;
}

int bct_record_reader_outcome(const bct_record_reader *rd, int32_t step,
                              double values[BCT_OUTCOME_N])
{
    long e = find_step(rd->outix.step, rd->outix.n, step);
    if (e < 0)
        return 0;
    memcpy(values, rd->out_values + (size_t)e * BCT_OUTCOME_N, BCT_OUTCOME_N * sizeof *values);
    return 1;
}

int bct_record_reader_outcome_skin(bct_record_reader *rd, int32_t step, float **skin,
                                   int32_t *n, bct_error *err)
{
    *skin = NULL;
    *n = 0;
    long e = find_step(rd->outix.step, rd->outix.n, step);
    if (e < 0)
        return 0;
    int32_t k = rd->outix.count[e];
    float *v = malloc(((size_t)k * BCT_SKIN_STRIDE + 1) * sizeof *v);
    if (!v)
        return bct_error_set(err, "%s: out of memory for %d skin nodes", rd->path, (int)k);
    if (rh5_read_rows(rd->out.skin.data, H5T_NATIVE_FLOAT, (hsize_t)rd->outix.first[e], (hsize_t)k, v) < 0) {
        free(v);
        return rh5_fail(err, rd->path, "cannot read /outcome/skin");
    }
    *skin = v;
    *n = k;
    return 1;
}
