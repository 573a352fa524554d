/* test_ca_reference.c - the fast stages against the straightforward
 * full-box reference, as statistics over independent seeds (the reference
 * runs on other seeds than the fast version, so this does not lean on the
 * bit-identity that test_ca_rules checks): the closure step, the closure
 * curve (volume fraction every 5 steps) and the chapter-4 symmetry
 * statistic agree within 3 standard errors of the seed-to-seed spread.
 * The same comparison is made for the truncated redistribution band
 * (redistribution_band_sites = 6) against the exact default. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "ca_run.h"

#define NS 4
#define NPT 12

typedef struct stats {
    double closed[NS], curve[NS][NPT], asym[NS];
} stats;

static int nseeds(void)
{
    return ca_run_sanitized() ? 3 : NS;
}

static void collect(const char *impl, const char *band, uint64_t seed0, stats *st)
{
    static ca_trace t;
    int n = ca_run_sanitized() ? 30 : 40;
    double R = ca_run_sanitized() ? 10 : 13;
    for (int s = 0; s < nseeds(); s++) {
        bct_domain d = ca_run_domain(n, R, seed0 + (uint64_t)s);
        const char *kv[] = {impl, band};
        ca *c = ca_run_make(&d, kv, band ? 2 : 1);
        ca_run_trace(c, NULL, 400, &t);
        st->closed[s] = t.closed_at;
        for (int p = 0; p < NPT; p++)
            st->curve[s][p] = 5 * (p + 1) <= t.steps ? t.frac[5 * (p + 1)] : 0.0;
        /* largest diameter-change mismatch while volume > 1/5 */
        double a = 0;
        for (int x = 0; x <= t.steps && t.frac[x] > 0.2; x++)
            for (int q = 0; q < 3; q++) {
                double u = t.diam[x][q] - t.diam[0][q], v = t.diam[x][(q + 1) % 3] - t.diam[0][(q + 1) % 3];
                a = fmax(a, fabs(u - v));
            }
        st->asym[s] = a;
        printf("%s %s seed %d: closed at %d, %.2f s\n", impl, band ? band : "", (int)(seed0 + s), t.closed_at, t.seconds);
        ca_destroy(c);
    }
}

static void mean_se(const double *x, int n, double *m, double *se)
{
    *m = 0;
    for (int i = 0; i < n; i++)
        *m += x[i];
    *m /= n;
    double v = 0;
    for (int i = 0; i < n; i++)
        v += (x[i] - *m) * (x[i] - *m);
    *se = sqrt(v / (n - 1) / n);
}

/* |mean a - mean b| < 3*sqrt(se_a^2 + se_b^2) + floor */
static void same(const char *what, const double *a, const double *b, int n, double floor)
{
    double ma, sa, mb, sb;
    mean_se(a, n, &ma, &sa);
    mean_se(b, n, &mb, &sb);
    double tol = 3 * sqrt(sa * sa + sb * sb) + floor;
    printf("  %-22s %9.4f vs %9.4f  (tolerance %.4f)\n", what, ma, mb, tol);
    CHECK(fabs(ma - mb) < tol, "%s: %.4f vs %.4f beyond %.4f", what, ma, mb, tol);
}

static void compare(const char *name, const stats *a, const stats *b)
{
    int n = nseeds();
    printf("%s:\n", name);
    same("closure step", a->closed, b->closed, n, 1.0);
    for (int p = 0; p < NPT; p++) {
        double x[NS], y[NS];
        char w[32];
        for (int s = 0; s < n; s++)
            x[s] = a->curve[s][p], y[s] = b->curve[s][p];
        snprintf(w, sizeof w, "volume at step %d", 5 * (p + 1));
        same(w, x, y, n, 0.005);
    }
    same("diameter mismatch", a->asym, b->asym, n, 1.0);
}

int main(void)
{
    static stats fast, ref, band;
    collect("impl=fast", NULL, 1, &fast);
    collect("impl=reference", NULL, 101, &ref);
    collect("impl=fast", "redistribution_band_sites=6", 201, &band);
    compare("fast vs reference", &fast, &ref);
    compare("band 6 vs exact", &band, &fast);
    printf("reference: %d failure(s)\n", check_failures);
    return check_failures ? 1 : 0;
}
