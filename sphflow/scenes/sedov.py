"""Sedov-Taylor point blast, 2D (default) or 3D (Sedov 1959; Kamm & Timmes 2007; REFERENCES.md).

Periodic box [-1/2, 1/2)^d with a uniform cold gas: rho0 = 1, p0 = 1e-6 (`p0`), at rest, on a
cell-centred cubic lattice of `n_per_side` points per side (the blast centre, the origin, lies
between lattice points).  The energy E = 1 is added as internal energy to the particles within
`inject_radius` lattice spacings of the centre (default 2.5: 20 particles in 2D, 80 in 3D),
weighted by the M4 kernel shape of support `inject_radius`, sum_i m_i du_i = E exactly.
gamma = 5/3 in the experiment file.  The reference is the similarity solution of
sphflow.exact.sedov with j = dim: R(t) = xi0 (E t^2 / rho0)^(1/(j+2)) (xi0 = 1.15379 in 2D,
1.15167 in 3D for gamma = 5/3).  The default t_end = 0.1 (2D: R = 0.365) and 0.05 (3D:
R = 0.347) keep the shock inside the inscribed sphere, away from its periodic images.

Measures, from the radial profile of the mass density sum_j m_j W(r_ij, h_i) (the standard SPH
estimate from the positions, the same for every scheme and ssph's own density; median particle
value in shells of one lattice spacing, out to the inscribed radius 1/2; the median, since single
particles at a front reach 40-900x the post-shock density and moved the shell mean's peak by up
to 10% under 1e-7 changes of eta):
  shock_radius        position of the profile's peak (a parabola through the peak shell and
                      its two neighbours); shock_radius_error = shock_radius / R(t) - 1
  shock_radius_sampled  the same estimator applied to the similarity solution itself, sampled
                      on the run's lattice (each lattice point moved radially to the radius that
                      encloses its mass) and smoothed with the run's kernel, eta and
                      h = eta (m / rho)^(1/d): where the estimator puts an exact blast.  A kernel
                      of width ~h smears the one-sided peak at R inwards, so this lies 3.2%
                      inside R at 64^2 and 1.8% at 128^2 (docs/scenes/sedov.md); the raw error
                      cannot converge faster.  shock_radius_sampled_error = shock_radius /
                      shock_radius_sampled - 1 compares like with like
  shock_radius_own_error  the same from the scheme's own density m / V: for disph it peaks a
                      kernel support ahead of the front, where cold particles at rest with a hot
                      one in their kernel get V = U / y ~ 1e-6 of their share
                      (docs/density_independent_h.md)
  peak_density_ratio  the profile's maximum over the strong-shock value (gamma+1)/(gamma-1) rho0
  l1_density          mean over particles with r < 1.2 R(t) of |rho_i - rho_exact(r_i)| (own density)
  escaped_fraction    fraction of all particles more than a kernel support 2 h (the ambient gas's,
                      the median h) outside R(t)
                      and moving faster than a tenth of the post-shock speed 2 U / (gamma + 1):
                      none in the similarity solution (the gas ahead of the shock is at rest),
                      and the support keeps the smeared front out, so it counts particles that ran
                      ahead of the blast through the cold gas; unlike the radius it does not
                      depend on where a broken front's profile happens to peak
shock_radius and the peak density are also time series (MEASURES).

Measured (tests/test_scene_sedov.py; the experiment runs with conduction.alpha = 1, Price 2008),
2D, 64^2, t = 0.1, radius error / escaped: ssph -1.4% / 0, disph -1.0% / 0, zsph alpha 0.5
-0.9% / 0, alpha 0.1 -0.8% / 0, all without run.u_floor_factor; 3D, 32^3, t = 0.05: disph
-2.0% / 0, zsph alpha 0.5 -2.3% / 0, alpha 0.1 -3.1% / 0.  Without conduction hot particles run ahead along the lattice diagonals (disph 2.8%,
zsph alpha 0.5 2.5% of the box at 64^2) and 3D lands 6.5-8.8% inside R; with h from the volume
(kernel.h_from=volume, the old default) disph let 21.6% escape in a square blast and stopped in
3D with h > L/4 (docs/density_independent_h.md).  vsph's volumes go negative (V <= 0) unless
bounded: with conf/experiment/vsph_blast.yaml (Wendland C2, adaptive h, volumes bounded below,
standard SPH's force form on its volumes; measured without conduction) 0.2% inside R with cg,
1.9% outside with evolve; with the pair force (38) 9.1% inside (docs/vsph_blasts.md).
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..engine.box import Box
from ..engine.kernels import kernel_values
from ..exact.sedov import sedov_solution
from ..options import at_least, number, positive
from ..registry import SCENES, ConfigError
from . import InitialConditions, Scene

T_END = {2: 0.1, 3: 0.05}


def m4_shape(q):
    """Cubic-spline shape on q = r / h in [0, 2] (unnormalised)."""
    q = np.asarray(q, dtype=np.float64)
    return np.where(q < 1.0, 1.0 - 1.5 * q * q + 0.75 * q**3, np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))


def cubic_lattice(n, dim, lo=-0.5, length=1.0):
    """Cell-centred lattice of n^dim points filling [lo, lo + length)^dim."""
    axis = lo + (np.arange(n) + 0.5) * (length / n)
    grids = np.meshgrid(*([axis] * dim), indexing="ij")
    return np.column_stack([g.ravel() for g in grids])


def radial_profile(r, values, width, r_max, statistic="mean"):
    """Mean (or median) of `values` in shells [k width, (k+1) width) up to r_max; (centres, values),
    empty shells nan.  The median ignores single-particle outliers: a shell of the 2D Sedov front
    holds ~80 particles, and one of them at 40x the post-shock density moves the shell's mean by 50%."""
    edges = np.arange(0.0, r_max + width, width)
    n_shells = edges.size - 1
    k = np.digitize(r, edges) - 1
    sel = (k >= 0) & (k < n_shells)
    k, v = k[sel], values[sel]
    counts = np.bincount(k, minlength=n_shells)
    if statistic == "mean":
        with np.errstate(invalid="ignore", divide="ignore"):
            return 0.5 * (edges[:-1] + edges[1:]), np.bincount(k, weights=v, minlength=n_shells) / counts
    if statistic != "median":
        raise ValueError(f"statistic must be 'mean' or 'median', not {statistic!r}")
    order = np.lexsort((v, k))  # by shell, then by value within a shell
    v = v[order]
    start = np.concatenate(([0], np.cumsum(counts)[:-1]))
    lo, hi = start + (counts - 1) // 2, start + counts // 2
    medians = np.full(n_shells, np.nan)
    full = counts > 0
    medians[full] = 0.5 * (v[lo[full]] + v[hi[full]])
    return 0.5 * (edges[:-1] + edges[1:]), medians


def sampled_blast(solution, n, dim, t, energy, rho0, kernel_id, eta):
    """Positions (cubic_lattice(n, dim), each point moved radially so that the mass of the
    similarity solution inside its new radius equals the lattice's inside its old one) and the
    mass density sum_j m_j W(r_ij, h_i), h_i = eta (m / rho_exact)^(1/d), of those with
    R / 2 < r < 3 R / 2: the similarity solution as the scene's estimator sees it
    (numpy and scipy: run once per run, at the end)."""
    # scipy imported here: every plug-in module is imported at start-up
    from scipy.integrate import cumulative_trapezoid
    from scipy.spatial import cKDTree

    R = float(solution.radius(t, energy, rho0))
    x0 = cubic_lattice(n, dim)
    r0 = np.sqrt((x0 * x0).sum(axis=1))
    radii = np.linspace(0.0, R, 100_001)[:-1]  # up to R, not at it (the profile is ambient there)
    with np.errstate(divide="ignore"):  # u = p / rho at the centre, rho = 0: not used
        rho = solution.profile(radii, t, energy, rho0)["density"]
    # enclosed mass / (solid angle rho0), normalised so that all the swept mass R^d / d lies inside R
    enclosed = cumulative_trapezoid(radii ** (dim - 1) * rho, radii, initial=0.0)
    enclosed *= R**dim / dim / enclosed[-1]
    swept = r0 < R
    r = r0.copy()
    r[swept] = np.interp(r0[swept] ** dim / dim, enclosed, radii)
    x = x0 * np.divide(r, r0, out=np.ones_like(r), where=r0 > 0)[:, None]
    m = rho0 / n**dim
    h = eta * (m / solution.profile(r, t, energy, rho0)["density"]) ** (1.0 / dim)
    band = np.flatnonzero((r > 0.5 * R) & (r < 1.5 * R))
    tree = cKDTree(x + 0.5, boxsize=1.0)  # the periodic unit box
    neighbours = tree.query_ball_point(x[band] + 0.5, 2.0 * h[band])
    row = np.repeat(np.arange(band.size), [len(js) for js in neighbours])  # pair -> its band particle
    i = band[row]
    d = x[np.concatenate(neighbours)] - x[i]
    d -= np.round(d)
    q = np.sqrt((d * d).sum(axis=1)) / h[i]
    w = kernel_values(q, 1.0, kernel_id, dim)[0] / h[i] ** dim  # W(r, h) = h^-d W(r / h, 1)
    return x[band], m * np.bincount(row, weights=w, minlength=band.size)


def peak_position(centres, means):
    """Position and value of the maximum of a binned profile, refined by a parabola."""
    finite = np.isfinite(means)
    k = int(np.nanargmax(np.where(finite, means, -np.inf)))
    r_peak, v_peak = centres[k], means[k]
    if 0 < k < means.size - 1 and finite[k - 1] and finite[k + 1]:
        a, b, c = means[k - 1], means[k], means[k + 1]
        denom = a - 2.0 * b + c
        if denom < 0.0:
            shift = 0.5 * (a - c) / denom
            r_peak = centres[k] + shift * (centres[1] - centres[0])
            v_peak = b - 0.25 * (a - c) * shift
    return float(r_peak), float(v_peak)


@dataclass
class SedovConfig:
    name: str = "sedov"
    dim: int = number(2, 2, 3)  # 2 | 3
    n_per_side: int = at_least(64, 8)  # lattice points per side of the unit box
    energy: float = positive(1.0)
    rho0: float = positive(1.0)
    p0: float = positive(1.0e-6)
    inject_radius: float = positive(2.5)  # in lattice spacings
    t_end: Optional[float] = positive(None)  # None: 0.1 in 2D, 0.05 in 3D


@SCENES.register("sedov", SedovConfig)
class Sedov(Scene):
    picture = "density.png"
    MEASURES = {
        "shock_radius": ("radius of the peak of the shell-median mass-density profile", "L"),
        "peak_density": ("maximum of the radial mass-density profile", "M L-d"),
    }

    def __init__(self, cfg, eos):
        super().__init__(cfg, eos)
        self.dim = int(cfg.dim)
        self.require_eos(eos, ("ideal",), "similarity solution")
        self.gamma = float(eos.gamma)
        self.solution = sedov_solution(self.gamma, self.dim)
        self._t_end = float(cfg.t_end) if cfg.t_end is not None else T_END[self.dim]
        self.dx = 1.0 / int(cfg.n_per_side)
        if self.radius(self._t_end) > 0.45:
            raise ConfigError(
                f"the shock reaches R = {self.radius(self._t_end):.3f} by t_end = {self._t_end:g}, "
                "too close to the box edge 0.5; use a smaller scene.t_end"
            )

    @property
    def t_end(self):
        return self._t_end

    @classmethod
    def particle_count(cls, cfg, eos):
        return int(cfg.n_per_side) ** int(cfg.dim)

    def radius(self, t):
        return float(self.solution.radius(t, self.cfg.energy, self.cfg.rho0))

    def initial_conditions(self):
        cfg = self.cfg
        n, dim = int(cfg.n_per_side), self.dim
        x = cubic_lattice(n, dim)
        m = np.full(x.shape[0], cfg.rho0 * self.dx**dim)
        u = self.eos.internal_energy(np.full(x.shape[0], cfg.rho0), np.full(x.shape[0], cfg.p0))
        r = np.sqrt((x * x).sum(axis=1))
        w = m4_shape(2.0 * r / (cfg.inject_radius * self.dx))
        if not (w > 0).any():
            raise ConfigError("scene.inject_radius holds no particle")
        u = u + cfg.energy * w / (w.sum() * m)
        box = Box(np.full(dim, -0.5), np.full(dim, 0.5), np.ones(dim, dtype=bool))
        return InitialConditions(x=x, v=np.zeros_like(x), m=m, u=u, spacing=np.full(x.shape[0], self.dx), box=box)

    def sampled_radius(self, t):
        """shock_radius of the similarity solution sampled on this lattice (sampled_blast); nan at
        t = 0 or before attach_kernel."""
        if not t > 0 or self.kernel_id is None:
            return float("nan")
        cfg = self.cfg
        n = int(cfg.n_per_side)
        args = (self.solution, n, self.dim, float(t), float(cfg.energy), float(cfg.rho0), self.kernel_id, self.eta)
        x, density = sampled_blast(*args)
        r = np.sqrt((x * x).sum(axis=1))
        return peak_position(*radial_profile(r, density, self.dx, 0.5, "median"))[0]

    def exact(self, r, t):
        return self.solution.profile(r, t, self.cfg.energy, self.cfg.rho0, self.cfg.p0)

    def _profile(self, fields, density="mass_density"):
        r = np.sqrt((fields["position"] ** 2).sum(axis=1))
        centres, means = radial_profile(r, fields[density], self.dx, 0.5, "median")
        return r, centres, means

    def measures(self, fields, t):
        _, centres, means = self._profile(fields)
        r_peak, rho_peak = peak_position(centres, means)
        return {"shock_radius": r_peak, "peak_density": rho_peak}

    def errors(self, fields, t):
        r, centres, means = self._profile(fields)
        r_peak, rho_peak = peak_position(centres, means)
        r_own = peak_position(*self._profile(fields, "density")[1:])[0]
        R = self.radius(t)
        sel = r < 1.2 * R
        exact = self.exact(r[sel], t)
        rho_jump = (self.gamma + 1.0) / (self.gamma - 1.0) * self.cfg.rho0
        # the similarity solution's post-shock speed 2 U / (gamma + 1), U = dR/dt = alpha R / t
        v_post = 2.0 * self.solution.alpha * R / (t * (self.gamma + 1.0)) if t > 0 else np.inf
        speed = np.sqrt((fields["velocity"] ** 2).sum(axis=1))
        # a kernel support of the ambient gas (median h) ahead of R: the smeared front does not count
        support = 2.0 * float(np.median(fields["smoothing_length"]))
        escaped = (r > R + support) & (speed > 0.1 * v_post)
        r_sampled = self.sampled_radius(t)
        return {
            "shock_radius": r_peak,
            "shock_radius_exact": R,
            "shock_radius_error": r_peak / R - 1.0 if R > 0 else float("nan"),  # t = 0: no shock yet
            "shock_radius_own_error": r_own / R - 1.0 if R > 0 else float("nan"),
            "shock_radius_sampled": r_sampled,
            "shock_radius_sampled_error": r_peak / r_sampled - 1.0 if R > 0 else float("nan"),
            "peak_density_ratio": rho_peak / rho_jump,
            "l1_density": (
                float(np.mean(np.abs(fields["density"][sel] - exact["density"]))) if sel.any() else float("nan")
            ),
            "escaped_fraction": float(escaped.mean()),
        }

    def plot(self, ds, path):
        from ..io.plots import map_plot

        if self.dim == 3:  # the slice |z| < dx/2... one lattice plane on each side of z = 0
            z = ds.position.isel(time=-1).values[:, 2]
            ds = ds.isel(particle=np.flatnonzero(np.abs(z) < self.dx))
        map_plot(ds, path, "density", extent=(-0.5, 0.5, -0.5, 0.5))
