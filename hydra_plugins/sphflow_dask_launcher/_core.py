"""The dask launcher's work: connect, submit, warm up, run, record (see dask_launcher.py).

Scheduling.  A worker process runs one job at a time: Hydra keeps the job's config in a
per-process singleton (HydraConfig) and HDF5 is not thread-safe, so two jobs in one process
would mix; `_JOB_LOCK` enforces it.  The launcher keeps at most one job per worker in flight
(re-counted as workers come and go), so dask puts the next job on a free worker instead of
queueing it behind a busy one's lock; a job then uses all the worker's threads for numba
(`dask worker --nthreads T`: T numba threads per job, sphflow.sweep.job_threads).

Tasks.  `execute_job` is this module's function, shipped by name; the Hydra task function is
shipped as (module, name), never by value: under `python -m sphflow` it lives in `__main__`,
and the worker imports it as `sphflow.__main__` instead.  A task returns Hydra's JobReturn
(the job's config and l1_density, small).

numba cache.  numba's cache beside the sources is not safe when two processes compile one
kernel at once (numba issues #4807, #10128).  Before a worker process runs its first job of a
kind (the config's strings and booleans: scheme, kernel, eos, scene, solver, correction, ...;
numbers do not change what is compiled), it runs two steps of that config under an exclusive
flock on `.sphflow-numba-compile.lock` in the cache folder (sphflow/__pycache__ or
NUMBA_CACHE_DIR): the first process compiles, the others wait and then load.

Failures.  A job that raised comes back FAILED (Hydra's sweeper reports it when the batch
ends, as with every launcher).  A job whose worker died (killed, out of memory) is re-run by
dask on another worker while the scheduler's `distributed.scheduler.allowed-failures` (3 by
default) allows, continuing from the snapshots the dead attempt left (`execute_job`); past
that, or when no worker is left for `worker_wait_s`, the launcher writes "failed: dask worker
died ..." (or "failed: no dask worker ...") to the job's `.sphflow_status` and returns the job
as done with that status, so the sweep finishes and collect records it.
"""

import copy
import fcntl
import importlib
import inspect
import logging
import os
import sys
import threading
import time
import uuid
from collections import deque
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, configure_log, filter_overrides, run_job, setup_globals
from omegaconf import OmegaConf, open_dict, read_write

log = logging.getLogger(__name__)

_JOB_LOCK = threading.Lock()  # one job at a time in a worker process
_WARM = set()  # kinds of job this process has warmed the numba cache for
LOCK_NAME = ".sphflow-numba-compile.lock"


# -- on the workers ------------------------------------------------------------------------------


ATTEMPT_NAME = ".sphflow_attempt"


def _retried(job_dir, launch_token):
    """True when an earlier attempt of this job in this launch (dask re-runs a job whose worker
    died) left snapshots in `job_dir`; marks the folder as this launch's either way."""
    from sphflow.io.snapshots import snapshot_dir, snapshot_files

    marker = os.path.join(job_dir, ATTEMPT_NAME)
    try:
        with open(marker) as f:
            earlier = f.read() == launch_token
    except OSError:
        earlier = False
    os.makedirs(job_dir, exist_ok=True)
    with open(marker, "w") as f:
        f.write(launch_token)
    return earlier and bool(snapshot_files(snapshot_dir(job_dir)))


def _job_config(hydra_context, config, overrides, idx):
    """Job idx's config, set as Hydra's current one (its folder's interpolations need that)."""
    sweep_config = hydra_context.config_loader.load_sweep_config(config, overrides)
    with open_dict(sweep_config):
        sweep_config.hydra.job.id = f"{sweep_config.hydra.job.name}_{idx}"
        sweep_config.hydra.job.num = idx
    HydraConfig.instance().set_config(sweep_config)
    return sweep_config


def execute_job(idx, overrides, hydra_context, config, task_ref, singleton_state, warm_up, launch_token):
    """One job of the sweep in this worker process (what joblib's launcher does in a loky worker).

    A re-run of a job whose worker died continues it from the snapshots that attempt left
    (`run.restart=true`, which checks they are this job's): without it the folder's unfinished
    run would refuse the new attempt, and the job would end refused although dask re-ran it."""
    with _JOB_LOCK:
        setup_globals()
        Singleton.set_state(singleton_state)
        sweep_config = _job_config(hydra_context, config, list(overrides), idx)
        job_dir = os.path.join(str(sweep_config.hydra.sweep.dir), str(sweep_config.hydra.sweep.subdir))
        if _retried(job_dir, launch_token):
            sweep_config = _job_config(hydra_context, config, [*overrides, "run.restart=true"], idx)
        if warm_up:
            warm_numba_cache(sweep_config)
        return run_job(
            hydra_context=hydra_context,
            config=sweep_config,
            task_function=resolve_task(task_ref),
            job_dir_key="hydra.sweep.dir",
            job_subdir_key="hydra.sweep.subdir",
        )


def job_kind(cfg):
    """What decides the compiled code of a job: its string and boolean config leaves."""
    leaves = []

    def walk(node, prefix):
        for key, value in node.items():
            if isinstance(value, dict):
                walk(value, f"{prefix}{key}.")
            elif isinstance(value, (str, bool)) or value is None:
                leaves.append((f"{prefix}{key}", value))

    walk(cfg, "")
    return tuple(sorted(leaves, key=lambda kv: kv[0]))


def _lock_path():
    """The compile lock: in numba's cache folder (NUMBA_CACHE_DIR, else sphflow's __pycache__)."""
    import sphflow

    folder = Path(os.environ.get("NUMBA_CACHE_DIR") or Path(sphflow.__file__).parent / "__pycache__")
    folder.mkdir(parents=True, exist_ok=True)
    return folder / LOCK_NAME


def warm_numba_cache(sweep_config):
    """Two steps of the job's config, once per kind and process, under the compile lock."""
    task_cfg = copy.deepcopy(sweep_config)
    with read_write(task_cfg), open_dict(task_cfg):
        del task_cfg["hydra"]
    try:
        cfg = OmegaConf.to_container(task_cfg, resolve=True)
    except Exception:
        return  # the job itself will say what is wrong with its config
    kind = job_kind(cfg)
    if kind in _WARM:
        return
    _WARM.add(kind)
    from sphflow.run import build, simulate

    with open_dict(task_cfg):
        task_cfg.run.max_steps = 2
        task_cfg.run.restart = False
        task_cfg.run.progress = False
    with open(_lock_path(), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes (or we die)
        try:
            simulate(build(task_cfg), progress=False)
        except Exception:
            pass  # a refused or failing config: the job reports it


def task_reference(task_function):
    """(module, qualified name) of the Hydra task function, importable on a worker."""
    module = task_function.__module__
    if module == "__main__":
        spec = getattr(sys.modules["__main__"], "__spec__", None)
        if spec is None or not spec.name:
            return task_function  # a script run by path: only cloudpickle can ship it
        module = spec.name  # python -m sphflow: sphflow.__main__
    return module, task_function.__qualname__


def resolve_task(ref):
    if callable(ref):
        return ref
    module, name = ref
    obj = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    return inspect.unwrap(obj)  # hydra.main's wrapper -> the task function itself


# -- in the sweep's process ----------------------------------------------------------------------


def _connect(launcher):
    """(client, cluster or None) for the launcher's scheduler address or cluster config."""
    from distributed import Client

    launcher_cfg = launcher.config.hydra.launcher
    cluster_cfg = OmegaConf.select(launcher_cfg, "cluster")
    if cluster_cfg is not None:
        from hydra.utils import instantiate

        target = str(cluster_cfg.get("_target_", ""))
        try:
            cluster = instantiate(OmegaConf.to_container(cluster_cfg, resolve=True), _convert_="all")
        except ImportError as err:
            raise RuntimeError(
                f"hydra.launcher.cluster: cannot import {target} ({err}); "
                "for SLURM: pip install dask-jobqueue (or pip install 'sphflow[slurm]')"
            ) from err
        if launcher.n_workers:
            cluster.scale(int(launcher.n_workers))
        return Client(cluster), cluster
    if not launcher.scheduler:
        raise RuntimeError(
            "hydra/launcher=dask needs hydra.launcher.scheduler=tcp://host:port "
            "(or DASK_SCHEDULER_ADDRESS), or a hydra.launcher.cluster"
        )
    try:
        return Client(str(launcher.scheduler), timeout="30s"), None
    except (OSError, TimeoutError) as err:
        raise RuntimeError(f"cannot reach the dask scheduler {launcher.scheduler}: {err}") from err


def _n_workers(client):
    try:
        return len(client.nthreads())
    except Exception:
        return 0


def _record_lost_job(launcher, idx, overrides, status):
    """Write what a lost job leaves for the progress and collect: its .hydra/ config and
    overrides where the job died before Hydra wrote them, and its .sphflow_status."""
    from sphflow.sweep import write_job_status

    sweep_config = launcher.hydra_context.config_loader.load_sweep_config(launcher.config, list(overrides))
    with open_dict(sweep_config):
        sweep_config.hydra.job.num = idx
        sweep_config.hydra.job.id = f"{sweep_config.hydra.job.name}_{idx}"
    job_dir = Path(str(sweep_config.hydra.sweep.dir)) / str(sweep_config.hydra.sweep.subdir)
    hydra_dir = job_dir / ".hydra"  # where sphflow.collect looks, whatever output_subdir says
    if not (hydra_dir / "overrides.yaml").is_file():
        hydra_dir.mkdir(parents=True, exist_ok=True)
        task_cfg = copy.deepcopy(sweep_config)
        with read_write(task_cfg), open_dict(task_cfg):
            del task_cfg["hydra"]
        OmegaConf.save(task_cfg, hydra_dir / "config.yaml")
        OmegaConf.save(OmegaConf.create(list(overrides)), hydra_dir / "overrides.yaml")
    write_job_status(job_dir, status)
    return job_dir


def _lost_job(launcher, idx, overrides, status):
    """A job no worker could finish: recorded as data (the sweep goes on, the status says it)."""
    try:
        job_dir = _record_lost_job(launcher, idx, overrides, status)
    except Exception as err:
        log.error(f"job #{idx}: could not record its status ({type(err).__name__}: {err})")
        job_dir = None
    log.error(f"job #{idx} ({' '.join(filter_overrides(overrides))}): {status}")
    ret = JobReturn(
        overrides=list(overrides), working_dir=str(job_dir) if job_dir else None, status=JobStatus.COMPLETED
    )
    ret.return_value = None
    return ret


def launch(launcher, job_overrides, initial_job_idx):
    from distributed import wait

    from sphflow.sweep import progress_line

    setup_globals()
    assert launcher.config is not None and launcher.hydra_context is not None
    configure_log(launcher.config.hydra.hydra_logging, launcher.config.hydra.verbose)
    sweep_dir = Path(str(launcher.config.hydra.sweep.dir))
    sweep_dir.mkdir(parents=True, exist_ok=True)
    try:
        client, cluster = _connect(launcher)
    except RuntimeError as err:  # no scheduler, unreachable, no dask-jobqueue: one line
        print(f"sphflow: error: {err}", file=sys.stderr, flush=True)
        sys.exit(2)
    try:
        log.info(
            f"dask: {len(job_overrides)} jobs on {client.scheduler.address} "
            f"({_n_workers(client)} workers), sweep output dir: {sweep_dir}"
        )
        for i, overrides in enumerate(job_overrides):
            log.info(f"\t#{initial_job_idx + i} : {' '.join(filter_overrides(overrides))}")
        task = task_reference(launcher.task_function)
        state = Singleton.get_state()
        token = uuid.uuid4().hex[:8]
        pending = deque((initial_job_idx + i, list(o)) for i, o in enumerate(job_overrides))
        running, results = {}, {}
        no_workers_since = None
        while pending or running:
            workers = _n_workers(client)
            while pending and len(running) < max(1, workers):
                idx, overrides = pending.popleft()
                future = client.submit(
                    execute_job,
                    idx,
                    overrides,
                    launcher.hydra_context,
                    launcher.config,
                    task,
                    state,
                    launcher.warm_up,
                    token,
                    key=f"sphflow-job-{idx}-{token}",
                    pure=False,
                )
                running[future] = (idx, overrides)
            try:
                done, _ = wait(list(running), timeout=2, return_when="FIRST_COMPLETED")
            except TimeoutError:
                done = ()
            if not done:
                if workers:
                    no_workers_since = None
                    continue
                no_workers_since = no_workers_since or time.monotonic()
                if time.monotonic() - no_workers_since < launcher.worker_wait_s:
                    continue
                lost = list(running.values()) + list(pending)
                for future in running:
                    future.cancel()
                running.clear()
                pending.clear()
                for idx, overrides in lost:
                    results[idx] = _lost_job(
                        launcher, idx, overrides, f"failed: no dask worker for {launcher.worker_wait_s:g} s"
                    )
                break
            for future in done:
                idx, overrides = running.pop(future)
                try:
                    results[idx] = future.result()
                except Exception as err:  # KilledWorker: its workers died running it
                    reason = " ".join(str(err).split())[:200]
                    results[idx] = _lost_job(
                        launcher,
                        idx,
                        overrides,
                        f"failed: dask worker died running this job ({type(err).__name__}: {reason})",
                    )
                print(progress_line(sweep_dir), flush=True)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return [results[initial_job_idx + i] for i in range(len(job_overrides))]
