"""The core data and physics that every layer above uses: the periodic box, SPH
kernels, the particle state with its parameters and static configuration, the equation
of state, and the input checks with their error types."""

from jaxspmhd.core.box import Box
from jaxspmhd.core.errors import InputError, SimulationError
from jaxspmhd.core.kernels import CubicSpline, Kernel, QuinticSpline, WendlandC4, get_kernel
from jaxspmhd.core.state import Config, Params, State

__all__ = [
    "Box",
    "Config",
    "CubicSpline",
    "InputError",
    "Kernel",
    "Params",
    "QuinticSpline",
    "SimulationError",
    "State",
    "WendlandC4",
    "get_kernel",
]
