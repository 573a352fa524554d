/* bench_kinetics.c - does ca-hcp's volume curve converge when the site
 * radius is halved at fixed physical rates (issue 16)? The same wound in mm
 * (box = 3 wound diameters... the thesis' 60^3 / radius-20 proportions) at
 * three site radii, S seeds each; prints V(t)/V0 per day for each radius,
 * the differences between successive radii against the seed spread, and
 * the observed order. Prints figures, never fails.
 *
 *   bench_kinetics [--seeds S] [--wound MM] [--dt DAYS] [--radii R1,R2,R3]
 *                  [--lattice] [key=value ...]
 *
 * Default: kinetics = physical with ca_kinetics_default() (the thesis'
 * lattice values read at r = 0.5 mm, dt = 0.5 d), wound 20 mm, r = 1, 0.5,
 * 0.25 mm (boxes 30^3, 60^3, 120^3), 4 seeds. --lattice runs the old
 * lattice keys unchanged at every radius instead (what "days are a label"
 * means). key=value pairs go to [healing] (e.g. mobility_mm2_per_day=0). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ca.h"
#include "cavity.h"

#define MAX_DAYS 400
#define MAX_SEEDS 64
#define NRES 3

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct curve {
    double mean[MAX_DAYS + 1], sd[MAX_DAYS + 1];
    double seed[MAX_SEEDS][MAX_DAYS + 1];
    int days;            /* last day with data */
    double closed_mean;  /* mean closure day */
    double seconds;
    ca_lattice_rates lat;
} curve;

/* V/V0 of one seed, sampled at whole days (steps of dt), held at 0 after
 * closure. */
static double run_seed(double r, double wound, double dt, uint64_t seed, const char *const *kv, size_t nkv,
                       double *frac, int *days, curve *cv)
{
    int n = (int)floor(3.0 * wound / (2.0 * r) + 0.5);
    bct_domain d = bct_domain_cube(n, r, wound);
    d.dt_days = dt, d.seed = seed;
    bct_params *p = bct_params_create("bench_kinetics", "healing", kv, nkv);
    bct_error err = {0};
    ca *c = NULL;
    if (ca_create(&d, p, &c, &err) || bct_params_check_unused(p, &err)) {
        fprintf(stderr, "bench_kinetics: %s\n", err.msg);
        exit(1);
    }
    bct_params_destroy(p);
    cv->lat.p_edge = c->par.p_edge, cv->lat.alpha0 = c->par.alpha0, cv->lat.alpha1 = c->par.alpha1;
    cv->lat.mobility_steps = c->par.mobility_steps, cv->lat.redistribution_steps = c->par.redistribution_steps;
    double n0 = (double)c->n_cav, closed = -1;
    int per_day = (int)floor(1.0 / dt + 0.5);
    frac[0] = 1;
    for (int day = 1; day <= MAX_DAYS; day++) {
        for (int s = 0; s < per_day && c->n_cav > 0; s++)
            if (ca_step(c, NULL, NULL, &err)) {
                fprintf(stderr, "bench_kinetics: %s\n", err.msg);
                exit(1);
            }
        frac[day] = (double)c->n_cav / n0;
        if (c->n_cav == 0 && closed < 0)
            closed = day;
        if (c->n_cav == 0 || day == MAX_DAYS) {
            *days = day;
            break;
        }
    }
    ca_destroy(c);
    return closed;
}

static void run_radius(double r, double wound, double dt, int S, const char *const *kv, size_t nkv, curve *cv)
{
    double t0 = now_s();
    memset(cv, 0, sizeof *cv);
    for (int k = 0; k < S; k++) {
        int days = 0;
        cv->closed_mean += run_seed(r, wound, dt, (uint64_t)(k + 1), kv, nkv, cv->seed[k], &days, cv) / S;
        for (int t = days + 1; t <= MAX_DAYS; t++)
            cv->seed[k][t] = 0;
        if (days > cv->days)
            cv->days = days;
        fprintf(stderr, "  r = %g mm seed %d: closed day %d (%.1f s so far)\n", r, k + 1, days, now_s() - t0);
    }
    for (int t = 0; t <= cv->days; t++) {
        double m = 0, q = 0;
        for (int k = 0; k < S; k++)
            m += cv->seed[k][t] / S;
        for (int k = 0; k < S; k++)
            q += (cv->seed[k][t] - m) * (cv->seed[k][t] - m);
        cv->mean[t] = m, cv->sd[t] = S > 1 ? sqrt(q / (S - 1)) : 0;
    }
    cv->seconds = now_s() - t0;
}

static void usage(void)
{
    printf("usage: bench_kinetics [--seeds S] [--wound MM] [--dt DAYS] [--radii R1,R2,R3] [--lattice] "
           "[key=value ...]\n"
           "  ca-hcp's V(t)/V0 at three site radii (mm) for the same wound (mm) and the same physical\n"
           "  rates (kinetics = physical, ca_kinetics.h); prints the curves, the differences between\n"
           "  successive radii against the seed spread and the observed order. --lattice: the old lattice\n"
           "  keys unchanged at every radius. Defaults: 4 seeds, wound 20 mm, dt 0.5 days, radii 1,0.5,0.25.\n");
}

int main(int argc, char **argv)
{
    int S = 4, lattice = 0;
    double wound = 20, dt = 0.5, radii[NRES] = {1, 0.5, 0.25};
    const char *kv[32];
    size_t nkv = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
            return usage(), 0;
        else if (!strcmp(argv[i], "--seeds") && i + 1 < argc)
            S = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--wound") && i + 1 < argc)
            wound = atof(argv[++i]);
        else if (!strcmp(argv[i], "--dt") && i + 1 < argc)
            dt = atof(argv[++i]);
        else if (!strcmp(argv[i], "--radii") && i + 1 < argc)
            sscanf(argv[++i], "%lf,%lf,%lf", &radii[0], &radii[1], &radii[2]);
        else if (!strcmp(argv[i], "--lattice"))
            lattice = 1;
        else if (strchr(argv[i], '=') && nkv < 30)
            kv[nkv++] = argv[i];
        else
            return usage(), 2;
    }
    if (S < 1 || S > MAX_SEEDS || !(wound > 0) || !(dt > 0) || dt > 1) {
        fprintf(stderr, "bench_kinetics: seeds 1..%d, wound > 0 mm, 0 < dt <= 1 day\n", MAX_SEEDS);
        return 2;
    }
    static curve cv[NRES];
    printf("ca-hcp convergence: wound %g mm, dt %g d, %d seeds, %s kinetics", wound, dt, S,
           lattice ? "lattice (old keys)" : "physical");
    for (size_t i = 0; i < nkv; i++)
        printf(" %s", kv[i]);
    if (!lattice)
        kv[nkv++] = "kinetics=physical";
    printf("\n");
    for (int q = 0; q < NRES; q++) {
        run_radius(radii[q], wound, dt, S, kv, nkv, &cv[q]);
        int n = (int)floor(3.0 * wound / (2.0 * radii[q]) + 0.5);
        printf("r = %-5g mm  %3d^3  p_edge %.4g alpha0 %.4g mobility_steps %d redistribution_steps %d  "
               "closed day %.1f (mean)  %.1f s\n",
               radii[q], n, cv[q].lat.p_edge, cv[q].lat.alpha0, cv[q].lat.mobility_steps,
               cv[q].lat.redistribution_steps, cv[q].closed_mean, cv[q].seconds);
    }
    int last = 0;
    for (int q = 0; q < NRES; q++)
        last = cv[q].days > last ? cv[q].days : last;
    printf("\n day   V/V0 r1  V/V0 r2  V/V0 r3 |  d12      d23    | seed sd r1 r2 r3\n");
    double m12 = 0, m23 = 0, s12 = 0, s23 = 0, maxsd = 0;
    for (int t = 0; t <= last; t++) {
        double d12 = cv[0].mean[t] - cv[1].mean[t], d23 = cv[1].mean[t] - cv[2].mean[t];
        m12 = fmax(m12, fabs(d12)), m23 = fmax(m23, fabs(d23));
        s12 += d12 * d12, s23 += d23 * d23;
        for (int q = 0; q < NRES; q++)
            maxsd = fmax(maxsd, cv[q].sd[t]);
        if (t % 5 == 0 || t == last)
            printf("%4d   %.4f   %.4f   %.4f  | %+.4f  %+.4f  | %.4f %.4f %.4f\n", t, cv[0].mean[t],
                   cv[1].mean[t], cv[2].mean[t], d12, d23, cv[0].sd[t], cv[1].sd[t], cv[2].sd[t]);
    }
    s12 = sqrt(s12 / (last + 1)), s23 = sqrt(s23 / (last + 1));
    printf("\nmax |d12| = %.4f, max |d23| = %.4f of V0; rms %.4f, %.4f; largest seed sd %.4f "
           "(standard error of a mean of %d: %.4f)\n",
           m12, m23, s12, s23, maxsd, S, maxsd / sqrt(S));
    if (m23 > 0 && m12 > 0)
        printf("observed order log2(max d12 / max d23) = %.2f, rms: %.2f\n", log2(m12 / m23), log2(s12 / s23));
    printf("closure day (mean): %.1f, %.1f, %.1f\n", cv[0].closed_mean, cv[1].closed_mean, cv[2].closed_mean);
    return 0;
}
