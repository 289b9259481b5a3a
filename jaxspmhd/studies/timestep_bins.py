"""What power-of-two block timesteps could gain on a snapshot: each particle's own
step from the run's criteria, the bins it falls in and the ideal speed-up over the
global step.

Each gas particle's step is the smallest of C_cour h / v_sig, C_force sqrt(h / |a|)
and C_cour h^2 / eta (the criteria of the global step, ``integration.rates.timestep``,
per particle); a collisionless particle's is C_force sqrt(epsilon / |a|). With the
smallest step dt_min as the base, particle i sits in bin k_i = floor(log2(dt_i /
dt_min)) (at most ``--max-bin``) and is updated every 2^k_i base steps; the neighbour
limiter of Saitoh & Makino (2009) then lowers each gas particle's bin to at most two
above the lowest bin among the particles within its kernel support (repeated until
nothing changes). The ideal speed-up is N / sum_i 2^-k_i: the global step's particle
updates per base step over the block scheme's. It counts no overhead (the density and
force loops that inactive neighbours of active particles still need, compaction,
the drift of every particle each base step), so it is an upper bound.

Run as ``python -m jaxspmhd.studies.timestep_bins SNAPSHOT [SNAPSHOT ...]``; one JSON
line per snapshot.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from scipy.spatial import cKDTree

from jaxspmhd.core.errors import InputError
from jaxspmhd.run import io
from jaxspmhd.studies._script import run_script

LIMITER_BINS = 2  # a particle at most two bins (a factor 4 in dt) above its neighbours


def particle_steps(state, parameters: dict) -> tuple[np.ndarray, np.ndarray | None]:
    """Each gas particle's step and each collisionless particle's (None without)."""
    p = {k: float(np.ravel(v)[0]) for k, v in parameters.items() if _is_number(v)}
    c_cour, c_force, eta = p["c_courant"], p["c_force"], p.get("eta", 0.0)
    h = np.asarray(state.smoothing_length, dtype=np.float64)
    v_sig = np.asarray(state.signal_speed, dtype=np.float64)
    acc = np.linalg.norm(np.asarray(state.acceleration, dtype=np.float64), axis=1)
    tiny = np.finfo(np.float64).tiny
    dt = np.minimum(c_cour * h / v_sig, c_force * np.sqrt(h / np.maximum(acc, tiny)))
    if eta > 0:
        dt = np.minimum(dt, c_cour * h**2 / eta)
    dark = None
    if state.collisionless is not None:
        a = np.linalg.norm(np.asarray(state.collisionless.acceleration, np.float64), axis=1)
        dark = c_force * np.sqrt(p["softening"] / np.maximum(a, tiny))
    return dt, dark


def _is_number(value) -> bool:
    return np.asarray(value).dtype.kind in "fiu" and np.asarray(value).size == 1


def limited_bins(bins: np.ndarray, position, reach) -> np.ndarray:
    """``bins`` lowered until no particle is more than LIMITER_BINS above any particle
    within its ``reach`` (kernel support)."""
    tree = cKDTree(position)
    neighbours = tree.query_ball_point(position, reach)
    rows = np.repeat(np.arange(len(position)), [len(n) for n in neighbours])
    cols = np.concatenate([np.asarray(n, dtype=np.int64) for n in neighbours])
    bins = bins.copy()
    while True:
        lowest = np.full(len(bins), np.iinfo(bins.dtype).max)
        np.minimum.at(lowest, rows, bins[cols])
        # symmetric: a particle is also limited by those whose support reaches it
        np.minimum.at(lowest, cols, bins[rows])
        new = np.minimum(bins, lowest + LIMITER_BINS)
        if np.array_equal(new, bins):
            return bins
        bins = new


def analyse(path, max_bin: int = 12) -> dict:
    state, meta = io.read_snapshot(path)
    gas, dark = particle_steps(state, meta["parameters"])
    steps = gas if dark is None else np.concatenate([gas, dark])
    dt_min = float(np.min(steps))

    def bins_of(dt):
        return np.minimum(np.floor(np.log2(dt / dt_min)).astype(np.int64), max_bin)

    support = float(
        np.ravel(meta["hydro_scheme"]["Kernel support in units of SmoothingLengths"])[0]
    )
    gas_bins = limited_bins(
        bins_of(gas),
        np.asarray(state.position, dtype=np.float64),
        support * np.asarray(state.smoothing_length, dtype=np.float64),
    )
    all_bins = gas_bins if dark is None else np.concatenate([gas_bins, bins_of(dark)])
    counts = np.bincount(all_bins, minlength=max_bin + 1)
    row = {
        "snapshot": str(path),
        "t": float(state.time),
        "particles": int(len(all_bins)),
        "dt_min": dt_min,
        "dt_median": float(np.median(steps)),
        "bin_counts": counts.tolist(),
        "ideal_speedup": float(len(all_bins) / np.sum(2.0 ** -all_bins.astype(float))),
        "ideal_speedup_without_limiter": float(
            len(steps) / np.sum(2.0 ** -bins_of(steps).astype(float))
        ),
    }
    if dark is not None:
        row["gas_ideal_speedup"] = float(len(gas) / np.sum(2.0 ** -gas_bins.astype(float)))
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m jaxspmhd.studies.timestep_bins", description=__doc__.split("\n")[0]
    )
    parser.add_argument("snapshots", nargs="+")
    parser.add_argument("--max-bin", type=int, default=12)
    args = parser.parse_args(argv)
    if args.max_bin < 0:
        raise InputError(f"--max-bin must be >= 0, got {args.max_bin}")
    for path in args.snapshots:
        print(json.dumps(analyse(path, args.max_bin)))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_script(main, "timestep_bins"))
