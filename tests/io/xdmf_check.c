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
    const char *h5, *base;      /* the record and its base name */
    char *data, *data_base;     /* the sidecar's data file */
    int depth;
    double last_time;
    char text[256], dims[64];
    int in_dataitem;
    int step;                   /* from the grid name "step_N" */
    char attr_name[32];         /* inside an Attribute, its name */
    bct_record_reader *rd;
} xdmf_scan;

/* A whole dataset of n values as type mem; NULL if it cannot be read. */
static void *read_all(const char *file, const char *dset, hid_t mem, size_t n, size_t size)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = f < 0 ? -1 : H5Dopen2(f, dset, H5P_DEFAULT);
    void *v = malloc(n * size);
    if (d < 0 || H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0) {
        free(v);
        v = NULL;
    }
    if (d >= 0)
        H5Dclose(d);
    if (f >= 0)
        H5Fclose(f);
    return v;
}

/* A field attribute (a virtual dataset over /fields/<f>) must be the reader's field of that step. */
static void check_field(xdmf_scan *x, const char *file, const char *dset)
{
    size_t n = (size_t)SYN_NX * SYN_NY * SYN_NZ;
    float *v = read_all(file, dset, H5T_NATIVE_FLOAT, n, sizeof(float)), *want = NULL;
    double mx;
    /* The grid shows the latest field stored at or before its step. */
    size_t ns;
    const int32_t *st = bct_record_reader_field_steps(x->rd, x->attr_name, &ns);
    int32_t at = -1;
    for (size_t i = 0; i < ns; i++)
        if (st[i] <= x->step)
            at = st[i];
    int rc = bct_record_reader_field(x->rd, x->attr_name, at, &want, &mx, NULL);
    x->s->values_checked++;
    x->s->values_ok += v && rc == 1 && memcmp(v, want, n * sizeof *v) == 0;
    free(v);
    free(want);
}

/* The cavity attribute: 1 exactly at the reader's cavity sites of that step. */
static void check_cavity(xdmf_scan *x, const char *file, const char *dset)
{
    size_t n = (size_t)SYN_NX * SYN_NY * SYN_NZ, ones = 0;
    unsigned char *m = read_all(file, dset, H5T_NATIVE_UCHAR, n, 1);
    bct_cavity c;
    int rc = bct_record_reader_cavity(x->rd, x->step, &c, NULL);
    int ok = m && rc == 1;
    for (size_t i = 0; ok && i < n; i++)
        ones += m[i];
    for (int32_t s = 0; ok && s < c.n; s++)
        ok = m[c.i[s] + SYN_NX * (c.j[s] + SYN_NY * c.k[s])] == 1;
    x->s->cavities++;
    x->s->cavities_ok += ok && ones == (size_t)c.n;
    if (rc == 1)
        bct_record_cavity_free(&c);
    free(m);
}

/* The first hexahedron joins sites (0,0,0), (1,0,0), (1,1,0), (0,1,0), then z = 1. */
static void check_cells(xdmf_scan *x, const char *file)
{
    size_t ncells = (size_t)(SYN_NX - 1) * (SYN_NY - 1) * (SYN_NZ - 1);
    int32_t *c = read_all(file, "/cells", H5T_NATIVE_INT32, ncells * 8, sizeof(int32_t));
    const int32_t p = SYN_NX * SYN_NY, want[8] = { 0, 1, SYN_NX + 1, SYN_NX, p, p + 1, p + SYN_NX + 1, p + SYN_NX };
    x->s->cells_ok += c && memcmp(c, want, sizeof want) == 0 && c[8 * ncells - 1] == SYN_NX - 2 + SYN_NX * (SYN_NY - 1 + SYN_NY * (SYN_NZ - 1));
    free(c);
}

/* 1 if dataset dset exists in file and its shape is the declared one. */
static int dataset_as_declared(const char *file, const char *dset, const char *declared)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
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
    return "";
}

static void on_grid(xdmf_scan *x, const char **names, const char **values)
{
    const char *t = attr(names, values, "CollectionType");
    if (strcmp(t, "Temporal") == 0)
        x->s->collection++;
    else
        x->s->grids++;
    if (strncmp(t = attr(names, values, "Name"), "step_", 5) == 0) {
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
    if (strcmp(el, "Xdmf") == 0) {
        x->s->version3 = strcmp(attr(names, values, "Version"), "3.0") == 0;
    } else if (strcmp(el, "Grid") == 0) {
        on_grid(x, names, values);
    } else if (strcmp(el, "Time") == 0) {
        on_time(x, names, values);
    } else if (strcmp(el, "Topology") == 0) {
        char want[64];
        snprintf(want, sizeof want, "%d", (SYN_NX - 1) * (SYN_NY - 1) * (SYN_NZ - 1));
        x->s->topology_ok += strcmp(attr(names, values, "TopologyType"), "Hexahedron") == 0 &&
                             strcmp(attr(names, values, "NumberOfElements"), want) == 0;
    } else if (strcmp(el, "Attribute") == 0) {
        x->s->attributes++;
        snprintf(x->attr_name, sizeof x->attr_name, "%s", attr(names, values, "Name"));
    } else if (strcmp(el, "DataItem") == 0) {
        x->in_dataitem = strcmp(attr(names, values, "Format"), "HDF") == 0;
        snprintf(x->dims, sizeof x->dims, "%s", attr(names, values, "Dimensions"));
        x->text[0] = 0;
    }
}

static void on_text(GMarkupParseContext *ctx, const char *text, gsize len, gpointer data,
                    GError **error)
{
    xdmf_scan *x = data;
    if (x->in_dataitem && len < sizeof x->text - 1) {
        memcpy(x->text, text, len);
        x->text[len] = 0;
    }
}

/* "syn.h5:/lattice/xyz" or "syn.xdmf.hdf5:/cavity/step_3": relative file names,
 * the dataset must exist with the declared shape. */
static void on_reference(xdmf_scan *x)
{
    const char *colon = strchr(x->text, ':');
    x->s->refs++;
    if (!colon)
        return;
    size_t nf = (size_t)(colon - x->text);
    const char *file = nf == strlen(x->base) && !strncmp(x->text, x->base, nf) ? x->h5
                       : nf == strlen(x->data_base) && !strncmp(x->text, x->data_base, nf) ? x->data
                                                                                             : NULL;
    const char *dset = colon + 1;
    if (!file || !dataset_as_declared(file, dset, x->dims))
        return;
    x->s->refs_ok++;
    if (file == x->h5 && strcmp(dset, "/lattice/xyz") == 0)
        x->s->geometry_ok++;
    else if (file == x->data && strcmp(dset, "/cells") == 0)
        check_cells(x, file);
    else if (file == x->data && strcmp(x->attr_name, "cavity") == 0)
        check_cavity(x, file, dset);
    else if (file == x->data && *x->attr_name)
        check_field(x, file, dset);
}

static void on_end(GMarkupParseContext *ctx, const char *el, gpointer data, GError **error)
{
    xdmf_scan *x = data;
    x->depth--;
    if (strcmp(el, "DataItem") == 0 && x->in_dataitem) {
        on_reference(x);
        x->in_dataitem = 0;
    }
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
    xdmf_scan x = { .s = s, .h5 = h5, .base = slash ? slash + 1 : h5, .rd = bct_record_open(h5, NULL) };
    x.data = g_strdup_printf("%s.hdf5", xdmf);
    x.data_base = g_path_get_basename(x.data);
    GMarkupParser p = { on_start, on_end, on_text, NULL, NULL };
    GMarkupParseContext *ctx = g_markup_parse_context_new(&p, 0, &x, NULL);
    /* GMarkup does not take the <?xml?> prologue: skip to <Xdmf. */
    const char *root = strstr(text, "<Xdmf");
    s->parsed = x.rd && root && strncmp(text, "<?xml", 5) == 0 &&
                g_markup_parse_context_parse(ctx, root, -1, NULL) &&
                g_markup_parse_context_end_parse(ctx, NULL);
    bct_record_reader_close(x.rd);
    g_markup_parse_context_free(ctx);
    g_free(x.data);
    g_free(x.data_base);
    g_free(text);
}
