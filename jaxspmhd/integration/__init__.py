"""Time integration, kept apart from the physics as diffrax keeps solvers apart from
terms: :mod:`~jaxspmhd.integration.rates` (one evaluation of every rate and the timestep
it allows), :mod:`~jaxspmhd.integration.kdk` (the kick-drift-kick step factory) and
:mod:`~jaxspmhd.integration.loops` (loops over steps on one list and their status),
:mod:`~jaxspmhd.integration.rebuilds` (the step and loop that rebuild the list inside
the compiled loop, which the driver and the traced run share) and
:mod:`~jaxspmhd.integration.simulate` (a whole run as one pure function, neighbour
updates included)."""

from jaxspmhd.integration.kdk import (
    Solver,
    StepResult,
    drifted_positions,
    make_solver,
    make_step,
)
from jaxspmhd.integration.loops import (
    LIST_INVALID,
    LIST_OVERFLOW,
    NOT_FINITE,
    REACHED_T_STOP,
    RUNNING,
    Status,
    advance,
    advance_while,
    check_status,
)
from jaxspmhd.integration.rates import (
    Rates,
    compute_rates,
    density_of,
    initialise,
    timestep,
    viscosity_alpha,
)
from jaxspmhd.integration.simulate import (
    Capacities,
    RunFlags,
    Simulation,
    diagnostics,
    fits,
    grown,
    redo_until_fits,
    simulate,
)

__all__ = [
    "Capacities",
    "RunFlags",
    "Simulation",
    "diagnostics",
    "fits",
    "grown",
    "redo_until_fits",
    "simulate",
    "LIST_INVALID",
    "LIST_OVERFLOW",
    "NOT_FINITE",
    "REACHED_T_STOP",
    "RUNNING",
    "Rates",
    "Solver",
    "Status",
    "StepResult",
    "advance",
    "advance_while",
    "check_status",
    "compute_rates",
    "density_of",
    "drifted_positions",
    "initialise",
    "make_solver",
    "make_step",
    "timestep",
    "viscosity_alpha",
]
