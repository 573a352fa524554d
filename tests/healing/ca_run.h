/* ca_run.h - test helpers: a thesis-default domain, a CA instance made from
 * "key=value" parameters, and a run to closure that records the summary
 * (volume fraction, centroid, diameters) of every step. */
#ifndef CA_RUN_H
#define CA_RUN_H

#include "ca.h"
#include "cavity.h"

#define CA_RUN_MAX 1000

typedef struct ca_trace {
    int    steps;                      /* steps run (closure or cap) */
    int    closed_at;                  /* first step with an empty cavity, -1 */
    double frac[CA_RUN_MAX + 1];       /* volume / initial volume, per step */
    double centroid[CA_RUN_MAX + 1][3];
    double diam[CA_RUN_MAX + 1][3];
    double seconds;
} ca_trace;

/* Box n^3, r = 0.5 mm, wound of radius_mm at the centre of the box extent. */
bct_domain ca_run_domain(int n, double radius_mm, uint64_t seed);

/* ca_create with kv parameters; aborts the test with a message on error.
 * Caller owns the result (ca_destroy). */
ca *ca_run_make(const bct_domain *d, const char *const *kv, size_t nkv);

/* Runs c up to max_steps (<= CA_RUN_MAX) or closure, with the strain grid
 * (NULL = no stress), filling t. */
void ca_run_trace(ca *c, const bct_grid *strain, int max_steps, ca_trace *t);

/* Half-space pattern of chapter 4.1 as a lattice grid: 1 for z < Dz/2.
 * values is malloc'd (free g->values). */
void ca_run_halfspace(const bct_hcp *h, bct_grid *g);

/* An in-memory checkpoint: the blobs a plugin's save puts, for its load
 * to get back (ca_run_put / ca_run_get as the writer's / reader's
 * functions, ctx = the store). ca_run_store_free frees the blobs. */
typedef struct ca_run_blob {
    char name[32];
    void *data;
    size_t size;
} ca_run_blob;
typedef struct ca_run_store {
    ca_run_blob b[16];
    int n;
} ca_run_store;
int ca_run_put(void *ctx, const char *name, const void *data, size_t size);
int ca_run_get(void *ctx, const char *name, void *data, size_t size);
void ca_run_store_free(ca_run_store *s);

/* The operations table of the plugin module at path; exits on failure. */
const bct_plugin *ca_run_load_plugin(const char *path);

/* 1 when two cavity messages have the same sites, cells, volume, diameters. */
int ca_run_same_cavity(const bct_cavity *a, const bct_cavity *b);

/* Test assertions that print where they failed and count failures. */
#include "check.h"

/* 1 when the env var BCT_SANITIZE=1 is set (tests then use smaller sizes). */
int ca_run_sanitized(void);

#endif
