/* fe_plugin.c - parameters and the step of the FE mechanics plugins. */
#include "fe_plugin.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fe_output.h"

/* Lame lambda from shear modulus and Poisson ratio. */
static double lame_lambda(double mu, double nu)
{
    return 2.0 * mu * nu / (1.0 - 2.0 * nu);
}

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
        o->mat[l].lambda = lame_lambda(1e3 * mu, nu);
        o->mat[l].rho = rho;
    }
    return 0;
}

static int read_solver(fe_plugin_state *st, fe_model_opts *o, bct_params *p, double *band_mm, bct_error *err)
{
    static const char *const dirs[] = {"standing", "supine", "prone", NULL};
    static const char *const solvers[] = {"cholmod", "umfpack", NULL};
    double g;
    int dir;
    long steps, maxit;
    if (bct_params_double(p, "gravity_m_s2", 9.81, 0, 100, &g, err) ||
        bct_params_choice(p, "gravity_dir", "standing", dirs, &dir, err) ||
        bct_params_int(p, "load_steps", 2, 1, 1000, &steps, err) ||
        bct_params_int(p, "newton_max_iter", 30, 1, 500, &maxit, err) ||
        bct_params_double(p, "newton_tol", 1e-8, 1e-14, 1e-2, &o->tol, err) ||
        bct_params_double(p, "resolve_tol", 1e-6, 1e-14, 1e-2, &o->resolve_tol, err) ||
        bct_params_choice(p, "linear_solver", "cholmod", solvers, &o->solver, err) ||
        bct_params_bool(p, "reuse_factor", 1, &o->reuse_factor, err) ||
        bct_params_double(p, "skin_fix_band_mm", 10, 0, 500, band_mm, err))
        return -1;
    /* resolve_tol: a re-solve follows every healing step; 1e-6 of the load
     * (0.09 N at 3.6 mm voxels: 9e-8 N) leaves its equilibrium about 1e-5 mm
     * from a solve from zero to newton_tol (the next Newton correction is
     * 50-110 mm per N of residual there; mechanics_plugin_resolve measures
     * 2e-6 mm and asserts < 1e-4 mm). */
    /* Standing: gravity toward the feet (-z); supine (on the back): toward
     * the back (-y); prone (face down): away from the chest (+y). */
    double gv[3][3] = {{0, 0, -g}, {0, -g, 0}, {0, g, 0}};
    memcpy(o->gravity, gv[dir], sizeof o->gravity);
    o->max_newton = (int)maxit;
    st->load_steps = (int)steps;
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

static int alloc_buffers(fe_plugin_state *st, bct_error *err)
{
    st->E = calloc(st->mesh->ne, sizeof *st->E);
    st->values = calloc(st->map.hcp.n, sizeof *st->values);
    st->prev_active = calloc(st->mesh->ne, 1);
    if (!st->E || !st->values || !st->prev_active)
        return bct_error_set(err, "mechanics: out of memory");
    return 0;
}

int fe_plugin_create(int law, const bct_domain *dom, bct_params *p, void **self, bct_error *err)
{
    fe_plugin_state *st = calloc(1, sizeof *st);
    if (!st)
        return bct_error_set(err, "mechanics: out of memory");
    fe_model_opts o;
    memset(&o, 0, sizeof o);
    o.law = law;
    double band_mm;
    if (read_mesh(st, p, err) || read_materials(&o, p, err) || read_solver(st, &o, p, &band_mm, err) ||
        read_cavity(st, p, err) || fe_map_init(&st->map, dom, st->tumour_mm, err) ||
        !(st->M = fe_model_create(st->mesh, &o, err)) || alloc_buffers(st, err)) {
        fe_plugin_destroy(st);
        return -1;
    }
    fe_model_fix_anatomy(st->M, 1e-3 * band_mm);
    *self = st;
    return 0;
}

void fe_plugin_destroy(void *self)
{
    fe_plugin_state *st = self;
    if (!st)
        return;
    fe_model_destroy(st->M);
    fe_mesh_destroy(st->mesh);
    free(st->output_dir), free(st->E), free(st->values), free(st->empty), free(st->prev_active);
    free(st);
}

/* The element set of this step: the sphere until a cavity message comes. */
static int update_cavity(fe_plugin_state *st, const bct_inputs *in, bct_error *err)
{
    if (in->cavity) {
        free(st->empty);
        st->empty = NULL;
        return fe_cavity_lattice(st->M, &st->map, in->cavity, &st->empty, err) < 0 ? -1 : 0;
    }
    if (st->solved)
        return 0;
    double c[3] = {1e-3 * st->tumour_mm[0], 1e-3 * st->tumour_mm[1], 1e-3 * st->tumour_mm[2]};
    return fe_cavity_sphere(st->M, c, 1e-3 * st->cavity_radius_mm, err) < 0 ? -1 : 0;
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

static void publish(fe_plugin_state *st, bct_outputs *out)
{
    double mx;
    for (size_t e = 0; e < st->mesh->ne; e++)
        st->E[e] = fe_model_element_energy(st->M, e);
    fe_sample_lattice(st->M, &st->map, st->E, st->empty, st->values, &mx);
    bct_grid *g = &out->grid;
    memset(g, 0, sizeof *g);
    g->layout = BCT_GRID_LATTICE;
    g->nx = st->map.hcp.nx, g->ny = st->map.hcp.ny, g->nz = st->map.hcp.nz;
    g->quantity = "strain_energy_normalised";
    g->unit = "1";
    g->max_value = mx;
    g->unit_raw = "J/m^3";
    g->values = st->values;
    out->metric = mx;
}

int fe_plugin_step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err)
{
    fe_plugin_state *st = self;
    if (update_cavity(st, in, err))
        return -1;
    int changed = !st->solved || memcmp(st->prev_active, st->M->active, st->mesh->ne) != 0;
    st->t_last_solve = 0;
    if (changed) {
        if (fe_model_solve(st->M, st->load_steps, !st->solved, err))
            return -1;
        st->t_last_solve = st->M->log.t_total;
        memcpy(st->prev_active, st->M->active, st->mesh->ne);
        st->solved = 1;
    }
    publish(st, out);
    return write_files(st, in->step, err);
}

int fe_plugin_save(void *self, bct_state_writer *w)
{
    fe_plugin_state *st = self;
    int32_t solved = st->solved;
    if (w->put(w->ctx, "solved", &solved, sizeof solved) ||
        w->put(w->ctx, "u", st->M->u, 3 * st->mesh->nn * sizeof(double)) ||
        w->put(w->ctx, "active", st->prev_active, st->mesh->ne))
        return -1;
    return 0;
}

int fe_plugin_load(void *self, bct_state_reader *r)
{
    fe_plugin_state *st = self;
    int32_t solved;
    if (r->get(r->ctx, "solved", &solved, sizeof solved) ||
        r->get(r->ctx, "u", st->M->u, 3 * st->mesh->nn * sizeof(double)) ||
        r->get(r->ctx, "active", st->prev_active, st->mesh->ne))
        return -1;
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
