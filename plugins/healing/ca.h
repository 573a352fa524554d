/* ca.h - the healing cellular automaton of thesis section 3.2 on the HCP
 * lattice: its state, its parameters, and the four stages of one CA step.
 * Each stage exists twice with the same mathematics: a fast version that
 * works only on the cavity and the band diffusion can reach (ca_stages.c),
 * and a straightforward full-box reference (ca_reference.c) that the tests
 * compare against. Both consume the random stream in the same order, so with
 * the same seed they normally produce identical cavities. */
#ifndef BCT_CA_H
#define BCT_CA_H

#include <stddef.h>
#include <stdint.h>

#include <gsl/gsl_rng.h>

#include "bct_plugin.h"
#include "ca_kinetics.h"
#include "hcp.h"
#include "mechanisms.h"

enum { CA_LAYER_GEOMETRIC = 0, CA_LAYER_TGF = 1 };
enum { CA_IMPL_FAST = 0, CA_IMPL_REFERENCE = 1 };
enum { CA_KINETICS_LATTICE = 0, CA_KINETICS_PHYSICAL = 1 };

typedef struct ca_params {
    double p_edge;              /* alg. 3.1 */
    double lambda;              /* eq. 3.6 */
    int    mobility_steps;      /* N_d of the mobility stage */
    double alpha0, alpha1;      /* eq. 3.8 */
    int    active_layer;        /* CA_LAYER_* : what F(c) of eq. 3.8 is */
    double active_layer_mm;     /* geometric layer width */
    int    layer_sites;         /* the width in lattice steps (derived) */
    double c_min;               /* tgf layer: F = 1 where c >= c_min */
    int    redistribution_steps;/* N_d of alg. 3.3 (thesis: Dx/2) */
    int    redistribution_band; /* 0 = exact; else diffusion band cap, sites */
    double noise;               /* alg. 3.3 noise amplitude (1e-3) */
    int    impl;                /* CA_IMPL_* */
    int    kinetics;            /* CA_KINETICS_*: which keys gave the rates */
    ca_kinetics kin;            /* physical: the rates given (ca_kinetics.h) */
    uint64_t seed;
} ca_params;

/* Row spans: for row r = j + ny*k, sites lo[r]..hi[r] (empty if lo > hi).
 * A superset of a site set, cheap to dilate (fast stages only). */
typedef struct ca_spans {
    int *lo, *hi;
    int *tlo, *thi;             /* scratch of ca_spans_dilate */
    int j0, j1, k0, k1;         /* bounding rows; j0 > j1 when empty */
} ca_spans;

typedef struct ca {
    bct_hcp   h;
    ca_params par;
    ca_mech   mech;             /* candidate mechanisms, off by default */
    unsigned char *u;           /* u_i: 1 cell, 0 no cell */
    unsigned char *wound;       /* 1 in Omega_wound (the initial sphere) */
    size_t   *wound_sites;      /* increasing index order */
    size_t    n_wound;
    size_t   *cav;              /* empty sites, increasing index order */
    size_t    n_cav;
    gsl_rng  *rng;
    int64_t   step;             /* CA steps done */
    double    metric;
    /* strain / TGF of the current step (NULL = absent) */
    const bct_grid *strain, *tgf;
    float     strain_max;
    /* scratch, h.n each unless noted */
    float    *buf[2];
    unsigned char *mark;
    size_t   *list, *list2, *list3; /* h.n each */
    uint64_t *keys, *keys2;     /* h.n each */
    long    (*nb)[BCT_HCP_NB];  /* reference only: neighbour table, -1 = none */
    ca_spans  sp[3];
    int32_t  *oi, *oj, *ok;     /* output cavity, n_wound each */
    /* statistics of the last step (tests, bench) */
    size_t    last_edge_divisions, last_layer_divisions, last_filled;
    double    stage_seconds[4];
    uint64_t  site_updates;     /* diffusion site updates, cumulative */
} ca;

/* ---- lifecycle (ca_plugin.c) ---- */
/* Reads the parameters from p and builds the initial wound; *out is owned by
 * the caller (ca_destroy). */
int  ca_create(const bct_domain *dom, bct_params *p, ca **out, bct_error *err);
void ca_destroy(ca *c);
/* One CA step (the four stages) with the given strain/TGF grids (NULL ok). */
int  ca_step(ca *c, const bct_grid *strain, const bct_grid *tgf, bct_error *err);
/* Recomputes c->cav from u. */
void ca_update_cavity(ca *c);

/* ---- the four stages, fast (ca_stages.c) ---- */
/* Alg. 3.1; returns the number of divisions. */
size_t ca_edge_mitosis(ca *c);
/* Eq. 3.6 + alg. 3.2; preserves the number of cells exactly. */
void   ca_cell_mobility(ca *c);
/* Eq. 3.8: dividing cells into c->list2; returns their number. */
size_t ca_active_layer_mitosis(ca *c);
/* Alg. 3.3: fills min(n_div, cavity) cavity sites; returns how many. */
size_t ca_cell_redistribution(ca *c, const size_t *div, size_t n_div);

/* Pieces both implementations share (ca_stages.c): alg. 3.1 on a given
 * edge list; eq. 3.8 draws on a given layer list (dividing cells to
 * c->list2) and the TGF-driven layer; alg. 3.3's noise + exact fill. */
size_t ca_divide_edge(ca *c, const size_t *edge, size_t n_edge);
size_t ca_divide_layer(ca *c, const size_t *layer, size_t n_layer);
size_t ca_tgf_layer_mitosis(ca *c);
size_t ca_fill_cavity(ca *c, const float *p, const ca_spans *reg, size_t K);

/* ---- the same, straightforward full box (ca_reference.c) ---- */
int    ca_ref_init(ca *c, bct_error *err);
size_t ca_ref_edge_mitosis(ca *c);
void   ca_ref_cell_mobility(ca *c);
size_t ca_ref_active_layer_mitosis(ca *c);
size_t ca_ref_cell_redistribution(ca *c, const size_t *div, size_t n_div);

/* ---- shared pieces (ca_band.c) ---- */
/* p_i + lambda*(mean of the existing neighbours - p_i) for one site from a
 * neighbour-table row (-1 = none): eq. 3.6 with the boundary rule, summed in
 * the same order as the fast rows, so both give the same floats. */
float ca_diffuse_site_table(const long nb[BCT_HCP_NB], const float *src, size_t s, float lam);
/* Key ordering sites by value, ties broken by a seeded bijective hash of the
 * site index (deterministic, no direction preferred). */
uint64_t ca_key(float v, size_t site, uint32_t salt);
uint32_t ca_salt(const ca *c, int stage);
/* Rearranges keys[0..n-1] and returns the k-th largest (1 <= k <= n). */
uint64_t ca_kth_largest(uint64_t *keys, size_t n, size_t k);
/* Event draws in a fixed order: uniform in [0,1). */
static inline double ca_uniform(ca *c) { return gsl_rng_uniform(c->rng); }

/* spans */
int  ca_spans_alloc(ca_spans *s, const bct_hcp *h);
void ca_spans_free(ca_spans *s);
void ca_spans_from_list(ca_spans *s, const bct_hcp *h, const size_t *sites, size_t n);
/* Chebyshev dilation by one index step in i, j, k: a superset of the HCP
 * neighbour dilation (every offset has |di|,|dj|,|dk| <= 1). dst != src. */
void ca_spans_dilate(ca_spans *dst, const ca_spans *src, const bct_hcp *h);
/* Where an iteration may be confined: an index box {i0, i1, j0, j1, k0, k1}.
 * (A Euclidean ball around the cavity was tried as well: 17% fewer updates
 * but slower, the per-row square roots cost more than they saved.) */
typedef struct ca_clip {
    int box[6];
} ca_clip;

/* One diffusion iteration (eq. 3.6) on the sites of s (intersected with
 * clip unless NULL): dst = D(src). Interior rows use index deltas; boundary sites
 * the same sum over the neighbours that exist. Returns the sites updated. */
size_t ca_diffuse_spans(const ca_spans *s, const ca_clip *clip, const bct_hcp *h, const float *src,
                        float *dst, float lam);

#endif
