/* cloud.c - reading and writing point clouds (see cloud.h). PLY follows
 * Paul Bourke's format description (the one Stanford's and every scanner's
 * tools write): a text header of elements and typed properties, then the
 * data as text or binary. */
#include "cloud.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot_axes.h"

bct_cloud *bct_cloud_create(size_t n)
{
    bct_cloud *c = calloc(1, sizeof *c);
    if (!c || !(c->xyz = calloc(3 * (n ? n : 1), sizeof *c->xyz))) {
        free(c);
        return NULL;
    }
    c->n = n;
    return c;
}

void bct_cloud_destroy(bct_cloud *c)
{
    if (c)
        free(c->xyz);
    free(c);
}

/* ---- PLY header ---------------------------------------------------------- */

enum { PLY_ASCII, PLY_LE, PLY_BE };
#define PLY_MAXPROP 64

typedef struct ply_elem {
    char   name[64];
    long   count;
    int    nprop, has_list;
    int    size[PLY_MAXPROP];   /* bytes of each scalar property */
    int    is_float[PLY_MAXPROP], is_signed[PLY_MAXPROP];
    int    xyz[3];              /* index of x, y, z among the properties, -1 */
} ply_elem;

typedef struct ply_header {
    int      format;
    int      nelem, vertex;     /* index of the vertex element */
    ply_elem elem[16];
    int      lines;
} ply_header;

/* Size and kind of a PLY scalar type name; 0 for an unknown name. */
static int ply_type(const char *t, int *is_float, int *is_signed)
{
    static const struct { const char *name; int size, fl, sg; } types[] = {
        {"char", 1, 0, 1},  {"uchar", 1, 0, 0},  {"short", 2, 0, 1},   {"ushort", 2, 0, 0},
        {"int", 4, 0, 1},   {"uint", 4, 0, 0},   {"float", 4, 1, 1},   {"double", 8, 1, 1},
        {"int8", 1, 0, 1},  {"uint8", 1, 0, 0},  {"int16", 2, 0, 1},   {"uint16", 2, 0, 0},
        {"int32", 4, 0, 1}, {"uint32", 4, 0, 0}, {"float32", 4, 1, 1}, {"float64", 8, 1, 1},
    };
    for (size_t i = 0; i < sizeof types / sizeof *types; i++)
        if (!strcmp(t, types[i].name)) {
            *is_float = types[i].fl, *is_signed = types[i].sg;
            return types[i].size;
        }
    return 0;
}

/* One header line into h; -1 with a message naming file and line. */
static int ply_header_line(ply_header *h, char *line, const char *path, bct_error *err)
{
    char a[64] = "", b[64] = "", c[64] = "", d[64] = "", e[64] = "";
    int nw = sscanf(line, "%63s %63s %63s %63s %63s", a, b, c, d, e);
    ply_elem *el = h->nelem ? &h->elem[h->nelem - 1] : NULL;
    if (nw <= 0 || !strcmp(a, "comment") || !strcmp(a, "obj_info"))
        return 0;
    if (!strcmp(a, "format")) {
        h->format = !strcmp(b, "ascii") ? PLY_ASCII : !strcmp(b, "binary_little_endian") ? PLY_LE
                  : !strcmp(b, "binary_big_endian") ? PLY_BE : -1;
        return h->format < 0 ? bct_error_set(err, "%s:%d: unknown PLY format '%s'", path, h->lines, b) : 0;
    }
    if (!strcmp(a, "element")) {
        char *end;
        if (h->nelem == 16)
            return bct_error_set(err, "%s:%d: more than 16 PLY elements", path, h->lines);
        el = &h->elem[h->nelem++];
        memset(el, 0, sizeof *el);
        snprintf(el->name, sizeof el->name, "%s", b);
        el->count = strtol(c, &end, 10);
        el->xyz[0] = el->xyz[1] = el->xyz[2] = -1;
        if (nw < 3 || *end || el->count < 0)
            return bct_error_set(err, "%s:%d: bad element line '%s'", path, h->lines, line);
        if (!strcmp(b, "vertex"))
            h->vertex = h->nelem - 1;
        return 0;
    }
    if (!strcmp(a, "property")) {
        if (!el)
            return bct_error_set(err, "%s:%d: property before any element", path, h->lines);
        if (!strcmp(b, "list")) {
            el->has_list = 1;
            return 0;
        }
        if (el->nprop == PLY_MAXPROP)
            return bct_error_set(err, "%s:%d: more than %d properties", path, h->lines, PLY_MAXPROP);
        int k = el->nprop++;
        if (!(el->size[k] = ply_type(b, &el->is_float[k], &el->is_signed[k])))
            return bct_error_set(err, "%s:%d: unknown PLY type '%s'", path, h->lines, b);
        for (int ax = 0; ax < 3; ax++)
            if (!strcmp(c, (const char *[]){"x", "y", "z"}[ax]))
                el->xyz[ax] = k;
        return 0;
    }
    return bct_error_set(err, "%s:%d: unexpected PLY header line '%s'", path, h->lines, line);
}

/* The header up to end_header; the vertex element must have x, y, z and no
 * list, and in binary no element before it may have a list (its size would
 * be unknown without reading it). */
static int ply_read_header(FILE *f, ply_header *h, const char *path, bct_error *err)
{
    char line[1024];
    memset(h, 0, sizeof *h);
    h->vertex = -1;
    while (fgets(line, sizeof line, f)) {
        h->lines++;
        line[strcspn(line, "\r\n")] = 0;
        if (h->lines == 1) {
            if (strcmp(line, "ply"))
                return bct_error_set(err, "%s:1: not a PLY file", path);
            continue;
        }
        if (!strcmp(line, "end_header")) {
            if (h->vertex < 0)
                return bct_error_set(err, "%s: PLY without a vertex element", path);
            ply_elem *v = &h->elem[h->vertex];
            if (v->xyz[0] < 0 || v->xyz[1] < 0 || v->xyz[2] < 0 || v->has_list)
                return bct_error_set(err, "%s: the PLY vertex element lacks x, y or z", path);
            for (int e = 0; e < h->vertex; e++)
                if (h->format != PLY_ASCII && h->elem[e].has_list)
                    return bct_error_set(err, "%s: binary PLY with element '%s' (with a list) before the vertices",
                                         path, h->elem[e].name);
            return 0;
        }
        if (ply_header_line(h, line, path, err))
            return -1;
    }
    return bct_error_set(err, "%s: PLY header without end_header", path);
}

/* ---- PLY data ------------------------------------------------------------ */

static double ply_scalar(const unsigned char *p, int size, int fl, int sg, int swap)
{
    unsigned char b[8];
    for (int i = 0; i < size; i++)
        b[i] = swap ? p[size - 1 - i] : p[i];
    if (fl)
        return size == 4 ? (double)*(float *)(void *)b : *(double *)(void *)b;
    uint64_t u = 0;
    memcpy(&u, b, (size_t)size);
    if (sg && size < 8 && (u >> (8 * size - 1)) & 1)
        u |= ~(uint64_t)0 << (8 * size);
    return sg ? (double)(int64_t)u : (double)u;
}

static int host_little(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one;
}

static int ply_read_binary(FILE *f, const ply_header *h, bct_cloud *c, const char *path, bct_error *err)
{
    int swap = (h->format == PLY_LE) != host_little();
    for (int e = 0; e < h->vertex; e++) { /* skip what comes before */
        long rec = 0;
        for (int k = 0; k < h->elem[e].nprop; k++)
            rec += h->elem[e].size[k];
        if (fseek(f, rec * h->elem[e].count, SEEK_CUR))
            return bct_error_set(err, "%s: truncated in element '%s'", path, h->elem[e].name);
    }
    const ply_elem *v = &h->elem[h->vertex];
    int off[PLY_MAXPROP], rec = 0;
    for (int k = 0; k < v->nprop; k++)
        off[k] = rec, rec += v->size[k];
    unsigned char buf[PLY_MAXPROP * 8];
    for (size_t i = 0; i < c->n; i++) {
        if (fread(buf, (size_t)rec, 1, f) != 1)
            return bct_error_set(err, "%s: truncated at vertex %zu of %zu", path, i, c->n);
        for (int ax = 0; ax < 3; ax++) {
            int k = v->xyz[ax];
            c->xyz[3 * i + ax] = ply_scalar(buf + off[k], v->size[k], v->is_float[k], v->is_signed[k], swap);
        }
    }
    return 0;
}

/* ASCII: one element per line; the elements before the vertices skipped
 * line by line. */
static int ply_read_ascii(FILE *f, const ply_header *h, bct_cloud *c, const char *path, bct_error *err)
{
    char line[4096];
    int lineno = h->lines;
    for (int e = 0; e < h->vertex; e++)
        for (long i = 0; i < h->elem[e].count; i++, lineno++)
            if (!fgets(line, sizeof line, f))
                return bct_error_set(err, "%s:%d: truncated in element '%s'", path, lineno + 1, h->elem[e].name);
    const ply_elem *v = &h->elem[h->vertex];
    for (size_t i = 0; i < c->n; i++) {
        if (!fgets(line, sizeof line, f))
            return bct_error_set(err, "%s:%d: truncated at vertex %zu of %zu", path, lineno + 1, i, c->n);
        lineno++;
        char *p = line, *end;
        for (int k = 0; k < v->nprop; k++, p = end) {
            double x = strtod(p, &end);
            if (end == p || !isfinite(x))
                return bct_error_set(err, "%s:%d: vertex %zu: property %d is not a number", path, lineno, i, k);
            for (int ax = 0; ax < 3; ax++)
                if (v->xyz[ax] == k)
                    c->xyz[3 * i + ax] = x;
        }
    }
    return 0;
}

static bct_cloud *read_ply(FILE *f, const char *path, bct_error *err)
{
    ply_header h;
    if (ply_read_header(f, &h, path, err))
        return NULL;
    bct_cloud *c = bct_cloud_create((size_t)h.elem[h.vertex].count);
    if (!c) {
        bct_error_set(err, "%s: out of memory for %ld points", path, h.elem[h.vertex].count);
        return NULL;
    }
    int rc = h.format == PLY_ASCII ? ply_read_ascii(f, &h, c, path, err) : ply_read_binary(f, &h, c, path, err);
    for (size_t i = 0; rc == 0 && i < 3 * c->n; i++)
        if (!isfinite(c->xyz[i]))
            rc = bct_error_set(err, "%s: vertex %zu has a coordinate that is not finite", path, i / 3);
    if (rc) {
        bct_cloud_destroy(c);
        return NULL;
    }
    return c;
}

/* ---- XYZ text ------------------------------------------------------------ */

static bct_cloud *read_xyz(FILE *f, const char *path, bct_error *err)
{
    size_t cap = 1024, n = 0;
    double *xyz = malloc(3 * cap * sizeof *xyz);
    char *line = NULL;
    size_t len = 0;
    int lineno = 0;
    while (xyz && getline(&line, &len, f) > 0) {
        lineno++;
        char *p = line + strspn(line, " \t\r\n");
        if (!*p || *p == '#')
            continue;
        double v[3];
        char *end;
        for (int ax = 0; ax < 3; ax++, p = end + strspn(end, " \t,")) {
            v[ax] = strtod(p, &end);
            if (end == p || !isfinite(v[ax])) {
                bct_error_set(err, "%s:%d: expected x y z (mm), column %d is not a number", path, lineno, ax + 1);
                free(line), free(xyz);
                return NULL;
            }
        }
        if (n == cap) {
            double *g = realloc(xyz, 6 * cap * sizeof *xyz);
            if (!g)
                break;
            xyz = g, cap *= 2;
        }
        memcpy(xyz + 3 * n++, v, sizeof v);
    }
    free(line);
    bct_cloud *c = xyz ? bct_cloud_create(n) : NULL;
    if (!c) {
        free(xyz);
        bct_error_set(err, "%s: out of memory at line %d", path, lineno);
        return NULL;
    }
    memcpy(c->xyz, xyz, 3 * n * sizeof *xyz);
    free(xyz);
    return c;
}

bct_cloud *bct_cloud_read(const char *path, bct_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        bct_error_set(err, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    char magic[4] = "";
    size_t got = fread(magic, 1, 3, f);
    rewind(f);
    bct_cloud *c = got == 3 && !memcmp(magic, "ply", 3) ? read_ply(f, path, err) : read_xyz(f, path, err);
    fclose(f);
    return c;
}

/* ---- writing ------------------------------------------------------------- */

int bct_cloud_write_ply(const char *path, const bct_cloud *c, const double *value, double vmax,
                        const char *comment, bct_error *err)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return bct_error_set(err, "%s: cannot write: %s", path, strerror(errno));
    fprintf(f, "ply\nformat ascii 1.0\ncomment %s\nelement vertex %zu\n"
            "property float x\nproperty float y\nproperty float z\n", comment ? comment : "bct", c->n);
    if (value)
        fprintf(f, "property float signed_distance_mm\nproperty uchar red\nproperty uchar green\n"
                "property uchar blue\n");
    fprintf(f, "end_header\n");
    for (size_t i = 0; i < c->n; i++) {
        const double *x = c->xyz + 3 * i;
        fprintf(f, "%.9g %.9g %.9g", x[0], x[1], x[2]);
        if (value) {
            plot_rgb col = plot_diverging(0.5 + value[i] / (2 * vmax));
            fprintf(f, " %.9g %u %u %u", value[i], plot_byte(col.r), plot_byte(col.g), plot_byte(col.b));
        }
        fputc('\n', f);
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad)
        return bct_error_set(err, "%s: cannot write: %s", path, strerror(errno));
    return 0;
}
