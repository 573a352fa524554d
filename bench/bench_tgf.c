/* bench_tgf.c - what one healing step of the TGF plugin (tgf-implicit)
 * costs on the thesis lattice (60^3, r = 0.5 mm, wound radius 20 mm) and on
 * 120^3 (radius 40 mm): symbolic analysis, numeric factorisation and solve
 * times of CHOLMOD with the two pattern strategies (fixed whole-box pattern
 * vs re-analysis of the tissue-only pattern on every cavity change), and the
 * same steps with the CG solver. The cavity shrinks every step, as it does
 * under healing. Prints figures, never fails on time.
 *   bench_tgf [--quick | --full]
 *     --quick: CG lines only (seconds); default: also CHOLMOD at 60^3 (about
 *     a minute) and its symbolic analysis at 120^3 (about two); --full also
 *     factors at 120^3 (many minutes, ~20 GB). */
#include "tgf.h"
#include "tgf_layer.h"

#include "cavity.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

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
    memset(d, 0, sizeof *d);
    d->nx = d->ny = d->nz = n;
    d->site_radius_mm = 0.5;
    bct_hcp h;
    bct_hcp_init(&h, n, n, n, 0.5, NULL);
    double ext[3];
    bct_hcp_extent(&h, ext);
    for (int a = 0; a < 3; a++)
        d->wound_center_mm[a] = ext[a] / 2;
    d->wound_radius_mm = radius;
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

/* Runs step 0 and `steps` shrinking-cavity steps; prints per-step means.
 * Returns the factorisation's Gflop/s (0 without CHOLMOD). */
static double run(const char *label, int n, double radius, const char *const *kv, int nkv, int steps)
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
    double first = now_s() - t0, cpu = 0;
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
        wall += now_s() - t0;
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
    printf("%-30s        CPU time per step %.2f ms (wall above is inflated when the machine is shared)\n", "",
           1e3 * cpu / steps);
    if (tm->cg_iterations)
        printf("%-30s        CG iterations per solve: %.1f, %.3f ms wall per iteration\n", "",
               (double)tm->cg_iterations / tm->solves, 1e3 * tm->solve_s / tm->cg_iterations);
    if (tm->lnz > 0)
        printf("%-30s        nnz(L) %.3g  factor flops %.3g  -> %.2f Gflop/s\n", "", tm->lnz, tm->flops,
               tm->factorizations ? tm->flops * 1e-9 / (tm->factor_s / tm->factorizations) : 0.0);
    double rate = tm->factorizations ? tm->flops * 1e-9 / (tm->factor_s / tm->factorizations) : 0.0;
    free(ci), free(cj), free(ck);
    bct_params_destroy(p);
    pl->destroy(t);
    return rate;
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
    run("cg (transient)", 60, 20, cg, 1, 10);
    run("cg (steady)", 60, 20, cgs, 2, 10);
    const char *cg4[] = {"solver=cg", "substeps=4"}, *cg10[] = {"solver=cg", "cg_rtol=1e-10"};
    run("cg, substeps=4", 60, 20, cg4, 2, 10);
    run("cg, cg_rtol=1e-10", 60, 20, cg10, 2, 10);
    run("cg (transient)", 120, 40, cg, 1, 5);
    if (quick)
        return 0;
    double rate = run("cholmod fixed pattern", 60, 20, fixed, 2, 2);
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
