"""Orszag & Tang (1979) vortex in 3D (paper Sect. 3.4, the set-up of Stasyszyn, Dolag &
Beck 2013): a periodic unit square in x, y extruded over ``nz`` lattice layers in z,
gamma = 5/3, rho = 25 / (36 pi), P = 5 / (12 pi), v = (-sin 2 pi y, sin 2 pi x, 0),
B = B0 (-sin 2 pi y, sin 4 pi x, 0) with B0 = 1 / sqrt(4 pi), from the vector potential
A_z = B0 [cos(4 pi x) / (4 pi) + cos(2 pi y) / (2 pi)] (the paper's
(pi sqrt(4 pi))^-1 [0.5 cos(2 pi y) + 0.25 cos(4 pi x)]).

With ``nz = 0`` the box is the unit cube with n^3 particles (the benchmark set-up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jaxspmhd.core.box import Box
from jaxspmhd.core.options import option
from jaxspmhd.problems.base import (
    Problem,
    Setup,
    cubic_lattice,
    make_config,
    make_setup,
    make_state,
    t_end_option,
)

RHO0 = 25.0 / (36.0 * np.pi)
P0 = 5.0 / (12.0 * np.pi)
B0 = 1.0 / np.sqrt(4.0 * np.pi)
TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class OrszagTangOptions:
    """Options of the Orszag-Tang vortex."""

    n: int = option(int, 64, "particles per unit length", low=8)
    nz: int = option(int, 8, "lattice layers in z (0: n, the unit cube); >= 6", low=0)
    viscosity_switch: bool = option(bool, True, "time-dependent viscosity switch")
    t_end: float = t_end_option(0.5)


SHARED_DEFAULTS = {
    "gamma": 5.0 / 3.0,
    "alpha": 1.0,
    "alpha_u": 1.0,
    "kernel": "cubic",
    "scheme": "vector-potential",
    # One density loop per step and 2048-particle chunks, measured fastest at the same
    # accuracy (docs/performance.md).
    "newton_iterations": 1,
    "reevaluate_density": False,
    "batch_size": 2048,
    # Lists are built at the next step's drifted positions, so the skin only covers h
    # changes; the pair loops cost in proportion to K (docs/performance.md).
    "skin": 0.02,
}


def vector_potential(x):
    a = np.zeros_like(x)
    a[:, 2] = B0 * (
        np.cos(2 * TWO_PI * x[:, 0]) / (2 * TWO_PI) + np.cos(TWO_PI * x[:, 1]) / TWO_PI
    )
    return a


def magnetic_field(x):
    b = np.zeros_like(x)
    b[:, 0] = -B0 * np.sin(TWO_PI * x[:, 1])
    b[:, 1] = B0 * np.sin(2 * TWO_PI * x[:, 0])
    return b


def build(options) -> Setup:
    n = int(options["n"])
    nz = int(options["nz"]) or n
    if n < 8 or nz < 6:
        raise ValueError(f"orszag-tang needs n >= 8 and nz >= 6 (or 0), got {n}, {nz}")
    spacing = 1.0 / n
    x = cubic_lattice((n, n, nz), spacing, (0.0, 0.0, 0.0))
    box = Box(lower=(0.0, 0.0, 0.0), size=(1.0, 1.0, nz * spacing))
    velocity = np.zeros_like(x)
    velocity[:, 0] = -np.sin(TWO_PI * x[:, 1])
    velocity[:, 1] = np.sin(TWO_PI * x[:, 0])
    mass = np.full(len(x), RHO0 * spacing**3)
    config = make_config(
        options,
        box=box,
        eos="adiabatic",
        viscosity_switch=bool(options["viscosity_switch"]),
    )
    gamma = float(options["gamma"])
    state = make_state(
        x,
        velocity,
        mass,
        np.full(len(x), P0 / ((gamma - 1.0) * RHO0)),
        np.full(len(x), config.h_fact * spacing),
        dtype=options["dtype"],
        alpha=float(options["alpha"]),
    )
    return make_setup(
        state,
        config,
        options,
        vector_potential=vector_potential,
        magnetic_field=magnetic_field,
    )


PROBLEM = Problem(
    "orszag-tang",
    "3D Orszag-Tang vortex (paper Sect. 3.4), gamma = 5/3, t_end = 0.5",
    OrszagTangOptions,
    build,
    SHARED_DEFAULTS,
)
