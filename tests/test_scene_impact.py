"""Impact of two Tillotson granite blocks (2D, SI): conservation, no interpenetration, refusals.

Measured (2026-12, ssph, M4 eta 1.2, 40 particles per metre: 1600 + 400, t_end 6e-4 s = three
sound crossings of the small block, 512 steps, ~3 s):
  momentum drift |P - P0| / sum m|v0|   <= 8.7e-15 (round-off over 2000 particles)
  energy drift |E - E0| / E0            9.5e-5 at t_end (max 1.07e-4)
  peak pressure                          12.0 GPa (impedance match: rho0 (c0 + s up) up ~ 10 GPa)
  least distance between the bodies     3 dx at t = 0, 0.66-0.75 dx while the shock crosses, 0.19 dx
                                         at 2.1e-4 s (a pair in the ejecta spray at the contact's
                                         edge, where p = 0), 0.6 dx at t_end (20 snapshots; with
                                         10 snapshots the step sequence differs and it ends at 0.05)
  particles with most neighbours in the other body: 0 at t = 0, 0.7% at 2.4e-4 s, 2.1% at t_end
                                         (42 particles, in the jets along the contact edges)
With tension kept (eos.p_min=null) ssph stops at step 1 (u <= 0, see the scene's docstring).
"""
import numpy as np
import pytest

from sphflow.config import compose
from sphflow.registry import ConfigError
from sphflow.run import build

from .conftest import run_one_thread

MIXED_MAX = 0.03    # measured 0.021


def impact(*overrides):
    return run_one_thread("impact", *overrides)


def test_ssph_runs_and_conserves():
    setup, buffer, status, info, errors = impact()
    assert status == "completed"
    drift = np.array(buffer.measures["momentum_drift"])
    assert drift.max() < 2.5e-14                                # round-off: measured 8.7e-15
    momentum = np.array(buffer.momentum)
    scale = setup.scene.momentum_scale
    assert np.abs(momentum - momentum[0]).max() < 3e-14 * scale   # measured 1.0e-14
    assert errors["energy_drift"] < 2.5e-4                      # measured 9.5e-5
    assert max(buffer.measures["energy_drift"]) < 2.5e-4        # measured max 1.1e-4
    assert 8e9 < errors["max_pressure_max"] < 16e9              # measured 12.0 GPa


def test_bodies_do_not_interpenetrate():
    buffer = impact()[1]
    t = np.array(buffer.times)
    sep = np.array(buffer.measures["min_separation"])
    assert sep[0] == pytest.approx(3.0)                         # gap_dx = 2: rows 3 dx apart
    assert sep[(t > 0) & (t <= 1.5e-4)].min() > 0.5             # measured 0.66 while the shock crosses
    assert sep.min() > 0.1                                      # measured 0.19 (ejecta spray)
    mixed = np.array(buffer.measures["interpenetrated"])
    assert mixed[0] == 0.0 and mixed.max() < MIXED_MAX


def test_initial_state_is_at_rest_in_the_centre_of_mass_frame():
    setup = build(compose(["+experiment=impact"]))
    ics = setup.scene.initial_conditions()
    p = (ics.m[:, None] * ics.v).sum(axis=0)
    assert np.abs(p).max() < 1e-12 * setup.scene.momentum_scale
    rel = ics.v[setup.scene.body == 0, 0].max() - ics.v[setup.scene.body == 1, 0].min()
    assert rel == pytest.approx(2000.0)
    rho = ics.m / ics.spacing ** 2
    assert rho[0] / setup.scene.rho0 - 1 == pytest.approx(-5.36e-6, rel=1e-3)   # zero-pressure state
    assert np.all(setup.eos.pressure(rho, ics.u) == 0.0)
    assert np.all(setup.eos.pressure(rho * (1 + 1e-12), ics.u) > 0.0)
    assert np.all(ics.u == 20.0)


def test_tension_kept_stops_ssph_at_the_first_step():
    status = impact("eos.p_min=null")[2]
    assert status.startswith("failed: internal energy <= 0 at step 1")


def test_zsph_is_refused():
    """y = p^alpha needs p > 0: refused at p = 0, and stopped at step 0 with p_init > 0 (the
    surface particles' kernel sums fall below the zero-pressure density, p clamps at 0)."""
    with pytest.raises(ConfigError, match=r"scheme zsph uses y = p\^alpha, which needs p > 0"):
        build(compose(["+experiment=impact", "scheme=zsph"]))
    status = impact("scheme=zsph", "scene.p_init=1e5", "scheme.correction=relaxed")[2]
    assert status == "failed: p <= 0 under y = p^alpha at step 0, t = 0"
    status = impact("scheme=zsph", "scene.p_init=1e5")[2]     # Newton (line search) reaches the check too
    assert status == "failed: p <= 0 under y = p^alpha at step 0, t = 0"


def test_disph_is_refused():
    with pytest.raises(ConfigError, match="ideal gas"):
        build(compose(["+experiment=impact", "scheme=disph"]))
