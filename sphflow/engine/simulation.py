"""One SPH step in a few numba calls; knows arrays and numbers only, no config objects.

The scheme object decides Z (and, for integrated schemes, how it evolves) through hooks:
`weights(particles)` returns the Z array for the gather sum, `correct(hydro)` may make it
consistent with a constraint (zsph's EOS correction), `volumes(hydro)` may replace V (vsph),
`begin_step` / `end_step` / `after_forces` integrate scheme-owned quantities.  Everything
else is shared.
"""

from dataclasses import dataclass

import numpy as np

from . import force, gather, gather_terms, integrate, jit, viscosity
from .box import wrap_periodic
from .neighbours import NO_WEIGHTS, PairList, PairRows, build_grid


@dataclass
class HydroParams:
    """The engine's numbers, all from the run's config (sphflow.run.build)."""

    kernel_id: int
    eta: float  # h = eta V^(1/d), V the volume of the h condition
    adaptive_h: bool  # solve for h each step (else h stays as given)
    h_from: int  # the h condition's weights (gather_terms.H_FROM; kernel.h_from)
    h_tol: float  # relative tolerance of the h solve
    h_max_iter: int  # Newton iterations of the h solve
    av_alpha: float  # artificial viscosity (engine.force); alpha_max if it evolves
    av_beta: float
    av_switch: viscosity.SwitchParams  # how the coefficient evolves (engine.viscosity)
    cond_alpha: float  # artificial conduction coefficient, 0: off (engine.force)
    balsara: bool  # Balsara switch; only in 2D/3D (1D has no shear to protect)
    cfl: float
    h_slack: float  # room for h to grow in the h solve before a grid rebuild
    u_floor_factor: float  # > 0: no kick lowers U below this factor of it


class Hydro:
    """Holds particles, box, scheme and EOS; computes forces and advances a KDK step."""

    def __init__(self, particles, box, scheme, eos, params):
        self.p = particles
        self.box = box
        self.scheme = scheme
        # the run's materials (sphflow.materials.Materials): evaluate(rho, u, p, cs, material)
        self.eos = eos
        self.params = params
        arrays = box.arrays()
        self.length, self.periodic, self.box_lo = arrays.length, arrays.periodic, arrays.lo
        self.pair_count = 0  # pair interactions of the force loop, cumulative
        self.grid = None
        self._pair_j = np.empty(0, dtype=np.int32)  # pair-list storage, grown when needed
        self._pair_w = np.empty(0)  # kernel-matrix entries beside it (vsph)
        self._pair_n = np.zeros(particles.n, dtype=np.int64)
        self._h_cap = np.empty(particles.n)
        self._ones = np.ones(particles.n)  # the number density's weights a = 1
        self._force_params = force.ForceParams(float(params.av_alpha), float(params.av_beta), float(params.cond_alpha))
        self._evolving_alpha = params.av_switch.scheme != viscosity.CONSTANT

    def _frozen_h(self):
        """h as the cap of a constant-h gather (a copy: the pair list records what it covers)."""
        if self._h_cap.shape != self.p.h.shape:
            self._h_cap = np.empty_like(self.p.h)
        np.copyto(self._h_cap, self.p.h)
        return self._h_cap

    def _pair_storage(self, size, weights):
        if self._pair_j.size < size:
            self._pair_j = np.empty(int(1.25 * size) + 64, dtype=np.int32)
        if weights and self._pair_w.size < self._pair_j.size:
            self._pair_w = np.empty(self._pair_j.size)
        return self._pair_j, (self._pair_w if weights else NO_WEIGHTS)

    # -- neighbour grid ------------------------------------------------------------------
    def rebuild(self, slack):
        ps = self.p
        wrap_periodic(ps.x, self.box_lo, self.length, self.periodic)
        self.grid, order = build_grid(ps.x, ps.h, self.box, slack, previous=self.grid)
        if order is not None:
            ps.permute(order)

    # -- forces --------------------------------------------------------------------------
    def h_condition(self):
        """The h condition in effect (gather_terms.H_FROM_*): h_from with adaptive h; at constant h
        there is none, and the gather takes the volume's path."""
        return self.params.h_from if self.params.adaptive_h else gather_terms.H_FROM_VOLUME

    def _h_weights(self, z):
        """The weights a of the h condition (gather.volume_sums): 1, m, or Z itself."""
        mode = self.h_condition()
        if mode == gather_terms.H_FROM_NUMBER:
            return self._ones
        if mode == gather_terms.H_FROM_MASS:
            return self.p.m
        return z

    def _force_coefficients(self):
        """force.ForceParams of this evaluation: the run's coefficients, the grad-h offset
        (standard form, h not from the volume) and the viscosity density of the h condition,
        m_i n_i / a_i (into p.rho_visc)."""
        mode = self.h_condition()
        if mode == gather_terms.H_FROM_VOLUME:
            return self._force_params
        ps = self.p
        if mode == gather_terms.H_FROM_NUMBER:
            np.multiply(ps.m, ps.h_dens, out=ps.rho_visc)
        else:
            np.copyto(ps.rho_visc, ps.h_dens)
        return self._force_params._replace(offset=self.scheme.force_form == force.FORM_STANDARD, visc_mass=True)

    def _gather(self, slack):
        """Rebuild the grid and gather y (and h); widen the grid while some h wants more room."""
        ps, prm = self.p, self.params
        for _attempt in range(8):
            self.rebuild(slack)
            g = self.grid
            z = self.scheme.weights(ps)  # after the rebuild: it permuted the scheme's arrays
            h_cap = g.cell_hmax[g.cell_of] if prm.adaptive_h else self._frozen_h()
            # a scheme that builds the symmetrised kernel matrix (vsph) has its entries stored
            weights = self.scheme.symmetric_kernel_matrix and not prm.adaptive_h
            pair_j, pair_w = self._pair_storage(g.row_start[-1], weights)
            rows = PairRows(g.row_start, pair_j, self._pair_n, pair_w, h_cap)
            settings = gather.GatherParams(
                float(prm.eta),
                bool(prm.adaptive_h),
                float(prm.h_tol),
                int(prm.h_max_iter),
                weights,
                int(self.h_condition()),
            )
            capped = gather.volume_sums(ps.loop_view(z, self._h_weights(z)), g.cells, rows, settings, prm.kernel_id)
            if capped == 0:
                ps.z = z
                g.pairs = PairList(rows, ps.x, prm.kernel_id)
                return
            slack *= 1.5  # some h wanted to grow past the cell reach: widen it and redo
        raise RuntimeError("smoothing lengths did not converge inside the cell list")

    def compute_forces(self, dt=0.0):
        """Volumes, EOS, force factors and the force loop at the current (predicted) state;
        `dt`: the step that led here (the viscosity coefficient evolves over it)."""
        ps, prm = self.p, self.params
        slack = prm.h_slack if prm.adaptive_h else 1.0
        self._gather(slack)
        # the volume and Z solves iterate many short prange loops: one thread below
        # PARALLEL_MIN_SOLVE particles (docs/engine.md, threads)
        if self._threaded(self.scheme.correct, self, threshold=jit.PARALLEL_MIN_SOLVE):
            # the scheme corrected its weights at this h: gather again for the final y and h
            self._gather(slack)
        gather.volume_and_density(ps.loop_view())
        self.scheme.volumes(self)
        np.divide(ps.u_pred, ps.m, out=ps.u)
        self.eos.evaluate(ps.rho, ps.u, ps.p, ps.cs, ps.material)
        coefficients = self._force_coefficients()
        parts = ps.loop_view(hw=self._h_weights(ps.z))
        factors = force.FactorParams(
            int(self.scheme.force_form), bool(prm.balsara and ps.dim > 1), int(prm.kernel_id), int(ps.dim)
        )
        finite = force.force_factors(parts, factors)
        self.scheme.force_factors(self)
        if self._evolving_alpha:
            alpha, div_prev = ps.extra["av_alpha"], ps.extra["av_div_prev"]
            viscosity.update_alpha(alpha, ps.div, div_prev, ps.cs, ps.h, dt, prm.av_switch)
            viscosity.apply_alpha(ps.balsara, ps.cond_lim, alpha, prm.av_switch)
        g = self.grid
        self.pair_count += force.force_sums(parts, g.pairs.rows, g.cells, coefficients, prm.kernel_id, finite)
        self.scheme.after_forces(self)

    def _threaded(self, fn, *args, threshold=None):
        """fn(*args) on one numba thread below `threshold` particles (default
        jit.PARALLEL_MIN_PAIRS), so that also the EOS's and the schemes' prange loops skip
        the fork/join; otherwise with the thread count as set (run.threads), each engine loop
        choosing by its size."""
        limit = jit.PARALLEL_MIN_PAIRS if threshold is None else threshold
        return jit.run_loop(fn, self.p.n, limit, *args)

    def start(self):
        """Initial force evaluation (v_pred = v, U_pred = U at t = 0)."""
        ps = self.p
        ps.v_pred[:] = ps.v
        ps.u_pred[:] = ps.u_tot
        self._threaded(self._start)

    def _start(self):
        if self._evolving_alpha and "av_alpha" not in self.p.extra:
            # alpha_max at t = 0 (an impulsive start is a shock); it decays where nothing is
            self.p.extra["av_alpha"] = np.full(self.p.n, float(self.params.av_switch.alpha_max))
            self.p.extra["av_div_prev"] = np.zeros(self.p.n)
        self.scheme.start(self)
        self.compute_forces()

    def timestep(self):
        return integrate.min_timestep(self.p.h, self.p.vsig, self.params.cfl)

    def step(self, dt):
        """Kick-drift-kick leapfrog: forces at the end of the drift from predicted v, U."""
        self._threaded(self._step, dt)

    def _step(self, dt):
        ps = self.p
        integrate.kick_drift(ps.motion(), dt, self.params.u_floor_factor)
        if self.grid is not None:
            self.grid.pairs = None  # the particles moved: the pair list is stale
        self.scheme.begin_step(self, dt)
        self.compute_forces(dt)
        integrate.kick(ps.motion(), 0.5 * dt, self.params.u_floor_factor)
        self.scheme.end_step(self, dt)

    # -- diagnostics ---------------------------------------------------------------------
    def mass_density(self):
        """sum_j m_j W(r_ij, h_i) at the state of the last force evaluation: the standard SPH
        density estimate, from the positions alone, for every scheme (ssph's own density)."""
        from .matrix import kernel_matrix

        ps = self.p
        if self.grid is None:
            raise RuntimeError("mass_density needs a force evaluation first (start)")
        A = kernel_matrix(ps.x, ps.h, self.grid, self.params.kernel_id)
        return A @ ps.m

    def total_energy(self):
        ps = self.p
        return float(ps.u_tot.sum() + 0.5 * (ps.m[:, None] * ps.v * ps.v).sum())

    def momentum(self):
        return (self.p.m[:, None] * self.p.v).sum(axis=0)
