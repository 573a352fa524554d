/* fe_healed.c - cavity, seroma fluid and scar elements of each step (see
 * fe_healed.h). */
#include "fe_healed.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cavity.h"

int fe_healed_read(fe_healed_opts *o, bct_params *p, bct_error *err)
{
    static const char *const births[] = {"current", "reference", NULL};
    double mg, ms, mf;
    if (bct_params_choice(p, "birth", "current", births, &o->birth, err) ||
        bct_params_bool(p, "scar", 1, &o->scar, err) ||
        bct_params_double(p, "mu_granulation_kPa", 0.6, 1e-3, 1e4, &mg, err) ||
        bct_params_double(p, "mu_scar_kPa", 6.0, 1e-3, 1e4, &ms, err) ||
        bct_params_double(p, "nu_scar", 0.45, 0, 0.499, &o->nu_scar, err) ||
        bct_params_double(p, "scar_maturation_days", 21, 0.01, 1e4, &o->tau_mature_days, err) ||
        bct_params_double(p, "contraction", 0.1, 0, 0.5, &o->contraction, err) ||
        bct_params_double(p, "contraction_onset_days", 7, 0, 1e4, &o->t_onset_days, err) ||
        bct_params_double(p, "contraction_tau_days", 14, 0.01, 1e4, &o->tau_contract_days, err) ||
        bct_params_double(p, "mu_fluid_kPa", 0.2, 1e-5, 10, &mf, err) ||
        bct_params_double(p, "nu_fluid", 0.3, 0, 0.499, &o->nu_fluid, err))
        return -1;
    o->mu_gran = 1e3 * mg, o->mu_scar = 1e3 * ms, o->mu_fluid = 1e3 * mf;
    return 0;
}

fe_healed *fe_healed_create(const fe_healed_opts *o, const bct_domain *dom, size_t ne)
{
    fe_healed *H = calloc(1, sizeof *H);
    if (!H)
        return NULL;
    H->o = *o, H->dom = dom;
    H->birth_day = malloc(ne * sizeof *H->birth_day);
    H->xb = calloc(12 * ne, sizeof *H->xb);
    H->in_cavity = calloc(ne, 1);
    H->was_cavity = calloc(ne, 1);
    H->pending = calloc(ne, 1);
    H->theta = malloc(ne * sizeof *H->theta);
    if (!H->birth_day || !H->xb || !H->in_cavity || !H->was_cavity || !H->pending || !H->theta) {
        fe_healed_destroy(H);
        return NULL;
    }
    for (size_t e = 0; e < ne; e++)
        H->birth_day[e] = NAN, H->theta[e] = 1;
    return H;
}

void fe_healed_destroy(fe_healed *H)
{
    if (!H)
        return;
    free(H->birth_day), free(H->xb), free(H->in_cavity), free(H->was_cavity), free(H->pending), free(H->theta);
    free(H);
}

static void reference_positions(const fe_model *M, size_t e, double X[4][3])
{
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++)
            X[a][d] = M->mesh->X[3 * (size_t)M->mesh->tet[4 * e + a] + d];
}

/* Back to the reference shape and the label's material: an element that
 * (re)enters the cavity forgets its birth. */
static void reset_element(fe_healed *H, fe_model *M, size_t e)
{
    double X[4][3];
    reference_positions(M, e, X);
    fe_model_set_natural(M, e, X, M->o.mat[M->mesh->label[e]].rho * M->Vref[e]);
    memset(M->off + 12 * e, 0, 12 * sizeof(double)); /* exactly 0, not X - X */
    M->own[e] = 0;
    H->theta[e] = 1;
}

/* Linear contraction strain of scar of this age (d): 0 before the onset of
 * myofibroblast activity, then 1 - exp rising to o->contraction. */
static double contraction_at(const fe_healed_opts *o, double age)
{
    if (!(o->contraction > 0) || age <= o->t_onset_days)
        return 0;
    return o->contraction * (1 - exp(-(age - o->t_onset_days) / o->tau_contract_days));
}

/* The natural shape of scar of this age: the birth shape scaled about its
 * centroid by theta = 1 - contraction (Fg = theta I, mass unchanged). */
static int contract(fe_healed *H, fe_model *M, size_t e, double age)
{
    double theta = 1 - contraction_at(&H->o, age), c[3] = {0, 0, 0}, Xn[4][3];
    if (theta == H->theta[e])
        return 0;
    H->theta[e] = theta;
    const double *xb = H->xb + 12 * e;
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++)
            c[d] += 0.25 * xb[3 * a + d];
    for (int a = 0; a < 4; a++)
        for (int d = 0; d < 3; d++)
            Xn[a][d] = c[d] + theta * (xb[3 * a + d] - c[d]);
    fe_model_set_natural(M, e, Xn, M->mass[e]);
    return 1;
}

/* Returns 1 when the modulus changed. */
static int scar_material(const fe_healed *H, fe_model *M, size_t e, double age)
{
    const fe_healed_opts *o = &H->o;
    double mu = o->mu_scar - (o->mu_scar - o->mu_gran) * exp(-age / o->tau_mature_days);
    int changed = !M->own[e] || M->mu_e[e] != mu;
    M->own[e] = 1, M->mu_e[e] = mu, M->lam_e[e] = fe_lame_lambda(mu, o->nu_scar);
    return changed;
}

static void fluid_material(const fe_healed *H, fe_model *M, size_t e)
{
    M->own[e] = 1, M->mu_e[e] = H->o.mu_fluid, M->lam_e[e] = fe_lame_lambda(H->o.mu_fluid, H->o.nu_fluid);
}

/* An element of the cavity: removed, or fluid while there is seroma. */
static int cavity_element(fe_healed *H, fe_model *M, size_t e, int fluid)
{
    int changed = !H->in_cavity[e] || M->active[e] != fluid || M->fluid[e] != fluid;
    if (!H->in_cavity[e] && H->was_cavity[e])
        reset_element(H, M, e);
    H->in_cavity[e] = H->was_cavity[e] = 1;
    H->birth_day[e] = NAN;
    M->active[e] = (uint8_t)fluid, M->fluid[e] = (uint8_t)fluid;
    if (fluid)
        fluid_material(H, M, e);
    return changed;
}

/* An element that left the cavity in this step is born; earlier ones age. */
static int healed_element(fe_healed *H, fe_model *M, size_t e, double t)
{
    int changed = 0;
    if (H->in_cavity[e]) {
        H->in_cavity[e] = 0;
        H->birth_day[e] = t;
        M->active[e] = 1, M->fluid[e] = 0, M->own[e] = 0;
        M->born[e] = H->pending[e] = H->o.birth == FE_BIRTH_CURRENT;
        if (!M->born[e]) /* birth = reference: its natural shape is the reference's */
            reference_positions(M, e, (double(*)[3])(H->xb + 12 * e));
        changed = 1;
    }
    double age = t - H->birth_day[e];
    if (H->o.scar)
        changed |= scar_material(H, M, e, age);
    if (!M->born[e])
        changed |= contract(H, M, e, age);
    return changed;
}

int fe_healed_update(fe_healed *H, fe_model *M, const uint8_t *cavity, double t_days)
{
    const size_t ne = M->mesh->ne;
    double f = bct_seroma_fraction(H->dom, t_days), v_ref = 0;
    int first = !(H->v_cavity0 > 0), changed = 0;
    H->fraction = f;
    for (size_t e = 0; e < ne; e++) {
        if (cavity[e]) {
            changed |= cavity_element(H, M, e, f > 0);
            v_ref += M->Vref[e];
        } else if (H->was_cavity[e]) {
            changed |= healed_element(H, M, e, t_days);
        } else {
            M->active[e] = 1;
        }
    }
    if (first)
        H->v_cavity0 = v_ref;
    /* The fluid fills at most the space the healing side left. */
    double target = f > 0 ? fmin(f * H->v_cavity0, v_ref) : 0;
    changed |= target != M->v_target;
    M->v_target = target;
    return changed;
}

void fe_healed_after_solve(fe_healed *H, const fe_model *M)
{
    for (size_t e = 0; e < M->mesh->ne; e++) {
        if (!H->pending[e])
            continue;
        H->pending[e] = 0;
        for (int a = 0; a < 4; a++)
            for (int d = 0; d < 3; d++)
                H->xb[12 * e + 3 * a + d] =
                    M->mesh->X[3 * (size_t)M->mesh->tet[4 * e + a] + d] + M->off[12 * e + 3 * a + d];
    }
}

void fe_healed_volumes(const fe_healed *H, const fe_model *M, double *v_ref, double *v_now)
{
    *v_ref = *v_now = 0;
    for (size_t e = 0; e < M->mesh->ne; e++) {
        if (isnan(H->birth_day[e]) || !M->active[e])
            continue;
        double x[4][3], dN[4][3];
        fe_model_positions(M, e, x);
        *v_ref += M->Vref[e];
        *v_now += fe_tet_geometry(x, dN);
    }
}

/* The checkpoint's blobs: one table, so save and load cannot disagree. */
typedef struct blob {
    const char *name;
    void *data;
    size_t size;
} blob;

static size_t blobs(fe_healed *H, fe_model *M, double *sc, blob b[10])
{
    size_t ne = M->mesh->ne, d = sizeof(double);
    blob t[10] = {{"healed_birth_day", H->birth_day, ne * d}, {"healed_xb", H->xb, 12 * ne * d},
                  {"healed_in_cavity", H->in_cavity, ne},      {"healed_was_cavity", H->was_cavity, ne},
                  {"healed_theta", H->theta, ne * d},          {"natural_off", M->off, 12 * ne * d},
                  {"natural_dN", M->dN, 12 * ne * d},          {"natural_V0", M->V0, ne * d},
                  {"natural_mass", M->mass, ne * d},           {"healed_scalars", sc, 3 * d}};
    memcpy(b, t, sizeof t);
    return 10;
}

int fe_healed_save(const fe_healed *H, const fe_model *M, bct_state_writer *w)
{
    double sc[3] = {H->v_cavity0, M->p, M->v_target};
    blob b[10];
    size_t n = blobs((fe_healed *)H, (fe_model *)M, sc, b); /* read only here */
    for (size_t q = 0; q < n; q++)
        if (w->put(w->ctx, b[q].name, b[q].data, b[q].size))
            return -1;
    return 0;
}

/* The natural shapes come back bit for bit (a resumed run is the same run);
 * materials and fluid flags follow from the element states. */
int fe_healed_load(fe_healed *H, fe_model *M, bct_state_reader *r, double t_days)
{
    size_t ne = M->mesh->ne;
    double sc[3];
    blob b[10];
    size_t n = blobs(H, M, sc, b);
    for (size_t q = 0; q < n; q++)
        if (r->get(r->ctx, b[q].name, b[q].data, b[q].size))
            return -1;
    H->v_cavity0 = sc[0], M->p = sc[1], M->v_target = sc[2];
    H->fraction = bct_seroma_fraction(H->dom, t_days);
    for (size_t e = 0; e < ne; e++) {
        M->fluid[e] = H->in_cavity[e] && M->v_target > 0;
        if (M->fluid[e])
            fluid_material(H, M, e);
        else if (!isnan(H->birth_day[e]) && H->o.scar)
            scar_material(H, M, e, t_days - H->birth_day[e]);
    }
    return 0;
}
