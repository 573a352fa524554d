/* digest.c - FNV-1a over payload arrays. */
#include "digest.h"

uint64_t bct_fnv1a(uint64_t h, const void *data, size_t n)
{
    const uint8_t *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

uint64_t bct_grid_digest(uint64_t h, const bct_grid *g)
{
    size_t n = (size_t)g->nx * g->ny * g->nz;
    return g->values ? bct_fnv1a(h, g->values, n * sizeof(float)) : h;
}

uint64_t bct_cavity_digest(uint64_t h, const bct_cavity *c)
{
    if (c->n <= 0)
        return bct_fnv1a(h, "closed", 6);
    h = bct_fnv1a(h, c->i, (size_t)c->n * sizeof(int32_t));
    h = bct_fnv1a(h, c->j, (size_t)c->n * sizeof(int32_t));
    return bct_fnv1a(h, c->k, (size_t)c->n * sizeof(int32_t));
}
