/* fuzz_config.c - libFuzzer target: the config reader. Input: INI text, then
 * optionally a NUL byte and --set overrides separated by newlines. The text
 * goes through bct_config_load(NULL, text, overrides) exactly as `bct run`
 * and `bct check` pass it; an accepted config then hands every role section
 * to a plugin-like reader that tries each typed getter on each key. */
#include <glib.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

/* Tries every getter on every key, as a plugin with unknown keys would. */
static void fuzz_params(bct_params *p)
{
    static const char *const choices[] = {"a", "b", "yes", NULL};
    bct_error err = {0};
    for (size_t i = 0; i < p->n; i++) {
        const char *key = p->items[i].key, *s;
        double d;
        long l;
        int b, c;
        bct_params_double(p, key, 0, -1e300, 1e300, &d, &err);
        bct_params_int(p, key, 0, -100, 100, &l, &err);
        bct_params_bool(p, key, 0, &b, &err);
        bct_params_choice(p, key, "a", choices, &c, &err);
        bct_params_string(p, key, "", &s, &err);
    }
    bct_params_double(p, "absent", 1.5, 0, 2, &(double){0}, &err);
    bct_params_check_unused(p, &err);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1), *ov[8];
    if (!text)
        return 0;
    memcpy(text, data, size);
    text[size] = 0;
    int nov = 0;
    size_t tl = strlen(text);
    for (char *q = tl < size ? text + tl + 1 : NULL; q && nov < 8;) {
        ov[nov++] = q;
        char *nl = strchr(q, '\n');
        if (nl)
            *nl = 0;
        q = nl ? nl + 1 : NULL;
    }
    bct_error err = {0};
    bct_config *c = bct_config_load(NULL, text, (const char *const *)ov, nov, &err);
    if (c) {
        for (int r = 0; r < BCT_NROLES; r++)
            if (c->role[r].present) {
                bct_params *p = bct_config_params(c, r);
                fuzz_params(p);
                bct_params_destroy(p);
            }
        g_free(bct_config_to_text(c));
        bct_config_destroy(c);
    } else if (!err.msg[0]) {
        abort(); /* a refused config must say why */
    }
    free(text);
    return 0;
}
