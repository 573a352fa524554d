/* h5check.c - checksummed datasets and their verification (see h5check.h). */
#include "h5check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Elements per chunk of a checked 1-D dataset: 256 Ki (1 MiB of floats), so
 * a flipped bit costs one chunk, not the whole dataset. */
#define CHECKED_CHUNK ((hsize_t)1 << 18)

int bct_h5_checksum(hid_t dcpl)
{
    return H5Pset_fletcher32(dcpl) < 0 ? -1 : 0;
}

int bct_h5_write_checked(hid_t loc, const char *path, hid_t type, int rank, const hsize_t *dims,
                         const void *data)
{
    hsize_t chunk[H5S_MAX_RANK], row = 1, n = 1;
    for (int d = 0; d < rank; d++) {
        chunk[d] = dims[d];
        n *= dims[d];
        row *= d ? dims[d] : 1;
    }
    if (rank > 0 && row && chunk[0] > CHECKED_CHUNK / row)
        chunk[0] = CHECKED_CHUNK / row ? CHECKED_CHUNK / row : 1;
    hid_t s = H5Screate_simple(rank, dims, NULL), p = H5Pcreate(H5P_DATASET_CREATE);
    int rc = s < 0 || p < 0 ? -1 : 0;
    if (!rc && n > 0)
        rc = H5Pset_chunk(p, rank, chunk) < 0 || bct_h5_checksum(p) ? -1 : 0;
    hid_t ds = rc ? -1 : H5Dcreate2(loc, path, type, s, H5P_DEFAULT, p, H5P_DEFAULT);
    if (ds < 0 || (n > 0 && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0))
        rc = -1;
    /* Every HDF5 call clears the error stack: keep the failure's (its errno
     * says "disk full") across the closes for the caller's message. */
    hid_t stack = rc < 0 ? H5Eget_current_stack() : -1;
    if (ds >= 0)
        H5Dclose(ds);
    if (p >= 0)
        H5Pclose(p);
    if (s >= 0)
        H5Sclose(s);
    if (stack >= 0)
        H5Eset_current_stack(stack);
    return rc;
}

typedef struct walk {
    bct_h5_verify_fn each;
    void *ctx;
    int bad;
} walk;

static herr_t innermost(unsigned n, const H5E_error2_t *e, void *out)
{
    if (n == 0 && e->desc)
        snprintf(out, 200, "%s", e->desc);
    return 0;
}

const char *bct_h5_error(char *buf, const char *fallback)
{
    snprintf(buf, 200, "%s", fallback);
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, buf);
    return buf;
}

/* Reads rows [at, at+rows) of ds (type and file space fs) into buf; on
 * failure HDF5's message goes to why before any other call clears it. */
static herr_t read_rows(hid_t ds, hid_t type, hid_t fs, int rank, const hsize_t *dims, hsize_t at,
                        hsize_t rows, void *buf, char *why)
{
    hsize_t start[H5S_MAX_RANK] = {at}, count[H5S_MAX_RANK] = {rows};
    for (int d = 1; d < rank; d++)
        count[d] = dims[d];
    hid_t ms = H5Screate_simple(rank, count, NULL);
    herr_t rc = ms < 0 ? -1 : H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
    if (rc >= 0)
        rc = H5Dread(ds, type, ms, fs, H5P_DEFAULT, buf);
    if (rc < 0)
        bct_h5_error(why, "read failed");
    else if (H5Tdetect_class(type, H5T_VLEN) > 0 || H5Tis_variable_str(type) > 0)
        H5Dvlen_reclaim(type, ms, H5P_DEFAULT, buf); /* HDF5 allocated the strings */
    if (ms >= 0)
        H5Sclose(ms);
    return rc;
}

/* Reads dataset ds whole, as raw bytes of its own type, in slabs of rows
 * of at most SLAB bytes (a record's fields can exceed memory); NULL when it
 * read back, else why not (written into why). */
#define SLAB ((size_t)64 << 20)
static const char *read_whole(hid_t ds, char *why)
{
    hid_t type = H5Dget_type(ds), fs = H5Dget_space(ds);
    hsize_t dims[H5S_MAX_RANK] = {1};
    int rank = fs < 0 ? -1 : H5Sget_simple_extent_dims(fs, dims, NULL);
    size_t row = type < 0 ? 0 : H5Tget_size(type);
    for (int d = 1; d < rank; d++)
        row *= dims[d];
    hsize_t per = row && row < SLAB ? SLAB / row : 1, total = rank > 0 ? dims[0] : 1;
    void *buf = rank < 0 || !row ? NULL : malloc((total < per ? total : per) * row + 1);
    const char *res = buf ? NULL : "cannot read its type or shape";
    for (hsize_t at = 0; buf && !res && at < total && rank > 0; at += per) {
        hsize_t n = total - at < per ? total - at : per;
        if (read_rows(ds, type, fs, rank, dims, at, n, buf, why) < 0)
            res = why;
    }
    if (buf && !res && rank == 0) {
        if (H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
            res = bct_h5_error(why, "read failed");
        else if (H5Tdetect_class(type, H5T_VLEN) > 0 || H5Tis_variable_str(type) > 0)
            H5Dvlen_reclaim(type, fs, H5P_DEFAULT, buf);
    }
    free(buf);
    if (type >= 0)
        H5Tclose(type);
    if (fs >= 0)
        H5Sclose(fs);
    return res;
}

/* Reads attribute name of loc; on failure says why in why. */
static herr_t read_attr(hid_t loc, const char *name, const H5A_info_t *info, void *why)
{
    (void)info;
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    hid_t type = a < 0 ? -1 : H5Aget_type(a), space = a < 0 ? -1 : H5Aget_space(a);
    hssize_t n = space < 0 ? -1 : H5Sget_simple_extent_npoints(space);
    size_t size = type < 0 ? 0 : H5Tget_size(type);
    void *buf = n < 0 || !size ? NULL : malloc((size_t)n * size + 1);
    herr_t rc = buf && H5Aread(a, type, buf) >= 0 ? 0 : -1;
    if (rc < 0)
        snprintf(why, 200, "attribute %s: %s", name, bct_h5_error((char[200]){0}, "unreadable"));
    else if (H5Tdetect_class(type, H5T_VLEN) > 0 || H5Tis_variable_str(type) > 0)
        H5Dvlen_reclaim(type, space, H5P_DEFAULT, buf); /* HDF5 allocated the strings: a leak per read */
    free(buf);
    if (space >= 0)
        H5Sclose(space);
    if (type >= 0)
        H5Tclose(type);
    if (a >= 0)
        H5Aclose(a);
    return rc < 0 ? 1 : 0; /* 1 stops the iteration at the first bad one */
}

/* Every attribute of obj read back; NULL or why not. */
static const char *read_attrs(hid_t obj, char *why)
{
    hsize_t at = 0;
    herr_t rc = H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &at, read_attr, why);
    if (rc < 0)
        bct_h5_error(why, "attributes cannot be listed");
    return rc != 0 ? why : NULL;
}

static herr_t visit(hid_t loc, const char *name, const H5O_info_t *info, void *data)
{
    walk *w = data;
    char why[200] = "";
    if (info->type != H5O_TYPE_DATASET && info->type != H5O_TYPE_GROUP)
        return 0;
    hid_t obj = H5Oopen(loc, name, H5P_DEFAULT);
    const char *res = obj < 0 ? bct_h5_error(why, "cannot open") : read_attrs(obj, why);
    if (!res && info->type == H5O_TYPE_DATASET)
        res = read_whole(obj, why);
    if (obj >= 0)
        H5Oclose(obj);
    /* Groups are reported only when bad: the per-dataset list stays short. */
    if (info->type == H5O_TYPE_DATASET || res) {
        w->bad += res != NULL;
        if (w->each)
            w->each(name, res, w->ctx);
    }
    return 0;
}

int bct_h5_verify(hid_t file, bct_h5_verify_fn each, void *ctx)
{
    walk w = {.each = each, .ctx = ctx};
    if (H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, visit, &w, H5O_INFO_BASIC) < 0)
        return -1;
    return w.bad;
}
