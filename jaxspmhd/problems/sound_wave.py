"""Linear sound wave in a 3D periodic unit cube: rho = 1 + A sin(2 pi x), P0 = 1,
gamma = 5/3, travelling in +x at c = sqrt(gamma P0 / rho0). No viscosity by default.

Particles sit on a cubic lattice displaced by xi = (A / k) cos(k x), which gives the
density perturbation to first order; v_x = c A sin(k x), u = u0 (1 + (gamma - 1) A sin).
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
class SoundWaveOptions:
    """Options of the periodic linear sound wave."""

    n: int = periodic_resolution_option(16)
    amplitude: float = option(
        float, 1e-4, "velocity amplitude in sound speeds", low=0.0, high=1.0
    )
    pressure: float = option(float, 1.0, "background pressure", low=0.0, low_open=True)
    t_end: float = t_end_option(1.0)


SHARED_DEFAULTS = {
    "gamma": 5.0 / 3.0,
    "alpha": 0.0,
    "alpha_u": 0.0,
    # The cubic spline on a cubic lattice carries sound 1.2% too fast at any resolution;
    # the M6 quintic is within 0.05% (docs/validation.md).
    "kernel": "quintic",
}


def build(options) -> Setup:
    n = int(options["n"])
    amp, gamma, p0 = (
        float(options["amplitude"]),
        float(options["gamma"]),
        float(options["pressure"]),
    )
    k = 2 * np.pi
    c = np.sqrt(gamma * p0)
    x0 = cubic_lattice((n, n, n), 1.0 / n, (0.0, 0.0, 0.0))
    position = x0.copy()
    position[:, 0] = np.mod(x0[:, 0] + amp / k * np.cos(k * x0[:, 0]), 1.0)
    phase = np.sin(k * x0[:, 0])
    velocity = np.zeros_like(position)
    velocity[:, 0] = c * amp * phase
    u0 = p0 / (gamma - 1.0)
    mass = np.full(len(position), 1.0 / n**3)
    config = make_config(options, box=Box(), eos="adiabatic", conductivity=False)
    h = np.full(len(position), config.h_fact / n)
    state = make_state(
        position,
        velocity,
        mass,
        u0 * (1 + (gamma - 1) * amp * phase),
        h,
        dtype=options["dtype"],
        alpha=float(options["alpha"]),
    )
    return make_setup(state, config, options)


def wave_phase(position, velocity, k=2 * np.pi):
    """Amplitude and phase of v_x(x) = a sin(k x + phi), least squares over particles."""
    x = np.asarray(position)[:, 0]
    v = np.asarray(velocity)[:, 0]
    design = np.stack([np.sin(k * x), np.cos(k * x)], axis=-1)
    (s, c), *_ = np.linalg.lstsq(design, v, rcond=None)
    return float(np.hypot(s, c)), float(np.arctan2(c, s))


PROBLEM = Problem(
    "sound-wave", "3D periodic linear sound wave", SoundWaveOptions, build, SHARED_DEFAULTS
)
