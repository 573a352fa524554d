/* fe_output.h - files for people: the deformed mesh as VTK XML unstructured
 * grid (ParaView) and the deformed skin surface as a PLY point cloud (for
 * comparison with 3D surface scans, thesis ch. 4). Coordinates in mm. */
#ifndef FE_OUTPUT_H
#define FE_OUTPUT_H

#include "fe_model.h"

/* Active elements, deformed positions, point data "displacement_mm", cell
 * data "label" and "strain_energy_J_m3" (Eelem, may be NULL). */
int fe_write_vtu(const fe_model *M, const double *Eelem, const char *path, bct_error *err);

/* The mesh's skin surface nodes at their deformed positions. */
int fe_write_ply(const fe_model *M, const char *path, bct_error *err);

#endif
