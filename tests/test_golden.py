"""Refactors keep every number: the golden set (tests/golden/cases.py) against golden.npz.

The comparison is to 1e-8 of a field's physical scale, on every machine.  Here, the specialised
pair loops come from numba's disk cache (issue 18), and a loop loaded from it differs at
round-off from the same loop compiled in the process (measured 2026-12-18, after the cache fixes
of docs/engine.md: 28 of 32 cases; two compiles agree bit for bit, and two loads do, in any order
of the cases; which one a test sees depends on whether another process compiled the variant
first).  The surface block cases, whose pressure solve amplifies round-off, show the most:
p by 2.2e-11 of its scale.
On another machine, another CPU's vector width or another LLVM reorders fastmath sums, and a few tens
of steps grow that to ~1e-13 of a field's scale (~1e-10 where a vsph solve stops at another
iterate); the bound there is 1e-8 of the field's physical scale, far below any change of a
formula (>= 1e-6).  Velocities are scaled by max(|v|, the sound speed sqrt(p / rho)): a body at
rest has only round-off velocities.
"""

import os

import numpy as np
import pytest

from tests.golden.cases import CASES, FIELDS, run_golden

GOLDEN = np.load(os.path.join(os.path.dirname(__file__), "golden", "golden.npz"))


def _scale(name, field):
    want = GOLDEN[f"{name}/{field}"]
    scale = float(np.abs(want).max())
    if field == "v":
        rho, p = GOLDEN[f"{name}/rho"], GOLDEN[f"{name}/p"]
        scale = max(scale, float(np.sqrt(np.abs(p).max() / rho.min())))
    return max(scale, 1e-300)


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_case_unchanged(name):
    got = run_golden(name)
    assert str(got["status"]) == str(GOLDEN[f"{name}/status"])
    assert int(got["n_steps"]) == int(GOLDEN[f"{name}/n_steps"])
    for field in FIELDS + ("t_final",):
        want = GOLDEN[f"{name}/{field}"]
        np.testing.assert_allclose(
            got[field], want, rtol=0, atol=1e-8 * _scale(name, field), err_msg=f"{name}: {field}"
        )
