"""A static Hernquist (1990, ApJ 356, 359) halo, the cheap alternative to a live
dark-matter halo: rho = M a / (2 pi r (r + a)^3), Phi = -G M / (r + a),
M(< r) = M r^2 / (r + a)^2, g = -G M x / (r (r + a)^2).

Softened (``softening`` epsilon > 0): r is replaced by s = sqrt(r^2 + epsilon^2), so
Phi = -G M / (s + a) and g = -G M x / (s (s + a)^2). The cusp's force, of magnitude
G M / a^2 towards the centre at every r > 0, then falls linearly to zero in a core of
size epsilon: gas no longer piles up at the exact centre, where the SPH pressure force
between (nearly) coincident particles vanishes (the kernel gradient is zero at r = 0)."""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp


@dataclass(frozen=True)
class HernquistHalo:
    """Mass, scale length, centre, G and the core ``softening`` in code units; called
    as a
    ``Config.external_acceleration(position, time, params) -> (N, 3)``."""

    mass: float
    scale: float
    gravitational_constant: float = 1.0
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    softening: float = 0.0

    def __post_init__(self):
        if not (self.mass > 0 and self.scale > 0 and self.gravitational_constant > 0):
            raise ValueError(
                "HernquistHalo: mass, scale and gravitational_constant must be > 0, got "
                f"{self.mass}, {self.scale}, {self.gravitational_constant}"
            )
        if self.softening < 0:
            raise ValueError(f"HernquistHalo: softening must be >= 0, got {self.softening}")

    def potential(self, position):
        """Phi(x) = -G M / (s + a), s = sqrt(r^2 + epsilon^2)."""
        dx = position - jnp.asarray(self.centre, position.dtype)
        s = jnp.sqrt(jnp.sum(dx * dx, axis=-1) + self.softening**2)
        return -self.gravitational_constant * self.mass / (s + self.scale)

    def __call__(self, position, time=None, params=None):
        dx = position - jnp.asarray(self.centre, position.dtype)
        s2 = jnp.sum(dx * dx, axis=-1) + self.softening**2
        positive = s2 > 0
        s = jnp.where(positive, jnp.sqrt(jnp.where(positive, s2, 1.0)), 0.0)
        # g = -G M x / (s (s + a)^2), finite (and zero) at the centre
        inv = jnp.where(positive, 1.0 / jnp.where(positive, s, 1.0), 0.0)
        factor = self.gravitational_constant * self.mass * inv / (s + self.scale) ** 2
        return -factor[..., None] * dx
