"""What every problem provides: a set-up from its options, and the helpers that build it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import jax.numpy as jnp
import numpy as np

from jaxspmhd.core.kernels import KERNELS, get_kernel
from jaxspmhd.core.options import Option, option
from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.run.setup import Setup


@dataclass(frozen=True)
class Problem:
    """A problem: its name and one-line description, its own options (a frozen
    dataclass whose fields carry an :class:`~jaxspmhd.core.options.Option` each), its
    defaults for the shared options and physical parameters, and ``build``, which
    turns the parsed options (a dict of every option by name) into a :class:`Setup`.

    ``prepare``, optional, evolves the built set-up before its field is seeded (the
    galaxy's relaxation). A restart skips it: its snapshot already holds the prepared
    state."""

    name: str
    description: str
    options: type
    build: Callable[[dict[str, Any]], Setup]
    defaults: dict[str, Any] = field(default_factory=dict)
    prepare: Callable[[Setup], Setup] | None = None


SCHEME_NAMES = ("hydro", "vector-potential", "direct-induction")

# Options every problem accepts besides its own, its scheme's and the Params fields.
COMMON_OPTIONS: dict[str, Option] = {
    "scheme": Option(str, "hydro", "magnetic scheme", choices=SCHEME_NAMES),
    "dtype": Option(
        str, "float32", "floating-point precision", choices=("float32", "float64")
    ),
    "kernel": Option(str, "cubic", "SPH kernel", choices=tuple(sorted(KERNELS))),
    "h_fact": Option(
        float, 0.0, "h = h_fact (m / rho)^(1/3); 0: the kernel's default", low=0.0, high=4.0
    ),
    "newton_iterations": Option(
        int, 2, "Newton-Raphson iterations of the h solve", low=0, high=50
    ),
    "reevaluate_density": Option(bool, True, "one more density loop after the h solve"),
    "skin": Option(
        float,
        0.2,
        "neighbour-list skin in units of the search radius",
        low=0.0,
        high=2.0,
        low_open=True,
    ),
    "neighbour_search": Option(
        str, "cells", "host neighbour search", choices=("cells", "tree")
    ),
    "batch_size": Option(int, 2048, "particles per chunk of the pair loops", low=1),
    "timestep_levels": Option(
        int,
        0,
        "block timesteps over 2^L substeps of dt_min / 2 (0: one global step)",
        low=0,
        high=12,
    ),
    "timestep_design": Option(
        str,
        "compacted",
        "active particles of a block substep: gathered rows or all computed",
        choices=("compacted", "masked"),
    ),
    "n_outputs": Option(int, 4, "snapshots after the initial one (equally spaced)", low=1),
}


# Kinematic problems (a prescribed flow): no viscosity acts, the vector potential and
# the cubic kernel by default.
KINEMATIC_DEFAULTS: dict[str, Any] = {
    "scheme": "vector-potential",
    "alpha": 0.0,
    "alpha_u": 0.0,
    "kernel": "cubic",
}


def periodic_resolution_option(default: int) -> Any:
    """Particles per unit length of a periodic unit cube: at least 8, so the box spans
    two kernel supports."""
    return option(
        int, default, "particles per unit length (the box spans two kernel supports)", low=8
    )


def t_end_option(default: float) -> Any:
    """The end time every problem declares (its own default)."""
    return option(float, default, "end time", low=0.0, low_open=True)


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
        timestep_levels=int(options["timestep_levels"]),
        timestep_design=str(options["timestep_design"]),
        **fixed,
    )


def make_params(options: dict[str, Any]) -> Params:
    """The physical parameters among ``options``, as arrays of the options' dtype."""
    names = Params.names()
    values = {k: v for k, v in options.items() if k in names}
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
