/* test_plugin_load.c - plugin loading: good, missing, wrong ABI, wrong role;
 * every refusal names the file and the expected and found values. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plugin_load.h"

static int failures;

static void check(int cond, const char *what, const char *msg)
{
    if (!cond) {
        failures++;
        fprintf(stderr, "FAIL: %s (message: %s)\n", what, msg);
    }
}

int main(void)
{
    bct_loaded_plugin lp;
    bct_error err = {0};

    int rc = bct_plugin_open("test-heal", "healing", &lp, &err);
    check(rc == 0 && lp.ops && strcmp(lp.ops->name, "test-heal") == 0, "good plugin loads", err.msg);
    check(rc == 0 && strstr(lp.path, "test-heal.so") != NULL, "path of the loaded file", lp.path);
    bct_plugin_close(&lp);

    rc = bct_plugin_open("no-such-model", "healing", &lp, &err);
    check(rc == -1 && strstr(err.msg, "no-such-model") && strstr(err.msg, "BCT_PLUGIN_PATH"),
          "missing plugin named with the search path", err.msg);

    rc = bct_plugin_open("test-badabi", "healing", &lp, &err);
    char expected[32];
    snprintf(expected, sizeof expected, "expected %d", BCT_PLUGIN_ABI);
    check(rc == -1 && strstr(err.msg, "test-badabi.so") && strstr(err.msg, "ABI 99") &&
              strstr(err.msg, expected),
          "wrong ABI: file, found and expected", err.msg);

    rc = bct_plugin_open("test-mech", "healing", &lp, &err);
    check(rc == -1 && strstr(err.msg, "test-mech.so") && strstr(err.msg, "role 'mechanics'") &&
              strstr(err.msg, "expected 'healing'"),
          "wrong role: file, found and expected", err.msg);

    rc = bct_plugin_open("../evil", "healing", &lp, &err);
    check(rc == -1 && strstr(err.msg, "plain name"), "a path is not a plugin name", err.msg);

    printf("%s\n", failures ? "test_plugin_load: FAILED" : "test_plugin_load: all checks passed");
    return failures ? 1 : 0;
}
