"""Normalised 3D SPH kernels W(r, h) = sigma / h^3 * w(r / h).

Each kernel is a small immutable object of pure functions, hashable so it can sit in the
static configuration. ``support`` is the kernel radius in units of the smoothing length h
(W = 0 for r >= support * h).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax.numpy as jnp


@dataclass(frozen=True)
class Kernel:
    """Base class: subclasses define ``shape(q)``, ``shape_derivative(q)``, ``sigma``."""

    name: str = "kernel"
    support: float = 2.0
    sigma: float = 1.0
    default_h_fact: float = 1.2

    def shape(self, q):  # pragma: no cover - abstract
        raise NotImplementedError

    def shape_derivative(self, q):  # pragma: no cover - abstract
        raise NotImplementedError

    def value(self, r, h):
        """W(r, h) in 1 / length^3."""
        return self.sigma / h**3 * self.shape(r / h)

    def radial_derivative(self, r, h):
        """dW/dr (r, h) in 1 / length^4 (negative inside the support)."""
        return self.sigma / h**4 * self.shape_derivative(r / h)

    def value_inv(self, r, inv_h):
        """W(r, h) from 1/h (multiplications only: the pair loops gather 1/h)."""
        return self.sigma * inv_h**3 * self.shape(r * inv_h)

    def radial_derivative_inv(self, r, inv_h):
        """dW/dr (r, h) from 1/h (multiplications only)."""
        return self.sigma * inv_h**4 * self.shape_derivative(r * inv_h)

    def gradient_inv(self, dx, r, inv_h):
        """:meth:`gradient` from 1/h (multiplications only but the 1/r)."""
        return (self.radial_derivative_inv(r, inv_h) / r) * dx

    def h_derivative(self, r, h):
        """dW/dh at fixed r: -sigma / h^4 (3 w + q w'), needed by the grad-h terms."""
        q = r / h
        return -self.sigma / h**4 * (3.0 * self.shape(q) + q * self.shape_derivative(q))

    def gradient(self, dx, r, h):
        """grad_a W_ab = dW/dr * dx / r for dx = x_a - x_b stored component first,
        shape (3, K) (the layout of the pair sums), r of shape (K,).

        ``r`` must be non-zero where the result is used (callers pass a safe r).
        """
        return (self.radial_derivative(r, h) / r) * dx


@dataclass(frozen=True)
class CubicSpline(Kernel):
    """M4 cubic B-spline (Monaghan & Lattanzio 1985), support 2h, sigma = 1/pi in 3D."""

    name: str = "cubic"
    support: float = 2.0
    sigma: float = 1.0 / math.pi
    default_h_fact: float = 1.2

    def shape(self, q):
        inner = 1.0 - 1.5 * q**2 + 0.75 * q**3
        outer = 0.25 * jnp.maximum(2.0 - q, 0.0) ** 3
        return jnp.where(q < 1.0, inner, outer)

    def shape_derivative(self, q):
        inner = -3.0 * q + 2.25 * q**2
        outer = -0.75 * jnp.maximum(2.0 - q, 0.0) ** 2
        return jnp.where(q < 1.0, inner, outer)


@dataclass(frozen=True)
class WendlandC4(Kernel):
    """Wendland C4 (Dehnen & Aly 2012) with support 2h: sigma = 495 / (256 pi) in 3D,
    w(q) = (1 - q/2)^6 (1 + 3 q + 35 q^2 / 12)."""

    name: str = "wendland-c4"
    support: float = 2.0
    sigma: float = 495.0 / (256.0 * math.pi)
    default_h_fact: float = 1.3

    def shape(self, q):
        t = jnp.maximum(1.0 - 0.5 * q, 0.0)
        return t**6 * (1.0 + 3.0 * q + 35.0 / 12.0 * q**2)

    def shape_derivative(self, q):
        # d/dq [t^6 p(q)] with t = 1 - q/2: -3 t^5 p + t^6 p'; simplifies to
        # -(14/3) q (1 + 5 q / 2) t^5.
        t = jnp.maximum(1.0 - 0.5 * q, 0.0)
        return -14.0 / 3.0 * q * (1.0 + 2.5 * q) * t**5


@dataclass(frozen=True)
class QuinticSpline(Kernel):
    """M6 quintic B-spline (Schoenberg 1946; Price 2012 Eq. 9), support 3h,
    sigma = 1/(120 pi) in 3D: w = (3-q)^5 - 6 (2-q)^5 + 15 (1-q)^5 (terms with a
    negative base dropped). Phantom's shock-tube kernel, with h_fact = 1.0 (about 113
    neighbours)."""

    name: str = "quintic"
    support: float = 3.0
    sigma: float = 1.0 / (120.0 * math.pi)
    default_h_fact: float = 1.0

    def shape(self, q):
        t3, t2, t1 = (jnp.maximum(c - q, 0.0) for c in (3.0, 2.0, 1.0))
        return t3**5 - 6.0 * t2**5 + 15.0 * t1**5

    def shape_derivative(self, q):
        t3, t2, t1 = (jnp.maximum(c - q, 0.0) for c in (3.0, 2.0, 1.0))
        return -5.0 * t3**4 + 30.0 * t2**4 - 75.0 * t1**4


KERNELS: dict[str, Kernel] = {
    k.name: k for k in (CubicSpline(), QuinticSpline(), WendlandC4())
}


def get_kernel(name: str) -> Kernel:
    """Look up a kernel by name; unknown names raise a ValueError listing the valid ones."""
    try:
        return KERNELS[name]
    except KeyError:
        raise ValueError(
            f"unknown kernel {name!r}; valid kernels: {sorted(KERNELS)}"
        ) from None
