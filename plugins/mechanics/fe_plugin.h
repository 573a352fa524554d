/* fe_plugin.h - the operations of the two FE mechanics plugins (neohookean,
 * linear-elastic): parameters, the lumpectomy, the gravity solve, the strain
 * energy published on the healing lattice, output files, checkpoints. The
 * plugins differ only in the law passed to fe_plugin_create. */
#ifndef FE_PLUGIN_H
#define FE_PLUGIN_H

#include "fe_couple.h"

typedef struct fe_plugin_state {
    fe_mesh  *mesh;
    fe_model *M;
    fe_map    map;
    double    tumour_mm[3], cavity_radius_mm;
    int       load_steps;
    char     *output_dir;           /* NULL: no files */
    double   *E;                    /* per element, J/m^3 */
    float    *values;               /* lattice sites */
    uint8_t  *empty;                /* empty cavity sites of the last message, or NULL */
    uint8_t  *prev_active;          /* element set of the last equilibrium */
    int       solved;
    double    t_last_solve;         /* s, wall time of the last step's solve */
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
