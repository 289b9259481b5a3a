"""The run loop: jitted chunks of steps between host-side neighbour builds and outputs.

Writes the run directory of DESIGN.md Sect. 3, shows a progress bar (time, step, dt,
particle updates per second), and on a non-finite value stops with a message naming the
step, field and particle, keeping the last good state as ``last_good.hdf5`` beside the
snapshots already written.
"""

from __future__ import annotations

import dataclasses
import time as wallclock
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from . import __version__, eos, io
from .diagnostics import global_diagnostics
from .integrator import (
    LIST_INVALID,
    NOT_FINITE,
    REACHED_T_STOP,
    advance_while,
    drifted_positions,
    initialise,
    make_step,
)
from .neighbours import NeighbourList, build_neighbour_list, grown_capacity, is_valid
from .problems import Setup
from .schemes import HYDRO
from .state import Config, Params, State
from .validation import check_scheme, check_state


class SimulationError(RuntimeError):
    """A run stopped because the solution became invalid (NaN or inf)."""


class NeighbourManager:
    """Builds neighbour lists with stable shapes (one compiled step): the row capacity
    is fixed at the first build, the flat overflow list regrows when it overflows, and
    the skin widens when a single step outruns it."""

    def __init__(
        self,
        config: Config,
        capacity: int | None = None,
        extra_capacity: int | None = None,
        predict=None,
    ):
        self.config = config
        self.capacity = capacity
        self.extra_capacity = extra_capacity
        self.skin = config.skin
        self.predict = predict
        self.builds = 0
        self.build_seconds = 0.0

    def build(self, state: State, t_stop=None) -> NeighbourList:
        """A list for ``state`` with the manager's shapes. Shapes change (and the step
        recompiles) only when the spilled pairs outgrow the flat list or exceed half a
        pair per particle (then the rows grow to the length the counts call for), so a
        deforming flow settles on one shape after a few builds.

        With ``t_stop`` (and the manager's ``predict(state, t_stop)``, the next step's
        drift), the list is built at the positions where the next step evaluates its
        rates, so its skin need not cover that step's motion."""
        t0 = wallclock.perf_counter()
        n = int(state.n_particles)
        position = state.position
        if t_stop is not None and self.predict is not None:
            position = self.predict(state, t_stop)

        def search(capacity, extra_capacity):
            return build_neighbour_list(
                position,
                state.smoothing_length,
                self.config.box,
                self.config.kernel.support,
                self.skin,
                capacity,
                extra_capacity,
                method=self.config.neighbour_search,
            )

        while True:
            nbr = search(self.capacity, self.extra_capacity)
            spill = int(nbr.extra_pairs)
            if spill > n // 2:
                # The rows grow to the length the counts now call for
                # (neighbours.row_capacity), by at least one step of 4.
                self.capacity = max(search(None, None).capacity, nbr.capacity + 4)
                continue
            self.capacity = nbr.capacity
            if nbr.overflowed or self.extra_capacity is None:
                # Room for the spill to double, and at least for the half pair per
                # particle beyond which the rows grow instead. Every pair loop scans
                # the whole flat list: 1.25 pairs per particle cost 3% of the rates
                # (Orszag-Tang 32^3, 0.0910 s against 0.0879 s with none).
                self.extra_capacity = max(
                    nbr.extra_capacity,
                    grown_capacity(2 * spill, 1024),
                    grown_capacity(n // 2, 1024),
                )
                if nbr.extra_capacity != self.extra_capacity:
                    continue  # the same list with its lasting shape: one compilation
            break
        self.builds += 1
        self.build_seconds += wallclock.perf_counter() - t0
        return nbr

    def reset_shapes(self) -> None:
        """Let the next build choose the row and flat-list lengths afresh (after
        settling: lists of the set-up's first guess of h can be much longer than those
        of the solved h, and the step is compiled only for the lists that follow)."""
        self.capacity = None
        self.extra_capacity = None

    def widen_skin(self) -> None:
        self.skin *= 1.5


@dataclass
class RunResult:
    state: State
    steps: int
    wall_seconds: float
    updates_per_second: float
    neighbour_builds: int
    neighbour_seconds: float
    run_dir: Path | None


def settle(
    config: Config,
    params: Params,
    state: State,
    nbrs: NeighbourManager,
    init=None,
    max_rounds: int = 8,
):
    """Solve h and fill the rates, rebuilding the list until it covers the solved h.
    Returns the settled state (the run builds its first list at the first step's
    drifted positions)."""
    init = init or jax.jit(lambda s, p, n: initialise(config, p, s, n))
    nbr = nbrs.build(state)
    for _ in range(max_rounds):
        new = init(state, params, nbr)
        if bool(
            is_valid(
                nbr, new.position, new.smoothing_length, config.box, config.kernel.support
            )
        ):
            nbrs.reset_shapes()
            return new
        state = state.replace(smoothing_length=new.smoothing_length)
        nbr = nbrs.build(state)
    raise SimulationError(
        "smoothing lengths did not converge while settling the initial "
        "state; check the particle distribution and masses"
    )


def _own(state: State) -> State:
    """A copy of ``state`` that the run may donate to the compiled chunk of steps (the
    caller's state, and a set-up's arrays that jit forwards unchanged, stay valid)."""
    return jax.tree_util.tree_map(jnp.copy, state)


def _non_finite_fields(state: State) -> list[tuple[str, int, int]]:
    """(field, first particle, number of particles) for every non-finite field."""
    found = []
    for field in dataclasses.fields(state):
        value = np.asarray(getattr(state, field.name))
        if value.ndim == 0 or not np.issubdtype(value.dtype, np.floating):
            continue
        bad = ~np.isfinite(value.reshape(value.shape[0], -1)).all(axis=1)
        if bad.any():
            found.append((field.name, int(np.argmax(bad)), int(bad.sum())))
    return found


class Run:
    """One simulation: a Setup, its output directory and the compiled functions."""

    def __init__(
        self,
        setup: Setup,
        run_dir=None,
        *,
        problem: str = "custom",
        chunk_steps: int = 32,
        progress: bool = True,
    ):
        self.setup = setup
        self.config = setup.config
        self.params = setup.params
        self.run_dir = Path(run_dir) if run_dir is not None else None
        self.problem = problem
        self.chunk_steps = int(chunk_steps)
        self.progress = progress
        config = self.config
        drift = jax.jit(lambda s, p, t: drifted_positions(config, p, s, t))
        self.nbrs = NeighbourManager(
            config, predict=lambda s, t: drift(s, self.params, jnp.asarray(t, s.time.dtype))
        )
        scheme_obj = setup.scheme if setup.scheme is not None else HYDRO
        check_scheme(scheme_obj, self.params)
        self.scheme_obj = scheme_obj
        self.scheme = scheme_obj.name
        self._step = make_step(config, scheme_obj)
        # The state is donated: the chunk of steps writes its result over the state it
        # started from (every field has the same shape), so a run holds one state, not
        # two. The loops below only pass states they own (see _own).
        self._advance = jax.jit(
            lambda s, p, n, t, k: advance_while(
                self._step, s, p, n, t, self.chunk_steps, k
            ),
            donate_argnums=0,
        )
        self._init = jax.jit(lambda s, p, n: initialise(config, p, s, n, scheme_obj))

    # -- output -------------------------------------------------------------------------
    def parameters(self) -> dict[str, Any]:
        opts = {k: v for k, v in self.setup.options.items()}
        params = {k: float(np.asarray(v)) for k, v in self.params.__dict__.items()}
        return {**opts, **params, "problem": self.problem, "scheme": self.scheme}

    def write_snapshot(
        self, state: State, index: int | None = None, name: str | None = None
    ):
        if self.run_dir is None:
            return None
        path = self.run_dir / (name or io.snapshot_name(index))
        p = eos.pressure(self.config, self.params, state.density, state.internal_energy)
        return io.write_snapshot(
            path,
            state,
            self.config,
            scheme=self.scheme,
            pressure=p,
            parameters=self.parameters(),
        )

    def write_run_json(self, result: RunResult | None, status: str) -> None:
        if self.run_dir is None:
            return
        payload = {
            "package": "jaxspmhd",
            "version": __version__,
            "jax_version": jax.__version__,
            "device": str(jax.devices()[0]),
            "problem": self.problem,
            "scheme": self.scheme,
            "status": status,
            "options": self.setup.options,
            "parameters": {
                k: float(np.asarray(v)) for k, v in self.params.__dict__.items()
            },
            "config": {
                "box": dataclasses.asdict(self.config.box),
                "kernel": self.config.kernel.name,
                "support": self.config.kernel.support,
                "h_fact": self.config.h_fact,
                "eos": self.config.eos,
                "newton_iterations": self.config.newton_iterations,
                "viscosity_switch": self.config.viscosity_switch,
                "conductivity": self.config.conductivity,
                "hydro_forces": self.config.hydro_forces,
                "skin": self.config.skin,
                "batch_size": self.config.batch_size,
                "chunk_steps": self.chunk_steps,
            },
            "output_times": [float(t) for t in self.setup.output_times],
            "n_particles": self.setup.state.n_particles,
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

    # -- the loop -----------------------------------------------------------------------
    def execute(self, state: State | None = None, *, first_output: int = 0) -> RunResult:
        """Run from ``state`` (default: the set-up, settled) to the last output time.

        A state read from a snapshot (restart) already carries its rates and dt, and
        continues the same sequence of steps.
        """
        config, params = self.config, self.params
        times = np.asarray(self.setup.output_times)
        fresh = state is None
        state = self.setup.state if fresh else state
        check_state(state, config)
        if fresh:
            state = settle(config, params, state, self.nbrs, self._init)
        nbr = None  # built at the first step's drifted positions below
        diag = None
        if self.run_dir is not None:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            self.write_run_json(None, "running")
            diag = io.DiagnosticsFile(self.run_dir / "diagnostics.csv", append=not fresh)
        index = first_output
        t_now = float(state.time)
        if fresh and times[0] <= t_now:
            self.write_snapshot(state, index)
            if diag:
                diag.write(global_diagnostics(state, self.scheme_obj))
        pending = [t for t in times if t > t_now * (1 + 1e-12) + 1e-300]
        state = _own(state)
        n = state.n_particles
        start_step = int(state.step)
        bar = _progress_bar(self.progress, float(times[-1]), t_now)
        t0 = wallclock.perf_counter()
        compute_seconds = 0.0
        dtype = state.time.dtype
        steps_since_build = 0
        no_limit = jnp.asarray(np.iinfo(np.int32).max, dtype=jnp.int32)
        try:
            for t_out in pending:
                index += 1
                target = jnp.asarray(t_out, dtype=dtype)
                while True:
                    if nbr is None:
                        nbr = self.nbrs.build(state, target)
                        steps_since_build = 0
                    c0 = wallclock.perf_counter()
                    before = int(state.step)
                    # state is donated: only the returned one is valid after the call.
                    state, status = self._advance(state, params, nbr, target, no_limit)
                    status = int(status)
                    taken = int(state.step) - before
                    compute_seconds += wallclock.perf_counter() - c0
                    steps_since_build += taken
                    if diag and taken:
                        row = global_diagnostics(state, self.scheme_obj)
                        row["updates_per_s"] = (
                            (int(state.step) - start_step) * n / max(compute_seconds, 1e-9)
                        )
                        diag.write(row)
                    if bar is not None:
                        _update_bar(
                            bar, state, n, int(state.step) - start_step, compute_seconds
                        )
                    if status == REACHED_T_STOP:
                        break
                    if status == NOT_FINITE:
                        self._fail(state, nbr)
                    if status == LIST_INVALID:
                        if steps_since_build == 0:
                            self.nbrs.widen_skin()
                        nbr = self.nbrs.build(state, target)
                        steps_since_build = 0
                self.write_snapshot(state, index)
        finally:
            if bar is not None:
                bar.close()
            if diag:
                diag.close()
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
        self.write_run_json(result, "finished")
        return result

    def steps(self, n_steps: int, state: State | None = None) -> State:
        """Take exactly ``n_steps`` steps (no output, no time limit) from ``state`` or the
        settled set-up, rebuilding neighbour lists as needed; for scripts and tests."""
        if state is None:
            check_state(self.setup.state, self.config)
            state = settle(
                self.config, self.params, self.setup.state, self.nbrs, self._init
            )
        if n_steps <= 0:
            return state
        state = _own(state)
        target = int(state.step) + n_steps
        t_inf = jnp.asarray(np.inf, dtype=state.time.dtype)
        nbr = self.nbrs.build(state, t_inf)
        stop = jnp.asarray(target, dtype=jnp.int32)
        while int(state.step) < target:
            before = int(state.step)
            state, status = self._advance(state, self.params, nbr, t_inf, stop)
            status = int(status)
            if status == NOT_FINITE:
                self._fail(state, nbr)
            if status == LIST_INVALID:
                if int(state.step) == before:
                    self.nbrs.widen_skin()
                nbr = self.nbrs.build(state, t_inf)
        return state

    def _fail(self, state: State, nbr: NeighbourList):
        """Locate the first non-finite value of the rejected step and stop."""
        t_stop = jnp.asarray(np.inf, dtype=state.time.dtype)
        trial = jax.jit(self._step)(state, self.params, nbr, t_stop).state
        found = _non_finite_fields(trial)
        saved = self.write_snapshot(state, name="last_good.hdf5")
        step = int(state.step) + 1
        names = ", ".join(f[0] for f in found) or "unknown"
        self.write_run_json(None, f"failed: non-finite {names} at step {step}")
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


def _update_bar(bar, state: State, n: int, steps: int, seconds: float):
    bar.n = float(state.time)
    bar.set_postfix_str(
        f"step={int(state.step)} dt={float(state.dt):.3g} "
        f"updates/s={steps * n / max(seconds, 1e-9):.3g}",
        refresh=False,
    )
    bar.refresh()


def run(setup: Setup, run_dir=None, **kwargs) -> RunResult:
    """Run a set-up to its last output time (see :class:`Run`)."""
    return Run(setup, run_dir, **kwargs).execute()
