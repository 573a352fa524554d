/* synth.c - synthetic cavity series with a hidden effect (synth.h). */
#include "synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "config.h"
#include "fit.h"

/* Strengths that a clinic would notice within two months (CAUSE_* order);
 * seroma in percent of the initial volume. */
const char *const synth_default_effect[CAUSE_N] = {
    "", "healing.t_lag_days=7", "healing.tau_days=20", "healing.contraction_mm_per_day=0.5",
    "healing.seroma_mm3=%12", "healing.alpha1=0.1", "healing.rt_factor=0.2", "us_bias=0.7"};

static int key_is(const char *kv, const char *key)
{
    size_t n = strlen(key);
    return !strncmp(kv, key, n) && kv[n] == '=';
}

/* The healing family of the config with the user's config overrides
 * (us_bias, a measurement value, is none). */
static const fit_family *synth_family(const synth_opts *o, bct_error *err)
{
    const char **kv = calloc((size_t)o->nset + 1, sizeof *kv);
    int m = 0;
    for (int i = 0; kv && i < o->nset; i++)
        if (!key_is(o->set[i], "us_bias"))
            kv[m++] = o->set[i];
    const fit_family *f = kv ? fit_family_of(o->config, kv, m, err) : NULL;
    free(kv);
    return f;
}

/* The effect's overrides: its default (the family's for strain) unless
 * --set names the key; us_bias is a measurement-model value, returned in
 * *bias and not passed on. */
static char **effect_overrides(const synth_opts *o, const fit_family *fam, double *bias, int *n)
{
    char **v = calloc((size_t)o->nset + 2, sizeof *v);
    int m = 0, named = 0;
    const char *def = o->effect == CAUSE_STRAIN ? fam->strain_effect : synth_default_effect[o->effect];
    char key[128] = "";
    if (*def)
        snprintf(key, sizeof key, "%.*s", (int)(strchr(def, '=') - def), def);
    *bias = 1;
    for (int i = 0; v && i < o->nset; i++) {
        if (*key && key_is(o->set[i], key))
            named = 1;
        if (key_is(o->set[i], "us_bias"))
            *bias = atof(strchr(o->set[i], '=') + 1);
        else
            v[m++] = strdup(o->set[i]);
    }
    if (v && *def && !named) {
        const char *val = strchr(def, '=') + 1;
        if (!strcmp(key, "us_bias")) {
            *bias = atof(val);
        } else {
            char buf[160];
            if (*val == '%') /* percent of the initial volume, mm^3 */
                snprintf(buf, sizeof buf, "%s=%.6g", key, atof(val + 1) / 100 * o->v0_cm3 * 1000);
            else
                snprintf(buf, sizeof buf, "%s", def);
            v[m++] = strdup(buf);
        }
    }
    *n = m;
    return v;
}

static double config_dt(const char *config, const char *const *set, int n, bct_error *err)
{
    bct_config *c = bct_config_load(config, NULL, set, n, err);
    double dt = c ? c->domain.dt_days : -1;
    bct_config_destroy(c);
    return dt;
}

static void measure(const synth_opts *o, bct_data *d, const fit_curve *c, double dt, double bias, gsl_rng *rng)
{
    for (int i = 0; i < o->ndays; i++) {
        double x = (o->days[i] - o->days[0]) / dt;
        d->day[i] = o->days[i];
        d->method[i] = i == 0 ? METHOD_SALINE : METHOD_US;
        for (int q = 0; q < OBS_N; q++) {
            if (!(o->columns >> q & 1))
                continue;
            double y = fit_curve_at(c, q, x, -1), s;
            if (q >= OBS_DX && fit_curve_at(c, OBS_VOLUME, x, -1) <= 0)
                continue; /* a closed cavity has no diameters or centroid to measure */
            if (q == OBS_VOLUME) {
                y *= i == 0 ? 1 : bias;
                s = i == 0 ? 0 : o->noise_volume * y; /* the saline fill is exact */
            } else {
                s = q <= OBS_DZ ? o->noise_diam_mm : o->noise_centroid_mm;
            }
            if (i == 0 && q != OBS_VOLUME)
                s = q <= OBS_DZ ? o->noise_diam_mm : 0; /* the centroid frame starts at 0 */
            y += s > 0 ? gsl_ran_gaussian(rng, s) : 0;
            d->y[i][q] = q <= OBS_DZ && y < 0 ? 0 : y;
            if (s > 0)
                d->sd[i][q] = s;
            d->has[q] = 1;
        }
    }
}

bct_data *synth_make(const synth_opts *o, bct_error *err)
{
    if (o->ndays < 1) {
        bct_error_set(err, "synth: no days");
        return NULL;
    }
    int n = 0;
    double bias;
    const fit_family *fam = synth_family(o, err);
    char **extra = fam ? effect_overrides(o, fam, &bias, &n) : NULL;
    double dt = extra ? config_dt(o->config, (const char *const *)extra, n, err) : -1;
    if (fam && !extra)
        bct_error_set(err, "synth: out of memory");
    bct_data *d = NULL;
    double steps = dt > 0 ? (o->days[o->ndays - 1] - o->days[0]) / dt + 2 : 0;
    if (steps > 1e7) /* [run] max_steps' bound; an int cast beyond INT_MAX is undefined */
        dt = bct_error_set(err, "synth: days %g..%g are %.3g steps of %g days: more than 10^7", o->days[0],
                           o->days[o->ndays - 1], steps, dt);
    if (dt > 0) {
        /* the model's steps in days: dt of the config after the fitting-lattice overrides */
        char buf[64];
        snprintf(buf, sizeof buf, "domain.dt_days=%.17g", dt);
        char **e2 = realloc(extra, (size_t)(n + 1) * sizeof *extra);
        if (e2)
            extra = e2, extra[n++] = strdup(buf);
        fit_setup s = {.config = o->config, .lattice = o->lattice, .seeds = 1, .seed0 = (int)o->seed,
                       .max_steps = (int)steps, .v0_cm3 = o->v0_cm3, .family = fam};
        s.r0_mm = cbrt(3 * o->v0_cm3 * 1000 / (4 * M_PI));
        fit_curve c;
        if (e2 && fit_model_run(&s, (const char *const *)extra, n, &c, err) == 0) {
            gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
            gsl_rng_set(rng, (unsigned long)o->seed * 7919UL + 17);
            d = bct_data_alloc((size_t)o->ndays);
            if (d && rng)
                measure(o, d, &c, dt, bias, rng);
            gsl_rng_free(rng);
            fit_curve_free(&c);
        }
    }
    fit_strv_free(extra, n);
    return d;
}
