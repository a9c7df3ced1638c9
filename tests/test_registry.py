"""Every registered plug-in has its config file, composes, and runs: a new one is tested on arrival."""

import functools
import math
import os
import re

import numba
import numpy as np
import pytest

from sphflow.config import compose
from sphflow.engine.kernels import lattice_sum
from sphflow.registry import EOS, KERNELS, SCENES, SCHEMES, SOLVERS, SURFACES, ConfigError
from sphflow.run import build, simulate

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REGISTRIES = (SCHEMES, KERNELS, EOS, SCENES, SOLVERS, SURFACES)
PLUGINS = [(reg.group, name) for reg in REGISTRIES for name in reg.names()]


@pytest.fixture(autouse=True)
def restore_threads():
    """run.threads=1 (one thread is the faster on this shared 2-core box) sets numba's thread
    count for the process: give the next test file numba's default back."""
    yield
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


@pytest.mark.parametrize("group, name", PLUGINS)
def test_plugin_has_a_config_file_that_composes(group, name):
    assert os.path.exists(os.path.join(ROOT, "conf", group, f"{name}.yaml"))
    cfg = compose([f"{group}={name}"])
    assert cfg[group].name == name


@pytest.mark.parametrize("registry", REGISTRIES, ids=[reg.group for reg in REGISTRIES])
def test_every_config_file_is_a_registered_plugin(registry):
    files = {f[:-5] for f in os.listdir(os.path.join(ROOT, "conf", registry.group)) if f.endswith(".yaml")}
    assert files == set(registry.names())


@pytest.mark.parametrize("scene", SCENES.names())
def test_scene_has_an_experiment(scene):
    assert os.path.exists(os.path.join(ROOT, "conf", "experiment", f"{scene}.yaml"))
    assert compose([f"+experiment={scene}"]).scene.name == scene


# (scheme, scene) pairs refused at build, with the start of the ConfigError's message
REFUSED = {
    ("disph", "impact"): "scheme disph is defined for an ideal gas",  # Tillotson granite
    ("disph", "surface_block"): "scheme disph is defined for an ideal gas",  # stiffened gas
    ("disph", "material_tube"): "scheme disph is defined for an ideal gas",  # stiffened water
    ("disph", "material_contact"): "scheme disph is defined for an ideal gas",  # stiffened water
    ("zsph", "impact"): "scheme zsph uses y = p^alpha, which needs p > 0",  # starts at p = 0
    ("zsph", "surface_block"): "scheme zsph uses y = p^alpha, which needs p > 0",
    ("disph", "plate_impact"): "scheme disph is defined for an ideal gas",  # Tillotson granite
    ("zsph", "plate_impact"): "scheme zsph uses y = p^alpha, which needs p > 0",  # starts at p = 0
    ("disph", "elliptical_drop"): "scheme disph is defined for an ideal gas",  # stiffened liquid
    ("zsph", "elliptical_drop"): "scheme zsph uses y = p^alpha, which needs p > 0",
}
# pairs that build but stop within five steps: (start of the status, failed step), measured
FAILING = {
    # A V = 1 without a surface treatment has V < 0 at the disc's free edge (open box)
    ("vsph", "noh"): ("failed: V <= 0 (min V / mean V = -0.238, solver cg) at step 0,", 0),
    # ssph's kernel sums put the block's corners at 0.64 rho0: the stiffened gas (no p_min)
    # is at -1.9 GPa there, and the corners' u runs out by step 4
    ("ssph", "surface_block"): ("failed: internal energy <= 0 at step 4,", 4),
    # zsph's first Z is p(m / dx^d, u)^alpha V from the lattice, but the contact's masses are
    # rho V (V = 1 / sum W, 1% below dx^d with Wendland C2): the water's guess is 1% stretched,
    # p < 0 there (rho c^2 / p0 = 2.6e4), and the first Newton correction meets NaN
    ("zsph", "material_contact"): (
        "failed: Z correction (newton, alpha = 0.5) diverged: residual inf after 0 iterations at step 0,",
        0,
    ),
}


def test_the_expected_failures_name_registered_plug_ins():
    for scheme, scene in list(REFUSED) + list(FAILING):
        assert scheme in SCHEMES and scene in SCENES, (scheme, scene)


@pytest.mark.parametrize("scene", SCENES.names())
@pytest.mark.parametrize("scheme", SCHEMES.names())
def test_every_scheme_runs_every_scene_a_few_steps(scheme, scene):
    """Five steps of every scheme on every scene: the pairs in REFUSED are refused, those in
    FAILING stop with their recorded failure, and every other pair reaches run.max_steps with
    a finite state, u > 0 and momentum conserved -- never an exception."""
    cfg = compose([f"+experiment={scene}", f"scheme={scheme}", "run.max_steps=5", "run.threads=1"])
    if (scheme, scene) in REFUSED:
        with pytest.raises(ConfigError) as refusal:
            build(cfg)
        assert str(refusal.value).startswith(REFUSED[scheme, scene])
        return
    setup = build(cfg)
    result = simulate(setup, progress=False)
    buffer, status, info = result.buffer, result.status, result.info
    if (scheme, scene) in FAILING:
        prefix, step = FAILING[scheme, scene]
        assert status.startswith(prefix), status
        assert info["failed_step"] == step
        return
    assert status.startswith("failed: run.max_steps = 5 reached"), status
    hydro = setup.hydro
    assert info["n_steps"] == 5
    assert np.isfinite(hydro.p.x).all() and (hydro.p.u_tot > 0).all()
    p0 = buffer.momentum[0]
    # round-off of antisymmetric pair sums: each step adds at most ~eps per pair term of each
    # particle, so the bound is steps x pairs per particle x eps of the momentum scale (with a
    # factor 2 for the pair's two ends); measured at most 8.8e-15 of the scale (impact, ssph,
    # 2D: the bound there is ~2e-14), khi 2.7e-15
    pairs = info["pair_interactions"] / (hydro.p.n * info["n_steps"])
    bound = 2.0 * info["n_steps"] * pairs * np.finfo(float).eps
    assert np.abs(hydro.momentum() - p0).max() < bound * max(1.0, np.abs(hydro.p.m[:, None] * hydro.p.v).sum())


# uniform periodic lattices at rest: the Sod tube with both states (1, 0, 1), the Sedov box
# without its blast (1e-30 is lost in u's round-off: u is uniform to the bit); lattice spacing
UNIFORM = {
    1: (["+experiment=sod", "scene.n_left=100", "scene.right=[1.0,0.0,1.0]"], 1.0 / 100),
    2: (["+experiment=sedov", "scene.energy=1e-30", "scene.p0=1.0", "scene.n_per_side=16"], 1.0 / 16),
    3: (["+experiment=sedov", "scene.dim=3", "scene.energy=1e-30", "scene.p0=1.0", "scene.n_per_side=10"], 1.0 / 10),
}
# round-off bounds, 3x the largest measured over the kernels: max |acc| / (p / (rho h)) (1D 1.3e-13,
# 2D 6.4e-16, 3D 3.2e-15: it goes with eps L / dx, and the 1D tube is 200 spacings long) and
# max |rho / rho_lattice - 1| (1.1e-14, 4.4e-16, 2.4e-15)
ROUND_OFF = {1: (4e-13, 3e-14), 2: (2e-15, 1.5e-15), 3: (1e-14, 8e-15)}
# L1(rho) of Sod, n_left 100 at t = 0.02 (20 steps), 1.25 x the measured value
SOD_L1_AT_002 = {"m4": 1.0e-2, "wendland_c2": 3.8e-2, "wendland_c4": 3.0e-2}  # measured 8.16e-3, 3.05e-2, 2.44e-2


@pytest.mark.parametrize("dim", sorted(UNIFORM))
@pytest.mark.parametrize("name", KERNELS.names())
def test_every_kernel_keeps_a_uniform_lattice_at_rest(name, dim):
    """Start-up forces on a uniform periodic lattice at rest vanish to round-off, and the engine's
    density (neighbour search, periodic images, h iteration) is the lattice's kernel sum at its h."""
    overrides, dx = UNIFORM[dim]
    hydro = build(compose(overrides + [f"kernel={name}", "run.threads=1"])).hydro
    hydro.start()
    ps = hydro.p
    acc_bound, rho_bound = ROUND_OFF[dim]
    assert np.abs(ps.acc).max() < acc_bound * ps.p.max() / (ps.rho.min() * ps.h.min())
    rho_lattice = ps.m / dx**dim * lattice_sum(hydro.params.kernel_id, dim, ps.h[0] / dx)
    assert np.abs(ps.rho / rho_lattice - 1.0).max() < rho_bound


@pytest.mark.parametrize("name", KERNELS.names())
def test_every_kernel_runs_sod(name):
    setup = build(compose(["+experiment=sod", f"kernel={name}", "scene.n_left=100", "run.t_end=0.02", "run.threads=1"]))
    result = simulate(setup, progress=False)
    buffer, status = result.buffer, result.status
    assert status == "completed" and buffer.times[-1] == pytest.approx(0.02)
    fields = {key: values[-1] for key, values in buffer.fields.items()}
    assert setup.scene.errors(fields, buffer.times[-1])["l1_density"] < SOD_L1_AT_002[name]


# max |v| / c_s after three steps of the block at rest (measured: none 0.147, the uncorrected
# surface volumes start the block breathing; offset 0.027; harmonic 1.26e-3; evolved 1.54e-3), 2x
SURFACE_SPEED = {"none": 0.3, "offset": 0.055, "harmonic": 2.5e-3, "evolved": 3.1e-3}
# |V - V_cg| / max V_cg after three steps: the bar for the converged solvers is agreement
# within their tol = 1e-8 (measured at most 5e-13: each stops at max |A V - b| <= 1e-8 from a warm
# start, most far below it); evolve integrates V and stops after its sweeps (measured 6.9e-10), 3x
SOLVER_VOLUME = {"evolve": 2e-9}


def block(group, name):
    setup = build(compose(["+experiment=surface_block", f"{group}={name}", "run.max_steps=3", "run.threads=1"]))
    result = simulate(setup, progress=False)
    status = result.status
    assert status.startswith("failed: run.max_steps = 3 reached"), status
    assert getattr(setup.hydro.scheme, group).name == name  # the treatment / solver asked for
    assert (setup.hydro.p.vol > 0).all() and np.isfinite(setup.hydro.p.x).all()
    return setup


@pytest.mark.parametrize("name", SURFACES.names())
def test_every_surface_treatment_runs_the_block(name):
    setup = block("surface", name)
    assert setup.hydro.scheme.diagnostics()["solver_converged"] == 1
    speed = np.sqrt((setup.hydro.p.v**2).sum(axis=1)).max() / setup.scene.cs0
    assert speed < SURFACE_SPEED[name]


@pytest.mark.parametrize("name", SOLVERS.names())
def test_every_volume_solver_runs_the_block(name):
    setup = block("solver", name)
    if not getattr(setup.hydro.scheme.solver, "integrates_volume", False):
        assert setup.hydro.scheme.diagnostics()["solver_converged"] == 1
    if name == "cg":
        return  # the reference itself
    reference = cg_block_volumes()
    volume = setup.hydro.p.in_label_order("vol")
    assert np.abs(volume - reference).max() < SOLVER_VOLUME.get(name, 1e-8) * reference.max()


@functools.lru_cache(maxsize=None)
def cg_block_volumes():
    return block("solver", "cg").hydro.p.in_label_order("vol")


# error measures that are NaN at t = 0 by design: no shock yet (noh, sedov divide by the exact
# radius t / 3 or R(t) = 0; sedov's L1 is over r < R), and khi's growth rate is a fit over
# the window [0.5, 1.0]
NAN_AT_T0 = {
    "noh": {
        "post_shock_density",
        "post_shock_density_error",
        "central_density_ratio",
        "shock_radius",
        "shock_radius_error",
    },
    "sedov": {
        "shock_radius_error",
        "shock_radius_own_error",
        "shock_radius_sampled",
        "shock_radius_sampled_error",
        "l1_density",
    },
    "khi": {"growth_rate"},
    "plate_impact": {"plateau_pressure_error", "spall_position"},  # no plateau, no gap yet
}


def readme_error_measures(scene):
    """The names in the last column of the README's scene table, row `scene`."""
    with open(os.path.join(ROOT, "README.md")) as f:
        rows = [line for line in f if line.startswith(f"| `{scene}` (")]
    assert len(rows) == 1, f"README.md's scene table has {len(rows)} rows for {scene}"
    return set(re.findall(r"`([a-z0-9_]+)`", rows[0].rstrip().rstrip("|").rsplit(" | ", 1)[1]))


@pytest.mark.parametrize("scene", SCENES.names())
def test_every_scene_writes_its_picture_and_error_measures(scene, tmp_path):
    """Three steps of each experiment through run_experiment: the picture beside run.nc, and
    the scene's error measures of the last snapshot stored as the dataset's attributes (as
    `<name>_at_failure`, the run stopped before t_end: `<name>` itself is NaN).  Three steps end
    before the first snapshot interval, so the last snapshot is t = 0: this also holds every
    scene's error measures to work at t = 0 -- finite, except those in NAN_AT_T0."""
    import xarray as xr

    from sphflow.run import run_experiment

    cfg = compose([f"+experiment={scene}", "run.max_steps=3", "run.threads=1"])
    out = run_experiment(cfg, str(tmp_path))
    scene_obj = build(cfg).scene
    assert os.path.basename(out["picture"]) == scene_obj.picture
    assert os.path.getsize(out["picture"]) > 10_000
    with xr.open_dataset(out["dataset"]) as ds:
        assert float(ds.time[-1]) == 0.0
        fields = {
            name: ds[name].isel(time=-1).values for name in ds.data_vars if ds[name].dims[:2] == ("time", "particle")
        }
        errors = scene_obj.errors(fields, 0.0)
        assert errors, f"scene {scene} has no error measures"
        listed = readme_error_measures(scene)
        assert set(errors) == listed, (
            f"README.md scene table, {scene}: missing {sorted(set(errors) - listed)}, not measured {sorted(listed - set(errors))}"
        )
        undefined = NAN_AT_T0.get(scene, set())
        assert undefined <= set(errors)
        assert ds.attrs["t_at_failure"] == 0.0
        for name, value in errors.items():
            assert math.isnan(ds.attrs[name]), name
            if name in undefined:
                assert math.isnan(value) and math.isnan(ds.attrs[f"{name}_at_failure"]), name
            else:
                assert math.isfinite(value), name
                assert ds.attrs[f"{name}_at_failure"] == pytest.approx(value), name
