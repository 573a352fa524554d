/* test_fe_plugin.c - the neohookean and linear-elastic plugins through their
 * operations table: the published grid, the cavity from the healing side,
 * re-solves (against solves from zero), files, checkpoints, the HDF5 label path, errors, mesh
 * refinement, the two laws compared, and the side of the cavity where the
 * strain energy is larger. Run as: test_fe_plugin <case>. */
#include <dlfcn.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cavity.h"
#include "fe_plugin.h"
#include "fe_testutil.h"

/* The empty sites within radius of the wound centre (shifted along x). */
typedef struct sphere_cavity {
    bct_cavity c;
    int32_t *buf;
} sphere_cavity;

static void make_cavity(const bct_domain *d, double radius, double shift_x, sphere_cavity *s)
{
    double shift[3] = {shift_x, 0, 0};
    CHECK(fe_lattice_sphere(d, shift, radius, &s->c) == 0, "fe_lattice_sphere");
    s->buf = s->c.i;
}

static int make(int law, const bct_domain *d, const char *const *kv, size_t n, fe_plugin_state **st, bct_error *err)
{
    bct_params *p = bct_params_create("test.conf", "mechanics", kv, n);
    void *self = NULL;
    int rc = fe_plugin_create(law, d, p, &self, err);
    if (rc == 0 && bct_params_check_unused(p, err)) {
        fe_plugin_destroy(self);
        rc = -1;
    }
    bct_params_destroy(p);
    *st = self;
    return rc;
}

static const char *const coarse[] = {"voxel_mm=10"};

/* The ABI: both shared objects export their table; a step publishes the
 * normalised strain energy on the whole lattice. */
static int test_abi(void)
{
    static const char *const names[] = {"neohookean", "linear-elastic"};
    bct_domain d = fe_test_domain();
    for (int q = 0; q < 2; q++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s.so", BCT_PLUGIN_DIR, names[q]);
        void *so = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        CHECK(so != NULL, "%s", dlerror());
        if (!so)
            continue;
        bct_plugin_entry_fn entry = (bct_plugin_entry_fn)dlsym(so, BCT_PLUGIN_ENTRY);
        const bct_plugin *pl = entry();
        CHECK(pl->abi == BCT_PLUGIN_ABI && !strcmp(pl->name, names[q]) && !strcmp(pl->role, "mechanics"), "table");
        bct_params *p = bct_params_create("t", "mechanics", coarse, 1);
        bct_error err = {0};
        void *self;
        CHECK(pl->create(&d, p, &self, &err) == 0, "%s", err.msg);
        bct_inputs in;
        bct_outputs out;
        memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
        CHECK(pl->step(self, &in, &out, &err) == 0, "%s", err.msg);
        const bct_grid *g = &out.grid;
        size_t n = (size_t)g->nx * g->ny * g->nz, nz = 0;
        float mx = 0, mn = 1;
        for (size_t s = 0; s < n; s++)
            mx = fmaxf(mx, g->values[s]), mn = fminf(mn, g->values[s]), nz += g->values[s] > 0;
        printf("abi %s: grid %dx%dx%d %s [%s], max %.4g %s, %zu nonzero sites, metric %.4g\n", names[q], g->nx, g->ny,
               g->nz, g->quantity, g->unit, g->max_value, g->unit_raw, nz, out.metric);
        CHECK(g->layout == BCT_GRID_LATTICE && g->nx == d.nx && g->ny == d.ny && g->nz == d.nz, "layout");
        CHECK(!strcmp(g->quantity, "strain_energy_normalised") && !strcmp(g->unit, "1") &&
                  !strcmp(g->unit_raw, "J/m^3"), "names");
        CHECK(mx == 1.0f && mn == 0.0f && g->max_value > 0 && out.metric == g->max_value, "normalisation");
        CHECK(nz > n / 2, "most of the lattice lies in tissue (%zu of %zu)", nz, n);
        pl->destroy(self);
        bct_params_destroy(p);
        dlclose(so);
    }
    return 0;
}

/* The healing side's cavity replaces the sphere; an unchanged cavity costs
 * no solve; a smaller one re-solves from the last equilibrium. */
static int test_cavity(void)
{
    bct_domain d = fe_test_domain();
    fe_plugin_state *st;
    bct_error err = {0};
    CHECK(make(FE_NEOHOOKEAN, &d, coarse, 1, &st, &err) == 0, "%s", err.msg);
    sphere_cavity big, small;
    make_cavity(&d, 20, 0, &big);
    make_cavity(&d, 14, 0, &small);
    bct_inputs in;
    bct_outputs out;
    memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
    in.cavity = &big.c;
    CHECK(fe_plugin_step(st, &in, &out, &err) == 0, "%s", err.msg);
    size_t bad = 0, removed = 0;
    for (int32_t q = 0; q < big.c.n; q++)
        bad += out.grid.values[bct_hcp_index(&st->map.hcp, big.c.i[q], big.c.j[q], big.c.k[q])] != 0;
    for (size_t e = 0; e < st->mesh->ne; e++)
        removed += !st->M->active[e];
    double vol = 0;
    for (size_t e = 0; e < st->mesh->ne; e++)
        vol += st->M->active[e] ? 0 : st->M->V0[e] * 1e9;
    printf("cavity: %d empty sites, %zu elements removed (%.0f mm^3; sphere %.0f mm^3), %zu nonzero cavity sites\n",
           big.c.n, removed, vol, 4.0 / 3 * M_PI * 8000, bad);
    CHECK(bad == 0, "strain energy inside the cavity");
    CHECK(fabs(vol / (4.0 / 3 * M_PI * 8000) - 1) < 0.35, "removed volume %g mm^3", vol);
    float *first = malloc(st->map.hcp.n * sizeof(float));
    memcpy(first, out.grid.values, st->map.hcp.n * sizeof(float));
    in.step = 1;
    CHECK(fe_plugin_step(st, &in, &out, &err) == 0, "%s", err.msg);
    CHECK(st->t_last_solve == 0, "unchanged cavity re-solved");
    CHECK(memcmp(first, out.grid.values, st->map.hcp.n * sizeof(float)) == 0, "unchanged cavity changed the field");
    in.step = 2, in.cavity = &small.c;
    CHECK(fe_plugin_step(st, &in, &out, &err) == 0, "%s", err.msg);
    printf("cavity: re-solve after shrinking to 14 mm: %.3f s, %d Newton iterations\n", st->t_last_solve,
           st->M->log.iters[0]);
    CHECK(st->t_last_solve > 0 && st->M->log.load_steps == 1, "no re-solve from the last equilibrium");
    CHECK(st->M->log.iters[0] <= 6, "re-solve took %d iterations", st->M->log.iters[0]);
    free(first), free(big.buf), free(small.buf);
    fe_plugin_destroy(st);
    return 0;
}

/* One step of st with cavity c; the step's factorisations in *nfact. */
static void step_cavity(fe_plugin_state *st, int step, const bct_cavity *c, bct_outputs *out, int *nfact)
{
    bct_inputs in;
    bct_error err = {0};
    memset(&in, 0, sizeof in), memset(out, 0, sizeof *out);
    in.step = step, in.cavity = c;
    int before = fe_sparse_get_stats(st->M->K)->factorisations;
    CHECK(fe_plugin_step(st, &in, out, &err) == 0, "step %d: %s", step, err.msg);
    *nfact = fe_sparse_get_stats(st->M->K)->factorisations - before;
}

/* The old rule (tissue that comes back as if it had always been there, the
 * field normalised every step): then a re-solve must land where a solve
 * from zero of the same element set does. Born-deformed tissue remembers
 * its history, so there the two differ by design. */
/* CHOLMOD: the re-solve below is its near-block correction (auto takes the
 * multigrid from 4000 DOFs). */
static const char *const as_if_always_there[] = {"voxel_mm=8", "birth=reference", "scar=no", "contraction=0",
                                                 "strain_normalisation=step", "solver=direct"};

/* The re-solve against a solve from zero of the same element set: the same
 * nodes, nodal displacements within 1e-4 mm (a hundred-thousandth of the
 * sag; resolve_tol = 1e-6 of the load leaves about 1e-5 mm, README), and
 * the same published field. */
static void check_fresh(const fe_plugin_state *re, const bct_domain *d, const bct_cavity *c, const char *what)
{
    fe_plugin_state *st;
    bct_error err = {0};
    CHECK(make(FE_NEOHOOKEAN, d, as_if_always_there, 6, &st, &err) == 0, "%s", err.msg);
    bct_outputs fresh;
    int nf;
    step_cavity(st, 0, c, &fresh, &nf);
    double du = 0, dv = 0;
    for (size_t i = 0; i < 3 * st->mesh->nn; i++) /* nodes of no element keep a stale u */
        du = st->M->node_on[i / 3] ? fmax(du, fabs(st->M->u[i] - re->M->u[i])) : du;
    CHECK(memcmp(st->M->node_on, re->M->node_on, st->mesh->nn) == 0, "%s: not the same nodes", what);
    for (size_t s = 0; s < st->map.hcp.n; s++) /* re->values: what re published */
        dv = fmax(dv, fabs(fresh.grid.values[s] - re->values[s]));
    printf("resolve: %s: re-solve vs solve from zero: largest nodal displacement difference %.2g mm, largest "
           "difference of the normalised E %.2g\n", what, 1e3 * du, dv);
    CHECK(du < 1e-7, "%s: re-solve %g mm away from the solve from zero", what, 1e3 * du);
    CHECK(dv < 1e-4, "%s: published fields differ by %g", what, dv);
    fe_plugin_destroy(st);
}

/* Re-solves after the cavity heals (elements come back inside the first
 * cavity: the near block of the factor is corrected, no factorisation) and
 * after it moves (elements go outside it, where the correction does not
 * reach) land on the equilibrium of a solve from zero. */
static int test_resolve(void)
{
    bct_domain d = fe_test_domain();
    fe_plugin_state *st;
    bct_error err = {0};
    CHECK(make(FE_NEOHOOKEAN, &d, as_if_always_there, 6, &st, &err) == 0, "%s", err.msg);
    sphere_cavity first, healed, moved;
    make_cavity(&d, 20, 0, &first);
    make_cavity(&d, 17, 0, &healed);
    make_cavity(&d, 17, 5, &moved);
    bct_outputs out;
    int nf;
    step_cavity(st, 0, &first.c, &out, &nf);
    const fe_sparse_stats *ss = fe_sparse_get_stats(st->M->K);
    printf("resolve: near block of %zu unknowns\n", ss->m_near);
    step_cavity(st, 1, &healed.c, &out, &nf);
    printf("resolve: healed 20 -> 17 mm: %d Newton iterations, %d factorisations, %d near-block updates\n",
           st->M->log.iters[0], nf, ss->near_updates);
    CHECK(ss->m_near > 0 && ss->near_updates == 1, "the near block was not used");
    CHECK(nf == 0 && st->M->log.load_steps == 1, "healing re-solve: %d factorisations, %d load steps", nf,
          st->M->log.load_steps);
    check_fresh(st, &d, &healed.c, "healed");
    step_cavity(st, 2, &moved.c, &out, &nf);
    printf("resolve: moved 5 mm: %d Newton iterations, %d factorisations\n", st->M->log.iters[0], nf);
    check_fresh(st, &d, &moved.c, "moved");
    free(first.buf), free(healed.buf), free(moved.buf);
    fe_plugin_destroy(st);
    return 0;
}

static size_t count_lines_with(const char *path, const char *needle)
{
    FILE *f = fopen(path, "r");
    char line[512];
    size_t n = 0;
    while (f && fgets(line, sizeof line, f))
        n += strstr(line, needle) != NULL;
    if (f)
        fclose(f);
    return n;
}

static int test_files(void)
{
    char dir[] = "/tmp/bct-mech-XXXXXX", kv[4200], path[4300];
    CHECK(mkdtemp(dir) != NULL, "mkdtemp");
    snprintf(kv, sizeof kv, "output_dir=%s", dir);
    const char *const p[] = {"voxel_mm=10", kv};
    bct_domain d = fe_test_domain();
    fe_plugin_state *st;
    bct_error err = {0};
    CHECK(make(FE_NEOHOOKEAN, &d, p, 2, &st, &err) == 0, "%s", err.msg);
    bct_inputs in;
    bct_outputs out;
    memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
    CHECK(fe_plugin_step(st, &in, &out, &err) == 0, "%s", err.msg);
    size_t nsurf = 0, nact = 0;
    for (size_t a = 0; a < st->mesh->nn; a++)
        nsurf += st->mesh->surface[a];
    for (size_t e = 0; e < st->mesh->ne; e++)
        nact += st->M->active[e];
    char want[128];
    snprintf(path, sizeof path, "%s/skin_step0000.ply", dir);
    snprintf(want, sizeof want, "element vertex %zu", nsurf);
    CHECK(count_lines_with(path, want) == 1, "%s lacks \"%s\"", path, want);
    unlink(path);
    snprintf(path, sizeof path, "%s/mesh_step0000.vtu", dir);
    snprintf(want, sizeof want, "NumberOfCells=\"%zu\"", nact);
    CHECK(count_lines_with(path, want) == 1, "%s lacks %s", path, want);
    CHECK(count_lines_with(path, "strain_energy_J_m3") == 1, "no strain energy in %s", path);
    printf("files: PLY with %zu skin points, VTU with %zu tetrahedra\n", nsurf, nact);
    unlink(path);
    rmdir(dir);
    fe_plugin_destroy(st);
    /* No output_dir: nothing written, and a missing directory is an error. */
    const char *const q[] = {"voxel_mm=10", "output_dir=/nonexistent/bct"};
    CHECK(make(FE_NEOHOOKEAN, &d, q, 2, &st, &err) == 0, "%s", err.msg);
    CHECK(fe_plugin_step(st, &in, &out, &err) < 0 && strstr(err.msg, "/nonexistent/bct/mesh_step0000.vtu"), "%s",
          err.msg);
    fe_plugin_destroy(st);
    return 0;
}

/* Checkpoint: a new instance that loads the state publishes the same field
 * without solving again. */
typedef struct blobs {
    char name[32][32];
    void *data[32];
    size_t size[32];
    int n;
} blobs;

static int put(void *ctx, const char *name, const void *data, size_t size)
{
    blobs *b = ctx;
    snprintf(b->name[b->n], 32, "%s", name);
    b->data[b->n] = malloc(size);
    memcpy(b->data[b->n], data, size);
    b->size[b->n++] = size;
    return 0;
}

static int get(void *ctx, const char *name, void *data, size_t size)
{
    blobs *b = ctx;
    for (int q = 0; q < b->n; q++)
        if (!strcmp(b->name[q], name) && b->size[q] == size) {
            memcpy(data, b->data[q], size);
            return 0;
        }
    return -1;
}

static int test_checkpoint(void)
{
    bct_domain d = fe_test_domain();
    fe_plugin_state *a = NULL, *b = NULL;
    bct_error err = {0};
    CHECK(make(FE_NEOHOOKEAN, &d, coarse, 1, &a, &err) == 0 && make(FE_NEOHOOKEAN, &d, coarse, 1, &b, &err) == 0,
          "%s", err.msg);
    sphere_cavity cav;
    make_cavity(&d, 18, 0, &cav);
    bct_inputs in;
    bct_outputs out;
    memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
    in.cavity = &cav.c;
    CHECK(fe_plugin_step(a, &in, &out, &err) == 0, "%s", err.msg);
    blobs bl = {0};
    bct_state_writer w = {&bl, put};
    bct_state_reader r = {&bl, get};
    CHECK(fe_plugin_save(a, &w) == 0 && fe_plugin_load(b, &r) == 0, "save/load");
    bct_outputs out2;
    memset(&out2, 0, sizeof out2);
    CHECK(fe_plugin_step(b, &in, &out2, &err) == 0, "%s", err.msg);
    CHECK(b->t_last_solve == 0, "loaded state solved again");
    CHECK(memcmp(out.grid.values, out2.grid.values, a->map.hcp.n * sizeof(float)) == 0, "field differs after load");
    bl.size[1] = 3; /* a blob of the wrong size is refused */
    CHECK(fe_plugin_load(b, &r) < 0, "wrong-size blob accepted");
    printf("checkpoint: %d blobs, reloaded field identical\n", bl.n);
    for (int q = 0; q < bl.n; q++)
        free(bl.data[q]);
    free(cav.buf);
    fe_plugin_destroy(a), fe_plugin_destroy(b);
    return 0;
}

static void nipple_after_step(int law, const char *const *kv, size_t n, double u[3], double *Emax)
{
    bct_domain d = fe_test_domain();
    fe_plugin_state *st;
    bct_error err = {0};
    u[0] = u[1] = u[2] = NAN;
    CHECK(make(law, &d, kv, n, &st, &err) == 0, "%s", err.msg);
    if (!st)
        return;
    bct_inputs in;
    bct_outputs out;
    memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
    CHECK(fe_plugin_step(st, &in, &out, &err) == 0, "%s", err.msg);
    fe_plugin_nipple(st, u);
    if (Emax)
        *Emax = out.metric;
    fe_plugin_destroy(st);
}

/* The HDF5 label path gives the phantom's answer for the phantom's labels
 * (skin as thick as a voxel, so both use the same skin stiffness). */
static int test_h5(void)
{
    fe_phantom ph = {{100, 90, 95}, 10, 0.6, 10};
    double scale;
    bct_error err = {0};
    fe_labels *L = fe_labels_phantom(&ph, &scale, &err);
    char path[] = "/tmp/bct-labels-XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    CHECK(fe_labels_write_h5(L, path, &err) == 0, "%s", err.msg);
    char kv[4200];
    snprintf(kv, sizeof kv, "labels_file=%s", path);
    const char *const pf[] = {kv}, *const pp[] = {"voxel_mm=10", "skin_mm=10"};
    double uf[3], up[3];
    nipple_after_step(FE_NEOHOOKEAN, pf, 1, uf, NULL);
    nipple_after_step(FE_NEOHOOKEAN, pp, 2, up, NULL);
    printf("h5: nipple displacement from file (%.4f, %.4f, %.4f) mm, phantom (%.4f, %.4f, %.4f) mm\n", 1e3 * uf[0],
           1e3 * uf[1], 1e3 * uf[2], 1e3 * up[0], 1e3 * up[1], 1e3 * up[2]);
    CHECK(fabs(uf[2] - up[2]) < 1e-12 && fabs(uf[1] - up[1]) < 1e-12, "file and phantom differ");
    /* Missing muscle: the message names the file. */
    size_t nv = (size_t)L->n[0] * L->n[1] * L->n[2];
    for (size_t v = 0; v < nv; v++)
        if (L->v[v] == FE_MUSCLE)
            L->v[v] = FE_AIR;
    fe_labels_write_h5(L, path, &err);
    bct_domain d = fe_test_domain();
    fe_plugin_state *st;
    CHECK(make(FE_NEOHOOKEAN, &d, pf, 1, &st, &err) < 0 && strstr(err.msg, path) && strstr(err.msg, "no muscle"), "%s",
          err.msg);
    printf("h5: missing muscle -> \"%s\"\n", err.msg);
    unlink(path);
    CHECK(make(FE_NEOHOOKEAN, &d, pf, 1, &st, &err) < 0 && strstr(err.msg, path), "%s", err.msg);
    printf("h5: absent file -> \"%s\"\n", err.msg);
    fe_labels_destroy(L);
    return 0;
}

static int test_errors(void)
{
    bct_domain d = fe_test_domain();
    fe_plugin_state *st;
    bct_error err = {0};
    const char *const nu[] = {"voxel_mm=10", "nu_fat=0.6"};
    CHECK(make(FE_NEOHOOKEAN, &d, nu, 2, &st, &err) < 0 && strstr(err.msg, "nu_fat"), "%s", err.msg);
    printf("errors: %s\n", err.msg);
    const char *const unk[] = {"voxel_mm=10", "mu_fat_Pa=3"};
    CHECK(make(FE_NEOHOOKEAN, &d, unk, 2, &st, &err) < 0 && strstr(err.msg, "mu_fat_Pa"), "%s", err.msg);
    printf("errors: %s\n", err.msg);
    bct_inputs in;
    bct_outputs out;
    memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
    const char *const far[] = {"voxel_mm=10", "tumour_center_mm_x=150"};
    CHECK(make(FE_NEOHOOKEAN, &d, far, 2, &st, &err) == 0, "%s", err.msg);
    CHECK(fe_plugin_step(st, &in, &out, &err) < 0 && strstr(err.msg, "outside the breast"), "%s", err.msg);
    printf("errors: %s\n", err.msg);
    fe_plugin_destroy(st);
    const char *const huge[] = {"voxel_mm=10", "cavity_radius_mm=60"};
    CHECK(make(FE_NEOHOOKEAN, &d, huge, 2, &st, &err) == 0, "%s", err.msg);
    CHECK(fe_plugin_step(st, &in, &out, &err) < 0 && strstr(err.msg, "reaches the skin"), "%s", err.msg);
    printf("errors: %s\n", err.msg);
    fe_plugin_destroy(st);
    /* A healing cavity in the lattice corner that lies in the air. */
    CHECK(make(FE_NEOHOOKEAN, &d, coarse, 1, &st, &err) == 0, "%s", err.msg);
    int32_t ci[2] = {29, 28}, cj[2] = {29, 29}, ck[2] = {0, 0};
    bct_cavity cav = {.dims = {30, 30, 30}, .site_radius_mm = 1, .n = 2, .i = ci, .j = cj, .k = ck};
    in.cavity = &cav;
    CHECK(fe_plugin_step(st, &in, &out, &err) < 0 && strstr(err.msg, "outside the breast"), "%s", err.msg);
    printf("errors: %s\n", err.msg);
    ci[0] = 30;
    CHECK(fe_plugin_step(st, &in, &out, &err) < 0 && strstr(err.msg, "outside the 30x30x30 lattice"), "%s", err.msg);
    printf("errors: %s\n", err.msg);
    fe_plugin_destroy(st);
    return 0;
}

/* Mean normalised E over the lattice sites in a shell around the cavity,
 * within 45 degrees of direction dir (0..5 = +x -x +y -y +z -z). */
static double shell_mean(const fe_plugin_state *st, const bct_domain *d, const float *v, double r0, double r1, int dir)
{
    const bct_hcp *h = &st->map.hcp;
    double sum = 0;
    long n = 0;
    for (int k = 0; k < h->nz; k++)
        for (int j = 0; j < h->ny; j++)
            for (int i = 0; i < h->nx; i++) {
                double x[3];
                bct_hcp_position(h, i, j, k, x);
                for (int a = 0; a < 3; a++)
                    x[a] -= d->wound_center_mm[a];
                double r = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
                double along = (dir & 1 ? -1 : 1) * x[dir / 2];
                if (r < r0 || r > r1 || along < r * M_SQRT1_2)
                    continue;
                sum += v[bct_hcp_index(h, i, j, k)];
                n++;
            }
    return n ? sum / n : 0;
}

/* Standing patient, cavity in the lower inner quadrant of the right breast.
 * The traction-free skin unloads the tissue next to it, while the weight
 * goes through the interior to the fixed chest wall and lower skin: so E is
 * larger on the cavity's sides that face the breast's interior (lateral,
 * the centre of the breast), the chest wall (posterior) and the lower pole
 * (inferior) than on the sides facing the near skin (medial, anterior).
 * Healing, faster where E is larger, then moves the cavity centroid medially
 * (toward the centre of the chest, thesis 5.3). See README.md. */
static int test_direction(void)
{
    bct_domain d = fe_test_domain();
    fe_plugin_state *st;
    bct_error err = {0};
    const char *const kv[] = {"voxel_mm=6"};
    CHECK(make(FE_NEOHOOKEAN, &d, kv, 1, &st, &err) == 0, "%s", err.msg);
    sphere_cavity cav;
    make_cavity(&d, 20, 0, &cav);
    bct_inputs in;
    bct_outputs out;
    memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
    in.cavity = &cav.c;
    CHECK(fe_plugin_step(st, &in, &out, &err) == 0, "%s", err.msg);
    static const char *const names[] = {"+x (medial)", "-x (lateral)", "+y (anterior)", "-y (posterior)",
                                        "+z (superior)", "-z (inferior)"};
    double m[6];
    for (int q = 0; q < 6; q++) {
        m[q] = shell_mean(st, &d, out.grid.values, 20, 26, q);
        printf("direction: mean normalised E within 6 mm of the cavity wall, %-15s %.4f\n", names[q], m[q]);
    }
    CHECK(m[1] > 1.3 * m[0], "lateral side not above medial: %g vs %g", m[1], m[0]);
    CHECK(m[3] > 1.5 * m[2], "posterior side not above anterior: %g vs %g", m[3], m[2]);
    CHECK(m[5] > 1.2 * m[4], "inferior side not above superior: %g vs %g", m[5], m[4]);
    free(cav.buf);
    fe_plugin_destroy(st);
    return 0;
}

/* Refinement: the nipple displacement of the default phantom converges. */
static int test_refine(void)
{
    int slow = getenv("BCT_SANITIZE") && atoi(getenv("BCT_SANITIZE"));
    static const char *const sizes[] = {"voxel_mm=12", "voxel_mm=9", "voxel_mm=7", "voxel_mm=5.5"};
    int n = slow ? 3 : 4;
    double uz[4];
    for (int q = 0; q < n; q++) {
        double u[3];
        const char *kv[] = {sizes[q]};
        nipple_after_step(FE_NEOHOOKEAN, kv, 1, u, NULL);
        uz[q] = u[2];
        printf("refine: %-12s nipple displacement (%.3f, %.3f, %.3f) mm\n", sizes[q], 1e3 * u[0], 1e3 * u[1], 1e3 * u[2]);
    }
    double d_first = fabs(uz[1] - uz[0]), d_last = fabs(uz[n - 1] - uz[n - 2]);
    printf("refine: successive changes %.3f mm ... %.3f mm\n", 1e3 * d_first, 1e3 * d_last);
    CHECK(d_last < d_first, "nipple displacement does not settle: %g then %g m", d_first, d_last);
    CHECK(uz[n - 1] < -1e-3, "the breast does not sink under gravity");
    return 0;
}

/* Linear elasticity against neo-Hookean under the same gravity. */
static int test_compare(void)
{
    bct_domain d = fe_test_domain();
    fe_plugin_state *st[2];
    bct_error err = {0};
    sphere_cavity cav;
    make_cavity(&d, 20, 0, &cav);
    double u[2][3];
    float *v[2];
    for (int q = 0; q < 2; q++) {
        CHECK(make(q ? FE_LINEAR : FE_NEOHOOKEAN, &d, coarse, 1, &st[q], &err) == 0, "%s", err.msg);
        bct_inputs in;
        bct_outputs out;
        memset(&in, 0, sizeof in), memset(&out, 0, sizeof out);
        in.cavity = &cav.c;
        CHECK(fe_plugin_step(st[q], &in, &out, &err) == 0, "%s", err.msg);
        fe_plugin_nipple(st[q], u[q]);
        v[q] = out.grid.values;
        printf("compare: %-14s nipple (%.3f, %.3f, %.3f) mm, max E %.2f J/m^3\n", q ? "linear-elastic" : "neohookean",
               1e3 * u[q][0], 1e3 * u[q][1], 1e3 * u[q][2], out.metric);
    }
    double num = 0, den = 0;
    const bct_hcp *h = &st[0]->map.hcp;
    for (size_t s = 0; s < h->n; s++)
        num += (v[0][s] - v[1][s]) * (v[0][s] - v[1][s]), den += v[0][s] * v[0][s];
    double du = hypot(hypot(u[0][0] - u[1][0], u[0][1] - u[1][1]), u[0][2] - u[1][2]);
    printf("compare: nipple displacement difference %.3f mm (%.1f%%), relative L2 difference of the normalised E "
           "field %.3f\n", 1e3 * du, 100 * du / fabs(u[0][2]), sqrt(num / den));
    CHECK(du > 1e-5 && du < fabs(u[0][2]), "implausible difference %g m", du);
    CHECK(sqrt(num / den) > 1e-3, "the laws give the same field");
    free(cav.buf);
    fe_plugin_destroy(st[0]), fe_plugin_destroy(st[1]);
    return 0;
}

int main(int argc, char **argv)
{
    static const fe_test_case cases[] = {{"abi", test_abi},       {"cavity", test_cavity},       {"files", test_files},
                 {"checkpoint", test_checkpoint}, {"h5", test_h5},       {"errors", test_errors},
                 {"direction", test_direction},   {"refine", test_refine}, {"compare", test_compare},
                 {"resolve", test_resolve}};
    return fe_test_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
