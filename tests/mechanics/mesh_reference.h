/* mesh_reference.h - the slow, obvious oracle of fe_mesh_from_labels: the
 * whole corner lattice numbered at once (the mesher before it went slab by
 * slab). The tests compare the two array by array. */
#ifndef MESH_REFERENCE_H
#define MESH_REFERENCE_H

#include "fe_mesh.h"

/* What the oracle computes: the arrays of fe_mesh that the mesher fills. */
typedef struct mesh_reference {
    size_t   nn, ne;
    double  *X;          /* 3 nn, m */
    int32_t *tet;        /* 4 ne */
    uint8_t *label;      /* ne */
    uint8_t *chest;      /* nn */
    uint8_t *surface;    /* nn */
    int32_t *vox_elem;   /* one per voxel: its first element, or -1 */
} mesh_reference;

/* Caller owns: mesh_reference_destroy. NULL when out of memory. */
mesh_reference *mesh_reference_create(const fe_labels *L);
void            mesh_reference_destroy(mesh_reference *r);

#endif
