/* plugin_load.c - finding a plugin, loading it with libltdl (every symbol
 * bound at load), and checking its ABI and role. */
#include "plugin_load.h"

#include <dlfcn.h>
#include <ltdl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef BCT_BUILD_PLUGIN_DIR
#define BCT_BUILD_PLUGIN_DIR ""
#endif
#ifndef BCT_INSTALL_PLUGIN_DIR
#define BCT_INSTALL_PLUGIN_DIR "/usr/local/lib/bct/plugins"
#endif

#ifndef BCT_PLUGIN_SUBDIR
#define BCT_PLUGIN_SUBDIR "lib/bct/plugins"
#endif

/* DIR/../lib/bct/plugins for the directory of this program: bin/ and the
 * plugin directory are siblings in the build tree and in an install, so an
 * installed bct finds its own plugins wherever it was installed. */
static void exe_plugin_dir(char *buf, size_t n)
{
    char exe[2048];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    buf[0] = 0;
    if (len <= 0)
        return;
    exe[len] = 0;
    char *slash = strrchr(exe, '/');
    if (slash) {
        *slash = 0;
        snprintf(buf, n, "%s/../%s", exe, BCT_PLUGIN_SUBDIR);
    }
}

const char *bct_plugin_search_path(void)
{
    static char path[8192];
    char mine[2200];
    const char *env = getenv("BCT_PLUGIN_PATH");
    exe_plugin_dir(mine, sizeof mine);
    snprintf(path, sizeof path, "%s%s%s%s%s:%s", env ? env : "", env && *env ? ":" : "", mine,
             *mine ? ":" : "", BCT_BUILD_PLUGIN_DIR, BCT_INSTALL_PLUGIN_DIR);
    return path;
}

/* The first DIR/NAME.so on the search path, into buf; -1 if none. */
static int find_plugin_file(const char *name, char *buf, size_t n)
{
    char *dirs = strdup(bct_plugin_search_path()), *save = NULL;
    int rc = -1;
    for (char *d = strtok_r(dirs, ":", &save); d && rc; d = strtok_r(NULL, ":", &save)) {
        snprintf(buf, n, "%s/%s.so", d, name);
        if (access(buf, F_OK) == 0)
            rc = 0;
    }
    free(dirs);
    return rc;
}

/* Binds every symbol of the file now (RTLD_NOW), so that a plugin with an
 * undefined symbol fails here, in `bct check` and at start-up, with the
 * symbol's name, rather than when step 40 first calls it. libltdl binds
 * lazily and has no option for it; the object stays mapped and fully bound
 * for the lt_dlopen that follows, which then only takes a reference. */
static int bind_now(const char *path, void **pre, bct_error *err)
{
    dlerror();
    *pre = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!*pre)
        return bct_error_set(err, "%s: cannot be loaded: %s", path, dlerror());
    return 0;
}

int bct_plugin_open(const char *name, const char *role, bct_loaded_plugin *lp, bct_error *err)
{
    memset(lp, 0, sizeof *lp);
    if (!name || !*name || strchr(name, '/'))
        return bct_error_set(err, "plugin name '%s' is not a plain name (no '/')", name ? name : "");
    char file[sizeof lp->path];
    if (find_plugin_file(name, file, sizeof file))
        return bct_error_set(err, "plugin '%s': no %s.so found on %s (set BCT_PLUGIN_PATH)", name, name,
                             bct_plugin_search_path());
    void *pre;
    if (bind_now(file, &pre, err))
        return -1;
    if (lt_dlinit() != 0) {
        dlclose(pre);
        return bct_error_set(err, "libltdl: %s", lt_dlerror());
    }
    lt_dlhandle h = lt_dlopen(file);
    dlclose(pre);
    if (!h) {
        bct_error_set(err, "%s: %s", file, lt_dlerror());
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
