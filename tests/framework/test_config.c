/* test_config.c - the config reader refuses bad input with a message that
 * names the file, the line, the section and the key; good input parses. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

int main(void)
{
    test_good();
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
