/* bench_tgf.c - what one healing step of the TGF plugin (tgf-implicit)
 * costs on the thesis lattice (60^3, r = 0.5 mm, wound radius 20 mm) and on
 * 120^3 (radius 40 mm): symbolic analysis, numeric factorisation and solve
 * times of CHOLMOD with the two pattern strategies (fixed whole-box pattern
 * vs re-analysis of the tissue-only pattern on every cavity change), and the
 * same steps with the CG solver. The cavity shrinks every step, as it does
 * under healing. Last, the healing CA's step on the same 60^3 case (the
 * ca-hcp module of this build tree, through dlopen as the host loads it),
 * against which the issue measures TGF. Prints figures, never fails on
 * time.
 *   bench_tgf [--quick | --full]
 *     --quick: CG lines only (seconds); default: also CHOLMOD at 60^3 (about
 *     a minute) and its symbolic analysis at 120^3 (about two); --full also
 *     factors at 120^3 (many minutes, ~20 GB). */
#include "tgf.h"
#include "tgf_layer.h"

#include "cavity.h"

#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

const bct_plugin *bct_plugin_entry(void);

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void domain(bct_domain *d, int n, double radius)
{
    *d = bct_domain_cube(n, 0.5, radius);
    d->dt_days = 0.5;
}

/* The cavity of step s: the wound sphere shrunk by 0.25 mm per step. */
static void cavity(bct_cavity *c, const bct_domain *d, int s, int32_t *i, int32_t *j, int32_t *k)
{
    bct_hcp h;
    bct_hcp_init(&h, d->nx, d->ny, d->nz, d->site_radius_mm, NULL);
    size_t *sites = NULL, n = 0;
    bct_cavity_wound(&h, d->wound_center_mm, d->wound_radius_mm - 0.25 * s, &sites, &n, NULL);
    bct_cavity_fill(c, &h, sites, n, i, j, k);
    free(sites);
}

typedef struct figures {
    double gflops;              /* factorisation rate, 0 without CHOLMOD */
    double step_ms;             /* mean wall per step */
} figures;

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Runs step 0 and `steps` shrinking-cavity steps; prints per-step means. */
static figures run(const char *label, int n, double radius, const char *const *kv, int nkv, int steps)
{
    bct_domain d;
    domain(&d, n, radius);
    bct_params *p = bct_params_create("bench", "tgf", kv, (size_t)nkv);
    bct_error err = {0};
    void *t = NULL;
    const bct_plugin *pl = bct_plugin_entry();
    if (pl->create(&d, p, &t, &err)) {
        fprintf(stderr, "bench_tgf: %s\n", err.msg);
        exit(1);
    }
    size_t sites = (size_t)n * n * n;
    int32_t *ci = malloc(sites * sizeof *ci), *cj = malloc(sites * sizeof *cj), *ck = malloc(sites * sizeof *ck);
    bct_outputs out;
    bct_inputs in = {.step = 0, .dt_days = 0.0};
    double t0 = now_s(), wall = 0;
    if (pl->step(t, &in, &out, &err)) {
        fprintf(stderr, "bench_tgf: %s\n", err.msg);
        exit(1);
    }
    double first = now_s() - t0, cpu = 0, *each = malloc((size_t)steps * sizeof *each);
    for (int s = 1; s <= steps; s++) {
        bct_cavity c;
        cavity(&c, &d, s, ci, cj, ck);
        in = (bct_inputs){.step = s, .t_days = s * d.dt_days, .dt_days = d.dt_days, .cavity = &c};
        t0 = now_s();
        double c0 = cpu_s();
        if (pl->step(t, &in, &out, &err)) {
            fprintf(stderr, "bench_tgf: %s\n", err.msg);
            exit(1);
        }
        each[s - 1] = now_s() - t0;
        wall += each[s - 1];
        cpu += cpu_s() - c0;
    }
    const tgf_times *tm = tgf_plugin_times(t);
    double solver = tm->analyze_s + tm->factor_s + tm->solve_s + tm->assemble_s;
    printf("%-30s %3d^3 %8ld unk  step0 %7.3f s | per step: %9.2f ms = analysis %8.2f  factor %9.2f  "
           "solve %7.2f (%ld solves%s)  assembly %6.2f  layer+copy %6.2f ms | max c %.4f\n",
           label, n, tm->unknowns, first, 1e3 * wall / steps, 1e3 * tm->analyze_s / steps,
           1e3 * tm->factor_s / steps, 1e3 * tm->solve_s / steps, tm->solves,
           tm->cg_iterations ? "" : "", 1e3 * tm->assemble_s / steps,
           1e3 * (wall + first - solver) / (steps + 1), out.metric);
    qsort(each, (size_t)steps, sizeof *each, by_value);
    printf("%-30s        CPU time per step %.2f ms; wall per step median %.2f ms, fastest %.2f ms (the mean "
           "carries the first step's set-up and the load of a shared machine)\n",
           "", 1e3 * cpu / steps, 1e3 * each[steps / 2], 1e3 * each[0]);
    free(each);
    if (tm->cg_iterations)
        printf("%-30s        CG iterations per solve: %.1f, %.3f ms wall per iteration\n", "",
               (double)tm->cg_iterations / tm->solves, 1e3 * tm->solve_s / tm->cg_iterations);
    if (tm->lnz > 0)
        printf("%-30s        nnz(L) %.3g  factor flops %.3g  -> %.2f Gflop/s\n", "", tm->lnz, tm->flops,
               tm->factorizations ? tm->flops * 1e-9 / (tm->factor_s / tm->factorizations) : 0.0);
    figures f = {tm->factorizations ? tm->flops * 1e-9 / (tm->factor_s / tm->factorizations) : 0.0,
                 1e3 * wall / steps};
    free(ci), free(cj), free(ck);
    bct_params_destroy(p);
    pl->destroy(t);
    return f;
}

/* The healing module of this build tree: bin/../lib/bct/plugins/ca-hcp.so
 * next to this program, or NULL when the tree has no healing area. */
static const bct_plugin *ca_module(void)
{
    char exe[PATH_MAX], path[PATH_MAX + 64];
    ssize_t m = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (m <= 0)
        return NULL;
    exe[m] = 0;
    char *slash = strrchr(exe, '/');
    if (slash)
        *slash = 0;
    snprintf(path, sizeof path, "%s/../lib/bct/plugins/ca-hcp.so", exe);
    void *so = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    bct_plugin_entry_fn entry = so ? (bct_plugin_entry_fn)dlsym(so, BCT_PLUGIN_ENTRY) : NULL;
    return entry ? entry() : NULL;
}

/* The CA step on the same lattice and wound, defaults, no strain or TGF
 * field (bench_ca's "60^3 r20 no stress" case), to closure; returns the
 * mean wall ms per step, or -1 without the module. */
static double ca_step_ms(int n, double radius)
{
    const bct_plugin *pl = ca_module();
    if (!pl)
        return -1;
    bct_domain d;
    domain(&d, n, radius);
    d.seed = 1;
    bct_params *p = bct_params_create("bench", "healing", NULL, 0);
    bct_error err = {0};
    void *c = NULL;
    bct_outputs out;
    bct_inputs in = {.step = 0};
    if (pl->create(&d, p, &c, &err) || pl->step(c, &in, &out, &err)) {
        fprintf(stderr, "bench_tgf: ca-hcp: %s\n", err.msg);
        exit(1);
    }
    double wall = 0;
    int s = 1;
    for (; out.cavity.n > 0 && s <= 1000; s++) {
        in = (bct_inputs){.step = s, .t_days = s * d.dt_days, .dt_days = d.dt_days};
        double t0 = now_s();
        if (pl->step(c, &in, &out, &err)) {
            fprintf(stderr, "bench_tgf: ca-hcp: %s\n", err.msg);
            exit(1);
        }
        wall += now_s() - t0;
    }
    bct_params_destroy(p);
    pl->destroy(c);
    return 1e3 * wall / (s - 1);
}

/* The goal: TGF's step no dearer than the CA step it feeds. Both
 * means are taken under the same machine load, so their ratio holds even
 * when the machine is shared. */
static void against_ca(const figures *tgf)
{
    double ca = ca_step_ms(60, 20);
    if (ca < 0) {
        printf("TGF vs CA, 60^3 r20: ca-hcp.so is not in this build tree; compare the cg (transient) line "
               "with bench_ca's 60^3 r20 ms/step\n");
        return;
    }
    printf("TGF vs CA, 60^3 r20, defaults: TGF %.2f ms/step, CA (ca-hcp) %.2f ms/step to closure: "
           "TGF/CA = %.2f (goal <= 1)\n", tgf->step_ms, ca, tgf->step_ms / ca);
}

/* CHOLMOD's symbolic analysis only: size of the factor a step would need. */
static void analysis_only(int n, double radius, int pattern, double gflops)
{
    bct_domain d;
    domain(&d, n, radius);
    bct_hcp h;
    bct_hcp_init(&h, n, n, n, 0.5, NULL);
    unsigned char *empty = malloc(h.n);
    bct_error err = {0};
    tgf_cavity_mask(&h, &d, NULL, empty, &err);
    tgf_solver *s = tgf_solver_create(&h, TGF_SOLVER_CHOLMOD, pattern, 0, 1e-10, &err);
    double t0 = now_s();
    if (!s || tgf_solver_analyze(s, empty, &err)) {
        fprintf(stderr, "bench_tgf: %s\n", err.msg);
        exit(1);
    }
    const tgf_times *tm = tgf_solver_times(s);
    printf("%-30s %3d^3 %8ld unk  analysis %.2f s  nnz(L) %.3g (%.1f GB)  factor flops %.3g"
           "  -> about %.0f s per factorisation at %.2f Gflop/s\n",
           pattern == TGF_PATTERN_FIXED ? "cholmod fixed (analysis only)" : "cholmod reanalyze (analysis only)",
           n, tm->unknowns, now_s() - t0, tm->lnz, tm->lnz * 8e-9, tm->flops, tm->flops * 1e-9 / gflops, gflops);
    tgf_solver_destroy(s);
    free(empty);
}

int main(int argc, char **argv)
{
    int full = argc > 1 && strcmp(argv[1], "--full") == 0;
    int quick = argc > 1 && strcmp(argv[1], "--quick") == 0;
    setvbuf(stdout, NULL, _IOLBF, 0);   /* figures appear as they are measured */
    const char *fixed[] = {"solver=cholmod", "pattern=fixed"};
    const char *rean[] = {"solver=cholmod", "pattern=reanalyze"};
    const char *cg[] = {"solver=cg"};
    const char *cgs[] = {"solver=cg", "mode=steady"};
    double load[1] = {0};
    if (getloadavg(load, 1) == 1)
        printf("load average %.2f on this machine while benchmarking\n", load[0]);
    printf("tgf-implicit, defaults nu = 1 mm^2/day, lambda = 1/day, layer 2.5 mm, 1 substep per "
           "0.5-day step, r = 0.5 mm; cavity radius shrinks 0.25 mm per step\n");
    figures tgf = run("cg (transient)", 60, 20, cg, 1, 40);
    run("cg (steady)", 60, 20, cgs, 2, 10);
    const char *cg4[] = {"solver=cg", "substeps=4"}, *cg8[] = {"solver=cg", "cg_rtol=1e-8"};
    run("cg, substeps=4", 60, 20, cg4, 2, 10);
    run("cg, cg_rtol=1e-8 (old default)", 60, 20, cg8, 2, 10);
    run("cg (transient)", 120, 40, cg, 1, 5);
    against_ca(&tgf);
    if (quick)
        return 0;
    double rate = run("cholmod fixed pattern", 60, 20, fixed, 2, 2).gflops;
    run("cholmod reanalyze", 60, 20, rean, 2, 2);
    if (full) {
        run("cholmod fixed pattern", 120, 40, fixed, 2, 1);
        run("cholmod reanalyze", 120, 40, rean, 2, 1);
    } else {
        analysis_only(120, 40, TGF_PATTERN_FIXED, rate);
        analysis_only(120, 40, TGF_PATTERN_REANALYZE, rate);
    }
    return 0;
}
