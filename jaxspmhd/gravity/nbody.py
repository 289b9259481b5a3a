"""Collisionless particles under self-gravity alone: kick-drift-kick leapfrog as one
``lax.scan`` (so ``jit``, ``vmap`` and ``grad`` apply to a whole orbit integration),
with the energy and angular momentum at every step.

With pairwise central forces each kick changes the total angular momentum
sum m x x v by sum_pairs (x_a - x_b) x F_ab dt = 0, and each drift leaves it unchanged,
so it is conserved to round-off; the energy error of the symplectic leapfrog stays
bounded at O(dt^2).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import lax


class Orbits(NamedTuple):
    position: jax.Array  # (N, 3) at the end
    velocity: jax.Array  # (N, 3) at the end
    energy: jax.Array  # (steps + 1,) E_kin + W, at the start and after each step
    angular_momentum: jax.Array  # (steps + 1, 3) sum m x x v


def _energy(velocity, mass, potential):
    """E_kin + W = sum m v^2 / 2 + sum m Phi / 2."""
    return 0.5 * jnp.sum(mass * (jnp.sum(velocity**2, axis=1) + potential))


def leapfrog(solver, position, velocity, mass, dt, steps: int) -> Orbits:
    """``steps`` KDK steps of size ``dt``: v += a dt / 2, x += v dt, v += a(x) dt / 2;
    ``solver(position, mass) -> (acceleration, potential)`` (e.g.
    :class:`~jaxspmhd.gravity.solvers.DirectGravity`)."""
    mass = jnp.asarray(mass, dtype=position.dtype)

    def angular(x, v):
        return jnp.sum(mass[:, None] * jnp.cross(x, v), axis=0)

    acc0, phi0 = solver(position, mass)

    def step(carry, _):
        x, v, acc = carry
        v = v + 0.5 * dt * acc
        x = x + dt * v
        acc, phi = solver(x, mass)
        v = v + 0.5 * dt * acc
        return (x, v, acc), (_energy(v, mass, phi), angular(x, v))

    (x, v, _), (energy, ang) = lax.scan(step, (position, velocity, acc0), None, steps)
    return Orbits(
        x,
        v,
        jnp.concatenate([_energy(velocity, mass, phi0)[None], energy]),
        jnp.concatenate([angular(position, velocity)[None], ang]),
    )
