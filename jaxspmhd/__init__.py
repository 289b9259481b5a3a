"""jaxspmhd: differentiable, jit-compiled smoothed-particle (magneto)hydrodynamics."""

__version__ = "0.1.0"

from .xla_flags import configure as _configure_xla  # noqa: E402

_configure_xla()  # before JAX starts its backend

from .allocator import retain_freed_memory  # noqa: E402
from .box import Box  # noqa: E402
from .integrator import advance, initialise, make_step  # noqa: E402
from .kernels import CubicSpline, WendlandC4, get_kernel  # noqa: E402
from .neighbours import NeighbourList, build_neighbour_list  # noqa: E402
from .precision import enable_float64  # noqa: E402
from .state import Config, Params, State  # noqa: E402

__all__ = [
    "Box",
    "Config",
    "CubicSpline",
    "NeighbourList",
    "Params",
    "State",
    "WendlandC4",
    "__version__",
    "advance",
    "build_neighbour_list",
    "enable_float64",
    "get_kernel",
    "initialise",
    "make_step",
    "retain_freed_memory",
]
