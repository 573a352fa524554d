/* plugin_load.c - libltdl loading of plugins with ABI and role checks. */
#include "plugin_load.h"

#include <ltdl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef BCT_BUILD_PLUGIN_DIR
#define BCT_BUILD_PLUGIN_DIR ""
#endif
#ifndef BCT_INSTALL_PLUGIN_DIR
#define BCT_INSTALL_PLUGIN_DIR "/usr/local/lib/bct/plugins"
#endif

const char *bct_plugin_search_path(void)
{
    static char path[4096];
    const char *env = getenv("BCT_PLUGIN_PATH");
    snprintf(path, sizeof path, "%s%s%s:%s", env ? env : "", env && *env ? ":" : "",
             BCT_BUILD_PLUGIN_DIR, BCT_INSTALL_PLUGIN_DIR);
    return path;
}

int bct_plugin_open(const char *name, const char *role, bct_loaded_plugin *lp, bct_error *err)
{
    memset(lp, 0, sizeof *lp);
    if (!name || !*name || strchr(name, '/'))
        return bct_error_set(err, "plugin name '%s' is not a plain name (no '/')", name ? name : "");
    if (lt_dlinit() != 0)
        return bct_error_set(err, "libltdl: %s", lt_dlerror());
    lt_dlsetsearchpath(bct_plugin_search_path());
    lt_dlhandle h = lt_dlopenext(name);
    if (!h) {
        bct_error_set(err, "plugin '%s': no %s.so found on %s (set BCT_PLUGIN_PATH): %s", name, name,
                      bct_plugin_search_path(), lt_dlerror());
        lt_dlexit();
        return -1;
    }
    const lt_dlinfo *info = lt_dlgetinfo(h);
    snprintf(lp->path, sizeof lp->path, "%s", info && info->filename ? info->filename : name);
    bct_plugin_entry_fn entry = (bct_plugin_entry_fn)lt_dlsym(h, BCT_PLUGIN_ENTRY);
    const bct_plugin *ops = entry ? entry() : NULL;
    int rc = 0;
    if (!entry)
        rc = bct_error_set(err, "%s: not a bct plugin: no symbol %s()", lp->path, BCT_PLUGIN_ENTRY);
    else if (!ops)
        rc = bct_error_set(err, "%s: %s() returned NULL", lp->path, BCT_PLUGIN_ENTRY);
    else if (ops->abi != BCT_PLUGIN_ABI)
        rc = bct_error_set(err, "%s: plugin ABI %u, expected %d (rebuild the plugin against this bct)",
                           lp->path, ops->abi, BCT_PLUGIN_ABI);
    else if (role && (!ops->role || strcmp(ops->role, role) != 0))
        rc = bct_error_set(err, "%s: plugin '%s' has role '%s', expected '%s'", lp->path,
                           ops->name ? ops->name : name, ops->role ? ops->role : "(none)", role);
    else if (!ops->create || !ops->step || !ops->destroy)
        rc = bct_error_set(err, "%s: plugin '%s' lacks create, step or destroy", lp->path, name);
    if (rc) {
        lt_dlclose(h);
        lt_dlexit();
        return rc;
    }
    /* Resident: never unmapped, so libraries the model pulls in (OpenMP,
     * BLAS) keep their state to exit and sanitizer reports keep symbols. */
    lt_dlmakeresident(h);
    lp->ops = ops;
    lp->handle = h;
    return 0;
}

void bct_plugin_close(bct_loaded_plugin *lp)
{
    if (lp && lp->handle) {
        lt_dlclose(lp->handle);
        lt_dlexit();
        lp->handle = NULL;
        lp->ops = NULL;
    }
}
