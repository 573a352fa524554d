/* synth.h - synthetic measured data with a hidden effect (bct synth): runs
 * the model with one mechanism switched on (or none), samples it on
 * clinic-like days and adds measurement noise. The series carries only
 * what a clinic measures: nothing in it names the effect. */
#ifndef BCT_FIT_SYNTH_H
#define BCT_FIT_SYNTH_H

#include "data.h"
#include "model.h"

typedef struct synth_opts {
    const char *config;
    int   effect;               /* CAUSE_* (fit.h) */
    const char *const *set;     /* "section.key=value": the effect's strength, other keys */
    int   nset;
    const double *days;         /* visit days, increasing; the first is the initial cavity */
    int   ndays;
    double v0_cm3;              /* initial cavity (the first visit's saline volume) */
    double noise_volume;        /* relative sd of volumes */
    double noise_diam_mm, noise_centroid_mm;
    int   columns;              /* bit q: write column q (OBS_*) */
    int   lattice;              /* 0 = the config's */
    long  seed;                 /* model run seed and noise seed */
} synth_opts;

/* The default strength of each effect (used unless set names its key);
 * strain's is the healing family's (fit_family.strain_effect). */
extern const char *const synth_default_effect[];

/* Makes the series; caller owns it (bct_data_destroy). */
bct_data *synth_make(const synth_opts *o, bct_error *err);

#endif
