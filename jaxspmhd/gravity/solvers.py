"""Self-gravity solvers as static, hashable objects for ``Config.self_gravity``: called
inside the step as ``solver(position, mass) -> (acceleration (N, 3), potential (N,))``,
so gravity is part of the traced run (``jit``, ``vmap``, ``grad`` through it)."""

from __future__ import annotations

from dataclasses import dataclass

from jaxspmhd.gravity.direct import DEFAULT_CHUNK, direct_gravity


@dataclass(frozen=True)
class DirectGravity:
    """Direct summation (:func:`~jaxspmhd.gravity.direct.direct_gravity`) with one
    Plummer-equivalent ``softening`` for every particle and the gravitational constant
    in code units; O(N^2), the reference and the solver for small N."""

    softening: float
    gravitational_constant: float = 1.0
    chunk: int = DEFAULT_CHUNK

    def __post_init__(self):
        if not self.softening > 0:
            raise ValueError(f"softening must be > 0, got {self.softening}")
        if not self.gravitational_constant > 0:
            raise ValueError(
                f"gravitational_constant must be > 0, got {self.gravitational_constant}"
            )

    def __call__(self, position, mass):
        return direct_gravity(
            position, mass, self.softening, self.gravitational_constant, chunk=self.chunk
        )
