/* levelset.h - the state and functions of plugin `levelset` (role healing):
 * the wound as the zero level set of a signed distance function phi
 * (negative inside) on a regular grid over the HCP lattice box, advected
 * inward with the normal velocity of eq. 3.8's form,
 *   V = F(c) (beta0 + beta1 E/Emax) f(t) + v_c [t >= t_c] + curvature term,
 * with ca-hcp's candidate mechanisms (mechanisms.h, the same keys): f(t) the
 * proliferation factor (lag, decay, radiotherapy), v_c the contraction speed
 * of the wall (mm/day, which a front speed is), and the seroma floors,
 * and reported as the HCP wound sites where phi < 0 (the same cavity message
 * as ca-hcp). levelset.c holds the numerics, levelset_plugin.c the
 * parameters, the operations table and checkpoints. */
#ifndef BCT_LEVELSET_H
#define BCT_LEVELSET_H

#include <stddef.h>
#include <stdint.h>

#include "bct_plugin.h"
#include "hcp.h"
#include "mechanisms.h"

enum { LS_GROWTH_GEOMETRIC = 0, LS_GROWTH_TGF = 1 };

typedef struct ls_params {
    double beta0;        /* mm/day, constant part of the front speed */
    double beta1;        /* mm/day, strain part (times E/Emax) */
    double eps;          /* mm^2/day, curvature coefficient */
    int    active_layer; /* LS_GROWTH_GEOMETRIC: F = 1; LS_GROWTH_TGF: F = [c >= c_min] */
    double c_min;
    double grid_mm;      /* spacing of the regular grid */
    double cfl;          /* substep = cfl * dx / Vmax (and the curvature limit) */
    int    reinit_every; /* substeps between reinitialisations */
    int    order;        /* 1: first-order Godunov + Euler; 2: ENO2 + Heun */
    ca_mech mech;        /* the candidate mechanisms, ca-hcp's keys (mechanisms.h) */
} ls_params;

typedef struct levelset {
    ls_params par;
    bct_hcp   h;                /* the healing lattice (cavity sites) */
    int       gx, gy, gz;       /* regular grid, nodes per axis */
    double    dx, go[3];        /* spacing and origin (mm, lattice frame) */
    double    band;             /* mm: phi is clamped to +-band; only |phi| < band moves */
    size_t    gn;
    double   *phi, *tmp, *tmp2, *vel; /* gn each */
    size_t   *near;             /* gn: the HCP site nearest each node (input sampling) */
    unsigned char *fix;         /* gn: reinitialisation's interface nodes */
    float    *site_val;         /* h.n: an input sampled at the sites */
    size_t   *wound_sites, n_wound;
    size_t   *cav, n_cav;       /* wound sites with phi < 0 */
    size_t   *w_base;           /* n_wound: grid cell of each wound site */
    float    *w_frac;           /* 3 n_wound: trilinear fractions */
    int32_t  *oi, *oj, *ok;     /* cavity message buffers */
    ca_mech   mech;             /* par.mech: rate factor, contraction speed, seroma floors */
    int64_t   step;
    double    metric;
    long      substeps;         /* total, for reports */
} levelset;

/* Builds the model for domain dom with parameters par (already checked):
 * initial phi = signed distance to the domain's wound sphere (exact) or
 * ellipsoid (scaled level function, then reinitialised). Returns 0, or -1
 * with a message. */
int ls_create(const bct_domain *dom, const ls_params *par, levelset **out, bct_error *err);
void ls_destroy(levelset *l);

/* Reads [healing] keys into par (typed, ranged; errors name the key). */
int ls_read_params(ls_params *par, const bct_domain *dom, bct_params *p, bct_error *err);

/* Advances phi by dt_days with the inputs (either may be NULL), in CFL
 * substeps, then recomputes the cavity. Honours the run's seroma floor. */
int ls_step(levelset *l, const bct_grid *strain, const bct_grid *tgf, double dt_days, bct_error *err);

/* Reinitialises phi to a signed distance (fast sweeping; the interface
 * nodes get |phi| / |grad phi|), clamped to +-band (the narrow band: nodes
 * at +-band are frozen until the next reinitialisation). */
void ls_reinit(levelset *l);

/* Recomputes cav / n_cav from phi (trilinear at the wound sites). */
void ls_update_cavity(levelset *l);

/* Mean of |x - c| - phi(x) over the nodes with |phi| < dx: the radius of
 * the zero level set about centre c (for a sphere). */
double ls_radius(const levelset *l, const double c[3]);

#endif
