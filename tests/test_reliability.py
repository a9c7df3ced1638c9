"""Nothing lost, nothing mixed, nothing silent (issue 15): each case runs the command and
asserts what the user gets.  The collection side (sphflow.collect, sweeps) is tested in
tests/test_sweeps.py."""

import math
import os
import re
import subprocess
import sys

import pytest
import xarray as xr

from sphflow.config import compose

from .conftest import start_long_sod

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
QUIET = ("output.plot=false", "run.threads=1", "run.progress=false")
AT = re.compile(r"at step (\d+), t = (\S+)$")


def sphflow(*args, timeout=300, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "sphflow", *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout, **kwargs
    )


def run(tmp_path, *args, **kwargs):
    """`python -m sphflow` into tmp_path: Sod unless the arguments name an experiment."""
    experiment = () if any(a.startswith("+experiment=") for a in args) else ("+experiment=sod",)
    return sphflow(*experiment, *QUIET, f"hydra.run.dir={tmp_path}", *args, **kwargs)


def attrs(path):
    with xr.open_dataset(path) as ds:
        return dict(ds.attrs), dict(ds.sizes), ds.time.values.copy()


# a failure after a step (the state check) and one inside a step (vsph's V <= 0 in the volume
# solve): measured at step 2 and step 19
FAILING = {
    "after a step": ("scheme=ssph", "scene.n_left=200", "run.cfl=5"),
    "inside a step": ("+experiment=sedov", "scheme=vsph", "scene.n_per_side=16"),
}


@pytest.mark.parametrize("case", sorted(FAILING))
def test_failed_step_and_time_agree_with_the_status_and_the_steps(tmp_path, case):
    """Issue 15 item 9: failed_step and failed_time are the step and time the status names;
    n_steps is the length of the step dimension."""
    run(tmp_path, *FAILING[case])
    a, sizes, _ = attrs(tmp_path / "run.nc")
    assert a["status"].startswith("failed: ")
    step, t = AT.search(a["status"]).groups()
    assert a["failed_step"] == int(step) and f"{a['failed_time']:.6g}" == t
    assert a["n_steps"] == sizes["step"]
    assert a["t_final"] <= a["failed_time"]


def test_a_failed_run_reports_no_l1_and_keeps_its_last_measures_apart(tmp_path):
    """Issue 15 item 5: the run that fails at step 2 has a better L1 at its last snapshot
    (3.4e-3, t = 0) than a completed run; it is stored as l1_*_at_failure with its time, and
    l1_* are NaN, so that a collected store cannot mix it with completed runs."""
    run(tmp_path, *FAILING["after a step"])
    a, _, times = attrs(tmp_path / "run.nc")
    for key in ("l1_density", "l1_pressure", "l1_velocity", "energy_error"):
        assert math.isnan(a[key]), key
        assert math.isfinite(a[f"{key}_at_failure"]), key
    assert a["l1_density_at_failure"] == pytest.approx(3.39e-3, rel=0.01)  # measured 3.392e-3
    assert a["t_at_failure"] == times[-1] == 0.0


def test_a_failed_run_exits_with_its_own_status(tmp_path):
    """Issue 15 item 8: completed 0, refused 2, failed 3 (README, "Reliability")."""
    failed = run(tmp_path / "failed", *FAILING["after a step"])
    assert failed.returncode == 3, failed.stderr
    assert "status:  failed: internal energy <= 0 at step 2" in failed.stdout
    assert (tmp_path / "failed" / "run.nc").exists()
    assert run(tmp_path / "refused", "scene.n_left=-5").returncode == 2
    assert run(tmp_path / "completed", "scene.n_left=100", "run.t_end=0.01").returncode == 0


# -- item 10: every numeric field of every config dataclass, checked in one place ------------------


def _sections():
    """(path prefix, overrides that select it, config class) of every config dataclass."""
    from sphflow.config import ConductionConfig, OutputConfig, RunConfig, ViscosityConfig
    from sphflow.registry import EOS, KERNELS, SCENES, SCHEMES, SOLVERS, SURFACES

    out = [
        ("viscosity", (), ViscosityConfig),
        ("conduction", (), ConductionConfig),
        ("run", (), RunConfig),
        ("output", (), OutputConfig),
    ]
    for registry in (SCHEMES, KERNELS, EOS, SCENES, SOLVERS, SURFACES):
        extra = ("scheme=vsph",) if registry in (SOLVERS, SURFACES) else ()
        for name, plugin in registry.items():
            out.append((registry.group, extra + (f"{registry.group}={name}",), plugin.config_class))
    return out


def _bad_values():
    """(id, overrides, dotted key, bad value) for every numeric field: NaN for a float, and the
    value just outside its range; for a list, NaN in each entry and a reversed interval."""
    import typing

    from sphflow.options import declared

    cases = []
    for prefix, overrides, cls in _sections():
        hints = typing.get_type_hints(cls)
        for name, meta in declared(cls):
            key = f"{prefix}.{name}"
            floats = float in (hints[name],) + typing.get_args(hints[name])
            if "range" in meta:
                if floats:
                    cases.append((f"{key}=nan ({overrides[-1:]})", overrides, key, math.nan))
                outside = meta["range"].outside()
                if outside is not None:
                    cases.append((f"{key}={outside} ({overrides[-1:]})", overrides, key, outside))
            else:
                default = [0.5, 1.0] if meta["increasing"] else [1.0, 0.0, 1.0]
                for k in range(len(meta["items"])):
                    value = list(default)
                    value[k] = math.nan
                    cases.append((f"{key}[{k}]=nan ({overrides[-1:]})", overrides, f"{key}[{k}]", value))
                if meta["increasing"]:
                    cases.append((f"{key} reversed ({overrides[-1:]})", overrides, key, default[::-1]))
    return cases


BAD_VALUES = _bad_values()


def test_every_numeric_config_field_declares_its_range():
    """A numeric field without a range is refused by sphflow.options.declared (TypeError)."""
    from sphflow.options import declared

    assert sum(len(declared(cls)) for _, _, cls in _sections()) >= 130  # 132 today
    assert len(BAD_VALUES) > 200


@pytest.mark.parametrize("overrides, key, value", [c[1:] for c in BAD_VALUES], ids=[c[0] for c in BAD_VALUES])
def test_every_bad_numeric_value_is_refused_before_any_work(tmp_path, overrides, key, value):
    """Issue 15 item 10: non-finite or out-of-range, every field of every config dataclass,
    refused by run_experiment with the field's dotted name, and nothing written."""
    from omegaconf import OmegaConf

    from sphflow.errors import ConfigError
    from sphflow.run import run_experiment

    cfg = _composed(overrides)
    path = key.split("[")[0]
    OmegaConf.update(cfg, path, value, merge=False)
    shown = key if "[" in key or not isinstance(value, list) else path
    with pytest.raises(ConfigError, match=re.escape(shown) + r"(\[\d\])? must "):
        run_experiment(cfg, str(tmp_path / "run"))
    assert not (tmp_path / "run").exists()


_COMPOSED = {}


def _composed(overrides):
    import copy

    from sphflow.config import compose

    if overrides not in _COMPOSED:
        _COMPOSED[overrides] = compose(list(overrides))
    return copy.deepcopy(_COMPOSED[overrides])


# the cases on the command line: one line on stderr, exit 2, no traceback
LISTED = {
    "kernel.h_tol=nan": "kernel.h_tol must be a finite number in (0, 1), got nan",
    "run.t_end=inf": "run.t_end must be a finite number > 0, got inf",
    "scene.t_end=inf": "scene.t_end must be a finite number > 0, got inf",
    "eos.gamma=inf": "eos.gamma must be a finite number > 1, got inf",
    "viscosity.alpha=-0.5": "viscosity.alpha must be a finite number >= 0, got -0.5",
    "viscosity.beta=nan": "viscosity.beta must be a finite number >= 0, got nan",
    "run.max_steps=0": "run.max_steps must be an integer >= 1, got 0",
    "run.n_snapshots=0": "run.n_snapshots must be an integer >= 1, got 0",
    "run.dt_min=nan": "run.dt_min must be a finite number >= 0, got nan",
    "run.wall_time_limit_s=-1": "run.wall_time_limit_s must be a finite number > 0, got -1",
    "run.threads=-2": "run.threads must be an integer >= 0, got -2",
    "scene.l1_region=[1.5,0.5]": "scene.l1_region must be increasing ([lo, hi] with lo < hi), got [1.5, 0.5]",
    "scene.left=[nan,0,1]": "scene.left[0] must be a finite number > 0, got nan",
    "scene.left=[1,0,-1] scheme=ssph": "the initial state has u <= 0",
}


# the command line's path (one stderr line, exit 2) is the same for every ConfigError raised at
# build: three cases run as processes, every case in-process (each process costs ~4 CPU-s)
ON_THE_COMMAND_LINE = ("kernel.h_tol=nan", "scene.l1_region=[1.5,0.5]", "scene.left=[1,0,-1] scheme=ssph")


@pytest.mark.parametrize("override", sorted(LISTED))
def test_the_listed_bad_values_are_refused_at_build(tmp_path, override):
    from sphflow.errors import ConfigError
    from sphflow.run import run_experiment

    cfg = compose(["+experiment=sod", *override.split()])
    with pytest.raises(ConfigError, match=re.escape(LISTED[override])):
        run_experiment(cfg, str(tmp_path / "run"))
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("override", ON_THE_COMMAND_LINE)
def test_the_listed_bad_values_are_one_line_and_exit_2(tmp_path, override):
    result = run(tmp_path, *override.split())
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sphflow: error: ") and LISTED[override] in lines[0], lines
    assert not (tmp_path / "snapshots").exists() and not (tmp_path / "run.nc").exists()


# -- items 11, 12: size and output path found at build; a full disk says so ------------------------


def test_a_run_too_large_for_memory_is_refused_with_its_estimate(tmp_path):
    """Issue 15 item 11: 1e9 particles is refused in seconds with the estimate (README)."""
    result = run(tmp_path, "scene.n_left=1000000000", timeout=120)
    assert result.returncode == 2, result.stderr
    line = result.stderr.strip()
    assert "\n" not in line and line.startswith("sphflow: error: scene sod asks for 1.12e+09 particles")
    assert re.search(r"need about [\d.]+ GiB \(README, Reliability: \d+ B per particle for disph in 1D", line)


@pytest.mark.parametrize(
    "name, message",
    [
        ("", "output.filename must be a file name in the run folder"),
        ("missing/run.nc", "output.filename must be a file name in the run folder"),
        ("run.zarr", "output.filename 'run.zarr' must end in .nc with output.format=netcdf"),
    ],
)
def test_a_bad_output_filename_is_refused_at_build(tmp_path, name, message):
    """Issue 15 item 12: found before the run, not after it."""
    result = run(tmp_path, f"output.filename='{name}'")
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert not (tmp_path / "snapshots").exists()


def test_a_full_disk_says_so_and_keeps_the_snapshots(tmp_path):
    """Issue 15 item 12: a file size limit between a snapshot (~80 kB at n_left 400) and run.nc
    (~360 kB) makes run.nc's write fail with EFBIG, as a full disk would."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))

    result = run(tmp_path, "scene.n_left=400", preexec_fn=limit)
    assert result.returncode == 4, result.stderr
    line = result.stderr.strip()
    assert "\n" not in line and line.startswith("sphflow: error: disk full / file too large: could not write")
    assert "the 11 snapshots in" in line and "continue with run.restart=true" in line
    assert len(list((tmp_path / "snapshots").glob("snapshot_*.nc"))) == 11
    assert not (tmp_path / "run.nc").exists() and not list(tmp_path.glob("run.nc*"))
    again = run(tmp_path, "scene.n_left=400", "run.restart=true")
    assert again.returncode == 0, again.stderr
    assert attrs(tmp_path / "run.nc")[0]["status"] == "completed"


# -- item 13: options that do nothing are warned, hints name what works -----------------------------

WARNED = {
    "scheme=disph surface=harmonic": "surface=harmonic does nothing with scheme=disph (only scheme=vsph uses",
    "scheme=zsph scheme.theta=0.5": "scheme.theta does nothing with scheme.correction=newton",
    "+experiment=square scheme=vsph": "kernel=m4 is positive definite in 1D only: in 2D vsph's kernel matrix",
    "run.snapshot_dt=0.01 run.n_snapshots=3": "run.n_snapshots does nothing with run.snapshot_dt set",
    "viscosity.decay=0.2": "viscosity.decay does nothing with viscosity.time_dependent=none",
}


def _in_process(tmp_path, *overrides):
    """run_experiment in this process, as `python -m sphflow` with QUIET would (each process
    costs ~10 CPU-s here: interpreter, Hydra, the numba cache); returns its result dict."""
    import numba

    from sphflow.run import run_experiment

    experiment = () if any(a.startswith("+experiment=") for a in overrides) else ("+experiment=sod",)
    try:
        return run_experiment(compose([*experiment, *QUIET, *overrides]), str(tmp_path))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


# the command line's warning line is one path for every note: one case runs as a process
WARNED_ON_THE_COMMAND_LINE = "scheme=disph surface=harmonic"


@pytest.mark.parametrize("overrides", sorted(WARNED))
def test_an_option_that_does_nothing_is_warned_and_recorded(tmp_path, overrides):
    """Issue 15 item 13: one warning line before the run, kept in run.nc's `warnings`; a group
    the scheme does not use is recorded as null."""
    import json

    from sphflow.errors import ConfigWarning

    size = ("scene.n_per_side=16",) if "square" in overrides else ("scene.n_left=100",)
    args = (*overrides.split(), *size, "run.t_end=0.01")
    if overrides == WARNED_ON_THE_COMMAND_LINE:
        result = run(tmp_path, *args)
        assert result.returncode == 0, result.stderr
        assert f"sphflow: warning: {WARNED[overrides]}" in result.stderr
    else:
        with pytest.warns(ConfigWarning, match=re.escape(WARNED[overrides])):
            _in_process(tmp_path, *args)
    a = attrs(tmp_path / "run.nc")[0]
    assert WARNED[overrides] in a["warnings"]
    if "surface=" in overrides:
        assert json.loads(a["config_json"])["surface"] is None


@pytest.mark.parametrize(
    "experiment, scheme, hint",
    [
        ("impact", "disph", "scheme=ssph takes this EOS and initial state (+experiment=impact runs it)"),
        ("impact", "zsph", "scheme=ssph takes this EOS and initial state (+experiment=impact runs it)"),
        ("surface_block", "disph", "scheme=vsph takes this EOS and initial state (+experiment=surface_block runs it)"),
        ("stiffened_tube", "disph", "scheme=zsph takes this EOS and initial state"),
    ],
)
def test_a_refusal_names_a_scheme_that_takes_the_state_and_it_runs(tmp_path, experiment, scheme, hint):
    """Issue 15 item 13: impact with disph suggested zsph, which impact then refused; the hint
    now names a scheme that is accepted, and a short run of it completes."""
    from sphflow.errors import ConfigError

    with pytest.raises(ConfigError, match=re.escape(hint)):
        _in_process(tmp_path / "refused", f"+experiment={experiment}", f"scheme={scheme}")
    assert not (tmp_path / "refused").exists()
    named = hint.split()[0]
    small = {
        "impact": ("scene.n_per_metre=8", "run.t_end=8e-5"),
        "surface_block": ("scene.n_per_side=10", "scene.crossings=0.2"),
        "stiffened_tube": ("scene.n_left=60", "run.t_end=1e-5"),
    }[experiment]
    ran = _in_process(tmp_path / "named", f"+experiment={experiment}", named, *small)
    assert ran["attrs"]["status"] == "completed"


# -- item 4: unique temporary names, one writer per run folder -------------------------------------


def test_a_second_writer_of_a_run_folder_is_refused(tmp_path):
    """Issue 15 item 4: two runs in one folder both said "completed" and the last writer won;
    the second is refused at once, with the first's pid, and writes nothing."""
    import signal

    first = start_long_sod(tmp_path)
    try:
        second = run(tmp_path, "scene.n_left=100")
        assert second.returncode == 2, second.stderr
        assert f"is being written by another sphflow process (pid {first.pid})" in second.stderr
        assert first.poll() is None
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    assert not (tmp_path / "run.nc").exists()


def test_leftover_temporary_files_do_not_block_a_run(tmp_path):
    """Issue 15 item 4: the temporary names are unique to each writer; a killed writer's
    leftovers under the old fixed names (here directories, which no file can replace) are
    in no one's way."""
    (tmp_path / "run.nc.tmp").mkdir(parents=True)
    (tmp_path / "snapshots" / "snapshot_00001.nc.tmp").mkdir(parents=True)
    result = run(tmp_path, "scene.n_left=100", "run.t_end=0.02", "output.keep_snapshots=true")
    assert result.returncode == 0, result.stderr
    assert attrs(tmp_path / "run.nc")[0]["status"] == "completed"
    assert len(list((tmp_path / "snapshots").glob("snapshot_*.nc"))) == 11


# -- item 2: a restart continues the same run or says why not ---------------------------------------

RESTART = ("scene.n_left=200", "run.n_snapshots=8")


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    """Sod n_left 200 to t = 0.2 with its 9 snapshots kept."""
    out = tmp_path_factory.mktemp("full")
    result = run(out, *RESTART, "output.keep_snapshots=true")
    assert result.returncode == 0, result.stderr
    return out


def _cut(full, to, kept):
    """A copy of the full run's folder "killed" after `kept` snapshots (no run.nc)."""
    import shutil

    (to / "snapshots").mkdir(parents=True)
    for k in range(kept):
        shutil.copy(full / "snapshots" / f"snapshot_{k:05d}.nc", to / "snapshots")
    return to


@pytest.mark.parametrize(
    "change, shown",
    [
        ("scene.n_left=100", "scene.n_left: 200 -> 100"),
        ("scheme=ssph", "scheme.name: disph -> ssph"),
        ("run.t_end=0.1", "run.t_end: None -> 0.1"),
        ("scheme=vsph", "scheme.name: disph -> vsph"),
    ],
)
def test_a_restart_with_a_changed_config_is_refused(full_run, tmp_path, change, shown):
    """Issue 15 item 2: n_left 400 -> 200 corrupted the heap, scheme=ssph on disph snapshots
    "completed" half-disph, scheme=vsph raised KeyError, a shorter t_end ran past it."""
    cut = _cut(full_run, tmp_path, 4)
    result = run(cut, *RESTART, change, "run.restart=true")
    assert result.returncode == 2, result.stderr
    line = result.stderr.strip()
    assert "\n" not in line and "run.restart: the config differs from the one the snapshots" in line
    assert shown in line and "a restart may change only run.wall_time_limit_s" in line
    assert not (cut / "run.nc").exists() and len(list((cut / "snapshots").glob("*.nc"))) == 4


def test_a_restart_may_change_the_budget_and_output_and_says_where_it_resumed(full_run, tmp_path):
    cut = _cut(full_run, tmp_path, 4)
    result = run(cut, *RESTART, "run.restart=true", "run.wall_time_limit_s=600", "output.keep_snapshots=true")
    assert result.returncode == 0, result.stderr
    assert "resumed from snapshot 3 at t = 0.075" in result.stdout
    a, sizes, _ = attrs(cut / "run.nc")
    full, full_sizes, _ = attrs(full_run / "run.nc")
    assert a["status"] == "completed" and sizes == full_sizes and a["n_steps"] == full["n_steps"]
    assert a["l1_density"] == pytest.approx(full["l1_density"], rel=1e-8)


def test_a_truncated_last_snapshot_falls_back_to_the_one_before(full_run, tmp_path):
    cut = _cut(full_run, tmp_path, 5)
    last = cut / "snapshots" / "snapshot_00004.nc"
    last.write_bytes(last.read_bytes()[: last.stat().st_size // 2])
    result = run(cut, *RESTART, "run.restart=true")
    assert result.returncode == 0, result.stderr
    assert "sphflow: warning: snapshot 4" in result.stderr and "is unreadable" in result.stderr
    assert "resumed from snapshot 3 at t = 0.075" in result.stdout
    a, sizes, _ = attrs(cut / "run.nc")
    assert a["status"] == "completed" and sizes["time"] == 9


def test_a_missing_middle_snapshot_is_refused(full_run, tmp_path):
    cut = _cut(full_run, tmp_path, 5)
    (cut / "snapshots" / "snapshot_00002.nc").unlink()
    result = run(cut, *RESTART, "run.restart=true")
    assert result.returncode == 2, result.stderr
    assert "holds snapshots 0-1, 3-4 but not 2: the run's record would have a gap" in result.stderr


def test_a_restart_in_a_finished_folder_says_so_and_changes_nothing(full_run):
    before = (full_run / "run.nc").stat().st_mtime_ns
    result = run(full_run, *RESTART, "run.restart=true")
    assert result.returncode == 0, result.stderr
    assert (
        f"run.restart: {full_run / 'run.nc'} is already complete (t_final = 0.2): nothing to continue" in result.stdout
    )
    assert "status:  completed" in result.stdout
    assert (full_run / "run.nc").stat().st_mtime_ns == before


def test_restored_arrays_are_checked_for_shape(full_run, tmp_path):
    """Snapshots of another size under this run's config record (a copied folder, a hand-edited
    file): refused before any array is copied in."""
    import netCDF4

    small = tmp_path / "small"
    assert run(small, "scene.n_left=100", "run.n_snapshots=8", "output.keep_snapshots=true").returncode == 0
    with netCDF4.Dataset(full_run / "snapshots" / "snapshot_00000.nc") as nc:
        config = nc.getncattr("config_json")
    cut = _cut(small, tmp_path / "cut", 3)
    for path in (cut / "snapshots").glob("*.nc"):
        with netCDF4.Dataset(path, "a") as nc:
            nc.setncattr("config_json", config)
    result = run(cut, *RESTART, "run.restart=true")
    assert result.returncode == 2, result.stderr
    assert "x is (112, 1) float64, this run's is (225, 1) float64" in result.stderr


def test_a_new_run_does_not_mix_into_an_unfinished_one(full_run, tmp_path):
    cut = _cut(full_run, tmp_path, 4)
    result = run(cut, *RESTART)
    assert result.returncode == 2
    assert "holds an unfinished run (4 snapshots to snapshot 3, no run.nc): add run.restart=true" in result.stderr


def test_zarr_output_is_a_readable_run_store_that_a_restart_recognises(tmp_path):
    """Issue 15 item 3, the run side: output.format=zarr writes run.zarr (for output.filename
    run.nc), read back lazily with its status; a restart finds it complete."""
    from sphflow.io.dataset import read_attrs

    result = run(tmp_path, "scene.n_left=100", "run.t_end=0.02", "output.format=zarr")
    assert result.returncode == 0, result.stderr
    assert f"dataset: {tmp_path / 'run.zarr'}" in result.stdout and not (tmp_path / "run.nc").exists()
    ds = xr.open_zarr(tmp_path / "run.zarr")
    assert ds.sizes["time"] == 11 and ds.density.dims == ("time", "particle")
    assert ds.attrs["status"] == read_attrs(str(tmp_path / "run.zarr"))["status"] == "completed"
    again = run(tmp_path, "scene.n_left=100", "run.t_end=0.02", "output.format=zarr", "run.restart=true")
    assert again.returncode == 0 and "is already complete" in again.stdout, again.stderr


# -- item 14: Ctrl-C and SIGTERM -------------------------------------------------------------------


@pytest.mark.parametrize("signame, code", [("SIGTERM", 143), ("SIGINT", 130)])
def test_an_interrupted_run_says_where_keeps_its_snapshots_and_restarts(tmp_path, signame, code):
    """Issue 15 item 14: one line, the snapshots kept, run.nc "interrupted at step k, t = ...";
    run.restart=true continues it to the uninterrupted run's 41 snapshots."""
    import signal

    proc = start_long_sod(tmp_path, snapshots=3)
    proc.send_signal(getattr(signal, signame))
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    line = err.strip().splitlines()[-1]
    assert re.fullmatch(
        rf"sphflow: interrupted at step \d+, t = \S+ \({signame}\): the snapshots in "
        rf"{re.escape(str(tmp_path / 'snapshots'))} are kept; continue with run.restart=true",
        line,
    )
    a, sizes, times = attrs(tmp_path / "run.nc")
    step, t = AT.search(a["status"].replace(f" ({signame})", "")).groups()
    assert a["status"].startswith("interrupted at step") and a["n_steps"] == int(step) == sizes["step"]
    kept = len(list((tmp_path / "snapshots").glob("snapshot_*.nc")))
    assert kept >= 3 and sizes["time"] >= kept
    done = sphflow(
        "+experiment=sod",
        *QUIET,
        "scene.n_left=1600",
        "run.n_snapshots=40",
        f"hydra.run.dir={tmp_path}",
        "run.restart=true",
    )
    assert done.returncode == 0, done.stderr
    assert f"resumed from snapshot {kept - 1}" in done.stdout
    a, sizes, _ = attrs(tmp_path / "run.nc")
    assert a["status"] == "completed" and sizes["time"] == 41
