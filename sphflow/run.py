"""The run loop: config -> scene -> engine -> steps, snapshots, failure detection -> dataset.

Bad input raises ConfigError before any work starts (`build`, with sphflow.options and
sphflow.checks).  A run that blows up is data, not a crash: it stops, keeps the snapshots it
took, records `status = "failed: <reason> at step k, t = ..."` and returns normally so that a
sweep goes on; Ctrl-C and SIGTERM stop it at the next step the same way ("interrupted ...").
`run.restart` continues a run from its snapshots after `restart_state`'s checks.
"""

import json
import math
import os
import shutil
import signal
import time as wallclock
import warnings
from dataclasses import dataclass, field

import numba
import numpy as np
from omegaconf import OmegaConf
from tqdm import tqdm

from . import checks
from .config import Switch
from .engine import viscosity
from .engine.gather_terms import H_FROM
from .engine.jit import CompileClock
from .engine.particles import Particles
from .engine.simulation import Hydro, HydroParams
from .errors import ConfigError, ConfigWarning, GridTooSmall, Interrupted, RunFailure
from .io import snapshots
from .io.dataset import PARTICLE_VARIABLES, DatasetParts, SnapshotBuffer, write_dataset
from .io.folder import folder_lock, prepare_folder, writing
from .materials import Materials
from .options import check_values
from .registry import EOS, KERNELS, SCENES, SCHEMES
from .scenes.start import consistent_start, relaxed_start

__version__ = "0.1.0"

# viscosity.time_dependent -> engine.viscosity's scheme
SWITCH_SCHEMES = {
    "none": viscosity.CONSTANT,
    "morris_monaghan": viscosity.MORRIS_MONAGHAN,
    "cullen_dehnen": viscosity.CULLEN_DEHNEN,
}


@dataclass
class Setup:
    cfg: object
    scheme: object
    kernel: object
    eos: object
    scene: object
    hydro: Hydro
    t_end: float
    snapshot_dt: float
    config_json: str  # the resolved config, as run.nc and every snapshot record it
    notes: list = field(default_factory=list)  # the build's warnings (ConfigWarning), for run.nc
    start_pressure: object = None  # the intended initial pressure per particle (scene.start)


def _check_positive(name, value):
    if not (value > 0):
        raise ConfigError(f"{name} must be > 0, got {value}")


def build(cfg):
    """Validate the config and build every object of the run; raises ConfigError on bad input."""
    for group, registry in (("scheme", SCHEMES), ("kernel", KERNELS), ("eos", EOS), ("scene", SCENES)):
        if cfg.get(group) is None:
            raise ConfigError(f"no {group} chosen (add {group}=<name>)")
        registry.get(cfg[group].name)  # unknown names fail with the list of choices
    check_values(cfg)
    checks.check_output(cfg)
    checks.check_shock_capturing(cfg)
    notes = []
    scheme_class = SCHEMES.get(cfg.scheme.name)
    parts, part_nodes = checks.parts_of(cfg, scheme_class, notes)

    eos = Materials.from_config(cfg)  # the run's materials: one (eos) or several (materials)
    checks.check_memory(cfg, scheme_class, eos)
    scene = SCENES.create(cfg.scene, eos)
    scheme = SCHEMES.create(cfg.scheme, **parts)
    kernel = KERNELS.create(cfg.kernel)
    scene.attach_kernel(kernel.kernel_id, cfg.kernel.eta)

    try:
        ics = scene.initial_conditions()
    except ConfigError:
        raise
    except ValueError as err:  # an EOS without a state for the scene's values
        raise ConfigError(f"scene {scene.name}: {err}") from None
    rho0 = ics.rho if ics.rho is not None else ics.m / ics.spacing**scene.dim
    material = checks.check_materials(scene.name, eos, ics)
    checks.check_initial_state(scene.name, eos, rho0, ics, material)
    try:
        scheme.validate(eos, rho0, ics.u, material)
    except ConfigError as err:
        hint = checks.scheme_hint(scheme.name, scene.name, eos, rho0, ics.u, material)
        raise ConfigError(f"{err}; {hint}") from None
    notes += checks.idle_options(cfg, scheme, kernel, scene.dim, part_nodes)

    t_end = float(cfg.run.t_end) if cfg.run.t_end is not None else scene.t_end
    _check_positive("run.t_end", t_end)
    snapshot_dt = float(cfg.run.snapshot_dt) if cfg.run.snapshot_dt else t_end / cfg.run.n_snapshots

    particles = Particles(
        x=ics.x, v=ics.v, m=ics.m, u_tot=ics.m * ics.u, h=cfg.kernel.eta * ics.spacing, material=material
    )
    short = ics.box.periodic & (4.0 * particles.h.max() >= ics.box.length)
    if short.any():
        raise ConfigError(
            f"the periodic box ({ics.box.length[short].min():.3g}) is too short for "
            f"h = {particles.h.max():.3g} (needs 4h < L): use more particles or a smaller kernel.eta"
        )
    k, visc = cfg.kernel, cfg.viscosity
    params = HydroParams(
        kernel_id=kernel.kernel_id,
        eta=float(k.eta),
        adaptive_h=bool(k.adaptive_h) and not scheme.owns_h,
        h_tol=float(k.h_tol),
        h_max_iter=int(k.h_max_iter),
        av_alpha=float(visc.alpha),
        av_beta=float(visc.beta),
        balsara=visc.switch == Switch.balsara,
        cfl=float(cfg.run.cfl),
        h_slack=float(k.h_slack),
        u_floor_factor=float(cfg.run.u_floor_factor),
        av_switch=viscosity.SwitchParams(
            SWITCH_SCHEMES[visc.time_dependent],
            float(visc.alpha_min),
            float(visc.alpha),
            float(visc.decay),
            bool(cfg.conduction.limiter),
        ),
        cond_alpha=float(cfg.conduction.alpha),
        h_from=H_FROM[k.h_from or scheme.h_from],
    )
    hydro = Hydro(particles, ics.box, scheme, eos, params)
    scene.settle(hydro)  # a scene that starts its bodies itself (scenes.bodies)
    pressure = eos.pressure(rho0, ics.u, material)  # the intended initial pressure, per particle label
    if scene.start_mode() == "consistent":
        consistent_start(hydro, eos, pressure)
    elif scene.start_mode() == "relaxed":
        relaxed_start(hydro, eos, pressure)
    for note in notes:
        warnings.warn(note, ConfigWarning, stacklevel=2)
    return Setup(
        cfg, scheme, kernel, eos, scene, hydro, t_end, snapshot_dt, resolved_json(cfg, part_nodes), notes, pressure
    )


def resolved_json(cfg, parts=None):
    """The resolved config as JSON (run.nc's and the snapshots' `config_json`), with the parts
    the run used (`parts`: {group: config node, or None for one it ignored}) in place."""
    container = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    for group, node in (parts or {}).items():
        container[group] = None if node is None else OmegaConf.to_container(node, resolve=True, enum_to_str=True)
    return json.dumps(container)


def _fields(hydro):
    ps = hydro.p
    return {
        "position": ps.in_label_order("x"),
        "velocity": ps.in_label_order("v"),
        "density": ps.in_label_order("rho"),
        "mass_density": _label_order(ps, hydro.mass_density()),
        "pressure": ps.in_label_order("p"),
        "internal_energy": ps.in_label_order("u_tot") / ps.in_label_order("m"),
        "volume": ps.in_label_order("vol"),
        "smoothing_length": ps.in_label_order("h"),
        "sound_speed": ps.in_label_order("cs"),
    }


def _label_order(ps, a):
    out = np.empty_like(a)
    out[ps.pid] = a
    return out


def _check_state(hydro):
    ps = hydro.p
    probe = float(ps.u_tot.sum() + ps.v.sum() + ps.x.sum() + ps.h.sum())
    if not math.isfinite(probe):
        raise RunFailure("non-finite state")
    if ps.u_tot.min() <= 0.0:
        raise RunFailure("internal energy <= 0")


class _Stopped(Exception):
    """The run stops early at (step, t): a numerical failure, or a budget spent (`budget`: the
    wall time or run.max_steps; such a run can be continued with run.restart)."""

    def __init__(self, reason, step, t, budget=False):
        super().__init__(reason)
        self.reason, self.step, self.t, self.budget = reason, step, t, budget

    @property
    def status(self):
        return f"failed: {self.reason} at step {self.step}, t = {self.t:.6g}"


class _Interrupts:
    """While the run steps, Ctrl-C (SIGINT) and SIGTERM are noted and the loop stops at the
    next step boundary (an exception raised from a signal handler can surface inside numba's or
    a library's own code and be wrapped there); a second signal stops at once (Interrupted).
    Only the main thread can handle signals: elsewhere they keep their default."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.received, self._previous = 0, {}

    def _note(self, signum, frame):
        if self.received:
            raise Interrupted(signum)
        self.received = signum

    def __enter__(self):
        try:
            self._previous = {s: signal.signal(s, self._note) for s in self.SIGNALS}
        except ValueError:
            self._previous = {}
        return self

    def __exit__(self, *exc):
        for s, handler in self._previous.items():
            signal.signal(s, handler)


def _attempt(action, step, t):
    """action(); a RunFailure (or h outgrowing a periodic box) stops the run at (step, t)."""
    try:
        action()
    except (RunFailure, GridTooSmall) as failure:
        raise _Stopped(str(failure), step, t) from None


def _resume(setup, buffer, state):
    """Restore the buffer and the particle state from a RestartState (run.restart)."""
    ps = setup.hydro.p
    for snap in state.snapshots:
        buffer.add_snapshot(snap.t, snap.fields, snap.energy, snap.momentum, snap.measures)
    ps.pid = np.arange(ps.n)  # label order; the next step's grid rebuild re-sorts
    for name, values in state.arrays.items():
        setattr(ps, name, values)
    ps.extra = dict(state.extra)
    buffer.steps = {key: list(values) for key, values in state.steps.items()}
    return state.clock


# what a restart may change: budgets, threads, display and output; the rest must be the snapshots'
RESTART_MAY_CHANGE = ("run.restart", "run.wall_time_limit_s", "run.max_steps", "run.threads", "run.progress", "output.")


def _flat(tree, prefix=""):
    """{"a": {"b": 1}} -> {"a.b": 1}."""
    if not isinstance(tree, dict):
        return {prefix: tree}
    out = {}
    for key, value in tree.items():
        out.update(_flat(value, f"{prefix}.{key}" if prefix else key))
    return out


def restart_state(setup, snap_dir):
    """The RestartState of the snapshots in snap_dir after checking that they belong to this run:
    the same resolved config (but RESTART_MAY_CHANGE) and arrays of this run's shapes and
    dtypes; ConfigError otherwise.  None when there are no snapshots."""
    state = snapshots.read_restart(snap_dir)
    if state is None:
        return None
    if not state.config_json:
        raise ConfigError(
            f"run.restart: the snapshots in {snap_dir} carry no config record (an older "
            "sphflow wrote them), so they cannot be checked: start the run in a new folder"
        )
    now, then = _flat(json.loads(setup.config_json)), _flat(json.loads(state.config_json))
    absent = object()
    changed = [
        key
        for key in sorted(set(now) | set(then), key=lambda k: (not k.endswith(".name"), k))
        if not key.startswith(RESTART_MAY_CHANGE) and now.get(key, absent) != then.get(key, absent)
    ]
    if changed:
        shown = "; ".join(f"{key}: {then.get(key)} -> {now.get(key)}" for key in changed[:3])
        more = f" and {len(changed) - 3} more" if len(changed) > 3 else ""
        raise ConfigError(
            f"run.restart: the config differs from the one the snapshots in {snap_dir} were "
            f"written with ({shown}{more}); a restart may change only run.wall_time_limit_s, "
            "run.max_steps, run.threads, run.progress and output.*: restore the rest, or "
            "start the run in a new folder"
        )
    ps = setup.hydro.p
    vector, scalar = (ps.n, ps.dim), (ps.n,)
    arrays = [(state.index, name, values, getattr(ps, name).shape) for name, values in state.arrays.items()]
    arrays += [(state.index, name, values, scalar) for name, values in state.extra.items()]
    arrays += [
        (k, name, values, vector if PARTICLE_VARIABLES[name][0] == "vector" else scalar)
        for k, snap in enumerate(state.snapshots)
        for name, values in snap.fields.items()
    ]
    arrays += [(k, "momentum", snap.momentum, (ps.dim,)) for k, snap in enumerate(state.snapshots)]
    for index, name, values, shape in arrays:
        if values.shape != shape or values.dtype != np.float64:
            raise ConfigError(
                f"run.restart: snapshot {index} in {snap_dir}: {name} is {values.shape} "
                f"{values.dtype}, this run's is {shape} float64"
            )
    steps = {key: len(values) for key, values in state.steps.items()}
    if set(steps.values()) - {int(state.clock["step"])}:
        raise ConfigError(
            f"run.restart: snapshot {state.index} in {snap_dir} holds {steps} step records "
            f"for {state.clock['step']} steps"
        )
    return state


@dataclass
class RunResult:
    """What `simulate` returns: the snapshots and step records, how the run ended (`status`:
    "completed" or "failed: <reason> at step k, t = ..."), its counters (`info`: n_steps,
    t_final, failed_step, failed_time, times) and its error measures (`errors`, measure_errors).
    `resumable`: the run stopped on a budget or was interrupted, and run.restart can continue it;
    `interrupted`: the signal that stopped it (SIGINT, SIGTERM), else 0; `notes`: what the user
    should read ("resumed from snapshot k at t = ...")."""

    buffer: SnapshotBuffer
    status: str
    info: dict
    errors: dict
    resumable: bool = False
    notes: list = field(default_factory=list)
    interrupted: int = 0


def measure_errors(scene, buffer, completed=True):
    """The scene's error measures and the relative energy change at the last snapshot.

    For a run that did not reach t_end they are not the run's result: each is NaN, and the
    values at the last snapshot are kept as `<name>_at_failure`, taken at `t_at_failure`."""
    last = len(buffer.times) - 1
    if last < 0:
        return {}
    fields = {name: values[last] for name, values in buffer.fields.items()}
    errors = dict(scene.errors(fields, buffer.times[last]))
    errors["energy_error"] = abs(buffer.energy[last] - buffer.energy[0]) / abs(buffer.energy[0])
    if completed:
        return errors
    return {
        **{key: float("nan") for key in errors},
        **{f"{key}_at_failure": value for key, value in errors.items()},
        "t_at_failure": buffer.times[last],
    }


def simulate(setup, progress=True, out_dir=None, restart=False):
    """Advance to t_end; returns a RunResult.  Never raises on numerical failure.

    With `out_dir`, every snapshot is also written as it is taken (sphflow.io.snapshots);
    `restart` continues from the last of them, after restart_state's checks (ConfigError).
    """
    cfg, hydro = setup.cfg, setup.hydro
    if cfg.run.threads > 0:
        numba.set_num_threads(min(int(cfg.run.threads), numba.config.NUMBA_NUM_THREADS))
    buffer = SnapshotBuffer(hydro.p.dim, setup.scene.MEASURES)
    scene = setup.scene
    snap_dir = snapshots.snapshot_dir(out_dir) if out_dir else None
    t, step, status = 0.0, 0, "completed"
    info = {"failed_step": -1, "failed_time": float("nan")}
    t_end, snap_dt = setup.t_end, setup.snapshot_dt
    next_snap = snap_dt
    clock = {"wall": 0.0, "cpu": 0.0, "pairs": 0, "compile_cpu": 0.0, "compile_wall": 0.0}
    state = restart_state(setup, snap_dir) if (restart and snap_dir) else None
    notes = []
    if state is not None:
        for note in state.notes:
            warnings.warn(note, ConfigWarning, stacklevel=2)
        notes.append(f"resumed from snapshot {state.index} at t = {state.time:.6g}")
        clock = _resume(setup, buffer, state)
        t, step, next_snap = clock["t"], clock["step"], clock["next_snap"]
        hydro.pair_count = clock["pairs"]
    start = wallclock.perf_counter() - clock["wall"]
    cpu_start = wallclock.process_time() - clock["cpu"]
    compiling = CompileClock()  # numba compiles and cache loads, kept out of the rates
    compile_before = (clock.get("compile_cpu", 0.0), clock.get("compile_wall", 0.0))

    def snapshot(t):
        fields = _fields(hydro)
        energy, momentum, measures = hydro.total_energy(), hydro.momentum(), scene.measures(fields, t)
        buffer.add_snapshot(t, fields, energy, momentum, measures)
        if snap_dir:
            state = {
                "t": t,
                "step": step,
                "next_snap": min(next_snap + snap_dt, t_end) if t > 0 else snap_dt,
                "pairs": int(hydro.pair_count),
                "wall": wallclock.perf_counter() - start,
                "cpu": wallclock.process_time() - cpu_start,
                "compile_cpu": compile_before[0] + compiling.cpu_s,
                "compile_wall": compile_before[1] + compiling.wall_s,
            }
            index = len(buffer.times) - 1
            with writing(snapshots.snapshot_path(snap_dir, index), out_dir):
                snapshots.write_snapshot(
                    snap_dir,
                    index,
                    t,
                    fields,
                    energy,
                    momentum,
                    measures,
                    hydro.p,
                    state,
                    buffer.steps,
                    setup.config_json,
                )

    # plain numbers: OmegaConf attribute access costs microseconds, too much per step
    dt_min, max_steps = float(cfg.run.dt_min), int(cfg.run.max_steps)
    limit = None if cfg.run.wall_time_limit_s is None else float(cfg.run.wall_time_limit_s)
    bar = tqdm(
        total=t_end,
        disable=None if (progress and cfg.run.progress) else True,
        delay=2.0,
        unit="t",
        bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}]",
    )
    resumable, interrupted = False, 0
    with _Interrupts() as interrupts, compiling:
        try:
            if state is None:
                _attempt(hydro.start, 0, 0.0)
                _attempt(lambda: _check_state(hydro), 0, 0.0)
                snapshot(0.0)
            else:
                hydro.scheme.resume(hydro)
                bar.update(t)
            while t < t_end * (1 - 1e-12):
                if interrupts.received:
                    raise Interrupted(interrupts.received)
                dt = hydro.timestep()
                if not dt >= dt_min:
                    raise _Stopped(f"time step collapsed (dt = {dt:.3g} < run.dt_min = {dt_min:.3g})", step, t)
                dt = min(dt, next_snap - t, t_end - t)
                _attempt(lambda: hydro.step(dt), step + 1, t + dt)  # noqa: B023  called at once
                t += dt
                step += 1
                # recorded before the check: the step dimension holds every step taken, the failing one too
                buffer.add_step(step_time=t, dt=dt, **hydro.scheme.diagnostics())
                _attempt(lambda: _check_state(hydro), step, t)
                bar.update(dt)
                if t >= next_snap * (1 - 1e-12) or t >= t_end * (1 - 1e-12):
                    snapshot(t)
                    next_snap = min(next_snap + snap_dt, t_end)
                if t >= t_end * (1 - 1e-12):
                    break
                if step >= max_steps:
                    raise _Stopped(f"run.max_steps = {max_steps} reached", step, t, budget=True)
                if limit is not None and wallclock.perf_counter() - start > limit:
                    raise _Stopped(f"wall-time budget {limit} s exceeded", step, t, budget=True)
        except _Stopped as stop:
            status, resumable = stop.status, stop.budget
            info = {"failed_step": stop.step, "failed_time": stop.t}
        except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM (Interrupted): data, like a failure
            interrupted = getattr(stop, "signum", signal.SIGINT)
            status = f"interrupted at step {step}, t = {t:.6g} ({signal.Signals(interrupted).name})"
            info, resumable = {"failed_step": step, "failed_time": t}, True
        finally:
            bar.close()
    info.update(
        n_steps=step,
        t_final=t,
        wall_time_s=wallclock.perf_counter() - start,
        cpu_time_s=wallclock.process_time() - cpu_start,
        pair_interactions=int(hydro.pair_count),
        compile_time_s=compile_before[0] + compiling.cpu_s,
        compile_wall_s=compile_before[1] + compiling.wall_s,
    )
    return RunResult(
        buffer, status, info, measure_errors(scene, buffer, status == "completed"), resumable, notes, interrupted
    )


def dataset_path(cfg, out_dir):
    """run.nc, or run.zarr with output.format=zarr."""
    name = cfg.output.filename
    if cfg.output.format == "zarr" and name.endswith(".nc"):
        name = name[:-3] + ".zarr"
    return os.path.join(out_dir, name)


def run_experiment(cfg, out_dir):
    """Build, simulate, measure and write run.nc (+ the scene's picture) into out_dir, holding
    the folder's lock (folder_lock) from the first file to the last."""
    setup = build(cfg)
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"cannot make the run folder {out_dir}: {err.strerror}") from None
    with folder_lock(out_dir):
        path = dataset_path(cfg, out_dir)
        done = prepare_folder(out_dir, path, bool(cfg.run.restart))
        if done is not None:
            return {"dataset": path, "picture": None, "attrs": done[0], "notes": [done[1]], "interrupted": 0}
        result = simulate(setup, out_dir=out_dir, restart=bool(cfg.run.restart))
        return _write_run(cfg, setup, result, out_dir)


def _write_run(cfg, setup, result, out_dir):
    """run.nc (or run.zarr) and the picture of a simulated run; the snapshots go unless kept."""
    buffer, info = result.buffer, result.info
    attrs = {
        "title": f"sphflow {setup.scene.name} with {setup.scheme.name}",
        "sphflow_version": __version__,
        "scheme": setup.scheme.name,
        "kernel": setup.kernel.name,
        "eos": setup.eos.name,
        "materials_json": setup.eos.describe(),
        "scene": setup.scene.name,
        "dim": setup.scene.dim,
        "n_particles": setup.hydro.p.n,
        "status": result.status,
        "unit_system": setup.eos.unit_system,
        "config_json": setup.config_json,
        **({"warnings": "; ".join(setup.notes)} if setup.notes else {}),
        **info,
        **result.errors,
    }
    last = len(buffer.times) - 1
    attrs["start"] = setup.scene.start_mode()
    intended = setup.start_pressure
    # a scene that measures its own start (scenes.bodies: impact, plate_impact) keeps its value
    if last >= 0 and intended is not None and np.abs(intended).max() > 0 and "start_pressure_error" not in attrs:
        # how far the start is from the intended pressure, on the scheme's own volumes (t = 0);
        # relative where the intended pressure is not 0 (a body in vacuum: p = 0 at its surface)
        scale = np.maximum(np.abs(intended), 1e-12 * np.abs(intended).max())
        attrs["start_pressure_error"] = float((np.abs(buffer.fields["pressure"][0] - intended) / scale).max())
    steps = max(info["n_steps"], 1)
    # the rates leave out numba's compiling and cache loading (compile_time_s, compile_wall_s)
    cpu, wall = info["cpu_time_s"] - info["compile_time_s"], info["wall_time_s"] - info["compile_wall_s"]
    attrs["particle_steps_per_cpu_s"] = setup.hydro.p.n * steps / max(cpu, 1e-9)
    attrs["particle_steps_per_wall_s"] = setup.hydro.p.n * steps / max(wall, 1e-9)
    ps = setup.hydro.p
    parts = buffer.to_parts(ps.in_label_order("m"), attrs, ps.in_label_order("material"), setup.eos.names)
    path = dataset_path(cfg, out_dir)
    with writing(path, out_dir):
        write_dataset(parts, path, cfg.output.format)
    if not cfg.output.keep_snapshots and not result.resumable:
        shutil.rmtree(snapshots.snapshot_dir(out_dir), ignore_errors=True)  # run.nc holds them all
    picture = None
    if cfg.output.plot and last >= 0:
        picture = os.path.join(out_dir, setup.scene.picture)
        with writing(picture, None):
            setup.scene.plot(parts.to_xarray(), picture)
    return {
        "dataset": path,
        "picture": picture,
        "attrs": attrs,
        "notes": result.notes,
        "interrupted": result.interrupted,
    }


def write_refusal(cfg, out_dir, reason):
    """A run.nc without particle data whose status says why the config was refused (sweeps);
    a dataset already there (a restart refused in the folder of a run) is left as it is."""
    os.makedirs(out_dir, exist_ok=True)
    names = {g: (cfg[g].name if cfg.get(g) is not None else "none") for g in ("scheme", "kernel", "eos", "scene")}
    attrs = {
        "status": f"refused: {reason}",
        "sphflow_version": __version__,
        **names,
        "n_steps": 0,
        "config_json": resolved_json(cfg),
    }
    parts = DatasetParts({}, (), attrs)
    try:
        checks.check_output(cfg)
        path = dataset_path(cfg, out_dir)
    except ConfigError:  # the refusal may be of output.filename itself
        path = os.path.join(out_dir, "run.zarr" if cfg.output.format == "zarr" else "run.nc")
    if os.path.exists(path):
        return path
    with writing(path, None):
        write_dataset(parts, path, cfg.output.format)
    return path
