"""Batches: the members of a parameter scan run in one vmapped :func:`simulate` call,
each written to its own run directory, with a summary table beside them.

The members share the configuration (the shapes of the compiled call) and differ in
their physical parameters. Only the parameters (and initial fields) that differ enter
the call batched, and the members take one step sequence (``simulate(...,
batch_axis=...)``: each dt the smallest of the members'). In kinematic runs the
positions, h and time then stay one value through the whole run, every member uses the
one neighbour list (one build per rebuild, not one per member) and only the magnetic
field carries the batch. A member that meets a non-finite value is flagged and keeps
its snapshots up to its last finite output, which is also its ``last_good.hdf5``.
"""

from __future__ import annotations

import math
import time as wallclock
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.errors import InputError, SimulationError
from jaxspmhd.core.parameters import check_params
from jaxspmhd.core.validation import check_scheme, check_state
from jaxspmhd.integration.simulate import Capacities, fits, grown, simulate
from jaxspmhd.run import io
from jaxspmhd.run.setup import Setup, settled_dt
from jaxspmhd.run.writer import RunWriter
from jaxspmhd.schemes import HYDRO


class BatchMember(NamedTuple):
    """One member's outcome: its run directory, the values that define it, the steps
    it took, whether it finished, and its diagnostics at the output times."""

    run_dir: Path | None
    values: dict[str, float]
    steps: int
    finished: bool
    history: dict[str, np.ndarray]


class BatchResult(NamedTuple):
    members: list[BatchMember]
    wall_seconds: float
    rebuilds: int
    summary: Path | None


def member_name(values: dict[str, float]) -> str:
    """A member's directory name from its values, e.g. ``eta_0.02``."""
    return "_".join(f"{key}_{value:g}" for key, value in values.items())


def _stack_differing(trees):
    """(tree, in_axes): the leaves that differ between ``trees`` stacked on a leading
    axis (in_axes 0), those equal in all kept once (in_axes None), so what the members
    share stays one value under ``jax.vmap``. All leaves are stacked when none differ
    (a vmap needs one batched input)."""
    leaves = [jax.tree_util.tree_leaves(t) for t in trees]
    treedef = jax.tree_util.tree_structure(trees[0])
    differs = [
        not all(np.array_equal(np.asarray(first), np.asarray(other[k])) for other in leaves)
        for k, first in enumerate(leaves[0])
    ]
    if not any(differs):
        differs = [True] * len(differs)
    out = [
        jnp.stack([member[k] for member in leaves]) if d else leaves[0][k]
        for k, d in enumerate(differs)
    ]
    axes = [0 if d else None for d in differs]
    return treedef.unflatten(out), treedef.unflatten(axes)


def growth_rate(times: np.ndarray, energy: np.ndarray) -> float:
    """Least-squares slope of log ``energy`` against ``times`` (NaN where the energy is
    not positive or fewer than two points)."""
    ok = np.isfinite(energy) & (energy > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(times[ok], np.log(energy[ok]), 1)[0])


def run_batch(
    setups: list[Setup],
    values: list[dict[str, float]],
    out: Path | None,
    *,
    attempts: int = 4,
) -> BatchResult:
    """Run ``setups`` (members differing only in their physical parameters) in one
    vmapped call and write ``out/<member_name>/`` per member (the layout of a single
    run) and ``out/summary.csv``.

    The call is redone with larger neighbour capacities, or a larger step budget per
    output interval, until every member fits (at most ``attempts`` calls). A member that
    meets a non-finite value keeps its snapshots up to the last output reached and its
    last good state (``last_good.hdf5``); the others are written in full.
    """
    first = setups[0]
    for i, setup in enumerate(setups[1:], start=1):
        if setup.config != first.config or not np.array_equal(
            setup.output_times, first.output_times
        ):
            raise InputError(
                f"batch member {member_name(values[i])} differs from the first in an "
                "option; only physical parameters may take a list of values"
            )
    scheme = first.scheme if first.scheme is not None else HYDRO
    for setup in setups:
        check_params(setup.params)
        check_scheme(scheme, setup.params)
        check_state(setup.state, setup.config)
    state, state_axes = _stack_differing([s.state for s in setups])
    params, param_axes = _stack_differing([s.params for s in setups])
    times = np.asarray(first.output_times)
    t0 = float(first.state.time)
    output_times = times[times >= t0]
    if output_times[0] > t0:
        output_times = np.concatenate([[t0], output_times])
    gap = float(np.max(np.diff(output_times))) if len(output_times) > 1 else 0.0
    max_steps = int(math.ceil(2.0 * gap / min(settled_dt(s) for s in setups))) + 8
    capacities = Capacities.for_state(first.config, first.state)
    config = first.config

    def call(capacities, max_steps):
        run = jax.vmap(
            lambda state, params: simulate(
                config,
                scheme,
                state,
                params,
                output_times,
                capacities=capacities,
                max_steps=max_steps,
                observe=lambda s: s,
                batch_axis="members",
            ),
            in_axes=(state_axes, param_axes),
            axis_name="members",
        )
        return jax.jit(run)(state, params)

    t_start = wallclock.perf_counter()
    for _ in range(attempts):
        result = call(capacities, max_steps)
        flags = result.flags
        if not fits(flags, capacities):
            capacities = grown(flags, capacities, config, first.state)
            continue
        finished = ~np.asarray(flags.steps_exhausted) | np.asarray(flags.not_finite)
        if not finished.all():
            max_steps *= 2
            continue
        break
    else:
        raise SimulationError(
            f"batch: the members did not fit in {attempts} calls (capacities "
            f"{capacities.capacity} neighbours, {max_steps} steps per output interval)"
        )
    wall = wallclock.perf_counter() - t_start
    if np.any(np.asarray(flags.list_invalid)):
        raise SimulationError(
            "batch: h grew past the neighbour skin within one step; raise --set skin=..."
        )
    members = [
        _write_member(setups[i], scheme, values[i], out, result, i, output_times)
        for i in range(len(setups))
    ]
    summary = _write_summary(out, members) if out is not None else None
    return BatchResult(members, wall, int(np.max(np.asarray(flags.rebuilds))), summary)


def _write_member(setup, scheme, values, out, result, i, output_times) -> BatchMember:
    run_dir = None if out is None else Path(out) / member_name(values)
    history = {k: np.asarray(v[i]) for k, v in result.history.items() if k != "observed"}
    states = jax.tree_util.tree_map(lambda a: a[i], result.history["observed"])
    failed = bool(np.asarray(result.flags.not_finite)[i])
    finite = np.all(
        [
            np.isfinite(np.asarray(leaf).reshape(len(output_times), -1)).all(axis=1)
            for leaf in jax.tree_util.tree_leaves(states)
            if np.issubdtype(np.asarray(leaf).dtype, np.floating)
        ],
        axis=0,
    )
    reached = np.logical_and.accumulate(
        (history["t"] >= np.asarray(output_times) * (1 - 1e-12)) & finite
    )
    steps = int(np.max(history["step"][reached])) - int(setup.state.step)
    writer = RunWriter(setup, run_dir, scheme, chunk_steps=0)
    if run_dir is not None:
        writer.open(append=False)
        try:
            for k in range(len(output_times)):
                state_k = jax.tree_util.tree_map(lambda a, k=k: a[k], states)
                if not reached[k]:
                    if k > 0:  # the last finite output, numbered as it
                        last = jax.tree_util.tree_map(lambda a, k=k: a[k - 1], states)
                        writer.snapshot(last, k - 1, name="last_good.hdf5")
                    break
                writer.snapshot(state_k, k)
                writer.diagnostics(state_k)
        finally:
            writer.close()
        status = "failed: non-finite values" if failed else "finished"
        writer.run_json(None, status)
    return BatchMember(run_dir, values, steps, not failed, history)


def _write_summary(out: Path, members: list[BatchMember]) -> Path:
    """summary.csv: one row per member: its values, status, steps, the final energies
    and mean |B|, and the growth rate of E_mag over the output times."""
    keys = list(members[0].values)
    header = [*keys, "status", "steps", "t", "E_kin", "E_mag", "mean_B", "E_mag_rate"]
    rows = []
    for m in members:
        h = m.history
        rows.append(
            [
                *(f"{m.values[k]:g}" for k in keys),
                "finished" if m.finished else "failed",
                str(m.steps),
                *(
                    f"{float(h[name][-1]):.6g}"
                    for name in ("t", "E_kin", "E_mag", "mean_B")
                ),
                f"{growth_rate(h['t'], h['E_mag']):.6g}",
            ]
        )
    text = "\n".join(",".join(r) for r in [header, *rows]) + "\n"
    path = Path(out) / "summary.csv"
    io.write_text(path, text)
    return path


def summary_table(members: list[BatchMember]) -> str:
    """The summary as aligned text for the terminal."""
    keys = list(members[0].values)
    header = [*keys, "status", "steps", "E_mag(t_end)", "E_mag rate"]
    rows = [header] + [
        [
            *(f"{m.values[k]:g}" for k in keys),
            "finished" if m.finished else "failed",
            str(m.steps),
            f"{float(m.history['E_mag'][-1]):.4g}",
            f"{growth_rate(m.history['t'], m.history['E_mag']):.4g}",
        ]
        for m in members
    ]
    widths = [max(len(r[c]) for r in rows) for c in range(len(header))]
    return "\n".join(
        "  ".join(v.rjust(w) for v, w in zip(r, widths, strict=True)) for r in rows
    )


__all__ = ["BatchMember", "BatchResult", "member_name", "run_batch", "summary_table"]
