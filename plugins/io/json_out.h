/* json_out.h - the few helpers every JSON file bct writes shares, on top of
 * json-glib's JsonBuilder: numbers that may be undefined (JSON has no NaN:
 * they become null) and writing the finished document to a file. The
 * escaping of strings is json-glib's. */
#ifndef BCT_JSON_OUT_H
#define BCT_JSON_OUT_H

#include <json-glib/json-glib.h>

#include "bct_plugin.h"

/* "key": v, or "key": null when v is NaN or infinite. */
void bct_json_number(JsonBuilder *b, const char *key, double v);
/* "key": "s" ("" for NULL). */
void bct_json_string(JsonBuilder *b, const char *key, const char *s);
void bct_json_bool(JsonBuilder *b, const char *key, int v);
void bct_json_int(JsonBuilder *b, const char *key, long long v);

/* Writes the builder's root, indented, to path. Does not take b. Returns 0,
 * or -1 with err naming the file. */
int bct_json_write(JsonBuilder *b, const char *path, bct_error *err);

#endif
