/* prescribed.c - plugin `prescribed` (role mechanics): publishes a given
 * strain-energy pattern on the healing lattice instead of solving the FE
 * model, so the CA runs coupled before (or without) the solver. Patterns:
 *   none       E = 0 everywhere (thesis ch. 4.1, no-stress condition);
 *   halfspace  E = Emax = 1 at sites with z < Dz/2 in the lattice frame (the
 *              lower half of the lattice box), 0 above (ch. 4.1, fig. 4.3);
 *   file       a 3D dataset of an HDF5 file:
 *                file    = path (key `file`), dataset = `dataset` (default
 *                          /strain_energy), any numeric type, dims
 *                          [nz][ny][nx] (C order, x fastest);
 *                attribute `layout` = "lattice" (default) or "regular";
 *                lattice: optional int attribute `offset` (3: i, j, k) of
 *                          the sub-box; sites outside it read 0;
 *                regular: double attributes `origin_mm` (3) and
 *                          `spacing_mm` (3), lattice frame; sampled
 *                          trilinearly at the sites, clamped at the faces;
 *                optional string attribute `unit` (raw unit).
 * Output: a BCT_GRID_LATTICE grid over the whole lattice, quantity
 * "strain_energy_normalised", unit "1", values divided by their max
 * (max_value keeps the raw max). The grid does not change between steps. */
#include <hdf5.h>
#include <stdlib.h>
#include <string.h>

#include "bct_plugin.h"
#include "hcp.h"
#include "sample.h"

enum { PAT_NONE, PAT_HALFSPACE, PAT_FILE };

typedef struct prescribed {
    bct_hcp h;
    int     pattern;
    float  *values;             /* h.n */
    double  max_raw;
    char    unit_raw[64];
} prescribed;

static void fill_halfspace(prescribed *ps)
{
    double ext[3];
    bct_hcp_extent(&ps->h, ext);
    for (int k = 0; k < ps->h.nz; k++) {
        double x[3];
        bct_hcp_position(&ps->h, 0, 0, k, x);
        float v = x[2] - ps->h.origin[2] < ext[2] / 2 ? 1.0f : 0.0f;
        for (size_t s = (size_t)k * ps->h.nx * ps->h.ny; s < (size_t)(k + 1) * ps->h.nx * ps->h.ny; s++)
            ps->values[s] = v;
    }
    ps->max_raw = 1;
}

/* ---- HDF5 file pattern ---- */

static int read_attr(hid_t ds, const char *name, hid_t type, void *buf, size_t n, int required,
                     const char *file, const char *dset, bct_error *err)
{
    if (H5Aexists(ds, name) <= 0)
        return required ? bct_error_set(err, "prescribed: %s:%s has no attribute '%s'", file, dset, name) : 1;
    hid_t a = H5Aopen(ds, name, H5P_DEFAULT);
    hid_t sp = a < 0 ? -1 : H5Aget_space(a);
    hssize_t m = sp < 0 ? -1 : H5Sget_simple_extent_npoints(sp);
    int rc = 0;
    if (m != (hssize_t)n || H5Aread(a, type, buf) < 0)
        rc = bct_error_set(err, "prescribed: %s:%s attribute '%s' must hold %zu values", file, dset, name, n);
    if (sp >= 0)
        H5Sclose(sp);
    if (a >= 0)
        H5Aclose(a);
    return rc;
}

static int read_string_attr(hid_t ds, const char *name, char *out, size_t cap)
{
    if (H5Aexists(ds, name) <= 0)
        return 1;
    hid_t a = H5Aopen(ds, name, H5P_DEFAULT), t = H5Aget_type(a);
    int rc = -1;
    if (H5Tget_class(t) == H5T_STRING) {
        hid_t mt = H5Tcopy(H5T_C_S1);
        if (H5Tis_variable_str(t) > 0) {
            char *s = NULL;
            H5Tset_size(mt, H5T_VARIABLE);
            if (H5Aread(a, mt, &s) >= 0 && s) {
                snprintf(out, cap, "%s", s);
                H5free_memory(s);
                rc = 0;
            }
        } else {
            size_t n = H5Tget_size(t);
            char *s = calloc(n + 1, 1);
            H5Tset_size(mt, n + 1);
            if (s && H5Aread(a, mt, s) >= 0) {
                snprintf(out, cap, "%s", s);
                rc = 0;
            }
            free(s);
        }
        H5Tclose(mt);
    }
    H5Tclose(t);
    H5Aclose(a);
    return rc;
}

/* Reads the dataset into a grid g (values malloc'd: caller frees). */
static int read_grid(hid_t ds, const char *file, const char *dset, bct_grid *g, char *unit, size_t ucap,
                     bct_error *err)
{
    hid_t sp = H5Dget_space(ds);
    hsize_t dims[3];
    int rank = H5Sget_simple_extent_ndims(sp);
    if (rank != 3) {
        H5Sclose(sp);
        return bct_error_set(err, "prescribed: %s:%s has rank %d, want 3 ([nz][ny][nx])", file, dset, rank);
    }
    H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    memset(g, 0, sizeof *g);
    g->nz = (int)dims[0], g->ny = (int)dims[1], g->nx = (int)dims[2];
    char layout[32] = "lattice";
    if (read_string_attr(ds, "layout", layout, sizeof layout) < 0)
        return bct_error_set(err, "prescribed: %s:%s attribute 'layout' must be a string", file, dset);
    if (!strcmp(layout, "lattice")) {
        g->layout = BCT_GRID_LATTICE;
        if (read_attr(ds, "offset", H5T_NATIVE_INT, g->offset, 3, 0, file, dset, err) < 0)
            return -1;
    } else if (!strcmp(layout, "regular")) {
        g->layout = BCT_GRID_REGULAR;
        if (read_attr(ds, "origin_mm", H5T_NATIVE_DOUBLE, g->origin_mm, 3, 1, file, dset, err) ||
            read_attr(ds, "spacing_mm", H5T_NATIVE_DOUBLE, g->spacing_mm, 3, 1, file, dset, err))
            return -1;
    } else
        return bct_error_set(err, "prescribed: %s:%s layout '%s' is not lattice or regular", file, dset, layout);
    if (read_string_attr(ds, "unit", unit, ucap) < 0)
        return bct_error_set(err, "prescribed: %s:%s attribute 'unit' must be a string", file, dset);
    g->values = malloc((size_t)g->nx * g->ny * g->nz * sizeof(float));
    if (!g->values)
        return bct_error_set(err, "prescribed: %s:%s: out of memory", file, dset);
    if (H5Dread(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, g->values) < 0) {
        free(g->values);
        g->values = NULL;
        return bct_error_set(err, "prescribed: %s:%s cannot be read as numbers", file, dset);
    }
    return 0;
}

static int fill_file(prescribed *ps, const char *file, const char *dset, bct_error *err)
{
    H5E_auto2_t old;
    void *old_data;
    H5Eget_auto2(H5E_DEFAULT, &old, &old_data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* we report errors ourselves */
    int rc = -1;
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT), ds = -1;
    bct_grid g = {0};
    if (f < 0)
        bct_error_set(err, "prescribed: cannot open HDF5 file '%s'", file);
    else if (H5Lexists(f, dset, H5P_DEFAULT) <= 0 || (ds = H5Dopen2(f, dset, H5P_DEFAULT)) < 0)
        bct_error_set(err, "prescribed: file '%s' has no dataset '%s'", file, dset);
    else if (read_grid(ds, file, dset, &g, ps->unit_raw, sizeof ps->unit_raw, err) == 0 &&
             bct_sample_check(&g, file, err) == 0) {
        bct_error e2 = {0};
        rc = bct_sample_lattice(&g, &ps->h, 0, ps->values, file, &e2);
        if (rc)
            bct_error_set(err, "%s", e2.msg);
    }
    free(g.values);
    if (ds >= 0)
        H5Dclose(ds);
    if (f >= 0)
        H5Fclose(f);
    H5Eset_auto2(H5E_DEFAULT, old, old_data);
    if (rc)
        return -1;
    float m = 0;
    for (size_t s = 0; s < ps->h.n; s++) {
        if (!(ps->values[s] >= 0))
            return bct_error_set(err, "prescribed: %s:%s holds a negative or NaN strain energy", file, dset);
        if (ps->values[s] > m)
            m = ps->values[s];
    }
    ps->max_raw = m;
    if (m > 0)
        for (size_t s = 0; s < ps->h.n; s++)
            ps->values[s] /= m;
    return 0;
}

/* ---- operations ---- */

static void destroy(void *self)
{
    prescribed *ps = self;
    if (!ps)
        return;
    free(ps->values);
    free(ps);
}

static int create(const bct_domain *dom, bct_params *p, void **self, bct_error *err)
{
    static const char *const patterns[] = {"none", "halfspace", "file", NULL};
    const char *file, *dset;
    int pat;
    *self = NULL;
    if (bct_params_choice(p, "pattern", "none", patterns, &pat, err) ||
        bct_params_string(p, "file", NULL, &file, err) ||
        bct_params_string(p, "dataset", "/strain_energy", &dset, err))
        return -1;
    if (pat == PAT_FILE && (!file || !*file))
        return bct_error_set(err, "[%s] pattern = file needs the key 'file' (an HDF5 path)", p->section);
    if (pat != PAT_FILE && file)
        return bct_error_set(err, "[%s] key 'file' is only read with pattern = file", p->section);
    prescribed *ps = calloc(1, sizeof *ps);
    if (!ps)
        return bct_error_set(err, "prescribed: out of memory");
    if (bct_hcp_init(&ps->h, dom->nx, dom->ny, dom->nz, dom->site_radius_mm, dom->origin_mm)) {
        destroy(ps);
        return bct_error_set(err, "prescribed: bad lattice %dx%dx%d, r = %g mm", dom->nx, dom->ny, dom->nz,
                             dom->site_radius_mm);
    }
    ps->pattern = pat;
    snprintf(ps->unit_raw, sizeof ps->unit_raw, "1");
    ps->values = calloc(ps->h.n, sizeof(float));
    if (!ps->values) {
        size_t n = ps->h.n;
        destroy(ps);
        return bct_error_set(err, "prescribed: out of memory for %zu sites", n);
    }
    if (pat == PAT_HALFSPACE)
        fill_halfspace(ps);
    if (pat == PAT_FILE && fill_file(ps, file, dset, err)) {
        destroy(ps);
        return -1;
    }
    *self = ps;
    return 0;
}

static int step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    prescribed *ps = self;
    bct_grid *g = &out->grid;
    memset(g, 0, sizeof *g);
    g->layout = BCT_GRID_LATTICE;
    g->nx = ps->h.nx, g->ny = ps->h.ny, g->nz = ps->h.nz;
    for (int a = 0; a < 3; a++)
        g->origin_mm[a] = ps->h.origin[a];
    g->quantity = "strain_energy_normalised";
    g->unit = "1";
    g->unit_raw = ps->unit_raw;
    g->max_value = ps->max_raw;
    g->values = ps->values;
    out->metric = ps->max_raw;
    return 0;
}

static const bct_plugin prescribed_plugin = {
    .abi = BCT_PLUGIN_ABI,
    .name = "prescribed",
    .role = "mechanics",
    .version = "1.0",
    .create = create,
    .step = step,
    .save = NULL, /* stateless: nothing to checkpoint */
    .load = NULL,
    .destroy = destroy,
};

const bct_plugin *bct_plugin_entry(void)
{
    return &prescribed_plugin;
}
