/* checkpoint.c - component checkpoints in HDF5 (see checkpoint.h). Layout:
 *   /state/<blob>   uint8, one dataset per blob the plugin saved
 *   /output/values  float32 (grid) or /output/i, j, k int32 (cavity), with
 *                   the message's scalars as attributes of /output
 *   /output/outcome float64 (BCT_OUTCOME_N) and /output/skin float32
 *                   (n_skin * BCT_SKIN_STRIDE): a grid's healed-breast outcome,
 *                   absent when the grid has none
 *   attributes step and output_step on the root.
 * Integrity: every dataset is chunked with a Fletcher32 checksum per chunk and
 * the file uses the latest format (H5F_LIBVER_LATEST), whose superblock,
 * object headers (with the attributes) and chunk indexes carry checksums
 * too; bct_checkpoint_verify reads everything back before a checkpoint is
 * used. */
#include "checkpoint.h"
#include "h5check.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void ckpt_path(char *buf, size_t n, const char *dir, const char *role, int32_t c, int tmp)
{
    snprintf(buf, n, "%s/%s-%06d.h5%s", dir, role, c, tmp ? ".tmp" : "");
}

static int put_blob(void *ctx, const char *name, const void *data, size_t size)
{
    hid_t f = *(hid_t *)ctx;
    char path[256];
    hsize_t dims = size;
    snprintf(path, sizeof path, "/state/%s", name);
    return bct_h5_write_checked(f, path, H5T_NATIVE_UINT8, 1, &dims, data);
}

static int get_blob(void *ctx, const char *name, void *data, size_t size)
{
    hid_t f = *(hid_t *)ctx;
    char path[256];
    hsize_t dims = 0;
    snprintf(path, sizeof path, "/state/%s", name);
    if (H5Lexists(f, path, H5P_DEFAULT) <= 0 || H5LTget_dataset_info(f, path, &dims, NULL, NULL) < 0 ||
        dims != size)
        return -1;
    return size == 0 || H5LTread_dataset(f, path, H5T_NATIVE_UINT8, data) >= 0 ? 0 : -1;
}

static int write_outcome(hid_t f, const bct_outcome *oc)
{
    hsize_t nv = BCT_OUTCOME_N, ns = oc->n_skin > 0 ? (hsize_t)oc->n_skin * BCT_SKIN_STRIDE : 0;
    float none = 0;
    int rc = bct_h5_write_checked(f, "/output/outcome", H5T_NATIVE_DOUBLE, 1, &nv, oc->values);
    rc |= bct_h5_write_checked(f, "/output/skin", H5T_NATIVE_FLOAT, 1, &ns, ns ? oc->skin : &none);
    return rc < 0 ? -1 : 0;
}

/* The outcome of a kept grid, if the checkpoint has one, into o's own storage. */
static int read_outcome(hid_t f, bct_output_copy *o)
{
    hsize_t nv = 0, ns = 0;
    if (H5Lexists(f, "/output/outcome", H5P_DEFAULT) <= 0)
        return 0;
    if (H5LTget_dataset_info(f, "/output/outcome", &nv, NULL, NULL) < 0 || nv != BCT_OUTCOME_N ||
        H5LTget_dataset_info(f, "/output/skin", &ns, NULL, NULL) < 0 || ns % BCT_SKIN_STRIDE)
        return -1;
    float *skin = malloc(ns * sizeof(float) + 1);
    if (!skin)
        return -1;
    o->outcome.skin = skin; /* owned by o from here (bct_output_copy_clear frees it) */
    o->outcome.n_skin = (int32_t)(ns / BCT_SKIN_STRIDE);
    o->grid.outcome = &o->outcome;
    if (H5LTread_dataset(f, "/output/outcome", H5T_NATIVE_DOUBLE, o->outcome.values) < 0 ||
        (ns && H5LTread_dataset(f, "/output/skin", H5T_NATIVE_FLOAT, skin) < 0))
        return -1;
    return 0;
}

static int write_output(hid_t f, const bct_output_copy *o)
{
    int rc = 0;
    hsize_t n;
    /* The attributes stay in the group's object header, which has a
     * checksum; past 8 HDF5 moves them to a fractal heap whose blocks have
     * none (a flipped bit there changed a value unnoticed). */
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_attr_phase_change(gcpl, 64, 0);
    H5Gclose(H5Gcreate2(f, "/output", H5P_DEFAULT, gcpl, H5P_DEFAULT));
    H5Pclose(gcpl);
    rc |= H5LTset_attribute_int(f, "/", "output_step", &o->step, 1);
    rc |= H5LTset_attribute_int(f, "/output", "is_cavity", &o->is_cavity, 1);
    if (o->step < 0)
        return rc < 0 ? -1 : 0;
    if (o->is_cavity) {
        const bct_cavity *c = &o->cavity;
        n = (hsize_t)c->n;
        rc |= bct_h5_write_checked(f, "/output/i", H5T_NATIVE_INT32, 1, &n, c->i);
        rc |= bct_h5_write_checked(f, "/output/j", H5T_NATIVE_INT32, 1, &n, c->j);
        rc |= bct_h5_write_checked(f, "/output/k", H5T_NATIVE_INT32, 1, &n, c->k);
        rc |= H5LTset_attribute_int(f, "/output", "dims", c->dims, 3);
        rc |= H5LTset_attribute_double(f, "/output", "site_radius_mm", &c->site_radius_mm, 1);
        rc |= H5LTset_attribute_double(f, "/output", "origin_mm", c->origin_mm, 3);
        rc |= H5LTset_attribute_double(f, "/output", "volume_mm3", &c->volume_mm3, 1);
        rc |= H5LTset_attribute_double(f, "/output", "centroid_mm", c->centroid_mm, 3);
        rc |= H5LTset_attribute_double(f, "/output", "diameters_mm", c->diameters_mm, 3);
        rc |= H5LTset_attribute_long_long(f, "/output", "cells", (const long long *)&c->cells, 1);
        rc |= H5LTset_attribute_int(f, "/output", "closed", &c->closed, 1);
    } else {
        const bct_grid *g = &o->grid;
        n = (hsize_t)g->nx * g->ny * g->nz;
        int dims[3] = {g->nx, g->ny, g->nz};
        rc |= bct_h5_write_checked(f, "/output/values", H5T_NATIVE_FLOAT, 1, &n, g->values);
        rc |= H5LTset_attribute_int(f, "/output", "layout", &g->layout, 1);
        rc |= H5LTset_attribute_int(f, "/output", "offset", g->offset, 3);
        rc |= H5LTset_attribute_int(f, "/output", "dims", dims, 3);
        rc |= H5LTset_attribute_double(f, "/output", "origin_mm", g->origin_mm, 3);
        rc |= H5LTset_attribute_double(f, "/output", "spacing_mm", g->spacing_mm, 3);
        rc |= H5LTset_attribute_double(f, "/output", "max_value", &g->max_value, 1);
        rc |= H5LTset_attribute_string(f, "/output", "quantity", g->quantity ? g->quantity : "");
        rc |= H5LTset_attribute_string(f, "/output", "unit", g->unit ? g->unit : "");
        rc |= H5LTset_attribute_string(f, "/output", "unit_raw", g->unit_raw ? g->unit_raw : "");
        if (g->outcome)
            rc |= write_outcome(f, g->outcome);
    }
    return rc < 0 ? -1 : 0;
}

/* The step of a complete checkpoint file name of role ("healing-000010.h5"),
 * -1 for any other name. */
static int32_t step_of(const char *name, const char *role)
{
    size_t rl = strlen(role);
    int s;
    if (strncmp(name, role, rl) != 0 || name[rl] != '-' || strstr(name, ".tmp") ||
        sscanf(name + rl + 1, "%d", &s) != 1)
        return -1;
    return s;
}

/* The newest complete checkpoint step of role below limit, -1 if none. */
static int32_t newest_below(const char *dir, const char *role, int32_t limit)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int32_t best = -1;
    while (d && (e = readdir(d))) {
        int32_t s = step_of(e->d_name, role);
        if (s < limit && s > best)
            best = s;
    }
    if (d)
        closedir(d);
    return best;
}

/* Removes this role's checkpoints older than keep_from or newer than
 * newest: those are from a run that went further before it was resumed from
 * an earlier step, or started again; none of them belongs to this run. */
static void prune(const char *dir, const char *role, int32_t keep_from, int32_t newest)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    while (d && (e = readdir(d))) {
        int32_t s = step_of(e->d_name, role);
        if (s >= 0 && (s < keep_from || s > newest)) {
            char path[2048];
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            unlink(path);
        }
    }
    if (d)
        closedir(d);
}

/* ": <strerror>" of the system call that failed a write (HDF5 leaves its
 * errno: "No space left on device", "File too large"), "" when none did. */
static const char *sys_cause(char *buf, size_t n)
{
    snprintf(buf, n, "%s%s", errno ? ": " : "", errno ? strerror(errno) : "");
    return buf;
}

/* fsync of a file or directory by path: 0 or -1 with errno. */
static int sync_path(const char *path, int flags)
{
    int fd = open(path, O_RDONLY | flags);
    if (fd < 0)
        return -1;
    int rc = fsync(fd);
    int e = errno;
    close(fd);
    errno = e;
    return rc;
}

/* The checkpoint's content into the open file f; 0 or -1 with err set. */
static int write_content(hid_t f, const char *tmp, int32_t c, const bct_plugin *ops, void *self,
                         const bct_output_copy *out, bct_error *err)
{
    char why[128];
    H5Gclose(H5Gcreate2(f, "/state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    if (H5LTset_attribute_int(f, "/", "step", &c, 1) < 0)
        return bct_error_set(err, "%s: cannot write the step attribute%s", tmp, sys_cause(why, sizeof why));
    bct_state_writer w = {.ctx = &f, .put = put_blob};
    if (ops->save && ops->save(self, &w) != 0)
        return bct_error_set(err, "%s: plugin %s could not save its state%s", tmp, ops->name,
                             sys_cause(why, sizeof why));
    if (write_output(f, out) != 0)
        return bct_error_set(err, "%s: cannot write the output of step %d%s", tmp, out->step,
                             sys_cause(why, sizeof why));
    return 0;
}

/* Commit: the file's data reaches the disk before its name does, and the
 * name before the previous checkpoint is pruned. A SIGKILL alone needs
 * neither fsync (the page cache outlives the process, rename is atomic), but
 * after a power loss or kernel crash a renamed, never-synced file can be
 * empty (ext4 and XFS delay allocation), and the previous checkpoint would
 * already be gone. One fsync each of about 1 MB per checkpoint. */
static int commit(const char *dir, const char *tmp, const char *final, bct_error *err)
{
    if (sync_path(tmp, 0) != 0)
        return bct_error_set(err, "%s: fsync failed: %s", tmp, strerror(errno));
    if (rename(tmp, final) != 0)
        return bct_error_set(err, "%s: cannot rename to %s: %s", tmp, final, strerror(errno));
    if (sync_path(dir, O_DIRECTORY) != 0)
        return bct_error_set(err, "%s: fsync of the directory failed: %s", dir, strerror(errno));
    return 0;
}

int bct_checkpoint_write(const char *dir, const char *role, int32_t c, const bct_plugin *ops,
                         void *self, const bct_output_copy *out, bct_error *err)
{
    char why[128];
    errno = 0; /* so that a cause reported below is this write's */
    char tmp[1200], final[1200];
    ckpt_path(tmp, sizeof tmp, dir, role, c, 1);
    ckpt_path(final, sizeof final, dir, role, c, 0);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    /* The latest format: object headers (hence attributes) and chunk indexes
     * carry checksums; with 1.8 as the lower bound chunks were indexed by v1
     * B-trees, which have none (framework.output found flips there). */
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    hid_t f = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    if (f < 0)
        return bct_error_set(err, "%s: cannot create checkpoint%s", tmp, sys_cause(why, sizeof why));
    int rc = write_content(f, tmp, c, ops, self, out, err);
    if (H5Fclose(f) < 0 && !rc)
        rc = bct_error_set(err, "%s: write failed%s", tmp, sys_cause(why, sizeof why));
    if (!rc)
        rc = commit(dir, tmp, final, err);
    if (rc) {
        unlink(tmp);
        return -1;
    }
    /* Keep the previous one too: the newest may be missing on another role. */
    int32_t previous = newest_below(dir, role, c);
    prune(dir, role, previous >= 0 ? previous : c, c);
    return 0;
}

int bct_checkpoint_exists(const char *dir, const char *role, int32_t c)
{
    char path[1200];
    ckpt_path(path, sizeof path, dir, role, c, 0);
    return access(path, R_OK) == 0;
}

/* Opens checkpoint path of step c read-only: the file or -1 with err saying
 * whether it is missing or unreadable (truncated, not HDF5, corrupt header). */
static hid_t open_checked(const char *path, const char *role, int32_t c, bct_error *err)
{
    struct stat st;
    char why[200];
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    if (stat(path, &st) != 0) {
        bct_error_set(err, "%s: no checkpoint of step %d for %s", path, c, role);
        return -1;
    }
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
        bct_error_set(err, "%s: checkpoint of step %d unreadable (%lld bytes; truncated or corrupt?): %s", path,
                      c, (long long)st.st_size, bct_h5_error(why, "not an HDF5 file"));
    return f;
}

/* The first dataset that failed, for the message. */
static void first_bad(const char *name, const char *why, void *ctx)
{
    char *out = ctx;
    if (why && !*out)
        snprintf(out, 300, "/%s: %s", name, why);
}

/* Checks the step attribute and reads every dataset of open checkpoint f. */
static int verify_open(hid_t f, const char *path, int32_t c, bct_error *err)
{
    int32_t step = -1;
    char bad[300] = "";
    if (H5LTget_attribute_int(f, "/", "step", &step) < 0 || step != c)
        return bct_error_set(err, "%s: not a checkpoint of step %d", path, c);
    int n = bct_h5_verify(f, first_bad, bad);
    if (n < 0)
        return bct_error_set(err, "%s: checkpoint of step %d unreadable (its objects cannot be listed)", path, c);
    if (n > 0)
        return bct_error_set(err, "%s: checkpoint of step %d corrupt: %d dataset(s) do not read back, first %s",
                             path, c, n, bad);
    return 0;
}

int bct_checkpoint_verify(const char *dir, const char *role, int32_t c, bct_error *err)
{
    char path[1200];
    ckpt_path(path, sizeof path, dir, role, c, 0);
    hid_t f = open_checked(path, role, c, err);
    if (f < 0)
        return -1;
    int rc = verify_open(f, path, c, err);
    H5Fclose(f);
    return rc;
}

/* Newest intact checkpoint of role: a corrupt newer one is skipped (a
 * restarted component then rolls back further). */
int32_t bct_checkpoint_latest(const char *dir, const char *role)
{
    bct_error err = {0};
    int32_t s = newest_below(dir, role, INT32_MAX);
    while (s >= 0 && bct_checkpoint_verify(dir, role, s, &err) != 0) {
        fprintf(stderr, "bct: skipping %s\n", err.msg);
        s = newest_below(dir, role, s);
    }
    return s;
}

static int read_output(hid_t f, bct_output_copy *o)
{
    hsize_t n = 0;
    int rc = 0;
    memset(o, 0, sizeof *o);
    rc |= H5LTget_attribute_int(f, "/", "output_step", &o->step);
    rc |= H5LTget_attribute_int(f, "/output", "is_cavity", &o->is_cavity);
    if (rc < 0 || o->step < 0)
        return rc < 0 ? -1 : 0;
    if (o->is_cavity) {
        bct_cavity *c = &o->cavity;
        rc |= H5LTget_dataset_info(f, "/output/i", &n, NULL, NULL);
        c->n = (int32_t)n;
        c->i = malloc(n * sizeof(int32_t) + 1);
        c->j = malloc(n * sizeof(int32_t) + 1);
        c->k = malloc(n * sizeof(int32_t) + 1);
        if (n) {
            rc |= H5LTread_dataset(f, "/output/i", H5T_NATIVE_INT32, c->i);
            rc |= H5LTread_dataset(f, "/output/j", H5T_NATIVE_INT32, c->j);
            rc |= H5LTread_dataset(f, "/output/k", H5T_NATIVE_INT32, c->k);
        }
        long long cells = 0;
        rc |= H5LTget_attribute_int(f, "/output", "dims", c->dims);
        rc |= H5LTget_attribute_double(f, "/output", "site_radius_mm", &c->site_radius_mm);
        rc |= H5LTget_attribute_double(f, "/output", "origin_mm", c->origin_mm);
        rc |= H5LTget_attribute_double(f, "/output", "volume_mm3", &c->volume_mm3);
        rc |= H5LTget_attribute_double(f, "/output", "centroid_mm", c->centroid_mm);
        rc |= H5LTget_attribute_double(f, "/output", "diameters_mm", c->diameters_mm);
        rc |= H5LTget_attribute_long_long(f, "/output", "cells", &cells);
        rc |= H5LTget_attribute_int(f, "/output", "closed", &c->closed);
        c->cells = cells;
    } else {
        bct_grid *g = &o->grid;
        int dims[3];
        rc |= H5LTget_dataset_info(f, "/output/values", &n, NULL, NULL);
        g->values = malloc(n * sizeof(float) + 1);
        rc |= H5LTread_dataset(f, "/output/values", H5T_NATIVE_FLOAT, g->values);
        rc |= H5LTget_attribute_int(f, "/output", "layout", &g->layout);
        rc |= H5LTget_attribute_int(f, "/output", "offset", g->offset);
        rc |= H5LTget_attribute_int(f, "/output", "dims", dims);
        rc |= H5LTget_attribute_double(f, "/output", "origin_mm", g->origin_mm);
        rc |= H5LTget_attribute_double(f, "/output", "spacing_mm", g->spacing_mm);
        rc |= H5LTget_attribute_double(f, "/output", "max_value", &g->max_value);
        rc |= H5LTget_attribute_string(f, "/output", "quantity", o->quantity);
        rc |= H5LTget_attribute_string(f, "/output", "unit", o->unit);
        rc |= H5LTget_attribute_string(f, "/output", "unit_raw", o->unit_raw);
        g->nx = dims[0], g->ny = dims[1], g->nz = dims[2];
        g->quantity = o->quantity, g->unit = o->unit, g->unit_raw = o->unit_raw;
        if ((hsize_t)g->nx * g->ny * g->nz != n)
            rc = -1;
        rc |= read_outcome(f, o);
    }
    return rc < 0 ? -1 : 0;
}

int bct_checkpoint_read(const char *dir, const char *role, int32_t c, const bct_plugin *ops,
                        void *self, bct_output_copy *out, bct_error *err)
{
    char path[1200];
    ckpt_path(path, sizeof path, dir, role, c, 0);
    memset(out, 0, sizeof *out);
    out->step = -1;
    hid_t f = open_checked(path, role, c, err);
    if (f < 0)
        return -1;
    bct_state_reader r = {.ctx = &f, .get = get_blob};
    /* Verified before the plugin sees any of it: a flipped value would
     * otherwise be restored silently. */
    int rc = verify_open(f, path, c, err);
    if (!rc && ops->load && ops->load(self, &r) != 0)
        rc = bct_error_set(err, "%s: plugin %s could not restore its state from it", path, ops->name);
    else if (!rc && read_output(f, out) != 0)
        rc = bct_error_set(err, "%s: the kept output is unreadable", path);
    H5Fclose(f);
    if (rc)
        bct_output_copy_clear(out);
    return rc;
}
