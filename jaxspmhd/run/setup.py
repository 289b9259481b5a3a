"""A ready-to-run problem: the initial state with its configuration, parameters and
output times."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import jax
import numpy as np

from jaxspmhd.core.state import Config, Params, State
from jaxspmhd.core.units import CODE, UnitSystem
from jaxspmhd.integration.rates import initialise
from jaxspmhd.neighbours.lists import build_neighbour_list
from jaxspmhd.schemes import HYDRO


@dataclass(frozen=True)
class Setup:
    """A ready-to-run problem: initial state (rates not yet filled), configuration,
    parameters, output times (the last is t_end), the options it was built from and its
    magnetic scheme. Frozen: derive a changed one with ``dataclasses.replace``."""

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
    problem: str = "custom"
    # Problem-specific diagnostics: ``extra_diagnostics(state) -> {column: value}`` on
    # the host, written as further columns of diagnostics.csv.
    extra_diagnostics: Callable | None = None
    # The cgs value of the code units, written to every snapshot's /Units.
    units: UnitSystem = CODE


def settled_dt(setup: Setup) -> float:
    """The adaptive dt of the set-up's initial state once its h is solved and its rates
    filled (on a list built at the initial h with the configuration's skin): the first
    step a run from it takes."""
    state, config = setup.state, setup.config
    scheme = setup.scheme if setup.scheme is not None else HYDRO
    support = config.kernel.support
    nbr = build_neighbour_list(
        state.position, state.smoothing_length, config.box, support, config.skin
    )
    settled = jax.jit(lambda s, p, n: initialise(config, p, s, n, scheme))(
        state, setup.params, nbr
    )
    return float(settled.dt)
