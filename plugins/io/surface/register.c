/* register.c - k-d tree, normals, point-to-plane ICP and signed distances
 * (see register.h). */
#include "register.h"

#include <flann/flann.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- k-d tree (FLANN) ------------------------------------------------------ */

struct bct_kdtree {
    flann_index_t index;
    float *data;                /* FLANN keeps a pointer to it: owned here */
    struct FLANNParameters p;
    size_t n;
};

bct_kdtree *bct_kdtree_create(const bct_cloud *c, bct_error *err)
{
    bct_kdtree *t = calloc(1, sizeof *t);
    if (!t || !(t->data = malloc(3 * (c->n ? c->n : 1) * sizeof *t->data))) {
        free(t);
        bct_error_set(err, "out of memory for a k-d tree of %zu points", c->n);
        return NULL;
    }
    for (size_t i = 0; i < 3 * c->n; i++)
        t->data[i] = (float)c->xyz[i];
    t->p = DEFAULT_FLANN_PARAMETERS;
    t->p.algorithm = FLANN_INDEX_KDTREE_SINGLE;   /* the exact tree for low dimensions */
    t->p.leaf_max_size = 10;
    t->p.checks = FLANN_CHECKS_UNLIMITED;          /* exact search: no approximation */
    t->p.cores = 2;                                /* each query alone: the same result on any count */
    t->p.log_level = FLANN_LOG_NONE;
    float speedup;
    t->n = c->n;
    t->index = flann_build_index_float(t->data, (int)c->n, 3, &speedup, &t->p);
    if (!t->index) {
        bct_error_set(err, "FLANN could not build a k-d tree of %zu points", c->n);
        bct_kdtree_destroy(t);
        return NULL;
    }
    return t;
}

void bct_kdtree_knn(const bct_kdtree *t, const double *q, size_t nq, int k, int *idx, double *d2)
{
    enum { CHUNK = 4096 };
    float qf[3 * CHUNK], df[CHUNK * 16];
    struct FLANNParameters p = t->p;
    for (size_t s = 0; s < nq; s += CHUNK) {
        size_t m = nq - s < CHUNK ? nq - s : CHUNK;
        int kk = k > 16 ? 16 : k;
        for (size_t i = 0; i < 3 * m; i++)
            qf[i] = (float)q[3 * s + i];
        flann_find_nearest_neighbors_index_float(t->index, qf, (int)m, idx + s * kk, df, kk, &p);
        for (size_t i = 0; i < m * kk; i++)
            d2[s * kk + i] = df[i];
    }
}

void bct_kdtree_destroy(bct_kdtree *t)
{
    if (!t)
        return;
    if (t->index)
        flann_free_index_float(t->index, &t->p);
    free(t->data);
    free(t);
}

/* ---- normals ------------------------------------------------------------------ */

static void centroid(const bct_cloud *c, double m[3])
{
    m[0] = m[1] = m[2] = 0;
    for (size_t i = 0; i < c->n; i++)
        for (int a = 0; a < 3; a++)
            m[a] += c->xyz[3 * i + a];
    for (int a = 0; a < 3; a++)
        m[a] /= c->n ? (double)c->n : 1.0;
}

/* Eigenvectors of the symmetric 3x3 C (row major) as the columns of V,
 * eigenvalues descending. */
static void eigen3(const double C[9], double V[9], double lambda[3])
{
    double a[9];
    memcpy(a, C, sizeof a);
    gsl_matrix_view A = gsl_matrix_view_array(a, 3, 3);
    gsl_matrix_view E = gsl_matrix_view_array(V, 3, 3);
    gsl_vector_view L = gsl_vector_view_array(lambda, 3);
    gsl_eigen_symmv_workspace *w = gsl_eigen_symmv_alloc(3);
    gsl_eigen_symmv(&A.matrix, &L.vector, &E.matrix, w);
    gsl_eigen_symmv_free(w);
    gsl_eigen_symmv_sort(&L.vector, &E.matrix, GSL_EIGEN_SORT_VAL_DESC);
}

double *bct_cloud_normals(const bct_cloud *c, const bct_kdtree *t, int k)
{
    if (k > 16)
        k = 16;
    double *nrm = malloc(3 * (c->n ? c->n : 1) * sizeof *nrm), m[3];
    int *idx = malloc((c->n ? c->n : 1) * k * sizeof *idx);
    double *d2 = malloc((c->n ? c->n : 1) * k * sizeof *d2);
    if (!nrm || !idx || !d2) {
        free(nrm), free(idx), free(d2);
        return NULL;
    }
    centroid(c, m);
    bct_kdtree_knn(t, c->xyz, c->n, k, idx, d2);
    for (size_t i = 0; i < c->n; i++) {
        double mu[3] = {0, 0, 0}, C[9] = {0}, V[9], l[3];
        for (int j = 0; j < k; j++)
            for (int a = 0; a < 3; a++)
                mu[a] += c->xyz[3 * idx[i * k + j] + a] / k;
        for (int j = 0; j < k; j++) {
            const double *x = c->xyz + 3 * idx[i * k + j];
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++)
                    C[3 * a + b] += (x[a] - mu[a]) * (x[b] - mu[b]);
        }
        eigen3(C, V, l);
        double n[3] = {V[2], V[5], V[8]}, out = 0;   /* least spread: the last column */
        for (int a = 0; a < 3; a++)
            out += n[a] * (c->xyz[3 * i + a] - m[a]);
        for (int a = 0; a < 3; a++)
            nrm[3 * i + a] = out < 0 ? -n[a] : n[a];
    }
    free(idx), free(d2);
    return nrm;
}

/* ---- rigid transforms ------------------------------------------------------- */

void bct_rigid_identity(bct_rigid *T)
{
    memset(T, 0, sizeof *T);
    T->R[0] = T->R[4] = T->R[8] = 1;
}

void bct_rigid_apply(const bct_rigid *T, const double *x, double *y)
{
    double r[3];
    for (int a = 0; a < 3; a++)
        r[a] = T->R[3 * a] * x[0] + T->R[3 * a + 1] * x[1] + T->R[3 * a + 2] * x[2] + T->t[a];
    memcpy(y, r, sizeof r);
}

double bct_rigid_angle_deg(const bct_rigid *T)
{
    double c = 0.5 * (T->R[0] + T->R[4] + T->R[8] - 1);
    return acos(fmax(-1, fmin(1, c))) * 180 / M_PI;
}

void bct_rotation_of(const double w[3], double R[9])
{
    double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    double k[3] = {0, 0, 0};
    if (th > 0)
        for (int a = 0; a < 3; a++)
            k[a] = w[a] / th;
    double c = cos(th), s = sin(th), v = 1 - c;
    double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            R[3 * a + b] = (a == b ? c : 0) + s * K[3 * a + b] + v * k[a] * k[b];
}

/* T <- (S, s) o T. */
static void compose(const double S[9], const double s[3], bct_rigid *T)
{
    bct_rigid o = *T;
    for (int a = 0; a < 3; a++) {
        T->t[a] = s[a];
        for (int b = 0; b < 3; b++) {
            T->R[3 * a + b] = 0;
            for (int c = 0; c < 3; c++)
                T->R[3 * a + b] += S[3 * a + c] * o.R[3 * c + b];
            T->t[a] += S[3 * a + b] * o.t[b];
        }
    }
}

/* ---- ICP --------------------------------------------------------------------- */

void bct_icp_defaults(bct_icp_opts *o)
{
    memset(o, 0, sizeof *o);
    o->init = BCT_INIT_PCA;
    bct_rigid_identity(&o->T0);
    o->max_iter = 60;
    o->reject_mm = 20;
    o->min_points = 100;
    o->min_overlap = 0.5;
}

/* What an ICP run works on: the model, its normals and tree, and the scan
 * points used (a deterministic subsample of at most ICP_POINTS). */
#define ICP_POINTS 20000
#define COARSE_POINTS 4000
typedef struct icp_work {
    const bct_cloud *model;
    const double *normals;
    const bct_kdtree *tree;
    double *p, *y, *d2, *res;   /* scan points, moved points, squared distances, |residuals| */
    int *idx;
    size_t n;
} icp_work;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The median of v[0..n-1] (reorders v). */
static double median(double *v, size_t n)
{
    qsort(v, n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The gates of a step: pairs farther apart than gate_mm, or farther from
 * the model's tangent plane than plane_mm, are left out. */
typedef struct icp_gate {
    double gate_mm, plane_mm;
} icp_gate;

/* One Gauss-Newton step of point-to-plane ICP (Low 2004, eq. 6-8) over the
 * pairs the gates keep. Updates T; returns the point-to-plane RMS of those
 * pairs before the step (INFINITY when fewer than 6), their robust scale
 * (1.4826 x the median |residual|) in *scale, the step's size in *step. */
static double icp_step(icp_work *w, bct_rigid *T, const icp_gate *g, double *step, double *scale)
{
    for (size_t i = 0; i < w->n; i++)
        bct_rigid_apply(T, w->p + 3 * i, w->y + 3 * i);
    bct_kdtree_knn(w->tree, w->y, w->n, 1, w->idx, w->d2);
    double A[36] = {0}, b[6] = {0}, ss = 0;
    size_t used = 0;
    *step = 0;
    for (size_t i = 0; i < w->n; i++) {
        const double *y = w->y + 3 * i, *q = w->model->xyz + 3 * w->idx[i], *n = w->normals + 3 * w->idx[i];
        double r = (y[0] - q[0]) * n[0] + (y[1] - q[1]) * n[1] + (y[2] - q[2]) * n[2];
        if (w->d2[i] > g->gate_mm * g->gate_mm || fabs(r) > g->plane_mm)
            continue;
        double a[6] = {y[1] * n[2] - y[2] * n[1], y[2] * n[0] - y[0] * n[2], y[0] * n[1] - y[1] * n[0],
                       n[0], n[1], n[2]};
        for (int j = 0; j < 6; j++) {
            b[j] -= a[j] * r;
            for (int k = 0; k < 6; k++)
                A[6 * j + k] += a[j] * a[k];
        }
        w->res[used++] = fabs(r);
        ss += r * r;
    }
    if (used < 6)
        return INFINITY;
    *scale = 1.4826 * median(w->res, used);
    /* A tiny ridge keeps a flat patch (a direction the data cannot fix)
     * from making the system singular; 1e-9 of the trace moves nothing else. */
    double tr = A[0] + A[7] + A[14] + A[21] + A[28] + A[35];
    for (int j = 0; j < 6; j++)
        A[7 * j] += 1e-9 * tr;
    gsl_matrix_view M = gsl_matrix_view_array(A, 6, 6);
    gsl_vector_view B = gsl_vector_view_array(b, 6);
    gsl_set_error_handler_off();
    if (gsl_linalg_cholesky_decomp1(&M.matrix) || gsl_linalg_cholesky_svx(&M.matrix, &B.vector))
        return sqrt(ss / used);
    double S[9];
    bct_rotation_of(b, S);
    compose(S, b + 3, T);
    /* Radians weighed as 100 mm: a rotation's displacement at the breast's scale. */
    *step = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]) * 100 + sqrt(b[3] * b[3] + b[4] * b[4] + b[5] * b[5]);
    return sqrt(ss / used);
}

/* Up to iters steps from T; the final point-to-plane RMS, the steps taken
 * added to *iters_done. The first two steps keep every pair within gate0
 * (the start may be far); after them a pair is an outlier beyond 2 robust
 * scales from the tangent plane (at least 0.1 mm, the model's own sampling
 * error is ~0.01 mm) or 3 scales plus 3 mm away: a scan sees more than the
 * model (the torso) or less (the chest wall), and a local change (a dent)
 * must be measured, not absorbed by the registration (a 5 mm dent under
 * 1 mm noise still pulls the weakest rotation by 1.3-1.5 deg with 2 scales,
 * 1.8-2.1 deg with 3: tests/surface, README). Converged when a step
 * moves the breast by less than 5% of the scale (1e-3 mm at least): with
 * noise the steps never vanish, since the nearest model point of a scan
 * point, and so its tangent plane, changes in jumps; a jitter of 5% of the
 * noise is far below the registration's own statistical error. */
static double icp_run(icp_work *w, bct_rigid *T, int iters, double gate0, int *iters_done)
{
    icp_gate g = {gate0, INFINITY};
    double rms = INFINITY;
    for (int it = 0; it < iters; it++) {
        double step, scale = 0;
        rms = icp_step(w, T, &g, &step, &scale);
        ++*iters_done;
        if (!isfinite(rms))
            break;
        if (it >= 1)
            g = (icp_gate){fmax(3 * scale, 0.1) + 3.0, fmax(2 * scale, 0.1)};
        if (step < fmax(0.05 * scale, 1e-3))
            break;
    }
    return rms;
}

/* The principal frame of a cloud: the centroid and the axes (columns of V). */
static void principal(const bct_cloud *c, double m[3], double V[9])
{
    double C[9] = {0}, l[3];
    centroid(c, m);
    for (size_t i = 0; i < c->n; i++)
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                C[3 * a + b] += (c->xyz[3 * i + a] - m[a]) * (c->xyz[3 * i + b] - m[b]);
    eigen3(C, V, l);
}

static double det3(const double M[9])
{
    return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) +
           M[2] * (M[3] * M[7] - M[4] * M[6]);
}

/* Start k (0..47) maps the scan's principal axes onto the model's by the
 * signed permutation k (a partial scan may order its axes differently from
 * the whole model): R = Vm P Vs^T, t moves centroid onto centroid. The 24
 * with det R = -1 are reflections: -1 for those. */
static int pca_start(int k, const double mm[3], const double Vm[9], const double ms[3], const double Vs[9],
                     bct_rigid *T)
{
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    const int *pm = perm[k / 8];
    double P[9] = {0}, VmP[9] = {0};
    for (int r = 0; r < 3; r++)
        P[3 * r + pm[r]] = (k >> r) & 1 ? -1 : 1;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            for (int c = 0; c < 3; c++)
                VmP[3 * a + b] += Vm[3 * a + c] * P[3 * c + b];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            T->R[3 * a + b] = 0;
            for (int c = 0; c < 3; c++)
                T->R[3 * a + b] += VmP[3 * a + c] * Vs[3 * b + c];
        }
    if (det3(T->R) < 0)
        return -1;
    for (int a = 0; a < 3; a++)
        T->t[a] = mm[a] - (T->R[3 * a] * ms[0] + T->R[3 * a + 1] * ms[1] + T->R[3 * a + 2] * ms[2]);
    return 0;
}

/* The work of ICP on every stride-th point of scan; -1 out of memory. */
static int work_init(icp_work *w, const bct_cloud *model, const double *normals, const bct_kdtree *tree,
                     const bct_cloud *scan, size_t stride)
{
    *w = (icp_work){.model = model, .normals = normals, .tree = tree, .n = (scan->n + stride - 1) / stride};
    w->p = malloc(3 * w->n * sizeof *w->p);
    w->y = malloc(3 * w->n * sizeof *w->y);
    w->d2 = malloc(w->n * sizeof *w->d2);
    w->res = malloc(w->n * sizeof *w->res);
    w->idx = malloc(w->n * sizeof *w->idx);
    if (!w->p || !w->y || !w->d2 || !w->res || !w->idx)
        return -1;
    for (size_t i = 0; i < w->n; i++)
        memcpy(w->p + 3 * i, scan->xyz + 3 * i * stride, 3 * sizeof *w->p);
    return 0;
}

static void work_free(icp_work *w)
{
    free(w->p), free(w->y), free(w->d2), free(w->res), free(w->idx);
}

/* How well T puts w's points on the model: the RMS distance to the nearest
 * model point, each capped at cap (mm). A wrong start can have a small
 * point-to-plane residual on a few pairs; this counts every point. */
static double start_score(icp_work *w, const bct_rigid *T, double cap)
{
    for (size_t i = 0; i < w->n; i++)
        bct_rigid_apply(T, w->p + 3 * i, w->y + 3 * i);
    bct_kdtree_knn(w->tree, w->y, w->n, 1, w->idx, w->d2);
    double se = 0;
    for (size_t i = 0; i < w->n; i++)
        se += fmin(w->d2[i], cap * cap);
    return sqrt(se / (double)w->n);
}

/* The best of the 24 principal-axis starts, on at most START_POINTS scan
 * points (which start wins needs no more). */
#define START_POINTS 500
static int best_pca_start(const bct_cloud *model, const double *normals, const bct_kdtree *tree,
                          const bct_cloud *scan, const bct_icp_opts *o, bct_rigid *T, int *tried, int *iters)
{
    double mm[3], Vm[9], ms[3], Vs[9], best = INFINITY;
    icp_work w;
    if (work_init(&w, model, normals, tree, scan, (scan->n + START_POINTS - 1) / START_POINTS)) {
        work_free(&w);
        return -1;
    }
    principal(model, mm, Vm);
    principal(scan, ms, Vs);
    /* Each start scored as it is (one nearest-neighbour pass), then the
     * best three refined by a few ICP steps: wrong starts put the scan far
     * from the model, where exact searches are slow. */
    bct_rigid cand[24];
    double score[24];
    int nc = 0;
    for (int k = 0; k < 48 && nc < 24; k++) {
        bct_rigid c;
        if (!pca_start(k, mm, Vm, ms, Vs, &c)) {
            cand[nc] = c;
            score[nc++] = start_score(&w, &c, o->reject_mm);
        }
    }
    *tried = nc;
    for (int pass = 0; pass < 3 && pass < nc; pass++) {
        int k = 0;
        for (int j = 1; j < nc; j++)
            if (score[j] < score[k])
                k = j;
        score[k] = INFINITY;
        bct_rigid c = cand[k];
        double rms = icp_run(&w, &c, 5, 1e9, iters);
        double sc = isfinite(rms) ? start_score(&w, &c, o->reject_mm) : INFINITY;
        if (sc < best) {
            best = sc;
            *T = c;
        }
    }
    work_free(&w);
    return 0;
}

/* Scan points s .. s+m-1 (m <= MOVED_CHUNK) moved by T into y, and the
 * nearest model point of each. */
#define MOVED_CHUNK 4096
static void moved_nearest(const bct_kdtree *tree, const bct_cloud *scan, const bct_rigid *T, size_t s, size_t m,
                          double *y, int *idx, double *d2)
{
    for (size_t i = 0; i < m; i++)
        bct_rigid_apply(T, scan->xyz + 3 * (s + i), y + 3 * i);
    bct_kdtree_knn(tree, y, m, 1, idx, d2);
}

/* Fraction of all scan points within 10 mm of the model after T. */
static double overlap_of(const bct_kdtree *tree, const bct_cloud *scan, const bct_rigid *T)
{
    size_t near = 0;
    for (size_t s = 0; s < scan->n; s += MOVED_CHUNK) {
        size_t m = scan->n - s < MOVED_CHUNK ? scan->n - s : MOVED_CHUNK;
        double y[3 * MOVED_CHUNK], d2[MOVED_CHUNK];
        int idx[MOVED_CHUNK];
        moved_nearest(tree, scan, T, s, m, y, idx, d2);
        for (size_t i = 0; i < m; i++)
            near += d2[i] < 100.0;
    }
    return scan->n ? (double)near / (double)scan->n : 0;
}

int bct_icp(const bct_cloud *model, const double *normals, const bct_kdtree *tree, const bct_cloud *scan,
            const bct_icp_opts *o, bct_icp_result *res, bct_error *err)
{
    memset(res, 0, sizeof *res);
    if (model->n < (size_t)o->min_points || scan->n < (size_t)o->min_points)
        return bct_error_set(err, "too few points to register: model %zu, scan %zu (at least %d each)", model->n,
                             scan->n, o->min_points);
    bct_rigid T;
    bct_rigid_identity(&T);
    icp_work w;
    int bad = work_init(&w, model, normals, tree, scan, (scan->n + ICP_POINTS - 1) / ICP_POINTS);
    if (!bad && o->init == BCT_INIT_GIVEN)
        T = o->T0;
    else if (!bad && o->init == BCT_INIT_PCA)
        bad = best_pca_start(model, normals, tree, scan, o, &T, &res->init_tried, &res->iterations);
    if (bad) {
        work_free(&w);
        return bct_error_set(err, "out of memory for ICP on %zu points", scan->n);
    }
    /* Coarse to fine: to convergence on COARSE_POINTS, then a few steps on
     * ICP_POINTS, which is what the accuracy needs. */
    icp_work coarse;
    if (work_init(&coarse, model, normals, tree, scan, (scan->n + COARSE_POINTS - 1) / COARSE_POINTS) == 0)
        icp_run(&coarse, &T, o->max_iter, o->reject_mm, &res->iterations);
    work_free(&coarse);
    res->rms_mm = icp_run(&w, &T, o->max_iter < 10 ? o->max_iter : 10, o->reject_mm, &res->iterations);
    res->T = T;
    work_free(&w);
    res->overlap = overlap_of(tree, scan, &T);
    if (!isfinite(res->rms_mm) || res->overlap < o->min_overlap)
        return bct_error_set(err, "the scan and the model are too far apart to register: after %d ICP "
                             "iterations %.0f%% of the scan lies within 10 mm of the model (at least %.0f%% "
                             "needed), residual %.3g mm",
                             res->iterations, 100 * res->overlap, 100 * o->min_overlap, res->rms_mm);
    return 0;
}

void bct_signed_distance(const bct_cloud *model, const double *normals, const bct_kdtree *tree,
                         const bct_cloud *scan, const bct_rigid *T, double *d)
{
    for (size_t s = 0; s < scan->n; s += MOVED_CHUNK) {
        size_t m = scan->n - s < MOVED_CHUNK ? scan->n - s : MOVED_CHUNK;
        double y[3 * MOVED_CHUNK], d2[MOVED_CHUNK];
        int idx[MOVED_CHUNK];
        moved_nearest(tree, scan, T, s, m, y, idx, d2);
        for (size_t i = 0; i < m; i++) {
            const double *q = model->xyz + 3 * idx[i], *n = normals + 3 * idx[i], *p = y + 3 * i;
            d[s + i] = (p[0] - q[0]) * n[0] + (p[1] - q[1]) * n[1] + (p[2] - q[2]) * n[2];
        }
    }
}
