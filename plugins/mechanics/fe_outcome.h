/* fe_outcome.h - the healed breast against the pre-operative one under the
 * same gravity (the healed-breast issue, item 5): signed distance on the
 * skin, dent depth and area, volume deficit, nipple displacement, and the
 * BRA / BCCT.core-style asymmetry indices of a frontal projection against
 * the mirrored untreated breast. Definitions and sources: README.md. */
#ifndef FE_OUTCOME_H
#define FE_OUTCOME_H

#include "fe_model.h"

typedef struct fe_outcome {
    const fe_mesh *mesh;        /* borrowed */
    size_t   nface;             /* boundary faces of the whole mesh (outward) */
    int32_t *face;              /* 3 nface */
    uint8_t *skin_face;         /* nface: face of the skin (not the chest wall) */
    int32_t *skin_node;         /* n_skin: nodes of the skin faces */
    int32_t  n_skin;
    double  *x_pre;             /* 3 nn: pre-operative positions under gravity (m) */
    double  *normal, *area;     /* 3 n_skin, n_skin: pre-op outward normals, areas (m^2) */
    double   v_pre;             /* m^3: enclosed volume of the pre-op breast */
    double   notch_mm[2];       /* sternal notch (x, z) in the frontal plane, mm */
    double   dent_threshold_mm; /* area beyond this inward distance counts as dent */
    float   *skin;              /* n_skin * BCT_SKIN_STRIDE, for the record */
    bct_outcome out;            /* the last result; out.skin = skin */
} fe_outcome;

/* Boundary faces and skin of mesh. Caller owns; fe_outcome_destroy. */
fe_outcome *fe_outcome_create(const fe_mesh *mesh, const double notch_mm[2], bct_error *err);
void        fe_outcome_destroy(fe_outcome *O);

/* Sets the pre-operative breast: the displacement u_pre (3 nn, m) of the
 * intact mesh under the same gravity. */
void fe_outcome_set_preop(fe_outcome *O, const double *u_pre);

/* Compares the displacement u (3 nn, m) of the healed model with the
 * pre-op breast; the seroma and scar entries come from the caller.
 * Returns &O->out (owned by O, valid until the next call). */
const bct_outcome *fe_outcome_compute(fe_outcome *O, const double *u, const uint8_t *fixed_node);

/* Enclosed volume of the boundary surface with node positions X + u (m^3). */
double fe_outcome_volume(const fe_outcome *O, const double *u);

#endif
