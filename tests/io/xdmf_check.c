/* xdmf_check.c - the io tests' XDMF reader (see xdmf_check.h). */
#include "xdmf_check.h"
#include "synth.h"
#include "record.h"

#include <glib.h>
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct xdmf_scan {
    xdmf_summary *s;
    const char *h5, *base;
    int depth;
    double last_time;
    char text[256], dims[64];
    int in_dataitem, in_xml;
    /* Semantics, as an XDMF reader would resolve them: */
    int step;                   /* from the grid name "step_N" */
    char attr_name[32];         /* inside an Attribute, its name */
    long slab_start;            /* first number of the HyperSlab start */
    bct_record_reader *rd;
} xdmf_scan;

/* Row `slot` of an HDF5 dataset of fields, read the way ParaView would. */
static float *read_slab(const char *h5, const char *dset, long slot, size_t nsites)
{
    hid_t f = H5Fopen(h5, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = H5Dopen2(f, dset, H5P_DEFAULT), fs = H5Dget_space(d);
    hsize_t start[4] = { (hsize_t)slot, 0, 0, 0 }, count[4] = { 1, SYN_NZ, SYN_NY, SYN_NX };
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
    hid_t ms = H5Screate_simple(4, count, NULL);
    float *v = malloc(nsites * sizeof *v);
    herr_t rc = H5Dread(d, H5T_NATIVE_FLOAT, ms, fs, H5P_DEFAULT, v);
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
    H5Fclose(f);
    if (rc < 0) {
        free(v);
        return NULL;
    }
    return v;
}

/* The slab an Attribute points to must be the reader's field of that step. */
static void check_slab(xdmf_scan *x, const char *dset)
{
    size_t n = (size_t)SYN_NX * SYN_NY * SYN_NZ;
    float *slab = read_slab(x->h5, dset, x->slab_start, n), *want = NULL;
    double mx;
    int rc = bct_record_reader_field(x->rd, x->attr_name, x->step, &want, &mx, NULL);
    x->s->values_checked++;
    x->s->values_ok += slab && rc == 1 && memcmp(slab, want, n * sizeof *slab) == 0;
    free(slab);
    free(want);
}

/* 1 if dataset dset exists in the record and its shape is the declared one. */
static int dataset_as_declared(const char *h5, const char *dset, const char *declared)
{
    hid_t f = H5Fopen(h5, H5F_ACC_RDONLY, H5P_DEFAULT);
    int ok = 0;
    if (f >= 0 && H5Lexists(f, dset, H5P_DEFAULT) > 0) {
        hid_t d = H5Dopen2(f, dset, H5P_DEFAULT), fs = H5Dget_space(d);
        hsize_t dims[4];
        int rank = H5Sget_simple_extent_dims(fs, dims, NULL);
        char have[64] = "";
        for (int i = 0; i < rank; i++)
            snprintf(have + strlen(have), sizeof have - strlen(have), "%s%llu", i ? " " : "",
                     (unsigned long long)dims[i]);
        ok = strcmp(have, declared) == 0;
        H5Sclose(fs);
        H5Dclose(d);
    }
    if (f >= 0)
        H5Fclose(f);
    return ok;
}

static const char *attr(const char **names, const char **values, const char *key)
{
    for (int i = 0; names[i]; i++)
        if (strcmp(names[i], key) == 0)
            return values[i];
    return NULL;
}

static void on_grid(xdmf_scan *x, const char **names, const char **values)
{
    const char *t = attr(names, values, "CollectionType");
    if (t && strcmp(t, "Temporal") == 0)
        x->s->collection++;
    else
        x->s->grids++;
    if ((t = attr(names, values, "Name")) && strncmp(t, "step_", 5) == 0) {
        x->step = atoi(t + 5);
        if (x->s->grids == 1)
            x->s->first_step = x->step;
        x->s->last_step = x->step;
    }
}

static void on_time(xdmf_scan *x, const char **names, const char **values)
{
    double v = atof(attr(names, values, "Value"));
    x->s->times_ok += v == x->step * SYN_DT;
    x->s->times_increase &= x->s->times == 0 || v > x->last_time;
    x->last_time = v;
    x->s->times++;
}

static void on_start(GMarkupParseContext *ctx, const char *el, const char **names,
                     const char **values, gpointer data, GError **error)
{
    xdmf_scan *x = data;
    x->depth++;
    const char *t;
    if (strcmp(el, "Grid") == 0) {
        on_grid(x, names, values);
    } else if (strcmp(el, "Time") == 0) {
        on_time(x, names, values);
    } else if (strcmp(el, "Topology") == 0) {
        char want[64];
        snprintf(want, sizeof want, "%d %d %d", SYN_NZ, SYN_NY, SYN_NX);
        x->s->topology_ok += strcmp(attr(names, values, "TopologyType"), "3DSMesh") == 0 &&
                             strcmp(attr(names, values, "Dimensions"), want) == 0;
    } else if (strcmp(el, "Attribute") == 0) {
        x->s->attributes++;
        snprintf(x->attr_name, sizeof x->attr_name, "%s", attr(names, values, "Name"));
    } else if (strcmp(el, "DataItem") == 0) {
        t = attr(names, values, "Format");
        x->in_dataitem = t && strcmp(t, "HDF") == 0;
        x->in_xml = t && strcmp(t, "XML") == 0;
        t = attr(names, values, "Dimensions");
        snprintf(x->dims, sizeof x->dims, "%s", t ? t : "");
        x->text[0] = 0;
    }
}

static void on_text(GMarkupParseContext *ctx, const char *text, gsize len, gpointer data,
                    GError **error)
{
    xdmf_scan *x = data;
    if (x->in_xml)
        x->slab_start = strtol(text, NULL, 10);
    if (x->in_dataitem && len < sizeof x->text - 1) {
        memcpy(x->text, text, len);
        x->text[len] = 0;
    }
}

/* "syn.h5:/lattice/xyz": the file is relative, the dataset must exist. */
static void on_reference(xdmf_scan *x)
{
    const char *colon = strchr(x->text, ':');
    size_t nb = strlen(x->base);
    x->s->refs++;
    if (!colon || (size_t)(colon - x->text) != nb || strncmp(x->text, x->base, nb) != 0)
        return;
    x->s->refs_ok += dataset_as_declared(x->h5, colon + 1, x->dims);
    if (strcmp(colon + 1, "/lattice/xyz") == 0)
        x->s->geometry_ok++;
    if (strncmp(colon + 1, "/fields/", 8) == 0)
        check_slab(x, colon + 1);
}

static void on_end(GMarkupParseContext *ctx, const char *el, gpointer data, GError **error)
{
    xdmf_scan *x = data;
    x->depth--;
    if (strcmp(el, "DataItem") == 0 && x->in_dataitem) {
        on_reference(x);
        x->in_dataitem = 0;
    }
    if (strcmp(el, "DataItem") == 0)
        x->in_xml = 0;
    if (strcmp(el, "Attribute") == 0)
        x->attr_name[0] = 0;
}

void xdmf_check(const char *xdmf, const char *h5, xdmf_summary *s)
{
    memset(s, 0, sizeof *s);
    s->times_increase = 1;
    char *text = NULL;
    gsize len = 0;
    if (!g_file_get_contents(xdmf, &text, &len, NULL))
        return;
    const char *slash = strrchr(h5, '/');
    xdmf_scan x = { .s = s, .h5 = h5, .base = slash ? slash + 1 : h5,
                    .rd = bct_record_open(h5, NULL) };
    GMarkupParser p = { on_start, on_end, on_text, NULL, NULL };
    GMarkupParseContext *ctx = g_markup_parse_context_new(&p, 0, &x, NULL);
    /* GMarkup does not take the <?xml?> and DOCTYPE prologue: skip to <Xdmf. */
    const char *root = strstr(text, "<Xdmf");
    s->parsed = x.rd && root && strncmp(text, "<?xml", 5) == 0 &&
                g_markup_parse_context_parse(ctx, root, -1, NULL) &&
                g_markup_parse_context_end_parse(ctx, NULL);
    bct_record_reader_close(x.rd);
    g_markup_parse_context_free(ctx);
    g_free(text);
}
