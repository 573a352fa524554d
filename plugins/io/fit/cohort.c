/* cohort.c - diagnose every patient of a cohort directory, one work unit
 * per patient, on one process or MPI ranks, and write each patient's
 * result and the cohort summary (cohort.h). */
#include "cohort.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <glib.h>
#include <glib/gstdio.h>

#include "cohort_par.h"
#include "json_out.h"

/* Wall-clock seconds (GLib's monotonic clock). */
static double now_s(void)
{
    return (double)g_get_monotonic_time() / 1e6;
}

/* ---- the cohort's series ---- */

static const char *const series_ext[] = {".csv", ".h5", ".hdf5"};

/* The length of name without its series suffix, or 0 when it is no series. */
static size_t stem_len(const char *name)
{
    size_t n = strlen(name);
    for (size_t k = 0; k < sizeof series_ext / sizeof *series_ext; k++) {
        size_t e = strlen(series_ext[k]);
        if (n > e && !strcmp(name + n - e, series_ext[k]))
            return n - e;
    }
    return 0;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The series of dir, sorted by name (the patients' order on every rank).
 * Caller frees with g_strfreev. NULL after a message (no dir, no series,
 * two series of one stem: their results would overwrite each other). */
static char **list_series(const char *dir, int *n)
{
    DIR *d = opendir(dir);
    if (!d) {
        fprintf(stderr, "bct-diagnose: --cohort %s: %s\n", dir, strerror(errno));
        return NULL;
    }
    GPtrArray *a = g_ptr_array_new();
    for (struct dirent *e; (e = readdir(d));)
        if (e->d_name[0] != '.' && stem_len(e->d_name))
            g_ptr_array_add(a, g_strdup(e->d_name));
    closedir(d);
    qsort(a->pdata, a->len, sizeof(char *), by_name);
    *n = (int)a->len;
    g_ptr_array_add(a, NULL);
    char **names = (char **)g_ptr_array_free(a, FALSE);
    if (!*n) {
        fprintf(stderr, "bct-diagnose: --cohort %s: no series (*.csv, *.h5, *.hdf5) in it\n", dir);
        g_strfreev(names);
        return NULL;
    }
    for (int i = 0; i < *n; i++)
        for (int j = i + 1; j < *n; j++)
            if (stem_len(names[i]) == stem_len(names[j]) && !strncmp(names[i], names[j], stem_len(names[i]))) {
                fprintf(stderr, "bct-diagnose: --cohort %s: %s and %s are one patient's name: rename one\n",
                        dir, names[i], names[j]);
                g_strfreev(names);
                return NULL;
            }
    return names;
}

/* ---- one patient's result as bytes (what a rank sends to rank 0) ----
 * Native byte order and doubles: the ranks of one run share an
 * architecture (Open MPI's MPI_BYTE does no conversion either). */

typedef struct result {
    uint32_t index, ok, rank;
    double seconds;
    char *error, *selected, *refused, *unit;
    double confidence, ic_delta, rmse_base, rmse_ext;
    uint32_t nfiles;
    char *fname[3];
    GBytes *fdata[3];
} result;

static void put(GByteArray *b, const void *p, size_t n) { g_byte_array_append(b, p, (guint)n); }
static void put_u32(GByteArray *b, uint32_t v) { put(b, &v, sizeof v); }
static void put_f64(GByteArray *b, double v) { put(b, &v, sizeof v); }
static void put_str(GByteArray *b, const char *s)
{
    size_t n = s ? strlen(s) : 0;
    put_u32(b, (uint32_t)n), put(b, s, n);
}

static GByteArray *result_pack(const result *r)
{
    GByteArray *b = g_byte_array_new();
    put_u32(b, r->index), put_u32(b, r->ok), put_u32(b, r->rank), put_f64(b, r->seconds);
    put_str(b, r->error), put_str(b, r->selected), put_str(b, r->refused), put_str(b, r->unit);
    put_f64(b, r->confidence), put_f64(b, r->ic_delta), put_f64(b, r->rmse_base), put_f64(b, r->rmse_ext);
    put_u32(b, r->nfiles);
    for (uint32_t k = 0; k < r->nfiles; k++) {
        gsize n;
        const void *p = g_bytes_get_data(r->fdata[k], &n);
        put_str(b, r->fname[k]);
        put_u32(b, (uint32_t)n), put(b, p, n);
    }
    return b;
}

typedef struct reader {
    const unsigned char *p;
    size_t n, at;
    int bad;
} reader;

static const void *take(reader *rd, size_t n)
{
    if (rd->bad || n > rd->n - rd->at)
        return rd->bad = 1, NULL;
    rd->at += n;
    return rd->p + rd->at - n;
}
static uint32_t get_u32(reader *rd)
{
    uint32_t v = 0;
    const void *p = take(rd, sizeof v);
    return p ? (memcpy(&v, p, sizeof v), v) : 0;
}
static double get_f64(reader *rd)
{
    double v = NAN;
    const void *p = take(rd, sizeof v);
    return p ? (memcpy(&v, p, sizeof v), v) : NAN;
}
static char *get_str(reader *rd)
{
    uint32_t n = get_u32(rd);
    const char *p = take(rd, n);
    return p && n ? g_strndup(p, n) : NULL;
}

/* Unpacks what result_pack wrote. 0, or -1 on a truncated buffer. */
static int result_unpack(const void *buf, size_t n, result *r)
{
    reader rd = {buf, n, 0, 0};
    memset(r, 0, sizeof *r);
    r->index = get_u32(&rd), r->ok = get_u32(&rd), r->rank = get_u32(&rd), r->seconds = get_f64(&rd);
    r->error = get_str(&rd), r->selected = get_str(&rd), r->refused = get_str(&rd), r->unit = get_str(&rd);
    r->confidence = get_f64(&rd), r->ic_delta = get_f64(&rd);
    r->rmse_base = get_f64(&rd), r->rmse_ext = get_f64(&rd);
    uint32_t nf = get_u32(&rd);
    for (uint32_t k = 0; k < nf && k < 3 && !rd.bad; k++) {
        r->fname[k] = get_str(&rd);
        uint32_t len = get_u32(&rd);
        const void *p = take(&rd, len);
        r->fdata[k] = g_bytes_new(p, p ? len : 0);
        r->nfiles = k + 1;
    }
    return rd.bad || nf > 3 ? -1 : 0;
}

static void result_clear(result *r)
{
    g_free(r->error), g_free(r->selected), g_free(r->refused), g_free(r->unit);
    for (uint32_t k = 0; k < r->nfiles; k++)
        g_free(r->fname[k]), g_bytes_unref(r->fdata[k]);
    memset(r, 0, sizeof *r);
}

/* ---- one patient's diagnosis ---- */

/* Reads path into r's file k, named name in OUT. The extended config's
 * first line names the file it was written to (our private tmp path):
 * written as OUT's, so that the bytes do not depend on which rank (with its
 * own tmp directory) wrote it. */
static int slurp(result *r, const char *path, const char *name, const char *final, bct_error *err)
{
    gchar *text;
    gsize n;
    GError *ge = NULL;
    if (!g_file_get_contents(path, &text, &n, &ge)) {
        bct_error_set(err, "%s", ge->message);
        g_error_free(ge);
        return -1;
    }
    char *epath = g_strescape(path, NULL), *efinal = g_strescape(final, NULL);
    size_t ep = strlen(epath);
    GByteArray *b = g_byte_array_new();
    if (n >= 2 + ep && !strncmp(text, "# ", 2) && !strncmp(text + 2, epath, ep)) {
        put(b, "# ", 2), put(b, efinal, strlen(efinal)), put(b, text + 2 + ep, n - 2 - ep);
    } else {
        put(b, text, n);
    }
    r->fname[r->nfiles] = g_strdup(name);
    r->fdata[r->nfiles++] = g_byte_array_free_to_bytes(b);
    g_free(text), g_free(epath), g_free(efinal);
    return 0;
}

/* diag_run's error, naming the file when the message does not. */
static char *error_naming(const char *path, const char *msg)
{
    return strstr(msg, path) ? g_strdup(msg) : g_strdup_printf("%s: %s", path, msg);
}

/* Writes patient's three files into tmp (names as in OUT) and keeps them in r. */
static int write_outputs(diag_report *rep, const cohort_opts *o, const char *stem, const char *tmp,
                         result *r, bct_error *err)
{
    const char *suffix[3] = {"-extended.ini", ".png", ".json"};
    char *name[3], *t[3], *f[3];
    for (int k = 0; k < 3; k++) {
        name[k] = g_strconcat(stem, suffix[k], NULL);
        t[k] = g_build_filename(tmp, name[k], NULL);
        f[k] = g_build_filename(o->out, name[k], NULL);
    }
    /* run time is not a result (timing.tsv has it): the outputs stay
     * byte-identical whatever the ranks and the load; model runs are kept */
    rep->seconds = NAN;
    for (int c = 0; c < CAUSE_N; c++)
        rep->s[c].seconds = rep->s[c].cpu_seconds = NAN;
    rep->pair.seconds = rep->pair.cpu_seconds = NAN;
    int rc = diag_write_config(rep, rep->selected, t[0], err) || diag_write_png(rep, t[1], err) ||
             diag_write_json(rep, t[2], f[0], f[1], err);
    for (int k = 0; k < 3 && !rc; k++)
        rc = slurp(r, t[k], name[k], f[k], err);
    for (int k = 0; k < 3; k++)
        g_unlink(t[k]), g_free(name[k]), g_free(t[k]), g_free(f[k]);
    return rc;
}

/* Diagnoses patient i (file name in o->dir) into r. */
static void run_patient(const cohort_opts *o, int i, const char *name, const char *tmp, int rank, result *r)
{
    double t0 = now_s();
    char *path = g_strdup_printf("%s/%s", o->dir, name), *stem = g_strndup(name, stem_len(name));
    diag_opts d = o->diag;
    diag_report rep;
    bct_error err = {0};
    memset(r, 0, sizeof *r);
    r->index = (uint32_t)i, r->rank = (uint32_t)rank;
    r->confidence = r->ic_delta = r->rmse_base = r->rmse_ext = NAN;
    d.data = path;
    if (diag_run(&d, &rep, &err) || write_outputs(&rep, o, stem, tmp, r, &err)) {
        r->error = error_naming(path, err.msg);
    } else {
        int q = rep.main_obs;
        r->ok = 1;
        r->selected = g_strdup(diag_answer_name(&rep));
        r->refused = rep.why_none ? g_strdup(cause_name[rep.refused]) : NULL;
        r->unit = g_strdup(obs_unit[q]);
        r->confidence = rep.confidence, r->ic_delta = rep.delta_ic;
        r->rmse_base = rep.s[CAUSE_NONE].heldout_rmse[q], r->rmse_ext = diag_answer(&rep)->heldout_rmse[q];
    }
    diag_report_free(&rep);
    r->seconds = now_s() - t0;
    g_free(path), g_free(stem);
}

/* ---- rank 0: files and the summary ---- */

static int write_bytes(const char *dir, const char *name, GBytes *data)
{
    gsize n;
    const gchar *p = g_bytes_get_data(data, &n);
    char *path = g_build_filename(dir, name, NULL);
    GError *ge = NULL;
    int rc = g_file_set_contents(path, p ? p : "", (gssize)n, &ge) ? 0 : -1;
    if (rc) {
        fprintf(stderr, "bct-diagnose: %s\n", ge->message);
        g_error_free(ge);
    }
    g_free(path);
    return rc;
}

static void number_or_dash(FILE *f, double v)
{
    isfinite(v) ? fprintf(f, "\t%.6g", v) : fputs("\t-", f);
}

/* The first n bytes of s as one TSV cell: a tab or newline (a file name
 * may hold them) becomes a space. cohort.json keeps the exact text. */
static void cell(FILE *f, const char *s, size_t n)
{
    for (size_t k = 0; k < n && s[k]; k++)
        fputc(s[k] == '\t' || s[k] == '\n' || s[k] == '\r' ? ' ' : s[k], f);
}

/* cohort.tsv (and the same table on stdout): one row a patient. */
static void write_table(FILE *f, const cohort_opts *o, char **names, const result *res, int n)
{
    fputs("patient\tdata\tselected\tconfidence\tic_delta\theldout_rmse_baseline\theldout_rmse_extended"
          "\tunit\tnot_named\terror\n", f);
    for (int i = 0; i < n; i++) {
        const result *r = &res[i];
        cell(f, names[i], stem_len(names[i])), fputc('\t', f);
        cell(f, o->dir, SIZE_MAX), fputc('/', f), cell(f, names[i], SIZE_MAX);
        fprintf(f, "\t%s", r->ok ? r->selected : "ERROR");
        number_or_dash(f, r->confidence), number_or_dash(f, r->ic_delta);
        number_or_dash(f, r->rmse_base), number_or_dash(f, r->rmse_ext);
        fprintf(f, "\t%s\t%s\t", r->unit ? r->unit : "-", r->refused ? r->refused : "-");
        cell(f, r->error ? r->error : "-", SIZE_MAX), fputc('\n', f);
    }
}

static int write_summary_json(const cohort_opts *o, char **names, const result *res, int n, bct_error *err)
{
    JsonBuilder *b = json_builder_new();
    int failed = 0;
    json_builder_begin_object(b);
    bct_json_string(b, "cohort", o->dir);
    bct_json_string(b, "config", o->diag.setup.config);
    bct_json_int(b, "lattice", o->diag.setup.lattice);
    bct_json_int(b, "seeds", o->diag.setup.seeds);
    json_builder_set_member_name(b, "patients");
    json_builder_begin_array(b);
    for (int i = 0; i < n; i++) {
        const result *r = &res[i];
        char *stem = g_strndup(names[i], stem_len(names[i])), *data = g_strdup_printf("%s/%s", o->dir, names[i]);
        json_builder_begin_object(b);
        bct_json_string(b, "patient", stem);
        bct_json_string(b, "data", data);
        if (r->ok) {
            char *json = g_strconcat(stem, ".json", NULL);
            bct_json_string(b, "selected", r->selected);
            bct_json_number(b, "confidence", r->confidence);
            bct_json_number(b, "ic_delta", r->ic_delta);
            bct_json_number(b, "heldout_rmse_baseline", r->rmse_base);
            bct_json_number(b, "heldout_rmse_extended", r->rmse_ext);
            bct_json_string(b, "unit", r->unit);
            bct_json_string(b, "not_named", r->refused ? r->refused : "");
            bct_json_string(b, "result", json);
            g_free(json);
        } else {
            bct_json_string(b, "error", r->error ? r->error : "no result received from its rank");
            failed++;
        }
        json_builder_end_object(b);
        g_free(stem), g_free(data);
    }
    json_builder_end_array(b);
    bct_json_int(b, "diagnosed", n - failed);
    bct_json_int(b, "failed", failed);
    json_builder_end_object(b);
    char *path = g_build_filename(o->out, "cohort.json", NULL);
    int rc = bct_json_write(b, path, err);
    g_free(path);
    g_object_unref(b);
    return rc;
}

/* Everything rank 0 writes after the last patient. */
static int write_summary(const cohort_opts *o, char **names, const result *res, int n, int size, double wall)
{
    bct_error err = {0};
    char *tsv = g_build_filename(o->out, "cohort.tsv", NULL), *tim = g_build_filename(o->out, "timing.tsv", NULL);
    FILE *f = fopen(tsv, "w"), *t = fopen(tim, "w");
    int rc = f && t ? 0 : -1;
    if (f)
        write_table(f, o, names, res, n), rc |= fclose(f) ? -1 : 0;
    if (t) {
        double busy = 0;
        fprintf(t, "# wall %.3f s on %d rank(s)\npatient\trank\tseconds\n", wall, size);
        for (int i = 0; i < n; i++) {
            cell(t, names[i], stem_len(names[i]));
            fprintf(t, "\t%u\t%.3f\n", res[i].rank, res[i].seconds);
            busy += res[i].seconds;
        }
        fprintf(t, "# sum of the patients' wall times %.3f s\n", busy);
        rc |= fclose(t) ? -1 : 0;
    }
    if (rc)
        fprintf(stderr, "bct-diagnose: cannot write %s or %s\n", tsv, tim);
    if (write_summary_json(o, names, res, n, &err))
        fprintf(stderr, "bct-diagnose: %s\n", err.msg), rc = -1;
    write_table(stdout, o, names, res, n);
    printf("cohort: %d patients on %d rank(s), %.1f s wall; results in %s/ (cohort.json, cohort.tsv, "
           "timing.tsv)\n", n, size, wall, o->out);
    g_free(tsv), g_free(tim);
    return rc;
}

/* Rank 0 keeps r (moving its strings into res[r->index]) and writes its files. */
static int keep(const cohort_opts *o, char **names, int n, result *r, result *res)
{
    if (r->index >= (uint32_t)n || res[r->index].rank != UINT32_MAX) {
        fprintf(stderr, "bct-diagnose: a rank sent patient %u twice or out of range\n", r->index);
        result_clear(r);
        return -1;
    }
    int rc = 0;
    for (uint32_t k = 0; k < r->nfiles; k++)
        rc |= write_bytes(o->out, r->fname[k], r->fdata[k]);
    if (r->error)
        fprintf(stderr, "bct-diagnose: %s\n", r->error);
    for (uint32_t k = 0; k < r->nfiles; k++)
        g_free(r->fname[k]), g_bytes_unref(r->fdata[k]), r->fname[k] = NULL, r->fdata[k] = NULL;
    r->nfiles = 0;
    res[r->index] = *r;
    return rc;
}

/* ---- who diagnoses which patient ----
 * Self-scheduling: a rank asks rank 0 for the next patient when it is
 * free, so a rank that drew a long diagnosis takes fewer patients. Which
 * rank runs a patient changes nothing in its result (same options, same
 * seeds), so the bytes are the serial run's whatever the rank count and the
 * order. Rank 0 diagnoses too, on a second thread (MPI FUNNELED: only the
 * main thread talks to the other ranks and writes files). */

enum { TAG_READY = 1, TAG_RESULT = 2, TAG_WORK = 3 };

typedef struct sched {
    const cohort_opts *o;
    char **names;
    const char *tmp;
    int n, next, size;
    GMutex lock;
    GAsyncQueue *done;          /* results of rank 0's own patients (result *) */
} sched;

/* The next patient's index, or -1 when all are handed out. */
static int take_next(sched *s)
{
    g_mutex_lock(&s->lock);
    int i = s->next < s->n ? s->next++ : -1;
    g_mutex_unlock(&s->lock);
    return i;
}

static void diagnose_one(sched *s, int i, int rank, result *r)
{
    run_patient(s->o, i, s->names[i], s->tmp, rank, r);
    fprintf(stderr, "bct-diagnose: patient %d/%d %s (rank %d of %d): %s, %.1f s\n", i + 1, s->n, s->names[i],
            rank, s->size, r->ok ? r->selected : "failed", r->seconds);
}

/* Rank 0's own diagnoses (the thread's body). */
static gpointer local_worker(gpointer data)
{
    sched *s = data;
    for (int i; (i = take_next(s)) >= 0;) {
        result *r = g_new(result, 1);
        diagnose_one(s, i, 0, r);
        g_async_queue_push(s->done, r);
    }
    return NULL;
}

/* Ranks other than 0: ask, diagnose, send, until told -1. */
static int remote_worker(sched *s, int rank)
{
    int rc = cohort_par_send(0, "", 0, TAG_READY);
    for (;;) {
        void *buf;
        size_t len;
        int tag, i = -1;
        if (rc || cohort_par_recv(0, &buf, &len, &tag))
            return -1;
        if (len == sizeof i)
            memcpy(&i, buf, sizeof i);
        free(buf);
        if (i < 0 || i >= s->n)
            return rc;
        result r;
        diagnose_one(s, i, rank, &r);
        GByteArray *b = result_pack(&r);
        rc = cohort_par_send(0, b->data, b->len, TAG_RESULT);
        g_byte_array_unref(b);
        result_clear(&r);
    }
}

/* Rank 0's main thread: hands out patients, keeps every result. */
static int master(sched *s, result *res)
{
    int received = 0, stopped = 0, rc = 0;
    GThread *t = g_thread_new("cohort-rank0", local_worker, s);
    while (received < s->n || stopped < s->size - 1) {
        int busy = 0, src, tag;
        size_t len;
        for (result *r; (r = g_async_queue_try_pop(s->done)); g_free(r))
            rc |= keep(s->o, s->names, s->n, r, res), received++, busy = 1;
        if (cohort_par_probe(&src, &tag, &len)) {
            void *buf;
            result r;
            if (cohort_par_recv(src, &buf, &len, &tag))
                return cohort_par_abort(COHORT_ERROR), -1;
            if (tag == TAG_RESULT) {
                if (result_unpack(buf, len, &r)) {
                    fprintf(stderr, "bct-diagnose: rank %d sent a truncated result\n", src);
                    cohort_par_abort(COHORT_ERROR);
                }
                rc |= keep(s->o, s->names, s->n, &r, res), received++;
            }
            free(buf);
            int i = take_next(s);
            stopped += i < 0;
            if (cohort_par_send(src, &i, sizeof i, TAG_WORK))
                cohort_par_abort(COHORT_ERROR);
            busy = 1;
        }
        if (!busy)
            cohort_par_nap();
    }
    g_thread_join(t);
    return rc;
}

int cohort_run(const cohort_opts *o, int rank, int size)
{
    double t0 = now_s();
    int n = 0, rc = 0;
    char **names = list_series(o->dir, &n);
    if (!names)
        return COHORT_ERROR;
    if (rank == 0 && g_mkdir_with_parents(o->out, 0755)) {
        fprintf(stderr, "bct-diagnose: --out %s: %s\n", o->out, strerror(errno));
        if (size > 1)
            cohort_par_abort(COHORT_ERROR); /* nobody would receive the others' results */
        g_strfreev(names);
        return COHORT_ERROR;
    }
    char *tmp = g_dir_make_tmp("bct-cohort-XXXXXX", NULL);
    result *res = rank == 0 ? calloc((size_t)n, sizeof *res) : NULL;
    if (!tmp || (rank == 0 && !res)) {
        fprintf(stderr, "bct-diagnose: no temporary directory or memory\n");
        cohort_par_abort(COHORT_ERROR);
    }
    sched s = {.o = o, .names = names, .tmp = tmp, .n = n, .size = size};
    g_mutex_init(&s.lock);
    int code;
    if (rank) {
        code = remote_worker(&s, rank) ? COHORT_ERROR : COHORT_OK;
    } else {
        for (int i = 0; i < n; i++)
            res[i].rank = UINT32_MAX; /* not yet received */
        if (size == 1) {
            for (int i; (i = take_next(&s)) >= 0;) {
                result r;
                diagnose_one(&s, i, 0, &r);
                rc |= keep(o, names, n, &r, res);
            }
        } else {
            s.done = g_async_queue_new();
            rc |= master(&s, res);
            g_async_queue_unref(s.done);
        }
        rc |= write_summary(o, names, res, n, size, now_s() - t0);
        int failed = 0;
        for (int i = 0; i < n; i++)
            failed += !res[i].ok, result_clear(&res[i]);
        free(res);
        code = rc ? COHORT_ERROR : failed ? COHORT_SOME_FAILED : COHORT_OK;
    }
    g_mutex_clear(&s.lock);
    g_rmdir(tmp);
    g_free(tmp);
    g_strfreev(names);
    return code;
}
