/* fe_law.c - one linear tetrahedron under the neo-Hookean or the linear
 * law: force, consistent tangent, energy, stress, strain, eq. 3.3-3.5. */
#include "fe_law.h"

#include <math.h>
#include <string.h>

static double inv3(const double A[3][3], double B[3][3])
{
    double d = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
               A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    if (d == 0)
        return 0;
    B[0][0] = (A[1][1] * A[2][2] - A[1][2] * A[2][1]) / d;
    B[0][1] = (A[0][2] * A[2][1] - A[0][1] * A[2][2]) / d;
    B[0][2] = (A[0][1] * A[1][2] - A[0][2] * A[1][1]) / d;
    B[1][0] = (A[1][2] * A[2][0] - A[1][0] * A[2][2]) / d;
    B[1][1] = (A[0][0] * A[2][2] - A[0][2] * A[2][0]) / d;
    B[1][2] = (A[0][2] * A[1][0] - A[0][0] * A[1][2]) / d;
    B[2][0] = (A[1][0] * A[2][1] - A[1][1] * A[2][0]) / d;
    B[2][1] = (A[0][1] * A[2][0] - A[0][0] * A[2][1]) / d;
    B[2][2] = (A[0][0] * A[1][1] - A[0][1] * A[1][0]) / d;
    return d;
}

double fe_lame_lambda(double mu, double nu)
{
    return 2.0 * mu * nu / (1.0 - 2.0 * nu);
}

double fe_tet_geometry(const double X[4][3], double dN[4][3])
{
    /* M = dX/dxi (columns X_q - X_0); dN_q/dX = row q-1 of M^-1. */
    double M[3][3], Mi[3][3];
    for (int d = 0; d < 3; d++)
        for (int q = 0; q < 3; q++)
            M[d][q] = X[q + 1][d] - X[0][d];
    double det = inv3(M, Mi);
    if (!(det > 0)) {
        memset(dN, 0, 12 * sizeof(double));
        return det / 6.0;
    }
    for (int J = 0; J < 3; J++) {
        dN[0][J] = 0;
        for (int q = 0; q < 3; q++) {
            dN[q + 1][J] = Mi[q][J];
            dN[0][J] -= Mi[q][J];
        }
    }
    return det / 6.0;
}

void fe_tet_defgrad(const double dN[4][3], const double u[12], double F[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int J = 0; J < 3; J++) {
            F[i][J] = i == J;
            for (int a = 0; a < 4; a++)
                F[i][J] += u[3 * a + i] * dN[a][J];
        }
}

/* Kirchhoff stress tau = mu (b - I) + lambda ln J I and the spatial
 * gradients g_a = F^-T dN_a. Returns J (<= 0: inverted). */
static double nh_kinematics(double mu, double lambda, const double dN[4][3], const double u[12], double tau[3][3],
                            double g[4][3], double *trb)
{
    double F[3][3], Fi[3][3];
    fe_tet_defgrad(dN, u, F);
    double J = inv3(F, Fi);
    if (!(J > 0))
        return J;
    double lnJ = log(J);
    *trb = 0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            double b = F[i][0] * F[k][0] + F[i][1] * F[k][1] + F[i][2] * F[k][2];
            tau[i][k] = mu * (b - (i == k)) + (i == k) * lambda * lnJ;
            if (i == k)
                *trb += b;
        }
    for (int a = 0; a < 4; a++)
        for (int i = 0; i < 3; i++)
            g[a][i] = Fi[0][i] * dN[a][0] + Fi[1][i] * dN[a][1] + Fi[2][i] * dN[a][2];
    return J;
}

/* K(a i, b k) = V0 [lam g_ai g_bk + m2 (d_ik g_a.g_b + g_ak g_bi) + d_ik g_a.S g_b],
 * the consistent tangent of both laws (Bonet & Wood, ch. 9): for the
 * neo-Hookean law m2 = mu - lambda ln J and S = tau; for the linear law
 * g = dN, m2 = mu and S = 0. */
static void tangent(double lam, double m2, const double g[4][3], const double S[3][3], double V0, double *K)
{
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) {
            double gg = 0, gSg = 0;
            for (int i = 0; i < 3; i++) {
                gg += g[a][i] * g[b][i];
                for (int k = 0; k < 3; k++)
                    gSg += g[a][i] * S[i][k] * g[b][k];
            }
            for (int i = 0; i < 3; i++)
                for (int k = 0; k < 3; k++)
                    K[(3 * a + i) * 12 + 3 * b + k] =
                        V0 * (lam * g[a][i] * g[b][k] + m2 * ((i == k) * gg + g[a][k] * g[b][i]) + (i == k) * gSg);
        }
}

static void small_strain(double mu, double lambda, const double dN[4][3], const double u[12], double eps[3][3],
                         double sig[3][3])
{
    double F[3][3];
    fe_tet_defgrad(dN, u, F);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            eps[i][j] = 0.5 * (F[i][j] + F[j][i]) - (i == j);
    double tr = eps[0][0] + eps[1][1] + eps[2][2];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            sig[i][j] = 2 * mu * eps[i][j] + (i == j) * lambda * tr;
}

static void linear_force(double mu, double lambda, const double dN[4][3], double V0, const double u[12], double f[12],
                         double *K, double *energy)
{
    double eps[3][3], sig[3][3], zero[3][3] = {{0}};
    small_strain(mu, lambda, dN, u, eps, sig);
    for (int a = 0; a < 4; a++)
        for (int i = 0; i < 3; i++)
            f[3 * a + i] = V0 * (sig[i][0] * dN[a][0] + sig[i][1] * dN[a][1] + sig[i][2] * dN[a][2]);
    if (K)
        tangent(lambda, mu, dN, zero, V0, K);
    if (energy) {
        double w = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                w += 0.5 * sig[i][j] * eps[i][j];
        *energy += V0 * w;
    }
}

int fe_tet_force(int law, double mu, double lambda, const double dN[4][3], double V0, const double u[12],
                 double f[12], double *K, double *energy)
{
    return fe_tet_force_p(law, mu, lambda, 0.0, dN, V0, u, f, K, energy);
}

/* The pressure p of a fluid held at fixed p adds -p V0 J to the energy, the
 * Kirchhoff stress -p J I, and to the tangent -p V0 J (g_ai g_bk - g_ak g_bi)
 * (from dJ/du_b = J g_b and dg_ai/du_bk = -g_ak g_bi), which in the terms of
 * tangent() is lam -= pJ, m2 += pJ, S -= pJ I. */
int fe_tet_force_p(int law, double mu, double lambda, double p, const double dN[4][3], double V0,
                   const double u[12], double f[12], double *K, double *energy)
{
    if (law == FE_LINEAR && p == 0) {
        linear_force(mu, lambda, dN, V0, u, f, K, energy);
        return 0;
    }
    double tau[3][3], g[4][3], trb = 3;
    double J = nh_kinematics(mu, lambda, dN, u, tau, g, &trb);
    if (!(J > 0))
        return -1;
    double lnJ = log(J), lam = lambda, m2 = mu - lambda * lnJ;
    if (p != 0) {
        for (int i = 0; i < 3; i++)
            tau[i][i] -= p * J;
        lam -= p * J, m2 += p * J;
    }
    /* f_a = V0 P dN_a = V0 tau F^-T dN_a = V0 tau g_a */
    for (int a = 0; a < 4; a++)
        for (int i = 0; i < 3; i++)
            f[3 * a + i] = V0 * (tau[i][0] * g[a][0] + tau[i][1] * g[a][1] + tau[i][2] * g[a][2]);
    if (K)
        tangent(lam, m2, g, tau, V0, K);
    if (energy)
        *energy += V0 * (0.5 * mu * (trb - 3) - mu * lnJ + 0.5 * lambda * lnJ * lnJ - p * J);
    return 0;
}

int fe_tet_energy(int law, double mu, double lambda, const double dN[4][3], double V0, const double u[12],
                  double *energy)
{
    return fe_tet_energy_p(law, mu, lambda, 0.0, dN, V0, u, energy);
}

int fe_tet_energy_p(int law, double mu, double lambda, double p, const double dN[4][3], double V0,
                    const double u[12], double *energy)
{
    if (law == FE_LINEAR && p == 0) {
        double eps[3][3], sig[3][3], w = 0;
        small_strain(mu, lambda, dN, u, eps, sig);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                w += 0.5 * sig[i][j] * eps[i][j];
        *energy += V0 * w;
        return 0;
    }
    double F[3][3];
    fe_tet_defgrad(dN, u, F);
    double J = F[0][0] * (F[1][1] * F[2][2] - F[1][2] * F[2][1]) - F[0][1] * (F[1][0] * F[2][2] - F[1][2] * F[2][0]) +
               F[0][2] * (F[1][0] * F[2][1] - F[1][1] * F[2][0]);
    if (!(J > 0))
        return -1;
    double I1 = 0, lnJ = log(J);
    for (int i = 0; i < 3; i++)
        for (int J2 = 0; J2 < 3; J2++)
            I1 += F[i][J2] * F[i][J2];
    *energy += V0 * (0.5 * mu * (I1 - 3) - mu * lnJ + 0.5 * lambda * lnJ * lnJ - p * J);
    return 0;
}

void fe_tet_stress_strain(int law, double mu, double lambda, const double dN[4][3], const double u[12],
                          double sigma[3][3], double eps[3][3])
{
    if (law == FE_LINEAR) {
        small_strain(mu, lambda, dN, u, eps, sigma);
        return;
    }
    double F[3][3], Fi[3][3];
    fe_tet_defgrad(dN, u, F);
    double J = inv3(F, Fi), lnJ = J > 0 ? log(J) : 0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            double b = F[i][0] * F[k][0] + F[i][1] * F[k][1] + F[i][2] * F[k][2];
            double C = F[0][i] * F[0][k] + F[1][i] * F[1][k] + F[2][i] * F[2][k];
            sigma[i][k] = J > 0 ? (mu * (b - (i == k)) + (i == k) * lambda * lnJ) / J : 0;
            eps[i][k] = 0.5 * (C - (i == k)); /* Green-Lagrange */
        }
}

double fe_tet_volume(const double dN[4][3], double V0, const double u[12], double grad[12])
{
    double F[3][3], Fi[3][3];
    fe_tet_defgrad(dN, u, F);
    double J = inv3(F, Fi);
    if (grad)
        for (int a = 0; a < 4; a++)
            for (int i = 0; i < 3; i++)
                grad[3 * a + i] = V0 * J * (Fi[0][i] * dN[a][0] + Fi[1][i] * dN[a][1] + Fi[2][i] * dN[a][2]);
    return V0 * J;
}

double fe_effective(const double p[3], double factor)
{
    double d12 = p[0] - p[1], d23 = p[1] - p[2], d31 = p[2] - p[0];
    return factor * sqrt(d12 * d12 + d23 * d23 + d31 * d31);
}

/* sqrt((p1 - p2)^2 + (p2 - p3)^2 + (p3 - p1)^2) over the principal values p
 * of a symmetric A, from its deviator D = A - tr(A)/3 I: the principal
 * values of D are p - tr(A)/3 and sum to 0, so the sum of the squared
 * differences is 3 sum (p_i - tr(A)/3)^2 = 3 tr(D^2). No eigen-decomposition
 * (that was 0.17 s a mechanics step at 5 mm). Taking tr(A^2) and tr(A)^2
 * apart instead cancels: 5e-4 off where the deviator is 1e-6 of the mean. */
static double spread(const double A[3][3])
{
    double m = (A[0][0] + A[1][1] + A[2][2]) / 3, q = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double d = A[i][j] - (i == j ? m : 0);
            q += d * d;
        }
    return sqrt(3 * q);
}

double fe_strain_energy(const double sigma[3][3], const double eps[3][3])
{
    double s_eff = spread(sigma) / sqrt(2.0);      /* eq. 3.4 */
    double e_eff = spread(eps) * sqrt(2.0) / 3.0;  /* eq. 3.5 */
    return s_eff * e_eff;                          /* eq. 3.3 */
}
