#!/usr/bin/python3
"""fenics_block.py - the FEniCS peer of bct's mechanics (issue 15): the same
block, material, boundary conditions, load steps and mesh as
`bench_fe block VOXEL` (bench/fe_scale.c), solved with FEniCS 2019 (Debian's
python3-dolfin: P1 tetrahedra, Newton, MUMPS), timed (solve only), and
compared with bct's displacements at the same nodes.

Block 100 x 60 x 100 mm, compressible neo-Hookean
W = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2, mu = 1 kPa, nu = 0.45,
rho = 1000 kg/m^3, gravity 9.81 m/s^2 along -z; the chest wall y = 0 and the
faces z = 0 and z = 100 mm fixed; two equal load steps; Newton to a relative
residual of 1e-8. dolfin's BoxMesh cuts each cube into 6 tetrahedra around
its (0,0,0)-(1,1,1) diagonal, as bct's Kuhn split does.

Usage: fenics_block.py VOXEL_MM [BCT_FILE...]   (each BCT_FILE: x y z ux uy
uz in mm per node, written by bench_fe block VOXEL direct|mg BCT_FILE).
Exits 0 with a message when dolfin is not installed (an optional bench
dependency).
"""
import glob
import sys
import time


def import_dolfin():
    try:
        import dolfin
        return dolfin
    except ImportError:
        # Debian installs it under PETSc's directory (python3-dolfin-real)
        for d in glob.glob("/usr/lib/petscdir/petsc*/x86_64-linux-gnu-real/lib/python3/dist-packages"):
            sys.path.append(d)
        try:
            import dolfin
            return dolfin
        except ImportError:
            return None


def solve(df, h_mm):
    L, W, H = 0.100, 0.060, 0.100
    n = [round(100 / h_mm), round(60 / h_mm), round(100 / h_mm)]
    mesh = df.BoxMesh(df.Point(0, 0, 0), df.Point(L, W, H), n[0], n[1], n[2])
    V = df.VectorFunctionSpace(mesh, "P", 1)
    mu, nu, rho, g = 1e3, 0.45, 1000.0, 9.81
    lam = 2 * mu * nu / (1 - 2 * nu)
    fixed = df.CompiledSubDomain("on_boundary && (near(x[1], 0) || near(x[2], 0) || near(x[2], H))", H=H)
    bc = df.DirichletBC(V, df.Constant((0, 0, 0)), fixed)
    u, v = df.Function(V), df.TestFunction(V)
    load = df.Constant(0.0)
    F = df.Identity(3) + df.grad(u)
    J, I1 = df.det(F), df.tr(F.T * F)
    psi = mu / 2 * (I1 - 3) - mu * df.ln(J) + lam / 2 * df.ln(J) ** 2
    body = df.as_vector((0, 0, -rho * g)) * load
    Pi = psi * df.dx - df.dot(body, u) * df.dx
    R = df.derivative(Pi, u, v)
    Jac = df.derivative(R, u, df.TrialFunction(V))
    problem = df.NonlinearVariationalProblem(R, u, bc, Jac)
    solver = df.NonlinearVariationalSolver(problem)
    prm = solver.parameters["newton_solver"]
    prm["linear_solver"] = "mumps"
    prm["relative_tolerance"] = 1e-8
    prm["absolute_tolerance"] = 1e-14
    prm["maximum_iterations"] = 30
    t0 = time.perf_counter()
    for step in (1, 2):
        load.assign(step / 2)
        solver.solve()
    return mesh, u, time.perf_counter() - t0, 3 * mesh.num_vertices()


def compare(df, mesh, u, path):
    """Largest nodal displacement difference (mm) against bct's file; bct's
    solve time from its header."""
    vals = u.compute_vertex_values(mesh).reshape(3, -1)
    at = {}
    for k, x in enumerate(mesh.coordinates()):
        at[tuple(round(1e3 * c, 4) for c in x)] = k
    dmax, umax, t_bct = 0.0, 0.0, None
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                t_bct = float(line.split("solve")[1].split("s;")[0])
                continue
            x, y, z, ux, uy, uz = map(float, line.split())
            k = at[(round(x, 4), round(y, 4), round(z, 4))]
            for d, ub in enumerate((ux, uy, uz)):
                dmax = max(dmax, abs(1e3 * vals[d][k] - ub))
                umax = max(umax, abs(ub))
    return dmax, umax, t_bct


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    df = import_dolfin()
    if df is None:
        print("fenics_block: dolfin (python3-dolfin) is not installed; the FEniCS peer is skipped")
        return 0
    df.set_log_level(df.LogLevel.WARNING)
    h = float(sys.argv[1])
    mesh, u, t, dofs = solve(df, h)
    print("FEniCS %s block, voxel %g mm: %d DOFs, solve %.2f s (P1, Newton, MUMPS, 2 load steps)" %
          (df.__version__, h, dofs, t))
    for path in sys.argv[2:]:
        dmax, umax, t_bct = compare(df, mesh, u, path)
        print("%s: bct block solve %.2f s; FEniCS / bct %.1fx; largest nodal displacement difference %.2e mm "
              "(largest displacement %.3f mm)" % (path.split("/")[-1], t_bct, t / t_bct, dmax, umax))
    return 0


if __name__ == "__main__":
    sys.exit(main())
