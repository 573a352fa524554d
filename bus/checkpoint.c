/* checkpoint.c - component checkpoints in HDF5 (see checkpoint.h). Layout:
 *   /state/<blob>   uint8, one dataset per blob the plugin saved
 *   /output/values  float32 (grid) or /output/i, j, k int32 (cavity), with
 *                   the message's scalars as attributes of /output
 *   /output/outcome float64 (BCT_OUTCOME_N) and /output/skin float32
 *                   (n_skin * BCT_SKIN_STRIDE): a grid's healed-breast outcome,
 *                   absent when the grid has none
 *   attributes step and output_step on the root. */
#include "checkpoint.h"

#include <dirent.h>
#include <errno.h>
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
    return H5LTmake_dataset(f, path, 1, &dims, H5T_NATIVE_UINT8, size ? data : "") < 0 ? -1 : 0;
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
    int rc = H5LTmake_dataset(f, "/output/outcome", 1, &nv, H5T_NATIVE_DOUBLE, oc->values);
    rc |= H5LTmake_dataset(f, "/output/skin", 1, &ns, H5T_NATIVE_FLOAT, ns ? oc->skin : &none);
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
    H5Gclose(H5Gcreate2(f, "/output", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    rc |= H5LTset_attribute_int(f, "/", "output_step", &o->step, 1);
    rc |= H5LTset_attribute_int(f, "/output", "is_cavity", &o->is_cavity, 1);
    if (o->step < 0)
        return rc < 0 ? -1 : 0;
    if (o->is_cavity) {
        const bct_cavity *c = &o->cavity;
        n = (hsize_t)c->n;
        rc |= H5LTmake_dataset(f, "/output/i", 1, &n, H5T_NATIVE_INT32, c->i);
        rc |= H5LTmake_dataset(f, "/output/j", 1, &n, H5T_NATIVE_INT32, c->j);
        rc |= H5LTmake_dataset(f, "/output/k", 1, &n, H5T_NATIVE_INT32, c->k);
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
        rc |= H5LTmake_dataset(f, "/output/values", 1, &n, H5T_NATIVE_FLOAT, g->values);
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

/* Removes this role's checkpoints older than keep_from. */
static void prune(const char *dir, const char *role, int32_t keep_from)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    while (d && (e = readdir(d))) {
        int32_t s = step_of(e->d_name, role);
        if (s >= 0 && s < keep_from) {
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

int bct_checkpoint_write(const char *dir, const char *role, int32_t c, const bct_plugin *ops,
                         void *self, const bct_output_copy *out, bct_error *err)
{
    char why[128];
    errno = 0; /* so that a cause reported below is this write's */
    char tmp[1200], final[1200];
    ckpt_path(tmp, sizeof tmp, dir, role, c, 1);
    ckpt_path(final, sizeof final, dir, role, c, 0);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0)
        return bct_error_set(err, "%s: cannot create checkpoint%s", tmp, sys_cause(why, sizeof why));
    H5Gclose(H5Gcreate2(f, "/state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    int rc = H5LTset_attribute_int(f, "/", "step", &c, 1) < 0 ? -1 : 0;
    bct_state_writer w = {.ctx = &f, .put = put_blob};
    if (!rc && ops->save && ops->save(self, &w) != 0)
        rc = bct_error_set(err, "%s: plugin %s could not save its state%s", tmp, ops->name,
                           sys_cause(why, sizeof why));
    else if (!rc && write_output(f, out) != 0)
        rc = bct_error_set(err, "%s: cannot write the output of step %d%s", tmp, out->step,
                           sys_cause(why, sizeof why));
    if (H5Fclose(f) < 0 && !rc)
        rc = bct_error_set(err, "%s: write failed%s", tmp, sys_cause(why, sizeof why));
    if (!rc && rename(tmp, final) != 0)
        rc = bct_error_set(err, "%s: cannot rename to %s: %s", tmp, final, strerror(errno));
    if (rc) {
        unlink(tmp);
        return -1;
    }
    /* Keep the previous one too: the newest may be missing on another role. */
    int32_t previous = newest_below(dir, role, c);
    if (previous >= 0)
        prune(dir, role, previous);
    return 0;
}

int bct_checkpoint_exists(const char *dir, const char *role, int32_t c)
{
    char path[1200];
    ckpt_path(path, sizeof path, dir, role, c, 0);
    return access(path, R_OK) == 0;
}

int32_t bct_checkpoint_latest(const char *dir, const char *role)
{
    return newest_below(dir, role, INT32_MAX);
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
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    memset(out, 0, sizeof *out);
    out->step = -1;
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
        return bct_error_set(err, "%s: no checkpoint of step %d for %s", path, c, role);
    int32_t step = -1;
    int rc = 0;
    bct_state_reader r = {.ctx = &f, .get = get_blob};
    if (H5LTget_attribute_int(f, "/", "step", &step) < 0 || step != c)
        rc = bct_error_set(err, "%s: not a checkpoint of step %d", path, c);
    else if (ops->load && ops->load(self, &r) != 0)
        rc = bct_error_set(err, "%s: plugin %s could not restore its state from it", path, ops->name);
    else if (read_output(f, out) != 0)
        rc = bct_error_set(err, "%s: the kept output is unreadable", path);
    H5Fclose(f);
    if (rc)
        bct_output_copy_clear(out);
    return rc;
}
