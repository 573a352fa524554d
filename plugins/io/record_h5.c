/* record_h5.c - what the record writer (record.c) and reader
 * (record_read.c) share, so that neither depends on the other's file: the
 * field names, and the HDF5 plumbing (error stack to message, attributes,
 * extendible datasets appended row by row, ragged tables and the /outcome
 * datasets). */
#include "record_h5.h"
#include "h5check.h"

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const bct_record_field_names[BCT_FIELDS] = { "strain_energy", "tgf" };

int bct_record_field_index(const char *name)
{
    for (int f = 0; f < BCT_FIELDS; f++)
        if (name && strcmp(name, bct_record_field_names[f]) == 0)
            return f;
    return -1;
}

const rh5_series rh5_series_table[RH5_NSERIES] = {
    { "step",             RH5_I32, 1, offsetof(bct_record_row, step),         "1 (coupled step number, 0 = initial state)", "1" },
    { "t_days",           RH5_F64, 1, offsetof(bct_record_row, t_days),       "d", "day" },
    { "volume_mm3",       RH5_F64, 1, offsetof(bct_record_row, volume_mm3),   "mm^3", "mm3" },
    { "centroid_mm",      RH5_F64, 3, offsetof(bct_record_row, centroid_mm),  "mm (x, y, z; lattice frame)", "mm" },
    { "diameters_mm",     RH5_F64, 3, offsetof(bct_record_row, diameters_mm), "mm (extent along x, y, z through the centroid)", "mm" },
    { "cells",            RH5_I64, 1, offsetof(bct_record_row, cells),        "1 (occupied lattice sites)", "1" },
    { "strain_max",       RH5_F64, 1, offsetof(bct_record_row, strain_max),   "strain energy density before normalisation, unit of the mechanics plugin", NULL },
    { "closed",           RH5_I32, 1, offsetof(bct_record_row, closed),       "1 (1 once the cavity is closed)", "1" },
    { "wall_s_mechanics", RH5_F64, 1, offsetof(bct_record_row, wall_s[0]),    "s (wall time of the mechanics step)", "s" },
    { "wall_s_tgf",       RH5_F64, 1, offsetof(bct_record_row, wall_s[1]),    "s (wall time of the tgf step)", "s" },
    { "wall_s_healing",   RH5_F64, 1, offsetof(bct_record_row, wall_s[2]),    "s (wall time of the healing step)", "s" },
};

/* One factor "m^3" as "m3", negated after a '/': "m-3". */
static size_t put_factor(const char *f, size_t len, int denominator, char *out, size_t n)
{
    const char *caret = memchr(f, '^', len);
    size_t base = caret ? (size_t)(caret - f) : len;
    const char *exp = caret ? caret + 1 : "1";
    size_t elen = caret ? len - base - 1 : 1;
    int w;
    if (denominator)
        w = snprintf(out, n, "%.*s-%.*s", (int)base, f, (int)elen, exp);
    else if (caret)
        w = snprintf(out, n, "%.*s%.*s", (int)base, f, (int)elen, exp);
    else
        w = snprintf(out, n, "%.*s", (int)base, f);
    return w < 0 ? 0 : (size_t)w < n ? (size_t)w : n - 1;
}

void rh5_udunits(const char *unit, char *out, size_t n)
{
    if (!unit || !*unit || !strcmp(unit, "a.u.") || !strncmp(unit, "1 ", 2)) {
        snprintf(out, n, "1");
        return;
    }
    size_t at = 0;
    int denominator = 0;
    out[0] = 0;
    for (const char *p = unit; *p && at + 1 < n;) {
        size_t len = strcspn(p, "/ *");
        if (len > 0) {
            if (at > 0)
                out[at++] = ' ';
            at += put_factor(p, len, denominator, out + at, n - at);
        }
        p += len;
        if (*p == '/')
            denominator = 1;
        if (*p)
            p++;
    }
    out[at < n ? at : n - 1] = 0;
}

int rh5_attr_units(hid_t obj, const char *unit)
{
    char u[128];
    rh5_udunits(unit, u, sizeof u);
    return rh5_attr_string(obj, "units", u);
}

/* SWMR reads retry a bad metadata checksum with a doubling sleep, 100 times
 * by default: a corrupt file took over ten minutes to refuse
 * (bench/fuzz/fuzz_record). 20 attempts wait about 1 ms in total, which
 * covers a read torn by a writer's flush. */
#define SWMR_READ_ATTEMPTS 20

hid_t rh5_open_read(const char *path, int *complete, bct_error *err)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    *complete = f >= 0;
    if (f >= 0)
        return f;
    bct_error first;
    rh5_fail(&first, path, "cannot open the record");
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    H5Pset_metadata_read_attempts(fapl, SWMR_READ_ATTEMPTS);
    f = H5Fopen(path, H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl);
    H5Pclose(fapl);
    H5Eclear2(H5E_DEFAULT);
    if (f < 0 && err)
        *err = first;
    return f;
}

hid_t rh5_native(int kind)
{
    if (kind == RH5_I32)
        return H5T_NATIVE_INT32;
    if (kind == RH5_I64)
        return H5T_NATIVE_INT64;
    return H5T_NATIVE_DOUBLE;
}

void rh5_quiet(void)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

typedef struct stack_text {
    char   buf[600];
    size_t len;
    int    count;
    int    sys_errno;       /* errno of a failed system call HDF5 reported, 0: none */
} stack_text;

/* HDF5's file drivers report a failed read/write/truncate as "..., errno = 28,
 * error message = 'No space left on device', ...": that errno is the cause
 * a user needs (disk full, file too large), and it is buried in a long line. */
static void note_errno(stack_text *t, const char *desc)
{
    const char *e = strstr(desc, "errno = ");
    if (!t->sys_errno && e)
        t->sys_errno = atoi(e + 8);
}

/* Keeps the first few descriptions, innermost first (walk upward), because the
 * innermost one says what really went wrong (errno text, "truncated file"). */
static herr_t collect(unsigned n, const H5E_error2_t *e, void *data)
{
    stack_text *t = data;
    if (e->desc)
        note_errno(t, e->desc);
    if (t->count >= 3 || !e->desc || !e->desc[0])
        return 0;
    int w = snprintf(t->buf + t->len, sizeof t->buf - t->len, "%s%s",
                     t->count ? "; " : "", e->desc);
    if (w > 0 && (size_t)w < sizeof t->buf - t->len) {
        /* HDF5 puts newlines inside some descriptions: keep one line. */
        for (size_t i = t->len; i < t->len + (size_t)w; i++)
            if (t->buf[i] == '\n')
                t->buf[i] = ' ';
        t->len += (size_t)w;
    }
    t->count++;
    return 0;
}

int rh5_fail(bct_error *err, const char *path, const char *what)
{
    stack_text t = { .len = 0, .count = 0, .sys_errno = 0 };
    t.buf[0] = 0;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &t);
    H5Eclear2(H5E_DEFAULT);
    if (t.sys_errno > 0)
        return bct_error_set(err, "%s: %s: %s (HDF5: %s)", path, what, strerror(t.sys_errno), t.buf);
    if (t.count)
        return bct_error_set(err, "%s: %s (HDF5: %s)", path, what, t.buf);
    return bct_error_set(err, "%s: %s", path, what);
}

static int write_attr(hid_t obj, const char *name, hid_t type, hid_t space, const void *v)
{
    hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0)
        return -1;
    herr_t rc = H5Awrite(a, type, v);
    H5Aclose(a);
    return rc < 0 ? -1 : 0;
}

int rh5_attr_string(hid_t obj, const char *name, const char *value)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(value) + 1);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    hid_t s = H5Screate(H5S_SCALAR);
    int rc = write_attr(obj, name, t, s, value);
    H5Sclose(s);
    H5Tclose(t);
    return rc;
}

static int attr_array(hid_t obj, const char *name, hid_t type, const void *v, hsize_t n)
{
    hid_t s = H5Screate_simple(1, &n, NULL);
    int rc = write_attr(obj, name, type, s, v);
    H5Sclose(s);
    return rc;
}

int rh5_attr_doubles(hid_t obj, const char *name, const double *v, hsize_t n)
{
    return attr_array(obj, name, H5T_NATIVE_DOUBLE, v, n);
}

int rh5_attr_ints(hid_t obj, const char *name, const int *v, hsize_t n)
{
    return attr_array(obj, name, H5T_NATIVE_INT, v, n);
}

int rh5_attr_u64(hid_t obj, const char *name, uint64_t v)
{
    hid_t s = H5Screate(H5S_SCALAR);
    int rc = write_attr(obj, name, H5T_NATIVE_UINT64, s, &v);
    H5Sclose(s);
    return rc;
}

char *rh5_read_attr_string(hid_t obj, const char *name)
{
    if (H5Aexists(obj, name) <= 0)
        return NULL;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    char *out = NULL;
    /* The size is what the file declares; a label longer than 64 KiB is not
     * one bct wrote, so a hostile file cannot make us allocate gigabytes. */
    size_t n = H5Tget_size(t);
    if (H5Tget_class(t) == H5T_STRING && !H5Tis_variable_str(t) && n > 0 && n <= 65536) {
        out = calloc(n + 1, 1);
        if (out && H5Aread(a, t, out) < 0) {
            free(out);
            out = NULL;
        }
    }
    H5Tclose(t);
    H5Aclose(a);
    return out;
}

int rh5_read_attr(hid_t obj, const char *name, hid_t mem, void *out, hsize_t n)
{
    if (H5Aexists(obj, name) <= 0)
        return -1;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    hid_t s = H5Aget_space(a);
    hssize_t have = H5Sget_simple_extent_npoints(s);
    int rc = -1;
    if (have == (hssize_t)n && H5Aread(a, mem, out) >= 0)
        rc = 0;
    H5Sclose(s);
    H5Aclose(a);
    return rc;
}

hid_t rh5_create_ext(hid_t loc, const char *name, hid_t type, int ntail,
                     const hsize_t *tail, hsize_t chunk_rows, int deflate)
{
    hsize_t dims[4] = { 0 }, maxd[4] = { H5S_UNLIMITED }, chunk[4] = { chunk_rows };
    size_t row = H5Tget_size(type);
    for (int d = 0; d < ntail; d++) {
        dims[d + 1] = maxd[d + 1] = chunk[d + 1] = tail[d];
        row *= tail[d];
    }
    /* An unfiltered chunk is rewritten in place by every append, so it must
     * fit one file-space page with its 4-byte checksum: a SIGKILL tears a
     * write at a page boundary, and a chunk half new, half old fails its
     * Fletcher32 and loses the finished rows in it (io_kill_points:
     * /series/centroid_mm, 256 rows x 24 bytes). A deflated chunk changes
     * size as it fills, so HDF5 moves it instead of overwriting it. */
    if (deflate <= 0 && row && chunk_rows * row + 4 > RH5_PAGE)
        chunk[0] = (RH5_PAGE - 4) / row ? (RH5_PAGE - 4) / row : 1;
    hid_t s = H5Screate_simple(1 + ntail, dims, maxd);
    hid_t p = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(p, 1 + ntail, chunk);
    if (deflate > 0) {
        H5Pset_shuffle(p);
        H5Pset_deflate(p, (unsigned)deflate);
    }
    /* Last in the pipeline, so it covers the bytes as stored: a flipped bit
     * fails the read (bct info --verify) instead of shifting a value. */
    bct_h5_checksum(p);
    hid_t ds = H5Dcreate2(loc, name, type, s, H5P_DEFAULT, p, H5P_DEFAULT);
    H5Pclose(p);
    H5Sclose(s);
    return ds;
}

/* Selects rows [at, at+nrows) of ds's file space; returns the space or -1. */
static hid_t select_rows(hid_t ds, hsize_t at, hsize_t nrows, hid_t *mspace)
{
    hid_t fs = H5Dget_space(ds);
    if (fs < 0)
        return -1;
    int rank = H5Sget_simple_extent_ndims(fs);
    hsize_t dims[4], start[4] = { at }, count[4] = { nrows };
    H5Sget_simple_extent_dims(fs, dims, NULL);
    for (int d = 1; d < rank; d++)
        count[d] = dims[d];
    if (H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) < 0) {
        H5Sclose(fs);
        return -1;
    }
    *mspace = H5Screate_simple(rank, count, NULL);
    return fs;
}

/* Writes (write = 1) or reads rows [at, at+nrows) of ds. */
static int rows_io(hid_t ds, hid_t mem, hsize_t at, hsize_t nrows, void *buf, int write)
{
    if (nrows == 0)
        return 0;
    hid_t ms, fs = select_rows(ds, at, nrows, &ms);
    if (fs < 0)
        return -1;
    herr_t rc = write ? H5Dwrite(ds, mem, ms, fs, H5P_DEFAULT, buf)
                      : H5Dread(ds, mem, ms, fs, H5P_DEFAULT, buf);
    H5Sclose(ms);
    H5Sclose(fs);
    return rc < 0 ? -1 : 0;
}

int rh5_set_rows(hid_t ds, hsize_t nrows)
{
    hid_t fs = H5Dget_space(ds);
    if (fs < 0)
        return -1;
    hsize_t dims[4];
    H5Sget_simple_extent_dims(fs, dims, NULL);
    H5Sclose(fs);
    dims[0] = nrows;
    return H5Dset_extent(ds, dims) < 0 ? -1 : 0;
}

int rh5_append(hid_t ds, hid_t mem, hsize_t at, hsize_t nrows, const void *buf)
{
    if (rh5_set_rows(ds, at + nrows) < 0)
        return -1;
    return rows_io(ds, mem, at, nrows, (void *)buf, 1);
}

int rh5_read_rows(hid_t ds, hid_t mem, hsize_t from, hsize_t nrows, void *buf)
{
    return rows_io(ds, mem, from, nrows, buf, 0);
}

long long rh5_rows(hid_t ds)
{
    hid_t fs = H5Dget_space(ds);
    if (fs < 0)
        return -1;
    hsize_t dims[4];
    int rank = H5Sget_simple_extent_dims(fs, dims, NULL);
    H5Sclose(fs);
    return rank < 1 ? -1 : (long long)dims[0];
}

hid_t rh5_open_ds(hid_t file, const char *group, const char *name)
{
    char path[128];
    snprintf(path, sizeof path, "/%s/%s", group, name);
    if (H5Lexists(file, path, H5P_DEFAULT) <= 0)
        return -1;
    return H5Dopen2(file, path, H5P_DEFAULT);
}

int rh5_open_field(hid_t file, int f, hid_t *values, hid_t *steps, hid_t *maxes)
{
    char name[64];
    *values = rh5_open_ds(file, "fields", bct_record_field_names[f]);
    snprintf(name, sizeof name, "%s_step", bct_record_field_names[f]);
    *steps = rh5_open_ds(file, "fields", name);
    snprintf(name, sizeof name, "%s_max", bct_record_field_names[f]);
    *maxes = rh5_open_ds(file, "fields", name);
    return *values < 0 || *steps < 0 || *maxes < 0 ? -1 : 0;
}

int rh5_open_cavity(hid_t file, rh5_ragged *ijk, hid_t *steps)
{
    ijk->data = rh5_open_ds(file, "cavity", "ijk");
    ijk->off = rh5_open_ds(file, "cavity", "offsets");
    ijk->cnt = rh5_open_ds(file, "cavity", "counts");
    *steps = rh5_open_ds(file, "cavity", "steps");
    return ijk->data < 0 || ijk->off < 0 || ijk->cnt < 0 || *steps < 0 ? -1 : 0;
}

int rh5_ragged_create(rh5_ragged *t, hid_t loc, const char *name, hid_t type, hsize_t cols,
                      hsize_t chunk_rows, const char *off_name, const char *cnt_name)
{
    t->data = rh5_create_ext(loc, name, type, 1, &cols, chunk_rows, 4);
    t->off = rh5_create_ext(loc, off_name, H5T_NATIVE_INT64, 0, NULL, 256, 0);
    t->cnt = rh5_create_ext(loc, cnt_name, H5T_NATIVE_INT32, 0, NULL, 256, 0);
    if (t->data < 0 || t->off < 0 || t->cnt < 0)
        return -1;
    return rh5_attr_string(t->off, "unit", "first row of each entry") |
           rh5_attr_string(t->cnt, "unit", "rows of each entry");
}

int rh5_ragged_append(const rh5_ragged *t, hid_t mem, hsize_t entry, hsize_t first,
                      int32_t nrows, const void *buf)
{
    int64_t off = (int64_t)first;
    if (rh5_append(t->data, mem, first, (hsize_t)nrows, buf) < 0 ||
        rh5_append(t->off, H5T_NATIVE_INT64, entry, 1, &off) < 0 ||
        rh5_append(t->cnt, H5T_NATIVE_INT32, entry, 1, &nrows) < 0)
        return -1;
    return 0;
}

long long rh5_ragged_end(const rh5_ragged *t, hsize_t n)
{
    if (n == 0)
        return 0;
    int64_t off;
    int32_t cnt;
    if (rh5_read_rows(t->off, H5T_NATIVE_INT64, n - 1, 1, &off) < 0 ||
        rh5_read_rows(t->cnt, H5T_NATIVE_INT32, n - 1, 1, &cnt) < 0)
        return -1;
    return (long long)off + cnt;
}

int rh5_ragged_truncate(const rh5_ragged *t, hsize_t n, hsize_t rows)
{
    return rh5_set_rows(t->data, rows) | rh5_set_rows(t->off, n) | rh5_set_rows(t->cnt, n);
}

static void close_ds(hid_t *ds)
{
    if (*ds > 0)
        H5Dclose(*ds);
    *ds = 0;
}

void rh5_ragged_close(rh5_ragged *t)
{
    close_ds(&t->data);
    close_ds(&t->off);
    close_ds(&t->cnt);
}

int rh5_open_outcome(hid_t file, rh5_outcome *o)
{
    memset(o, 0, sizeof *o);
    if (H5Lexists(file, "/outcome", H5P_DEFAULT) <= 0)
        return 0;
    int rc = (o->step = rh5_open_ds(file, "outcome", "step")) < 0;
    for (int i = 0; i < BCT_OUTCOME_N; i++)
        rc |= (o->value[i] = rh5_open_ds(file, "outcome", bct_outcome_names[i])) < 0;
    o->skin.data = rh5_open_ds(file, "outcome", "skin");
    o->skin.off = rh5_open_ds(file, "outcome", "skin_offsets");
    o->skin.cnt = rh5_open_ds(file, "outcome", "skin_counts");
    rc |= o->skin.data < 0 || o->skin.off < 0 || o->skin.cnt < 0;
    return rc ? -1 : 1;
}

void rh5_outcome_close(rh5_outcome *o)
{
    close_ds(&o->step);
    for (int i = 0; i < BCT_OUTCOME_N; i++)
        close_ds(&o->value[i]);
    rh5_ragged_close(&o->skin);
}
