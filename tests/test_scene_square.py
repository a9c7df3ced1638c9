"""Square test (Saitoh & Makino 2013): does a density-independent scheme keep the square?

"64^2" here is the dense lattice: n_per_side = 32 outside (spacing 1/32) and the square's
particles at spacing 1/64; equal_spacing puts every particle at spacing 1/64 (4096 particles).
Measured (2026-12, M4 eta 1.2, alpha 0.8 + Balsara), fraction of the square's particles inside
the square / max |v| / c_s / max |p - p0| / p0:

  lattice        t    ssph                  disph                 zsph (alpha 0.5)
  equal_spacing  0.5  0.953 / 0.082 / 0.38  1.000 / 1e-14 / 2.4e-4  1.000 / 1e-14 / 2.4e-4
  equal_spacing  2    0.914 / 0.046 / 0.40  1.000 / 2e-14 / 2.4e-4       -
  equal_mass     0.5  0.930 / 0.128 / 0.44  0.934 / 0.36 / 0.39      0.965 / 0.22 / 0.48
  equal_mass     2    0.938 / 0.029 / 0.40  0.772 / 0.23 / 0.46          -

vsph (Wendland C2 eta 1.3, cg; with M4 its volumes go negative): equal_spacing t = 0.5:
1.000 / 2.4e-12 / 0.0105; t = 2: 1.000 / 0.050 / 0.091 (round-off grows from t ~ 1.4 on);
equal_mass: "failed: V <= 0" at t = 0.66 (0.941 inside at t = 0.6).

The default lattice is equal_spacing, SWIFT's own set-up (SquareTest_2D/run.sh builds 128^2 particles
on one lattice with masses 4:1; REFERENCES.md: SWIFT pressure-energy keeps 99.2% at t = 4).
With one lattice and masses in proportion to density, disph and zsph keep the square exactly
(the pressure is uniform to the lattice sum's 2.4e-4) and ssph rounds its corners off.  With the
equal-mass lattices (SWIFT's makeIC.py, "for comparison to previous methods") the spacing jump at
the square's edge is a sampling error of the kernel sums (disph's initial blip 0.15, as in the 1D
contact scene) and the density-independent schemes, which have no surface tension to resist it,
lose more of the square than ssph by t = 2: the order disph >= 95% > ssph holds on equal_spacing.
More neighbours shrink the initial blip (Wendland C4 eta 2.0: 0.058) but not the loss: disph keeps
0.707 (M4 eta 1.5) and 0.617 (C4 eta 2.0) of the square at t = 2 (ssph 0.922, 0.922), and 0.869
at twice the resolution (n_per_side 64): the dilute particles keep their volume V = U / y wherever
they go, so once the start-up error moves them, dense particles close around each dilute one in
rings (pressure equilibrium at every mixing ratio; density map of the C4 run) and the square's
edge dissolves into the outer gas.  h from the mass density (SWIFT's pressure-energy, Hopkins
2013) instead of h = eta V^(1/d), tried by a script without grad-h terms: 0.902 instead of 0.772.
"""
import numpy as np
import pytest

from sphflow.config import compose
from sphflow.run import build

from .conftest import run_one_thread


VSPH = ("scheme=vsph", "kernel=wendland_c2", "solver=cg")


def square(*overrides):
    return run_one_thread("square", *overrides)


def test_lattices():
    assert compose(["+experiment=square"]).scene.lattice == "equal_spacing"    # SWIFT's set-up
    for lattice, n, masses in (("equal_mass", 1792, 1), ("equal_spacing", 4096, 2)):
        setup = build(compose(["+experiment=square", f"scene.lattice={lattice}"]))
        ics = setup.scene.initial_conditions()
        assert ics.x.shape[0] == n and np.unique(ics.m).size == masses
        rho = ics.m / ics.spacing ** 2
        inside = setup.scene._inside(ics.x)
        assert np.all(rho[inside] == 4.0) and np.all(rho[~inside] == 1.0)
        assert inside[: setup.scene.n_inner].all() and not inside[setup.scene.n_inner:].any()


def test_density_independent_schemes_keep_the_square():
    """equal_spacing, t = 0.5 (4096 particles, ~2-4 s each)."""
    runs = {s: square(f"scheme={s}", "scene.lattice=equal_spacing", "run.t_end=0.5")
            for s in ("ssph", "disph", "zsph")}
    for scheme in ("disph", "zsph"):
        errors = runs[scheme][4]
        assert runs[scheme][2] == "completed"
        assert errors["fraction_inside"] == 1.0
        assert errors["max_mach"] < 3e-14                      # measured 9.7e-15 / 1.0e-14: round-off
        assert errors["pressure_blip"] < 3e-4                   # measured 2.449e-4: the lattice sum's error
    vsph = square(*VSPH, "scene.lattice=equal_spacing", "run.t_end=0.5")
    assert vsph[2] == "completed"
    assert vsph[4]["fraction_inside"] == 1.0
    assert vsph[4]["max_mach"] < 7e-12                          # measured 2.4e-12: round-off, x3 per 0.05 since t 0.35
    assert vsph[4]["pressure_blip"] < 0.02                      # measured 0.0105
    ssph = runs["ssph"][4]
    assert ssph["fraction_inside"] < 0.97                        # measured 0.953
    assert ssph["max_mach"] > 0.04 and ssph["pressure_blip"] > 0.3
    assert ssph["fraction_inside"] < runs["disph"][4]["fraction_inside"]
    series = runs["ssph"][1].measures["fraction_inside"]
    assert series[0] == 1.0 and series[-1] == ssph["fraction_inside"]


def test_equal_mass_lattices_at_half_time():
    """The equal-mass set-up at t = 0.5 (1792 particles): all three schemes lose some corners."""
    ssph = square("scheme=ssph", "scene.lattice=equal_mass", "run.t_end=0.5")[4]
    disph = square("scheme=disph", "scene.lattice=equal_mass", "run.t_end=0.5")[4]
    assert 0.90 < ssph["fraction_inside"] < 0.96                 # measured 0.930
    assert 0.90 < disph["fraction_inside"] < 0.96                # measured 0.934
    assert disph["max_mach"] > 2 * ssph["max_mach"]              # measured 0.36 vs 0.13
    assert disph["pressure_blip"] > 0.3                          # measured 0.39: no equilibrium


@pytest.mark.slow
def test_square_at_t2():
    """t = 2 (the brief's time): equal_spacing keeps the order, equal_mass reverses it."""
    es_ssph = square("scheme=ssph", "scene.lattice=equal_spacing")[4]
    es_disph = square("scheme=disph", "scene.lattice=equal_spacing")[4]
    assert es_disph["fraction_inside"] >= 0.95 > es_ssph["fraction_inside"]
    es_vsph = square(*VSPH, "scene.lattice=equal_spacing")
    assert es_vsph[2] == "completed" and es_vsph[4]["fraction_inside"] >= 0.95   # measured 1.000
    assert es_vsph[4]["max_mach"] > 0.01                                         # measured 0.050
    em_vsph = square(*VSPH, "scene.lattice=equal_mass")
    assert em_vsph[2].startswith("failed: V <= 0") and em_vsph[3]["failed_time"] < 1.0   # t = 0.66
    em_ssph = square("scheme=ssph", "scene.lattice=equal_mass")[4]
    em_disph = square("scheme=disph", "scene.lattice=equal_mass")[4]
    assert em_ssph["fraction_inside"] == pytest.approx(0.938, abs=0.02)
    assert em_disph["fraction_inside"] == pytest.approx(0.772, abs=0.04)
    assert em_disph["fraction_inside"] < em_ssph["fraction_inside"]
    wide = square("scheme=disph", "scene.lattice=equal_mass", "kernel=wendland_c4",
                  "kernel.eta=2.0")[4]   # median 45 neighbours (M4 eta 1.2: ~18)
    assert wide["fraction_inside"] == pytest.approx(0.617, abs=0.04)   # worse than M4 eta 1.2


@pytest.mark.slow
def test_swifts_square_setup():
    """SWIFT's SquareTest_2D as its run.sh runs it: 128^2 particles on one lattice, t = 4 (~90 s).
    REFERENCES.md: SWIFT pressure-energy keeps 99.2% inside; disph here keeps all of them
    (measured 1.000, max Mach 2.5e-13, pressure blip 2.4e-4: the lattice sum's error)."""
    status, info, errors = square("scheme=disph", "scene.n_per_side=64", "run.t_end=4")[2:]
    assert status == "completed"
    assert errors["fraction_inside"] >= 0.999                  # SWIFT 0.992
    assert errors["max_mach"] < 1e-10 and errors["pressure_blip"] < 1e-3
