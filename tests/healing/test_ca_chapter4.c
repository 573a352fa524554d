/* test_ca_chapter4.c - the thesis' chapter 4.1 checks of the CA, several
 * seeds each, on the thesis' 60^3 lattice with a 20 mm wound:
 *  nostress    the cavity closes; while it holds > 1/5 of its volume the
 *              three diameters agree and the centroid stays within about one
 *              lattice spacing (fig. 4.2);
 *  halfspace   E = 1 for z < Dz/2: the z diameter shrinks fastest and the
 *              centroid moves toward +z, well outside the no-stress spread
 *              (fig. 4.4);
 *  calibration a few percent of the volume is left at step 85 (fig. 4.1).
 * Under BCT_SANITIZE=1 fewer seeds run. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ca_run.h"

#define SEEDS 4

/* Largest difference between two diameters, and largest centroid drift
 * (mm), over the steps where the volume is > 1/5 of the initial one. */
static void symmetry(const ca_trace *t, double *ddiam, double *drift, int *last)
{
    *ddiam = *drift = 0;
    *last = 0;
    for (int s = 0; s <= t->steps && t->frac[s] > 0.2; s++) {
        const double *d = t->diam[s];
        double dd = fmax(fabs(d[0] - d[1]), fmax(fabs(d[1] - d[2]), fabs(d[0] - d[2])));
        /* compare the change since step 0: the HCP planes make the initial
         * diameters differ by up to one plane spacing (fig. 4.1) */
        const double *d0 = t->diam[0];
        double c[3] = {d[0] - d0[0], d[1] - d0[1], d[2] - d0[2]};
        dd = fmax(fabs(c[0] - c[1]), fmax(fabs(c[1] - c[2]), fabs(c[0] - c[2])));
        double dr = 0;
        for (int a = 0; a < 3; a++)
            dr += (t->centroid[s][a] - t->centroid[0][a]) * (t->centroid[s][a] - t->centroid[0][a]);
        *ddiam = fmax(*ddiam, dd);
        *drift = fmax(*drift, sqrt(dr));
        *last = s;
    }
}

static int nseeds(void)
{
    return ca_run_sanitized() ? 2 : SEEDS;
}

static void run(uint64_t seed, int half, ca_trace *t)
{
    bct_domain d = ca_run_domain(60, 20, seed);
    ca *c = ca_run_make(&d, NULL, 0);
    bct_grid g, *gp = NULL;
    if (half) {
        ca_run_halfspace(&c->h, &g);
        gp = &g;
    }
    ca_run_trace(c, gp, 400, t);
    if (half)
        free(g.values);
    ca_destroy(c);
}

static ca_trace tr[SEEDS], th[SEEDS];

/* Mean shrinkage of each diameter over the steps with volume > 1/5. */
static void mean_shrink(const ca_trace *t, double m[3])
{
    int n = 0;
    m[0] = m[1] = m[2] = 0;
    for (int s = 0; s <= t->steps && t->frac[s] > 0.2; s++, n++)
        for (int a = 0; a < 3; a++)
            m[a] += t->diam[0][a] - t->diam[s][a];
    for (int a = 0; a < 3; a++)
        m[a] /= n;
}

static void nostress(void)
{
    int ns = nseeds();
    double sh[SEEDS][3], drift_sum = 0;
    for (int s = 0; s < ns; s++) {
        run((uint64_t)s + 1, 0, &tr[s]);
        double dd, dr;
        int last;
        symmetry(&tr[s], &dd, &dr, &last);
        mean_shrink(&tr[s], sh[s]);
        printf("nostress seed %d: closed at %d; to step %d: max diameter mismatch %.2f mm, max centroid "
               "drift %.2f mm, mean shrinkage x %.2f y %.2f z %.2f mm\n",
               s + 1, tr[s].closed_at, last, dd, dr, sh[s][0], sh[s][1], sh[s][2]);
        CHECK(tr[s].closed_at > 0, "seed %d did not close in 400 steps", s + 1);
        /* single-step, single-tube diameters are rough: 16 seeds gave at most
         * 7.9 mm; 10 mm still fails any real asymmetry (half space: > 6 mm
         * on the window mean alone) */
        CHECK(dd < 10.0, "seed %d: diameters differ by %.2f mm", s + 1, dd);
        /* 16 seeds: max drift 0.35 .. 1.48 mm, mean 0.86 mm */
        CHECK(dr < 2.0, "seed %d: centroid drifted %.2f mm", s + 1, dr);
        drift_sum += dr;
    }
    CHECK(drift_sum / ns < 1.2, "mean max drift %.2f mm is more than about one spacing (1 mm)", drift_sum / ns);
    /* the axes shrink alike: mean difference within 3 standard errors of
     * the seed-to-seed spread, plus 0.5 mm for the lattice planes */
    for (int a = 0; a < 3; a++) {
        int b = (a + 1) % 3;
        double m = 0, v = 0;
        for (int s = 0; s < ns; s++)
            m += sh[s][a] - sh[s][b];
        m /= ns;
        for (int s = 0; s < ns; s++)
            v += (sh[s][a] - sh[s][b] - m) * (sh[s][a] - sh[s][b] - m);
        double se = sqrt(v / (ns - 1) / ns);
        printf("nostress: axes %d-%d mean shrinkage difference %.2f mm (standard error %.2f)\n", a, b, m, se);
        CHECK(fabs(m) < 3 * se + 0.5, "axes %d and %d shrink differently: %.2f mm (se %.2f)", a, b, m, se);
    }
}

static void calibration(void)
{
    double sum = 0;
    for (int s = 0; s < nseeds(); s++) {
        run((uint64_t)s + 101, 0, &tr[s]);
        printf("calibration seed %d: volume fraction at step 85 = %.4f, closed at %d\n", s + 101,
               tr[s].frac[85], tr[s].closed_at);
        CHECK(tr[s].frac[85] > 0.005 && tr[s].frac[85] < 0.08, "seed %d: %.4f left at step 85",
              s + 101, tr[s].frac[85]);
        sum += tr[s].frac[85];
    }
    sum /= nseeds();
    printf("calibration: mean fraction at step 85 = %.4f\n", sum);
    CHECK(sum > 0.01 && sum < 0.06, "mean %.4f left at step 85 is not 'a few percent'", sum);
}

/* Centroid z shift and the diameters' shrinkage at the step where the
 * volume first drops below half. */
static int half_step(const ca_trace *t)
{
    for (int s = 0; s <= t->steps; s++)
        if (t->frac[s] < 0.5)
            return s;
    return t->steps;
}

static void halfspace(void)
{
    double ns_dz[SEEDS], hs_dz[SEEDS];
    for (int s = 0; s < nseeds(); s++) {
        run((uint64_t)s + 1, 0, &tr[s]);
        run((uint64_t)s + 1, 1, &th[s]);
        int a = half_step(&tr[s]), b = half_step(&th[s]);
        ns_dz[s] = tr[s].centroid[a][2] - tr[s].centroid[0][2];
        hs_dz[s] = th[s].centroid[b][2] - th[s].centroid[0][2];
        double shrink[3];
        for (int x = 0; x < 3; x++)
            shrink[x] = th[s].diam[0][x] - th[s].diam[b][x];
        printf("halfspace seed %d: at half volume (step %d vs %d no-stress): centroid dz %.2f mm "
               "(no stress %.2f); diameters shrank x %.1f y %.1f z %.1f mm\n",
               s + 1, b, a, hs_dz[s], ns_dz[s], shrink[0], shrink[1], shrink[2]);
        CHECK(shrink[2] > shrink[0] && shrink[2] > shrink[1], "seed %d: z does not shrink fastest", s + 1);
        double m[3];
        mean_shrink(&th[s], m);
        printf("halfspace seed %d: mean shrinkage x %.2f y %.2f z %.2f mm\n", s + 1, m[0], m[1], m[2]);
        CHECK(m[2] - fmax(m[0], m[1]) > 2.0, "seed %d: z mean shrinkage %.2f not beyond x/y", s + 1, m[2]);
        CHECK(b < a, "seed %d: stress does not speed closure (%d vs %d steps)", s + 1, b, a);
    }
    /* +z drift against the no-stress spread: every stressed run must lie
     * beyond the largest no-stress |dz| by at least 3x that spread */
    double ns_max = 0;
    for (int s = 0; s < nseeds(); s++)
        ns_max = fmax(ns_max, fabs(ns_dz[s]));
    for (int s = 0; s < nseeds(); s++)
        CHECK(hs_dz[s] > 3 * ns_max + 0.5, "seed %d: dz %.2f not beyond 3x the no-stress spread %.2f",
              s + 1, hs_dz[s], ns_max);
}

int main(int argc, char **argv)
{
    const char *what = argc > 1 ? argv[1] : "nostress";
    if (!strcmp(what, "nostress"))
        nostress();
    else if (!strcmp(what, "halfspace"))
        halfspace();
    else if (!strcmp(what, "calibration"))
        calibration();
    else {
        fprintf(stderr, "usage: %s nostress|halfspace|calibration\n", argv[0]);
        return 2;
    }
    printf("%s: %d failure(s)\n", what, check_failures);
    return check_failures ? 1 : 0;
}
