"""Sedov-Taylor blast: the similarity solution (sphflow/exact/sedov.py) and the 2D and 3D scene.

Measured (2026-12-18, M4 eta 1.2, alpha 0.8 + Balsara, gamma 5/3, t = 0.1 in 2D (R = 0.3649),
0.05 in 3D; disph and zsph with h from the number density and the grad-h terms, their defaults,
docs/density_independent_h.md; the experiment's artificial conduction of u, conduction.alpha 1).
shock radius error: the peak of the shell-median profile of the mass density sum_j m_j W_ij
(every scheme's particles measured alike; ssph's own density), and in brackets of the scheme's
own density m / V; escaped: the fraction of the box more than a kernel support ahead of R and
moving (PYTHONPATH=. python -m analysis.sedov_blast):

  size   scheme       radius error        escaped   L1 rho (own, r < 1.2 R)
  32^2   ssph         -1.2%               0         0.53
  32^2   disph        -0.9% (+33%)        0         0.93
  32^2   zsph 0.5     -1.8% (+33%)        0         0.59
  32^2   zsph 0.1     -2.6% (-2.7%)       0         0.44
  64^2   ssph         -1.4%               0         0.37
  64^2   disph        -1.0% (+17.5%)      0         2.0
  64^2   zsph 0.5     -0.9% (-0.9%)       0         0.65
  64^2   zsph 0.1     -0.8% (-0.4%)       0         0.37
  128^2  ssph         -1.0%               0         0.27
  128^2  disph        -1.0% (+9.6%)       0.2%      1.22
  128^2  zsph 0.5     -1.1% (-1.1%)       0.15%     0.39
  128^2  zsph 0.1     -1.0% (-1.0%)       0         0.25
  32^3   ssph         -2.0%               0         0.48
  32^3   disph        -2.0% (+39%)        0         1.05
  32^3   zsph 0.5     -2.3% (+32%)        0         0.60
  32^3   zsph 0.1     -3.1% (-3.8%)       0         0.36
  48^3   ssph         -0.7%               0         0.50
  48^3   disph        -0.6% (+27%)        0         1.49
  48^3   zsph 0.5     -0.9% (+22%)        0         0.68
  48^3   zsph 0.1     -1.7% (-1.5%)       0         0.39

Against the similarity solution sampled on the same lattice and measured alike (sampled_blast:
itself 3.7%, 3.2%, 1.8%, 1.3% inside R at 32^2-256^2, 4.3% and 2.7% at 32^3 and 48^3) each
front leads by 1.1-2.9% at 32^2, 1.9-2.5% at 64^2, 0.7-0.8% at 128^2, 0.5-0.9% at 256^2 (raw
error there -0.4 .. -0.7%), 1.3-2.4% at 32^3, 1.0-2.2% at 48^3 (docs/scenes/sedov.md).

Without conduction (conduction.alpha=0): 64^2 ssph -1.2% / 0.1%, disph -1.0% / 2.8%, zsph 0.5
-1.1% / 2.5%, zsph 0.1 -2.6% / 1.1% (the lattice diagonals' jets of hot particles, up to 1.3 R;
128^2 disph 4.0%); 32^2 ssph -5.3%; 32^3 disph -8.8%, zsph 0.5 -6.5%, zsph 0.1 -7.7%, ssph
-5.0% (SWIFT pressure-energy -7.3%).  The own density of disph (and of zsph at alpha 0.5) peaks
a kernel support ahead of the front: a cold particle with a hot one inside its kernel has y ~ the
hot one's Z, so V = Z / y ~ 1e-6 of its share and m / V reaches 10-400 while it sits at rest on
its lattice site (alpha 0.1: y = p^0.1 varies 6x, no such ring).  Before (h = eta V^(1/d),
viscosity V_i V_j rho_h with rho = m / V): disph 64^2 +17.5% own-density radius, 21.6% escaped,
a square blast; zsph alpha 0.5 failed (h > L/4), alpha 0.1 needed run.u_floor_factor=0.5; 3D
disph stopped at t = 0.0058 (h > L/4).
"""

import numpy as np
import pytest

from sphflow.config import compose
from sphflow.engine.kernels import M4, lattice_sum
from sphflow.exact.sedov import sedov_profile, sedov_solution, shock_radius
from sphflow.run import build
from sphflow.scenes.sedov import peak_position, radial_profile, sampled_blast

from .conftest import run_one_thread

# REFERENCES.md (Kamm & Timmes 2007)
XI0 = {
    (1.4, 1): 0.97543,
    (1.4, 2): 1.00402,
    (1.4, 3): 1.03278,
    (5.0 / 3.0, 1): 1.18370,
    (5.0 / 3.0, 2): 1.15379,
    (5.0 / 3.0, 3): 1.15167,
}


@pytest.mark.parametrize("gamma, j", list(XI0))
def test_xi0_matches_the_table(gamma, j):
    assert sedov_solution(gamma, j).xi0 == pytest.approx(XI0[(gamma, j)], abs=6e-6)


@pytest.mark.parametrize("gamma, j", list(XI0))
def test_similarity_profile_is_consistent(gamma, j):
    """Strong-shock jump at R, swept-up mass inside R, energy E = 1 recovered by quadrature."""
    sol = sedov_solution(gamma, j)
    t, R = 0.3, float(shock_radius(0.3, gamma=gamma, j=j))
    prof = sedov_profile(np.array([R * (1 - 1e-9), R * (1 + 1e-9)]), t, gamma=gamma, j=j)
    U = 2.0 / (j + 2.0) * R / t
    assert prof["density"][0] == pytest.approx((gamma + 1) / (gamma - 1), rel=1e-6)
    assert prof["velocity"][0] == pytest.approx(2 * U / (gamma + 1), rel=1e-6)
    assert prof["pressure"][0] == pytest.approx(2 * U * U / (gamma + 1), rel=1e-6)
    assert (prof["density"][1], prof["velocity"][1]) == (1.0, 0.0)
    sigma = {1: 2.0, 2: 2 * np.pi, 3: 4 * np.pi}[j]
    r = np.linspace(0.0, R, 200001)[1:]
    p = sedov_profile(r, t, gamma=gamma, j=j)
    mass = np.trapezoid(p["density"] * sigma * r ** (j - 1), r)
    assert mass == pytest.approx(sigma * R**j / j, rel=2e-4)
    energy = np.trapezoid(
        (0.5 * p["density"] * p["velocity"] ** 2 + p["pressure"] / (gamma - 1)) * sigma * r ** (j - 1), r
    )
    assert energy == pytest.approx(1.0, rel=2e-4)
    # centre: v / r -> a constant, p -> a constant
    assert np.all(np.diff(sol.lam) > 0)


def sedov(*overrides):
    return run_one_thread("sedov", *overrides)


def test_energy_is_deposited_at_the_centre():
    setup = build(compose(["+experiment=sedov"]))
    ics = setup.scene.initial_conditions()
    e = (ics.m * ics.u).sum() - ics.m.sum() * setup.eos.internal_energy(1.0, 1e-6)
    assert e == pytest.approx(1.0, rel=1e-12)
    hot = ics.u > 1.0
    assert 10 <= hot.sum() <= 30 and np.sqrt((ics.x[hot] ** 2).sum(axis=1)).max() < 2.5 / 64


def test_ssph_2d_shock_radius_within_3_percent():
    setup, buffer, status, info, errors = sedov("scheme=ssph")
    assert status == "completed"
    assert abs(errors["shock_radius_error"]) < 0.03  # measured -1.4% (no conduction: -1.2%)
    assert errors["shock_radius_exact"] == pytest.approx(1.15379 * 0.1**0.5, rel=1e-5)
    assert 0.65 < errors["peak_density_ratio"] < 1.05  # measured 0.781
    assert errors["l1_density"] < 0.42  # measured 0.366 (no conduction: 0.412)
    assert errors["escaped_fraction"] < 0.002  # measured 0 (no conduction: 0.0010, the diagonal jets)
    # the shock radius time series follows R ~ t^(1/2): the last half of it within 5%
    t = np.array(buffer.times[5:])
    radius = np.array(buffer.measures["shock_radius"][5:])
    np.testing.assert_allclose(radius, 1.15379 * t**0.5, rtol=0.05)
    energy = np.array(buffer.energy)
    assert abs(energy[-1] - energy[0]) / energy[0] < 1e-3


def test_3d_scene_builds_and_steps():
    setup = build(compose(["+experiment=sedov", "scene.dim=3", "scene.n_per_side=16", "scheme=ssph"]))
    assert setup.scene.dim == 3 and setup.hydro.p.n == 16**3 and setup.t_end == 0.05
    hydro = setup.hydro
    hydro.start()
    for _ in range(3):
        hydro.step(hydro.timestep())
    assert np.isfinite(hydro.p.x).all()


@pytest.mark.parametrize(
    "dim, n, behind, inside", [(2, 64, 0.032, -0.0323), (2, 128, 0.014, -0.0177), (3, 32, 0.28, -0.0428)]
)
def test_the_estimator_puts_the_sampled_blast_inside_R(dim, n, behind, inside):
    """The similarity solution sampled on the lattice and smoothed like a run (sampled_blast):
    its ambient density is the lattice's kernel sum, behind the front (0.6-0.85 R) it departs
    from the exact profile by `behind` on average (measured; first order in h), and the shell-median peak lies `inside` R (measured; 256^2: -1.27%), the
    floor of what shock_radius_error can show at this size."""
    sol, t = sedov_solution(5.0 / 3.0, dim), 0.1 if dim == 2 else 0.05
    R = float(sol.radius(t))
    x, rho = sampled_blast(sol, n, dim, t, 1.0, 1.0, M4, 1.2)
    r = np.sqrt((x * x).sum(axis=1))
    ambient = r > R + 2.0 * 1.2 / n + 1e-9  # beyond a kernel support of the front
    np.testing.assert_allclose(rho[ambient], lattice_sum(M4, dim, 1.2), rtol=1e-12)
    shell = (r > 0.6 * R) & (r < 0.85 * R)
    relative = np.abs(rho[shell] / sol.profile(r[shell], t)["density"] - 1.0)
    assert relative.mean() == pytest.approx(behind, rel=0.1)
    r_peak = peak_position(*radial_profile(r, rho, 1.0 / n, 0.5, "median"))[0]
    assert r_peak / R - 1.0 == pytest.approx(inside, abs=2e-3)


def test_shell_median_ignores_a_single_spike():
    """One particle at 100x the post-shock 4 (zsph at eta 1.19 reached 900x) in a shell of 80 moves
    the shell mean past the shock's and the median not at all."""
    rng = np.random.default_rng(0)
    r = np.repeat([0.05, 0.15, 0.25], 80) + rng.uniform(-0.04, 0.04, 240)
    rho = np.repeat([1.0, 4.0, 1.0], 80)
    rho[200] = 400.0  # in the outer shell
    _, means = radial_profile(r, rho, 0.1, 0.3)
    _, medians = radial_profile(r, rho, 0.1, 0.3, "median")
    np.testing.assert_allclose(medians, [1.0, 4.0, 1.0])
    assert means[2] == pytest.approx(1.0 + 399.0 / 80)
    assert peak_position(*radial_profile(r, rho, 0.1, 0.3))[0] > 0.2  # the mean's peak jumps out
    with pytest.raises(ValueError, match="statistic"):
        radial_profile(r, rho, 0.1, 0.3, "mode")


def test_density_independent_blasts_at_32():
    """32^2 (~5-15 s each), the experiment's conduction (alpha_u 1): disph and zsph (alpha 0.5,
    0.1) complete without run.u_floor_factor, the mass-density front within 3% of R, nothing
    escaped (each ingredient alone: test_the_blast_needs_the_number_density_h_and_conduction)."""
    runs = {
        name: sedov(*extra, "scene.n_per_side=32")
        for name, extra in (
            ("disph", ("scheme=disph",)),
            ("zsph 0.5", ("scheme=zsph", "scheme.alpha=0.5")),
            ("zsph 0.1", ("scheme=zsph", "scheme.alpha=0.1")),
            ("ssph", ("scheme=ssph",)),
        )
    }
    assert all(run[2] == "completed" for run in runs.values())
    error = {name: run[4]["shock_radius_error"] for name, run in runs.items()}
    escaped = {name: run[4]["escaped_fraction"] for name, run in runs.items()}
    assert -0.02 < error["disph"] < 0.0  # measured -0.9%
    assert -0.03 < error["zsph 0.5"] < -0.005  # measured -1.8%
    assert -0.035 < error["zsph 0.1"] < -0.015  # measured -2.6%
    assert -0.02 < error["ssph"] < 0.0  # measured -1.2% (no conduction: -5.3%)
    # against the similarity solution measured alike (3.7% inside R at 32^2): each front is ahead
    sampled = {name: run[4]["shock_radius_sampled_error"] for name, run in runs.items()}
    for name, measured in (("disph", 0.029), ("zsph 0.5", 0.020), ("zsph 0.1", 0.011), ("ssph", 0.026)):
        assert sampled[name] == pytest.approx(measured, abs=0.004), name
    for name in ("disph", "zsph 0.5", "zsph 0.1", "ssph"):
        assert escaped[name] < 0.002, name  # measured 0
    # the own density's ring ahead of the front (module docstring) at alpha 0.5 and 1, not 0.1
    assert runs["disph"][4]["shock_radius_own_error"] > 0.2  # measured +33%
    assert abs(runs["zsph 0.1"][4]["shock_radius_own_error"]) < 0.04  # measured -2.7%


@pytest.mark.slow
def test_the_blast_needs_the_number_density_h_and_conduction():
    """32^2: each of the two ingredients alone leaves gas escaping ahead of the front."""
    no_conduction = sedov("scheme=disph", "scene.n_per_side=32", "conduction.alpha=0")[4]
    volume_h = sedov("scheme=disph", "scene.n_per_side=32", "kernel.h_from=volume")[4]
    assert 0.004 < no_conduction["escaped_fraction"] < 0.015  # measured 0.0078
    assert volume_h["escaped_fraction"] > 0.04  # measured 0.059 (no conduction either: 0.199)


@pytest.mark.slow
def test_density_independent_blasts_at_64():
    """64^2 (4-8 s each on a free core): the issue-21 size.  Radius within 3% and nothing
    escaped for disph and zsph (alpha 0.5, 0.1); the raw error stays near -1% from 32^2 as
    ssph's does, since the estimator puts the exact blast 3.2% inside R here; against that
    (shock_radius_sampled_error) each front is 2.3-2.5% ahead."""
    measured = {
        "disph": (("scheme=disph",), -0.010, -0.009, 0.0231),
        "zsph 0.5": (("scheme=zsph", "scheme.alpha=0.5"), -0.009, -0.018, 0.0240),
        "zsph 0.1": (("scheme=zsph", "scheme.alpha=0.1"), -0.008, -0.026, 0.0249),
    }
    for name, (extra, at_64, at_32, sampled) in measured.items():
        status, info, errors = sedov(*extra)[2:]
        assert status == "completed", name
        assert errors["shock_radius_error"] == pytest.approx(at_64, abs=0.005), name
        assert errors["shock_radius_sampled_error"] == pytest.approx(sampled, abs=0.004), name
        assert abs(errors["shock_radius_error"]) < 0.03 and errors["escaped_fraction"] < 0.002, name  # measured 0
        if name != "disph":
            assert abs(errors["shock_radius_error"]) < 0.7 * abs(at_32), name
    no_conduction = sedov("scheme=disph", "conduction.alpha=0")[4]
    assert 0.02 < no_conduction["escaped_fraction"] < 0.04  # measured 0.028


@pytest.mark.slow
def test_density_independent_blasts_converge_at_128():
    """128^2 (26 s disph, 54 s zsph 0.5 on a free core): against the sampled blast the front's
    lead falls from 2.3-2.4% at 64^2 to 0.7%, and the own density's ring ahead of the front
    halves with h (disph +33%, +17.5%, +9.6%, +4.5% from 32^2 to 256^2); escaped 0.2% and
    0.15%, under the issue's 1%.  At 256^2 (230-500 s, not run here) the raw error falls to
    -0.64% (disph), -0.43% (zsph 0.5), -0.48% (ssph) while the lead stays at 0.6-0.9%."""
    for extra, sampled, escaped in (
        (("scheme=disph",), 0.0074, 0.0020),
        (("scheme=zsph", "scheme.alpha=0.5"), 0.0072, 0.0015),
    ):
        status, info, errors = sedov(*extra, "scene.n_per_side=128")[2:]
        assert status == "completed", extra
        assert errors["shock_radius_sampled_error"] == pytest.approx(sampled, abs=0.003), extra
        assert errors["shock_radius_sampled_error"] < 0.5 * 0.023, extra  # the 64^2 lead, halved
        assert abs(errors["shock_radius_error"]) < 0.02, extra  # measured -1.04%, -1.06%
        assert errors["escaped_fraction"] <= 2.0 * escaped, extra
        if extra == ("scheme=disph",):
            assert 0.07 < errors["shock_radius_own_error"] < 0.12  # measured +9.6% (64^2: +17.5%)


@pytest.mark.slow
def test_density_independent_blasts_in_3d():
    """32^3 (~5-10 min each on a free core), t = 0.05: disph and zsph complete, radius within 5%
    (SWIFT pressure-energy -7.3%; without conduction -6.5 .. -8.8%), nothing escaped.  Measured:
    disph -2.0%, zsph alpha 0.1 -3.1%, alpha 0.5 -2.3% (200 s, 2026-12-18)."""
    for extra, measured in (
        (("scheme=disph",), -0.020),
        (("scheme=zsph", "scheme.alpha=0.5"), -0.023),
        (("scheme=zsph", "scheme.alpha=0.1"), -0.031),
    ):
        status, info, errors = sedov(*extra, "scene.dim=3", "scene.n_per_side=32")[2:]
        assert status == "completed", extra
        assert errors["shock_radius_error"] == pytest.approx(measured, abs=0.01), extra
        assert abs(errors["shock_radius_error"]) < 0.05, extra
        assert errors["escaped_fraction"] < 0.005, extra  # measured 0 (disph)


# vsph through the blast (docs/vsph_blasts.md): Wendland C2 (M4's 2D kernel matrix turns indefinite
# at eta >= 1.5), h from the number density, and the volumes bounded below (0.25 x the gather
# volume); with the pair force (38) the shock lags, with standard SPH's form on vsph's volumes it
# does not.  conf/experiment/vsph_blast.yaml is VSPH + BOUNDED["cg"] + STANDARD.
# measured without conduction (the sedov experiment sets conduction.alpha = 1; the recipe turns it off)
VSPH = ("scheme=vsph", "kernel=wendland_c2", "scheme.adaptive_h=true", "conduction.alpha=0")
BOUNDED = {"cg": ("solver=bounded",), "evolve": ("solver=bounded", "solver.inner=evolve", "solver.floor=0.5")}
STANDARD = ("scheme.force_form=standard",)
# evolve with the standard form: 16 sweeps a step at the default floor (8: +3.3%; floor 0.5: +4.0%)
EVOLVE_STANDARD = ("solver=bounded", "solver.inner=evolve", "+solver.inner_options.sweeps=16")


def test_the_vsph_blast_recipe_is_these_overrides():
    from omegaconf import OmegaConf

    recipe = compose(["+experiment=[sedov,vsph_blast]"])
    spelled = compose(["+experiment=sedov", *VSPH, *BOUNDED["cg"], *STANDARD])
    assert OmegaConf.to_container(recipe) == OmegaConf.to_container(spelled)


@pytest.mark.parametrize("solver", ["cg", "evolve"])
def test_vsph_volumes_go_negative_without_a_bound(solver):
    """24^2: A V = 1 puts V <= 0 at step 30 (t = 0.026) on the four lattice-symmetric particles at
    the inner edge of the shell (r = 0.165), whose 19 neighbours' volumes already cover them
    (sum_(j != i) V_j W_ij = 1.03); their rows are no worse conditioned than the lattice's (the
    patch around them: 33, the whole matrix: 37).  Recorded as the run's failure."""
    status, info = sedov(*VSPH, f"solver={solver}", "scene.n_per_side=24")[2:4]
    assert status.startswith("failed: V <= 0")
    assert 0.02 < info["failed_time"] < 0.03  # measured 0.0260 (cg and evolve)


@pytest.mark.parametrize(
    "inner, form, radius", [("cg", "pair", -0.158), ("evolve", "pair", -0.138), ("cg", "standard", -0.127)]
)
def test_vsph_bounded_completes_the_blast(inner, form, radius):
    """24^2 with solver=bounded: completes; at most 36 (cg) and 47 (evolve) rows sit at the bound,
    the shell's inner edge (evolve at floor 0.25: u <= 0 at step 60).  The peak of the mass
    density lies 15-16% inside R with the pair force, 12.7% with the standard form, where ssph's
    (Wendland C2) lies 10.1% inside at this size (64^2: test_vsph_bounded_64)."""
    extra = STANDARD if form == "standard" else ()
    setup, buffer, status, info, errors = sedov(*VSPH, *BOUNDED[inner], *extra, "scene.n_per_side=24")
    assert status == "completed"
    assert 20 <= max(buffer.steps["bound_rows"]) <= 80  # measured 36 / 47 / 56
    assert errors["shock_radius_error"] == pytest.approx(radius, abs=0.02)
    assert errors["escaped_fraction"] == 0.0
    if inner == "cg":  # free rows: A V = 1 to tol
        assert max(buffer.steps["solver_residual"]) <= 1e-8 * (1 + 1e-9)
    energy = np.array(buffer.energy)
    assert abs(energy[-1] - energy[0]) / energy[0] < 1e-3  # measured 6.2e-4 / 6.0e-4 / 1.7e-4 (ssph 6.0e-4)


@pytest.mark.slow
@pytest.mark.parametrize("solver, low, high", [("cg", -0.03, 0.03), ("evolve", -0.03, 0.03)])
def test_vsph_bounded_64(solver, low, high):
    """64^2, the issue's bar: the shock radius (the mass density's peak) within 3% of R with the
    standard form, cg -0.2% (own density m / V: +0.2%), evolve (16 sweeps a step) +1.9% (own +3.5%);
    ssph with Wendland C2 -0.4%.  Hot particles run ahead along the lattice diagonals: 3.1% / 2.0%
    escaped (ssph 0.1%).  With the pair force (38) cg lags by 9.1% (ssph with that form, 12.0%)."""
    overrides = (*BOUNDED["cg"], *STANDARD) if solver == "cg" else (*EVOLVE_STANDARD, *STANDARD)
    setup, buffer, status, info, errors = sedov(*VSPH, *overrides)
    assert status == "completed"
    assert low < errors["shock_radius_error"] < high  # measured -0.0017 / +0.0194
    assert errors["escaped_fraction"] < 0.05  # measured 0.031 / 0.020
    pair = sedov(*VSPH, *BOUNDED["cg"])[4] if solver == "cg" else None
    if pair is not None:
        assert -0.11 < pair["shock_radius_error"] < -0.07  # measured -0.0910


@pytest.mark.slow
@pytest.mark.parametrize("solver, low, high", [("cg", -0.14, -0.09), ("evolve", -0.09, -0.03)])
def test_vsph_bounded_3d(solver, low, high):
    """3D, 32^3 (under a load of 13 on 2 cores: cg 69 min, evolve 28 min): completes, the mass
    density's peak 11.4% inside R with cg (own density 7.8%; 2.1% escaped), 5.9% with evolve (own
    4.7%; 0.9%); ssph (M4) 5.0%; the pair form 13.4% (cg) and 11.2% (evolve), own density."""
    overrides = (*BOUNDED["cg"], *STANDARD) if solver == "cg" else (*EVOLVE_STANDARD, *STANDARD)
    setup, buffer, status, info, errors = sedov(*VSPH, *overrides, "scene.dim=3", "scene.n_per_side=32")
    assert status == "completed"
    assert low < errors["shock_radius_error"] < high  # measured -0.1142 / -0.0591
    assert errors["escaped_fraction"] < 0.03  # measured 0.0205 / 0.0089
