/* msgconv.h - between the plugin ABI's structs and the LCM message structs.
 * The *_view functions point into the message (no copy of its arrays): the
 * result lives as long as the message. The *_to_msg functions point into
 * the plugin's arrays likewise; strings are borrowed. */
#ifndef BCT_MSGCONV_H
#define BCT_MSGCONV_H

#include "bus.h"

/* A grid seen through its message: the grid and the storage for the
 * outcome struct it points to when the message carries one (its values are
 * copied in, the skin array stays in the message). Owned by whoever holds the view; valid as long as
 * the message, and it must not be copied by value (grid.outcome points
 * into it). */
typedef struct bct_grid_msg_view {
    bct_grid grid;
    bct_outcome outcome;        /* grid.outcome == &outcome, or NULL for none */
} bct_grid_msg_view;

void bct_grid_view(const bct_grid3d_t *m, bct_grid_msg_view *v);
void bct_grid_to_msg(const bct_grid *g, int32_t step, bct_grid3d_t *m);
void bct_cavity_view(const bct_cavity_t *m, bct_cavity *c);
void bct_cavity_to_msg(const bct_cavity *c, int32_t step, bct_cavity_t *m);
/* Checks a received message for consistency; -1 with the reason. */
int bct_grid_msg_check(const bct_grid3d_t *m, const bct_domain *d, bct_error *err);
int bct_cavity_msg_check(const bct_cavity_t *m, const bct_domain *d, bct_error *err);
/* The check of a received data message (a grid or a cavity) by its type;
 * a consumer that drops it should bct_bus_count_rejected. */
int bct_data_msg_check(const bct_bus_msg *m, const bct_domain *d, bct_error *err);

#endif
