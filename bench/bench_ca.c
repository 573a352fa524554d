/* bench_ca.c - how fast the healing CA (plugin ca-hcp) runs: the thesis'
 * 60^3 / radius-20 no-stress case to closure (seconds, steps, lattice-site
 * updates per second, time per stage), the same at 120^3 and 240^3 with the
 * wound radius scaled (each capped at a number of steps, said in the output)
 * to show that cost follows the cavity and its band, not the box, and a
 * STREAM-like triad over arrays of the lattice's size for the machine's
 * memory bandwidth next to the CA's effective bandwidth. Prints figures,
 * never fails on time.
 *   bench_ca [reps]         (reps of the 60^3 run, default 3; best is shown) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ca.h"
#include "cavity.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static ca *make(int n, double radius, uint64_t seed, const char *extra)
{
    bct_domain d = bct_domain_cube(n, 0.5, radius);
    d.seed = seed;
    const char *kv[1] = {extra};
    bct_params *p = bct_params_create("bench", "healing", kv, extra ? 1 : 0);
    bct_error err = {0};
    ca *c = NULL;
    if (ca_create(&d, p, &c, &err)) {
        fprintf(stderr, "bench_ca: %s\n", err.msg);
        exit(1);
    }
    bct_params_destroy(p);
    return c;
}

typedef struct result {
    int steps;
    double seconds, stage[4], updates, frac_left, box_steps;
} result;

static result run(ca *c, int max_steps, double max_seconds)
{
    result r = {0};
    size_t n0 = c->n_cav;
    double t0 = now_s();
    bct_error err = {0};
    while (c->n_cav > 0 && r.steps < max_steps && now_s() - t0 < max_seconds) {
        if (ca_step(c, NULL, NULL, &err)) {
            fprintf(stderr, "bench_ca: %s\n", err.msg);
            exit(1);
        }
        r.steps++;
    }
    r.seconds = now_s() - t0;
    memcpy(r.stage, c->stage_seconds, sizeof r.stage);
    r.updates = (double)c->site_updates;
    r.frac_left = n0 ? (double)c->n_cav / (double)n0 : 0;
    r.box_steps = (double)c->h.n * r.steps;
    return r;
}

static void print_result(const char *name, const result *r)
{
    printf("%-34s %3d steps %7.3f s  %6.2f ms/step  left %5.1f%%  stages: edge %.3f mobility %.3f "
           "layer %.3f redistribution %.3f s\n",
           name, r->steps, r->seconds, 1e3 * r->seconds / (r->steps ? r->steps : 1), 100 * r->frac_left,
           r->stage[0], r->stage[1], r->stage[2], r->stage[3]);
    printf("%-34s diffusion site updates %.3g (%.3g/s), box-equivalent %.3g lattice-site updates/s\n", "",
           r->updates, r->updates / r->seconds, r->box_steps / r->seconds);
}

/* Triad a = b + s*c over n floats, best of reps: bytes moved / time. */
static double triad_gbs(size_t n)
{
    float *a = malloc(n * 4), *b = malloc(n * 4), *c = malloc(n * 4);
    for (size_t i = 0; i < n; i++)
        a[i] = 0, b[i] = 1.0f + (float)(i % 7), c[i] = 2.0f;
    int reps = (int)(2e8 / (double)n) + 3;
    double best = 1e30;
    for (int r = 0; r < reps; r++) {
        double t = now_s();
        for (size_t i = 0; i < n; i++)
            a[i] = b[i] + 0.5f * c[i];
        t = now_s() - t;
        if (t < best)
            best = t;
        b[r % n] = a[(r * 7) % n]; /* keep the loop honest */
    }
    volatile float sink = a[n / 2];
    (void)sink;
    free(a), free(b), free(c);
    return 12.0 * (double)n / best / 1e9;
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 3;
    if (reps < 1)
        reps = 1;
    printf("ca-hcp bench: default parameters (mobility_steps 4, active_layer_mm 2, redistribution Dx/2)\n");
    result best = {0};
    for (int r = 0; r < reps; r++) {
        ca *c = make(60, 20, (uint64_t)r + 1, NULL);
        result x = run(c, 1000, 1e9);
        if (r == 0 || x.seconds < best.seconds)
            best = x;
        printf("  60^3 r20 seed %d: %d steps to closure in %.3f s\n", r + 1, x.steps, x.seconds);
        ca_destroy(c);
    }
    print_result("60^3 r20 no stress, to closure", &best);
    double bw60 = triad_gbs((size_t)60 * 60 * 60);
    double eff60 = best.updates * 8.0 / best.seconds / 1e9;
    printf("%-34s triad over 60^3 floats %.1f GB/s; CA effective %.1f GB/s (8 B per site update) = %.0f%%\n",
           "", bw60, eff60, 100 * eff60 / bw60);

    /* larger boxes, wound radius scaled; per-step cost vs the cavity */
    struct { int n; double r; int steps; const char *extra; const char *label; } big[] = {
        {120, 40, 20, NULL, "120^3 r40 exact (first 20 steps)"},
        {120, 40, 20, "redistribution_band_sites=12", "120^3 r40 band 12 (first 20 steps)"},
        {240, 80, 3, NULL, "240^3 r80 exact (first 3 steps)"},
        {240, 80, 20, "redistribution_band_sites=12", "240^3 r80 band 12 (first 20 steps)"},
        {240, 20, 40, NULL, "240^3 r20 exact (first 40 steps)"},
        /* the 60^3 case's N_d in a 64x bigger box: cost follows the cavity */
        {240, 20, 40, "redistribution_steps=30", "240^3 r20 N_d=30 (first 40 steps)"},
    };
    for (size_t b = 0; b < sizeof big / sizeof big[0]; b++) {
        ca *c = make(big[b].n, big[b].r, 1, big[b].extra);
        size_t cav = c->n_cav;
        result x = run(c, big[b].steps, 120);
        print_result(big[b].label, &x);
        printf("%-34s box %zu sites, initial cavity %zu sites: %.1f diffusion updates per box site per step, "
               "%.1f per cavity site\n", "", c->h.n, cav, x.updates / x.box_steps,
               x.updates / ((double)cav * x.steps));
        double bw = triad_gbs(c->h.n), eff = x.updates * 8.0 / x.seconds / 1e9;
        printf("%-34s triad over %d^3 floats %.1f GB/s; CA effective %.1f GB/s = %.0f%%\n", "", big[b].n, bw, eff,
               100 * eff / bw);
        ca_destroy(c);
    }
    return 0;
}
