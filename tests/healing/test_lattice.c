/* test_lattice.c - the shared numeric pieces the CA stands on:
 *  hcp.c     eq. 3.1 positions, 12 neighbours at exactly 2r (6 in plane,
 *            3 above, 3 below), a symmetric relation, index deltas that
 *            match the offsets, site volume 4*sqrt2*r^3;
 *  cavity.c  a sphere of radius R: volume ~ 4/3 pi R^3, centroid at the
 *            centre, three diameters ~ 2R; cell count; mask round trip;
 *  sample.c  lattice layout with an offset sub-box (0 outside), regular
 *            layout trilinear (exact on a linear field) and clamped,
 *            normalisation by the max, errors naming what is wrong. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ca_run.h"
#include "sample.h"

static double dist(const double a[3], const double b[3])
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

static void test_positions(void)
{
    double org[3] = {1.0, -2.0, 0.5};
    bct_hcp h;
    CHECK(bct_hcp_init(&h, 7, 6, 5, 0.7, org) == 0, "init");
    for (int k = 0; k < 5; k++)
        for (int j = 0; j < 6; j++)
            for (int i = 0; i < 7; i++) {
                double x[3];
                bct_hcp_position(&h, i, j, k, x);
                /* eq. 3.1 written out */
                double e[3] = {org[0] + 0.7 * (2 * i + (j + k) % 2), org[1] + 0.7 * sqrt(3) * (j + (k % 2) / 3.0),
                               org[2] + 0.7 * 2 * sqrt(6) / 3 * k};
                CHECK(dist(x, e) < 1e-12, "position of (%d,%d,%d)", i, j, k);
            }
    CHECK(fabs(bct_hcp_site_volume(&h) - 4 * sqrt(2) * pow(0.7, 3)) < 1e-12, "site volume");
    CHECK(bct_hcp_init(&h, 0, 6, 5, 0.7, org) == -1, "nx = 0 accepted");
    CHECK(bct_hcp_init(&h, 3, 3, 3, 0, org) == -1, "r = 0 accepted");
}

static void test_neighbours(int n, double r)
{
    bct_hcp h;
    CHECK(bct_hcp_init(&h, n, n + 1, n + 2, r, NULL) == 0, "init");
    size_t interior = 0, bad = 0, asym = 0;
    for (int k = 0; k < h.nz; k++)
        for (int j = 0; j < h.ny; j++)
            for (int i = 0; i < h.nx; i++) {
                size_t nb[BCT_HCP_NB];
                int m = bct_hcp_neighbors(&h, i, j, k, nb);
                double x[3];
                bct_hcp_position(&h, i, j, k, x);
                int up = 0, down = 0, plane = 0;
                for (int q = 0; q < m; q++) {
                    int a, b, c;
                    double y[3];
                    bct_hcp_ijk(&h, nb[q], &a, &b, &c);
                    bct_hcp_position(&h, a, b, c, y);
                    if (fabs(dist(x, y) - 2 * r) > 1e-9 * r)
                        bad++;
                    up += c == k + 1, down += c == k - 1, plane += c == k;
                    /* symmetric: i is among the neighbours of its neighbour */
                    size_t back[BCT_HCP_NB];
                    int mb = bct_hcp_neighbors(&h, a, b, c, back), found = 0;
                    for (int z = 0; z < mb; z++)
                        found |= back[z] == bct_hcp_index(&h, i, j, k);
                    asym += !found;
                }
                if (bct_hcp_interior(&h, i, j, k)) {
                    interior++;
                    CHECK(m == 12 && plane == 6 && up == 3 && down == 3,
                          "(%d,%d,%d): %d neighbours, %d in plane, %d up, %d down", i, j, k, m, plane, up, down);
                    const long *d = h.delta[bct_hcp_class(j, k)];
                    for (int q = 0; q < 12; q++)
                        CHECK((long)bct_hcp_index(&h, i, j, k) + d[q] == (long)nb[q], "delta %d at (%d,%d,%d)", q, i, j, k);
                }
                if (h.n <= 400) { /* every site, faces included: m = sites at 2r, by brute force */
                    int bf = 0;
                    for (int c = 0; c < h.nz; c++)
                        for (int b = 0; b < h.ny; b++)
                            for (int a = 0; a < h.nx; a++) {
                                double y[3];
                                bct_hcp_position(&h, a, b, c, y);
                                bf += fabs(dist(x, y) - 2 * r) < 1e-9 * r;
                            }
                    CHECK(bf == m, "(%d,%d,%d): %d neighbours listed, %d at 2r", i, j, k, m, bf);
                }
            }
    CHECK(bad == 0, "%zu neighbour pairs not at distance 2r", bad);
    CHECK(asym == 0, "%zu one-way neighbour pairs", asym);
    CHECK(interior == (size_t)(n - 2) * (n - 1) * n, "interior count %zu", interior);
    /* no site at distance 2r is missing from the 12 (brute force near a site) */
    int i0 = n / 2, j0 = n / 2, k0 = n / 2, count = 0;
    double x0[3];
    bct_hcp_position(&h, i0, j0, k0, x0);
    for (int k = 0; k < h.nz; k++)
        for (int j = 0; j < h.ny; j++)
            for (int i = 0; i < h.nx; i++) {
                double y[3];
                bct_hcp_position(&h, i, j, k, y);
                double dd = dist(x0, y);
                CHECK(!(dd > 1e-9 && dd < 2 * r * (1 - 1e-9)), "site closer than 2r");
                count += fabs(dd - 2 * r) < 1e-9 * r;
            }
    CHECK(count == 12, "%d sites at 2r by brute force", count);
}

static void test_sphere(double R)
{
    bct_domain d = ca_run_domain(60, R, 1);
    bct_hcp h;
    bct_hcp_init(&h, 60, 60, 60, 0.5, NULL);
    size_t *s, n;
    bct_error err = {0};
    CHECK(bct_cavity_wound(&h, d.wound_center_mm, R, &s, &n, &err) == 0, "%s", err.msg);
    bct_cavity_geom g;
    bct_cavity_geometry(&h, s, n, &g);
    double v = 4.0 / 3 * M_PI * R * R * R;
    printf("sphere R = %g mm: %zu sites, volume %.1f (exact %.1f) mm^3, diameters %.2f %.2f %.2f mm\n",
           R, n, g.volume_mm3, v, g.diameters_mm[0], g.diameters_mm[1], g.diameters_mm[2]);
    CHECK(fabs(g.volume_mm3 / v - 1) < 0.03 + 0.6 / R, "volume %.1f vs %.1f", g.volume_mm3, v);
    for (int a = 0; a < 3; a++) {
        /* within one plane spacing (<= 2r = 1 mm) of 2R */
        CHECK(fabs(g.diameters_mm[a] - 2 * R) <= 1.0, "diameter %d = %.2f vs %.2f", a, g.diameters_mm[a], 2 * R);
        CHECK(fabs(g.centroid_mm[a] - d.wound_center_mm[a]) < 0.25, "centroid %d off by %.3f", a,
              g.centroid_mm[a] - d.wound_center_mm[a]);
    }
    bct_cavity c;
    int32_t *ci = malloc(n * 4 + 4), *cj = malloc(n * 4 + 4), *ck = malloc(n * 4 + 4);
    bct_cavity_fill(&c, &h, s, n, ci, cj, ck);
    CHECK(c.cells == (int64_t)(h.n - n) && c.n == (int32_t)n && c.closed == (n == 0), "fill counts");
    CHECK(c.volume_mm3 == g.volume_mm3 && c.dims[2] == 60 && c.site_radius_mm == 0.5, "fill summary");
    unsigned char *mask = calloc(h.n, 1);
    CHECK(bct_cavity_mask(&c, &h, mask, &err) == (long)n, "mask count");
    for (size_t x = 0; x < n; x++)
        CHECK(mask[s[x]] == 1, "mask misses site %zu", s[x]);
    c.dims[0] = 59;
    CHECK(bct_cavity_mask(&c, &h, mask, &err) == -1 && strstr(err.msg, "dims"), "dims mismatch: %s", err.msg);
    free(mask), free(ci), free(cj), free(ck), free(s);
}

/* The ellipsoid of three semi-axes (issue 8: the initial cavity from three
 * measured diameters): volume, diameters and centroid as for the sphere, and
 * bct_domain_wound picks it from the domain. */
static void test_ellipsoid(void)
{
    const double ax[3] = {18, 12, 9};
    bct_domain d = ca_run_domain(60, 10, 1);
    memcpy(d.wound_axes_mm, ax, sizeof ax);
    bct_hcp h;
    bct_hcp_init(&h, 60, 60, 60, 0.5, NULL);
    size_t *s, n, *s2, n2;
    bct_error err = {0};
    CHECK(bct_domain_wound(&h, &d, &s, &n, &err) == 0, "%s", err.msg);
    CHECK(bct_cavity_wound_ellipsoid(&h, d.wound_center_mm, ax, &s2, &n2, &err) == 0 && n2 == n &&
          memcmp(s, s2, n * sizeof *s) == 0, "bct_domain_wound is not the ellipsoid of its semi-axes");
    bct_cavity_geom g;
    bct_cavity_geometry(&h, s, n, &g);
    double v = 4.0 / 3 * M_PI * ax[0] * ax[1] * ax[2];
    printf("ellipsoid %g x %g x %g mm: %zu sites, volume %.1f (exact %.1f) mm^3, diameters %.2f %.2f %.2f mm\n",
           ax[0], ax[1], ax[2], n, g.volume_mm3, v, g.diameters_mm[0], g.diameters_mm[1], g.diameters_mm[2]);
    CHECK(fabs(g.volume_mm3 / v - 1) < 0.03, "volume %.1f vs %.1f", g.volume_mm3, v);
    for (int a = 0; a < 3; a++) {
        CHECK(fabs(g.diameters_mm[a] - 2 * ax[a]) <= 1.0, "diameter %d = %.2f vs %.2f", a, g.diameters_mm[a],
              2 * ax[a]);
        CHECK(fabs(g.centroid_mm[a] - d.wound_center_mm[a]) < 0.25, "centroid %d off by %.3f", a,
              g.centroid_mm[a] - d.wound_center_mm[a]);
    }
    free(s2);
    free(s);
    /* All semi-axes 0 means the sphere of wound_radius_mm; a partial set is refused. */
    memset(d.wound_axes_mm, 0, sizeof d.wound_axes_mm);
    CHECK(bct_domain_wound(&h, &d, &s, &n, &err) == 0, "%s", err.msg);
    CHECK(bct_cavity_wound(&h, d.wound_center_mm, 10, &s2, &n2, &err) == 0 && n2 == n, "sphere fallback");
    free(s2);
    free(s);
    d.wound_axes_mm[1] = 5;
    CHECK(bct_domain_wound(&h, &d, &s, &n, &err) == -1 && strstr(err.msg, "semi-axes"),
          "semi-axes 0, 5, 0 accepted: '%s'", err.msg);
}

static void test_sample(void)
{
    bct_hcp h;
    bct_hcp_init(&h, 10, 9, 8, 0.5, NULL);
    bct_error err = {0};
    /* lattice layout: a 3x4x2 sub-box at offset (2,3,4) */
    float v[24];
    for (int x = 0; x < 24; x++)
        v[x] = (float)(x + 1);
    bct_grid g = {.layout = BCT_GRID_LATTICE, .offset = {2, 3, 4}, .nx = 3, .ny = 4, .nz = 2, .values = v};
    CHECK(bct_sample_check(&g, "strain", &err) == 0, "%s", err.msg);
    CHECK(bct_sample_site(&g, &h, 2, 3, 4) == 1.0f, "first sub-box site");
    CHECK(bct_sample_site(&g, &h, 4, 6, 5) == 24.0f, "last sub-box site");
    CHECK(bct_sample_site(&g, &h, 3, 4, 5) == (float)(1 + 1 + 3 * (1 + 4 * 1)), "middle site");
    CHECK(bct_sample_site(&g, &h, 1, 3, 4) == 0.0f && bct_sample_site(&g, &h, 5, 3, 4) == 0.0f, "outside = 0");
    float *out = malloc(h.n * sizeof *out);
    CHECK(bct_sample_lattice(&g, &h, 1, out, "strain", &err) == 0, "%s", err.msg);
    CHECK(out[bct_hcp_index(&h, 4, 6, 5)] == 1.0f && fabs(out[bct_hcp_index(&h, 2, 3, 4)] - 1.0 / 24) < 1e-7,
          "normalised by max");
    /* regular layout: f = 1 + 2x + 3y - z is reproduced exactly inside */
    enum { NX = 8, NY = 7, NZ = 6 };
    float r[NX * NY * NZ];
    bct_grid q = {.layout = BCT_GRID_REGULAR, .origin_mm = {-0.5, -0.3, -0.2}, .spacing_mm = {1.2, 1.1, 1.0},
                  .nx = NX, .ny = NY, .nz = NZ, .values = r};
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++) {
                double x = -0.5 + 1.2 * i, y = -0.3 + 1.1 * j, z = -0.2 + 1.0 * k;
                r[i + NX * (j + NY * k)] = (float)(1 + 2 * x + 3 * y - z);
            }
    double worst = 0;
    for (int k = 0; k < h.nz; k++)
        for (int j = 0; j < h.ny; j++)
            for (int i = 0; i < h.nx; i++) {
                double x[3];
                bct_hcp_position(&h, i, j, k, x);
                if (x[0] > -0.5 + 1.2 * (NX - 1) || x[1] > -0.3 + 1.1 * (NY - 1) || x[2] > -0.2 + (NZ - 1))
                    continue;
                worst = fmax(worst, fabs(bct_sample_site(&q, &h, i, j, k) - (1 + 2 * x[0] + 3 * x[1] - x[2])));
            }
    CHECK(worst < 1e-4, "trilinear error %g on a linear field", worst);
    /* clamped beyond the last grid point: a far site reads the corner */
    bct_hcp big;
    bct_hcp_init(&big, 40, 40, 40, 0.5, NULL);
    CHECK(bct_sample_site(&q, &big, 39, 39, 39) == r[NX * NY * NZ - 1], "clamp to the far corner");
    q.spacing_mm[1] = 0;
    CHECK(bct_sample_check(&q, "strain", &err) == -1 && strstr(err.msg, "strain") && strstr(err.msg, "spacing"),
          "zero spacing: %s", err.msg);
    g.values = NULL;
    CHECK(bct_sample_check(&g, "tgf", &err) == -1 && strstr(err.msg, "tgf"), "no values: %s", err.msg);
    free(out);
}

int main(void)
{
    test_positions();
    test_neighbours(6, 0.5);
    test_neighbours(9, 1.3);
    test_sphere(20);
    test_sphere(7.5);
    test_ellipsoid();
    test_sample();
    printf("lattice: %d failure(s)\n", check_failures);
    return check_failures ? 1 : 0;
}
