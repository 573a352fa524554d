/* fe_unload.c - the unloaded shape of a breast imaged under load, by the
 * fixed-point (inverse) iteration of fe_unload.h. */
#include "fe_unload.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Largest nodal norm of v (3 nn), m. */
static double max_norm(const double *v, size_t nn)
{
    double m = 0;
    for (size_t i = 0; i < nn; i++)
        m = fmax(m, sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]));
    return m;
}

/* Equilibrium of the reference X + D under the model's gravity. The first
 * solve ramps the load from the rest state; later ones start from the last
 * equilibrium moved by the change of D (fe_model_solve falls back to the
 * ramp when that fails). */
static int solve_moved(fe_model *M, const double *D, const double *dD, int load_steps, int first,
                       bct_error *err)
{
    if (fe_model_set_reference_offset(M, D, err))
        return -1;
    if (!first)
        for (size_t i = 0; i < 3 * M->mesh->nn; i++)
            M->u[i] += dD[i];
    return fe_model_solve(M, load_steps, first, err);
}

/* The fixed point with a step length: D_try = D_best - w r_best, r the
 * misfit at D. A step that does not lower the largest misfit is undone and
 * w halved (the plain iteration, w = 1, stalled and grew at 0.2-0.4 mm on
 * the 5 mm default phantom imaged prone: the skin bands' neighbours); an
 * accepted step lets w grow back toward 1. */
int fe_unload(fe_model *M, const double g_imaged[3], int load_steps, int max_iter, double tol_m, double *D,
              fe_unload_log *lg, bct_error *err)
{
    size_t n = 3 * M->mesh->nn;
    double g_keep[3], t0 = now_s();
    double *dD = calloc(n, sizeof *dD), *best = calloc(n, sizeof *best), *r = calloc(n, sizeof *r);
    if (!dD || !best || !r) {
        free(dD), free(best), free(r);
        return bct_error_set(err, "mechanics: out of memory for the unloaded shape");
    }
    memcpy(g_keep, M->o.gravity, sizeof g_keep);
    memcpy(M->o.gravity, g_imaged, sizeof g_keep);
    memset(D, 0, n * sizeof *D);
    memset(lg, 0, sizeof *lg);
    int rc = -1, failed = 0;
    double best_mis = INFINITY, w = 1;
    for (int k = 0; k < max_iter; k++) {
        if ((failed = solve_moved(M, D, dD, load_steps, k == 0, err)))
            break;
        lg->iterations = k + 1;
        /* The misfit x(X_k) - x_imaged is the displacement from the mesh,
         * whose nodes are the imaged shape. */
        double mis = max_norm(M->u, M->mesh->nn);
        if (k == 0)
            lg->first_mm = 1e3 * mis;
        if (mis < best_mis) {
            best_mis = mis;
            memcpy(best, D, n * sizeof *D);
            for (size_t i = 0; i < n; i++)
                r[i] = M->mask[i] ? 0 : M->u[i];
            w = fmin(1, 2 * w);
        } else {
            w /= 2;
        }
        lg->misfit_mm = 1e3 * best_mis;
        if (best_mis <= tol_m) {
            rc = 0;
            break;
        }
        if (w < 1.0 / 64) {
            bct_error_set(err, "mechanics: the unloaded shape does not converge (misfit %.3g mm after %d solves, "
                          "tolerance %.3g mm): the imaging load is too large for the fixed point",
                          lg->misfit_mm, k + 1, 1e3 * tol_m);
            failed = 1;
            break;
        }
        for (size_t i = 0; i < n; i++) {
            double next = best[i] - w * r[i];
            dD[i] = next - D[i];
            D[i] = next;
        }
    }
    if (rc && !failed)
        bct_error_set(err, "mechanics: the unloaded shape did not converge in %d solves (misfit %.3g mm, "
                      "tolerance %.3g mm)", max_iter, lg->misfit_mm, 1e3 * tol_m);
    memcpy(M->o.gravity, g_keep, sizeof g_keep);
    if (!rc) {
        memcpy(D, best, n * sizeof *D);
        if ((rc = fe_model_set_reference_offset(M, D, err)) == 0)
            memcpy(M->u, D, n * sizeof *D);
    }
    lg->max_offset_mm = 1e3 * max_norm(D, M->mesh->nn);
    lg->seconds = now_s() - t0;
    free(dD), free(best), free(r);
    return rc;
}
