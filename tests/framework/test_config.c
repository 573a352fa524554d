/* test_config.c - the config reader refuses bad input with a message that
 * names the file, the line, the section and the key; good input parses. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"

#include "config.h"

int check_failures;

static const char *good =
    "[run]\nname = t1\nmax_steps = 12\nscheme = parallel\n"
    "[domain]\nnx = 30\nny = 30\nnz = 30\nwound_radius_mm = 8\n"
    "[mechanics]\nplugin = test-mech\nevery = 3\nfoo = 1\n"
    "[healing]\nplugin = test-heal\n";

/* Loads text with overrides; expects failure with every needle in the message. */
static void expect_error(const char *text, const char *ov, const char *n1, const char *n2)
{
    bct_error err = {0};
    const char *ovs[1] = {ov};
    bct_config *c = bct_config_load(NULL, text, ovs, ov ? 1 : 0, &err);
    CHECK(c == NULL, "expected an error for override '%s'", ov ? ov : "");
    CHECK(strstr(err.msg, n1) != NULL, "message '%s' lacks '%s'", err.msg, n1);
    if (n2)
        CHECK(strstr(err.msg, n2) != NULL, "message '%s' lacks '%s'", err.msg, n2);
    bct_config_destroy(c);
}

static void test_good(void)
{
    bct_error err = {0};
    const char *ov[] = {"run.seed=42", "domain.dt_days=0.25"};
    bct_config *c = bct_config_load(NULL, good, ov, 2, &err);
    CHECK(c != NULL, "good config refused: %s", err.msg);
    if (!c)
        return;
    CHECK(c->max_steps == 12 && c->scheme == BCT_SCHEME_PARALLEL, "run keys");
    CHECK(c->seed == 42 && c->domain.seed == 42, "override run.seed");
    CHECK(c->domain.dt_days == 0.25, "override dt_days");
    CHECK(c->domain.nx == 30 && c->domain.wound_radius_mm == 8, "domain");
    CHECK(c->role[BCT_ROLE_MECHANICS].present && c->role[BCT_ROLE_MECHANICS].every == 3, "every");
    CHECK(!c->role[BCT_ROLE_TGF].present, "no tgf section means no tgf");
    bct_params *p = bct_config_params(c, BCT_ROLE_MECHANICS);
    CHECK(p->n == 1 && strcmp(p->items[0].key, "foo") == 0 && p->items[0].line == 13,
          "plugin params carry their line (got n=%zu line=%d)", p->n, p->n ? p->items[0].line : -1);
    CHECK(bct_params_check_unused(p, &err) == -1 && strstr(err.msg, "(built-in):13: [mechanics] foo"),
          "unused plugin key named with its line: %s", err.msg);
    bct_params_destroy(p);
    bct_config_destroy(c);
}

/* An ellipsoidal wound: three semi-axes; wound_radius_mm becomes the radius
 * of the sphere of its volume, and must agree when given too. */
static void test_ellipsoid(void)
{
    bct_error err = {0};
    const char *ov[] = {"domain.wound_semi_axis_mm_x=10", "domain.wound_semi_axis_mm_y=8",
                        "domain.wound_semi_axis_mm_z=6.4"};
    bct_config *c = bct_config_load(NULL, "[healing]\nplugin = x\n", ov, 3, &err);
    CHECK(c != NULL, "ellipsoid refused: %s", err.msg);
    if (c) {
        const bct_domain *d = &c->domain;
        CHECK(d->wound_axes_mm[0] == 10 && d->wound_axes_mm[1] == 8 && d->wound_axes_mm[2] == 6.4 &&
              fabs(d->wound_radius_mm - 8) < 1e-12, "semi-axes %g %g %g, radius %.15g (want 8)",
              d->wound_axes_mm[0], d->wound_axes_mm[1], d->wound_axes_mm[2], d->wound_radius_mm);
        bct_config_destroy(c);
    }
    expect_error("[healing]\nplugin = x\n", "domain.wound_semi_axis_mm_y=5", "needs all three",
                 "wound_semi_axis_mm_x");
    expect_error("[domain]\nwound_radius_mm = 7\nwound_semi_axis_mm_x = 10\nwound_semi_axis_mm_y = 8\n"
                 "wound_semi_axis_mm_z = 6.4\n[healing]\nplugin = x\n", NULL, "wound_radius_mm = 7 disagrees",
                 "8 mm");
    /* An override wins over the file: the semi-axes by --set replace the file's
     * sphere, a radius by --set replaces the file's ellipsoid. */
    c = bct_config_load(NULL, "[domain]\nwound_radius_mm = 7\n[healing]\nplugin = x\n", ov, 3, &err);
    CHECK(c && fabs(c->domain.wound_radius_mm - 8) < 1e-12 && c->domain.wound_axes_mm[2] == 6.4,
          "--set semi-axes over a file radius: %s", c ? "radius kept" : err.msg);
    bct_config_destroy(c);
    const char *rad[] = {"domain.wound_radius_mm=9"};
    c = bct_config_load(NULL, "[domain]\nwound_semi_axis_mm_x = 10\nwound_semi_axis_mm_y = 8\n"
                        "wound_semi_axis_mm_z = 6.4\n[healing]\nplugin = x\n", rad, 1, &err);
    CHECK(c && c->domain.wound_radius_mm == 9 && c->domain.wound_axes_mm[0] == 0,
          "--set radius over a file ellipsoid: %s", c ? "ellipsoid kept" : err.msg);
    bct_config_destroy(c);
    expect_error("[domain]\nwound_semi_axis_mm_x = 30\nwound_semi_axis_mm_y = 8\nwound_semi_axis_mm_z = 8\n"
                 "[healing]\nplugin = x\n", NULL, "widest wound_semi_axis_mm = 30", "does not fit");
}


/* [run] max_steps = 0 ran to closure in one process and aborted on the bus
 * ("step 1 is not a step of this run (0..0)", then resends): refused. */
static void test_max_steps_zero(void)
{
    expect_error("[run]\nmax_steps = 0\n[healing]\nplugin = x\n", NULL,
                 "(built-in):2: [run] max_steps = 0 is out of range [1, 10000000]", NULL);
    expect_error("[healing]\nplugin = x\n", "run.max_steps=0", "[run] max_steps (from --set) = 0 is out of range",
                 NULL);
}

/* GKeyFile merges a repeated section and keeps the last of a repeated key,
 * silently: both are refused, with both lines. */
static void test_duplicates(void)
{
    expect_error("[run]\nseed = 4\nname = a\n\n# the same key again\nseed = 5\n[healing]\nplugin = x\n", NULL,
                 "(built-in):6: key 'seed' in [run] already set at line 2", NULL);
    expect_error("[run]\nseed = 4\n[healing]\nplugin = x\n[run]\nname = b\n", NULL,
                 "(built-in):5: section [run] already begins at line 1", NULL);
    expect_error("[healing]\nplugin = x\n  plugin=y\n", NULL, "(built-in):3: key 'plugin' in [healing] already set at line 2",
                 NULL);
    /* the same key in two sections, and a --set of a key the file has, are fine */
    bct_error err = {0};
    const char *ov[] = {"run.seed=9"};
    bct_config *c = bct_config_load(NULL, "[run]\nseed = 4\n[domain]\nnx = 60\n[healing]\nplugin = x\nseed = 3\n",
                                    ov, 1, &err);
    CHECK(c && c->seed == 9, "one key per section, and an override: %s", c ? "" : err.msg);
    bct_config_destroy(c);
}

/* Value of key in the role's params, NULL when absent. */
static const char *param_value(const bct_config *c, int role, const char *key, int *line)
{
    static char buf[64];
    bct_params *p = bct_config_params(c, role);
    const char *v = NULL;
    for (size_t i = 0; i < p->n; i++)
        if (!strcmp(p->items[i].key, key)) {
            snprintf(buf, sizeof buf, "%s", p->items[i].value);
            v = buf, *line = p->items[i].line;
        }
    bct_params_destroy(p);
    return v;
}

/* [ROLE.PLUGIN] sections: the running plugin reads [ROLE] and its own
 * section; another plugin's section is ignored until plugin = names it, so
 * one line swaps the model; --set ROLE.KEY reaches the plugin section that
 * holds KEY; a key in both, or plugin/every there, is refused. */
static void test_plugin_sections(void)
{
    const char *text = "[healing]\nplugin = a\nshared = 1\n[healing.a]\nka = 2\n[healing.b]\nkb = 3\n";
    bct_error err = {0};
    int line = 0;
    bct_config *c = bct_config_load(NULL, text, NULL, 0, &err);
    CHECK(c != NULL, "plugin sections refused: %s", err.msg);
    if (c) {
        const char *ka = param_value(c, BCT_ROLE_HEALING, "ka", &line);
        CHECK(ka && !strcmp(ka, "2") && line == 5, "plugin a reads [healing.a] ka (line %d)", line);
        CHECK(param_value(c, BCT_ROLE_HEALING, "shared", &line) != NULL, "and [healing]");
        CHECK(param_value(c, BCT_ROLE_HEALING, "kb", &line) == NULL, "but not [healing.b]");
    }
    bct_config_destroy(c);
    const char *ov[] = {"healing.plugin=b", "healing.kb=7"};
    c = bct_config_load(NULL, text, ov, 2, &err);
    const char *kb = c ? param_value(c, BCT_ROLE_HEALING, "kb", &line) : NULL;
    CHECK(kb && !strcmp(kb, "7") && c && param_value(c, BCT_ROLE_HEALING, "ka", &line) == NULL,
          "--set healing.plugin=b swaps to [healing.b], --set healing.kb sets it there: %s", kb ? kb : err.msg);
    bct_config_destroy(c);
    expect_error("[healing]\nplugin = a\nka = 1\n[healing.a]\nka = 2\n", NULL,
                 "(built-in):5: [healing.a] ka: also set in [healing]", NULL);
    expect_error("[healing]\nplugin = a\n[healing.a]\nevery = 2\n", NULL, "[healing.a] every: belongs in [healing]",
                 NULL);
    expect_error("[healing]\nplugin = a\n[healing.]\nx = 1\n", NULL, "unknown section [healing.]", NULL);
    expect_error("[healing]\nplugin = a\n[physics.a]\nx = 1\n", NULL, "unknown section [physics.a]", NULL);
}

/* A FIFO as the config blocked in open() until something wrote to it; a
 * directory or a device is no config either. The alarm turns a hang into
 * a failure. */
static void test_not_regular(const char *dir)
{
    char fifo[600];
    snprintf(fifo, sizeof fifo, "%s/config-fifo.ini", dir);
    unlink(fifo);
    CHECK(mkfifo(fifo, 0600) == 0, "mkfifo %s", fifo);
    bct_error err = {0};
    alarm(20);
    bct_config *c = bct_config_load(fifo, NULL, NULL, 0, &err);
    alarm(0);
    CHECK(!c && strstr(err.msg, fifo) && strstr(err.msg, "is a FIFO, not a regular file"), "FIFO: %s", err.msg);
    bct_config_destroy(c);
    unlink(fifo);
    c = bct_config_load(dir, NULL, NULL, 0, &err);
    CHECK(!c && strstr(err.msg, dir) && strstr(err.msg, "is a directory, not a regular file"), "directory: %s",
          err.msg);
    bct_config_destroy(c);
    alarm(20);
    c = bct_config_load("/dev/zero", NULL, NULL, 0, &err);
    alarm(0);
    CHECK(!c && strstr(err.msg, "/dev/zero: is a device, not a regular file"), "device: %s", err.msg);
    bct_config_destroy(c);
}

/* 2048^3 sites passed the range check of nx, ny, nz and could not be
 * allocated: the memory estimate (sites x bytes per site of the plugins,
 * config.h) is compared with the machine's physical memory. */
static void test_memory(void)
{
    bct_error err = {0};
    bct_config *c = bct_config_load(NULL, "[domain]\nnx = 60\nny = 50\nnz = 40\nwound_radius_mm = 10\n[healing]\nplugin = ca-hcp\n",
                                    NULL, 0, &err);
    CHECK(c && bct_config_memory_bytes(c) == 120000.0 * 10, "60 x 50 x 40 ca-hcp: %.0f bytes (want 1200000): %s",
          c ? bct_config_memory_bytes(c) : -1, c ? "" : err.msg);
    bct_config_destroy(c);
    /* 10 (ca-hcp) + 85 (tgf-implicit) + 15 (prescribed) + 2 x 4 x (8 + 1) (two grids on the bus) */
    c = bct_config_load(NULL, "[domain]\nnx = 60\nny = 60\nnz = 60\n[mechanics]\nplugin = prescribed\n"
                        "[tgf]\nplugin = tgf-implicit\n[healing]\nplugin = ca-hcp\n", NULL, 0, &err);
    CHECK(c && bct_config_memory_bytes(c) == 216000.0 * 182, "60^3 prescribed + tgf + ca: %.0f bytes (want %.0f)",
          c ? bct_config_memory_bytes(c) : -1, 216000.0 * 182);
    bct_config_destroy(c);
    expect_error("[run]\nname = big\n[domain]\nnx = 2048\nny = 2048\nnz = 2048\n[tgf]\nplugin = tgf-implicit\n"
                 "[healing]\nplugin = ca-hcp\n", NULL,
                 "(built-in):4: [domain] nx, ny, nz = 2048 x 2048 x 2048: about 1048.0 GiB", "of physical memory");
    expect_error("[domain]\nny = 2048\nnz = 2048\n[tgf]\nplugin = tgf-implicit\n[healing]\nplugin = ca-hcp\n",
                 "domain.nx=2048", "(built-in):2: [domain] nx, ny, nz = 2048 x 2048 x 2048", NULL);
    const char *ov[] = {"domain.nx=2048", "domain.ny=2048", "domain.nz=2048"};
    c = bct_config_load(NULL, "[tgf]\nplugin = tgf-implicit\n[healing]\nplugin = ca-hcp\n", ov, 3, &err);
    CHECK(!c && strstr(err.msg, "(built-in): [domain] nx, ny, nz (from --set) = 2048 x 2048 x 2048: about 1048.0 GiB"),
          "2048^3 by --set: %s", c ? "accepted" : err.msg);
    bct_config_destroy(c);
}

int main(int argc, char **argv)
{
    test_good();
    test_max_steps_zero();
    test_duplicates();
    test_plugin_sections();
    test_not_regular(argc > 1 ? argv[1] : "/tmp");
    test_memory();
    test_ellipsoid();
    expect_error("[run]\nmax_stepz = 3\n[healing]\nplugin = x\n", NULL, ":2: [run] max_stepz", "unknown key");
    expect_error("[run]\nmax_steps = many\n[healing]\nplugin = x\n", NULL, ":2: [run] max_steps", "not an integer");
    expect_error("[run]\nmax_steps = -4\n[healing]\nplugin = x\n", NULL, "max_steps = -4", "out of range");
    expect_error("[run]\nscheme = chaotic\n[healing]\nplugin = x\n", NULL, "[run] scheme", "sequential, parallel");
    expect_error("[healing]\nplugin = x\n[bogus]\na = 1\n", NULL, ":3: unknown section [bogus]", NULL);
    expect_error("[mechanics]\nplugin = x\n", NULL, "needs a [healing] section", NULL);
    expect_error("[healing]\nevery = 2\n", NULL, "no 'plugin = NAME'", NULL);
    expect_error("[healing]\nplugin = x\n", "domain.nx=two", "[domain] nx (from --set)", "not an integer");
    expect_error("[healing]\nplugin = x\n", "domain.wound_radius_mm=40", "wound_radius_mm = 40", "does not fit");
    expect_error("[healing]\nplugin = x\n", "nodot=3", "expected section.key=value", NULL);
    expect_error("[healing]\nplugin = x\n", "domain.site_radius_mm=0", "site_radius_mm (from --set) = 0", "out of range");
    expect_error("[healing\nplugin = x\n", NULL, "(built-in)", NULL);
    /* A file that does not exist is named. */
    bct_error err = {0};
    bct_config *c = bct_config_load("/nonexistent/x.ini", NULL, NULL, 0, &err);
    CHECK(!c && strstr(err.msg, "/nonexistent/x.ini"), "missing file named: %s", err.msg);
    printf("%s\n", check_failures ? "test_config: FAILED" : "test_config: all checks passed");
    return check_failures ? 1 : 0;
}
