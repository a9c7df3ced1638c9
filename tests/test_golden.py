"""Refactors keep every number: the golden set (tests/golden/cases.py) against golden.npz.

On the machine the file was written on (the same CPU model and flags, numba, llvmlite and numpy:
tests/golden/fingerprint.py) every field must be the same bit for bit, whether the process
compiled its kernels or loaded them from numba's cache (measured 2026-12-18: all 32 cases
equal between a cold-cache process and a loading one, once each per-particle function had one
compiled signature, docs/engine.md).  A change that reorders a sum then shows here, and
golden.npz is rewritten in the commit that makes it, saying why (`python -m
tests.golden.make_golden`).
On another machine, another CPU's vector width or another LLVM reorders fastmath sums, and a
few tens of steps grow that to ~1e-13 of a field's scale (~1e-10 where a vsph solve stops at
another iterate); the bound there is 1e-8 of the field's physical scale, far below any change
of a formula (>= 1e-6).  Velocities are scaled by max(|v|, the sound speed sqrt(p / rho)): a
body at rest has only round-off velocities.
"""

import json
import os

import numpy as np
import pytest

from tests.golden.cases import CASES, FIELDS, run_golden
from tests.golden.fingerprint import fingerprint

GOLDEN = np.load(os.path.join(os.path.dirname(__file__), "golden", "golden.npz"))
SAME_MACHINE = json.loads(str(GOLDEN["fingerprint"])) == fingerprint()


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
        if SAME_MACHINE:
            np.testing.assert_array_equal(got[field], want, err_msg=f"{name}: {field}, bit for bit")
        else:
            np.testing.assert_allclose(
                got[field], want, rtol=0, atol=1e-8 * _scale(name, field), err_msg=f"{name}: {field}"
            )
