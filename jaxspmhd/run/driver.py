"""The run loop: compiled chunks of steps between outputs, on the integrator of the
traced run (:func:`~jaxspmhd.integration.rebuilds.advance_rebuilding`): the neighbour
list is rebuilt inside the chunk, by the host search through ``jax.pure_callback``,
whenever a step leaves its skin; the host builds a list only at the start and when one
outgrows its shapes.

Writes the run directory (docs/formats.md) through :class:`~jaxspmhd.run.writer.RunWriter`,
shows a progress bar (time, step, dt, particle updates per second), and on a non-finite
value stops with a message naming the step, field and particle, keeping the last good
state as ``last_good.hdf5`` beside the snapshots already written.
"""

from __future__ import annotations

import dataclasses
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.parameters import check_params
from jaxspmhd.core.state import State
from jaxspmhd.core.validation import SimulationError, check_scheme, check_state
from jaxspmhd.integration import (
    LIST_INVALID,
    LIST_OVERFLOW,
    NOT_FINITE,
    REACHED_T_STOP,
    drifted_positions,
    initialise,
    make_step,
)
from jaxspmhd.integration.rebuilds import Chunk, advance_rebuilding
from jaxspmhd.neighbours.callback import traced_host_list
from jaxspmhd.neighbours.lists import NeighbourList
from jaxspmhd.run.neighbour_manager import NeighbourManager, settle
from jaxspmhd.run.setup import Setup
from jaxspmhd.run.writer import RunWriter
from jaxspmhd.schemes import HYDRO

__all__ = ["NeighbourManager", "Run", "RunResult", "SimulationError", "run", "settle"]


@dataclass
class RunResult:
    """What :meth:`Run.execute` returns: the final state, the steps taken, the wall
    time and particle updates per second, the neighbour builds and their time, and the
    run directory (None without output)."""

    state: State
    steps: int
    wall_seconds: float
    updates_per_second: float
    neighbour_builds: int
    neighbour_seconds: float
    run_dir: Path | None


def _own(state: State) -> State:
    """A copy of ``state`` that the run may donate to the compiled chunk of steps (the
    caller's state, and a set-up's arrays that jit forwards unchanged, stay valid)."""
    return jax.tree_util.tree_map(jnp.copy, state)


def _non_finite_fields(state: State) -> list[tuple[str, int, int]]:
    """(field, first particle, number of particles) for every non-finite field."""
    found = []
    # every array of the state, collisionless particles included ("collisionless.mass")
    for path, leaf in jax.tree_util.tree_flatten_with_path(state)[0]:
        value = np.asarray(leaf)
        if value.ndim == 0 or not np.issubdtype(value.dtype, np.floating):
            continue
        bad = ~np.isfinite(value.reshape(value.shape[0], -1)).all(axis=1)
        if bad.any():
            name = ".".join(key.name for key in path)
            found.append((name, int(np.argmax(bad)), int(bad.sum())))
    return found


class Run:
    """One simulation: a Setup, its output directory and the compiled functions.

    ``execute`` runs to the last output time writing the run directory; ``steps`` takes
    a fixed number of steps without output. Both rebuild the neighbour list whenever
    the compiled chunk stops at a step the list does not cover, so no step is dropped.
    """

    def __init__(
        self,
        setup: Setup,
        run_dir=None,
        *,
        problem: str | None = None,
        chunk_steps: int = 32,
        progress: bool = True,
    ):
        if problem is not None and problem != setup.problem:
            setup = dataclasses.replace(setup, problem=problem)
        self.setup = setup
        self.config = setup.config
        self.params = setup.params
        self.run_dir = Path(run_dir) if run_dir is not None else None
        self.problem = setup.problem
        self.chunk_steps = int(chunk_steps)
        self.progress = progress
        config = self.config
        drift = jax.jit(lambda s, p, t: drifted_positions(config, p, s, t))
        self.nbrs = NeighbourManager(
            config, predict=lambda s, t: drift(s, self.params, jnp.asarray(t, s.time.dtype))
        )
        scheme_obj = setup.scheme if setup.scheme is not None else HYDRO
        check_params(self.params)
        check_scheme(scheme_obj, self.params)
        self.scheme_obj = scheme_obj
        self.scheme = scheme_obj.name
        self.writer = RunWriter(setup, self.run_dir, scheme_obj, self.chunk_steps)
        self._step = make_step(config, scheme_obj)
        # The state is donated: the chunk of steps writes its result over the state it
        # started from (every field has the same shape), so a run holds one state, not
        # two. The loops below only pass states they own (see _own).
        self._advance = jax.jit(self._chunk, donate_argnums=0)
        self._init = jax.jit(lambda s, p, n: initialise(config, p, s, n, scheme_obj))
        self._index = 0

    def _chunk(self, state: State, params, nbr: NeighbourList, t_stop, step_stop) -> Chunk:
        """Up to ``chunk_steps`` steps to ``t_stop`` or step ``step_stop``, rebuilding
        the list (with ``nbr``'s shapes) through the host search whenever a step leaves
        its skin; aux counts those builds and flags a list that outgrew its shapes."""
        capacity, extra_capacity = nbr.capacity, nbr.extra_capacity

        def search(x, h, capacity, extra_capacity):
            # looked up at each call, so the skin and the search stay the manager's
            return self.nbrs.search(x, h, capacity, extra_capacity)

        def rebuild(overflowed, position, h):
            new = traced_host_list(
                search, position, h, capacity=capacity, extra_capacity=extra_capacity
            )
            return new, overflowed | self.nbrs.overflowed(new)

        return advance_rebuilding(
            self.config,
            self._step,
            state,
            params,
            nbr,
            jnp.asarray(False),
            t_stop,
            self.chunk_steps,
            rebuild,
            lambda overflowed: overflowed,
            step_stop=step_stop,
        )

    def parameters(self) -> dict:
        """Every option and parameter of the run (a snapshot's ``/Parameters``)."""
        return self.writer.parameters()

    def _settled(self, state: State | None) -> State:
        if state is not None:
            check_state(state, self.config)
            return state
        check_state(self.setup.state, self.config)
        return settle(self.config, self.params, self.setup.state, self.nbrs, self._init)

    def _advance_to(
        self,
        state: State,
        t_stop: float,
        step_stop: int,
        nbr: NeighbourList | None = None,
        after_chunk: Callable[[State, int], None] | None = None,
    ) -> tuple[State, NeighbourList]:
        """Chunks of steps from ``state`` (owned, donated) until ``t_stop`` or step
        ``step_stop``, on ``nbr`` (built here when None; the chunks rebuild it as the
        steps need): a chunk that stops at a list that outgrew its shapes gets a host
        build with new ones, one that stops at a step not even a rebuilt list covers a
        wider skin, a non-finite value stops the run. ``after_chunk(state, steps
        taken)`` follows every chunk. Returns the state and the list in use."""
        target = jnp.asarray(t_stop, dtype=state.time.dtype)
        stop = jnp.asarray(min(step_stop, np.iinfo(np.int32).max), dtype=jnp.int32)
        if nbr is None:
            nbr = self.nbrs.build(state, target)
        overflowed_at = None
        while True:
            # state is donated: only the returned one is valid after the call.
            state, nbr, status, taken, _ = self._advance(
                state, self.params, nbr, target, stop
            )
            status, taken = int(status), int(taken)
            if after_chunk is not None:
                after_chunk(state, taken)
            if status == REACHED_T_STOP:
                return state, nbr
            if status == NOT_FINITE:
                self._fail(state, nbr)
            if status == LIST_INVALID:
                # h outgrew even a list rebuilt at the grown h within one step
                self.nbrs.widen_skin()
            if status == LIST_OVERFLOW:
                # the same step again: its own rebuilds need longer shapes than a
                # build at its start gives
                if overflowed_at == int(state.step):
                    self.nbrs.grow()
                overflowed_at = int(state.step)
            if status in (LIST_INVALID, LIST_OVERFLOW):
                nbr = self.nbrs.build(state, target)

    def execute(self, state: State | None = None, *, first_output: int = 0) -> RunResult:
        """Run from ``state`` (default: the set-up, settled) to the last output time.

        A state read from a snapshot (restart) already carries its rates and dt, and
        continues the same sequence of steps; ``first_output`` is that snapshot's number.
        """
        times = np.asarray(self.setup.output_times)
        fresh = state is None
        state = self._settled(state)
        self.writer.open(append=not fresh)
        self._index = first_output
        t_now = float(state.time)
        if fresh and times[0] <= t_now:
            self.writer.snapshot(state, self._index)
            self.writer.diagnostics(state)
        pending = [t for t in times if t > t_now * (1 + 1e-12) + 1e-300]
        state = _own(state)
        n = state.n_particles
        start_step = int(state.step)
        bar = _progress_bar(self.progress, float(times[-1]), t_now)
        t0 = wallclock.perf_counter()
        clock = {"compute": 0.0, "since": wallclock.perf_counter()}

        def after_chunk(current: State, taken: int) -> None:
            now = wallclock.perf_counter()
            clock["compute"] += now - clock["since"]
            steps = int(current.step) - start_step
            rate = steps * n / max(clock["compute"], 1e-9)
            if taken:
                self.writer.diagnostics(current, updates_per_s=rate)
            if bar is not None:
                _update_bar(bar, current, rate)
            clock["since"] = wallclock.perf_counter()

        nbr = None  # built at the first step's drifted positions, then kept while valid
        try:
            for t_out in pending:
                self._index += 1
                clock["since"] = wallclock.perf_counter()
                state, nbr = self._advance_to(
                    state, t_out, np.iinfo(np.int32).max, nbr, after_chunk
                )
                self.writer.snapshot(state, self._index)
        finally:
            if bar is not None:
                bar.close()
            self.writer.close()
        wall = wallclock.perf_counter() - t0
        steps = int(state.step) - start_step
        result = RunResult(
            state,
            steps,
            wall,
            steps * n / max(wall, 1e-9),
            self.nbrs.builds,
            self.nbrs.build_seconds,
            self.run_dir,
        )
        self.writer.run_json(result, "finished")
        return result

    def steps(self, n_steps: int, state: State | None = None) -> State:
        """Take exactly ``n_steps`` steps (no output, no time limit) from ``state`` or the
        settled set-up, rebuilding neighbour lists as needed; for scripts and tests."""
        state = self._settled(state)
        if n_steps <= 0:
            return state
        state = _own(state)
        return self._advance_to(state, np.inf, int(state.step) + n_steps)[0]

    def until(self, t_stop: float, state: State | None = None) -> State:
        """Advance ``state`` or the settled set-up to time ``t_stop`` (no output),
        rebuilding neighbour lists as needed; for scripts and benchmarks."""
        state = _own(self._settled(state))
        return self._advance_to(state, t_stop, np.iinfo(np.int32).max)[0]

    def _fail(self, state: State, nbr: NeighbourList):
        """Locate the first non-finite value of the rejected step and stop."""
        t_stop = jnp.asarray(np.inf, dtype=state.time.dtype)
        trial = jax.jit(self._step)(state, self.params, nbr, t_stop).state
        found = _non_finite_fields(trial)
        # numbered as the last output reached, so a restart from it writes the next one
        saved = self.writer.snapshot(state, self._index - 1, name="last_good.hdf5")
        step = int(state.step) + 1
        names = ", ".join(f[0] for f in found) or "unknown"
        self.writer.run_json(None, f"failed: non-finite {names} at step {step}")
        where = f"; last good state kept in {saved}" if saved else ""
        detail = "; ".join(
            f"non-finite {name} of particle {i} ({count} particles)"
            for name, i, count in found
        )
        raise SimulationError(
            f"{detail or 'non-finite values'} at step {step} "
            f"(t = {float(state.time):.6g}, dt = {float(state.dt):.3g}){where}"
        )


def _progress_bar(enabled: bool, t_end: float, t_start: float):
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(
        total=t_end,
        initial=t_start,
        unit="t",
        bar_format=("{l_bar}{bar}| t={n:.4g}/{total:.4g} [{elapsed}<{remaining}{postfix}]"),
    )


def _update_bar(bar, state: State, rate: float):
    # float32 times can end a rounding past t_end; the bar stops at its total
    bar.n = min(float(state.time), bar.total)
    bar.set_postfix_str(
        f"step={int(state.step)} dt={float(state.dt):.3g} updates/s={rate:.3g}",
        refresh=False,
    )
    bar.refresh()


def run(setup: Setup, run_dir=None, **kwargs) -> RunResult:
    """Run a set-up to its last output time (see :class:`Run`); raises
    :class:`SimulationError` on a non-finite value, keeping the last good state."""
    return Run(setup, run_dir, **kwargs).execute()
