/* replay.h - `bct replay`: the config that plays a record back. */
#ifndef BCT_REPLAY_H
#define BCT_REPLAY_H

#include "bct_plugin.h"

/* Writes to ini_out the config of a replay of record: the recorded run's
 * config with mechanics and tgf replaced by recorded-mechanics/-tgf, and
 * healing by recorded-healing unless swap_healing names a plugin (then that
 * plugin computes; its recorded parameters are kept only when it is the
 * recorded plugin). speed: 0 as fast as possible, else a factor on the
 * recorded wall time. Returns 0 or -1 with err. */
int bct_replay_config(const char *record, const char *swap_healing, double speed,
                      const char *ini_out, bct_error *err);

#endif
