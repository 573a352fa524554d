/* data.c - reads and writes measured cavity series (data.h): CSV with a
 * header row and '#' comment lines, or HDF5 with one 1-D dataset per column
 * at the file's root. */
#include "data.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>
#include <hdf5_hl.h>

const char *const obs_column[OBS_N] = {"volume_cm3", "diam_x_mm", "diam_y_mm", "diam_z_mm",
                                       "centroid_x_mm", "centroid_y_mm", "centroid_z_mm"};
const char *const obs_unit[OBS_N] = {"cm^3", "mm", "mm", "mm", "mm", "mm", "mm"};
const char *const method_name[METHOD_N] = {"", "saline", "us", "ct", "mri"};

bct_data *bct_data_alloc(size_t n)
{
    bct_data *d = calloc(1, sizeof *d);
    if (!d)
        return NULL;
    size_t m = n ? n : 1;
    d->n = n;
    d->day = calloc(m, sizeof *d->day);
    d->y = malloc(m * sizeof *d->y);
    d->sd = malloc(m * sizeof *d->sd);
    d->method = calloc(m, sizeof *d->method);
    d->src_line = calloc(m, sizeof *d->src_line);
    if (!d->day || !d->y || !d->sd || !d->method || !d->src_line) {
        bct_data_destroy(d);
        return NULL;
    }
    for (size_t i = 0; i < m; i++)
        for (int o = 0; o < OBS_N; o++)
            d->y[i][o] = d->sd[i][o] = NAN;
    return d;
}

void bct_data_destroy(bct_data *d)
{
    if (!d)
        return;
    free(d->file), free(d->day), free(d->y), free(d->sd), free(d->method), free(d->src_line);
    free(d);
}

static int obs_index(const char *name)
{
    for (int o = 0; o < OBS_N; o++)
        if (!strcmp(name, obs_column[o]))
            return o;
    return -1;
}

static int method_index(const char *name)
{
    for (int m = 1; m < METHOD_N; m++)
        if (!strcmp(name, method_name[m]))
            return m;
    return -1;
}

/* ---- checks shared by both readers ---- */

/* A visit's values: physical ranges, positive uncertainties. */
static int check_visit(const bct_data *d, size_t i, const char *where, bct_error *err)
{
    if (!isfinite(d->day[i]) || d->day[i] < 0)
        return bct_error_set(err, "%s: day = %g must be a number >= 0", where, d->day[i]);
    if (d->day[i] > BCT_DATA_MAX_DAY)
        return bct_error_set(err, "%s: day = %g is beyond %g (ten years of follow-up, the largest day read)",
                             where, d->day[i], (double)BCT_DATA_MAX_DAY);
    if (i > 0 && !(d->day[i] > d->day[i - 1]))
        return bct_error_set(err, "%s: day %g is not after the previous visit's day %g (days must increase)",
                             where, d->day[i], d->day[i - 1]);
    for (int o = 0; o < OBS_N; o++) {
        double y = d->y[i][o], s = d->sd[i][o];
        if (o <= OBS_DZ && !isnan(y) && !(y >= 0 && isfinite(y)))
            return bct_error_set(err, "%s: %s = %g must be >= 0", where, obs_column[o], y);
        if (o > OBS_DZ && !isnan(y) && !isfinite(y))
            return bct_error_set(err, "%s: %s is not finite", where, obs_column[o]);
        if (!isnan(s) && !(s > 0 && isfinite(s)))
            return bct_error_set(err, "%s: sd_%s = %g must be > 0", where, obs_column[o], s);
        if (!isnan(s) && isnan(y))
            return bct_error_set(err, "%s: sd_%s given without %s", where, obs_column[o], obs_column[o]);
    }
    return 0;
}

static int finish(bct_data *d, const char *path, bct_error *err)
{
    if (d->n == 0)
        return bct_error_set(err, "%s: no visits", path);
    for (size_t i = 0; i < d->n; i++)
        for (int o = 0; o < OBS_N; o++)
            if (!isnan(d->y[i][o]))
                d->has[o] = 1;
    if (!d->has[OBS_VOLUME] && !(d->has[OBS_DX] && d->has[OBS_DY] && d->has[OBS_DZ]))
        return bct_error_set(err, "%s: needs volume_cm3 or all three diam_*_mm", path);
    if (isnan(d->y[0][OBS_VOLUME]) && (isnan(d->y[0][OBS_DX]) || isnan(d->y[0][OBS_DY]) || isnan(d->y[0][OBS_DZ])))
        return bct_error_set(err, "%s: the first visit (line %d) must give the volume or the three diameters "
                             "(the model's initial cavity comes from it)", path, d->src_line[0]);
    d->file = strdup(path);
    return d->file ? 0 : bct_error_set(err, "%s: out of memory", path);
}

/* ---- CSV ---- */

enum { COL_IGNORED = -1, COL_DAY = 100, COL_METHOD = 101, COL_SD = 200 };

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    char *e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n'))
        *--e = 0;
    return s;
}

/* Splits line at commas in place; returns the number of fields (<= max). */
static int split(char *line, char **f, int max)
{
    int n = 0;
    char *p = line;
    for (;;) {
        char *c = strchr(p, ',');
        if (c)
            *c = 0;
        if (n < max)
            f[n] = trim(p);
        n++;
        if (!c)
            break;
        p = c + 1;
    }
    return n;
}

static int header_columns(char **f, int nf, int *col, const char *where, bct_error *err)
{
    int seen_day = 0;
    for (int c = 0; c < nf; c++) {
        int o;
        if (!strcmp(f[c], "day"))
            col[c] = COL_DAY, seen_day = 1;
        else if (!strcmp(f[c], "method"))
            col[c] = COL_METHOD;
        else if ((o = obs_index(f[c])) >= 0)
            col[c] = o;
        else if (!strncmp(f[c], "sd_", 3) && (o = obs_index(f[c] + 3)) >= 0)
            col[c] = COL_SD + o;
        else if (!strncmp(f[c], "sd_", 3))
            return bct_error_set(err, "%s: column %s: no such measured column (%s)", where, f[c], f[c] + 3);
        else
            col[c] = COL_IGNORED; /* e.g. the thesis' derived radius_cm */
        for (int b = 0; b < c; b++)
            if (col[c] != COL_IGNORED && col[b] == col[c])
                return bct_error_set(err, "%s: column %s appears twice", where, f[c]);
    }
    return seen_day ? 0 : bct_error_set(err, "%s: the header has no `day` column", where);
}

/* 0: a number; -1: not one; -2: nan or an infinity, which strtod reads but
 * which would pass for "not measured" (NaN) or wreck chi^2 (inf). */
static int parse_number(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    if (end == s || *end)
        return -1;
    if (!isfinite(*v))
        return -2;
    return errno ? -1 : 0;
}

/* The header name of a column code, for messages. */
static const char *col_name(int col, char *buf, size_t n)
{
    if (col == COL_DAY)
        return "day";
    snprintf(buf, n, "%s%s", col >= COL_SD ? "sd_" : "", obs_column[col >= COL_SD ? col - COL_SD : col]);
    return buf;
}

static int parse_row(bct_data *d, size_t i, char **f, int nf, const int *col, const char *where,
                     bct_error *err)
{
    d->day[i] = NAN;
    for (int c = 0; c < nf; c++) {
        double v = NAN;
        if (col[c] == COL_IGNORED)
            continue;
        if (col[c] == COL_METHOD) {
            if (*f[c] && (d->method[i] = method_index(f[c])) < 0)
                return bct_error_set(err, "%s: method `%s` is not saline, us, ct or mri", where, f[c]);
            continue;
        }
        int bad = *f[c] ? parse_number(f[c], &v) : 0;
        char name[64];
        if (bad == -2)
            return bct_error_set(err, "%s: %s = `%s` is not a finite number (an empty cell means not measured)",
                                 where, col_name(col[c], name, sizeof name), f[c]);
        if (bad)
            return bct_error_set(err, "%s: field %d (`%s`) is not a number", where, c + 1, f[c]);
        if (col[c] == COL_DAY)
            d->day[i] = v;
        else if (col[c] >= COL_SD)
            d->sd[i][col[c] - COL_SD] = v;
        else
            d->y[i][col[c]] = v;
    }
    if (isnan(d->day[i]))
        return bct_error_set(err, "%s: no day", where);
    return check_visit(d, i, where, err);
}

enum { MAX_COLS = 64 };

/* Reads every line into memory first (measured series are short). getline,
 * not a fixed buffer: the tail of a long comment line became a visit. */
static int read_lines(FILE *fp, char ***lines, size_t *n)
{
    size_t cap = 0, len = 0;
    char *buf = NULL;
    *lines = NULL, *n = 0;
    while (getline(&buf, &len, fp) >= 0) {
        if (*n == cap) {
            char **l = realloc(*lines, (cap = cap ? 2 * cap : 64) * sizeof *l);
            if (!l)
                break;
            *lines = l;
        }
        if (!((*lines)[(*n)++] = strdup(buf)))
            break;
    }
    free(buf);
    return feof(fp) && !ferror(fp) ? 0 : -1;
}

static void free_lines(char **lines, size_t n)
{
    for (size_t i = 0; i < n; i++)
        free(lines[i]);
    free(lines);
}

static int parse_csv(bct_data **out, char **lines, size_t nl, const char *path, bct_error *err)
{
    char *f[MAX_COLS], where[1200];
    int col[MAX_COLS], ncol = -1;
    size_t nrow = 0, i = 0;
    for (size_t l = 0; l < nl; l++) {
        char *t = trim(lines[l]);
        nrow += *t && *t != '#';
    }
    bct_data *d = *out = bct_data_alloc(nrow ? nrow - 1 : 0);
    if (!d)
        return bct_error_set(err, "%s: out of memory", path);
    for (size_t l = 0; l < nl; l++) {
        char *t = lines[l];
        if (!*t || *t == '#')
            continue;
        snprintf(where, sizeof where, "%s:%zu", path, l + 1);
        int nf = split(t, f, MAX_COLS);
        if (nf > MAX_COLS)
            return bct_error_set(err, "%s: more than %d columns", where, MAX_COLS);
        if (ncol < 0) {
            if (header_columns(f, nf, col, where, err))
                return -1;
            ncol = nf;
            continue;
        }
        if (nf != ncol)
            return bct_error_set(err, "%s: %d fields, the header has %d", where, nf, ncol);
        d->src_line[i] = (int)(l + 1);
        if (parse_row(d, i++, f, nf, col, where, err))
            return -1;
    }
    if (ncol < 0)
        return bct_error_set(err, "%s: no header line (day,volume_cm3,...)", path);
    return finish(d, path, err);
}

bct_data *bct_data_read_csv(const char *path, bct_error *err)
{
    FILE *fp = fopen(path, "r");
    if (!fp) {
        bct_error_set(err, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    char **lines;
    size_t nl;
    bct_data *d = NULL;
    errno = 0;
    int rc = read_lines(fp, &lines, &nl);
    fclose(fp);
    if (rc)
        bct_error_set(err, "%s: cannot read: %s", path, errno ? strerror(errno) : "out of memory");
    else
        rc = parse_csv(&d, lines, nl, path, err);
    free_lines(lines, nl);
    if (rc) {
        bct_data_destroy(d);
        return NULL;
    }
    return d;
}

/* ---- HDF5: /day and any of the CSV columns as 1-D datasets of one length;
 * numbers as any numeric type (NaN = not measured), /method as strings ---- */

static int h5_read_column(hid_t f, const char *name, size_t n, double *dst, size_t stride,
                          const char *path, bct_error *err)
{
    int rank;
    hsize_t dims[2];
    H5T_class_t cls;
    size_t sz;
    if (H5LTget_dataset_ndims(f, name, &rank) < 0 || rank != 1 ||
        H5LTget_dataset_info(f, name, dims, &cls, &sz) < 0)
        return bct_error_set(err, "%s: dataset /%s must be 1-D", path, name);
    if (cls != H5T_FLOAT && cls != H5T_INTEGER)
        return bct_error_set(err, "%s: dataset /%s is not numeric", path, name);
    if (dims[0] != n)
        return bct_error_set(err, "%s: dataset /%s has %llu rows, /day has %zu", path, name,
                             (unsigned long long)dims[0], n);
    double *tmp = malloc((n ? n : 1) * sizeof *tmp);
    if (!tmp || H5LTread_dataset_double(f, name, tmp) < 0) {
        free(tmp);
        return bct_error_set(err, "%s: cannot read dataset /%s", path, name);
    }
    for (size_t i = 0; i < n; i++)
        dst[i * stride] = tmp[i];
    free(tmp);
    return 0;
}

static int h5_read_method(hid_t f, bct_data *d, const char *path, bct_error *err)
{
    hid_t ds = H5Dopen2(f, "method", H5P_DEFAULT), ft = ds < 0 ? -1 : H5Dget_type(ds);
    hid_t sp = ds < 0 ? -1 : H5Dget_space(ds);
    int ok = ds >= 0 && ft >= 0 && H5Tget_class(ft) == H5T_STRING && H5Sget_simple_extent_ndims(sp) == 1 &&
             (size_t)H5Sget_simple_extent_npoints(sp) == d->n;
    char **s = ok ? calloc(d->n, sizeof *s) : NULL;
    hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, H5T_VARIABLE);
    if (ok && (!s || !H5Tis_variable_str(ft) || H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, s) < 0))
        ok = 0;
    for (size_t i = 0; ok && i < d->n; i++)
        if (*s[i] && (d->method[i] = method_index(s[i])) < 0) {
            bct_error_set(err, "%s: /method row %zu: `%s` is not saline, us, ct or mri", path, i + 1, s[i]);
            ok = -1;
        }
    if (s && ok != 0)
        H5Dvlen_reclaim(mt, sp, H5P_DEFAULT, s);
    free(s);
    H5Tclose(mt);
    if (sp >= 0)
        H5Sclose(sp);
    if (ft >= 0)
        H5Tclose(ft);
    if (ds >= 0)
        H5Dclose(ds);
    if (ok == 0)
        return bct_error_set(err, "%s: /method must be a 1-D variable-length string dataset with one row per day",
                             path);
    return ok < 0 ? -1 : 0;
}

static int h5_fill(hid_t f, bct_data **out, const char *path, bct_error *err)
{
    hsize_t dims[1];
    H5T_class_t cls;
    size_t sz;
    int rank;
    if (!H5LTfind_dataset(f, "day") || H5LTget_dataset_ndims(f, "day", &rank) < 0 || rank != 1 ||
        H5LTget_dataset_info(f, "day", dims, &cls, &sz) < 0)
        return bct_error_set(err, "%s: no 1-D dataset /day", path);
    bct_data *d = *out = bct_data_alloc((size_t)dims[0]);
    if (!d)
        return bct_error_set(err, "%s: out of memory", path);
    if (h5_read_column(f, "day", d->n, d->day, 1, path, err))
        return -1;
    char name[64];
    for (int o = 0; o < OBS_N; o++) {
        if (H5LTfind_dataset(f, obs_column[o]) &&
            h5_read_column(f, obs_column[o], d->n, &d->y[0][o], OBS_N, path, err))
            return -1;
        snprintf(name, sizeof name, "sd_%s", obs_column[o]);
        if (H5LTfind_dataset(f, name) && h5_read_column(f, name, d->n, &d->sd[0][o], OBS_N, path, err))
            return -1;
    }
    if (H5LTfind_dataset(f, "method") && h5_read_method(f, d, path, err))
        return -1;
    char where[1200];
    for (size_t i = 0; i < d->n; i++) {
        d->src_line[i] = (int)i + 1;
        snprintf(where, sizeof where, "%s: row %zu", path, i + 1);
        if (check_visit(d, i, where, err))
            return -1;
    }
    return finish(d, path, err);
}

bct_data *bct_data_read_h5(const char *path, bct_error *err)
{
    bct_data *d = NULL;
    H5E_auto2_t fn;
    void *data;
    H5Eget_auto2(H5E_DEFAULT, &fn, &data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    int rc = f < 0 ? bct_error_set(err, "%s: cannot open as HDF5", path) : h5_fill(f, &d, path, err);
    if (f >= 0)
        H5Fclose(f);
    H5Eset_auto2(H5E_DEFAULT, fn, data);
    if (rc) {
        bct_data_destroy(d);
        return NULL;
    }
    return d;
}

static int ends_with(const char *s, const char *t)
{
    size_t a = strlen(s), b = strlen(t);
    return a >= b && !strcmp(s + a - b, t);
}

bct_data *bct_data_read(const char *path, bct_error *err)
{
    if (ends_with(path, ".h5") || ends_with(path, ".hdf5"))
        return bct_data_read_h5(path, err);
    return bct_data_read_csv(path, err);
}

/* ---- writers ---- */

static int any_method(const bct_data *d)
{
    for (size_t i = 0; i < d->n; i++)
        if (d->method[i])
            return 1;
    return 0;
}

int bct_data_write_csv(const bct_data *d, const char *path, const char *comment, bct_error *err)
{
    FILE *fp = fopen(path, "w");
    if (!fp)
        return bct_error_set(err, "%s: cannot write: %s", path, strerror(errno));
    if (comment)
        fprintf(fp, "# %s\n", comment);
    int sd[OBS_N] = {0};
    for (size_t i = 0; i < d->n; i++)
        for (int o = 0; o < OBS_N; o++)
            sd[o] |= !isnan(d->sd[i][o]);
    fprintf(fp, "day");
    for (int o = 0; o < OBS_N; o++) {
        if (d->has[o])
            fprintf(fp, ",%s", obs_column[o]);
        if (d->has[o] && sd[o])
            fprintf(fp, ",sd_%s", obs_column[o]);
    }
    fprintf(fp, any_method(d) ? ",method\n" : "\n");
    for (size_t i = 0; i < d->n; i++) {
        fprintf(fp, "%.10g", d->day[i]);
        for (int o = 0; o < OBS_N; o++) {
            if (d->has[o])
                isnan(d->y[i][o]) ? fprintf(fp, ",") : fprintf(fp, ",%.6g", d->y[i][o]);
            if (d->has[o] && sd[o])
                isnan(d->sd[i][o]) ? fprintf(fp, ",") : fprintf(fp, ",%.6g", d->sd[i][o]);
        }
        fprintf(fp, any_method(d) ? ",%s\n" : "\n", method_name[d->method[i]]);
    }
    return fclose(fp) ? bct_error_set(err, "%s: write failed", path) : 0;
}

int bct_data_write_h5(const bct_data *d, const char *path, bct_error *err)
{
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0)
        return bct_error_set(err, "%s: cannot create", path);
    hsize_t n = d->n;
    double *col = malloc((d->n ? d->n : 1) * sizeof *col);
    int bad = !col || H5LTmake_dataset_double(f, "day", 1, &n, d->day) < 0;
    for (int o = 0; o < OBS_N && !bad; o++) {
        if (!d->has[o])
            continue;
        for (size_t i = 0; i < d->n; i++)
            col[i] = d->y[i][o];
        bad |= H5LTmake_dataset_double(f, obs_column[o], 1, &n, col) < 0;
        int any_sd = 0;
        for (size_t i = 0; i < d->n; i++)
            any_sd |= !isnan(col[i] = d->sd[i][o]);
        char name[64];
        snprintf(name, sizeof name, "sd_%s", obs_column[o]);
        if (any_sd)
            bad |= H5LTmake_dataset_double(f, name, 1, &n, col) < 0;
    }
    if (!bad && any_method(d)) {
        const char **s = malloc(d->n * sizeof *s);
        hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate_simple(1, &n, NULL);
        H5Tset_size(t, H5T_VARIABLE);
        for (size_t i = 0; s && i < d->n; i++)
            s[i] = method_name[d->method[i]];
        hid_t ds = H5Dcreate2(f, "method", t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        bad |= !s || ds < 0 || H5Dwrite(ds, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, s) < 0;
        if (ds >= 0)
            H5Dclose(ds);
        H5Sclose(sp), H5Tclose(t), free(s);
    }
    free(col);
    H5Fclose(f);
    return bad ? bct_error_set(err, "%s: HDF5 write failed", path) : 0;
}
