/* fe_testutil.h - helpers shared by the mechanics tests: small meshes,
 * default materials, and a check macro that counts failures. */
#ifndef FE_TESTUTIL_H
#define FE_TESTUTIL_H

#include <stdio.h>

#include "fe_model.h"

#include "check.h"


/* A box of n[0] x n[1] x n[2] voxels of label lab, size_mm per voxel, corner
 * at the origin. Caller owns. */
fe_mesh *fe_test_box(const int n[3], double size_mm, int lab);

/* Uniaxial stretch of a box from the origin to x = L: each coordinate
 * plane through the origin fixes its normal component (symmetry), the face
 * x = L moves by ux along x. */
void fe_test_fix_symmetry(fe_model *M, double L, double ux);

/* Options: one law, all tissue labels with (mu, lambda, rho), no gravity,
 * tolerance 1e-10, CHOLMOD. */
fe_model_opts fe_test_opts(int law, double mu, double lambda, double rho);

/* A healing lattice like the default one (about 60 x 52 x 48 mm) but with
 * 2 mm spacing, its wound sphere (radius 20 mm) at the box centre; 1 day
 * per step, seed 1. */
bct_domain fe_test_domain(void);

/* One named case of a test program. */
typedef struct fe_test_case {
    const char *name;
    int (*fn)(void);
} fe_test_case;

/* Runs the case named argv[1] ("all" or none: every case); prints the
 * failure count. Returns the exit status: 0, 1 on failures, 2 unknown case. */
int fe_test_main(int argc, char **argv, const fe_test_case *cases, size_t n);

#endif
