/* plugin_load.h - finding and checking a model plugin with libltdl. */
#ifndef BCT_PLUGIN_LOAD_H
#define BCT_PLUGIN_LOAD_H

#include "bct_plugin.h"

typedef struct bct_loaded_plugin {
    const bct_plugin *ops;
    void *handle;               /* lt_dlhandle */
    char  path[1024];           /* the file that was loaded */
} bct_loaded_plugin;

/* Loads NAME.so from $BCT_PLUGIN_PATH (colon-separated), then the plugin
 * directory beside this program (../lib/bct/plugins), the build tree's and
 * the install directory; binds every symbol at once (a missing one is an
 * error naming it); checks the ABI version and,
 * when role is not NULL, the role. On failure returns -1 with a message that
 * names the file and the expected and found values. */
int  bct_plugin_open(const char *name, const char *role, bct_loaded_plugin *lp, bct_error *err);
void bct_plugin_close(bct_loaded_plugin *lp);
/* The search path used, for messages and --help (static buffer). */
const char *bct_plugin_search_path(void);

#endif
