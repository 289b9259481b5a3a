"""Kick-drift-kick leapfrog with a global adaptive timestep, as a step factory in the
style of jax-cfd: ``make_step(config, scheme)`` returns the pure
``step(state, params, nbr, t_stop) -> StepResult``. A step that would leave the
neighbour list's validity is refused before its rates are computed."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.integration.rates import (
    _with_rates,
    compute_rates,
    initialise,
    viscosity_alpha,
)
from jaxspmhd.neighbours import lists as neighbours
from jaxspmhd.neighbours.lists import NeighbourList
from jaxspmhd.schemes import HYDRO


class StepResult(NamedTuple):
    """One step's outcome: the new state, whether the neighbour list still covers it
    (with the new h) and whether every evolved field is finite."""

    state: State
    list_valid: jax.Array
    finite: jax.Array


def all_finite(state: State) -> jax.Array:
    """Whether every evolved field of ``state`` is finite (the collisionless
    particles' positions and velocities included)."""
    dark = state.collisionless
    leaves = (
        state.position,
        state.velocity,
        state.internal_energy,
        state.smoothing_length,
        state.density,
        state.acceleration,
        state.magnetic,
        state.cleaning,
        state.dt,
        *(() if dark is None else (dark.position, dark.velocity)),
    )
    return jnp.all(jnp.asarray([jnp.all(jnp.isfinite(leaf)) for leaf in leaves]))


def drifted_positions(config: Config, params: Params, state: State, t_stop):
    """x^{n+1} of the next step: x^n + dt (v^n + dt a^n / 2), dt = min(dt, t_stop - t),
    or the midpoint rule along the imposed flow in kinematic mode (the flow's own
    ``drift`` where it has one; x^n itself with ``fixed_particles``). It depends only on
    the state, so the driver builds each neighbour list at the positions where the next
    step computes its rates (the skin then has only h changes and later steps to cover).
    """
    dt = jnp.minimum(state.dt, t_stop - state.time)
    half = 0.5 * dt
    kinematic = config.prescribed_velocity
    if kinematic is None:
        x_new = state.position + dt * (state.velocity + half * state.acceleration)
    elif config.fixed_particles:
        return state.position
    elif hasattr(kinematic, "drift"):
        # A flow that knows its own trajectories (``drift(x, t, dt, params)``).
        x_new = kinematic.drift(state.position, state.time, dt, params)
    else:
        x_mid = state.position + half * kinematic(state.position, state.time, params)
        x_new = state.position + dt * kinematic(x_mid, state.time + half, params)
    return config.box.wrap(x_new)


def make_step(
    config: Config,
    scheme=HYDRO,
) -> Callable[[State, Params, NeighbourList, jax.Array], StepResult]:
    """Build the pure KDK step for ``config`` and the magnetic ``scheme``
    (:mod:`jaxspmhd.schemes`; default pure hydrodynamics).

    v^{n+1/2} = v^n + dt/2 a^n;  x^{n+1} = x^n + dt v^{n+1/2};  rates at x^{n+1} with the
    predicted v* = v^{n+1/2} + dt/2 a^n;  v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}; the same for
    u, the magnetic variable, its cleaning scalar and the viscosity switch. dt is the
    state's dt clipped so as not to pass ``t_stop``.

    With ``config.timestep_levels`` > 0 the step is a cycle of block timesteps
    (:class:`~jaxspmhd.integration.blocks.BlockCycle`).
    """
    if config.timestep_levels:
        from jaxspmhd.integration.blocks import BlockCycle

        return BlockCycle(config, scheme)
    box = config.box
    support = config.kernel.support
    kinematic = config.prescribed_velocity

    def step(state: State, params: Params, nbr: NeighbourList, t_stop) -> StepResult:
        """Checks first whether the drifted positions stay inside the list's skin (with
        the old h), so a step the list cannot cover is refused before its rates are
        computed; the exact check with the new h follows the step."""
        x_new = drifted_positions(config, params, state, t_stop)
        likely = neighbours.is_valid(nbr, x_new, state.smoothing_length, box, support)
        refused = StepResult(state, jnp.asarray(False), jnp.asarray(True))
        return lax.cond(
            likely,
            lambda s: full_step(s, params, nbr, t_stop, x_new),
            lambda s: refused,
            state,
        )

    def full_step(
        state: State, params: Params, nbr: NeighbourList, t_stop, x_new
    ) -> StepResult:
        """The KDK step; ``x_new`` is the state's drifted positions."""
        dt = jnp.minimum(state.dt, t_stop - state.time)
        lands = state.dt >= t_stop - state.time
        t_new = jnp.where(lands, t_stop, state.time + dt)
        half = 0.5 * dt
        u_half = state.internal_energy + half * state.energy_rate
        alpha_half = state.viscosity_alpha + half * state.alpha_rate
        mag_half = state.magnetic + half * state.magnetic_rate
        clean_half = state.cleaning + half * state.cleaning_rate
        if kinematic is None:
            v_half = state.velocity + half * state.acceleration
            v_pred = v_half + half * state.acceleration
        else:
            v_pred = kinematic(x_new, t_new, params)
        predicted = state.replace(
            position=x_new,
            velocity=v_pred,
            internal_energy=u_half + half * state.energy_rate,
            viscosity_alpha=alpha_half + half * state.alpha_rate,
            magnetic=mag_half + half * state.magnetic_rate,
            cleaning=clean_half + half * state.cleaning_rate,
        )
        dark = state.collisionless
        if dark is not None:
            # the same kick-drift for the collisionless particles, gravity only
            dark_v_half = dark.velocity + half * dark.acceleration
            dark = dark.replace(
                position=box.wrap(dark.position + dt * dark_v_half),
                velocity=dark_v_half + half * dark.acceleration,
            )
            predicted = predicted.replace(collisionless=dark)
        rates = compute_rates(config, params, predicted, nbr, t_new, scheme)
        if dark is not None:
            dark = dark.replace(
                velocity=dark_v_half + half * rates.collisionless_acceleration
            )
        velocity = v_pred if kinematic is not None else v_half + half * rates.acceleration
        alpha = alpha_half + half * rates.alpha_rate
        if config.viscosity_switch:
            alpha = jnp.clip(alpha, params.alpha_min, params.alpha)
        else:
            alpha = viscosity_alpha(config, params, state)
        new = _with_rates(
            state.replace(
                position=x_new,
                velocity=velocity,
                internal_energy=u_half + half * rates.energy_rate,
                viscosity_alpha=alpha,
                magnetic=mag_half + half * rates.magnetic_rate,
                cleaning=clean_half + half * rates.cleaning_rate,
                time=t_new,
                step=state.step + 1,
                collisionless=dark,
            ),
            rates,
            params,
            config,
        )
        valid = neighbours.is_valid(nbr, x_new, rates.smoothing_length, box, support)
        finite = all_finite(new)
        return StepResult(new, valid, finite)

    return step


class Solver(NamedTuple):
    """A scheme's two pure functions with the same leading arguments, as optax's
    ``GradientTransformation(init, update)``: ``init(state, params, nbr)`` fills the
    rates and first dt of a fresh state; ``step(state, params, nbr, t_stop)`` takes one
    KDK step (:func:`make_step`)."""

    init: Callable[[State, Params, NeighbourList], State]
    step: Callable[[State, Params, NeighbourList, jax.Array], StepResult]


def make_solver(config: Config, scheme=HYDRO) -> Solver:
    """The ``Solver(init, step)`` of ``config`` and the magnetic ``scheme``."""

    def init(state: State, params: Params, nbr: NeighbourList) -> State:
        return initialise(config, params, state, nbr, scheme)

    return Solver(init, make_step(config, scheme))
