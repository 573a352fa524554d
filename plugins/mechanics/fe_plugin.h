/* fe_plugin.h - the operations of the two FE mechanics plugins (neohookean,
 * linear-elastic): parameters, the lumpectomy, the gravity solve, the strain
 * energy published on the healing lattice, output files, checkpoints. The
 * plugins differ only in the law passed to fe_plugin_create. */
#ifndef FE_PLUGIN_H
#define FE_PLUGIN_H

#include "fe_couple.h"
#include "fe_healed.h"
#include "fe_outcome.h"

enum { FE_SAMPLE_NODAL = 0, FE_SAMPLE_ELEMENT = 1 };
enum { FE_NORM_INITIAL = 0, FE_NORM_STEP = 1 };

typedef struct fe_plugin_state {
    fe_mesh  *mesh;
    fe_model *M;
    fe_map    map;
    double    tumour_mm[3], cavity_radius_mm;
    int       load_steps;
    char     *output_dir;           /* NULL: no files */
    double   *E;                    /* per element, J/m^3 */
    float    *values;               /* lattice sites */
    double   *raw;                  /* lattice sites: E in J/m^3 before normalisation */
    uint8_t  *empty;                /* empty cavity sites of the last message, or NULL */
    uint8_t  *prev_active;          /* element set of the last equilibrium */
    int       solved;
    double    t_last_solve;         /* s, wall time of the last step's solve */
    /* The healed breast (the healed-breast issue). */
    const bct_domain *dom;          /* borrowed from the host */
    fe_healed *H;                   /* cavity, seroma and scar elements */
    uint8_t  *cavity;               /* ne: element in the healing side's cavity */
    uint8_t  *tissue;               /* ne: present tissue (not fluid), for sampling */
    int       sampling, norm;       /* FE_SAMPLE_*, FE_NORM_* */
    double    E_ref;                /* J/m^3: normaliser of FE_NORM_INITIAL (0: not yet) */
    int       outcome_on;
    fe_outcome *O;                  /* NULL when outcome = no */
    uint8_t  *fixed_node;           /* nn: node with a prescribed dof */
    fe_model_opts mopts;            /* for the pre-op solve */
    double    band_mm;
    double    t_days;               /* of the last step */
    /* The geometry imaged under load (imaged_posture, fe_unload.h). */
    int       imaged;               /* 0: the geometry is the unloaded shape */
    double    g_imaged[3];          /* m/s^2: the imaging posture's gravity */
    int       unload_max_iter;
    double    unload_tol_mm;
    double   *ref_offset;           /* 3 nn, m: unloaded minus imaged shape, or NULL */
} fe_plugin_state;

/* Reads every parameter (see README.md), builds the mesh and the model.
 * *self (caller destroys with fe_plugin_destroy) on success. */
int  fe_plugin_create(int law, const bct_domain *dom, bct_params *p, void **self, bct_error *err);
int  fe_plugin_step(void *self, const bct_inputs *in, bct_outputs *out, bct_error *err);
int  fe_plugin_save(void *self, bct_state_writer *w);
int  fe_plugin_load(void *self, bct_state_reader *r);
void fe_plugin_destroy(void *self);

/* Displacement of the nipple node (m). */
void fe_plugin_nipple(const fe_plugin_state *st, double u[3]);

#endif
