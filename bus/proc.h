/* proc.h - what every bct process shares: command-line basics, the bus
 * options taken from the config, liveness tracking of peers. */
#ifndef BCT_PROC_H
#define BCT_PROC_H

#include <stdio.h>

#include "bus.h"
#include "config.h"

/* Bus options of a process named name with role, from the config's [bus]. */
void bct_proc_bus_options(const bct_config *c, const char *run_id, const char *name,
                          const char *role, bct_bus_options *o);

/* The command line every bct process accepts:
 *   --config FILE [--set section.key=value]... --run-id ID
 *   [--role ROLE] [--name NAME] [--out FILE] [--force] [--quiet]
 *   [--checkpoint-dir DIR] [--restore] [--resume-from STEP] [--help] */
typedef struct bct_proc_args {
    const char *config, *run_id, *role, *name, *out, *checkpoint_dir;
    const char *sets[64];
    int nsets, force, quiet, restore;
    int32_t resume_from;        /* --resume-from STEP: roll back to it first, -1 none */
} bct_proc_args;

/* Parses argv (cli_opts.h: --opt=value too); --help calls usage(stdout) and
 * --version prints the version, then exit 0. Returns -1 (after a message and
 * usage(stderr)) on an unknown option or when --config/--run-id lack. */
int bct_proc_parse(int argc, char **argv, bct_proc_args *a, void (*usage)(FILE *));
/* Loads a->config with a->sets; NULL after printing the error as prog. */
bct_config *bct_proc_config(const char *prog, const bct_proc_args *a);

/* Set by SIGINT/SIGTERM/SIGHUP handlers installed with bct_proc_signals. */
extern volatile int bct_proc_stop;
void bct_proc_signals(void);

/* The data inputs a step waits for, in the component and the logger alike:
 * their channels, the role that produces each, and the input a message is. */
enum { BCT_IN_STRAIN, BCT_IN_TGF, BCT_IN_CAVITY, BCT_NIN };
extern const char *const bct_in_channel[BCT_NIN];
extern const int bct_in_producer[BCT_NIN];
int bct_in_of_msg(const bct_bus_msg *m);      /* a grid or cavity message */

/* Resends of an input its producer has reported done. The producer
 * published the input before its DONE and the bus delivers in order, so the
 * input is lost: ask at once, then every BCT_RESEND_RETRY_US while the
 * resend may be lost too (a fixed 300 ms wait before each request made 5%
 * datagram loss cost 8x the run time); give up after BCT_RESEND_MAX
 * requests (6 s) rather than compute on missing data. */
#define BCT_RESEND_RETRY_US 30000
#define BCT_RESEND_MAX 200
typedef struct bct_resend {
    int64_t last_us;             /* of the last request, 0 = none yet */
    int requests;                /* for the pending step */
} bct_resend;
/* A new pending step: no requests yet. */
void bct_resend_reset(bct_resend *r);
/* Asks for input ch of step when a request is due. 0 when asked or not yet
 * due; -1 when BCT_RESEND_MAX requests went unanswered, with msg ("input
 * CHANNEL of step N still missing after 200 resend requests"). */
int bct_resend_ask(bct_bus *bus, bct_resend *r, int ch, int32_t step, char *msg, size_t n);

/* Publishes hello for this process. */
void bct_proc_hello(bct_bus *bus, const char *role, const char *plugin, const char *version,
                    int32_t last_step);

#endif
