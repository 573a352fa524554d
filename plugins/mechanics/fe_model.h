/* fe_model.h - the finite-element problem of the mechanics plugins: a mesh,
 * one material law, Dirichlet conditions, gravity, the set of elements still
 * present (the lumpectomy removes some), and the Newton solver that brings it
 * to equilibrium in load steps. Units: SI (m, Pa, kg/m^3, m/s^2). */
#ifndef FE_MODEL_H
#define FE_MODEL_H

#include "fe_law.h"
#include "fe_mesh.h"
#include "fe_sparse.h"

#define FE_MAX_LOG 64
/* Meshes of fewer elements assemble on one thread (the waits of a parallel
 * region cost more there, under load); the bits are the same either way. */
#define FE_THREADS_FROM 20000

typedef struct fe_material {
    double mu, lambda;      /* Pa */
    double rho;             /* kg/m^3 */
} fe_material;

typedef struct fe_model_opts {
    int         law;                  /* FE_NEOHOOKEAN or FE_LINEAR */
    fe_material mat[FE_NLABEL];       /* by label; skin scaled by mesh->skin_scale */
    double      gravity[3];           /* m/s^2 */
    int         max_newton;           /* per load step */
    double      tol;                  /* ||R|| <= tol * reference force */
    double      resolve_tol;          /* the same for a re-solve from the last equilibrium; 0: tol */
    int         solver;               /* FE_SOLVER_CHOLMOD (falls back) or FE_SOLVER_UMFPACK */
    int         reuse_factor;         /* CHOLMOD: solve by CG on an earlier factor when it works */
} fe_model_opts;

/* What the last fe_model_solve did. */
typedef struct fe_solve_log {
    int    load_steps;
    int    iters[FE_MAX_LOG];         /* Newton iterations per load step */
    int    n_res;                     /* residual norms of the last load step */
    double res[FE_MAX_LOG];
    double t_assemble, t_line, t_total; /* s: assembly, line search (its energies), all */
    int    n_tangent, n_residual;     /* assemblies with the tangent, of the residual only */
} fe_solve_log;

typedef struct fe_model {
    const fe_mesh *mesh;              /* borrowed: outlives the model */
    fe_model_opts  o;
    double  *dN, *V0;                 /* 12 and 1 per element */
    uint8_t *active;                  /* ne: element present */
    uint8_t *bc;                      /* 3 nn: dof prescribed */
    double  *u_bc;                    /* 3 nn: prescribed value at full load */
    double  *u;                       /* 3 nn: displacement, m */
    uint8_t *node_on;                 /* nn: node of an active element (last solve) */
    double  *fext, *R, *du, *ut;      /* 3 nn work */
    uint8_t *mask;                    /* 3 nn: dof not solved for (bc or orphan) */
    fe_sparse   *K;
    fe_solve_log log;
    /* Natural (stress-free) shapes. dN and V0 above belong to each element's
     * natural shape, off (12 per element) is its natural minus its reference
     * node positions, so its elastic displacement is u - off: 0 for tissue
     * that was always there, the birth deformation for tissue born in the
     * deformed configuration, and a contraction on top of that for scar. */
    double  *off;                     /* 12 ne, m */
    double  *Vref;                    /* ne: reference volume, m^3 */
    double  *mass;                    /* ne: kg, for gravity */
    uint8_t *born;                    /* ne: set by the caller; the next solve gives e the
                                       * natural shape of its current positions */
    uint8_t *own;                     /* ne: e has its own material mu_e, lam_e (scar, fluid) */
    double  *mu_e, *lam_e;            /* ne, Pa */
    /* Seroma: fluid elements fill the cavity; their deformed volume is held
     * at v_target by the pressure p, its Lagrange multiplier. */
    uint8_t *fluid;                   /* ne */
    double   p;                       /* Pa, gauge; the multiplier */
    double   v_target;                /* m^3; <= 0: no fluid constraint */
    int      near_set;                /* the near block was chosen (fe_model_set_near) */
    /* Threaded assembly: element matrices, forces and energies of one batch
     * of FE_BATCH elements, computed in parallel and added in element order. */
    double  *kbuf, *fbuf, *ebuf;
    double  *x2;                      /* 3 nn: the bordered step's K^-1 b, kept as the next first guess */
    double  *u_rest;                  /* 3 nn or NULL: the displacement at zero load, the
                                       * offset of a moved reference (fe_unload.h) */
} fe_model;

/* Reference geometry of every element; -1 naming the first inverted (or
 * flat) element. All elements active, nothing fixed, u = 0. Caller owns. */
fe_model *fe_model_create(const fe_mesh *mesh, const fe_model_opts *o, bct_error *err);
void      fe_model_destroy(fe_model *M);

/* Prescribes dof 3*node+comp to value (at full load). */
void fe_model_fix(fe_model *M, size_t node, int comp, double value);
/* Thesis 3.1 boundary conditions: chest wall nodes fixed, and the skin
 * surface nodes within band_m of the top and the bottom of the tissue. */
void fe_model_fix_anatomy(fe_model *M, double band_m);

/* Newton with the consistent tangent and an energy backtracking line search.
 * from_zero: start at u = 0 and apply the load in load_steps equal steps;
 * otherwise start from the current u (the last equilibrium) at full load
 * (to o.resolve_tol),
 * and, should that fail, start over from zero in load_steps steps. Nodes
 * that joined the active set get the average displacement of their
 * neighbours first. Returns 0 or -1 (no convergence, inversion). */
int fe_model_solve(fe_model *M, int load_steps, int from_zero, bct_error *err);

/* Gives element e the natural shape with node positions Xn (m) and the mass
 * mass_kg. -1 (nothing changed) when that shape is inverted or flat. */
int fe_model_set_natural(fe_model *M, size_t e, const double Xn[4][3], double mass_kg);
/* Moves the reference: every element's natural (stress-free) shape becomes
 * its nodes at X + D (D: 3 nn, m), with the mass rho V of that shape, and
 * the load ramp of a solve from zero starts at u = D (the rest state). The
 * mesh keeps its nodes at X, so u stays the displacement from the mesh:
 * the deformed positions are X + u as before. -1 (the model half changed:
 * set it again or destroy it) when D inverts an element. */
int fe_model_set_reference_offset(fe_model *M, const double *D, bct_error *err);

/* Elements marked born take their current node positions as their natural
 * shape, and the mass rho V of it; born is cleared. fe_model_solve does this
 * after extending u onto nodes that rejoined. */
void fe_model_give_birth(fe_model *M);

/* The current positions X + u of the nodes of e (m). */
void fe_model_positions(const fe_model *M, size_t e, double x[4][3]);

/* Deformed volume of the fluid elements (m^3). */
double fe_model_fluid_volume(const fe_model *M);

/* Orders the unknowns of the nodes of the elements with near_elem[e] != 0
 * last in the factor (fe_sparse_set_near), instead of the nodes of the
 * elements absent at the first solve. Before the first solve only. */
void fe_model_set_near(fe_model *M, const uint8_t *near_elem);

/* Cauchy stress, strain and strain energy (eq. 3.3) of element e. */
void   fe_model_stress_strain(const fe_model *M, size_t e, double sigma[3][3], double eps[3][3]);
double fe_model_element_energy(const fe_model *M, size_t e);

/* Material of element e after the skin scale. */
void fe_model_material(const fe_model *M, size_t e, double *mu, double *lambda, double *rho);

/* R and the tangent K at load factor t, from the current u, on the current
 * active set (tests: threaded against one thread). 0, or -1 (inverted). */
int fe_model_assemble(fe_model *M, double t);

/* Internal force minus load at full load, fixed dofs zeroed (tests). */
double fe_model_residual_norm(fe_model *M);

#endif
