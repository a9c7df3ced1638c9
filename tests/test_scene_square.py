"""Square test (Saitoh & Makino 2013): does a density-independent scheme keep the square?

"64^2" here is the dense lattice: n_per_side = 32 outside (spacing 1/32) and the square's
particles at spacing 1/64; equal_spacing puts every particle at spacing 1/64 (4096 particles).
Measured (2026-12-18, M4 eta 1.2, alpha 0.8 + Balsara; disph and zsph take h from the number
density, kernel.h_from's default for them, docs/density_independent_h.md), fraction of the
square's particles inside the square / max |v| / c_s / max |p - p0| / p0:

  lattice            n_per_side  t    ssph                  disph                  zsph 0.5               zsph 0.1
  equal_spacing      32          0.5  0.953 / 0.082 / 0.38  1.000 / 1e-14 / 2.4e-4  1.000 / 1e-14 / 2.4e-4
  equal_spacing      32          2    0.914 / 0.046 / 0.40  1.000 / 2e-14 / 2.4e-4
  equal_mass         32          0.5  0.930 / 0.128 / 0.44  1.000 / 0.068 / 0.105
  equal_mass         32          2    0.938 / 0.029 / 0.40  0.992 / 0.056 / 0.139  1.000 / 0.012 / 0.126  1.000 / 0.019 / 0.167
  equal_mass         64          2                          0.988 / 0.028 / 0.095  0.990 / 0.029 / 0.149
  equal_mass         128         2                          0.990 / 0.026 / 0.122

With h = eta V^(1/d) (kernel.h_from=volume, the old default) disph kept 0.772 (32) and 0.869
(64) of the equal-mass square, blip 0.46 / 0.48: a dilute particle's V = U / y shrinks where
dense particles enter its kernel, its h with it, so it sees fewer of them, and the dense particles
close around it in rings.  SWIFT's pressure-energy scheme (h from the number density) keeps
0.977 at 64 (issue 19).

vsph (Wendland C2 eta 1.3, cg; with M4 its volumes go negative): equal_spacing t = 0.5:
1.000 / 2.4e-12 / 0.0105; t = 2: 1.000 / 0.050 / 0.091 (round-off grows from t ~ 1.4 on);
equal_mass at constant h (its default): "failed: V <= 0" at t = 0.66 (0.941 inside at t = 0.6);
with scheme.adaptive_h=true kernel.h_from=number_density it completes, 0.941 / 0.052 / 0.39.

The default lattice is equal_spacing, SWIFT's own set-up (SquareTest_2D/run.sh builds 128^2 particles
on one lattice with masses 4:1; REFERENCES.md: SWIFT pressure-energy keeps 99.2% at t = 4).
With one lattice and masses in proportion to density, disph and zsph keep the square exactly
(the number density is uniform, so is h, and the pressure is uniform to the lattice sum's 2.4e-4).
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
    assert compose(["+experiment=square"]).scene.lattice == "equal_spacing"  # SWIFT's set-up
    for lattice, n, masses in (("equal_mass", 1792, 1), ("equal_spacing", 4096, 2)):
        setup = build(compose(["+experiment=square", f"scene.lattice={lattice}"]))
        ics = setup.scene.initial_conditions()
        assert ics.x.shape[0] == n and np.unique(ics.m).size == masses
        rho = ics.m / ics.spacing**2
        inside = setup.scene._inside(ics.x)
        assert np.all(rho[inside] == 4.0) and np.all(rho[~inside] == 1.0)
        assert inside[: setup.scene.n_inner].all() and not inside[setup.scene.n_inner :].any()


def test_density_independent_schemes_keep_the_square():
    """equal_spacing, t = 0.5 (4096 particles, ~2-4 s each)."""
    runs = {s: square(f"scheme={s}", "scene.lattice=equal_spacing", "run.t_end=0.5") for s in ("ssph", "disph", "zsph")}
    for scheme in ("disph", "zsph"):
        errors = runs[scheme][4]
        assert runs[scheme][2] == "completed"
        assert errors["fraction_inside"] == 1.0
        assert errors["max_mach"] < 3e-14  # measured 9.7e-15 / 1.0e-14: round-off
        assert errors["pressure_blip"] < 3e-4  # measured 2.449e-4: the lattice sum's error
    vsph = square(*VSPH, "scene.lattice=equal_spacing", "run.t_end=0.5")
    assert vsph[2] == "completed"
    assert vsph[4]["fraction_inside"] == 1.0
    assert vsph[4]["max_mach"] < 7e-12  # measured 2.4e-12: round-off, x3 per 0.05 since t 0.35
    assert vsph[4]["pressure_blip"] < 0.02  # measured 0.0105
    ssph = runs["ssph"][4]
    assert ssph["fraction_inside"] < 0.97  # measured 0.953
    assert ssph["max_mach"] > 0.04 and ssph["pressure_blip"] > 0.3
    assert ssph["fraction_inside"] < runs["disph"][4]["fraction_inside"]
    series = runs["ssph"][1].measures["fraction_inside"]
    assert series[0] == 1.0 and series[-1] == ssph["fraction_inside"]


def test_equal_mass_lattices_at_half_time():
    """The equal-mass set-up at t = 0.5 (1792 particles): disph keeps every corner, ssph rounds them."""
    ssph = square("scheme=ssph", "scene.lattice=equal_mass", "run.t_end=0.5")[4]
    disph = square("scheme=disph", "scene.lattice=equal_mass", "run.t_end=0.5")[4]
    assert 0.90 < ssph["fraction_inside"] < 0.96  # measured 0.930
    assert disph["fraction_inside"] == 1.0  # measured 1.000 (h from V: 0.934)
    assert disph["max_mach"] < ssph["max_mach"]  # measured 0.068 vs 0.128 (h from V: 0.36)
    assert disph["pressure_blip"] < 0.15 < 0.3 < ssph["pressure_blip"]  # measured 0.105, 0.445


def test_equal_mass_square_needs_h_from_the_number_density():
    """Issue 19 at n_per_side 32 (~10 s each), t = 2: disph keeps the equal-mass square with h
    from the number density (its default) and loses it with h from its own volume V = U / y."""
    number = square("scheme=disph", "scene.lattice=equal_mass")
    volume = square("scheme=disph", "scene.lattice=equal_mass", "kernel.h_from=volume")
    assert number[2] == volume[2] == "completed"
    # measured 0.992 / 0.139 (0.984 .. 1.000 over the variants of docs/density_independent_h.md)
    assert number[4]["fraction_inside"] >= 0.98 and number[4]["pressure_blip"] < 0.18
    assert volume[4]["fraction_inside"] < 0.82 and volume[4]["pressure_blip"] > 0.4  # measured 0.771, 0.462
    series = number[1].measures["fraction_inside"]
    assert series[0] == 1.0 and series[-1] == number[4]["fraction_inside"]


@pytest.mark.slow
def test_square_at_t2():
    """t = 2 (the brief's time), n_per_side 32: the density-independent schemes keep both squares."""
    es_ssph = square("scheme=ssph", "scene.lattice=equal_spacing")[4]
    es_disph = square("scheme=disph", "scene.lattice=equal_spacing")[4]
    assert es_disph["fraction_inside"] == 1.0 > 0.95 > es_ssph["fraction_inside"]  # measured 1.000, 0.914
    es_vsph = square(*VSPH, "scene.lattice=equal_spacing")
    assert es_vsph[2] == "completed" and es_vsph[4]["fraction_inside"] >= 0.95  # measured 1.000
    assert es_vsph[4]["max_mach"] > 0.01  # measured 0.050
    em_vsph = square(*VSPH, "scene.lattice=equal_mass")
    assert em_vsph[2].startswith("failed: V <= 0") and em_vsph[3]["failed_time"] < 1.0  # t = 0.66
    em_ssph = square("scheme=ssph", "scene.lattice=equal_mass")[4]
    assert em_ssph["fraction_inside"] == pytest.approx(0.938, abs=0.02)
    for alpha, measured in ((0.5, (1.000, 0.126)), (0.1, (1.000, 0.167))):
        em_zsph = square("scheme=zsph", f"scheme.alpha={alpha}", "scene.lattice=equal_mass")[4]
        assert em_zsph["fraction_inside"] >= 0.98 > em_ssph["fraction_inside"]
        assert em_zsph["pressure_blip"] < measured[1] + 0.05
    wide = square("scheme=disph", "scene.lattice=equal_mass", "kernel=wendland_c4", "kernel.eta=2.0")[
        4
    ]  # median 45 neighbours (M4 eta 1.2: ~18)
    assert wide["fraction_inside"] >= 0.96  # measured 0.984 (h from V: 0.617)


@pytest.mark.slow
@pytest.mark.parametrize("n_per_side, low, blip", [(64, 0.98, 0.15), (128, 0.98, 0.2)])
def test_equal_mass_square_converges(n_per_side, low, blip):
    """Issue 19: n_per_side 64 (7,168 particles, ~3 min) and 128 (28,672, ~20 min), t = 2:
    disph keeps at least 0.98 of the square, pressure blip <= 0.2 (SWIFT pressure-energy at 64:
    0.977, 0.23), at 32 (0.992, the fast test) and 128 alike.  Measured 0.988 / 0.095 (64),
    0.990 / 0.122 (128)."""
    status, info, errors = square("scheme=disph", "scene.lattice=equal_mass", f"scene.n_per_side={n_per_side}")[2:]
    assert status == "completed"
    assert errors["fraction_inside"] >= low and errors["pressure_blip"] <= blip


# vsph's best equal-mass square (issue 19, 2026-12-18): volumes bounded below, adaptive h from the
# number density, u from each body's pressure on vsph's own volumes.  n 32: 0.984 / 0.342; n 64:
# 0.957 / 0.494, so it does not converge; with its defaults vsph fails (V <= 0 at t = 0.66).
# Without the consistent start 0.941 / 0.394; with the standard force form 0.922 / 0.632.
VSPH_SQUARE_NOMINAL = (
    "scheme=vsph",
    "kernel=wendland_c2",
    "solver=bounded",
    "scheme.adaptive_h=true",
    "kernel.h_from=number_density",
    "scene.lattice=equal_mass",
)


@pytest.mark.slow
def test_vsph_keeps_the_equal_mass_square_at_32_with_its_recipe():
    best = square(*VSPH_SQUARE_NOMINAL, "scene.start=consistent")
    nominal = square(*VSPH_SQUARE_NOMINAL)
    assert best[2] == nominal[2] == "completed"
    assert best[4]["fraction_inside"] >= 0.98 and best[4]["pressure_blip"] == pytest.approx(0.342, abs=0.03)
    assert nominal[4]["fraction_inside"] < 0.95  # measured 0.941


@pytest.mark.slow
def test_swifts_square_setup():
    """SWIFT's SquareTest_2D as its run.sh runs it: 128^2 particles on one lattice, t = 4 (~90 s).
    REFERENCES.md: SWIFT pressure-energy keeps 99.2% inside; disph here keeps all of them
    (measured 1.000, max Mach 2.5e-13, pressure blip 2.4e-4: the lattice sum's error)."""
    status, info, errors = square("scheme=disph", "scene.n_per_side=64", "run.t_end=4")[2:]
    assert status == "completed"
    assert errors["fraction_inside"] >= 0.999  # SWIFT 0.992
    assert errors["max_mach"] < 1e-10 and errors["pressure_blip"] < 1e-3
