"""Exact solution of the Riemann problem of the Euler equations for an ideal gas
(Toro 2009, Riemann Solvers and Numerical Methods for Fluid Dynamics, Ch. 4)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq


def _wave_function(p, rho_k, p_k, c_k, gamma):
    """f_K(p) of Toro Eq. 4.6-4.7: shock for p > p_K, rarefaction otherwise."""
    if p > p_k:
        a_k = 2.0 / ((gamma + 1.0) * rho_k)
        b_k = (gamma - 1.0) / (gamma + 1.0) * p_k
        return (p - p_k) * np.sqrt(a_k / (p + b_k))
    return 2.0 * c_k / (gamma - 1.0) * ((p / p_k) ** ((gamma - 1.0) / (2.0 * gamma)) - 1.0)


def star_state(left, right, gamma):
    """Pressure and velocity between the two nonlinear waves."""
    rho_l, u_l, p_l = left
    rho_r, u_r, p_r = right
    c_l, c_r = np.sqrt(gamma * p_l / rho_l), np.sqrt(gamma * p_r / rho_r)
    if 2.0 * (c_l + c_r) / (gamma - 1.0) <= u_r - u_l:
        raise ValueError("initial states generate a vacuum")

    def g(p):
        return (
            _wave_function(p, rho_l, p_l, c_l, gamma)
            + _wave_function(p, rho_r, p_r, c_r, gamma)
            + u_r
            - u_l
        )

    hi = max(p_l, p_r)
    while g(hi) < 0:
        hi *= 2.0
    p_star = brentq(g, 1e-14 * min(p_l, p_r), hi, xtol=1e-14, rtol=1e-14)
    u_star = 0.5 * (u_l + u_r) + 0.5 * (
        _wave_function(p_star, rho_r, p_r, c_r, gamma)
        - _wave_function(p_star, rho_l, p_l, c_l, gamma)
    )
    return p_star, u_star


def _sample_side(s, rho_k, u_k, p_k, p_star, u_star, gamma, sign):
    """Solution at similarity coordinate s = (x - x0)/t on one side (sign -1 left,
    +1 right), Toro Sect. 4.5, written for the left side with u -> sign * u mirroring."""
    # Mirror the right side onto the left-side formulas.
    s, u_k, u_star = sign * -s, sign * -u_k, sign * -u_star
    c_k = np.sqrt(gamma * p_k / rho_k)
    gm, gp = gamma - 1.0, gamma + 1.0
    rho = np.empty_like(s)
    u = np.empty_like(s)
    p = np.empty_like(s)
    if p_star > p_k:  # shock
        speed = u_k - c_k * np.sqrt(gp / (2 * gamma) * p_star / p_k + gm / (2 * gamma))
        rho_star = rho_k * (p_star / p_k + gm / gp) / (gm / gp * p_star / p_k + 1.0)
        ahead = s < speed
        rho[:] = np.where(ahead, rho_k, rho_star)
        u[:] = np.where(ahead, u_k, u_star)
        p[:] = np.where(ahead, p_k, p_star)
    else:  # rarefaction
        rho_star = rho_k * (p_star / p_k) ** (1.0 / gamma)
        c_star = c_k * (p_star / p_k) ** (gm / (2 * gamma))
        head, tail = u_k - c_k, u_star - c_star
        fan_factor = 2.0 / gp + gm / (gp * c_k) * (u_k - s)
        rho_fan = rho_k * np.maximum(fan_factor, 0.0) ** (2.0 / gm)
        u_fan = 2.0 / gp * (c_k + gm / 2.0 * u_k + s)
        p_fan = p_k * np.maximum(fan_factor, 0.0) ** (2.0 * gamma / gm)
        rho[:] = np.where(s < head, rho_k, np.where(s < tail, rho_fan, rho_star))
        u[:] = np.where(s < head, u_k, np.where(s < tail, u_fan, u_star))
        p[:] = np.where(s < head, p_k, np.where(s < tail, p_fan, p_star))
    return rho, sign * -u, p


def exact_riemann(
    x: ArrayLike,
    t: float,
    left: tuple[float, float, float],
    right: tuple[float, float, float],
    gamma: float,
    x0: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Density, velocity and pressure at positions x and time t > 0.

    Args:
      x: array of positions.
      t: time.
      left: (rho, u, p) of the initial state for x < x0.
      right: (rho, u, p) of the initial state for x >= x0.
      gamma: adiabatic index.
      x0: position of the interface.
    """
    x = np.asarray(x, dtype=np.float64)
    if t <= 0:
        on_left = x < x0
        return tuple(np.where(on_left, left[i], right[i]) for i in range(3))
    p_star, u_star = star_state(left, right, gamma)
    s = (x - x0) / t
    rho_l, u_l, p_l = _sample_side(s, *left, p_star, u_star, gamma, sign=-1.0)
    rho_r, u_r, p_r = _sample_side(s, *right, p_star, u_star, gamma, sign=+1.0)
    on_left = s < u_star
    return (
        np.where(on_left, rho_l, rho_r),
        np.where(on_left, u_l, u_r),
        np.where(on_left, p_l, p_r),
    )
