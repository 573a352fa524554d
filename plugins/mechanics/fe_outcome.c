/* fe_outcome.c - boundary surface of the mesh and the healed-breast outcome
 * (see fe_outcome.h). */
#include "fe_outcome.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct face_key {
    int32_t s[3];               /* sorted nodes: the key */
    int32_t n[3];               /* outward-oriented nodes */
} face_key;

static int cmp_face(const void *a, const void *b)
{
    const face_key *p = a, *q = b;
    for (int i = 0; i < 3; i++)
        if (p->s[i] != q->s[i])
            return p->s[i] < q->s[i] ? -1 : 1;
    return 0;
}

static void sub3(const double *a, const double *b, double *c)
{
    c[0] = a[0] - b[0], c[1] = a[1] - b[1], c[2] = a[2] - b[2];
}

static void cross3(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1], c[1] = a[2] * b[0] - a[0] * b[2], c[2] = a[0] * b[1] - a[1] * b[0];
}

/* Face q of element e, oriented so that its normal points away from the
 * fourth node (outward for a boundary face). */
static void element_face(const fe_mesh *m, size_t e, int q, face_key *f)
{
    const int32_t *t = m->tet + 4 * e;
    int k = 0;
    for (int a = 0; a < 4; a++)
        if (a != q)
            f->n[k++] = t[a];
    double u[3], v[3], w[3], c[3];
    sub3(m->X + 3 * f->n[1], m->X + 3 * f->n[0], u);
    sub3(m->X + 3 * f->n[2], m->X + 3 * f->n[0], v);
    sub3(m->X + 3 * t[q], m->X + 3 * f->n[0], w);
    cross3(u, v, c);
    if (c[0] * w[0] + c[1] * w[1] + c[2] * w[2] > 0) {
        int32_t s = f->n[1];
        f->n[1] = f->n[2], f->n[2] = s;
    }
    memcpy(f->s, f->n, sizeof f->s);
    for (int i = 0; i < 2; i++) /* sort three */
        for (int j = 0; j < 2 - i; j++)
            if (f->s[j] > f->s[j + 1]) {
                int32_t s = f->s[j];
                f->s[j] = f->s[j + 1], f->s[j + 1] = s;
            }
}

/* Faces that belong to one element only: the boundary. */
static int boundary_faces(fe_outcome *O, bct_error *err)
{
    const fe_mesh *m = O->mesh;
    face_key *all = malloc(4 * m->ne * sizeof *all);
    O->face = malloc(3 * 4 * m->ne * sizeof *O->face);
    if (!all || !O->face) {
        free(all);
        return bct_error_set(err, "mechanics: out of memory for the skin surface");
    }
    for (size_t e = 0; e < m->ne; e++)
        for (int q = 0; q < 4; q++)
            element_face(m, e, q, &all[4 * e + q]);
    qsort(all, 4 * m->ne, sizeof *all, cmp_face);
    O->nface = 0;
    for (size_t i = 0; i < 4 * m->ne;) {
        size_t j = i + 1;
        while (j < 4 * m->ne && cmp_face(&all[i], &all[j]) == 0)
            j++;
        if (j == i + 1)
            memcpy(O->face + 3 * O->nface++, all[i].n, 3 * sizeof(int32_t));
        i = j;
    }
    free(all);
    return 0;
}

/* The skin: boundary faces not lying on the chest wall, and their nodes. */
static int skin(fe_outcome *O, bct_error *err)
{
    const fe_mesh *m = O->mesh;
    int32_t *slot = malloc(m->nn * sizeof *slot);
    O->skin_face = calloc(O->nface, 1);
    O->skin_node = malloc(m->nn * sizeof *O->skin_node);
    if (!slot || !O->skin_face || !O->skin_node) {
        free(slot);
        return bct_error_set(err, "mechanics: out of memory for the skin surface");
    }
    for (size_t a = 0; a < m->nn; a++)
        slot[a] = -1;
    O->n_skin = 0;
    for (size_t f = 0; f < O->nface; f++) {
        const int32_t *n = O->face + 3 * f;
        if (m->chest[n[0]] && m->chest[n[1]] && m->chest[n[2]])
            continue;
        O->skin_face[f] = 1;
        for (int q = 0; q < 3; q++)
            if (slot[n[q]] < 0)
                slot[n[q]] = O->n_skin, O->skin_node[O->n_skin++] = n[q];
    }
    free(slot);
    return 0;
}

fe_outcome *fe_outcome_create(const fe_mesh *mesh, const double notch_mm[2], bct_error *err)
{
    fe_outcome *O = calloc(1, sizeof *O);
    if (!O)
        return bct_error_set(err, "mechanics: out of memory"), NULL;
    O->mesh = mesh;
    O->notch_mm[0] = notch_mm[0], O->notch_mm[1] = notch_mm[1];
    O->dent_threshold_mm = 2.0;
    if (boundary_faces(O, err) || skin(O, err)) {
        fe_outcome_destroy(O);
        return NULL;
    }
    O->x_pre = calloc(3 * mesh->nn, sizeof *O->x_pre);
    O->normal = calloc(3 * (size_t)O->n_skin, sizeof *O->normal);
    O->area = calloc((size_t)O->n_skin, sizeof *O->area);
    O->skin = calloc((size_t)O->n_skin * BCT_SKIN_STRIDE, sizeof *O->skin);
    if (!O->x_pre || !O->normal || !O->area || !O->skin) {
        fe_outcome_destroy(O);
        return bct_error_set(err, "mechanics: out of memory for the skin surface"), NULL;
    }
    O->out.n_skin = O->n_skin, O->out.skin = O->skin;
    return O;
}

void fe_outcome_destroy(fe_outcome *O)
{
    if (!O)
        return;
    free(O->face), free(O->skin_face), free(O->skin_node), free(O->x_pre), free(O->normal), free(O->area);
    free(O->skin);
    free(O);
}

/* Area-weighted outward normals and a third of each adjacent face's area
 * at the skin nodes, on the pre-op surface. */
void fe_outcome_set_preop(fe_outcome *O, const double *u_pre)
{
    const fe_mesh *m = O->mesh;
    for (size_t i = 0; i < 3 * m->nn; i++)
        O->x_pre[i] = m->X[i] + u_pre[i];
    int32_t *slot = malloc(m->nn * sizeof *slot);
    if (!slot)
        return;
    for (int32_t s = 0; s < O->n_skin; s++)
        slot[O->skin_node[s]] = s;
    memset(O->normal, 0, 3 * (size_t)O->n_skin * sizeof *O->normal);
    memset(O->area, 0, (size_t)O->n_skin * sizeof *O->area);
    for (size_t f = 0; f < O->nface; f++) {
        if (!O->skin_face[f])
            continue;
        const int32_t *n = O->face + 3 * f;
        double u[3], v[3], c[3];
        sub3(O->x_pre + 3 * n[1], O->x_pre + 3 * n[0], u);
        sub3(O->x_pre + 3 * n[2], O->x_pre + 3 * n[0], v);
        cross3(u, v, c); /* |c| = 2 area */
        double a = 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        for (int q = 0; q < 3; q++) {
            int32_t s = slot[n[q]];
            O->area[s] += a / 3;
            for (int d = 0; d < 3; d++)
                O->normal[3 * s + d] += c[d];
        }
    }
    for (int32_t s = 0; s < O->n_skin; s++) {
        double *nv = O->normal + 3 * s, l = sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
        for (int d = 0; d < 3 && l > 0; d++)
            nv[d] /= l;
    }
    free(slot);
    O->v_pre = fe_outcome_volume(O, u_pre);
}

double fe_outcome_volume(const fe_outcome *O, const double *u)
{
    const double *X = O->mesh->X;
    double V = 0;
    for (size_t f = 0; f < O->nface; f++) {
        const int32_t *n = O->face + 3 * f;
        double p[3][3], c[3];
        for (int q = 0; q < 3; q++)
            for (int d = 0; d < 3; d++)
                p[q][d] = X[3 * n[q] + d] + u[3 * n[q] + d];
        cross3(p[1], p[2], c);
        V += (p[0][0] * c[0] + p[0][1] * c[1] + p[0][2] * c[2]) / 6;
    }
    return V;
}

/* BRA (Pezner et al. 1985) and the BCCT.core indices (Cardoso & Cardoso
 * 2007) in the frontal (x, z) plane, the untreated breast being the mirror
 * image of the pre-op one: its distances to the midline and the notch are
 * those of the pre-op breast. Lowest contour point: the lowest free skin
 * node. Writes BRA (mm), pBRA, pLBC, pUNR. */
static void asymmetry(fe_outcome *O, const double *u, const uint8_t *fixed_node, double *v)
{
    const fe_mesh *m = O->mesh;
    double low_pre = 1e300, low = 1e300;
    for (int32_t s = 0; s < O->n_skin; s++) {
        int32_t a = O->skin_node[s];
        if (fixed_node && fixed_node[a])
            continue;
        low_pre = fmin(low_pre, 1e3 * O->x_pre[3 * a + 2]);
        low = fmin(low, 1e3 * (m->X[3 * a + 2] + u[3 * a + 2]));
    }
    int32_t np = m->nipple >= 0 ? m->nipple : O->skin_node[0];
    double xu = 1e3 * O->x_pre[3 * np], zu = 1e3 * O->x_pre[3 * np + 2];
    double xt = 1e3 * (m->X[3 * np] + u[3 * np]), zt = 1e3 * (m->X[3 * np + 2] + u[3 * np + 2]);
    double Xu = fabs(O->notch_mm[0] - xu), Yu = O->notch_mm[1] - zu;
    double Xt = fabs(O->notch_mm[0] - xt), Yt = O->notch_mm[1] - zt;
    double N = hypot(Xu, Yu);
    v[BCT_OUT_BRA] = hypot(Xt - Xu, Yt - Yu);
    v[BCT_OUT_PBRA] = v[BCT_OUT_BRA] / N;
    v[BCT_OUT_PLBC] = fabs((O->notch_mm[1] - low) - (O->notch_mm[1] - low_pre)) / N;
    v[BCT_OUT_PUNR] = fabs((zt - low) - (zu - low_pre)) / N;
}

const bct_outcome *fe_outcome_compute(fe_outcome *O, const double *u, const uint8_t *fixed_node)
{
    const fe_mesh *m = O->mesh;
    double *v = O->out.values, wsum = 0, dsum = 0, dmin = 0, dent = 0;
    for (int32_t s = 0; s < O->n_skin; s++) {
        int32_t a = O->skin_node[s];
        double d = 0;
        float *k = O->skin + (size_t)s * BCT_SKIN_STRIDE;
        for (int c = 0; c < 3; c++) {
            double x = m->X[3 * a + c] + u[3 * a + c];
            d += (x - O->x_pre[3 * a + c]) * O->normal[3 * s + c];
            k[c] = (float)(1e3 * O->x_pre[3 * a + c]);
            k[3 + c] = (float)(1e3 * x);
        }
        d *= 1e3; /* mm */
        k[6] = (float)d, k[7] = (float)(1e6 * O->area[s]);
        wsum += O->area[s], dsum += O->area[s] * d;
        dmin = fmin(dmin, d);
        if (d < -O->dent_threshold_mm)
            dent += O->area[s];
    }
    v[BCT_OUT_SKIN_MEAN] = wsum > 0 ? dsum / wsum : 0;
    v[BCT_OUT_DENT_DEPTH] = -dmin;
    v[BCT_OUT_DENT_AREA] = 1e4 * dent;
    v[BCT_OUT_VOLUME_DEFICIT] = 1e6 * (O->v_pre - fe_outcome_volume(O, u));
    int32_t np = m->nipple;
    for (int c = 0; c < 3; c++)
        v[BCT_OUT_NIPPLE_DX + c] = np >= 0 ? 1e3 * (m->X[3 * np + c] + u[3 * np + c] - O->x_pre[3 * np + c]) : 0;
    asymmetry(O, u, fixed_node, v);
    return &O->out;
}
