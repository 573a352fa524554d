/* breast_surface.c - the analytic breast-like skin of the surface tests
 * (see breast_surface.h). */
#include "breast_surface.h"

#include <gsl/gsl_randist.h>
#include <math.h>
#include <string.h>

/* Semi-axes: lateral (x < 0 for the right breast) 110 mm, medial 90 mm,
 * below 100 mm, above 80 mm, projection 70 mm: the shape of a ptotic
 * breast, roughly, and asymmetric on every axis. */
static void axes_at(double x_sign, double z_sign, double ax[3])
{
    ax[0] = x_sign < 0 ? 110 : 90;
    ax[1] = 70;
    ax[2] = z_sign < 0 ? 100 : 80;
}

void breast_point(double t, double p, double x[3], double n[3])
{
    double u[3] = {sin(t) * cos(p), cos(t), sin(t) * sin(p)}, ax[3];
    axes_at(u[0], u[2], ax);
    double l = 0;
    for (int a = 0; a < 3; a++) {
        x[a] = ax[a] * u[a];
        n[a] = u[a] / ax[a];      /* gradient of sum (x/a)^2 */
        l += n[a] * n[a];
    }
    for (int a = 0; a < 3; a++)
        n[a] /= sqrt(l);
}

bct_cloud *breast_model(double tmax_deg, double dt_deg, double dp_deg)
{
    int nt = (int)floor(tmax_deg / dt_deg) + 1, np = (int)lround(360 / dp_deg);
    bct_cloud *c = bct_cloud_create((size_t)(1 + (nt - 1) * np));
    size_t k = 0;
    double n[3];
    breast_point(0, 0, c->xyz, n);
    k = 1;
    for (int i = 1; i < nt; i++)
        for (int j = 0; j < np; j++)
            breast_point(i * dt_deg * M_PI / 180, j * dp_deg * M_PI / 180, c->xyz + 3 * k++, n);
    return c;
}

void rigid_from(double angle_deg, const double axis[3], const double t[3], bct_rigid *T)
{
    double l = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]), k[3];
    for (int a = 0; a < 3; a++)
        k[a] = axis[a] / l;
    double th = angle_deg * M_PI / 180, c = cos(th), s = sin(th), v = 1 - c;
    double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
    for (int a = 0; a < 3; a++) {
        T->t[a] = t[a];
        for (int b = 0; b < 3; b++)
            T->R[3 * a + b] = (a == b ? c : 0) + s * K[3 * a + b] + v * k[a] * k[b];
    }
}

double rotation_error_deg(const bct_rigid *A, const bct_rigid *B)
{
    bct_rigid D;
    memset(&D, 0, sizeof D);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            for (int c = 0; c < 3; c++)
                D.R[3 * a + b] += A->R[3 * c + a] * B->R[3 * c + b];
    return bct_rigid_angle_deg(&D);
}

bct_cloud *breast_scan(gsl_rng *rng, size_t n, double tmax_deg, double sigma, double (*dent)(const double x[3]),
                       const bct_rigid *T)
{
    bct_cloud *c = bct_cloud_create(n);
    double cmin = cos(tmax_deg * M_PI / 180);
    for (size_t i = 0; i < n; i++) {
        double t = acos(1 - gsl_rng_uniform(rng) * (1 - cmin)), p = 2 * M_PI * gsl_rng_uniform(rng);
        double x[3], nr[3], y[3];
        breast_point(t, p, x, nr);
        double h = (dent ? dent(x) : 0) + (sigma > 0 ? gsl_ran_gaussian(rng, sigma) : 0);
        for (int a = 0; a < 3; a++)
            x[a] += h * nr[a] - T->t[a];
        for (int a = 0; a < 3; a++)     /* R^T (x - t) */
            y[a] = T->R[a] * x[0] + T->R[3 + a] * x[1] + T->R[6 + a] * x[2];
        memcpy(c->xyz + 3 * i, y, sizeof y);
    }
    return c;
}
