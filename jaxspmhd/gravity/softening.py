"""Spline-softened gravity of one pair (Springel 2005, MNRAS 364, 1105, Eq. 4; the
cubic-spline density of Monaghan & Lattanzio 1985).

A point mass m is replaced by the cubic-spline density of support h = 2.8 epsilon, where
epsilon is the Plummer-equivalent softening (the same depth of the potential at r = 0,
-G m / epsilon). With u = r / h the potential is Phi(r) = G m W(u) / h,

    W(u) = 16/3 u^2 - 48/5 u^4 + 32/5 u^5 - 14/5                       0 <= u < 1/2,
    W(u) = 1/(15 u) + 32/3 u^2 - 16 u^3 + 48/5 u^4 - 32/15 u^5 - 16/5  1/2 <= u < 1,
    W(u) = -1/u                                                       u >= 1,

and the acceleration of particle a is -G m_b g(r) (x_a - x_b) with g = Phi'(r) / (G m r),

    g h^3 = 32/3 - 192/5 u^2 + 32 u^3                                 0 <= u < 1/2,
    g h^3 = 64/3 - 48 u + 192/5 u^2 - 32/3 u^3 - 1/(15 u^3)           1/2 <= u < 1,
    g = 1 / r^3                                                       u >= 1.

Beyond r = h both are exactly Newtonian, so a tree or multipole far field needs no
softening and only pairs closer than h need a correction. A pair of different softenings
uses the larger (GADGET's convention), which keeps the pair force antisymmetric.
"""

from __future__ import annotations

import jax.numpy as jnp

SUPPORT_PER_EPSILON = 2.8
"""Support h of the softening kernel in units of the Plummer-equivalent epsilon."""


def _safe_inverse(r):
    positive = r > 0
    return jnp.where(positive, 1.0 / jnp.where(positive, r, 1.0), 0.0)


def softened_potential(r, epsilon):
    """Phi(r) / (G m) of the spline-softened point mass (module docstring), -1/epsilon
    at r = 0."""
    h = SUPPORT_PER_EPSILON * epsilon
    u = r / h
    inner = 16 / 3 * u**2 - 48 / 5 * u**4 + 32 / 5 * u**5 - 14 / 5
    u_outer = jnp.where(u >= 0.5, u, 1.0)
    outer = (
        1 / (15 * u_outer)
        + 32 / 3 * u**2
        - 16 * u**3
        + 48 / 5 * u**4
        - 32 / 15 * u**5
        - 16 / 5
    )
    newton = -_safe_inverse(r)
    return jnp.where(u < 0.5, inner / h, jnp.where(u < 1.0, outer / h, newton))


def softened_force_factor(r, epsilon):
    """g(r) with acceleration -G m g(r) (x_a - x_b) (module docstring); finite at
    r = 0 (32 / (3 h^3))."""
    h = SUPPORT_PER_EPSILON * epsilon
    u = r / h
    inner = 32 / 3 - 192 / 5 * u**2 + 32 * u**3
    u_outer = jnp.where(u >= 0.5, u, 1.0)
    outer = 64 / 3 - 48 * u + 192 / 5 * u**2 - 32 / 3 * u**3 - 1 / (15 * u_outer**3)
    newton = _safe_inverse(r) ** 3
    return jnp.where(u < 0.5, inner / h**3, jnp.where(u < 1.0, outer / h**3, newton))
