/* surface_synth.h - synthetic surface scans made by the FE model with a
 * hidden cause (issue 12, "tests that hide an effect"): the skin of the
 * model changed by that cause, seen from the front only, with sensor noise
 * and moved by a random rigid misplacement, all from one seeded GSL
 * generator. `bct surface synth` writes them; the tests and the confusion
 * bench make them in-process. */
#ifndef BCT_SURFACE_SYNTH_H
#define BCT_SURFACE_SYNTH_H

#include "register.h"
#include "surface_fe.h"

/* stiffness: one scale on the fat and gland moduli; skin: a scale on the
 * skin modulus (the skin layer carries the breast's shape in the thesis'
 * model, section 3.1, and its modulus is the least known: 30 kPa is an
 * assumption of the mechanics plugin). */
enum { SURF_CAUSE_NONE = 0, SURF_CAUSE_STIFFNESS, SURF_CAUSE_POSTURE, SURF_CAUSE_UNLOADED, SURF_CAUSE_SKIN, SURF_CAUSE_N };
extern const char *const surface_cause_name[SURF_CAUSE_N];
/* Index of a cause name, or -1. */
int surface_cause_index(const char *name);

typedef struct surface_synth_opts {
    const char *config;
    int    cause;               /* SURF_CAUSE_* */
    double scale;               /* stiffness: factor on mu_fat_kPa and mu_gland_kPa; skin: on mu_skin_kPa */
    const char *posture;        /* posture: gravity_dir of the scan; unloaded: imaged_posture */
    unsigned long seed;
    double noise_mm;            /* sd of the noise along the skin normal */
    double min_y_mm;            /* partial coverage: points with y below this are not seen */
    size_t points;              /* at most this many, drawn without replacement (0: all) */
    double rotate_deg, shift_mm;/* misplacement: a rotation of this angle about a random axis through
                                   the scan's centroid, then a shift of this length in a random direction */
} surface_synth_opts;
void surface_synth_defaults(surface_synth_opts *o);

/* The mechanics overrides of a hidden cause ("mechanics.key=value"), into
 * buf (n strings of up to 128 chars); their number. Reads the base moduli
 * from the config for the stiffness scale. -1 with a message. */
int surface_cause_overrides(const char *config, int cause, double scale, const char *posture, char buf[][128],
                            bct_error *err);

/* The scan, in its own frame; *T (may be NULL) the misplacement applied
 * (model -> scan), whose inverse a registration should find. Caller owns. */
bct_cloud *surface_synth(const surface_synth_opts *o, bct_rigid *T, surface_fe_cost *cost, bct_error *err);

/* `bct surface synth` (argv[0] = "synth"). */
int surface_synth_main(int argc, char **argv);

#endif
