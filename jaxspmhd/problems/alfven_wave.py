"""Circularly polarised Alfven wave (Toth 2000, J. Comp. Phys. 161, 605) in a 3D periodic
unit cube, travelling along x: rho = 1, P = 0.1, B = (1, A sin(k x), A cos(k x)),
v = -(0, A sin(k x), A cos(k x)) (so the wave moves in +x at v_A = B_x / sqrt(rho) = 1),
gamma = 5/3, an exact nonlinear solution of ideal MHD.

Vector potential: A = (0, A sin(k x) / k, A cos(k x) / k + B_x y), the B_x part carried by
the linear gradient G_zy = B_x.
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
    periodic_resolution_option,
    t_end_option,
)


@dataclass(frozen=True)
class AlfvenWaveOptions:
    """Options of the circularly polarised Alfven wave."""

    n: int = periodic_resolution_option(16)
    amplitude: float = option(float, 0.1, "transverse field amplitude", low=0.0)
    pressure: float = option(float, 0.1, "background pressure", low=0.0, low_open=True)
    t_end: float = t_end_option(0.3)


SHARED_DEFAULTS = {
    "gamma": 5.0 / 3.0,
    "alpha": 0.0,
    "alpha_u": 0.0,
    "kernel": "quintic",
    "scheme": "vector-potential",
}
K = 2 * np.pi


def build(options) -> Setup:
    n, amp = int(options["n"]), float(options["amplitude"])
    gamma, p0 = float(options["gamma"]), float(options["pressure"])
    x = cubic_lattice((n, n, n), 1.0 / n, (0.0, 0.0, 0.0))
    velocity = np.zeros_like(x)
    velocity[:, 1] = -amp * np.sin(K * x[:, 0])
    velocity[:, 2] = -amp * np.cos(K * x[:, 0])
    mass = np.full(len(x), 1.0 / n**3)
    config = make_config(options, box=Box(), eos="adiabatic", conductivity=False)
    h = np.full(len(x), config.h_fact / n)
    state = make_state(
        x,
        velocity,
        mass,
        np.full(len(x), p0 / (gamma - 1.0)),
        h,
        dtype=options["dtype"],
        alpha=float(options["alpha"]),
    )

    def vector_potential(pos):
        a = np.zeros_like(pos)
        a[:, 1] = amp * np.sin(K * pos[:, 0]) / K
        a[:, 2] = amp * np.cos(K * pos[:, 0]) / K + pos[:, 1]
        return a

    def magnetic_field(pos):
        b = np.zeros_like(pos)
        b[:, 0] = 1.0
        b[:, 1] = amp * np.sin(K * pos[:, 0])
        b[:, 2] = amp * np.cos(K * pos[:, 0])
        return b

    return make_setup(
        state,
        config,
        options,
        vector_potential=vector_potential,
        magnetic_field=magnetic_field,
        linear_gradient=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    )


def wave_phase(position, field):
    """Amplitude and phase of f(x) = a sin(k x + phi), least squares over particles."""
    x = np.asarray(position)[:, 0]
    design = np.stack([np.sin(K * x), np.cos(K * x)], axis=-1)
    (s, c), *_ = np.linalg.lstsq(design, np.asarray(field), rcond=None)
    return float(np.hypot(s, c)), float(np.arctan2(c, s))


PROBLEM = Problem(
    "alfven-wave",
    "3D circularly polarised Alfven wave (Toth 2000)",
    AlfvenWaveOptions,
    build,
    SHARED_DEFAULTS,
)
