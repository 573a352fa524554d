/* test_ca_rules.c - the CA's rules and its plugin contract, several seeds:
 *  stages      edge mitosis fills one empty site per division; mobility keeps
 *              the cell count exactly; the active layer only draws; the
 *              redistribution fills exactly min(divisions, cavity) sites;
 *              nothing outside the wound is ever emptied;
 *  identity    fast and reference stages give the same lattice, step by
 *              step, with and without stress;
 *  determinism same seed => identical cavities, different seed => different;
 *  saveload    save at step 5, restore into a fresh instance of the .so,
 *              steps 6..10 bit-identical;
 *  params      bad values and unknown keys are errors naming the key;
 *  plugin      the table (abi, name, role), step 0 reports the initial
 *              sphere without running a stage.
 * argv[1] = path of ca-hcp.so for the plugin-level checks. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ca_run.h"

static size_t count_cells(const ca *c)
{
    size_t n = 0;
    for (size_t s = 0; s < c->h.n; s++)
        n += c->u[s];
    return n;
}

static int outside_intact(const ca *c)
{
    for (size_t s = 0; s < c->h.n; s++)
        if (!c->wound[s] && c->u[s] != 1)
            return 0;
    return 1;
}

/* 1 if every site that changed from before went 0 -> 1 */
static int only_filled(const unsigned char *before, const ca *c)
{
    for (size_t s = 0; s < c->h.n; s++)
        if (before[s] != c->u[s] && !(before[s] == 0 && c->u[s] == 1))
            return 0;
    return 1;
}

/* One CA step stage by stage, checking each stage's invariant. */
static void staged_step(ca *c, unsigned char *before, int ref)
{
    size_t n0 = count_cells(c), cav0 = c->n_cav;
    memcpy(before, c->u, c->h.n);
    size_t born = ref ? ca_ref_edge_mitosis(c) : ca_edge_mitosis(c);
    ca_update_cavity(c);
    CHECK(count_cells(c) == n0 + born && only_filled(before, c), "edge mitosis: %zu born", born);
    CHECK(c->n_cav == cav0 - born, "edge mitosis: cavity %zu -> %zu with %zu born", cav0, c->n_cav, born);
    size_t n1 = count_cells(c);
    ref ? ca_ref_cell_mobility(c) : ca_cell_mobility(c);
    ca_update_cavity(c);
    CHECK(count_cells(c) == n1, "mobility changed the cell count %zu -> %zu", n1, count_cells(c));
    CHECK(outside_intact(c), "mobility emptied a site outside the wound");
    memcpy(before, c->u, c->h.n);
    size_t ndiv = ref ? ca_ref_active_layer_mitosis(c) : ca_active_layer_mitosis(c);
    CHECK(memcmp(before, c->u, c->h.n) == 0, "active-layer mitosis changed u");
    for (size_t x = 0; x < ndiv; x++)
        CHECK(c->u[c->list2[x]] == 1, "a dividing site holds no cell");
    size_t cav1 = c->n_cav, want = ndiv < cav1 ? ndiv : cav1;
    size_t filled = ref ? ca_ref_cell_redistribution(c, c->list2, ndiv) : ca_cell_redistribution(c, c->list2, ndiv);
    ca_update_cavity(c);
    CHECK(filled == want && c->n_cav == cav1 - want, "redistribution: %zu divisions, %zu filled, cavity %zu -> %zu",
          ndiv, filled, cav1, c->n_cav);
    CHECK(only_filled(before, c) && outside_intact(c), "redistribution emptied a site");
    c->step++;
}

static void test_stages(void)
{
    for (int seed = 1; seed <= 3; seed++)
        for (int ref = 0; ref <= 1; ref++) {
            bct_domain d = ca_run_domain(30, 10, (uint64_t)seed);
            const char *kv[] = {ref ? "impl=reference" : "impl=fast"};
            ca *c = ca_run_make(&d, kv, 1);
            unsigned char *before = malloc(c->h.n);
            int steps = 0;
            while (c->n_cav > 0 && steps < 300)
                staged_step(c, before, ref), steps++;
            CHECK(c->n_cav == 0, "seed %d impl %d did not close in 300 steps", seed, ref);
            printf("stages seed %d %s: closed after %d steps\n", seed, ref ? "reference" : "fast", steps);
            free(before);
            ca_destroy(c);
        }
}

/* Fast and reference, same seed, compared after every step. */
static void test_identity(void)
{
    for (int seed = 1; seed <= 4; seed++)
        for (int stress = 0; stress <= 1; stress++) {
            bct_domain d = ca_run_domain(26, 9, (uint64_t)seed * 7);
            if (seed == 4) /* a wound cut by three faces of the box: the boundary rule */
                d.wound_center_mm[0] = 1, d.wound_center_mm[1] = 2, d.wound_center_mm[2] = 20;
            const char *kf[] = {"impl=fast"}, *kr[] = {"impl=reference"};
            ca *f = ca_run_make(&d, kf, 1), *r = ca_run_make(&d, kr, 1);
            bct_grid g, *gp = NULL;
            if (stress)
                ca_run_halfspace(&f->h, &g), gp = &g;
            int steps = 0, same = 1;
            bct_error err = {0};
            while ((f->n_cav > 0 || r->n_cav > 0) && steps < 300 && same) {
                CHECK(ca_step(f, gp, NULL, &err) == 0 && ca_step(r, gp, NULL, &err) == 0, "%s", err.msg);
                same = memcmp(f->u, r->u, f->h.n) == 0;
                steps++;
            }
            CHECK(same, "seed %d stress %d: fast and reference differ at step %d", seed, stress, steps);
            CHECK(f->n_cav == 0 && r->n_cav == 0, "seed %d: not closed", seed);
            printf("identity seed %d stress %d: identical for all %d steps\n", seed, stress, steps);
            if (stress)
                free(g.values);
            ca_destroy(f);
            ca_destroy(r);
        }
}

static void test_determinism(void)
{
    bct_domain d = ca_run_domain(30, 10, 5), e = ca_run_domain(30, 10, 6);
    ca *a = ca_run_make(&d, NULL, 0), *b = ca_run_make(&d, NULL, 0), *c = ca_run_make(&e, NULL, 0);
    const char *off[] = {"seed_offset=1"};
    ca *o = ca_run_make(&d, off, 1);
    bct_error err = {0};
    int diff_seed = 0, diff_off = 0;
    for (int s = 0; s < 20; s++) {
        ca_step(a, NULL, NULL, &err), ca_step(b, NULL, NULL, &err), ca_step(c, NULL, NULL, &err);
        ca_step(o, NULL, NULL, &err);
        CHECK(a->n_cav == b->n_cav && memcmp(a->cav, b->cav, a->n_cav * sizeof *a->cav) == 0,
              "same seed, different cavity at step %d", s + 1);
        diff_seed |= a->n_cav != c->n_cav || memcmp(a->u, c->u, a->h.n) != 0;
        diff_off |= a->n_cav != o->n_cav || memcmp(a->u, o->u, a->h.n) != 0;
    }
    CHECK(diff_seed, "seeds 5 and 6 gave the same 20 steps");
    CHECK(diff_off, "seed_offset=1 gave the same 20 steps");
    ca_destroy(a), ca_destroy(b), ca_destroy(c), ca_destroy(o);
}

/* The TGF-driven layer with a field that is 1 exactly on the geometric
 * layer (cells within layer_sites steps of the cavity) and 0 elsewhere must
 * reproduce the geometric run draw for draw; an all-zero field must leave
 * only edge divisions; c_min above the field switches the layer off. */
static void layer_field(const ca *c, float *f)
{
    const bct_hcp *h = &c->h;
    int L = c->par.layer_sites;
    unsigned char *dist = malloc(h->n);
    for (size_t s = 0; s < h->n; s++)
        dist[s] = c->u[s] ? 255 : 0;
    for (int d = 1; d <= L; d++)
        for (int k = 0; k < h->nz; k++)
            for (int j = 0; j < h->ny; j++)
                for (int i = 0; i < h->nx; i++) {
                    size_t s = bct_hcp_index(h, i, j, k), nb[BCT_HCP_NB];
                    if (dist[s] != 255)
                        continue;
                    int m = bct_hcp_neighbors(h, i, j, k, nb);
                    for (int q = 0; q < m; q++)
                        if (dist[nb[q]] == d - 1) {
                            dist[s] = (unsigned char)d;
                            break;
                        }
                }
    for (size_t s = 0; s < h->n; s++)
        f[s] = c->u[s] && dist[s] != 255 ? 1.0f : 0.0f;
    free(dist);
}

static void test_tgf_layer(void)
{
    for (int seed = 1; seed <= 2; seed++) {
        bct_domain d = ca_run_domain(24, 8, (uint64_t)seed);
        const char *kt[] = {"active_layer=tgf", "c_min=0.5"};
        ca *geo = ca_run_make(&d, NULL, 0), *tgf = ca_run_make(&d, kt, 2);
        bct_grid g = {.layout = BCT_GRID_LATTICE, .nx = 24, .ny = 24, .nz = 24, .max_value = 1};
        g.values = malloc(geo->h.n * sizeof(float));
        bct_error err = {0};
        int same = 1, steps = 0;
        while (geo->n_cav > 0 && same && steps < 200) {
            /* stage by stage, so the field sees the cavity after mobility */
            ca *both[2] = {geo, tgf};
            size_t ndiv[2];
            for (int x = 0; x < 2; x++) {
                ca *c = both[x];
                ca_edge_mitosis(c);
                ca_update_cavity(c);
                ca_cell_mobility(c);
                ca_update_cavity(c);
                if (x == 1)
                    layer_field(c, g.values);
                c->tgf = x == 1 ? &g : NULL;
                ndiv[x] = ca_active_layer_mitosis(c);
                c->tgf = NULL;
                ca_cell_redistribution(c, c->list2, ndiv[x]);
                ca_update_cavity(c);
                c->step++;
            }
            same = memcmp(geo->u, tgf->u, geo->h.n) == 0 && ndiv[0] == ndiv[1];
            steps++;
        }
        CHECK(same, "seed %d: tgf layer = geometric layer differs at step %d", seed, steps);
        /* a zero field: no layer divisions at all */
        memset(g.values, 0, geo->h.n * sizeof(float));
        ca *z = ca_run_make(&d, kt, 2);
        size_t layer = 0;
        for (int s = 0; s < 10; s++) {
            ca_step(z, NULL, &g, &err);
            layer += z->last_layer_divisions;
        }
        CHECK(layer == 0 && z->n_cav > 0, "zero TGF field: %zu layer divisions", layer);
        /* field 1 everywhere but c_min above it: also none */
        const char *kh[] = {"active_layer=tgf", "c_min=1.5"};
        ca *hi = ca_run_make(&d, kh, 2);
        for (size_t s = 0; s < geo->h.n; s++)
            g.values[s] = 1.0f;
        ca_step(hi, NULL, &g, &err);
        CHECK(hi->last_layer_divisions == 0, "c_min above the field: %zu divisions", hi->last_layer_divisions);
        /* and c_min below it: every cell of the box may divide */
        const char *kl[] = {"active_layer=tgf", "c_min=0.5"};
        ca *lo = ca_run_make(&d, kl, 2);
        ca_step(lo, NULL, &g, &err);
        double frac = (double)lo->last_layer_divisions / (double)(lo->h.n - lo->n_wound);
        CHECK(frac > 0.04 && frac < 0.06, "field 1 everywhere: %.4f of the cells divide (alpha0 = 0.05)", frac);
        printf("tgf layer seed %d: identical to geometric for %d steps\n", seed, steps);
        free(g.values);
        ca_destroy(geo), ca_destroy(tgf), ca_destroy(z), ca_destroy(hi), ca_destroy(lo);
    }
}

/* ---- plugin-level: through the .so's operations table ---- */

static void *make(const bct_plugin *pl, const bct_domain *d)
{
    bct_params *p = bct_params_create("t.ini", "healing", NULL, 0);
    bct_error err = {0};
    void *self = NULL;
    CHECK(pl->create(d, p, &self, &err) == 0, "create: %s", err.msg);
    bct_params_destroy(p);
    return self;
}


static void test_plugin(const char *path)
{
    const bct_plugin *pl = ca_run_load_plugin(path);
    CHECK(pl->abi == BCT_PLUGIN_ABI && !strcmp(pl->name, "ca-hcp") && !strcmp(pl->role, "healing"), "table");
    CHECK(pl->save && pl->load, "save/load present");
    for (int seed = 1; seed <= 3; seed++) {
        bct_domain d = ca_run_domain(30, 10, (uint64_t)seed);
        void *a = make(pl, &d), *b = make(pl, &d);
        bct_error err = {0};
        bct_outputs oa, ob;
        bct_inputs in = {.step = 0};
        memset(&oa, 0, sizeof oa);
        CHECK(pl->step(a, &in, &oa, &err) == 0, "step 0: %s", err.msg);
        ca *ca_a = a;
        CHECK((size_t)oa.cavity.n == ca_a->n_wound && !oa.cavity.closed && ca_a->step == 0,
              "step 0 must report the initial sphere (%d sites of %zu)", oa.cavity.n, ca_a->n_wound);
        CHECK(oa.cavity.cells == (int64_t)(ca_a->h.n - ca_a->n_wound), "cells at step 0");
        ca_run_store st = {.n = 0};
        bct_state_writer w = {&st, ca_run_put};
        bct_state_reader r = {&st, ca_run_get};
        bct_cavity saved[11];
        int32_t *keep[11][3];
        for (int s = 1; s <= 10; s++) {
            in.step = s;
            CHECK(pl->step(a, &in, &oa, &err) == 0, "step %d: %s", s, err.msg);
            saved[s] = oa.cavity;
            for (int q = 0; q < 3; q++) {
                const int32_t *src = q == 0 ? oa.cavity.i : q == 1 ? oa.cavity.j : oa.cavity.k;
                keep[s][q] = malloc((size_t)oa.cavity.n * 4 + 4);
                memcpy(keep[s][q], src, (size_t)oa.cavity.n * 4);
            }
            saved[s].i = keep[s][0], saved[s].j = keep[s][1], saved[s].k = keep[s][2];
            if (s == 5)
                CHECK(pl->save(a, &w) == 0, "save");
        }
        CHECK(pl->load(b, &r) == 0, "load");
        for (int s = 6; s <= 10; s++) {
            in.step = s;
            memset(&ob, 0, sizeof ob);
            CHECK(pl->step(b, &in, &ob, &err) == 0, "restored step %d: %s", s, err.msg);
            CHECK(ca_run_same_cavity(&ob.cavity, &saved[s]), "seed %d: restored run differs at step %d", seed, s);
        }
        /* a state with an emptied site outside the wound is refused */
        for (int i = 0; i < st.n; i++)
            if (!strcmp(st.b[i].name, "u"))
                ((unsigned char *)st.b[i].data)[0] = 0;
        CHECK(pl->load(b, &r) == -1, "load accepted a state emptying a site outside the wound");
        ca_run_store_free(&st);
        for (int s = 1; s <= 10; s++)
            for (int q = 0; q < 3; q++)
                free(keep[s][q]);
        pl->destroy(a);
        pl->destroy(b);
    }
}

static void expect_error(const char *kv, const char *needle)
{
    bct_domain d = ca_run_domain(20, 5, 1);
    const char *k[] = {kv};
    bct_params *p = bct_params_create("bad.ini", "healing", k, 1);
    bct_error err = {0};
    ca *c = NULL;
    int rc = ca_create(&d, p, &c, &err);
    if (rc == 0)
        rc = bct_params_check_unused(p, &err);
    CHECK(rc == -1 && strstr(err.msg, needle), "%s: expected an error naming '%s', got rc %d '%s'", kv, needle, rc,
          err.msg);
    ca_destroy(c);
    bct_params_destroy(p);
}

static void test_params(void)
{
    expect_error("lambda=2", "lambda");
    expect_error("lambda=0", "lambda");
    expect_error("p_edge=abc", "p_edge");
    expect_error("p_edge=-0.1", "p_edge");
    expect_error("mobility_steps=-1", "mobility_steps");
    expect_error("mobility_steps=2.5", "mobility_steps");
    expect_error("alpha0=0.98", "alpha0 + alpha1");
    expect_error("active_layer=fuzzy", "active_layer");
    expect_error("active_layer_mm=-1", "active_layer_mm");
    expect_error("active_layer_mm=1000", "active_layer_mm");
    expect_error("noise=2", "noise");
    expect_error("redistribution_steps=-3", "redistribution_steps");
    expect_error("impl=magic", "impl");
    expect_error("colour=blue", "colour");
    bct_domain d = ca_run_domain(20, 5, 1);
    bct_params *p = bct_params_create("t.ini", "healing", NULL, 0);
    bct_error err = {0};
    ca *c = NULL;
    d.site_radius_mm = 0;
    CHECK(ca_create(&d, p, &c, &err) == -1 && strstr(err.msg, "site_radius_mm"), "r = 0: %s", err.msg);
    d = ca_run_domain(20, 5, 1);
    d.nz = 2;
    CHECK(ca_create(&d, p, &c, &err) == -1 && strstr(err.msg, "dimension"), "nz = 2: %s", err.msg);
    /* tgf layer without a TGF input is an error at step time */
    const char *kv[] = {"active_layer=tgf"};
    d = ca_run_domain(20, 5, 1);
    c = ca_run_make(&d, kv, 1);
    CHECK(ca_step(c, NULL, NULL, &err) == -1 && strstr(err.msg, "tgf"), "tgf without input: %s", err.msg);
    ca_destroy(c);
    bct_params_destroy(p);
}

int main(int argc, char **argv)
{
    test_stages();
    test_identity();
    test_determinism();
    test_tgf_layer();
    test_params();
    if (argc > 1)
        test_plugin(argv[1]);
    else
        CHECK(0, "no plugin path given");
    printf("rules: %d failure(s)\n", check_failures);
    return check_failures ? 1 : 0;
}
