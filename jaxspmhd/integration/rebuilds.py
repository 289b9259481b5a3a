"""The step and loop that both the traced run (:func:`~jaxspmhd.integration.simulate`)
and the command-line driver (:mod:`jaxspmhd.run.driver`) integrate with: a KDK step on
a neighbour list that is rebuilt inside the compiled loop whenever the next step's
drifted positions leave its skin, so there is one integrator, whichever loop drives it.

The list build is the caller's ``rebuild(aux, position, h) -> (list, aux)``: the JAX cell
list or the host search through ``jax.pure_callback`` (:mod:`jaxspmhd.neighbours`), with
``aux`` whatever the caller records of each build (the traced run's :class:`RunFlags`,
the driver's build count and overflow flag).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

from jaxspmhd.core.batch import every_member, keep_valid
from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.integration.blocks import BlockCycle
from jaxspmhd.integration.kdk import StepResult, drifted_positions
from jaxspmhd.integration.loops import (
    LIST_INVALID,
    LIST_OVERFLOW,
    NOT_FINITE,
    REACHED_T_STOP,
    RUNNING,
)
from jaxspmhd.neighbours.lists import NeighbourList, covering_list

Rebuild = Callable[[Any, jax.Array, jax.Array], tuple[NeighbourList, Any]]


def step_rebuilding(
    config: Config,
    step,
    state: State,
    params: Params,
    nbr: NeighbourList,
    aux,
    t_stop,
    rebuild: Rebuild,
    batch_axis: str | None = None,
) -> tuple[StepResult, NeighbourList, Any]:
    """One ``step`` from ``state`` to at most ``t_stop``, the list rebuilt first when the
    step's drifted positions (:func:`drifted_positions`) leave its skin with today's h.

    A step refused because h grew past the skin within it is taken again on a list
    rebuilt at the larger h (which covers it), as one traced step; a refusal even then
    is returned (``list_valid`` False). Returns (the step's result, the list it used,
    ``aux``).

    ``batch_axis``: the ``axis_name`` of an enclosing ``jax.vmap`` whose members take
    one step sequence (:func:`~jaxspmhd.integration.simulate.simulate`). The list
    choices are then made for all members at once (every member rebuilds when one
    must, and a second attempt is made when one member needs it, each member keeping
    its first result if that was valid), so they stay branches; without it, a
    predicate on batched positions turns each into a select that rebuilds and steps
    twice for every member."""
    if isinstance(step, BlockCycle):
        # a cycle of block timesteps rebuilds the list at its own substeps
        return step.cycle(state, params, nbr, aux, t_stop, rebuild, batch_axis)
    box, support = config.box, config.kernel.support
    x_new = drifted_positions(config, params, state, t_stop)

    def attempt(nbr, aux, h_build, force):
        nbr, aux = covering_list(
            nbr, aux, x_new, h_build, box, support, rebuild, ~force, batch_axis
        )
        return step(state, params, nbr, t_stop), nbr, aux

    result, nbr, aux = attempt(nbr, aux, state.smoothing_length, jnp.asarray(False))
    # Only the list decides a second attempt: a predicate that depends on batched
    # values (finiteness does, under vmap over parameters) would turn the cond into a
    # select that takes both branches.
    h_grown = jnp.maximum(result.state.smoothing_length, state.smoothing_length)

    def again(r, n, a):
        second = attempt(n, a, h_grown, jnp.asarray(True))
        if batch_axis is None:
            return second
        return keep_valid(r.list_valid, (r, n, a), second)

    return lax.cond(
        every_member(result.list_valid, batch_axis),
        lambda r, n, a: (r, n, a),
        again,
        result,
        nbr,
        aux,
    )


class Chunk(NamedTuple):
    """Result of :func:`advance_rebuilding`: the last good state, the list in use, the
    loop's status (:class:`~jaxspmhd.integration.loops.Status`), the steps taken and the
    caller's ``aux`` after every build."""

    state: State
    nbr: NeighbourList
    status: jax.Array
    taken: jax.Array
    aux: Any


def advance_rebuilding(
    config: Config,
    step,
    state: State,
    params: Params,
    nbr: NeighbourList,
    aux,
    t_stop,
    max_steps,
    rebuild: Rebuild,
    overflowed: Callable[[Any], jax.Array],
    *,
    step_stop=None,
) -> Chunk:
    """Steps of :func:`step_rebuilding` under ``lax.while_loop`` until ``t_stop``, step
    ``step_stop`` or ``max_steps`` steps (may be traced), or the first step not taken:
    one that gives a non-finite value (``NOT_FINITE``), one whose list did not fit its
    capacities (``overflowed(aux)``: ``LIST_OVERFLOW``; the caller rebuilds with larger
    ones) or one that the list does not cover even rebuilt (``LIST_INVALID``). The
    state is held at the last step taken. Forward only (no reverse derivative)."""
    step_stop = jnp.iinfo(jnp.int32).max if step_stop is None else step_stop

    def done(s):
        return (s.time >= t_stop) | (s.step >= step_stop)

    def cond(chunk: Chunk):
        return (chunk.status == RUNNING) & (chunk.taken < max_steps)

    def body(chunk: Chunk) -> Chunk:
        result, nbr, aux = step_rebuilding(
            config,
            step,
            chunk.state,
            params,
            chunk.nbr,
            chunk.aux,
            t_stop,
            rebuild,
        )
        status = jnp.select(
            [overflowed(aux), ~result.finite, ~result.list_valid, done(result.state)],
            [LIST_OVERFLOW, NOT_FINITE, LIST_INVALID, REACHED_T_STOP],
            RUNNING,
        ).astype(jnp.int32)
        accept = status <= REACHED_T_STOP
        kept = jax.tree_util.tree_map(
            lambda new, old: jnp.where(accept, new, old), result.state, chunk.state
        )
        return Chunk(kept, nbr, status, chunk.taken + accept.astype(jnp.int32), aux)

    start = jnp.where(done(state), REACHED_T_STOP, RUNNING).astype(jnp.int32)
    return lax.while_loop(
        cond, body, Chunk(state, nbr, start, jnp.asarray(0, jnp.int32), aux)
    )
