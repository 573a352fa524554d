/* config.h - the run configuration: an INI file (GLib GKeyFile) plus
 * --set section.key=value overrides, validated before anything starts.
 *
 * Sections: [run] [bus] [domain] are the framework's and checked here;
 * [mechanics] [tgf] [healing] choose a plugin (`plugin = NAME`, optional
 * `every = k`) and hand every other key to that plugin; [logger] sets the
 * recorders. Errors name the file, the line, the section and the key. */
#ifndef BCT_CONFIG_H
#define BCT_CONFIG_H

#include "bct_plugin.h"

extern const char *const bct_role_names[BCT_NROLES];
enum { BCT_SCHEME_SEQUENTIAL, BCT_SCHEME_PARALLEL };

typedef struct bct_role_cfg {
    int   present;
    char *plugin;
    long  every;                /* multirate: compute every k-th step */
} bct_role_cfg;

typedef struct bct_config {
    char *file;                 /* path given, or "(built-in)" */
    char *text;                 /* effective INI text after overrides */
    void *kf;                   /* GKeyFile *, kept opaque here */
    /* [run] */
    char *name;
    int   scheme;
    long  max_steps;
    double max_days;
    long  seed;
    char *output;
    double step_timeout_s, heartbeat_timeout_s, startup_timeout_s;
    long  checkpoint_every;     /* 0 = none */
    int   restart;              /* restart a component that dies */
    int   end_on_mechanics;     /* after closure, go on to the next mechanics step */
    /* [bus] */
    char *url;
    long  chunk_bytes, history, queue_capacity, heartbeat_ms, pace_us;
    /* [logger] */
    int   hdf5, lcm_log;
    /* [domain] */
    bct_domain domain;
    bct_role_cfg role[BCT_NROLES];
} bct_config;

/* Loads path (or the text when path is NULL) and applies the overrides
 * ("section.key=value"). Returns NULL with err naming what is wrong.
 * Caller owns: free with bct_config_destroy. */
bct_config *bct_config_load(const char *path, const char *text,
                            const char *const *overrides, int noverrides, bct_error *err);
void bct_config_destroy(bct_config *c);

/* The plugin parameters of a role section (every key but plugin/every).
 * Caller owns: bct_params_destroy. */
bct_params *bct_config_params(const bct_config *c, int role);

/* The effective config (file + overrides) as INI text. Caller frees (g_free). */
char *bct_config_to_text(const bct_config *c);

/* The memory a run of c needs, roughly, bytes: sites x (the bytes per site
 * of each role's plugin, measured; 16 for one not listed; + 4 x ([bus]
 * history + 1) for each grid-publishing role). bct_config_load refuses a
 * config that needs more than the machine's physical memory. */
double bct_config_memory_bytes(const bct_config *c);

/* Role index of a name, or -1. */
int bct_role_index(const char *name);

#endif
