/* fe_scale.h - bench_fe's mechanics-at-scale figures (fe_scale.c). */
#ifndef FE_SCALE_H
#define FE_SCALE_H

/* DGEMM GFLOP/s and STREAM triad GB/s, printed and kept for the ratios. */
void fe_scale_limits(void);

/* One gravity solve from zero of the phantom (voxel mm, solver = kind,
 * outcome off, the 20 mm wound cavity), its phases against the limits,
 * peak memory. extra: one more key=value or NULL. *u_out (may be NULL):
 * the displacements, caller frees. Returns the wall time or -1. */
double fe_scale_gravity(const char *voxel, const char *kind, const char *extra, double **u_out);

/* Direct and multigrid on the same phantom: the largest nodal difference. */
void fe_scale_agree(const char *voxel);

/* bench_fe gravity V kind for each voxel size, each in a process of its own. */
void fe_scale_sizes(const char *self, int n, const char *const *voxels, const char *kind);

/* The FEniCS peer's block (bench/fenics_block.py) at voxel mm with kind
 * direct or mg; writes x y z ux uy uz (mm) per node to path (may be NULL). */
void fe_scale_block(const char *voxel, const char *kind, const char *path);

/* The default phantom at voxel mm written to the HDF5 label file path. */
void fe_scale_write_labels(const char *voxel, const char *path);

#endif
