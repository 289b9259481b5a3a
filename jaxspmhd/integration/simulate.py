"""A whole run as one pure JAX function of (initial state, parameters): the KDK steps to
each output time, the neighbour list rebuilt inside the traced loop whenever the next
step leaves its skin (:mod:`jaxspmhd.neighbours.jax_cells`), and the diagnostics at the
output times. ``jax.jit``, ``jax.vmap``, ``jax.grad``/``jax.vjp`` and ``jax.jvp`` apply
to it (docs/method.md, "Differentiating a run").

Loops: one ``lax.scan`` over the output times; within each interval a scan of
``max_steps`` steps in which a step is taken only while t < t_out (``lax.cond``; later
iterations hold the state), the last step clipped to land on t_out. A ``while_loop``
would skip the held iterations but has no reverse derivative. Reverse mode stores only
checkpoints (``jax.checkpoint``): the interval's steps run in chunks of about
sqrt(max_steps), each recomputed in the backward pass, so memory grows as
n_outputs + sqrt(max_steps) states instead of the number of steps.

The timestep: the adaptive dt of each step enters the gradient only through the state
it produces; ``dt`` itself is held constant under differentiation
(``lax.stop_gradient``): the gradient is that of the discrete run with its step sequence
as the forward pass chose it. With a fixed ``dt`` the sequence does not depend on the
parameters at all, and the gradient is exact for that discrete map.

Capacities are fixed (the shapes of the compiled function); what the run needed is in
:class:`RunFlags`, and :func:`fits` / :func:`grown` tell the host whether to redo the call
with larger ones. Nothing is dropped silently.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.core.validation import SimulationError
from jaxspmhd.integration.kdk import make_step
from jaxspmhd.integration.rates import initialise
from jaxspmhd.integration.rebuilds import step_rebuilding
from jaxspmhd.neighbours.callback import build_callback_list
from jaxspmhd.neighbours.jax_cells import (
    CellGrid,
    CellReport,
    build_cell_list,
    cell_counts,
    cell_grid,
)
from jaxspmhd.neighbours.lists import build_neighbour_list, is_valid
from jaxspmhd.schemes import MagneticScheme

SEARCHES = ("jax", "callback")


def default_search() -> str:
    """The host numba search through ``pure_callback`` on the CPU, where it builds a
    list about 20 times faster than the JAX cell list (docs/performance.md); the JAX
    cell list on an accelerator, where a host build would copy the particles off the
    device at every rebuild."""
    return "callback" if jax.default_backend() == "cpu" else "jax"


@dataclasses.dataclass(frozen=True)
class Capacities:
    """The fixed shapes of a traced run's neighbour list (static, hashable):
    ``capacity`` neighbours per particle, ``cell_capacity`` particles per cell, the cell
    ``grid``, and the ``search`` that rebuilds the list: ``"callback"`` (the host numba
    search through ``jax.pure_callback``, :mod:`jaxspmhd.neighbours.callback`; it uses
    only ``capacity``) or ``"jax"`` (the cell list in JAX,
    :mod:`jaxspmhd.neighbours.jax_cells`)."""

    capacity: int
    cell_capacity: int
    grid: CellGrid
    search: str = "callback"

    def __post_init__(self):
        if self.search not in SEARCHES:
            raise ValueError(
                f"unknown search {self.search!r}; valid: {', '.join(SEARCHES)}"
            )

    @classmethod
    def for_state(
        cls,
        config: Config,
        state: State,
        *,
        margin: float = 0.25,
        h_growth: float = 1.25,
        search: str | None = None,
    ) -> Capacities:
        """Capacities for ``state`` with headroom: cells of ``h_growth`` times today's
        largest search radius, and ``margin`` more room than today's fullest row and
        cell (counted on the host). ``search``: the list build, by default the faster
        on the backend in use (:func:`default_search`)."""
        support = config.kernel.support
        x = np.asarray(state.position, dtype=np.float64)
        h = np.asarray(state.smoothing_length, dtype=np.float64)
        radius = support * float(h.max()) * (1.0 + config.skin)
        grid = cell_grid(config.box, h_growth * radius, x)
        nbr = build_neighbour_list(x, h, config.box, support, config.skin)
        rows = int(nbr.required_capacity)
        fullest = int(np.max(cell_counts(grid, x)))
        return cls(
            capacity=_round_up((1.0 + margin) * rows),
            cell_capacity=_round_up((1.0 + margin) * fullest),
            grid=grid,
            search=search or default_search(),
        )


def _round_up(value: float, multiple: int = 8) -> int:
    return int(math.ceil(max(value, 1.0) / multiple) * multiple)


class RunFlags(NamedTuple):
    """What a traced run needed and met (arrays; maxima over every build and step)."""

    required_capacity: jax.Array  # () int32 longest neighbour row
    required_cell_capacity: jax.Array  # () int32 fullest cell
    cell_too_small: jax.Array  # () bool a search radius outgrew the cells
    list_invalid: jax.Array  # () bool h outgrew even a list rebuilt at the new h
    not_finite: jax.Array  # () bool a step gave non-finite values (state held)
    steps_exhausted: jax.Array  # () bool an output time was not reached
    rebuilds: jax.Array  # () int32 list builds in the run


class Simulation(NamedTuple):
    """Result of :func:`simulate`: the final state, the diagnostics at each output time
    (a dict of (n_outputs,) arrays, plus ``observe``'s output stacked on a leading axis
    under ``"observed"``), and the run's :class:`RunFlags`."""

    state: State
    history: dict[str, Any]
    flags: RunFlags


def diagnostics(state: State) -> dict[str, jax.Array]:
    """Traced diagnostics of ``state``: t, step, E_kin = sum m v^2 / 2, E_therm =
    sum m u, E_mag = sum m |B|^2 / (2 rho), mass-weighted mean |B|, and the mean and
    maximum of h |div B| / |B| (0 where B = 0); B is the state's field (B = curl A for
    the vector potential, unsmoothed)."""
    m = state.mass
    b2 = jnp.sum(state.magnetic_field**2, axis=-1)
    positive = b2 > 0
    b_abs = jnp.where(positive, jnp.sqrt(jnp.where(positive, b2, 1.0)), 0.0)
    err = jnp.where(
        positive,
        state.smoothing_length
        * jnp.abs(state.magnetic_divergence)
        / jnp.where(positive, b_abs, 1.0),
        0.0,
    )
    return {
        "t": state.time,
        "step": state.step,
        "E_kin": 0.5 * jnp.sum(m * jnp.sum(state.velocity**2, axis=-1)),
        "E_therm": jnp.sum(m * state.internal_energy),
        "E_mag": jnp.sum(m * b2 / (2.0 * state.density)),
        "mean_B": jnp.sum(m * b_abs) / jnp.sum(m),
        "divB_err_mean": jnp.mean(err),
        "divB_err_max": jnp.max(err),
    }


def _build(config: Config, capacities: Capacities, position, smoothing_length):
    if capacities.search == "callback":
        nbr, required = build_callback_list(
            position,
            smoothing_length,
            config.box,
            config.kernel.support,
            config.skin,
            capacity=capacities.capacity,
        )
        return nbr, CellReport(required, jnp.asarray(0, jnp.int32), jnp.asarray(False))
    return build_cell_list(
        position,
        smoothing_length,
        config.box,
        config.kernel.support,
        config.skin,
        grid=capacities.grid,
        capacity=capacities.capacity,
        cell_capacity=capacities.cell_capacity,
        batch_size=config.batch_size,
    )


def _merge(flags: RunFlags, report) -> RunFlags:
    return flags._replace(
        required_capacity=jnp.maximum(flags.required_capacity, report.required_capacity),
        required_cell_capacity=jnp.maximum(
            flags.required_cell_capacity, report.required_cell_capacity
        ),
        cell_too_small=flags.cell_too_small | report.cell_too_small,
        rebuilds=flags.rebuilds + 1,
    )


def _chunks(max_steps: int) -> tuple[int, int]:
    """(chunks, steps per chunk) with both near sqrt(max_steps)."""
    per_chunk = max(1, int(math.ceil(math.sqrt(max_steps))))
    return int(math.ceil(max_steps / per_chunk)), per_chunk


def simulate(
    config: Config,
    scheme: MagneticScheme,
    state: State,
    params: Params,
    output_times: jax.Array | np.ndarray,
    *,
    capacities: Capacities,
    max_steps: int,
    dt: float | jax.Array | None = None,
    observe: Callable[[State], Any] | None = None,
    checkpoint: bool = True,
    initialised: bool = False,
    batch_axis: str | None = None,
) -> Simulation:
    """Run ``state`` to each of ``output_times`` (increasing, >= the state's time).

    Args:
      config: the static configuration.
      scheme: the magnetic scheme (as for :func:`make_step`).
      state: the initial state (built by a problem; its rates are filled here unless
        ``initialised``).
      params: the physical parameters (any leaf may be traced: vmapped or
        differentiated).
      output_times: (n_outputs,) times; the history holds the diagnostics there.
      capacities: the neighbour list's fixed shapes (:meth:`Capacities.for_state`).
      max_steps: the most steps taken per output interval (static); an interval not
        finished within them sets ``flags.steps_exhausted``.
      dt: ``None`` for the adaptive timestep (held constant under differentiation),
        or a fixed step (scalar, may be traced).
      observe: optional ``observe(state) -> pytree`` recorded at each output time.
      checkpoint: recompute the steps in reverse mode instead of storing them.
      initialised: the state's rates and dt are already filled (no settling).
      batch_axis: the ``axis_name`` of an enclosing ``jax.vmap`` whose members take
        one step sequence: each step's dt is the smallest of the members'
        (``lax.pmin``), and a member that meets a non-finite value is flagged but not
        held. What the batched parameters do not change then stays one value for all
        members — a kinematic run's positions, h and so its neighbour list, its time
        and every loop predicate — so the members share their list builds and no
        ``lax.cond`` turns into a select of both branches. Where the positions differ
        (a dynamic run), each member keeps its own list, and the choices on them are
        made for all at once: every member rebuilds when one must, and under block
        timesteps the members share each particle's bin (the smallest of theirs).
    Returns:
      :class:`Simulation` (final state, history, flags).
    """
    step = make_step(config, scheme)
    output_times = jnp.asarray(output_times, dtype=state.position.dtype)

    nbr, report = _build(config, capacities, state.position, state.smoothing_length)
    flags = RunFlags(
        required_capacity=jnp.asarray(0, jnp.int32),
        required_cell_capacity=jnp.asarray(0, jnp.int32),
        cell_too_small=jnp.asarray(False),
        list_invalid=jnp.asarray(False),
        not_finite=jnp.asarray(False),
        steps_exhausted=jnp.asarray(False),
        rebuilds=jnp.asarray(0, jnp.int32),
    )
    flags = _merge(flags, report)
    if not initialised:
        state, nbr, flags = _settle(config, scheme, params, state, nbr, flags, capacities)
    state = _set_dt(state, dt, batch_axis)

    def one_step(carry, t_out):
        state, nbr, flags = carry

        def take(carry):
            state, nbr, flags = carry

            def rebuild(flags, position, h):
                new, report = _build(config, capacities, position, h)
                return new, _merge(flags, report)

            result, nbr, flags = step_rebuilding(
                config, step, state, params, nbr, flags, t_out, rebuild, batch_axis
            )
            # A batch with one step sequence holds a step only for the list, which
            # all members share; its members' failures are flags.
            ok = result.list_valid
            if batch_axis is None:
                ok = ok & result.finite
            new_state = jax.tree_util.tree_map(
                lambda a, b: jnp.where(ok, a, b),
                _set_dt(result.state, dt, batch_axis),
                state,
            )
            flags = flags._replace(
                list_invalid=flags.list_invalid | ~result.list_valid,
                not_finite=flags.not_finite | ~result.finite,
            )
            return new_state, nbr, flags

        # A failed member holds its state (``ok`` above) rather than ending the loop,
        # so the predicate stays unbatched when only the parameters are batched.
        return lax.cond(state.time < t_out, take, lambda c: c, carry)

    if checkpoint:
        # The chunk's backward pass keeps one state per step and the pair loops of one
        # step at a time (recomputed), not the pair residuals of the whole chunk.
        one_step = jax.checkpoint(one_step)
    n_chunks, per_chunk = _chunks(max_steps)

    def chunk(carry, t_out):
        def body(c, _):
            return one_step(c, t_out), None

        carry, _ = lax.scan(body, carry, None, length=per_chunk)
        return carry

    if checkpoint:
        chunk = jax.checkpoint(chunk)

    def interval(carry, t_out):
        def body(c, _):
            return chunk(c, t_out), None

        carry, _ = lax.scan(body, carry, None, length=n_chunks)
        state, nbr, flags = carry
        flags = flags._replace(steps_exhausted=flags.steps_exhausted | (state.time < t_out))
        record = diagnostics(state)
        if observe is not None:
            record["observed"] = observe(state)
        return (state, nbr, flags), record

    if checkpoint:
        interval = jax.checkpoint(interval)
    (state, _, flags), history = lax.scan(interval, (state, nbr, flags), output_times)
    return Simulation(state, history, flags)


def _settle(config, scheme, params, state, nbr, flags, capacities, rounds: int = 4):
    """Solve h and fill the rates of a fresh state, rebuilding the list at the solved h
    until it covers it (the driver's ``settle``, as a fixed number of masked rounds
    with one traced evaluation)."""
    box, support = config.box, config.kernel.support

    def round_(carry, _):
        def redo(carry):
            new, nbr, flags, _, first = carry
            h = jnp.where(first, state.smoothing_length, new.smoothing_length)

            def rebuild(args):
                nbr, flags = args
                nbr, report = _build(config, capacities, state.position, h)
                return nbr, _merge(flags, report)

            nbr, flags = lax.cond(first, lambda a: a, rebuild, (nbr, flags))
            new = initialise(config, params, state.replace(smoothing_length=h), nbr, scheme)
            valid = is_valid(nbr, new.position, new.smoothing_length, box, support)
            return new, nbr, flags, valid, jnp.asarray(False)

        return lax.cond(carry[3], lambda c: c, redo, carry), None

    start = (state, nbr, flags, jnp.asarray(False), jnp.asarray(True))
    (new, nbr, flags, done, _), _ = lax.scan(round_, start, None, length=rounds)
    return new, nbr, flags._replace(list_invalid=flags.list_invalid | ~done)


def _set_dt(state: State, dt, batch_axis: str | None = None) -> State:
    """The state with the step the run takes next: its adaptive dt (held constant
    under differentiation) or the fixed ``dt``; over a ``batch_axis``, the smallest of
    the members' finite steps."""
    if dt is not None:
        # not derived from the state's own dt, which depends on the parameters: a
        # fixed step stays one value for all members of a batch
        return state.replace(dt=jnp.broadcast_to(jnp.asarray(dt, state.dt.dtype), ()))
    step = lax.stop_gradient(state.dt)
    if batch_axis is not None:
        step = lax.pmin(jnp.where(jnp.isfinite(step), step, jnp.inf), batch_axis)
    return state.replace(dt=step)


def fits(flags: RunFlags, capacities: Capacities) -> bool:
    """Host check after a call: whether the run's lists fitted its capacities (every
    member of a batch). ``list_invalid`` (h outgrew the skin in one step) asks for a
    larger ``Config.skin``; it is not a capacity and is raised by the caller."""
    return bool(
        np.all(np.asarray(flags.required_capacity) <= capacities.capacity)
        and np.all(np.asarray(flags.required_cell_capacity) <= capacities.cell_capacity)
        and not np.any(np.asarray(flags.cell_too_small))
    )


def grown(
    flags: RunFlags, capacities: Capacities, config: Config, state: State
) -> Capacities:
    """Capacities large enough for what ``flags`` report, with 25% headroom (and twice
    the cell size when a search radius outgrew the cells)."""
    grid = capacities.grid
    cell_capacity = capacities.cell_capacity
    if np.any(np.asarray(flags.cell_too_small)):
        grid = cell_grid(config.box, 2.0 * min(grid.cell_size), np.asarray(state.position))
        cell_capacity *= 8
    return Capacities(
        capacity=max(
            capacities.capacity,
            _round_up(1.25 * int(np.max(np.asarray(flags.required_capacity)))),
        ),
        cell_capacity=max(
            cell_capacity,
            _round_up(1.25 * int(np.max(np.asarray(flags.required_cell_capacity)))),
        ),
        grid=grid,
        search=capacities.search,
    )


def redo_until_fits(
    call: Callable[[Capacities], tuple[Any, RunFlags]],
    capacities: Capacities,
    config: Config,
    state: State,
    *,
    attempts: int = 4,
):
    """Call ``call(capacities)`` (any transformed run returning its flags as second
    output) and redo it with grown capacities until the lists fit. Returns
    (output, flags, capacities used)."""
    for _ in range(attempts):
        output, flags = call(capacities)
        if fits(flags, capacities):
            return output, flags, capacities
        capacities = grown(flags, capacities, config, state)
    raise SimulationError(f"neighbour capacities still too small after {attempts} attempts")
