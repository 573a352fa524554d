/* fe_mesh.h - the breast geometry of the mechanics plugins: a voxel label
 * volume (the parametric phantom or an HDF5 file) and the conforming
 * tetrahedral mesh cut from it (thesis 3.1: tetrahedral elements for soft
 * tissue; the skin is a stiffer outer layer of tetrahedra in place of shells).
 *
 * Frame (RAS, mm in the label volume, metres in the mesh): +x toward the
 * patient's left (medial for a right breast), +y anterior (the breast projects
 * along +y from the chest-wall plane y = 0), +z superior (toward the head). */
#ifndef FE_MESH_H
#define FE_MESH_H

#include <stddef.h>
#include <stdint.h>

#include "bct_plugin.h"

enum { FE_AIR = 0, FE_FAT = 1, FE_GLAND = 2, FE_SKIN = 3, FE_MUSCLE = 4, FE_NLABEL = 5 };

/* A voxel label volume, x fastest: v[i + nx*(j + ny*k)]. */
typedef struct fe_labels {
    int      n[3];
    double   h_mm[3];       /* voxel size */
    double   origin_mm[3];  /* corner of voxel (0,0,0) */
    uint8_t *v;
} fe_labels;

/* The embedded phantom: half-ellipsoid y >= 0 on the chest wall. */
typedef struct fe_phantom {
    double semi_mm[3];      /* a (x, half width), b (y, projection), c (z, half height) */
    double skin_mm;         /* skin thickness */
    double gland_fraction;  /* gland = same ellipsoid scaled by this, on the chest wall */
    double voxel_mm;
} fe_phantom;

typedef struct fe_mesh {
    size_t   nn, ne;
    double  *X;             /* 3*nn reference positions, m */
    int32_t *tet;           /* 4*ne node indices, positive volume */
    uint8_t *label;         /* ne: FE_FAT, FE_GLAND or FE_SKIN */
    uint8_t *chest;         /* nn: 1 at a corner of a muscle voxel (chest wall) */
    uint8_t *surface;       /* nn: 1 on a tissue face that borders air (skin surface) */
    int32_t  nipple;        /* most anterior surface node nearest the tissue axis */
    /* The voxel grid the mesh came from, for locating points: bit i of row
     * (j,k) of tissue_bits is set when voxel (i,j,k) is tissue (row_words
     * 64-bit words a row), and row_elem[j + g[1] k] is the first element of
     * the row's first tissue voxel (-1: none). A voxel's 6 elements follow
     * each other, in x order within a row. 1/8 byte a voxel in all. */
    int      g[3];
    double   h_m[3], origin_m[3];
    int      row_words;
    uint64_t *tissue_bits;
    int32_t  *row_elem;
    double   skin_scale;    /* stiffness scale of the skin layer (see fe_labels_phantom) */
} fe_mesh;

/* Zero-filled (all air) volume. Caller owns: fe_labels_destroy. NULL on bad sizes. */
fe_labels *fe_labels_create(const int n[3], const double h_mm[3], const double origin_mm[3]);
void       fe_labels_destroy(fe_labels *L);

/* Voxelises the phantom (voxel centres decide): tissue inside the ellipsoid,
 * gland inside the scaled one, skin where the voxel centre lies within skin_mm
 * of the surface (ellipsoid of semi-axes reduced by skin_mm) or the voxel
 * borders air, and one layer of muscle voxels behind the chest wall. When the
 * voxel is thicker than the skin the layer is one voxel thick, and *skin_scale
 * = skin_mm / voxel_mm keeps its membrane stiffness (modulus * thickness) that
 * of the real skin. Caller owns the result. */
fe_labels *fe_labels_phantom(const fe_phantom *ph, double *skin_scale, bct_error *err);

/* HDF5 file: dataset "labels" (uint8, dims [nz][ny][nx]) with attribute
 * "voxel_mm" (3 doubles, x y z) and optional "origin_mm". Caller owns. */
fe_labels *fe_labels_read_h5(const char *path, bct_error *err);
int        fe_labels_write_h5(const fe_labels *L, const char *path, bct_error *err);

/* -1 with a message when a breast model cannot be built: unknown labels,
 * no fat or gland, no skin, no muscle (chest wall). */
int fe_labels_check_anatomy(const fe_labels *L, bct_error *err);

/* Cuts each tissue voxel into 6 tetrahedra around its (0,0,0)-(1,1,1)
 * diagonal (Kuhn split: conforming across neighbouring voxels). Errors on
 * unknown labels and on a volume without tissue. Caller owns. */
fe_mesh *fe_mesh_from_labels(const fe_labels *L, double skin_scale, bct_error *err);
void     fe_mesh_destroy(fe_mesh *m);

/* Element containing reference point x (m), or -1. */
long fe_mesh_locate(const fe_mesh *m, const double x[3]);

/* Reference centroid of element e (m). */
void fe_mesh_centroid(const fe_mesh *m, size_t e, double c[3]);

#endif
