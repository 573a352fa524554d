/* levelset.c - the numerics of plugin `levelset`: its parameters, the regular grid over the
 * HCP box, the initial signed distance, first-order Godunov upwind advection
 * of the inward-moving front with CFL substeps (plus an optional curvature
 * term), fast-sweeping reinitialisation, and the cavity as the HCP wound
 * sites where phi < 0. */
#include "levelset.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cavity.h"
#include "sample.h"

#define BIG 1e30

/* Defaults: beta0 is calibrated to ca-hcp (not to data): the default 20 mm
 * wound with no stress closes at step 108 of ca-hcp (54 days at dt 0.5 d),
 * so beta0 = 20 mm / 54 d = 0.37 mm/day. beta1 = beta0 mirrors the CA's
 * alpha1 / alpha0 = 1 (full strain doubles the rate). */
int ls_read_params(ls_params *q, const bct_domain *dom, bct_params *p, bct_error *err)
{
    static const char *const layers[] = {"geometric", "tgf", NULL};
    long every, order;
    if (bct_params_double(p, "beta0_mm_per_day", 0.37, 0, 100, &q->beta0, err) ||
        bct_params_double(p, "beta1_mm_per_day", 0.37, 0, 100, &q->beta1, err) ||
        bct_params_double(p, "curvature_mm2_per_day", 0, 0, 100, &q->eps, err) ||
        bct_params_choice(p, "active_layer", "geometric", layers, &q->active_layer, err) ||
        bct_params_double(p, "c_min", 0.5, -1e300, 1e300, &q->c_min, err) ||
        bct_params_double(p, "grid_mm", 2.0 * dom->site_radius_mm, 1e-3, 1e3, &q->grid_mm, err) ||
        bct_params_double(p, "cfl", 0.5, 0.01, 1, &q->cfl, err) ||
        bct_params_int(p, "reinit_every", 5, 1, 100000, &every, err) ||
        bct_params_int(p, "order", 2, 1, 2, &order, err) || ca_mech_read(&q->mech, dom, p, err))
        return -1;
    q->reinit_every = (int)every;
    q->order = (int)order;
    return 0;
}

static size_t node(const levelset *l, int i, int j, int k)
{
    return (size_t)i + (size_t)l->gx * ((size_t)j + (size_t)l->gy * (size_t)k);
}

static void node_pos(const levelset *l, int i, int j, int k, double x[3])
{
    x[0] = l->go[0] + l->dx * i, x[1] = l->go[1] + l->dx * j, x[2] = l->go[2] + l->dx * k;
}

static int clampi(long v, int n)
{
    return v < 0 ? 0 : v >= n ? n - 1 : (int)v;
}

/* The HCP site whose plane, row and column contain x when rounded
 * (eq. 3.1 inverted): within one site of the nearest. */
static size_t nearest_site(const bct_hcp *h, const double x[3])
{
    double r = h->r;
    int k = clampi(lround((x[2] - h->origin[2]) / (r * 2.0 * sqrt(6.0) / 3.0)), h->nz);
    int j = clampi(lround((x[1] - h->origin[1]) / (r * sqrt(3.0)) - (double)(k & 1) / 3.0), h->ny);
    int i = clampi(lround(((x[0] - h->origin[0]) / r - (double)((j + k) & 1)) / 2.0), h->nx);
    return bct_hcp_index(h, i, j, k);
}

/* Grid cell and fractions of position x (clamped to the grid). */
static size_t locate(const levelset *l, const double x[3], float f[3])
{
    int n[3] = {l->gx, l->gy, l->gz}, c[3];
    for (int a = 0; a < 3; a++) {
        double t = (x[a] - l->go[a]) / l->dx;
        if (n[a] == 1 || t <= 0)
            c[a] = 0, f[a] = 0;
        else if (t >= n[a] - 1)
            c[a] = n[a] - 2, f[a] = 1;
        else
            c[a] = (int)t, f[a] = (float)(t - c[a]);
    }
    return node(l, c[0], c[1], c[2]);
}

static double interp(const levelset *l, size_t b, const float f[3])
{
    size_t sx = l->gx > 1 ? 1 : 0, sy = l->gy > 1 ? (size_t)l->gx : 0,
           sz = l->gz > 1 ? (size_t)l->gx * (size_t)l->gy : 0;
    const double *p = l->phi;
    double fx = f[0], fy = f[1], fz = f[2];
    double c00 = p[b] * (1 - fx) + p[b + sx] * fx, c10 = p[b + sy] * (1 - fx) + p[b + sy + sx] * fx;
    double c01 = p[b + sz] * (1 - fx) + p[b + sz + sx] * fx,
           c11 = p[b + sz + sy] * (1 - fx) + p[b + sz + sy + sx] * fx;
    return (c00 * (1 - fy) + c10 * fy) * (1 - fz) + (c01 * (1 - fy) + c11 * fy) * fz;
}

void ls_update_cavity(levelset *l)
{
    size_t n = 0;
    for (size_t w = 0; w < l->n_wound; w++)
        if (interp(l, l->w_base[w], l->w_frac + 3 * w) < 0)
            l->cav[n++] = l->wound_sites[w];
    l->n_cav = n;
}

/* Initial level function: the exact signed distance to a sphere; for an
 * ellipsoid (|x/a| - 1) * min(a), made a distance by ls_reinit. */
static void initial_phi(levelset *l, const bct_domain *d)
{
    int ell = d->wound_axes_mm[0] > 0 || d->wound_axes_mm[1] > 0 || d->wound_axes_mm[2] > 0;
    const double *a = d->wound_axes_mm, *c = d->wound_center_mm;
    double amin = fmin(a[0], fmin(a[1], a[2]));
    for (int k = 0; k < l->gz; k++)
        for (int j = 0; j < l->gy; j++)
            for (int i = 0; i < l->gx; i++) {
                double x[3], s = 0;
                node_pos(l, i, j, k, x);
                for (int q = 0; q < 3; q++) {
                    double t = ell ? (x[q] - c[q]) / a[q] : x[q] - c[q];
                    s += t * t;
                }
                l->phi[node(l, i, j, k)] = ell ? (sqrt(s) - 1) * amin : sqrt(s) - d->wound_radius_mm;
            }
    if (ell)
        ls_reinit(l);
    else
        for (size_t s = 0; s < l->gn; s++)
            l->phi[s] = fmax(-l->band, fmin(l->band, l->phi[s]));
}

static int alloc_state(levelset *l, bct_error *err)
{
    size_t nw = l->n_wound ? l->n_wound : 1;
    l->phi = malloc(l->gn * sizeof(double));
    l->tmp = malloc(l->gn * sizeof(double));
    l->vel = malloc(l->gn * sizeof(double));
    l->tmp2 = malloc(l->gn * sizeof(double));
    l->near = malloc(l->gn * sizeof(size_t));
    l->fix = malloc(l->gn);
    l->site_val = malloc(l->h.n * sizeof(float));
    l->cav = malloc(nw * sizeof(size_t));
    l->w_base = malloc(nw * sizeof(size_t));
    l->w_frac = malloc(3 * nw * sizeof(float));
    l->oi = malloc(nw * sizeof(int32_t));
    l->oj = malloc(nw * sizeof(int32_t));
    l->ok = malloc(nw * sizeof(int32_t));
    if (!l->phi || !l->tmp || !l->tmp2 || !l->vel || !l->near || !l->fix || !l->site_val || !l->cav || !l->w_base ||
        !l->w_frac || !l->oi || !l->oj || !l->ok)
        return bct_error_set(err, "levelset: out of memory for a %dx%dx%d grid", l->gx, l->gy, l->gz);
    return 0;
}

int ls_create(const bct_domain *dom, const ls_params *par, levelset **out, bct_error *err)
{
    *out = NULL;
    if (dom->nx < 3 || dom->ny < 3 || dom->nz < 3 || !(dom->site_radius_mm > 0))
        return bct_error_set(err, "levelset: domain %dx%dx%d, site radius %g mm: need >= 3 sites per axis and r > 0",
                             dom->nx, dom->ny, dom->nz, dom->site_radius_mm);
    levelset *l = calloc(1, sizeof *l);
    if (!l)
        return bct_error_set(err, "levelset: out of memory");
    l->par = *par;
    l->mech = par->mech;
    if (bct_hcp_init(&l->h, dom->nx, dom->ny, dom->nz, dom->site_radius_mm, dom->origin_mm)) {
        free(l);
        return bct_error_set(err, "levelset: cannot build the HCP lattice");
    }
    double ext[3];
    bct_hcp_extent(&l->h, ext);
    l->dx = par->grid_mm > 0 ? par->grid_mm : 2.0 * dom->site_radius_mm;
    int *g[3] = {&l->gx, &l->gy, &l->gz};
    for (int a = 0; a < 3; a++) {
        l->go[a] = l->h.origin[a];
        double n = ceil(ext[a] / l->dx - 1e-9) + 1;
        if (n > 4096) {
            double dx = l->dx;
            free(l);
            return bct_error_set(err, "levelset: grid_mm = %g gives %g nodes along an axis (max 4096)", dx, n);
        }
        *g[a] = (int)n < 2 ? 2 : (int)n;
    }
    l->gn = (size_t)l->gx * (size_t)l->gy * (size_t)l->gz;
    /* the narrow band: the ENO2 stencil plus the most the front can move
     * between two reinitialisations (cfl * dx per substep) */
    l->band = l->dx * (3.0 + 2.0 * par->cfl * par->reinit_every);
    if (bct_domain_wound(&l->h, dom, &l->wound_sites, &l->n_wound, err) || alloc_state(l, err)) {
        ls_destroy(l);
        return -1;
    }
    for (int k = 0; k < l->gz; k++)
        for (int j = 0; j < l->gy; j++)
            for (int i = 0; i < l->gx; i++) {
                double x[3];
                node_pos(l, i, j, k, x);
                l->near[node(l, i, j, k)] = nearest_site(&l->h, x);
            }
    for (size_t w = 0; w < l->n_wound; w++) {
        int i, j, k;
        double x[3];
        bct_hcp_ijk(&l->h, l->wound_sites[w], &i, &j, &k);
        bct_hcp_position(&l->h, i, j, k, x);
        l->w_base[w] = locate(l, x, l->w_frac + 3 * w);
    }
    initial_phi(l, dom);
    ls_update_cavity(l);
    *out = l;
    return 0;
}

void ls_destroy(levelset *l)
{
    if (!l)
        return;
    free(l->phi), free(l->tmp), free(l->tmp2), free(l->vel), free(l->near), free(l->fix), free(l->site_val);
    free(l->wound_sites), free(l->cav), free(l->w_base), free(l->w_frac), free(l->oi), free(l->oj), free(l->ok);
    free(l);
}

/* ---- reinitialisation: fast sweeping on |grad d| = 1, up to the band ---- */

/* Distance from node s to the interface when a neighbour has the other
 * sign: |phi| / |grad phi|, the gradient by central differences (one-sided
 * on the box faces). Second-order for a smooth phi, so the zero level set
 * barely moves (a linear crossing along the axes would pull a convex front
 * inward by O(dx^2 kappa) at every reinitialisation), capped by that
 * axial crossing distance. BIG when no neighbour has the other sign. */
static double interface_distance(const levelset *l, int i, int j, int k)
{
    size_t s = node(l, i, j, k);
    double p = l->phi[s], g2 = 0, axial = BIG;
    int idx[3] = {i, j, k}, n[3] = {l->gx, l->gy, l->gz};
    size_t st[3] = {1, (size_t)l->gx, (size_t)l->gx * (size_t)l->gy};
    for (int a = 0; a < 3; a++) {
        double m = idx[a] > 0 ? l->phi[s - st[a]] : p, q = idx[a] < n[a] - 1 ? l->phi[s + st[a]] : p;
        if ((m < 0) != (p < 0))
            axial = fmin(axial, p / (p - m) * l->dx);
        if ((q < 0) != (p < 0))
            axial = fmin(axial, p / (p - q) * l->dx);
        int span = (idx[a] > 0) + (idx[a] < n[a] - 1);
        double g = span ? (q - m) / (span * l->dx) : 0;
        g2 += g * g;
    }
    if (axial >= BIG)
        return BIG;
    /* the distance along an axis to the linear crossing bounds it where the
     * central gradient cancels (a kink: the wound's medial sheet) */
    return fmin(fabs(p) / fmax(sqrt(g2), 1e-6), fabs(axial));
}

static void sort3(double *a, double *b, double *c)
{
    double t;
    if (*a > *b)
        t = *a, *a = *b, *b = t;
    if (*b > *c)
        t = *b, *b = *c, *c = t;
    if (*a > *b)
        t = *a, *a = *b, *b = t;
}

static double eikonal(double a, double b, double c, double h)
{
    sort3(&a, &b, &c);
    double u = a + h;
    if (u <= b)
        return u;
    u = 0.5 * (a + b + sqrt(2 * h * h - (a - b) * (a - b)));
    if (u <= c)
        return u;
    double s = a + b + c;
    return (s + sqrt(fmax(s * s - 3 * (a * a + b * b + c * c - h * h), 0))) / 3;
}

void ls_reinit(levelset *l)
{
    double *d = l->tmp;
    for (int k = 0; k < l->gz; k++)
        for (int j = 0; j < l->gy; j++)
            for (int i = 0; i < l->gx; i++) {
                size_t s = node(l, i, j, k);
                d[s] = interface_distance(l, i, j, k);
                l->fix[s] = d[s] < BIG;
            }
    size_t sy = (size_t)l->gx, sz = (size_t)l->gx * (size_t)l->gy;
    for (int sw = 0; sw < 8; sw++) {
        int di = sw & 1 ? -1 : 1, dj = sw & 2 ? -1 : 1, dk = sw & 4 ? -1 : 1;
        for (int kk = 0; kk < l->gz; kk++) {
            int k = dk > 0 ? kk : l->gz - 1 - kk;
            for (int jj = 0; jj < l->gy; jj++) {
                int j = dj > 0 ? jj : l->gy - 1 - jj;
                for (int ii = 0; ii < l->gx; ii++) {
                    int i = di > 0 ? ii : l->gx - 1 - ii;
                    size_t s = node(l, i, j, k);
                    if (l->fix[s])
                        continue;
                    double a = fmin(i > 0 ? d[s - 1] : BIG, i < l->gx - 1 ? d[s + 1] : BIG);
                    double b = fmin(j > 0 ? d[s - sy] : BIG, j < l->gy - 1 ? d[s + sy] : BIG);
                    double c = fmin(k > 0 ? d[s - sz] : BIG, k < l->gz - 1 ? d[s + sz] : BIG);
                    if (a >= l->band && b >= l->band && c >= l->band)
                        continue; /* stays outside the band */
                    double u = eikonal(a, b, c, l->dx);
                    if (u < d[s])
                        d[s] = u;
                }
            }
        }
    }
    for (size_t s = 0; s < l->gn; s++) {
        double v = fmin(d[s], l->band);
        l->phi[s] = l->phi[s] < 0 ? -v : v;
    }
}

/* ---- advection ---- */

/* The contraction speed of the step starting at `step`: the wall moves in
 * at contraction_mm_per_day from t_c on, wherever it is (ca-hcp's rule
 * fills each wall site with probability v dt / 2r, the same mean speed). */
static double contraction_speed(const ca_mech *m, long step)
{
    return m->contraction_mm_per_day > 0 && (double)step * m->dt_days >= m->t_c_days
               ? m->contraction_mm_per_day : 0;
}

/* vel = F (beta0 + beta1 E/Emax) f(t) + v_c at every node, from the inputs
 * at the node's nearest HCP site (E/Emax and F as ca-hcp reads them; f the
 * proliferation factor of lag, decay and radiotherapy, v_c the contraction
 * speed). Returns the largest speed, or -1 with a message. */
static double node_speeds(levelset *l, const bct_grid *strain, const bct_grid *tgf, bct_error *err)
{
    const ls_params *q = &l->par;
    double f = ca_mech_rate_factor(&l->mech, (long)l->step);
    double b0 = q->beta0 * f, b1 = q->beta1 * f, vc = contraction_speed(&l->mech, (long)l->step);
    float emax = strain ? bct_grid_max(strain) : 0.0f;
    if (strain && emax > 0) {
        if (bct_sample_lattice(strain, &l->h, 0, l->site_val, "levelset: strain input", err))
            return -1;
        for (size_t s = 0; s < l->gn; s++)
            l->vel[s] = b0 + b1 * (double)(l->site_val[l->near[s]] / emax);
    } else {
        for (size_t s = 0; s < l->gn; s++)
            l->vel[s] = b0;
    }
    if (q->active_layer == LS_GROWTH_TGF) {
        if (bct_sample_lattice(tgf, &l->h, 0, l->site_val, "levelset: tgf input", err))
            return -1;
        for (size_t s = 0; s < l->gn; s++)
            if (!(l->site_val[l->near[s]] >= q->c_min))
                l->vel[s] = 0;
    }
    double vmax = 0;
    for (size_t s = 0; s < l->gn; s++) {
        l->vel[s] += vc;
        vmax = fmax(vmax, l->vel[s]);
    }
    return vmax;
}

static double minmod(double a, double b)
{
    return a * b <= 0 ? 0 : fabs(a) < fabs(b) ? a : b;
}

/* One-sided differences of p at index i along a line of n values with
 * stride st: first order, or ENO2 (the smaller second difference) where
 * the stencil fits. */
static void one_sided(const double *p, size_t s, int i, int n, size_t st, double h, int order, double *dm,
                      double *dp)
{
    double c = p[s], m = i > 0 ? p[s - st] : c, q = i < n - 1 ? p[s + st] : c;
    *dm = (c - m) / h, *dp = (q - c) / h;
    if (order < 2 || i < 2 || i > n - 3)
        return;
    double d2m = c - 2 * m + p[s - 2 * st], d2c = q - 2 * c + m, d2p = p[s + 2 * st] - 2 * q + c;
    *dm += minmod(d2m, d2c) / (2 * h);
    *dp -= minmod(d2c, d2p) / (2 * h);
}

/* Godunov's phi_x^2 for phi_t = V |grad phi|, V >= 0 (a concave
 * Hamiltonian): max(min(D-, 0)^2, max(D+, 0)^2). At a minimum of phi (the
 * wound's centre) it takes the steeper side, not the sum of both, so the
 * minimum rises at V, as the exact solution's does. */
static double godunov2(double dm, double dp)
{
    double a = fmin(dm, 0), b = fmax(dp, 0);
    return fmax(a * a, b * b);
}

/* dst = src + dt L(src), L(phi) = V |grad phi| + eps kappa |grad phi| (the
 * front moves inward at V + eps kappa): Godunov upwind for the first term
 * (the information comes from outside the wound), central differences for
 * the curvature term. Box faces: one-sided (zero-gradient) differences. */
static void advance(const levelset *l, const double *p, double *o, double dt)
{
    double h = l->dx, eps = l->par.eps;
    int ord = l->par.order;
    size_t sy = (size_t)l->gx, sz = (size_t)l->gx * (size_t)l->gy;
    for (int k = 0; k < l->gz; k++)
        for (int j = 0; j < l->gy; j++)
            for (int i = 0; i < l->gx; i++) {
                size_t s = node(l, i, j, k);
                double c = p[s], dm, dp, g2 = 0;
                if (fabs(c) >= l->band) { /* outside the band: frozen at +-band */
                    o[s] = c;
                    continue;
                }
                one_sided(p, s, i, l->gx, 1, h, ord, &dm, &dp);
                g2 += godunov2(dm, dp);
                one_sided(p, s, j, l->gy, sy, h, ord, &dm, &dp);
                g2 += godunov2(dm, dp);
                one_sided(p, s, k, l->gz, sz, h, ord, &dm, &dp);
                g2 += godunov2(dm, dp);
                double rate = l->vel[s] * sqrt(g2);
                if (eps > 0 && i > 0 && j > 0 && k > 0 && i < l->gx - 1 && j < l->gy - 1 && k < l->gz - 1) {
                    double xm = p[s - 1], xp = p[s + 1], ym = p[s - sy], yp = p[s + sy], zm = p[s - sz], zp = p[s + sz];
                    double px = (xp - xm) / (2 * h), py = (yp - ym) / (2 * h), pz = (zp - zm) / (2 * h);
                    double pxx = (xp - 2 * c + xm) / (h * h), pyy = (yp - 2 * c + ym) / (h * h),
                           pzz = (zp - 2 * c + zm) / (h * h);
                    double pxy = (p[s + sy + 1] - p[s + sy - 1] - p[s - sy + 1] + p[s - sy - 1]) / (4 * h * h);
                    double pxz = (p[s + sz + 1] - p[s + sz - 1] - p[s - sz + 1] + p[s - sz - 1]) / (4 * h * h);
                    double pyz = (p[s + sz + sy] - p[s + sz - sy] - p[s - sz + sy] + p[s - sz - sy]) / (4 * h * h);
                    double n2 = px * px + py * py + pz * pz;
                    if (n2 > 1e-12)
                        rate += eps *
                                (pxx * (py * py + pz * pz) + pyy * (px * px + pz * pz) + pzz * (px * px + py * py) -
                                 2 * (px * py * pxy + px * pz * pxz + py * pz * pyz)) /
                                n2;
                }
                o[s] = c + dt * rate;
            }
}

/* One substep: forward Euler (order 1) or Heun's TVD Runge-Kutta (order 2). */
static void substep(levelset *l, double dt)
{
    advance(l, l->phi, l->tmp, dt);
    if (l->par.order >= 2) {
        advance(l, l->tmp, l->tmp2, dt);
        for (size_t s = 0; s < l->gn; s++)
            l->phi[s] = 0.5 * (l->phi[s] + l->tmp2[s]);
        return;
    }
    double *sw = l->phi;
    l->phi = l->tmp, l->tmp = sw;
}

int ls_step(levelset *l, const bct_grid *strain, const bct_grid *tgf, double dt_days, bct_error *err)
{
    if (strain && bct_sample_check(strain, "levelset: strain input", err))
        return -1;
    if (tgf && bct_sample_check(tgf, "levelset: tgf input", err))
        return -1;
    if (l->par.active_layer == LS_GROWTH_TGF && !tgf)
        return bct_error_set(err, "levelset: active_layer = tgf needs a TGF input ([tgf] section)");
    if (ca_mech_halted(&l->mech, (long)l->step, l->n_cav, l->n_wound, bct_hcp_site_volume(&l->h))) {
        l->step++; /* the run's seroma floor: the front does not move */
        return 0;
    }
    double vmax = node_speeds(l, strain, tgf, err);
    if (vmax < 0)
        return -1;
    double lim = vmax > 0 ? l->par.cfl * l->dx / vmax : BIG;
    if (l->par.eps > 0)
        lim = fmin(lim, l->par.cfl * l->dx * l->dx / (6 * l->par.eps));
    if (lim < BIG && dt_days > 0) {
        long n = (long)ceil(dt_days / lim - 1e-12);
        if (n < 1)
            n = 1;
        for (long s = 0; s < n; s++) {
            substep(l, dt_days / (double)n);
            if (++l->substeps % l->par.reinit_every == 0)
                ls_reinit(l);
        }
    }
    l->step++;
    ls_update_cavity(l);
    return 0;
}

double ls_radius(const levelset *l, const double c[3])
{
    double sum = 0;
    long n = 0;
    for (int k = 0; k < l->gz; k++)
        for (int j = 0; j < l->gy; j++)
            for (int i = 0; i < l->gx; i++) {
                double p = l->phi[node(l, i, j, k)], x[3];
                if (fabs(p) >= l->dx)
                    continue;
                node_pos(l, i, j, k, x);
                sum += sqrt((x[0] - c[0]) * (x[0] - c[0]) + (x[1] - c[1]) * (x[1] - c[1]) +
                            (x[2] - c[2]) * (x[2] - c[2])) - p;
                n++;
            }
    return n ? sum / (double)n : 0;
}
