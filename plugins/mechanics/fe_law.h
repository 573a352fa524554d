/* fe_law.h - the material laws of the mechanics plugins at the level of one
 * linear tetrahedron (total Lagrangian): internal force, consistent tangent,
 * stored energy, Cauchy stress and strain, and the strain energy measure of
 * thesis eq. 3.3-3.5. The two laws share everything else in the FE code. */
#ifndef FE_LAW_H
#define FE_LAW_H

enum {
    FE_NEOHOOKEAN = 0, /* W = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2 */
    FE_LINEAR = 1      /* small strain: W = lambda/2 tr(eps)^2 + mu eps:eps */
};

/* Lame's lambda (Pa) from the shear modulus mu (Pa) and Poisson's ratio. */
double fe_lame_lambda(double mu, double nu);

/* Reference geometry of one tetrahedron: shape function gradients (1/m) and
 * volume (m^3). Returns the volume (<= 0 for an inverted element). */
double fe_tet_geometry(const double X[4][3], double dN[4][3]);

/* Deformation gradient F = I + sum_a u_a (x) dN_a. */
void fe_tet_defgrad(const double dN[4][3], const double u[12], double F[3][3]);

/* Internal force f (12) and, when K is not NULL, the tangent K (12x12, row
 * major, symmetric) of one element; adds V0 * W to *energy when not NULL.
 * Returns 0, or -1 when J <= 0 (neo-Hookean only). */
int fe_tet_force(int law, double mu, double lambda, const double dN[4][3], double V0, const double u[12],
                 double f[12], double *K, double *energy);

/* The same for an element that also holds a fluid at pressure p (Pa, the
 * seroma's multiplier): energy V0 (W - p J), so the work of p on the
 * element's deformed volume V0 J enters force and tangent. A fluid element is
 * always neo-Hookean (its small shear modulus only keeps it regular). */
int fe_tet_force_p(int law, double mu, double lambda, double p, const double dN[4][3], double V0,
                   const double u[12], double f[12], double *K, double *energy);
int fe_tet_energy_p(int law, double mu, double lambda, double p, const double dN[4][3], double V0,
                    const double u[12], double *energy);

/* Deformed volume V0 J of an element (m^3) and, when grad is not NULL, its
 * gradient with respect to the 12 nodal displacements (V0 J g_a). */
double fe_tet_volume(const double dN[4][3], double V0, const double u[12], double grad[12]);

/* Stored energy V0 * W only (line search); -1 when J <= 0. */
int fe_tet_energy(int law, double mu, double lambda, const double dN[4][3], double V0, const double u[12],
                  double *energy);

/* Cauchy stress (Pa) and strain (Green-Lagrange for the neo-Hookean law,
 * the small-strain tensor for the linear one) of one element. */
void fe_tet_stress_strain(int law, double mu, double lambda, const double dN[4][3], const double u[12],
                          double sigma[3][3], double eps[3][3]);

/* Eq. 3.3-3.5: E = s_eff * e_eff, von Mises forms of the principal values
 * (every difference squared: the thesis' cube in (s2 - s3) is a typo).
 * J/m^3 for stress in Pa. fe_strain_energy takes the sums of squared
 * differences from the tensors' invariants (the same number, no
 * eigen-decomposition); fe_effective is the thesis' form on given principal
 * values p, factor x sqrt(sum (p_i - p_j)^2), the tests' oracle. */
double fe_strain_energy(const double sigma[3][3], const double eps[3][3]);
double fe_effective(const double p[3], double factor);

#endif
