/* json_out.c - the JSON helpers of json_out.h (json-glib). */
#include "json_out.h"

#include <math.h>

void bct_json_number(JsonBuilder *b, const char *key, double v)
{
    json_builder_set_member_name(b, key);
    if (isfinite(v))
        json_builder_add_double_value(b, v);
    else
        json_builder_add_null_value(b);
}

void bct_json_string(JsonBuilder *b, const char *key, const char *s)
{
    json_builder_set_member_name(b, key);
    json_builder_add_string_value(b, s ? s : "");
}

void bct_json_bool(JsonBuilder *b, const char *key, int v)
{
    json_builder_set_member_name(b, key);
    json_builder_add_boolean_value(b, v != 0);
}

void bct_json_int(JsonBuilder *b, const char *key, long long v)
{
    json_builder_set_member_name(b, key);
    json_builder_add_int_value(b, v);
}

int bct_json_write(JsonBuilder *b, const char *path, bct_error *err)
{
    JsonNode *root = json_builder_get_root(b);
    if (!root)
        return bct_error_set(err, "%s: no JSON document to write (unbalanced builder)", path);
    JsonGenerator *g = json_generator_new();
    json_generator_set_root(g, root);
    json_generator_set_pretty(g, TRUE);
    json_generator_set_indent(g, 1);
    GError *ge = NULL;
    int ok = json_generator_to_file(g, path, &ge);
    if (!ok)
        bct_error_set(err, "%s: cannot write the JSON: %s", path, ge ? ge->message : "unknown error");
    g_clear_error(&ge);
    g_object_unref(g);
    json_node_unref(root);
    return ok ? 0 : -1;
}
