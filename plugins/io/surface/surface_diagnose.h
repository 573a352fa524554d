/* surface_diagnose.h - why the model's skin misses a surface scan, and the
 * extension of the mechanics that mends it (issue 12, `bct surface
 * diagnose`), after `bct diagnose` (plugins/io/fit/diagnose.h):
 *
 * 1. baseline: the config's pre-operative breast (FE in-process), the scan
 *    registered (principal axes, point-to-plane ICP), its RMS signed distance;
 * 2. candidates, each a real extension of the mechanics: stiffness (one
 *    scale on mu_fat_kPa and mu_gland_kPa, ln-scale, GSL Brent with the FE
 *    solve in the loop), posture (gravity_dir), unloaded (the geometry was
 *    imaged under load in imaged_posture: the mechanics computes the
 *    unloaded shape by inverse iteration and loads it in the scan's posture);
 * 3. held-out regions: the scan cut into K angular sectors about the
 *    anterior axis; each fold refits the candidate (and the registration)
 *    on K-1 sectors and scores the left-out one;
 * 4. select: the lowest AICc (n points, the rigid transform's 6 parameters
 *    plus the candidate's) among the candidates whose held-out error beats
 *    the baseline's in a paired t over the folds (t > 2) AND whose AICc beats
 *    the baseline's by min_delta; otherwise none. Candidates that pass and
 *    whose held-out errors the folds do not separate from the named one are
 *    reported as not told apart. */
#ifndef BCT_SURFACE_DIAGNOSE_H
#define BCT_SURFACE_DIAGNOSE_H

#include <stdio.h>

#include "register.h"
#include "surface_fe.h"
#include "surface_synth.h"

#define SURF_FOLDS 6
#define SURF_MAX_EVAL 40

/* One model skin scored against the scan. Mean squares in mm^2. */
typedef struct surf_eval {
    double theta;               /* the candidate's parameter: ln scale, or a posture index */
    double fit[SURF_FOLDS + 1]; /* on the fitting points of fold f; [SURF_FOLDS]: all points */
    double held[SURF_FOLDS];    /* on fold f's held-out sector */
    bct_rigid T;                /* the registration on all points */
} surf_eval;

typedef struct surf_cand {
    int    tried, k;            /* k: the candidate's own fitted parameters */
    double theta, se_theta;     /* full-data estimate; its white-noise standard error (stiffness) */
    char   value[64];           /* printable estimate: "1.93" or "supine" */
    double rms_mm, held_rms_mm; /* full data; held-out (all folds) */
    double gain_t;              /* paired t of the held-out mean-square gain over the baseline */
    double aicc, weight;
    int    passes;              /* beats the baseline held out and by min_delta in AICc */
    int    runs;                /* FE runs */
    double seconds;
    int    nover;
    char   over[4][128];        /* the extension as mechanics overrides */
    surf_eval best;             /* the full-data estimate's evaluation */
    double fold_held[SURF_FOLDS]; /* held-out mean square of each fold's refit */
} surf_cand;

typedef struct surf_opts {
    const char *config, *scan;
    double min_delta;           /* AICc margin (4, as bct diagnose) */
    unsigned candidates;        /* bit c: try cause c (0: all) */
    const char *voxel_mm;       /* NULL: the config's; else an override for every FE run */
} surf_opts;

typedef struct surf_report {
    surf_opts o;
    size_t n;                   /* scan points */
    int    sector_n[SURF_FOLDS];
    surf_cand c[SURF_CAUSE_N];  /* [SURF_CAUSE_NONE]: the baseline */
    int    selected;            /* SURF_CAUSE_* */
    int    apart[SURF_CAUSE_N]; /* 1: passes too and is not told apart from the selected */
    double noise_mm;            /* estimate: the RMS distance of the selected model */
    const char *posture;        /* the config's gravity_dir */
    double seconds;
    int    icp_iterations;      /* of the baseline registration */
} surf_report;

void surface_diagnose_defaults(surf_opts *o);
/* Runs the diagnosis; 0, or -1 with a message (2-worthy input errors name
 * the file). */
int  surface_diagnose_run(const surf_opts *o, surf_report *rep, bct_error *err);
void surface_diagnose_print(const surf_report *rep, FILE *out);
int  surface_diagnose_json(const surf_report *rep, const char *path, const char *extended, bct_error *err);
/* The config extended by cause (the baseline for none), runnable. */
int  surface_diagnose_config(const surf_report *rep, int cause, const char *path, bct_error *err);

/* `bct surface diagnose` (argv[0] = "diagnose"). */
int  surface_diagnose_main(int argc, char **argv);

#endif
