"""A static Hernquist (1990, ApJ 356, 359) halo, the cheap alternative to a live
dark-matter halo: rho = M a / (2 pi r (r + a)^3), Phi = -G M / (r + a),
M(< r) = M r^2 / (r + a)^2, g = -G M x / (r (r + a)^2)."""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp


@dataclass(frozen=True)
class HernquistHalo:
    """Mass, scale length, centre and G in code units; called as a
    ``Config.external_acceleration(position, time, params) -> (N, 3)``."""

    mass: float
    scale: float
    gravitational_constant: float = 1.0
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not (self.mass > 0 and self.scale > 0 and self.gravitational_constant > 0):
            raise ValueError(
                "HernquistHalo: mass, scale and gravitational_constant must be > 0, got "
                f"{self.mass}, {self.scale}, {self.gravitational_constant}"
            )

    def potential(self, position):
        """Phi(x) = -G M / (r + a)."""
        r = jnp.linalg.norm(position - jnp.asarray(self.centre, position.dtype), axis=-1)
        return -self.gravitational_constant * self.mass / (r + self.scale)

    def __call__(self, position, time=None, params=None):
        dx = position - jnp.asarray(self.centre, position.dtype)
        r2 = jnp.sum(dx * dx, axis=-1)
        positive = r2 > 0
        r = jnp.where(positive, jnp.sqrt(jnp.where(positive, r2, 1.0)), 0.0)
        # g = -G M x / (r (r + a)^2), finite (and zero) at the centre
        inv = jnp.where(positive, 1.0 / jnp.where(positive, r, 1.0), 0.0)
        factor = self.gravitational_constant * self.mass * inv / (r + self.scale) ** 2
        return -factor[..., None] * dx
