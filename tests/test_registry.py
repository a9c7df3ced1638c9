"""Every registered plug-in has its config file, composes, and runs: a new one is tested on arrival."""
import os

import numpy as np
import pytest

from sphflow.config import compose
from sphflow.registry import EOS, KERNELS, SCENES, SCHEMES, ConfigError
from sphflow.run import build, simulate

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REGISTRIES = (SCHEMES, KERNELS, EOS, SCENES)
PLUGINS = [(reg.group, name) for reg in REGISTRIES for name in reg.names()]


@pytest.mark.parametrize("group, name", PLUGINS)
def test_plugin_has_a_config_file_that_composes(group, name):
    assert os.path.exists(os.path.join(ROOT, "conf", group, f"{name}.yaml"))
    cfg = compose([f"{group}={name}"])
    assert cfg[group].name == name


@pytest.mark.parametrize("scene", SCENES.names())
def test_scene_has_an_experiment(scene):
    assert os.path.exists(os.path.join(ROOT, "conf", "experiment", f"{scene}.yaml"))
    assert compose([f"+experiment={scene}"]).scene.name == scene


@pytest.mark.parametrize("scene", SCENES.names())
@pytest.mark.parametrize("scheme", SCHEMES.names())
def test_every_scheme_runs_every_scene_a_few_steps(scheme, scene):
    """Five steps of every scheme on every scene it accepts: either they run (finite, momentum
    conserved) or the run stops with a recorded failure -- never an exception."""
    try:
        setup = build(compose([f"+experiment={scene}", f"scheme={scheme}", "run.max_steps=5"]))
    except ConfigError as refusal:
        pytest.skip(f"{scheme} refuses {scene}: {refusal}")
    buffer, status, info = simulate(setup, progress=False)
    assert status.startswith("failed: "), status          # max_steps ends it, or a failure does
    if status.startswith("failed: run.max_steps = 5"):
        hydro = setup.hydro
        assert info["n_steps"] == 5
        assert np.isfinite(hydro.p.x).all() and (hydro.p.u_tot > 0).all()
        p0 = buffer.momentum[0]
        assert np.abs(hydro.momentum() - p0).max() < 1e-12 * max(1.0, np.abs(hydro.p.m[:, None] * hydro.p.v).sum())
    else:
        assert info["failed_step"] >= 0 and "at step" in status


@pytest.mark.parametrize("name", KERNELS.names())
def test_every_kernel_runs_sod(name):
    setup = build(compose(["+experiment=sod", f"kernel={name}", "scene.n_left=100", "run.t_end=0.02"]))
    setup.hydro.start()
    assert np.isfinite(setup.hydro.p.acc).all()


@pytest.mark.parametrize("scene", SCENES.names())
def test_every_scene_writes_its_picture_and_error_measures(scene, tmp_path):
    """Three steps of each experiment through run_experiment: the picture beside run.nc, and
    the scene's error measures of the last snapshot stored as the dataset's attributes.  Three
    steps end before the first snapshot interval, so the last snapshot is t = 0: this also holds
    every scene's error measures to work at t = 0 (noh and sedov divided by t there)."""
    import xarray as xr

    from sphflow.run import run_experiment

    cfg = compose([f"+experiment={scene}", "run.max_steps=3", "run.threads=1"])
    out = run_experiment(cfg, str(tmp_path))
    scene_obj = build(cfg).scene
    assert os.path.basename(out["picture"]) == scene_obj.picture
    assert os.path.getsize(out["picture"]) > 10_000
    with xr.open_dataset(out["dataset"]) as ds:
        fields = {name: ds[name].isel(time=-1).values for name in ds.data_vars
                  if ds[name].dims[:2] == ("time", "particle")}
        errors = scene_obj.errors(fields, float(ds.time[-1]))
        assert errors, f"scene {scene} has no error measures"
        for name, value in errors.items():
            assert ds.attrs[name] == pytest.approx(value, nan_ok=True), name
