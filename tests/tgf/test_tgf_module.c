/* test_tgf_module.c - the built tgf-implicit.so as the host sees it:
 * dlopen, the one exported entry, the table's ABI/name/role, and a create,
 * two steps and a checkpoint through the table alone (so the module carries
 * its CHOLMOD and lattice dependencies itself).
 *   test_tgf_module path/to/tgf-implicit.so */
#include "bct_plugin.h"

#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

static int fail(const char *what, const char *detail)
{
    fprintf(stderr, "FAIL: %s: %s\n", what, detail ? detail : "");
    return 1;
}

static int count_put(void *ctx, const char *name, const void *data, size_t size)
{
    (void)name, (void)data;
    *(size_t *)ctx += size;
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 2)
        return fail("usage", "test_tgf_module path/to/tgf-implicit.so");
    /* RTLD_NODELETE: a library the module pulls in (CHOLMOD's OpenMP/BLAS
     * stack) mallocs 8 bytes in its constructor and keeps the pointer in its
     * own data; unmapping it at dlclose makes LeakSanitizer call that a leak. */
    void *so = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!so)
        return fail("dlopen", dlerror());
    bct_plugin_entry_fn entry = (bct_plugin_entry_fn)dlsym(so, BCT_PLUGIN_ENTRY);
    if (!entry)
        return fail("dlsym " BCT_PLUGIN_ENTRY, dlerror());
    const bct_plugin *pl = entry();
    printf("%s: abi %u name %s role %s version %s\n", argv[1], pl->abi, pl->name, pl->role, pl->version);
    if (pl->abi != BCT_PLUGIN_ABI || strcmp(pl->name, "tgf-implicit") || strcmp(pl->role, "tgf"))
        return fail("table", "abi/name/role");
    if (!pl->create || !pl->step || !pl->save || !pl->load || !pl->destroy)
        return fail("table", "missing operation");
    bct_domain d = {.nx = 20, .ny = 22, .nz = 24, .site_radius_mm = 0.5,
                    .wound_center_mm = {10, 9.5, 9.4}, .wound_radius_mm = 4, .dt_days = 0.5};
    bct_params *p = bct_params_create("module.ini", "tgf", NULL, 0);
    bct_error err = {0};
    void *self = NULL;
    if (pl->create(&d, p, &self, &err))
        return fail("create with defaults", err.msg);
    bct_outputs out = {0};
    bct_inputs in = {.step = 0, .dt_days = 0};
    if (pl->step(self, &in, &out, &err) || out.metric != 0)
        return fail("step 0 (zero initial field)", err.msg);
    in = (bct_inputs){.step = 1, .t_days = 0.5, .dt_days = 0.5};
    if (pl->step(self, &in, &out, &err) || !(out.metric > 0) || out.grid.layout != BCT_GRID_LATTICE ||
        strcmp(out.grid.quantity, "tgf") || out.grid.nx != d.nx)
        return fail("step 1", err.msg);
    size_t bytes = 0;
    bct_state_writer w = {&bytes, count_put};
    if (pl->save(self, &w) || bytes != 12 + (size_t)20 * 22 * 24 * 9)
        return fail("save", "unexpected checkpoint size");
    printf("step 1: max c %.5f, checkpoint %zu bytes\n", out.metric, bytes);
    pl->destroy(self);
    bct_params_destroy(p);
    dlclose(so);
    return 0;
}
