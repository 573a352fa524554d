/* fe_mesh.c - label volumes (phantom, HDF5) and their Kuhn tetrahedral mesh. */
#include "fe_mesh.h"

#include <hdf5.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

fe_labels *fe_labels_create(const int n[3], const double h_mm[3], const double origin_mm[3])
{
    if (n[0] < 1 || n[1] < 1 || n[2] < 1 || !(h_mm[0] > 0 && h_mm[1] > 0 && h_mm[2] > 0))
        return NULL;
    fe_labels *L = calloc(1, sizeof *L);
    if (!L)
        return NULL;
    for (int a = 0; a < 3; a++)
        L->n[a] = n[a], L->h_mm[a] = h_mm[a], L->origin_mm[a] = origin_mm ? origin_mm[a] : 0;
    L->v = calloc((size_t)n[0] * n[1] * n[2], 1);
    if (!L->v) {
        free(L);
        return NULL;
    }
    return L;
}

void fe_labels_destroy(fe_labels *L)
{
    if (!L)
        return;
    free(L->v);
    free(L);
}

static size_t vox(const int n[3], int i, int j, int k)
{
    return (size_t)i + (size_t)n[0] * ((size_t)j + (size_t)n[1] * (size_t)k);
}

static double ell2(const double x[3], const double s[3])
{
    return (x[0] / s[0]) * (x[0] / s[0]) + (x[1] / s[1]) * (x[1] / s[1]) + (x[2] / s[2]) * (x[2] / s[2]);
}

/* 1 when voxel (i,j,k) is tissue and one of its faces borders air (not the
 * muscle behind the chest wall): the outermost tissue layer. */
static int borders_air(const fe_labels *L, int i, int j, int k)
{
    static const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int f = 0; f < 6; f++) {
        int a = i + d[f][0], b = j + d[f][1], c = k + d[f][2];
        if (a < 0 || b < 0 || c < 0 || a >= L->n[0] || b >= L->n[1] || c >= L->n[2])
            return 1;
        if (L->v[vox(L->n, a, b, c)] == FE_AIR)
            return 1;
    }
    return 0;
}

static void phantom_tissue(fe_labels *L, const fe_phantom *ph)
{
    const double *s = ph->semi_mm;
    double inner[3], gl[3];
    for (int a = 0; a < 3; a++) {
        inner[a] = fmax(s[a] - ph->skin_mm, 1e-9);
        gl[a] = s[a] * ph->gland_fraction;
    }
    for (int k = 0; k < L->n[2]; k++)
        for (int j = 0; j < L->n[1]; j++)
            for (int i = 0; i < L->n[0]; i++) {
                double x[3] = {L->origin_mm[0] + (i + 0.5) * L->h_mm[0], L->origin_mm[1] + (j + 0.5) * L->h_mm[1],
                               L->origin_mm[2] + (k + 0.5) * L->h_mm[2]};
                uint8_t lab = FE_AIR;
                if (x[1] < 0) {
                    double foot[3] = {x[0], 0, x[2]};
                    lab = ell2(foot, s) < 1 ? FE_MUSCLE : FE_AIR;
                } else if (ell2(x, s) < 1) {
                    lab = ell2(x, inner) >= 1 ? FE_SKIN : ell2(x, gl) < 1 ? FE_GLAND : FE_FAT;
                }
                L->v[vox(L->n, i, j, k)] = lab;
            }
}

fe_labels *fe_labels_phantom(const fe_phantom *ph, double *skin_scale, bct_error *err)
{
    double h = ph->voxel_mm;
    if (!(h > 0) || !(ph->semi_mm[0] > 2 * h && ph->semi_mm[1] > 2 * h && ph->semi_mm[2] > 2 * h))
        return bct_error_set(err, "phantom: semi-axes (%g, %g, %g) mm must exceed two voxels of %g mm",
                             ph->semi_mm[0], ph->semi_mm[1], ph->semi_mm[2], h), NULL;
    int n[3] = {2 * (int)ceil(ph->semi_mm[0] / h), 1 + (int)ceil(ph->semi_mm[1] / h), 2 * (int)ceil(ph->semi_mm[2] / h)};
    double hh[3] = {h, h, h}, org[3] = {-0.5 * n[0] * h, -h, -0.5 * n[2] * h};
    fe_labels *L = fe_labels_create(n, hh, org);
    if (!L)
        return bct_error_set(err, "phantom: out of memory for %dx%dx%d voxels", n[0], n[1], n[2]), NULL;
    phantom_tissue(L, ph);
    /* The outermost tissue voxels are skin whatever their depth. */
    for (int k = 0; k < n[2]; k++)
        for (int j = 1; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                uint8_t *v = &L->v[vox(n, i, j, k)];
                if ((*v == FE_FAT || *v == FE_GLAND) && borders_air(L, i, j, k))
                    *v = FE_SKIN;
            }
    *skin_scale = ph->skin_mm < h ? ph->skin_mm / h : 1.0;
    return L;
}

/* ---- HDF5 ------------------------------------------------------------- */

/* Largest label volume read from a file: 4096 voxels per axis, 2^28 in all
 * (a 0.5 mm breast MRI of 30 x 30 x 20 cm has 1.4 * 10^8). */
#define FE_MAX_AXIS   4096
#define FE_MAX_VOXELS (1ULL << 28)

static int read_attr3(hid_t ds, const char *name, double out[3], int required, const char *path, bct_error *err)
{
    if (H5Aexists(ds, name) <= 0)
        return required ? bct_error_set(err, "%s: dataset \"labels\" lacks attribute \"%s\" (3 doubles, mm)", path, name) : 1;
    hid_t at = H5Aopen(ds, name, H5P_DEFAULT);
    hid_t sp = H5Aget_space(at);
    hssize_t np = H5Sget_simple_extent_npoints(sp);
    herr_t rc = np == 3 ? H5Aread(at, H5T_NATIVE_DOUBLE, out) : -1;
    H5Sclose(sp);
    H5Aclose(at);
    if (rc < 0)
        return bct_error_set(err, "%s: attribute \"%s\" must hold 3 doubles (x y z, mm)", path, name);
    return 0;
}

static fe_labels *read_labels(hid_t f, const char *path, bct_error *err)
{
    if (H5Lexists(f, "labels", H5P_DEFAULT) <= 0)
        return bct_error_set(err, "%s: no dataset \"labels\" (uint8 [nz][ny][nx])", path), NULL;
    hid_t ds = H5Dopen2(f, "labels", H5P_DEFAULT);
    hid_t sp = H5Dget_space(ds);
    hsize_t d[3] = {0, 0, 0};
    int rank = H5Sget_simple_extent_ndims(sp);
    fe_labels *L = NULL;
    double h[3], org[3] = {0, 0, 0};
    if (rank != 3)
        bct_error_set(err, "%s: dataset \"labels\" has rank %d, want 3 ([nz][ny][nx])", path, rank);
    else if (H5Sget_simple_extent_dims(sp, d, NULL) < 0 || d[0] > FE_MAX_AXIS || d[1] > FE_MAX_AXIS ||
             d[2] > FE_MAX_AXIS || d[0] * d[1] * d[2] > FE_MAX_VOXELS)
        /* Refused before allocating: a hostile file may declare 10^12. */
        bct_error_set(err, "%s: dataset \"labels\" declares %llu x %llu x %llu voxels (at most %d per "
                      "axis and %lld in all)", path, (unsigned long long)d[0], (unsigned long long)d[1],
                      (unsigned long long)d[2], FE_MAX_AXIS, (long long)FE_MAX_VOXELS);
    else if (read_attr3(ds, "voxel_mm", h, 1, path, err) == 0 && read_attr3(ds, "origin_mm", org, 0, path, err) >= 0) {
        int n[3] = {(int)d[2], (int)d[1], (int)d[0]};
        L = fe_labels_create(n, h, org);
        if (!L)
            bct_error_set(err, "%s: bad label volume size or voxel_mm", path);
        else if (H5Dread(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, L->v) < 0) {
            bct_error_set(err, "%s: cannot read dataset \"labels\" as uint8", path);
            fe_labels_destroy(L);
            L = NULL;
        }
    }
    H5Sclose(sp);
    H5Dclose(ds);
    return L;
}

fe_labels *fe_labels_read_h5(const char *path, bct_error *err)
{
    H5E_auto2_t fn;
    void *data;
    H5Eget_auto2(H5E_DEFAULT, &fn, &data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* our messages, not HDF5's stack dump */
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    fe_labels *L = NULL;
    if (f < 0)
        bct_error_set(err, "%s: cannot open as HDF5 label volume", path);
    else {
        L = read_labels(f, path, err);
        H5Fclose(f);
    }
    H5Eset_auto2(H5E_DEFAULT, fn, data);
    return L;
}

static void write_attr3(hid_t ds, const char *name, const double v[3])
{
    hsize_t three = 3;
    hid_t sp = H5Screate_simple(1, &three, NULL);
    hid_t at = H5Acreate2(ds, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(at, H5T_NATIVE_DOUBLE, v);
    H5Aclose(at);
    H5Sclose(sp);
}

int fe_labels_write_h5(const fe_labels *L, const char *path, bct_error *err)
{
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0)
        return bct_error_set(err, "%s: cannot create HDF5 file", path);
    hsize_t d[3] = {(hsize_t)L->n[2], (hsize_t)L->n[1], (hsize_t)L->n[0]};
    hid_t sp = H5Screate_simple(3, d, NULL);
    hid_t ds = H5Dcreate2(f, "labels", H5T_STD_U8LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    herr_t rc = H5Dwrite(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, L->v);
    write_attr3(ds, "voxel_mm", L->h_mm);
    write_attr3(ds, "origin_mm", L->origin_mm);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Fclose(f);
    return rc < 0 ? bct_error_set(err, "%s: cannot write dataset \"labels\"", path) : 0;
}

/* ---- tetrahedralisation ------------------------------------------------ */

static int is_tissue(uint8_t v)
{
    return v == FE_FAT || v == FE_GLAND || v == FE_SKIN;
}

static int check_labels(const fe_labels *L, int anatomy, bct_error *err)
{
    size_t nv = (size_t)L->n[0] * L->n[1] * L->n[2], count[FE_NLABEL] = {0};
    for (size_t v = 0; v < nv; v++) {
        if (L->v[v] >= FE_NLABEL)
            return bct_error_set(err, "label volume: voxel %zu has unknown label %u (0 air, 1 fat, 2 gland, 3 skin, 4 muscle)",
                                 v, L->v[v]);
        count[L->v[v]]++;
    }
    if (count[FE_FAT] + count[FE_GLAND] + (anatomy ? 0 : count[FE_SKIN]) == 0)
        return bct_error_set(err, "label volume: missing labels: no fat (1) or gland (2) voxel");
    if (!anatomy)
        return 0;
    if (count[FE_SKIN] == 0)
        return bct_error_set(err, "label volume: missing labels: no skin (3) voxel");
    if (count[FE_MUSCLE] == 0)
        return bct_error_set(err, "label volume: missing labels: no muscle (4) voxel, so no chest wall to fix");
    return 0;
}

/* Kuhn split: the 6 paths from corner 0 to corner 7 along the axes, one per
 * permutation; corner c = dx + 2 dy + 4 dz. */
static const int kuhn[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

static double tet_volume6(const double *X, const int32_t *t)
{
    double a[3], b[3], c[3];
    for (int d = 0; d < 3; d++) {
        a[d] = X[3 * t[1] + d] - X[3 * t[0] + d];
        b[d] = X[3 * t[2] + d] - X[3 * t[0] + d];
        c[d] = X[3 * t[3] + d] - X[3 * t[0] + d];
    }
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* ---- the mesh, a slab of voxels at a time ------------------------------
 *
 * Nodes are the voxel corners that tissue voxels use, numbered in the order
 * the voxels (z slowest, x fastest) first touch them, corner c = dx + 2 dy +
 * 4 dz of a voxel before c + 1. The voxels of slab k touch only the corner
 * planes k and k+1, so the numbering needs two planes of corners, not the
 * whole corner lattice (4 bytes a corner beside the label volume's 1 byte a
 * voxel: at a 0.5 mm MRI, 1.1 GB). Plane k is final once slab k is
 * numbered: its chest-wall and skin-surface flags are set then, from the
 * voxels of slabs k-1 and k. */

typedef struct corner_slab {
    int      nx1, ny1;        /* corners per row, rows per plane */
    int      k;               /* lo is corner plane k, hi plane k + 1 */
    int32_t *lo, *hi;         /* node of each corner of the plane, or -1 */
} corner_slab;

static int slab_init(corner_slab *s, const int n[3])
{
    s->nx1 = n[0] + 1, s->ny1 = n[1] + 1, s->k = 0;
    size_t np = (size_t)s->nx1 * s->ny1;
    s->lo = malloc(np * sizeof *s->lo);
    s->hi = malloc(np * sizeof *s->hi);
    if (!s->lo || !s->hi)
        return -1;
    for (size_t c = 0; c < np; c++)
        s->lo[c] = s->hi[c] = -1;
    return 0;
}

static void slab_free(corner_slab *s)
{
    free(s->lo);
    free(s->hi);
}

/* Moves up one plane: hi becomes lo, and the new hi is unnumbered. */
static void slab_advance(corner_slab *s)
{
    int32_t *t = s->lo;
    s->lo = s->hi, s->hi = t;
    for (size_t c = 0; c < (size_t)s->nx1 * s->ny1; c++)
        s->hi[c] = -1;
    s->k++;
}

/* The node slot of corner (i, j) of corner plane p (k or k + 1). */
static int32_t *slab_corner(const corner_slab *s, int i, int j, int p)
{
    return (p == s->k ? s->lo : s->hi) + i + (size_t)s->nx1 * j;
}

/* Numbers the corners of voxel (i,j,k) (in slab k), filling in positions
 * when m is given. */
static void number_voxel(const fe_labels *L, corner_slab *s, int i, int j, int k, size_t *nn, fe_mesh *m)
{
    for (int c = 0; c < 8; c++) {
        int ijk[3] = {i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2)};
        int32_t *cp = slab_corner(s, ijk[0], ijk[1], ijk[2]);
        if (*cp >= 0)
            continue;
        *cp = (int32_t)(*nn)++;
        for (int d = 0; m && d < 3; d++)
            m->X[3 * (size_t)*cp + d] = 1e-3 * (L->origin_mm[d] + ijk[d] * L->h_mm[d]);
    }
}

/* The 6 Kuhn tetrahedra of tissue voxel (i,j,k), elements e .. e+5. */
static void voxel_elements(const fe_labels *L, const corner_slab *s, int i, int j, int k, size_t e, fe_mesh *m)
{
    uint8_t lab = L->v[vox(L->n, i, j, k)];
    for (int t = 0; t < 6; t++, e++) {
        int32_t *tt = &m->tet[4 * e];
        for (int q = 0; q < 4; q++) {
            int c = kuhn[t][q];
            tt[q] = *slab_corner(s, i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
        }
        if (tet_volume6(m->X, tt) < 0) { /* odd permutations: flip */
            int32_t sw = tt[1];
            tt[1] = tt[2], tt[2] = sw;
        }
        m->label[e] = lab;
    }
}

/* Sets flag[] of the corner (i+o[0], j+o[1], k+o[2]) when it lies on plane p. */
static void flag_corner(const corner_slab *s, int i, int j, int k, const int o[3], int p, uint8_t *flag)
{
    if (k + o[2] != p)
        return;
    int32_t nd = *slab_corner(s, i + o[0], j + o[1], p);
    if (nd >= 0)
        flag[nd] = 1;
}

/* Chest wall: the corners of muscle voxels. Skin surface: the corners of
 * the faces between tissue and air. Only corners on plane p are flagged. */
static void flag_voxel(const fe_labels *L, const corner_slab *s, int i, int j, int k, int p, fe_mesh *m)
{
    static const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const int *n = L->n;
    uint8_t v = L->v[vox(n, i, j, k)];
    if (v == FE_MUSCLE)
        for (int c = 0; c < 8; c++) {
            int o[3] = {c & 1, (c >> 1) & 1, c >> 2};
            flag_corner(s, i, j, k, o, p, m->chest);
        }
    if (!is_tissue(v))
        return;
    for (int f = 0; f < 6; f++) {
        int a = i + d[f][0], b = j + d[f][1], c = k + d[f][2];
        int out = a < 0 || b < 0 || c < 0 || a >= n[0] || b >= n[1] || c >= n[2];
        if (!out && L->v[vox(n, a, b, c)] != FE_AIR)
            continue;
        /* The 4 corners of face f: fixed coordinate on that side. */
        int ax = f / 2, side = d[f][ax] > 0;
        for (int q = 0; q < 4; q++) {
            int o[3], u = 0;
            for (int e = 0; e < 3; e++)
                o[e] = e == ax ? side : (q >> u++) & 1;
            flag_corner(s, i, j, k, o, p, m->surface);
        }
    }
}

/* Flags the corners of plane p from the voxels of slabs p-1 and p. */
static void flag_plane(const fe_labels *L, const corner_slab *s, int p, fe_mesh *m)
{
    for (int k = p - 1; k <= p; k++)
        if (k >= 0 && k < L->n[2])
            for (int j = 0; j < L->n[1]; j++)
                for (int i = 0; i < L->n[0]; i++)
                    flag_voxel(L, s, i, j, k, p, m);
}

/* The point-location index of tissue voxel (i,j,k) whose elements start at e. */
static void index_voxel(fe_mesh *m, int i, int j, int k, size_t e)
{
    size_t row = (size_t)j + (size_t)m->g[1] * k;
    if (m->row_elem[row] < 0)
        m->row_elem[row] = (int32_t)e;
    m->tissue_bits[row * m->row_words + i / 64] |= 1ULL << (i % 64);
}

/* One walk over the slabs: counts the nodes (m NULL), or numbers them the
 * same way and fills the mesh. -1 when out of memory. */
static int mesh_walk(const fe_labels *L, size_t *nn, fe_mesh *m)
{
    const int *n = L->n;
    corner_slab s;
    size_t e = 0;
    *nn = 0;
    if (slab_init(&s, n)) {
        slab_free(&s);
        return -1;
    }
    for (int k = 0; k < n[2]; k++) {
        if (k > 0)
            slab_advance(&s);
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                if (!is_tissue(L->v[vox(n, i, j, k)]))
                    continue;
                number_voxel(L, &s, i, j, k, nn, m);
                if (!m)
                    continue;
                voxel_elements(L, &s, i, j, k, e, m);
                index_voxel(m, i, j, k, e);
                e += 6;
            }
        if (m)
            flag_plane(L, &s, k, m);
    }
    if (m)
        flag_plane(L, &s, n[2], m);
    slab_free(&s);
    return 0;
}

/* The nipple: the most anterior (max y) surface node; among ties the one
 * nearest the tissue's mean x and z. */
static void find_nipple(fe_mesh *m)
{
    double cx = 0, cz = 0, ymax = -1e300, best = 1e300;
    for (size_t a = 0; a < m->nn; a++) {
        cx += m->X[3 * a] / m->nn, cz += m->X[3 * a + 2] / m->nn;
        if (m->surface[a] && m->X[3 * a + 1] > ymax)
            ymax = m->X[3 * a + 1];
    }
    m->nipple = -1;
    for (size_t a = 0; a < m->nn; a++) {
        if (!m->surface[a] || m->X[3 * a + 1] < ymax - 1e-9)
            continue;
        double d = hypot(m->X[3 * a] - cx, m->X[3 * a + 2] - cz);
        if (d < best)
            best = d, m->nipple = (int32_t)a;
    }
}

static fe_mesh *mesh_alloc(size_t nn, size_t ne, const int n[3])
{
    fe_mesh *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    size_t rows = (size_t)n[1] * n[2];
    m->nn = nn, m->ne = ne;
    m->row_words = (n[0] + 63) / 64;
    m->X = malloc(3 * nn * sizeof *m->X);
    m->tet = malloc(4 * ne * sizeof *m->tet);
    m->label = malloc(ne);
    m->chest = calloc(nn, 1);
    m->surface = calloc(nn, 1);
    m->row_elem = malloc(rows * sizeof *m->row_elem);
    m->tissue_bits = calloc(rows * m->row_words, sizeof *m->tissue_bits);
    if (!m->X || !m->tet || !m->label || !m->chest || !m->surface || !m->row_elem || !m->tissue_bits) {
        fe_mesh_destroy(m);
        return NULL;
    }
    for (size_t r = 0; r < rows; r++)
        m->row_elem[r] = -1;
    return m;
}

int fe_labels_check_anatomy(const fe_labels *L, bct_error *err)
{
    return check_labels(L, 1, err);
}

/* Element indices are int32 (the tangent's pattern and CHOLMOD's int
 * interface): at most 2^31 - 1 tetrahedra, 357M tissue voxels. */
fe_mesh *fe_mesh_from_labels(const fe_labels *L, double skin_scale, bct_error *err)
{
    if (check_labels(L, 0, err))
        return NULL;
    const int *n = L->n;
    size_t nvox = (size_t)n[0] * n[1] * n[2], nt = 0, nn = 0, nn2 = 0;
    for (size_t v = 0; v < nvox; v++)
        nt += is_tissue(L->v[v]);
    if (6 * nt > INT32_MAX)
        return bct_error_set(err, "mesh: %zu tissue voxels make more than 2^31 tetrahedra", nt), NULL;
    if (mesh_walk(L, &nn, NULL))
        return bct_error_set(err, "mesh: out of memory"), NULL;
    fe_mesh *m = mesh_alloc(nn, 6 * nt, n);
    if (!m)
        return bct_error_set(err, "mesh: out of memory for %zu nodes", nn), NULL;
    for (int d = 0; d < 3; d++)
        m->g[d] = n[d], m->h_m[d] = 1e-3 * L->h_mm[d], m->origin_m[d] = 1e-3 * L->origin_mm[d];
    m->skin_scale = skin_scale;
    if (mesh_walk(L, &nn2, m)) {
        fe_mesh_destroy(m);
        return bct_error_set(err, "mesh: out of memory"), NULL;
    }
    find_nipple(m);
    return m;
}

void fe_mesh_destroy(fe_mesh *m)
{
    if (!m)
        return;
    free(m->X);
    free(m->tet);
    free(m->label);
    free(m->chest);
    free(m->surface);
    free(m->row_elem);
    free(m->tissue_bits);
    free(m);
}

void fe_mesh_centroid(const fe_mesh *m, size_t e, double c[3])
{
    for (int d = 0; d < 3; d++) {
        c[d] = 0;
        for (int q = 0; q < 4; q++)
            c[d] += 0.25 * m->X[3 * m->tet[4 * e + q] + d];
    }
}

/* Barycentric test: x lies in tet e when all four sub-volumes are >= 0. */
static int tet_contains(const fe_mesh *m, size_t e, const double x[3])
{
    const int32_t *t = &m->tet[4 * e];
    double P[3 * 5];
    for (int q = 0; q < 4; q++)
        memcpy(P + 3 * q, m->X + 3 * t[q], 3 * sizeof(double));
    memcpy(P + 12, x, 3 * sizeof(double));
    double eps = -1e-12 * tet_volume6(m->X, t);
    for (int q = 0; q < 4; q++) {
        int32_t s[4] = {0, 1, 2, 3};
        s[q] = 4;
        if (tet_volume6(P, s) < eps)
            return 0;
    }
    return 1;
}

/* The first element of voxel (i,j,k): the row's first tissue element plus 6
 * per tissue voxel before i in the row; -1 when the voxel is not tissue. */
static long voxel_first_element(const fe_mesh *m, int i, int j, int k)
{
    size_t row = (size_t)j + (size_t)m->g[1] * k;
    const uint64_t *w = m->tissue_bits + row * m->row_words;
    if (!(w[i / 64] >> (i % 64) & 1))
        return -1;
    long before = 0;
    for (int q = 0; q < i / 64; q++)
        before += __builtin_popcountll(w[q]);
    before += __builtin_popcountll(w[i / 64] & ((1ULL << (i % 64)) - 1));
    return (long)m->row_elem[row] + 6 * before;
}

long fe_mesh_locate(const fe_mesh *m, const double x[3])
{
    int ijk[3];
    for (int d = 0; d < 3; d++) {
        double f = (x[d] - m->origin_m[d]) / m->h_m[d];
        if (!(f >= 0) || f >= m->g[d])
            return -1;
        ijk[d] = (int)f;
    }
    long e0 = voxel_first_element(m, ijk[0], ijk[1], ijk[2]);
    if (e0 < 0)
        return -1;
    for (int t = 0; t < 6; t++)
        if (tet_contains(m, (size_t)e0 + t, x))
            return e0 + t;
    return e0; /* on a shared face within rounding: any tet of the voxel */
}
