/* bench_levelset.c - how fast the level-set healing model (plugin levelset)
 * runs: the thesis' 60^3 / radius-20 no-stress case to closure in one
 * process (seconds, steps, substeps, node updates per second), then the
 * half-space strain of chapter 4.1 to closure. Prints figures, never fails
 * on time (issue 13's goal: under 1 s).
 *   bench_levelset [reps]   (reps of each run, default 3; best is shown) */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "ca_run.h"
#include "levelset.h"


static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double run(int half, int *steps, long *sub, size_t *nodes)
{
    bct_domain d = bct_domain_cube(60, 0.5, 20);
    d.dt_days = 0.5, d.seed = 1, d.run_id = "bench";
    bct_params *p = bct_params_create("bench", "healing", NULL, 0);
    bct_error err = {0};
    ls_params q;
    levelset *l;
    if (ls_read_params(&q, &d, p, &err) || ls_create(&d, &q, &l, &err)) {
        fprintf(stderr, "bench_levelset: %s\n", err.msg);
        exit(2);
    }
    bct_params_destroy(p);
    bct_grid g, *gp = NULL;
    if (half)
        ca_run_halfspace(&l->h, &g), gp = &g;
    double t0 = now_s();
    int s = 0;
    while (l->n_cav > 0 && s < 1000) {
        if (ls_step(l, gp, NULL, d.dt_days, &err)) {
            fprintf(stderr, "bench_levelset: %s\n", err.msg);
            exit(2);
        }
        s++;
    }
    double t = now_s() - t0;
    *steps = s, *sub = l->substeps, *nodes = l->gn;
    if (half)
        free(g.values);
    ls_destroy(l);
    return t;
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 3;
    for (int half = 0; half < 2; half++) {
        double best = 1e30;
        int steps = 0;
        long sub = 0;
        size_t nodes = 0;
        for (int r = 0; r < (reps > 0 ? reps : 1); r++) {
            double t = run(half, &steps, &sub, &nodes);
            best = t < best ? t : best;
        }
        printf("bench_levelset: 60^3 %s, radius 20 mm, to closure: %.3f s (best of %d), %d steps, %ld substeps, "
               "%zu grid nodes, %.1f M node-substeps/s (goal: < 1 s)\n",
               half ? "half-space strain" : "no stress", best, reps, steps, sub, nodes,
               (double)nodes * (double)sub / best * 1e-6);
    }
    return 0;
}
