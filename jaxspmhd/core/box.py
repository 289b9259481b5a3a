"""Simulation domain: an axis-aligned box, each axis periodic or open."""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np


@dataclass(frozen=True)
class Box:
    """Axis-aligned domain [lower, lower + size) with per-axis periodicity.

    Hashable, so it is part of the static configuration. Open axes ignore ``size``
    for the minimum image (it only bounds the initial particle region there).
    """

    lower: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float] = (1.0, 1.0, 1.0)
    periodic: tuple[bool, bool, bool] = (True, True, True)

    def __post_init__(self):
        object.__setattr__(self, "lower", tuple(float(v) for v in self.lower))
        object.__setattr__(self, "size", tuple(float(v) for v in self.size))
        object.__setattr__(self, "periodic", tuple(bool(v) for v in self.periodic))
        for axis, (length, per) in enumerate(zip(self.size, self.periodic, strict=True)):
            if per and not length > 0:
                raise ValueError(f"box size along axis {axis} must be > 0, got {length}")

    @property
    def any_periodic(self) -> bool:
        return any(self.periodic)

    def _period(self):
        return np.array(
            [s if p else 0.0 for s, p in zip(self.size, self.periodic, strict=True)]
        )

    def minimum_image(self, dx):
        """Separation vectors (..., 3) mapped to the nearest periodic image (jax arrays)."""
        if not self.any_periodic:
            return dx
        period = self._period()
        safe = np.where(period > 0, period, 1.0)
        shift = jnp.where(period > 0, safe * jnp.round(dx / safe), 0.0)
        return dx - shift.astype(dx.dtype)

    def minimum_image_np(self, dx: np.ndarray) -> np.ndarray:
        """Host (numpy) version of :meth:`minimum_image`."""
        period = self._period()
        safe = np.where(period > 0, period, 1.0)
        return dx - np.where(period > 0, safe * np.round(dx / safe), 0.0)

    def wrap(self, x):
        """Positions (N, 3) folded back into the box along periodic axes (jax arrays)."""
        if not self.any_periodic:
            return x
        lower = np.array(self.lower)
        period = self._period()
        safe = np.where(period > 0, period, 1.0)
        folded = lower + jnp.mod(x - lower, safe)
        return jnp.where(period > 0, folded, x).astype(x.dtype)
