/* ca_band.c - the numeric pieces the CA stages share: the eq. 3.6 update of
 * one site, the row-span bands that confine diffusion to where it can reach,
 * and exact K-largest selection with a seeded deterministic tie-break (the
 * exact replacement for the bisections of alg. 3.2 / 3.3). */
#include "ca.h"

#include <limits.h>
#include <stdlib.h>
#include <string.h>

static const float inv12 = 1.0f / 12.0f;

/* Mean of the neighbours that exist: 12 inside the box, fewer on its faces
 * (the boundary rule: a missing neighbour is not counted, it is not zero). */
static inline float mean_of(float s, int n)
{
    return n == BCT_HCP_NB ? s * inv12 : s / (float)n;
}

float ca_diffuse_site_table(const long nb[BCT_HCP_NB], const float *src, size_t site, float lam)
{
    float s = 0.0f, p = src[site];
    int n = 0;
    for (int m = 0; m < BCT_HCP_NB; m++)
        if (nb[m] >= 0) {
            s += src[nb[m]];
            n++;
        }
    return p + lam * (mean_of(s, n) - p);
}

/* ---- tie-break keys ---- */

/* A bijection of 32-bit integers (xorshift-multiply steps are invertible),
 * so distinct sites never share a key. */
static uint32_t mix32(uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}

static uint64_t splitmix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

uint32_t ca_salt(const ca *c, int stage)
{
    return (uint32_t)splitmix64(c->par.seed * 8 + (uint64_t)c->step * 4 + (uint64_t)stage);
}

uint64_t ca_key(float v, size_t site, uint32_t salt)
{
    uint32_t bits = 0;
    if (v > 0.0f)
        memcpy(&bits, &v, sizeof bits); /* order of non-negative floats */
    return ((uint64_t)bits << 32) | mix32((uint32_t)site ^ salt);
}

static void swap64(uint64_t *a, uint64_t *b)
{
    uint64_t t = *a;
    *a = *b;
    *b = t;
}

/* Quickselect in descending order with a median-of-three pivot. */
uint64_t ca_kth_largest(uint64_t *a, size_t n, size_t k)
{
    size_t lo = 0, hi = n - 1, want = k - 1;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (a[mid] > a[lo])
            swap64(&a[mid], &a[lo]);
        if (a[hi] > a[lo])
            swap64(&a[hi], &a[lo]);
        if (a[mid] > a[hi])
            swap64(&a[mid], &a[hi]);
        uint64_t piv = a[hi]; /* median of the three */
        size_t st = lo;
        for (size_t x = lo; x < hi; x++)
            if (a[x] > piv)
                swap64(&a[x], &a[st++]);
        swap64(&a[st], &a[hi]);
        if (st == want)
            return a[st];
        if (st < want)
            lo = st + 1;
        else
            hi = st - 1;
    }
    return a[lo];
}

/* ---- row spans ---- */

int ca_spans_alloc(ca_spans *s, const bct_hcp *h)
{
    size_t rows = (size_t)h->ny * h->nz;
    s->lo = malloc(rows * sizeof *s->lo);
    s->hi = malloc(rows * sizeof *s->hi);
    s->tlo = malloc(rows * sizeof *s->tlo);
    s->thi = malloc(rows * sizeof *s->thi);
    if (!s->lo || !s->hi || !s->tlo || !s->thi)
        return -1;
    for (size_t r = 0; r < rows; r++)
        s->lo[r] = INT_MAX, s->hi[r] = -1;
    s->j0 = s->k0 = 0, s->j1 = s->k1 = -1;
    return 0;
}

void ca_spans_free(ca_spans *s)
{
    free(s->lo);
    free(s->hi);
    free(s->tlo);
    free(s->thi);
    s->lo = s->hi = s->tlo = s->thi = NULL;
}

/* Empties the rows of s's bounding box: rows outside it are always empty. */
static void spans_clear(ca_spans *s, const bct_hcp *h)
{
    for (int k = s->k0; k <= s->k1; k++)
        for (int j = s->j0; j <= s->j1; j++) {
            size_t r = (size_t)j + (size_t)h->ny * k;
            s->lo[r] = INT_MAX, s->hi[r] = -1;
        }
    s->j0 = s->k0 = 0, s->j1 = s->k1 = -1;
}

/* Grows the bounding rows of s to include row (j, k). */
static void bbox_add(ca_spans *s, int j, int k)
{
    if (s->j1 < s->j0) {
        s->j0 = s->j1 = j, s->k0 = s->k1 = k;
        return;
    }
    if (j < s->j0) s->j0 = j;
    if (j > s->j1) s->j1 = j;
    if (k < s->k0) s->k0 = k;
    if (k > s->k1) s->k1 = k;
}

static void spans_add(ca_spans *s, const bct_hcp *h, int i, int j, int k)
{
    size_t r = (size_t)j + (size_t)h->ny * k;
    if (i < s->lo[r])
        s->lo[r] = i;
    if (i > s->hi[r])
        s->hi[r] = i;
    bbox_add(s, j, k);
}

void ca_spans_from_list(ca_spans *s, const bct_hcp *h, const size_t *sites, size_t n)
{
    spans_clear(s, h);
    for (size_t x = 0; x < n; x++) {
        int i, j, k;
        bct_hcp_ijk(h, sites[x], &i, &j, &k);
        spans_add(s, h, i, j, k);
    }
}

void ca_spans_dilate(ca_spans *dst, const ca_spans *src, const bct_hcp *h)
{
    spans_clear(dst, h);
    if (src->j1 < src->j0)
        return;
    int ny = h->ny;
    int j0 = src->j0 > 0 ? src->j0 - 1 : 0, j1 = src->j1 < ny - 1 ? src->j1 + 1 : ny - 1;
    int k0 = src->k0 > 0 ? src->k0 - 1 : 0, k1 = src->k1 < h->nz - 1 ? src->k1 + 1 : h->nz - 1;
    /* separable: first across j (within src's planes), then across k */
    for (int k = src->k0; k <= src->k1; k++)
        for (int j = j0; j <= j1; j++) {
            int lo = INT_MAX, hi = -1;
            for (int a = j - 1; a <= j + 1; a++) {
                if (a < src->j0 || a > src->j1)
                    continue;
                size_t r = (size_t)a + (size_t)ny * k;
                if (src->lo[r] < lo) lo = src->lo[r];
                if (src->hi[r] > hi) hi = src->hi[r];
            }
            size_t r = (size_t)j + (size_t)ny * k;
            dst->tlo[r] = lo, dst->thi[r] = hi;
        }
    for (int k = k0; k <= k1; k++)
        for (int j = j0; j <= j1; j++) {
            int lo = INT_MAX, hi = -1;
            for (int b = k - 1; b <= k + 1; b++) {
                if (b < src->k0 || b > src->k1)
                    continue;
                size_t r = (size_t)j + (size_t)ny * b;
                if (dst->tlo[r] < lo) lo = dst->tlo[r];
                if (dst->thi[r] > hi) hi = dst->thi[r];
            }
            if (lo > hi)
                continue;
            size_t r = (size_t)j + (size_t)ny * k;
            dst->lo[r] = lo > 0 ? lo - 1 : 0;
            dst->hi[r] = hi < h->nx - 1 ? hi + 1 : h->nx - 1;
            bbox_add(dst, j, k);
        }
}

/* Eq. 3.6 along one interior row: the 12 neighbours are fixed index deltas,
 * so the loop vectorises; the sum runs in neighbour order m = 0..11 like
 * ca_diffuse_site_table, which keeps fast and reference bit-identical. */
__attribute__((target_clones("avx2", "default")))
static void row_interior(const float *restrict src, float *restrict dst, size_t base,
                         int lo, int hi, const long d[BCT_HCP_NB], float lam)
{
    const float *restrict p = src + base;
    const float *restrict q0 = p + d[0], *restrict q1 = p + d[1], *restrict q2 = p + d[2];
    const float *restrict q3 = p + d[3], *restrict q4 = p + d[4], *restrict q5 = p + d[5];
    const float *restrict q6 = p + d[6], *restrict q7 = p + d[7], *restrict q8 = p + d[8];
    const float *restrict q9 = p + d[9], *restrict q10 = p + d[10], *restrict q11 = p + d[11];
    float *restrict o = dst + base;
    for (int i = lo; i <= hi; i++) {
        float s = q0[i] + q1[i] + q2[i] + q3[i] + q4[i] + q5[i] + q6[i] + q7[i] + q8[i] + q9[i] +
                  q10[i] + q11[i];
        o[i] = p[i] + lam * (s * inv12 - p[i]);
    }
}

/* Eq. 3.6 along a row on a face of the box: the same sum, in the same order,
 * over the neighbours that exist (the boundary rule, as in the reference).
 * Which neighbour rows exist is fixed along the row; only the row's two end
 * sites also lose in-row neighbours. */
static void row_boundary(const bct_hcp *h, const float *src, float *dst, int j, int k,
                         int lo, int hi, float lam)
{
    int c = bct_hcp_class(j, k), nv = 0, di[BCT_HCP_NB];
    long rd[BCT_HCP_NB];
    for (int m = 0; m < BCT_HCP_NB; m++) {
        int b = j + h->off[c][m][1], d = k + h->off[c][m][2];
        if (b < 0 || d < 0 || b >= h->ny || d >= h->nz)
            continue;
        di[nv] = h->off[c][m][0];
        rd[nv++] = (long)h->nx * (h->off[c][m][1] + (long)h->ny * h->off[c][m][2]) + h->off[c][m][0];
    }
    size_t base = ((size_t)j + (size_t)h->ny * k) * (size_t)h->nx;
    for (int i = lo; i <= hi; i++) {
        float s = 0.0f, p = src[base + i];
        int n = 0;
        if (i > 0 && i < h->nx - 1) {
            const float *q = src + base + i;
            for (int v = 0; v < nv; v++)
                s += q[rd[v]];
            n = nv;
        } else
            for (int v = 0; v < nv; v++) {
                int a = i + di[v];
                if (a < 0 || a >= h->nx)
                    continue;
                s += src[(size_t)((long)(base + i) + rd[v])];
                n++;
            }
        dst[base + i] = p + lam * (mean_of(s, n) - p);
    }
}

/* The i-range of row (j, k) inside the clip's box; 0 if none. */
static int clip_row(const ca_clip *cl, int *lo, int *hi)
{
    if (cl->box[0] > *lo) *lo = cl->box[0];
    if (cl->box[1] < *hi) *hi = cl->box[1];
    return *lo <= *hi;
}

size_t ca_diffuse_spans(const ca_spans *s, const ca_clip *clip, const bct_hcp *h, const float *src,
                        float *dst, float lam)
{
    size_t n = 0;
    int j0 = s->j0, j1 = s->j1, k0 = s->k0, k1 = s->k1;
    if (clip) {
        if (clip->box[2] > j0) j0 = clip->box[2];
        if (clip->box[3] < j1) j1 = clip->box[3];
        if (clip->box[4] > k0) k0 = clip->box[4];
        if (clip->box[5] < k1) k1 = clip->box[5];
    }
    for (int k = k0; k <= k1; k++)
        for (int j = j0; j <= j1; j++) {
            size_t r = (size_t)j + (size_t)h->ny * k, base = r * (size_t)h->nx;
            int lo = s->lo[r], hi = s->hi[r];
            if (lo > hi || (clip && !clip_row(clip, &lo, &hi)))
                continue;
            n += (size_t)(hi - lo + 1);
            if (!(j > 0 && k > 0 && j < h->ny - 1 && k < h->nz - 1)) {
                row_boundary(h, src, dst, j, k, lo, hi, lam);
                continue;
            }
            int a = lo, b = hi;
            if (a == 0)
                row_boundary(h, src, dst, j, k, 0, 0, lam), a = 1;
            if (b == h->nx - 1 && b >= a)
                row_boundary(h, src, dst, j, k, b, b, lam), b--;
            if (a <= b)
                row_interior(src, dst, base, a, b, h->delta[bct_hcp_class(j, k)], lam);
        }
    return n;
}
