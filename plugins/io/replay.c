/* replay.c - building the config of a replay from a record (see replay.h). */
#include "replay.h"

#include <glib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "record.h"

static void play_role(GKeyFile *kf, const char *role, const char *plugin, const char *record,
                      double speed)
{
    gchar *every = g_key_file_get_value(kf, role, "every", NULL);
    char sp[32];
    g_key_file_remove_group(kf, role, NULL);
    g_key_file_set_value(kf, role, "plugin", plugin);
    g_key_file_set_value(kf, role, "record", record);
    snprintf(sp, sizeof sp, "%g", speed);
    g_key_file_set_value(kf, role, "speed", sp);
    if (every)
        g_key_file_set_value(kf, role, "every", every);
    g_free(every);
}

char *bct_replay_config(const char *record, const char *swap_healing, double speed, bct_error *err)
{
    bct_record_reader *rd = bct_record_open(record, err);
    if (!rd)
        return NULL;
    const bct_record_meta *m = bct_record_reader_meta(rd);
    size_t nrows;
    const bct_record_row *rows = bct_record_reader_rows(rd, &nrows);
    GKeyFile *kf = g_key_file_new();
    GError *ge = NULL;
    char *text = NULL;
    if (!m->config_text || !g_key_file_load_from_data(kf, m->config_text, (gsize)-1, G_KEY_FILE_NONE, &ge)) {
        bct_error_set(err, "%s: the recorded config cannot be read: %s", record,
                      ge ? ge->message : "no config attribute");
        goto done;
    }
    /* step 0 is the initial state: a replay of it alone would be a run of
     * max_steps = 0, which the config refuses */
    if (nrows == 0 || rows[nrows - 1].step < 1) {
        bct_error_set(err, "%s: the record holds no step after the initial state to replay", record);
        goto done;
    }
    if (g_key_file_has_group(kf, "mechanics"))
        play_role(kf, "mechanics", "recorded-mechanics", record, speed);
    if (g_key_file_has_group(kf, "tgf"))
        play_role(kf, "tgf", "recorded-tgf", record, speed);
    gchar *recorded = g_key_file_get_value(kf, "healing", "plugin", NULL);
    if (!swap_healing) {
        char steps[32];
        play_role(kf, "healing", "recorded-healing", record, speed);
        snprintf(steps, sizeof steps, "%d", rows[nrows - 1].step);
        g_key_file_set_value(kf, "run", "max_steps", steps); /* the record's end */
    } else if (!recorded || strcmp(recorded, swap_healing) != 0) {
        g_key_file_remove_group(kf, "healing", NULL);
        g_key_file_set_value(kf, "healing", "plugin", swap_healing);
    }
    g_free(recorded);
    gchar *name = g_key_file_get_value(kf, "run", "name", NULL);
    char *newname = g_strdup_printf("%s-replay", name ? name : "run");
    g_key_file_set_value(kf, "run", "name", newname);
    g_free(name);
    g_free(newname);
    gchar *data = g_key_file_to_data(kf, NULL, NULL);
    text = data ? strdup(data) : NULL;
    g_free(data);
    if (!text)
        bct_error_set(err, "%s: out of memory for the replay config", record);
done:
    if (ge)
        g_error_free(ge);
    g_key_file_free(kf);
    bct_record_reader_close(rd);
    return text;
}
