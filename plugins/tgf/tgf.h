/* tgf.h - what the tgf-implicit plugin offers beyond the operations table:
 * its solver timings, for the bench and the tests (in-process only; the
 * host never calls this). */
#ifndef TGF_H
#define TGF_H

#include "tgf_solver.h"

/* Cumulative timings of the plugin state self (from its create()); the
 * pointer stays owned by the plugin, valid until destroy. */
const tgf_times *tgf_plugin_times(void *self);

#endif
