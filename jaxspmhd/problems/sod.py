"""3D Sod shock tube (Sod 1978): (rho, P) = (1, 1) for x < 0 and (0.125, 0.1) for x > 0,
gamma = 5/3, at rest, t_end = 0.2.

The tube is x in [-1, 1), periodic in all three axes, so a second interface sits at
x = +-1; its waves do not reach -0.5 <= x <= 0.5 by t = 0.2, where the solution is
compared with the exact one. Equal-mass particles on two cubic lattices whose spacings
differ by a factor 2 give the 8:1 density ratio; the cross-section is ``width`` dense
spacings (a multiple of 2), several smoothing lengths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jaxspmhd.core.box import Box
from jaxspmhd.core.options import option
from jaxspmhd.problems import profiles
from jaxspmhd.problems.base import (
    Problem,
    Setup,
    cubic_lattice,
    make_config,
    make_setup,
    make_state,
    t_end_option,
)

LEFT = (1.0, 0.0, 1.0)
RIGHT = (0.125, 0.0, 0.1)


def tube_resolution(default: int):
    """The option n of a shock tube: particles per unit length on the dense side."""
    return option(
        int,
        default,
        "particles per unit length in the dense (left) state",
        low=4,
        multiple_of=2,
    )


@dataclass(frozen=True)
class ShockTubeOptions:
    """The lattice of a shock tube: two cubic lattices, dense on the left."""

    n: int = tube_resolution(48)
    width: int = option(
        int, 16, "cross-section in dense lattice spacings", low=2, multiple_of=2
    )


@dataclass(frozen=True)
class SodOptions(ShockTubeOptions):
    """Options of the Sod shock tube: n = 160 by default, where the density's 200-bin
    L1 is 8.7e-3 (docs/validation.md)."""

    n: int = tube_resolution(160)
    t_end: float = t_end_option(0.2)


SHARED_DEFAULTS = {
    # The rarefaction stretches the cubic lattice about 2:1 along x. Wendland C4 at
    # h_fact 1.6 overestimates the density of such a lattice by 2.5%, and the plateau
    # behind the rarefaction then keeps a pressure 11% above the exact one at every
    # resolution; the M6 quintic at h_fact 1.2 (0.4%) converges to it
    # (docs/validation.md).
    "kernel": "quintic",
    "h_fact": 1.2,
    "gamma": 5.0 / 3.0,
    "alpha": 1.0,
    "alpha_u": 1.0,
}


def tube_lattice(n: int, width: int):
    """Equal-mass particles on two cubic lattices, spacing 1/n for x < 0 and 2/n for
    x >= 0 (an 8:1 density ratio), in the periodic box [-1, 1) x [0, w) x [0, w) with
    w = width / n. Returns positions, the left-state mask, the particle mass for unit
    left density, and the box."""
    if n < 4 or n % 2:
        raise ValueError(f"n must be an even integer >= 4, got {n}")
    if width < 2 or width % 2:
        raise ValueError(f"width must be an even integer >= 2, got {width}")
    dx = 1.0 / n
    size_yz = width * dx
    dense = cubic_lattice((n, width, width), dx, (-1.0, 0.0, 0.0))
    sparse = cubic_lattice((n // 2, width // 2, width // 2), 2 * dx, (0.0, 0.0, 0.0))
    position = np.concatenate([dense, sparse])
    box = Box((-1.0, 0.0, 0.0), (2.0, size_yz, size_yz))
    return position, position[:, 0] < 0, dx**3, box


def shock_tube_state(options, left_rho, right_rho, left_p, right_p):
    """State (at rest) and Config of a two-state tube on :func:`tube_lattice`, with
    u = P / ((gamma - 1) rho) and h from the set-up density."""
    gamma = float(options["gamma"])
    position, on_left, m, box = tube_lattice(int(options["n"]), int(options["width"]))
    rho = np.where(on_left, left_rho, right_rho)
    p = np.where(on_left, left_p, right_p)
    mass = np.full(len(position), m * left_rho)
    config = make_config(options, box=box, eos="adiabatic")
    h = config.h_fact * (mass / rho) ** (1.0 / 3.0)
    state = make_state(
        position,
        np.zeros_like(position),
        mass,
        p / ((gamma - 1.0) * rho),
        h,
        dtype=options["dtype"],
        alpha=float(options["alpha"]),
    )
    return state, config


def build(options) -> Setup:
    state, config = shock_tube_state(options, LEFT[0], RIGHT[0], LEFT[2], RIGHT[2])
    return make_setup(state, config, options)


def exact_profiles(x, t, gamma):
    """Exact (rho, v_x, P, u) at positions x, from the independent Riemann solver."""
    from jaxspmhd.reference import exact_riemann

    rho, v, p = exact_riemann(x, t, LEFT, RIGHT, gamma)
    return rho, v, p, p / ((gamma - 1.0) * rho)


def density_l1_error(
    position, density, t, gamma, lo=-0.5, hi=0.5, *, binned: bool = False
) -> float:
    """L1 error of the density on lo <= x <= hi against the exact solution: the mean
    over particles, or with ``binned`` over 200 equal bins
    (:mod:`jaxspmhd.problems.profiles`)."""
    x = np.asarray(position)[:, 0]

    def exact(xs):
        return exact_profiles(xs, t, gamma)[0]

    if binned:
        return profiles.binned_l1(x, density, exact, lo, hi)
    return profiles.particle_l1(x, density, exact, lo, hi)


PROBLEM = Problem(
    "sod", "3D Sod shock tube, gamma = 5/3, t_end = 0.2", SodOptions, build, SHARED_DEFAULTS
)
