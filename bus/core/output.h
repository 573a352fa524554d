/* output.h - an owned copy of one plugin output (a grid or a cavity, and
 * the step that made it). A plugin's arrays change at its next step, so
 * whoever keeps an output past that step keeps a copy: the in-process
 * runner (the last two outputs of each role) and checkpoints. */
#ifndef BCT_OUTPUT_H
#define BCT_OUTPUT_H

#include "bct_plugin.h"

typedef struct bct_output_copy {
    int32_t step;               /* -1 = empty */
    int is_cavity;
    bct_grid grid;              /* values, and the strings below, owned; grid.outcome
                                 * is &outcome (or NULL), so never copy k by value */
    bct_outcome outcome;        /* owned with its skin array when grid.outcome */
    bct_cavity cavity;          /* i, j, k owned */
    char quantity[64], unit[32], unit_raw[32];
} bct_output_copy;

/* An empty copy (step -1, no arrays). */
void bct_output_copy_init(bct_output_copy *k);

/* Replaces k with a deep copy of the grid (with its outcome and skin) or the
 * cavity of out. Returns 0,
 * or -1 when memory runs out (k is then empty). */
int bct_output_copy_set(bct_output_copy *k, int32_t step, int is_cavity, const bct_outputs *out);

/* Gives k (a grid copy) an owned copy of o, skin included; NULL o = none.
 * Returns 0, or -1 when memory runs out (k then has no outcome). */
int bct_output_copy_outcome(bct_output_copy *k, const bct_outcome *o);

/* Frees k's arrays (the outcome's skin too) and leaves it empty. */
void bct_output_copy_clear(bct_output_copy *k);

#endif
