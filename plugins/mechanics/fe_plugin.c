/* fe_plugin.c - parameters and the step of the FE mechanics plugins. */
#include "fe_plugin.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fe_output.h"
#include "fe_unload.h"

static int read_mesh(fe_plugin_state *st, bct_params *p, bct_error *err)
{
    const char *file;
    fe_phantom ph;
    if (bct_params_string(p, "labels_file", "", &file, err) ||
        bct_params_double(p, "semi_axis_x_mm", 100, 5, 500, &ph.semi_mm[0], err) ||
        bct_params_double(p, "semi_axis_y_mm", 90, 5, 500, &ph.semi_mm[1], err) ||
        bct_params_double(p, "semi_axis_z_mm", 95, 5, 500, &ph.semi_mm[2], err) ||
        bct_params_double(p, "skin_mm", 2, 0.1, 20, &ph.skin_mm, err) ||
        bct_params_double(p, "gland_fraction", 0.6, 0, 0.95, &ph.gland_fraction, err) ||
        bct_params_double(p, "voxel_mm", 5, 0.5, 50, &ph.voxel_mm, err))
        return -1;
    double skin_scale = 1.0;
    fe_labels *L = *file ? fe_labels_read_h5(file, err) : fe_labels_phantom(&ph, &skin_scale, err);
    if (!L)
        return -1;
    if (fe_labels_check_anatomy(L, err)) {
        if (*file) { /* name the file in the message */
            char msg[sizeof err->msg];
            snprintf(msg, sizeof msg, "%s", err->msg);
            bct_error_set(err, "%s: %s", file, msg);
        }
        fe_labels_destroy(L);
        return -1;
    }
    st->mesh = fe_mesh_from_labels(L, skin_scale, err);
    fe_labels_destroy(L);
    return st->mesh ? 0 : -1;
}

static int read_materials(fe_model_opts *o, bct_params *p, bct_error *err)
{
    static const char *const mu_key[] = {NULL, "mu_fat_kPa", "mu_gland_kPa", "mu_skin_kPa"};
    static const char *const nu_key[] = {NULL, "nu_fat", "nu_gland", "nu_skin"};
    static const double mu_def[] = {0, 1.0, 1.5, 30.0};
    double rho;
    if (bct_params_double(p, "density_kg_m3", 1000, 100, 5000, &rho, err))
        return -1;
    memset(o->mat, 0, sizeof o->mat);
    for (int l = FE_FAT; l <= FE_SKIN; l++) {
        double mu, nu;
        if (bct_params_double(p, mu_key[l], mu_def[l], 1e-3, 1e5, &mu, err) ||
            bct_params_double(p, nu_key[l], 0.45, 0.0, 0.499, &nu, err))
            return -1;
        o->mat[l].mu = 1e3 * mu;
        o->mat[l].lambda = fe_lame_lambda(1e3 * mu, nu);
        o->mat[l].rho = rho;
    }
    return 0;
}

enum { SOLVER_AUTO, SOLVER_DIRECT, SOLVER_MG };

static int read_solver_kind(bct_params *p, int *kind, bct_error *err)
{
    static const char *const kinds[] = {"auto", "direct", "mg", NULL};
    return bct_params_choice(p, "solver", "auto", kinds, kind, err);
}

/* auto: the multigrid from FE_MG_AUTO_DOFS unknowns, the direct solver
 * (linear_solver) below. Measured (README, Mechanics at scale): at 50k DOFs
 * (the default 5 mm phantom) the whole default coupled run took 49.5 s with
 * the multigrid against 94.8 s with CHOLMOD (step 0: 7.4 against 33.7 s), at
 * 128k the gravity solve 19.8 against 73.3 s, same answer to 1e-9 mm. With
 * the V-cycle by node blocks (2026-12-25) the multigrid also won every
 * smaller phantom measured: the default coupled run at 6, 7, 8 and 10 mm
 * (29.8k to 7.2k DOFs) 8.9 / 7.8 / 5.7 / 5.9 s against 16.0 / 13.6 / 9.2 /
 * 6.7 s, the gravity solve at 12 mm (4386 DOFs) 0.17 against 0.27 s. Below
 * that, not measured: CHOLMOD. Printed, so a run says what it used. */
#define FE_MG_AUTO_DOFS 4000

static void choose_solver(fe_model_opts *o, int kind, size_t dofs)
{
    int mg = kind == SOLVER_MG || (kind == SOLVER_AUTO && dofs >= FE_MG_AUTO_DOFS);
    if (mg)
        o->solver = FE_SOLVER_MG;
    fprintf(stderr, "mechanics: %zu DOFs, linear solver %s (solver = %s)\n", dofs,
            mg ? "CG + voxel multigrid" : o->solver == FE_SOLVER_UMFPACK ? "UMFPACK" : "CHOLMOD",
            kind == SOLVER_AUTO ? "auto" : kind == SOLVER_DIRECT ? "direct" : "mg");
}

/* Standing: gravity toward the feet (-z); supine (on the back): toward
 * the back (-y); prone (face down): away from the chest (+y). */
static void gravity_vector(int dir, double g, double out[3])
{
    double gv[3][3] = {{0, 0, -g}, {0, -g, 0}, {0, g, 0}};
    memcpy(out, gv[dir], 3 * sizeof *out);
}

/* imaged_posture: the posture the geometry (phantom or labels_file) was
 * imaged in, under gravity; none: it is the unloaded shape (the rule before
 * the surface issue). Otherwise the reference is moved to the unloaded
 * shape (fe_unload.h) before the first solve. */
static int read_imaged(fe_plugin_state *st, bct_params *p, double g, bct_error *err)
{
    static const char *const postures[] = {"none", "standing", "supine", "prone", NULL};
    int which;
    long it;
    if (bct_params_choice(p, "imaged_posture", "none", postures, &which, err) ||
        bct_params_int(p, "unload_max_iter", 40, 1, 1000, &it, err) ||
        bct_params_double(p, "unload_tol_mm", 0.01, 1e-6, 10, &st->unload_tol_mm, err))
        return -1;
    st->imaged = which > 0;
    st->unload_max_iter = (int)it;
    if (st->imaged)
        gravity_vector(which - 1, g, st->g_imaged);
    return 0;
}

/* The unloaded shape when the geometry was imaged under load, printed. */
static int unload(fe_plugin_state *st, bct_error *err)
{
    if (!st->imaged)
        return 0;
    if (!(st->ref_offset = malloc(3 * st->mesh->nn * sizeof *st->ref_offset)))
        return bct_error_set(err, "mechanics: out of memory");
    fe_unload_log lg;
    if (fe_unload(st->M, st->g_imaged, st->load_steps, st->unload_max_iter, 1e-3 * st->unload_tol_mm,
                  st->ref_offset, &lg, err))
        return -1;
    fprintf(stderr, "mechanics: unloaded shape: %d solves, %.2f s; the imaging load moved the skin %.2f mm, "
            "the reference moved %.2f mm at most, misfit %.4f mm\n", lg.iterations, lg.seconds, lg.first_mm,
            lg.max_offset_mm, lg.misfit_mm);
    return 0;
}

static int read_solver(fe_plugin_state *st, fe_model_opts *o, bct_params *p, double *band_mm, bct_error *err)
{
    static const char *const dirs[] = {"standing", "supine", "prone", NULL};
    static const char *const solvers[] = {"cholmod", "umfpack", NULL};
    double g;
    int dir, kind;
    long steps, maxit;
    if (bct_params_double(p, "gravity_m_s2", 9.81, 0, 100, &g, err) ||
        bct_params_choice(p, "gravity_dir", "standing", dirs, &dir, err) ||
        bct_params_int(p, "load_steps", 2, 1, 1000, &steps, err) ||
        bct_params_int(p, "newton_max_iter", 30, 1, 500, &maxit, err) ||
        bct_params_double(p, "newton_tol", 1e-8, 1e-14, 1e-2, &o->tol, err) ||
        bct_params_double(p, "resolve_tol", 1e-6, 1e-14, 1e-2, &o->resolve_tol, err) ||
        bct_params_choice(p, "linear_solver", "cholmod", solvers, &o->solver, err) ||
        bct_params_bool(p, "reuse_factor", 1, &o->reuse_factor, err) ||
        read_solver_kind(p, &kind, err) ||
        bct_params_double(p, "skin_fix_band_mm", 10, 0, 500, band_mm, err))
        return -1;
    /* resolve_tol: a re-solve follows every healing step; 1e-6 of the load
     * (0.09 N at 3.6 mm voxels: 9e-8 N) leaves its equilibrium about 1e-5 mm
     * from a solve from zero to newton_tol (the next Newton correction is
     * 50-110 mm per N of residual there; mechanics_plugin_resolve measures
     * 2e-6 mm and asserts < 1e-4 mm). */
    gravity_vector(dir, g, o->gravity);
    if (read_imaged(st, p, g, err))
        return -1;
    o->max_newton = (int)maxit;
    st->load_steps = (int)steps;
    choose_solver(o, kind, 3 * st->mesh->nn);
    return 0;
}

static int read_cavity(fe_plugin_state *st, bct_params *p, bct_error *err)
{
    /* 65 cm^3 (the thesis patient's cavity): r = (3 V / 4 pi)^(1/3). */
    double r65 = cbrt(3.0 * 65e3 / (4.0 * M_PI));
    const char *dir;
    if (bct_params_double(p, "cavity_radius_mm", r65, 0, 200, &st->cavity_radius_mm, err) ||
        bct_params_double(p, "tumour_center_mm_x", 25, -500, 500, &st->tumour_mm[0], err) ||
        bct_params_double(p, "tumour_center_mm_y", 40, -500, 500, &st->tumour_mm[1], err) ||
        bct_params_double(p, "tumour_center_mm_z", -25, -500, 500, &st->tumour_mm[2], err) ||
        bct_params_string(p, "output_dir", "", &dir, err))
        return -1;
    st->output_dir = *dir ? strdup(dir) : NULL;
    return 0;
}

/* How E reaches the lattice, and the healed breast's outcome. */
static int read_coupling(fe_plugin_state *st, bct_params *p, bct_error *err)
{
    static const char *const samplings[] = {"nodal", "element", NULL};
    static const char *const norms[] = {"initial", "step", NULL};
    double notch[2];
    if (bct_params_choice(p, "strain_sampling", "nodal", samplings, &st->sampling, err) ||
        bct_params_choice(p, "strain_normalisation", "initial", norms, &st->norm, err) ||
        bct_params_bool(p, "outcome", 1, &st->outcome_on, err) ||
        bct_params_double(p, "sternal_notch_mm_x", 110, -1000, 1000, &notch[0], err) ||
        bct_params_double(p, "sternal_notch_mm_z", 170, -1000, 1000, &notch[1], err))
        return -1;
    if (st->outcome_on && !(st->O = fe_outcome_create(st->mesh, notch, err)))
        return -1;
    return 0;
}

static int alloc_buffers(fe_plugin_state *st, bct_error *err)
{
    st->E = calloc(st->mesh->ne, sizeof *st->E);
    st->values = calloc(st->map.hcp.n, sizeof *st->values);
    st->raw = calloc(st->map.hcp.n, sizeof *st->raw);
    st->prev_active = calloc(st->mesh->ne, 1);
    st->cavity = calloc(st->mesh->ne, 1);
    st->tissue = calloc(st->mesh->ne, 1);
    st->fixed_node = calloc(st->mesh->nn, 1);
    if (!st->E || !st->values || !st->raw || !st->prev_active || !st->cavity || !st->tissue || !st->fixed_node)
        return bct_error_set(err, "mechanics: out of memory");
    return 0;
}

int fe_plugin_create(int law, const bct_domain *dom, bct_params *p, void **self, bct_error *err)
{
    fe_plugin_state *st = calloc(1, sizeof *st);
    if (!st)
        return bct_error_set(err, "mechanics: out of memory");
    fe_model_opts o;
    fe_healed_opts ho;
    memset(&o, 0, sizeof o);
    o.law = law;
    st->dom = dom;
    if (read_mesh(st, p, err) || read_materials(&o, p, err) || read_solver(st, &o, p, &st->band_mm, err) ||
        read_cavity(st, p, err) || fe_healed_read(&ho, p, err) || read_coupling(st, p, err) ||
        fe_map_init(&st->map, dom, st->tumour_mm, err) || !(st->M = fe_model_create(st->mesh, &o, err)) ||
        alloc_buffers(st, err)) {
        fe_plugin_destroy(st);
        return -1;
    }
    if (!(st->H = fe_healed_create(&ho, dom, st->mesh->ne))) {
        fe_plugin_destroy(st);
        return bct_error_set(err, "mechanics: out of memory");
    }
    st->mopts = o;
    fe_model_fix_anatomy(st->M, 1e-3 * st->band_mm);
    for (size_t i = 0; i < 3 * st->mesh->nn; i++)
        st->fixed_node[i / 3] |= st->M->bc[i];
    if (unload(st, err)) {
        fe_plugin_destroy(st);
        return -1;
    }
    *self = st;
    return 0;
}

void fe_plugin_destroy(void *self)
{
    fe_plugin_state *st = self;
    if (!st)
        return;
    fe_model_destroy(st->M);
    fe_healed_destroy(st->H);
    fe_outcome_destroy(st->O);
    fe_mesh_destroy(st->mesh);
    free(st->output_dir), free(st->E), free(st->values), free(st->empty), free(st->prev_active);
    free(st->cavity), free(st->tissue), free(st->fixed_node), free(st->raw), free(st->ref_offset);
    free(st);
}

/* The healing side's cavity of this step as an element mask: the sphere
 * until a cavity message comes. Returns 1 when there is a new mask. */
static int update_cavity(fe_plugin_state *st, const bct_inputs *in, bct_error *err)
{
    long rc;
    if (in->cavity) {
        free(st->empty);
        st->empty = NULL;
        rc = fe_cavity_lattice(st->M, &st->map, in->cavity, &st->empty, err);
    } else if (!st->solved) {
        double c[3] = {1e-3 * st->tumour_mm[0], 1e-3 * st->tumour_mm[1], 1e-3 * st->tumour_mm[2]};
        rc = fe_cavity_sphere(st->M, c, 1e-3 * st->cavity_radius_mm, err);
    } else {
        return 0;
    }
    if (rc < 0)
        return -1;
    for (size_t e = 0; e < st->mesh->ne; e++)
        st->cavity[e] = !st->M->active[e];
    return 1;
}

/* The intact breast under the same gravity, once: what the healed breast is
 * compared with. A model of its own, so that the coupled model's solver
 * state (factor, near block) is the one it would have without it. */
static int solve_preop(fe_plugin_state *st, bct_error *err)
{
    fe_model *P = fe_model_create(st->mesh, &st->mopts, err);
    if (!P)
        return -1;
    fe_model_fix_anatomy(P, 1e-3 * st->band_mm);
    int rc = st->ref_offset ? fe_model_set_reference_offset(P, st->ref_offset, err) : 0;
    rc = rc ? rc : fe_model_solve(P, st->load_steps, 1, err);
    if (!rc)
        fe_outcome_set_preop(st->O, P->u);
    fe_model_destroy(P);
    return rc;
}

/* The same in the coupled model itself, before its lumpectomy: the intact
 * breast first (its factor orders the cavity's unknowns last), then the
 * cavity as a re-solve from that equilibrium, which needs no factorisation
 * of its own. Saves a symbolic analysis and a factorisation; the old rule
 * (birth = reference) keeps the separate model, so its record stays the
 * one it always was. */
static int solve_preop_inline(fe_plugin_state *st, bct_error *err)
{
    fe_model *M = st->M;
    size_t ne = st->mesh->ne;
    uint8_t *keep = malloc(3 * ne);
    if (!keep)
        return bct_error_set(err, "mechanics: out of memory");
    memcpy(keep, M->active, ne), memcpy(keep + ne, M->fluid, ne), memcpy(keep + 2 * ne, M->own, ne);
    double target = M->v_target;
    fe_model_set_near(M, st->cavity);
    memset(M->active, 1, ne), memset(M->fluid, 0, ne);
    for (size_t e = 0; e < ne; e++)
        M->own[e] = st->cavity[e] ? 0 : M->own[e];
    M->v_target = 0;
    int rc = fe_model_solve(M, st->load_steps, 1, err);
    if (!rc)
        fe_outcome_set_preop(st->O, M->u);
    memcpy(M->active, keep, ne), memcpy(M->fluid, keep + ne, ne), memcpy(M->own, keep + 2 * ne, ne);
    M->v_target = target;
    free(keep);
    return rc;
}

/* Volume of the cavity elements with their nodes where they are now (m^3):
 * exact with seroma fluid, where every node is solved for. */
static double cavity_volume(const fe_plugin_state *st)
{
    double v = 0, x[4][3], dN[4][3];
    for (size_t e = 0; e < st->mesh->ne; e++)
        if (st->cavity[e]) {
            fe_model_positions(st->M, e, x);
            v += fe_tet_geometry(x, dN);
        }
    return v;
}

/* The outcome of this step, attached to the strain grid. */
static void outcome(fe_plugin_state *st, bct_grid *g)
{
    if (!st->O)
        return;
    const bct_outcome *oc = fe_outcome_compute(st->O, st->M->u, st->fixed_node);
    double *v = st->O->out.values, vr, vn;
    int fluid = st->M->v_target > 0;
    fe_healed_volumes(st->H, st->M, &vr, &vn);
    v[BCT_OUT_SEROMA_VOLUME] = fluid ? 1e9 * fe_model_fluid_volume(st->M) : 0;
    v[BCT_OUT_SEROMA_PRESSURE] = fluid ? st->M->p : 0;
    v[BCT_OUT_CAVITY_VOLUME] = 1e9 * cavity_volume(st);
    v[BCT_OUT_SCAR_VOLUME] = 1e9 * vn;
    g->outcome = oc;
}

static int write_files(fe_plugin_state *st, int step, bct_error *err)
{
    if (!st->output_dir)
        return 0;
    char path[4096];
    snprintf(path, sizeof path, "%s/mesh_step%04d.vtu", st->output_dir, step);
    if (fe_write_vtu(st->M, st->E, path, err))
        return -1;
    snprintf(path, sizeof path, "%s/skin_step%04d.ply", st->output_dir, step);
    return fe_write_ply(st->M, path, err);
}

/* E at the lattice sites over the normaliser: this step's maximum (the
 * thesis' E/Emax, renormalised every step) or, by default, the maximum of
 * the first step, so that stress relaxation (thesis fig. 4.10) shows as
 * falling values; values above that first maximum are kept (eq. 3.8 then
 * gives more proliferation there). */
static double normalise(fe_plugin_state *st, double mx)
{
    double ref = mx;
    if (st->norm == FE_NORM_INITIAL) {
        if (!(st->E_ref > 0))
            st->E_ref = mx;
        ref = st->E_ref;
    }
    for (size_t s = 0; s < st->map.hcp.n; s++)
        st->values[s] = ref > 0 ? (float)(st->raw[s] / ref) : 0.0f;
    return ref;
}

/* Element rule (sampling = element) without its normalisation. */
static void sample_elements(fe_plugin_state *st, double *mx)
{
    fe_sample_lattice(st->M, &st->map, st->E, st->empty, st->values, mx);
    for (size_t s = 0; s < st->map.hcp.n; s++)
        st->raw[s] = st->values[s] * *mx;
}

static int publish(fe_plugin_state *st, bct_outputs *out, bct_error *err)
{
    double mx, ref;
    long ne = (long)st->mesh->ne;
    /* Each element's E on its own, on threads (it was 0.17 s a step at 5 mm
     * on one thread while it took two eigen-decompositions, fe_law.c). */
#pragma omp parallel for schedule(static) if (ne > FE_THREADS_FROM)
    for (long e = 0; e < ne; e++) {
        st->tissue[e] = st->M->active[e] && !st->M->fluid[e];
        st->E[e] = st->tissue[e] ? fe_model_element_energy(st->M, (size_t)e) : 0;
    }
    if (st->sampling == FE_SAMPLE_ELEMENT && st->norm == FE_NORM_STEP) {
        fe_sample_lattice(st->M, &st->map, st->E, st->empty, st->values, &mx); /* as before, bit for bit */
        ref = mx;
    } else {
        if (st->sampling == FE_SAMPLE_ELEMENT)
            sample_elements(st, &mx);
        else if (fe_sample_lattice_nodal(st->M, &st->map, st->E, st->tissue, st->empty, st->raw, &mx))
            return bct_error_set(err, "mechanics: out of memory sampling the strain energy");
        ref = normalise(st, mx);
    }
    bct_grid *g = &out->grid;
    memset(g, 0, sizeof *g);
    g->layout = BCT_GRID_LATTICE;
    g->nx = st->map.hcp.nx, g->ny = st->map.hcp.ny, g->nz = st->map.hcp.nz;
    g->quantity = "strain_energy_normalised";
    g->unit = "1";
    g->max_value = ref;
    g->unit_raw = "J/m^3";
    g->values = st->values;
    out->metric = mx;
    outcome(st, g);
    return 0;
}

/* Solves this step's model. The first time, the pre-op breast comes first
 * (for the outcome): in the coupled model itself, so that the lumpectomy is
 * a re-solve, or, under the old rule, in a model of its own. */
static int solve(fe_plugin_state *st, bct_error *err)
{
    int from_zero = !st->solved;
    if (!st->solved && st->O) {
        if (st->H->o.birth != FE_BIRTH_CURRENT ? solve_preop(st, err) : solve_preop_inline(st, err))
            return -1;
        from_zero = st->H->o.birth != FE_BIRTH_CURRENT;
    }
    if (fe_model_solve(st->M, st->load_steps, from_zero, err))
        return -1;
    fe_healed_after_solve(st->H, st->M);
    st->t_last_solve = st->M->log.t_total;
    memcpy(st->prev_active, st->M->active, st->mesh->ne);
    st->solved = 1;
    return 0;
}

int fe_plugin_step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    fe_plugin_state *st = self;
    if (update_cavity(st, in, err) < 0)
        return -1;
    /* Without a new mask the cavity is as before; scar still ages. */
    int changed = fe_healed_update(st->H, st->M, st->cavity, in->t_days) || !st->solved;
    st->t_days = in->t_days;
    st->t_last_solve = 0;
    if (changed && solve(st, err))
        return -1;
    if (publish(st, out, err))
        return -1;
    return write_files(st, in->step, err);
}

int fe_plugin_save(void *self, bct_state_writer *w)
{
    fe_plugin_state *st = self;
    int32_t solved = st->solved;
    if (w->put(w->ctx, "solved", &solved, sizeof solved) ||
        w->put(w->ctx, "u", st->M->u, 3 * st->mesh->nn * sizeof(double)) ||
        w->put(w->ctx, "active", st->prev_active, st->mesh->ne) ||
        w->put(w->ctx, "cavity", st->cavity, st->mesh->ne) || w->put(w->ctx, "E_ref", &st->E_ref, sizeof st->E_ref) ||
        w->put(w->ctx, "t_days", &st->t_days, sizeof st->t_days) || fe_healed_save(st->H, st->M, w) ||
        (st->O && w->put(w->ctx, "u_preop", st->O->x_pre, 3 * st->mesh->nn * sizeof(double))))
        return -1;
    return 0;
}

int fe_plugin_load(void *self, bct_state_reader *r)
{
    fe_plugin_state *st = self;
    int32_t solved;
    if (r->get(r->ctx, "solved", &solved, sizeof solved) ||
        r->get(r->ctx, "u", st->M->u, 3 * st->mesh->nn * sizeof(double)) ||
        r->get(r->ctx, "active", st->prev_active, st->mesh->ne) ||
        r->get(r->ctx, "cavity", st->cavity, st->mesh->ne) || r->get(r->ctx, "E_ref", &st->E_ref, sizeof st->E_ref) ||
        r->get(r->ctx, "t_days", &st->t_days, sizeof st->t_days) || fe_healed_load(st->H, st->M, r, st->t_days) ||
        (st->O && r->get(r->ctx, "u_preop", st->O->x_pre, 3 * st->mesh->nn * sizeof(double))))
        return -1;
    if (st->O) { /* x_pre was saved: normals and areas from it */
        double *u = malloc(3 * st->mesh->nn * sizeof *u);
        if (!u)
            return -1;
        for (size_t i = 0; i < 3 * st->mesh->nn; i++)
            u[i] = st->O->x_pre[i] - st->mesh->X[i];
        fe_outcome_set_preop(st->O, u);
        free(u);
    }
    st->solved = solved;
    memcpy(st->M->active, st->prev_active, st->mesh->ne);
    /* The node set of that equilibrium, so a re-solve extends from it. */
    memset(st->M->node_on, 0, st->mesh->nn);
    for (size_t e = 0; e < st->mesh->ne; e++)
        if (st->M->active[e])
            for (int a = 0; a < 4; a++)
                st->M->node_on[st->mesh->tet[4 * e + a]] = 1;
    return 0;
}

void fe_plugin_nipple(const fe_plugin_state *st, double u[3])
{
    for (int d = 0; d < 3; d++)
        u[d] = st->mesh->nipple >= 0 ? st->M->u[3 * st->mesh->nipple + d] : 0;
}
