/* proc.h - what every bct process shares: command-line basics, the bus
 * options taken from the config, liveness tracking of peers. */
#ifndef BCT_PROC_H
#define BCT_PROC_H

#include "bus.h"
#include "config.h"

/* Bus options of a process named name with role, from the config's [bus]. */
void bct_proc_bus_options(const bct_config *c, const char *run_id, const char *name,
                          const char *role, bct_bus_options *o);

/* Set by SIGINT/SIGTERM handlers installed with bct_proc_signals. */
extern volatile int bct_proc_stop;
void bct_proc_signals(void);

/* Publishes hello for this process. */
void bct_proc_hello(bct_bus *bus, const char *role, const char *plugin, const char *version,
                    int32_t last_step);

#endif
