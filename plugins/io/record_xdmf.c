/* record_xdmf.c - the XDMF (version 2) sidecar that lets ParaView open a
 * record's fields: a temporal collection with one grid per field step. The
 * grid is the HCP lattice as a curvilinear 3DSMesh of nz x ny x nx nodes at the
 * site positions of /lattice/xyz (eq. 3.1; neighbouring rows are shifted by r,
 * which only skews the hexahedra), so ParaView can slice and contour it; the
 * fields are node attributes read as hyperslabs of /fields/<name>. */
#include "record.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

static void put_geometry(FILE *f, const char *h5, const int d[3])
{
    size_t n = (size_t)d[0] * (size_t)d[1] * (size_t)d[2];
    fprintf(f, "      <Topology TopologyType=\"3DSMesh\" Dimensions=\"%d %d %d\"/>\n",
            d[2], d[1], d[0]);
    fprintf(f, "      <Geometry GeometryType=\"XYZ\">\n"
               "        <DataItem Dimensions=\"%zu 3\" NumberType=\"Float\" Precision=\"4\" "
               "Format=\"HDF\">", n);
    put_escaped(f, h5);
    fputs(":/lattice/xyz</DataItem>\n      </Geometry>\n", f);
}

static void put_attribute(FILE *f, const char *h5, const int d[3], int field, size_t slot,
                          size_t rows)
{
    const char *name = bct_record_field_names[field];
    fprintf(f, "      <Attribute Name=\"%s\" AttributeType=\"Scalar\" Center=\"Node\">\n"
               "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"%d %d %d\" "
               "Type=\"HyperSlab\">\n", name, d[2], d[1], d[0]);
    fprintf(f, "          <DataItem Dimensions=\"3 4\" Format=\"XML\">%zu 0 0 0 1 1 1 1 1 %d %d %d"
               "</DataItem>\n", slot, d[2], d[1], d[0]);
    fprintf(f, "          <DataItem Dimensions=\"%zu %d %d %d\" NumberType=\"Float\" "
               "Precision=\"4\" Format=\"HDF\">", rows, d[2], d[1], d[0]);
    put_escaped(f, h5);
    fprintf(f, ":/fields/%s</DataItem>\n        </DataItem>\n      </Attribute>\n", name);
}

/* Rows of each field dataset: one past the largest slot referenced. */
static void field_rows(size_t nsteps, const size_t *const slot[BCT_FIELDS], size_t rows[BCT_FIELDS])
{
    for (int fl = 0; fl < BCT_FIELDS; fl++) {
        rows[fl] = 0;
        for (size_t s = 0; s < nsteps; s++)
            if (slot[fl][s] != (size_t)-1 && slot[fl][s] + 1 > rows[fl])
                rows[fl] = slot[fl][s] + 1;
    }
}

static void put_document(FILE *f, const char *h5, const int dims[3], size_t nsteps,
                         const int32_t *steps, const double *times,
                         const size_t *const slot[BCT_FIELDS])
{
    size_t rows[BCT_FIELDS];
    field_rows(nsteps, slot, rows);
    fputs("<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
          "<Xdmf Version=\"2.0\">\n  <Domain>\n"
          "    <Grid Name=\"record\" GridType=\"Collection\" CollectionType=\"Temporal\">\n", f);
    /* With no field yet, one grid at t = 0 still shows the lattice. */
    size_t n = nsteps ? nsteps : 1;
    for (size_t s = 0; s < n; s++) {
        fprintf(f, "    <Grid Name=\"step_%d\" GridType=\"Uniform\">\n"
                   "      <Time Value=\"%.17g\"/>\n",
                nsteps ? (int)steps[s] : 0, nsteps ? times[s] : 0.0);
        put_geometry(f, h5, dims);
        for (int fl = 0; nsteps && fl < BCT_FIELDS; fl++)
            if (slot[fl][s] != (size_t)-1)
                put_attribute(f, h5, dims, fl, slot[fl][s], rows[fl]);
        fputs("    </Grid>\n", f);
    }
    fputs("    </Grid>\n  </Domain>\n</Xdmf>\n", f);
}

int bct_record_write_xdmf(const char *xdmf_path, const char *h5_path, const int dims[3],
                          size_t nsteps, const int32_t *steps, const double *times,
                          const size_t *const slot[BCT_FIELDS], bct_error *err)
{
    size_t len = strlen(xdmf_path) + 8;
    char *tmp = malloc(len);
    if (!tmp)
        return bct_error_set(err, "%s: out of memory", xdmf_path);
    snprintf(tmp, len, "%s.tmp", xdmf_path);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        bct_error_set(err, "%s: cannot write the XDMF sidecar: %m", tmp);
        free(tmp);
        return -1;
    }
    put_document(f, base_name(h5_path), dims, nsteps, steps, times, slot);
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    /* Rename so a reader never sees a half-written sidecar. */
    if (bad || rename(tmp, xdmf_path) != 0) {
        bct_error_set(err, "%s: cannot write the XDMF sidecar: %m", xdmf_path);
        remove(tmp);
        free(tmp);
        return -1;
    }
    free(tmp);
    return 0;
}
