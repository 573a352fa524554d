/* fe_model.c - assembly, boundary conditions and the Newton solver with load
 * steps and a line search (DESIGN 7.4, thesis 3.1). */
#include "fe_model.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

void fe_model_material(const fe_model *M, size_t e, double *mu, double *lambda, double *rho)
{
    uint8_t lab = M->mesh->label[e];
    double s = lab == FE_SKIN ? M->mesh->skin_scale : 1.0;
    *mu = s * M->o.mat[lab].mu, *lambda = s * M->o.mat[lab].lambda, *rho = M->o.mat[lab].rho;
    if (M->own[e])
        *mu = M->mu_e[e], *lambda = M->lam_e[e];
}

/* The element's displacement from its natural shape: u - off (off = 0 for
 * tissue born in the reference, so then exactly u). */
static void gather(const fe_model *M, const double *u, size_t e, double ue[12])
{
    const double *off = M->off + 12 * e;
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++)
            ue[3 * a + d] = u[3 * M->mesh->tet[4 * e + a] + d] - off[3 * a + d];
}

/* The pressure acting on element e: the seroma's, in a fluid element. */
static double pressure(const fe_model *M, size_t e)
{
    return M->fluid[e] && M->v_target > 0 ? M->p : 0.0;
}

/* Elements per batch of the threaded assembly: 4096 element matrices are
 * 4.7 MB, about the size of the caches. */
#define FE_BATCH 4096

static int geometry(fe_model *M, bct_error *err)
{
    const fe_mesh *m = M->mesh;
    for (size_t e = 0; e < m->ne; e++) {
        double X[4][3];
        for (int a = 0; a < 4; a++)
            for (int d = 0; d < 3; d++)
                X[a][d] = m->X[3 * m->tet[4 * e + a] + d];
        M->V0[e] = fe_tet_geometry(X, (double(*)[3])(M->dN + 12 * e));
        if (!(M->V0[e] > 0))
            return bct_error_set(err, "mesh: element %zu is inverted or flat (reference volume %g mm^3)", e,
                                 M->V0[e] * 1e9);
    }
    return 0;
}

/* The voxel-corner indices of the nodes, which the multigrid coarsens
 * (FE_SOLVER_MG); nothing for a mesh without a voxel grid. */
static int set_grid(fe_model *M)
{
    const fe_mesh *m = M->mesh;
    if (!(m->h_m[0] > 0 && m->h_m[1] > 0 && m->h_m[2] > 0))
        return 0;
    int32_t *ijk = malloc(3 * m->nn * sizeof *ijk);
    if (!ijk)
        return -1;
    for (size_t q = 0; q < 3 * m->nn; q++)
        ijk[q] = (int32_t)lround((m->X[q] - m->origin_m[q % 3]) / m->h_m[q % 3]);
    int rc = fe_sparse_set_grid(M->K, ijk, M->bc);
    free(ijk);
    return rc;
}

fe_model *fe_model_create(const fe_mesh *mesh, const fe_model_opts *o, bct_error *err)
{
    fe_model *M = calloc(1, sizeof *M);
    if (!M)
        return bct_error_set(err, "model: out of memory"), NULL;
    size_t nn = mesh->nn, ne = mesh->ne;
    M->mesh = mesh, M->o = *o;
    M->dN = malloc(12 * ne * sizeof(double));
    M->V0 = malloc(ne * sizeof(double));
    M->active = malloc(ne);
    M->bc = calloc(3 * nn, 1);
    M->mask = calloc(3 * nn, 1);
    M->node_on = calloc(nn, 1);
    M->u_bc = calloc(3 * nn, sizeof(double));
    M->u = calloc(3 * nn, sizeof(double));
    M->fext = calloc(3 * nn, sizeof(double));
    M->R = calloc(3 * nn, sizeof(double));
    M->du = calloc(3 * nn, sizeof(double));
    M->ut = calloc(3 * nn, sizeof(double));
    M->off = calloc(12 * ne, sizeof(double));
    M->Vref = malloc(ne * sizeof(double));
    M->mass = malloc(ne * sizeof(double));
    M->born = calloc(ne, 1);
    M->own = calloc(ne, 1);
    M->mu_e = calloc(ne, sizeof(double));
    M->lam_e = calloc(ne, sizeof(double));
    M->fluid = calloc(ne, 1);
    M->kbuf = malloc(144 * FE_BATCH * sizeof(double)), M->fbuf = malloc(12 * FE_BATCH * sizeof(double));
    M->ebuf = malloc(FE_BATCH * sizeof(double));
    if (!M->kbuf || !M->fbuf || !M->ebuf ||!M->dN || !M->V0 || !M->active || !M->bc || !M->mask || !M->node_on || !M->u_bc || !M->u || !M->fext ||
        !M->R || !M->du || !M->ut || !M->off || !M->Vref || !M->mass || !M->born || !M->own || !M->mu_e ||
        !M->lam_e || !M->fluid) {
        fe_model_destroy(M);
        return bct_error_set(err, "model: out of memory for %zu nodes", nn), NULL;
    }
    memset(M->active, 1, ne);
    if (geometry(M, err)) {
        fe_model_destroy(M);
        return NULL;
    }
    for (size_t e = 0; e < ne; e++) {
        M->Vref[e] = M->V0[e];
        M->mass[e] = o->mat[mesh->label[e]].rho * M->V0[e];
    }
    M->K = fe_sparse_create(nn, ne, mesh->tet, err);
    if (!M->K || set_grid(M)) {
        if (M->K)
            bct_error_set(err, "model: out of memory for the lattice of %zu nodes", nn);
        fe_model_destroy(M);
        return NULL;
    }
    return M;
}

void fe_model_destroy(fe_model *M)
{
    if (!M)
        return;
    fe_sparse_destroy(M->K);
    free(M->dN), free(M->V0), free(M->active), free(M->bc), free(M->mask), free(M->node_on);
    free(M->u_bc), free(M->u), free(M->fext), free(M->R), free(M->du), free(M->ut);
    free(M->u_rest);
    free(M->off), free(M->Vref), free(M->mass), free(M->born), free(M->own), free(M->mu_e), free(M->lam_e);
    free(M->fluid), free(M->kbuf), free(M->fbuf), free(M->ebuf), free(M->x2);
    free(M);
}

void fe_model_fix(fe_model *M, size_t node, int comp, double value)
{
    M->bc[3 * node + comp] = 1;
    M->u_bc[3 * node + comp] = value;
}

void fe_model_fix_anatomy(fe_model *M, double band_m)
{
    const fe_mesh *m = M->mesh;
    double zmin = 1e300, zmax = -1e300;
    for (size_t a = 0; a < m->nn; a++)
        zmin = fmin(zmin, m->X[3 * a + 2]), zmax = fmax(zmax, m->X[3 * a + 2]);
    for (size_t a = 0; a < m->nn; a++) {
        double z = m->X[3 * a + 2];
        int band = m->surface[a] && (z >= zmax - band_m || z <= zmin + band_m);
        if (m->chest[a] || band)
            for (int d = 0; d < 3; d++)
                fe_model_fix(M, a, d, 0.0);
    }
}

/* Lumped gravity: a linear tetrahedron gives each node a quarter of its
 * weight (exact for a constant body force). The mass is rho times the
 * reference volume, that of the birth shape for tissue born deformed. */
static void external_force(fe_model *M)
{
    const fe_mesh *m = M->mesh;
    memset(M->fext, 0, 3 * m->nn * sizeof(double));
    for (size_t e = 0; e < m->ne; e++) {
        if (!M->active[e])
            continue;
        for (int a = 0; a < 4; a++)
            for (int d = 0; d < 3; d++)
                M->fext[3 * m->tet[4 * e + a] + d] += 0.25 * M->mass[e] * M->o.gravity[d];
    }
}

void fe_model_positions(const fe_model *M, size_t e, double x[4][3])
{
    const fe_mesh *m = M->mesh;
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++) {
            size_t q = 3 * (size_t)m->tet[4 * e + a] + d;
            x[a][d] = m->X[q] + M->u[q];
        }
}

int fe_model_set_natural(fe_model *M, size_t e, const double Xn[4][3], double mass_kg)
{
    double dN[4][3];
    double V = fe_tet_geometry(Xn, dN);
    if (!(V > 1e-6 * M->Vref[e]))
        return -1;
    memcpy(M->dN + 12 * e, dN, sizeof dN);
    M->V0[e] = V;
    M->mass[e] = mass_kg;
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++)
            M->off[12 * e + 3 * a + d] = Xn[a][d] - M->mesh->X[3 * (size_t)M->mesh->tet[4 * e + a] + d];
    return 0;
}

int fe_model_set_reference_offset(fe_model *M, const double *D, bct_error *err)
{
    size_t nn = M->mesh->nn, ne = M->mesh->ne;
    if (!M->u_rest && !(M->u_rest = malloc(3 * nn * sizeof *M->u_rest)))
        return bct_error_set(err, "mechanics: out of memory for the reference offset");
    for (size_t e = 0; e < ne; e++) {
        double Xn[4][3], dN[4][3], mu, lam, rho;
        for (int a = 0; a < 4; a++)
            for (int d = 0; d < 3; d++) {
                size_t i = 3 * (size_t)M->mesh->tet[4 * e + a] + d;
                Xn[a][d] = M->mesh->X[i] + D[i];
            }
        fe_model_material(M, e, &mu, &lam, &rho);
        if (fe_model_set_natural(M, e, Xn, rho * fe_tet_geometry(Xn, dN)))
            return bct_error_set(err, "mechanics: the moved reference inverts element %zu", e);
    }
    memcpy(M->u_rest, D, 3 * nn * sizeof *D);
    return 0;
}

/* Elements marked born take the shape their nodes have now as their natural
 * one: born stress-free in the deformed configuration, with the mass of
 * that shape. One that would be flat keeps its old shape. */
void fe_model_give_birth(fe_model *M)
{
    for (size_t e = 0; e < M->mesh->ne; e++) {
        if (!M->born[e])
            continue;
        double x[4][3], mu, lam, rho, dN[4][3];
        fe_model_positions(M, e, x);
        fe_model_material(M, e, &mu, &lam, &rho);
        fe_model_set_natural(M, e, x, rho * fe_tet_geometry(x, dN));
        M->born[e] = 0;
    }
}

double fe_model_fluid_volume(const fe_model *M)
{
    double V = 0, ue[12];
    for (size_t e = 0; e < M->mesh->ne; e++)
        if (M->active[e] && M->fluid[e]) {
            gather(M, M->u, e, ue);
            V += fe_tet_volume((const double(*)[3])(M->dN + 12 * e), M->V0[e], ue, NULL);
        }
    return V;
}

/* b = d(fluid volume)/du with the masked dofs zeroed. */
static void fluid_gradient(fe_model *M, double *b)
{
    const fe_mesh *m = M->mesh;
    double ue[12], ge[12];
    memset(b, 0, 3 * m->nn * sizeof(double));
    for (size_t e = 0; e < m->ne; e++)
        if (M->active[e] && M->fluid[e]) {
            gather(M, M->u, e, ue);
            fe_tet_volume((const double(*)[3])(M->dN + 12 * e), M->V0[e], ue, ge);
            for (int a = 0; a < 4; a++)
                for (int d = 0; d < 3; d++)
                    b[3 * m->tet[4 * e + a] + d] += ge[3 * a + d];
        }
    for (size_t i = 0; i < 3 * m->nn; i++)
        if (M->mask[i])
            b[i] = 0;
}

/* A node that rejoins the active set (the cavity shrank) gets the mean
 * displacement of its active neighbours, a few Jacobi sweeps deep, so that
 * Newton starts from a shape without inverted elements. */
static void extend_displacement(fe_model *M, const uint8_t *was_on)
{
    const fe_mesh *m = M->mesh;
    double *sum = M->ut;
    int *cnt = calloc(m->nn, sizeof *cnt);
    uint8_t *known = malloc(m->nn);
    if (!cnt || !known) {
        free(cnt), free(known);
        return;
    }
    memcpy(known, was_on, m->nn);
    for (int sweep = 0; sweep < 64; sweep++) {
        memset(sum, 0, 3 * m->nn * sizeof(double));
        memset(cnt, 0, m->nn * sizeof *cnt);
        for (size_t e = 0; e < m->ne; e++)
            for (int a = 0; a < 4; a++)
                for (int b = 0; b < 4; b++) {
                    int32_t i = m->tet[4 * e + a], j = m->tet[4 * e + b];
                    if (known[i] || !known[j] || !M->node_on[i])
                        continue;
                    for (int d = 0; d < 3; d++)
                        sum[3 * i + d] += M->u[3 * j + d];
                    cnt[i]++;
                }
        int added = 0;
        for (size_t i = 0; i < m->nn; i++)
            if (cnt[i]) {
                for (int d = 0; d < 3; d++)
                    M->u[3 * i + d] = M->bc[3 * i + d] ? M->u[3 * i + d] : sum[3 * i + d] / cnt[i];
                known[i] = 1, added = 1;
            }
        if (!added)
            break;
    }
    free(cnt), free(known);
}

/* node_on and mask from the active elements; extends u onto new nodes. */
static void update_active_nodes(fe_model *M, int extend)
{
    const fe_mesh *m = M->mesh;
    uint8_t *was = malloc(m->nn);
    if (was)
        memcpy(was, M->node_on, m->nn);
    memset(M->node_on, 0, m->nn);
    for (size_t e = 0; e < m->ne; e++)
        if (M->active[e])
            for (int a = 0; a < 4; a++)
                M->node_on[m->tet[4 * e + a]] = 1;
    if (was && extend)
        extend_displacement(M, was);
    free(was);
    for (size_t i = 0; i < 3 * m->nn; i++)
        M->mask[i] = M->bc[i] || !M->node_on[i / 3];
}

/* Force (and tangent when Ke) of element e at u into fe, Ke, and when
 * energy its strain energy (fe_tet_energy_p, the bits potential() gets):
 * -1 inverted. */
static int element_force(const fe_model *M, const double *u, size_t e, double *fe, double *Ke, double *energy)
{
    double mu, lam, rho, ue[12];
    int law = M->fluid[e] ? FE_NEOHOOKEAN : M->o.law;
    const double(*dN)[3] = (const double(*)[3])(M->dN + 12 * e);
    fe_model_material(M, e, &mu, &lam, &rho);
    gather(M, u, e, ue);
    if (fe_tet_force_p(law, mu, lam, pressure(M, e), dN, M->V0[e], ue, fe, Ke, NULL))
        return -1;
    if (energy) {
        *energy = 0;
        return fe_tet_energy_p(law, mu, lam, pressure(M, e), dN, M->V0[e], ue, energy);
    }
    return 0;
}

/* Element forces and tangents (and energies into ebuf when with_E) of the
 * batch e0 .. e0 + nb in parallel (each element's numbers do not depend on
 * the thread); 1 when one is inverted. */
static int batch_forces(fe_model *M, size_t e0, long nb, int with_K, int with_E)
{
    int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad) if (M->mesh->ne > FE_THREADS_FROM)
    for (long k = 0; k < nb; k++)
        if (M->active[e0 + (size_t)k])
            bad |= element_force(M, M->u, e0 + (size_t)k, M->fbuf + 12 * k, with_K ? M->kbuf + 144 * k : NULL,
                                 with_E ? M->ebuf + k : NULL) != 0;
    return bad;
}

/* Adds the batch to R and K: each thread owns the nodes of its part
 * (fe_sparse_node_part) and adds, in element order, what falls on them, so
 * every entry is summed in element order whatever the number of threads:
 * the same bits as one thread. */
static void batch_scatter(fe_model *M, size_t e0, long nb, int with_K)
{
    const int32_t *tet = M->mesh->tet;
#pragma omp parallel if (M->mesh->ne > FE_THREADS_FROM)
    {
        int part = omp_get_thread_num(), nparts = omp_get_num_threads();
        for (long k = 0; k < nb; k++) {
            size_t e = e0 + (size_t)k;
            if (!M->active[e])
                continue;
            for (int a = 0; a < 4; a++) {
                int32_t node = tet[4 * e + a];
                for (int d = 0; d < 3 && fe_sparse_node_part(node, nparts) == part; d++)
                    M->R[3 * node + d] += M->fbuf[12 * k + 3 * a + d];
            }
            if (with_K)
                fe_sparse_add_element_part(M->K, e, M->kbuf + 144 * k, M->mask, part, nparts);
        }
    }
}

static double minus_external_work(double E, const fe_model *M, const double *u, double t);

/* R = f_int(u) - t f_ext with masked dofs zeroed, and K when with_K; when
 * E, the total potential at u too, bit for bit potential()'s (the line
 * search's start energy, here from elements already in the cache). The
 * masked dofs get a unit-scaled identity so the system stays regular.
 * Returns -1 when an element is inverted. Batches of FE_BATCH elements,
 * computed and added by all threads (batch_forces, batch_scatter). */
static int assemble(fe_model *M, double t, int with_K, double *E)
{
    const fe_mesh *m = M->mesh;
    double t0 = now(), Esum = 0;
    for (size_t i = 0; i < 3 * m->nn; i++)
        M->R[i] = -t * M->fext[i];
    if (with_K)
        fe_sparse_zero(M->K);
    for (size_t e0 = 0; e0 < m->ne; e0 += FE_BATCH) {
        long nb = (long)(m->ne - e0 < FE_BATCH ? m->ne - e0 : FE_BATCH);
        if (batch_forces(M, e0, nb, with_K, E != NULL))
            return -1;
        for (long k = 0; E && k < nb; k++)
            if (M->active[e0 + (size_t)k])
                Esum += M->ebuf[k];
        batch_scatter(M, e0, nb, with_K);
    }
    if (E)
        *E = minus_external_work(Esum, M, M->u, t);
    double dsum = 0;
    size_t nfree = 0;
    for (size_t i = 0; i < 3 * m->nn; i++)
        if (M->mask[i])
            M->R[i] = 0;
        else if (with_K)
            dsum += fe_sparse_diag(M->K, i), nfree++;
    if (with_K)
        for (size_t i = 0; i < 3 * m->nn; i++)
            if (M->mask[i])
                fe_sparse_add_diag(M->K, i, nfree ? dsum / nfree : 1.0);
    M->log.t_assemble += now() - t0;
    if (with_K)
        M->log.n_tangent++;
    else
        M->log.n_residual++;
    return 0;
}

int fe_model_assemble(fe_model *M, double t)
{
    update_active_nodes(M, 0);
    external_force(M);
    return assemble(M, t, 1, NULL);
}

/* Total potential energy at u: sum V0 W - t f_ext . u; +inf when inverted.
 * Element energies in parallel, summed in element order (each is added to
 * 0 first, exactly itself, so the sum has the bits of a serial one). */
static double potential(fe_model *M, const double *u, double t)
{
    const fe_mesh *m = M->mesh;
    double E = 0;
    for (size_t e0 = 0; e0 < m->ne; e0 += FE_BATCH) {
        long nb = (long)(m->ne - e0 < FE_BATCH ? m->ne - e0 : FE_BATCH);
        int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad) if (m->ne > FE_THREADS_FROM)
        for (long k = 0; k < nb; k++) {
            size_t e = e0 + (size_t)k;
            double mu, lam, rho, ue[12];
            M->ebuf[k] = 0;
            if (!M->active[e])
                continue;
            fe_model_material(M, e, &mu, &lam, &rho);
            gather(M, u, e, ue);
            bad |= fe_tet_energy_p(M->fluid[e] ? FE_NEOHOOKEAN : M->o.law, mu, lam, pressure(M, e),
                                   (const double(*)[3])(M->dN + 12 * e), M->V0[e], ue, &M->ebuf[k]) != 0;
        }
        if (bad)
            return INFINITY;
        for (long k = 0; k < nb; k++)
            if (M->active[e0 + (size_t)k])
                E += M->ebuf[k];
    }
    return minus_external_work(E, M, u, t);
}

/* E - t f_ext . u over the free dofs, subtracted in dof order. */
static double minus_external_work(double E, const fe_model *M, const double *u, double t)
{
    for (size_t i = 0; i < 3 * M->mesh->nn; i++)
        if (!M->mask[i])
            E -= t * M->fext[i] * u[i];
    return E;
}


/* Backtracking along du: Armijo on the potential; near convergence, where
 * the energy change drowns in rounding, the full step is taken unless it
 * inverts an element. Returns the step length, 0 if none works. */
static double line_search(fe_model *M, double t, int near, double E0)
{
    size_t n = 3 * M->mesh->nn;
    double slope = 0, alpha = 1.0, t0 = now();
    int found = 0;
    for (size_t i = 0; i < n; i++)
        slope += M->R[i] * M->du[i];
    /* Near convergence (and for the seroma) only inversions count: E0
     * (the potential at u, from the assembly) is not used. */
    for (int k = 0; k < 30; k++, alpha *= 0.5) {
        for (size_t i = 0; i < n; i++)
            M->ut[i] = M->u[i] + alpha * M->du[i];
        double E = potential(M, M->ut, t);
        if (isinf(E))
            continue;
        if ((found = near || slope >= 0 || E <= E0 + 1e-4 * alpha * slope))
            break;
    }
    M->log.t_line += now() - t0;
    return found ? alpha : 0;
}

/* The seroma's volume constraint is on: fluid elements present and a target. */
static int constrained(const fe_model *M)
{
    if (!(M->v_target > 0))
        return 0;
    for (size_t e = 0; e < M->mesh->ne; e++)
        if (M->active[e] && M->fluid[e])
            return 1;
    return 0;
}

static double norm2(const double *x, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += x[i] * x[i];
    return sqrt(s);
}

/* K x = b to the relative tolerance eta when the solver is iterative (CG
 * on an earlier factor, or the multigrid, which always is), else exactly. */
static int linear_solve(fe_model *M, const double *b, double *x, double eta, int warm, bct_error *err)
{
    if (M->o.solver == FE_SOLVER_MG)
        return fe_sparse_solve_mg(M->K, b, x, eta, warm, err);
    return M->o.reuse_factor ? fe_sparse_solve_reuse(M->K, M->o.solver, b, x, eta, err)
                             : fe_sparse_solve(M->K, M->o.solver, b, x, err);
}

/* The constraint's relative tolerance on the fluid volume. */
static const double fluid_vol_tol = 1e-7;

/* Bordered Newton step for the seroma (the pressure p is the multiplier of
 * the volume constraint c = V(u) - V_target = 0): with R(u, p) = f_int -
 * f_ext - p b, b = dV/du, the linearisation K du - b dp = -R, b.du = -c
 * gives du = x1 + dp x2 with K x1 = -R (already in du) and K x2 = b, and
 * dp = -(c + b.x1) / b.x2. Two solves with one factor per iteration. */
static int bordered(fe_model *M, const double *b, double c, double eta, double *dp, bct_error *err)
{
    size_t n = 3 * M->mesh->nn;
    if (!M->x2 && !(M->x2 = calloc(n, sizeof *M->x2)))
        return bct_error_set(err, "mechanics: out of memory for the seroma constraint");
    /* K x2 = b changes little from one iteration to the next: an iterative
     * solver starts from the last x2. */
    double *x2 = M->x2;
    int rc = linear_solve(M, b, x2, eta, 1, err);
    double bx1 = 0, bx2 = 0;
    for (size_t i = 0; i < n && !rc; i++)
        bx1 += b[i] * M->du[i], bx2 += b[i] * x2[i];
    *dp = rc || bx2 == 0 ? 0 : -(c + bx1) / bx2;
    for (size_t i = 0; i < n && !rc; i++)
        M->du[i] += *dp * x2[i];
    return rc;
}

/* Newton at load factor t from the current u, to ||R|| <= tol max(load,
 * first residual) (and the seroma volume to fluid_vol_tol); eta_max caps
 * the CG tolerance (below). */
static int newton_iterate(fe_model *M, double *b, double t, double tol, double eta_max, int step, bct_error *err)
{
    size_t n = 3 * M->mesh->nn;
    int con = b != NULL;
    double ref = t * norm2(M->fext, n), r0 = 0, c = 0, dp = 0, E0 = 0;
    for (size_t i = 0; i < n; i++)
        if (M->bc[i])
            M->u[i] = t * M->u_bc[i];
    M->log.n_res = 0;
    /* The last linear solve was aimed at the Newton tolerance (eta below):
     * the residual is expected to pass, and the tangent is assembled only
     * if it does not (every converged solve saves the tangent of its last
     * assembly: one of three in a coupled step's re-solve). */
    int expect_done = 0;
    for (int it = 0; it <= M->o.max_newton; it++) {
        if (assemble(M, t, !expect_done, con ? NULL : &E0))
            return bct_error_set(err, "mechanics: an element is inverted at the start of Newton iteration %d of load step %d",
                                 it, step);
        double r = norm2(M->R, n);
        if (it == 0)
            r0 = r;
        if (M->log.n_res < FE_MAX_LOG)
            M->log.res[M->log.n_res++] = r;
        double target = tol * fmax(ref, r0);
        if (con) { /* the fluid's force p b is a load too (there may be no gravity) */
            c = fe_model_fluid_volume(M) - M->v_target;
            fluid_gradient(M, b);
            target = fmax(target, tol * fabs(M->p) * norm2(b, n));
        }
        if ((r <= target || r == 0) && (!con || fabs(c) <= fluid_vol_tol * M->v_target)) {
            M->log.iters[step < FE_MAX_LOG ? step : FE_MAX_LOG - 1] = it;
            return 0;
        }
        if (expect_done && assemble(M, t, 1, con ? NULL : &E0)) /* the same u: R and E0 again, and K */
            return bct_error_set(err, "mechanics: an element is inverted in Newton iteration %d of load step %d", it, step);
        for (size_t i = 0; i < n; i++)
            M->R[i] = -M->R[i];
        /* Inexact Newton: the linear tolerance shrinks with the residual, so
         * the convergence stays quadratic (Eisenstat-Walker style), but no
         * further than the step needs: the residual after a step is about
         * eta r plus a term quadratic in r, so eta = target / 2r reaches the
         * Newton tolerance; solving the last system tighter buys nothing
         * (Eisenstat & Walker, SIAM J. Sci. Comput. 17 (1996) 16, safeguard
         * against oversolving). The cap eta_max far from the solution: in
         * bench_fe (3.6 mm) caps of 1e-3 / 1e-2 / 1e-1 took 95 / 70 / 99 CG
         * iterations for the gravity solve, with 12 / 12 / 14 Newton steps,
         * and 49 / 38 / 32 for the re-solve, with 5 Newton steps each. */
        double eta_final = fmin(0.1, 0.5 * target / r);
        double eta = fmax(fmin(eta_max, fmax(1e-12, r / fmax(ref, r0))), eta_final);
        expect_done = eta == eta_final;
        /* The multiplier needs a good b.x1. Replaying the default coupled
         * run's mechanics (bench_fe coupled), caps of 1e-3 / 3e-3 / 1e-2 took
         * 525 / 466 / 443 CG iterations with 40 / 40 / 42 Newton iterations. */
        if (con)
            eta = fmin(eta, 3e-3);
        int rc = linear_solve(M, M->R, M->du, eta, 0, err);
        for (size_t i = 0; i < n; i++)
            M->R[i] = -M->R[i];
        if (!rc && con)
            rc = bordered(M, b, c, eta, &dp, err);
        if (rc)
            return -1;
        /* With the constraint the potential at fixed p is no merit function:
         * only inversions shorten the step. */
        double alpha = line_search(M, t, con || r < 1e-4 * fmax(ref, r0), E0);
        if (alpha == 0)
            return bct_error_set(err, "mechanics: line search found no admissible step (every trial inverts an element) "
                                 "in load step %d, iteration %d", step, it);
        for (size_t i = 0; i < n; i++)
            M->u[i] += alpha * M->du[i];
        if (con)
            M->p += alpha * dp;
    }
    return bct_error_set(err, "mechanics: Newton did not converge in %d iterations in load step %d (residual %g N)",
                         M->o.max_newton, step, M->log.res[M->log.n_res - 1]);
}

/* Newton with, while the seroma's constraint is on, a buffer for b =
 * d(fluid volume)/du (recomputed each iteration, used by the tolerance and
 * the bordered step). */
static int newton(fe_model *M, double t, double tol, double eta_max, int step, bct_error *err)
{
    double *b = NULL;
    if (constrained(M) && !(b = malloc(3 * M->mesh->nn * sizeof *b)))
        return bct_error_set(err, "mechanics: out of memory for the seroma constraint");
    int rc = newton_iterate(M, b, t, tol, eta_max, step, err);
    free(b);
    return rc;
}

static int ramp(fe_model *M, int load_steps, bct_error *err)
{
    /* At zero load the equilibrium is the rest state: u = 0, or the offset
     * of a reference that was moved (fe_model_set_reference_offset). */
    if (M->u_rest)
        memcpy(M->u, M->u_rest, 3 * M->mesh->nn * sizeof(double));
    else
        memset(M->u, 0, 3 * M->mesh->nn * sizeof(double));
    M->log.load_steps = load_steps;
    for (int s = 1; s <= load_steps; s++)
        if (newton(M, (double)s / load_steps, M->o.tol, 1e-2, s - 1, err))
            return -1;
    return 0;
}

/* The unknowns of the nodes of the given elements, ordered last in the
 * factor so that a re-solve corrects them densely (fe_sparse_set_near). */
void fe_model_set_near(fe_model *M, const uint8_t *near_elem)
{
    const fe_mesh *m = M->mesh;
    uint8_t *near = calloc(3 * m->nn, 1);
    if (!near)
        return; /* only slower */
    for (size_t e = 0; e < m->ne; e++)
        if (near_elem[e])
            for (int a = 0; a < 4; a++)
                memset(near + 3 * m->tet[4 * e + a], 1, 3);
    fe_sparse_set_near(M->K, near);
    M->near_set = 1;
    free(near);
}

/* By default the near block is the cavity: the elements removed or holding
 * seroma fluid at the first solve, which change when the cavity heals. */
static void mark_near(fe_model *M)
{
    if (M->near_set)
        return;
    const fe_mesh *m = M->mesh;
    uint8_t *cav = malloc(m->ne);
    if (!cav)
        return; /* only slower */
    for (size_t e = 0; e < m->ne; e++)
        cav[e] = !M->active[e] || M->fluid[e];
    fe_model_set_near(M, cav);
    free(cav);
}

int fe_model_solve(fe_model *M, int load_steps, int from_zero, bct_error *err)
{
    double t0 = now();
    if (load_steps < 1)
        load_steps = 1;
    M->log.t_assemble = M->log.t_line = 0;
    M->log.n_tangent = M->log.n_residual = 0;
    update_active_nodes(M, !from_zero);
    fe_model_give_birth(M);
    external_force(M);
    mark_near(M); /* no-op once factorised (or after a checkpoint, the first solve) */
    if (!from_zero)
        fe_sparse_mark_changed(M->K);
    int rc;
    if (from_zero)
        rc = ramp(M, load_steps, err);
    else {
        M->log.load_steps = 1;
        rc = newton(M, 1.0, M->o.resolve_tol > 0 ? M->o.resolve_tol : M->o.tol, 0.1, 0, err);
        if (rc) /* a large change: start over with the ramp */
            rc = ramp(M, load_steps, err);
    }
    M->log.t_total = now() - t0;
    return rc;
}

void fe_model_stress_strain(const fe_model *M, size_t e, double sigma[3][3], double eps[3][3])
{
    double mu, lam, rho, ue[12];
    fe_model_material(M, e, &mu, &lam, &rho);
    gather(M, M->u, e, ue);
    fe_tet_stress_strain(M->o.law, mu, lam, (const double(*)[3])(M->dN + 12 * e), ue, sigma, eps);
}

double fe_model_element_energy(const fe_model *M, size_t e)
{
    if (!M->active[e])
        return 0;
    double s[3][3], eps[3][3];
    fe_model_stress_strain(M, e, s, eps);
    return fe_strain_energy(s, eps);
}

double fe_model_residual_norm(fe_model *M)
{
    update_active_nodes(M, 0);
    external_force(M);
    if (assemble(M, 1.0, 0, NULL))
        return INFINITY;
    return norm2(M->R, 3 * M->mesh->nn);
}
