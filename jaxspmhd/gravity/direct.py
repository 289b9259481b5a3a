"""Direct summation of softened self-gravity: every target against every source.

O(N_target N) work, done in chunks of targets under ``lax.map`` so the working set is
(chunk, N); exact to round-off for the softening of :mod:`jaxspmhd.gravity.softening`,
differentiable in positions, masses and softenings. The reference for every faster
solver, and the solver for small N.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import lax

from jaxspmhd.gravity.softening import softened_force_factor, softened_potential

DEFAULT_CHUNK = 128


def direct_gravity(
    position,
    mass,
    softening,
    gravitational_constant=1.0,
    *,
    targets=None,
    chunk: int = DEFAULT_CHUNK,
):
    """Accelerations (M, 3) and potentials (M,) at the ``targets`` (indices into the
    particles, all by default) from every particle:

        a_a = -G sum_b m_b g(r_ab, max(eps_a, eps_b)) (x_a - x_b),
        Phi_a = G sum_{b != a} m_b Phi(r_ab, max(eps_a, eps_b)) / (G m_b),

    g and Phi of :mod:`jaxspmhd.gravity.softening`; the self term is left out of Phi
    (and vanishes in a). ``softening`` is the Plummer-equivalent epsilon, a scalar or
    one per particle."""
    position = jnp.asarray(position)
    n = position.shape[0]
    mass = jnp.asarray(mass, dtype=position.dtype)
    eps = jnp.broadcast_to(jnp.asarray(softening, dtype=position.dtype), (n,))
    index = jnp.arange(n) if targets is None else jnp.asarray(targets)
    m_targets = index.shape[0]
    padded = -(-m_targets // chunk) * chunk
    # Padding rows repeat target 0 and are cut off below.
    rows = jnp.concatenate([index, jnp.zeros(padded - m_targets, index.dtype)])

    def one_chunk(ids):
        dx = position[ids][:, None, :] - position[None, :, :]
        self_pair = ids[:, None] == jnp.arange(n)[None, :]
        # r of the self pair set to 1 (then masked), so derivatives stay finite.
        r = jnp.sqrt(jnp.where(self_pair, 1.0, jnp.sum(dx * dx, axis=-1)))
        pair_eps = jnp.maximum(eps[ids][:, None], eps[None, :])
        g = jnp.where(self_pair, 0.0, softened_force_factor(r, pair_eps))
        phi = jnp.where(self_pair, 0.0, softened_potential(r, pair_eps))
        acc = -jnp.einsum("tn,tnk->tk", g * mass[None, :], dx)
        return acc, phi @ mass

    acc, phi = lax.map(one_chunk, rows.reshape(-1, chunk))
    g_const = jnp.asarray(gravitational_constant, dtype=position.dtype)
    return (
        g_const * acc.reshape(padded, 3)[:m_targets],
        g_const * phi.reshape(padded)[:m_targets],
    )


def potential_energy(position, mass, softening, gravitational_constant=1.0, **kw):
    """W = (1/2) sum_a m_a Phi_a, the softened gravitational energy of the particles."""
    _, phi = direct_gravity(position, mass, softening, gravitational_constant, **kw)
    return 0.5 * jnp.sum(jnp.asarray(mass, dtype=phi.dtype) * phi)
