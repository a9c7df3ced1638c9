"""Snapshots reach disk as taken; a killed run keeps them; run.restart continues a run."""

import glob
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest
import xarray as xr

from sphflow.config import compose
from sphflow.io.snapshots import read_snapshots
from sphflow.registry import SCHEMES
from sphflow.run import run_experiment

from .conftest import NEEDS_1D, start_long_sod

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cut_after(full_dir, cut_dir, kept):
    """A run "killed" after its `kept`-th snapshot: those snapshots, and a half-written next one."""
    os.makedirs(cut_dir / "snapshots")
    for path in sorted(glob.glob(str(full_dir / "snapshots" / "*.nc")))[:kept]:
        shutil.copy(path, cut_dir / "snapshots")
    (cut_dir / "snapshots" / f"snapshot_{kept:05d}.nc.tmp").write_bytes(b"half a file")


@pytest.mark.parametrize("scheme", SCHEMES.names())
def test_restart_reaches_the_uninterrupted_final_state(tmp_path, scheme):
    extra = list(NEEDS_1D.get(scheme, ()))
    overrides = [
        "+experiment=sod",
        "scene.n_left=200",
        f"scheme={scheme}",
        "run.n_snapshots=8",
        "output.plot=false",
    ] + extra
    full = run_experiment(compose(overrides + ["output.keep_snapshots=true"]), str(tmp_path / "full"))
    cut = tmp_path / "cut"
    _cut_after(tmp_path / "full", cut, 4)  # "killed" after its 4th snapshot, writing the 5th
    resumed = run_experiment(compose(overrides + ["run.restart=true"]), str(cut))
    with xr.open_dataset(full["dataset"]) as a, xr.open_dataset(resumed["dataset"]) as b:
        assert a.sizes == b.sizes and b.attrs["status"] == "completed"
        assert b.attrs["n_steps"] == a.attrs["n_steps"]
        np.testing.assert_allclose(b.time, a.time, rtol=0, atol=1e-15)
        for name in ("position", "velocity", "density", "internal_energy"):
            # round-off: after a restart the particles are summed in another order
            assert np.abs(b[name] - a[name]).max() <= 1e-10 * np.abs(a[name]).max(), name
        assert b.attrs["l1_density"] == pytest.approx(a.attrs["l1_density"], rel=1e-8)


def test_restart_keeps_the_surface_calibration(tmp_path):
    """surface.calibrate's factors belong to the particles of the start (particles.extra): a
    restart reads them back instead of calibrating the resumed state, so it reaches the
    uninterrupted run's state.  (Dropped at the restart, they are recalibrated on the moved
    block, which has no row deeper than the ramp left: that run stops with "surface.calibrate
    needs rows with chi = 0" at its first step; p0 > 0 makes the block move before the cut.)"""
    overrides = [
        "+experiment=surface_block",
        "scene.n_per_side=16",
        "scene.p0=1e5",
        "scene.crossings=1",
        "surface=offset",
        "surface.mode=coupled",
        "surface.calibrate=true",
        "surface.delta_min=0",
        "run.n_snapshots=8",
        "output.plot=false",
    ]
    full = run_experiment(compose(overrides + ["output.keep_snapshots=true"]), str(tmp_path / "full"))
    _cut_after(tmp_path / "full", tmp_path / "cut", 4)
    resumed = run_experiment(compose(overrides + ["run.restart=true"]), str(tmp_path / "cut"))
    with xr.open_dataset(full["dataset"]) as a, xr.open_dataset(resumed["dataset"]) as b:
        assert b.attrs["status"] == "completed" and b.attrs["n_steps"] == a.attrs["n_steps"]
        assert float(np.abs(a.velocity).max()) > 0.04  # measured 0.087 m/s: it moves
        for name in ("position", "velocity", "volume"):
            assert np.abs(b[name] - a[name]).max() <= 1e-6 * np.abs(a[name]).max(), name


def test_sigkill_leaves_readable_snapshots_and_restart_completes(tmp_path):
    proc = start_long_sod(tmp_path, snapshots=3)
    args = list(proc.args)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    files = read_snapshots(str(tmp_path / "snapshots"))
    assert len(files) >= 3 and not (tmp_path / "run.nc").exists()
    assert all(np.isfinite(f.density.values).all() for f in files)
    done = subprocess.run(args + ["run.restart=true"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    with xr.open_dataset(tmp_path / "run.nc") as ds:
        assert ds.attrs["status"] == "completed" and ds.sizes["time"] == 41


def test_zarr_output_holds_the_same_dataset(tmp_path):
    overrides = ["+experiment=sod", "scene.n_left=100", "output.plot=false"]
    nc = run_experiment(compose(overrides), str(tmp_path / "nc"))
    zr = run_experiment(compose(overrides + ["output.format=zarr"]), str(tmp_path / "zarr"))
    assert zr["dataset"].endswith("run.zarr")
    with xr.open_dataset(nc["dataset"]) as a:
        b = xr.open_zarr(zr["dataset"])
        assert set(a.data_vars) == set(b.data_vars)
        np.testing.assert_array_equal(a.density.values, b.density.values)
        assert b.attrs["status"] == "completed" and b.attrs["l1_density"] == a.attrs["l1_density"]
