/* record_snapshot.c - bct_record_snapshot (record.h): a closed copy of a
 * record as it stands, read in SWMR mode while its writer may still append,
 * for the tools that cannot read a live record: HDF5 1.10.8's h5dump, h5ls
 * and h5diff open no file "already open for write" and have no SWMR read
 * mode, whatever HDF5_USE_FILE_LOCKING says. */
#include "record.h"
#include "record_h5.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Copies one attribute of the source root to the destination root. */
static herr_t copy_attr(hid_t loc, const char *name, const H5A_info_t *info, void *data)
{
    hid_t dst = *(hid_t *)data, a = H5Aopen(loc, name, H5P_DEFAULT);
    hid_t t = a < 0 ? -1 : H5Aget_type(a), sp = a < 0 ? -1 : H5Aget_space(a);
    hssize_t n = sp < 0 ? -1 : H5Sget_simple_extent_npoints(sp);
    size_t size = t < 0 ? 0 : H5Tget_size(t);
    void *buf = n < 0 || !size ? NULL : malloc((size_t)n * size + 1);
    int rc = buf && H5Aread(a, t, buf) >= 0 ? 0 : -1;
    hid_t b = rc < 0 ? -1 : H5Acreate2(dst, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    rc = b < 0 || H5Awrite(b, t, buf) < 0 ? -1 : 0;
    if (b >= 0)
        H5Aclose(b);
    free(buf);
    if (sp >= 0)
        H5Sclose(sp);
    if (t >= 0)
        H5Tclose(t);
    if (a >= 0)
        H5Aclose(a);
    return rc < 0 ? -1 : 0;
}

/* Copies one object under the root (a group with all it holds). */
static herr_t copy_link(hid_t loc, const char *name, const H5L_info_t *info, void *data)
{
    return H5Ocopy(loc, name, *(hid_t *)data, name, H5P_DEFAULT, H5P_DEFAULT) < 0 ? -1 : 0;
}

int bct_record_snapshot(const char *src, const char *dst, int force, bct_error *err)
{
    rh5_quiet();
    if (bct_record_check_path(dst, force, err) < 0)
        return -1;
    int complete;
    hid_t in = rh5_open_read(src, &complete, err);
    if (in < 0)
        return -1;
    if (force && unlink(dst) != 0 && errno != ENOENT) {
        H5Fclose(in);
        return bct_error_set(err, "%s: cannot replace it: %s", dst, strerror(errno));
    }
    hid_t out = H5Fcreate(dst, H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
    int rc = out < 0 ? rh5_fail(err, dst, "cannot create the snapshot") : 0;
    if (rc == 0 && H5Aiterate2(in, H5_INDEX_NAME, H5_ITER_INC, NULL, copy_attr, &out) < 0)
        rc = rh5_fail(err, dst, "cannot copy the root attributes");
    if (rc == 0 && H5Literate(in, H5_INDEX_NAME, H5_ITER_INC, NULL, copy_link, &out) < 0)
        rc = rh5_fail(err, src, "cannot copy the record's groups");
    if (out >= 0 && H5Fclose(out) < 0 && rc == 0)
        rc = rh5_fail(err, dst, "cannot close the snapshot");
    H5Fclose(in);
    if (rc < 0 && out >= 0)
        unlink(dst);
    return rc;
}
