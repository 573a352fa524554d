/* test_output.c - owned copies of plugin outputs and checkpoints keep a
 * strain grid's healed-breast outcome: bct_output_copy_set deep-copies the
 * values and the skin (the plugin's arrays may change right after), the copy
 * points at its own storage, clear frees it (LeakSanitizer in build-asan);
 * a checkpoint written from a plugin's output reads back the identical
 * outcome, and a grid without one reads back without one.
 * Usage: test_output WORKDIR */
#include "check.h"
#include "checkpoint.h"
#include "output.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int check_failures;

static float values[8], skin[2 * BCT_SKIN_STRIDE];
static bct_outcome outcome;

static bct_outputs strain_output(int with_outcome)
{
    for (int i = 0; i < 8; i++)
        values[i] = 0.5f * (float)i;
    for (int i = 0; i < 2 * BCT_SKIN_STRIDE; i++)
        skin[i] = (float)i - 3.25f;
    for (int q = 0; q < BCT_OUTCOME_N; q++)
        outcome.values[q] = q * 1.5 - 2;
    outcome.n_skin = 2, outcome.skin = skin;
    bct_outputs out;
    memset(&out, 0, sizeof out);
    out.grid = (bct_grid){.layout = BCT_GRID_LATTICE, .nx = 2, .ny = 2, .nz = 2, .quantity = "strain_energy",
                          .unit = "1", .unit_raw = "J/m^3", .max_value = 3, .values = values,
                          .outcome = with_outcome ? &outcome : NULL};
    return out;
}

/* k holds the outcome strain_output made, in its own storage. */
static void check_outcome(const bct_output_copy *k, const char *what)
{
    const bct_outcome *o = k->grid.outcome;
    CHECK(o == &k->outcome, "%s: the copy's outcome is not its own", what);
    CHECK(o && o->skin != skin, "%s: the skin is the plugin's array, not a copy", what);
    CHECK(o && o->n_skin == 2 && memcmp(o->skin, skin, sizeof skin) == 0, "%s: skin differs", what);
    CHECK(o && memcmp(o->values, outcome.values, sizeof outcome.values) == 0, "%s: values differ", what);
}

static void test_copy(void)
{
    bct_outputs out = strain_output(1);
    bct_output_copy k;
    bct_output_copy_init(&k);
    CHECK(bct_output_copy_set(&k, 4, 0, &out) == 0, "copy_set failed");
    check_outcome(&k, "copy");
    skin[3] = 99, outcome.values[0] = 99; /* the plugin's next step */
    CHECK(k.outcome.skin[3] == 0.0f - 0.25f && k.outcome.values[0] == -2, "the copy followed the plugin");
    out = strain_output(0);
    CHECK(bct_output_copy_set(&k, 5, 0, &out) == 0 && k.grid.outcome == NULL, "a grid without outcome copied with one");
    bct_output_copy_clear(&k);
    CHECK(k.grid.outcome == NULL && k.outcome.skin == NULL, "clear left the outcome");
}

static void test_checkpoint(const char *dir)
{
    static const bct_plugin ops = {.abi = BCT_PLUGIN_ABI, .name = "test", .role = "mechanics"};
    bct_error err = {0};
    for (int with = 1; with >= 0; with--) {
        bct_outputs out = strain_output(with);
        /* As component.c does: the plugin's grid, not a copy. */
        bct_output_copy ko = {.step = 6 + with, .grid = out.grid};
        CHECK(bct_checkpoint_write(dir, "mechanics", 6 + with, &ops, NULL, &ko, &err) == 0, "write: %s", err.msg);
        bct_output_copy back;
        CHECK(bct_checkpoint_read(dir, "mechanics", 6 + with, &ops, NULL, &back, &err) == 0, "read: %s", err.msg);
        if (with)
            check_outcome(&back, "checkpoint");
        else
            CHECK(back.grid.outcome == NULL, "checkpoint of a grid without outcome read back with one");
        CHECK(back.grid.values && back.grid.values[7] == 3.5f, "checkpoint grid values");
        bct_output_copy_clear(&back);
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_output WORKDIR\n");
        return 2;
    }
    mkdir(argv[1], 0755);
    test_copy();
    test_checkpoint(argv[1]);
    if (check_failures)
        return 1;
    printf("output: all checks passed\n");
    return 0;
}
