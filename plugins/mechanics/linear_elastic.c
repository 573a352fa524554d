/* linear_elastic.c - the `linear-elastic` mechanics plugin: the same mesh,
 * boundary conditions and outputs as `neohookean` under small-strain linear
 * elasticity, to show what the nonlinearity changes under gravity. */
#include "fe_plugin.h"

static int create(const bct_domain *dom, bct_params *p, void **self, bct_error *err)
{
    return fe_plugin_create(FE_LINEAR, dom, p, self, err);
}

static const bct_plugin plugin = {
    .abi = BCT_PLUGIN_ABI,
    .name = "linear-elastic",
    .role = "mechanics",
    .version = "1.0",
    .create = create,
    .step = fe_plugin_step,
    .save = fe_plugin_save,
    .load = fe_plugin_load,
    .destroy = fe_plugin_destroy,
};

const bct_plugin *bct_plugin_entry(void)
{
    return &plugin;
}
