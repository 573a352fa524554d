/* record_xdmf.c - the XDMF 3 sidecar of a record (record_xdmf.h): the data
 * file run.xdmf.hdf5 (cells, cavity masks, virtual field slices) and the XML
 * run.xdmf, a temporal collection of one Uniform grid per recorded step. */
#include "record_xdmf.h"
#include "record_h5.h"

#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct xgrid {
    int32_t step;
    double t;
    int cavity;                 /* /cavity/step_N written */
} xgrid;

typedef struct xslot {
    int32_t step;
    size_t slot;
} xslot;

struct bct_xdmf {
    char *h5, *xml, *data;      /* paths; h5 and data are referenced by base name */
    int dims[3];
    size_t nsites, ncells;
    int nodes_per_cell;         /* 8 (hexahedra) or 1 (vertices) */
    xgrid *grid;
    size_t ngrid, cap_grid;
    xslot *fs[BCT_FIELDS];
    size_t nfs[BCT_FIELDS], cap_fs[BCT_FIELDS], done_fs[BCT_FIELDS];
    unsigned char *mask;        /* the pending cavity */
    int32_t mask_step;
    int has_mask;
};

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* "run.h5" -> "run.xdmf"; any other name gets ".xdmf" appended. Caller frees. */
static char *xml_name(const char *path)
{
    size_t n = strlen(path);
    char *out = malloc(n + 6);
    if (!out)
        return NULL;
    memcpy(out, path, n + 1);
    if (n > 3 && strcmp(path + n - 3, ".h5") == 0)
        out[n - 3] = 0;
    strcat(out, ".xdmf");
    return out;
}

void bct_xdmf_destroy(bct_xdmf *x)
{
    if (!x)
        return;
    free(x->h5), free(x->xml), free(x->data), free(x->grid), free(x->mask);
    for (int f = 0; f < BCT_FIELDS; f++)
        free(x->fs[f]);
    free(x);
}

const char *bct_xdmf_path(const bct_xdmf *x)
{
    return x->xml;
}

/* ---- the data file ------------------------------------------------------ */

/* Opens the data file for writing, HDF5 file locking off: a viewer reading
 * it must not make the run fail. */
static hid_t data_open(const bct_xdmf *x, int create)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_file_locking(fapl, 0, 1);
    /* A new file replaces the old one (a symlink there too) instead of
     * following it, like the record itself. */
    if (create)
        unlink(x->data);
    hid_t f = create ? H5Fcreate(x->data, H5F_ACC_EXCL, H5P_DEFAULT, fapl)
                     : H5Fopen(x->data, H5F_ACC_RDWR, fapl);
    H5Pclose(fapl);
    return f;
}

/* A deflated dataset of the whole buffer, chunked in z-slabs. */
static int put_dataset(hid_t loc, const char *name, hid_t type, int rank, const hsize_t *dims,
                       const void *buf)
{
    /* z-slabs of a field; 16384 rows of the cell table. */
    hsize_t chunk[3] = { 1, dims[1], rank > 2 ? dims[2] : 0 };
    if (rank == 2)
        chunk[0] = dims[0] < 16384 ? dims[0] : 16384;
    hid_t sp = H5Screate_simple(rank, dims, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (dims[0] > 0) {
        H5Pset_chunk(dcpl, rank, chunk);
        H5Pset_shuffle(dcpl); /* the cells' node numbers differ in their low bytes only */
        H5Pset_deflate(dcpl, 6);
    }
    hid_t ds = H5Dcreate2(loc, name, type, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    int rc = ds < 0 || H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0 ? -1 : 0;
    if (ds >= 0)
        H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(sp);
    return rc;
}

/* Node index of site (i, j, k): i fastest, as /lattice/xyz. */
static int32_t node(const int d[3], int i, int j, int k)
{
    return (int32_t)(i + d[0] * (j + d[1] * k));
}

/* Hexahedron (i, j, k) in VTK order: the z = k face counter-clockwise, then z = k + 1. */
static void hexahedron(const int d[3], int i, int j, int k, int32_t *c)
{
    static const int di[4] = { 0, 1, 1, 0 }, dj[4] = { 0, 0, 1, 1 };
    for (int v = 0; v < 8; v++)
        c[v] = node(d, i + di[v % 4], j + dj[v % 4], k + v / 4);
}

static int put_cells(const bct_xdmf *x, hid_t f)
{
    int32_t *c = malloc((x->ncells ? x->ncells : 1) * (size_t)x->nodes_per_cell * sizeof *c);
    if (!c)
        return -1;
    const int *d = x->dims;
    size_t n = 0;
    if (x->nodes_per_cell == 1)
        for (size_t s = 0; s < x->nsites; s++)
            c[n++] = (int32_t)s;
    else
        for (int k = 0; k + 1 < d[2]; k++)
            for (int j = 0; j + 1 < d[1]; j++)
                for (int i = 0; i + 1 < d[0]; i++, n += 8)
                    hexahedron(d, i, j, k, c + n);
    hsize_t dims[2] = { x->ncells, (hsize_t)x->nodes_per_cell };
    int rc = put_dataset(f, "cells", H5T_NATIVE_INT32, 2, dims, c);
    free(c);
    return rc;
}

static int put_cavity(const bct_xdmf *x, hid_t f)
{
    char name[64];
    snprintf(name, sizeof name, "/cavity/step_%d", (int)x->mask_step);
    hsize_t dims[3] = { (hsize_t)x->dims[2], (hsize_t)x->dims[1], (hsize_t)x->dims[0] };
    /* A step written before (a resumed run) is replaced. */
    if (H5Lexists(f, name, H5P_DEFAULT) > 0)
        H5Ldelete(f, name, H5P_DEFAULT);
    return put_dataset(f, name, H5T_NATIVE_UINT8, 3, dims, x->mask);
}

/* /<field>/slot_K: a virtual dataset mapping row K of the record's
 * /fields/<field>. The record is named relatively, so HDF5 finds it beside
 * the data file wherever both are moved. */
static int put_field(const bct_xdmf *x, hid_t f, int field, size_t slot)
{
    const char *fname = bct_record_field_names[field];
    char name[96], src[96];
    snprintf(name, sizeof name, "/%s/slot_%zu", fname, slot);
    snprintf(src, sizeof src, "/fields/%s", fname);
    if (H5Lexists(f, name, H5P_DEFAULT) > 0)
        H5Ldelete(f, name, H5P_DEFAULT);
    hsize_t vd[3] = { (hsize_t)x->dims[2], (hsize_t)x->dims[1], (hsize_t)x->dims[0] };
    hsize_t sd[4] = { slot + 1, vd[0], vd[1], vd[2] }, start[4] = { slot, 0, 0, 0 };
    hsize_t count[4] = { 1, vd[0], vd[1], vd[2] };
    hid_t vsp = H5Screate_simple(3, vd, NULL), ssp = H5Screate_simple(4, sd, NULL);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Sselect_hyperslab(ssp, H5S_SELECT_SET, start, NULL, count, NULL);
    int rc = H5Pset_virtual(dcpl, vsp, base_name(x->h5), src, ssp) < 0 ? -1 : 0;
    hid_t ds = rc < 0 ? -1 : H5Dcreate2(f, name, H5T_NATIVE_FLOAT, vsp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    rc = ds < 0 ? -1 : 0;
    if (ds >= 0)
        H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(ssp);
    H5Sclose(vsp);
    return rc;
}

static int put_groups(hid_t f)
{
    const char *groups[] = { "cavity", bct_record_field_names[0], bct_record_field_names[1] };
    for (int g = 0; g < 3; g++) {
        hid_t id = H5Gcreate2(f, groups[g], H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        if (id < 0)
            return -1;
        H5Gclose(id);
    }
    return 0;
}

/* ---- the XML ------------------------------------------------------------ */

/* Writes s with XML's five special characters escaped. */
static void put_escaped(FILE *f, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        case '\'': fputs("&apos;", f); break;
        default: fputc(*s, f);
        }
    }
}

/* <DataItem ...>file:/path</DataItem> for a dataset of the given shape. */
static void put_item(FILE *f, const char *dims, const char *type, int precision, const char *file,
                     const char *path)
{
    fprintf(f, "<DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">", dims,
            type, precision);
    put_escaped(f, base_name(file));
    fprintf(f, ":%s</DataItem>", path);
}

static void put_mesh(FILE *f, const bct_xdmf *x)
{
    char dims[64];
    snprintf(dims, sizeof dims, "%zu %d", x->ncells, x->nodes_per_cell);
    fprintf(f, "      <Topology TopologyType=\"%s\" NumberOfElements=\"%zu\">\n        ",
            x->nodes_per_cell == 8 ? "Hexahedron" : "Polyvertex", x->ncells);
    put_item(f, dims, "Int", 4, x->data, "/cells");
    fputs("\n      </Topology>\n      <Geometry GeometryType=\"XYZ\">\n        ", f);
    snprintf(dims, sizeof dims, "%zu 3", x->nsites);
    put_item(f, dims, "Float", 4, x->h5, "/lattice/xyz");
    fputs("\n      </Geometry>\n", f);
}

static void put_attribute(FILE *f, const bct_xdmf *x, const char *name, const char *type, int precision,
                          const char *file, const char *path)
{
    char dims[64];
    snprintf(dims, sizeof dims, "%d %d %d", x->dims[2], x->dims[1], x->dims[0]);
    fprintf(f, "      <Attribute Name=\"%s\" AttributeType=\"Scalar\" Center=\"Node\">\n        ", name);
    put_item(f, dims, type, precision, file, path);
    fputs("\n      </Attribute>\n", f);
}

/* The slot of field f shown at step: the latest stored at or before it. */
static long slot_at(const bct_xdmf *x, int f, int32_t step)
{
    long slot = -1;
    for (size_t i = 0; i < x->done_fs[f]; i++)
        if (x->fs[f][i].step <= step)
            slot = (long)x->fs[f][i].slot;
    return slot;
}

static void put_grid(FILE *f, const bct_xdmf *x, const xgrid *g)
{
    char path[96];
    fprintf(f, "    <Grid Name=\"step_%d\" GridType=\"Uniform\">\n      <Time Value=\"%.17g\"/>\n",
            (int)g->step, g->t);
    put_mesh(f, x);
    if (g->cavity) {
        snprintf(path, sizeof path, "/cavity/step_%d", (int)g->step);
        put_attribute(f, x, "cavity", "UInt", 1, x->data, path);
    }
    for (int fl = 0; fl < BCT_FIELDS; fl++) {
        long slot = slot_at(x, fl, g->step);
        if (slot < 0)
            continue;
        snprintf(path, sizeof path, "/%s/slot_%ld", bct_record_field_names[fl], slot);
        put_attribute(f, x, bct_record_field_names[fl], "Float", 4, x->data, path);
    }
    fputs("    </Grid>\n", f);
}

static void put_document(FILE *f, const bct_xdmf *x)
{
    fputs("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
          "    <Grid Name=\"record\" GridType=\"Collection\" CollectionType=\"Temporal\">\n", f);
    /* With no step yet, one grid at t = 0 still shows the lattice. */
    xgrid bare = { 0, 0.0, 0 };
    for (size_t i = 0; i < (x->ngrid ? x->ngrid : 1); i++)
        put_grid(f, x, x->ngrid ? &x->grid[i] : &bare);
    fputs("    </Grid>\n  </Domain>\n</Xdmf>\n", f);
}

/* Writes the XML to a temporary file and renames it in, so a reader never
 * sees half of it. */
static int write_xml(const bct_xdmf *x, bct_error *err)
{
    size_t len = strlen(x->xml) + 8;
    char *tmp = malloc(len);
    if (!tmp)
        return bct_error_set(err, "%s: out of memory", x->xml);
    snprintf(tmp, len, "%s.tmp", x->xml);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        bct_error_set(err, "%s: cannot write the XDMF sidecar: %m", tmp);
        free(tmp);
        return -1;
    }
    put_document(f, x);
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, x->xml) != 0) {
        bct_error_set(err, "%s: cannot write the XDMF sidecar: %m", x->xml);
        remove(tmp);
        free(tmp);
        return -1;
    }
    free(tmp);
    return 0;
}

/* ---- the public calls ----------------------------------------------------- */

static int grow(void **p, size_t *cap, size_t n, size_t size)
{
    if (n < *cap)
        return 0;
    size_t c = *cap ? 2 * *cap : 64;
    void *q = realloc(*p, c * size);
    if (!q)
        return -1;
    *p = q, *cap = c;
    return 0;
}

bct_xdmf *bct_xdmf_create(const char *h5_path, const int dims[3], bct_error *err)
{
    bct_xdmf *x = calloc(1, sizeof *x);
    if (!x || !(x->h5 = strdup(h5_path)) || !(x->xml = xml_name(h5_path)) ||
        !(x->data = malloc(strlen(x->xml) + 6))) {
        bct_error_set(err, "%s: out of memory", h5_path);
        bct_xdmf_destroy(x);
        return NULL;
    }
    /* .hdf5, not .h5: a glob for the records (default-*.h5) must not catch it. */
    sprintf(x->data, "%s.hdf5", x->xml);
    memcpy(x->dims, dims, sizeof x->dims);
    x->nsites = (size_t)dims[0] * (size_t)dims[1] * (size_t)dims[2];
    int thin = dims[0] < 2 || dims[1] < 2 || dims[2] < 2;
    x->nodes_per_cell = thin ? 1 : 8;
    x->ncells = thin ? x->nsites : (size_t)(dims[0] - 1) * (size_t)(dims[1] - 1) * (size_t)(dims[2] - 1);
    x->mask = calloc(x->nsites ? x->nsites : 1, 1);
    hid_t f = x->mask ? data_open(x, 1) : -1;
    int rc = f < 0 || put_cells(x, f) < 0 || put_groups(f) < 0 ? -1 : 0;
    if (f >= 0 && H5Fclose(f) < 0)
        rc = -1;
    char what[1200];
    snprintf(what, sizeof what, "cannot write its XDMF data file %s", x->data);
    if (rc < 0 ? rh5_fail(err, h5_path, what) : write_xml(x, err)) {
        bct_xdmf_destroy(x);
        return NULL;
    }
    return x;
}

void bct_xdmf_cavity(bct_xdmf *x, int32_t step, const bct_cavity *c)
{
    memset(x->mask, 0, x->nsites);
    for (int32_t s = 0; s < c->n; s++)
        x->mask[node(x->dims, c->i[s], c->j[s], c->k[s])] = 1;
    x->mask_step = step;
    x->has_mask = 1;
}

int bct_xdmf_field(bct_xdmf *x, int f, int32_t step, size_t slot, bct_error *err)
{
    if (grow((void **)&x->fs[f], &x->cap_fs[f], x->nfs[f], sizeof(xslot)) < 0)
        return bct_error_set(err, "%s: out of memory", x->xml);
    x->fs[f][x->nfs[f]++] = (xslot){ step, slot };
    return 0;
}

/* Writes the pending cavity and fields into the data file. */
static int flush_data(bct_xdmf *x, int32_t step, int *cavity)
{
    hid_t f = data_open(x, 0);
    int rc = f < 0 ? -1 : 0;
    *cavity = x->has_mask && x->mask_step == step;
    if (rc == 0 && *cavity)
        rc = put_cavity(x, f);
    for (int fl = 0; fl < BCT_FIELDS && rc == 0; fl++)
        for (; x->done_fs[fl] < x->nfs[fl] && rc == 0; x->done_fs[fl]++)
            rc = put_field(x, f, fl, x->fs[fl][x->done_fs[fl]].slot);
    if (f >= 0 && H5Fclose(f) < 0)
        rc = -1;
    x->has_mask = 0;
    return rc;
}

int bct_xdmf_step(bct_xdmf *x, int32_t step, double t_days, bct_error *err)
{
    int cavity = 0;
    char what[1200];
    snprintf(what, sizeof what, "cannot append to its XDMF data file %s", x->data);
    if (flush_data(x, step, &cavity) < 0)
        return rh5_fail(err, x->h5, what);
    if (grow((void **)&x->grid, &x->cap_grid, x->ngrid, sizeof(xgrid)) < 0)
        return bct_error_set(err, "%s: out of memory", x->xml);
    x->grid[x->ngrid++] = (xgrid){ step, t_days, cavity };
    return write_xml(x, err);
}
