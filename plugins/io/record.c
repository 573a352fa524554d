/* record.c - writes the run record (layout in record.h): creates every
 * dataset up front, starts SWMR writing, then appends cavities, fields and
 * one row of series per step, flushing after each step. */
#include "bct_version.h"
#include "digest.h"
#include "record.h"
#include "record_h5.h"
#include "record_xdmf.h"
#include "h5check.h"
#include "hcp.h"

#include <errno.h>
#include <hdf5_hl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char *const bct_record_role_names[BCT_ROLES] = { "mechanics", "tgf", "healing", "spare" };

/* A growing list of int32 steps (and, for rows, their times) kept in memory
 * for the XDMF sidecar, which is rewritten whole. */
typedef struct steplist {
    int32_t *step;
    double  *t;
    size_t   n, cap;
} steplist;

struct bct_record {
    char   *path;
    bct_xdmf *xdmf;                 /* the XDMF 3 sidecar (record_xdmf.h) */
    hid_t   file;
    hid_t   series[RH5_NSERIES];
    hid_t   field[BCT_FIELDS], field_step[BCT_FIELDS], field_max[BCT_FIELDS];
    rh5_ragged cav;                 /* /cavity/ijk, offsets, counts */
    hid_t   cav_steps;
    rh5_outcome out;                /* /outcome */
    hsize_t nrows, ncav, ncav_sites, nout, nskin;
    int     dims[3];
    size_t  nsites;
    float  *expand;                 /* one whole-lattice field, reused */
    steplist fsteps[BCT_FIELDS], rows;
    double  dt_days;
    int     unflushed;              /* cavity or field appended since the last flush */
    uint64_t last_digest[BCT_FIELDS]; /* of the last stored field, to skip repeats */
    int     have_last[BCT_FIELDS];
};

static const char *UNITS =
    "t_days: d; volume_mm3: mm^3; centroid_mm, diameters_mm, site_radius_mm, origin_mm, "
    "wound_center_mm, wound_radius_mm: mm; cells: occupied lattice sites; strain_max: strain "
    "energy density before normalisation (unit of the mechanics plugin); wall_s_*: s of wall "
    "time per step and role; dt_days: d; fields: see each dataset's unit attribute; "
    "cavity/ijk: HCP lattice indices (i, j, k) of eq. 3.1; outcome: see each dataset's unit "
    "attribute";

static int steplist_push(steplist *l, int32_t step, double t)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 64;
        int32_t *s = realloc(l->step, cap * sizeof *s);
        if (!s)
            return -1;
        l->step = s;
        double *tt = realloc(l->t, cap * sizeof *tt);
        if (!tt)
            return -1;
        l->t = tt;
        l->cap = cap;
    }
    l->step[l->n] = step;
    l->t[l->n] = t;
    l->n++;
    return 0;
}

static void steplist_free(steplist *l)
{
    free(l->step);
    free(l->t);
}

void bct_record_meta_from_domain(bct_record_meta *m, const bct_domain *d)
{
    m->run_id = d->run_id;
    m->seed = d->seed;
    m->dims[0] = d->nx;
    m->dims[1] = d->ny;
    m->dims[2] = d->nz;
    m->site_radius_mm = d->site_radius_mm;
    memcpy(m->origin_mm, d->origin_mm, sizeof m->origin_mm);
    memcpy(m->wound_center_mm, d->wound_center_mm, sizeof m->wound_center_mm);
    m->wound_radius_mm = d->wound_radius_mm;
    memcpy(m->wound_axes_mm, d->wound_axes_mm, sizeof m->wound_axes_mm);
    m->dt_days = d->dt_days;
}

static int check_meta(const char *path, const bct_record_meta *m, bct_error *err)
{
    if (!m || !m->run_id || !m->config_text)
        return bct_error_set(err, "%s: record meta needs run_id and config_text", path);
    for (int d = 0; d < 3; d++)
        if (m->dims[d] < 1)
            return bct_error_set(err, "%s: lattice dimension %d is %d (must be >= 1)",
                                 path, d, m->dims[d]);
    if (!(m->site_radius_mm > 0))
        return bct_error_set(err, "%s: site_radius_mm %g must be > 0", path, m->site_radius_mm);
    return 0;
}

static int write_root_attrs(hid_t f, const bct_record_meta *m)
{
    int fv = BCT_RECORD_FORMAT_VERSION, rc = 0;
    rc |= rh5_attr_string(f, "run_id", m->run_id);
    rc |= rh5_attr_string(f, "config", m->config_text);
    rc |= rh5_attr_u64(f, "seed", m->seed);
    rc |= rh5_attr_ints(f, "format_version", &fv, 1);
    rc |= rh5_attr_string(f, "creator", "bct record library (plugins/io/record.c)");
    rc |= rh5_attr_string(f, "bct_version", BCT_VERSION); /* the build that wrote it */
    rc |= rh5_attr_string(f, "bct_commit", BCT_GIT_COMMIT);
    for (int r = 0; r < BCT_ROLES; r++) {
        char key[64];
        if (!m->plugins[r])
            continue;
        snprintf(key, sizeof key, "plugin_%s", bct_record_role_names[r]);
        rc |= rh5_attr_string(f, key, m->plugins[r]);
        snprintf(key, sizeof key, "plugin_version_%s", bct_record_role_names[r]);
        rc |= rh5_attr_string(f, key, m->plugin_versions[r] ? m->plugin_versions[r] : "");
    }
    rc |= rh5_attr_ints(f, "lattice_dims", m->dims, 3);
    rc |= rh5_attr_doubles(f, "site_radius_mm", &m->site_radius_mm, 1);
    rc |= rh5_attr_doubles(f, "origin_mm", m->origin_mm, 3);
    rc |= rh5_attr_doubles(f, "wound_center_mm", m->wound_center_mm, 3);
    rc |= rh5_attr_doubles(f, "wound_radius_mm", &m->wound_radius_mm, 1);
    rc |= rh5_attr_doubles(f, "wound_semi_axes_mm", m->wound_axes_mm, 3);
    rc |= rh5_attr_doubles(f, "dt_days", &m->dt_days, 1);
    rc |= rh5_attr_string(f, "units", UNITS);
    return rc ? -1 : 0;
}

/* Both unit attributes: `unit` (free text, format 1) and CF `units`. */
static int attr_unit(hid_t obj, const char *text, const char *units)
{
    return rh5_attr_string(obj, "unit", text) < 0 || rh5_attr_units(obj, units) < 0 ? -1 : 0;
}

static int create_series(bct_record *r, const bct_record_meta *m)
{
    hid_t g = H5Gcreate2(r->file, "series", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (g < 0)
        return -1;
    for (int s = 0; s < RH5_NSERIES; s++) {
        const rh5_series *d = &rh5_series_table[s];
        hsize_t tail = (hsize_t)d->cols;
        const char *units = d->units ? d->units : m->field_raw_units[BCT_FIELD_STRAIN_ENERGY];
        r->series[s] = rh5_create_ext(g, d->name, rh5_native(d->kind), d->cols > 1 ? 1 : 0,
                                      &tail, 256, 0);
        if (r->series[s] < 0 || attr_unit(r->series[s], d->unit, units) < 0) {
            H5Gclose(g);
            return -1;
        }
    }
    H5Gclose(g);
    return 0;
}

static int create_fields(bct_record *r, const bct_record_meta *m)
{
    hid_t g = H5Gcreate2(r->file, "fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (g < 0)
        return -1;
    hsize_t tail[3] = { (hsize_t)m->dims[2], (hsize_t)m->dims[1], (hsize_t)m->dims[0] };
    int rc = 0;
    for (int f = 0; f < BCT_FIELDS && rc == 0; f++) {
        char name[64];
        const char *unit = m->field_units[f] ? m->field_units[f] : "1 (normalised to [0, 1])";
        /* Not deflated: the TGF field compressed 1.31:1 for 2.5 s of zlib in a
         * 20 s default run (plugins/io/README.md). */
        r->field[f] = rh5_create_ext(g, bct_record_field_names[f], H5T_NATIVE_FLOAT, 3, tail, 1, 0);
        snprintf(name, sizeof name, "%s_step", bct_record_field_names[f]);
        r->field_step[f] = rh5_create_ext(g, name, H5T_NATIVE_INT32, 0, NULL, 256, 0);
        snprintf(name, sizeof name, "%s_max", bct_record_field_names[f]);
        r->field_max[f] = rh5_create_ext(g, name, H5T_NATIVE_DOUBLE, 0, NULL, 256, 0);
        if (r->field[f] < 0 || r->field_step[f] < 0 || r->field_max[f] < 0)
            rc = -1;
        else
            rc = attr_unit(r->field[f], unit, unit) |
                 attr_unit(r->field_max[f], "value before normalisation, unit of the producing plugin",
                           m->field_raw_units[f]) |
                 rh5_attr_units(r->field_step[f], "1");
    }
    H5Gclose(g);
    return rc;
}

static int create_cavity(bct_record *r)
{
    hid_t g = H5Gcreate2(r->file, "cavity", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (g < 0)
        return -1;
    int rc = rh5_ragged_create(&r->cav, g, "ijk", H5T_NATIVE_INT32, 3, 4096, "offsets", "counts");
    r->cav_steps = rh5_create_ext(g, "steps", H5T_NATIVE_INT32, 0, NULL, 256, 0);
    if (rc == 0 && r->cav_steps >= 0)
        rc = attr_unit(r->cav.data, "HCP lattice indices i, j, k (eq. 3.1)", "1") |
             rh5_attr_units(r->cav.off, "1") | rh5_attr_units(r->cav.cnt, "1") |
             rh5_attr_units(r->cav_steps, "1");
    H5Gclose(g);
    return rc || r->cav_steps < 0 ? -1 : 0;
}

static const char *SKIN_UNIT =
    "per skin node: pre-op x y z (mm), healed x y z (mm), signed distance healed - pre-op "
    "(mm, + outward, - inward = dent), node area (mm^2); the nodes of step s are rows "
    "skin_offsets[e] .. + skin_counts[e] of the entry e with step[e] = s";

/* /outcome: the healed-breast outcome of every mechanics step that made one.
 * Created with the file (or when resuming a record from before it), since
 * SWMR writing cannot create datasets. */
static int create_outcome(bct_record *r)
{
    hid_t g = H5Gcreate2(r->file, "outcome", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (g < 0)
        return -1;
    rh5_outcome *o = &r->out;
    int rc = (o->step = rh5_create_ext(g, "step", H5T_NATIVE_INT32, 0, NULL, 256, 0)) < 0 ||
             rh5_attr_units(o->step, "1") < 0;
    for (int i = 0; i < BCT_OUTCOME_N && !rc; i++) {
        o->value[i] = rh5_create_ext(g, bct_outcome_names[i], H5T_NATIVE_DOUBLE, 0, NULL, 256, 0);
        rc = o->value[i] < 0 || attr_unit(o->value[i], bct_outcome_units[i], bct_outcome_units[i]) < 0;
    }
    /* The skin's columns are lengths but for the node area (mm2, see unit). */
    if (!rc)
        rc = rh5_ragged_create(&o->skin, g, "skin", H5T_NATIVE_FLOAT, BCT_SKIN_STRIDE, 1024,
                               "skin_offsets", "skin_counts") ||
             attr_unit(o->skin.data, SKIN_UNIT, "mm") || rh5_attr_units(o->skin.off, "1") ||
             rh5_attr_units(o->skin.cnt, "1");
    H5Gclose(g);
    return rc ? -1 : 0;
}

/* /lattice/i, j, k: the site indices along x, y, z (0 .. n-1), the
 * dimension scales of the fields' lattice axes. */
static int write_axes(hid_t g, const int dims[3])
{
    static const char *const axis[3] = { "i", "j", "k" };
    int max = dims[0] > dims[1] ? dims[0] : dims[1];
    max = max > dims[2] ? max : dims[2];
    int32_t *v = malloc((size_t)(max > 0 ? max : 1) * sizeof *v);
    int rc = v ? 0 : -1;
    for (int a = 0; a < 3 && rc == 0; a++) {
        for (int n = 0; n < dims[a]; n++)
            v[n] = n;
        hsize_t len = (hsize_t)dims[a];
        rc = bct_h5_write_checked(g, axis[a], H5T_NATIVE_INT32, 1, &len, v);
        hid_t ds = rc < 0 ? -1 : H5Dopen2(g, axis[a], H5P_DEFAULT);
        rc = ds < 0 || attr_unit(ds, "1 (lattice site index)", "1") < 0 ? -1 : 0;
        if (ds >= 0)
            H5Dclose(ds);
    }
    free(v);
    return rc;
}

/* Makes scale the dimension scale `name` of dimension dim of each dataset. */
static int attach(hid_t scale, const char *name, const hid_t *ds, int n, unsigned dim)
{
    if (H5DSis_scale(scale) <= 0 && H5DSset_scale(scale, name) < 0)
        return -1;
    for (int i = 0; i < n; i++)
        if (ds[i] != scale && H5DSattach_scale(ds[i], scale, dim) < 0)
            return -1;
    return 0;
}

/* HDF5 dimension scales (H5DS): /series/step and t_days on the rows of
 * every other series; <f>_step on the rows of /fields/<f> and <f>_max, /lattice/k, j, i
 * on its z, y, x axes; /cavity/steps and /outcome/step on their entries.
 * Before SWMR starts: attaching writes attributes. */
static int attach_scales(bct_record *r)
{
    /* step and t_days are both scales of the other series (HDF5 attaches no
     * scale to a scale). */
    int rc = attach(r->series[0], "step", r->series + 2, RH5_NSERIES - 2, 0) |
             attach(r->series[1], "t_days", r->series + 2, RH5_NSERIES - 2, 0);
    static const char *const name[3] = { "i", "j", "k" };
    hid_t g = H5Gopen2(r->file, "lattice", H5P_DEFAULT), axes[3];
    for (int a = 0; a < 3; a++)
        axes[a] = g < 0 ? -1 : H5Dopen2(g, name[a], H5P_DEFAULT);
    if (g >= 0)
        H5Gclose(g);
    for (int f = 0; f < BCT_FIELDS; f++) {
        hid_t rows[2] = { r->field[f], r->field_max[f] };
        rc |= attach(r->field_step[f], "step", rows, 2, 0);
        for (int a = 0; a < 3; a++)
            rc |= axes[a] < 0 ? -1 : attach(axes[a], name[a], &r->field[f], 1, (unsigned)(3 - a));
    }
    for (int a = 0; a < 3; a++)
        if (axes[a] >= 0)
            H5Dclose(axes[a]);
    hid_t cav[2] = { r->cav.off, r->cav.cnt };
    rc |= attach(r->cav_steps, "step", cav, 2, 0);
    hid_t out[BCT_OUTCOME_N + 2];
    memcpy(out, r->out.value, sizeof r->out.value);
    out[BCT_OUTCOME_N] = r->out.skin.off, out[BCT_OUTCOME_N + 1] = r->out.skin.cnt;
    rc |= attach(r->out.step, "step", out, BCT_OUTCOME_N + 2, 0);
    return rc ? -1 : 0;
}

/* /lattice/xyz: site positions of eq. 3.1, so XDMF readers need no formula. */
static int write_lattice(bct_record *r, const bct_record_meta *m)
{
    bct_hcp h;
    if (bct_hcp_init(&h, m->dims[0], m->dims[1], m->dims[2], m->site_radius_mm, m->origin_mm) < 0)
        return -1;
    float *xyz = malloc(h.n * 3 * sizeof *xyz);
    if (!xyz)
        return -1;
    for (size_t s = 0; s < h.n; s++) {
        int i, j, k;
        double x[3];
        bct_hcp_ijk(&h, s, &i, &j, &k);
        bct_hcp_position(&h, i, j, k, x);
        for (int d = 0; d < 3; d++)
            xyz[3 * s + d] = (float)x[d];
    }
    hid_t g = H5Gcreate2(r->file, "lattice", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t dims[2] = { h.n, 3 };
    int rc = g < 0 ? -1 : bct_h5_write_checked(g, "xyz", H5T_NATIVE_FLOAT, 2, dims, xyz);
    hid_t ds = rc < 0 ? -1 : H5Dopen2(g, "xyz", H5P_DEFAULT);
    rc = ds < 0 ? -1 : attr_unit(ds, "mm (site positions, lattice index order i fastest)", "mm");
    if (rc == 0)
        rc = write_axes(g, m->dims);
    /* Every HDF5 call clears the error stack: keep the failure's (its errno
     * says "disk full") across the closes for the caller's rh5_fail. */
    hid_t stack = rc < 0 ? H5Eget_current_stack() : -1;
    free(xyz);
    if (ds >= 0)
        H5Dclose(ds);
    if (g >= 0)
        H5Gclose(g);
    if (stack >= 0)
        H5Eset_current_stack(stack);
    return rc < 0 ? -1 : 0;
}

static void close_handles(bct_record *r)
{
    hid_t *all[] = { r->series, r->field, r->field_step, r->field_max };
    int counts[] = { RH5_NSERIES, BCT_FIELDS, BCT_FIELDS, BCT_FIELDS };
    for (int a = 0; a < 4; a++)
        for (int i = 0; i < counts[a]; i++)
            if (all[a][i] > 0)
                H5Dclose(all[a][i]);
    memset(r->series, 0, sizeof r->series);
    memset(r->field, 0, sizeof r->field);
    memset(r->field_step, 0, sizeof r->field_step);
    memset(r->field_max, 0, sizeof r->field_max);
    rh5_ragged_close(&r->cav);
    if (r->cav_steps > 0)
        H5Dclose(r->cav_steps);
    r->cav_steps = 0;
    rh5_outcome_close(&r->out);
}

static void record_free(bct_record *r)
{
    close_handles(r);
    if (r->file > 0)
        H5Fclose(r->file);
    for (int f = 0; f < BCT_FIELDS; f++)
        steplist_free(&r->fsteps[f]);
    steplist_free(&r->rows);
    free(r->expand);
    free(r->path);
    bct_xdmf_destroy(r->xdmf);
    free(r);
}

/* File space in pages of 4 KiB ("paged aggregation"): a metadata block
 * smaller than a page never crosses a page boundary. Linux stops a write()
 * that SIGKILL interrupts at a page boundary, so a block across one could be
 * left half new, half old after a kill: that failed a dataset's checksum and
 * lost the whole record (io_kill in CI; tests/io/kill_points.sh tears every
 * write). Within one page the kernel copies it whole or not at all. */
static hid_t paged_fcpl(void)
{
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    H5Pset_file_space_strategy(fcpl, H5F_FSPACE_STRATEGY_PAGE, 0, 1);
    H5Pset_file_space_page_size(fcpl, RH5_PAGE);
    return fcpl;
}

/* Everything up to SWMR start; -1 with err set. */
static int record_build(bct_record *r, const bct_record_meta *m, int force, bct_error *err)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS), fcpl = paged_fcpl();
    H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    /* Always a new file (O_EXCL): --force unlinks the old one first, so a
     * symlink planted at path is replaced, never followed and truncated. */
    if (force && unlink(r->path) != 0 && errno != ENOENT) {
        H5Pclose(fapl);
        H5Pclose(fcpl);
        return bct_error_set(err, "%s: cannot replace it: %s", r->path, strerror(errno));
    }
    r->file = H5Fcreate(r->path, H5F_ACC_EXCL, fcpl, fapl);
    /* Quote the error stack before H5Pclose clears it. */
    int rc = r->file < 0 ? rh5_fail(err, r->path, "cannot create the record file") : 0;
    H5Pclose(fapl);
    H5Pclose(fcpl);
    if (rc < 0)
        return -1;
    if (write_root_attrs(r->file, m) < 0)
        return rh5_fail(err, r->path, "cannot write the root attributes");
    if (create_series(r, m) < 0 || create_fields(r, m) < 0 || create_cavity(r) < 0 ||
        create_outcome(r) < 0)
        return rh5_fail(err, r->path, "cannot create the record datasets");
    if (write_lattice(r, m) < 0)
        return rh5_fail(err, r->path, "cannot write /lattice/xyz");
    if (attach_scales(r) < 0)
        return rh5_fail(err, r->path, "cannot attach the dimension scales");
    if (H5Fstart_swmr_write(r->file) < 0)
        return rh5_fail(err, r->path, "cannot start SWMR writing");
    r->xdmf = bct_xdmf_create(r->path, r->dims, err);
    return r->xdmf ? 0 : -1;
}

/* A writer for path with nothing open yet; NULL (err set) when out of memory.
 * Caller owns the result (record_free). */
static bct_record *record_alloc(const char *path, const int dims[3], double dt_days,
                                bct_error *err)
{
    bct_record *r = calloc(1, sizeof *r);
    if (!r) {
        bct_error_set(err, "%s: out of memory", path);
        return NULL;
    }
    memcpy(r->dims, dims, sizeof r->dims);
    r->nsites = (size_t)dims[0] * (size_t)dims[1] * (size_t)dims[2];
    r->dt_days = dt_days;
    r->path = strdup(path);
    r->expand = malloc(r->nsites * sizeof *r->expand);
    if (!r->path || !r->expand) {
        bct_error_set(err, "%s: out of memory", path);
        record_free(r);
        return NULL;
    }
    return r;
}

int bct_record_check_path(const char *path, int force, bct_error *err)
{
    if (!force && access(path, F_OK) == 0)
        return bct_error_set(err, "%s: file exists; refusing to overwrite it without --force", path);
    return 0;
}

bct_record *bct_record_create(const char *path, const bct_record_meta *m, int force,
                              bct_error *err)
{
    rh5_quiet();
    if (check_meta(path, m, err) < 0)
        return NULL;
    if (bct_record_check_path(path, force, err) < 0)
        return NULL;
    bct_record *r = record_alloc(path, m->dims, m->dt_days, err);
    if (r && record_build(r, m, force, err) < 0) {
        /* A record cut short at creation (disk full) does not open: remove
         * it if this call created it (EXCL: nobody else's file). The XDMF
         * sidecar is written last, by rename, so none of ours is left. */
        int created = r->file > 0;
        record_free(r);
        if (created)
            unlink(path);
        return NULL;
    }
    return r;
}

/* ---- reopening a record to resume its run ------------------------------ */

/* Entries of an index, written in step order, whose step is <= cut. */
static size_t prefix_through(const int32_t *steps, size_t n, int32_t cut)
{
    size_t k = 0;
    while (k < n && steps[k] <= cut)
        k++;
    return k;
}

/* Copies the kept part of the reader's view (for a killed file: the shortest
 * series, whole cavity entries only) into r's step lists and counters. A step
 * without a row was unfinished, so cavities and fields are cut at the last
 * kept row, not at keep_through. */
static int plan_keep(bct_record *r, bct_record_reader *rd, int32_t keep_through)
{
    size_t n, nrows = 0;
    const bct_record_row *rows = bct_record_reader_rows(rd, &n);
    while (nrows < n && rows[nrows].step <= keep_through)
        nrows++;
    for (size_t i = 0; i < nrows; i++)
        if (steplist_push(&r->rows, rows[i].step, rows[i].t_days) < 0)
            return -1;
    r->nrows = nrows;
    int32_t cut = nrows ? rows[nrows - 1].step : 0;
    const int32_t *cs = bct_record_reader_cavity_steps(rd, &n);
    r->ncav = nrows ? prefix_through(cs, n, cut) : 0;
    const int32_t *os = bct_record_reader_outcome_steps(rd, &n);
    r->nout = nrows ? prefix_through(os, n, cut) : 0;
    for (int f = 0; f < BCT_FIELDS; f++) {
        const int32_t *fs = bct_record_reader_field_steps(rd, bct_record_field_names[f], &n);
        size_t keep = nrows ? prefix_through(fs, n, cut) : 0;
        for (size_t i = 0; i < keep; i++)
            if (steplist_push(&r->fsteps[f], fs[i], 0) < 0)
                return -1;
    }
    return 0;
}

/* Opens for writing. A killed writer leaves the superblock marked "open for
 * (SWMR) writing", which makes H5Fopen refuse the file; HDF5 1.10 has no public
 * call to reset that. h5clear -s sets the library's own file-access property
 * "clear_status_flags" (registered in every fapl), which we set the same way. */
static int open_rdwr(bct_record *r, bct_error *err)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    hbool_t clear = 1;
    if (H5Pexist(fapl, "clear_status_flags") > 0)
        H5Pset(fapl, "clear_status_flags", &clear);
    r->file = H5Fopen(r->path, H5F_ACC_RDWR, fapl);
    /* Before H5Pclose, which would clear the HDF5 error stack we quote. */
    int rc = r->file < 0 ? rh5_fail(err, r->path, "cannot open the record for writing") : 0;
    H5Pclose(fapl);
    return rc;
}

static int open_handles(bct_record *r)
{
    for (int s = 0; s < RH5_NSERIES; s++)
        if ((r->series[s] = rh5_open_ds(r->file, "series", rh5_series_table[s].name)) < 0)
            return -1;
    for (int f = 0; f < BCT_FIELDS; f++)
        if (rh5_open_field(r->file, f, &r->field[f], &r->field_step[f], &r->field_max[f]) < 0)
            return -1;
    if (rh5_open_cavity(r->file, &r->cav, &r->cav_steps) < 0)
        return -1;
    /* A record from before /outcome gets the group now, while it still can. */
    int has = rh5_open_outcome(r->file, &r->out);
    return has < 0 ? -1 : has == 0 ? create_outcome(r) : 0;
}

/* Rows of the kept cavity and skin entries: where the last kept one ends. */
static int kept_ragged_rows(bct_record *r)
{
    long long cav = rh5_ragged_end(&r->cav, r->ncav), skin = rh5_ragged_end(&r->out.skin, r->nout);
    if (cav < 0 || skin < 0)
        return -1;
    r->ncav_sites = (hsize_t)cav;
    r->nskin = (hsize_t)skin;
    return 0;
}

/* Shrinks every extendible dataset to what plan_keep kept. Also evens out
 * the lengths a kill between two appends left unequal. */
static int truncate_datasets(bct_record *r)
{
    int rc = 0;
    for (int s = 0; s < RH5_NSERIES; s++)
        rc |= rh5_set_rows(r->series[s], r->nrows);
    for (int f = 0; f < BCT_FIELDS; f++) {
        hsize_t n = r->fsteps[f].n;
        rc |= rh5_set_rows(r->field[f], n) | rh5_set_rows(r->field_step[f], n) |
              rh5_set_rows(r->field_max[f], n);
    }
    rc |= rh5_ragged_truncate(&r->cav, r->ncav, r->ncav_sites) | rh5_set_rows(r->cav_steps, r->ncav);
    rc |= rh5_ragged_truncate(&r->out.skin, r->nout, r->nskin) | rh5_set_rows(r->out.step, r->nout);
    for (int i = 0; i < BCT_OUTCOME_N; i++)
        rc |= rh5_set_rows(r->out.value[i], r->nout);
    return rc;
}

static int reopen_build(bct_record *r, bct_error *err)
{
    if (open_rdwr(r, err) < 0)
        return -1;
    /* A killed writer may have written past the end-of-allocation address
     * its superblock holds; new space must not start inside that. */
    if (H5Fincrement_filesize(r->file, 0) < 0)
        return rh5_fail(err, r->path, "cannot set the end of allocated space");
    if (open_handles(r) < 0)
        return rh5_fail(err, r->path, "cannot open the record datasets");
    if (kept_ragged_rows(r) < 0 || truncate_datasets(r) < 0)
        return rh5_fail(err, r->path, "cannot truncate the record");
    if (H5Fstart_swmr_write(r->file) < 0)
        return rh5_fail(err, r->path, "cannot start SWMR writing");
    return 0;
}

/* A fresh XDMF sidecar holding the kept rows: each one's cavity (read back
 * through rd) and the fields stored up to it. */
static int xdmf_replay(bct_record *r, bct_record_reader *rd, bct_error *err)
{
    if (!(r->xdmf = bct_xdmf_create(r->path, r->dims, err)))
        return -1;
    size_t k[BCT_FIELDS] = { 0 };
    for (size_t i = 0; i < r->rows.n; i++) {
        int32_t s = r->rows.step[i];
        bct_cavity c;
        int found = bct_record_reader_cavity(rd, s, &c, err);
        if (found < 0)
            return -1;
        if (found)
            bct_xdmf_cavity(r->xdmf, s, &c);
        if (found)
            bct_record_cavity_free(&c);
        for (int f = 0; f < BCT_FIELDS; f++)
            for (; k[f] < r->fsteps[f].n && r->fsteps[f].step[k[f]] <= s; k[f]++)
                if (bct_xdmf_field(r->xdmf, f, r->fsteps[f].step[k[f]], k[f], err) < 0)
                    return -1;
        if (bct_xdmf_step(r->xdmf, s, r->rows.t[i], err) < 0)
            return -1;
    }
    return 0;
}

bct_record *bct_record_reopen(const char *path, int32_t keep_through, bct_error *err)
{
    /* The reader does every check (missing, foreign, newer, truncated) and
     * gives the consistent view of a killed file; it is closed before the
     * file is opened again for writing. */
    bct_record_reader *rd = bct_record_open(path, err);
    if (!rd)
        return NULL;
    const bct_record_meta *m = bct_record_reader_meta(rd);
    bct_record *r = record_alloc(path, m->dims, m->dt_days, err);
    if (r && plan_keep(r, rd, keep_through) < 0) {
        bct_error_set(err, "%s: out of memory", path);
        record_free(r);
        r = NULL;
    }
    if (r && xdmf_replay(r, rd, err) < 0) {
        record_free(r);
        r = NULL;
    }
    bct_record_reader_close(rd);
    if (r && reopen_build(r, err) < 0) {
        record_free(r);
        return NULL;
    }
    return r;
}

int32_t bct_record_last_step(const bct_record *r)
{
    return r->rows.n ? r->rows.step[r->rows.n - 1] : -1;
}

const char *bct_record_xdmf_path(const bct_record *r)
{
    return bct_xdmf_path(r->xdmf);
}

static int check_cavity(const bct_record *r, const bct_cavity *c, bct_error *err)
{
    if (c->n < 0 || (c->n > 0 && (!c->i || !c->j || !c->k)))
        return bct_error_set(err, "%s: cavity with n = %d and missing index arrays",
                             r->path, (int)c->n);
    for (int32_t s = 0; s < c->n; s++)
        if (c->i[s] < 0 || c->i[s] >= r->dims[0] || c->j[s] < 0 || c->j[s] >= r->dims[1] ||
            c->k[s] < 0 || c->k[s] >= r->dims[2])
            return bct_error_set(err, "%s: cavity site %d (%d, %d, %d) lies outside the "
                                 "%d x %d x %d lattice", r->path, (int)s, (int)c->i[s],
                                 (int)c->j[s], (int)c->k[s], r->dims[0], r->dims[1], r->dims[2]);
    return 0;
}

int bct_record_cavity(bct_record *r, int32_t step, const bct_cavity *c, bct_error *err)
{
    if (check_cavity(r, c, err) < 0)
        return -1;
    int32_t *ijk = malloc(((size_t)c->n + 1) * 3 * sizeof *ijk);
    if (!ijk)
        return bct_error_set(err, "%s: out of memory for a cavity of %d sites", r->path, (int)c->n);
    for (int32_t s = 0; s < c->n; s++) {
        ijk[3 * s] = c->i[s];
        ijk[3 * s + 1] = c->j[s];
        ijk[3 * s + 2] = c->k[s];
    }
    /* ijk first, the index last: a reader that sees the step sees its sites. */
    int rc = rh5_ragged_append(&r->cav, H5T_NATIVE_INT32, r->ncav, r->ncav_sites, c->n, ijk);
    free(ijk);
    if (rc == 0)
        rc = rh5_append(r->cav_steps, H5T_NATIVE_INT32, r->ncav, 1, &step);
    if (rc < 0)
        return rh5_fail(err, r->path, "cannot append the cavity");
    r->ncav_sites += (hsize_t)c->n;
    r->ncav++;
    r->unflushed = 1;
    bct_xdmf_cavity(r->xdmf, step, c);
    return 0;
}

int bct_record_outcome(bct_record *r, int32_t step, const bct_outcome *o, bct_error *err)
{
    if (o->n_skin < 0 || (o->n_skin > 0 && !o->skin))
        return bct_error_set(err, "%s: outcome of step %d with n_skin = %d and no skin array",
                             r->path, (int)step, (int)o->n_skin);
    rh5_outcome *d = &r->out;
    /* Skin and values first, the step last: a reader that sees the step sees the rest. */
    int rc = rh5_ragged_append(&d->skin, H5T_NATIVE_FLOAT, r->nout, r->nskin, o->n_skin, o->skin);
    for (int i = 0; i < BCT_OUTCOME_N && rc == 0; i++)
        rc = rh5_append(d->value[i], H5T_NATIVE_DOUBLE, r->nout, 1, &o->values[i]);
    if (rc == 0)
        rc = rh5_append(d->step, H5T_NATIVE_INT32, r->nout, 1, &step);
    if (rc < 0)
        return rh5_fail(err, r->path, "cannot append the outcome");
    r->nskin += (hsize_t)o->n_skin;
    r->nout++;
    r->unflushed = 1;
    return 0;
}

/* Copies the grid's sub-box into the whole-lattice buffer (0 outside it). */
static int expand_grid(bct_record *r, const bct_grid *g, bct_error *err)
{
    const int n[3] = { g->nx, g->ny, g->nz };
    for (int d = 0; d < 3; d++)
        if (g->offset[d] < 0 || n[d] < 0 || n[d] > r->dims[d] - g->offset[d])
            return bct_error_set(err, "%s: field box offset %d size %d on axis %d exceeds the "
                                 "lattice (%d sites)", r->path, g->offset[d], n[d], d, r->dims[d]);
    memset(r->expand, 0, r->nsites * sizeof *r->expand);
    for (int k = 0; k < g->nz; k++)
        for (int j = 0; j < g->ny; j++) {
            size_t dst = (size_t)g->offset[0] +
                         (size_t)r->dims[0] * ((size_t)(g->offset[1] + j) +
                                               (size_t)r->dims[1] * (size_t)(g->offset[2] + k));
            size_t src = (size_t)g->nx * ((size_t)j + (size_t)g->ny * (size_t)k);
            memcpy(r->expand + dst, g->values + src, (size_t)g->nx * sizeof(float));
        }
    return 0;
}

int bct_record_field(bct_record *r, const char *name, int32_t step, const bct_grid *g,
                     bct_error *err)
{
    int f = bct_record_field_index(name);
    if (f < 0)
        return bct_error_set(err, "%s: unknown field '%s' (strain_energy or tgf)", r->path,
                             name ? name : "(null)");
    if (g->layout != BCT_GRID_LATTICE)
        return bct_error_set(err, "%s: field %s of step %d is not on the lattice layout; "
                             "the record stores lattice fields only", r->path, name, (int)step);
    if ((size_t)g->nx * (size_t)g->ny * (size_t)g->nz > 0 && !g->values)
        return bct_error_set(err, "%s: field %s of step %d has no values", r->path, name, (int)step);
    if (expand_grid(r, g, err) < 0)
        return -1;
    double mx = g->max_value;
    /* A field equal to the last stored one (a mechanics that did not change,
     * a prescribed pattern) is not stored again: readers take the latest
     * stored at or before a step. */
    uint64_t d = bct_fnv1a(bct_fnv1a(BCT_FNV_INIT, r->expand, r->nsites * sizeof(float)), &mx, sizeof mx);
    if (r->have_last[f] && r->last_digest[f] == d)
        return 0;
    r->last_digest[f] = d;
    r->have_last[f] = 1;
    hsize_t at = r->fsteps[f].n;
    if (rh5_append(r->field[f], H5T_NATIVE_FLOAT, at, 1, r->expand) < 0 ||
        rh5_append(r->field_max[f], H5T_NATIVE_DOUBLE, at, 1, &mx) < 0 ||
        rh5_append(r->field_step[f], H5T_NATIVE_INT32, at, 1, &step) < 0)
        return rh5_fail(err, r->path, "cannot append a field");
    if (steplist_push(&r->fsteps[f], step, 0) < 0)
        return bct_error_set(err, "%s: out of memory", r->path);
    r->unflushed = 1;
    return bct_xdmf_field(r->xdmf, f, step, at, err);
}

/* Packs column s of one row into buf (at most 3 doubles/int64). */
static void row_column(const bct_record_row *row, const rh5_series *d, void *buf)
{
    size_t size = d->kind == RH5_I32 ? 4 : 8;
    memcpy(buf, (const char *)row + d->offset, size * (size_t)d->cols);
}

int bct_record_step(bct_record *r, const bct_record_row *row, bct_error *err)
{
    /* One row per step, in order: a repeated step is a logger bug (a resent
     * message recorded twice) that would make the series ambiguous. */
    if (r->rows.n > 0 && row->step <= r->rows.step[r->rows.n - 1])
        return bct_error_set(err, "%s: step %d recorded after step %d; rows must have "
                             "increasing steps", r->path, (int)row->step,
                             (int)r->rows.step[r->rows.n - 1]);
    /* The row is the step's commit mark: HDF5 writes the metadata of
     * different datasets in no fixed order, so without this flush a kill
     * could leave the row on disk but not the step's cavity or fields. With
     * it, a row that reached the file means its step's data did. */
    if (r->unflushed && H5Fflush(r->file, H5F_SCOPE_GLOBAL) < 0)
        return rh5_fail(err, r->path, "cannot flush the record");
    r->unflushed = 0;
    for (int s = 0; s < RH5_NSERIES; s++) {
        const rh5_series *d = &rh5_series_table[s];
        double buf[3];
        row_column(row, d, buf);
        if (rh5_append(r->series[s], rh5_native(d->kind), r->nrows, 1, buf) < 0)
            return rh5_fail(err, r->path, "cannot append a step row");
    }
    r->nrows++;
    if (steplist_push(&r->rows, row->step, row->t_days) < 0)
        return bct_error_set(err, "%s: out of memory", r->path);
    if (H5Fflush(r->file, H5F_SCOPE_GLOBAL) < 0)
        return rh5_fail(err, r->path, "cannot flush the record");
    return bct_xdmf_step(r->xdmf, row->step, row->t_days, err);
}

int bct_record_append(bct_record *r, int32_t step, double t_days, const bct_cavity *c,
                      const bct_grid *strain, const bct_grid *tgf, const double wall_s[3],
                      bct_error *err)
{
    bct_record_row row;
    memset(&row, 0, sizeof row);
    if (bct_record_cavity(r, step, c, err))
        return -1;
    if (strain && bct_record_field(r, "strain_energy", step, strain, err))
        return -1;
    if (strain && strain->outcome && bct_record_outcome(r, step, strain->outcome, err))
        return -1;
    if (tgf && bct_record_field(r, "tgf", step, tgf, err))
        return -1;
    row.step = step;
    row.t_days = t_days;
    row.volume_mm3 = c->volume_mm3;
    for (int a = 0; a < 3; a++) {
        row.centroid_mm[a] = c->centroid_mm[a];
        row.diameters_mm[a] = c->diameters_mm[a];
        row.wall_s[a] = wall_s ? wall_s[a] : 0;
    }
    row.cells = c->cells;
    row.closed = c->closed;
    row.strain_max = strain ? strain->max_value : 0;
    return bct_record_step(r, &row, err);
}

int bct_record_close(bct_record *r, bct_error *err)
{
    if (!r)
        return 0;
    int rc = 0;
    close_handles(r);
    if (H5Fclose(r->file) < 0 && rc == 0)
        rc = rh5_fail(err, r->path, "cannot close the record");
    r->file = 0;
    record_free(r);
    return rc;
}
