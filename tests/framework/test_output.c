/* test_output.c - owned copies of plugin outputs and checkpoints keep a
 * strain grid's healed-breast outcome: bct_output_copy_set deep-copies the
 * values and the skin (the plugin's arrays may change right after), the copy
 * points at its own storage, clear frees it (LeakSanitizer in build-asan);
 * a checkpoint written from a plugin's output reads back the identical
 * outcome, and a grid without one reads back without one. A checkpoint with
 * one bit flipped, at every byte of the file in turn, either fails
 * bct_checkpoint_verify (and bct_checkpoint_read) or reads back exactly what
 * was written (the flip hit unused space): no flip changes a value, the
 * plugin's state or an attribute silently (before the checksums most did).
 * Usage: test_output WORKDIR */
#include "check.h"
#include "checkpoint.h"
#include "output.h"

#include <hdf5.h>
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

static unsigned char blob[300], blob_back[300];

static int save_blob(void *self, bct_state_writer *w)
{
    (void)self;
    return w->put(w->ctx, "blob", blob, sizeof blob);
}

static int load_blob(void *self, bct_state_reader *r)
{
    (void)self;
    return r->get(r->ctx, "blob", blob_back, sizeof blob_back);
}

/* 1 when k holds what strain_output(1) made, at step 8, and blob_back blob. */
static int same_as_written(const bct_output_copy *k)
{
    const bct_grid *g = &k->grid;
    const bct_outcome *o = g->outcome;
    return k->step == 8 && g->nx == 2 && g->ny == 2 && g->nz == 2 && g->layout == BCT_GRID_LATTICE &&
           g->max_value == 3 && !memcmp(g->values, values, sizeof values) && o && o->n_skin == 2 &&
           !memcmp(o->skin, skin, sizeof skin) && !memcmp(o->values, outcome.values, sizeof outcome.values) &&
           !strcmp(g->quantity, "strain_energy") && !strcmp(g->unit, "1") && !strcmp(g->unit_raw, "J/m^3") &&
           g->origin_mm[0] == 0 && g->spacing_mm[0] == 0 && !memcmp(blob, blob_back, sizeof blob);
}

static void test_checkpoint_flips(const char *dir)
{
    static const bct_plugin ops = {.abi = BCT_PLUGIN_ABI, .name = "test", .role = "healing",
                                   .save = save_blob, .load = load_blob};
    bct_error err = {0};
    for (size_t i = 0; i < sizeof blob; i++)
        blob[i] = (unsigned char)(i * 7 + 1);
    bct_outputs out = strain_output(1);
    bct_output_copy ko = {.step = 8, .grid = out.grid};
    CHECK(bct_checkpoint_write(dir, "flip", 8, &ops, NULL, &ko, &err) == 0, "write: %s", err.msg);
    char path[1024];
    snprintf(path, sizeof path, "%s/flip-000008.h5", dir);
    FILE *f = fopen(path, "rb");
    static unsigned char file[1 << 16];
    size_t n = f ? fread(file, 1, sizeof file, f) : 0;
    if (f)
        fclose(f);
    CHECK(n > 0 && n < sizeof file, "%s: %zu bytes", path, n);
    int undetected = 0, detected = 0;
    /* Under the sanitizers (the whole stack unwound at every malloc, no
     * HDF5 free lists: 300 s for every byte) every 3rd byte, which still
     * crosses every structure of the file. */
    size_t stride = getenv("BCT_SANITIZE") && !strcmp(getenv("BCT_SANITIZE"), "1") ? 3 : 1;
    for (size_t at = 0; at < n && n < sizeof file; at += stride) {
        file[at] ^= 0x10;
        f = fopen(path, "wb");
        fwrite(file, 1, n, f);
        fclose(f);
        file[at] ^= 0x10;
        bct_output_copy back;
        memset(blob_back, 0, sizeof blob_back);
        if (bct_checkpoint_verify(dir, "flip", 8, &err) != 0) {
            detected++;
            CHECK(strstr(err.msg, path) != NULL, "the message names the file: %s", err.msg);
            CHECK(bct_checkpoint_read(dir, "flip", 8, &ops, NULL, &back, &err) != 0, "read accepts what verify refused");
        } else if (bct_checkpoint_read(dir, "flip", 8, &ops, NULL, &back, &err) != 0 || !same_as_written(&back)) {
            if (undetected++ < 5)
                fprintf(stderr, "flip at byte %zu of %zu: verified, but read back different (%s)\n", at, n, err.msg);
        }
        bct_output_copy_clear(&back);
    }
    CHECK(undetected == 0, "%d of %zu flips passed verification and changed what was read", undetected,
          (n + stride - 1) / stride);
    printf("checkpoint flips: %zu bytes, every %zu: %d detected, %d undetected changes\n", n, stride, detected,
           undetected);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_output WORKDIR\n");
        return 2;
    }
    mkdir(argv[1], 0755);
    /* No HDF5 free lists: every block goes back to malloc, so LeakSanitizer
     * reports a leak with its own stack, not that of the block's first use.
     * HDF5 1.10.8 leaks an object header that fails its checksum, which the
     * flips below provoke thousands of times (lsan.supp: leak:H5O_protect). */
    H5set_free_list_limits(0, 0, 0, 0, 0, 0);
    test_copy();
    test_checkpoint(argv[1]);
    test_checkpoint_flips(argv[1]);
    if (check_failures)
        return 1;
    printf("output: all checks passed\n");
    return 0;
}
