/* fe_unload.h - the unloaded (stress-free) shape of a breast that was imaged
 * under load: an MRI taken prone, a scan taken standing. The geometry the
 * mesh was cut from is then not the reference configuration but its
 * deformed shape under gravity in the imaging posture; applying gravity
 * again to it counts the load twice (thesis 5.2). The unloaded shape comes
 * from the fixed point of Sellier (J Biomech 44:2011, 1218) and Rajagopal
 * et al. (J Biomech Eng 130:2008, 061013): X_{k+1} = X_k - (x(X_k) - x_imaged),
 * x(X) the equilibrium of the reference X under the imaging gravity. */
#ifndef FE_UNLOAD_H
#define FE_UNLOAD_H

#include "fe_model.h"

typedef struct fe_unload_log {
    int    iterations;          /* FE solves */
    double misfit_mm;           /* largest |x(X_k) - x_imaged| at the end */
    double first_mm;            /* the same at X_0 = the imaged shape: the sag of the imaging load */
    double max_offset_mm;       /* largest |D| */
    double seconds;
} fe_unload_log;

/* Finds D (3 nn, m: the unloaded shape is the mesh's X + D) such that the
 * model, its reference moved by D, deforms under the gravity g_imaged
 * (m/s^2) onto the mesh's own nodes, to tol_m at every node; at most
 * max_iter solves of load_steps steps. Fixed nodes stay where they are.
 * On return M has the moved reference (fe_model_set_reference_offset), its
 * gravity is what it was before, and M->u is the rest state D. 0, or -1
 * with a message (no convergence: the misfit is named; an inversion). */
int fe_unload(fe_model *M, const double g_imaged[3], int load_steps, int max_iter, double tol_m, double *D,
              fe_unload_log *lg, bct_error *err);

#endif
