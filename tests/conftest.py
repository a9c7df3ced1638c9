"""Shared helpers: compose a config as the CLI would and run it in-process (cached)."""

# The xdist workers of `make test` and the processes they start (CLI runs, joblib jobs, dask
# workers) share the package's numba cache, the one `make run` fills: sphflow.engine.jit.CacheLock
# makes them take turns with it, so a kernel is compiled once for all of them (numba #4807: two
# writers of one index without the lock could map one signature to another's code).
import functools
import glob
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from sphflow.config import compose
from sphflow.run import build, simulate

# what a scheme needs on a moving 1D problem beyond its defaults (vsph: constant h runs away on
# Sod, sphflow/schemes/vsph.py); a scheme without an entry runs as configured
NEEDS_1D = {"vsph": ("scheme.adaptive_h=true",)}


@functools.lru_cache(maxsize=None)
def run_case(overrides):
    """Run `python -m sphflow <overrides>` in-process; returns (setup, buffer, status, info, errors),
    the last four from simulate's RunResult."""
    setup = build(compose(list(overrides)))
    result = simulate(setup, progress=False)
    return setup, result.buffer, result.status, result.info, result.errors


def run_one_thread(experiment, *overrides):
    """run_case of `+experiment=<experiment>` on one numba thread (on this shared 2-core box two
    threads were up to 13x slower), restoring the thread count afterwards."""
    import numba

    try:
        return run_case((f"+experiment={experiment}", "run.threads=1") + tuple(overrides))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


@pytest.fixture
def sod():
    def _run(*overrides):
        return run_case(("+experiment=sod",) + tuple(overrides))

    return _run


def relative_change(series):
    series = np.asarray(series)
    return abs(series[-1] - series[0]) / abs(series[0])


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def start_long_sod(out_dir, *overrides, snapshots=1):
    """`python -m sphflow` on a long Sod run (n_left 1600, 40 snapshots, one thread, no picture)
    writing into out_dir, returned once it has written `snapshots` snapshots and still runs;
    proc.args is the command, to run again (a restart)."""
    command = [
        sys.executable,
        "-m",
        "sphflow",
        "+experiment=sod",
        "output.plot=false",
        "run.threads=1",
        "run.progress=false",
        "scene.n_left=1600",
        "run.n_snapshots=40",
        f"hydra.run.dir={out_dir}",
        *overrides,
    ]
    proc = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(glob.glob(os.path.join(str(out_dir), "snapshots", "*.nc"))) < snapshots:
        time.sleep(0.02)
    assert proc.poll() is None, proc.communicate()
    return proc
