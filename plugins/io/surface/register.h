/* register.h - rigid registration of a surface scan to a model's skin
 * without markers (thesis section 3.3.2: what CloudCompare did), and the
 * signed distance of every scan point to the model along the model's
 * normal (thesis fig. 4.5). All coordinates in mm. */
#ifndef BCT_REGISTER_H
#define BCT_REGISTER_H

#include "cloud.h"

/* Nearest neighbours among a fixed set of points: FLANN's single k-d tree,
 * searched exactly (the registration must not depend on an approximation). */
typedef struct bct_kdtree bct_kdtree;
/* Caller owns: bct_kdtree_destroy. NULL with a message. */
bct_kdtree *bct_kdtree_create(const bct_cloud *c, bct_error *err);
/* For each of nq query points (3 nq doubles) its k nearest points: indices
 * and squared distances (mm^2), k per query. */
void bct_kdtree_knn(const bct_kdtree *t, const double *q, size_t nq, int k, int *idx, double *d2);
void bct_kdtree_destroy(bct_kdtree *t);

/* Unit normals of c (3 n doubles, caller frees): the direction of least
 * spread of each point's k nearest neighbours (PCA), turned away from the
 * cloud's centroid, outward for a breast seen from the front. */
double *bct_cloud_normals(const bct_cloud *c, const bct_kdtree *t, int k);

/* A rigid transform x -> R x + t. */
typedef struct bct_rigid {
    double R[9];                /* row major */
    double t[3];                /* mm */
} bct_rigid;
void bct_rigid_identity(bct_rigid *T);
void bct_rigid_apply(const bct_rigid *T, const double *x, double *y);
double bct_rigid_angle_deg(const bct_rigid *T);     /* of R */
/* R = the rotation by the vector w (axis w/|w|, angle |w| in rad): Rodrigues. */
void bct_rotation_of(const double w[3], double R[9]);

enum { BCT_INIT_PCA = 0, BCT_INIT_NONE = 1, BCT_INIT_GIVEN = 2 };

typedef struct bct_icp_opts {
    int    init;                /* BCT_INIT_*; GIVEN starts from T0 */
    bct_rigid T0;
    int    max_iter;            /* 60 */
    double reject_mm;           /* pairs farther than this are outliers (20 mm at first, then 3 x the RMS) */
    int    min_points;          /* fewer scan or model points are refused (100) */
    double min_overlap;         /* refused when fewer scan points end within 10 mm of the model (0.5) */
} bct_icp_opts;
void bct_icp_defaults(bct_icp_opts *o);

typedef struct bct_icp_result {
    bct_rigid T;                /* scan -> model frame */
    int    iterations, init_tried;   /* ICP steps in all (the starts' included), starts tried */
    double rms_mm;              /* point-to-plane residual of the inliers at the end */
    double overlap;             /* fraction of scan points within 10 mm after registration */
} bct_icp_result;

/* Registers scan to model (normals: bct_cloud_normals of model, tree: its
 * k-d tree) by point-to-plane ICP (Chen and Medioni 1992, linearised as in
 * Low 2004) from a rough start: the centroids and principal axes of both
 * clouds (each of the four proper axis sign choices tried, the best kept),
 * none, or given. 0, or -1 with a message: too few points, or clouds too
 * far apart to register (the overlap and the residual are named). */
int bct_icp(const bct_cloud *model, const double *normals, const bct_kdtree *tree, const bct_cloud *scan,
            const bct_icp_opts *o, bct_icp_result *res, bct_error *err);

/* Signed distance of every scan point, moved by T, to the model along the
 * normal of its nearest model point: d = (T p - q) . n_q, + outward (the
 * scan outside the model). d has scan->n doubles. */
void bct_signed_distance(const bct_cloud *model, const double *normals, const bct_kdtree *tree,
                         const bct_cloud *scan, const bct_rigid *T, double *d);

#endif
