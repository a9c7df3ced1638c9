"""The run dataset: variables, units and attributes (one labelled xarray Dataset per run).

Units are the scene's code units, written as dimension symbols (L length, M mass, T time)
in each variable's `units`; the `unit_system` attribute says what they are for the scene.
A run builds its dataset as plain parts (`DatasetParts`) and writes run.nc from them with
netCDF4; xarray is imported only where a Dataset is wanted (a picture, a Zarr store).
"""

import json
import os
import secrets
from typing import NamedTuple

import numpy as np

AXES = ("x", "y", "z")

# name -> (dims after time/particle/axis, long_name, units)
PARTICLE_VARIABLES = {
    "position": ("vector", "particle position", "L"),
    "velocity": ("vector", "particle velocity", "L T-1"),
    "density": ("scalar", "density m_i / V_i", "M L-d"),
    "mass_density": ("scalar", "mass density sum_j m_j W(r_ij, h_i), the standard SPH estimate", "M L-d"),
    "pressure": ("scalar", "pressure from the equation of state", "M L-(d-2) T-2"),
    "internal_energy": ("scalar", "specific internal energy u", "L2 T-2"),
    "volume": ("scalar", "particle volume V_i = Z_i / y_i", "L^d"),
    "smoothing_length": ("scalar", "smoothing length h (kernel support 2h)", "L"),
    "sound_speed": ("scalar", "sound speed", "L T-1"),
}


def _dim_tuple(dims):
    """A variable's dimensions as a tuple (xarray's shorthand: one name as a string)."""
    return (dims,) if isinstance(dims, str) else tuple(dims)


class DatasetParts(NamedTuple):
    """A dataset as plain parts: `variables` name -> (dims, values, attrs), the dimension
    coordinates first; `coords` their names; `attrs` the global attributes.  run.nc is written
    from these without importing xarray, which costs a small run 0.7 CPU-s (xarray, pandas, and
    dask, which xarray imports to probe array types: issue 18)."""

    variables: dict
    coords: tuple
    attrs: dict

    def sizes(self):
        """{dimension: length}, in the order the variables first use them."""
        out = {}
        for dims, values, _ in self.variables.values():
            for dim, size in zip(_dim_tuple(dims), np.shape(values)):
                out.setdefault(dim, size)
        return out

    def to_xarray(self):
        """The same dataset as an xarray Dataset."""
        import xarray as xr

        coords = {name: self.variables[name] for name in self.coords}
        data = {name: v for name, v in self.variables.items() if name not in self.coords}
        return xr.Dataset(data, coords=coords, attrs=dict(self.attrs))


class SnapshotBuffer:
    """Collects snapshots and per-step records of a run in memory."""

    def __init__(self, dim, measure_meta=None):
        self.dim = dim
        self.measure_meta = measure_meta or {}
        self.measures = {name: [] for name in self.measure_meta}
        self.times = []
        self.fields = {name: [] for name in PARTICLE_VARIABLES}
        self.energy = []
        self.momentum = []
        self.steps = {"step_time": [], "dt": []}

    def add_snapshot(self, t, fields, energy, momentum, measures=None):
        for name in self.measure_meta:
            self.measures[name].append(float((measures or {}).get(name, np.nan)))
        self.times.append(float(t))
        for name in PARTICLE_VARIABLES:
            self.fields[name].append(np.array(fields[name], copy=True))
        self.energy.append(float(energy))
        self.momentum.append(np.array(momentum, dtype=np.float64))

    def add_step(self, **values):
        for key, value in values.items():
            self.steps.setdefault(key, []).append(value)

    def to_parts(self, mass, attrs, material=None, material_names=None):
        """The run's dataset as DatasetParts; `material` (index per particle) with
        `material_names` its meanings."""
        n = mass.size
        coords = {
            "time": ("time", np.array(self.times), {"long_name": "simulation time", "units": "T"}),
            "particle": ("particle", np.arange(n), {"long_name": "particle label"}),
            "axis": ("axis", np.array(AXES[: self.dim]), {"long_name": "coordinate axis"}),
        }
        data = {}
        for name, (kind, long_name, units) in PARTICLE_VARIABLES.items():
            dims = ("time", "particle", "axis") if kind == "vector" else ("time", "particle")
            values = (
                np.stack(self.fields[name])
                if self.times
                else np.zeros((0, n) + ((self.dim,) if kind == "vector" else ()))
            )
            data[name] = (dims, values, {"long_name": long_name, "units": units})
        data["mass"] = ("particle", mass, {"long_name": "particle mass", "units": "M"})
        if material is not None:
            names = list(material_names or [])
            data["material"] = (
                "particle",
                np.asarray(material, dtype=np.int32),
                {
                    "long_name": "material index (the materials' parameters: attribute materials_json)",
                    "units": "1",
                    "flag_values": np.arange(len(names), dtype=np.int32),
                    "flag_meanings": " ".join(names),
                },
            )
        data["energy_total"] = (
            "time",
            np.array(self.energy),
            {"long_name": "total energy sum(U + m v^2 / 2)", "units": "M L2 T-2"},
        )
        data["momentum"] = (
            ("time", "axis"),
            np.array(self.momentum).reshape(len(self.times), self.dim),
            {"long_name": "total momentum sum(m v)", "units": "M L T-1"},
        )
        for name, (long_name, units) in self.measure_meta.items():
            data[name] = ("time", np.array(self.measures[name]), {"long_name": long_name, "units": units})
        step_meta = {
            "step_time": ("time at the end of the step", "T"),
            "dt": ("time step", "T"),
            "solver_time_s": ("wall time of the volume solve", "s"),  # measured, not simulated
        }
        for key, values in self.steps.items():
            long_name, units = step_meta.get(key, (key.replace("_", " "), "1"))
            data[key] = ("step", np.asarray(values), {"long_name": long_name, "units": units})
        return DatasetParts({**coords, **data}, tuple(coords), _netcdf_attrs(attrs))


def _netcdf_attrs(attrs):
    """netCDF attributes hold numbers and strings only: encode the rest."""
    out = {}
    for key, value in attrs.items():
        if isinstance(value, bool):
            out[key] = int(value)
        elif isinstance(value, (int, float, str, np.integer, np.floating)):
            out[key] = value
        elif value is None:
            out[key] = "none"
        else:
            out[key] = json.dumps(value)
    return out


def read_attrs(path):
    """The global attributes of a run's dataset (run.nc or run.zarr) without reading its data;
    None when there is none or it cannot be read."""
    if not os.path.exists(path):
        return None
    try:
        if os.path.isdir(path):
            import xarray as xr

            with xr.open_zarr(path) as ds:
                return dict(ds.attrs)
        import netCDF4

        with netCDF4.Dataset(path) as nc:
            return {key: nc.getncattr(key) for key in nc.ncattrs()}
    except Exception:  # truncated, foreign, half a store: no record to go by
        return None


def temporary_path(path):
    """A temporary name beside `path`, unique to this writer (process id and a random part), so
    that two writers never share one; it ends in .tmp, so no reader's pattern matches it."""
    return f"{path}.{os.getpid()}-{secrets.token_hex(4)}.tmp"


def _to_netcdf4(parts, path):
    """`parts` (DatasetParts) as a netCDF-4 file written with netCDF4 directly, as xarray would
    write it for these variables (numbers, strings, booleans as int8 with dtype "bool"; no
    _FillValue; a dimension of length 0 unlimited): xarray's own writer imports dask and
    distributed for its write lock when they are installed (issue 18)."""
    import netCDF4

    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        for dim, size in parts.sizes().items():
            nc.createDimension(dim, size if size > 0 else None)
        for name, (dims, values, attrs) in parts.variables.items():
            values, attrs = np.asarray(values), dict(attrs)
            dims = _dim_tuple(dims)
            if values.dtype.kind in "UO":
                values, dtype = values.astype(object), str
            elif values.dtype.kind == "b":
                values, dtype = values.astype(np.int8), np.int8
                attrs["dtype"] = "bool"
            else:
                dtype = values.dtype
            out = nc.createVariable(name, dtype, dims, fill_value=False)
            if values.size:
                out[...] = values
            out.setncatts(attrs)
        nc.setncatts(dict(parts.attrs))


def write_netcdf(parts, path):
    """Write `parts` (DatasetParts) atomically: a crash mid-write never leaves a corrupt run.nc behind."""
    tmp = temporary_path(path)
    try:
        _to_netcdf4(parts, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_zarr(parts, path):
    """Write `parts` (DatasetParts) as a Zarr store atomically: into a temporary directory, then
    renamed into place (an older store is first renamed aside, so that `path` never holds half
    of one)."""
    import shutil
    import warnings

    tmp, old = temporary_path(path), temporary_path(path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # zarr v3: consolidated-metadata notice
            parts.to_xarray().to_zarr(tmp, mode="w", consolidated=True)
        if os.path.exists(path):
            os.replace(path, old)
        os.replace(tmp, path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.rmtree(old, ignore_errors=True)


def write_dataset(parts, path, fmt):
    """`parts` (DatasetParts) in `output.format`: netcdf (run.nc) or zarr (run.zarr, for long or
    large runs, read lazily)."""
    if fmt == "zarr":
        write_zarr(parts, path)
    else:
        write_netcdf(parts, path)
