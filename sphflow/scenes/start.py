"""`scene.start`: how a scene's initial internal energies are set (issue 16, item 2).

  nominal     u_i = u(rho_i, p_i) from each particle's nominal density (its lattice's
              rho = m / dx^d) and the intended pressure: the problem as stated, and as SWIFT's
              initial conditions state it.
  consistent  u_i = u(m_i / V_i, p_i) with V solving the volume constraint sum_j V_j W_ij = 1
              (FORMULATION.md (33)) at the run's own kernel and h, so that a density-independent
              scheme starts in pressure equilibrium on its own volumes.  For an ideal gas at
              uniform p0: disph's Z = U = p0 V / (gamma - 1) gives q_i = sum_j U_j W_ij
              = p0 / (gamma - 1), i.e. P_i = p0 on every particle; zsph's EOS correction has
              Z = p0^alpha V as its fixed point (y = A Z = p0^alpha); vsph's own solve returns this
              V.  ssph's density sum_j m_j W_ij is not m / V: it keeps its pressure blip.
  relaxed     consistent, then the positions moved until the scheme's own forces at the
              intended (uniform) pressure vanish: damped motion x += v dt, v = DAMPING v + a dt
              at the run's time step, u re-set consistent after each move, RELAX_ITER moves or
              until max |a| h / c^2 < RELAX_TOL; then v is the scene's again.  Uniform p on
              the scheme's own volumes is not a force balance where two lattices meet (the
              constraint's V layers at a spacing jump are not where sum_i p dV_i / dx_k = 0):
              the consistent start's particles beside the jump accelerate at up to 186 (1D
              equal-mass contact) and rearrange, relaxed ones start at rest.  A non-uniform
              intended pressure (a shock tube) has real forces: refused.

The rows of the constraint are the gather's, W(r_ij, h_i) (y_i = sum_j Z_j W(r_ij, h_i)), or
the symmetrised matrix for a scheme whose volumes solve that one (vsph).  h is the run's: from
the number density (disph's and zsph's default) it depends on the positions only; from the
volume V = Z / y it depends on u, and the start iterates (u, h) to a fixed point.  The
constraint is solved directly (a sparse LU: the start is solved once), and a V <= 0, which an
indefinite kernel matrix allows (M4 in 2D; FORMULATION.md), is refused as a ConfigError.
"""

import numpy as np

from ..engine.gather_terms import H_FROM_VOLUME
from ..engine.matrix import kernel_matrix
from ..errors import ConfigError

MAX_ITER = 30  # (u, h) iterations with h from the volume
H_TOL = 1e-10  # relative change of h that ends them
RELAX_ITER = 300  # relaxed: at most this many moves
RELAX_DAMPING = 0.95  # the velocity kept per move (0.9: blip 0.021, 0.95: 0.018 after 300, 1D contact)
RELAX_TOL = 1e-4  # max |a| h / c^2 (a relative pressure error over a smoothing length) that ends them


def constraint_volumes(hydro):
    """V with sum_j V_j W_ij = 1 at the hydro's positions and h (module docstring)."""
    from scipy.sparse.linalg import splu

    ps = hydro.p
    A = kernel_matrix(ps.x, ps.h, hydro.grid, hydro.params.kernel_id, symmetric=hydro.scheme.symmetric_kernel_matrix)
    return splu(A.tocsc()).solve(np.ones(ps.n))


def consistent_start(hydro, eos, pressure):
    """Set U_i = m_i u(m_i / V_i, p_i) (module docstring) for the intended pressures `pressure`
    (in the particles' label order); returns the number of (u, h) iterations."""
    ps = hydro.p
    h_prev = None
    for iteration in range(1, MAX_ITER + 1):
        hydro.start()  # the scheme's start and one gather: h and the grid at this state
        h = ps.in_label_order("h")
        if h_prev is not None and np.max(np.abs(h - h_prev) / h_prev) <= H_TOL:
            return iteration - 1
        h_prev = h
        v = constraint_volumes(hydro)
        if not (v > 0).all():
            raise ConfigError(
                f"scene.start=consistent: the volume constraint sum_j V_j W_ij = 1 has "
                f"V <= 0 (min V / mean V = {v.min() / v.mean():.3g}) with this kernel and h; "
                "use a positive definite kernel (kernel=wendland_c2) or scene.start=nominal"
            )
        p = pressure[ps.pid]  # the rows are in cell order
        ps.u_tot[:] = ps.m * eos.internal_energy(ps.m / v, p, ps.material)
        if hydro.h_condition() != H_FROM_VOLUME or not hydro.params.adaptive_h:
            return iteration  # h from the positions alone: one solve is the fixed point
    raise ConfigError(
        f"scene.start=consistent: h from the volume did not settle in {MAX_ITER} "
        "(u, h) iterations; use kernel.h_from=number_density"
    )


def relaxed_start(hydro, eos, pressure):
    """consistent_start, then the positions relaxed at the intended pressure (module docstring);
    returns (moves, the final max |a| h / c^2)."""
    ps = hydro.p
    if np.ptp(pressure) > 1e-12 * np.abs(pressure).max():
        raise ConfigError(
            "scene.start=relaxed needs a uniform initial pressure (the scene has "
            f"{pressure.min():.4g} .. {pressure.max():.4g}); use scene.start=consistent"
        )
    v_scene = ps.in_label_order("v")
    ps.v[:] = 0.0  # the relaxation's own velocity (permuted with the particles)
    residual = np.inf
    moves = 0
    for moves in range(RELAX_ITER + 1):
        try:
            consistent_start(hydro, eos, pressure)
        except ConfigError as err:
            raise ConfigError(f"scene.start=relaxed, after {moves} moves: {err}") from None
        hydro.start()  # the forces at the consistent u
        residual = float(np.max(np.linalg.norm(ps.acc, axis=1) * ps.h / np.maximum(ps.cs, 1e-300) ** 2))
        if residual < RELAX_TOL or moves == RELAX_ITER:
            break
        dt = hydro.timestep()
        ps.v *= RELAX_DAMPING
        ps.v += ps.acc * dt
        ps.x += ps.v * dt
    ps.v[:] = v_scene[ps.pid]
    hydro.start()
    return moves, residual
