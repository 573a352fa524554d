/* ca_reference.c - the four CA stages done the straightforward way: every
 * loop runs over the whole box, neighbours come from a full table, the
 * selections sort every candidate. Slow (the "vectorised array" version the
 * fast stages are measured against), kept to check that the fast stages are
 * the same mathematics: with the same seed both draw the same numbers in the
 * same order and normally give identical cavities. impl = reference. */
#include "ca.h"

#include <stdlib.h>
#include <string.h>

int ca_ref_init(ca *c, bct_error *err)
{
    const bct_hcp *h = &c->h;
    c->nb = malloc(h->n * sizeof *c->nb);
    if (!c->nb)
        return bct_error_set(err, "ca-hcp: out of memory for the reference neighbour table");
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                size_t s = bct_hcp_index(h, i, j, k);
                int c0 = bct_hcp_class(j, k);
                for (int m = 0; m < BCT_HCP_NB; m++) {
                    int a = i + h->off[c0][m][0], b = j + h->off[c0][m][1], d = k + h->off[c0][m][2];
                    int in = a >= 0 && b >= 0 && d >= 0 && a < h->nx && b < h->ny && d < h->nz;
                    c->nb[s][m] = in ? (long)bct_hcp_index(h, a, b, d) : -1;
                }
            }
    return 0;
}

static int has_empty_neighbour(const ca *c, size_t s)
{
    for (int m = 0; m < BCT_HCP_NB; m++)
        if (c->nb[s][m] >= 0 && !c->u[c->nb[s][m]])
            return 1;
    return 0;
}

size_t ca_ref_edge_mitosis(ca *c)
{
    size_t n = 0;
    for (size_t s = 0; s < c->h.n; s++)
        if (c->u[s] && has_empty_neighbour(c, s))
            c->list[n++] = s;
    return ca_divide_edge(c, c->list, n);
}

/* N full-box iterations of eq. 3.6 starting from buf[0]; returns the result. */
static float *ref_diffuse(ca *c, int N)
{
    float lam = (float)c->par.lambda;
    int a = 0;
    for (int n = 0; n < N; n++, a ^= 1) {
        for (size_t s = 0; s < c->h.n; s++)
            c->buf[a ^ 1][s] = ca_diffuse_site_table(c->nb[s], c->buf[a], s, lam);
        c->site_updates += c->h.n;
    }
    return c->buf[a];
}

static int cmp_desc(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? 1 : x > y ? -1 : 0;
}

void ca_ref_cell_mobility(ca *c)
{
    if (c->par.mobility_steps == 0 || c->n_cav == 0)
        return;
    for (size_t s = 0; s < c->h.n; s++)
        c->buf[0][s] = (float)c->u[s];
    float *p = ref_diffuse(c, c->par.mobility_steps);
    uint32_t salt = ca_salt(c, 1);
    size_t K = 0;
    for (size_t w = 0; w < c->n_wound; w++) {
        size_t s = c->wound_sites[w];
        c->keys[w] = ca_key(p[s], s, salt);
        K += c->u[s];
    }
    /* alg. 3.2 exactly: the K largest p in the wound become the cells */
    qsort(c->keys, c->n_wound, sizeof *c->keys, cmp_desc);
    uint64_t kth = K ? c->keys[K - 1] : UINT64_MAX;
    for (size_t w = 0; w < c->n_wound; w++) {
        size_t s = c->wound_sites[w];
        c->u[s] = K && ca_key(p[s], s, salt) >= kth;
    }
}

size_t ca_ref_active_layer_mitosis(ca *c)
{
    if (c->par.active_layer == CA_LAYER_TGF)
        return ca_tgf_layer_mitosis(c);
    if (c->n_cav == 0 || c->par.layer_sites == 0)
        return 0;
    /* dist: 0 on empty sites, d for cells d lattice steps from the cavity */
    unsigned char *dist = c->mark;
    const unsigned char far = 255;
    for (size_t s = 0; s < c->h.n; s++)
        dist[s] = c->u[s] ? far : 0;
    for (int d = 1; d <= c->par.layer_sites; d++)
        for (size_t s = 0; s < c->h.n; s++) {
            if (dist[s] != far)
                continue;
            for (int m = 0; m < BCT_HCP_NB; m++)
                if (c->nb[s][m] >= 0 && dist[c->nb[s][m]] == d - 1) {
                    dist[s] = (unsigned char)d;
                    break;
                }
        }
    size_t n = 0;
    for (size_t s = 0; s < c->h.n; s++)
        if (c->u[s] && dist[s] != far)
            c->list[n++] = s;
    memset(c->mark, 0, c->h.n);
    return ca_divide_layer(c, c->list, n);
}

size_t ca_ref_cell_redistribution(ca *c, const size_t *div, size_t n_div)
{
    if (n_div == 0 || c->n_cav == 0)
        return 0;
    size_t K = n_div < c->n_cav ? n_div : c->n_cav;
    const float *p = NULL;
    if (c->par.redistribution_steps > 0) {
        memset(c->buf[0], 0, c->h.n * sizeof(float));
        for (size_t x = 0; x < n_div; x++)
            c->buf[0][div[x]] = 1.0f;
        p = ref_diffuse(c, c->par.redistribution_steps);
    }
    return ca_fill_cavity(c, p, NULL, K);
}
