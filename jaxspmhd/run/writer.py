"""The writer of a run directory: snapshots, diagnostics.csv and run.json (layout in
docs/formats.md). Every file is written atomically (temporary name, then rename)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import jax
import numpy as np

from jaxspmhd._version import __version__
from jaxspmhd.core import eos
from jaxspmhd.core.state import Config, State
from jaxspmhd.run import io
from jaxspmhd.run.diagnostics import global_diagnostics
from jaxspmhd.run.setup import Setup


def _plain(value: Any) -> Any:
    """A JSON-ready form of a configuration value (arrays as lists, objects by name)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        if hasattr(value, "name"):
            return value.name
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (np.ndarray, jax.Array, np.generic)):
        return np.asarray(value).tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if callable(value):
        return getattr(value, "__qualname__", repr(value))
    return value


def config_record(config: Config) -> dict[str, Any]:
    """Every field of ``config`` (the kernel by name, with its support)."""
    record = {f.name: _plain(getattr(config, f.name)) for f in dataclasses.fields(config)}
    record["box"] = dataclasses.asdict(config.box)
    record["kernel_support"] = config.kernel.support
    return record


def scheme_datasets(scheme, state: State) -> dict[str, np.ndarray]:
    """The scheme's variables under SWIFT's names: the full vector potential
    A = A_periodic + G x and its gauge scalar (vector potential), or psi / c_h (direct
    induction)."""
    if scheme.name == "vector-potential":
        x = np.asarray(state.position, dtype=np.float64)
        gradient = np.asarray(scheme.linear_gradient, dtype=np.float64)
        a = np.asarray(state.magnetic, dtype=np.float64) + x @ gradient.T
        return {
            "MagneticVectorPotentials": a.astype(np.asarray(state.magnetic).dtype),
            "VectorPotentialScalarGauges": np.asarray(state.cleaning),
        }
    if scheme.name == "direct-induction":
        return {"DednerScalarsOverCleaningSpeeds": np.asarray(state.cleaning)}
    return {}


class RunWriter:
    """Writes one run directory, or nothing when ``run_dir`` is None."""

    def __init__(self, setup: Setup, run_dir: Path | None, scheme, chunk_steps: int):
        self.setup = setup
        self.run_dir = run_dir
        self.scheme = scheme
        self.chunk_steps = chunk_steps
        self._diagnostics: io.DiagnosticsFile | None = None

    def physical_parameters(self) -> dict[str, Any]:
        """The fields of the run's Params."""
        return {
            f.name: _plain(getattr(self.setup.params, f.name))
            for f in dataclasses.fields(self.setup.params)
        }

    def parameters(self) -> dict[str, Any]:
        """Every option and physical parameter, the problem and the scheme: the
        ``/Parameters`` of each snapshot, from which a restart rebuilds the set-up."""
        return {
            **self.setup.options,
            **self.physical_parameters(),
            "problem": self.setup.problem,
            "scheme": self.scheme.name,
        }

    def open(self, append: bool) -> None:
        """Create the directory, run.json (status running) and diagnostics.csv."""
        if self.run_dir is None:
            return
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.run_json(None, "running")
        extra = self.setup.extra_diagnostics
        self._diagnostics = io.DiagnosticsFile(
            self.run_dir / "diagnostics.csv",
            append=append,
            extra_columns=tuple(extra(self.setup.state)) if extra is not None else (),
        )

    def close(self) -> None:
        if self._diagnostics is not None:
            self._diagnostics.close()
            self._diagnostics = None

    def diagnostics(self, state: State, **extra: float) -> None:
        """One row of diagnostics.csv for ``state``."""
        if self._diagnostics is not None:
            row = global_diagnostics(state, self.scheme)
            if self.setup.extra_diagnostics is not None:
                row.update(self.setup.extra_diagnostics(state))
            row.update(extra)
            self._diagnostics.write(row)

    def snapshot(self, state: State, index: int, name: str | None = None) -> Path | None:
        """Snapshot ``index`` (``snapshot_NNNN.hdf5``, or ``name``)."""
        if self.run_dir is None:
            return None
        config, params = self.setup.config, self.setup.params
        pressure = eos.pressure(config, params, state.density, state.internal_energy)
        return io.write_snapshot(
            self.run_dir / (name or io.snapshot_name(index)),
            state,
            config,
            scheme=self.scheme.name,
            pressure=pressure,
            parameters=self.parameters(),
            index=index,
            extra=scheme_datasets(self.scheme, state),
            units=self.setup.units.snapshot_units(),
        )

    def run_json(self, result, status: str) -> None:
        """run.json: package and JAX versions, device, status, every option, parameter
        and Config field, the output times and, when finished, the timing."""
        if self.run_dir is None:
            return
        setup = self.setup
        payload = {
            "package": "jaxspmhd",
            "version": __version__,
            "jax_version": jax.__version__,
            "device": str(jax.devices()[0]),
            "problem": setup.problem,
            "scheme": self.scheme.name,
            "scheme_options": {
                f.name: _plain(getattr(self.scheme, f.name))
                for f in dataclasses.fields(self.scheme)
            },
            "status": status,
            "options": {k: _plain(v) for k, v in setup.options.items()},
            "parameters": self.physical_parameters(),
            "config": {**config_record(setup.config), "chunk_steps": self.chunk_steps},
            "output_times": [float(t) for t in setup.output_times],
            "n_particles": setup.state.n_particles,
        }
        if result is not None:
            payload["timing"] = {
                "wall_seconds": result.wall_seconds,
                "steps": result.steps,
                "particle_updates_per_second": result.updates_per_second,
                "neighbour_builds": result.neighbour_builds,
                "neighbour_build_seconds": result.neighbour_seconds,
            }
        io.write_json(self.run_dir / "run.json", payload)
