/* model.h - the simulation as the fitting layer sees it: a config (+ the
 * user's overrides), rescaled to a lattice of N^3 sites around the measured
 * initial cavity, run in-process (bus/core/inproc.h) for an ensemble of seeds
 * (common random numbers: seeds 1..S every time), averaged per CA step.
 *
 * Time: the curve is indexed by CA step; the fit maps step n to day
 * d0 + n*dt with dt fitted. The run's own step length (domain.dt_days) is
 * fit_setup.step_days: the fitter keeps it at its estimate of dt, so that
 * every day-valued key of the model (the seroma's resorption, TGF's rates,
 * the scar's maturation and contraction, the mechanisms' days) means
 * physical days (fit.h, "clock"). The CA's own rates are per step, so its
 * curve in steps does not depend on it. */
#ifndef BCT_FIT_MODEL_H
#define BCT_FIT_MODEL_H

#include "bct_plugin.h"
#include "data.h"

/* What differs between the healing models the fitting layer drives (the
 * config's [healing] plugin). Both read ca-hcp's candidate-mechanism keys
 * (plugins/healing/mechanisms.h); they differ in the strain-driven rate,
 * the `strain` cause's parameter, and in whether an active-layer width
 * (ca-hcp's active_layer_mm) is rescaled to the fitting lattice. */
typedef struct fit_family {
    const char *plugin;         /* "ca-hcp", "levelset" */
    const char *strain_key;     /* the strain cause's override key */
    double strain_lo, strain_hi; /* its search range (the key's unit) */
    const char *strain_effect;  /* bct synth's default strain effect */
    int layer_mm;               /* 1: rescale healing.active_layer_mm */
    int deterministic;          /* 1: no random draw; one run stands for every seed */
    int per_step;               /* 1: the healing model's rates are per CA step (ca-hcp), so the
                                   run's step length can be the fitted one (step_days); 0: its
                                   rates are per day (levelset), the fitted dt is their scale and
                                   the run keeps dt_days = 1 */
} fit_family;

/* The family of the config's healing plugin; NULL with err naming the
 * config and the plugin when the fitting layer does not know it. */
const fit_family *fit_family_of(const char *config, const char *const *over, int nover, bct_error *err);

typedef struct fit_setup {
    const char *config;         /* INI path */
    const char *const *over;    /* user's "section.key=value" overrides */
    int   nover;
    int   lattice;              /* N of the N^3 fitting lattice; 0 = the config's */
    int   seeds;                /* ensemble size S */
    int   seed0;                /* first seed (0 = 1): seeds seed0 .. seed0+S-1 */
    int   max_steps;            /* cap of one run */
    double r0_mm;               /* initial cavity radius (from the first visit) */
    double axes_mm[3];          /* its ellipsoid semi-axes, all 0 = the sphere of r0_mm */
    double v0_cm3;              /* its volume */
    const fit_family *family;   /* the healing model's (NULL: looked up from config) */
    int   from_surgery;         /* 1: days count from surgery, the first visit is not the
                                   initial cavity and the initial volume is fitted (fit.h) */
    double volume_error;        /* > 0: the volumes' measurement sd as a fraction of the value,
                                   given (a published error) instead of estimated */
    int   threads;              /* threads an ensemble's seeds run on (0 = OpenMP's default:
                                   OMP_NUM_THREADS, else the cores); the curves do not depend on it */
    double step_days;           /* domain.dt_days of the run: days per CA step (0 = 1). fit.c
                                   sets it to its guess of the fitted dt (fit_problem.dt_ref) */
    double mech_voxel_mm;       /* FE mechanics (neohookean, linear-elastic) voxel edge on the
                                   fitting lattice, mm; 0 = the config's (a --set
                                   mechanics.voxel_mm wins). bct fit/diagnose default:
                                   FIT_MECH_VOXEL_MM */
} fit_setup;

/* The FE mesh the fitting tools put under the coupled model unless told
 * otherwise (--mech-voxel-mm): 10 mm instead of the config's 5 mm cuts the
 * mesh from 50 301 to 7 206 DOFs; what it costs the volume curve is measured
 * in plugins/io/fit/README.md ("The coupled model"). */
#define FIT_MECH_VOXEL_MM 10.0

/* What the fitting layer runs: whether the config is the coupled model (an
 * FE mechanics role), its plugins, the mechanics voxel edge and period. */
typedef struct fit_model_info {
    int    coupled;             /* 1: FE mechanics (neohookean or linear-elastic) */
    char   mechanics[64], tgf[64], healing[64]; /* plugin names, "" = no such role */
    double voxel_mm;            /* the FE voxel edge the fit runs with (NaN without FE) */
    double config_voxel_mm;     /* the config's own (NaN without FE) */
    long   every;               /* mechanics solved every this many CA steps (0 = no role) */
} fit_model_info;

/* Fills *info for setup s (the config with the user's overrides). -1 with err. */
int fit_model_info_get(const fit_setup *s, fit_model_info *info, bct_error *err);
/* Model runs (one seed, one bct_inproc run) this process has made so far:
 * the cost counter of bct diagnose's per-candidate report. */
long fit_model_runs(void);

typedef struct fit_curve {
    int     n;                  /* steps 0..n-1 */
    double (*mean)[OBS_N];      /* ensemble mean; volume scaled so step 0 = v0_cm3,
                                   centroid = displacement from step 0 */
    double (*sdev)[OBS_N];      /* seed spread (standard deviation) */
    int     seeds;
    double (*seed)[OBS_N];      /* seed k, step t at row k*n + t (same scaling) */
    double  seconds;            /* wall time of the ensemble */
} fit_curve;

/* The overrides that put the config on the fitting lattice around the
 * measured cavity (domain size, site radius, wound radius, layer width in
 * the config's lattice steps, dt_days = s->step_days or 1) followed by extra. Caller frees
 * with fit_strv_free. */
char **fit_model_overrides(const fit_setup *s, const char *const *extra, int nextra, int *n, bct_error *err);
void fit_strv_free(char **v, int n);
/* The site radius r of the fitting lattice, mm (-1 with err). */
double fit_model_site_radius(const fit_setup *s, bct_error *err);

/* Runs the ensemble with extra overrides (mechanism keys). Fills *out
 * (caller frees with fit_curve_free). */
int fit_model_run(const fit_setup *s, const char *const *extra, int nextra, fit_curve *out, bct_error *err);
void fit_curve_free(fit_curve *c);
/* A deep copy of src into *dst (caller frees with fit_curve_free); -1 out of memory. */
int  fit_curve_copy(fit_curve *dst, const fit_curve *src);

/* The curve at fractional step x (linear; beyond the end, the last value);
 * seed < 0: the mean, else that seed's run. */
double fit_curve_at(const fit_curve *c, int obs, double x, int seed);
/* The seed spread at fractional step x (linear). */
double fit_curve_sd_at(const fit_curve *c, int obs, double x);

/* Sets r0_mm, v0_cm3 and axes_mm from the first visit: a volume -> the
 * sphere of that volume (the thesis' virtual cavity from the saline fill),
 * else the three diameters -> the ellipsoid with those axes (r0_mm is then
 * the radius of the sphere of its volume). */
void fit_setup_from_data(fit_setup *s, const bct_data *d);
/* Scales s's initial cavity by factor in volume (its lengths by the cube
 * root): from surgery, the fitted initial volume over the first visit's. */
void fit_setup_scale_volume(fit_setup *s, double factor);

#endif
