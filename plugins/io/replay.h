/* replay.h - `bct replay`: the config that plays a record back. */
#ifndef BCT_REPLAY_H
#define BCT_REPLAY_H

#include "bct_plugin.h"

/* The config text of a replay of record: the recorded run's
 * config with mechanics and tgf replaced by recorded-mechanics/-tgf, and
 * healing by recorded-healing unless swap_healing names a plugin (then that
 * plugin computes; its recorded parameters are kept only when it is the
 * recorded plugin). speed: 0 as fast as possible, else a factor on the
 * recorded wall time. Returns the text (caller frees it), or NULL with err.
 * Nothing is written: the launcher writes it as the new run's NAME-ID.ini,
 * in the output directory, once it holds the run's lock. */
char *bct_replay_config(const char *record, const char *swap_healing, double speed, bct_error *err);

#endif
