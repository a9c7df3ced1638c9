"""Pure contact (uniform p, density 1 | 0.25, at rest or advected): the talk's claim that a
density-independent volume has no pressure blip.

Measured after 50 steps (n = 200, M4, eta 1.07): equal-spacing lattice: ssph 0.424,
disph 1.6e-4.  Equal-mass lattices (a 4:1 jump in spacing): ssph 0.495, disph 0.215 -- the
dense side's last particle cannot see across the spacing jump (sum_j V_j W_ij < 1), so
DISPH's pressure error there is a sampling error of the initial lattice, not a blip.
"""
import numpy as np
import pytest

from sphflow.config import compose
from sphflow.registry import SCHEMES
from sphflow.run import build

from .conftest import run_one_thread


def blip_after(scheme, steps=50, *overrides):
    setup = build(compose(["+experiment=contact", f"scheme={scheme}", *overrides]))
    hydro = setup.hydro
    hydro.start()
    for _ in range(steps):
        hydro.step(hydro.timestep())
    return float(np.abs(hydro.p.p - 1.0).max())


def test_disph_has_no_pressure_blip():
    ssph, disph = blip_after("ssph"), blip_after("disph")
    assert ssph > 0.3            # measured 0.424: density-energy SPH's blip
    assert disph < 1e-3          # measured 1.6e-4
    assert disph <= 0.1 * ssph


def test_equal_mass_lattices_show_the_sampling_error():
    ssph = blip_after("ssph", 50, "scene.lattice=equal_mass")
    disph = blip_after("disph", 50, "scene.lattice=equal_mass")
    assert ssph == pytest.approx(0.495, rel=0.1)
    assert disph == pytest.approx(0.215, rel=0.15)
    assert disph < 0.6 * ssph


# bounds on the blip after five crossings (n 100, t 5), from the measured values below
ADVECTED_BLIP = {"ssph": (0.3, 0.5), "disph": (0.0, 1e-3), "zsph": (0.0, 1e-3), "vsph": (0.0, 1e-3)}


@pytest.mark.parametrize("scheme", SCHEMES.names())
def test_advected_contact_after_five_crossings(scheme):
    """v0 = 1 for t = 5 (five crossings of the periodic box): every scheme gives the resting
    contact's blip and L1 (SPH is Galilean invariant; measured equal to 4e-11 relative), so the
    blip is the formulation's, not the advection's.  Measured (n 100): blip ssph 0.397, disph,
    zsph and vsph (cg) 1.6e-4; L1(rho) ssph 1.0e-2, the others 9.7e-5 (n 200: 5.5e-3, 9.7e-5)."""
    common = (f"scheme={scheme}", "scene.n_per_length=100", "scene.t_end=5")
    rest = run_one_thread("contact", *common)
    moving = run_one_thread("contact", *common, "scene.v0=1")
    assert rest[2] == moving[2] == "completed"
    for name in ("pressure_blip", "l1_density", "l1_pressure", "l1_velocity"):
        # l1_velocity is |v - v0|: at rest ~1e-14 for the density-independent schemes
        assert moving[4][name] == pytest.approx(rest[4][name], rel=1e-6, abs=1e-10), name
    assert moving[4]["l1_velocity"] < 3e-3                       # ssph 2.1e-3: the blip's motion
    low, high = ADVECTED_BLIP.get(scheme, (0.0, np.inf))   # a new scheme: invariance only
    assert low < moving[4]["pressure_blip"] < high
    # five crossings bring every particle back: the lattices of both runs coincide
    np.testing.assert_allclose(np.sort(moving[0].hydro.p.x[:, 0]), np.sort(rest[0].hydro.p.x[:, 0]),
                               atol=1e-8)
