/* surface_fe.h - the model's pre-operative skin for the surface tools: the
 * mechanics plugin of a config, loaded and run in this process (no bus) for
 * its step 0 without a cavity, i.e. the intact breast under gravity. */
#ifndef BCT_SURFACE_FE_H
#define BCT_SURFACE_FE_H

#include "cloud.h"

/* What the FE runs of a tool cost, summed over calls. */
typedef struct surface_fe_cost {
    int    runs;                /* plugin runs (each one gravity solve, or the inverse
                                   iteration's solves and one for imaged_posture) */
    double seconds;             /* wall time of those runs */
} surface_fe_cost;

/* The pre-operative skin nodes (mm, mesh frame) of config (an INI with a
 * [mechanics] section) with the overrides
 * ("mechanics.key=value"); the cavity is switched off. cost (may be NULL)
 * is added to. Caller owns the cloud; NULL with a message. */
bct_cloud *surface_fe_skin(const char *config, const char *const *over, int nover, surface_fe_cost *cost,
                           bct_error *err);

/* The value of [mechanics] key in config after the overrides, or def when
 * absent (the plugin's own default). -1 with a message when config cannot
 * be read or the value is not a number. */
int surface_fe_param(const char *config, const char *const *over, int nover, const char *key, double def,
                     double *out, bct_error *err);

/* Monotonic clock, s. */
double surface_fe_now(void);

#endif
