/* bus.h - libbctbus: typed, reliable publish/subscribe over LCM for one
 * process of a run.
 *
 * Why a layer on top of LCM: LCM over UDP multicast is best effort. A message
 * larger than one datagram is lost whole when one fragment is dropped, and a
 * subscription queue that is full drops messages silently. The bus therefore
 *  - cuts every encoded message above chunk_bytes into chunk_t datagrams on
 *    "<channel>.CHUNK", paced, and reassembles them on the other side;
 *  - keeps the last `history` messages per channel it published and answers
 *    resend_t requests (whole message, or only the missing chunks);
 *  - counts seq gaps per (channel, publisher) as losses;
 *  - drops traffic of other run_ids;
 *  - runs lcm_handle in its own thread so the kernel buffer is drained while
 *    the model computes, and publishes heartbeats from that thread.
 * Decoded messages reach the application through a queue (bct_bus_next). */
#ifndef BCT_BUS_H
#define BCT_BUS_H

#include <stdint.h>

#include "bct_plugin.h"
#include "digest.h"
#include "bct_cavity_t.h"
#include "bct_chunk_t.h"
#include "bct_grid3d_t.h"
#include "bct_heartbeat_t.h"
#include "bct_hello_t.h"
#include "bct_resend_t.h"
#include "bct_step_done_t.h"
#include "bct_step_t.h"

/* Logical channels. */
#define BCT_CH_HELLO     "BCT_HELLO"
#define BCT_CH_HEARTBEAT "BCT_HEARTBEAT"
#define BCT_CH_STEP      "BCT_STEP"
#define BCT_CH_DONE      "BCT_DONE"
#define BCT_CH_STRAIN    "BCT_STRAIN"
#define BCT_CH_TGF       "BCT_TGF"
#define BCT_CH_CAVITY    "BCT_CAVITY"
#define BCT_CH_RESEND    "BCT_RESEND"

/* The message types the bus knows. */
typedef enum bct_msg_type {
    BCT_MSG_HELLO, BCT_MSG_HEARTBEAT, BCT_MSG_STEP, BCT_MSG_DONE,
    BCT_MSG_GRID, BCT_MSG_CAVITY, BCT_MSG_RESEND, BCT_MSG_CHUNK, BCT_MSG_NTYPES
} bct_msg_type;

/* One received, decoded message. `msg` points to the lcm-gen struct of the
 * type (bct_grid3d_t * for BCT_MSG_GRID, ...). Owned by the caller of
 * bct_bus_next: free with bct_bus_msg_destroy. */
typedef struct bct_bus_msg {
    bct_msg_type type;
    char         channel[64];
    int64_t      recv_utime;
    void        *msg;
} bct_bus_msg;

typedef struct bct_bus_stats {
    int64_t sent, received, lost, resends_asked, resends_served, rejected;
    int64_t chunks_sent, chunks_received, bytes_sent;
    int64_t partials_dropped;   /* incomplete messages given up to stay within the budget */
} bct_bus_stats;

typedef struct bct_bus_options {
    const char *url;            /* NULL: LCM_DEFAULT_URL, else LCM's default */
    const char *run_id;         /* traffic of other runs is dropped; "*" takes all */
    const char *name;           /* this process, unique in the run */
    const char *role;
    int   history;              /* messages kept per channel for resends (default 8) */
    int   chunk_bytes;          /* payload per chunk datagram (default 60000) */
    int   queue_capacity;       /* LCM subscription queue, messages (default 10000) */
    int   heartbeat_ms;         /* 0 = no heartbeats (default 200 when < 0) */
    int   pace_us;              /* pause every burst of chunks (default 0 = adaptive) */
} bct_bus_options;

typedef struct bct_bus bct_bus;

/* Opens LCM and starts the receive thread. Returns NULL and fills err when
 * LCM cannot be opened. Caller owns: free with bct_bus_destroy. */
bct_bus *bct_bus_create(const bct_bus_options *opt, bct_error *err);
void     bct_bus_destroy(bct_bus *bus);

/* Delivers messages of `type` on `channel` to the queue. */
int bct_bus_subscribe(bct_bus *bus, const char *channel, bct_msg_type type);

/* Publishing sets run_id and seq, encodes, and sends (chunked when large).
 * The message is not kept by reference. Returns 0 or -1. */
int bct_bus_publish_hello(bct_bus *bus, bct_hello_t *m);
int bct_bus_publish_step(bct_bus *bus, bct_step_t *m);
int bct_bus_publish_done(bct_bus *bus, bct_step_done_t *m);
int bct_bus_publish_grid(bct_bus *bus, const char *channel, bct_grid3d_t *m);
int bct_bus_publish_cavity(bct_bus *bus, bct_cavity_t *m);

/* Next decoded message, waiting at most timeout_ms (0 = poll). NULL on
 * timeout. Caller owns the result. */
bct_bus_msg *bct_bus_next(bct_bus *bus, int timeout_ms);
void         bct_bus_msg_destroy(bct_bus_msg *m);

/* Asks the publishers of `channel` to send the message of `step` again;
 * chunks already received are named so only the missing ones come back. */
int bct_bus_request(bct_bus *bus, const char *channel, int32_t step);

/* Monotonic time (bct_now_us) at which a hello, heartbeat or done of the
 * process `name` last arrived, 0 if never. Kept by the receive thread. */
int64_t bct_bus_last_seen(bct_bus *bus, const char *name);

/* The last finished step and last step wall time, sent in heartbeats. */
void bct_bus_set_progress(bct_bus *bus, int32_t step, double wall_s);
void bct_bus_stats_get(bct_bus *bus, bct_bus_stats *s);
/* Counts a message the application refused after decoding (a grid or a
 * cavity that does not fit the lattice, a step outside the run) with the
 * bus' own rejections, which heartbeats report. */
void bct_bus_count_rejected(bct_bus *bus);
const char *bct_bus_name(const bct_bus *bus);
const char *bct_bus_run_id(const bct_bus *bus);

/* Microseconds on a monotonic clock / since the epoch. */
int64_t bct_now_us(void);
int64_t bct_wall_us(void);

#endif
