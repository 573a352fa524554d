/* tgf_harness.h - in-process driving of the tgf-implicit plugin for the
 * verification tests and the bench: domains, parameter sets, cavities,
 * checkpoint blobs in memory, lattice sums. No bus, no network. */
#ifndef TGF_HARNESS_H
#define TGF_HARNESS_H

#include "bct_plugin.h"
#include "hcp.h"

#include <stddef.h>

const bct_plugin *bct_plugin_entry(void);

/* A cubic-ish box of half-width half_mm around the origin-centred wound:
 * lattice dims from the spacings of eq. 3.1, wound centre at the site
 * nearest the box centre. */
void harness_domain(bct_domain *d, double r, double half_mm, double wound_r_mm);

/* Creates the plugin with "key=value" pairs (NULL-terminated); returns the
 * state or NULL with err filled. Caller frees with plugin->destroy. */
void *harness_create(const bct_domain *d, const char *const *kv, bct_error *err);

/* One step with dt and an optional cavity; returns the step's rc. */
int harness_step(void *self, int step, double dt, const bct_cavity *cav,
                 bct_outputs *out, bct_error *err);

/* The cavity of a sphere of radius_mm around the domain's wound centre;
 * arrays malloc'd inside c, free with harness_cavity_free. */
void harness_cavity_sphere(bct_cavity *c, const bct_domain *d, double radius_mm);
void harness_cavity_free(bct_cavity *c);

/* Sets the plugin's field to values[n] (sites of the cavity are zeroed by
 * the plugin) through load(), as a restart would. Returns load's rc. */
int harness_set_field(void *self, const bct_domain *d, const double *values);

/* Copies the plugin's double-precision field (all sites) into values[n]
 * through save(). Returns 0 or -1. */
int harness_get_field(void *self, double *values, size_t n);

/* Serialises save() into a flat in-memory store, and back through load(). */
typedef struct harness_store {
    char names[8][32];
    void *data[8];
    size_t size[8];
    int n;
} harness_store;
int harness_save(void *self, harness_store *st);
int harness_load(void *self, harness_store *st);
void harness_store_free(harness_store *st);

/* Sum of c over the lattice (a float grid), in double. */
double harness_sum(const bct_grid *g);

void harness_hcp(bct_hcp *h, const bct_domain *d);

#endif
