/* kinetics.c - ca-hcp's physical kinetics as the fitter reports them
 * (kinetics.h). */
#include "kinetics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ca_kinetics.h"

/* Copies the [healing] value of key into buf (size n) and returns 1, or 0
 * when the config does not set it (reads the config's items: nothing is
 * marked used). */
static int healing_value(const bct_config *c, const char *key, char *buf, size_t n)
{
    bct_params *p = bct_config_params(c, BCT_ROLE_HEALING);
    int found = 0;
    for (size_t i = 0; p && i < p->n && !found; i++)
        if (!strcmp(p->items[i].key, key))
            found = 1, snprintf(buf, n, "%s", p->items[i].value);
    bct_params_destroy(p);
    return found;
}

int fit_kinetics_physical(const bct_config *c)
{
    const char *plugin = c->role[BCT_ROLE_HEALING].plugin;
    char k[64];
    return plugin && !strcmp(plugin, "ca-hcp") && healing_value(c, "kinetics", k, sizeof k) &&
           !strcmp(k, "physical");
}

static void rate(FILE *f, const char *key, const char *unit, double v, double s, double rel_se)
{
    fprintf(f, "  %-24s = %.5g +- %.2g %s\n", key, v * s, v * s * rel_se, unit);
}

double fit_kinetics_step_days(const char *config, const char *const *over, int nover, bct_error *err)
{
    bct_config *c = bct_config_load(config, NULL, over, nover, err);
    if (!c)
        return -1;
    double dt = fit_kinetics_physical(c) ? c->domain.dt_days : 0;
    bct_config_destroy(c);
    return dt;
}

int fit_kinetics_report(FILE *f, const char *config, const char *const *over, int nover, double dt,
                        double dt_se, bct_error *err)
{
    bct_config *c = bct_config_load(config, NULL, over, nover, err);
    if (!c)
        return -1;
    if (!fit_kinetics_physical(c) || !(dt > 0)) {
        bct_config_destroy(c);
        return 0;
    }
    ca_kinetics k = ca_kinetics_default();
    const char *keys[4] = {"front_mm_per_day", "mitosis_per_day", "mitosis_strain_per_day", "mobility_mm2_per_day"};
    double *val[4] = {&k.front_mm_per_day, &k.mitosis_per_day, &k.mitosis_strain_per_day, &k.mobility_mm2_per_day};
    char v[64];
    for (int i = 0; i < 4; i++)
        if (healing_value(c, keys[i], v, sizeof v))
            *val[i] = strtod(v, NULL); /* ca-hcp has range-checked it */
    int diffusive = healing_value(c, "mobility_mm2_per_day", v, sizeof v);
    long nd = healing_value(c, "mobility_steps", v, sizeof v) ? strtol(v, NULL, 10) : 4;
    double s = c->domain.dt_days / dt, rel = dt_se / dt;
    fprintf(f, "rates (kinetics = physical; the config's rates x %.5g = its dt %g d / fitted dt, their ratios "
               "assumed):\n", s, c->domain.dt_days);
    rate(f, "front_mm_per_day", "mm/day", k.front_mm_per_day, s, rel);
    rate(f, "mitosis_per_day", "1/day", k.mitosis_per_day, s, rel);
    rate(f, "mitosis_strain_per_day", "1/day", k.mitosis_strain_per_day, s, rel);
    if (diffusive)
        rate(f, "mobility_mm2_per_day", "mm^2/day", k.mobility_mm2_per_day, s, rel);
    else
        fprintf(f, "  %-24s = %ld per step of %.5g days (lattice-scale smoothing, not a rate)\n", "mobility_steps", nd,
                dt);
    bct_config_destroy(c);
    return 0;
}
