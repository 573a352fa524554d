/* bct_plugin.h - the plugin ABI: what a model shared object exports and what
 * the host hands it. A plugin is pure computation: it never sees the bus, so
 * every model can be tested and benchmarked in-process. This header includes
 * no LCM and no GLib header on purpose.
 *
 * A plugin exports one symbol, bct_plugin_entry(), returning a static table.
 * The host (bct-component) calls create() once, step() once per scheduled
 * step, save()/load() for checkpoints, destroy() at the end. */
#ifndef BCT_PLUGIN_H
#define BCT_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#define BCT_PLUGIN_ABI 3

/* Visibility. libbct (the SDK library every plugin links) exports only what
 * this header declares (BCT_API); a plugin is built with hidden visibility
 * and exports only bct_plugin_entry, whose declaration at the end of this
 * header carries BCT_PLUGIN_EXPORT, so the plugin's definition needs no
 * attribute of its own. */
#define BCT_API           __attribute__((visibility("default")))
#define BCT_PLUGIN_EXPORT __attribute__((visibility("default")))

/* ---- errors ---------------------------------------------------------- */

typedef struct bct_error {
    int  code;              /* 0 = no error */
    char msg[1024];
} bct_error;

/* Formats msg into err (if err is not NULL) and returns -1, so that
 * `return bct_error_set(err, ...)` reads naturally. */
BCT_API int bct_error_set(bct_error *err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* ---- parameters: one config section, read by the plugin --------------- */

typedef struct bct_param {
    char *key;
    char *value;
    int   line;             /* line in the config file, 0 if from --set */
    int   used;             /* set when the plugin read the key */
} bct_param;

typedef struct bct_params {
    const char *file;       /* config file name, for messages */
    const char *section;
    size_t      n;
    bct_param  *items;
} bct_params;

/* Typed getters. Each returns 0 and stores the value (or def when the key is
 * absent), or returns -1 with a message naming file, section, key and line
 * when the value has the wrong type or lies outside [lo, hi]. */
BCT_API int bct_params_double(bct_params *p, const char *key, double def,
                      double lo, double hi, double *out, bct_error *err);
BCT_API int bct_params_int(bct_params *p, const char *key, long def,
                   long lo, long hi, long *out, bct_error *err);
BCT_API int bct_params_bool(bct_params *p, const char *key, int def, int *out, bct_error *err);
/* *out points into p or is def. The host destroys p as soon as create()
 * returns, so a string is valid only during create(): copy what you keep
 * (strdup, or a fixed buffer in your state). */
BCT_API int bct_params_string(bct_params *p, const char *key, const char *def,
                      const char **out, bct_error *err);
/* Index of the value in the NULL-terminated list choices. */
BCT_API int bct_params_choice(bct_params *p, const char *key, const char *def,
                      const char *const *choices, int *out, bct_error *err);
/* -1 with a message naming the first key nobody read: unknown keys are errors. */
BCT_API int bct_params_check_unused(const bct_params *p, bct_error *err);

/* Builds a params set from "key=value" strings (tests, benches, replay).
 * Caller owns the result: free with bct_params_destroy. */
BCT_API bct_params *bct_params_create(const char *file, const char *section,
                              const char *const *kv, size_t n);
BCT_API int  bct_params_set(bct_params *p, const char *key, const char *value, int line);
BCT_API void bct_params_destroy(bct_params *p);

/* ---- roles ------------------------------------------------------------- */

/* Role indices, shared by the host, the scheduler and the record. */
enum { BCT_ROLE_MECHANICS = 0, BCT_ROLE_TGF = 1, BCT_ROLE_HEALING = 2, BCT_NROLES = 3 };

/* ---- the shared context of a run -------------------------------------- */

/* The healing lattice every role works on (DESIGN 7.1) and the run's basics.
 * Mechanics samples strain at these sites, TGF solves on them. */
typedef struct bct_domain {
    int    nx, ny, nz;          /* HCP lattice sites per axis */
    double site_radius_mm;      /* r of eq. 3.1; neighbours are 2r apart */
    double origin_mm[3];        /* position of site (0,0,0) in the lattice frame */
    double wound_center_mm[3];  /* initial wound, lattice frame */
    double wound_radius_mm;     /* sphere radius; for an ellipsoid, that of its volume */
    double wound_axes_mm[3];    /* ellipsoid semi-axes along x, y, z; all 0 = the sphere */
    double dt_days;             /* one coupled step */
    /* Seroma (the healed-breast issue): the fluid that fills the cavity at
     * surgery, a fraction seroma_fill of its volume (0 = none), resorbed as
     * exp(-t / seroma_tau_days), gone once below seroma_end_fill. Mechanics
     * holds the cavity at that volume; healing does not fill below it. */
    double seroma_fill, seroma_tau_days, seroma_end_fill;
    uint64_t seed;              /* run seed; each role derives its stream */
    const char *run_id;
} bct_domain;

/* ---- data exchanged each step ----------------------------------------- */

/* A scalar field. Two layouts:
 *  BCT_GRID_LATTICE: values at the HCP sites of the domain's lattice, in
 *    lattice index order, restricted to the sub-box of nx*ny*nz sites that
 *    starts at site offset[] (sites outside the box hold 0). No interpolation
 *    is needed between plugins that share the lattice. origin/spacing unused.
 *  BCT_GRID_REGULAR: point values on a Cartesian grid, x fastest, at
 *    origin_mm + (i,j,k)*spacing_mm (e.g. a grid read from a file). */
enum { BCT_GRID_LATTICE = 1, BCT_GRID_REGULAR = 0 };

/* The healed-breast outcome (mechanics only): what a surgeon reads off the
 * healed breast compared with the pre-operative one under the same gravity.
 * A fixed list, so that the record creates its datasets before the first
 * step (HDF5 SWMR). Signed distances are + outward, - inward (a dent). */
enum {
    BCT_OUT_SEROMA_VOLUME = 0,  /* seroma fluid volume held in the cavity, mm^3 */
    BCT_OUT_SEROMA_PRESSURE,    /* its pressure, Pa (0 when none) */
    BCT_OUT_CAVITY_VOLUME,      /* unhealed cavity in the deformed configuration, mm^3 */
    BCT_OUT_SCAR_VOLUME,        /* healed (scar) tissue, current configuration, mm^3 */
    BCT_OUT_SKIN_MEAN,          /* mean signed distance healed - pre-op skin, mm */
    BCT_OUT_DENT_DEPTH,         /* largest inward distance, mm (>= 0) */
    BCT_OUT_DENT_AREA,          /* skin area more than 2 mm inward, cm^2 */
    BCT_OUT_VOLUME_DEFICIT,     /* pre-op minus healed breast volume, cm^3 */
    BCT_OUT_NIPPLE_DX,          /* nipple displacement healed - pre-op, mm */
    BCT_OUT_NIPPLE_DY,
    BCT_OUT_NIPPLE_DZ,
    BCT_OUT_BRA,                /* breast retraction assessment (Pezner 1985), mm */
    BCT_OUT_PBRA,               /* BRA / sternal notch-nipple distance (BCCT.core), 1 */
    BCT_OUT_PLBC,               /* lower breast contour difference / that distance, 1 */
    BCT_OUT_PUNR,               /* upward nipple retraction difference / that distance, 1 */
    BCT_OUTCOME_N
};
/* Names (the record's dataset names) and units, by index; bus/core/outcome.c. */
BCT_API extern const char *const bct_outcome_names[BCT_OUTCOME_N];
BCT_API extern const char *const bct_outcome_units[BCT_OUTCOME_N];

/* Floats per skin node in bct_outcome.skin: pre-op x y z (mm, mesh frame),
 * healed x y z (mm), signed distance (mm, + outward), node area (mm^2). */
enum { BCT_SKIN_STRIDE = 8 };

typedef struct bct_outcome {
    double values[BCT_OUTCOME_N];
    int32_t n_skin;             /* skin surface nodes */
    const float *skin;          /* n_skin * BCT_SKIN_STRIDE */
} bct_outcome;

typedef struct bct_grid {
    int    layout;              /* BCT_GRID_LATTICE or BCT_GRID_REGULAR */
    int    offset[3];           /* lattice layout: first site of the sub-box */
    double origin_mm[3];
    double spacing_mm[3];
    int    nx, ny, nz;
    const char *quantity;
    const char *unit;
    double max_value;           /* before normalisation */
    const char *unit_raw;
    float *values;              /* nx*ny*nz */
    const bct_outcome *outcome; /* mechanics: the healed-breast outcome, or NULL */
} bct_grid;

/* The cavity: empty wound sites of the lattice, and its summary. */
typedef struct bct_cavity {
    int    dims[3];
    double site_radius_mm;
    double origin_mm[3];
    double volume_mm3;
    double centroid_mm[3];
    double diameters_mm[3];
    int64_t cells;
    int    closed;
    int32_t n;
    int32_t *i, *j, *k;         /* n each */
} bct_cavity;

/* What a step may read. Absent inputs are NULL; the host guarantees the
 * pointers stay valid for the duration of step(). */
typedef struct bct_inputs {
    int32_t step;               /* 0 = initial state, then 1, 2, ... */
    double  t_days;             /* simulated time at the end of the step */
    double  dt_days;
    const bct_grid   *strain;   /* for healing */
    const bct_grid   *tgf;      /* for healing */
    const bct_cavity *cavity;   /* for mechanics and tgf */
} bct_inputs;

/* What a step produces. The plugin fills the member of its role; arrays
 * stay owned by the plugin and valid until its next step() or destroy(). */
typedef struct bct_outputs {
    bct_grid   grid;            /* mechanics: strain energy; tgf: concentration */
    bct_cavity cavity;          /* healing */
    double     metric;          /* a scalar worth a progress line (max strain) */
} bct_outputs;

/* ---- checkpoints ------------------------------------------------------- */

/* Named binary blobs; the host stores them (HDF5). Return 0 or -1. */
typedef struct bct_state_writer {
    void *ctx;
    int (*put)(void *ctx, const char *name, const void *data, size_t size);
} bct_state_writer;

typedef struct bct_state_reader {
    void *ctx;
    /* Copies exactly size bytes of blob name into data; -1 if absent or
     * of another size. */
    int (*get)(void *ctx, const char *name, void *data, size_t size);
} bct_state_reader;

/* ---- the operations table ---------------------------------------------- */

typedef struct bct_plugin {
    uint32_t    abi;            /* BCT_PLUGIN_ABI */
    const char *name;           /* "ca-hcp" */
    const char *role;           /* "healing" | "mechanics" | "tgf" */
    const char *version;
    /* Reads its parameters from p (then the host checks for unknown keys);
     * on success *self is the plugin's state. */
    int  (*create)(const bct_domain *dom, bct_params *p, void **self, bct_error *err);
    int  (*step)(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err);
    int  (*save)(void *self, bct_state_writer *w);   /* optional: NULL */
    int  (*load)(void *self, bct_state_reader *r);   /* optional: NULL */
    void (*destroy)(void *self);
} bct_plugin;

typedef const bct_plugin *(*bct_plugin_entry_fn)(void);
#define BCT_PLUGIN_ENTRY "bct_plugin_entry"

/* The one symbol a plugin defines and exports. */
BCT_PLUGIN_EXPORT const bct_plugin *bct_plugin_entry(void);

#endif
