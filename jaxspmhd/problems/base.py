"""What every problem provides: a set-up from options, its defaults and its figures."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import jax.numpy as jnp
import numpy as np

from ..kernels import get_kernel
from ..state import Config, Params, State


@dataclass
class Setup:
    """A ready-to-run problem: initial state (rates not yet filled), configuration,
    parameters and output times (the last is t_end)."""

    state: State
    config: Config
    params: Params
    output_times: np.ndarray
    options: dict[str, Any] = field(default_factory=dict)
    # Magnetic set-up: A(x) and its analytic curl B(x) on (N, 3) numpy positions, and
    # the constant gradient G of the non-periodic part of A (A = A_periodic + G x).
    vector_potential: Callable | None = None
    magnetic_field: Callable | None = None
    linear_gradient: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    scheme: Any = None


@dataclass(frozen=True)
class Problem:
    name: str
    description: str
    defaults: dict[str, Any]
    build: Callable[[dict[str, Any]], Setup]
    plot: Callable | None = None


# Options every problem accepts besides its own and the Params fields.
COMMON_OPTIONS: dict[str, Any] = {
    "dtype": "float32",
    "kernel": "cubic",
    "h_fact": 0.0,  # 0: the kernel's default
    "newton_iterations": 2,
    "reevaluate_density": True,
    "skin": 0.2,
    "neighbour_search": "cells",
    "batch_size": 2048,
    "n_outputs": 4,
    "scheme": "hydro",
    "galilean": False,  # vector potential: (v_a - v_b) . A_a form of Eq. 5
    "smooth_field": True,  # vector potential: smooth B with Eq. 10 for the force
    # artificial resistivity: "auto" (on for direct induction, off for the vector
    # potential), "on" or "off"; the switch scales alpha_b by h |grad B| / |B|
    "resistivity": "auto",
    "resistivity_switch": False,
    # vector potential: the eta lap A sums of Eq. 11-12, "auto" (on when eta != 0),
    # "on" (also for eta = 0, so the run can be differentiated in eta) or "off"
    "diffusion": "auto",
}


def make_config(options: dict[str, Any], **fixed) -> Config:
    """Config from the common options plus problem-fixed fields."""
    kernel = get_kernel(options["kernel"])
    h_fact = float(options["h_fact"]) or kernel.default_h_fact
    return Config(
        kernel=kernel,
        h_fact=h_fact,
        newton_iterations=int(options["newton_iterations"]),
        reevaluate_density=bool(options["reevaluate_density"]),
        skin=float(options["skin"]),
        neighbour_search=str(options["neighbour_search"]),
        batch_size=int(options["batch_size"]),
        **fixed,
    )


def make_params(options: dict[str, Any]) -> Params:
    names = Params.names()
    values = {k: float(v) for k, v in options.items() if k in names}
    return Params(**values).astype(options["dtype"])


def make_setup(state: State, config: Config, options: dict[str, Any], **magnetic) -> Setup:
    """Setup with the parameters and output times the options give; ``magnetic`` holds
    the optional vector_potential, magnetic_field and linear_gradient."""
    times = output_times(float(options["t_end"]), int(options["n_outputs"]))
    return Setup(state, config, make_params(options), times, options, **magnetic)


def make_state(
    position, velocity, mass, internal_energy, smoothing_length, *, dtype, alpha=1.0
) -> State:
    """A State with zeroed rates; density is a placeholder until the first h solve."""
    n = len(mass)
    arr = lambda v: jnp.asarray(np.asarray(v, dtype=np.float64), dtype=dtype)  # noqa: E731
    zeros = jnp.zeros(n, dtype=dtype)
    h = arr(smoothing_length)
    return State(
        position=arr(position),
        velocity=arr(velocity),
        mass=arr(mass),
        smoothing_length=h,
        density=arr(np.asarray(mass) / np.asarray(smoothing_length) ** 3),
        omega=jnp.ones(n, dtype=dtype),
        internal_energy=arr(internal_energy),
        viscosity_alpha=jnp.full(n, alpha, dtype=dtype),
        acceleration=jnp.zeros((n, 3), dtype=dtype),
        energy_rate=zeros,
        alpha_rate=zeros,
        signal_speed=jnp.ones(n, dtype=dtype),
        magnetic=jnp.zeros((n, 3), dtype=dtype),
        magnetic_rate=jnp.zeros((n, 3), dtype=dtype),
        cleaning=zeros,
        cleaning_rate=zeros,
        magnetic_field=jnp.zeros((n, 3), dtype=dtype),
        magnetic_divergence=zeros,
        particle_id=jnp.arange(n, dtype=jnp.int32),
        time=jnp.asarray(0.0, dtype=dtype),
        step=jnp.asarray(0, dtype=jnp.int32),
        dt=jnp.asarray(0.0, dtype=dtype),
    )


def cubic_lattice(counts, spacing, lower) -> np.ndarray:
    """Cell-centred cubic lattice: counts (nx, ny, nz) points of ``spacing`` from
    ``lower`` (shape (nx * ny * nz, 3), x varying slowest)."""
    axes = [lower[i] + (np.arange(counts[i]) + 0.5) * spacing for i in range(3)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=-1)


def output_times(t_end: float, n_outputs: int) -> np.ndarray:
    """n_outputs + 1 equally spaced times from 0 to t_end."""
    return np.linspace(0.0, t_end, max(int(n_outputs), 1) + 1)
