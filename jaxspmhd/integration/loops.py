"""Loops over steps on one neighbour list: ``advance`` (a fixed-length ``lax.scan``,
reverse-differentiable) and ``advance_while`` (a ``lax.while_loop`` that ends at the
first step not taken); the driver's loop, which rebuilds the list inside it, is
:func:`~jaxspmhd.integration.rebuilds.advance_rebuilding`. A step the neighbour list
does not cover, or one that gives a non-finite value, is not taken: the state is held
and the returned :class:`Status` says why, and :func:`check_status` turns a status
the caller cannot continue from into an error."""

from __future__ import annotations

import enum

import jax
import jax.numpy as jnp
from jax import lax

from jaxspmhd.core.state import Params, State
from jaxspmhd.core.validation import SimulationError
from jaxspmhd.neighbours.lists import NeighbourList


class Status(enum.IntEnum):
    """Why a loop over steps ended (returned as an int32 array; compare with these)."""

    RUNNING = 0
    REACHED_T_STOP = 1
    LIST_INVALID = 2
    NOT_FINITE = 3
    LIST_OVERFLOW = 4


RUNNING, REACHED_T_STOP, LIST_INVALID, NOT_FINITE, LIST_OVERFLOW = (
    Status.RUNNING,
    Status.REACHED_T_STOP,
    Status.LIST_INVALID,
    Status.NOT_FINITE,
    Status.LIST_OVERFLOW,
)


def check_status(status, *, allow_running: bool = False) -> Status:
    """Host-side check of a loop's status: returns it as a :class:`Status`, or raises
    :class:`SimulationError` when the loop stopped at a step the neighbour list does not
    cover (``LIST_INVALID``: rebuild the list and continue) or at a non-finite value,
    and, unless ``allow_running``, when it ran out of steps before its stop."""
    value = Status(int(status))
    if value == Status.LIST_INVALID:
        raise SimulationError(
            "the neighbour list does not cover the next step (status LIST_INVALID): "
            "rebuild the list (build_neighbour_list) and continue from the returned state"
        )
    if value == Status.NOT_FINITE:
        raise SimulationError("the next step gives non-finite values (status NOT_FINITE)")
    if value == Status.LIST_OVERFLOW:
        raise SimulationError(
            "a neighbour list rebuilt in the loop outgrew its capacities "
            "(status LIST_OVERFLOW): rebuild it with larger ones and continue"
        )
    if value == Status.RUNNING and not allow_running:
        raise SimulationError("the loop ended before its stop (status RUNNING)")
    return value


def _attempt(step, current: State, params, nbr, t_stop, step_stop):
    """One step from ``current``: (state to keep, status). The state is ``current``
    itself unless the step was accepted (finite, list valid)."""
    result = step(current, params, nbr, t_stop)
    new_status = jnp.where(
        ~result.finite,
        NOT_FINITE,
        jnp.where(
            ~result.list_valid,
            LIST_INVALID,
            jnp.where(_done(result.state, t_stop, step_stop), REACHED_T_STOP, RUNNING),
        ),
    )
    accept = new_status <= REACHED_T_STOP
    kept = jax.tree_util.tree_map(
        lambda new, old: jnp.where(accept, new, old), result.state, current
    )
    return kept, new_status.astype(jnp.int32)


def _done(state: State, t_stop, step_stop):
    return (state.time >= t_stop) | (state.step >= step_stop)


def _no_step_limit(step_stop):
    return jnp.iinfo(jnp.int32).max if step_stop is None else step_stop


def advance(
    step,
    state: State,
    params: Params,
    nbr: NeighbourList,
    t_stop,
    n_steps: int,
    step_stop=None,
):
    """Up to ``n_steps`` steps under ``lax.scan``, stopping (holding the state) at t_stop
    or when ``state.step`` reaches ``step_stop``, at the first step that the neighbour
    list does not cover, or at a non-finite value.

    Returns (state, status) with status one of RUNNING, REACHED_T_STOP, LIST_INVALID,
    NOT_FINITE; the state is the last good one. Reverse-differentiable;
    :func:`advance_while` has the same results and skips the held iterations.
    """
    step_stop = _no_step_limit(step_stop)

    def body(carry, _):
        current, status = carry
        carry = lax.cond(
            status == RUNNING,
            lambda c: _attempt(step, c, params, nbr, t_stop, step_stop),
            lambda c: (c, status),
            current,
        )
        return carry, None

    start = jnp.where(_done(state, t_stop, step_stop), REACHED_T_STOP, RUNNING)
    (state, status), _ = lax.scan(
        body, (state, start.astype(jnp.int32)), None, length=n_steps
    )
    return state, status


def advance_while(
    step,
    state: State,
    params: Params,
    nbr: NeighbourList,
    t_stop,
    max_steps,
    step_stop=None,
):
    """:func:`advance` as a ``lax.while_loop``: the loop ends at the first step that
    does not return RUNNING (or after ``max_steps``, which may be traced), so a chunk
    cut short by the list costs no held iterations (each of which copies the state:
    0.02 s of a 0.15 s step at 32^3, where lists last one step). Forward only (while
    loops have no reverse-mode derivative)."""
    step_stop = _no_step_limit(step_stop)

    def cond(carry):
        _, status, taken = carry
        return (status == RUNNING) & (taken < max_steps)

    def body(carry):
        current, _, taken = carry
        kept, status = _attempt(step, current, params, nbr, t_stop, step_stop)
        return kept, status, taken + 1

    start = jnp.where(_done(state, t_stop, step_stop), REACHED_T_STOP, RUNNING)
    state, status, _ = lax.while_loop(
        cond, body, (state, start.astype(jnp.int32), jnp.asarray(0, jnp.int32))
    )
    return state, status
