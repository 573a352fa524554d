/* config.c - reading and validating the run configuration (see config.h). */
#include "config.h"

#include <errno.h>
#include <fcntl.h>
#include <glib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

const char *const bct_role_names[BCT_NROLES] = {"mechanics", "tgf", "healing"};

static const char *const run_keys[] = {"name", "scheme", "max_steps", "max_days", "seed", "output",
                                       "step_timeout_s", "heartbeat_timeout_s", "startup_timeout_s",
                                       "checkpoint_every", "restart", "end_on_mechanics", NULL};
static const char *const bus_keys[] = {"url", "chunk_bytes", "history", "queue_capacity",
                                       "heartbeat_ms", "pace_us", NULL};
static const char *const domain_keys[] = {"nx", "ny", "nz", "site_radius_mm", "wound_radius_mm",
                                          "wound_center_mm_x", "wound_center_mm_y", "wound_center_mm_z",
                                          "wound_semi_axis_mm_x", "wound_semi_axis_mm_y",
                                          "wound_semi_axis_mm_z", "dt_days", "seroma_fill", "seroma_tau_days",
                                          "seroma_end_fill", NULL};
static const char *const logger_keys[] = {"hdf5", "lcm_log", NULL};

int bct_role_index(const char *name)
{
    for (int r = 0; r < BCT_NROLES; r++)
        if (strcmp(name, bct_role_names[r]) == 0)
            return r;
    return -1;
}

/* Line of "key =" inside [section] of text, 0 if not found (an override). */
static int line_of(const char *text, const char *section, const char *key)
{
    int line = 0, in = 0;
    size_t kl = strlen(key);
    for (const char *p = text; *p;) {
        const char *e = strchr(p, '\n');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        line++;
        while (n && (*p == ' ' || *p == '\t'))
            p++, n--;
        if (n && *p == '[') {
            in = n >= strlen(section) + 2 && strncmp(p + 1, section, strlen(section)) == 0 &&
                 p[1 + strlen(section)] == ']';
        } else if (in && n > kl && strncmp(p, key, kl) == 0) {
            const char *q = p + kl;
            while (*q == ' ' || *q == '\t')
                q++;
            if (*q == '=')
                return line;
        }
        if (!e)
            break;
        p = e + 1;
    }
    return 0;
}

/* Line of "[section]" in text, 0 if absent. */
static int line_of_section(const char *text, const char *section)
{
    char pat[128];
    snprintf(pat, sizeof pat, "[%s]", section);
    int line = 1;
    for (const char *p = text; *p; p++) {
        if (strncmp(p, pat, strlen(pat)) == 0)
            return line;
        if (*p == '\n')
            line++;
    }
    return 0;
}

/* Params view of one section of the key file (all keys, with lines). */
static bct_params *section_params(const bct_config *c, const char *section)
{
    GKeyFile *kf = c->kf;
    bct_params *p = bct_params_create(c->file, section, NULL, 0);
    gsize n = 0;
    gchar **keys = g_key_file_get_keys(kf, section, &n, NULL);
    for (gsize i = 0; keys && i < n; i++) {
        gchar *v = g_key_file_get_value(kf, section, keys[i], NULL);
        bct_params_set(p, keys[i], v ? v : "", line_of(c->text, section, keys[i]));
        g_free(v);
    }
    g_strfreev(keys);
    return p;
}

static int check_known(bct_params *p, const char *const *known, bct_error *err)
{
    for (size_t i = 0; i < p->n; i++) {
        int ok = 0;
        for (int k = 0; known[k]; k++)
            ok |= strcmp(p->items[i].key, known[k]) == 0;
        if (!ok) {
            char list[512] = "";
            for (int k = 0; known[k]; k++)
                snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", k ? ", " : "", known[k]);
            if (p->items[i].line)
                return bct_error_set(err, "%s:%d: [%s] %s: unknown key (known: %s)", p->file,
                                     p->items[i].line, p->section, p->items[i].key, list);
            return bct_error_set(err, "%s: [%s] %s (from --set): unknown key (known: %s)", p->file,
                                 p->section, p->items[i].key, list);
        }
    }
    return 0;
}

static int read_run(bct_config *c, bct_error *err)
{
    static const char *const schemes[] = {"sequential", "parallel", NULL};
    bct_params *p = section_params(c, "run");
    const char *s;
    int rc = check_known(p, run_keys, err);
    if (!rc) {
        rc = bct_params_string(p, "name", "run", &s, err);
        c->name = strdup(s);
        rc = rc || bct_params_choice(p, "scheme", "sequential", schemes, &c->scheme, err);
        rc = rc || bct_params_int(p, "max_steps", 200, 1, 10000000, &c->max_steps, err);
        rc = rc || bct_params_double(p, "max_days", 0, 0, 1e6, &c->max_days, err);
        rc = rc || bct_params_int(p, "seed", 1, 0, 0x7fffffff, &c->seed, err);
        rc = rc || bct_params_string(p, "output", ".", &s, err);
        if (!rc)
            c->output = strdup(s);
        rc = rc || bct_params_double(p, "step_timeout_s", 600, 0.1, 1e6, &c->step_timeout_s, err);
        rc = rc || bct_params_double(p, "heartbeat_timeout_s", 3, 0.2, 3600, &c->heartbeat_timeout_s, err);
        rc = rc || bct_params_double(p, "startup_timeout_s", 60, 0.5, 3600, &c->startup_timeout_s, err);
        rc = rc || bct_params_int(p, "checkpoint_every", -1, 0, 1000000, &c->checkpoint_every, err); /* -1: auto */
        rc = rc || bct_params_bool(p, "restart", 0, &c->restart, err);
        rc = rc || bct_params_bool(p, "end_on_mechanics", 0, &c->end_on_mechanics, err);
    }
    for (const char *q = c->name; !rc && q && *q; q++)
        if (!g_ascii_isalnum(*q) && *q != '-' && *q != '_')
            rc = bct_error_set(err, "%s: [run] name = '%s': use letters, digits, '-' and '_' only",
                               c->file, c->name);
    bct_params_destroy(p);
    return rc;
}

static int read_bus(bct_config *c, bct_error *err)
{
    bct_params *p = section_params(c, "bus");
    const char *s;
    int rc = check_known(p, bus_keys, err);
    rc = rc || bct_params_string(p, "url", "", &s, err);
    if (!rc)
        c->url = strdup(s);
    rc = rc || bct_params_int(p, "chunk_bytes", 60000, 1024, 60000, &c->chunk_bytes, err);
    rc = rc || bct_params_int(p, "history", 8, 1, 1000, &c->history, err);
    rc = rc || bct_params_int(p, "queue_capacity", 10000, 1, 1000000, &c->queue_capacity, err);
    rc = rc || bct_params_int(p, "heartbeat_ms", 200, 10, 60000, &c->heartbeat_ms, err);
    rc = rc || bct_params_int(p, "pace_us", 0, 0, 1000000, &c->pace_us, err);
    bct_params_destroy(p);
    return rc;
}

static int read_logger(bct_config *c, bct_error *err)
{
    bct_params *p = section_params(c, "logger");
    int rc = check_known(p, logger_keys, err);
    rc = rc || bct_params_bool(p, "hdf5", 1, &c->hdf5, err);
    rc = rc || bct_params_bool(p, "lcm_log", 0, &c->lcm_log, err);
    bct_params_destroy(p);
    return rc;
}

/* Where key came from: 0 absent, 1 the config file, 2 a --set override. */
static int key_source(const bct_params *p, const char *key)
{
    for (size_t i = 0; i < p->n; i++)
        if (strcmp(p->items[i].key, key) == 0)
            return p->items[i].line > 0 ? 1 : 2;
    return 0;
}

/* The initial wound: a sphere of wound_radius_mm (default 20 mm), or an
 * ellipsoid of three semi-axes (the three diameters a clinic measures, over
 * two). For an ellipsoid wound_radius_mm is the radius of the sphere of its
 * volume, which is what the consumers that need one size read. Given both,
 * an override (--set) wins over the file, as everywhere; from the same
 * place they must agree. */
static int read_wound_shape(const bct_config *c, bct_params *p, bct_domain *d, bct_error *err)
{
    static const char *const axis_keys[3] = {"wound_semi_axis_mm_x", "wound_semi_axis_mm_y",
                                             "wound_semi_axis_mm_z"};
    double radius, *ax = d->wound_axes_mm;
    int given = 0, axes_from = 0, radius_from = key_source(p, "wound_radius_mm");
    if (bct_params_double(p, "wound_radius_mm", NAN, 0, 1e4, &radius, err))
        return -1;
    for (int a = 0; a < 3; a++) {
        if (bct_params_double(p, axis_keys[a], 0, 1e-3, 1e4, &ax[a], err))
            return -1;
        given += ax[a] > 0;
        axes_from = key_source(p, axis_keys[a]) > axes_from ? key_source(p, axis_keys[a]) : axes_from;
    }
    if (given > 0 && given < 3)
        return bct_error_set(err, "%s: [domain] an ellipsoidal wound needs all three of %s, %s, %s (mm)",
                             c->file, axis_keys[0], axis_keys[1], axis_keys[2]);
    if (given == 0 || radius_from > axes_from) {
        memset(ax, 0, 3 * sizeof *ax);
        d->wound_radius_mm = isnan(radius) ? 20 : radius;
        return 0;
    }
    d->wound_radius_mm = cbrt(ax[0] * ax[1] * ax[2]);
    if (radius_from == axes_from && fabs(radius - d->wound_radius_mm) > 1e-9 * d->wound_radius_mm)
        return bct_error_set(err, "%s: [domain] wound_radius_mm = %g disagrees with the semi-axes "
                             "%g x %g x %g mm (the sphere of their volume: %.6g mm): give one of them",
                             c->file, radius, ax[0], ax[1], ax[2], d->wound_radius_mm);
    return 0;
}

static int read_domain(bct_config *c, bct_error *err)
{
    bct_params *p = section_params(c, "domain");
    bct_domain *d = &c->domain;
    long nx, ny, nz;
    int rc = check_known(p, domain_keys, err);
    rc = rc || bct_params_int(p, "nx", 60, 4, 2048, &nx, err);
    rc = rc || bct_params_int(p, "ny", 60, 4, 2048, &ny, err);
    rc = rc || bct_params_int(p, "nz", 60, 4, 2048, &nz, err);
    rc = rc || bct_params_double(p, "site_radius_mm", 0.5, 1e-3, 100, &d->site_radius_mm, err);
    rc = rc || bct_params_double(p, "dt_days", 0.5, 1e-6, 1e4, &d->dt_days, err);
    rc = rc || bct_params_double(p, "seroma_fill", 0, 0, 1, &d->seroma_fill, err);
    rc = rc || bct_params_double(p, "seroma_tau_days", 12, 1e-3, 1e4, &d->seroma_tau_days, err);
    rc = rc || bct_params_double(p, "seroma_end_fill", 0.01, 0, 1, &d->seroma_end_fill, err);
    if (rc) {
        bct_params_destroy(p);
        return rc;
    }
    d->nx = (int)nx, d->ny = (int)ny, d->nz = (int)nz;
    /* Box extent of eq. 3.1; the default wound sits at its centre. */
    double r = d->site_radius_mm;
    double ext[3] = {r * (2.0 * (nx - 1) + 1.0), r * 1.7320508075688772 * ((ny - 1) + 1.0 / 3.0),
                     r * 2.0 * 2.449489742783178 / 3.0 * (nz - 1)};
    double half = ext[0];
    for (int a = 0; a < 3; a++)
        half = ext[a] < half ? ext[a] : half;
    rc = rc || read_wound_shape(c, p, d, err);
    rc = rc || bct_params_double(p, "wound_center_mm_x", ext[0] / 2, -1e4, 1e4, &d->wound_center_mm[0], err);
    rc = rc || bct_params_double(p, "wound_center_mm_y", ext[1] / 2, -1e4, 1e4, &d->wound_center_mm[1], err);
    rc = rc || bct_params_double(p, "wound_center_mm_z", ext[2] / 2, -1e4, 1e4, &d->wound_center_mm[2], err);
    double widest = d->wound_radius_mm;
    for (int a = 0; a < 3; a++)
        widest = d->wound_axes_mm[a] > widest ? d->wound_axes_mm[a] : widest;
    if (!rc && widest > half / 2)
        rc = bct_error_set(err, "%s: [domain] %s = %g does not fit the lattice box "
                           "(%.1f x %.1f x %.1f mm): at most %.1f mm", c->file,
                           d->wound_axes_mm[0] > 0 ? "the widest wound_semi_axis_mm" : "wound_radius_mm",
                           widest, ext[0], ext[1], ext[2], half / 2);
    d->seed = (uint64_t)c->seed;
    bct_params_destroy(p);
    return rc;
}

static long lcm(long a, long b)
{
    long x = a, y = b;
    while (y) {
        long t = x % y;
        x = y;
        y = t;
    }
    return a / x * b;
}

static int read_roles(bct_config *c, bct_error *err)
{
    int any = 0;
    for (int r = 0; r < BCT_NROLES; r++) {
        const char *sec = bct_role_names[r];
        if (!g_key_file_has_group(c->kf, sec))
            continue;
        bct_params *p = section_params(c, sec);
        const char *plugin;
        int rc = bct_params_string(p, "plugin", NULL, &plugin, err);
        if (!rc && (!plugin || !*plugin))
            rc = bct_error_set(err, "%s: [%s] has no 'plugin = NAME' key", c->file, sec);
        rc = rc || bct_params_int(p, "every", 1, 1, 1000000, &c->role[r].every, err);
        if (!rc) {
            c->role[r].present = 1;
            c->role[r].plugin = strdup(plugin);
            any++;
        }
        bct_params_destroy(p);
        if (rc)
            return rc;
    }
    if (!c->role[BCT_ROLE_HEALING].present)
        return bct_error_set(err, "%s: a run needs a [healing] section with 'plugin = NAME'", c->file);
    if (c->checkpoint_every < 0) {
        /* Default: about every 10 steps, on a step where every role computes. */
        long m = 1;
        for (int r = 0; r < BCT_NROLES; r++)
            if (c->role[r].present)
                m = lcm(m, c->role[r].every);
        c->checkpoint_every = m * ((10 + m - 1) / m);
    }
    for (int r = 0; r < BCT_NROLES; r++)
        if (c->role[r].present && c->checkpoint_every % c->role[r].every != 0)
            return bct_error_set(err, "%s: [run] checkpoint_every = %ld must be a multiple of [%s] every = %ld "
                                 "(every role checkpoints at the same steps)", c->file, c->checkpoint_every,
                                 bct_role_names[r], c->role[r].every);
    if (c->role[BCT_ROLE_HEALING].every != 1)
        return bct_error_set(err, "%s: [healing] every: the healing role computes every step", c->file);
    return any ? 0 : -1;
}

/* The role of a plugin section [ROLE.PLUGIN] (e.g. [healing.levelset]), or -1. */
static int plugin_section_role(const char *group)
{
    const char *dot = strchr(group, '.');
    if (!dot || !dot[1])
        return -1;
    for (int r = 0; r < BCT_NROLES; r++)
        if (strlen(bct_role_names[r]) == (size_t)(dot - group) && !strncmp(group, bct_role_names[r], (size_t)(dot - group)))
            return r;
    return -1;
}

/* A key both in [ROLE] and in the running plugin's [ROLE.PLUGIN] would
 * depend on which is read last: refused, naming both lines. */
static int check_plugin_section(const bct_config *c, int role, bct_error *err)
{
    const char *sec = bct_role_names[role];
    char *psec = g_strdup_printf("%s.%s", sec, c->role[role].plugin);
    gchar **keys = g_key_file_get_keys(c->kf, psec, NULL, NULL);
    int rc = 0;
    for (int i = 0; keys && keys[i] && !rc; i++)
        if (!strcmp(keys[i], "plugin") || !strcmp(keys[i], "every") || g_key_file_has_key(c->kf, sec, keys[i], NULL))
            rc = bct_error_set(err, "%s:%d: [%s] %s: %s [%s] (a plugin section holds the plugin's own "
                               "keys, once)", c->file, line_of(c->text, psec, keys[i]), psec,
                               keys[i], g_key_file_has_key(c->kf, sec, keys[i], NULL) ? "also set in" : "belongs in",
                               sec);
    g_strfreev(keys);
    g_free(psec);
    return rc;
}

static int check_sections(bct_config *c, bct_error *err)
{
    static const char *const known[] = {"run", "bus", "domain", "logger", "mechanics", "tgf", "healing", NULL};
    gsize n;
    gchar **groups = g_key_file_get_groups(c->kf, &n);
    int rc = 0;
    for (gsize i = 0; i < n && !rc; i++) {
        int ok = plugin_section_role(groups[i]) >= 0;
        for (int k = 0; known[k]; k++)
            ok |= strcmp(groups[i], known[k]) == 0;
        if (!ok)
            rc = bct_error_set(err, "%s:%d: unknown section [%s] (known: run, bus, domain, logger, "
                               "mechanics, tgf, healing, and ROLE.PLUGIN such as [healing.levelset])", c->file,
                               line_of_section(c->text, groups[i]), groups[i]);
    }
    g_strfreev(groups);
    return rc;
}

static int check_plugin_sections(const bct_config *c, bct_error *err)
{
    for (int r = 0; r < BCT_NROLES; r++)
        if (c->role[r].present && check_plugin_section(c, r, err))
            return -1;
    return 0;
}

/* section.key=value; the section may hold a dot itself ([healing.levelset]):
 * the key is what follows the last dot before '='. --set ROLE.KEY of a key
 * the role's current plugin section holds sets it there, where the plugin
 * reads it. */
static int apply_override(bct_config *c, const char *ov, bct_error *err)
{
    const char *eq = strchr(ov, '='), *dot = NULL;
    for (const char *q = ov; eq && q < eq; q++)
        if (*q == '.')
            dot = q;
    if (!dot || !eq || dot > eq || dot == ov || eq == dot + 1)
        return bct_error_set(err, "--set '%s': expected section.key=value", ov);
    char *sec = g_strndup(ov, (gsize)(dot - ov));
    char *key = g_strndup(dot + 1, (gsize)(eq - dot - 1));
    gchar *plugin = bct_role_index(sec) >= 0 ? g_key_file_get_value(c->kf, sec, "plugin", NULL) : NULL;
    if (plugin) {
        char *psec = g_strdup_printf("%s.%s", sec, plugin);
        if (g_key_file_has_key(c->kf, psec, key, NULL))
            g_free(sec), sec = psec;
        else
            g_free(psec);
        g_free(plugin);
    }
    g_key_file_set_value(c->kf, sec, key, eq + 1);
    g_free(sec);
    g_free(key);
    return 0;
}

/* What kind of file st is, for "is a ..., not a regular file". */
static const char *file_kind(const struct stat *st)
{
    if (S_ISFIFO(st->st_mode))
        return "FIFO";
    if (S_ISDIR(st->st_mode))
        return "directory";
    if (S_ISCHR(st->st_mode) || S_ISBLK(st->st_mode))
        return "device";
    if (S_ISSOCK(st->st_mode))
        return "socket";
    return "special file";
}

/* The text of the config file path, NULL with err. Only a regular file: a
 * FIFO blocked open() until a writer came (bct check hung), a device never
 * ends. O_NONBLOCK makes open() return at once whatever path is, and fstat
 * of that descriptor decides (a stat of the path first would race a
 * rename between the two). */
static char *read_config_file(const char *path, bct_error *err)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    struct stat st;
    if (fd < 0 || fstat(fd, &st) != 0) {
        bct_error_set(err, "%s: cannot open: %s", path, strerror(errno));
        if (fd >= 0)
            close(fd);
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) {
        bct_error_set(err, "%s: is a %s, not a regular file (a config must be one)", path, file_kind(&st));
        close(fd);
        return NULL;
    }
    GString *text = g_string_sized_new((gsize)st.st_size + 1);
    char buf[65536];
    ssize_t n;
    while ((n = read(fd, buf, sizeof buf)) != 0) {
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            bct_error_set(err, "%s: cannot read: %s", path, strerror(errno));
            g_string_free(text, TRUE);
            close(fd);
            return NULL;
        }
        g_string_append_len(text, buf, n);
    }
    close(fd);
    return g_string_free(text, FALSE);
}

/* GKeyFile merges a repeated [section] and keeps the last value of a
 * repeated key without a word, so a second `seed =` far down a file
 * silently won. Both are refused, naming both lines. text has already
 * parsed as a key file, so every non-blank, non-comment line is a
 * [section] or a key = value inside one. */
static int check_duplicates(const char *file, const char *text, bct_error *err)
{
    GHashTable *seen = g_hash_table_new_full(g_str_hash, g_str_equal, g_free, NULL);
    char *section = NULL;
    int line = 0, rc = 0;
    for (const char *p = text; *p && !rc; line++) {
        const char *e = strchr(p, '\n'), *end = e ? e : p + strlen(p);
        while (p < end && (*p == ' ' || *p == '\t'))
            p++;
        const char *eq = memchr(p, '=', (size_t)(end - p)), *rb = memchr(p, ']', (size_t)(end - p));
        char *id = NULL;
        if (p < end && *p == '[' && rb) {
            g_free(section);
            section = g_strndup(p + 1, (gsize)(rb - p - 1));
            id = g_strdup(section);
        } else if (p < end && *p != '#' && eq && section) {
            const char *k = eq;
            while (k > p && (k[-1] == ' ' || k[-1] == '\t'))
                k--;
            id = g_strdup_printf("%s]%.*s", section, (int)(k - p), p); /* ']' cannot be in a group name */
        }
        gpointer first = id ? g_hash_table_lookup(seen, id) : NULL;
        if (first && *p == '[')
            rc = bct_error_set(err, "%s:%d: section [%s] already begins at line %d", file, line + 1, section,
                               GPOINTER_TO_INT(first));
        else if (first)
            rc = bct_error_set(err, "%s:%d: key '%s' in [%s] already set at line %d", file, line + 1,
                               strchr(id, ']') + 1, section, GPOINTER_TO_INT(first));
        if (id && !first)
            g_hash_table_insert(seen, id, GINT_TO_POINTER(line + 1));
        else
            g_free(id);
        p = e ? e + 1 : end;
    }
    g_free(section);
    g_hash_table_destroy(seen);
    return rc;
}

/* Rough bytes per lattice site of a plugin: the growth of the peak RSS of
 * `bct run --in-process` from 60^3 to 160^3 sites (README, Config). The FE
 * mechanics also hold a mesh of their own size (~0.4 GB by default), not
 * counted. A plugin not listed is taken at 16. */
static double plugin_site_bytes(const char *plugin)
{
    static const struct {
        const char *name;
        double bytes;
    } table[] = {{"ca-hcp", 10},     {"levelset", 30},       {"tgf-implicit", 85}, {"prescribed", 15},
                 {"neohookean", 15}, {"linear-elastic", 15}, {NULL, 16}};
    int i = 0;
    while (table[i].name && strcmp(table[i].name, plugin))
        i++;
    return table[i].bytes;
}

double bct_config_memory_bytes(const bct_config *c)
{
    const bct_domain *d = &c->domain;
    double per_site = 0;
    for (int r = 0; r < BCT_NROLES; r++) {
        if (!c->role[r].present)
            continue;
        per_site += plugin_site_bytes(c->role[r].plugin);
        /* a grid role publishes a float per site, and its bus keeps that
         * message and [bus] history older ones for resends */
        if (r != BCT_ROLE_HEALING)
            per_site += 4.0 * (double)(c->history + 1);
    }
    return (double)d->nx * d->ny * d->nz * per_site;
}

/* "FILE:LINE: [domain] nx, ny, nz" at the first of the three in the file,
 * or "FILE: ... (from --set)" when all three came from overrides. */
static int lattice_line(const bct_config *c)
{
    static const char *const keys[3] = {"nx", "ny", "nz"};
    for (int a = 0; a < 3; a++) {
        int line = line_of(c->text, "domain", keys[a]);
        if (line)
            return line;
    }
    return 0;
}

/* A lattice the machine cannot hold is refused here, where bct check sees
 * it, instead of failing an allocation in a running component. */
static int check_memory(const bct_config *c, bct_error *err)
{
    double need = bct_config_memory_bytes(c), gib = 1024.0 * 1024 * 1024;
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    double have = pages > 0 && page > 0 ? (double)pages * (double)page : INFINITY;
    if (need <= have)
        return 0;
    char where[1100];
    int line = lattice_line(c);
    if (line)
        snprintf(where, sizeof where, "%s:%d: [domain] nx, ny, nz", c->file, line);
    else
        snprintf(where, sizeof where, "%s: [domain] nx, ny, nz (from --set)", c->file);
    return bct_error_set(err, "%s = %d x %d x %d: about %.1f GiB (%.3g sites, estimated bytes per site of "
                         "the plugins and the bus), more than this machine's %.1f GiB of physical memory",
                         where, c->domain.nx, c->domain.ny, c->domain.nz, need / gib,
                         (double)c->domain.nx * c->domain.ny * c->domain.nz, have / gib);
}

bct_config *bct_config_load(const char *path, const char *text,
                            const char *const *overrides, int noverrides, bct_error *err)
{
    bct_config *c = calloc(1, sizeof *c);
    GError *ge = NULL;
    gchar *contents = NULL;
    c->file = strdup(path ? path : "(built-in)");
    c->kf = g_key_file_new();
    if (path && !(contents = read_config_file(path, err)))
        goto fail;
    if (!g_key_file_load_from_data(c->kf, path ? contents : text, (gsize)-1, G_KEY_FILE_NONE, &ge)) {
        bct_error_set(err, "%s: %s", c->file, ge->message);
        goto fail;
    }
    if (check_duplicates(c->file, path ? contents : text, err))
        goto fail;
    /* Line numbers refer to the file as written; overrides have none. */
    c->text = strdup(path ? contents : text);
    for (int i = 0; i < noverrides; i++)
        if (apply_override(c, overrides[i], err))
            goto fail;
    if (check_sections(c, err) || read_run(c, err) || read_bus(c, err) || read_logger(c, err) ||
        read_domain(c, err) || read_roles(c, err) || check_plugin_sections(c, err) || check_memory(c, err))
        goto fail;
    g_free(contents);
    return c;
fail:
    if (ge)
        g_error_free(ge);
    g_free(contents);
    bct_config_destroy(c);
    return NULL;
}

/* [ROLE] without plugin and every, then the running plugin's own section
 * [ROLE.PLUGIN]: a config can hold the keys of several models of a role,
 * and `plugin =` alone picks one (the sections of the others are kept for a
 * swap and checked by their plugin when it runs). */
bct_params *bct_config_params(const bct_config *c, int role)
{
    bct_params *all = section_params(c, bct_role_names[role]);
    bct_params *p = bct_params_create(c->file, bct_role_names[role], NULL, 0);
    for (size_t i = 0; i < all->n; i++)
        if (strcmp(all->items[i].key, "plugin") && strcmp(all->items[i].key, "every"))
            bct_params_set(p, all->items[i].key, all->items[i].value, all->items[i].line);
    bct_params_destroy(all);
    if (c->role[role].plugin) {
        char *psec = g_strdup_printf("%s.%s", bct_role_names[role], c->role[role].plugin);
        if (g_key_file_has_group(c->kf, psec)) {
            bct_params *own = section_params(c, psec);
            for (size_t i = 0; i < own->n; i++)
                bct_params_set(p, own->items[i].key, own->items[i].value, own->items[i].line);
            bct_params_destroy(own);
        }
        g_free(psec);
    }
    return p;
}

/* The effective config (file + overrides) as INI text. Caller frees. */
char *bct_config_to_text(const bct_config *c)
{
    return g_key_file_to_data(c->kf, NULL, NULL);
}

void bct_config_destroy(bct_config *c)
{
    if (!c)
        return;
    if (c->kf)
        g_key_file_free(c->kf);
    for (int r = 0; r < BCT_NROLES; r++)
        free(c->role[r].plugin);
    free(c->file); free(c->text); free(c->name); free(c->output); free(c->url);
    free(c);
}
