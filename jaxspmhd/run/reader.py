"""Reading a run directory back: run.json, diagnostics.csv and the snapshots."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from jaxspmhd.core.state import State
from jaxspmhd.core.validation import InputError
from jaxspmhd.run import io


@dataclass(frozen=True)
class RunData:
    """What a run directory holds.

    metadata: run.json (configuration, parameters, version, timing);
    diagnostics: diagnostics.csv as columns (``t``, ``step``, ``E_tot``, ...);
    snapshots: the ``snapshot_NNNN.hdf5`` paths in output order.
    """

    path: Path
    metadata: dict[str, Any]
    diagnostics: dict[str, np.ndarray]
    snapshots: tuple[Path, ...]

    def snapshot(self, index: int = -1) -> tuple[State, dict[str, Any]]:
        """Snapshot ``index`` (default the last) as ``(state, metadata)``."""
        if not self.snapshots:
            raise InputError(f"{self.path}: no snapshot_NNNN.hdf5 in the run directory")
        return io.read_snapshot(self.snapshots[index])


def read_run(run_dir) -> RunData:
    """Read the run directory ``run_dir`` (see docs/formats.md)."""
    path = Path(run_dir)
    if not path.is_dir():
        raise InputError(f"{path}: not a run directory")
    meta_path = path / "run.json"
    try:
        metadata = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    except json.JSONDecodeError as err:
        raise InputError(f"{meta_path}: not valid JSON ({err.msg})") from None
    diag_path = path / "diagnostics.csv"
    diagnostics = io.read_diagnostics(diag_path) if diag_path.exists() else {}
    return RunData(path, metadata, diagnostics, tuple(io.list_snapshots(path)))
