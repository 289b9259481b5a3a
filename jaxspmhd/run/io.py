"""Run directory I/O: HDF5 snapshots (SWIFT/GADGET names, readable by swiftsimio),
diagnostics.csv and run.json (docs/formats.md). Every file is written to a temporary
name in the same directory and renamed, so a crash never leaves a half-written file."""

from __future__ import annotations

import csv
import json
import os
import re
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import jax.numpy as jnp
import numpy as np

from jaxspmhd._version import __version__
from jaxspmhd.core.errors import InputError
from jaxspmhd.core.state import Collisionless, Config, State

# Unit exponents (mass, length, time, current, temperature) of each field; mu0 = 1.
UNIT_EXPONENTS = {
    "Coordinates": (0, 1, 0, 0, 0),
    "Velocities": (0, 1, -1, 0, 0),
    "Masses": (1, 0, 0, 0, 0),
    "ParticleIDs": (0, 0, 0, 0, 0),
    "SmoothingLengths": (0, 1, 0, 0, 0),
    "Densities": (1, -3, 0, 0, 0),
    "InternalEnergies": (0, 2, -2, 0, 0),
    "Pressures": (1, -1, -2, 0, 0),
    "Accelerations": (0, 1, -2, 0, 0),
    "InternalEnergyRates": (0, 2, -3, 0, 0),
    "ViscosityParameters": (0, 0, 0, 0, 0),
    "ViscosityParameterRates": (0, 0, -1, 0, 0),
    "GradHTerms": (0, 0, 0, 0, 0),
    "SignalSpeeds": (0, 1, -1, 0, 0),
    # B in mu0 = 1 units has the dimension of sqrt(pressure); SWIFT's convention of
    # mass / (time^2 current) is used for the attribute so swiftsimio can read it.
    "MagneticFluxDensities": (1, 0, -2, -1, 0),
    "MagneticDivergences": (1, -1, -2, -1, 0),
    "MagneticVectorPotentials": (1, 1, -2, -1, 0),
}
# state field -> snapshot dataset
STATE_DATASETS = {
    "position": "Coordinates",
    "velocity": "Velocities",
    "mass": "Masses",
    "particle_id": "ParticleIDs",
    "smoothing_length": "SmoothingLengths",
    "density": "Densities",
    "internal_energy": "InternalEnergies",
    "acceleration": "Accelerations",
    "energy_rate": "InternalEnergyRates",
    "viscosity_alpha": "ViscosityParameters",
    "alpha_rate": "ViscosityParameterRates",
    "omega": "GradHTerms",
    "signal_speed": "SignalSpeeds",
    "magnetic": "MagneticVariables",
    "magnetic_rate": "MagneticVariableRates",
    "cleaning": "CleaningScalars",
    "cleaning_rate": "CleaningScalarRates",
    "magnetic_field": "MagneticFluxDensities",
    "magnetic_divergence": "MagneticDivergences",
}
# collisionless field -> PartType1 dataset
COLLISIONLESS_DATASETS = {
    "position": "Coordinates",
    "velocity": "Velocities",
    "mass": "Masses",
    "particle_id": "ParticleIDs",
    "acceleration": "Accelerations",
}
MAGNETIC_FIELDS = (
    "magnetic",
    "magnetic_rate",
    "cleaning",
    "cleaning_rate",
    "magnetic_field",
    "magnetic_divergence",
)
UNIT_NAMES = (
    "Unit mass in cgs (U_M)",
    "Unit length in cgs (U_L)",
    "Unit time in cgs (U_t)",
    "Unit current in cgs (U_I)",
    "Unit temperature in cgs (U_T)",
)
CGS_FACTOR = "Conversion factor to CGS (not including cosmological corrections)"
DEFAULT_UNITS = {
    "mass": 1.0,
    "length": 1.0,
    "time": 1.0,
    "current": 1.0,
    "temperature": 1.0,
}


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _attr_value(value: Any):
    if isinstance(value, (bool, int, float, str, np.ndarray, np.generic)):
        return value
    if isinstance(value, (list, tuple)):
        return np.asarray(value)
    return str(value)


def write_snapshot(
    path,
    state: State,
    config: Config,
    *,
    scheme: str,
    pressure,
    parameters: dict[str, Any],
    units: dict[str, float] | None = None,
    extra: dict[str, np.ndarray] | None = None,
    index: int = 0,
) -> Path:
    """Write ``state`` as an HDF5 snapshot (layout in docs/formats.md), atomically."""
    units = {**DEFAULT_UNITS, **(units or {})}
    unit_values = [units[k] for k in ("mass", "length", "time", "current", "temperature")]
    n = state.n_particles
    dark = state.collisionless
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        header = f.create_group("Header")
        n_dark = 0 if dark is None else dark.n_particles
        counts = np.array([n, n_dark, 0, 0, 0, 0, 0], dtype=np.uint64)
        header.attrs.update(
            {
                "Time": np.array([float(state.time)]),
                "BoxSize": np.asarray(config.box.size, dtype=np.float64),
                "NumPart_ThisFile": counts,
                "NumPart_Total": counts,
                "NumPart_Total_HighWord": np.zeros(7, dtype=np.uint64),
                "MassTable": np.zeros(7),
                "Redshift": np.array([0.0]),
                "Scale-factor": np.array([1.0]),
                "Dimension": np.array([3], dtype=np.int32),
                "NumFilesPerSnapshot": np.array([1], dtype=np.int32),
                "BoxLower": np.asarray(config.box.lower, dtype=np.float64),
                "Periodic": np.asarray(config.box.periodic, dtype=np.int8),
                "Step": int(state.step),
                "OutputIndex": int(index),
                "NextTimestep": float(state.dt),
                "Precision": str(np.asarray(state.position).dtype),
                # How yt (4.4) recognises the SWIFT layout; bytes, since yt decodes it.
                "Code": np.bytes_(b"SWIFT"),
                "Generator": f"jaxspmhd {__version__}",
            }
        )
        # The groups yt's and pynbody's SWIFT readers open: a non-cosmological run.
        f.create_group("Policy").attrs["cosmological integration"] = 0
        f.create_group("Cosmology").attrs["Cosmological run"] = 0
        f.create_group("SubgridScheme")
        for group in ("Units", "InternalCodeUnits"):
            g = f.create_group(group)
            for name, value in zip(UNIT_NAMES, unit_values, strict=True):
                g.attrs[name] = np.array([float(value)])
        constants = f.create_group("PhysicalConstants/InternalUnits")
        constants.attrs["vacuum_permeability"] = 1.0
        hydro = f.create_group("HydroScheme")
        hydro.attrs.update(
            {
                "Kernel function": config.kernel.name,
                "Kernel target N_ngb": float(
                    4.0 / 3.0 * np.pi * (config.kernel.support * config.h_fact) ** 3
                ),
                "Kernel support in units of SmoothingLengths": float(config.kernel.support),
                "h_fact": float(config.h_fact),
                "Scheme": scheme,
                "Equation of state": config.eos,
            }
        )
        params_group = f.create_group("Parameters")
        for key, value in sorted(parameters.items()):
            params_group.attrs[key] = _attr_value(value)
        # SWIFT's name for the periodicity (all or no axes), which yt reads.
        params_group.attrs["InitialConditions:periodic"] = int(all(config.box.periodic))
        part = f.create_group("PartType0")
        keys = [k for k in STATE_DATASETS if scheme != "hydro" or k not in MAGNETIC_FIELDS]
        fields = {STATE_DATASETS[k]: np.asarray(getattr(state, k)) for k in keys}
        fields["ParticleIDs"] = fields["ParticleIDs"].astype(np.uint64)
        fields["Pressures"] = np.asarray(pressure)
        fields.update(extra or {})
        _write_datasets(part, fields, unit_values)
        if dark is not None:
            dark_fields = {
                name: np.asarray(getattr(dark, key))
                for key, name in COLLISIONLESS_DATASETS.items()
            }
            dark_fields["ParticleIDs"] = dark_fields["ParticleIDs"].astype(np.uint64)
            _write_datasets(f.create_group("PartType1"), dark_fields, unit_values)
    return path


def _write_datasets(group, fields: dict[str, np.ndarray], unit_values) -> None:
    """The datasets of one particle group, each with SWIFT's unit attributes."""
    for name, data in fields.items():
        dset = group.create_dataset(name, data=data)
        exps = UNIT_EXPONENTS.get(name, (0, 0, 0, 0, 0))
        for sym, e in zip(("U_M", "U_L", "U_t", "U_I", "U_T"), exps, strict=True):
            dset.attrs[f"{sym} exponent"] = np.array([float(e)])
        dset.attrs["a-scale exponent"] = np.array([0.0])
        dset.attrs["h-scale exponent"] = np.array([0.0])
        factor = float(np.prod([u**e for u, e in zip(unit_values, exps, strict=True)]))
        dset.attrs[CGS_FACTOR] = np.array([factor])


REQUIRED_DATASETS = tuple(
    name for key, name in STATE_DATASETS.items() if key not in MAGNETIC_FIELDS
)


def _snapshot_error(path, what: str) -> InputError:
    return InputError(f"snapshot {path}: {what}")


def read_snapshot(path) -> tuple[State, dict[str, Any]]:
    """Read a snapshot written by :func:`write_snapshot` back into a State (same dtype).

    Returns the state and a dict with the header, hydro-scheme and parameter attributes
    and any extra datasets (by snapshot name). A missing, non-HDF5, truncated or
    corrupt file, a file of another code, a missing dataset or one of the wrong shape
    raises :class:`InputError` naming the file and what is wrong.
    """
    path = Path(path)
    if not path.exists():
        raise _snapshot_error(path, "no such file")
    if path.is_dir():
        raise _snapshot_error(path, "is a directory, not a snapshot file")
    if not h5py.is_hdf5(path):
        raise _snapshot_error(path, "not an HDF5 file")
    try:
        with h5py.File(path, "r") as f:
            for group in ("Header", "PartType0"):
                if group not in f:
                    raise _snapshot_error(path, f"no /{group} group: not an SPH snapshot")
            for group in ("HydroScheme", "Parameters"):
                if group not in f:
                    raise _snapshot_error(
                        path,
                        f"no /{group} group: not a jaxspmhd snapshot (written by another "
                        "code?)",
                    )
            header = dict(f["Header"].attrs)
            for key in ("Time", "NumPart_ThisFile", "Precision", "Step", "NextTimestep"):
                if key not in header:
                    raise _snapshot_error(
                        path, f"/Header has no {key} attribute: not a jaxspmhd snapshot"
                    )
            part = f["PartType0"]
            missing = [name for name in REQUIRED_DATASETS if name not in part]
            if missing:
                raise _snapshot_error(
                    path, f"missing dataset(s) PartType0/{', '.join(missing)}"
                )
            data = {name: part[name][()] for name in part}
            dark_data = (
                {name: f["PartType1"][name][()] for name in f["PartType1"]}
                if "PartType1" in f
                else None
            )
            meta = {
                "header": header,
                "hydro_scheme": dict(f["HydroScheme"].attrs),
                "parameters": dict(f["Parameters"].attrs),
            }
    except InputError:
        raise
    except (OSError, KeyError, ValueError, RuntimeError) as err:
        raise _snapshot_error(
            path, f"cannot be read (truncated or corrupt: {err})"
        ) from None
    dtype = text_attribute(header["Precision"])
    if dtype not in ("float32", "float64"):
        raise _snapshot_error(
            path, f"/Header Precision is {dtype!r}, not float32 or float64"
        )
    n = int(np.ravel(header["NumPart_ThisFile"])[0])
    values = {}
    for key, name in STATE_DATASETS.items():
        vector = key in ("position", "velocity", "acceleration", *_VECTOR_MAGNETIC)
        shape = (n, 3) if vector else (n,)
        if name not in data and key in MAGNETIC_FIELDS:  # hydro snapshot
            data[name] = np.zeros(shape, dtype=dtype)
        arr = data.pop(name)
        if arr.shape != shape:
            raise _snapshot_error(
                path, f"PartType0/{name} has shape {arr.shape}, expected {shape}"
            )
        values[key] = jnp.asarray(arr.astype(np.int32) if key == "particle_id" else arr)
    dark = None
    if dark_data is not None:
        dark = _read_collisionless(path, dark_data, header)
    state = State(
        **values,
        collisionless=dark,
        time=jnp.asarray(np.ravel(header["Time"])[0], dtype=dtype),
        step=jnp.asarray(int(np.ravel(header["Step"])[0]), dtype=jnp.int32),
        dt=jnp.asarray(np.ravel(header["NextTimestep"])[0], dtype=dtype),
    )
    data.pop("Pressures", None)
    meta["extra"] = data
    return state, meta


_VECTOR_MAGNETIC = ("magnetic", "magnetic_rate", "magnetic_field")


def _read_collisionless(path, data: dict[str, np.ndarray], header) -> Collisionless:
    """The PartType1 group as :class:`Collisionless`, each dataset checked."""
    counts = np.ravel(header["NumPart_ThisFile"])
    n = int(counts[1]) if len(counts) > 1 else 0
    values = {}
    for key, name in COLLISIONLESS_DATASETS.items():
        if name not in data:
            raise _snapshot_error(path, f"missing dataset PartType1/{name}")
        shape = (n,) if key in ("mass", "particle_id") else (n, 3)
        arr = data[name]
        if arr.shape != shape:
            raise _snapshot_error(
                path, f"PartType1/{name} has shape {arr.shape}, expected {shape}"
            )
        values[key] = jnp.asarray(arr.astype(np.int32) if key == "particle_id" else arr)
    return Collisionless(**values)


def text_attribute(value) -> str:
    """An HDF5 string attribute (bytes or str) as str."""
    if isinstance(value, np.ndarray):
        value = value.ravel()[0]
    return value.decode() if isinstance(value, bytes) else str(value)


DIAGNOSTIC_COLUMNS = (
    "t",
    "step",
    "dt",
    "E_kin",
    "E_therm",
    "E_mag",
    "E_tot",
    "mean_B",
    "divB_err_mean",
    "divB_err_max",
    "p_x",
    "p_y",
    "p_z",
    "L_x",
    "L_y",
    "L_z",
    "E_clean",
    "updates_per_s",
)


class DiagnosticsFile:
    """Appends rows to diagnostics.csv (header written once; flushed every row): the
    columns of ``DIAGNOSTIC_COLUMNS`` and then the problem's ``extra_columns``."""

    def __init__(self, path, append: bool = False, extra_columns: Sequence[str] = ()):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fresh = not (append and self.path.exists())
        self.columns = (*DIAGNOSTIC_COLUMNS, *extra_columns)
        self._file = open(self.path, "w" if fresh else "a", newline="")  # noqa: SIM115
        self._writer = csv.DictWriter(self._file, fieldnames=self.columns)
        if fresh:
            self._writer.writeheader()

    def write(self, row: dict[str, float]) -> None:
        self._writer.writerow({k: row.get(k, 0.0) for k in self.columns})
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def read_diagnostics(path) -> dict[str, np.ndarray]:
    """diagnostics.csv as a dict of columns."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in (rows[0] if rows else {})}


def write_json(path, payload: dict[str, Any]) -> None:
    with atomic_path(Path(path)) as tmp:
        tmp.write_text(json.dumps(payload, indent=2, sort_keys=True, default=str))


def write_text(path, text: str) -> None:
    with atomic_path(Path(path)) as tmp:
        tmp.write_text(text)


def snapshot_name(index: int) -> str:
    return f"snapshot_{index:04d}.hdf5"


def snapshot_number(path) -> int | None:
    """The NNNN of a ``snapshot_NNNN.hdf5`` name, None for any other name."""
    match = re.fullmatch(r"snapshot_(\d+)\.hdf5", Path(path).name)
    return int(match.group(1)) if match else None


def list_snapshots(run_dir) -> list[Path]:
    return sorted(Path(run_dir).glob("snapshot_[0-9][0-9][0-9][0-9].hdf5"))
