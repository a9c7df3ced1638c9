"""Shock capturing as options (issue 16 item 3): the time-dependent viscosity and artificial
conduction reach the engine from the config, conserve energy, and are refused when inconsistent.
The coefficients' own ODEs are tested in test_viscosity_switch.py."""

import numpy as np
import pytest

from sphflow.config import compose
from sphflow.errors import ConfigError
from sphflow.run import build

from .conftest import run_one_thread

SOD = ("scheme=disph", "scene.n_left=100")
OPTIONS = {
    "constant": (),
    "cullen_dehnen": ("viscosity.time_dependent=cullen_dehnen",),
    "morris_monaghan": ("viscosity.time_dependent=morris_monaghan",),
    "conduction": ("conduction.alpha=1.0",),
}


def _energy_drift(buffer):
    e = np.asarray(buffer.energy)
    return abs(e[-1] - e[0]) / abs(e[0])


@pytest.mark.parametrize("option", sorted(OPTIONS))
def test_each_option_runs_sod_conserving_energy_at_the_integrator_error(option):
    """Conduction's pair terms are antisymmetric and the switch only scales the viscosity, so the
    energy error stays the leapfrog's: measured 1.4e-5 to 1.5e-5 for every option at n_left 100
    (5e-6 to 8e-6 at n_left 200): the integrator's error, not round-off, so any machine gives it."""
    setup, buf, status, info, errors = run_one_thread("sod", *SOD, *OPTIONS[option])
    assert status == "completed"
    assert _energy_drift(buf) < 3e-5
    # measured at n_left 200: l1_density 0.0095 (constant) to 0.0107 (cullen_dehnen)
    assert errors["l1_density"] < 0.03


def test_options_reach_the_engine():
    """The same run differs when an option is on (a wiring test that can fail: an option the engine
    never sees would reproduce the constant run bit for bit)."""
    base = run_one_thread("sod", *SOD)[1].fields["density"][-1]
    for option in ("cullen_dehnen", "conduction"):
        other = run_one_thread("sod", *SOD, *OPTIONS[option])[1].fields["density"][-1]
        assert np.max(np.abs(np.asarray(other) - np.asarray(base))) > 1e-3, option


def test_conduction_smooths_the_wall_heating_pressure():
    """Price (2008): conduction removes the pressure blip at the contact; Sod's pressure L1
    drops (measured at n_left 100: 0.02183 -> 0.02100, 4%, far above round-off; at n_left 200
    0.0113 -> 0.0108 disph, 0.0103 -> 0.0095 ssph)."""
    plain = run_one_thread("sod", *SOD)[4]["l1_pressure"]
    conducted = run_one_thread("sod", *SOD, *OPTIONS["conduction"])[4]["l1_pressure"]
    assert conducted < plain


def test_alpha_min_above_alpha_is_refused():
    cfg = compose(
        ["+experiment=sod", "viscosity.time_dependent=cullen_dehnen", "viscosity.alpha=0.5", "viscosity.alpha_min=0.6"]
    )
    with pytest.raises(ConfigError, match="viscosity.alpha_min=0.6 exceeds viscosity.alpha=0.5"):
        build(cfg)
