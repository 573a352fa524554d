/* bus.c - libbctbus: LCM publish/subscribe with chunking, resend history,
 * loss counting, run_id filtering, a receive thread and heartbeats. */
#include "bus.h"

#include <glib.h>
#include <lcm/lcm.h>
#include <malloc.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define MAX_SUBS      32
#define MAX_HIST_CH   8
#define MAX_PARTIAL   16
/* The largest message the bus reassembles, and what all partial messages
 * together may hold: a forged stream of first chunks, each declaring the
 * largest size, must not reserve MAX_PARTIAL of them (8 GiB). */
#define MAX_MESSAGE_BYTES   (512 * 1024 * 1024)
#define MAX_PARTIAL_BYTES   (1024LL * 1024 * 1024)
#define MAX_SEQ_KEYS  64
/* A seq jump larger than this is not believed (forged): not counted as loss. */
#define MAX_SEQ_GAP   (1LL << 30)
/* Messages up to this size go out as one LCM message: one datagram. */
#define SMALL_BYTES   60000

/* Every lcm-gen struct of msgtypes/ starts with these three fields. */
typedef struct msg_head {
    char   *run_id;
    int32_t step;
    int64_t seq;
} msg_head;

typedef struct sub {
    char channel[64];
    bct_msg_type type;
} sub;

/* One message this process published, kept to answer resend requests. */
typedef struct hist_entry {
    int32_t step;
    int64_t msg_seq;
    uint8_t *buf;
    int len;
} hist_entry;

typedef struct hist_channel {
    char channel[64];
    int next;
    hist_entry *e;              /* history entries, ring */
} hist_channel;

/* This process' seq counter of one channel: consecutive numbers per
 * (channel, publisher), so a receiver sees a gap only for a lost message. */
typedef struct seq_counter {
    char channel[80];
    int64_t next;
} seq_counter;

/* A large message being reassembled from chunks. */
typedef struct partial {
    int used;
    char publisher[64], channel[64];
    int64_t msg_seq;
    int32_t step, count, total, have;
    uint8_t *buf, *got;
    int64_t last_us;
} partial;

typedef struct seq_key {
    char key[128];
    int64_t last;
} seq_key;

/* When a process was last heard from, kept by the receive thread so that a
 * long computation in the main thread does not make peers look silent. */
typedef struct seen {
    char name[64];
    int64_t us;
} seen;

struct bct_bus {
    lcm_t *lcm;
    char *run_id, *name, *role;
    bct_bus_options opt;
    pthread_t thread;
    int stop;
    pthread_mutex_t mu;         /* guards everything below and publishing */
    GAsyncQueue *queue;
    sub subs[MAX_SUBS];
    int nsubs;
    hist_channel hist[MAX_HIST_CH];
    partial part[MAX_PARTIAL];
    seq_key seqs[MAX_SEQ_KEYS];
    int nseqs;
    seen seen[MAX_SEQ_KEYS];
    int nseen;
    seq_counter counters[MAX_SEQ_KEYS];
    int ncounters;
    int64_t next_seq;
    int32_t progress_step;
    double progress_wall;
    bct_bus_stats st;
    int64_t last_hb_us;
};

/* ---- small helpers ----------------------------------------------------- */

int64_t bct_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t bct_wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void copy_str(char *dst, size_t n, const char *src)
{
    snprintf(dst, n, "%s", src ? src : "");
}

/* ---- codecs: one switch instead of casting lcm-gen's function pointers -- */

static size_t type_size(bct_msg_type t)
{
    switch (t) {
    case BCT_MSG_HELLO: return sizeof(bct_hello_t);
    case BCT_MSG_HEARTBEAT: return sizeof(bct_heartbeat_t);
    case BCT_MSG_STEP: return sizeof(bct_step_t);
    case BCT_MSG_DONE: return sizeof(bct_step_done_t);
    case BCT_MSG_GRID: return sizeof(bct_grid3d_t);
    case BCT_MSG_CAVITY: return sizeof(bct_cavity_t);
    case BCT_MSG_RESEND: return sizeof(bct_resend_t);
    case BCT_MSG_CHUNK: return sizeof(bct_chunk_t);
    default: return 0;
    }
}

static int encoded_size(bct_msg_type t, const void *m)
{
    switch (t) {
    case BCT_MSG_HELLO: return bct_hello_t_encoded_size(m);
    case BCT_MSG_HEARTBEAT: return bct_heartbeat_t_encoded_size(m);
    case BCT_MSG_STEP: return bct_step_t_encoded_size(m);
    case BCT_MSG_DONE: return bct_step_done_t_encoded_size(m);
    case BCT_MSG_GRID: return bct_grid3d_t_encoded_size(m);
    case BCT_MSG_CAVITY: return bct_cavity_t_encoded_size(m);
    case BCT_MSG_RESEND: return bct_resend_t_encoded_size(m);
    case BCT_MSG_CHUNK: return bct_chunk_t_encoded_size(m);
    default: return -1;
    }
}

static int encode(bct_msg_type t, void *buf, int len, const void *m)
{
    switch (t) {
    case BCT_MSG_HELLO: return bct_hello_t_encode(buf, 0, len, m);
    case BCT_MSG_HEARTBEAT: return bct_heartbeat_t_encode(buf, 0, len, m);
    case BCT_MSG_STEP: return bct_step_t_encode(buf, 0, len, m);
    case BCT_MSG_DONE: return bct_step_done_t_encode(buf, 0, len, m);
    case BCT_MSG_GRID: return bct_grid3d_t_encode(buf, 0, len, m);
    case BCT_MSG_CAVITY: return bct_cavity_t_encode(buf, 0, len, m);
    case BCT_MSG_RESEND: return bct_resend_t_encode(buf, 0, len, m);
    case BCT_MSG_CHUNK: return bct_chunk_t_encode(buf, 0, len, m);
    default: return -1;
    }
}

/* The encoded field layout of each type, in the order of the msgtypes .lcm files:
 * s string (int32 length with its NUL, then the bytes), 1/4/8 a scalar of
 * that many bytes, n an int32 count that sizes the arrays after it, a an
 * array of count 4-byte elements, d of count 8-byte elements, b an array of
 * count bytes. */
static const char *wire_layout(bct_msg_type t)
{
    switch (t) {
    case BCT_MSG_HELLO: return "s48ssss4s";
    case BCT_MSG_HEARTBEAT: return "s48ss4s88888888";
    case BCT_MSG_STEP: return "s481884444s";
    case BCT_MSG_DONE: return "s48ss1s88818";
    case BCT_MSG_GRID: return "s48ss14448888884448snandna"; /* values, outcome, skin */
    case BCT_MSG_CAVITY: return "s484448888888888881naaa";
    case BCT_MSG_RESEND: return "s48sss8na";
    case BCT_MSG_CHUNK: return "s48ss8444nb";
    default: return NULL;
    }
}

static int32_t wire_i32(const uint8_t *p)
{
    return (int32_t)((uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]);
}

/* Walks an encoded message before lcm-gen's decoder sees it. LCM 1.3.1's
 * decoders trust every length in the buffer: a negative string length or
 * array count reaches memcpy as a huge size, a count of 2^30 overflows
 * `4 * n` in an int and reads past the buffer, a huge one is malloc'ed
 * before it is checked, a string need not end in NUL, and a failed decode
 * leaks what it allocated (all found by bench/fuzz/fuzz_msg). Accepts only
 * a buffer whose lengths fit the bytes it has, with NUL-terminated strings,
 * consumed exactly. Returns NULL, or why the buffer is refused. */
static const char *wire_check(bct_msg_type t, const uint8_t *buf, int len)
{
    const char *f = wire_layout(t);
    int64_t pos = 8, count = 0; /* after the 8-byte type fingerprint */
    if (!f || len < 8)
        return "shorter than a type fingerprint";
    for (; *f; f++) {
        int64_t need = *f == 's' || *f == 'n' ? 4 : *f == 'a' ? 4 * count : *f == 'd' ? 8 * count
                     : *f == 'b' ? count : *f - '0';
        if (need > len - pos)
            return *f == 'a' || *f == 'd' || *f == 'b' ? "array count larger than the message" : "truncated";
        if (*f == 's') {
            int32_t n = wire_i32(buf + pos);
            pos += 4;
            if (n < 1 || n > len - pos || buf[pos + n - 1] != 0)
                return "string length outside the message or no NUL";
            pos += n;
            continue;
        }
        if (*f == 'n' && (count = wire_i32(buf + pos)) < 0)
            return "negative array count";
        /* lcm-gen memcpy's a byte array into malloc(0) = NULL (UBSan). A
         * chunk without bytes is never sent. */
        if (*f == 'n' && f[1] == 'b' && count == 0)
            return "empty byte array";
        pos += need;
    }
    return pos == len ? NULL : "bytes after the last field";
}

/* Decodes buf into m; -1 with *why set when the buffer is malformed. */
static int decode(bct_msg_type t, const void *buf, int len, void *m, const char **why)
{
    if ((*why = wire_check(t, buf, len)))
        return -1;
    *why = "wrong type fingerprint";
    switch (t) {
    case BCT_MSG_HELLO: return bct_hello_t_decode(buf, 0, len, m);
    case BCT_MSG_HEARTBEAT: return bct_heartbeat_t_decode(buf, 0, len, m);
    case BCT_MSG_STEP: return bct_step_t_decode(buf, 0, len, m);
    case BCT_MSG_DONE: return bct_step_done_t_decode(buf, 0, len, m);
    case BCT_MSG_GRID: return bct_grid3d_t_decode(buf, 0, len, m);
    case BCT_MSG_CAVITY: return bct_cavity_t_decode(buf, 0, len, m);
    case BCT_MSG_RESEND: return bct_resend_t_decode(buf, 0, len, m);
    case BCT_MSG_CHUNK: return bct_chunk_t_decode(buf, 0, len, m);
    default: return -1;
    }
}

static void decode_cleanup(bct_msg_type t, void *m)
{
    switch (t) {
    case BCT_MSG_HELLO: bct_hello_t_decode_cleanup(m); break;
    case BCT_MSG_HEARTBEAT: bct_heartbeat_t_decode_cleanup(m); break;
    case BCT_MSG_STEP: bct_step_t_decode_cleanup(m); break;
    case BCT_MSG_DONE: bct_step_done_t_decode_cleanup(m); break;
    case BCT_MSG_GRID: bct_grid3d_t_decode_cleanup(m); break;
    case BCT_MSG_CAVITY: bct_cavity_t_decode_cleanup(m); break;
    case BCT_MSG_RESEND: bct_resend_t_decode_cleanup(m); break;
    case BCT_MSG_CHUNK: bct_chunk_t_decode_cleanup(m); break;
    default: break;
    }
}

/* Encodes m into a new buffer (caller frees); *len gets its size. */
static uint8_t *encode_alloc(bct_msg_type t, const void *m, int *len)
{
    int n = encoded_size(t, m);
    uint8_t *buf = n > 0 ? malloc((size_t)n) : NULL;
    if (!buf)
        return NULL;
    if (encode(t, buf, n, m) != n) {
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}

/* ---- loss counting ------------------------------------------------------ */

/* Counts a gap in seq on one (channel, publisher) as losses. Older seqs are
 * resends or duplicates and do not count. Called with mu held. */
static void note_seq(bct_bus *bus, const char *channel, const char *publisher, int64_t seq)
{
    char key[128];
    snprintf(key, sizeof key, "%s|%s", channel, publisher ? publisher : "");
    for (int i = 0; i < bus->nseqs; i++)
        if (strcmp(bus->seqs[i].key, key) == 0) {
            /* Unsigned: a forged seq near INT64_MAX or MIN must not overflow. */
            uint64_t gap = (uint64_t)seq - (uint64_t)bus->seqs[i].last - 1;
            if (seq > bus->seqs[i].last && gap <= MAX_SEQ_GAP) {
                bus->st.lost += (int64_t)gap;
                bus->seqs[i].last = seq;
            }
            return;
        }
    if (bus->nseqs < MAX_SEQ_KEYS) {
        copy_str(bus->seqs[bus->nseqs].key, sizeof key, key);
        bus->seqs[bus->nseqs++].last = seq;
    }
}

static void note_seen(bct_bus *bus, const char *name)
{
    if (!name || !*name)
        return;
    for (int i = 0; i < bus->nseen; i++)
        if (strcmp(bus->seen[i].name, name) == 0) {
            bus->seen[i].us = bct_now_us();
            return;
        }
    if (bus->nseen < MAX_SEQ_KEYS) {
        copy_str(bus->seen[bus->nseen].name, sizeof bus->seen[0].name, name);
        bus->seen[bus->nseen++].us = bct_now_us();
    }
}

int64_t bct_bus_last_seen(bct_bus *bus, const char *name)
{
    int64_t us = 0;
    pthread_mutex_lock(&bus->mu);
    for (int i = 0; i < bus->nseen; i++)
        if (strcmp(bus->seen[i].name, name) == 0)
            us = bus->seen[i].us;
    pthread_mutex_unlock(&bus->mu);
    return us;
}

/* Next seq of channel for this publisher. Called with mu held. */
static int64_t next_seq(bct_bus *bus, const char *channel)
{
    for (int i = 0; i < bus->ncounters; i++)
        if (strcmp(bus->counters[i].channel, channel) == 0)
            return bus->counters[i].next++;
    if (bus->ncounters == MAX_SEQ_KEYS)
        return bus->next_seq++;
    copy_str(bus->counters[bus->ncounters].channel, sizeof bus->counters[0].channel, channel);
    bus->counters[bus->ncounters].next = 1;
    return bus->counters[bus->ncounters++].next - 1;
}

/* ---- sending ------------------------------------------------------------ */

static hist_channel *history_of(bct_bus *bus, const char *channel)
{
    for (int i = 0; i < MAX_HIST_CH; i++)
        if (bus->hist[i].e && strcmp(bus->hist[i].channel, channel) == 0)
            return &bus->hist[i];
    for (int i = 0; i < MAX_HIST_CH; i++)
        if (!bus->hist[i].e) {
            copy_str(bus->hist[i].channel, sizeof bus->hist[i].channel, channel);
            bus->hist[i].e = calloc((size_t)bus->opt.history, sizeof(hist_entry));
            return bus->hist[i].e ? &bus->hist[i] : NULL;
        }
    return NULL;
}

/* Keeps buf (takes ownership) as the newest message of channel. */
static void history_put(bct_bus *bus, const char *channel, int32_t step, int64_t msg_seq,
                        uint8_t *buf, int len)
{
    hist_channel *h = history_of(bus, channel);
    if (!h) {
        free(buf);
        return;
    }
    hist_entry *e = &h->e[h->next];
    free(e->buf);
    *e = (hist_entry){step, msg_seq, buf, len};
    h->next = (h->next + 1) % bus->opt.history;
}

static void publish_raw(bct_bus *bus, const char *channel, const void *buf, int len)
{
    if (lcm_publish(bus->lcm, channel, buf, (unsigned)len) == 0) {
        bus->st.sent++;
        bus->st.bytes_sent += len;
    }
}

/* Sends chunk `index` of a large message; chunk seq comes from the bus'
 * counter so receivers can count lost chunk datagrams too. */
static void send_chunk(bct_bus *bus, const char *channel, int32_t step, int64_t msg_seq,
                       const uint8_t *buf, int len, int index)
{
    int cb = bus->opt.chunk_bytes;
    int count = (len + cb - 1) / cb;
    int off = index * cb;
    int size = len - off < cb ? len - off : cb;
    char chunk_channel[80];
    snprintf(chunk_channel, sizeof chunk_channel, "%s.CHUNK", channel);
    bct_chunk_t c = {
        .run_id = bus->run_id, .step = step, .seq = next_seq(bus, chunk_channel),
        .publisher = bus->name, .channel = (char *)channel, .msg_seq = msg_seq,
        .total_size = len, .index = index, .count = count, .size = size,
        .data = (uint8_t *)buf + off,
    };
    int n;
    uint8_t *enc = encode_alloc(BCT_MSG_CHUNK, &c, &n);
    if (!enc)
        return;
    publish_raw(bus, chunk_channel, enc, n);
    bus->st.chunks_sent++;
    free(enc);
}

/* Paces a burst of chunks: the receiver's socket buffer (recv_buf_size)
 * holds a few MB; a short pause every 32 chunks lets its thread drain it. */
static void pace(bct_bus *bus, int sent)
{
    if (bus->opt.pace_us > 0 && sent % 32 == 31)
        usleep((useconds_t)bus->opt.pace_us);
}

static void send_encoded(bct_bus *bus, const char *channel, int32_t step, int64_t msg_seq,
                         const uint8_t *buf, int len)
{
    if (len <= SMALL_BYTES) {
        publish_raw(bus, channel, buf, len);
        return;
    }
    int count = (len + bus->opt.chunk_bytes - 1) / bus->opt.chunk_bytes;
    for (int i = 0; i < count; i++) {
        send_chunk(bus, channel, step, msg_seq, buf, len, i);
        pace(bus, i);
    }
}

/* Fills the common head, encodes, sends and keeps it in the history. */
static int publish_typed(bct_bus *bus, const char *channel, bct_msg_type t, void *m, int keep)
{
    msg_head *h = m;
    pthread_mutex_lock(&bus->mu);
    h->run_id = bus->run_id;
    h->seq = next_seq(bus, channel);
    int len;
    uint8_t *buf = encode_alloc(t, m, &len);
    if (!buf) {
        pthread_mutex_unlock(&bus->mu);
        return -1;
    }
    send_encoded(bus, channel, h->step, h->seq, buf, len);
    if (keep)
        history_put(bus, channel, h->step, h->seq, buf, len);
    else
        free(buf);
    pthread_mutex_unlock(&bus->mu);
    return 0;
}

int bct_bus_publish_hello(bct_bus *bus, bct_hello_t *m) { return publish_typed(bus, BCT_CH_HELLO, BCT_MSG_HELLO, m, 0); }
int bct_bus_publish_step(bct_bus *bus, bct_step_t *m) { return publish_typed(bus, BCT_CH_STEP, BCT_MSG_STEP, m, 1); }
int bct_bus_publish_done(bct_bus *bus, bct_step_done_t *m) { return publish_typed(bus, BCT_CH_DONE, BCT_MSG_DONE, m, 1); }
int bct_bus_publish_cavity(bct_bus *bus, bct_cavity_t *m) { return publish_typed(bus, BCT_CH_CAVITY, BCT_MSG_CAVITY, m, 1); }
int bct_bus_publish_grid(bct_bus *bus, const char *channel, bct_grid3d_t *m)
{
    return publish_typed(bus, channel, BCT_MSG_GRID, m, 1);
}

/* ---- answering resends --------------------------------------------------- */

static void serve_resend(bct_bus *bus, const bct_resend_t *r)
{
    if (r->publisher[0] && strcmp(r->publisher, bus->name) != 0)
        return;
    hist_channel *h = NULL;
    for (int i = 0; i < MAX_HIST_CH; i++)
        if (bus->hist[i].e && strcmp(bus->hist[i].channel, r->channel) == 0)
            h = &bus->hist[i];
    if (!h)
        return;
    /* Newest entry of that step (or that msg_seq). */
    hist_entry *best = NULL;
    for (int i = 0; i < bus->opt.history; i++) {
        hist_entry *e = &h->e[i];
        if (!e->buf)
            continue;
        int match = r->msg_seq >= 0 ? e->msg_seq == r->msg_seq : e->step == r->step;
        if (match && (!best || e->msg_seq > best->msg_seq))
            best = e;
    }
    if (!best)
        return;
    bus->st.resends_served++;
    if (r->nmissing > 0 && best->len > SMALL_BYTES) {
        int count = (best->len + bus->opt.chunk_bytes - 1) / bus->opt.chunk_bytes;
        for (int i = 0; i < r->nmissing; i++)
            if (r->missing[i] >= 0 && r->missing[i] < count) {
                send_chunk(bus, r->channel, best->step, best->msg_seq, best->buf, best->len,
                           r->missing[i]);
                pace(bus, i);
            }
        return;
    }
    send_encoded(bus, r->channel, best->step, best->msg_seq, best->buf, best->len);
}

/* ---- receiving ------------------------------------------------------------ */

static int sub_type(bct_bus *bus, const char *channel, bct_msg_type *t)
{
    for (int i = 0; i < bus->nsubs; i++)
        if (strcmp(bus->subs[i].channel, channel) == 0) {
            *t = bus->subs[i].type;
            return 0;
        }
    return -1;
}

/* Name of the publisher if the type carries one, for loss bookkeeping. */
static const char *publisher_of(bct_msg_type t, const void *m)
{
    switch (t) {
    case BCT_MSG_HELLO: return ((const bct_hello_t *)m)->name;
    case BCT_MSG_HEARTBEAT: return ((const bct_heartbeat_t *)m)->name;
    case BCT_MSG_DONE: return ((const bct_step_done_t *)m)->name;
    case BCT_MSG_RESEND: return ((const bct_resend_t *)m)->requester;
    default: return "";
    }
}

/* Other runs' traffic is dropped; a listener opened with run_id "*" (the
 * monitor) takes every run's. */
static int run_matches(const bct_bus *bus, const char *run_id)
{
    return strcmp(bus->run_id, "*") == 0 || strcmp(run_id, bus->run_id) == 0;
}

/* Counts a malformed message and says why on stderr: the first 20, then
 * every 1000th, so a flood of garbage cannot flood the log. Traffic of other
 * runs is counted without a word (several runs may share a bus). */
static void reject(bct_bus *bus, const char *channel, int len, const char *why)
{
    bus->st.rejected++;
    if (bus->st.rejected <= 20 || bus->st.rejected % 1000 == 0)
        fprintf(stderr, "%s: rejected a malformed message on %s (%d bytes): %s [%lld rejected]\n",
                bus->name, channel, len, why, (long long)bus->st.rejected);
}

void bct_bus_count_rejected(bct_bus *bus)
{
    pthread_mutex_lock(&bus->mu);
    bus->st.rejected++;
    pthread_mutex_unlock(&bus->mu);
}

/* Decodes a whole message and queues it, or drops it (foreign run, garbage). */
static void deliver(bct_bus *bus, const char *channel, bct_msg_type t, const uint8_t *buf, int len)
{
    const char *why;
    void *m = calloc(1, type_size(t));
    if (!m)
        return;
    if (decode(t, buf, len, m, &why) < 0) {
        free(m);
        reject(bus, channel, len, why);
        return;
    }
    msg_head *h = m;
    if (!run_matches(bus, h->run_id)) {
        decode_cleanup(t, m);
        free(m);
        bus->st.rejected++;
        return;
    }
    note_seq(bus, channel, publisher_of(t, m), h->seq);
    note_seen(bus, publisher_of(t, m));
    bus->st.received++;
    if (t == BCT_MSG_RESEND) {
        serve_resend(bus, m);
        decode_cleanup(t, m);
        free(m);
        return;
    }
    bct_bus_msg *out = calloc(1, sizeof *out);
    out->type = t;
    copy_str(out->channel, sizeof out->channel, channel);
    out->recv_utime = bct_wall_us();
    out->msg = m;
    g_async_queue_push(bus->queue, out);
}

static void drop_partial(partial *p)
{
    free(p->buf);
    free(p->got);
    memset(p, 0, sizeof *p);
}

/* Drops the least recently fed partial messages until `need` more bytes
 * fit in MAX_PARTIAL_BYTES. A dropped real message is asked for again by
 * its consumer (bct_bus_request) like a lost one. */
static void make_room(bct_bus *bus, int64_t need)
{
    for (;;) {
        int64_t held = 0;
        partial *oldest = NULL;
        for (int i = 0; i < MAX_PARTIAL; i++) {
            partial *p = &bus->part[i];
            if (!p->used)
                continue;
            held += p->total;
            if (!oldest || p->last_us < oldest->last_us)
                oldest = p;
        }
        if (!oldest || held + need <= MAX_PARTIAL_BYTES)
            return;
        bus->st.partials_dropped++;
        drop_partial(oldest);
    }
}

static partial *partial_for(bct_bus *bus, const bct_chunk_t *c)
{
    partial *free_slot = NULL, *oldest = NULL;
    for (int i = 0; i < MAX_PARTIAL; i++) {
        partial *p = &bus->part[i];
        if (p->used && p->msg_seq == c->msg_seq && strcmp(p->channel, c->channel) == 0 &&
            strcmp(p->publisher, c->publisher) == 0)
            /* A chunk disagreeing with its message's size would write past
             * p->buf and p->got (found by bench/fuzz/fuzz_chunk). */
            return p->count == c->count && p->total == c->total_size ? p : NULL;
        if (!p->used && !free_slot)
            free_slot = p;
        if (p->used && (!oldest || p->last_us < oldest->last_us))
            oldest = p;
    }
    partial *p = free_slot ? free_slot : oldest;
    drop_partial(p);
    make_room(bus, c->total_size);
    p->buf = malloc((size_t)c->total_size);
    p->got = calloc((size_t)c->count, 1);
    if (!p->buf || !p->got)
        return NULL;
    p->used = 1;
    copy_str(p->publisher, sizeof p->publisher, c->publisher);
    copy_str(p->channel, sizeof p->channel, c->channel);
    p->msg_seq = c->msg_seq;
    p->step = c->step;
    p->count = c->count;
    p->total = c->total_size;
    return p;
}

/* A chunk is checked against its message before it is copied in: a chunk
 * claiming bytes outside the declared size is garbage and is dropped, and
 * so is one shorter than its place (it would leave a hole of heap bytes). */
static int chunk_valid(const bct_bus *bus, const bct_chunk_t *c)
{
    int64_t off = (int64_t)c->index * bus->opt.chunk_bytes;
    return c->count > 0 && c->index >= 0 && c->index < c->count && c->size >= 0 &&
           c->total_size > 0 && c->total_size <= MAX_MESSAGE_BYTES &&
           off + c->size <= c->total_size &&
           (c->size == bus->opt.chunk_bytes || off + c->size == c->total_size) &&
           c->count == (c->total_size + bus->opt.chunk_bytes - 1) / bus->opt.chunk_bytes;
}

static void on_chunk(bct_bus *bus, const uint8_t *buf, int len)
{
    bct_chunk_t c;
    bct_msg_type t;
    const char *why;
    if (decode(BCT_MSG_CHUNK, buf, len, &c, &why) < 0) {
        reject(bus, "a .CHUNK channel", len, why);
        return;
    }
    if (!run_matches(bus, c.run_id) || !chunk_valid(bus, &c) ||
        sub_type(bus, c.channel, &t) != 0) {
        if (run_matches(bus, c.run_id))
            reject(bus, c.channel, len, "chunk index, size or count do not fit the message");
        else
            bus->st.rejected++;
        bct_chunk_t_decode_cleanup(&c);
        return;
    }
    char key[80];
    snprintf(key, sizeof key, "%s.CHUNK", c.channel);
    note_seq(bus, key, c.publisher, c.seq);
    bus->st.chunks_received++;
    partial *p = partial_for(bus, &c);
    if (p && !p->got[c.index]) {
        memcpy(p->buf + (size_t)c.index * bus->opt.chunk_bytes, c.data, (size_t)c.size);
        p->got[c.index] = 1;
        p->have++;
        p->last_us = bct_now_us();
        if (p->have == p->count) {
            deliver(bus, p->channel, t, p->buf, p->total);
            free(p->buf);
            free(p->got);
            memset(p, 0, sizeof *p);
        }
    }
    bct_chunk_t_decode_cleanup(&c);
}

static void on_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    bct_bus *bus = user;
    bct_msg_type t;
    pthread_mutex_lock(&bus->mu);
    size_t cl = strlen(channel);
    if (cl > 6 && strcmp(channel + cl - 6, ".CHUNK") == 0)
        on_chunk(bus, rbuf->data, (int)rbuf->data_size);
    else if (strcmp(channel, BCT_CH_RESEND) == 0)
        deliver(bus, channel, BCT_MSG_RESEND, rbuf->data, (int)rbuf->data_size);
    else if (sub_type(bus, channel, &t) == 0)
        deliver(bus, channel, t, rbuf->data, (int)rbuf->data_size);
    pthread_mutex_unlock(&bus->mu);
}

/* ---- heartbeats and the receive thread ----------------------------------- */

static void send_heartbeat(bct_bus *bus)
{
    char host[64];
    gethostname(host, sizeof host);
    host[sizeof host - 1] = 0;
    bct_heartbeat_t hb = {
        .step = bus->progress_step, .name = bus->name, .role = bus->role,
        .pid = (int32_t)getpid(), .host = host, .utime = bct_wall_us(),
        .msgs_sent = bus->st.sent, .msgs_received = bus->st.received,
        .msgs_lost = bus->st.lost, .resends_asked = bus->st.resends_asked,
        .resends_served = bus->st.resends_served, .rejected = bus->st.rejected,
        .step_wall_s = bus->progress_wall,
    };
    pthread_mutex_unlock(&bus->mu);
    publish_typed(bus, BCT_CH_HEARTBEAT, BCT_MSG_HEARTBEAT, &hb, 0);
    pthread_mutex_lock(&bus->mu);
}

static void *receive_loop(void *arg)
{
    bct_bus *bus = arg;
    while (!__atomic_load_n(&bus->stop, __ATOMIC_ACQUIRE)) {
        lcm_handle_timeout(bus->lcm, 20);
        if (bus->opt.heartbeat_ms > 0) {
            int64_t now = bct_now_us();
            pthread_mutex_lock(&bus->mu);
            if (now - bus->last_hb_us >= bus->opt.heartbeat_ms * 1000LL) {
                bus->last_hb_us = now;
                send_heartbeat(bus);
            }
            pthread_mutex_unlock(&bus->mu);
        }
    }
    return NULL;
}

/* ---- public API ------------------------------------------------------------ */

/* The URL, with a 4 MiB receive buffer unless the caller chose one: the
 * default ~200 kB holds three chunks and drops the rest of a burst. */
static char *effective_url(const char *url)
{
    if (!url || !*url)
        url = getenv("LCM_DEFAULT_URL");
    if (!url || !*url)
        url = "udpm://239.255.76.67:7667?ttl=0";
    if (strncmp(url, "udpm://", 7) != 0 || strstr(url, "recv_buf_size"))
        return strdup(url);
    return g_strdup_printf("%s%srecv_buf_size=4194304", url, strchr(url, '?') ? "&" : "?");
}

bct_bus *bct_bus_create(const bct_bus_options *opt, bct_error *err)
{
    bct_bus *bus = calloc(1, sizeof *bus);
    if (!bus) {
        bct_error_set(err, "out of memory");
        return NULL;
    }
    /* Grids of several MB are encoded, chunked and reassembled every step.
     * Fresh mmap'ed buffers cost a page fault per 4 kB each time; keeping
     * freed memory in the heap makes the next buffer free of faults. */
    mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
    bus->opt = *opt;
    if (bus->opt.history <= 0) bus->opt.history = 8;
    if (bus->opt.chunk_bytes <= 0 || bus->opt.chunk_bytes > SMALL_BYTES) bus->opt.chunk_bytes = SMALL_BYTES;
    if (bus->opt.queue_capacity <= 0) bus->opt.queue_capacity = 10000;
    if (bus->opt.heartbeat_ms < 0) bus->opt.heartbeat_ms = 200;
    if (bus->opt.pace_us < 0) bus->opt.pace_us = 0;
    bus->run_id = strdup(opt->run_id ? opt->run_id : "");
    bus->name = strdup(opt->name ? opt->name : "anon");
    bus->role = strdup(opt->role ? opt->role : "");
    bus->progress_step = -1;
    char *url = effective_url(opt->url);
    bus->lcm = lcm_create(url);
    if (!bus->lcm) {
        bct_error_set(err, "cannot open LCM at '%s' (is there a multicast route? "
                      "bct runs need 'ip route add 224.0.0.0/4 dev lo' in their namespace)", url);
        free(url);
        free(bus->run_id); free(bus->name); free(bus->role);
        free(bus);
        return NULL;
    }
    free(url);
    pthread_mutex_init(&bus->mu, NULL);
    bus->queue = g_async_queue_new();
    lcm_subscription_t *s = lcm_subscribe(bus->lcm, BCT_CH_RESEND, on_raw, bus);
    lcm_subscription_set_queue_capacity(s, bus->opt.queue_capacity);
    pthread_create(&bus->thread, NULL, receive_loop, bus);
    return bus;
}

int bct_bus_subscribe(bct_bus *bus, const char *channel, bct_msg_type type)
{
    char chunk_channel[80];
    pthread_mutex_lock(&bus->mu);
    if (bus->nsubs == MAX_SUBS) {
        pthread_mutex_unlock(&bus->mu);
        return -1;
    }
    copy_str(bus->subs[bus->nsubs].channel, sizeof bus->subs[0].channel, channel);
    bus->subs[bus->nsubs++].type = type;
    pthread_mutex_unlock(&bus->mu);
    /* Queue capacity is deliberate: LCM drops messages of a full queue, and
     * a 8 MB grid arrives as ~140 chunk messages. */
    lcm_subscription_t *s = lcm_subscribe(bus->lcm, channel, on_raw, bus);
    lcm_subscription_set_queue_capacity(s, bus->opt.queue_capacity);
    snprintf(chunk_channel, sizeof chunk_channel, "%s.CHUNK", channel);
    s = lcm_subscribe(bus->lcm, chunk_channel, on_raw, bus);
    lcm_subscription_set_queue_capacity(s, bus->opt.queue_capacity);
    return 0;
}

bct_bus_msg *bct_bus_next(bct_bus *bus, int timeout_ms)
{
    if (timeout_ms <= 0)
        return g_async_queue_try_pop(bus->queue);
    return g_async_queue_timeout_pop(bus->queue, (guint64)timeout_ms * 1000);
}

void bct_bus_msg_destroy(bct_bus_msg *m)
{
    if (!m)
        return;
    decode_cleanup(m->type, m->msg);
    free(m->msg);
    free(m);
}

int bct_bus_request(bct_bus *bus, const char *channel, int32_t step)
{
    int32_t missing[4096];
    int nmissing = 0;
    pthread_mutex_lock(&bus->mu);
    for (int i = 0; i < MAX_PARTIAL; i++) {
        partial *p = &bus->part[i];
        if (p->used && p->step == step && strcmp(p->channel, channel) == 0) {
            for (int c = 0; c < p->count && nmissing < 4096; c++)
                if (!p->got[c])
                    missing[nmissing++] = c;
            break;
        }
    }
    bus->st.resends_asked++;
    pthread_mutex_unlock(&bus->mu);
    bct_resend_t r = {
        .step = step, .requester = bus->name, .publisher = "", .channel = (char *)channel,
        .msg_seq = -1, .nmissing = nmissing, .missing = missing,
    };
    return publish_typed(bus, BCT_CH_RESEND, BCT_MSG_RESEND, &r, 0);
}

void bct_bus_set_progress(bct_bus *bus, int32_t step, double wall_s)
{
    pthread_mutex_lock(&bus->mu);
    bus->progress_step = step;
    bus->progress_wall = wall_s;
    pthread_mutex_unlock(&bus->mu);
}

void bct_bus_stats_get(bct_bus *bus, bct_bus_stats *s)
{
    pthread_mutex_lock(&bus->mu);
    *s = bus->st;
    pthread_mutex_unlock(&bus->mu);
}

const char *bct_bus_name(const bct_bus *bus) { return bus->name; }
const char *bct_bus_run_id(const bct_bus *bus) { return bus->run_id; }

void bct_bus_destroy(bct_bus *bus)
{
    if (!bus)
        return;
    __atomic_store_n(&bus->stop, 1, __ATOMIC_RELEASE);
    pthread_join(bus->thread, NULL);
    lcm_destroy(bus->lcm);
    bct_bus_msg *m;
    while ((m = g_async_queue_try_pop(bus->queue)))
        bct_bus_msg_destroy(m);
    g_async_queue_unref(bus->queue);
    for (int i = 0; i < MAX_HIST_CH; i++)
        if (bus->hist[i].e) {
            for (int k = 0; k < bus->opt.history; k++)
                free(bus->hist[i].e[k].buf);
            free(bus->hist[i].e);
        }
    for (int i = 0; i < MAX_PARTIAL; i++) {
        free(bus->part[i].buf);
        free(bus->part[i].got);
    }
    pthread_mutex_destroy(&bus->mu);
    free(bus->run_id); free(bus->name); free(bus->role);
    free(bus);
}
