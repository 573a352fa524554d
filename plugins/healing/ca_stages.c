/* ca_stages.c - the four stages of one CA step (thesis section 3.2), fast:
 * each stage touches only the cavity, its edge and the band that diffusion
 * can reach from its sources in N_d steps (sites farther away provably keep
 * their value), so the cost follows the cavity, not the box. The reference
 * versions in ca_reference.c do the same mathematics over the whole box. */
#include "ca.h"

#include <limits.h>
#include <string.h>

#include "sample.h"

/* Neighbours of site s in the generic order of bct_hcp_neighbors. */
static int neighbors_of(const bct_hcp *h, size_t s, size_t nb[BCT_HCP_NB])
{
    int i, j, k;
    bct_hcp_ijk(h, s, &i, &j, &k);
    if (bct_hcp_interior(h, i, j, k)) {
        const long *d = h->delta[bct_hcp_class(j, k)];
        for (int m = 0; m < BCT_HCP_NB; m++)
            nb[m] = (size_t)((long)s + d[m]);
        return BCT_HCP_NB;
    }
    return bct_hcp_neighbors(h, i, j, k, nb);
}

/* Appends the marked sites of the spans to out in increasing index order and
 * clears their marks; returns how many. */
static size_t collect_marked(const ca_spans *sp, const bct_hcp *h, unsigned char *mark, size_t *out)
{
    size_t n = 0;
    for (int k = sp->k0; k <= sp->k1; k++)
        for (int j = sp->j0; j <= sp->j1; j++) {
            size_t r = (size_t)j + (size_t)h->ny * k, base = r * (size_t)h->nx;
            for (int i = sp->lo[r]; i <= sp->hi[r]; i++)
                if (mark[base + i]) {
                    mark[base + i] = 0;
                    out[n++] = base + i;
                }
        }
    return n;
}

/* The daughter of a dividing edge cell goes to a random empty neighbour
 * (all empty sites lie in Omega_wound); no empty neighbour, no division. */
static int place_daughter(ca *c, size_t s)
{
    size_t nb[BCT_HCP_NB], free_nb[BCT_HCP_NB];
    int n = neighbors_of(&c->h, s, nb), f = 0;
    for (int m = 0; m < n; m++)
        if (!c->u[nb[m]])
            free_nb[f++] = nb[m];
    if (f == 0)
        return 0;
    c->u[free_nb[f == 1 ? 0 : gsl_rng_uniform_int(c->rng, (unsigned long)f)]] = 1;
    return 1;
}

/* Alg. 3.1 on the edge Gamma (cells with an empty neighbour), taken as it is
 * when the stage starts, in index order: shared with the reference. */
size_t ca_divide_edge(ca *c, const size_t *edge, size_t n_edge)
{
    size_t born = 0;
    for (size_t e = 0; e < n_edge; e++)
        if (ca_uniform(c) < c->par.p_edge)
            born += (size_t)place_daughter(c, edge[e]);
    return born;
}

/* Alg. 3.1: Gamma = the cells next to the cavity, found from the cavity's
 * neighbours and collected in index order from the cavity's spans. */
size_t ca_edge_mitosis(ca *c)
{
    if (c->n_cav == 0)
        return 0;
    for (size_t x = 0; x < c->n_cav; x++) {
        size_t nb[BCT_HCP_NB];
        int n = neighbors_of(&c->h, c->cav[x], nb);
        for (int m = 0; m < n; m++)
            if (c->u[nb[m]])
                c->mark[nb[m]] = 1;
    }
    ca_spans_from_list(&c->sp[0], &c->h, c->cav, c->n_cav);
    ca_spans_dilate(&c->sp[1], &c->sp[0], &c->h);
    size_t n_edge = collect_marked(&c->sp[1], &c->h, c->mark, c->list);
    return ca_divide_edge(c, c->list, n_edge);
}

/* Sets both buffers over the part of the row spans `next` that `cur` lacks
 * (cur NULL: all of next) to the initial field: u, or 0 when u is NULL.
 * Rows outside a spans' bounding box are empty, so reading them is safe. */
static void init_segment(ca *c, size_t base, int lo, int hi, const unsigned char *u)
{
    for (int i = lo; i <= hi; i++)
        c->buf[0][base + i] = c->buf[1][base + i] = u ? (float)u[base + i] : 0.0f;
}

static void init_new(ca *c, const ca_spans *next, const ca_spans *cur, const unsigned char *u)
{
    const bct_hcp *h = &c->h;
    for (int k = next->k0; k <= next->k1; k++)
        for (int j = next->j0; j <= next->j1; j++) {
            size_t r = (size_t)j + (size_t)h->ny * k, base = r * (size_t)h->nx;
            int lo = next->lo[r], hi = next->hi[r];
            if (!cur || cur->lo[r] > cur->hi[r]) {
                init_segment(c, base, lo, hi, u);
                continue;
            }
            /* cur's row lies inside next's row (dilation only grows it) */
            init_segment(c, base, lo, cur->lo[r] - 1, u);
            init_segment(c, base, cur->hi[r] + 1, hi, u);
        }
}

/* N iterations of eq. 3.6 from the initial field: u, or (u NULL) the
 * indicator of src[0..n_src-1]. The caller puts C_1 in c->sp[0]: a superset
 * of the sites that can change in the first iteration. Iteration n updates
 * C_n = C_1 dilated n-1 times (growth stops after `cap` iterations when cap
 * > 0: the truncated band), a superset of every site whose value can have
 * changed; the ring around C_n that it reads still holds the initial field,
 * so the result equals the full-box computation. With back (the index box
 * of the target sites), iteration n is also confined to that box grown by
 * N-n index steps: sites farther than N-n lattice steps from every target
 * cannot influence the targets' final values (the backward cone), so the
 * result stays exact on the targets. Returns the buffer with the result; *region =
 * the spans last updated (values outside it = initial). */
static float *diffuse_band(ca *c, int N, int cap, const unsigned char *u, const size_t *src,
                           size_t n_src, const ca_clip *back, const ca_spans **region)
{
    int comp = 0, ring = 1, spare = 2, a = 0;
    float lam = (float)c->par.lambda;
    ca_spans_dilate(&c->sp[ring], &c->sp[comp], &c->h);
    init_new(c, &c->sp[ring], NULL, u);
    if (!u)
        for (size_t x = 0; x < n_src; x++)
            c->buf[0][src[x]] = 1.0f;
    for (int n = 1; n <= N; n++) {
        ca_clip cl;
        if (back) { /* the targets' cone, N - n steps of 2r still to go */
            cl = *back;
            for (int q = 0; q < 6; q++)
                cl.box[q] += q % 2 ? N - n : n - N;
        }
        c->site_updates += ca_diffuse_spans(&c->sp[comp], back ? &cl : NULL, &c->h, c->buf[a], c->buf[a ^ 1], lam);
        a ^= 1;
        if (n == N || (cap > 0 && n >= cap))
            continue;
        int t = comp;                       /* grow: C_{n+1} = ring */
        comp = ring, ring = spare, spare = t;
        ca_spans_dilate(&c->sp[ring], &c->sp[comp], &c->h);
        init_new(c, &c->sp[ring], &c->sp[comp], u);
    }
    *region = &c->sp[comp];
    return c->buf[a];
}

/* The cone base of sites (n > 0): their index bounding box. */
static void cone_base(const bct_hcp *h, const size_t *sites, size_t n, ca_clip *cl)
{
    int *box = cl->box;
    box[0] = box[2] = box[4] = INT_MAX;
    box[1] = box[3] = box[5] = -1;
    for (size_t x = 0; x < n; x++) {
        int v[3];
        bct_hcp_ijk(h, sites[x], &v[0], &v[1], &v[2]);
        for (int a = 0; a < 3; a++) {
            if (v[a] < box[2 * a]) box[2 * a] = v[a];
            if (v[a] > box[2 * a + 1]) box[2 * a + 1] = v[a];
        }
    }
}

/* Eq. 3.6 N_d times on u, then alg. 3.2 done exactly: the wound keeps its
 * number of cells K, placed at the K wound sites with the largest p (ties by
 * the seeded site hash). Sites outside the band keep p = u exactly, and the
 * cells among them are always among the K largest, so only the band's wound
 * sites take part. Cells outside the wound are never moved. */
void ca_cell_mobility(ca *c)
{
    int N = c->par.mobility_steps;
    if (N == 0 || c->n_cav == 0)
        return;
    const bct_hcp *h = &c->h;
    const ca_spans *reg;
    ca_spans_from_list(&c->sp[2], h, c->cav, c->n_cav);
    ca_spans_dilate(&c->sp[0], &c->sp[2], h);   /* C_1 covers every site with a differing neighbour */
    float *p = diffuse_band(c, N, 0, c->u, NULL, 0, NULL, &reg);
    uint32_t salt = ca_salt(c, 1);
    size_t n = 0, K = 0;
    for (int k = reg->k0; k <= reg->k1; k++)
        for (int j = reg->j0; j <= reg->j1; j++) {
            size_t r = (size_t)j + (size_t)h->ny * k, base = r * (size_t)h->nx;
            for (int i = reg->lo[r]; i <= reg->hi[r]; i++)
                if (c->wound[base + i]) {
                    c->keys[n++] = ca_key(p[base + i], base + i, salt);
                    K += c->u[base + i];
                }
        }
    uint64_t kth = K ? ca_kth_largest(c->keys, n, K) : UINT64_MAX;
    for (int k = reg->k0; k <= reg->k1; k++)
        for (int j = reg->j0; j <= reg->j1; j++) {
            size_t r = (size_t)j + (size_t)h->ny * k, base = r * (size_t)h->nx;
            for (int i = reg->lo[r]; i <= reg->hi[r]; i++)
                if (c->wound[base + i])
                    c->u[base + i] = K && ca_key(p[base + i], base + i, salt) >= kth;
        }
}

/* Eq. 3.8 for one cell of the active layer, drawn in index order. */
static int divides_inside(ca *c, size_t s)
{
    double E = 0;
    if (c->strain && c->strain_max > 0) {
        int i, j, k;
        bct_hcp_ijk(&c->h, s, &i, &j, &k);
        E = bct_sample_site(c->strain, &c->h, i, j, k) / c->strain_max;
    }
    return ca_uniform(c) < c->par.alpha0 + c->par.alpha1 * E;
}

/* Active layer given by the TGF field: F(c) = 1 at cells where the sampled
 * concentration is >= c_min (whole box, index order; shared by both impls). */
size_t ca_tgf_layer_mitosis(ca *c)
{
    size_t n = 0;
    const bct_hcp *h = &c->h;
    if (!c->tgf)
        return 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                size_t s = bct_hcp_index(h, i, j, k);
                if (c->u[s] && bct_sample_site(c->tgf, h, i, j, k) >= c->par.c_min && divides_inside(c, s))
                    c->list2[n++] = s;
            }
    return n;
}

/* The cells of the active layer, in index order, each dividing with
 * probability F*(alpha0 + alpha1*E/Emax) (eq. 3.8). Geometric layer: the
 * cells within layer_sites lattice steps of the cavity (breadth-first search
 * through cells from the empty sites). Dividing cells go to c->list2. */
size_t ca_divide_layer(ca *c, const size_t *layer, size_t n_layer)
{
    size_t n = 0;
    for (size_t x = 0; x < n_layer; x++)
        if (divides_inside(c, layer[x]))
            c->list2[n++] = layer[x];
    return n;
}

size_t ca_active_layer_mitosis(ca *c)
{
    if (c->par.active_layer == CA_LAYER_TGF)
        return ca_tgf_layer_mitosis(c);
    if (c->n_cav == 0 || c->par.layer_sites == 0)
        return 0;
    const bct_hcp *h = &c->h;
    size_t *front = c->list, n_front = 0, *next = c->list3, n_next;
    for (size_t x = 0; x < c->n_cav; x++)
        front[n_front++] = c->cav[x];
    for (int d = 1; d <= c->par.layer_sites; d++) {
        n_next = 0;
        for (size_t x = 0; x < n_front; x++) {
            size_t nb[BCT_HCP_NB];
            int m = neighbors_of(h, front[x], nb);
            for (int q = 0; q < m; q++)
                if (c->u[nb[q]] && !c->mark[nb[q]]) {
                    c->mark[nb[q]] = 1;
                    next[n_next++] = nb[q];
                }
        }
        size_t *t = front;
        front = next, next = t, n_front = n_next;
    }
    /* marked cells in index order: scan the cavity hull grown layer_sites */
    ca_spans_from_list(&c->sp[0], h, c->cav, c->n_cav);
    int a = 0;
    for (int d = 0; d < c->par.layer_sites; d++, a ^= 1)
        ca_spans_dilate(&c->sp[a ^ 1], &c->sp[a], h);
    size_t n_layer = collect_marked(&c->sp[a], h, c->mark, c->list);
    return ca_divide_layer(c, c->list, n_layer);
}

/* Cavity sites get p + noise*n_i in index order (alg. 3.3), then the K sites
 * with the largest values are filled (exact K-largest, ties by the seeded
 * site hash). p is read where the band reg holds it (reg NULL: everywhere,
 * p NULL: nowhere), else it is 0. Shared with the reference. */
size_t ca_fill_cavity(ca *c, const float *p, const ca_spans *reg, size_t K)
{
    const bct_hcp *h = &c->h;
    uint32_t salt = ca_salt(c, 3);
    float noise = (float)c->par.noise;
    if (K == 0 || c->n_cav == 0)
        return 0;
    for (size_t x = 0; x < c->n_cav; x++) {
        size_t s = c->cav[x], r = s / (size_t)h->nx;
        int i = (int)(s % (size_t)h->nx);
        float v = 0.0f;
        if (p && (!reg || (i >= reg->lo[r] && i <= reg->hi[r])))
            v = p[s];
        v += noise * (float)ca_uniform(c);
        c->keys[x] = c->keys2[x] = ca_key(v, s, salt);
    }
    if (K >= c->n_cav) {
        for (size_t x = 0; x < c->n_cav; x++)
            c->u[c->cav[x]] = 1;
        return c->n_cav;
    }
    uint64_t kth = ca_kth_largest(c->keys, c->n_cav, K);
    for (size_t x = 0; x < c->n_cav; x++)
        if (c->keys2[x] >= kth)
            c->u[c->cav[x]] = 1;
    return K;
}

/* Alg. 3.3: the indicator of the dividing cells diffuses N_d = Dx/2 steps
 * (eq. 3.6), so new tissue appears in the cavity where the path from the
 * dividing cells is shortest; exactly min(K, cavity) sites are filled. The
 * band around the dividing cells grows one step per iteration (the support
 * of the diffused indicator), optionally capped (redistribution_band). */
size_t ca_cell_redistribution(ca *c, const size_t *div, size_t n_div)
{
    if (n_div == 0 || c->n_cav == 0)
        return 0;
    size_t K = n_div < c->n_cav ? n_div : c->n_cav;
    const float *p = NULL;
    const ca_spans *reg = NULL;
    if (c->par.redistribution_steps > 0) {
        ca_spans_from_list(&c->sp[2], &c->h, div, n_div);
        ca_spans_dilate(&c->sp[0], &c->sp[2], &c->h); /* support after one iteration */
        /* only the cavity's final values matter: confine to its backward cone */
        ca_clip back;
        cone_base(&c->h, c->cav, c->n_cav, &back);
        p = diffuse_band(c, c->par.redistribution_steps, c->par.redistribution_band, NULL, div,
                         n_div, &back, &reg);
    }
    return ca_fill_cavity(c, p, reg, K);
}
