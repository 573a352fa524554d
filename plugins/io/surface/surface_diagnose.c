/* surface_diagnose.c - the diagnosis of `bct surface diagnose`: the
 * baseline, the candidate extensions fitted with the FE model in the loop,
 * held-out sectors and the selection (surface_diagnose.h). */
#include "surface_diagnose.h"

#include "config.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_min.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const postures[3] = {"standing", "supine", "prone"};

/* The scan, its sectors and the baseline transform: what every evaluation
 * of a model skin needs. */
typedef struct surf_ctx {
    const surf_opts *o;
    bct_cloud *scan;
    int *sector;                /* per point, 0 .. SURF_FOLDS-1 */
    bct_cloud *sub[SURF_FOLDS + 1]; /* fitting points of fold f; [SURF_FOLDS]: all */
    bct_rigid T0;
    bct_rigid T_best;           /* the registration of the best model so far */
    double center[3];           /* centroid of the scan registered by T0, model frame */
    bct_cloud *base_skin;       /* the baseline's skin, scored again at the end */
    double fit_best;
    int have_best;
    surf_report *rep;
    surf_cand *cur;             /* the candidate being fitted: runs and seconds */
    const char *base_over[4];   /* the candidate's fixed overrides (voxel) */
    int nbase;
    bct_error *err;
} surf_ctx;

void surface_diagnose_defaults(surf_opts *o)
{
    memset(o, 0, sizeof *o);
    o->config = "examples/default.ini";
    o->min_delta = 4;
}

/* Registers cloud q to the model from T0; 0 or -1. */
static int reg(const bct_cloud *m, const double *nrm, const bct_kdtree *t, const bct_cloud *q, const bct_rigid *T0,
               int pca, bct_rigid *T, int *iters, bct_error *err)
{
    bct_icp_opts io;
    bct_icp_defaults(&io);
    io.init = pca ? BCT_INIT_PCA : BCT_INIT_GIVEN;
    if (T0)
        io.T0 = *T0;
    bct_icp_result r;
    if (bct_icp(m, nrm, t, q, &io, &r, err))
        return -1;
    *T = r.T;
    if (iters)
        *iters = r.iterations;
    return 0;
}

/* One Gauss-Newton step on the sum of squared signed distances of every
 * point of q (no gate) to the model; the step's size (rad as 100 mm, + mm). */
static double ls_step(const bct_cloud *m, const double *nrm, const bct_kdtree *t, const bct_cloud *q, bct_rigid *T,
                      double *y, int *idx, double *d2)
{
    double A[36] = {0}, b[6] = {0};
    for (size_t i = 0; i < q->n; i++)
        bct_rigid_apply(T, q->xyz + 3 * i, y + 3 * i);
    bct_kdtree_knn(t, y, q->n, 1, idx, d2);
    for (size_t i = 0; i < q->n; i++) {
        const double *p = y + 3 * i, *c = m->xyz + 3 * idx[i], *nv = nrm + 3 * idx[i];
        double d = (p[0] - c[0]) * nv[0] + (p[1] - c[1]) * nv[1] + (p[2] - c[2]) * nv[2];
        double J[6] = {p[1] * nv[2] - p[2] * nv[1], p[2] * nv[0] - p[0] * nv[2], p[0] * nv[1] - p[1] * nv[0],
                       nv[0], nv[1], nv[2]};
        for (int r = 0; r < 6; r++) {
            b[r] -= J[r] * d;
            for (int k = 0; k < 6; k++)
                A[6 * r + k] += J[r] * J[k];
        }
    }
    gsl_matrix_view Am = gsl_matrix_view_array(A, 6, 6);
    gsl_vector_view bv = gsl_vector_view_array(b, 6);
    if (gsl_linalg_cholesky_decomp1(&Am.matrix) || gsl_linalg_cholesky_svx(&Am.matrix, &bv.vector))
        return 0;
    double Rw[9], R[9], tt[3];
    bct_rotation_of(b, Rw);
    for (int i = 0; i < 3; i++) {
        tt[i] = b[3 + i];
        for (int j = 0; j < 3; j++) {
            R[3 * i + j] = 0;
            for (int l = 0; l < 3; l++)
                R[3 * i + j] += Rw[3 * i + l] * T->R[3 * l + j];
            tt[i] += Rw[3 * i + j] * T->t[j];
        }
    }
    memcpy(T->R, R, sizeof R), memcpy(T->t, tt, sizeof tt);
    return 100 * sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]) + sqrt(b[3] * b[3] + b[4] * b[4] + b[5] * b[5]);
}

/* After ICP: the transform that minimises what the diagnosis scores, the
 * RMS signed distance of all the points. ICP's gates leave points out,
 * and which ones changes in jumps from one model to the next: the RMS of
 * all points then jumped by 0.1-0.4 mm between neighbouring stiffnesses
 * (2 mm noise, 425 points) and Brent followed the jumps. */
static void refine_all(const bct_cloud *m, const double *nrm, const bct_kdtree *t, const bct_cloud *q, bct_rigid *T)
{
    double *y = malloc(3 * q->n * sizeof *y), *d2 = malloc(q->n * sizeof *d2);
    int *idx = malloc(q->n * sizeof *idx);
    gsl_set_error_handler_off();
    for (int it = 0; it < 30 && y && d2 && idx; it++)
        if (ls_step(m, nrm, t, q, T, y, idx, d2) < 1e-4)
            break;
    free(y), free(d2), free(idx);
}

#define SURF_STARTS 4
/* Start s: 0 the best model's transform, 1 the baseline's, 2-3 the
 * baseline's followed by a turn of -15, 15 deg about the y axis through
 * the registered scan's centroid. */
static void start_of(const surf_ctx *x, int s, bct_rigid *T)
{
    static const double deg[2] = {-15, 15};
    if (s < 2) {
        *T = s ? x->T0 : x->T_best;
        return;
    }
    double a = deg[s - 2] * M_PI / 180, w[3] = {0, a, 0}, Ry[9];
    bct_rotation_of(w, Ry);
    const double *c = x->center;
    T->t[0] = T->t[1] = T->t[2] = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            T->R[3 * i + j] = 0;
            for (int l = 0; l < 3; l++)
                T->R[3 * i + j] += Ry[3 * i + l] * x->T0.R[3 * l + j];
            T->t[i] += Ry[3 * i + j] * (x->T0.t[j] - c[j]);
        }
    for (int i = 0; i < 3; i++)
        T->t[i] += c[i];
}

/* Scores skin: for every fold the registration refitted on its fitting
 * points, the mean square distance there and on the held-out sector. */
static int score(surf_ctx *x, const bct_cloud *skin, surf_eval *ev)
{
    bct_kdtree *t = bct_kdtree_create(skin, x->err);
    double *nrm = t ? bct_cloud_normals(skin, t, 12) : NULL, *d = malloc(x->scan->n * sizeof *d);
    int rc = nrm && d ? 0 : -1;
    for (int f = 0; f <= SURF_FOLDS && !rc; f++) {
        ev->fit[f] = INFINITY;
        /* Several starts, the lowest fitting error kept: the best model's
         * transform so far, the baseline's, and the baseline's turned by
         * +-15 deg about the anterior axis, each ICP then Gauss-Newton. The phantom is nearly
         * a body of revolution about it; from one start the registration
         * landed in minima up to 0.4 mm of RMS apart and the objective
         * jumped under Brent. */
        for (int s = 0; s < SURF_STARTS && !rc; s++) {
            bct_rigid T;
            if (s == 0 && !x->have_best)
                continue;
            start_of(x, s, &T);
            if ((rc = reg(skin, nrm, t, x->sub[f], &T, 0, &T, NULL, x->err)))
                break;
            refine_all(skin, nrm, t, x->sub[f], &T);
            bct_signed_distance(skin, nrm, t, x->scan, &T, d);
            double sf = 0, sh = 0;
            size_t nf = 0, nh = 0;
            for (size_t i = 0; i < x->scan->n; i++) {
                if (f < SURF_FOLDS && x->sector[i] == f)
                    sh += d[i] * d[i], nh++;
                else
                    sf += d[i] * d[i], nf++;
            }
            if (!(sf / (nf ? nf : 1) < ev->fit[f]))
                continue;
            ev->fit[f] = sf / (nf ? nf : 1);
            if (f < SURF_FOLDS)
                ev->held[f] = nh ? sh / nh : NAN;
            else
                ev->T = T;
        }
    }
    if (!rc && (!x->have_best || ev->fit[SURF_FOLDS] < x->fit_best))
        x->T_best = ev->T, x->fit_best = ev->fit[SURF_FOLDS], x->have_best = 1;
    free(nrm), free(d);
    bct_kdtree_destroy(t);
    return rc;
}

/* The model with the overrides over (n of them) plus the fixed ones,
 * scored; the cost goes to the current candidate. */
static int evaluate(surf_ctx *x, char over[][128], int n, double theta, surf_eval *ev)
{
    const char *all[8];
    int m = 0;
    for (int i = 0; i < x->nbase; i++)
        all[m++] = x->base_over[i];
    for (int i = 0; i < n; i++)
        all[m++] = over[i];
    surface_fe_cost cost = {0};
    bct_cloud *skin = surface_fe_skin(x->o->config, all, m, &cost, x->err);
    x->cur->runs += cost.runs, x->cur->seconds += cost.seconds;
    ev->theta = theta;
    int rc = skin ? score(x, skin, ev) : -1;
    if (!rc)
        fprintf(stderr, "  FE run %d: %s%s%s: RMS %.3f mm (%zu skin nodes, %.1f s)\n", x->cur->runs,
                n ? over[0] : "baseline", n > 1 ? ", " : "", n > 1 ? over[1] : "", sqrt(ev->fit[SURF_FOLDS]),
                skin->n, cost.seconds);
    bct_cloud_destroy(skin);
    return rc;
}

/* ---- stiffness: theta = ln of the scale, Brent on the registered MSE ---- */

typedef struct stiff_state {
    surf_ctx *x;
    int cause;                  /* SURF_CAUSE_STIFFNESS or SURF_CAUSE_SKIN: which moduli theta scales */
    surf_eval ev[SURF_MAX_EVAL];
    int n, failed;
} stiff_state;

/* The evaluation at theta: a run, or one already made within near of it. */
static int stiff_eval_near(stiff_state *s, double theta, double near, surf_eval **out);

static int stiff_eval(stiff_state *s, double theta, surf_eval **out)
{
    return stiff_eval_near(s, theta, 1e-9, out);
}

static int stiff_eval_near(stiff_state *s, double theta, double near, surf_eval **out)
{
    for (int i = 0; i < s->n; i++)
        if (fabs(s->ev[i].theta - theta) < near) {
            *out = &s->ev[i];
            return 0;
        }
    if (s->n == SURF_MAX_EVAL)
        return bct_error_set(s->x->err, "%s: more than %d FE runs", surface_cause_name[s->cause], SURF_MAX_EVAL);
    char buf[4][128];
    int n = surface_cause_overrides(s->x->o->config, s->cause, exp(theta), NULL, buf, s->x->err);
    if (n < 0 || evaluate(s->x, buf, n, theta, &s->ev[s->n]))
        return -1;
    *out = &s->ev[s->n++];
    return 0;
}

static double stiff_f(double theta, void *p)
{
    stiff_state *s = p;
    surf_eval *e;
    if (s->failed || stiff_eval(s, theta, &e)) {
        s->failed = 1;
        return GSL_POSINF;
    }
    return e->fit[SURF_FOLDS];
}

/* Brent in [lo, hi] from the best point of a coarse grid; the minimiser. */
static double stiff_brent(stiff_state *s, double lo, double mid, double hi)
{
    gsl_min_fminimizer *m = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
    gsl_function F = {stiff_f, s};
    double fm = stiff_f(mid, s), flo = stiff_f(lo, s), fhi = stiff_f(hi, s), best = mid;
    if (m && !s->failed && gsl_min_fminimizer_set_with_values(m, &F, mid, fm, lo, flo, hi, fhi) == GSL_SUCCESS) {
        for (int it = 0; it < 30 && !s->failed; it++) {
            if (gsl_min_fminimizer_iterate(m) != GSL_SUCCESS)
                break;
            best = gsl_min_fminimizer_x_minimum(m);
            /* 0.02 in ln scale: 2% of the modulus, inside what 1-2 mm of
             * noise lets the data tell (measured: 3-4% standard error). */
            if (gsl_min_test_interval(gsl_min_fminimizer_x_lower(m), gsl_min_fminimizer_x_upper(m), 0.02, 0) ==
                GSL_SUCCESS)
                break;
        }
    }
    gsl_min_fminimizer_free(m);
    return best;
}

/* The best run of column col and its nearest runs below and above in
 * theta (-1 where none); 1 when both exist. */
static int neighbours(const stiff_state *s, int col, int *l, int *b, int *r)
{
    *b = 0;
    for (int i = 1; i < s->n; i++)
        if (s->ev[i].fit[col] < s->ev[*b].fit[col])
            *b = i;
    *l = *r = -1;
    for (int i = 0; i < s->n; i++) {
        double t = s->ev[i].theta, tb = s->ev[*b].theta;
        if (t < tb && (*l < 0 || t > s->ev[*l].theta))
            *l = i;
        if (t > tb && (*r < 0 || t < s->ev[*r].theta))
            *r = i;
    }
    return *l >= 0 && *r >= 0;
}

/* The vertex of the parabola through the three evaluations nearest the
 * best one of fold f (column col of fit), clamped to their span. */
static double vertex(const stiff_state *s, int col, double *curv)
{
    int l, b, r;
    *curv = NAN;
    if (!neighbours(s, col, &l, &b, &r))
        return s->ev[b].theta;
    double x0 = s->ev[l].theta, x1 = s->ev[b].theta, x2 = s->ev[r].theta;
    double y0 = s->ev[l].fit[col], y1 = s->ev[b].fit[col], y2 = s->ev[r].fit[col];
    double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1), a = (d12 - d01) / (x2 - x0);
    *curv = 2 * a;
    if (!(a > 0))
        return x1;
    double v = x1 - ((x1 - x0) * (x1 - x0) * (y1 - y2) - (x1 - x2) * (x1 - x2) * (y1 - y0)) /
                 (2 * ((x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0)));
    return fmin(fmax(v, x0), x2);
}

/* A modulus scale (cause stiffness or skin): theta its logarithm. */
static int fit_stiffness(surf_ctx *x, surf_cand *c, int cause, const surf_eval *base)
{
    stiff_state *s = calloc(1, sizeof *s);
    if (!s)
        return bct_error_set(x->err, "out of memory");
    s->x = x, s->cause = cause;
    s->ev[s->n++] = *base; /* theta = 0: the baseline itself */
    s->ev[0].theta = 0;
    /* A coarse grid over 1/4 .. 4 times the moduli, then Brent between the
     * neighbours of its best point. */
    const double grid[4] = {-log(4), -log(2), log(2), log(4)};
    for (int i = 0; i < 4 && !s->failed; i++)
        stiff_f(grid[i], s);
    int rc = -1;
    if (!s->failed) {
        /* Brent between the neighbours of the best run (they are higher, as
         * it needs); the estimate is the best run of all. */
        double curv;
        int lo, b, hi;
        if (neighbours(s, SURF_FOLDS, &lo, &b, &hi))
            stiff_brent(s, s->ev[lo].theta, s->ev[b].theta, s->ev[hi].theta);
        neighbours(s, SURF_FOLDS, &lo, &b, &hi);
        surf_eval *e = &s->ev[b];
        double t = e->theta;
        if (!s->failed) {
            c->theta = t, c->best = *e;
            vertex(s, SURF_FOLDS, &curv);
            double mse = e->fit[SURF_FOLDS];
            c->se_theta = curv > 0 ? sqrt(2 * mse / (curv * x->scan->n)) : NAN;
            rc = 0;
            /* Each fold: its own minimiser from the runs so far, then a run
             * there, or the run already made within 0.02 (2% of the moduli). */
            for (int f = 0; f < SURF_FOLDS && !rc; f++) {
                double tf = vertex(s, f, &curv);
                if ((rc = stiff_eval_near(s, tf, 0.02, &e)))
                    break;
                c->fold_held[f] = e->held[f];
            }
        }
    }
    if (!rc) {
        snprintf(c->value, sizeof c->value, "%.4g", exp(c->theta));
        c->nover = surface_cause_overrides(x->o->config, cause, exp(c->theta), NULL, c->over, x->err);
        rc = c->nover < 0 ? -1 : 0;
    }
    free(s);
    return rc;
}

/* ---- posture, unloaded: a choice among the three postures ---- */

static int fit_choice(surf_ctx *x, surf_cand *c, int cause, const surf_eval *base)
{
    surf_eval ev[3];
    for (int p = 0; p < 3; p++) {
        if (cause == SURF_CAUSE_POSTURE && !strcmp(postures[p], x->rep->posture)) {
            ev[p] = *base;
        } else {
            char buf[4][128];
            int n = surface_cause_overrides(x->o->config, cause, 1, postures[p], buf, x->err);
            if (n < 0 || evaluate(x, buf, n, p, &ev[p]))
                return -1;
        }
        ev[p].theta = p;
    }
    int b = 0;
    for (int p = 1; p < 3; p++)
        if (ev[p].fit[SURF_FOLDS] < ev[b].fit[SURF_FOLDS])
            b = p;
    c->theta = b, c->best = ev[b], c->se_theta = NAN;
    for (int f = 0; f < SURF_FOLDS; f++) {
        int bf = 0;
        for (int p = 1; p < 3; p++)
            if (ev[p].fit[f] < ev[bf].fit[f])
                bf = p;
        c->fold_held[f] = ev[bf].held[f];
    }
    snprintf(c->value, sizeof c->value, "%s", postures[b]);
    c->nover = surface_cause_overrides(x->o->config, cause, 1, postures[b], c->over, x->err);
    return c->nover < 0 ? -1 : 0;
}

/* ---- the scan, its sectors, the baseline ---- */

/* Sector of every point about the anterior (y) axis through the centroid
 * of the registered scan: K equal angles of atan2(z, x). */
static void sectors(surf_ctx *x, const bct_rigid *T)
{
    double c[3] = {0, 0, 0}, p[3];
    size_t n = x->scan->n;
    for (size_t i = 0; i < n; i++) {
        bct_rigid_apply(T, x->scan->xyz + 3 * i, p);
        for (int a = 0; a < 3; a++)
            c[a] += p[a] / n;
    }
    for (size_t i = 0; i < n; i++) {
        bct_rigid_apply(T, x->scan->xyz + 3 * i, p);
        double ang = atan2(p[2] - c[2], p[0] - c[0]) + M_PI;
        memcpy(x->center, c, sizeof c);
        int s = (int)(ang / (2 * M_PI) * SURF_FOLDS);
        x->sector[i] = s < 0 ? 0 : s >= SURF_FOLDS ? SURF_FOLDS - 1 : s;
        x->rep->sector_n[x->sector[i]]++;
    }
}

static int make_subclouds(surf_ctx *x)
{
    size_t n = x->scan->n;
    for (int f = 0; f <= SURF_FOLDS; f++) {
        size_t m = 0;
        for (size_t i = 0; i < n; i++)
            m += f == SURF_FOLDS || x->sector[i] != f;
        if (!(x->sub[f] = bct_cloud_create(m)))
            return bct_error_set(x->err, "out of memory");
        m = 0;
        for (size_t i = 0; i < n; i++)
            if (f == SURF_FOLDS || x->sector[i] != f)
                memcpy(x->sub[f]->xyz + 3 * m++, x->scan->xyz + 3 * i, 3 * sizeof(double));
    }
    return 0;
}

/* The baseline skin, the scan registered to it from principal axes, the
 * sectors, and the baseline's scores. */
static int baseline(surf_ctx *x, surf_eval *base)
{
    surf_cand *c = &x->rep->c[SURF_CAUSE_NONE];
    x->cur = c;
    surface_fe_cost cost = {0};
    bct_cloud *skin = surface_fe_skin(x->o->config, x->base_over, x->nbase, &cost, x->err);
    c->runs += cost.runs, c->seconds += cost.seconds;
    if (!skin)
        return -1;
    bct_kdtree *t = bct_kdtree_create(skin, x->err);
    double *nrm = t ? bct_cloud_normals(skin, t, 12) : NULL;
    int rc = nrm ? reg(skin, nrm, t, x->scan, NULL, 1, &x->T0, &x->rep->icp_iterations, x->err) : -1;
    free(nrm);
    bct_kdtree_destroy(t);
    if (!rc) {
        sectors(x, &x->T0);
        rc = make_subclouds(x) || score(x, skin, base) ? -1 : 0;
    }
    if (!rc) {
        x->T0 = base->T;
        fprintf(stderr, "baseline: %zu skin nodes, the scan registered in %d ICP steps: RMS %.3f mm (%.1f s)\n",
                skin->n, x->rep->icp_iterations, sqrt(base->fit[SURF_FOLDS]), cost.seconds);
        x->base_skin = skin;
        skin = NULL;
        c->best = *base;
        c->se_theta = NAN;
        memcpy(c->fold_held, base->held, sizeof c->fold_held);
        snprintf(c->value, sizeof c->value, "-");
    }
    bct_cloud_destroy(skin);
    return rc;
}

/* ---- selection ---- */

static double aicc(double mse, size_t n, int k)
{
    return n * log(mse) + 2.0 * k + 2.0 * k * (k + 1) / ((double)n - k - 1);
}

/* Paired t over the folds of a's held-out mean square minus b's. */
static double paired_t(const double *a, const double *b)
{
    double m = 0, v = 0;
    for (int f = 0; f < SURF_FOLDS; f++)
        m += (a[f] - b[f]) / SURF_FOLDS;
    for (int f = 0; f < SURF_FOLDS; f++)
        v += (a[f] - b[f] - m) * (a[f] - b[f] - m) / (SURF_FOLDS - 1);
    double se = sqrt(v / SURF_FOLDS);
    return se > 0 ? m / se : m > 0 ? INFINITY : m < 0 ? -INFINITY : 0;
}

static void held_rms(surf_report *rep, surf_cand *c)
{
    double s = 0;
    size_t n = 0;
    for (int f = 0; f < SURF_FOLDS; f++)
        s += c->fold_held[f] * rep->sector_n[f], n += rep->sector_n[f];
    c->held_rms_mm = sqrt(s / n);
}

static void select_cause(surf_report *rep)
{
    surf_cand *b = &rep->c[SURF_CAUSE_NONE];
    double best = INFINITY, wsum = 0;
    rep->selected = SURF_CAUSE_NONE;
    for (int k = 0; k < SURF_CAUSE_N; k++) {
        surf_cand *c = &rep->c[k];
        if (!c->tried)
            continue;
        c->rms_mm = sqrt(c->best.fit[SURF_FOLDS]);
        c->aicc = aicc(c->best.fit[SURF_FOLDS], rep->n, 6 + c->k);
        held_rms(rep, c);
        c->gain_t = k ? paired_t(b->fold_held, c->fold_held) : 0;
        c->passes = k && c->gain_t > 2 && c->aicc < b->aicc - rep->o.min_delta;
        if (c->passes && c->aicc < best)
            best = c->aicc, rep->selected = k;
    }
    double amin = INFINITY;
    for (int k = 0; k < SURF_CAUSE_N; k++)
        if (rep->c[k].tried)
            amin = fmin(amin, rep->c[k].aicc);
    for (int k = 0; k < SURF_CAUSE_N; k++)
        if (rep->c[k].tried)
            wsum += rep->c[k].weight = exp(-(rep->c[k].aicc - amin) / 2);
    for (int k = 0; k < SURF_CAUSE_N; k++)
        rep->c[k].weight = rep->c[k].tried ? rep->c[k].weight / wsum : NAN;
    /* Not told apart: a rival whose held-out errors the folds do not
     * separate from the named one's (|t| < 2). A rival passes too, or fits
     * better in AICc without passing: on a skin x0.5 scan the skin fitted
     * 0.46 with the best AICc and held-out RMS, yet its fold gains over the
     * baseline were too uneven (t 1.19) and stiffness was named. */
    const surf_cand *named = &rep->c[rep->selected];
    for (int k = 1; k < SURF_CAUSE_N && rep->selected; k++) {
        const surf_cand *c = &rep->c[k];
        int rival = c->passes || (c->tried && c->aicc < named->aicc);
        rep->apart[k] = k != rep->selected && rival && fabs(paired_t(c->fold_held, named->fold_held)) < 2;
    }
    rep->noise_mm = rep->c[rep->selected].rms_mm;
}

static void ctx_free(surf_ctx *x)
{
    for (int f = 0; f <= SURF_FOLDS; f++)
        bct_cloud_destroy(x->sub[f]);
    free(x->sector);
    bct_cloud_destroy(x->scan);
    bct_cloud_destroy(x->base_skin);
}

/* The baseline scored again with the starts the candidates had (the best
 * transform found by any of them among them), so that it is registered as
 * well as they are: otherwise a poor baseline registration counts as a
 * gain of every candidate. */
static int rescore_baseline(surf_ctx *x)
{
    surf_eval ev;
    surf_cand *c = &x->rep->c[SURF_CAUSE_NONE];
    if (score(x, x->base_skin, &ev))
        return -1;
    for (int f = 0; f < SURF_FOLDS; f++)
        if (ev.fit[f] < c->best.fit[f])
            c->fold_held[f] = ev.held[f], c->best.fit[f] = ev.fit[f], c->best.held[f] = ev.held[f];
    if (ev.fit[SURF_FOLDS] < c->best.fit[SURF_FOLDS])
        c->best.fit[SURF_FOLDS] = ev.fit[SURF_FOLDS], c->best.T = ev.T;
    fprintf(stderr, "baseline scored again from the candidates' best transform: RMS %.3f mm\n",
            sqrt(c->best.fit[SURF_FOLDS]));
    /* A posture fit that kept the config's own posture is the baseline. */
    surf_cand *p = &x->rep->c[SURF_CAUSE_POSTURE];
    if (p->tried && !strcmp(p->value, x->rep->posture)) {
        p->best = c->best;
        memcpy(p->fold_held, c->fold_held, sizeof p->fold_held);
    }
    return 0;
}

int surface_diagnose_run(const surf_opts *o, surf_report *rep, bct_error *err)
{
    double t0 = surface_fe_now();
    memset(rep, 0, sizeof *rep);
    rep->o = *o;
    surf_ctx x = {.o = &rep->o, .rep = rep, .err = err};
    char vox[128];
    if (o->voxel_mm) {
        snprintf(vox, sizeof vox, "mechanics.voxel_mm=%s", o->voxel_mm);
        x.base_over[x.nbase++] = vox;
    }
    /* The scan's posture: the config's gravity_dir. */
    static char posture[16];
    snprintf(posture, sizeof posture, "standing");
    {
        bct_config *c = bct_config_load(o->config, NULL, NULL, 0, err);
        if (!c)
            return -1;
        bct_params *p = bct_config_params(c, BCT_ROLE_MECHANICS);
        const char *g;
        if (p && bct_params_string(p, "gravity_dir", "standing", &g, err) == 0)
            snprintf(posture, sizeof posture, "%s", g);
        bct_params_destroy(p);
        bct_config_destroy(c);
    }
    rep->posture = posture;
    if (!(x.scan = bct_cloud_read(o->scan, err)))
        return -1;
    rep->n = x.scan->n;
    if (!(x.sector = calloc(x.scan->n, sizeof *x.sector))) {
        ctx_free(&x);
        return bct_error_set(err, "out of memory");
    }
    surf_eval base;
    int rc = baseline(&x, &base);
    rep->c[SURF_CAUSE_NONE].tried = 1;
    for (int k = 1; k < SURF_CAUSE_N && !rc; k++) {
        if (o->candidates && !(o->candidates & (1u << k)))
            continue;
        surf_cand *c = &rep->c[k];
        x.cur = c;
        c->tried = 1, c->k = 1;
        fprintf(stderr, "candidate %s:\n", surface_cause_name[k]);
        rc = k == SURF_CAUSE_STIFFNESS || k == SURF_CAUSE_SKIN ? fit_stiffness(&x, c, k, &base)
                                                              : fit_choice(&x, c, k, &base);
        if (!rc)
            fprintf(stderr, "candidate %s: %s, RMS %.3f mm; %d FE runs, %.1f s\n", surface_cause_name[k], c->value,
                    sqrt(c->best.fit[SURF_FOLDS]), c->runs, c->seconds);
    }
    if (!rc)
        rc = rescore_baseline(&x);
    if (!rc)
        select_cause(rep);
    rep->seconds = surface_fe_now() - t0;
    ctx_free(&x);
    return rc;
}
