/* test_json_names.c - bct diagnose's JSON is valid JSON whatever the data
 * file is called: for names with a quote and a backslash (pa"t\h.csv), a
 * newline, a tab and non-ASCII letters, the file parses (json-glib's own
 * parser) and its "data" field is the name byte for byte, "png" the PNG
 * beside the JSON, and the extended config beside it still loads (the name
 * is in its first comment line: a newline there ended the comment). Before
 * json-glib the names were printed unescaped and pa"t\h.csv gave a file no
 * JSON parser reads.
 * Usage: test_json_names BCT_DIAGNOSE CONFIG WORKDIR */
#include "check.h"
#include "config.h"

#include <json-glib/json-glib.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

int check_failures = 0;

static int write_csv(const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fputs("day,volume_cm3\n0,60\n13,34.5\n43,8.5\n", f);
    return fclose(f);
}

/* Runs bct-diagnose on data, JSON to json; argv, not a shell: the names stay intact. */
static int diagnose(const char *tool, const char *config, const char *data, const char *json, const char *dir)
{
    char *argv[] = {(char *)tool, "--config", (char *)config, "--data", (char *)data, "--seeds", "1",
                    "--lattice", "12", "--json", (char *)json, NULL};
    int status = -1;
    GError *ge = NULL;
    char *out = NULL, *err = NULL;
    if (!g_spawn_sync(dir, argv, NULL, G_SPAWN_DEFAULT, NULL, NULL, &out, &err, &status, &ge)) {
        fprintf(stderr, "cannot run %s: %s\n", tool, ge->message);
        g_error_free(ge);
        return -1;
    }
    if (!g_spawn_check_wait_status(status, NULL))
        fprintf(stderr, "%s exited with status %d:\n%s%s\n", tool, status, out, err);
    g_free(out), g_free(err);
    return g_spawn_check_wait_status(status, NULL) ? 0 : -1;
}

static void check_json(const char *json, const char *data, const char *png)
{
    JsonParser *p = json_parser_new();
    GError *ge = NULL;
    int ok = json_parser_load_from_file(p, json, &ge);
    CHECK(ok, "%s (data file `%s`) does not parse as JSON: %s", json, data, ge ? ge->message : "");
    g_clear_error(&ge);
    JsonNode *root = ok ? json_parser_get_root(p) : NULL;
    JsonObject *o = root && JSON_NODE_HOLDS_OBJECT(root) ? json_node_get_object(root) : NULL;
    CHECK(!ok || o, "%s: the root is not an object", json);
    if (o) {
        const char *d = json_object_get_string_member(o, "data");
        const char *g = json_object_get_string_member(o, "png");
        CHECK(d && !strcmp(d, data), "\"data\" is `%s`, the file is `%s`", d ? d : "(none)", data);
        CHECK(g && !strcmp(g, png), "\"png\" is `%s`, want `%s`", g ? g : "(none)", png);
        CHECK(json_object_has_member(o, "candidates") && json_object_has_member(o, "gain"),
              "%s: candidates or gain missing", json);
    }
    g_object_unref(p);
}

/* nameI-extended.ini, written beside the JSON, loads as a config. */
static void check_extended(const char *dir, size_t i)
{
    char name[64];
    snprintf(name, sizeof name, "name%zu-extended.ini", i);
    char *path = g_build_filename(dir, name, NULL);
    bct_error err = {0};
    bct_config *c = bct_config_load(path, NULL, NULL, 0, &err);
    CHECK(c, "the extended config does not load: %s", err.msg);
    bct_config_destroy(c);
    g_free(path);
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: test_json_names BCT_DIAGNOSE CONFIG WORKDIR\n");
        return 2;
    }
    const char *names[] = {"pa\"t\\h.csv", "new\nline.csv", "tab\there.csv", "cavit\xc3\xa9-\xe6\xb8\xac.csv"};
    mkdir(argv[3], 0755);
    for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
        char json[64], png[64];
        snprintf(json, sizeof json, "name%zu.json", i);
        snprintf(png, sizeof png, "name%zu.png", i);
        char *csv = g_build_filename(argv[3], names[i], NULL), *jpath = g_build_filename(argv[3], json, NULL);
        remove(jpath);
        CHECK(write_csv(csv) == 0, "cannot write %s", csv);
        if (diagnose(argv[1], argv[2], names[i], json, argv[3]) == 0) {
            check_json(jpath, names[i], png);
            check_extended(argv[3], i);
        }
        else
            CHECK(0, "bct diagnose failed on the data file `%s`", names[i]);
        g_free(csv), g_free(jpath);
    }
    if (check_failures)
        fprintf(stderr, "test_json_names: %d failures\n", check_failures);
    else
        printf("test_json_names: ok\n");
    return check_failures ? 1 : 0;
}
