/* surface_fe.c - runs a config's mechanics plugin in this process for the
 * intact breast's skin (surface_fe.h). */
#include "surface_fe.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "config.h"
#include "plugin_load.h"

double surface_fe_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* config with over and the switches every surface run needs: no cavity
 * (the pre-operative breast), the outcome on (it carries the skin), no
 * files. Caller owns. */
static bct_config *load(const char *config, const char *const *over, int nover, bct_error *err)
{
    const char **all = malloc((size_t)(nover + 3) * sizeof *all);
    if (!all) {
        bct_error_set(err, "out of memory");
        return NULL;
    }
    for (int i = 0; i < nover; i++)
        all[i] = over[i];
    all[nover] = "mechanics.cavity_radius_mm=0";
    all[nover + 1] = "mechanics.outcome=yes";
    all[nover + 2] = "mechanics.output_dir=";
    bct_config *c = bct_config_load(config, NULL, all, nover + 3, err);
    free(all);
    if (c && !c->role[BCT_ROLE_MECHANICS].present) {
        bct_error_set(err, "%s: no [mechanics] section (the surface tools run its plugin)", config);
        bct_config_destroy(c);
        return NULL;
    }
    return c;
}

static bct_cloud *run(const bct_config *c, bct_error *err)
{
    bct_loaded_plugin lp;
    if (bct_plugin_open(c->role[BCT_ROLE_MECHANICS].plugin, "mechanics", &lp, err))
        return NULL;
    bct_params *p = bct_config_params(c, BCT_ROLE_MECHANICS);
    void *self = NULL;
    bct_cloud *skin = NULL;
    if (p && lp.ops->create(&c->domain, p, &self, err) == 0) {
        if (bct_params_check_unused(p, err) == 0) {
            bct_inputs in = {.step = 0, .t_days = 0, .dt_days = c->domain.dt_days};
            bct_outputs out;
            memset(&out, 0, sizeof out);
            const bct_outcome *oc = NULL;
            if (lp.ops->step(self, &in, &out, err) == 0 && !(oc = out.grid.outcome))
                bct_error_set(err, "%s: the mechanics plugin %s gives no skin (outcome)", c->file,
                              c->role[BCT_ROLE_MECHANICS].plugin);
            if (oc && (skin = bct_cloud_create((size_t)oc->n_skin)))
                for (size_t i = 0; i < skin->n; i++)
                    for (int a = 0; a < 3; a++)
                        skin->xyz[3 * i + a] = oc->skin[i * BCT_SKIN_STRIDE + a];
        }
        lp.ops->destroy(self);
    }
    bct_params_destroy(p);
    bct_plugin_close(&lp);
    return skin;
}

bct_cloud *surface_fe_skin(const char *config, const char *const *over, int nover, surface_fe_cost *cost,
                           bct_error *err)
{
    double t0 = surface_fe_now();
    bct_config *c = load(config, over, nover, err);
    bct_cloud *skin = c ? run(c, err) : NULL;
    bct_config_destroy(c);
    if (cost) {
        cost->runs++;
        cost->seconds += surface_fe_now() - t0;
    }
    return skin;
}

int surface_fe_param(const char *config, const char *const *over, int nover, const char *key, double def,
                     double *out, bct_error *err)
{
    bct_config *c = load(config, over, nover, err);
    if (!c)
        return -1;
    bct_params *p = bct_config_params(c, BCT_ROLE_MECHANICS);
    int rc = p ? bct_params_double(p, key, def, -1e300, 1e300, out, err) : bct_error_set(err, "out of memory");
    bct_params_destroy(p);
    bct_config_destroy(c);
    return rc;
}
