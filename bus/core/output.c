/* output.c - owned copies of plugin outputs (see output.h). */
#include "output.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void bct_output_copy_init(bct_output_copy *k)
{
    memset(k, 0, sizeof *k);
    k->step = -1;
}

void bct_output_copy_clear(bct_output_copy *k)
{
    free(k->grid.values);
    free((float *)k->outcome.skin); /* owned here; const only for the ABI's readers */
    free(k->cavity.i);
    free(k->cavity.j);
    free(k->cavity.k);
    bct_output_copy_init(k);
}

/* malloc'ed copy of n bytes (never NULL for n = 0, so NULL means no memory). */
static void *dup_mem(const void *p, size_t n)
{
    void *q = malloc(n ? n : 1);
    if (q && n)
        memcpy(q, p, n);
    return q;
}

/* The strings go into k's own buffers: the plugin's may be static, but a
 * checkpoint reads them back from disk into k. */
static void copy_label(char *dst, size_t cap, const char *src)
{
    snprintf(dst, cap, "%s", src ? src : "");
}

int bct_output_copy_outcome(bct_output_copy *k, const bct_outcome *o)
{
    free((float *)k->outcome.skin);
    memset(&k->outcome, 0, sizeof k->outcome);
    k->grid.outcome = NULL;
    if (!o)
        return 0;
    size_t n = o->n_skin > 0 ? (size_t)o->n_skin * BCT_SKIN_STRIDE : 0;
    float *skin = dup_mem(o->skin, n * sizeof(float));
    if (!skin)
        return -1;
    k->outcome = *o;
    k->outcome.skin = skin;
    k->grid.outcome = &k->outcome;
    return 0;
}

int bct_output_copy_set(bct_output_copy *k, int32_t step, int is_cavity, const bct_outputs *out)
{
    bct_output_copy_clear(k);
    k->step = step;
    k->is_cavity = is_cavity;
    if (is_cavity) {
        size_t b = (size_t)out->cavity.n * sizeof(int32_t);
        k->cavity = out->cavity;
        k->cavity.i = dup_mem(out->cavity.i, b);
        k->cavity.j = dup_mem(out->cavity.j, b);
        k->cavity.k = dup_mem(out->cavity.k, b);
    } else {
        const bct_grid *g = &out->grid;
        k->grid = *g;
        k->grid.values = dup_mem(g->values, (size_t)g->nx * g->ny * g->nz * sizeof(float));
        copy_label(k->quantity, sizeof k->quantity, g->quantity);
        copy_label(k->unit, sizeof k->unit, g->unit);
        copy_label(k->unit_raw, sizeof k->unit_raw, g->unit_raw);
        k->grid.quantity = k->quantity, k->grid.unit = k->unit, k->grid.unit_raw = k->unit_raw;
        k->grid.outcome = NULL;
        if (bct_output_copy_outcome(k, g->outcome) < 0) {
            free(k->grid.values);
            k->grid.values = NULL; /* out of memory, reported below */
        }
    }
    if (is_cavity ? !k->cavity.i || !k->cavity.j || !k->cavity.k : !k->grid.values) {
        bct_output_copy_clear(k);
        return -1;
    }
    return 0;
}
