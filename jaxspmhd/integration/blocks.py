"""Power-of-two block timesteps (individual timesteps, as GADGET-2, Phantom and SWIFT
use them), taken as one step of the run: a cycle of 2^L substeps of a base step dt_b in
which each particle advances with its own step 2^k dt_b, so that the few particles that
need a short step do not set it for all the others.

The cycle starts and ends with every particle synchronised (its rates fresh), so it
takes and returns the same :class:`~jaxspmhd.core.state.State` as a global step, the
neighbour list is rebuilt inside it as the substeps need, and snapshots, restarts, the
driver and the traced run are those of global steps.

- Base step: dt_b = dt_min / 2, with dt_min the smallest particle step
  (:func:`~jaxspmhd.integration.rates.particle_timestep`, the criteria of the global
  step per particle), so that a particle whose step halves within the cycle can follow
  it; a cycle that would pass ``t_stop`` is shortened to land on it. L levels give
  steps from dt_min / 2 to 2^(L-1) dt_min.
- Bins: particle i takes k_i = floor(log2(dt_i / dt_b)), at most L, lowered until it is
  at most two bins above every neighbour (Saitoh & Makino 2009, MNRAS 697, L99), so a
  particle on a long step cannot be hit unawares by a shock from a short-step region.
- Substep s: every particle drifts, x += dt_b v_half_i, with v_half_i = v_i +
  Delta_i a_i / 2 from the start of its step (Delta_i = 2^k_i dt_b). The particles
  whose step ends with the substep are active: their rates are computed on the fields
  of all particles predicted to that time (q_i + tau_i dq_i/dt, tau_i the time since
  particle i's step began, as the global step predicts v, u and the field), with the
  inactive particles' density, h and Omega, and the vector potential's unsmoothed and
  smoothed B (evaluated for all at the cycle's start), held from their last update.
  Each active particle takes the closing kick of its step and the opening kick of the
  next (KDK, :mod:`~jaxspmhd.integration.kdk`, with its own Delta_i), and may move to a
  smaller bin (its new dt_i, two above its neighbours); it moves to a larger one only
  at the next cycle. The last substep ends every particle's step.
- The active set's rates (``Config.timestep_design``): ``"compacted"`` gathers the
  active particles' rows into the smallest of the capacities N, N/2, ..., N/32 that
  holds them (``lax.switch``; the density and force loops run over those rows only,
  :class:`~jaxspmhd.neighbours.lists.ActiveRows`), ``"masked"`` computes every particle
  and keeps the active ones' rates. A substep with no active particle computes nothing.
  Each capacity is a compiled branch, so a new list shape costs several global-step
  compilations; the driver grows the rows of block runs by an eighth at a time.
- Collisionless particles (a live halo) take bins of their own step
  C_force sqrt(epsilon / |a|), without the limiter (they have no SPH neighbours), drift
  with the gas each substep and, when active, are kicked with the self-gravity at their
  own positions; the compacted design asks the solver for the gravity of the active
  gas and collisionless particles only (``targets``). A solver whose cost follows its
  targets (the tree, which walks only the groups holding one) is called once per
  substep with every active particle, before the capacity switch, so the switch's
  branches share one compiled tree; any other (the direct sum, whose cost is the
  length of ``targets``) is called inside each branch with the active sets in the
  capacity of the same share of their sizes.
- An active particle's pair force (and its gravity) is not returned to its inactive
  neighbours within the substep, so momentum is kept only to the integration error,
  not to round-off.

Not supported: kinematic runs (one global step; ``Config`` refuses them). Under a plain
``jax.vmap`` over parameters the bins, and so the switch and every choice of a substep,
are batched and become selects that run every branch; with one step sequence for the
batch (``simulate(..., batch_axis=...)``) the members share the bins and each branch
runs once (docs/performance.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
from jax import lax

from jaxspmhd.core.batch import every_member, keep_valid, shared_min
from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.integration.kdk import StepResult, all_finite
from jaxspmhd.integration.rates import (
    Rates,
    collisionless_particle_timestep,
    collisionless_softening,
    compute_rates,
    gravity,
    particle_timestep,
    rate_fields,
    run_timestep,
    viscosity_alpha,
)
from jaxspmhd.neighbours.lists import (
    NeighbourList,
    covering_list,
    is_valid,
    neighbour_min,
)
from jaxspmhd.sph.operators import Density

LIMITER_BINS = 2  # a particle at most two bins (a factor 4 in dt) above its neighbours
SMALLEST_SHARE = 5  # compacted capacities N, N/2, ..., N / 2^5


def timestep_bins(dt, base, levels: int) -> jax.Array:
    """(N,) int32 k = floor(log2(dt / base)), clipped to 0..levels."""
    k = jnp.floor(jnp.log2(dt / base))
    return jnp.clip(k, 0, levels).astype(jnp.int32)


def limited_bins(
    bins, nbr: NeighbourList, levels: int, batch_axis: str | None = None
) -> jax.Array:
    """``bins`` lowered until none is more than LIMITER_BINS above a neighbour's
    (levels / 2 passes reach the fixed point: a particle d neighbours away from a bin-0
    one is held to at most 2 d). Over a ``batch_axis`` each particle takes the smallest
    bin of all members at every pass, so the bins hold every member's limit on its own
    list and are one value for the batch."""
    bins = shared_min(bins, batch_axis)
    for _ in range(levels // LIMITER_BINS + 1):
        bins = shared_min(
            jnp.minimum(bins, neighbour_min(bins, nbr) + LIMITER_BINS), batch_axis
        )
    return bins


def capacities(n: int, design: str) -> tuple[int, ...]:
    """The padded sizes of the active set, largest first (just N when masked)."""
    if design == "masked":
        return (n,)
    sizes = [n]
    for _ in range(SMALLEST_SHARE):
        smaller = -(-sizes[-1] // 2)
        if smaller < 64:
            break
        sizes.append(smaller)
    return tuple(sizes)


def _stale_rates(state: State, held: tuple) -> Rates:
    """The state's own rates, as a substep without active particles returns them;
    ``held`` is the (raw, force) B pair the cycle carries."""
    return Rates(
        state.density,
        state.smoothing_length,
        state.omega,
        state.acceleration,
        state.energy_rate,
        state.alpha_rate,
        state.signal_speed,
        state.magnetic_rate,
        state.cleaning_rate,
        held[1],
        state.magnetic_divergence,
        None if state.collisionless is None else state.collisionless.acceleration,
        held[0],
    )


@dataclass(frozen=True)
class BlockCycle:
    """One cycle of block timesteps for ``config`` (``timestep_levels`` > 0) and the
    magnetic ``scheme``; the step that :func:`~jaxspmhd.integration.kdk.make_step`
    returns for such a configuration.

    ``cycle(state, params, nbr, aux, t_stop, rebuild)`` is what the loops call
    (:func:`~jaxspmhd.integration.rebuilds.step_rebuilding`): ``rebuild(aux, x, h)``
    gives a list at the substep's positions when the current one does not cover them.
    Calling the object as a step, ``(state, params, nbr, t_stop)``, runs the cycle on
    ``nbr`` alone and refuses it (``list_valid`` False) at the first substep that ``nbr``
    does not cover.
    """

    config: Config
    scheme: Any

    def __call__(self, state: State, params: Params, nbr: NeighbourList, t_stop):
        return self.cycle(state, params, nbr, None, t_stop, None)[0]

    def cycle(
        self,
        state: State,
        params: Params,
        nbr,
        aux,
        t_stop,
        rebuild,
        batch_axis: str | None = None,
    ):
        """Returns (the cycle's :class:`StepResult`, the list in use, ``aux``).

        ``batch_axis``: the ``axis_name`` of an enclosing ``jax.vmap`` whose members
        take one step sequence. The members then share the bins (each particle the
        smallest of the members', :func:`limited_bins`), so the active set, its
        capacity and every substep's choices are one value for the batch and each
        branch runs once; a list is rebuilt for all when one member needs it, and a
        substep one member's list cannot cover ends the cycle for all."""
        config, scheme = self.config, self.scheme
        levels = config.timestep_levels
        substeps = 2**levels
        box, support = config.box, config.kernel.support
        n = state.n_particles
        dtype = state.position.dtype
        remaining = t_stop - state.time
        lands = 0.5 * state.dt * substeps >= remaining
        base = jnp.where(lands, remaining / substeps, 0.5 * state.dt)
        t_end = jnp.where(lands, t_stop, state.time + substeps * base)
        dt_own = particle_timestep(
            params, state.smoothing_length, state.signal_speed, state.acceleration
        )
        bins = limited_bins(timestep_bins(dt_own, base, levels), nbr, levels, batch_axis)
        sizes = capacities(n, config.timestep_design)
        dark = state.collisionless
        dark_bins = dark_sizes = softening = None
        if dark is not None:
            m = dark.n_particles
            softening = collisionless_softening(config)
            dark_dt = collisionless_particle_timestep(params, softening, dark.acceleration)
            dark_bins = shared_min(timestep_bins(dark_dt, base, levels), batch_axis)
            dark_sizes = tuple(-(-m // 2**k) for k in range(len(sizes)))
        if rebuild is None:
            rebuild = lambda a, x, h: (nbr, a)  # noqa: E731

        # A solver whose cost follows its targets (the tree) is called once per
        # substep, at every active particle, before the capacity switch: inside it,
        # each capacity compiled a copy of the solver with its own switch.
        one_gravity = len(sizes) > 1 and getattr(
            config.self_gravity, "cost_follows_targets", False
        )

        def active_gravity(predicted: State, active, dark_active, t_sub):
            """The gravity of the active gas and collisionless particles (zero at the
            others), or zeros when nothing is active."""
            rows = jnp.nonzero(active, size=n, fill_value=n)[0].astype(jnp.int32)
            dark_rows = None
            any_active = jnp.any(active)
            if dark_active is not None:
                dark_rows = jnp.nonzero(dark_active, size=m, fill_value=m)[0]
                dark_rows = dark_rows.astype(jnp.int32)
                any_active = any_active | jnp.any(dark_active)
            return lax.cond(
                any_active,
                lambda p: gravity(config, params, p, t_sub, rows, dark_rows),
                lambda p: (
                    jnp.zeros_like(p.position),
                    None if dark is None else jnp.zeros_like(p.collisionless.position),
                ),
                predicted,
            )

        def rates_of(predicted: State, nbr, active, dark_active, held, t_sub) -> Rates:
            count = jnp.sum(active.astype(jnp.int32))
            fits = [count <= size for size in sizes]
            gravity_field = None
            if one_gravity:
                gravity_field = active_gravity(predicted, active, dark_active, t_sub)
            elif dark_active is not None:
                dark_count = jnp.sum(dark_active.astype(jnp.int32))
                fits = [
                    f & (dark_count <= d) for f, d in zip(fits, dark_sizes, strict=True)
                ]
                count = count + dark_count

            def full(p, nbr):
                return compute_rates(
                    config, params, p, nbr, t_sub, scheme, gravity_field=gravity_field
                )

            def compacted(k):
                def branch(p, nbr):
                    rows = jnp.nonzero(active, size=sizes[k], fill_value=n)[0]
                    dark_rows = None
                    if dark_active is not None and not one_gravity:
                        dark_rows = jnp.nonzero(
                            dark_active, size=dark_sizes[k], fill_value=m
                        )[0].astype(jnp.int32)
                    return compute_rates(
                        config,
                        params,
                        p,
                        nbr,
                        t_sub,
                        scheme,
                        rows=rows.astype(jnp.int32),
                        raw_field=held[0],
                        force_field=held[1],
                        dark_rows=dark_rows,
                        gravity_field=gravity_field,
                    )

                return branch

            branches = [lambda p, nbr: _stale_rates(p, held), full]
            branches += [compacted(k) for k in range(1, len(sizes))]
            # 0: nothing active; else the smallest capacity that holds the active sets
            index = jnp.where(count == 0, 0, sum(f.astype(jnp.int32) for f in fits))
            rates = lax.switch(index, branches, predicted, nbr)
            if one_gravity and dark is not None:
                # the collisionless particles' gravity, also when no gas is active
                rates = rates._replace(collisionless_acceleration=gravity_field[1])
            return rates

        def phase(s, bins):
            """Whether each particle's step ends with substep s, the time since it
            began and half the step."""
            period = jnp.left_shift(jnp.int32(1), bins)
            elapsed = s + 1 - (s // period) * period
            return (
                elapsed == period,
                elapsed.astype(dtype) * base,
                0.5 * period.astype(dtype) * base,
            )

        def substep(s, carry):
            current, held, bins, dark_bins, nbr, aux, ok = carry
            active, tau, half = phase(s, bins)
            t_sub = jnp.where(s + 1 == substeps, t_end, state.time + (s + 1) * base)
            v_half = current.velocity + half[:, None] * current.acceleration
            x_new = box.wrap(current.position + base * v_half)
            predicted = current.replace(
                position=x_new,
                velocity=current.velocity + tau[:, None] * current.acceleration,
                internal_energy=current.internal_energy + tau * current.energy_rate,
                viscosity_alpha=current.viscosity_alpha + tau * current.alpha_rate,
                magnetic=current.magnetic + tau[:, None] * current.magnetic_rate,
                cleaning=current.cleaning + tau * current.cleaning_rate,
            )
            dark_active = None
            if dark is not None:
                # the collisionless drift; gravity reads positions only
                dark_now = current.collisionless
                dark_active, _, dark_half = phase(s, dark_bins)
                dark_v_half = dark_now.velocity + dark_half[:, None] * dark_now.acceleration
                dark_x = box.wrap(dark_now.position + base * dark_v_half)
                predicted = predicted.replace(
                    collisionless=dark_now.replace(position=dark_x)
                )

            def attempt(i, tried):
                # Attempt 0 on the list (rebuilt first if the drift leaves it); attempt
                # 1, only if h then outgrew it, on a list rebuilt at the grown h. A loop
                # of two, so the rates are traced once.
                rates, nbr, aux, valid = tried

                def take(nbr, aux):
                    h_build = jnp.where(
                        i == 0,
                        current.smoothing_length,
                        jnp.maximum(rates.smoothing_length, current.smoothing_length),
                    )
                    nbr, aux = covering_list(
                        nbr, aux, x_new, h_build, box, support, rebuild, i == 0, batch_axis
                    )
                    new_rates = rates_of(predicted, nbr, active, dark_active, held, t_sub)
                    h = jnp.where(
                        active, new_rates.smoothing_length, current.smoothing_length
                    )
                    return new_rates, nbr, aux, is_valid(nbr, x_new, h, box, support)

                def retake(nbr, aux):
                    if batch_axis is None:
                        return take(nbr, aux)
                    return keep_valid(valid, (rates, nbr, aux, valid), take(nbr, aux))

                return lax.cond(
                    every_member(valid, batch_axis),
                    lambda n_, a: (rates, n_, a, valid),
                    retake,
                    nbr,
                    aux,
                )

            rates, nbr, aux, valid = lax.fori_loop(
                0, 2, attempt, (_stale_rates(predicted, held), nbr, aux, jnp.asarray(False))
            )
            updated = kicked(current, v_half, half, rates)
            new = current.replace(
                position=x_new,
                **{
                    name: jnp.where(
                        active.reshape(active.shape + (1,) * (value.ndim - 1)),
                        value,
                        getattr(current, name),
                    )
                    for name, value in updated.items()
                },
            )
            dt_new = particle_timestep(
                params, new.smoothing_length, new.signal_speed, new.acceleration
            )
            wanted = jnp.minimum(bins, timestep_bins(dt_new, base, levels))
            wanted = shared_min(jnp.where(active, wanted, bins), batch_axis)
            # the limiter's pass over the list only when a particle moved down a bin
            lowered = lax.cond(
                jnp.any(wanted < bins),
                lambda w: shared_min(
                    jnp.minimum(w, neighbour_min(w, nbr) + LIMITER_BINS), batch_axis
                ),
                lambda w: w,
                wanted,
            )
            held = tuple(
                jnp.where(active[:, None], new_field, old_field)
                for new_field, old_field in zip(
                    (rates.raw_magnetic_field, rates.magnetic_field), held, strict=True
                )
            )
            if dark is not None:
                new, dark_bins = dark_kicked(
                    new, dark_active, dark_v_half, dark_half, dark_x, dark_bins, rates
                )
            ok = every_member(ok & valid, batch_axis)
            return new, held, jnp.where(active, lowered, bins), dark_bins, nbr, aux, ok

        def dark_kicked(new: State, active, v_half, half, x, bins, rates: Rates):
            """The collisionless particles after a substep: all drifted to ``x``, the
            active ones kicked (the closing half kick with their new gravity and the
            opening one of their next step) and moved to a smaller bin if their new
            step asks for it."""
            dark_now = new.collisionless
            acc = jnp.where(
                active[:, None], rates.collisionless_acceleration, dark_now.acceleration
            )
            velocity = jnp.where(
                active[:, None], v_half + half[:, None] * acc, dark_now.velocity
            )
            dt_new = collisionless_particle_timestep(params, softening, acc)
            wanted = jnp.minimum(bins, timestep_bins(dt_new, base, levels))
            bins = shared_min(jnp.where(active, wanted, bins), batch_axis)
            dark_new = dark_now.replace(position=x, velocity=velocity, acceleration=acc)
            return new.replace(collisionless=dark_new), bins

        def kicked(current: State, v_half, half, rates: Rates) -> dict:
            """The fields of every particle as if active: the closing half kick with the
            new rates, and those rates."""
            alpha = current.viscosity_alpha + half * (current.alpha_rate + rates.alpha_rate)
            if config.viscosity_switch:
                alpha = jnp.clip(alpha, params.alpha_min, params.alpha)
            else:
                alpha = viscosity_alpha(config, params, current)
            return dict(
                velocity=v_half + half[:, None] * rates.acceleration,
                internal_energy=current.internal_energy
                + half * (current.energy_rate + rates.energy_rate),
                viscosity_alpha=alpha,
                magnetic=current.magnetic
                + half[:, None] * (current.magnetic_rate + rates.magnetic_rate),
                cleaning=current.cleaning
                + half * (current.cleaning_rate + rates.cleaning_rate),
                **rate_fields(rates),
            )

        def guarded(s, carry):
            # after a substep the list could not cover, the rest are skipped
            return lax.cond(carry[-1], lambda c: substep(s, c), lambda c: c, carry)

        # The unsmoothed B and the force's B of every particle at the cycle's start,
        # which the active particles' field and force loops read where a neighbour is
        # not active (the state holds only the unsmoothed B).
        density = Density(state.density, state.smoothing_length, state.omega, state.omega)
        start = scheme.field(config, params, state, density, nbr)
        held = (start.raw_field, start.force_field)
        current, _, _, _, nbr, aux, ok = lax.fori_loop(
            0,
            substeps,
            guarded,
            (state, held, bins, dark_bins, nbr, aux, jnp.asarray(True)),
        )
        dt = run_timestep(
            config,
            params,
            current.smoothing_length,
            current.signal_speed,
            current.acceleration,
            None if dark is None else current.collisionless.acceleration,
        )
        final = current.replace(time=t_end, step=state.step + 1, dt=dt)
        finite = all_finite(final)
        kept = jax.tree_util.tree_map(lambda a, b: jnp.where(ok, a, b), final, state)
        return StepResult(kept, ok, finite), nbr, aux
