/* run_record.c - record metadata from a run's config (see run_record.h). */
#include "run_record.h"

#include <glib.h>
#include <string.h>

bct_record *bct_run_record_create(const bct_config *c, const char *run_id,
                                  const char *const versions[BCT_NROLES], const char *path,
                                  int force, const bct_grid *const first[BCT_FIELDS], bct_error *err)
{
    bct_record_meta m;
    memset(&m, 0, sizeof m);
    bct_record_meta_from_domain(&m, &c->domain);
    char *text = bct_config_to_text(c); /* effective: file + overrides */
    m.run_id = run_id;
    m.config_text = text;
    m.seed = c->domain.seed;
    for (int r = 0; r < BCT_NROLES; r++)
        if (c->role[r].present) {
            m.plugins[r] = c->role[r].plugin;
            m.plugin_versions[r] = versions && versions[r] ? versions[r] : "";
        }
    for (int f = 0; f < BCT_FIELDS; f++)
        if (first && first[f])
            m.field_raw_units[f] = first[f]->unit_raw;
    bct_record *rec = bct_record_create(path, &m, force, err);
    g_free(text);
    return rec;
}
