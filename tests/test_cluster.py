"""Sweeps and collection on a real multi-process dask.distributed cluster on 127.0.0.1.

The README's cluster commands are run as written (the `.venv/bin/` prefix replaced by this
interpreter's folder, the port 8786 by a free one, runs/cluster by a temporary folder): a `dask
scheduler` and a `dask worker --nworkers 2` as separate processes, a 2 x 2 sweep on them with
hydra/launcher=dask, and its collection on them.  The results must equal the same sweep run and
collected locally.  A worker killed mid-sweep leaves its job recorded as failed and the sweep
finishes.  With dask-jobqueue installed, hydra/launcher=dask_slurm runs against a stand-in
`sbatch` / `scancel` that start the SLURM job scripts as local processes.

Every process started here is in its own session and is stopped (SIGTERM, then SIGKILL) by the
test that started it; every wait is bounded.
"""

import json
import os
import shlex
import signal
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from tests.test_sweeps import ROOT, TINY, attrs_of, runs_in, sphflow

distributed = pytest.importorskip("distributed")
BIN = os.path.dirname(sys.executable)
ENV = {
    **os.environ,
    "PYTHONPATH": os.pathsep.join(filter(None, [ROOT, os.environ.get("PYTHONPATH")])),
    "NUMBA_NUM_THREADS": "1",
}  # this machine's 2 cores are shared: one thread per job


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def readme_cluster_commands():
    """The command lines of the README's "On a dask cluster" block."""
    text = (Path(ROOT) / "README.md").read_text()
    block = text[text.index("### On a dask cluster") : text.index("On a SLURM queue")]
    return [line.strip() for line in block.splitlines() if line.startswith("    .venv/bin/")]


@contextmanager
def processes():
    """Start background processes (own session, output to a log file); stop them all on exit."""
    started = []

    def start(argv, log, env=ENV):
        out = open(log, "w")
        proc = subprocess.Popen(
            argv,
            cwd=ROOT,
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
        started.append((proc, out))
        return proc

    try:
        yield start
    finally:
        for proc, _ in started:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc, out in started:
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=15)
            out.close()


def wait_for_workers(address, n, timeout=90):
    """pids of the n worker processes once they are connected."""
    with distributed.Client(address, timeout="30s") as client:
        client.wait_for_workers(n, timeout=timeout)
        return sorted(client.run(os.getpid).values())


def run(argv, timeout=300, env=ENV):
    return subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


# -- the README's commands ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def readme_cluster(tmp_path_factory):
    """Run the README's cluster block; returns what each step gave."""
    tmp = tmp_path_factory.mktemp("cluster")
    port = free_port()
    commands = readme_cluster_commands()
    assert len(commands) == 4, commands
    out = {"tmp": tmp, "sweep_dir": tmp / "cluster", "store": tmp / "cluster.zarr", "logs": []}
    with processes() as start:
        for i, line in enumerate(commands):
            line = (
                line.replace(".venv/bin/", BIN + "/")
                .replace("8786", str(port))
                .replace("runs/cluster", str(tmp / "cluster"))
            )
            argv = shlex.split(line.rstrip("&").strip())
            if line.endswith("&"):
                log = tmp / f"background{i}.log"
                out["logs"].append(log)
                start(argv, log)
                if argv[1] == "worker":
                    out["worker_pids"] = wait_for_workers(f"tcp://127.0.0.1:{port}", 2)
            else:
                out[argv[2]] = run(argv)  # sphflow (the sweep), sphflow.collect
        out["worker_log"] = "".join(log.read_text() for log in out["logs"])
    return out


@pytest.mark.slow  # the README block: scheduler, two workers, sweep, collect (~75 CPU-s)
def test_readme_cluster_sweep_runs_on_two_worker_processes(readme_cluster):
    sweep = readme_cluster["sphflow"]
    assert sweep.returncode == 0, sweep.stderr[-3000:]
    pids = readme_cluster["worker_pids"]
    assert len(set(pids)) == 2 and os.getpid() not in pids  # two processes, not this one
    sweep_dir = readme_cluster["sweep_dir"]
    runs = runs_in(sweep_dir)
    assert len(runs) == 4
    for path in runs:
        attrs = attrs_of(path)
        assert attrs["status"] == "completed"
        assert json.loads(attrs["config_json"])["run"]["threads"] == 1  # the workers' --nthreads 1
        assert f"dataset: {path}" in readme_cluster["worker_log"]  # it ran on a worker
    lines = [line for line in sweep.stdout.splitlines() if line.startswith("sweep:")]
    assert lines[0] == f"sweep: 4 runs -> {sweep_dir}"
    assert lines[1:5] == [f"sweep: {k} done (0 failed), {4 - k} remaining" for k in range(1, 5)]
    assert lines[5] == f"sweep: finished, 4 done (0 failed), 0 remaining: {sweep_dir}"


@pytest.mark.slow  # the README block: scheduler, two workers, sweep, collect (~75 CPU-s)
def test_readme_cluster_collect_equals_the_local_sweep_and_collection(readme_cluster):
    collected = readme_cluster["sphflow.collect"]
    assert collected.returncode == 0, collected.stderr[-3000:]
    assert "collected 4 runs (0 failed, 0 missing)" in collected.stdout
    remote = xr.open_zarr(readme_cluster["store"])
    tmp, sweep_dir = readme_cluster["tmp"], readme_cluster["sweep_dir"]
    # the same sweep collected locally: the same store
    local_store = tmp / "local_collect.zarr"
    assert sphflow(str(sweep_dir), "-o", str(local_store), module="sphflow.collect").returncode == 0
    xr.testing.assert_identical(remote.load(), xr.open_zarr(local_store).load())
    # the same sweep run locally (basic launcher, one thread): the same numbers, bit for bit
    local_dir = tmp / "local_sweep"
    words = shlex.split(readme_cluster_commands()[2])[3:]
    overrides = [w for w in words if w != "-m" and not w.startswith("hydra")]
    result = sphflow("-m", *overrides, "run.threads=1", f"hydra.sweep.dir={local_dir}")
    assert result.returncode == 0, result.stderr[-3000:]
    assert sphflow(str(local_dir), "-o", str(tmp / "local_sweep.zarr"), module="sphflow.collect").returncode == 0
    local_sweep = xr.open_zarr(tmp / "local_sweep.zarr").load()
    assert dict(local_sweep.sizes) == dict(remote.sizes) == {"scheme": 2, "scene_n_left": 2}
    for name in remote.coords:
        np.testing.assert_array_equal(remote[name].values, local_sweep[name].values)
    np.testing.assert_array_equal(remote.status.values, local_sweep.status.values)
    for name in (
        "l1_density",
        "l1_pressure",
        "l1_velocity",
        "energy_error",
        "n_steps",
        "t_final",
        "dt_min",
        "dt_max",
        "pair_interactions",
    ):
        np.testing.assert_array_equal(remote[name].values, local_sweep[name].values, err_msg=name)


def test_dask_launcher_without_a_scheduler_is_one_line_exit_2(tmp_path):
    env = {k: v for k, v in ENV.items() if k != "DASK_SCHEDULER_ADDRESS"}
    result = run(
        [
            sys.executable,
            "-m",
            "sphflow",
            "-m",
            "hydra/launcher=dask",
            *TINY,
            "scene.n_left=100",
            f"hydra.sweep.dir={tmp_path}",
        ],
        env=env,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "sphflow: error: hydra/launcher=dask needs hydra.launcher.scheduler=tcp://host:port "
        "(or DASK_SCHEDULER_ADDRESS), or a hydra.launcher.cluster"
    ]


# -- a worker killed mid-sweep ---------------------------------------------------------------------


def running_jobs(sweep_dir):
    """Job folders whose run has started (Hydra wrote the job's files) and has not ended."""
    return [
        d
        for d in Path(sweep_dir).glob("*")
        if (d / ".hydra" / "overrides.yaml").is_file() and not (d / ".sphflow_status").exists()
    ]


def sweep_with_a_killed_worker(tmp_path, allowed_failures):
    """A 2 x 2 sweep on two worker processes, one of which is killed (SIGKILL) while both run a
    job; returns (sweep_dir, the sweep's output, {job: .sphflow_status})."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler_env = {**ENV, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": str(allowed_failures)}
    sweep_dir = tmp_path / "sweep"
    with processes() as start:
        start(
            [f"{BIN}/dask", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            tmp_path / "scheduler.log",
            env=scheduler_env,
        )
        for i in range(2):
            start(
                [f"{BIN}/dask", "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                tmp_path / f"worker{i}.log",
            )
        pids = wait_for_workers(address, 2)
        sweep = start(
            [
                sys.executable,
                "-m",
                "sphflow",
                "-m",
                "hydra/launcher=dask",
                f"hydra.launcher.scheduler={address}",
                *TINY,
                "run.t_end=0.05",
                "scheme=ssph,disph",
                "scene.n_left=1000,1500",  # loops of ~1 s: the kill lands inside one
                f"hydra.sweep.dir={sweep_dir}",
            ],
            tmp_path / "sweep.log",
        )
        deadline = time.monotonic() + 180
        # both workers inside a job that has not written its run.nc: with n_left 200-300 a job in
        # a warm worker took ~0.4 s and the kill landed after its run.nc in 2 of 4 runs
        while len([d for d in running_jobs(sweep_dir) if not (d / "run.nc").exists()]) < 2:
            assert time.monotonic() < deadline and sweep.poll() is None, (tmp_path / "sweep.log").read_text()
            time.sleep(0.05)
        os.kill(pids[0], signal.SIGKILL)
        assert sweep.wait(timeout=240) == 0, (tmp_path / "sweep.log").read_text()[-3000:]
    statuses = {d.name: (d / ".sphflow_status").read_text() for d in sweep_dir.iterdir() if d.name.isdigit()}
    return sweep_dir, (tmp_path / "sweep.log").read_text(), statuses


def test_a_worker_killed_mid_sweep_leaves_its_job_failed_and_the_sweep_finishes(tmp_path):
    # allowed-failures 0: the job of a dead worker is not re-run (dask's default, 3, re-runs it
    # elsewhere: the slow test below), so that the test sees the recorded failure
    sweep_dir, log, statuses = sweep_with_a_killed_worker(tmp_path, allowed_failures=0)
    assert sorted(statuses) == ["0", "1", "2", "3"]  # none missing
    died = [job for job, status in statuses.items() if status.startswith("failed: dask worker died")]
    assert len(died) == 1, statuses
    assert "KilledWorker" in statuses[died[0]]
    assert not (sweep_dir / died[0] / "run.nc").exists()
    assert all(statuses[job] == "completed" for job in statuses if job not in died)
    assert f"sweep: finished, 4 done (1 failed), 0 remaining: {sweep_dir}" in log
    collected = sphflow(str(sweep_dir), "-o", str(tmp_path / "s.zarr"), module="sphflow.collect")
    assert "collected 4 runs (1 failed, 0 missing)" in collected.stdout, collected.stderr
    ds = xr.open_zarr(tmp_path / "s.zarr")
    config = {
        o.split("=")[0]: o.split("=")[1]
        for o in (sweep_dir / died[0] / ".hydra" / "overrides.yaml").read_text().replace("- ", "").split()
    }
    cell = ds.sel(scheme=config["scheme"], scene_n_left=int(config["scene.n_left"]))
    assert str(cell.status.values) == statuses[died[0]]


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_has_its_job_rerun_by_dask(tmp_path):
    """dask's default allowed-failures: the lost job runs again on the other worker, continuing
    from the snapshots the dead attempt left (run.restart=true among its overrides) or, killed
    before its first snapshot, from the start."""
    sweep_dir, log, statuses = sweep_with_a_killed_worker(tmp_path, allowed_failures=3)
    assert statuses == {job: "completed" for job in ("0", "1", "2", "3")}
    assert len(runs_in(sweep_dir)) == 4
    assert f"sweep: finished, 4 done (0 failed), 0 remaining: {sweep_dir}" in log


# -- SLURM through dask-jobqueue, with a stand-in sbatch ------------------------------------------

SBATCH = """#!/bin/bash
# stand-in for sbatch: run the job script as a local process in its own session; its pid is the job id
script="$FAKE_SLURM/job-$RANDOM$RANDOM.sh"
cp "$1" "$script"
setsid bash "$script" > "$script.log" 2>&1 < /dev/null &
echo $! > "$script.pid"
echo "Submitted batch job $!"
"""
SCANCEL = """#!/bin/bash
for id in "$@"; do kill -TERM -- "-$id" 2>/dev/null; done
exit 0
"""


def alive(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_dask_slurm_launcher_submits_workers_and_runs_the_sweep(tmp_path):
    pytest.importorskip("dask_jobqueue")
    fake = tmp_path / "slurm"
    fake.mkdir()
    for name, text in (("sbatch", SBATCH), ("scancel", SCANCEL)):
        (fake / name).write_text(text)
        (fake / name).chmod(0o755)
    env = {**ENV, "PATH": f"{fake}{os.pathsep}{os.environ['PATH']}", "FAKE_SLURM": str(fake)}
    sweep_dir = tmp_path / "sweep"
    try:
        result = run(
            [
                sys.executable,
                "-m",
                "sphflow",
                "-m",
                "hydra/launcher=dask_slurm",
                *TINY,
                "hydra.launcher.cluster.queue=debug",
                "hydra.launcher.cluster.cores=1",
                "hydra.launcher.cluster.memory=2GB",
                "hydra.launcher.n_workers=2",
                "hydra.launcher.worker_wait_s=120",
                "+hydra.launcher.cluster.scheduler_options.host=127.0.0.1",
                "scheme=ssph,disph",
                "scene.n_left=100",
                f"hydra.sweep.dir={sweep_dir}",
            ],
            env=env,
        )
        assert result.returncode == 0, result.stderr[-3000:]
        scripts = sorted(fake.glob("job-*.sh"))
        assert len(scripts) == 2  # n_workers SLURM jobs
        text = scripts[0].read_text()
        assert "#SBATCH -p debug" in text and "#SBATCH --cpus-per-task=1" in text and "--nthreads 1" in text
        assert len(runs_in(sweep_dir)) == 2
        for path in runs_in(sweep_dir):
            attrs = attrs_of(path)
            assert attrs["status"] == "completed"
            assert json.loads(attrs["config_json"])["run"]["threads"] == 1  # cores per SLURM job
        assert f"sweep: finished, 2 done (0 failed), 0 remaining: {sweep_dir}" in result.stdout
        pids = [int(p.read_text()) for p in fake.glob("job-*.sh.pid")]
        deadline = time.monotonic() + 30  # the launcher's scancel stopped the workers
        while any(alive(pid) for pid in pids):
            assert time.monotonic() < deadline, "SLURM stand-in jobs still running after the sweep"
            time.sleep(0.2)
    finally:
        for pid_file in fake.glob("job-*.sh.pid"):
            try:
                os.killpg(int(pid_file.read_text()), signal.SIGKILL)
            except (OSError, ValueError):
                pass
