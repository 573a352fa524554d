/* mesh_reference.c - the mesher's oracle: every tissue voxel cut into its 6
 * Kuhn tetrahedra with the whole corner lattice (4 bytes a corner) and a
 * voxel -> element table (4 bytes a voxel) in memory, each step a loop of
 * its own. Slow and memory-hungry on purpose: it is what fe_mesh.c's slab
 * walk must reproduce bit for bit. */
#include "mesh_reference.h"

#include <stdlib.h>

static size_t idx(const int n[3], int i, int j, int k)
{
    return (size_t)i + (size_t)n[0] * ((size_t)j + (size_t)n[1] * (size_t)k);
}

static int tissue(uint8_t v)
{
    return v == FE_FAT || v == FE_GLAND || v == FE_SKIN;
}

static const int kuhn[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

static double volume6(const double *X, const int32_t *t)
{
    double a[3], b[3], c[3];
    for (int d = 0; d < 3; d++) {
        a[d] = X[3 * t[1] + d] - X[3 * t[0] + d];
        b[d] = X[3 * t[2] + d] - X[3 * t[0] + d];
        c[d] = X[3 * t[3] + d] - X[3 * t[0] + d];
    }
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* Corner (i,j,k) of voxel-corner lattice cn. */
static int32_t corner(const int32_t *cnode, const int cn[3], int i, int j, int k, int c)
{
    return cnode[idx(cn, i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2))];
}

static void number(const fe_labels *L, const int cn[3], int32_t *cnode, mesh_reference *r)
{
    const int *n = L->n;
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++)
                for (int c = 0; c < 8 && tissue(L->v[idx(n, i, j, k)]); c++) {
                    int32_t *cp = &cnode[idx(cn, i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2))];
                    if (*cp < 0)
                        *cp = (int32_t)r->nn++;
                }
}

static void positions(const fe_labels *L, const int cn[3], const int32_t *cnode, mesh_reference *r)
{
    for (int k = 0; k < cn[2]; k++)
        for (int j = 0; j < cn[1]; j++)
            for (int i = 0; i < cn[0]; i++) {
                int32_t nd = cnode[idx(cn, i, j, k)];
                int ijk[3] = {i, j, k};
                for (int d = 0; nd >= 0 && d < 3; d++)
                    r->X[3 * nd + d] = 1e-3 * (L->origin_mm[d] + ijk[d] * L->h_mm[d]);
            }
}

static void elements(const fe_labels *L, const int cn[3], const int32_t *cnode, mesh_reference *r)
{
    const int *n = L->n;
    size_t e = 0;
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                size_t v = idx(n, i, j, k);
                r->vox_elem[v] = tissue(L->v[v]) ? (int32_t)e : -1;
                for (int t = 0; t < 6 && tissue(L->v[v]); t++, e++) {
                    int32_t *tt = &r->tet[4 * e];
                    for (int q = 0; q < 4; q++)
                        tt[q] = corner(cnode, cn, i, j, k, kuhn[t][q]);
                    if (volume6(r->X, tt) < 0) {
                        int32_t s = tt[1];
                        tt[1] = tt[2], tt[2] = s;
                    }
                    r->label[e] = L->v[v];
                }
            }
}

/* A face of voxel (i,j,k) toward (a,b,c) is skin surface when that side is air or outside. */
static int open_face(const fe_labels *L, int a, int b, int c)
{
    const int *n = L->n;
    return a < 0 || b < 0 || c < 0 || a >= n[0] || b >= n[1] || c >= n[2] || L->v[idx(n, a, b, c)] == FE_AIR;
}

static void boundaries(const fe_labels *L, const int cn[3], const int32_t *cnode, mesh_reference *r)
{
    const int *n = L->n;
    static const int d[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int k = 0; k < n[2]; k++)
        for (int j = 0; j < n[1]; j++)
            for (int i = 0; i < n[0]; i++) {
                uint8_t v = L->v[idx(n, i, j, k)];
                for (int c = 0; c < 8 && v == FE_MUSCLE; c++) {
                    int32_t nd = corner(cnode, cn, i, j, k, c);
                    if (nd >= 0)
                        r->chest[nd] = 1;
                }
                for (int f = 0; f < 6 && tissue(v); f++) {
                    if (!open_face(L, i + d[f][0], j + d[f][1], k + d[f][2]))
                        continue;
                    int ax = f / 2, side = d[f][ax] > 0;
                    for (int q = 0; q < 4; q++) {
                        int o[3], u = 0;
                        for (int e = 0; e < 3; e++)
                            o[e] = e == ax ? side : (q >> u++) & 1;
                        r->surface[cnode[idx(cn, i + o[0], j + o[1], k + o[2])]] = 1;
                    }
                }
            }
}

mesh_reference *mesh_reference_create(const fe_labels *L)
{
    const int *n = L->n;
    int cn[3] = {n[0] + 1, n[1] + 1, n[2] + 1};
    size_t nvox = (size_t)n[0] * n[1] * n[2], ncorner = (size_t)cn[0] * cn[1] * cn[2], nt = 0;
    mesh_reference *r = calloc(1, sizeof *r);
    int32_t *cnode = malloc(ncorner * sizeof *cnode);
    if (!r || !cnode) {
        free(r), free(cnode);
        return NULL;
    }
    for (size_t c = 0; c < ncorner; c++)
        cnode[c] = -1;
    for (size_t v = 0; v < nvox; v++)
        nt += tissue(L->v[v]);
    number(L, cn, cnode, r);
    r->ne = 6 * nt;
    r->X = malloc(3 * r->nn * sizeof *r->X);
    r->tet = malloc(4 * r->ne * sizeof *r->tet);
    r->label = malloc(r->ne);
    r->chest = calloc(r->nn, 1);
    r->surface = calloc(r->nn, 1);
    r->vox_elem = malloc(nvox * sizeof *r->vox_elem);
    if (!r->X || !r->tet || !r->label || !r->chest || !r->surface || !r->vox_elem) {
        free(cnode);
        mesh_reference_destroy(r);
        return NULL;
    }
    positions(L, cn, cnode, r);
    elements(L, cn, cnode, r);
    boundaries(L, cn, cnode, r);
    free(cnode);
    return r;
}

void mesh_reference_destroy(mesh_reference *r)
{
    if (!r)
        return;
    free(r->X), free(r->tet), free(r->label), free(r->chest), free(r->surface), free(r->vox_elem);
    free(r);
}
